//! Headless render tests: AOV sums, determinism across thread counts, decoupling of the
//! artist controls in images, finiteness over a parameter sweep, preview and cancel, files.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use common::*;
use glam::Vec3;
use tress_render::*;

fn assert_sum(a: &Aovs) {
    for i in 0..a.beauty.len() {
        let sum = a.r[i]
            + a.tt[i]
            + a.trt[i]
            + a.glint[i]
            + a.back[i]
            + a.forward[i]
            + a.head[i]
            + a.background * (1.0 - a.alpha[i]);
        let err = (sum - a.beauty[i]).abs().max_element();
        assert!(
            err <= 1e-4,
            "pixel {i}: parts {sum:?} vs beauty {:?}",
            a.beauty[i]
        );
    }
}

#[test]
fn aovs_add_up_to_beauty() {
    let (hair, head) = small_groom(3000);
    let m = example("blonde.json");
    let mut s = scene(&hair, head);
    let a = render_with(&s, &hair, &m, 128, 2, 0);
    assert_sum(&a);
    // The hair must be visible and lit, and every lobe must contribute somewhere.
    let covered = a.alpha.iter().filter(|&&v| v > 0.5).count();
    assert!(covered > 128 * 128 / 10, "only {covered} covered pixels");
    for (name, img) in [
        ("r", &a.r),
        ("tt", &a.tt),
        ("trt", &a.trt),
        ("back", &a.back),
        ("forward", &a.forward),
    ] {
        let total: f32 = img.iter().map(|c| lum(*c)).sum();
        assert!(total > 0.01, "{name} AOV is empty ({total})");
    }
    // No head, black background: the six lobes alone are the beauty.
    s.head = None;
    s.background = Vec3::ZERO;
    let a = render_with(&s, &hair, &m, 128, 2, 0);
    assert_sum(&a);
    for i in 0..a.beauty.len() {
        let sum = a.r[i] + a.tt[i] + a.trt[i] + a.glint[i] + a.back[i] + a.forward[i];
        assert!((sum - a.beauty[i]).abs().max_element() <= 1e-4);
        assert_eq!(a.head[i], Vec3::ZERO);
    }
}

#[test]
fn one_and_two_threads_give_byte_identical_images() {
    let (hair, head) = small_groom(3000);
    for g in ["brunette.json", "root_to_tip.json"] {
        let m = example(g);
        let s = scene(&hair, head);
        let a = render_with(&s, &hair, &m, 128, 4, 1);
        let b = render_with(&s, &hair, &m, 128, 4, 2);
        for name in AOV_NAMES {
            let pa = encode_png(&a, name, 0.0).unwrap();
            let pb = encode_png(&b, name, 0.0).unwrap();
            assert!(pa == pb, "{g}: {name} PNG differs between 1 and 2 threads");
        }
        let bits = |v: &[Vec3]| {
            v.iter()
                .flat_map(|c| c.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            bits(&a.beauty),
            bits(&b.beauty),
            "{g}: float beauty differs"
        );
        assert_eq!(
            a.depth.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.depth.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}

fn with_input(text: &str, node: &str, input: &str, value: serde_json::Value) -> String {
    let mut doc: serde_json::Value = serde_json::from_str(text).unwrap();
    let nodes = doc["nodes"].as_array_mut().unwrap();
    let n = nodes
        .iter_mut()
        .find(|n| n["id"] == node)
        .unwrap_or_else(|| panic!("no node {node}"));
    n["inputs"][input] = value;
    doc.to_string()
}

/// The hair's own light per pixel (every lobe AOV, not the head or the background).
fn hair_light(a: &Aovs) -> Vec<Vec3> {
    (0..a.beauty.len())
        .map(|i| a.r[i] + a.tt[i] + a.trt[i] + a.glint[i] + a.back[i] + a.forward[i])
        .collect()
}

#[test]
fn the_head_reflects_light_onto_the_hair_with_multiple_scattering_only() {
    let (hair, head) = small_groom(3000);
    let mut s = scene(&hair, head);
    let text = std::fs::read_to_string(graphs_dir().join("blonde.json")).unwrap();
    let dual = compile_text(&text);
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let out = doc["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["id"] == "out")
        .unwrap();
    out["inputs"].as_object_mut().unwrap().remove("multiple");
    let single = compile_text(&doc.to_string());
    let total = |v: &[Vec3]| v.iter().map(|c| lum(*c)).sum::<f32>();
    let mut lit = |color: f32, m: &tress_graph::CompiledMaterial| {
        s.head_color = Vec3::splat(color);
        hair_light(&render_with(&s, &hair, m, 96, 2, 0))
    };
    let (black, grey, white) = (lit(0.0, &dual), lit(0.5, &dual), lit(1.0, &dual));
    // A brighter head gives the hair more light, in proportion (the head's radiance is linear
    // in its albedo), and never less anywhere.
    let (b, g, w) = (total(&black), total(&grey), total(&white));
    assert!(g > 1.01 * b, "a grey head adds {} to {b}", g - b);
    assert!(
        ((w - g) - (g - b)).abs() <= 0.02 * (g - b),
        "not linear in the albedo: {b} {g} {w}"
    );
    for (i, (x, y)) in black.iter().zip(&grey).enumerate() {
        assert!(
            (*y - *x).min_element() >= -1e-5 * (1.0 + x.max_element()),
            "pixel {i} darker with a brighter head"
        );
    }
    // Single scattering sees only the lights: the head's albedo changes nothing in the hair.
    assert_eq!(lit(0.0, &single), lit(1.0, &single));
}

#[test]
fn back_intensity_changes_only_the_back_aov() {
    let (hair, head) = small_groom(3000);
    let text = std::fs::read_to_string(graphs_dir().join("blonde.json")).unwrap();
    let s = scene(&hair, head);
    let a = render_with(
        &s,
        &hair,
        &compile_text(&with_input(&text, "ms", "back_intensity", 1.0.into())),
        128,
        2,
        0,
    );
    let b = render_with(
        &s,
        &hair,
        &compile_text(&with_input(&text, "ms", "back_intensity", 2.0.into())),
        128,
        2,
        0,
    );
    for (name, x, y) in [
        ("r", &a.r, &b.r),
        ("tt", &a.tt, &b.tt),
        ("trt", &a.trt, &b.trt),
        ("glint", &a.glint, &b.glint),
        ("forward", &a.forward, &b.forward),
        ("head", &a.head, &b.head),
    ] {
        assert_eq!(x, y, "{name} changed with back_intensity");
    }
    assert_eq!(a.alpha, b.alpha);
    let (sa, sb): (f32, f32) = (
        a.back.iter().map(|c| lum(*c)).sum(),
        b.back.iter().map(|c| lum(*c)).sum(),
    );
    assert!(sa > 0.01, "no back scattering to compare ({sa})");
    // Back scattering is linear in I_Back.
    assert!((sb / sa - 2.0).abs() < 1e-3, "back doubled? {sa} -> {sb}");
}

/// Luminance-weighted centroid (x, y) of an AOV and its total.
fn centroid(img: &[Vec3], size: usize) -> (f32, f32, f32) {
    let (mut sx, mut sy, mut sw) = (0.0f64, 0.0f64, 0.0f64);
    for (i, c) in img.iter().enumerate() {
        let w = lum(*c) as f64;
        sx += w * (i % size) as f64;
        sy += w * (i / size) as f64;
        sw += w;
    }
    ((sx / sw) as f32, (sy / sw) as f32, sw as f32)
}

#[test]
fn r_shift_moves_the_highlight_along_the_strands() {
    let (hair, head) = small_groom(4000);
    let text = std::fs::read_to_string(graphs_dir().join("brunette.json")).unwrap();
    let mut s = scene(&hair, head);
    // Straight on from behind, light from above the camera: strands run down the image.
    s.camera = Camera::framing(framing_bounds(&hair, Some(&head))).orbit(180.0);
    let to_cam = (s.camera.eye - s.camera.target).normalize();
    s.lights.truncate(1);
    s.lights[0].kind = LightKind::Directional {
        direction: (to_cam + Vec3::new(0.0, 0.5, 0.0)).normalize(),
    };
    let size = 128;
    let mut ys = Vec::new();
    for shift in [-12.0, -4.0, 4.0] {
        let m = compile_text(&with_input(&text, "r", "shift", serde_json::json!(shift)));
        let a = render_with(&s, &hair, &m, size as u32, 2, 0);
        let (cx, cy, total) = centroid(&a.r, size);
        assert!(total > 0.05, "no R highlight at shift {shift}");
        ys.push((cx, cy));
    }
    // Hair hanging down the back runs vertically: the highlight band moves vertically,
    // monotonically with the shift, by several pixels.
    let dy1 = ys[1].1 - ys[0].1;
    let dy2 = ys[2].1 - ys[1].1;
    assert!(dy1.abs() > 2.0 && dy2.abs() > 2.0, "centroids {ys:?}");
    assert!(dy1.signum() == dy2.signum(), "not monotonic: {ys:?}");
    let dx = (ys[2].0 - ys[0].0).abs();
    assert!(
        dx < 0.5 * (ys[2].1 - ys[0].1).abs(),
        "moved across, not along: {ys:?}"
    );
}

/// A tiny deterministic generator for the sweep.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn no_nan_or_inf_in_any_aov_over_a_parameter_sweep() {
    let (hair, head) = small_groom(800);
    let mut rng = Lcg(42);
    let mut rendered = 0;
    for g in [
        "blonde.json",
        "physical_brown.json",
        "root_to_tip.json",
        "supernatural.json",
    ] {
        let text = std::fs::read_to_string(graphs_dir().join(g)).unwrap();
        for _ in 0..2 {
            let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
            for n in doc["nodes"].as_array_mut().unwrap() {
                let Some(ty) = tress_graph::registry::find(n["type"].as_str().unwrap()) else {
                    continue;
                };
                for def in ty.inputs {
                    // Sweep the values the graph sets (adding inputs could make it contradictory).
                    let given = n["inputs"].get(def.name);
                    if given.is_none_or(|v| v.get("from").is_some()) || def.name.contains("seed") {
                        continue;
                    }
                    let (lo, hi) = def.soft_range;
                    let v = match def.ty {
                        tress_graph::PortType::Float => {
                            serde_json::json!(lo + (hi - lo) * rng.next())
                        }
                        tress_graph::PortType::Color => {
                            serde_json::json!([rng.next() * 1.5, rng.next(), rng.next()])
                        }
                        _ => continue,
                    };
                    n["inputs"][def.name] = v;
                }
            }
            let doc = tress_graph::load_str(&doc.to_string(), g).unwrap_or_else(|e| panic!("{e}"));
            let m = match tress_graph::compile(&doc, &graphs_dir()) {
                Ok(m) => m,
                Err(e) => {
                    eprintln!("{g}: sweep material refused: {e}");
                    continue;
                }
            };
            let s = scene(&hair, head);
            let a = render_with(&s, &hair, &m, 48, 2, 0);
            rendered += 1;
            for name in AOV_NAMES {
                let ok = match a.rgb(name) {
                    Some(c) => c.iter().all(|v| v.is_finite()),
                    None => a.scalar(name).unwrap().iter().all(|v| v.is_finite()),
                };
                assert!(ok, "{g}: non-finite value in {name}");
            }
            assert!(
                a.alpha.iter().all(|v| (0.0..=1.0).contains(v)),
                "{g}: alpha out of [0,1]"
            );
            assert_sum(&a);
        }
    }
    assert!(rendered >= 6, "only {rendered} sweep materials compiled");
}

#[test]
fn alpha_is_in_unit_range_and_background_is_transparent() {
    let (hair, head) = small_groom(2000);
    let s = scene(&hair, head);
    let a = render_with(&s, &hair, &example("black.json"), 96, 4, 0);
    assert!(a.alpha.iter().all(|v| (0.0..=1.0).contains(v)));
    // Corners are background.
    for i in [0, 95, 96 * 95, 96 * 96 - 1] {
        assert_eq!(a.alpha[i], 0.0);
        assert_eq!(a.beauty[i], s.background);
        assert_eq!(a.depth[i], 0.0);
    }
    assert!(a.alpha.iter().any(|&v| v > 0.999), "no opaque pixel");
}

#[test]
fn preview_refines_and_cancel_stops() {
    let (hair, head) = small_groom(2000);
    let s = scene(&hair, head);
    let m = example("brunette.json");
    let settings = RenderSettings {
        width: 128,
        height: 128,
        samples: 2,
        ..Default::default()
    };
    let mut sizes = Vec::new();
    let cancel = AtomicBool::new(false);
    let last = render_preview(&s, &hair, &m, &settings, &cancel, &mut |img, step| {
        sizes.push((img.width, step.index, step.last));
    })
    .unwrap();
    // Quarter size, full size at one sample, then the settings' two samples.
    assert_eq!(sizes, vec![(32, 0, false), (128, 1, false), (128, 2, true)]);
    assert_eq!(last.width, 128);
    // The final preview image equals a plain render with the same settings.
    let full = render_with(&s, &hair, &m, 128, 2, 0);
    assert_eq!(last.beauty, full.beauty);

    // Cancel raised after the first refinement: the render stops with Cancelled.
    let cancel = AtomicBool::new(false);
    let mut calls = 0;
    let r = render_preview(&s, &hair, &m, &settings, &cancel, &mut |_, _| {
        calls += 1;
        cancel.store(true, Ordering::Relaxed);
    });
    assert!(matches!(r, Err(RenderError::Cancelled)), "{r:?}");
    assert_eq!(calls, 1);
    // A pre-raised flag stops a full render too.
    let r = render(&s, &hair, &m, &settings, &|_| {}, &AtomicBool::new(true));
    assert!(matches!(r, Err(RenderError::Cancelled)));
}

/// The quarter-size preview draws one strand in four, four times as wide: its coverage must
/// stay that of the plain quarter-size render of every strand, and its brightness close to
/// the full-size image it stands in for.
#[test]
fn coarse_preview_keeps_the_coverage_of_every_strand() {
    let (hair, head) = small_groom(4000);
    let s = scene(&hair, head);
    let m = example("brunette.json");
    let settings = RenderSettings {
        width: 256,
        height: 256,
        samples: 1,
        ..Default::default()
    };
    let mut images = Vec::new();
    render_preview(
        &s,
        &hair,
        &m,
        &settings,
        &AtomicBool::new(false),
        &mut |img, _| {
            images.push(img.clone());
        },
    )
    .unwrap();
    assert_eq!(images.len(), 2);
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let mean_lum = |a: &tress_render::Aovs| {
        a.beauty.iter().map(|&c| lum(c)).sum::<f32>() / a.beauty.len() as f32
    };
    let coarse = &images[0];
    let every_strand = render_with(&s, &hair, &m, 64, 1, 0);
    let (a_coarse, a_all) = (mean(&coarse.alpha), mean(&every_strand.alpha));
    assert!(
        a_all > 0.05,
        "the groom covers too little of the image: {a_all}"
    );
    assert!(
        (a_coarse - a_all).abs() <= 0.03 * a_all,
        "coarse coverage {a_coarse} vs every strand {a_all}"
    );
    let (l_coarse, l_full) = (mean_lum(coarse), mean_lum(&images[1]));
    assert!(
        (l_coarse - l_full).abs() <= 0.25 * l_full,
        "coarse brightness {l_coarse} vs full size {l_full}"
    );
}

#[test]
fn progress_reaches_one_and_bad_settings_are_refused() {
    let (hair, head) = small_groom(500);
    let s = scene(&hair, head);
    let m = example("brunette.json");
    let last = std::sync::Mutex::new(0.0f32);
    let settings = RenderSettings {
        width: 64,
        height: 64,
        samples: 1,
        ..Default::default()
    };
    render(
        &s,
        &hair,
        &m,
        &settings,
        &|f| {
            let mut l = last.lock().unwrap();
            *l = l.max(f);
        },
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(*last.lock().unwrap(), 1.0);
    let bad = RenderSettings {
        width: 0,
        ..settings
    };
    let e = render(&s, &hair, &m, &bad, &|_| {}, &AtomicBool::new(false)).unwrap_err();
    assert!(e.to_string().contains("size"), "{e}");
    let bad = RenderSettings {
        samples: 0,
        ..settings
    };
    let e = render(&s, &hair, &m, &bad, &|_| {}, &AtomicBool::new(false)).unwrap_err();
    assert!(e.to_string().contains("samples"), "{e}");
    let mut broken = hair.clone();
    broken.points[3].x = f32::NAN;
    let e = render(&s, &broken, &m, &settings, &|_| {}, &AtomicBool::new(false)).unwrap_err();
    assert!(e.to_string().contains("point 3"), "{e}");
}

#[test]
fn exr_is_one_part_of_aov_channels_that_reads_back_and_png_is_written_atomically() {
    let (hair, head) = small_groom(800);
    let s = scene(&hair, head);
    let a = render_with(&s, &hair, &example("red.json"), 40, 1, 0);
    let dir = std::env::temp_dir().join(format!("tress-render-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let exr_path = dir.join("out.exr");
    let info = ExrInfo {
        graph: "Red".into(),
        command: "tress render red.json".into(),
        settings_hash: "0123456789abcdef".into(),
        tile: None,
        full_size: (40, 40),
        y0: 0,
    };
    write_exr_atomic(&exr_path, &a, &info).unwrap();
    let img = exr::prelude::read_all_flat_layers_from_file(&exr_path).unwrap();
    assert_eq!(img.layer_data.len(), 1, "one part");
    let layer = &img.layer_data[0];
    assert!(layer.attributes.layer_name.is_none());
    let mut names: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    names.sort();
    let mut want: Vec<String> = ["R", "G", "B", "A", "depth.Z"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for aov in ["r", "tt", "trt", "glint", "back", "forward", "head"] {
        for c in ["R", "G", "B"] {
            want.push(format!("{aov}.{c}"));
        }
    }
    want.sort();
    assert_eq!(names, want);
    // The beauty's G and the alpha hold the linear floats exactly.
    let ch = |n: &str| -> Vec<f32> {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == n)
            .unwrap();
        c.sample_data.values_as_f32().collect()
    };
    assert_eq!(ch("G"), a.beauty.iter().map(|c| c.y).collect::<Vec<f32>>());
    assert_eq!(ch("A"), a.alpha);
    assert_eq!(ch("tt.B"), a.tt.iter().map(|c| c.z).collect::<Vec<f32>>());
    // What tress reads back is what it wrote, and writing it again gives the same bytes
    // (the attributes are in a fixed order).
    let (back_aovs, back_info) = read_exr(&exr_path).unwrap();
    assert_eq!(back_info, info);
    assert_eq!(back_aovs.beauty, a.beauty);
    assert_eq!(back_aovs.depth, a.depth);
    assert_eq!(
        encode_exr(&a, &info).unwrap(),
        std::fs::read(&exr_path).unwrap()
    );
    // A band at the wrong place is refused.
    let off = ExrInfo {
        y0: 1,
        ..info.clone()
    };
    assert!(encode_exr(&a, &off).is_err());
    std::fs::remove_file(&exr_path).unwrap();

    let png_path = dir.join("out.png");
    write_png_atomic(&png_path, &a, "beauty", 1.0).unwrap();
    let back = image::open(&png_path).unwrap().to_rgb8();
    assert_eq!(back.dimensions(), (40, 40));
    let e = write_png_atomic(&png_path, &a, "nope", 0.0).unwrap_err();
    assert!(e.to_string().contains("nope"));
    // No temporary files are left behind, even after the failure.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    let e = write_png_atomic(&dir.join("missing/x.png"), &a, "beauty", 0.0).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every level of a preview, in order.
fn preview_images(
    session: Option<&mut PreviewSession>,
    s: &Scene,
    hair: &StrandSet,
    m: &CompiledMaterial,
    settings: &RenderSettings,
) -> Vec<Aovs> {
    let mut out = Vec::new();
    let cancel = AtomicBool::new(false);
    let mut keep = |a: &Aovs, _: PreviewStep| out.push(a.clone());
    match session {
        Some(p) => p.render(s, hair, m, settings, &cancel, &mut keep),
        None => render_preview(s, hair, m, settings, &cancel, &mut keep),
    }
    .unwrap();
    out
}

/// The preview session tests' groom, scene and a small two-sample preview size.
fn preview_fixture() -> (StrandSet, Scene, RenderSettings) {
    let (hair, head) = small_groom(1500);
    let s = scene(&hair, head);
    let settings = RenderSettings {
        width: 96,
        height: 96,
        samples: 2,
        threads: 2,
        ..Default::default()
    };
    (hair, s, settings)
}

#[test]
fn preview_session_keeps_shadows_across_material_edits_and_rebuilds_them_for_new_lights() {
    let (hair, s, settings) = preview_fixture();
    let brunette = example("brunette.json");
    let blonde = example("blonde.json");
    let mut session = PreviewSession::new();
    assert!(!session.reuses_shadows(&s, &hair, &settings));
    let first = preview_images(Some(&mut session), &s, &hair, &brunette, &settings);
    assert_eq!(first, preview_images(None, &s, &hair, &brunette, &settings));

    // A material edit reuses the shadow maps, and every level equals a fresh preview.
    assert!(session.reuses_shadows(&s, &hair, &settings));
    let edited = preview_images(Some(&mut session), &s, &hair, &blonde, &settings);
    assert_ne!(edited.last(), first.last(), "the material change shows");
    assert_eq!(edited, preview_images(None, &s, &hair, &blonde, &settings));

    // Moved lights: the maps are rebuilt (a kept map would shadow from the old direction).
    let mut moved = s.clone();
    moved.lights.truncate(1);
    moved.lights[0].kind = LightKind::Directional {
        direction: Vec3::new(0.3, -1.0, 0.2).normalize(),
    };
    assert!(!session.reuses_shadows(&moved, &hair, &settings));
    let relit = preview_images(Some(&mut session), &moved, &hair, &blonde, &settings);
    assert_eq!(
        relit,
        preview_images(None, &moved, &hair, &blonde, &settings)
    );

    // Other strands: rebuilt too.
    let (other, _) = small_groom(1200);
    assert!(!session.reuses_shadows(&moved, &other, &settings));
    let regroomed = preview_images(Some(&mut session), &moved, &other, &blonde, &settings);
    assert_eq!(
        regroomed,
        preview_images(None, &moved, &other, &blonde, &settings)
    );
    // A different image size changes the shadow map quality: rebuilt.
    let bigger = RenderSettings {
        width: 400,
        height: 400,
        ..settings
    };
    assert!(!session.reuses_shadows(&moved, &other, &bigger));

    // A cancelled rebuild keeps nothing half built; the next render is complete and right.
    let cancel = AtomicBool::new(true);
    let r = session.render(&s, &hair, &blonde, &settings, &cancel, &mut |_, _| {});
    assert!(matches!(r, Err(RenderError::Cancelled)), "{r:?}");
    assert!(!session.reuses_shadows(&s, &hair, &settings));
    let again = preview_images(Some(&mut session), &s, &hair, &blonde, &settings);
    assert_eq!(again, edited);
    assert!(session.reuses_shadows(&s, &hair, &settings));
    session.clear();
    assert!(!session.reuses_shadows(&s, &hair, &settings));
}

#[test]
fn preview_session_reshades_kept_views_and_rasterizes_a_new_camera_again() {
    let (hair, s, settings) = preview_fixture();
    let mut session = PreviewSession::new();
    assert_eq!(session.kept_view_bytes(), 0);
    let brunette = preview_images(
        Some(&mut session),
        &s,
        &hair,
        &example("brunette.json"),
        &settings,
    );
    let kept = session.kept_view_bytes();
    assert!(kept > 0, "the levels' shading inputs are kept");

    // Re-shaded from the kept views, a varying material (a root-to-tip ramp), the physical
    // model (which reads the covered part of the fiber) and the first material again all
    // equal fresh previews, bit for bit; the kept views do not grow.
    for name in ["root_to_tip.json", "physical_brown.json", "brunette.json"] {
        let m = example(name);
        let again = preview_images(Some(&mut session), &s, &hair, &m, &settings);
        assert_eq!(
            again,
            preview_images(None, &s, &hair, &m, &settings),
            "{name}"
        );
        assert_eq!(session.kept_view_bytes(), kept, "{name}");
    }
    assert_eq!(
        preview_images(
            Some(&mut session),
            &s,
            &hair,
            &example("brunette.json"),
            &settings
        ),
        brunette
    );

    // A camera move keeps the shadow maps (they do not depend on the camera) but not the
    // views: the new view is rasterized, and equals a fresh preview.
    let mut moved = s.clone();
    moved.camera.eye += Vec3::new(0.05, 0.02, 0.0);
    assert!(session.reuses_shadows(&moved, &hair, &settings));
    let m = example("blonde.json");
    let turned = preview_images(Some(&mut session), &moved, &hair, &m, &settings);
    assert_eq!(turned, preview_images(None, &moved, &hair, &m, &settings));
    assert_ne!(
        turned.last(),
        preview_images(None, &s, &hair, &m, &settings).last(),
        "the camera move shows"
    );
    assert!(session.kept_view_bytes() > 0);
    session.clear();
    assert_eq!(session.kept_view_bytes(), 0);
}

#[test]
fn a_head_without_lights_renders_dark() {
    // No light: the head reflects nothing onto the hair (its table of lights is empty), in
    // the final render and in the preview (the fuzzer's scene with a head and no lights).
    let (hair, s, settings) = preview_fixture();
    let mut dark = s.clone();
    dark.lights.clear();
    let m = example("brunette.json");
    let unlit = |a: &Aovs| {
        [&a.r, &a.tt, &a.trt, &a.glint, &a.back, &a.forward, &a.head]
            .iter()
            .all(|layer| layer.iter().all(|c| c.max_element() == 0.0))
    };
    let a = render_with(&dark, &hair, &m, 64, 1, 2);
    assert!(unlit(&a), "every lobe and the head are black");
    assert!(
        a.alpha.iter().any(|&x| x > 0.5),
        "the hair still covers the image"
    );
    let levels = preview_images(None, &dark, &hair, &m, &settings);
    assert!(levels.iter().all(unlit));
}

#[test]
fn a_light_change_relights_the_kept_views_bit_for_bit() {
    // The head's reflected light (multiple scattering on) and a light count that changes:
    // every light entry of the kept points, their head light and the head's pixels are
    // made again.
    let (hair, s, settings) = preview_fixture();
    let m = example("brunette.json");
    let mut session = PreviewSession::new();
    preview_images(Some(&mut session), &s, &hair, &m, &settings);
    let kept = session.kept_view_bytes();
    assert!(kept > 0);
    let mut moved = s.clone();
    moved.lights.push(Light {
        kind: LightKind::Point {
            position: Vec3::new(-1.5, 1.0, 2.0),
        },
        color: tress_shading::Rgb::new(1.0, 0.8, 0.6),
        intensity: 3.0,
    });
    moved.lights[0].kind = LightKind::Directional {
        direction: Vec3::new(-0.4, 0.8, 0.3).normalize(),
    };
    let relit = preview_images(Some(&mut session), &moved, &hair, &m, &settings);
    assert_eq!(relit, preview_images(None, &moved, &hair, &m, &settings));
    assert_ne!(
        relit.last(),
        preview_images(None, &s, &hair, &m, &settings).last()
    );
    // The views were kept through the light change (relit, not rasterized again): they
    // grew only by the extra light's entries.
    assert!(session.kept_view_bytes() > kept);

    // A light change cancelled after its first image (the coarse view relit, the others
    // not): the next preview equals a fresh one.
    let cancel = AtomicBool::new(false);
    let mut images = 0;
    let r = session.render(&s, &hair, &m, &settings, &cancel, &mut |_, _| {
        images += 1;
        cancel.store(true, Ordering::Relaxed);
    });
    assert!(matches!(r, Err(RenderError::Cancelled)), "{r:?}");
    assert_eq!(images, 1);
    let again = preview_images(Some(&mut session), &s, &hair, &m, &settings);
    assert_eq!(again, preview_images(None, &s, &hair, &m, &settings));
}

#[test]
fn coarse_image_comes_before_the_full_shadow_maps_are_built() {
    let (hair, s, settings) = preview_fixture();
    let m = example("brunette.json");
    // Stop right after the coarse image: the coarse level's maps (one strand in four) are
    // kept, the full maps were never started.
    let mut session = PreviewSession::new();
    let cancel = AtomicBool::new(false);
    let mut shown = Vec::new();
    let r = session.render(&s, &hair, &m, &settings, &cancel, &mut |a, step| {
        shown.push((a.width, step.index));
        cancel.store(true, Ordering::Relaxed);
    });
    assert!(matches!(r, Err(RenderError::Cancelled)), "{r:?}");
    assert_eq!(shown, vec![(24, 0)]);
    assert!(!session.reuses_shadows(&s, &hair, &settings));
    // The next preview builds the rest and equals a fresh one, bit for bit.
    let whole = preview_images(Some(&mut session), &s, &hair, &m, &settings);
    assert_eq!(whole, preview_images(None, &s, &hair, &m, &settings));
    assert!(session.reuses_shadows(&s, &hair, &settings));
}

#[test]
fn the_last_preview_level_is_the_final_render_and_the_first_full_size_one_is_close() {
    let (hair, head) = small_groom(4000);
    let s = scene(&hair, head);
    let m = example("brunette.json");
    let settings = RenderSettings {
        width: 128,
        height: 128,
        samples: 2,
        threads: 2,
        ..Default::default()
    };
    let levels = preview_images(None, &s, &hair, &m, &settings);
    assert_eq!(levels.len(), 3);
    // The image that stays on screen is the renderer's, bit for bit.
    assert_eq!(levels[2], render_with(&s, &hair, &m, 128, 2, 2));
    // The full-size one-sample level rasterizes exactly like a one-sample render; only its
    // shadow maps are approximate (one strand in four, counted four times).
    let exact = render_with(&s, &hair, &m, 128, 1, 2);
    assert_eq!(levels[1].alpha, exact.alpha);
    let n = exact.beauty.len() as f32;
    let mean = |a: &Aovs| a.beauty.iter().map(|&c| lum(c)).sum::<f32>() / n;
    let diff = levels[1]
        .beauty
        .iter()
        .zip(&exact.beauty)
        .map(|(&a, &b)| (lum(a) - lum(b)).abs())
        .sum::<f32>()
        / n;
    let (approx, reference) = (mean(&levels[1]), mean(&exact));
    // Measured: 5.6% brighter (a noisier hair count n brightens on average, as the
    // attenuation is convex in n), 9.3% mean absolute difference; 3.0% and 5.8% on the
    // editor's 10k-strand groom.
    assert!(
        (approx - reference).abs() <= 0.08 * reference,
        "mean luminance {approx} against {reference} with exact shadow maps"
    );
    assert!(
        diff <= 0.12 * reference,
        "mean absolute difference {diff} against a mean of {reference}"
    );
}

#[test]
fn a_kept_view_is_not_reused_with_other_shadow_maps() {
    // With two samples the one-sample level reads the approximate maps; with one sample it
    // is the last level and reads the exact ones: its kept view must not be re-shaded.
    let (hair, s, two) = preview_fixture();
    let one = RenderSettings { samples: 1, ..two };
    let m = example("brunette.json");
    let mut session = PreviewSession::new();
    preview_images(Some(&mut session), &s, &hair, &m, &two);
    let after = preview_images(Some(&mut session), &s, &hair, &m, &one);
    assert_eq!(after, preview_images(None, &s, &hair, &m, &one));
    assert_eq!(after.last().unwrap(), &render_with(&s, &hair, &m, 96, 1, 2));
}

#[test]
fn a_band_is_bit_for_bit_those_rows_of_the_whole_image() {
    let (hair, head) = small_groom(800);
    let s = scene(&hair, head);
    let m = example("blonde.json");
    // 70 rows: bands that start and end inside 32-pixel tiles.
    let settings = RenderSettings {
        width: 48,
        height: 70,
        samples: 2,
        threads: 2,
        seed: 0,
        exposure: 0.0,
    };
    let cancel = AtomicBool::new(false);
    let whole = render(&s, &hair, &m, &settings, &|_| {}, &cancel).unwrap();
    let mut bands = Vec::new();
    for k in 1..=3 {
        let rows = band_rows(70, k, 3).unwrap();
        let band = render_band(&s, &hair, &m, &settings, rows, &|_| {}, &cancel).unwrap();
        assert_eq!(band, whole.rows(rows.0, rows.1), "band {k}");
        bands.push(band);
    }
    assert_eq!(Aovs::stack(&bands).unwrap(), whole);
    assert_eq!(band_rows(70, 1, 3), Some((0, 23)));
    assert_eq!(band_rows(70, 3, 3), Some((46, 70)));
    assert_eq!(band_rows(2, 1, 3), None);
    assert_eq!(band_rows(10, 4, 3), None);
    assert!(render_band(&s, &hair, &m, &settings, (5, 71), &|_| {}, &cancel).is_err());
}

#[test]
fn the_head_shows_through_more_hair_layers_than_a_pixel_keeps() {
    // Forty sheets of thin vertical strands between the camera and the head, out of the
    // light's way: every central pixel holds more hair fragments than the 16 it keeps, and
    // the head behind shows through the gaps by the hair's transmittance, 1 − alpha of the
    // hair alone. (It was merged into the remainder and shaded as a hair: zero.)
    let head = Ellipsoid {
        center: Vec3::ZERO,
        radii: Vec3::splat(1.0),
    };
    let (mut points, mut offsets) = (Vec::new(), vec![0u32]);
    for sheet in 0..40 {
        let z = 3.0 + 0.0125 * sheet as f32;
        let shift = 0.05 * ((sheet as f32 * 0.618_034) % 1.0);
        for j in 0..61 {
            let x = -1.5 + 0.05 * j as f32 + shift;
            points.extend([Vec3::new(x, 1.5, z), Vec3::new(x, -1.5, z)]);
            offsets.push(points.len() as u32);
        }
    }
    let hair = StrandSet {
        radii: vec![0.001; points.len()],
        colors: None,
        root_uv: vec![glam::Vec2::ZERO; offsets.len() - 1],
        points,
        offsets,
    };
    hair.validate().unwrap();
    let scene = |head: Option<Ellipsoid>| Scene {
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 10.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 12.0,
        },
        lights: vec![Light {
            // From the side and in front: its rays from the head pass beside the sheets.
            kind: LightKind::Directional {
                direction: Vec3::new(1.0, 0.0, 0.5).normalize(),
            },
            color: Vec3::ONE,
            intensity: 2.0,
        }],
        background: tress_shading::Rgb::ZERO,
        head,
        head_color: DEFAULT_HEAD_COLOR,
        environment: None,
    };
    let m = example("brunette.json");
    let bare = render_with(&scene(Some(head)), &StrandSet::default(), &m, 64, 4, 2);
    let hair_only = render_with(&scene(None), &hair, &m, 64, 4, 2);
    let both = render_with(&scene(Some(head)), &hair, &m, 64, 4, 2);
    let (mut n, mut sum_ratio) = (0, 0.0f32);
    for y in 24..40 {
        for x in 24..40 {
            let i = y * 64 + x;
            let expected = bare.head[i] * (1.0 - hair_only.alpha[i]);
            assert!(hair_only.alpha[i] > 0.5, "dense hair at {x},{y}");
            if expected.max_element() > 1e-4 {
                sum_ratio += lum(both.head[i]) / lum(expected);
                n += 1;
            }
        }
    }
    assert!(n > 100, "the head is lit behind the sheets ({n} pixels)");
    let mean = sum_ratio / n as f32;
    assert!(
        (mean - 1.0).abs() < 0.05,
        "the head shows through by the hair's transmittance: {mean:.3} of it"
    );
}
