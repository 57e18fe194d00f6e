//! `tress hair info|convert` and `tress render --hair` on every groom format: the same summary
//! fields for each, conversions, and one located error (exit 2) for bad files.

mod common;
use common::{data, tress_err, tress_ok};
use std::path::PathBuf;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-groom-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn field<'a>(info: &'a str, key: &str) -> &'a str {
    info.lines()
        .find_map(|l| l.strip_prefix(&format!("{key}:")))
        .unwrap_or_else(|| panic!("no {key}: in\n{info}"))
        .trim()
}

#[test]
fn info_prints_the_same_fields_for_every_format() {
    let d = out_dir("info");
    let usda = data("usd/linear_zup.usda");
    let hair = d.join("g.hair");
    let dat = d.join("g.data");
    let back = d.join("g.usda");
    let u = usda.to_str().unwrap();
    tress_ok(&["hair", "convert", u, hair.to_str().unwrap()]);
    tress_ok(&[
        "hair",
        "convert",
        hair.to_str().unwrap(),
        dat.to_str().unwrap(),
    ]);
    tress_ok(&[
        "hair",
        "convert",
        dat.to_str().unwrap(),
        back.to_str().unwrap(),
    ]);
    let mut bounds = Vec::new();
    for f in [
        usda.clone(),
        data("usd/linear_zup.usdz"),
        hair,
        dat,
        back,
        data("usd/cubic_yup.usdc"),
    ] {
        let info = tress_ok(&["hair", "info", f.to_str().unwrap()]);
        for key in [
            "format", "hairs", "points", "bounds", "arrays", "up axis", "units",
        ] {
            field(&info, key);
        }
        if !f.ends_with("cubic_yup.usdc") {
            assert_eq!(field(&info, "hairs"), "5", "{info}");
            assert_eq!(field(&info, "points"), "25", "{info}");
            bounds.push(field(&info, "bounds").to_string());
        } else {
            assert_eq!(field(&info, "hairs"), "6", "{info}");
            // 2 bezier curves of 2 segments, 2 bsplines of 3, 2 pinned catmullRoms of 4: 8 points
            // per segment plus the end.
            assert_eq!(
                field(&info, "points"),
                (2 * 17 + 2 * 25 + 2 * 33).to_string()
            );
            assert_eq!(field(&info, "units"), "metersPerUnit 1");
        }
    }
    // The same y-up bounds whatever the format the strands went through.
    assert!(bounds.windows(2).all(|w| w[0] == w[1]), "{bounds:?}");
    let info = tress_ok(&["hair", "info", u]);
    assert!(field(&info, "up axis").starts_with('Z'));
    assert_eq!(field(&info, "units"), "metersPerUnit 0.01");
}

#[test]
fn a_usd_groom_renders_and_prim_selects() {
    let d = out_dir("render");
    let png = d.join("usd.png");
    tress_ok(&[
        "render",
        "graphs/red.json",
        "--hair",
        data("usd/cubic_yup.usdc").to_str().unwrap(),
        "--size",
        "32x32",
        "--samples",
        "1",
        "-o",
        png.to_str().unwrap(),
    ]);
    let img = image::open(&png).unwrap().to_rgb8();
    assert!(
        img.pixels().any(|p| p.0 != img.get_pixel(0, 0).0),
        "hair is visible"
    );
    let info = tress_ok(&[
        "hair",
        "info",
        data("usd/cubic_yup.usdc").to_str().unwrap(),
        "--prim",
        "/hair/cat",
    ]);
    assert_eq!(field(&info, "hairs"), "2");
}

#[test]
fn bad_grooms_are_one_located_error_and_write_nothing() {
    let d = out_dir("bad");
    let lying = d.join("lying.data");
    let mut b = 1000i32.to_le_bytes().to_vec();
    b.extend_from_slice(&2i32.to_le_bytes());
    b.extend_from_slice(&[0u8; 24]);
    std::fs::write(&lying, &b).unwrap();
    let out = d.join("out.usda");
    let err = tress_err(&[
        "hair",
        "convert",
        lying.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("lying.data") && err.contains("byte 0"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!out.exists(), "nothing written on an error");
    let err = tress_err(&[
        "hair",
        "convert",
        data("usd/linear_zup.usda").to_str().unwrap(),
        d.join("x.usdc").to_str().unwrap(),
    ]);
    assert!(err.contains("x.usdc"), "{err}");
    let bad = d.join("bad.usda");
    std::fs::write(
        &bad,
        "#usda 1.0\ndef BasisCurves \"c\"\n{\n uniform token type = \"linear\"\n int[] curveVertexCounts = [9]\n point3f[] points = [(0,0,0), (1,0,0)]\n}\n",
    )
    .unwrap();
    let err = tress_err(&["hair", "info", bad.to_str().unwrap()]);
    assert!(err.contains("bad.usda") && err.contains("</c>"), "{err}");
    let err = tress_err(&[
        "render",
        "graphs/red.json",
        "--hair",
        bad.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
    ]);
    assert!(err.contains("curveVertexCounts"), "{err}");
    assert!(!d.join("x.png").exists());
    let err = tress_err(&["hair", "info", lying.to_str().unwrap(), "--prim", "/x"]);
    assert!(err.contains("--prim applies to USD"), "{err}");
}

/// A groom's own colors reach the graph: `strand_color` drives the lobe colors, so a red and a
/// blue strand (USD uniform displayColor) render red and blue with `graphs/groom_color.json`.
#[test]
fn groom_colors_drive_the_strand_color_node() {
    let d = out_dir("color");
    let f = d.join("two.usda");
    // Many strands per side so the color fills pixels.
    let mut counts = Vec::new();
    let mut all = Vec::new();
    let mut colors = Vec::new();
    for (side, x0) in [(0, -1.5f32), (1, 0.5)] {
        for j in 0..40 {
            let x = x0 + j as f32 * 0.025;
            counts.push("8".to_string());
            for k in 0..8 {
                all.push(format!(
                    "({x}, {}, {})",
                    4.0 - k as f32,
                    (j % 5) as f32 * 0.02
                ));
            }
            colors.push(if side == 0 {
                "(0.9, 0.05, 0.05)"
            } else {
                "(0.05, 0.05, 0.9)"
            });
        }
    }
    std::fs::write(
        &f,
        format!(
            "#usda 1.0\n(\n    upAxis = \"Y\"\n)\ndef BasisCurves \"hair\"\n{{\n    uniform token type = \"linear\"\n    int[] curveVertexCounts = [{}]\n    point3f[] points = [{}]\n    float[] widths = [0.02] (\n        interpolation = \"constant\"\n    )\n    color3f[] primvars:displayColor = [{}] (\n        interpolation = \"uniform\"\n    )\n}}\n",
            counts.join(", "),
            all.join(", "),
            colors.join(", ")
        ),
    )
    .unwrap();
    // Red over blue, per side: the groom's colors, against a graph that ignores them.
    let ratios = |graph: &str| {
        let png = d.join("c.png");
        tress_ok(&[
            "render",
            graph,
            "--hair",
            f.to_str().unwrap(),
            "--size",
            "64x64",
            "--samples",
            "2",
            "-o",
            png.to_str().unwrap(),
        ]);
        let img = image::open(&png).unwrap().to_rgb8();
        let (w, h) = img.dimensions();
        let bg = *img.get_pixel(0, 0);
        let mut sums = [[0f64; 3]; 2];
        for y in 0..h {
            for x in 0..w {
                let p = img.get_pixel(x, y);
                let side = usize::from(x >= w / 2);
                for c in 0..3 {
                    sums[side][c] += (f64::from(p[c]) - f64::from(bg[c])).max(0.0);
                }
            }
        }
        [sums[0][0] / sums[0][2], sums[1][0] / sums[1][2]]
    };
    let own = ratios("graphs/groom_color.json");
    assert!(own[0] / own[1] > 1.5, "left redder than right: {own:?}");
    let fixed = ratios("graphs/red.json");
    assert!(
        (fixed[0] / fixed[1] - 1.0).abs() < 0.05,
        "same look both sides: {fixed:?}"
    );
}
