//! File → Export render… and Export plot…: the preview's scene, groom and material rendered
//! at a chosen size and samples on a background thread (with progress and cancel), written
//! atomically through tress-render's own writers (PNG: the beauty, sRGB; EXR: every AOV as
//! the CLI writes it); and the panel's current plot drawn again at print size as a PNG.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use egui::{Context, Id};

use super::{CompareMode, EditorApp};
use crate::plots::PlotSlot;
use crate::preview::PreviewSettings;

/// The image sizes Export render… offers, pixels per side.
pub const EXPORT_SIZES: [u32; 4] = [256, 512, 1024, 2048];

/// The file kind of an exported render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderFormat {
    /// 8-bit sRGB beauty.
    Png,
    /// Linear float, every AOV (tress-render's multi-channel EXR).
    Exr,
}

impl RenderFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            RenderFormat::Png => "png",
            RenderFormat::Exr => "exr",
        }
    }
}

/// What the render export is asked to do: the whole render in one value, so the job does not
/// look at the app again.
#[derive(Clone)]
pub struct RenderJobSpec {
    /// The material graph.
    pub doc: tress_graph::Document,
    /// Folder its relative paths resolve against.
    pub base_dir: PathBuf,
    /// The preview's scene, groom and camera.
    pub preview: PreviewSettings,
    /// Image side, pixels.
    pub size: u32,
    /// Samples per pixel.
    pub samples: u32,
    /// PNG or EXR.
    pub format: RenderFormat,
    /// Where to write.
    pub path: PathBuf,
}

/// A running export: its cancel flag, progress (f32 bits, 0..1) and thread.
pub struct RenderJob {
    cancel: Arc<AtomicBool>,
    progress: Arc<AtomicU32>,
    thread: Option<JoinHandle<Result<PathBuf, String>>>,
}

impl RenderJob {
    /// Starts rendering `spec` on its own thread; `wake` is called as it progresses.
    pub fn start(spec: RenderJobSpec, wake: impl Fn() + Send + Sync + 'static) -> RenderJob {
        let cancel = Arc::new(AtomicBool::new(false));
        let progress = Arc::new(AtomicU32::new(0f32.to_bits()));
        let (c, p) = (cancel.clone(), progress.clone());
        let thread = std::thread::Builder::new()
            .name("tress-export-render".into())
            .spawn(move || {
                let r = run(&spec, &c, &|f| {
                    p.store(f.to_bits(), Ordering::Relaxed);
                    wake();
                });
                wake();
                r
            })
            .ok();
        RenderJob {
            cancel,
            progress,
            thread,
        }
    }

    /// The fraction done, 0..1.
    pub fn progress(&self) -> f32 {
        f32::from_bits(self.progress.load(Ordering::Relaxed))
    }

    /// Asks the render to stop (nothing is written).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The result once the thread has ended: the file written, or why not.
    pub fn finished(&mut self) -> Option<Result<PathBuf, String>> {
        if !self.thread.as_ref()?.is_finished() {
            return None;
        }
        let t = self.thread.take()?;
        Some(
            t.join()
                .unwrap_or_else(|_| Err("the render thread failed".into())),
        )
    }
}

impl Drop for RenderJob {
    fn drop(&mut self) {
        self.cancel();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Renders and writes one export; `Err` is the message shown in the window ("cancelled"
/// when cancelled: nothing is written then, the writers are atomic and run after the render).
pub fn run(
    spec: &RenderJobSpec,
    cancel: &AtomicBool,
    progress: &(dyn Fn(f32) + Sync),
) -> Result<PathBuf, String> {
    let compiled = tress_graph::compile(&spec.doc, &spec.base_dir).map_err(|d| d.to_string())?;
    let hair = crate::render_glue::PreviewHair::new(&spec.preview)?;
    let scene = crate::preview_scene::SceneCache::default().scene(
        &spec.preview,
        hair.bounds,
        hair.groom.head,
    )?;
    let settings = tress_render::RenderSettings {
        width: spec.size,
        height: spec.size,
        samples: spec.samples,
        threads: 0,
        seed: 0,
        exposure: 0.0,
    };
    let aovs = match tress_render::render(
        &scene,
        &hair.groom.strands,
        &compiled,
        &settings,
        progress,
        cancel,
    ) {
        Ok(a) => a,
        Err(tress_render::RenderError::Cancelled) => return Err("cancelled".into()),
        Err(e) => return Err(e.to_string()),
    };
    if cancel.load(Ordering::Relaxed) {
        return Err("cancelled".into());
    }
    let written = match spec.format {
        RenderFormat::Png => tress_render::write_png_atomic(&spec.path, &aovs, "beauty", 0.0),
        RenderFormat::Exr => {
            let info = tress_render::ExrInfo {
                graph: spec.doc.name.clone(),
                // OpenEXR text attributes are Latin-1: this one is plain ASCII.
                command: format!(
                    "tress-editor: File > Export render, {0}x{0}, {1} samples",
                    spec.size, spec.samples
                ),
                settings_hash: settings_hash(spec),
                tile: None,
                full_size: (spec.size, spec.size),
                y0: 0,
            };
            tress_render::write_exr_atomic(&spec.path, &aovs, &info)
        }
    };
    written.map_err(|e| e.to_string())?;
    Ok(spec.path.clone())
}

/// A hash of what the pixels depend on (FNV-1a of the material, the preview settings and the
/// image settings), hex, for the EXR's `tress/settingsHash`.
fn settings_hash(spec: &RenderJobSpec) -> String {
    let text = format!(
        "{}|{:?}|{}|{}",
        crate::plots::material_key(&spec.doc),
        spec.preview,
        spec.size,
        spec.samples
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The panel plot `slot` of `doc` at `theta_i_deg` (with `compare`, the A/B physical graph and
/// its folder, on the same axes), drawn at `width`×`height`, as PNG bytes.
pub fn plot_png(
    doc: &tress_graph::Document,
    base_dir: &Path,
    compare: Option<(&tress_graph::Document, &Path)>,
    slot: &PlotSlot,
    theta_i_deg: f32,
    (width, height): (u32, u32),
) -> Result<Vec<u8>, String> {
    let kind = match slot {
        PlotSlot::Longitudinal => tress_plot::PlotKind::Longitudinal,
        PlotSlot::Heatmap => tress_plot::PlotKind::Heatmap,
        PlotSlot::Dual => tress_plot::PlotKind::Dual,
        _ => tress_plot::PlotKind::Azimuthal,
    };
    let m = crate::plots::material_of(doc, base_dir)?;
    let mut opts = tress_plot::PlotOptions::new(kind, width, height);
    opts.theta_i_deg = theta_i_deg;
    opts.show_sum = kind == tress_plot::PlotKind::Azimuthal;
    let c = compare
        .map(|(d, dir)| crate::plots::material_of(d, dir).map(|m| crate::plots::plot_material(&m)))
        .transpose()?;
    tress_plot::plot_png(&crate::plots::plot_material(&m), c.as_ref(), &opts)
        .map_err(|e| e.to_string())
}

/// What the export window shows between frames (the job itself is on the app).
#[derive(Default)]
pub struct RenderExportUi {
    /// Whether the window is open.
    pub open: bool,
    /// The output path being typed.
    pub path: String,
    /// Image side, pixels (one of [`EXPORT_SIZES`]).
    pub size: u32,
    /// Samples per pixel.
    pub samples: u32,
    /// PNG or EXR.
    pub format: Option<RenderFormat>,
    /// The running render.
    pub job: Option<RenderJob>,
    /// The last outcome: the file written, or the error.
    pub result: Option<Result<String, String>>,
    /// The last plot export's outcome.
    pub plot_result: Option<Result<String, String>>,
}

fn plot_id() -> Id {
    Id::new("tress-export-plot-path")
}

impl EditorApp {
    fn export_stem(&self) -> String {
        self.state
            .path
            .as_ref()
            .and_then(|p| p.file_stem())
            .map_or("render".to_string(), |s| s.to_string_lossy().to_string())
    }

    /// Opens the Export render window with a path beside the graph and the preview's samples.
    pub fn open_render_export(&mut self) {
        let e = &mut self.render_export;
        e.open = true;
        let format = e.format.unwrap_or(RenderFormat::Exr);
        e.format = Some(format);
        if e.size == 0 {
            e.size = 1024;
        }
        if e.samples == 0 {
            e.samples = 4;
        }
        if e.path.is_empty() {
            let stem = self.export_stem();
            let p = self
                .state
                .base_dir()
                .join(format!("{stem}.{}", format.extension()));
            self.render_export.path = p.display().to_string();
        }
    }

    /// Starts the export render of the window's settings (replacing a running one).
    pub fn start_render_export(&mut self, ctx: &Context) {
        let e = &mut self.render_export;
        let spec = RenderJobSpec {
            doc: self.state.doc.clone(),
            base_dir: self.state.base_dir(),
            preview: self.preview_settings.clone(),
            size: e.size.max(16),
            samples: e.samples.max(1),
            format: e.format.unwrap_or(RenderFormat::Exr),
            path: PathBuf::from(e.path.trim()),
        };
        e.result = None;
        let c = ctx.clone();
        e.job = Some(RenderJob::start(spec, move || c.request_repaint()));
    }

    /// Writes the plot panel's current plot (with the A/B physical graph when the panel shows
    /// it) as a PNG at `path` (960×720), atomically.
    pub fn export_plot(&mut self, path: &Path) -> Result<(), String> {
        let physical = match (&self.view.compare, &self.view.physical_graph) {
            (CompareMode::Physical, Some(p)) => Some((
                tress_graph::load_file(p).map_err(|e| e.to_string())?,
                p.parent().map(Path::to_path_buf).unwrap_or_default(),
            )),
            _ => None,
        };
        let bytes = plot_png(
            &self.state.doc,
            &self.state.base_dir(),
            physical.as_ref().map(|(d, dir)| (d, dir.as_path())),
            &self.view.plot,
            self.view.theta_i_deg,
            (960, 720),
        )?;
        tress_io::write_atomic(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The File menu's entries of this module.
    pub(super) fn render_export_menu(&mut self, ui: &mut egui::Ui) {
        if ui.button("Export render…").clicked() {
            self.open_render_export();
            ui.close();
        }
        if ui.button("Export plot…").clicked() {
            let stem = self.export_stem();
            let p = self.state.base_dir().join(format!("{stem}-plot.png"));
            ui.ctx()
                .data_mut(|d| d.insert_temp(plot_id(), p.display().to_string()));
            self.render_export.plot_result = None;
            ui.close();
        }
    }

    /// Draws the Export render and Export plot windows while open, and collects a finished job.
    pub(super) fn render_export_windows(&mut self, ctx: &Context) {
        if let Some(r) = self
            .render_export
            .job
            .as_mut()
            .and_then(RenderJob::finished)
        {
            self.render_export.job = None;
            self.render_export.result = Some(r.map(|p| p.display().to_string()));
        }
        if self.render_export.open {
            let mut open = true;
            let mut start = false;
            egui::Window::new("Export render")
                .open(&mut open)
                .collapsible(false)
                .show(ctx, |ui| {
                    let e = &mut self.render_export;
                    ui.horizontal(|ui| {
                        for f in [RenderFormat::Png, RenderFormat::Exr] {
                            let label = match f {
                                RenderFormat::Png => "PNG (beauty)",
                                RenderFormat::Exr => "EXR (all AOVs)",
                            };
                            if ui.radio(e.format == Some(f), label).clicked() && e.format != Some(f)
                            {
                                e.format = Some(f);
                                let p = PathBuf::from(e.path.trim());
                                e.path = p.with_extension(f.extension()).display().to_string();
                            }
                        }
                    });
                    ui.horizontal(|ui| {
                        ui.label("Size");
                        for s in EXPORT_SIZES {
                            ui.selectable_value(&mut e.size, s, format!("{s}²"));
                        }
                    });
                    ui.horizontal(|ui| {
                        ui.label("Samples");
                        ui.add(egui::DragValue::new(&mut e.samples).range(1..=64));
                    });
                    ui.add(egui::TextEdit::singleline(&mut e.path).desired_width(420.0));
                    match &e.job {
                        Some(job) => {
                            ui.horizontal(|ui| {
                                ui.add(
                                    egui::ProgressBar::new(job.progress())
                                        .desired_width(300.0)
                                        .show_percentage(),
                                );
                                if ui.button("Cancel").clicked() {
                                    job.cancel();
                                }
                            });
                        }
                        None => {
                            start = ui
                                .add_enabled(!e.path.trim().is_empty(), egui::Button::new("Render"))
                                .clicked();
                        }
                    }
                    match &e.result {
                        Some(Ok(p)) => {
                            ui.label(format!("wrote {p}"));
                        }
                        Some(Err(m)) => {
                            ui.colored_label(crate::widgets::ERROR_COLOR, m.as_str());
                        }
                        None => {}
                    }
                });
            if start {
                self.start_render_export(ctx);
            }
            if !open {
                self.render_export.open = false;
                if let Some(j) = &self.render_export.job {
                    j.cancel();
                }
            }
        }
        if let Some(mut path) = ctx.data(|d| d.get_temp::<String>(plot_id())) {
            let mut open = true;
            let mut go = false;
            egui::Window::new("Export plot")
                .open(&mut open)
                .collapsible(false)
                .show(ctx, |ui| {
                    ui.add(egui::TextEdit::singleline(&mut path).desired_width(420.0));
                    go = ui.button("Export PNG").clicked();
                    match &self.render_export.plot_result {
                        Some(Ok(p)) => {
                            ui.label(format!("wrote {p}"));
                        }
                        Some(Err(m)) => {
                            ui.colored_label(crate::widgets::ERROR_COLOR, m.as_str());
                        }
                        None => {}
                    }
                });
            if go {
                let p = PathBuf::from(path.trim());
                self.render_export.plot_result =
                    Some(self.export_plot(&p).map(|()| p.display().to_string()));
            }
            if open {
                ctx.data_mut(|d| d.insert_temp(plot_id(), path));
            } else {
                ctx.data_mut(|d| d.remove::<String>(plot_id()));
            }
        }
    }
}
