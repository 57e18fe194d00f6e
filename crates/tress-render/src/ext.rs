//! The sibling crates' types the renderer uses, in one place.

pub use tress_hair::{Ellipsoid, StrandSet};
pub use tress_shading::dual::TableCache;
pub use tress_shading::material::{Material, ShadeSample, Shader};

pub use stand_in::{CompiledMaterial, ShadingContext};

/// Stand-in for `tress_graph::{CompiledMaterial, ShadingContext}` until tress-graph builds
/// against `tress_shading::material`.
mod stand_in {
    use glam::{Vec2, Vec3};
    use tress_shading::material::Material;

    /// Where a material is evaluated.
    #[derive(Clone, Copy, Debug)]
    pub struct ShadingContext {
        /// Strand id.
        pub strand: u32,
        /// Position along the strand, root 0 to tip 1.
        pub t: f32,
        /// Root UV.
        pub root_uv: Vec2,
        /// World position.
        pub position: Vec3,
    }

    /// A constant material.
    #[derive(Clone, Debug)]
    pub struct CompiledMaterial(pub Material);

    impl CompiledMaterial {
        /// Whether every point gets the same material.
        pub fn is_constant(&self) -> bool {
            true
        }
        /// The material at a point.
        pub fn material_at(&self, _ctx: &ShadingContext) -> Material {
            self.0
        }
        /// The material when constant.
        pub fn constant_material(&self) -> Option<&Material> {
            Some(&self.0)
        }
    }
}
