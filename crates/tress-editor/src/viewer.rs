//! The egui-snarl viewer: how a document node looks on the canvas (header, pins with inline
//! widgets, error badges, lobe swatch) and what canvas gestures do to the document.

use std::collections::{BTreeMap, BTreeSet, HashSet};

use egui::{Color32, RichText, Ui};
use egui_snarl::ui::{AnyPins, PinInfo, SnarlPin, SnarlViewer};
use egui_snarl::{InPin, NodeId, OutPin, Snarl};
use tress_graph::registry::{self, PortType};

use crate::canvas::CanvasNode;
use crate::ports;
use crate::state::EditorState;
use crate::widgets::{self, ERROR_COLOR};

/// Something the canvas asked for that the app carries out after the frame's canvas pass.
#[derive(Clone, Debug, PartialEq)]
pub enum CanvasAction {
    /// Add a node of this type at this canvas position.
    Add(String, [f32; 2]),
    /// Add a node of this type and wire it to the pins a dropped wire came from.
    AddConnected(String, [f32; 2], DroppedFrom),
    /// Delete these nodes.
    Delete(BTreeSet<String>),
    /// Duplicate these nodes.
    Duplicate(BTreeSet<String>),
    /// Copy these nodes.
    Copy(BTreeSet<String>),
    /// Paste at this canvas position.
    Paste([f32; 2]),
}

/// Where a wire dropped on empty canvas started.
#[derive(Clone, Debug, PartialEq)]
pub enum DroppedFrom {
    /// From an output pin: (node id, output name).
    Output(String, Option<String>),
    /// From an input pin: (node id, input name).
    Input(String, String),
}

/// The viewer for one frame: it borrows the state to read values and apply edits.
pub struct Viewer<'a> {
    /// The editor state (document, diagnostics).
    pub state: &'a mut EditorState,
    /// Lobe swatch textures by node id.
    pub swatches: &'a BTreeMap<String, egui::TextureHandle>,
    /// Actions for the app to apply after the canvas pass.
    pub actions: Vec<CanvasAction>,
    /// Each node's size as drawn this frame, graph units.
    pub node_sizes: &'a mut BTreeMap<NodeId, egui::Vec2>,
    /// The view to set before drawing (a fit to the graph), graph to screen.
    pub set_view: Option<egui::emath::TSTransform>,
    /// The document ids of the nodes drawn in full this frame (`None`: all of them): those on
    /// or near the screen and the ends of wires that cross it. The others are drawn as a bare
    /// title with no pins, so a frame costs what is on screen, not the whole graph (egui-snarl
    /// draws every node and looks each pin's wires up by a scan of all wires). Set in
    /// `draw_background`, which egui-snarl calls with the view before it draws any node.
    pub live: Option<HashSet<String>>,
}

/// How far beyond the screen (graph units) nodes are still drawn in full, so a node has its
/// real size before it scrolls into view.
const LIVE_MARGIN: f32 = 300.0;

impl Viewer<'_> {
    /// Whether the node with document id `id` is drawn in full this frame.
    fn is_live(&self, id: &str) -> bool {
        self.live.as_ref().is_none_or(|l| l.contains(id))
    }

    /// The nodes to draw in full for the graph `viewport`: every node whose rect (as last
    /// drawn, or a typical size) meets it widened by [`LIVE_MARGIN`], and both ends of every
    /// wire whose bounding box meets it.
    fn live_nodes(&self, viewport: egui::Rect, snarl: &Snarl<CanvasNode>) -> HashSet<String> {
        let view = viewport.expand(LIVE_MARGIN);
        let rect = |n: NodeId| {
            let info = snarl.get_node_info(n)?;
            let size = self
                .node_sizes
                .get(&n)
                .copied()
                .unwrap_or(crate::canvas::UNDRAWN_NODE);
            Some(egui::Rect::from_min_size(info.pos, size))
        };
        let mut live: HashSet<NodeId> = snarl
            .nodes_pos_ids()
            .filter(|(n, _, _)| rect(*n).is_some_and(|r| r.intersects(view)))
            .map(|(n, _, _)| n)
            .collect();
        for (o, i) in snarl.wires() {
            if live.contains(&o.node) && live.contains(&i.node) {
                continue;
            }
            if let (Some(a), Some(b)) = (rect(o.node), rect(i.node)) {
                if a.union(b).intersects(view) {
                    live.insert(o.node);
                    live.insert(i.node);
                }
            }
        }
        live.into_iter()
            .filter_map(|n| snarl.get_node(n).map(|c| c.id.clone()))
            .collect()
    }
}

fn node_def(
    snarl: &Snarl<CanvasNode>,
    n: NodeId,
) -> (&CanvasNode, Option<&'static registry::NodeType>) {
    let c = &snarl[n];
    (c, registry::find(&c.kind))
}

/// The node types the palette and the add menus offer, grouped by category in registry order.
pub fn palette_groups(filter: &str) -> Vec<(&'static str, Vec<&'static registry::NodeType>)> {
    let f = filter.trim().to_lowercase();
    let mut out: Vec<(&'static str, Vec<&'static registry::NodeType>)> = Vec::new();
    for t in registry::node_types() {
        let hit = f.is_empty()
            || t.name.to_lowercase().contains(&f)
            || t.category.to_lowercase().contains(&f)
            || t.doc.to_lowercase().contains(&f);
        if !hit {
            continue;
        }
        match out.iter_mut().find(|(c, _)| *c == t.category) {
            Some((_, v)) => v.push(t),
            None => out.push((t.category, vec![t])),
        }
    }
    out
}

/// A node type's display title ("r_lobe" → "R lobe").
pub fn pretty_kind(kind: &str) -> String {
    let s = kind.replace('_', " ");
    match kind {
        "r_lobe" => "R lobe".into(),
        "tt_lobe" => "TT lobe".into(),
        "trt_lobe" => "TRT lobe".into(),
        _ => {
            let mut c = s.chars();
            match c.next() {
                Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
                None => s,
            }
        }
    }
}

impl SnarlViewer<CanvasNode> for Viewer<'_> {
    fn title(&mut self, node: &CanvasNode) -> String {
        format!("{} · {}", pretty_kind(&node.kind), node.id)
    }

    fn show_header(
        &mut self,
        node: NodeId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        ui: &mut Ui,
        snarl: &mut Snarl<CanvasNode>,
    ) {
        let (c, t) = node_def(snarl, node);
        if !self.is_live(&c.id) {
            ui.label(RichText::new(pretty_kind(&c.kind)).strong());
            return;
        }
        let errors: Vec<String> = self
            .state
            .node_diagnostics(&c.id)
            .filter(|d| d.input.is_none())
            .map(|d| d.message.clone())
            .collect();
        let any_error = self.state.node_diagnostics(&c.id).next().is_some();
        ui.horizontal(|ui| {
            let title = RichText::new(pretty_kind(&c.kind)).strong();
            let title = if any_error {
                title.color(ERROR_COLOR)
            } else {
                title
            };
            let r = ui.label(title);
            if let Some(t) = t {
                r.on_hover_text(t.doc);
            } else {
                r.on_hover_text("unknown node type");
            }
            ui.label(RichText::new(&c.id).weak().small());
            if !errors.is_empty() {
                ui.colored_label(ERROR_COLOR, "⚠")
                    .on_hover_text(errors.join("\n"));
            }
        });
    }

    fn node_frame(
        &mut self,
        default: egui::Frame,
        node: NodeId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        snarl: &Snarl<CanvasNode>,
    ) -> egui::Frame {
        let c = &snarl[node];
        if self.state.node_diagnostics(&c.id).next().is_some() {
            default.stroke(egui::Stroke::new(1.5, ERROR_COLOR))
        } else {
            default
        }
    }

    fn inputs(&mut self, node: &CanvasNode) -> usize {
        if !self.is_live(&node.id) {
            return 0;
        }
        self.state.input_names(&node.id).len()
    }

    fn outputs(&mut self, node: &CanvasNode) -> usize {
        if !self.is_live(&node.id) {
            return 0;
        }
        registry::find(&node.kind).map_or(0, |t| t.outputs.len())
    }

    fn draw_background(
        &mut self,
        background: Option<&egui_snarl::ui::BackgroundPattern>,
        viewport: &egui::Rect,
        snarl_style: &egui_snarl::ui::SnarlStyle,
        style: &egui::Style,
        painter: &egui::Painter,
        snarl: &Snarl<CanvasNode>,
    ) {
        self.live = Some(self.live_nodes(*viewport, snarl));
        if let Some(background) = background {
            background.draw(viewport, snarl_style, style, painter);
        }
    }

    fn show_input(
        &mut self,
        pin: &InPin,
        ui: &mut Ui,
        snarl: &mut Snarl<CanvasNode>,
    ) -> impl SnarlPin + 'static {
        let (c, t) = node_def(snarl, pin.id.node);
        let id = c.id.clone();
        let names = self.state.input_names(&id);
        let name = names.get(pin.id.input).cloned().unwrap_or_default();
        let def = t.and_then(|t| t.input(&name));
        let has_errors = self.state.input_diagnostics(&id, &name).next().is_some();
        ui.horizontal(|ui| {
            let label = RichText::new(&name);
            let label = if has_errors {
                label.color(ERROR_COLOR)
            } else {
                label
            };
            let r = ui.label(label);
            if let Some(d) = def {
                r.on_hover_text(format!("{}\n({})", d.doc, d.ty.describe()));
            }
            match def {
                Some(d)
                    if !widgets::is_linked(self.state, &id, &name) && d.ty.accepts_literal() =>
                {
                    ui.spacing_mut().slider_width = 80.0;
                    widgets::input_widget(ui, self.state, &id, d, false);
                }
                Some(_) if widgets::is_linked(self.state, &id, &name) => {}
                Some(d) => {
                    ui.label(RichText::new(link_hint(&d.ty)).weak().italics().small());
                }
                None => {
                    ui.colored_label(ERROR_COLOR, "unknown input");
                }
            }
            widgets::input_errors(ui, self.state, &id, &name, false);
        });
        let color = def.map_or(Color32::GRAY, |d| ports::port_color(&d.ty));
        PinInfo::circle().with_fill(color).with_wire_color(color)
    }

    fn show_output(
        &mut self,
        pin: &OutPin,
        ui: &mut Ui,
        snarl: &mut Snarl<CanvasNode>,
    ) -> impl SnarlPin + 'static {
        let (c, t) = node_def(snarl, pin.id.node);
        let out = t.and_then(|t| t.outputs.get(pin.id.output));
        let ty = self
            .state
            .output_type(&c.id, out.map(|o| o.name))
            .or(out.map(|o| o.ty));
        if let Some(o) = out {
            ui.label(o.name).on_hover_text(o.doc);
        }
        let color = ty.map_or(Color32::GRAY, |t| ports::port_color(&t));
        PinInfo::circle().with_fill(color).with_wire_color(color)
    }

    fn current_transform(
        &mut self,
        to_global: &mut egui::emath::TSTransform,
        _snarl: &mut Snarl<CanvasNode>,
    ) {
        if let Some(t) = self.set_view.take() {
            *to_global = t;
        }
    }

    fn final_node_rect(
        &mut self,
        node: NodeId,
        rect: egui::Rect,
        _ui: &mut Ui,
        snarl: &mut Snarl<CanvasNode>,
    ) {
        // Only a node drawn in full has its real size.
        if snarl.get_node(node).is_some_and(|c| self.is_live(&c.id)) {
            self.node_sizes.insert(node, rect.size());
        }
    }

    fn has_body(&mut self, node: &CanvasNode) -> bool {
        self.is_live(&node.id) && self.swatches.contains_key(&node.id)
    }

    fn show_body(
        &mut self,
        node: NodeId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        ui: &mut Ui,
        snarl: &mut Snarl<CanvasNode>,
    ) {
        let id = &snarl[node].id;
        if let Some(tex) = self.swatches.get(id) {
            ui.add(egui::Image::new(tex).fit_to_exact_size(egui::vec2(80.0, 80.0)))
                .on_hover_text("azimuthal plot of this lobe (N′ over φ)");
        }
    }

    fn connect(&mut self, from: &OutPin, to: &InPin, snarl: &mut Snarl<CanvasNode>) {
        let f = snarl[from.id.node].clone();
        let t = snarl[to.id.node].clone();
        let outs = crate::canvas::output_names(&f.kind);
        let output = outs
            .get(from.id.output)
            .filter(|_| outs.len() > 1)
            .map(|s| s.to_string());
        let names = self.state.input_names(&t.id);
        let Some(input) = names.get(to.id.input) else {
            return;
        };
        // The document decides; the canvas follows on the next sync.
        let _ = self.state.connect(&f.id, output.as_deref(), &t.id, input);
    }

    fn disconnect(&mut self, _from: &OutPin, to: &InPin, snarl: &mut Snarl<CanvasNode>) {
        let t = snarl[to.id.node].clone();
        if let Some(input) = self.state.input_names(&t.id).get(to.id.input) {
            self.state.disconnect(&t.id, input);
        }
    }

    fn drop_inputs(&mut self, pin: &InPin, snarl: &mut Snarl<CanvasNode>) {
        self.disconnect(
            &OutPin {
                id: egui_snarl::OutPinId {
                    node: pin.id.node,
                    output: 0,
                },
                remotes: Vec::new(),
            },
            pin,
            snarl,
        );
    }

    fn drop_outputs(&mut self, pin: &OutPin, snarl: &mut Snarl<CanvasNode>) {
        for r in &pin.remotes {
            let t = snarl[r.node].clone();
            if let Some(input) = self.state.input_names(&t.id).get(r.input) {
                self.state.disconnect(&t.id, input);
            }
        }
    }

    fn has_graph_menu(&mut self, _pos: egui::Pos2, _snarl: &mut Snarl<CanvasNode>) -> bool {
        true
    }

    fn show_graph_menu(&mut self, pos: egui::Pos2, ui: &mut Ui, _snarl: &mut Snarl<CanvasNode>) {
        ui.label(RichText::new("Add node").strong());
        for (cat, types) in palette_groups("") {
            ui.menu_button(cat, |ui| {
                for t in types {
                    if ui
                        .button(pretty_kind(t.name))
                        .on_hover_text(t.doc)
                        .clicked()
                    {
                        self.actions
                            .push(CanvasAction::Add(t.name.to_string(), [pos.x, pos.y]));
                        ui.close();
                    }
                }
            });
        }
        ui.separator();
        let can_paste = !self.state.clipboard.nodes.is_empty();
        if ui
            .add_enabled(can_paste, egui::Button::new("Paste"))
            .clicked()
        {
            self.actions.push(CanvasAction::Paste([pos.x, pos.y]));
            ui.close();
        }
    }

    fn has_dropped_wire_menu(&mut self, _src: AnyPins, _snarl: &mut Snarl<CanvasNode>) -> bool {
        true
    }

    fn show_dropped_wire_menu(
        &mut self,
        pos: egui::Pos2,
        ui: &mut Ui,
        src: AnyPins,
        snarl: &mut Snarl<CanvasNode>,
    ) {
        // Offer only node types that can connect to the dragged pin.
        let from = match src {
            AnyPins::Out(pins) => pins.first().map(|p| {
                let c = &snarl[p.node];
                let outs = crate::canvas::output_names(&c.kind);
                let out = outs
                    .get(p.output)
                    .filter(|_| outs.len() > 1)
                    .map(|s| s.to_string());
                DroppedFrom::Output(c.id.clone(), out)
            }),
            AnyPins::In(pins) => pins.first().and_then(|p| {
                let c = &snarl[p.node];
                self.state
                    .input_names(&c.id)
                    .get(p.input)
                    .map(|i| DroppedFrom::Input(c.id.clone(), i.clone()))
            }),
        };
        let Some(from) = from else { return };
        ui.label(RichText::new("Add and connect").strong());
        let mut any = false;
        for t in registry::node_types() {
            if dropped_wire_fits(self.state, &from, t) {
                any = true;
                if ui
                    .button(pretty_kind(t.name))
                    .on_hover_text(t.doc)
                    .clicked()
                {
                    self.actions.push(CanvasAction::AddConnected(
                        t.name.to_string(),
                        [pos.x, pos.y],
                        from.clone(),
                    ));
                    ui.close();
                }
            }
        }
        if !any {
            ui.label("no node type fits this pin");
        }
    }

    fn has_node_menu(&mut self, _node: &CanvasNode) -> bool {
        true
    }

    fn show_node_menu(
        &mut self,
        node: NodeId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        ui: &mut Ui,
        snarl: &mut Snarl<CanvasNode>,
    ) {
        let id = snarl[node].id.clone();
        // Act on the selection when the clicked node is part of it, else on this node.
        let set: BTreeSet<String> = if self.state.selection.contains(&id) {
            self.state.selection.clone()
        } else {
            [id.clone()].into()
        };
        ui.label(RichText::new(&id).strong());
        if ui.button("Duplicate").clicked() {
            self.actions.push(CanvasAction::Duplicate(set.clone()));
            ui.close();
        }
        if ui.button("Copy").clicked() {
            self.actions.push(CanvasAction::Copy(set.clone()));
            ui.close();
        }
        if ui.button("Delete").clicked() {
            self.actions.push(CanvasAction::Delete(set));
            ui.close();
        }
    }
}

/// Whether node type `t` has a port that the dropped wire could connect to.
pub fn dropped_wire_fits(state: &EditorState, from: &DroppedFrom, t: &registry::NodeType) -> bool {
    match from {
        DroppedFrom::Output(id, out) => {
            let Some(ty) = state.output_type(id, out.as_deref()) else {
                return false;
            };
            t.inputs
                .iter()
                .any(|i| ports::compatible(&ty, &i.ty).is_ok())
        }
        DroppedFrom::Input(id, input) => {
            let Some(def) = state.node_type(id).and_then(|nt| nt.input(input)) else {
                return false;
            };
            t.outputs.iter().any(|o| {
                let oty = if o.ty == PortType::Value {
                    PortType::Float
                } else {
                    o.ty
                };
                ports::compatible(&oty, &def.ty).is_ok()
            })
        }
    }
}

fn link_hint(t: &PortType) -> String {
    match t {
        PortType::Lobe(k) => format!("wire a {} lobe", k.label()),
        PortType::Multiple => "wire dual scattering".into(),
        PortType::Coupling => "wire a coupling".into(),
        _ => "wire".into(),
    }
}
