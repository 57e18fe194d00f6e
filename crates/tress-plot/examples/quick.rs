//! Scratch: writes the plots of the default AFC material to a folder (development aid).
use tress_plot::{plot_png, LobeSel, Material, PlotKind, PlotOptions};
use tress_shading::dual::AfcMaterial;

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/plots".into());
    std::fs::create_dir_all(&dir).unwrap();
    let m = Material::Afc(AfcMaterial::default());
    let phys = Material::Physical {
        params: tress_shading::physical::PhysicalParams::default(),
        multiple: None,
    };
    for kind in [
        PlotKind::Azimuthal,
        PlotKind::Longitudinal,
        PlotKind::Heatmap,
        PlotKind::Dual,
    ] {
        let o = PlotOptions::new(kind, 1024, 768);
        let t = std::time::Instant::now();
        match plot_png(&m, Some(&phys), &o) {
            Ok(png) => {
                let p = format!("{dir}/{}_compare.png", kind.name());
                std::fs::write(&p, png).unwrap();
                println!("{p} {:?}", t.elapsed());
            }
            Err(e) => println!("{}: {e}", kind.name()),
        }
    }
    for kind in [
        PlotKind::Azimuthal,
        PlotKind::Longitudinal,
        PlotKind::Heatmap,
        PlotKind::Dual,
    ] {
        for (w, h) in [(1024, 768), (256, 256)] {
            let mut o = PlotOptions::new(kind, w, h);
            o.show_sum = true;
            o.lobe = LobeSel::All;
            let t = std::time::Instant::now();
            match plot_png(&m, None, &o) {
                Ok(png) => {
                    let p = format!("{dir}/{}_{w}x{h}.png", kind.name());
                    std::fs::write(&p, png).unwrap();
                    println!("{p} {:?}", t.elapsed());
                }
                Err(e) => println!("{}: {e}", kind.name()),
            }
        }
    }
}
