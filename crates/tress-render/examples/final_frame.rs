//! The final-frame benchmark: 1024², 100k strands × 24 segments, three lights, dual
//! scattering, 4 samples. Run under `/usr/bin/time -v` for the peak memory:
//! `cargo run --release -p tress-render --example final_frame -- [threads] [out.png]`

use tress_render::bench::{prepare, run, FINAL};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let threads = args.get(1).and_then(|v| v.parse().ok()).unwrap_or(0);
    let p = prepare(&FINAL);
    let (img, t) = run(&p, threads).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "{}: {:.2} s ({} threads)",
        FINAL.name,
        t.as_secs_f64(),
        threads
    );
    if let Some(out) = args.get(2) {
        tress_render::write_png_atomic(std::path::Path::new(out), &img, "beauty", 0.0).unwrap();
    }
}
