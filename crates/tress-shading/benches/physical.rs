//! Criterion benchmark of the physical model's evaluation (single thread).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tress_shading::hash::direction_pairs;
use tress_shading::physical::{PhysicalHair, PhysicalParams};

/// 256 pairs of random unit directions (a fixed LCG, so every run times the same inputs).
fn bench_physical(c: &mut Criterion) {
    let d = direction_pairs(256, 1);
    // Default brown hair (α = 2°, every lobe's M_p on its own branch) at a few offsets h.
    let hairs: Vec<PhysicalHair> = [-0.7f32, -0.2, 0.3, 0.8]
        .iter()
        .map(|&h| PhysicalHair::new(&PhysicalParams::default(), h))
        .collect();
    c.bench_function("physical_eval", |b| {
        let mut i = 0usize;
        b.iter(|| {
            let (wo, wi) = d[i & 255];
            let hair = &hairs[(i >> 8) & 3];
            i += 1;
            black_box(hair.eval(black_box(wo), black_box(wi)))
        })
    });
    c.bench_function("physical_new", |b| {
        let p = PhysicalParams::default();
        let mut h = 0.0f32;
        b.iter(|| {
            h = if h > 0.9 { -0.9 } else { h + 0.01 };
            black_box(PhysicalHair::new(black_box(&p), black_box(h)))
        })
    });
    c.bench_function("physical_sample", |b| {
        let hair = &hairs[1];
        let mut i = 0usize;
        b.iter(|| {
            let (wo, wi) = d[i & 255];
            i += 1;
            let u = [
                0.5 * (wi.x + 1.0),
                0.5 * (wi.y + 1.0),
                0.5 * (wi.z + 1.0),
                (i & 255) as f32 / 256.0,
            ];
            black_box(hair.sample(black_box(wo), u))
        })
    });
}

criterion_group!(benches, bench_physical);
criterion_main!(benches);
