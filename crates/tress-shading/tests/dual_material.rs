//! The shading entry point (`material::{Material, Shader}`) and the `--afc` file format with
//! its `"multiple"` object.

use glam::Vec3;
use std::f32::consts::PI;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::dual::{AfcMaterial, DualAfc, ForwardScatter, MultipleParams, TableCache};
use tress_shading::energy::Normalization;
use tress_shading::frame::PairAngles;
use tress_shading::hash::unit_random;
use tress_shading::material::{Material, ShadeSample, Shader};
use tress_shading::physical::{PhysicalHair, PhysicalParams};

fn pairs(count: u32) -> Vec<(Vec3, Vec3, f32)> {
    (0..count)
        .map(|k| {
            let r = |s: u32| unit_random(k, s, 0x3a);
            let d = |a: f32, b: f32| {
                let t = (2.0 * a - 1.0).asin();
                let p = PI * (2.0 * b - 1.0);
                Vec3::new(t.sin(), t.cos() * p.cos(), t.cos() * p.sin())
            };
            (d(r(1), r(2)), d(r(3), r(4)), 2.0 * r(5) - 1.0)
        })
        .collect()
}

fn sum_of_parts(s: &ShadeSample) -> Vec3 {
    s.r + s.tt + s.trt + s.glint + s.back + s.forward
}

fn auburn() -> AfcMaterial {
    serde_json::from_str(include_str!("data/dual/auburn.json")).expect("auburn.json")
}

#[test]
fn afc_shader_matches_the_functions_it_wraps() {
    let cache = TableCache::new();
    let m = auburn();
    let single_only = Shader::new(&Material::afc(m.single), &cache);
    let dual_shader = Shader::new(&Material::Afc(m), &cache);
    assert!(!single_only.has_multiple() && dual_shader.has_multiple());
    let prepared = PreparedAfc::new(&m.single);
    let dual = DualAfc::new(&m.single, &m.multiple.expect("multiple"), &cache);
    assert!(single_only.dual_terms(0.3).is_none());
    assert_eq!(dual_shader.dual_terms(0.3), Some(dual.terms(0.3)));
    for (k, (wo, wi, h)) in pairs(500).into_iter().enumerate() {
        let strand = k as u32;
        let th = PairAngles::of(wo, wi).theta_i;
        // Without multiple scattering only the direct fraction of the global terms is used:
        // none for an exact count (the eval contract), δ of an expected count.
        let fs = dual_shader.forward_from_hair_count(th, 2.5);
        assert_eq!(
            single_only.forward_from_hair_count(th, 2.5),
            ForwardScatter::none()
        );
        let p = prepared.eval(wo, wi, strand);
        let s = single_only.eval(wo, wi, strand, h, &ForwardScatter::none());
        assert_eq!((s.r, s.tt, s.trt, s.glint), (p.r, p.tt, p.trt, p.glint));
        assert_eq!((s.back, s.forward), (Vec3::ZERO, Vec3::ZERO));
        let partial = ForwardScatter { delta: 0.25, ..fs };
        let s = single_only.eval(wo, wi, strand, h, &partial);
        assert_eq!(
            (s.r, s.tt, s.trt, s.glint),
            (p.r * 0.25, p.tt * 0.25, p.trt * 0.25, p.glint * 0.25)
        );
        let s = dual_shader.eval(wo, wi, strand, h, &fs);
        let d = dual.eval(wo, wi, strand, &fs);
        assert_eq!(
            (s.r, s.tt, s.trt, s.glint),
            (d.single.r, d.single.tt, d.single.trt, d.single.glint)
        );
        assert_eq!((s.back, s.forward), (d.back, d.forward));
        assert_eq!(s.total(), sum_of_parts(&s));
        assert_eq!(dual_shader.eval_hair_count(wo, wi, strand, h, 2.5), s);
        assert_eq!(
            single_only.eval_hair_count(wo, wi, strand, h, 2.5),
            single_only.eval(wo, wi, strand, h, &ForwardScatter::none())
        );
        assert_eq!(
            dual_shader.forward_accumulate(&[th, 0.3]),
            dual.forward_accumulate(&[th, 0.3])
        );
    }
}

#[test]
fn physical_shader_maps_the_lobes() {
    let cache = TableCache::new();
    let params = PhysicalParams::default();
    let plain = Shader::new(
        &Material::Physical {
            params,
            multiple: None,
        },
        &cache,
    );
    let multiple = Shader::new(
        &Material::Physical {
            params,
            multiple: Some(MultipleParams::default()),
        },
        &cache,
    );
    assert!(!plain.has_multiple() && multiple.has_multiple());
    for (k, (wo, wi, h)) in pairs(300).into_iter().enumerate() {
        let p = PhysicalHair::new(&params, h).eval(wo, wi);
        let s = plain.eval(wo, wi, k as u32, h, &ForwardScatter::none());
        assert_eq!(
            (s.r, s.tt, s.trt),
            (p.lobes[0], p.lobes[1], p.lobes[2] + p.lobes[3])
        );
        assert_eq!(
            (s.glint, s.back, s.forward),
            (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO)
        );
        let th = PairAngles::of(wo, wi).theta_i;
        let s = multiple.eval(
            wo,
            wi,
            k as u32,
            h,
            &multiple.forward_from_hair_count(th, 1.5),
        );
        assert_eq!(multiple.eval_hair_count(wo, wi, k as u32, h, 1.5), s);
        assert_eq!(s.total(), sum_of_parts(&s));
        assert!(s.total().is_finite() && s.total().min_element() >= 0.0);
        assert_eq!(
            (s.r, s.tt, s.trt),
            (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO),
            "δ = 0 behind 1.5 hairs"
        );
    }
}

#[test]
fn afc_file_with_multiple_object_parses_with_defaults() {
    let m = auburn();
    let mp = m.multiple.expect("multiple");
    assert_eq!(mp.forward_color, Vec3::new(1.0, 0.95, 0.9));
    assert_eq!((mp.forward_intensity, mp.back_intensity), (1.1, 0.9));
    assert_eq!((mp.back_shift_deg, mp.back_width_deg), (2.0, 2.0));
    assert_eq!((mp.d_f, mp.d_b), (0.7, 0.7));
    assert_eq!(mp.normalization, Normalization::Bound);
    assert!(mp.linked, "linked by default");
    assert_eq!(
        mp.lobes, m.single,
        "multiple.lobes default to the single set"
    );
    assert_eq!(m.single.glints.angle_min, 37.0);
    assert!(m.validate().is_ok());

    let text = r#"{"tt": {"width": 5}, "seed": 3,
        "multiple": {"normalization": "unit", "linked": false,
                     "lobes": {"tt": {"azimuthal_width": 30}, "glints": {"intensity": 0.5}}}}"#;
    let m: AfcMaterial = serde_json::from_str(text).expect("parses");
    let mp = m.multiple.expect("multiple");
    assert_eq!(mp.normalization, Normalization::Unit);
    assert!(!mp.linked);
    assert_eq!(mp.lobes.tt.width, 5.0, "not given: the single set's");
    assert_eq!(mp.lobes.tt.azimuthal_width, 30.0);
    assert_eq!(mp.lobes.glints.intensity, 0.5);
    assert_eq!(mp.lobes.r, m.single.r);
    assert_eq!(mp.forward_intensity, 1.0);
    assert_eq!(m.single.seed, 3);
    let none: AfcMaterial = serde_json::from_str("{}").expect("empty file");
    assert_eq!(none, AfcMaterial::default());
    assert_eq!(none.single, AfcParams::default());
}

#[test]
fn afc_file_errors_name_the_field_and_place() {
    for (text, needle) in [
        ("{\"multiple\": {\n  \"back_shfit\": 1}}", "back_shfit"),
        (
            "{\"multiple\": {\"lobes\": {\"tt\": {\"widht\": 1}}}}",
            "widht",
        ),
        ("{\"multiple\": {\"normalization\": \"loose\"}}", "loose"),
        ("{\"multiple\": {\"d_f\": \"a\"}}", "invalid type"),
        ("{\"mulitple\": {}}", "mulitple"),
    ] {
        let e = serde_json::from_str::<AfcMaterial>(text)
            .expect_err(text)
            .to_string();
        assert!(e.contains(needle) && e.contains("line"), "{text}: {e}");
    }
    let e = serde_json::from_str::<AfcMaterial>("{\"multiple\": {\n  \"back_shfit\": 1}}")
        .expect_err("unknown field");
    assert_eq!((e.line(), e.column()), (2, 14), "{e}");
}

#[test]
fn validation_names_the_multiple_field() {
    let mut m = MultipleParams {
        d_f: f32::NAN,
        ..Default::default()
    };
    assert_eq!(m.validate().unwrap_err().field, "multiple.d_f");
    m.d_f = 0.7;
    m.back_color.y = f32::INFINITY;
    assert_eq!(m.validate().unwrap_err().field, "multiple.back_color.g");
    m.back_color.y = 1.0;
    m.lobes.tt.width = -1.0;
    assert_eq!(m.validate().unwrap_err().field, "multiple.lobes.tt.width");
    m.lobes.tt.width = 1.0;
    m.back_width_deg = -20.0; // narrowing is legal
    m.forward_intensity = 40.0; // beyond physical is legal
    assert!(m.validate().is_ok());
    let mat = Material::Physical {
        params: PhysicalParams::default(),
        multiple: Some(MultipleParams {
            back_intensity: f32::NAN,
            ..Default::default()
        }),
    };
    assert_eq!(mat.validate().unwrap_err().field, "multiple.back_intensity");
}

#[test]
fn afc_material_round_trips_through_json() {
    let mut m = auburn();
    if let Some(mp) = m.multiple.as_mut() {
        mp.linked = false;
        mp.lobes.trt.width = 33.0;
        mp.normalization = Normalization::Unit;
    }
    let text = serde_json::to_string_pretty(&m).expect("serializes");
    let back: AfcMaterial = serde_json::from_str(&text).expect(&text);
    assert_eq!(back, m, "{text}");
    let single_only = AfcMaterial {
        multiple: None,
        ..m
    };
    let text = serde_json::to_string(&single_only).expect("serializes");
    assert!(!text.contains("multiple"));
    assert_eq!(
        serde_json::from_str::<AfcMaterial>(&text).expect(&text),
        single_only
    );
}

#[test]
fn shading_types_are_shared_across_threads() {
    fn shared<T: Send + Sync>() {}
    shared::<TableCache>();
    shared::<DualAfc>();
    shared::<Shader>();
    shared::<Material>();
    // One cache filled from two threads holds one table per lobe shape.
    let cache = TableCache::new();
    let m = Material::Afc(auburn());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                for _ in 0..100 {
                    let _ = Shader::new(&m, &cache);
                }
            });
        }
    });
    assert_eq!(cache.len(), 1);
}
