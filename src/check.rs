//! `tress check GRAPH.json`: every located error at once, or a summary of a good graph.

use crate::error::CliResult;
use std::path::Path;

/// Validates and compiles the graph; returns the summary text for stdout.
pub fn run(path: &Path) -> CliResult<String> {
    let compiled = crate::eval::compile_graph(path)?;
    Ok(format!(
        "{}: ok\n{}\n",
        path.display(),
        compiled.summary().trim_end()
    ))
}
