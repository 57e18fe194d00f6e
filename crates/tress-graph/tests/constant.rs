//! A constant graph gives exactly the material of the equivalent parameter files, and the
//! registry's defaults are the shading crate's.

mod common;
use common::{compiled, graph};
use tress_graph::registry::{self, DefaultValue, PortType};
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, MultipleParams};
use tress_shading::material::Material;
use tress_shading::physical::PhysicalParams;

#[test]
fn constant_graph_equals_the_afc_parameter_file_bit_for_bit() {
    let g = graph(&[
        r#"{"id": "r", "type": "r_lobe", "inputs": {"color": [0.9, 0.8, 0.7], "intensity": 0.23, "shift": -6.1, "width": 5.3}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {"color": [0.7, 0.5, 0.3], "intensity": 0.37, "shift": 2.9, "width": 3.3, "azimuthal_width": 13.7}}"#,
        r#"{"id": "trt", "type": "trt_lobe", "inputs": {"color": [0.6, 0.4, 0.2], "intensity": 0.071, "shift": 10.3, "width": 12.1}}"#,
        r#"{"id": "g", "type": "glints", "inputs": {"color": [0.9, 0.6, 0.3], "intensity": 2.7, "azimuthal_width": 4.1, "angle_min": 31.5, "angle_max": 44.5, "seed": 9}}"#,
        r#"{"id": "ms", "type": "dual_scattering", "inputs": {"forward_color": [0.9, 0.7, 0.5], "forward_intensity": 1.1, "back_color": [0.8, 0.6, 0.4], "back_intensity": 0.9, "back_shift": 2.5, "back_width": -1.5, "d_f": 0.65, "d_b": 0.75, "normalization": "unit"}}"#,
        r#"{"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "g"}, "multiple": {"from": "ms"}}}"#,
    ]);
    let afc = r#"{
        "r": {"color": [0.9, 0.8, 0.7], "intensity": 0.23, "shift": -6.1, "width": 5.3},
        "tt": {"color": [0.7, 0.5, 0.3], "intensity": 0.37, "shift": 2.9, "width": 3.3, "azimuthal_width": 13.7},
        "trt": {"color": [0.6, 0.4, 0.2], "intensity": 0.071, "shift": 10.3, "width": 12.1},
        "glints": {"color": [0.9, 0.6, 0.3], "intensity": 2.7, "azimuthal_width": 4.1, "angle_min": 31.5, "angle_max": 44.5},
        "seed": 9,
        "multiple": {"forward_color": [0.9, 0.7, 0.5], "forward_intensity": 1.1, "back_color": [0.8, 0.6, 0.4],
                     "back_intensity": 0.9, "back_shift": 2.5, "back_width": -1.5, "d_f": 0.65, "d_b": 0.75,
                     "normalization": "unit", "linked": true}
    }"#;
    let from_file: AfcMaterial = serde_json::from_str(afc).unwrap();
    let c = compiled(&g);
    assert!(c.is_constant());
    let Some(Material::Afc(from_graph)) = c.constant_material().copied() else {
        panic!("constant AFC material expected")
    };
    assert_eq!(from_graph, from_file);
    // Per point too: a constant graph's material_at is the same value.
    let at = c.material_at(&tress_graph::ShadingContext {
        strand: 3,
        t: 0.7,
        ..Default::default()
    });
    assert_eq!(at, Material::Afc(from_file));
}

#[test]
fn single_scattering_graph_equals_the_single_parameter_file() {
    let g = graph(&[
        r#"{"id": "r", "type": "r_lobe", "inputs": {"intensity": 0.3}}"#,
        r#"{"id": "tt", "type": "tt_lobe", "inputs": {}}"#,
        r#"{"id": "trt", "type": "trt_lobe", "inputs": {}}"#,
        r#"{"id": "g", "type": "glints", "inputs": {}}"#,
        r#"{"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "g"}}}"#,
    ]);
    let from_file: AfcMaterial = serde_json::from_str(r#"{"r": {"intensity": 0.3}}"#).unwrap();
    assert_eq!(
        compiled(&g).constant_material(),
        Some(&Material::Afc(from_file))
    );
}

#[test]
fn all_default_nodes_give_the_shading_defaults() {
    let g = graph(&[
        r#"{"id": "r", "type": "r_lobe"}"#,
        r#"{"id": "tt", "type": "tt_lobe"}"#,
        r#"{"id": "trt", "type": "trt_lobe"}"#,
        r#"{"id": "g", "type": "glints"}"#,
        r#"{"id": "ms", "type": "dual_scattering"}"#,
        r#"{"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "tt": {"from": "tt"}, "trt": {"from": "trt"}, "glints": {"from": "g"}, "multiple": {"from": "ms"}}}"#,
    ]);
    let expect = Material::Afc(AfcMaterial {
        single: AfcParams::default(),
        multiple: Some(MultipleParams::default()),
    });
    assert_eq!(compiled(&g).constant_material(), Some(&expect));

    let p = graph(&[r#"{"id": "p", "type": "physical_hair"}"#]);
    let expect = Material::Physical {
        params: PhysicalParams::default(),
        multiple: None,
    };
    assert_eq!(compiled(&p).constant_material(), Some(&expect));
    // The registry's numeric defaults are the physical defaults too.
    let phys = registry::find("physical_hair").unwrap();
    let d = PhysicalParams::default();
    let num = |n: &str| match phys.input(n).unwrap().default {
        DefaultValue::Float(v) => v as f32,
        other => panic!("{other:?}"),
    };
    assert_eq!(num("eta"), d.eta);
    assert_eq!(num("beta_m"), d.beta_m);
    assert_eq!(num("beta_n"), d.beta_n);
    assert_eq!(num("alpha"), d.alpha_deg);
    assert_eq!(
        tress_shading::physical::sigma_a_from_concentration(num("eumelanin"), num("pheomelanin")),
        d.sigma_a
    );
}

#[test]
fn unconnected_lobes_are_off() {
    let g = graph(&[
        r#"{"id": "r", "type": "r_lobe", "inputs": {"intensity": 0.5}}"#,
        r#"{"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}}}"#,
    ]);
    let Some(Material::Afc(m)) = compiled(&g).constant_material().copied() else {
        panic!()
    };
    assert_eq!(m.single.r.intensity, 0.5);
    assert_eq!(m.single.tt.intensity, 0.0);
    assert_eq!(m.single.trt.intensity, 0.0);
    assert_eq!(m.single.glints.intensity, 0.0);
    assert_eq!(m.multiple, None);
}

#[test]
fn registry_has_every_pinned_node_and_input() {
    let pinned: &[(&str, &[&str])] = &[
        (
            "hair_material",
            &["r", "tt", "trt", "glints", "multiple", "coupling"],
        ),
        ("r_lobe", &["color", "intensity", "shift", "width"]),
        (
            "tt_lobe",
            &["color", "intensity", "shift", "width", "azimuthal_width"],
        ),
        ("trt_lobe", &["color", "intensity", "shift", "width"]),
        (
            "glints",
            &[
                "color",
                "intensity",
                "azimuthal_width",
                "angle_min",
                "angle_max",
                "seed",
            ],
        ),
        (
            "dual_scattering",
            &[
                "forward_color",
                "forward_intensity",
                "back_color",
                "back_intensity",
                "back_shift",
                "back_width",
                "d_f",
                "d_b",
                "normalization",
            ],
        ),
        ("coupling", &["linked", "r", "tt", "trt", "glints"]),
        (
            "physical_hair",
            &[
                "sigma_a",
                "eumelanin",
                "pheomelanin",
                "color",
                "eta",
                "beta_m",
                "beta_n",
                "alpha",
            ],
        ),
        ("color", &[]),
        ("float", &[]),
        ("strand_gradient", &[]),
        ("strand_random", &[]),
        ("texture", &[]),
        ("noise", &[]),
        ("mix", &[]),
        ("math", &["operation"]),
        ("remap", &[]),
        ("hsv_adjust", &[]),
        ("glint_noise", &[]),
    ];
    for (name, inputs) in pinned {
        let t = registry::find(name).unwrap_or_else(|| panic!("{name} missing"));
        for i in *inputs {
            assert!(t.input(i).is_some(), "{name}.{i} missing");
        }
    }
    let math = registry::find("math").unwrap().input("operation").unwrap();
    let PortType::Enum(ops) = math.ty else {
        panic!()
    };
    assert_eq!(
        ops,
        &["add", "subtract", "multiply", "divide", "power", "min", "max", "clamp"]
    );
    // Table consistency: unique names, defaults inside hard ranges and typed like the port,
    // soft ranges inside hard ranges, docs everywhere.
    let mut names = std::collections::HashSet::new();
    for t in registry::node_types() {
        assert!(names.insert(t.name), "duplicate node type {}", t.name);
        assert!(registry::CATEGORIES.contains(&t.category), "{}", t.name);
        assert!(!t.doc.is_empty() && !t.outputs.is_empty(), "{}", t.name);
        let mut inputs = std::collections::HashSet::new();
        for i in t.inputs {
            assert!(inputs.insert(i.name), "{}.{} twice", t.name, i.name);
            assert!(!i.doc.is_empty(), "{}.{}", t.name, i.name);
            let (lo, hi) = i.hard_range;
            let ok = match (i.ty, i.default) {
                (PortType::Float | PortType::Value, DefaultValue::Float(v)) => lo <= v && v <= hi,
                (PortType::Color, DefaultValue::Color(c)) => c.iter().all(|v| lo <= *v && *v <= hi),
                (PortType::Bool, DefaultValue::Bool(_)) => true,
                (PortType::Enum(ch), DefaultValue::Enum(e)) => ch.contains(&e),
                (_, DefaultValue::None) => true,
                _ => false,
            };
            assert!(
                ok,
                "{}.{}: default {:?} vs {:?}",
                t.name, i.name, i.default, i.ty
            );
            if matches!(i.ty, PortType::Float | PortType::Color) {
                let (slo, shi) = i.soft_range;
                assert!(
                    lo <= slo && shi <= hi && slo <= shi,
                    "{}.{}",
                    t.name,
                    i.name
                );
            }
        }
    }
}

#[test]
fn port_compatibility_rules() {
    use PortType::*;
    assert!(Color.can_link_from(Float), "float → color promotion");
    assert!(!Float.can_link_from(Color), "no color → float");
    assert!(Value.can_link_from(Color) && Value.can_link_from(Float));
    assert!(Float.can_link_from(Value), "resolved by validation");
    let r = Lobe(registry::LobeKind::R);
    assert!(r.can_link_from(r));
    assert!(!r.can_link_from(Lobe(registry::LobeKind::Tt)));
    assert!(!Bool.can_link_from(Bool), "booleans are literal only");
    assert!(!Multiple.can_link_from(Coupling));
    let seed = registry::find("glints").unwrap().input("seed").unwrap();
    assert!(!seed.accepts_link(), "seeds are literal only");
    assert!(registry::find("r_lobe")
        .unwrap()
        .input("shift")
        .unwrap()
        .is_degrees());
}

#[test]
fn the_markdown_reference_lists_every_node_and_input() {
    let md = registry::reference_markdown();
    for t in registry::node_types() {
        assert!(md.contains(&format!("### `{}`", t.name)), "{}", t.name);
        for i in t.inputs {
            assert!(
                md.contains(&format!("| `{}` |", i.name)),
                "{}.{}",
                t.name,
                i.name
            );
        }
    }
    // Defaults print in their shortest form (the shading crate's f32 constants).
    let r_intensity = format!(
        "| `intensity` | float | {} |",
        tress_shading::afc::DEFAULT_R_INTENSITY
    );
    assert!(md.contains(&r_intensity), "{md}");
    assert!(
        md.contains("| `width` | float | 7.5 | 0 … 30 | 0 … 1e6 | degrees |"),
        "{md}"
    );
}
