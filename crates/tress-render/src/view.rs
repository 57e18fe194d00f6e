//! Orchestration of one view: shadow maps, projection and binning of the segments to tiles,
//! the tiles rendered in parallel (largest first) and assembled back into an image.

use crate::aovs::Aovs;
use crate::error::RenderError;

use crate::settings::RenderSettings;

use crate::raster::{render_tile, sample_pattern, ChunkBins, ScreenSeg, View};
use crate::shade::{shade_points, table_cache, Shading};
use crate::tile::{Prepared, Quality, TileOut, TilePoints};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use tress_shading::Rgb;

use crate::dom::DeepOpacityMap;
use crate::ext::{CompiledMaterial, StrandSet};
use crate::geom::{strand_drawn, Hair, HairPrep};
use crate::scene::{sane_bounds, Scene};

/// What depends only on the strands, the lights and the shadow map quality, not on the
/// material or the camera: the prepared hair and one deep opacity map per light.
pub(crate) struct Shadows {
    pub hair: HairPrep,
    pub doms: Vec<DeepOpacityMap>,
    /// The maps from the head's center ([`build_radial`]; empty without a head).
    pub radial: Vec<DeepOpacityMap>,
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
        let hair = Hair { set, prep: &prep };
        let doms = build_doms(scene, &hair, q, 1, cancel)?;
        let radial = build_radial(scene, &hair, q, 1, cancel)?;
        Ok(Shadows {
            hair: prep,
            doms,
            radial,
        })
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
    let environment_from = scene.lights.len() - scene.environment.as_ref().map_or(0, |e| e.sampled);
    for (i, l) in scene.lights.iter().enumerate() {
        let (res, stride) = if i >= environment_from {
            (
                environment_dom_res(q.dom_res),
                strand_stride * ENVIRONMENT_STRAND_STRIDE,
            )
        } else {
            (q.dom_res, strand_stride)
        };
        if cancel.load(Ordering::Relaxed) {
            return Err(RenderError::Cancelled);
        }
        doms.push(
            DeepOpacityMap::build(l, hair, center, radius, (res, q.dom_layers), stride, cancel)
                .ok_or(RenderError::Cancelled)?,
        );
        ph.mark("shadow map");
    }
    Ok(doms)
}

/// A light standing in for part of an environment splats one strand in this many into its
/// map (counted that many times): its soft shadow is a mean over the many strands of a texel
/// (about 40 segments per texel at 256², 10k strands), which half of them estimate within
/// the map's own blur, and splatting was a third of a preview's time after a light change.
/// At 384² the studio and sky scenes move by 0.19 and 0.32 of 255 on average.
pub(crate) const ENVIRONMENT_STRAND_STRIDE: u32 = 2;

/// The shadow map resolution of a light standing in for part of an environment, for maps of
/// `dom_res` otherwise: half (at least 48 texels, at most `dom_res`). Such a light is a whole
/// region of the sky, tens of degrees across unless a small bright source fills it, whose
/// shadows are soft: a finer map sharpens them beyond what the region casts, and the
/// eight maps of the default sampling at full resolution were most of a preview's time after
/// a light change (8 × 19 ms against 8 × 10 ms at 256²).
pub(crate) fn environment_dom_res(dom_res: usize) -> usize {
    (dom_res / 2).max(48).min(dom_res)
}

/// One strand in this many is splatted into the maps from the head's center (counted that
/// many times).
const RADIAL_STRAND_STRIDE: u32 = 4;

/// With a head and strands, the six maps from the head's center that count the hairs between
/// the head and each point ([`crate::dom::radial_maps`], at a quarter of `q`'s resolution): the light
/// the head reflects onto the hair crosses them. Empty otherwise. They depend on the strands
/// and the head only, not on the lights.
pub(crate) fn build_radial(
    scene: &Scene,
    hair: &Hair,
    q: &Quality,
    strand_stride: u32,
    cancel: &AtomicBool,
) -> Result<Vec<DeepOpacityMap>, RenderError> {
    let set = hair.set;
    let Some(head) = (!set.points.is_empty()).then_some(scene.head).flatten() else {
        return Ok(Vec::new());
    };
    let mut ph = crate::timing::Phases::start();
    let (lo, hi) = sane_bounds(set.bounds());
    let far = (0..8)
        .map(|k| {
            let corner = Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            (corner - head.center).length()
        })
        .fold(0.0f32, f32::max);
    // The head's light varies slowly over the hair: a quarter of the lights' resolution and
    // one strand in four (each counted four times) are enough for it.
    let res = (q.dom_res / 4).max(24);
    let faces = crate::dom::radial_maps(
        hair,
        head.center,
        far,
        (res, q.dom_layers),
        strand_stride.saturating_mul(RADIAL_STRAND_STRIDE),
        cancel,
    )
    .ok_or(RenderError::Cancelled)?;
    ph.mark("radial maps");
    Ok(faces)
}

/// The shading inputs of a whole view ([`TilePoints`] per tile): what [`shade_view`] needs to
/// render the view again with another material.
pub(crate) struct ViewPoints {
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// Per tile, in tile order (row-major).
    pub(crate) tiles: Vec<TilePoints>,
}

impl ViewPoints {
    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        self.tiles.iter().map(TilePoints::bytes).sum()
    }
}

/// Edge of a square tile, pixels: smaller tiles duplicate more segments across bins.
pub(crate) const TILE: usize = 32;

/// What one view is asked for: [`render_view`]'s arguments besides the scene, the material
/// and the cancel flag.
#[derive(Clone, Copy)]
pub(crate) struct ViewRequest<'a> {
    /// Image size, pixels.
    pub width: u32,
    pub height: u32,
    /// Sub-pixel samples per pixel ([`sample_pattern`]).
    pub samples: u32,
    pub quality: &'a Quality,
    /// Draw one strand in this many, that many times as wide (coarse previews; 1: all).
    pub strand_stride: u32,
    /// Called with the fraction done, mapped into `progress_span`.
    pub progress: &'a (dyn Fn(f32) + Sync),
    pub progress_span: (f32, f32),
    /// Also return the view's material-independent shading inputs ([`ViewPoints`]).
    pub keep: bool,
    /// Only this band of rows (y0..y1); None: the whole image.
    pub rows: Option<(u32, u32)>,
}

/// Renders the prepared scene at one resolution with `shading`'s material; with
/// `req.keep`, also returns the view's material-independent shading inputs, from which
/// [`shade_view`] renders it again with another material.
pub(crate) fn render_view(
    p: &Prepared,
    shading: &Shading,
    req: &ViewRequest,
    cancel: &AtomicBool,
) -> Result<(Aovs, Option<ViewPoints>), RenderError> {
    let ViewRequest {
        width,
        height,
        samples,
        quality: q,
        strand_stride,
        progress,
        progress_span,
        keep,
        rows,
    } = *req;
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
    let head = crate::shade::head_radiance(shading, p);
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
            let out = shade_points(shading, p, &points, head.as_ref(), cancel)?;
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
    let mut aovs = match rows {
        Some((y0, y1)) => {
            let top = (ty_lo * tile) as u32;
            let bottom = ((ty_hi * tile) as u32).min(height);
            assemble_tiles(width, bottom - top, p.scene.background, &outs).rows(y0 - top, y1 - top)
        }
        None => assemble_tiles(width, height, p.scene.background, &outs),
    };
    let first_row = rows.map_or(0, |(y0, _)| y0);
    crate::envmap::composite_background(&mut aovs, p.scene, width, height, first_row);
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

/// Renders a view again from its kept shading inputs, with `shading`'s material. `p` must hold the
/// scene, strands and shadows the view was rendered with: only the material may differ. With
/// `relight`, only the lights and their shadow maps changed since it was kept (the same
/// strands, head and camera): each tile is lit again first ([`crate::raster::relight_tile`]),
/// in the same pass, while its points are in cache. The image is bit for bit what
/// [`render_view`] makes with that material (and those lights). A cancelled relight leaves
/// some tiles lit anew and some not: the view is then not to be used again.
pub(crate) fn shade_view(
    p: &Prepared,
    shading: &Shading,
    v: &mut ViewPoints,
    relight: bool,
    cancel: &AtomicBool,
) -> Result<Aovs, RenderError> {
    let mut ph = crate::timing::Phases::start();
    let view = View::new(p.scene, v.width, v.height);
    let head = crate::shade::head_radiance(shading, p);
    // Most points first, so the last tile to finish is a small one.
    let mut order: Vec<(usize, &mut TilePoints)> = v.tiles.iter_mut().enumerate().collect();
    order.sort_by_key(|(_, tp)| std::cmp::Reverse(tp.points.len()));
    let shaded: Vec<(usize, Option<TileOut>)> = order
        .into_par_iter()
        .with_max_len(1)
        .map(|(t, tp)| {
            if relight && !crate::raster::relight_tile(p, &view, tp, cancel) {
                return (t, None);
            }
            (t, shade_points(shading, p, tp, head.as_ref(), cancel))
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let mut outs: Vec<Option<TileOut>> = (0..v.tiles.len()).map(|_| None).collect();
    for (t, o) in shaded {
        outs[t] = o;
    }
    let outs: Vec<TileOut> = outs
        .into_iter()
        .collect::<Option<_>>()
        .ok_or(RenderError::Cancelled)?;
    ph.mark("shade");
    let mut aovs = assemble_tiles(v.width, v.height, p.scene.background, &outs);
    crate::envmap::composite_background(&mut aovs, p.scene, v.width, v.height, 0);
    ph.mark("assemble");
    Ok(aovs)
}

/// The AOV images of a view from its tiles' pixels (tiles in row-major tile order).
pub(crate) fn assemble_tiles(width: u32, height: u32, background: Rgb, outs: &[TileOut]) -> Aovs {
    let (w, tile) = (width as usize, TILE);
    let tiles_x = w.div_ceil(tile);
    Aovs::assemble(width, height, background, |x, y| {
        let t = (y / tile) * tiles_x + x / tile;
        let tw = tile.min(w - (t % tiles_x) * tile);
        &outs[t].pixels[(y % tile) * tw + x % tile]
    })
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
    let shading = Shading::new(material, table_cache());
    let p = Prepared {
        hair: Hair {
            set,
            prep: &shadows.hair,
        },
        doms: &shadows.doms,
        radial: &shadows.radial,
        head_map: None,
        scene,
    };
    let head_map = (!p.radial.is_empty())
        .then(|| crate::headmap::HeadMap::build(p.scene, p.doms))
        .flatten();
    let p = Prepared {
        head_map: head_map.as_ref(),
        ..p
    };
    progress(0.15);
    let req = ViewRequest {
        width: settings.width,
        height: settings.height,
        samples: settings.samples,
        quality: &q,
        strand_stride: 1,
        progress,
        progress_span: (0.15, 1.0),
        keep: false,
        rows,
    };
    let (aovs, _) = render_view(&p, &shading, &req, cancel)?;
    Ok(aovs)
}
