//! Criterion benchmarks of dual scattering (single thread): table build, DualAfc::new on a
//! cache hit, and evaluation per light against the single-scattering AFC evaluation.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::dual::{DualAfc, LobeTables, MultipleParams, PhysicalTables, TableCache};
use tress_shading::frame::DirAngles;
use tress_shading::hash::direction_pairs;
use tress_shading::physical::PhysicalParams;

fn bench_dual(c: &mut Criterion) {
    let p = AfcParams::default();
    let m = MultipleParams::default();
    c.bench_function("dual_table_build", |b| {
        b.iter(|| black_box(LobeTables::build(black_box(&p))))
    });
    let cache = TableCache::new();
    let _ = DualAfc::new(&p, &m, &cache);
    c.bench_function("dual_new_cache_hit", |b| {
        let mut q = p;
        let mut k = 0u32;
        b.iter(|| {
            // A different color every call, as a color map gives: still a cache hit.
            k = k.wrapping_add(1);
            q.tt.color.x = (k & 255) as f32 / 255.0;
            black_box(DualAfc::new(black_box(&q), &m, &cache))
        })
    });
    let d = direction_pairs(256, 1);
    let single = PreparedAfc::new(&p);
    c.bench_function("afc_eval_single", |b| {
        let mut i = 0usize;
        b.iter(|| {
            let (wo, wi) = d[i & 255];
            i += 1;
            black_box(single.eval(black_box(wo), black_box(wi), i as u32))
        })
    });
    let dual = DualAfc::new(&p, &m, &cache);
    for (name, n) in [
        ("dual_eval_n0", 0.0f32),
        ("dual_eval_n3", 3.0),
        ("dual_eval_n0.5", 0.5),
    ] {
        let fs: Vec<_> = d
            .iter()
            .map(|&(_, wi)| dual.forward_from_hair_count(DirAngles::of(wi).theta, n))
            .collect();
        c.bench_function(name, |b| {
            let mut i = 0usize;
            b.iter(|| {
                let (wo, wi) = d[i & 255];
                let r = dual.eval(black_box(wo), black_box(wi), i as u32, &fs[i & 255]);
                i += 1;
                black_box(r)
            })
        });
    }
    c.bench_function("dual_eval_n3_with_forward_from_hair_count", |b| {
        let mut i = 0usize;
        b.iter(|| {
            let (wo, wi) = d[i & 255];
            let fs = dual.forward_from_hair_count(DirAngles::of(wi).theta, black_box(3.0));
            let r = dual.eval(black_box(wo), black_box(wi), i as u32, &fs);
            i += 1;
            black_box(r)
        })
    });
    // The renderer's path for a constant material: per-inclination terms tabulated once.
    let tabulated = dual.clone().tabulated();
    c.bench_function("dual_tabulate", |b| {
        b.iter(|| black_box(black_box(&dual).clone().tabulated()))
    });
    for (name, d_afc) in [
        ("dual_eval_hair_count", &dual),
        ("dual_eval_hair_count_tabulated", &tabulated),
    ] {
        for (suffix, n) in [("_n3", 3.0f32), ("_n0.5", 0.5)] {
            c.bench_function(&format!("{name}{suffix}"), |b| {
                let mut i = 0usize;
                b.iter(|| {
                    let (wo, wi) = d[i & 255];
                    let r =
                        d_afc.eval_hair_count(black_box(wo), black_box(wi), i as u32, black_box(n));
                    i += 1;
                    black_box(r)
                })
            });
        }
    }
    let mut g = c.benchmark_group("physical");
    g.sample_size(10);
    let pp = PhysicalParams::default();
    g.bench_function("physical_dual_table_build", |b| {
        b.iter(|| black_box(PhysicalTables::build(black_box(&pp))))
    });
    g.finish();
}

criterion_group!(benches, bench_dual);
criterion_main!(benches);
