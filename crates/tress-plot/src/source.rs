//! The one place that reads a [`Material`]: per-lobe projected scattering P at given angles,
//! for the AFC directly and for the physical model averaged over the fiber offset h.

use crate::layout::Series;
use crate::Material;
use crate::PlotError;
use glam::Vec3;
use tress_shading::afc::{AfcParams, PreparedAfc};
use tress_shading::physical::{PhysicalHair, PhysicalParams};
use tress_shading::Rgb;

/// Offsets h sampled (midpoint rule over [−1, 1]) when averaging the physical model.
pub(crate) const H_SAMPLES: usize = 32;

/// A material ready for plotting.
pub(crate) enum Source {
    /// The artist friendly model.
    Afc {
        /// The controls as written (degrees).
        params: AfcParams,
        /// Prepared for evaluation.
        prep: PreparedAfc,
    },
    /// The physical model, one prepared fiber per sampled h.
    Physical {
        /// One prepared fiber per h sample.
        hairs: Vec<PhysicalHair>,
    },
}

/// A unit direction at inclination θ and azimuth φ (radians) in the fiber frame.
pub(crate) fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin(),
        theta.cos() * phi.cos(),
        theta.cos() * phi.sin(),
    )
}

impl Source {
    /// Validates and prepares `m`; `which` names it in errors (`material` or `compare`).
    pub(crate) fn new(m: &Material, which: &'static str) -> Result<Self, PlotError> {
        let wrap = |error| PlotError::Material { which, error };
        match m {
            Material::Afc(a) => {
                a.single.validate().map_err(wrap)?;
                Ok(Source::Afc {
                    params: a.single,
                    prep: PreparedAfc::new(&a.single),
                })
            }
            Material::Physical { params, .. } => {
                params.validate().map_err(wrap)?;
                Ok(Source::Physical {
                    hairs: physical_hairs(params),
                })
            }
        }
    }

    /// A short name of the model for legends.
    pub(crate) fn model_name(&self) -> &'static str {
        match self {
            Source::Afc { .. } => "AFC",
            Source::Physical { .. } => "physical",
        }
    }

    /// The lobes this model has, in drawing order.
    pub(crate) fn series(&self) -> &'static [Series] {
        match self {
            Source::Afc { .. } => &[Series::R, Series::Tt, Series::Trt, Series::Glint],
            Source::Physical { .. } => &[Series::R, Series::Tt, Series::Trt],
        }
    }

    /// The glint half angle G of `strand` (degrees), AFC only.
    pub(crate) fn glint_angle_deg(&self, strand: u32) -> Option<f32> {
        match self {
            Source::Afc { params, .. } => Some(params.glint_angle_deg(strand)),
            Source::Physical { .. } => None,
        }
    }

    /// The AFC controls, if this is an AFC material.
    pub(crate) fn afc(&self) -> Option<&AfcParams> {
        match self {
            Source::Afc { params, .. } => Some(params),
            Source::Physical { .. } => None,
        }
    }

    /// P of each lobe [R, TT, TRT, glint] for light at inclination θ_i, view at θ_o and relative
    /// azimuth φ (radians); `glint` is the AFC glint half angle (radians). The physical model
    /// is averaged over h, its residual counted with TRT and its glint is zero.
    pub(crate) fn eval(&self, theta_i: f32, theta_o: f32, phi: f32, glint: f32) -> [Rgb; 4] {
        // φ_i = π/2 keeps ω_i off the ribbon plane (ω_i.z = cos θ_i), so the pbrt-style
        // P = f·|ω_i.z| is never 0/0; both models depend on φ_o − φ_i only.
        let wi = dir(theta_i, std::f32::consts::FRAC_PI_2);
        let wo = dir(theta_o, std::f32::consts::FRAC_PI_2 + phi);
        match self {
            Source::Afc { prep, .. } => {
                let a = tress_shading::frame::PairAngles::of(wo, wi);
                let s = prep.eval_angles(&a, glint);
                [s.r, s.tt, s.trt, s.glint]
            }
            Source::Physical { hairs } => {
                let mut acc = [Vec3::ZERO; 4];
                for hair in hairs {
                    let s = hair.eval(wo, wi);
                    acc[0] += s.lobes[0];
                    acc[1] += s.lobes[1];
                    acc[2] += s.lobes[2] + s.lobes[3];
                }
                let k = 1.0 / hairs.len() as f32;
                [acc[0] * k, acc[1] * k, acc[2] * k, Vec3::ZERO]
            }
        }
    }

    /// The lobe's color as the material states it: C_X for the AFC; for the physical model the
    /// color of the lobe's P over the azimuth at (θ_i, −θ_i) (its attenuation's hue).
    pub(crate) fn lobe_color(&self, s: Series, theta_i: f32) -> Option<Rgb> {
        match self {
            Source::Afc { params, .. } => match s {
                Series::R => Some(params.r.color),
                Series::Tt => Some(params.tt.color),
                Series::Trt => Some(params.trt.color),
                Series::Glint => Some(params.glint_color()),
                _ => None,
            },
            Source::Physical { .. } => {
                let i = lobe_index(s)?;
                let mut acc = Vec3::ZERO;
                for k in 0..36 {
                    let phi =
                        -std::f32::consts::PI + (k as f32 + 0.5) * (std::f32::consts::TAU / 36.0);
                    acc += self.eval(theta_i, -theta_i, phi, 0.0)[i];
                }
                Some(acc)
            }
        }
    }
}

/// The index of a lobe series in [`Source::eval`]'s result.
pub(crate) fn lobe_index(s: Series) -> Option<usize> {
    match s {
        Series::R => Some(0),
        Series::Tt => Some(1),
        Series::Trt => Some(2),
        Series::Glint => Some(3),
        _ => None,
    }
}

fn physical_hairs(p: &PhysicalParams) -> Vec<PhysicalHair> {
    (0..H_SAMPLES)
        .map(|k| {
            let h = -1.0 + (k as f32 + 0.5) * (2.0 / H_SAMPLES as f32);
            PhysicalHair::new(p, h)
        })
        .collect()
}

/// Luminance of a linear RGB value (Rec. 709 weights): the scalar every curve plots.
pub(crate) fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}
