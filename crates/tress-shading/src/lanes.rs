//! exp and ln over small arrays of f32 lanes, written so that the compiler vectorizes them
//! (plain loops, no libm calls, no branches the SIMD units cannot select).
//!
//! The polynomials are Cephes' `expf`/`logf` (S. L. Moshier), accurate to about 1 ulp; the
//! physical model needs ten exponentials and up to four logarithms per evaluation, and libm's
//! scalar calls were half of its cost.

const MAGIC: f32 = 12_582_912.0; // 1.5 · 2^23: adding it rounds to an integer.
const LOG2E: f32 = std::f32::consts::LOG2_E;
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
const EXP_MIN: f32 = -87.0;
const EXP_MAX: f32 = 88.0;
const SQRT_HALF: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// e^x per lane; 0 below −87 (where f32 leaves the normal range), clamped above 88.
#[inline(always)]
pub(crate) fn exp<const N: usize>(x: [f32; N]) -> [f32; N] {
    let mut out = [0.0f32; N];
    for l in 0..N {
        let xc = x[l].clamp(EXP_MIN, EXP_MAX);
        let t = xc * LOG2E + MAGIC;
        // The low bits of t hold round(x log2 e) as a two's complement integer.
        let n_int = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
        let n = t - MAGIC;
        let r = xc - n * LN2_HI - n * LN2_LO;
        let r2 = r * r;
        let mut p = 1.987_569_1e-4;
        p = p * r + 1.398_199_9e-3;
        p = p * r + 8.333_452e-3;
        p = p * r + 4.166_579_6e-2;
        p = p * r + 1.666_666_5e-1;
        p = p * r + 0.5;
        let e = p * r2 + r + 1.0;
        let scale = f32::from_bits(((n_int + 127) as u32) << 23);
        let v = e * scale;
        out[l] = if x[l] < EXP_MIN { 0.0 } else { v };
    }
    out
}

/// ln x per lane for positive, normal, finite x (the only inputs the model produces).
#[inline(always)]
pub(crate) fn ln<const N: usize>(x: [f32; N]) -> [f32; N] {
    let mut out = [0.0f32; N];
    for l in 0..N {
        let bits = x[l].to_bits();
        // x = m · 2^e with m in [0.5, 1).
        let e0 = ((bits >> 23) as i32 - 126) as f32;
        let m0 = f32::from_bits((bits & 0x007f_ffff) | 0x3f00_0000);
        let low = m0 < SQRT_HALF;
        let e = if low { e0 - 1.0 } else { e0 };
        let m = if low { m0 + m0 - 1.0 } else { m0 - 1.0 };
        let z = m * m;
        let mut y = 7.037_683_6e-2;
        y = y * m - 1.151_461e-1;
        y = y * m + 1.167_699_9e-1;
        y = y * m - 1.242_014_1e-1;
        y = y * m + 1.424_932_3e-1;
        y = y * m - 1.666_805_8e-1;
        y = y * m + 2.000_071_4e-1;
        y = y * m - 2.499_999_4e-1;
        y = y * m + 3.333_333e-1;
        y *= m * z;
        y += e * LN2_LO;
        y -= 0.5 * z;
        out[l] = m + y + e * LN2_HI;
    }
    out
}

/// x rounded to the nearest integer per lane, for |x| < 2^22.
#[inline(always)]
pub(crate) fn round<const N: usize>(x: [f32; N]) -> [f32; N] {
    let mut out = [0.0f32; N];
    for l in 0..N {
        out[l] = (x[l] + MAGIC) - MAGIC;
    }
    out
}

/// atan2(y, x) in [−π, π] (Cephes' `atanf` kernel after reduction to [0, tan π/8]), within
/// about 2e-7 rad of the exact angle; atan2(0, 0) = 0.
#[inline(always)]
pub(crate) fn atan2(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    const TAN_PI_8: f32 = 0.414_213_57;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    if den == 0.0 {
        return if x.is_sign_negative() {
            PI.copysign(y)
        } else {
            y
        };
    }
    // z = num/den in [0, 1]; above tan π/8 reduce with (z − 1)/(z + 1), in one division.
    let big = num > TAN_PI_8 * den;
    let t = if big {
        (num - den) / (num + den)
    } else {
        num / den
    };
    let t2 = t * t;
    let mut p = 8.053_744_5e-2;
    p = p * t2 - 1.387_768_5e-1;
    p = p * t2 + 1.997_771e-1;
    p = p * t2 - 3.333_295e-1;
    let mut a = p * t2 * t + t;
    if big {
        a += FRAC_PI_4;
    }
    if swap {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    a.copysign(y)
}

/// asin x for x in [−1, 1] (Cephes' `asinf`), within about 2e-7 rad of the exact angle.
#[inline(always)]
pub(crate) fn asin(x: f32) -> f32 {
    let a = x.abs().min(1.0);
    let far = a > 0.5;
    let (z, w) = if far {
        let z = 0.5 * (1.0 - a);
        (z, z.sqrt())
    } else {
        (a * a, a)
    };
    let mut p = 4.216_32e-2;
    p = p * z + 2.418_131_2e-2;
    p = p * z + 4.547_002_6e-2;
    p = p * z + 7.495_300_3e-2;
    p = p * z + 1.666_675_2e-1;
    let r = p * z * w + w;
    let r = if far {
        std::f32::consts::FRAC_PI_2 - 2.0 * r
    } else {
        r
    };
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f32, b: f64) -> f64 {
        ((a as f64) - b).abs() / b.abs()
    }

    #[test]
    fn exp_is_within_two_ulp_of_exact() {
        let mut worst = 0.0f64;
        let mut i = 0;
        while i < 200_000 {
            let x = -87.0 + 175.0 * (i as f32) / 200_000.0;
            let got = exp([x])[0];
            worst = worst.max(rel(got, (x as f64).exp()));
            i += 1;
        }
        assert!(worst < 2.5e-7, "exp relative error {worst}");
        assert_eq!(
            exp([0.0f32, -0.0, -100.0, f32::NEG_INFINITY]),
            [1.0, 1.0, 0.0, 0.0]
        );
        assert!(exp([200.0f32])[0].is_finite());
    }

    #[test]
    fn ln_is_within_two_ulp_of_exact() {
        let mut worst = 0.0f64;
        let mut x = 1e-30f32;
        while x < 1e30 {
            let got = ln([x])[0];
            let want = (x as f64).ln();
            let err = if want.abs() > 1e-3 {
                rel(got, want)
            } else {
                ((got as f64) - want).abs()
            };
            worst = worst.max(err);
            x *= 1.000_37;
        }
        assert!(worst < 2.5e-7, "ln error {worst}");
        assert_eq!(ln([1.0f32])[0], 0.0);
    }

    #[test]
    fn atan2_is_within_3e7_rad_of_exact() {
        let mut worst = 0.0f64;
        let n = 400;
        for i in 0..n {
            for j in 0..n {
                let y = -2.0 + 4.0 * i as f32 / (n - 1) as f32;
                let x = -2.0 + 4.0 * j as f32 / (n - 1) as f32;
                let got = atan2(y, x) as f64;
                let want = (y as f64).atan2(x as f64);
                worst = worst.max((got - want).abs());
            }
        }
        assert!(worst < 3e-7, "atan2 error {worst}");
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert_eq!(atan2(0.0, -1.0), std::f32::consts::PI);
        assert_eq!(atan2(1e-30, 1.0), 1e-30);
    }

    #[test]
    fn asin_is_within_3e7_rad_of_exact() {
        let mut worst = 0.0f64;
        let n = 100_000;
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f32 / n as f32;
            worst = worst.max((asin(x) as f64 - (x as f64).asin()).abs());
        }
        assert!(worst < 3e-7, "asin error {worst}");
        assert_eq!(asin(0.0), 0.0);
        assert_eq!(asin(1.0), std::f32::consts::FRAC_PI_2);
    }

    #[test]
    fn round_to_nearest() {
        assert_eq!(round([0.4f32, 0.6, -1.6, 2.5]), [0.0, 1.0, -2.0, 2.0]);
    }
}
