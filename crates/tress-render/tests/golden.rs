//! Golden images: every example graph in `graphs/` rendered at 128×128 with a small head
//! groom, compared with the PNG in `tests/golden/` (mean absolute error and a per-pixel bound,
//! in 8-bit sRGB steps). `TRESS_UPDATE_GOLDEN=1 cargo test -p tress-render --test golden`
//! rewrites them (only on purpose: look at the new images first).

mod common;

use common::*;
use std::path::Path;

/// Mean absolute error allowed over all channels (8-bit steps): libm differences across
/// platforms move a few values by a step or two.
const MAX_MEAN_ABS: f64 = 1.0;
/// Largest allowed single-channel difference (8-bit steps).
const MAX_PIXEL: u8 = 40;

#[test]
fn every_example_graph_matches_its_golden_image() {
    let update = std::env::var("TRESS_UPDATE_GOLDEN").is_ok_and(|v| v == "1");
    let golden_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let mut graphs: Vec<_> = std::fs::read_dir(graphs_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    graphs.sort();
    assert!(
        !graphs.is_empty(),
        "no example graphs in {}",
        graphs_dir().display()
    );
    let (hair, head) = small_groom(3000);
    let s = scene(&hair, head);
    let mut failures = Vec::new();
    for g in &graphs {
        let stem = g.file_stem().unwrap().to_string_lossy().to_string();
        let m = tress_graph::compile_file(g).unwrap_or_else(|e| panic!("{e}"));
        let a = render_with(&s, &hair, &m, 128, 2, 0);
        let golden = golden_dir.join(format!("{stem}.png"));
        if update {
            tress_render::write_png_atomic(&golden, &a, "beauty", 0.0).unwrap();
            continue;
        }
        let got = tress_render::aov_rgb8(&a, "beauty", 0.0).unwrap();
        let want = match image::open(&golden) {
            Ok(i) => i.to_rgb8().into_raw(),
            Err(e) => {
                failures.push(format!(
                    "{stem}: no golden image {} ({e}); run with TRESS_UPDATE_GOLDEN=1",
                    golden.display()
                ));
                continue;
            }
        };
        assert_eq!(got.len(), want.len(), "{stem}: golden size differs");
        let mut sum = 0u64;
        let mut worst = 0u8;
        for (x, y) in got.iter().zip(&want) {
            let d = x.abs_diff(*y);
            sum += u64::from(d);
            worst = worst.max(d);
        }
        let mean = sum as f64 / got.len() as f64;
        if mean > MAX_MEAN_ABS || worst > MAX_PIXEL {
            let out = std::env::temp_dir().join(format!("tress-golden-{stem}.png"));
            let _ = tress_render::write_png_atomic(&out, &a, "beauty", 0.0);
            failures.push(format!(
                "{stem}: mean abs error {mean:.3} (max {MAX_MEAN_ABS}), worst {worst} (max {MAX_PIXEL}); new image at {}",
                out.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
