//! Plots of hair shading functions, drawn with tiny-skia into pixmaps and PNGs.
//!
//! ```text
//! Material ──source──▶ per-lobe P / M' samples ──layout──▶ Layout (curves in data units,
//!                                                           axes, marks) ──render──▶ Pixmap / PNG
//! ```
//!
//! - [`PlotKind::Azimuthal`]: polar plot of each lobe's P(φ) at a chosen θ_i/θ_o (R, TT,
//!   TRT−glints, glints for one strand's glint angle ±G), optionally their sum.
//! - [`PlotKind::Longitudinal`]: each lobe's unit-height M'(θ_h) with its shift and width marked.
//! - [`PlotKind::Heatmap`]: P over (φ, θ_o) for a chosen θ_i, one lobe or the total, color bar.
//! - [`PlotKind::Dual`]: dual-scattering terms ā_f, ā_b, A_b, Δ_b, σ_b over θ, per channel.
//! - A `compare` material is drawn on the same axes (dashed curves, or a second heat map panel):
//!   the seed's step 140, matching an AFC material to the physical model averaged over h.
//!
//! [`layout`] exposes the plot geometry (curve points in data units and the data → pixel
//! mapping), so tests and the editor can relate pixels to angles. Output is deterministic: the
//! same inputs give byte-identical PNGs. Below 480×360 a plot is a swatch (no text but a
//! one-row legend of lobe names); from 480×360 up it carries a title, axes, tick labels and a
//! legend.

mod dualplot;
mod layout;
mod render;
mod source;
mod style;
mod text;

pub use layout::{
    layout, Axes, ColorBar, Curve, Grid, Layout, LegendEntry, LineStyle, Mark, Panel, Series,
};
pub use style::{colormap, lobe_key_color};
pub use text::has_glyph;

use std::fmt;

pub use tress_shading::material::Material;
use tress_shading::ParamError;

/// Which plot to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlotKind {
    /// Polar plot of each lobe's P over the relative azimuth φ.
    Azimuthal,
    /// Unit-height longitudinal functions M'(θ_h) with shift and width marks.
    Longitudinal,
    /// P over (φ, θ_o) for a fixed θ_i, as a color-mapped image with a color bar.
    Heatmap,
    /// Dual-scattering terms over the inclination θ, per color channel.
    Dual,
}

impl PlotKind {
    /// The lowercase name used on the command line (`azimuthal`, `longitudinal`, ...).
    pub fn name(self) -> &'static str {
        match self {
            PlotKind::Azimuthal => "azimuthal",
            PlotKind::Longitudinal => "longitudinal",
            PlotKind::Heatmap => "heatmap",
            PlotKind::Dual => "dual",
        }
    }

    /// Parses a command-line name (the inverse of [`PlotKind::name`]).
    pub fn from_name(s: &str) -> Option<Self> {
        [
            PlotKind::Azimuthal,
            PlotKind::Longitudinal,
            PlotKind::Heatmap,
            PlotKind::Dual,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }
}

/// Which lobe(s) to plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LobeSel {
    /// The primary highlight R.
    R,
    /// The transmission TT.
    Tt,
    /// The secondary highlight TRT minus glints (for the physical model: TRT plus the residual).
    Trt,
    /// The glints (AFC only).
    Glint,
    /// Every lobe (curves), or the total P (heat map).
    All,
}

impl LobeSel {
    /// The lowercase name used on the command line (`r`, `tt`, `trt`, `glint`, `all`).
    pub fn name(self) -> &'static str {
        match self {
            LobeSel::R => "r",
            LobeSel::Tt => "tt",
            LobeSel::Trt => "trt",
            LobeSel::Glint => "glint",
            LobeSel::All => "all",
        }
    }

    /// Parses a command-line name (the inverse of [`LobeSel::name`]).
    pub fn from_name(s: &str) -> Option<Self> {
        [
            LobeSel::R,
            LobeSel::Tt,
            LobeSel::Trt,
            LobeSel::Glint,
            LobeSel::All,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }
}

/// What to plot and how large. Build with [`PlotOptions::new`] or `..Default::default()`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    /// The plot kind.
    pub kind: PlotKind,
    /// Inclination of the light direction θ_i (degrees, in [−90, 90]).
    pub theta_i_deg: f32,
    /// The lobe(s) to draw.
    pub lobe: LobeSel,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Inclination of the view direction θ_o for the azimuthal plot (degrees); `None` takes
    /// θ_o = −θ_i, the specular cone, where θ_h = 0.
    pub theta_o_deg: Option<f32>,
    /// The strand whose glint angle G the azimuthal plot and heat map show.
    pub strand: u32,
    /// Also draw the sum of the drawn lobes (azimuthal plot).
    pub show_sum: bool,
}

impl Default for PlotOptions {
    /// An azimuthal plot of all lobes at θ_i = 0, 1024×768, strand 0, no sum.
    fn default() -> Self {
        PlotOptions {
            kind: PlotKind::Azimuthal,
            theta_i_deg: 0.0,
            lobe: LobeSel::All,
            width: 1024,
            height: 768,
            theta_o_deg: None,
            strand: 0,
            show_sum: false,
        }
    }
}

impl PlotOptions {
    /// Options for `kind` at `width`×`height` with the other fields at their defaults.
    pub fn new(kind: PlotKind, width: u32, height: u32) -> Self {
        PlotOptions {
            kind,
            width,
            height,
            ..Default::default()
        }
    }

    /// θ_o actually used by the azimuthal plot (degrees).
    pub fn effective_theta_o_deg(&self) -> f32 {
        self.theta_o_deg.unwrap_or(-self.theta_i_deg)
    }
}

/// Parses a `WxH` size (e.g. `1024x768`) as given to `tress plot --size`, checking the bounds.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("size `{s}`: expected WIDTHxHEIGHT in pixels, e.g. 1024x768");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    let sides = MIN_SIDE_PX..=MAX_SIDE_PX;
    if !sides.contains(&w) || !sides.contains(&h) {
        return Err(PlotError::Size {
            width: w,
            height: h,
        }
        .to_string());
    }
    Ok((w, h))
}

/// Smallest accepted image side (pixels): below it no plot is legible.
pub const MIN_SIDE_PX: u32 = 32;
/// Largest accepted image side (pixels): bounds memory (a 8192² pixmap is 256 MiB).
pub const MAX_SIDE_PX: u32 = 8192;

/// Why a plot could not be drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum PlotError {
    /// The requested size is outside [`MIN_SIDE_PX`]..=[`MAX_SIDE_PX`].
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// An angle option is not finite or outside [−90°, 90°].
    Angle {
        /// The option, e.g. `theta_i_deg`.
        field: &'static str,
        /// Its value (degrees).
        value: f32,
    },
    /// The lobe selection makes no sense for this plot or material.
    Lobe {
        /// The selection.
        lobe: LobeSel,
        /// The plot kind.
        kind: PlotKind,
        /// Why it is refused.
        reason: String,
    },
    /// A material's parameters are invalid.
    Material {
        /// `material` or `compare`.
        which: &'static str,
        /// The offending field and message.
        error: ParamError,
    },
    /// The compare material cannot be shown with this plot.
    Compare {
        /// Why.
        reason: String,
    },
    /// PNG encoding failed.
    Encode(String),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Size { width, height } => write!(
                f,
                "plot size {width}x{height}: each side must be between {MIN_SIDE_PX} and {MAX_SIDE_PX} pixels"
            ),
            PlotError::Angle { field, value } => write!(
                f,
                "{field}: must be a finite angle in [-90, 90] degrees, got {value}"
            ),
            PlotError::Lobe { lobe, kind, reason } => write!(
                f,
                "lobe `{}` for a {} plot: {reason}",
                lobe.name(),
                kind.name()
            ),
            PlotError::Material { which, error } => write!(f, "{which}: {error}"),
            PlotError::Compare { reason } => write!(f, "compare: {reason}"),
            PlotError::Encode(m) => write!(f, "PNG encoding failed: {m}"),
        }
    }
}

impl std::error::Error for PlotError {}

/// Draws the plot of `material` (and `compare` on the same axes, if given).
pub fn plot(
    material: &Material,
    compare: Option<&Material>,
    opts: &PlotOptions,
) -> Result<tiny_skia::Pixmap, PlotError> {
    let l = layout(material, compare, opts)?;
    render::render(&l)
}

/// Rasterizes an already computed [`layout`] (lets a caller keep the geometry for hit tests
/// without computing the plot twice).
pub fn render_layout(layout: &Layout) -> Result<tiny_skia::Pixmap, PlotError> {
    render::render(layout)
}

/// Draws the plot and encodes it as PNG bytes (deterministic: same inputs, same bytes).
pub fn plot_png(
    material: &Material,
    compare: Option<&Material>,
    opts: &PlotOptions,
) -> Result<Vec<u8>, PlotError> {
    let pm = plot(material, compare, opts)?;
    pm.encode_png()
        .map_err(|e| PlotError::Encode(e.to_string()))
}
