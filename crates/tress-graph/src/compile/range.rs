//! Range analysis of the per-point program, so that patches whose value provably lies in its
//! input's hard range (and is finite) skip the clamp and the finiteness fallback.
//!
//! The proof assumes the shading context's `t` and root UV lie in [0, 1] (what a renderer
//! passes); [`CompiledMaterial::material_in`](super::CompiledMaterial::material_in) checks
//! that per point and otherwise applies every patch with its checks. Bounds are computed in
//! f64 from the f32 operands and widened after every op by far more than the f32 rounding of
//! the op, and a value is only "known" while its bound stays below [`LIMIT`], so no f32
//! intermediate can overflow. Skipping a check is exact: a finite value inside [lo, hi] comes
//! out of the clamp with the same bits, except a −0.0 against a bound of 0 (the clamp turns it
//! into +0.0), which is why ranges also track that a value is never −0.0 nor negative.

use super::patch::Patch;
use super::program::{MathOp, Op, R};
use super::ShadingContext;
use glam::Vec3A;

/// Bounds beyond this count as unknown (far below f32::MAX: products of two known values
/// stay finite in f32).
const LIMIT: f64 = 1e18;
/// Relative widening per op: ~10⁵ times the f32 rounding of one operation.
const WIDEN: f64 = 1e-5;

/// What is known of a register's three components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Range {
    lo: f64,
    hi: f64,
    /// Every component is +0.0 or positive (never −0.0).
    nonneg: bool,
}

impl Range {
    /// A finite range (None beyond [`LIMIT`]), widened for rounding.
    fn new(lo: f64, hi: f64, nonneg: bool) -> Option<Range> {
        let (lo, hi) = (lo - lo.abs() * WIDEN - 1e-30, hi + hi.abs() * WIDEN + 1e-30);
        (lo.is_finite() && hi.is_finite() && lo > -LIMIT && hi < LIMIT && lo <= hi)
            .then_some(Range { lo, hi, nonneg })
    }

    /// A range without the non-negativity guarantee beyond what its bounds show.
    fn plain(lo: f64, hi: f64) -> Option<Range> {
        Range::new(lo, hi, false).map(|r| Range {
            nonneg: r.lo > 0.0,
            ..r
        })
    }

    fn point(v: f64) -> Option<Range> {
        Range::plain(v, v)
    }

    /// The range of a constant register.
    pub(super) fn constant(v: Vec3A) -> Option<Range> {
        let a = v.to_array();
        if !a.iter().all(|x| x.is_finite()) {
            return None;
        }
        let lo = a.iter().fold(f64::INFINITY, |m, &x| m.min(f64::from(x)));
        let hi = a
            .iter()
            .fold(f64::NEG_INFINITY, |m, &x| m.max(f64::from(x)));
        let nonneg = a.iter().all(|x| !x.is_sign_negative());
        Range::new(lo, hi, nonneg)
    }

    /// [lo, hi] (unwidened: what the context guard checks).
    fn exact(lo: f64, hi: f64) -> Range {
        Range {
            lo,
            hi,
            nonneg: lo > 0.0,
        }
    }

    fn within(&self, lo: f64, hi: f64) -> bool {
        self.lo >= lo && self.hi <= hi
    }

    fn add(a: Range, b: Range) -> Option<Range> {
        Range::new(a.lo + b.lo, a.hi + b.hi, a.nonneg && b.nonneg)
    }

    fn sub(a: Range, b: Range) -> Option<Range> {
        Range::plain(a.lo - b.hi, a.hi - b.lo)
    }

    fn mul(a: Range, b: Range) -> Option<Range> {
        let p = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
        let lo = p.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        let hi = p.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
        Range::new(lo, hi, a.nonneg && b.nonneg)
    }

    /// Division by a range that excludes 0.
    fn div(a: Range, b: Range) -> Option<Range> {
        if b.lo <= 0.0 && b.hi >= 0.0 {
            return None;
        }
        let inv = Range {
            lo: 1.0 / b.hi,
            hi: 1.0 / b.lo,
            nonneg: b.nonneg,
        };
        Range::mul(a, inv)
    }

    fn min(a: Range, b: Range) -> Option<Range> {
        Range::new(a.lo.min(b.lo), a.hi.min(b.hi), a.nonneg && b.nonneg)
    }

    fn max(a: Range, b: Range) -> Option<Range> {
        Range::new(a.lo.max(b.lo), a.hi.max(b.hi), a.nonneg && b.nonneg)
    }

    fn hull(a: Range, b: Range) -> Option<Range> {
        Range::new(a.lo.min(b.lo), a.hi.max(b.hi), a.nonneg && b.nonneg)
    }

    /// `a (1 − s) + b s` (the compiler's `lerp`): the hull of a and b when s ∈ [0, 1].
    fn lerp(a: Range, b: Range, s: Range) -> Option<Range> {
        if s.within(0.0, 1.0) {
            // 1 − s ≥ +0 and the products and sum of non-negative values stay non-negative.
            return Range::hull(a, b);
        }
        let one_minus = Range::plain(1.0 - s.hi, 1.0 - s.lo)?;
        Range::add(Range::mul(a, one_minus)?, Range::mul(b, s)?)
    }

    /// Whether clamping a value of this range to [lo, hi] with the finiteness fallback
    /// returns the value itself, bit for bit.
    pub(super) fn passes(&self, lo: f32, hi: f32) -> bool {
        let (lo, hi) = (f64::from(lo), f64::from(hi));
        let lo_ok = lo == f64::NEG_INFINITY
            || (lo == 0.0 && (self.nonneg || self.lo > 0.0))
            || (lo != 0.0 && self.lo >= lo);
        let hi_ok = hi == f64::INFINITY || (hi != 0.0 && self.hi <= hi) || self.hi < hi;
        lo_ok && hi_ok
    }
}

/// Whether the analysis covers `ctx`: `t` and the root UV in [0, 1] (NaN is not).
#[inline(always)]
pub(super) fn context_is_covered(ctx: &ShadingContext) -> bool {
    let v = Vec3A::new(ctx.t, ctx.root_uv.x, ctx.root_uv.y);
    (v.cmpge(Vec3A::ZERO) & v.cmple(Vec3A::ONE)).all()
}

/// The range of every register after the ops ran on a context with `t` and root UV in
/// [0, 1]: constants from their values, op outputs from their operands (None: unknown).
pub(super) fn analyze(ops: &[Op], init: &[Vec3A]) -> Vec<Option<Range>> {
    let mut r: Vec<Option<Range>> = init.iter().map(|&v| Range::constant(v)).collect();
    let unit = Range::exact(0.0, 1.0);
    for op in ops {
        let g = |x: R| r.get(x.0 as usize).copied().flatten();
        let (dst, outs): (u16, Vec<Option<Range>>) = match *op {
            Op::Info { dst } => (dst, vec![Some(unit); 3]),
            Op::Gradient {
                dst,
                root,
                tip,
                start,
                end,
                smooth,
            } => {
                // Linear: s is clamped to [0, 1] (finite start and end: never NaN). The
                // smoothstep of s may round a hair outside, so it takes the general rule.
                let s = match (g(start), g(end)) {
                    (Some(_), Some(_)) if !smooth => Some(unit),
                    (Some(_), Some(_)) => Range::plain(0.0, 1.0),
                    _ => None,
                };
                let out = match (g(root), g(tip), s) {
                    (Some(a), Some(b), Some(s)) => Range::lerp(a, b, s),
                    _ => None,
                };
                (dst, vec![out])
            }
            Op::StrandRandom {
                dst,
                min,
                max,
                cmin,
                cmax,
                ..
            } => {
                let l = |a: Option<Range>, b: Option<Range>| Range::lerp(a?, b?, unit);
                (dst, vec![l(g(min), g(max)), l(g(cmin), g(cmax))])
            }
            Op::Texture { dst, .. } => (dst, vec![None, None]),
            Op::Noise { dst, .. } => (dst, vec![None]),
            Op::Mix { dst, a, b, f } => {
                let out = (|| Range::lerp(g(a)?, g(b)?, g(f)?))();
                (dst, vec![out])
            }
            Op::Math { dst, op, a, b, c } => {
                let out = (|| {
                    let (a, b) = (g(a)?, g(b)?);
                    match op {
                        MathOp::Add => Range::add(a, b),
                        MathOp::Subtract => Range::sub(a, b),
                        MathOp::Multiply => Range::mul(a, b),
                        MathOp::Divide => Range::div(a, b),
                        MathOp::Power => None,
                        MathOp::Min => Range::min(a, b),
                        MathOp::Max => Range::max(a, b),
                        // max(a, b) returns b for a −0.0 against +0.0, so b decides the sign.
                        MathOp::Clamp => {
                            let c = g(c)?;
                            let m = Range::max(a, b)?;
                            Range::min(
                                Range {
                                    nonneg: b.nonneg,
                                    ..m
                                },
                                c,
                            )
                        }
                    }
                })();
                (dst, vec![out])
            }
            Op::Remap {
                dst,
                v,
                from_min,
                from_max,
                to_min,
                to_max,
                clamp,
            } => {
                let out = (|| {
                    let (v, lo, hi) = (g(v)?, g(from_min)?, g(from_max)?);
                    let s = if clamp {
                        unit
                    } else {
                        // (v − lo) / (hi − lo) with a span that is never 0 (else unknown).
                        let span = Range::sub(hi, lo)?;
                        Range::div(Range::sub(v, lo)?, span)?
                    };
                    Range::lerp(g(to_min)?, g(to_max)?, s)
                })();
                (dst, vec![out])
            }
            Op::Hsv { dst, c, h, s, v } => {
                let out = (|| {
                    let (c, hue, _, value) = (g(c)?, g(h)?, g(s)?, g(v)?);
                    // The hue wraps through `fast_floor`, exact for small arguments only.
                    if !hue.within(-1e6, 1e6) {
                        return None;
                    }
                    // The value channel max(c, 0) times `value`; every output component lies
                    // between 0 and it, and is never −0.0 when `value` is non-negative.
                    let vv = Range::new(0.0, c.hi.max(0.0), true)?;
                    let big = Range::mul(vv, value)?;
                    Range::new(big.lo.min(0.0), big.hi.max(0.0), value.nonneg)
                })();
                (dst, vec![out])
            }
            Op::GlintNoise {
                dst,
                amin,
                amax,
                intensity,
                jitter,
                ..
            } => {
                let angle = (|| {
                    let (lo, hi) = (g(amin)?, g(amax)?);
                    let a = Range::add(lo, Range::mul(Range::sub(hi, lo)?, unit)?)?;
                    // The rounding goes through `fast_floor`, exact for small arguments only.
                    if !a.within(-1e8, 1e8) {
                        return None;
                    }
                    // Rounded to the nearest step: at most half a step away.
                    Range::plain(a.lo - 0.5, a.hi + 0.5)
                })();
                let inten = (|| {
                    let j = g(jitter)?;
                    let k = Range::plain(-1.0, 1.0)?;
                    let f = Range::add(Range::point(1.0)?, Range::mul(j, k)?)?;
                    // max(·, 0) of a sum 1 + x (never −0.0) is +0.0 or positive.
                    let f = Range::new(f.lo.max(0.0), f.hi.max(0.0), true)?;
                    Range::mul(g(intensity)?, f)
                })();
                (dst, vec![angle, inten])
            }
            Op::SigmaMelanin { dst, .. } | Op::SigmaColor { dst, .. } => (dst, vec![None]),
        };
        for (k, o) in outs.into_iter().enumerate() {
            if let Some(slot) = r.get_mut(dst as usize + k) {
                *slot = o;
            }
        }
    }
    r
}

/// Whether `p`'s value provably passes its clamp and finiteness check unchanged.
pub(super) fn patch_is_exact(p: &Patch, ranges: &[Option<Range>]) -> bool {
    ranges
        .get(p.reg.0 as usize)
        .copied()
        .flatten()
        .is_some_and(|r| r.passes(p.lo, p.hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_bound_needs_non_negativity() {
        let r = Range::new(0.0, 1.0, false).unwrap();
        assert!(!r.passes(0.0, f32::INFINITY));
        let r = Range::new(0.0, 1.0, true).unwrap();
        assert!(r.passes(0.0, f32::INFINITY));
        assert!(!r.passes(0.0, 0.5));
        assert!(Range::new(-1.0, 1.0, false)
            .unwrap()
            .passes(f32::NEG_INFINITY, f32::INFINITY));
        assert!(Range::new(2.0, 3.0, false).unwrap().passes(0.0, 10.0));
        assert!(!Range::new(2.0, 30.0, false).unwrap().passes(0.0, 10.0));
    }

    #[test]
    fn unknown_beyond_the_limit_and_through_power_and_textures() {
        assert!(Range::mul(Range::point(1e10).unwrap(), Range::point(1e10).unwrap()).is_none());
        assert!(Range::constant(Vec3A::new(1.0, f32::NAN, 0.0)).is_none());
        let c = Range::constant(Vec3A::new(0.0, -0.0, 1.0)).unwrap();
        assert!(!c.nonneg, "−0.0 is not non-negative");
    }
}
