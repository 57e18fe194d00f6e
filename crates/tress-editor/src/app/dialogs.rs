//! The modal dialogs: unsaved changes, errors, open and save-as with their file lists.

use std::path::{Path, PathBuf};

use egui::{Key, Ui};

use super::{Dialog, EditorApp};
use crate::files::Recovery;
use crate::widgets::ERROR_COLOR;

impl EditorApp {
    pub(super) fn dialogs(&mut self, ctx: &egui::Context) {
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
