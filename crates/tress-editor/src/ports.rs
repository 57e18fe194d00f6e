//! Port typing for the canvas: which wire may connect where (and why not), and pin colors.

use std::collections::HashMap;

use tress_graph::registry::{self, InputDef, NodeType, OutputDef, PortType};
use tress_graph::{Document, InputValue};

/// A short human name of a port type, for refusal messages and tooltips.
pub fn port_name(t: &PortType) -> String {
    t.describe()
}

/// Whether an output of (resolved) type `out` may feed an input of type `inp`, by the graph
/// crate's own rule. `Err` says why not.
pub fn compatible(out: &PortType, inp: &PortType) -> Result<(), String> {
    if !inp.accepts_link() {
        return Err(format!(
            "this input takes {} typed in, not a link",
            inp.describe()
        ));
    }
    if inp.can_link_from(*out) {
        Ok(())
    } else {
        Err(format!(
            "it expects {}, and this output gives {}",
            inp.describe(),
            out.describe()
        ))
    }
}

/// The concrete type of a node's output: a `Value` output (mix, math, remap...) is a color
/// as soon as one of the node's `Value` inputs is a color (literal or link), else a float.
pub fn resolved_output_type(doc: &Document, node: &str, output: Option<&str>) -> Option<PortType> {
    resolve(doc, node, output, 0)
}

fn resolve(doc: &Document, node: &str, output: Option<&str>, depth: usize) -> Option<PortType> {
    let n = doc.nodes.iter().find(|n| n.id == node)?;
    let t = registry::find(&n.kind)?;
    let (_, out) = find_output(t, output)?;
    if out.ty != PortType::Value {
        return Some(out.ty);
    }
    if depth > doc.nodes.len() {
        return Some(PortType::Color); // a cycle: the validator reports it
    }
    let colored = t
        .inputs
        .iter()
        .filter(|d| d.ty == PortType::Value)
        .any(|d| match n.inputs.get(d.name) {
            Some(InputValue::Color(_)) => true,
            Some(InputValue::Link { from, output }) => {
                resolve(doc, from, output.as_deref(), depth + 1) == Some(PortType::Color)
            }
            _ => false,
        });
    Some(if colored {
        PortType::Color
    } else {
        PortType::Float
    })
}

/// The output definition `output` (or the only/first output when `None`) of a node type.
pub fn find_output<'a>(t: &'a NodeType, output: Option<&str>) -> Option<(usize, &'a OutputDef)> {
    match output {
        Some(name) => t.outputs.iter().enumerate().find(|(_, o)| o.name == name),
        None => t.outputs.first().map(|o| (0, o)),
    }
}

/// The input definition named `input` of a node type, with its index.
pub fn find_input<'a>(t: &'a NodeType, input: &str) -> Option<(usize, &'a InputDef)> {
    t.inputs.iter().enumerate().find(|(_, i)| i.name == input)
}

/// Checks a would-be link `from[.output] → to.input` against the registry and the graph:
/// both nodes and ports exist, the types match, and no cycle forms. `Err` is the reason.
pub fn check_link(
    doc: &Document,
    from: &str,
    output: Option<&str>,
    to: &str,
    input: &str,
) -> Result<(), String> {
    let kind_of = |id: &str| {
        doc.nodes
            .iter()
            .find(|n| n.id == id)
            .map(|n| n.kind.clone())
    };
    let from_kind = kind_of(from).ok_or_else(|| format!("no node `{from}`"))?;
    let to_kind = kind_of(to).ok_or_else(|| format!("no node `{to}`"))?;
    let ft =
        registry::find(&from_kind).ok_or_else(|| format!("unknown node type `{from_kind}`"))?;
    let tt = registry::find(&to_kind).ok_or_else(|| format!("unknown node type `{to_kind}`"))?;
    find_output(ft, output).ok_or_else(|| match output {
        Some(o) => format!("`{from_kind}` has no output `{o}`"),
        None => format!("`{from_kind}` has no output"),
    })?;
    let out_ty = resolved_output_type(doc, from, output).unwrap_or(PortType::Color);
    let (_, inp) =
        find_input(tt, input).ok_or_else(|| format!("`{to_kind}` has no input `{input}`"))?;
    compatible(&out_ty, &inp.ty).map_err(|e| format!("{e} (`{input}` of {to_kind})"))?;
    if from == to {
        return Err("a node cannot feed itself".into());
    }
    if let Some(path) = upstream_path(doc, from, to) {
        return Err(format!("it would make a cycle: {}", path.join(" → ")));
    }
    Ok(())
}

/// If `target` is upstream of `start` (reachable by following links backwards), the path
/// `target → … → start → target` that the new link would close. Iterative, with an id table,
/// so a long chain costs linear time and no deep stack.
fn upstream_path(doc: &Document, start: &str, target: &str) -> Option<Vec<String>> {
    let by_id: HashMap<&str, &tress_graph::NodeDoc> =
        doc.nodes.iter().rev().map(|n| (n.id.as_str(), n)).collect();
    // Depth-first, in the same order as a recursive walk: where each visited node was
    // reached from, to read the path back.
    let mut came_from: HashMap<&str, Option<&str>> = HashMap::new();
    let mut stack: Vec<(&str, Option<&str>)> = vec![(start, None)];
    let mut found = false;
    while let Some((at, parent)) = stack.pop() {
        if came_from.contains_key(at) {
            continue;
        }
        came_from.insert(at, parent);
        if at == target {
            found = true;
            break;
        }
        if let Some(n) = by_id.get(at) {
            // Reversed so the first input is walked first.
            let links: Vec<&str> = n
                .inputs
                .values()
                .filter_map(|v| match v {
                    InputValue::Link { from, .. } => Some(from.as_str()),
                    _ => None,
                })
                .collect();
            for from in links.into_iter().rev() {
                if !came_from.contains_key(from) {
                    stack.push((from, Some(at)));
                }
            }
        }
    }
    if !found {
        return None;
    }
    // From target back to start along `came_from`: that is the direction data flows.
    let mut path = vec![target.to_string()];
    let mut at = target;
    while let Some(Some(p)) = came_from.get(at) {
        path.push(p.to_string());
        at = p;
    }
    path.push(target.to_string());
    Some(path)
}

/// The pin and wire color of a port type (linear-looking, readable on the dark canvas).
pub fn port_color(t: &PortType) -> egui::Color32 {
    use egui::Color32;
    match t {
        PortType::Float => Color32::from_rgb(160, 160, 170),
        PortType::Color => Color32::from_rgb(230, 190, 60),
        PortType::Bool => Color32::from_rgb(200, 110, 200),
        PortType::Enum(_) => Color32::from_rgb(130, 170, 220),
        PortType::Lobe(_) => Color32::from_rgb(90, 200, 140),
        PortType::Multiple => Color32::from_rgb(90, 160, 230),
        PortType::Coupling => Color32::from_rgb(230, 130, 90),
        PortType::Material => Color32::from_rgb(240, 240, 240),
        PortType::File => Color32::from_rgb(150, 150, 120),
        PortType::Value => Color32::from_rgb(200, 180, 120),
        _ => Color32::GRAY,
    }
}
