//! Versions: newer files are refused; the JSON-level migration chain upgrades older ones.

mod common;
use serde_json::{Map, Value};
use tress_graph::{load_str, migrate, Migration, CURRENT_VERSION, MIGRATIONS};

const V1: &str = r#"{"format": "tress-material", "version": 1, "name": "m",
  "nodes": [{"id": "r", "type": "r_lobe", "inputs": {"width": 5}},
            {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}}}]}"#;

fn object(text: &str) -> Map<String, Value> {
    match serde_json::from_str(text).unwrap() {
        Value::Object(m) => m,
        _ => unreachable!(),
    }
}

#[test]
fn a_v1_file_goes_through_the_chain_of_this_build() {
    assert_eq!(CURRENT_VERSION, 1);
    let mut obj = object(V1);
    let before = obj.clone();
    migrate(&mut obj, 1, CURRENT_VERSION, MIGRATIONS).unwrap();
    assert_eq!(obj, before, "version 1 is current: nothing to upgrade");
    assert!(load_str(V1, "v1.json").is_ok());
}

/// A version 2 that renamed `r_lobe.width` to `r_lobe.longitudinal_width` (an example step).
fn rename_width(obj: &mut Map<String, Value>) -> Result<(), String> {
    let nodes = obj
        .get_mut("nodes")
        .and_then(Value::as_array_mut)
        .ok_or("no nodes array")?;
    for n in nodes {
        if n["type"] == "r_lobe" {
            if let Some(inputs) = n.get_mut("inputs").and_then(Value::as_object_mut) {
                if let Some(w) = inputs.remove("width") {
                    inputs.insert("longitudinal_width".into(), w);
                }
            }
        }
    }
    Ok(())
}

fn fail(_: &mut Map<String, Value>) -> Result<(), String> {
    Err("node 'x' cannot be upgraded".into())
}

#[test]
fn the_chain_applies_each_step_in_order() {
    let chain = [Migration {
        from: 1,
        description: "rename r_lobe.width",
        apply: rename_width,
    }];
    let mut obj = object(V1);
    migrate(&mut obj, 1, 2, &chain).unwrap();
    assert_eq!(obj["version"], 2);
    assert_eq!(obj["nodes"][0]["inputs"]["longitudinal_width"], 5);
    assert!(obj["nodes"][0]["inputs"].get("width").is_none());

    let mut obj = object(V1);
    let err = migrate(&mut obj, 1, 3, &chain).unwrap_err();
    assert!(err.contains("no upgrade from version 2 to 3"), "{err}");
    let bad = [Migration {
        from: 1,
        description: "fails",
        apply: fail,
    }];
    let err = migrate(&mut object(V1), 1, 2, &bad).unwrap_err();
    assert!(
        err.contains("upgrading version 1 → 2: node 'x' cannot be upgraded"),
        "{err}"
    );
}

#[test]
fn newer_versions_are_refused_clearly() {
    let v2 = V1.replace("\"version\": 1", "\"version\": 7");
    let err = load_str(&v2, "future.json").unwrap_err().to_string();
    assert!(
        err.contains("future.json: version 7 is newer than this tress supports (newest: 1)"),
        "{err}"
    );
}
