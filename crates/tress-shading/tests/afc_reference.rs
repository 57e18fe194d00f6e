//! Single-scattering AFC against the shared reference (an independent implementation of the
//! seed's equations): `data/afc/blonde.*`, every value within 1e-4 relative.

use glam::Vec3;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::dual::AfcMaterial;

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

#[test]
fn blonde_matches_reference_within_1e4() {
    let text = include_str!("data/afc/blonde.json");
    let p: AfcParams = serde_json::from_str(text).expect("blonde.json parses as AfcParams");
    let m: AfcMaterial = serde_json::from_str(text).expect("blonde.json parses as AfcMaterial");
    assert_eq!(m.single, p);
    assert!(m.multiple.is_none());
    let e = PreparedAfc::new(&p);
    let (_, dirs) = read_csv(include_str!("data/afc/dirs.csv"));
    let (eh, expected) = read_csv(include_str!("data/afc/blonde.expected.csv"));
    assert_eq!(dirs.len(), expected.len());
    assert_eq!(eh.len(), 15);
    let mut worst = 0f64;
    for (i, (d, want)) in dirs.iter().zip(&expected).enumerate() {
        let v = |k: usize| Vec3::new(d[k] as f32, d[k + 1] as f32, d[k + 2] as f32);
        let s = e.eval(v(0), v(3), 0);
        let got = [s.total(), s.r, s.tt, s.trt, s.glint];
        for (k, g) in got.iter().enumerate() {
            for c in 0..3 {
                let w = want[3 * k + c];
                // Tiny values are underflow noise in either implementation, and tress flushes
                // Gaussian tails below e^-72 of their peak to 0 (they would be subnormal).
                let err = (f64::from(g[c]) - w).abs() / w.abs().max(1e-24);
                worst = worst.max(err);
                assert!(
                    err < 1e-4,
                    "row {i} {}: got {} want {w} (rel {err:e})",
                    eh[3 * k + c],
                    g[c]
                );
            }
        }
    }
    eprintln!("worst relative error {worst:e}");
}
