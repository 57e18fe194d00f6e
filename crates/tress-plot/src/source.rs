//! The one place that reads a [`Material`]: per-lobe projected scattering P at given angles,
//! through the shading crate's one entry point ([`Shader`]), the physical model averaged over
//! the whole fiber by the renderer's own rule ([`Shader::eval_covered`] over [`WHOLE_FIBER`]).

use crate::layout::Series;
use crate::Material;
use crate::PlotError;
use glam::Vec3;
use tress_shading::afc::AfcParams;
use tress_shading::dual::{ForwardScatter, TableCache};
use tress_shading::material::{Shader, WHOLE_FIBER};
use tress_shading::Rgb;

/// A material ready for plotting: its single scattering, prepared.
pub(crate) enum Source {
    /// The artist friendly model.
    Afc {
        /// The controls as written (degrees).
        params: AfcParams,
        /// Prepared for evaluation.
        shader: Shader,
    },
    /// The physical model, with its far field (the average over the fiber).
    Physical {
        /// Prepared for evaluation.
        shader: Shader,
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
                    shader: prepare(&Material::afc(a.single)),
                })
            }
            Material::Physical { params, .. } => {
                params.validate().map_err(wrap)?;
                Ok(Source::Physical {
                    shader: prepare(&Material::Physical {
                        params: *params,
                        multiple: None,
                    }),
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
    /// azimuth φ (radians); `strand` picks the AFC glint angle. The physical model is averaged
    /// over the whole fiber as the renderer averages a thin hair, its residual counted with TRT
    /// and its glint is zero.
    pub(crate) fn eval(&self, theta_i: f32, theta_o: f32, phi: f32, strand: u32) -> [Rgb; 4] {
        // φ_i = π/2 keeps ω_i off the ribbon plane (ω_i.z = cos θ_i), so the pbrt-style
        // P = f·|ω_i.z| is never 0/0; both models depend on φ_o − φ_i only.
        let wi = dir(theta_i, std::f32::consts::FRAC_PI_2);
        let wo = dir(theta_o, std::f32::consts::FRAC_PI_2 + phi);
        match self {
            Source::Afc { shader, .. } => {
                let s = shader.eval(wo, wi, strand, 0.0, &ForwardScatter::none());
                [s.r, s.tt, s.trt, s.glint]
            }
            Source::Physical { shader } => {
                let s = shader.eval_covered(wo, wi, strand, WHOLE_FIBER, 0.0);
                [s.r, s.tt, s.trt, Vec3::ZERO]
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
                    acc += self.eval(theta_i, -theta_i, phi, 0)[i];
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

/// `m` prepared as the renderer prepares a constant material ([`Shader::for_many_points`]: for
/// the physical model, its far field). The tables live in the shader, so the cache can go.
fn prepare(m: &Material) -> Shader {
    Shader::for_many_points(m, &TableCache::new())
}

/// Luminance of a linear RGB value (Rec. 709 weights): the scalar every curve plots.
pub(crate) fn luminance(c: Rgb) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

#[cfg(test)]
mod tests {
    use super::*;
    use tress_shading::physical::{average_over, PhysicalHair, PhysicalParams};

    fn fiber() -> PhysicalParams {
        PhysicalParams {
            sigma_a: Vec3::new(0.25, 0.45, 0.9),
            ..PhysicalParams::default()
        }
    }

    #[test]
    fn the_physical_model_is_averaged_by_the_renderers_rule() {
        let p = fiber();
        let src = Source::new(
            &Material::Physical {
                params: p,
                multiple: None,
            },
            "material",
        )
        .unwrap();
        let far = TableCache::new().get_far_field(&p);
        // A dense midpoint rule over h: what "the average over the fiber" means.
        let hairs: Vec<PhysicalHair> = (0..1024)
            .map(|k| PhysicalHair::new(&p, -1.0 + (k as f32 + 0.5) / 512.0))
            .collect();
        let (mut worst, mut peak) = (0.0f32, 0.0f32);
        for ti in [-40.0f32, 0.0, 30.0] {
            for to in [-60.0f32, -20.0, 10.0, 45.0] {
                for k in 0..72 {
                    let phi = (k as f32 * 5.0 - 180.0).to_radians();
                    let got = src.eval(ti.to_radians(), to.to_radians(), phi, 0);
                    let wi = dir(ti.to_radians(), std::f32::consts::FRAC_PI_2);
                    let wo = dir(to.to_radians(), std::f32::consts::FRAC_PI_2 + phi);
                    // Bit for bit the renderer's average over a fiber it sees whole.
                    let rule = average_over(&p, Some(&far), wo, wi, WHOLE_FIBER.0, WHOLE_FIBER.1);
                    assert_eq!(got[0], rule.lobes[0]);
                    assert_eq!(got[1], rule.lobes[1]);
                    assert_eq!(got[2], rule.lobes[2] + rule.lobes[3]);
                    assert_eq!(got[3], Vec3::ZERO);
                    let dense = hairs.iter().map(|h| h.eval(wo, wi).total()).sum::<Vec3>()
                        / hairs.len() as f32;
                    let total = luminance(got[0] + got[1] + got[2]);
                    worst = worst.max((total - luminance(dense)).abs());
                    peak = peak.max(luminance(dense));
                }
            }
        }
        // The tabulated far field is within 0.5% of the peak of the dense average (measured:
        // 0.2%).
        assert!(worst <= 0.005 * peak, "worst {worst} of peak {peak}");
    }

    #[test]
    fn the_afc_model_is_the_shaders() {
        let mut p = AfcParams::default();
        p.glints.angle_min = 20.0;
        p.glints.angle_max = 40.0;
        let src = Source::new(&Material::afc(p), "material").unwrap();
        let shader = Shader::new(&Material::afc(p), &TableCache::new());
        for strand in [0u32, 7, 1234] {
            for k in 0..36 {
                let phi = (k as f32 * 10.0 - 180.0).to_radians();
                let wi = dir(0.3, std::f32::consts::FRAC_PI_2);
                let wo = dir(-0.2, std::f32::consts::FRAC_PI_2 + phi);
                let s = shader.eval(wo, wi, strand, 0.0, &ForwardScatter::none());
                assert_eq!(
                    src.eval(0.3, -0.2, phi, strand),
                    [s.r, s.tt, s.trt, s.glint]
                );
            }
        }
    }
}
