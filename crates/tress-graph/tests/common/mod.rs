//! Shared helpers of the tress-graph integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use tress_graph::{compile, load_str, CompiledMaterial, Document};

/// The workspace root (graphs/ and tests/ live there).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Parses a document that must load.
pub fn doc(text: &str) -> Document {
    match load_str(text, "test.json") {
        Ok(d) => d,
        Err(e) => panic!("document does not load:\n{e}"),
    }
}

/// Parses and compiles a document that must compile (textures relative to `base`).
pub fn compiled_in(text: &str, base: &Path) -> CompiledMaterial {
    match compile(&doc(text), base) {
        Ok(c) => c,
        Err(e) => panic!("document does not compile:\n{e}"),
    }
}

/// Parses and compiles a document that must compile.
pub fn compiled(text: &str) -> CompiledMaterial {
    compiled_in(text, Path::new("."))
}

/// A document text from a list of node JSON objects.
pub fn graph(nodes: &[&str]) -> String {
    format!(
        "{{\"format\": \"tress-material\", \"version\": 1, \"name\": \"t\", \"nodes\": [{}]}}",
        nodes.join(",")
    )
}
