//! Plain tests of the editor state: undo/redo, edits, the document ↔ canvas mapping, atomic
//! saves and recovery. No window.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use tress_editor::canvas::{doc_links, Canvas};
use tress_editor::files::{save_atomic, Config, Recovery};
use tress_editor::state::{position_of, starter_document, EditorState};
use tress_graph::InputValue;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-editor-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn float(s: &EditorState, node: &str, input: &str) -> Option<f64> {
    match s.node(node)?.inputs.get(input)? {
        InputValue::Float(f) => Some(*f),
        _ => None,
    }
}

fn set(ids: &[&str]) -> BTreeSet<String> {
    ids.iter().map(|s| s.to_string()).collect()
}

#[test]
fn starter_document_compiles_and_has_positions() {
    let s = EditorState::new_document();
    assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
    assert_eq!(s.doc.nodes.len(), 4);
    for n in &starter_document().nodes {
        assert!(
            position_of(&s.doc, &n.id).is_some(),
            "{} has no position",
            n.id
        );
    }
    assert!(!s.is_dirty());
}

#[test]
fn a_drag_is_one_undo_step_and_undo_redo_restore_exact_values() {
    let mut s = EditorState::new_document();
    let before = s.doc.to_json_pretty();
    // A slider drag: many changes with coalescing, then the pointer is released.
    for v in [0.5, 0.6, 0.7, 0.93] {
        s.set_input("r", "intensity", Some(InputValue::Float(v)), true);
    }
    s.end_coalescing();
    assert_eq!(s.undo_depth(), 1);
    assert_eq!(float(&s, "r", "intensity"), Some(0.93));
    assert!(s.is_dirty());
    // A second, separate edit is its own step.
    s.set_input("r", "shift", Some(InputValue::Float(-7.5)), false);
    assert_eq!(s.undo_depth(), 2);
    assert!(s.undo());
    assert_eq!(float(&s, "r", "shift"), None);
    assert_eq!(float(&s, "r", "intensity"), Some(0.93));
    assert!(s.undo());
    assert_eq!(s.doc.to_json_pretty(), before);
    assert!(!s.is_dirty(), "undo back to the saved text is clean");
    assert!(!s.undo(), "nothing left to undo");
    assert!(s.redo());
    assert!(s.redo());
    assert_eq!(float(&s, "r", "shift"), Some(-7.5));
    assert!(!s.redo());
    // A new edit clears the redo stack.
    s.undo();
    s.set_input("tt", "width", Some(InputValue::Float(12.0)), false);
    assert!(!s.redo());
}

#[test]
fn add_connect_delete_and_undo_every_edit() {
    let mut s = EditorState::new_document();
    let g = s.add_node("glints", [100.0, 700.0]).unwrap();
    assert_eq!(g, "glints");
    assert_eq!(s.selection, set(&["glints"]));
    s.connect("glints", None, "out", "glints").unwrap();
    assert!(matches!(
        s.node("out").unwrap().inputs.get("glints"),
        Some(InputValue::Link { from, .. }) if from == "glints"
    ));
    assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
    // Deleting a node also removes the links that pointed at it.
    s.delete_nodes(&set(&["glints"]));
    assert!(s.node("glints").is_none());
    assert!(!s.node("out").unwrap().inputs.contains_key("glints"));
    assert!(position_of(&s.doc, "glints").is_none());
    s.undo();
    assert!(s.node("out").unwrap().inputs.contains_key("glints"));
    s.undo();
    assert!(!s.node("out").unwrap().inputs.contains_key("glints"));
    s.undo();
    assert!(s.node("glints").is_none());
    assert!(!s.is_dirty());
}

#[test]
fn incompatible_wires_are_refused_with_a_reason() {
    let mut s = EditorState::new_document();
    let before = s.doc.to_json_pretty();
    // An R lobe into the TT slot.
    let e = s.connect("r", None, "out", "tt").unwrap_err();
    assert!(e.contains("TT lobe"), "{e}");
    // A lobe into a color input.
    let e = s.connect("r", None, "trt", "color").unwrap_err();
    assert!(e.contains("color"), "{e}");
    // A cycle through a map: color → mix → color.
    let m = s.add_node("mix", [0.0, 0.0]).unwrap();
    let c = s.add_node("color", [0.0, 0.0]).unwrap();
    s.connect(&c, None, &m, "a").unwrap();
    let depth = s.undo_depth();
    let e = s.connect(&m, None, &m, "b").unwrap_err();
    assert!(e.contains("itself"), "{e}");
    assert!(s.status.contains("Cannot connect"));
    assert_eq!(s.undo_depth(), depth, "a refused wire is no undo step");
    s.undo();
    s.undo();
    s.undo();
    assert_eq!(s.doc.to_json_pretty(), before);
}

#[test]
fn cycles_are_refused_naming_the_path() {
    let mut s = EditorState::new_document();
    let a = s.add_node("mix", [0.0, 0.0]).unwrap();
    let b = s.add_node("mix", [0.0, 0.0]).unwrap();
    s.connect(&a, None, &b, "a").unwrap();
    let e = s.connect(&b, None, &a, "a").unwrap_err();
    assert!(e.contains("cycle"), "{e}");
    assert!(e.contains(&format!("{a} → {b} → {a}")), "{e}");
}

#[test]
fn copy_paste_duplicate_renames_and_rewires() {
    let mut s = EditorState::open(&data("brunette.json")).unwrap();
    // Copy the TRT lobe together with its gradient map: the copy's link points at the copy.
    s.copy(&set(&["trt", "tip"]));
    let new = s.paste([500.0, 0.0]);
    assert_eq!(new.len(), 2);
    let trt2 = new.iter().find(|i| i.starts_with("trt")).unwrap();
    let tip2 = new.iter().find(|i| i.starts_with("tip")).unwrap();
    assert_ne!(trt2, "trt");
    match s.node(trt2).unwrap().inputs.get("color") {
        Some(InputValue::Link { from, .. }) => assert_eq!(from, tip2),
        other => panic!("{other:?}"),
    }
    let p = position_of(&s.doc, "trt").unwrap();
    assert_eq!(position_of(&s.doc, trt2).unwrap(), [p[0] + 500.0, p[1]]);
    // Duplicating only the lobe keeps its link to the original map.
    let d = s.duplicate(&set(&["trt"]));
    match s.node(&d[0]).unwrap().inputs.get("color") {
        Some(InputValue::Link { from, .. }) => assert_eq!(from, "tip"),
        other => panic!("{other:?}"),
    }
    assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
    // Two undo steps (duplicate, paste) take it all back.
    s.undo();
    s.undo();
    assert!(!s.is_dirty());
}

#[test]
fn document_canvas_mapping_round_trips() {
    let s = EditorState::open(&data("brunette.json")).unwrap();
    let c = Canvas::from_document(&s.doc);
    // Links read back from the canvas wires equal the document's.
    assert_eq!(c.links(&s.doc), doc_links(&s.doc));
    assert_eq!(c.links(&s.doc).len(), 4);
    // Positions on the canvas are the document's.
    for (id, p) in c.positions() {
        assert_eq!(Some(p), position_of(&s.doc, &id), "{id}");
    }
    assert_eq!(c.snarl.nodes().count(), s.doc.nodes.len());
}

#[test]
fn canvas_follows_edits_incrementally_and_keeps_node_ids() {
    let mut s = EditorState::open(&data("brunette.json")).unwrap();
    let mut c = Canvas::from_document(&s.doc);
    let r_id = c.node_id("r").unwrap();
    s.add_node("glints", [0.0, 900.0]).unwrap();
    s.connect("glints", None, "out", "glints").unwrap();
    s.disconnect("out", "tt");
    s.delete_nodes(&set(&["tip"]));
    c.sync(&s);
    assert_eq!(
        c.node_id("r"),
        Some(r_id),
        "untouched nodes keep their canvas id"
    );
    assert_eq!(c.links(&s.doc), doc_links(&s.doc));
    assert!(c.node_id("tip").is_none());
    // A move on the canvas goes back into the document as one step per drag.
    let g = c.node_id("glints").unwrap();
    let depth = s.undo_depth();
    for x in [10.0, 20.0, 33.4] {
        c.snarl.get_node_info_mut(g).unwrap().pos.x = x;
        c.push_positions(&mut s, true);
    }
    s.end_coalescing();
    assert_eq!(position_of(&s.doc, "glints"), Some([33.0, 900.0]));
    assert_eq!(s.undo_depth(), depth + 1);
    // Undo moves the canvas node back.
    s.undo();
    c.sync(&s);
    assert_eq!(c.positions()["glints"], [0.0, 900.0]);
}

#[test]
fn files_without_positions_get_a_layout_and_stay_clean() {
    let text = r#"{"format": "tress-material", "version": 1, "name": "x", "nodes": [
        {"id": "r", "type": "r_lobe", "inputs": {}},
        {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}}}]}"#;
    let doc = tress_graph::load_str(text, "x.json").unwrap();
    let s = EditorState::from_document(doc, None);
    let r = position_of(&s.doc, "r").unwrap();
    let o = position_of(&s.doc, "out").unwrap();
    assert!(r[0] < o[0], "inputs sit left of the output: {r:?} {o:?}");
    assert!(!s.is_dirty());
}

#[test]
fn save_writes_the_document_atomically_and_round_trips() {
    let dir = tmpdir("save");
    let mut s = EditorState::open(&data("brunette.json")).unwrap();
    s.set_input("r", "intensity", Some(InputValue::Float(0.25)), false);
    let out = dir.join("saved.json");
    s.save_as(&out).unwrap();
    assert!(!s.is_dirty());
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text, s.doc.to_json_pretty());
    let back = EditorState::open(&out).unwrap();
    assert_eq!(back.doc.to_json_pretty(), text);
    // No temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["saved.json".to_string()]);
    // A save into a missing folder fails cleanly and leaves the state dirty-free of lies.
    s.set_input("r", "intensity", Some(InputValue::Float(0.3)), false);
    assert!(s.save_as(&dir.join("no/such/dir/x.json")).is_err());
    assert!(s.is_dirty());
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        text,
        "the old file is intact"
    );
}

#[test]
fn atomic_save_replaces_whole_files() {
    let dir = tmpdir("atomic");
    let p = dir.join("a.json");
    save_atomic("first version, long long long", &p).unwrap();
    save_atomic("second", &p).unwrap();
    assert_eq!(std::fs::read_to_string(&p).unwrap(), "second");
}

#[test]
fn a_bad_file_gives_a_located_error_and_is_not_touched() {
    let p = data("broken.json");
    let before = std::fs::read(&p).unwrap();
    let e = EditorState::open(&p).unwrap_err();
    assert!(e.contains("broken.json"), "{e}");
    assert!(
        e.contains("broken.json:5:63"),
        "a located message (line 5, column 63): {e}"
    );
    assert_eq!(std::fs::read(&p).unwrap(), before);
}

#[test]
fn recent_files_and_recovery_round_trip() {
    let dir = tmpdir("config");
    let mut c = Config::load(&dir);
    assert!(c.recent.is_empty());
    for i in 0..12 {
        c.push_recent(Path::new(&format!("/tmp/g{i}.json")));
    }
    c.push_recent(Path::new("/tmp/g3.json"));
    c.save(&dir).unwrap();
    let back = Config::load(&dir);
    assert_eq!(back.recent.len(), 10);
    assert_eq!(back.recent[0], PathBuf::from("/tmp/g3.json"));
    assert_eq!(
        back.recent
            .iter()
            .filter(|p| p.ends_with("g3.json"))
            .count(),
        1
    );
    // A garbage config file gives defaults, not a crash.
    std::fs::write(dir.join("editor.json"), "{not json").unwrap();
    assert_eq!(Config::load(&dir), Config::default());

    let mut s = EditorState::new_document();
    s.set_input("tt", "intensity", Some(InputValue::Float(3.5)), false);
    let r = Recovery::now(Some(PathBuf::from("/tmp/x.json")), s.doc.to_json_pretty());
    r.write(&dir).unwrap();
    let got = Recovery::read(&dir).unwrap();
    assert_eq!(got.path, Some(PathBuf::from("/tmp/x.json")));
    let doc = tress_graph::load_str(&got.document, "recovery").unwrap();
    assert_eq!(doc.to_json_pretty(), s.doc.to_json_pretty());
    Recovery::clear(&dir);
    assert!(Recovery::read(&dir).is_none());
}

#[test]
fn fitting_the_view_centers_the_graph_and_never_magnifies() {
    use egui::{pos2, Rect};
    use tress_editor::canvas::fit_transform;
    let screen = Rect::from_min_max(pos2(200.0, 30.0), pos2(1000.0, 830.0));
    // A graph larger than the screen shrinks to fit, centered.
    let big = Rect::from_min_max(pos2(0.0, 0.0), pos2(1600.0, 400.0));
    let t = fit_transform(big, screen);
    let shown = t * big;
    assert!(screen.contains_rect(shown), "{shown:?}");
    assert!((shown.center() - screen.center()).length() < 1e-3);
    assert!((shown.width() - screen.width()).abs() < 0.1 * screen.width());
    // A small graph is centered at 1:1, not blown up.
    let small = Rect::from_min_max(pos2(50.0, 50.0), pos2(150.0, 100.0));
    let t = fit_transform(small, screen);
    assert_eq!(t.scaling, 1.0);
    assert!(((t * small).center() - screen.center()).length() < 1e-3);
}
