//! The one entry point the renderer, the plots and the editor use to shade a point: a
//! [`Material`] (AFC or physical, each with optional multiple scattering) prepared into a
//! [`Shader`] that reports the artist's parts (R, TT, TRT, glint, back, forward) of P.

use crate::afc::{AfcParams, PreparedAfc};
use crate::dual::{
    AfcMaterial, DualAfc, DualSample, DualTerms, ForwardScatter, MultipleParams, PhysicalDual,
    PhysicalDualSample, SurfaceShadow, TableCache,
};
use crate::physical::{PhysicalFarField, PhysicalHair, PhysicalParams, PhysicalSample};
use crate::{ParamError, Rgb};
use glam::Vec3;
use std::sync::Arc;

/// A complete shading description of one point of hair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// The artist friendly controls, with optional dual scattering.
    Afc(AfcMaterial),
    /// The physical reference model, with optional dual scattering computed from it.
    Physical {
        /// Fiber parameters.
        params: PhysicalParams,
        /// Multiple-scattering controls (its `lobes` and `linked` are not used).
        multiple: Option<MultipleParams>,
    },
}

impl Default for Material {
    /// The default AFC material, single scattering only.
    fn default() -> Self {
        Material::Afc(AfcMaterial::default())
    }
}

impl Material {
    /// Validates every parameter, naming the offending field.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Material::Afc(m) => m.validate(),
            Material::Physical { params, multiple } => {
                params.validate()?;
                if let Some(m) = multiple {
                    m.validate()?;
                }
                Ok(())
            }
        }
    }

    /// Whether the material has multiple scattering.
    pub fn has_multiple(&self) -> bool {
        match self {
            Material::Afc(m) => m.multiple.is_some(),
            Material::Physical { multiple, .. } => multiple.is_some(),
        }
    }

    /// An AFC material with single scattering only.
    pub fn afc(single: AfcParams) -> Self {
        Material::Afc(AfcMaterial {
            single,
            multiple: None,
        })
    }
}

/// The parts of P at one shading point for one light; they add up to [`ShadeSample::total`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadeSample {
    /// Primary highlight R (physical: lobe p = 0).
    pub r: Rgb,
    /// Transmission TT (physical: p = 1).
    pub tt: Rgb,
    /// Secondary highlight TRT minus glints (physical: p = 2 plus the residual p ≥ 3).
    pub trt: Rgb,
    /// Glints (physical: 0).
    pub glint: Rgb,
    /// Back scattering of the multiple-scattering part.
    pub back: Rgb,
    /// Forward scattering of the multiple-scattering part.
    pub forward: Rgb,
}

impl ShadeSample {
    /// The total P, in the order R, TT, TRT, glint, back, forward.
    #[inline]
    pub fn total(&self) -> Rgb {
        self.r + self.tt + self.trt + self.glint + self.back + self.forward
    }

    /// δ as a factor: NaN reads as 0 (fully hidden), anything else is clamped to [0, 1].
    #[inline]
    fn delta_factor(delta: f32) -> f32 {
        if delta.is_nan() {
            0.0
        } else {
            delta.clamp(0.0, 1.0)
        }
    }

    /// Every part × δ (unchanged, bit for bit, when δ = 1: no hair in front).
    #[inline]
    fn shadowed(self, delta: f32) -> Self {
        if delta == 1.0 {
            return self;
        }
        let d = Self::delta_factor(delta);
        ShadeSample {
            r: self.r * d,
            tt: self.tt * d,
            trt: self.trt * d,
            glint: self.glint * d,
            back: self.back * d,
            forward: self.forward * d,
        }
    }

    fn from_physical(s: &PhysicalSample) -> Self {
        ShadeSample {
            r: s.lobes[0],
            tt: s.lobes[1],
            trt: s.lobes[2] + s.lobes[3],
            ..Default::default()
        }
    }
}

#[derive(Clone, Debug)]
enum Kind {
    Afc(PreparedAfc),
    AfcDual(Box<DualAfc>),
    /// The fiber and, for a material shading many points, its far field.
    Physical(PhysicalParams, Option<Arc<PhysicalFarField>>),
    PhysicalDual(Box<PhysicalDual>),
}

/// The covered part `(h, h_half)` of [`Shader::eval_covered`] that is the whole width of the
/// fiber, h ∈ [−1, 1]: what a lobe plot shows, and what the renderer shows of a hair thinner
/// than about two pixels (the far field of a material prepared by [`Shader::for_many_points`]).
pub const WHOLE_FIBER: (f32, f32) = (0.0, 1.0);

/// A material prepared for one shading point.
#[derive(Clone, Debug)]
pub struct Shader {
    kind: Kind,
}

impl Shader {
    /// Prepares `m`; multiple-scattering tables come from (and are added to) `cache`, so this
    /// is cheap for any color once a lobe shape has been seen.
    pub fn new(m: &Material, cache: &TableCache) -> Self {
        let kind = match m {
            Material::Afc(a) => match &a.multiple {
                None => Kind::Afc(PreparedAfc::new(&a.single)),
                Some(mp) => Kind::AfcDual(Box::new(DualAfc::new(&a.single, mp, cache))),
            },
            Material::Physical { params, multiple } => match multiple {
                None => Kind::Physical(*params, None),
                Some(mp) => {
                    Kind::PhysicalDual(Box::new(PhysicalDual::with_cache(params, mp, cache)))
                }
            },
        };
        Shader { kind }
    }

    /// [`Shader::new`] for a material that shades many points (a constant material over a
    /// whole image): the AFC dual scattering also tabulates its per-inclination terms
    /// ([`DualAfc::tabulated`]), which costs microseconds once and saves time on every light
    /// of every point; the physical model gets its far field ([`PhysicalFarField`], from the
    /// cache), which turns an average over the fiber into one evaluation.
    pub fn for_many_points(m: &Material, cache: &TableCache) -> Self {
        let kind = match Self::new(m, cache).kind {
            Kind::AfcDual(d) => Kind::AfcDual(Box::new(d.tabulated())),
            Kind::Physical(p, _) => Kind::Physical(p, Some(cache.get_far_field(&p))),
            Kind::PhysicalDual(d) => Kind::PhysicalDual(Box::new(d.with_far_field(cache))),
            other => other,
        };
        Shader { kind }
    }

    /// Whether this shader computes multiple scattering (and so reads [`ForwardScatter`]).
    pub fn has_multiple(&self) -> bool {
        matches!(self.kind, Kind::AfcDual(_) | Kind::PhysicalDual(_))
    }

    /// The global terms for exactly `n` (possibly fractional) hairs between the point and a
    /// light whose direction has inclination `theta_i`; "no hair" without multiple scattering.
    pub fn forward_from_hair_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        match &self.kind {
            Kind::AfcDual(d) => d.forward_from_hair_count(theta_i, n),
            Kind::PhysicalDual(d) => d.forward_from_hair_count(theta_i, n),
            _ => ForwardScatter::none(),
        }
    }

    /// The global terms for an expected `n` hairs between the point and a light (a deep
    /// opacity map's mean count over its footprint): expectations over a Poisson count. Without
    /// multiple scattering only the direct fraction δ = e^−n is used, the same visibility as
    /// with it.
    pub fn forward_from_expected_count(&self, theta_i: f32, n: f32) -> ForwardScatter {
        match &self.kind {
            Kind::AfcDual(d) => d.forward_from_expected_count(theta_i, n),
            Kind::PhysicalDual(d) => d.forward_from_expected_count(theta_i, n),
            _ => crate::dual::direct_only(n),
        }
    }

    /// How this hair shadows a diffuse surface (the head) behind it: the direct fraction plus,
    /// with multiple scattering, the light the hairs scatter forward (computed once: a
    /// quadrature over inclinations).
    pub fn surface_shadow(&self) -> SurfaceShadow {
        match &self.kind {
            Kind::AfcDual(d) => d.surface_shadow(),
            Kind::PhysicalDual(d) => d.surface_shadow(),
            _ => SurfaceShadow::DIRECT_ONLY,
        }
    }

    /// The dual-scattering quantities (ā_f, ā_b, A_b, Δ_b, σ_b, …) at the incident inclination
    /// `theta_i` (radians), for plots; `None` without multiple scattering.
    pub fn dual_terms(&self, theta_i: f32) -> Option<DualTerms> {
        match &self.kind {
            Kind::AfcDual(d) => Some(d.terms(theta_i)),
            Kind::PhysicalDual(d) => Some(d.terms(theta_i)),
            _ => None,
        }
    }

    /// The global terms accumulated over individual hairs crossed, given the light direction's
    /// inclination at each; "no hair" without multiple scattering.
    pub fn forward_accumulate(&self, thetas: &[f32]) -> ForwardScatter {
        match &self.kind {
            Kind::AfcDual(d) => d.forward_accumulate(thetas),
            Kind::PhysicalDual(d) => d.forward_accumulate(thetas),
            _ => ForwardScatter::none(),
        }
    }

    /// [`Shader::forward_from_hair_count`] for `n` hairs in front of the light ω_i followed by
    /// [`Shader::eval`], in one call (the AFC dual path shares its table lookup).
    #[inline]
    pub fn eval_hair_count(&self, wo: Vec3, wi: Vec3, strand: u32, h: f32, n: f32) -> ShadeSample {
        match &self.kind {
            Kind::AfcDual(d) => Self::from_dual(&d.eval_hair_count(wo, wi, strand, n)),
            Kind::PhysicalDual(d) => Self::from_physical_dual(&d.eval_hair_count(wo, wi, h, n)),
            _ => self.eval(wo, wi, strand, h, &ForwardScatter::none()),
        }
    }

    /// [`Shader::eval_expected_count`] with the physical model averaged over the covered part
    /// `[h − h_half, h + h_half]` of the fiber ([`crate::physical::average_over`]: the far field
    /// for the whole fiber); AFC materials do not depend on h. The renderer's call.
    #[inline]
    pub fn eval_covered(
        &self,
        wo: Vec3,
        wi: Vec3,
        strand: u32,
        (h, h_half): (f32, f32),
        n: f32,
    ) -> ShadeSample {
        match &self.kind {
            Kind::Physical(p, far) => {
                let s = crate::physical::average_over(p, far.as_deref(), wo, wi, h, h_half);
                ShadeSample::from_physical(&s).shadowed(crate::dual::direct_only(n).delta)
            }
            Kind::PhysicalDual(d) => {
                Self::from_physical_dual(&d.eval_covered_expected_count(wo, wi, h, h_half, n))
            }
            _ => self.eval_expected_count(wo, wi, strand, h, n),
        }
    }

    /// [`Shader::eval`] with the physical model's four lobes kept apart (p = 0, 1, 2 and the
    /// residual p ≥ 3, which [`ShadeSample::trt`] merges): `tress eval`'s pinned physical
    /// columns, at the single offset `h` (no average over the fiber). `None` for an AFC
    /// material. Without multiple scattering the lobes are × δ, as in [`Shader::eval`].
    pub fn eval_physical_lobes(
        &self,
        wo: Vec3,
        wi: Vec3,
        h: f32,
        fs: &ForwardScatter,
    ) -> Option<PhysicalDualSample> {
        match &self.kind {
            Kind::Physical(p, _) => {
                let mut single = PhysicalHair::new(p, h).eval(wo, wi);
                let d = ShadeSample::delta_factor(fs.delta);
                if d != 1.0 {
                    single.lobes = single.lobes.map(|l| l * d);
                }
                Some(PhysicalDualSample {
                    single,
                    ..Default::default()
                })
            }
            Kind::PhysicalDual(d) => Some(d.eval(wo, wi, h, fs)),
            Kind::Afc(_) | Kind::AfcDual(_) => None,
        }
    }

    /// [`Shader::forward_from_expected_count`] for an expected `n` hairs in front of the light
    /// ω_i followed by [`Shader::eval`], in one call.
    #[inline]
    pub fn eval_expected_count(
        &self,
        wo: Vec3,
        wi: Vec3,
        strand: u32,
        h: f32,
        n: f32,
    ) -> ShadeSample {
        match &self.kind {
            Kind::AfcDual(d) => Self::from_dual(&d.eval_expected_count(wo, wi, strand, n)),
            Kind::PhysicalDual(d) => Self::from_physical_dual(&d.eval_expected_count(wo, wi, h, n)),
            _ => self.eval(wo, wi, strand, h, &crate::dual::direct_only(n)),
        }
    }

    fn from_dual(s: &DualSample) -> ShadeSample {
        ShadeSample {
            r: s.single.r,
            tt: s.single.tt,
            trt: s.single.trt,
            glint: s.single.glint,
            back: s.back,
            forward: s.forward,
        }
    }

    fn from_physical_dual(s: &PhysicalDualSample) -> ShadeSample {
        ShadeSample {
            back: s.back,
            forward: s.forward,
            ..ShadeSample::from_physical(&s.single)
        }
    }

    /// The parts of P for ω_o (toward the viewer) and ω_i (toward the light) in the fiber
    /// frame. `strand` picks the AFC glint angle, `h` the physical offset across the fiber;
    /// without multiple scattering only `fs.delta` is used (single scattering × δ).
    #[inline]
    pub fn eval(
        &self,
        wo: Vec3,
        wi: Vec3,
        strand: u32,
        h: f32,
        fs: &ForwardScatter,
    ) -> ShadeSample {
        match &self.kind {
            Kind::Afc(p) => {
                let s = p.eval(wo, wi, strand);
                ShadeSample {
                    r: s.r,
                    tt: s.tt,
                    trt: s.trt,
                    glint: s.glint,
                    ..Default::default()
                }
                .shadowed(fs.delta)
            }
            Kind::AfcDual(d) => Self::from_dual(&d.eval(wo, wi, strand, fs)),
            Kind::Physical(p, _) => {
                ShadeSample::from_physical(&PhysicalHair::new(p, h).eval(wo, wi)).shadowed(fs.delta)
            }
            Kind::PhysicalDual(d) => Self::from_physical_dual(&d.eval(wo, wi, h, fs)),
        }
    }
}
