//! tress's physical look against path-traced references (Mitsuba 3, the Chiang/pbrt hair BSDF):
//! each scene of `tests/data/groundtruth/scenes.json` is rendered through the binary at 256²
//! and measured against its committed `ref.exr` with the metrics of
//! `scripts/groundtruth/gt.py`. The bounds are the measured values of this code
//! (`NAME/tress.json`, written by `gt.py compare --record`) plus 3%: a change to shading,
//! visibility or lights that moves a scene away from the path tracer fails here. Mitsuba's own
//! error at 16 and 64 spp (`NAME/mitsuba.json`) is printed beside them. Where a scene has
//! `ref_direct.exr` (Mitsuba's direct light only), the same fiber with single scattering only
//! (`single.json`) is held to it the same way: the visibility of single scattering.

mod common;
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

const DATA: &str = "tests/data/groundtruth";

/// Linear RGB pixels, row-major.
struct Image {
    width: usize,
    height: usize,
    rgb: Vec<[f64; 3]>,
}

fn load_exr(path: &Path) -> Image {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgb32f();
    let (width, height) = (img.width() as usize, img.height() as usize);
    let rgb = img
        .pixels()
        .map(|p| [0, 1, 2].map(|c| f64::from(p.0[c])))
        .collect();
    Image { width, height, rgb }
}

fn lum(p: &[f64; 3]) -> f64 {
    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
}

/// The metrics of `gt.py`: full-resolution RMSE, RMSE of 8×8 block means, per-channel mean
/// ratios, luminance ratios of the horizontal thirds.
#[derive(Debug)]
struct Metrics {
    rmse: f64,
    block8_rmse: f64,
    channel_ratio: [f64; 3],
    thirds: [f64; 3],
}

fn metrics(a: &Image, r: &Image) -> Metrics {
    assert_eq!((a.width, a.height), (r.width, r.height), "sizes differ");
    let (w, h) = (a.width, a.height);
    let n = (w * h) as f64;
    let mut se = 0.0;
    let mut sums = [[0.0f64; 3]; 2];
    for (p, q) in a.rgb.iter().zip(&r.rgb) {
        for c in 0..3 {
            se += (p[c] - q[c]).powi(2);
            sums[0][c] += p[c];
            sums[1][c] += q[c];
        }
    }
    let block = |img: &Image, bx: usize, by: usize| {
        let mut m = [0.0; 3];
        for y in by * 8..by * 8 + 8 {
            for x in bx * 8..bx * 8 + 8 {
                for (acc, v) in m.iter_mut().zip(img.rgb[y * w + x]) {
                    *acc += v / 64.0;
                }
            }
        }
        m
    };
    let (mut bse, mut nb) = (0.0, 0.0);
    for by in 0..h / 8 {
        for bx in 0..w / 8 {
            let (p, q) = (block(a, bx, by), block(r, bx, by));
            for c in 0..3 {
                bse += (p[c] - q[c]).powi(2);
            }
            nb += 3.0;
        }
    }
    let third = |img: &Image, i: usize| {
        let rows = i * h / 3..(i + 1) * h / 3;
        let count = (rows.len() * w) as f64;
        rows.flat_map(|y| img.rgb[y * w..(y + 1) * w].iter().map(lum))
            .sum::<f64>()
            / count
    };
    Metrics {
        rmse: (se / (3.0 * n)).sqrt(),
        block8_rmse: (bse / nb).sqrt(),
        channel_ratio: [0, 1, 2].map(|c| sums[0][c] / sums[1][c]),
        thirds: [0, 1, 2].map(|i| third(a, i) / third(r, i)),
    }
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

fn triple(v: &Value, key: &str) -> [f64; 3] {
    let a = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} missing in {v}"));
    [0, 1, 2].map(|i| a[i].as_f64().unwrap())
}

/// The hair file of a scene: the committed hair balls and slab, or tress's own seeded head groom.
fn hair_of(scene: &Value, work: &Path) -> PathBuf {
    let g = &scene["groom"];
    let (strands, seed) = (g["strands"].as_u64().unwrap(), g["seed"].as_u64().unwrap());
    match g["kind"].as_str().unwrap() {
        kind @ ("ball" | "slab") => {
            PathBuf::from(format!("{DATA}/hair/{kind}_{strands}_{seed}.hair"))
        }
        "head" => {
            let out = work.join(format!("head_{strands}_{seed}.hair"));
            if !out.exists() {
                tress_ok(&[
                    "hair",
                    "generate",
                    "--shape",
                    "head",
                    "--strands",
                    &strands.to_string(),
                    "--seed",
                    &seed.to_string(),
                    "-o",
                    out.to_str().unwrap(),
                ]);
            }
            out
        }
        other => panic!("unknown groom kind {other}"),
    }
}

/// Renders `graph` of the scene in `dir` at 256² and measures it against `reference`.
fn measure(dir: &Path, graph: &str, reference: &str, hair: &Path, work: &Path) -> Metrics {
    let name = dir.file_name().unwrap().to_str().unwrap();
    let out = work.join(format!("{name}-{graph}.exr"));
    tress_ok(&[
        "render",
        dir.join(graph).to_str().unwrap(),
        "--hair",
        hair.to_str().unwrap(),
        "--scene",
        dir.join("scene.json").to_str().unwrap(),
        "--size",
        "256x256",
        "-o",
        out.to_str().unwrap(),
    ]);
    metrics(&load_exr(&out), &load_exr(&dir.join(reference)))
}

/// Records in `failures` every metric of `m` beyond its `recorded` value (+3% for the RMSEs,
/// +0.02 and +0.03 on the distance of the channel and thirds ratios from 1).
fn hold(what: &str, m: &Metrics, recorded: &Value, failures: &mut Vec<String>) {
    let mut check = |metric: &str, got: f64, bound: f64| {
        // NaN fails too.
        if got.is_nan() || got > bound {
            failures.push(format!("{what}: {metric} {got:.4} above {bound:.4}"));
        }
    };
    check(
        "block8 RMSE",
        m.block8_rmse,
        1.03 * num(recorded, "block8_rmse"),
    );
    check("RMSE", m.rmse, 1.03 * num(recorded, "rmse"));
    let rc = triple(recorded, "channel_ratio");
    let rt = triple(recorded, "thirds_luminance_ratio");
    for c in 0..3 {
        check(
            "channel ratio error",
            (m.channel_ratio[c] - 1.0).abs(),
            (rc[c] - 1.0).abs() + 0.02,
        );
        check(
            "thirds ratio error",
            (m.thirds[c] - 1.0).abs(),
            (rt[c] - 1.0).abs() + 0.03,
        );
    }
}

#[test]
fn physical_renders_stay_as_close_to_the_path_tracer_as_measured() {
    let cfg = json(Path::new(&format!("{DATA}/scenes.json")));
    let work = std::env::temp_dir().join(format!("tress-groundtruth-test-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let mut failures = Vec::new();
    for scene in cfg["scenes"].as_array().unwrap() {
        let name = scene["name"].as_str().unwrap();
        let dir = PathBuf::from(format!("{DATA}/{name}"));
        let hair = hair_of(scene, &work);
        let recorded = json(&dir.join("tress.json"));
        let mitsuba = json(&dir.join("mitsuba.json"));
        let held_out = if scene["held_out"].as_bool() == Some(true) {
            " [held out]"
        } else {
            ""
        };
        let m = measure(&dir, "physical.json", "ref.exr", &hair, &work);
        println!(
            "{name}{held_out}: block8 {:.4} (Mitsuba 16 spp {:.4}), rmse {:.4} (64 spp {:.4}), \
             rgb {:.3?}, thirds {:.3?}",
            m.block8_rmse,
            num(&mitsuba["spp16"], "block8_rmse"),
            m.rmse,
            num(&mitsuba["spp64"], "rmse"),
            m.channel_ratio,
            m.thirds
        );
        hold(name, &m, &recorded, &mut failures);
        if dir.join("ref_direct.exr").exists() {
            let m = measure(&dir, "single.json", "ref_direct.exr", &hair, &work);
            println!(
                "{name}, single scattering vs direct light: block8 {:.4}, rmse {:.4}, rgb {:.3?}, \
                 thirds {:.3?}",
                m.block8_rmse, m.rmse, m.channel_ratio, m.thirds
            );
            hold(
                &format!("{name} (single scattering)"),
                &m,
                &recorded["single"],
                &mut failures,
            );
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
