//! tress-render: a CPU tile renderer for hair look-dev.
//!
//! Strands are drawn as camera-facing ribbons with analytic anti-aliased coverage (hair is
//! thinner than a pixel), kept per pixel in an A-buffer of the K nearest fragments plus a
//! merged remainder, and composited front to back. Every fragment is shaded with the compiled
//! material through `tress_shading::material::Shader`; per light a deep opacity map gives each
//! point the number of hairs toward the light, from which dual scattering's global term is
//! formed. Outputs are per-lobe AOVs (they add up to the beauty), PNG and multi-layer EXR.
//!
//! Deterministic: tiles are independent, shadow maps accumulate in fixed point, so the same
//! inputs give byte-identical images at any thread count.

pub mod bench;
mod dom;
mod ext;
mod geom;
pub mod limits;
mod output;
mod render;
mod scene;
mod timing;

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;

use tress_shading::Rgb;

pub use ext::{CompiledMaterial, Ellipsoid, StrandSet};
pub use output::{
    aov_rgb8, encode_exr, encode_png, read_exr, write_exr_atomic, write_png_atomic, ExrInfo,
    OutputError,
};
pub use scene::{
    framing_bounds, light_preset, Camera, Light, LightKind, Scene, SceneError, DEFAULT_BACKGROUND,
    DEFAULT_FOV_Y_DEG, DEFAULT_HEAD_COLOR, LIGHT_PRESETS,
};

/// How big, how many samples, how many threads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Sub-pixel sample positions per pixel (a fixed pattern; 1 = pixel center).
    pub samples: u32,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    /// Seed for stochastic choices; the current renderer makes none (sample positions and the
    /// h quadrature are fixed patterns), so every output is independent of it.
    pub seed: u64,
    /// Exposure in stops applied when writing PNG (EXR stays linear and unexposed).
    pub exposure: f32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            samples: 4,
            threads: 0,
            seed: 0,
            exposure: 0.0,
        }
    }
}

/// Largest accepted image side, pixels.
pub const MAX_SIDE: u32 = 16384;
/// Largest accepted thread count.
pub const MAX_THREADS: usize = 1024;
/// Largest accepted samples per pixel.
pub const MAX_SAMPLES: u32 = 256;

impl RenderSettings {
    /// Checks the settings, naming the offending field.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Settings(m));
        if self.width == 0 || self.height == 0 || self.width > MAX_SIDE || self.height > MAX_SIDE {
            return bad(format!(
                "size must be between 1x1 and {MAX_SIDE}x{MAX_SIDE}, got {}x{}",
                self.width, self.height
            ));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return bad(format!(
                "samples must be in 1..={MAX_SAMPLES}, got {}",
                self.samples
            ));
        }
        if self.threads > MAX_THREADS {
            return bad(format!(
                "threads must be at most {MAX_THREADS} (0 = one per core), got {}",
                self.threads
            ));
        }
        if !self.exposure.is_finite() {
            return bad(format!("exposure must be finite, got {}", self.exposure));
        }
        Ok(())
    }
}

/// Names of the image outputs, in EXR layer order.
pub const AOV_NAMES: [&str; 10] = [
    "beauty", "r", "tt", "trt", "glint", "back", "forward", "head", "alpha", "depth",
];

/// The rendered images, linear, row-major from the top left.
///
/// `beauty = r + tt + trt + glint + back + forward + head + background·(1 − alpha)`: the six
/// lobe AOVs are the hair's radiance (premultiplied by coverage), `head` is the diffuse head
/// occluder; with no head and a black background the lobes add up to the beauty exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Aovs {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The final image (includes the background).
    pub beauty: Vec<Rgb>,
    /// Primary highlight R.
    pub r: Vec<Rgb>,
    /// Transmission TT.
    pub tt: Vec<Rgb>,
    /// Secondary highlight TRT (without glints).
    pub trt: Vec<Rgb>,
    /// Glints.
    pub glint: Vec<Rgb>,
    /// Dual scattering back scattering.
    pub back: Vec<Rgb>,
    /// Dual scattering forward scattering.
    pub forward: Vec<Rgb>,
    /// The head occluder's diffuse shading.
    pub head: Vec<Rgb>,
    /// Coverage in [0, 1].
    pub alpha: Vec<f32>,
    /// Camera depth of the nearest fragment (scene units along the view axis), 0 where empty.
    pub depth: Vec<f32>,
    /// The background color the beauty was composited over.
    pub background: Rgb,
}

impl Aovs {
    /// Gathers the per-pixel results `at(x, y)` into the AOV images, row by row in parallel.
    fn assemble<'a>(
        width: u32,
        height: u32,
        background: Rgb,
        at: impl Fn(usize, usize) -> &'a render::PixelOut + Sync,
    ) -> Aovs {
        let w = width as usize;
        let n = w * height as usize;
        // Placeholders, every one overwritten below; filled in parallel (a serial fill of the
        // eight color images was a measurable serial step).
        let filled = |v: Rgb| {
            let mut out = Vec::with_capacity(n);
            out.par_extend(rayon::iter::repeat_n(v, n));
            out
        };
        let mut a = Aovs {
            width,
            height,
            beauty: filled(background),
            r: filled(Rgb::ZERO),
            tt: filled(Rgb::ZERO),
            trt: filled(Rgb::ZERO),
            glint: filled(Rgb::ZERO),
            back: filled(Rgb::ZERO),
            forward: filled(Rgb::ZERO),
            head: filled(Rgb::ZERO),
            alpha: vec![0.0; n],
            depth: vec![0.0; n],
            background,
        };
        if w == 0 {
            return a;
        }
        (
            a.beauty.par_chunks_mut(w),
            a.r.par_chunks_mut(w),
            a.tt.par_chunks_mut(w),
            a.trt.par_chunks_mut(w),
            a.glint.par_chunks_mut(w),
            a.back.par_chunks_mut(w),
            a.forward.par_chunks_mut(w),
            a.head.par_chunks_mut(w),
            a.alpha.par_chunks_mut(w),
            a.depth.par_chunks_mut(w),
        )
            .into_par_iter()
            .enumerate()
            .for_each(
                |(y, (beauty, r, tt, trt, glint, back, forward, head, alpha, depth))| {
                    for x in 0..w {
                        let p = at(x, y);
                        let l = &p.lobes;
                        r[x] = l.r;
                        tt[x] = l.tt;
                        trt[x] = l.trt;
                        glint[x] = l.glint;
                        back[x] = l.back;
                        forward[x] = l.forward;
                        head[x] = p.head;
                        alpha[x] = p.alpha;
                        depth[x] = p.depth;
                        beauty[x] = l.r
                            + l.tt
                            + l.trt
                            + l.glint
                            + l.back
                            + l.forward
                            + p.head
                            + background * (1.0 - p.alpha);
                    }
                },
            );
        a
    }

    /// A color AOV by name (`beauty`, `r`, `tt`, `trt`, `glint`, `back`, `forward`, `head`).
    pub fn rgb(&self, name: &str) -> Option<&[Rgb]> {
        Some(match name {
            "beauty" => &self.beauty,
            "r" => &self.r,
            "tt" => &self.tt,
            "trt" => &self.trt,
            "glint" => &self.glint,
            "back" => &self.back,
            "forward" => &self.forward,
            "head" => &self.head,
            _ => return None,
        })
    }

    /// The rows `y0..y1` of the images (a band of the picture), as images of their own.
    pub fn rows(&self, y0: u32, y1: u32) -> Aovs {
        let w = self.width as usize;
        let (a, b) = (y0 as usize * w, y1 as usize * w);
        Aovs {
            width: self.width,
            height: y1 - y0,
            beauty: self.beauty[a..b].to_vec(),
            r: self.r[a..b].to_vec(),
            tt: self.tt[a..b].to_vec(),
            trt: self.trt[a..b].to_vec(),
            glint: self.glint[a..b].to_vec(),
            back: self.back[a..b].to_vec(),
            forward: self.forward[a..b].to_vec(),
            head: self.head[a..b].to_vec(),
            alpha: self.alpha[a..b].to_vec(),
            depth: self.depth[a..b].to_vec(),
            background: self.background,
        }
    }

    /// Joins bands top to bottom into one image (the inverse of [`Aovs::rows`]); `None` if
    /// there are none or their widths differ.
    pub fn stack(bands: &[Aovs]) -> Option<Aovs> {
        let first = bands.first()?;
        if bands.iter().any(|b| b.width != first.width) {
            return None;
        }
        let cat_rgb = |f: fn(&Aovs) -> &Vec<Rgb>| bands.iter().flat_map(f).copied().collect();
        let cat = |f: fn(&Aovs) -> &Vec<f32>| bands.iter().flat_map(f).copied().collect();
        Some(Aovs {
            width: first.width,
            height: bands.iter().map(|b| b.height).sum(),
            beauty: cat_rgb(|a| &a.beauty),
            r: cat_rgb(|a| &a.r),
            tt: cat_rgb(|a| &a.tt),
            trt: cat_rgb(|a| &a.trt),
            glint: cat_rgb(|a| &a.glint),
            back: cat_rgb(|a| &a.back),
            forward: cat_rgb(|a| &a.forward),
            head: cat_rgb(|a| &a.head),
            alpha: cat(|a| &a.alpha),
            depth: cat(|a| &a.depth),
            background: first.background,
        })
    }

    /// A scalar AOV by name (`alpha`, `depth`).
    pub fn scalar(&self, name: &str) -> Option<&[f32]> {
        match name {
            "alpha" => Some(&self.alpha),
            "depth" => Some(&self.depth),
            _ => None,
        }
    }
}

/// Why a render did not produce an image.
#[derive(Debug)]
pub enum RenderError {
    /// The cancel flag was raised.
    Cancelled,
    /// Bad settings (the message names the field).
    Settings(String),
    /// A bad scene (the message names the field).
    Scene(String),
    /// The strands are malformed.
    Hair(String),
    /// The thread pool could not be created.
    Threads(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Cancelled => write!(f, "render cancelled"),
            RenderError::Settings(m) => write!(f, "render settings: {m}"),
            RenderError::Scene(m) => write!(f, "scene: {m}"),
            RenderError::Hair(m) => write!(f, "hair: {m}"),
            RenderError::Threads(m) => write!(f, "thread pool: {m}"),
        }
    }
}

impl std::error::Error for RenderError {}

fn check_inputs(
    scene: &Scene,
    hair: &StrandSet,
    settings: &RenderSettings,
) -> Result<(), RenderError> {
    settings.validate()?;
    scene.validate().map_err(RenderError::Scene)?;
    check_hair(hair)
}

fn check_hair(h: &StrandSet) -> Result<(), RenderError> {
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
static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
/// How many pools [`POOLS`] keeps.
const POOLS_KEPT: usize = 4;

fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, RenderError> {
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

fn with_threads<T: Send>(
    threads: usize,
    f: impl FnOnce() -> Result<T, RenderError> + Send,
) -> Result<T, RenderError> {
    pool(threads)?.install(f)
}

/// The lobe tables shared by every render of the process (keyed on the lobe shapes, bounded
/// in size): a material seen before does not rebuild them.
pub(crate) fn table_cache() -> &'static ext::TableCache {
    static CACHE: OnceLock<ext::TableCache> = OnceLock::new();
    CACHE.get_or_init(ext::TableCache::new)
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
        render::render_full(scene, hair, material, settings, progress, cancel, None)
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
        render::render_full(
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
    let q = render::Quality::for_settings(settings);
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
    let doms = lights as u64 * texels * 4 + threads.min(8) * texels * 4;
    // A tile in flight: K fragments per pixel while compositing, then its shading points
    // (about 64 bytes and 32 per light each).
    let tile = 32 * 32 * q.k as u64 * (28 + 64 + 32 * lights as u64);
    let pixels = u64::from(settings.width) * u64::from(settings.height);
    // Eight color AOVs and two scalar ones, the tiles' pixels they are assembled from, and
    // the EXR writer's channel copies.
    let image = pixels * (8 * 12 + 8) * 3;
    let base = 48 << 20;
    base + hair + doms + threads * tile + image
}

/// One step of a progressive preview.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PreviewStep {
    /// 0-based index of this refinement.
    pub index: usize,
    /// How many refinements there are in all.
    pub count: usize,
    /// Whether this is the final full-quality image.
    pub last: bool,
}

/// The refinement ladder of a preview: (width, height, samples) from coarse to the settings'.
/// A quarter-resolution image first (fast: the first thing an edit shows), then the full size
/// at one sample (the renderer's preview mode), then, with more samples asked for, the full
/// size at the settings' samples. There is no half-resolution step: at 256² it delayed the
/// full-size image by a third and showed little the quarter one did not.
pub fn preview_levels(settings: &RenderSettings) -> Vec<(u32, u32, u32)> {
    let mut out = Vec::new();
    let (w, h) = (settings.width / 4, settings.height / 4);
    if w >= 16 && h >= 16 {
        out.push((w, h, 1));
    }
    out.push((settings.width, settings.height, 1));
    if settings.samples > 1 {
        out.push((settings.width, settings.height, settings.samples));
    }
    out
}

/// A progressive render for the editor: the levels of [`preview_levels`] (quarter resolution,
/// full resolution at one sample, then at the settings' samples), calling `on_image` with each
/// finished image. The levels before the last share shadow maps of one strand in four; the
/// last level has the exact maps and is bit for bit [`render`] at `settings`. Raising `cancel`
/// stops between tiles; the images already delivered stay valid. Returns the last image. (A
/// [`PreviewSession`] also keeps the shadow maps and the levels' shading inputs from one
/// preview to the next.)
pub fn render_preview(
    scene: &Scene,
    hair: &StrandSet,
    material: &CompiledMaterial,
    settings: &RenderSettings,
    cancel: &AtomicBool,
    on_image: &mut (dyn FnMut(&Aovs, PreviewStep) + Send),
) -> Result<Aovs, RenderError> {
    PreviewSession::new().render(scene, hair, material, settings, cancel, on_image)
}

/// Progressive previews that keep what a material edit does not change from one render to
/// the next: the prepared strands and the deep opacity maps while the strands, the lights and
/// the shadow map quality stay the same (they do not depend on the material or the camera),
/// and, per preview level, the view's shading inputs while the camera also stays (every
/// visible fragment's point, weight, fiber frame and lights: a deep framebuffer). After a
/// material edit only the material is evaluated. The images are bit for bit those of
/// [`render_preview`].
#[derive(Default)]
pub struct PreviewSession {
    cached: Option<CachedShadows>,
    /// The shading inputs of the levels of the last preview (all made with `cached`).
    views: Vec<KeptView>,
}

/// Most memory the kept views of a [`PreviewSession`] may hold, bytes (a 256² preview's
/// levels hold tens of megabytes; a view that would pass the budget is not kept).
const KEPT_VIEW_BYTES: usize = 768 << 20;

/// One preview level's shading inputs and the view they were gathered for.
struct KeptView {
    camera: Camera,
    level: (u32, u32, u32),
    k: usize,
    stride: u32,
    /// The shadow maps its hair counts came from.
    shadows: DomKey,
    points: render::ViewPoints,
}

/// Which deep opacity maps a preview level reads: resolution, layers, strand stride.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct DomKey {
    res: usize,
    layers: usize,
    stride: u32,
}

/// How one level of a preview ladder is drawn.
#[derive(Clone, Copy)]
struct Level {
    size: (u32, u32, u32),
    quality: render::Quality,
    /// One strand in `stride`, as wide as that many (the coarse level).
    stride: u32,
    /// The shadow maps count one strand in `shadow_stride`, that many times.
    shadow_stride: u32,
}

/// The strand stride of the shadow maps of every preview level but the last: one strand in
/// four, counted four times, costs about a third of the exact maps, so the first images after
/// a light or hair change do not wait for those (at 256², 7 against 22 ms per light);
/// the last level, the one that stays on screen, has the exact maps.
const PREVIEW_SHADOW_STRIDE: u32 = 4;

impl Level {
    /// The levels of [`preview_levels`] for `settings`. A level below the full size draws
    /// one strand in as many as the size is divided by (at most four), as wide as that many.
    /// Every level's shadow maps have the settings' resolution and layers; all levels but the
    /// last share maps of one strand in [`PREVIEW_SHADOW_STRIDE`].
    fn ladder(settings: &RenderSettings) -> Vec<Level> {
        let q = render::Quality::for_settings(settings);
        let sizes = preview_levels(settings);
        let count = sizes.len();
        sizes
            .into_iter()
            .enumerate()
            .map(|(i, (w, h, s))| Level {
                size: (w, h, s),
                quality: render::Quality {
                    k: if s <= 1 { 8 } else { q.k },
                    ..q
                },
                stride: (settings.width / w.max(1)).clamp(1, 4),
                shadow_stride: if i + 1 == count {
                    1
                } else {
                    PREVIEW_SHADOW_STRIDE
                },
            })
            .collect()
    }

    fn dom_key(&self) -> DomKey {
        DomKey {
            res: self.quality.dom_res,
            layers: self.quality.dom_layers,
            stride: self.shadow_stride,
        }
    }
}

/// The strands and lights a preview was made with, what was prepared from them (the hair),
/// and the shadow maps built so far.
struct CachedShadows {
    points: Vec<glam::Vec3>,
    radii: Vec<f32>,
    offsets: Vec<u32>,
    lights: Vec<Light>,
    head: Option<Ellipsoid>,
    hair: geom::HairPrep,
    doms: Vec<(DomKey, Vec<dom::DeepOpacityMap>)>,
}

impl CachedShadows {
    fn matches(&self, scene: &Scene, hair: &StrandSet) -> bool {
        self.lights == scene.lights
            && self.head == scene.head
            && self.offsets == hair.offsets
            && self.radii == hair.radii
            && self.points == hair.points
    }
}

impl PreviewSession {
    /// A session with nothing kept yet.
    pub fn new() -> PreviewSession {
        PreviewSession::default()
    }

    /// Whether a preview of `hair` in `scene` at `settings` would reuse kept shadow maps for
    /// every level (it builds none).
    pub fn reuses_shadows(
        &self,
        scene: &Scene,
        hair: &StrandSet,
        settings: &RenderSettings,
    ) -> bool {
        self.cached.as_ref().is_some_and(|c| {
            c.matches(scene, hair)
                && Level::ladder(settings)
                    .iter()
                    .all(|l| c.doms.iter().any(|(k, _)| *k == l.dom_key()))
        })
    }

    /// Forgets the kept shadow maps and views (they are rebuilt by the next render).
    pub fn clear(&mut self) {
        self.cached = None;
        self.views.clear();
    }

    /// Memory held by the kept views, bytes.
    pub fn kept_view_bytes(&self) -> usize {
        self.views.iter().map(|v| v.points.bytes()).sum()
    }

    /// Renders a progressive preview like [`render_preview`], building the hair preparation
    /// and a level's shadow maps only when the strands, lights or shadow quality changed since
    /// the last call (each level's maps just before the level: the coarse image does not wait
    /// for the full maps), and rasterizing a level only when the camera also changed (or the
    /// level is new). A cancelled render keeps nothing half built.
    pub fn render(
        &mut self,
        scene: &Scene,
        hair: &StrandSet,
        material: &CompiledMaterial,
        settings: &RenderSettings,
        cancel: &AtomicBool,
        on_image: &mut (dyn FnMut(&Aovs, PreviewStep) + Send),
    ) -> Result<Aovs, RenderError> {
        check_inputs(scene, hair, settings)?;
        let levels = Level::ladder(settings);
        let PreviewSession { cached, views } = self;
        with_threads(settings.threads, || {
            if !cached.as_ref().is_some_and(|c| c.matches(scene, hair)) {
                *cached = None;
                views.clear();
                if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(RenderError::Cancelled);
                }
                let mut ph = timing::Phases::start();
                let prep = geom::HairPrep::new(hair);
                ph.mark("hair prep");
                *cached = Some(CachedShadows {
                    points: hair.points.clone(),
                    radii: hair.radii.clone(),
                    offsets: hair.offsets.clone(),
                    lights: scene.lights.clone(),
                    head: scene.head,
                    hair: prep,
                    doms: Vec::new(),
                });
            }
            let Some(c) = cached.as_mut() else {
                return Err(RenderError::Cancelled);
            };
            // Maps and views of levels this ladder does not have, or of another camera, go.
            c.doms
                .retain(|(k, _)| levels.iter().any(|l| l.dom_key() == *k));
            views.retain(|v| v.camera == scene.camera && levels.iter().any(|l| l.size == v.level));
            let shading = render::Shading::new(material, table_cache());
            let mut last = None;
            for (index, level) in levels.iter().enumerate() {
                let key = level.dom_key();
                if !c.doms.iter().any(|(k, _)| *k == key) {
                    let h = geom::Hair {
                        set: hair,
                        prep: &c.hair,
                    };
                    let doms =
                        render::build_doms(scene, &h, &level.quality, level.shadow_stride, cancel)?;
                    c.doms.push((key, doms));
                }
                let Some((_, doms)) = c.doms.iter().find(|(k, _)| *k == key) else {
                    return Err(RenderError::Cancelled);
                };
                let p = render::Prepared {
                    hair: geom::Hair {
                        set: hair,
                        prep: &c.hair,
                    },
                    doms,
                    shading: &shading,
                    scene,
                };
                let (w, h, s) = level.size;
                let kept = views.iter().find(|v| {
                    v.level == level.size
                        && v.k == level.quality.k
                        && v.stride == level.stride
                        && v.shadows == key
                });
                let img = match kept {
                    Some(v) => render::shade_view(&p, &v.points, cancel)?,
                    None => {
                        let (img, points) = render::render_view(
                            &p,
                            w,
                            h,
                            s,
                            &level.quality,
                            level.stride,
                            &|_| {},
                            (0.0, 1.0),
                            cancel,
                            true,
                            None,
                        )?;
                        let held: usize = views.iter().map(|v| v.points.bytes()).sum();
                        if let Some(points) = points {
                            if held + points.bytes() <= KEPT_VIEW_BYTES {
                                views.push(KeptView {
                                    camera: scene.camera,
                                    level: level.size,
                                    k: level.quality.k,
                                    stride: level.stride,
                                    shadows: key,
                                    points,
                                });
                            }
                        }
                        img
                    }
                };
                on_image(
                    &img,
                    PreviewStep {
                        index,
                        count: levels.len(),
                        last: index + 1 == levels.len(),
                    },
                );
                last = Some(img);
            }
            last.ok_or(RenderError::Cancelled)
        })
    }
}
