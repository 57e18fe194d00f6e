//! The bad-file corpus: every file gives its expected, located message (library level; the
//! CLI maps a non-empty diagnostics list to exit code 2).

mod common;
use common::root;
use tress_graph::{compile_file, Diagnostics};

fn expected() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(root().join("tests/bad_graphs/expected.txt"))
        .expect("tests/bad_graphs/expected.txt");
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (name, frag) = l.split_once('\t').expect("NAME<TAB>fragment");
            (name.to_string(), frag.to_string())
        })
        .collect()
}

fn diagnostics(name: &str) -> Diagnostics {
    match compile_file(&root().join("tests/bad_graphs").join(name)) {
        Ok(_) => panic!("{name} compiled but must not"),
        Err(d) => d,
    }
}

#[test]
fn every_bad_file_gives_its_fragment() {
    let cases = expected();
    assert!(cases.len() >= 20, "only {} bad files", cases.len());
    let mut listed: Vec<&str> = cases.iter().map(|(n, _)| n.as_str()).collect();
    listed.sort();
    let mut on_disk: Vec<String> = std::fs::read_dir(root().join("tests/bad_graphs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    on_disk.sort();
    assert_eq!(
        listed, on_disk,
        "expected.txt and the corpus must list the same files"
    );
    let mut failures = Vec::new();
    for (name, frag) in &cases {
        let d = diagnostics(name);
        let text = d.to_string();
        if !text.contains(frag.as_str()) {
            failures.push(format!("{name}: expected «{frag}», got:\n{text}"));
        }
        assert!(
            text.contains(name.as_str()),
            "every message names the file: {text}"
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn errors_are_located_by_line_node_and_input() {
    let d = diagnostics("unknown_input.json");
    assert_eq!(d.len(), 1, "{d}");
    let e = &d.0[0];
    assert_eq!(e.node.as_deref(), Some("r"));
    assert_eq!(e.input.as_deref(), Some("widht"));
    assert_eq!(e.line, Some(6), "{d}");
    assert!(d.to_string().contains("unknown_input.json:6:"), "{d}");

    let d = diagnostics("malformed_json.json");
    assert_eq!(
        (d.0[0].line, d.0[0].column),
        (Some(6), Some(57)),
        "the brace after the trailing comma: {d}"
    );

    let d = diagnostics("negative_width.json");
    assert_eq!(d.0[0].node.as_deref(), Some("r"));
    assert_eq!(d.0[0].input.as_deref(), Some("width"));
}

#[test]
fn every_error_is_reported_at_once() {
    let d = diagnostics("many_errors.json");
    let text = d.to_string();
    for frag in [
        "a width cannot be negative",
        "unknown input 'colr' of a r_lobe node; did you mean 'color'?",
        "unknown node type 'tt_lob'; did you mean 'tt_lobe'?",
        "link to a missing node 'missing'",
    ] {
        assert!(text.contains(frag), "missing «{frag}» in:\n{text}");
    }
    assert_eq!(d.len(), 4, "{text}");
    assert_eq!(text.lines().count(), 4, "one line per error");
}

#[test]
fn cycles_print_their_path_once() {
    let d = diagnostics("cycle.json");
    let cycles: Vec<_> =
        d.0.iter()
            .filter(|e| e.message.starts_with("cycle"))
            .collect();
    assert_eq!(cycles.len(), 1, "{d}");
    assert!(cycles[0].message.contains("m1 -> m2 -> m1"), "{d}");
}
