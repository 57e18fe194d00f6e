//! Plot timings: editor swatches (256×256) must redraw at interactive rates; docs plots
//! (1024×768) and the physical model (averaged over h) are the slow ends.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tress_plot::{plot, Material, PlotKind, PlotOptions};
use tress_shading::physical::PhysicalParams;

const KINDS: [PlotKind; 4] = [
    PlotKind::Azimuthal,
    PlotKind::Longitudinal,
    PlotKind::Heatmap,
    PlotKind::Dual,
];

fn bench(c: &mut Criterion) {
    let afc = Material::default();
    let physical = Material::Physical {
        params: PhysicalParams::default(),
        multiple: None,
    };
    for (name, m) in [("afc", &afc), ("physical", &physical)] {
        for kind in KINDS {
            for (w, h) in [(256, 256), (1024, 768)] {
                let o = PlotOptions::new(kind, w, h);
                c.bench_function(&format!("{name}/{}/{w}x{h}", kind.name()), |b| {
                    b.iter(|| plot(black_box(m), None, black_box(&o)).unwrap())
                });
            }
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
