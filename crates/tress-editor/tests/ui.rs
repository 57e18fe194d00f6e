//! Headless UI tests with egui_kittest: the editor driven through its widgets.

use std::path::{Path, PathBuf};

use egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use serde_json::json;
use tress_editor::app::Dialog;
use tress_editor::{EditorApp, EditorState};
use tress_graph::InputValue;

mod common;
use common::{harness, quiet_opts, tmpdir};

/// A test file by its path relative to the crate (cargo runs tests there), for snapshots: the
/// absolute checkout path must not appear in an image.
fn rel_data(name: &str) -> PathBuf {
    Path::new("tests/data").join(name)
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn float(app: &EditorApp, node: &str, input: &str) -> Option<f64> {
    match app.state.node(node)?.inputs.get(input)? {
        InputValue::Float(f) => Some(*f),
        _ => None,
    }
}

/// The rect of a label on the canvas (the palette on the left may use the same words).
fn canvas_label(h: &Harness<'_, EditorApp>, label: &str) -> egui::Rect {
    h.get_all_by_label(label)
        .map(|n| n.rect())
        .find(|r| r.left() > 260.0)
        .unwrap_or_else(|| panic!("no `{label}` label on the canvas"))
}

fn only_output_doc() -> EditorState {
    let text = r#"{"format": "tress-material", "version": 1, "name": "wiring", "nodes": [
        {"id": "out", "type": "hair_material", "inputs": {}}],
        "editor": {"positions": {"out": [420, 40]}}}"#;
    EditorState::from_document(tress_graph::load_str(text, "t").unwrap(), None)
}

#[test]
fn add_a_node_from_the_palette_and_wire_it() {
    let mut h = harness(EditorApp::new(only_output_doc(), quiet_opts("wire")));
    h.get_by_label("R lobe").click();
    h.run_steps(3);
    assert!(
        h.state().state.node("r_lobe").is_some(),
        "the palette added an R lobe"
    );
    assert_eq!(h.state().state.undo_depth(), 1);
    // The node is on the canvas with its inline widgets.
    canvas_label(&h, "lobe");
    canvas_label(&h, "intensity");
    // Wire it the way the canvas viewer does on a pin-to-pin drag (simulated pointer drags
    // onto egui-snarl's pins did not land in this harness: see the report), then check the
    // canvas shows the wire.
    h.state_mut()
        .state
        .connect("r_lobe", None, "out", "r")
        .unwrap();
    h.run_steps(3);
    let s = &h.state().state;
    assert!(s.diagnostics.is_empty(), "{:?}", s.diagnostics);
    assert_eq!(
        h.state().canvas.snarl.wires().count(),
        1,
        "the canvas shows the wire"
    );
    h.get_by_label_contains("Connected r_lobe → out.r");
    h.get_by_label("✔ compiles");
    // Undo from the keyboard removes the wire from the document and the canvas.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(3);
    assert!(!h
        .state()
        .state
        .node("out")
        .unwrap()
        .inputs
        .contains_key("r"));
    assert_eq!(h.state().canvas.snarl.wires().count(), 0);
}

#[test]
fn a_wrong_wire_is_refused_and_the_reason_shown() {
    let mut h = harness(EditorApp::new(only_output_doc(), quiet_opts("refuse")));
    h.get_by_label("R lobe").click();
    h.run_steps(3);
    assert!(h
        .state_mut()
        .state
        .connect("r_lobe", None, "out", "tt")
        .is_err());
    h.run_steps(3);
    assert!(!h
        .state()
        .state
        .node("out")
        .unwrap()
        .inputs
        .contains_key("tt"));
    assert_eq!(h.state().canvas.snarl.wires().count(), 0);
    // The status bar says why.
    h.get_by_label_contains("Cannot connect r_lobe → out.tt: it expects a link to a TT lobe node");
}

#[test]
fn dragging_a_slider_changes_the_parameter_in_one_undo_step() {
    let mut app = EditorApp::new(
        EditorState::open(&data("brunette.json")).unwrap(),
        quiet_opts("slider"),
    );
    app.state.selection = ["r".to_string()].into();
    let mut h = harness(app);
    assert_eq!(float(h.state(), "r", "intensity"), Some(0.8));
    let rail = h.get_by_role_and_label(Role::Slider, "intensity").rect();
    // The soft range of intensity is 0..1: drag from the left end to 3/4 along the rail.
    let y = rail.center().y;
    let start = egui::pos2(rail.left() + 2.0, y);
    h.drag_at(start);
    h.step();
    for f in [0.2, 0.4, 0.6] {
        h.hover_at(egui::pos2(rail.left() + rail.width() * f, y));
        h.step();
    }
    let end = egui::pos2(rail.left() + rail.width() * 0.75, y);
    h.hover_at(end);
    h.step();
    h.drop_at(end);
    h.run_steps(2);
    let v = float(h.state(), "r", "intensity").unwrap();
    assert!(
        v > 0.5 && v < 0.8 && (v - 0.8).abs() > 1e-6,
        "intensity after the drag: {v}"
    );
    assert_eq!(
        h.state().state.undo_depth(),
        1,
        "the whole drag is one undo step"
    );
    // Undo with the keyboard puts the file's value back.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(float(h.state(), "r", "intensity"), Some(0.8));
    assert!(!h.state().state.is_dirty());
}

#[test]
fn save_writes_the_expected_json() {
    let dir = tmpdir("save-json");
    let mut app = EditorApp::new(only_output_doc(), quiet_opts("save"));
    app.state.selection.clear();
    let mut h = harness(app);
    h.get_by_label("Glints").click();
    h.run_steps(2);
    {
        let s = &mut h.state_mut().state;
        s.connect("glints", None, "out", "glints").unwrap();
        s.set_input("glints", "intensity", Some(InputValue::Float(1.5)), false);
    }
    let out = dir.join("wiring.json");
    assert!(h.state_mut().save_to(&out));
    h.run_steps(2);
    let text = std::fs::read_to_string(&out).unwrap();
    let got: serde_json::Value = serde_json::from_str(&text).unwrap();
    let pos = h.state().state.position("glints").unwrap();
    let expected = json!({
        "format": "tress-material",
        "version": 1,
        "name": "wiring",
        "nodes": [
            {"id": "out", "type": "hair_material", "inputs": {"glints": {"from": "glints"}}},
            {"id": "glints", "type": "glints", "inputs": {"intensity": 1.5}}
        ],
        "editor": {"positions": {"out": [420, 40], "glints": [pos[0] as i64, pos[1] as i64]}}
    });
    assert_eq!(got, expected, "{text}");
    assert!(!h.state().state.is_dirty());
    assert!(h.state().state.title().starts_with("wiring.json —"));
    // The recent list remembers it.
    assert!(h.state().config.recent[0].ends_with("wiring.json"));
}

#[test]
fn a_broken_file_opens_as_an_error_message() {
    let p = data("broken.json");
    let before = std::fs::read(&p).unwrap();
    let mut h = harness(EditorApp::open_or_error(&p, quiet_opts("broken")));
    h.run_steps(2);
    assert!(matches!(h.state().dialog, Some(Dialog::Error(_))));
    h.get_by_label_contains("Could not open");
    h.get_by_label_contains("broken.json:5:63: malformed JSON");
    h.get_by_label("OK").click();
    h.run_steps(2);
    assert!(h.state().dialog.is_none());
    assert_eq!(std::fs::read(&p).unwrap(), before, "the file is untouched");
    // The editor carries on with a fresh document.
    assert!(h.state().state.node("out").is_some());
}

#[test]
fn unsaved_changes_are_guarded() {
    let mut app = EditorApp::new(EditorState::new_document(), quiet_opts("guard"));
    app.state
        .set_input("r", "intensity", Some(InputValue::Float(0.5)), false);
    let mut h = harness(app);
    h.state_mut().file_new();
    h.run_steps(2);
    h.get_by_label("Unsaved changes");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(
        float(h.state(), "r", "intensity"),
        Some(0.5),
        "cancel keeps the edit"
    );
    h.state_mut().file_new();
    h.run_steps(2);
    h.get_by_label("Don't save").click();
    h.run_steps(2);
    assert_eq!(float(h.state(), "r", "intensity"), None, "a new document");
    assert!(!h.state().state.is_dirty());
}

#[test]
fn recovery_is_offered_after_a_crash() {
    let opts = quiet_opts("recover");
    let dir = opts.config_dir.clone().unwrap();
    {
        let mut app = EditorApp::new(EditorState::new_document(), opts.clone());
        app.state
            .set_input("tt", "intensity", Some(InputValue::Float(2.5)), false);
        app.autosave_now().unwrap();
        // The app "crashes": dropped without a clean quit.
    }
    let mut opts2 = opts;
    opts2.offer_recovery = true;
    let mut h = harness(EditorApp::new(EditorState::new_document(), opts2));
    h.get_by_label("Recover unsaved changes?");
    h.get_by_label("Recover").click();
    h.run_steps(2);
    assert_eq!(float(h.state(), "tt", "intensity"), Some(2.5));
    assert!(h.state().state.is_dirty(), "recovered changes are unsaved");
    // A clean quit removes the recovery file.
    h.state_mut().state.mark_unsaved();
    let p = dir.join("x.json");
    assert!(h.state_mut().save_to(&p));
    h.state_mut().request_quit();
    assert!(h.state().quit);
    assert!(tress_editor::files::Recovery::read(&dir).is_none());
}

#[test]
fn snapshot_of_the_editor() {
    let app = EditorApp::new(
        EditorState::open(&rel_data("brunette.json")).unwrap(),
        quiet_opts("snap"),
    );
    let mut h = harness(app);
    h.run_steps(4);
    h.snapshot("editor_brunette");
}

#[test]
fn snapshot_of_the_error_dialog() {
    let mut h = harness(EditorApp::open_or_error(
        &rel_data("broken.json"),
        quiet_opts("snap-err"),
    ));
    h.run_steps(4);
    h.snapshot("editor_bad_file");
}

#[test]
fn an_opened_graph_is_fitted_whole_into_the_canvas() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs");
    for graph in [
        examples.join("brunette.json"),
        examples.join("root_to_tip.json"),
        data("brunette.json"),
    ] {
        fitted_whole(&graph);
    }
}

fn fitted_whole(graph: &Path) {
    let state = EditorState::open(graph).unwrap();
    let nodes = state.doc.nodes.len();
    let mut h = harness(EditorApp::new(state, quiet_opts("fit")));
    h.run_steps(2);
    let app = h.state();
    let canvas = app.canvas_rect;
    assert!(canvas.width() > 300.0, "canvas {canvas:?}");
    assert_eq!(app.canvas.node_sizes.len(), nodes, "every node was drawn");
    let (bounds, measured) = app.canvas.graph_bounds().unwrap();
    assert!(measured);
    for (id, pos, _) in app.canvas.snarl.nodes_pos_ids() {
        let r = egui::Rect::from_min_size(pos, app.canvas.node_sizes[&id]);
        let on_screen = app.canvas_to_screen * r;
        assert!(
            canvas.contains_rect(on_screen),
            "{}: node {id:?} at {on_screen:?} is not inside the canvas {canvas:?}",
            graph.display()
        );
    }
    // Fitted, not merely shrunk: the graph fills the canvas in one direction.
    let all = app.canvas_to_screen * bounds;
    assert!(
        all.width() > 0.8 * canvas.width() || all.height() > 0.8 * canvas.height(),
        "{}: graph {all:?} in canvas {canvas:?}",
        graph.display()
    );
}
