//! Evaluates the benchmark's varying graph N times (default 100 000): a fixed workload for
//! instruction counting (`valgrind --tool=callgrind`), independent of machine load.

use glam::Vec2;
use std::hint::black_box;
use std::path::Path;
use tress_graph::{compile, load_str, ShadingContext};

/// A varying graph with 10 map nodes (per point and per strand) feeding every lobe.
const VARYING: &str = r#"{"format": "tress-material", "version": 1, "name": "varying", "nodes": [
  {"id": "grad", "type": "strand_gradient", "inputs": {"root": [0.2, 0.1, 0.05], "tip": [0.9, 0.7, 0.4]}},
  {"id": "rnd", "type": "strand_random", "inputs": {"color_min": [0.8, 0.8, 0.8], "color_max": [1.1, 1.1, 1.1], "min": 0.1, "max": 0.3, "seed": 3}},
  {"id": "tint", "type": "math", "inputs": {"operation": "multiply", "a": {"from": "grad"}, "b": {"from": "rnd", "output": "color"}}},
  {"id": "hsv", "type": "hsv_adjust", "inputs": {"color": {"from": "tint"}, "saturation": 1.1, "value": 0.9}},
  {"id": "mix", "type": "mix", "inputs": {"a": {"from": "tint"}, "b": [1, 1, 1], "factor": 0.3}},
  {"id": "info", "type": "strand_info"},
  {"id": "rm", "type": "remap", "inputs": {"value": {"from": "info", "output": "t"}, "to_min": 4, "to_max": 8}},
  {"id": "wide", "type": "math", "inputs": {"operation": "add", "a": {"from": "rm"}, "b": 6}},
  {"id": "gn", "type": "glint_noise", "inputs": {"seed": 11}},
  {"id": "ri", "type": "math", "inputs": {"operation": "multiply", "a": {"from": "rnd", "output": "value"}, "b": 0.8}},
  {"id": "r", "type": "r_lobe", "inputs": {"intensity": {"from": "ri"}, "width": {"from": "rm"}}},
  {"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "tint"}}},
  {"id": "trt", "type": "trt_lobe", "inputs": {"color": {"from": "hsv"}, "width": {"from": "wide"}}},
  {"id": "g", "type": "glints", "inputs": {"color": {"from": "mix"}, "intensity": {"from": "gn", "output": "intensity"}, "angle_min": {"from": "gn", "output": "angle"}, "angle_max": {"from": "gn", "output": "angle"}}},
  {"id": "ms", "type": "dual_scattering"},
  {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "g"}, "multiple": {"from": "ms"}}}
]}"#;

fn contexts() -> Vec<ShadingContext> {
    (0..1024u32)
        .map(|k| ShadingContext {
            strand: k / 16,
            t: (k % 16) as f32 / 15.0,
            root_uv: Vec2::new((k % 37) as f32 / 37.0, (k % 41) as f32 / 41.0),
            ..Default::default()
        })
        .collect()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    // `split`: the renderer's path, strand values once per strand (16 points each here).
    let split = args.next().is_some_and(|a| a == "split");
    let c = compile(&load_str(VARYING, "profile").unwrap(), Path::new(".")).unwrap();
    eprint!("{}", c.summary());
    let ctxs = contexts();
    let mut acc = 0.0f32;
    let mut strand = c.strand_values(&ctxs[0]);
    for k in 0..n {
        let ctx = black_box(&ctxs[k & 1023]);
        let m = if split {
            if k & 15 == 0 {
                strand = c.strand_values(ctx);
            }
            c.material_at_with(&strand, ctx)
        } else {
            c.material_at(ctx)
        };
        if let tress_shading::material::Material::Afc(m) = m {
            acc += m.single.tt.color.x;
        }
    }
    println!("{n} evaluations, checksum {acc}");
}
