//! Cem Yuksel's `.hair` format: exact round trips, defaults, and refusal of lying files.

use glam::{Vec2, Vec3};
use tress_hair::hairfile::{self, HairFile, HairFileErrorKind, HEADER_BYTES};
use tress_hair::{generate, root_uv_about_origin, GroomParams, HairShape, StrandSet, Style};

fn groom(strands: usize) -> StrandSet {
    generate(&GroomParams {
        strands,
        points_per_strand: 12,
        style: Style::Wavy,
        ..GroomParams::default()
    })
    .strands
}

/// A hand-made set with strands of different lengths (forcing the segments array) and colors.
fn ragged() -> StrandSet {
    let lens = [2usize, 5, 3, 9];
    let mut s = StrandSet::default();
    s.offsets.push(0);
    for (h, &n) in lens.iter().enumerate() {
        for k in 0..n {
            s.points.push(Vec3::new(
                h as f32 + 0.25,
                1.0 - k as f32 * 0.5,
                -0.125 * k as f32,
            ));
            s.radii.push(0.01 - k as f32 * 0.0005);
        }
        s.offsets.push(s.points.len() as u32);
    }
    s.colors = Some(
        (0..s.points.len())
            .map(|i| Vec3::new(i as f32 / 19.0, 0.5, 0.25))
            .collect(),
    );
    s.root_uv = (0..lens.len())
        .map(|h| root_uv_about_origin(s.points[s.strand(h).start]))
        .collect();
    s
}

#[test]
fn round_trip_is_exact_without_and_with_colors() {
    let plain = groom(300);
    assert!(plain.colors.is_none());
    let bytes = hairfile::write(&plain).expect("encodable");
    // Uniform strands: no segments array, points + thickness only.
    assert_eq!(bytes.len(), HEADER_BYTES + 300 * 12 * 16);
    assert_eq!(hairfile::read(&bytes).expect("reads back"), plain);

    let mut colored = plain.clone();
    colored.colors = Some(plain.points.iter().map(|p| p.abs() / 30.0).collect());
    let bytes = hairfile::write(&colored).expect("encodable");
    assert_eq!(bytes.len(), HEADER_BYTES + 300 * 12 * 28);
    assert_eq!(hairfile::read(&bytes).expect("reads back"), colored);

    let r = ragged();
    r.validate().expect("valid");
    let bytes = hairfile::write(&r).expect("encodable");
    assert_eq!(bytes.len(), HEADER_BYTES + 4 * 2 + 19 * 28);
    let f = HairFile::parse(&bytes).expect("parses");
    assert_eq!(f.segments, Some(vec![1, 4, 2, 8]));
    assert_eq!(hairfile::read(&bytes).expect("reads back"), r);
    // Encoding the parsed file reproduces the bytes.
    assert_eq!(f.encode().expect("encodes"), bytes);
}

#[test]
fn file_round_trip_is_atomic_and_exact() {
    let dir = std::env::temp_dir().join(format!("tress-hair-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("groom.hair");
    let s = groom(200);
    hairfile::write_file_atomic(&path, &s).expect("writes");
    assert_eq!(hairfile::read_file(&path).expect("reads"), s);
    // No temporary file is left next to it.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("groom.hair")]);
    // Overwriting replaces the file whole.
    let t = groom(50);
    hairfile::write_file_atomic(&path, &t).expect("overwrites");
    assert_eq!(hairfile::read_file(&path).expect("reads"), t);
    let text = hairfile::describe_file(&path).expect("describes");
    assert!(text.contains("hairs:        50"), "{text}");
    let missing = hairfile::read_file(&dir.join("nope.hair")).unwrap_err();
    assert!(missing.to_string().contains("nope.hair"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Builds a header by hand.
fn header(
    hairs: u32,
    points: u32,
    flags: u32,
    dseg: u32,
    dthick: f32,
    dtrans: f32,
    dcol: [f32; 3],
) -> Vec<u8> {
    let mut b = b"HAIR".to_vec();
    for v in [hairs, points, flags, dseg] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for v in [dthick, dtrans, dcol[0], dcol[1], dcol[2]] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    let mut info = [0u8; 88];
    info[..9].copy_from_slice(b"hand made");
    b.extend_from_slice(&info);
    assert_eq!(b.len(), 128);
    b
}

fn push_points(b: &mut Vec<u8>, pts: &[[f32; 3]]) {
    for p in pts {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
}

#[test]
fn defaults_are_used_when_arrays_are_absent() {
    // Two hairs of the default 2 segments, points only.
    let mut b = header(2, 6, 0b10, 2, 0.02, 0.5, [0.3, 0.2, 0.1]);
    let pts = [
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 1.0],
        [0.0, -2.0, 1.0],
        [1.0, 0.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, -2.0, 0.5],
    ];
    push_points(&mut b, &pts);
    let f = HairFile::parse(&b).expect("parses");
    assert_eq!(f.info, "hand made");
    assert_eq!(
        (f.segments.as_ref(), f.thickness.as_ref(), f.colors.as_ref()),
        (None, None, None)
    );
    let s = f.to_strands().expect("converts");
    assert_eq!(s.offsets, vec![0, 3, 6]);
    assert_eq!(s.radii, vec![0.01; 6], "radius = default thickness / 2");
    assert_eq!(s.colors, None);
    assert_eq!(s.points[5], Vec3::new(1.0, -2.0, 0.5));
    assert_eq!(s.root_uv[0], Vec2::new(0.5, 0.5));
    let text = hairfile::describe_hair(&f);
    assert_eq!(hairfile::describe(&s, &b), text);
    for want in [
        "hairs:        2",
        "points:       6",
        "arrays:       points",
        "segments (default 2)",
        "thickness (default 0.02)",
        "colors (default 0.3 0.2 0.1)",
        "segments:     min 2, max 2",
        "(0.0000, -2.0000, 0.0000) .. (1.0000, 0.0000, 1.0000)",
        "info:         \"hand made\"",
    ] {
        assert!(text.contains(want), "describe lacks {want:?}:\n{text}");
    }

    // With a segments array (1 and 3 segments) and a thickness array, defaults give way.
    let mut b = header(2, 6, 0b111, 99, 0.02, 0.5, [0.3, 0.2, 0.1]);
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&3u16.to_le_bytes());
    push_points(&mut b, &pts);
    for t in [0.008f32, 0.006, 0.01, 0.009, 0.008, 0.004] {
        b.extend_from_slice(&t.to_le_bytes());
    }
    let s = hairfile::read(&b).expect("reads");
    assert_eq!(s.offsets, vec![0, 2, 6]);
    assert_eq!(s.radii, vec![0.004, 0.003, 0.005, 0.0045, 0.004, 0.002]);
    let text = hairfile::describe(&s, &b);
    assert!(text.contains("segments:     min 1, max 3"), "{text}");
    assert!(text.contains("thickness:    0.004 .. 0.01"), "{text}");
}

fn refusal(bytes: &[u8]) -> (HairFileErrorKind, String) {
    let e = hairfile::read(bytes).expect_err("a lying file must be refused");
    (e.kind.clone(), e.to_string())
}

#[test]
fn empty_short_and_foreign_files_are_refused() {
    let (k, m) = refusal(&[]);
    assert_eq!(k, HairFileErrorKind::Empty);
    assert!(m.contains("empty"), "{m}");
    let (k, m) = refusal(b"HAIR\x01\x00");
    assert_eq!(k, HairFileErrorKind::TooShortForHeader { len: 6 });
    assert!(m.contains("6 bytes") && m.contains("128-byte"), "{m}");
    let mut b = header(0, 0, 0b10, 0, 1.0, 0.0, [1.0; 3]);
    b[..4].copy_from_slice(b"PNG\x89");
    let (k, m) = refusal(&b);
    assert_eq!(k, HairFileErrorKind::BadSignature { found: *b"PNG\x89" });
    assert!(
        m.contains("not a .hair file") && m.contains("\"HAIR\""),
        "{m}"
    );
    let (k, m) = refusal(&header(0, 0, 0b1, 0, 1.0, 0.0, [1.0; 3]));
    assert_eq!(k, HairFileErrorKind::NoPoints);
    assert!(m.contains("no point array"), "{m}");
}

#[test]
fn absurd_counts_are_refused_before_allocating() {
    // 4e9 hairs and 4e9 points in a 200-byte file.
    let mut b = header(4_000_000_000, 4_000_000_000, 0b11, 0, 1.0, 0.0, [1.0; 3]);
    b.resize(200, 0);
    let (k, m) = refusal(&b);
    assert!(
        matches!(
            k,
            HairFileErrorKind::AbsurdCount {
                what: "point",
                claimed: 4_000_000_000,
                fits: 6,
                len: 200
            }
        ),
        "{k:?}"
    );
    assert!(
        m.contains("absurd point count") && m.contains("4000000000") && m.contains("200-byte"),
        "{m}"
    );
    // A plausible point count but absurd hair count (segments are 2 bytes each).
    let mut b = header(u32::MAX, 2, 0b11, 0, 1.0, 0.0, [1.0; 3]);
    push_points(&mut b, &[[0.0; 3], [1.0; 3]]);
    let (k, m) = refusal(&b);
    assert!(
        matches!(k, HairFileErrorKind::AbsurdCount { what: "hair", .. }),
        "{k:?}"
    );
    assert!(m.contains("absurd hair count"), "{m}");
}

#[test]
fn truncated_and_padded_files_are_refused() {
    let bytes = hairfile::write(&ragged()).unwrap();
    let cut = &bytes[..bytes.len() - 5];
    let (k, m) = refusal(cut);
    assert!(matches!(k, HairFileErrorKind::SizeMismatch { .. }), "{k:?}");
    assert!(m.starts_with("truncated") && m.contains("5 missing"), "{m}");
    assert!(
        m.contains("4 hairs and 19 points") && m.contains("segments, points, thickness, colors"),
        "{m}"
    );
    let mut padded = bytes.clone();
    padded.extend_from_slice(&[0; 3]);
    let (_, m) = refusal(&padded);
    assert!(m.contains("3 unexpected trailing bytes"), "{m}");
    // Every truncation point is refused (never a panic).
    for len in 0..bytes.len() {
        assert!(
            hairfile::read(&bytes[..len]).is_err(),
            "accepted a {len}-byte prefix"
        );
    }
}

#[test]
fn count_mismatches_are_refused() {
    // Segment array sums to 2 + 5 = 7 points, header says 6 (and the size is right for 6).
    let mut b = header(2, 6, 0b11, 0, 1.0, 0.0, [1.0; 3]);
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&4u16.to_le_bytes());
    push_points(&mut b, &[[0.0; 3]; 6]);
    let (k, m) = refusal(&b);
    assert_eq!(k, HairFileErrorKind::SegmentSum { sum: 7, points: 6 });
    assert!(
        m.contains("add up to 7 points but the header says 6"),
        "{m}"
    );
    // No segments array: 2 hairs × (3 + 1) = 8 ≠ 6.
    let mut b = header(2, 6, 0b10, 3, 1.0, 0.0, [1.0; 3]);
    push_points(&mut b, &[[0.0; 3]; 6]);
    assert_eq!(
        refusal(&b).0,
        HairFileErrorKind::SegmentSum { sum: 8, points: 6 }
    );
    // A hair with zero segments parses (it is honest) but cannot become a strand.
    let mut b = header(2, 3, 0b11, 0, 1.0, 0.0, [1.0; 3]);
    b.extend_from_slice(&0u16.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes());
    push_points(&mut b, &[[0.0; 3]; 3]);
    HairFile::parse(&b).expect("structurally honest");
    let (k, m) = refusal(&b);
    assert_eq!(k, HairFileErrorKind::HairTooShort { hair: 0, points: 1 });
    assert!(m.contains("hair 0 has 1 point"), "{m}");
}

#[test]
fn non_finite_values_are_refused_with_their_place() {
    let mut s = ragged();
    // Hair 2 starts at point 7; poison its second point.
    s.points[8].y = f32::NAN;
    let mut bytes = hairfile::HairFile {
        points: s.points.clone(),
        ..HairFile::from_strands(&ragged(), "x").unwrap()
    }
    .encode()
    .unwrap();
    let (k, m) = refusal(&bytes);
    assert!(
        matches!(
            k,
            HairFileErrorKind::BadValue {
                array: "points",
                hair: Some(2),
                point: Some(1),
                ..
            }
        ),
        "{k:?}"
    );
    assert!(
        m.contains("points at hair 2 point 1") && m.contains("NaN"),
        "{m}"
    );
    // Negative thickness (the first thickness value follows header, segments and points).
    bytes = hairfile::write(&ragged()).unwrap();
    let at = HEADER_BYTES + 8 + 19 * 12;
    bytes[at..at + 4].copy_from_slice(&(-1.0f32).to_le_bytes());
    let (k, m) = refusal(&bytes);
    assert!(
        matches!(
            k,
            HairFileErrorKind::BadValue {
                array: "thickness",
                hair: Some(0),
                point: Some(0),
                ..
            }
        ),
        "{k:?}"
    );
    assert!(m.contains(">= 0"), "{m}");
    // Infinite default thickness when the array is absent.
    let mut b = header(1, 2, 0b10, 1, f32::INFINITY, 0.0, [1.0; 3]);
    push_points(&mut b, &[[0.0; 3], [1.0; 3]]);
    let (k, _) = refusal(&b);
    assert!(
        matches!(
            k,
            HairFileErrorKind::BadValue {
                array: "default thickness",
                hair: None,
                ..
            }
        ),
        "{k:?}"
    );
}

#[test]
fn unencodable_sets_are_errors_not_panics() {
    let mut s = groom(3);
    s.offsets[1] = 1; // a one-point strand
    let e = hairfile::write(&s).unwrap_err();
    assert!(e.to_string().contains("strand 0 has 1 point"), "{e}");
    let s = StrandSet {
        points: vec![Vec3::ZERO; 70_000],
        radii: vec![0.01; 70_000],
        offsets: vec![0, 70_000],
        root_uv: vec![Vec2::ZERO],
        colors: None,
    };
    let e = hairfile::write(&s).unwrap_err();
    assert!(e.to_string().contains("at most 65536"), "{e}");
}

#[test]
fn a_generated_ball_survives_the_file_with_its_bounds() {
    let s = generate(&GroomParams {
        shape: HairShape::Ball,
        strands: 500,
        ..GroomParams::ball()
    })
    .strands;
    let back = hairfile::read(&hairfile::write(&s).unwrap()).unwrap();
    assert_eq!(back.bounds(), s.bounds());
    assert_eq!(back, s);
}
