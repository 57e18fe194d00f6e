//! `tress check` and `tress eval --graph` through the binary: the example graphs, the bad-file
//! corpus, and the bit-for-bit equality of a constant graph with its `--afc` parameter file.

mod common;
use common::*;

#[test]
fn every_example_graph_checks_with_a_summary() {
    let mut n = 0;
    for entry in std::fs::read_dir(root().join("graphs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let out = tress_ok(&["check", path.to_str().unwrap()]);
            assert!(out.contains("ok"), "{}: {out}", path.display());
            n += 1;
        }
    }
    assert!(n >= 9, "expected at least 9 example graphs, found {n}");
}

#[test]
fn every_bad_graph_fails_with_its_located_message() {
    let dir = root().join("tests/bad_graphs");
    let expected = std::fs::read_to_string(dir.join("expected.txt")).unwrap();
    let mut n = 0;
    for line in expected.lines().filter(|l| !l.trim().is_empty()) {
        let (file, fragment) = line.split_once('\t').expect("NAME<TAB>fragment");
        let path = dir.join(file);
        let err = tress_err(&["check", path.to_str().unwrap()]);
        assert!(
            err.contains(fragment),
            "{file}: expected {fragment:?} in {err}"
        );
        assert!(
            err.contains(file),
            "{file}: the message must name the file: {err}"
        );
        n += 1;
    }
    assert!(n >= 20, "the corpus needs at least 20 files, has {n}");
}

#[test]
fn missing_graph_file_is_named() {
    let err = tress_err(&["check", "no/such/graph.json"]);
    assert!(err.contains("no/such/graph.json"), "{err}");
}

fn eval(model: &str, file: &str, dirs: &str, extra: &[&str]) -> String {
    let mut flags = vec!["--lobes"];
    flags.extend_from_slice(extra);
    eval_text(model, &data(file), &data(dirs), &flags)
}

#[test]
fn constant_graph_equals_afc_file_bit_for_bit() {
    let a = eval("--afc", "afc/blonde.json", "afc/dirs.csv", &[]);
    let g = eval("--graph", "blonde_graph.json", "afc/dirs.csv", &[]);
    assert_eq!(a, g);
    let a = eval(
        "--afc",
        "dual/auburn.json",
        "dual/dirs.csv",
        &["--multiple"],
    );
    let g = eval(
        "--graph",
        "auburn_graph.json",
        "dual/dirs.csv",
        &["--multiple"],
    );
    assert_eq!(a, g);
}

#[test]
fn varying_graph_reads_the_shading_context() {
    // root_to_tip varies along the strand: t = 0 and t = 1 must give different colors.
    let dirs = temp_file(
        "ctx.csv",
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,strand,t,root_u,root_v\n\
         0.1,0.9,0.3,-0.1,-0.9,0.2,3,0,0.5,0.5\n\
         0.1,0.9,0.3,-0.1,-0.9,0.2,3,1,0.5,0.5\n",
    );
    let g = root().join("graphs/root_to_tip.json");
    let out = tress_ok(&[
        "eval",
        "--graph",
        g.to_str().unwrap(),
        "--input",
        dirs.to_str().unwrap(),
    ]);
    let rows = parse_csv(&out);
    assert_eq!(rows.len(), 2);
    assert_ne!(rows[0]["p_r"], rows[1]["p_r"], "{out}");
}
