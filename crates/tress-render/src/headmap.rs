//! The head's lit surface tabulated once per view: the lights at points of the head, looked up
//! by direction from its center, so the light the head reflects onto each hair point
//! (`raster::bounce_light`) costs an interpolation instead of one shadow map lookup per light.

use glam::Vec3;
use rayon::prelude::*;
use tress_shading::Rgb;

use crate::dom::DeepOpacityMap;
use crate::ext::Ellipsoid;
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

    /// The head's lights at the surface point toward `dir` (any length but zero) from the
    /// center, bilinear between the four nearest texels (radiance and hair count alike),
    /// appended to `out`, one entry per light.
    pub(crate) fn lookup(&self, dir: Vec3, out: &mut Vec<HeadLight>) {
        let d = dir.normalize();
        let (w, h) = (self.width as f32, self.height as f32);
        // The inverse of `texel_direction`, in texel units with centers at integers.
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let phi = d.z.atan2(d.x);
        let x = (phi / std::f32::consts::TAU).rem_euclid(1.0) * w - 0.5;
        let y = (theta / std::f32::consts::PI * h - 0.5).clamp(0.0, h - 1.0);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let col = |c: f32| (c as i64).rem_euclid(self.width as i64) as usize;
        let (c0, c1) = (col(x0), col(x0 + 1.0));
        let r0 = y0 as usize;
        let r1 = (r0 + 1).min(self.height - 1);
        let at = |r: usize, c: usize| (r * self.width + c) * self.lights;
        let corners = [
            (at(r0, c0), (1.0 - fx) * (1.0 - fy)),
            (at(r0, c1), fx * (1.0 - fy)),
            (at(r1, c0), (1.0 - fx) * fy),
            (at(r1, c1), fx * fy),
        ];
        for l in 0..self.lights {
            let mut radiance = Rgb::ZERO;
            let mut n = 0.0;
            for &(base, wt) in &corners {
                let t = &self.texels[base + l];
                radiance += t.radiance * wt;
                n += t.n * wt;
            }
            out.push(HeadLight { radiance, n });
        }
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
        // The lookup inverts the grid: a texel center's direction lands on that texel.
        let (w, h) = (HEAD_MAP_WIDTH, HEAD_MAP_WIDTH / 2);
        let map = HeadMap {
            width: w,
            height: h,
            lights: 1,
            texels: (0..w * h)
                .map(|i| HeadLight {
                    radiance: Rgb::splat(i as f32),
                    n: i as f32,
                })
                .collect(),
        };
        for (row, col) in [(0, 0), (5, 17), (31, 64), (63, 127), (40, 1)] {
            let mut out = Vec::new();
            map.lookup(texel_direction(col, row, w, h) * 3.0, &mut out);
            let want = (row * w + col) as f32;
            assert!((out[0].n - want).abs() < 1e-2, "{row},{col}: {}", out[0].n);
        }
    }
}
