//! The shading bridge: a tile's shading points through the compiled material and
//! `tress_shading::material::Shader` into pixel values.

use crate::tile::{
    has_bounce, lights_per_point, HeadLight, LightAt, PixelOut, Prepared, TileOut, TilePoints,
    NO_HEAD,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use glam::Vec3;
use tress_shading::Rgb;

use crate::headmap::HeadRadiance;

use crate::ext::{
    CompiledMaterial, ForwardScatter, MaterialScratch, ShadeSample, Shader, ShadingContext,
    SurfaceShadow, TableCache,
};

/// Shading of one fragment's lights, the bridge to the material.
pub(crate) struct Shading<'a> {
    pub(crate) material: &'a CompiledMaterial,
    pub(crate) constant: Option<Shader>,
    pub(crate) cache: &'a TableCache,
    /// How the hair shadows the head: the material's (at the default shading context, for a
    /// varying one).
    pub(crate) head_shadow: SurfaceShadow,
    /// Whether the light the head reflects lights the hair: only with multiple scattering
    /// (it is light that has scattered once already, off the head).
    pub(crate) head_bounce: bool,
}

impl<'a> Shading<'a> {
    /// Prepares `material` for shading (a constant one once for every point).
    pub fn new(material: &'a CompiledMaterial, cache: &'a TableCache) -> Shading<'a> {
        let mut ph = crate::timing::Phases::start();
        let constant = if material.is_constant() {
            material
                .constant_material()
                .map(|m| Shader::for_many_points(m, cache))
        } else {
            None
        };
        let (head_shadow, head_bounce) = match &constant {
            Some(s) => (s.surface_shadow(), s.has_multiple()),
            None => {
                let s = Shader::new(&material.material_at(&ShadingContext::default()), cache);
                (s.surface_shadow(), s.has_multiple())
            }
        };
        ph.mark("shader prep");
        Shading {
            material,
            constant,
            cache,
            head_shadow,
            head_bounce,
        }
    }

    /// A material evaluation state for one tile's points (see [`Shading::shade`]).
    pub(crate) fn scratch(&self) -> MaterialScratch {
        self.material.scratch()
    }

    /// Radiance toward `wo_fiber` (the view direction in the fiber frame) of the hair point,
    /// summed over the lights, per lobe. `scratch` comes from [`Shading::scratch`]: a varying
    /// material is evaluated in it.
    pub(crate) fn shade(
        &self,
        scratch: &mut MaterialScratch,
        ctx: &ShadingContext,
        wo_fiber: Vec3,
        (h, h_half): (f32, f32),
        lights: &[LightAt],
        bounce: Option<&LightAt>,
    ) -> ShadeSample {
        let owned;
        let shader = match &self.constant {
            Some(s) => s,
            None => {
                owned = Shader::new(self.material.material_in(scratch, ctx), self.cache);
                &owned
            }
        };
        let mut out = ShadeSample::default();
        for l in lights {
            if l.irradiance.max_element() <= 0.0 {
                continue;
            }
            // The physical model is averaged over the covered part of the fiber
            // (deterministic: a random h per fragment made it sparkle).
            let s = shader.eval_covered(wo_fiber, l.wi_fiber, ctx.strand, (h, h_half), l.n);
            let e = l.irradiance;
            out.r += s.r * e;
            out.tt += s.tt * e;
            out.trt += s.trt * e;
            out.glint += s.glint * e;
            out.back += s.back * e;
            out.forward += s.forward * e;
        }
        if let Some(l) = bounce.filter(|l| l.irradiance.max_element() > 0.0) {
            // The head is a wide diffuse source, not a point: all its light reaching the
            // point counts as scattered light (with the spread of the hairs between), shaded
            // by the back and forward scattering terms, not by the point-light lobes (which
            // would draw a highlight of the head's center).
            let theta_i = l.wi_fiber.x.clamp(-1.0, 1.0).asin();
            let fs = shader.forward_from_expected_count(theta_i, l.n);
            let fs = ForwardScatter { delta: 0.0, ..fs };
            let s = shader.eval(wo_fiber, l.wi_fiber, ctx.strand, h, &fs);
            let e = l.irradiance;
            out.back += s.back * e;
            out.forward += s.forward * e;
        }
        out
    }
}

/// Shades a tile's gathered points (`nl` lights each) with the material and adds them up
/// per pixel.
#[inline(never)]
pub(crate) fn shade_points(
    shading: &Shading,
    p: &Prepared,
    tp: &TilePoints,
    head: Option<&HeadRadiance>,
    cancel: &AtomicBool,
) -> Option<TileOut> {
    let nl = p.scene.lights.len();
    let stride = lights_per_point(p);
    let bounce = has_bounce(p);
    let mut pixels: Vec<PixelOut> = tp
        .base
        .iter()
        .map(|b| PixelOut {
            lobes: ShadeSample::default(),
            head: if b.head_at == NO_HEAD {
                Rgb::ZERO
            } else {
                let at = b.head_at as usize;
                shade_head(&shading.head_shadow, &tp.head_lights[at..at + nl])
            },
            alpha: b.alpha,
            depth: b.depth,
        })
        .collect();
    let mut scratch = shading.scratch();
    let mut start = 0usize;
    for (i, (out, &end)) in pixels.iter_mut().zip(&tp.ends).enumerate() {
        if i % 64 == 0 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let end = end as usize;
        for j in start..end {
            let pt = &tp.points[j];
            let here = &tp.lights[j * stride..(j + 1) * stride];
            // The head's radiance below the point, with the material's hair shadow.
            let head_light = head.filter(|_| bounce).map(|r| {
                let l = here[nl];
                LightAt {
                    irradiance: l.irradiance * r.at(tp.bounce[j]),
                    ..l
                }
            });
            let s = shading.shade(
                &mut scratch,
                &pt.ctx,
                pt.wo_fiber,
                (pt.h, pt.h_half),
                &here[..nl],
                head_light.as_ref(),
            );
            let w = pt.weight;
            out.lobes.r += s.r * w;
            out.lobes.tt += s.tt * w;
            out.lobes.trt += s.trt * w;
            out.lobes.glint += s.glint * w;
            out.lobes.back += s.back * w;
            out.lobes.forward += s.forward * w;
        }
        start = end;
    }
    Some(TileOut { pixels })
}

/// The head's radiance in a pixel: its lights shadowed by the hair in front with the hair's
/// own visibility (the gaps between hairs, plus the light the hair scatters forward).
pub(crate) fn shade_head(shadow: &SurfaceShadow, lights: &[HeadLight]) -> Rgb {
    lights
        .iter()
        .filter(|l| l.radiance.max_element() > 0.0)
        .map(|l| l.radiance * shadow.transmittance(l.n))
        .sum()
}

/// The head's radiance over its map for `shading`'s material, when the head's reflected light
/// lights the hair (with the head map of `p` and multiple scattering): once per shaded view.
pub(crate) fn head_radiance(shading: &Shading, p: &Prepared) -> Option<HeadRadiance> {
    p.head_map
        .filter(|_| has_bounce(p) && shading.head_bounce)
        .map(|m| m.resolve(&shading.head_shadow))
}

/// The lobe tables shared by every render of the process (keyed on the lobe shapes, bounded
/// in size): a material seen before does not rebuild them.
pub(crate) fn table_cache() -> &'static TableCache {
    static CACHE: OnceLock<TableCache> = OnceLock::new();
    CACHE.get_or_init(TableCache::new)
}
