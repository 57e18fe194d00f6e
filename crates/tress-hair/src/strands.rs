//! The strand set: every strand of a groom as polylines in structure-of-arrays form.

use glam::{Vec2, Vec3};
use std::ops::Range;

/// Hair strands as polylines, structure-of-arrays: strand `s` owns the points
/// `points[offsets[s]..offsets[s + 1]]` (root first), and its id is `s`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StrandSet {
    /// Every point of every strand, strand after strand, root to tip (scene units, ~cm).
    pub points: Vec<Vec3>,
    /// Radius at each point (scene units); tapers from root to tip for generated hair.
    pub radii: Vec<f32>,
    /// Optional linear RGB color at each point (one per point when present).
    pub colors: Option<Vec<Vec3>>,
    /// Start index of each strand in `points`, plus a final entry equal to `points.len()`.
    pub offsets: Vec<u32>,
    /// Per-strand root parameterization in [0, 1]² (see [`root_uv_about_origin`]).
    pub root_uv: Vec<Vec2>,
}

impl StrandSet {
    /// Number of strands.
    pub fn strand_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of points over all strands.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// The index range of strand `s` in `points` / `radii` / `colors` (panics if `s` is out of range).
    pub fn strand(&self, s: usize) -> Range<usize> {
        self.offsets[s] as usize..self.offsets[s + 1] as usize
    }

    /// Axis-aligned bounds (min, max) of all points; `(0, 0)` for an empty set.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds_of(&self.points)
    }

    /// Largest radius of any point (0 for an empty set): what a renderer pads bounds with.
    pub fn max_radius(&self) -> f32 {
        self.radii.iter().copied().fold(0.0, f32::max)
    }

    /// Checks the invariants every consumer relies on, naming the first strand/point that breaks one:
    /// consistent array lengths, offsets from 0 rising to `points.len()`, at least 2 points per
    /// strand, finite points, finite non-negative radii, finite colors and root UVs.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.points.len();
        if self.offsets.is_empty() {
            return Err("offsets is empty: it needs one entry per strand plus a final one".into());
        }
        if self.offsets[0] != 0 {
            return Err(format!("offsets[0] is {}, must be 0", self.offsets[0]));
        }
        let last = *self.offsets.last().unwrap_or(&0) as usize;
        if last != n {
            return Err(format!(
                "the last offset is {last} but there are {n} points (they must be equal)"
            ));
        }
        if self.radii.len() != n {
            return Err(format!(
                "{} radii for {n} points (need one per point)",
                self.radii.len()
            ));
        }
        if let Some(c) = &self.colors {
            if c.len() != n {
                return Err(format!(
                    "{} colors for {n} points (need one per point)",
                    c.len()
                ));
            }
        }
        let strands = self.strand_count();
        if self.root_uv.len() != strands {
            return Err(format!(
                "{} root UVs for {strands} strands (need one per strand)",
                self.root_uv.len()
            ));
        }
        for s in 0..strands {
            let (a, b) = (self.offsets[s] as usize, self.offsets[s + 1] as usize);
            if b < a + 2 {
                return Err(format!(
                    "strand {s} has {} point(s); every strand needs at least 2",
                    b.saturating_sub(a)
                ));
            }
            for i in a..b {
                let p = self.points[i];
                if !p.is_finite() {
                    return Err(format!(
                        "strand {s} point {}: position {p} is not finite",
                        i - a
                    ));
                }
                let r = self.radii[i];
                if !(r.is_finite() && r >= 0.0) {
                    return Err(format!(
                        "strand {s} point {}: radius {r} must be finite and >= 0",
                        i - a
                    ));
                }
                if let Some(c) = &self.colors {
                    if !c[i].is_finite() {
                        return Err(format!(
                            "strand {s} point {}: color {} is not finite",
                            i - a,
                            c[i]
                        ));
                    }
                }
            }
            if !self.root_uv[s].is_finite() {
                return Err(format!(
                    "strand {s}: root UV {} is not finite",
                    self.root_uv[s]
                ));
            }
        }
        Ok(())
    }
}

/// Axis-aligned bounds (min, max) of a point list; `(0, 0)` when it is empty.
pub(crate) fn bounds_of(points: &[Vec3]) -> (Vec3, Vec3) {
    if points.is_empty() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// The root UV tress uses everywhere: spherical coordinates of the root about the origin (the
/// groomer's head / ball center), `u = 0.5 + atan2(x, z) / 2π` (the face, +z, at u = 0.5) and
/// `v = acos(y / |p|) / π` (0 at the crown, 1 at the bottom); both in [0, 1].
/// `.hair` files carry no UVs, so reading one recomputes them with this same rule.
pub fn root_uv_about_origin(root: Vec3) -> Vec2 {
    let r = root.length();
    if r.is_nan() || r <= 0.0 || !r.is_finite() {
        return Vec2::new(0.5, 0.5);
    }
    let u = 0.5 + root.x.atan2(root.z) * (0.5 / std::f32::consts::PI);
    let v = (root.y / r).clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
    Vec2::new(u.clamp(0.0, 1.0), v.clamp(0.0, 1.0))
}
