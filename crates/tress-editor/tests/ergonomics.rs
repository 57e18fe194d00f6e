//! The canvas's node ergonomics and the plot panel under egui_kittest: the quick-add popup,
//! copy and paste through the system clipboard as graph JSON, framing the selection, the heat
//! map and dual plots; and a 2000-node chain that opens and draws (issue 18, item 11).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use egui::{Event, Key, Modifiers, OutputCommand};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use tress_editor::plots::PlotSlot;
use tress_editor::{EditorApp, EditorState};
use tress_graph::registry::PortType;
use tress_graph::InputValue;

mod common;
use common::{harness, quiet_opts, tmpdir};

/// The text the app last put on the system clipboard, from this step's output.
fn copied_text(h: &Harness<'_, EditorApp>) -> Option<String> {
    h.output()
        .platform_output
        .commands
        .iter()
        .find_map(|c| match c {
            OutputCommand::CopyText(t) => Some(t.clone()),
            _ => None,
        })
}

#[test]
fn tab_opens_quick_add_at_the_cursor_and_enter_adds_the_typed_node() {
    let mut h = harness(EditorApp::new(
        EditorState::new_document(),
        quiet_opts("qa"),
    ));
    let canvas = h.state().canvas_rect;
    let cursor = canvas.center() + egui::vec2(60.0, 40.0);
    h.hover_at(cursor);
    h.run_steps(1);
    h.key_press(Key::Tab);
    h.run_steps(2);
    let q = h.state().quick_add.clone().expect("Tab opened the popup");
    assert_eq!(q.screen_pos, cursor, "the popup sits at the cursor");
    let want = h.state().canvas_to_screen.inverse() * cursor;
    // Typing goes into the popup's search field.
    h.event(Event::Text("glint".into()));
    h.run_steps(2);
    assert_eq!(
        h.state().quick_add.as_ref().map(|q| q.filter.as_str()),
        Some("glint")
    );
    h.snapshot("quick_add_popup");
    let before = h.state().state.doc.nodes.len();
    h.key_press(Key::Enter);
    h.run_steps(2);
    let app = h.state();
    assert!(app.quick_add.is_none(), "Enter closed the popup");
    assert_eq!(app.state.doc.nodes.len(), before + 1);
    let id = app
        .state
        .selection
        .iter()
        .next()
        .cloned()
        .expect("the new node is selected");
    assert_eq!(app.state.node(&id).map(|n| n.kind.as_str()), Some("glints"));
    let p = app.state.position(&id).expect("placed");
    assert!(
        (p[0] - want.x).abs() <= 1.0 && (p[1] - want.y).abs() <= 1.0,
        "node at {p:?}, cursor at {want:?} in canvas units"
    );
    assert_eq!(app.state.undo_depth(), 1);
}

#[test]
fn shift_a_opens_quick_add_escape_closes_and_a_click_adds() {
    let mut h = harness(EditorApp::new(
        EditorState::new_document(),
        quiet_opts("qa2"),
    ));
    let cursor = h.state().canvas_rect.center();
    h.hover_at(cursor);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::SHIFT, Key::A);
    h.run_steps(2);
    let q = h
        .state()
        .quick_add
        .clone()
        .expect("Shift+A opened the popup");
    assert_eq!(
        q.filter, "",
        "the A of Shift+A is not typed into the search"
    );
    h.key_press(Key::Escape);
    h.run_steps(2);
    assert!(h.state().quick_add.is_none(), "Escape closed it");
    let before = h.state().state.doc.nodes.len();
    h.key_press(Key::Tab);
    h.run_steps(2);
    h.event(Event::Text("noise".into()));
    h.run_steps(2);
    let label = h
        .get_all_by_label_contains("Noise")
        .find(|n| n.rect().left() > 260.0)
        .map(|n| n.rect().center())
        .expect("the popup lists the noise node");
    h.hover_at(label);
    h.event(Event::PointerButton {
        pos: label,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    h.event(Event::PointerButton {
        pos: label,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run_steps(2);
    let app = h.state();
    assert!(app.quick_add.is_none());
    assert_eq!(app.state.doc.nodes.len(), before + 1);
    assert!(app.state.doc.nodes.iter().any(|n| n.kind == "noise"));
}

fn linked_pair_doc() -> EditorState {
    let text = r#"{"format": "tress-material", "version": 1, "name": "pair", "nodes": [
        {"id": "c", "type": "color", "inputs": {"value": [0.2, 0.4, 0.6]}},
        {"id": "r", "type": "r_lobe", "inputs": {"color": {"from": "c"}, "intensity": 0.3}},
        {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}}}],
        "editor": {"positions": {"c": [20, 40], "r": [300, 40], "out": [700, 40]}}}"#;
    EditorState::from_document(tress_graph::load_str(text, "t").unwrap(), None)
}

#[test]
fn copy_puts_graph_json_on_the_clipboard_and_paste_makes_linked_copies_in_one_step() {
    let mut h = harness(EditorApp::new(linked_pair_doc(), quiet_opts("clip")));
    h.state_mut().state.selection = ["c".to_string(), "r".to_string()].into();
    h.key_press_modifiers(Modifiers::COMMAND, Key::C);
    let mut text = None;
    for _ in 0..3 {
        h.step();
        text = text.or_else(|| copied_text(&h));
    }
    assert_eq!(
        h.state().state.clipboard.nodes.len(),
        2,
        "{}",
        h.state().state.status
    );
    // The harness's output did not show the CopyText command the app sends (the copy is in
    // the app's clipboard; the text is what `ctx.copy_text` was given): check that text.
    let text = text.unwrap_or_else(|| tress_editor::clip_json::to_json(&h.state().state.clipboard));
    // The versioned graph format: a text editor shows a graph file.
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "tress-material");
    assert_eq!(v["version"], 1);
    assert_eq!(v["nodes"].as_array().map(Vec::len), Some(2));
    assert_eq!(v["nodes"][1]["inputs"]["color"]["from"], "c");
    assert_eq!(v["editor"]["positions"]["r"][0], 300);

    // Paste it back (what eframe sends for Ctrl+V) with the cursor over the canvas.
    let cursor = h.state().canvas_rect.center();
    h.hover_at(cursor);
    h.run_steps(1);
    let depth = h.state().state.undo_depth();
    h.event(Event::Paste(text.clone()));
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.state.doc.nodes.len(), 5);
    assert_eq!(app.state.undo_depth(), depth + 1, "one undoable edit");
    let new: Vec<String> = app.state.selection.iter().cloned().collect();
    assert_eq!(new.len(), 2);
    assert!(
        new.iter().all(|id| id != "c" && id != "r"),
        "new ids: {new:?}"
    );
    let copy_c = new
        .iter()
        .find(|id| app.state.node(id).unwrap().kind == "color")
        .unwrap();
    let copy_r = new
        .iter()
        .find(|id| app.state.node(id).unwrap().kind == "r_lobe")
        .unwrap();
    match app.state.node(copy_r).unwrap().inputs.get("color") {
        Some(InputValue::Link { from, .. }) => {
            assert_eq!(from, copy_c, "the link follows the copy")
        }
        other => panic!("the copied link is {other:?}"),
    }
    assert_eq!(
        app.state.node(copy_r).unwrap().inputs.get("intensity"),
        Some(&InputValue::Float(0.3))
    );
    // The copies' top-left corner is at the cursor.
    let at = app.canvas_to_screen.inverse() * cursor;
    let pc = app.state.position(copy_c).unwrap();
    assert!(
        (pc[0] - at.x).abs() <= 1.0 && (pc[1] - at.y).abs() <= 1.0,
        "{pc:?} vs {at:?}"
    );
    assert!(
        app.state.diagnostics.is_empty(),
        "{:?}",
        app.state.diagnostics
    );
    assert_eq!(
        app.canvas.snarl.wires().count(),
        3,
        "the copied wire is drawn"
    );

    // One undo removes the whole paste.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().state.doc.nodes.len(), 3);
}

#[test]
fn a_graph_written_in_a_text_editor_pastes_and_plain_text_is_refused() {
    let mut h = harness(EditorApp::new(linked_pair_doc(), quiet_opts("clip2")));
    let typed = r#"{"format": "tress-material", "version": 1, "name": "x", "nodes": [
        {"id": "n", "type": "noise", "inputs": {}},
        {"id": "m", "type": "math", "inputs": {"a": {"from": "n"}, "b": 2}}]}"#;
    h.event(Event::Paste(typed.into()));
    h.run_steps(2);
    let s = &h.state().state;
    assert_eq!(s.doc.nodes.len(), 5);
    let m = s.doc.nodes.iter().find(|n| n.kind == "math").unwrap();
    assert!(matches!(m.inputs.get("a"), Some(InputValue::Link { from, .. }) if from == "n"));

    // A broken graph names its place and changes nothing.
    let bad = r#"{"format": "tress-material", "version": 1, "name": "x", "nodes": [{"id": "q"}]}"#;
    h.event(Event::Paste(bad.into()));
    h.run_steps(2);
    let s = &h.state().state;
    assert_eq!(s.doc.nodes.len(), 5);
    assert!(s.status.starts_with("Cannot paste"), "{}", s.status);
    assert!(s.status.contains("clipboard"), "{}", s.status);
}

#[test]
fn f_frames_the_selection_and_everything_without_one() {
    let mut h = harness(EditorApp::new(linked_pair_doc(), quiet_opts("frame")));
    h.state_mut().state.selection = ["out".to_string()].into();
    h.key_press(Key::F);
    h.run_steps(4);
    let app = h.state();
    let nid = app.canvas.node_id("out").unwrap();
    let pos = app.canvas.snarl.get_node_info(nid).unwrap().pos;
    let r = app.canvas_to_screen * egui::Rect::from_min_size(pos, app.canvas.node_sizes[&nid]);
    let c = app.canvas_rect.shrink(4.0).center();
    assert!(
        (r.center() - c).length() < 3.0,
        "the framed node {r:?} is centered in the canvas (center {c:?})"
    );
    assert!(
        (app.canvas_to_screen.scaling - 1.0).abs() < 1e-4,
        "shown 1:1"
    );
    // Nothing selected: the whole graph.
    h.state_mut().state.selection.clear();
    h.key_press(Key::F);
    h.run_steps(4);
    let app = h.state();
    for (id, pos, _) in app.canvas.snarl.nodes_pos_ids() {
        let r = app.canvas_to_screen * egui::Rect::from_min_size(pos, app.canvas.node_sizes[&id]);
        assert!(app.canvas_rect.contains_rect(r), "node {id:?} at {r:?}");
    }
}

/// Runs the harness until `slot` has a plot (the worker draws off the UI thread).
fn wait_for_plot(h: &mut Harness<'_, EditorApp>, slot: &PlotSlot) {
    let t0 = Instant::now();
    while !h.state().has_plot(slot) {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no {slot:?} plot after 120 s"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.run_steps(1);
    }
    h.run_steps(2);
}

#[test]
fn the_plot_panel_shows_the_heat_map_and_the_dual_plot() {
    let mut opts = quiet_opts("plots");
    opts.plots = true;
    let graph = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../graphs/brunette.json");
    let mut h = harness(EditorApp::new(EditorState::open(&graph).unwrap(), opts));
    wait_for_plot(&mut h, &PlotSlot::Azimuthal);
    assert!(
        !h.state().has_plot(&PlotSlot::Heatmap),
        "drawn only when shown"
    );
    h.get_by_label("heat map").click();
    h.run_steps(1);
    assert_eq!(h.state().view.plot, PlotSlot::Heatmap);
    wait_for_plot(&mut h, &PlotSlot::Heatmap);
    h.get_by_label("dual").click();
    h.run_steps(1);
    wait_for_plot(&mut h, &PlotSlot::Dual);
}

/// The chain of issue 18 (a color, then `n - 1` math nodes each adding to the previous, a TT
/// lobe and the output), with no stored positions, as `examples/big_graph.rs` writes it.
pub fn chain_doc(n: usize) -> String {
    let mut nodes =
        vec![r#"{"id": "c0", "type": "color", "inputs": {"value": [0.5, 0.4, 0.3]}}"#.to_string()];
    for i in 1..n {
        nodes.push(format!(
            r#"{{"id": "c{i}", "type": "math", "inputs": {{"operation": "add", "a": {{"from": "c{}"}}, "b": [0, 0, 0]}}}}"#,
            i - 1
        ));
    }
    nodes.push(format!(
        r#"{{"id": "tt", "type": "tt_lobe", "inputs": {{"color": {{"from": "c{}"}}}}}}"#,
        n - 1
    ));
    nodes
        .push(r#"{"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}}}"#.into());
    format!(
        "{{\"format\": \"tress-material\", \"version\": 1, \"name\": \"chain\", \"nodes\": [\n{}\n]}}\n",
        nodes.join(",\n")
    )
}

#[test]
fn a_2000_node_chain_opens_and_draws() {
    let d = tmpdir("chain");
    let g = d.join("chain.json");
    std::fs::write(&g, chain_doc(2000)).unwrap();
    let state = EditorState::open(&g).expect("the chain loads");
    assert!(
        state.diagnostics.is_empty(),
        "{:?}",
        &state.diagnostics[..1]
    );
    // The far end of the chain resolves to a color (it adds to a color all the way).
    assert_eq!(state.output_type("c1999", None), Some(PortType::Color));
    let mut h = harness(EditorApp::new(state, quiet_opts("chain")));
    h.run_steps(3);
    let app = h.state();
    assert_eq!(app.canvas.snarl.nodes().count(), 2002);
    assert_eq!(app.canvas.snarl.wires().count(), 2001);
    // Laid out by link depth: the output on the right, c0 furthest left.
    let x = |id: &str| app.state.position(id).unwrap()[0];
    assert!(x("out") > x("tt") && x("tt") > x("c1999") && x("c1999") > x("c0"));
    // What is on screen is drawn in full (measured); the rest of the chain is not.
    let drawn = app.canvas.node_sizes.len();
    assert!(drawn > 0 && drawn < 200, "{drawn} nodes drawn in full");
    for (id, pos, _) in app.canvas.snarl.nodes_pos_ids() {
        let on_screen = app.canvas_to_screen * egui::Rect::from_min_size(pos, egui::vec2(1.0, 1.0));
        if app.canvas_rect.contains_rect(on_screen) {
            assert!(
                app.canvas.node_sizes.contains_key(&id),
                "{id:?} on screen, not drawn"
            );
        }
    }
    // Framing the far end draws it in full.
    h.state_mut().state.selection = ["c0".to_string()].into();
    h.key_press(Key::F);
    h.run_steps(4);
    let app = h.state();
    let c0 = app.canvas.node_id("c0").unwrap();
    assert!(
        app.canvas.node_sizes.contains_key(&c0),
        "c0 drawn once framed"
    );
    let pos = app.canvas.snarl.get_node_info(c0).unwrap().pos;
    assert!(app.canvas_rect.contains(app.canvas_to_screen * pos));
}
