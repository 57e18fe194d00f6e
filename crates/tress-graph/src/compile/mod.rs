//! The compiler: constant folding and a flat per-point program.
//!
//! Everything that does not depend on the shading context is evaluated once at compile time
//! and written into a template [`Material`]. What remains is a `Vec<Op>` over a small register
//! file (every register is an RGB triple; floats are stored splatted) followed by a list of
//! patches writing registers into fields of a copy of the template. Per shading point that is
//! one match per op and per patch: no allocation, no hash lookup, no dynamic dispatch.
//!
//! [`CompiledMaterial::material_in`] runs the whole program in a caller-owned
//! [`MaterialScratch`] instead: its registers hold the constants and its material the template
//! from the start, and every point writes the same varying registers and slots, so nothing is
//! copied per point. That is the renderer's path, and it runs a program lowered further:
//! ops with constant operands specialised (`direct`: constants read from the instruction,
//! arithmetic on constants alone done once, `strand_info` read from the context), and, on
//! contexts with `t` and root UV in [0, 1], patches whose value range analysis (`range`)
//! proves inside the hard range written without their clamp, single-set ones from a slot
//! table. Every shortcut computes the same f32 operations, so results are bit-identical.
//!
//! The program is also split in a per-strand part (ops and patches that read only the strand
//! id and root UV) and a per-point part. A renderer that shades many points of one strand may
//! call [`CompiledMaterial::strand_values`] once per strand and
//! [`CompiledMaterial::material_at_with`] per point (bit-identical to `material_at`, which
//! stays the simple entry point); the values must come from the same compiled material.
//! Nothing in tress shades that way: the renderer's scratch path runs the whole program as
//! fast (3 M evaluations of the benchmark's ten-map graph, 16 points a strand: scratch
//! 0.25–0.30 s, split 0.27–0.31 s, `material_at` 0.36 s), so the split does not earn two
//! eager copies of every program. Its two parts are built on first use instead, and only
//! the benches, the profiling example and the tests that hold it bit-identical ask for them.
//!
//! The modules, bottom up: `program` (the instruction set and its interpreter), `patch`
//! (where a register goes in the material: fields, slots, clamps), `range` (value ranges of
//! registers, for the unclamped patches), `direct` (the scratch program's specialised ops),
//! `material` ([`CompiledMaterial`] and its evaluation entry points) and `lower` (the
//! compiler from a validated document to all of the above).

mod deep;
mod direct;
mod lower;
mod material;
mod patch;
mod program;
mod range;
#[cfg(test)]
mod tests;

pub use lower::{compile, compile_file};
pub use material::{CompiledMaterial, MaterialInput, MaterialScratch, StrandValues, Variation};

use glam::{Vec2, Vec3};

/// The shading context a graph may depend on (pinned by issue 4).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadingContext {
    /// Strand id (seeds per-strand randomness).
    pub strand: u32,
    /// Position along the strand: 0 at the root, 1 at the tip.
    pub t: f32,
    /// The strand's root UV on the scalp.
    pub root_uv: Vec2,
    /// World position of the shading point.
    pub position: Vec3,
}

/// Glint angles from `glint_noise` are rounded to this step (degrees) so that the dual
/// scattering table cache, keyed by lobe shape, holds a few dozen shapes instead of one per
/// strand; a 0.5° step is invisible next to glint widths of several degrees.
pub const GLINT_ANGLE_STEP_DEG: f32 = 0.5;
