//! The compiler: constant folding and a flat per-point program.
//!
//! Everything that does not depend on the shading context is evaluated once at compile time
//! and written into a template [`Material`]. What remains is a `Vec<Op>` over a small register
//! file (every register is an RGB triple; floats are stored splatted) followed by a list of
//! patches writing registers into fields of a copy of the template. Per shading point that is
//! one match per op and per patch: no allocation, no hash lookup, no dynamic dispatch.
//!
//! [`CompiledMaterial::material_in`] runs the whole program in a caller-owned
//! [`MaterialScratch`] instead: its registers hold the constants and its material the template
//! from the start, and every point writes the same varying registers and slots, so nothing is
//! copied per point. That is the renderer's path, and it runs a program lowered further:
//! ops with constant operands specialised (`direct`: constants read from the instruction,
//! arithmetic on constants alone done once, `strand_info` read from the context), and, on
//! contexts with `t` and root UV in [0, 1], patches whose value range analysis (`range`)
//! proves inside the hard range written without their clamp, single-set ones from a slot
//! table. Every shortcut computes the same f32 operations, so results are bit-identical.
//!
//! The program is also split in a per-strand part (ops and patches that read only the strand
//! id and root UV) and a per-point part. A renderer that shades many points of one strand may
//! call [`CompiledMaterial::strand_values`] once per strand and
//! [`CompiledMaterial::material_at_with`] per point (bit-identical to `material_at`, which
//! stays the simple entry point); the values must come from the same compiled material.

mod direct;
mod range;
pub mod view;

use crate::diag::{Diagnostic, Diagnostics};
use crate::doc::{Document, InputValue, NodeDoc};
use crate::registry::{DefaultValue, InputDef, LobeKind, NodeType};
use crate::texture::{Texture, Wrap};
use crate::validate::{analyze, literal_or_default, Analysis};
use glam::{Vec2, Vec3, Vec3A};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, MultipleParams};
use tress_shading::energy::Normalization;
use tress_shading::hash::mix64;
#[cfg(test)]
use tress_shading::hash::unit_random;
use tress_shading::material::Material;
use tress_shading::physical::{
    sigma_a_from_concentration, sigma_a_from_reflectance, PhysicalParams,
};

/// The shading context a graph may depend on (pinned by issue 4).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadingContext {
    /// Strand id (seeds per-strand randomness).
    pub strand: u32,
    /// Position along the strand: 0 at the root, 1 at the tip.
    pub t: f32,
    /// The strand's root UV on the scalp.
    pub root_uv: Vec2,
    /// World position of the shading point.
    pub position: Vec3,
}

/// Glint angles from `glint_noise` are rounded to this step (degrees) so that the dual
/// scattering table cache, keyed by lobe shape, holds a few dozen shapes instead of one per
/// strand; a 0.5° step is invisible next to glint widths of several degrees.
pub const GLINT_ANGLE_STEP_DEG: f32 = 0.5;

const STREAM_STRAND_RANDOM: u32 = 0x5752;
const STREAM_GLINT_ANGLE: u32 = 0x6e61;
const STREAM_GLINT_INTENSITY: u32 = 0x6e69;

/// Where an operand comes from: folded to a constant, or a register of the per-point program.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Src {
    Const(Vec3),
    Reg(u16),
}

/// A register index of the per-point program (constants live in registers too, preloaded).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct R(u16);

impl R {
    /// The register's value; the mask (a no-op: compaction keeps indices below N) lets the
    /// compiler drop the bounds check.
    #[inline(always)]
    fn get<const N: usize>(self, regs: &[Vec3A; N]) -> Vec3A {
        regs[self.0 as usize & (N - 1)]
    }
}

/// Writes register `dst + k` (masked like [`R::get`]).
#[inline(always)]
fn put<const N: usize>(regs: &mut [Vec3A; N], dst: u16, k: usize, v: Vec3A) {
    regs[(dst as usize + k) & (N - 1)] = v;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MathOp {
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
    fn from_name(s: &str) -> MathOp {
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
enum Op {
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
fn lerp(a: Vec3A, b: Vec3A, s: Vec3A) -> Vec3A {
    // a(1 − s) + b s gives a and b exactly at s = 0 and 1.
    a * (Vec3A::ONE - s) + b * s
}

/// floor without a libm call (x86-64's baseline has no SSE4.1 `roundss`); exact for |x| < 2³¹.
#[inline(always)]
fn fast_floor(x: f32) -> f32 {
    let t = (x as i32) as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The strand-independent part of [`unit_random`]'s key, fixed per op at compile time:
/// `(seed << 32 | strand) ^ mix64(stream)` equals `stream_key(seed, stream) ^ strand`
/// because the strand fills only the low 32 bits the seed leaves zero.
fn stream_key(seed: u32, stream: u32) -> u64 {
    (u64::from(seed) << 32) ^ mix64(u64::from(stream))
}

/// [`unit_random`] from a [`stream_key`]: the same bits, one mix per call.
#[inline(always)]
fn keyed_random(key: u64, strand: u32) -> f32 {
    (mix64(key ^ u64::from(strand)) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

#[inline(always)]
fn splat(x: f32) -> Vec3A {
    Vec3A::splat(x)
}

/// A cheap 32-bit lattice hash for noise (lowbias32): deterministic everywhere.
#[inline(always)]
fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

#[inline(always)]
fn lattice(seed: u32, x: i32, y: i32, z: i32) -> f32 {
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
fn value_noise(p: Vec3, seed: u32, octaves: u32) -> f32 {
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

fn rgb_to_hsv(c: Vec3) -> (f32, f32, f32) {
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

fn hsv_to_rgb(h: f32, s: f32, v: f32) -> Vec3 {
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
fn run<const N: usize>(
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

/// Which lobe set a field belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Set {
    Single,
    Multiple,
}

/// A scalar or color slot of the material that a varying input writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Field {
    Color(Set, LobeKind),
    Intensity(Set, LobeKind),
    Shift(Set, LobeKind),
    Width(Set, LobeKind),
    AzimuthalWidth(Set, LobeKind),
    AngleMin(Set),
    AngleMax(Set),
    Seed(Set),
    ForwardColor,
    ForwardIntensity,
    BackColor,
    BackIntensity,
    BackShift,
    BackWidth,
    DF,
    DB,
    SigmaA,
    Eta,
    BetaM,
    BetaN,
    Alpha,
}

fn lobes_of(m: &mut Material, set: Set) -> Option<&mut AfcParams> {
    match (m, set) {
        (Material::Afc(a), Set::Single) => Some(&mut a.single),
        (Material::Afc(a), Set::Multiple) => a.multiple.as_mut().map(|mp| &mut mp.lobes),
        _ => None,
    }
}

fn multiple_of(m: &mut Material) -> Option<&mut MultipleParams> {
    match m {
        Material::Afc(a) => a.multiple.as_mut(),
        Material::Physical { multiple, .. } => multiple.as_mut(),
    }
}

/// Writes `v` (a splatted float or a color) into field `f` of `m`.
#[inline]
fn write_field(m: &mut Material, f: Field, v: Vec3) {
    use Field::*;
    match f {
        Color(set, k)
        | Intensity(set, k)
        | Shift(set, k)
        | Width(set, k)
        | AzimuthalWidth(set, k) => {
            let Some(p) = lobes_of(m, set) else { return };
            let x = v.x;
            match (f, k) {
                (Color(..), LobeKind::R) => p.r.color = v,
                (Color(..), LobeKind::Tt) => p.tt.color = v,
                (Color(..), LobeKind::Trt) => p.trt.color = v,
                (Color(..), LobeKind::Glints) => p.glints.color = Some(v),
                (Intensity(..), LobeKind::R) => p.r.intensity = x,
                (Intensity(..), LobeKind::Tt) => p.tt.intensity = x,
                (Intensity(..), LobeKind::Trt) => p.trt.intensity = x,
                (Intensity(..), LobeKind::Glints) => p.glints.intensity = x,
                (Shift(..), LobeKind::R) => p.r.shift = x,
                (Shift(..), LobeKind::Tt) => p.tt.shift = x,
                (Shift(..), _) => p.trt.shift = x,
                (Width(..), LobeKind::R) => p.r.width = x,
                (Width(..), LobeKind::Tt) => p.tt.width = x,
                (Width(..), _) => p.trt.width = x,
                (AzimuthalWidth(..), LobeKind::Glints) => p.glints.azimuthal_width = x,
                (AzimuthalWidth(..), _) => p.tt.azimuthal_width = x,
                _ => {}
            }
        }
        AngleMin(set) => {
            if let Some(p) = lobes_of(m, set) {
                p.glints.angle_min = v.x;
            }
        }
        AngleMax(set) => {
            if let Some(p) = lobes_of(m, set) {
                p.glints.angle_max = v.x;
            }
        }
        Seed(set) => {
            if let Some(p) = lobes_of(m, set) {
                p.seed = v.x as u32;
            }
        }
        ForwardColor | ForwardIntensity | BackColor | BackIntensity | BackShift | BackWidth
        | DF | DB => {
            if let Some(mp) = multiple_of(m) {
                write_dual(mp, f, v);
            }
        }
        SigmaA | Eta | BetaM | BetaN | Alpha => {
            let Material::Physical { params, .. } = m else {
                return;
            };
            match f {
                SigmaA => params.sigma_a = v,
                Eta => params.eta = v.x,
                BetaM => params.beta_m = v.x,
                BetaN => params.beta_n = v.x,
                _ => params.alpha_deg = v.x,
            }
        }
    }
}

/// A lobe-set field a patch writes, resolved from [`Field`] at compile time so the per-point
/// write is one flat jump (no nested set / lobe-kind matching).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    RColor,
    TtColor,
    TrtColor,
    GlintsColor,
    RIntensity,
    TtIntensity,
    TrtIntensity,
    GlintsIntensity,
    RShift,
    TtShift,
    TrtShift,
    RWidth,
    TtWidth,
    TrtWidth,
    GlintsAzimuthalWidth,
    TtAzimuthalWidth,
    AngleMin,
    AngleMax,
    /// Both glint angles from one register (`glint_noise`'s angle linked to both).
    AngleBoth,
    Seed,
}

/// The lobe set and slot of a lobe field (`None` for dual and physical fields); the mapping
/// is the one [`write_field`] uses.
fn slot_of(f: Field) -> Option<(Set, Slot)> {
    use Field::*;
    use LobeKind::*;
    let s = match f {
        Color(s, R) => (s, Slot::RColor),
        Color(s, Tt) => (s, Slot::TtColor),
        Color(s, Trt) => (s, Slot::TrtColor),
        Color(s, Glints) => (s, Slot::GlintsColor),
        Intensity(s, R) => (s, Slot::RIntensity),
        Intensity(s, Tt) => (s, Slot::TtIntensity),
        Intensity(s, Trt) => (s, Slot::TrtIntensity),
        Intensity(s, Glints) => (s, Slot::GlintsIntensity),
        Shift(s, R) => (s, Slot::RShift),
        Shift(s, Tt) => (s, Slot::TtShift),
        Shift(s, _) => (s, Slot::TrtShift),
        Width(s, R) => (s, Slot::RWidth),
        Width(s, Tt) => (s, Slot::TtWidth),
        Width(s, _) => (s, Slot::TrtWidth),
        AzimuthalWidth(s, Glints) => (s, Slot::GlintsAzimuthalWidth),
        AzimuthalWidth(s, _) => (s, Slot::TtAzimuthalWidth),
        AngleMin(s) => (s, Slot::AngleMin),
        AngleMax(s) => (s, Slot::AngleMax),
        Seed(s) => (s, Slot::Seed),
        _ => return None,
    };
    Some(s)
}

/// Writes `v` into slot `s` of lobe set `p` (one flat match).
#[inline(always)]
fn write_slot(p: &mut AfcParams, s: Slot, v: Vec3) {
    let x = v.x;
    match s {
        Slot::RColor => p.r.color = v,
        Slot::TtColor => p.tt.color = v,
        Slot::TrtColor => p.trt.color = v,
        Slot::GlintsColor => p.glints.color = Some(v),
        Slot::RIntensity => p.r.intensity = x,
        Slot::TtIntensity => p.tt.intensity = x,
        Slot::TrtIntensity => p.trt.intensity = x,
        Slot::GlintsIntensity => p.glints.intensity = x,
        Slot::RShift => p.r.shift = x,
        Slot::TtShift => p.tt.shift = x,
        Slot::TrtShift => p.trt.shift = x,
        Slot::RWidth => p.r.width = x,
        Slot::TtWidth => p.tt.width = x,
        Slot::TrtWidth => p.trt.width = x,
        Slot::GlintsAzimuthalWidth => p.glints.azimuthal_width = x,
        Slot::TtAzimuthalWidth => p.tt.azimuthal_width = x,
        Slot::AngleMin => p.glints.angle_min = x,
        Slot::AngleMax => p.glints.angle_max = x,
        Slot::AngleBoth => {
            p.glints.angle_min = x;
            p.glints.angle_max = x;
        }
        Slot::Seed => p.seed = x as u32,
    }
}

/// Writes `v` into multiple-scattering control `f`.
#[inline(always)]
fn write_dual(mp: &mut MultipleParams, f: Field, v: Vec3) {
    use Field::*;
    match f {
        ForwardColor => mp.forward_color = v,
        ForwardIntensity => mp.forward_intensity = v.x,
        BackColor => mp.back_color = v,
        BackIntensity => mp.back_intensity = v.x,
        BackShift => mp.back_shift_deg = v.x,
        BackWidth => mp.back_width_deg = v.x,
        DF => mp.d_f = v.x,
        DB => mp.d_b = v.x,
        _ => {}
    }
}

/// A varying input: register `reg` written into `field`, clamped to the input's hard range
/// (maps may compute anything); non-finite values fall back to the default.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Patch {
    field: Field,
    reg: R,
    lo: f32,
    hi: f32,
    fallback: Vec3A,
    /// The value varies along the strand (else it is fixed per strand).
    per_point: bool,
}

impl Patch {
    #[inline(always)]
    fn value<const N: usize>(&self, regs: &[Vec3A; N]) -> Vec3 {
        let v = self.reg.get(regs);
        let c = v.clamp(Vec3A::splat(self.lo), Vec3A::splat(self.hi));
        Vec3A::select(v.is_finite_mask(), c, self.fallback).into()
    }
}

/// A patch lowered for the per-point loop: its target resolved to `T` and its range
/// pre-splatted (the same clamp and fallback as [`Patch::value`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lowered<T> {
    target: T,
    reg: R,
    lo: Vec3A,
    hi: Vec3A,
    fallback: Vec3A,
}

impl<T: Copy> Lowered<T> {
    fn new(p: &Patch, target: T) -> Self {
        Lowered {
            target,
            reg: p.reg,
            lo: Vec3A::splat(p.lo),
            hi: Vec3A::splat(p.hi),
            fallback: p.fallback,
        }
    }

    #[inline(always)]
    fn value<const N: usize>(&self, regs: &[Vec3A; N]) -> Vec3 {
        let v = self.reg.get(regs);
        let c = v.clamp(self.lo, self.hi);
        Vec3A::select(v.is_finite_mask(), c, self.fallback).into()
    }

    /// [`Lowered::value`], or the bare register when `CHECK` is off (range analysis proved
    /// the clamp and the fallback leave it unchanged).
    #[inline(always)]
    fn value_if<const CHECK: bool, const N: usize>(&self, regs: &[Vec3A; N]) -> Vec3 {
        if CHECK {
            self.value(regs)
        } else {
            self.reg.get(regs).into()
        }
    }
}

/// The patches of an AFC material split by destination, so each loop is one flat match.
#[derive(Clone, Debug, Default, PartialEq)]
struct AfcPatches {
    single: Vec<Lowered<Slot>>,
    /// Single-set patches also write the multiple set (linked coupling, in place of copying
    /// the whole lobe set after the patches).
    mirror: bool,
    multiple: Vec<Lowered<Slot>>,
    dual: Vec<Lowered<Field>>,
}

impl AfcPatches {
    fn is_empty(&self) -> bool {
        self.single.is_empty() && self.multiple.is_empty() && self.dual.is_empty()
    }

    /// Writes the patches into `a`, each one jump to its field.
    #[inline(always)]
    fn apply<const CHECK: bool, const N: usize>(&self, a: &mut AfcMaterial, regs: &[Vec3A; N]) {
        match (&mut a.multiple, self.mirror) {
            (Some(mp), true) => {
                for p in &self.single {
                    let v = p.value_if::<CHECK, N>(regs);
                    write_slot(&mut a.single, p.target, v);
                    write_slot(&mut mp.lobes, p.target, v);
                }
            }
            _ => {
                for p in &self.single {
                    write_slot(&mut a.single, p.target, p.value_if::<CHECK, N>(regs));
                }
            }
        }
        if let Some(mp) = &mut a.multiple {
            for p in &self.multiple {
                write_slot(&mut mp.lobes, p.target, p.value_if::<CHECK, N>(regs));
            }
            for p in &self.dual {
                write_dual(mp, p.target, p.value_if::<CHECK, N>(regs));
            }
        }
    }

    fn lower(patches: &[Patch]) -> Self {
        let mut out = AfcPatches::default();
        for p in patches {
            match slot_of(p.field) {
                Some((Set::Single, s)) => out.single.push(Lowered::new(p, s)),
                Some((Set::Multiple, s)) => out.multiple.push(Lowered::new(p, s)),
                None => out.dual.push(Lowered::new(p, p.field)),
            }
        }
        out
    }
}

/// How a material input varies over the hair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variation {
    /// The same everywhere (folded at compile time).
    Constant,
    /// Per strand (strand id or root UV).
    PerStrand,
    /// Per shading point (along the strand).
    PerPoint,
}

/// One input of the compiled material, for summaries and UIs.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialInput {
    /// Field path, e.g. `trt.color`, `multiple.back_intensity`, `physical.sigma_a`.
    pub field: String,
    /// Node id and input that set it (`None`: an unset default).
    pub source: Option<(String, String)>,
    /// How it varies.
    pub variation: Variation,
    /// The constant value (splatted for numbers) when constant.
    pub value: Option<Vec3>,
}

/// Dependency flags of a value on the shading context.
const DEP_STRAND: u8 = 1;
const DEP_POINT: u8 = 2;

fn variation(flags: u8) -> Variation {
    if flags & DEP_POINT != 0 {
        Variation::PerPoint
    } else if flags != 0 {
        Variation::PerStrand
    } else {
        Variation::Constant
    }
}

/// The register file sizes run from the stack (powers of two: see [`R::get`]).
const SIZE_CLASSES: [usize; 7] = [16, 32, 64, 128, 256, 512, 1024];
/// The smallest register file of a [`MaterialScratch`]: 256 registers (4 KiB, allocated once
/// per scratch) make every index a byte.
const SCRATCH_MIN_REGS: usize = 256;
/// Registers of the compile-time file (constants and folded values included).
const MAX_COMPILE_REGS: usize = 4096;

/// Ops to run and patches to apply: the whole program, or its per-strand or per-point part.
#[derive(Clone, Debug, Default)]
struct Plan {
    ops: Vec<Op>,
    /// Patches lowered for an AFC template (empty for a physical one).
    afc: AfcPatches,
    /// Patches of a physical template (written through [`write_field`]).
    physical: Vec<Patch>,
}

impl Plan {
    /// The ops and patches whose per-point flag passes `keep`, in program order (a per-strand
    /// op never reads a per-point value, so running the per-strand part first is exact).
    fn select(
        ops: &[Op],
        op_per_point: &[bool],
        patches: &[Patch],
        afc: bool,
        keep: impl Fn(bool) -> bool,
    ) -> Plan {
        let ops = ops
            .iter()
            .zip(op_per_point)
            .filter(|(_, &pp)| keep(pp))
            .map(|(o, _)| o.clone())
            .collect();
        let patches: Vec<Patch> = patches
            .iter()
            .filter(|p| keep(p.per_point))
            .copied()
            .collect();
        if afc {
            Plan {
                ops,
                afc: AfcPatches::lower(&patches),
                physical: Vec::new(),
            }
        } else {
            Plan {
                ops,
                afc: AfcPatches::default(),
                physical: patches,
            }
        }
    }
}

/// The per-strand part of a material's evaluation, from [`CompiledMaterial::strand_values`]:
/// the template with every per-strand input written in, and the program's registers after its
/// per-strand ops ran. Valid for every point of one strand (same strand id and root UV).
#[derive(Clone, Debug, PartialEq)]
pub struct StrandValues {
    material: Material,
    regs: Vec<Vec3A>,
}

impl StrandValues {
    /// The material with its per-strand inputs written in (per-point inputs still hold the
    /// template's values): the whole material when [`CompiledMaterial::variation`] is not
    /// `PerPoint`.
    pub fn material(&self) -> &Material {
        &self.material
    }
}

/// A scratch evaluation's AFC patches on a context the range analysis covers.
#[derive(Clone, Debug)]
struct FastPatches {
    /// The exact patches of the single set (the lobe set most graphs vary).
    single: SlotTable,
    /// The other patches proved to pass their clamp and finiteness check unchanged: written
    /// as they are.
    exact: AfcPatches,
    /// The others, checked.
    checked: AfcPatches,
    /// `checked` is not empty.
    any_checked: bool,
}

/// Exact single-set patches as a table: which slots vary and the register of each. Writing
/// them is one predictable branch per slot of the lobe set and a plain store per varying one,
/// instead of a loop with a jump per patch.
#[derive(Clone, Debug, PartialEq)]
struct SlotTable {
    /// Bit `k` set: slot `SLOTS[k]` is written from `reg[k]`.
    mask: u32,
    reg: [R; SLOTS.len()],
}

/// The slots a [`SlotTable`] covers, in its bit order.
const SLOTS: [Slot; 19] = [
    Slot::RColor,
    Slot::TtColor,
    Slot::TrtColor,
    Slot::GlintsColor,
    Slot::RIntensity,
    Slot::TtIntensity,
    Slot::TrtIntensity,
    Slot::GlintsIntensity,
    Slot::RShift,
    Slot::TtShift,
    Slot::TrtShift,
    Slot::RWidth,
    Slot::TtWidth,
    Slot::TrtWidth,
    Slot::GlintsAzimuthalWidth,
    Slot::TtAzimuthalWidth,
    Slot::AngleMin,
    Slot::AngleMax,
    Slot::Seed,
];

impl SlotTable {
    /// The table of `ps` (exact patches, at most one per slot) and the patches it cannot hold.
    fn build(ps: &[Lowered<Slot>]) -> (SlotTable, Vec<Lowered<Slot>>) {
        let mut t = SlotTable {
            mask: 0,
            reg: [R(0); SLOTS.len()],
        };
        let mut rest = Vec::new();
        for p in ps {
            match SLOTS.iter().position(|&s| s == p.target) {
                Some(k) if t.mask & (1 << k) == 0 => {
                    t.mask |= 1 << k;
                    t.reg[k] = p.reg;
                }
                _ => rest.push(*p),
            }
        }
        (t, rest)
    }

    /// Writes the varying slots into `p`, and into `mirror` when `MIRROR` (linked coupling).
    #[inline(always)]
    fn apply<const MIRROR: bool, const N: usize>(
        &self,
        p: &mut AfcParams,
        mut mirror: Option<&mut AfcParams>,
        regs: &[Vec3A; N],
    ) {
        macro_rules! slot {
            ($k:expr, $v:ident => $($field:ident).+ = $val:expr) => {
                if self.mask & (1 << $k) != 0 {
                    let $v: Vec3 = self.reg[$k].get(regs).into();
                    p.$($field).+ = $val;
                    if MIRROR {
                        if let Some(m) = mirror.as_deref_mut() {
                            m.$($field).+ = $val;
                        }
                    }
                }
            };
        }
        slot!(0, v => r.color = v);
        slot!(1, v => tt.color = v);
        slot!(2, v => trt.color = v);
        slot!(3, v => glints.color = Some(v));
        slot!(4, v => r.intensity = v.x);
        slot!(5, v => tt.intensity = v.x);
        slot!(6, v => trt.intensity = v.x);
        slot!(7, v => glints.intensity = v.x);
        slot!(8, v => r.shift = v.x);
        slot!(9, v => tt.shift = v.x);
        slot!(10, v => trt.shift = v.x);
        slot!(11, v => r.width = v.x);
        slot!(12, v => tt.width = v.x);
        slot!(13, v => trt.width = v.x);
        slot!(14, v => glints.azimuthal_width = v.x);
        slot!(15, v => tt.azimuthal_width = v.x);
        slot!(16, v => glints.angle_min = v.x);
        slot!(17, v => glints.angle_max = v.x);
        slot!(18, v => seed = v.x as u32);
    }
}

/// Exact (unchecked) patches with the two glint angles written from one register as one
/// patch: both fields get the same value as before, one dispatch instead of two.
fn merge_angles(ps: &[Lowered<Slot>]) -> Vec<Lowered<Slot>> {
    let of = |s: Slot| ps.iter().find(|p| p.target == s).map(|p| p.reg);
    match (of(Slot::AngleMin), of(Slot::AngleMax)) {
        (Some(a), Some(b)) if a == b => {
            let mut out: Vec<Lowered<Slot>> = ps
                .iter()
                .filter(|p| p.target != Slot::AngleMax)
                .copied()
                .collect();
            for p in &mut out {
                if p.target == Slot::AngleMin {
                    p.target = Slot::AngleBoth;
                }
            }
            out
        }
        _ => ps.to_vec(),
    }
}

/// Source of [`CompiledMaterial`] ids.
static NEXT_MATERIAL_ID: AtomicU64 = AtomicU64::new(1);

/// Reusable evaluation state for one [`CompiledMaterial`] (from
/// [`CompiledMaterial::scratch`]): the register file with its constants written once and a
/// material initialised from the template once. Every point writes the same varying registers
/// and material slots, so [`CompiledMaterial::material_in`] writes only those: no per-point
/// copy of the register file or of the template. One per thread (or per tile).
#[derive(Clone, Debug)]
pub struct MaterialScratch {
    owner: u64,
    regs: Box<[Vec3A]>,
    material: Material,
}

/// A compiled material graph: a constant-folded template and the per-point program.
#[derive(Clone, Debug)]
pub struct CompiledMaterial {
    name: String,
    template: Material,
    ops: Vec<Op>,
    patches: Vec<Patch>,
    /// The whole program, lowered for the template's kind.
    full: Plan,
    /// The part of the program that is fixed per strand.
    strand: Plan,
    /// The part that varies along the strand.
    point: Plan,
    /// The whole program for a [`MaterialScratch`]: with linked coupling the single-set
    /// patches also write the multiple set (the scratch's material is never re-copied).
    direct: Plan,
    /// The whole program for a [`MaterialScratch`], constant operands specialised.
    dops: Vec<direct::DOp>,
    /// `direct`'s AFC patches split by what range analysis proved (None: nothing proved).
    fast: Option<Box<FastPatches>>,
    /// Tells this material's scratches from other materials' (clones share it: same program).
    id: u64,
    /// With linked coupling the multiple-scattering lobes mirror the single set per point.
    mirror_lobes: bool,
    textures: Vec<Arc<Texture>>,
    /// The register file before a point's program runs: constants preloaded, padded to the
    /// size class the program runs in.
    init: Vec<Vec3A>,
    inputs: Vec<MaterialInput>,
    node_count: usize,
    used_nodes: usize,
    output: String,
}

impl CompiledMaterial {
    /// Whether the material is the same at every shading point.
    pub fn is_constant(&self) -> bool {
        self.ops.is_empty() && self.patches.is_empty()
    }

    /// The material at a shading point: the template with the varying inputs written in.
    #[inline]
    pub fn material_at(&self, ctx: &ShadingContext) -> Material {
        let mut m = self.template;
        if !self.is_constant() {
            // The copy stays in the caller's result slot; the program patches it in place.
            self.varying_onto(ctx, &mut m);
        }
        m
    }

    #[inline(never)]
    fn varying_onto(&self, ctx: &ShadingContext, m: &mut Material) {
        self.eval(&self.full, &self.init, ctx, m);
    }

    /// A fresh evaluation state for [`CompiledMaterial::material_in`].
    pub fn scratch(&self) -> MaterialScratch {
        let mut regs = self.init.clone();
        if !regs.is_empty() && regs.len() < SCRATCH_MIN_REGS {
            // Indices then fit a byte: each register access is one byte load, no mask.
            regs.resize(SCRATCH_MIN_REGS, Vec3A::ZERO);
        }
        MaterialScratch {
            owner: self.id,
            regs: regs.into_boxed_slice(),
            material: self.template,
        }
    }

    /// The material at a shading point, evaluated in `scratch` (bit-identical to
    /// [`CompiledMaterial::material_at`], without its copies): the fast path for renderers.
    /// A scratch made by another material is re-initialised for this one.
    #[inline]
    pub fn material_in<'s>(
        &self,
        scratch: &'s mut MaterialScratch,
        ctx: &ShadingContext,
    ) -> &'s Material {
        if scratch.owner != self.id {
            *scratch = self.scratch();
        }
        if !self.is_constant() {
            self.scratch_onto(ctx, scratch);
        }
        &scratch.material
    }

    #[inline(never)]
    fn scratch_onto(&self, ctx: &ShadingContext, scratch: &mut MaterialScratch) {
        let MaterialScratch { regs, material, .. } = scratch;
        macro_rules! run_direct {
            ($n:literal) => {
                if let Ok(r) = <&mut [Vec3A; $n]>::try_from(&mut regs[..]) {
                    self.run_direct(ctx, r, material);
                }
            };
        }
        match regs.len() {
            SCRATCH_MIN_REGS => run_direct!(256),
            512 => run_direct!(512),
            _ => run_direct!(1024),
        }
    }

    /// The per-strand part of the evaluation for the strand of `ctx` (its `strand` and
    /// `root_uv`; `t` and `position` are not read). A renderer shading many points of one
    /// strand calls this once per strand and [`CompiledMaterial::material_at_with`] per
    /// point, which runs only the per-point ops (bit-identical to `material_at`).
    pub fn strand_values(&self, ctx: &ShadingContext) -> StrandValues {
        let mut material = self.template;
        let mut regs = self.init.clone();
        if !self.is_constant() {
            macro_rules! run_strand {
                ($n:literal) => {
                    if let Ok(r) = <&mut [Vec3A; $n]>::try_from(&mut regs[..]) {
                        self.eval_into(&self.strand, ctx, r, &mut material);
                    }
                };
            }
            match regs.len() {
                16 => run_strand!(16),
                32 => run_strand!(32),
                64 => run_strand!(64),
                128 => run_strand!(128),
                256 => run_strand!(256),
                512 => run_strand!(512),
                _ => run_strand!(1024),
            }
            self.mirror(&mut material);
        }
        StrandValues { material, regs }
    }

    /// The material at a shading point of the strand `strand` was computed for
    /// ([`CompiledMaterial::strand_values`] with the same strand id and root UV): only the
    /// per-point ops and patches run. Values from another material (a register file of a
    /// different size) fall back to [`CompiledMaterial::material_at`].
    #[inline]
    pub fn material_at_with(&self, strand: &StrandValues, ctx: &ShadingContext) -> Material {
        if self.is_constant() {
            return self.template;
        }
        if strand.regs.len() != self.init.len() {
            return self.material_at(ctx);
        }
        let mut m = strand.material;
        self.point_onto(strand, ctx, &mut m);
        m
    }

    #[inline(never)]
    fn point_onto(&self, strand: &StrandValues, ctx: &ShadingContext, m: &mut Material) {
        self.eval(&self.point, &strand.regs, ctx, m);
    }

    /// Runs `plan` on a stack copy of `start` (registers, `init.len()` of them) into `m`.
    #[inline(always)]
    fn eval(&self, plan: &Plan, start: &[Vec3A], ctx: &ShadingContext, m: &mut Material) {
        // Fixed-size register files live on the stack and start as one copy of `start`.
        match start.len() {
            16 => self.eval_fixed::<16>(plan, start, ctx, m),
            32 => self.eval_fixed::<32>(plan, start, ctx, m),
            64 => self.eval_fixed::<64>(plan, start, ctx, m),
            128 => self.eval_fixed::<128>(plan, start, ctx, m),
            256 => self.eval_fixed::<256>(plan, start, ctx, m),
            512 => self.eval_fixed::<512>(plan, start, ctx, m),
            _ => self.eval_fixed::<1024>(plan, start, ctx, m),
        }
        self.mirror(m);
    }

    /// With linked coupling, copies the single-scattering lobes to the multiple set.
    #[inline(always)]
    fn mirror(&self, m: &mut Material) {
        if self.mirror_lobes {
            if let Material::Afc(AfcMaterial {
                single,
                multiple: Some(mp),
            }) = m
            {
                mp.lobes = *single;
            }
        }
    }

    #[inline(always)]
    fn eval_fixed<const N: usize>(
        &self,
        plan: &Plan,
        start: &[Vec3A],
        ctx: &ShadingContext,
        m: &mut Material,
    ) {
        // `start` has exactly N entries (compile pads `init`), so this is one copy.
        let mut regs: [Vec3A; N] = <[Vec3A; N]>::try_from(start).unwrap_or([Vec3A::ZERO; N]);
        self.eval_into(plan, ctx, &mut regs, m);
    }

    #[inline(always)]
    fn eval_into<const N: usize>(
        &self,
        plan: &Plan,
        ctx: &ShadingContext,
        regs: &mut [Vec3A; N],
        m: &mut Material,
    ) {
        for op in &plan.ops {
            run(op, regs, ctx, &self.textures);
        }
        Self::apply_patches(plan, regs, m);
    }

    /// Writes `plan`'s patches into `m` (matching the material once).
    #[inline(always)]
    fn apply_patches<const N: usize>(plan: &Plan, regs: &[Vec3A; N], m: &mut Material) {
        match m {
            Material::Afc(a) => plan.afc.apply::<true, N>(a, regs),
            Material::Physical { .. } => {
                for p in &plan.physical {
                    write_field(m, p.field, p.value(regs));
                }
            }
        }
    }

    /// The whole program in a scratch's registers: on a context the range analysis covers,
    /// the patches it proved exact skip their checks.
    #[inline(always)]
    fn run_direct<const N: usize>(
        &self,
        ctx: &ShadingContext,
        regs: &mut [Vec3A; N],
        m: &mut Material,
    ) {
        for op in &self.dops {
            direct::run_direct_op(op, regs, ctx, &self.textures);
        }
        if let (Some(fast), Material::Afc(a)) = (&self.fast, &mut *m) {
            if range::context_is_covered(ctx) {
                let AfcMaterial { single, multiple } = &mut *a;
                let lobes = multiple.as_mut().map(|mp| &mut mp.lobes);
                if fast.exact.mirror {
                    fast.single.apply::<true, N>(single, lobes, regs);
                } else {
                    fast.single.apply::<false, N>(single, lobes, regs);
                }
                fast.exact.apply::<false, N>(a, regs);
                if fast.any_checked {
                    fast.checked.apply::<true, N>(a, regs);
                }
                return;
            }
        }
        Self::apply_patches(&self.direct, regs, m);
    }

    /// The material when it is constant.
    pub fn constant_material(&self) -> Option<&Material> {
        self.is_constant().then_some(&self.template)
    }

    /// The constant-folded template every point starts from (varying fields hold the
    /// defaults of their inputs until a point's program writes them).
    pub fn template(&self) -> &Material {
        &self.template
    }

    /// How the material as a whole varies: `Constant`, `PerStrand` (a renderer may prepare
    /// one shader per strand) or `PerPoint`.
    pub fn variation(&self) -> Variation {
        let v = self.inputs.iter().map(|i| i.variation);
        if v.clone().any(|x| x == Variation::PerPoint) {
            Variation::PerPoint
        } else if v.clone().any(|x| x == Variation::PerStrand) {
            Variation::PerStrand
        } else {
            Variation::Constant
        }
    }

    /// The material's inputs with their variation and source (what `summary` prints).
    pub fn inputs(&self) -> &[MaterialInput] {
        &self.inputs
    }

    /// Number of instructions in the per-point program.
    pub fn program_len(&self) -> usize {
        self.ops.len() + self.patches.len()
    }

    /// A human summary for `tress check`: nodes, output, and which inputs are constant and
    /// which vary per strand or per point (and from which node).
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let kind = match &self.template {
            Material::Afc(a) if a.multiple.is_some() => "AFC, single + multiple scattering",
            Material::Afc(_) => "AFC, single scattering only",
            Material::Physical {
                multiple: Some(_), ..
            } => "physical, single + multiple scattering",
            Material::Physical { .. } => "physical, single scattering only",
        };
        let _ = writeln!(
            s,
            "material \"{}\": {} nodes ({} used), output '{}' ({kind})",
            self.name, self.node_count, self.used_nodes, self.output
        );
        let varying: Vec<&MaterialInput> = self
            .inputs
            .iter()
            .filter(|i| i.variation != Variation::Constant)
            .collect();
        let constant: Vec<&MaterialInput> = self
            .inputs
            .iter()
            .filter(|i| i.variation == Variation::Constant)
            .collect();
        if varying.is_empty() {
            let _ = writeln!(s, "constant: the material is the same at every point");
        } else {
            let _ = writeln!(
                s,
                "varying inputs ({}; per-point program of {} steps over {} registers):",
                varying.len(),
                self.program_len(),
                self.init.len()
            );
            for i in &varying {
                let how = match i.variation {
                    Variation::PerPoint => "per point",
                    _ => "per strand",
                };
                let src = i
                    .source
                    .as_ref()
                    .map(|(n, inp)| format!(" (from node '{n}', input '{inp}')"))
                    .unwrap_or_default();
                let _ = writeln!(s, "  {:<28} varies {how}{src}", i.field);
            }
        }
        let _ = writeln!(s, "constant inputs ({}):", constant.len());
        for i in &constant {
            let v = i.value.unwrap_or(Vec3::ZERO);
            let val = if v.x == v.y && v.y == v.z {
                format!("{}", v.x)
            } else {
                format!("[{}, {}, {}]", v.x, v.y, v.z)
            };
            let _ = writeln!(s, "  {:<28} = {val}", i.field);
        }
        s
    }
}

/// Compiles a document: validates it (every error at once), then folds constants and builds
/// the per-point program. Texture paths are relative to `base_dir`.
pub fn compile(doc: &Document, base_dir: &Path) -> Result<CompiledMaterial, Diagnostics> {
    let (diags, analysis) = analyze(doc, base_dir);
    if !diags.is_empty() {
        return Err(diags);
    }
    let Some(out) = analysis.output else {
        return Err(Diagnostic::global("no output node").into());
    };
    Compiler::new(&analysis).build(out)
}

/// Loads, validates and compiles a graph file; diagnostics carry the file name and the line
/// and column of the node / input concerned.
pub fn compile_file(path: &Path) -> Result<CompiledMaterial, Diagnostics> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        Diagnostics::from(Diagnostic::global(format!("cannot read the file: {e}")))
            .with_origin(&origin)
    })?;
    let doc = crate::doc::load_str(&text, &origin)?;
    let base = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    compile(&doc, base).map_err(|d| d.with_origin(&origin).locate_in(&text))
}

struct Compiler<'a, 'd> {
    an: &'a Analysis<'d>,
    /// Per node: the Src of each output (None: not yet compiled or not a map).
    outs: Vec<Option<Vec<(Src, u8)>>>,
    ops: Vec<Op>,
    /// Per op of `ops`: whether it depends on the position along the strand.
    op_per_point: Vec<bool>,
    /// The register file at compile time: constants, folded values and outputs.
    init: Box<[Vec3A; MAX_COMPILE_REGS]>,
    /// Registers allocated in `init`.
    n_regs: usize,
    /// More registers were needed than `MAX_COMPILE_REGS`.
    overflow: bool,
    /// Constant registers by value bits, so repeated constants share a register.
    consts: HashMap<[u32; 3], u16>,
    textures: Vec<Arc<Texture>>,
    patches: Vec<Patch>,
    inputs: Vec<MaterialInput>,
    used: Vec<bool>,
}

impl<'a, 'd> Compiler<'a, 'd> {
    fn new(an: &'a Analysis<'d>) -> Self {
        let n = an.doc.nodes.len();
        Compiler {
            an,
            outs: vec![None; n],
            ops: Vec::new(),
            op_per_point: Vec::new(),
            init: Box::new([Vec3A::ZERO; MAX_COMPILE_REGS]),
            n_regs: 0,
            overflow: false,
            consts: HashMap::new(),
            textures: Vec::new(),
            patches: Vec::new(),
            inputs: Vec::new(),
            used: vec![false; n],
        }
    }

    fn node(&self, i: usize) -> &'d NodeDoc {
        &self.an.doc.nodes[i]
    }

    fn ty(&self, i: usize) -> &'static NodeType {
        // Validation guarantees every node has a known type before compiling.
        self.an.types[i].unwrap_or(&crate::registry::node_types()[0])
    }

    /// The value of a numeric input: its link's output, its literal, or its default.
    fn src(&mut self, i: usize, name: &str) -> (Src, u8) {
        let t = self.ty(i);
        let Some(def) = t.input(name) else {
            return (Src::Const(Vec3::ZERO), 0);
        };
        if let Some(l) = self.an.links[i].get(name).copied() {
            self.compile_node(l.node);
            if let Some(outs) = &self.outs[l.node] {
                return outs[l.output];
            }
            return (Src::Const(Vec3::ZERO), 0);
        }
        (Src::Const(literal_vec(self.node(i), def)), 0)
    }

    fn enum_input(&self, i: usize, name: &str) -> String {
        let def = self.ty(i).input(name);
        match (self.node(i).inputs.get(name), def.map(|d| d.default)) {
            (Some(InputValue::Enum(s)), _) => s.clone(),
            (_, Some(DefaultValue::Enum(e))) => e.to_string(),
            _ => String::new(),
        }
    }

    fn bool_input(&self, i: usize, name: &str) -> bool {
        let def = self.ty(i).input(name);
        match (self.node(i).inputs.get(name), def.map(|d| d.default)) {
            (Some(InputValue::Bool(b)), _) => *b,
            (_, Some(DefaultValue::Bool(b))) => b,
            _ => false,
        }
    }

    /// A literal-only whole number (seeds, octaves): links are evaluated at compile time only
    /// when constant; a varying seed would make the hash stream itself vary.
    fn uint_input(&mut self, i: usize, name: &str) -> u32 {
        let (s, _) = self.src(i, name);
        match s {
            Src::Const(v) => v.x.max(0.0) as u32,
            Src::Reg(_) => 0,
        }
    }

    /// Compiles map node `i` (once), folding it when nothing it reads varies.
    fn compile_node(&mut self, i: usize) {
        if self.outs[i].is_some() {
            return;
        }
        self.used[i] = true;
        let t = self.ty(i);
        let mut deps = 0u8;
        macro_rules! get {
            ($c:expr, $name:expr) => {{
                let (s, f) = $c.src(i, $name);
                deps |= f;
                $c.reg_of(s)
            }};
        }
        let dst = 0u16; // rebased by `emit`
        let op = match t.name {
            "color" | "float" => {
                let (s, f) = self.src(i, "value");
                self.outs[i] = Some(vec![(s, f)]);
                return;
            }
            "strand_info" => {
                deps |= DEP_POINT | DEP_STRAND;
                Op::Info { dst }
            }
            "strand_gradient" => {
                deps |= DEP_POINT;
                Op::Gradient {
                    dst,
                    root: get!(self, "root"),
                    tip: get!(self, "tip"),
                    start: get!(self, "start"),
                    end: get!(self, "end"),
                    smooth: self.enum_input(i, "interpolation") == "smooth",
                }
            }
            "strand_random" => {
                deps |= DEP_STRAND;
                Op::StrandRandom {
                    dst,
                    key: stream_key(self.uint_input(i, "seed"), STREAM_STRAND_RANDOM),
                    min: get!(self, "min"),
                    max: get!(self, "max"),
                    cmin: get!(self, "color_min"),
                    cmax: get!(self, "color_max"),
                }
            }
            "texture" => {
                deps |= DEP_STRAND;
                let tex = match self.an.textures.get(&i) {
                    Some(t) => {
                        self.textures.push(Arc::clone(t));
                        (self.textures.len() - 1) as u16
                    }
                    None => 0,
                };
                Op::Texture {
                    dst,
                    tex,
                    wrap: Wrap::from_name(&self.enum_input(i, "wrap")).unwrap_or(Wrap::Repeat),
                }
            }
            "noise" => {
                deps |= DEP_POINT | DEP_STRAND;
                Op::Noise {
                    dst,
                    seed: self.uint_input(i, "seed"),
                    octaves: self.uint_input(i, "octaves").clamp(1, 8),
                    freq: get!(self, "frequency"),
                    scalp_freq: get!(self, "scalp_frequency"),
                    min: get!(self, "min"),
                    max: get!(self, "max"),
                }
            }
            "mix" => Op::Mix {
                dst,
                a: get!(self, "a"),
                b: get!(self, "b"),
                f: get!(self, "factor"),
            },
            "math" => Op::Math {
                dst,
                op: MathOp::from_name(&self.enum_input(i, "operation")),
                a: get!(self, "a"),
                b: get!(self, "b"),
                c: get!(self, "c"),
            },
            "remap" => Op::Remap {
                dst,
                v: get!(self, "value"),
                from_min: get!(self, "from_min"),
                from_max: get!(self, "from_max"),
                to_min: get!(self, "to_min"),
                to_max: get!(self, "to_max"),
                clamp: self.bool_input(i, "clamp"),
            },
            "hsv_adjust" => Op::Hsv {
                dst,
                c: get!(self, "color"),
                h: get!(self, "hue"),
                s: get!(self, "saturation"),
                v: get!(self, "value"),
            },
            "glint_noise" => {
                deps |= DEP_STRAND;
                let seed = self.uint_input(i, "seed");
                Op::GlintNoise {
                    dst,
                    key_angle: stream_key(seed, STREAM_GLINT_ANGLE),
                    key_intensity: stream_key(seed, STREAM_GLINT_INTENSITY),
                    amin: get!(self, "angle_min"),
                    amax: get!(self, "angle_max"),
                    intensity: get!(self, "intensity"),
                    jitter: get!(self, "jitter"),
                }
            }
            // Structural nodes (lobes, dual, coupling, outputs) are read by `build`.
            _ => {
                self.outs[i] = Some(vec![(Src::Const(Vec3::ZERO), 0); t.outputs.len().max(1)]);
                return;
            }
        };
        let n_out = if t.name == "strand_info" {
            3
        } else {
            t.outputs.len()
        };
        let outs = self.emit(op, n_out, deps);
        self.outs[i] = Some(outs);
    }

    /// A register holding `s`: its own, or a (shared) constant register.
    fn reg_of(&mut self, s: Src) -> R {
        match s {
            Src::Reg(r) => R(r),
            Src::Const(v) => {
                let key = v.to_array().map(f32::to_bits);
                if let Some(&r) = self.consts.get(&key) {
                    return R(r);
                }
                let r = self.alloc(1);
                self.init[r as usize] = v.into();
                self.consts.insert(key, r);
                R(r)
            }
        }
    }

    fn alloc(&mut self, n: usize) -> u16 {
        if self.n_regs + n > MAX_COMPILE_REGS {
            // Reported by `build`; keep compiling into register 0 meanwhile.
            self.overflow = true;
            return 0;
        }
        let base = self.n_regs;
        self.n_regs += n;
        base as u16
    }

    /// Folds `op` when it depends on nothing (running it on the compile-time register file),
    /// else appends it to the program. Returns the Src of each of its `n_out` outputs.
    fn emit(&mut self, op: Op, n_out: usize, deps: u8) -> Vec<(Src, u8)> {
        let base = self.alloc(n_out);
        let op = rebase(op, base);
        if deps == 0 {
            run(
                &op,
                &mut self.init,
                &ShadingContext::default(),
                &self.textures,
            );
            return (0..n_out)
                .map(|k| (Src::Const(self.init[base as usize + k].into()), 0))
                .collect();
        }
        self.ops.push(op);
        self.op_per_point.push(deps & DEP_POINT != 0);
        (0..n_out)
            .map(|k| (Src::Reg(base + k as u16), deps))
            .collect()
    }

    /// Sets `field` from input `name` of node `i`: constants go into the template, varying
    /// values become patches.
    fn assign(&mut self, m: &mut Material, label: &str, field: Field, i: usize, name: &str) {
        let t = self.ty(i);
        let Some(def) = t.input(name) else { return };
        let given = self.node(i).inputs.contains_key(name);
        let (src, deps) = self.src(i, name);
        let source = Some((self.node(i).id.clone(), name.to_string()));
        match src {
            Src::Const(v) => {
                write_field(m, field, v);
                self.inputs.push(MaterialInput {
                    field: label.to_string(),
                    source: if given { source } else { None },
                    variation: Variation::Constant,
                    value: Some(v),
                });
            }
            Src::Reg(reg) => {
                let (lo, hi) = def.hard_range;
                self.patches.push(Patch {
                    field,
                    reg: R(reg),
                    lo: lo as f32,
                    hi: hi as f32,
                    fallback: default_vec(def).into(),
                    per_point: deps & DEP_POINT != 0,
                });
                self.inputs.push(MaterialInput {
                    field: label.to_string(),
                    source,
                    variation: variation(deps),
                    value: None,
                });
            }
        }
    }

    /// Fills lobe `kind` of `set` from lobe node `node`, or turns it off when unconnected.
    fn lobe(&mut self, m: &mut Material, set: Set, kind: LobeKind, node: Option<usize>) {
        let prefix = match set {
            Set::Single => "",
            Set::Multiple => "multiple.lobes.",
        };
        let key = match kind {
            LobeKind::R => "r",
            LobeKind::Tt => "tt",
            LobeKind::Trt => "trt",
            LobeKind::Glints => "glints",
        };
        let Some(n) = node else {
            // An unconnected lobe is off; its other controls keep their defaults.
            write_field(m, Field::Intensity(set, kind), Vec3::ZERO);
            self.inputs.push(MaterialInput {
                field: format!("{prefix}{key}.intensity"),
                source: None,
                variation: Variation::Constant,
                value: Some(Vec3::ZERO),
            });
            return;
        };
        self.used[n] = true;
        let l = |f: &str| format!("{prefix}{key}.{f}");
        if kind != LobeKind::Glints || self.node(n).inputs.contains_key("color") {
            self.assign(m, &l("color"), Field::Color(set, kind), n, "color");
        }
        self.assign(
            m,
            &l("intensity"),
            Field::Intensity(set, kind),
            n,
            "intensity",
        );
        match kind {
            LobeKind::Glints => {
                self.assign(
                    m,
                    &l("azimuthal_width"),
                    Field::AzimuthalWidth(set, kind),
                    n,
                    "azimuthal_width",
                );
                self.assign(m, &l("angle_min"), Field::AngleMin(set), n, "angle_min");
                self.assign(m, &l("angle_max"), Field::AngleMax(set), n, "angle_max");
                self.assign(m, &format!("{prefix}seed"), Field::Seed(set), n, "seed");
            }
            _ => {
                self.assign(m, &l("shift"), Field::Shift(set, kind), n, "shift");
                self.assign(m, &l("width"), Field::Width(set, kind), n, "width");
                if kind == LobeKind::Tt {
                    self.assign(
                        m,
                        &l("azimuthal_width"),
                        Field::AzimuthalWidth(set, kind),
                        n,
                        "azimuthal_width",
                    );
                }
            }
        }
    }

    fn dual(&mut self, m: &mut Material, d: usize) {
        self.used[d] = true;
        let fields = [
            ("forward_color", Field::ForwardColor),
            ("forward_intensity", Field::ForwardIntensity),
            ("back_color", Field::BackColor),
            ("back_intensity", Field::BackIntensity),
            ("back_shift", Field::BackShift),
            ("back_width", Field::BackWidth),
            ("d_f", Field::DF),
            ("d_b", Field::DB),
        ];
        for (name, f) in fields {
            self.assign(m, &format!("multiple.{name}"), f, d, name);
        }
        let norm = match self.enum_input(d, "normalization").as_str() {
            "unit" => Normalization::Unit,
            _ => Normalization::Bound,
        };
        if let Some(mp) = multiple_of(m) {
            mp.normalization = norm;
        }
    }

    fn link_of(&self, i: usize, name: &str) -> Option<usize> {
        self.an.links[i].get(name).map(|l| l.node)
    }

    fn build(mut self, out: usize) -> Result<CompiledMaterial, Diagnostics> {
        self.used[out] = true;
        let t = self.ty(out);
        let mut mirror_lobes = false;
        let mut m = if t.name == "physical_hair" {
            let multiple = self
                .link_of(out, "multiple")
                .map(|_| MultipleParams::default());
            let mut m = Material::Physical {
                params: PhysicalParams::default(),
                multiple,
            };
            self.physical(&mut m, out);
            if let Some(d) = self.link_of(out, "multiple") {
                self.dual(&mut m, d);
            }
            m
        } else {
            let multiple = self
                .link_of(out, "multiple")
                .map(|_| MultipleParams::default());
            let mut m = Material::Afc(AfcMaterial {
                single: AfcParams::default(),
                multiple,
            });
            let kinds = [
                ("r", LobeKind::R),
                ("tt", LobeKind::Tt),
                ("trt", LobeKind::Trt),
                ("glints", LobeKind::Glints),
            ];
            for (name, kind) in kinds {
                let n = self.link_of(out, name);
                self.lobe(&mut m, Set::Single, kind, n);
            }
            if let Some(d) = self.link_of(out, "multiple") {
                self.dual(&mut m, d);
                let coupling = self.link_of(out, "coupling");
                let linked = coupling.is_none_or(|c| self.bool_input(c, "linked"));
                if let Some(c) = coupling {
                    self.used[c] = true;
                }
                if linked {
                    mirror_lobes = self.patches.iter().any(|p| {
                        matches!(
                            p.field,
                            Field::Color(Set::Single, _)
                                | Field::Intensity(Set::Single, _)
                                | Field::Shift(Set::Single, _)
                                | Field::Width(Set::Single, _)
                                | Field::AzimuthalWidth(Set::Single, _)
                                | Field::AngleMin(Set::Single)
                                | Field::AngleMax(Set::Single)
                                | Field::Seed(Set::Single)
                        )
                    });
                    if let Material::Afc(AfcMaterial {
                        single,
                        multiple: Some(mp),
                    }) = &mut m
                    {
                        mp.linked = true;
                        mp.lobes = *single;
                    }
                } else if let Some(c) = coupling {
                    if let Some(mp) = multiple_of(&mut m) {
                        mp.linked = false;
                    }
                    for (name, kind) in kinds {
                        // An unconnected coupling lobe mirrors the single-scattering one.
                        let n = self.link_of(c, name).or(self.link_of(out, name));
                        self.lobe(&mut m, Set::Multiple, kind, n);
                    }
                    let seed_src = self.link_of(c, "glints").or(self.link_of(out, "glints"));
                    if seed_src.is_none() {
                        if let Some(p) = lobes_of(&mut m, Set::Multiple) {
                            p.seed = 0;
                        }
                    }
                }
            }
            m
        };
        // A constant material must validate like a parameter file would (hard ranges make
        // this hold; keep the check as the last line of defense against NaN).
        let check = match &m {
            Material::Afc(a) => a.validate(),
            Material::Physical { params, multiple } => params
                .validate()
                .and_then(|_| multiple.as_ref().map_or(Ok(()), MultipleParams::validate)),
        };
        if let Err(e) = check {
            return Err(Diagnostic::at(
                &self.node(out).id,
                None,
                format!("the compiled material is invalid: {e}"),
            )
            .into());
        }
        if let Material::Afc(AfcMaterial {
            multiple: Some(mp),
            single,
        }) = &mut m
        {
            if mp.linked {
                mp.lobes = *single;
            }
        }
        let used_nodes = self.used.iter().filter(|&&u| u).count();
        let init = compact(&mut self.ops, &mut self.patches, &self.init[..self.n_regs]);
        if self.overflow || init.len() > SIZE_CLASSES[SIZE_CLASSES.len() - 1] {
            return Err(Diagnostic::global(format!(
                "the graph is too large: its per-point program needs more than {} values",
                SIZE_CLASSES[SIZE_CLASSES.len() - 1]
            ))
            .into());
        }
        let afc = matches!(m, Material::Afc(_));
        let plan = |keep: fn(bool) -> bool| {
            Plan::select(&self.ops, &self.op_per_point, &self.patches, afc, keep)
        };
        let (full, strand, point) = (plan(|_| true), plan(|pp| !pp), plan(|pp| pp));
        // The scratch program runs `dops`; `direct` holds its patches only.
        let mut direct = Plan {
            ops: Vec::new(),
            ..full.clone()
        };
        direct.afc.mirror = mirror_lobes;
        let dops = direct::lower(&self.ops, &init, &self.patches);
        let ranges = range::analyze(&self.ops, &init);
        let (exact, checked): (Vec<Patch>, Vec<Patch>) = self
            .patches
            .iter()
            .partition(|p| range::patch_is_exact(p, &ranges));
        let fast = (afc && !exact.is_empty()).then(|| {
            let lower = |ps: &[Patch]| AfcPatches {
                mirror: mirror_lobes,
                ..AfcPatches::lower(ps)
            };
            let mut exact = lower(&exact);
            let (single, rest) = SlotTable::build(&exact.single);
            exact.single = rest;
            exact.multiple = merge_angles(&exact.multiple);
            let checked = lower(&checked);
            Box::new(FastPatches {
                single,
                exact,
                any_checked: !checked.is_empty(),
                checked,
            })
        });
        Ok(CompiledMaterial {
            name: self.an.doc.name.clone(),
            template: m,
            ops: self.ops,
            full,
            strand,
            point,
            direct,
            dops,
            fast,
            id: NEXT_MATERIAL_ID.fetch_add(1, Ordering::Relaxed),
            patches: self.patches,
            mirror_lobes,
            textures: self.textures,
            init,
            inputs: self.inputs,
            node_count: self.an.doc.nodes.len(),
            used_nodes,
            output: self.an.doc.nodes[out].id.clone(),
        })
    }

    fn physical(&mut self, m: &mut Material, p: usize) {
        let given = |k: &str| self.node(p).inputs.contains_key(k);
        let (sigma_given, color_given, melanin_given) = (
            given("sigma_a"),
            given("color"),
            given("eumelanin") || given("pheomelanin"),
        );
        self.assign(m, "physical.eta", Field::Eta, p, "eta");
        self.assign(m, "physical.beta_m", Field::BetaM, p, "beta_m");
        self.assign(m, "physical.beta_n", Field::BetaN, p, "beta_n");
        self.assign(m, "physical.alpha", Field::Alpha, p, "alpha");
        if sigma_given {
            self.assign(m, "physical.sigma_a", Field::SigmaA, p, "sigma_a");
            return;
        }
        if !color_given && !melanin_given {
            // The default brown: PhysicalParams::default()'s σ_a, unchanged.
            self.inputs.push(MaterialInput {
                field: "physical.sigma_a".into(),
                source: None,
                variation: Variation::Constant,
                value: Some(PhysicalParams::default().sigma_a),
            });
            return;
        }
        let (op, deps, source) = if color_given {
            let (color, f1) = self.src(p, "color");
            let (beta_n, f2) = self.src(p, "beta_n");
            let (color, beta_n) = (self.reg_of(color), self.reg_of(beta_n));
            (
                Op::SigmaColor {
                    dst: 0,
                    color,
                    beta_n,
                },
                f1 | f2,
                "color",
            )
        } else {
            let (eu, f1) = self.src(p, "eumelanin");
            let (pheo, f2) = self.src(p, "pheomelanin");
            let (eu, pheo) = (self.reg_of(eu), self.reg_of(pheo));
            (Op::SigmaMelanin { dst: 0, eu, pheo }, f1 | f2, "eumelanin")
        };
        let outs = self.emit(op, 1, deps);
        let (src, deps) = outs[0];
        let label = "physical.sigma_a".to_string();
        let source = Some((self.node(p).id.clone(), source.to_string()));
        match src {
            Src::Const(v) => {
                write_field(m, Field::SigmaA, v);
                self.inputs.push(MaterialInput {
                    field: label,
                    source,
                    variation: Variation::Constant,
                    value: Some(v),
                });
            }
            Src::Reg(reg) => {
                self.patches.push(Patch {
                    field: Field::SigmaA,
                    reg: R(reg),
                    lo: 0.0,
                    hi: f32::INFINITY,
                    fallback: PhysicalParams::default().sigma_a.into(),
                    per_point: deps & DEP_POINT != 0,
                });
                self.inputs.push(MaterialInput {
                    field: label,
                    source,
                    variation: variation(deps),
                    value: None,
                });
            }
        }
    }
}

/// The registers an op reads, and its first destination with the number it writes.
fn operands(op: &mut Op) -> (Vec<&mut R>, &mut u16, usize) {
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

/// Keeps only the registers the program touches (folded intermediates and constants used
/// only at compile time drop out), renumbers them in order (so multi-output blocks stay
/// contiguous) and pads the register file to its size class.
fn compact(ops: &mut [Op], patches: &mut [Patch], init: &[Vec3A]) -> Vec<Vec3A> {
    if ops.is_empty() && patches.is_empty() {
        return Vec::new();
    }
    let mut used = vec![false; init.len()];
    for op in ops.iter_mut() {
        let (reads, dst, n) = operands(op);
        for r in reads {
            used[r.0 as usize] = true;
        }
        for k in 0..n {
            used[*dst as usize + k] = true;
        }
    }
    for p in patches.iter() {
        used[p.reg.0 as usize] = true;
    }
    let mut map = vec![0u16; init.len()];
    let mut out = Vec::new();
    for (i, &u) in used.iter().enumerate() {
        if u {
            map[i] = out.len() as u16;
            out.push(init[i]);
        }
    }
    for op in ops.iter_mut() {
        let (reads, dst, _) = operands(op);
        for r in reads {
            r.0 = map[r.0 as usize];
        }
        *dst = map[*dst as usize];
    }
    for p in patches.iter_mut() {
        p.reg.0 = map[p.reg.0 as usize];
    }
    if let Some(&class) = SIZE_CLASSES.iter().find(|&&c| c >= out.len()) {
        out.resize(class, Vec3A::ZERO);
    }
    out
}

/// `op` with its destination register(s) starting at `base`.
fn rebase(op: Op, base: u16) -> Op {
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

/// A literal input (or its default) as a register value: numbers splatted, f64 → f32 once.
fn literal_vec(node: &NodeDoc, def: &InputDef) -> Vec3 {
    match literal_or_default(node, def) {
        Some(InputValue::Float(v)) => Vec3::splat(v as f32),
        Some(InputValue::Color(c)) => Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
        Some(InputValue::Bool(b)) => Vec3::splat(if b { 1.0 } else { 0.0 }),
        _ => Vec3::ZERO,
    }
}

fn default_vec(def: &InputDef) -> Vec3 {
    match def.default {
        DefaultValue::Float(v) => Vec3::splat(v as f32),
        DefaultValue::Color(c) => Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
        _ => Vec3::ZERO,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
