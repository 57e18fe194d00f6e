//! The panels around the canvas: node palette, inspector, preview with its controls,
//! plots, and the canvas itself with the actions it reports.

use egui::{Color32, RichText, Ui};
use egui_snarl::ui::{SnarlStyle, SnarlWidget};

use super::{connect_dropped, CompareMode, EditorApp};
use crate::canvas::{self};
use crate::plots::PlotSlot;
use crate::preview::{self};
use crate::viewer::{palette_groups, pretty_kind, CanvasAction, Viewer};
use crate::widgets::{self, ERROR_COLOR};

impl EditorApp {
    pub(super) fn left_panel(&mut self, ui: &mut Ui) {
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

    pub(super) fn canvas_center(&self) -> [f32; 2] {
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

    pub(super) fn inspector(&mut self, ui: &mut Ui) {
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

    pub(super) fn right_panel(&mut self, ui: &mut Ui) {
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

    pub(super) fn preview_image(&mut self, ui: &mut Ui) {
        let side = ui.available_width().min(340.0);
        let (rect, resp) =
            ui.allocate_exact_size(egui::vec2(side, side), egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 4.0, Color32::from_rgb(38, 38, 42));
        let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
        let wipe_shown = self.live_tex.is_some() && self.a_tex.is_some();
        self.preview_navigation(ui, &resp, wipe_shown);
        let panning = ui.input(|i| i.modifiers.shift);
        match (&self.live_tex, &self.a_tex) {
            (Some(b), Some(a)) => {
                if (resp.dragged_by(egui::PointerButton::Primary) && !panning) || resp.clicked() {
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

    pub(super) fn preview_controls(&mut self, ui: &mut Ui) {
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
                        .selected_text(self.preview_settings.style.name())
                        .show_ui(ui, |ui| {
                            for s in tress_hair::Style::ALL {
                                ui.selectable_value(&mut self.preview_settings.style, s, s.name());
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
                self.preview_scene_rows(ui);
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

    pub(super) fn plot_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.heading("Lobes");
            ui.selectable_value(&mut self.view.plot, PlotSlot::Azimuthal, "azimuthal");
            ui.selectable_value(&mut self.view.plot, PlotSlot::Longitudinal, "longitudinal");
            ui.selectable_value(&mut self.view.plot, PlotSlot::Heatmap, "heat map")
                .on_hover_text("P over (φ, θo) at θi");
            ui.selectable_value(&mut self.view.plot, PlotSlot::Dual, "dual")
                .on_hover_text("dual-scattering terms over θ");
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

    pub(super) fn canvas_ui(&mut self, ui: &mut Ui) {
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
            live: None,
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
            let copied = matches!(a, CanvasAction::Copy(_));
            self.apply_action(a);
            if copied {
                ui.ctx()
                    .copy_text(crate::clip_json::to_json(&self.state.clipboard));
            }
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
}
