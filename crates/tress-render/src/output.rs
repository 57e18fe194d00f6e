//! Image files: 8-bit sRGB PNG (with exposure) and single-part multi-channel linear OpenEXR
//! (read back too, for joining bands), both written
//! atomically (`tress_io::write_atomic`: a synced temporary file in the same directory renamed
//! into place, the directory synced), so an interrupted render never leaves a half-written
//! image.

use std::path::{Path, PathBuf};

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
    /// A file could not be read as a tress image (path, cause).
    Read(PathBuf, String),
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OutputError::UnknownAov(n) => {
                write!(f, "unknown AOV {n:?} (expected one of {AOV_NAMES:?})")
            }
            OutputError::Encode(m) => write!(f, "image encoding failed: {m}"),
            OutputError::Io(p, e) => write!(f, "{}: {e}", p.display()),
            OutputError::Read(p, m) => write!(f, "{}: {m}", p.display()),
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
    tress_io::write_atomic(path, &bytes).map_err(|e| OutputError::Io(path.to_path_buf(), e))
}

/// What an OpenEXR file of tress records besides its pixels: string attributes a pipeline can
/// read (`exrheader`, Nuke's metadata) and the windows that place a band in the frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExrInfo {
    /// The material graph's name (attribute `tress/graph`).
    pub graph: String,
    /// The command that renders the whole image (attribute `tress/command`).
    pub command: String,
    /// A hash of every input of the pixels, hex (attribute `tress/settingsHash`): files with
    /// the same hash are parts of the same render.
    pub settings_hash: String,
    /// `K/N` when the file holds horizontal band K of N (attribute `tress/tile`).
    pub tile: Option<String>,
    /// The whole image's size: the display window.
    pub full_size: (u32, u32),
    /// The first row of the pixels the file holds: the data window starts there.
    pub y0: u32,
}

/// The colour AOVs written as `<aov>.R`, `<aov>.G`, `<aov>.B` (beauty is the bare `R,G,B,A`).
const EXR_COLOR_AOVS: [&str; 7] = ["r", "tt", "trt", "glint", "back", "forward", "head"];

/// Attribute names of [`ExrInfo`]'s strings.
const ATTR_GRAPH: &str = "tress/graph";
const ATTR_COMMAND: &str = "tress/command";
const ATTR_HASH: &str = "tress/settingsHash";
const ATTR_TILE: &str = "tress/tile";

/// Encodes the AOVs as one single-part linear float OpenEXR image (ZIP, 32-bit float): beauty
/// as `R, G, B, A` (A the hair's coverage, as a compositor expects of a premultiplied image),
/// every lobe AOV and the head as `<aov>.R/G/B`, depth as `depth.Z`; chromaticities of linear
/// Rec.709; `info`'s strings as attributes. `aovs` are the rows from `info.y0` (the data
/// window) of an image of `info.full_size` (the display window). The attributes are written
/// sorted by name, as OpenEXR itself does, so the same image always gives the same bytes.
pub fn encode_exr(aovs: &Aovs, info: &ExrInfo) -> Result<Vec<u8>, OutputError> {
    use exr::meta::attribute::Chromaticities;
    use exr::prelude::*;
    let (fw, fh) = info.full_size;
    if aovs.width != fw || info.y0 + aovs.height > fh || aovs.height == 0 {
        return Err(OutputError::Encode(format!(
            "a {}x{} band at row {} does not fit a {fw}x{fh} image",
            aovs.width, aovs.height, info.y0
        )));
    }
    let f32s = |v: Vec<f32>| FlatSamples::F32(v);
    // The `exr` crate guesses pLinear from the channel's name (`back.R` would be flagged
    // perceptually linear); these are all plain linear values, OpenEXR's default.
    let linear = |mut c: AnyChannel<FlatSamples>| {
        c.quantize_linearly = false;
        c
    };
    let rgb = |c: &[Rgb], prefix: &str| -> Vec<AnyChannel<FlatSamples>> {
        ["R", "G", "B"]
            .iter()
            .enumerate()
            .map(|(i, ch)| {
                linear(AnyChannel::new(
                    format!("{prefix}{ch}").as_str(),
                    f32s(c.iter().map(|p| p[i]).collect()),
                ))
            })
            .collect()
    };
    let mut channels = rgb(&aovs.beauty, "");
    channels.push(linear(AnyChannel::new("A", f32s(aovs.alpha.clone()))));
    for name in EXR_COLOR_AOVS {
        let c = aovs.rgb(name).expect("a colour AOV");
        channels.extend(rgb(c, &format!("{name}.")));
    }
    channels.push(linear(AnyChannel::new("depth.Z", f32s(aovs.depth.clone()))));

    let mut attrs = LayerAttributes {
        layer_position: Vec2(0, info.y0 as i32),
        software_name: Some(Text::from(concat!("tress ", env!("CARGO_PKG_VERSION")))),
        ..LayerAttributes::default()
    };
    let mut text = |k: &str, v: &str| {
        attrs
            .other
            .insert(Text::from(k), AttributeValue::Text(Text::from(v)));
    };
    text(ATTR_GRAPH, &info.graph);
    text(ATTR_COMMAND, &info.command);
    text(ATTR_HASH, &info.settings_hash);
    if let Some(t) = &info.tile {
        text(ATTR_TILE, t);
    }
    let layer = Layer::new(
        (aovs.width as usize, aovs.height as usize),
        attrs,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut image_attrs =
        ImageAttributes::new(IntegerBounds::from_dimensions((fw as usize, fh as usize)));
    image_attrs.chromaticities = Some(Chromaticities {
        red: Vec2(0.64, 0.33),
        green: Vec2(0.30, 0.60),
        blue: Vec2(0.15, 0.06),
        white: Vec2(0.3127, 0.3290),
    });
    let image = Image::from_layers(image_attrs, vec![layer]);
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| OutputError::Encode(e.to_string()))?;
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes)?;
    Ok(bytes)
}

/// Writes the AOVs as an OpenEXR file (see [`encode_exr`]), atomically.
pub fn write_exr_atomic(path: &Path, aovs: &Aovs, info: &ExrInfo) -> Result<(), OutputError> {
    let bytes = encode_exr(aovs, info)?;
    tress_io::write_atomic(path, &bytes).map_err(|e| OutputError::Io(path.to_path_buf(), e))
}

/// Reorders the attributes of a single-part OpenEXR header by name, in place. The `exr` crate
/// writes its free-form attributes in hash-map order, which changes from run to run; every
/// attribute keeps its bytes and the header its length, so the offset table stays valid.
fn sort_header_attributes(bytes: &mut [u8]) -> Result<(), OutputError> {
    let bad = || OutputError::Encode("malformed OpenEXR header".into());
    const MULTIPART: u8 = 0x10; // bit 12 of the version field: its second byte's bit 4
    if bytes.len() < 8 || bytes[5] & MULTIPART != 0 {
        return Err(bad());
    }
    let nul = |from: usize| -> Result<usize, OutputError> {
        bytes[from..]
            .iter()
            .position(|&b| b == 0)
            .map(|i| from + i)
            .ok_or_else(bad)
    };
    let mut at = 8;
    let mut attrs: Vec<(usize, usize, usize)> = Vec::new(); // (start, name end, end)
    loop {
        let name_end = nul(at)?;
        if name_end == at {
            break;
        }
        let type_end = nul(name_end + 1)?;
        let size_at = type_end + 1;
        let size = bytes
            .get(size_at..size_at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or_else(bad)?;
        let end = size_at + 4 + size;
        if end > bytes.len() {
            return Err(bad());
        }
        attrs.push((at, name_end, end));
        at = end;
    }
    let (start, stop) = (8, at);
    let mut sorted = attrs.clone();
    sorted.sort_by(|a, b| bytes[a.0..a.1].cmp(&bytes[b.0..b.1]));
    let header: Vec<u8> = sorted
        .iter()
        .flat_map(|&(s, _, e)| bytes[s..e].iter().copied())
        .collect();
    bytes[start..stop].copy_from_slice(&header);
    Ok(())
}

/// Reads an OpenEXR file written by [`write_exr_atomic`]: the AOVs of its data window (the
/// background, which the file does not record, is black) and what it records about them.
/// A file without tress's channels or attributes is refused, naming what is missing.
pub fn read_exr(path: &Path) -> Result<(Aovs, ExrInfo), OutputError> {
    use exr::prelude::*;
    let fail = |m: String| OutputError::Read(path.to_path_buf(), m);
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(
            tress_io::read_bounded(path, tress_io::limits::EXR_BYTES)
                .map_err(|e| fail(e.to_string()))?,
        ))
        .map_err(|e| fail(e.to_string()))?;
    if image.layer_data.len() != 1 {
        return Err(fail(format!(
            "{} parts; a tress image has one",
            image.layer_data.len()
        )));
    }
    let layer = &image.layer_data[0];
    let channel = |name: &str| -> std::result::Result<Vec<f32>, OutputError> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .map(|c| c.sample_data.values_as_f32().collect())
            .ok_or_else(|| fail(format!("no channel {name}: not an image written by tress")))
    };
    let rgb = |prefix: &str| -> std::result::Result<Vec<Rgb>, OutputError> {
        let (r, g, b) = (
            channel(&format!("{prefix}R"))?,
            channel(&format!("{prefix}G"))?,
            channel(&format!("{prefix}B"))?,
        );
        Ok((0..r.len()).map(|i| Rgb::new(r[i], g[i], b[i])).collect())
    };
    let text = |name: &str| -> Option<String> {
        match layer.attributes.other.get(&Text::from(name)) {
            Some(AttributeValue::Text(t)) => Some(t.to_string()),
            _ => None,
        }
    };
    let need = |name: &str| {
        text(name).ok_or_else(|| {
            fail(format!(
                "no attribute {name}: not an image written by tress"
            ))
        })
    };
    let display = image.attributes.display_window;
    let pos = layer.attributes.layer_position;
    if display.position != Vec2(0, 0)
        || pos.x() != 0
        || pos.y() < 0
        || layer.size.width() != display.size.width()
    {
        return Err(fail("its data window is not a band of full rows".into()));
    }
    let aovs = Aovs {
        width: layer.size.width() as u32,
        height: layer.size.height() as u32,
        beauty: rgb("")?,
        r: rgb("r.")?,
        tt: rgb("tt.")?,
        trt: rgb("trt.")?,
        glint: rgb("glint.")?,
        back: rgb("back.")?,
        forward: rgb("forward.")?,
        head: rgb("head.")?,
        alpha: channel("A")?,
        depth: channel("depth.Z")?,
        background: Rgb::ZERO,
    };
    let info = ExrInfo {
        graph: need(ATTR_GRAPH)?,
        command: need(ATTR_COMMAND)?,
        settings_hash: need(ATTR_HASH)?,
        tile: text(ATTR_TILE),
        full_size: (display.size.width() as u32, display.size.height() as u32),
        y0: pos.y() as u32,
    };
    Ok((aovs, info))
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
