//! `tress check GRAPH.json`: every located error at once, or a summary of a good graph.

use crate::error::CliResult;
use std::path::Path;

/// Validates and compiles the graph; returns the summary text for stdout.
pub fn run(path: &Path) -> CliResult<String> {
    let compiled = crate::eval::compile_graph(path)?;
    print_graph_warnings(path);
    Ok(format!(
        "{}: ok\n{}\n",
        path.display(),
        compiled.summary().trim_end()
    ))
}

/// Prints a graph file's warnings (see `tress_graph::warnings`) on stderr, located like its
/// errors; they change neither the output nor the exit code.
pub fn print_graph_warnings(path: &Path) {
    let Ok(text) = tress_io::read_text_bounded(path, tress_io::limits::GRAPH_BYTES) else {
        return;
    };
    let origin = path.display().to_string();
    if let Ok(doc) = tress_graph::load_str(&text, &origin) {
        let warnings = tress_graph::Diagnostics(tress_graph::warnings(&doc));
        for w in warnings.with_origin(&origin).locate_in(&text).0 {
            eprintln!("{w}");
        }
    }
}

/// Prints the warnings of an AFC parameter file (a reversed glint range) on stderr.
pub fn print_afc_warnings(path: &Path, m: &tress_shading::dual::AfcMaterial) {
    let g = &m.single.glints;
    if g.angle_min > g.angle_max {
        eprintln!(
            "{}: glints: warning: reversed glint range: angle_min {} > angle_max {} (the angles \
             are drawn from [{}, {}], as if the two were swapped)",
            path.display(),
            g.angle_min,
            g.angle_max,
            g.angle_max,
            g.angle_min
        );
    }
}
