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
