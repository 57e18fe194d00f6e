//! The editor's fit actions: "Fit to physical…" and "Fit to image…". Each runs on its own
//! thread (tress-fit), reports progress, can be cancelled, and its result is applied to the
//! document as one undoable edit: the lobe nodes' constant values replaced, links and
//! structure kept.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tress_fit::image::{ImageFitOptions, ImageTarget, TargetSpace, View};
use tress_graph::{Document, InputValue};
use tress_render::RenderSettings;
use tress_shading::afc::AfcParams;
use tress_shading::material::Material;

use crate::preview::PreviewSettings;
use crate::render_glue::PreviewHair;

/// What a fit job sends back.
#[derive(Debug)]
pub enum FitMessage {
    /// A one-line progress report.
    Progress(String),
    /// The fitted document and a summary, or why the fit failed.
    Done(Result<(Document, String), String>),
}

/// A fit running in the background.
pub struct FitJob {
    /// What is being fitted ("Fit to physical", "Fit to image"): the undo label.
    pub label: String,
    /// Raised to stop the fit (an image fit then delivers the best graph so far).
    pub cancel: Arc<AtomicBool>,
    rx: Receiver<FitMessage>,
    /// The last progress line.
    pub progress: String,
    /// The physical graph a physical fit fits to (the plots' overlay shows it after).
    pub physical: Option<PathBuf>,
}

impl FitJob {
    fn spawn(
        label: &str,
        wake: impl Fn() + Send + 'static,
        work: impl FnOnce(&AtomicBool, &dyn Fn(String)) -> Result<(Document, String), String>
            + Send
            + 'static,
    ) -> FitJob {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let c = cancel.clone();
        let wake = Arc::new(Mutex::new(wake));
        std::thread::spawn(move || {
            let send_progress = {
                let tx = tx.clone();
                let wake = wake.clone();
                move |s: String| {
                    let _ = tx.send(FitMessage::Progress(s));
                    if let Ok(w) = wake.lock() {
                        w();
                    }
                }
            };
            let r = work(&c, &send_progress);
            let _ = tx.send(FitMessage::Done(r));
            if let Ok(w) = wake.lock() {
                w();
            }
        });
        FitJob {
            label: label.into(),
            cancel,
            rx,
            progress: "starting…".into(),
            physical: None,
        }
    }

    /// Fits the AFC lobes of `doc` to the physical graph at `physical` (its output a
    /// constant `physical_hair`).
    pub fn physical(doc: Document, physical: PathBuf, wake: impl Fn() + Send + 'static) -> FitJob {
        let source = physical.clone();
        let mut job = FitJob::spawn("Fit to physical", wake, move |_, progress| {
            progress(format!("fitting to {}…", physical.display()));
            let params = physical_params(&physical)?;
            let fit = tress_fit::fit_physical(&params)
                .map_err(|e| format!("{}: cannot fit: {e}", physical.display()))?;
            let out = apply_afc(&doc, &fit.afc)?;
            Ok((
                out,
                format!(
                    "fitted to {}: relative L2 error {:.3} → {:.3}",
                    physical.display(),
                    fit.start_error.total,
                    fit.error.total
                ),
            ))
        });
        job.physical = Some(source);
        job
    }

    /// Fits the constant lobe inputs of `doc` to the image at `target`, rendered with the
    /// preview's groom, lights and camera at the preview's size, on one thread (the other
    /// cores stay with the UI and the preview).
    pub fn image(
        doc: Document,
        base_dir: PathBuf,
        target: PathBuf,
        settings: PreviewSettings,
        wake: impl Fn() + Send + 'static,
    ) -> FitJob {
        FitJob::spawn("Fit to image", wake, move |cancel, progress| {
            let target_img = read_target(&target)?;
            let params = tress_fit::image::select_params(&doc, None)?;
            let hair = PreviewHair::new(&settings)?;
            let scene = crate::render_glue::preview_scene(&settings, &hair)?;
            let rs = RenderSettings {
                width: settings.size,
                height: settings.size,
                samples: 2,
                threads: 1,
                seed: 0,
                exposure: 0.0,
            };
            let mut report = |p: &tress_fit::image::Progress| {
                progress(format!(
                    "iteration {}, RMSE {:.5} (start {:.5}), {:.0} s",
                    p.iteration,
                    p.best_rmse,
                    p.start_rmse,
                    p.elapsed.as_secs_f64()
                ))
            };
            let fit = tress_fit::image::fit_image(
                &doc,
                &base_dir,
                &View {
                    scene: &scene,
                    hair: &hair.groom.strands,
                    settings: &rs,
                },
                &target_img,
                &params,
                ImageFitOptions {
                    time_limit: Duration::from_secs(600),
                    cancel,
                    progress: &mut report,
                },
            )
            .map_err(|e| format!("{}: {e}", target.display()))?;
            Ok((
                fit.doc,
                format!(
                    "fitted to {}: RMSE {:.5} → {:.5}{}",
                    target.display(),
                    fit.start_rmse,
                    fit.rmse,
                    if fit.stopped {
                        " (stopped: best so far)"
                    } else {
                        ""
                    }
                ),
            ))
        })
    }

    /// The messages that arrived since the last call (progress updates `self.progress`).
    pub fn poll(&mut self) -> Option<Result<(Document, String), String>> {
        while let Ok(m) = self.rx.try_recv() {
            match m {
                FitMessage::Progress(s) => self.progress = s,
                FitMessage::Done(r) => return Some(r),
            }
        }
        None
    }
}

/// The physical fiber of a graph whose output is a constant `physical_hair`.
pub fn physical_params(path: &Path) -> Result<tress_shading::physical::PhysicalParams, String> {
    let c = tress_graph::compile_file(path).map_err(|d| d.to_string())?;
    match c.constant_material() {
        Some(Material::Physical { params, .. }) => Ok(*params),
        Some(Material::Afc(_)) => Err(format!(
            "{}: the graph's output is an AFC material, not physical_hair",
            path.display()
        )),
        None => Err(format!(
            "{}: the physical material varies per point; a fit needs constant inputs",
            path.display()
        )),
    }
}

/// `doc` with its lobe nodes' constant inputs set to `afc` (the first node of each lobe
/// type; linked inputs stay linked). A lobe the graph does not have is an error naming it.
pub fn apply_afc(doc: &Document, afc: &AfcParams) -> Result<Document, String> {
    let mut out = doc.clone();
    for (_, kind, inputs) in tress_fit::graphdoc::lobe_inputs(afc) {
        let Some(node) = out.nodes.iter_mut().find(|n| n.kind == kind) else {
            // Glints turned off by the fit need no node.
            if kind == "glints" && afc.glints.intensity == 0.0 {
                continue;
            }
            return Err(format!("the graph has no {kind} node to receive the fit"));
        };
        for (name, value) in inputs {
            if matches!(node.inputs.get(name), Some(InputValue::Link { .. })) {
                continue;
            }
            node.inputs.insert(name.to_string(), value);
        }
    }
    Ok(out)
}

/// Reads a target image: EXR linear, PNG sRGB.
fn read_target(path: &Path) -> Result<ImageTarget, String> {
    let fail = |e: String| format!("{}: cannot read the image: {e}", path.display());
    let exr = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let img = image::ImageReader::open(path)
        .map_err(|e| fail(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| fail(e.to_string()))?
        .decode()
        .map_err(|e| fail(e.to_string()))?;
    let (width, height) = (img.width(), img.height());
    let (pixels, space): (Vec<[f32; 3]>, _) = if exr {
        (
            img.to_rgb32f().pixels().map(|p| p.0).collect(),
            TargetSpace::Linear,
        )
    } else {
        (
            img.to_rgb8()
                .pixels()
                .map(|p| p.0.map(|v| v as f32 / 255.0))
                .collect(),
            TargetSpace::Srgb {
                exposure_stops: 0.0,
            },
        )
    };
    if pixels.iter().any(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(format!(
            "{}: the image has NaN or infinite pixels",
            path.display()
        ));
    }
    Ok(ImageTarget {
        width,
        height,
        pixels,
        space,
    })
}

/// The fit dialog's state: which action, the path typed, the running job.
#[derive(Default)]
pub struct FitUi {
    /// The open prompt: `Some((is_image, path))`.
    pub prompt: Option<(bool, String)>,
    /// The running fit.
    pub job: Option<FitJob>,
    /// The last result line.
    pub last: String,
}

impl crate::app::EditorApp {
    /// The Fit menu's entries (a few lines in the menu bar call this).
    pub fn fit_menu(&mut self, ui: &mut egui::Ui) {
        let idle = self.fit.job.is_none();
        if ui
            .add_enabled(idle, egui::Button::new("Fit to physical…"))
            .clicked()
        {
            self.fit.prompt = Some((false, String::new()));
            ui.close();
        }
        if ui
            .add_enabled(idle, egui::Button::new("Fit to image…"))
            .clicked()
        {
            self.fit.prompt = Some((true, String::new()));
            ui.close();
        }
    }

    /// Starts a fit of the current document (what the prompt's OK does; tests call it).
    pub fn start_fit(&mut self, image: bool, path: PathBuf, ctx: &egui::Context) {
        let doc = self.state.doc.clone();
        let c = ctx.clone();
        let wake = move || c.request_repaint();
        self.fit.job = Some(if image {
            FitJob::image(
                doc,
                self.state.base_dir(),
                path,
                self.preview_settings.clone(),
                wake,
            )
        } else {
            FitJob::physical(doc, path, wake)
        });
    }

    /// The fit prompt and progress window, and the result applied as one undoable edit.
    pub fn fit_window(&mut self, ctx: &egui::Context) {
        if let Some(job) = &mut self.fit.job {
            if let Some(r) = job.poll() {
                let label = job.label.clone();
                let physical = job.physical.clone();
                self.fit.job = None;
                match r {
                    Ok((doc, summary)) => {
                        self.state.edit(&label, None, true, |d| *d = doc);
                        // The overlay: the plots (and the preview's A/B) compare the fitted
                        // lobes with the physical material they were fitted to.
                        if let Some(p) = physical {
                            self.view.physical_graph = Some(p);
                            self.view.compare = crate::app::CompareMode::Physical;
                        }
                        self.state.status = summary.clone();
                        self.fit.last = summary;
                    }
                    Err(e) => {
                        self.state.status = format!("{label}: {e}");
                        self.fit.last = self.state.status.clone();
                    }
                }
            }
        }
        let mut start = None;
        let ab_physical = self.view.physical_graph.clone();
        if let Some((image, path)) = &mut self.fit.prompt {
            let mut close = false;
            egui::Window::new(if *image {
                "Fit to image"
            } else {
                "Fit to physical"
            })
            .collapsible(false)
            .show(ctx, |ui| {
                ui.label(if *image {
                    "Target image (.exr linear or .png sRGB) at the preview's size; the \
                         preview's groom, lights and camera render the fit."
                } else {
                    "Physical graph (its output a physical_hair with constant inputs)."
                });
                ui.add(egui::TextEdit::singleline(path).desired_width(420.0));
                // The A/B compare's physical side is the natural source: one click uses it.
                if let (false, Some(ab)) = (*image, &ab_physical) {
                    if ui
                        .button("Use the A/B physical side")
                        .on_hover_text(ab.display().to_string())
                        .clicked()
                    {
                        *path = ab.display().to_string();
                    }
                }
                ui.horizontal(|ui| {
                    if ui.button("Fit").clicked() && !path.trim().is_empty() {
                        start = Some((*image, PathBuf::from(path.trim())));
                        close = true;
                    }
                    if ui.button("Cancel").clicked() {
                        close = true;
                    }
                });
            });
            if close {
                self.fit.prompt = None;
            }
        }
        if let Some((image, path)) = start {
            self.start_fit(image, path, ctx);
        }
        if let Some(job) = &self.fit.job {
            let mut cancel = false;
            egui::Window::new(job.label.as_str())
                .collapsible(false)
                .show(ctx, |ui| {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label(&job.progress);
                    });
                    cancel = ui.button("Stop (keep the best so far)").clicked();
                });
            if cancel {
                job.cancel.store(true, Ordering::Relaxed);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn physical_fit_replaces_the_lobe_values_and_keeps_links() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let doc = tress_graph::load_file(&root.join("graphs/blonde.json")).unwrap();
        let mut job = FitJob::physical(doc.clone(), root.join("graphs/physical_brown.json"), || {});
        let (fitted, summary) = loop {
            if let Some(r) = job.poll() {
                break r.unwrap();
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        assert!(summary.contains("relative L2 error"), "{summary}");
        assert_eq!(fitted.nodes.len(), doc.nodes.len(), "structure kept");
        assert_eq!(fitted.node("out"), doc.node("out"));
        assert_ne!(fitted.node("r"), doc.node("r"));
        let c = tress_graph::compile(&fitted, &root).unwrap();
        let Some(Material::Afc(m)) = c.constant_material() else {
            panic!("an AFC material")
        };
        let target = tress_fit::PhysicalTarget::new(
            &physical_params(&root.join("graphs/physical_brown.json")).unwrap(),
        );
        assert!(target.error_of_afc(&m.single).total < 0.5);
        assert!(m.multiple.is_some(), "the graph's dual scattering stays");
    }

    #[test]
    fn a_bad_physical_graph_is_an_error_not_a_panic() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let doc = tress_graph::load_file(&root.join("graphs/blonde.json")).unwrap();
        let mut job = FitJob::physical(doc, root.join("graphs/red.json"), || {});
        let r = loop {
            if let Some(r) = job.poll() {
                break r;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        assert!(r.unwrap_err().contains("not physical_hair"));
    }
}
