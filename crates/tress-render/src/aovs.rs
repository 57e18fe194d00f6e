//! The per-lobe AOV images a render produces, assembled from the tiles' pixels.

use crate::tile::PixelOut;
use rayon::prelude::*;
use tress_shading::Rgb;

/// Names of the image outputs, in EXR layer order.
pub const AOV_NAMES: [&str; 10] = [
    "beauty", "r", "tt", "trt", "glint", "back", "forward", "head", "alpha", "depth",
];

/// The rendered images, linear, row-major from the top left.
///
/// `beauty = r + tt + trt + glint + back + forward + head + background·(1 − alpha)`: the six
/// lobe AOVs are the hair's radiance (premultiplied by coverage), `head` is the diffuse head
/// occluder; with no head and a black background the lobes add up to the beauty exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Aovs {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The final image (includes the background).
    pub beauty: Vec<Rgb>,
    /// Primary highlight R.
    pub r: Vec<Rgb>,
    /// Transmission TT.
    pub tt: Vec<Rgb>,
    /// Secondary highlight TRT (without glints).
    pub trt: Vec<Rgb>,
    /// Glints.
    pub glint: Vec<Rgb>,
    /// Dual scattering back scattering.
    pub back: Vec<Rgb>,
    /// Dual scattering forward scattering.
    pub forward: Vec<Rgb>,
    /// The head occluder's diffuse shading.
    pub head: Vec<Rgb>,
    /// Coverage in [0, 1].
    pub alpha: Vec<f32>,
    /// Camera depth of the nearest fragment (scene units along the view axis), 0 where empty.
    pub depth: Vec<f32>,
    /// The background color the beauty was composited over.
    pub background: Rgb,
}

impl Aovs {
    /// Gathers the per-pixel results `at(x, y)` into the AOV images, row by row in parallel.
    pub(crate) fn assemble<'a>(
        width: u32,
        height: u32,
        background: Rgb,
        at: impl Fn(usize, usize) -> &'a PixelOut + Sync,
    ) -> Aovs {
        let w = width as usize;
        let n = w * height as usize;
        // Placeholders, every one overwritten below; filled in parallel (a serial fill of the
        // eight color images was a measurable serial step).
        let filled = |v: Rgb| {
            let mut out = Vec::with_capacity(n);
            out.par_extend(rayon::iter::repeat_n(v, n));
            out
        };
        let mut a = Aovs {
            width,
            height,
            beauty: filled(background),
            r: filled(Rgb::ZERO),
            tt: filled(Rgb::ZERO),
            trt: filled(Rgb::ZERO),
            glint: filled(Rgb::ZERO),
            back: filled(Rgb::ZERO),
            forward: filled(Rgb::ZERO),
            head: filled(Rgb::ZERO),
            alpha: vec![0.0; n],
            depth: vec![0.0; n],
            background,
        };
        if w == 0 {
            return a;
        }
        (
            a.beauty.par_chunks_mut(w),
            a.r.par_chunks_mut(w),
            a.tt.par_chunks_mut(w),
            a.trt.par_chunks_mut(w),
            a.glint.par_chunks_mut(w),
            a.back.par_chunks_mut(w),
            a.forward.par_chunks_mut(w),
            a.head.par_chunks_mut(w),
            a.alpha.par_chunks_mut(w),
            a.depth.par_chunks_mut(w),
        )
            .into_par_iter()
            .enumerate()
            .for_each(
                |(y, (beauty, r, tt, trt, glint, back, forward, head, alpha, depth))| {
                    for x in 0..w {
                        let p = at(x, y);
                        let l = &p.lobes;
                        r[x] = l.r;
                        tt[x] = l.tt;
                        trt[x] = l.trt;
                        glint[x] = l.glint;
                        back[x] = l.back;
                        forward[x] = l.forward;
                        head[x] = p.head;
                        alpha[x] = p.alpha;
                        depth[x] = p.depth;
                        beauty[x] = l.r
                            + l.tt
                            + l.trt
                            + l.glint
                            + l.back
                            + l.forward
                            + p.head
                            + background * (1.0 - p.alpha);
                    }
                },
            );
        a
    }

    /// A color AOV by name (`beauty`, `r`, `tt`, `trt`, `glint`, `back`, `forward`, `head`).
    pub fn rgb(&self, name: &str) -> Option<&[Rgb]> {
        Some(match name {
            "beauty" => &self.beauty,
            "r" => &self.r,
            "tt" => &self.tt,
            "trt" => &self.trt,
            "glint" => &self.glint,
            "back" => &self.back,
            "forward" => &self.forward,
            "head" => &self.head,
            _ => return None,
        })
    }

    /// The rows `y0..y1` of the images (a band of the picture), as images of their own.
    pub fn rows(&self, y0: u32, y1: u32) -> Aovs {
        let w = self.width as usize;
        let (a, b) = (y0 as usize * w, y1 as usize * w);
        Aovs {
            width: self.width,
            height: y1 - y0,
            beauty: self.beauty[a..b].to_vec(),
            r: self.r[a..b].to_vec(),
            tt: self.tt[a..b].to_vec(),
            trt: self.trt[a..b].to_vec(),
            glint: self.glint[a..b].to_vec(),
            back: self.back[a..b].to_vec(),
            forward: self.forward[a..b].to_vec(),
            head: self.head[a..b].to_vec(),
            alpha: self.alpha[a..b].to_vec(),
            depth: self.depth[a..b].to_vec(),
            background: self.background,
        }
    }

    /// Joins bands top to bottom into one image (the inverse of [`Aovs::rows`]); `None` if
    /// there are none or their widths differ.
    pub fn stack(bands: &[Aovs]) -> Option<Aovs> {
        let first = bands.first()?;
        if bands.iter().any(|b| b.width != first.width) {
            return None;
        }
        let cat_rgb = |f: fn(&Aovs) -> &Vec<Rgb>| bands.iter().flat_map(f).copied().collect();
        let cat = |f: fn(&Aovs) -> &Vec<f32>| bands.iter().flat_map(f).copied().collect();
        Some(Aovs {
            width: first.width,
            height: bands.iter().map(|b| b.height).sum(),
            beauty: cat_rgb(|a| &a.beauty),
            r: cat_rgb(|a| &a.r),
            tt: cat_rgb(|a| &a.tt),
            trt: cat_rgb(|a| &a.trt),
            glint: cat_rgb(|a| &a.glint),
            back: cat_rgb(|a| &a.back),
            forward: cat_rgb(|a| &a.forward),
            head: cat_rgb(|a| &a.head),
            alpha: cat(|a| &a.alpha),
            depth: cat(|a| &a.depth),
            background: first.background,
        })
    }

    /// A scalar AOV by name (`alpha`, `depth`).
    pub fn scalar(&self, name: &str) -> Option<&[f32]> {
        match name {
            "alpha" => Some(&self.alpha),
            "depth" => Some(&self.depth),
            _ => None,
        }
    }
}
