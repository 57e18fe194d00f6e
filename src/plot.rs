//! `tress plot`: a material's lobes as a PNG (azimuthal, longitudinal, heat map, dual terms).

use crate::error::{CliError, CliResult};
use crate::eval::compile_graph;
use crate::render::parse_size;
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};
use tress_graph::ShadingContext;
use tress_plot::{LobeSel, PlotKind, PlotOptions};
use tress_shading::material::Material;

/// Plot kinds on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum KindArg {
    /// Polar plot of N'(φ) per lobe.
    Azimuthal,
    /// M'(θ_h) per lobe with shift and width marked.
    Longitudinal,
    /// P over (θ_o, φ) for a chosen θ_i.
    Heatmap,
    /// Dual scattering terms over θ.
    Dual,
}

/// Lobe choice on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum LobeArg {
    /// Primary highlight.
    R,
    /// Transmission.
    Tt,
    /// Secondary highlight minus glints.
    Trt,
    /// Glints.
    Glint,
    /// Every lobe (or the total, for a heat map).
    All,
}

/// Options of `tress plot`.
#[derive(Args)]
pub struct PlotArgs {
    /// The material graph.
    pub graph: PathBuf,
    /// Which plot.
    #[arg(long, value_enum)]
    pub kind: KindArg,
    /// Inclination of the light θ_i, degrees.
    #[arg(long = "theta-i", default_value_t = 0.0, allow_negative_numbers = true)]
    pub theta_i_deg: f32,
    /// Which lobe(s).
    #[arg(long, value_enum, default_value = "all")]
    pub lobe: LobeArg,
    /// A second (physical) material graph drawn on the same axes.
    #[arg(long, value_name = "PHYSICAL_GRAPH.json")]
    pub compare: Option<PathBuf>,
    /// Image size, WxH.
    #[arg(long, default_value = "1024x768", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Output PNG.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// The material of a graph at the default shading context (root of strand 0).
fn graph_material(path: &Path) -> CliResult<Material> {
    let compiled = compile_graph(path)?;
    Ok(match compiled.constant_material() {
        Some(m) => *m,
        None => compiled.material_at(&ShadingContext {
            strand: 0,
            t: 0.5,
            root_uv: glam::Vec2::splat(0.5),
            position: glam::Vec3::ZERO,
            ..Default::default()
        }),
    })
}

/// Runs `tress plot`.
pub fn run(a: &PlotArgs) -> CliResult {
    if !a.theta_i_deg.is_finite() || a.theta_i_deg.abs() > 90.0 {
        return Err(CliError::new(format!(
            "--theta-i {}: must be in [-90, 90] degrees",
            a.theta_i_deg
        )));
    }
    let mut inputs = vec![("graph", a.graph.as_path())];
    if let Some(c) = &a.compare {
        inputs.push(("--compare graph", c.as_path()));
    }
    crate::error::refuse_output_over_input(&a.output, inputs)?;
    let material = graph_material(&a.graph)?;
    let compare = a.compare.as_deref().map(graph_material).transpose()?;
    let opts = PlotOptions {
        kind: match a.kind {
            KindArg::Azimuthal => PlotKind::Azimuthal,
            KindArg::Longitudinal => PlotKind::Longitudinal,
            KindArg::Heatmap => PlotKind::Heatmap,
            KindArg::Dual => PlotKind::Dual,
        },
        theta_i_deg: a.theta_i_deg,
        lobe: match a.lobe {
            LobeArg::R => LobeSel::R,
            LobeArg::Tt => LobeSel::Tt,
            LobeArg::Trt => LobeSel::Trt,
            LobeArg::Glint => LobeSel::Glint,
            LobeArg::All => LobeSel::All,
        },
        width: a.size.0,
        height: a.size.1,
        ..PlotOptions::default()
    };
    let mut layout = tress_plot::layout(&material, compare.as_ref(), &opts)
        .map_err(|e| CliError::new(format!("plot: {e}")))?;
    if let (Material::Afc(afc), Some(Material::Physical { params, .. })) = (&material, &compare) {
        // The residual of the overlay: the fit's measure (tress-fit), over every direction
        // pair, not only the ones this plot shows.
        let e = tress_fit::PhysicalTarget::new(params).error_of_afc(&afc.single);
        layout.title = format!(
            "{} · rel. L2 error {:.3} (R {:.2}, TT {:.2}, TRT+G {:.2})",
            layout.title, e.total, e.lobes[0], e.lobes[1], e.lobes[2]
        );
    }
    let png = tress_plot::render_layout(&layout)
        .and_then(|pm| {
            pm.encode_png()
                .map_err(|e| tress_plot::PlotError::Encode(e.to_string()))
        })
        .map_err(|e| CliError::new(format!("plot: {e}")))?;
    write_atomic(&a.output, &png)
}

/// Writes bytes atomically (see `tress_io::write_atomic`: fsync of the file and directory).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult {
    tress_io::write_atomic(path, bytes)
        .map_err(|e| CliError::new(format!("{}: cannot write: {e}", path.display())))
}
