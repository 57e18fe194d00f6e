//! Reproducible render workloads and a timing report, shared by the criterion benchmarks and
//! `tress bench render`.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use glam::Vec3;
use tress_graph::CompiledMaterial;
use tress_hair::{generate, Groom, GroomParams};

use crate::{framing_bounds, render, Aovs, Light, LightKind, RenderError, RenderSettings, Scene};

/// One benchmark workload: a head groom, lights and image settings.
#[derive(Clone, Debug)]
pub struct Workload {
    /// Short name for reports.
    pub name: &'static str,
    /// Strand count.
    pub strands: usize,
    /// Segments per strand.
    pub segments: usize,
    /// Image side in pixels.
    pub size: u32,
    /// Samples per pixel.
    pub samples: u32,
    /// Number of lights (1 = key, 3 = key, rim and fill).
    pub lights: usize,
}

/// The editor preview target: 256², 10k strands × 16 segments, one light, dual scattering.
pub const PREVIEW: Workload = Workload {
    name: "preview 256² 10k×16 1 light",
    strands: 10_000,
    segments: 16,
    size: 256,
    samples: 1,
    lights: 1,
};

/// The final-frame target: 1024², 100k strands × 24 segments, three lights, 4 samples.
pub const FINAL: Workload = Workload {
    name: "final 1024² 100k×24 3 lights",
    strands: 100_000,
    segments: 24,
    size: 1024,
    samples: 4,
    lights: 3,
};

/// The benchmark material: brown AFC lobes with dual scattering (a constant material).
pub const BENCH_GRAPH: &str = r#"{
  "format": "tress-material", "version": 1, "name": "bench brown",
  "nodes": [
    {"id": "r", "type": "r_lobe", "inputs": {"color": [1.0, 0.95, 0.9], "intensity": 0.14}},
    {"id": "tt", "type": "tt_lobe", "inputs": {"color": [0.55, 0.32, 0.16]}},
    {"id": "trt", "type": "trt_lobe", "inputs": {"color": [0.6, 0.36, 0.18]}},
    {"id": "glints", "type": "glints", "inputs": {}},
    {"id": "ms", "type": "dual_scattering", "inputs": {"forward_color": [0.6, 0.4, 0.25], "back_color": [0.6, 0.4, 0.25]}},
    {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "glints"}, "multiple": {"from": "ms"}}}
  ],
  "editor": {}
}"#;

/// A prepared workload: the groom, the scene and a dual scattering material.
pub struct Prepared {
    /// The groom.
    pub groom: Groom,
    /// The scene (camera behind the head, lights around the camera).
    pub scene: Scene,
    /// The default AFC material with dual scattering on.
    pub material: CompiledMaterial,
    /// Render settings (threads 0 = all cores).
    pub settings: RenderSettings,
}

/// Builds the groom, scene and material of a workload.
pub fn prepare(w: &Workload) -> Prepared {
    let groom = generate(&GroomParams {
        strands: w.strands,
        points_per_strand: w.segments + 1,
        seed: 1,
        ..Default::default()
    });
    let scene = bench_scene(&groom, w.lights);
    let doc = tress_graph::load_str(BENCH_GRAPH, "bench graph").expect("bench graph parses");
    let material =
        tress_graph::compile(&doc, std::path::Path::new(".")).expect("bench graph compiles");
    Prepared {
        groom,
        scene,
        material,
        settings: RenderSettings {
            width: w.size,
            height: w.size,
            samples: w.samples,
            ..Default::default()
        },
    }
}

/// The benchmark scene: camera behind and above the head, a key light over the camera, then a
/// rim light behind the hair and a fill from the side.
pub fn bench_scene(groom: &Groom, lights: usize) -> Scene {
    let b = framing_bounds(&groom.strands, groom.head.as_ref());
    let mut s = Scene::framed(b, "key", groom.head).expect("key preset exists");
    s.camera = s.camera.orbit(160.0);
    let to_cam = (s.camera.eye - s.camera.target).normalize();
    let side = to_cam.cross(Vec3::Y).normalize();
    let dir = |d: Vec3, color: Vec3, intensity: f32| Light {
        kind: LightKind::Directional {
            direction: d.normalize(),
        },
        color,
        intensity,
    };
    let all = [
        dir(
            to_cam + 0.5 * side + Vec3::new(0.0, 0.9, 0.0),
            Vec3::new(1.0, 0.96, 0.9),
            3.5,
        ),
        dir(
            -to_cam - 0.6 * side + Vec3::new(0.0, 0.7, 0.0),
            Vec3::new(0.85, 0.9, 1.0),
            2.5,
        ),
        dir(
            to_cam - 1.2 * side + Vec3::new(0.0, 0.1, 0.0),
            Vec3::new(0.8, 0.85, 1.0),
            0.6,
        ),
    ];
    s.lights = all[..lights.clamp(1, 3)].to_vec();
    s
}

/// Renders a prepared workload once with `threads` (0 = all cores), returning the image and
/// the wall time.
pub fn run(p: &Prepared, threads: usize) -> Result<(Aovs, Duration), RenderError> {
    let settings = RenderSettings {
        threads,
        ..p.settings
    };
    let t0 = Instant::now();
    let a = render(
        &p.scene,
        &p.groom.strands,
        &p.material,
        &settings,
        &|_| {},
        &AtomicBool::new(false),
    )?;
    Ok((a, t0.elapsed()))
}

/// Times the preview target (best of `repeats`), its 1 → 2 thread scaling and the cost of
/// twice the strands, as a printable report (for `tress bench render`).
pub fn bench_report(repeats: usize) -> Result<String, RenderError> {
    let repeats = repeats.max(1);
    let best = |p: &Prepared, threads: usize| -> Result<Duration, RenderError> {
        let mut b = Duration::MAX;
        for _ in 0..repeats {
            b = b.min(run(p, threads)?.1);
        }
        Ok(b)
    };
    let p = prepare(&PREVIEW);
    let t2 = best(&p, 2)?;
    let t1 = best(&p, 1)?;
    let double = prepare(&Workload {
        strands: 2 * PREVIEW.strands,
        ..PREVIEW
    });
    let td = best(&double, 2)?;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    Ok(format!(
        "{}: {:.1} ms with 2 threads (target 150 ms), {:.1} ms with 1 thread\n\
         thread scaling 1 -> 2: {:.2}x (target >= 1.7x)\n\
         twice the strands (20k): {:.1} ms, {:.2}x the time (target <= 2.2x)\n",
        PREVIEW.name,
        ms(t2),
        ms(t1),
        ms(t1) / ms(t2),
        ms(td),
        ms(td) / ms(t2)
    ))
}
