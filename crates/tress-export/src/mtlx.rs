//! MaterialX 1.39: physical graphs as the standard `chiang_hair_bsdf`; AFC graphs as the custom
//! node `ND_tress_afc_hair` whose GLSL implementation (a companion file) is the same generated
//! code as the GLSL export, with the graph's constants on the node instance and its maps as
//! standard MaterialX nodes where they exist.

use crate::{ExportError, Output};
use std::collections::HashMap;
use std::fmt::Write as _;
use tress_graph::registry::{node_types, DefaultValue};
use tress_graph::{CompiledMaterial, Document, InputValue, NodeDoc, Variation};
use tress_shading::afc::AfcParams;
use tress_shading::dual::MultipleParams;
use tress_shading::energy::Normalization;
use tress_shading::material::Material;

fn f(x: f32) -> String {
    format!("{x}")
}

fn c3(v: glam::Vec3) -> String {
    format!("{}, {}, {}", v.x, v.y, v.z)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A MaterialX-safe element name from a tress id.
fn ident(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !out.starts_with(|c: char| c.is_ascii_alphabetic()) {
        out.insert(0, 'n');
    }
    out
}

fn header(doc: &Document) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<materialx version=\"1.39\" colorspace=\"lin_rec709\">\n  \
         <!-- tress material \"{}\" — written by `tress export --format mtlx` (docs/export.md). -->\n",
        xml_escape(&doc.name).replace("--", "- -")
    )
}

/// The document of a compiled graph; AFC graphs also get the GLSL implementation file
/// `companion_name` (referenced from the document by that name).
pub fn generate(
    compiled: &CompiledMaterial,
    doc: &Document,
    companion_name: &str,
) -> Result<Output, ExportError> {
    match compiled.template() {
        Material::Physical { .. } => physical(compiled, doc),
        Material::Afc(_) => afc(compiled, doc, companion_name),
    }
}

fn node<'d>(doc: &'d Document, id: &str) -> Option<&'d NodeDoc> {
    doc.nodes.iter().find(|n| n.id == id)
}

fn literal(n: &NodeDoc, name: &str) -> Option<InputValue> {
    if let Some(v) = n.inputs.get(name) {
        return Some(v.clone());
    }
    let def = node_types()
        .iter()
        .find(|t| t.name == n.kind)?
        .input(name)?;
    match def.default {
        DefaultValue::Float(x) => Some(InputValue::Float(x)),
        DefaultValue::Color(c) => Some(InputValue::Color(c)),
        DefaultValue::Bool(b) => Some(InputValue::Bool(b)),
        DefaultValue::Enum(e) => Some(InputValue::Enum(e.to_string())),
        _ => None,
    }
}

// ---- Physical graphs ---------------------------------------------------------------------------

fn physical(compiled: &CompiledMaterial, doc: &Document) -> Result<Output, ExportError> {
    let Material::Physical { params, multiple } = compiled.template() else {
        unreachable!("called for physical graphs")
    };
    if let Some(i) = compiled
        .inputs()
        .iter()
        .find(|i| i.field.starts_with("physical.") && i.variation != Variation::Constant)
    {
        let from = i
            .source
            .as_ref()
            .map(|(n, inp)| format!("node '{n}', input '{inp}'"))
            .unwrap_or_default();
        return Err(ExportError::Unexportable(format!(
            "{} varies over the hair ({from}): maps into a physical fiber have no MaterialX \
             counterpart in chiang_hair_bsdf's inputs",
            i.field
        )));
    }
    let fiber = doc
        .nodes
        .iter()
        .find(|n| n.kind == "physical_hair")
        .ok_or_else(|| ExportError::Internal("no physical_hair node".into()))?;
    let given = |k: &str| fiber.inputs.contains_key(k);
    let mut s = header(doc);
    let absorption;
    if given("color") {
        let Some(InputValue::Color(c)) = literal(fiber, "color") else {
            return Err(ExportError::Unexportable(format!(
                "node '{}' input 'color' must be a literal color",
                fiber.id
            )));
        };
        let _ = writeln!(
            s,
            "  <chiang_hair_absorption_from_color name=\"absorption\" type=\"vector3\">\n    \
             <input name=\"color\" type=\"color3\" value=\"{}, {}, {}\" />\n    \
             <input name=\"azimuthal_roughness\" type=\"float\" value=\"{}\" />\n  \
             </chiang_hair_absorption_from_color>",
            c[0],
            c[1],
            c[2],
            f(params.beta_n)
        );
        absorption = "nodename=\"absorption\"".to_string();
    } else if given("sigma_a") {
        absorption = format!("value=\"{}\"", c3(params.sigma_a));
    } else {
        let num = |k: &str| match literal(fiber, k) {
            Some(InputValue::Float(x)) => x,
            _ => 0.0,
        };
        let (eu, pheo) = if given("eumelanin") || given("pheomelanin") {
            (num("eumelanin"), num("pheomelanin"))
        } else {
            (1.3, 0.0)
        };
        // d'Eon's node takes a concentration in [0, 1) mapped by −ln(1 − c) and the pheomelanin
        // fraction: c = 1 − e^−(E+P), redness = P / (E + P) give back pbrt's E and P.
        let total = eu + pheo;
        let conc = 1.0 - (-total).exp();
        let redness = if total > 0.0 { pheo / total } else { 0.0 };
        let _ = writeln!(
            s,
            "  <deon_hair_absorption_from_melanin name=\"absorption\" type=\"vector3\">\n    \
             <input name=\"melanin_concentration\" type=\"float\" value=\"{conc}\" />\n    \
             <input name=\"melanin_redness\" type=\"float\" value=\"{redness}\" />\n  \
             </deon_hair_absorption_from_melanin>"
        );
        absorption = "nodename=\"absorption\"".to_string();
    }
    let _ = writeln!(
        s,
        "  <chiang_hair_roughness name=\"roughness\" type=\"multioutput\">\n    \
         <input name=\"longitudinal\" type=\"float\" value=\"{}\" />\n    \
         <input name=\"azimuthal\" type=\"float\" value=\"{}\" />\n    \
         <input name=\"scale_TT\" type=\"float\" value=\"0.5\" />\n    \
         <input name=\"scale_TRT\" type=\"float\" value=\"2.0\" />\n  \
         </chiang_hair_roughness>",
        f(params.beta_m),
        f(params.beta_n)
    );
    // cuticle_angle ∈ [0, 1] maps to α ∈ [−π/2, π/2]: 0.5 + α/180°.
    let cuticle = 0.5 + params.alpha_deg / 180.0;
    let _ = writeln!(
        s,
        "  <chiang_hair_bsdf name=\"hair_bsdf\" type=\"BSDF\">\n    \
         <input name=\"ior\" type=\"float\" value=\"{}\" />\n    \
         <input name=\"roughness_R\" type=\"vector2\" nodename=\"roughness\" output=\"roughness_R\" />\n    \
         <input name=\"roughness_TT\" type=\"vector2\" nodename=\"roughness\" output=\"roughness_TT\" />\n    \
         <input name=\"roughness_TRT\" type=\"vector2\" nodename=\"roughness\" output=\"roughness_TRT\" />\n    \
         <input name=\"cuticle_angle\" type=\"float\" value=\"{}\" />\n    \
         <input name=\"absorption_coefficient\" type=\"vector3\" {absorption} />\n  \
         </chiang_hair_bsdf>",
        f(params.eta),
        f(cuticle)
    );
    if multiple.is_some() {
        s.push_str(
            "  <!-- The graph's dual scattering has no counterpart in chiang_hair_bsdf (a renderer \
             path-traces multiple scattering); it is not exported. -->\n",
        );
    }
    finish(&mut s, doc, "hair_bsdf");
    Ok(Output {
        text: s,
        companions: Vec::new(),
    })
}

fn finish(s: &mut String, doc: &Document, bsdf: &str) {
    let name = ident(if doc.name.is_empty() {
        "tress"
    } else {
        &doc.name
    });
    let _ = writeln!(
        s,
        "  <surface name=\"hair_surface\" type=\"surfaceshader\">\n    \
         <input name=\"bsdf\" type=\"BSDF\" nodename=\"{bsdf}\" />\n  </surface>\n  \
         <surfacematerial name=\"M_{name}\" type=\"material\">\n    \
         <input name=\"surfaceshader\" type=\"surfaceshader\" nodename=\"hair_surface\" />\n  \
         </surfacematerial>\n</materialx>"
    );
}

// ---- AFC graphs --------------------------------------------------------------------------------

/// The inputs of `ND_tress_afc_hair` for one lobe set (name suffix, type).
const LOBE_INPUTS: [(&str, &str); 20] = [
    ("r_color", "color3"),
    ("r_intensity", "float"),
    ("r_shift", "float"),
    ("r_width", "float"),
    ("tt_color", "color3"),
    ("tt_intensity", "float"),
    ("tt_shift", "float"),
    ("tt_width", "float"),
    ("tt_azimuthal_width", "float"),
    ("trt_color", "color3"),
    ("trt_intensity", "float"),
    ("trt_shift", "float"),
    ("trt_width", "float"),
    ("glints_color", "color3"),
    ("glints_own_color", "integer"),
    ("glints_intensity", "float"),
    ("glints_azimuthal_width", "float"),
    ("glints_angle_min", "float"),
    ("glints_angle_max", "float"),
    ("seed", "integer"),
];

const MULTIPLE_INPUTS: [(&str, &str); 8] = [
    ("forward_color", "color3"),
    ("forward_intensity", "float"),
    ("back_color", "color3"),
    ("back_intensity", "float"),
    ("back_shift", "float"),
    ("back_width", "float"),
    ("d_f", "float"),
    ("d_b", "float"),
];

fn lobe_value(p: &AfcParams, name: &str) -> String {
    match name {
        "r_color" => c3(p.r.color),
        "r_intensity" => f(p.r.intensity),
        "r_shift" => f(p.r.shift),
        "r_width" => f(p.r.width),
        "tt_color" => c3(p.tt.color),
        "tt_intensity" => f(p.tt.intensity),
        "tt_shift" => f(p.tt.shift),
        "tt_width" => f(p.tt.width),
        "tt_azimuthal_width" => f(p.tt.azimuthal_width),
        "trt_color" => c3(p.trt.color),
        "trt_intensity" => f(p.trt.intensity),
        "trt_shift" => f(p.trt.shift),
        "trt_width" => f(p.trt.width),
        "glints_color" => c3(p.glints.color.unwrap_or(glam::Vec3::ZERO)),
        "glints_own_color" => u32::from(p.glints.color.is_some()).to_string(),
        "glints_intensity" => f(p.glints.intensity),
        "glints_azimuthal_width" => f(p.glints.azimuthal_width),
        "glints_angle_min" => f(p.glints.angle_min),
        "glints_angle_max" => f(p.glints.angle_max),
        _ => p.seed.to_string(),
    }
}

fn multiple_value(m: &MultipleParams, name: &str) -> String {
    match name {
        "forward_color" => c3(m.forward_color),
        "forward_intensity" => f(m.forward_intensity),
        "back_color" => c3(m.back_color),
        "back_intensity" => f(m.back_intensity),
        "back_shift" => f(m.back_shift_deg),
        "back_width" => f(m.back_width_deg),
        "d_f" => f(m.d_f),
        _ => f(m.d_b),
    }
}

/// The nodedef input a material field (`tress check`'s names) is written to.
fn input_of_field(field: &str) -> String {
    let f = field
        .replace("multiple.lobes.", "ms_")
        .replace("multiple.", "")
        .replace('.', "_");
    if f == "ms_seed" || f == "seed" {
        return f;
    }
    f
}

/// MaterialX nodes for the graph's maps, built on demand (every value as a color3; floats are
/// splatted, as tress's registers hold them).
struct Maps<'d> {
    doc: &'d Document,
    xml: String,
    done: HashMap<(String, String), String>,
    strand: bool,
}

impl<'d> Maps<'d> {
    fn strand_id(&mut self) -> &'static str {
        if !self.strand {
            self.strand = true;
            self.xml.push_str(
                "  <geompropvalue name=\"tress_strand\" type=\"integer\">\n    \
                 <input name=\"geomprop\" type=\"string\" value=\"strand_id\" />\n  </geompropvalue>\n",
            );
        }
        "tress_strand"
    }

    /// An input of a map node as a color3 `<input>` attribute string (`value=` or `nodename=`).
    fn arg(&mut self, n: &NodeDoc, name: &str) -> Result<String, ExportError> {
        match literal(n, name) {
            Some(InputValue::Float(x)) => Ok(format!("value=\"{x}, {x}, {x}\"")),
            Some(InputValue::Color(c)) => Ok(format!("value=\"{}, {}, {}\"", c[0], c[1], c[2])),
            Some(InputValue::Link { from, output }) => Ok(format!(
                "nodename=\"{}\"",
                self.node(&from, output.as_deref())?
            )),
            _ => Ok("value=\"0, 0, 0\"".to_string()),
        }
    }

    /// A literal number input of a map node.
    fn number(&self, n: &NodeDoc, name: &str) -> Result<f64, ExportError> {
        match literal(n, name) {
            Some(InputValue::Float(x)) => Ok(x),
            Some(InputValue::Link { .. }) => Err(ExportError::Unexportable(format!(
                "node '{}' ({}), input '{name}': a linked {name} has no MaterialX counterpart here",
                n.id, n.kind
            ))),
            _ => Ok(0.0),
        }
    }

    fn float_node(&mut self, name: &str, expr: &str) -> String {
        let _ = writeln!(
            self.xml,
            "  <convert name=\"{name}\" type=\"color3\">\n    <input name=\"in\" type=\"float\" {expr} />\n  </convert>"
        );
        name.to_string()
    }

    /// The MaterialX node (color3) for output `output` of tress node `id`.
    fn node(&mut self, id: &str, output: Option<&str>) -> Result<String, ExportError> {
        let key = (id.to_string(), output.unwrap_or("").to_string());
        if let Some(n) = self.done.get(&key) {
            return Ok(n.clone());
        }
        let n =
            node(self.doc, id).ok_or_else(|| ExportError::Internal(format!("no node '{id}'")))?;
        let base = format!(
            "map_{}{}",
            ident(id),
            output.map(|o| format!("_{}", ident(o))).unwrap_or_default()
        );
        let name = match n.kind.as_str() {
            "color" | "float" => {
                let v = self.arg(n, "value")?;
                let _ = writeln!(self.xml, "  <constant name=\"{base}\" type=\"color3\">\n    <input name=\"value\" type=\"color3\" {v} />\n  </constant>");
                base
            }
            "strand_info" => {
                let prop = match output.unwrap_or("t") {
                    "root_u" => "root_u",
                    "root_v" => "root_v",
                    _ => "t",
                };
                let g = format!("{base}_prop");
                let _ = writeln!(self.xml, "  <geompropvalue name=\"{g}\" type=\"float\">\n    <input name=\"geomprop\" type=\"string\" value=\"{prop}\" />\n  </geompropvalue>");
                self.float_node(&base, &format!("nodename=\"{g}\""))
            }
            // The groom's own color is USD's displayColor primvar, which MaterialX reads as a
            // geometric property.
            "strand_color" => {
                let _ = writeln!(self.xml, "  <geompropvalue name=\"{base}\" type=\"color3\">\n    <input name=\"geomprop\" type=\"string\" value=\"displayColor\" />\n    <input name=\"default\" type=\"color3\" value=\"1, 1, 1\" />\n  </geompropvalue>");
                base
            }
            "strand_gradient" => {
                let (a, b) = (self.number(n, "start")?, self.number(n, "end")?);
                let smooth = matches!(literal(n, "interpolation"), Some(InputValue::Enum(e)) if e == "smooth");
                let t = self.node_t()?;
                let s = format!("{base}_s");
                if smooth {
                    let _ = writeln!(self.xml, "  <smoothstep name=\"{s}\" type=\"float\">\n    <input name=\"in\" type=\"float\" nodename=\"{t}\" />\n    <input name=\"low\" type=\"float\" value=\"{a}\" />\n    <input name=\"high\" type=\"float\" value=\"{b}\" />\n  </smoothstep>");
                } else {
                    let r = format!("{base}_r");
                    let _ = writeln!(self.xml, "  <remap name=\"{r}\" type=\"float\">\n    <input name=\"in\" type=\"float\" nodename=\"{t}\" />\n    <input name=\"inlow\" type=\"float\" value=\"{a}\" />\n    <input name=\"inhigh\" type=\"float\" value=\"{b}\" />\n  </remap>");
                    let _ = writeln!(self.xml, "  <clamp name=\"{s}\" type=\"float\">\n    <input name=\"in\" type=\"float\" nodename=\"{r}\" />\n  </clamp>");
                }
                let (root, tip) = (self.arg(n, "root")?, self.arg(n, "tip")?);
                let _ = writeln!(self.xml, "  <mix name=\"{base}\" type=\"color3\">\n    <input name=\"bg\" type=\"color3\" {root} />\n    <input name=\"fg\" type=\"color3\" {tip} />\n    <input name=\"mix\" type=\"float\" nodename=\"{s}\" />\n  </mix>");
                base
            }
            "strand_random" => {
                let seed = self.number(n, "seed")? as i64;
                let sid = self.strand_id();
                let u = format!("map_{}_u", ident(id));
                if !self.xml.contains(&format!("name=\"{u}\"")) {
                    let _ = writeln!(self.xml, "  <randomfloat name=\"{u}\" type=\"float\">\n    <input name=\"in\" type=\"integer\" nodename=\"{sid}\" />\n    <input name=\"seed\" type=\"integer\" value=\"{seed}\" />\n  </randomfloat>");
                }
                let (lo, hi) = if output == Some("color") {
                    (self.arg(n, "color_min")?, self.arg(n, "color_max")?)
                } else {
                    (self.arg(n, "min")?, self.arg(n, "max")?)
                };
                let _ = writeln!(self.xml, "  <mix name=\"{base}\" type=\"color3\">\n    <input name=\"bg\" type=\"color3\" {lo} />\n    <input name=\"fg\" type=\"color3\" {hi} />\n    <input name=\"mix\" type=\"float\" nodename=\"{u}\" />\n  </mix>");
                base
            }
            "mix" => {
                let (a, b) = (self.arg(n, "a")?, self.arg(n, "b")?);
                let fac = self.float_arg(n, "factor", &base)?;
                let _ = writeln!(self.xml, "  <mix name=\"{base}\" type=\"color3\">\n    <input name=\"bg\" type=\"color3\" {a} />\n    <input name=\"fg\" type=\"color3\" {b} />\n    <input name=\"mix\" type=\"float\" {fac} />\n  </mix>");
                base
            }
            "math" => {
                let op = match literal(n, "operation") {
                    Some(InputValue::Enum(e)) => e,
                    _ => "multiply".into(),
                };
                let (a, b) = (self.arg(n, "a")?, self.arg(n, "b")?);
                if op == "clamp" {
                    let c = self.arg(n, "c")?;
                    let _ = writeln!(self.xml, "  <clamp name=\"{base}\" type=\"color3\">\n    <input name=\"in\" type=\"color3\" {a} />\n    <input name=\"low\" type=\"color3\" {b} />\n    <input name=\"high\" type=\"color3\" {c} />\n  </clamp>");
                } else {
                    let _ = writeln!(self.xml, "  <{op} name=\"{base}\" type=\"color3\">\n    <input name=\"in1\" type=\"color3\" {a} />\n    <input name=\"in2\" type=\"color3\" {b} />\n  </{op}>");
                }
                base
            }
            "remap" => {
                let (lo, hi) = (self.number(n, "from_min")?, self.number(n, "from_max")?);
                let v = self.arg(n, "value")?;
                let (omin, omax) = (self.arg(n, "to_min")?, self.arg(n, "to_max")?);
                let clamp = !matches!(literal(n, "clamp"), Some(InputValue::Bool(false)));
                let mut src = v;
                if clamp {
                    let cl = format!("{base}_clamped");
                    let _ = writeln!(self.xml, "  <clamp name=\"{cl}\" type=\"color3\">\n    <input name=\"in\" type=\"color3\" {src} />\n    <input name=\"low\" type=\"color3\" value=\"{lo}, {lo}, {lo}\" />\n    <input name=\"high\" type=\"color3\" value=\"{hi}, {hi}, {hi}\" />\n  </clamp>");
                    src = format!("nodename=\"{cl}\"");
                }
                let _ = writeln!(self.xml, "  <remap name=\"{base}\" type=\"color3\">\n    <input name=\"in\" type=\"color3\" {src} />\n    <input name=\"inlow\" type=\"color3\" value=\"{lo}, {lo}, {lo}\" />\n    <input name=\"inhigh\" type=\"color3\" value=\"{hi}, {hi}, {hi}\" />\n    <input name=\"outlow\" type=\"color3\" {omin} />\n    <input name=\"outhigh\" type=\"color3\" {omax} />\n  </remap>");
                base
            }
            "hsv_adjust" => {
                let c = self.arg(n, "color")?;
                let (h, s, v) = (
                    self.number(n, "hue")?,
                    self.number(n, "saturation")?,
                    self.number(n, "value")?,
                );
                let _ = writeln!(self.xml, "  <hsvadjust name=\"{base}\" type=\"color3\">\n    <input name=\"in\" type=\"color3\" {c} />\n    <input name=\"amount\" type=\"vector3\" value=\"{}, {s}, {v}\" />\n  </hsvadjust>", h / 360.0);
                base
            }
            other => {
                return Err(ExportError::Unexportable(format!(
                    "node '{id}' ({other}) has no MaterialX counterpart (its values come from \
                     tress's own hash or noise; export WGSL or GLSL for an exact match)"
                )))
            }
        };
        self.done.insert(key, name.clone());
        Ok(name)
    }

    /// The float geomprop `t` (position along the strand).
    fn node_t(&mut self) -> Result<String, ExportError> {
        let name = "tress_t".to_string();
        if !self.xml.contains("name=\"tress_t\"") {
            self.xml.push_str("  <geompropvalue name=\"tress_t\" type=\"float\">\n    <input name=\"geomprop\" type=\"string\" value=\"t\" />\n  </geompropvalue>\n");
        }
        Ok(name)
    }

    /// A float input: a literal, or channel 0 of a linked map.
    fn float_arg(&mut self, n: &NodeDoc, name: &str, base: &str) -> Result<String, ExportError> {
        match literal(n, name) {
            Some(InputValue::Link { from, output }) => {
                let src = self.node(&from, output.as_deref())?;
                Ok(format!(
                    "nodename=\"{}\"",
                    self.extract(&src, &format!("{base}_{name}"))
                ))
            }
            Some(InputValue::Float(x)) => Ok(format!("value=\"{x}\"")),
            _ => Ok("value=\"0\"".into()),
        }
    }

    fn extract(&mut self, src: &str, name: &str) -> String {
        let _ = writeln!(self.xml, "  <extract name=\"{name}\" type=\"float\">\n    <input name=\"in\" type=\"color3\" nodename=\"{src}\" />\n    <input name=\"index\" type=\"integer\" value=\"0\" />\n  </extract>");
        name.to_string()
    }
}

fn afc(
    compiled: &CompiledMaterial,
    doc: &Document,
    companion: &str,
) -> Result<Output, ExportError> {
    let Material::Afc(a) = compiled.template() else {
        unreachable!("called for AFC graphs")
    };
    let multiple = a.multiple.unwrap_or_default();
    let mut maps = Maps {
        doc,
        xml: String::new(),
        done: HashMap::new(),
        strand: false,
    };
    // Inputs driven by maps: nodedef input → MaterialX node.
    let mut linked: HashMap<String, String> = HashMap::new();
    for i in compiled.inputs() {
        if i.variation == Variation::Constant {
            continue;
        }
        let Some((nid, inp)) = &i.source else {
            continue;
        };
        let n = node(doc, nid).ok_or_else(|| ExportError::Internal(format!("no node '{nid}'")))?;
        let Some(InputValue::Link { from, output }) = n.inputs.get(inp) else {
            continue;
        };
        let target = input_of_field(&i.field);
        let ty = LOBE_INPUTS
            .iter()
            .chain(MULTIPLE_INPUTS.iter())
            .find(|(k, _)| *k == target.trim_start_matches("ms_"))
            .map(|(_, t)| *t)
            .unwrap_or("float");
        if ty == "integer" {
            return Err(ExportError::Unexportable(format!(
                "node '{nid}', input '{inp}': a map into a seed has no MaterialX counterpart"
            )));
        }
        let src = maps.node(from, output.as_deref())?;
        let src = if ty == "float" {
            maps.extract(&src, &format!("in_{target}"))
        } else {
            src
        };
        linked.insert(target.clone(), src.clone());
        if multiple.linked && !target.starts_with("ms_") && a.multiple.is_some() {
            linked.insert(format!("ms_{target}"), src);
        }
    }
    let dual = a.multiple.is_some();
    let mut s = header(doc);
    // The node definition and its GLSL implementation (the companion file).
    s.push_str("  <nodedef name=\"ND_tress_afc_hair\" node=\"tress_afc_hair\" bsdf=\"R\" nodegroup=\"pbr\" doc=\"tress's artist friendly hair (Sadeghi et al. 2010) with dual scattering; P of the eval contract.\">\n");
    let ms = multiple.lobe_set(&a.single);
    for (prefix, p) in [("", &a.single), ("ms_", ms)] {
        for (k, ty) in LOBE_INPUTS {
            let _ = writeln!(
                s,
                "    <input name=\"{prefix}{k}\" type=\"{ty}\" value=\"{}\" />",
                lobe_value(p, k)
            );
        }
    }
    for (k, ty) in MULTIPLE_INPUTS {
        let _ = writeln!(
            s,
            "    <input name=\"{k}\" type=\"{ty}\" value=\"{}\" />",
            multiple_value(&multiple, k)
        );
    }
    s.push_str(
        "    <input name=\"hairs_in_front\" type=\"float\" value=\"0.0\" doc=\"hairs between the point and the light (the renderer's count)\" />\n    \
         <input name=\"strand\" type=\"integer\" value=\"0\" />\n    \
         <input name=\"normal\" type=\"vector3\" defaultgeomprop=\"Nworld\" />\n    \
         <input name=\"curve_direction\" type=\"vector3\" defaultgeomprop=\"Tworld\" />\n    \
         <output name=\"out\" type=\"BSDF\" />\n  </nodedef>\n",
    );
    let _ = writeln!(
        s,
        "  <implementation name=\"IM_tress_afc_hair_genglsl\" nodedef=\"ND_tress_afc_hair\" file=\"{}\" function=\"mx_tress_afc_hair\" target=\"genglsl\" />",
        xml_escape(companion)
    );
    s.push_str(&maps.xml);
    // The strand id node is always present (the glints' per-strand angle reads it).
    if !s.contains("name=\"tress_strand\"") {
        s.push_str("  <geompropvalue name=\"tress_strand\" type=\"integer\">\n    <input name=\"geomprop\" type=\"string\" value=\"strand_id\" />\n  </geompropvalue>\n");
    }
    s.push_str("  <tress_afc_hair name=\"hair_bsdf\" type=\"BSDF\">\n");
    for (prefix, p) in [("", &a.single), ("ms_", ms)] {
        for (k, ty) in LOBE_INPUTS {
            let name = format!("{prefix}{k}");
            match linked.get(&name) {
                Some(src) => {
                    let _ = writeln!(
                        s,
                        "    <input name=\"{name}\" type=\"{ty}\" nodename=\"{src}\" />"
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "    <input name=\"{name}\" type=\"{ty}\" value=\"{}\" />",
                        lobe_value(p, k)
                    );
                }
            }
        }
    }
    for (k, ty) in MULTIPLE_INPUTS {
        match linked.get(k) {
            Some(src) => {
                let _ = writeln!(
                    s,
                    "    <input name=\"{k}\" type=\"{ty}\" nodename=\"{src}\" />"
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "    <input name=\"{k}\" type=\"{ty}\" value=\"{}\" />",
                    multiple_value(&multiple, k)
                );
            }
        }
    }
    s.push_str("    <input name=\"strand\" type=\"integer\" nodename=\"tress_strand\" />\n  </tress_afc_hair>\n");
    finish(&mut s, doc, "hair_bsdf");
    let glsl = crate::glsl::generate(&crate::wgsl::generic_afc(
        dual,
        multiple.normalization == Normalization::Unit,
    ))?;
    Ok(Output {
        text: s,
        companions: vec![(companion.to_string(), materialx_glsl(&glsl))],
    })
}

/// The GLSL implementation file: the generated functions and MaterialX's BSDF entry point.
fn materialx_glsl(glsl: &str) -> String {
    let lobe_args = |p: &str| {
        LOBE_INPUTS
            .iter()
            .map(|(k, ty)| {
                let t = match *ty {
                    "color3" => "vec3",
                    "integer" => "int",
                    _ => "float",
                };
                format!("{t} {p}{k}")
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let lobe_ctor = |p: &str| {
        LOBE_INPUTS
            .iter()
            .map(|(k, ty)| match *ty {
                "integer" => format!("uint(max({p}{k}, 0))"),
                _ => format!("{p}{k}"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "#include \"libraries/pbrlib/genglsl/lib/mx_closure_type.glsl\"\n\n{glsl}\n\n\
// MaterialX's entry point: the fiber frame from the curve direction (x) and the normal.\n\
void mx_tress_afc_hair(ClosureData closureData, {}, {}, vec3 forward_color, float forward_intensity, \
vec3 back_color, float back_intensity, float back_shift, float back_width, float d_f, float d_b, \
float hairs_in_front, int strand, vec3 N, vec3 X, inout BSDF bsdf)\n{{\n\
    bsdf.throughput = vec3(0.0);\n\
    if (closureData.closureType != CLOSURE_TYPE_REFLECTION)\n\
        return;\n\
    vec3 T = normalize(X);\n\
    vec3 Y = normalize(N - dot(N, T) * T);\n\
    vec3 Z = cross(T, Y);\n\
    vec3 V = closureData.V;\n\
    vec3 L = closureData.L;\n\
    vec3 wo = vec3(dot(V, T), dot(V, Y), dot(V, Z));\n\
    vec3 wi = vec3(dot(L, T), dot(L, Y), dot(L, Z));\n\
    TressLobes single = TressLobes({});\n\
    TressLobes ms = TressLobes({});\n\
    TressMultiple m = TressMultiple(forward_color, forward_intensity, back_color, back_intensity, back_shift, back_width, d_f, d_b);\n\
    bsdf.response = tress_afc_hair_eval(single, ms, m, wo, wi, uint(max(strand, 0)), hairs_in_front) * closureData.occlusion;\n\
}}\n",
        lobe_args(""),
        lobe_args("ms_"),
        lobe_ctor(""),
        lobe_ctor("ms_")
    )
}
