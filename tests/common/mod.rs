//! Helpers shared by the command-line integration tests: run `tress`, read CSVs, compare.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The project root (where `tests/`, `graphs/` live).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A test data file: the CLI's own under `tests/data`, else the shared reference numbers kept
/// once, with the shading crate's tests, under `crates/tress-shading/tests/data`.
pub fn data(rel: &str) -> PathBuf {
    let own = root().join("tests/data").join(rel);
    if own.exists() {
        own
    } else {
        root().join("crates/tress-shading/tests/data").join(rel)
    }
}

/// Runs the `tress` binary with `args`.
pub fn tress(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tress"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the tress binary runs")
}

/// Runs `tress`, asserts success and returns stdout.
pub fn tress_ok(args: &[&str]) -> String {
    let out = tress(args);
    assert!(
        out.status.success(),
        "tress {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

/// Asserts `tress` failed with exit code 2, printed nothing on stdout, and returns stderr.
pub fn tress_err(args: &[&str]) -> String {
    let out = tress(args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "tress {args:?} should exit 2; stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty(), "tress {args:?} printed on stdout");
    let err = String::from_utf8(out.stderr).expect("stderr is UTF-8");
    assert!(!err.contains("panicked"), "tress {args:?} panicked: {err}");
    err
}

/// `tress eval MODEL PARAMS --input DIRS FLAGS…` (MODEL is `--physical`, `--afc` or `--graph`):
/// its stdout, after asserting success.
pub fn eval_text(model: &str, params: &Path, dirs: &Path, flags: &[&str]) -> String {
    let (p, d) = (params.to_str().unwrap(), dirs.to_str().unwrap());
    let mut args = vec!["eval", model, p, "--input", d];
    args.extend_from_slice(flags);
    tress_ok(&args)
}

/// A CSV table as rows of named columns.
pub fn parse_csv(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect()
}

/// Reads a CSV file into rows.
pub fn read_csv(path: &Path) -> Vec<HashMap<String, String>> {
    parse_csv(&std::fs::read_to_string(path).expect("the CSV exists"))
}

/// Largest relative error of `cols` between two tables, the denominator floored at 1e-6 of the
/// expected table's largest value (the check-contract rule).
pub fn worst_relative_error(
    got: &[HashMap<String, String>],
    expected: &[HashMap<String, String>],
    cols: &[&str],
) -> f64 {
    assert_eq!(got.len(), expected.len(), "row count");
    let v = |r: &HashMap<String, String>, c: &str| -> f64 {
        r.get(c)
            .unwrap_or_else(|| panic!("missing column {c}"))
            .parse()
            .expect("a number")
    };
    let big = expected
        .iter()
        .flat_map(|r| cols.iter().map(move |c| v(r, c).abs()))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut worst = 0.0f64;
    for (a, b) in got.iter().zip(expected) {
        for c in cols {
            let (x, y) = (v(a, c), v(b, c));
            let err = (x - y).abs() / y.abs().max(1e-6 * big);
            assert!(err.is_finite(), "non-finite value in {c}");
            worst = worst.max(err);
        }
    }
    worst
}

/// Writes `text` to a fresh file in a temporary directory unique to `name`.
pub fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tress-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temp file");
    path
}
