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
