//! Progressive preview: a ladder of resolutions, with the shadows, views and shading inputs
//! kept between edits so a material change re-shades instead of re-rendering.

use crate::aovs::Aovs;
use crate::error::RenderError;
use crate::frame::{check_inputs, with_threads};
use crate::settings::RenderSettings;
use crate::view::{build_doms, build_radial, render_view, shade_view, ViewPoints, ViewRequest};

use crate::shade::{table_cache, Shading};
use crate::tile::{Prepared, Quality};
use std::sync::atomic::AtomicBool;

use crate::ext::{CompiledMaterial, Ellipsoid, StrandSet};
use crate::scene::Scene;
use crate::scene::{Camera, Light};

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
pub struct PreviewSession {
    pub(crate) cached: Option<CachedShadows>,
    /// The shading inputs of the levels of the last preview (all made with `cached`).
    pub(crate) views: Vec<KeptView>,
    /// Whether scenes of many lights get half-resolution coarse maps ([`MANY_LIGHTS`]).
    light_ladder: bool,
}

impl Default for PreviewSession {
    fn default() -> Self {
        PreviewSession {
            cached: None,
            views: Vec::new(),
            light_ladder: true,
        }
    }
}

/// Most memory the kept views of a [`PreviewSession`] may hold, bytes (a 256² preview's
/// levels hold tens of megabytes; a view that would pass the budget is not kept).
pub(crate) const KEPT_VIEW_BYTES: usize = 768 << 20;

/// One preview level's shading inputs and the view they were gathered for.
pub(crate) struct KeptView {
    pub(crate) camera: Camera,
    pub(crate) level: (u32, u32, u32),
    pub(crate) k: usize,
    pub(crate) stride: u32,
    /// The shadow maps its hair counts came from.
    pub(crate) shadows: DomKey,
    /// Whether its lights are the cached shadows' lights (a light change leaves the view's
    /// fragments valid and its lights stale: it is relit, not rasterized again).
    pub(crate) lit: bool,
    pub(crate) points: ViewPoints,
}

/// Which deep opacity maps a preview level reads: resolution, layers, strand stride.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) struct DomKey {
    pub(crate) res: usize,
    pub(crate) layers: usize,
    pub(crate) stride: u32,
}

/// How one level of a preview ladder is drawn.
#[derive(Clone, Copy)]
pub(crate) struct Level {
    pub(crate) size: (u32, u32, u32),
    pub(crate) quality: Quality,
    /// One strand in `stride`, as wide as that many (the coarse level).
    pub(crate) stride: u32,
    /// The shadow maps count one strand in `shadow_stride`, that many times.
    pub(crate) shadow_stride: u32,
}

/// The strand stride of the shadow maps of every preview level but the last: one strand in
/// four, counted four times, costs about a third of the exact maps, so the first images after
/// a light or hair change do not wait for those (at 256², 7 against 22 ms per light);
/// the last level, the one that stays on screen, has the exact maps.
pub(crate) const PREVIEW_SHADOW_STRIDE: u32 = 4;

/// Lights above which the levels before the last also halve their shadow maps' resolution
/// (to no less than [`COARSE_MIN_DOM_RES`]): an environment's eight or more maps of one strand
/// in four still kept its first image waiting; the three-light presets keep full-resolution
/// coarse maps.
pub(crate) const MANY_LIGHTS: usize = 4;

/// The smallest shadow map resolution of a coarse level (texels per side).
pub(crate) const COARSE_MIN_DOM_RES: usize = 48;

impl Level {
    /// The levels of [`preview_levels`] for `settings`. A level below the full size draws
    /// one strand in as many as the size is divided by (at most four), as wide as that many.
    /// Every level's shadow maps have the settings' layers; all levels but the last share maps
    /// of one strand in [`PREVIEW_SHADOW_STRIDE`], at the settings' resolution or, with more
    /// than [`MANY_LIGHTS`] `lights` and `light_ladder` on, half of it. The last level's
    /// maps are the settings' exact ones.
    pub(crate) fn ladder(
        settings: &RenderSettings,
        lights: usize,
        light_ladder: bool,
    ) -> Vec<Level> {
        let q = Quality::for_settings(settings);
        let coarse_res = if light_ladder && lights > MANY_LIGHTS {
            (q.dom_res / 2).max(COARSE_MIN_DOM_RES).min(q.dom_res)
        } else {
            q.dom_res
        };
        let sizes = preview_levels(settings);
        let count = sizes.len();
        sizes
            .into_iter()
            .enumerate()
            .map(|(i, (w, h, s))| Level {
                size: (w, h, s),
                quality: Quality {
                    k: if s <= 1 { 8 } else { q.k },
                    dom_res: if i + 1 == count {
                        q.dom_res
                    } else {
                        coarse_res
                    },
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

    pub(crate) fn dom_key(&self) -> DomKey {
        DomKey {
            res: self.quality.dom_res,
            layers: self.quality.dom_layers,
            stride: self.shadow_stride,
        }
    }
}

/// The strands and lights a preview was made with, what was prepared from them (the hair),
/// and the shadow maps built so far.
pub(crate) struct CachedShadows {
    pub(crate) points: Vec<glam::Vec3>,
    pub(crate) radii: Vec<f32>,
    pub(crate) offsets: Vec<u32>,
    pub(crate) lights: Vec<Light>,
    pub(crate) head: Option<Ellipsoid>,
    pub(crate) hair: crate::geom::HairPrep,
    pub(crate) doms: Vec<(DomKey, Vec<crate::dom::DeepOpacityMap>)>,
    /// Per level, the maps from the head's center (they depend on the strands and the head,
    /// so a light change keeps them).
    pub(crate) radial: Vec<(DomKey, Vec<crate::dom::DeepOpacityMap>)>,
}

impl CachedShadows {
    pub(crate) fn matches(&self, scene: &Scene, hair: &StrandSet) -> bool {
        self.lights == scene.lights && self.head == scene.head && self.same_hair(hair)
    }

    /// Whether the hair preparation is that of `hair` (it does not depend on the lights).
    fn same_hair(&self, hair: &StrandSet) -> bool {
        self.offsets == hair.offsets && self.radii == hair.radii && self.points == hair.points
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
                && Level::ladder(settings, scene.lights.len(), self.light_ladder)
                    .iter()
                    .all(|l| {
                        c.doms.iter().any(|(k, _)| *k == l.dom_key())
                            && c.radial.iter().any(|(k, _)| *k == l.dom_key())
                    })
        })
    }

    /// Turns off (or on again) the half-resolution coarse shadow maps of many-light scenes,
    /// so a benchmark can set the ladder beside the ladder without them in one run. The last
    /// level is the same either way.
    pub fn set_light_ladder(&mut self, on: bool) {
        if on != self.light_ladder {
            self.light_ladder = on;
            self.clear();
        }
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
        let levels = Level::ladder(settings, scene.lights.len(), self.light_ladder);
        let PreviewSession { cached, views, .. } = self;
        with_threads(settings.threads, || {
            match cached.as_mut() {
                Some(c) if c.matches(scene, hair) => {}
                // New lights on the same strands (a light change) keep the hair preparation.
                Some(c) if c.same_hair(hair) => {
                    c.lights = scene.lights.clone();
                    if c.head != scene.head {
                        // The head hides hair: the views' fragments change with it.
                        c.radial.clear();
                        views.clear();
                    }
                    c.head = scene.head;
                    c.doms.clear();
                    for v in views.iter_mut() {
                        v.lit = false;
                    }
                }
                _ => {
                    *cached = None;
                    views.clear();
                    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                        return Err(RenderError::Cancelled);
                    }
                    let mut ph = crate::timing::Phases::start();
                    let prep = crate::geom::HairPrep::new(hair);
                    ph.mark("hair prep");
                    *cached = Some(CachedShadows {
                        points: hair.points.clone(),
                        radii: hair.radii.clone(),
                        offsets: hair.offsets.clone(),
                        lights: scene.lights.clone(),
                        head: scene.head,
                        hair: prep,
                        doms: Vec::new(),
                        radial: Vec::new(),
                    });
                }
            }
            let Some(c) = cached.as_mut() else {
                return Err(RenderError::Cancelled);
            };
            // Maps and views of levels this ladder does not have, or of another camera, go.
            c.doms
                .retain(|(k, _)| levels.iter().any(|l| l.dom_key() == *k));
            c.radial
                .retain(|(k, _)| levels.iter().any(|l| l.dom_key() == *k));
            views.retain(|v| v.camera == scene.camera && levels.iter().any(|l| l.size == v.level));
            let shading = Shading::new(material, table_cache());
            let mut last = None;
            for (index, level) in levels.iter().enumerate() {
                let key = level.dom_key();
                if !c.doms.iter().any(|(k, _)| *k == key) {
                    let h = crate::geom::Hair {
                        set: hair,
                        prep: &c.hair,
                    };
                    let doms = build_doms(scene, &h, &level.quality, level.shadow_stride, cancel)?;
                    c.doms.push((key, doms));
                }
                if !c.radial.iter().any(|(k, _)| *k == key) {
                    let h = crate::geom::Hair {
                        set: hair,
                        prep: &c.hair,
                    };
                    let radial =
                        build_radial(scene, &h, &level.quality, level.shadow_stride, cancel)?;
                    c.radial.push((key, radial));
                }
                let (Some((_, doms)), Some((_, radial))) = (
                    c.doms.iter().find(|(k, _)| *k == key),
                    c.radial.iter().find(|(k, _)| *k == key),
                ) else {
                    return Err(RenderError::Cancelled);
                };
                let p = Prepared {
                    hair: crate::geom::Hair {
                        set: hair,
                        prep: &c.hair,
                    },
                    doms,
                    radial,
                    head_map: None,
                    scene,
                };
                let head_map = (!radial.is_empty())
                    .then(|| crate::headmap::HeadMap::build(p.scene, p.doms))
                    .flatten();
                let p = Prepared {
                    head_map: head_map.as_ref(),
                    ..p
                };
                let (w, h, s) = level.size;
                let kept = views.iter().position(|v| {
                    v.level == level.size
                        && v.k == level.quality.k
                        && v.stride == level.stride
                        && v.shadows == key
                });
                let img = match kept {
                    Some(i) => {
                        let relight = !views[i].lit;
                        match shade_view(&p, &shading, &mut views[i].points, relight, cancel) {
                            Ok(img) => {
                                views[i].lit = true;
                                img
                            }
                            Err(e) => {
                                if relight {
                                    // Part relit: neither the old lights' nor the new.
                                    views.swap_remove(i);
                                }
                                return Err(e);
                            }
                        }
                    }
                    None => {
                        let req = ViewRequest {
                            width: w,
                            height: h,
                            samples: s,
                            quality: &level.quality,
                            strand_stride: level.stride,
                            progress: &|_| {},
                            progress_span: (0.0, 1.0),
                            keep: true,
                            rows: None,
                        };
                        let (img, points) = render_view(&p, &shading, &req, cancel)?;
                        let held: usize = views.iter().map(|v| v.points.bytes()).sum();
                        if let Some(points) = points {
                            if held + points.bytes() <= KEPT_VIEW_BYTES {
                                views.push(KeptView {
                                    camera: scene.camera,
                                    level: level.size,
                                    k: level.quality.k,
                                    stride: level.stride,
                                    shadows: key,
                                    lit: true,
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
