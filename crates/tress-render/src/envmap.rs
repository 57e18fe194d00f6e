//! Environment lighting: a lat-long (equirectangular) radiance map, read from OpenEXR or
//! Radiance `.hdr`, sampled into directional lights by median cut (Debevec 2005) so each gets
//! its own deep opacity map, shadows and multiple scattering exactly like a scene's other
//! lights; and the map itself seen behind the hair (`"background": "environment"`).
//!
//! The lat-long convention (pinned by issue 15): texel (col, row) of a W×H image (W = 2H) has
//! u = (col + 0.5)/W, v = (row + 0.5)/H, polar angle from +y θ = πv, φ = 2π(u − 0.5), and holds
//! the radiance arriving from direction (sin φ sin θ, cos θ, −cos φ sin θ): the image's center
//! is −z, its top row +y. `rotation_deg` turns the map about +y (counter-clockwise seen from
//! above, like `Scene::orbit_rig`).

use glam::{Mat3, Vec3};
use std::f32::consts::PI;
use std::path::Path;
use tress_shading::Rgb;

use crate::scene::{Light, LightKind};

/// The largest environment image side tress reads (texels).
pub const MAX_ENV_WIDTH: u32 = 16384;

/// The largest environment file tress reads (bytes).
pub const MAX_ENV_BYTES: u64 = 1 << 30;

/// Directional lights an environment is sampled into when the scene names no count.
pub const DEFAULT_ENV_LIGHTS: usize = 8;

/// The resolution (width) the light sampling works at: the map is box-filtered down to it,
/// which keeps every texel's energy.
const SAMPLING_WIDTH: u32 = 512;

/// A lat-long radiance map, linear RGB, row-major from the top row (+y).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMap {
    /// Width in texels (twice the height).
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Radiance per texel, row-major from the top.
    pub texels: Vec<Rgb>,
}

/// Direction of the texel center (col, row) of a W×H map (the pinned convention).
pub fn texel_direction(col: f32, row: f32, w: u32, h: u32) -> Vec3 {
    let u = (col + 0.5) / w as f32;
    let v = (row + 0.5) / h as f32;
    direction_of_uv(u, v)
}

/// Direction of lat-long coordinates (u, v) in [0, 1]².
pub fn direction_of_uv(u: f32, v: f32) -> Vec3 {
    let theta = PI * v;
    let phi = 2.0 * PI * (u - 0.5);
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(sp * st, ct, -cp * st)
}

/// Lat-long coordinates (u, v) of a unit direction (the inverse of [`direction_of_uv`]).
pub fn uv_of_direction(d: Vec3) -> (f32, f32) {
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let phi = d.x.atan2(-d.z);
    (phi / (2.0 * PI) + 0.5, theta / PI)
}

impl EnvMap {
    /// A map from texels; checks W = 2H, the size and that every value is finite and ≥ 0.
    pub fn from_texels(width: u32, height: u32, texels: Vec<Rgb>) -> Result<EnvMap, String> {
        if width == 0 || height == 0 || width != 2 * height {
            return Err(format!(
                "a lat-long environment is twice as wide as high; this one is {width}x{height}"
            ));
        }
        if width > MAX_ENV_WIDTH {
            return Err(format!(
                "{width} texels wide: larger than the {MAX_ENV_WIDTH} limit"
            ));
        }
        if texels.len() != (width * height) as usize {
            return Err(format!("{} texels for {width}x{height}", texels.len()));
        }
        if let Some(i) = texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            return Err(format!(
                "texel ({}, {}) is {:?}: radiance must be finite and ≥ 0",
                i as u32 % width,
                i as u32 / width,
                texels[i]
            ));
        }
        Ok(EnvMap {
            width,
            height,
            texels,
        })
    }

    /// Reads an OpenEXR (`.exr`) or Radiance (`.hdr`) lat-long file; errors say what is wrong
    /// (the caller names the file).
    pub fn read(path: &Path) -> Result<EnvMap, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let format = match ext.as_deref() {
            Some("exr") => image::ImageFormat::OpenExr,
            Some("hdr") => image::ImageFormat::Hdr,
            _ => return Err("an environment is an .exr or .hdr file".into()),
        };
        let bytes = tress_io::read_bounded(path, MAX_ENV_BYTES).map_err(|e| e.to_string())?;
        EnvMap::decode_as(&bytes, format, ext.as_deref().unwrap_or_default())
    }

    /// Decodes a lat-long map held in memory; `ext` (`exr` or `hdr`) names its format.
    pub fn decode(bytes: &[u8], ext: &str) -> Result<EnvMap, String> {
        let format = match ext.to_ascii_lowercase().as_str() {
            "exr" => image::ImageFormat::OpenExr,
            "hdr" => image::ImageFormat::Hdr,
            _ => return Err("an environment is an .exr or .hdr file".into()),
        };
        if bytes.len() as u64 > MAX_ENV_BYTES {
            return Err(format!(
                "{} bytes: larger than the {MAX_ENV_BYTES}-byte limit",
                bytes.len()
            ));
        }
        EnvMap::decode_as(bytes, format, ext)
    }

    fn decode_as(bytes: &[u8], format: image::ImageFormat, ext: &str) -> Result<EnvMap, String> {
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_ENV_WIDTH);
        limits.max_image_height = Some(MAX_ENV_WIDTH / 2);
        reader.limits(limits);
        let img = reader
            .decode()
            .map_err(|e| format!("not a readable {ext} image: {e}"))?
            .into_rgb32f();
        let (w, h) = img.dimensions();
        let texels = img.pixels().map(|p| Rgb::new(p[0], p[1], p[2])).collect();
        EnvMap::from_texels(w, h, texels)
    }

    /// The radiance arriving from unit direction `d` (bilinear, wrapping in u).
    pub fn radiance(&self, d: Vec3) -> Rgb {
        let (u, v) = uv_of_direction(d);
        let x = u * self.width as f32 - 0.5;
        let y = (v * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let w = self.width as i64;
        let col = |c: i64| c.rem_euclid(w) as usize;
        let (c0, c1) = (col(x0 as i64), col(x0 as i64 + 1));
        let r0 = y0 as usize;
        let r1 = (r0 + 1).min(self.height as usize - 1);
        let at = |c: usize, r: usize| self.texels[r * self.width as usize + c];
        let top = at(c0, r0).lerp(at(c1, r0), fx);
        let bottom = at(c0, r1).lerp(at(c1, r1), fx);
        top.lerp(bottom, fy)
    }

    /// The map box-filtered to at most `max_width` texels wide (halving while wider).
    fn downsampled(&self, max_width: u32) -> EnvMap {
        let mut m = self.clone();
        while m.width > max_width && m.height.is_multiple_of(2) {
            let (w, h) = (m.width / 2, m.height / 2);
            let src = |c: u32, r: u32| m.texels[(r * m.width + c) as usize];
            let mut t = Vec::with_capacity((w * h) as usize);
            for r in 0..h {
                // Texels near the poles cover less solid angle: weight by sin θ so the
                // filtered texel keeps the energy of its four.
                let s0 = (PI * (2 * r) as f32 + 0.5 * PI) / m.height as f32;
                let s1 = (PI * (2 * r + 1) as f32 + 0.5 * PI) / m.height as f32;
                let (w0, w1) = (s0.sin(), s1.sin());
                for c in 0..w {
                    let a = src(2 * c, 2 * r) + src(2 * c + 1, 2 * r);
                    let b = src(2 * c, 2 * r + 1) + src(2 * c + 1, 2 * r + 1);
                    t.push((a * w0 + b * w1) / (2.0 * (w0 + w1)));
                }
            }
            m = EnvMap {
                width: w,
                height: h,
                texels: t,
            };
        }
        m
    }
}

/// An environment in a scene: the map and how it lights and shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// The file it was read from, as the scene file gives it (kept for saving the scene).
    pub file: String,
    /// The radiance map.
    pub map: std::sync::Arc<EnvMap>,
    /// Radiance scale.
    pub intensity: f32,
    /// Turn about +y, degrees.
    pub rotation_deg: f32,
    /// Directional lights it is sampled into (a power of two; median cut halves regions).
    pub lights: usize,
    /// How many of the scene's lights (its last ones) stand in for it (set by
    /// `Scene::set_environment`).
    pub sampled: usize,
    /// Whether it shows behind the hair (`"background": "environment"`).
    pub background: bool,
}

impl Environment {
    /// The radiance arriving from world direction `d` (unit), rotation and intensity applied.
    pub fn radiance(&self, d: Vec3) -> Rgb {
        let r = Mat3::from_rotation_y(-self.rotation_deg.to_radians());
        self.map.radiance(r * d) * self.intensity
    }

    /// The directional lights standing in for the environment: median cut of the map into
    /// [`Self::lights`] regions of equal energy; each light points at its region's
    /// energy-weighted mean direction and carries the region's irradiance, ∫ L dω (so the
    /// lights' sum is the map's total, and a small bright source becomes lights at it).
    pub fn sample_lights(&self) -> Vec<Light> {
        let m = self.map.downsampled(SAMPLING_WIDTH);
        let (w, h) = (m.width as usize, m.height as usize);
        let dphi = 2.0 * PI / w as f32;
        // Per texel: its exact solid angle (Δφ·(cos θ_top − cos θ_bottom)), and its
        // luminance-energy for the cut.
        let solid: Vec<f32> = (0..h)
            .map(|r| {
                let (t0, t1) = (PI * r as f32 / h as f32, PI * (r + 1) as f32 / h as f32);
                dphi * (t0.cos() - t1.cos())
            })
            .collect();
        let energy = |c: usize, r: usize| {
            let t = m.texels[r * w + c];
            (0.2126 * t.x + 0.7152 * t.y + 0.0722 * t.z) * solid[r]
        };
        // Summed-area table of the energy (f64: a wide map's sums lose nothing).
        let mut sat = vec![0f64; (w + 1) * (h + 1)];
        for r in 0..h {
            let mut row = 0f64;
            for c in 0..w {
                row += energy(c, r) as f64;
                sat[(r + 1) * (w + 1) + c + 1] = sat[r * (w + 1) + c + 1] + row;
            }
        }
        let sum = |c0: usize, c1: usize, r0: usize, r1: usize| {
            sat[r1 * (w + 1) + c1] - sat[r0 * (w + 1) + c1] - sat[r1 * (w + 1) + c0]
                + sat[r0 * (w + 1) + c0]
        };
        let levels = self.lights.max(1).next_power_of_two().trailing_zeros();
        let mut regions = vec![(0usize, w, 0usize, h)];
        for _ in 0..levels {
            let mut next = Vec::with_capacity(regions.len() * 2);
            for &(c0, c1, r0, r1) in &regions {
                // Split the angularly longer side (width shrinks by sin θ at the region's middle).
                let mid_theta = PI * 0.5 * (r0 + r1) as f32 / h as f32;
                let wide = (c1 - c0) as f32 * mid_theta.sin().max(0.05) > (r1 - r0) as f32;
                let total = sum(c0, c1, r0, r1);
                if wide && c1 - c0 > 1 {
                    let mut cut = c0 + 1;
                    while cut < c1 - 1 && sum(c0, cut, r0, r1) < 0.5 * total {
                        cut += 1;
                    }
                    next.push((c0, cut, r0, r1));
                    next.push((cut, c1, r0, r1));
                } else if r1 - r0 > 1 {
                    let mut cut = r0 + 1;
                    while cut < r1 - 1 && sum(c0, c1, r0, cut) < 0.5 * total {
                        cut += 1;
                    }
                    next.push((c0, c1, r0, cut));
                    next.push((c0, c1, cut, r1));
                } else {
                    next.push((c0, c1, r0, r1));
                }
            }
            regions = next;
        }
        let rot = Mat3::from_rotation_y(self.rotation_deg.to_radians());
        let mut lights = Vec::with_capacity(regions.len());
        for (c0, c1, r0, r1) in regions {
            let mut e = Rgb::ZERO;
            let mut dir = Vec3::ZERO;
            for (r, &sr) in solid.iter().enumerate().take(r1).skip(r0) {
                for c in c0..c1 {
                    e += m.texels[r * w + c] * sr;
                    dir += texel_direction(c as f32, r as f32, m.width, m.height)
                        * (energy(c, r) + 1e-12 * sr);
                }
            }
            if e.max_element() <= 0.0 {
                continue;
            }
            lights.push(Light {
                kind: LightKind::Directional {
                    direction: rot * dir.normalize_or(Vec3::Y),
                },
                color: e,
                intensity: self.intensity,
            });
        }
        lights
    }
}

/// Composites the environment behind the hair when the scene asks for it: each pixel of rows
/// `y0..` of a `full_w`×`full_h` view gains `(env(ray) − background)·(1 − alpha)` (the ray
/// through the pixel center), so the beauty is the lobes plus the environment where no hair is.
pub(crate) fn composite_background(
    aovs: &mut crate::aovs::Aovs,
    scene: &crate::scene::Scene,
    full_w: u32,
    full_h: u32,
    y0: u32,
) {
    use rayon::prelude::*;
    let Some(env) = scene.environment.as_ref().filter(|e| e.background) else {
        return;
    };
    let view = crate::raster::View::new(scene, full_w, full_h);
    let w = aovs.width as usize;
    if w == 0 {
        return;
    }
    let bg = aovs.background;
    aovs.beauty
        .par_chunks_mut(w)
        .zip(aovs.alpha.par_chunks(w))
        .enumerate()
        .for_each(|(y, (row, alpha))| {
            for (x, (b, &a)) in row.iter_mut().zip(alpha).enumerate() {
                let q = glam::Vec2::new(x as f32 + 0.5, (y0 as usize + y) as f32 + 0.5);
                let d = view.ray(q).normalize_or(view.fwd);
                *b += (env.radiance(d) - bg) * (1.0 - a);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pinned_convention() {
        // Center of the image: −z; top row: toward +y; u = 0.75: +x.
        assert!((direction_of_uv(0.5, 0.5) - Vec3::NEG_Z).length() < 1e-6);
        assert!(direction_of_uv(0.5, 0.001).y > 0.9999);
        assert!((direction_of_uv(0.75, 0.5) - Vec3::X).length() < 1e-6);
        assert!((direction_of_uv(0.25, 0.5) + Vec3::X).length() < 1e-6);
        for (u, v) in [(0.1, 0.2), (0.6, 0.7), (0.9, 0.45)] {
            let (a, b) = uv_of_direction(direction_of_uv(u, v));
            assert!((a - u).abs() < 1e-5 && (b - v).abs() < 1e-5);
        }
    }

    fn constant(w: u32, l: f32) -> EnvMap {
        EnvMap::from_texels(w, w / 2, vec![Rgb::splat(l); (w * w / 2) as usize]).unwrap()
    }

    #[test]
    fn a_uniform_sky_gives_lights_adding_up_to_4_pi_l_and_balanced() {
        let env = Environment {
            file: String::new(),
            map: std::sync::Arc::new(constant(256, 2.0)),
            intensity: 1.0,
            rotation_deg: 0.0,
            lights: 8,
            sampled: 0,
            background: false,
        };
        let lights = env.sample_lights();
        assert_eq!(lights.len(), 8);
        let total: f32 = lights.iter().map(|l| l.color.x).sum();
        assert!((total - 8.0 * PI).abs() < 0.01 * 8.0 * PI, "{total}");
        for l in &lights {
            assert!(
                (l.color.x - PI).abs() < 0.1 * PI,
                "equal energy: {}",
                l.color.x
            );
        }
        // Their directions average to nothing: no side is favoured.
        let mean: Vec3 = lights
            .iter()
            .map(|l| match l.kind {
                LightKind::Directional { direction } => direction,
                _ => unreachable!(),
            })
            .sum::<Vec3>()
            / 8.0;
        assert!(mean.length() < 0.05, "{mean}");
    }

    #[test]
    fn a_bright_disc_becomes_lights_at_the_disc() {
        let (w, h) = (512u32, 256u32);
        let center = Vec3::new(0.3, 0.6, 0.5).normalize();
        let cos_r = 3.0f32.to_radians().cos();
        let mut t = vec![Rgb::ZERO; (w * h) as usize];
        for r in 0..h {
            for c in 0..w {
                if texel_direction(c as f32, r as f32, w, h).dot(center) > cos_r {
                    t[(r * w + c) as usize] = Rgb::new(100.0, 90.0, 80.0);
                }
            }
        }
        let env = Environment {
            file: String::new(),
            map: std::sync::Arc::new(EnvMap::from_texels(w, h, t).unwrap()),
            intensity: 1.0,
            rotation_deg: 0.0,
            lights: 8,
            sampled: 0,
            background: false,
        };
        let lights = env.sample_lights();
        // The disc's irradiance: L · 2π(1 − cos 3°).
        let want = 100.0 * 2.0 * PI * (1.0 - cos_r);
        let got: f32 = lights.iter().map(|l| l.color.x).sum();
        assert!((got / want - 1.0).abs() < 0.03, "{got} vs {want}");
        for l in &lights {
            let LightKind::Directional { direction } = l.kind else {
                unreachable!()
            };
            assert!(direction.normalize().dot(center) > 4.0f32.to_radians().cos());
        }
        // Rotation turns the lights and the lookup together.
        let turned = Environment {
            rotation_deg: 90.0,
            ..env.clone()
        };
        let r = Mat3::from_rotation_y(90f32.to_radians());
        assert!(turned.radiance(r * center).x > 50.0);
        let LightKind::Directional { direction } = turned.sample_lights()[0].kind else {
            unreachable!()
        };
        assert!(direction.normalize().dot(r * center) > 0.99);
    }

    #[test]
    fn bad_maps_are_refused() {
        assert!(EnvMap::from_texels(10, 10, vec![Rgb::ZERO; 100]).is_err());
        let mut t = vec![Rgb::ZERO; 8];
        t[3] = Rgb::new(f32::NAN, 0.0, 0.0);
        let e = EnvMap::from_texels(4, 2, t).unwrap_err();
        assert!(e.contains("(3, 0)"), "{e}");
    }
}
