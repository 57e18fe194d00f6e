//! The live preview: tress-render's progressive preview mode on a background thread,
//! restarted (with the cancel flag) on every edit. The UI thread only hands over a request
//! and picks up the newest image; it never waits.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use tress_graph::Document;
use tress_shading::Rgb;

/// The light presets the preview offers: tress-render's own list.
pub use tress_render::LIGHT_PRESETS;
/// The AOVs the viewer can show: beauty and the per-lobe parts that add up to it.
pub const AOVS: [&str; 7] = ["beauty", "r", "tt", "trt", "glint", "back", "forward"];
/// The lobe parts, in the order of [`PreviewFrame::lobes`].
pub const LOBES: [&str; 6] = ["r", "tt", "trt", "glint", "back", "forward"];

/// Everything about the preview that is not the material: scene and hair pickers.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviewSettings {
    /// One of [`LIGHT_PRESETS`].
    pub light_preset: String,
    /// The preview groom's style (the picker offers every `tress_hair::Style`).
    pub style: tress_hair::Style,
    /// Strands in the preview groom.
    pub strands: usize,
    /// Camera-and-lights orbit around the head, degrees (150 looks at the hair, 0 at the face).
    pub orbit_deg: f32,
    /// Preview image side, pixels.
    pub size: u32,
    /// A groom file shown instead of the procedural head (File → Open groom…).
    pub groom_file: Option<PathBuf>,
    /// A scene file used instead of the light preset and orbit (File → Open scene…).
    pub scene_file: Option<PathBuf>,
    /// Samples per pixel of the final preview image.
    pub samples: u32,
    /// An environment lighting the hair instead of the preset's lights (the picker).
    pub environment: Option<crate::preview_scene::EnvSource>,
    /// The environment's turn about +y, degrees.
    pub env_rotation_deg: f32,
    /// The camera raised above the orbit plane, degrees (drag on the preview).
    pub elevation_deg: f32,
    /// The camera moved closer (> 1) or away (< 1) from the framed view (scroll).
    pub zoom: f32,
    /// The view shifted right and up, in view heights (middle- or shift-drag).
    pub pan: [f32; 2],
}

impl PreviewSettings {
    /// These settings with the choices remembered in the editor's config.
    pub fn with_prefs(mut self, p: Option<&crate::files::PreviewPrefs>) -> Self {
        if let Some(p) = p {
            if LIGHT_PRESETS.contains(&p.light_preset.as_str()) {
                self.light_preset = p.light_preset.clone();
            }
            self.environment = p.environment.clone();
            self.env_rotation_deg = p.env_rotation_deg;
            self.size = p.size.clamp(16, 2048);
            self.samples = p.samples.clamp(1, 64);
        }
        self
    }
}

impl Default for PreviewSettings {
    fn default() -> Self {
        PreviewSettings {
            light_preset: "three_point".into(),
            style: tress_hair::Style::Straight,
            strands: 10_000,
            orbit_deg: 150.0,
            size: 256,
            groom_file: None,
            scene_file: None,
            samples: 2,
            environment: None,
            env_rotation_deg: 0.0,
            elevation_deg: 0.0,
            zoom: 1.0,
            pan: [0.0, 0.0],
        }
    }
}

/// One request: a document snapshot and the scene settings, tagged with a generation.
#[derive(Clone)]
pub struct PreviewRequest {
    /// The document to render (a copy: the UI keeps editing its own).
    pub doc: Document,
    /// Folder relative texture paths resolve against.
    pub base_dir: PathBuf,
    /// Scene and hair pickers.
    pub settings: PreviewSettings,
    /// Increases with every request; results of older ones are dropped.
    pub generation: u64,
    /// When the UI made the request (for the edit-to-first-image latency).
    pub submitted: Instant,
    /// Set by the UI when a newer request supersedes this one.
    pub cancel: Arc<AtomicBool>,
    /// Whether the worker keeps the scene files and environment maps it read for earlier
    /// requests and lets many-light scenes use the renderer's half-resolution coarse shadow
    /// maps (false only to measure the preview as it was without them).
    pub fast_light_changes: bool,
}

/// A rendered preview image with its per-lobe parts (linear RGB, row-major, top row first).
#[derive(Clone, Debug)]
pub struct PreviewFrame {
    /// Generation of the request this answers.
    pub generation: u64,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// The beauty image (sum of the lobes).
    pub beauty: Vec<Rgb>,
    /// The lobe parts in the order of [`LOBES`].
    pub lobes: [Vec<Rgb>; 6],
    /// Beauty minus the lobes: the head and the background behind the hair.
    pub rest: Vec<Rgb>,
    /// Coverage per pixel.
    pub alpha: Vec<f32>,
    /// Refinement pass number, 0 for the coarse first image.
    pub pass: u32,
    /// True for the last refinement.
    pub final_pass: bool,
    /// Milliseconds from the request to this image.
    pub latency_ms: f64,
}

/// What the worker publishes: an image, or the reason there is none.
#[derive(Clone, Debug)]
pub enum PreviewResult {
    /// A (possibly coarse) image.
    Frame(Arc<PreviewFrame>),
    /// The document does not compile, or rendering failed.
    Error {
        /// Generation of the request.
        generation: u64,
        /// The message to show over the preview.
        message: String,
    },
}

/// The background preview renderer and the slot it publishes into.
pub struct PreviewWorker {
    tx: Option<Sender<PreviewRequest>>,
    slot: Arc<Mutex<Option<PreviewResult>>>,
    current_cancel: Option<Arc<AtomicBool>>,
    generation: u64,
    thread: Option<JoinHandle<()>>,
    /// Latency (ms) of the first image of each request, newest last (for the status bar and
    /// the measurements).
    pub first_image_ms: Vec<f64>,
    last_generation_seen: u64,
    /// Passed on as [`PreviewRequest::fast_light_changes`] (true unless a measurement turns
    /// it off).
    pub fast_light_changes: bool,
}

impl PreviewWorker {
    /// Starts the worker thread. `wake` is called after each published image (the UI passes
    /// `Context::request_repaint`).
    pub fn start(wake: impl Fn() + Send + Sync + 'static) -> Self {
        let (tx, rx) = mpsc::channel::<PreviewRequest>();
        let slot = Arc::new(Mutex::new(None));
        let slot2 = slot.clone();
        let thread = std::thread::Builder::new()
            .name("tress-preview".into())
            .spawn(move || worker_loop(rx, slot2, Arc::new(wake)))
            .ok();
        PreviewWorker {
            tx: Some(tx),
            slot,
            current_cancel: None,
            generation: 0,
            thread,
            first_image_ms: Vec::new(),
            last_generation_seen: 0,
            fast_light_changes: true,
        }
    }

    /// Asks for a new preview, cancelling the one in flight. Returns at once.
    pub fn request(&mut self, doc: &Document, base_dir: PathBuf, settings: &PreviewSettings) {
        if let Some(c) = self.current_cancel.take() {
            c.store(true, Ordering::Relaxed);
        }
        self.generation += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        self.current_cancel = Some(cancel.clone());
        let req = PreviewRequest {
            doc: doc.clone(),
            base_dir,
            settings: settings.clone(),
            generation: self.generation,
            submitted: Instant::now(),
            cancel,
            fast_light_changes: self.fast_light_changes,
        };
        if let Some(tx) = &self.tx {
            let _ = tx.send(req);
        }
    }

    /// The generation of the newest request.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Takes the newest published result, if there is a new one (never blocks for long: the
    /// worker holds the lock only to swap a pointer).
    pub fn poll(&mut self) -> Option<PreviewResult> {
        let r = self.slot.lock().ok()?.take()?;
        if let PreviewResult::Frame(f) = &r {
            if f.generation != self.last_generation_seen {
                self.last_generation_seen = f.generation;
                self.first_image_ms.push(f.latency_ms);
            }
        }
        Some(r)
    }
}

impl Drop for PreviewWorker {
    fn drop(&mut self) {
        if let Some(c) = self.current_cancel.take() {
            c.store(true, Ordering::Relaxed);
        }
        self.tx = None; // closes the channel: the worker loop ends
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

type Wake = Arc<dyn Fn() + Send + Sync>;

fn worker_loop(rx: Receiver<PreviewRequest>, slot: Arc<Mutex<Option<PreviewResult>>>, wake: Wake) {
    type GroomKey = (tress_hair::Style, usize, Option<PathBuf>);
    let mut grooms: HashMap<GroomKey, Arc<crate::render_glue::PreviewHair>> = HashMap::new();
    // Shadow maps and hair preparation survive edits that keep the hair and lights.
    let mut session = tress_render::PreviewSession::new();
    // Scene files and environment maps are read and sampled once, not on every light change.
    let mut scenes = crate::preview_scene::SceneCache::default();
    while let Ok(mut req) = rx.recv() {
        // Only the newest request matters.
        while let Ok(newer) = rx.try_recv() {
            req = newer;
        }
        if req.cancel.load(Ordering::Relaxed) {
            continue;
        }
        let publish = |r: PreviewResult| {
            if let Ok(mut s) = slot.lock() {
                *s = Some(r);
            }
            wake();
        };
        let key = (
            req.settings.style,
            req.settings.strands,
            req.settings.groom_file.clone(),
        );
        let groom = match grooms.get(&key) {
            Some(g) => g.clone(),
            None => match crate::render_glue::PreviewHair::new(&req.settings) {
                Ok(g) => {
                    let g = Arc::new(g);
                    grooms.insert(key, g.clone());
                    g
                }
                Err(message) => {
                    publish(PreviewResult::Error {
                        generation: req.generation,
                        message,
                    });
                    continue;
                }
            },
        };
        if !req.fast_light_changes {
            scenes = crate::preview_scene::SceneCache::default();
        }
        session.set_light_ladder(req.fast_light_changes);
        let r = crate::render_glue::render(&req, &groom, &mut scenes, &mut session, &|f| {
            publish(PreviewResult::Frame(Arc::new(f)))
        });
        if let Err(message) = r {
            publish(PreviewResult::Error {
                generation: req.generation,
                message,
            });
        }
    }
}

/// Composites what the viewer shows: one AOV, or beauty rebuilt from the lobes that are
/// not muted (solo = only that lobe) plus the head and background. `exposure_stops` scales
/// linearly by 2^stops; output is sRGB-encoded RGBA8.
pub fn composite(
    frame: &PreviewFrame,
    aov: &str,
    lobe_on: &[bool; 6],
    exposure_stops: f32,
) -> egui::ColorImage {
    let gain = 2f32.powf(exposure_stops);
    let lobe_index = LOBES.iter().position(|l| *l == aov);
    let all_on = lobe_on.iter().all(|b| *b);
    let n = frame.width * frame.height;
    let mut px = Vec::with_capacity(n);
    for i in 0..n {
        let c = match lobe_index {
            Some(k) => frame.lobes[k][i],
            None if all_on => frame.beauty[i],
            None => {
                let mut s = frame.rest[i];
                for (on, lobe) in lobe_on.iter().zip(&frame.lobes) {
                    if *on {
                        s += lobe[i];
                    }
                }
                s
            }
        } * gain;
        px.push(egui::Color32::from_rgb(
            linear_to_srgb8(c.x),
            linear_to_srgb8(c.y),
            linear_to_srgb8(c.z),
        ));
    }
    egui::ColorImage::new([frame.width, frame.height], px)
}

/// sRGB transfer function of a linear value, to 8 bits (clamped).
pub fn linear_to_srgb8(v: f32) -> u8 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Inverse sRGB transfer function.
pub fn srgb_to_linear(s: f32) -> f32 {
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}
