//! Renders the preview benchmark workload a few times (for profiling).
//! `cargo run --release -p tress-render --example preview_loop -- [iterations] [threads]`

use tress_render::bench::{prepare, run, PREVIEW};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|v| v.parse().ok()).unwrap_or(10);
    let threads = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(2);
    let p = prepare(&PREVIEW);
    for _ in 0..n {
        let (img, t) = run(&p, threads).unwrap();
        println!("{:.1} ms", t.as_secs_f64() * 1e3);
        if std::env::var_os("SAVE").is_some() {
            tress_render::write_png_atomic(
                &std::env::temp_dir().join("preview.png"),
                &img,
                "beauty",
                0.0,
            )
            .unwrap();
        }
    }
}
