//! Lookups the canvas makes many times a frame, answered from tables built once per document
//! change instead of by scanning the document: node by id, and the resolved type of every
//! node's `Value` outputs (issue 18: a 2000-node chain took 47.6 s to open because each pin
//! scanned the node list and resolved its type by walking the whole chain, every frame).

use std::collections::HashMap;

use tress_graph::registry::{self, PortType};
use tress_graph::{Document, InputValue, NodeDoc};

use crate::ports;

/// Node positions by id and the resolved `Value` output types of one document revision.
#[derive(Clone, Debug, Default)]
pub struct DocIndex {
    /// Index into `doc.nodes` of the first node with each id (as a linear `find` would give).
    at: HashMap<String, usize>,
    /// Per node (same order as `doc.nodes`): whether its `Value` outputs are colors.
    colored: Vec<bool>,
}

impl DocIndex {
    /// Builds the tables for `doc`: linear in nodes and links.
    pub fn build(doc: &Document) -> Self {
        let mut at = HashMap::with_capacity(doc.nodes.len());
        for (i, n) in doc.nodes.iter().enumerate() {
            at.entry(n.id.clone()).or_insert(i);
        }
        let colored = colored_all(doc, &at);
        DocIndex { at, colored }
    }

    /// The position in `doc.nodes` of node `id`, checked against `doc` (a stale table falls
    /// back to a scan rather than answer wrong).
    pub fn position(&self, doc: &Document, id: &str) -> Option<usize> {
        match self.at.get(id) {
            Some(&i) if doc.nodes.get(i).is_some_and(|n| n.id == id) => Some(i),
            _ => doc.nodes.iter().position(|n| n.id == id),
        }
    }

    /// The node with this id.
    pub fn node<'d>(&self, doc: &'d Document, id: &str) -> Option<&'d NodeDoc> {
        self.position(doc, id).map(|i| &doc.nodes[i])
    }

    /// The concrete type of output `output` of node `node`, as
    /// [`ports::resolved_output_type`] gives it, from the tables.
    pub fn output_type(
        &self,
        doc: &Document,
        node: &str,
        output: Option<&str>,
    ) -> Option<PortType> {
        let i = self.position(doc, node)?;
        let t = registry::find(&doc.nodes[i].kind)?;
        let (_, out) = ports::find_output(t, output)?;
        if out.ty != PortType::Value {
            return Some(out.ty);
        }
        match self.colored.get(i) {
            Some(true) => Some(PortType::Color),
            Some(false) => Some(PortType::Float),
            // Built for another document: resolve the slow way.
            None => ports::resolved_output_type(doc, node, output),
        }
    }
}

/// Whether each node's `Value` outputs resolve to a color: one depth-first pass with an
/// explicit stack (a 30,000-node chain must not overflow the thread's stack). A node inside a
/// cycle counts as colored, as [`ports::resolved_output_type`] makes it.
fn colored_all(doc: &Document, at: &HashMap<String, usize>) -> Vec<bool> {
    const NEW: u8 = 0;
    const OPEN: u8 = 1;
    const DONE: u8 = 2;
    let n = doc.nodes.len();
    let mut state = vec![NEW; n];
    let mut colored = vec![false; n];
    let value_inputs = |i: usize| -> Vec<&'static str> {
        registry::find(&doc.nodes[i].kind)
            .map(|t| {
                t.inputs
                    .iter()
                    .filter(|d| d.ty == PortType::Value)
                    .map(|d| d.name)
                    .collect()
            })
            .unwrap_or_default()
    };
    for root in 0..n {
        if state[root] != NEW {
            continue;
        }
        state[root] = OPEN;
        // (node, its Value inputs, the next one to look at)
        let mut stack = vec![(root, value_inputs(root), 0usize)];
        while let Some((i, inputs, k)) = stack.last_mut() {
            let i = *i;
            if colored[i] || *k >= inputs.len() {
                state[i] = DONE;
                stack.pop();
                continue;
            }
            let name = inputs[*k];
            match doc.nodes[i].inputs.get(name) {
                Some(InputValue::Color(_)) => colored[i] = true,
                Some(InputValue::Link { from, output }) => {
                    let Some(&j) = at.get(from) else {
                        *k += 1;
                        continue;
                    };
                    let src = registry::find(&doc.nodes[j].kind)
                        .and_then(|t| ports::find_output(t, output.as_deref()));
                    match src {
                        Some((_, o)) if o.ty != PortType::Value => {
                            colored[i] = o.ty == PortType::Color;
                        }
                        Some(_) => match state[j] {
                            DONE => colored[i] = colored[j],
                            OPEN => colored[i] = true,
                            _ => {
                                // Look at the source first; this input is looked at again
                                // once the source is done.
                                state[j] = OPEN;
                                stack.push((j, value_inputs(j), 0));
                                continue;
                            }
                        },
                        None => {}
                    }
                }
                _ => {}
            }
            if let Some((_, _, k)) = stack.last_mut() {
                *k += 1;
            }
        }
    }
    colored
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(text: &str) -> Document {
        tress_graph::load_str(text, "<test>").expect("the test graph loads")
    }

    /// The table answers what the recursive resolver answers, node by node, on a graph with a
    /// color chain, a float chain, a non-Value source and a dangling link.
    #[test]
    fn output_types_match_the_resolver() {
        let d = doc(
            r#"{"format": "tress-material", "version": 1, "name": "t", "nodes": [
              {"id": "c", "type": "color", "inputs": {"value": [0.5, 0.4, 0.3]}},
              {"id": "m1", "type": "math", "inputs": {"operation": "add", "a": {"from": "c"}, "b": 0.5}},
              {"id": "m2", "type": "math", "inputs": {"operation": "add", "a": {"from": "m1"}, "b": 1}},
              {"id": "f1", "type": "math", "inputs": {"operation": "add", "a": 1, "b": 2}},
              {"id": "f2", "type": "math", "inputs": {"operation": "multiply", "a": {"from": "f1"}, "b": 2}},
              {"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "m2"}}},
              {"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}}}
            ]}"#,
        );
        let ix = DocIndex::build(&d);
        let mut colors = 0;
        for n in &d.nodes {
            let want = ports::resolved_output_type(&d, &n.id, None);
            assert_eq!(ix.output_type(&d, &n.id, None), want, "node {}", n.id);
            colors += usize::from(want == Some(PortType::Color));
        }
        // c, m1 and m2 are colors; f1 and f2 floats.
        assert_eq!(colors, 3);
        assert_eq!(ix.output_type(&d, "f2", None), Some(PortType::Float));
        assert_eq!(ix.node(&d, "m2").map(|n| n.kind.as_str()), Some("math"));
        assert!(ix.node(&d, "nope").is_none());
    }

    /// A 30,000-node chain resolves without recursion (the recursive resolver would need a
    /// deep stack) and the far end is still a color.
    #[test]
    fn long_chain_resolves_iteratively() {
        let mut nodes = vec![NodeDoc {
            id: "c0".into(),
            kind: "color".into(),
            inputs: [("value".into(), InputValue::Color([0.5, 0.4, 0.3]))].into(),
        }];
        for i in 1..30_000 {
            nodes.push(NodeDoc {
                id: format!("c{i}"),
                kind: "math".into(),
                inputs: [(
                    "a".into(),
                    InputValue::Link {
                        from: format!("c{}", i - 1),
                        output: None,
                    },
                )]
                .into(),
            });
        }
        // Listed from the far end so the pass has to go deep.
        nodes.reverse();
        let d = Document {
            name: "chain".into(),
            nodes,
            editor: serde_json::Value::Null,
        };
        let ix = DocIndex::build(&d);
        assert_eq!(ix.output_type(&d, "c29999", None), Some(PortType::Color));
        assert_eq!(ix.output_type(&d, "c1", None), Some(PortType::Color));
    }
}
