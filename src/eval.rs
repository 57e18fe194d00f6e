//! `tress eval`: the pinned machine-readable contract (a CSV of directions in, P and its parts out).

use crate::dirs_csv::{self, DirRow};
use crate::error::{read_text, CliError, CliResult};
use crate::json_params;
use crate::numfmt::g9;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tress_graph::ShadingContext;
use tress_shading::dual::{AfcMaterial, ForwardScatter, MultipleParams, TableCache};
use tress_shading::material::{Material, Shader};
use tress_shading::physical::PhysicalParams;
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
            // --physical takes no multiple-scattering controls: the defaults with --multiple.
            let m = eval_material(
                Material::Physical {
                    params,
                    multiple: None,
                },
                args.multiple,
            );
            // One material for every row: prepared once (the tables come from the cache).
            let shader = Shader::new(&m, &cache);
            out.push_str(&physical_header(args));
            for row in &rows {
                physical_row(&shader, row, args, &mut out);
            }
        }
        Model::Afc(path) => {
            let material: AfcMaterial = json_params::load(path)?;
            validate_afc(&material, &path.display().to_string())?;
            crate::check::print_afc_warnings(path, &material);
            let shader = Shader::new(
                &eval_material(Material::Afc(material), args.multiple),
                &cache,
            );
            out.push_str(&afc_header(args));
            for row in &rows {
                afc_row(&shader, row, args, &mut out);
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
                // The material may vary per point: prepared per row (cheap: cached tables).
                let m = eval_material(compiled.material_at(&context(row)), args.multiple);
                let shader = Shader::new(&m, &cache);
                match m {
                    Material::Afc(_) => afc_row(&shader, row, args, &mut out),
                    Material::Physical { .. } => physical_row(&shader, row, args, &mut out),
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

/// The material `tress eval` shades for `m`: with multiple scattering exactly when
/// `--multiple` is given (the material's own controls, or the defaults when it has none).
fn eval_material(m: Material, multiple: bool) -> Material {
    let with = |mp: Option<MultipleParams>| multiple.then(|| mp.unwrap_or_default());
    match m {
        Material::Afc(a) => Material::Afc(AfcMaterial {
            single: a.single,
            multiple: with(a.multiple),
        }),
        Material::Physical { params, multiple } => Material::Physical {
            params,
            multiple: with(multiple),
        },
    }
}

/// The global terms of `tress eval`: exactly `hairs_in_front` hairs before the light (none
/// without multiple scattering).
fn row_forward(shader: &Shader, row: &DirRow) -> ForwardScatter {
    let theta_i = row.wi.x.clamp(-1.0, 1.0).asin();
    shader.forward_from_hair_count(theta_i, row.hairs_in_front)
}

/// One AFC row through the one shading entry point, [`Shader`].
fn afc_row(shader: &Shader, row: &DirRow, args: &EvalArgs, out: &mut String) {
    let s = shader.eval(row.wo, row.wi, row.strand, row.h, &row_forward(shader, row));
    push_rgb(out, s.total(), true);
    if args.lobes {
        for part in [s.r, s.tt, s.trt, s.glint] {
            push_rgb(out, part, false);
        }
        if args.multiple {
            push_rgb(out, s.back, false);
            push_rgb(out, s.forward, false);
        }
    }
    out.push('\n');
}

/// One physical row at the row's offset h (no average over the fiber), through [`Shader`]
/// with the four lobes kept apart.
fn physical_row(shader: &Shader, row: &DirRow, args: &EvalArgs, out: &mut String) {
    let s = shader
        .eval_physical_lobes(row.wo, row.wi, row.h, &row_forward(shader, row))
        .unwrap_or_default();
    push_rgb(out, s.total(), true);
    if args.lobes {
        for part in s.single.lobes {
            push_rgb(out, part, false);
        }
        if args.multiple {
            push_rgb(out, s.back, false);
            push_rgb(out, s.forward, false);
        }
    }
    out.push('\n');
}
