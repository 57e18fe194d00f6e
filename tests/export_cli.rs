//! `tress export` from the command line: every shipped graph in every format, written or
//! refused with one message naming the node; bad input is exit 2 with the place named and
//! nothing written (an existing output file is left as it was).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tress(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tress"))
        .args(args)
        .output()
        .unwrap()
}

/// A fresh directory under the OS temp dir for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-export-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn shipped_graphs() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("graphs");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_graph_exports_in_every_format_or_is_refused_naming_the_node() {
    let dir = scratch("shipped");
    let mut refusals = Vec::new();
    for g in shipped_graphs() {
        let text = std::fs::read_to_string(&g).unwrap();
        let stem = g.file_stem().unwrap().to_string_lossy().to_string();
        for format in ["wgsl", "glsl", "mtlx"] {
            let out = dir.join(format!("{stem}.{format}"));
            let o = tress(&[
                "export",
                g.to_str().unwrap(),
                "--format",
                format,
                "-o",
                out.to_str().unwrap(),
            ]);
            if o.status.success() {
                let written = std::fs::read_to_string(&out).unwrap();
                match format {
                    "wgsl" | "glsl" => assert!(
                        written.contains("tress_single(") && written.contains("tress_multiple("),
                        "{stem}.{format}"
                    ),
                    _ => assert!(
                        written.starts_with("<?xml") && written.contains("<materialx"),
                        "{stem}.mtlx"
                    ),
                }
                // MaterialX of an AFC graph carries its GLSL implementation beside it, under
                // the name the document refers to.
                if format == "mtlx" && written.contains("ND_tress_afc_hair") {
                    let companion = dir.join(format!("{stem}.tress_afc_hair.glsl"));
                    assert!(
                        written.contains(&format!("file=\"{stem}.tress_afc_hair.glsl\"")),
                        "{stem}.mtlx"
                    );
                    let glsl = std::fs::read_to_string(&companion).unwrap();
                    assert!(glsl.contains("mx_tress_afc_hair"), "{stem}: companion");
                }
            } else {
                assert_eq!(o.status.code(), Some(2), "{stem}.{format}: {}", stderr(&o));
                let e = stderr(&o);
                assert!(
                    e.contains("node '"),
                    "{stem}.{format}: refusal names no node: {e}"
                );
                assert_eq!(e.trim_end().lines().count(), 1, "{stem}.{format}: {e}");
                assert!(!out.exists(), "{stem}.{format} written despite the refusal");
                refusals.push(format!("{stem}.{format}"));
            }
        }
        // The groom's own color is no argument of the exported functions: every format but
        // MaterialX (which reads displayColor) refuses it.
        if text.contains("\"strand_color\"") {
            assert!(refusals.contains(&format!("{stem}.wgsl")), "{stem}");
            assert!(refusals.contains(&format!("{stem}.glsl")), "{stem}");
        } else {
            assert!(!refusals.contains(&format!("{stem}.wgsl")), "{stem}");
            assert!(!refusals.contains(&format!("{stem}.glsl")), "{stem}");
        }
    }
    // Only finished files: no temporary left behind by the atomic writes.
    for f in files_in(&dir) {
        assert!(
            f.ends_with(".wgsl") || f.ends_with(".glsl") || f.ends_with(".mtlx"),
            "stray file {f}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs a failing export onto `out`, which holds "previous" beforehand, and returns stderr
/// after checking exit 2, one line, and `out` untouched with nothing else written.
fn refused(dir: &Path, graph: &Path, format: &str) -> String {
    let out = dir.join("out.file");
    std::fs::write(&out, "previous").unwrap();
    let before = files_in(dir);
    let o = tress(&[
        "export",
        graph.to_str().unwrap(),
        "--format",
        format,
        "-o",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous", "{e}");
    assert_eq!(files_in(dir), before, "{e}");
    e
}

#[test]
fn bad_input_is_exit_2_naming_the_place_with_nothing_written() {
    let dir = scratch("bad");
    let blonde = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("graphs/blonde.json");
    let e = refused(&dir, &blonde, "hlsl");
    assert!(e.contains("unknown export format 'hlsl'"), "{e}");

    let missing = dir.join("missing.json");
    let e = refused(&dir, &missing, "wgsl");
    assert!(e.contains("missing.json"), "{e}");

    // A JSON syntax error: the file and its line are named.
    let broken = dir.join("broken.json");
    std::fs::write(
        &broken,
        "{\"format\": \"tress-material\", \"version\": 1,\n  \"nodes\": [\n    {\"id\": \"a\",, }\n]}\n",
    )
    .unwrap();
    let e = refused(&dir, &broken, "glsl");
    assert!(e.contains("broken.json:3:"), "{e}");

    // An unknown node type: its id is named.
    let unknown = dir.join("unknown.json");
    std::fs::write(
        &unknown,
        r#"{"format": "tress-material", "version": 1, "name": "x", "nodes": [
  {"id": "weird", "type": "no_such_node", "inputs": {}},
  {"id": "out", "type": "hair_material", "inputs": {}}]}"#,
    )
    .unwrap();
    let e = refused(&dir, &unknown, "mtlx");
    assert!(
        e.contains("unknown.json:2:") && e.contains("node 'weird'"),
        "{e}"
    );

    // A node the format cannot express: refused naming it.
    let groom = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("graphs/groom_color.json");
    let e = refused(&dir, &groom, "wgsl");
    assert!(e.contains("(strand_color)") && e.contains("node '"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_export_replaces_an_existing_file_whole() {
    let dir = scratch("replace");
    let out = dir.join("blonde.wgsl");
    std::fs::write(&out, "x".repeat(1 << 20)).unwrap();
    let blonde = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("graphs/blonde.json");
    let o = tress(&[
        "export",
        blonde.to_str().unwrap(),
        "--format",
        "wgsl",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(!written.contains("xxxx") && written.contains("fn tress_multiple("));
    assert_eq!(files_in(&dir), vec!["blonde.wgsl".to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
}
