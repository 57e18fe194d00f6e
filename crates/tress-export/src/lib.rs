//! Takes a tress look out of tress: a material graph exported as WGSL, GLSL 4.50 or a
//! MaterialX 1.39 document that other runtimes run.
//!
//! - [`Format::Wgsl`]: a self-contained module defining `tress_single` and `tress_multiple`,
//!   which return exactly what `tress eval --graph` returns in `p_r, p_g, p_b` (without and with
//!   `--multiple`) for the same row of the eval contract: the compiled graph program (every
//!   map), the AFC lobes, dual scattering with its tables baked as `const` arrays, and the
//!   physical model for physical graphs (`docs/export.md`).
//! - [`Format::Glsl`]: the same two functions for GLSL 4.50 (through naga's GLSL backend),
//!   functions only (no `#version`, no `main`).
//! - [`Format::Mtlx`]: physical graphs as the standard `chiang_hair_bsdf`; AFC graphs as a
//!   custom node definition `ND_tress_afc_hair` with its GLSL implementation and a node instance
//!   carrying the graph's constants and maps.
//!
//! No I/O here beyond [`export_file`] reading the graph; writing the output is the caller's.

mod glsl;
mod mtlx;
mod wgsl;

use std::path::Path;
use tress_graph::{CompiledMaterial, Document};

/// An export target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// WGSL module (`.wgsl`).
    Wgsl,
    /// GLSL 4.50 functions (`.glsl`).
    Glsl,
    /// MaterialX 1.39 document (`.mtlx`).
    Mtlx,
}

impl Format {
    /// Every format, in the order menus list them.
    pub const ALL: [Format; 3] = [Format::Wgsl, Format::Glsl, Format::Mtlx];

    /// The format named on the command line (`wgsl`, `glsl`, `mtlx`).
    pub fn from_name(name: &str) -> Result<Self, ExportError> {
        match name {
            "wgsl" => Ok(Format::Wgsl),
            "glsl" => Ok(Format::Glsl),
            "mtlx" => Ok(Format::Mtlx),
            other => Err(ExportError::UnknownFormat(other.to_string())),
        }
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Wgsl => "wgsl",
            Format::Glsl => "glsl",
            Format::Mtlx => "mtlx",
        }
    }

    /// The usual file extension (without the dot).
    pub fn extension(self) -> &'static str {
        self.name()
    }

    /// A label for menus.
    pub fn label(self) -> &'static str {
        match self {
            Format::Wgsl => "WGSL (real-time shader module)",
            Format::Glsl => "GLSL 4.50 (functions)",
            Format::Mtlx => "MaterialX 1.39 document",
        }
    }
}

/// Why an export failed: one clear message naming the place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ExportError {
    /// The format name is not one of `wgsl`, `glsl`, `mtlx`.
    UnknownFormat(String),
    /// The graph could not be read, parsed, validated or compiled (located diagnostics).
    Graph(String),
    /// A node or setting has no counterpart in the target format (the message names it).
    Unexportable(String),
    /// The shader compiler rejected the generated code (a bug in this crate).
    Internal(String),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExportError::UnknownFormat(s) => {
                write!(
                    f,
                    "unknown export format '{s}' (expected wgsl, glsl or mtlx)"
                )
            }
            ExportError::Graph(s) => write!(f, "{s}"),
            ExportError::Unexportable(s) => write!(f, "cannot export: {s}"),
            ExportError::Internal(s) => write!(f, "internal export error: {s}"),
        }
    }
}

impl std::error::Error for ExportError {}

/// What an export produces: the main file's text and companion files to write beside it
/// (file name, text): the MaterialX node's GLSL implementation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Output {
    /// The exported file.
    pub text: String,
    /// Files the main one refers to by name, to be written in the same folder.
    pub companions: Vec<(String, String)>,
}

/// The companion GLSL file name of a MaterialX export written as `output_name`.
pub fn companion_name(output_name: &str) -> String {
    let stem = output_name.strip_suffix(".mtlx").unwrap_or(output_name);
    format!("{stem}.tress_afc_hair.glsl")
}

/// Exports a compiled graph (`doc` is its document: node ids for messages, maps for
/// MaterialX); `output_name` is the file name the result will have (companions are named
/// after it).
pub fn export(
    compiled: &CompiledMaterial,
    doc: &Document,
    format: Format,
    output_name: &str,
) -> Result<Output, ExportError> {
    let text = |text| Output {
        text,
        companions: Vec::new(),
    };
    match format {
        Format::Wgsl => wgsl::generate(compiled, doc).map(text),
        Format::Glsl => glsl::generate(&wgsl::generate(compiled, doc)?).map(text),
        Format::Mtlx => mtlx::generate(compiled, doc, &companion_name(output_name)),
    }
}

/// Reads, validates and compiles a graph file and exports it (see [`export`]); errors carry the
/// file name and the line and column of the node concerned.
pub fn export_file(path: &Path, format: Format, output_name: &str) -> Result<Output, ExportError> {
    let origin = path.display().to_string();
    let graph_err =
        |d: tress_graph::Diagnostics| ExportError::Graph(d.to_string().trim_end().to_string());
    let compiled = tress_graph::compile_file(path).map_err(graph_err)?;
    let doc = tress_graph::load_file(path).map_err(graph_err)?;
    export(&compiled, &doc, format, output_name).map_err(|e| match e {
        ExportError::Unexportable(m) => ExportError::Unexportable(format!("{origin}: {m}")),
        other => other,
    })
}

/// Parses and validates WGSL with naga (what a WebGPU implementation does first): `Err` holds
/// naga's located message.
pub fn validate_wgsl(source: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(source))?;
    Ok(module)
}
