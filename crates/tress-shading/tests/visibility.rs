//! What the renderer's hair visibility means (model.md §4, as measured against a path tracer):
//! the global terms for an expected hair count are the Poisson expectations of the exact-count
//! terms; single scattering and surfaces behind hair are shadowed by the same direct fraction;
//! the physical back scattering sums the layered model's path series; the physical far field
//! is the average over the fiber.

use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};
use tress_shading::afc::AfcParams;
use tress_shading::dual::{
    direct_only, AfcMaterial, DualAfc, ForwardScatter, MultipleParams, PhysicalDual, SurfaceShadow,
    TableCache,
};
use tress_shading::hash::unit_random;
use tress_shading::material::{Material, Shader};
use tress_shading::physical::{
    average_over, sigma_a_from_concentration, PhysicalFarField, PhysicalHair, PhysicalParams,
};

fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin(),
        theta.cos() * phi.cos(),
        theta.cos() * phi.sin(),
    )
}

fn auburn() -> AfcMaterial {
    serde_json::from_str(include_str!("data/dual/auburn.json")).expect("auburn.json")
}

fn blonde_fiber() -> PhysicalParams {
    PhysicalParams {
        sigma_a: sigma_a_from_concentration(0.3, 0.0),
        ..PhysicalParams::default()
    }
}

/// Random pairs of unit directions (deterministic).
fn random_pairs(count: usize, seed: u32) -> Vec<(Vec3, Vec3)> {
    let r = |k: u32| unit_random(k, seed, 0);
    (0..count as u32)
        .map(|i| {
            let t = |j| (r(4 * i + j) - 0.5) * 0.98 * PI;
            let p = |j| (r(4 * i + j) - 0.5) * 2.0 * PI;
            (dir(t(0), p(1)), dir(t(2), p(3)))
        })
        .collect()
}

/// The Poisson expectation of the exact-count terms, summed over N directly (f64).
fn poisson_expectation(exact: impl Fn(f32) -> ForwardScatter, n: f64) -> (f64, [f64; 3], [f64; 3]) {
    let (mut through, mut weighted_var) = ([0f64; 3], [0f64; 3]);
    let mut p = (-n).exp(); // P(N = 0)
    let delta = p;
    for k in 1..400 {
        p *= n / k as f64;
        let fs = exact(k as f32);
        for c in 0..3 {
            let t = f64::from(fs.t_f[c]);
            through[c] += p * t;
            weighted_var[c] += p * t * f64::from(fs.sigma_f2[c]);
        }
    }
    let var = [0, 1, 2].map(|c| weighted_var[c] / through[c].max(1e-300));
    (delta, through, var)
}

#[test]
fn expected_counts_are_poisson_expectations_of_exact_counts() {
    let cache = TableCache::new();
    let m = auburn();
    let afc = DualAfc::new(
        &m.single,
        &m.multiple.expect("auburn has dual scattering"),
        &cache,
    );
    let phys = PhysicalDual::new(&blonde_fiber(), &MultipleParams::default());
    let mut worst = 0f64;
    for theta in [-1.2f32, -0.4, 0.0, 0.7, 1.3] {
        for n in [0.05f64, 0.4, 1.0, 2.5, 7.0, 30.0] {
            type Pair<'a> = (
                Box<dyn Fn(f32) -> ForwardScatter + 'a>,
                Box<dyn Fn(f32) -> ForwardScatter + 'a>,
            );
            let models: [Pair; 2] = [
                (
                    Box::new(|k| afc.forward_from_hair_count(theta, k)),
                    Box::new(|x| afc.forward_from_expected_count(theta, x)),
                ),
                (
                    Box::new(|k| phys.forward_from_hair_count(theta, k)),
                    Box::new(|x| phys.forward_from_expected_count(theta, x)),
                ),
            ];
            for (exact, expected) in &models {
                let (delta, through, var) = poisson_expectation(exact, n);
                let fs = expected(n as f32);
                let rel = |a: f32, b: f64| (f64::from(a) - b).abs() / b.abs().max(1e-12);
                worst = worst.max(rel(fs.delta, delta));
                for c in 0..3 {
                    if through[c] < 1e-25 {
                        continue;
                    }
                    worst = worst.max(rel(fs.t_f[c] - fs.delta, through[c]));
                    worst = worst.max(rel(fs.sigma_f2[c], var[c]));
                }
            }
        }
    }
    assert!(worst < 2e-4, "worst relative error {worst}");
}

#[test]
fn expected_counts_are_continuous_and_leave_no_hair_alone() {
    let cache = TableCache::new();
    let m = auburn();
    let d = DualAfc::new(&m.single, &m.multiple.unwrap(), &cache);
    assert_eq!(
        d.forward_from_expected_count(0.3, 0.0),
        ForwardScatter::none()
    );
    assert_eq!(
        d.forward_from_expected_count(0.3, f32::NAN),
        ForwardScatter::none()
    );
    let mut last = d.forward_from_expected_count(0.3, 1e-6);
    assert!((last.delta - 1.0).abs() < 1e-5 && (last.t_f - Vec3::ONE).abs().max_element() < 1e-5);
    for k in 1..=4000 {
        let n = k as f32 * 0.01;
        let fs = d.forward_from_expected_count(0.3, n);
        assert!(fs.delta <= last.delta, "δ grows at n = {n}");
        assert!(
            (fs.t_f - Vec3::splat(fs.delta)).min_element() >= 0.0,
            "T_f < δ at n = {n}"
        );
        assert!(
            (fs.t_f - last.t_f).abs().max_element() < 0.02,
            "T_f jumps at n = {n}"
        );
        assert!(fs.sigma_f2.min_element() >= last.sigma_f2.min_element() * 0.999);
        last = fs;
    }
    // Behind many hairs almost nothing is direct.
    assert!(last.delta < 1e-15);
}

#[test]
fn single_scattering_is_shadowed_by_the_direct_fraction() {
    let cache = TableCache::new();
    let afc = Shader::new(&Material::afc(AfcParams::default()), &cache);
    let phys = Shader::new(
        &Material::Physical {
            params: blonde_fiber(),
            multiple: None,
        },
        &cache,
    );
    for (i, (wo, wi)) in random_pairs(200, 3).into_iter().enumerate() {
        let n = 0.02 * i as f32;
        let delta = (-n).exp();
        assert!((direct_only(n).delta - delta).abs() < 1e-6 * delta.max(1e-3));
        for s in [&afc, &phys] {
            let open = s
                .eval(wo, wi, i as u32, 0.3, &ForwardScatter::none())
                .total();
            let shadowed = s.eval_expected_count(wo, wi, i as u32, 0.3, n).total();
            let want = open * delta;
            assert!(
                (shadowed - want).abs().max_element() <= 1e-5 * want.max_element().max(1e-6),
                "n = {n}: {shadowed} vs {want}"
            );
        }
    }
}

#[test]
fn surfaces_behind_hair_get_the_gaps_and_the_forward_scattered_light() {
    let cache = TableCache::new();
    let dual = Shader::for_many_points(
        &Material::Physical {
            params: blonde_fiber(),
            multiple: Some(MultipleParams::default()),
        },
        &cache,
    );
    let shadow = dual.surface_shadow();
    assert_eq!(shadow.transmittance(0.0), Vec3::ONE);
    // The mean forward attenuation of blonde hair: red passes most, blue least.
    assert!(
        shadow.a_f.x > shadow.a_f.y && shadow.a_f.y > shadow.a_f.z,
        "{:?}",
        shadow.a_f
    );
    assert!(shadow.a_f.max_element() < 1.0 && shadow.a_f.min_element() > 0.05);
    let mut last = Vec3::ONE;
    for k in 1..200 {
        let n = 0.1 * k as f32;
        let t = shadow.transmittance(n);
        let gaps = (-n).exp();
        let open = SurfaceShadow::DIRECT_ONLY.transmittance(n);
        assert!((open - Vec3::splat(gaps)).abs().max_element() < 1e-6);
        assert!(
            t.min_element() >= gaps && t.max_element() <= 1.0,
            "n = {n}: {t}"
        );
        assert!((t - last).max_element() <= 0.0, "not decreasing at n = {n}");
        last = t;
    }
}

/// Δ_b and σ_b of the physical model against the layered model's path series summed term by
/// term: one backward event with 2k forward events (weight ā_b x^k, x = ā_f²) and three with
/// 2u (weight ā_b³ C(u + 1, 2) x^u); each event adds its lobe's mean shift and variance.
#[test]
fn physical_back_scattering_sums_the_path_series() {
    let p = blonde_fiber();
    let d = PhysicalDual::new(&p, &MultipleParams::default());
    let mut worst = 0f64;
    for k in 0..=40 {
        let theta = -1.4 + 2.8 * k as f32 / 40.0;
        let t = d.terms(theta);
        for c in 0..3 {
            let (af, ab) = (f64::from(t.a_f[c]), f64::from(t.a_b[c]));
            let (alf, alb) = (f64::from(t.alpha_f[c]), f64::from(t.alpha_b[c]));
            let (bf2, bb2) = (f64::from(t.beta_f2[c]), f64::from(t.beta_b2[c]));
            let x = af * af;
            let (mut w, mut m1, mut m2) = (0f64, 0f64, 0f64);
            for j in 1..5000 {
                let jf = j as f64;
                let paths = [
                    (ab * x.powi(j), 2.0 * jf, 1.0),
                    (
                        ab.powi(3) * 0.5 * jf * (jf + 1.0) * x.powi(j),
                        2.0 * jf,
                        3.0,
                    ),
                ];
                for (weight, forward, backward) in paths {
                    let mean = forward * alf + backward * alb;
                    let var = forward * bf2 + backward * bb2;
                    w += weight;
                    m1 += weight * mean;
                    m2 += weight * (var + mean * mean);
                }
            }
            if w < 1e-12 {
                continue;
            }
            let mean = m1 / w;
            let sd = (m2 / w - mean * mean).sqrt();
            // A_b is this sum of weights (Zinke's closed form).
            let rel = |a: f32, b: f64| (f64::from(a) - b).abs() / b.abs().max(1e-4);
            worst = worst.max(rel(t.big_a_b[c], w));
            worst = worst.max((f64::from(t.delta_b[c]) - mean).abs() / 1e-3_f64.max(sd));
            worst = worst.max(rel(t.sigma_b[c], sd));
        }
    }
    assert!(worst < 1e-3, "worst relative error {worst}");
}

#[test]
fn far_field_is_the_average_over_the_fiber() {
    let p = PhysicalParams {
        beta_n: 0.25,
        ..blonde_fiber()
    };
    let far = PhysicalFarField::build(&p);
    // Reference: 256-point midpoint average of the exact model over h.
    let exact = |wo: Vec3, wi: Vec3| {
        let mut acc = Vec3::ZERO;
        for k in 0..256 {
            let h = -1.0 + (k as f32 + 0.5) / 128.0;
            acc += PhysicalHair::new(&p, h).eval(wo, wi).total();
        }
        acc / 256.0
    };
    let pairs = random_pairs(600, 11);
    let refs: Vec<Vec3> = pairs.iter().map(|&(wo, wi)| exact(wo, wi)).collect();
    let big = refs.iter().map(|v| v.max_element()).fold(0.0, f32::max);
    let (mut worst, mut sum) = (0f32, 0f32);
    for (&(wo, wi), r) in pairs.iter().zip(&refs) {
        let got = far.eval(wo, wi).total();
        assert_eq!(average_over(&p, Some(&far), wo, wi, 0.0, 1.0).total(), got);
        let err = (got - *r).abs().max_element() / r.max_element().max(0.01 * big);
        worst = worst.max(err);
        sum += err;
    }
    let mean = sum / pairs.len() as f32;
    assert!(mean < 0.01 && worst < 0.06, "mean {mean}, worst {worst}");
    // A part of the fiber is integrated, not read from the far field.
    let (wo, wi) = (dir(0.2, FRAC_PI_2), dir(-0.3, -1.0));
    let part = average_over(&p, Some(&far), wo, wi, 0.5, 0.25).total();
    let mut acc = Vec3::ZERO;
    for k in 0..256 {
        let h = 0.25 + 0.5 * (k as f32 + 0.5) / 256.0;
        acc += PhysicalHair::new(&p, h).eval(wo, wi).total();
    }
    let want = acc / 256.0;
    assert!(
        (part - want).abs().max_element() < 2e-3 * want.max_element(),
        "{part} vs {want}"
    );
}
