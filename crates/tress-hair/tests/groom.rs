//! The groomer: determinism, counts, tapering, the head collision, bounds and the controls.

use glam::Vec3;
use tress_hair::{generate, root_uv_about_origin, Ellipsoid, GroomParams, HairShape, Style};

fn small(shape: HairShape, style: Style) -> GroomParams {
    GroomParams {
        shape,
        style,
        strands: 3000,
        points_per_strand: 16,
        ..GroomParams::default()
    }
}

#[test]
fn same_seed_gives_identical_points_and_different_seed_differs() {
    for shape in [HairShape::Head, HairShape::Ball] {
        for style in [Style::Straight, Style::Wavy, Style::Curly] {
            let p = small(shape, style);
            let a = generate(&p);
            let b = generate(&p);
            assert_eq!(a, b, "{shape:?} {style:?} not deterministic");
            let c = generate(&GroomParams {
                seed: 2,
                ..p.clone()
            });
            let moved = a
                .strands
                .points
                .iter()
                .zip(&c.strands.points)
                .filter(|(x, y)| x.distance(**y) > 1e-3)
                .count();
            assert!(
                moved > a.strands.points.len() / 2,
                "{shape:?} {style:?}: only {moved} points changed with the seed"
            );
        }
    }
}

#[test]
fn strand_count_and_points_per_strand_are_honored() {
    for (strands, pts) in [(1, 2), (7, 3), (500, 24), (1234, 40)] {
        let g = generate(&GroomParams {
            strands,
            points_per_strand: pts,
            ..GroomParams::default()
        });
        let s = &g.strands;
        s.validate().expect("valid strand set");
        assert_eq!(s.strand_count(), strands);
        assert_eq!(s.points.len(), strands * pts);
        assert_eq!(s.radii.len(), strands * pts);
        assert_eq!(s.root_uv.len(), strands);
        for i in 0..strands {
            assert_eq!(s.strand(i).len(), pts);
            assert_eq!(s.strand(i).start, i * pts);
        }
    }
    let empty = generate(&GroomParams {
        strands: 0,
        ..GroomParams::default()
    });
    assert_eq!(empty.strands.strand_count(), 0);
    empty.strands.validate().expect("an empty set is valid");
}

#[test]
fn radii_taper_from_root_to_tip() {
    let p = GroomParams {
        root_radius: 0.005,
        tip_radius: 0.001,
        ..small(HairShape::Head, Style::Straight)
    };
    let s = generate(&p).strands;
    for i in 0..s.strand_count() {
        let r = &s.radii[s.strand(i)];
        assert_eq!(r[0], 0.005);
        assert!(
            (r[r.len() - 1] - 0.001).abs() < 1e-7,
            "tip radius {}",
            r[r.len() - 1]
        );
        assert!(
            r.windows(2).all(|w| w[1] <= w[0]),
            "strand {i} radii not tapering: {r:?}"
        );
    }
}

#[test]
fn head_roots_sit_on_the_scalp_and_no_point_enters_the_head() {
    for style in [Style::Straight, Style::Wavy, Style::Curly] {
        let g = generate(&GroomParams {
            strands: 4000,
            frizz: 0.5,
            stray_fraction: 0.1,
            ..small(HairShape::Head, style)
        });
        let head = g.head.expect("the head groom reports its head");
        assert_eq!(head, Ellipsoid::HEAD);
        let s = &g.strands;
        let mut min_level = f32::INFINITY;
        for i in 0..s.strand_count() {
            let r = s.strand(i);
            let root = s.points[r.start];
            assert!(
                (head.level(root) - 1.0).abs() < 1e-4,
                "root {root} is off the head surface"
            );
            // No roots on the face: within 37° of the front and below the forehead it is bare.
            let d = root / head.radii;
            let front = d.z / (d.x * d.x + d.z * d.z).sqrt();
            assert!(
                !(front > 0.8 && d.y < 0.3),
                "strand {i} roots on the face at {root}"
            );
            for &p in &s.points[r] {
                min_level = min_level.min(head.level(p));
            }
        }
        assert!(
            min_level >= 0.9999,
            "{style:?}: a point is inside the head (level {min_level})"
        );
    }
}

#[test]
fn head_hair_hangs_down_under_gravity_and_the_ball_is_round() {
    let s = generate(&small(HairShape::Head, Style::Straight)).strands;
    let mut below = 0;
    for i in 0..s.strand_count() {
        let r = s.strand(i);
        if s.points[r.end - 1].y < s.points[r.start].y - 10.0 {
            below += 1;
        }
    }
    assert!(
        below * 10 > s.strand_count() * 9,
        "only {below} tips hang 10 cm below their root"
    );

    let ball = generate(&GroomParams {
        gravity: 0.0,
        ..small(HairShape::Ball, Style::Straight)
    });
    let core = ball.head.expect("the ball reports its core");
    let s = &ball.strands;
    for i in 0..s.strand_count() {
        let r = s.strand(i);
        let (root, tip) = (s.points[r.start], s.points[r.end - 1]);
        assert!((root.length() - core.radii.x).abs() < 1e-4);
        // Without gravity strands grow outward.
        assert!(
            tip.length() > root.length() + 0.5 * 25.0 * 0.8,
            "strand {i} tip {tip} not outward"
        );
    }
}

#[test]
fn strand_lengths_follow_length_and_variation() {
    let p = GroomParams {
        length: 20.0,
        length_variation: 0.3,
        frizz: 0.0,
        clumping: 0.0,
        stray_fraction: 0.0,
        ..small(HairShape::Ball, Style::Straight)
    };
    let s = generate(&p).strands;
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    for i in 0..s.strand_count() {
        let pts = &s.points[s.strand(i)];
        let len: f32 = pts.windows(2).map(|w| w[0].distance(w[1])).sum();
        lo = lo.min(len);
        hi = hi.max(len);
    }
    assert!(hi > 19.5 && hi <= 20.0 * 1.001, "longest {hi}");
    assert!((14.0 * 0.999..14.5).contains(&lo), "shortest {lo}");
}

#[test]
fn bounds_are_the_min_and_max_of_all_points() {
    let s = generate(&small(HairShape::Head, Style::Wavy)).strands;
    let (lo, hi) = s.bounds();
    let mut elo = Vec3::splat(f32::INFINITY);
    let mut ehi = Vec3::splat(f32::NEG_INFINITY);
    for &p in &s.points {
        elo = elo.min(p);
        ehi = ehi.max(p);
    }
    assert_eq!((lo, hi), (elo, ehi));
    // Long hair over a 20 cm tall head: well below the chin, above the crown.
    assert!(hi.y > 10.0 && hi.y < 13.0, "top {}", hi.y);
    assert!(lo.y < -12.0, "bottom {}", lo.y);
}

#[test]
fn root_uvs_are_spherical_coordinates_in_the_unit_square() {
    let s = generate(&small(HairShape::Ball, Style::Curly)).strands;
    for i in 0..s.strand_count() {
        let uv = s.root_uv[i];
        assert!((0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y));
        assert_eq!(uv, root_uv_about_origin(s.points[s.strand(i).start]));
    }
    // The face direction (+z) is u = 0.5, the crown v = 0, the bottom v = 1.
    assert!((root_uv_about_origin(Vec3::Z).x - 0.5).abs() < 1e-6);
    assert!(root_uv_about_origin(Vec3::Y).y.abs() < 1e-6);
    assert!((root_uv_about_origin(-Vec3::Y).y - 1.0).abs() < 1e-6);
}

/// Mean distance between the tips of strands whose roots are close, a measure of clumping.
fn neighbour_tip_spread(p: &GroomParams) -> f32 {
    let s = generate(p).strands;
    let n = s.strand_count();
    let (mut sum, mut count) = (0.0, 0);
    for i in (0..n).step_by(7) {
        let ri = s.points[s.strand(i).start];
        let ti = s.points[s.strand(i).end - 1];
        for j in 0..n {
            if j != i && s.points[s.strand(j).start].distance(ri) < 0.6 {
                sum += ti.distance(s.points[s.strand(j).end - 1]);
                count += 1;
            }
        }
    }
    sum / count as f32
}

#[test]
fn clumping_pulls_neighbouring_tips_together_and_frizz_spreads_them() {
    let base = GroomParams {
        strands: 2000,
        frizz: 0.0,
        stray_fraction: 0.0,
        // Equal lengths, so tip distances measure clumping and not the length spread.
        length_variation: 0.0,
        ..small(HairShape::Head, Style::Wavy)
    };
    let loose = neighbour_tip_spread(&GroomParams {
        clumping: 0.0,
        ..base.clone()
    });
    let clumped = neighbour_tip_spread(&GroomParams {
        clumping: 1.0,
        ..base.clone()
    });
    let frizzy = neighbour_tip_spread(&GroomParams {
        clumping: 0.0,
        frizz: 1.0,
        ..base
    });
    assert!(clumped < 0.8 * loose, "clumped {clumped} vs loose {loose}");
    assert!(frizzy > 1.2 * loose, "frizzy {frizzy} vs loose {loose}");
}

#[test]
fn styles_and_strays_change_the_shape() {
    let straight = generate(&small(HairShape::Head, Style::Straight)).strands;
    let curly = generate(&small(HairShape::Head, Style::Curly)).strands;
    // Curly strands are bent: the root-to-tip distance is a smaller share of the length.
    let straightness = |s: &tress_hair::StrandSet| -> f32 {
        let mut acc = 0.0;
        for i in 0..s.strand_count() {
            let p = &s.points[s.strand(i)];
            let len: f32 = p.windows(2).map(|w| w[0].distance(w[1])).sum();
            acc += p[0].distance(p[p.len() - 1]) / len;
        }
        acc / s.strand_count() as f32
    };
    assert!(straightness(&curly) < straightness(&straight) - 0.05);
    let none = generate(&GroomParams {
        stray_fraction: 0.0,
        ..small(HairShape::Head, Style::Straight)
    });
    let all = generate(&GroomParams {
        stray_fraction: 1.0,
        ..small(HairShape::Head, Style::Straight)
    });
    assert_ne!(none.strands.points, all.strands.points);
}

#[test]
fn params_validate_names_the_field_and_generate_clamps() {
    let bad = GroomParams {
        points_per_strand: 1,
        ..GroomParams::default()
    };
    assert!(bad.validate().unwrap_err().starts_with("points_per_strand"));
    let bad = GroomParams {
        clumping: f32::NAN,
        ..GroomParams::default()
    };
    assert!(bad.validate().unwrap_err().starts_with("clumping"));
    let bad = GroomParams {
        length_variation: 2.0,
        ..GroomParams::default()
    };
    assert!(bad.validate().unwrap_err().starts_with("length_variation"));
    assert_eq!(GroomParams::default().validate(), Ok(()));
    assert_eq!(GroomParams::ball().validate(), Ok(()));
    // generate never panics on bad controls: it clamps them.
    let g = generate(&GroomParams {
        strands: 10,
        points_per_strand: 0,
        length: -3.0,
        frizz: f32::INFINITY,
        ..GroomParams::default()
    });
    g.strands
        .validate()
        .expect("clamped controls give a valid set");
    assert_eq!(g.strands.points.len(), 20);
}

#[test]
fn params_round_trip_through_json_names() {
    assert_eq!("curly".parse::<Style>(), Ok(Style::Curly));
    assert_eq!("ball".parse::<HairShape>(), Ok(HairShape::Ball));
    assert!("bald"
        .parse::<HairShape>()
        .unwrap_err()
        .contains("ball or head"));
    assert_eq!(Style::Wavy.name(), "wavy");
}

#[test]
fn ellipsoid_ray_intersection_hits_the_surface() {
    let e = Ellipsoid::HEAD;
    let t = e
        .ray_intersect(Vec3::new(0.0, 0.0, 100.0), -Vec3::Z)
        .expect("hits the face");
    assert!((t - 91.0).abs() < 1e-4, "t = {t}");
    let t = e.ray_intersect(Vec3::ZERO, Vec3::Y).expect("from inside");
    assert!((t - 10.0).abs() < 1e-5);
    assert_eq!(e.ray_intersect(Vec3::new(20.0, 0.0, 100.0), -Vec3::Z), None);
    let p = e.push_out(Vec3::new(0.0, 1.0, 0.0), 0.5);
    assert!((p.y - 10.5).abs() < 1e-5);
    assert!((e.normal(Vec3::new(7.5, 0.0, 0.0)) - Vec3::X).length() < 1e-6);
}

#[test]
fn a_strand_does_not_depend_on_the_strand_count_or_thread_split() {
    // 6000 strands are split over threads; 1000 are generated in one piece. Strand i is the same.
    let p = GroomParams {
        strands: 6000,
        points_per_strand: 8,
        ..GroomParams::default()
    };
    let big = generate(&p).strands;
    let small = generate(&GroomParams { strands: 1000, ..p }).strands;
    assert_eq!(&big.points[..small.points.len()], &small.points[..]);
    assert_eq!(&big.root_uv[..1000], &small.root_uv[..]);
}
