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

use crate::simd::{fused, F4, M4};

/// e^x per lane; 0 below −87 (where f32 leaves the normal range), clamped above 88; NaN
/// stays NaN.
#[inline(always)]
pub(crate) fn exp<const N: usize>(x: [f32; N]) -> [f32; N] {
    by_fours(x, 0.0, exp4)
}

/// `f` over an array of any length, four lanes at a time (the last group padded with `pad`).
#[inline(always)]
fn by_fours<const N: usize>(x: [f32; N], pad: f32, f: impl Fn(F4) -> F4) -> [f32; N] {
    let mut out = [0.0f32; N];
    let mut l = 0;
    while l < N {
        let mut chunk = [pad; 4];
        let n = (N - l).min(4);
        chunk[..n].copy_from_slice(&x[l..l + n]);
        let v = f(F4::from_array(chunk)).to_array();
        out[l..l + n].copy_from_slice(&v[..n]);
        l += 4;
    }
    out
}

/// e^x on four lanes (Cephes' `expf`). The polynomial goes by Estrin's scheme rather than
/// Horner's: the same terms in a shallower tree, since this sits on the critical path of
/// every shading function.
#[inline(always)]
pub(crate) fn exp4(x: F4) -> F4 {
    let c = F4::splat;
    // Only the top needs clamping: below −87 the result is masked to 0 at the end, whatever
    // the reduction made of it. min with the constant first lets a NaN lane pass through.
    let xc = c(EXP_MAX).min_or(x);
    let t = xc.mul_add(c(LOG2E), c(MAGIC));
    // The low bits of t hold round(x log2 e) as a two's complement integer.
    let n_int = t.bits_sub(c(MAGIC));
    let n = t.sub(c(MAGIC));
    let r = n.mul_add(c(-LN2_LO), n.mul_add(c(-LN2_HI), xc));
    let r2 = r.mul(r);
    let r4 = r2.mul(r2);
    let p01 = c(1.666_666_5e-1).mul_add(r, c(0.5));
    let p23 = c(8.333_452e-3).mul_add(r, c(4.166_579_6e-2));
    let p45 = c(1.987_569_1e-4).mul_add(r, c(1.398_199_9e-3));
    let p = p45.mul_add(r4, p23.mul_add(r2, p01));
    let e = p.mul_add(r2, r.add(c(1.0)));
    x.lt(c(EXP_MIN)).zero_or(e.mul(n_int.exp2()))
}

/// Below this exponent a Gaussian counts as 0 (e^−72 ≈ 5e-32 of its peak).
const GAUSS_MIN: f32 = -72.0;

/// e^x on four lanes for Gaussian exponents x ≤ 0, with values below e^−72 flushed to 0.
/// Multiplying such a tail by another small factor (a weight, a second Gaussian, the
/// projection) would give a subnormal float, and every subnormal result costs the CPU a
/// microcode assist of a hundred cycles or more; 5e-32 of a peak is far below anything an
/// image or a reference comparison can see.
#[inline(always)]
pub(crate) fn gauss4(x: F4) -> F4 {
    x.lt(F4::splat(GAUSS_MIN)).zero_or(exp4(x))
}

/// [`gauss4`] per channel of a [`glam::Vec3A`] (the fourth lane idle).
#[inline(always)]
pub(crate) fn gauss3(x: glam::Vec3A) -> glam::Vec3A {
    gauss4(F4::from_vec3a(x)).to_vec3a()
}

/// ln x per lane for positive, normal, finite x (the only inputs the model produces).
#[inline(always)]
pub(crate) fn ln<const N: usize>(x: [f32; N]) -> [f32; N] {
    by_fours(x, 1.0, ln4)
}

/// ln x on four lanes (Cephes' `logf`, its polynomial by Estrin's scheme) for positive,
/// normal, finite x.
#[inline(always)]
pub(crate) fn ln4(x: F4) -> F4 {
    let c = F4::splat;
    let (e0, m0) = x.frexp();
    let low = m0.lt(c(SQRT_HALF));
    let e = low.select(e0.sub(c(1.0)), e0);
    let m = low.select(m0.add(m0), m0).sub(c(1.0));
    let z = m.mul(m);
    let z2 = z.mul(z);
    let z4 = z2.mul(z2);
    // y = m (c0 + c1 m + … + c8 m⁸) in pairs.
    let p01 = c(-2.499_999_4e-1).mul_add(m, c(3.333_333e-1));
    let p23 = c(-1.666_805_8e-1).mul_add(m, c(2.000_071_4e-1));
    let p45 = c(-1.242_014_1e-1).mul_add(m, c(1.424_932_3e-1));
    let p67 = c(-1.151_461e-1).mul_add(m, c(1.167_699_9e-1));
    let lo = p23.mul_add(z, p01);
    let hi = p67.mul_add(z, p45);
    let p = c(7.037_683_6e-2).mul_add(z4, hi.mul_add(z2, lo));
    let y = p.mul(m).mul(z);
    let y = e.mul_add(c(LN2_LO), y);
    let y = c(-0.5).mul_add(z, y);
    e.mul_add(c(LN2_HI), m.add(y))
}

/// v^n per channel for n ≥ 0 as e^(n ln v): 0 where v ≤ 1e-30 or where n ln v ≤ `ln_floor`,
/// so that the result never comes out subnormal (subnormal floats are slow).
#[inline(always)]
pub(crate) fn pow3(v: glam::Vec3A, n: f32, ln_floor: f32) -> glam::Vec3A {
    let x = F4::from_vec3a(v);
    let positive = x.gt(F4::splat(1e-30));
    let arg = ln4(positive.select(x, F4::splat(1.0))).mul(F4::splat(n));
    let keep = positive.and(arg.gt(F4::splat(ln_floor)));
    keep.select(exp4(arg), F4::splat(0.0)).to_vec3a()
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
    atan2_lanes([y, 0.0, 0.0, 0.0], [x, 1.0, 1.0, 1.0])[0]
}

/// [`atan2`] per lane, branch free so that the lanes share one vector division.
#[inline(always)]
pub(crate) fn atan2_lanes(y: [f32; 4], x: [f32; 4]) -> [f32; 4] {
    atan2_4(F4::from_array(y), F4::from_array(x)).to_array()
}

/// atan2(y, x) on four lanes.
#[inline(always)]
pub(crate) fn atan2_4(y: F4, x: F4) -> F4 {
    // 0/0 (both inputs zero) becomes 0/1: the angle is then 0 or π by the sign of x.
    let zero = x.eq(F4::splat(0.0)).and(y.eq(F4::splat(0.0)));
    atan2_4_kernel(y, x, zero)
}

/// atan2(y, x) on four lanes where no lane has x = y = 0.
#[inline(always)]
pub(crate) fn atan2_4_nonzero(y: F4, x: F4) -> F4 {
    atan2_4_kernel(y, x, M4::none())
}

/// The shared body: `zero` marks lanes that are 0/0 (answered as 0/1).
#[inline(always)]
fn atan2_4_kernel(y: F4, x: F4, zero: M4) -> F4 {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    const TAN_PI_8: f32 = 0.414_213_57;
    let c = F4::splat;
    let (ax, ay) = (x.abs(), y.abs());
    let num = ax.min_or(ay);
    let den = ax.max_or(ay);
    // z = num/den in [0, 1]; above tan π/8 reduce with (z − 1)/(z + 1), in one division.
    let big = num.gt(c(TAN_PI_8).mul(den));
    let top = big.select(num.sub(den), num);
    let bottom = big.select(num.add(den), den);
    let t = top.div(zero.select(c(1.0), bottom));
    let t2 = t.mul(t);
    let t3 = t2.mul(t);
    let t4 = t2.mul(t2);
    // Estrin's scheme for the odd polynomial in t² (shallower than Horner's).
    let p01 = c(1.997_771e-1).mul_add(t2, c(-3.333_295e-1));
    let p23 = c(8.053_744_5e-2).mul_add(t2, c(-1.387_768_5e-1));
    let q = p23.mul_add(t4, p01).mul_add(t3, t);
    // The octant's offset and sign depend only on the comparisons, so they are ready long
    // before q: one add after the polynomial instead of three dependent selects.
    let swap = ay.gt(ax);
    let neg_x = x.sign_negative();
    let base = big.select(c(FRAC_PI_4), swap.select(c(FRAC_PI_2), c(0.0)));
    let base = neg_x.select(c(PI).sub(base), base);
    base.add(q.negate_if(swap.xor(neg_x))).copysign(y)
}

/// sin x for x in [0, π/2] (its Taylor series to x¹¹: within 2e-7 relative of the exact value,
/// so it stays precise where sin x vanishes).
#[inline(always)]
pub(crate) fn sin_quadrant(x: f32) -> f32 {
    // Estrin's scheme: x + x³ (s3 + s5 x² + x⁴ (s7 + s9 x²) + s11 x⁸).
    let x2 = x * x;
    let x4 = x2 * x2;
    let p35 = fused(8.333_333e-3, x2, -1.666_666_7e-1); // 1/5!, −1/3!
    let p79 = fused(2.755_731_9e-6, x2, -1.984_127e-4); // 1/9!, −1/7!
    let p = fused(x4 * x4, -2.505_210_8e-8, fused(x4, p79, p35)); // −1/11!
    fused(p, x2 * x, x)
}

/// asin x on four lanes for x in [−1, 1] (Cephes' `asinf`, its polynomial by Estrin's
/// scheme), within about 2e-7 rad of the exact angle.
#[inline(always)]
pub(crate) fn asin4(x: F4) -> F4 {
    let c = F4::splat;
    let a = x.abs().min_or(c(1.0));
    let far = a.gt(c(0.5));
    let zf = c(-0.5).mul_add(a, c(0.5));
    let z = far.select(zf, a.mul(a));
    let w = far.select(zf.sqrt(), a);
    let z2 = z.mul(z);
    let p01 = c(7.495_300_3e-2).mul_add(z, c(1.666_675_2e-1));
    let p23 = c(2.418_131_2e-2).mul_add(z, c(4.547_002_6e-2));
    let p = c(4.216_32e-2).mul_add(z2.mul(z2), p23.mul_add(z2, p01));
    let r = p.mul(z).mul_add(w, w);
    let r = far.select(c(std::f32::consts::FRAC_PI_2).sub(r.add(r)), r);
    r.copysign(x)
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
    fn atan2_lanes_agree_with_the_exact_angle_at_the_signed_zeros() {
        let cases = [
            ([0.0f32, -0.0, 1.0, -1.0], [0.0f32, -0.0, -0.0, 0.0]),
            (
                [0.0f32, -0.0, 3.0, f32::MIN_POSITIVE],
                [-2.0f32, 5.0, -0.5, -1.0],
            ),
        ];
        for (ys, xs) in cases {
            let got = atan2_lanes(ys, xs);
            for l in 0..4 {
                let want = (ys[l] as f64).atan2(xs[l] as f64) as f32;
                assert!((got[l] - want).abs() < 3e-7, "atan2({}, {})", ys[l], xs[l]);
                assert_eq!(got[l].is_sign_negative(), want.is_sign_negative());
            }
        }
    }

    #[test]
    fn sin_quadrant_is_within_2e7_relative_of_exact() {
        let n = 100_000;
        for i in 0..=n {
            let x = std::f32::consts::FRAC_PI_2 * i as f32 / n as f32;
            let got = sin_quadrant(x) as f64;
            let want = (x as f64).sin();
            assert!(
                (got - want).abs() <= 2e-7 * want,
                "sin({x}) = {got} vs {want}"
            );
        }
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
