//! The public entry points for a whole frame or a band of it: input checks, the thread
//! pools, the shared dual-scattering table cache and the memory estimate.

use crate::aovs::Aovs;
use crate::error::RenderError;
use crate::settings::RenderSettings;

use crate::view::render_full;

use crate::tile::Quality;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use crate::ext::{CompiledMaterial, StrandSet};
use crate::scene::Scene;

impl std::error::Error for RenderError {}

pub(crate) fn check_inputs(
    scene: &Scene,
    hair: &StrandSet,
    settings: &RenderSettings,
) -> Result<(), RenderError> {
    settings.validate()?;
    scene.validate().map_err(RenderError::Scene)?;
    check_hair(hair)
}

pub(crate) fn check_hair(h: &StrandSet) -> Result<(), RenderError> {
    let n = h.points.len();
    if h.radii.len() != n {
        return Err(RenderError::Hair(format!(
            "{} radii for {n} points",
            h.radii.len()
        )));
    }
    if h.offsets.first().is_some_and(|&o| o != 0)
        || h.offsets.windows(2).any(|w| w[0] > w[1])
        || h.offsets.last().is_some_and(|&o| o as usize != n)
    {
        return Err(RenderError::Hair(
            "strand offsets must rise from 0 to the point count".into(),
        ));
    }
    if let Some(i) = h.points.iter().position(|p| !p.is_finite()) {
        return Err(RenderError::Hair(format!("point {i} is not finite")));
    }
    if let Some(i) = h.radii.iter().position(|r| !r.is_finite() || *r < 0.0) {
        return Err(RenderError::Hair(format!(
            "radius {i} must be finite and not negative"
        )));
    }
    Ok(())
}

/// The thread pools of the thread counts asked for so far, newest last: building a pool
/// spawns its threads, a measurable cost for a preview-sized render.
pub(crate) static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
/// How many pools [`POOLS`] keeps.
pub(crate) const POOLS_KEPT: usize = 4;

pub(crate) fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, RenderError> {
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = pools.iter().position(|(t, _)| *t == threads) {
        let entry = pools.remove(i);
        let p = entry.1.clone();
        pools.push(entry);
        return Ok(p);
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("tress-render-{i}"))
            .build()
            .map_err(|e| RenderError::Threads(e.to_string()))?,
    );
    if pools.len() >= POOLS_KEPT {
        pools.remove(0);
    }
    pools.push((threads, p.clone()));
    Ok(p)
}

pub(crate) fn with_threads<T: Send>(
    threads: usize,
    f: impl FnOnce() -> Result<T, RenderError> + Send,
) -> Result<T, RenderError> {
    pool(threads)?.install(f)
}

/// Renders `hair` with `material` in `scene`. `progress` receives the finished fraction in
/// [0, 1] (from worker threads); raising `cancel` stops the render with
/// [`RenderError::Cancelled`].
pub fn render(
    scene: &Scene,
    hair: &StrandSet,
    material: &CompiledMaterial,
    settings: &RenderSettings,
    progress: &(dyn Fn(f32) + Sync),
    cancel: &AtomicBool,
) -> Result<Aovs, RenderError> {
    check_inputs(scene, hair, settings)?;
    with_threads(settings.threads, || {
        render_full(scene, hair, material, settings, progress, cancel, None)
    })
}

/// The pixel rows `y0..y1` of horizontal band `k` of `n` (1-based) of an image `height` rows
/// tall: the bands tile the image without gaps or overlaps, their heights differing by at
/// most one row. `None` if `k` is not in `1..=n` or there are more bands than rows.
pub fn band_rows(height: u32, k: u32, n: u32) -> Option<(u32, u32)> {
    if n == 0 || k == 0 || k > n || n > height {
        return None;
    }
    let at = |i: u32| (u64::from(height) * u64::from(i) / u64::from(n)) as u32;
    Some((at(k - 1), at(k)))
}

/// Renders only the rows `y0..y1` of the image [`render`] makes (a band, for splitting a frame
/// over machines): the result is `y1 − y0` rows tall and bit for bit those rows of the whole
/// image. The shadow maps are built whole (every band needs all of them); of the image only
/// the 32-pixel tile rows the band touches are rasterized and shaded.
pub fn render_band(
    scene: &Scene,
    hair: &StrandSet,
    material: &CompiledMaterial,
    settings: &RenderSettings,
    (y0, y1): (u32, u32),
    progress: &(dyn Fn(f32) + Sync),
    cancel: &AtomicBool,
) -> Result<Aovs, RenderError> {
    check_inputs(scene, hair, settings)?;
    if y0 >= y1 || y1 > settings.height {
        return Err(RenderError::Settings(format!(
            "rows {y0}..{y1} are not a band of an image {} rows tall",
            settings.height
        )));
    }
    with_threads(settings.threads, || {
        render_full(
            scene,
            hair,
            material,
            settings,
            progress,
            cancel,
            Some((y0, y1)),
        )
    })
}

/// A conservative estimate of the peak memory of one [`render`] (or band) of `strands`
/// strands with `points` points in all, `lights` lights, at `settings`, bytes: the strands and
/// their preparation, the projected and binned segments, every light's deep opacity map (with
/// the per-worker copies its build sums), the tiles in flight and the AOV images with the
/// copy an EXR writer makes; plus the process itself. A farm asks the queue for this much per
/// task.
pub fn memory_estimate(
    strands: usize,
    points: usize,
    lights: usize,
    settings: &RenderSettings,
) -> u64 {
    let q = Quality::for_settings(settings);
    let threads = if settings.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        settings.threads
    } as u64;
    let (points, segments) = (points as u64, points.saturating_sub(strands) as u64);
    // Points, radii, tangents; per segment its point and strand index, its screen projection
    // and about two bin entries (a segment near a tile edge is binned twice).
    let hair = points * (12 + 4 + 12) + segments * (4 + 4 + 28 + 2 * 32);
    // A map texel per layer: the kept float map, and during its build up to eight workers'
    // private integer maps.
    let texels = (q.dom_res * q.dom_res * q.dom_layers) as u64;
    // With a head, six more at half the resolution (the maps from its center).
    let doms = (lights as u64 * texels + 6 * texels / 4) * 4 + threads.min(8) * texels * 4;
    // A tile in flight: K fragments per pixel while compositing, then its shading points
    // (about 64 bytes and 32 per light each, one light more and 8 bytes per light for the
    // light a head reflects).
    let tile = 32 * 32 * q.k as u64 * (28 + 64 + 32 * (lights as u64 + 1) + 8 * lights as u64);
    let pixels = u64::from(settings.width) * u64::from(settings.height);
    // Eight color AOVs and two scalar ones, the tiles' pixels they are assembled from, and
    // the EXR writer's channel copies.
    let image = pixels * (8 * 12 + 8) * 3;
    let base = 48 << 20;
    base + hair + doms + threads * tile + image
}
