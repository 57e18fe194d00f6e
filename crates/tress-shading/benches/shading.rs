//! Criterion benchmarks of the shading functions (single thread).
use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use std::hint::black_box;
use tress_shading::afc::{AfcParams, PreparedAfc};

fn dirs() -> Vec<(Vec3, Vec3)> {
    let mut s = 1u32;
    let mut next = || {
        s = s.wrapping_mul(1664525).wrapping_add(1013904223);
        (s >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
    };
    (0..256)
        .map(|_| {
            let a = Vec3::new(next(), next(), next()).normalize();
            let b = Vec3::new(next(), next(), next()).normalize();
            (a, b)
        })
        .collect()
}

fn bench_afc(c: &mut Criterion) {
    let e = PreparedAfc::new(&AfcParams::default());
    let d = dirs();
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
