//! A read-only view of a compiled program for code generators (`tress-export` turns it into
//! shader code): the instructions, the patches writing registers into material fields and the
//! register file the program starts from. The view mirrors the private program exactly, so
//! a generator that runs it reproduces [`CompiledMaterial::material_at`].

use super::material::CompiledMaterial;
use super::patch::{Field, Set};
use super::program::{MathOp, Op, R};
use crate::registry::LobeKind;
use glam::Vec3;

/// The arithmetic of a `math` node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgramMath {
    /// a + b.
    Add,
    /// a − b.
    Subtract,
    /// a · b.
    Multiply,
    /// a / b, 0 where b = 0 (per channel).
    Divide,
    /// max(a, 0)^b per channel.
    Power,
    /// min(a, b).
    Min,
    /// max(a, b).
    Max,
    /// min(max(a, b), c).
    Clamp,
}

/// One instruction of the per-point program; registers are indices into
/// [`ProgramView::registers`], every register an RGB triple (numbers splatted). The semantics
/// are those of the compiler's `run` (`compile/program.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProgramOp {
    /// `dst` = t, `dst+1` = root u, `dst+2` = root v (splatted).
    Info {
        /// First register written.
        dst: u16,
    },
    /// Root-to-tip gradient of t between `start` and `end` (optionally smoothstepped).
    Gradient {
        /// Register written.
        dst: u16,
        /// Root color.
        root: u16,
        /// Tip color.
        tip: u16,
        /// Where the gradient starts (x).
        start: u16,
        /// Where it ends (x).
        end: u16,
        /// Smoothstep interpolation.
        smooth: bool,
    },
    /// Per-strand uniform u = keyed_random(key, strand): `dst` = lerp(min, max, u), `dst+1` =
    /// lerp(cmin, cmax, u).
    StrandRandom {
        /// First register written.
        dst: u16,
        /// `(seed << 32) ^ mix64(stream)`: the hash key without the strand.
        key: u64,
        /// Number range low.
        min: u16,
        /// Number range high.
        max: u16,
        /// Color range low.
        cmin: u16,
        /// Color range high.
        cmax: u16,
    },
    /// The groom's own color at the point (`strand_color`; one register).
    GroomColor {
        /// Register written.
        dst: u16,
    },
    /// A texture lookup at the root UV (the node's index among the graph's textures).
    Texture {
        /// First register written.
        dst: u16,
        /// Texture index.
        tex: u16,
    },
    /// Value noise of (t·freq, u·scalp_freq, v·scalp_freq) mapped to [min, max].
    Noise {
        /// Register written.
        dst: u16,
        /// Noise seed.
        seed: u32,
        /// Octaves.
        octaves: u32,
        /// Frequency along the strand (x).
        freq: u16,
        /// Frequency over the scalp (x).
        scalp_freq: u16,
        /// Output low.
        min: u16,
        /// Output high.
        max: u16,
    },
    /// lerp(a, b, f.x).
    Mix {
        /// Register written.
        dst: u16,
        /// First value.
        a: u16,
        /// Second value.
        b: u16,
        /// Factor (x).
        f: u16,
    },
    /// Per-channel arithmetic.
    Math {
        /// Register written.
        dst: u16,
        /// Operation.
        op: ProgramMath,
        /// First operand.
        a: u16,
        /// Second operand.
        b: u16,
        /// Third operand (clamp's upper bound).
        c: u16,
    },
    /// Linear remap of `v` from [from_min, from_max] (x) to [to_min, to_max].
    Remap {
        /// Register written.
        dst: u16,
        /// Value.
        v: u16,
        /// Input range low (x).
        from_min: u16,
        /// Input range high (x).
        from_max: u16,
        /// Output low.
        to_min: u16,
        /// Output high.
        to_max: u16,
        /// Clamp the factor to [0, 1].
        clamp: bool,
    },
    /// HSV adjustment: hue + h/360, saturation · s (clamped), value · v.
    Hsv {
        /// Register written.
        dst: u16,
        /// Color.
        c: u16,
        /// Hue shift (degrees, x).
        h: u16,
        /// Saturation factor (x).
        s: u16,
        /// Value factor (x).
        v: u16,
    },
    /// Per-strand glint angle (rounded to the compiler's step) in `dst`, jittered intensity in
    /// `dst+1`.
    GlintNoise {
        /// First register written.
        dst: u16,
        /// Hash key of the angle stream.
        key_angle: u64,
        /// Hash key of the intensity stream.
        key_intensity: u64,
        /// Smallest angle (x, degrees).
        amin: u16,
        /// Largest angle (x, degrees).
        amax: u16,
        /// Intensity (x).
        intensity: u16,
        /// Jitter (x).
        jitter: u16,
    },
    /// σ_a from eumelanin and pheomelanin concentrations (x of each).
    SigmaMelanin {
        /// Register written.
        dst: u16,
        /// Eumelanin (x).
        eu: u16,
        /// Pheomelanin (x).
        pheo: u16,
    },
    /// σ_a from a reflectance color (clamped to [1e-4, 1]) at β_n (x).
    SigmaColor {
        /// Register written.
        dst: u16,
        /// Color.
        color: u16,
        /// Azimuthal roughness (x).
        beta_n: u16,
    },
}

/// The lobe set a lobe field belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LobeSet {
    /// Single scattering.
    Single,
    /// The multiple-scattering set (used only when the coupling is severed).
    Multiple,
}

/// The material field a patch writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PatchField {
    /// A lobe color (glints: sets the glint color, no longer following TRT).
    Color(LobeSet, LobeKind),
    /// A lobe intensity.
    Intensity(LobeSet, LobeKind),
    /// A longitudinal shift (glints write TRT's).
    Shift(LobeSet, LobeKind),
    /// A longitudinal width (glints write TRT's).
    Width(LobeSet, LobeKind),
    /// An azimuthal width (glints: γ_G, others: γ_TT).
    AzimuthalWidth(LobeSet, LobeKind),
    /// Smallest glint angle.
    AngleMin(LobeSet),
    /// Largest glint angle.
    AngleMax(LobeSet),
    /// Glint seed (x as u32).
    Seed(LobeSet),
    /// Multiple scattering: forward color.
    ForwardColor,
    /// Forward intensity.
    ForwardIntensity,
    /// Back color.
    BackColor,
    /// Back intensity.
    BackIntensity,
    /// Back shift (degrees).
    BackShift,
    /// Back width (degrees).
    BackWidth,
    /// d_f.
    DF,
    /// d_b.
    DB,
    /// Physical σ_a.
    SigmaA,
    /// Physical η.
    Eta,
    /// Physical β_m.
    BetaM,
    /// Physical β_n.
    BetaN,
    /// Physical α (degrees).
    Alpha,
}

/// A varying input: register `reg` clamped to [lo, hi] per channel (non-finite channels take
/// `fallback`) and written into `field`, in program order after every op ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgramPatch {
    /// Destination field.
    pub field: PatchField,
    /// Source register.
    pub reg: u16,
    /// Hard range low.
    pub lo: f32,
    /// Hard range high.
    pub hi: f32,
    /// Value of a non-finite channel.
    pub fallback: Vec3,
    /// The value varies along the strand (else per strand).
    pub per_point: bool,
}

/// The whole per-point program of a compiled material.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgramView {
    /// Instructions in order.
    pub ops: Vec<ProgramOp>,
    /// Patches in order (applied after the ops, onto [`CompiledMaterial::template`]).
    pub patches: Vec<ProgramPatch>,
    /// The register file before a point's program runs (constants preloaded).
    pub registers: Vec<Vec3>,
    /// The glint-angle rounding step of `GlintNoise` (degrees).
    pub glint_angle_step_deg: f32,
}

fn set(s: Set) -> LobeSet {
    match s {
        Set::Single => LobeSet::Single,
        Set::Multiple => LobeSet::Multiple,
    }
}

fn field(f: Field) -> PatchField {
    use PatchField as P;
    match f {
        Field::Color(s, k) => P::Color(set(s), k),
        Field::Intensity(s, k) => P::Intensity(set(s), k),
        Field::Shift(s, k) => P::Shift(set(s), k),
        Field::Width(s, k) => P::Width(set(s), k),
        Field::AzimuthalWidth(s, k) => P::AzimuthalWidth(set(s), k),
        Field::AngleMin(s) => P::AngleMin(set(s)),
        Field::AngleMax(s) => P::AngleMax(set(s)),
        Field::Seed(s) => P::Seed(set(s)),
        Field::ForwardColor => P::ForwardColor,
        Field::ForwardIntensity => P::ForwardIntensity,
        Field::BackColor => P::BackColor,
        Field::BackIntensity => P::BackIntensity,
        Field::BackShift => P::BackShift,
        Field::BackWidth => P::BackWidth,
        Field::DF => P::DF,
        Field::DB => P::DB,
        Field::SigmaA => P::SigmaA,
        Field::Eta => P::Eta,
        Field::BetaM => P::BetaM,
        Field::BetaN => P::BetaN,
        Field::Alpha => P::Alpha,
    }
}

fn math(m: MathOp) -> ProgramMath {
    match m {
        MathOp::Add => ProgramMath::Add,
        MathOp::Subtract => ProgramMath::Subtract,
        MathOp::Multiply => ProgramMath::Multiply,
        MathOp::Divide => ProgramMath::Divide,
        MathOp::Power => ProgramMath::Power,
        MathOp::Min => ProgramMath::Min,
        MathOp::Max => ProgramMath::Max,
        MathOp::Clamp => ProgramMath::Clamp,
    }
}

fn op(o: &Op) -> ProgramOp {
    let r = |x: R| x.0;
    match *o {
        Op::Info { dst } => ProgramOp::Info { dst },
        Op::GroomColor { dst } => ProgramOp::GroomColor { dst },
        Op::Gradient {
            dst,
            root,
            tip,
            start,
            end,
            smooth,
        } => ProgramOp::Gradient {
            dst,
            root: r(root),
            tip: r(tip),
            start: r(start),
            end: r(end),
            smooth,
        },
        Op::StrandRandom {
            dst,
            key,
            min,
            max,
            cmin,
            cmax,
        } => ProgramOp::StrandRandom {
            dst,
            key,
            min: r(min),
            max: r(max),
            cmin: r(cmin),
            cmax: r(cmax),
        },
        Op::Texture { dst, tex, .. } => ProgramOp::Texture { dst, tex },
        Op::Noise {
            dst,
            seed,
            octaves,
            freq,
            scalp_freq,
            min,
            max,
        } => ProgramOp::Noise {
            dst,
            seed,
            octaves,
            freq: r(freq),
            scalp_freq: r(scalp_freq),
            min: r(min),
            max: r(max),
        },
        Op::Mix { dst, a, b, f } => ProgramOp::Mix {
            dst,
            a: r(a),
            b: r(b),
            f: r(f),
        },
        Op::Math { dst, op, a, b, c } => ProgramOp::Math {
            dst,
            op: math(op),
            a: r(a),
            b: r(b),
            c: r(c),
        },
        Op::Remap {
            dst,
            v,
            from_min,
            from_max,
            to_min,
            to_max,
            clamp,
        } => ProgramOp::Remap {
            dst,
            v: r(v),
            from_min: r(from_min),
            from_max: r(from_max),
            to_min: r(to_min),
            to_max: r(to_max),
            clamp,
        },
        Op::Hsv { dst, c, h, s, v } => ProgramOp::Hsv {
            dst,
            c: r(c),
            h: r(h),
            s: r(s),
            v: r(v),
        },
        Op::GlintNoise {
            dst,
            key_angle,
            key_intensity,
            amin,
            amax,
            intensity,
            jitter,
        } => ProgramOp::GlintNoise {
            dst,
            key_angle,
            key_intensity,
            amin: r(amin),
            amax: r(amax),
            intensity: r(intensity),
            jitter: r(jitter),
        },
        Op::SigmaMelanin { dst, eu, pheo } => ProgramOp::SigmaMelanin {
            dst,
            eu: r(eu),
            pheo: r(pheo),
        },
        Op::SigmaColor { dst, color, beta_n } => ProgramOp::SigmaColor {
            dst,
            color: r(color),
            beta_n: r(beta_n),
        },
    }
}

impl CompiledMaterial {
    /// The per-point program as data, for code generators (see [`ProgramView`]).
    pub fn program_view(&self) -> ProgramView {
        ProgramView {
            ops: self.ops.iter().map(op).collect(),
            patches: self
                .patches
                .iter()
                .map(|p| ProgramPatch {
                    field: field(p.field),
                    reg: p.reg.0,
                    lo: p.lo,
                    hi: p.hi,
                    fallback: Vec3::from(p.fallback),
                    per_point: p.per_point,
                })
                .collect(),
            registers: self.init.iter().map(|v| Vec3::from(*v)).collect(),
            glint_angle_step_deg: super::GLINT_ANGLE_STEP_DEG,
        }
    }
}

#[cfg(test)]
mod tests {
    //! The view and the program are one instruction set. Adding an [`Op`] without its
    //! [`ProgramOp`] does not compile (`op` above matches every `Op`); adding a `ProgramOp` (or
    //! a [`PatchField`]) without its counterpart does not compile these tests (`back` and
    //! `back_field` match every one); and one instruction of every kind, each operand in a
    //! register of its own, must come back unchanged, so no operand is dropped or swapped.
    use super::*;
    use crate::texture::Wrap;
    use std::collections::HashSet;

    /// The program instruction a view instruction stands for (`wrap`: the view leaves a
    /// texture's wrap mode to the document, where the exporters read it).
    fn back(v: &ProgramOp, wrap: Wrap) -> Op {
        let r = R;
        match *v {
            ProgramOp::Info { dst } => Op::Info { dst },
            ProgramOp::GroomColor { dst } => Op::GroomColor { dst },
            ProgramOp::Gradient {
                dst,
                root,
                tip,
                start,
                end,
                smooth,
            } => Op::Gradient {
                dst,
                root: r(root),
                tip: r(tip),
                start: r(start),
                end: r(end),
                smooth,
            },
            ProgramOp::StrandRandom {
                dst,
                key,
                min,
                max,
                cmin,
                cmax,
            } => Op::StrandRandom {
                dst,
                key,
                min: r(min),
                max: r(max),
                cmin: r(cmin),
                cmax: r(cmax),
            },
            ProgramOp::Texture { dst, tex } => Op::Texture { dst, tex, wrap },
            ProgramOp::Noise {
                dst,
                seed,
                octaves,
                freq,
                scalp_freq,
                min,
                max,
            } => Op::Noise {
                dst,
                seed,
                octaves,
                freq: r(freq),
                scalp_freq: r(scalp_freq),
                min: r(min),
                max: r(max),
            },
            ProgramOp::Mix { dst, a, b, f } => Op::Mix {
                dst,
                a: r(a),
                b: r(b),
                f: r(f),
            },
            ProgramOp::Math { dst, op, a, b, c } => Op::Math {
                dst,
                op: match op {
                    ProgramMath::Add => MathOp::Add,
                    ProgramMath::Subtract => MathOp::Subtract,
                    ProgramMath::Multiply => MathOp::Multiply,
                    ProgramMath::Divide => MathOp::Divide,
                    ProgramMath::Power => MathOp::Power,
                    ProgramMath::Min => MathOp::Min,
                    ProgramMath::Max => MathOp::Max,
                    ProgramMath::Clamp => MathOp::Clamp,
                },
                a: r(a),
                b: r(b),
                c: r(c),
            },
            ProgramOp::Remap {
                dst,
                v,
                from_min,
                from_max,
                to_min,
                to_max,
                clamp,
            } => Op::Remap {
                dst,
                v: r(v),
                from_min: r(from_min),
                from_max: r(from_max),
                to_min: r(to_min),
                to_max: r(to_max),
                clamp,
            },
            ProgramOp::Hsv { dst, c, h, s, v } => Op::Hsv {
                dst,
                c: r(c),
                h: r(h),
                s: r(s),
                v: r(v),
            },
            ProgramOp::GlintNoise {
                dst,
                key_angle,
                key_intensity,
                amin,
                amax,
                intensity,
                jitter,
            } => Op::GlintNoise {
                dst,
                key_angle,
                key_intensity,
                amin: r(amin),
                amax: r(amax),
                intensity: r(intensity),
                jitter: r(jitter),
            },
            ProgramOp::SigmaMelanin { dst, eu, pheo } => Op::SigmaMelanin {
                dst,
                eu: r(eu),
                pheo: r(pheo),
            },
            ProgramOp::SigmaColor { dst, color, beta_n } => Op::SigmaColor {
                dst,
                color: r(color),
                beta_n: r(beta_n),
            },
        }
    }

    fn back_field(f: PatchField) -> Field {
        let s = |l: LobeSet| match l {
            LobeSet::Single => Set::Single,
            LobeSet::Multiple => Set::Multiple,
        };
        use PatchField as P;
        match f {
            P::Color(l, k) => Field::Color(s(l), k),
            P::Intensity(l, k) => Field::Intensity(s(l), k),
            P::Shift(l, k) => Field::Shift(s(l), k),
            P::Width(l, k) => Field::Width(s(l), k),
            P::AzimuthalWidth(l, k) => Field::AzimuthalWidth(s(l), k),
            P::AngleMin(l) => Field::AngleMin(s(l)),
            P::AngleMax(l) => Field::AngleMax(s(l)),
            P::Seed(l) => Field::Seed(s(l)),
            P::ForwardColor => Field::ForwardColor,
            P::ForwardIntensity => Field::ForwardIntensity,
            P::BackColor => Field::BackColor,
            P::BackIntensity => Field::BackIntensity,
            P::BackShift => Field::BackShift,
            P::BackWidth => Field::BackWidth,
            P::DF => Field::DF,
            P::DB => Field::DB,
            P::SigmaA => Field::SigmaA,
            P::Eta => Field::Eta,
            P::BetaM => Field::BetaM,
            P::BetaN => Field::BetaN,
            P::Alpha => Field::Alpha,
        }
    }

    /// One instruction of every kind (both flags of the flagged ones, every math op), each
    /// operand a register no other operand of it uses.
    fn every_op() -> Vec<Op> {
        let mut n = 0u16;
        let mut r = || {
            n += 1;
            R(n)
        };
        let mut ops = vec![Op::Info { dst: 100 }, Op::GroomColor { dst: 101 }];
        for smooth in [false, true] {
            ops.push(Op::Gradient {
                dst: 102,
                root: r(),
                tip: r(),
                start: r(),
                end: r(),
                smooth,
            });
        }
        ops.push(Op::StrandRandom {
            dst: 103,
            key: 0x1234_5678_9abc_def0,
            min: r(),
            max: r(),
            cmin: r(),
            cmax: r(),
        });
        for (tex, wrap) in [(0, Wrap::Repeat), (1, Wrap::Clamp), (2, Wrap::Mirror)] {
            ops.push(Op::Texture {
                dst: 104,
                tex,
                wrap,
            });
        }
        ops.push(Op::Noise {
            dst: 105,
            seed: 7,
            octaves: 3,
            freq: r(),
            scalp_freq: r(),
            min: r(),
            max: r(),
        });
        ops.push(Op::Mix {
            dst: 106,
            a: r(),
            b: r(),
            f: r(),
        });
        for op in [
            MathOp::Add,
            MathOp::Subtract,
            MathOp::Multiply,
            MathOp::Divide,
            MathOp::Power,
            MathOp::Min,
            MathOp::Max,
            MathOp::Clamp,
        ] {
            ops.push(Op::Math {
                dst: 107,
                op,
                a: r(),
                b: r(),
                c: r(),
            });
        }
        for clamp in [false, true] {
            ops.push(Op::Remap {
                dst: 108,
                v: r(),
                from_min: r(),
                from_max: r(),
                to_min: r(),
                to_max: r(),
                clamp,
            });
        }
        ops.push(Op::Hsv {
            dst: 109,
            c: r(),
            h: r(),
            s: r(),
            v: r(),
        });
        ops.push(Op::GlintNoise {
            dst: 110,
            key_angle: 1,
            key_intensity: 2,
            amin: r(),
            amax: r(),
            intensity: r(),
            jitter: r(),
        });
        ops.push(Op::SigmaMelanin {
            dst: 111,
            eu: r(),
            pheo: r(),
        });
        ops.push(Op::SigmaColor {
            dst: 112,
            color: r(),
            beta_n: r(),
        });
        ops
    }

    #[test]
    fn every_instruction_goes_to_the_view_and_back_unchanged() {
        let ops = every_op();
        for o in &ops {
            let wrap = match o {
                Op::Texture { wrap, .. } => *wrap,
                _ => Wrap::Repeat,
            };
            assert_eq!(&back(&op(o), wrap), o);
        }
        // Every kind of instruction is in the sample, and distinct kinds stay distinct.
        let kinds =
            |v: Vec<std::mem::Discriminant<ProgramOp>>| v.into_iter().collect::<HashSet<_>>();
        let view_kinds = kinds(ops.iter().map(|o| std::mem::discriminant(&op(o))).collect());
        let dst_kinds: HashSet<u16> = ops
            .iter()
            .map(|o| match *o {
                Op::Info { dst }
                | Op::GroomColor { dst }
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
                | Op::SigmaColor { dst, .. } => dst,
            })
            .collect();
        assert_eq!(
            view_kinds.len(),
            dst_kinds.len(),
            "one view kind per program kind"
        );
    }

    #[test]
    fn every_patch_field_goes_to_the_view_and_back_unchanged() {
        let mut fields = Vec::new();
        for set in [Set::Single, Set::Multiple] {
            for k in [LobeKind::R, LobeKind::Tt, LobeKind::Trt, LobeKind::Glints] {
                fields.extend([
                    Field::Color(set, k),
                    Field::Intensity(set, k),
                    Field::Shift(set, k),
                    Field::Width(set, k),
                    Field::AzimuthalWidth(set, k),
                ]);
            }
            fields.extend([Field::AngleMin(set), Field::AngleMax(set), Field::Seed(set)]);
        }
        fields.extend([
            Field::ForwardColor,
            Field::ForwardIntensity,
            Field::BackColor,
            Field::BackIntensity,
            Field::BackShift,
            Field::BackWidth,
            Field::DF,
            Field::DB,
            Field::SigmaA,
            Field::Eta,
            Field::BetaM,
            Field::BetaN,
            Field::Alpha,
        ]);
        let mut seen = HashSet::new();
        for f in fields {
            assert_eq!(back_field(field(f)), f);
            assert!(
                seen.insert(format!("{:?}", field(f))),
                "{f:?} maps to a field already taken"
            );
        }
    }
}
