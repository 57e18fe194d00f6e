//! Deep opacity maps: per light, a light-space grid of hair counts by depth, giving every
//! shading point the (fractional) number of hairs n between it and the light.
//!
//! Splats are accumulated in fixed point, each worker into its own integer map, and the maps
//! are summed: integer addition is associative (float is not), so the map is identical
//! whatever the thread count or scheduling, and no atomics contend in the hot loop.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use tress_shading::num::fast_floor;

use glam::{Vec2, Vec3, Vec4};
use rayon::prelude::*;

use crate::geom::{strand_drawn, Hair};
use crate::scene::{Light, LightKind};

/// Fixed-point scale of splatted hair counts (1/65536 of a hair).
const FIXED: f32 = 65536.0;

/// How a light looks at the scene: orthographic (directional) or perspective (point, spot).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightView {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    fwd: Vec3,
    /// Orthographic: texels per unit. Perspective: texels per unit of tan.
    scale: f32,
    perspective: bool,
    half_res: f32,
    near: f32,
    /// A cube face sees only part of the hair: segments that leave its (slightly widened)
    /// frustum are skipped, since they project too long to walk and a neighbouring face
    /// counts them.
    clip: bool,
}

impl LightView {
    fn new(light: &Light, center: Vec3, radius: f32, res: usize) -> LightView {
        let half_res = 0.5 * res as f32;
        let basis = |fwd: Vec3| {
            let helper = if fwd.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
            let right = fwd.cross(helper).normalize();
            let up = right.cross(fwd);
            (right, up)
        };
        match light.kind {
            LightKind::Directional { direction } => {
                let fwd = -direction.normalize_or(Vec3::Y);
                let (right, up) = basis(fwd);
                LightView {
                    eye: center - fwd * radius,
                    right,
                    up,
                    fwd,
                    scale: half_res / (1.02 * radius),
                    perspective: false,
                    half_res,
                    near: 0.0,
                    clip: false,
                }
            }
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                let d = center - position;
                let dist = d.length().max(1e-4);
                let fwd = d / dist;
                let (right, up) = basis(fwd);
                let half = (radius * 1.02 / dist).clamp(0.0, 0.97).asin().max(0.05);
                LightView {
                    eye: position,
                    right,
                    up,
                    fwd,
                    scale: half_res / half.tan(),
                    perspective: true,
                    half_res,
                    near: (dist - radius).max(1e-3 * radius),
                    clip: false,
                }
            }
        }
    }

    /// One face of a cube of perspective views from `center` (faces 0..6: +x, −x, +y, −y,
    /// +z, −z), a little wider than 90° so that neighbouring faces overlap.
    fn cube_face(center: Vec3, face: usize, res: usize) -> LightView {
        let axis = [
            Vec3::X,
            Vec3::NEG_X,
            Vec3::Y,
            Vec3::NEG_Y,
            Vec3::Z,
            Vec3::NEG_Z,
        ][face % 6];
        let helper = if axis.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
        let right = axis.cross(helper).normalize();
        let up = right.cross(axis);
        let half_res = 0.5 * res as f32;
        LightView {
            eye: center,
            right,
            up,
            fwd: axis,
            scale: half_res / CUBE_FACE_TAN,
            perspective: true,
            half_res,
            near: 1e-6,
            clip: true,
        }
    }

    /// Texel coordinates, depth along the light's axis, and texels per scene unit there.
    #[inline]
    fn project(&self, p: Vec3) -> Option<(Vec2, f32, f32)> {
        let c = p - self.eye;
        let z = c.dot(self.fwd);
        let (x, y) = (c.dot(self.right), c.dot(self.up));
        if self.perspective {
            if z < self.near * 0.5 {
                return None;
            }
            let k = self.scale / z;
            Some((
                Vec2::new(self.half_res + x * k, self.half_res - y * k),
                z,
                k,
            ))
        } else {
            let (uv, z) = self.project_orthographic(p);
            Some((uv, z, self.scale))
        }
    }

    /// [`LightView::project`] of an orthographic view: texel coordinates and depth.
    #[inline]
    fn project_orthographic(&self, p: Vec3) -> (Vec2, f32) {
        let c = p - self.eye;
        let z = c.dot(self.fwd);
        let (x, y) = (c.dot(self.right), c.dot(self.up));
        (
            Vec2::new(
                self.half_res + x * self.scale,
                self.half_res - y * self.scale,
            ),
            z,
        )
    }
}

/// Half-width of a cube face's view as a tangent (a little over 45°, so faces overlap).
const CUBE_FACE_TAN: f32 = 1.08;

/// The six perspective deep opacity maps, one per cube face, of hair seen from the head's
/// center, out to `extent` from it (see [`radial_hair_count`]); `None` when `cancel` was
/// raised meanwhile.
pub(crate) fn radial_maps(
    hair: &Hair,
    center: Vec3,
    extent: f32,
    (res, layers): (usize, usize),
    strand_stride: u32,
    cancel: &AtomicBool,
) -> Option<Vec<DeepOpacityMap>> {
    (0..6)
        .map(|f| {
            let view = LightView::cube_face(center, f, res);
            DeepOpacityMap::build_from(view, extent, hair, (res, layers), strand_stride, cancel)
        })
        .collect()
}

/// Hairs between the head and `p` along the line from the head's `center`, from the six
/// [`radial_maps`] (no hair grows inside the head, so the count from the center is the count
/// from the scalp): what the light the head reflects crosses to reach `p`.
pub(crate) fn radial_hair_count(faces: &[DeepOpacityMap], center: Vec3, p: Vec3) -> f32 {
    let d = p - center;
    let a = d.abs();
    let face = if a.x >= a.y && a.x >= a.z {
        usize::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + usize::from(d.y < 0.0)
    } else {
        4 + usize::from(d.z < 0.0)
    };
    faces.get(face).map_or(0.0, |m| m.hair_count(p))
}

/// One light's deep opacity map.
pub(crate) struct DeepOpacityMap {
    view: LightView,
    res: usize,
    layers: usize,
    /// Depth where each texel's first layer starts (∞ where no hair is near).
    z0: Vec<f32>,
    /// Layer coordinate per square root of depth behind a texel's start ([`layer_scale`]).
    layer_scale: f32,
    /// Cumulative hair count up to and including each layer, `[texel][layer]`, from
    /// `cumulative_start` on: a lookup reads one texel's layers, which start on a cache line
    /// (16 layers are one line), so each of the four texels of a lookup costs one memory
    /// access. A layer's own count is the difference of neighbours.
    cumulative: Vec<f32>,
    /// Where texel 0 starts in `cumulative` (64-byte aligned).
    cumulative_start: usize,
}

impl DeepOpacityMap {
    /// Builds the map of `light` over `hair` (whose bounding sphere is `center`, `radius`) at
    /// `(res, layers)`, from one strand in `strand_stride` (as the coarse preview draws them,
    /// by [`strand_drawn`]) counted that many times; `None` when `cancel` was raised meanwhile.
    pub(crate) fn build(
        light: &Light,
        hair: &Hair,
        center: Vec3,
        radius: f32,
        (res, layers): (usize, usize),
        strand_stride: u32,
        cancel: &AtomicBool,
    ) -> Option<DeepOpacityMap> {
        let view = LightView::new(light, center, radius, res);
        let extent = match light.kind {
            LightKind::Directional { .. } => 2.0 * radius,
            _ => {
                let dist = (center - view.eye).length();
                (dist + radius) - view.near
            }
        };
        Self::build_from(view, extent, hair, (res, layers), strand_stride, cancel)
    }

    /// As [`DeepOpacityMap::build`], seen through `view` with layers over `extent` of depth.
    fn build_from(
        view: LightView,
        extent: f32,
        hair: &Hair,
        (res, layers): (usize, usize),
        strand_stride: u32,
        cancel: &AtomicBool,
    ) -> Option<DeepOpacityMap> {
        let extent = extent.max(1e-4);
        let texels = res * res;
        let nseg = hair.segment_count();
        let stride = strand_stride.max(1);
        let weight = stride as f32;
        let drawn = |s: usize| strand_drawn(hair.prep.seg_strand[s], stride);
        let chunk = 4096;
        let mut ph = crate::timing::Phases::start();

        // An orthographic view projects each point once for both passes (a perspective one
        // projects every piece of a segment on its own).
        let projected: Vec<(Vec2, f32)> = if view.perspective {
            Vec::new()
        } else {
            hair.set
                .points
                .par_iter()
                .with_min_len(8192)
                .map(|&p| view.project_orthographic(p))
                .collect()
        };
        // Pass 1: the nearest hair depth per texel (positive floats order like their bits).
        // Each worker keeps a private map, merged by min: exact, so independent of scheduling.
        let nchunks = nseg.div_ceil(chunk);
        let zmin_bits = per_worker(
            nchunks,
            texels,
            f32::INFINITY.to_bits(),
            cancel,
            |c, zmin| {
                for s in (c * chunk..((c + 1) * chunk).min(nseg)).filter(|&s| drawn(s)) {
                    walk_segment(hair, s, &view, &projected, 1.0, |uv, z, _area| {
                        let (x, y) = (fast_floor(uv.x) as isize, fast_floor(uv.y) as isize);
                        if x >= 0 && y >= 0 && (x as usize) < res && (y as usize) < res {
                            let t = &mut zmin[y as usize * res + x as usize];
                            *t = (*t).min(z.max(0.0).to_bits());
                        }
                    });
                }
            },
        );
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        let zmin: Vec<f32> = merge(zmin_bits, |a, b| a.min(b))
            .into_par_iter()
            .map(f32::from_bits)
            .collect();
        ph.mark("dom zmin");
        // Each texel starts at its own nearest hair, so the front hair of every texel lies in
        // the thin first layer; texels without hair borrow the nearest neighbour's start (for
        // the bilinear spill of splats and lookups).
        let mut z0 = vec![f32::INFINITY; texels];
        z0.par_chunks_mut(res).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let mut m = zmin[y * res + x];
                if !m.is_finite() {
                    for dy in -1isize..=1 {
                        for dx in -1isize..=1 {
                            let (xx, yy) = (x as isize + dx, y as isize + dy);
                            if xx >= 0 && yy >= 0 && (xx as usize) < res && (yy as usize) < res {
                                m = m.min(zmin[yy as usize * res + xx as usize]);
                            }
                        }
                    }
                }
                *out = m;
            }
        });
        // Smooth the start surface (mean of the finite starts within 3 texels): texels with
        // very different starts would otherwise show the texel grid as shadow steps along
        // slanted hair. Start a little in front so the nearest hair lies inside layer 0.
        let filled = z0;
        let mut z0 = vec![f32::INFINITY; texels];
        z0.par_chunks_mut(res).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                if !filled[y * res + x].is_finite() {
                    continue;
                }
                let (mut sum, mut n) = (0.0f32, 0.0f32);
                for yy in y.saturating_sub(3)..(y + 4).min(res) {
                    for xx in x.saturating_sub(3)..(x + 4).min(res) {
                        let v = filled[yy * res + xx];
                        if v.is_finite() {
                            sum += v;
                            n += 1.0;
                        }
                    }
                }
                *out = sum / n - 0.002 * extent;
            }
        });

        ph.mark("dom z0");
        // Pass 2: splat projected hair area (in texel² = hair count per texel) into layers.
        // Fixed-point counts in private per-worker maps, merged by (wrapping) integer addition:
        // exact and associative, so the map does not depend on the thread count.
        let lf = layers as f32;
        let layer_scale = layer_scale(layers, extent);
        let acc = per_worker(nchunks, texels * layers, 0u32, cancel, |c, acc| {
            for s in (c * chunk..((c + 1) * chunk).min(nseg)).filter(|&s| drawn(s)) {
                walk_segment(hair, s, &view, &projected, 2.0, |uv, z, area| {
                    let area = area * weight;
                    let (x, y, weights) = bilinear(uv);
                    if x >= 0 && y >= 0 && (x as usize) + 1 < res && (y as usize) + 1 < res {
                        // All four texels inside (nearly always): the four taps as one
                        // four-wide computation (the compiler vectorizes these loops), then
                        // four scatters.
                        let t0 = y as usize * res + x as usize;
                        let texel = [t0, t0 + 1, t0 + res, t0 + res + 1];
                        let zs = texel.map(|t| z0[t]);
                        let q = layer_positions(z, zs, layer_scale);
                        let mut layer = [0u32; 4];
                        let mut value = [0u32; 4];
                        for i in 0..4 {
                            layer[i] = layer_index(q[i], lf);
                            value[i] = (area * weights[i] * FIXED).round() as u32;
                        }
                        for i in 0..4 {
                            if zs[i].is_finite() && value[i] > 0 {
                                let a = &mut acc[texel[i] * layers + layer[i] as usize];
                                *a = a.wrapping_add(value[i]);
                            }
                        }
                    } else {
                        for (i, (dx, dy)) in
                            [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate()
                        {
                            let (x, y) = (x + dx, y + dy);
                            if x < 0 || y < 0 || x as usize >= res || y as usize >= res {
                                continue;
                            }
                            let t = y as usize * res + x as usize;
                            let zs = z0[t];
                            let k = layer_index(layer_position(z - zs, layer_scale), lf);
                            let v = (area * weights[i] * FIXED).round() as u32;
                            if zs.is_finite() && v > 0 {
                                let a = &mut acc[t * layers + k as usize];
                                *a = a.wrapping_add(v);
                            }
                        }
                    }
                });
            }
        });
        ph.mark("dom splat");
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        let raw: Vec<f32> = merge(acc, u32::wrapping_add)
            .into_par_iter()
            .map(|a| a as f32 / FIXED)
            .collect();
        ph.mark("dom convert");
        let bins = blur_layers(&raw, res, layers);
        ph.mark("dom blur");
        // Up to 15 floats of slack put texel 0 on a 64-byte boundary; the buffer is never
        // resized, so the offset stays valid.
        let mut cumulative = vec![0.0f32; bins.len() + 15];
        let cumulative_start = cumulative.as_ptr().align_offset(64).min(15);
        cumulative[cumulative_start..cumulative_start + bins.len()]
            .par_chunks_mut(layers)
            .zip(bins.par_chunks(layers))
            .for_each(|(c, b)| {
                let mut sum = 0.0;
                for (c, b) in c.iter_mut().zip(b) {
                    sum += b;
                    *c = sum;
                }
            });
        ph.mark("dom cumulative");
        Some(DeepOpacityMap {
            view,
            res,
            layers,
            z0,
            layer_scale,
            cumulative,
            cumulative_start,
        })
    }

    /// The number of hairs between `p` and the light (bilinear across texels, linear within a
    /// layer, so it is continuous in p).
    pub(crate) fn hair_count(&self, p: Vec3) -> f32 {
        let Some((uv, z, _)) = self.view.project(p) else {
            return 0.0;
        };
        let lf = self.layers as f32;
        let (x, y, weights) = bilinear(uv);
        let res = self.res;
        // The count below the layer coordinate `qd` of texel `t` (linear within the layer).
        let below = |t: usize, qd: f32| {
            let base = self.cumulative_start + t * self.layers;
            let cum = &self.cumulative[base..base + self.layers];
            let k = qd.min(lf) as usize;
            if k >= self.layers {
                cum[self.layers - 1]
            } else {
                let before = if k == 0 { 0.0 } else { cum[k - 1] };
                before + (qd - k as f32) * (cum[k] - before)
            }
        };
        let mut n = 0.0;
        if x >= 0 && y >= 0 && (x as usize) + 1 < res && (y as usize) + 1 < res {
            // All four texels inside (nearly always): their layer coordinates as one four-wide
            // computation, then the four reads. A skipped texel adds an exact zero, so the sum
            // is the one of the general path below.
            let t0 = y as usize * res + x as usize;
            let texel = [t0, t0 + 1, t0 + res, t0 + res + 1];
            let zs = texel.map(|t| self.z0[t]);
            let qd = layer_positions(z, zs, self.layer_scale);
            for i in 0..4 {
                if weights[i] != 0.0 && zs[i].is_finite() && z > zs[i] {
                    n += weights[i] * below(texel[i], qd[i]);
                }
            }
            return n;
        }
        for (i, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
            let (x, y) = (x + dx, y + dy);
            let w = weights[i];
            if x < 0 || y < 0 || x as usize >= res || y as usize >= res || w == 0.0 {
                continue;
            }
            let t = y as usize * res + x as usize;
            let zs = self.z0[t];
            if !zs.is_finite() || z <= zs {
                continue;
            }
            n += w * below(t, layer_position(z - zs, self.layer_scale));
        }
        n
    }
}

/// Runs `f(chunk, map)` for every chunk in `0..nchunks`, each worker thread filling its own
/// map of `len` values starting at `init` (chunks are handed out dynamically); returns the
/// maps. Only for associative, commutative merges: which worker took which chunk varies.
/// Raising `cancel` stops handing out chunks (the maps are then incomplete).
fn per_worker<T: Copy + Send + Sync>(
    nchunks: usize,
    len: usize,
    init: T,
    cancel: &AtomicBool,
    f: impl Fn(usize, &mut [T]) + Sync,
) -> Vec<Vec<T>> {
    let workers = rayon::current_num_threads().clamp(1, 8).min(nchunks.max(1));
    let next = AtomicUsize::new(0);
    (0..workers)
        .into_par_iter()
        .map(|_| {
            let mut map = vec![init; len];
            loop {
                let c = next.fetch_add(1, Ordering::Relaxed);
                if c >= nchunks || cancel.load(Ordering::Relaxed) {
                    break;
                }
                f(c, &mut map);
            }
            map
        })
        .collect()
}

/// Folds the maps of [`per_worker`] element-wise with `op` into the first one.
fn merge<T: Copy + Send + Sync>(mut maps: Vec<Vec<T>>, op: impl Fn(T, T) -> T + Sync) -> Vec<T> {
    if maps.is_empty() {
        return Vec::new();
    }
    let mut out = maps.swap_remove(0);
    if maps.is_empty() {
        return out;
    }
    const BLOCK: usize = 16384;
    out.par_chunks_mut(BLOCK).enumerate().for_each(|(b, o)| {
        for m in &maps {
            for (x, &y) in o.iter_mut().zip(&m[b * BLOCK..]) {
                *x = op(*x, y);
            }
        }
    });
    out
}

/// A separable [1 2 1]/4 blur across texels of every layer: softens the shadow of single
/// clumps at texel scale (which would otherwise read as blotches) while keeping the total.
fn blur_layers(src: &[f32], res: usize, layers: usize) -> Vec<f32> {
    let mut tmp = vec![0.0f32; src.len()];
    let row = res * layers;
    tmp.par_chunks_mut(row).enumerate().for_each(|(y, out)| {
        for x in 0..res {
            let l = x.saturating_sub(1);
            let r = (x + 1).min(res - 1);
            for k in 0..layers {
                let at = |xx: usize| src[(y * res + xx) * layers + k];
                out[x * layers + k] = 0.25 * at(l) + 0.5 * at(x) + 0.25 * at(r);
            }
        }
    });
    let mut dst = vec![0.0f32; src.len()];
    dst.par_chunks_mut(row).enumerate().for_each(|(y, out)| {
        let u = y.saturating_sub(1);
        let d = (y + 1).min(res - 1);
        for i in 0..row {
            out[i] = 0.25 * tmp[u * row + i] + 0.5 * tmp[y * row + i] + 0.25 * tmp[d * row + i];
        }
    });
    dst
}

/// The texel whose center is nearest below and left of `uv` (texel units), and the bilinear
/// weights of it and of its right, lower and lower right neighbours.
#[inline]
fn bilinear(uv: Vec2) -> (isize, isize, [f32; 4]) {
    let p = uv - Vec2::splat(0.5);
    let (x0, y0) = (fast_floor(p.x), fast_floor(p.y));
    let (fx, fy) = (p.x - x0, p.y - y0);
    (
        x0 as isize,
        y0 as isize,
        [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ],
    )
}

/// The layer coordinate per square root of depth of `layers` over `extent` of depth: layers
/// are quadratically spaced, thin at the front where the shadow changes fastest (depth
/// `extent · (q / layers)²` is layer coordinate q).
#[inline]
fn layer_scale(layers: usize, extent: f32) -> f32 {
    layers as f32 / extent.sqrt()
}

/// Layer coordinate of a depth `dz` behind a texel's start (0 in front of it).
#[inline]
fn layer_position(dz: f32, layer_scale: f32) -> f32 {
    dz.max(0.0).sqrt() * layer_scale
}

/// [`layer_position`] of depth `z` behind the four starts `zs` at once (one four-wide square
/// root; the same value per lane as the scalar function).
#[inline]
fn layer_positions(z: f32, zs: [f32; 4], layer_scale: f32) -> [f32; 4] {
    let dz = (Vec4::splat(z) - Vec4::from_array(zs)).max(Vec4::ZERO);
    (dz.sqrt() * layer_scale).to_array()
}

/// The layer a (non-negative) layer coordinate falls in, the last one for everything beyond.
#[inline]
fn layer_index(q: f32, layers: f32) -> u32 {
    q.min(layers - 1.0) as u32
}

/// Walks one segment in light space in steps of at most `step` texels, calling `f(uv, depth,
/// area)` with the projected hair area (texel²) of each piece.
#[inline]
fn walk_segment(
    hair: &Hair,
    s: usize,
    view: &LightView,
    projected: &[(Vec2, f32)],
    step: f32,
    mut f: impl FnMut(Vec2, f32, f32),
) {
    let (p0, p1, r0, r1) = hair.segment_world(s);
    let ends = if projected.is_empty() {
        (view.project(p0), view.project(p1))
    } else {
        // The same projection, made once per point for both passes and both segments
        // that share the point.
        let i = hair.prep.seg_point[s] as usize;
        let ((a, za), (b, zb)) = (projected[i], projected[i + 1]);
        (Some((a, za, view.scale)), Some((b, zb, view.scale)))
    };
    let (Some(a), Some(b)) = ends else {
        return;
    };
    if view.clip {
        let res = 2.0 * view.half_res;
        let outside = |uv: Vec2| uv.x < -1.0 || uv.y < -1.0 || uv.x > res + 1.0 || uv.y > res + 1.0;
        if outside(a.0) || outside(b.0) {
            return;
        }
    }
    let len = (b.0 - a.0).length();
    let steps = ((len / step).ceil() as usize).clamp(1, 4096);
    let piece = len / steps as f32;
    if !view.perspective {
        // An orthographic projection is affine: the pieces interpolate the projected ends.
        let area_per_radius = 2.0 * view.scale * piece;
        let (duv, dz, dr) = (b.0 - a.0, b.1 - a.1, r1 - r0);
        for j in 0..steps {
            let t = (j as f32 + 0.5) / steps as f32;
            f(a.0 + duv * t, a.1 + dz * t, (r0 + dr * t) * area_per_radius);
        }
        return;
    }
    for j in 0..steps {
        let t = (j as f32 + 0.5) / steps as f32;
        let p = p0.lerp(p1, t);
        let r = r0 + (r1 - r0) * t;
        if let Some((uv, z, k)) = view.project(p) {
            f(uv, z, 2.0 * r * k * piece);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_folds_every_map() {
        let maps = vec![vec![1u32, 5, 9], vec![4, 2, 8], vec![7, 3, 1]];
        assert_eq!(merge(maps.clone(), u32::wrapping_add), vec![12, 10, 18]);
        assert_eq!(merge(maps, |a, b| a.min(b)), vec![1, 2, 1]);
        assert!(merge(Vec::<Vec<u32>>::new(), u32::wrapping_add).is_empty());
    }
}
