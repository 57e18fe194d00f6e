//! `tress check GRAPH.json`: every located error at once, or a summary of a good graph.

use crate::error::{CliError, CliResult};
use std::path::Path;

/// Validates and compiles the graph; returns the summary text for stdout.
pub fn run(path: &Path) -> CliResult<String> {
    let doc = tress_graph::load_file(path).map_err(|d| CliError::new(d.to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let compiled = tress_graph::compile(&doc, base).map_err(|d| CliError::new(d.to_string()))?;
    Ok(format!(
        "{}: ok\n{}\n",
        path.display(),
        compiled.summary().trim_end()
    ))
}
