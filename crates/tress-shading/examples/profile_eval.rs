//! Runs one shading function many times for instruction-level profiling (callgrind, perf):
//! `cargo run --release -p tress-shading --example profile_eval -- afc|physical|dual0|dual3|dual05|terms|angles|empty [N]`
//! (environment: `FTZ=1` flushes subnormals, `TAB=1` tabulates the dual terms).

use std::hint::black_box;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::dual::{DualAfc, MultipleParams, TableCache};
use tress_shading::physical::{PhysicalHair, PhysicalParams};

fn main() {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "afc".into());
    let n: usize = args
        .next()
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let pairs = tress_shading::hash::direction_pairs(4096, 1);
    let afc = PreparedAfc::new(&AfcParams::default());
    let phys = PhysicalHair::new(&PhysicalParams::default(), 0.3);
    let cache = TableCache::new();
    let dual = DualAfc::new(&AfcParams::default(), &MultipleParams::default(), &cache);
    // TAB=1: the per-inclination table a constant material gets in the renderer.
    let dual = if std::env::var_os("TAB").is_some() {
        dual.tabulated()
    } else {
        dual
    };
    let mut acc = 0.0f32;
    if std::env::var_os("FTZ").is_some() {
        #[allow(deprecated)]
        unsafe {
            use std::arch::x86_64::*;
            _mm_setcsr(_mm_getcsr() | 0x8040);
        }
    }
    for i in 0..n {
        let (wo, wi) = pairs[i & 4095];
        let (wo, wi) = (black_box(wo), black_box(wi));
        acc += match which.as_str() {
            "angles" => {
                let a = tress_shading::frame::PairAngles::of(wo, wi);
                a.theta_h + a.abs_phi + a.projection + a.cos_half_phi
            }
            "empty" => wo.x * wi.y,
            "physical" => phys.eval(wo, wi).total().x,
            "dual0" => dual.eval_hair_count(wo, wi, i as u32, 0.0).total().x,
            "terms" => {
                dual.terms(tress_shading::frame::PairAngles::of(wo, wi).theta_i)
                    .sigma_b
                    .x
            }
            "fwd3" => dual.forward_from_hair_count(wo.x, 3.0).t_f.x,
            "fwd05" => dual.forward_from_hair_count(wo.x, 0.5).t_f.x,
            "dual3fs" => {
                let fs = dual.forward_from_hair_count(0.3, 3.0);
                dual.eval(wo, wi, i as u32, black_box(&fs)).total().x
            }
            "dual05fs" => {
                let fs = dual.forward_from_hair_count(0.3, 0.5);
                dual.eval(wo, wi, i as u32, black_box(&fs)).total().x
            }
            "dual3" => dual.eval_hair_count(wo, wi, i as u32, 3.0).total().x,
            "dual05" => dual.eval_hair_count(wo, wi, i as u32, 0.5).total().x,
            _ => afc.eval(wo, wi, i as u32).total().x,
        };
    }
    println!("{acc}");
}
