//! Four f32 lanes in one SSE register, for the transcendental kernels of [`crate::lanes`].
//!
//! LLVM's auto-vectorizer splits small fixed-size lane loops unevenly (two lanes in a
//! vector, the rest scalar, with selects spelled out as and/andnot/or), which cost the AFC
//! function a third of its time. Written against SSE2, the x86-64 baseline, every lane
//! operation is one instruction. Other targets get the same operations lane by lane; each
//! operation rounds exactly as its SSE counterpart, so the results are identical everywhere.

#[cfg(target_arch = "x86_64")]
mod sse {
    use std::arch::x86_64::*;

    /// Four f32 lanes.
    #[derive(Clone, Copy)]
    pub(crate) struct F4(__m128);

    /// A per-lane mask (all ones or all zeros), as produced by the comparisons.
    #[derive(Clone, Copy)]
    pub(crate) struct M4(__m128);

    // SAFETY (every block below): SSE and SSE2 are part of the x86-64 baseline, so these
    // intrinsics are always available; loads and stores go through arrays of the right size.
    impl F4 {
        #[inline(always)]
        pub(crate) fn splat(v: f32) -> F4 {
            F4(unsafe { _mm_set1_ps(v) })
        }
        /// From four lanes built in registers (an array that went through memory would be
        /// written by four scalar stores and read by one vector load, which cannot forward).
        #[inline(always)]
        pub(crate) fn new(a: f32, b: f32, c: f32, d: f32) -> F4 {
            F4(unsafe { _mm_setr_ps(a, b, c, d) })
        }
        #[inline(always)]
        pub(crate) fn from_array(a: [f32; 4]) -> F4 {
            F4::new(a[0], a[1], a[2], a[3])
        }
        /// The three channels of a Vec3A (already an SSE register) and its idle fourth lane.
        #[inline(always)]
        pub(crate) fn from_vec3a(v: glam::Vec3A) -> F4 {
            F4(v.into())
        }
        /// The first three lanes.
        #[inline(always)]
        pub(crate) fn to_vec3a(self) -> glam::Vec3A {
            self.0.into()
        }
        #[inline(always)]
        pub(crate) fn to_array(self) -> [f32; 4] {
            let mut out = [0.0f32; 4];
            unsafe { _mm_storeu_ps(out.as_mut_ptr(), self.0) };
            out
        }
        #[inline(always)]
        pub(crate) fn add(self, o: F4) -> F4 {
            F4(unsafe { _mm_add_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub(crate) fn sub(self, o: F4) -> F4 {
            F4(unsafe { _mm_sub_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub(crate) fn mul(self, o: F4) -> F4 {
            F4(unsafe { _mm_mul_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub(crate) fn div(self, o: F4) -> F4 {
            F4(unsafe { _mm_div_ps(self.0, o.0) })
        }
        /// self·a + b, fused (one rounding) where the CPU has FMA.
        #[inline(always)]
        pub(crate) fn mul_add(self, a: F4, b: F4) -> F4 {
            #[cfg(target_feature = "fma")]
            return F4(unsafe { _mm_fmadd_ps(self.0, a.0, b.0) });
            #[cfg(not(target_feature = "fma"))]
            return self.mul(a).add(b);
        }
        #[inline(always)]
        pub(crate) fn sqrt(self) -> F4 {
            F4(unsafe { _mm_sqrt_ps(self.0) })
        }
        /// Lane-wise `if self > o { self } else { o }`: a NaN in `self` gives `o`, a NaN in
        /// `o` gives NaN.
        #[inline(always)]
        pub(crate) fn max_or(self, o: F4) -> F4 {
            F4(unsafe { _mm_max_ps(self.0, o.0) })
        }
        /// Lane-wise `if self < o { self } else { o }`.
        #[inline(always)]
        pub(crate) fn min_or(self, o: F4) -> F4 {
            F4(unsafe { _mm_min_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub(crate) fn abs(self) -> F4 {
            F4(unsafe { _mm_andnot_ps(_mm_set1_ps(-0.0), self.0) })
        }
        /// |self| with the sign bit of `sign`.
        #[inline(always)]
        pub(crate) fn copysign(self, sign: F4) -> F4 {
            unsafe {
                let m = _mm_set1_ps(-0.0);
                F4(_mm_or_ps(_mm_andnot_ps(m, self.0), _mm_and_ps(m, sign.0)))
            }
        }
        #[inline(always)]
        pub(crate) fn lt(self, o: F4) -> M4 {
            M4(unsafe { _mm_cmplt_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub(crate) fn gt(self, o: F4) -> M4 {
            M4(unsafe { _mm_cmpgt_ps(self.0, o.0) })
        }
        #[inline(always)]
        pub(crate) fn eq(self, o: F4) -> M4 {
            M4(unsafe { _mm_cmpeq_ps(self.0, o.0) })
        }
        /// −self where the mask is set, self elsewhere (a sign flip, exact).
        #[inline(always)]
        pub(crate) fn negate_if(self, m: M4) -> F4 {
            F4(unsafe { _mm_xor_ps(self.0, _mm_and_ps(m.0, _mm_set1_ps(-0.0))) })
        }
        /// Lanes whose sign bit is set (−0 included).
        #[inline(always)]
        pub(crate) fn sign_negative(self) -> M4 {
            M4(unsafe { _mm_castsi128_ps(_mm_srai_epi32(_mm_castps_si128(self.0), 31)) })
        }
        /// x = m · 2^e with m in [0.5, 1) for positive normal lanes: (e, m).
        #[inline(always)]
        pub(crate) fn frexp(self) -> (F4, F4) {
            unsafe {
                let bits = _mm_castps_si128(self.0);
                let e = _mm_sub_epi32(_mm_srli_epi32(bits, 23), _mm_set1_epi32(126));
                let m = _mm_or_si128(
                    _mm_and_si128(bits, _mm_set1_epi32(0x007f_ffff)),
                    _mm_set1_epi32(0x3f00_0000),
                );
                (F4(_mm_cvtepi32_ps(e)), F4(_mm_castsi128_ps(m)))
            }
        }
        /// The lanes' bits as integers minus those of `o` (wrapping).
        #[inline(always)]
        pub(crate) fn bits_sub(self, o: F4) -> I4 {
            I4(unsafe { _mm_sub_epi32(_mm_castps_si128(self.0), _mm_castps_si128(o.0)) })
        }
    }

    impl M4 {
        /// `if mask { a } else { b }` per lane.
        #[inline(always)]
        pub(crate) fn select(self, a: F4, b: F4) -> F4 {
            unsafe {
                F4(_mm_or_ps(
                    _mm_and_ps(self.0, a.0),
                    _mm_andnot_ps(self.0, b.0),
                ))
            }
        }
        /// `if mask { 0 } else { a }` per lane.
        #[inline(always)]
        pub(crate) fn zero_or(self, a: F4) -> F4 {
            F4(unsafe { _mm_andnot_ps(self.0, a.0) })
        }
        /// Lanes where exactly one of the masks is set.
        #[inline(always)]
        pub(crate) fn xor(self, o: M4) -> M4 {
            M4(unsafe { _mm_xor_ps(self.0, o.0) })
        }
        /// Lanes where both masks are set.
        #[inline(always)]
        pub(crate) fn and(self, o: M4) -> M4 {
            M4(unsafe { _mm_and_ps(self.0, o.0) })
        }
        /// No lane set.
        #[inline(always)]
        pub(crate) fn none() -> M4 {
            M4(unsafe { _mm_setzero_ps() })
        }
    }

    /// Four i32 lanes.
    #[derive(Clone, Copy)]
    pub(crate) struct I4(__m128i);

    impl I4 {
        /// 2^self as f32 per lane, for self in [−126, 127].
        #[inline(always)]
        pub(crate) fn exp2(self) -> F4 {
            unsafe {
                let e = _mm_add_epi32(self.0, _mm_set1_epi32(127));
                F4(_mm_castsi128_ps(_mm_slli_epi32(e, 23)))
            }
        }
    }
}

// Compiled everywhere: the tests hold it to the SSE version lane for lane.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
mod portable {
    /// Four f32 lanes.
    #[derive(Clone, Copy)]
    pub(crate) struct F4([f32; 4]);

    /// A per-lane mask.
    #[derive(Clone, Copy)]
    pub(crate) struct M4([bool; 4]);

    /// Four i32 lanes.
    #[derive(Clone, Copy)]
    pub(crate) struct I4([i32; 4]);

    fn map(a: F4, b: F4, f: impl Fn(f32, f32) -> f32) -> F4 {
        F4([0, 1, 2, 3].map(|l| f(a.0[l], b.0[l])))
    }
    fn test(a: F4, b: F4, f: impl Fn(f32, f32) -> bool) -> M4 {
        M4([0, 1, 2, 3].map(|l| f(a.0[l], b.0[l])))
    }

    impl F4 {
        pub(crate) fn splat(v: f32) -> F4 {
            F4([v; 4])
        }
        pub(crate) fn new(a: f32, b: f32, c: f32, d: f32) -> F4 {
            F4([a, b, c, d])
        }
        pub(crate) fn from_array(a: [f32; 4]) -> F4 {
            F4(a)
        }
        pub(crate) fn from_vec3a(v: glam::Vec3A) -> F4 {
            F4([v.x, v.y, v.z, 0.0])
        }
        pub(crate) fn to_vec3a(self) -> glam::Vec3A {
            glam::Vec3A::new(self.0[0], self.0[1], self.0[2])
        }
        pub(crate) fn to_array(self) -> [f32; 4] {
            self.0
        }
        pub(crate) fn add(self, o: F4) -> F4 {
            map(self, o, |a, b| a + b)
        }
        pub(crate) fn sub(self, o: F4) -> F4 {
            map(self, o, |a, b| a - b)
        }
        pub(crate) fn mul(self, o: F4) -> F4 {
            map(self, o, |a, b| a * b)
        }
        pub(crate) fn div(self, o: F4) -> F4 {
            map(self, o, |a, b| a / b)
        }
        pub(crate) fn mul_add(self, a: F4, b: F4) -> F4 {
            F4([0, 1, 2, 3].map(|l| super::fused(self.0[l], a.0[l], b.0[l])))
        }
        pub(crate) fn sqrt(self) -> F4 {
            F4(self.0.map(f32::sqrt))
        }
        pub(crate) fn max_or(self, o: F4) -> F4 {
            map(self, o, |a, b| if a > b { a } else { b })
        }
        pub(crate) fn min_or(self, o: F4) -> F4 {
            map(self, o, |a, b| if a < b { a } else { b })
        }
        pub(crate) fn abs(self) -> F4 {
            F4(self.0.map(f32::abs))
        }
        pub(crate) fn copysign(self, sign: F4) -> F4 {
            map(self, sign, f32::copysign)
        }
        pub(crate) fn lt(self, o: F4) -> M4 {
            test(self, o, |a, b| a < b)
        }
        pub(crate) fn gt(self, o: F4) -> M4 {
            test(self, o, |a, b| a > b)
        }
        pub(crate) fn eq(self, o: F4) -> M4 {
            test(self, o, |a, b| a == b)
        }
        pub(crate) fn negate_if(self, m: M4) -> F4 {
            F4([0, 1, 2, 3].map(|l| if m.0[l] { -self.0[l] } else { self.0[l] }))
        }
        pub(crate) fn sign_negative(self) -> M4 {
            M4(self.0.map(f32::is_sign_negative))
        }
        pub(crate) fn frexp(self) -> (F4, F4) {
            let e = self.0.map(|x| ((x.to_bits() >> 23) as i32 - 126) as f32);
            let m = self
                .0
                .map(|x| f32::from_bits((x.to_bits() & 0x007f_ffff) | 0x3f00_0000));
            (F4(e), F4(m))
        }
        pub(crate) fn bits_sub(self, o: F4) -> I4 {
            I4([0, 1, 2, 3]
                .map(|l| (self.0[l].to_bits() as i32).wrapping_sub(o.0[l].to_bits() as i32)))
        }
    }

    impl M4 {
        pub(crate) fn select(self, a: F4, b: F4) -> F4 {
            F4([0, 1, 2, 3].map(|l| if self.0[l] { a.0[l] } else { b.0[l] }))
        }
        pub(crate) fn zero_or(self, a: F4) -> F4 {
            F4([0, 1, 2, 3].map(|l| if self.0[l] { 0.0 } else { a.0[l] }))
        }
        pub(crate) fn xor(self, o: M4) -> M4 {
            M4([0, 1, 2, 3].map(|l| self.0[l] != o.0[l]))
        }
        pub(crate) fn and(self, o: M4) -> M4 {
            M4([0, 1, 2, 3].map(|l| self.0[l] && o.0[l]))
        }
        pub(crate) fn none() -> M4 {
            M4([false; 4])
        }
    }

    impl I4 {
        pub(crate) fn exp2(self) -> F4 {
            F4(self.0.map(|n| f32::from_bits(((n + 127) as u32) << 23)))
        }
    }
}

/// a·b + c, fused (one rounding) where the CPU has FMA; without it `f32::mul_add` would be a
/// slow library call, so the two roundings are kept.
#[inline(always)]
pub(crate) fn fused(a: f32, b: f32, c: f32) -> f32 {
    #[cfg(target_feature = "fma")]
    return a.mul_add(b, c);
    #[cfg(not(target_feature = "fma"))]
    return a * b + c;
}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) use portable::{F4, M4};
#[cfg(target_arch = "x86_64")]
pub(crate) use sse::{F4, M4};

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::{portable as p, sse as s};

    fn same(a: [f32; 4], b: [f32; 4], what: &str) {
        for l in 0..4 {
            assert!(
                a[l].to_bits() == b[l].to_bits() || (a[l].is_nan() && b[l].is_nan()),
                "{what}: lane {l}: sse {} vs portable {}",
                a[l],
                b[l]
            );
        }
    }

    #[test]
    fn the_portable_lanes_round_exactly_as_sse() {
        let special = [
            0.0f32,
            -0.0,
            1.0,
            -1.5,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-40,
            -3e38,
            0.3,
            std::f32::consts::PI,
            -7.25,
        ];
        for i in 0..special.len() {
            for j in 0..special.len() {
                let xa = [
                    special[i],
                    special[j],
                    special[(i + j) % 12],
                    special[(i * j) % 12],
                ];
                let ya = [
                    special[j],
                    special[i],
                    special[(i + 3) % 12],
                    special[(j + 5) % 12],
                ];
                let (sx, sy) = (s::F4::from_array(xa), s::F4::from_array(ya));
                let (px, py) = (p::F4::from_array(xa), p::F4::from_array(ya));
                same(sx.add(sy).to_array(), px.add(py).to_array(), "add");
                same(sx.sub(sy).to_array(), px.sub(py).to_array(), "sub");
                same(sx.mul(sy).to_array(), px.mul(py).to_array(), "mul");
                same(sx.div(sy).to_array(), px.div(py).to_array(), "div");
                same(
                    sx.mul_add(sy, sx).to_array(),
                    px.mul_add(py, px).to_array(),
                    "mul_add",
                );
                same(sx.sqrt().to_array(), px.sqrt().to_array(), "sqrt");
                let (se, sm) = sx.frexp();
                let (pe, pm) = px.frexp();
                same(se.to_array(), pe.to_array(), "frexp exponent");
                same(sm.to_array(), pm.to_array(), "frexp mantissa");
                same(sx.max_or(sy).to_array(), px.max_or(py).to_array(), "max_or");
                same(sx.min_or(sy).to_array(), px.min_or(py).to_array(), "min_or");
                same(sx.abs().to_array(), px.abs().to_array(), "abs");
                same(
                    sx.copysign(sy).to_array(),
                    px.copysign(py).to_array(),
                    "copysign",
                );
                same(
                    sx.negate_if(sx.lt(sy)).to_array(),
                    px.negate_if(px.lt(py)).to_array(),
                    "negate_if lt",
                );
                same(
                    sx.gt(sy).select(sx, sy).to_array(),
                    px.gt(py).select(px, py).to_array(),
                    "select gt",
                );
                same(
                    sx.eq(sy).zero_or(sx).to_array(),
                    px.eq(py).zero_or(px).to_array(),
                    "zero_or eq",
                );
                let (sm, pm) = (
                    sx.sign_negative().xor(sy.lt(sx)),
                    px.sign_negative().xor(py.lt(px)),
                );
                same(
                    sm.select(sx, sy).to_array(),
                    pm.select(px, py).to_array(),
                    "xor",
                );
                let (sm, pm) = (
                    sx.sign_negative().and(sy.lt(sx)),
                    px.sign_negative().and(py.lt(px)),
                );
                same(
                    sm.select(sx, sy).to_array(),
                    pm.select(px, py).to_array(),
                    "and",
                );
                same(
                    s::M4::none().select(sx, sy).to_array(),
                    p::M4::none().select(px, py).to_array(),
                    "none",
                );
            }
        }
        // 2^n from the bits of a magic-number rounding, as exp uses it.
        let magic = 12_582_912.0f32;
        let t = [magic - 126.0, magic + 127.0, magic, magic - 3.0];
        let a = s::F4::from_array(t)
            .bits_sub(s::F4::splat(magic))
            .exp2()
            .to_array();
        let b = p::F4::from_array(t)
            .bits_sub(p::F4::splat(magic))
            .exp2()
            .to_array();
        same(a, b, "exp2");
        assert_eq!(b, [2f32.powi(-126), 2f32.powi(127), 1.0, 0.125]);
    }
}
