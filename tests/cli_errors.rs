//! Bad input to `tress eval` gets one located message on stderr, exit code 2, nothing on stdout.

mod common;
use common::*;

fn eval_afc(params: &str, dirs: &str, tag: &str) -> String {
    let p = temp_file(&format!("{tag}.json"), params);
    let d = temp_file(&format!("{tag}.csv"), dirs);
    tress_err(&[
        "eval",
        "--afc",
        p.to_str().unwrap(),
        "--input",
        d.to_str().unwrap(),
    ])
}

const DIRS: &str = "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0.1,0.9,0.1,-0.2,0.8,0.3\n";

#[test]
fn missing_files_are_named() {
    let err = tress_err(&["eval", "--afc", "no/such.json", "--input", "no/such.csv"]);
    assert!(err.contains("no/such.csv"), "{err}");
    let d = temp_file("ok-dirs.csv", DIRS);
    let err = tress_err(&[
        "eval",
        "--afc",
        "no/such.json",
        "--input",
        d.to_str().unwrap(),
    ]);
    assert!(
        err.contains("no/such.json") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn malformed_json_says_line_and_column() {
    let err = eval_afc("{\n  \"r\": {\"width\": 3,}\n}", DIRS, "malformed");
    assert!(err.contains("malformed.json:2:"), "{err}");
}

#[test]
fn unknown_field_is_named_with_a_suggestion() {
    let err = eval_afc("{\"tt\": {\"azimutal_width\": 3}}", DIRS, "unknown");
    assert!(err.contains("azimutal_width"), "{err}");
    assert!(err.contains("did you mean `azimuthal_width`"), "{err}");
    let err = eval_afc("{\"glint\": {}}", DIRS, "unknown-top");
    assert!(err.contains("did you mean `glints`"), "{err}");
}

#[test]
fn negative_width_is_rejected_with_its_field() {
    let err = eval_afc("{\"trt\": {\"width\": -2}}", DIRS, "negwidth");
    assert!(err.contains("trt.width"), "{err}");
}

#[test]
fn overflowing_number_is_rejected() {
    // JSON has no NaN; 1e999 is how a non-finite value reaches a parameter file.
    let err = eval_afc("{\"r\": {\"intensity\": 1e999}}", DIRS, "inf");
    assert!(err.contains("inf.json:1:"), "{err}");
}

#[test]
fn bad_csv_cells_are_located() {
    let err = eval_afc(
        "{}",
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0,1,0\n0,1,NaN,0,1,0\n",
        "nancsv",
    );
    assert!(err.contains("nancsv.csv:3:5"), "{err}");
    let err = eval_afc(
        "{}",
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0,0,abc,0\n",
        "textcsv",
    );
    assert!(
        err.contains("textcsv.csv:2:") && err.contains("wi_y"),
        "{err}"
    );
    let err = eval_afc("{}", "wo_x,wo_y,wo_z,wi_x,wi_y\n", "nocol");
    assert!(err.contains("wi_z"), "{err}");
    let err = eval_afc("{}", "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n0,1,0\n", "short");
    assert!(err.contains("short.csv:2:"), "{err}");
}

#[test]
fn physical_params_need_exactly_one_color_source() {
    let d = temp_file("phys-dirs.csv", DIRS);
    let p = temp_file(
        "two-sources.json",
        "{\"sigma_a\": [1,1,1], \"color\": [0.5,0.4,0.3]}",
    );
    let err = tress_err(&[
        "eval",
        "--physical",
        p.to_str().unwrap(),
        "--input",
        d.to_str().unwrap(),
    ]);
    assert!(err.contains("two-sources.json"), "{err}");
    let p = temp_file("beta.json", "{\"sigma_a\": [1,1,1], \"beta_mm\": 0.3}");
    let err = tress_err(&[
        "eval",
        "--physical",
        p.to_str().unwrap(),
        "--input",
        d.to_str().unwrap(),
    ]);
    assert!(err.contains("did you mean `beta_m`"), "{err}");
}

#[test]
fn beyond_physical_values_are_accepted() {
    let p = temp_file(
        "super.json",
        "{\"r\": {\"color\": [4, 0, 9], \"intensity\": 30}, \"tt\": {\"intensity\": -1}}",
    );
    let d = temp_file("super.csv", DIRS);
    let out = tress_ok(&[
        "eval",
        "--afc",
        p.to_str().unwrap(),
        "--input",
        d.to_str().unwrap(),
    ]);
    assert_eq!(out.lines().count(), 2);
}
