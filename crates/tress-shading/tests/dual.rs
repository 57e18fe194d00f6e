//! Dual scattering of the AFC function (model.md §4): the tables against independent Monte
//! Carlo estimates, the A_b / Δ_b / σ_b formulas against direct f64 evaluations and path
//! series, the artist controls, the coupling, the global terms and robustness.

use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};
use tress_shading::afc::{AfcParams, PreparedAfc, MIN_WIDTH_DEG};
use tress_shading::dual::{
    back_scatter_terms, AfcMaterial, DualAfc, DualSample, ForwardScatter, MultipleParams,
    TableCache,
};
use tress_shading::energy::Normalization;
use tress_shading::frame::{DirAngles, PairAngles};
use tress_shading::hash::unit_random;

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

fn blonde() -> AfcParams {
    serde_json::from_str(include_str!("data/afc/blonde.json")).expect("blonde.json")
}

/// A black-haired material: dark colors, physical-looking intensities.
fn black() -> AfcParams {
    let mut p = AfcParams::default();
    p.tt.color = Vec3::new(0.02, 0.012, 0.008);
    p.trt.color = Vec3::new(0.05, 0.035, 0.025);
    p
}

/// Uniform random numbers from the crate's hash (deterministic).
struct Rng(u32, u32);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 += 1;
        unit_random(self.0, self.1, 0x5eed)
    }
}

/// Per-lobe (R, TT, TRT, glint) backward and forward integrals `∫ P_X(ω, ω_i) dω_i` at
/// inclination θ by stratified Monte Carlo over the sphere (jittered in sin θ_i and φ), the
/// glint angle drawn per sample as a strand would.
fn monte_carlo(p: &AfcParams, theta: f32, n_side: usize) -> ([Vec3; 4], [Vec3; 4]) {
    let e = PreparedAfc::new(p);
    let wo = dir(theta, 0.0);
    let mut rng = Rng(0, theta.to_bits());
    let (mut back, mut fwd) = ([Vec3::ZERO; 4], [Vec3::ZERO; 4]);
    for i in 0..n_side {
        for j in 0..n_side {
            let u = -1.0 + 2.0 * (i as f32 + rng.next()) / n_side as f32;
            let phi = -PI + 2.0 * PI * (j as f32 + rng.next()) / n_side as f32;
            let wi = dir(u.clamp(-1.0, 1.0).asin(), phi);
            let s = e.eval(wo, wi, rng.0);
            let parts = [s.r, s.tt, s.trt, s.glint];
            let acc = if phi.abs() < FRAC_PI_2 {
                &mut back
            } else {
                &mut fwd
            };
            for k in 0..4 {
                acc[k] += parts[k];
            }
        }
    }
    let w = 4.0 * PI / (n_side * n_side) as f32;
    (back.map(|v| v * w), fwd.map(|v| v * w))
}

fn rel(a: Vec3, b: Vec3, floor: f32) -> f32 {
    ((a - b).abs() / b.abs().max(Vec3::splat(floor))).max_element()
}

#[test]
fn tables_match_monte_carlo() {
    let cache = TableCache::new();
    let m = MultipleParams::default();
    let mut worst = [0f32; 6];
    for (name, p) in [
        ("default", AfcParams::default()),
        ("blonde", blonde()),
        ("auburn", auburn().single),
        ("black", black()),
    ] {
        let d = DualAfc::new(&p, &m, &cache);
        let shift = [p.r.shift, p.tt.shift, p.trt.shift, p.trt.shift].map(f32::to_radians);
        let var = [p.r.width, p.tt.width, p.trt.width, p.trt.width]
            .map(|w| w.max(MIN_WIDTH_DEG).to_radians().powi(2));
        for deg in [-70.0f32, -25.0, 0.0, 35.0, 75.0] {
            let th = deg.to_radians();
            let t = d.terms(th);
            // 2.5e5 stratified samples.
            let (b, f) = monte_carlo(&p, th, 500);
            let sum = |v: &[Vec3; 4], w: &dyn Fn(usize) -> f32| {
                (0..4).fold(Vec3::ZERO, |acc, k| acc + v[k] * w(k))
            };
            let (ab, af) = (sum(&b, &|_| 1.0), sum(&f, &|_| 1.0));
            let alpha_b = sum(&b, &|k| shift[k]) / ab;
            let alpha_f = sum(&f, &|k| shift[k]) / af;
            let beta_b2 = sum(&b, &|k| var[k]) / ab;
            let beta_f2 = sum(&f, &|k| var[k]) / af;
            let ctx = format!("{name} θ {deg}°");
            // Shifts are compared relative to the largest lobe shift (they can cross zero).
            let s = shift.iter().fold(0f32, |m, v| m.max(v.abs()));
            let errors = [
                rel(t.a_f / t.scale, af, 0.0),
                rel(t.a_b / t.scale, ab, 0.0),
                ((t.alpha_f - alpha_f).abs() / s).max_element(),
                ((t.alpha_b - alpha_b).abs() / s).max_element(),
                rel(t.beta_f2, beta_f2, 0.0),
                rel(t.beta_b2, beta_b2, 0.0),
            ];
            for (w, e) in worst.iter_mut().zip(errors) {
                *w = w.max(e);
            }
            let names = ["ā_f", "ā_b", "ᾱ_f", "ᾱ_b", "β̄_f²", "β̄_b²"];
            for (n, e) in names.iter().zip(errors) {
                assert!(e < 0.01, "{ctx}: {n} off by {e} (table {t:?}, MC ā_f {af:?} ā_b {ab:?} ᾱ_f {alpha_f:?} ᾱ_b {alpha_b:?} β̄_f² {beta_f2:?} β̄_b² {beta_b2:?})");
            }
        }
    }
    eprintln!("worst relative errors ā_f ā_b ᾱ_f ᾱ_b β̄_f² β̄_b²: {worst:?}");
}

/// model.md's A_b, Δ_b, σ_b written out again in f64 (β̄ without a square: √β̄²).
fn formulas_f64(af: f64, ab: f64, alf: f64, alb: f64, bf2: f64, bb2: f64, d_b: f64) -> [f64; 3] {
    let one = 1.0 - af * af;
    let a = ab * af * af / one + ab.powi(3) * af * af / one.powi(3);
    let d = alb * (1.0 - 2.0 * ab * ab / (one * one))
        + alf * (2.0 * one * one + 4.0 * af * af * ab * ab) / one.powi(3);
    let s = (1.0 + d_b * af * af)
        * (ab * (2.0 * bf2 + bb2).sqrt() + ab.powi(3) * (2.0 * bf2 + 3.0 * bb2).sqrt())
        / (ab + ab.powi(3) * (2.0 * bf2.sqrt() + 3.0 * bb2.sqrt()));
    [a, d, s]
}

#[test]
fn back_scatter_terms_match_direct_evaluation() {
    let mut rng = Rng(0, 77);
    for _ in 0..2000 {
        let af = 0.95 * rng.next();
        let ab = (1.0 - af) * rng.next();
        let alf = (rng.next() - 0.5) * 0.6;
        let alb = (rng.next() - 0.5) * 0.6;
        let bf2 = (0.5 * rng.next()).powi(2) + 1e-6;
        let bb2 = (0.5 * rng.next()).powi(2) + 1e-6;
        let d_b = 1.5 * rng.next();
        let (a, d, s) = back_scatter_terms(af, ab, alf, alb, bf2, bb2, d_b);
        let w = formulas_f64(
            af.into(),
            ab.into(),
            alf.into(),
            alb.into(),
            bf2.into(),
            bb2.into(),
            d_b.into(),
        );
        let ctx = format!("ā_f {af} ā_b {ab}");
        assert!(
            (f64::from(a) - w[0]).abs() <= 1e-4 * w[0].abs() + 1e-9,
            "{ctx}: A_b {a} vs {}",
            w[0]
        );
        assert!(
            (f64::from(d) - w[1]).abs() <= 1e-4 * w[1].abs() + 1e-6,
            "{ctx}: Δ_b {d} vs {}",
            w[1]
        );
        assert!(
            (f64::from(s) - w[2]).abs() <= 1e-4 * w[2].abs() + 1e-7,
            "{ctx}: σ_b {s} vs {}",
            w[2]
        );
    }
}

#[test]
fn a_b_equals_its_path_series() {
    // A_b sums paths leaving backward: one backward event among 2i forward ones (A_1) and three
    // backward events with 2k forward ones in k(k+1)/2 arrangements (A_3).
    for (af, ab) in [
        (0.3f64, 0.6f64),
        (0.6, 0.35),
        (0.85, 0.1),
        (0.05, 0.9),
        (0.7, 0.3),
    ] {
        let x = af * af;
        let (mut a1, mut a3) = (0.0, 0.0);
        for k in 1..20000 {
            let xk = x.powi(k);
            a1 += ab * xk;
            a3 += ab.powi(3) * (k * (k + 1)) as f64 / 2.0 * xk;
        }
        let (a, _, _) = back_scatter_terms(af as f32, ab as f32, 0.0, 0.0, 0.01, 0.01, 0.7);
        let want = a1 + a3;
        assert!(
            (f64::from(a) - want).abs() < 1e-5 * want,
            "ā_f {af} ā_b {ab}: {a} vs {want}"
        );
    }
}

#[test]
fn back_scatter_limiting_cases() {
    let (bf2, bb2, d_b) = (0.02f32, 0.05f32, 0.7f32);
    // ā_b → 0: no back scattering, σ_b tends to its limit.
    let (a, _, s) = back_scatter_terms(0.6, 1e-7, 0.1, -0.1, bf2, bb2, d_b);
    assert!(a < 1e-7, "{a}");
    let limit = (1.0 + d_b * 0.36) * (2.0 * bf2 + bb2).sqrt();
    assert!((s - limit).abs() < 1e-5, "{s} vs {limit}");
    let (a0, _, s0) = back_scatter_terms(0.6, 0.0, 0.1, -0.1, bf2, bb2, d_b);
    assert_eq!(a0, 0.0);
    assert!((s0 - limit).abs() < 1e-6, "{s0}");
    // Small ā_f: A_b ≈ ā_b ā_f² (1 + ā_b²), Δ_b ≈ ᾱ_b (1 − 2ā_b²) + 2ᾱ_f, σ_b ≈ the ā_f = 0 value.
    let (af, ab) = (1e-3f32, 0.5f32);
    let (a, d, _) = back_scatter_terms(af, ab, 0.1, -0.2, bf2, bb2, d_b);
    let want = ab * af * af * (1.0 + ab * ab);
    assert!((a - want).abs() < 1e-3 * want, "{a} vs {want}");
    let dw = -0.2 * (1.0 - 2.0 * ab * ab) + 2.0 * 0.1;
    assert!((d - dw).abs() < 1e-5, "{d} vs {dw}");
    // Beyond the physical range the inputs are clamped and the result stays finite.
    for (af, ab) in [(1.0, 0.0), (1.0, 1.0), (-3.0, 5.0), (0.99999, 0.5)] {
        let (a, d, s) = back_scatter_terms(af, ab, 0.3, 0.3, bf2, bb2, d_b);
        assert!(
            a.is_finite() && d.is_finite() && s.is_finite(),
            "{af} {ab}: {a} {d} {s}"
        );
    }
}

fn random_pairs(count: usize, seed: u32) -> Vec<(Vec3, Vec3)> {
    let mut rng = Rng(0, seed);
    (0..count)
        .map(|_| {
            let a = dir(
                (rng.next() * 2.0 - 1.0).asin(),
                PI * (2.0 * rng.next() - 1.0),
            );
            let b = dir(
                (rng.next() * 2.0 - 1.0).asin(),
                PI * (2.0 * rng.next() - 1.0),
            );
            (a, b)
        })
        .collect()
}

fn same_bits(a: Vec3, b: Vec3) -> bool {
    a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
}

fn eval_all(d: &DualAfc, pairs: &[(Vec3, Vec3)], n: f32) -> Vec<DualSample> {
    pairs
        .iter()
        .enumerate()
        .map(|(k, &(wo, wi))| {
            let fs = d.forward_from_hair_count(DirAngles::of(wi).theta, n);
            d.eval(wo, wi, k as u32, &fs)
        })
        .collect()
}

#[test]
fn each_control_changes_only_its_part() {
    let cache = TableCache::new();
    let m = auburn();
    let base = m.multiple.expect("multiple");
    let pairs = random_pairs(400, 3);
    type Edit = fn(&mut MultipleParams);
    let forward: [(&str, Edit); 2] = [
        ("forward_color", |p| {
            p.forward_color = Vec3::new(0.3, 1.7, 0.9)
        }),
        ("forward_intensity", |p| p.forward_intensity = 2.5),
    ];
    let back: [(&str, Edit); 5] = [
        ("back_color", |p| p.back_color = Vec3::new(1.4, 0.2, 0.6)),
        ("back_intensity", |p| p.back_intensity = 0.3),
        ("back_shift", |p| p.back_shift_deg = -6.0),
        ("back_width (widen)", |p| p.back_width_deg = 9.0),
        ("back_width (narrow)", |p| p.back_width_deg = -9.0),
    ];
    for n in [0.0f32, 0.4, 1.0, 3.0] {
        let d0 = DualAfc::new(&m.single, &base, &cache);
        let s0 = eval_all(&d0, &pairs, n);
        for (is_forward, (name, edit)) in forward
            .iter()
            .map(|e| (true, e))
            .chain(back.iter().map(|e| (false, e)))
        {
            let mut mp = base;
            edit(&mut mp);
            let d1 = DualAfc::new(&m.single, &mp, &cache);
            let s1 = eval_all(&d1, &pairs, n);
            let mut changed = false;
            for (a, b) in s0.iter().zip(&s1) {
                assert_eq!(a.single, b.single, "{name} n {n}: single changed");
                if is_forward {
                    assert!(same_bits(a.back, b.back), "{name} n {n}: back changed");
                    changed |= a.forward != b.forward;
                } else {
                    assert!(
                        same_bits(a.forward, b.forward),
                        "{name} n {n}: forward changed"
                    );
                    changed |= a.back != b.back;
                }
            }
            // n = 0 has no forward part; every other case must react.
            assert!(
                changed || (is_forward && n == 0.0),
                "{name} n {n}: no effect"
            );
        }
    }
    assert_eq!(cache.len(), 1, "controls are not lobe shapes");
}

#[test]
fn severed_copy_equals_linked_and_severed_edits_leave_single_scattering() {
    let cache = TableCache::new();
    let m = auburn();
    let linked = m.multiple.expect("multiple");
    assert!(linked.linked);
    let severed = MultipleParams {
        linked: false,
        lobes: m.single,
        ..linked
    };
    let pairs = random_pairs(300, 5);
    for n in [0.0f32, 0.5, 2.0] {
        let a = eval_all(&DualAfc::new(&m.single, &linked, &cache), &pairs, n);
        let b = eval_all(&DualAfc::new(&m.single, &severed, &cache), &pairs, n);
        assert_eq!(a, b, "n {n}");
        // Wider multiple-scattering lobes only: single scattering is untouched.
        let mut wide = severed;
        wide.lobes.r.width *= 2.0;
        wide.lobes.trt.width *= 2.0;
        let c = eval_all(&DualAfc::new(&m.single, &wide, &cache), &pairs, n);
        assert!(a.iter().zip(&c).all(|(x, y)| x.single == y.single));
        assert!(a.iter().zip(&c).any(|(x, y)| x.back != y.back));
    }
}

#[test]
fn no_hair_in_front_means_no_global_term() {
    let cache = TableCache::new();
    let m = auburn();
    let d = DualAfc::new(&m.single, &m.multiple.expect("multiple"), &cache);
    let single = PreparedAfc::new(&m.single);
    for (k, (wo, wi)) in random_pairs(500, 9).into_iter().enumerate() {
        let th = DirAngles::of(wi).theta;
        assert_eq!(d.forward_from_hair_count(th, 0.0), ForwardScatter::none());
        assert_eq!(d.forward_accumulate(&[]), ForwardScatter::none());
        let s = d.eval(wo, wi, k as u32, &ForwardScatter::none());
        assert_eq!(s.forward, Vec3::ZERO);
        assert_eq!(
            s.single,
            single.eval(wo, wi, k as u32),
            "δ = 1 keeps f'_s as is"
        );
        assert!(s.back.min_element() >= 0.0);
    }
}

#[test]
fn hair_count_is_continuous_and_non_negative() {
    let cache = TableCache::new();
    let m = auburn();
    let d = DualAfc::new(&m.single, &m.multiple.expect("multiple"), &cache);
    for (k, (wo, wi)) in random_pairs(40, 11).into_iter().enumerate() {
        let th = DirAngles::of(wi).theta;
        let p = |n: f32| {
            d.eval(wo, wi, k as u32, &d.forward_from_hair_count(th, n))
                .total()
        };
        let values: Vec<Vec3> = (0..=4000).map(|i| p(i as f32 * 1e-3)).collect();
        let top = values
            .iter()
            .fold(0f32, |m, v| m.max(v.max_element()))
            .max(1e-30);
        for (i, w) in values.windows(2).enumerate() {
            assert!(
                w[0].min_element() >= 0.0,
                "pair {k} n {}: {:?}",
                i as f32 * 1e-3,
                w[0]
            );
            let jump = (w[1] - w[0]).abs().max_element();
            assert!(
                jump <= 0.01 * top,
                "pair {k} n {}: jump {jump} of {top}",
                i as f32 * 1e-3
            );
        }
        // Both sides of n = 1, where δ reaches 0.
        let (l, r) = (p(1.0 - 1e-5), p(1.0));
        assert!(
            (l - r).abs().max_element() <= 1e-3 * top,
            "pair {k}: {l:?} vs {r:?}"
        );
        let fs = d.forward_from_hair_count(th, 0.37);
        assert!(
            (fs.t_f - Vec3::splat(fs.delta)).min_element() >= 0.0,
            "T_f − δ ≥ 0"
        );
    }
}

#[test]
fn accumulated_hairs_equal_the_hair_count_for_equal_angles() {
    let cache = TableCache::new();
    let m = auburn();
    let d = DualAfc::new(&m.single, &m.multiple.expect("multiple"), &cache);
    for deg in [-60.0f32, 0.0, 45.0] {
        let th = deg.to_radians();
        for n in 1..6 {
            let a = d.forward_accumulate(&vec![th; n]);
            let b = d.forward_from_hair_count(th, n as f32);
            assert!(rel(a.t_f, b.t_f, 1e-30) < 1e-5, "{deg} {n}: {a:?} vs {b:?}");
            assert!(rel(a.sigma_f2, b.sigma_f2, 1e-30) < 1e-5);
            assert_eq!(a.delta, b.delta);
        }
    }
}

#[test]
fn color_changes_reuse_the_tables() {
    let cache = TableCache::new();
    let mut p = AfcParams::default();
    let m = MultipleParams::default();
    for k in 0..50 {
        p.tt.color = Vec3::new(k as f32 / 50.0, 0.5, 0.2);
        p.trt.intensity = 0.01 * k as f32;
        let _ = DualAfc::new(&p, &m, &cache);
    }
    assert_eq!(cache.len(), 1);
    p.trt.width += 1.0;
    let _ = DualAfc::new(&p, &m, &cache);
    assert_eq!(cache.len(), 2);
}

#[test]
fn no_nan_or_inf_over_random_parameters_and_directions() {
    let cache = TableCache::new();
    let mut rng = Rng(0, 1234);
    let mut cases = 0usize;
    for set in 0..1000 {
        let mut r = |lo: f32, hi: f32| lo + (hi - lo) * rng.next();
        let mut p = AfcParams::default();
        // Beyond-physical values included: large and negative colors and intensities.
        p.r.color = Vec3::new(r(-1.0, 50.0), r(0.0, 5.0), r(0.0, 1.0));
        p.r.intensity = r(-1.0, 100.0);
        p.r.shift = r(-90.0, 90.0);
        p.r.width = if set % 10 == 0 { 0.0 } else { r(0.0, 90.0) };
        p.tt.color = Vec3::new(r(0.0, 20.0), r(0.0, 1.0), r(-0.5, 1.0));
        p.tt.intensity = r(0.0, 100.0);
        p.tt.shift = r(-90.0, 90.0);
        p.tt.width = r(0.0, 60.0);
        p.tt.azimuthal_width = if set % 7 == 0 { 0.0 } else { r(0.0, 180.0) };
        p.trt.color = Vec3::splat(r(0.0, 10.0));
        p.trt.intensity = r(0.0, 50.0);
        p.trt.shift = r(-90.0, 90.0);
        p.trt.width = r(0.0, 90.0);
        p.glints.intensity = r(0.0, 50.0);
        p.glints.azimuthal_width = r(0.0, 90.0);
        p.glints.angle_min = r(-90.0, 270.0);
        p.glints.angle_max = r(-90.0, 270.0);
        p.seed = set;
        let mut m = MultipleParams {
            forward_color: Vec3::new(r(0.0, 20.0), r(0.0, 2.0), r(0.0, 1.0)),
            forward_intensity: r(0.0, 20.0),
            back_color: Vec3::new(r(0.0, 2.0), r(0.0, 20.0), r(0.0, 1.0)),
            back_intensity: r(0.0, 20.0),
            back_shift_deg: r(-45.0, 45.0),
            back_width_deg: r(-45.0, 45.0),
            d_f: r(0.0, 2.0),
            d_b: r(0.0, 2.0),
            normalization: if set % 2 == 0 {
                Normalization::Bound
            } else {
                Normalization::Unit
            },
            linked: set % 3 != 0,
            lobes: p,
        };
        m.lobes.r.width = r(0.0, 40.0);
        m.lobes.tt.intensity = r(0.0, 200.0);
        assert!(p.validate().is_ok() && m.validate().is_ok());
        let d = DualAfc::new(&p, &m, &cache);
        for k in 0..100u32 {
            let (wo, wi) = match k {
                // Exact poles and the plane of the normal.
                0 => (Vec3::X, -Vec3::X),
                1 => (Vec3::X, Vec3::X),
                2 => (Vec3::Y, -Vec3::Y),
                _ => random_pairs(1, set * 100 + k)[0],
            };
            let th = DirAngles::of(wi).theta;
            let fs = if k % 5 == 0 {
                d.forward_accumulate(&[th, r(-1.5, 1.5), r(-1.5, 1.5)])
            } else {
                d.forward_from_hair_count(th, r(0.0, 20.0))
            };
            let s = d.eval(wo, wi, k, &fs);
            let parts = [
                s.single.r,
                s.single.tt,
                s.single.trt,
                s.single.glint,
                s.back,
                s.forward,
            ];
            assert!(
                parts.iter().all(|v| v.is_finite())
                    && fs.t_f.is_finite()
                    && fs.sigma_f2.is_finite(),
                "set {set} case {k}: {s:?} {fs:?}\n{p:?}\n{m:?}"
            );
            cases += 1;
        }
    }
    assert_eq!(cases, 100_000);
}

/// ∫ (back + forward) dω_i at a fixed ω_o, with every light behind `n` hairs: the
/// multiple-scattering part's white furnace.
fn multiple_furnace(d: &DualAfc, theta_o: f32, n: f32) -> Vec3 {
    let (nt, np) = (200usize, 240usize);
    let wo = dir(theta_o, 0.0);
    let mut sum = Vec3::ZERO;
    for i in 0..nt {
        let th = -FRAC_PI_2 + PI * (i as f32 + 0.5) / nt as f32;
        let fs = d.forward_from_hair_count(th, n);
        let mut row = Vec3::ZERO;
        for j in 0..np {
            let phi = -PI + 2.0 * PI * (j as f32 + 0.5) / np as f32;
            let s = d.eval(wo, dir(th, phi), j as u32, &fs);
            row += s.back + s.forward;
        }
        sum += row * th.cos();
    }
    sum * (PI / nt as f32) * (2.0 * PI / np as f32)
}

#[test]
fn bound_normalization_keeps_ten_times_intensities_from_blooming() {
    let cache = TableCache::new();
    let m = MultipleParams::default();
    let mut worst = 0f32;
    for (name, mut p) in [("default", AfcParams::default()), ("blonde", blonde())] {
        p.r.intensity *= 10.0;
        p.tt.intensity *= 10.0;
        p.trt.intensity *= 10.0;
        let d = DualAfc::new(&p, &m, &cache);
        for deg in [-80.0f32, -40.0, 0.0, 40.0, 80.0] {
            for n in [0.0f32, 0.5, 1.0, 3.0] {
                let e = multiple_furnace(&d, deg.to_radians(), n).max_element();
                worst = worst.max(e);
                assert!(e <= 1.0, "{name} ×10, θ_o {deg}, n {n}: ∫ multiple P = {e}");
            }
        }
    }
    eprintln!("largest multiple-scattering furnace at 10× intensities: {worst:.3}");
}

#[test]
fn eval_hair_count_equals_forward_then_eval() {
    let cache = TableCache::new();
    let m = auburn();
    let per_point = DualAfc::new(&m.single, &m.multiple.expect("multiple"), &cache);
    let tabulated = per_point.clone().tabulated();
    assert!(!per_point.is_tabulated() && tabulated.is_tabulated());
    for (name, d) in [("per point", &per_point), ("tabulated", &tabulated)] {
        for (k, (wo, wi)) in random_pairs(500, 21).into_iter().enumerate() {
            // The inclination exactly as the pair's angles compute it.
            let th = PairAngles::of(wo, wi).theta_i;
            for n in [0.0f32, 0.25, 1.0, 2.0, 3.7, 12.0] {
                let fs = d.forward_from_hair_count(th, n);
                assert_eq!(
                    d.eval_hair_count(wo, wi, k as u32, n),
                    d.eval(wo, wi, k as u32, &fs),
                    "{name}: pair {k} n {n}"
                );
            }
        }
    }
}

/// The per-inclination table interpolates the final factors where the per-point path
/// interpolates the moments: both must give the same P to within the interpolation error,
/// for materials with every artist control moved and for both normalizations.
#[test]
fn tabulated_terms_agree_with_per_point_terms() {
    let cache = TableCache::new();
    let auburn = auburn();
    let mut edited = auburn.multiple.expect("multiple");
    edited.forward_color = Vec3::new(0.4, 1.3, 0.8);
    edited.back_intensity = 1.7;
    edited.back_shift_deg = -5.0;
    edited.back_width_deg = -4.0;
    edited.normalization = Normalization::Unit;
    let mut widened = auburn.multiple.expect("multiple");
    widened.back_width_deg = 8.0;
    let cases = [
        ("auburn", auburn.single, auburn.multiple.expect("multiple")),
        ("auburn edited", auburn.single, edited),
        ("auburn widened", auburn.single, widened),
        ("blonde", blonde(), MultipleParams::default()),
        ("black", black(), MultipleParams::default()),
    ];
    let pairs = random_pairs(4000, 23);
    for (name, single, mp) in cases {
        let per_point = DualAfc::new(&single, &mp, &cache);
        let tab = per_point.clone().tabulated();
        let (mut worst, mut scale) = (0.0f32, 0.0f32);
        for n in [0.0f32, 0.5, 1.0, 3.0, 8.0] {
            for (k, &(wo, wi)) in pairs.iter().enumerate() {
                let a = per_point.eval_hair_count(wo, wi, k as u32, n);
                let b = tab.eval_hair_count(wo, wi, k as u32, n);
                // The single-scattering part does not touch the table: equal bits.
                assert_eq!(a.single, b.single, "{name}: pair {k} n {n}");
                for (x, y) in [(a.back, b.back), (a.forward, b.forward)] {
                    worst = worst.max((x - y).abs().max_element());
                    scale = scale.max(x.max_element());
                }
            }
        }
        assert!(scale > 0.0, "{name}: no multiple scattering to compare");
        // Differences relative to the largest value of the part (the peaks are where
        // interpolating a product differs most from the product of interpolations).
        assert!(
            worst <= 2e-3 * scale,
            "{name}: tabulated vs per point differ by {worst:e} (largest value {scale:e})"
        );
        eprintln!(
            "{name}: tabulated vs per point {:.2e} of the peak",
            worst / scale
        );
    }
}
