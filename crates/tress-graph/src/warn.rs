//! Warnings: documents that compile but probably do not say what their author meant. Unlike
//! diagnostics they stop nothing; `tress check`, `tress eval` and the editor show them.

use crate::diag::Diagnostic;
use crate::doc::{Document, InputValue};
use crate::registry::node_types;

/// Node types with a glint angle range (`angle_min`, `angle_max`, degrees).
const GLINT_RANGES: [&str; 2] = ["glints", "glint_noise"];

/// The warnings of a document, each located at its node and input: a reversed glint range
/// (`angle_min` > `angle_max`; the angles are drawn between the two as if they were swapped).
pub fn warnings(doc: &Document) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    for n in doc
        .nodes
        .iter()
        .filter(|n| GLINT_RANGES.contains(&n.kind.as_str()))
    {
        let value = |name: &str| match n.inputs.get(name) {
            Some(InputValue::Float(v)) => Some(*v),
            Some(_) => None,
            None => node_types()
                .iter()
                .find(|t| t.name == n.kind)?
                .input(name)
                .and_then(|d| match d.default {
                    crate::registry::DefaultValue::Float(v) => Some(v),
                    _ => None,
                }),
        };
        if let (Some(lo), Some(hi)) = (value("angle_min"), value("angle_max")) {
            if lo > hi {
                out.push(Diagnostic::at(
                    &n.id,
                    Some("angle_min"),
                    format!(
                        "warning: reversed glint range: angle_min {lo} > angle_max {hi} (the \
                         angles are drawn from [{hi}, {lo}], as if the two were swapped)"
                    ),
                ));
            }
        }
    }
    out
}
