//! `tress render`, `plot`, `hair` and `bench` through the binary: outputs of the asked size,
//! AOV files, atomic writes, and bad input refused with exit code 2 and no output file.

mod common;
use common::*;
use std::path::PathBuf;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-cmd-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width(), img.height())
}

#[test]
fn render_writes_png_and_aovs_of_the_asked_size() {
    let d = out_dir("render");
    let out = d.join("shot.png");
    tress_ok(&[
        "render",
        "graphs/blonde.json",
        "--hair",
        "ball",
        "--strands",
        "400",
        "--size",
        "48x32",
        "--samples",
        "1",
        "--aovs",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&out), (48, 32));
    for aov in [
        "r", "tt", "trt", "glint", "back", "forward", "alpha", "depth",
    ] {
        assert_eq!(
            png_size(&d.join(format!("shot.{aov}.png"))),
            (48, 32),
            "{aov}"
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn render_turntable_writes_numbered_frames_and_exr() {
    let d = out_dir("turntable");
    let out = d.join("spin.exr");
    tress_ok(&[
        "render",
        "graphs/black.json",
        "--hair",
        "ball",
        "--strands",
        "200",
        "--size",
        "16x16",
        "--samples",
        "1",
        "--turntable",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    // A sequence whose name has no `#` gets `.FFFF` before the extension, from 1001.
    for f in ["spin.1001.exr", "spin.1002.exr"] {
        let bytes = std::fs::read(d.join(f)).unwrap();
        assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "{f} is not OpenEXR");
    }
}

#[test]
fn render_refuses_bad_input_without_writing() {
    let d = out_dir("bad-render");
    let out = d.join("never.png");
    let o = out.to_str().unwrap();
    let err = tress_err(&["render", "no/such.json", "-o", o]);
    assert!(err.contains("no/such.json"), "{err}");
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "--lights",
        "disco",
        "--size",
        "8x8",
        "-o",
        o,
    ]);
    assert!(err.contains("disco"), "{err}");
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "-o",
        d.join("x.jpg").to_str().unwrap(),
    ]);
    assert!(err.contains(".png or .exr"), "{err}");
    let bad = root().join("tests/bad_graphs/cycle.json");
    let err = tress_err(&["render", bad.to_str().unwrap(), "-o", o]);
    assert!(err.contains("cycle"), "{err}");
    let hair = temp_file("lying.hair", "HAIR this is not a hair file");
    let err = tress_err(&[
        "render",
        "graphs/blonde.json",
        "--hair",
        hair.to_str().unwrap(),
        "-o",
        o,
    ]);
    assert!(err.contains("lying.hair"), "{err}");
    assert!(!out.exists());
}

#[test]
fn hair_generate_then_info_round_trip() {
    let d = out_dir("hair");
    let f = d.join("ball.hair");
    let out = tress_ok(&[
        "hair",
        "generate",
        "--shape",
        "ball",
        "--style",
        "curly",
        "--strands",
        "300",
        "--points",
        "12",
        "-o",
        f.to_str().unwrap(),
    ]);
    assert!(out.contains("300 strands"), "{out}");
    let info = tress_ok(&["hair", "info", f.to_str().unwrap()]);
    assert!(info.contains("300"), "{info}");
    assert!(info.contains("3600"), "{info}");
    // The file renders too.
    let png = d.join("ball.png");
    tress_ok(&[
        "render",
        "graphs/red.json",
        "--hair",
        f.to_str().unwrap(),
        "--size",
        "16x16",
        "--samples",
        "1",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&png), (16, 16));
}

#[test]
fn hair_info_refuses_a_truncated_file() {
    let d = out_dir("hair-trunc");
    let f = d.join("full.hair");
    tress_ok(&[
        "hair",
        "generate",
        "--strands",
        "50",
        "--points",
        "8",
        "-o",
        f.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&f).unwrap();
    let cut = d.join("cut.hair");
    std::fs::write(&cut, &bytes[..bytes.len() - 7]).unwrap();
    let err = tress_err(&["hair", "info", cut.to_str().unwrap()]);
    assert!(err.contains("cut.hair"), "{err}");
    let err = tress_err(&["hair", "info", d.join("none.hair").to_str().unwrap()]);
    assert!(err.contains("none.hair"), "{err}");
}

#[test]
fn plot_writes_every_kind_at_the_asked_size() {
    let d = out_dir("plot");
    for kind in ["azimuthal", "longitudinal", "heatmap", "dual"] {
        let out = d.join(format!("{kind}.png"));
        tress_ok(&[
            "plot",
            "graphs/blonde.json",
            "--kind",
            kind,
            "--theta-i",
            "20",
            "--size",
            "300x200",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(png_size(&out), (300, 200), "{kind}");
    }
    let out = d.join("compare.png");
    tress_ok(&[
        "plot",
        "graphs/brunette.json",
        "--kind",
        "azimuthal",
        "--compare",
        "graphs/physical_brown.json",
        "--size",
        "256x256",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&out), (256, 256));
}

#[test]
fn plot_refuses_bad_arguments() {
    let d = out_dir("plot-bad");
    let out = d.join("p.png");
    let o = out.to_str().unwrap();
    let err = tress_err(&[
        "plot",
        "graphs/blonde.json",
        "--kind",
        "azimuthal",
        "--theta-i",
        "120",
        "-o",
        o,
    ]);
    assert!(err.contains("theta-i"), "{err}");
    let bad = root().join("tests/bad_graphs/unknown_node_type.json");
    let err = tress_err(&[
        "plot",
        bad.to_str().unwrap(),
        "--kind",
        "azimuthal",
        "-o",
        o,
    ]);
    assert!(err.contains("r_lobe"), "{err}");
    assert!(!out.exists());
}
