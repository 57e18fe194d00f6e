//! Render benchmarks: the editor preview target (256², 10k strands × 16 segments, one light,
//! dual scattering; target ≤ 150 ms on 2 cores), its 1 → 2 thread scaling, and twice the
//! strands. The final-frame target (1024², 100k × 24, 3 lights) is measured with
//! `examples/final_frame.rs` under `/usr/bin/time -v` (too slow for criterion's loop).

use criterion::{criterion_group, criterion_main, Criterion};
use tress_render::bench::{prepare, run, Workload, PREVIEW};

fn preview(c: &mut Criterion) {
    let p = prepare(&PREVIEW);
    let mut g = c.benchmark_group("render");
    g.sample_size(10);
    g.bench_function("preview_256_10k_1light_2threads", |b| {
        b.iter(|| run(&p, 2).unwrap())
    });
    g.bench_function("preview_256_10k_1light_1thread", |b| {
        b.iter(|| run(&p, 1).unwrap())
    });
    let double = prepare(&Workload {
        strands: 2 * PREVIEW.strands,
        ..PREVIEW
    });
    g.bench_function("preview_256_20k_1light_2threads", |b| {
        b.iter(|| run(&double, 2).unwrap())
    });
    g.finish();
}

criterion_group!(benches, preview);
criterion_main!(benches);
