//! The environment preview after light changes, repeated (for profiling `tress bench
//! environment`'s preview without its final frames).
//! `cargo run --release -p tress-render --example env_preview_loop -- [repeats] [three]`

use tress_render::bench::{prepare, Workload, PREVIEW};
use tress_render::envbench::{preview_after_light_change, with_environment};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let repeats: usize = args.get(1).and_then(|v| v.parse().ok()).unwrap_or(10);
    let three = args.get(2).is_some_and(|a| a == "three");
    let p = prepare(&Workload {
        lights: 3,
        ..PREVIEW
    });
    let scene = if three {
        p.scene.clone()
    } else {
        with_environment(&p)
    };
    let t = preview_after_light_change(&p, &scene, repeats, true).expect("preview renders");
    println!(
        "first image {:.1} ms, first full size {:.1} ms, last {:.1} ms",
        t[0].as_secs_f64() * 1e3,
        t[1].as_secs_f64() * 1e3,
        t[2].as_secs_f64() * 1e3
    );
}
