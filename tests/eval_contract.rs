//! The pinned `tress eval` contract against the shared reference numbers, through the binary:
//! the physical model vs pbrt-v3, the AFC function vs the seed's equations, dual scattering vs an
//! independent implementation of model.md §4.

mod common;
use common::*;
use std::collections::BTreeMap;

const P: [&str; 3] = ["p_r", "p_g", "p_b"];

fn physical_set_vs_pbrt(file: &str) -> Vec<(String, f64)> {
    let rows = read_csv(&data(file));
    let mut sets: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for r in rows {
        sets.entry(r["set"].clone()).or_default().push(r);
    }
    let mut report = Vec::new();
    for (set, rs) in sets {
        let r0 = &rs[0];
        let params = format!(
            "{{\"sigma_a\": [{}, {}, {}], \"eta\": {}, \"beta_m\": {}, \"beta_n\": {}, \"alpha\": {}}}",
            r0["sigma_a_r"], r0["sigma_a_g"], r0["sigma_a_b"], r0["eta"], r0["beta_m"], r0["beta_n"], r0["alpha_deg"]
        );
        let cols = ["wo_x", "wo_y", "wo_z", "wi_x", "wi_y", "wi_z", "h"];
        let mut dirs = cols.join(",") + "\n";
        for r in &rs {
            dirs += &cols.map(|c| r[c].as_str()).join(",");
            dirs.push('\n');
        }
        let tag = format!("{}-set{set}", file.trim_end_matches(".csv"));
        let pj = temp_file(&format!("{tag}.json"), &params);
        let dc = temp_file(&format!("{tag}.csv"), &dirs);
        let got = parse_csv(&eval_text("--physical", &pj, &dc, &[]));
        report.push((tag, worst_relative_error(&got, &rs, &P)));
    }
    report
}

#[test]
fn physical_matches_pbrt_cases_through_the_cli() {
    for file in ["pbrt_hair_cases.csv", "pbrt_hair_cases_cone.csv"] {
        for (tag, worst) in physical_set_vs_pbrt(file) {
            assert!(worst <= 1e-3, "{tag}: worst relative error {worst:.3e}");
        }
    }
}

#[test]
fn physical_lobes_add_up_to_p() {
    let out = eval_text(
        "--physical",
        &data("physical_brown.json"),
        &data("afc/dirs.csv"),
        &["--lobes"],
    );
    for row in parse_csv(&out) {
        for c in ["r", "g", "b"] {
            let p: f32 = row[&format!("p_{c}")].parse().unwrap();
            let sum: f32 = (0..4)
                .map(|k| row[&format!("p{k}_{c}")].parse::<f32>().unwrap())
                .sum();
            assert!(
                (p - sum).abs() <= 1e-6 * p.abs().max(1e-30) + 1e-30,
                "{p} vs {sum}"
            );
        }
    }
}

const AFC_COLS: [&str; 15] = [
    "p_r", "p_g", "p_b", "r_r", "r_g", "r_b", "tt_r", "tt_g", "tt_b", "trt_r", "trt_g", "trt_b",
    "glint_r", "glint_g", "glint_b",
];

#[test]
fn afc_matches_the_seed_equations() {
    let out = eval_text(
        "--afc",
        &data("afc/blonde.json"),
        &data("afc/dirs.csv"),
        &["--lobes"],
    );
    let got = parse_csv(&out);
    let expected = read_csv(&data("afc/blonde.expected.csv"));
    let worst = worst_relative_error(&got, &expected, &AFC_COLS);
    assert!(worst <= 1e-4, "worst relative error {worst:.3e}");
}

#[test]
fn dual_scattering_matches_the_reference_implementation() {
    let out = eval_text(
        "--afc",
        &data("dual/auburn.json"),
        &data("dual/dirs.csv"),
        &["--multiple", "--lobes"],
    );
    let got = parse_csv(&out);
    let expected = read_csv(&data("dual/auburn.expected.csv"));
    let mut cols = AFC_COLS.to_vec();
    cols.extend([
        "back_r",
        "back_g",
        "back_b",
        "forward_r",
        "forward_g",
        "forward_b",
    ]);
    let worst = worst_relative_error(&got, &expected, &cols);
    assert!(worst <= 3e-2, "worst relative error {worst:.3e}");
}

#[test]
fn output_has_nine_significant_digits_and_one_row_per_input() {
    let out = eval_text(
        "--afc",
        &data("afc/blonde.json"),
        &data("afc/dirs.csv"),
        &[],
    );
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("p_r,p_g,p_b"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 300);
    // 1.19791998 is the first reference value: 9 significant digits, like %.9g.
    assert!(rows[0].starts_with("1.19791"), "{}", rows[0]);
    for field in rows.iter().flat_map(|r| r.split(',')) {
        let digits = field
            .split(['e', 'E'])
            .next()
            .unwrap()
            .chars()
            .filter(char::is_ascii_digit)
            .collect::<String>();
        assert!(digits.trim_start_matches('0').len() <= 9, "{field}");
    }
}

#[test]
fn multiple_lobe_parts_add_up_to_p() {
    let out = eval_text(
        "--afc",
        &data("dual/auburn.json"),
        &data("dual/dirs.csv"),
        &["--multiple", "--lobes"],
    );
    for row in parse_csv(&out) {
        for c in ["r", "g", "b"] {
            let p: f64 = row[&format!("p_{c}")].parse().unwrap();
            let sum: f64 = ["r", "tt", "trt", "glint", "back", "forward"]
                .iter()
                .map(|l| row[&format!("{l}_{c}")].parse::<f64>().unwrap())
                .sum();
            assert!((p - sum).abs() <= 1e-6 * p.abs() + 1e-30, "{p} vs {sum}");
        }
    }
}

#[test]
fn physical_multiple_parts_add_up_and_vanish_without_hair_in_front() {
    let out = eval_text(
        "--physical",
        &data("physical_brown.json"),
        &data("dual/dirs.csv"),
        &["--multiple", "--lobes"],
    );
    let rows = parse_csv(&out);
    assert_eq!(rows.len(), read_csv(&data("dual/dirs.csv")).len());
    for row in &rows {
        for c in ["r", "g", "b"] {
            let v = |k: &str| row[&format!("{k}_{c}")].parse::<f64>().unwrap();
            let sum = v("p0") + v("p1") + v("p2") + v("p3") + v("back") + v("forward");
            assert!((v("p") - sum).abs() <= 1e-6 * v("p").abs() + 1e-30);
            assert!(v("p") >= 0.0 && v("p").is_finite());
        }
    }
    // No hair toward the light: no forward-scattered light arrives, single scattering is whole.
    let clear = temp_file(
        "clear.csv",
        "wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,hairs_in_front\n0.2,0.9,0.3,-0.1,-0.8,0.5,0\n0.1,0.5,0.8,0.3,0.9,0.1,0\n",
    );
    let with = parse_csv(&eval_text(
        "--physical",
        &data("physical_brown.json"),
        &clear,
        &["--multiple", "--lobes"],
    ));
    let without = parse_csv(&eval_text(
        "--physical",
        &data("physical_brown.json"),
        &clear,
        &["--lobes"],
    ));
    for (a, b) in with.iter().zip(&without) {
        for c in ["r", "g", "b"] {
            assert_eq!(a[&format!("forward_{c}")], "0", "{a:?}");
            for k in 0..4 {
                assert_eq!(
                    a[&format!("p{k}_{c}")],
                    b[&format!("p{k}_{c}")],
                    "δ = 1 keeps the lobes"
                );
            }
        }
    }
}
