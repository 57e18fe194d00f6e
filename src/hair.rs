//! `tress hair generate|info|convert`: procedural grooms to `.hair` files, summaries of groom
//! files of every format (`.hair`, `.data`, `.usda`, `.usdc`, `.usdz`), conversion between them.

use crate::error::{CliError, CliResult};
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;
use tress_hair::{groomfile, hairfile, GroomParams, HairShape, Style};

/// The `tress hair` subcommands.
#[derive(Subcommand)]
pub enum HairCommand {
    /// Generate a procedural groom and write it as a .hair file.
    Generate(GenerateArgs),
    /// Describe a groom file (.hair, .data, .usda, .usdc, .usdz): counts, arrays, bounds, up axis, units.
    Info {
        /// The groom file.
        file: PathBuf,
        /// USD only: read the BasisCurves at or under this prim path.
        #[arg(long)]
        prim: Option<String>,
    },
    /// Convert a groom between formats: reads any, writes .hair, .data or .usda (by extension).
    Convert {
        /// The groom to read.
        input: PathBuf,
        /// The file to write (.hair, .data or .usda).
        output: PathBuf,
        /// USD only: read the BasisCurves at or under this prim path.
        #[arg(long)]
        prim: Option<String>,
    },
}

/// Hair shapes on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ShapeArg {
    /// Strands all over a sphere.
    Ball,
    /// A scalp on a head ellipsoid.
    Head,
}

/// Hair styles on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum StyleArg {
    /// Straight strands.
    Straight,
    /// Gentle waves.
    Wavy,
    /// Tight curls.
    Curly,
}

impl From<ShapeArg> for HairShape {
    fn from(s: ShapeArg) -> Self {
        match s {
            ShapeArg::Ball => HairShape::Ball,
            ShapeArg::Head => HairShape::Head,
        }
    }
}

impl From<StyleArg> for Style {
    fn from(s: StyleArg) -> Self {
        match s {
            StyleArg::Straight => Style::Straight,
            StyleArg::Wavy => Style::Wavy,
            StyleArg::Curly => Style::Curly,
        }
    }
}

/// Options of `tress hair generate` (defaults are the groomer's).
#[derive(Args)]
pub struct GenerateArgs {
    /// Where the strands grow.
    #[arg(long, value_enum, default_value = "head")]
    pub shape: ShapeArg,
    /// Strand style.
    #[arg(long, value_enum, default_value = "straight")]
    pub style: StyleArg,
    /// Number of strands.
    #[arg(long)]
    pub strands: Option<usize>,
    /// Points per strand.
    #[arg(long)]
    pub points: Option<usize>,
    /// Mean strand length (scene units).
    #[arg(long)]
    pub length: Option<f32>,
    /// Relative variation of the length, 0..1.
    #[arg(long)]
    pub length_variation: Option<f32>,
    /// Gravity, 0..1.
    #[arg(long)]
    pub gravity: Option<f32>,
    /// Clumping, 0..1.
    #[arg(long)]
    pub clumping: Option<f32>,
    /// Frizz, 0..1.
    #[arg(long)]
    pub frizz: Option<f32>,
    /// Fraction of stray hairs, 0..1.
    #[arg(long)]
    pub stray: Option<f32>,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Refuse to run past this much memory (e.g. 16G; default: the machine's memory).
    #[arg(long, value_name = "SIZE", value_parser = crate::memory::parse_memory)]
    pub max_memory: Option<u64>,
    /// Output .hair file.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Groom parameters from command-line options: the shape, style and any value given.
pub fn groom_params(a: &GenerateArgs) -> CliResult<GroomParams> {
    let mut p = GroomParams {
        shape: a.shape.into(),
        style: a.style.into(),
        seed: a.seed,
        ..GroomParams::default()
    };
    if let Some(v) = a.strands {
        p.strands = v;
    }
    if let Some(v) = a.points {
        p.points_per_strand = v;
    }
    let reals = [
        ("--length", a.length, &mut p.length),
        (
            "--length-variation",
            a.length_variation,
            &mut p.length_variation,
        ),
        ("--gravity", a.gravity, &mut p.gravity),
        ("--clumping", a.clumping, &mut p.clumping),
        ("--frizz", a.frizz, &mut p.frizz),
        ("--stray", a.stray, &mut p.stray_fraction),
    ];
    for (flag, given, slot) in reals {
        if let Some(v) = given {
            if !v.is_finite() || v < 0.0 {
                return Err(CliError::new(format!(
                    "{flag} {v}: must be a finite number ≥ 0"
                )));
            }
            *slot = v;
        }
    }
    if p.strands == 0 || p.points_per_strand < 2 {
        return Err(CliError::new(
            "--strands must be ≥ 1 and --points ≥ 2".to_string(),
        ));
    }
    Ok(p)
}

/// Runs a `tress hair` subcommand; returns what to print on stdout.
pub fn run(cmd: &HairCommand) -> CliResult<Option<String>> {
    match cmd {
        HairCommand::Generate(a) => {
            let p = groom_params(a)?;
            p.validate()
                .map_err(|e| CliError::new(format!("hair: {e}")))?;
            let points = p.strands as u64 * p.points_per_strand as u64;
            crate::memory::check(
                crate::memory::groom_bytes(points),
                a.max_memory,
                &format!(
                    "hair generate: {} strands × {} points",
                    p.strands, p.points_per_strand
                ),
            )?;
            let groom = tress_hair::generate(&p);
            hairfile::write_file_atomic(&a.output, &groom.strands)
                .map_err(|e| CliError::new(format!("{}: cannot write: {e}", a.output.display())))?;
            Ok(Some(format!(
                "wrote {} strands, {} points to {}\n",
                groom.strands.strand_count(),
                groom.strands.points.len(),
                a.output.display()
            )))
        }
        HairCommand::Info { file, prim } => {
            let g = groomfile::read_groom(file, prim.as_deref()).map_err(CliError::new)?;
            Ok(Some(groomfile::describe(file, &g)))
        }
        HairCommand::Convert {
            input,
            output,
            prim,
        } => {
            // Check the output's format before reading, so a bad name costs nothing.
            groomfile::GroomFormat::for_writing(output)
                .map_err(|e| CliError::new(format!("{}: {e}", output.display())))?;
            let g = groomfile::read_groom(input, prim.as_deref()).map_err(CliError::new)?;
            // tress's own unit is the centimetre (the .hair and procedural convention).
            let mpu = g.meters_per_unit.unwrap_or(0.01);
            groomfile::write_groom(output, &g.strands, mpu).map_err(CliError::new)?;
            Ok(Some(format!(
                "wrote {} strands, {} points ({}) to {}\n",
                g.strands.strand_count(),
                g.strands.point_count(),
                g.format.name(),
                output.display()
            )))
        }
    }
}
