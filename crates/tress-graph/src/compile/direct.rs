//! The scratch program: the per-point [`Op`]s with their constant operands resolved at
//! compile time (read from the instruction instead of a register, with every operation on
//! constants alone done once), so [`CompiledMaterial::material_in`](super::CompiledMaterial::material_in)
//! does fewer loads and less arithmetic per point. Each specialised op computes exactly what
//! [`run`](super::run) computes, operation for operation on the same f32 values.

use super::patch::Patch;
use super::program::{
    hsv_to_rgb, keyed_random, lerp, operands, put, rgb_to_hsv, run, splat, MathOp, Op, R,
};
use super::{ShadingContext, GLINT_ANGLE_STEP_DEG};
use crate::texture::Texture;
use glam::Vec3A;
use std::sync::Arc;
use tress_shading::num::fast_floor;

/// One instruction of the scratch program.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum DOp {
    /// An op without a specialised form.
    Op(Op),
    /// `a + k` (also `k + a`: addition of a finite constant commutes bit for bit).
    AddK { dst: u16, a: R, k: Vec3A },
    /// `a − k`.
    SubK { dst: u16, a: R, k: Vec3A },
    /// `a · k` (also `k · a`, as for addition).
    MulK { dst: u16, a: R, k: Vec3A },
    /// `a + b`.
    Add { dst: u16, a: R, b: R },
    /// `a · b`.
    Mul { dst: u16, a: R, b: R },
    /// A strand gradient with constant colors and a constant, non-empty [start, end].
    GradientK {
        dst: u16,
        root: Vec3A,
        tip: Vec3A,
        start: f32,
        /// `end − start`, never 0.
        span: f32,
        smooth: bool,
    },
    /// A strand random with constant ranges.
    StrandRandomK {
        dst: u16,
        key: u64,
        min: Vec3A,
        max: Vec3A,
        cmin: Vec3A,
        cmax: Vec3A,
    },
    /// A remap with constant ranges and a non-zero source span; `v: None` reads `t`.
    RemapK {
        dst: u16,
        v: Option<R>,
        lo: f32,
        span: f32,
        to_min: Vec3A,
        to_max: Vec3A,
        clamp: bool,
    },
    /// `mix(a, b, f)` with constant `b` and `f`: `a (1 − f) + (b f)`.
    MixK {
        dst: u16,
        a: R,
        one_minus_f: Vec3A,
        bf: Vec3A,
    },
    /// An HSV adjustment with constant controls; `hue` is already divided by 360.
    HsvK {
        dst: u16,
        c: R,
        hue: f32,
        s: f32,
        v: f32,
    },
    /// Glint noise with constant controls; `span` is `angle_max − angle_min`.
    GlintNoiseK {
        dst: u16,
        key_angle: u64,
        key_intensity: u64,
        lo: f32,
        span: f32,
        intensity: f32,
        jitter: f32,
    },
}

impl DOp {
    /// The registers the op reads.
    fn reads(&self) -> Vec<u16> {
        match self {
            DOp::Op(op) => {
                let mut op = op.clone();
                let (r, _, _) = operands(&mut op);
                r.into_iter().map(|r| r.0).collect()
            }
            DOp::AddK { a, .. } | DOp::SubK { a, .. } | DOp::MulK { a, .. } => vec![a.0],
            DOp::MixK { a, .. } => vec![a.0],
            DOp::HsvK { c, .. } => vec![c.0],
            DOp::Add { a, b, .. } | DOp::Mul { a, b, .. } => vec![a.0, b.0],
            DOp::RemapK { v, .. } => v.iter().map(|r| r.0).collect(),
            DOp::GradientK { .. } | DOp::StrandRandomK { .. } | DOp::GlintNoiseK { .. } => {
                vec![]
            }
        }
    }
}

/// Runs one op of the scratch program.
#[inline(always)]
pub(super) fn run_direct_op<const N: usize>(
    op: &DOp,
    regs: &mut [Vec3A; N],
    ctx: &ShadingContext,
    textures: &[Arc<Texture>],
) {
    match *op {
        DOp::Op(ref op) => run(op, regs, ctx, textures),
        DOp::AddK { dst, a, k } => put(regs, dst, 0, a.get(regs) + k),
        DOp::SubK { dst, a, k } => put(regs, dst, 0, a.get(regs) - k),
        DOp::MulK { dst, a, k } => put(regs, dst, 0, a.get(regs) * k),
        DOp::Add { dst, a, b } => put(regs, dst, 0, a.get(regs) + b.get(regs)),
        DOp::Mul { dst, a, b } => put(regs, dst, 0, a.get(regs) * b.get(regs)),
        DOp::GradientK {
            dst,
            root,
            tip,
            start,
            span,
            smooth,
        } => {
            let mut s = ((ctx.t - start) / span).clamp(0.0, 1.0);
            if smooth {
                s = s * s * (3.0 - 2.0 * s);
            }
            put(regs, dst, 0, lerp(root, tip, splat(s)));
        }
        DOp::StrandRandomK {
            dst,
            key,
            min,
            max,
            cmin,
            cmax,
        } => {
            let u = splat(keyed_random(key, ctx.strand));
            put(regs, dst, 0, lerp(min, max, u));
            put(regs, dst, 1, lerp(cmin, cmax, u));
        }
        DOp::RemapK {
            dst,
            v,
            lo,
            span,
            to_min,
            to_max,
            clamp,
        } => {
            let v = match v {
                Some(r) => r.get(regs),
                None => splat(ctx.t),
            };
            let mut s = (v - splat(lo)) / span;
            if clamp {
                s = s.clamp(Vec3A::ZERO, Vec3A::ONE);
            }
            put(regs, dst, 0, lerp(to_min, to_max, s));
        }
        DOp::MixK {
            dst,
            a,
            one_minus_f,
            bf,
        } => put(regs, dst, 0, a.get(regs) * one_minus_f + bf),
        DOp::HsvK { dst, c, hue, s, v } => {
            let (hh, ss, vv) = rgb_to_hsv(c.get(regs).max(Vec3A::ZERO).into());
            put(
                regs,
                dst,
                0,
                Vec3A::from(hsv_to_rgb(hh + hue, (ss * s).clamp(0.0, 1.0), vv * v)),
            );
        }
        DOp::GlintNoiseK {
            dst,
            key_angle,
            key_intensity,
            lo,
            span,
            intensity,
            jitter,
        } => {
            let u = keyed_random(key_angle, ctx.strand);
            let a = lo + span * u;
            let a = fast_floor(a / GLINT_ANGLE_STEP_DEG + 0.5) * GLINT_ANGLE_STEP_DEG;
            let k = keyed_random(key_intensity, ctx.strand);
            put(regs, dst, 0, splat(a));
            put(
                regs,
                dst,
                1,
                splat(intensity * (1.0 + jitter * (2.0 * k - 1.0)).max(0.0)),
            );
        }
    }
}

/// Lowers `ops` (over the compacted register file `init`) to the scratch program. `patches`
/// are all the patches: registers they read stay computed.
pub(super) fn lower(ops: &[Op], init: &[Vec3A], patches: &[Patch]) -> Vec<DOp> {
    let mut written = vec![false; init.len()];
    for op in ops {
        let mut op = op.clone();
        let (_, dst, n) = operands(&mut op);
        for k in 0..n {
            if let Some(w) = written.get_mut(*dst as usize + k) {
                *w = true;
            }
        }
    }
    let consts = Consts {
        init,
        written: &written,
        // `strand_info`'s `t` registers hold splat(t): specialised ops read t instead.
        t_regs: ops
            .iter()
            .filter_map(|op| match op {
                Op::Info { dst } => Some(*dst),
                _ => None,
            })
            .collect(),
    };
    let out: Vec<DOp> = ops
        .iter()
        .map(|op| consts.specialise(op).unwrap_or_else(|| DOp::Op(op.clone())))
        .collect();
    // `strand_info` ops whose outputs nothing reads any more are dropped.
    let mut read = vec![false; init.len()];
    for r in out
        .iter()
        .flat_map(DOp::reads)
        .chain(patches.iter().map(|p| p.reg.0))
    {
        if let Some(x) = read.get_mut(r as usize) {
            *x = true;
        }
    }
    out.into_iter()
        .filter(|d| match d {
            DOp::Op(Op::Info { dst }) => (0..3).any(|k| read.get(*dst as usize + k) == Some(&true)),
            _ => true,
        })
        .collect()
}

/// What is constant in the compacted register file.
struct Consts<'a> {
    init: &'a [Vec3A],
    /// Registers some op writes (the others hold constants).
    written: &'a [bool],
    t_regs: Vec<u16>,
}

impl Consts<'_> {
    fn k(&self, r: R) -> Option<Vec3A> {
        let i = r.0 as usize;
        (i < self.init.len() && !self.written[i]).then(|| self.init[i])
    }

    fn kf(&self, r: R) -> Option<f32> {
        self.k(r).map(|v| v.x)
    }

    /// A finite constant (addition and multiplication by it commute bit for bit).
    fn finite(&self, r: R) -> Option<Vec3A> {
        self.k(r).filter(|v| v.is_finite())
    }

    fn specialise(&self, op: &Op) -> Option<DOp> {
        Some(match *op {
            Op::Math { dst, op, a, b, .. } => match op {
                MathOp::Add => match (self.finite(a), self.finite(b)) {
                    (_, Some(k)) => DOp::AddK { dst, a, k },
                    (Some(k), None) => DOp::AddK { dst, a: b, k },
                    _ => DOp::Add { dst, a, b },
                },
                MathOp::Multiply => match (self.finite(a), self.finite(b)) {
                    (_, Some(k)) => DOp::MulK { dst, a, k },
                    (Some(k), None) => DOp::MulK { dst, a: b, k },
                    _ => DOp::Mul { dst, a, b },
                },
                MathOp::Subtract => DOp::SubK {
                    dst,
                    a,
                    k: self.k(b)?,
                },
                _ => return None,
            },
            Op::Gradient {
                dst,
                root,
                tip,
                start,
                end,
                smooth,
            } => {
                let (a, b) = (self.kf(start)?, self.kf(end)?);
                if b == a {
                    return None;
                }
                DOp::GradientK {
                    dst,
                    root: self.k(root)?,
                    tip: self.k(tip)?,
                    start: a,
                    span: b - a,
                    smooth,
                }
            }
            Op::StrandRandom {
                dst,
                key,
                min,
                max,
                cmin,
                cmax,
            } => DOp::StrandRandomK {
                dst,
                key,
                min: self.k(min)?,
                max: self.k(max)?,
                cmin: self.k(cmin)?,
                cmax: self.k(cmax)?,
            },
            Op::Remap {
                dst,
                v,
                from_min,
                from_max,
                to_min,
                to_max,
                clamp,
            } => {
                let (lo, hi) = (self.kf(from_min)?, self.kf(from_max)?);
                let span = hi - lo;
                if span == 0.0 {
                    return None;
                }
                DOp::RemapK {
                    dst,
                    v: (!self.t_regs.contains(&v.0)).then_some(v),
                    lo,
                    span,
                    to_min: self.k(to_min)?,
                    to_max: self.k(to_max)?,
                    clamp,
                }
            }
            Op::Mix { dst, a, b, f } => {
                let (b, f) = (self.k(b)?, splat(self.kf(f)?));
                DOp::MixK {
                    dst,
                    a,
                    one_minus_f: Vec3A::ONE - f,
                    bf: b * f,
                }
            }
            Op::Hsv { dst, c, h, s, v } => DOp::HsvK {
                dst,
                c,
                hue: self.kf(h)? / 360.0,
                s: self.kf(s)?,
                v: self.kf(v)?,
            },
            Op::GlintNoise {
                dst,
                key_angle,
                key_intensity,
                amin,
                amax,
                intensity,
                jitter,
            } => {
                let (lo, hi) = (self.kf(amin)?, self.kf(amax)?);
                DOp::GlintNoiseK {
                    dst,
                    key_angle,
                    key_intensity,
                    lo,
                    span: hi - lo,
                    intensity: self.kf(intensity)?,
                    jitter: self.kf(jitter)?,
                }
            }
            _ => return None,
        })
    }
}
