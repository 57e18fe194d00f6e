//! Rasterization: strands projected as camera-facing ribbons, binned, drawn with analytic
//! coverage into a per-pixel A-buffer (K nearest fragments plus a merged remainder), and the
//! fragments composited front to back into the shading points of a tile (with their lights'
//! shadow queries, everything that does not depend on the material).

use crate::tile::{
    has_bounce, lights_per_point, LightAt, PixelBase, Prepared, Quality, RelightPoint, ShadePoint,
    TilePoints, NO_HEAD,
};
use std::sync::atomic::{AtomicBool, Ordering};
use tress_shading::num::fast_floor;

use glam::{Vec2, Vec3};
use tress_shading::Rgb;

use crate::ext::{Ellipsoid, ShadingContext};
use crate::geom::{head_visibility, ray_ellipsoid};
use crate::headmap::{head_lights, HeadTap};
use crate::scene::{Incident, LightKind, Scene};

/// Segment id marking the head occluder's fragment.
pub(crate) const HEAD: u32 = u32::MAX;
/// Fragments below this coverage are dropped.
pub(crate) const MIN_COVERAGE: f32 = 1.0 / 4096.0;
/// Fragments weighing less than this in the pixel are not shaded (they still occlude).
pub(crate) const MIN_WEIGHT: f32 = 1.0 / 512.0;

/// One segment in screen space.
#[derive(Clone, Copy, Default)]
pub(crate) struct ScreenSeg {
    pub(crate) a: Vec2,
    pub(crate) b: Vec2,
    pub(crate) za: f32,
    pub(crate) zb: f32,
    /// Half widths in pixels at a and b.
    pub(crate) wa: f32,
    pub(crate) wb: f32,
}

/// One fragment: a segment's (or the head's) coverage of one pixel.
#[derive(Clone, Copy)]
pub(crate) struct Frag {
    pub(crate) depth: f32,
    pub(crate) cov: f32,
    pub(crate) seg: u32,
    pub(crate) u: f32,
    /// Centroid of the covered part of the fiber, as h ∈ [−1, 1].
    pub(crate) h: f32,
    /// Half length of the covered part, in h units.
    pub(crate) h_half: f32,
}

pub(crate) const EMPTY: Frag = Frag {
    depth: f32::INFINITY,
    cov: 0.0,
    seg: HEAD - 1,
    u: 0.0,
    h: 0.0,
    h_half: 0.0,
};

pub(crate) struct View {
    pub(crate) eye: Vec3,
    pub(crate) right: Vec3,
    pub(crate) up: Vec3,
    pub(crate) fwd: Vec3,
    pub(crate) f: f32,
    pub(crate) cx: f32,
    pub(crate) cy: f32,
}

impl View {
    pub(crate) fn new(scene: &Scene, w: u32, h: u32) -> View {
        let c = &scene.camera;
        let fwd = (c.target - c.eye).normalize();
        let right = fwd.cross(c.up).normalize();
        let up = right.cross(fwd);
        let f = 0.5 * h as f32 / (0.5 * c.fov_y_deg.to_radians()).tan();
        View {
            eye: c.eye,
            right,
            up,
            fwd,
            f,
            cx: 0.5 * w as f32,
            cy: 0.5 * h as f32,
        }
    }
    /// Pixel position and camera depth.
    #[inline]
    pub(crate) fn project(&self, p: Vec3) -> (Vec2, f32) {
        let c = p - self.eye;
        let z = c.dot(self.fwd);
        let k = self.f / z;
        (
            Vec2::new(
                self.cx + c.dot(self.right) * k,
                self.cy - c.dot(self.up) * k,
            ),
            z,
        )
    }
    /// Unnormalized ray direction through pixel position q.
    #[inline]
    pub(crate) fn ray(&self, q: Vec2) -> Vec3 {
        self.fwd + self.right * ((q.x - self.cx) / self.f) - self.up * ((q.y - self.cy) / self.f)
    }
}

/// The deterministic sub-pixel sample positions (offsets in [0,1)², an R2 sequence; one
/// sample sits at the pixel center).
pub(crate) fn sample_pattern(n: u32) -> Vec<Vec2> {
    let n = n.max(1);
    if n == 1 {
        return vec![Vec2::splat(0.5)];
    }
    let (a1, a2) = (0.754_877_7_f64, 0.569_840_3_f64);
    (0..n)
        .map(|i| {
            let i = i as f64;
            Vec2::new(
                ((0.5 + a1 * i).fract()) as f32,
                ((0.5 + a2 * i).fract()) as f32,
            )
        })
        .collect()
}

/// One chunk's binned segments, sorted by tile (a copy of each screen segment, so a tile
/// reads its segments sequentially: an index into the projected list would cost a cache
/// miss per segment).
pub(crate) struct ChunkBins {
    /// Where each tile's entries start, plus the end.
    pub(crate) starts: Vec<u32>,
    pub(crate) entries: Vec<(u32, ScreenSeg)>,
}

impl ChunkBins {
    /// A counting sort of `(tile, segment)` pairs by tile, keeping the segment order.
    pub(crate) fn sort(
        pairs: &[(u32, u32)],
        segs: &[Option<ScreenSeg>],
        ntiles: usize,
    ) -> ChunkBins {
        let mut starts = vec![0u32; ntiles + 1];
        for &(t, _) in pairs {
            starts[t as usize + 1] += 1;
        }
        for i in 0..ntiles {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut entries = vec![(0u32, ScreenSeg::default()); pairs.len()];
        for &(t, s) in pairs {
            if let Some(g) = segs[s as usize] {
                entries[fill[t as usize] as usize] = (s, g);
                fill[t as usize] += 1;
            }
        }
        ChunkBins { starts, entries }
    }

    /// The entries of tile `t`.
    #[inline]
    pub(crate) fn of(&self, t: usize) -> &[(u32, ScreenSeg)] {
        &self.entries[self.starts[t] as usize..self.starts[t + 1] as usize]
    }
}

/// The head as seen through one pixel.
#[derive(Clone, Copy)]
pub(crate) struct HeadHit {
    pub(crate) pos: Vec3,
    /// Depth beyond which everything is hidden (∞ unless the head covers the whole pixel).
    pub(crate) cull: f32,
    /// Its fragment (mean depth, coverage), kept apart from the pixel's K hair fragments:
    /// behind dense hair the head would be the farthest and merged into the remainder,
    /// which is shaded as its nearest hair, so the head never showed through.
    pub(crate) frag: Frag,
}

#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(crate) fn render_tile(
    p: &Prepared,
    view: &View,
    bins: &[ChunkBins],
    tile: usize,
    (x0, y0, tw, th): (usize, usize, usize, usize),
    pattern: &[Vec2],
    q: &Quality,
    cancel: &AtomicBool,
) -> Option<TilePoints> {
    let k = q.k;
    let npx = tw * th;
    let mut frags = vec![EMPTY; npx * k];
    let mut count = vec![0u8; npx];
    let mut rem_trans = vec![1.0f32; npx];
    let mut rem_rep = vec![EMPTY; npx];
    let inv_s = 1.0 / pattern.len() as f32;

    // The head first: its full-coverage depth culls the hair behind it.
    let mut heads: Vec<Option<HeadHit>> = vec![None; npx];
    if let Some(e) = &p.scene.head {
        for py in 0..th {
            for px in 0..tw {
                let i = py * tw + px;
                let base = Vec2::new((x0 + px) as f32, (y0 + py) as f32);
                let mut hits = 0u32;
                let mut pos = Vec3::ZERO;
                let mut depth = 0.0;
                let mut far = 0.0f32;
                for off in pattern {
                    let d = view.ray(base + *off);
                    if let Some(t) = ray_ellipsoid(e, view.eye, d) {
                        hits += 1;
                        pos += view.eye + d * t;
                        depth += t; // d·fwd = 1, so t is the camera depth
                        far = far.max(t);
                    }
                }
                if hits > 0 {
                    let cov = hits as f32 * inv_s;
                    let hh = hits as f32;
                    heads[i] = Some(HeadHit {
                        pos: pos / hh,
                        cull: if hits as usize == pattern.len() {
                            far
                        } else {
                            f32::INFINITY
                        },
                        frag: Frag {
                            depth: depth / hh,
                            cov,
                            seg: HEAD,
                            u: 0.0,
                            h: 0.0,
                            h_half: 0.0,
                        },
                    });
                }
            }
        }
    }

    let (fx0, fy0) = (x0 as f32, y0 as f32);
    // Per sample, u and the signed axis distance at the left edge of the current row.
    let mut row0: Vec<(f32, f32)> = Vec::with_capacity(pattern.len());
    for &(s, ref g) in bins.iter().flat_map(|b| b.of(tile)) {
        let d = g.b - g.a;
        let l2 = d.length_squared();
        if l2 < 1e-12 {
            continue;
        }
        let inv_l2 = 1.0 / l2;
        let inv_l = inv_l2.sqrt();
        let reach = g.wa.max(g.wb) + 0.5;
        // Per pixel step along a row: u grows by d.x / l², the signed distance to the axis
        // by −d.y / l; a sample covers the ribbon only where |distance| < `band`.
        let (du_dx, dsd_dx) = (d.x * inv_l2, -d.y * inv_l);
        let (du, dsd) = (Slope::new(du_dx), Slope::new(dsd_dx));
        let band = reach + 1e-3;
        // Pixel p covers [p, p + 1): only pixels within `reach` of the segment's box count.
        let lo = g.a.min(g.b) - Vec2::splat(reach);
        let hi = g.a.max(g.b) + Vec2::splat(reach);
        let ry0 = (fast_floor(lo.y - fy0).max(0.0)) as usize;
        let ry1 = (fast_floor(hi.y - fy0).min(th as f32 - 1.0)).max(-1.0) as isize;
        for py in ry0 as isize..=ry1 {
            let py = py as usize;
            let yc = fy0 + py as f32;
            // Along a row a sample's u and its signed distance to the axis are linear in the
            // pixel index: u = u0 + x du, sd = sd0 + x dsd, the same expressions the coverage
            // below evaluates. Each bound is then an interval of x, and the pixels of the row
            // that can be covered are the integers in the union over the samples. The slack
            // in u (relative to the magnitudes, which set the rounding) and in the distance
            // keeps every pixel the exact test would accept.
            row0.clear();
            let (mut x_lo, mut x_hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for off in pattern {
                let v0 = Vec2::new(fx0 + off.x - g.a.x, yc + off.y - g.a.y);
                let u0 = v0.dot(d) * inv_l2;
                let sd0 = (d.x * v0.y - d.y * v0.x) * inv_l;
                row0.push((u0, sd0));
                let su = 1e-4 * (1.0 + u0.abs() + tw as f32 * du_dx.abs());
                let (ua, ub) = du.span(u0, -su, 1.0 + su);
                let (sa, sb) = dsd.span(sd0, -band, band);
                let (a, b) = (ua.max(sa), ub.min(sb));
                if a <= b {
                    x_lo = x_lo.min(a);
                    x_hi = x_hi.max(b);
                }
            }
            if x_lo > x_hi {
                continue;
            }
            // ceil(x_lo) and floor(x_hi), a thousandth of a pixel wider.
            let rx0 = (-fast_floor(-(x_lo.max(-1.0) - 1e-3))).max(0.0);
            let rx1 = fast_floor(x_hi.min(tw as f32) + 1e-3).min(tw as f32 - 1.0);
            if rx1 < rx0 {
                continue;
            }
            for px in rx0 as usize..=rx1 as usize {
                let x = px as f32;
                let mut cov = 0.0f32;
                let mut u_acc = 0.0f32;
                let mut h_acc = 0.0f32;
                let mut spread = 0.0f32;
                for &(u0, sd0) in &row0 {
                    let u = u0 + x * du_dx;
                    if !(0.0..1.0).contains(&u) {
                        continue;
                    }
                    let sd = sd0 + x * dsd_dx;
                    let hw = g.wa + (g.wb - g.wa) * u;
                    // A one pixel wide box filter across the ribbon, analytically.
                    let lo = (sd - 0.5).max(-hw);
                    let hi = (sd + 0.5).min(hw);
                    let c = hi - lo;
                    if c > 0.0 {
                        let inv_hw = 1.0 / hw.max(1e-6);
                        cov += c;
                        u_acc += c * u;
                        h_acc += c * (0.5 * (lo + hi) * inv_hw);
                        spread += c * (0.5 * c * inv_hw);
                    }
                }
                let cov_px = (cov * inv_s).min(1.0);
                if cov_px < MIN_COVERAGE {
                    continue;
                }
                let i = py * tw + px;
                let u = u_acc / cov;
                let depth = g.za + (g.zb - g.za) * u;
                if let Some(hh) = &heads[i] {
                    if depth > hh.cull {
                        continue;
                    }
                }
                // h: the centroid and extent of the covered part of the fiber; a thin hair is
                // covered whole, and the physical model then averages over h (see `shade`).
                let centroid = (h_acc / cov).clamp(-1.0, 1.0);
                let h_half = (spread / cov).clamp(0.0, 1.0);
                insert(
                    &mut frags[i * k..(i + 1) * k],
                    &mut count[i],
                    &mut rem_trans[i],
                    &mut rem_rep[i],
                    Frag {
                        depth,
                        cov: cov_px,
                        seg: s,
                        u,
                        h: centroid,
                        h_half,
                    },
                );
            }
        }
    }

    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    gather_tile(
        p, view, &frags, &count, &rem_trans, &rem_rep, &heads, k, cancel,
    )
}

/// A rate of change per pixel along a row, with its reciprocal (or none when flat).
#[derive(Clone, Copy)]
pub(crate) struct Slope {
    pub(crate) inv: Option<f32>,
}

impl Slope {
    #[inline]
    pub(crate) fn new(slope: f32) -> Slope {
        Slope {
            inv: (slope.abs() >= 1e-9).then(|| 1.0 / slope),
        }
    }

    /// The x (pixels from the tile's left edge, as a real number) where `c0 + x·slope` lies
    /// in `[lo, hi]`: an empty interval (start > end) when nowhere, all of ℝ when flat inside.
    #[inline]
    pub(crate) fn span(self, c0: f32, lo: f32, hi: f32) -> (f32, f32) {
        match self.inv {
            Some(inv) => {
                let (t0, t1) = ((lo - c0) * inv, (hi - c0) * inv);
                (t0.min(t1), t0.max(t1))
            }
            None if c0 >= lo && c0 <= hi => (f32::NEG_INFINITY, f32::INFINITY),
            None => (f32::INFINITY, f32::NEG_INFINITY),
        }
    }
}

/// Composites a rasterized tile front to back into its shading inputs: the head and each
/// visible hair fragment are located, lit and framed.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(crate) fn gather_tile(
    p: &Prepared,
    view: &View,
    frags: &[Frag],
    count: &[u8],
    rem_trans: &[f32],
    rem_rep: &[Frag],
    heads: &[Option<HeadHit>],
    k: usize,
    cancel: &AtomicBool,
) -> Option<TilePoints> {
    let npx = count.len();
    let nl = lights_per_point(p);
    let bounce = has_bounce(p);
    // At most every kept fragment and each pixel's remainder is shaded; reserving that
    // saves the copies of a growing vector.
    let most = count.iter().map(|&c| c as usize).sum::<usize>() + npx;
    let mut tp = TilePoints {
        base: vec![PixelBase::default(); npx],
        ends: vec![0; npx],
        points: Vec::with_capacity(most),
        lights: Vec::with_capacity(most * nl),
        head_lights: Vec::new(),
        bounce: Vec::new(),
        relight: Vec::with_capacity(most),
        head_points: Vec::new(),
    };
    for i in 0..npx {
        // A tile takes milliseconds: a stale preview should not wait for it.
        if i % 64 == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let n = count[i] as usize;
        let head = heads[i].map(|hh| hh.frag);
        if n > 0 || head.is_some() {
            let list = &frags[i * k..i * k + n];
            let mut out = PixelBase {
                depth: list
                    .first()
                    .map_or(f32::INFINITY, |f| f.depth)
                    .min(head.map_or(f32::INFINITY, |h| h.depth)),
                ..Default::default()
            };
            let mut trans = 1.0f32;
            let rem = (rem_rep[i].seg != HEAD - 1).then(|| {
                let mut f = rem_rep[i];
                f.cov = 1.0 - rem_trans[i];
                f
            });
            // Front to back: the kept hairs in front of the head, the head, the hairs behind
            // it (at a partly covered pixel) and the remainder, or with the head behind every
            // kept hair (the usual case), the kept hairs, the remainder, then the head.
            let split = head.map_or(n, |h| list.partition_point(|f| f.depth <= h.depth));
            let head_first = split < n;
            let ordered = list[..split]
                .iter()
                .chain(head.iter().filter(|_| head_first))
                .chain(&list[split..])
                .chain(rem.iter())
                .chain(head.iter().filter(|_| !head_first));
            for f in ordered {
                if trans < OPAQUE {
                    break;
                }
                let weight = trans * f.cov;
                if weight < MIN_WEIGHT {
                    // Too faint to see: skip the shading, keep its coverage.
                    trans *= 1.0 - f.cov;
                    continue;
                }
                if f.seg == HEAD {
                    let (Some(e), Some(hh)) = (&p.scene.head, &heads[i]) else {
                        continue;
                    };
                    out.head_at = tp.head_lights.len() as u32;
                    head_lights((p.scene, p.doms), e, hh.pos, weight, &mut tp.head_lights);
                    tp.head_points.push((hh.pos, weight));
                } else {
                    let (pos, tan, strand, t, uv) = p.hair.point_on(f.seg as usize, f.u);
                    let wo = (view.eye - pos).normalize_or(-view.fwd);
                    let frame = fiber_frame(tan, wo);
                    let wo_fiber = to_frame(&frame, wo);
                    let radius = p.hair.radius_on(f.seg as usize, f.u);
                    light_hair_point(
                        p,
                        pos,
                        (&frame, wo_fiber),
                        radius,
                        bounce,
                        &mut tp.lights,
                        &mut tp.bounce,
                    );
                    tp.relight.push(RelightPoint {
                        tangent: tan,
                        radius,
                    });
                    tp.points.push(ShadePoint {
                        ctx: ShadingContext {
                            strand,
                            t,
                            root_uv: uv,
                            position: pos,
                            color: p.hair.color_on(f.seg as usize, f.u),
                        },
                        wo_fiber,
                        h: f.h,
                        h_half: f.h_half,
                        weight,
                    });
                }
                trans *= 1.0 - f.cov;
            }
            out.alpha = (1.0 - trans).clamp(0.0, 1.0);
            tp.base[i] = out;
        }
        tp.ends[i] = tp.points.len() as u32;
    }
    debug_assert_eq!(tp.lights.len(), tp.points.len() * nl);
    Some(tp)
}

/// What reaches the hair point `pos` (in the fiber frame `frame`, seen along `wo_fiber` in
/// that frame, of radius `radius`) from a light whose shadow map is `dom` and whose light
/// there is `inc`.
#[inline]
fn light_at(
    p: &Prepared,
    inc: Incident,
    dom: &crate::dom::DeepOpacityMap,
    pos: Vec3,
    (frame, wo_fiber): (&[Vec3; 3], Vec3),
    radius: f32,
) -> LightAt {
    let vis = match &p.scene.head {
        Some(e) => head_visibility(e, pos, inc.wi, inc.dist),
        None => 1.0,
    };
    let wi_fiber = to_frame(frame, inc.wi);
    let n = if vis > 0.0 {
        dom.hair_count(pos + inc.wi * shared_corridor(radius, wi_fiber, wo_fiber))
    } else {
        0.0
    };
    LightAt {
        wi_fiber,
        irradiance: inc.irradiance * vis,
        n,
    }
}

/// Appends the lights at the hair point `pos` (in the fiber frame `frame`, seen along
/// `wo_fiber` in that frame, of radius `radius`) to `lights`, one per scene light and, with `bounce`, the head's
/// reflected light last (and where the head point below lies in the head map to `head_below`).
#[inline]
fn light_hair_point(
    p: &Prepared,
    pos: Vec3,
    (frame, wo_fiber): (&[Vec3; 3], Vec3),
    radius: f32,
    bounce: bool,
    lights: &mut Vec<LightAt>,
    head_below: &mut Vec<HeadTap>,
) {
    for (l, dom) in p.scene.lights.iter().zip(p.doms) {
        lights.push(light_at(
            p,
            l.incident(pos),
            dom,
            pos,
            (frame, wo_fiber),
            radius,
        ));
    }
    if let (true, Some(e)) = (bounce, &p.scene.head) {
        let (light, below) = bounce_light(p, e, pos, frame);
        lights.push(light);
        head_below.push(below);
    }
}

/// Points lit together by [`relight_tile`]: their light entries (28 bytes × lights each) fit
/// in the first-level caches.
const RELIGHT_BLOCK: usize = 128;

/// Lights a tile's kept shading inputs again with the lights and shadow maps of `p` (a light
/// change: the same strands, head and camera, so the same fragments, points and weights):
/// every light entry of its points and of its head pixels is made anew, exactly as
/// [`gather_tile`] makes them, so the tile shades bit for bit as a fresh one. Returns false
/// when cancelled, with the tile as it was.
pub(crate) fn relight_tile(
    p: &Prepared,
    view: &View,
    tp: &mut TilePoints,
    cancel: &AtomicBool,
) -> bool {
    let nl = lights_per_point(p);
    let bounce = has_bounce(p);
    let n = tp.points.len();
    // A directional light arrives alike at every point.
    let fixed: Vec<Option<Incident>> = p
        .scene
        .lights
        .iter()
        .map(|l| matches!(l.kind, LightKind::Directional { .. }).then(|| l.incident(Vec3::ZERO)))
        .collect();
    let mut lights = Vec::with_capacity(n * nl);
    let mut head_below = Vec::with_capacity(if bounce { n } else { 0 });
    let mut frames = Vec::with_capacity(RELIGHT_BLOCK);
    // Block by block of points (their light entries stay in cache), within a block light by
    // light (each map's texels stay in cache over the block's points); each entry exactly
    // what `gather_tile` computes for it.
    for start in (0..n).step_by(RELIGHT_BLOCK) {
        if cancel.load(Ordering::Relaxed) {
            return false;
        }
        let block = start..(start + RELIGHT_BLOCK).min(n);
        frames.clear();
        frames.extend(
            tp.points[block.clone()]
                .iter()
                .zip(&tp.relight[block.clone()])
                .map(|(pt, rp)| {
                    let wo = (view.eye - pt.ctx.position).normalize_or(-view.fwd);
                    fiber_frame(rp.tangent, wo)
                }),
        );
        let base = lights.len();
        lights.resize(base + block.len() * nl, LightAt::DARK);
        let out = &mut lights[base..];
        for (k, ((l, dom), fixed)) in p.scene.lights.iter().zip(p.doms).zip(&fixed).enumerate() {
            for (j, ((pt, rp), frame)) in tp.points[block.clone()]
                .iter()
                .zip(&tp.relight[block.clone()])
                .zip(&frames)
                .enumerate()
            {
                let pos = pt.ctx.position;
                let inc = fixed.unwrap_or_else(|| l.incident(pos));
                out[j * nl + k] = light_at(p, inc, dom, pos, (frame, pt.wo_fiber), rp.radius);
            }
        }
        if let (true, Some(e)) = (bounce, &p.scene.head) {
            for (j, (pt, frame)) in tp.points[block.clone()].iter().zip(&frames).enumerate() {
                let (light, below) = bounce_light(p, e, pt.ctx.position, frame);
                out[j * nl + nl - 1] = light;
                head_below.push(below);
            }
        }
    }
    let mut head_at = Vec::with_capacity(tp.head_points.len());
    let mut head = Vec::with_capacity(tp.head_points.len() * p.scene.lights.len());
    if let Some(e) = &p.scene.head {
        for &(pos, weight) in &tp.head_points {
            head_at.push(head.len() as u32);
            head_lights((p.scene, p.doms), e, pos, weight, &mut head);
        }
    }
    let mut next = head_at.into_iter();
    for b in tp.base.iter_mut().filter(|b| b.head_at != NO_HEAD) {
        // A head pixel is kept only with the head, so there is one entry for each.
        b.head_at = next.next().unwrap_or(NO_HEAD);
    }
    tp.lights = lights;
    tp.head_lights = head;
    tp.bounce = head_below;
    true
}

/// The light the head reflects onto the hair point at `pos`: one more light, from the head's
/// center, and where the head point below it (where the line from the center meets the head)
/// lies in the view's head map, whose radiance for the material is read when the tile is
/// shaded.
///
/// The head is a diffuse surface of albedo ρ (`head.color`). Its radiance at the point below,
/// `L = ρ/π Σ_l E_l cos θ_l T_l` (each light shadowed by the hair over it, as the head's own
/// pixels are), seen from `pos` fills about the solid angle of a sphere through that point:
/// the irradiance it gives is `π L (r_head / r)²`, with r the distance from the center (the
/// head's radius along that line over the point's). That light reaches the point through the
/// hairs between, counted along the line from the center by the radial maps.
fn bounce_light(p: &Prepared, e: &Ellipsoid, pos: Vec3, frame: &[Vec3; 3]) -> (LightAt, HeadTap) {
    let d = pos - e.center;
    let q = (d / e.radii).length();
    if q.is_nan() || q <= 1.0 || q.is_infinite() {
        // Inside the head (or at its center): no line out to the point.
        return (LightAt::DARK, HeadTap::default());
    }
    // `has_bounce`: a head map comes with the radial maps.
    let below = p.head_map.map_or(HeadTap::default(), |m| m.tap(d));
    let n = crate::dom::radial_hair_count(p.radial, e.center, pos);
    let light = LightAt {
        wi_fiber: to_frame(frame, -d / d.length()),
        irradiance: Rgb::splat(std::f32::consts::PI / (q * q)),
        n,
    };
    (light, below)
}

/// Inserts a fragment into a pixel's depth-sorted list of K, merging the overflow (always the
/// farthest) into the remainder: its transmittance product and its nearest fragment, which
/// stands for it in shading (the front of the remainder is what shows through; a "most
/// covering" choice lets one lit hair far behind light the whole remainder: sparkle).
#[inline]
pub(crate) fn insert(
    slots: &mut [Frag],
    count: &mut u8,
    rem_trans: &mut f32,
    rem_rep: &mut Frag,
    f: Frag,
) {
    let k = slots.len();
    let n = *count as usize;
    let merge = |g: Frag, rem_trans: &mut f32, rem_rep: &mut Frag| {
        *rem_trans *= 1.0 - g.cov;
        if rem_rep.seg == HEAD - 1 || g.depth < rem_rep.depth {
            *rem_rep = g;
        }
    };
    if n == k {
        let last = slots[k - 1];
        if f.depth >= last.depth {
            merge(f, rem_trans, rem_rep);
            return;
        }
        merge(last, rem_trans, rem_rep);
    }
    let n_keep = n.min(k - 1);
    let mut j = n_keep;
    while j > 0 && slots[j - 1].depth > f.depth {
        slots[j] = slots[j - 1];
        j -= 1;
    }
    slots[j] = f;
    *count = (n_keep + 1) as u8;
}

/// Compositing stops once the remaining transmittance falls below this.
pub(crate) const OPAQUE: f32 = 1e-4;

/// How far toward the light (scene units) the hairs in front of a visible point start: the
/// camera ray that reached the point crossed no hair, and the ray to the light runs within a
/// hair's width of it for a while, so no hair stands there either. A deep opacity map knows
/// nothing of the camera and counts hairs in that corridor, which shadowed the front of dense
/// hair (shadow hiding, the opposition effect). `wi`, `wo` are in the fiber frame (x along
/// the hair). The neighbours that could stand in the corridor run along the shading hair (the
/// layered model's own assumption), so the rays part across them at the angle α between
/// their projections on the fiber's normal plane: the corridor there is `2r / sin α`, which the
/// ray to the light covers over `2r / (sin α · |wi⊥|)` of its length. Capped at 100 radii,
/// where light and view nearly coincide.
#[inline]
pub(crate) fn shared_corridor(radius: f32, wi: Vec3, wo: Vec3) -> f32 {
    let (a, b) = (Vec2::new(wi.y, wi.z), Vec2::new(wo.y, wo.z));
    let (la, lb) = (a.length(), b.length());
    let sin = a.perp_dot(b).abs() / (la * lb).max(1e-12);
    (2.0 * radius / (sin.max(0.02) * la.max(0.02))).min(100.0 * radius)
}

/// The fiber frame of a hair point seen from `wo`: x along the tangent, z the view
/// direction's part normal to it, y completing the right-handed frame.
#[inline]
pub(crate) fn fiber_frame(tangent: Vec3, wo: Vec3) -> [Vec3; 3] {
    let x = tangent;
    let z = (wo - x * wo.dot(x))
        .try_normalize()
        .unwrap_or_else(|| x.any_orthonormal_vector());
    let y = z.cross(x);
    [x, y, z]
}

/// `v` (world) in the frame `f`.
#[inline]
pub(crate) fn to_frame(f: &[Vec3; 3], v: Vec3) -> Vec3 {
    Vec3::new(v.dot(f[0]), v.dot(f[1]), v.dot(f[2]))
}
