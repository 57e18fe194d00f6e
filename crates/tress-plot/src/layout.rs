//! Plot geometry: what is drawn where. Curves are kept in data units (degrees and values) with
//! the data → pixel mapping of their axes, so tests can relate pixels to angles exactly.

use crate::source::{lobe_index, luminance, Source};
use crate::style::{dim, display_colors, Metrics};
use crate::Material;
use crate::{LobeSel, PlotError, PlotKind, PlotOptions, MAX_SIDE_PX, MIN_SIDE_PX};

/// A plotted quantity: a lobe, the sum of lobes, or a color channel (dual terms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Series {
    /// Primary highlight R.
    R,
    /// Transmission TT.
    Tt,
    /// Secondary highlight TRT minus glints (physical: TRT plus residual).
    Trt,
    /// Glints.
    Glint,
    /// Sum of the drawn lobes.
    Sum,
    /// Red channel.
    Red,
    /// Green channel.
    Green,
    /// Blue channel.
    Blue,
    /// Every channel at once (they coincide: a neutral material).
    AllChannels,
}

impl Series {
    /// The legend name of the series.
    pub fn label(self) -> &'static str {
        match self {
            Series::R => "R",
            Series::Tt => "TT",
            Series::Trt => "TRT",
            Series::Glint => "glints",
            Series::Sum => "sum",
            Series::Red => "red",
            Series::Green => "green",
            Series::Blue => "blue",
            Series::AllChannels => "r = g = b",
        }
    }
}

/// Line pattern of a curve or mark.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LineStyle {
    /// Continuous.
    Solid,
    /// Long dashes (compare material; second dual term).
    Dashed,
    /// Dots (third dual term; marks).
    Dotted,
}

/// Mapping between data coordinates and pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axes {
    /// Polar: a point (φ in degrees, r) lies at angle φ counter-clockwise from the +x
    /// (rightward) direction, at distance r / r_max · radius_px from the center.
    Polar {
        /// Pixel position of r = 0.
        center_px: [f32; 2],
        /// Pixel radius of the outer ring r = r_max.
        radius_px: f32,
        /// Data value at the outer ring.
        r_max: f32,
    },
    /// Cartesian: x grows rightward, y upward, within `rect_px` = [x0, y0, x1, y1] (pixels,
    /// y0 the top edge).
    Cartesian {
        /// Plot rectangle in pixels.
        rect_px: [f32; 4],
        /// Data x at the left and right edges.
        x_range: [f32; 2],
        /// Data y at the bottom and top edges.
        y_range: [f32; 2],
    },
}

impl Axes {
    /// Pixel position (x right, y down) of a data point.
    pub fn to_pixel(&self, p: [f32; 2]) -> [f32; 2] {
        match *self {
            Axes::Polar {
                center_px,
                radius_px,
                r_max,
            } => {
                let (s, c) = p[0].to_radians().sin_cos();
                let r = p[1] / r_max * radius_px;
                [center_px[0] + r * c, center_px[1] - r * s]
            }
            Axes::Cartesian {
                rect_px,
                x_range,
                y_range,
            } => {
                let tx = (p[0] - x_range[0]) / (x_range[1] - x_range[0]);
                let ty = (p[1] - y_range[0]) / (y_range[1] - y_range[0]);
                [
                    rect_px[0] + tx * (rect_px[2] - rect_px[0]),
                    rect_px[3] - ty * (rect_px[3] - rect_px[1]),
                ]
            }
        }
    }

    /// Data point at a pixel position (the inverse of [`Axes::to_pixel`]); polar angles come
    /// back in (−180°, 180°].
    pub fn from_pixel(&self, px: [f32; 2]) -> [f32; 2] {
        match *self {
            Axes::Polar {
                center_px,
                radius_px,
                r_max,
            } => {
                let dx = px[0] - center_px[0];
                let dy = center_px[1] - px[1];
                [dy.atan2(dx).to_degrees(), dx.hypot(dy) / radius_px * r_max]
            }
            Axes::Cartesian {
                rect_px,
                x_range,
                y_range,
            } => {
                let tx = (px[0] - rect_px[0]) / (rect_px[2] - rect_px[0]);
                let ty = (rect_px[3] - px[1]) / (rect_px[3] - rect_px[1]);
                [
                    x_range[0] + tx * (x_range[1] - x_range[0]),
                    y_range[0] + ty * (y_range[1] - y_range[0]),
                ]
            }
        }
    }
}

/// One drawn curve: points in data units of its panel's axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// What the curve shows.
    pub series: Series,
    /// Whether it belongs to the compare material.
    pub compare: bool,
    /// Legend text.
    pub label: String,
    /// Stroke color (sRGB).
    pub color: [u8; 3],
    /// Line pattern.
    pub style: LineStyle,
    /// Points (polar: [φ deg, value]; cartesian: [x, y] in axis units).
    pub points: Vec<[f32; 2]>,
}

impl Curve {
    /// The point with the largest value (y or r): a lobe's peak.
    pub fn peak(&self) -> Option<[f32; 2]> {
        self.points
            .iter()
            .copied()
            .fold(None, |best: Option<[f32; 2]>, p| match best {
                Some(b) if b[1] >= p[1] => Some(b),
                _ => Some(p),
            })
    }
}

/// An annotation in data units.
#[derive(Clone, Debug, PartialEq)]
pub enum Mark {
    /// A vertical line at data x (a lobe's shift).
    VLine {
        /// Data x.
        x: f32,
        /// Color (sRGB).
        color: [u8; 3],
        /// Line pattern.
        style: LineStyle,
    },
    /// A horizontal bar from x0 to x1 at height y with end ticks (a lobe's width ±β).
    HBar {
        /// Left end (data x).
        x0: f32,
        /// Right end (data x).
        x1: f32,
        /// Height (data y).
        y: f32,
        /// Color (sRGB).
        color: [u8; 3],
        /// Line pattern.
        style: LineStyle,
        /// Stacking lane: bars of several lobes at one height are drawn a few pixels apart.
        lane: u8,
    },
    /// A polar ray from the center to the outer ring at angle φ (degrees): a glint angle.
    Ray {
        /// Angle (degrees).
        phi_deg: f32,
        /// Color (sRGB).
        color: [u8; 3],
    },
}

/// A color-mapped image filling a cartesian panel's rectangle.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Cells across.
    pub cols: usize,
    /// Cells down.
    pub rows: usize,
    /// Values, row-major, row 0 at the top (largest y).
    pub values: Vec<f32>,
    /// Value mapped to the top of the color map.
    pub v_max: f32,
}

/// One set of axes with its contents.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Data → pixel mapping.
    pub axes: Axes,
    /// Panel caption (drawn above it in docs mode).
    pub caption: String,
    /// X axis label (cartesian) or radial label (polar).
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// X (or polar angle) tick positions in data units.
    pub x_ticks: Vec<f32>,
    /// Y (or polar ring) tick positions in data units.
    pub y_ticks: Vec<f32>,
    /// Curves, drawn in order.
    pub curves: Vec<Curve>,
    /// Annotations, drawn under the curves.
    pub marks: Vec<Mark>,
    /// Heat-map image, drawn first.
    pub grid: Option<Grid>,
}

/// One legend line.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    /// Text.
    pub label: String,
    /// Sample color (sRGB).
    pub color: [u8; 3],
    /// Sample line pattern.
    pub style: LineStyle,
    /// Whether the entry also appears in a swatch's one-row legend.
    pub in_swatch: bool,
}

/// A vertical color bar for heat maps.
#[derive(Clone, Debug, PartialEq)]
pub struct ColorBar {
    /// Pixel rectangle [x0, y0, x1, y1].
    pub rect_px: [f32; 4],
    /// Value at the top.
    pub v_max: f32,
    /// Caption.
    pub label: String,
}

/// Everything a plot draws, before rasterization.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Whether this is a swatch (minimal labels) rather than a docs plot.
    pub swatch: bool,
    /// Title (docs mode).
    pub title: String,
    /// Panels, usually one.
    pub panels: Vec<Panel>,
    /// Legend lines.
    pub legend: Vec<LegendEntry>,
    /// Heat-map color bar.
    pub colorbar: Option<ColorBar>,
}

impl Layout {
    /// The first curve of `series` (of the compare material if `compare`), if drawn.
    pub fn curve(&self, series: Series, compare: bool) -> Option<&Curve> {
        self.panels
            .iter()
            .flat_map(|p| p.curves.iter())
            .find(|c| c.series == series && c.compare == compare)
    }
}

fn check_angle(field: &'static str, value: f32) -> Result<(), PlotError> {
    if value.is_finite() && (-90.0..=90.0).contains(&value) {
        Ok(())
    } else {
        Err(PlotError::Angle { field, value })
    }
}

/// Computes what the plot draws and where, validating the options and materials.
pub fn layout(
    material: &Material,
    compare: Option<&Material>,
    opts: &PlotOptions,
) -> Result<Layout, PlotError> {
    let sides = MIN_SIDE_PX..=MAX_SIDE_PX;
    if !sides.contains(&opts.width) || !sides.contains(&opts.height) {
        return Err(PlotError::Size {
            width: opts.width,
            height: opts.height,
        });
    }
    check_angle("theta_i_deg", opts.theta_i_deg)?;
    if let Some(o) = opts.theta_o_deg {
        check_angle("theta_o_deg", o)?;
    }
    let main = Source::new(material, "material")?;
    let cmp = compare.map(|m| Source::new(m, "compare")).transpose()?;
    let series = selected(&main, cmp.as_ref(), opts)?;
    let metrics = Metrics::new(opts.width, opts.height);
    let frame = Frame::new(opts, &metrics, opts.kind == PlotKind::Heatmap);
    match opts.kind {
        PlotKind::Azimuthal => Ok(azimuthal(&main, cmp.as_ref(), &series, opts, &frame)),
        PlotKind::Longitudinal => Ok(longitudinal(&main, cmp.as_ref(), &series, opts, &frame)),
        PlotKind::Heatmap => Ok(heatmap(&main, cmp.as_ref(), opts, &frame)),
        PlotKind::Dual => crate::dualplot::layout(material, compare, opts, &frame),
    }
}

/// The lobe series a curve plot draws, checked against what the models have.
fn selected(
    main: &Source,
    cmp: Option<&Source>,
    opts: &PlotOptions,
) -> Result<Vec<Series>, PlotError> {
    let refuse = |reason: &str| PlotError::Lobe {
        lobe: opts.lobe,
        kind: opts.kind,
        reason: reason.to_string(),
    };
    let wanted = match opts.lobe {
        LobeSel::R => Series::R,
        LobeSel::Tt => Series::Tt,
        LobeSel::Trt => Series::Trt,
        LobeSel::Glint => Series::Glint,
        LobeSel::All => return Ok(main.series().to_vec()),
    };
    if opts.kind == PlotKind::Dual {
        return Err(refuse(
            "the dual-scattering plot shows whole-fiber terms; use `all`",
        ));
    }
    let has = |s: &Source| s.series().contains(&wanted);
    if !has(main) && cmp.is_none_or(|c| !has(c)) {
        return Err(refuse(
            "the physical model has no separate glint lobe (its caustics are part of TRT)",
        ));
    }
    Ok(vec![wanted])
}

/// The pixel regions of a plot: title band, plot area, legend column.
pub(crate) struct Frame {
    pub m: Metrics,
    /// Plot area [x0, y0, x1, y1] (pixels), before axis labels are inset.
    pub area: [f32; 4],
}

impl Frame {
    fn new(opts: &PlotOptions, m: &Metrics, colorbar: bool) -> Self {
        let (w, h) = (opts.width as f32, opts.height as f32);
        if m.docs {
            let top = 2.6 * m.title_px;
            let right_w = if colorbar { 110.0 * m.s } else { 210.0 * m.s };
            let area = [0.0, top, w - right_w, h];
            Frame { m: *m, area }
        } else {
            let row = m.label_px * 1.5;
            Frame {
                m: *m,
                area: [0.0, 0.0, w, h - row],
            }
        }
    }

    /// The inner rectangle of a cartesian panel in `area`, leaving room for tick labels.
    pub(crate) fn cartesian_rect(&self, area: [f32; 4]) -> [f32; 4] {
        let m = &self.m;
        if m.docs {
            [
                area[0] + 5.0 * m.tick_px,
                area[1] + 1.5 * m.label_px,
                area[2] - 1.5 * m.tick_px,
                area[3] - 3.8 * m.label_px,
            ]
        } else {
            let pad = (m.curve_px * 3.0).max(4.0);
            [
                area[0] + pad,
                area[1] + pad,
                area[2] - pad,
                area[3] - pad * 0.5,
            ]
        }
    }
}

/// Prefix for a compare-mode legend: "R (AFC)" etc.
fn legend_name(series: Series, src: &Source, with_model: bool, extra: &str) -> String {
    let base = match series {
        Series::Trt if src.afc().is_some() => "TRT − glints",
        Series::Trt => "TRT + residual",
        s => s.label(),
    };
    let mut s = base.to_string();
    if !extra.is_empty() {
        s.push(' ');
        s.push_str(extra);
    }
    if with_model {
        s.push_str(&format!(" ({})", src.model_name()));
    }
    s
}

/// An angle for a title: whole degrees unless fractional, never "-0".
pub(crate) fn fmt_deg(v: f32) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
    .replace('-', "−")
}

/// A "nice" tick step (1, 2, 2.5 or 5 times a power of ten) giving about `target` ticks.
pub(crate) fn nice_step(range: f32, target: f32) -> f32 {
    if !(range.is_finite() && range > 0.0) {
        return 1.0;
    }
    let raw = range / target;
    let p = 10f32.powf(raw.log10().floor());
    let f = raw / p;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * p
}

/// Ticks k·step in [lo, hi].
pub(crate) fn ticks(lo: f32, hi: f32, step: f32) -> Vec<f32> {
    let k0 = (lo / step).ceil() as i64;
    let k1 = (hi / step + 1e-4).floor() as i64;
    (k0..=k1).map(|k| k as f32 * step).collect()
}

/// Sample angles in [−180°, 180°] every `step` degrees plus the given exact extra angles.
fn phi_samples(step: f32, extra: &[f32]) -> Vec<f32> {
    let n = (360.0 / step).round() as i32;
    let mut v: Vec<f32> = (0..=n).map(|k| -180.0 + k as f32 * step).collect();
    v.extend(
        extra
            .iter()
            .copied()
            .filter(|a| (-180.0..=180.0).contains(a)),
    );
    v.sort_by(f32::total_cmp);
    v.dedup();
    v
}

fn azimuthal(
    main: &Source,
    cmp: Option<&Source>,
    series: &[Series],
    opts: &PlotOptions,
    f: &Frame,
) -> Layout {
    let ti = opts.theta_i_deg.to_radians();
    let theta_o_deg = opts.effective_theta_o_deg();
    let to = theta_o_deg.to_radians();
    let glint_deg = main
        .glint_angle_deg(opts.strand)
        .or_else(|| cmp.and_then(|c| c.glint_angle_deg(opts.strand)));
    let extra: Vec<f32> = match glint_deg {
        Some(g) => vec![g, -g, 0.0],
        None => vec![0.0],
    };
    let phis = phi_samples(0.25, &extra);

    let mut curves = Vec::new();
    let mut marks = Vec::new();
    let mut legend = Vec::new();
    let sources: Vec<(&Source, bool)> = std::iter::once((main, false))
        .chain(cmp.map(|c| (c, true)))
        .collect();
    for &(src, is_cmp) in &sources {
        let style = if is_cmp {
            LineStyle::Dashed
        } else {
            LineStyle::Solid
        };
        let drawn: Vec<Series> = series
            .iter()
            .copied()
            .filter(|s| src.series().contains(s))
            .collect();
        // RGB samples per lobe, then the luminance curve.
        let samples: Vec<[tress_shading::Rgb; 4]> = phis
            .iter()
            .map(|p| src.eval(ti, to, p.to_radians(), opts.strand))
            .collect();
        let mut with_sum = drawn.clone();
        if opts.show_sum && drawn.len() > 1 {
            with_sum.push(Series::Sum);
        }
        let colors = display_colors(
            &with_sum
                .iter()
                .map(|&s| (s, src.lobe_color(s, ti)))
                .collect::<Vec<_>>(),
        );
        for (&s, &color) in with_sum.iter().zip(&colors) {
            let points: Vec<[f32; 2]> = phis
                .iter()
                .zip(&samples)
                .map(|(&p, smp)| {
                    let v = match lobe_index(s) {
                        Some(i) => luminance(smp[i]),
                        None => drawn
                            .iter()
                            .filter_map(|&d| lobe_index(d))
                            .map(|i| luminance(smp[i]))
                            .sum(),
                    };
                    [p, v]
                })
                .collect();
            let extra = match (s, src.glint_angle_deg(opts.strand)) {
                (Series::Glint, Some(g)) => format!("G = ±{g:.1}°"),
                _ => String::new(),
            };
            let label = legend_name(s, src, cmp.is_some(), &extra);
            if s == Series::Glint && !is_cmp {
                if let Some(gd) = src.glint_angle_deg(opts.strand) {
                    for phi_deg in [gd, -gd] {
                        marks.push(Mark::Ray {
                            phi_deg,
                            color: dim(color),
                        });
                    }
                }
            }
            legend.push(LegendEntry {
                label: label.clone(),
                color,
                style,
                in_swatch: !is_cmp,
            });
            curves.push(Curve {
                series: s,
                compare: is_cmp,
                label,
                color,
                style,
                points,
            });
        }
    }
    let vmax = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p[1]))
        .fold(0.0f32, f32::max);
    let (r_max, rings) = if vmax > 0.0 && vmax.is_finite() {
        let step = nice_step(vmax, 4.0);
        let r_max = (vmax / step - 1e-4).ceil().max(1.0) * step;
        (r_max, ticks(step, r_max, step))
    } else {
        (1.0, vec![0.25, 0.5, 0.75, 1.0])
    };
    let m = &f.m;
    let a = f.area;
    let label_room = if m.docs { 3.2 * m.tick_px } else { 2.0 };
    let radius = (0.5 * (a[2] - a[0]).min(a[3] - a[1]) - label_room).max(4.0);
    let center = [0.5 * (a[0] + a[2]), 0.5 * (a[1] + a[3])];
    let panel = Panel {
        axes: Axes::Polar {
            center_px: center,
            radius_px: radius,
            r_max,
        },
        caption: String::new(),
        x_label: "P (luminance)".into(),
        y_label: String::new(),
        x_ticks: ticks(-150.0, 180.0, 30.0),
        y_ticks: rings,
        curves,
        marks,
        grid: None,
    };
    Layout {
        width: opts.width,
        height: opts.height,
        swatch: !m.docs,
        title: format!(
            "Azimuthal P(φ) per lobe   θi = {}°, θo = {}°",
            fmt_deg(opts.theta_i_deg),
            fmt_deg(theta_o_deg)
        ),
        panels: vec![panel],
        legend,
        colorbar: None,
    }
}

/// The x range of the longitudinal plot: ±45°, ±60° or ±90°, the first that holds every lobe
/// to 2.5 widths, so that widening one lobe within a step leaves the others' pixels in place.
fn longitudinal_range(main: &Source, cmp: Option<&Source>) -> f32 {
    let reach = |s: &Source| {
        s.afc().map_or(0.0, |p| {
            [
                (p.r.shift, p.r.width),
                (p.tt.shift, p.tt.width),
                (p.trt.shift, p.trt.width),
            ]
            .iter()
            .map(|&(a, b)| a.abs() + 2.5 * b)
            .fold(0.0, f32::max)
        })
    };
    let r = reach(main).max(cmp.map_or(0.0, reach));
    if r <= 45.0 {
        45.0
    } else if r <= 60.0 {
        60.0
    } else {
        90.0
    }
}

/// The shift and width (degrees) of an AFC lobe series.
fn afc_shape(p: &tress_shading::afc::AfcParams, s: Series) -> Option<(f32, f32)> {
    match s {
        Series::R => Some((p.r.shift, p.r.width)),
        Series::Tt => Some((p.tt.shift, p.tt.width)),
        Series::Trt | Series::Glint => Some((p.trt.shift, p.trt.width)),
        _ => None,
    }
}

fn longitudinal(
    main: &Source,
    cmp: Option<&Source>,
    series: &[Series],
    opts: &PlotOptions,
    f: &Frame,
) -> Layout {
    let half = longitudinal_range(main, cmp);
    let step = 0.1f32;
    let mut curves = Vec::new();
    let mut marks = Vec::new();
    let mut legend = Vec::new();
    let sources: Vec<(&Source, bool)> = std::iter::once((main, false))
        .chain(cmp.map(|c| (c, true)))
        .collect();
    let ti = opts.theta_i_deg.to_radians();
    for &(src, is_cmp) in &sources {
        let style = if is_cmp {
            LineStyle::Dashed
        } else {
            LineStyle::Solid
        };
        // Glints share TRT's longitudinal shape: drawn only when asked for alone.
        let drawn: Vec<Series> = series
            .iter()
            .copied()
            .filter(|s| src.series().contains(s))
            .filter(|&s| !(s == Series::Glint && series.len() > 1))
            .collect();
        let colors = display_colors(
            &drawn
                .iter()
                .map(|&s| (s, src.lobe_color(s, ti)))
                .collect::<Vec<_>>(),
        );
        let profiles = if src.afc().is_none() {
            physical_profiles(src, ti, half)
        } else {
            Vec::new()
        };
        for (&s, &color) in drawn.iter().zip(&colors) {
            let (points, shape) = match src.afc() {
                Some(p) => {
                    let (a, b) = afc_shape(p, s).unwrap_or((0.0, 1.0));
                    let shape = tress_shading::afc::LongShape::from_deg(a, b);
                    let mut xs: Vec<f32> = (0..=((2.0 * half / step).round() as i32))
                        .map(|k| -half + k as f32 * step)
                        .collect();
                    if a.abs() <= half {
                        xs.push(a);
                        xs.sort_by(f32::total_cmp);
                        xs.dedup();
                    }
                    let pts = xs
                        .into_iter()
                        .map(|x| [x, shape.eval(x.to_radians())])
                        .collect();
                    (pts, (a, b))
                }
                None => physical_longitudinal(&profiles, s),
            };
            let y_bar = (-0.5f32).exp();
            marks.push(Mark::VLine {
                x: shape.0,
                color: dim(color),
                style: LineStyle::Dotted,
            });
            let lane = marks.len() as u8 / 2;
            marks.push(Mark::HBar {
                x0: shape.0 - shape.1,
                x1: shape.0 + shape.1,
                y: y_bar,
                color: dim(color),
                style,
                lane,
            });
            let extra = format!("α {:+.1}°  β {:.1}°", shape.0, shape.1).replace('-', "−");
            let label = legend_name(s, src, cmp.is_some(), &extra);
            legend.push(LegendEntry {
                label: label.clone(),
                color,
                style,
                in_swatch: !is_cmp,
            });
            curves.push(Curve {
                series: s,
                compare: is_cmp,
                label,
                color,
                style,
                points,
            });
        }
    }
    let rect = f.cartesian_rect(f.area);
    let xstep = if half > 60.0 { 30.0 } else { 15.0 };
    let panel = Panel {
        axes: Axes::Cartesian {
            rect_px: rect,
            x_range: [-half, half],
            y_range: [0.0, 1.08],
        },
        caption: String::new(),
        x_label: "θh (degrees)".into(),
        y_label: "M′ (unit height)".into(),
        x_ticks: ticks(-half, half, xstep),
        y_ticks: ticks(0.0, 1.0, 0.25),
        curves,
        marks,
        grid: None,
    };
    Layout {
        width: opts.width,
        height: opts.height,
        swatch: !f.m.docs,
        title: if cmp.is_some() {
            format!(
                "Longitudinal M′(θh): shift α (dotted), width ±β (bar)   physical at θi = {:.0}°",
                opts.theta_i_deg
            )
        } else {
            "Longitudinal M′(θh): shift α (dotted), width ±β (bar)".into()
        },
        panels: vec![panel],
        legend,
        colorbar: None,
    }
}

/// The physical lobes' longitudinal profiles: each lobe's P integrated over φ (h-averaged)
/// against θ_h at fixed θ_i, one evaluation per (θ_h, φ) for all lobes at once.
fn physical_profiles(src: &Source, ti: f32, half: f32) -> Vec<(f32, [f32; 4])> {
    // Physical lobes are at least a few degrees wide: 0.75° steps and 32 azimuths suffice.
    let step = 0.75f32;
    let n_phi = 32;
    let n = (2.0 * half / step).round() as i32;
    let mut out = Vec::new();
    for k in 0..=n {
        let th = -half + k as f32 * step;
        let to = 2.0 * th.to_radians() - ti;
        if to.abs() > std::f32::consts::FRAC_PI_2 {
            continue;
        }
        let mut acc = [0.0f32; 4];
        for j in 0..n_phi {
            let phi =
                -std::f32::consts::PI + (j as f32 + 0.5) * (std::f32::consts::TAU / n_phi as f32);
            let e = src.eval(ti, to, phi, 0);
            for (a, v) in acc.iter_mut().zip(e) {
                *a += luminance(v);
            }
        }
        out.push((th, acc));
    }
    out
}

/// One physical lobe's profile scaled to unit height, with its mean and standard deviation
/// (degrees): the physical counterparts of an AFC lobe's shift and width.
fn physical_longitudinal(profiles: &[(f32, [f32; 4])], s: Series) -> (Vec<[f32; 2]>, (f32, f32)) {
    let Some(i) = lobe_index(s) else {
        return (Vec::new(), (0.0, 0.0));
    };
    let mut pts: Vec<[f32; 2]> = profiles.iter().map(|(th, v)| [*th, v[i]]).collect();
    let peak = pts.iter().map(|p| p[1]).fold(0.0f32, f32::max);
    if peak > 0.0 {
        for p in &mut pts {
            p[1] /= peak;
        }
    }
    let w: f32 = pts.iter().map(|p| p[1]).sum();
    let (mean, sd) = if w > 0.0 {
        let mean = pts.iter().map(|p| p[0] * p[1]).sum::<f32>() / w;
        let var = pts
            .iter()
            .map(|p| (p[0] - mean).powi(2) * p[1])
            .sum::<f32>()
            / w;
        (mean, var.sqrt())
    } else {
        (0.0, 0.0)
    };
    (pts, (mean, sd))
}

fn heatmap(main: &Source, cmp: Option<&Source>, opts: &PlotOptions, f: &Frame) -> Layout {
    let ti = opts.theta_i_deg.to_radians();
    let sources: Vec<(&Source, bool)> = std::iter::once((main, false))
        .chain(cmp.map(|c| (c, true)))
        .collect();
    let n_panels = sources.len() as f32;
    let a = f.area;
    let pw = (a[2] - a[0]) / n_panels;
    let mut panels = Vec::new();
    let mut v_max = 0.0f32;
    for (k, &(src, _)) in sources.iter().enumerate() {
        let area = [
            a[0] + k as f32 * pw,
            a[1],
            a[0] + (k as f32 + 1.0) * pw,
            a[3],
        ];
        let rect = f.cartesian_rect(area);
        // Cells are interpolated when drawn, so the grid need not match the pixels; the
        // physical model (an average over h per cell) gets a coarser one.
        let (max_c, max_r) = if src.afc().is_some() {
            (240, 120)
        } else {
            (120, 90)
        };
        let cols = ((rect[2] - rect[0]).round() as usize).clamp(8, max_c);
        let rows = ((rect[3] - rect[1]).round() as usize).clamp(8, max_r);
        let lobes: Vec<usize> = match opts.lobe {
            LobeSel::All => vec![0, 1, 2, 3],
            LobeSel::R => vec![0],
            LobeSel::Tt => vec![1],
            LobeSel::Trt => vec![2],
            LobeSel::Glint => vec![3],
        };
        let mut values = Vec::with_capacity(cols * rows);
        for r in 0..rows {
            // Row 0 is the top: θ_o = +90°.
            let theta_o = 90.0 - (r as f32 + 0.5) * (180.0 / rows as f32);
            for c in 0..cols {
                let phi = -180.0 + (c as f32 + 0.5) * (360.0 / cols as f32);
                let s = src.eval(ti, theta_o.to_radians(), phi.to_radians(), opts.strand);
                let v: f32 = lobes.iter().map(|&i| luminance(s[i])).sum();
                values.push(v);
            }
        }
        v_max = values.iter().copied().fold(v_max, f32::max);
        let which = match opts.lobe {
            LobeSel::All => "total".to_string(),
            l => legend_name(
                match l {
                    LobeSel::R => Series::R,
                    LobeSel::Tt => Series::Tt,
                    LobeSel::Trt => Series::Trt,
                    _ => Series::Glint,
                },
                src,
                false,
                "",
            ),
        };
        panels.push(Panel {
            axes: Axes::Cartesian {
                rect_px: rect,
                x_range: [-180.0, 180.0],
                y_range: [-90.0, 90.0],
            },
            caption: format!("{} — {which}", src.model_name()),
            x_label: "φ (degrees)".into(),
            y_label: "θo (degrees)".into(),
            x_ticks: ticks(
                -180.0,
                180.0,
                if f.m.docs && pw > 600.0 { 45.0 } else { 90.0 },
            ),
            y_ticks: ticks(-90.0, 90.0, 45.0),
            curves: Vec::new(),
            marks: Vec::new(),
            grid: Some(Grid {
                cols,
                rows,
                values,
                v_max: 0.0,
            }),
        });
    }
    if !(v_max > 0.0 && v_max.is_finite()) {
        v_max = 1.0;
    }
    for p in &mut panels {
        if let Some(g) = &mut p.grid {
            g.v_max = v_max;
        }
    }
    let colorbar = if f.m.docs {
        let m = &f.m;
        let r0 = panels[0].axes;
        let (y0, y1) = match r0 {
            Axes::Cartesian { rect_px, .. } => (rect_px[1], rect_px[3]),
            Axes::Polar { .. } => (a[1], a[3]),
        };
        Some(ColorBar {
            rect_px: [a[2] + 14.0 * m.s, y0, a[2] + 34.0 * m.s, y1],
            v_max,
            label: "P (luminance)".into(),
        })
    } else {
        None
    };
    Layout {
        width: opts.width,
        height: opts.height,
        swatch: !f.m.docs,
        title: format!("P over (φ, θo) at θi = {:.0}°", opts.theta_i_deg),
        panels,
        legend: Vec::new(),
        colorbar,
    }
}
