//! The node canvas: the tress document mapped onto an egui-snarl graph and back.
//!
//! The document is the source of truth. The snarl is a view kept in step incrementally
//! (so egui-snarl's node ids, selection and draw order survive edits): nodes, wires and
//! positions are reconciled from the document after every change; user gestures on the
//! canvas (wire, move, menus, widgets) become document edits through [`EditorState`].

use std::collections::{BTreeMap, BTreeSet, HashMap};

use egui_snarl::{InPinId, NodeId, OutPinId, Snarl};
use tress_graph::registry;
use tress_graph::{Document, InputValue, NodeDoc};

use crate::ports;
use crate::state::{position_of, EditorState};

/// What a canvas node holds: the id of the document node it shows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CanvasNode {
    /// The document node id.
    pub id: String,
    /// Its type, to notice an id that changed type (undo across delete + add).
    pub kind: String,
}

/// A wire as the document spells it: `from[.output] → to.input`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct DocLink {
    /// Source node id.
    pub from: String,
    /// Source output name (None: the node's only/first output).
    pub output: Option<String>,
    /// Target node id.
    pub to: String,
    /// Target input name.
    pub input: String,
}

/// The names of a node's input pins, in pin order: the registry's inputs, then any extra
/// inputs a (bad) document gives, so nothing in the file is hidden.
pub fn input_names(doc: &Document, id: &str) -> Vec<String> {
    doc.nodes
        .iter()
        .find(|n| n.id == id)
        .map(input_names_of)
        .unwrap_or_default()
}

/// The names of node `n`'s input pins, in pin order (see [`input_names`]).
pub fn input_names_of(n: &NodeDoc) -> Vec<String> {
    let mut names: Vec<String> = registry::find(&n.kind)
        .map(|t| t.inputs.iter().map(|i| i.name.to_string()).collect())
        .unwrap_or_default();
    for k in n.inputs.keys() {
        if !names.contains(k) {
            names.push(k.clone());
        }
    }
    names
}

/// The names of a node's output pins, in pin order.
pub fn output_names(kind: &str) -> Vec<&'static str> {
    registry::find(kind)
        .map(|t| t.outputs.iter().map(|o| o.name).collect())
        .unwrap_or_default()
}

/// Every link in the document, in a stable order.
pub fn doc_links(doc: &Document) -> BTreeSet<DocLink> {
    let mut out = BTreeSet::new();
    for n in &doc.nodes {
        for (input, v) in &n.inputs {
            if let InputValue::Link { from, output } = v {
                out.insert(DocLink {
                    from: from.clone(),
                    output: output.clone(),
                    to: n.id.clone(),
                    input: input.clone(),
                });
            }
        }
    }
    out
}

/// The canvas view of a document plus the id maps between the two.
#[derive(Default)]
pub struct Canvas {
    /// The egui-snarl graph shown on screen.
    pub snarl: Snarl<CanvasNode>,
    by_id: BTreeMap<String, NodeId>,
    synced_revision: Option<u64>,
    /// Each node's size as last drawn, graph units.
    pub node_sizes: BTreeMap<NodeId, egui::Vec2>,
    /// Whether the view is still to be fitted to the graph (after opening a document): until
    /// every node has been drawn, and so measured, the fit uses a typical node size.
    pub fit_pending: bool,
    /// The canvas area (screen points) and graph bounds the last fit was made for.
    pub fit_last: Option<(egui::Rect, egui::Rect)>,
    /// Frames fitted since the fit was asked for.
    pub fit_frames: u32,
    /// The nodes the pending fit frames (`None`: the whole graph), set by
    /// [`Canvas::fit_nodes`] (the F key).
    pub fit_only: Option<BTreeSet<NodeId>>,
}

/// Room left around the graph when the view is fitted to it, graph units.
const FIT_MARGIN: f32 = 24.0;
/// A node's size before it has been drawn (graph units): about the widest lobe node.
pub const UNDRAWN_NODE: egui::Vec2 = egui::vec2(400.0, 160.0);

impl Canvas {
    /// A canvas showing `doc`, its view to be fitted to the graph.
    pub fn from_document(doc: &Document) -> Self {
        let mut c = Canvas::default();
        c.sync_from(doc);
        c.fit_view();
        c
    }

    /// Asks for the view to be fitted to the graph in the next frames.
    pub fn fit_view(&mut self) {
        self.fit_pending = true;
        self.fit_last = None;
        self.fit_frames = 0;
        self.fit_only = None;
    }

    /// Asks for the view to be fitted to these nodes in the next frames (framing the
    /// selection); an empty set frames the whole graph.
    pub fn fit_nodes(&mut self, nodes: BTreeSet<NodeId>) {
        self.fit_view();
        self.fit_only = (!nodes.is_empty()).then_some(nodes);
    }

    /// The bounds of every node (of the nodes being framed, see [`Canvas::fit_nodes`]) in graph
    /// coordinates, from its position and its size as last
    /// drawn (a typical size before it is drawn); and whether every node was measured.
    /// `None` for an empty graph.
    pub fn graph_bounds(&self) -> Option<(egui::Rect, bool)> {
        let mut bounds = egui::Rect::NOTHING;
        let mut measured = true;
        for (id, pos, _) in self.snarl.nodes_pos_ids() {
            if self
                .fit_only
                .as_ref()
                .is_some_and(|only| !only.contains(&id))
            {
                continue;
            }
            let size = self.node_sizes.get(&id).copied().unwrap_or_else(|| {
                measured = false;
                UNDRAWN_NODE
            });
            bounds = bounds.union(egui::Rect::from_min_size(pos, size));
        }
        bounds.is_positive().then_some((bounds, measured))
    }

    /// The snarl node showing document node `id`.
    pub fn node_id(&self, id: &str) -> Option<NodeId> {
        self.by_id.get(id).copied()
    }

    /// The document node id shown by snarl node `n`.
    pub fn doc_id(&self, n: NodeId) -> Option<&str> {
        self.snarl.get_node(n).map(|c| c.id.as_str())
    }

    /// Brings the canvas in step with the state's document when it changed.
    pub fn sync(&mut self, state: &EditorState) {
        if self.synced_revision == Some(state.revision) {
            return;
        }
        self.sync_from(&state.doc);
        self.synced_revision = Some(state.revision);
    }

    /// Reconciles nodes, wires and positions with `doc`, touching only what differs.
    pub fn sync_from(&mut self, doc: &Document) {
        // Nodes gone or changed type.
        let wanted: BTreeMap<&str, &str> = doc
            .nodes
            .iter()
            .map(|n| (n.id.as_str(), n.kind.as_str()))
            .collect();
        let stale: Vec<(String, NodeId)> = self
            .by_id
            .iter()
            .filter(|(id, nid)| {
                wanted.get(id.as_str()).copied()
                    != self.snarl.get_node(**nid).map(|c| c.kind.as_str())
            })
            .map(|(id, nid)| (id.clone(), *nid))
            .collect();
        for (id, nid) in stale {
            if self.snarl.get_node(nid).is_some() {
                self.snarl.remove_node(nid);
            }
            self.by_id.remove(&id);
        }
        // New nodes, and positions.
        for (i, n) in doc.nodes.iter().enumerate() {
            let pos = position_of(doc, &n.id).unwrap_or([40.0 + 30.0 * i as f32, 40.0]);
            let pos = egui::pos2(pos[0], pos[1]);
            match self.by_id.get(&n.id) {
                Some(&nid) => {
                    if let Some(info) = self.snarl.get_node_info_mut(nid) {
                        // The document rounds positions: only move when it really differs.
                        if (info.pos.x.round(), info.pos.y.round()) != (pos.x, pos.y) {
                            info.pos = pos;
                        }
                    }
                }
                None => {
                    let nid = self.snarl.insert_node(
                        pos,
                        CanvasNode {
                            id: n.id.clone(),
                            kind: n.kind.clone(),
                        },
                    );
                    self.by_id.insert(n.id.clone(), nid);
                }
            }
        }
        // Wires (the input names of each node looked up once, not per link by a scan).
        let by_doc_id: HashMap<&str, &NodeDoc> =
            doc.nodes.iter().rev().map(|n| (n.id.as_str(), n)).collect();
        let mut want_wires = BTreeSet::new();
        for l in doc_links(doc) {
            let names = by_doc_id
                .get(l.to.as_str())
                .map(|n| input_names_of(n))
                .unwrap_or_default();
            if let Some(w) = self.wire_for(&names, &l) {
                want_wires.insert(w);
            }
        }
        let have: BTreeSet<(OutPinId, InPinId)> = self.snarl.wires().collect();
        for w in have.difference(&want_wires) {
            self.snarl.disconnect(w.0, w.1);
        }
        for w in want_wires.difference(&have) {
            self.snarl.connect(w.0, w.1);
        }
    }

    /// The snarl pins of a document link (None if a node or port is missing: the validator
    /// reports that; the canvas just draws no wire).
    fn wire_for(&self, to_inputs: &[String], l: &DocLink) -> Option<(OutPinId, InPinId)> {
        let from = self.node_id(&l.from)?;
        let to = self.node_id(&l.to)?;
        let from_kind = &self.snarl.get_node(from)?.kind;
        let t = registry::find(from_kind)?;
        let (out_idx, _) = ports::find_output(t, l.output.as_deref())?;
        let in_idx = to_inputs.iter().position(|n| n == &l.input)?;
        Some((
            OutPinId {
                node: from,
                output: out_idx,
            },
            InPinId {
                node: to,
                input: in_idx,
            },
        ))
    }

    /// The document link a snarl wire stands for (the reverse of the mapping above).
    pub fn link_for(&self, doc: &Document, from: OutPinId, to: InPinId) -> Option<DocLink> {
        let f = self.snarl.get_node(from.node)?;
        let t = self.snarl.get_node(to.node)?;
        let outs = output_names(&f.kind);
        let output = outs.get(from.output)?;
        let input = input_names(doc, &t.id).get(to.input)?.clone();
        Some(DocLink {
            from: f.id.clone(),
            // A single-output node links without naming the output, as files do.
            output: (outs.len() > 1).then(|| output.to_string()),
            to: t.id.clone(),
            input,
        })
    }

    /// All wires of the canvas read back as document links.
    pub fn links(&self, doc: &Document) -> BTreeSet<DocLink> {
        self.snarl
            .wires()
            .filter_map(|(o, i)| self.link_for(doc, o, i))
            .collect()
    }

    /// Node positions as the canvas has them (rounded like the document stores them).
    pub fn positions(&self) -> BTreeMap<String, [f32; 2]> {
        self.snarl
            .nodes_info()
            .map(|n| (n.value.id.clone(), [n.pos.x.round(), n.pos.y.round()]))
            .collect()
    }

    /// Writes positions the user dragged on the canvas back into the document. While
    /// `dragging`, moves merge into one undo step.
    pub fn push_positions(&self, state: &mut EditorState, dragging: bool) {
        for (id, p) in self.positions() {
            if state.position(&id) != Some(p) {
                state.move_node(&id, p, dragging);
            }
        }
    }
}

/// The view transform (graph coordinates to screen points) that shows `graph` whole and
/// centered in `screen`, never magnified beyond 1:1 nor shrunk below a fifth.
pub fn fit_transform(graph: egui::Rect, screen: egui::Rect) -> egui::emath::TSTransform {
    let g = graph.expand(FIT_MARGIN);
    let scale = (screen.width() / g.width())
        .min(screen.height() / g.height())
        .clamp(0.2, 1.0);
    egui::emath::TSTransform::new(
        screen.center().to_vec2() - g.center().to_vec2() * scale,
        scale,
    )
}
