//! Dual scattering (Zinke et al. 2008) on the normalized AFC function, with the artist's
//! forward / back scattering adjustments (model.md §4, seed pseudo code).
//!
//! Colors and intensities enter every integral linearly, so the only tables are per *lobe
//! shape*: the longitudinal integrals `L_X(θ)` of R, TT and TRT over the incident inclination
//! and the azimuthal integrals of R/TRT, TT and the glint (see [`crate::energy`]). A
//! [`TableCache`] keeps them by shape; [`DualAfc::new`] only looks them up and stores the
//! lobe weights C_X·I_X, so a color map never rebuilds a table. Per shading point and light the
//! per-channel quantities (ā_f, ā_b, ᾱ, β̄², A_b, Δ_b, σ_b) follow from one interpolated table
//! row and the weights.

use crate::afc::{
    AfcLobesSpec, AfcParams, AfcSample, GlintsSpec, LobeSpec, PreparedAfc, TtLobeSpec,
};
use crate::energy::{normalization_scale, AzimuthalIntegrals, LobeShapes, Normalization};
use crate::frame::PairAngles;
use crate::physical::{PhysicalFarField, PhysicalHair, PhysicalParams, PhysicalSample};
use crate::{check_finite, check_finite_rgb, ParamError, Rgb};
use glam::{Vec3, Vec3A};
use serde::{Deserialize, Serialize, Serializer};
use std::collections::HashMap;
use std::f32::consts::{FRAC_PI_2, PI};
use std::sync::{Arc, RwLock};

/// Default forward-scattering density factor d_f.
pub const DEFAULT_D_F: f32 = 0.7;
/// Default back-scattering density factor d_b.
pub const DEFAULT_D_B: f32 = 0.7;

/// The artist controls of multiple scattering (model.md §4) and its own lobe set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MultipleParams {
    /// Forward scattering color C_Forward (linear RGB).
    pub forward_color: Rgb,
    /// Forward scattering intensity I_Forward.
    pub forward_intensity: f32,
    /// Back scattering color C_Back (linear RGB).
    pub back_color: Rgb,
    /// Back scattering intensity I_Back.
    pub back_intensity: f32,
    /// Back scattering longitudinal shift α_Back (degrees; positive moves the lobe up).
    #[serde(rename = "back_shift")]
    pub back_shift_deg: f32,
    /// Back scattering longitudinal width β_Back (degrees; positive widens, negative narrows).
    #[serde(rename = "back_width")]
    pub back_width_deg: f32,
    /// Forward scattering density factor d_f.
    pub d_f: f32,
    /// Back scattering density factor d_b.
    pub d_b: f32,
    /// Normalization of the multiple-scattering lobes.
    pub normalization: Normalization,
    /// Linked (true): the multiple-scattering lobes mirror the single-scattering set.
    pub linked: bool,
    /// The multiple-scattering lobe set; used only when `linked` is false.
    #[serde(serialize_with = "serialize_lobes")]
    pub lobes: AfcParams,
}

impl Default for MultipleParams {
    /// No adjustment (C = 1, I = 1, α_Back = β_Back = 0), d_f = d_b = 0.7, bound, linked.
    fn default() -> Self {
        MultipleParams {
            forward_color: Vec3::ONE,
            forward_intensity: 1.0,
            back_color: Vec3::ONE,
            back_intensity: 1.0,
            back_shift_deg: 0.0,
            back_width_deg: 0.0,
            d_f: DEFAULT_D_F,
            d_b: DEFAULT_D_B,
            normalization: Normalization::Bound,
            linked: true,
            lobes: AfcParams::default(),
        }
    }
}

impl MultipleParams {
    /// Rejects NaN and ±inf (naming the field as written in a parameter file, `multiple.…`);
    /// any other finite value is accepted, including a negative back width (which narrows).
    pub fn validate(&self) -> Result<(), ParamError> {
        check_finite_rgb("multiple.forward_color", self.forward_color)?;
        check_finite("multiple.forward_intensity", self.forward_intensity)?;
        check_finite_rgb("multiple.back_color", self.back_color)?;
        check_finite("multiple.back_intensity", self.back_intensity)?;
        check_finite("multiple.back_shift", self.back_shift_deg)?;
        check_finite("multiple.back_width", self.back_width_deg)?;
        check_finite("multiple.d_f", self.d_f)?;
        check_finite("multiple.d_b", self.d_b)?;
        self.lobes.validate().map_err(|e| ParamError {
            field: format!("multiple.lobes.{}", e.field),
            message: e.message,
        })
    }

    /// The lobe set the multiple-scattering computation reads: `single` when linked.
    pub fn lobe_set<'a>(&'a self, single: &'a AfcParams) -> &'a AfcParams {
        if self.linked {
            single
        } else {
            &self.lobes
        }
    }
}

fn serialize_lobes<S: Serializer>(p: &AfcParams, s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Lobes<'a> {
        r: &'a crate::afc::Lobe,
        tt: &'a crate::afc::TtLobe,
        trt: &'a crate::afc::Lobe,
        glints: &'a crate::afc::Glints,
    }
    Lobes {
        r: &p.r,
        tt: &p.tt,
        trt: &p.trt,
        glints: &p.glints,
    }
    .serialize(s)
}

/// An AFC material: the single-scattering controls and optional multiple scattering.
///
/// Deserializes from a whole `--afc` parameter file (the AFC fields plus an optional
/// `"multiple"` object; unknown fields are errors); `multiple.lobes` fields not given take the
/// single set's values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "AfcMaterialSpec")]
pub struct AfcMaterial {
    /// Single-scattering controls.
    #[serde(flatten)]
    pub single: AfcParams,
    /// Multiple-scattering controls; `None` renders single scattering only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multiple: Option<MultipleParams>,
}

impl AfcMaterial {
    /// Validates both parameter sets, naming the offending field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.single.validate()?;
        if let Some(m) = &self.multiple {
            m.validate()?;
        }
        Ok(())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AfcMaterialSpec {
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
    #[serde(default)]
    multiple: Option<MultipleSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MultipleSpec {
    forward_color: Option<Rgb>,
    forward_intensity: Option<f32>,
    back_color: Option<Rgb>,
    back_intensity: Option<f32>,
    back_shift: Option<f32>,
    back_width: Option<f32>,
    d_f: Option<f32>,
    d_b: Option<f32>,
    normalization: Option<Normalization>,
    linked: Option<bool>,
    #[serde(default)]
    lobes: AfcLobesSpec,
}

impl From<AfcMaterialSpec> for AfcMaterial {
    fn from(s: AfcMaterialSpec) -> Self {
        let lobes = AfcLobesSpec {
            r: s.r,
            tt: s.tt,
            trt: s.trt,
            glints: s.glints,
        };
        let single = lobes.resolve(s.seed);
        let multiple = s.multiple.map(|m| {
            let d = MultipleParams::default();
            MultipleParams {
                forward_color: m.forward_color.unwrap_or(d.forward_color),
                forward_intensity: m.forward_intensity.unwrap_or(d.forward_intensity),
                back_color: m.back_color.unwrap_or(d.back_color),
                back_intensity: m.back_intensity.unwrap_or(d.back_intensity),
                back_shift_deg: m.back_shift.unwrap_or(d.back_shift_deg),
                back_width_deg: m.back_width.unwrap_or(d.back_width_deg),
                d_f: m.d_f.unwrap_or(d.d_f),
                d_b: m.d_b.unwrap_or(d.d_b),
                normalization: m.normalization.unwrap_or(d.normalization),
                linked: m.linked.unwrap_or(d.linked),
                lobes: m.lobes.apply(&single),
            }
        });
        AfcMaterial { single, multiple }
    }
}

/// The global (path) terms of one light at a shading point, filled by the renderer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardScatter {
    /// Forward transmittance T_f per channel (d_f included).
    pub t_f: Rgb,
    /// Accumulated forward variance σ_f² per channel (radians²).
    pub sigma_f2: Rgb,
    /// Direct fraction δ: 1 with no hair in front, 0 behind whole hairs.
    pub delta: f32,
}

impl ForwardScatter {
    /// No hair between the point and the light: T_f = 1, δ = 1, so the global term vanishes.
    pub fn none() -> Self {
        ForwardScatter {
            t_f: Vec3::ONE,
            sigma_f2: Vec3::ZERO,
            delta: 1.0,
        }
    }
}

impl Default for ForwardScatter {
    fn default() -> Self {
        Self::none()
    }
}

/// Intervals of a table in each grazing band 80° < |θ| ≤ 90° (0.25° apart: the energy of
/// the 1/cos² θ_d lobes rises steeply there).
const END_INTERVALS: usize = 40;
/// Intervals of a table over |θ| ≤ 80° (1.43° apart).
const MAIN_INTERVALS: usize = 112;
/// Where the grazing bands start (radians).
const MAIN_HALF: f32 = 80.0 * PI / 180.0;

/// Number of entries of a table over the incident inclination θ ∈ [−π/2, π/2]: 1.43° apart for
/// |θ| ≤ 80°, 0.25° apart beyond.
pub const TABLE_SIZE: usize = 2 * END_INTERVALS + MAIN_INTERVALS + 1;

/// The inclination (radians) of table entry `k` (< [`TABLE_SIZE`]).
pub fn table_theta(k: usize) -> f64 {
    let half = f64::from(MAIN_HALF);
    let h_end = (std::f64::consts::FRAC_PI_2 - half) / END_INTERVALS as f64;
    let h_main = 2.0 * half / MAIN_INTERVALS as f64;
    if k <= END_INTERVALS {
        -std::f64::consts::FRAC_PI_2 + h_end * k as f64
    } else if k <= END_INTERVALS + MAIN_INTERVALS {
        -half + h_main * (k - END_INTERVALS) as f64
    } else {
        half + h_end * (k - END_INTERVALS - MAIN_INTERVALS) as f64
    }
}

/// The interval and the interpolation weight of `theta` in a table (clamped to ±π/2; NaN reads
/// the first entry rather than garbage).
#[inline]
fn table_lookup(theta: f32) -> (usize, f32) {
    // Reciprocal spacings: a multiplication where a division would sit on the critical path.
    const INV_H_END: f32 = END_INTERVALS as f32 / (FRAC_PI_2 - MAIN_HALF);
    const INV_H_MAIN: f32 = MAIN_INTERVALS as f32 / (2.0 * MAIN_HALF);
    let (x, base, n) = if theta < -MAIN_HALF {
        ((theta + FRAC_PI_2) * INV_H_END, 0, END_INTERVALS)
    } else if theta <= MAIN_HALF {
        (
            (theta + MAIN_HALF) * INV_H_MAIN,
            END_INTERVALS,
            MAIN_INTERVALS,
        )
    } else {
        (
            (theta - MAIN_HALF) * INV_H_END,
            END_INTERVALS + MAIN_INTERVALS,
            END_INTERVALS,
        )
    };
    let x = x.clamp(0.0, n as f32);
    // x is in [0, n]: the 32-bit conversion is exact and one instruction (usize is not).
    let i = (x as i32 as usize).min(n - 1);
    (base + i, x - i as i32 as f32)
}

/// The precomputed integrals of one lobe shape (no colors, no intensities).
#[derive(Clone, Debug, PartialEq)]
pub struct LobeTables {
    /// The shapes the tables were built for (radians).
    pub shapes: LobeShapes,
    /// Azimuthal integrals `[back, forward]` of R/TRT, TT and the glint.
    pub azimuthal: AzimuthalIntegrals,
    /// `N^G_X = (2/π) ∫_{π/2}^{π} N'_X` of R (= TRT), TT and the glint (per unit I_G).
    pub n_g: [f32; 3],
    /// `L_X(θ)` of R, TT, TRT at the [`TABLE_SIZE`] inclinations [`table_theta`].
    pub longitudinal: Vec<[f32; 3]>,
}

impl LobeTables {
    /// Builds the tables of the lobe shapes of `p` (its colors and intensities are ignored).
    pub fn build(p: &AfcParams) -> Self {
        let shapes = LobeShapes::of(p);
        let azimuthal = shapes.azimuthal();
        let longitudinal = (0..TABLE_SIZE)
            .map(|k| shapes.longitudinal(table_theta(k)))
            .collect();
        // N^G = (2/π) ∫_{π/2}^{π} N' dφ; the stored forward integrals cover both signs of φ.
        let n_g = [
            azimuthal.r[1] / PI,
            azimuthal.tt[1] / PI,
            azimuthal.glint[1] / PI,
        ];
        LobeTables {
            shapes,
            azimuthal,
            n_g,
            longitudinal,
        }
    }

    /// `L_X(θ)` of R, TT, TRT, linearly interpolated at `theta` (radians, clamped to ±π/2).
    #[inline]
    pub fn longitudinal_at(&self, theta: f32) -> [f32; 3] {
        let (i, t) = table_lookup(theta);
        let (a, b) = (self.longitudinal[i], self.longitudinal[i + 1]);
        [
            a[0] + (b[0] - a[0]) * t,
            a[1] + (b[1] - a[1]) * t,
            a[2] + (b[2] - a[2]) * t,
        ]
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct ShapeKey([u32; 10]);

impl ShapeKey {
    fn of(p: &AfcParams) -> Self {
        ShapeKey(
            [
                p.r.shift,
                p.r.width,
                p.tt.shift,
                p.tt.width,
                p.tt.azimuthal_width,
                p.trt.shift,
                p.trt.width,
                p.glints.azimuthal_width,
                p.glints.angle_min,
                p.glints.angle_max,
            ]
            .map(|v| (v + 0.0).to_bits()), // + 0.0 folds −0 into +0
        )
    }
}

/// Most lobe shapes kept; a shape map varying per strand beyond this starts the cache afresh.
const CACHE_CAPACITY: usize = 4096;

/// Lobe-shape tables shared by every shading point (thread-safe, shared by reference).
#[derive(Debug, Default)]
pub struct TableCache {
    map: RwLock<HashMap<ShapeKey, Arc<LobeTables>>>,
    physical: RwLock<HashMap<[u32; 7], Arc<PhysicalTables>>>,
    far: RwLock<HashMap<[u32; 7], Arc<PhysicalFarField>>>,
}

/// A physical parameter set as a map key (−0 folded into +0).
fn physical_key(p: &PhysicalParams) -> [u32; 7] {
    [
        p.sigma_a.x,
        p.sigma_a.y,
        p.sigma_a.z,
        p.eta,
        p.beta_m,
        p.beta_n,
        p.alpha_deg,
    ]
    .map(|v| (v + 0.0).to_bits())
}

/// The entry of `key` in `map`, built by `build` on first use (the map starts afresh at
/// [`CACHE_CAPACITY`] entries).
fn cached<K: std::hash::Hash + Eq, T>(
    map: &RwLock<HashMap<K, Arc<T>>>,
    key: K,
    build: impl FnOnce() -> T,
) -> Arc<T> {
    {
        let m = map.read().unwrap_or_else(|e| e.into_inner());
        if let Some(t) = m.get(&key) {
            return Arc::clone(t);
        }
    }
    let value = Arc::new(build());
    let mut m = map.write().unwrap_or_else(|e| e.into_inner());
    if m.len() >= CACHE_CAPACITY {
        m.clear();
    }
    Arc::clone(m.entry(key).or_insert(value))
}

impl TableCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The tables of the lobe shapes of `p`, built on first use.
    pub fn get(&self, p: &AfcParams) -> Arc<LobeTables> {
        cached(&self.map, ShapeKey::of(p), || LobeTables::build(p))
    }

    /// The physical dual-scattering tables of `p`, built on first use.
    pub fn get_physical(&self, p: &PhysicalParams) -> Arc<PhysicalTables> {
        cached(&self.physical, physical_key(p), || PhysicalTables::build(p))
    }

    /// The far field (the average over the fiber) of `p`, built on first use.
    pub fn get_far_field(&self, p: &PhysicalParams) -> Arc<PhysicalFarField> {
        cached(&self.far, physical_key(p), || PhysicalFarField::build(p))
    }

    /// Number of lobe shapes held.
    pub fn len(&self) -> usize {
        self.map.read().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// Whether no table has been built yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The per-channel dual-scattering quantities at one incident inclination.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualTerms {
    /// The normalization factor applied (1/max(1, max E) or 1/max E).
    pub scale: f32,
    /// Forward attenuation ā_f (normalized).
    pub a_f: Rgb,
    /// Backward attenuation ā_b (normalized); ā_f + ā_b = E after normalization.
    pub a_b: Rgb,
    /// Mean forward shift ᾱ_f (radians).
    pub alpha_f: Rgb,
    /// Mean backward shift ᾱ_b (radians).
    pub alpha_b: Rgb,
    /// Mean forward variance β̄_f² (radians²).
    pub beta_f2: Rgb,
    /// Mean backward variance β̄_b² (radians²).
    pub beta_b2: Rgb,
    /// Average back-scattering attenuation A_b.
    pub big_a_b: Rgb,
    /// Average back-scattering shift Δ_b (radians).
    pub delta_b: Rgb,
    /// Average back-scattering standard deviation σ_b (radians).
    pub sigma_b: Rgb,
}

/// [`DualTerms`] as the evaluation carries them: channels in SIMD registers, converted to
/// the public form only when asked for.
#[derive(Clone, Copy, Debug)]
struct Terms {
    scale: f32,
    a_f: Vec3A,
    a_b: Vec3A,
    alpha_f: Vec3A,
    alpha_b: Vec3A,
    beta_f2: Vec3A,
    beta_b2: Vec3A,
    big_a_b: Vec3A,
    delta_b: Vec3A,
    sigma_b: Vec3A,
}

impl From<Terms> for DualTerms {
    fn from(t: Terms) -> Self {
        DualTerms {
            scale: t.scale,
            a_f: t.a_f.into(),
            a_b: t.a_b.into(),
            alpha_f: t.alpha_f.into(),
            alpha_b: t.alpha_b.into(),
            beta_f2: t.beta_f2.into(),
            beta_b2: t.beta_b2.into(),
            big_a_b: t.big_a_b.into(),
            delta_b: t.delta_b.into(),
            sigma_b: t.sigma_b.into(),
        }
    }
}

/// Largest attenuation fed to the A_b / Δ_b / σ_b formulas, which diverge as ā_f → 1.
const A_MAX: f32 = 0.9999;

/// A_b, Δ_b, σ_b of model.md §4 from ā_f, ā_b, ᾱ_f, ᾱ_b, β̄_f², β̄_b² (one channel, radians).
///
/// Inputs are clamped to the physical range (ā ≥ 0, ā_f + ā_b ≤ 1, variances ≥ 0) so that
/// beyond-physical parameters stay finite.
#[inline]
pub fn back_scatter_terms(
    a_f: f32,
    a_b: f32,
    alpha_f: f32,
    alpha_b: f32,
    beta_f2: f32,
    beta_b2: f32,
    d_b: f32,
) -> (f32, f32, f32) {
    let v = Vec3A::splat;
    let (a, d, s) = back_scatter_terms_rgb(
        v(a_f),
        v(a_b),
        v(alpha_f),
        v(alpha_b),
        v(beta_f2),
        v(beta_b2),
        d_b,
    );
    (a.x, d.x, s.x)
}

/// [`back_scatter_terms`] for the three channels at once (SIMD where it helps).
#[inline]
fn back_scatter_terms_rgb(
    a_f: Vec3A,
    a_b: Vec3A,
    alpha_f: Vec3A,
    alpha_b: Vec3A,
    beta_f2: Vec3A,
    beta_b2: Vec3A,
    d_b: f32,
) -> (Vec3A, Vec3A, Vec3A) {
    // max(NaN, 0) is 0 here (SSE returns the second operand), so NaN inputs read as 0.
    let af = a_f.max(Vec3A::ZERO).min(Vec3A::splat(A_MAX));
    let ab = a_b.max(Vec3A::ZERO).min(Vec3A::ONE - af);
    let bf2 = beta_f2.max(Vec3A::ZERO);
    let bb2 = beta_b2.max(Vec3A::ZERO);
    let af2 = af * af;
    let ab2 = ab * ab;
    let ab3 = ab2 * ab;
    let one = Vec3A::ONE - af2;
    let one2 = one * one;
    let inv_one = one.recip();
    let inv_one2 = inv_one * inv_one;
    let inv_one3 = inv_one2 * inv_one;
    let big_a = ab * af2 * inv_one + ab3 * af2 * inv_one3;
    let delta = alpha_b * (Vec3A::ONE - 2.0 * ab2 * inv_one2)
        + alpha_f * (2.0 * one2 + 4.0 * af2 * ab2) * inv_one3;
    let lead = Vec3A::ONE + d_b * af2;
    let s1 = (2.0 * bf2 + bb2).sqrt();
    let s3 = (2.0 * bf2 + 3.0 * bb2).sqrt();
    let den = ab + ab3 * (2.0 * bf2.sqrt() + 3.0 * bb2.sqrt());
    let num = ab * s1 + ab3 * s3;
    // ā_b → 0: the limit.
    let ok = den.cmpgt(Vec3A::splat(1e-30));
    let ratio = Vec3A::select(ok, num / den.max(Vec3A::splat(1e-30)), s1);
    (big_a, delta, lead * ratio)
}

/// Δ_b and σ_b of the back-scattering paths of the same layered model summed exactly, for
/// the physical model (one channel per lane; A_b as published, which is that sum already).
///
/// Zinke's A_b sums two families of paths: one backward event with 2k forward events (k in,
/// k out), weight ā_b x^k for x = ā_f², and three backward events with 2u forward events,
/// weight ā_b³ C(u + 1, 2) x^u. The published Δ_b and σ_b count two forward events per path
/// whatever x is, but the mean count is 2 / (1 − x) and 2 (1 + 2x) / (1 − x): light hair
/// (ā_f → 1) back-scatters through many hairs, its lobe shifted and widened by each. Here a
/// path of m forward and b backward events has mean `m ᾱ_f + b ᾱ_b` and variance
/// `m β̄_f² + b β̄_b²`; the families' counts m have the moments above (variances 4x / (1 − x)²
/// and 12x / (1 − x)²), and Δ_b, σ_b² are the mean and variance of that mixture.
#[inline]
fn path_series_shift_width(
    a_f: Vec3A,
    a_b: Vec3A,
    alpha_f: Vec3A,
    alpha_b: Vec3A,
    beta_f2: Vec3A,
    beta_b2: Vec3A,
) -> (Vec3A, Vec3A) {
    let af = a_f.max(Vec3A::ZERO).min(Vec3A::splat(A_MAX));
    let ab = a_b.max(Vec3A::ZERO).min(Vec3A::ONE - af);
    let bf2 = beta_f2.max(Vec3A::ZERO);
    let bb2 = beta_b2.max(Vec3A::ZERO);
    let x = af * af;
    let inv = (Vec3A::ONE - x).recip();
    // Family weights without their common factor ā_b x / (1 − x): 1 and ā_b² / (1 − x)².
    let w1 = Vec3A::ONE;
    let w3 = ab * ab * inv * inv;
    let m1 = 2.0 * inv;
    let m3 = 2.0 * (Vec3A::ONE + 2.0 * x) * inv;
    let var_m1 = 4.0 * x * inv * inv;
    let var_m3 = 12.0 * x * inv * inv;
    let mean1 = m1 * alpha_f + alpha_b;
    let mean3 = m3 * alpha_f + 3.0 * alpha_b;
    let var1 = m1 * bf2 + bb2 + var_m1 * alpha_f * alpha_f;
    let var3 = m3 * bf2 + 3.0 * bb2 + var_m3 * alpha_f * alpha_f;
    let w = w1 + w3;
    let mean = (w1 * mean1 + w3 * mean3) / w;
    let second = (w1 * (var1 + mean1 * mean1) + w3 * (var3 + mean3 * mean3)) / w;
    (mean, (second - mean * mean).max(Vec3A::ZERO).sqrt())
}

/// Smallest variance of a back-scattering lobe after narrowing: (0.5°)².
const MIN_BACK_VAR: f32 = (0.5 * PI / 180.0) * (0.5 * PI / 180.0);

/// `v ⊕ β` of model.md §4: widen by β² (β ≥ 0) or narrow (β < 0) to no less than (0.5°)²,
/// never wider than v.
#[inline]
pub fn widen(v: f32, beta: f32) -> f32 {
    if beta >= 0.0 {
        v + beta * beta
    } else {
        (v - beta * beta).max(MIN_BACK_VAR).min(v)
    }
}

/// Smallest variance used in a Gaussian (keeps g finite when every width is zero).
const MIN_VAR: f32 = 1e-12;

/// The artist adjustments of dual scattering, prepared (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Adjust {
    forward: Rgb,
    back: Rgb,
    back_shift: f32,
    back_width: f32,
}

impl Adjust {
    fn of(m: &MultipleParams) -> Self {
        Adjust {
            forward: m.forward_color * m.forward_intensity,
            back: m.back_color * m.back_intensity,
            back_shift: m.back_shift_deg.to_radians(),
            back_width: m.back_width_deg.to_radians(),
        }
    }
}

/// One shading point's prepared dual scattering of an AFC material.
#[derive(Clone, Debug)]
pub struct DualAfc {
    single: PreparedAfc,
    tables: Arc<LobeTables>,
    /// Longitudinal shifts (radians) of R, TT, TRT of the multiple-scattering set.
    shift: [f32; 3],
    /// Longitudinal variances (radians²) of R, TT, TRT.
    var: [f32; 3],
    /// Per longitudinal shape (R, TT, TRT with its glint), the factors that turn `L_X(θ)` into
    /// the backward and forward integrals and their shift and variance moments:
    /// `[back, forward, back·α, forward·α, back·β², forward·β²]`.
    coef: [[Vec3A; 3]; 6],
    /// `Σ w_X N_X^G` per longitudinal shape, for the forward-scattering term.
    scatter_w: [Vec3A; 3],
    adjust: Adjust,
    d_f: f32,
    d_b: f32,
    normalization: Normalization,
    /// The θ_i-dependent terms per table inclination, for a material shading many points
    /// ([`DualAfc::tabulated`]); `None` computes them per evaluation.
    per_theta: Option<Arc<[BackForward]>>,
}

/// What the back and forward scattering parts need at one incident inclination, with the
/// artist adjustments folded in: the moments, the normalization and the A_b / Δ_b / σ_b
/// formulas reduced to per-channel factors.
#[derive(Clone, Copy, Debug)]
struct BackForward {
    /// Normalized ā_f, clamped at 0 (the light passed on by each hair in front).
    a_f: Vec3A,
    /// β̄_f², clamped at 0.
    beta_f2: Vec3A,
    /// Δ_b + α_Back (radians).
    back_center: Vec3A,
    /// σ_b² (radians²), before the artist's width.
    var_b: Vec3A,
    /// C_Back I_Back A_b.
    back_weight: Vec3A,
    /// C_Forward I_Forward × the normalization scale.
    forward_weight: Vec3A,
    /// 1 / (σ_b² ⊕ β_Back) of the direct back scattering.
    direct_inv_var: Vec3A,
    /// 1 / sqrt(2π (σ_b² ⊕ β_Back)), its unit-area normalization.
    direct_norm: Vec3A,
}

impl BackForward {
    #[inline]
    fn of(t: &Terms, adjust: Option<&Adjust>) -> Self {
        let (back, forward, back_shift, back_width) = match adjust {
            Some(a) => (
                Vec3A::from(a.back),
                Vec3A::from(a.forward),
                a.back_shift,
                a.back_width,
            ),
            None => (Vec3A::ONE, Vec3A::ONE, 0.0, 0.0),
        };
        let var_b = t.sigma_b * t.sigma_b;
        let direct_inv_var = Vec3A::ONE / widen3(var_b, back_width).max(Vec3A::splat(MIN_VAR));
        BackForward {
            a_f: t.a_f.max(Vec3A::ZERO),
            beta_f2: t.beta_f2.max(Vec3A::ZERO),
            back_center: t.delta_b + Vec3A::splat(back_shift),
            var_b,
            back_weight: back * t.big_a_b,
            forward_weight: forward * t.scale,
            direct_inv_var,
            direct_norm: (direct_inv_var * (0.5 / PI)).sqrt(),
        }
    }

    /// `self + (next − self) t` per field.
    #[inline(always)]
    fn lerp(&self, next: &Self, t: f32) -> Self {
        let l = |a: Vec3A, b: Vec3A| a + (b - a) * t;
        BackForward {
            a_f: l(self.a_f, next.a_f),
            beta_f2: l(self.beta_f2, next.beta_f2),
            back_center: l(self.back_center, next.back_center),
            var_b: l(self.var_b, next.var_b),
            back_weight: l(self.back_weight, next.back_weight),
            forward_weight: l(self.forward_weight, next.forward_weight),
            direct_inv_var: l(self.direct_inv_var, next.direct_inv_var),
            direct_norm: l(self.direct_norm, next.direct_norm),
        }
    }
}

/// Dual scattering of one light: the single-scattering parts (already × δ) and the back and
/// forward scattering parts, all projected scattering P.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DualSample {
    /// Single scattering × δ.
    pub single: AfcSample,
    /// Back scattering (direct and through the hairs in front).
    pub back: Rgb,
    /// Forward scattering through the hairs in front.
    pub forward: Rgb,
}

impl DualSample {
    /// The total P: single-scattering parts, then back, then forward.
    #[inline]
    pub fn total(&self) -> Rgb {
        self.single.total() + self.back + self.forward
    }
}

impl DualAfc {
    /// Prepares dual scattering for `single` with the multiple-scattering controls `multiple`;
    /// cheap when the lobe shapes are already in `cache`.
    pub fn new(single: &AfcParams, multiple: &MultipleParams, cache: &TableCache) -> Self {
        let set = multiple.lobe_set(single);
        let tables = cache.get(set);
        let m = PreparedAfc::new(set);
        let sh = &tables.shapes;
        let shift = sh.shift.map(|v| v as f32);
        let var = sh.width.map(|v| (v * v) as f32);
        let az = &tables.azimuthal;
        let n_g = &tables.n_g;
        // Colors enter linearly: fold the weights into the per-shape azimuthal integrals once.
        let per_shape = |side: usize| {
            [
                Vec3A::from(m.w_r * az.r[side]),
                Vec3A::from(m.w_tt * az.tt[side]),
                Vec3A::from(m.w_trt * az.r[side] + m.w_glint * az.glint[side]),
            ]
        };
        let (b, f) = (per_shape(0), per_shape(1));
        let times = |c: [Vec3A; 3], v: [f32; 3]| [c[0] * v[0], c[1] * v[1], c[2] * v[2]];
        DualAfc {
            single: PreparedAfc::new(single),
            shift,
            var,
            coef: [
                b,
                f,
                times(b, shift),
                times(f, shift),
                times(b, var),
                times(f, var),
            ],
            scatter_w: [
                m.w_r * n_g[0],
                m.w_tt * n_g[1],
                m.w_trt * n_g[0] + m.w_glint * n_g[2],
            ]
            .map(Vec3A::from),
            tables,
            adjust: Adjust::of(multiple),
            d_f: multiple.d_f,
            d_b: multiple.d_b,
            normalization: multiple.normalization,
            per_theta: None,
        }
    }

    /// This material with its θ_i-dependent terms tabulated at the [`TABLE_SIZE`] table
    /// inclinations (a few microseconds): worth it for a material that shades many points, such as a
    /// constant material over a whole image, not for one prepared per point. Each evaluation
    /// then interpolates the final per-channel factors instead of combining the moments and
    /// running the A_b / Δ_b / σ_b formulas; the two agree to the interpolation error.
    pub fn tabulated(mut self) -> Self {
        let rows: Vec<BackForward> = (0..TABLE_SIZE)
            .map(|k| {
                let t = self.attenuations_of(self.tables.longitudinal[k]);
                BackForward::of(
                    &with_back_terms(t, self.d_b, BackSeries::Published),
                    Some(&self.adjust),
                )
            })
            .collect();
        self.per_theta = Some(rows.into());
        self
    }

    /// Whether [`DualAfc::tabulated`] made this material.
    pub fn is_tabulated(&self) -> bool {
        self.per_theta.is_some()
    }

    /// The factors of the back and forward scattering parts at θ_i: interpolated from the
    /// per-θ table when there is one.
    #[inline(always)]
    fn back_forward(&self, theta_i: f32, adjust: Option<&Adjust>) -> BackForward {
        match &self.per_theta {
            Some(rows) if adjust.is_some() => {
                let (i, t) = table_lookup(theta_i);
                rows[i].lerp(&rows[i + 1], t)
            }
            _ => BackForward::of(
                &with_back_terms(self.attenuations(theta_i), self.d_b, BackSeries::Published),
                adjust,
            ),
        }
    }

    /// The lobe-shape tables in use.
    pub fn tables(&self) -> &LobeTables {
        &self.tables
    }

    /// The prepared single-scattering function.
    pub fn single(&self) -> &PreparedAfc {
        &self.single
    }

    /// ā_f, ā_b, their mean shifts and variances and the normalization scale at θ_i, without
    /// the A_b / Δ_b / σ_b formulas.
    #[inline]
    fn attenuations(&self, theta_i: f32) -> Terms {
        self.attenuations_of(self.tables.longitudinal_at(theta_i))
    }

    /// [`DualAfc::attenuations`] from the longitudinal integrals `L_X` of R, TT, TRT.
    #[inline]
    fn attenuations_of(&self, [l0, l1, l2]: [f32; 3]) -> Terms {
        let m = |c: &[Vec3A; 3]| c[0] * l0 + c[1] * l1 + c[2] * l2;
        let [b, f, bs, fs, bv, fv] = &self.coef;
        from_moments([m(b), m(f), m(bs), m(fs), m(bv), m(fv)], self.normalization)
    }

    /// Every per-channel dual-scattering quantity at the incident inclination `theta_i`.
    #[inline]
    pub fn terms(&self, theta_i: f32) -> DualTerms {
        with_back_terms(self.attenuations(theta_i), self.d_b, BackSeries::Published).into()
    }

    /// How this hair shadows a diffuse surface behind it (ā_f averaged over inclinations).
    pub fn surface_shadow(&self) -> SurfaceShadow {
        SurfaceShadow {
            d_f: self.d_f,
            a_f: mean_over_inclination(|th| self.attenuations(th).a_f),
        }
    }

    /// Global terms behind exactly `n` hairs on the ray (production approximation):
    /// `T_f = d_f ā_f(θ_i)^n`, `σ_f² = n β̄_f²(θ_i)` for n ≥ 1, blending linearly from "no
    /// hair" below 1 (see [`exact_count`]; the eval contract's `hairs_in_front`).
    pub fn forward_from_hair_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        exact_count(n, self.d_f, || {
            let b = self.back_forward(theta_i, Some(&self.adjust));
            (b.a_f, b.beta_f2)
        })
    }

    /// Global terms for an expected `n` hairs in front (a deep opacity map's count), as the
    /// expectation over a Poisson hair count of mean n (see [`expected_count`]).
    pub fn forward_from_expected_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        expected_count(n, self.d_f, || {
            let b = self.back_forward(theta_i, Some(&self.adjust));
            (b.a_f, b.beta_f2)
        })
    }

    /// Global terms accumulated over the individual hairs crossed toward the light, given the
    /// inclination of the light direction at each: `T_f = d_f Π ā_f(θ_k)`, `σ_f² = Σ β̄_f²(θ_k)`.
    pub fn forward_accumulate(&self, thetas: &[f32]) -> ForwardScatter {
        accumulate(thetas, self.d_f, |th| self.attenuations(th))
    }

    /// P of one light: single scattering × δ plus back and forward scattering (model.md §4).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, strand: u32, fs: &ForwardScatter) -> DualSample {
        self.eval_with(wo, wi, strand, fs, Some(&self.adjust))
    }

    /// [`DualAfc::eval`] with the artist adjustments applied, or skipped entirely (`None`).
    #[inline]
    fn eval_with(
        &self,
        wo: Vec3,
        wi: Vec3,
        strand: u32,
        fs: &ForwardScatter,
        adjust: Option<&Adjust>,
    ) -> DualSample {
        let a = PairAngles::of(wo, wi);
        self.eval_pair(&a, strand, fs, adjust, None)
    }

    /// The global terms for `n` hairs in front of the light ω_i and P of that light in one
    /// call: the same as [`DualAfc::forward_from_hair_count`] at `PairAngles::of(wo, wi).theta_i`
    /// followed by [`DualAfc::eval`], bit for bit, with the table lookup shared (cheaper).
    #[inline]
    pub fn eval_hair_count(&self, wo: Vec3, wi: Vec3, strand: u32, n: f32) -> DualSample {
        let a = PairAngles::of(wo, wi);
        let bf = self.back_forward(a.theta_i, Some(&self.adjust));
        let fs = exact_count(n, self.d_f, || (bf.a_f, bf.beta_f2));
        self.eval_pair(&a, strand, &fs, Some(&self.adjust), Some(bf))
    }

    /// [`DualAfc::eval_hair_count`] for an expected count `n`
    /// ([`DualAfc::forward_from_expected_count`]): the renderer's call.
    #[inline]
    pub fn eval_expected_count(&self, wo: Vec3, wi: Vec3, strand: u32, n: f32) -> DualSample {
        let a = PairAngles::of(wo, wi);
        let bf = self.back_forward(a.theta_i, Some(&self.adjust));
        let fs = expected_count(n, self.d_f, || (bf.a_f, bf.beta_f2));
        self.eval_pair(&a, strand, &fs, Some(&self.adjust), Some(bf))
    }

    #[inline]
    fn eval_pair(
        &self,
        a: &PairAngles,
        strand: u32,
        fs: &ForwardScatter,
        adjust: Option<&Adjust>,
        bf: Option<BackForward>,
    ) -> DualSample {
        let a = *a;
        let g = Globals::of(fs);
        let mut out = DualSample::default();
        if g.has_direct {
            out.single = self
                .single
                .eval_angles(&a, self.single.glint_angle(strand))
                .scaled(Vec3::splat(g.delta));
        }
        if g.has_direct || g.has_scatter {
            let bf = bf.unwrap_or_else(|| self.back_forward(a.theta_i, adjust));
            let back_width = adjust.map_or(0.0, |adj| adj.back_width);
            let lobes = [0, 1, 2].map(|k| ScatterLobe {
                weight: self.scatter_w[k],
                shift: self.shift[k],
                var: self.var[k],
            });
            let (back, forward) = assemble(
                &a,
                &bf,
                &g,
                Mix {
                    back_width,
                    d_f: self.d_f,
                    d_b: self.d_b,
                    spread: Spread::UnitHeight,
                },
                &lobes,
            );
            out.back = back;
            out.forward = forward;
        }
        out
    }
}

/// ā_f, ā_b (normalized), mean shifts and variances from per-lobe backward and forward
/// integrals (weights included): each lobe counts by its share of the integral per channel.
#[inline]
fn combine_lobes(
    back: &[Rgb],
    fwd: &[Rgb],
    shift: &[f32],
    var: &[f32],
    mode: Normalization,
) -> Terms {
    let (mut eb, mut ef) = (Vec3A::ZERO, Vec3A::ZERO);
    let (mut sb, mut sf) = (Vec3A::ZERO, Vec3A::ZERO);
    let (mut vb, mut vf) = (Vec3A::ZERO, Vec3A::ZERO);
    for k in 0..back.len() {
        let (b, f) = (Vec3A::from(back[k]), Vec3A::from(fwd[k]));
        eb += b;
        ef += f;
        sb += b * shift[k];
        sf += f * shift[k];
        vb += b * var[k];
        vf += f * var[k];
    }
    from_moments([eb, ef, sb, sf, vb, vf], mode)
}

/// ā_f, ā_b (normalized), mean shifts and variances from the summed integrals
/// `[back, forward, back·α, forward·α, back·β², forward·β²]`.
#[inline]
fn from_moments(m: [Vec3A; 6], mode: Normalization) -> Terms {
    let [eb, ef, sb, sf, vb, vf] = m;
    let scale = normalization_scale((eb + ef).into(), mode);
    // A channel without energy has no mean: 0 (its lobes are 0 anyway).
    let inv = |e: Vec3A| {
        let ok = e.abs().cmpgt(Vec3A::splat(1e-30));
        Vec3A::select(
            ok,
            Vec3A::ONE / Vec3A::select(ok, e, Vec3A::ONE),
            Vec3A::ZERO,
        )
    };
    let (inv_f, inv_b) = (inv(ef), inv(eb));
    Terms {
        scale,
        a_f: ef * scale,
        a_b: eb * scale,
        alpha_f: sf * inv_f,
        alpha_b: sb * inv_b,
        beta_f2: vf * inv_f,
        beta_b2: vb * inv_b,
        big_a_b: Vec3A::ZERO,
        delta_b: Vec3A::ZERO,
        sigma_b: Vec3A::ZERO,
    }
}

/// Which Δ_b and σ_b the back scattering uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BackSeries {
    /// Zinke's published approximations (model.md §4; the AFC look and the eval contract).
    Published,
    /// The same path series summed exactly ([`path_series_shift_width`]; the physical model).
    Summed,
}

/// `t` with A_b, Δ_b, σ_b filled in per channel.
#[inline]
fn with_back_terms(mut t: Terms, d_b: f32, series: BackSeries) -> Terms {
    let (a, mut d, mut s) = back_scatter_terms_rgb(
        t.a_f, t.a_b, t.alpha_f, t.alpha_b, t.beta_f2, t.beta_b2, d_b,
    );
    if series == BackSeries::Summed {
        (d, s) = path_series_shift_width(t.a_f, t.a_b, t.alpha_f, t.alpha_b, t.beta_f2, t.beta_b2);
    }
    t.big_a_b = a;
    t.delta_b = d;
    t.sigma_b = s;
    t
}

/// Below e^−69 ≈ 1e-30 the light through the hairs in front is 0: smaller values only turn
/// the products of the global term into subnormal floats, which are slow.
const LN_MIN_THROUGH: f32 = -69.0;

/// A hair count as the global terms read it: `None` for no hair (n ≤ 0 or NaN), else n capped
/// at a million (a huge count is as dark as that).
#[inline]
fn hairs_in_front(n: f32) -> Option<f32> {
    (n > 0.0).then(|| n.min(1e6))
}

/// The global terms of a light behind exactly `n` hairs on the ray (the production
/// approximation of the eval contract): `T_f = d_f ā_f^n`, `σ_f² = n β̄_f²`, δ = 0 for n ≥ 1; for
/// 0 < n < 1 both blend linearly from "no hair" (T_f = δ = 1), so T_f and δ are continuous and
/// T_f − δ ≥ 0. `forward` gives the clamped ā_f and β̄_f² at θ_i.
#[inline]
fn exact_count(n: f32, d_f: f32, forward: impl FnOnce() -> (Vec3A, Vec3A)) -> ForwardScatter {
    let Some(n) = hairs_in_front(n) else {
        return ForwardScatter::none();
    };
    let (af, beta_f2) = forward();
    // A hair passes on at most what reaches it: ā_f ≤ 1 (as in `expected_count`). Only
    // beyond-physical controls exceed it — a negative color or intensity makes a channel's ā_b
    // negative and its ā_f larger than the energy E ≤ 1 — and ā_f^n then overflowed to inf
    // (NaN after the products) behind many hairs (found by scripts/fuzz). Non-negative
    // controls give ā_f ≤ 1 already (ā_f + ā_b = E ≤ 1 after normalization, ā_b ≥ 0), so
    // for them this changes nothing.
    let af = af.min(Vec3A::ONE);
    let sigma_f2 = (beta_f2 * n).into();
    if n < 1.0 {
        ForwardScatter {
            t_f: (Vec3A::splat(1.0 - n) + af * (d_f * n)).into(),
            sigma_f2,
            delta: 1.0 - n,
        }
    } else {
        ForwardScatter {
            t_f: (crate::lanes::pow3(af, n, LN_MIN_THROUGH) * d_f).into(),
            sigma_f2,
            delta: 0.0,
        }
    }
}

/// The global terms of a light for an expected count `n` of hairs in front.
///
/// A deep opacity map gives the mean number of hairs crossed over its filter footprint, not
/// the count on one ray. For hairs placed independently the count N is Poisson of mean n, and
/// the terms are expectations over it (exact for that distribution, with no interpolation):
/// - direct fraction `δ = P(N = 0) = e^−n`;
/// - forward transmittance `T_f = δ + d_f E[ā_f^N; N ≥ 1] = δ + d_f (e^−n(1−ā_f) − e^−n)`, so
///   `T_f − δ ≥ 0`, T_f = δ = 1 at n = 0, and both are smooth in n;
/// - spread `σ_f² = N̄ β̄_f²` with N̄ the count weighted by what it lets through,
///   `E[N ā_f^N; N ≥ 1] / E[ā_f^N; N ≥ 1] = x / (1 − e^−x)` for `x = n ā_f` (1 for one thin
///   hair, about n ā_f behind many).
///
/// `forward` gives the clamped ā_f and β̄_f² at θ_i (asked for only when there is hair).
#[inline]
fn expected_count(n: f32, d_f: f32, forward: impl FnOnce() -> (Vec3A, Vec3A)) -> ForwardScatter {
    use crate::simd::F4;
    let Some(n) = hairs_in_front(n) else {
        return ForwardScatter::none();
    };
    let (af, beta_f2) = forward();
    let af = af.min(Vec3A::ONE);
    let x = af * n;
    // Lanes 0..3: e^(x − n) = e^−n(1−ā_f) per channel; lane 3: e^−n. Then e^−x for N̄.
    let floor = F4::splat(LN_MIN_THROUGH);
    let arg = F4::from_array([x.x - n, x.y - n, x.z - n, -n]);
    let e = arg
        .gt(floor)
        .select(crate::lanes::exp4(arg), F4::splat(0.0))
        .to_array();
    let e_minus_x = crate::lanes::exp4(F4::from_vec3a(-x)).to_vec3a();
    let delta = e[3];
    // e^(x−n) − e^−n = e^−n (e^x − 1): for small x the difference cancels, use e^x − 1 ≈ x + x²/2.
    let small = x.cmplt(Vec3A::splat(1e-3));
    let through = Vec3A::select(
        small,
        delta * x * (Vec3A::ONE + 0.5 * x),
        (Vec3A::new(e[0], e[1], e[2]) - Vec3A::splat(delta)).max(Vec3A::ZERO),
    );
    let weighted_count = Vec3A::select(
        small,
        Vec3A::ONE + 0.5 * x,
        x / (Vec3A::ONE - e_minus_x).max(Vec3A::splat(1e-6)),
    );
    ForwardScatter {
        t_f: (Vec3A::splat(delta) + through * d_f).into(),
        sigma_f2: (beta_f2 * weighted_count).into(),
        delta,
    }
}

/// The global terms of single scattering behind an expected `n` hairs: only the direct
/// fraction δ = e^−n of [`expected_count`] (T_f = δ: nothing is scattered forward).
#[inline]
pub fn direct_only(n: f32) -> ForwardScatter {
    let Some(n) = hairs_in_front(n) else {
        return ForwardScatter::none();
    };
    let delta = crate::lanes::exp4(crate::simd::F4::splat(-n)).to_array()[0];
    ForwardScatter {
        t_f: Vec3::splat(delta),
        sigma_f2: Vec3::ZERO,
        delta,
    }
}

/// How hair in front of a diffuse surface (the head) shadows it: what each hair passes on
/// forward, averaged over the light's inclination, and the density factor d_f.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceShadow {
    /// d_f (0: the hair passes on nothing but its gaps, as in single scattering).
    pub d_f: f32,
    /// ā_f averaged over inclinations.
    pub a_f: Rgb,
}

impl SurfaceShadow {
    /// Only the gaps between hairs let light through (single scattering's visibility).
    pub const DIRECT_ONLY: SurfaceShadow = SurfaceShadow {
        d_f: 0.0,
        a_f: Vec3::ZERO,
    };

    /// The fraction of a light reaching the surface behind an expected `n` hairs: T_f of
    /// [`expected_count`], `δ + d_f (e^−n(1−ā_f) − e^−n)`. A diffuse surface integrates over the
    /// directions the hairs spread the light into, so σ_f² does not matter to it.
    pub fn transmittance(&self, n: f32) -> Rgb {
        expected_count(n, self.d_f, || {
            (Vec3A::from(self.a_f).max(Vec3A::ZERO), Vec3A::ZERO)
        })
        .t_f
    }
}

/// ā_f averaged over the inclination of the light to randomly oriented hair (density cos θ/2
/// on [−π/2, π/2]), by Gauss–Legendre quadrature of `a_f(θ)` (4 panels of 16 nodes).
fn mean_over_inclination(a_f: impl Fn(f32) -> Vec3A) -> Rgb {
    let nodes = crate::energy::gauss_legendre_rule(
        -std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2,
        4,
    );
    let mut sum = Vec3A::ZERO;
    for (theta, w) in nodes {
        sum += a_f(theta as f32).max(Vec3A::ZERO) * (0.5 * w * theta.cos()) as f32;
    }
    sum.into()
}

fn accumulate(thetas: &[f32], d_f: f32, terms: impl Fn(f32) -> Terms) -> ForwardScatter {
    if thetas.is_empty() {
        return ForwardScatter::none();
    }
    let mut t_f = Vec3A::splat(d_f);
    let mut sigma_f2 = Vec3A::ZERO;
    for &th in thetas {
        let t = terms(th);
        // ā_f ≤ 1, as in `exact_count` (beyond-physical controls can exceed it).
        t_f *= t.a_f.max(Vec3A::ZERO).min(Vec3A::ONE);
        sigma_f2 += t.beta_f2.max(Vec3A::ZERO);
    }
    ForwardScatter {
        t_f: t_f.into(),
        sigma_f2: sigma_f2.into(),
        delta: 0.0,
    }
}

/// The global terms of one light, sanitized.
struct Globals {
    delta: f32,
    /// T_f − δ (≥ 0).
    through: Vec3A,
    sigma_f2: Vec3A,
    has_direct: bool,
    has_scatter: bool,
}

impl Globals {
    #[inline]
    fn of(fs: &ForwardScatter) -> Self {
        let delta = if fs.delta.is_nan() {
            0.0
        } else {
            fs.delta.clamp(0.0, 1.0)
        };
        let through = (Vec3A::from(fs.t_f) - Vec3A::splat(delta)).max(Vec3A::ZERO);
        Globals {
            delta,
            through,
            sigma_f2: Vec3A::from(fs.sigma_f2).max(Vec3A::ZERO),
            has_direct: delta > 0.0,
            has_scatter: through.max_element() > 0.0,
        }
    }
}

/// One lobe of the forward-scattering term `Σ_X w_X M_X^G N_X^G`: its weight `w_X N_X^G`
/// (before normalization), longitudinal shift (radians) and variance (radians²).
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScatterLobe {
    weight: Vec3A,
    shift: f32,
    var: f32,
}

/// The constants [`assemble`] mixes the lobes with: the artist's back-scatter width (radians),
/// the density factors and how lobes widen.
#[derive(Clone, Copy, Debug)]
struct Mix {
    back_width: f32,
    d_f: f32,
    d_b: f32,
    spread: Spread,
}

/// How the forward-scattering lobes widen by the spread σ_f² of the light that reached the point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Spread {
    /// The seed's `M_X^G = g'(θ_h − α_X, β_X² + σ_f²)`: unit height, so the lobe's energy grows
    /// with the spread (the AFC look, as the seed's pseudo code writes it).
    UnitHeight,
    /// Zinke's unit-area `g`: the widened lobe keeps its energy, `g'` scaled by
    /// `β_X / sqrt(β_X² + σ_f²)` (the physical model, which must conserve energy).
    ///
    /// Both scattering terms are then halved, because the published forms count each lobe's
    /// energy twice over the incident directions the renderer integrates: the back lobe is a
    /// unit-area density in θ_h but is integrated over θ_i, and dθ_i = 2 dθ_h; the forward
    /// lobes' N^G averages the forward half of the azimuths and is applied over all of them.
    /// Measured: in a slab of parallel strands (the layered model's own geometry) the back and
    /// forward parts were each 2.0× the path tracer's indirect light, in every channel and
    /// image region alike (docs/GROUNDTRUTH.md).
    UnitArea,
}

/// The back and forward scattering parts of P (model.md §4) given the factors at θ_i and the
/// forward-scattering lobes. The three channels go side by side in SIMD lanes (one division,
/// square root and batch of exponentials per Gaussian, not one per channel).
#[inline]
fn assemble(
    a: &PairAngles,
    bf: &BackForward,
    g: &Globals,
    mix: Mix,
    lobes: &[ScatterLobe],
) -> (Rgb, Rgb) {
    let Mix {
        back_width,
        d_f,
        d_b,
        spread,
    } = mix;
    use crate::lanes::gauss3;
    // P = f cos θ_i; every f of §4 carries 1/cos² θ_d.
    let k = a.projection;
    // x = θ_h − Δ_b − α_Back per channel.
    let x = Vec3A::splat(a.theta_h) - bf.back_center;
    let half_x2 = -0.5 * x * x;
    let mut back = Vec3A::ZERO;
    let mut forward = Vec3A::ZERO;
    // Unit-area lobes of the physical model count only the θ_h that θ_o can reach.
    let reach = |center: Vec3A, inv_var: Vec3A| match spread {
        Spread::UnitHeight => Vec3A::ONE,
        Spread::UnitArea => reachable_mass(a.theta_o, center, inv_var).recip(),
    };
    // The physical model counts each lobe's energy once over the incident directions the
    // renderer integrates (see `Spread::UnitArea`); the published forms count it twice.
    let measure = match spread {
        Spread::UnitHeight => 1.0,
        Spread::UnitArea => 0.5,
    };
    if g.has_direct {
        // A unit-area Gaussian g(x, σ_b² ⊕ β_Back).
        let gb = gauss3(half_x2 * bf.direct_inv_var)
            * bf.direct_norm
            * reach(bf.back_center, bf.direct_inv_var);
        // δ d_b f_back^direct cos θ_i, f_back = C I 2 A_b g / (π cos² θ_d).
        back += bf.back_weight * gb * (2.0 / PI * g.delta * d_b * k * measure);
    }
    if g.has_scatter {
        let sf2 = g.sigma_f2;
        let inv_v = Vec3A::ONE / widen3(bf.var_b + sf2, back_width).max(Vec3A::splat(MIN_VAR));
        let gb =
            gauss3(half_x2 * inv_v) * (inv_v * (0.5 / PI)).sqrt() * reach(bf.back_center, inv_v);
        // (T_f − δ) d_f π d_b f_back^scatter cos θ_i: the π cancels f_back's 1/π.
        let through = g.through;
        back += bf.back_weight * gb * through * (2.0 * d_f * d_b * k * measure);
        let mut sum = Vec3A::ZERO;
        for lobe in lobes {
            let d = a.theta_h - lobe.shift;
            let h = Vec3A::splat(-0.5 * d * d);
            // Unit-height g'(θ_h − α_X, β_X² + σ_f²), or its unit-area form.
            let widened = (Vec3A::splat(lobe.var) + sf2).max(Vec3A::splat(MIN_VAR));
            let arg = h / widened;
            let height = match spread {
                Spread::UnitHeight => Vec3A::ONE,
                Spread::UnitArea => {
                    (Vec3A::splat(lobe.var.max(MIN_VAR)) / widened).sqrt()
                        * reach(Vec3A::splat(lobe.shift), widened.recip())
                }
            };
            sum += lobe.weight * height * gauss3(arg);
        }
        forward = sum * bf.forward_weight * through * (d_f * k * measure);
    }
    (back.into(), forward.into())
}

/// Least mass [`reachable_mass`] reports: a lobe centered far outside the reachable θ_h is not
/// inflated by more than 20×.
const MASS_FLOOR: f32 = 0.05;

/// The mass of a unit-area Gaussian of mean `center` and variance `1 / inv_var` (per channel)
/// over the half angles θ_h = (θ_i + θ_o)/2 that incident inclinations θ_i ∈ [−π/2, π/2] reach
/// at `theta_o`, at least [`MASS_FLOOR`]. A lobe wider than that range (behind many hairs)
/// loses the rest of its energy, and more of it the more the fiber points at the viewer.
#[inline]
fn reachable_mass(theta_o: f32, center: Vec3A, inv_var: Vec3A) -> Vec3A {
    let lo = Vec3A::splat(0.5 * (theta_o - FRAC_PI_2));
    let hi = Vec3A::splat(0.5 * (theta_o + FRAC_PI_2));
    let s = (0.5 * inv_var).sqrt();
    (0.5 * (erf3((hi - center) * s) - erf3((lo - center) * s))).max(Vec3A::splat(MASS_FLOOR))
}

/// erf per lane (Abramowitz and Stegun 7.1.26, within 1.5e-7).
#[inline]
fn erf3(x: Vec3A) -> Vec3A {
    let ax = x.abs();
    let t = (Vec3A::ONE + 0.327_591_1 * ax).recip();
    let poly = t
        * (0.254_829_6
            + t * (-0.284_496_74 + t * (1.421_413_7 + t * (-1.453_152_1 + t * 1.061_405_4))));
    let e = crate::lanes::gauss3(-(ax * ax));
    let y = Vec3A::ONE - poly * e;
    Vec3A::select(x.cmplt(Vec3A::ZERO), -y, y)
}

/// [`widen`] per channel.
#[inline]
fn widen3(v: Vec3A, beta: f32) -> Vec3A {
    let b2 = Vec3A::splat(beta * beta);
    if beta >= 0.0 {
        v + b2
    } else {
        (v - b2).max(Vec3A::splat(MIN_BACK_VAR)).min(v)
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
    fn default_adjustments_are_bit_identical_to_none() {
        let cache = TableCache::new();
        let single = AfcParams::default();
        let d = DualAfc::new(&single, &MultipleParams::default(), &cache);
        for (i, n) in [0.0f32, 0.3, 1.0, 2.5, 7.0].iter().enumerate() {
            for k in 0..50 {
                let wo = dir(-80.0 + 3.3 * k as f32, 7.0 * k as f32);
                let wi = dir(70.0 - 2.9 * k as f32, -11.0 * k as f32 + 40.0 * i as f32);
                let fs = d.forward_from_hair_count(DirAngles::of(wi).theta, *n);
                let a = d.eval(wo, wi, k, &fs);
                let b = d.eval_with(wo, wi, k, &fs, None);
                assert_eq!(a, b, "n = {n}, k = {k}");
            }
        }
    }

    use crate::frame::DirAngles;
}

// ---------------------------------------------------------------------------------------------
// Dual scattering of the physical model.

/// Number of offsets h across the fiber the physical tables average over (two 16-point
/// Gauss–Legendre panels on [−1, 1]).
const PHYSICAL_H_PANELS: usize = 2;
/// Gauss–Legendre panels of the θ_i lines (over [−π/2, π/2]).
const PHYSICAL_THETA_PANELS: usize = 12;
/// Gauss–Legendre panels of the φ lines (over [−π, π]).
const PHYSICAL_PHI_PANELS: usize = 8;

/// One table row of the physical dual scattering: per lobe (R, TT, TRT, residual) the
/// h-averaged backward and forward integrals and the lobe's mean θ_h and θ_h variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalRow {
    /// ∫ P_p dω_i over |φ| < π/2, averaged over h, per lobe.
    pub back: [Rgb; 4],
    /// ∫ P_p dω_i over |φ| > π/2, averaged over h, per lobe.
    pub forward: [Rgb; 4],
    /// Mean θ_h of each lobe (radians).
    pub shift: [f32; 4],
    /// Variance of θ_h of each lobe (radians²).
    pub var: [f32; 4],
    /// `w_p N^G_p` of each lobe for the forward-scattering term: the forward integral over
    /// π L(θ) of a unit-height Gaussian of the lobe's θ_h moments, as for an AFC lobe.
    pub scatter: [Rgb; 4],
}

/// Physical dual-scattering tables over θ (the inclination of the fixed direction, which
/// [`PhysicalDual`] reads at the light's θ_i as [`DualAfc`] does).
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicalTables {
    /// [`TABLE_SIZE`] rows at the inclinations [`table_theta`].
    pub rows: Vec<PhysicalRow>,
}

fn dir_f32(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(
        theta.sin() as f32,
        (theta.cos() * phi.cos()) as f32,
        (theta.cos() * phi.sin()) as f32,
    )
}

impl PhysicalTables {
    /// Builds the tables of `p` by deterministic quadrature of [`PhysicalHair::eval`].
    ///
    /// Each lobe is separable, `P_p = M_p(θ_i, θ_o) A_p(θ_o, h) N_p(φ; θ_o, h)`: one θ_i line
    /// gives each M_p's integral, its peak and its θ_h moments; for every h, one φ line through
    /// each lobe's peak gives A_p ∫N_p, forward and backward.
    pub fn build(p: &PhysicalParams) -> Self {
        use std::f64::consts::{FRAC_PI_2 as H, PI as P};
        let theta_nodes = crate::energy::gauss_legendre_rule(-H, H, PHYSICAL_THETA_PANELS);
        let phi_nodes = crate::energy::gauss_legendre_rule(-P, P, PHYSICAL_PHI_PANELS);
        let h_nodes = crate::energy::gauss_legendre_rule(-1.0, 1.0, PHYSICAL_H_PANELS);
        let hairs: Vec<(PhysicalHair, f64)> = h_nodes
            .iter()
            .map(|&(h, w)| (PhysicalHair::new(p, h as f32), w))
            .collect();
        let center = PhysicalHair::new(p, 0.0);
        let rows = (0..TABLE_SIZE)
            .map(|k| {
                // Directions exactly along the fiber carry no energy; stay just inside.
                let theta_o = table_theta(k).clamp(-H + 1e-3, H - 1e-3);
                let wo = dir_f32(theta_o, 0.0);
                // θ_i line at h = 0, summing a few azimuths so no lobe is at a zero of N_p.
                let mut line = vec![[0f64; 4]; theta_nodes.len()];
                for (slot, &(ti, _)) in line.iter_mut().zip(&theta_nodes) {
                    for phi in [0.0, 0.5 * P, -0.5 * P, P] {
                        let s = center.eval(wo, dir_f32(ti, phi));
                        for (l, v) in slot.iter_mut().zip(s.lobes) {
                            *l += f64::from(v.x + v.y + v.z);
                        }
                    }
                }
                let mut row = PhysicalRow {
                    back: [Vec3::ZERO; 4],
                    forward: [Vec3::ZERO; 4],
                    shift: [0.0; 4],
                    var: [0.0; 4],
                    scatter: [Vec3::ZERO; 4],
                };
                // The θ_i line's moments per lobe: ∫ S cos θ_i, θ_h mean and variance, peak.
                let mut ratio = [0f64; 4];
                let mut peak_at = [0f64; 4];
                let mut peak_value = [0f64; 4];
                let mut l_int = [0f32; 4];
                for lobe in 0..4 {
                    let (mut m0, mut m1, mut m2) = (0f64, 0f64, 0f64);
                    let mut peak = (0usize, 0f64);
                    for (j, (&(ti, w), s)) in theta_nodes.iter().zip(&line).enumerate() {
                        let v = s[lobe];
                        let wt = w * v * ti.cos();
                        let th = 0.5 * (ti + theta_o);
                        m0 += wt;
                        m1 += wt * th;
                        m2 += wt * th * th;
                        if v > peak.1 {
                            peak = (j, v);
                        }
                    }
                    if m0 <= 0.0 || peak.1 <= 0.0 {
                        continue;
                    }
                    let mean = m1 / m0;
                    let var = (m2 / m0 - mean * mean).max(0.0);
                    row.shift[lobe] = mean as f32;
                    row.var[lobe] = var as f32;
                    let width = var
                        .sqrt()
                        .max(f64::from(crate::afc::MIN_WIDTH_DEG).to_radians());
                    let l = crate::energy::longitudinal_integral(mean, width, theta_o);
                    // ∫ M_p cos θ_i dθ_i / M_p(θ_peak): the same for every channel and h.
                    ratio[lobe] = m0 / peak.1;
                    peak_at[lobe] = theta_nodes[peak.0].0;
                    peak_value[lobe] = peak.1;
                    l_int[lobe] = l as f32;
                }
                // The φ lines through −θ_o serve every lobe whose M_p there is at least 1e-3
                // of its peak (the common case); the others get a line through their own peak.
                let ti_common = -theta_o;
                let mut common = [0f64; 4];
                for phi in [0.0, 0.5 * P, -0.5 * P, P] {
                    let s = center.eval(wo, dir_f32(ti_common, phi));
                    for (c, v) in common.iter_mut().zip(s.lobes) {
                        *c += f64::from(v.x + v.y + v.z);
                    }
                }
                let mut line_at = [None; 4];
                for lobe in 0..4 {
                    if ratio[lobe] == 0.0 {
                        continue;
                    }
                    if common[lobe] >= 1e-3 * peak_value[lobe] {
                        ratio[lobe] *= peak_value[lobe] / common[lobe];
                        line_at[lobe] = Some(ti_common);
                    } else {
                        line_at[lobe] = Some(peak_at[lobe]);
                    }
                }
                let mut lines: Vec<f64> = line_at.iter().flatten().copied().collect();
                lines.sort_by(f64::total_cmp);
                lines.dedup();
                for ti0 in lines {
                    let (mut back, mut fwd) = ([[0f64; 3]; 4], [[0f64; 3]; 4]);
                    for (hair, wh) in &hairs {
                        for &(phi, wp) in &phi_nodes {
                            let s = hair.eval(wo, dir_f32(ti0, phi));
                            let acc = if phi.abs() < 0.5 * P {
                                &mut back
                            } else {
                                &mut fwd
                            };
                            for (a, v) in acc.iter_mut().zip(s.lobes) {
                                for c in 0..3 {
                                    a[c] += wh * wp * f64::from(v[c]);
                                }
                            }
                        }
                    }
                    for lobe in 0..4 {
                        if line_at[lobe] != Some(ti0) {
                            continue;
                        }
                        // Average over h uniform on [−1, 1]: ∫ dh / 2.
                        let k = 0.5 * ratio[lobe];
                        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
                        row.back[lobe] = v(back[lobe]) * k as f32;
                        row.forward[lobe] = v(fwd[lobe]) * k as f32;
                        let l = l_int[lobe];
                        row.scatter[lobe] = if l > 0.0 {
                            row.forward[lobe] / (PI * l)
                        } else {
                            Vec3::ZERO
                        };
                    }
                }
                row
            })
            .collect();
        PhysicalTables { rows }
    }

    /// The row at `theta` (radians), linearly interpolated.
    pub fn row_at(&self, theta: f32) -> PhysicalRow {
        let (i, t) = table_lookup(theta);
        let (a, b) = (&self.rows[i], &self.rows[i + 1]);
        let l = |x: Rgb, y: Rgb| x + (y - x) * t;
        let s = |x: f32, y: f32| x + (y - x) * t;
        PhysicalRow {
            back: [0, 1, 2, 3].map(|k| l(a.back[k], b.back[k])),
            forward: [0, 1, 2, 3].map(|k| l(a.forward[k], b.forward[k])),
            shift: [0, 1, 2, 3].map(|k| s(a.shift[k], b.shift[k])),
            var: [0, 1, 2, 3].map(|k| s(a.var[k], b.var[k])),
            scatter: [0, 1, 2, 3].map(|k| l(a.scatter[k], b.scatter[k])),
        }
    }
}

/// Dual scattering of the physical model (averaged over h), with the same artist controls as
/// [`DualAfc`], so the AFC and physical multiple scattering of a hair can be compared.
#[derive(Clone, Debug)]
pub struct PhysicalDual {
    params: PhysicalParams,
    /// The far field, for shading many points ([`PhysicalDual::with_far_field`]).
    far: Option<Arc<PhysicalFarField>>,
    tables: Arc<PhysicalTables>,
    adjust: Adjust,
    d_f: f32,
    d_b: f32,
    normalization: Normalization,
}

/// Physical dual scattering of one light: the physical lobes (already × δ), back and forward
/// scattering, all projected scattering P.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhysicalDualSample {
    /// The physical lobes R, TT, TRT, residual × δ.
    pub single: PhysicalSample,
    /// Back scattering.
    pub back: Rgb,
    /// Forward scattering.
    pub forward: Rgb,
}

impl PhysicalDualSample {
    /// The total P: physical lobes, then back, then forward.
    #[inline]
    pub fn total(&self) -> Rgb {
        self.single.total() + self.back + self.forward
    }
}

impl PhysicalDual {
    /// Builds the tables of `p` (about 0.1 s; see [`PhysicalDual::with_cache`]).
    pub fn new(p: &PhysicalParams, multiple: &MultipleParams) -> Self {
        Self::from_tables(p, multiple, Arc::new(PhysicalTables::build(p)))
    }

    /// As [`PhysicalDual::new`], with the tables shared through `cache`.
    pub fn with_cache(p: &PhysicalParams, multiple: &MultipleParams, cache: &TableCache) -> Self {
        Self::from_tables(p, multiple, cache.get_physical(p))
    }

    fn from_tables(
        p: &PhysicalParams,
        multiple: &MultipleParams,
        tables: Arc<PhysicalTables>,
    ) -> Self {
        PhysicalDual {
            params: *p,
            far: None,
            tables,
            adjust: Adjust::of(multiple),
            d_f: multiple.d_f,
            d_b: multiple.d_b,
            normalization: multiple.normalization,
        }
    }

    /// The tables in use.
    pub fn tables(&self) -> &PhysicalTables {
        &self.tables
    }

    /// With the far field of its fiber from `cache`, for averages over the whole fiber.
    pub fn with_far_field(mut self, cache: &TableCache) -> Self {
        self.far = Some(cache.get_far_field(&self.params));
        self
    }

    fn attenuations(&self, theta_i: f32) -> Terms {
        let r = self.tables.row_at(theta_i);
        combine_lobes(&r.back, &r.forward, &r.shift, &r.var, self.normalization)
    }

    /// Every per-channel dual-scattering quantity at the incident inclination `theta_i`.
    pub fn terms(&self, theta_i: f32) -> DualTerms {
        with_back_terms(self.attenuations(theta_i), self.d_b, BackSeries::Summed).into()
    }

    /// How this hair shadows a diffuse surface behind it (ā_f averaged over inclinations).
    pub fn surface_shadow(&self) -> SurfaceShadow {
        SurfaceShadow {
            d_f: self.d_f,
            a_f: mean_over_inclination(|th| self.attenuations(th).a_f),
        }
    }

    /// As [`DualAfc::forward_from_hair_count`].
    pub fn forward_from_hair_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        exact_count(n, self.d_f, || {
            let t = self.attenuations(theta_i);
            (t.a_f.max(Vec3A::ZERO), t.beta_f2.max(Vec3A::ZERO))
        })
    }

    /// As [`DualAfc::forward_from_expected_count`].
    pub fn forward_from_expected_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        expected_count(n, self.d_f, || {
            let t = self.attenuations(theta_i);
            (t.a_f.max(Vec3A::ZERO), t.beta_f2.max(Vec3A::ZERO))
        })
    }

    /// As [`DualAfc::forward_accumulate`].
    pub fn forward_accumulate(&self, thetas: &[f32]) -> ForwardScatter {
        accumulate(thetas, self.d_f, |th| self.attenuations(th))
    }

    /// [`PhysicalDual::forward_from_hair_count`] at `PairAngles::of(wo, wi).theta_i`, then
    /// [`PhysicalDual::eval`].
    pub fn eval_hair_count(&self, wo: Vec3, wi: Vec3, h: f32, n: f32) -> PhysicalDualSample {
        let fs = self.forward_from_hair_count(PairAngles::of(wo, wi).theta_i, n);
        self.eval(wo, wi, h, &fs)
    }

    /// [`PhysicalDual::forward_from_expected_count`] at `PairAngles::of(wo, wi).theta_i`, then
    /// [`PhysicalDual::eval`].
    pub fn eval_expected_count(&self, wo: Vec3, wi: Vec3, h: f32, n: f32) -> PhysicalDualSample {
        let fs = self.forward_from_expected_count(PairAngles::of(wo, wi).theta_i, n);
        self.eval(wo, wi, h, &fs)
    }

    /// [`PhysicalDual::eval_expected_count`] with the physical lobes averaged over the covered
    /// part `[h − h_half, h + h_half]` of the fiber ([`crate::physical::average_over`]).
    pub fn eval_covered_expected_count(
        &self,
        wo: Vec3,
        wi: Vec3,
        h: f32,
        h_half: f32,
        n: f32,
    ) -> PhysicalDualSample {
        let fs = self.forward_from_expected_count(PairAngles::of(wo, wi).theta_i, n);
        self.eval_with(wo, wi, &fs, || {
            crate::physical::average_over(&self.params, self.far.as_deref(), wo, wi, h, h_half)
        })
    }

    /// P of one light at offset `h`: physical lobes × δ plus back and forward scattering.
    pub fn eval(&self, wo: Vec3, wi: Vec3, h: f32, fs: &ForwardScatter) -> PhysicalDualSample {
        self.eval_with(wo, wi, fs, || {
            PhysicalHair::new(&self.params, h).eval(wo, wi)
        })
    }

    /// P of one light with the physical lobes from `single` (asked for only when direct light
    /// arrives).
    fn eval_with(
        &self,
        wo: Vec3,
        wi: Vec3,
        fs: &ForwardScatter,
        single: impl FnOnce() -> PhysicalSample,
    ) -> PhysicalDualSample {
        let a = PairAngles::of(wo, wi);
        let g = Globals::of(fs);
        let mut out = PhysicalDualSample::default();
        if g.has_direct {
            let s = single();
            out.single = PhysicalSample {
                lobes: s.lobes.map(|l| l * g.delta),
            };
        }
        if g.has_direct || g.has_scatter {
            let t = with_back_terms(self.attenuations(a.theta_i), self.d_b, BackSeries::Summed);
            let bf = BackForward::of(&t, Some(&self.adjust));
            let r = self.tables.row_at(a.theta_i);
            let lobes = [0, 1, 2, 3].map(|p| ScatterLobe {
                weight: Vec3A::from(r.scatter[p]),
                shift: r.shift[p],
                var: r.var[p],
            });
            let (back, forward) = assemble(
                &a,
                &bf,
                &g,
                Mix {
                    back_width: self.adjust.back_width,
                    d_f: self.d_f,
                    d_b: self.d_b,
                    spread: Spread::UnitArea,
                },
                &lobes,
            );
            out.back = back;
            out.forward = forward;
        }
        out
    }
}
