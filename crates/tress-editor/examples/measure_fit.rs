//! Measures the editor's UI frame time while a fit runs in the background (the issue's
//! budget: worst frame ≤ 50 ms): the whole editor UI built in a headless egui context, the
//! preview and plots workers on, one frame every ~16 ms, while
//! 1. Fit to physical (`graphs/physical_brown.json`) runs to the end, and
//! 2. Fit to image (a flat target at the preview's size) runs for `TRESS_MEASURE_FIT_S`
//!    seconds (default 20) and is then stopped (the best graph so far is applied).
//!
//! `cargo run --release -p tress-editor --example measure_fit [GRAPH.json]`

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use tress_editor::{AppOptions, EditorApp, EditorState};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let graph = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("graphs/blonde.json"));
    let opts = AppOptions {
        config_dir: None,
        offer_recovery: false,
        ..AppOptions::default()
    };
    let mut app = EditorApp::new(EditorState::open(&graph).unwrap(), opts);
    let ctx = egui::Context::default();
    let started = Instant::now();
    let frame = |app: &mut EditorApp| {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1280.0, 800.0),
            )),
            time: Some(started.elapsed().as_secs_f64()),
            ..Default::default()
        };
        let t0 = Instant::now();
        let out = ctx.run_ui(input, |ui| app.ui(ui));
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        out.drop_without_applying_deltas();
        ms
    };
    // Warm up: fonts, panels, and the first preview settled.
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(60) {
        frame(&mut app);
        if app.preview_settled() && t.elapsed() > Duration::from_secs(1) {
            break;
        }
        std::thread::sleep(Duration::from_millis(16));
    }

    // 1. Fit to physical, to the end.
    app.start_fit(false, root.join("graphs/physical_brown.json"), &ctx);
    let (times, wall) = run_while_fitting(&mut app, &frame, None);
    report("Fit to physical", &times, wall, &app.state.status);

    // 2. Fit to image, stopped after a while.
    let size = app.preview_settings.size;
    let target = std::env::temp_dir().join(format!("tress-measure-fit-{}.exr", std::process::id()));
    let img = image::Rgb32FImage::from_pixel(size, size, image::Rgb([0.05, 0.04, 0.03]));
    image::DynamicImage::ImageRgb32F(img).save(&target).unwrap();
    let stop_after = std::env::var("TRESS_MEASURE_FIT_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    app.start_fit(true, target.clone(), &ctx);
    let (times, wall) = run_while_fitting(&mut app, &frame, Some(stop_after));
    report("Fit to image", &times, wall, &app.state.status);
    let _ = std::fs::remove_file(&target);
}

/// Frames every ~16 ms until the fit has delivered (stopping it after `stop_after_s`);
/// returns the frame times (ms) while the job ran and the wall time.
fn run_while_fitting(
    app: &mut EditorApp,
    frame: &dyn Fn(&mut EditorApp) -> f64,
    stop_after_s: Option<f64>,
) -> (Vec<f64>, Duration) {
    let t = Instant::now();
    let mut times = Vec::new();
    while app.fit.job.is_some() {
        if let (Some(s), Some(job)) = (stop_after_s, &app.fit.job) {
            if t.elapsed().as_secs_f64() > s {
                job.cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        }
        times.push(frame(app));
        std::thread::sleep(Duration::from_millis(16));
        assert!(
            t.elapsed() < Duration::from_secs(600),
            "the fit never ended"
        );
    }
    // The frame that applied the result (an undoable edit and a new preview request).
    times.push(frame(app));
    (times, t.elapsed())
}

fn report(what: &str, times: &[f64], wall: Duration, status: &str) {
    let mut v = times.to_vec();
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "{what}: UI frame worst {:.2} ms, p99 {:.2} ms, mean {:.2} ms over {} frames in {:.1} s — {status}",
        v[v.len() - 1],
        v[v.len() * 99 / 100],
        mean,
        v.len(),
        wall.as_secs_f64()
    );
}
