//! `tress bench`: quick speed measurements with ratios, for people without criterion.
//! Each figure is the median of several timed batches measured side by side in one run.

use crate::error::CliResult;
use clap::ValueEnum;
use glam::Vec3;
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::dual::{DualAfc, MultipleParams, TableCache};
use tress_shading::physical::{PhysicalHair, PhysicalParams};

/// What `tress bench` measures.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BenchKind {
    /// Per-evaluation cost of the physical, AFC and dual scattering functions.
    Shading,
    /// The renderer's preview workload: time, 1 → 2 thread scaling, twice the strands.
    Render,
    /// The renderer's final-frame workload (1024², 100k strands × 24 segments, three lights).
    Final,
}

/// pbrt-v3's `HairBSDF::f()` on this machine (shared/reference/README.md), for the ratio target.
const PBRT_F_NS: f64 = 270.0;

/// Deterministic random unit direction pairs.
fn direction_pairs(n: usize) -> Vec<(Vec3, Vec3)> {
    let mut s = 0x2545_f491u32;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        (s >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
    };
    (0..n)
        .map(|_| {
            let a = Vec3::new(next(), next(), next()).normalize_or(Vec3::Y);
            let b = Vec3::new(next(), next(), next()).normalize_or(Vec3::Z);
            (a, b)
        })
        .collect()
}

/// Median nanoseconds per call of `f` over the direction pairs.
fn time_ns(pairs: &[(Vec3, Vec3)], mut f: impl FnMut(Vec3, Vec3, u32) -> f32) -> f64 {
    let mut batches = Vec::new();
    for _ in 0..15 {
        let start = Instant::now();
        let mut acc = 0.0f32;
        for (i, &(wo, wi)) in pairs.iter().enumerate() {
            acc += f(black_box(wo), black_box(wi), i as u32);
        }
        black_box(acc);
        batches.push(start.elapsed().as_secs_f64() * 1e9 / pairs.len() as f64);
    }
    batches.sort_by(f64::total_cmp);
    batches[batches.len() / 2]
}

/// Runs the benchmark and returns its report.
pub fn run(kind: BenchKind) -> CliResult<String> {
    match kind {
        BenchKind::Shading => Ok(shading()),
        BenchKind::Render => tress_render::bench::bench_report(5)
            .map_err(|e| crate::error::CliError::new(format!("bench render: {e}"))),
        BenchKind::Final => {
            let fail = |e: tress_render::RenderError| {
                crate::error::CliError::new(format!("bench final: {e}"))
            };
            let p = tress_render::bench::prepare(&tress_render::bench::FINAL);
            let (_, t) = tress_render::bench::run(&p, 0).map_err(fail)?;
            Ok(format!(
                "{}: {:.2} s on all cores (target 20 s)\n",
                tress_render::bench::FINAL.name,
                t.as_secs_f64()
            ))
        }
    }
}

fn shading() -> String {
    let pairs = direction_pairs(20_000);
    let afc = PreparedAfc::new(&AfcParams::default());
    let physical = PhysicalHair::new(&PhysicalParams::default(), 0.3);
    let cache = TableCache::new();
    let dual = DualAfc::new(&AfcParams::default(), &MultipleParams::default(), &cache);
    let fs = dual.forward_from_hair_count(0.2, 3.0);
    // A fractional count (from a density map) keeps both the direct and the scattered branch.
    let fs_half = dual.forward_from_hair_count(0.2, 0.5);
    // Warm up caches and frequency scaling before anything is timed.
    time_ns(&pairs, |wo, wi, s| afc.eval(wo, wi, s).total().x);
    let t_afc = time_ns(&pairs, |wo, wi, s| afc.eval(wo, wi, s).total().x);
    let t_phys = time_ns(&pairs, |wo, wi, _| physical.eval(wo, wi).total().x);
    let t_dual = time_ns(&pairs, |wo, wi, s| dual.eval(wo, wi, s, &fs).total().x);
    let t_half = time_ns(&pairs, |wo, wi, s| dual.eval(wo, wi, s, &fs_half).total().x);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "shading, single thread, {} direction pairs, median of 15 batches",
        pairs.len()
    );
    let _ = writeln!(out, "  physical eval        {t_phys:8.1} ns   (target ≤ 150 ns; pbrt f() ≈ {PBRT_F_NS} ns here)");
    let _ = writeln!(
        out,
        "  afc eval             {t_afc:8.1} ns   (target ≤ 55 ns = pbrt/5)"
    );
    let _ = writeln!(out, "  dual afc eval n=3    {t_dual:8.1} ns");
    let _ = writeln!(out, "  dual afc eval n=0.5  {t_half:8.1} ns");
    let _ = writeln!(out, "  ratio physical/afc   {:8.2}", t_phys / t_afc);
    let _ = writeln!(
        out,
        "  ratio pbrt/afc       {:8.2}   (target ≥ 5)",
        PBRT_F_NS / t_afc
    );
    let _ = writeln!(
        out,
        "  ratio dual/afc       {:8.2}   (target ≤ 2.5; n = 0.5: {:.2})",
        t_dual / t_afc,
        t_half / t_afc
    );
    out
}
