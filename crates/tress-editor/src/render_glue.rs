//! The one place that talks to tress-render and tress-hair for the preview: groom, scene
//! and the progressive render call.

use std::sync::atomic::Ordering;

use tress_hair::{Groom, GroomParams, HairShape};
use tress_render::{Aovs, PreviewSession, RenderSettings, Scene};

use crate::preview::{PreviewFrame, PreviewRequest, PreviewSettings};

/// The preview groom for the hair pickers: a head with the chosen style and strand count,
/// 16 segments per strand (the renderer's preview budget).
pub fn groom(s: &PreviewSettings) -> Groom {
    let p = GroomParams {
        shape: HairShape::Head,
        style: s.style,
        strands: s.strands,
        points_per_strand: 17,
        ..GroomParams::default()
    };
    tress_hair::generate(&p)
}

/// A preview groom and its framing bounds, kept together by the preview worker: the bounds
/// sort a sample of the points (milliseconds), too slow to redo on every edit.
pub struct PreviewHair {
    /// The groom of [`groom`].
    pub groom: Groom,
    /// `tress_render::framing_bounds` of the groom and its head.
    pub bounds: (glam::Vec3, glam::Vec3),
}

impl PreviewHair {
    /// Reads the chosen groom file (no head), or generates the groom of the hair pickers, and
    /// frames it; `Err` is the file's located error.
    pub fn new(s: &PreviewSettings) -> Result<PreviewHair, String> {
        let groom = match &s.groom_file {
            Some(p) => Groom {
                strands: tress_hair::read_groom(p, None)?.strands,
                head: None,
            },
            None => groom(s),
        };
        let bounds = tress_render::framing_bounds(&groom.strands, groom.head.as_ref());
        Ok(PreviewHair { groom, bounds })
    }
}

fn to_frame(
    a: &Aovs,
    generation: u64,
    pass: u32,
    final_pass: bool,
    latency_ms: f64,
) -> PreviewFrame {
    // Beauty = lobes + head + background behind the hair; keep the non-lobe rest so muting
    // lobes still shows the head and the background.
    let n = (a.width * a.height) as usize;
    let mut rest = Vec::with_capacity(n);
    for i in 0..n {
        let lobes = a.r[i] + a.tt[i] + a.trt[i] + a.glint[i] + a.back[i] + a.forward[i];
        rest.push(a.beauty[i] - lobes);
    }
    PreviewFrame {
        generation,
        width: a.width as usize,
        height: a.height as usize,
        beauty: a.beauty.clone(),
        lobes: [
            a.r.clone(),
            a.tt.clone(),
            a.trt.clone(),
            a.glint.clone(),
            a.back.clone(),
            a.forward.clone(),
        ],
        rest,
        alpha: a.alpha.clone(),
        pass,
        final_pass,
        latency_ms,
    }
}

/// Renders one request progressively, calling `emit` with each refined image; returns when
/// done or cancelled. `session` keeps the hair preparation and shadow maps of the previous
/// request, so an edit that changes only the material re-renders only the shading. `Err` is
/// the message shown over the preview.
pub fn render(
    req: &PreviewRequest,
    hair: &PreviewHair,
    scenes: &mut crate::preview_scene::SceneCache,
    session: &mut PreviewSession,
    emit: &(dyn Fn(PreviewFrame) + Sync),
) -> Result<(), String> {
    let compiled = tress_graph::compile(&req.doc, &req.base_dir).map_err(|d| d.to_string())?;
    if req.cancel.load(Ordering::Relaxed) {
        return Ok(());
    }
    let groom = &hair.groom;
    let scene = scenes.scene(&req.settings, hair.bounds, groom.head)?;
    let settings = RenderSettings {
        width: req.settings.size,
        height: req.settings.size,
        samples: req.settings.samples.max(1),
        threads: 0,
        seed: 0,
        exposure: 0.0,
    };
    let r = session.render(
        &scene,
        &groom.strands,
        &compiled,
        &settings,
        &req.cancel,
        &mut |a, step| {
            let ms = req.submitted.elapsed().as_secs_f64() * 1e3;
            emit(to_frame(
                a,
                req.generation,
                step.index as u32,
                step.last,
                ms,
            ));
        },
    );
    match r {
        Ok(_) | Err(tress_render::RenderError::Cancelled) => Ok(()),
        Err(e) => Err(e.to_string()),
    }
}

/// The scene the preview shows (and the image fit sees): the chosen scene file with its own
/// camera, lights and environment, or the light preset (or environment) framed on the hair;
/// turned by the orbit and moved by the preview's camera controls (`crate::preview_scene`).
pub fn preview_scene(settings: &PreviewSettings, hair: &PreviewHair) -> Result<Scene, String> {
    crate::preview_scene::SceneCache::default().scene(settings, hair.bounds, hair.groom.head)
}
