//! The sibling crates' types the renderer uses, in one place.

pub use tress_graph::{CompiledMaterial, MaterialScratch, ShadingContext};
pub use tress_hair::{Ellipsoid, StrandSet};
pub use tress_shading::dual::{ForwardScatter, SurfaceShadow, TableCache};
pub use tress_shading::material::{ShadeSample, Shader};
