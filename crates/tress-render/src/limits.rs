//! The magnitudes a scene may have. Every number of a scene is checked finite elsewhere; these
//! bounds keep the products the renderer forms finite too (a point light at 1e20 squares to
//! 1e40, past f32; a light of color × intensity near 1e38 overflows in the first sum; a head
//! radius of 1e-20 divides to infinity), so a scene that passes renders finite pixels.

use crate::scene::{LightKind, Scene};
use glam::Vec3;

/// The largest coordinate of a camera, light or head, scene units (a head is ~10).
pub const MAX_COORDINATE: f32 = 1e6;
/// The smallest head semi-axis, scene units.
pub const MIN_HEAD_RADIUS: f32 = 1e-4;
/// The largest head semi-axis, scene units.
pub const MAX_HEAD_RADIUS: f32 = 1e6;
/// The largest channel of a light's color × intensity (a key light is ~3; a point light 1e3
/// units away needs ~1e6 to light a head).
pub const MAX_LIGHT_POWER: f32 = 1e9;
/// The largest channel of the background or head color.
pub const MAX_COLOR: f32 = 1e6;

fn coordinate(at: &str, v: Vec3) -> Result<(), String> {
    if v.abs().max_element() > MAX_COORDINATE {
        return Err(format!(
            "{at} = ({}, {}, {}) is out of range: coordinates are limited to ±{MAX_COORDINATE:e} \
             scene units",
            v.x, v.y, v.z
        ));
    }
    Ok(())
}

impl Scene {
    /// Checks the magnitudes of a scene (see the module documentation), naming the field.
    pub fn check_magnitudes(&self) -> Result<(), String> {
        coordinate("camera.eye", self.camera.eye)?;
        coordinate("camera.target", self.camera.target)?;
        for (i, l) in self.lights.iter().enumerate() {
            let at = format!("lights[{i}]");
            match l.kind {
                LightKind::Directional { .. } => {}
                LightKind::Point { position } | LightKind::Spot { position, .. } => {
                    coordinate(&format!("{at}.position"), position)?;
                }
            }
            let power = (l.color * l.intensity).max_element();
            // NaN (an overflowing product) is refused too.
            if power.is_nan() || power > MAX_LIGHT_POWER {
                return Err(format!(
                    "{at}: color × intensity reaches {power:e}, over the limit of \
                     {MAX_LIGHT_POWER:e}"
                ));
            }
        }
        for (at, c) in [
            ("background", self.background),
            ("head.color", self.head_color),
        ] {
            if c.max_element() > MAX_COLOR {
                return Err(format!(
                    "{at} = {:?} is over the limit of {MAX_COLOR:e} per channel",
                    c.to_array()
                ));
            }
        }
        if let Some(h) = &self.head {
            coordinate("head.center", h.center)?;
            let (lo, hi) = (h.radii.min_element(), h.radii.max_element());
            if !(MIN_HEAD_RADIUS..=MAX_HEAD_RADIUS).contains(&lo)
                || !(MIN_HEAD_RADIUS..=MAX_HEAD_RADIUS).contains(&hi)
            {
                return Err(format!(
                    "head.radii = ({}, {}, {}) is out of range: each semi-axis must be in \
                     [{MIN_HEAD_RADIUS:e}, {MAX_HEAD_RADIUS:e}] scene units",
                    h.radii.x, h.radii.y, h.radii.z
                ));
            }
        }
        Ok(())
    }
}
