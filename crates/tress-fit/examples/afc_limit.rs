//! Where the physical fit's remaining error lies, and how low any response of the AFC form
//! could go (docs/FIT.md, "Why black misses half").
//!
//! For the black fiber (eumelanin 8, β_m 0.25): the fit's error by the larger of |θ_i|, |θ_o|;
//! the response along the specular line; and a lower bound for every response of the AFC
//! form `k(θ_i, θ_d) · g(θ_h, |φ|)` (every lobe has it: k = cos θ_i / cos² θ_d), with g free
//! in each θ_h bin × |φ| node (least squares per cell), on the error's own 32³ rule.
//!
//! `cargo run --release -p tress-fit --example afc_limit`

use tress_fit::model::Model;
use tress_fit::quadrature;
use tress_shading::physical::{sigma_a_from_concentration, PhysicalFarField, PhysicalParams};

fn main() {
    let p = PhysicalParams {
        sigma_a: sigma_a_from_concentration(8.0, 0.0),
        beta_m: 0.25,
        beta_n: 0.3,
        ..PhysicalParams::default()
    };
    let fit = tress_fit::fit_physical(&p).unwrap();
    println!("{} {:?}", fit.error, fit.afc);
    let m = Model::from_afc(&fit.afc);
    let far = PhysicalFarField::build(&p);
    let pairs = quadrature::pairs();
    // Bins by max(|θ_i|, |θ_o|), degrees.
    let edges = [0.0, 30.0, 45.0, 60.0, 75.0, 80.0, 90.1];
    let mut norm = vec![0.0; edges.len() - 1];
    let mut err = vec![0.0; edges.len() - 1];
    let mut afcn = vec![0.0; edges.len() - 1];
    for pair in &pairs {
        let ti = (pair.wi.x as f64).asin().to_degrees().abs();
        let to = (pair.wo.x as f64).asin().to_degrees().abs();
        let t = ti.max(to);
        let b = edges
            .windows(2)
            .position(|w| t >= w[0] && t < w[1])
            .unwrap();
        let s = far.eval(pair.wo, pair.wi);
        let tot: glam::Vec3 = s.lobes.iter().copied().sum();
        let v = m.eval(&pair.angles);
        for c in 0..3 {
            let a = v[0][c] + v[1][c] + v[2][c] + v[3][c];
            let ph = tot[c] as f64;
            norm[b] += pair.weight * ph * ph;
            afcn[b] += pair.weight * a * a;
            err[b] += pair.weight * (a - ph) * (a - ph);
        }
    }
    let nt: f64 = norm.iter().sum();
    for b in 0..norm.len() {
        println!(
            "{:>5}-{:>5}: phys² {:.3}  afc² {:.3}  err² {:.3}",
            edges[b],
            edges[b + 1],
            norm[b] / nt,
            afcn[b] / nt,
            err[b] / nt
        );
    }
    // Lower bound: best k·g(θ_h, φ) with g free per (θ_h bin, φ node), per channel 0.
    for bins in [90usize, 180, 360] {
        let mut num = std::collections::HashMap::<(i64, u32), (f64, f64, f64)>::new();
        for pair in &pairs {
            let a = pair.angles;
            let key = (
                ((a.theta_h as f64 + 1.6) * bins as f64 / 3.2) as i64,
                a.abs_phi.to_bits(),
            );
            let s = far.eval(pair.wo, pair.wi);
            let tot: glam::Vec3 = s.lobes.iter().copied().sum();
            let k = a.projection as f64;
            let e = num.entry(key).or_default();
            let ph = tot.x as f64;
            e.0 += pair.weight * k * ph;
            e.1 += pair.weight * k * k;
            e.2 += pair.weight * ph * ph;
        }
        let (mut res, mut n) = (0.0, 0.0);
        for (_, (kp, kk, pp)) in num {
            n += pp;
            res += pp - if kk > 0.0 { kp * kp / kk } else { 0.0 };
        }
        println!("bound k·g(θ_h,φ), {bins} θ_h bins: {:.4}", (res / n).sqrt());
    }
    // The specular line θ_o = −θ_i at φ = 0.
    for deg in [0.0f32, 30.0, 60.0, 75.0, 80.0, 85.0, 88.0, 89.5] {
        let t = deg.to_radians();
        let wi = glam::Vec3::new(t.sin(), t.cos(), 0.0);
        let wo = glam::Vec3::new(-t.sin(), t.cos(), 0.0);
        let s = far.eval(wo, wi);
        let a = tress_shading::frame::PairAngles::of(wo, wi);
        let v = m.eval(&a);
        println!(
            "spec θ={deg}: phys {:?} afc {:.4}",
            s.lobes[0],
            v[0][0] + v[2][0] + v[3][0] + v[1][0]
        );
    }
}
