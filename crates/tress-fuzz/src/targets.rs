//! What each loader is fed and what it must do with it: refuse (an `Err`) or give a result
//! whose every number is finite. A panic, a non-finite number or a slow case is a finding.

use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;
use tress_graph::{CompiledMaterial, ShadingContext};
use tress_hair::{hairfile, GroomParams, StrandSet};
use tress_render::{RenderSettings, Scene};
use tress_shading::dual::{AfcMaterial, TableCache};
use tress_shading::material::{Material, Shader};
use tress_shading::physical::PhysicalParams;

/// What a case did.
pub enum Outcome {
    /// The loader accepted it and every number checked was finite.
    Accepted,
    /// The loader refused it with an error.
    Refused,
    /// A bug: what went wrong.
    Finding(String),
}

/// The repository root (the fuzzer reads the shipped files as its seed corpus).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files(dir: &Path, ext: &str) -> Vec<Vec<u8>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    paths.sort();
    paths
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .filter_map(|p| std::fs::read(p).ok())
        .collect()
}

/// The seed corpus of a target.
pub fn corpus(target: &str) -> Vec<Vec<u8>> {
    let r = root();
    match target {
        "graph" => {
            let mut v = files(&r.join("graphs"), "json");
            v.extend(files(&r.join("tests/bad_graphs"), "json"));
            v
        }
        "hair" => {
            let mut v = Vec::new();
            for (strands, points, colors) in [(12, 4, false), (30, 6, true), (3, 2, false)] {
                let p = GroomParams {
                    strands,
                    points_per_strand: points,
                    ..GroomParams::ball()
                };
                let mut s = tress_hair::generate(&p).strands;
                if colors {
                    s.colors = Some(vec![Vec3::new(0.8, 0.6, 0.4); s.points.len()]);
                }
                if let Ok(b) = hairfile::write(&s) {
                    v.push(b);
                }
            }
            v
        }
        "scene" => {
            let mut v: Vec<Vec<u8>> = std::fs::read_dir(r.join("tests/data/groundtruth"))
                .map(|d| {
                    let mut p: Vec<PathBuf> = d.flatten().map(|e| e.path().join("scene.json")).collect();
                    p.sort();
                    p.into_iter().filter_map(|p| std::fs::read(p).ok()).collect()
                })
                .unwrap_or_default();
            let (scene, _, _) = fixture();
            v.push(scene.to_json_pretty().into_bytes());
            v.push(br#"{"preset": "studio", "head": null}"#.to_vec());
            v.push(br#"{"lights": [], "orbit_deg": 30}"#.to_vec());
            v
        }
        "params" => {
            let mut v = files(&r.join("crates/tress-shading/tests/data/afc"), "json");
            v.extend(files(&r.join("crates/tress-shading/tests/data/dual"), "json"));
            v.extend(files(&r.join("tests/data"), "json"));
            v
        }
        "csv" => vec![
            b"wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0.1,0.9,0.1,-0.2,0.8,0.3\n0,1,0,0,-1,0\n".to_vec(),
            b"\xef\xbb\xbf\"wo_x\",\"wo_y\",\"wo_z\",\"wi_x\",\"wi_y\",\"wi_z\",h,hairs_in_front\r\n1,0,0,0,1,0,0.5,3\r\n".to_vec(),
            b"id,wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,strand,t,root_u,root_v\n7,0.6,0.8,0,0,0.6,0.8,42,0.5,0.1,0.9\n".to_vec(),
        ],
        _ => Vec::new(),
    }
}

/// A tiny groom, its scene and a compiled material, shared by every render a case makes.
fn fixture() -> &'static (Scene, StrandSet, CompiledMaterial) {
    static F: OnceLock<(Scene, StrandSet, CompiledMaterial)> = OnceLock::new();
    F.get_or_init(|| {
        let groom = tress_hair::generate(&GroomParams {
            strands: 40,
            points_per_strand: 6,
            ..GroomParams::ball()
        });
        let bounds = tress_render::framing_bounds(&groom.strands, groom.head.as_ref());
        let scene = Scene::framed(bounds, "three_point", groom.head).expect("a preset");
        let material = tress_graph::compile_file(&root().join("graphs/blonde.json"))
            .expect("the blonde graph compiles");
        (scene, groom.strands, material)
    })
}

fn cache() -> &'static TableCache {
    static C: OnceLock<TableCache> = OnceLock::new();
    C.get_or_init(TableCache::new)
}

const DIRS: [(Vec3, Vec3); 6] = [
    (Vec3::new(0.1, 0.99, 0.1), Vec3::new(-0.2, 0.97, 0.1)),
    (Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, -1.0, 0.0)),
    (Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)),
    (Vec3::new(1.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
    (Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.6, 0.0, -0.8)),
    (Vec3::new(-0.3, -0.4, 0.866), Vec3::new(0.2, 0.97, 0.1)),
];

/// Shades `m` at hard direction pairs, hair counts and offsets; the first non-finite value.
fn shade_finite(m: &Material, what: &str) -> Result<(), String> {
    let shader = Shader::new(m, cache());
    for (i, (wo, wi)) in DIRS.iter().enumerate() {
        let (wo, wi) = (wo.normalize(), wi.normalize());
        for (h, n) in [(0.0, 0.0), (0.9, 3.0), (-1.0, 1e5)] {
            let t = shader.eval_hair_count(wo, wi, i as u32, h, n).total();
            if !t.is_finite() {
                return Err(format!(
                    "{what}: non-finite value {t:?} at dirs {i}, h {h}, n {n}"
                ));
            }
        }
    }
    Ok(())
}

/// Renders 8×8 at one sample; the first non-finite pixel of any AOV.
fn render_finite(scene: &Scene, hair: &StrandSet, m: &CompiledMaterial) -> Result<bool, String> {
    let settings = RenderSettings {
        width: 8,
        height: 8,
        samples: 1,
        threads: 1,
        seed: 1,
        exposure: 0.0,
    };
    let cancel = AtomicBool::new(false);
    let Ok(a) = tress_render::render(scene, hair, m, &settings, &|_| {}, &cancel) else {
        return Ok(false);
    };
    for (name, px) in [
        ("beauty", &a.beauty),
        ("r", &a.r),
        ("trt", &a.trt),
        ("glint", &a.glint),
    ] {
        if let Some(p) = px.iter().find(|p| !p.is_finite()) {
            return Err(format!("render: non-finite {name} pixel {p:?}"));
        }
    }
    if a.alpha.iter().chain(&a.depth).any(|v| !v.is_finite()) {
        return Err("render: non-finite alpha or depth".into());
    }
    Ok(true)
}

fn finding(e: String) -> Outcome {
    Outcome::Finding(e)
}

/// Runs one case of `target` in this process.
pub fn run(target: &str, data: &[u8], case: u64) -> Outcome {
    match target {
        "graph" => graph(data, case),
        "hair" => hair(data, case),
        "scene" => scene(data),
        "params" => params(data),
        _ => Outcome::Refused,
    }
}

fn graph(data: &[u8], case: u64) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::Refused; // the bounded reader refuses non-UTF-8 text
    };
    let Ok(doc) = tress_graph::load_str(text, "fuzz.json") else {
        return Outcome::Refused;
    };
    // Saving and loading again must give the same document.
    let again = tress_graph::load_str(&doc.to_json_pretty(), "saved.json");
    match again {
        Ok(d) if d.nodes.len() == doc.nodes.len() => {}
        Ok(_) => return finding("save/load round trip changed the node count".into()),
        Err(e) => return finding(format!("a saved document does not load: {e}")),
    }
    let Ok(compiled) = tress_graph::compile(&doc, &root().join("graphs")) else {
        return Outcome::Refused;
    };
    for (strand, t, uv) in [
        (0, 0.0, Vec2::ZERO),
        (7, 0.5, Vec2::new(0.3, 0.9)),
        (u32::MAX, 1.0, Vec2::new(-3.0, 7.5)),
    ] {
        let m = compiled.material_at(&ShadingContext {
            strand,
            t,
            root_uv: uv,
            position: Vec3::new(1.0, -2.0, 3.0),
            color: Vec3::new(0.8, 0.5, 0.2),
        });
        if let Err(e) = shade_finite(&m, "compiled graph") {
            return finding(e);
        }
    }
    if case.is_multiple_of(16) {
        let (scene, hair, _) = fixture();
        if let Err(e) = render_finite(scene, hair, &compiled) {
            return finding(e);
        }
    }
    Outcome::Accepted
}

fn hair(data: &[u8], case: u64) -> Outcome {
    let Ok(strands) = hairfile::read(data) else {
        return Outcome::Refused;
    };
    if strands.validate().is_err() {
        return finding("hairfile::read accepted strands that fail StrandSet::validate".into());
    }
    if case.is_multiple_of(4) && strands.points.len() <= 20_000 {
        let (_, _, material) = fixture();
        let bounds = tress_render::framing_bounds(&strands, None);
        let Some(scene) = Scene::framed(bounds, "key", None) else {
            return Outcome::Accepted;
        };
        if scene.validate().is_err() {
            // Framing a groom that spans 1e38 gives a camera the renderer refuses: fine.
            return Outcome::Refused;
        }
        match render_finite(&scene, &strands, material) {
            Err(e) => return finding(e),
            Ok(false) => return Outcome::Refused,
            Ok(true) => {}
        }
    }
    Outcome::Accepted
}

fn scene(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::Refused;
    };
    let (base, hair, material) = fixture();
    let bounds = tress_render::framing_bounds(hair, base.head.as_ref());
    let Ok(scene) = Scene::from_json(text, "fuzz.json", bounds, base.head) else {
        return Outcome::Refused;
    };
    match render_finite(&scene, hair, material) {
        Err(e) => finding(e),
        Ok(false) => Outcome::Refused,
        Ok(true) => Outcome::Accepted,
    }
}

fn params(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::Refused;
    };
    let mut accepted = false;
    if let Ok(m) = serde_json::from_str::<AfcMaterial>(text) {
        if m.validate().is_ok() {
            accepted = true;
            if let Err(e) = shade_finite(&Material::Afc(m), "AFC parameters") {
                return finding(e);
            }
        }
    }
    if let Ok(p) = serde_json::from_str::<PhysicalParams>(text) {
        if p.validate().is_ok() {
            accepted = true;
            let m = Material::Physical {
                params: p,
                multiple: None,
            };
            if let Err(e) = shade_finite(&m, "physical parameters") {
                return finding(e);
            }
        }
    }
    if accepted {
        Outcome::Accepted
    } else {
        Outcome::Refused
    }
}

/// Runs one `tress eval` case as a child process (the CSV reader is the command line's own):
/// exit 0 with finite numbers, or exit 2 with a message; never a signal, a panic or a hang.
pub fn csv_case(tress: &Path, dir: &Path, data: &[u8], case: u64) -> Outcome {
    let csv = dir.join("case.csv");
    if std::fs::write(&csv, data).is_err() {
        return Outcome::Refused;
    }
    let r = root();
    let (model, params) = match case % 3 {
        0 => (
            "--afc",
            r.join("crates/tress-shading/tests/data/afc/blonde.json"),
        ),
        1 => ("--physical", r.join("tests/data/physical_brown.json")),
        _ => ("--graph", r.join("graphs/root_to_tip.json")),
    };
    let mut cmd = std::process::Command::new(tress);
    cmd.arg("eval")
        .arg(model)
        .arg(&params)
        .arg("--input")
        .arg(&csv);
    if case.is_multiple_of(2) {
        cmd.arg("--lobes");
    }
    if case.is_multiple_of(5) {
        cmd.arg("--multiple");
    }
    let Ok(mut child) = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
    else {
        return finding("cannot start tress".into());
    };
    let start = std::time::Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if start.elapsed().as_secs() >= 20 => {
                let _ = child.kill();
                let _ = child.wait();
                return finding("tress eval ran for 20 s (a hang)".into());
            }
            Ok(None) => std::thread::sleep(std::time::Duration::from_millis(1)),
            Err(e) => return finding(format!("wait: {e}")),
        }
    }
    let Ok(out) = child.wait_with_output() else {
        return finding("no output".into());
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {
            let text = String::from_utf8_lossy(&out.stdout);
            let bad = text
                .lines()
                .skip(1)
                .flat_map(|l| l.split(','))
                .find(|c| !c.parse::<f64>().is_ok_and(f64::is_finite));
            match bad {
                Some(c) => finding(format!("tress eval printed `{c}`")),
                None => Outcome::Accepted,
            }
        }
        Some(2) if !stderr.contains("panicked") && stderr.trim_end().lines().count() == 1 => {
            Outcome::Refused
        }
        Some(c) => finding(format!("tress eval exit {c}: {stderr}")),
        None => finding(format!("tress eval killed by a signal: {stderr}")),
    }
}
