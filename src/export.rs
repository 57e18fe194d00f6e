//! `tress export`: a material graph as WGSL, GLSL 4.50 or a MaterialX document (tress-export).

use crate::error::{CliError, CliResult};
use std::path::PathBuf;

/// Arguments of `tress export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// The graph file.
    pub graph: PathBuf,
    /// Output format: wgsl, glsl or mtlx.
    #[arg(long, value_name = "wgsl|glsl|mtlx")]
    pub format: String,
    /// Output file (written atomically; nothing is written on any error). A MaterialX export
    /// of an AFC graph also writes its GLSL implementation beside it (NAME.tress_afc_hair.glsl).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
}

/// Exports the graph; every failure is one message (exit 2) and leaves `output` untouched.
pub fn run(a: &ExportArgs) -> CliResult {
    let format = tress_export::Format::from_name(&a.format)
        .map_err(|e| CliError::new(format!("--format: {e}")))?;
    let name = a
        .output
        .file_name()
        .ok_or_else(|| CliError::new(format!("{}: not a file name", a.output.display())))?
        .to_string_lossy()
        .to_string();
    let out = tress_export::export_file(&a.graph, format, &name)
        .map_err(|e| CliError::new(e.to_string()))?;
    // Companions first: the main file appears only once everything it refers to is in place.
    let dir = a.output.parent().map(PathBuf::from).unwrap_or_default();
    for (file, text) in &out.companions {
        crate::plot::write_atomic(&dir.join(file), text.as_bytes())?;
    }
    crate::plot::write_atomic(&a.output, out.text.as_bytes())
}
