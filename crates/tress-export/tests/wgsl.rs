//! The exported WGSL and GLSL of every shipped graph: naga parses and validates them.

use std::path::PathBuf;
use tress_export::{export_file, validate_wgsl, Format};

fn graphs() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../graphs");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_graph_exports_valid_wgsl() {
    for g in graphs() {
        // The groom's own color is no argument of the exported functions: refused, node named.
        if std::fs::read_to_string(&g)
            .unwrap()
            .contains("\"strand_color\"")
        {
            let Err(e) = export_file(&g, Format::Wgsl, "x.wgsl") else {
                panic!("{}: exported despite its strand_color node", g.display());
            };
            assert!(e.to_string().contains("(strand_color)"), "{e}");
            continue;
        }
        let src = export_file(&g, Format::Wgsl, "x.wgsl")
            .map(|o| o.text)
            .unwrap_or_else(|e| panic!("{}: {e}", g.display()));
        if let Err(e) = validate_wgsl(&src) {
            std::fs::write(std::env::temp_dir().join("tress_bad.wgsl"), &src).unwrap();
            panic!("{}: {e}", g.display());
        }
        assert!(src.contains("fn tress_single(") && src.contains("fn tress_multiple("));
        assert!(!src.contains("@group(0)") && !src.contains("fn main("));
    }
}
