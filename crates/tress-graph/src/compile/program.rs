//! The instruction set of the per-point program ([`Op`]) and its interpreter ([`run`]),
//! with the hashing, noise and colour helpers the ops compute with.

use super::{ShadingContext, GLINT_ANGLE_STEP_DEG};
use crate::texture::{Texture, Wrap};
use glam::{Vec3, Vec3A};
use std::sync::Arc;
use tress_shading::hash::mix64;
use tress_shading::num::fast_floor;
use tress_shading::physical::{sigma_a_from_concentration, sigma_a_from_reflectance};

pub(super) const STREAM_STRAND_RANDOM: u32 = 0x5752;
pub(super) const STREAM_GLINT_ANGLE: u32 = 0x6e61;
pub(super) const STREAM_GLINT_INTENSITY: u32 = 0x6e69;

/// A register index of the per-point program (constants live in registers too, preloaded).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct R(pub(super) u16);

impl R {
    /// The register's value; the mask (a no-op: compaction keeps indices below N) lets the
    /// compiler drop the bounds check.
    #[inline(always)]
    pub(super) fn get<const N: usize>(self, regs: &[Vec3A; N]) -> Vec3A {
        regs[self.0 as usize & (N - 1)]
    }
}

/// Writes register `dst + k` (masked like [`R::get`]).
#[inline(always)]
pub(super) fn put<const N: usize>(regs: &mut [Vec3A; N], dst: u16, k: usize, v: Vec3A) {
    regs[(dst as usize + k) & (N - 1)] = v;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum MathOp {
    Add,
    Subtract,
    Multiply,
    Divide,
    Power,
    Min,
    Max,
    Clamp,
}

impl MathOp {
    pub(super) fn from_name(s: &str) -> MathOp {
        match s {
            "add" => MathOp::Add,
            "subtract" => MathOp::Subtract,
            "divide" => MathOp::Divide,
            "power" => MathOp::Power,
            "min" => MathOp::Min,
            "max" => MathOp::Max,
            "clamp" => MathOp::Clamp,
            _ => MathOp::Multiply,
        }
    }
}

/// One instruction. `dst` registers are written, sources read.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Op {
    Info {
        dst: u16,
    },
    Gradient {
        dst: u16,
        root: R,
        tip: R,
        start: R,
        end: R,
        smooth: bool,
    },
    StrandRandom {
        dst: u16,
        /// [`stream_key`] of the node's seed.
        key: u64,
        min: R,
        max: R,
        cmin: R,
        cmax: R,
    },
    Texture {
        dst: u16,
        tex: u16,
        wrap: Wrap,
    },
    Noise {
        dst: u16,
        seed: u32,
        octaves: u32,
        freq: R,
        scalp_freq: R,
        min: R,
        max: R,
    },
    Mix {
        dst: u16,
        a: R,
        b: R,
        f: R,
    },
    Math {
        dst: u16,
        op: MathOp,
        a: R,
        b: R,
        c: R,
    },
    Remap {
        dst: u16,
        v: R,
        from_min: R,
        from_max: R,
        to_min: R,
        to_max: R,
        clamp: bool,
    },
    Hsv {
        dst: u16,
        c: R,
        h: R,
        s: R,
        v: R,
    },
    GlintNoise {
        dst: u16,
        /// [`stream_key`]s of the node's seed for the angle and the intensity streams.
        key_angle: u64,
        key_intensity: u64,
        amin: R,
        amax: R,
        intensity: R,
        jitter: R,
    },
    SigmaMelanin {
        dst: u16,
        eu: R,
        pheo: R,
    },
    SigmaColor {
        dst: u16,
        color: R,
        beta_n: R,
    },
}

#[inline(always)]
pub(super) fn lerp(a: Vec3A, b: Vec3A, s: Vec3A) -> Vec3A {
    // a(1 − s) + b s gives a and b exactly at s = 0 and 1.
    a * (Vec3A::ONE - s) + b * s
}

/// The strand-independent part of [`unit_random`]'s key, fixed per op at compile time:
/// `(seed << 32 | strand) ^ mix64(stream)` equals `stream_key(seed, stream) ^ strand`
/// because the strand fills only the low 32 bits the seed leaves zero.
pub(super) fn stream_key(seed: u32, stream: u32) -> u64 {
    (u64::from(seed) << 32) ^ mix64(u64::from(stream))
}

/// [`unit_random`] from a [`stream_key`]: the same bits, one mix per call.
#[inline(always)]
pub(super) fn keyed_random(key: u64, strand: u32) -> f32 {
    (mix64(key ^ u64::from(strand)) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

#[inline(always)]
pub(super) fn splat(x: f32) -> Vec3A {
    Vec3A::splat(x)
}

/// A cheap 32-bit lattice hash for noise (lowbias32): deterministic everywhere.
#[inline(always)]
pub(super) fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

#[inline(always)]
pub(super) fn lattice(seed: u32, x: i32, y: i32, z: i32) -> f32 {
    let h = hash32(
        seed ^ hash32(
            (x as u32).wrapping_mul(0x8da6_b343)
                ^ hash32(
                    (y as u32).wrapping_mul(0xd816_3841) ^ (z as u32).wrapping_mul(0xcb1a_b31f),
                ),
        ),
    );
    (h >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// Value noise in [0, 1) with smoothstep interpolation, `octaves` octaves (amplitude ½ each).
pub(super) fn value_noise(p: Vec3, seed: u32, octaves: u32) -> f32 {
    let mut sum = 0.0;
    let mut amp = 1.0;
    let mut norm = 0.0;
    let mut q = p;
    for o in 0..octaves {
        let s = seed.wrapping_add(o.wrapping_mul(0x9e37_79b9));
        let f = Vec3::new(fast_floor(q.x), fast_floor(q.y), fast_floor(q.z));
        let d = q - f;
        let w = d * d * (Vec3::splat(3.0) - 2.0 * d);
        let (x, y, z) = (f.x as i32, f.y as i32, f.z as i32);
        // Wrapping: huge coordinates saturate the casts at i32::MAX (no overflow panic).
        let c = |dx: i32, dy: i32, dz: i32| {
            lattice(
                s,
                x.wrapping_add(dx),
                y.wrapping_add(dy),
                z.wrapping_add(dz),
            )
        };
        let x00 = c(0, 0, 0) + (c(1, 0, 0) - c(0, 0, 0)) * w.x;
        let x10 = c(0, 1, 0) + (c(1, 1, 0) - c(0, 1, 0)) * w.x;
        let x01 = c(0, 0, 1) + (c(1, 0, 1) - c(0, 0, 1)) * w.x;
        let x11 = c(0, 1, 1) + (c(1, 1, 1) - c(0, 1, 1)) * w.x;
        let y0 = x00 + (x10 - x00) * w.y;
        let y1 = x01 + (x11 - x01) * w.y;
        sum += amp * (y0 + (y1 - y0) * w.z);
        norm += amp;
        amp *= 0.5;
        q *= 2.0;
    }
    sum / norm
}

pub(super) fn rgb_to_hsv(c: Vec3) -> (f32, f32, f32) {
    let max = c.max_element();
    let min = c.min_element();
    let d = max - min;
    let h = if d <= 0.0 {
        0.0
    } else if max == c.x {
        let h = (c.y - c.z) / d;
        if h < 0.0 {
            h + 6.0
        } else {
            h
        }
    } else if max == c.y {
        (c.z - c.x) / d + 2.0
    } else {
        (c.x - c.y) / d + 4.0
    };
    let s = if max > 0.0 { d / max } else { 0.0 };
    (h / 6.0, s, max)
}

pub(super) fn hsv_to_rgb(h: f32, s: f32, v: f32) -> Vec3 {
    let h6 = (h - fast_floor(h)) * 6.0;
    let c = v * s;
    let x = c * (1.0 - ((h6 - 2.0 * fast_floor(0.5 * h6)) - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match h6 as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    Vec3::new(r + m, g + m, b + m)
}

/// Runs one op. `textures` is indexed by `Op::Texture::tex`.
#[inline(always)]
pub(super) fn run<const N: usize>(
    op: &Op,
    regs: &mut [Vec3A; N],
    ctx: &ShadingContext,
    textures: &[Arc<Texture>],
) {
    match *op {
        Op::Info { dst } => {
            put(regs, dst, 0, splat(ctx.t));
            put(regs, dst, 1, splat(ctx.root_uv.x));
            put(regs, dst, 2, splat(ctx.root_uv.y));
        }
        Op::Gradient {
            dst,
            root,
            tip,
            start,
            end,
            smooth,
        } => {
            let (a, b) = (start.get(regs).x, end.get(regs).x);
            let mut s = if b != a {
                ((ctx.t - a) / (b - a)).clamp(0.0, 1.0)
            } else if ctx.t >= a {
                1.0
            } else {
                0.0
            };
            if smooth {
                s = s * s * (3.0 - 2.0 * s);
            }
            put(regs, dst, 0, lerp(root.get(regs), tip.get(regs), splat(s)));
        }
        Op::StrandRandom {
            dst,
            key,
            min,
            max,
            cmin,
            cmax,
        } => {
            let u = splat(keyed_random(key, ctx.strand));
            put(regs, dst, 0, lerp(min.get(regs), max.get(regs), u));
            put(regs, dst, 1, lerp(cmin.get(regs), cmax.get(regs), u));
        }
        Op::Texture { dst, tex, wrap } => {
            let c = Vec3A::from(textures[tex as usize].sample(ctx.root_uv.x, ctx.root_uv.y, wrap));
            put(regs, dst, 0, c);
            put(regs, dst, 1, splat(c.x));
        }
        Op::Noise {
            dst,
            seed,
            octaves,
            freq,
            scalp_freq,
            min,
            max,
        } => {
            let (f, sf) = (freq.get(regs).x, scalp_freq.get(regs).x);
            let p = Vec3::new(ctx.t * f, ctx.root_uv.x * sf, ctx.root_uv.y * sf);
            let n = value_noise(p, seed, octaves);
            put(regs, dst, 0, lerp(min.get(regs), max.get(regs), splat(n)));
        }
        Op::Mix { dst, a, b, f } => {
            put(
                regs,
                dst,
                0,
                lerp(a.get(regs), b.get(regs), splat(f.get(regs).x)),
            );
        }
        Op::Math { dst, op, a, b, c } => {
            let (a, b) = (a.get(regs), b.get(regs));
            put(
                regs,
                dst,
                0,
                match op {
                    MathOp::Add => a + b,
                    MathOp::Subtract => a - b,
                    MathOp::Multiply => a * b,
                    MathOp::Divide => Vec3A::select(b.cmpeq(Vec3A::ZERO), Vec3A::ZERO, a / b),
                    MathOp::Power => {
                        let a = a.max(Vec3A::ZERO);
                        Vec3A::new(a.x.powf(b.x), a.y.powf(b.y), a.z.powf(b.z))
                    }
                    MathOp::Min => a.min(b),
                    MathOp::Max => a.max(b),
                    MathOp::Clamp => a.max(b).min(c.get(regs)),
                },
            );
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
            let (lo, hi) = (from_min.get(regs).x, from_max.get(regs).x);
            let span = hi - lo;
            let mut s = if span != 0.0 {
                (v.get(regs) - splat(lo)) / span
            } else {
                Vec3A::select(v.get(regs).cmpge(splat(lo)), Vec3A::ONE, Vec3A::ZERO)
            };
            if clamp {
                s = s.clamp(Vec3A::ZERO, Vec3A::ONE);
            }
            put(regs, dst, 0, lerp(to_min.get(regs), to_max.get(regs), s));
        }
        Op::Hsv { dst, c, h, s, v } => {
            let (hh, ss, vv) = rgb_to_hsv(c.get(regs).max(Vec3A::ZERO).into());
            put(
                regs,
                dst,
                0,
                Vec3A::from(hsv_to_rgb(
                    hh + h.get(regs).x / 360.0,
                    (ss * s.get(regs).x).clamp(0.0, 1.0),
                    vv * v.get(regs).x,
                )),
            );
        }
        Op::GlintNoise {
            dst,
            key_angle,
            key_intensity,
            amin,
            amax,
            intensity,
            jitter,
        } => {
            let (lo, hi) = (amin.get(regs).x, amax.get(regs).x);
            let u = keyed_random(key_angle, ctx.strand);
            let a = lo + (hi - lo) * u;
            let a = fast_floor(a / GLINT_ANGLE_STEP_DEG + 0.5) * GLINT_ANGLE_STEP_DEG;
            let k = keyed_random(key_intensity, ctx.strand);
            let j = jitter.get(regs).x;
            put(regs, dst, 0, splat(a));
            put(
                regs,
                dst,
                1,
                splat(intensity.get(regs).x * (1.0 + j * (2.0 * k - 1.0)).max(0.0)),
            );
        }
        Op::SigmaMelanin { dst, eu, pheo } => {
            put(
                regs,
                dst,
                0,
                sigma_a_from_concentration(eu.get(regs).x, pheo.get(regs).x).into(),
            );
        }
        Op::SigmaColor { dst, color, beta_n } => {
            let c = color.get(regs).clamp(Vec3A::splat(1e-4), Vec3A::ONE);
            put(
                regs,
                dst,
                0,
                sigma_a_from_reflectance(c.into(), beta_n.get(regs).x).into(),
            );
        }
    }
}

/// The registers an op reads, and its first destination with the number it writes.
pub(super) fn operands(op: &mut Op) -> (Vec<&mut R>, &mut u16, usize) {
    match op {
        Op::Info { dst } => (vec![], dst, 3),
        Op::Gradient {
            dst,
            root,
            tip,
            start,
            end,
            ..
        } => (vec![root, tip, start, end], dst, 1),
        Op::StrandRandom {
            dst,
            min,
            max,
            cmin,
            cmax,
            ..
        } => (vec![min, max, cmin, cmax], dst, 2),
        Op::Texture { dst, .. } => (vec![], dst, 2),
        Op::Noise {
            dst,
            freq,
            scalp_freq,
            min,
            max,
            ..
        } => (vec![freq, scalp_freq, min, max], dst, 1),
        Op::Mix { dst, a, b, f } => (vec![a, b, f], dst, 1),
        Op::Math { dst, a, b, c, .. } => (vec![a, b, c], dst, 1),
        Op::Remap {
            dst,
            v,
            from_min,
            from_max,
            to_min,
            to_max,
            ..
        } => (vec![v, from_min, from_max, to_min, to_max], dst, 1),
        Op::Hsv { dst, c, h, s, v } => (vec![c, h, s, v], dst, 1),
        Op::GlintNoise {
            dst,
            amin,
            amax,
            intensity,
            jitter,
            ..
        } => (vec![amin, amax, intensity, jitter], dst, 2),
        Op::SigmaMelanin { dst, eu, pheo } => (vec![eu, pheo], dst, 1),
        Op::SigmaColor { dst, color, beta_n } => (vec![color, beta_n], dst, 1),
    }
}

/// `op` with its destination register(s) starting at `base`.
pub(super) fn rebase(op: Op, base: u16) -> Op {
    let mut op = op;
    match &mut op {
        Op::Info { dst }
        | Op::Gradient { dst, .. }
        | Op::StrandRandom { dst, .. }
        | Op::Texture { dst, .. }
        | Op::Noise { dst, .. }
        | Op::Mix { dst, .. }
        | Op::Math { dst, .. }
        | Op::Remap { dst, .. }
        | Op::Hsv { dst, .. }
        | Op::GlintNoise { dst, .. }
        | Op::SigmaMelanin { dst, .. }
        | Op::SigmaColor { dst, .. } => *dst = base,
    }
    op
}
