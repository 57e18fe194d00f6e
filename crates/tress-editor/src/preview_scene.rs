//! What the preview shows around the material: the scene (a scene file, a light preset, or a
//! preset's framing lit by an environment), the camera moves made on the preview image
//! (orbit, elevation, zoom, pan), and the cache that keeps a light change from reading and
//! sampling files again (an environment's file read and median cut cost more than a coarse
//! preview image).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};
use tress_render::envmap::{EnvMap, Environment, DEFAULT_ENV_LIGHTS};
use tress_render::Scene;

use crate::preview::PreviewSettings;

/// An environment map for the preview's environment picker.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum EnvSource {
    /// One of [`ASSET_ENVIRONMENTS`] (built into the editor), by name.
    Asset(String),
    /// A lat-long `.exr` or `.hdr` file (Environment → Open…).
    File(PathBuf),
}

impl EnvSource {
    /// What the picker shows for it.
    pub fn label(&self) -> String {
        match self {
            EnvSource::Asset(n) => n.clone(),
            EnvSource::File(p) => p
                .file_name()
                .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into()),
        }
    }
}

/// The environments of the repository's `assets/environments` folder, built into the editor so
/// the picker offers them wherever it runs: (name, Radiance `.hdr` bytes).
pub const ASSET_ENVIRONMENTS: [(&str, &[u8]); 2] = [
    (
        "studio",
        include_bytes!("../../../assets/environments/studio.hdr"),
    ),
    (
        "sky",
        include_bytes!("../../../assets/environments/sky.hdr"),
    ),
];

/// Most scenes and environment maps the cache keeps (the picker's few, plus a scene file or
/// two; a map of the largest allowed size would be gigabytes, the assets are 1.5 MB).
const KEPT: usize = 6;

/// The preview worker's parsed scene files and decoded environment maps, keyed by what they
/// were made from (a file also by its modification time and length, so an edited file is read
/// again).
#[derive(Default)]
pub struct SceneCache {
    scenes: Vec<(String, Scene)>,
    maps: HashMap<String, Arc<EnvMap>>,
    /// Files read and maps decoded so far (the tests check a light change reads nothing).
    pub loads: usize,
}

fn file_stamp(p: &Path) -> String {
    let m = std::fs::metadata(p).ok();
    format!(
        "{}|{:?}|{:?}",
        p.display(),
        m.as_ref().and_then(|m| m.modified().ok()),
        m.map(|m| m.len())
    )
}

impl SceneCache {
    /// The decoded map of `src`; `Err` names the file.
    pub fn map(&mut self, src: &EnvSource) -> Result<Arc<EnvMap>, String> {
        let key = match src {
            EnvSource::Asset(n) => format!("asset:{n}"),
            EnvSource::File(p) => file_stamp(p),
        };
        if let Some(m) = self.maps.get(&key) {
            return Ok(m.clone());
        }
        let map = match src {
            EnvSource::Asset(n) => {
                let (_, bytes) = ASSET_ENVIRONMENTS
                    .iter()
                    .find(|(name, _)| *name == n.as_str())
                    .ok_or_else(|| format!("no built-in environment `{n}`"))?;
                EnvMap::decode(bytes, "hdr").map_err(|e| format!("environment `{n}`: {e}"))?
            }
            EnvSource::File(p) => EnvMap::read(p).map_err(|e| format!("{}: {e}", p.display()))?,
        };
        self.loads += 1;
        if self.maps.len() >= KEPT {
            self.maps.clear();
        }
        let map = Arc::new(map);
        self.maps.insert(key, map.clone());
        Ok(map)
    }

    /// The scene of `settings` for hair framed by `bounds` with `head`, before the camera
    /// moves: the scene file (its own camera, lights, environment), or the light preset framed
    /// on the hair, its lights replaced by the environment's when one is picked. `Err` is the
    /// located error shown over the preview.
    pub fn base(
        &mut self,
        settings: &PreviewSettings,
        bounds: (Vec3, Vec3),
        head: Option<tress_render::Ellipsoid>,
    ) -> Result<Scene, String> {
        let key = format!(
            "{}|{}|{:?}|{:?}|{:?}",
            settings
                .scene_file
                .as_deref()
                .map_or_else(String::new, file_stamp),
            settings.light_preset,
            settings.environment,
            bounds,
            head
        );
        if let Some((_, s)) = self.scenes.iter().find(|(k, _)| *k == key) {
            return Ok(s.clone());
        }
        let scene = match &settings.scene_file {
            Some(p) => {
                let text = tress_io::read_text_bounded(p, tress_io::limits::SCENE_BYTES)
                    .map_err(|e| format!("{}: {e}", p.display()))?;
                self.loads += 1;
                Scene::from_json(&text, &p.display().to_string(), bounds, head)
                    .map_err(|e| e.to_string())?
            }
            None => {
                let mut s = Scene::framed(bounds, &settings.light_preset, head)
                    .ok_or_else(|| format!("unknown light preset `{}`", settings.light_preset))?;
                if let Some(src) = &settings.environment {
                    let map = self.map(src)?;
                    // An environment with no preset named lights the hair alone.
                    s.lights.clear();
                    s.set_environment(Some(Environment {
                        file: src.label(),
                        map,
                        intensity: 1.0,
                        rotation_deg: 0.0,
                        lights: DEFAULT_ENV_LIGHTS,
                        sampled: 0,
                        background: true,
                    }));
                }
                s
            }
        };
        if self.scenes.len() >= KEPT {
            self.scenes.remove(0);
        }
        self.scenes.push((key, scene.clone()));
        Ok(scene)
    }

    /// The scene the preview renders: [`Self::base`] with the environment turned by
    /// `env_rotation_deg` and the camera moves of `settings` ([`view`]).
    pub fn scene(
        &mut self,
        settings: &PreviewSettings,
        bounds: (Vec3, Vec3),
        head: Option<tress_render::Ellipsoid>,
    ) -> Result<Scene, String> {
        let base = self.base(settings, bounds, head)?;
        Ok(view(&base, settings))
    }
}

/// Clamp of the elevation, degrees: the view never looks straight down the up axis.
pub const MAX_ELEVATION_DEG: f32 = 80.0;
/// The zoom range (1 = framed on the hair; 2 = twice as close).
pub const ZOOM_RANGE: (f32, f32) = (0.25, 8.0);

/// `scene` seen as `settings` ask: its environment (and the lights sampled from it) turned by
/// `env_rotation_deg` about +y, then camera and lights orbited by `orbit_deg` together (a
/// preset keeps its look from every side), then the camera alone raised by `elevation_deg`,
/// moved closer by `zoom` and shifted by `pan` (fractions of the view's height at the target,
/// right and up). Elevation, zoom and pan keep the lights, so they keep the shadow maps.
pub fn view(scene: &Scene, settings: &PreviewSettings) -> Scene {
    let mut s = if settings.env_rotation_deg != 0.0 && scene.environment.is_some() {
        // Turning the rig and putting the camera back turns lights and map alone.
        let mut t = scene.orbit_rig(settings.env_rotation_deg);
        t.camera = scene.camera;
        t
    } else {
        scene.clone()
    };
    s = s.orbit_rig(settings.orbit_deg);
    let cam = &mut s.camera;
    let up = cam.up.try_normalize().unwrap_or(Vec3::Y);
    let mut back = cam.eye - cam.target;
    let right = up.cross(back).try_normalize().unwrap_or(Vec3::X);
    let elev = settings
        .elevation_deg
        .clamp(-MAX_ELEVATION_DEG, MAX_ELEVATION_DEG);
    if elev != 0.0 {
        back = Mat3::from_axis_angle(right, -elev.to_radians()) * back;
    }
    let zoom = settings.zoom.clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
    back /= zoom;
    let screen_up = back.cross(right).try_normalize().unwrap_or(up);
    let height = 2.0 * back.length() * (0.5 * cam.fov_y_deg).to_radians().tan();
    let shift = (right * -settings.pan[0] + screen_up * -settings.pan[1]) * height;
    cam.target += shift;
    cam.eye = cam.target + back;
    s
}
