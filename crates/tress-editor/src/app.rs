//! The editor window: menus, palette, canvas, preview with its pickers and A/B wipe, plots,
//! inspector, status bar and the file dialogs. [`EditorApp::ui`] draws one frame into any
//! `egui::Ui` (eframe's window or a test harness).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::{Color32, Key, KeyboardShortcut, Modifiers, RichText, TextureOptions, Ui};
use egui_snarl::ui::{SnarlStyle, SnarlWidget};

use crate::canvas::{self, Canvas};
use crate::files::{self, Config, Recovery};
use crate::plots::{PlotRequest, PlotSlot, PlotWorker};
use crate::preview::{self, PreviewFrame, PreviewResult, PreviewSettings, PreviewWorker};
use crate::state::EditorState;
use crate::viewer::{palette_groups, pretty_kind, CanvasAction, DroppedFrom, Viewer};
use crate::widgets::{self, ERROR_COLOR};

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
            config,
            preview_settings: PreviewSettings::default(),
            view: ViewSettings::default(),
            dialog: None,
            palette_filter: String::new(),
            frame_stats: FrameStats::default(),
            quit: false,
            canvas_to_screen: egui::emath::TSTransform::IDENTITY,
            canvas_rect: egui::Rect::NOTHING,
            fit: crate::fit::FitUi::default(),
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

    fn default_physical_graph(&self) -> Option<PathBuf> {
        let mut dirs = vec![self.state.base_dir(), PathBuf::from("graphs")];
        dirs.push(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../graphs"));
        dirs.into_iter()
            .map(|d| d.join("physical_brown.json"))
            .find(|p| p.is_file())
    }

    fn remember_recent(&mut self, p: &Path) {
        self.config.push_recent(p);
        if let Some(dir) = &self.opts.config_dir {
            let _ = self.config.save(dir);
        }
    }

    /// New document, asking about unsaved changes first.
    pub fn file_new(&mut self) {
        self.guarded(Pending::New);
    }

    /// Opens a file, asking about unsaved changes first. A bad file shows its error and
    /// keeps the current document.
    pub fn file_open(&mut self, path: &Path) {
        self.guarded(Pending::Open(path.to_path_buf()));
    }

    /// Saves to the current file, or asks for a path. Returns true when saved.
    pub fn file_save(&mut self) -> bool {
        match self.state.path.clone() {
            Some(p) => self.save_to(&p),
            None => {
                self.dialog = Some(Dialog::SaveAs(self.suggest_path(), None));
                false
            }
        }
    }

    /// Saves to `path` (atomically) and makes it the current file. Returns true when saved.
    pub fn save_to(&mut self, path: &Path) -> bool {
        match self.state.save_as(path) {
            Ok(()) => {
                self.remember_recent(path);
                if let Some(dir) = &self.opts.config_dir {
                    Recovery::clear(dir);
                }
                true
            }
            Err(e) => {
                self.dialog = Some(Dialog::Error(format!(
                    "Could not save {}: {e}\nThe document is still open; nothing was lost.",
                    path.display()
                )));
                false
            }
        }
    }

    /// Asks to close; with unsaved changes the guard asks first.
    pub fn request_quit(&mut self) {
        self.guarded(Pending::Quit);
    }

    fn suggest_path(&self) -> String {
        self.state
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{}.json", self.state.doc.name)))
            .display()
            .to_string()
    }

    fn guarded(&mut self, p: Pending) {
        if self.state.is_dirty() {
            self.dialog = Some(Dialog::Unsaved(p));
        } else {
            self.carry_out(p);
        }
    }

    fn carry_out(&mut self, p: Pending) {
        match p {
            Pending::New => self.replace_state(EditorState::new_document()),
            Pending::Open(path) => match EditorState::open(&path) {
                Ok(s) => {
                    self.remember_recent(&path);
                    self.replace_state(s);
                }
                Err(msg) => self.dialog = Some(Dialog::Error(msg)),
            },
            Pending::Quit => {
                if let Some(dir) = &self.opts.config_dir {
                    Recovery::clear(dir);
                }
                self.close_confirmed = true;
                self.quit = true;
            }
        }
    }

    fn replace_state(&mut self, s: EditorState) {
        self.state = s;
        self.canvas = Canvas::from_document(&self.state.doc);
        self.view.physical_graph = self
            .view
            .physical_graph
            .clone()
            .or_else(|| self.default_physical_graph());
        if let Some(dir) = &self.opts.config_dir {
            Recovery::clear(dir);
        }
    }

    fn autosave(&mut self) {
        let Some(dir) = self.opts.config_dir.clone() else {
            return;
        };
        if self.last_autosave.elapsed().as_secs_f64() < self.opts.autosave_every_s {
            return;
        }
        self.last_autosave = Instant::now();
        if !self.state.is_dirty() || self.autosaved_revision == Some(self.state.revision) {
            return;
        }
        let r = Recovery::now(self.state.path.clone(), self.state.doc.to_json_pretty());
        if r.write(&dir).is_ok() {
            self.autosaved_revision = Some(self.state.revision);
        }
    }

    /// Writes the recovery file now (what the periodic autosave does), for tests and exit.
    pub fn autosave_now(&mut self) -> std::io::Result<()> {
        let Some(dir) = self.opts.config_dir.clone() else {
            return Ok(());
        };
        Recovery::now(self.state.path.clone(), self.state.doc.to_json_pretty()).write(&dir)
    }

    /// Takes a recovery record back: its document becomes the (unsaved) current one.
    pub fn recover(&mut self, r: &Recovery) {
        match tress_graph::load_str(&r.document, "recovery") {
            Ok(doc) => {
                let mut s = EditorState::from_document(doc, r.path.clone());
                s.mark_unsaved();
                s.status = "Recovered unsaved changes from the autosave".into();
                self.state = s;
                self.canvas = Canvas::from_document(&self.state.doc);
            }
            Err(d) => {
                self.dialog = Some(Dialog::Error(format!("The recovery file is damaged:\n{d}")))
            }
        }
    }

    // ----- workers -------------------------------------------------------------------------

    fn start_workers(&mut self, ctx: &egui::Context) {
        if self.started {
            return;
        }
        self.started = true;
        if self.opts.preview {
            let c = ctx.clone();
            self.preview = Some(PreviewWorker::start(move || c.request_repaint()));
            let c = ctx.clone();
            self.compare_preview = Some(PreviewWorker::start(move || c.request_repaint()));
        }
        if self.opts.plots {
            let c = ctx.clone();
            self.plots = Some(PlotWorker::start(move || c.request_repaint()));
        }
    }

    fn material_key(&self) -> String {
        let mut d = self.state.doc.clone();
        d.editor = serde_json::Value::Null;
        d.to_json_pretty()
    }

    fn feed_workers(&mut self) {
        let key = format!("{}|{:?}", self.material_key(), self.preview_settings);
        if let Some(p) = &mut self.preview {
            if self.preview_key.as_ref() != Some(&key) {
                p.request(
                    &self.state.doc,
                    self.state.base_dir(),
                    &self.preview_settings,
                );
                self.preview_key = Some(key.clone());
            }
        }
        let physical_doc = if self.view.compare == CompareMode::Physical {
            self.view
                .physical_graph
                .as_ref()
                .and_then(|p| tress_graph::load_file(p).ok().map(|d| (d, p.clone())))
        } else {
            None
        };
        if let (Some(p), Some((doc, path))) = (&mut self.compare_preview, &physical_doc) {
            let ckey = format!("{}|{:?}", path.display(), self.preview_settings);
            if self.compare_key.as_ref() != Some(&ckey) {
                let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
                p.request(doc, dir, &self.preview_settings);
                self.compare_key = Some(ckey);
            }
        }
        if let Some(w) = &self.plots {
            let pkey = format!(
                "{}|{}|{:?}",
                self.material_key(),
                self.view.theta_i_deg,
                physical_doc.as_ref().map(|d| &d.1)
            );
            if self.plot_key.as_ref() != Some(&pkey) {
                w.request(PlotRequest {
                    doc: self.state.doc.clone(),
                    base_dir: self.state.base_dir(),
                    theta_i_deg: self.view.theta_i_deg,
                    panel_px: [480, 360],
                    compare: physical_doc.map(|d| d.0),
                });
                self.plot_key = Some(pkey);
            }
        }
    }

    fn poll_workers(&mut self, ctx: &egui::Context) {
        let gen = self.preview.as_ref().map_or(0, |p| p.generation());
        if let Some(r) = self.preview.as_mut().and_then(|p| p.poll()) {
            match r {
                PreviewResult::Frame(f) => {
                    if f.generation == gen {
                        self.preview_error = None;
                    }
                    self.live = Some(f);
                    self.view_key = None;
                }
                PreviewResult::Error {
                    generation,
                    message,
                } => {
                    if generation == gen {
                        self.preview_error = Some(message);
                    }
                }
            }
        }
        if let Some(PreviewResult::Frame(f)) = self.compare_preview.as_mut().and_then(|p| p.poll())
        {
            self.physical = Some(f);
            self.view_key = None;
        }
        self.rendering = self.opts.preview && !self.preview_settled();
        if let Some(w) = &self.plots {
            for r in w.poll() {
                match r.image {
                    Some(Ok(img)) => {
                        self.plot_errors.remove(&r.slot);
                        let name = format!("plot-{:?}", r.slot);
                        let target = match &r.slot {
                            PlotSlot::Swatch(id) => self.swatches.get_mut(id),
                            s => self.plot_tex.get_mut(s),
                        };
                        match target {
                            Some(t) => t.set(img, TextureOptions::LINEAR),
                            None => {
                                let t = ctx.load_texture(name, img, TextureOptions::LINEAR);
                                match &r.slot {
                                    PlotSlot::Swatch(id) => {
                                        self.swatches.insert(id.clone(), t);
                                    }
                                    s => {
                                        self.plot_tex.insert(s.clone(), t);
                                    }
                                }
                            }
                        }
                    }
                    Some(Err(e)) => {
                        if let PlotSlot::Swatch(id) = &r.slot {
                            self.swatches.remove(id);
                        }
                        self.plot_errors.insert(r.slot, e);
                    }
                    None => {
                        if let PlotSlot::Swatch(id) = &r.slot {
                            self.swatches.remove(id);
                        }
                        self.plot_tex.remove(&r.slot);
                        self.plot_errors.remove(&r.slot);
                    }
                }
            }
        }
    }

    /// Re-composites the viewer textures when the frame or the view settings changed.
    fn update_view_textures(&mut self, ctx: &egui::Context) {
        let key = format!(
            "{:?}|{:?}|{}|{}|{:?}|{}",
            self.live.as_ref().map(|f| (f.generation, f.pass)),
            self.view.lobe_on,
            self.view.aov,
            self.view.exposure_stops,
            self.view.compare,
            self.pinned.as_ref().map_or(0, |p| p.generation)
                + self
                    .physical
                    .as_ref()
                    .map_or(0, |p| p.generation * 1000 + p.pass as u64)
        );
        if self.view_key.as_ref() == Some(&key) {
            return;
        }
        self.view_key = Some(key);
        let show = |f: &PreviewFrame| {
            preview::composite(
                f,
                &self.view.aov,
                &self.view.lobe_on,
                self.view.exposure_stops,
            )
        };
        if let Some(f) = &self.live {
            let img = show(f);
            set_tex(ctx, &mut self.live_tex, "preview-live", img);
        }
        let a = match self.view.compare {
            CompareMode::Off => None,
            CompareMode::Pinned => self.pinned.as_ref(),
            CompareMode::Physical => self.physical.as_ref(),
        };
        if let Some(f) = a {
            let img = show(f);
            set_tex(ctx, &mut self.a_tex, "preview-a", img);
        } else {
            self.a_tex = None;
        }
    }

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
        self.fit_window(&ctx);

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
                || self.plot_tex.contains_key(&PlotSlot::Azimuthal)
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

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if self.dialog.is_some() {
            return;
        }
        let typing = ctx.egui_wants_keyboard_input();
        let cmd = |k: Key| KeyboardShortcut::new(Modifiers::COMMAND, k);
        let cmd_shift = |k: Key| KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, k);
        let consume = |s: KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(&s));
        if consume(cmd_shift(Key::S)) {
            self.dialog = Some(Dialog::SaveAs(self.suggest_path(), None));
        }
        if consume(cmd(Key::S)) {
            self.file_save();
        }
        if consume(cmd(Key::O)) {
            self.dialog = Some(Dialog::Open(self.open_dir_hint()));
        }
        if consume(cmd(Key::N)) {
            self.file_new();
        }
        if typing {
            return; // text fields keep their own undo, copy and paste
        }
        if consume(cmd_shift(Key::Z)) || consume(cmd(Key::Y)) {
            self.state.redo();
        }
        if consume(cmd(Key::Z)) {
            self.state.undo();
        }
        if consume(cmd(Key::D)) {
            let sel = self.state.selection.clone();
            self.state.duplicate(&sel);
        }
        let (copy, paste, delete) = ctx.input(|i| {
            let copy = i
                .events
                .iter()
                .any(|e| matches!(e, egui::Event::Copy | egui::Event::Cut))
                || i.key_pressed(Key::C) && i.modifiers.command;
            let paste = i.events.iter().any(|e| matches!(e, egui::Event::Paste(_)))
                || i.key_pressed(Key::V) && i.modifiers.command;
            let delete = i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace);
            (copy, paste, delete)
        });
        if copy {
            let sel = self.state.selection.clone();
            self.state.copy(&sel);
        }
        if paste {
            self.state.paste([40.0, 40.0]);
        }
        if delete {
            let sel = self.state.selection.clone();
            self.state.delete_nodes(&sel);
        }
    }

    fn open_dir_hint(&self) -> String {
        let d = self.state.base_dir();
        let mut s = d.display().to_string();
        if !s.ends_with('/') {
            s.push('/');
        }
        s
    }

    fn menu_bar(&mut self, ui: &mut Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New").clicked() {
                    self.file_new();
                    ui.close();
                }
                if ui.button("Open…").clicked() {
                    self.dialog = Some(Dialog::Open(self.open_dir_hint()));
                    ui.close();
                }
                ui.menu_button("Open recent", |ui| {
                    if self.config.recent.is_empty() {
                        ui.label("(none yet)");
                    }
                    for p in self.config.recent.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.file_open(&p);
                            ui.close();
                        }
                    }
                });
                ui.separator();
                if ui.button("Save").clicked() {
                    self.file_save();
                    ui.close();
                }
                if ui.button("Save as…").clicked() {
                    self.dialog = Some(Dialog::SaveAs(self.suggest_path(), None));
                    ui.close();
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    self.request_quit();
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                let undo = self.state.undo_label().map(|l| format!("Undo {l}"));
                if ui
                    .add_enabled(
                        undo.is_some(),
                        egui::Button::new(undo.unwrap_or("Undo".into())),
                    )
                    .clicked()
                {
                    self.state.undo();
                    ui.close();
                }
                let redo = self.state.redo_label().map(|l| format!("Redo {l}"));
                if ui
                    .add_enabled(
                        redo.is_some(),
                        egui::Button::new(redo.unwrap_or("Redo".into())),
                    )
                    .clicked()
                {
                    self.state.redo();
                    ui.close();
                }
                ui.separator();
                let sel = self.state.selection.clone();
                let has_sel = !sel.is_empty();
                if ui.add_enabled(has_sel, egui::Button::new("Copy")).clicked() {
                    self.state.copy(&sel);
                    ui.close();
                }
                let can_paste = !self.state.clipboard.nodes.is_empty();
                if ui
                    .add_enabled(can_paste, egui::Button::new("Paste"))
                    .clicked()
                {
                    self.state.paste([40.0, 40.0]);
                    ui.close();
                }
                if ui
                    .add_enabled(has_sel, egui::Button::new("Duplicate"))
                    .clicked()
                {
                    self.state.duplicate(&sel);
                    ui.close();
                }
                if ui
                    .add_enabled(has_sel, egui::Button::new("Delete"))
                    .clicked()
                {
                    self.state.delete_nodes(&sel);
                    ui.close();
                }
                ui.separator();
                if ui.button("Tidy layout").clicked() {
                    self.state.tidy();
                    self.canvas.fit_view();
                    ui.close();
                }
                if ui.button("Fit graph to view").clicked() {
                    self.canvas.fit_view();
                    ui.close();
                }
            });
            ui.menu_button("Fit", |ui| self.fit_menu(ui));
            ui.separator();
            let mut name = self.state.doc.name.clone();
            ui.label("Material");
            if ui
                .add(egui::TextEdit::singleline(&mut name).desired_width(160.0))
                .changed()
            {
                self.state.set_name(&name);
            }
        });
    }

    fn status_bar(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            let n = self.state.diagnostics.len();
            if n == 0 {
                ui.colored_label(Color32::from_rgb(120, 200, 120), "✔ compiles");
            } else {
                ui.colored_label(ERROR_COLOR, format!("⚠ {n} error(s)"))
                    .on_hover_text(
                        self.state
                            .diagnostics
                            .iter()
                            .map(|d| d.to_string())
                            .collect::<Vec<_>>()
                            .join("\n"),
                    );
            }
            ui.separator();
            ui.label(&self.state.status);
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if let Some(f) = &self.live {
                    ui.label(
                        RichText::new(format!(
                            "preview {}×{} pass {}{} · first image {:.0} ms",
                            f.width,
                            f.height,
                            f.pass,
                            if f.final_pass { " (final)" } else { "" },
                            self.first_image_latencies_ms()
                                .last()
                                .copied()
                                .unwrap_or(f.latency_ms)
                        ))
                        .weak(),
                    );
                }
                ui.label(
                    RichText::new(format!(
                        "UI worst {:.1} ms",
                        self.frame_stats.worst_while_rendering_ms.max(0.0)
                    ))
                    .weak(),
                );
            });
        });
    }

    fn left_panel(&mut self, ui: &mut Ui) {
        ui.heading("Nodes");
        ui.add(
            egui::TextEdit::singleline(&mut self.palette_filter)
                .hint_text("search nodes…")
                .desired_width(f32::INFINITY),
        );
        let filter = self.palette_filter.clone();
        let center = self.canvas_center();
        egui::ScrollArea::vertical()
            .id_salt("palette-scroll")
            .max_height(ui.available_height() * 0.45)
            .show(ui, |ui| {
                for (cat, types) in palette_groups(&filter) {
                    egui::CollapsingHeader::new(RichText::new(cat).strong())
                        .default_open(true)
                        .show(ui, |ui| {
                            ui.horizontal_wrapped(|ui| {
                                for t in types {
                                    let b = ui.button(pretty_kind(t.name)).on_hover_text(t.doc);
                                    if b.clicked() {
                                        let n = self.state.doc.nodes.len() as f32;
                                        let pos = [
                                            center[0] + 20.0 * (n % 8.0),
                                            center[1] + 20.0 * (n % 8.0),
                                        ];
                                        let _ = self.state.add_node(t.name, pos);
                                    }
                                }
                            });
                        });
                }
            });
        ui.separator();
        self.inspector(ui);
    }

    fn canvas_center(&self) -> [f32; 2] {
        let ps = self.canvas.positions();
        if ps.is_empty() {
            return [100.0, 100.0];
        }
        let n = ps.len() as f32;
        let (sx, sy) = ps
            .values()
            .fold((0.0, 0.0), |a, p| (a.0 + p[0], a.1 + p[1]));
        [sx / n + 60.0, sy / n + 60.0]
    }

    fn inspector(&mut self, ui: &mut Ui) {
        ui.heading("Inspector");
        let Some(id) = self.state.selection.iter().next().cloned() else {
            ui.label(RichText::new("Select a node to edit all its inputs here.").weak());
            return;
        };
        let Some(kind) = self.state.node(&id).map(|n| n.kind.clone()) else {
            return;
        };
        ui.label(RichText::new(format!("{} · {}", pretty_kind(&kind), id)).strong());
        let Some(t) = tress_graph::registry::find(&kind) else {
            ui.colored_label(ERROR_COLOR, format!("unknown node type `{kind}`"));
            return;
        };
        ui.label(RichText::new(t.doc).weak().small());
        for d in self
            .state
            .node_diagnostics(&id)
            .filter(|d| d.input.is_none())
        {
            ui.colored_label(ERROR_COLOR, format!("⚠ {}", d.message));
        }
        egui::ScrollArea::vertical()
            .id_salt("inspector-scroll")
            .show(ui, |ui| {
                ui.spacing_mut().slider_width = 110.0;
                for def in t.inputs {
                    let linked = widgets::is_linked(&self.state, &id, def.name);
                    ui.horizontal(|ui| {
                        if linked {
                            let from =
                                match self.state.node(&id).and_then(|n| n.inputs.get(def.name)) {
                                    Some(tress_graph::InputValue::Link { from, .. }) => {
                                        from.clone()
                                    }
                                    _ => String::new(),
                                };
                            ui.label(format!("{} ← {from}", def.name));
                            if ui.small_button("unlink").clicked() {
                                self.state.disconnect(&id, def.name);
                            }
                        } else if def.ty.accepts_literal() {
                            widgets::input_widget(ui, &mut self.state, &id, def, true);
                            let set = self
                                .state
                                .node(&id)
                                .is_some_and(|n| n.inputs.contains_key(def.name));
                            if set
                                && ui
                                    .small_button("↺")
                                    .on_hover_text("back to the default")
                                    .clicked()
                            {
                                self.state.set_input(&id, def.name, None, false);
                            }
                        } else {
                            ui.label(RichText::new(format!("{}: not connected", def.name)).weak());
                        }
                    });
                    widgets::input_errors(ui, &self.state, &id, def.name, true);
                }
            });
    }

    fn right_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.heading("Preview");
            if self.rendering {
                ui.spinner();
            }
        });
        self.preview_image(ui);
        self.preview_controls(ui);
        ui.separator();
        self.plot_panel(ui);
    }

    fn preview_image(&mut self, ui: &mut Ui) {
        let side = ui.available_width().min(340.0);
        let (rect, resp) =
            ui.allocate_exact_size(egui::vec2(side, side), egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 4.0, Color32::from_rgb(38, 38, 42));
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        match (&self.live_tex, &self.a_tex) {
            (Some(b), Some(a)) => {
                if resp.dragged() || resp.clicked() {
                    if let Some(p) = resp.interact_pointer_pos() {
                        self.view.wipe = ((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0);
                    }
                }
                let x = rect.left() + rect.width() * self.view.wipe;
                let left = egui::Rect::from_min_max(rect.min, egui::pos2(x, rect.bottom()));
                let right = egui::Rect::from_min_max(egui::pos2(x, rect.top()), rect.max);
                let u = self.view.wipe;
                painter.image(
                    a.id(),
                    left,
                    egui::Rect::from_min_max(uv.min, egui::pos2(u, 1.0)),
                    Color32::WHITE,
                );
                painter.image(
                    b.id(),
                    right,
                    egui::Rect::from_min_max(egui::pos2(u, 0.0), uv.max),
                    Color32::WHITE,
                );
                painter.line_segment(
                    [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                    egui::Stroke::new(1.5, Color32::WHITE),
                );
                let a_name = if self.view.compare == CompareMode::Pinned {
                    "A: pinned"
                } else {
                    "A: physical"
                };
                painter.text(
                    rect.left_top() + egui::vec2(6.0, 4.0),
                    egui::Align2::LEFT_TOP,
                    a_name,
                    egui::FontId::proportional(12.0),
                    Color32::WHITE,
                );
                painter.text(
                    rect.right_top() + egui::vec2(-6.0, 4.0),
                    egui::Align2::RIGHT_TOP,
                    "B: live",
                    egui::FontId::proportional(12.0),
                    Color32::WHITE,
                );
            }
            (Some(b), None) => {
                painter.image(b.id(), rect, uv, Color32::WHITE);
            }
            _ => {}
        }
        if let Some(e) = &self.preview_error {
            painter.rect_filled(rect, 4.0, Color32::from_black_alpha(170));
            let galley = painter.layout(
                format!("Preview unavailable:\n{e}"),
                egui::FontId::proportional(12.0),
                ERROR_COLOR,
                rect.width() - 16.0,
            );
            painter.galley(rect.left_top() + egui::vec2(8.0, 8.0), galley, ERROR_COLOR);
        } else if self.live_tex.is_none() {
            let msg = if self.opts.preview {
                "rendering…"
            } else {
                "preview off"
            };
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                msg,
                egui::FontId::proportional(14.0),
                Color32::GRAY,
            );
        }
    }

    fn preview_controls(&mut self, ui: &mut Ui) {
        egui::Grid::new("preview-controls")
            .num_columns(2)
            .spacing([8.0, 4.0])
            .show(ui, |ui| {
                ui.label("Lights");
                egui::ComboBox::from_id_salt("light-preset")
                    .selected_text(self.preview_settings.light_preset.as_str())
                    .show_ui(ui, |ui| {
                        for p in preview::LIGHT_PRESETS {
                            ui.selectable_value(
                                &mut self.preview_settings.light_preset,
                                p.to_string(),
                                p,
                            );
                        }
                    });
                ui.end_row();
                ui.label("Hair");
                ui.horizontal(|ui| {
                    egui::ComboBox::from_id_salt("hair-style")
                        .selected_text(self.preview_settings.style.as_str())
                        .show_ui(ui, |ui| {
                            for s in preview::STYLES {
                                ui.selectable_value(
                                    &mut self.preview_settings.style,
                                    s.to_string(),
                                    s,
                                );
                            }
                        });
                    egui::ComboBox::from_id_salt("hair-strands")
                        .selected_text(format!("{} strands", self.preview_settings.strands))
                        .show_ui(ui, |ui| {
                            for n in [2_000usize, 5_000, 10_000, 20_000, 50_000] {
                                ui.selectable_value(
                                    &mut self.preview_settings.strands,
                                    n,
                                    format!("{n} strands"),
                                );
                            }
                        });
                });
                ui.end_row();
                ui.label("Orbit");
                // The orbit slider re-renders on release, not on every drag step.
                let mut orbit = self.preview_settings.orbit_deg;
                let r = ui.add(egui::Slider::new(&mut orbit, -180.0..=180.0).suffix("°"));
                if r.changed() {
                    self.preview_settings.orbit_deg = orbit;
                }
                ui.end_row();
                ui.label("AOV");
                egui::ComboBox::from_id_salt("aov")
                    .selected_text(self.view.aov.as_str())
                    .show_ui(ui, |ui| {
                        for a in preview::AOVS {
                            ui.selectable_value(&mut self.view.aov, a.to_string(), a);
                        }
                    });
                ui.end_row();
                ui.label("Lobes");
                ui.horizontal(|ui| {
                    let names = ["R", "TT", "TRT", "G", "BS", "FS"];
                    for (k, n) in names.iter().enumerate() {
                        let on = self.view.lobe_on[k];
                        let r = ui.selectable_label(on, *n).on_hover_text(
                            "click: mute/unmute · shift-click: solo · double-click: all on",
                        );
                        if r.double_clicked() {
                            self.view.lobe_on = [true; 6];
                        } else if r.clicked() {
                            if ui.input(|i| i.modifiers.shift) {
                                self.view.lobe_on = [false; 6];
                                self.view.lobe_on[k] = true;
                            } else {
                                self.view.lobe_on[k] = !on;
                            }
                        }
                    }
                });
                ui.end_row();
                ui.label("Exposure");
                ui.add(egui::Slider::new(&mut self.view.exposure_stops, -4.0..=4.0).suffix(" EV"));
                ui.end_row();
                ui.label("A/B");
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.view.compare, CompareMode::Off, "off");
                    ui.selectable_value(&mut self.view.compare, CompareMode::Pinned, "pinned");
                    ui.add_enabled_ui(self.view.physical_graph.is_some(), |ui| {
                        ui.selectable_value(
                            &mut self.view.compare,
                            CompareMode::Physical,
                            "physical",
                        )
                        .on_hover_text(
                            self.view
                                .physical_graph
                                .as_ref()
                                .map(|p| format!("compare against {}", p.display()))
                                .unwrap_or_else(|| "no physical graph found".into()),
                        );
                    });
                    if ui
                        .button("📌 Pin A")
                        .on_hover_text("pin the current image as A")
                        .clicked()
                    {
                        self.pinned = self.live.clone();
                        self.view.compare = CompareMode::Pinned;
                        self.view_key = None;
                    }
                });
                ui.end_row();
            });
    }

    fn plot_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.heading("Lobes");
            ui.selectable_value(&mut self.view.plot, PlotSlot::Azimuthal, "azimuthal");
            ui.selectable_value(&mut self.view.plot, PlotSlot::Longitudinal, "longitudinal");
        });
        ui.add(
            egui::Slider::new(&mut self.view.theta_i_deg, -80.0..=80.0)
                .text("θi")
                .suffix("°"),
        );
        let slot = self.view.plot.clone();
        if let Some(t) = self.plot_tex.get(&slot) {
            let avail = ui.available_size();
            let s = t.size_vec2();
            let k = (avail.x / s.x).min(avail.y / s.y).max(0.1);
            ui.add(egui::Image::new(t).fit_to_exact_size(s * k));
        } else if let Some(e) = self.plot_errors.get(&slot) {
            ui.colored_label(ERROR_COLOR, format!("no plot: {e}"));
        } else if self.opts.plots {
            ui.label(RichText::new("plotting…").weak());
        }
    }

    fn canvas_ui(&mut self, ui: &mut Ui) {
        self.canvas.sync(&self.state);
        let style = SnarlStyle {
            collapsible: Some(true),
            ..SnarlStyle::new()
        };
        let canvas_id = egui::Id::new("tress-canvas");
        let widget = SnarlWidget::new().id(canvas_id).style(style);
        // Fit the view to the graph after opening (or when asked): the canvas's own first
        // placement counts node positions only, so it cut off the nodes on the right.
        self.canvas_rect = ui.available_rect_before_wrap();
        let set_view = if self.canvas.fit_pending {
            let screen = self.canvas_rect.shrink(4.0);
            let bounds = self.canvas.graph_bounds();
            // Done once every node is measured and neither the nodes nor the panels change
            // size any more (the first frames lay out the side panels, a node reaches its
            // size over two frames, and the canvas may draw a frame twice); after 12 frames
            // at most, so a view that never settles is not locked.
            let this = bounds.map(|(g, _)| (screen, g));
            let settled = match bounds {
                None => true,
                Some((_, measured)) => measured && self.canvas.fit_last == this,
            };
            self.canvas.fit_last = this;
            self.canvas.fit_frames += 1;
            self.canvas.fit_pending = !settled && self.canvas.fit_frames < 12;
            bounds.map(|(g, _)| canvas::fit_transform(g, screen))
        } else {
            None
        };
        let mut viewer = Viewer {
            state: &mut self.state,
            swatches: &self.swatches,
            actions: Vec::new(),
            node_sizes: &mut self.canvas.node_sizes,
            set_view,
        };
        widget.show(&mut self.canvas.snarl, &mut viewer, ui);
        let actions = std::mem::take(&mut viewer.actions);
        self.canvas_to_screen = ui
            .ctx()
            .layer_transform_to_global(egui::LayerId::new(ui.layer_id().order, canvas_id))
            .unwrap_or_default();
        // Selection: take the canvas's when it changed there.
        let sel = widget.get_selected_nodes(ui);
        if sel != self.snarl_selection {
            self.snarl_selection = sel.clone();
            self.state.selection = sel
                .iter()
                .filter_map(|n| self.canvas.doc_id(*n).map(str::to_string))
                .collect();
        }
        let dragging = ui.input(|i| i.pointer.any_down());
        self.canvas.push_positions(&mut self.state, dragging);
        for a in actions {
            self.apply_action(a);
        }
        self.canvas.sync(&self.state);
    }

    /// Carries out a canvas action (menus, dropped wires).
    pub fn apply_action(&mut self, a: CanvasAction) {
        match a {
            CanvasAction::Add(kind, pos) => {
                let _ = self.state.add_node(&kind, pos);
            }
            CanvasAction::AddConnected(kind, pos, from) => {
                if let Ok(id) = self.state.add_node(&kind, pos) {
                    connect_dropped(&mut self.state, &id, &from);
                }
            }
            CanvasAction::Delete(ids) => self.state.delete_nodes(&ids),
            CanvasAction::Duplicate(ids) => {
                self.state.duplicate(&ids);
            }
            CanvasAction::Copy(ids) => self.state.copy(&ids),
            CanvasAction::Paste(pos) => {
                let origin = self
                    .state
                    .clipboard
                    .positions
                    .first()
                    .copied()
                    .unwrap_or([0.0, 0.0]);
                self.state.paste([pos[0] - origin[0], pos[1] - origin[1]]);
            }
        }
    }

    fn dialogs(&mut self, ctx: &egui::Context) {
        let Some(d) = self.dialog.clone() else {
            return;
        };
        let mut next: Option<Option<Dialog>> = None;
        egui::Modal::new(egui::Id::new("tress-dialog")).show(ctx, |ui| {
            ui.set_max_width(560.0);
            match d {
                Dialog::Error(msg) => {
                    ui.heading("Something went wrong");
                    ui.colored_label(ERROR_COLOR, &msg);
                    if ui.button("OK").clicked() {
                        next = Some(None);
                    }
                }
                Dialog::Unsaved(p) => {
                    ui.heading("Unsaved changes");
                    ui.label(format!(
                        "Save the changes to {} first?",
                        self.state
                            .path
                            .as_ref()
                            .map_or("the new material".into(), |p| p.display().to_string())
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Save").clicked() {
                            if self.state.path.is_some() {
                                if self.file_save() {
                                    self.carry_out(p.clone());
                                    next = Some(
                                        self.dialog
                                            .take()
                                            .filter(|d| matches!(d, Dialog::Error(_))),
                                    );
                                } else {
                                    next = Some(self.dialog.clone());
                                }
                            } else {
                                next = Some(Some(Dialog::SaveAs(
                                    self.suggest_path(),
                                    Some(p.clone()),
                                )));
                            }
                        }
                        if ui.button("Don't save").clicked() {
                            next = Some(None);
                            self.carry_out(p.clone());
                            if let Some(Dialog::Error(e)) = &self.dialog {
                                next = Some(Some(Dialog::Error(e.clone())));
                            }
                        }
                        if ui.button("Cancel").clicked() {
                            next = Some(None);
                        }
                    });
                }
                Dialog::Recovery(r) => {
                    ui.heading("Recover unsaved changes?");
                    ui.label(format!(
                        "The editor stopped with unsaved changes{}. Take them back?",
                        r.path
                            .as_ref()
                            .map(|p| format!(" to {}", p.display()))
                            .unwrap_or_default()
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Recover").clicked() {
                            next = Some(None);
                            self.recover(&r);
                            if let Some(Dialog::Error(e)) = &self.dialog {
                                next = Some(Some(Dialog::Error(e.clone())));
                            }
                        }
                        if ui.button("Discard").clicked() {
                            if let Some(dir) = &self.opts.config_dir {
                                Recovery::clear(dir);
                            }
                            next = Some(None);
                        }
                    });
                }
                Dialog::Open(mut path) => {
                    ui.heading("Open graph");
                    let r = ui.add(egui::TextEdit::singleline(&mut path).desired_width(520.0));
                    let enter = r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
                    file_list(ui, &mut path);
                    ui.horizontal(|ui| {
                        let go = ui.button("Open").clicked() || enter;
                        if ui.button("Cancel").clicked() {
                            next = Some(None);
                        } else if go && Path::new(&path).is_file() {
                            next = Some(None);
                            self.dialog = None;
                            self.file_open(Path::new(&path));
                            if self.dialog.is_some() {
                                next = Some(self.dialog.clone());
                            }
                        } else {
                            next = Some(Some(Dialog::Open(path.clone())));
                        }
                    });
                }
                Dialog::SaveAs(mut path, then) => {
                    ui.heading("Save graph as");
                    let r = ui.add(egui::TextEdit::singleline(&mut path).desired_width(520.0));
                    let enter = r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
                    file_list(ui, &mut path);
                    ui.horizontal(|ui| {
                        let go = ui.button("Save").clicked() || enter;
                        if ui.button("Cancel").clicked() {
                            next = Some(None);
                        } else if go && !path.trim().is_empty() {
                            self.dialog = None;
                            if self.save_to(Path::new(path.trim())) {
                                next = Some(None);
                                if let Some(p) = then.clone() {
                                    self.carry_out(p);
                                    next = Some(self.dialog.clone());
                                }
                            } else {
                                next = Some(self.dialog.clone());
                            }
                        } else {
                            next = Some(Some(Dialog::SaveAs(path.clone(), then.clone())));
                        }
                    });
                }
            }
        });
        if let Some(n) = next {
            self.dialog = n;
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

/// The JSON files next to the typed path (click to pick), and its parent folder.
fn file_list(ui: &mut Ui, path: &mut String) {
    let p = PathBuf::from(path.as_str());
    let dir = if path.ends_with('/') || p.is_dir() {
        p.clone()
    } else {
        p.parent().map(Path::to_path_buf).unwrap_or_default()
    };
    let dir = if dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        dir
    };
    let mut entries: Vec<(bool, PathBuf)> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| (e.path().is_dir(), e.path()))
                .filter(|(d, p)| *d || p.extension().is_some_and(|x| x == "json"))
                .collect()
        })
        .unwrap_or_default();
    entries.sort();
    egui::ScrollArea::vertical()
        .id_salt("file-list")
        .max_height(240.0)
        .show(ui, |ui| {
            if let Some(parent) = dir.parent() {
                if ui.selectable_label(false, "📁 ..").clicked() {
                    *path = format!("{}/", parent.display());
                }
            }
            for (is_dir, e) in entries
                .iter()
                .rev()
                .filter(|e| e.0)
                .chain(entries.iter().filter(|e| !e.0))
            {
                let name = e
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let label = if *is_dir {
                    format!("📁 {name}")
                } else {
                    name
                };
                if ui
                    .selectable_label(e.display().to_string() == *path, label)
                    .clicked()
                {
                    *path = if *is_dir {
                        format!("{}/", e.display())
                    } else {
                        e.display().to_string()
                    };
                }
            }
        });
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
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        out.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    std::fs::write(&tmp, &png).map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, out).map_err(|e| e.to_string())
}

/// Unused-set helper for callers that want to act on a single node.
pub fn one(id: &str) -> BTreeSet<String> {
    [id.to_string()].into()
}
