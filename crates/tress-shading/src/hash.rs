//! Deterministic per-strand random numbers: the same (strand, seed) always gives the same value,
//! on every platform and thread count, so renders are reproducible.

/// Mixes a 64-bit value into a well distributed 64-bit hash (SplitMix64 finalizer).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform value in [0, 1) from a strand id, a seed and a stream tag (different tags give
/// independent values for the same strand).
#[inline]
pub fn unit_random(strand: u32, seed: u32, stream: u32) -> f32 {
    let key = (u64::from(seed) << 32 | u64::from(strand)) ^ mix64(u64::from(stream));
    // 24 high bits fill an f32 mantissa exactly, so the result is < 1.
    (mix64(key) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// `n` pairs of unit directions spread uniformly over the sphere, the same for the same seed:
/// the one direction set the benchmarks (`tress bench shading`, the criterion benches) and the
/// profiling examples evaluate.
pub fn direction_pairs(n: usize, seed: u32) -> Vec<(glam::Vec3, glam::Vec3)> {
    let dir = |k: u32, stream: u32| {
        let z = 2.0 * unit_random(k, seed, stream) - 1.0;
        let phi = std::f32::consts::TAU * unit_random(k, seed, stream + 1);
        let s = (1.0 - z * z).max(0.0).sqrt();
        glam::Vec3::new(s * phi.cos(), s * phi.sin(), z)
    };
    (0..n as u32)
        .map(|k| (dir(k, 0xd1), dir(k, 0xd3)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::direction_pairs;

    #[test]
    fn direction_pairs_are_unit_spread_and_reproducible() {
        let p = direction_pairs(4096, 7);
        assert_eq!(p, direction_pairs(4096, 7));
        assert_ne!(p, direction_pairs(4096, 8));
        let mut mean = glam::Vec3::ZERO;
        for &(a, b) in &p {
            assert!((a.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
            mean += a + b;
        }
        // Uniform on the sphere: the mean of 8192 directions is within a few 1/sqrt(3 n) of 0.
        assert!((mean / 8192.0).length() < 0.04, "{mean}");
    }
}
