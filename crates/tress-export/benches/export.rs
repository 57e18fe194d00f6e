//! Export speed of a 100-node graph (issue 16: ≤ 50 ms), next to compiling the same graph,
//! measured side by side: `cargo bench -p tress-export`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use tress_export::{export, Format};

/// A graph of 100 nodes: 93 chained maps (math, mix, remap, hsv) from the strand's t and a
/// per-strand random color into every lobe color and the R width, the lobes, dual scattering
/// and the output.
pub fn hundred_nodes() -> String {
    let mut nodes = vec![
        r#"{"id": "info", "type": "strand_info", "inputs": {}}"#.to_string(),
        r#"{"id": "rnd", "type": "strand_random", "inputs": {"color_min": [0.8, 0.7, 0.6], "color_max": [1.0, 0.9, 0.8], "seed": 5}}"#.to_string(),
    ];
    let mut prev = "rnd\", \"output\": \"color".to_string();
    for k in 0..92 {
        let id = format!("m{k}");
        let node = match k % 4 {
            0 => format!(
                r#"{{"id": "{id}", "type": "math", "inputs": {{"operation": "multiply", "a": {{"from": "{prev}"}}, "b": [1.001, 0.999, 1.0]}}}}"#
            ),
            1 => format!(
                r#"{{"id": "{id}", "type": "mix", "inputs": {{"a": {{"from": "{prev}"}}, "b": [0.9, 0.8, 0.7], "factor": {{"from": "info", "output": "t"}}}}}}"#
            ),
            2 => format!(
                r#"{{"id": "{id}", "type": "remap", "inputs": {{"value": {{"from": "{prev}"}}, "from_min": 0.0, "from_max": 1.0, "to_min": 0.0, "to_max": 1.0}}}}"#
            ),
            _ => format!(
                r#"{{"id": "{id}", "type": "hsv_adjust", "inputs": {{"color": {{"from": "{prev}"}}, "saturation": 1.01}}}}"#
            ),
        };
        nodes.push(node);
        prev = id;
    }
    nodes.push(r#"{"id": "w", "type": "remap", "inputs": {"value": {"from": "info", "output": "t"}, "to_min": 4.0, "to_max": 8.0}}"#.to_string());
    let mut s = String::new();
    let _ = write!(
        s,
        r#"{{"format": "tress-material", "version": 1, "name": "Hundred", "nodes": [{},
        {{"id": "r", "type": "r_lobe", "inputs": {{"color": {{"from": "{prev}"}}, "width": {{"from": "w"}}}}}},
        {{"id": "tt", "type": "tt_lobe", "inputs": {{"color": {{"from": "{prev}"}}}}}},
        {{"id": "trt", "type": "trt_lobe", "inputs": {{"color": {{"from": "{prev}"}}}}}},
        {{"id": "ms", "type": "dual_scattering", "inputs": {{}}}},
        {{"id": "out", "type": "hair_material", "inputs": {{"r": {{"from": "r"}}, "tt": {{"from": "tt"}}, "trt": {{"from": "trt"}}, "multiple": {{"from": "ms"}}}}}}]}}"#,
        nodes.join(",\n")
    );
    s
}

fn bench(c: &mut Criterion) {
    let text = hundred_nodes();
    let doc = tress_graph::load_str(&text, "hundred").expect("the bench graph loads");
    assert_eq!(doc.nodes.len(), 100);
    let compiled = tress_graph::compile(&doc, Path::new(".")).expect("the bench graph compiles");
    let mut g = c.benchmark_group("export_100_nodes");
    g.bench_function("compile", |b| {
        b.iter(|| tress_graph::compile(black_box(&doc), Path::new(".")).map(|_| ()))
    });
    for f in Format::ALL {
        g.bench_function(f.name(), |b| {
            b.iter(|| export(black_box(&compiled), &doc, f, "hundred.out").map(|o| o.text.len()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
