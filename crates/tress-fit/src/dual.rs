//! Fitting the dual-scattering adjustments (`dual_scattering`'s forward and back colors and
//! intensities, back shift and width) of a fitted AFC material to the physical material's own
//! dual scattering.
//!
//! The error is the relative L2 norm (as in [`crate::physical`]) of the multiple-scattering
//! parts — back plus forward scattering, both in the renderer's form: the physical model
//! averaged over the fiber, an expected number n of hairs toward the light (a Poisson count,
//! as the deep opacity maps give) — over the 16³ direction-pair rule and n ∈ {0.5, 2, 8}.
//! With the lobes fixed, the forward part is linear in C_Forward·I_Forward and the back part
//! in C_Back·I_Back (per channel), so for every back shift and width of a grid the weights are
//! solved exactly by least squares; the grid point with the least error wins. Deterministic.

use crate::quadrature;
use glam::Vec3;
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, MultipleParams, TableCache};
use tress_shading::material::{Material, Shader};
use tress_shading::physical::PhysicalParams;

/// Expected hair counts toward the light the error integrates over.
const HAIR_COUNTS: [f32; 3] = [0.5, 2.0, 8.0];
/// Back-scattering shifts tried (degrees).
const BACK_SHIFTS: [f32; 9] = [-10.0, -7.5, -5.0, -2.5, 0.0, 2.5, 5.0, 7.5, 10.0];
/// Back-scattering widths tried (degrees; negative narrows).
const BACK_WIDTHS: [f32; 7] = [-5.0, -2.5, 0.0, 2.5, 5.0, 7.5, 10.0];

/// The fitted adjustments and their errors.
#[derive(Clone, Copy, Debug)]
pub struct DualFit {
    /// The dual-scattering controls to write.
    pub multiple: MultipleParams,
    /// Relative L2 error of back + forward with the physical material's adjustments left at
    /// their defaults (C = 1, I = 1, no shift or width).
    pub start_error: f64,
    /// Relative L2 error with the fitted adjustments.
    pub error: f64,
}

/// Back and forward parts per sample (channel-major triples), for a shader.
fn parts(shader: &Shader) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<f64>) {
    let pairs = quadrature::fit_pairs();
    let mut back = Vec::with_capacity(pairs.len() * HAIR_COUNTS.len());
    let mut fwd = Vec::with_capacity(back.capacity());
    let mut w = Vec::with_capacity(back.capacity());
    for p in &pairs {
        for &n in &HAIR_COUNTS {
            let s = shader.eval_covered(p.wo, p.wi, 0, (0.0, 1.0), n);
            back.push([s.back.x as f64, s.back.y as f64, s.back.z as f64]);
            fwd.push([s.forward.x as f64, s.forward.y as f64, s.forward.z as f64]);
            w.push(p.weight);
        }
    }
    (back, fwd, w)
}

fn rel_error(
    w: &[f64],
    phys: (&[[f64; 3]], &[[f64; 3]]),
    afc: (&[[f64; 3]], &[[f64; 3]]),
    k: ([f64; 3], [f64; 3]),
) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for i in 0..w.len() {
        for c in 0..3 {
            let p = phys.0[i][c] + phys.1[i][c];
            let a = k.0[c] * afc.0[i][c] + k.1[c] * afc.1[i][c];
            e += w[i] * (a - p) * (a - p);
            n += w[i] * p * p;
        }
    }
    if n > 0.0 {
        (e / n).sqrt()
    } else {
        e.sqrt()
    }
}

/// Least-squares weights per channel of a basis against a target.
fn ls_weights(w: &[f64], basis: &[[f64; 3]], target: &[[f64; 3]]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..w.len() {
            num += w[i] * basis[i][c] * target[i][c];
            den += w[i] * basis[i][c] * basis[i][c];
        }
        *o = if den > 0.0 { (num / den).max(0.0) } else { 1.0 };
    }
    out
}

fn split(w: [f64; 3]) -> (Vec3, f32) {
    let m = w[0].max(w[1]).max(w[2]);
    if m <= 0.0 {
        return (Vec3::ONE, 0.0);
    }
    let r = |v: f64| crate::model::round_sig(v, 5) as f32;
    (Vec3::new(r(w[0] / m), r(w[1] / m), r(w[2] / m)), r(m))
}

/// Fits the adjustments of `single` (the fitted lobes, linked) to the dual scattering of the
/// physical fiber `p` with the controls `phys_multiple` (its d_f, d_b and normalization are
/// kept).
pub fn fit_dual(p: &PhysicalParams, phys_multiple: &MultipleParams, single: &AfcParams) -> DualFit {
    let cache = TableCache::new();
    let phys = Shader::for_many_points(
        &Material::Physical {
            params: *p,
            multiple: Some(*phys_multiple),
        },
        &cache,
    );
    let (pb, pf, w) = parts(&phys);
    let base = MultipleParams {
        d_f: phys_multiple.d_f,
        d_b: phys_multiple.d_b,
        normalization: phys_multiple.normalization,
        ..MultipleParams::default()
    };
    let afc_parts = |m: &MultipleParams| {
        let s = Shader::for_many_points(
            &Material::Afc(AfcMaterial {
                single: *single,
                multiple: Some(*m),
            }),
            &cache,
        );
        parts(&s)
    };
    let (b0, f0, _) = afc_parts(&base);
    let start_error = rel_error(&w, (&pb, &pf), (&b0, &f0), ([1.0; 3], [1.0; 3]));
    let kf = ls_weights(&w, &f0, &pf);
    let mut best = (f64::INFINITY, base);
    for &shift in &BACK_SHIFTS {
        for &width in &BACK_WIDTHS {
            let m = MultipleParams {
                back_shift_deg: shift,
                back_width_deg: width,
                ..base
            };
            let (b, f, _) = afc_parts(&m);
            let kb = ls_weights(&w, &b, &pb);
            // Written rounded: measure what is written.
            let (bc, bi) = split(kb);
            let (fc, fi) = split(kf);
            let m = MultipleParams {
                back_color: bc,
                back_intensity: bi,
                forward_color: fc,
                forward_intensity: fi,
                ..m
            };
            let kb = [0, 1, 2].map(|c| (bc[c] * bi) as f64);
            let kf = [0, 1, 2].map(|c| (fc[c] * fi) as f64);
            let e = rel_error(&w, (&pb, &pf), (&b, &f), (kb, kf));
            if e < best.0 {
                best = (e, m);
            }
        }
    }
    DualFit {
        multiple: best.1,
        start_error,
        error: best.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_adjustments_beat_the_defaults() {
        let p = PhysicalParams::default();
        let single = crate::fit_physical(&p).unwrap().afc;
        let fit = fit_dual(&p, &MultipleParams::default(), &single);
        assert!(fit.error < fit.start_error, "{fit:?}");
        assert!(fit.error.is_finite() && fit.multiple.validate().is_ok());
    }
}
