//! WGSL: the compiled graph program, the AFC lobes, dual scattering and the physical model as
//! one self-contained module defining `tress_single` and `tress_multiple`.

use crate::ExportError;
use std::fmt::Write as _;
use tress_graph::{
    CompiledMaterial, Document, LobeKind, LobeSet, PatchField, ProgramMath, ProgramOp, ProgramView,
};
use tress_shading::afc::AfcParams;
use tress_shading::dual::{LobeTables, MultipleParams, PhysicalTables, TABLE_SIZE};
use tress_shading::energy::Normalization;
use tress_shading::material::Material;
use tress_shading::physical::PhysicalParams;

const COMMON: &str = include_str!("wgsl/common.wgsl");
const AFC: &str = include_str!("wgsl/afc.wgsl");
const PHYSICAL: &str = include_str!("wgsl/physical.wgsl");

/// Hash stream tag of the per-strand glint angle (`tress_shading::afc`'s `GLINT_STREAM`; the
/// GPU test fails if the two ever differ).
const GLINT_STREAM: u64 = 0x6c17;

/// Rows of the physical dual-scattering table per generated switch (see its use).
const PHYSICAL_ROWS_PER_BLOCK: usize = 32;

/// An f32 as a WGSL expression that reads back bit for bit (non-finite values by bit cast).
pub(crate) fn lit(x: f32) -> String {
    if x.is_finite() {
        let s = format!("{x:?}");
        if s.contains('.') || s.contains('e') {
            s
        } else {
            format!("{s}.0")
        }
    } else {
        format!("bitcast<f32>({:#010x}u)", x.to_bits())
    }
}

fn vec3(v: glam::Vec3) -> String {
    format!("vec3<f32>({}, {}, {})", lit(v.x), lit(v.y), lit(v.z))
}

fn key(k: u64) -> String {
    format!(
        "vec2<u32>({:#010x}u, {:#010x}u)",
        k as u32,
        (k >> 32) as u32
    )
}

fn lobes_literal(p: &AfcParams) -> String {
    format!(
        "TressLobes({}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}u, {}, {}, {}, {}, {}u)",
        vec3(p.r.color),
        lit(p.r.intensity),
        lit(p.r.shift),
        lit(p.r.width),
        vec3(p.tt.color),
        lit(p.tt.intensity),
        lit(p.tt.shift),
        lit(p.tt.width),
        lit(p.tt.azimuthal_width),
        vec3(p.trt.color),
        lit(p.trt.intensity),
        lit(p.trt.shift),
        lit(p.trt.width),
        vec3(p.glints.color.unwrap_or(glam::Vec3::ZERO)),
        u32::from(p.glints.color.is_some()),
        lit(p.glints.intensity),
        lit(p.glints.azimuthal_width),
        lit(p.glints.angle_min),
        lit(p.glints.angle_max),
        p.seed
    )
}

fn multiple_literal(m: &MultipleParams) -> String {
    format!(
        "TressMultiple({}, {}, {}, {}, {}, {}, {}, {})",
        vec3(m.forward_color),
        lit(m.forward_intensity),
        vec3(m.back_color),
        lit(m.back_intensity),
        lit(m.back_shift_deg),
        lit(m.back_width_deg),
        lit(m.d_f),
        lit(m.d_b)
    )
}

/// What the generated material function fills in.
enum Kind<'a> {
    Afc {
        single: &'a AfcParams,
        /// The multiple-scattering controls (defaults when the graph has none: `tress eval
        /// --multiple` uses them).
        multiple: MultipleParams,
        /// The graph has a multiple-scattering node (else dual patches do not apply).
        has_multiple: bool,
    },
    Physical {
        params: &'a PhysicalParams,
        multiple: MultipleParams,
        has_multiple: bool,
    },
}

/// The registers an op writes (first and count).
fn written(op: &ProgramOp) -> (u16, u16) {
    match *op {
        ProgramOp::Info { dst } => (dst, 3),
        ProgramOp::StrandRandom { dst, .. }
        | ProgramOp::Texture { dst, .. }
        | ProgramOp::GlintNoise { dst, .. } => (dst, 2),
        ProgramOp::GroomColor { dst }
        | ProgramOp::Gradient { dst, .. }
        | ProgramOp::Noise { dst, .. }
        | ProgramOp::Mix { dst, .. }
        | ProgramOp::Math { dst, .. }
        | ProgramOp::Remap { dst, .. }
        | ProgramOp::Hsv { dst, .. }
        | ProgramOp::SigmaMelanin { dst, .. }
        | ProgramOp::SigmaColor { dst, .. } => (dst, 1),
    }
}

/// The registers an op reads.
fn read(op: &ProgramOp) -> Vec<u16> {
    match *op {
        ProgramOp::Info { .. } | ProgramOp::GroomColor { .. } | ProgramOp::Texture { .. } => {
            vec![]
        }
        ProgramOp::Gradient {
            root,
            tip,
            start,
            end,
            ..
        } => vec![root, tip, start, end],
        ProgramOp::StrandRandom {
            min,
            max,
            cmin,
            cmax,
            ..
        } => vec![min, max, cmin, cmax],
        ProgramOp::Noise {
            freq,
            scalp_freq,
            min,
            max,
            ..
        } => vec![freq, scalp_freq, min, max],
        ProgramOp::Mix { a, b, f, .. } => vec![a, b, f],
        ProgramOp::Math { a, b, c, .. } => vec![a, b, c],
        ProgramOp::Remap {
            v,
            from_min,
            from_max,
            to_min,
            to_max,
            ..
        } => vec![v, from_min, from_max, to_min, to_max],
        ProgramOp::Hsv { c, h, s, v, .. } => vec![c, h, s, v],
        ProgramOp::GlintNoise {
            amin,
            amax,
            intensity,
            jitter,
            ..
        } => vec![amin, amax, intensity, jitter],
        ProgramOp::SigmaMelanin { eu, pheo, .. } => vec![eu, pheo],
        ProgramOp::SigmaColor { color, beta_n, .. } => vec![color, beta_n],
    }
}

/// The WGSL statements of the program's ops (registers `r<k>` already declared).
fn op_code(op: &ProgramOp, step: f32) -> String {
    let r = |k: u16| format!("r{k}");
    let x = |k: u16| format!("r{k}.x");
    match *op {
        ProgramOp::Info { dst } => format!(
            "r{} = vec3<f32>(t); r{} = vec3<f32>(root_uv.x); r{} = vec3<f32>(root_uv.y);",
            dst,
            dst + 1,
            dst + 2
        ),
        ProgramOp::Gradient {
            dst,
            root,
            tip,
            start,
            end,
            smooth,
        } => format!(
            "r{dst} = tress_gradient({}, {}, {}, {}, t, {smooth});",
            r(root),
            r(tip),
            x(start),
            x(end)
        ),
        ProgramOp::StrandRandom {
            dst,
            key: k,
            min,
            max,
            cmin,
            cmax,
        } => format!(
            "{{ let u = vec3<f32>(tress_keyed_random({}, strand)); r{dst} = tress_lerp({}, {}, u); r{} = tress_lerp({}, {}, u); }}",
            key(k),
            r(min),
            r(max),
            dst + 1,
            r(cmin),
            r(cmax)
        ),
        ProgramOp::Texture { .. } | ProgramOp::GroomColor { .. } => String::new(),
        ProgramOp::Noise {
            dst,
            seed,
            octaves,
            freq,
            scalp_freq,
            min,
            max,
        } => format!(
            "{{ let f = {}; let sf = {}; let n = tress_value_noise(vec3<f32>(t * f, root_uv.x * sf, root_uv.y * sf), {seed}u, {octaves}u); r{dst} = tress_lerp({}, {}, vec3<f32>(n)); }}",
            x(freq),
            x(scalp_freq),
            r(min),
            r(max)
        ),
        ProgramOp::Mix { dst, a, b, f } => format!(
            "r{dst} = tress_lerp({}, {}, vec3<f32>({}));",
            r(a),
            r(b),
            x(f)
        ),
        ProgramOp::Math { dst, op, a, b, c } => {
            let (a, b, c) = (r(a), r(b), r(c));
            let e = match op {
                ProgramMath::Add => format!("{a} + {b}"),
                ProgramMath::Subtract => format!("{a} - {b}"),
                ProgramMath::Multiply => format!("{a} * {b}"),
                ProgramMath::Divide => format!("tress_divide({a}, {b})"),
                ProgramMath::Power => format!("tress_power({a}, {b})"),
                ProgramMath::Min => format!("min({a}, {b})"),
                ProgramMath::Max => format!("max({a}, {b})"),
                ProgramMath::Clamp => format!("min(max({a}, {b}), {c})"),
            };
            format!("r{dst} = {e};")
        }
        ProgramOp::Remap {
            dst,
            v,
            from_min,
            from_max,
            to_min,
            to_max,
            clamp,
        } => format!(
            "r{dst} = tress_remap({}, {}, {}, {}, {}, {clamp});",
            r(v),
            x(from_min),
            x(from_max),
            r(to_min),
            r(to_max)
        ),
        ProgramOp::Hsv { dst, c, h, s, v } => format!(
            "r{dst} = tress_hsv_adjust({}, {}, {}, {});",
            r(c),
            x(h),
            x(s),
            x(v)
        ),
        ProgramOp::GlintNoise {
            dst,
            key_angle,
            key_intensity,
            amin,
            amax,
            intensity,
            jitter,
        } => format!(
            "r{dst} = vec3<f32>(tress_glint_noise_angle({}, strand, {}, {}, {})); r{} = vec3<f32>(tress_glint_noise_intensity({}, strand, {}, {}));",
            key(key_angle),
            x(amin),
            x(amax),
            lit(step),
            dst + 1,
            key(key_intensity),
            x(intensity),
            x(jitter)
        ),
        ProgramOp::SigmaMelanin { dst, eu, pheo } => {
            format!("r{dst} = tress_sigma_from_melanin({}, {});", x(eu), x(pheo))
        }
        ProgramOp::SigmaColor { dst, color, beta_n } => {
            format!("r{dst} = tress_sigma_from_color({}, {});", r(color), x(beta_n))
        }
    }
}

/// The lobe-set field a patch writes, as `<field>` of a `TressLobes` (None: not a lobe field).
fn lobe_field(f: PatchField) -> Option<(LobeSet, &'static str, bool)> {
    use LobeKind as K;
    use PatchField as P;
    // (set, field, is a color)
    Some(match f {
        P::Color(s, K::R) => (s, "r_color", true),
        P::Color(s, K::Tt) => (s, "tt_color", true),
        P::Color(s, K::Trt) => (s, "trt_color", true),
        P::Color(s, K::Glints) => (s, "glint_color", true),
        P::Intensity(s, K::R) => (s, "r_intensity", false),
        P::Intensity(s, K::Tt) => (s, "tt_intensity", false),
        P::Intensity(s, K::Trt) => (s, "trt_intensity", false),
        P::Intensity(s, K::Glints) => (s, "glint_intensity", false),
        P::Shift(s, K::R) => (s, "r_shift", false),
        P::Shift(s, K::Tt) => (s, "tt_shift", false),
        P::Shift(s, _) => (s, "trt_shift", false),
        P::Width(s, K::R) => (s, "r_width", false),
        P::Width(s, K::Tt) => (s, "tt_width", false),
        P::Width(s, _) => (s, "trt_width", false),
        P::AzimuthalWidth(s, K::Glints) => (s, "glint_azimuthal_width", false),
        P::AzimuthalWidth(s, _) => (s, "tt_azimuthal_width", false),
        P::AngleMin(s) => (s, "glint_angle_min", false),
        P::AngleMax(s) => (s, "glint_angle_max", false),
        P::Seed(s) => (s, "seed", false),
        _ => return None,
    })
}

fn dual_field(f: PatchField) -> Option<(&'static str, bool)> {
    use PatchField as P;
    Some(match f {
        P::ForwardColor => ("forward_color", true),
        P::ForwardIntensity => ("forward_intensity", false),
        P::BackColor => ("back_color", true),
        P::BackIntensity => ("back_intensity", false),
        P::BackShift => ("back_shift", false),
        P::BackWidth => ("back_width", false),
        P::DF => ("d_f", false),
        P::DB => ("d_b", false),
        _ => return None,
    })
}

fn physical_field(f: PatchField) -> Option<(&'static str, bool)> {
    use PatchField as P;
    Some(match f {
        P::SigmaA => ("sigma_a", true),
        P::Eta => ("eta", false),
        P::BetaM => ("beta_m", false),
        P::BetaN => ("beta_n", false),
        P::Alpha => ("alpha", false),
        _ => return None,
    })
}

/// The material function: template, registers, ops, patches.
fn material_fn(view: &ProgramView, kind: &Kind) -> String {
    let mut s = String::new();
    let ty = match kind {
        Kind::Afc { .. } => "TressAfcMaterial",
        Kind::Physical { .. } => "TressPhysicalMaterial",
    };
    let _ = writeln!(
        s,
        "// The material at a shading point: the graph's constants with its per-point program\n\
         // (maps) written in, exactly as tress_graph::CompiledMaterial::material_at.\n\
         fn tress_material(strand: u32, t: f32, root_uv: vec2<f32>) -> {ty} {{\n    var m: {ty};"
    );
    match kind {
        Kind::Afc {
            single, multiple, ..
        } => {
            let _ = writeln!(s, "    m.single = {};", lobes_literal(single));
            let _ = writeln!(
                s,
                "    m.multiple_lobes = {};",
                lobes_literal(multiple.lobe_set(single))
            );
            let _ = writeln!(s, "    m.multiple = {};", multiple_literal(multiple));
        }
        Kind::Physical {
            params, multiple, ..
        } => {
            let _ = writeln!(
                s,
                "    m.sigma_a = {};\n    m.eta = {};\n    m.beta_m = {};\n    m.beta_n = {};\n    m.alpha = {};",
                vec3(params.sigma_a),
                lit(params.eta),
                lit(params.beta_m),
                lit(params.beta_n),
                lit(params.alpha_deg)
            );
            let _ = writeln!(s, "    m.multiple = {};", multiple_literal(multiple));
        }
    }
    // Registers: every one an op writes or anything reads, starting at its preloaded value.
    let mut used = std::collections::BTreeSet::new();
    for op in &view.ops {
        let (d, n) = written(op);
        used.extend(d..d + n);
        used.extend(read(op));
    }
    used.extend(view.patches.iter().map(|p| p.reg));
    for k in used {
        let v = view
            .registers
            .get(usize::from(k))
            .copied()
            .unwrap_or(glam::Vec3::ZERO);
        let _ = writeln!(s, "    var r{k}: vec3<f32> = {};", vec3(v));
    }
    for op in &view.ops {
        let _ = writeln!(s, "    {}", op_code(op, view.glint_angle_step_deg));
    }
    let (has_multiple, afc) = match kind {
        Kind::Afc { has_multiple, .. } => (*has_multiple, true),
        Kind::Physical { has_multiple, .. } => (*has_multiple, false),
    };
    for (i, p) in view.patches.iter().enumerate() {
        let value = format!(
            "tress_patch(r{}, {}, {}, {})",
            p.reg,
            lit(p.lo),
            lit(p.hi),
            vec3(p.fallback)
        );
        let target = if let Some((set, f, color)) = lobe_field(p.field) {
            if !afc || (set == LobeSet::Multiple && !has_multiple) {
                None
            } else {
                let rec = match set {
                    LobeSet::Single => "single",
                    LobeSet::Multiple => "multiple_lobes",
                };
                Some((
                    format!("m.{rec}.{f}"),
                    color,
                    f == "seed",
                    f == "glint_color",
                ))
            }
        } else if let Some((f, color)) = dual_field(p.field) {
            has_multiple.then(|| (format!("m.multiple.{f}"), color, false, false))
        } else if let Some((f, color)) = physical_field(p.field) {
            (!afc).then(|| (format!("m.{f}"), color, false, false))
        } else {
            None
        };
        let Some((dst, color, seed, glint_color)) = target else {
            continue;
        };
        let _ = writeln!(s, "    let p{i} = {value};");
        if color {
            let _ = writeln!(s, "    {dst} = p{i};");
            if glint_color {
                let _ = writeln!(
                    s,
                    "    {} = 1u;",
                    dst.replace("glint_color", "glint_own_color")
                );
            }
        } else if seed {
            let _ = writeln!(s, "    {dst} = u32(clamp(p{i}.x, 0.0, 4294967040.0));");
        } else {
            let _ = writeln!(s, "    {dst} = p{i}.x;");
        }
    }
    s.push_str("    return m;\n}\n");
    s
}

/// Whether a patch writes the longitudinal shape (shift or width of R, TT, TRT) of `set`.
fn writes_longitudinal(view: &ProgramView, set: LobeSet) -> bool {
    view.patches
        .iter()
        .any(|p| matches!(p.field, PatchField::Shift(s, _) | PatchField::Width(s, _) if s == set))
}

/// The node and input that make a physical parameter vary, for the refusal message.
fn varying_physical_source(compiled: &CompiledMaterial) -> String {
    compiled
        .inputs()
        .iter()
        .find(|i| {
            i.field.starts_with("physical.") && i.variation != tress_graph::Variation::Constant
        })
        .map(|i| match &i.source {
            Some((node, input)) => format!("{} (node '{node}', input '{input}')", i.field),
            None => i.field.clone(),
        })
        .unwrap_or_else(|| "a fiber parameter".into())
}

fn gl16() -> String {
    let nodes = tress_shading::energy::gauss_legendre_rule(-1.0, 1.0, 1);
    let items: Vec<String> = nodes
        .iter()
        .map(|&(x, w)| format!("vec2<f32>({}, {})", lit(x as f32), lit(w as f32)))
        .collect();
    format!(
        "const TRESS_GL16 = array<vec2<f32>, 16>(\n    {}\n);\n\nfn tress_gl16(j: u32) -> vec2<f32> {{\n    return TRESS_GL16[j];\n}}\n",
        items.join(",\n    ")
    )
}

/// L(θ) by quadrature, for lobe shapes that vary over the hair (or come from a MaterialX node).
const QUADRATURE_LONGITUDINAL: &str =
    "\n// The lobe shapes vary: L(θ) by quadrature at the two table inclinations around θ_i,\n\
     // interpolated (tress_shading::dual::LobeTables).\n\
     fn tress_afc_longitudinal_at(lobes: TressLobes, theta: f32) -> vec3<f32> {\n\
     \x20   let lk = tress_table_lookup(theta);\n\
     \x20   let a = tress_longitudinal_row(lobes, lk.i);\n\
     \x20   let b = tress_longitudinal_row(lobes, lk.i + 1u);\n\
     \x20   return a + (b - a) * lk.t;\n}\n";

/// A graph-independent AFC module (the MaterialX node's implementation): every control an
/// argument of `tress_afc_hair_eval(single, multiple_lobes, multiple, wo, wi, strand, hairs)`;
/// `dual` adds dual scattering, `unit` picks the unit normalization.
pub fn generic_afc(dual: bool, unit: bool) -> String {
    let mut out = String::from(COMMON);
    out.push_str(AFC);
    let _ = writeln!(
        out,
        "\nconst TRESS_NORMALIZATION_UNIT: bool = {unit};\nconst TRESS_LINKED: bool = false;\n\
         const TRESS_DUAL: bool = {dual};\nconst TRESS_GLINT_STREAM_KEY: vec2<u32> = {};\n",
        key(tress_shading::hash::mix64(GLINT_STREAM))
    );
    out.push_str(&gl16());
    out.push_str(QUADRATURE_LONGITUDINAL);
    out.push_str(
        "\nfn tress_afc_hair_eval(single: TressLobes, multiple_lobes: TressLobes, multiple: TressMultiple, \
         wo: vec3<f32>, wi: vec3<f32>, strand: u32, hairs_in_front: f32) -> vec3<f32> {\n\
         \x20   if TRESS_DUAL {\n\
         \x20       return tress_afc_dual(TressAfcMaterial(single, multiple_lobes, multiple), wo, wi, strand, hairs_in_front);\n\
         \x20   }\n\
         \x20   return tress_afc_single(single, wo, wi, strand);\n}\n",
    );
    out
}

/// The WGSL module of a compiled graph (`doc` names nodes in refusals).
pub fn generate(compiled: &CompiledMaterial, doc: &Document) -> Result<String, ExportError> {
    let view = compiled.program_view();
    if view
        .ops
        .iter()
        .any(|o| matches!(o, ProgramOp::Texture { .. }))
    {
        let node = doc
            .nodes
            .iter()
            .find(|n| n.kind == "texture")
            .map(|n| n.id.clone())
            .unwrap_or_else(|| "?".into());
        return Err(ExportError::Unexportable(format!(
            "node '{node}' (texture): the shader export does not bind textures; bake the texture \
             into the graph's maps or export without it"
        )));
    }
    if view
        .ops
        .iter()
        .any(|o| matches!(o, ProgramOp::GroomColor { .. }))
    {
        let node = doc
            .nodes
            .iter()
            .find(|n| n.kind == "strand_color")
            .map(|n| n.id.clone())
            .unwrap_or_else(|| "?".into());
        return Err(ExportError::Unexportable(format!(
            "node '{node}' (strand_color): the groom's own color is not an argument of \
             tress_single/tress_multiple; drive the lobe color with a map of strand, t or root UV"
        )));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "// tress material \"{}\" — written by `tress export --format wgsl`.\n\
         // Defines tress_single(wo, wi, h, strand, t, root_uv) and\n\
         // tress_multiple(wo, wi, h, strand, t, root_uv, hairs_in_front), returning exactly what\n\
         // `tress eval --graph` returns in p_r, p_g, p_b (without and with --multiple).\n\
         // Declares no resources and no entry point: include it in a shader of your own.\n",
        doc.name.replace('\n', " ")
    );
    out.push_str(COMMON);
    let (kind, normalization) = match compiled.template() {
        Material::Afc(a) => (
            Kind::Afc {
                single: &a.single,
                multiple: a.multiple.unwrap_or_default(),
                has_multiple: a.multiple.is_some(),
            },
            a.multiple.unwrap_or_default().normalization,
        ),
        Material::Physical { params, multiple } => (
            Kind::Physical {
                params,
                multiple: multiple.unwrap_or_default(),
                has_multiple: multiple.is_some(),
            },
            multiple.unwrap_or_default().normalization,
        ),
    };
    let _ = writeln!(
        out,
        "\n// ---- This graph ------------------------------------------------------------------------------\n"
    );
    let _ = writeln!(
        out,
        "const TRESS_NORMALIZATION_UNIT: bool = {};",
        normalization == Normalization::Unit
    );
    match &kind {
        Kind::Afc {
            single, multiple, ..
        } => {
            out.push_str(AFC);
            let mix = tress_shading::hash::mix64(GLINT_STREAM);
            let _ = writeln!(
                out,
                "\nconst TRESS_GLINT_STREAM_KEY: vec2<u32> = {};\nconst TRESS_LINKED: bool = {};\n",
                key(mix),
                multiple.linked
            );
            out.push_str(&gl16());
            let set = if multiple.linked {
                LobeSet::Single
            } else {
                LobeSet::Multiple
            };
            if writes_longitudinal(&view, set) {
                out.push_str(QUADRATURE_LONGITUDINAL);
            } else {
                let tables = LobeTables::build(multiple.lobe_set(single));
                let rows: Vec<String> = tables
                    .longitudinal
                    .iter()
                    .map(|l| format!("vec3<f32>({}, {}, {})", lit(l[0]), lit(l[1]), lit(l[2])))
                    .collect();
                let _ = writeln!(
                    out,
                    "\n// L_X(θ) of R, TT, TRT at the {TABLE_SIZE} table inclinations (the lobe shapes are\n\
                     // constant over this graph).\nvar<private> TRESS_LONGITUDINAL: array<vec3<f32>, {TABLE_SIZE}> = array<vec3<f32>, {TABLE_SIZE}>(\n    {}\n);\n\n\
                     fn tress_afc_longitudinal_at(lobes: TressLobes, theta: f32) -> vec3<f32> {{\n\
                     \x20   let lk = tress_table_lookup(theta);\n\
                     \x20   let a = TRESS_LONGITUDINAL[lk.i];\n\
                     \x20   let b = TRESS_LONGITUDINAL[lk.i + 1u];\n\
                     \x20   return a + (b - a) * lk.t;\n}}",
                    rows.join(",\n    ")
                );
            }
            out.push('\n');
            out.push_str(&material_fn(&view, &kind));
            out.push_str(
                "\n// Single scattering P of the eval contract (no hair in front).\n\
                 fn tress_single(wo: vec3<f32>, wi: vec3<f32>, h: f32, strand: u32, t: f32, root_uv: vec2<f32>) -> vec3<f32> {\n\
                 \x20   return tress_afc_single(tress_material(strand, t, root_uv).single, wo, wi, strand);\n}\n\n\
                 // Single and multiple scattering P behind `hairs_in_front` hairs toward the light.\n\
                 fn tress_multiple(wo: vec3<f32>, wi: vec3<f32>, h: f32, strand: u32, t: f32, root_uv: vec2<f32>, hairs_in_front: f32) -> vec3<f32> {\n\
                 \x20   return tress_afc_dual(tress_material(strand, t, root_uv), wo, wi, strand, hairs_in_front);\n}\n",
            );
        }
        Kind::Physical { params, .. } => {
            if view
                .patches
                .iter()
                .any(|p| physical_field(p.field).is_some())
            {
                return Err(ExportError::Unexportable(format!(
                    "{} varies over the hair: the physical dual-scattering tables are baked per \
                     fiber, so a physical graph exports only with constant fiber parameters",
                    varying_physical_source(compiled)
                )));
            }
            out.push_str(PHYSICAL);
            let tables = PhysicalTables::build(params);
            let mut vals = Vec::with_capacity(TABLE_SIZE * 44);
            for r in &tables.rows {
                for l in 0..4 {
                    vals.extend(r.back[l].to_array());
                    vals.extend(r.forward[l].to_array());
                    vals.push(r.shift[l]);
                    vals.push(r.var[l]);
                    vals.extend(r.scatter[l].to_array());
                }
            }
            // One switch case per table row (a jump table): GPU compilers copy a large
            // constant or private array per call or per invocation, which on a software
            // rasterizer costs minutes. The cases go in blocks of PHYSICAL_ROWS_PER_BLOCK, one
            // function each, under a switch on the block: Mesa's lavapipe (22.3, LLVM 15)
            // miscompiles one switch of all 193 cases (rows 0..=112 all read row 113).
            let v3 = |a: &[f32]| format!("vec3<f32>({}, {}, {})", lit(a[0]), lit(a[1]), lit(a[2]));
            let zero = "TressPhysicalRow(array<vec3<f32>, 4>(), array<vec3<f32>, 4>(), vec4<f32>(), vec4<f32>(), array<vec3<f32>, 4>())";
            let mut blocks = String::new();
            let mut outer = String::new();
            for (b, block) in vals.chunks(44 * PHYSICAL_ROWS_PER_BLOCK).enumerate() {
                let mut cases = String::new();
                for (j, row) in block.chunks(44).enumerate() {
                    let k = b * PHYSICAL_ROWS_PER_BLOCK + j;
                    let lobe = |l: usize| &row[11 * l..11 * l + 11];
                    let arr = |off: usize| {
                        format!(
                            "array<vec3<f32>, 4>({}, {}, {}, {})",
                            v3(&lobe(0)[off..]),
                            v3(&lobe(1)[off..]),
                            v3(&lobe(2)[off..]),
                            v3(&lobe(3)[off..])
                        )
                    };
                    let v4 = |off: usize| {
                        format!(
                            "vec4<f32>({}, {}, {}, {})",
                            lit(lobe(0)[off]),
                            lit(lobe(1)[off]),
                            lit(lobe(2)[off]),
                            lit(lobe(3)[off])
                        )
                    };
                    let _ = writeln!(
                        cases,
                        "        case {k}u: {{ return TressPhysicalRow({}, {}, {}, {}, {}); }}",
                        arr(0),
                        arr(3),
                        v4(6),
                        v4(7),
                        arr(8)
                    );
                }
                let _ = writeln!(
                    blocks,
                    "\nfn tress_physical_rows_{b}(k: u32) -> TressPhysicalRow {{\n    switch k {{\n{cases}\
                     \x20       default: {{ return {zero}; }}\n    }}\n}}"
                );
                let _ = writeln!(
                    outer,
                    "        case {b}u: {{ return tress_physical_rows_{b}(k); }}"
                );
            }
            let _ = writeln!(
                out,
                "\n// The physical dual-scattering table of this fiber: {TABLE_SIZE} rows (per lobe R, TT, TRT,\n\
                 // residual: back and forward integrals, θ_h mean and variance, forward-scattering weight),\n\
                 // {PHYSICAL_ROWS_PER_BLOCK} rows per function.\n{blocks}\n\
                 fn tress_physical_row(k: u32) -> TressPhysicalRow {{\n    switch k / {PHYSICAL_ROWS_PER_BLOCK}u {{\n{outer}\
                 \x20       default: {{ return {zero}; }}\n    }}\n}}\n"
            );
            out.push_str(&material_fn(&view, &kind));
            out.push_str(
                "\n// Single scattering P of the eval contract at offset h across the fiber.\n\
                 fn tress_single(wo: vec3<f32>, wi: vec3<f32>, h: f32, strand: u32, t: f32, root_uv: vec2<f32>) -> vec3<f32> {\n\
                 \x20   return tress_physical_single(tress_material(strand, t, root_uv), h, wo, wi);\n}\n\n\
                 // Single and multiple scattering P behind `hairs_in_front` hairs toward the light.\n\
                 fn tress_multiple(wo: vec3<f32>, wi: vec3<f32>, h: f32, strand: u32, t: f32, root_uv: vec2<f32>, hairs_in_front: f32) -> vec3<f32> {\n\
                 \x20   return tress_physical_dual(tress_material(strand, t, root_uv), h, wo, wi, hairs_in_front);\n}\n",
            );
        }
    }
    Ok(out)
}
