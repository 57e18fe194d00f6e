//! The artist friendly pseudo scattering function f'_s (seed, steps 120–150).
//!
//! Four subcomponents, each a product of a color, an intensity, a unit-height longitudinal
//! Gaussian and an azimuthal function, so that a width never changes a brightness:
//!
//! ```text
//! f'_X = C_X I_X M'_X(θ_h) N'_X(|φ|),   M'_X = exp(−(θ_h − α_X)² / (2β_X²))
//! N'_R = N'_TRT−G = cos(|φ|/2),   N'_TT = exp(−(π − |φ|)² / (2γ_TT²))
//! f'_G = C_G I_TRT M'_TRT I_G exp(−(G − |φ|)² / (2γ_G²))      (G per strand)
//! P    = Σ_X f'_X cos θ_i / cos² θ_d
//! ```

use crate::frame::PairAngles;
use crate::{check_finite, check_finite_rgb, check_width, hash, ParamError, Rgb};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Smallest width (degrees) used in evaluation: a zero width is a legal "sharp" request, and
/// clamping it keeps the Gaussians finite.
pub const MIN_WIDTH_DEG: f32 = 1e-3;

/// Controls of a lobe with a longitudinal shape only (R, and TRT minus glints).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Lobe {
    /// Lobe color C_X (linear RGB, any finite value).
    pub color: Rgb,
    /// Lobe intensity I_X (any finite value).
    pub intensity: f32,
    /// Longitudinal shift α_X (degrees).
    pub shift: f32,
    /// Longitudinal width β_X (a standard deviation, degrees, ≥ 0).
    pub width: f32,
}

/// Controls of the transmission lobe TT: a [`Lobe`] plus its azimuthal width.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TtLobe {
    /// Lobe color C_TT (linear RGB).
    pub color: Rgb,
    /// Lobe intensity I_TT.
    pub intensity: f32,
    /// Longitudinal shift α_TT (degrees).
    pub shift: f32,
    /// Longitudinal width β_TT (degrees, ≥ 0).
    pub width: f32,
    /// Azimuthal width γ_TT around φ = π (degrees, ≥ 0).
    pub azimuthal_width: f32,
}

/// Controls of the glints (the caustic part of TRT), which share TRT's longitudinal shape.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Glints {
    /// Glint color C_G; `None` follows the TRT color (the seed's formula).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<Rgb>,
    /// Glint intensity I_G relative to TRT.
    pub intensity: f32,
    /// Azimuthal width γ_G of each glint (degrees, ≥ 0): the seed's control of how often glints
    /// appear; a larger width makes them more frequent, a smaller one sharper and rarer.
    pub azimuthal_width: f32,
    /// Smallest per-strand glint half angle G (degrees).
    pub angle_min: f32,
    /// Largest per-strand glint half angle G (degrees).
    pub angle_max: f32,
}

/// The complete set of Artist Friendly Controls of single scattering.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "AfcParamsSpec")]
pub struct AfcParams {
    /// Primary highlight R.
    pub r: Lobe,
    /// Transmission TT.
    pub tt: TtLobe,
    /// Secondary highlight TRT minus glints.
    pub trt: Lobe,
    /// Glints.
    pub glints: Glints,
    /// Seed of the per-strand glint angle.
    pub seed: u32,
}

/// A partially given [`Lobe`] as written in a parameter file: omitted fields keep the base lobe's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LobeSpec {
    /// See [`Lobe::color`].
    pub color: Option<Rgb>,
    /// See [`Lobe::intensity`].
    pub intensity: Option<f32>,
    /// See [`Lobe::shift`].
    pub shift: Option<f32>,
    /// See [`Lobe::width`].
    pub width: Option<f32>,
}

impl LobeSpec {
    /// The lobe with the given fields replacing those of `base`.
    pub fn apply(&self, base: Lobe) -> Lobe {
        Lobe {
            color: self.color.unwrap_or(base.color),
            intensity: self.intensity.unwrap_or(base.intensity),
            shift: self.shift.unwrap_or(base.shift),
            width: self.width.unwrap_or(base.width),
        }
    }
}

/// A partially given [`TtLobe`] as written in a parameter file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TtLobeSpec {
    /// See [`TtLobe::color`].
    pub color: Option<Rgb>,
    /// See [`TtLobe::intensity`].
    pub intensity: Option<f32>,
    /// See [`TtLobe::shift`].
    pub shift: Option<f32>,
    /// See [`TtLobe::width`].
    pub width: Option<f32>,
    /// See [`TtLobe::azimuthal_width`].
    pub azimuthal_width: Option<f32>,
}

impl TtLobeSpec {
    /// The lobe with the given fields replacing those of `base`.
    pub fn apply(&self, base: TtLobe) -> TtLobe {
        TtLobe {
            color: self.color.unwrap_or(base.color),
            intensity: self.intensity.unwrap_or(base.intensity),
            shift: self.shift.unwrap_or(base.shift),
            width: self.width.unwrap_or(base.width),
            azimuthal_width: self.azimuthal_width.unwrap_or(base.azimuthal_width),
        }
    }
}

/// Partially given [`Glints`] as written in a parameter file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GlintsSpec {
    /// See [`Glints::color`].
    pub color: Option<Rgb>,
    /// See [`Glints::intensity`].
    pub intensity: Option<f32>,
    /// See [`Glints::azimuthal_width`].
    pub azimuthal_width: Option<f32>,
    /// See [`Glints::angle_min`].
    pub angle_min: Option<f32>,
    /// See [`Glints::angle_max`].
    pub angle_max: Option<f32>,
}

impl GlintsSpec {
    /// The glints with the given fields replacing those of `base`.
    pub fn apply(&self, base: Glints) -> Glints {
        Glints {
            color: self.color.or(base.color),
            intensity: self.intensity.unwrap_or(base.intensity),
            azimuthal_width: self.azimuthal_width.unwrap_or(base.azimuthal_width),
            angle_min: self.angle_min.unwrap_or(base.angle_min),
            angle_max: self.angle_max.unwrap_or(base.angle_max),
        }
    }
}

/// The four lobe sets of an AFC parameter file, each partially given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AfcLobesSpec {
    /// R lobe fields.
    #[serde(default)]
    pub r: LobeSpec,
    /// TT lobe fields.
    #[serde(default)]
    pub tt: TtLobeSpec,
    /// TRT lobe fields.
    #[serde(default)]
    pub trt: LobeSpec,
    /// Glint fields.
    #[serde(default)]
    pub glints: GlintsSpec,
}

impl AfcLobesSpec {
    /// The parameter set a file describes: these lobes over model.md's defaults, with `seed`.
    pub fn resolve(&self, seed: u32) -> AfcParams {
        let mut p = self.apply(&AfcParams::default());
        p.seed = seed;
        p
    }

    /// The lobes of `base` with the given fields replaced.
    pub fn apply(&self, base: &AfcParams) -> AfcParams {
        AfcParams {
            r: self.r.apply(base.r),
            tt: self.tt.apply(base.tt),
            trt: self.trt.apply(base.trt),
            glints: self.glints.apply(base.glints),
            seed: base.seed,
        }
    }
}

/// An AFC parameter file's single-scattering part (`tress eval --afc`): omitted fields take the
/// defaults of model.md §3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AfcParamsSpec {
    #[serde(default)]
    r: LobeSpec,
    #[serde(default)]
    tt: TtLobeSpec,
    #[serde(default)]
    trt: LobeSpec,
    #[serde(default)]
    glints: GlintsSpec,
    #[serde(default)]
    seed: u32,
}

impl From<AfcParamsSpec> for AfcParams {
    fn from(s: AfcParamsSpec) -> Self {
        let lobes = AfcLobesSpec {
            r: s.r,
            tt: s.tt,
            trt: s.trt,
            glints: s.glints,
        };
        lobes.resolve(s.seed)
    }
}

/// Default R shift (degrees): Marschner's −7.5°.
pub const DEFAULT_R_SHIFT_DEG: f32 = -7.5;
/// Default R width (degrees): 7.5°.
pub const DEFAULT_R_WIDTH_DEG: f32 = 7.5;

impl Default for Lobe {
    /// The default R lobe.
    fn default() -> Self {
        Lobe {
            color: Vec3::ONE,
            intensity: DEFAULT_R_INTENSITY,
            shift: DEFAULT_R_SHIFT_DEG,
            width: DEFAULT_R_WIDTH_DEG,
        }
    }
}

/// Default intensities, scaled so the default material carries a real fiber's energy:
/// max-channel E(θ) is 0.69–0.94 for |θ| ≤ 80° (measured, `tests/energy.rs`); it rises
/// to 1.65 only at exactly grazing θ, where 1/cos² θ_d grows. Unit-height lobes at
/// intensity 1 carry E ≈ 6.5–12 there.
pub const DEFAULT_R_INTENSITY: f32 = 0.14;
/// Default TT intensity (see [`DEFAULT_R_INTENSITY`]).
pub const DEFAULT_TT_INTENSITY: f32 = 0.28;
/// Default TRT intensity (see [`DEFAULT_R_INTENSITY`]).
pub const DEFAULT_TRT_INTENSITY: f32 = 0.07;

impl Lobe {
    /// The default TRT−glints lobe (Marschner's relations: α = −3α_R/2, β = 2β_R).
    pub fn default_trt() -> Self {
        Lobe {
            color: Vec3::ONE,
            intensity: DEFAULT_TRT_INTENSITY,
            shift: -1.5 * DEFAULT_R_SHIFT_DEG,
            width: 2.0 * DEFAULT_R_WIDTH_DEG,
        }
    }
}

impl Default for TtLobe {
    /// The default TT lobe (α = −α_R/2, β = β_R/2, γ = 10°).
    fn default() -> Self {
        TtLobe {
            color: Vec3::ONE,
            intensity: DEFAULT_TT_INTENSITY,
            shift: -0.5 * DEFAULT_R_SHIFT_DEG,
            width: 0.5 * DEFAULT_R_WIDTH_DEG,
            azimuthal_width: 10.0,
        }
    }
}

impl Default for Glints {
    /// The default glints (I_G = 2.5, γ_G = 5°, G ∈ [30°, 45°], color following TRT).
    fn default() -> Self {
        Glints {
            color: None,
            intensity: 2.5,
            azimuthal_width: 5.0,
            angle_min: 30.0,
            angle_max: 45.0,
        }
    }
}

impl Default for AfcParams {
    fn default() -> Self {
        AfcParams {
            r: Lobe::default(),
            tt: TtLobe::default(),
            trt: Lobe::default_trt(),
            glints: Glints::default(),
            seed: 0,
        }
    }
}

impl Lobe {
    fn check(&self, name: &str) -> Result<(), ParamError> {
        check_finite_rgb(&format!("{name}.color"), self.color)?;
        check_finite(&format!("{name}.intensity"), self.intensity)?;
        check_finite(&format!("{name}.shift"), self.shift)?;
        check_width(&format!("{name}.width"), self.width)
    }
}

impl AfcParams {
    /// Rejects NaN, ±inf and negative widths, naming the field; any other finite value
    /// (beyond-physical colors and intensities included) is accepted on purpose.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.r.check("r")?;
        let tt = Lobe {
            color: self.tt.color,
            intensity: self.tt.intensity,
            shift: self.tt.shift,
            width: self.tt.width,
        };
        tt.check("tt")?;
        check_width("tt.azimuthal_width", self.tt.azimuthal_width)?;
        self.trt.check("trt")?;
        if let Some(c) = self.glints.color {
            check_finite_rgb("glints.color", c)?;
        }
        check_finite("glints.intensity", self.glints.intensity)?;
        check_width("glints.azimuthal_width", self.glints.azimuthal_width)?;
        check_finite("glints.angle_min", self.glints.angle_min)?;
        check_finite("glints.angle_max", self.glints.angle_max)?;
        Ok(())
    }

    /// The glint color actually used: its own, or TRT's when it follows TRT.
    pub fn glint_color(&self) -> Rgb {
        self.glints.color.unwrap_or(self.trt.color)
    }

    /// The glint half angle G of a strand (degrees): uniform in [angle_min, angle_max] from a
    /// hash of (strand, seed), identical on every call.
    pub fn glint_angle_deg(&self, strand: u32) -> f32 {
        let (lo, hi) = ordered(self.glints.angle_min, self.glints.angle_max);
        lo + (hi - lo) * hash::unit_random(strand, self.seed, GLINT_STREAM)
    }
}

/// Hash stream tag of the per-strand glint angle.
const GLINT_STREAM: u32 = 0x6c17;

fn ordered(a: f32, b: f32) -> (f32, f32) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// One lobe's longitudinal shape in radians, ready for evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LongShape {
    /// Shift α (radians).
    pub shift: f32,
    /// −1/(2β²) with β in radians (β clamped to [`MIN_WIDTH_DEG`]).
    pub neg_inv_two_var: f32,
}

impl LongShape {
    /// Shape of a lobe with shift and width given in degrees.
    pub fn from_deg(shift_deg: f32, width_deg: f32) -> Self {
        let w = width_deg.max(MIN_WIDTH_DEG).to_radians();
        LongShape {
            shift: shift_deg.to_radians(),
            neg_inv_two_var: -0.5 / (w * w),
        }
    }

    /// The unit-height Gaussian M'(θ_h).
    #[inline]
    pub fn eval(&self, theta_h: f32) -> f32 {
        let d = theta_h - self.shift;
        (d * d * self.neg_inv_two_var).exp()
    }
}

/// An [`AfcParams`] prepared for fast evaluation: radians, inverse variances, weights C·I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedAfc {
    /// C_R·I_R.
    pub w_r: Rgb,
    /// C_TT·I_TT.
    pub w_tt: Rgb,
    /// C_TRT·I_TRT.
    pub w_trt: Rgb,
    /// C_G·I_TRT·I_G.
    pub w_glint: Rgb,
    /// Longitudinal shape of R.
    pub m_r: LongShape,
    /// Longitudinal shape of TT.
    pub m_tt: LongShape,
    /// Longitudinal shape of TRT (and glints).
    pub m_trt: LongShape,
    /// −1/(2γ_TT²), radians.
    pub tt_neg_inv_two_var: f32,
    /// −1/(2γ_G²), radians.
    pub glint_neg_inv_two_var: f32,
    /// Glint angle range (radians).
    pub glint_min: f32,
    /// Width of the glint angle range (radians).
    pub glint_span: f32,
    /// Glint seed.
    pub seed: u32,
}

/// The four parts of the AFC projected scattering P, one RGB value each.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AfcSample {
    /// Primary highlight R.
    pub r: Rgb,
    /// Transmission TT.
    pub tt: Rgb,
    /// Secondary highlight TRT minus glints.
    pub trt: Rgb,
    /// Glints.
    pub glint: Rgb,
}

impl AfcSample {
    /// The total P: the sum of the parts, in the order R, TT, TRT, glint.
    #[inline]
    pub fn total(&self) -> Rgb {
        self.r + self.tt + self.trt + self.glint
    }

    /// Every part multiplied by `k` (per channel).
    #[inline]
    pub fn scaled(&self, k: Rgb) -> Self {
        AfcSample {
            r: self.r * k,
            tt: self.tt * k,
            trt: self.trt * k,
            glint: self.glint * k,
        }
    }
}

fn neg_inv_two_var_deg(width_deg: f32) -> f32 {
    let w = width_deg.max(MIN_WIDTH_DEG).to_radians();
    -0.5 / (w * w)
}

impl PreparedAfc {
    /// Converts the controls once; evaluation then costs a handful of exp/cos calls.
    pub fn new(p: &AfcParams) -> Self {
        let (lo, hi) = ordered(p.glints.angle_min, p.glints.angle_max);
        PreparedAfc {
            w_r: p.r.color * p.r.intensity,
            w_tt: p.tt.color * p.tt.intensity,
            w_trt: p.trt.color * p.trt.intensity,
            w_glint: p.glint_color() * (p.trt.intensity * p.glints.intensity),
            m_r: LongShape::from_deg(p.r.shift, p.r.width),
            m_tt: LongShape::from_deg(p.tt.shift, p.tt.width),
            m_trt: LongShape::from_deg(p.trt.shift, p.trt.width),
            tt_neg_inv_two_var: neg_inv_two_var_deg(p.tt.azimuthal_width),
            glint_neg_inv_two_var: neg_inv_two_var_deg(p.glints.azimuthal_width),
            glint_min: lo.to_radians(),
            glint_span: (hi - lo).to_radians(),
            seed: p.seed,
        }
    }

    /// The glint half angle of a strand (radians).
    #[inline]
    pub fn glint_angle(&self, strand: u32) -> f32 {
        self.glint_min + self.glint_span * hash::unit_random(strand, self.seed, GLINT_STREAM)
    }

    /// The azimuthal functions (N'_R = N'_TRT, N'_TT, N'_G/I_G) at |φ| for a glint angle.
    #[inline]
    pub fn azimuthal(&self, abs_phi: f32, glint_angle: f32) -> [f32; 3] {
        use std::f32::consts::PI;
        let n_r = (0.5 * abs_phi).cos();
        let d_tt = PI - abs_phi;
        let n_tt = (d_tt * d_tt * self.tt_neg_inv_two_var).exp();
        let d_g = glint_angle - abs_phi;
        let n_g = (d_g * d_g * self.glint_neg_inv_two_var).exp();
        [n_r, n_tt, n_g]
    }

    /// P and its parts for ω_o (toward the viewer) and ω_i (toward the light) in the fiber
    /// frame, for the given strand (which picks the glint angle).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, strand: u32) -> AfcSample {
        self.eval_angles(&PairAngles::of(wo, wi), self.glint_angle(strand))
    }

    /// P and its parts from precomputed pair angles and a glint angle (radians).
    #[inline]
    pub fn eval_angles(&self, a: &PairAngles, glint_angle: f32) -> AfcSample {
        let d = |x: f32, shape: &LongShape| {
            let t = x - shape.shift;
            t * t * shape.neg_inv_two_var
        };
        let d_tt = a.phi_to_pi;
        let d_g = glint_angle - a.abs_phi;
        // TT and the glints are products of two Gaussians: one exponential of the summed
        // exponents, so no product of two tails can underflow into a (slow) subnormal. All
        // four go through one vector of exponentials.
        let x_trt = d(a.theta_h, &self.m_trt);
        let [m_r, m_trt, m_n_tt, m_n_g] = crate::lanes::gauss4(crate::simd::F4::new(
            d(a.theta_h, &self.m_r),
            x_trt,
            d(a.theta_h, &self.m_tt) + d_tt * d_tt * self.tt_neg_inv_two_var,
            x_trt + d_g * d_g * self.glint_neg_inv_two_var,
        ))
        .to_array();
        let k = a.projection;
        let n_r = a.cos_half_phi;
        AfcSample {
            r: self.w_r * (m_r * n_r * k),
            tt: self.w_tt * (m_n_tt * k),
            trt: self.w_trt * (m_trt * n_r * k),
            glint: self.w_glint * (m_n_g * k),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vec3::new(t.sin(), t.cos() * p.cos(), t.cos() * p.sin())
    }

    #[test]
    fn unit_height_peak_equals_color_times_intensity() {
        for width in [0.5f32, 3.0, 10.0, 40.0] {
            let mut p = AfcParams::default();
            p.r.width = width;
            p.r.shift = 4.0;
            p.r.intensity = 0.7;
            p.r.color = Vec3::new(1.0, 0.5, 0.25);
            let e = PreparedAfc::new(&p);
            // θ_i = θ_o = shift gives θ_h = shift and θ_d = 0; φ = 0 gives N'_R = 1.
            let w = dir(4.0, 0.0);
            let s = e.eval(w, w, 0);
            let expect = p.r.color * p.r.intensity * 4f32.to_radians().cos();
            assert!(
                (s.r - expect).abs().max_element() < 1e-6,
                "{:?} vs {:?}",
                s.r,
                expect
            );
        }
    }

    #[test]
    fn glint_angle_is_deterministic_and_in_range() {
        let p = AfcParams::default();
        for strand in 0..1000 {
            let g = p.glint_angle_deg(strand);
            assert_eq!(g, p.glint_angle_deg(strand));
            assert!((30.0..=45.0).contains(&g), "{g}");
        }
    }

    #[test]
    fn validation_names_the_field() {
        let mut p = AfcParams::default();
        p.tt.azimuthal_width = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "tt.azimuthal_width");
        let mut p = AfcParams::default();
        p.r.color.y = f32::NAN;
        assert_eq!(p.validate().unwrap_err().field, "r.color.g");
        let mut p = AfcParams::default();
        p.trt.intensity = 50.0;
        p.r.color = Vec3::new(7.0, 0.0, 3.0);
        assert!(p.validate().is_ok(), "beyond-physical values are legal");
    }
}
