//! The energy integral E_c(θ) and the two normalization modes (model.md §4).

use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::dual::{DualAfc, MultipleParams, TableCache};
use tress_shading::energy::{afc_energy, normalization_scale, Normalization};
use tress_shading::frame::PairAngles;

fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin(),
        theta.cos() * phi.cos(),
        theta.cos() * phi.sin(),
    )
}

/// A colored material with every control away from its default.
fn auburn() -> AfcParams {
    let mut p = AfcParams::default();
    p.r.intensity = 0.15;
    p.r.shift = -6.0;
    p.r.width = 6.0;
    p.tt.color = Vec3::new(0.95, 0.55, 0.3);
    p.tt.intensity = 0.6;
    p.tt.shift = 3.0;
    p.tt.width = 3.0;
    p.tt.azimuthal_width = 12.0;
    p.trt.color = Vec3::new(0.85, 0.45, 0.25);
    p.trt.intensity = 0.3;
    p.trt.shift = 9.0;
    p.trt.width = 12.0;
    p.glints.color = Some(Vec3::new(0.9, 0.5, 0.3));
    p.glints.intensity = 2.0;
    p.glints.angle_min = 30.0;
    p.glints.angle_max = 42.0;
    p
}

fn wide() -> AfcParams {
    let mut p = AfcParams::default();
    p.r.width = 25.0;
    p.tt.width = 20.0;
    p.tt.azimuthal_width = 40.0;
    p.trt.width = 35.0;
    p.glints.azimuthal_width = 15.0;
    p
}

fn scaled(mut p: AfcParams, k: f32) -> AfcParams {
    p.r.intensity *= k;
    p.tt.intensity *= k;
    p.trt.intensity *= k;
    p
}

/// E(θ) by brute force: a midpoint grid over ω_i of the evaluated P (which is f'_s cos θ_i,
/// so ∫ P dω_i = ∫ f'_s cos θ_i dω_i), the glint angle cycling over 8 values of its range.
fn brute_energy(p: &AfcParams, theta: f32) -> Vec3 {
    let e = PreparedAfc::new(p);
    let (nt, np) = (720usize, 960usize);
    let wo = dir(theta, 0.0);
    let (lo, hi) = (
        p.glints.angle_min.to_radians(),
        p.glints.angle_max.to_radians(),
    );
    let mut sum = Vec3::ZERO;
    for i in 0..nt {
        let ti = -FRAC_PI_2 + PI * (i as f32 + 0.5) / nt as f32;
        let mut row = Vec3::ZERO;
        for j in 0..np {
            let phi = -PI + 2.0 * PI * (j as f32 + 0.5) / np as f32;
            let g = lo + (hi - lo) * ((j % 8) as f32 + 0.5) / 8.0;
            let a = PairAngles::of(wo, dir(ti, phi));
            row += e.eval_angles(&a, g).total();
        }
        sum += row * ti.cos();
    }
    sum * (PI / nt as f32) * (2.0 * PI / np as f32)
}

#[test]
fn energy_matches_brute_force_quadrature() {
    for (name, p) in [
        ("default", AfcParams::default()),
        ("auburn", auburn()),
        ("wide", wide()),
    ] {
        for deg in [-75.0f32, -30.0, 0.0, 45.0, 80.0] {
            let th = deg.to_radians();
            let e = afc_energy(&p, th);
            let b = brute_energy(&p, th);
            let rel = ((e - b).abs() / b.max(Vec3::splat(1e-9))).max_element();
            assert!(
                rel < 5e-3,
                "{name} θ {deg}: {e:?} vs brute force {b:?} ({rel})"
            );
        }
    }
}

#[test]
fn default_material_energy_is_between_half_and_one() {
    let p = AfcParams::default();
    let (mut lo, mut hi) = (f32::MAX, 0f32);
    for k in -80..=80 {
        let e = afc_energy(&p, (k as f32).to_radians()).max_element();
        lo = lo.min(e);
        hi = hi.max(e);
    }
    assert!(
        lo >= 0.5 && hi <= 1.0,
        "max-channel E over |θ| ≤ 80° in [{lo}, {hi}]"
    );
    let grazing = afc_energy(&p, FRAC_PI_2).max_element();
    eprintln!("default E over |θ| ≤ 80°: [{lo:.3}, {hi:.3}]; at θ = 90°: {grazing:.3}");
    // The doc comment of the default intensities quotes these numbers.
    assert!(
        (lo - 0.69).abs() < 0.01 && (hi - 0.94).abs() < 0.01,
        "{lo} {hi}"
    );
    assert!((grazing - 1.65).abs() < 0.02, "{grazing}");
}

fn materials() -> Vec<(&'static str, AfcParams)> {
    let mut dark = auburn();
    dark.r.color = Vec3::splat(0.05);
    dark.tt.color = Vec3::new(0.02, 0.01, 0.005);
    dark.trt.color = Vec3::new(0.03, 0.015, 0.01);
    vec![
        ("default", AfcParams::default()),
        ("auburn", auburn()),
        ("wide", wide()),
        ("bright x10", scaled(auburn(), 10.0)),
        ("dim x0.1", scaled(AfcParams::default(), 0.1)),
        ("dark", dark),
    ]
}

#[test]
fn unit_mode_gives_max_channel_energy_one() {
    let cache = TableCache::new();
    let m = MultipleParams {
        normalization: Normalization::Unit,
        ..Default::default()
    };
    for (name, p) in materials() {
        let d = DualAfc::new(&p, &m, &cache);
        for k in -90..=90 {
            let th = (k as f32).to_radians();
            let t = d.terms(th);
            let table = (t.a_f + t.a_b).max_element();
            assert!((table - 1.0).abs() < 1e-5, "{name} θ {k}: table E {table}");
            // The same scale applied to the independently integrated E.
            let e = (afc_energy(&p, th) * t.scale).max_element();
            assert!((e - 1.0).abs() < 0.01, "{name} θ {k}: normalized E {e}");
        }
    }
}

#[test]
fn bound_mode_never_exceeds_one_and_keeps_dark_hair_dark() {
    let cache = TableCache::new();
    let m = MultipleParams::default();
    assert_eq!(m.normalization, Normalization::Bound);
    for (name, p) in materials() {
        let d = DualAfc::new(&p, &m, &cache);
        for k in -90..=90 {
            let th = (k as f32).to_radians();
            let t = d.terms(th);
            let table = (t.a_f + t.a_b).max_element();
            assert!(table <= 1.0 + 1e-6, "{name} θ {k}: table E {table}");
            let raw = afc_energy(&p, th);
            let e = (raw * t.scale).max_element();
            assert!(e <= 1.0 + 2e-3, "{name} θ {k}: normalized E {e}");
            if raw.max_element() < 0.99 {
                // Below 1 nothing is rescaled: dark hair stays dark.
                assert_eq!(t.scale, 1.0, "{name} θ {k}");
            }
        }
    }
}

#[test]
fn normalization_preserves_hue() {
    let e = Vec3::new(3.0, 1.5, 0.75);
    for mode in [Normalization::Bound, Normalization::Unit] {
        let n = e * normalization_scale(e, mode);
        assert!((n.x - 1.0).abs() < 1e-6);
        assert!((n.y / n.x - 0.5).abs() < 1e-6 && (n.z / n.x - 0.25).abs() < 1e-6);
    }
}
