//! The AFC single-scattering function: decoupling of the controls and parts adding up.

use glam::Vec3;
use std::f32::consts::PI;
use tress_shading::afc::{AfcParams, AfcSample, PreparedAfc};
use tress_shading::hash::unit_random;

fn pairs(count: u32) -> Vec<(Vec3, Vec3)> {
    let r = |k: u32| unit_random(k, 42, 9);
    (0..count)
        .map(|k| {
            let d = |a: u32| {
                let t = (2.0 * r(4 * k + a) - 1.0).asin();
                let p = PI * (2.0 * r(4 * k + a + 1) - 1.0);
                Vec3::new(t.sin(), t.cos() * p.cos(), t.cos() * p.sin())
            };
            (d(0), d(2))
        })
        .collect()
}

fn base() -> AfcParams {
    let mut p = AfcParams::default();
    // Wide lobes and a visible glint so that every column is non-zero somewhere.
    p.r.width = 15.0;
    p.tt.width = 12.0;
    p.tt.azimuthal_width = 40.0;
    p.trt.width = 20.0;
    p.glints.color = Some(Vec3::new(1.0, 0.8, 0.6));
    p.glints.azimuthal_width = 15.0;
    p
}

fn columns(s: &AfcSample) -> [Vec3; 4] {
    [s.r, s.tt, s.trt, s.glint]
}

const NAMES: [&str; 4] = ["r", "tt", "trt", "glint"];

/// Every control, each with the columns it may change (R, TT, TRT, glint). The TRT intensity
/// and longitudinal shape drive the glint too: the glint is the caustic part of TRT and the
/// seed's formula f'_G = C_G I_TRT M'_TRT N'_G says so.
#[allow(clippy::type_complexity)]
fn controls() -> Vec<(&'static str, fn(&mut AfcParams), [bool; 4])> {
    vec![
        (
            "r.color",
            |p| p.r.color = Vec3::new(0.2, 0.9, 0.4),
            [true, false, false, false],
        ),
        (
            "r.intensity",
            |p| p.r.intensity = 0.9,
            [true, false, false, false],
        ),
        ("r.shift", |p| p.r.shift = 4.0, [true, false, false, false]),
        ("r.width", |p| p.r.width = 3.0, [true, false, false, false]),
        (
            "tt.color",
            |p| p.tt.color = Vec3::new(0.9, 0.3, 0.1),
            [false, true, false, false],
        ),
        (
            "tt.intensity",
            |p| p.tt.intensity = 2.0,
            [false, true, false, false],
        ),
        (
            "tt.shift",
            |p| p.tt.shift = -8.0,
            [false, true, false, false],
        ),
        (
            "tt.width",
            |p| p.tt.width = 30.0,
            [false, true, false, false],
        ),
        (
            "tt.azimuthal_width",
            |p| p.tt.azimuthal_width = 70.0,
            [false, true, false, false],
        ),
        (
            "trt.color",
            |p| p.trt.color = Vec3::new(0.5, 0.4, 0.1),
            [false, false, true, false],
        ),
        (
            "trt.intensity",
            |p| p.trt.intensity = 0.5,
            [false, false, true, true],
        ),
        (
            "trt.shift",
            |p| p.trt.shift = 2.0,
            [false, false, true, true],
        ),
        (
            "trt.width",
            |p| p.trt.width = 40.0,
            [false, false, true, true],
        ),
        (
            "glints.color",
            |p| p.glints.color = Some(Vec3::new(0.1, 1.0, 1.0)),
            [false, false, false, true],
        ),
        (
            "glints.intensity",
            |p| p.glints.intensity = 7.0,
            [false, false, false, true],
        ),
        (
            "glints.azimuthal_width",
            |p| p.glints.azimuthal_width = 2.0,
            [false, false, false, true],
        ),
        (
            "glints.angle_min",
            |p| p.glints.angle_min = 10.0,
            [false, false, false, true],
        ),
        (
            "glints.angle_max",
            |p| p.glints.angle_max = 80.0,
            [false, false, false, true],
        ),
        ("seed", |p| p.seed = 99, [false, false, false, true]),
    ]
}

#[test]
fn each_control_changes_only_its_lobe_column() {
    let b = base();
    let e0 = PreparedAfc::new(&b);
    let ps = pairs(2000);
    for (name, edit, may) in controls() {
        let mut p = b;
        edit(&mut p);
        let e1 = PreparedAfc::new(&p);
        let mut changed = [false; 4];
        for (k, &(wo, wi)) in ps.iter().enumerate() {
            let (a, c) = (
                columns(&e0.eval(wo, wi, k as u32)),
                columns(&e1.eval(wo, wi, k as u32)),
            );
            for l in 0..4 {
                let same = a[l].to_array().map(f32::to_bits) == c[l].to_array().map(f32::to_bits);
                if !may[l] {
                    assert!(same, "{name} changed the {} column at pair {k}", NAMES[l]);
                }
                changed[l] |= !same;
            }
        }
        for l in 0..4 {
            assert_eq!(
                changed[l], may[l],
                "{name}: {} column changed = {}",
                NAMES[l], changed[l]
            );
        }
    }
}

#[test]
fn glint_color_follows_trt_only_when_not_given() {
    let mut p = base();
    p.glints.color = None;
    let e0 = PreparedAfc::new(&p);
    p.trt.color = Vec3::new(0.3, 0.6, 0.9);
    let e1 = PreparedAfc::new(&p);
    // θ_h at the TRT shift, |φ| inside the glint range.
    let t = p.trt.shift.to_radians();
    let (wo, wi) = (
        Vec3::new(t.sin(), t.cos(), 0.0),
        Vec3::new(t.sin(), t.cos() * 0.8, t.cos() * 0.6),
    );
    let strand = (0..1000)
        .find(|&s| e0.eval(wo, wi, s).glint.x > 1e-4)
        .expect("a visible glint");
    let (a, b) = (e0.eval(wo, wi, strand), e1.eval(wo, wi, strand));
    assert!(
        (b.glint / a.glint - p.trt.color).abs().max_element() < 1e-5,
        "{:?}",
        b.glint / a.glint
    );
}

#[test]
fn parts_add_up_to_the_total() {
    let mut p = base();
    p.r.color = Vec3::new(3.0, 0.0, 7.5); // beyond physical on purpose
    let e = PreparedAfc::new(&p);
    for (k, (wo, wi)) in pairs(5000).into_iter().enumerate() {
        let s = e.eval(wo, wi, k as u32);
        let sum = s.r + s.tt + s.trt + s.glint;
        assert_eq!(s.total(), sum, "pair {k}");
        assert!(
            sum.is_finite() && sum.min_element() >= 0.0,
            "pair {k}: {sum:?}"
        );
    }
}
