//! The preview's scene controls: mouse orbit (drag), zoom (scroll) and pan (middle- or
//! shift-drag) on the preview image, its size and samples, and the environment picker (the
//! built-in assets' environments, or Open… any lat-long `.exr`/`.hdr`), remembered with the
//! session in the editor's config.

use std::path::Path;

use egui::{PointerButton, Response, Ui};

use super::grooms::PreviewFile;
use super::{Dialog, EditorApp};
use crate::preview_scene::{EnvSource, ASSET_ENVIRONMENTS, MAX_ELEVATION_DEG, ZOOM_RANGE};

/// The preview sizes the picker offers, pixels per side.
pub const PREVIEW_SIZES: [u32; 3] = [256, 512, 1024];
/// The preview sample counts the picker offers.
pub const PREVIEW_SAMPLES: [u32; 4] = [1, 2, 4, 8];
/// Degrees of orbit (and elevation) per point dragged.
pub const ORBIT_DEG_PER_POINT: f32 = 0.5;
/// Zoom factor per point scrolled (e^(points · this)).
pub const ZOOM_PER_POINT: f32 = 0.004;

impl EditorApp {
    /// Turns the pointer on the preview image into camera moves: primary drag orbits (with an
    /// A/B wipe shown, the primary drag moves the wipe and the secondary drag orbits),
    /// middle- or shift-drag pans, scroll zooms, double-click resets the view.
    pub(super) fn preview_navigation(&mut self, ui: &Ui, resp: &Response, wipe_shown: bool) {
        let shift = ui.input(|i| i.modifiers.shift);
        let d = resp.drag_delta();
        let s = &mut self.preview_settings;
        let panning = resp.dragged_by(PointerButton::Middle)
            || (shift && resp.dragged_by(PointerButton::Primary));
        let orbiting = !panning
            && if wipe_shown {
                resp.dragged_by(PointerButton::Secondary)
            } else {
                resp.dragged_by(PointerButton::Primary)
            };
        if panning && d != egui::Vec2::ZERO {
            let h = resp.rect.height().max(1.0);
            s.pan[0] += d.x / h;
            s.pan[1] -= d.y / h;
        } else if orbiting && d != egui::Vec2::ZERO {
            s.orbit_deg = wrap_deg(s.orbit_deg - d.x * ORBIT_DEG_PER_POINT);
            s.elevation_deg = (s.elevation_deg + d.y * ORBIT_DEG_PER_POINT)
                .clamp(-MAX_ELEVATION_DEG, MAX_ELEVATION_DEG);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                s.zoom =
                    (s.zoom * (scroll * ZOOM_PER_POINT).exp()).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
                // The panel must not scroll too.
                ui.ctx().input_mut(|i| i.smooth_scroll_delta.y = 0.0);
            }
        }
        if resp.double_clicked() {
            s.elevation_deg = 0.0;
            s.zoom = 1.0;
            s.pan = [0.0, 0.0];
        }
    }

    /// The grid rows for the environment, the preview size and its samples.
    pub(super) fn preview_scene_rows(&mut self, ui: &mut Ui) {
        ui.label("Environment");
        ui.horizontal(|ui| {
            let shown = self
                .preview_settings
                .environment
                .as_ref()
                .map_or_else(|| "none (preset lights)".to_string(), EnvSource::label);
            let mut picked: Option<Option<EnvSource>> = None;
            let mut open = false;
            egui::ComboBox::from_id_salt("environment")
                .selected_text(shown)
                .show_ui(ui, |ui| {
                    let cur = &self.preview_settings.environment;
                    if ui
                        .selectable_label(cur.is_none(), "none (preset lights)")
                        .clicked()
                    {
                        picked = Some(None);
                    }
                    for (name, _) in ASSET_ENVIRONMENTS {
                        let src = EnvSource::Asset(name.to_string());
                        if ui
                            .selectable_label(cur.as_ref() == Some(&src), name)
                            .clicked()
                        {
                            picked = Some(Some(src));
                        }
                    }
                    if let Some(EnvSource::File(p)) = cur {
                        let label = EnvSource::File(p.clone()).label();
                        let _ = ui.selectable_label(true, label);
                    }
                    if ui.button("Open…").clicked() {
                        open = true;
                    }
                });
            if let Some(env) = picked {
                self.set_environment(env);
            }
            if open {
                let hint = match &self.preview_settings.environment {
                    Some(EnvSource::File(p)) => p.display().to_string(),
                    _ => String::new(),
                };
                self.dialog = Some(Dialog::OpenPreview(PreviewFile::Environment, hint));
            }
            let mut rot = self.preview_settings.env_rotation_deg;
            let r = ui.add_enabled(
                self.preview_settings.environment.is_some(),
                egui::DragValue::new(&mut rot)
                    .range(-180.0..=180.0)
                    .suffix("°")
                    .speed(1.0),
            );
            if r.changed() {
                self.preview_settings.env_rotation_deg = rot;
            }
        });
        ui.end_row();
        ui.label("Size");
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("preview-size")
                .selected_text(format!("{}²", self.preview_settings.size))
                .show_ui(ui, |ui| {
                    for s in PREVIEW_SIZES {
                        ui.selectable_value(&mut self.preview_settings.size, s, format!("{s}²"));
                    }
                });
            egui::ComboBox::from_id_salt("preview-samples")
                .selected_text(format!("{} samples", self.preview_settings.samples))
                .show_ui(ui, |ui| {
                    for s in PREVIEW_SAMPLES {
                        ui.selectable_value(
                            &mut self.preview_settings.samples,
                            s,
                            format!("{s} samples"),
                        );
                    }
                });
        });
        ui.end_row();
        // The light preset (picked in the row above) is remembered here too.
        self.remember_preview();
    }

    /// Lights the preview with `env` (None: the light preset), remembered with the session.
    pub fn set_environment(&mut self, env: Option<EnvSource>) {
        self.preview_settings.environment = env;
        self.remember_preview();
    }

    /// Uses the lat-long map at `path` as the preview's environment (checked by reading it:
    /// a bad file is an error dialog naming it, and changes nothing).
    pub fn open_environment(&mut self, path: &Path) {
        match tress_render::envmap::EnvMap::read(path) {
            Ok(_) => self.set_environment(Some(EnvSource::File(path.to_path_buf()))),
            Err(e) => self.dialog = Some(Dialog::Error(format!("{}: {e}", path.display()))),
        }
    }

    /// Writes the preview's scene choices into the config when they changed (kept with the
    /// session, not in the material graph).
    pub(super) fn remember_preview(&mut self) {
        let s = &self.preview_settings;
        let prefs = Some(crate::files::PreviewPrefs {
            light_preset: s.light_preset.clone(),
            environment: s.environment.clone(),
            env_rotation_deg: s.env_rotation_deg,
            size: s.size,
            samples: s.samples,
        });
        if self.config.preview == prefs {
            return;
        }
        self.config.preview = prefs;
        if let Some(dir) = &self.opts.config_dir {
            let _ = self.config.save(dir);
        }
    }
}

/// `deg` brought into [−180, 180).
fn wrap_deg(deg: f32) -> f32 {
    (deg + 180.0).rem_euclid(360.0) - 180.0
}
