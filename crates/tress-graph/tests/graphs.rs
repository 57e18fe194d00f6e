//! The example graphs: each validates and compiles; files round-trip; summaries.

mod common;
use common::{compiled, doc, root};
use std::path::PathBuf;
use tress_graph::{
    compile, compile_file, load_file, load_str, validate, ShadingContext, Variation,
};
use tress_shading::dual::AfcMaterial;
use tress_shading::material::Material;

fn example_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("graphs"))
        .expect("graphs/ exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_example_validates_and_compiles() {
    let files = example_files();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for required in [
        "blonde",
        "brunette",
        "black",
        "red",
        "platinum",
        "supernatural",
        "root_to_tip",
        "severed_coupling",
        "physical_brown",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "graphs/{required}.json missing"
        );
    }
    for path in &files {
        let d = load_file(path).unwrap_or_else(|e| panic!("{e}"));
        let diags = validate(&d, &root().join("graphs"));
        assert!(diags.is_empty(), "{}: {diags}", path.display());
        let c = compile_file(path).unwrap_or_else(|e| panic!("{e}"));
        let m = c.material_at(&ShadingContext {
            strand: 17,
            t: 0.4,
            ..Default::default()
        });
        let ok = match &m {
            Material::Afc(a) => a.validate(),
            Material::Physical { params, .. } => params.validate(),
        };
        assert!(ok.is_ok(), "{}: {ok:?}", path.display());
    }
}

#[test]
fn load_save_load_is_identical_and_save_is_stable() {
    for path in example_files() {
        let d1 = load_file(&path).unwrap();
        let text1 = d1.to_json_pretty();
        let d2 = load_str(&text1, "saved").unwrap();
        assert_eq!(d1, d2, "{}", path.display());
        assert_eq!(text1, d2.to_json_pretty(), "{}", path.display());
        // The pinned key order and one-line colors.
        let fmt = text1.find("\"format\"").unwrap();
        let ver = text1.find("\"version\"").unwrap();
        let nodes = text1.find("\"nodes\"").unwrap();
        let editor = text1.find("\"editor\"").unwrap();
        assert!(fmt < ver && ver < nodes && nodes < editor, "{text1}");
    }
    let d = load_file(&root().join("graphs/blonde.json")).unwrap();
    let text = d.to_json_pretty();
    assert!(text.contains("\"color\": [1, 0.96, 0.9]"), "{text}");
    assert!(
        text.contains("\"width\": 6\n"),
        "integers stay integers: {text}"
    );
    assert!(text.contains("\"seed\": 1\n"), "{text}");
    // Nodes keep document order.
    let ids: Vec<&str> = d.nodes.iter().map(|n| n.id.as_str()).collect();
    assert_eq!(ids, ["r", "tt", "trt", "glints", "ms", "out"]);
}

#[test]
fn save_atomic_writes_a_file_that_loads_back() {
    let dir = std::env::temp_dir().join(format!("tress-graph-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("saved.json");
    let d = load_file(&root().join("graphs/root_to_tip.json")).unwrap();
    d.save_atomic(&path).unwrap();
    d.save_atomic(&path).unwrap(); // overwriting works too
    assert_eq!(load_file(&path).unwrap(), d);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_pinned_issue_example_loads_and_compiles() {
    let text = r#"{
      "format": "tress-material",
      "version": 1,
      "name": "Brunette",
      "nodes": [
        {"id": "tip", "type": "strand_gradient", "inputs": {"root": [0.25, 0.15, 0.08], "tip": [0.7, 0.5, 0.3]}},
        {"id": "r", "type": "r_lobe", "inputs": {"intensity": 0.8, "shift": -5, "width": 5}},
        {"id": "trt", "type": "trt_lobe", "inputs": {"color": {"from": "tip"}}},
        {"id": "out", "type": "hair_material", "inputs": {"r": {"from": "r"}, "trt": {"from": "trt"}}}
      ],
      "editor": {"positions": {"r": [120, 40]}}
    }"#;
    let d = doc(text);
    assert_eq!(d.editor["positions"]["r"][0], 120);
    let c = compiled(text);
    assert!(!c.is_constant());
    let Material::Afc(m) = c.material_at(&ShadingContext::default()) else {
        panic!("AFC expected")
    };
    assert_eq!(m.single.r.intensity, 0.8);
    assert_eq!(m.single.r.shift, -5.0);
    assert_eq!(m.single.tt.intensity, 0.0, "unconnected TT is off");
    assert_eq!(m.single.glints.intensity, 0.0, "unconnected glints are off");
    assert_eq!(m.single.trt.color, glam::Vec3::new(0.25, 0.15, 0.08));
    assert!(m.multiple.is_none());
}

#[test]
fn summary_lists_constant_and_varying_inputs() {
    let c = compile_file(&root().join("graphs/root_to_tip.json")).unwrap();
    let s = c.summary();
    assert!(s.contains("11 nodes (11 used)"), "{s}");
    let find = |f: &str| {
        c.inputs()
            .iter()
            .find(|i| i.field == f)
            .unwrap_or_else(|| panic!("{f} not in {s}"))
    };
    assert_eq!(find("tt.color").variation, Variation::PerPoint);
    assert_eq!(find("glints.angle_min").variation, Variation::PerStrand);
    assert_eq!(find("glints.intensity").variation, Variation::PerStrand);
    assert_eq!(find("r.color").variation, Variation::Constant);
    assert_eq!(c.variation(), Variation::PerPoint);
    assert!(
        s.contains("tt.color") && s.contains("varies per point (from node 'tt', input 'color')"),
        "{s}"
    );
    assert!(
        s.contains("glints.angle_min") && s.contains("varies per strand"),
        "{s}"
    );
    assert!(s.contains("constant inputs"), "{s}");

    let blonde = compile_file(&root().join("graphs/blonde.json")).unwrap();
    assert!(blonde.is_constant());
    assert_eq!(blonde.variation(), Variation::Constant);
    assert!(blonde.constant_material().is_some());
    let s = blonde.summary();
    assert!(
        s.contains("constant: the material is the same at every point"),
        "{s}"
    );
    assert!(s.contains("AFC, single + multiple scattering"), "{s}");
    assert!(!blonde
        .inputs()
        .iter()
        .any(|i| i.variation != Variation::Constant));
}

#[test]
fn varying_graph_mirrors_lobes_into_linked_multiple_scattering() {
    let c = compile_file(&root().join("graphs/root_to_tip.json")).unwrap();
    let mut seen = Vec::new();
    for (strand, t) in [(0u32, 0.0f32), (5, 0.5), (9, 1.0)] {
        let Material::Afc(AfcMaterial {
            single,
            multiple: Some(mp),
        }) = c.material_at(&ShadingContext {
            strand,
            t,
            ..Default::default()
        })
        else {
            panic!("AFC with multiple scattering expected")
        };
        assert!(mp.linked);
        assert_eq!(mp.lobes, single, "linked lobes mirror the single set");
        assert_eq!(single.glints.angle_min, single.glints.angle_max);
        assert!((30.0..=45.0).contains(&single.glints.angle_min));
        seen.push(single.tt.color);
    }
    assert!(
        seen[0].x < 0.3 && seen[2].x > 0.7,
        "root dark, tip light: {seen:?}"
    );
}

#[test]
fn severed_coupling_uses_its_own_lobes() {
    let c = compile_file(&root().join("graphs/severed_coupling.json")).unwrap();
    let Some(Material::Afc(AfcMaterial {
        single,
        multiple: Some(mp),
    })) = c.constant_material().copied()
    else {
        panic!("constant AFC with multiple scattering expected")
    };
    assert!(!mp.linked);
    assert_eq!(single.r.width, 5.0);
    assert_eq!(mp.lobes.r.width, 14.0);
    assert_eq!(mp.lobes.tt.azimuthal_width, 30.0);
    assert_eq!(mp.lobes.trt.width, 24.0);
    // The glints are not severed: the multiple set mirrors the single glints (and seed).
    assert_eq!(mp.lobes.glints, single.glints);
    assert_eq!(mp.lobes.seed, single.seed);
}

#[test]
fn physical_brown_is_the_physical_model() {
    let c = compile_file(&root().join("graphs/physical_brown.json")).unwrap();
    let Some(Material::Physical { params, multiple }) = c.constant_material().copied() else {
        panic!("physical expected")
    };
    assert_eq!(
        params.sigma_a,
        tress_shading::physical::sigma_a_from_concentration(1.3, 0.1)
    );
    assert_eq!(params.eta, 1.55);
    assert_eq!(params.alpha_deg, 2.0);
    assert_eq!(
        multiple,
        Some(tress_shading::dual::MultipleParams::default())
    );
}

#[test]
fn compile_reports_errors_instead_of_compiling() {
    let text = common::graph(&[r#"{"id": "r", "type": "r_lobe", "inputs": {"width": -1}}"#]);
    let err = compile(&doc(&text), std::path::Path::new(".")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("a width cannot be negative"), "{msg}");
    assert!(msg.contains("no output node"), "{msg}");
    assert_eq!(err.len(), 2, "{msg}");
}

#[test]
fn compiled_materials_can_be_shared_across_render_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<tress_graph::CompiledMaterial>();
    let c = compile_file(&root().join("graphs/root_to_tip.json")).unwrap();
    let c = &c;
    let results: Vec<Material> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|k| {
                s.spawn(move || {
                    c.material_at(&ShadingContext {
                        strand: 42,
                        t: 0.25 * k as f32,
                        ..Default::default()
                    })
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, m) in results.iter().enumerate() {
        let again = c.material_at(&ShadingContext {
            strand: 42,
            t: 0.25 * k as f32,
            ..Default::default()
        });
        assert_eq!(*m, again, "deterministic across threads");
    }
}
