//! Dual scattering of the AFC function against the shared reference (an independent direct
//! quadrature of model.md §4 at each θ_i): `data/dual/auburn.*`, every row within 3%.

use glam::Vec3;
use tress_shading::dual::{AfcMaterial, DualAfc, TableCache};
use tress_shading::frame::DirAngles;

fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

const PARTS: [&str; 7] = ["p", "r", "tt", "trt", "glint", "back", "forward"];

#[test]
fn auburn_matches_reference_within_three_percent() {
    let m: AfcMaterial =
        serde_json::from_str(include_str!("data/dual/auburn.json")).expect("auburn.json parses");
    let multiple = m.multiple.expect("auburn.json has a multiple object");
    let cache = TableCache::new();
    let dual = DualAfc::new(&m.single, &multiple, &cache);
    let (dh, dirs) = read_csv(include_str!("data/dual/dirs.csv"));
    let (eh, expected) = read_csv(include_str!("data/dual/auburn.expected.csv"));
    assert_eq!(dirs.len(), expected.len());
    assert_eq!(dh[6], "hairs_in_front");
    // Relative error with the denominator floored at 1e-6 of each part's largest value over
    // the file (the reference spans 12 decades; below that floor a value is noise).
    let mut scale = [0f64; 7];
    for row in &expected {
        for (k, s) in scale.iter_mut().enumerate() {
            for c in 0..3 {
                *s = s.max(row[3 * k + c].abs());
            }
        }
    }
    let mut worst = (0f64, 0usize, "");
    for (i, (d, e)) in dirs.iter().zip(&expected).enumerate() {
        let v = |k: usize| Vec3::new(d[k] as f32, d[k + 1] as f32, d[k + 2] as f32);
        let (wo, wi) = (v(0), v(3));
        let fs = dual.forward_from_hair_count(DirAngles::of(wi).theta, d[6] as f32);
        let s = dual.eval(wo, wi, 0, &fs);
        let got = [
            s.total(),
            s.single.r,
            s.single.tt,
            s.single.trt,
            s.single.glint,
            s.back,
            s.forward,
        ];
        for (k, g) in got.iter().enumerate() {
            for c in 0..3 {
                let want = e[3 * k + c];
                let den = want.abs().max(1e-6 * scale[k]).max(1e-30);
                let err = (f64::from(g[c]) - want).abs() / den;
                if err > worst.0 {
                    worst = (err, i, PARTS[k]);
                }
                assert!(
                    err < 0.03,
                    "row {i} {}_{c} ({}): got {} want {want} (rel {err:.4})",
                    PARTS[k],
                    eh[3 * k + c],
                    g[c]
                );
            }
        }
    }
    eprintln!(
        "worst relative error {:.5} at row {} ({})",
        worst.0, worst.1, worst.2
    );
}
