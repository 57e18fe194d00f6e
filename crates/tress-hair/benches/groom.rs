//! Criterion benchmarks of the groomer and the `.hair` codec (single thread).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tress_hair::{generate, hairfile, GroomParams, Style};

fn bench_groom(c: &mut Criterion) {
    let mut g = c.benchmark_group("groom");
    g.sample_size(10);
    for style in [Style::Straight, Style::Curly] {
        let p = GroomParams {
            strands: 100_000,
            points_per_strand: 24,
            style,
            ..GroomParams::head()
        };
        g.bench_function(format!("head_100k_x24_{}", style.name()), |b| {
            b.iter(|| black_box(generate(black_box(&p))))
        });
    }
    let ball = GroomParams {
        strands: 100_000,
        points_per_strand: 24,
        ..GroomParams::ball()
    };
    g.bench_function("ball_100k_x24_curly", |b| {
        b.iter(|| black_box(generate(black_box(&ball))))
    });
    let s = generate(&GroomParams {
        strands: 100_000,
        ..GroomParams::head()
    })
    .strands;
    let bytes = hairfile::write(&s).expect("encodable");
    g.bench_function("hairfile_write_100k_x24", |b| {
        b.iter(|| black_box(hairfile::write(black_box(&s))))
    });
    g.bench_function("hairfile_read_100k_x24", |b| {
        b.iter(|| black_box(hairfile::read(black_box(&bytes))))
    });
    g.finish();
}

criterion_group!(benches, bench_groom);
criterion_main!(benches);
