//! The scene: camera, lights, background and the head occluder, plus its JSON file format
//! (documented in `SCENE.md`).

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};
use tress_shading::Rgb;

use crate::ext::Ellipsoid;

/// A pinhole camera looking from `eye` at `target`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Position of the eye (scene units).
    pub eye: Vec3,
    /// The point looked at (the orbit center).
    pub target: Vec3,
    /// Approximate up direction (made orthogonal to the view direction).
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov_y_deg: f32,
}

fn default_up() -> Vec3 {
    Vec3::Y
}
fn default_fov() -> f32 {
    DEFAULT_FOV_Y_DEG
}

/// Field of view of framed cameras, degrees.
pub const DEFAULT_FOV_Y_DEG: f32 = 30.0;

impl Camera {
    /// The camera turned by `angle_deg` about the `up` axis through `target` (for turntables;
    /// positive turns counter-clockwise seen from above).
    pub fn orbit(&self, angle_deg: f32) -> Camera {
        let axis = self.up.try_normalize().unwrap_or(Vec3::Y);
        let rot = Mat3::from_axis_angle(axis, angle_deg.to_radians());
        Camera {
            eye: self.target + rot * (self.eye - self.target),
            ..*self
        }
    }

    /// A camera in front of the bounds (on +z, looking down −z, y up) that fits their bounding
    /// sphere in the view.
    pub fn framing(bounds: (Vec3, Vec3)) -> Camera {
        let (lo, hi) = sane_bounds(bounds);
        let center = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-3);
        let half = (0.5 * DEFAULT_FOV_Y_DEG).to_radians();
        // The bounding sphere overestimates a groom; 1.05 frames the hair snugly.
        let dist = 1.05 * radius / half.sin();
        Camera {
            eye: center + Vec3::new(0.0, 0.0, dist),
            target: center,
            up: Vec3::Y,
            fov_y_deg: DEFAULT_FOV_Y_DEG,
        }
    }

    /// Checks the camera can form an image.
    pub fn validate(&self) -> Result<(), String> {
        for (n, v) in [("eye", self.eye), ("target", self.target), ("up", self.up)] {
            if !v.is_finite() {
                return Err(format!("camera.{n} must be finite, got {v:?}"));
            }
        }
        let f = self.target - self.eye;
        if f.length() < 1e-6 {
            return Err("camera.eye and camera.target must differ".into());
        }
        if f.normalize().cross(self.up).length() < 1e-4 {
            return Err("camera.up must not be parallel to the view direction".into());
        }
        if !(self.fov_y_deg > 0.1 && self.fov_y_deg < 170.0) {
            return Err(format!(
                "camera.fov_y_deg must be in (0.1, 170) degrees, got {}",
                self.fov_y_deg
            ));
        }
        Ok(())
    }
}

/// Bounds for framing a groom: per axis the 0.5th to 99.5th percentile of the points (so a
/// few stray hairs do not shrink the subject), joined with the head's box.
pub fn framing_bounds(
    hair: &crate::ext::StrandSet,
    head: Option<&crate::ext::Ellipsoid>,
) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    let n = hair.points.len();
    if n > 0 {
        // A deterministic subsample keeps this cheap on millions of points.
        let stride = (n / 65536).max(1);
        let mut axis: Vec<f32> = Vec::with_capacity(n / stride + 1);
        for a in 0..3 {
            axis.clear();
            axis.extend(
                hair.points
                    .iter()
                    .step_by(stride)
                    .map(|p| p[a])
                    .filter(|v| v.is_finite()),
            );
            if axis.is_empty() {
                continue;
            }
            axis.sort_by(f32::total_cmp);
            let m = axis.len() - 1;
            lo[a] = axis[m * 5 / 1000];
            hi[a] = axis[m - m * 5 / 1000];
        }
    }
    if let Some(h) = head {
        lo = lo.min(h.center - h.radii);
        hi = hi.max(h.center + h.radii);
    }
    sane_bounds((lo, hi))
}

/// Bounds with NaN/inverted boxes replaced by a unit box at the origin.
pub(crate) fn sane_bounds(b: (Vec3, Vec3)) -> (Vec3, Vec3) {
    if b.0.is_finite() && b.1.is_finite() && b.0.cmple(b.1).all() {
        b
    } else {
        (Vec3::splat(-1.0), Vec3::splat(1.0))
    }
}

/// What shape of light, and where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// A light at infinity; `direction` points toward the light.
    Directional {
        /// Direction toward the light (need not be normalized).
        direction: Vec3,
    },
    /// A point light; intensity falls off with the squared distance.
    Point {
        /// Position of the light.
        position: Vec3,
    },
    /// A spot light at `position` shining along `direction` within `cone_deg` (half angle).
    Spot {
        /// Position of the light.
        position: Vec3,
        /// Direction the spot shines toward.
        direction: Vec3,
        /// Half angle of the cone, degrees (the edge softens over its outer tenth).
        cone_deg: f32,
    },
}

/// One light: its kind, linear color and intensity. A directional light gives irradiance
/// `color·intensity` at normal incidence; point and spot lights `color·intensity/d²`.
/// In a scene file: `{"type": "directional"|"point"|"spot", ...}` (see `SCENE.md`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LightSpec", into = "LightSpec")]
pub struct Light {
    /// Shape and placement.
    pub kind: LightKind,
    /// Linear RGB color.
    pub color: Rgb,
    /// Scalar intensity.
    pub intensity: f32,
}

#[derive(Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum LightType {
    Directional,
    Point,
    Spot,
}

#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LightSpec {
    #[serde(rename = "type")]
    ty: LightType,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    direction: Option<Vec3>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    position: Option<Vec3>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cone_deg: Option<f32>,
    #[serde(default = "white")]
    color: Rgb,
    #[serde(default = "one")]
    intensity: f32,
}

impl TryFrom<LightSpec> for Light {
    type Error = String;
    fn try_from(s: LightSpec) -> Result<Light, String> {
        let need = |v: Option<Vec3>, f: &str| {
            v.ok_or_else(|| format!("a {} light needs \"{f}\"", type_name(s.ty)))
        };
        let unwanted = |present: bool, f: &str| {
            if present {
                Err(format!("a {} light has no \"{f}\"", type_name(s.ty)))
            } else {
                Ok(())
            }
        };
        let kind = match s.ty {
            LightType::Directional => {
                unwanted(s.position.is_some(), "position")?;
                unwanted(s.cone_deg.is_some(), "cone_deg")?;
                LightKind::Directional {
                    direction: need(s.direction, "direction")?,
                }
            }
            LightType::Point => {
                unwanted(s.direction.is_some(), "direction")?;
                unwanted(s.cone_deg.is_some(), "cone_deg")?;
                LightKind::Point {
                    position: need(s.position, "position")?,
                }
            }
            LightType::Spot => LightKind::Spot {
                position: need(s.position, "position")?,
                direction: need(s.direction, "direction")?,
                cone_deg: s.cone_deg.ok_or("a spot light needs \"cone_deg\"")?,
            },
        };
        Ok(Light {
            kind,
            color: s.color,
            intensity: s.intensity,
        })
    }
}

fn type_name(t: LightType) -> &'static str {
    match t {
        LightType::Directional => "directional",
        LightType::Point => "point",
        LightType::Spot => "spot",
    }
}

impl From<Light> for LightSpec {
    fn from(l: Light) -> LightSpec {
        let (ty, direction, position, cone_deg) = match l.kind {
            LightKind::Directional { direction } => {
                (LightType::Directional, Some(direction), None, None)
            }
            LightKind::Point { position } => (LightType::Point, None, Some(position), None),
            LightKind::Spot {
                position,
                direction,
                cone_deg,
            } => (
                LightType::Spot,
                Some(direction),
                Some(position),
                Some(cone_deg),
            ),
        };
        LightSpec {
            ty,
            direction,
            position,
            cone_deg,
            color: l.color,
            intensity: l.intensity,
        }
    }
}

fn white() -> Rgb {
    Rgb::ONE
}
fn one() -> f32 {
    1.0
}

/// A light arriving at a point: direction toward the light, distance, radiance scale.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Incident {
    pub wi: Vec3,
    pub dist: f32,
    pub irradiance: Rgb,
}

impl Light {
    /// Direction toward the light, distance and irradiance at `p` (zero outside a spot).
    pub(crate) fn incident(&self, p: Vec3) -> Incident {
        let scale = self.color * self.intensity;
        match self.kind {
            LightKind::Directional { direction } => Incident {
                wi: direction.normalize_or(Vec3::Y),
                dist: f32::INFINITY,
                irradiance: scale,
            },
            LightKind::Point { position } => {
                let d = position - p;
                let l = d.length().max(1e-4);
                Incident {
                    wi: d / l,
                    dist: l,
                    irradiance: scale / (l * l),
                }
            }
            LightKind::Spot {
                position,
                direction,
                cone_deg,
            } => {
                let d = position - p;
                let l = d.length().max(1e-4);
                let wi = d / l;
                let axis = direction.normalize_or(-Vec3::Y);
                let cos_a = (-wi).dot(axis);
                let outer = cone_deg.clamp(0.1, 89.0).to_radians().cos();
                let inner = (0.9 * cone_deg.clamp(0.1, 89.0)).to_radians().cos();
                let k = smoothstep(outer, inner, cos_a);
                Incident {
                    wi,
                    dist: l,
                    irradiance: scale * (k / (l * l)),
                }
            }
        }
    }

    /// Checks the light's numbers.
    pub fn validate(&self, at: &str) -> Result<(), String> {
        let bad =
            |f: &str, v: &dyn std::fmt::Debug| Err(format!("{at}.{f} must be finite, got {v:?}"));
        match self.kind {
            LightKind::Directional { direction } => {
                if !direction.is_finite() || direction.length() < 1e-6 {
                    return Err(format!(
                        "{at}.direction must be a finite non-zero vector, got {direction:?}"
                    ));
                }
            }
            LightKind::Point { position } => {
                if !position.is_finite() {
                    return bad("position", &position);
                }
            }
            LightKind::Spot {
                position,
                direction,
                cone_deg,
            } => {
                if !position.is_finite() {
                    return bad("position", &position);
                }
                if !direction.is_finite() || direction.length() < 1e-6 {
                    return Err(format!(
                        "{at}.direction must be a finite non-zero vector, got {direction:?}"
                    ));
                }
                if !(cone_deg > 0.0 && cone_deg < 90.0) {
                    return Err(format!(
                        "{at}.cone_deg must be in (0, 90) degrees, got {cone_deg}"
                    ));
                }
            }
        }
        if !self.color.is_finite() || self.color.min_element() < 0.0 {
            return Err(format!(
                "{at}.color must be finite and not negative, got {:?}",
                self.color
            ));
        }
        if !self.intensity.is_finite() || self.intensity < 0.0 {
            return Err(format!(
                "{at}.intensity must be finite and not negative, got {}",
                self.intensity
            ));
        }
        Ok(())
    }
}

pub(crate) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Names accepted by [`light_preset`].
pub const LIGHT_PRESETS: [&str; 5] = ["key", "rim", "back", "three_point", "studio"];

/// A named light rig placed around `bounds` (camera on +z, y up, as [`Camera::framing`]):
/// `key` (one warm light upper front right), `rim` (one light behind and to the side),
/// `back` (one light straight behind, slightly above), `three_point` (key, cool fill, rim),
/// `studio` (spot key, point fill, spot back light). `None` for an unknown name.
pub fn light_preset(name: &str, bounds: (Vec3, Vec3)) -> Option<Vec<Light>> {
    let (lo, hi) = sane_bounds(bounds);
    let c = 0.5 * (lo + hi);
    let r = (0.5 * (hi - lo).length()).max(1e-3);
    let dir = |x: f32, y: f32, z: f32, color: Rgb, intensity: f32| Light {
        kind: LightKind::Directional {
            direction: Vec3::new(x, y, z).normalize(),
        },
        color,
        intensity,
    };
    let warm = Rgb::new(1.0, 0.95, 0.88);
    let cool = Rgb::new(0.8, 0.88, 1.0);
    let key = dir(0.9, 1.0, 1.4, warm, 3.0);
    let lights = match name {
        "key" => vec![key],
        "rim" => vec![dir(-1.1, 0.7, -1.0, Rgb::ONE, 3.5)],
        "back" => vec![dir(0.0, 0.35, -1.0, Rgb::ONE, 3.5)],
        "three_point" => vec![
            key,
            dir(-1.3, 0.2, 0.9, cool, 0.9),
            dir(-0.7, 1.0, -1.2, Rgb::ONE, 3.0),
        ],
        "studio" => {
            // Point and spot intensities are given as irradiance at the center times d².
            let spot = |offset: Vec3, cone: f32, color: Rgb, e: f32| {
                let position = c + offset * r;
                Light {
                    kind: LightKind::Spot {
                        position,
                        direction: c - position,
                        cone_deg: cone,
                    },
                    color,
                    intensity: e * (offset * r).length_squared(),
                }
            };
            let fill_pos = c + Vec3::new(-2.5, 0.3, 2.0) * r;
            vec![
                spot(Vec3::new(1.8, 2.2, 2.8), 35.0, warm, 3.0),
                Light {
                    kind: LightKind::Point { position: fill_pos },
                    color: cool,
                    intensity: 0.8 * (fill_pos - c).length_squared(),
                },
                spot(Vec3::new(0.3, 2.0, -3.0), 35.0, Rgb::ONE, 3.0),
            ]
        }
        _ => return None,
    };
    Some(lights)
}

/// Everything but the hair and its material: what the renderer looks through and lights with.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// The lights.
    pub lights: Vec<Light>,
    /// Linear RGB background seen where nothing covers a pixel.
    pub background: Rgb,
    /// The head occluder, rendered as an opaque diffuse surface that casts shadows.
    pub head: Option<Ellipsoid>,
    /// Diffuse albedo of the head, linear RGB (the scene file's `head.color`).
    pub head_color: Rgb,
    /// The environment light, if any: its sampled directional lights are the last
    /// `environment.sampled` entries of `lights` (see [`Scene::set_environment`]).
    pub environment: Option<crate::envmap::Environment>,
}

/// Diffuse albedo of the head when the scene names none: a neutral 0.5 grey (linear), the
/// albedo the ground-truth references give their heads.
pub const DEFAULT_HEAD_COLOR: Rgb = Rgb::splat(0.5);

/// Default background, linear.
pub const DEFAULT_BACKGROUND: Rgb = Rgb::new(0.02, 0.02, 0.025);

impl Scene {
    /// A default scene for hair with these bounds: framed camera, the `preset` rig, dark
    /// background, the given head.
    pub fn framed(bounds: (Vec3, Vec3), preset: &str, head: Option<Ellipsoid>) -> Option<Scene> {
        Some(Scene {
            camera: Camera::framing(bounds),
            lights: light_preset(preset, bounds)?,
            background: DEFAULT_BACKGROUND,
            head,
            head_color: DEFAULT_HEAD_COLOR,
            environment: None,
        })
    }

    /// Replaces the environment light (None removes it): drops the previous environment's
    /// sampled lights from `lights` and appends the new one's.
    pub fn set_environment(&mut self, env: Option<crate::envmap::Environment>) {
        if let Some(old) = &self.environment {
            let keep = self.lights.len().saturating_sub(old.sampled);
            self.lights.truncate(keep);
        }
        self.environment = env.map(|mut e| {
            let lights = e.sample_lights();
            e.sampled = lights.len();
            self.lights.extend(lights);
            e
        });
    }

    /// The scene seen from `angle_deg` further around the camera's up axis: the camera and every
    /// light turn together about the camera target, so the lighting keeps its place relative to
    /// the view (a turntable, by contrast, orbits the camera alone).
    pub fn orbit_rig(&self, angle_deg: f32) -> Scene {
        let axis = self.camera.up.try_normalize().unwrap_or(Vec3::Y);
        let rot = Mat3::from_axis_angle(axis, angle_deg.to_radians());
        let pivot = self.camera.target;
        let lights = self
            .lights
            .iter()
            .map(|l| Light {
                kind: match l.kind {
                    LightKind::Directional { direction } => LightKind::Directional {
                        direction: rot * direction,
                    },
                    LightKind::Point { position } => LightKind::Point {
                        position: pivot + rot * (position - pivot),
                    },
                    LightKind::Spot {
                        position,
                        direction,
                        cone_deg,
                    } => LightKind::Spot {
                        position: pivot + rot * (position - pivot),
                        direction: rot * direction,
                        cone_deg,
                    },
                },
                ..*l
            })
            .collect();
        // The environment turns with its lights (about +y: exact for the usual y-up camera).
        let environment = self.environment.clone().map(|mut e| {
            e.rotation_deg += angle_deg * axis.y.signum();
            e
        });
        Scene {
            camera: self.camera.orbit(angle_deg),
            lights,
            environment,
            ..self.clone()
        }
    }

    /// Checks every number of the scene, naming the offending field.
    pub fn validate(&self) -> Result<(), String> {
        self.camera.validate()?;
        for (i, l) in self.lights.iter().enumerate() {
            l.validate(&format!("lights[{i}]"))?;
        }
        if !self.background.is_finite() || self.background.min_element() < 0.0 {
            return Err(format!(
                "background must be finite and not negative, got {:?}",
                self.background
            ));
        }
        if let Some(h) = &self.head {
            if !h.center.is_finite() || !h.radii.is_finite() || h.radii.min_element() <= 0.0 {
                return Err(format!(
                    "head must have a finite center and positive radii, got {h:?}"
                ));
            }
        }
        if !self.head_color.is_finite() || self.head_color.min_element() < 0.0 {
            return Err(format!(
                "head.color must be finite and not negative, got {:?}",
                self.head_color
            ));
        }
        self.check_magnitudes()
    }

    /// Parses a scene file (see `SCENE.md`). Missing parts come from `bounds` (framing camera,
    /// `three_point` lights) and `default_head`; `origin` names the file in errors, which carry
    /// the line and column.
    pub fn from_json(
        text: &str,
        origin: &str,
        bounds: (Vec3, Vec3),
        default_head: Option<Ellipsoid>,
    ) -> Result<Scene, SceneError> {
        let spec: SceneFile = serde_json::from_str(text).map_err(|e| SceneError {
            origin: origin.to_string(),
            line: Some(e.line()),
            column: Some(e.column()),
            message: e.to_string(),
        })?;
        let err = |message: String| SceneError {
            origin: origin.to_string(),
            line: None,
            column: None,
            message,
        };
        let mut camera = spec.camera.unwrap_or_else(|| Camera::framing(bounds));
        if let Some(a) = spec.orbit_deg {
            camera = camera.orbit(a);
        }
        let environment = match &spec.environment {
            None => None,
            Some(e) => Some(
                e.load(origin)
                    .map_err(|m| err(format!("environment: {m}")))?,
            ),
        };
        let show_env = match &spec.background {
            Some(BackgroundSpec::Named(n)) if n == "environment" => {
                if environment.is_none() {
                    return Err(err(
                        "background \"environment\" needs an \"environment\" in the scene".into(),
                    ));
                }
                true
            }
            Some(BackgroundSpec::Named(n)) => {
                return Err(err(format!(
                    "background {n:?}: expected [r, g, b] or \"environment\""
                )))
            }
            _ => false,
        };
        let mut lights = match &spec.preset {
            Some(p) => light_preset(p, bounds).ok_or_else(|| {
                err(format!(
                    "preset: unknown light preset {p:?} (expected one of {LIGHT_PRESETS:?})"
                ))
            })?,
            None => Vec::new(),
        };
        lights.extend(spec.lights.iter().flatten().copied());
        // `"lights": []` means no lights, and an environment with neither preset nor lights
        // is the only light; only a scene naming none of them gets the default rig.
        if spec.preset.is_none() && spec.lights.is_none() && environment.is_none() {
            lights = light_preset("three_point", bounds).expect("preset exists");
        }
        let (head, head_color) = match spec.head {
            HeadSpec::Default => (default_head, None),
            HeadSpec::None => (None, None),
            HeadSpec::Given(h) => {
                let ellipsoid = match (h.center, h.radii) {
                    (Some(center), Some(radii)) => Some(Ellipsoid { center, radii }),
                    (None, None) => default_head,
                    _ => {
                        return Err(err(
                            "head: give both center and radii, or neither (the groom's head)"
                                .to_string(),
                        ))
                    }
                };
                (ellipsoid, h.color)
            }
        };
        let mut scene = Scene {
            camera,
            lights,
            background: match spec.background {
                Some(BackgroundSpec::Color(c)) => c,
                Some(BackgroundSpec::Named(_)) => Rgb::ZERO,
                None => DEFAULT_BACKGROUND,
            },
            head,
            head_color: head_color.unwrap_or(DEFAULT_HEAD_COLOR),
            environment: None,
        };
        scene.set_environment(environment.map(|mut e| {
            e.background = show_env;
            e
        }));
        scene.validate().map_err(err)?;
        Ok(scene)
    }

    /// The scene as a JSON scene file (every part explicit).
    pub fn to_json_pretty(&self) -> String {
        let own = self.lights.len() - self.environment.as_ref().map_or(0, |e| e.sampled);
        let spec = SceneFile {
            camera: Some(self.camera),
            orbit_deg: None,
            preset: None,
            lights: Some(self.lights[..own].to_vec()),
            environment: self.environment.as_ref().map(EnvironmentSpec::of),
            background: Some(match &self.environment {
                Some(e) if e.background => BackgroundSpec::Named("environment".into()),
                _ => BackgroundSpec::Color(self.background),
            }),
            head: match self.head {
                Some(e) => HeadSpec::Given(HeadObject {
                    center: Some(e.center),
                    radii: Some(e.radii),
                    color: Some(self.head_color),
                }),
                None => HeadSpec::None,
            },
        };
        serde_json::to_string_pretty(&spec).expect("scene serializes")
    }
}

/// A scene file that could not be read: where and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// The file (or other origin) of the text.
    pub origin: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{}:{l}:{c}: {}", self.origin, self.message),
            _ => write!(f, "{}: {}", self.origin, self.message),
        }
    }
}

impl std::error::Error for SceneError {}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    camera: Option<Camera>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    orbit_deg: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    preset: Option<String>,
    #[serde(default)]
    lights: Option<Vec<Light>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    environment: Option<EnvironmentSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    background: Option<BackgroundSpec>,
    #[serde(default)]
    head: HeadSpec,
}

/// `"background"`: a linear RGB color, or `"environment"` (the environment map behind the hair).
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum BackgroundSpec {
    Color(Rgb),
    Named(String),
}

/// `"environment"`: a lat-long map file (relative to the scene file), its radiance scale, its
/// turn about +y and how many directional lights it is sampled into.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentSpec {
    file: String,
    #[serde(default = "one")]
    intensity: f32,
    #[serde(default)]
    rotation_deg: f32,
    #[serde(default = "default_env_lights")]
    lights: usize,
}

fn default_env_lights() -> usize {
    crate::envmap::DEFAULT_ENV_LIGHTS
}

impl EnvironmentSpec {
    fn of(e: &crate::envmap::Environment) -> EnvironmentSpec {
        EnvironmentSpec {
            file: e.file.clone(),
            intensity: e.intensity,
            rotation_deg: e.rotation_deg,
            lights: e.lights,
        }
    }

    /// Reads the map, the file resolved against the scene file's folder (`origin`).
    fn load(&self, origin: &str) -> Result<crate::envmap::Environment, String> {
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(format!(
                "intensity {} must be finite and ≥ 0",
                self.intensity
            ));
        }
        if !self.rotation_deg.is_finite() {
            return Err(format!("rotation_deg {} is not finite", self.rotation_deg));
        }
        if !(1..=64).contains(&self.lights) {
            return Err(format!("lights {} must be 1..64", self.lights));
        }
        let given = std::path::Path::new(&self.file);
        let path = match std::path::Path::new(origin).parent() {
            Some(dir) if given.is_relative() => dir.join(given),
            _ => given.to_path_buf(),
        };
        let map =
            crate::envmap::EnvMap::read(&path).map_err(|m| format!("{}: {m}", path.display()))?;
        Ok(crate::envmap::Environment {
            file: path.to_string_lossy().into_owned(),
            map: std::sync::Arc::new(map),
            intensity: self.intensity,
            rotation_deg: self.rotation_deg,
            lights: self.lights,
            sampled: 0,
            background: false,
        })
    }
}

/// `"head"`: absent = the groom's head, `null` or `false` = none, an object = this ellipsoid
/// (or, without `center` and `radii`, the groom's) with an optional `color`.
#[derive(Default)]
enum HeadSpec {
    #[default]
    Default,
    None,
    Given(HeadObject),
}

/// The object form of `"head"`.
#[derive(Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeadObject {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    center: Option<Vec3>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radii: Option<Vec3>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    color: Option<Rgb>,
}

impl Serialize for HeadSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            HeadSpec::Given(e) => e.serialize(s),
            _ => s.serialize_none(),
        }
    }
}

impl<'de> Deserialize<'de> for HeadSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Flag(bool),
            Given(HeadObject),
        }
        match Option::<Raw>::deserialize(d)? {
            None | Some(Raw::Flag(false)) => Ok(HeadSpec::None),
            Some(Raw::Flag(true)) => Ok(HeadSpec::Default),
            Some(Raw::Given(e)) => Ok(HeadSpec::Given(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_keeps_distance_and_quarter_turn_moves_to_the_side() {
        let c = Camera::framing((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let o = c.orbit(90.0);
        assert!(((o.eye - o.target).length() - (c.eye - c.target).length()).abs() < 1e-4);
        assert!(o.eye.x > 0.9 * (c.eye - c.target).length(), "{:?}", o.eye);
        let back = c.orbit(360.0);
        assert!((back.eye - c.eye).length() < 1e-3);
    }

    #[test]
    fn framing_fits_the_bounding_sphere_corners() {
        let b = (Vec3::new(-8.0, -20.0, -9.0), Vec3::new(8.0, 12.0, 9.0));
        let c = Camera::framing(b);
        let half = (0.5 * c.fov_y_deg).to_radians().tan();
        let f = (c.target - c.eye).normalize();
        for corner in [b.0, b.1, Vec3::new(b.0.x, b.1.y, b.1.z)] {
            let d = corner - c.eye;
            let z = d.dot(f);
            assert!(z > 0.0);
            assert!(
                (d.y / z).abs() < half * 1.01,
                "corner {corner:?} out of view"
            );
        }
    }

    #[test]
    fn every_preset_is_valid_and_unknown_is_none() {
        let b = (Vec3::splat(-10.0), Vec3::splat(10.0));
        for p in LIGHT_PRESETS {
            let ls = light_preset(p, b).unwrap();
            assert!(!ls.is_empty());
            for (i, l) in ls.iter().enumerate() {
                l.validate(&format!("{p}[{i}]")).unwrap();
                let inc = l.incident(Vec3::ZERO);
                assert!(
                    inc.irradiance.max_element() > 0.5,
                    "{p}[{i}] too dark at the center"
                );
            }
        }
        assert!(light_preset("nope", b).is_none());
    }

    #[test]
    fn spot_is_dark_outside_its_cone_and_point_falls_off() {
        let s = Light {
            kind: LightKind::Spot {
                position: Vec3::new(0.0, 10.0, 0.0),
                direction: -Vec3::Y,
                cone_deg: 20.0,
            },
            color: Rgb::ONE,
            intensity: 100.0,
        };
        assert!((s.incident(Vec3::ZERO).irradiance.x - 1.0).abs() < 1e-5);
        assert_eq!(s.incident(Vec3::new(10.0, 0.0, 0.0)).irradiance, Rgb::ZERO);
        let p = Light {
            kind: LightKind::Point {
                position: Vec3::ZERO,
            },
            color: Rgb::ONE,
            intensity: 4.0,
        };
        assert!((p.incident(Vec3::new(2.0, 0.0, 0.0)).irradiance.x - 1.0).abs() < 1e-6);
    }

    #[test]
    fn scene_file_round_trips_and_errors_are_located() {
        let b = (Vec3::splat(-10.0), Vec3::splat(10.0));
        let text = r#"{
  "camera": {"eye": [0, 0, 80], "target": [0, 0, 0], "fov_y_deg": 25},
  "lights": [{"type": "point", "position": [10, 20, 30], "intensity": 900},
             {"type": "directional", "direction": [0, 1, 0], "color": [1, 0.5, 0.5]}],
  "background": [0.1, 0.1, 0.1],
  "head": {"center": [0, 0, 0], "radii": [7.5, 10, 9]}
}"#;
        let s = Scene::from_json(text, "s.json", b, None).unwrap();
        assert_eq!(s.lights.len(), 2);
        assert_eq!(s.camera.fov_y_deg, 25.0);
        assert_eq!(s.lights[1].intensity, 1.0);
        let again = Scene::from_json(&s.to_json_pretty(), "again", b, None).unwrap();
        assert_eq!(again, s);

        let bad = "{\n  \"lights\": [{\"type\": \"laser\"}]\n}";
        let e = Scene::from_json(bad, "bad.json", b, None).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.to_string().starts_with("bad.json:2:"), "{e}");
        let e = Scene::from_json("{\"camra\": {}}", "typo.json", b, None).unwrap_err();
        assert!(e.message.contains("camra"), "{e}");
        let e = Scene::from_json("{\"preset\": \"disco\"}", "p.json", b, None).unwrap_err();
        assert!(e.message.contains("disco"), "{e}");
        let e = Scene::from_json(
            "{\"lights\": [{\"type\": \"spot\", \"position\": [0,1,0], \"direction\": [0,-1,0], \"cone_deg\": 120}]}",
            "c.json",
            b,
            None,
        )
        .unwrap_err();
        assert!(e.message.contains("lights[0].cone_deg"), "{e}");
    }

    #[test]
    fn head_field_defaults_none_and_given() {
        let b = (Vec3::splat(-10.0), Vec3::splat(10.0));
        let h = Ellipsoid {
            center: Vec3::ZERO,
            radii: Vec3::new(7.5, 10.0, 9.0),
        };
        assert_eq!(
            Scene::from_json("{}", "a", b, Some(h)).unwrap().head,
            Some(h)
        );
        assert_eq!(
            Scene::from_json("{\"head\": null}", "a", b, Some(h))
                .unwrap()
                .head,
            None
        );
        assert_eq!(
            Scene::from_json("{\"head\": false}", "a", b, Some(h))
                .unwrap()
                .head,
            None
        );
        let e = Scene::from_json(
            "{\"head\": {\"center\": [0,0,0], \"radii\": [0,1,1]}}",
            "a",
            b,
            None,
        )
        .unwrap_err();
        assert!(e.message.contains("head"), "{e}");
    }
}
