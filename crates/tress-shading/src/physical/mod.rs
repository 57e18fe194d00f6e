//! The physical reference model f_s: the energy-conserving hair fiber of d'Eon 2011 /
//! Chiang et al. 2016 in the formulation of pbrt-v3's `HairBSDF`, reproduced to float precision.
//!
//! ```text
//! P(ω_o, ω_i) = Σ_{p<3} M_p(θ_i, θ_o'(p)) A_p(θ_o, h) N_p(φ) + M_3(θ_i, θ_o) A_3 / (2π)
//! ```
//!
//! P is pbrt's `f · |ω_i.z|` (model.md §1). The pieces follow pbrt exactly where it matters for
//! its float results: the 10-term power series of I0, the asymptote of log I0 for x > 12 (with its
//! 1/(16x) correction), the log form of M_p when v ≤ 0.1, the scale tilt applied to θ_o through
//! double-angle sines and cosines (θ_o − 2α for R, + α for TT, + 4α for TRT, as in pbrt-v3's
//! final code and pbrt-v4; an earlier pbrt-v3 revision tilted θ_i instead, which the reference
//! numbers rule out), the logistic trimmed to [−π, π], A_p from dielectric Fresnel, and one
//! residual term for every order p ≥ 3. Against pbrt's own float outputs the largest relative
//! difference is below 1e-4 (see the crate's `tests/physical.rs`).
//!
//! Speed: the direction-independent constants are computed once per shading point in
//! [`PhysicalHair::new`]; per evaluation the four M_p, three N_p and the transmittance share one
//! batch of exponentials (`lanes`, Cephes polynomials within about 2 ulp of libm) that the
//! compiler vectorizes.
//!
//! Where pbrt aborts or divides by zero, this code stays finite, on purpose:
//! - β_m and β_n are clamped to [[`BETA_MIN`], 1] (β = 0 is a NaN in pbrt);
//! - the residual A_3 = A_2 f T / (1 − f T) is 0 when f T = 1 (σ_a = 0 with h = ±1 or a direction
//!   along the fiber), its limit;
//! - P is computed without pbrt's division by |ω_i.z|, so ω_i.z = 0 gives the continuous value;
//! - h is clamped to [−1, 1] and η to at least [`ETA_MIN`].

mod far;

pub use far::{average_over, PhysicalFarField};

use crate::lanes;
use crate::{check_finite, ParamError, Rgb};
use glam::{Vec3, Vec3A};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::f32::consts::PI;

/// Smallest β_m and β_n used in evaluation: β = 0 is a legal "perfectly smooth" request and
/// would be a NaN in pbrt's formulas; 0.01 is the bottom of the model's fitted range.
pub const BETA_MIN: f32 = 0.01;

/// Smallest η used in evaluation: at η = 1 the refracted direction of a grazing ray is undefined.
pub const ETA_MIN: f32 = 1.0001;

/// Absorption per unit diameter of eumelanin (RGB), pbrt's `SigmaAFromConcentration`.
pub const EUMELANIN_SIGMA_A: Rgb = Vec3::new(0.419, 0.697, 1.37);
/// Absorption per unit diameter of pheomelanin (RGB).
pub const PHEOMELANIN_SIGMA_A: Rgb = Vec3::new(0.187, 0.4, 1.05);

/// Number of lobes reported: R, TT, TRT and the residual of all higher orders.
pub const LOBE_COUNT: usize = 4;

/// Parameters of the physical fiber (pbrt-v3's hair material).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalParams {
    /// Absorption coefficient per unit fiber diameter (RGB, ≥ 0).
    pub sigma_a: Rgb,
    /// Index of refraction of the fiber interior (> 1; human hair 1.55).
    pub eta: f32,
    /// Longitudinal roughness β_m in [0, 1] (clamped to [[`BETA_MIN`], 1] in evaluation).
    pub beta_m: f32,
    /// Azimuthal roughness β_n in [0, 1] (clamped to [[`BETA_MIN`], 1] in evaluation).
    pub beta_n: f32,
    /// Scale tilt α (degrees, pbrt default 2).
    pub alpha_deg: f32,
}

impl Default for PhysicalParams {
    /// Brown hair: eumelanin 1.3, η 1.55, β_m = β_n = 0.3, α = 2° (pbrt's defaults).
    fn default() -> Self {
        PhysicalParams {
            sigma_a: sigma_a_from_concentration(1.3, 0.0),
            eta: 1.55,
            beta_m: 0.3,
            beta_n: 0.3,
            alpha_deg: 2.0,
        }
    }
}

impl PhysicalParams {
    /// Rejects NaN/inf anywhere, negative σ_a, η ≤ 1 and β outside [0, 1], naming the field
    /// as written in a `--physical` parameter file.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (c, v) in ["r", "g", "b"].iter().zip(self.sigma_a.to_array()) {
            check_nonneg(&format!("sigma_a.{c}"), v)?;
        }
        check_eta(self.eta)?;
        check_beta("beta_m", self.beta_m)?;
        check_beta("beta_n", self.beta_n)?;
        check_finite("alpha", self.alpha_deg)
    }
}

fn err(field: &str, message: String) -> ParamError {
    ParamError {
        field: field.to_string(),
        message,
    }
}

fn check_nonneg(field: &str, v: f32) -> Result<(), ParamError> {
    check_finite(field, v)?;
    if v < 0.0 {
        return Err(err(field, format!("must not be negative, got {v}")));
    }
    Ok(())
}

fn check_eta(v: f32) -> Result<(), ParamError> {
    check_finite("eta", v)?;
    if v <= 1.0 {
        return Err(err(
            "eta",
            format!("an index of refraction must be greater than 1, got {v}"),
        ));
    }
    Ok(())
}

fn check_beta(field: &str, v: f32) -> Result<(), ParamError> {
    check_finite(field, v)?;
    if !(0.0..=1.0).contains(&v) {
        return Err(err(
            field,
            format!("a roughness must be in [0, 1], got {v}"),
        ));
    }
    Ok(())
}

/// σ_a of a fiber with the given eumelanin and pheomelanin concentrations (pbrt's
/// `SigmaAFromConcentration`; typical eumelanin: blonde 0.3, brown 1.3, black 8).
pub fn sigma_a_from_concentration(eumelanin: f32, pheomelanin: f32) -> Rgb {
    eumelanin * EUMELANIN_SIGMA_A + pheomelanin * PHEOMELANIN_SIGMA_A
}

/// σ_a that gives roughly the desired multiply-scattered color (linear RGB in (0, 1]) at
/// azimuthal roughness `beta_n` (pbrt's `SigmaAFromReflectance`, Chiang et al.'s fit).
pub fn sigma_a_from_reflectance(color: Rgb, beta_n: f32) -> Rgb {
    let b = beta_n;
    let denom = 5.969 - 0.215 * b + 2.532 * b * b - 10.73 * b.powi(3)
        + 5.574 * b.powi(4)
        + 0.245 * b.powi(5);
    let f = |c: f32| {
        let x = c.ln() / denom;
        x * x
    };
    Vec3::new(f(color.x), f(color.y), f(color.z))
}

// ---------------------------------------------------------------------------------------------
// The `--physical` parameter file.

/// Keys of a `--physical` parameter file.
const FIELDS: &[&str] = &[
    "sigma_a", "melanin", "color", "eta", "beta_m", "beta_n", "alpha",
];

/// The melanin concentrations of a `--physical` file (`"melanin": {..}`); omitted ones are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct MelaninSpec {
    #[serde(default)]
    eumelanin: f32,
    #[serde(default)]
    pheomelanin: f32,
}

/// How a parameter file gave the absorption.
#[derive(Clone, Copy, Debug)]
enum Absorption {
    SigmaA(Rgb),
    Melanin(MelaninSpec),
    Color(Rgb),
}

impl Absorption {
    fn key(&self) -> &'static str {
        match self {
            Absorption::SigmaA(_) => "sigma_a",
            Absorption::Melanin(_) => "melanin",
            Absorption::Color(_) => "color",
        }
    }
}

fn check_color(c: [f32; 3]) -> Result<(), ParamError> {
    for (name, v) in ["r", "g", "b"].iter().zip(c) {
        let field = format!("color.{name}");
        check_finite(&field, v)?;
        if !(v > 0.0 && v <= 1.0) {
            return Err(err(
                &field,
                format!("a reflectance color must be in (0, 1] (linear), got {v}"),
            ));
        }
    }
    Ok(())
}

struct ParamsVisitor;

impl<'de> Visitor<'de> for ParamsVisitor {
    type Value = PhysicalParams;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a physical hair parameter object with one of `sigma_a`, `melanin`, `color`")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PhysicalParams, A::Error> {
        // Errors are raised inside the map so that serde_json locates them (line, column).
        let located = |e: ParamError| de::Error::custom(e);
        let mut absorption: Option<Absorption> = None;
        let mut eta: Option<f32> = None;
        let mut beta_m: Option<f32> = None;
        let mut beta_n: Option<f32> = None;
        let mut alpha: Option<f32> = None;
        while let Some(key) = map.next_key::<String>()? {
            let new_abs = match key.as_str() {
                "sigma_a" => {
                    let v: [f32; 3] = map.next_value()?;
                    for (c, x) in ["r", "g", "b"].iter().zip(v) {
                        check_nonneg(&format!("sigma_a.{c}"), x).map_err(located)?;
                    }
                    Some(Absorption::SigmaA(Vec3::from(v)))
                }
                "melanin" => {
                    let m: MelaninSpec = map.next_value()?;
                    check_nonneg("melanin.eumelanin", m.eumelanin).map_err(located)?;
                    check_nonneg("melanin.pheomelanin", m.pheomelanin).map_err(located)?;
                    Some(Absorption::Melanin(m))
                }
                "color" => {
                    let c: [f32; 3] = map.next_value()?;
                    check_color(c).map_err(located)?;
                    Some(Absorption::Color(Vec3::from(c)))
                }
                "eta" | "beta_m" | "beta_n" | "alpha" => {
                    let v: f32 = map.next_value()?;
                    let slot = match key.as_str() {
                        "eta" => {
                            check_eta(v).map_err(located)?;
                            &mut eta
                        }
                        "beta_m" => {
                            check_beta("beta_m", v).map_err(located)?;
                            &mut beta_m
                        }
                        "beta_n" => {
                            check_beta("beta_n", v).map_err(located)?;
                            &mut beta_n
                        }
                        _ => {
                            check_finite("alpha", v).map_err(located)?;
                            &mut alpha
                        }
                    };
                    if slot.is_some() {
                        return Err(de::Error::duplicate_field(field_name(&key)));
                    }
                    *slot = Some(v);
                    None
                }
                other => return Err(de::Error::unknown_field(other, FIELDS)),
            };
            if let Some(a) = new_abs {
                if let Some(prev) = absorption {
                    if prev.key() == a.key() {
                        return Err(de::Error::duplicate_field(a.key()));
                    }
                    return Err(de::Error::custom(format!(
                        "give exactly one of `sigma_a`, `melanin`, `color`: both `{}` and `{}` given",
                        prev.key(),
                        a.key()
                    )));
                }
                absorption = Some(a);
            }
        }
        let d = PhysicalParams::default();
        let beta_n = beta_n.unwrap_or(d.beta_n);
        let sigma_a = match absorption {
            None => {
                return Err(de::Error::custom(
                    "give exactly one of `sigma_a`, `melanin` or `color` (none given)",
                ))
            }
            Some(Absorption::SigmaA(s)) => s,
            Some(Absorption::Melanin(m)) => sigma_a_from_concentration(m.eumelanin, m.pheomelanin),
            Some(Absorption::Color(c)) => sigma_a_from_reflectance(c, beta_n),
        };
        let p = PhysicalParams {
            sigma_a,
            eta: eta.unwrap_or(d.eta),
            beta_m: beta_m.unwrap_or(d.beta_m),
            beta_n,
            alpha_deg: alpha.unwrap_or(d.alpha_deg),
        };
        p.validate().map_err(located)?;
        Ok(p)
    }
}

fn field_name(key: &str) -> &'static str {
    FIELDS.iter().copied().find(|f| *f == key).unwrap_or("?")
}

impl<'de> Deserialize<'de> for PhysicalParams {
    /// Reads a `--physical` parameter file: exactly one of `"sigma_a": [r,g,b]`,
    /// `"melanin": {"eumelanin": x, "pheomelanin": y}`, `"color": [r,g,b]` (σ_a from the color at
    /// the file's β_n); optional `"eta"` (1.55), `"beta_m"` (0.3), `"beta_n"` (0.3), `"alpha"`
    /// (degrees, 2). Unknown fields are rejected.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(ParamsVisitor)
    }
}

impl Serialize for PhysicalParams {
    /// Writes the parameter-file form with an explicit `sigma_a` (reads back identically).
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Out {
            sigma_a: [f32; 3],
            eta: f32,
            beta_m: f32,
            beta_n: f32,
            alpha: f32,
        }
        Out {
            sigma_a: self.sigma_a.to_array(),
            eta: self.eta,
            beta_m: self.beta_m,
            beta_n: self.beta_n,
            alpha: self.alpha_deg,
        }
        .serialize(s)
    }
}

// ---------------------------------------------------------------------------------------------
// Evaluation.

/// The four lobes of the physical P for one pair of directions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhysicalSample {
    /// R, TT, TRT and the residual (all orders p ≥ 3), each already `f·|ω_i.z|`.
    pub lobes: [Rgb; LOBE_COUNT],
}

impl PhysicalSample {
    /// The total P, summed in the order R, TT, TRT, residual.
    #[inline]
    pub fn total(&self) -> Rgb {
        self.lobes[0] + self.lobes[1] + self.lobes[2] + self.lobes[3]
    }
}

/// A direction drawn by [`PhysicalHair::sample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalSampled {
    /// The sampled ω_i (toward the light, fiber frame, unit length).
    pub wi: Vec3,
    /// P(ω_o, ω_i) of all lobes.
    pub p: Rgb,
    /// Probability density of ω_i per unit solid angle (> 0).
    pub pdf: f32,
}

/// Lobe index of the residual (all orders p ≥ 3).
const RESIDUAL: usize = 3;

const LN_2PI: f32 = 1.837_877_1;
const SQRT_PI_OVER_8: f32 = 0.626_657_07;
const TWO_PI: f32 = 2.0 * PI;

/// pbrt's I0: the power series Σ_{i<10} x^(2i) / (4^i (i!)²), low by up to 2% near x = 12,
/// evaluated in x² by Horner's rule, per lane.
#[inline(always)]
fn i0_series(x: [f32; 4]) -> [f32; 4] {
    // 1/(4^i (i!)^2) for i = 0..9.
    const C: [f32; 10] = [
        1.0,
        0.25,
        1.562_5e-2,
        4.340_278e-4,
        6.781_684e-6,
        6.781_684e-8,
        4.709_503e-10,
        2.402_808e-12,
        9.385_97e-15,
        2.896_904e-17,
    ];
    let y = x.map(|x| x * x);
    let mut s = [C[9]; 4];
    for c in C[..9].iter().rev() {
        for l in 0..4 {
            s[l] = s[l] * y[l] + c;
        }
    }
    s
}

/// pbrt's dielectric Fresnel reflectance for light arriving from outside (η_i = 1) at
/// `cos_theta` ≥ 0; grazing incidence (cos θ = 0) reflects everything.
#[inline(always)]
fn fresnel_dielectric(cos_theta: f32, eta: f32, inv_eta2: f32) -> f32 {
    let c = cos_theta.clamp(-1.0, 1.0);
    if c <= 0.0 {
        return 1.0;
    }
    // sin²θ_t = sin²θ_i / η², without forming sin θ_i.
    let sin_t2 = (1.0 - c * c).max(0.0) * inv_eta2;
    if sin_t2 >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t2).sqrt();
    let r_parl = (eta * c - cos_t) / (eta * c + cos_t);
    let r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

#[inline(always)]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

#[inline(always)]
fn safe_asin(x: f32) -> f32 {
    x.clamp(-1.0, 1.0).asin()
}

#[inline(always)]
fn logistic_cdf(x: f32, s: f32) -> f32 {
    1.0 / (1.0 + (-x / s).exp())
}

/// Luminance weights of pbrt's `RGBSpectrum::y()`, used to choose a lobe when sampling.
const LUMINANCE: Rgb = Vec3::new(0.212_671, 0.715_160, 0.072_169);

/// The direction-dependent terms shared by eval, pdf and sample.
struct Terms {
    /// A_p (RGB) for p = 0..3.
    ap: [Rgb; LOBE_COUNT],
    /// M_p N_p for p = 0..2 and M_3/(2π).
    mn: [f32; LOBE_COUNT],
}

/// One shading point of the physical model: a parameter set at one offset h across the fiber,
/// with everything that does not depend on the directions computed once.
///
/// The four lobes' constants are stored lane by lane so that M_p of all lobes is computed
/// together (the compiler vectorizes the loops over lanes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalHair {
    /// Offset across the fiber in [−1, 1].
    h: f32,
    /// γ_o = asin h.
    gamma_o: f32,
    eta: f32,
    inv_eta: f32,
    eta2: f32,
    sigma_a: Rgb,
    /// Variance v_p per lobe.
    v: [f32; LOBE_COUNT],
    /// 1/v_p.
    inv_v: [f32; LOBE_COUNT],
    /// pbrt's `v <= .1` (M_p in log form) as 1.0, else 0.0: an f32 lane mask, so that the
    /// lane loops vectorize.
    log_form: [f32; LOBE_COUNT],
    /// Log form: 0.6931 + ln(1/(2v)). Direct form: 1/(2v sinh(1/v)).
    mp_k: [f32; LOBE_COUNT],
    /// e^(−2/v), for sampling M_p.
    exp_m2_over_v: [f32; LOBE_COUNT],
    /// sin and cos of each lobe's tilt of θ_o (−2α, +α, +4α, 0).
    tilt_sin: [f32; LOBE_COUNT],
    tilt_cos: [f32; LOBE_COUNT],
    /// Logistic scale s.
    s: f32,
    inv_s: f32,
    /// 1/(s (CDF(π) − CDF(−π))): the trimmed logistic's normalization.
    np_norm: f32,
    /// Logistic CDF at −π and the trimmed mass CDF(π) − CDF(−π), for sampling.
    cdf_lo: f32,
    cdf_mass: f32,
    /// cos γ_o, the Fresnel angle factor.
    cos_gamma_o: f32,
}

impl PhysicalHair {
    /// Prepares `p` at offset `h` (clamped to [−1, 1]; NaN reads as 0). β_m and β_n are clamped
    /// to [[`BETA_MIN`], 1] and η to at least [`ETA_MIN`]; other values are used as given
    /// (call [`PhysicalParams::validate`] first on user input).
    pub fn new(p: &PhysicalParams, h: f32) -> Self {
        let h = if h.is_nan() { 0.0 } else { h.clamp(-1.0, 1.0) };
        let bm = p.beta_m.clamp(BETA_MIN, 1.0);
        let bn = p.beta_n.clamp(BETA_MIN, 1.0);
        let eta = p.eta.max(ETA_MIN);

        let root_v0 = 0.726 * bm + 0.812 * bm * bm + 3.7 * bm.powi(20);
        let v0 = root_v0 * root_v0;
        let v = [v0, 0.25 * v0, 4.0 * v0, 4.0 * v0];
        let log_form = v.map(|v| if v <= 0.1 { 1.0 } else { 0.0 });
        // pbrt writes ln 2 as 0.6931; kept to match its numbers.
        #[allow(clippy::approx_constant)]
        const LN2_PBRT: f32 = 0.6931;
        let mp_k = v.map(|v| {
            if v <= 0.1 {
                LN2_PBRT + (1.0 / (2.0 * v)).ln()
            } else {
                let vd = v as f64;
                (1.0 / ((1.0 / vd).sinh() * 2.0 * vd)) as f32
            }
        });

        let s = SQRT_PI_OVER_8 * (0.265 * bn + 1.194 * bn * bn + 5.372 * bn.powi(22));
        let cdf_lo = logistic_cdf(-PI, s);
        let cdf_mass = logistic_cdf(PI, s) - cdf_lo;

        // sin and cos of 2^k α by pbrt's double-angle recurrence.
        let mut sin2k = [0.0f32; 3];
        let mut cos2k = [0.0f32; 3];
        sin2k[0] = p.alpha_deg.to_radians().sin();
        cos2k[0] = safe_sqrt(1.0 - sin2k[0] * sin2k[0]);
        for i in 1..3 {
            sin2k[i] = 2.0 * cos2k[i - 1] * sin2k[i - 1];
            cos2k[i] = cos2k[i - 1] * cos2k[i - 1] - sin2k[i - 1] * sin2k[i - 1];
        }

        PhysicalHair {
            h,
            gamma_o: safe_asin(h),
            eta,
            inv_eta: 1.0 / eta,
            eta2: eta * eta,
            sigma_a: p.sigma_a,
            v,
            inv_v: v.map(|v| 1.0 / v),
            log_form,
            mp_k,
            exp_m2_over_v: v.map(|v| (-2.0 / v).exp()),
            tilt_sin: [-sin2k[1], sin2k[0], sin2k[2], 0.0],
            tilt_cos: [cos2k[1], cos2k[0], cos2k[2], 1.0],
            s,
            inv_s: 1.0 / s,
            np_norm: 1.0 / (s * cdf_mass),
            cdf_lo,
            cdf_mass,
            cos_gamma_o: safe_sqrt(1.0 - h * h),
        }
    }

    /// The offset h across the fiber this point was prepared for.
    pub fn h(&self) -> f32 {
        self.h
    }

    /// The per-lobe projected scattering P(ω_o, ω_i) = f·|ω_i.z| (R, TT, TRT, residual).
    /// Directions in the fiber frame, used as given (not renormalised).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> PhysicalSample {
        let t = self.terms(wo, wi);
        PhysicalSample {
            lobes: [
                t.ap[0] * t.mn[0],
                t.ap[1] * t.mn[1],
                t.ap[2] * t.mn[2],
                t.ap[3] * t.mn[3],
            ],
        }
    }

    /// The density per unit solid angle with which [`PhysicalHair::sample`] draws ω_i
    /// (pbrt's `Pdf`: lobes chosen by the luminance of A_p).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let t = self.terms(wo, wi);
        let w = ap_pdf(&t.ap);
        w[0] * t.mn[0] + w[1] * t.mn[1] + w[2] * t.mn[2] + w[3] * t.mn[3]
    }

    /// Draws ω_i for ω_o from four uniform numbers in [0, 1) (pbrt's `Sample_f`: lobe by A_p
    /// with `u[0]`, φ from the trimmed logistic with `u[1]`, θ_i from M_p with `u[2]`, `u[3]`),
    /// with P and the pdf at the drawn direction. `None` when the drawn direction has no
    /// density (it cannot carry energy).
    pub fn sample(&self, wo: Vec3, u: [f32; 4]) -> Option<PhysicalSampled> {
        let sin_o = wo.x;
        let cos_o = safe_sqrt(1.0 - sin_o * sin_o);
        let phi_o = wo.z.atan2(wo.y);
        let geo = self.outgoing(sin_o, cos_o);
        let t = self.transmittance(geo.path);
        let ap = self.ap(cos_o, t);
        let w = ap_pdf(&ap);

        // Choose the lobe by A_p.
        let mut u0 = u[0];
        let mut p = 0;
        while p < RESIDUAL {
            if u0 < w[p] {
                break;
            }
            u0 -= w[p];
            p += 1;
        }

        // θ_i from M_p around the mirror direction of the tilted θ_o.
        let (ts, tc) = (self.tilt_sin[p], self.tilt_cos[p]);
        let sin_op = sin_o * tc + cos_o * ts;
        let cos_op = (cos_o * tc - sin_o * ts).abs();
        let u2 = u[2].max(1e-5);
        let cos_t = 1.0 + self.v[p] * (u2 + (1.0 - u2) * self.exp_m2_over_v[p]).ln();
        let sin_t = safe_sqrt(1.0 - cos_t * cos_t);
        let cos_phi = (TWO_PI * u[3]).cos();
        let sin_i = (-cos_t * sin_op + sin_t * cos_phi * cos_op).clamp(-1.0, 1.0);
        let cos_i = safe_sqrt(1.0 - sin_i * sin_i);

        let dphi = if p < RESIDUAL {
            self.phi_p(geo.gamma_t)[p] + self.sample_trimmed_logistic(u[1])
        } else {
            TWO_PI * u[1]
        };
        let (sp, cp) = (phi_o + dphi).sin_cos();
        let wi = Vec3::new(sin_i, cos_i * cp, cos_i * sp);

        let t = self.terms(wo, wi);
        let w = ap_pdf(&t.ap);
        let pdf = w[0] * t.mn[0] + w[1] * t.mn[1] + w[2] * t.mn[2] + w[3] * t.mn[3];
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        let pv = t.ap[0] * t.mn[0] + t.ap[1] * t.mn[1] + t.ap[2] * t.mn[2] + t.ap[3] * t.mn[3];
        Some(PhysicalSampled { wi, p: pv, pdf })
    }

    /// The logistic trimmed to [−π, π] (N_p about its center) at `d` wrapped to [−π, π].
    fn trimmed_logistic(&self, d: f32) -> f32 {
        let dw = (d - TWO_PI * (d / TWO_PI).round()).clamp(-PI, PI);
        let en = (-dw.abs() * self.inv_s).exp();
        let q = 1.0 + en;
        en * self.np_norm / (q * q)
    }

    /// Inverse CDF of the logistic trimmed to [−π, π].
    #[inline]
    fn sample_trimmed_logistic(&self, u: f32) -> f32 {
        let q = 1.0 / (u * self.cdf_mass + self.cdf_lo) - 1.0;
        let x = -self.s * q.max(0.0).ln();
        if x.is_nan() {
            return 0.0;
        }
        x.clamp(-PI, PI)
    }

    /// Refraction geometry of ω_o: γ_t and the path factor 2 cos γ_t / cos θ_t.
    #[inline(always)]
    fn outgoing(&self, sin_o: f32, cos_o: f32) -> Outgoing {
        let sin_t = sin_o * self.inv_eta;
        let cos_t = safe_sqrt(1.0 - sin_t * sin_t);
        // h / η' with η' = sqrt(η² − sin²θ_o)/cos θ_o, written to stay finite at cos θ_o = 0.
        let sin_gt = self.h * cos_o / safe_sqrt(self.eta2 - sin_o * sin_o);
        let cos_gt = safe_sqrt(1.0 - sin_gt * sin_gt);
        Outgoing {
            gamma_t: lanes::asin(sin_gt),
            path: 2.0 * cos_gt / cos_t,
        }
    }

    /// Transmittance T of one pass through the fiber.
    #[inline(always)]
    fn transmittance(&self, path: f32) -> Rgb {
        let x = -self.sigma_a * path;
        Vec3::from(lanes::exp(x.to_array()))
    }

    /// Attenuations A_0..A_3 (A_3 the sum of all orders ≥ 3) for transmittance `t`.
    #[inline(always)]
    fn ap(&self, cos_o: f32, t: Rgb) -> [Rgb; LOBE_COUNT] {
        let f = fresnel_dielectric(
            cos_o * self.cos_gamma_o,
            self.eta,
            self.inv_eta * self.inv_eta,
        );
        let t = Vec3A::from(t);
        let a1 = (1.0 - f) * (1.0 - f) * t;
        let tf = t * f;
        let a2 = a1 * tf;
        let denom = Vec3A::ONE - tf;
        // f T = 1 only when A_2 = 0 as well (f = 1): the residual's limit there is 0.
        let a3 = Vec3A::select(denom.cmpgt(Vec3A::ZERO), a2 * tf / denom, Vec3A::ZERO);
        let (a1, a2, a3) = (Vec3::from(a1), Vec3::from(a2), Vec3::from(a3));
        [Vec3::splat(f), a1, a2, a3]
    }

    /// Φ(p) = 2p γ_t − 2γ_o + pπ for p = 0, 1, 2: the azimuths where the lobes leave.
    #[inline(always)]
    fn phi_p(&self, gamma_t: f32) -> [f32; 3] {
        let g = -2.0 * self.gamma_o;
        [g, 2.0 * gamma_t + g + PI, 4.0 * gamma_t + g + TWO_PI]
    }

    /// M_p of the four lobes as `e^x[l] · mul[l]` (the exponentials left to the caller, which
    /// batches them), lane by lane; the scale tilt rotates θ_o by −2α (R), +α (TT), +4α (TRT)
    /// through pbrt's double-angle terms, and not for the residual.
    #[inline(always)]
    fn mp_exponents(&self, sin_o: f32, cos_o: f32, sin_i: f32, cos_i: f32) -> ([f32; 4], [f32; 4]) {
        let mut cc = [0.0f32; 4];
        let mut ss = [0.0f32; 4];
        let mut a = [0.0f32; 4];
        let mut larg = [0.0f32; 4];
        for l in 0..4 {
            let sin_op = sin_o * self.tilt_cos[l] + cos_o * self.tilt_sin[l];
            let cos_op = (cos_o * self.tilt_cos[l] - sin_o * self.tilt_sin[l]).abs();
            cc[l] = cos_i * cos_op;
            ss[l] = sin_i * sin_op;
            a[l] = cc[l] * self.inv_v[l];
        }
        let i0 = i0_series(a);
        for l in 0..4 {
            // pbrt's log I0 switches to its asymptote above 12.
            larg[l] = if a[l] > 12.0 { a[l] } else { i0[l] };
        }
        let lg = lanes::ln(larg);
        let mut x = [0.0f32; 4];
        let mut mul = [0.0f32; 4];
        for l in 0..4 {
            let iv = self.inv_v[l];
            // Asymptote (correction 1/(16x)), with a − b − 1/v formed before scaling by 1/v
            // so that its large terms cancel exactly.
            let asym = (cc[l] - ss[l] - 1.0) * iv + 0.5 * (-LN_2PI - lg[l] + 0.125 / a[l]);
            let series = lg[l] - (ss[l] + 1.0) * iv;
            let log_e = if a[l] > 12.0 { asym } else { series } + self.mp_k[l];
            let log_form = self.log_form[l] != 0.0;
            x[l] = if log_form { log_e } else { -ss[l] * iv };
            mul[l] = if log_form { 1.0 } else { i0[l] * self.mp_k[l] };
        }
        (x, mul)
    }

    #[inline(always)]
    fn terms(&self, wo: Vec3, wi: Vec3) -> Terms {
        let sin_o = wo.x;
        let cos_o = safe_sqrt(1.0 - sin_o * sin_o);
        let sin_i = wi.x;
        let cos_i = safe_sqrt(1.0 - sin_i * sin_i);
        // φ = φ_i − φ_o in one atan2 of the azimuthal cross and dot products.
        let phi = lanes::atan2(wo.y * wi.z - wo.z * wi.y, wo.y * wi.y + wo.z * wi.z);
        let geo = self.outgoing(sin_o, cos_o);

        // One batch of exponentials, lanes 0..4: M_p's exponent; 4..7: the logistics'
        // e^(−|Δφ|/s); 8..11: −σ_a·path for T per channel.
        let (mx, mul) = self.mp_exponents(sin_o, cos_o, sin_i, cos_i);
        let mut x = [0.0f32; 12];
        x[..4].copy_from_slice(&mx);
        let phis = self.phi_p(geo.gamma_t);
        for l in 0..3 {
            let d = phi - phis[l];
            // Δφ wrapped to [−π, π].
            let k = lanes::round([d * (1.0 / TWO_PI)])[0];
            let dw = (d - TWO_PI * k).clamp(-PI, PI);
            x[4 + l] = -dw.abs() * self.inv_s;
        }
        let sx = -self.sigma_a * geo.path;
        x[8] = sx.x;
        x[9] = sx.y;
        x[10] = sx.z;
        let e = lanes::exp(x);
        let ap = self.ap(cos_o, Vec3::new(e[8], e[9], e[10]));

        let mut mn = [0.0f32; 4];
        for l in 0..3 {
            let en = e[4 + l];
            let q = 1.0 + en;
            mn[l] = e[l] * mul[l] * (en * self.np_norm / (q * q));
        }
        mn[RESIDUAL] = e[RESIDUAL] * mul[RESIDUAL] * (0.5 / PI);
        Terms { ap, mn }
    }
}

struct Outgoing {
    gamma_t: f32,
    path: f32,
}

/// Lobe probabilities from A_p by luminance (pbrt's `ComputeApPdf`).
#[inline(always)]
fn ap_pdf(ap: &[Rgb; LOBE_COUNT]) -> [f32; LOBE_COUNT] {
    let y = ap.map(|a| a.dot(LUMINANCE));
    let sum = y[0] + y[1] + y[2] + y[3];
    if sum > 0.0 {
        let inv = 1.0 / sum;
        y.map(|v| v * inv)
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}
