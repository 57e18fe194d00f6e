//! Painted maps: PNG images decoded once at compile time to linear RGB, sampled bilinearly by
//! root UV with a wrap mode.

use glam::Vec3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::SystemTime;
use tress_shading::num::fast_floor;

/// How texture coordinates outside [0, 1] are folded back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// Tile the image.
    Repeat,
    /// Extend the edge texels.
    Clamp,
    /// Tile, flipping every other copy.
    Mirror,
}

impl Wrap {
    /// The mode called `name` in the JSON (`repeat`, `clamp`, `mirror`).
    pub fn from_name(name: &str) -> Option<Wrap> {
        match name {
            "repeat" => Some(Wrap::Repeat),
            "clamp" => Some(Wrap::Clamp),
            "mirror" => Some(Wrap::Mirror),
            _ => None,
        }
    }

    /// Texel index `i` folded into `0..n`.
    #[inline]
    fn fold(self, i: i64, n: usize) -> usize {
        let n = n as i64;
        let r = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let m = i.rem_euclid(2 * n);
                if m < n {
                    m
                } else {
                    2 * n - 1 - m
                }
            }
        };
        r as usize
    }
}

/// A decoded image: linear RGB texels, row 0 at the top of the image.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// Texels, row-major from the top row.
    pub texels: Vec<Vec3>,
}

/// The sRGB electro-optical transfer function (encoded value → linear).
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The largest texture side, texels.
pub const MAX_TEXTURE_SIDE: u32 = 16384;
/// The most texels a texture may have (8192², 64 Mi): decoded to floats it takes 12 bytes per
/// texel (768 MB) plus the decoder's own buffer.
pub const MAX_TEXTURE_TEXELS: u64 = 8192 * 8192;

/// Refuses an image too large to decode (checked from its header, before decoding).
pub fn check_texture_size(width: u32, height: u32) -> Result<(), String> {
    let texels = u64::from(width) * u64::from(height);
    if width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE || texels > MAX_TEXTURE_TEXELS {
        return Err(format!(
            "the image is {width}×{height} ({texels} texels, {} as linear floats); textures are \
             limited to {MAX_TEXTURE_SIDE} texels a side and {MAX_TEXTURE_TEXELS} texels (8192×8192)",
            tress_io::human_bytes(texels * 12)
        ));
    }
    Ok(())
}

impl Texture {
    /// Decodes `path`; `srgb` converts sRGB-encoded values to linear. The error says why
    /// (missing file with the path looked at, or an undecodable image).
    pub fn load(path: &Path, srgb: bool) -> Result<Texture, String> {
        if !path.exists() {
            return Err(format!("file not found (looked for {})", path.display()));
        }
        let bytes = tress_io::read_bounded(path, tress_io::limits::IMAGE_BYTES)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
            .with_guessed_format()
            .map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
        // The size comes from the header, before anything is decoded: a small file can claim
        // a huge image (a 389 KB PNG of 20000×20000 would need 8 GB as floats).
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
        check_texture_size(w, h).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes[..]))
            .with_guessed_format()
            .map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        limits.max_alloc = Some(MAX_TEXTURE_TEXELS * 16);
        reader.limits(limits);
        let img = reader
            .decode()
            .map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
        let rgb = img.to_rgb32f();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        if w == 0 || h == 0 {
            return Err(format!("{} is an empty image", path.display()));
        }
        let texels = rgb
            .pixels()
            .map(|p| {
                let v = Vec3::new(p.0[0], p.0[1], p.0[2]);
                if srgb {
                    Vec3::new(
                        srgb_to_linear(v.x),
                        srgb_to_linear(v.y),
                        srgb_to_linear(v.z),
                    )
                } else {
                    v
                }
            })
            .collect();
        Ok(Texture {
            width: w,
            height: h,
            texels,
        })
    }

    /// [`Texture::load`] through a process-wide cache keyed by path, encoding, modification
    /// time and size: validating a graph on every edit (the editor does) decodes each image
    /// once, and a repainted file is picked up.
    pub fn load_cached(path: &Path, srgb: bool) -> Result<Arc<Texture>, String> {
        type Key = (PathBuf, bool);
        type Entry = (Option<SystemTime>, u64, Arc<Texture>);
        static CACHE: OnceLock<Mutex<HashMap<Key, Entry>>> = OnceLock::new();
        let stamp = std::fs::metadata(path)
            .map(|m| (m.modified().ok(), m.len()))
            .ok();
        let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
        let key = (path.to_path_buf(), srgb);
        if let Some((modified, len)) = stamp {
            let map = cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((m, l, tex)) = map.get(&key) {
                if *m == modified && *l == len {
                    return Ok(Arc::clone(tex));
                }
            }
        }
        let tex = Arc::new(Texture::load(path, srgb)?);
        if let Some((modified, len)) = stamp {
            let mut map = cache.lock().unwrap_or_else(|e| e.into_inner());
            // A bounded cache: painted maps are few, but a long editor session may see many.
            if map.len() >= 64 {
                map.clear();
            }
            map.insert(key, (modified, len, Arc::clone(&tex)));
        }
        Ok(tex)
    }

    /// Bilinear lookup at (u, v): u left → right, v bottom → top, texel centers at
    /// ((i + ½)/w, 1 − (j + ½)/h).
    #[inline]
    pub fn sample(&self, u: f32, v: f32, wrap: Wrap) -> Vec3 {
        let x = u * self.width as f32 - 0.5;
        let y = (1.0 - v) * self.height as f32 - 0.5;
        // NaN coordinates fall to texel 0 (casts saturate) instead of reading garbage.
        let (x0, y0) = (fast_floor(x), fast_floor(y));
        let (fx, fy) = (x - x0, y - y0);
        let (fx, fy) = (fx.clamp(0.0, 1.0), fy.clamp(0.0, 1.0));
        let (xi, yi) = (x0 as i64, y0 as i64);
        let xa = wrap.fold(xi, self.width);
        let xb = wrap.fold(xi + 1, self.width);
        let ya = wrap.fold(yi, self.height);
        let yb = wrap.fold(yi + 1, self.height);
        let t = |x: usize, y: usize| self.texels[y * self.width + x];
        let top = t(xa, ya) * (1.0 - fx) + t(xb, ya) * fx;
        let bottom = t(xa, yb) * (1.0 - fx) + t(xb, yb) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}
