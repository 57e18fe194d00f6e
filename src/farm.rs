//! `tress farm`: splits a render into independent tasks (one per frame, or per band of a
//! frame) for a render farm: a Slurm batch script (`farm slurm`) or one shell command per
//! task for any other queue (`farm commands`).

use crate::error::{CliError, CliResult};
use crate::render::{insert_before_extension, prepare, shell_quote, Format, Job, RenderArgs};
use clap::{Args, Subcommand, ValueEnum};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `tress farm` subcommands.
#[derive(Subcommand)]
pub enum FarmCommand {
    /// Print a Slurm batch script: a job array of one task per frame (or band), and for bands
    /// a merge job that runs after the array (submit it with `sbatch`).
    Slurm(FarmArgs),
    /// Print one shell command per task, for any other queue (OpenCue, Deadline, GNU parallel).
    Commands {
        /// The render and how to split it.
        #[command(flatten)]
        farm: FarmArgs,
        /// Which commands: the render tasks, or (with --tiles) the merges that follow them.
        #[arg(long, value_enum, default_value = "render")]
        stage: Stage,
    },
}

/// The two stages of a tiled farm render.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Stage {
    /// One command per frame, or per band of a frame.
    Render,
    /// One `tress merge` per frame, after every band of it is rendered.
    Merge,
}

/// Options of `tress farm slurm` and `tress farm commands`.
#[derive(Args)]
pub struct FarmArgs {
    /// What to render: the arguments of `tress render` (with `--frames` for a subset).
    #[command(flatten)]
    pub render: RenderArgs,
    /// Split every frame into N horizontal bands, one task each, merged after (EXR only).
    #[arg(long, value_name = "N")]
    pub tiles: Option<u32>,
    /// Cores per task (`--cpus-per-task`; the task renders with as many threads).
    #[arg(long, default_value_t = 4)]
    pub cpus: u32,
    /// Slurm partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm time limit per task (e.g. 0:30:00).
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// Slurm job name (default: tress-<graph file stem>).
    #[arg(long)]
    pub job_name: Option<String>,
    /// The tress binary the tasks run (default: this one).
    #[arg(long, value_name = "PATH")]
    pub tress: Option<PathBuf>,
}

/// A checked farm render: the job and how it is split.
struct Plan {
    job: Job,
    /// Bands per frame (1: whole frames).
    tiles: Option<u32>,
    tress: String,
    dir: String,
    /// The render arguments every task shares, quoted.
    args: String,
    /// Memory to ask per render task and per merge task, MiB.
    mem_mib: u64,
    merge_mib: u64,
}

/// MiB to ask for `bytes` estimated: a quarter more, rounded up to 64 MiB.
fn ask_mib(bytes: u64) -> u64 {
    (bytes + bytes / 4).div_ceil(64 << 20) * 64
}

fn plan(f: &FarmArgs) -> CliResult<Plan> {
    let r = &f.render;
    if r.tile.is_some() {
        return Err(CliError::new(
            "--tile renders one band; a farm splits frames into bands with --tiles N",
        ));
    }
    if f.cpus == 0 || f.cpus as usize > tress_render::MAX_THREADS {
        return Err(CliError::new(format!(
            "--cpus {}: must be in 1..={}",
            f.cpus,
            tress_render::MAX_THREADS
        )));
    }
    if let Some(n) = f.tiles {
        if crate::render::output_format(&r.output)? != Format::Exr {
            return Err(CliError::new(format!(
                "--tiles {n}: bands are written and merged as EXR; {} is not .exr",
                r.output.display()
            )));
        }
        if n == 0 || n > r.view.size.1 {
            return Err(CliError::new(format!(
                "--tiles {n}: must be in 1..={} (the image's rows)",
                r.view.size.1
            )));
        }
    }
    let job = prepare(r)?;
    let tress = match &f.tress {
        Some(p) => p.clone(),
        None => std::env::current_exe()
            .map_err(|e| CliError::new(format!("cannot locate the tress binary: {e}")))?,
    };
    let dir = std::env::current_dir()
        .map_err(|e| CliError::new(format!("cannot read the working directory: {e}")))?;
    let settings = tress_render::RenderSettings {
        threads: f.cpus as usize,
        ..job.settings
    };
    let mem = tress_render::memory_estimate(
        job.strands.strand_count(),
        job.strands.points.len(),
        job.scene.lights.len(),
        &settings,
    );
    // A merge holds every band and the whole image, and the writer's copy of it.
    let pixels = u64::from(settings.width) * u64::from(settings.height);
    let merge = (48 << 20) + pixels * (8 * 12 + 8) * 4;
    let args = job
        .args
        .iter()
        .map(|w| shell_quote(w))
        .collect::<Vec<_>>()
        .join(" ");
    Ok(Plan {
        job,
        tiles: f.tiles,
        tress: shell_quote(&tress.display().to_string()),
        dir: shell_quote(&dir.display().to_string()),
        args,
        mem_mib: ask_mib(mem),
        merge_mib: ask_mib(merge),
    })
}

impl Plan {
    /// The band file of band `k` (a shell word, or with `k` = None the `${tile}` variable).
    fn tile_word(&self, k: Option<u32>) -> String {
        let marker = "@TILE@";
        let p = insert_before_extension(&self.job.pattern, &format!(".tile{marker}"));
        let s = p.display().to_string();
        let (a, b) = s.split_once(marker).expect("the marker was inserted");
        match k {
            Some(k) => shell_quote(&format!("{a}{k}{b}")),
            None => format!("{}\"${{tile}}\"{}", shell_quote(a), shell_quote(b)),
        }
    }

    fn output_word(&self) -> String {
        shell_quote(&self.job.pattern.display().to_string())
    }

    /// The render command of one task.
    fn render_command(&self, frame: &str, tile: Option<(String, String)>, threads: &str) -> String {
        let mut c = format!("{} render {} --frames {frame}", self.tress, self.args);
        match tile {
            Some((k, out)) => {
                let n = self.tiles.unwrap_or(1);
                let _ = write!(c, " --tile {k}/{n} --threads {threads} --quiet -o {out}");
            }
            None => {
                let _ = write!(c, " --threads {threads} --quiet -o {}", self.output_word());
            }
        }
        c
    }

    /// The merge command of one frame.
    fn merge_command(&self, frame: &str) -> String {
        let n = self.tiles.unwrap_or(1);
        let tiles: Vec<String> = (1..=n).map(|k| self.tile_word(Some(k))).collect();
        format!(
            "{} merge {} --frame {frame} -o {}",
            self.tress,
            tiles.join(" "),
            self.output_word()
        )
    }
}

/// `tress farm commands`: one line per task, each runnable on its own from any directory.
fn commands(p: &Plan, stage: Stage) -> CliResult<String> {
    let mut out = String::new();
    let threads = p.job.settings.threads.to_string();
    match (stage, p.tiles) {
        (Stage::Render, None) => {
            for f in &p.job.frames {
                let c = p.render_command(&f.to_string(), None, &threads);
                let _ = writeln!(out, "cd {} && {c}", p.dir);
            }
        }
        (Stage::Render, Some(n)) => {
            for f in &p.job.frames {
                for k in 1..=n {
                    let c = p.render_command(
                        &f.to_string(),
                        Some((k.to_string(), p.tile_word(Some(k)))),
                        &threads,
                    );
                    let _ = writeln!(out, "cd {} && {c}", p.dir);
                }
            }
        }
        (Stage::Merge, Some(_)) => {
            for f in &p.job.frames {
                let _ = writeln!(out, "cd {} && {}", p.dir, p.merge_command(&f.to_string()));
            }
        }
        (Stage::Merge, None) => {
            return Err(CliError::new(
                "--stage merge: only a render split with --tiles N has a merge step",
            ))
        }
    }
    Ok(out)
}

/// `tress farm slurm`: the batch script.
fn slurm(p: &Plan, f: &FarmArgs) -> String {
    let frames = &p.job.frames;
    let n = p.tiles.unwrap_or(1);
    let tasks = frames.len() as u64 * u64::from(n);
    let name = f.job_name.clone().unwrap_or_else(|| {
        let stem = Path::new(&f.render.graph)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        format!("tress-{stem}")
    });
    let name: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut s = String::new();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(s, "#SBATCH --job-name={name}");
    let _ = writeln!(s, "#SBATCH --array=0-{}", tasks - 1);
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", f.cpus);
    let _ = writeln!(s, "#SBATCH --mem={}M", p.mem_mib);
    let _ = writeln!(s, "#SBATCH --chdir={}", p.dir.trim_matches('\''));
    let _ = writeln!(s, "#SBATCH --output={name}-%A_%a.log");
    if let Some(part) = &f.partition {
        let _ = writeln!(s, "#SBATCH --partition={part}");
    }
    if let Some(t) = &f.time {
        let _ = writeln!(s, "#SBATCH --time={t}");
    }
    let what = if p.tiles.is_some() {
        format!("{} frame(s) x {n} band(s)", frames.len())
    } else {
        format!("{} frame(s)", frames.len())
    };
    let _ = writeln!(
        s,
        "# Written by `tress farm slurm`: {tasks} independent task(s), {what}. Every task\n\
         # reads only the graph, hair and scene files and writes only its own image, so the\n\
         # tasks run in any order on any nodes; each output is byte-identical to the same\n\
         # frame (or band) rendered on one machine. --mem is tress's own estimate of a task's\n\
         # peak (strands, shadow maps, tiles in flight, images) plus a quarter."
    );
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "cd {}", p.dir);
    let _ = writeln!(s, "TRESS={}", p.tress);
    let list: Vec<String> = frames.iter().map(u32::to_string).collect();
    let _ = writeln!(s, "FRAMES=({})", list.join(" "));
    let _ = writeln!(s, "TILES={n}");
    let _ = writeln!(s, "i=$SLURM_ARRAY_TASK_ID");
    let threads = "\"$SLURM_CPUS_PER_TASK\"";
    if p.tiles.is_some() {
        let _ = writeln!(
            s,
            "if [ \"${{TRESS_FARM_STAGE:-render}}\" = merge ]; then\n\
             \x20 # The merge job (one task per frame): joins the frame's bands.\n\
             \x20 frame=${{FRAMES[i]}}\n\
             \x20 exec {}\n\
             fi",
            p.merge_command("\"$frame\"")
                .replacen(&p.tress, "\"$TRESS\"", 1)
        );
        let _ = writeln!(
            s,
            "# The first task submits the merges, to start once every task of this array\n\
             # succeeded (a requeued task does not submit them twice).\n\
             if [ \"$i\" -eq 0 ] && [ \"${{SLURM_RESTART_COUNT:-0}}\" -eq 0 ]; then\n\
             \x20 sbatch --job-name={name}-merge --dependency=afterok:\"$SLURM_ARRAY_JOB_ID\" \\\n\
             \x20   --array=0-{} --cpus-per-task=1 --mem={}M --output={name}-merge-%A_%a.log \\\n\
             \x20   --export=ALL,TRESS_FARM_STAGE=merge \"$0\"\n\
             fi",
            frames.len() - 1,
            p.merge_mib
        );
        let _ = writeln!(s, "frame=${{FRAMES[i / TILES]}}");
        let _ = writeln!(s, "tile=$(( i % TILES + 1 ))");
        let c = p.render_command(
            "\"$frame\"",
            Some(("\"$tile\"".into(), p.tile_word(None))),
            threads,
        );
        let _ = writeln!(s, "exec {}", c.replacen(&p.tress, "\"$TRESS\"", 1));
    } else {
        let _ = writeln!(s, "frame=${{FRAMES[i]}}");
        let c = p.render_command("\"$frame\"", None, threads);
        let _ = writeln!(s, "exec {}", c.replacen(&p.tress, "\"$TRESS\"", 1));
    }
    s
}

/// Runs `tress farm`: prints the script or the commands.
pub fn run(cmd: &FarmCommand) -> CliResult<String> {
    match cmd {
        FarmCommand::Slurm(f) => {
            let p = plan(f)?;
            Ok(slurm(&p, f))
        }
        FarmCommand::Commands { farm, stage } => {
            let mut f = plan(farm)?;
            // Another queue gives a task what it asked for: --cpus threads.
            f.job.settings.threads = farm.cpus as usize;
            commands(&f, *stage)
        }
    }
}
