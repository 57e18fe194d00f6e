//! The pipeline through the binary: numbered sequences and frame subsets (byte-identical to
//! the whole run), turntable modes, the single-part EXR layout (read by the `exr` crate and
//! by OpenEXR's own Python binding), bands and their merge (byte-identical to the whole
//! image), farm scripts and commands, and bad input refused with exit code 2 and no file.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-pipe-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small, quick render: the procedural head, few strands, 2 samples.
const SMALL: [&str; 7] = [
    "graphs/blonde.json",
    "--strands",
    "600",
    "--size",
    "40x36",
    "--samples",
    "2",
];

fn render(extra: &[&str], out: &Path) {
    let mut args = vec!["render"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", out.to_str().unwrap()]);
    tress_ok(&args);
}

fn files(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A channel of a one-part EXR, read by the `exr` crate.
fn channel(p: &Path, name: &str) -> Vec<f32> {
    let img = exr::prelude::read_all_flat_layers_from_file(p).unwrap();
    let c = img.layer_data[0]
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .unwrap_or_else(|| panic!("{}: no channel {name}", p.display()));
    c.sample_data.values_as_f32().collect()
}

#[test]
fn a_turntable_is_numbered_from_1001_and_a_subset_is_byte_identical() {
    let whole = out_dir("seq-whole");
    render(&["--turntable", "4"], &whole.join("spin.exr"));
    assert_eq!(
        files(&whole),
        [
            "spin.1001.exr",
            "spin.1002.exr",
            "spin.1003.exr",
            "spin.1004.exr"
        ]
    );
    let sub = out_dir("seq-sub");
    render(
        &["--turntable", "4", "--frames", "1002,1004-1004", "--quiet"],
        &sub.join("spin.####.exr"),
    );
    assert_eq!(files(&sub), ["spin.1002.exr", "spin.1004.exr"]);
    for f in ["spin.1002.exr", "spin.1004.exr"] {
        assert!(bytes(&sub.join(f)) == bytes(&whole.join(f)), "{f} differs");
    }
    // The frames of a turntable differ (the groom turns).
    assert_ne!(
        channel(&whole.join("spin.1001.exr"), "R"),
        channel(&whole.join("spin.1002.exr"), "R")
    );
    // Another start and a printf pattern.
    let other = out_dir("seq-other");
    render(
        &["--turntable", "3", "--first-frame", "7", "--frames", "8"],
        &other.join("s_%04d.exr"),
    );
    assert_eq!(files(&other), ["s_0008.exr"]);
    assert!(bytes(&other.join("s_0008.exr"))[..4] == [0x76, 0x2f, 0x31, 0x01]);
}

#[test]
fn the_lights_mode_turns_the_lights_around_a_fixed_camera() {
    let d = out_dir("modes");
    render(
        &["--turntable", "4", "--turntable-mode", "lights"],
        &d.join("lights.####.exr"),
    );
    render(&["--turntable", "4"], &d.join("object.####.exr"));
    let p = |n: &str| d.join(n);
    // The camera and groom stay: the coverage and depth of every frame are the same, the
    // light is not.
    assert_eq!(
        channel(&p("lights.1001.exr"), "A"),
        channel(&p("lights.1002.exr"), "A")
    );
    assert_eq!(
        channel(&p("lights.1001.exr"), "depth.Z"),
        channel(&p("lights.1003.exr"), "depth.Z")
    );
    assert_ne!(
        channel(&p("lights.1001.exr"), "R"),
        channel(&p("lights.1002.exr"), "R")
    );
    // In the object mode the camera orbits: the coverage changes.
    assert_ne!(
        channel(&p("object.1001.exr"), "A"),
        channel(&p("object.1002.exr"), "A")
    );
    // At the first frame nothing has turned yet in either mode.
    assert_eq!(
        channel(&p("lights.1001.exr"), "R"),
        channel(&p("object.1001.exr"), "R")
    );
}

#[test]
fn the_exr_is_one_part_with_rgba_aov_channels_depth_and_attributes() {
    let d = out_dir("layout");
    let out = d.join("look.exr");
    render(&[], &out);
    let meta = exr::meta::MetaData::read_from_file(&out, false).unwrap();
    assert_eq!(meta.headers.len(), 1, "one part");
    let h = &meta.headers[0];
    let mut names: Vec<String> = h.channels.list.iter().map(|c| c.name.to_string()).collect();
    names.sort();
    let mut want: Vec<String> = vec!["A".into(), "B".into(), "G".into(), "R".into()];
    for aov in ["r", "tt", "trt", "glint", "back", "forward", "head"] {
        for c in ["R", "G", "B"] {
            want.push(format!("{aov}.{c}"));
        }
    }
    want.push("depth.Z".into());
    want.sort();
    assert_eq!(names, want);
    let c = h.shared_attributes.chromaticities.expect("chromaticities");
    assert_eq!((c.red.0, c.red.1), (0.64, 0.33));
    assert_eq!((c.green.0, c.green.1), (0.30, 0.60));
    assert_eq!((c.blue.0, c.blue.1), (0.15, 0.06));
    assert_eq!((c.white.0, c.white.1), (0.3127, 0.3290));
    let text = |k: &str| match h.own_attributes.other.get(&exr::prelude::Text::from(k)) {
        Some(exr::meta::attribute::AttributeValue::Text(t)) => t.to_string(),
        other => panic!("attribute {k}: {other:?}"),
    };
    assert_eq!(text("tress/graph"), "Blonde");
    let cmd = text("tress/command");
    assert!(
        cmd.starts_with("tress render graphs/blonde.json --hair head --strands 600 --size 40x36"),
        "{cmd}"
    );
    let hash = text("tress/settingsHash");
    assert!(
        hash.len() == 16 && hash.chars().all(|c| c.is_ascii_hexdigit()),
        "{hash}"
    );
    // A is the coverage: 0 in the empty corner, 1 somewhere on the hair.
    let alpha = channel(&out, "A");
    assert_eq!(alpha[0], 0.0);
    assert!(alpha.iter().any(|&a| a > 0.99));
    // Rendering again writes the same bytes (nothing depends on the run).
    let again = d.join("again.exr");
    render(&[], &again);
    assert!(bytes(&out) == bytes(&again));
    openexr_reads_one_part(&out);
}

/// The Python `OpenEXR` package (OpenEXR's own library) reads the file as one part with the
/// layout above. It is installed with pip when missing; the check is skipped, saying so, only
/// when there is no pip.
fn openexr_reads_one_part(path: &Path) {
    let has = |py: &str| {
        Command::new(py)
            .args(["-c", "import OpenEXR"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let Some(py) = ["python3", "python"]
        .into_iter()
        .find(|py| Command::new(py).arg("--version").output().is_ok())
    else {
        eprintln!("SKIPPED: OpenEXR check: no python3");
        return;
    };
    if !has(py) {
        let pip = Command::new(py)
            .args(["-m", "pip", "install", "--quiet", "openexr"])
            .output();
        match pip {
            Ok(o) if o.status.success() => {}
            Ok(o) if String::from_utf8_lossy(&o.stderr).contains("No module named pip") => {
                eprintln!("SKIPPED: OpenEXR check: {py} has no pip to install openexr");
                return;
            }
            Err(e) => {
                eprintln!("SKIPPED: OpenEXR check: pip unavailable: {e}");
                return;
            }
            Ok(o) => panic!(
                "pip install openexr failed: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
        }
    }
    let script = r#"
import sys, OpenEXR
f = OpenEXR.File(sys.argv[1])
assert len(f.parts) == 1, len(f.parts)
h = f.header()
names = sorted(f.parts[0].channels.keys())
print(" ".join(names))
print(h["tress/graph"], h["tress/settingsHash"])
rgba = f.channels()["RGBA"].pixels
print(rgba.shape)
"#;
    let o = Command::new(py)
        .args(["-c", script, path.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "OpenEXR: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // OpenEXR groups R,G,B,A into RGBA and each `<aov>.R/G/B` into one layer.
    let mut lines = out.lines();
    assert_eq!(
        lines.next().unwrap(),
        "RGBA back depth.Z forward glint head r trt tt",
        "{out}"
    );
    assert!(lines.next().unwrap().starts_with("Blonde "), "{out}");
    assert_eq!(lines.next().unwrap(), "(36, 40, 4)", "{out}");
}

#[test]
fn bands_merge_into_the_whole_image_byte_for_byte_and_mismatches_are_refused() {
    let d = out_dir("bands");
    let whole = d.join("whole.exr");
    render(&[], &whole);
    let band = |k: u32, n: u32| d.join(format!("band{k}of{n}.exr"));
    for k in 1..=3 {
        render(&["--tile", &format!("{k}/3")], &band(k, 3));
    }
    // Each band's data window is its rows of the full display window.
    let meta = exr::meta::MetaData::read_from_file(band(2, 3), false).unwrap();
    let h = &meta.headers[0];
    assert_eq!(h.own_attributes.layer_position.y(), 12);
    assert_eq!(h.layer_size.height(), 12);
    assert_eq!(h.shared_attributes.display_window.size.height(), 36);
    let merged = d.join("merged.exr");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    tress_ok(&[
        "merge",
        &s(&band(3, 3)),
        &s(&band(1, 3)),
        &s(&band(2, 3)),
        "-o",
        &s(&merged),
    ]);
    assert!(
        bytes(&merged) == bytes(&whole),
        "the merged image differs from the whole"
    );

    let refused = d.join("refused.exr");
    let err = tress_err(&[
        "merge",
        &s(&band(1, 3)),
        &s(&band(3, 3)),
        "-o",
        &s(&refused),
    ]);
    assert!(
        err.contains("rows 12..24") && err.contains("missing"),
        "{err}"
    );
    render(&["--tile", "2/2"], &band(2, 2));
    let err = tress_err(&[
        "merge",
        &s(&band(1, 3)),
        &s(&band(2, 3)),
        &s(&band(2, 2)),
        "-o",
        &s(&refused),
    ]);
    assert!(err.contains("overlaps"), "{err}");
    let other = d.join("other.exr");
    render(&["--tile", "2/3", "--seed", "1", "--lights", "rim"], &other);
    let err = tress_err(&[
        "merge",
        &s(&band(1, 3)),
        &s(&other),
        &s(&band(3, 3)),
        "-o",
        &s(&refused),
    ]);
    assert!(err.contains("different renders"), "{err}");
    let png = d.join("x.png");
    std::fs::write(&png, b"not an exr").unwrap();
    let err = tress_err(&["merge", &s(&png), "-o", &s(&refused)]);
    assert!(err.contains("x.png"), "{err}");
    assert!(!refused.exists());
}

#[test]
fn bad_pipeline_input_is_refused_with_exit_2_and_nothing_written() {
    let d = out_dir("bad");
    let out = d.join("never.####.exr");
    let o = out.to_str().unwrap();
    let with = |extra: &[&str]| {
        let mut a = vec!["render"];
        a.extend_from_slice(&SMALL);
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", o]);
        tress_err(&a)
    };
    let err = with(&["--turntable", "4", "--frames", "1003-1005"]);
    assert!(
        err.contains("--frames 1003-1005: outside the sequence 1001-1004"),
        "{err}"
    );
    let err = with(&["--frames", "1002"]);
    assert!(err.contains("outside the sequence 1001-1001"), "{err}");
    let err = with(&["--tile", "3"]);
    assert!(err.contains("K/N"), "{err}");
    let err = with(&["--tile", "4/3"]);
    assert!(err.contains("1..=N"), "{err}");
    let err = with(&["--tile", "1/37"]);
    assert!(err.contains("fewer rows than bands"), "{err}");
    let png = d.join("band.png");
    let mut a = vec!["render"];
    a.extend_from_slice(&SMALL);
    a.extend_from_slice(&["--tile", "1/2", "-o", png.to_str().unwrap()]);
    let err = tress_err(&a);
    assert!(err.contains("--tile 1/2") && err.contains("EXR"), "{err}");
    let err = tress_err(&[
        "farm",
        "slurm",
        "graphs/missing.json",
        "--turntable",
        "4",
        "-o",
        o,
    ]);
    assert!(err.contains("graphs/missing.json"), "{err}");
    let err = tress_err(&[
        "farm",
        "slurm",
        "graphs/blonde.json",
        "--tiles",
        "2",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(err.contains("--tiles 2"), "{err}");
    assert!(files(&d).is_empty(), "{:?}", files(&d));
}

#[test]
fn a_slurm_script_is_a_job_array_with_resources_and_a_merge_after_it() {
    let mut args = vec!["farm", "slurm"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(&["--turntable", "4", "--frames", "1002-1004", "--cpus", "2"]);
    let frames = {
        let mut a = args.clone();
        a.extend_from_slice(&["-o", "out/spin.####.exr"]);
        tress_ok(&a)
    };
    assert!(frames.starts_with("#!/bin/bash\n"), "{frames}");
    for line in [
        "#SBATCH --array=0-2",
        "#SBATCH --cpus-per-task=2",
        "FRAMES=(1002 1003 1004)",
        "frame=${FRAMES[i]}",
        "--frames \"$frame\" --threads \"$SLURM_CPUS_PER_TASK\" --quiet -o 'out/spin.####.exr'",
    ] {
        assert!(frames.contains(line), "{line:?} missing from:\n{frames}");
    }
    assert!(frames.contains("#SBATCH --mem="), "{frames}");
    assert!(!frames.contains("dependency"), "{frames}");
    let mut a = args.clone();
    a.extend_from_slice(&["--tiles", "3", "-o", "out/spin.####.exr"]);
    let tiles = tress_ok(&a);
    for line in [
        "#SBATCH --array=0-8",
        "--dependency=afterok:\"$SLURM_ARRAY_JOB_ID\"",
        "--array=0-2",
        "TRESS_FARM_STAGE=merge",
        "--tile \"$tile\"/3",
        "merge 'out/spin.####.tile1.exr' 'out/spin.####.tile2.exr' 'out/spin.####.tile3.exr' --frame \"$frame\" -o 'out/spin.####.exr'",
    ] {
        assert!(tiles.contains(line), "{line:?} missing from:\n{tiles}");
    }
    // The script is valid shell.
    let o = Command::new("bash")
        .args(["-n", "-c", &tiles])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn farm_commands_run_anywhere_and_make_the_local_render_byte_for_byte() {
    let local = out_dir("farm-local");
    render(&["--turntable", "3"], &local.join("t.exr"));
    let farm = out_dir("farm-cmds");
    let o = farm.join("t.exr");
    let mut args = vec!["farm", "commands"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(&[
        "--turntable",
        "3",
        "--tiles",
        "2",
        "--cpus",
        "1",
        "-o",
        o.to_str().unwrap(),
    ]);
    let renders = tress_ok(&args);
    assert_eq!(renders.lines().count(), 6, "{renders}");
    args.extend_from_slice(&["--stage", "merge"]);
    let merges = tress_ok(&args);
    assert_eq!(merges.lines().count(), 3, "{merges}");
    // Run from another directory: every command finds its files on its own.
    for line in renders.lines().chain(merges.lines()) {
        let r = Command::new("sh")
            .args(["-c", line])
            .current_dir(std::env::temp_dir())
            .output()
            .unwrap();
        assert!(
            r.status.success(),
            "{line}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    for f in ["t.1001.exr", "t.1002.exr", "t.1003.exr"] {
        assert!(bytes(&farm.join(f)) == bytes(&local.join(f)), "{f} differs");
    }
    let err = tress_err(&[
        "farm",
        "commands",
        "graphs/blonde.json",
        "--stage",
        "merge",
        "-o",
        o.to_str().unwrap(),
    ]);
    assert!(err.contains("--tiles"), "{err}");
}
