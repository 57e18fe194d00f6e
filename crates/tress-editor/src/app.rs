//! The editor window: menus, palette, canvas, preview with its pickers and A/B wipe, plots,
//! inspector, status bar and the file dialogs. [`EditorApp::ui`] draws one frame into any
//! `egui::Ui` (eframe's window or a test harness).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::{TextureOptions, Ui};

use crate::canvas::Canvas;
use crate::files::{self, Config, Recovery};
use crate::plots::{PlotSlot, PlotWorker};
use crate::preview::{PreviewFrame, PreviewSettings, PreviewWorker};
use crate::state::EditorState;
use crate::viewer::DroppedFrom;
pub use ergonomics::{quick_add_matches, QuickAdd};

mod dialogs;
mod ergonomics;
mod export;
mod file_ops;
mod grooms;
mod menus;
mod panels;
mod preview_ui;
pub mod render_export;
mod workers;

/// Start-up options of the app.
#[derive(Clone, Debug)]
pub struct AppOptions {
    /// Run the preview renderer (off in most UI tests, to keep them quick and deterministic).
    pub preview: bool,
    /// Run the plot worker.
    pub plots: bool,
    /// Where the config, recent list and recovery file live (None: no config at all).
    pub config_dir: Option<PathBuf>,
    /// `--screenshot`: save the window to this PNG once the preview is final, then exit.
    pub screenshot: Option<PathBuf>,
    /// Seconds between autosaves of unsaved changes to the recovery file.
    pub autosave_every_s: f64,
    /// Look for a recovery file at start and offer it back.
    pub offer_recovery: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            preview: true,
            plots: true,
            config_dir: files::config_dir(),
            screenshot: None,
            autosave_every_s: 10.0,
            offer_recovery: true,
        }
    }
}

/// What the A side of the A/B wipe shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompareMode {
    /// No comparison: the live preview fills the view.
    Off,
    /// A pinned snapshot (A) against the live preview (B).
    Pinned,
    /// The physical model's material (A) against the AFC graph (B).
    Physical,
}

/// Viewer settings of the preview that need no re-render (AOV, lobes, exposure, wipe).
#[derive(Clone, Debug)]
pub struct ViewSettings {
    /// Shown AOV, one of [`preview::AOVS`].
    pub aov: String,
    /// Which lobes go into the beauty image (mute = off; solo = only one on).
    pub lobe_on: [bool; 6],
    /// Exposure, stops.
    pub exposure_stops: f32,
    /// A/B comparison mode.
    pub compare: CompareMode,
    /// Wipe position, 0 (all B) .. 1 (all A).
    pub wipe: f32,
    /// The physical graph used by [`CompareMode::Physical`].
    pub physical_graph: Option<PathBuf>,
    /// θ_i of the panel plots, degrees.
    pub theta_i_deg: f32,
    /// Which panel plot is shown.
    pub plot: PlotSlot,
}

impl Default for ViewSettings {
    fn default() -> Self {
        ViewSettings {
            aov: "beauty".into(),
            lobe_on: [true; 6],
            exposure_stops: 0.0,
            compare: CompareMode::Off,
            wipe: 0.5,
            physical_graph: None,
            theta_i_deg: 20.0,
            plot: PlotSlot::Azimuthal,
        }
    }
}

/// Something waiting behind the unsaved-changes question.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    /// Start a new document.
    New,
    /// Open this file.
    Open(PathBuf),
    /// Close the editor.
    Quit,
}

/// The modal dialog currently shown, if any.
#[derive(Clone, Debug)]
pub enum Dialog {
    /// An error message (a bad file, a failed save).
    Error(String),
    /// "Save changes?" before doing `Pending`.
    Unsaved(Pending),
    /// A leftover autosave from a crash, offered back.
    Recovery(Recovery),
    /// Choose a file to open (path being typed).
    Open(String),
    /// Choose where to save (path being typed), then maybe do `Pending`.
    SaveAs(String, Option<Pending>),
    /// Choose the preview's groom or scene file (path being typed).
    OpenPreview(grooms::PreviewFile, String),
}

/// Per-frame UI timing (the time spent building the UI, not waiting for vsync).
#[derive(Clone, Debug, Default)]
pub struct FrameStats {
    /// Frames measured.
    pub frames: u64,
    /// Worst frame, milliseconds.
    pub worst_ms: f64,
    /// Sum of frame times, milliseconds.
    pub total_ms: f64,
    /// Worst frame while a preview was rendering, milliseconds.
    pub worst_while_rendering_ms: f64,
    /// Frames measured while a preview was rendering.
    pub frames_while_rendering: u64,
}

struct ScreenshotJob {
    out: PathBuf,
    started: Instant,
    ready_frames: u32,
    requested: bool,
    done: bool,
}

/// The whole editor app.
pub struct EditorApp {
    /// Document, undo, selection.
    pub state: EditorState,
    /// The canvas view of the document.
    pub canvas: Canvas,
    /// Start-up options.
    pub opts: AppOptions,
    /// Recent files.
    pub config: Config,
    /// Scene and hair pickers of the preview.
    pub preview_settings: PreviewSettings,
    /// View settings of the preview.
    pub view: ViewSettings,
    /// The modal dialog shown, if any.
    pub dialog: Option<Dialog>,
    /// Palette search text.
    pub palette_filter: String,
    /// UI frame timing.
    pub frame_stats: FrameStats,
    /// Set when the app wants the window closed (tests read it; eframe gets a Close command).
    pub quit: bool,
    /// The canvas zoom and pan of the last frame: canvas (layer) coordinates to screen points.
    pub canvas_to_screen: egui::emath::TSTransform,
    /// The canvas's area on screen in the last frame.
    pub canvas_rect: egui::Rect,
    /// The fit actions' prompt and running job (`crate::fit`).
    pub fit: crate::fit::FitUi,
    /// The quick-add popup (Tab / Shift+A), when open.
    pub quick_add: Option<QuickAdd>,
    /// File → Export render…'s window and running job.
    pub render_export: render_export::RenderExportUi,
    preview: Option<PreviewWorker>,
    compare_preview: Option<PreviewWorker>,
    plots: Option<PlotWorker>,
    preview_key: Option<String>,
    compare_key: Option<String>,
    plot_key: Option<String>,
    live: Option<Arc<PreviewFrame>>,
    pinned: Option<Arc<PreviewFrame>>,
    physical: Option<Arc<PreviewFrame>>,
    preview_error: Option<String>,
    live_tex: Option<egui::TextureHandle>,
    a_tex: Option<egui::TextureHandle>,
    view_key: Option<String>,
    plot_tex: BTreeMap<PlotSlot, egui::TextureHandle>,
    plot_errors: BTreeMap<PlotSlot, String>,
    swatches: BTreeMap<String, egui::TextureHandle>,
    last_autosave: Instant,
    autosaved_revision: Option<u64>,
    close_confirmed: bool,
    snarl_selection: Vec<egui_snarl::NodeId>,
    shown_title: String,
    screenshot: Option<ScreenshotJob>,
    rendering: bool,
    started: bool,
}

impl EditorApp {
    /// An app editing `state`. Workers start on the first frame (they need the egui context
    /// to wake the UI).
    pub fn new(state: EditorState, opts: AppOptions) -> Self {
        let config = opts
            .config_dir
            .as_deref()
            .map(Config::load)
            .unwrap_or_default();
        let canvas = Canvas::from_document(&state.doc);
        let screenshot = opts.screenshot.clone().map(|out| ScreenshotJob {
            out,
            started: Instant::now(),
            ready_frames: 0,
            requested: false,
            done: false,
        });
        let mut app = EditorApp {
            state,
            canvas,
            opts,
            preview_settings: PreviewSettings {
                groom_file: config.groom.clone(),
                scene_file: config.scene.clone(),
                ..PreviewSettings::default()
            }
            .with_prefs(config.preview.as_ref()),
            config,
            view: ViewSettings::default(),
            dialog: None,
            palette_filter: String::new(),
            frame_stats: FrameStats::default(),
            quit: false,
            canvas_to_screen: egui::emath::TSTransform::IDENTITY,
            canvas_rect: egui::Rect::NOTHING,
            fit: crate::fit::FitUi::default(),
            quick_add: None,
            render_export: render_export::RenderExportUi::default(),
            preview: None,
            compare_preview: None,
            plots: None,
            preview_key: None,
            compare_key: None,
            plot_key: None,
            live: None,
            pinned: None,
            physical: None,
            preview_error: None,
            live_tex: None,
            a_tex: None,
            view_key: None,
            plot_tex: BTreeMap::new(),
            plot_errors: BTreeMap::new(),
            swatches: BTreeMap::new(),
            last_autosave: Instant::now(),
            autosaved_revision: None,
            close_confirmed: false,
            snarl_selection: Vec::new(),
            shown_title: String::new(),
            screenshot,
            rendering: false,
            started: false,
        };
        app.view.physical_graph = app.default_physical_graph();
        if let Some(p) = app.state.path.clone() {
            app.remember_recent(&p);
        }
        if app.opts.offer_recovery && app.opts.screenshot.is_none() {
            if let Some(dir) = &app.opts.config_dir {
                if let Some(r) = Recovery::read(dir) {
                    app.dialog = Some(Dialog::Recovery(r));
                }
            }
        }
        app
    }

    /// An app that opens `path`; a bad file gives the starter document and an error dialog
    /// (the file itself is left untouched).
    pub fn open_or_error(path: &Path, opts: AppOptions) -> Self {
        match EditorState::open(path) {
            Ok(s) => Self::new(s, opts),
            Err(msg) => {
                let mut app = Self::new(EditorState::new_document(), opts);
                app.dialog = Some(Dialog::Error(msg));
                app
            }
        }
    }

    /// The newest live preview frame, if any.
    pub fn live_frame(&self) -> Option<&Arc<PreviewFrame>> {
        self.live.as_ref()
    }

    /// The error the preview shows instead of an image (the document does not compile).
    pub fn preview_error(&self) -> Option<&str> {
        self.preview_error.as_deref()
    }

    /// Latencies (ms) from edit to first preview image, one per request answered.
    pub fn first_image_latencies_ms(&self) -> Vec<f64> {
        self.preview
            .as_ref()
            .map(|p| p.first_image_ms.clone())
            .unwrap_or_default()
    }

    /// True when the newest preview request has its final image (or an error).
    pub fn preview_settled(&self) -> bool {
        let Some(p) = &self.preview else {
            return true;
        };
        match (&self.live, &self.preview_error) {
            (_, Some(_)) => true,
            (Some(f), _) => f.generation == p.generation() && f.final_pass,
            _ => false,
        }
    }

    /// Whether a plot texture exists for this slot.
    pub fn has_plot(&self, slot: &PlotSlot) -> bool {
        self.plot_tex.contains_key(slot)
    }

    // ----- files -------------------------------------------------------------------------

    // ----- frame -------------------------------------------------------------------------

    /// Draws one frame of the editor into `ui`.
    pub fn ui(&mut self, ui: &mut Ui) {
        let t0 = Instant::now();
        let ctx = ui.ctx().clone();
        self.start_workers(&ctx);
        self.poll_workers(&ctx);
        if ui.input(|i| i.pointer.any_released()) {
            self.state.end_coalescing();
        }
        self.shortcuts(&ctx);
        self.canvas_keys(&ctx);

        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::left("palette")
            .resizable(true)
            .default_size(230.0)
            .show(ui, |ui| self.left_panel(ui));
        egui::Panel::right("preview")
            .resizable(true)
            .default_size(380.0)
            .show(ui, |ui| self.right_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| self.canvas_ui(ui));
        self.dialogs(&ctx);
        self.quick_add_window(&ctx);
        self.fit_window(&ctx);
        self.export_window(&ctx);
        self.render_export_windows(&ctx);

        self.feed_workers();
        self.update_view_textures(&ctx);
        self.autosave();
        self.window_commands(&ctx);

        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let s = &mut self.frame_stats;
        s.frames += 1;
        s.total_ms += ms;
        s.worst_ms = s.worst_ms.max(ms);
        if self.rendering {
            s.frames_while_rendering += 1;
            s.worst_while_rendering_ms = s.worst_while_rendering_ms.max(ms);
        }
        if self.rendering {
            // Keep the progress text moving; images themselves wake the UI when they land.
            ctx.request_repaint_after(Duration::from_millis(100));
        }
    }

    fn window_commands(&mut self, ctx: &egui::Context) {
        let title = self.state.title();
        if title != self.shown_title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.shown_title = title;
        }
        if ctx.input(|i| i.viewport().close_requested()) && !self.close_confirmed {
            if self.state.is_dirty() {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.dialog = Some(Dialog::Unsaved(Pending::Quit));
            } else {
                self.carry_out(Pending::Quit);
            }
        }
        if self.quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        self.screenshot_step(ctx);
    }

    fn screenshot_step(&mut self, ctx: &egui::Context) {
        let settled = self.preview_settled()
            && (self.plots.is_none()
                || self.plot_tex.contains_key(&self.view.plot)
                || !self.plot_errors.is_empty());
        let rendering = self.rendering;
        let stats = self.frame_stats.clone();
        let lat = self.first_image_latencies_ms();
        let Some(job) = &mut self.screenshot else {
            return;
        };
        ctx.request_repaint();
        for e in ctx.input(|i| i.events.clone()) {
            if let egui::Event::Screenshot { image, .. } = e {
                if job.done {
                    continue;
                }
                job.done = true;
                match save_color_image(&image, &job.out) {
                    Ok(()) => eprintln!(
                        "tress-editor: wrote {} ({}x{}); worst UI frame {:.2} ms ({:.2} ms while rendering, {} frames); first preview image {:?} ms",
                        job.out.display(),
                        image.size[0],
                        image.size[1],
                        stats.worst_ms,
                        stats.worst_while_rendering_ms,
                        stats.frames,
                        lat.first().map(|v| (v * 10.0).round() / 10.0),
                    ),
                    Err(e) => eprintln!("tress-editor: cannot write {}: {e}", job.out.display()),
                }
                self.quit = true;
                self.close_confirmed = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                return;
            }
        }
        if job.requested {
            return;
        }
        let timed_out = job.started.elapsed() > Duration::from_secs(90);
        if (settled && !rendering) || timed_out {
            job.ready_frames += 1;
        }
        // A few settled frames so the last textures are on screen before the grab.
        if job.ready_frames >= 4 {
            job.requested = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(egui::UserData::default()));
        }
    }
}

/// Wires a freshly added node to the pin a dropped wire came from (first fitting port).
fn connect_dropped(state: &mut EditorState, new_id: &str, from: &DroppedFrom) {
    let Some(t) = state.node_type(new_id) else {
        return;
    };
    match from {
        DroppedFrom::Output(src, out) => {
            for i in t.inputs {
                if state.connect(src, out.as_deref(), new_id, i.name).is_ok() {
                    return;
                }
            }
        }
        DroppedFrom::Input(dst, input) => {
            let outs: Vec<&str> = t.outputs.iter().map(|o| o.name).collect();
            for o in &outs {
                let name = (outs.len() > 1).then_some(*o);
                if state.connect(new_id, name, dst, input).is_ok() {
                    return;
                }
            }
        }
    }
}

fn set_tex(
    ctx: &egui::Context,
    slot: &mut Option<egui::TextureHandle>,
    name: &str,
    img: egui::ColorImage,
) {
    match slot {
        Some(t) => t.set(img, TextureOptions::LINEAR),
        None => *slot = Some(ctx.load_texture(name, img, TextureOptions::LINEAR)),
    }
}

/// Writes an egui screenshot to a PNG file atomically.
pub fn save_color_image(img: &egui::ColorImage, out: &Path) -> Result<(), String> {
    let [w, h] = img.size;
    let mut bytes = Vec::with_capacity(w * h * 4);
    for p in &img.pixels {
        let [r, g, b, a] = p.to_srgba_unmultiplied();
        bytes.extend_from_slice(&[r, g, b, a]);
    }
    let buf = image::RgbaImage::from_raw(w as u32, h as u32, bytes).ok_or("bad screenshot size")?;
    let mut png = Vec::new();
    image::DynamicImage::ImageRgba8(buf)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    tress_io::write_atomic(out, &png).map_err(|e| e.to_string())
}
