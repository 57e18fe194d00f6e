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

/// The half angles and relative azimuth of a pair of directions (radians).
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
}

impl PairAngles {
    /// Angles of the pair (ω_o toward the viewer, ω_i toward the light).
    #[inline]
    pub fn of(wo: Vec3, wi: Vec3) -> Self {
        let o = DirAngles::of(wo);
        let i = DirAngles::of(wi);
        Self::from_angles(i, o)
    }

    /// Angles of the pair from already computed per-direction angles.
    #[inline]
    pub fn from_angles(i: DirAngles, o: DirAngles) -> Self {
        PairAngles {
            theta_i: i.theta,
            theta_o: o.theta,
            theta_h: 0.5 * (i.theta + o.theta),
            theta_d: 0.5 * (o.theta - i.theta),
            abs_phi: wrap_pi(o.phi - i.phi).abs(),
        }
    }
}
