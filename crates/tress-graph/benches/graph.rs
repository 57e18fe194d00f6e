//! Graph benchmarks: compiling a 100-node graph, per-point evaluation of a varying graph with
//! 10 map nodes, and a constant graph per point.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use tress_graph::{compile, load_str, Document};

/// A 100-node graph: 94 chained map nodes feeding the four lobes, the dual node and the output.
fn hundred_nodes() -> Document {
    let mut nodes = vec![r#"{"id": "s", "type": "strand_info"}"#.to_string()];
    let ops = ["add", "multiply", "min", "max", "subtract"];
    for k in 1..94 {
        let prev = if k == 1 {
            r#"{"from": "s", "output": "t"}"#.to_string()
        } else {
            format!(r#"{{"from": "m{}"}}"#, k - 1)
        };
        nodes.push(format!(
            r#"{{"id": "m{k}", "type": "math", "inputs": {{"operation": "{}", "a": {prev}, "b": 0.{k}}}}}"#,
            ops[k % ops.len()]
        ));
    }
    nodes.push(r#"{"id": "r", "type": "r_lobe", "inputs": {"intensity": {"from": "m93"}}}"#.into());
    nodes.push(r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "m50"}}}"#.into());
    nodes.push(r#"{"id": "trt", "type": "trt_lobe", "inputs": {"width": {"from": "m20"}}}"#.into());
    nodes.push(r#"{"id": "g", "type": "glints"}"#.into());
    nodes.push(r#"{"id": "ms", "type": "dual_scattering"}"#.into());
    nodes.push(r#"{"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "g"}, "multiple": {"from": "ms"}}}"#.into());
    assert_eq!(nodes.len(), 100);
    let text = format!(
        r#"{{"format": "tress-material", "version": 1, "name": "big", "nodes": [{}]}}"#,
        nodes.join(",")
    );
    load_str(&text, "bench").expect("bench graph loads")
}

#[path = "workload/mod.rs"]
mod workload;
use workload::{contexts, VARYING};

fn benches(c: &mut Criterion) {
    let big = hundred_nodes();
    c.bench_function("compile_100_nodes", |b| {
        b.iter(|| compile(black_box(&big), Path::new(".")).expect("compiles"))
    });

    let varying = compile(&load_str(VARYING, "bench").unwrap(), Path::new(".")).unwrap();
    assert!(!varying.is_constant());
    let ctxs = contexts();
    let mut i = 0usize;
    // The renderer's path (the target's figure): one reusable scratch, every point evaluated
    // in it, in an order that changes strand every 16 points.
    let mut scratch = varying.scratch();
    c.bench_function("material_in_varying_10_maps", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let m = varying.material_in(&mut scratch, black_box(&ctxs[i]));
            black_box(m);
        })
    });
    c.bench_function("material_at_varying_10_maps", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            varying.material_at(black_box(&ctxs[i]))
        })
    });

    // The renderer's path: strand values once per strand (16 points each here), then only
    // the per-point part per point.
    let mut strand = varying.strand_values(&ctxs[0]);
    c.bench_function("material_at_with_varying_10_maps", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let ctx = black_box(&ctxs[i]);
            if i & 15 == 0 {
                strand = varying.strand_values(ctx);
            }
            varying.material_at_with(&strand, ctx)
        })
    });

    let blonde_text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs/blonde.json"),
    )
    .unwrap();
    let constant = compile(&load_str(&blonde_text, "blonde").unwrap(), Path::new(".")).unwrap();
    assert!(constant.is_constant());
    c.bench_function("material_at_constant", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            constant.material_at(black_box(&ctxs[i]))
        })
    });
    // The renderer's path on a constant graph: a check and a reference, nothing per point.
    let mut constant_scratch = constant.scratch();
    c.bench_function("material_in_constant", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let m = constant.material_in(&mut constant_scratch, black_box(&ctxs[i]));
            black_box(m);
        })
    });
    // Calibration: the bare cost of producing a Material value (what a constant graph pays
    // through `material_at`); `constant_material()` hands out a reference for free.
    let template = *constant.constant_material().unwrap();
    c.bench_function("copy_material_value", |b| b.iter(|| *black_box(&template)));
    c.bench_function("constant_material_ref", |b| {
        b.iter(|| {
            black_box(&constant)
                .constant_material()
                .map(|m| m as *const _)
        })
    });
}

criterion_group! {
    name = graph;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(graph);
