//! Shared fixtures of the render tests: a small head groom, the example graphs, a scene.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use tress_graph::CompiledMaterial;
use tress_hair::{generate, Ellipsoid, GroomParams, StrandSet};
use tress_render::*;

/// The example graphs directory of the workspace.
pub fn graphs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs")
}

/// A small deterministic head groom.
pub fn small_groom(strands: usize) -> (StrandSet, Ellipsoid) {
    let g = generate(&GroomParams {
        strands,
        points_per_strand: 12,
        stray_fraction: 0.0,
        // Thicker than real hair so a few thousand strands cover the head at 128².
        root_radius: 0.014,
        tip_radius: 0.005,
        seed: 5,
        ..Default::default()
    });
    (g.strands, g.head.expect("head groom has a head"))
}

/// Compiles a graph document given as JSON text.
pub fn compile_text(text: &str) -> CompiledMaterial {
    let doc = tress_graph::load_str(text, "test").unwrap_or_else(|e| panic!("{e}"));
    tress_graph::compile(&doc, &graphs_dir()).unwrap_or_else(|e| panic!("{e}"))
}

/// Compiles an example graph by file name.
pub fn example(name: &str) -> CompiledMaterial {
    tress_graph::compile_file(&graphs_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The test scene: framed from behind and a little to the side (the groom's hair side), a key
/// light behind the camera and a rim light.
pub fn scene(hair: &StrandSet, head: Ellipsoid) -> Scene {
    let b = framing_bounds(hair, Some(&head));
    let mut s = Scene::framed(b, "key", Some(head)).unwrap();
    s.camera = s.camera.orbit(160.0);
    let to_cam = (s.camera.eye - s.camera.target).normalize();
    s.lights = vec![
        Light {
            kind: LightKind::Directional {
                direction: (to_cam + glam::Vec3::new(0.4, 0.9, 0.0)).normalize(),
            },
            color: glam::Vec3::ONE,
            intensity: 3.0,
        },
        Light {
            kind: LightKind::Directional {
                direction: (-to_cam + glam::Vec3::new(0.0, 0.6, 0.0)).normalize(),
            },
            color: glam::Vec3::ONE,
            intensity: 2.0,
        },
    ];
    s
}

/// Renders at `size`² with `samples` and `threads`.
pub fn render_with(
    scene: &Scene,
    hair: &StrandSet,
    m: &CompiledMaterial,
    size: u32,
    samples: u32,
    threads: usize,
) -> Aovs {
    let settings = RenderSettings {
        width: size,
        height: size,
        samples,
        threads,
        ..Default::default()
    };
    render(scene, hair, m, &settings, &|_| {}, &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Luminance of a linear color.
pub fn lum(c: glam::Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}
