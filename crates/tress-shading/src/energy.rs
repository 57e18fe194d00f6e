//! The energy integral E_c(θ) of the AFC pseudo scattering function and its normalization
//! (model.md §4).
//!
//! `E_c(θ) = ∫_{S²} S(ω, ω') cos θ' dω'`, with `dω' = cos θ' dθ' dφ`. Every AFC lobe is a
//! product `w_X M'_X(θ_h) N'_X(|φ|) / cos² θ_d`, so its integral separates into a longitudinal
//! integral `L_X(θ) = ∫ M'_X((θ + θ')/2) cos² θ' / cos²((θ' − θ)/2) dθ'` and an azimuthal one
//! `∫ N'_X(|φ|) dφ`. Both are done by deterministic Gauss–Legendre quadrature on windows around
//! the lobe (so arbitrarily narrow lobes stay accurate) and closed forms (erf) in φ.

use crate::afc::{AfcParams, PreparedAfc, MIN_WIDTH_DEG};
use crate::Rgb;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, SQRT_2};
use std::sync::OnceLock;

/// How the multiple-scattering computation normalizes f'_s per inclination θ (hue preserved).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Normalization {
    /// Divide by `max(1, max_c E_c(θ))`: energy never exceeds 1, dark hair stays dark.
    #[default]
    Bound,
    /// Divide by `max_c E_c(θ)`: the strict reading of the seed (max-channel energy exactly 1).
    Unit,
}

/// The factor that normalizes a function of energy `e` (per channel) in the given mode.
///
/// The largest channel decides, so the hue is preserved. A function with no positive energy
/// (black, or beyond-physical negative colors) is left as is in `unit` mode rather than divided
/// by zero.
pub fn normalization_scale(e: Rgb, mode: Normalization) -> f32 {
    // NaN energy (only from NaN inputs) compares false below and takes the scale 1.
    let m = e.max_element();
    match mode {
        Normalization::Bound => {
            if m > 1.0 {
                1.0 / m
            } else {
                1.0
            }
        }
        Normalization::Unit => {
            if m > 1e-12 && m.is_finite() {
                1.0 / m
            } else {
                1.0
            }
        }
    }
}

/// E_c(θ) of the AFC function `p` at inclination `theta` (radians), per channel, with the
/// per-strand glint angle averaged over its range.
pub fn afc_energy(p: &AfcParams, theta: f32) -> Rgb {
    let shapes = LobeShapes::of(p);
    let w = PreparedAfc::new(p);
    let l = shapes.longitudinal(f64::from(theta));
    let az = shapes.azimuthal();
    w.w_r * (l[0] * (az.r[0] + az.r[1]))
        + w.w_tt * (l[1] * (az.tt[0] + az.tt[1]))
        + w.w_trt * (l[2] * (az.r[0] + az.r[1]))
        + w.w_glint * (l[2] * (az.glint[0] + az.glint[1]))
}

/// The shapes of the AFC lobes (everything but colors and intensities), radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LobeShapes {
    /// Longitudinal shifts α of R, TT, TRT (the glint shares TRT's).
    pub shift: [f64; 3],
    /// Longitudinal widths β of R, TT, TRT (standard deviations, clamped to [`MIN_WIDTH_DEG`]).
    pub width: [f64; 3],
    /// Azimuthal width γ_TT.
    pub tt_azimuthal_width: f64,
    /// Azimuthal width γ_G of a glint.
    pub glint_azimuthal_width: f64,
    /// Glint half angle range [G_min, G_max].
    pub glint_range: [f64; 2],
}

/// Azimuthal integrals `[back, forward]` = `∫ N'_X dφ` over `|φ| < π/2` and `|φ| > π/2`
/// (both signs of φ), per lobe shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AzimuthalIntegrals {
    /// `N'_R = N'_TRT = cos(|φ|/2)`.
    pub r: [f32; 2],
    /// `N'_TT`.
    pub tt: [f32; 2],
    /// `N'_G / I_G`, averaged over the glint angle range.
    pub glint: [f32; 2],
}

fn width_rad(deg: f32) -> f64 {
    f64::from(deg.max(MIN_WIDTH_DEG)).to_radians()
}

impl LobeShapes {
    /// The lobe shapes of an AFC parameter set.
    pub fn of(p: &AfcParams) -> Self {
        let (lo, hi) = if p.glints.angle_min <= p.glints.angle_max {
            (p.glints.angle_min, p.glints.angle_max)
        } else {
            (p.glints.angle_max, p.glints.angle_min)
        };
        LobeShapes {
            shift: [
                f64::from(p.r.shift).to_radians(),
                f64::from(p.tt.shift).to_radians(),
                f64::from(p.trt.shift).to_radians(),
            ],
            width: [
                width_rad(p.r.width),
                width_rad(p.tt.width),
                width_rad(p.trt.width),
            ],
            tt_azimuthal_width: width_rad(p.tt.azimuthal_width),
            glint_azimuthal_width: width_rad(p.glints.azimuthal_width),
            glint_range: [f64::from(lo).to_radians(), f64::from(hi).to_radians()],
        }
    }

    /// `L_X(θ)` of R, TT and TRT at inclination `theta` (radians).
    pub fn longitudinal(&self, theta: f64) -> [f32; 3] {
        [0, 1, 2].map(|k| longitudinal_integral(self.shift[k], self.width[k], theta) as f32)
    }

    /// The azimuthal integrals of the lobes.
    pub fn azimuthal(&self) -> AzimuthalIntegrals {
        // cos(φ/2) integrates in closed form: 2·2 sin(π/4) over |φ| < π/2, the rest forward.
        let r_back = 4.0 * (PI / 4.0).sin();
        let r_fwd = 4.0 - r_back;
        let g = self.tt_azimuthal_width;
        let tt_back = 2.0 * gaussian_segment(0.0, FRAC_PI_2, PI, g);
        let tt_fwd = 2.0 * gaussian_segment(FRAC_PI_2, PI, PI, g);
        let [c0, c1] = self.glint_range;
        let g = self.glint_azimuthal_width;
        let gl_back = 2.0 * gaussian_segment_avg(0.0, FRAC_PI_2, c0, c1, g);
        let gl_fwd = 2.0 * gaussian_segment_avg(FRAC_PI_2, PI, c0, c1, g);
        // The erf fit's rounding can leave −1e-16 where a Gaussian has no mass.
        let pos = |v: f64| v.max(0.0) as f32;
        AzimuthalIntegrals {
            r: [pos(r_back), pos(r_fwd)],
            tt: [pos(tt_back), pos(tt_fwd)],
            glint: [pos(gl_back), pos(gl_fwd)],
        }
    }
}

/// Half-width of the quadrature window around a lobe, in standard deviations: the Gaussian is
/// below 1e-12 of its peak outside it.
const WINDOW_SIGMAS: f64 = 7.5;

/// `L(θ) = ∫_{−π/2}^{π/2} exp(−((θ+θ')/2 − α)² / (2β²)) cos² θ' / cos²((θ' − θ)/2) dθ'`.
///
/// The Gaussian in θ' has standard deviation 2β around `2α − θ`; the integral runs over that
/// window (clipped to the sphere) in panels of 16-point Gauss–Legendre.
pub fn longitudinal_integral(shift: f64, width: f64, theta: f64) -> f64 {
    let center = 2.0 * shift - theta;
    let half = 2.0 * width * WINDOW_SIGMAS;
    let a = (center - half).max(-FRAC_PI_2);
    let b = (center + half).min(FRAC_PI_2);
    if b <= a {
        return 0.0;
    }
    let inv_two_var = 0.5 / (width * width);
    let f = |tp: f64| {
        let d = 0.5 * (theta + tp) - shift;
        let c = tp.cos();
        let cd = (0.5 * (tp - theta)).cos();
        let ratio = if cd * cd > 1e-300 {
            c * c / (cd * cd)
        } else {
            4.0
        };
        (-d * d * inv_two_var).exp() * ratio
    };
    // Panels no wider than one lobe standard deviation (in θ') keep the Gaussian resolved;
    // at most 12 panels, since a window wider than that is a smooth function anyway.
    let panels = (((b - a) / (2.0 * width)).ceil() as usize).clamp(2, 12);
    gauss_legendre(a, b, panels, f)
}

/// ∫_a^b exp(−(φ − c)² / (2γ²)) dφ in closed form.
pub fn gaussian_segment(a: f64, b: f64, c: f64, gamma: f64) -> f64 {
    let s = SQRT_2 * gamma;
    gamma * (PI / 2.0).sqrt() * (erf((b - c) / s) - erf((a - c) / s))
}

/// [`gaussian_segment`] averaged over the center c uniform in [c0, c1].
pub fn gaussian_segment_avg(a: f64, b: f64, c0: f64, c1: f64, gamma: f64) -> f64 {
    let s = SQRT_2 * gamma;
    let span = c1 - c0;
    if span <= 1e-4 * s {
        return gaussian_segment(a, b, 0.5 * (c0 + c1), gamma);
    }
    // ∫ erf((x − c)/s) dc = −s I((x − c)/s), with I the antiderivative of erf.
    let int = |x: f64| s * (erf_antiderivative((x - c0) / s) - erf_antiderivative((x - c1) / s));
    gamma * (PI / 2.0).sqrt() * (int(b) - int(a)) / span
}

fn erf_antiderivative(x: f64) -> f64 {
    x * erf(x) + (-x * x).exp() / PI.sqrt()
}

/// The error function (Chebyshev fit of erfc, fractional error < 1.2e-7).
pub fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - erfc
    } else {
        erfc - 1.0
    }
}

/// 16-point Gauss–Legendre nodes and weights on [−1, 1].
fn gl16() -> &'static [(f64, f64); 16] {
    static NODES: OnceLock<[(f64, f64); 16]> = OnceLock::new();
    NODES.get_or_init(gauss_legendre_nodes::<16>)
}

fn gauss_legendre_nodes<const N: usize>() -> [(f64, f64); N] {
    let mut out = [(0.0, 0.0); N];
    let n = N as f64;
    for (i, slot) in out.iter_mut().enumerate() {
        let mut x = (PI * (i as f64 + 0.75) / (n + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=N {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        *slot = (x, 2.0 / ((1.0 - x * x) * dp * dp));
    }
    out
}

/// ∫_a^b f with `panels` equal panels of 16-point Gauss–Legendre.
pub fn gauss_legendre(a: f64, b: f64, panels: usize, f: impl Fn(f64) -> f64) -> f64 {
    let nodes = gl16();
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for k in 0..panels {
        let mid = a + h * (k as f64 + 0.5);
        for &(x, w) in nodes {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// The nodes and weights of [`gauss_legendre`] on [a, b] (for integrands evaluated in bulk).
pub fn gauss_legendre_rule(a: f64, b: f64, panels: usize) -> Vec<(f64, f64)> {
    let nodes = gl16();
    let h = (b - a) / panels as f64;
    let mut out = Vec::with_capacity(16 * panels);
    for k in 0..panels {
        let mid = a + h * (k as f64 + 0.5);
        for &(x, w) in nodes {
            out.push((mid + 0.5 * h * x, 0.5 * h * w));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_and_gaussians() {
        let v = gauss_legendre(0.0, 2.0, 1, |x| x.powi(7));
        assert!((v - 32.0).abs() < 1e-12, "{v}");
        let g = gauss_legendre(-10.0, 10.0, 4, |x| (-0.5 * x * x).exp());
        assert!((g - (2.0 * PI).sqrt()).abs() < 1e-9, "{g}");
    }

    #[test]
    fn erf_matches_known_values() {
        for (x, e) in [
            (0.5, 0.520_499_877_8),
            (1.0, 0.842_700_792_9),
            (2.0, 0.995_322_265),
        ] {
            assert!((erf(x) - e).abs() < 2e-7, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + e).abs() < 2e-7);
        }
    }

    #[test]
    fn averaged_segment_matches_pointwise_average() {
        let (c0, c1, g) = (0.4, 0.9, 0.08);
        let brute: f64 = (0..2000)
            .map(|k| {
                gaussian_segment(
                    0.0,
                    FRAC_PI_2,
                    c0 + (c1 - c0) * (k as f64 + 0.5) / 2000.0,
                    g,
                )
            })
            .sum::<f64>()
            / 2000.0;
        let v = gaussian_segment_avg(0.0, FRAC_PI_2, c0, c1, g);
        assert!((v - brute).abs() < 1e-6, "{v} vs {brute}");
    }

    #[test]
    fn normalization_modes() {
        let e = Rgb::new(2.0, 1.0, 0.5);
        assert_eq!(normalization_scale(e, Normalization::Bound), 0.5);
        assert_eq!(normalization_scale(e * 0.25, Normalization::Bound), 1.0);
        assert_eq!(normalization_scale(e * 0.25, Normalization::Unit), 2.0);
        assert_eq!(normalization_scale(Rgb::ZERO, Normalization::Unit), 1.0);
    }
}
