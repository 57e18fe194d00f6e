//! Environment-light benchmarks for `tress bench environment`: the editor preview after a
//! light change and the final frame, each beside its three-light twin in the same run.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;

use crate::bench::{prepare, Prepared, FINAL, PREVIEW};
use crate::envmap::{texel_direction, EnvMap, Environment, DEFAULT_ENV_LIGHTS};
use crate::{render, PreviewSession, RenderError};

/// A studio-like environment made in code (so the benchmark needs no file): grey surround,
/// floor, a soft key over the camera, a fill and a rim, 256×128.
pub fn bench_environment(camera_dir: Vec3) -> Environment {
    let (w, h) = (256u32, 128u32);
    let side = camera_dir.cross(Vec3::Y).normalize();
    let sources = [
        (
            (camera_dir + 0.5 * side + Vec3::new(0.0, 0.9, 0.0)).normalize(),
            15.0f32,
            8.0f32,
        ),
        (
            (-camera_dir - 0.6 * side + Vec3::new(0.0, 0.7, 0.0)).normalize(),
            10.0,
            8.0,
        ),
        ((camera_dir - 1.2 * side).normalize(), 20.0, 1.0),
    ];
    let mut t = Vec::with_capacity((w * h) as usize);
    for r in 0..h {
        for c in 0..w {
            let d = texel_direction(c as f32, r as f32, w, h);
            let mut l = if d.y < 0.0 { 0.09 } else { 0.06 };
            for (axis, radius, radiance) in sources {
                if d.dot(axis) > radius.to_radians().cos() {
                    l += radiance;
                }
            }
            t.push(Vec3::splat(l));
        }
    }
    Environment {
        file: "bench studio".into(),
        map: Arc::new(EnvMap::from_texels(w, h, t).expect("valid map")),
        intensity: 1.0,
        rotation_deg: 0.0,
        lights: DEFAULT_ENV_LIGHTS,
        sampled: 0,
        background: true,
    }
}

/// The workload lit by the bench environment alone.
pub fn with_environment(p: &Prepared) -> crate::Scene {
    let mut s = p.scene.clone();
    let to_cam = (s.camera.eye - s.camera.target).normalize();
    s.lights.clear();
    s.set_environment(Some(bench_environment(to_cam)));
    s
}

/// Wall times of a preview session's first image, first full-size image and last image after
/// the lights changed (the session warm: same strands, material and camera), medians of
/// `repeats`; `light_ladder` as [`PreviewSession::set_light_ladder`].
pub fn preview_after_light_change(
    p: &Prepared,
    scene: &crate::Scene,
    repeats: usize,
    light_ladder: bool,
) -> Result<[Duration; 3], RenderError> {
    let mut session = PreviewSession::new();
    session.set_light_ladder(light_ladder);
    let cancel = AtomicBool::new(false);
    let mut s = scene.clone();
    session.render(
        &s,
        &p.groom.strands,
        &p.material,
        &p.settings,
        &cancel,
        &mut |_, _| {},
    )?;
    let mut times: [Vec<Duration>; 3] = Default::default();
    for k in 0..repeats {
        // A light change: the environment turns (its lights and their shadow maps with it);
        // three-light scenes turn their lights the same way.
        s = scene.orbit_rig(7.0 * (k + 1) as f32);
        s.camera = scene.camera;
        let t0 = Instant::now();
        let (mut first, mut full) = (None, None);
        let width = p.settings.width;
        session.render(
            &s,
            &p.groom.strands,
            &p.material,
            &p.settings,
            &cancel,
            &mut |img, _| {
                first.get_or_insert(t0.elapsed());
                if img.width == width {
                    full.get_or_insert(t0.elapsed());
                }
            },
        )?;
        let last = t0.elapsed();
        times[0].push(first.unwrap_or(last));
        times[1].push(full.unwrap_or(last));
        times[2].push(last);
    }
    Ok(times.map(|mut v| {
        v.sort();
        v[v.len() / 2]
    }))
}

/// The report of `tress bench environment`: preview (256², 10k strands) after a light change
/// with the environment (target ≤ 300 ms) and with three lights, and the final frame
/// (1024², 100k strands) with the environment and with three lights (target ≤ 2×).
pub fn env_report(repeats: usize) -> Result<String, RenderError> {
    let repeats = repeats.max(1);
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let preview = prepare(&crate::bench::Workload {
        lights: 3,
        ..PREVIEW
    });
    let env_scene = with_environment(&preview);
    let t_before = preview_after_light_change(&preview, &env_scene, repeats, false)?;
    let t_env = preview_after_light_change(&preview, &env_scene, repeats, true)?;
    let t_three = preview_after_light_change(&preview, &preview.scene, repeats, true)?;
    let fin = prepare(&FINAL);
    let fin_env = with_environment(&fin);
    let time = |scene: &crate::Scene| -> Result<Duration, RenderError> {
        let t0 = Instant::now();
        render(
            scene,
            &fin.groom.strands,
            &fin.material,
            &fin.settings,
            &|_| {},
            &AtomicBool::new(false),
        )?;
        Ok(t0.elapsed())
    };
    let f_three = time(&fin.scene)?;
    let f_env = time(&fin_env)?;
    let steps = |t: [Duration; 3]| {
        format!(
            "first image {:.1} ms, first 256² {:.1} ms, final {:.1} ms",
            ms(t[0]),
            ms(t[1]),
            ms(t[2])
        )
    };
    Ok(format!(
        "environment ({} directional lights by median cut, each with its deep opacity map)\n\
         preview 256² 10k×16 after a light change (medians of {repeats}; target 300 ms):\n\
         \x20 environment: {}\n\
         \x20 environment, before (coarse maps at full resolution): {}\n\
         \x20 three lights: {}\n\
         {}: {:.2} s with three lights, {:.2} s with the environment: {:.2}x (target <= 2x)\n",
        env_scene.lights.len(),
        steps(t_env),
        steps(t_before),
        steps(t_three),
        FINAL.name,
        f_three.as_secs_f64(),
        f_env.as_secs_f64(),
        f_env.as_secs_f64() / f_three.as_secs_f64()
    ))
}
