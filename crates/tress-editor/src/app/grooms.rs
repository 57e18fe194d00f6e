//! The preview on real work: File → Open groom… (any groom format tress reads) and Open
//! scene… (a scene file, with its lights or environment), both remembered in the editor's
//! config with the session, not in the material graph.

use std::path::{Path, PathBuf};

use egui::{Key, Ui};

use super::{Dialog, EditorApp};

/// What an open-file dialog of this module opens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PreviewFile {
    /// A groom file (`.hair`, `.data`, `.usda`, `.usdc`, `.usdz`).
    Groom,
    /// A scene file (JSON).
    Scene,
    /// A lat-long environment map (`.exr`, `.hdr`).
    Environment,
}

impl EditorApp {
    /// Uses the groom at `path` for the preview (checked by reading it once: a bad file is an
    /// error dialog and changes nothing); `None` goes back to the procedural head.
    pub fn open_groom(&mut self, path: Option<&Path>) {
        if let Some(p) = path {
            if let Err(e) = tress_hair::read_groom(p, None) {
                self.dialog = Some(Dialog::Error(e));
                return;
            }
        }
        self.preview_settings.groom_file = path.map(Path::to_path_buf);
        self.config.groom = path.map(Path::to_path_buf);
        self.save_config();
    }

    /// Uses the scene file at `path` for the preview (checked by parsing it: a bad file is an
    /// error dialog naming line and column, and changes nothing); `None` goes back to the
    /// light presets.
    pub fn open_scene(&mut self, path: Option<&Path>) {
        if let Some(p) = path {
            let checked = std::fs::read_to_string(p)
                .map_err(|e| format!("{}: cannot read: {e}", p.display()))
                .and_then(|text| {
                    let b = (glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0));
                    tress_render::Scene::from_json(&text, &p.display().to_string(), b, None)
                        .map(|_| ())
                        .map_err(|e| e.to_string())
                });
            if let Err(e) = checked {
                self.dialog = Some(Dialog::Error(e));
                return;
            }
        }
        self.preview_settings.scene_file = path.map(Path::to_path_buf);
        self.config.scene = path.map(Path::to_path_buf);
        self.save_config();
    }

    fn save_config(&self) {
        if let Some(dir) = &self.opts.config_dir {
            let _ = self.config.save(dir);
        }
    }

    /// The File menu's entries for the preview's groom and scene.
    pub(super) fn preview_file_menu(&mut self, ui: &mut Ui) {
        if ui.button("Open groom…").clicked() {
            let hint = self.preview_settings.groom_file.clone();
            self.dialog = Some(Dialog::OpenPreview(PreviewFile::Groom, path_text(hint)));
            ui.close();
        }
        if ui.button("Open scene…").clicked() {
            let hint = self.preview_settings.scene_file.clone();
            self.dialog = Some(Dialog::OpenPreview(PreviewFile::Scene, path_text(hint)));
            ui.close();
        }
        let procedural = self.preview_settings.groom_file.is_none()
            && self.preview_settings.scene_file.is_none();
        if ui
            .add_enabled(
                !procedural,
                egui::Button::new("Procedural head and presets"),
            )
            .clicked()
        {
            self.open_groom(None);
            self.open_scene(None);
            ui.close();
        }
    }

    /// The body of the open-groom / open-scene dialog; returns the next dialog state like the
    /// other dialogs (`Some(None)` closes it).
    pub(super) fn preview_file_dialog(
        &mut self,
        ui: &mut Ui,
        what: PreviewFile,
        mut path: String,
    ) -> Option<Option<Dialog>> {
        ui.heading(match what {
            PreviewFile::Groom => "Open groom (.hair, .data, .usda, .usdc, .usdz)",
            PreviewFile::Scene => "Open scene (JSON: camera, lights, environment)",
            PreviewFile::Environment => "Open environment (lat-long .exr or .hdr)",
        });
        let r = ui.add(egui::TextEdit::singleline(&mut path).desired_width(520.0));
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
        let mut next = None;
        ui.horizontal(|ui| {
            let go = ui.button("Open").clicked() || enter;
            if ui.button("Cancel").clicked() {
                next = Some(None);
            } else if go && Path::new(path.trim()).is_file() {
                self.dialog = None;
                let p = PathBuf::from(path.trim());
                match what {
                    PreviewFile::Groom => self.open_groom(Some(&p)),
                    PreviewFile::Scene => self.open_scene(Some(&p)),
                    PreviewFile::Environment => self.open_environment(&p),
                }
                next = Some(self.dialog.clone());
            } else {
                next = Some(Some(Dialog::OpenPreview(what, path.clone())));
            }
        });
        next
    }
}

fn path_text(p: Option<PathBuf>) -> String {
    p.map(|p| p.display().to_string()).unwrap_or_default()
}
