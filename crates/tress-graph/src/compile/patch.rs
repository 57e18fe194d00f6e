//! Slot patching: where a register's value goes in the [`Material`] (a [`Field`], its
//! lobe [`Slot`]), how it is clamped and written, and the lowered patch lists.

use super::program::R;
use crate::registry::LobeKind;
use glam::{Vec3, Vec3A};
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, MultipleParams};
use tress_shading::material::Material;

/// Which lobe set a field belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Set {
    Single,
    Multiple,
}

/// A scalar or color slot of the material that a varying input writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Field {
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

pub(super) fn lobes_of(m: &mut Material, set: Set) -> Option<&mut AfcParams> {
    match (m, set) {
        (Material::Afc(a), Set::Single) => Some(&mut a.single),
        (Material::Afc(a), Set::Multiple) => a.multiple.as_mut().map(|mp| &mut mp.lobes),
        _ => None,
    }
}

pub(super) fn multiple_of(m: &mut Material) -> Option<&mut MultipleParams> {
    match m {
        Material::Afc(a) => a.multiple.as_mut(),
        Material::Physical { multiple, .. } => multiple.as_mut(),
    }
}

/// Writes `v` (a splatted float or a color) into field `f` of `m`.
#[inline]
pub(super) fn write_field(m: &mut Material, f: Field, v: Vec3) {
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
pub(super) enum Slot {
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
pub(super) fn slot_of(f: Field) -> Option<(Set, Slot)> {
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
pub(super) fn write_slot(p: &mut AfcParams, s: Slot, v: Vec3) {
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
pub(super) fn write_dual(mp: &mut MultipleParams, f: Field, v: Vec3) {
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
pub(super) struct Patch {
    pub(super) field: Field,
    pub(super) reg: R,
    pub(super) lo: f32,
    pub(super) hi: f32,
    pub(super) fallback: Vec3A,
    /// The value varies along the strand (else it is fixed per strand).
    pub(super) per_point: bool,
}

impl Patch {
    #[inline(always)]
    pub(super) fn value<const N: usize>(&self, regs: &[Vec3A; N]) -> Vec3 {
        let v = self.reg.get(regs);
        let c = v.clamp(Vec3A::splat(self.lo), Vec3A::splat(self.hi));
        Vec3A::select(v.is_finite_mask(), c, self.fallback).into()
    }
}

/// A patch lowered for the per-point loop: its target resolved to `T` and its range
/// pre-splatted (the same clamp and fallback as [`Patch::value`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Lowered<T> {
    pub(super) target: T,
    pub(super) reg: R,
    pub(super) lo: Vec3A,
    pub(super) hi: Vec3A,
    pub(super) fallback: Vec3A,
}

impl<T: Copy> Lowered<T> {
    pub(super) fn new(p: &Patch, target: T) -> Self {
        Lowered {
            target,
            reg: p.reg,
            lo: Vec3A::splat(p.lo),
            hi: Vec3A::splat(p.hi),
            fallback: p.fallback,
        }
    }

    #[inline(always)]
    pub(super) fn value<const N: usize>(&self, regs: &[Vec3A; N]) -> Vec3 {
        let v = self.reg.get(regs);
        let c = v.clamp(self.lo, self.hi);
        Vec3A::select(v.is_finite_mask(), c, self.fallback).into()
    }

    /// [`Lowered::value`], or the bare register when `CHECK` is off (range analysis proved
    /// the clamp and the fallback leave it unchanged).
    #[inline(always)]
    pub(super) fn value_if<const CHECK: bool, const N: usize>(&self, regs: &[Vec3A; N]) -> Vec3 {
        if CHECK {
            self.value(regs)
        } else {
            self.reg.get(regs).into()
        }
    }
}

/// The patches of an AFC material split by destination, so each loop is one flat match.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct AfcPatches {
    pub(super) single: Vec<Lowered<Slot>>,
    /// Single-set patches also write the multiple set (linked coupling, in place of copying
    /// the whole lobe set after the patches).
    pub(super) mirror: bool,
    pub(super) multiple: Vec<Lowered<Slot>>,
    pub(super) dual: Vec<Lowered<Field>>,
}

impl AfcPatches {
    pub(super) fn is_empty(&self) -> bool {
        self.single.is_empty() && self.multiple.is_empty() && self.dual.is_empty()
    }

    /// Writes the patches into `a`, each one jump to its field.
    #[inline(always)]
    pub(super) fn apply<const CHECK: bool, const N: usize>(
        &self,
        a: &mut AfcMaterial,
        regs: &[Vec3A; N],
    ) {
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

    pub(super) fn lower(patches: &[Patch]) -> Self {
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
