//! The editor's state as plain data: the document (the source of truth), undo/redo, selection,
//! clipboard and the cached diagnostics. No UI and no threads here, so tests can poke it.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use tress_graph::registry::{self, NodeType};
use tress_graph::{Diagnostic, Document, InputValue, NodeDoc};

use crate::ports;

/// Where a node sits on the canvas, in canvas units (the `editor.positions` entry).
pub type NodePos = [f32; 2];

/// One undo step: the whole document before the edit and a label for the Edit menu.
#[derive(Clone, Debug)]
struct UndoEntry {
    doc: Document,
    label: String,
}

/// A copied set of nodes (with their positions), ready to be pasted.
#[derive(Clone, Debug, Default)]
pub struct Clipboard {
    /// The copied nodes, links between them kept, links to outside nodes kept by id.
    pub nodes: Vec<NodeDoc>,
    /// Their positions, same order as `nodes`.
    pub positions: Vec<NodePos>,
}

/// The editor's whole non-UI state.
#[derive(Debug)]
pub struct EditorState {
    /// The material document being edited: everything the canvas shows comes from here.
    pub doc: Document,
    /// The file the document was loaded from or last saved to.
    pub path: Option<PathBuf>,
    /// The document text as last saved or loaded, to tell whether there are unsaved changes.
    saved_json: String,
    dirty: bool,
    undo: Vec<UndoEntry>,
    redo: Vec<UndoEntry>,
    /// While `Some(key)`, edits carrying the same key merge into the step already pushed (a
    /// slider drag or a node move counts as one step).
    coalesce: Option<String>,
    /// Ids of the selected nodes.
    pub selection: BTreeSet<String>,
    /// The last copy.
    pub clipboard: Clipboard,
    /// Bumped on every change of the document (the preview and plots restart on it).
    pub revision: u64,
    /// Bumped when nodes or links change (the canvas is rebuilt on it), not on value edits.
    pub structure_revision: u64,
    /// Validation results of the current document, refreshed on every change.
    pub diagnostics: Vec<Diagnostic>,
    /// Warnings of the current document (`tress_graph::warnings`: a reversed glint range),
    /// shown beside their input; they stop nothing.
    pub warnings: Vec<Diagnostic>,
    /// A one-line message for the status bar (last action or refusal).
    pub status: String,
    /// Node-by-id and resolved-type tables of the current document, rebuilt with the
    /// diagnostics (the canvas asks them for every pin of every frame).
    index: crate::doc_index::DocIndex,
}

impl Default for EditorState {
    fn default() -> Self {
        Self::new_document()
    }
}

/// The document a fresh editor starts with: a material output wired to the three lobes.
pub fn starter_document() -> Document {
    let text = r#"{
  "format": "tress-material",
  "version": 1,
  "name": "untitled",
  "nodes": [
    {"id": "r", "type": "r_lobe", "inputs": {}},
    {"id": "tt", "type": "tt_lobe", "inputs": {}},
    {"id": "trt", "type": "trt_lobe", "inputs": {}},
    {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}}}
  ],
  "editor": {"positions": {"r": [40, 20], "tt": [40, 260], "trt": [40, 520], "out": [420, 240]}}
}"#;
    // The starter text is fixed and covered by a test; fall back to an empty document anyway.
    tress_graph::load_str(text, "<new>").unwrap_or_else(|_| Document {
        name: "untitled".into(),
        nodes: Vec::new(),
        editor: Value::Null,
    })
}

impl EditorState {
    /// A state holding the starter document, not tied to a file.
    pub fn new_document() -> Self {
        Self::from_document(starter_document(), None)
    }

    /// A state for a document loaded from `path` (or a new one when `None`).
    pub fn from_document(doc: Document, path: Option<PathBuf>) -> Self {
        let saved_json = doc.to_json_pretty();
        let mut s = EditorState {
            doc,
            path,
            saved_json,
            dirty: false,
            undo: Vec::new(),
            redo: Vec::new(),
            coalesce: None,
            selection: BTreeSet::new(),
            clipboard: Clipboard::default(),
            revision: 0,
            structure_revision: 0,
            diagnostics: Vec::new(),
            warnings: Vec::new(),
            status: String::new(),
            index: Default::default(),
        };
        s.ensure_positions();
        // Auto-placed positions are not a user edit: the file is still "saved".
        s.saved_json = s.doc.to_json_pretty();
        s.refresh_diagnostics();
        s
    }

    /// Marks the document as differing from its file (a recovered autosave).
    pub fn mark_unsaved(&mut self) {
        self.saved_json.clear();
        self.dirty = true;
    }

    /// Loads a graph file. A bad file gives the located error text and leaves nothing changed.
    pub fn open(path: &Path) -> Result<Self, String> {
        match tress_graph::load_file(path) {
            Ok(doc) => Ok(Self::from_document(doc, Some(path.to_path_buf()))),
            Err(d) => Err(format!("Could not open {}:\n{}", path.display(), d)),
        }
    }

    /// The folder relative paths in the document (texture maps) resolve against.
    pub fn base_dir(&self) -> PathBuf {
        self.path
            .as_ref()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| PathBuf::from("."))
    }

    /// True when the document differs from the file on disk (or from the new document).
    pub fn is_dirty(&self) -> bool {
        self.dirty
    }

    /// The window title: file name and a star for unsaved changes.
    pub fn title(&self) -> String {
        let name = self
            .path
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "untitled".into());
        format!(
            "{}{} — tress editor",
            name,
            if self.is_dirty() { " *" } else { "" }
        )
    }

    /// Saves atomically to `path` (temporary file then rename) and remembers it as the file.
    pub fn save_as(&mut self, path: &Path) -> std::io::Result<()> {
        crate::files::save_atomic(&self.doc.to_json_pretty(), path)?;
        self.path = Some(path.to_path_buf());
        self.saved_json = self.doc.to_json_pretty();
        self.dirty = false;
        self.status = format!("Saved {}", path.display());
        Ok(())
    }

    // ----- undo / redo -------------------------------------------------------------------

    /// Applies an edit to the document as one undo step. With `coalesce = Some(key)`, a run of
    /// edits with the same key (a slider drag) stays one step until [`Self::end_coalescing`].
    /// Returns whatever the edit returns.
    pub fn edit<R>(
        &mut self,
        label: &str,
        coalesce: Option<&str>,
        structural: bool,
        f: impl FnOnce(&mut Document) -> R,
    ) -> R {
        let merging = coalesce.is_some() && self.coalesce.as_deref() == coalesce;
        if !merging {
            self.undo.push(UndoEntry {
                doc: self.doc.clone(),
                label: label.to_string(),
            });
            self.coalesce = coalesce.map(str::to_string);
        }
        self.redo.clear();
        let r = f(&mut self.doc);
        self.changed(structural);
        r
    }

    /// Ends the current slider drag or node move: the next edit starts a new undo step.
    pub fn end_coalescing(&mut self) {
        self.coalesce = None;
    }

    /// Label of the step that undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|e| e.label.as_str())
    }

    /// Label of the step that redo would re-apply.
    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|e| e.label.as_str())
    }

    /// Number of steps that can be undone.
    pub fn undo_depth(&self) -> usize {
        self.undo.len()
    }

    /// Reverts the last step. Returns false when there is nothing to undo.
    pub fn undo(&mut self) -> bool {
        self.coalesce = None;
        let Some(e) = self.undo.pop() else {
            return false;
        };
        let current = std::mem::replace(&mut self.doc, e.doc);
        self.redo.push(UndoEntry {
            doc: current,
            label: e.label.clone(),
        });
        self.status = format!("Undo {}", e.label);
        self.changed(true);
        true
    }

    /// Re-applies the last undone step. Returns false when there is nothing to redo.
    pub fn redo(&mut self) -> bool {
        self.coalesce = None;
        let Some(e) = self.redo.pop() else {
            return false;
        };
        let current = std::mem::replace(&mut self.doc, e.doc);
        self.undo.push(UndoEntry {
            doc: current,
            label: e.label.clone(),
        });
        self.status = format!("Redo {}", e.label);
        self.changed(true);
        true
    }

    fn changed(&mut self, structural: bool) {
        self.revision += 1;
        self.dirty = self.doc.to_json_pretty() != self.saved_json;
        if structural {
            self.structure_revision += 1;
        }
        let ids: BTreeSet<String> = self.doc.nodes.iter().map(|n| n.id.clone()).collect();
        self.selection.retain(|s| ids.contains(s));
        self.refresh_diagnostics();
    }

    /// Re-runs validation (every error at once) for the error badges on nodes and inputs.
    pub fn refresh_diagnostics(&mut self) {
        self.index = crate::doc_index::DocIndex::build(&self.doc);
        self.diagnostics = tress_graph::validate(&self.doc, &self.base_dir()).0;
        self.warnings = tress_graph::warnings(&self.doc);
    }

    /// Diagnostics about one node (all of them, whatever input they name).
    pub fn node_diagnostics<'a>(&'a self, id: &'a str) -> impl Iterator<Item = &'a Diagnostic> {
        self.diagnostics
            .iter()
            .filter(move |d| d.node.as_deref() == Some(id))
    }

    /// Diagnostics about one input of one node.
    pub fn input_diagnostics<'a>(
        &'a self,
        id: &'a str,
        input: &'a str,
    ) -> impl Iterator<Item = &'a Diagnostic> {
        self.diagnostics
            .iter()
            .filter(move |d| d.node.as_deref() == Some(id) && d.input.as_deref() == Some(input))
    }

    // ----- lookups ---------------------------------------------------------------------

    /// The node with this id.
    pub fn node(&self, id: &str) -> Option<&NodeDoc> {
        self.index.node(&self.doc, id)
    }

    /// The concrete type of a node's output (a `Value` output resolved to float or color),
    /// as [`ports::resolved_output_type`] gives it but from the cached tables.
    pub fn output_type(&self, node: &str, output: Option<&str>) -> Option<registry::PortType> {
        self.index.output_type(&self.doc, node, output)
    }

    /// The names of a node's input pins, in pin order ([`crate::canvas::input_names`]).
    pub fn input_names(&self, id: &str) -> Vec<String> {
        self.node(id)
            .map(crate::canvas::input_names_of)
            .unwrap_or_default()
    }

    /// The registry entry of the node with this id.
    pub fn node_type(&self, id: &str) -> Option<&'static NodeType> {
        self.node(id).and_then(|n| registry::find(&n.kind))
    }

    /// The canvas position of a node, if the document has one.
    pub fn position(&self, id: &str) -> Option<NodePos> {
        position_of(&self.doc, id)
    }

    // ----- edits ----------------------------------------------------------------------

    /// Adds a node of registry type `kind` at `pos` with default inputs; returns its new id.
    pub fn add_node(&mut self, kind: &str, pos: NodePos) -> Result<String, String> {
        if registry::find(kind).is_none() {
            return Err(format!("unknown node type `{kind}`"));
        }
        let id = unique_id(&self.doc, kind);
        let node = NodeDoc {
            id: id.clone(),
            kind: kind.to_string(),
            inputs: BTreeMap::new(),
        };
        self.edit(&format!("add {kind}"), None, true, |doc| {
            doc.nodes.push(node);
            set_position(doc, &id, pos);
        });
        self.selection = [id.clone()].into();
        self.status = format!("Added {id}");
        Ok(id)
    }

    /// Deletes nodes and every link that pointed at them.
    pub fn delete_nodes(&mut self, ids: &BTreeSet<String>) {
        if ids.is_empty() {
            return;
        }
        let label = format!("delete {}", join_ids(ids));
        self.edit(&label, None, true, |doc| {
            doc.nodes.retain(|n| !ids.contains(&n.id));
            for n in &mut doc.nodes {
                n.inputs.retain(
                    |_, v| !matches!(v, InputValue::Link { from, .. } if ids.contains(from)),
                );
            }
            for id in ids {
                remove_position(doc, id);
            }
        });
        self.status = format!("Deleted {}", join_ids(ids));
    }

    /// Copies nodes (with their positions) to the clipboard.
    pub fn copy(&mut self, ids: &BTreeSet<String>) {
        let nodes: Vec<NodeDoc> = self
            .doc
            .nodes
            .iter()
            .filter(|n| ids.contains(&n.id))
            .cloned()
            .collect();
        let positions = nodes
            .iter()
            .map(|n| self.position(&n.id).unwrap_or([0.0, 0.0]))
            .collect();
        self.status = format!("Copied {} node(s)", nodes.len());
        self.clipboard = Clipboard { nodes, positions };
    }

    /// Pastes the clipboard, offset by `offset`: new ids, links among the pasted nodes
    /// re-pointed to the copies, links to nodes still in the document kept. Returns new ids.
    pub fn paste(&mut self, offset: [f32; 2]) -> Vec<String> {
        if self.clipboard.nodes.is_empty() {
            return Vec::new();
        }
        let clip = self.clipboard.clone();
        let new_ids = self.edit("paste", None, true, |doc| {
            let mut renamed: BTreeMap<String, String> = BTreeMap::new();
            let mut fresh = Vec::new();
            for n in &clip.nodes {
                let id = unique_id(doc, &n.id);
                renamed.insert(n.id.clone(), id.clone());
                // Reserve the id right away so the next copy does not take it too.
                doc.nodes.push(NodeDoc {
                    id: id.clone(),
                    kind: n.kind.clone(),
                    inputs: BTreeMap::new(),
                });
                fresh.push(id);
            }
            let existing: BTreeSet<String> = doc.nodes.iter().map(|n| n.id.clone()).collect();
            for (i, n) in clip.nodes.iter().enumerate() {
                let mut inputs = n.inputs.clone();
                inputs.retain(|_, v| match v {
                    InputValue::Link { from, .. } => {
                        renamed.contains_key(from) || existing.contains(from)
                    }
                    _ => true,
                });
                for v in inputs.values_mut() {
                    if let InputValue::Link { from, .. } = v {
                        if let Some(r) = renamed.get(from) {
                            *from = r.clone();
                        }
                    }
                }
                let id = &fresh[i];
                if let Some(slot) = doc.nodes.iter_mut().find(|d| &d.id == id) {
                    slot.inputs = inputs;
                }
                let p = clip.positions[i];
                set_position(doc, id, [p[0] + offset[0], p[1] + offset[1]]);
            }
            fresh
        });
        self.selection = new_ids.iter().cloned().collect();
        self.status = format!("Pasted {} node(s)", new_ids.len());
        new_ids
    }

    /// Duplicates nodes next to themselves (copy + paste, the clipboard left as it was).
    pub fn duplicate(&mut self, ids: &BTreeSet<String>) -> Vec<String> {
        let saved = self.clipboard.clone();
        self.copy(ids);
        let out = self.paste([40.0, 40.0]);
        self.clipboard = saved;
        self.status = format!("Duplicated {} node(s)", out.len());
        out
    }

    /// Sets one input to a literal value (or back to its default with `None`). `coalesce`
    /// true merges a drag into one undo step.
    pub fn set_input(
        &mut self,
        node: &str,
        input: &str,
        value: Option<InputValue>,
        coalesce: bool,
    ) {
        let key = format!("set:{node}:{input}");
        let label = format!("set {node}.{input}");
        self.edit(&label, coalesce.then_some(key.as_str()), false, |doc| {
            if let Some(n) = doc.nodes.iter_mut().find(|n| n.id == node) {
                match value {
                    Some(v) => {
                        n.inputs.insert(input.to_string(), v);
                    }
                    None => {
                        n.inputs.remove(input);
                    }
                }
            }
        });
    }

    /// Wires output `output` of `from` into `input` of `to`. Refused (document unchanged)
    /// with the reason when the port types do not match or the link would make a cycle.
    pub fn connect(
        &mut self,
        from: &str,
        output: Option<&str>,
        to: &str,
        input: &str,
    ) -> Result<(), String> {
        if let Err(reason) = ports::check_link(&self.doc, from, output, to, input) {
            self.status = format!("Cannot connect {from} → {to}.{input}: {reason}");
            return Err(reason);
        }
        let link = InputValue::Link {
            from: from.to_string(),
            output: output.map(str::to_string),
        };
        self.edit(
            &format!("connect {from} → {to}.{input}"),
            None,
            true,
            |doc| {
                if let Some(n) = doc.nodes.iter_mut().find(|n| n.id == to) {
                    n.inputs.insert(input.to_string(), link);
                }
            },
        );
        self.status = format!("Connected {from} → {to}.{input}");
        Ok(())
    }

    /// Removes the link into `input` of `node` (the input falls back to its default).
    pub fn disconnect(&mut self, node: &str, input: &str) {
        let linked = self
            .node(node)
            .and_then(|n| n.inputs.get(input))
            .is_some_and(|v| matches!(v, InputValue::Link { .. }));
        if !linked {
            return;
        }
        self.edit(&format!("disconnect {node}.{input}"), None, true, |doc| {
            if let Some(n) = doc.nodes.iter_mut().find(|n| n.id == node) {
                n.inputs.remove(input);
            }
        });
    }

    /// Moves a node; a drag (`coalesce` true) is one undo step.
    pub fn move_node(&mut self, id: &str, pos: NodePos, coalesce: bool) {
        if self.position(id) == Some(pos) {
            return;
        }
        self.edit("move", coalesce.then_some("move"), false, |doc| {
            set_position(doc, id, pos);
        });
    }

    /// Renames the material.
    pub fn set_name(&mut self, name: &str) {
        self.edit("rename", Some("rename"), false, |doc| {
            doc.name = name.to_string()
        });
    }

    /// Lays every node out again by link depth (outputs on the right, their inputs in
    /// columns to the left, stacked by their height on the canvas). One undo step.
    pub fn tidy(&mut self) {
        let depth = link_depths(&self.doc);
        let max_depth = depth.values().copied().max().unwrap_or(0);
        let mut next_y: BTreeMap<usize, f32> = BTreeMap::new();
        let mut placed = Vec::new();
        for n in &self.doc.nodes {
            let d = depth.get(&n.id).copied().unwrap_or(0);
            let rows = registry::find(&n.kind)
                .map_or(n.inputs.len(), |t| t.inputs.len().max(t.outputs.len()));
            let h = 46.0 + 23.0 * rows as f32;
            let y = next_y.entry(d).or_insert(0.0);
            placed.push((n.id.clone(), [40.0 + 420.0 * (max_depth - d) as f32, *y]));
            *y += h + 24.0;
        }
        // Center each column on the tallest one so wires run short.
        let tallest = next_y.values().copied().fold(0.0, f32::max);
        self.edit("tidy layout", None, false, |doc| {
            for (id, p) in placed {
                let d = depth.get(&id).copied().unwrap_or(0);
                let off = (tallest - next_y.get(&d).copied().unwrap_or(0.0)) / 2.0;
                set_position(doc, &id, [p[0], p[1] + off]);
            }
        });
    }

    /// Gives every node without a stored position one, laid out by link depth (outputs on
    /// the right), so a file written by hand opens tidy.
    fn ensure_positions(&mut self) {
        let missing: Vec<String> = self
            .doc
            .nodes
            .iter()
            .filter(|n| position_of(&self.doc, &n.id).is_none())
            .map(|n| n.id.clone())
            .collect();
        if missing.is_empty() {
            return;
        }
        let depth = link_depths(&self.doc);
        let max_depth = depth.values().copied().max().unwrap_or(0);
        let mut rows: BTreeMap<usize, usize> = BTreeMap::new();
        for id in missing {
            let d = depth.get(&id).copied().unwrap_or(0);
            let row = rows.entry(d).or_insert(0);
            let x = 40.0 + 340.0 * (max_depth - d) as f32;
            let y = 20.0 + 250.0 * *row as f32;
            *row += 1;
            set_position(&mut self.doc, &id, [x, y]);
        }
    }
}

/// Depth of each node counted from the outputs: 0 for nodes nothing reads, +1 per link hop
/// (the longest path to a node nothing reads). Linear in nodes and links: nodes are taken
/// once all their readers are placed. Nodes on a cycle (invalid, but a file may have them)
/// keep the depth their placed readers give them.
fn link_depths(doc: &Document) -> BTreeMap<String, usize> {
    let mut at: HashMap<&str, usize> = HashMap::with_capacity(doc.nodes.len());
    for (i, n) in doc.nodes.iter().enumerate() {
        at.entry(n.id.as_str()).or_insert(i);
    }
    // sources[i]: the nodes node i reads (one entry per link); readers[j]: how many links
    // read node j.
    let sources: Vec<Vec<usize>> = doc
        .nodes
        .iter()
        .map(|n| {
            n.inputs
                .values()
                .filter_map(|v| match v {
                    InputValue::Link { from, .. } => at.get(from.as_str()).copied(),
                    _ => None,
                })
                .collect()
        })
        .collect();
    let mut readers = vec![0usize; doc.nodes.len()];
    for s in &sources {
        for &j in s {
            readers[j] += 1;
        }
    }
    let mut depth = vec![0usize; doc.nodes.len()];
    let mut ready: Vec<usize> = (0..doc.nodes.len()).filter(|&i| readers[i] == 0).collect();
    while let Some(i) = ready.pop() {
        for &j in &sources[i] {
            depth[j] = depth[j].max(depth[i] + 1);
            readers[j] -= 1;
            if readers[j] == 0 {
                ready.push(j);
            }
        }
    }
    doc.nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            (
                n.id.clone(),
                depth[at.get(n.id.as_str()).copied().unwrap_or(i)],
            )
        })
        .collect()
}

fn join_ids(ids: &BTreeSet<String>) -> String {
    ids.iter().cloned().collect::<Vec<_>>().join(", ")
}

/// A node id not yet used: `base`, then `base_2`, `base_3`, ...
pub fn unique_id(doc: &Document, base: &str) -> String {
    let taken = |id: &str| doc.nodes.iter().any(|n| n.id == id);
    // A pasted `r_2` becomes `r_3`, not `r_2_2`.
    let stem = match base.rsplit_once('_') {
        Some((s, n)) if !s.is_empty() && n.parse::<u32>().is_ok() => s,
        _ => base,
    };
    if !taken(base) {
        return base.to_string();
    }
    (2..)
        .map(|i| format!("{stem}_{i}"))
        .find(|id| !taken(id))
        .unwrap_or_else(|| format!("{stem}_x"))
}

/// How far from the origin a node may sit, canvas units: a position of 1e38 made egui panic
/// ("negative desired size") once the canvas transform lost all precision; at 1e6 an f32 still
/// resolves a sixteenth of a unit.
pub const MAX_CANVAS_COORD: f32 = 1e6;

/// The position stored for `id` in `doc.editor.positions`, clamped to
/// ±[`MAX_CANVAS_COORD`] (a non-finite one counts as none).
pub fn position_of(doc: &Document, id: &str) -> Option<NodePos> {
    let p = doc.editor.get("positions")?.get(id)?.as_array()?;
    let x = p.first()?.as_f64()? as f32;
    let y = p.get(1)?.as_f64()? as f32;
    let c = |v: f32| v.clamp(-MAX_CANVAS_COORD, MAX_CANVAS_COORD);
    (x.is_finite() && y.is_finite()).then_some([c(x), c(y)])
}

/// Stores a position in `doc.editor.positions`, creating the objects when needed. Positions
/// are rounded to whole canvas units so saved files diff quietly.
pub fn set_position(doc: &mut Document, id: &str, pos: NodePos) {
    if !doc.editor.is_object() {
        doc.editor = json!({});
    }
    let ed = doc.editor.as_object_mut().expect("made an object above");
    let positions = ed.entry("positions").or_insert_with(|| json!({}));
    if !positions.is_object() {
        *positions = json!({});
    }
    positions
        .as_object_mut()
        .expect("made an object above")
        .insert(
            id.to_string(),
            json!([pos[0].round() as i64, pos[1].round() as i64]),
        );
}

fn remove_position(doc: &mut Document, id: &str) {
    if let Some(p) = doc
        .editor
        .get_mut("positions")
        .and_then(|p| p.as_object_mut())
    {
        p.remove(id);
    }
}
