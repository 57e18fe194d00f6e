//! The graph document: the pinned JSON format, its versions and migrations, loading with
//! located errors and pretty saving with a stable order.

use crate::diag::{suggestion, Diagnostic, Diagnostics};
use serde::{Serialize, Serializer};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// The `format` tag every material file carries.
pub const FORMAT_TAG: &str = "tress-material";
/// The version this build writes (and the newest it reads).
pub const CURRENT_VERSION: u64 = 1;
/// The oldest version this build can upgrade.
pub const OLDEST_VERSION: u64 = 1;

/// A material graph as written in a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// Display name of the material.
    pub name: String,
    /// The nodes, in document order (saving keeps this order).
    pub nodes: Vec<NodeDoc>,
    /// UI-only state (node positions, ...), kept verbatim; the compiler ignores it.
    pub editor: Value,
}

impl Default for Document {
    fn default() -> Self {
        Document {
            name: String::new(),
            nodes: Vec::new(),
            editor: Value::Object(Map::new()),
        }
    }
}

/// One node: its unique id, type and the inputs the document gives (the rest take defaults).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NodeDoc {
    /// Unique id within the document (links name it).
    pub id: String,
    /// Node type (the `type` field of the JSON).
    #[serde(rename = "type")]
    pub kind: String,
    /// Given inputs, by name (sorted: stable files).
    pub inputs: BTreeMap<String, InputValue>,
}

/// The value of one input: a literal or a link to another node's output.
#[derive(Clone, Debug, PartialEq)]
pub enum InputValue {
    /// A number.
    Float(f64),
    /// A color `[r, g, b]` (linear).
    Color([f64; 3]),
    /// A boolean.
    Bool(bool),
    /// A string: an enum choice or a file path.
    Enum(String),
    /// A link to output `output` of node `from` (`None`: the node's only output).
    Link {
        /// Id of the source node.
        from: String,
        /// Output port of the source node; may be left out when it has one output.
        output: Option<String>,
    },
}

impl InputValue {
    /// A short description for messages ("the number 3", "a link from 'x'").
    pub fn describe(&self) -> String {
        match self {
            InputValue::Float(v) => format!("the number {v}"),
            InputValue::Color(c) => format!("the color [{}, {}, {}]", c[0], c[1], c[2]),
            InputValue::Bool(b) => format!("the boolean {b}"),
            InputValue::Enum(s) => format!("the string \"{s}\""),
            InputValue::Link { from, output } => match output {
                Some(o) => format!("a link from '{from}'.'{o}'"),
                None => format!("a link from '{from}'"),
            },
        }
    }
}

/// Writes a number so that integers stay integers (`-5`, not `-5.0`) and others round-trip.
fn serialize_number<S: Serializer>(v: f64, s: S) -> Result<S::Ok, S::Error> {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        s.serialize_i64(v as i64)
    } else {
        s.serialize_f64(v)
    }
}

struct Num(f64);
impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_number(self.0, s)
    }
}

impl Serialize for InputValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            InputValue::Float(v) => serialize_number(*v, s),
            InputValue::Color(c) => [Num(c[0]), Num(c[1]), Num(c[2])].serialize(s),
            InputValue::Bool(b) => s.serialize_bool(*b),
            InputValue::Enum(e) => s.serialize_str(e),
            InputValue::Link { from, output } => {
                let mut m = s.serialize_map(None)?;
                m.serialize_entry("from", from)?;
                if let Some(o) = output {
                    m.serialize_entry("output", o)?;
                }
                m.end()
            }
        }
    }
}

/// The file layout, fields in the order they are written.
#[derive(Serialize)]
struct FileOut<'a> {
    format: &'a str,
    version: u64,
    name: &'a str,
    nodes: &'a [NodeDoc],
    editor: &'a Value,
}

impl Document {
    /// The document as pretty JSON: keys in a fixed order (format, version, name, nodes,
    /// editor; inputs sorted), nodes in document order, number arrays on one line.
    pub fn to_json_pretty(&self) -> String {
        let out = FileOut {
            format: FORMAT_TAG,
            version: CURRENT_VERSION,
            name: &self.name,
            nodes: &self.nodes,
            editor: &self.editor,
        };
        // Serializing plain data to a String cannot fail: no map has non-string keys.
        let text = serde_json::to_string_pretty(&out).unwrap_or_default();
        let mut s = collapse_number_arrays(&text);
        s.push('\n');
        s
    }

    /// Saves atomically (see `tress_io::write_atomic`: a synced temporary sibling renamed
    /// over `path`, the directory synced), so a crash never leaves a half-written graph.
    pub fn save_atomic(&self, path: &Path) -> std::io::Result<()> {
        tress_io::write_atomic(path, self.to_json_pretty().as_bytes())
    }

    /// The node with id `id`.
    pub fn node(&self, id: &str) -> Option<&NodeDoc> {
        self.nodes.iter().find(|n| n.id == id)
    }
}

/// Puts arrays holding only numbers (colors, positions) on one line: `[0.25, 0.15, 0.08]`.
fn collapse_number_arrays(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if line.ends_with('[') {
            let mut items = Vec::new();
            let mut j = i + 1;
            let mut close = None;
            while j < lines.len() {
                let t = lines[j].trim();
                if t.starts_with(']') {
                    close = Some(t);
                    break;
                }
                let item = t.trim_end_matches(',');
                if item.parse::<f64>().is_err() {
                    break;
                }
                items.push(item);
                j += 1;
            }
            if let Some(close) = close.filter(|_| !items.is_empty()) {
                out.push_str(line);
                out.push_str(&items.join(", "));
                out.push_str(close);
                out.push('\n');
                i = j + 1;
                continue;
            }
        }
        out.push_str(line);
        out.push('\n');
        i += 1;
    }
    out.pop();
    out
}

/// One JSON-level upgrade step: turns a file of version `from` into one of version `from + 1`.
pub struct Migration {
    /// The version this step reads.
    pub from: u64,
    /// What changed (shown by tools that report upgrades).
    pub description: &'static str,
    /// Rewrites the document object in place; an error names what could not be upgraded.
    pub apply: fn(&mut Map<String, Value>) -> Result<(), String>,
}

/// The upgrade chain of this build: step `k` upgrades version `OLDEST_VERSION + k`. Version 1
/// is the first released format, so the chain is empty; a version 2 appends its step here.
pub const MIGRATIONS: &[Migration] = &[];

/// Upgrades a parsed document object from `version` to `target` through `chain`, one step at
/// a time, and sets its `version` field; an error names the missing or failing step.
pub fn migrate(
    obj: &mut Map<String, Value>,
    version: u64,
    target: u64,
    chain: &[Migration],
) -> Result<(), String> {
    let mut v = version;
    while v < target {
        let step = chain
            .iter()
            .find(|m| m.from == v)
            .ok_or_else(|| format!("no upgrade from version {v} to {}", v + 1))?;
        (step.apply)(obj).map_err(|e| format!("upgrading version {v} → {}: {e}", v + 1))?;
        v += 1;
    }
    obj.insert("version".into(), Value::from(target));
    Ok(())
}

const TOP_KEYS: &[&str] = &["format", "version", "name", "nodes", "editor"];
const NODE_KEYS: &[&str] = &["id", "type", "inputs"];

/// Parses and upgrades a document from JSON text. `origin` (usually the file path) is put in
/// every diagnostic. Structural problems are all reported at once; semantic checks (node types,
/// links, ranges) are [`crate::validate`]'s.
pub fn load_str(text: &str, origin: &str) -> Result<Document, Diagnostics> {
    load_inner(text).map_err(|d| d.with_origin(origin).locate_in(text))
}

/// Reads and parses a document file (see [`load_str`]).
pub fn load_file(path: &Path) -> Result<Document, Diagnostics> {
    let origin = path.display().to_string();
    let text = read_graph_text(path)?;
    load_str(&text, &origin)
}

/// Reads a graph file's text, bounded by `tress_io::limits::GRAPH_BYTES` (devices, FIFOs and
/// directories are refused before reading); the error names the file.
pub fn read_graph_text(path: &Path) -> Result<String, Diagnostics> {
    tress_io::read_text_bounded(path, tress_io::limits::GRAPH_BYTES).map_err(|e| {
        Diagnostics::from(Diagnostic::global(e.to_string()))
            .with_origin(&path.display().to_string())
    })
}

fn load_inner(text: &str) -> Result<Document, Diagnostics> {
    let value: Value = serde_json::from_str(text).map_err(|e| {
        let mut msg = e.to_string();
        // serde_json appends " at line L column C"; the location is given separately.
        if let Some(at) = msg.rfind(" at line ") {
            msg.truncate(at);
        }
        Diagnostics::from(Diagnostic {
            line: Some(e.line()),
            column: Some(e.column()),
            ..Diagnostic::global(format!("malformed JSON: {msg}"))
        })
    })?;
    let Value::Object(mut obj) = value else {
        return Err(Diagnostic::global(
            "a material file must be a JSON object with \"format\": \"tress-material\"",
        )
        .into());
    };
    match obj.get("format") {
        Some(Value::String(s)) if s == FORMAT_TAG => {}
        Some(other) => {
            return Err(Diagnostic::global(format!(
                "wrong format tag {other}: expected \"format\": \"{FORMAT_TAG}\" (is this a tress material file?)"
            ))
            .into())
        }
        None => {
            return Err(Diagnostic::global(format!(
                "missing \"format\": \"{FORMAT_TAG}\" (is this a tress material file?)"
            ))
            .into())
        }
    }
    let version = match obj.get("version") {
        Some(Value::Number(n)) if n.as_u64().is_some() => n.as_u64().unwrap_or(0),
        Some(other) => {
            return Err(Diagnostic::global(format!(
                "\"version\" must be a whole number, got {other}"
            ))
            .into())
        }
        None => return Err(Diagnostic::global("missing \"version\"").into()),
    };
    if version > CURRENT_VERSION {
        return Err(Diagnostic::global(format!(
            "version {version} is newer than this tress supports (newest: {CURRENT_VERSION}); \
             upgrade tress to open this file"
        ))
        .into());
    }
    if version < OLDEST_VERSION {
        return Err(Diagnostic::global(format!(
            "version {version} is older than any released tress-material format (oldest: {OLDEST_VERSION})"
        ))
        .into());
    }
    migrate(&mut obj, version, CURRENT_VERSION, MIGRATIONS)
        .map_err(|e| Diagnostics::from(Diagnostic::global(e)))?;
    document_from_object(&obj)
}

/// Builds the document from an upgraded JSON object, reporting every structural problem.
pub(crate) fn document_from_object(obj: &Map<String, Value>) -> Result<Document, Diagnostics> {
    let mut diags = Diagnostics::default();
    for key in obj.keys() {
        if !TOP_KEYS.contains(&key.as_str()) {
            diags.push(Diagnostic::global(format!(
                "unknown top-level field \"{key}\"{}",
                suggestion(key, TOP_KEYS.iter().copied())
            )));
        }
    }
    let name = match obj.get("name") {
        None => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => {
            diags.push(Diagnostic::global(format!(
                "\"name\" must be a string, got {other}"
            )));
            String::new()
        }
    };
    let editor = obj
        .get("editor")
        .cloned()
        .unwrap_or_else(|| Value::Object(Map::new()));
    let mut nodes = Vec::new();
    match obj.get("nodes") {
        Some(Value::Array(items)) => {
            for (index, item) in items.iter().enumerate() {
                if let Some(n) = node_from_value(index, item, &mut diags) {
                    nodes.push(n);
                }
            }
        }
        Some(other) => diags.push(Diagnostic::global(format!(
            "\"nodes\" must be an array of nodes, got {}",
            json_kind(other)
        ))),
        None => diags.push(Diagnostic::global("missing \"nodes\" (an array of nodes)")),
    }
    if diags.is_empty() {
        Ok(Document {
            name,
            nodes,
            editor,
        })
    } else {
        Err(diags)
    }
}

fn json_kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn node_from_value(index: usize, item: &Value, diags: &mut Diagnostics) -> Option<NodeDoc> {
    let Value::Object(obj) = item else {
        diags.push(Diagnostic::global(format!(
            "nodes[{index}] must be an object with \"id\", \"type\" and \"inputs\", got {}",
            json_kind(item)
        )));
        return None;
    };
    let id = match obj.get("id") {
        Some(Value::String(s)) if !s.is_empty() => s.clone(),
        Some(Value::String(_)) => {
            diags.push(Diagnostic::global(format!("nodes[{index}]: empty \"id\"")));
            return None;
        }
        Some(other) => {
            diags.push(Diagnostic::global(format!(
                "nodes[{index}]: \"id\" must be a string, got {}",
                json_kind(other)
            )));
            return None;
        }
        None => {
            diags.push(Diagnostic::global(format!(
                "nodes[{index}]: missing \"id\""
            )));
            return None;
        }
    };
    let mut ok = true;
    for key in obj.keys() {
        if !NODE_KEYS.contains(&key.as_str()) {
            diags.push(Diagnostic::at(
                &id,
                None,
                format!(
                    "unknown node field \"{key}\"{}",
                    suggestion(key, NODE_KEYS.iter().copied())
                ),
            ));
            ok = false;
        }
    }
    let kind = match obj.get("type") {
        Some(Value::String(s)) => s.clone(),
        Some(other) => {
            diags.push(Diagnostic::at(
                &id,
                None,
                format!("\"type\" must be a string, got {}", json_kind(other)),
            ));
            return None;
        }
        None => {
            diags.push(Diagnostic::at(&id, None, "missing \"type\""));
            return None;
        }
    };
    let mut inputs = BTreeMap::new();
    match obj.get("inputs") {
        None => {}
        Some(Value::Object(m)) => {
            for (name, v) in m {
                match input_from_value(v) {
                    Ok(iv) => {
                        inputs.insert(name.clone(), iv);
                    }
                    Err(msg) => {
                        diags.push(Diagnostic::at(&id, Some(name), msg));
                        ok = false;
                    }
                }
            }
        }
        Some(other) => {
            diags.push(Diagnostic::at(
                &id,
                None,
                format!("\"inputs\" must be an object, got {}", json_kind(other)),
            ));
            ok = false;
        }
    }
    ok.then_some(NodeDoc { id, kind, inputs })
}

fn input_from_value(v: &Value) -> Result<InputValue, String> {
    match v {
        Value::Number(n) => n
            .as_f64()
            .map(InputValue::Float)
            .ok_or_else(|| format!("the number {n} cannot be represented")),
        Value::Bool(b) => Ok(InputValue::Bool(*b)),
        Value::String(s) => Ok(InputValue::Enum(s.clone())),
        Value::Array(items) => {
            let nums: Vec<f64> = items.iter().filter_map(Value::as_f64).collect();
            if items.len() == 3 && nums.len() == 3 {
                Ok(InputValue::Color([nums[0], nums[1], nums[2]]))
            } else {
                Err(format!(
                    "a color must be an array of three numbers [r, g, b], got {v}"
                ))
            }
        }
        Value::Object(m) => {
            for key in m.keys() {
                if key != "from" && key != "output" {
                    return Err(format!(
                        "unknown link field \"{key}\"{}: a link is {{\"from\": NODE_ID, \"output\": PORT}}",
                        suggestion(key, ["from", "output"])
                    ));
                }
            }
            let from = match m.get("from") {
                Some(Value::String(s)) => s.clone(),
                _ => {
                    return Err(
                        "a link needs \"from\": NODE_ID (a string); a link is {\"from\": NODE_ID, \"output\": PORT}"
                            .into(),
                    )
                }
            };
            let output = match m.get("output") {
                None => None,
                Some(Value::String(s)) => Some(s.clone()),
                Some(other) => {
                    return Err(format!(
                        "a link's \"output\" must be a port name (string), got {}",
                        json_kind(other)
                    ))
                }
            };
            Ok(InputValue::Link { from, output })
        }
        Value::Null => Err("null is not a value: leave the input out to take its default".into()),
    }
}
