//! Renders a procedural head groom to PNG files in the OS temp dir, for looking at and timing.
//! `cargo run --release -p tress-render --example demo -- [strands] [segments] [size] [samples] [preset]`

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use tress_render::*;

fn groom(strands: usize, segs: usize, seed: u64) -> (StrandSet, Ellipsoid) {
    let g = tress_hair::generate(&tress_hair::GroomParams {
        strands,
        points_per_strand: segs + 1,
        seed,
        style: match std::env::var("STYLE").as_deref() {
            Ok("wavy") => tress_hair::Style::Wavy,
            Ok("curly") => tress_hair::Style::Curly,
            _ => tress_hair::Style::Straight,
        },
        ..Default::default()
    });
    (g.strands, g.head.expect("head groom"))
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let strands = a.get(1).and_then(|v| v.parse().ok()).unwrap_or(20000);
    let segs = a.get(2).and_then(|v| v.parse().ok()).unwrap_or(16);
    let size = a.get(3).and_then(|v| v.parse().ok()).unwrap_or(512);
    let samples = a.get(4).and_then(|v| v.parse().ok()).unwrap_or(4);
    let preset = a.get(5).cloned().unwrap_or_else(|| "three_point".into());
    let t0 = Instant::now();
    let (hair, head) = groom(strands, segs, 7);
    println!("groom {:?}", t0.elapsed());
    let mut scene = Scene::framed(framing_bounds(&hair, Some(&head)), &preset, Some(head)).unwrap();
    let orbit: f32 = std::env::var("ORBIT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    scene.camera = scene.camera.orbit(orbit);
    if std::env::var_os("CAMLIGHTS").is_some() {
        // A key light above and behind the camera, and a rim light behind the hair.
        let to_cam = (scene.camera.eye - scene.camera.target).normalize();
        let side = to_cam.cross(glam::Vec3::Y).normalize();
        scene.lights = vec![
            Light {
                kind: LightKind::Directional {
                    direction: (to_cam + 0.5 * side + glam::Vec3::new(0.0, 0.9, 0.0)).normalize(),
                },
                color: glam::Vec3::new(1.0, 0.96, 0.9),
                intensity: 3.5,
            },
            Light {
                kind: LightKind::Directional {
                    direction: (-to_cam - 0.6 * side + glam::Vec3::new(0.0, 0.7, 0.0)).normalize(),
                },
                color: glam::Vec3::new(0.85, 0.9, 1.0),
                intensity: 2.5,
            },
            Light {
                kind: LightKind::Directional {
                    direction: (to_cam - 1.2 * side + glam::Vec3::new(0.0, 0.1, 0.0)).normalize(),
                },
                color: glam::Vec3::new(0.8, 0.85, 1.0),
                intensity: 0.6,
            },
        ];
    }
    let exposure: f32 = std::env::var("EXPOSURE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    let graph = std::env::var("GRAPH").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../graphs/brunette.json").into()
    });
    let mat =
        tress_graph::compile_file(std::path::Path::new(&graph)).unwrap_or_else(|e| panic!("{e}"));
    let settings = RenderSettings {
        width: size,
        height: size,
        samples,
        ..Default::default()
    };
    let t0 = Instant::now();
    let img = render(
        &scene,
        &hair,
        &mat,
        &settings,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    println!(
        "render {}x{} {} strands x {} segs, {} spp: {:?}",
        size,
        size,
        strands,
        segs,
        samples,
        t0.elapsed()
    );
    for n in ["beauty", "r", "trt", "tt", "alpha"] {
        write_png_atomic(
            &std::env::temp_dir().join(format!("demo_{n}.png")),
            &img,
            n,
            exposure,
        )
        .unwrap();
    }
}
