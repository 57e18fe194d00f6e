//! The keyboard shortcuts, the menu bar and the status bar.

use egui::{Color32, Key, KeyboardShortcut, Modifiers, RichText, Ui};

use super::{Dialog, EditorApp};
use crate::widgets::ERROR_COLOR;

impl EditorApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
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
        // Key presses as tests send them (eframe turns the keys into Copy/Cut/Paste events).
        let (key_copy, key_cut, key_paste) = (
            consume(cmd(Key::C)),
            consume(cmd(Key::X)),
            consume(cmd(Key::V)),
        );
        let (copy, cut, paste, pasted, cursor, mut delete) = ctx.input(|i| {
            let cut = i.events.iter().any(|e| matches!(e, egui::Event::Cut)) || key_cut;
            let copy = i.events.iter().any(|e| matches!(e, egui::Event::Copy)) || key_copy;
            // The system clipboard's text comes as a Paste event (a bare key press, as tests
            // send, pastes the editor's own clipboard).
            let pasted = i.events.iter().find_map(|e| match e {
                egui::Event::Paste(t) => Some(t.clone()),
                _ => None,
            });
            let paste = pasted.is_some() || key_paste;
            let delete = i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace);
            (copy, cut, paste, pasted, i.pointer.latest_pos(), delete)
        });
        if copy || cut {
            self.copy_selection(ctx);
            delete |= cut;
        }
        if paste {
            self.paste_nodes(pasted.as_deref(), cursor);
        }
        if delete {
            let sel = self.state.selection.clone();
            self.state.delete_nodes(&sel);
        }
    }

    pub(super) fn open_dir_hint(&self) -> String {
        let d = self.state.base_dir();
        let mut s = d.display().to_string();
        if !s.ends_with('/') {
            s.push('/');
        }
        s
    }

    pub(super) fn menu_bar(&mut self, ui: &mut Ui) {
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
                self.preview_file_menu(ui);
                ui.separator();
                if ui.button("Save").clicked() {
                    self.file_save();
                    ui.close();
                }
                if ui.button("Save as…").clicked() {
                    self.dialog = Some(Dialog::SaveAs(self.suggest_path(), None));
                    ui.close();
                }
                if ui.button("Export material…").clicked() {
                    self.open_export(ui.ctx());
                    ui.close();
                }
                self.render_export_menu(ui);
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
                if ui
                    .add_enabled(has_sel, egui::Button::new("Copy"))
                    .on_hover_text("also to the system clipboard, as graph JSON")
                    .clicked()
                {
                    self.copy_selection(ui.ctx());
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
                if ui.button("Frame selection    F").clicked() {
                    self.frame_selection();
                    ui.close();
                }
                if ui.button("Add node…    Tab").clicked() {
                    self.open_quick_add(None);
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

    pub(super) fn status_bar(&mut self, ui: &mut Ui) {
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
}
