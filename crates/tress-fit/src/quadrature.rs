//! The fixed quadrature of direction pairs the physical fit integrates over.
//!
//! Both directions are weighted by solid angle: dω = d(sin θ) dφ, so Gauss–Legendre nodes in
//! sin θ (not θ) make the rule exact for smooth integrands of the measure. Every model the fit
//! compares depends on the azimuths only through |φ_o − φ_i| (the AFC by definition, the
//! h-averaged physical model because h → −h mirrors every lobe), so ω_i is fixed at φ_i = 0
//! and |φ| runs over [0, π]; the factor 2·2π this drops cancels in a relative error.

use glam::Vec3;
use tress_shading::energy::gauss_legendre_rule;
use tress_shading::frame::PairAngles;

/// One direction pair of the quadrature.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// Toward the viewer, fiber frame.
    pub wo: Vec3,
    /// Toward the light, fiber frame.
    pub wi: Vec3,
    /// The pair's angles (θ_h, θ_d, |φ|, projection), as the AFC evaluation uses them.
    pub angles: PairAngles,
    /// Solid-angle weight of the pair (the rule's weights sum to 2·2·π).
    pub weight: f64,
}

/// Gauss–Legendre panels of 16 nodes in sin θ over [−1, 1] (32 nodes: about 4° apart at the
/// equator, a quarter of the narrowest physical lobe at β_m = 0.3).
pub const THETA_PANELS: usize = 2;
/// Gauss–Legendre panels of 16 nodes in |φ| over [0, π] (32 nodes, 5.6° apart at most).
pub const PHI_PANELS: usize = 2;

/// The fixed quadrature: every (θ_i, θ_o, |φ|) node, θ_i slowest. Same nodes, same order,
/// every call (the fit is deterministic).
pub fn pairs() -> Vec<Pair> {
    pairs_with(THETA_PANELS, PHI_PANELS)
}

/// The coarser rule the optimizer iterates on (16 nodes per axis, an eighth of the pairs:
/// each Levenberg–Marquardt step's QR factorization costs in proportion to the pairs); the
/// reported error is always measured on [`pairs`].
pub fn fit_pairs() -> Vec<Pair> {
    pairs_with(1, 1)
}

/// A quadrature with the given panel counts (the tests check the fixed one against finer).
pub fn pairs_with(theta_panels: usize, phi_panels: usize) -> Vec<Pair> {
    let s = gauss_legendre_rule(-1.0, 1.0, theta_panels);
    let p = gauss_legendre_rule(0.0, std::f64::consts::PI, phi_panels);
    let mut out = Vec::with_capacity(s.len() * s.len() * p.len());
    for &(si, wsi) in &s {
        let ci = (1.0 - si * si).max(0.0).sqrt();
        let wi = Vec3::new(si as f32, ci as f32, 0.0);
        for &(so, wso) in &s {
            let co = (1.0 - so * so).max(0.0).sqrt();
            for &(phi, wphi) in &p {
                let wo = Vec3::new(so as f32, (co * phi.cos()) as f32, (co * phi.sin()) as f32);
                out.push(Pair {
                    wo,
                    wi,
                    angles: PairAngles::of(wo, wi),
                    weight: wsi * wso * wphi,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_measure_the_two_spheres() {
        let q = pairs();
        assert_eq!(q.len(), 32 * 32 * 32);
        let total: f64 = q.iter().map(|p| p.weight).sum();
        // ∫ d(sin θ_i) ∫ d(sin θ_o) ∫_0^π dφ = 2 · 2 · π.
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-9, "{total}");
        for p in &q {
            assert!((p.wo.length() - 1.0).abs() < 1e-5 && (p.wi.length() - 1.0).abs() < 1e-5);
        }
    }
}
