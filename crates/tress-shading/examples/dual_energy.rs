//! Energy of the physical dual-scattering terms, ∫ P dω_i over the sphere for fixed ω_o, beside
//! the single-scattering albedo and the dual terms A_b, ā_f, ā_b: `cargo run --release -p
//! tress-shading --example dual_energy -- EUMELANIN HAIRS_IN_FRONT`.
use glam::Vec3;
use tress_shading::dual::{MultipleParams, PhysicalDual};
use tress_shading::physical::{sigma_a_from_concentration, PhysicalParams};

fn dir(t: f64, p: f64) -> Vec3 {
    Vec3::new(
        t.sin() as f32,
        (t.cos() * p.cos()) as f32,
        (t.cos() * p.sin()) as f32,
    )
}

fn main() {
    let eu: f32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.3);
    let n: f32 = std::env::args()
        .nth(2)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.0);
    let p = PhysicalParams {
        sigma_a: sigma_a_from_concentration(eu, 0.0),
        ..Default::default()
    };
    let d = PhysicalDual::new(&p, &MultipleParams::default());
    let (nt, np) = (400usize, 400usize);
    for theta_o_deg in [-60.0f64, -30.0, 0.0, 30.0, 60.0] {
        let wo = dir(theta_o_deg.to_radians(), 0.3);
        let (mut s, mut b, mut f) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
        for i in 0..nt {
            let t =
                -std::f64::consts::FRAC_PI_2 + (i as f64 + 0.5) * std::f64::consts::PI / nt as f64;
            let w = (t.cos() * std::f64::consts::PI / nt as f64 * 2.0 * std::f64::consts::PI
                / np as f64) as f32;
            for j in 0..np {
                let ph = -std::f64::consts::PI
                    + (j as f64 + 0.5) * 2.0 * std::f64::consts::PI / np as f64;
                let wi = dir(t, ph);
                let r = d.eval_expected_count(wo, wi, 0.0, n);
                s += r.single.total() * w;
                b += r.back * w;
                f += r.forward * w;
            }
        }
        let terms = d.terms(theta_o_deg.to_radians() as f32);
        println!("theta_o {theta_o_deg:>5}: single {:.4?} back {:.4?} forward {:.4?} | A_b(θo) {:.4?} a_f {:.4?} a_b {:.4?}",
            s, b, f, terms.big_a_b, terms.a_f, terms.a_b);
    }
}
