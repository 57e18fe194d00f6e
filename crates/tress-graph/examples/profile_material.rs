//! Evaluates the benchmark's varying graph N times (default 100 000): a fixed workload for
//! instruction counting (`valgrind --tool=callgrind`), independent of machine load:
//! `cargo run --release -p tress-graph --example profile_material [N] [scratch|value|split]`.

use std::hint::black_box;
use std::path::Path;
use tress_graph::{compile, load_str};

#[path = "../benches/workload/mod.rs"]
mod workload;
use workload::{contexts, VARYING};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    // `scratch` (default): the renderer's path, `material_in` with one reusable scratch;
    // `value`: `material_at`; `split`: strand values once per strand (16 points each here).
    let mode = args.next().unwrap_or_else(|| "scratch".into());
    let c = compile(&load_str(VARYING, "profile").unwrap(), Path::new(".")).unwrap();
    eprint!("{}", c.summary());
    let ctxs = contexts();
    let mut acc = 0.0f32;
    let mut strand = c.strand_values(&ctxs[0]);
    let mut scratch = c.scratch();
    for k in 0..n {
        let ctx = black_box(&ctxs[k & 1023]);
        let m = match mode.as_str() {
            "split" => {
                if k & 15 == 0 {
                    strand = c.strand_values(ctx);
                }
                c.material_at_with(&strand, ctx)
            }
            "value" => c.material_at(ctx),
            _ => *c.material_in(&mut scratch, ctx),
        };
        if let tress_shading::material::Material::Afc(m) = m {
            acc += m.single.tt.color.x;
        }
    }
    println!("{n} evaluations, checksum {acc}");
}
