//! The physical model against pbrt-v3's own numbers and pbrt's own tests (furnace, sampling),
//! plus the color helpers, the parameter file and the edges where pbrt aborts.

use glam::Vec3;
use std::f32::consts::PI;
use std::hint::black_box;
use tress_shading::physical::{
    sigma_a_from_concentration, sigma_a_from_reflectance, PhysicalHair, PhysicalParams,
};

const CASES: &str = include_str!("data/pbrt_hair_cases.csv");
const CASES_CONE: &str = include_str!("data/pbrt_hair_cases_cone.csv");
const MELANIN: &str = include_str!("data/melanin.csv");

/// One parsed CSV: header names and rows of raw fields.
struct Csv<'a> {
    header: Vec<&'a str>,
    rows: Vec<Vec<&'a str>>,
}

impl<'a> Csv<'a> {
    fn parse(text: &'a str) -> Self {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines.next().unwrap().split(',').collect();
        let rows = lines.map(split_csv_line).collect();
        Csv { header, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// Splits on commas outside double quotes (melanin.csv has none, the sets file does).
fn split_csv_line(line: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut quoted = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => {
                out.push(&line[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&line[start..]);
    out
}

fn f32_at(csv: &Csv, row: &[&str], name: &str) -> f32 {
    row[csv.col(name)].parse::<f32>().unwrap()
}

fn vec_at(csv: &Csv, row: &[&str], prefix: &str) -> Vec3 {
    Vec3::new(
        f32_at(csv, row, &format!("{prefix}_x")),
        f32_at(csv, row, &format!("{prefix}_y")),
        f32_at(csv, row, &format!("{prefix}_z")),
    )
}

fn rgb_at(csv: &Csv, row: &[&str], prefix: &str) -> Vec3 {
    Vec3::new(
        f32_at(csv, row, &format!("{prefix}_r")),
        f32_at(csv, row, &format!("{prefix}_g")),
        f32_at(csv, row, &format!("{prefix}_b")),
    )
}

/// Max relative error of P against pbrt's `p` over one reference file, the denominator floored
/// at 1e-6 of the largest reference value of the row's parameter set.
fn max_rel_error(text: &str) -> (f64, usize, usize) {
    let csv = Csv::parse(text);
    let set_col = csv.col("set");
    let mut set_max = std::collections::BTreeMap::<&str, f64>::new();
    for row in &csv.rows {
        let p = rgb_at(&csv, row, "p");
        let m = set_max.entry(row[set_col]).or_insert(0.0);
        *m = m.max(p.max_element() as f64);
    }
    let mut worst = (0.0f64, 0usize);
    for (i, row) in csv.rows.iter().enumerate() {
        let params = PhysicalParams {
            sigma_a: rgb_at(&csv, row, "sigma_a"),
            eta: f32_at(&csv, row, "eta"),
            beta_m: f32_at(&csv, row, "beta_m"),
            beta_n: f32_at(&csv, row, "beta_n"),
            alpha_deg: f32_at(&csv, row, "alpha_deg"),
        };
        let hair = PhysicalHair::new(&params, f32_at(&csv, row, "h"));
        let wo = vec_at(&csv, row, "wo");
        let wi = vec_at(&csv, row, "wi");
        let got = hair.eval(wo, wi).total();
        let want = rgb_at(&csv, row, "p");
        let floor = 1e-6 * set_max[row[set_col]];
        for c in 0..3 {
            let (g, w) = (got[c] as f64, want[c] as f64);
            let rel = (g - w).abs() / w.abs().max(floor);
            assert!(rel.is_finite(), "row {i}: got {g}, want {w}");
            if rel > worst.0 {
                worst = (rel, i);
            }
        }
    }
    (worst.0, worst.1, csv.rows.len())
}

#[test]
fn matches_pbrt_random_cases() {
    let (err, row, n) = max_rel_error(CASES);
    println!("pbrt_hair_cases.csv: {n} rows, max relative error {err:.3e} (row {row})");
    assert_eq!(n, 750);
    assert!(err < 1e-3, "max relative error {err} at row {row}");
}

#[test]
fn matches_pbrt_specular_cone_cases() {
    let (err, row, n) = max_rel_error(CASES_CONE);
    println!("pbrt_hair_cases_cone.csv: {n} rows, max relative error {err:.3e} (row {row})");
    assert_eq!(n, 150);
    assert!(err < 1e-3, "max relative error {err} at row {row}");
}

#[test]
fn lobes_add_up_and_residual_is_azimuth_free() {
    let hair = PhysicalHair::new(&PhysicalParams::default(), 0.3);
    let wo = dir(0.4, 0.3);
    let a = hair.eval(wo, dir(-0.3, 1.0));
    let b = hair.eval(wo, dir(-0.3, 2.5));
    let sum = a.lobes[0] + a.lobes[1] + a.lobes[2] + a.lobes[3];
    assert_eq!(a.total(), sum);
    // The residual has no azimuthal dependence; the other lobes do.
    assert!((a.lobes[3] - b.lobes[3]).abs().max_element() <= 1e-6 * a.lobes[3].max_element());
    assert!((a.lobes[0] - b.lobes[0]).abs().max_element() > 1e-3 * a.lobes[0].max_element());
    for l in a.lobes {
        assert!(l.min_element() > 0.0);
    }
}

/// Unit direction at inclination θ (from the normal plane) and azimuth φ, fiber frame.
fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin(),
        theta.cos() * phi.cos(),
        theta.cos() * phi.sin(),
    )
}

/// ∫_{S²} P(ω_o, ω_i) dω_i by the midpoint rule in θ_i (weight cos θ_i) and the periodic
/// trapezoid in φ_i, in f64 accumulation.
fn furnace_quadrature(hair: &PhysicalHair, wo: Vec3, n_theta: usize, n_phi: usize) -> Vec3 {
    let d_theta = PI as f64 / n_theta as f64;
    let d_phi = 2.0 * PI as f64 / n_phi as f64;
    let mut sum = glam::DVec3::ZERO;
    for i in 0..n_theta {
        let theta = -0.5 * PI as f64 + (i as f64 + 0.5) * d_theta;
        let (st, ct) = theta.sin_cos();
        let mut ring = glam::DVec3::ZERO;
        for j in 0..n_phi {
            let phi = j as f64 * d_phi;
            let wi = Vec3::new(st as f32, (ct * phi.cos()) as f32, (ct * phi.sin()) as f32);
            ring += hair.eval(wo, wi).total().as_dvec3();
        }
        sum += ring * ct;
    }
    (sum * d_theta * d_phi).as_vec3()
}

/// pbrt's white furnace over β_m, β_n ∈ {0.1, …, 0.9}, σ_a = 0, α = 0, by quadrature.
fn white_furnace(beta_m: f32) -> (f32, f32) {
    let betas = [0.1f32, 0.3, 0.5, 0.7, 0.9];
    let (mut lo, mut hi) = (f32::MAX, f32::MIN);
    // Finer θ grid for the narrow lobes (v_1 of β_m = 0.1 has σ ≈ 2.3°).
    let n_theta = if beta_m < 0.2 { 720 } else { 240 };
    for &beta_n in &betas {
        let p = PhysicalParams {
            sigma_a: Vec3::ZERO,
            eta: 1.55,
            beta_m,
            beta_n,
            alpha_deg: 0.0,
        };
        let mut line = format!("β_m {beta_m} β_n {beta_n}:");
        for &h in &[0.0f32, 0.6] {
            let hair = PhysicalHair::new(&p, h);
            for &theta_o_deg in &[0.0f32, 30.0, 60.0] {
                let wo = dir(theta_o_deg.to_radians(), 0.4);
                let e = furnace_quadrature(&hair, wo, n_theta, 256);
                // Lossless: every channel identical.
                assert!((e.x - e.y).abs() < 1e-6 && (e.x - e.z).abs() < 1e-6);
                line += &format!(" {:.4}", e.x);
                lo = lo.min(e.x);
                hi = hi.max(e.x);
            }
        }
        println!("{line}   (h 0 then 0.6; θ_o 0°, 30°, 60°)");
    }
    (lo, hi)
}

#[test]
fn white_furnace_quadrature_beta_m_01_03() {
    for bm in [0.1f32, 0.3] {
        let (lo, hi) = white_furnace(bm);
        println!("β_m {bm}: furnace range [{lo:.4}, {hi:.4}]");
        assert!(lo >= 0.99 && hi <= 1.01, "β_m {bm}: [{lo}, {hi}]");
    }
}

#[test]
fn white_furnace_quadrature_beta_m_05_07_09() {
    for bm in [0.5f32, 0.7, 0.9] {
        let (lo, hi) = white_furnace(bm);
        println!("β_m {bm}: furnace range [{lo:.4}, {hi:.4}]");
        assert!(lo >= 0.99 && hi <= 1.01, "β_m {bm}: [{lo}, {hi}]");
    }
}

/// A small deterministic generator of uniform numbers in [0, 1) (PCG-style LCG, top 24 bits).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }

    fn u4(&mut self) -> [f32; 4] {
        [self.next(), self.next(), self.next(), self.next()]
    }

    fn sphere(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.next();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * PI * self.next();
        Vec3::new(z, r * phi.cos(), r * phi.sin())
    }
}

fn lossless(beta_m: f32, beta_n: f32) -> PhysicalParams {
    PhysicalParams {
        sigma_a: Vec3::ZERO,
        beta_m,
        beta_n,
        ..PhysicalParams::default()
    }
}

#[test]
fn sampled_weights_are_one_for_lossless_fibers() {
    // pbrt's WhiteFurnaceSampled / SamplingWeights: with σ_a = 0, P/pdf = 1 sample by sample,
    // and the sampled furnace estimate is 1.
    let mut rng = Rng(7);
    let (mut wmin, mut wmax) = (f32::MAX, f32::MIN);
    for k in 0..300 {
        let bm = (0.1 + 0.8 * rng.next()).clamp(0.1, 0.9);
        let bn = (0.1 + 0.8 * rng.next()).clamp(0.1, 0.9);
        let hair = PhysicalHair::new(&lossless(bm, bn), -1.0 + 2.0 * rng.next());
        let wo = rng.sphere();
        let mut sum = 0.0f64;
        let n = 200;
        for _ in 0..n {
            let s = hair
                .sample(wo, rng.u4())
                .expect("a lossless fiber always samples");
            assert!((s.wi.length() - 1.0).abs() < 1e-4);
            let w = s.p.x / s.pdf;
            // Only the first channel: all are equal for σ_a = 0.
            assert_eq!(s.p.x, s.p.y);
            wmin = wmin.min(w);
            wmax = wmax.max(w);
            assert!(
                w > 0.999 && w < 1.001,
                "set {k}: weight {w} (pdf {})",
                s.pdf
            );
            sum += w as f64;
        }
        let furnace = sum / n as f64;
        assert!((0.99..=1.01).contains(&furnace), "set {k}: {furnace}");
    }
    println!("sample weights P/pdf for σ_a = 0: [{wmin:.6}, {wmax:.6}]");
}

#[test]
fn sampled_furnace_matches_quadrature_with_absorption() {
    // The sampled estimate of ∫P dω_i is unbiased (pdf is the sampler's true density): compare
    // it with quadrature for an absorbing fiber, where P/pdf is no longer constant.
    let p = PhysicalParams {
        sigma_a: Vec3::new(0.2, 0.5, 1.2),
        ..PhysicalParams::default()
    };
    let hair = PhysicalHair::new(&p, 0.35);
    let wo = dir(0.5, 1.0);
    let quad = furnace_quadrature(&hair, wo, 240, 256);
    let mut rng = Rng(99);
    let n = 200_000;
    let mut sum = glam::DVec3::ZERO;
    for _ in 0..n {
        if let Some(s) = hair.sample(wo, rng.u4()) {
            sum += (s.p / s.pdf).as_dvec3();
        }
    }
    let mc = (sum / n as f64).as_vec3();
    println!("absorbing fiber: quadrature {quad:?}, sampled {mc:?}");
    for c in 0..3 {
        assert!(
            (mc[c] / quad[c] - 1.0).abs() < 0.01,
            "channel {c}: {mc} vs {quad}"
        );
    }
}

#[test]
fn sampled_furnace_of_lossless_fiber_is_one() {
    // pbrt's sampled white furnace: random β, h and ω_o, average P/pdf over samples.
    let mut rng = Rng(3);
    for _ in 0..20 {
        let hair = PhysicalHair::new(
            &lossless(0.1 + 0.8 * rng.next(), 0.1 + 0.8 * rng.next()),
            -1.0 + 2.0 * rng.next(),
        );
        let wo = rng.sphere();
        let n = 5000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let s = hair.sample(wo, rng.u4()).unwrap();
            sum += (s.p.x / s.pdf) as f64;
        }
        let e = sum / n as f64;
        assert!((0.99..=1.01).contains(&e), "sampled furnace {e}");
    }
}

#[test]
fn pdf_agrees_with_sample_and_integrates_to_one() {
    let p = PhysicalParams::default();
    let hair = PhysicalHair::new(&p, -0.4);
    let wo = dir(-0.7, 0.2);
    let mut rng = Rng(11);
    for _ in 0..200 {
        let s = hair.sample(wo, rng.u4()).unwrap();
        let pdf = hair.pdf(wo, s.wi);
        assert!((pdf / s.pdf - 1.0).abs() < 1e-5, "{pdf} vs {}", s.pdf);
        let pv = hair.eval(wo, s.wi).total();
        assert!((pv - s.p).abs().max_element() <= 1e-6 * pv.max_element());
    }
    // ∫ pdf dω = 1 (quadrature).
    let n_theta = 240;
    let n_phi = 256;
    let mut sum = 0.0f64;
    for i in 0..n_theta {
        let th = -0.5 * PI as f64 + (i as f64 + 0.5) * PI as f64 / n_theta as f64;
        for j in 0..n_phi {
            let ph = j as f64 * 2.0 * PI as f64 / n_phi as f64;
            let wi = dir(th as f32, ph as f32);
            sum += hair.pdf(wo, wi) as f64 * th.cos();
        }
    }
    let total = sum * (PI as f64 / n_theta as f64) * (2.0 * PI as f64 / n_phi as f64);
    println!("∫ pdf dω = {total:.5}");
    assert!((total - 1.0).abs() < 0.01, "{total}");
}

#[test]
fn importance_sampling_agrees_with_uniform_sampling() {
    // pbrt's SamplingConsistency: the integral of P against a smooth incident radiance, by
    // importance sampling and by uniform sphere sampling, agrees within 5%.
    let mut rng = Rng(2024);
    let mut worst = 0.0f64;
    let li = |w: Vec3| Vec3::new(1.0 + w.x, 0.5 + 0.5 * (3.0 * w.y).sin(), 1.0 + w.z * w.z);
    for k in 0..10 {
        let p = PhysicalParams {
            sigma_a: Vec3::splat(0.25),
            beta_m: 0.2 + 0.6 * rng.next(),
            beta_n: 0.2 + 0.6 * rng.next(),
            ..PhysicalParams::default()
        };
        let hair = PhysicalHair::new(&p, -1.0 + 2.0 * rng.next());
        let wo = rng.sphere();
        let n = 40_000;
        let mut is = glam::DVec3::ZERO;
        for _ in 0..n {
            if let Some(s) = hair.sample(wo, rng.u4()) {
                is += (s.p * li(s.wi) / s.pdf).as_dvec3();
            }
        }
        // Uniform over the sphere, jittered on a 200 × 200 grid in (w.x, φ) (equal areas).
        let side = 200;
        let mut uni = glam::DVec3::ZERO;
        for a in 0..side {
            for b in 0..side {
                let x = -1.0 + 2.0 * (a as f32 + rng.next()) / side as f32;
                let phi = 2.0 * PI * (b as f32 + rng.next()) / side as f32;
                let r = (1.0 - x * x).max(0.0).sqrt();
                let wi = Vec3::new(x, r * phi.cos(), r * phi.sin());
                uni += (hair.eval(wo, wi).total() * li(wi) * (4.0 * PI)).as_dvec3();
            }
        }
        let uni = uni / (side * side) as f64;
        let is = is / n as f64;
        for c in 0..3 {
            let r = is[c] / uni[c];
            worst = worst.max((r - 1.0).abs());
            assert!(
                (r - 1.0).abs() < 0.05,
                "set {k} channel {c}: IS {is} uniform {uni}"
            );
        }
        if k == 0 {
            println!("IS {is:?} uniform {uni:?}");
        }
    }
    println!("importance vs uniform: largest relative difference {worst:.4}");
}

#[test]
fn melanin_helpers_match_pbrt() {
    let csv = Csv::parse(MELANIN);
    let f = csv.col("function");
    let mut n = 0;
    for row in &csv.rows {
        let want = rgb_at(&csv, row, "sigma_a");
        let got = match row[f] {
            "SigmaAFromConcentration" => sigma_a_from_concentration(
                f32_at(&csv, row, "eumelanin"),
                f32_at(&csv, row, "pheomelanin"),
            ),
            "SigmaAFromReflectance" => {
                sigma_a_from_reflectance(rgb_at(&csv, row, "color"), f32_at(&csv, row, "beta_n"))
            }
            other => panic!("unknown function {other}"),
        };
        for c in 0..3 {
            let tol = 2e-6 * want[c].abs().max(1e-3);
            assert!(
                (got[c] - want[c]).abs() <= tol,
                "{}: channel {c}: got {}, want {}",
                row[f],
                got[c],
                want[c]
            );
        }
        n += 1;
    }
    assert_eq!(n, 27);
}

fn all_finite(s: &tress_shading::physical::PhysicalSample) -> bool {
    s.lobes
        .iter()
        .all(|l| l.is_finite() && l.min_element() >= 0.0)
}

#[test]
fn edges_where_pbrt_aborts_are_finite() {
    let along = [Vec3::X, -Vec3::X];
    let ordinary = [dir(0.3, 0.5), dir(-0.9, 2.0), dir(0.0, 3.1)];
    let mut cases = vec![];
    for &bm in &[0.0f32, 0.01, 1.0] {
        for &bn in &[0.0f32, 0.01, 1.0] {
            for &sa in &[0.0f32, 1.3] {
                for &h in &[-1.0f32, 0.0, 1.0] {
                    let p = PhysicalParams {
                        sigma_a: Vec3::splat(sa),
                        beta_m: bm,
                        beta_n: bn,
                        ..PhysicalParams::default()
                    };
                    cases.push((p, h));
                }
            }
        }
    }
    let wi_z0 = [Vec3::new(0.6, 0.8, 0.0), Vec3::new(0.0, -1.0, 0.0)];
    let mut rng = Rng(5);
    for (p, h) in &cases {
        let hair = PhysicalHair::new(p, *h);
        let mut dirs: Vec<Vec3> = along.to_vec();
        dirs.extend(ordinary);
        dirs.extend(wi_z0);
        for &wo in &dirs {
            for &wi in &dirs {
                let s = hair.eval(wo, wi);
                assert!(all_finite(&s), "{p:?} h {h}: wo {wo} wi {wi}: {s:?}");
                let pdf = hair.pdf(wo, wi);
                assert!(pdf.is_finite() && pdf >= 0.0, "{p:?} h {h}: pdf {pdf}");
            }
            for _ in 0..20 {
                if let Some(s) = hair.sample(wo, rng.u4()) {
                    assert!(s.wi.is_finite() && s.p.is_finite() && s.pdf > 0.0);
                }
            }
            // Extreme sample inputs.
            for u in [[0.0; 4], [0.999_999_9; 4], [1.0; 4]] {
                if let Some(s) = hair.sample(wo, u) {
                    assert!(s.wi.is_finite() && s.p.is_finite() && s.pdf.is_finite());
                }
            }
        }
    }
}

#[test]
fn random_extreme_inputs_are_finite() {
    // Parameters across and beyond their usual ranges, directions slightly off unit length.
    let mut rng = Rng(77);
    for _ in 0..2000 {
        let p = PhysicalParams {
            sigma_a: Vec3::new(1e4 * rng.next().powi(4), rng.next(), 50.0 * rng.next()),
            eta: 1.0001 + 4.0 * rng.next(),
            beta_m: rng.next(),
            beta_n: rng.next(),
            alpha_deg: -90.0 + 180.0 * rng.next(),
        };
        assert_eq!(p.validate(), Ok(()));
        let hair = PhysicalHair::new(&p, -1.0 + 2.0 * rng.next());
        let wo = rng.sphere() * (1.0 + 2e-6 * (rng.next() - 0.5));
        let wi = rng.sphere() * (1.0 + 2e-6 * (rng.next() - 0.5));
        let s = hair.eval(wo, wi);
        assert!(all_finite(&s), "{p:?}: {wo} {wi}: {s:?}");
        let pdf = hair.pdf(wo, wi);
        assert!(pdf.is_finite() && pdf >= 0.0, "{p:?}: pdf {pdf}");
        if let Some(x) = hair.sample(wo, rng.u4()) {
            assert!(
                x.wi.is_finite() && x.p.is_finite() && x.pdf > 0.0,
                "{p:?}: {x:?}"
            );
        }
    }
}

#[test]
fn zero_wi_z_is_the_continuous_value() {
    // pbrt's f divides by |ω_i.z| except at 0; P = f·|ω_i.z| is continuous through ω_i.z = 0.
    let hair = PhysicalHair::new(&PhysicalParams::default(), 0.2);
    let wo = dir(0.2, 0.7);
    let at = hair.eval(wo, Vec3::new(0.6, 0.8, 0.0)).total();
    let near = hair.eval(wo, Vec3::new(0.6, 0.8, 1e-4).normalize()).total();
    assert!(at.min_element() > 0.0);
    assert!(
        ((at - near) / at).abs().max_element() < 1e-3,
        "{at} vs {near}"
    );
}

#[test]
fn lossless_fiber_at_the_rim_is_finite_and_continuous() {
    // σ_a = 0 with h = ±1: pbrt's residual is 0/0; here Fresnel reflects everything (A_0 = 1)
    // and the energy is the limit of the neighbouring offsets.
    for h in [-1.0f32, 1.0] {
        let wo = dir(0.2, 0.0);
        let rim = furnace_quadrature(&PhysicalHair::new(&lossless(0.3, 0.3), h), wo, 240, 256);
        let near = furnace_quadrature(
            &PhysicalHair::new(&lossless(0.3, 0.3), h * 0.999_999),
            wo,
            240,
            256,
        );
        println!("h {h}: furnace {} (h·0.999999: {})", rim.x, near.x);
        assert!(
            rim.is_finite() && (rim.x - near.x).abs() < 1e-3,
            "{rim} vs {near}"
        );
        // Only R is left, and pbrt's truncated I0 makes M_0 integrate to a little under 1.
        assert!(rim.x > 0.98 && rim.x < 1.0, "{rim}");
    }
}

#[test]
fn parameter_file_forms() {
    let p: PhysicalParams = serde_json::from_str(r#"{"sigma_a": [0.1, 0.2, 0.3]}"#).unwrap();
    assert_eq!(p.sigma_a, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(
        (p.eta, p.beta_m, p.beta_n, p.alpha_deg),
        (1.55, 0.3, 0.3, 2.0)
    );

    let p: PhysicalParams = serde_json::from_str(
        r#"{"melanin": {"eumelanin": 1.3}, "eta": 1.6, "beta_m": 0.2, "beta_n": 0.4, "alpha": 3}"#,
    )
    .unwrap();
    assert_eq!(
        p.sigma_a,
        sigma_a_from_concentration(black_box(1.3), black_box(0.0))
    );
    assert_eq!(
        (p.eta, p.beta_m, p.beta_n, p.alpha_deg),
        (1.6, 0.2, 0.4, 3.0)
    );

    // color → σ_a uses the file's β_n, wherever it appears.
    let p: PhysicalParams =
        serde_json::from_str(r#"{"color": [0.3, 0.2, 0.1], "beta_n": 0.6}"#).unwrap();
    // black_box: with constant arguments the optimizer may fold the libm calls at compile
    // time, rounding differently from the same calls at run time.
    assert_eq!(
        p.sigma_a,
        sigma_a_from_reflectance(black_box(Vec3::new(0.3, 0.2, 0.1)), black_box(0.6))
    );

    // Round trip through the serialized form.
    let text = serde_json::to_string(&p).unwrap();
    let back: PhysicalParams = serde_json::from_str(&text).unwrap();
    assert_eq!(back, p);
    assert_eq!(PhysicalParams::default().validate(), Ok(()));
}

#[test]
fn parameter_file_errors_are_located_and_named() {
    let cases: &[(&str, &str)] = &[
        (r#"{"eta": 1.55}"#, "exactly one of"),
        (
            r#"{"sigma_a": [0.1, 0.2, 0.3],
                "color": [0.5, 0.5, 0.5]}"#,
            "both `sigma_a` and `color`",
        ),
        (
            r#"{"sigma_a": [0.1, 0.2, 0.3], "beta_mm": 0.2}"#,
            "unknown field `beta_mm`",
        ),
        (
            r#"{"melanin": {"eumelanin": 1, "pheo": 1}}"#,
            "unknown field `pheo`",
        ),
        (r#"{"sigma_a": [0.1, -0.2, 0.3]}"#, "sigma_a.g"),
        (r#"{"sigma_a": [0.1, 0.2]}"#, "invalid length"),
        (r#"{"color": [0.5, 0.0, 0.5]}"#, "color.g"),
        (r#"{"color": [0.5, 1.5, 0.5]}"#, "color.g"),
        (r#"{"sigma_a": [0, 0, 0], "eta": 0.9}"#, "eta"),
        (r#"{"sigma_a": [0, 0, 0], "beta_m": 1.5}"#, "beta_m"),
        (r#"{"sigma_a": [0, 0, 0], "beta_n": -0.1}"#, "beta_n"),
        (
            r#"{"sigma_a": [0, 0, 0], "eta": 1.5, "eta": 1.6}"#,
            "duplicate field `eta`",
        ),
        (r#"{"melanin": {"eumelanin": -1}}"#, "melanin.eumelanin"),
    ];
    for (text, needle) in cases {
        let e = serde_json::from_str::<PhysicalParams>(text).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains(needle),
            "{text}: message {msg:?} lacks {needle:?}"
        );
        assert!(
            e.line() >= 1 && e.column() >= 1,
            "{text}: not located: {msg}"
        );
    }
    // The conflicting key on line 2 is reported on line 2.
    let e = serde_json::from_str::<PhysicalParams>(cases[1].0).unwrap_err();
    assert_eq!(e.line(), 2);
}

#[test]
fn validate_names_fields() {
    let mut p = PhysicalParams::default();
    p.sigma_a.z = f32::NAN;
    assert_eq!(p.validate().unwrap_err().field, "sigma_a.b");
    let p = PhysicalParams {
        alpha_deg: f32::INFINITY,
        ..PhysicalParams::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "alpha");
    let p = PhysicalParams {
        eta: 1.0,
        ..PhysicalParams::default()
    };
    assert_eq!(p.validate().unwrap_err().field, "eta");
}

#[test]
fn beta_clamp_at_zero_equals_beta_min() {
    let sharp = PhysicalParams {
        beta_m: 0.0,
        beta_n: 0.0,
        ..PhysicalParams::default()
    };
    let clamped = PhysicalParams {
        beta_m: 0.01,
        beta_n: 0.01,
        ..PhysicalParams::default()
    };
    let wo = dir(0.3, 0.1);
    let wi = dir(-0.3, 2.0);
    let a = PhysicalHair::new(&sharp, 0.1).eval(wo, wi);
    let b = PhysicalHair::new(&clamped, 0.1).eval(wo, wi);
    assert_eq!(a, b);
    assert!(all_finite(&a));
}
