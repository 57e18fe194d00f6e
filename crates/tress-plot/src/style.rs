//! Colors and sizes: the plot palette, lobe display colors, the heat-map color map.

use crate::layout::Series;
use glam::Vec3;
use tress_shading::Rgb;

/// Background of every plot (sRGB): dark, so white and colored lobes both show.
pub(crate) const BACKGROUND: [u8; 3] = [30, 30, 34];
/// Axis lines and frames.
pub(crate) const AXIS: [u8; 3] = [150, 150, 160];
/// Grid lines (polar rings and spokes, cartesian ticks).
pub(crate) const GRID: [u8; 3] = [62, 62, 70];
/// Text.
pub(crate) const TEXT: [u8; 3] = [215, 215, 222];
/// Secondary text (tick labels).
pub(crate) const TEXT_DIM: [u8; 3] = [165, 165, 175];

/// The key hue of a series (sRGB), used when the material's own lobe color cannot be told from
/// the background or from another lobe's (white by default, or two lobes of one hair color).
pub fn lobe_key_color(s: Series) -> [u8; 3] {
    match s {
        Series::R => [240, 96, 64],
        Series::Tt => [86, 204, 120],
        Series::Trt => [92, 156, 255],
        Series::Glint => [250, 212, 64],
        Series::Sum => [200, 200, 206],
        Series::Red => [240, 80, 72],
        Series::Green => [80, 210, 100],
        Series::Blue => [90, 140, 255],
        Series::AllChannels => [225, 225, 230],
    }
}

fn srgb_encode(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear color scaled to max channel 1 and encoded as sRGB bytes (hue only, no intensity);
/// `None` for black or non-finite colors.
pub(crate) fn hue_srgb(c: Rgb) -> Option<[u8; 3]> {
    let m = c.max_element();
    if !(m.is_finite() && m > 0.0) || c.min_element() < 0.0 {
        return None;
    }
    let n = c / m;
    let b = |v: f32| (srgb_encode(v) * 255.0 + 0.5) as u8;
    Some([b(n.x), b(n.y), b(n.z)])
}

fn saturation(c: [u8; 3]) -> f32 {
    let mx = *c.iter().max().unwrap_or(&0) as f32;
    let mn = *c.iter().min().unwrap_or(&0) as f32;
    if mx <= 0.0 {
        0.0
    } else {
        (mx - mn) / mx
    }
}

fn distance(a: [u8; 3], b: [u8; 3]) -> f32 {
    let d: Vec3 = Vec3::new(
        f32::from(a[0]) - f32::from(b[0]),
        f32::from(a[1]) - f32::from(b[1]),
        f32::from(a[2]) - f32::from(b[2]),
    );
    d.length()
}

/// Display colors for a list of series with their material colors: the material hue when it
/// is colorful and distinct from the earlier ones, else the series' key hue.
pub(crate) fn display_colors(series: &[(Series, Option<Rgb>)]) -> Vec<[u8; 3]> {
    let mut out: Vec<[u8; 3]> = Vec::with_capacity(series.len());
    for &(s, c) in series {
        let chosen = c
            .and_then(hue_srgb)
            .filter(|h| saturation(*h) >= 0.25 && out.iter().all(|o| distance(*o, *h) > 60.0));
        out.push(chosen.unwrap_or_else(|| lobe_key_color(s)));
    }
    out
}

/// A mark's color: the curve color mixed halfway toward the background, so marks never pass
/// for curve pixels and stay quieter than the curves.
pub(crate) fn dim(c: [u8; 3]) -> [u8; 3] {
    let m = |k: usize| ((u16::from(c[k]) * 11 + u16::from(BACKGROUND[k]) * 9) / 20) as u8;
    [m(0), m(1), m(2)]
}

/// Viridis anchors (sRGB), evenly spaced over [0, 1].
const VIRIDIS: [[u8; 3]; 10] = [
    [68, 1, 84],
    [72, 40, 120],
    [62, 73, 137],
    [49, 104, 142],
    [38, 130, 142],
    [31, 158, 137],
    [53, 183, 121],
    [110, 206, 88],
    [181, 222, 43],
    [253, 231, 37],
];

/// The heat-map color map (viridis-like, sRGB) at t ∈ [0, 1] (clamped; NaN maps to 0).
pub fn colormap(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |k: usize| (f32::from(a[k]) * (1.0 - f) + f32::from(b[k]) * f + 0.5) as u8;
    [mix(0), mix(1), mix(2)]
}

/// Sizes that scale with the image: fonts, strokes, margins.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Metrics {
    /// Whether the full decoration (title, tick labels, legend) is drawn.
    pub docs: bool,
    /// Scale relative to a 1024×768 plot.
    pub s: f32,
    pub title_px: f32,
    pub label_px: f32,
    pub tick_px: f32,
    pub curve_px: f32,
}

impl Metrics {
    pub(crate) fn new(width: u32, height: u32) -> Self {
        let s = (width as f32 / 1024.0).min(height as f32 / 768.0);
        let docs = width >= 480 && height >= 360;
        if docs {
            let s = s.max(0.5);
            Metrics {
                docs,
                s,
                title_px: (20.0 * s).max(12.0),
                label_px: (15.0 * s).max(10.0),
                tick_px: (13.0 * s).max(9.0),
                curve_px: (2.5 * s).max(1.5),
            }
        } else {
            let m = width.min(height) as f32;
            Metrics {
                docs,
                s,
                title_px: 0.0,
                label_px: (m / 22.0).clamp(7.0, 12.0),
                tick_px: (m / 26.0).clamp(6.0, 10.0),
                curve_px: (m / 110.0).clamp(1.2, 2.5),
            }
        }
    }
}
