//! Validation: every problem of a document at once, each located by node id and input.
//!
//! The analysis is shared with the compiler: it resolves node types and links, orders the
//! nodes topologically, resolves the float/color type of `Value` ports and loads textures, so
//! compiling never checks or reads anything twice.

use crate::diag::{suggestion, Diagnostic, Diagnostics};
use crate::doc::{Document, InputValue, NodeDoc};
use crate::registry::{self, quoted_list, DefaultValue, InputDef, NodeType, PortType};
use crate::texture::Texture;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// A resolved link: source node index and output index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LinkTarget {
    pub node: usize,
    pub output: usize,
}

/// What validation learned about a document, for the compiler.
pub(crate) struct Analysis<'d> {
    pub doc: &'d Document,
    /// Node type per node (None: unknown type).
    pub types: Vec<Option<&'static NodeType>>,
    /// Resolved links per node and input name.
    pub links: Vec<HashMap<&'d str, LinkTarget>>,
    /// The output node.
    pub output: Option<usize>,
    /// Loaded textures by node index.
    pub textures: HashMap<usize, Arc<Texture>>,
}

/// Checks a document: node types, inputs, literals (type, NaN/inf, hard ranges), links,
/// types, cycles, the output node and texture files (relative to `base_dir`). Returns every
/// problem found; empty means the document compiles.
pub fn validate(doc: &Document, base_dir: &Path) -> Diagnostics {
    analyze(doc, base_dir).0
}

pub(crate) fn analyze<'d>(doc: &'d Document, base_dir: &Path) -> (Diagnostics, Analysis<'d>) {
    let mut diags = Diagnostics::default();
    let n = doc.nodes.len();
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (i, node) in doc.nodes.iter().enumerate() {
        if let Some(&first) = index.get(node.id.as_str()) {
            diags.push(Diagnostic::at(
                &node.id,
                None,
                format!(
                    "duplicate id '{}' (nodes[{first}] and nodes[{i}] both use it); ids must be unique",
                    node.id
                ),
            ));
        } else {
            index.insert(&node.id, i);
        }
    }
    let types: Vec<Option<&'static NodeType>> = doc
        .nodes
        .iter()
        .map(|node| {
            let t = registry::find(&node.kind);
            if t.is_none() {
                diags.push(Diagnostic::at(
                    &node.id,
                    None,
                    format!(
                        "unknown node type '{}'{}",
                        node.kind,
                        suggestion(&node.kind, registry::node_types().iter().map(|t| t.name))
                    ),
                ));
            }
            t
        })
        .collect();

    // Inputs: names, literals, link targets.
    let mut links: Vec<HashMap<&str, LinkTarget>> = vec![HashMap::new(); n];
    for (i, node) in doc.nodes.iter().enumerate() {
        let Some(t) = types[i] else { continue };
        for (name, value) in &node.inputs {
            let Some(def) = t.input(name) else {
                let known = if t.inputs.is_empty() {
                    format!("; '{}' has no inputs", t.name)
                } else {
                    suggestion(name, t.inputs.iter().map(|d| d.name))
                };
                diags.push(Diagnostic::at(
                    &node.id,
                    Some(name),
                    format!("unknown input '{name}' of a {} node{known}", t.name),
                ));
                continue;
            };
            match value {
                InputValue::Link { from, output } => {
                    if !def.accepts_link() {
                        let what = if def.integer {
                            "a whole-number literal".to_string()
                        } else {
                            format!("{} literal", def.ty.describe())
                        };
                        diags.push(Diagnostic::at(
                            &node.id,
                            Some(name),
                            format!("type mismatch: '{name}' takes {what}, not a link"),
                        ));
                        continue;
                    }
                    match resolve_link(doc, &index, &types, from, output.as_deref()) {
                        Ok(Some(target)) => {
                            links[i].insert(name.as_str(), target);
                        }
                        Ok(None) => {}
                        Err(msg) => diags.push(Diagnostic::at(&node.id, Some(name), msg)),
                    }
                }
                literal => {
                    if let Err(msg) = check_literal(def, literal) {
                        diags.push(Diagnostic::at(&node.id, Some(name), msg));
                    }
                }
            }
        }
    }

    // Cycles, then a topological order of the rest.
    let on_cycle = report_cycles(doc, &links, &mut diags);
    let order = topo_order(n, &links, &on_cycle);

    // Value types, then link type checks, in dependency order.
    let mut value_is_color = vec![false; n];
    let mut analysis_types_ok = vec![true; n];
    for &i in &order {
        let Some(t) = types[i] else { continue };
        let node = &doc.nodes[i];
        let mut color = false;
        for def in t.inputs.iter().filter(|d| d.ty == PortType::Value) {
            match node.inputs.get(def.name) {
                Some(InputValue::Color(_)) => color = true,
                Some(InputValue::Link { .. }) => {
                    if let Some(l) = links[i].get(def.name) {
                        color |= resolved_type(&types, &value_is_color, *l) == PortType::Color;
                    }
                }
                _ => {}
            }
        }
        value_is_color[i] = color;
        for (name, l) in &links[i] {
            let Some(def) = t.input(name) else { continue };
            let from = resolved_type(&types, &value_is_color, *l);
            if !def.ty.can_link_from(from) {
                analysis_types_ok[i] = false;
                let src = &doc.nodes[l.node];
                let port = types[l.node].map_or("?", |t| t.outputs[l.output].name);
                let hint = match (from, def.ty) {
                    (PortType::Color, PortType::Float) => {
                        " (a color cannot feed a number; only number → color promotion is allowed)"
                    }
                    _ => "",
                };
                diags.push(Diagnostic::at(
                    &node.id,
                    Some(name),
                    format!(
                        "type mismatch: '{name}' expects {}, but '{}'.'{port}' ({}) gives {}{hint}",
                        def.ty.describe(),
                        src.id,
                        src.kind,
                        from.describe()
                    ),
                ));
            }
        }
    }

    // Exactly one output node.
    let outputs: Vec<usize> = (0..n)
        .filter(|&i| types[i].is_some_and(NodeType::is_output))
        .collect();
    let output = match outputs.as_slice() {
        [] => {
            diags.push(Diagnostic::global(
                "no output node: add a hair_material (or physical_hair) node",
            ));
            None
        }
        [one] => Some(*one),
        [first, rest @ ..] => {
            for &extra in rest {
                diags.push(Diagnostic::at(
                    &doc.nodes[extra].id,
                    None,
                    format!(
                        "a second output node ({}); the graph already has '{}' ({}) and must have exactly one",
                        doc.nodes[extra].kind, doc.nodes[*first].id, doc.nodes[*first].kind
                    ),
                ));
            }
            Some(*first)
        }
    };

    // Node-level rules and resources.
    let mut textures = HashMap::new();
    for (i, node) in doc.nodes.iter().enumerate() {
        let Some(t) = types[i] else { continue };
        match t.name {
            "physical_hair" => {
                let given = |k: &str| node.inputs.contains_key(k);
                let mut modes = Vec::new();
                if given("sigma_a") {
                    modes.push("sigma_a");
                }
                if given("color") {
                    modes.push("color");
                }
                if given("eumelanin") || given("pheomelanin") {
                    modes.push("eumelanin/pheomelanin");
                }
                if modes.len() > 1 {
                    diags.push(Diagnostic::at(
                        &node.id,
                        Some(modes[1].split('/').next().unwrap_or("color")),
                        format!(
                            "give only one of sigma_a, color or eumelanin/pheomelanin (got {})",
                            modes.join(" and ")
                        ),
                    ));
                }
            }
            "texture" => match node.inputs.get("file") {
                None => diags.push(Diagnostic::at(
                    &node.id,
                    Some("file"),
                    "a texture node needs \"file\": the PNG to look up",
                )),
                Some(InputValue::Enum(file)) if !file.is_empty() => {
                    let srgb = !matches!(node.inputs.get("srgb"), Some(InputValue::Bool(false)));
                    match Texture::load_cached(&base_dir.join(file), srgb) {
                        Ok(tex) => {
                            textures.insert(i, tex);
                        }
                        Err(msg) => diags.push(Diagnostic::at(
                            &node.id,
                            Some("file"),
                            format!("texture \"{file}\": {msg}"),
                        )),
                    }
                }
                Some(_) => {} // reported by the literal check
            },
            _ => {}
        }
    }

    let analysis = Analysis {
        doc,
        types,
        links,
        output,
        textures,
    };
    (diags, analysis)
}

fn resolved_type(
    types: &[Option<&'static NodeType>],
    value_is_color: &[bool],
    l: LinkTarget,
) -> PortType {
    match types[l.node].map(|t| t.outputs[l.output].ty) {
        Some(PortType::Value) if value_is_color[l.node] => PortType::Color,
        Some(PortType::Value) => PortType::Float,
        Some(t) => t,
        None => PortType::Float,
    }
}

/// Resolves a link's source; `Ok(None)` when the source's type is unknown (reported already).
fn resolve_link(
    doc: &Document,
    index: &HashMap<&str, usize>,
    types: &[Option<&'static NodeType>],
    from: &str,
    output: Option<&str>,
) -> Result<Option<LinkTarget>, String> {
    let Some(&src) = index.get(from) else {
        return Err(format!(
            "link to a missing node '{from}'{}",
            suggestion(from, doc.nodes.iter().map(|n| n.id.as_str()))
        ));
    };
    let Some(t) = types[src] else { return Ok(None) };
    let names = || t.outputs.iter().map(|o| o.name);
    match output {
        Some(port) => match t.outputs.iter().position(|o| o.name == port) {
            Some(o) => Ok(Some(LinkTarget {
                node: src,
                output: o,
            })),
            None => Err(format!(
                "node '{from}' ({}) has no output '{port}'{} (its outputs: {})",
                t.name,
                suggestion(port, names()),
                quoted_list(&names().collect::<Vec<_>>())
            )),
        },
        None => match t.outputs.len() {
            1 => Ok(Some(LinkTarget {
                node: src,
                output: 0,
            })),
            0 => Err(format!("node '{from}' ({}) has no outputs", t.name)),
            _ => Err(format!(
                "node '{from}' ({}) has several outputs; say which with \"output\": one of {}",
                t.name,
                quoted_list(&names().collect::<Vec<_>>())
            )),
        },
    }
}

fn fmt_bound(v: f64) -> String {
    if v == f64::INFINITY {
        "inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        tress_shading::fmt_short(v)
    }
}

fn check_number(def: &InputDef, v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!(
            "must be a finite number, got {v} (NaN/inf are not allowed)"
        ));
    }
    let (lo, hi) = def.hard_range;
    if v < lo || v > hi {
        let why = if v < lo && lo == 0.0 && hi == crate::registry::MAX_MAGNITUDE {
            if def.name.contains("width") {
                ": a width cannot be negative".to_string()
            } else {
                ": it cannot be negative".to_string()
            }
        } else {
            String::new()
        };
        return Err(format!(
            "value {} is outside the allowed range [{}, {}]{why}",
            fmt_bound(v),
            fmt_bound(lo),
            fmt_bound(hi)
        ));
    }
    if def.integer && v.fract() != 0.0 {
        return Err(format!("must be a whole number, got {}", fmt_bound(v)));
    }
    Ok(())
}

/// A string that means NaN or infinity (JSON cannot hold them as numbers).
fn is_non_finite_word(s: &str) -> bool {
    s.trim().parse::<f64>().is_ok_and(|v| !v.is_finite())
}

fn check_literal(def: &InputDef, value: &InputValue) -> Result<(), String> {
    let mismatch = || {
        format!(
            "type mismatch: '{}' expects {}, got {}",
            def.name,
            def.ty.describe(),
            value.describe()
        )
    };
    match (def.ty, value) {
        (PortType::Float | PortType::Color | PortType::Value, InputValue::Float(v)) => {
            check_number(def, *v)
        }
        (PortType::Color | PortType::Value, InputValue::Color(c)) => {
            for (ch, v) in ["r", "g", "b"].iter().zip(c) {
                check_number(def, *v).map_err(|e| format!("channel {ch}: {e}"))?;
            }
            Ok(())
        }
        (PortType::Float | PortType::Color | PortType::Value, InputValue::Enum(s))
            if is_non_finite_word(s) =>
        {
            Err(format!(
                "must be a finite number, got \"{s}\" (NaN/inf are not allowed)"
            ))
        }
        (PortType::Bool, InputValue::Bool(_)) => Ok(()),
        (PortType::Enum(choices), InputValue::Enum(s)) => {
            if choices.contains(&s.as_str()) {
                Ok(())
            } else {
                Err(format!(
                    "unknown choice \"{s}\" for '{}'{}; expected one of {}",
                    def.name,
                    suggestion(s, choices.iter().copied()),
                    quoted_list(choices)
                ))
            }
        }
        (PortType::File, InputValue::Enum(s)) => {
            if s.is_empty() {
                Err("empty file name".into())
            } else {
                Ok(())
            }
        }
        _ => Err(mismatch()),
    }
}

/// Finds every cycle (once each), reports it with its path, and returns which nodes lie on one.
fn report_cycles(
    doc: &Document,
    links: &[HashMap<&str, LinkTarget>],
    diags: &mut Diagnostics,
) -> Vec<bool> {
    let n = doc.nodes.len();
    // deps[i]: (input name, source) sorted by input name for deterministic paths.
    let deps: Vec<Vec<(&str, usize)>> = links
        .iter()
        .map(|m| {
            let mut v: Vec<(&str, usize)> = m.iter().map(|(k, l)| (*k, l.node)).collect();
            v.sort();
            v
        })
        .collect();
    let mut state = vec![0u8; n]; // 0 new, 1 on stack, 2 done
    let mut on_cycle = vec![false; n];
    let mut reported: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if state[start] != 0 {
            continue;
        }
        // Iterative DFS; stack of (node, next dependency index).
        let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
        state[start] = 1;
        while let Some(&mut (v, ref mut k)) = stack.last_mut() {
            if *k < deps[v].len() {
                let (input, w) = deps[v][*k];
                *k += 1;
                match state[w] {
                    0 => {
                        state[w] = 1;
                        stack.push((w, 0));
                    }
                    1 => {
                        // A back edge v → w (v's input links from w): the cycle is the stack
                        // from w up to v.
                        let pos = stack.iter().position(|&(x, _)| x == w).unwrap_or(0);
                        let cycle: Vec<usize> = stack[pos..].iter().map(|&(x, _)| x).collect();
                        let mut key = cycle.clone();
                        key.sort_unstable();
                        for &c in &cycle {
                            on_cycle[c] = true;
                        }
                        if !reported.contains(&key) {
                            reported.push(key);
                            // stack[k + 1] feeds stack[k], and w feeds v: in data-flow order
                            // the loop is w -> v -> ... -> w.
                            let mut flow = vec![doc.nodes[w].id.as_str()];
                            flow.extend(cycle.iter().rev().map(|&x| doc.nodes[x].id.as_str()));
                            diags.push(Diagnostic::at(
                                &doc.nodes[v].id,
                                Some(input),
                                format!(
                                    "cycle: {} (a graph must not loop back on itself)",
                                    flow.join(" -> ")
                                ),
                            ));
                        }
                    }
                    _ => {}
                }
            } else {
                state[v] = 2;
                stack.pop();
            }
        }
    }
    on_cycle
}

/// Kahn's order over the nodes not on a cycle (and not depending on one), sources first,
/// ties in document order.
fn topo_order(n: usize, links: &[HashMap<&str, LinkTarget>], on_cycle: &[bool]) -> Vec<usize> {
    let mut indegree = vec![0usize; n];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, m) in links.iter().enumerate() {
        for l in m.values() {
            indegree[i] += 1;
            users[l.node].push(i);
        }
    }
    let mut ready: std::collections::BTreeSet<usize> = (0..n)
        .filter(|&i| indegree[i] == 0 && !on_cycle[i])
        .collect();
    let mut order = Vec::with_capacity(n);
    while let Some(i) = ready.pop_first() {
        order.push(i);
        for &u in &users[i] {
            indegree[u] -= 1;
            if indegree[u] == 0 && !on_cycle[u] {
                ready.insert(u);
            }
        }
    }
    order
}

/// The default of an input as a literal (None for link-only or unset inputs).
pub(crate) fn default_literal(def: &InputDef) -> Option<InputValue> {
    match def.default {
        DefaultValue::Float(v) => Some(InputValue::Float(v)),
        DefaultValue::Color(c) => Some(InputValue::Color(c)),
        DefaultValue::Bool(b) => Some(InputValue::Bool(b)),
        DefaultValue::Enum(e) => Some(InputValue::Enum(e.to_string())),
        _ => None,
    }
}

/// The literal given for input `name` of `node`, or the input's default.
pub(crate) fn literal_or_default(node: &NodeDoc, def: &InputDef) -> Option<InputValue> {
    match node.inputs.get(def.name) {
        Some(InputValue::Link { .. }) => None,
        Some(v) => Some(v.clone()),
        None => default_literal(def),
    }
}
