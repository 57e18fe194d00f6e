//! The compiler: walks the validated graph from the output node, folds what does not
//! depend on the shading context and lowers the rest to [`Op`]s and [`Patch`]es.

use super::material::{
    merge_angles, variation, CompiledMaterial, FastPatches, MaterialInput, Plan, SlotTable,
    Variation, DEP_POINT, DEP_STRAND, MAX_COMPILE_REGS, NEXT_MATERIAL_ID, SIZE_CLASSES,
};
use super::patch::{lobes_of, multiple_of, write_field, AfcPatches, Field, Patch, Set};
use super::program::{
    operands, rebase, run, stream_key, MathOp, Op, R, STREAM_GLINT_ANGLE, STREAM_GLINT_INTENSITY,
    STREAM_STRAND_RANDOM,
};
use super::ShadingContext;
use super::{direct, range};
use crate::diag::{Diagnostic, Diagnostics};
use crate::doc::{Document, InputValue, NodeDoc};
use crate::registry::{DefaultValue, InputDef, LobeKind, NodeType};
use crate::texture::{Texture, Wrap};
use crate::validate::{analyze, literal_or_default, Analysis};
use glam::{Vec3, Vec3A};
use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::{Arc, OnceLock};
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, MultipleParams};
use tress_shading::energy::Normalization;
use tress_shading::material::Material;
use tress_shading::physical::PhysicalParams;

/// Where an operand comes from: folded to a constant, or a register of the per-point program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Src {
    Const(Vec3),
    Reg(u16),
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
    let mut compiler = Compiler::new(&analysis);
    compiler.precompile_deep(out);
    compiler.build(out)
}

/// Loads, validates and compiles a graph file; diagnostics carry the file name and the line
/// and column of the node / input concerned.
pub fn compile_file(path: &Path) -> Result<CompiledMaterial, Diagnostics> {
    let origin = path.display().to_string();
    let text = crate::doc::read_graph_text(path)?;
    let doc = crate::doc::load_str(&text, &origin)?;
    let base = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    compile(&doc, base).map_err(|d| d.with_origin(&origin).locate_in(&text))
}

pub(super) struct Compiler<'a, 'd> {
    pub(super) an: &'a Analysis<'d>,
    /// Per node: the Src of each output (None: not yet compiled or not a map).
    pub(super) outs: Vec<Option<Vec<(Src, u8)>>>,
    pub(super) ops: Vec<Op>,
    /// Per op of `ops`: whether it depends on the position along the strand.
    pub(super) op_per_point: Vec<bool>,
    /// The register file at compile time: constants, folded values and outputs.
    pub(super) init: Box<[Vec3A; MAX_COMPILE_REGS]>,
    /// Registers allocated in `init`.
    pub(super) n_regs: usize,
    /// More registers were needed than `MAX_COMPILE_REGS`.
    pub(super) overflow: bool,
    /// Constant registers by value bits, so repeated constants share a register.
    pub(super) consts: HashMap<[u32; 3], u16>,
    pub(super) textures: Vec<Arc<Texture>>,
    pub(super) patches: Vec<Patch>,
    pub(super) inputs: Vec<MaterialInput>,
    pub(super) used: Vec<bool>,
}

impl<'a, 'd> Compiler<'a, 'd> {
    pub(super) fn new(an: &'a Analysis<'d>) -> Self {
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

    pub(super) fn node(&self, i: usize) -> &'d NodeDoc {
        &self.an.doc.nodes[i]
    }

    pub(super) fn ty(&self, i: usize) -> &'static NodeType {
        // Validation guarantees every node has a known type before compiling.
        self.an.types[i].unwrap_or(&crate::registry::node_types()[0])
    }

    /// The value of a numeric input: its link's output, its literal, or its default.
    pub(super) fn src(&mut self, i: usize, name: &str) -> (Src, u8) {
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

    pub(super) fn enum_input(&self, i: usize, name: &str) -> String {
        let def = self.ty(i).input(name);
        match (self.node(i).inputs.get(name), def.map(|d| d.default)) {
            (Some(InputValue::Enum(s)), _) => s.clone(),
            (_, Some(DefaultValue::Enum(e))) => e.to_string(),
            _ => String::new(),
        }
    }

    pub(super) fn bool_input(&self, i: usize, name: &str) -> bool {
        let def = self.ty(i).input(name);
        match (self.node(i).inputs.get(name), def.map(|d| d.default)) {
            (Some(InputValue::Bool(b)), _) => *b,
            (_, Some(DefaultValue::Bool(b))) => b,
            _ => false,
        }
    }

    /// A literal-only whole number (seeds, octaves): links are evaluated at compile time only
    /// when constant; a varying seed would make the hash stream itself vary.
    pub(super) fn uint_input(&mut self, i: usize, name: &str) -> u32 {
        let (s, _) = self.src(i, name);
        match s {
            Src::Const(v) => v.x.max(0.0) as u32,
            Src::Reg(_) => 0,
        }
    }

    /// Compiles map node `i` (once), folding it when nothing it reads varies.
    pub(super) fn compile_node(&mut self, i: usize) {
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
    pub(super) fn reg_of(&mut self, s: Src) -> R {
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

    pub(super) fn alloc(&mut self, n: usize) -> u16 {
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
    pub(super) fn emit(&mut self, op: Op, n_out: usize, deps: u8) -> Vec<(Src, u8)> {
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
    pub(super) fn assign(
        &mut self,
        m: &mut Material,
        label: &str,
        field: Field,
        i: usize,
        name: &str,
    ) {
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
    pub(super) fn lobe(&mut self, m: &mut Material, set: Set, kind: LobeKind, node: Option<usize>) {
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

    pub(super) fn dual(&mut self, m: &mut Material, d: usize) {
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

    pub(super) fn link_of(&self, i: usize, name: &str) -> Option<usize> {
        self.an.links[i].get(name).map(|l| l.node)
    }

    pub(super) fn build(mut self, out: usize) -> Result<CompiledMaterial, Diagnostics> {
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
        let full = plan(|_| true);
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
            op_per_point: self.op_per_point,
            split: OnceLock::new(),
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

    pub(super) fn physical(&mut self, m: &mut Material, p: usize) {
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

/// Keeps only the registers the program touches (folded intermediates and constants used
/// only at compile time drop out), renumbers them in order (so multi-output blocks stay
/// contiguous) and pads the register file to its size class.
pub(super) fn compact(ops: &mut [Op], patches: &mut [Patch], init: &[Vec3A]) -> Vec<Vec3A> {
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

/// A literal input (or its default) as a register value: numbers splatted, f64 → f32 once.
pub(super) fn literal_vec(node: &NodeDoc, def: &InputDef) -> Vec3 {
    match literal_or_default(node, def) {
        Some(InputValue::Float(v)) => Vec3::splat(v as f32),
        Some(InputValue::Color(c)) => Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
        Some(InputValue::Bool(b)) => Vec3::splat(if b { 1.0 } else { 0.0 }),
        _ => Vec3::ZERO,
    }
}

pub(super) fn default_vec(def: &InputDef) -> Vec3 {
    match def.default {
        DefaultValue::Float(v) => Vec3::splat(v as f32),
        DefaultValue::Color(c) => Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
        _ => Vec3::ZERO,
    }
}
