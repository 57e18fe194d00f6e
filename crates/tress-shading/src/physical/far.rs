//! The physical model averaged over the whole fiber: what a hair thinner than a pixel shows.
//!
//! A renderer that does not resolve a fiber's width sees P averaged over the offset h ∈ [−1, 1].
//! M_p does not depend on h, so the average factorizes exactly:
//!
//! ```text
//! P̄(ω_o, ω_i) = Σ_{p<3} M_p(θ_i, θ_o'(p)) Ā_pN_p(θ_o, |φ|) + M_3(θ_i, θ_o) Ā_3(θ_o) / (2π)
//! ```
//!
//! with `Ā_pN_p = ½∫ A_p(θ_o, h) N_p(φ; θ_o, h) dh` tabulated once per parameter set (it is
//! even in φ: h → −h mirrors every lobe). The grazing offsets |h| → 1, where Fresnel
//! reflection rises to 1, carry much of the primary highlight; a two-point rule at h = ±½
//! misses them and renders the highlight at about half its strength.

use super::{safe_sqrt, PhysicalHair, PhysicalParams, PhysicalSample, LOBE_COUNT, RESIDUAL};
use crate::lanes;
use crate::Rgb;
use glam::Vec3;
use std::f32::consts::PI;

/// Table nodes in θ_o over [−π/2, π/2] (1° apart: near grazing, where the lobes change fastest,
/// nodes even in sin θ_o were 8° apart).
const THETA_NODES: usize = 181;
/// Table nodes in |φ| over [0, π] (1° apart).
const PHI_NODES: usize = 181;
/// Gauss–Legendre panels of 16 nodes over h ∈ [−1, 1].
const H_PANELS: usize = 2;

/// [`PhysicalHair`] averaged over h ∈ [−1, 1], tabulated (about 10 ms to build).
#[derive(Clone, Debug)]
pub struct PhysicalFarField {
    /// The fiber at h = 0, for M_p (which does not depend on h).
    center: PhysicalHair,
    /// Ā_pN_p for p = 0, 1, 2 (RGB, nine floats) at node `[θ_o][|φ|]`.
    lobes: Vec<[f32; 9]>,
    /// Ā_3 per θ_o node.
    residual: Vec<Rgb>,
}

impl PhysicalFarField {
    /// Tabulates the h-average of `p`.
    pub fn build(p: &PhysicalParams) -> Self {
        let hairs: Vec<(PhysicalHair, f32)> =
            crate::energy::gauss_legendre_rule(-1.0, 1.0, H_PANELS)
                .into_iter()
                .map(|(h, w)| (PhysicalHair::new(p, h as f32), 0.5 * w as f32))
                .collect();
        let center = PhysicalHair::new(p, 0.0);
        let mut lobes = vec![[0.0f32; 9]; THETA_NODES * PHI_NODES];
        let mut residual = vec![Vec3::ZERO; THETA_NODES];
        let mut logistic = [0.0f32; PHI_NODES];
        for k in 0..THETA_NODES {
            // Directions exactly along the fiber are degenerate; stay just inside.
            let sin_o = theta_node(k).sin().clamp(-0.9999, 0.9999);
            let cos_o = safe_sqrt(1.0 - sin_o * sin_o);
            let row = &mut lobes[k * PHI_NODES..(k + 1) * PHI_NODES];
            for (hair, w) in &hairs {
                let geo = hair.outgoing(sin_o, cos_o);
                let ap = hair.ap(cos_o, hair.transmittance(geo.path));
                residual[k] += ap[RESIDUAL] * *w;
                for (l, &center_phi) in hair.phi_p(geo.gamma_t).iter().enumerate() {
                    for (j, n) in logistic.iter_mut().enumerate() {
                        *n = hair.trimmed_logistic(phi_node(j) - center_phi);
                    }
                    let a = ap[l] * *w;
                    for (cell, &n) in row.iter_mut().zip(&logistic) {
                        cell[3 * l] += a.x * n;
                        cell[3 * l + 1] += a.y * n;
                        cell[3 * l + 2] += a.z * n;
                    }
                }
            }
        }
        PhysicalFarField {
            center,
            lobes,
            residual,
        }
    }

    /// The per-lobe P averaged over h (R, TT, TRT, residual), directions in the fiber frame.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> PhysicalSample {
        let sin_o = wo.x.clamp(-1.0, 1.0);
        let cos_o = safe_sqrt(1.0 - sin_o * sin_o);
        let sin_i = wi.x.clamp(-1.0, 1.0);
        let cos_i = safe_sqrt(1.0 - sin_i * sin_i);
        let (x, mul) = self.center.mp_exponents(sin_o, cos_o, sin_i, cos_i);
        let e = lanes::exp(x);
        let phi = lanes::atan2(wo.y * wi.z - wo.z * wi.y, wo.y * wi.y + wo.z * wi.z).abs();

        // Bilinear in (θ_o, |φ|).
        let u = (lanes::asin(sin_o) * (1.0 / PI) + 0.5) * (THETA_NODES - 1) as f32;
        let k = (u as usize).min(THETA_NODES - 2);
        let tu = u - k as f32;
        let v = phi * ((PHI_NODES - 1) as f32 / PI);
        let j = (v as usize).min(PHI_NODES - 2);
        let tv = v - j as f32;
        let at = |k: usize, j: usize| &self.lobes[k * PHI_NODES + j];
        let (c00, c01, c10, c11) = (at(k, j), at(k, j + 1), at(k + 1, j), at(k + 1, j + 1));
        let w = [
            (1.0 - tu) * (1.0 - tv),
            (1.0 - tu) * tv,
            tu * (1.0 - tv),
            tu * tv,
        ];
        let mut an = [0.0f32; 9];
        for (i, a) in an.iter_mut().enumerate() {
            *a = w[0] * c00[i] + w[1] * c01[i] + w[2] * c10[i] + w[3] * c11[i];
        }
        let res = self.residual[k] * (1.0 - tu) + self.residual[k + 1] * tu;
        let mut lobes = [Vec3::ZERO; LOBE_COUNT];
        for (l, lobe) in lobes.iter_mut().take(3).enumerate() {
            *lobe = Vec3::new(an[3 * l], an[3 * l + 1], an[3 * l + 2]) * (e[l] * mul[l]);
        }
        lobes[RESIDUAL] = res * (e[RESIDUAL] * mul[RESIDUAL] * (0.5 / PI));
        PhysicalSample { lobes }
    }
}

fn theta_node(k: usize) -> f32 {
    PI * (k as f32 / (THETA_NODES - 1) as f32 - 0.5)
}

fn phi_node(j: usize) -> f32 {
    PI * j as f32 / (PHI_NODES - 1) as f32
}

/// Gauss–Legendre nodes on [−1, 1] with weights summing to 1 (8 points).
const COVER_NODES: [(f32, f32); 8] = [
    (-0.960_289_9, 0.050_614_27),
    (-0.796_666_5, 0.111_190_52),
    (-0.525_532_4, 0.156_853_32),
    (-0.183_434_64, 0.181_341_89),
    (0.183_434_64, 0.181_341_89),
    (0.525_532_4, 0.156_853_32),
    (0.796_666_5, 0.111_190_52),
    (0.960_289_9, 0.050_614_27),
];

/// Covered parts at least this long (as half lengths in h) read the far field: such a part
/// belongs to a hair at most about two pixels wide, whose neighbouring pixels see the rest of
/// it, so the image cannot tell its own part of the average from the whole.
const FAR_FIELD_HALF: f32 = 0.5;

/// The physical P averaged over the covered part `[h − h_half, h + h_half]` of the fiber (clamped
/// to [−1, 1]): the one averaging rule of the renderer and the plots. Half the fiber or more
/// reads `far` when given; a part of it is integrated by 8-point Gauss–Legendre quadrature (8 and 16
/// points agree within 0.3% on rendered images); a sliver (h_half ≤ 0.05) is evaluated at h.
pub fn average_over(
    p: &PhysicalParams,
    far: Option<&PhysicalFarField>,
    wo: Vec3,
    wi: Vec3,
    h: f32,
    h_half: f32,
) -> PhysicalSample {
    if h_half >= FAR_FIELD_HALF {
        if let Some(f) = far {
            return f.eval(wo, wi);
        }
    }
    if h_half.is_nan() || h_half <= 0.05 {
        return PhysicalHair::new(p, h).eval(wo, wi);
    }
    let h_half = h_half.min(1.0);
    let mut lobes = [Vec3::ZERO; LOBE_COUNT];
    for (x, w) in COVER_NODES {
        let s = PhysicalHair::new(p, (h + x * h_half).clamp(-1.0, 1.0)).eval(wo, wi);
        for (acc, l) in lobes.iter_mut().zip(s.lobes) {
            *acc += l * w;
        }
    }
    PhysicalSample { lobes }
}
