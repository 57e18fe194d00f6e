//! The command line's one error type: a message for stderr and the exit code 2.

use std::fmt;

/// A failure reported to the user: printed once on stderr, exit code 2, nothing on stdout.
#[derive(Debug)]
pub struct CliError {
    /// The full, located message (file, line/column, field or node where known).
    pub message: String,
}

impl CliError {
    /// An error with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Result of a command.
pub type CliResult<T = ()> = Result<T, CliError>;

/// Reads a whole text file of at most `limit_bytes` (see `tress_io::limits`), naming it when
/// it cannot be read; devices, FIFOs and directories are refused before reading.
pub fn read_text(path: &std::path::Path, limit_bytes: u64) -> CliResult<String> {
    tress_io::read_text_bounded(path, limit_bytes)
        .map_err(|e| CliError::new(format!("{}: {e}", path.display())))
}

/// Reads a whole file of at most `limit_bytes`, naming it when it cannot be read.
pub fn read_bytes(path: &std::path::Path, limit_bytes: u64) -> CliResult<Vec<u8>> {
    tress_io::read_bounded(path, limit_bytes)
        .map_err(|e| CliError::new(format!("{}: {e}", path.display())))
}

/// Refuses an output path that names one of the inputs (`render g.json -o g.json` would
/// replace the graph with the image).
pub fn refuse_output_over_input<'a>(
    output: &std::path::Path,
    inputs: impl IntoIterator<Item = (&'a str, &'a std::path::Path)>,
) -> CliResult {
    for (what, input) in inputs {
        if tress_io::same_file(output, input) {
            return Err(CliError::new(format!(
                "{}: the output is the {what} ({}); it would be overwritten — choose another -o",
                output.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// The Levenshtein distance between two short names, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate closest to `name`, if any is reasonably close.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= (c.len().max(name.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}
