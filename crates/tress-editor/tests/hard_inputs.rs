//! Issue 18's hard inputs for the editor: documents that used to panic or hang it.

use std::path::PathBuf;

use egui_kittest::Harness;
use tress_editor::state::{position_of, MAX_CANVAS_COORD};
use tress_editor::{AppOptions, EditorApp, EditorState};

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-editor-hard-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn quiet_opts(dir: PathBuf) -> AppOptions {
    AppOptions {
        preview: false,
        plots: false,
        config_dir: Some(dir),
        screenshot: None,
        autosave_every_s: 1e9,
        offer_recovery: false,
    }
}

#[test]
fn node_positions_near_1e38_are_clamped_and_drawn_without_a_panic() {
    let d = tmpdir("positions");
    let g = d.join("far.json");
    std::fs::write(
        &g,
        r#"{"format": "tress-material", "version": 1, "name": "far", "nodes": [
  {"id": "r", "type": "r_lobe", "inputs": {}},
  {"id": "tt", "type": "tt_lobe", "inputs": {}},
  {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}}}
],
"editor": {"positions": {"r": [1e38, -1e38], "tt": [-3.4e38, 5], "out": [1e308, 0]}}}"#,
    )
    .unwrap();
    let state = EditorState::open(&g).unwrap();
    assert_eq!(
        position_of(&state.doc, "r"),
        Some([MAX_CANVAS_COORD, -MAX_CANVAS_COORD])
    );
    // 1e308 is infinite as an f32: the given position is dropped and the editor places the
    // node on the canvas.
    let out = position_of(&state.doc, "out").unwrap_or([0.0, 0.0]);
    assert!(
        out.iter()
            .all(|c| c.is_finite() && c.abs() <= MAX_CANVAS_COORD),
        "{out:?}"
    );
    let app = EditorApp::new(state, quiet_opts(d.join("config")));
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run_steps(5);
    assert_eq!(h.state().state.doc.nodes.len(), 3);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_reversed_glint_range_is_a_warning_on_its_input() {
    let d = tmpdir("glints");
    let g = d.join("reversed.json");
    std::fs::write(
        &g,
        r#"{"format": "tress-material", "version": 1, "name": "rev", "nodes": [
  {"id": "gl", "type": "glints", "inputs": {"angle_min": 40, "angle_max": 30}},
  {"id": "out", "type": "hair_material", "inputs": {"glints": {"from": "gl"}}}
]}"#,
    )
    .unwrap();
    let state = EditorState::open(&g).unwrap();
    assert!(state.diagnostics.is_empty(), "{:?}", state.diagnostics);
    assert_eq!(state.warnings.len(), 1);
    let w = &state.warnings[0];
    assert_eq!(
        (w.node.as_deref(), w.input.as_deref()),
        (Some("gl"), Some("angle_min"))
    );
    assert!(
        w.message.contains("angle_min 40 > angle_max 30"),
        "{}",
        w.message
    );
    std::fs::remove_dir_all(&d).unwrap();
}
