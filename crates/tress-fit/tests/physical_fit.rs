//! The physical fit's error bounds against the shipped hand-made graphs, its determinism
//! and its quadrature against a finer one.

use std::path::Path;
use tress_fit::{fit_physical, PhysicalTarget};
use tress_shading::material::Material;
use tress_shading::physical::{sigma_a_from_concentration, PhysicalParams};

fn fiber(eu: f32, pheo: f32, beta_m: f32, beta_n: f32) -> PhysicalParams {
    PhysicalParams {
        sigma_a: sigma_a_from_concentration(eu, pheo),
        beta_m,
        beta_n,
        ..PhysicalParams::default()
    }
}

fn materials() -> Vec<(&'static str, PhysicalParams)> {
    vec![
        ("blonde", fiber(0.3, 0.0, 0.3, 0.3)),
        ("brown", fiber(1.3, 0.0, 0.3, 0.3)),
        (
            "brown, pheomelanin 0.1 (graphs/physical_brown.json)",
            fiber(1.3, 0.1, 0.3, 0.3),
        ),
        ("black", fiber(8.0, 0.0, 0.25, 0.3)),
        ("red", fiber(0.2, 1.5, 0.3, 0.4)),
        (
            "blue (beyond-physical absorption)",
            PhysicalParams {
                sigma_a: glam::Vec3::new(2.0, 0.6, 0.15),
                ..PhysicalParams::default()
            },
        ),
    ]
}

fn shipped() -> Vec<(String, tress_shading::afc::AfcParams)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs");
    let mut out = Vec::new();
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    for path in names {
        let c = tress_graph::compile_file(&path).unwrap();
        let m = *c.template();
        if let Material::Afc(a) = m {
            out.push((
                path.file_stem().unwrap().to_string_lossy().into_owned(),
                a.single,
            ));
        }
    }
    out
}

#[test]
fn fitted_graphs_beat_the_shipped_ones() {
    let graphs = shipped();
    let mut results = Vec::new();
    for (name, p) in materials() {
        let target = PhysicalTarget::new(&p);
        let t = std::time::Instant::now();
        let fit = fit_physical(&p).unwrap();
        let dt = t.elapsed();
        let mut best = f64::INFINITY;
        for (g, a) in &graphs {
            let e = target.error_of_afc(a);
            eprintln!("{name:>10} vs {g:<18} {e}");
            best = best.min(e.total);
        }
        eprintln!(
            "{name:>10} fitted: {} (start {}) in {:.2?}, {} evaluations, best shipped {best:.4}",
            fit.error, fit.start_error, dt, fit.evaluations
        );
        eprintln!("{:?}", fit.afc);
        results.push((name, fit.error.total, best, dt));
    }
    for (name, e, best, dt) in &results {
        eprintln!(
            "{name}: fitted {e:.4}, best shipped {best:.4}, ratio {:.3}, {dt:.2?}",
            e / best
        );
    }
    // Half the best hand-made graph's error, except black: three quarters of its error is at
    // grazing pairs the AFC form cannot follow (docs/FIT.md); measured 0.526 there.
    for (name, e, best, _) in &results {
        let bound = if name.starts_with("black") { 0.55 } else { 0.5 };
        assert!(e / best <= bound, "{name}: {e} against {best}");
    }
    // The measured errors (docs/FIT.md), a little above: a fit that gets worse fails.
    let measured = [0.357, 0.432, 0.438, 0.688, 0.388, 0.371];
    for ((name, e, _, _), m) in results.iter().zip(measured) {
        assert!(*e <= m + 0.005, "{name}: {e} above the measured {m}");
    }
}

#[test]
fn same_input_same_fit() {
    let p = materials()[4].1;
    let a = fit_physical(&p).unwrap();
    let b = fit_physical(&p).unwrap();
    assert_eq!(a.afc, b.afc);
    assert_eq!(a.error, b.error);
}

#[test]
fn the_fixed_rule_agrees_with_a_finer_one() {
    // One AFC set's error on the fixed 32³ rule and on a 64 × 64 × 48 rule.
    let p = materials()[0].1;
    let afc = shipped()
        .into_iter()
        .find(|(n, _)| n == "blonde")
        .unwrap()
        .1;
    let coarse = PhysicalTarget::new(&p).error_of_afc(&afc);
    let fine =
        PhysicalTarget::with_pairs(&p, tress_fit::quadrature::pairs_with(4, 3)).error_of_afc(&afc);
    eprintln!("32³ {coarse}; 64x64x48 {fine}");
    assert!(
        (coarse.total - fine.total).abs() < 0.05 * fine.total,
        "{coarse} vs {fine}"
    );
}
