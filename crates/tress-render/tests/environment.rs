//! Environment lighting: a black environment but for a bright 3°-radius disc lights the hair
//! like a directional light of the same irradiance from the disc's center; the environment
//! shows behind the hair; scene files load it.

mod common;

use common::*;
use glam::Vec3;
use std::sync::Arc;
use tress_render::envmap::{texel_direction, EnvMap, Environment};
use tress_render::*;

fn disc_env(center: Vec3, radius_deg: f32, radiance: Vec3) -> EnvMap {
    let (w, h) = (1024u32, 512u32);
    let cos_r = radius_deg.to_radians().cos();
    let mut t = vec![Vec3::ZERO; (w * h) as usize];
    for r in 0..h {
        for c in 0..w {
            if texel_direction(c as f32, r as f32, w, h).dot(center) > cos_r {
                t[(r * w + c) as usize] = radiance;
            }
        }
    }
    EnvMap::from_texels(w, h, t).unwrap()
}

fn environment(map: EnvMap, lights: usize) -> Environment {
    Environment {
        file: "disc".into(),
        map: Arc::new(map),
        intensity: 1.0,
        rotation_deg: 0.0,
        lights,
        sampled: 0,
        background: false,
    }
}

fn correlation(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (
        a.iter().map(|&x| x as f64).sum::<f64>() / n,
        b.iter().map(|&x| x as f64).sum::<f64>() / n,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (&x, &y) in a.iter().zip(b) {
        let (dx, dy) = (x as f64 - ma, y as f64 - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

#[test]
fn a_bright_disc_lights_like_the_directional_light_of_equal_irradiance() {
    let (hair, head) = small_groom(3000);
    let m = example("blonde.json");
    let base = scene(&hair, head);
    let to_cam = (base.camera.eye - base.camera.target).normalize();
    let center = (to_cam + Vec3::new(0.4, 0.9, 0.0)).normalize();
    let radiance = Vec3::new(400.0, 380.0, 350.0);
    let r = 3.0f32.to_radians();
    // Irradiance of a disc of constant radiance at normal incidence: L·2π(1 − cos r).
    let irradiance = radiance * (2.0 * std::f32::consts::PI * (1.0 - r.cos()));
    let mut directional = base.clone();
    directional.background = Vec3::ZERO;
    directional.lights = vec![Light {
        kind: LightKind::Directional { direction: center },
        color: irradiance,
        intensity: 1.0,
    }];
    let mut env = directional.clone();
    env.lights.clear();
    env.set_environment(Some(environment(disc_env(center, 3.0, radiance), 8)));
    assert_eq!(env.lights.len(), 8);
    let a = render_with(&directional, &hair, &m, 128, 2, 0);
    let b = render_with(&env, &hair, &m, 128, 2, 0);
    let la: Vec<f32> = a.beauty.iter().map(|&c| lum(c)).collect();
    let lb: Vec<f32> = b.beauty.iter().map(|&c| lum(c)).collect();
    let (ma, mb) = (
        la.iter().sum::<f32>() / la.len() as f32,
        lb.iter().sum::<f32>() / lb.len() as f32,
    );
    assert!(ma > 0.01, "the hair is lit: {ma}");
    let rel = (mb / ma - 1.0).abs();
    let corr = correlation(&la, &lb);
    eprintln!("disc vs directional: mean luminance {mb} vs {ma} ({rel:.4}), correlation {corr:.4}");
    assert!(rel < 0.10, "mean luminance within 10%: {mb} vs {ma}");
    assert!(corr >= 0.9, "pixel correlation {corr}");
    // Replacing the environment drops its lights again.
    env.set_environment(None);
    assert!(env.lights.is_empty());
}

#[test]
fn the_environment_shows_behind_the_hair() {
    let (hair, head) = small_groom(500);
    let m = example("blonde.json");
    let mut s = scene(&hair, head);
    s.background = Vec3::ZERO;
    // A map whose radiance is its own direction's y (0 below the horizon): the background
    // follows the camera's rays.
    let (w, h) = (64u32, 32u32);
    let t = (0..h)
        .flat_map(|r| (0..w).map(move |c| (c, r)))
        .map(|(c, r)| Vec3::splat(texel_direction(c as f32, r as f32, w, h).y.max(0.0)))
        .collect();
    let mut e = environment(EnvMap::from_texels(w, h, t).unwrap(), 4);
    e.background = true;
    s.set_environment(Some(e));
    let a = render_with(&s, &hair, &m, 64, 1, 0);
    // The top row looks up more than the bottom row: brighter where no hair covers it.
    let row_mean = |y: usize| {
        let mut sum = 0.0;
        let mut n = 0;
        for x in 0..64 {
            let i = y * 64 + x;
            if a.alpha[i] < 0.01 {
                sum += lum(a.beauty[i]);
                n += 1;
            }
        }
        sum / n.max(1) as f32
    };
    assert!(
        row_mean(0) > row_mean(63) + 0.01,
        "{} vs {}",
        row_mean(0),
        row_mean(63)
    );
    // Deterministic at any thread count.
    let b = render_with(&s, &hair, &m, 64, 1, 1);
    assert_eq!(a.beauty, b.beauty);
}

#[test]
fn scene_files_load_an_environment_with_a_located_error_for_bad_ones() {
    let dir = std::env::temp_dir().join(format!("tress-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A tiny .hdr (Radiance RGBE, flat scanlines) written by hand: 8x4, all (1, 0.5, 0.25).
    let mut f = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n".to_vec();
    for _ in 0..32 {
        f.extend_from_slice(&[128, 64, 32, 129]);
    }
    std::fs::write(dir.join("env.hdr"), &f).unwrap();
    let bounds = (Vec3::splat(-1.0), Vec3::splat(1.0));
    let scene_path = dir.join("s.json");
    let load = |text: &str| Scene::from_json(text, &scene_path.display().to_string(), bounds, None);
    let s = load(r#"{"environment": {"file": "env.hdr", "intensity": 2, "lights": 4}, "background": "environment"}"#)
        .unwrap();
    let e = s.environment.as_ref().unwrap();
    assert_eq!((e.map.width, e.map.height), (8, 4));
    assert!(
        (e.map.texels[0] - Vec3::new(1.0, 0.5, 0.25))
            .abs()
            .max_element()
            < 1e-6
    );
    assert_eq!(s.lights.len(), 4, "an environment alone is the only light");
    assert!(e.background);
    // Total irradiance of a constant sky: 4π L · intensity.
    let total: f32 = s.lights.iter().map(|l| l.color.x * l.intensity).sum();
    assert!(
        (total / (4.0 * std::f32::consts::PI * 2.0) - 1.0).abs() < 0.02,
        "{total}"
    );
    // Saving and loading again gives the same scene (the sampled lights are not saved twice).
    let again = load(&s.to_json_pretty()).unwrap();
    assert_eq!(again.lights, s.lights);
    let with_preset = load(r#"{"environment": {"file": "env.hdr"}, "preset": "key"}"#).unwrap();
    assert_eq!(with_preset.lights.len(), 1 + 8);
    for (text, want) in [
        (r#"{"environment": {"file": "none.hdr"}}"#, "none.hdr"),
        (
            r#"{"background": "environment"}"#,
            "needs an \"environment\"",
        ),
        (
            r#"{"environment": {"file": "env.hdr", "lights": 0}}"#,
            "lights 0",
        ),
        (r#"{"environment": {"file": "s.json"}}"#, ".exr or .hdr"),
        (r#"{"background": "sky"}"#, "expected [r, g, b]"),
    ] {
        let e = load(text).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("s.json"), "{text}: {e}");
    }
    std::fs::write(dir.join("bad.hdr"), b"#?RADIANCE\n\n-Y 4 +X 6\n").unwrap();
    let e = load(r#"{"environment": {"file": "bad.hdr"}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.hdr"), "{e}");
}
