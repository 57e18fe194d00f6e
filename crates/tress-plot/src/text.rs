//! Label text: glyphs of the embedded DejaVu Sans rasterized with fontdue and blended into the
//! pixmap by hand (tiny-skia draws no text).

use std::sync::OnceLock;
use tiny_skia::Pixmap;

/// The embedded font (DejaVu Sans, Bitstream Vera license: see `assets/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn font() -> &'static fontdue::Font {
    static FONT: OnceLock<fontdue::Font> = OnceLock::new();
    FONT.get_or_init(|| {
        // The bytes are compiled in and known good; a parse failure is a build defect that
        // every test would catch on the first label.
        fontdue::Font::from_bytes(FONT_BYTES, fontdue::FontSettings::default())
            .expect("embedded DejaVu Sans parses")
    })
}

/// Whether the embedded font has a glyph for `c` (tests use it to keep labels drawable).
pub fn has_glyph(c: char) -> bool {
    font().has_glyph(c)
}

/// Horizontal alignment of a label relative to its anchor x.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Align {
    Left,
    Center,
    Right,
}

/// Width in pixels of `s` at `size_px`.
pub(crate) fn width(s: &str, size_px: f32) -> f32 {
    let f = font();
    let mut w = 0.0;
    let mut prev: Option<char> = None;
    for c in s.chars() {
        if let Some(p) = prev {
            w += f.horizontal_kern(p, c, size_px).unwrap_or(0.0);
        }
        w += f.metrics(c, size_px).advance_width;
        prev = Some(c);
    }
    w
}

/// Height of capitals above the baseline at `size_px` (for vertical centering).
pub(crate) fn cap_height(size_px: f32) -> f32 {
    0.73 * size_px
}

/// Draws `s` with its baseline at `baseline_y`, aligned to `x`, in the opaque color `rgb`
/// (sRGB bytes). Glyph origins are rounded to whole pixels so output is identical everywhere.
pub(crate) fn draw(
    pm: &mut Pixmap,
    s: &str,
    x: f32,
    baseline_y: f32,
    size_px: f32,
    rgb: [u8; 3],
    align: Align,
) {
    let f = font();
    let w = width(s, size_px);
    let mut pen = match align {
        Align::Left => x,
        Align::Center => x - 0.5 * w,
        Align::Right => x - w,
    };
    let base = baseline_y.round() as i32;
    let mut prev: Option<char> = None;
    for c in s.chars() {
        if let Some(p) = prev {
            pen += f.horizontal_kern(p, c, size_px).unwrap_or(0.0);
        }
        let (m, cov) = f.rasterize(c, size_px);
        let gx = pen.round() as i32 + m.xmin;
        let gy = base - m.height as i32 - m.ymin;
        blend_coverage(pm, gx, gy, m.width, m.height, &cov, rgb);
        pen += m.advance_width;
        prev = Some(c);
    }
}

/// Blends a coverage bitmap in `rgb` over the pixmap at (x0, y0), clipping to its bounds.
fn blend_coverage(pm: &mut Pixmap, x0: i32, y0: i32, w: usize, h: usize, cov: &[u8], rgb: [u8; 3]) {
    let (pw, ph) = (pm.width() as i32, pm.height() as i32);
    let data = pm.data_mut();
    for row in 0..h as i32 {
        let y = y0 + row;
        if y < 0 || y >= ph {
            continue;
        }
        for col in 0..w as i32 {
            let x = x0 + col;
            if x < 0 || x >= pw {
                continue;
            }
            let a = u32::from(cov[(row as usize) * w + col as usize]);
            if a == 0 {
                continue;
            }
            let i = ((y * pw + x) * 4) as usize;
            // Premultiplied RGBA: blending an opaque color keeps premultiplication exact.
            for k in 0..3 {
                let d = u32::from(data[i + k]);
                data[i + k] = ((u32::from(rgb[k]) * a + d * (255 - a) + 127) / 255) as u8;
            }
            let da = u32::from(data[i + 3]);
            data[i + 3] = ((255 * a + da * (255 - a) + 127) / 255) as u8;
        }
    }
}
