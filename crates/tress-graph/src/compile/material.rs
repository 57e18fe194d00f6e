//! [`CompiledMaterial`]: the folded template, the program in its lowered forms, and the
//! entry points that evaluate a material at a shading point.

use super::patch::{write_field, AfcPatches, Lowered, Patch, Slot};
use super::program::{run, Op, R};
use super::ShadingContext;
use super::{direct, range};
use crate::texture::Texture;
use glam::{Vec3, Vec3A};
use std::fmt::Write as _;
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, OnceLock};
use tress_shading::afc::AfcParams;
use tress_shading::dual::AfcMaterial;
use tress_shading::material::Material;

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
pub(super) const DEP_STRAND: u8 = 1;
pub(super) const DEP_POINT: u8 = 2;

pub(super) fn variation(flags: u8) -> Variation {
    if flags & DEP_POINT != 0 {
        Variation::PerPoint
    } else if flags != 0 {
        Variation::PerStrand
    } else {
        Variation::Constant
    }
}

/// The register file sizes run from the stack (powers of two: see [`R::get`]).
pub(super) const SIZE_CLASSES: [usize; 7] = [16, 32, 64, 128, 256, 512, 1024];
/// The smallest register file of a [`MaterialScratch`]: 256 registers (4 KiB, allocated once
/// per scratch) make every index a byte.
pub(super) const SCRATCH_MIN_REGS: usize = 256;
/// Registers of the compile-time file (constants and folded values included).
pub(super) const MAX_COMPILE_REGS: usize = 4096;

/// Ops to run and patches to apply: the whole program, or its per-strand or per-point part.
#[derive(Clone, Debug, Default)]
pub(super) struct Plan {
    pub(super) ops: Vec<Op>,
    /// Patches lowered for an AFC template (empty for a physical one).
    pub(super) afc: AfcPatches,
    /// Patches of a physical template (written through [`write_field`]).
    pub(super) physical: Vec<Patch>,
}

impl Plan {
    /// The ops and patches whose per-point flag passes `keep`, in program order (a per-strand
    /// op never reads a per-point value, so running the per-strand part first is exact).
    pub(super) fn select(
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
    pub(super) material: Material,
    pub(super) regs: Vec<Vec3A>,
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
pub(super) struct FastPatches {
    /// The exact patches of the single set (the lobe set most graphs vary).
    pub(super) single: SlotTable,
    /// The other patches proved to pass their clamp and finiteness check unchanged: written
    /// as they are.
    pub(super) exact: AfcPatches,
    /// The others, checked.
    pub(super) checked: AfcPatches,
    /// `checked` is not empty.
    pub(super) any_checked: bool,
}

/// Exact single-set patches as a table: which slots vary and the register of each. Writing
/// them is one predictable branch per slot of the lobe set and a plain store per varying one,
/// instead of a loop with a jump per patch.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SlotTable {
    /// Bit `k` set: slot `SLOTS[k]` is written from `reg[k]`.
    pub(super) mask: u32,
    pub(super) reg: [R; SLOTS.len()],
}

/// The slots a [`SlotTable`] covers, in its bit order.
pub(super) const SLOTS: [Slot; 19] = [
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
    pub(super) fn build(ps: &[Lowered<Slot>]) -> (SlotTable, Vec<Lowered<Slot>>) {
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
    pub(super) fn apply<const MIRROR: bool, const N: usize>(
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
pub(super) fn merge_angles(ps: &[Lowered<Slot>]) -> Vec<Lowered<Slot>> {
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
pub(super) static NEXT_MATERIAL_ID: AtomicU64 = AtomicU64::new(1);

/// Reusable evaluation state for one [`CompiledMaterial`] (from
/// [`CompiledMaterial::scratch`]): the register file with its constants written once and a
/// material initialised from the template once. Every point writes the same varying registers
/// and material slots, so [`CompiledMaterial::material_in`] writes only those: no per-point
/// copy of the register file or of the template. One per thread (or per tile).
#[derive(Clone, Debug)]
pub struct MaterialScratch {
    pub(super) owner: u64,
    pub(super) regs: Box<[Vec3A]>,
    pub(super) material: Material,
}

/// A compiled material graph: a constant-folded template and the per-point program.
#[derive(Clone, Debug)]
pub struct CompiledMaterial {
    pub(super) name: String,
    pub(super) template: Material,
    pub(super) ops: Vec<Op>,
    pub(super) patches: Vec<Patch>,
    /// The whole program, lowered for the template's kind.
    pub(super) full: Plan,
    /// Per op of `ops`: whether it reads a per-point value (else it is fixed per strand).
    pub(super) op_per_point: Vec<bool>,
    /// The program's per-strand and per-point parts, for [`CompiledMaterial::strand_values`]
    /// and [`CompiledMaterial::material_at_with`]. Built on first use: the renderer runs the
    /// scratch program, which is as fast as the split (docs/ARCHITECTURE.md, tress-graph), so
    /// a material carries these two copies of its program only when something asks for them.
    pub(super) split: OnceLock<Box<(Plan, Plan)>>,
    /// The whole program for a [`MaterialScratch`]: with linked coupling the single-set
    /// patches also write the multiple set (the scratch's material is never re-copied).
    pub(super) direct: Plan,
    /// The whole program for a [`MaterialScratch`], constant operands specialised.
    pub(super) dops: Vec<direct::DOp>,
    /// `direct`'s AFC patches split by what range analysis proved (None: nothing proved).
    pub(super) fast: Option<Box<FastPatches>>,
    /// Tells this material's scratches from other materials' (clones share it: same program).
    pub(super) id: u64,
    /// With linked coupling the multiple-scattering lobes mirror the single set per point.
    pub(super) mirror_lobes: bool,
    pub(super) textures: Vec<Arc<Texture>>,
    /// The register file before a point's program runs: constants preloaded, padded to the
    /// size class the program runs in.
    pub(super) init: Vec<Vec3A>,
    pub(super) inputs: Vec<MaterialInput>,
    pub(super) node_count: usize,
    pub(super) used_nodes: usize,
    pub(super) output: String,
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
    pub(super) fn varying_onto(&self, ctx: &ShadingContext, m: &mut Material) {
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
    pub(super) fn scratch_onto(&self, ctx: &ShadingContext, scratch: &mut MaterialScratch) {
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
                        self.eval_into(&self.split_plans().0, ctx, r, &mut material);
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
    pub(super) fn point_onto(&self, strand: &StrandValues, ctx: &ShadingContext, m: &mut Material) {
        self.eval(&self.split_plans().1, &strand.regs, ctx, m);
    }

    /// The per-strand and the per-point part of the program (built once, on first use).
    fn split_plans(&self) -> &(Plan, Plan) {
        self.split.get_or_init(|| {
            let afc = matches!(self.template, Material::Afc(_));
            let part = |keep: fn(bool) -> bool| {
                Plan::select(&self.ops, &self.op_per_point, &self.patches, afc, keep)
            };
            Box::new((part(|pp| !pp), part(|pp| pp)))
        })
    }

    /// Runs `plan` on a stack copy of `start` (registers, `init.len()` of them) into `m`.
    #[inline(always)]
    pub(super) fn eval(
        &self,
        plan: &Plan,
        start: &[Vec3A],
        ctx: &ShadingContext,
        m: &mut Material,
    ) {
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
    pub(super) fn mirror(&self, m: &mut Material) {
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
    pub(super) fn eval_fixed<const N: usize>(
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
    pub(super) fn eval_into<const N: usize>(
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
    pub(super) fn apply_patches<const N: usize>(plan: &Plan, regs: &[Vec3A; N], m: &mut Material) {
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
    pub(super) fn run_direct<const N: usize>(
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
