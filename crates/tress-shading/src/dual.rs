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
use crate::{check_finite, check_finite_rgb, ParamError, Rgb};
use glam::Vec3;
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
        let mut single = lobes.apply(&AfcParams::default());
        single.seed = s.seed;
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

/// Number of entries of a table over the incident inclination θ ∈ [−π/2, π/2].
pub const TABLE_SIZE: usize = 129;

/// The precomputed integrals of one lobe shape (no colors, no intensities).
#[derive(Clone, Debug, PartialEq)]
pub struct LobeTables {
    /// The shapes the tables were built for (radians).
    pub shapes: LobeShapes,
    /// Azimuthal integrals `[back, forward]` of R/TRT, TT and the glint.
    pub azimuthal: AzimuthalIntegrals,
    /// `N^G_X = (2/π) ∫_{π/2}^{π} N'_X` of R (= TRT), TT and the glint (per unit I_G).
    pub n_g: [f32; 3],
    /// `L_X(θ)` of R, TT, TRT at [`TABLE_SIZE`] equally spaced θ from −π/2 to π/2.
    pub longitudinal: Vec<[f32; 3]>,
}

impl LobeTables {
    /// Builds the tables of the lobe shapes of `p` (its colors and intensities are ignored).
    pub fn build(p: &AfcParams) -> Self {
        let shapes = LobeShapes::of(p);
        let azimuthal = shapes.azimuthal();
        let step = std::f64::consts::PI / (TABLE_SIZE - 1) as f64;
        let longitudinal = (0..TABLE_SIZE)
            .map(|k| shapes.longitudinal(-std::f64::consts::FRAC_PI_2 + step * k as f64))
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
        let x = ((theta + FRAC_PI_2) * ((TABLE_SIZE - 1) as f32 / PI))
            .clamp(0.0, (TABLE_SIZE - 1) as f32);
        // NaN clamps to NaN and casts to 0: a NaN direction reads the first entry, not garbage.
        let i = (x as usize).min(TABLE_SIZE - 2);
        let t = x - i as f32;
        let (a, b) = (self.longitudinal[i], self.longitudinal[i + 1]);
        [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t)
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
}

impl TableCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The tables of the lobe shapes of `p`, built on first use.
    pub fn get(&self, p: &AfcParams) -> Arc<LobeTables> {
        let key = ShapeKey::of(p);
        {
            let map = self.map.read().unwrap_or_else(|e| e.into_inner());
            if let Some(t) = map.get(&key) {
                return Arc::clone(t);
            }
        }
        let tables = Arc::new(LobeTables::build(p));
        let mut map = self.map.write().unwrap_or_else(|e| e.into_inner());
        if map.len() >= CACHE_CAPACITY {
            map.clear();
        }
        Arc::clone(map.entry(key).or_insert(tables))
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

/// Largest attenuation fed to the A_b / Δ_b / σ_b formulas, which diverge as ā_f → 1.
const A_MAX: f32 = 0.9999;

/// A_b, Δ_b, σ_b of model.md §4 from ā_f, ā_b, ᾱ_f, ᾱ_b, β̄_f², β̄_b² (one channel, radians).
///
/// Inputs are clamped to the physical range (ā ≥ 0, ā_f + ā_b ≤ 1, variances ≥ 0) so that
/// beyond-physical parameters stay finite.
pub fn back_scatter_terms(
    a_f: f32,
    a_b: f32,
    alpha_f: f32,
    alpha_b: f32,
    beta_f2: f32,
    beta_b2: f32,
    d_b: f32,
) -> (f32, f32, f32) {
    let af = if a_f > 0.0 { a_f.min(A_MAX) } else { 0.0 };
    let ab = if a_b > 0.0 { a_b.min(1.0 - af) } else { 0.0 };
    let bf2 = beta_f2.max(0.0);
    let bb2 = beta_b2.max(0.0);
    let af2 = af * af;
    let ab2 = ab * ab;
    let ab3 = ab2 * ab;
    let one = 1.0 - af2;
    let one2 = one * one;
    let one3 = one2 * one;
    let big_a = ab * af2 / one + ab3 * af2 / one3;
    let delta =
        alpha_b * (1.0 - 2.0 * ab2 / one2) + alpha_f * (2.0 * one2 + 4.0 * af2 * ab2) / one3;
    let lead = 1.0 + d_b * af2;
    let den = ab + ab3 * (2.0 * bf2.sqrt() + 3.0 * bb2.sqrt());
    let sigma = if den > 1e-30 {
        lead * (ab * (2.0 * bf2 + bb2).sqrt() + ab3 * (2.0 * bf2 + 3.0 * bb2).sqrt()) / den
    } else {
        // The limit ā_b → 0.
        lead * (2.0 * bf2 + bb2).sqrt()
    };
    (big_a, delta, sigma)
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

/// Unit-area Gaussian g(x, v).
#[inline]
fn gauss_area(x: f32, v: f32) -> f32 {
    let v = v.max(MIN_VAR);
    (-0.5 * x * x / v).exp() / (2.0 * PI * v).sqrt()
}

/// Unit-height Gaussian g'(x, v).
#[inline]
fn gauss_height(x: f32, v: f32) -> f32 {
    (-0.5 * x * x / v.max(MIN_VAR)).exp()
}

fn map3(a: Rgb, b: Rgb, f: impl Fn(f32, f32) -> f32) -> Rgb {
    Vec3::new(f(a.x, b.x), f(a.y, b.y), f(a.z, b.z))
}

/// The artist adjustments of dual scattering, prepared (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Adjust {
    forward: Rgb,
    back: Rgb,
    back_shift: f32,
    back_width: f32,
}

/// One shading point's prepared dual scattering of an AFC material.
#[derive(Clone, Debug)]
pub struct DualAfc {
    single: PreparedAfc,
    tables: Arc<LobeTables>,
    /// Weights C_X·I_X of the multiple-scattering set: R, TT, TRT, glint.
    w: [Rgb; 4],
    /// Longitudinal shifts (radians) of R, TT, TRT of the multiple-scattering set.
    shift: [f32; 3],
    /// Longitudinal variances (radians²) of R, TT, TRT.
    var: [f32; 3],
    adjust: Adjust,
    d_f: f32,
    d_b: f32,
    normalization: Normalization,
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
        DualAfc {
            single: PreparedAfc::new(single),
            w: [m.w_r, m.w_tt, m.w_trt, m.w_glint],
            shift: sh.shift.map(|v| v as f32),
            var: sh.width.map(|v| (v * v) as f32),
            tables,
            adjust: Adjust {
                forward: multiple.forward_color * multiple.forward_intensity,
                back: multiple.back_color * multiple.back_intensity,
                back_shift: multiple.back_shift_deg.to_radians(),
                back_width: multiple.back_width_deg.to_radians(),
            },
            d_f: multiple.d_f,
            d_b: multiple.d_b,
            normalization: multiple.normalization,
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
    fn attenuations(&self, theta_i: f32) -> DualTerms {
        let t = &self.tables;
        let l = t.longitudinal_at(theta_i);
        let az = &t.azimuthal;
        // Per-lobe unit-weight integrals [back, forward]: R, TT, TRT, glint.
        let lobe_l = [l[0], l[1], l[2], l[2]];
        let lobe_az = [az.r, az.tt, az.r, az.glint];
        let lobe_shift = [self.shift[0], self.shift[1], self.shift[2], self.shift[2]];
        let lobe_var = [self.var[0], self.var[1], self.var[2], self.var[2]];
        let (mut eb, mut ef) = (Vec3::ZERO, Vec3::ZERO);
        let (mut sb, mut sf) = (Vec3::ZERO, Vec3::ZERO);
        let (mut vb, mut vf) = (Vec3::ZERO, Vec3::ZERO);
        for k in 0..4 {
            let b = self.w[k] * (lobe_l[k] * lobe_az[k][0]);
            let f = self.w[k] * (lobe_l[k] * lobe_az[k][1]);
            eb += b;
            ef += f;
            sb += b * lobe_shift[k];
            sf += f * lobe_shift[k];
            vb += b * lobe_var[k];
            vf += f * lobe_var[k];
        }
        let scale = normalization_scale(eb + ef, self.normalization);
        let safe = |v: Rgb, e: Rgb| map3(v, e, |v, e| if e.abs() > 1e-30 { v / e } else { 0.0 });
        DualTerms {
            scale,
            a_f: ef * scale,
            a_b: eb * scale,
            alpha_f: safe(sf, ef),
            alpha_b: safe(sb, eb),
            beta_f2: safe(vf, ef),
            beta_b2: safe(vb, eb),
            big_a_b: Vec3::ZERO,
            delta_b: Vec3::ZERO,
            sigma_b: Vec3::ZERO,
        }
    }

    /// Every per-channel dual-scattering quantity at the incident inclination `theta_i`.
    pub fn terms(&self, theta_i: f32) -> DualTerms {
        let mut t = self.attenuations(theta_i);
        let mut out = [[0.0f32; 3]; 3];
        for c in 0..3 {
            let (a, d, s) = back_scatter_terms(
                t.a_f[c],
                t.a_b[c],
                t.alpha_f[c],
                t.alpha_b[c],
                t.beta_f2[c],
                t.beta_b2[c],
                self.d_b,
            );
            out[0][c] = a;
            out[1][c] = d;
            out[2][c] = s;
        }
        t.big_a_b = Vec3::from_array(out[0]);
        t.delta_b = Vec3::from_array(out[1]);
        t.sigma_b = Vec3::from_array(out[2]);
        t
    }

    /// Global terms from `n` whole or fractional hairs in front (production approximation):
    /// `T_f = d_f ā_f(θ_i)^n`, `σ_f² = n β̄_f²(θ_i)` for n ≥ 1; for 0 < n < 1 both blend
    /// linearly from "no hair" (T_f = δ = 1) so that T_f and δ are continuous and T_f − δ ≥ 0.
    pub fn forward_from_hair_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        // NaN and n ≤ 0 mean no hair; a huge n is as dark as a million hairs.
        if n.is_nan() || n <= 0.0 {
            return ForwardScatter::none();
        }
        let n = n.min(1e6);
        let t = self.attenuations(theta_i);
        let af = t.a_f.max(Vec3::ZERO);
        let sigma_f2 = t.beta_f2.max(Vec3::ZERO) * n;
        if n < 1.0 {
            ForwardScatter {
                t_f: Vec3::splat(1.0 - n) + af * (self.d_f * n),
                sigma_f2,
                delta: 1.0 - n,
            }
        } else {
            ForwardScatter {
                t_f: Vec3::new(af.x.powf(n), af.y.powf(n), af.z.powf(n)) * self.d_f,
                sigma_f2,
                delta: 0.0,
            }
        }
    }

    /// Global terms accumulated over the individual hairs crossed toward the light, given the
    /// inclination of the light direction at each: `T_f = d_f Π ā_f(θ_k)`, `σ_f² = Σ β̄_f²(θ_k)`.
    pub fn forward_accumulate(&self, thetas: &[f32]) -> ForwardScatter {
        if thetas.is_empty() {
            return ForwardScatter::none();
        }
        let mut t_f = Vec3::splat(self.d_f);
        let mut sigma_f2 = Vec3::ZERO;
        for &th in thetas {
            let t = self.attenuations(th);
            t_f *= t.a_f.max(Vec3::ZERO);
            sigma_f2 += t.beta_f2.max(Vec3::ZERO);
        }
        ForwardScatter {
            t_f,
            sigma_f2,
            delta: 0.0,
        }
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
        let mut out = DualSample::default();
        let delta = if fs.delta.is_nan() {
            0.0
        } else {
            fs.delta.clamp(0.0, 1.0)
        };
        let through = (fs.t_f - Vec3::splat(delta)).max(Vec3::ZERO);
        let has_direct = delta > 0.0;
        let has_scatter = through.max_element() > 0.0;
        if has_direct {
            out.single = self
                .single
                .eval_angles(&a, self.single.glint_angle(strand))
                .scaled(Vec3::splat(delta));
        }
        if !(has_direct || has_scatter) {
            return out;
        }
        let cos_d = a.theta_d.cos();
        // P = f cos θ_i; every f of §4 carries 1/cos² θ_d.
        let k = a.theta_i.cos() / (cos_d * cos_d).max(1e-12);
        let t = self.terms(a.theta_i);
        let (back_shift, back_width) = match adjust {
            Some(adj) => (adj.back_shift, adj.back_width),
            None => (0.0, 0.0),
        };
        let back_w = |v: Rgb| match adjust {
            Some(adj) => adj.back * v,
            None => v,
        };
        // x = θ_h − Δ_b − α_Back per channel.
        let x = Vec3::splat(a.theta_h) - t.delta_b - Vec3::splat(back_shift);
        let var_b = t.sigma_b * t.sigma_b;
        if has_direct {
            let g = map3(x, var_b, |x, v| gauss_area(x, widen(v, back_width)));
            // δ d_b f_back^direct cos θ_i, f_back = C I 2 A_b g / (π cos² θ_d).
            out.back += back_w(t.big_a_b * g * (2.0 / PI)) * (delta * self.d_b * k);
        }
        if has_scatter {
            let sf2 = fs.sigma_f2;
            let g = map3(x, var_b + sf2, |x, v| gauss_area(x, widen(v, back_width)));
            // (T_f − δ) d_f π d_b f_back^scatter cos θ_i: the π cancels f_back's 1/π.
            out.back += back_w(t.big_a_b * g * 2.0) * through * (self.d_f * self.d_b * k);
            let n_g = &self.tables.n_g;
            let th = a.theta_h;
            let m = |lobe: usize| {
                map3(Vec3::splat(self.var[lobe]), sf2, |v, s| {
                    gauss_height(th - self.shift[lobe], v + s)
                })
            };
            let (m_r, m_tt, m_trt) = (m(0), m(1), m(2));
            let lobes = self.w[0] * m_r * n_g[0]
                + self.w[1] * m_tt * n_g[1]
                + (self.w[2] * n_g[0] + self.w[3] * n_g[2]) * m_trt;
            let fwd = lobes * t.scale;
            let fwd = match adjust {
                Some(adj) => adj.forward * fwd,
                None => fwd,
            };
            out.forward = fwd * through * (self.d_f * k);
        }
        out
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
