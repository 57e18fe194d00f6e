//! USD grooms against files written by Pixar's USD library (usd-core; `scripts/usd/make_fixtures.py`
//! made `tests/data/usd/`, with what usd-core itself reads back in `*.expected.json`).

use glam::{Vec2, Vec3};
use serde_json::Value;
use std::path::{Path, PathBuf};
use tress_hair::curves::CUBIC_SAMPLES_PER_SEGMENT;
use tress_hair::{read_groom, usd, write_groom, GroomFormat, StrandSet};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/usd")
        .join(name)
}

fn expected(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(data(name)).unwrap()).unwrap()
}

fn v3(v: &Value) -> Vec3 {
    Vec3::new(
        v[0].as_f64().unwrap() as f32,
        v[1].as_f64().unwrap() as f32,
        v[2].as_f64().unwrap() as f32,
    )
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol * (1.0 + b.abs().max_element())
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-usd-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A Z-up stage with composed transforms (a translate/rotateXYZ/scale root, a translated and
/// rotated child Xform): tress's points are usd-core's world points turned to y-up.
#[test]
fn linear_zup_stage_matches_usd_core() {
    let exp = expected("linear_zup.expected.json");
    for file in ["linear_zup.usda", "linear_zup.usdz"] {
        let g = read_groom(&data(file), None).unwrap();
        assert_eq!(
            g.format,
            if file.ends_with('z') {
                GroomFormat::Usdz
            } else {
                GroomFormat::Usda
            }
        );
        assert!(g.up_axis.starts_with('Z'));
        assert_eq!(g.meters_per_unit, Some(0.01));
        let s = &g.strands;
        let mut k = 0;
        let mut strand = 0;
        for prim in exp["prims"].as_array().unwrap() {
            let world = prim["world_points"].as_array().unwrap();
            let counts: Vec<usize> = prim["counts"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_u64().unwrap() as usize)
                .collect();
            let widths = prim["widths"].as_array().unwrap();
            let mut v = 0;
            for (c, &n) in counts.iter().enumerate() {
                assert_eq!(s.strand(strand).len(), n, "{file} strand {strand}");
                for _ in 0..n {
                    let w = v3(&world[v]);
                    let want = Vec3::new(w.x, w.z, -w.y); // Z-up to y-up
                    assert!(
                        close(s.points[k], want, 2e-6),
                        "{file} point {k}: {} vs {want}",
                        s.points[k]
                    );
                    let width = if widths.len() == 1 {
                        widths[0].as_f64().unwrap()
                    } else {
                        widths[v].as_f64().unwrap()
                    } as f32;
                    assert_eq!(s.radii[k], width * 0.5, "widths are diameters");
                    let col = &prim["displayColor"];
                    let ci = if prim["displayColor_interpolation"] == "uniform" {
                        c
                    } else {
                        0
                    };
                    assert_eq!(s.colors.as_ref().unwrap()[k], v3(&col[ci]));
                    k += 1;
                    v += 1;
                }
                if let Some(st) = prim.get("st") {
                    let uv = &st[c];
                    assert_eq!(
                        s.root_uv[strand],
                        Vec2::new(
                            uv[0].as_f64().unwrap() as f32,
                            uv[1].as_f64().unwrap() as f32
                        )
                    );
                }
                strand += 1;
            }
        }
        assert_eq!(k, s.point_count());
        assert_eq!(strand, 5);
    }
}

/// A y-up crate file (.usdc) with one prim per cubic basis: the polylines have the documented
/// resolution and the properties each basis guarantees, in usd-core's world space.
#[test]
fn cubic_bases_match_their_control_points() {
    let exp = expected("cubic_yup.expected.json");
    let g = usd::read_usd(&data("cubic_yup.usdc"), None).unwrap();
    assert_eq!(g.up_axis, usd::UpAxis::Y);
    assert_eq!(g.meters_per_unit, 1.0);
    let s = &g.strands;
    let colors = s.colors.as_ref().unwrap();
    let mut strand = 0;
    for prim in exp["prims"].as_array().unwrap() {
        let world: Vec<Vec3> = prim["world_points"]
            .as_array()
            .unwrap()
            .iter()
            .map(v3)
            .collect();
        let widths: Vec<f32> = prim["widths"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_f64().unwrap() as f32)
            .collect();
        let cols: Vec<Vec3> = prim["displayColor"]
            .as_array()
            .unwrap()
            .iter()
            .map(v3)
            .collect();
        let basis = prim["basis"].as_str().unwrap();
        let mut v0 = 0;
        let mut w0 = 0;
        for n in prim["counts"].as_array().unwrap() {
            let n = n.as_u64().unwrap() as usize;
            let p = &world[v0..v0 + n];
            let r = s.strand(strand);
            let segs = match basis {
                "bezier" => (n - 4) / 3 + 1,
                "catmullRom" => n - 1, // pinned
                _ => n - 3,
            };
            assert_eq!(r.len(), segs * CUBIC_SAMPLES_PER_SEGMENT + 1, "{basis}");
            let (first, last) = (s.points[r.start], s.points[r.end - 1]);
            match basis {
                "bezier" => {
                    assert!(close(first, p[0], 1e-6) && close(last, p[n - 1], 1e-6));
                    // Segment joins pass through every third vertex.
                    assert!(close(
                        s.points[r.start + CUBIC_SAMPLES_PER_SEGMENT],
                        p[3],
                        1e-6
                    ));
                }
                "catmullRom" => {
                    for (i, pi) in p.iter().enumerate() {
                        let k = r.start + i * CUBIC_SAMPLES_PER_SEGMENT;
                        assert!(close(s.points[k], *pi, 1e-5), "catmullRom vertex {i}");
                    }
                }
                _ => {
                    let b0 = (p[0] + 4.0 * p[1] + p[2]) / 6.0;
                    let b1 = (p[n - 3] + 4.0 * p[n - 2] + p[n - 1]) / 6.0;
                    assert!(close(first, b0, 1e-5) && close(last, b1, 1e-5), "bspline");
                }
            }
            // Varying widths: one per segment end; the polyline's ends carry the first and last.
            assert_eq!(s.radii[r.start], widths[w0] * 0.5);
            assert!((s.radii[r.end - 1] - widths[w0 + segs] * 0.5).abs() < 1e-9);
            if basis == "bezier" {
                // Vertex colors are blended with the basis: the ends are the end vertices'.
                assert!(close(colors[r.start], cols[v0], 1e-6));
                assert!(close(colors[r.end - 1], cols[v0 + n - 1], 1e-6));
            }
            v0 += n;
            w0 += segs + 1;
            strand += 1;
        }
    }
    assert_eq!(strand, s.strand_count());
    assert_eq!(g.prims.len(), 3);
}

#[test]
fn prim_filter_reads_only_that_subtree() {
    let g = usd::read_usd(&data("linear_zup.usda"), Some("/groom/back")).unwrap();
    assert_eq!(g.strands.strand_count(), 2);
    assert_eq!(g.prims[0].path, "/groom/back/curls");
    let e = usd::read_usd(&data("linear_zup.usda"), Some("/nothere")).unwrap_err();
    assert!(e.contains("/nothere"), "{e}");
}

fn sample() -> StrandSet {
    let mut p = tress_hair::GroomParams::head();
    p.strands = 40;
    p.points_per_strand = 6;
    let mut s = tress_hair::generate(&p).strands;
    s.colors = Some(
        (0..s.point_count())
            .map(|i| Vec3::new(i as f32 / 300.0, 0.25, 0.5))
            .collect(),
    );
    s
}

/// tress writes .usda, reads it back exactly; .hair and .data round trips through the same door.
#[test]
fn convert_round_trips_between_hair_data_and_usda() {
    let s = sample();
    let usda = tmp("rt.usda");
    write_groom(&usda, &s, 0.01).unwrap();
    let back = read_groom(&usda, None).unwrap();
    assert_eq!(back.format, GroomFormat::Usda);
    assert_eq!(back.strands, s, "usda round trip is exact");
    let hair = tmp("rt.hair");
    write_groom(&hair, &back.strands, 0.01).unwrap();
    let h = read_groom(&hair, None).unwrap();
    assert_eq!(h.strands.points, s.points);
    assert_eq!(h.strands.colors, s.colors);
    let dataf = tmp("rt.data");
    write_groom(&dataf, &h.strands, 0.01).unwrap();
    let d = read_groom(&dataf, None).unwrap();
    assert_eq!(d.format, GroomFormat::UscData);
    assert_eq!(d.strands.points, s.points);
    assert_eq!(d.strands.offsets, s.offsets);
    assert!(write_groom(&tmp("x.usdc"), &s, 0.01).is_err());
}

fn usda(body: &str) -> String {
    format!("#usda 1.0\n(\n    upAxis = \"Y\"\n)\n\ndef BasisCurves \"c\"\n{{\n{body}\n}}\n")
}

/// Every malformed or lying file is one error naming the file, prim and attribute.
#[test]
fn bad_usd_files_are_located_errors() {
    let cases = [
        (
            "int[] curveVertexCounts = [3, 3]\n point3f[] points = [(0,0,0), (0,1,0), (0,2,0)]\n uniform token type = \"linear\"",
            "curveVertexCounts add up to 6",
        ),
        (
            "int[] curveVertexCounts = [3]\n point3f[] points = [(0,0,0), (0,1,0), (0,2,0)]\n uniform token type = \"linear\"\n float[] widths = [1, 2] (\n interpolation = \"vertex\"\n )",
            "widths: 2 values, but vertex interpolation needs 3",
        ),
        (
            "int[] curveVertexCounts = [5]\n point3f[] points = [(0,0,0), (0,1,0), (0,2,0), (0,3,0), (0,4,0)]\n uniform token type = \"cubic\"\n uniform token basis = \"bezier\"",
            "open bezier curve needs 4 + 3k",
        ),
        (
            "int[] curveVertexCounts = [-2]\n point3f[] points = []",
            "negative",
        ),
        (
            "int[] curveVertexCounts = [2]\n point3f[] points = [(0,0,0), (nan,1,0)]\n uniform token type = \"linear\"",
            "not finite",
        ),
        (
            "int[] curveVertexCounts = [2]\n point3f[] points = [(0,0,0), (0,1,0)]\n uniform token type = \"linear\"\n color3f[] primvars:displayColor = [(1,0,0)] (\n interpolation = \"uniform\"\n )\n int[] primvars:displayColor:indices = [4]",
            "indices[0] = 4",
        ),
        (
            "int[] curveVertexCounts = [2]\n point3f[] points = [(0,0,0), (0,1,0)]\n uniform token type = \"quadratic\"",
            "expected linear or cubic",
        ),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let f = tmp(&format!("bad{i}.usda"));
        std::fs::write(&f, usda(body)).unwrap();
        let e = read_groom(&f, None).unwrap_err();
        assert!(e.contains(want), "case {i}: {e}");
        assert!(
            e.contains(&format!("bad{i}.usda")),
            "case {i} names the file: {e}"
        );
        if *want != "not finite" {
            assert!(e.contains("</c>"), "case {i} names the prim: {e}");
        }
    }
    // Truncated binary crate and package files, and a file with no curves.
    for name in ["cubic_yup.usdc", "linear_zup.usdz"] {
        let bytes = std::fs::read(data(name)).unwrap();
        for cut in [bytes.len() / 2, bytes.len() - 10, 16] {
            let f = tmp(&format!("cut-{cut}-{name}"));
            std::fs::write(&f, &bytes[..cut]).unwrap();
            let e = read_groom(&f, None).unwrap_err();
            assert!(e.contains("cut-"), "{name} cut at {cut}: {e}");
        }
    }
    let f = tmp("empty.usda");
    std::fs::write(&f, "#usda 1.0\ndef Xform \"x\"\n{\n}\n").unwrap();
    assert!(read_groom(&f, None).unwrap_err().contains("no BasisCurves"));
    let f = tmp("liar.usdc");
    std::fs::write(&f, b"#usda 1.0 but garbage {{{").unwrap();
    assert!(read_groom(&f, None).is_err());
    let f = tmp("what.abc");
    std::fs::write(&f, b"Ogawa\0\0\0").unwrap();
    assert!(read_groom(&f, None).unwrap_err().contains("not supported"));
}
