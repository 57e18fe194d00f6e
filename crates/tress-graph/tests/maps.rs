//! Map nodes: gradient ends, per-strand randomness, glint noise, textures, math and types.

mod common;
use common::{compiled, compiled_in, doc, graph};
use glam::{Vec2, Vec3};
use tress_graph::{validate, ShadingContext, GLINT_ANGLE_STEP_DEG};
use tress_shading::afc::AfcParams;
use tress_shading::material::Material;

fn single(m: Material) -> AfcParams {
    match m {
        Material::Afc(a) => a.single,
        Material::Physical { .. } => panic!("AFC expected"),
    }
}

fn ctx(strand: u32, t: f32) -> ShadingContext {
    ShadingContext {
        strand,
        t,
        ..Default::default()
    }
}

const OUT_TT: &str = r#"{"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}}}"#;

#[test]
fn gradient_gives_its_end_colors_at_t_0_and_1() {
    let root = [0.25, 0.15, 0.08];
    let tip = [0.7, 0.5, 0.3];
    for interp in ["linear", "smooth"] {
        let g = format!(
            r#"{{"id": "g", "type": "strand_gradient", "inputs": {{"root": {root:?}, "tip": {tip:?}, "interpolation": "{interp}"}}}}"#
        );
        let text = graph(&[
            &g,
            r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "g"}}}"#,
            OUT_TT,
        ]);
        let c = compiled(&text);
        let f = |t: f32| single(c.material_at(&ctx(0, t))).tt.color;
        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
        assert_eq!(f(0.0), v(root), "{interp}");
        assert_eq!(f(1.0), v(tip), "{interp}");
        let mid = f(0.5);
        let expect = (v(root) + v(tip)) * 0.5;
        assert!((mid - expect).abs().max_element() < 1e-6, "{interp}: {mid}");
    }
    // A ramp between start and end holds its end colors outside.
    let text = graph(&[
        r#"{"id": "g", "type": "strand_gradient", "inputs": {"root": [0, 0, 0], "tip": [1, 1, 1], "start": 0.2, "end": 0.6}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "g"}}}"#,
        OUT_TT,
    ]);
    let c = compiled(&text);
    let f = |t: f32| single(c.material_at(&ctx(0, t))).tt.color.x;
    assert_eq!(f(0.1), 0.0);
    assert_eq!(f(0.7), 1.0);
    assert!((f(0.4) - 0.5).abs() < 1e-6);
}

#[test]
fn strand_random_is_deterministic_per_strand_and_seed() {
    let make = |seed: u32| {
        compiled(&graph(&[
            &format!(
                r#"{{"id": "rnd", "type": "strand_random", "inputs": {{"min": 0.1, "max": 0.5, "color_min": [0, 0, 0], "color_max": [1, 0.5, 0.25], "seed": {seed}}}}}"#
            ),
            r#"{"id": "tt", "type": "tt_lobe", "inputs": {"intensity": {"from": "rnd", "output": "value"}, "color": {"from": "rnd", "output": "color"}}}"#,
            OUT_TT,
        ]))
    };
    let (a, a2, b) = (make(1), make(1), make(2));
    let mut values = Vec::new();
    let mut differs = 0;
    for strand in 0..200 {
        let m = single(a.material_at(&ctx(strand, 0.3)));
        // Same strand, other point along it, other compile: identical.
        assert_eq!(m, single(a.material_at(&ctx(strand, 0.9))));
        assert_eq!(m, single(a2.material_at(&ctx(strand, 0.3))));
        assert!((0.1..=0.5).contains(&m.tt.intensity), "{}", m.tt.intensity);
        // One random number per strand drives value and color together.
        let u = (m.tt.intensity - 0.1) / 0.4;
        assert!((m.tt.color.x - u).abs() < 1e-5 && (m.tt.color.y - 0.5 * u).abs() < 1e-5);
        if single(b.material_at(&ctx(strand, 0.3))).tt.intensity != m.tt.intensity {
            differs += 1;
        }
        values.push(m.tt.intensity);
    }
    assert!(
        differs > 190,
        "another seed gives other values ({differs}/200)"
    );
    let mean = values.iter().sum::<f32>() / values.len() as f32;
    assert!(
        (mean - 0.3).abs() < 0.03,
        "uniform in [0.1, 0.5]: mean {mean}"
    );
}

#[test]
fn glint_noise_is_deterministic_per_strand_and_seed() {
    let make = |seed: u32| {
        compiled(&graph(&[
            &format!(
                r#"{{"id": "gn", "type": "glint_noise", "inputs": {{"angle_min": 25, "angle_max": 50, "intensity": 2, "jitter": 0.5, "seed": {seed}}}}}"#
            ),
            r#"{"id": "g", "type": "glints", "inputs": {"intensity": {"from": "gn", "output": "intensity"}, "angle_min": {"from": "gn", "output": "angle"}, "angle_max": {"from": "gn", "output": "angle"}}}"#,
            r#"{"id": "trt", "type": "trt_lobe", "inputs": {}}"#,
            r#"{"id": "out", "type": "hair_material", "inputs": {"trt": {"from": "trt"}, "glints": {"from": "g"}}}"#,
        ]))
    };
    let (a, b) = (make(7), make(8));
    let mut angles = std::collections::BTreeSet::new();
    let mut differs = 0;
    for strand in 0..300 {
        let m = single(a.material_at(&ctx(strand, 0.2)));
        assert_eq!(
            m,
            single(a.material_at(&ctx(strand, 0.8))),
            "per strand, not per point"
        );
        assert_eq!(m, single(make(7).material_at(&ctx(strand, 0.2))));
        let g = m.glints;
        assert_eq!(g.angle_min, g.angle_max);
        assert!((25.0..=50.0).contains(&g.angle_min), "{}", g.angle_min);
        let steps = g.angle_min / GLINT_ANGLE_STEP_DEG;
        assert_eq!(steps, steps.round(), "quantized to the step");
        assert!(
            (1.0..=3.0).contains(&g.intensity),
            "2 ± 50%: {}",
            g.intensity
        );
        angles.insert(g.angle_min.to_bits());
        if single(b.material_at(&ctx(strand, 0.2))).glints != g {
            differs += 1;
        }
    }
    assert!(
        angles.len() > 30,
        "angles spread over the range: {}",
        angles.len()
    );
    assert!(
        differs > 280,
        "another seed gives other glints ({differs}/300)"
    );
}

/// Writes a 4×2 RGB PNG: row 0 (top) red, green, blue, white; row 1 black, gray, yellow, cyan.
fn write_png(dir: &std::path::Path) {
    let px: [[u8; 3]; 8] = [
        [255, 0, 0],
        [0, 255, 0],
        [0, 0, 255],
        [255, 255, 255],
        [0, 0, 0],
        [128, 128, 128],
        [255, 255, 0],
        [0, 255, 255],
    ];
    let mut img = image::RgbImage::new(4, 2);
    for (i, p) in px.iter().enumerate() {
        img.put_pixel((i % 4) as u32, (i / 4) as u32, image::Rgb(*p));
    }
    img.save(dir.join("map.png")).unwrap();
}

#[test]
fn texture_samples_the_expected_texel() {
    let dir = std::env::temp_dir().join(format!("tress-graph-tex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_png(&dir);
    let text = |srgb: bool, wrap: &str| {
        graph(&[
            &format!(
                r#"{{"id": "tex", "type": "texture", "inputs": {{"file": "map.png", "srgb": {srgb}, "wrap": "{wrap}"}}}}"#
            ),
            r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "tex", "output": "color"}, "intensity": {"from": "tex", "output": "value"}}}"#,
            OUT_TT,
        ])
    };
    let c = compiled_in(&text(false, "repeat"), &dir);
    let at = |c: &tress_graph::CompiledMaterial, u: f32, v: f32| {
        single(c.material_at(&ShadingContext {
            root_uv: Vec2::new(u, v),
            ..Default::default()
        }))
        .tt
    };
    // Texel (i, j) has its center at u = (i + ½)/4, v = 1 − (j + ½)/2 (v runs bottom → top).
    assert_eq!(at(&c, 0.125, 0.75).color, Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(at(&c, 0.375, 0.75).color, Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(at(&c, 0.875, 0.25).color, Vec3::new(0.0, 1.0, 1.0));
    assert_eq!(at(&c, 0.625, 0.25).color, Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(
        at(&c, 0.125, 0.75).intensity,
        1.0,
        "value output = red channel"
    );
    // Bilinear halfway between red and green texels.
    let mid = at(&c, 0.25, 0.75).color;
    assert!(
        (mid - Vec3::new(0.5, 0.5, 0.0)).abs().max_element() < 1e-6,
        "{mid}"
    );
    // Repeat: u + 1 is the same texel; clamp: far outside is the edge texel.
    assert_eq!(at(&c, 1.125, 0.75).color, Vec3::new(1.0, 0.0, 0.0));
    let clamp = compiled_in(&text(false, "clamp"), &dir);
    assert_eq!(at(&clamp, 7.0, 0.75).color, Vec3::new(1.0, 1.0, 1.0));
    let mirror = compiled_in(&text(false, "mirror"), &dir);
    assert_eq!(at(&mirror, -0.125, 0.75).color, Vec3::new(1.0, 0.0, 0.0));
    // sRGB decoding: 128 → 0.2158 linear.
    let srgb = compiled_in(&text(true, "repeat"), &dir);
    let gray = at(&srgb, 0.375, 0.25).color.x;
    assert!((gray - 0.215_861).abs() < 1e-4, "{gray}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn math_mix_remap_and_hsv_compute_per_channel() {
    let c = compiled(&graph(&[
        r#"{"id": "s", "type": "strand_info", "inputs": {}}"#,
        r#"{"id": "m", "type": "math", "inputs": {"operation": "multiply", "a": {"from": "s", "output": "t"}, "b": [1, 0.5, 0.25]}}"#,
        r#"{"id": "d", "type": "math", "inputs": {"operation": "divide", "a": 1, "b": {"from": "s", "output": "t"}}}"#,
        r#"{"id": "rm", "type": "remap", "inputs": {"value": {"from": "s", "output": "t"}, "from_min": 0.5, "from_max": 1, "to_min": 2, "to_max": 4}}"#,
        r#"{"id": "h", "type": "hsv_adjust", "inputs": {"color": {"from": "m"}, "hue": 120}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "m"}, "intensity": {"from": "d"}, "width": {"from": "rm"}}}"#,
        r#"{"id": "trt", "type": "trt_lobe", "inputs": {"color": {"from": "h"}}}"#,
        r#"{"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}, "trt": {"from": "trt"}}}"#,
    ]));
    let m = single(c.material_at(&ctx(0, 0.8)));
    assert_eq!(m.tt.color, Vec3::new(0.8, 0.4, 0.2));
    assert!((m.tt.intensity - 1.25).abs() < 1e-6);
    assert!((m.tt.width - 3.2).abs() < 1e-5, "{}", m.tt.width);
    // Hue +120°: the red-dominant color becomes green-dominant with the same value.
    assert!(
        (m.trt.color - Vec3::new(0.2, 0.8, 0.4)).abs().max_element() < 1e-5,
        "{}",
        m.trt.color
    );
    // t = 0: divide by zero is 0, not inf; remap clamps below from_min.
    let m = single(c.material_at(&ctx(0, 0.0)));
    assert_eq!(m.tt.intensity, 0.0);
    assert_eq!(m.tt.width, 2.0);
}

#[test]
fn maps_outside_hard_ranges_are_clamped_per_point() {
    // A map may compute a negative width or intensity at some points: the material clamps it.
    let c = compiled(&graph(&[
        r#"{"id": "s", "type": "strand_info", "inputs": {}}"#,
        r#"{"id": "neg", "type": "math", "inputs": {"operation": "subtract", "a": {"from": "s", "output": "t"}, "b": 0.5}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"intensity": {"from": "neg"}, "width": {"from": "neg"}}}"#,
        OUT_TT,
    ]));
    let m = single(c.material_at(&ctx(0, 0.0)));
    assert_eq!((m.tt.intensity, m.tt.width), (0.0, 0.0));
    assert!(m.validate().is_ok());
    let m = single(c.material_at(&ctx(0, 1.0)));
    assert_eq!(m.tt.intensity, 0.5);
}

#[test]
fn value_ports_take_the_type_of_their_inputs() {
    // mix of two floats is a float: it may feed an intensity.
    let ok = graph(&[
        r#"{"id": "m", "type": "mix", "inputs": {"a": 0.1, "b": 0.3, "factor": 0.5}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"intensity": {"from": "m"}}}"#,
        OUT_TT,
    ]);
    let c = compiled(&ok);
    assert!(c.is_constant(), "constant maps fold");
    assert!((single(*c.constant_material().unwrap()).tt.intensity - 0.2).abs() < 1e-7);
    // mix with a color is a color: it may not.
    let bad = graph(&[
        r#"{"id": "m", "type": "mix", "inputs": {"a": 0.1, "b": [0.3, 0.2, 0.1]}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"intensity": {"from": "m"}}}"#,
        OUT_TT,
    ]);
    let d = validate(&doc(&bad), std::path::Path::new("."));
    assert_eq!(d.len(), 1, "{d}");
    assert!(
        d.to_string().contains(
            "type mismatch: 'intensity' expects a number, but 'm'.'value' (mix) gives a color"
        ),
        "{d}"
    );
    // A float feeding a color is promoted to gray.
    let c = compiled(&graph(&[
        r#"{"id": "f", "type": "float", "inputs": {"value": 0.4}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "f"}}}"#,
        OUT_TT,
    ]));
    assert_eq!(
        single(*c.constant_material().unwrap()).tt.color,
        Vec3::splat(0.4)
    );
}

#[test]
fn noise_is_deterministic_and_varies_along_the_strand() {
    let c = compiled(&graph(&[
        r#"{"id": "n", "type": "noise", "inputs": {"frequency": 8, "octaves": 2, "min": 0.1, "max": 0.3, "seed": 4}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"intensity": {"from": "n"}}}"#,
        OUT_TT,
    ]));
    let vals: Vec<f32> = (0..50)
        .map(|k| single(c.material_at(&ctx(3, k as f32 / 49.0))).tt.intensity)
        .collect();
    let again: Vec<f32> = (0..50)
        .map(|k| single(c.material_at(&ctx(3, k as f32 / 49.0))).tt.intensity)
        .collect();
    assert_eq!(vals, again);
    assert!(vals.iter().all(|v| (0.1..=0.3).contains(v)), "{vals:?}");
    let spread = vals.iter().cloned().fold(f32::MIN, f32::max)
        - vals.iter().cloned().fold(f32::MAX, f32::min);
    assert!(spread > 0.05, "{spread}");
}

#[test]
fn per_strand_maps_make_a_per_strand_material() {
    let c = compiled(&graph(&[
        r#"{"id": "rnd", "type": "strand_random", "inputs": {"seed": 2}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"intensity": {"from": "rnd", "output": "value"}}}"#,
        OUT_TT,
    ]));
    assert_eq!(c.variation(), tress_graph::Variation::PerStrand);
}
