//! Node ergonomics on the canvas: the quick-add search popup (Tab or Shift+A, at the cursor),
//! copy and paste of nodes through the system clipboard as graph JSON, and framing the
//! selection (F; everything when nothing is selected).

use std::collections::BTreeSet;

use egui::{Event, Key, Modifiers, RichText};
use tress_graph::registry::{self, NodeType};

use super::EditorApp;
use crate::clip_json;
use crate::viewer::pretty_kind;

/// The open quick-add popup.
#[derive(Clone, Debug)]
pub struct QuickAdd {
    /// The search text typed so far.
    pub filter: String,
    /// Where the popup sits on screen (the cursor when it was opened), points.
    pub screen_pos: egui::Pos2,
    /// Where the new node goes, canvas (graph) units.
    pub graph_pos: [f32; 2],
    /// The highlighted entry of the filtered list (Enter adds it).
    pub highlighted: usize,
    /// Frames the search field has asked for the keyboard (it asks on the first two).
    focus_frames: u8,
}

/// The node types matching the quick-add search `filter`, best first: every word of the filter
/// must appear in the type's name, title, category or description; types whose name or title
/// starts with the filter come first, then those whose name contains it, then the rest, each
/// group in registry order.
pub fn quick_add_matches(filter: &str) -> Vec<&'static NodeType> {
    let f = filter.trim().to_lowercase();
    let words: Vec<&str> = f.split_whitespace().collect();
    let mut ranked: Vec<(u8, usize, &'static NodeType)> = Vec::new();
    for (i, t) in registry::node_types().iter().enumerate() {
        let name = t.name.to_lowercase();
        let title = pretty_kind(t.name).to_lowercase();
        let hay = format!("{name} {title} {} {}", t.category, t.doc).to_lowercase();
        if !words.iter().all(|w| hay.contains(w)) {
            continue;
        }
        let rank = if f.is_empty() || name.starts_with(&f) || title.starts_with(&f) {
            0
        } else if name.contains(&f) || title.contains(&f) || name.contains(&f.replace(' ', "_")) {
            1
        } else {
            2
        };
        ranked.push((rank, i, t));
    }
    ranked.sort_by_key(|(rank, i, _)| (*rank, *i));
    ranked.into_iter().map(|(_, _, t)| t).collect()
}

impl EditorApp {
    /// The canvas keys: Tab / Shift+A open the quick-add popup at the cursor, F frames the
    /// selection. Not while a text field or a dialog has the keyboard.
    pub(super) fn canvas_keys(&mut self, ctx: &egui::Context) {
        if self.dialog.is_some() || self.quick_add.is_some() || ctx.egui_wants_keyboard_input() {
            return;
        }
        let open = ctx.input_mut(|i| {
            let open =
                i.consume_key(Modifiers::NONE, Key::Tab) || i.consume_key(Modifiers::SHIFT, Key::A);
            if open {
                // The "A" of Shift+A must not land in the search field.
                i.events.retain(|e| !matches!(e, Event::Text(_)));
            }
            open
        });
        if open {
            self.open_quick_add(ctx.pointer_latest_pos());
        }
        if ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::F)) {
            self.frame_selection();
        }
    }

    /// Opens the quick-add popup at `screen` (points): the cursor when it is over the canvas,
    /// else the middle of the canvas.
    pub fn open_quick_add(&mut self, screen: Option<egui::Pos2>) {
        let screen = match screen {
            Some(p) if self.canvas_rect.contains(p) => p,
            _ if self.canvas_rect.is_positive() => self.canvas_rect.center(),
            _ => egui::pos2(300.0, 200.0),
        };
        let g = self.canvas_to_screen.inverse() * screen;
        self.quick_add = Some(QuickAdd {
            filter: String::new(),
            screen_pos: screen,
            graph_pos: [g.x, g.y],
            highlighted: 0,
            focus_frames: 0,
        });
    }

    /// Adds a node of type `kind` where the quick-add popup was opened, and closes it.
    pub fn quick_add_pick(&mut self, kind: &str) {
        let Some(q) = self.quick_add.take() else {
            return;
        };
        let _ = self.state.add_node(kind, q.graph_pos);
    }

    /// Fits the view to the selected nodes, or to the whole graph when nothing is selected.
    pub fn frame_selection(&mut self) {
        let nodes: BTreeSet<egui_snarl::NodeId> = self
            .state
            .selection
            .iter()
            .filter_map(|id| self.canvas.node_id(id))
            .collect();
        if nodes.is_empty() {
            self.canvas.fit_view();
        } else {
            self.canvas.fit_nodes(nodes);
        }
    }

    /// Copies the selected nodes: to the editor's clipboard and, as graph JSON, to the system
    /// clipboard. Returns the text (None when nothing is selected).
    pub fn copy_selection(&mut self, ctx: &egui::Context) -> Option<String> {
        let sel = self.state.selection.clone();
        if sel.is_empty() {
            return None;
        }
        self.state.copy(&sel);
        let text = clip_json::to_json(&self.state.clipboard);
        ctx.copy_text(text.clone());
        Some(text)
    }

    /// Pastes nodes as one undoable edit, with new ids and the links among them kept: from
    /// `text` (what the system clipboard held) when it is graph JSON, else the editor's own
    /// clipboard. The pasted nodes' top-left corner goes to the cursor when it is over the
    /// canvas, else 40 units from where they were copied. Returns the new ids.
    pub fn paste_nodes(&mut self, text: Option<&str>, cursor: Option<egui::Pos2>) -> Vec<String> {
        if let Some(t) = text.filter(|t| clip_json::looks_like_graph(t)) {
            match clip_json::from_json(t) {
                Ok(c) => self.state.clipboard = c,
                Err(e) => {
                    self.state.status = format!("Cannot paste: {e}");
                    return Vec::new();
                }
            }
        }
        if self.state.clipboard.nodes.is_empty() {
            self.state.status = "Nothing to paste: the clipboard holds no tress nodes".into();
            return Vec::new();
        }
        let offset = match cursor.filter(|p| self.canvas_rect.contains(*p)) {
            Some(p) => {
                let g = self.canvas_to_screen.inverse() * p;
                let min = self
                    .state
                    .clipboard
                    .positions
                    .iter()
                    .fold([f32::INFINITY; 2], |m, p| [m[0].min(p[0]), m[1].min(p[1])]);
                [g.x - min[0], g.y - min[1]]
            }
            None => [40.0, 40.0],
        };
        self.state.paste(offset)
    }

    /// Draws the quick-add popup, if open, and carries out what was picked.
    pub(super) fn quick_add_window(&mut self, ctx: &egui::Context) {
        let Some(mut q) = self.quick_add.take() else {
            return;
        };
        let matches = quick_add_matches(&q.filter);
        let (up, down, enter, escape) = ctx.input(|i| {
            (
                i.key_pressed(Key::ArrowUp),
                i.key_pressed(Key::ArrowDown),
                i.key_pressed(Key::Enter),
                i.key_pressed(Key::Escape),
            )
        });
        if down && q.highlighted + 1 < matches.len() {
            q.highlighted += 1;
        }
        if up {
            q.highlighted = q.highlighted.saturating_sub(1);
        }
        let mut picked: Option<&'static str> = None;
        let area = egui::Area::new(egui::Id::new("tress-quick-add"))
            .order(egui::Order::Foreground)
            .fixed_pos(q.screen_pos)
            .constrain(true)
            .show(ctx, |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.set_width(240.0);
                    ui.label(RichText::new("Add node").strong());
                    let edit = ui.add(
                        egui::TextEdit::singleline(&mut q.filter)
                            .hint_text("type to search…")
                            .desired_width(f32::INFINITY),
                    );
                    if q.focus_frames < 2 {
                        edit.request_focus();
                        q.focus_frames += 1;
                    }
                    if edit.changed() {
                        q.highlighted = 0;
                    }
                    egui::ScrollArea::vertical()
                        .max_height(260.0)
                        .show(ui, |ui| {
                            if matches.is_empty() {
                                ui.label(RichText::new("no node type matches").weak());
                            }
                            for (k, t) in matches.iter().enumerate() {
                                let label = format!("{}  ·  {}", pretty_kind(t.name), t.category);
                                let r = ui
                                    .selectable_label(k == q.highlighted, label)
                                    .on_hover_text(t.doc);
                                if k == q.highlighted && (up || down) {
                                    r.scroll_to_me(None);
                                }
                                if r.clicked() {
                                    picked = Some(t.name);
                                }
                            }
                        });
                });
            });
        if enter {
            picked = picked.or_else(|| matches.get(q.highlighted).map(|t| t.name));
        }
        let clicked_outside = ctx.input(|i| {
            i.pointer.any_pressed()
                && i.pointer
                    .interact_pos()
                    .is_some_and(|p| !area.response.rect.contains(p))
        });
        self.quick_add = Some(q);
        if let Some(kind) = picked {
            self.quick_add_pick(kind);
        } else if escape || clicked_outside {
            self.quick_add = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Typing part of a name finds the type, name matches first; words narrow the list.
    #[test]
    fn matches_rank_names_first() {
        let all = quick_add_matches("");
        assert_eq!(all.len(), registry::node_types().len());
        let r = quick_add_matches("r lobe");
        assert_eq!(r.first().map(|t| t.name), Some("r_lobe"));
        let m = quick_add_matches("mat");
        assert_eq!(m.first().map(|t| t.name), Some("math"));
        assert!(m.iter().any(|t| t.name == "hair_material"));
        assert!(quick_add_matches("zzzz-no-such-node").is_empty());
    }
}
