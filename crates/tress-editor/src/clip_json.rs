//! Copied nodes as text for the system clipboard: a graph document in the versioned material
//! format (`format`, `version`, `nodes` with their link objects, `editor.positions`), so what
//! is pasted into a text editor is a graph file, and a graph file copied from a text editor
//! pastes as nodes.

use serde_json::{json, Map, Value};
use tress_graph::Document;

use crate::state::{position_of, Clipboard};

/// The name the copied document carries.
const CLIP_NAME: &str = "clipboard";

/// The clipboard's nodes as graph JSON (pretty, as files are written).
pub fn to_json(clip: &Clipboard) -> String {
    let mut positions = Map::new();
    for (n, p) in clip.nodes.iter().zip(&clip.positions) {
        positions.insert(
            n.id.clone(),
            json!([p[0].round() as i64, p[1].round() as i64]),
        );
    }
    Document {
        name: CLIP_NAME.into(),
        nodes: clip.nodes.clone(),
        editor: json!({ "positions": positions }),
    }
    .to_json_pretty()
}

/// Reads clipboard text back into nodes and positions. `Err` says why the text is not graph
/// JSON (the graph loader's located message), or that it holds no nodes. Nodes without a
/// position get one in a row, so nothing lands on top of another.
pub fn from_json(text: &str) -> Result<Clipboard, String> {
    let doc = tress_graph::load_str(text, "clipboard").map_err(|d| d.to_string())?;
    if doc.nodes.is_empty() {
        return Err("the clipboard's graph has no nodes".into());
    }
    let positions = doc
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| position_of(&doc, &n.id).unwrap_or([40.0 * i as f32, 0.0]))
        .collect();
    Ok(Clipboard {
        nodes: doc.nodes,
        positions,
    })
}

/// Whether `text` looks like something meant as graph JSON (an object naming the material
/// format), so plain text on the clipboard is not reported as a broken graph.
pub fn looks_like_graph(text: &str) -> bool {
    serde_json::from_str::<Value>(text)
        .ok()
        .and_then(|v| v.get("format").and_then(Value::as_str).map(str::to_string))
        .is_some_and(|f| f == "tress-material")
}

#[cfg(test)]
mod tests {
    use super::*;
    use tress_graph::{InputValue, NodeDoc};

    /// Copied nodes survive the round trip through text: ids, types, literal values, the link
    /// between them and the positions.
    #[test]
    fn round_trip() {
        let clip = Clipboard {
            nodes: vec![
                NodeDoc {
                    id: "c".into(),
                    kind: "color".into(),
                    inputs: [("value".into(), InputValue::Color([0.25, 0.5, 0.75]))].into(),
                },
                NodeDoc {
                    id: "r".into(),
                    kind: "r_lobe".into(),
                    inputs: [
                        (
                            "color".into(),
                            InputValue::Link {
                                from: "c".into(),
                                output: None,
                            },
                        ),
                        ("intensity".into(), InputValue::Float(0.35)),
                    ]
                    .into(),
                },
            ],
            positions: vec![[10.0, 20.0], [300.0, -40.0]],
        };
        let text = to_json(&clip);
        assert!(text.contains("\"format\": \"tress-material\""), "{text}");
        assert!(looks_like_graph(&text));
        let back = from_json(&text).expect("our own text reads back");
        assert_eq!(back.nodes, clip.nodes);
        assert_eq!(back.positions, clip.positions);
    }

    /// Plain text is not graph JSON; a broken graph says where it is broken.
    #[test]
    fn refusals() {
        assert!(!looks_like_graph("hello"));
        assert!(from_json("hello").is_err());
        let bad =
            r#"{"format": "tress-material", "version": 1, "name": "x", "nodes": [{"id": 3}]}"#;
        assert!(looks_like_graph(bad));
        let e = from_json(bad).expect_err("a node without a type");
        assert!(e.contains("clipboard"), "{e}");
        let empty = r#"{"format": "tress-material", "version": 1, "name": "x", "nodes": []}"#;
        assert!(from_json(empty).is_err());
    }
}
