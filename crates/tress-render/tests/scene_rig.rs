//! Turning the camera-and-lights rig keeps every light where it was relative to the view.

use glam::Vec3;
use tress_render::{light_preset, Camera, LightKind, Scene};

fn in_view(scene: &Scene, v: Vec3) -> Vec3 {
    // Coordinates of a direction in the camera's own frame (right, up, backward).
    let back = (scene.camera.eye - scene.camera.target).normalize();
    let right = scene.camera.up.cross(back).normalize();
    let up = back.cross(right);
    Vec3::new(v.dot(right), v.dot(up), v.dot(back))
}

#[test]
fn orbit_rig_turns_camera_and_lights_together() {
    let bounds = (Vec3::splat(-10.0), Vec3::splat(10.0));
    let scene = Scene {
        camera: Camera::framing(bounds),
        lights: light_preset("studio", bounds).unwrap(),
        background: Vec3::ZERO,
        head: None,
        head_color: tress_render::DEFAULT_HEAD_COLOR,
        environment: None,
    };
    let turned = scene.orbit_rig(150.0);
    assert!(
        (turned.camera.eye - scene.camera.eye).length() > 1.0,
        "the camera moved"
    );
    for (a, b) in scene.lights.iter().zip(&turned.lights) {
        let (va, vb) = match (a.kind, b.kind) {
            (LightKind::Directional { direction: x }, LightKind::Directional { direction: y }) => {
                (x, y)
            }
            (LightKind::Point { position: x }, LightKind::Point { position: y })
            | (LightKind::Spot { position: x, .. }, LightKind::Spot { position: y, .. }) => {
                (x - scene.camera.target, y - turned.camera.target)
            }
            _ => panic!("a light changed kind"),
        };
        let d = in_view(&scene, va) - in_view(&turned, vb);
        assert!(d.length() < 1e-3 * va.length().max(1.0), "{va:?} vs {vb:?}");
        assert_eq!(a.intensity, b.intensity);
    }
    let back = scene.orbit_rig(150.0).orbit_rig(-150.0);
    assert!((back.camera.eye - scene.camera.eye).length() < 1e-3);
}
