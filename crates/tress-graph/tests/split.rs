//! The per-strand / per-point split (`strand_values` + `material_at_with`) and evaluation in a
//! reused scratch (`material_in`) give exactly what `material_at` gives, for every shipped
//! graph and for graphs using every map node.

mod common;

use common::{compiled, root};
use glam::{Vec2, Vec3};
use tress_graph::{compile_file, CompiledMaterial, ShadingContext, Variation};
use tress_shading::material::Material;

/// Bit-exact comparison (Debug prints f32 round-trip exact and keeps −0.0).
fn same(a: &Material, b: &Material) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Points along several strands (including t outside [0, 1], UVs outside [0, 1], and a
/// strand of non-finite values: the scratch path's range checks must not be fooled).
fn strands() -> Vec<Vec<ShadingContext>> {
    let odd = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -0.0,
        1e30,
        -1e30,
    ];
    // One strand with odd t, and strands (of two points) with an odd root UV.
    let mut out: Vec<Vec<ShadingContext>> = vec![odd
        .iter()
        .map(|&t| ShadingContext {
            strand: 5,
            t,
            root_uv: Vec2::new(0.5, 0.5),
            ..Default::default()
        })
        .collect()];
    out.extend(odd.iter().enumerate().map(|(k, &x)| {
        [0.25, 0.75]
            .map(|t| ShadingContext {
                strand: 6 + k as u32,
                t,
                root_uv: Vec2::new(x, 0.25),
                ..Default::default()
            })
            .to_vec()
    }));
    out.extend((0..40u32).map(|s| {
        let strand = s.wrapping_mul(2_654_435_761);
        let root_uv = Vec2::new(s as f32 * 0.37 - 3.0, (s % 7) as f32 / 7.0);
        (0..12)
            .map(|k| ShadingContext {
                strand,
                t: k as f32 / 10.0 - 0.05,
                root_uv,
                position: Vec3::new(k as f32, s as f32, 0.5),
                ..Default::default()
            })
            .collect()
    }));
    out
}

fn check(name: &str, c: &CompiledMaterial) {
    // One scratch for every point of every strand, as a renderer's tile uses it.
    let mut scratch = c.scratch();
    for points in strands() {
        let sv = c.strand_values(&points[0]);
        for ctx in &points {
            let whole = c.material_at(ctx);
            let split = c.material_at_with(&sv, ctx);
            assert!(
                same(&whole, &split),
                "{name} at {ctx:?}:\n{whole:?}\n{split:?}"
            );
            let direct = c.material_in(&mut scratch, ctx);
            assert!(
                same(&whole, direct),
                "{name} in scratch at {ctx:?}:\n{whole:?}\n{direct:?}"
            );
            if c.variation() != Variation::PerPoint {
                assert!(
                    same(&whole, sv.material()),
                    "{name}: strand material differs"
                );
            }
        }
    }
}

#[test]
fn split_matches_material_at_for_shipped_graphs() {
    let mut n = 0;
    for e in std::fs::read_dir(root().join("graphs")).unwrap() {
        let path = e.unwrap().path();
        let c = match compile_file(&path) {
            Ok(c) => c,
            Err(e) => panic!("{}: {e}", path.display()),
        };
        check(&path.display().to_string(), &c);
        n += 1;
    }
    assert!(n >= 5, "only {n} graphs found");
}

const EVERY_MAP: &str = r#"{"format": "tress-material", "version": 1, "name": "ops", "nodes": [
 {"id": "s", "type": "strand_info"},
 {"id": "n", "type": "noise", "inputs": {"frequency": 3, "scalp_frequency": 5, "octaves": 3, "min": 0.2, "max": 0.9, "seed": 4}},
 {"id": "p", "type": "math", "inputs": {"operation": "power", "a": {"from": "n"}, "b": 2.2}},
 {"id": "d", "type": "math", "inputs": {"operation": "divide", "a": 1, "b": {"from": "s", "output": "t"}}},
 {"id": "c", "type": "math", "inputs": {"operation": "clamp", "a": {"from": "d"}, "b": 0.5, "c": 3}},
 {"id": "mn", "type": "math", "inputs": {"operation": "min", "a": {"from": "s", "output": "root_u"}, "b": {"from": "s", "output": "root_v"}}},
 {"id": "mx", "type": "math", "inputs": {"operation": "max", "a": {"from": "mn"}, "b": {"from": "p"}}},
 {"id": "sb", "type": "math", "inputs": {"operation": "subtract", "a": {"from": "mx"}, "b": 0.25}},
 {"id": "rm", "type": "remap", "inputs": {"value": {"from": "sb"}, "from_min": 0.1, "from_max": 0.6, "to_min": -2, "to_max": 9, "clamp": true}},
 {"id": "g", "type": "strand_gradient", "inputs": {"root": [0.9, 0.2, 0.05], "tip": [0.1, 0.5, 0.9], "start": 0.2, "end": 0.7, "interpolation": "smooth"}},
 {"id": "h", "type": "hsv_adjust", "inputs": {"color": {"from": "g"}, "hue": 77, "saturation": 0.7, "value": 1.3}},
 {"id": "h2", "type": "hsv_adjust", "inputs": {"color": {"from": "h"}, "hue": {"from": "rm"}}},
 {"id": "gn", "type": "glint_noise", "inputs": {"angle_min": 25, "angle_max": 50, "intensity": 2, "jitter": 0.5, "seed": 9}},
 {"id": "rnd", "type": "strand_random", "inputs": {"min": -1, "max": 30, "seed": 2}},
 {"id": "r", "type": "r_lobe", "inputs": {"color": {"from": "h2"}, "intensity": {"from": "c"}, "shift": {"from": "rm"}, "width": {"from": "rnd", "output": "value"}}},
 {"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "h"}, "intensity": {"from": "p"}, "shift": {"from": "sb"}, "width": {"from": "rm"}, "azimuthal_width": {"from": "rnd", "output": "value"}}},
 {"id": "trt", "type": "trt_lobe", "inputs": {"color": {"from": "g"}, "shift": {"from": "d"}}},
 {"id": "gl", "type": "glints", "inputs": {"intensity": {"from": "gn", "output": "intensity"}, "angle_min": {"from": "gn", "output": "angle"}, "angle_max": {"from": "rm"}, "azimuthal_width": {"from": "d"}}},
 {"id": "ms", "type": "dual_scattering", "inputs": {"forward_color": {"from": "h"}, "back_intensity": {"from": "d"}, "back_shift": {"from": "sb"}, "d_b": {"from": "n"}}},
 {"id": "gl2", "type": "glints", "inputs": {"intensity": {"from": "rm"}, "seed": 5}},
 {"id": "cp", "type": "coupling", "inputs": {"linked": false, "glints": {"from": "gl2"}}},
 {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "gl"}, "multiple": {"from": "ms"}, "coupling": {"from": "cp"}}}
]}"#;

/// Per-strand values only, with linked coupling (the multiple lobes mirror the single ones).
const PER_STRAND: &str = r#"{"format": "tress-material", "version": 1, "name": "ps", "nodes": [
 {"id": "rnd", "type": "strand_random", "inputs": {"min": 0.1, "max": 0.9, "color_min": [0.2, 0.1, 0.0], "color_max": [0.9, 0.8, 0.7], "seed": 7}},
 {"id": "gn", "type": "glint_noise", "inputs": {"seed": 3}},
 {"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "rnd", "output": "color"}, "intensity": {"from": "rnd", "output": "value"}}},
 {"id": "g", "type": "glints", "inputs": {"angle_min": {"from": "gn", "output": "angle"}, "angle_max": {"from": "gn", "output": "angle"}}},
 {"id": "ms", "type": "dual_scattering"},
 {"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}, "glints": {"from": "g"}, "multiple": {"from": "ms"}}}
]}"#;

const PHYSICAL: &str = r#"{"format": "tress-material", "version": 1, "name": "ph", "nodes": [
 {"id": "s", "type": "strand_info"},
 {"id": "rnd", "type": "strand_random", "inputs": {"min": 0.2, "max": 1.5, "seed": 2}},
 {"id": "ms", "type": "dual_scattering", "inputs": {"d_f": {"from": "s", "output": "t"}}},
 {"id": "out", "type": "physical_hair", "inputs": {"eumelanin": {"from": "rnd", "output": "value"}, "beta_m": {"from": "s", "output": "t"}, "multiple": {"from": "ms"}}}
]}"#;

#[test]
fn split_matches_material_at_for_every_map_node() {
    let every = compiled(EVERY_MAP);
    assert_eq!(every.variation(), Variation::PerPoint);
    check("every map", &every);
    let per_strand = compiled(PER_STRAND);
    assert_eq!(per_strand.variation(), Variation::PerStrand);
    check("per strand", &per_strand);
    check("physical", &compiled(PHYSICAL));
    // The benchmark's graph (specialised remap of t, mix with constants, hsv, glint noise).
    check(
        "bench varying",
        &compiled(include_str!("../benches/varying.json")),
    );
}

#[test]
fn per_strand_values_differ_between_strands_and_foreign_values_fall_back() {
    let c = compiled(PER_STRAND);
    let ctx = |strand| ShadingContext {
        strand,
        ..Default::default()
    };
    let (a, b) = (c.strand_values(&ctx(1)), c.strand_values(&ctx(2)));
    assert!(!same(a.material(), b.material()), "strands 1 and 2 agree");
    // Values of another material (a different register file) are not used.
    let other = compiled(EVERY_MAP);
    let foreign = other.strand_values(&ctx(1));
    assert!(same(
        &c.material_at_with(&foreign, &ctx(2)),
        &c.material_at(&ctx(2))
    ));
    // So is a scratch of another material: it is re-initialised for this one.
    let mut scratch = other.scratch();
    other.material_in(&mut scratch, &ctx(3));
    assert!(same(
        c.material_in(&mut scratch, &ctx(2)),
        &c.material_at(&ctx(2))
    ));
}
