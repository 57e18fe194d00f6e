//! Image files: 8-bit sRGB PNG (with exposure) and multi-layer linear OpenEXR, both written
//! atomically (a temporary file in the same directory, then a rename), so an interrupted
//! render never leaves a half-written image.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use tress_shading::Rgb;

use crate::{Aovs, AOV_NAMES};

/// Why an image could not be written.
#[derive(Debug)]
pub enum OutputError {
    /// The AOV name is not one of [`AOV_NAMES`].
    UnknownAov(String),
    /// Encoding failed.
    Encode(String),
    /// The file system refused (path, cause).
    Io(PathBuf, std::io::Error),
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OutputError::UnknownAov(n) => {
                write!(f, "unknown AOV {n:?} (expected one of {AOV_NAMES:?})")
            }
            OutputError::Encode(m) => write!(f, "image encoding failed: {m}"),
            OutputError::Io(p, e) => write!(f, "{}: {e}", p.display()),
        }
    }
}

impl std::error::Error for OutputError {}

/// Linear → sRGB transfer, clamped to [0, 1].
#[inline]
pub(crate) fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

#[inline]
fn to_u8(v: f32) -> u8 {
    (v * 255.0 + 0.5).clamp(0.0, 255.0) as u8
}

/// The 8-bit RGB pixels of an AOV: colors exposed by `2^exposure_stops` then sRGB encoded;
/// `alpha` as linear gray; `depth` normalized (near white, far dark, empty black).
pub fn aov_rgb8(aovs: &Aovs, name: &str, exposure_stops: f32) -> Result<Vec<u8>, OutputError> {
    let mut out = Vec::with_capacity(aovs.beauty.len() * 3);
    if let Some(c) = aovs.rgb(name) {
        let k = exposure_stops.exp2();
        for p in c {
            let q: Rgb = *p * k;
            out.extend(q.to_array().map(|v| to_u8(linear_to_srgb(v))));
        }
    } else if name == "alpha" {
        for &a in &aovs.alpha {
            out.extend([to_u8(a.clamp(0.0, 1.0)); 3]);
        }
    } else if name == "depth" {
        let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
        for &d in aovs.depth.iter().filter(|d| **d > 0.0) {
            lo = lo.min(d);
            hi = hi.max(d);
        }
        let span = (hi - lo).max(1e-6);
        for &d in &aovs.depth {
            let g = if d > 0.0 {
                1.0 - 0.8 * (d - lo) / span
            } else {
                0.0
            };
            out.extend([to_u8(g); 3]);
        }
    } else {
        return Err(OutputError::UnknownAov(name.to_string()));
    }
    Ok(out)
}

/// An AOV encoded as PNG bytes (see [`aov_rgb8`]).
pub fn encode_png(aovs: &Aovs, name: &str, exposure_stops: f32) -> Result<Vec<u8>, OutputError> {
    let rgb = aov_rgb8(aovs, name, exposure_stops)?;
    let mut bytes = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut bytes);
    image::ImageEncoder::write_image(
        enc,
        &rgb,
        aovs.width,
        aovs.height,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| OutputError::Encode(e.to_string()))?;
    Ok(bytes)
}

/// Writes one AOV as an 8-bit sRGB PNG, atomically.
pub fn write_png_atomic(
    path: &Path,
    aovs: &Aovs,
    name: &str,
    exposure_stops: f32,
) -> Result<(), OutputError> {
    let bytes = encode_png(aovs, name, exposure_stops)?;
    write_atomic(path, |tmp| {
        let mut f = std::fs::File::create(tmp)?;
        f.write_all(&bytes)?;
        f.sync_all()
    })
}

/// Writes every AOV as one layer of a linear float OpenEXR file (ZIP compressed), atomically:
/// color AOVs as layers with R, G, B channels, `alpha` as channel A, `depth` as channel Z.
pub fn write_exr_atomic(path: &Path, aovs: &Aovs) -> Result<(), OutputError> {
    use exr::prelude::*;
    let size = (aovs.width as usize, aovs.height as usize);
    let mut layers = Vec::new();
    for name in AOV_NAMES {
        let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = if let Some(c) = aovs.rgb(name) {
            let ch = |i: usize| FlatSamples::F32(c.iter().map(|p| p[i]).collect());
            SmallVec::from_vec(vec![
                AnyChannel::new("R", ch(0)),
                AnyChannel::new("G", ch(1)),
                AnyChannel::new("B", ch(2)),
            ])
        } else {
            let (ch, v) = if name == "alpha" {
                ("A", &aovs.alpha)
            } else {
                ("Z", &aovs.depth)
            };
            SmallVec::from_vec(vec![AnyChannel::new(ch, FlatSamples::F32(v.clone()))])
        };
        layers.push(Layer::new(
            size,
            LayerAttributes::named(name),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(channels),
        ));
    }
    let image = Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions(size)),
        layers,
    );
    write_atomic(path, |tmp| {
        image
            .write()
            .to_file(tmp)
            .map_err(|e| std::io::Error::other(e.to_string()))
    })
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes through `f` into a temporary sibling of `path`, then renames it into place; the
/// temporary file is removed on failure.
fn write_atomic(
    path: &Path,
    f: impl FnOnce(&Path) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        OutputError::Io(path.to_path_buf(), std::io::Error::other("not a file path"))
    })?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let r = f(&tmp).and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = r {
        let _ = std::fs::remove_file(&tmp);
        return Err(OutputError::Io(path.to_path_buf(), e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_transfer_matches_reference_points() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        // 18% grey encodes to about 0.4613.
        assert!((linear_to_srgb(0.18) - 0.4613).abs() < 1e-3);
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
    }
}
