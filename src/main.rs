//! `tress`: the command line of the tress hair look-dev tool. A thin shell: it parses arguments,
//! calls the library crates and prints or writes their results. Every failure prints one located
//! message on stderr and exits with code 2, with nothing on stdout.

mod bench;
mod check;
mod dirs_csv;
mod error;
mod eval;
mod farm;
mod hair;
mod json_params;
mod memory;
mod merge;
mod numfmt;
mod plot;
mod render;

use clap::{ArgGroup, Parser, Subcommand};
use error::CliResult;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// tress: artist friendly hair shading (Sadeghi et al. 2010) — evaluate, check, render, plot.
#[derive(Parser)]
#[command(name = "tress", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a shading model on a CSV of direction pairs (the pinned machine-readable contract).
    #[command(group(ArgGroup::new("model").required(true).args(["physical", "afc", "graph"])))]
    Eval {
        /// Physical model parameter file (sigma_a | melanin | color, eta, beta_m, beta_n, alpha).
        #[arg(long, value_name = "PARAMS.json")]
        physical: Option<PathBuf>,
        /// Artist friendly controls parameter file.
        #[arg(long, value_name = "PARAMS.json")]
        afc: Option<PathBuf>,
        /// A material graph.
        #[arg(long, value_name = "GRAPH.json")]
        graph: Option<PathBuf>,
        /// Directions: wo_x,wo_y,wo_z,wi_x,wi_y,wi_z [,h,strand,t,root_u,root_v,hairs_in_front].
        #[arg(long, value_name = "DIRS.csv")]
        input: PathBuf,
        /// Also print every lobe's part.
        #[arg(long)]
        lobes: bool,
        /// Add multiple scattering (dual scattering).
        #[arg(long)]
        multiple: bool,
    },
    /// Check a material graph: print every located error (exit 2) or a summary (exit 0).
    Check {
        /// The graph file.
        graph: PathBuf,
    },
    /// Render hair with a material graph to PNG or multi-channel EXR (frames, sequences, bands).
    Render(render::RenderArgs),
    /// Join the bands of a render (`render --tile K/N`) into the whole image.
    Merge(merge::MergeArgs),
    /// Split a render into farm tasks: a Slurm batch script, or one command per task.
    #[command(subcommand)]
    Farm(farm::FarmCommand),
    /// Plot a material's lobes (azimuthal, longitudinal, heat map, dual scattering terms).
    Plot(plot::PlotArgs),
    /// Generate or inspect hair geometry (.hair files).
    #[command(subcommand)]
    Hair(hair::HairCommand),
    /// Measure the speed of the shading functions or the renderer, with ratios.
    Bench {
        /// What to measure.
        #[arg(value_enum)]
        what: bench::BenchKind,
    },
}

fn run(cli: Cli) -> CliResult<Option<String>> {
    match cli.command {
        Command::Eval {
            physical,
            afc,
            graph,
            input,
            lobes,
            multiple,
        } => {
            let model = match (physical, afc, graph) {
                (Some(p), _, _) => eval::Model::Physical(p),
                (_, Some(p), _) => eval::Model::Afc(p),
                (_, _, Some(p)) => eval::Model::Graph(p),
                _ => unreachable!("clap requires one of --physical, --afc, --graph"),
            };
            let args = eval::EvalArgs {
                model,
                input,
                lobes,
                multiple,
            };
            eval::run(&args).map(Some)
        }
        Command::Check { graph } => check::run(&graph).map(Some),
        Command::Render(args) => render::run(&args).map(|()| None),
        Command::Merge(args) => merge::run(&args).map(|()| None),
        Command::Farm(cmd) => farm::run(&cmd).map(Some),
        Command::Plot(args) => plot::run(&args).map(|()| None),
        Command::Hair(cmd) => hair::run(&cmd),
        Command::Bench { what } => bench::run(what).map(Some),
    }
}

fn main() -> ExitCode {
    // tress-cpu's start-up guard refused an unfit CPU before main ran; calling it here also
    // links the guard into the binary.
    if !tress_cpu::supported() {
        return ExitCode::from(1);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(out) => {
            if let Some(text) = out {
                let mut stdout = std::io::stdout().lock();
                // A closed pipe (`| head`) is not an error worth a panic.
                let _ = stdout.write_all(text.as_bytes());
                let _ = stdout.flush();
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            // Every located error on its own line, each marked, so all of them are seen at once.
            for line in e.message.lines() {
                eprintln!("error: {line}");
            }
            ExitCode::from(2)
        }
    }
}
