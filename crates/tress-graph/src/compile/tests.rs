//! Unit tests of the interpreter's helpers.

use super::program::{
    hsv_to_rgb, keyed_random, rgb_to_hsv, stream_key, value_noise, STREAM_GLINT_ANGLE,
    STREAM_GLINT_INTENSITY, STREAM_STRAND_RANDOM,
};
use glam::Vec3;
use tress_shading::hash::unit_random;

#[test]
fn hsv_round_trips() {
    for c in [
        Vec3::new(0.8, 0.3, 0.1),
        Vec3::new(0.1, 0.9, 0.4),
        Vec3::new(0.2, 0.3, 0.95),
        Vec3::new(0.5, 0.5, 0.5),
    ] {
        let (h, s, v) = rgb_to_hsv(c);
        let back = hsv_to_rgb(h, s, v);
        assert!((back - c).abs().max_element() < 1e-5, "{c} -> {back}");
    }
    // A 120° hue rotation turns red into green.
    let (h, s, v) = rgb_to_hsv(Vec3::new(1.0, 0.0, 0.0));
    let g = hsv_to_rgb(h + 1.0 / 3.0, s, v);
    assert!(
        (g - Vec3::new(0.0, 1.0, 0.0)).abs().max_element() < 1e-5,
        "{g}"
    );
}

#[test]
fn keyed_random_is_unit_random() {
    for seed in [0, 1, 3, 11, 0xffff_ffff] {
        for stream in [
            STREAM_STRAND_RANDOM,
            STREAM_GLINT_ANGLE,
            STREAM_GLINT_INTENSITY,
        ] {
            let key = stream_key(seed, stream);
            for strand in [0, 1, 2, 77, 1 << 20, 0xdead_beef, u32::MAX] {
                assert_eq!(
                    keyed_random(key, strand).to_bits(),
                    unit_random(strand, seed, stream).to_bits()
                );
            }
        }
    }
}

#[test]
fn value_noise_is_deterministic_and_in_range() {
    let mut seen_lo = 1.0f32;
    let mut seen_hi = 0.0f32;
    for k in 0..2000 {
        let p = Vec3::new(k as f32 * 0.137, k as f32 * 0.071, 0.3);
        let a = value_noise(p, 7, 3);
        assert_eq!(a, value_noise(p, 7, 3));
        assert!((0.0..1.0).contains(&a), "{a}");
        seen_lo = seen_lo.min(a);
        seen_hi = seen_hi.max(a);
    }
    assert!(
        seen_hi - seen_lo > 0.5,
        "noise barely varies: {seen_lo}..{seen_hi}"
    );
    assert_ne!(
        value_noise(Vec3::splat(0.5), 1, 1),
        value_noise(Vec3::splat(0.5), 2, 1)
    );
}
