//! The strands prepared for rendering: segments, smooth tangents, and the head ellipsoid's
//! ray queries.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::ext::{Ellipsoid, StrandSet};

/// What the renderer derives from a strand set once: segments and a smooth tangent per point
/// (owned, so a preview session can keep it across renders of the same strands).
pub(crate) struct HairPrep {
    /// Tangent per point (root → tip), averaged over the adjacent segments.
    pub tangents: Vec<Vec3>,
    /// First point index of each segment.
    pub seg_point: Vec<u32>,
    /// Strand of each segment.
    pub seg_strand: Vec<u32>,
}

/// Strands flattened into segments: the set and its preparation together.
#[derive(Clone, Copy)]
pub(crate) struct Hair<'a> {
    pub set: &'a StrandSet,
    pub prep: &'a HairPrep,
}

impl HairPrep {
    /// Prepares `set` (already validated).
    pub fn new(set: &StrandSet) -> HairPrep {
        let n = set.strand_count();
        let ranges: Vec<_> = (0..n).map(|s| set.strand(s)).collect();
        let (seg_point, seg_strand): (Vec<u32>, Vec<u32>) = ranges
            .par_iter()
            .enumerate()
            .flat_map_iter(|(s, r)| {
                (r.start..r.end.saturating_sub(1)).map(move |i| (i as u32, s as u32))
            })
            .unzip();
        let mut tangents = vec![Vec3::X; set.points.len()];
        let pts = &set.points;
        // Per strand in parallel; every tangent depends only on its neighbours. The strands'
        // points are consecutive from 0 (validated offsets), so the tangents split into one
        // slice per strand.
        let mut parts = Vec::with_capacity(n);
        let mut rest: &mut [Vec3] = &mut tangents;
        for r in &ranges {
            let (mine, tail) = rest.split_at_mut(r.len().min(rest.len()));
            parts.push((r.clone(), mine));
            rest = tail;
        }
        parts.into_par_iter().for_each(|(r, out)| {
            for (o, i) in out.iter_mut().zip(r.start..r.end) {
                let a = if i > r.start { pts[i - 1] } else { pts[i] };
                let b = if i + 1 < r.end { pts[i + 1] } else { pts[i] };
                *o = (b - a).try_normalize().unwrap_or(Vec3::X);
            }
        });
        HairPrep {
            tangents,
            seg_point,
            seg_strand,
        }
    }
}

impl<'a> Hair<'a> {
    /// Number of segments.
    #[inline]
    pub fn segment_count(&self) -> usize {
        self.prep.seg_point.len()
    }

    /// End points and radii of segment `s`.
    #[inline]
    pub fn segment_world(&self, s: usize) -> (Vec3, Vec3, f32, f32) {
        let i = self.prep.seg_point[s] as usize;
        let p = &self.set.points;
        let r = &self.set.radii;
        (p[i], p[i + 1], r[i], r[i + 1])
    }

    /// Position, tangent, strand id, t along the strand and root UV at parameter `u` of
    /// segment `s`.
    #[inline]
    pub fn point_on(&self, s: usize, u: f32) -> (Vec3, Vec3, u32, f32, Vec2) {
        let i = self.prep.seg_point[s] as usize;
        let strand = self.prep.seg_strand[s];
        let r = self.set.strand(strand as usize);
        let pos = self.set.points[i].lerp(self.set.points[i + 1], u);
        let tan = self.prep.tangents[i]
            .lerp(self.prep.tangents[i + 1], u)
            .try_normalize()
            .unwrap_or(self.prep.tangents[i]);
        let nseg = (r.end - r.start).saturating_sub(1).max(1) as f32;
        let t = ((i - r.start) as f32 + u) / nseg;
        let uv = self
            .set
            .root_uv
            .get(strand as usize)
            .copied()
            .unwrap_or(Vec2::ZERO);
        (pos, tan, strand, t.clamp(0.0, 1.0), uv)
    }
}

/// The nearest hit distance of the ray `o + t d` (t > 0) with the ellipsoid, if any.
#[inline]
pub(crate) fn ray_ellipsoid(e: &Ellipsoid, o: Vec3, d: Vec3) -> Option<f32> {
    e.ray_intersect(o, d)
}

/// Outward unit normal of the ellipsoid at a surface point.
#[inline]
pub(crate) fn ellipsoid_normal(e: &Ellipsoid, p: Vec3) -> Vec3 {
    let inv = e.radii.recip();
    ((p - e.center) * inv * inv)
        .try_normalize()
        .unwrap_or(Vec3::Y)
}

/// How much of the light toward `wi` (at distance `dist`) reaches `p` past the head: 1 clear,
/// 0 blocked, with a narrow soft edge so shadow boundaries do not alias.
#[inline]
pub(crate) fn head_visibility(e: &Ellipsoid, p: Vec3, wi: Vec3, dist: f32) -> f32 {
    let inv = e.radii.recip();
    let o = (p - e.center) * inv;
    let d = wi * inv;
    let dd = d.dot(d);
    let t = -o.dot(d) / dd;
    if t <= 0.0 || t >= dist {
        return 1.0;
    }
    let m = (o + d * t).length();
    crate::scene::smoothstep(0.97, 1.03, m)
}

/// `x.floor()` without the libm call the x86-64 baseline makes for it (no SSE4.1 `roundss`);
/// exact for |x| < 2³¹.
#[inline(always)]
pub(crate) fn ffloor(x: f32) -> f32 {
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_unit_sphere_at_distance_and_shadow_is_cast() {
        let e = Ellipsoid {
            center: Vec3::ZERO,
            radii: Vec3::new(2.0, 1.0, 1.0),
        };
        let t = ray_ellipsoid(&e, Vec3::new(-5.0, 0.0, 0.0), Vec3::X).unwrap();
        assert!((t - 3.0).abs() < 1e-5);
        assert!(ray_ellipsoid(&e, Vec3::new(-5.0, 2.0, 0.0), Vec3::X).is_none());
        let n = ellipsoid_normal(&e, Vec3::new(2.0, 0.0, 0.0));
        assert!((n - Vec3::X).length() < 1e-6);
        // A point behind the head, light in front: blocked; light behind it: clear.
        let p = Vec3::new(0.0, 0.0, -3.0);
        assert_eq!(head_visibility(&e, p, Vec3::Z, f32::INFINITY), 0.0);
        assert_eq!(head_visibility(&e, p, -Vec3::Z, f32::INFINITY), 1.0);
        // A point light between the point and the head does not get shadowed.
        assert_eq!(head_visibility(&e, p, Vec3::Z, 1.0), 1.0);
    }
}
