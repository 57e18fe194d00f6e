//! `tress fit`: the physical fit's bounds and bytes, the image fit's gain, bad inputs.

mod common;
use common::{root, temp_file, tress_err, tress_ok};

fn out_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tress-fit-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn number_after(text: &str, label: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("{text}"));
    line.split_whitespace().last().unwrap().parse().unwrap()
}

#[test]
fn physical_fit_halves_the_best_shipped_error_and_is_deterministic() {
    let phys = root().join("graphs/physical_brown.json");
    let a = out_path("brown_a.json");
    let b = out_path("brown_b.json");
    let report = tress_ok(&[
        "fit",
        "--physical",
        phys.to_str().unwrap(),
        "-o",
        a.to_str().unwrap(),
    ]);
    tress_ok(&[
        "fit",
        "--physical",
        phys.to_str().unwrap(),
        "-o",
        b.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same input, same bytes"
    );
    let total = number_after(&report, "total");
    // The best shipped hand-made graph (brunette) measures 1.00 against this material.
    assert!(total < 0.5, "{report}");
    for lobe in ["R ", "TT ", "TRT + glints"] {
        assert!(number_after(&report, lobe).is_finite(), "{report}");
    }
    // The written graph is a complete AFC graph that checks and renders.
    tress_ok(&["check", a.to_str().unwrap()]);
    let png = out_path("overlay.png");
    tress_ok(&[
        "plot",
        a.to_str().unwrap(),
        "--compare",
        phys.to_str().unwrap(),
        "--kind",
        "azimuthal",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
}

#[test]
fn bad_inputs_are_located_errors_and_write_nothing() {
    let out = out_path("never.json");
    let blonde = root().join("graphs/blonde.json");
    let err = tress_err(&[
        "fit",
        "--physical",
        blonde.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("blonde.json") && err.contains("node 'out'") && err.contains("physical_hair"),
        "{err}"
    );
    let err = tress_err(&[
        "fit",
        "--physical",
        "no/such.json",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("no/such.json"), "{err}");
    let varying = temp_file(
        "varying_physical.json",
        r#"{"format":"tress-material","version":1,"name":"v","nodes":[
            {"id":"g","type":"strand_gradient","inputs":{}},
            {"id":"fiber","type":"physical_hair","inputs":{"color":{"from":"g"}}}]}"#,
    );
    let err = tress_err(&[
        "fit",
        "--physical",
        varying.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("node 'fiber'") && err.contains("vary"),
        "{err}"
    );
    let phys = root().join("graphs/physical_brown.json");
    let err = tress_err(&["fit", "--physical", phys.to_str().unwrap(), "-o", "fit.txt"]);
    assert!(err.contains(".json"), "{err}");
    // Image fit: a size mismatch, a non-finite pixel, an unreadable file, an unknown parameter.
    let target = out_path("target.exr");
    tress_ok(&[
        "render",
        blonde.to_str().unwrap(),
        "--hair",
        "ball",
        "--strands",
        "300",
        "--size",
        "32x32",
        "--samples",
        "1",
        "-q",
        "-o",
        target.to_str().unwrap(),
    ]);
    let fit = |extra: &[&str]| {
        let mut args = vec![
            "fit",
            "--target",
            target.to_str().unwrap(),
            "--graph",
            blonde.to_str().unwrap(),
            "--hair",
            "ball",
            "--strands",
            "300",
            "--samples",
            "1",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        tress_err(&args)
    };
    let err = fit(&["--size", "48x32"]);
    assert!(err.contains("32x32") && err.contains("48x32"), "{err}");
    let err = fit(&["--size", "32x32", "--params", "r.nope"]);
    assert!(err.contains("r.nope") && err.contains("no input"), "{err}");
    let err = fit(&["--size", "32x32", "--params", "zz.color"]);
    assert!(err.contains("no node 'zz'"), "{err}");
    let mut img = image::Rgb32FImage::new(32, 32);
    img.put_pixel(3, 5, image::Rgb([f32::NAN, 0.0, 0.0]));
    let nan = out_path("nan.exr");
    image::DynamicImage::ImageRgb32F(img).save(&nan).unwrap();
    let err = tress_err(&[
        "fit",
        "--target",
        nan.to_str().unwrap(),
        "--graph",
        blonde.to_str().unwrap(),
        "--size",
        "32x32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("(3, 5)") && err.contains("not finite"),
        "{err}"
    );
    let junk = temp_file("junk.png", "not a png");
    let err = tress_err(&[
        "fit",
        "--target",
        junk.to_str().unwrap(),
        "--graph",
        blonde.to_str().unwrap(),
        "--size",
        "32x32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("junk.png") && err.contains("cannot read"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written on failure");
}

#[test]
fn image_fit_recovers_an_unseen_look() {
    // A small version of the issue's target: an AFC graph the fit has not seen (red, with
    // blonde's glint seed so the glints can match), from blonde.
    let red = std::fs::read_to_string(root().join("graphs/red.json"))
        .unwrap()
        .replace("\"seed\": 4", "\"seed\": 1");
    let red = temp_file("red_seed1.json", &red);
    let target = out_path("red.exr");
    let view = [
        "--hair",
        "ball",
        "--strands",
        "600",
        "--size",
        "48x48",
        "--samples",
        "1",
    ];
    let mut args = vec![
        "render",
        red.to_str().unwrap(),
        "-q",
        "-o",
        target.to_str().unwrap(),
    ];
    args.extend_from_slice(&view);
    tress_ok(&args);
    let out = out_path("fit_red.json");
    let blonde = root().join("graphs/blonde.json");
    let mut args = vec![
        "fit",
        "--target",
        target.to_str().unwrap(),
        "--graph",
        blonde.to_str().unwrap(),
        "--params",
        "r.color,tt.color,trt.color,tt.intensity",
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(&view);
    let report = tress_ok(&args);
    let line = report.lines().find(|l| l.starts_with("RMSE")).unwrap();
    let ratio: f64 = line
        .split('(')
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(ratio < 0.5, "{report}");
    tress_ok(&["check", out.to_str().unwrap()]);
}

/// One error line, naming `place`; the pre-existing output left as it was.
fn one_located_error(args: &[&str], place: &str, out: &std::path::Path) {
    let err = tress_err(args);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one error line for {args:?}: {err}");
    assert!(
        err.contains(place),
        "{args:?}: `{err}` does not name {place}"
    );
    assert_eq!(
        std::fs::read_to_string(out).unwrap(),
        "keep",
        "{args:?} touched the output"
    );
}

#[test]
fn every_bad_input_is_one_located_error_and_keeps_an_existing_output() {
    let out = out_path("existing.json");
    std::fs::write(&out, "keep").unwrap();
    let o = out.to_str().unwrap();
    let blonde = root().join("graphs/blonde.json");
    let b = blonde.to_str().unwrap();
    // Physical fit: an AFC graph, a missing file, a varying fiber, malformed JSON.
    one_located_error(&["fit", "--physical", b, "-o", o], "blonde.json", &out);
    one_located_error(
        &["fit", "--physical", "no/such.json", "-o", o],
        "no/such.json",
        &out,
    );
    one_located_error(
        &["fit", "--physical", b, "--multiple", "-o", o],
        "blonde.json",
        &out,
    );
    let varying = temp_file(
        "varying_physical_2.json",
        r#"{"format":"tress-material","version":1,"name":"v","nodes":[
            {"id":"g","type":"strand_gradient","inputs":{}},
            {"id":"fiber","type":"physical_hair","inputs":{"sigma_a":{"from":"g"}}}]}"#,
    );
    one_located_error(
        &["fit", "--physical", varying.to_str().unwrap(), "-o", o],
        "node 'fiber'",
        &out,
    );
    let malformed = temp_file(
        "malformed_physical.json",
        "{\"format\": \"tress-material\",\n  oops}",
    );
    one_located_error(
        &["fit", "--physical", malformed.to_str().unwrap(), "-o", o],
        "malformed_physical.json:2:",
        &out,
    );
    // Image fit: a missing target, a missing start graph, an infinite pixel, a PNG of
    // another size.
    let fit = |target: &str, graph: &str, size: &str, place: &str| {
        one_located_error(
            &[
                "fit",
                "--target",
                target,
                "--graph",
                graph,
                "--hair",
                "ball",
                "--strands",
                "200",
                "--samples",
                "1",
                "--size",
                size,
                "-o",
                o,
            ],
            place,
            &out,
        )
    };
    fit("no/such.exr", b, "16x16", "no/such.exr");
    let mut img = image::Rgb32FImage::new(16, 16);
    img.put_pixel(7, 2, image::Rgb([0.0, f32::INFINITY, 0.0]));
    let inf = out_path("inf.exr");
    image::DynamicImage::ImageRgb32F(img).save(&inf).unwrap();
    let inf = inf.to_str().unwrap();
    fit(inf, "no/such_graph.json", "16x16", "no/such_graph.json");
    fit(inf, b, "16x16", "(7, 2)");
    let png = out_path("small.png");
    image::RgbImage::new(20, 10).save(&png).unwrap();
    fit(png.to_str().unwrap(), b, "16x16", "20x10");
}
