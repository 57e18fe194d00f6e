//! Measures the editor on a large graph (issue 18: a 2000-node chain took 47.6 s to open and
//! 5.8 s for its worst frame): the time to open a chain of N linked nodes (load, validate and
//! the first frame), the worst and mean of the next frames standing still, and the worst and
//! mean while panning along the chain (nodes scrolling into view are drawn in full for the
//! first time), in a headless egui context.
//!
//! `cargo run --release -p tress-editor --example big_graph [N=2000] [FRAMES=30]`

use std::time::Instant;

use tress_editor::{AppOptions, EditorApp, EditorState};

fn chain(n: usize) -> String {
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

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(2000);
    let frames: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(30);
    let path = std::env::temp_dir().join(format!("tress-big-graph-{n}.json"));
    std::fs::write(&path, chain(n)).expect("write the graph");
    let ctx = egui::Context::default();
    let frame = |app: &mut EditorApp, t: f64, events: Vec<egui::Event>| {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1280.0, 800.0),
            )),
            time: Some(t),
            events,
            ..Default::default()
        };
        let t0 = Instant::now();
        let out = ctx.run_ui(input, |ui| app.ui(ui));
        out.drop_without_applying_deltas();
        t0.elapsed().as_secs_f64() * 1e3
    };
    let t0 = Instant::now();
    let state = EditorState::open(&path).expect("the chain loads");
    let opts = AppOptions {
        config_dir: None,
        offer_recovery: false,
        preview: false,
        plots: false,
        ..AppOptions::default()
    };
    let mut app = EditorApp::new(state, opts);
    let first = frame(&mut app, 0.0, Vec::new());
    let open_s = t0.elapsed().as_secs_f64();
    let mut still = Vec::new();
    for i in 1..=frames {
        still.push(frame(&mut app, i as f64 / 60.0, Vec::new()));
    }
    // Pan: the pointer over the canvas, then a wheel scroll per frame moving the view along
    // the chain by 150 points.
    let over = egui::pos2(640.0, 400.0);
    let mut panning = Vec::new();
    for i in 1..=frames {
        let events = vec![
            egui::Event::PointerMoved(over),
            egui::Event::MouseWheel {
                unit: egui::MouseWheelUnit::Point,
                delta: egui::vec2(150.0, 0.0),
                phase: egui::TouchPhase::Move,
                modifiers: egui::Modifiers::NONE,
            },
        ];
        panning.push(frame(&mut app, (frames + i) as f64 / 60.0, events));
    }
    let stats = |v: &[f64]| {
        let worst = v.iter().copied().fold(0.0, f64::max);
        (worst, v.iter().sum::<f64>() / v.len().max(1) as f64)
    };
    let ((sw, sm), (pw, pm)) = (stats(&still), stats(&panning));
    println!(
        "{n} nodes: open {open_s:.2} s (first frame {first:.0} ms); next {frames} frames: worst {sw:.1} ms, mean {sm:.1} ms; {frames} frames panning: worst {pw:.1} ms, mean {pm:.1} ms; {} of {} nodes drawn in full",
        app.canvas.node_sizes.len(),
        app.canvas.snarl.nodes().count()
    );
    let _ = std::fs::remove_file(&path);
}
