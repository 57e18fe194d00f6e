//! Small numeric helpers the crates above share.

/// `x.floor()` without the libm call the x86-64 baseline makes for it (it has no SSE4.1
/// `roundss`); exact for |x| < 2³¹, which every caller's range (texels, noise lattice cells,
/// deep opacity map layers, pixel rows) stays far below.
#[inline(always)]
pub fn fast_floor(x: f32) -> f32 {
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::fast_floor;

    #[test]
    fn fast_floor_is_floor() {
        for x in [
            -3.5f32,
            -3.0,
            -0.5,
            -1e-7,
            -0.0,
            0.0,
            1e-7,
            0.5,
            1.0,
            2.999_999_8,
            1e6 + 0.5,
            -1e6 - 0.5,
            2.1e9,
            -2.1e9,
        ] {
            assert_eq!(fast_floor(x), x.floor(), "{x}");
        }
    }
}
