//! The tile renderer: strands projected as camera-facing ribbons, binned to tiles, rasterized
//! with analytic coverage into a per-pixel A-buffer (K nearest fragments plus a merged
//! remainder), then shaded front to back.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use tress_shading::Rgb;

use crate::dom::DeepOpacityMap;
use crate::ext::{
    CompiledMaterial, Ellipsoid, MaterialScratch, ShadeSample, Shader, ShadingContext, StrandSet,
    SurfaceShadow, TableCache,
};
use crate::geom::{
    ellipsoid_normal, ffloor, head_visibility, ray_ellipsoid, strand_drawn, Hair, HairPrep,
};
use crate::scene::{sane_bounds, Scene};
use crate::{Aovs, RenderError, RenderSettings};

/// Segment id marking the head occluder's fragment.
const HEAD: u32 = u32::MAX;
/// Fragments below this coverage are dropped.
const MIN_COVERAGE: f32 = 1.0 / 4096.0;
/// Fragments weighing less than this in the pixel are not shaded (they still occlude).
const MIN_WEIGHT: f32 = 1.0 / 512.0;
/// Compositing stops once the remaining transmittance falls below this.
const OPAQUE: f32 = 1e-4;

/// Internal knobs beyond [`RenderSettings`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quality {
    /// Fragments kept per pixel before the remainder.
    pub k: usize,
    /// Deep opacity map resolution (texels per side) and layers.
    pub dom_res: usize,
    pub dom_layers: usize,
}

impl Quality {
    pub fn for_settings(s: &RenderSettings) -> Quality {
        let side = s.width.max(s.height) as usize;
        Quality {
            k: if s.samples <= 1 { 8 } else { 16 },
            dom_res: (side / 2).clamp(96, 512),
            dom_layers: if side <= 320 { 16 } else { 32 },
        }
    }
}

/// Shading of one fragment's lights, the bridge to the material.
pub(crate) struct Shading<'a> {
    material: &'a CompiledMaterial,
    constant: Option<Shader>,
    cache: &'a TableCache,
    /// How the hair shadows the head: the material's (at the default shading context, for a
    /// varying one).
    head_shadow: SurfaceShadow,
}

/// Per light, what reaches a shading point, with the light's direction in the fiber frame.
#[derive(Clone, Copy)]
struct LightAt {
    /// Toward the light, in the fiber frame (x along the tangent).
    wi_fiber: Vec3,
    irradiance: Rgb,
    /// Hairs in front of the point toward the light.
    n: f32,
}

/// How far toward the light (scene units) the hairs in front of a visible point start: the
/// camera ray that reached the point crossed no hair, and the ray to the light runs within a
/// hair's width of it for `2r / sin α` (α the angle between them), so no hair stands there
/// either. A deep opacity map knows nothing of the camera and counts hairs in that corridor,
/// which shadowed the front of dense hair (shadow hiding, the opposition effect: 0.65 of the
/// path tracer's direct light on a slab 40 hairs deep, 0.89 with the corridor). Capped at 100
/// radii, where light and view nearly coincide.
#[inline]
fn shared_corridor(radius: f32, wi: Vec3, wo: Vec3) -> f32 {
    let sin = wi.cross(wo).length();
    (2.0 * radius / sin.max(0.02)).min(100.0 * radius)
}

/// The fiber frame of a hair point seen from `wo`: x along the tangent, z the view
/// direction's part normal to it, y completing the right-handed frame.
#[inline]
fn fiber_frame(tangent: Vec3, wo: Vec3) -> [Vec3; 3] {
    let x = tangent;
    let z = (wo - x * wo.dot(x))
        .try_normalize()
        .unwrap_or_else(|| x.any_orthonormal_vector());
    let y = z.cross(x);
    [x, y, z]
}

/// `v` (world) in the frame `f`.
#[inline]
fn to_frame(f: &[Vec3; 3], v: Vec3) -> Vec3 {
    Vec3::new(v.dot(f[0]), v.dot(f[1]), v.dot(f[2]))
}

impl<'a> Shading<'a> {
    /// Prepares `material` for shading (a constant one once for every point).
    pub fn new(material: &'a CompiledMaterial, cache: &'a TableCache) -> Shading<'a> {
        let mut ph = crate::timing::Phases::start();
        let constant = if material.is_constant() {
            material
                .constant_material()
                .map(|m| Shader::for_many_points(m, cache))
        } else {
            None
        };
        let head_shadow = match &constant {
            Some(s) => s.surface_shadow(),
            None => Shader::new(&material.material_at(&ShadingContext::default()), cache)
                .surface_shadow(),
        };
        ph.mark("shader prep");
        Shading {
            material,
            constant,
            cache,
            head_shadow,
        }
    }

    /// A material evaluation state for one tile's points (see [`Shading::shade`]).
    fn scratch(&self) -> MaterialScratch {
        self.material.scratch()
    }

    /// Radiance toward `wo_fiber` (the view direction in the fiber frame) of the hair point,
    /// summed over the lights, per lobe. `scratch` comes from [`Shading::scratch`]: a varying
    /// material is evaluated in it.
    fn shade(
        &self,
        scratch: &mut MaterialScratch,
        ctx: &ShadingContext,
        wo_fiber: Vec3,
        h: f32,
        h_half: f32,
        lights: &[LightAt],
    ) -> ShadeSample {
        let owned;
        let shader = match &self.constant {
            Some(s) => s,
            None => {
                owned = Shader::new(self.material.material_in(scratch, ctx), self.cache);
                &owned
            }
        };
        let mut out = ShadeSample::default();
        for l in lights {
            if l.irradiance.max_element() <= 0.0 {
                continue;
            }
            // The physical model is averaged over the covered part of the fiber
            // (deterministic: a random h per fragment made it sparkle).
            let s = shader.eval_covered(wo_fiber, l.wi_fiber, ctx.strand, (h, h_half), l.n);
            let e = l.irradiance;
            out.r += s.r * e;
            out.tt += s.tt * e;
            out.trt += s.trt * e;
            out.glint += s.glint * e;
            out.back += s.back * e;
            out.forward += s.forward * e;
        }
        out
    }
}

/// One segment in screen space.
#[derive(Clone, Copy, Default)]
struct ScreenSeg {
    a: Vec2,
    b: Vec2,
    za: f32,
    zb: f32,
    /// Half widths in pixels at a and b.
    wa: f32,
    wb: f32,
}

/// One fragment: a segment's (or the head's) coverage of one pixel.
#[derive(Clone, Copy)]
struct Frag {
    depth: f32,
    cov: f32,
    seg: u32,
    u: f32,
    /// Centroid of the covered part of the fiber, as h ∈ [−1, 1].
    h: f32,
    /// Half length of the covered part, in h units.
    h_half: f32,
}

const EMPTY: Frag = Frag {
    depth: f32::INFINITY,
    cov: 0.0,
    seg: HEAD - 1,
    u: 0.0,
    h: 0.0,
    h_half: 0.0,
};

/// What depends only on the strands, the lights and the shadow map quality, not on the
/// material or the camera: the prepared hair and one deep opacity map per light.
pub(crate) struct Shadows {
    pub hair: HairPrep,
    pub doms: Vec<DeepOpacityMap>,
}

impl Shadows {
    /// Prepares the hair and builds the light-space maps (the expensive
    /// resolution-independent part).
    pub fn build(
        scene: &Scene,
        set: &StrandSet,
        q: &Quality,
        cancel: &AtomicBool,
    ) -> Result<Shadows, RenderError> {
        let mut ph = crate::timing::Phases::start();
        let prep = HairPrep::new(set);
        ph.mark("hair prep");
        let doms = build_doms(scene, &Hair { set, prep: &prep }, q, 1, cancel)?;
        Ok(Shadows { hair: prep, doms })
    }
}

/// One deep opacity map per light of `scene`, at `q`'s resolution and layers, of one strand in
/// `strand_stride` (picked like the coarse preview's strands) counted that many times.
pub(crate) fn build_doms(
    scene: &Scene,
    hair: &Hair,
    q: &Quality,
    strand_stride: u32,
    cancel: &AtomicBool,
) -> Result<Vec<DeepOpacityMap>, RenderError> {
    let mut ph = crate::timing::Phases::start();
    let set = hair.set;
    let (lo, hi) = if set.points.is_empty() {
        match &scene.head {
            Some(h) => (h.center - h.radii, h.center + h.radii),
            None => (Vec3::splat(-1.0), Vec3::splat(1.0)),
        }
    } else {
        sane_bounds(set.bounds())
    };
    let center = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).length()).max(1e-3);
    let mut doms = Vec::with_capacity(scene.lights.len());
    for l in &scene.lights {
        if cancel.load(Ordering::Relaxed) {
            return Err(RenderError::Cancelled);
        }
        doms.push(
            DeepOpacityMap::build(
                l,
                hair,
                center,
                radius,
                (q.dom_res, q.dom_layers),
                strand_stride,
                cancel,
            )
            .ok_or(RenderError::Cancelled)?,
        );
        ph.mark("shadow map");
    }
    Ok(doms)
}

/// Everything a view of the scene needs besides its resolution: hair, shadow maps, shading.
pub(crate) struct Prepared<'a> {
    pub hair: Hair<'a>,
    pub doms: &'a [DeepOpacityMap],
    pub shading: &'a Shading<'a>,
    pub scene: &'a Scene,
}

struct View {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    fwd: Vec3,
    f: f32,
    cx: f32,
    cy: f32,
}

impl View {
    fn new(scene: &Scene, w: u32, h: u32) -> View {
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
    fn project(&self, p: Vec3) -> (Vec2, f32) {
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
    fn ray(&self, q: Vec2) -> Vec3 {
        self.fwd + self.right * ((q.x - self.cx) / self.f) - self.up * ((q.y - self.cy) / self.f)
    }
}

/// The deterministic sub-pixel sample positions (offsets in [0,1)², an R2 sequence; one
/// sample sits at the pixel center).
fn sample_pattern(n: u32) -> Vec<Vec2> {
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

/// The shading inputs of a whole view ([`TilePoints`] per tile): what [`shade_view`] needs to
/// render the view again with another material.
pub(crate) struct ViewPoints {
    width: u32,
    height: u32,
    /// Per tile, in tile order (row-major).
    tiles: Vec<TilePoints>,
}

impl ViewPoints {
    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        self.tiles.iter().map(TilePoints::bytes).sum()
    }
}

/// Edge of a square tile, pixels: smaller tiles duplicate more segments across bins.
const TILE: usize = 32;

/// Renders the prepared scene at one resolution; with `keep`, also returns the view's
/// material-independent shading inputs, from which [`shade_view`] renders it again with
/// another material.
#[allow(clippy::too_many_arguments)]
pub(crate) fn render_view(
    p: &Prepared,
    width: u32,
    height: u32,
    samples: u32,
    q: &Quality,
    strand_stride: u32,
    progress: &(dyn Fn(f32) + Sync),
    progress_span: (f32, f32),
    cancel: &AtomicBool,
    keep: bool,
    rows: Option<(u32, u32)>,
) -> Result<(Aovs, Option<ViewPoints>), RenderError> {
    let (w, h) = (width as usize, height as usize);
    let view = View::new(p.scene, width, height);
    let near = 1e-3 * (p.scene.camera.target - p.scene.camera.eye).length();
    let hair = &p.hair;
    if cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let nseg = hair.segment_count();
    let mut ph = crate::timing::Phases::start();

    // A coarse preview draws one strand in `strand_stride` (picked by a hash, so no pattern
    // of the groom's order shows), that many times as wide: the covered fraction of a pixel,
    // and so its opacity, stays about the same for a fraction of the work (stochastic
    // simplification of aggregate detail, Cook et al. 2007).
    let stride = strand_stride.max(1);
    let widen = stride as f32;
    // Project every segment (order preserving, so binning below is deterministic).
    let segs: Vec<Option<ScreenSeg>> = (0..nseg)
        .into_par_iter()
        .with_min_len(4096)
        .map(|s| {
            if !strand_drawn(hair.prep.seg_strand[s], stride) {
                return None;
            }
            let (p0, p1, r0, r1) = hair.segment_world(s);
            let (a, za) = view.project(p0);
            let (b, zb) = view.project(p1);
            if za < near || zb < near {
                return None;
            }
            Some(ScreenSeg {
                a,
                b,
                za,
                zb,
                wa: r0 * widen * view.f / za,
                wb: r1 * widen * view.f / zb,
            })
        })
        .collect();

    ph.mark("project");
    if cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let tile = TILE;
    let tiles_x = w.div_ceil(tile);
    let tiles_y = h.div_ceil(tile);
    let ntiles = tiles_x * tiles_y;
    // Bin segments to tiles: each chunk of segments sorts its (tile, segment) pairs by tile
    // on its own, and a tile reads its segments chunk by chunk, so the order within a tile is
    // the segment order (deterministic) and no serial pass over all entries is needed.
    let chunk = 16384;
    let bins: Vec<ChunkBins> = (0..nseg.div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut pairs: Vec<(u32, u32)> = Vec::new();
            let end = ((c + 1) * chunk).min(nseg);
            for (s, g) in segs.iter().enumerate().take(end).skip(c * chunk) {
                let Some(g) = g else { continue };
                let reach = g.wa.max(g.wb) + 1.0;
                let lo = g.a.min(g.b) - Vec2::splat(reach);
                let hi = g.a.max(g.b) + Vec2::splat(reach);
                if hi.x < 0.0 || hi.y < 0.0 || lo.x >= w as f32 || lo.y >= h as f32 {
                    continue;
                }
                let tx0 = (lo.x.max(0.0) as usize) / tile;
                let ty0 = (lo.y.max(0.0) as usize) / tile;
                let tx1 = ((hi.x.min(w as f32 - 1.0)) as usize) / tile;
                let ty1 = ((hi.y.min(h as f32 - 1.0)) as usize) / tile;
                for ty in ty0..=ty1 {
                    for tx in tx0..=tx1 {
                        pairs.push(((ty * tiles_x + tx) as u32, s as u32));
                    }
                }
            }
            ChunkBins::sort(&pairs, &segs, ntiles)
        })
        .collect();
    ph.mark("bin");
    if cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    // Largest tiles first (their cost is about their entry count), so the last tile to
    // finish is a small one; the order does not change any tile's result.
    let tile_entries: Vec<usize> = (0..ntiles)
        .map(|t| bins.iter().map(|b| b.of(t).len()).sum())
        .collect();
    // A band of rows `rows` (y0..y1) renders only the tile rows it touches: tiles are
    // independent, so each is bit for bit the same tile of the whole image.
    let (ty_lo, ty_hi) = match rows {
        Some((y0, y1)) => (
            y0 as usize / tile,
            (y1 as usize).div_ceil(tile).min(tiles_y),
        ),
        None => (0, tiles_y),
    };
    let mut order: Vec<usize> = (ty_lo * tiles_x..ty_hi * tiles_x).collect();
    order.sort_by_key(|&t| std::cmp::Reverse(tile_entries[t]));
    let nrender = order.len().max(1);

    let pattern = sample_pattern(samples);
    let done = AtomicUsize::new(0);
    let rendered: Vec<Option<(TileOut, Option<TilePoints>)>> = order
        .par_iter()
        .with_max_len(1)
        .map(|&t| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let (tx, ty) = (t % tiles_x, t / tiles_x);
            let x0 = tx * tile;
            let y0 = ty * tile;
            let tw = tile.min(w - x0);
            let th = tile.min(h - y0);
            let points = render_tile(p, &view, &bins, t, (x0, y0, tw, th), &pattern, q, cancel)?;
            let out = shade_points(p, &points, cancel)?;
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(
                progress_span.0 + (progress_span.1 - progress_span.0) * d as f32 / nrender as f32,
            );
            Some((
                out,
                keep.then(|| {
                    let mut points = points;
                    points.shrink_to_fit();
                    points
                }),
            ))
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let rendered: Vec<(TileOut, Option<TilePoints>)> = rendered
        .into_iter()
        .collect::<Option<_>>()
        .ok_or(RenderError::Cancelled)?;
    ph.mark("tiles");
    // Back into tile order.
    let mut tiles: Vec<Option<(TileOut, Option<TilePoints>)>> = (0..ntiles).map(|_| None).collect();
    for (r, &t) in rendered.into_iter().zip(&order) {
        tiles[t] = Some(r);
    }
    let (outs, points): (Vec<TileOut>, Vec<Option<TilePoints>>) =
        tiles.into_iter().flatten().unzip();
    let aovs = match rows {
        Some((y0, y1)) => {
            let top = (ty_lo * tile) as u32;
            let bottom = ((ty_hi * tile) as u32).min(height);
            assemble_tiles(width, bottom - top, p.scene.background, &outs).rows(y0 - top, y1 - top)
        }
        None => assemble_tiles(width, height, p.scene.background, &outs),
    };
    ph.mark("assemble");
    let kept = keep.then(|| ViewPoints {
        width,
        height,
        tiles: points.into_iter().flatten().collect(),
    });
    if let Some(v) = &kept {
        ph.note(|| {
            let n: usize = v.tiles.iter().map(|t| t.points.len()).sum();
            format!(
                "kept {width}x{height}x{samples}: {n} points, {:.1} MB",
                v.bytes() as f64 / 1e6
            )
        });
    }
    Ok((aovs, kept))
}

/// Renders a view again from its kept shading inputs, with `p`'s material. `p` must hold the
/// scene, strands and shadows the view was rendered with: only the material may differ. The
/// image is bit for bit what [`render_view`] makes with that material.
pub(crate) fn shade_view(
    p: &Prepared,
    v: &ViewPoints,
    cancel: &AtomicBool,
) -> Result<Aovs, RenderError> {
    let mut ph = crate::timing::Phases::start();
    // Most points first, so the last tile to finish is a small one.
    let mut order: Vec<usize> = (0..v.tiles.len()).collect();
    order.sort_by_key(|&t| std::cmp::Reverse(v.tiles[t].points.len()));
    let shaded: Vec<Option<TileOut>> = order
        .par_iter()
        .with_max_len(1)
        .map(|&t| shade_points(p, &v.tiles[t], cancel))
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let mut outs: Vec<Option<TileOut>> = (0..v.tiles.len()).map(|_| None).collect();
    for (o, &t) in shaded.into_iter().zip(&order) {
        outs[t] = o;
    }
    let outs: Vec<TileOut> = outs
        .into_iter()
        .collect::<Option<_>>()
        .ok_or(RenderError::Cancelled)?;
    ph.mark("shade");
    let aovs = assemble_tiles(v.width, v.height, p.scene.background, &outs);
    ph.mark("assemble");
    Ok(aovs)
}

/// The AOV images of a view from its tiles' pixels (tiles in row-major tile order).
fn assemble_tiles(width: u32, height: u32, background: Rgb, outs: &[TileOut]) -> Aovs {
    let (w, tile) = (width as usize, TILE);
    let tiles_x = w.div_ceil(tile);
    Aovs::assemble(width, height, background, |x, y| {
        let t = (y / tile) * tiles_x + x / tile;
        let tw = tile.min(w - (t % tiles_x) * tile);
        &outs[t].pixels[(y % tile) * tw + x % tile]
    })
}

/// One chunk's binned segments, sorted by tile (a copy of each screen segment, so a tile
/// reads its segments sequentially: an index into the projected list would cost a cache
/// miss per segment).
struct ChunkBins {
    /// Where each tile's entries start, plus the end.
    starts: Vec<u32>,
    entries: Vec<(u32, ScreenSeg)>,
}

impl ChunkBins {
    /// A counting sort of `(tile, segment)` pairs by tile, keeping the segment order.
    fn sort(pairs: &[(u32, u32)], segs: &[Option<ScreenSeg>], ntiles: usize) -> ChunkBins {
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
    fn of(&self, t: usize) -> &[(u32, ScreenSeg)] {
        &self.entries[self.starts[t] as usize..self.starts[t + 1] as usize]
    }
}

/// One pixel's composited values.
#[derive(Clone, Copy, Default)]
pub(crate) struct PixelOut {
    pub lobes: ShadeSample,
    pub head: Rgb,
    pub alpha: f32,
    pub depth: f32,
}

struct TileOut {
    pixels: Vec<PixelOut>,
}

/// The head as seen through one pixel.
#[derive(Clone, Copy)]
struct HeadHit {
    pos: Vec3,
    /// Depth beyond which everything is hidden (∞ unless the head covers the whole pixel).
    cull: f32,
}

#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn render_tile(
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
                    });
                    insert(
                        &mut frags[i * k..(i + 1) * k],
                        &mut count[i],
                        &mut rem_trans[i],
                        &mut rem_rep[i],
                        Frag {
                            depth: depth / hh,
                            cov,
                            seg: HEAD,
                            u: 0.0,
                            h: 0.0,
                            h_half: 0.0,
                        },
                    );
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
        let ry0 = (ffloor(lo.y - fy0).max(0.0)) as usize;
        let ry1 = (ffloor(hi.y - fy0).min(th as f32 - 1.0)).max(-1.0) as isize;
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
            let rx0 = (-ffloor(-(x_lo.max(-1.0) - 1e-3))).max(0.0);
            let rx1 = ffloor(x_hi.min(tw as f32) + 1e-3).min(tw as f32 - 1.0);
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
struct Slope {
    inv: Option<f32>,
}

impl Slope {
    #[inline]
    fn new(slope: f32) -> Slope {
        Slope {
            inv: (slope.abs() >= 1e-9).then(|| 1.0 / slope),
        }
    }

    /// The x (pixels from the tile's left edge, as a real number) where `c0 + x·slope` lies
    /// in `[lo, hi]`: an empty interval (start > end) when nowhere, all of ℝ when flat inside.
    #[inline]
    fn span(self, c0: f32, lo: f32, hi: f32) -> (f32, f32) {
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

/// A hair fragment's shading inputs that do not depend on the material: the point, its
/// view direction in the fiber frame and its weight in the pixel. Kept, with the lights at
/// the point, they let a material edit re-shade a view without rasterizing it again (a deep
/// framebuffer, as in Pixar's Lpics and Lightspeed relighting).
#[derive(Clone, Copy)]
struct ShadePoint {
    ctx: ShadingContext,
    wo_fiber: Vec3,
    h: f32,
    h_half: f32,
    /// Transmittance in front times coverage: the fragment's share of the pixel.
    weight: f32,
}

/// What a pixel composites besides the hair lobes.
#[derive(Clone, Copy)]
struct PixelBase {
    /// Where the head's lights start in `TilePoints::head_lights` ([`NO_HEAD`]: no head seen).
    head_at: u32,
    alpha: f32,
    depth: f32,
}

impl Default for PixelBase {
    fn default() -> Self {
        PixelBase {
            head_at: NO_HEAD,
            alpha: 0.0,
            depth: 0.0,
        }
    }
}

/// `PixelBase::head_at` of a pixel that shows no head.
const NO_HEAD: u32 = u32::MAX;

/// One light on the head seen through a pixel: its unshadowed Lambertian radiance (times the
/// head's weight in the pixel) and the hairs in front; the material's hair shadows it when
/// the tile is shaded (its forward scattering depends on the material).
#[derive(Clone, Copy)]
struct HeadLight {
    radiance: Rgb,
    n: f32,
}

/// One tile's material-independent shading inputs: the composited head, alpha and depth per
/// pixel, and the pixels' hair fragments front to back with the lights at each.
pub(crate) struct TilePoints {
    /// Per pixel, everything but the hair lobes.
    base: Vec<PixelBase>,
    /// Per pixel, the end of its fragments in `points`.
    ends: Vec<u32>,
    points: Vec<ShadePoint>,
    /// `lights_per_point` entries per point.
    lights: Vec<LightAt>,
    /// One entry per light for each pixel that shows the head.
    head_lights: Vec<HeadLight>,
}

impl TilePoints {
    /// Gives back the room reserved beyond the points gathered (before keeping them).
    fn shrink_to_fit(&mut self) {
        self.points.shrink_to_fit();
        self.lights.shrink_to_fit();
        self.head_lights.shrink_to_fit();
    }

    fn bytes(&self) -> usize {
        self.base.len() * std::mem::size_of::<PixelBase>()
            + self.ends.len() * 4
            + self.points.len() * std::mem::size_of::<ShadePoint>()
            + self.lights.len() * std::mem::size_of::<LightAt>()
            + self.head_lights.len() * std::mem::size_of::<HeadLight>()
    }
}

/// Composites a rasterized tile front to back into its shading inputs: the head and each
/// visible hair fragment are located, lit and framed.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn gather_tile(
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
    let nl = p.scene.lights.len();
    // At most every kept fragment and each pixel's remainder is shaded; reserving that
    // saves the copies of a growing vector.
    let most = count.iter().map(|&c| c as usize).sum::<usize>() + npx;
    let mut tp = TilePoints {
        base: vec![PixelBase::default(); npx],
        ends: vec![0; npx],
        points: Vec::with_capacity(most),
        lights: Vec::with_capacity(most * nl),
        head_lights: Vec::new(),
    };
    for i in 0..npx {
        // A tile takes milliseconds: a stale preview should not wait for it.
        if i % 64 == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let n = count[i] as usize;
        if n > 0 {
            let list = &frags[i * k..i * k + n];
            let mut out = PixelBase {
                depth: list[0].depth,
                ..Default::default()
            };
            let mut trans = 1.0f32;
            let rem = (rem_rep[i].seg != HEAD - 1).then(|| {
                let mut f = rem_rep[i];
                f.cov = 1.0 - rem_trans[i];
                f
            });
            for f in list.iter().chain(rem.iter()) {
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
                    head_lights(p, e, hh.pos, weight, &mut tp.head_lights);
                } else {
                    let (pos, tan, strand, t, uv) = p.hair.point_on(f.seg as usize, f.u);
                    let wo = (view.eye - pos).normalize_or(-view.fwd);
                    let frame = fiber_frame(tan, wo);
                    let radius = p.hair.radius_on(f.seg as usize, f.u);
                    for (l, dom) in p.scene.lights.iter().zip(p.doms) {
                        let inc = l.incident(pos);
                        let vis = match &p.scene.head {
                            Some(e) => head_visibility(e, pos, inc.wi, inc.dist),
                            None => 1.0,
                        };
                        let n = if vis > 0.0 {
                            dom.hair_count(pos + inc.wi * shared_corridor(radius, inc.wi, wo))
                        } else {
                            0.0
                        };
                        tp.lights.push(LightAt {
                            wi_fiber: to_frame(&frame, inc.wi),
                            irradiance: inc.irradiance * vis,
                            n,
                        });
                    }
                    tp.points.push(ShadePoint {
                        ctx: ShadingContext {
                            strand,
                            t,
                            root_uv: uv,
                            position: pos,
                        },
                        wo_fiber: to_frame(&frame, wo),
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

/// Shades a tile's gathered points with the material and adds them up per pixel.
#[inline(never)]
fn shade_points(p: &Prepared, tp: &TilePoints, cancel: &AtomicBool) -> Option<TileOut> {
    let nl = p.scene.lights.len();
    let mut pixels: Vec<PixelOut> = tp
        .base
        .iter()
        .map(|b| PixelOut {
            lobes: ShadeSample::default(),
            head: if b.head_at == NO_HEAD {
                Rgb::ZERO
            } else {
                let at = b.head_at as usize;
                shade_head(&p.shading.head_shadow, &tp.head_lights[at..at + nl])
            },
            alpha: b.alpha,
            depth: b.depth,
        })
        .collect();
    let mut scratch = p.shading.scratch();
    let mut start = 0usize;
    for (i, (out, &end)) in pixels.iter_mut().zip(&tp.ends).enumerate() {
        if i % 64 == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let end = end as usize;
        for j in start..end {
            let pt = &tp.points[j];
            let s = p.shading.shade(
                &mut scratch,
                &pt.ctx,
                pt.wo_fiber,
                pt.h,
                pt.h_half,
                &tp.lights[j * nl..(j + 1) * nl],
            );
            let w = pt.weight;
            out.lobes.r += s.r * w;
            out.lobes.tt += s.tt * w;
            out.lobes.trt += s.trt * w;
            out.lobes.glint += s.glint * w;
            out.lobes.back += s.back * w;
            out.lobes.forward += s.forward * w;
        }
        start = end;
    }
    Some(TileOut { pixels })
}

/// Per light, the unshadowed Lambertian radiance of the head at `pos` times `weight` and the
/// hairs in front, appended to `out` (one entry per light).
fn head_lights(p: &Prepared, e: &Ellipsoid, pos: Vec3, weight: f32, out: &mut Vec<HeadLight>) {
    let n = ellipsoid_normal(e, pos);
    for (l, dom) in p.scene.lights.iter().zip(p.doms) {
        let inc = l.incident(pos + n * (1e-3 * e.radii.min_element()));
        let c = n.dot(inc.wi);
        out.push(if c <= 0.0 {
            HeadLight {
                radiance: Rgb::ZERO,
                n: 0.0,
            }
        } else {
            HeadLight {
                radiance: p.scene.head_color
                    * std::f32::consts::FRAC_1_PI
                    * inc.irradiance
                    * (c * weight),
                n: dom.hair_count(pos),
            }
        });
    }
}

/// The head's radiance in a pixel: its lights shadowed by the hair in front with the hair's
/// own visibility (the gaps between hairs, plus the light the hair scatters forward).
fn shade_head(shadow: &SurfaceShadow, lights: &[HeadLight]) -> Rgb {
    lights
        .iter()
        .filter(|l| l.radiance.max_element() > 0.0)
        .map(|l| l.radiance * shadow.transmittance(l.n))
        .sum()
}

/// Inserts a fragment into a pixel's depth-sorted list of K, merging the overflow (always the
/// farthest) into the remainder: its transmittance product and its nearest fragment, which
/// stands for it in shading (the front of the remainder is what shows through; a "most
/// covering" choice lets one lit hair far behind light the whole remainder: sparkle).
#[inline]
fn insert(slots: &mut [Frag], count: &mut u8, rem_trans: &mut f32, rem_rep: &mut Frag, f: Frag) {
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

/// Renders at full settings: the whole image, or with `rows` (y0..y1) only that band of it.
pub(crate) fn render_full(
    scene: &Scene,
    set: &StrandSet,
    material: &CompiledMaterial,
    settings: &RenderSettings,
    progress: &(dyn Fn(f32) + Sync),
    cancel: &AtomicBool,
    rows: Option<(u32, u32)>,
) -> Result<Aovs, RenderError> {
    let q = Quality::for_settings(settings);
    progress(0.0);
    let shadows = Shadows::build(scene, set, &q, cancel)?;
    let shading = Shading::new(material, crate::table_cache());
    let p = Prepared {
        hair: Hair {
            set,
            prep: &shadows.hair,
        },
        doms: &shadows.doms,
        shading: &shading,
        scene,
    };
    progress(0.15);
    let (aovs, _) = render_view(
        &p,
        settings.width,
        settings.height,
        settings.samples,
        &q,
        1,
        progress,
        (0.15, 1.0),
        cancel,
        false,
        rows,
    )?;
    Ok(aovs)
}
