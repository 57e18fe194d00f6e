//! Pixel checks of the plots: lobe directions, peak positions, decoupling of widths,
//! determinism, sizes and errors.

use glam::Vec3;
use tiny_skia::Pixmap;
use tress_plot::{
    layout, plot, plot_png, Axes, Layout, LobeSel, Material, PlotError, PlotKind, PlotOptions,
    Series,
};
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, DualAfc, MultipleParams, TableCache};
use tress_shading::physical::PhysicalParams;

/// An AFC material whose four lobes have clearly different colors, so pixels name their lobe.
fn colored() -> AfcParams {
    let mut p = AfcParams::default();
    p.r.color = Vec3::new(1.0, 0.05, 0.05);
    p.tt.color = Vec3::new(0.05, 1.0, 0.05);
    p.trt.color = Vec3::new(0.05, 0.05, 1.0);
    p.glints.color = Some(Vec3::new(1.0, 1.0, 0.05));
    p
}

fn afc(p: AfcParams) -> Material {
    Material::afc(p)
}

fn physical() -> Material {
    Material::Physical {
        params: PhysicalParams::default(),
        multiple: None,
    }
}

fn pixel(pm: &Pixmap, x: u32, y: u32) -> [u8; 3] {
    let c = pm.pixel(x, y).expect("in bounds");
    // Plots are opaque, so premultiplied and straight colors agree.
    assert_eq!(c.alpha(), 255);
    [c.red(), c.green(), c.blue()]
}

fn near(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    (0..3).all(|k| (i32::from(a[k]) - i32::from(b[k])).abs() <= tol)
}

/// Pixel centers (x, y) inside `rect` whose color is within `tol` of `color`.
fn pixels_of(pm: &Pixmap, color: [u8; 3], rect: [f32; 4], tol: i32) -> Vec<[f32; 2]> {
    let mut out = Vec::new();
    let (x0, y0) = (rect[0].max(0.0) as u32, rect[1].max(0.0) as u32);
    let x1 = (rect[2] as u32).min(pm.width() - 1);
    let y1 = (rect[3] as u32).min(pm.height() - 1);
    for y in y0..=y1 {
        for x in x0..=x1 {
            if near(pixel(pm, x, y), color, tol) {
                out.push([x as f32 + 0.5, y as f32 + 0.5]);
            }
        }
    }
    out
}

fn color_of(l: &Layout, s: Series) -> [u8; 3] {
    l.curve(s, false).expect("curve drawn").color
}

fn polar_bounds(axes: &Axes) -> [f32; 4] {
    match *axes {
        Axes::Polar {
            center_px,
            radius_px,
            ..
        } => [
            center_px[0] - radius_px,
            center_px[1] - radius_px,
            center_px[0] + radius_px,
            center_px[1] + radius_px,
        ],
        Axes::Cartesian { rect_px, .. } => rect_px,
    }
}

fn opts(kind: PlotKind, w: u32, h: u32) -> PlotOptions {
    PlotOptions::new(kind, w, h)
}

#[test]
fn lobe_colors_are_the_materials_and_distinct() {
    let m = afc(colored());
    let l = layout(&m, None, &opts(PlotKind::Azimuthal, 1024, 768)).unwrap();
    let c: Vec<[u8; 3]> = [Series::R, Series::Tt, Series::Trt, Series::Glint]
        .iter()
        .map(|&s| color_of(&l, s))
        .collect();
    // Material hues scaled to max channel 1, sRGB encoded: 0.05 linear is 63 in sRGB.
    assert_eq!(
        c,
        vec![[255, 63, 63], [63, 255, 63], [63, 63, 255], [255, 255, 63]]
    );
    // The default material is white everywhere: lobes fall back to distinct key hues.
    let l = layout(
        &afc(AfcParams::default()),
        None,
        &opts(PlotKind::Azimuthal, 256, 256),
    )
    .unwrap();
    let keys: Vec<[u8; 3]> = [Series::R, Series::Tt, Series::Trt, Series::Glint]
        .iter()
        .map(|&s| color_of(&l, s))
        .collect();
    for i in 0..4 {
        for j in 0..i {
            assert_ne!(keys[i], keys[j]);
        }
    }
}

#[test]
fn azimuthal_tt_farthest_point_is_at_pi() {
    for (w, h) in [(1024, 768), (256, 256)] {
        let m = afc(colored());
        let o = opts(PlotKind::Azimuthal, w, h);
        let l = layout(&m, None, &o).unwrap();
        let tt = l.curve(Series::Tt, false).unwrap();
        let peak = tt.peak().unwrap();
        assert_eq!(
            peak[0].abs(),
            180.0,
            "TT curve peaks at φ = ±180°: {peak:?}"
        );
        let pm = plot(&m, None, &o).unwrap();
        let axes = l.panels[0].axes;
        let px = pixels_of(&pm, tt.color, polar_bounds(&axes), 8);
        assert!(px.len() > 50, "TT pixels drawn: {}", px.len());
        let far = px
            .iter()
            .map(|&p| axes.from_pixel(p))
            .max_by(|a, b| a[1].total_cmp(&b[1]))
            .unwrap();
        assert!(
            far[0].abs() > 177.0,
            "{w}x{h}: farthest TT pixel at φ = {}°, expected ±180°",
            far[0]
        );
        // The farthest pixel is at the lobe's peak value (within two pixels of radius).
        if let Axes::Polar {
            radius_px, r_max, ..
        } = axes
        {
            let px_per_unit = radius_px / r_max;
            assert!(
                ((far[1] - peak[1]) * px_per_unit).abs() < 3.0,
                "{far:?} vs {peak:?}"
            );
        }
    }
}

#[test]
fn azimuthal_glints_peak_at_plus_minus_glint_angle() {
    for strand in [0u32, 7, 123] {
        let p = colored();
        let g = p.glint_angle_deg(strand);
        let m = afc(p);
        let mut o = opts(PlotKind::Azimuthal, 1024, 768);
        o.strand = strand;
        let l = layout(&m, None, &o).unwrap();
        let glint = l.curve(Series::Glint, false).unwrap();
        // Data: the largest sample on each side is exactly at ±G.
        for sign in [1.0f32, -1.0] {
            let best = glint
                .points
                .iter()
                .filter(|q| q[0] * sign > 0.0)
                .max_by(|a, b| a[1].total_cmp(&b[1]))
                .unwrap();
            assert!((best[0] - sign * g).abs() < 1e-4, "{best:?} vs ±{g}");
        }
        // Pixels: the farthest glint-colored pixel in each half plane points at ±G.
        let pm = plot(&m, None, &o).unwrap();
        let axes = l.panels[0].axes;
        let px = pixels_of(&pm, glint.color, polar_bounds(&axes), 8);
        for sign in [1.0f32, -1.0] {
            let far = px
                .iter()
                .map(|&q| axes.from_pixel(q))
                .filter(|a| a[0] * sign > 0.0)
                .max_by(|a, b| a[1].total_cmp(&b[1]))
                .unwrap();
            assert!(
                (far[0] - sign * g).abs() < 1.5,
                "strand {strand}: farthest glint pixel at {}°, expected {}°",
                far[0],
                sign * g
            );
        }
    }
}

#[test]
fn polar_and_cartesian_mappings_round_trip() {
    let l = layout(&afc(colored()), None, &opts(PlotKind::Azimuthal, 1024, 768)).unwrap();
    let a = l.panels[0].axes;
    for p in [[30.0f32, 0.1], [-135.0, 0.05], [179.0, 0.2]] {
        let q = a.from_pixel(a.to_pixel(p));
        assert!(
            (q[0] - p[0]).abs() < 1e-3 && (q[1] - p[1]).abs() < 1e-5,
            "{p:?} {q:?}"
        );
    }
    // φ = 0 points right, φ = 90° up (pixel y decreases).
    let c = a.to_pixel([0.0, 0.0]);
    let r = a.to_pixel([0.0, 0.1]);
    let u = a.to_pixel([90.0, 0.1]);
    assert!(r[0] > c[0] && (r[1] - c[1]).abs() < 1e-3);
    assert!(u[1] < c[1] && (u[0] - c[0]).abs() < 1e-3);
    let l = layout(
        &afc(colored()),
        None,
        &opts(PlotKind::Longitudinal, 1024, 768),
    )
    .unwrap();
    let a = l.panels[0].axes;
    for p in [[-7.5f32, 1.0], [33.0, 0.25]] {
        let q = a.from_pixel(a.to_pixel(p));
        assert!((q[0] - p[0]).abs() < 1e-3 && (q[1] - p[1]).abs() < 1e-5);
    }
}

#[test]
fn longitudinal_peaks_sit_at_the_shifts() {
    let mut p = colored();
    p.r.shift = -12.0;
    p.tt.shift = 6.0;
    p.trt.shift = 20.0;
    let m = afc(p);
    for (w, h) in [(1024, 768), (256, 256)] {
        let o = opts(PlotKind::Longitudinal, w, h);
        let l = layout(&m, None, &o).unwrap();
        let pm = plot(&m, None, &o).unwrap();
        let axes = l.panels[0].axes;
        let Axes::Cartesian {
            rect_px, x_range, ..
        } = axes
        else {
            panic!("cartesian axes")
        };
        let deg_per_px = (x_range[1] - x_range[0]) / (rect_px[2] - rect_px[0]);
        for (s, shift) in [
            (Series::R, -12.0f32),
            (Series::Tt, 6.0),
            (Series::Trt, 20.0),
        ] {
            let c = l.curve(s, false).unwrap();
            assert_eq!(c.peak().unwrap(), [shift, 1.0], "{s:?} data peak");
            let px = pixels_of(&pm, c.color, rect_px, 8);
            let top = px.iter().map(|q| q[1]).fold(f32::INFINITY, f32::min);
            let row: Vec<f32> = px.iter().filter(|q| q[1] == top).map(|q| q[0]).collect();
            let x_mid = row.iter().sum::<f32>() / row.len() as f32;
            let x = axes.from_pixel([x_mid, top])[0];
            assert!(
                (x - shift).abs() <= 2.0 * deg_per_px,
                "{w}x{h} {s:?}: topmost pixel at θh = {x}°, shift {shift}°"
            );
            // And that top is the unit peak, not a mark.
            let y_peak = axes.to_pixel([shift, 1.0])[1];
            assert!((top - y_peak).abs() < 3.0, "{top} vs {y_peak}");
        }
    }
}

#[test]
fn widening_a_lobe_changes_only_its_curve() {
    let m1 = afc(colored());
    let mut p2 = colored();
    p2.r.width = 10.0;
    let m2 = afc(p2);
    let o = opts(PlotKind::Longitudinal, 1024, 768);
    let (l1, l2) = (
        layout(&m1, None, &o).unwrap(),
        layout(&m2, None, &o).unwrap(),
    );
    assert_eq!(l1.panels[0].axes, l2.panels[0].axes, "same axes");
    for s in [Series::Tt, Series::Trt] {
        assert_eq!(
            l1.curve(s, false).unwrap().points,
            l2.curve(s, false).unwrap().points
        );
    }
    // R's half-maximum width grows by 10 / 7.5.
    let half_width = |l: &Layout| {
        let c = l.curve(Series::R, false).unwrap();
        let xs: Vec<f32> = c
            .points
            .iter()
            .filter(|q| q[1] >= 0.5)
            .map(|q| q[0])
            .collect();
        xs.last().unwrap() - xs.first().unwrap()
    };
    let ratio = half_width(&l2) / half_width(&l1);
    assert!((ratio - 10.0 / 7.5).abs() < 0.02, "{ratio}");

    // Pixels: inside the plot, every pixel that changed lies near R's curve or R's marks.
    let (a, b) = (plot(&m1, None, &o).unwrap(), plot(&m2, None, &o).unwrap());
    let Axes::Cartesian { rect_px, .. } = l1.panels[0].axes else {
        panic!()
    };
    // Where R is drawn in either plot, in pixels: its curve and its width bar (±β).
    let mut r_px: Vec<[f32; 2]> = Vec::new();
    for l in [&l1, &l2] {
        let axes = l.panels[0].axes;
        let c = l.curve(Series::R, false).unwrap();
        r_px.extend(c.points.iter().map(|&q| axes.to_pixel(q)));
        for mk in &l.panels[0].marks {
            if let tress_plot::Mark::HBar { x0, x1, y, .. } = *mk {
                for k in 0..=200 {
                    let x = x0 + (x1 - x0) * k as f32 / 200.0;
                    r_px.push(axes.to_pixel([x, y]));
                }
            }
        }
    }
    let near_r = |x: f32, y: f32| {
        r_px.iter()
            .any(|q| (q[0] - x).abs() < 6.0 && (q[1] - y).abs() < 6.0)
    };
    let (x0, y0, x1, y1) = (
        rect_px[0] as u32,
        rect_px[1] as u32,
        rect_px[2] as u32,
        rect_px[3] as u32,
    );
    let mut changed = 0;
    for y in y0..=y1 {
        for x in x0..=x1 {
            if pixel(&a, x, y) == pixel(&b, x, y) {
                continue;
            }
            changed += 1;
            assert!(
                near_r(x as f32 + 0.5, y as f32 + 0.5),
                "pixel ({x}, {y}) changed far from the R lobe"
            );
        }
    }
    assert!(
        changed > 100,
        "widening R changed its curve: {changed} pixels"
    );
}

#[test]
fn output_is_byte_identical_across_runs_and_threads() {
    let m = afc(colored());
    for kind in [
        PlotKind::Azimuthal,
        PlotKind::Longitudinal,
        PlotKind::Heatmap,
        PlotKind::Dual,
    ] {
        let mut o = opts(kind, 320, 240);
        o.show_sum = true;
        let a = plot_png(&m, None, &o).unwrap();
        let b = plot_png(&m, None, &o).unwrap();
        let (m2, o2) = (m, o.clone());
        let c = std::thread::spawn(move || plot_png(&m2, None, &o2).unwrap())
            .join()
            .unwrap();
        assert_eq!(a, b, "{kind:?}");
        assert_eq!(a, c, "{kind:?} in another thread");
        assert_eq!(&a[1..4], b"PNG");
    }
}

fn png_size(png: &[u8]) -> (u32, u32) {
    // IHDR is the first chunk: width and height big-endian at bytes 16..24.
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn sizes_are_honored() {
    let m = afc(colored());
    for kind in [
        PlotKind::Azimuthal,
        PlotKind::Longitudinal,
        PlotKind::Heatmap,
        PlotKind::Dual,
    ] {
        for (w, h) in [(256, 256), (1024, 768), (333, 120), (48, 200), (640, 480)] {
            let o = opts(kind, w, h);
            let pm = plot(&m, None, &o).unwrap();
            assert_eq!((pm.width(), pm.height()), (w, h), "{kind:?}");
            assert_eq!(png_size(&plot_png(&m, None, &o).unwrap()), (w, h));
        }
    }
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let m = afc(colored());
    let e = plot(&m, None, &opts(PlotKind::Azimuthal, 0, 0)).unwrap_err();
    assert_eq!(
        e,
        PlotError::Size {
            width: 0,
            height: 0
        }
    );
    assert!(e.to_string().contains("0x0"), "{e}");
    assert!(matches!(
        plot(&m, None, &opts(PlotKind::Heatmap, 20_000, 100)),
        Err(PlotError::Size { .. })
    ));

    let mut o = opts(PlotKind::Azimuthal, 256, 256);
    o.theta_i_deg = f32::NAN;
    let e = plot(&m, None, &o).unwrap_err();
    assert!(e.to_string().starts_with("theta_i_deg"), "{e}");
    o.theta_i_deg = 120.0;
    assert!(matches!(plot(&m, None, &o), Err(PlotError::Angle { .. })));
    o.theta_i_deg = 0.0;
    o.theta_o_deg = Some(f32::INFINITY);
    assert!(matches!(
        plot(&m, None, &o),
        Err(PlotError::Angle {
            field: "theta_o_deg",
            ..
        })
    ));

    let mut o = opts(PlotKind::Azimuthal, 256, 256);
    o.lobe = LobeSel::Glint;
    let e = plot(&physical(), None, &o).unwrap_err();
    assert!(matches!(e, PlotError::Lobe { .. }), "{e}");
    assert!(e.to_string().contains("glint"), "{e}");
    // With an AFC material to compare, the physical side simply has no glint curve.
    let l = layout(&physical(), Some(&m), &o).unwrap();
    assert!(l.curve(Series::Glint, true).is_some());
    assert!(l.curve(Series::Glint, false).is_none());

    let mut o = opts(PlotKind::Dual, 256, 256);
    o.lobe = LobeSel::Tt;
    assert!(matches!(plot(&m, None, &o), Err(PlotError::Lobe { .. })));

    let mut p = colored();
    p.r.width = -1.0;
    let e = plot(&afc(p), None, &opts(PlotKind::Azimuthal, 256, 256)).unwrap_err();
    assert!(e.to_string().contains("material: r.width"), "{e}");
    let e = plot(&m, Some(&afc(p)), &opts(PlotKind::Longitudinal, 256, 256)).unwrap_err();
    assert!(e.to_string().contains("compare: r.width"), "{e}");
}

#[test]
fn heatmap_hottest_cell_of_tt_is_forward_on_its_cone() {
    // TT peaks at |φ| = π and θ_h = α_TT, i.e. θ_o = 2α_TT − θ_i.
    let mut p = colored();
    p.tt.shift = 10.0;
    let m = afc(p);
    for theta_i in [0.0f32, 20.0] {
        let mut o = opts(PlotKind::Heatmap, 1024, 768);
        o.lobe = LobeSel::Tt;
        o.theta_i_deg = theta_i;
        let l = layout(&m, None, &o).unwrap();
        let g = l.panels[0].grid.as_ref().unwrap();
        let (k, _) = g
            .values
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap();
        let (row, col) = (k / g.cols, k % g.cols);
        let phi = -180.0 + (col as f32 + 0.5) * 360.0 / g.cols as f32;
        let theta_o = 90.0 - (row as f32 + 0.5) * 180.0 / g.rows as f32;
        assert!(phi.abs() > 178.0, "φ = {phi}");
        let expect = 20.0 - theta_i;
        assert!(
            (theta_o - expect).abs() < 1.5,
            "θo = {theta_o}, expected {expect}"
        );
        assert_eq!(g.v_max, g.values[k]);
        assert!(l.colorbar.is_some());
    }
}

#[test]
fn dual_plot_shows_the_dual_tables() {
    let mut p = colored();
    p.r.color = Vec3::new(0.9, 0.6, 0.3);
    p.tt.color = Vec3::new(0.8, 0.4, 0.2);
    p.trt.color = Vec3::new(0.7, 0.5, 0.2);
    let mp = MultipleParams::default();
    let m = Material::Afc(AfcMaterial {
        single: p,
        multiple: Some(mp),
    });
    let l = layout(&m, None, &opts(PlotKind::Dual, 1024, 768)).unwrap();
    let d = DualAfc::new(&p, &mp, &TableCache::new());
    // Left panel: āf, āb, Ab per channel; right: Δb, σb in degrees.
    let left = &l.panels[0].curves;
    let right = &l.panels[1].curves;
    assert_eq!(left.len(), 9);
    assert_eq!(right.len(), 6);
    for theta in [-60.0f32, 0.0, 35.0] {
        let t = d.terms(theta.to_radians());
        let at = |c: &tress_plot::Curve| {
            c.points
                .iter()
                .find(|q| q[0] == theta)
                .map(|q| q[1])
                .unwrap()
        };
        assert_eq!(at(&left[0]), t.a_f.x); // āf red
        assert_eq!(at(&left[4]), t.a_b.y); // āb green
        assert!((at(&right[2]) - t.delta_b.z.to_degrees()).abs() < 1e-4); // Δb blue
    }
    // A neutral material has equal channels: one curve per term.
    let l = layout(
        &afc(AfcParams::default()),
        None,
        &opts(PlotKind::Dual, 1024, 768),
    )
    .unwrap();
    assert_eq!(l.panels[0].curves.len(), 3);
    assert!(l.panels[0]
        .curves
        .iter()
        .all(|c| c.series == Series::AllChannels));
}

#[test]
fn compare_curves_share_the_axes_and_are_dashed() {
    let m = afc(colored());
    let ph = physical();
    let o = opts(PlotKind::Azimuthal, 1024, 768);
    let alone = layout(&m, None, &o).unwrap();
    let both = layout(&m, Some(&ph), &o).unwrap();
    let cmp = both.curve(Series::Tt, true).unwrap();
    assert_eq!(cmp.style, tress_plot::LineStyle::Dashed);
    assert!(
        both.curve(Series::Glint, true).is_none(),
        "physical has no glint"
    );
    // The physical TT is forward scattering too.
    assert_eq!(cmp.peak().unwrap()[0].abs(), 180.0);
    // One set of axes holds both: the outer ring covers the larger of the two peaks.
    let Axes::Polar { r_max, .. } = both.panels[0].axes else {
        panic!()
    };
    let top = both.panels[0]
        .curves
        .iter()
        .filter_map(|c| c.peak())
        .map(|q| q[1])
        .fold(0.0f32, f32::max);
    assert!(r_max >= top && r_max < 1.5 * top, "{r_max} vs {top}");
    assert_eq!(
        alone.curve(Series::R, false).unwrap().points,
        both.curve(Series::R, false).unwrap().points
    );
    // Heat map compare: two panels with one color scale.
    let hm = layout(&m, Some(&ph), &opts(PlotKind::Heatmap, 640, 480)).unwrap();
    assert_eq!(hm.panels.len(), 2);
    let v0 = hm.panels[0].grid.as_ref().unwrap().v_max;
    assert_eq!(v0, hm.panels[1].grid.as_ref().unwrap().v_max);
}

#[test]
fn labels_only_use_glyphs_the_font_has() {
    for c in "θφαβāΔσ′−°±äöü".chars() {
        assert!(tress_plot::has_glyph(c), "{c}");
    }
}

#[test]
fn command_line_names_and_sizes_parse() {
    assert_eq!(tress_plot::parse_size("1024x768"), Ok((1024, 768)));
    assert_eq!(tress_plot::parse_size("256X256"), Ok((256, 256)));
    for bad in ["", "1024", "x768", "10x10", "axb", "1024x768x2", "99999x10"] {
        let e = tress_plot::parse_size(bad).unwrap_err();
        assert!(e.contains("size") || e.contains("plot size"), "{bad}: {e}");
    }
    for k in [
        PlotKind::Azimuthal,
        PlotKind::Longitudinal,
        PlotKind::Heatmap,
        PlotKind::Dual,
    ] {
        assert_eq!(PlotKind::from_name(k.name()), Some(k));
    }
    for l in [
        LobeSel::R,
        LobeSel::Tt,
        LobeSel::Trt,
        LobeSel::Glint,
        LobeSel::All,
    ] {
        assert_eq!(LobeSel::from_name(l.name()), Some(l));
    }
    assert_eq!(PlotKind::from_name("polar"), None);
}

/// Materials at the edges of the legal range: all must plot without panics or NaN geometry.
fn odd_materials() -> Vec<Material> {
    let mut zero = AfcParams::default();
    zero.r.intensity = 0.0;
    zero.tt.intensity = 0.0;
    zero.trt.intensity = 0.0;
    let mut sharp = colored();
    sharp.r.width = 0.0;
    sharp.tt.width = 0.0;
    sharp.tt.azimuthal_width = 0.0;
    sharp.glints.azimuthal_width = 0.0;
    let mut wild = colored();
    wild.r.color = Vec3::new(7.0, 0.0, 3.0);
    wild.trt.intensity = 50.0;
    wild.r.shift = 80.0;
    wild.trt.width = 60.0;
    wild.glints.angle_min = 60.0;
    wild.glints.angle_max = 20.0;
    let mut black = colored();
    black.tt.color = Vec3::ZERO;
    vec![afc(zero), afc(sharp), afc(wild), afc(black), physical()]
}

#[test]
fn every_kind_and_lobe_renders_or_refuses_cleanly() {
    let kinds = [
        PlotKind::Azimuthal,
        PlotKind::Longitudinal,
        PlotKind::Heatmap,
        PlotKind::Dual,
    ];
    let lobes = [
        LobeSel::R,
        LobeSel::Tt,
        LobeSel::Trt,
        LobeSel::Glint,
        LobeSel::All,
    ];
    let mats = odd_materials();
    let ph = physical();
    for m in &mats {
        for cmp in [None, Some(&ph)] {
            for kind in kinds {
                for lobe in lobes {
                    // Compare mode: the lobe-independent combinations only (the physical
                    // tables are costly; the lobes were exercised alone).
                    if cmp.is_some() && (lobe != LobeSel::All || kind == PlotKind::Dual) {
                        continue;
                    }
                    let mut o = opts(kind, 96, 80);
                    o.lobe = lobe;
                    o.theta_i_deg = 60.0;
                    o.show_sum = true;
                    match layout(m, cmp, &o) {
                        Ok(l) => {
                            for p in &l.panels {
                                for c in &p.curves {
                                    assert!(
                                        c.points
                                            .iter()
                                            .all(|q| q[0].is_finite() && q[1].is_finite()),
                                        "{kind:?} {lobe:?}: non-finite point in {}",
                                        c.label
                                    );
                                }
                                if let Axes::Polar { r_max, .. } = p.axes {
                                    assert!(r_max.is_finite() && r_max > 0.0);
                                }
                            }
                            let pm = tress_plot::render_layout(&l).unwrap();
                            assert_eq!((pm.width(), pm.height()), (96, 80));
                        }
                        Err(e) => {
                            let legit = matches!(e, PlotError::Lobe { .. });
                            assert!(legit, "{kind:?} {lobe:?}: unexpected {e}");
                        }
                    }
                }
            }
        }
    }
}
