//! A tiny deterministic random stream (SplitMix64): one independent stream per (seed, strand),
//! so a strand's shape never depends on generation order or thread count.

use glam::Vec3;
// SplitMix64's finalizer, the same one the per-strand random numbers of shading use.
use tress_shading::hash::mix64;

/// A SplitMix64 random stream.
pub(crate) struct Rng(u64);

impl Rng {
    /// The stream for `seed` and `stream` (e.g. a strand index).
    pub(crate) fn new(seed: u64, stream: u64) -> Self {
        Rng(mix64(
            seed ^ mix64(stream.wrapping_add(0x5851_F42D_4C95_7F2D)),
        ))
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.0)
    }

    /// Uniform in [0, 1).
    pub(crate) fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Uniform in [-1, 1).
    pub(crate) fn signed(&mut self) -> f32 {
        self.f32() * 2.0 - 1.0
    }

    /// Uniform on the unit sphere.
    pub(crate) fn unit_vec(&mut self) -> Vec3 {
        let z = self.signed();
        let a = self.f32() * std::f32::consts::TAU;
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * a.cos(), r * a.sin(), z)
    }

    /// Approximately standard normal (sum of uniforms; cheap, bounded, good enough for shapes).
    pub(crate) fn gauss(&mut self) -> f32 {
        (self.f32() + self.f32() + self.f32() + self.f32() - 2.0) * 1.732_050_8
    }
}
