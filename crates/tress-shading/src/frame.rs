//! The fiber frame: angles of a direction relative to the hair tangent (x axis).

use glam::Vec3;

/// Longitudinal and azimuthal angles of one direction in the fiber frame (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirAngles {
    /// Inclination from the normal plane, `asin(w.x)`, in [−π/2, π/2].
    pub theta: f32,
    /// Azimuth `atan2(w.z, w.y)` in [−π, π].
    pub phi: f32,
}

impl DirAngles {
    /// Angles of a (not necessarily normalised) direction; `w.x` is clamped to [−1, 1].
    #[inline]
    pub fn of(w: Vec3) -> Self {
        DirAngles {
            theta: w.x.clamp(-1.0, 1.0).asin(),
            phi: w.z.atan2(w.y),
        }
    }
}

/// Wraps an angle difference to [−π, π].
#[inline]
pub fn wrap_pi(mut a: f32) -> f32 {
    use std::f32::consts::PI;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a < -PI {
        a += 2.0 * PI;
    }
    a
}

/// The half angles and relative azimuth of a pair of directions (radians), with the two
/// derived factors every lobe shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairAngles {
    /// Inclination of ω_i (toward the light).
    pub theta_i: f32,
    /// Inclination of ω_o (toward the viewer).
    pub theta_o: f32,
    /// θ_h = (θ_i + θ_o)/2.
    pub theta_h: f32,
    /// θ_d = (θ_o − θ_i)/2.
    pub theta_d: f32,
    /// |φ_o − φ_i| wrapped to [0, π].
    pub abs_phi: f32,
    /// π − |φ|, kept apart from `abs_phi` because it is exact near φ = π, where TT peaks.
    pub phi_to_pi: f32,
    /// cos θ_i / cos² θ_d: turns a sum of f'_X into projected scattering P.
    pub projection: f32,
    /// cos(|φ|/2), the azimuthal function of R and TRT.
    pub cos_half_phi: f32,
}

/// Floor of cos² θ_d: it vanishes only for opposite poles, where P is 0 anyway.
const MIN_COS2_THETA_D: f32 = 1e-12;

impl PairAngles {
    /// Angles of the pair (ω_o toward the viewer, ω_i toward the light); `w.x` is clamped to
    /// [−1, 1]. The inclinations come from one two-lane asin and π − |φ| from one atan2 of
    /// the normal-plane cross and dot products: two short, independent dependency chains
    /// (evaluation is latency bound, not instruction bound).
    #[inline]
    pub fn of(wo: Vec3, wi: Vec3) -> Self {
        use crate::simd::F4;
        use std::f32::consts::PI;
        let si = wi.x.clamp(-1.0, 1.0);
        let so = wo.x.clamp(-1.0, 1.0);
        let [theta_i, theta_o, _, _] =
            crate::lanes::asin4(F4::from_array([si, so, 0.0, 0.0])).to_array();
        // (1 − s)(1 + s) keeps its precision near the poles, where 1 − s² would cancel.
        let [ci, co, _, _] =
            F4::from_array([(1.0 - si) * (1.0 + si), (1.0 - so) * (1.0 + so), 0.0, 0.0])
                .max_or(F4::splat(0.0))
                .sqrt()
                .to_array();
        let dot = wo.y * wi.y + wo.z * wi.z;
        let cross = (wi.y * wo.z - wi.z * wo.y).abs();
        // atan2(y, −x) = π − atan2(y, x) for y ≥ 0: π − |φ| directly keeps its precision at
        // φ = π, where TT peaks and cos(|φ|/2) vanishes. A zero projection (a direction along
        // the fiber) has no azimuth: it counts as φ = 0.
        let flat = cross == 0.0 && dot == 0.0;
        let back_x = if flat { -1.0 } else { -dot };
        let pi_minus_phi = crate::lanes::atan2_4_nonzero(
            F4::from_array([cross, 0.0, 0.0, 0.0]),
            F4::from_array([back_x, 1.0, 1.0, 1.0]),
        )
        .to_array()[0];
        // cos² θ_d = (1 + cos(θ_o − θ_i)) / 2.
        let cos2_d = 0.5 * (1.0 + co * ci + so * si);
        PairAngles {
            theta_i,
            theta_o,
            theta_h: 0.5 * (theta_i + theta_o),
            theta_d: 0.5 * (theta_o - theta_i),
            abs_phi: PI - pi_minus_phi,
            phi_to_pi: pi_minus_phi,
            projection: ci / cos2_d.max(MIN_COS2_THETA_D),
            // cos(|φ|/2) = sin((π − |φ|)/2).
            cos_half_phi: crate::lanes::sin_quadrant(0.5 * pi_minus_phi),
        }
    }

    /// Angles of the pair from already computed per-direction angles.
    #[inline]
    pub fn from_angles(i: DirAngles, o: DirAngles) -> Self {
        let theta_d = 0.5 * (o.theta - i.theta);
        let abs_phi = wrap_pi(o.phi - i.phi).abs();
        let cos_d = theta_d.cos();
        PairAngles {
            theta_i: i.theta,
            theta_o: o.theta,
            theta_h: 0.5 * (i.theta + o.theta),
            theta_d,
            abs_phi,
            phi_to_pi: std::f32::consts::PI - abs_phi,
            projection: i.theta.cos() / (cos_d * cos_d).max(MIN_COS2_THETA_D),
            cos_half_phi: (0.5 * abs_phi).cos(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_pair_angles_agree_with_the_definitions() {
        let mut s = 7u32;
        let mut next = || {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            (s >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 1.0
        };
        for _ in 0..10_000 {
            let wo = Vec3::new(next(), next(), next()).normalize();
            let wi = Vec3::new(next(), next(), next()).normalize();
            let fast = PairAngles::of(wo, wi);
            let slow = PairAngles::from_angles(DirAngles::of(wi), DirAngles::of(wo));
            for (a, b) in [
                (fast.theta_h, slow.theta_h),
                (fast.theta_d, slow.theta_d),
                (fast.abs_phi, slow.abs_phi),
                (fast.cos_half_phi, slow.cos_half_phi),
            ] {
                assert!((a - b).abs() < 2e-6, "{fast:?} vs {slow:?}");
            }
            // Near the poles cos(asin x) itself is only good to ~1e-7 absolute.
            let err = (fast.projection - slow.projection).abs();
            assert!(err < 1e-5 * slow.projection + 2e-7, "{fast:?} vs {slow:?}");
        }
    }
}
