//! The background workers: the preview renderer and the plotter fed with the document's
//! material, their results polled into textures each frame.

use std::path::Path;

use egui::TextureOptions;

use super::{set_tex, CompareMode, EditorApp};
use crate::plots::{material_key, PlotRequest, PlotSlot, PlotWorker};
use crate::preview::{self, PreviewFrame, PreviewResult, PreviewWorker};

impl EditorApp {
    pub(super) fn start_workers(&mut self, ctx: &egui::Context) {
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

    pub(super) fn feed_workers(&mut self) {
        let key = format!(
            "{}|{:?}",
            material_key(&self.state.doc),
            self.preview_settings
        );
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
            // The heat map and dual plot are drawn only while shown.
            let shown = match self.view.plot {
                PlotSlot::Heatmap => PlotSlot::Heatmap,
                PlotSlot::Dual => PlotSlot::Dual,
                _ => PlotSlot::Azimuthal,
            };
            let pkey = format!(
                "{}|{}|{:?}|{shown:?}",
                material_key(&self.state.doc),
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
                    shown,
                });
                self.plot_key = Some(pkey);
            }
        }
    }

    pub(super) fn poll_workers(&mut self, ctx: &egui::Context) {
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
    pub(super) fn update_view_textures(&mut self, ctx: &egui::Context) {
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
}
