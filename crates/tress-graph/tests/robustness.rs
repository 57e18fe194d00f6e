//! Random edits of the example graphs never panic: they validate with located errors, or
//! compile to materials that validate at every shading point.

mod common;
use common::root;
use glam::Vec2;
use std::collections::BTreeMap;
use tress_graph::{compile, load_file, registry, validate, Document, InputValue, ShadingContext};
use tress_shading::hash::mix64;
use tress_shading::material::Material;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = mix64(self.0);
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_value(rng: &mut Rng, doc: &Document) -> InputValue {
    match rng.below(7) {
        0 => InputValue::Float(rng.unit() * 200.0 - 100.0),
        1 => InputValue::Color([rng.unit() * 3.0, rng.unit() * 2.0 - 0.5, rng.unit()]),
        2 => InputValue::Bool(rng.below(2) == 0),
        3 => InputValue::Enum(
            ["multiply", "smooth", "unit", "nan", "x.png", ""][rng.below(6)].into(),
        ),
        4 => InputValue::Float([f64::NAN, f64::INFINITY, -1e30, 0.0][rng.below(4)]),
        _ => {
            let from = doc.nodes[rng.below(doc.nodes.len())].id.clone();
            let output = match rng.below(3) {
                0 => None,
                _ => {
                    Some(["value", "color", "lobe", "angle", "t", "nope"][rng.below(6)].to_string())
                }
            };
            InputValue::Link { from, output }
        }
    }
}

fn mutate(rng: &mut Rng, doc: &mut Document) {
    let n = doc.nodes.len();
    match rng.below(5) {
        0 if n > 1 => {
            doc.nodes.remove(rng.below(n));
        }
        1 => {
            let types = registry::node_types();
            let t = &types[rng.below(types.len())];
            doc.nodes.push(tress_graph::NodeDoc {
                id: format!("n{}", rng.below(1000)),
                kind: t.name.to_string(),
                inputs: BTreeMap::new(),
            });
        }
        _ => {
            let k = rng.below(n);
            let kind = doc.nodes[k].kind.clone();
            let name = match registry::find(&kind) {
                Some(t) if !t.inputs.is_empty() && rng.below(8) != 0 => {
                    t.inputs[rng.below(t.inputs.len())].name.to_string()
                }
                _ => "bogus".to_string(),
            };
            let v = random_value(rng, doc);
            doc.nodes[k].inputs.insert(name, v);
        }
    }
}

#[test]
fn random_edits_never_panic_and_compiled_materials_are_valid() {
    let dir = root().join("graphs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let mut rng = Rng(12345);
    let (mut compiled, mut rejected) = (0, 0);
    for path in &files {
        let base = load_file(path).unwrap();
        for _ in 0..150 {
            let mut doc = base.clone();
            for _ in 0..1 + rng.below(3) {
                mutate(&mut rng, &mut doc);
            }
            let diags = validate(&doc, &dir);
            match compile(&doc, &dir) {
                Ok(c) => {
                    assert!(diags.is_empty(), "validate and compile agree: {diags}");
                    compiled += 1;
                    for s in 0..8u32 {
                        let m = c.material_at(&ShadingContext {
                            strand: s * 7919,
                            t: s as f32 / 7.0,
                            root_uv: Vec2::new(0.13 * s as f32, 1.0 - 0.11 * s as f32),
                            ..Default::default()
                        });
                        let ok = match &m {
                            Material::Afc(a) => a.validate(),
                            Material::Physical { params, multiple } => params
                                .validate()
                                .and(multiple.as_ref().map_or(Ok(()), |mp| mp.validate())),
                        };
                        assert!(ok.is_ok(), "{ok:?} for {:?}", doc.nodes);
                    }
                    let _ = c.summary();
                }
                Err(e) => {
                    assert!(!e.is_empty());
                    assert!(e.0.iter().all(|d| !d.message.is_empty()));
                    rejected += 1;
                }
            }
            // Saving and reloading a (possibly invalid) document round-trips too, unless it
            // holds non-finite numbers that JSON cannot carry.
            let text = doc.to_json_pretty();
            if let Ok(back) = tress_graph::load_str(&text, "resaved") {
                assert_eq!(back.to_json_pretty(), text);
            }
        }
    }
    assert!(
        compiled > 100 && rejected > 100,
        "{compiled} compiled, {rejected} rejected"
    );
}
