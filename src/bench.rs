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

/// pbrt-v3's `HairBSDF::f()`, which this bench does not run: the documented measurement of it
/// side by side with tress's evals on the 2-core AMD EPYC the targets were set on.
const PBRT_F_MEASURED: &str =
    "pbrt-v3 f() was measured side by side on a 2-core AMD EPYC at 317-373 ns, 8.3x the afc \
     eval and 3.3x the physical eval there (not measured by this run)";

/// One timed function of direction pairs and a strand index.
type Timed<'a> = Box<dyn FnMut(Vec3, Vec3, u32) -> f32 + 'a>;

/// Median nanoseconds per call of each function over the direction pairs. The batches run
/// round-robin (one batch of each function, then the next round), so a slow spell of a
/// shared machine falls on every function alike and the ratios stay meaningful.
fn time_ns<const N: usize>(pairs: &[(Vec3, Vec3)], mut fs: [Timed; N]) -> [f64; N] {
    const ROUNDS: usize = 31;
    let mut batches: [Vec<f64>; N] = std::array::from_fn(|_| Vec::with_capacity(ROUNDS));
    for round in 0..=ROUNDS {
        for (f, out) in fs.iter_mut().zip(&mut batches) {
            let start = Instant::now();
            let mut acc = 0.0f32;
            for (i, &(wo, wi)) in pairs.iter().enumerate() {
                acc += f(black_box(wo), black_box(wi), i as u32);
            }
            black_box(acc);
            // Round 0 warms caches and frequency scaling.
            if round > 0 {
                out.push(start.elapsed().as_secs_f64() * 1e9 / pairs.len() as f64);
            }
        }
    }
    batches.map(|mut b| {
        b.sort_by(f64::total_cmp);
        b[b.len() / 2]
    })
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
    let pairs = tress_shading::hash::direction_pairs(20_000, 1);
    let afc = PreparedAfc::new(&AfcParams::default());
    let physical = PhysicalHair::new(&PhysicalParams::default(), 0.3);
    let cache = TableCache::new();
    let dual = DualAfc::new(&AfcParams::default(), &MultipleParams::default(), &cache);
    // The renderer shades a constant material with its per-inclination terms tabulated; a
    // varying one is prepared per point and computes them per evaluation.
    let tabulated = dual.clone().tabulated();
    let fs = dual.forward_from_hair_count(0.2, 3.0);
    // A fractional count (from a density map) keeps both the direct and the scattered branch.
    let fs_half = dual.forward_from_hair_count(0.2, 0.5);
    let [t_afc, t_phys, t_dual, t_half, t_dual_pp, t_half_pp] = time_ns(
        &pairs,
        [
            Box::new(|wo, wi, s| afc.eval(wo, wi, s).total().x),
            Box::new(|wo, wi, _| physical.eval(wo, wi).total().x),
            Box::new(|wo, wi, s| tabulated.eval(wo, wi, s, &fs).total().x),
            Box::new(|wo, wi, s| tabulated.eval(wo, wi, s, &fs_half).total().x),
            Box::new(|wo, wi, s| dual.eval(wo, wi, s, &fs).total().x),
            Box::new(|wo, wi, s| dual.eval(wo, wi, s, &fs_half).total().x),
        ],
    );
    let mut out = String::new();
    let _ = writeln!(
        out,
        "shading, single thread, {} direction pairs, median of 31 interleaved batches",
        pairs.len()
    );
    let _ = writeln!(
        out,
        "  physical eval        {t_phys:8.1} ns   (target ≤ 150 ns)"
    );
    let _ = writeln!(
        out,
        "  afc eval             {t_afc:8.1} ns   (target ≤ 55 ns)"
    );
    let _ = writeln!(
        out,
        "  dual afc eval n=3    {t_dual:8.1} ns   (constant material: terms tabulated)"
    );
    let _ = writeln!(out, "  dual afc eval n=0.5  {t_half:8.1} ns");
    let _ = writeln!(
        out,
        "  per-point dual n=3   {t_dual_pp:8.1} ns   (varying material: terms per evaluation)"
    );
    let _ = writeln!(out, "  per-point dual n=0.5 {t_half_pp:8.1} ns");
    let _ = writeln!(out, "  ratio physical/afc   {:8.2}", t_phys / t_afc);
    let _ = writeln!(
        out,
        "  ratio dual/afc       {:8.2}   (target ≤ 2.5; n = 0.5: {:.2})",
        t_dual / t_afc,
        t_half / t_afc
    );
    let _ = writeln!(
        out,
        "  ratio per-point/afc  {:8.2}   (n = 0.5: {:.2})",
        t_dual_pp / t_afc,
        t_half_pp / t_afc
    );
    let _ = writeln!(out, "  {PBRT_F_MEASURED}");
    out
}
