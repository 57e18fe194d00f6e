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
        let pts = &set.points;
        // Groups of whole strands, each owning a consecutive run of points and of segments
        // (validated offsets rise from 0), filled in parallel.
        const GROUP: usize = 256;
        let mut tangents = vec![Vec3::X; pts.len()];
        let nseg: usize = (0..n).map(|s| set.strand(s).len().saturating_sub(1)).sum();
        let mut seg_point = vec![0u32; nseg];
        let mut seg_strand = vec![0u32; nseg];
        let mut groups = Vec::with_capacity(n.div_ceil(GROUP));
        let (mut t_rest, mut p_rest, mut s_rest): (&mut [Vec3], &mut [u32], &mut [u32]) =
            (&mut tangents, &mut seg_point, &mut seg_strand);
        for g in (0..n).step_by(GROUP) {
            let strands = g..(g + GROUP).min(n);
            let points: usize = strands.clone().map(|s| set.strand(s).len()).sum();
            let segs: usize = strands
                .clone()
                .map(|s| set.strand(s).len().saturating_sub(1))
                .sum();
            let (points, segs) = (
                points.min(t_rest.len()),
                segs.min(p_rest.len()).min(s_rest.len()),
            );
            let (t, tr) = std::mem::take(&mut t_rest).split_at_mut(points);
            let (p, pr) = std::mem::take(&mut p_rest).split_at_mut(segs);
            let (q, qr) = std::mem::take(&mut s_rest).split_at_mut(segs);
            (t_rest, p_rest, s_rest) = (tr, pr, qr);
            groups.push((strands, t, p, q));
        }
        groups.into_par_iter().for_each(|(strands, tan, sp, ss)| {
            let (mut ti, mut si) = (0, 0);
            for s in strands {
                let r = set.strand(s);
                // Every tangent depends only on its neighbours.
                for i in r.clone() {
                    let a = if i > r.start { pts[i - 1] } else { pts[i] };
                    let b = if i + 1 < r.end { pts[i + 1] } else { pts[i] };
                    if let Some(o) = tan.get_mut(ti) {
                        *o = (b - a).try_normalize().unwrap_or(Vec3::X);
                    }
                    ti += 1;
                }
                for i in r.start..r.end.saturating_sub(1) {
                    if let (Some(p), Some(q)) = (sp.get_mut(si), ss.get_mut(si)) {
                        *p = i as u32;
                        *q = s as u32;
                    }
                    si += 1;
                }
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

    /// The strand's radius at parameter `u` of segment `s`.
    #[inline]
    pub fn radius_on(&self, s: usize, u: f32) -> f32 {
        let i = self.prep.seg_point[s] as usize;
        let r = &self.set.radii;
        r[i] + (r[i + 1] - r[i]) * u
    }

    /// The groom's own color at parameter `u` of segment `s` (white when it has none).
    #[inline]
    pub fn color_on(&self, s: usize, u: f32) -> Vec3 {
        match &self.set.colors {
            Some(c) => {
                let i = self.prep.seg_point[s] as usize;
                c[i].lerp(c[i + 1], u)
            }
            None => Vec3::ONE,
        }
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
    // Far outside or deep inside the smoothstep's band its value is exactly 1 or 0: no
    // square root or division (1.07 > 1.03², 0.94 < 0.97², so the bounds keep every result).
    let m2 = (o + d * t).length_squared();
    if m2 >= 1.07 {
        return 1.0;
    }
    if m2 <= 0.94 {
        return 0.0;
    }
    crate::scene::smoothstep(0.97, 1.03, m2.sqrt())
}

/// Whether `strand` is among the one in `stride` that a coarse preview level and its shadow
/// maps draw (picked by a well-mixed hash, so no pattern of the groom's order shows); every
/// strand for a stride of 1.
#[inline]
pub(crate) fn strand_drawn(strand: u32, stride: u32) -> bool {
    stride <= 1 || strand_hash(strand).is_multiple_of(stride)
}

/// A well-mixed hash of a strand index.
#[inline]
fn strand_hash(strand: u32) -> u32 {
    let mut x = strand.wrapping_mul(0x9e37_79b1);
    x ^= x >> 15;
    x = x.wrapping_mul(0x85eb_ca6b);
    x ^ (x >> 13)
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
