//! Issue 18's hard inputs: every one ends in one clear, located error with exit 2, or a correct
//! finite result — never a panic, a signal, a hang, unbounded memory or NaN. Each test is a
//! case an adversarial pass (or the fuzzer, `scripts/fuzz`) found.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// A fresh, empty scratch directory for one test.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-hard-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A graph whose TT color runs through a chain of `n` linked math nodes.
fn chain_graph(n: usize) -> String {
    let mut nodes =
        vec![r#"{"id": "c0", "type": "color", "inputs": {"value": [0.5, 0.4, 0.3]}}"#.to_string()];
    for i in 1..n {
        nodes.push(format!(
            r#"{{"id": "c{i}", "type": "math", "inputs": {{"operation": "add", "a": {{"from": "c{}"}}, "b": [0, 0, 0]}}}}"#,
            i - 1
        ));
    }
    nodes.push(format!(
        r#"{{"id": "tt", "type": "tt_lobe", "inputs": {{"color": {{"from": "c{}"}}}}}}"#,
        n - 1
    ));
    nodes.push(
        r#"{"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}}}"#.to_string(),
    );
    format!(
        "{{\"format\": \"tress-material\", \"version\": 1, \"name\": \"chain\", \"nodes\": [\n{}\n]}}\n",
        nodes.join(",\n")
    )
}

#[test]
fn a_chain_of_30000_nodes_is_too_large_not_a_stack_overflow() {
    let d = scratch("chain");
    let g = d.join("chain30k.json");
    std::fs::write(&g, chain_graph(30_000)).unwrap();
    let err = tress_err(&["check", s(&g)]);
    assert!(
        err.contains("chain30k.json") && err.contains("too large"),
        "{err}"
    );
    // A deep chain that fits compiles to the right color: 300 links (past the compiler's
    // recursion depth of 256) adding zero keep TT's color (0.5, 0.4, 0.3).
    let g = d.join("chain300.json");
    std::fs::write(&g, chain_graph(300)).unwrap();
    let out = tress_ok(&["check", s(&g)]);
    assert!(
        out.contains("0.5, 0.4, 0.3") || out.contains("0.5 0.4 0.3"),
        "{out}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// CRC-32 (IEEE) of PNG chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend((data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend(crc32(&body).to_be_bytes());
}

/// A tiny PNG whose header claims `w`×`h` RGB pixels (its data is cut short: only the header
/// may be read).
fn claimed_png(w: u32, h: u32) -> Vec<u8> {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    chunk(&mut png, b"IHDR", &ihdr);
    chunk(&mut png, b"IDAT", &[0x78, 0x9c, 0x03, 0x00]);
    chunk(&mut png, b"IEND", &[]);
    png
}

#[test]
fn a_png_claiming_20000_squared_is_refused_from_its_header() {
    let d = scratch("png");
    std::fs::write(d.join("huge.png"), claimed_png(20_000, 20_000)).unwrap();
    let g = d.join("textured.json");
    std::fs::write(
        &g,
        r#"{"format": "tress-material", "version": 1, "name": "t", "nodes": [
  {"id": "map", "type": "texture", "inputs": {"file": "huge.png"}},
  {"id": "tt", "type": "tt_lobe", "inputs": {"color": {"from": "map"}}},
  {"id": "out", "type": "hair_material", "inputs": {"tt": {"from": "tt"}}}
]}"#,
    )
    .unwrap();
    let err = tress_err(&["check", s(&g)]);
    assert!(
        err.contains("textured.json") && err.contains("map") && err.contains("20000×20000"),
        "{err}"
    );
    assert!(err.contains("8192×8192"), "the limit is documented: {err}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn strand_counts_are_estimated_before_allocating() {
    let d = scratch("strands");
    let out = d.join("x.png");
    let hair = d.join("x.hair");
    for args in [
        vec![
            "render",
            "graphs/blonde.json",
            "--strands",
            "100000000",
            "-o",
            s(&out),
        ],
        vec!["hair", "generate", "--strands", "100000000", "-o", s(&hair)],
    ] {
        let err = tress_err(&args);
        assert!(
            err.contains("100000000 strands")
                && err.contains("GiB")
                && err.contains("--max-memory"),
            "{err}"
        );
    }
    // The estimate is proportional: 1e8 strands × 24 points × 48 bytes ≈ 107 GiB to groom.
    let err = tress_err(&[
        "hair",
        "generate",
        "--strands",
        "100000000",
        "--max-memory",
        "100G",
        "-o",
        s(&hair),
    ]);
    assert!(err.contains("107.3 GiB"), "{err}");
    // A small limit refuses a small groom too; raising it lets the groom through.
    let err = tress_err(&[
        "hair",
        "generate",
        "--strands",
        "1000",
        "--max-memory",
        "1M",
        "-o",
        s(&hair),
    ]);
    assert!(err.contains("1000 strands"), "{err}");
    tress_ok(&[
        "hair",
        "generate",
        "--strands",
        "1000",
        "--max-memory",
        "1G",
        "-o",
        s(&hair),
    ]);
    assert_eq!(names(&d), ["x.hair"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn image_sizes_are_estimated_and_large_beauty_pngs_render_in_bands() {
    let d = scratch("size");
    let out = d.join("big.png");
    // Every AOV of 8192² is kept whole: refused under 4 GiB, with the estimate.
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "--size",
        "8192x8192",
        "--aovs",
        "--max-memory",
        "4G",
        "-o",
        s(&out),
    ]);
    assert!(err.contains("8192x8192") && err.contains("GiB"), "{err}");
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "--size",
        "8192x8192",
        "-o",
        s(&d.join("big.exr")),
        "--max-memory",
        "4G",
    ]);
    assert!(err.contains("GiB"), "{err}");
    // The beauty PNG alone is rendered band by band: its estimate fits in 4 GiB (measured by
    // hand: see docs/ARCHITECTURE.md), but not in 256 MiB.
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "--size",
        "8192x8192",
        "--max-memory",
        "256M",
        "-o",
        s(&out),
    ]);
    let gib: f64 = err
        .split("needs about ")
        .nth(1)
        .and_then(|r| r.split(" GiB").next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("an estimate in GiB: {err}"));
    assert!(gib > 0.25 && gib < 4.0, "{err}");
    assert!(names(&d).is_empty());
    // Just past the banding threshold (2048²), the banded beauty PNG is byte for byte the
    // beauty of the whole-image render that `--aovs` makes.
    let base = [
        "render",
        "graphs/blonde.json",
        "--hair",
        "ball",
        "--strands",
        "60",
        "--samples",
        "1",
        "--size",
        "2049x2048",
    ];
    let banded = d.join("banded.png");
    let whole = d.join("whole.png");
    let mut a = base.to_vec();
    a.extend(["-o", s(&banded)]);
    tress_ok(&a);
    let mut b = base.to_vec();
    b.extend(["--aovs", "-o", s(&whole)]);
    tress_ok(&b);
    assert!(std::fs::read(&banded).unwrap() == std::fs::read(&whole).unwrap());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let d = scratch("same");
    // A graph file named like an image: rendering it over itself would replace the graph.
    let g = d.join("look.png");
    std::fs::copy(root().join("graphs/blonde.json"), &g).unwrap();
    let before = std::fs::read(&g).unwrap();
    let dotted = d.join(".").join("look.png");
    let err = tress_err(&["render", s(&g), "--size", "16x16", "-o", s(&dotted)]);
    assert!(err.contains("is the graph"), "{err}");
    let err = tress_err(&["plot", s(&g), "--kind", "azimuthal", "-o", s(&dotted)]);
    assert!(err.contains("is the graph"), "{err}");
    let err = tress_err(&[
        "plot",
        "graphs/blonde.json",
        "--kind",
        "azimuthal",
        "--compare",
        s(&g),
        "-o",
        s(&g),
    ]);
    assert!(err.contains("--compare graph"), "{err}");
    // An AOV file named like the scene.
    let scene = d.join("shot.tt.png");
    std::fs::write(&scene, "{}").unwrap();
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "--scene",
        s(&scene),
        "--size",
        "16x16",
        "--aovs",
        "-o",
        s(&d.join("shot.png")),
    ]);
    assert!(err.contains("is the scene"), "{err}");
    assert_eq!(std::fs::read(&g).unwrap(), before);
    assert_eq!(names(&d), ["look.png", "shot.tt.png"]);
    std::fs::remove_dir_all(&d).unwrap();
}

fn blonde_with(edit: &dyn Fn(&mut serde_json::Value)) -> String {
    let text = std::fs::read_to_string(data("afc/blonde.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    v.to_string()
}

const SPREAD_DIRS: &str = "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,hairs_in_front\n\
    0.1,0.9,0.1,-0.2,0.8,0.3,0\n\
    0,1,0,0,-1,0,3\n\
    1,0,0,1,0,0,0\n\
    1,0,0,-1,0,0,100\n\
    0.6,0,0.8,-0.6,0,-0.8,1e5\n\
    -0.3,-0.4,0.866,0.2,0.97,0.1,0\n";

fn all_finite(csv: &str) -> bool {
    csv.lines()
        .skip(1)
        .flat_map(|l| l.split(','))
        .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite))
}

#[test]
fn intensities_near_1e38_are_refused_and_the_limit_gives_finite_values() {
    let d = scratch("intensity");
    let dirs = d.join("dirs.csv");
    std::fs::write(&dirs, SPREAD_DIRS).unwrap();
    let huge = d.join("huge.json");
    std::fs::write(
        &huge,
        blonde_with(&|v| {
            v["r"]["intensity"] = 1e38.into();
            v["trt"]["intensity"] = 3e38.into();
        }),
    )
    .unwrap();
    let err = tress_err(&["eval", "--afc", s(&huge), "--input", s(&dirs), "--lobes"]);
    assert!(err.contains("r.intensity") && err.contains("1e38"), "{err}");
    // The graph: `check` refuses it, naming the node and input, the number printed short.
    let g = d.join("g.json");
    let text = std::fs::read_to_string(root().join("graphs/blonde.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for n in v["nodes"].as_array_mut().unwrap() {
        if n["type"] == "trt_lobe" {
            n["inputs"]["intensity"] = 1e308.into();
        }
    }
    std::fs::write(&g, v.to_string()).unwrap();
    let err = tress_err(&["check", s(&g)]);
    assert!(
        err.contains("input 'intensity'") && err.contains("value 1e308 is outside"),
        "{err}"
    );
    assert!(!err.contains("cannot be negative"), "{err}");
    // At the limit every lobe, alone and with dual scattering, is finite.
    let top = d.join("top.json");
    std::fs::write(
        &top,
        blonde_with(&|v| {
            for l in ["r", "tt", "trt"] {
                v[l]["intensity"] = 1e6.into();
                v[l]["color"] = serde_json::json!([1e6, 1e6, 1e6]);
            }
            v["glints"]["intensity"] = 1e6.into();
        }),
    )
    .unwrap();
    for flags in [&["--lobes"][..], &["--lobes", "--multiple"][..]] {
        let out = eval_text("--afc", &top, &dirs, flags);
        assert!(all_finite(&out), "{flags:?}: {out}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn scene_magnitudes_that_overflow_are_refused() {
    let d = scratch("scene");
    let out = d.join("x.png");
    let cases = [
        (
            r#"{"head": {"center": [0,0,0], "radii": [1e-20, 1e-20, 1e-20]}}"#,
            "head.radii",
        ),
        (
            r#"{"head": {"center": [0,0,0], "radii": [1e30, 9, 9]}}"#,
            "head.radii",
        ),
        (
            r#"{"lights": [{"type": "point", "position": [1e20, 0, 0], "color": [1,1,1], "intensity": 1}]}"#,
            "lights[0].position",
        ),
        (
            r#"{"lights": [{"type": "directional", "direction": [0,0,1], "color": [1e20,1,1], "intensity": 1e20}]}"#,
            "lights[0]",
        ),
    ];
    for (i, (scene, field)) in cases.iter().enumerate() {
        let p = d.join(format!("scene{i}.json"));
        std::fs::write(&p, scene).unwrap();
        let err = tress_err(&[
            "render",
            "graphs/blonde.json",
            "--scene",
            s(&p),
            "-o",
            s(&out),
        ]);
        assert!(
            err.contains(&format!("scene{i}.json")) && err.contains(field),
            "{err}"
        );
    }
    // `"lights": []` is no light: only the head's and background's pixels, no hair highlight,
    // while the default rig lights the same hair.
    let dark = d.join("dark.json");
    std::fs::write(
        &dark,
        r#"{"lights": [], "background": [0, 0, 0], "head": null}"#,
    )
    .unwrap();
    let lit = d.join("lit.json");
    std::fs::write(&lit, r#"{"background": [0, 0, 0], "head": null}"#).unwrap();
    let mut sums = Vec::new();
    for (scene, name) in [(&dark, "dark.png"), (&lit, "lit.png")] {
        let p = d.join(name);
        tress_ok(&[
            "render",
            "graphs/blonde.json",
            "--hair",
            "ball",
            "--strands",
            "300",
            "--size",
            "32x32",
            "--samples",
            "1",
            "--scene",
            s(scene),
            "-o",
            s(&p),
        ]);
        let img = image::open(&p).unwrap().to_rgb8();
        sums.push(
            img.pixels()
                .map(|p| p.0.iter().map(|&c| u64::from(c)).sum::<u64>())
                .sum::<u64>(),
        );
    }
    assert_eq!(sums[0], 0, "no lights, black background: black");
    assert!(sums[1] > 0, "{sums:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn non_unit_directions_are_normalized_for_both_models_and_zero_is_refused() {
    let d = scratch("dirs");
    let long = d.join("long.csv");
    let unit = d.join("unit.csv");
    std::fs::write(
        &long,
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n2,0,0,0,3,0\n0,0.5,0.5,0,-7,0\n",
    )
    .unwrap();
    let r = 0.5f64.sqrt();
    std::fs::write(
        &unit,
        format!("wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n1,0,0,0,1,0\n0,{r},{r},0,-1,0\n"),
    )
    .unwrap();
    let afc = data("afc/blonde.json");
    let physical = data("physical_brown.json");
    for (model, params) in [("--afc", &afc), ("--physical", &physical)] {
        let a = eval_text(model, params, &long, &["--lobes"]);
        let b = eval_text(model, params, &unit, &["--lobes"]);
        assert!(all_finite(&a), "{model}: {a}");
        let (a, b) = (parse_csv(&a), parse_csv(&b));
        for (x, y) in a.iter().zip(&b) {
            for (k, v) in x {
                let (p, q): (f64, f64) = (v.parse().unwrap(), y[k].parse().unwrap());
                assert!(
                    (p - q).abs() <= 1e-5 * q.abs().max(1e-6),
                    "{model} {k}: {p} vs {q}"
                );
            }
        }
    }
    let zero = d.join("zero.csv");
    std::fs::write(
        &zero,
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0,1,0\n0,0,0,0,1,0\n",
    )
    .unwrap();
    for (model, params) in [("--afc", &afc), ("--physical", &physical)] {
        let err = tress_err(&["eval", model, s(params), "--input", s(&zero)]);
        assert!(err.contains("zero.csv:3:1: wo"), "{err}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[cfg(unix)]
#[test]
fn devices_are_refused_as_every_kind_of_input() {
    let z = "/dev/zero";
    let d = scratch("devzero");
    let out = d.join("x.png");
    let dirs = d.join("d.csv");
    std::fs::write(&dirs, "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0,1,0\n").unwrap();
    let afc = data("afc/blonde.json");
    let cases: Vec<Vec<&str>> = vec![
        vec!["check", z],
        vec!["render", z, "-o", s(&out)],
        vec!["render", "graphs/blonde.json", "--hair", z, "-o", s(&out)],
        vec!["render", "graphs/blonde.json", "--scene", z, "-o", s(&out)],
        vec!["eval", "--afc", z, "--input", s(&dirs)],
        vec!["eval", "--afc", s(&afc), "--input", z],
        vec!["eval", "--graph", z, "--input", s(&dirs)],
        vec!["hair", "info", z],
        vec!["plot", z, "--kind", "azimuthal", "-o", s(&out)],
    ];
    for args in cases {
        let err = tress_err(&args);
        assert!(
            err.contains("/dev/zero") && err.contains("character device"),
            "{args:?}: {err}"
        );
        assert_eq!(err.matches("/dev/zero").count(), 1, "named once: {err}");
    }
    // A directory too.
    let err = tress_err(&["check", s(&d)]);
    assert!(err.contains("directory"), "{err}");
    assert_eq!(names(&d), ["d.csv"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn aov_pngs_are_written_all_or_nothing() {
    let d = scratch("aovs");
    // One AOV's name is taken by a directory: the set fails before any file is replaced.
    std::fs::create_dir(d.join("shot.trt.png")).unwrap();
    let base = [
        "render",
        "graphs/blonde.json",
        "--hair",
        "ball",
        "--strands",
        "200",
        "--size",
        "24x24",
        "--samples",
        "1",
        "--aovs",
    ];
    let mut args = base.to_vec();
    let out = d.join("shot.png");
    args.extend(["-o", s(&out)]);
    let err = tress_err(&args);
    assert!(err.contains("shot.trt.png"), "{err}");
    assert_eq!(
        names(&d),
        ["shot.trt.png"],
        "no AOV written, no temporary left"
    );
    std::fs::remove_dir(d.join("shot.trt.png")).unwrap();
    // A temporary file a killed run left (its process is gone) is removed by the next run.
    let stale = d.join(".shot.png.tress-tmp-99999999-0");
    std::fs::write(&stale, b"half an image").unwrap();
    tress_ok(&args);
    assert!(!stale.exists() || !Path::new("/proc/self").exists());
    assert_eq!(names(&d).len(), tress_render_aov_count());
    std::fs::remove_dir_all(&d).unwrap();
}

/// beauty, r, tt, trt, glint, back, forward, head, alpha, depth.
fn tress_render_aov_count() -> usize {
    10
}

#[test]
fn csv_as_people_write_it() {
    let d = scratch("csv");
    let afc = data("afc/blonde.json");
    let plain = d.join("plain.csv");
    std::fs::write(&plain, "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0.6,0.8,0\n").unwrap();
    // A spreadsheet's export: byte order mark, CRLF, quoted headers and cells, blank lines.
    let excel = d.join("excel.csv");
    std::fs::write(
        &excel,
        "\u{feff}\"wo_x\",\"wo_y\",\"wo_z\",\"wi_x\",\"wi_y\",\"wi_z\"\r\n\r\n\"0\",\"1\",0, 0.6 ,\"0.8\",0\r\n",
    )
    .unwrap();
    let a = eval_text("--afc", &afc, &plain, &["--lobes"]);
    let b = eval_text("--afc", &afc, &excel, &["--lobes"]);
    assert_eq!(a, b);
    // Errors are located in the file as written (line 3, the fifth cell, after quotes).
    let bad = d.join("bad.csv");
    std::fs::write(
        &bad,
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\r\n0,1,0,0,1,0\r\n\"0\",\"1\",\"0\",\"0\",\"x\",0\r\n",
    )
    .unwrap();
    let err = tress_err(&["eval", "--afc", s(&afc), "--input", s(&bad)]);
    assert!(
        err.contains("bad.csv:3:17:") && err.contains("wi_y"),
        "{err}"
    );
    // A cell with a control character is escaped in the message.
    std::fs::write(
        &bad,
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0,\"\u{1b}[31m\",0\n",
    )
    .unwrap();
    let err = tress_err(&["eval", "--afc", s(&afc), "--input", s(&bad)]);
    assert!(
        err.contains("\\u{1b}[31m") && !err.contains('\u{1b}'),
        "{err}"
    );
    // A megabyte line of commas is read in one pass (it took 32.6 s when every field's column
    // was counted from the line start): an empty row, skipped.
    let commas = d.join("commas.csv");
    let mut text = String::from("wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0.6,0.8,0\n");
    text.push_str(&",".repeat(1 << 20));
    text.push('\n');
    std::fs::write(&commas, text).unwrap();
    assert_eq!(eval_text("--afc", &afc, &commas, &["--lobes"]), a);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn control_characters_in_ids_are_escaped() {
    let d = scratch("ids");
    let g = d.join("g.json");
    std::fs::write(
        &g,
        "{\"format\": \"tress-material\", \"version\": 1, \"name\": \"x\", \"nodes\": [\n\
         {\"id\": \"tt\", \"type\": \"tt_lobe\", \"inputs\": {\"color\": {\"from\": \"a\\u001b[2Jb\\nc\"}}},\n\
         {\"id\": \"out\", \"type\": \"hair_material\", \"inputs\": {\"tt\": {\"from\": \"tt\"}}}\n]}",
    )
    .unwrap();
    let err = tress_err(&["check", s(&g)]);
    assert!(err.contains("a\\u{1b}[2Jb\\nc"), "{err}");
    assert!(
        !err.contains('\u{1b}') && err.trim_end().lines().count() == 1,
        "{err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_reversed_glint_range_is_a_warning_in_check_and_eval() {
    let d = scratch("glints");
    let g = d.join("rev.json");
    std::fs::write(
        &g,
        r#"{"format": "tress-material", "version": 1, "name": "rev", "nodes": [
  {"id": "gl", "type": "glints", "inputs": {"angle_min": 40, "angle_max": 30}},
  {"id": "out", "type": "hair_material", "inputs": {"glints": {"from": "gl"}}}
]}"#,
    )
    .unwrap();
    let dirs = d.join("d.csv");
    std::fs::write(&dirs, "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0.6,0.8,0\n").unwrap();
    for args in [
        vec!["check", s(&g)],
        vec!["eval", "--graph", s(&g), "--input", s(&dirs)],
    ] {
        let out = tress(&args);
        assert!(out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("rev.json:2:")
                && err.contains("node 'gl', input 'angle_min'")
                && err.contains("reversed glint range: angle_min 40 > angle_max 30"),
            "{args:?}: {err}"
        );
        assert!(!String::from_utf8_lossy(&out.stdout).contains("warning"));
    }
    let p = d.join("afc.json");
    std::fs::write(
        &p,
        blonde_with(&|v| {
            v["glints"]["angle_min"] = 50.into();
            v["glints"]["angle_max"] = 20.into();
        }),
    )
    .unwrap();
    let out = tress(&["eval", "--afc", s(&p), "--input", s(&dirs)]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("afc.json: glints: warning: reversed glint range"),
        "{err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// The size a set of files takes on a tmpfs (whole 4 KiB pages).
fn pages_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len().div_ceil(4096) * 4096)
        .sum()
}

#[test]
fn a_full_disk_part_way_through_the_aovs_leaves_no_aov_file() {
    // A real full disk: a tmpfs with room for about half of the image set, mounted in a user
    // and mount namespace of the test's own (`unshare`, no root needed), so the writes fail
    // with ENOSPC from the kernel part-way through the set, through the same code path as any
    // render. (The failure-injection tests of tress-io check the same on a failing writer.)
    let d = scratch("fulldisk");
    let reference = d.join("reference");
    std::fs::create_dir(&reference).unwrap();
    let args: Vec<String> = [
        "render",
        "graphs/blonde.json",
        "--hair",
        "ball",
        "--strands",
        "300",
        "--size",
        "96x96",
        "--samples",
        "1",
        "--quiet",
        "--aovs",
        "-o",
    ]
    .map(String::from)
    .to_vec();
    let with_out = |dir: &Path| {
        let mut a = args.clone();
        a.push(dir.join("shot.png").to_str().unwrap().to_string());
        a
    };
    let reference_args = with_out(&reference);
    tress_ok(
        &reference_args
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(names(&reference).len(), tress_render_aov_count());
    let set_bytes = pages_bytes(&reference);
    let room_kib = set_bytes / 2 / 1024;
    // The full disk already holds last run's beauty image (one page), which must survive.
    let mnt = d.join("disk");
    std::fs::create_dir(&mnt).unwrap();
    let script = r#"mount -t tmpfs -o "size=$1k" tress-full "$2" || exit 97
printf 'last run' > "$2/shot.png"
shift 2
"$@" 2>"$TRESS_ERR"
echo "exit $?"
ls -A "$TRESS_DISK"
cat "$TRESS_DISK/shot.png""#;
    let err_file = d.join("stderr.txt");
    let tress_args = with_out(&mnt);
    let out = std::process::Command::new("unshare")
        .args([
            "--user",
            "--map-root-user",
            "--mount",
            "sh",
            "-c",
            script,
            "sh",
        ])
        .arg(room_kib.to_string())
        .arg(&mnt)
        .arg(env!("CARGO_BIN_EXE_tress"))
        .args(tress_args)
        .env("TRESS_ERR", &err_file)
        .env("TRESS_DISK", &mnt)
        .current_dir(root())
        .output();
    let out = match out {
        Ok(o) if o.status.code() != Some(97) && o.status.success() => o,
        other => {
            // No unshare, or user namespaces switched off: the kernel gives no full disk
            // without root here, and tress-io's failure-injection tests stand alone.
            eprintln!("skipped: cannot mount a small tmpfs without root here ({other:?})");
            std::fs::remove_dir_all(&d).unwrap();
            return;
        }
    };
    let stdout = String::from_utf8(out.stdout).unwrap();
    let err = std::fs::read_to_string(&err_file).unwrap();
    let mut lines = stdout.lines();
    assert_eq!(lines.next(), Some("exit 2"), "{stdout}\n{err}");
    assert!(
        err.contains("No space left on device") && err.contains("cannot write"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "one message: {err}");
    assert!(!err.contains("panicked"), "{err}");
    // The disk holds exactly what it held before: last run's beauty image, no AOV, no
    // temporary file.
    let rest: Vec<&str> = lines.collect();
    assert_eq!(rest, ["shot.png", "last run"], "{stdout}\n{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn fuzzer_finding_negative_colors_with_dual_scattering_are_finite() {
    // scripts/fuzz params found AFC parameter files with negative colors and intensities
    // (accepted: beyond-physical values are pinned) whose dual scattering gave inf and NaN
    // behind many hairs (ā_f above 1 raised to the hair count).
    let d = scratch("negative");
    let dirs = d.join("d.csv");
    std::fs::write(
        &dirs,
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,hairs_in_front\n0.1,0.99,0.1,-0.2,0.97,0.1,1e5\n\
         0.1,0.99,0.1,-0.2,0.97,0.1,3\n0,1,0,0,-1,0,1e6\n0.6,0,0.8,-0.6,0,-0.8,20\n",
    )
    .unwrap();
    for i in 1..=3 {
        let p = root().join(format!(
            "crates/tress-fuzz/regressions/params/negative-colors-dual-{i}.json"
        ));
        let out = tress_ok(&[
            "eval",
            "--afc",
            s(&p),
            "--input",
            s(&dirs),
            "--multiple",
            "--lobes",
        ]);
        assert_eq!(out.lines().count(), 5, "{out}");
        assert!(all_finite(&out), "case {i}: {out}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}
