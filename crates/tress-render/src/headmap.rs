//! The head's lit surface tabulated once per view: the lights at points of the head by
//! direction from its center, turned into the head's radiance once per material
//! ([`HeadMap::resolve`]), so the light the head reflects onto each hair point
//! (`raster::bounce_light`) costs one interpolation instead of a shadow map lookup and a hair
//! shadow per light.

use glam::Vec3;
use rayon::prelude::*;
use tress_shading::Rgb;

use crate::dom::DeepOpacityMap;
use crate::ext::{Ellipsoid, SurfaceShadow};
use crate::geom::ellipsoid_normal;
use crate::scene::Scene;

/// Texels around the head (longitude) of [`HeadMap`]; half as many from pole to pole. At
/// 128 × 64 a texel is under 3° of the head: finer than the shadow maps' texels on it at
/// every preset resolution, so the map adds no blur of its own that the maps do not have.
pub(crate) const HEAD_MAP_WIDTH: usize = 128;

/// Per texel of a latitude-longitude grid of directions from the head's center, the head's
/// lights ([`head_lights`]) at the surface point in that direction: unshadowed Lambertian
/// radiance and hairs in front, per light. Material independent (the material's hair shadow
/// turns the counts into transmittance when the point is shaded).
pub(crate) struct HeadMap {
    width: usize,
    height: usize,
    lights: usize,
    /// `lights` entries per texel, rows from +y (the head's top) down.
    texels: Vec<HeadLight>,
}

impl HeadMap {
    /// Tabulates the head's lights of `scene` (its head and lights, shadowed by `doms`, one
    /// per light); `None` without a head.
    pub(crate) fn build(scene: &Scene, doms: &[DeepOpacityMap]) -> Option<HeadMap> {
        let e = scene.head.as_ref()?;
        let (width, height) = (HEAD_MAP_WIDTH, HEAD_MAP_WIDTH / 2);
        let lights = scene.lights.len();
        let rows: Vec<Vec<HeadLight>> = (0..height)
            .into_par_iter()
            .map(|row| {
                let mut out = Vec::with_capacity(width * lights);
                for col in 0..width {
                    let d = texel_direction(col, row, width, height);
                    head_lights((scene, doms), e, surface_toward(e, d), 1.0, &mut out);
                }
                out
            })
            .collect();
        Some(HeadMap {
            width,
            height,
            lights,
            texels: rows.concat(),
        })
    }

    /// Where the line from the center toward `dir` (any length but zero) meets the map, in
    /// texels (centers at integers; x wraps around, y is clamped to the rows).
    pub(crate) fn tap(&self, dir: Vec3) -> HeadTap {
        let d = dir.normalize();
        let (w, h) = (self.width as f32, self.height as f32);
        // The inverse of `texel_direction`.
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let phi = d.z.atan2(d.x);
        HeadTap {
            x: (phi / std::f32::consts::TAU).rem_euclid(1.0) * w - 0.5,
            y: (theta / std::f32::consts::PI * h - 0.5).clamp(0.0, h - 1.0),
        }
    }

    /// The head's radiance per texel with `shadow`, the material's hair shadow: `Σ_l L_l T(n_l)`
    /// (what the shading of one hair point did per light, done once per texel and material).
    pub(crate) fn resolve(&self, shadow: &SurfaceShadow) -> HeadRadiance {
        let texels = if self.lights == 0 {
            // A scene without lights: a dark head (and no texel entries to sum).
            vec![Rgb::ZERO; self.width * self.height]
        } else {
            self.texels
                .par_chunks(self.lights)
                .with_min_len(256)
                .map(|lights| crate::shade::shade_head(shadow, lights))
                .collect()
        };
        HeadRadiance {
            width: self.width,
            height: self.height,
            texels,
        }
    }
}

/// A point of a [`HeadMap`]'s grid, texels (see [`HeadMap::tap`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct HeadTap {
    pub(crate) x: f32,
    pub(crate) y: f32,
}

/// The head's radiance over the directions of a [`HeadMap`], for one material's hair shadow.
pub(crate) struct HeadRadiance {
    width: usize,
    height: usize,
    texels: Vec<Rgb>,
}

impl HeadRadiance {
    /// Bilinear between the four texels around `t`.
    pub(crate) fn at(&self, t: HeadTap) -> Rgb {
        let (x0, y0) = (t.x.floor(), t.y.floor());
        let (fx, fy) = (t.x - x0, t.y - y0);
        let col = |c: f32| (c as i64).rem_euclid(self.width as i64) as usize;
        let (c0, c1) = (col(x0), col(x0 + 1.0));
        let r0 = (y0.max(0.0) as usize).min(self.height - 1);
        let r1 = (r0 + 1).min(self.height - 1);
        let at = |r: usize, c: usize| self.texels[r * self.width + c];
        at(r0, c0) * ((1.0 - fx) * (1.0 - fy))
            + at(r0, c1) * (fx * (1.0 - fy))
            + at(r1, c0) * ((1.0 - fx) * fy)
            + at(r1, c1) * (fx * fy)
    }
}

/// The unit direction from the head's center of texel (`col`, `row`): longitude φ from +x
/// toward +z, polar angle from +y.
fn texel_direction(col: usize, row: usize, width: usize, height: usize) -> Vec3 {
    let phi = (col as f32 + 0.5) / width as f32 * std::f32::consts::TAU;
    let theta = (row as f32 + 0.5) / height as f32 * std::f32::consts::PI;
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.cos(),
        theta.sin() * phi.sin(),
    )
}

/// Where the line from the center of `e` toward `d` leaves its surface.
fn surface_toward(e: &Ellipsoid, d: Vec3) -> Vec3 {
    e.center + d / (d / e.radii).length()
}

/// Per light, the unshadowed Lambertian radiance of the head at `pos` times `weight` and the
/// hairs in front, appended to `out` (one entry per light).
pub(crate) fn head_lights(
    (scene, doms): (&Scene, &[DeepOpacityMap]),
    e: &Ellipsoid,
    pos: Vec3,
    weight: f32,
    out: &mut Vec<HeadLight>,
) {
    let n = ellipsoid_normal(e, pos);
    for (l, dom) in scene.lights.iter().zip(doms) {
        let inc = l.incident(pos + n * (1e-3 * e.radii.min_element()));
        let c = n.dot(inc.wi);
        out.push(if c <= 0.0 {
            HeadLight {
                radiance: Rgb::ZERO,
                n: 0.0,
            }
        } else {
            HeadLight {
                radiance: scene.head_color
                    * std::f32::consts::FRAC_1_PI
                    * inc.irradiance
                    * (c * weight),
                n: dom.hair_count(pos),
            }
        });
    }
}

/// One light on the head seen through a pixel: its unshadowed Lambertian radiance (times the
/// head's weight in the pixel) and the hairs in front; the material's hair shadows it when
/// the tile is shaded (its forward scattering depends on the material).
#[derive(Clone, Copy)]
pub(crate) struct HeadLight {
    pub(crate) radiance: Rgb,
    pub(crate) n: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_directions_look_up_their_own_texel() {
        // The tap inverts the grid: a texel center's direction lands on that texel, whose
        // value the radiance map returns.
        let (w, h) = (HEAD_MAP_WIDTH, HEAD_MAP_WIDTH / 2);
        let map = HeadMap {
            width: w,
            height: h,
            lights: 1,
            texels: Vec::new(),
        };
        let radiance = HeadRadiance {
            width: w,
            height: h,
            texels: (0..w * h).map(|i| Rgb::splat(i as f32)).collect(),
        };
        for (row, col) in [(0, 0), (5, 17), (31, 64), (63, 127), (40, 1)] {
            let t = map.tap(texel_direction(col, row, w, h) * 3.0);
            let want = (row * w + col) as f32;
            let got = radiance.at(t).x;
            assert!(
                (got - want).abs() < 1e-2 * want.max(1.0),
                "{row},{col}: {got}"
            );
        }
        // Between two texels of a row: their mean.
        let mid = radiance.at(HeadTap { x: 10.5, y: 3.0 }).x;
        assert!((mid - (3 * w) as f32 - 10.5).abs() < 1e-3, "{mid}");
    }
}
