//! What passes between the stages of a view: the prepared scene, the shading points a tile
//! gathers (material independent, so a view can be shaded again) and the pixels it shades.

use crate::settings::RenderSettings;

use glam::Vec3;
use tress_shading::Rgb;

use crate::dom::DeepOpacityMap;
use crate::ext::{ShadeSample, ShadingContext};
use crate::geom::Hair;
pub(crate) use crate::headmap::HeadLight;
use crate::scene::Scene;

/// Internal knobs beyond [`RenderSettings`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quality {
    /// Fragments kept per pixel before the remainder.
    pub k: usize,
    /// Deep opacity map resolution (texels per side) and layers.
    pub dom_res: usize,
    pub dom_layers: usize,
}

impl Quality {
    pub fn for_settings(s: &RenderSettings) -> Quality {
        let side = s.width.max(s.height) as usize;
        Quality {
            k: if s.samples <= 1 { 8 } else { 16 },
            dom_res: (side / 2).clamp(96, 512),
            dom_layers: if side <= 320 { 16 } else { 32 },
        }
    }
}

/// What every view of the scene rasterizes and gathers from, whatever its resolution and
/// material: the hair, one shadow map per light, the scene.
pub(crate) struct Prepared<'a> {
    pub hair: Hair<'a>,
    pub doms: &'a [DeepOpacityMap],
    /// The six maps from the head's center (empty without a head).
    pub radial: &'a [DeepOpacityMap],
    /// The head's lights tabulated around it ([`crate::headmap::HeadMap::build`] of these
    /// maps), for the light it reflects; without it each point looks them up itself.
    pub head_map: Option<&'a crate::headmap::HeadMap>,
    pub scene: &'a Scene,
}

/// Per light, what reaches a shading point, with the light's direction in the fiber frame.
#[derive(Clone, Copy)]
pub(crate) struct LightAt {
    /// Toward the light, in the fiber frame (x along the tangent).
    pub(crate) wi_fiber: Vec3,
    pub(crate) irradiance: Rgb,
    /// Hairs in front of the point toward the light.
    pub(crate) n: f32,
}

impl LightAt {
    /// No light (inside the head, or an entry not made yet).
    pub(crate) const DARK: LightAt = LightAt {
        wi_fiber: Vec3::X,
        irradiance: Rgb::ZERO,
        n: 0.0,
    };
}

/// One pixel's composited values.
#[derive(Clone, Copy, Default)]
pub(crate) struct PixelOut {
    pub lobes: ShadeSample,
    pub head: Rgb,
    pub alpha: f32,
    pub depth: f32,
}

pub(crate) struct TileOut {
    pub(crate) pixels: Vec<PixelOut>,
}

/// A hair fragment's shading inputs that do not depend on the material: the point, its
/// view direction in the fiber frame and its weight in the pixel. Kept, with the lights at
/// the point, they let a material edit re-shade a view without rasterizing it again (a deep
/// framebuffer, as in Pixar's Lpics and Lightspeed relighting).
#[derive(Clone, Copy)]
pub(crate) struct ShadePoint {
    pub(crate) ctx: ShadingContext,
    pub(crate) wo_fiber: Vec3,
    pub(crate) h: f32,
    pub(crate) h_half: f32,
    /// Transmittance in front times coverage: the fragment's share of the pixel.
    pub(crate) weight: f32,
}

/// What a pixel composites besides the hair lobes.
#[derive(Clone, Copy)]
pub(crate) struct PixelBase {
    /// Where the head's lights start in `TilePoints::head_lights` ([`NO_HEAD`]: no head seen).
    pub(crate) head_at: u32,
    pub(crate) alpha: f32,
    pub(crate) depth: f32,
}

impl Default for PixelBase {
    fn default() -> Self {
        PixelBase {
            head_at: NO_HEAD,
            alpha: 0.0,
            depth: 0.0,
        }
    }
}

/// `PixelBase::head_at` of a pixel that shows no head.
pub(crate) const NO_HEAD: u32 = u32::MAX;

/// One tile's material-independent shading inputs: the composited head, alpha and depth per
/// pixel, and the pixels' hair fragments front to back with the lights at each.
pub(crate) struct TilePoints {
    /// Per pixel, everything but the hair lobes.
    pub(crate) base: Vec<PixelBase>,
    /// Per pixel, the end of its fragments in `points`.
    pub(crate) ends: Vec<u32>,
    pub(crate) points: Vec<ShadePoint>,
    /// `lights_per_point` entries per point.
    pub(crate) lights: Vec<LightAt>,
    /// One entry per light for each pixel that shows the head.
    pub(crate) head_lights: Vec<HeadLight>,
    /// With a head ([`has_bounce`]): per point, where the head point below it lies in the
    /// view's head map; that point's reflected light reaches it (the last of its `lights`).
    pub(crate) bounce: Vec<crate::headmap::HeadTap>,
    /// Per point, what lighting it again needs beyond its shading inputs
    /// ([`crate::raster::relight_tile`]).
    pub(crate) relight: Vec<RelightPoint>,
    /// Per pixel that shows the head (in pixel order), the head's point and weight there.
    pub(crate) head_points: Vec<(Vec3, f32)>,
}

/// A hair point's fiber tangent and radius: with its position and the camera, they give its
/// lights again after a light change.
#[derive(Clone, Copy)]
pub(crate) struct RelightPoint {
    pub(crate) tangent: Vec3,
    pub(crate) radius: f32,
}

/// Whether the hair is lit by the light the head reflects: a head, the maps that count the
/// hairs between it and each point, and its lights tabulated.
pub(crate) fn has_bounce(p: &Prepared) -> bool {
    p.scene.head.is_some() && p.radial.len() == 6 && p.head_map.is_some()
}

/// Entries of `TilePoints::lights` per point: the lights, and the head's reflected light.
pub(crate) fn lights_per_point(p: &Prepared) -> usize {
    p.scene.lights.len() + usize::from(has_bounce(p))
}

impl TilePoints {
    /// Gives back the room reserved beyond the points gathered (before keeping them).
    pub(crate) fn shrink_to_fit(&mut self) {
        self.points.shrink_to_fit();
        self.lights.shrink_to_fit();
        self.head_lights.shrink_to_fit();
        self.bounce.shrink_to_fit();
        self.relight.shrink_to_fit();
        self.head_points.shrink_to_fit();
    }

    pub(crate) fn bytes(&self) -> usize {
        self.base.len() * std::mem::size_of::<PixelBase>()
            + self.ends.len() * 4
            + self.points.len() * std::mem::size_of::<ShadePoint>()
            + self.lights.len() * std::mem::size_of::<LightAt>()
            + self.head_lights.len() * std::mem::size_of::<HeadLight>()
            + self.bounce.len() * std::mem::size_of::<crate::headmap::HeadTap>()
            + self.relight.len() * std::mem::size_of::<RelightPoint>()
            + self.head_points.len() * std::mem::size_of::<(Vec3, f32)>()
    }
}
