//! `tress fit`: artist friendly controls fitted to a physical material (`--physical`) or to a
//! reference image (`--target`), written as a complete graph.

use crate::error::{CliError, CliResult};
use crate::eval::compile_graph;
use crate::plot::write_atomic;
use clap::Args;
use std::path::{Path, PathBuf};
use tress_shading::material::Material;

/// Options of `tress fit`.
#[derive(Args)]
pub struct FitArgs {
    /// Fit to this physical material graph (its output a `physical_hair` with constant inputs).
    #[arg(long, value_name = "PHYS.json", conflicts_with = "target")]
    pub physical: Option<PathBuf>,
    /// With --physical: also write a `dual_scattering` node.
    #[arg(long, requires = "physical")]
    pub multiple: bool,
    /// Fit to this reference image: .exr (linear) or .png (sRGB, at --exposure), the size of
    /// the render.
    #[arg(long, value_name = "IMAGE", requires = "graph")]
    pub target: Option<PathBuf>,
    /// With --target: the graph to start from (its structure and maps are kept).
    #[arg(long, value_name = "START.json")]
    pub graph: Option<PathBuf>,
    /// With --target: the inputs to fit, `node.input` by node id (default: every lobe's
    /// color, intensity, shift and width, the glint intensity, the dual-scattering colors and
    /// intensities).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub params: Option<Vec<String>>,
    /// With --target: stop after this many seconds, keeping the best graph so far.
    #[arg(long, value_name = "SECONDS", default_value_t = 110.0)]
    pub time_limit: f64,
    /// With --target: the render options, exactly `tress render`'s.
    #[command(flatten)]
    pub view: crate::render::ViewArgs,
    /// Output graph (.json).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// The physical material of a graph, or a located error saying why it is not one.
fn physical_material(
    path: &Path,
) -> CliResult<(
    tress_shading::physical::PhysicalParams,
    Option<tress_shading::dual::MultipleParams>,
    String,
)> {
    let doc = tress_graph::load_file(path)
        .map_err(|d| CliError::new(d.to_string().trim_end().to_string()))?;
    let compiled = compile_graph(path)?;
    let output = doc
        .nodes
        .iter()
        .find(|n| n.kind == "physical_hair" || n.kind == "hair_material")
        .map(|n| (n.id.clone(), n.kind.clone()))
        .unwrap_or_default();
    match compiled.template() {
        Material::Physical { params, multiple } => {
            if !compiled.is_constant() {
                return Err(CliError::new(format!(
                    "{}: node '{}' ({}): its inputs vary per point (a map or gradient is linked); \
                     --physical needs constant inputs",
                    path.display(),
                    output.0,
                    output.1
                )));
            }
            let name = if doc.name.is_empty() {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            } else {
                doc.name.clone()
            };
            Ok((*params, *multiple, name))
        }
        Material::Afc(_) => Err(CliError::new(format!(
            "{}: node '{}' ({}): the graph's output is an AFC material; --physical needs a graph \
             whose output is physical_hair",
            path.display(),
            output.0,
            output.1
        ))),
    }
}

fn check_json_output(path: &Path) -> CliResult {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if ok {
        Ok(())
    } else {
        Err(CliError::new(format!(
            "{}: the output graph must end in .json",
            path.display()
        )))
    }
}

/// Runs `tress fit`; returns the report printed on stdout.
pub fn run(a: &FitArgs) -> CliResult<String> {
    check_json_output(&a.output)?;
    if let Some(target) = &a.target {
        return run_image(a, target);
    }
    let Some(phys_path) = &a.physical else {
        return Err(CliError::new(
            "tress fit: give --physical PHYS.json, or --target IMAGE --graph START.json",
        ));
    };
    let (params, multiple, name) = physical_material(phys_path)?;
    let start = std::time::Instant::now();
    let fit = tress_fit::fit_physical(&params)
        .map_err(|e| CliError::new(format!("{}: cannot fit: {e}", phys_path.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    let dual = a
        .multiple
        .then(|| tress_fit::dual::fit_dual(&params, &multiple.unwrap_or_default(), &fit.afc));
    let seconds = if dual.is_some() {
        start.elapsed().as_secs_f64()
    } else {
        seconds
    };
    let doc = tress_fit::graphdoc::afc_document(
        &format!("Fit to {name}"),
        &fit.afc,
        dual.as_ref().map(|d| &d.multiple),
    );
    write_atomic(&a.output, doc.to_json_pretty().as_bytes())?;
    let e = &fit.error;
    let s = &fit.start_error;
    Ok(format!(
        "fitted {} to {} ({} evaluations, {seconds:.2} s)\n\
         relative L2 error     start    fitted\n\
         R                   {:>7.4}   {:>7.4}\n\
         TT                  {:>7.4}   {:>7.4}\n\
         TRT + glints        {:>7.4}   {:>7.4}\n\
         total               {:>7.4}   {:>7.4}\n{}",
        a.output.display(),
        phys_path.display(),
        fit.evaluations,
        s.lobes[0],
        e.lobes[0],
        s.lobes[1],
        e.lobes[1],
        s.lobes[2],
        e.lobes[2],
        s.total,
        e.total,
        match &dual {
            Some(d) => format!(
                "back + forward        {:>7.4}   {:>7.4}   (dual scattering, adjustments fitted)\n",
                d.start_error, d.error
            ),
            None => String::new(),
        },
    ))
}

/// Reads a target image: EXR as linear, PNG as sRGB; NaN or infinite pixels are an error.
fn read_target(path: &Path, exposure_stops: f32) -> CliResult<tress_fit::image::ImageTarget> {
    use tress_fit::image::{ImageTarget, TargetSpace};
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let space = match ext.as_deref() {
        Some("exr") => TargetSpace::Linear,
        Some("png") => TargetSpace::Srgb { exposure_stops },
        _ => {
            return Err(CliError::new(format!(
                "{}: the target must be .exr (linear) or .png (sRGB)",
                path.display()
            )))
        }
    };
    let fail = |e: String| CliError::new(format!("{}: cannot read the image: {e}", path.display()));
    let img = image::ImageReader::open(path)
        .map_err(|e| fail(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| fail(e.to_string()))?
        .decode()
        .map_err(|e| fail(e.to_string()))?;
    let (width, height) = (img.width(), img.height());
    let pixels: Vec<[f32; 3]> = match space {
        TargetSpace::Linear => img.to_rgb32f().pixels().map(|p| p.0).collect(),
        TargetSpace::Srgb { .. } => img
            .to_rgb8()
            .pixels()
            .map(|p| p.0.map(|v| v as f32 / 255.0))
            .collect(),
    };
    if let Some(i) = pixels.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(CliError::new(format!(
            "{}: pixel ({}, {}) is not finite (NaN or infinite)",
            path.display(),
            i as u32 % width,
            i as u32 / width
        )));
    }
    Ok(ImageTarget {
        width,
        height,
        pixels,
        space,
    })
}

/// Raised by Ctrl-C: the image fit stops and writes the best graph so far.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `tress fit --target`.
fn run_image(a: &FitArgs, target_path: &Path) -> CliResult<String> {
    use std::io::IsTerminal;
    let Some(graph) = &a.graph else {
        return Err(CliError::new("--target needs --graph START.json"));
    };
    if !(a.time_limit.is_finite() && a.time_limit > 0.0) {
        return Err(CliError::new(format!(
            "--time-limit {}: must be a positive number of seconds",
            a.time_limit
        )));
    }
    let doc = tress_graph::load_file(graph)
        .map_err(|d| CliError::new(d.to_string().trim_end().to_string()))?;
    compile_graph(graph)?;
    let params = tress_fit::image::select_params(&doc, a.params.as_deref())
        .map_err(|e| CliError::new(format!("{}: {e}", graph.display())))?;
    let target = read_target(target_path, a.view.exposure)?;
    let (strands, scene, settings) = a.view.load()?;
    if (target.width, target.height) != (settings.width, settings.height) {
        return Err(CliError::new(format!(
            "{}: the target is {}x{} but --size is {}x{}",
            target_path.display(),
            target.width,
            target.height,
            settings.width,
            settings.height
        )));
    }
    let base_dir = graph
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // Ctrl-C raises the flag (a second handler install, in tests calling run twice, is harmless
    // to ignore: the first one already raises the same flag).
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed));
    let terminal = std::io::stderr().is_terminal();
    let mut progress = |p: &tress_fit::image::Progress| {
        if terminal {
            eprint!(
                "\riteration {:>3}  images {:>4}  RMSE {:.5} (start {:.5})  {:.1} s   ",
                p.iteration,
                p.evaluations,
                p.best_rmse,
                p.start_rmse,
                p.elapsed.as_secs_f64()
            );
        }
    };
    let fit = tress_fit::image::fit_image(
        &doc,
        base_dir,
        &tress_fit::image::View {
            scene: &scene,
            hair: &strands,
            settings: &settings,
        },
        &target,
        &params,
        tress_fit::image::ImageFitOptions {
            time_limit: std::time::Duration::from_secs_f64(a.time_limit),
            cancel: &INTERRUPTED,
            progress: &mut progress,
        },
    )
    .map_err(|e| CliError::new(format!("{}: {e}", graph.display())))?;
    if terminal {
        eprintln!();
    }
    let mut out = fit.doc.clone();
    if !out.name.is_empty() {
        out.name = format!("{} fitted to {}", out.name, target_path.display());
    }
    write_atomic(&a.output, out.to_json_pretty().as_bytes())?;
    let why = if INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
        " (interrupted: the best so far)"
    } else if fit.stopped {
        " (stopped at the time limit: the best so far)"
    } else {
        ""
    };
    Ok(format!(
        "fitted {} parameters of {} to {}{why}\nRMSE {:.5} -> {:.5} ({:.3} of the start), {} iterations, {} images, {:.1} s\nwrote {}\n",
        params.len(),
        graph.display(),
        target_path.display(),
        fit.start_rmse,
        fit.rmse,
        fit.rmse / fit.start_rmse,
        fit.iterations,
        fit.evaluations,
        fit.elapsed.as_secs_f64(),
        a.output.display()
    ))
}
