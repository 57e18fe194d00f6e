//! MaterialX 1.39 (placeholder until the generator lands).

use crate::ExportError;
use tress_graph::{CompiledMaterial, Document};

/// The MaterialX document of a compiled graph.
pub fn generate(_compiled: &CompiledMaterial, _doc: &Document) -> Result<String, ExportError> {
    Err(ExportError::Unexportable("MaterialX export is not implemented yet".into()))
}
