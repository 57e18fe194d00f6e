//! Material graphs for tress: the document model (a versioned JSON format), the node registry
//! (the vocabulary as data), validation with located errors, and a compiler to a compact
//! per-point program producing `tress_shading::material::Material` values.
//!
//! ```text
//! load_file / load_str ──► Document ──► validate (every error at once)
//!                                   └─► compile ──► CompiledMaterial ──► material_at(ctx)
//!                                                                   └─► material_in(scratch, ctx)
//! ```
//!
//! `material_in` is the renderer's path: the same material, evaluated in a reusable
//! `MaterialScratch` without per-point copies.
//!
//! No UI and no threads here; the editor and the renderer build on this API.

mod compile;
mod diag;
mod doc;
pub mod registry;
mod texture;
mod validate;
mod warn;

pub use compile::view::{LobeSet, PatchField, ProgramMath, ProgramOp, ProgramPatch, ProgramView};
pub use compile::{
    compile, compile_file, CompiledMaterial, MaterialInput, MaterialScratch, ShadingContext,
    StrandValues, Variation, GLINT_ANGLE_STEP_DEG,
};
pub use diag::{Diagnostic, Diagnostics};
pub use doc::{
    load_file, load_str, migrate, Document, InputValue, Migration, NodeDoc, CURRENT_VERSION,
    FORMAT_TAG, MIGRATIONS, OLDEST_VERSION,
};
pub use registry::{DefaultValue, InputDef, LobeKind, NodeType, OutputDef, PortType, Unit};
pub use texture::{Texture, Wrap};
pub use validate::validate;
pub use warn::warnings;
