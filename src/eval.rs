//! `tress eval`: the pinned machine-readable contract (a CSV of directions in, P and its parts out).

use crate::dirs_csv::{self, DirRow};
use crate::error::{read_text, CliError, CliResult};
use crate::json_params;
use crate::numfmt::g9;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tress_graph::ShadingContext;
use tress_shading::afc::{AfcSample, PreparedAfc};
use tress_shading::dual::{
    AfcMaterial, DualAfc, DualSample, MultipleParams, PhysicalDual, TableCache,
};
use tress_shading::material::Material;
use tress_shading::physical::{PhysicalHair, PhysicalParams};
use tress_shading::Rgb;

/// Which model `tress eval` evaluates.
pub enum Model {
    /// `--physical PARAMS.json`.
    Physical(PathBuf),
    /// `--afc PARAMS.json`.
    Afc(PathBuf),
    /// `--graph GRAPH.json`.
    Graph(PathBuf),
}

/// Options of one `tress eval` run.
pub struct EvalArgs {
    /// The model and its parameter file.
    pub model: Model,
    /// `DIRS.csv`.
    pub input: PathBuf,
    /// Print every lobe's part after the total.
    pub lobes: bool,
    /// Add dual scattering.
    pub multiple: bool,
}

/// Runs `tress eval` and returns the whole CSV text (printed only when everything succeeded).
pub fn run(args: &EvalArgs) -> CliResult<String> {
    let text = read_text(&args.input, tress_io::limits::CSV_BYTES)?;
    let rows = dirs_csv::parse(&text, &args.input.display().to_string())?;
    let cache = TableCache::new();
    let mut out = String::with_capacity(rows.len() * 64);
    match &args.model {
        Model::Physical(path) => {
            let params: PhysicalParams = json_params::load(path)?;
            params
                .validate()
                .map_err(|e| CliError::new(format!("{}: {e}", path.display())))?;
            physical_rows(&params, &rows, args, &cache, &mut out);
        }
        Model::Afc(path) => {
            let material: AfcMaterial = json_params::load(path)?;
            validate_afc(&material, &path.display().to_string())?;
            crate::check::print_afc_warnings(path, &material);
            out.push_str(&afc_header(args));
            for row in &rows {
                afc_row(&material, row, args, &cache, &mut out);
            }
        }
        Model::Graph(path) => {
            let compiled = compile_graph(path)?;
            crate::check::print_graph_warnings(path);
            let context = |row: &DirRow| ShadingContext {
                strand: row.strand,
                t: row.t,
                root_uv: row.root_uv,
                position: glam::Vec3::ZERO,
                ..Default::default()
            };
            // The output node fixes the model for every point, so the header is known up front.
            let probe = compiled.material_at(&ShadingContext {
                strand: 0,
                t: 0.0,
                root_uv: glam::Vec2::ZERO,
                position: glam::Vec3::ZERO,
                ..Default::default()
            });
            out.push_str(&match probe {
                Material::Afc(_) => afc_header(args),
                Material::Physical { .. } => physical_header(args),
            });
            for row in &rows {
                match compiled.material_at(&context(row)) {
                    Material::Afc(m) => afc_row(&m, row, args, &cache, &mut out),
                    Material::Physical { params, multiple } => {
                        physical_row(&params, multiple.as_ref(), row, args, &cache, &mut out)
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Loads, validates and compiles a graph file with located errors.
pub fn compile_graph(path: &Path) -> CliResult<tress_graph::CompiledMaterial> {
    tress_graph::compile_file(path).map_err(|d| CliError::new(d.to_string().trim_end().to_string()))
}

fn validate_afc(m: &AfcMaterial, origin: &str) -> CliResult {
    m.validate()
        .map_err(|e| CliError::new(format!("{origin}: {e}")))
}

fn afc_header(args: &EvalArgs) -> String {
    let mut h = String::from("p_r,p_g,p_b");
    if args.lobes {
        h.push_str(",r_r,r_g,r_b,tt_r,tt_g,tt_b,trt_r,trt_g,trt_b,glint_r,glint_g,glint_b");
        if args.multiple {
            h.push_str(",back_r,back_g,back_b,forward_r,forward_g,forward_b");
        }
    }
    h.push('\n');
    h
}

fn physical_header(args: &EvalArgs) -> String {
    let mut h = String::from("p_r,p_g,p_b");
    if args.lobes {
        h.push_str(",p0_r,p0_g,p0_b,p1_r,p1_g,p1_b,p2_r,p2_g,p2_b,p3_r,p3_g,p3_b");
        if args.multiple {
            h.push_str(",back_r,back_g,back_b,forward_r,forward_g,forward_b");
        }
    }
    h.push('\n');
    h
}

fn push_rgb(out: &mut String, v: Rgb, first: bool) {
    for (i, c) in v.to_array().into_iter().enumerate() {
        if !(first && i == 0) {
            out.push(',');
        }
        let _ = write!(out, "{}", g9(f64::from(c)));
    }
}

fn afc_row(m: &AfcMaterial, row: &DirRow, args: &EvalArgs, cache: &TableCache, out: &mut String) {
    let (single, back, forward): (AfcSample, Rgb, Rgb) = if args.multiple {
        let multiple = m.multiple.unwrap_or_default();
        let dual = DualAfc::new(&m.single, &multiple, cache);
        let theta_i = row.wi.x.clamp(-1.0, 1.0).asin();
        let fs = dual.forward_from_hair_count(theta_i, row.hairs_in_front);
        let DualSample {
            single,
            back,
            forward,
        } = dual.eval(row.wo, row.wi, row.strand, &fs);
        (single, back, forward)
    } else {
        let prepared = PreparedAfc::new(&m.single);
        (
            prepared.eval(row.wo, row.wi, row.strand),
            Rgb::ZERO,
            Rgb::ZERO,
        )
    };
    let total = single.total() + back + forward;
    push_rgb(out, total, true);
    if args.lobes {
        for part in [single.r, single.tt, single.trt, single.glint] {
            push_rgb(out, part, false);
        }
        if args.multiple {
            push_rgb(out, back, false);
            push_rgb(out, forward, false);
        }
    }
    out.push('\n');
}

fn physical_rows(
    params: &PhysicalParams,
    rows: &[DirRow],
    args: &EvalArgs,
    cache: &TableCache,
    out: &mut String,
) {
    out.push_str(&physical_header(args));
    for row in rows {
        physical_row(params, None, row, args, cache, out);
    }
}

/// One physical row; with `--multiple`, dual scattering uses `multiple` (defaults if absent).
fn physical_row(
    params: &PhysicalParams,
    multiple: Option<&MultipleParams>,
    row: &DirRow,
    args: &EvalArgs,
    cache: &TableCache,
    out: &mut String,
) {
    let (lobes, back, forward) = if args.multiple {
        // The cache keys the h-averaged tables by parameters: built once, not once per row.
        let dual = PhysicalDual::with_cache(params, &multiple.copied().unwrap_or_default(), cache);
        let theta_i = row.wi.x.clamp(-1.0, 1.0).asin();
        let fs = dual.forward_from_hair_count(theta_i, row.hairs_in_front);
        let s = dual.eval(row.wo, row.wi, row.h, &fs);
        (s.single.lobes, s.back, s.forward)
    } else {
        let hair = PhysicalHair::new(params, row.h);
        (hair.eval(row.wo, row.wi).lobes, Rgb::ZERO, Rgb::ZERO)
    };
    let total = lobes[0] + lobes[1] + lobes[2] + lobes[3] + back + forward;
    push_rgb(out, total, true);
    if args.lobes {
        for part in lobes {
            push_rgb(out, part, false);
        }
        if args.multiple {
            push_rgb(out, back, false);
            push_rgb(out, forward, false);
        }
    }
    out.push('\n');
}
