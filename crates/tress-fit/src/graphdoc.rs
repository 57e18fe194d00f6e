//! Writing a fitted parameter set as a complete AFC material graph.

use std::collections::BTreeMap;
use tress_graph::{Document, InputValue, NodeDoc};
use tress_shading::afc::AfcParams;
use tress_shading::dual::MultipleParams;
use tress_shading::Rgb;

fn color(c: Rgb) -> InputValue {
    InputValue::Color([short(c.x), short(c.y), short(c.z)])
}

/// The shortest decimal that reads back as the same f32.
fn short(v: f32) -> f64 {
    v.to_string().parse().unwrap_or(v as f64)
}

fn num(v: f32) -> InputValue {
    // Through the shortest decimal of the f32, so a written 0.14 reads as 0.14, not
    // 0.14000000059604645.
    InputValue::Float(short(v))
}

fn link(from: &str) -> InputValue {
    InputValue::Link {
        from: from.into(),
        output: None,
    }
}

fn node(id: &str, kind: &str, inputs: Vec<(&str, InputValue)>) -> NodeDoc {
    NodeDoc {
        id: id.into(),
        kind: kind.into(),
        inputs: inputs
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect::<BTreeMap<_, _>>(),
    }
}

/// One lobe node's (id, type, inputs) as the fit writes it.
pub type LobeNode = (&'static str, &'static str, Vec<(&'static str, InputValue)>);

/// The lobe nodes' inputs of `p`: `(node id, node type, inputs)` for r, tt, trt and glints
/// (what an editor replaces in an existing graph).
pub fn lobe_inputs(p: &AfcParams) -> Vec<LobeNode> {
    let mut glints = vec![
        ("intensity", num(p.glints.intensity)),
        ("azimuthal_width", num(p.glints.azimuthal_width)),
        ("angle_min", num(p.glints.angle_min)),
        ("angle_max", num(p.glints.angle_max)),
        ("seed", InputValue::Float(p.seed as f64)),
    ];
    if let Some(c) = p.glints.color {
        glints.push(("color", color(c)));
    }
    vec![
        (
            "r",
            "r_lobe",
            vec![
                ("color", color(p.r.color)),
                ("intensity", num(p.r.intensity)),
                ("shift", num(p.r.shift)),
                ("width", num(p.r.width)),
            ],
        ),
        (
            "tt",
            "tt_lobe",
            vec![
                ("color", color(p.tt.color)),
                ("intensity", num(p.tt.intensity)),
                ("shift", num(p.tt.shift)),
                ("width", num(p.tt.width)),
                ("azimuthal_width", num(p.tt.azimuthal_width)),
            ],
        ),
        (
            "trt",
            "trt_lobe",
            vec![
                ("color", color(p.trt.color)),
                ("intensity", num(p.trt.intensity)),
                ("shift", num(p.trt.shift)),
                ("width", num(p.trt.width)),
            ],
        ),
        ("glints", "glints", glints),
    ]
}

/// The inputs of a `dual_scattering` node holding `m`'s adjustments.
pub fn dual_inputs(m: &MultipleParams) -> Vec<(&'static str, InputValue)> {
    vec![
        ("forward_color", color(m.forward_color)),
        ("forward_intensity", num(m.forward_intensity)),
        ("back_color", color(m.back_color)),
        ("back_intensity", num(m.back_intensity)),
        ("back_shift", num(m.back_shift_deg)),
        ("back_width", num(m.back_width_deg)),
        ("d_f", num(m.d_f)),
        ("d_b", num(m.d_b)),
    ]
}

/// A complete AFC graph: the four lobe nodes, optionally a `dual_scattering` node, and the
/// `hair_material` output, laid out in a column with the output to the right.
pub fn afc_document(name: &str, p: &AfcParams, multiple: Option<&MultipleParams>) -> Document {
    let mut nodes: Vec<NodeDoc> = lobe_inputs(p)
        .into_iter()
        .map(|(id, kind, inputs)| node(id, kind, inputs))
        .collect();
    let mut out = vec![
        ("r", link("r")),
        ("tt", link("tt")),
        ("trt", link("trt")),
        ("glints", link("glints")),
    ];
    let mut positions = serde_json::json!({
        "r": [40, 40], "tt": [40, 180], "trt": [40, 340], "glints": [40, 480], "out": [470, 300]
    });
    if let Some(m) = multiple {
        nodes.push(node("ms", "dual_scattering", dual_inputs(m)));
        out.push(("multiple", link("ms")));
        positions["ms"] = serde_json::json!([40, 670]);
    }
    nodes.push(node("out", "hair_material", out));
    Document {
        name: name.to_string(),
        nodes,
        editor: serde_json::json!({ "positions": positions }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tress_shading::material::Material;

    #[test]
    fn written_graph_compiles_back_to_the_same_controls() {
        let mut p = AfcParams::default();
        p.r.shift = -3.25;
        p.glints.color = Some(Rgb::new(0.5, 0.25, 1.0));
        p.tt.azimuthal_width = 33.5;
        let doc = afc_document("Fit to test", &p, None);
        let text = doc.to_json_pretty();
        let back = tress_graph::load_str(&text, "fit.json").unwrap();
        let c = tress_graph::compile(&back, std::path::Path::new(".")).unwrap();
        match c.constant_material() {
            Some(Material::Afc(m)) => assert_eq!(m.single, p),
            other => panic!("{other:?}"),
        }
    }
}
