//! Dual scattering of the physical model: tables against Monte Carlo, the lossless fiber,
//! and the shared assembly.

use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};
use tress_shading::dual::{table_theta, MultipleParams, PhysicalDual, PhysicalTables, TABLE_SIZE};
use tress_shading::frame::DirAngles;
use tress_shading::hash::unit_random;
use tress_shading::physical::{PhysicalHair, PhysicalParams};

fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin(),
        theta.cos() * phi.cos(),
        theta.cos() * phi.sin(),
    )
}

#[test]
fn lossless_fiber_attenuations_sum_to_one_at_every_theta() {
    for (beta_m, beta_n) in [(0.3f32, 0.3f32), (0.15, 0.6), (0.7, 0.2)] {
        let p = PhysicalParams {
            sigma_a: Vec3::ZERO,
            beta_m,
            beta_n,
            ..Default::default()
        };
        let t = PhysicalTables::build(&p);
        let (mut lo, mut hi) = (f32::MAX, 0f32);
        for (k, row) in t.rows.iter().enumerate() {
            let e: Vec3 = row.back.iter().chain(&row.forward).sum();
            lo = lo.min(e.min_element());
            hi = hi.max(e.max_element());
            assert!(
                (e - Vec3::ONE).abs().max_element() < 0.01,
                "β_m {beta_m} β_n {beta_n} θ {:.2}°: ā_f + ā_b = {e:?}",
                table_theta(k).to_degrees()
            );
        }
        eprintln!("β_m {beta_m} β_n {beta_n}: ā_f + ā_b in [{lo:.4}, {hi:.4}] over {TABLE_SIZE} θ");
    }
}

#[test]
fn physical_tables_match_monte_carlo() {
    let p = PhysicalParams::default();
    let t = PhysicalTables::build(&p);
    // Stratified in sin θ_i, φ and h: 250 × 250 × 16 = 1e6 samples.
    let (n, nh) = (250usize, 16usize);
    for deg in [-50.0f32, 0.0, 30.0] {
        let th = deg.to_radians();
        let wo = dir(th, 0.0);
        let (mut back, mut fwd) = (Vec3::ZERO, Vec3::ZERO);
        let mut k = 0u32;
        for l in 0..nh {
            for i in 0..n {
                for j in 0..n {
                    k += 1;
                    let r = |s: u32| unit_random(k, s, 0x77);
                    let u = -1.0 + 2.0 * (i as f32 + r(1)) / n as f32;
                    let phi = -PI + 2.0 * PI * (j as f32 + r(2)) / n as f32;
                    let h = -1.0 + 2.0 * (l as f32 + r(3)) / nh as f32;
                    let wi = dir(u.clamp(-1.0, 1.0).asin(), phi);
                    let s = PhysicalHair::new(&p, h).eval(wo, wi);
                    if phi.abs() < FRAC_PI_2 {
                        back += s.total();
                    } else {
                        fwd += s.total();
                    }
                }
            }
        }
        let w = 4.0 * PI / (n * n * nh) as f32;
        let (back, fwd) = (back * w, fwd * w);
        let row = t.row_at(th);
        let tb: Vec3 = row.back.iter().sum();
        let tf: Vec3 = row.forward.iter().sum();
        let eb = ((tb - back).abs() / back).max_element();
        let ef = ((tf - fwd).abs() / fwd).max_element();
        eprintln!("θ {deg}: back {tb:?} vs MC {back:?}; forward {tf:?} vs MC {fwd:?}");
        assert!(eb < 0.01 && ef < 0.01, "θ {deg}: {eb} {ef}");
    }
}

#[test]
fn physical_dual_is_finite_and_vanishes_without_hair_in_front() {
    let p = PhysicalParams::default();
    let d = PhysicalDual::new(&p, &MultipleParams::default());
    for k in 0..2000u32 {
        let r = |s: u32| unit_random(k, s, 0x99);
        let wo = dir((2.0 * r(1) - 1.0).asin(), PI * (2.0 * r(2) - 1.0));
        let wi = dir((2.0 * r(3) - 1.0).asin(), PI * (2.0 * r(4) - 1.0));
        let h = 2.0 * r(5) - 1.0;
        let th = DirAngles::of(wi).theta;
        let none = d.eval(wo, wi, h, &d.forward_from_hair_count(th, 0.0));
        assert_eq!(none.forward, Vec3::ZERO);
        assert_eq!(none.single, PhysicalHair::new(&p, h).eval(wo, wi));
        let s = d.eval(wo, wi, h, &d.forward_from_hair_count(th, 10.0 * r(6)));
        assert!(
            s.total().is_finite() && s.total().min_element() >= 0.0,
            "{s:?}"
        );
    }
}
