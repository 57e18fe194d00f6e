//! Measures the editor's two interactive budgets without a window:
//! - the UI frame time (building the whole editor UI in a headless egui context) while the
//!   preview renders in the background, worst and mean;
//! - the latency from an edit to the first coarse preview image, to the first full-size one
//!   and to the final one; the same for an orbit, a light preset and a hair style change, which
//!   keep nothing (medians over changes, each style's groom generated the first time only);
//! - the same first-image latency for an edit made while the previous preview still refines
//!   (the stale render has to stop first).
//!
//! `cargo run --release -p tress-editor --example measure [GRAPH.json]`; the environment variable
//! `TRESS_MEASURE_LIGHTS` picks another light preset than the editor's default.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use tress_editor::preview::{PreviewResult, PreviewSettings, PreviewWorker};
use tress_editor::preview_scene::EnvSource;
use tress_editor::{AppOptions, EditorApp, EditorState};
use tress_graph::InputValue;

fn main() {
    let graph = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../graphs/brunette.json")
        });
    let state = EditorState::open(&graph).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let lobe = state
        .doc
        .nodes
        .iter()
        .find(|n| n.kind == "r_lobe")
        .map(|n| n.id.clone())
        .unwrap_or_else(|| "r".into());

    // 1. Edit → preview latency, straight on the worker (what the UI thread hands over).
    let mut w = PreviewWorker::start(|| {});
    let mut settings = PreviewSettings::default();
    if let Ok(p) = std::env::var("TRESS_MEASURE_LIGHTS") {
        settings.light_preset = p;
    }
    let base = state.base_dir();
    let mut doc = state.doc.clone();
    w.request(&doc, base.clone(), &settings);
    wait_final(&mut w, Duration::from_secs(120)); // warm: groom and tables built once
    let mut first = Vec::new();
    let mut full = Vec::new();
    let mut last = Vec::new();
    for k in 0..8 {
        let mut s = EditorState::from_document(doc.clone(), None);
        s.set_input(
            &lobe,
            "intensity",
            Some(InputValue::Float(0.2 + 0.05 * k as f64)),
            false,
        );
        doc = s.doc.clone();
        w.request(&doc, base.clone(), &settings);
        let (f, s, l) = wait_final(&mut w, Duration::from_secs(60));
        first.push(f);
        full.push(s);
        last.push(l);
    }
    report("edit", "edits", settings.size, first, full, last);

    // 1b. Scene changes that keep nothing: an orbit of the camera (the lights turn with it)
    // and a light preset change build the shadow maps again and rasterize every level; a
    // hair preset change also makes a new groom (once per preset: the worker keeps grooms).
    let orbit = |k: usize| {
        let mut t = settings.clone();
        t.orbit_deg = settings.orbit_deg + 10.0 * (k + 1) as f32;
        t
    };
    let relight = |k: usize| {
        let mut t = settings.clone();
        t.light_preset = if k.is_multiple_of(2) { "studio" } else { "key" }.into();
        t
    };
    let restyle = |k: usize| {
        let mut t = settings.clone();
        t.style = [
            tress_hair::Style::Wavy,
            tress_hair::Style::Curly,
            tress_hair::Style::Straight,
        ][k % 3];
        t
    };
    let changes: [(&str, &dyn Fn(usize) -> PreviewSettings); 3] = [
        ("orbit", &orbit),
        ("light preset", &relight),
        ("hair style", &restyle),
    ];
    for (what, change) in changes {
        let (mut first, mut full, mut last) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..6 {
            w.request(&doc, base.clone(), &change(k));
            let (f, s, l) = wait_final(&mut w, Duration::from_secs(60));
            first.push(f);
            full.push(s);
            last.push(l);
        }
        report(what, "changes", settings.size, first, full, last);
    }
    w.request(&doc, base.clone(), &settings);
    wait_final(&mut w, Duration::from_secs(60));

    // 1c. The same under an environment light (the assets' studio and sky, 8 directional
    // lights each with its shadow map): a light change (the other environment), an orbit,
    // and a material edit.
    environment_changes(&mut w, &doc, &base, &settings, &lobe);

    // 2. An edit while the previous preview is still refining: the stale render must stop
    // promptly, so the new coarse image is not late.
    let mut during = Vec::new();
    for k in 0..8 {
        let mut s = EditorState::from_document(doc.clone(), None);
        s.set_input(
            &lobe,
            "intensity",
            Some(InputValue::Float(0.6 - 0.05 * k as f64)),
            false,
        );
        doc = s.doc.clone();
        w.request(&doc, base.clone(), &settings);
        wait_first(&mut w, Duration::from_secs(60));
        // The half and full resolution levels are now rendering.
        std::thread::sleep(Duration::from_millis(5 + 10 * k));
        let mut s = EditorState::from_document(doc.clone(), None);
        s.set_input(
            &lobe,
            "intensity",
            Some(InputValue::Float(0.3 + 0.05 * k as f64)),
            false,
        );
        doc = s.doc.clone();
        w.request(&doc, base.clone(), &settings);
        during.push(wait_first(&mut w, Duration::from_secs(60)));
    }
    during.sort_by(f64::total_cmp);
    println!(
        "edit during a refinement → its first coarse image: median {:.1} ms, worst {:.1} ms ({} edits)",
        during[during.len() / 2],
        during[during.len() - 1],
        during.len()
    );
    drop(w);

    // 3. UI frames while the preview renders: an edit every frame (a slider drag).
    let opts = AppOptions {
        config_dir: None,
        offer_recovery: false,
        ..AppOptions::default()
    };
    let mut app = EditorApp::new(EditorState::open(&graph).unwrap(), opts);
    let ctx = egui::Context::default();
    let frame = |app: &mut EditorApp, t: f64| {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1280.0, 800.0),
            )),
            time: Some(t),
            ..Default::default()
        };
        let t0 = Instant::now();
        let out = ctx.run_ui(input, |ui| app.ui(ui));
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        out.drop_without_applying_deltas();
        ms
    };
    let start = Instant::now();
    for i in 0..5 {
        frame(&mut app, i as f64 / 60.0); // first frames lay out fonts and panels
    }
    let mut times = Vec::new();
    let mut rendering_frames = 0;
    for i in 0..240 {
        if i % 4 == 0 {
            let v = 0.2 + 0.002 * i as f64;
            app.state
                .set_input(&lobe, "intensity", Some(InputValue::Float(v)), true);
        }
        let ms = frame(&mut app, start.elapsed().as_secs_f64());
        if !app.preview_settled() {
            rendering_frames += 1;
        }
        times.push(ms);
        std::thread::sleep(Duration::from_millis(8));
    }
    times.sort_by(f64::total_cmp);
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    println!(
        "UI frame while the preview renders: worst {:.2} ms, p99 {:.2} ms, mean {:.2} ms ({} frames, {} with a render in flight)",
        times[times.len() - 1],
        times[times.len() * 99 / 100],
        mean,
        times.len(),
        rendering_frames
    );
}

/// Light changes, orbits and edits with an environment scene from `assets/`: the scene files
/// `assets/scenes/{studio,sky}.json` swapped (a light change that reads another file), the
/// picker's environment turned, the camera orbited, a material edit. Each twice, side by
/// side: first as the preview was before (every request reads and samples the files again;
/// coarse levels wait for full-resolution maps of every light), then as it is now.
fn environment_changes(
    w: &mut PreviewWorker,
    doc: &tress_graph::Document,
    base: &std::path::Path,
    settings: &PreviewSettings,
    lobe: &str,
) {
    let scenes = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes");
    let env = |k: usize| {
        let mut t = settings.clone();
        let name = if k.is_multiple_of(2) {
            "sky.json"
        } else {
            "studio.json"
        };
        t.scene_file = Some(scenes.join(name));
        t
    };
    let picked = |rot: f32| {
        let mut t = settings.clone();
        t.environment = Some(EnvSource::Asset("studio".into()));
        t.env_rotation_deg = rot;
        t
    };
    for reuse in [false, true] {
        w.fast_light_changes = reuse;
        let mode = if reuse { "now" } else { "before" };
        w.request(doc, base.to_path_buf(), &env(1));
        wait_final(w, Duration::from_secs(120));
        let run =
            |w: &mut PreviewWorker,
             what: &str,
             change: &dyn Fn(usize) -> (tress_graph::Document, PreviewSettings)| {
                let (mut first, mut full, mut last) = (Vec::new(), Vec::new(), Vec::new());
                for k in 0..6 {
                    let (d, s) = change(k);
                    w.request(&d, base.to_path_buf(), &s);
                    let (f, s, l) = wait_final(w, Duration::from_secs(60));
                    first.push(f);
                    full.push(s);
                    last.push(l);
                }
                report(
                    &format!("[{mode}] {what}"),
                    "changes",
                    settings.size,
                    first,
                    full,
                    last,
                );
            };
        run(w, "environment scene file swapped (light change)", &|k| {
            (doc.clone(), env(k))
        });
        run(w, "picked environment turned 20° (light change)", &|k| {
            (doc.clone(), picked(20.0 * (k + 1) as f32))
        });
        run(w, "environment: orbit", &|k| {
            let mut t = env(1);
            t.orbit_deg = settings.orbit_deg + 10.0 * (k + 1) as f32;
            (doc.clone(), t)
        });
        let orbit_fixed = env(1);
        w.request(doc, base.to_path_buf(), &orbit_fixed);
        wait_final(w, Duration::from_secs(60));
        run(w, "environment: material edit", &|k| {
            let mut s = EditorState::from_document(doc.clone(), None);
            s.set_input(
                lobe,
                "intensity",
                Some(InputValue::Float(0.2 + 0.05 * k as f64)),
                false,
            );
            (s.doc.clone(), orbit_fixed.clone())
        });
    }
    w.fast_light_changes = true;
}

/// Prints the medians and worsts of the latencies (ms) to the first coarse, the first
/// full-size and the final image of `what`.
fn report(
    what: &str,
    unit: &str,
    size: u32,
    mut first: Vec<f64>,
    mut full: Vec<f64>,
    mut last: Vec<f64>,
) {
    for v in [&mut first, &mut full, &mut last] {
        v.sort_by(f64::total_cmp);
    }
    let median_worst = |v: &[f64]| (v[v.len() / 2], v[v.len() - 1]);
    let ((c, cw), (f, fw), (l, lw)) = (
        median_worst(&first),
        median_worst(&full),
        median_worst(&last),
    );
    println!(
        "{what} → first coarse image: median {c:.1} ms, worst {cw:.1} ms; → first {size}² image: median {f:.1} ms, worst {fw:.1} ms; → final {size}² image: median {l:.1} ms, worst {lw:.1} ms ({} {unit})",
        first.len(),
    );
}

/// Waits for the final image of the newest request; returns (first image ms, final ms).
fn wait_final(w: &mut PreviewWorker, timeout: Duration) -> (f64, f64, f64) {
    let t0 = Instant::now();
    let gen = w.generation();
    let mut first = None;
    let mut full = None;
    let size = PreviewSettings::default().size as usize;
    while t0.elapsed() < timeout {
        match w.poll() {
            Some(PreviewResult::Frame(f)) if f.generation == gen => {
                first.get_or_insert(f.latency_ms);
                if f.width >= size {
                    full.get_or_insert(f.latency_ms);
                }
                if f.final_pass {
                    return (
                        first.unwrap_or(f.latency_ms),
                        full.unwrap_or(f.latency_ms),
                        f.latency_ms,
                    );
                }
            }
            Some(PreviewResult::Error { message, .. }) => {
                eprintln!("preview error: {message}");
                std::process::exit(1);
            }
            _ => std::thread::sleep(Duration::from_micros(300)),
        }
    }
    eprintln!("preview did not finish within {timeout:?}");
    std::process::exit(1);
}

/// Waits for the first image of the newest request; returns its latency in ms.
fn wait_first(w: &mut PreviewWorker, timeout: Duration) -> f64 {
    let t0 = Instant::now();
    let gen = w.generation();
    while t0.elapsed() < timeout {
        match w.poll() {
            Some(PreviewResult::Frame(f)) if f.generation == gen => return f.latency_ms,
            Some(PreviewResult::Error { message, .. }) => {
                eprintln!("preview error: {message}");
                std::process::exit(1);
            }
            _ => std::thread::sleep(Duration::from_micros(300)),
        }
    }
    eprintln!("preview did not start within {timeout:?}");
    std::process::exit(1);
}
