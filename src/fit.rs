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
    let Some(phys_path) = &a.physical else {
        return Err(CliError::new("tress fit: give --physical PHYS.json"));
    };
    let (params, multiple, name) = physical_material(phys_path)?;
    let start = std::time::Instant::now();
    let fit = tress_fit::fit_physical(&params)
        .map_err(|e| CliError::new(format!("{}: cannot fit: {e}", phys_path.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    let dual = a.multiple.then(|| multiple.unwrap_or_default());
    let doc = tress_fit::graphdoc::afc_document(&format!("Fit to {name}"), &fit.afc, dual.as_ref());
    write_atomic(&a.output, doc.to_json_pretty().as_bytes())?;
    let e = &fit.error;
    let s = &fit.start_error;
    Ok(format!(
        "fitted {} to {} ({} evaluations, {seconds:.2} s)\n\
         relative L2 error     start    fitted\n\
         R                   {:>7.4}   {:>7.4}\n\
         TT                  {:>7.4}   {:>7.4}\n\
         TRT + glints        {:>7.4}   {:>7.4}\n\
         total               {:>7.4}   {:>7.4}\n",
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
    ))
}
