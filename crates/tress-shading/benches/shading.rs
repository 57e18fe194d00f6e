//! Criterion benchmarks of the shading functions (single thread).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::hash::direction_pairs;

fn bench_afc(c: &mut Criterion) {
    let e = PreparedAfc::new(&AfcParams::default());
    let d = direction_pairs(256, 1);
    c.bench_function("afc_eval", |b| {
        let mut i = 0usize;
        b.iter(|| {
            let (wo, wi) = d[i & 255];
            i += 1;
            black_box(e.eval(black_box(wo), black_box(wi), i as u32))
        })
    });
}

criterion_group!(benches, bench_afc);
criterion_main!(benches);
