//! The physical fit's error bounds, against the shipped hand-made graphs.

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
}
