//! The AFC single scattering in f64 with its analytic derivatives, over a packed parameter
//! vector: what the physical fit's Levenberg–Marquardt steps differentiate.
//!
//! The model is `tress_shading::afc` exactly (the tests hold it to `PreparedAfc` within f32
//! rounding) except for the glints, which are **averaged over strands**: the per-strand
//! glint half angle G is uniform in [G_min, G_max], so the strand average of
//! `exp(−(G − |φ|)²/(2γ_G²))` is the closed form
//! `N̄_G = γ_G √(π/2) [erf(b/√2) − erf(a/√2)] / (G_max − G_min)`, `a, b = (G_min|max − |φ|)/γ_G`.
//!
//! Packing: a color times an intensity is one weight per channel (the look depends only on the
//! product), so each lobe has three log-weights; widths are log-radians (always positive);
//! shifts are radians; the glint range is a center and a log half-span.

use glam::Vec3;
use tress_shading::afc::{AfcParams, Glints, Lobe, TtLobe, MIN_WIDTH_DEG};
use tress_shading::frame::PairAngles;

/// Number of packed parameters.
pub const PARAM_COUNT: usize = 22;

/// Which lobe a packed parameter belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LobeId {
    /// Primary highlight R.
    R,
    /// Transmission TT.
    Tt,
    /// Secondary highlight TRT minus glints.
    Trt,
    /// Glints (their own weights, azimuthal width and angle range; the shape is TRT's).
    Glint,
}

/// The indices of each lobe's parameters in the packed vector.
pub fn lobe_params(l: LobeId) -> std::ops::Range<usize> {
    match l {
        LobeId::R => 0..5,
        LobeId::Tt => 5..11,
        LobeId::Trt => 11..16,
        LobeId::Glint => 16..22,
    }
}

/// Names of the packed parameters (for messages and tests).
pub const PARAM_NAMES: [&str; PARAM_COUNT] = [
    "r.weight.r",
    "r.weight.g",
    "r.weight.b",
    "r.shift",
    "r.width",
    "tt.weight.r",
    "tt.weight.g",
    "tt.weight.b",
    "tt.shift",
    "tt.width",
    "tt.azimuthal_width",
    "trt.weight.r",
    "trt.weight.g",
    "trt.weight.b",
    "trt.shift",
    "trt.width",
    "glints.weight.r",
    "glints.weight.g",
    "glints.weight.b",
    "glints.azimuthal_width",
    "glints.angle_center",
    "glints.angle_half_span",
];

/// Smallest weight a packed parameter represents (ln of it is the floor of a log-weight): an
/// AFC lobe that is off (weight 0) packs to this.
pub const MIN_WEIGHT: f64 = 1e-12;
/// Smallest width packed (radians): [`MIN_WIDTH_DEG`], as the shading code clamps.
fn min_width() -> f64 {
    (MIN_WIDTH_DEG as f64).to_radians()
}
/// Smallest glint half-span packed (radians): 0.01°, where the closed form is still exact to
/// f64 rounding.
const MIN_HALF_SPAN: f64 = 1.745e-4;

/// The AFC lobes as the model reads them: weights C·I per channel, angles in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// R: weight per channel, shift, width.
    pub r: ([f64; 3], f64, f64),
    /// TT: weight, shift, width, azimuthal width.
    pub tt: ([f64; 3], f64, f64, f64),
    /// TRT: weight, shift, width.
    pub trt: ([f64; 3], f64, f64),
    /// Glints: weight C_G·I_TRT·I_G, azimuthal width, center and half-span of the angle range.
    pub glint: ([f64; 3], f64, f64, f64),
}

fn rgb(v: Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

impl Model {
    /// The model of an AFC parameter set (exact: nothing is fitted here).
    pub fn from_afc(p: &AfcParams) -> Model {
        let w = |d: f32| (d.max(MIN_WIDTH_DEG) as f64).to_radians();
        let (lo, hi) = if p.glints.angle_min <= p.glints.angle_max {
            (p.glints.angle_min, p.glints.angle_max)
        } else {
            (p.glints.angle_max, p.glints.angle_min)
        };
        let glint_w = p.glint_color() * (p.trt.intensity * p.glints.intensity);
        Model {
            r: (
                rgb(p.r.color * p.r.intensity),
                (p.r.shift as f64).to_radians(),
                w(p.r.width),
            ),
            tt: (
                rgb(p.tt.color * p.tt.intensity),
                (p.tt.shift as f64).to_radians(),
                w(p.tt.width),
                w(p.tt.azimuthal_width),
            ),
            trt: (
                rgb(p.trt.color * p.trt.intensity),
                (p.trt.shift as f64).to_radians(),
                w(p.trt.width),
            ),
            glint: (
                rgb(glint_w),
                w(p.glints.azimuthal_width),
                0.5 * ((lo as f64) + (hi as f64)).to_radians(),
                (0.5 * ((hi as f64) - (lo as f64)).to_radians()).max(MIN_HALF_SPAN),
            ),
        }
    }

    /// The packed parameter vector.
    pub fn pack(&self) -> [f64; PARAM_COUNT] {
        let lw = |w: f64| w.max(MIN_WEIGHT).ln();
        let lr = |w: f64| w.max(min_width()).ln();
        let mut x = [0.0; PARAM_COUNT];
        for c in 0..3 {
            x[c] = lw(self.r.0[c]);
            x[5 + c] = lw(self.tt.0[c]);
            x[11 + c] = lw(self.trt.0[c]);
            x[16 + c] = lw(self.glint.0[c]);
        }
        x[3] = self.r.1;
        x[4] = lr(self.r.2);
        x[8] = self.tt.1;
        x[9] = lr(self.tt.2);
        x[10] = lr(self.tt.3);
        x[14] = self.trt.1;
        x[15] = lr(self.trt.2);
        x[19] = lr(self.glint.1);
        x[20] = self.glint.2;
        x[21] = self.glint.3.max(MIN_HALF_SPAN).ln();
        x
    }

    /// The model of a packed vector. Log-parameters are clamped to a finite range, so no
    /// step of an optimizer can produce an infinite or zero width.
    pub fn unpack(x: &[f64]) -> Model {
        use std::f64::consts::{FRAC_PI_2, PI};
        let ew = |v: f64| v.clamp(MIN_WEIGHT.ln(), 20.0).exp();
        // Longitudinal widths up to 90°, azimuthal ones up to 180°: wider is flat anyway.
        let er = |v: f64, max: f64| v.clamp(min_width().ln(), max.ln()).exp();
        let shift = |v: f64| v.clamp(-FRAC_PI_2, FRAC_PI_2);
        let w3 = |i: usize| [ew(x[i]), ew(x[i + 1]), ew(x[i + 2])];
        Model {
            r: (w3(0), shift(x[3]), er(x[4], FRAC_PI_2)),
            tt: (w3(5), shift(x[8]), er(x[9], FRAC_PI_2), er(x[10], PI)),
            trt: (w3(11), shift(x[14]), er(x[15], FRAC_PI_2)),
            glint: (
                w3(16),
                er(x[19], FRAC_PI_2),
                x[20].clamp(0.0, PI),
                x[21].clamp(MIN_HALF_SPAN.ln(), FRAC_PI_2.ln()).exp(),
            ),
        }
    }

    /// The AFC parameter set of this model: each weight split into a color with maximum 1
    /// and an intensity (a zero weight keeps a white color), the glint intensity relative
    /// to TRT's, degrees rounded to `digits` significant digits (so the written file is
    /// what the reported error measured). `seed` is the glint seed.
    pub fn to_afc(&self, seed: u32, digits: i32) -> AfcParams {
        let round = |v: f64| round_sig(v, digits) as f32;
        let split = |w: [f64; 3]| -> (Vec3, f64) {
            let m = w[0].max(w[1]).max(w[2]);
            if m <= MIN_WEIGHT {
                (Vec3::ONE, 0.0)
            } else {
                (
                    Vec3::new(round(w[0] / m), round(w[1] / m), round(w[2] / m)),
                    round_sig(m, digits),
                )
            }
        };
        let deg = |r: f64| round(r.to_degrees());
        let (rc, ri) = split(self.r.0);
        let (tc, ti) = split(self.tt.0);
        let (trc, tri) = split(self.trt.0);
        let (gc, gm) = split(self.glint.0);
        let gi = if tri > 0.0 { gm / tri } else { 0.0 };
        // Glints the fit switched off (below a thousandth of TRT) are written as off with the
        // default shape, not as the degenerate shape the optimizer left them in.
        let glints = if gi < 1e-3 {
            Glints {
                intensity: 0.0,
                ..Glints::default()
            }
        } else {
            Glints {
                color: Some(gc),
                intensity: round(gi),
                azimuthal_width: deg(self.glint.1),
                angle_min: deg(self.glint.2 - self.glint.3),
                angle_max: deg(self.glint.2 + self.glint.3),
            }
        };
        AfcParams {
            r: Lobe {
                color: rc,
                intensity: ri as f32,
                shift: deg(self.r.1),
                width: deg(self.r.2),
            },
            tt: TtLobe {
                color: tc,
                intensity: ti as f32,
                shift: deg(self.tt.1),
                width: deg(self.tt.2),
                azimuthal_width: deg(self.tt.3),
            },
            trt: Lobe {
                color: trc,
                intensity: tri as f32,
                shift: deg(self.trt.1),
                width: deg(self.trt.2),
            },
            glints,
            seed,
        }
    }

    /// The four parts (R, TT, TRT, glints averaged over strands) of P at one pair, per
    /// channel.
    pub fn eval(&self, a: &PairAngles) -> [[f64; 3]; 4] {
        let mut out = [[0.0; 3]; 4];
        self.eval_with(a, &mut out, None);
        out
    }

    /// [`Model::eval`], and with `jac` also ∂(part, channel)/∂x for the packed parameters
    /// (`jac[part][channel][param]`; entries of other lobes are left untouched, so the
    /// caller zeroes them once).
    pub fn eval_with(
        &self,
        a: &PairAngles,
        out: &mut [[f64; 3]; 4],
        jac: Option<&mut [[[f64; PARAM_COUNT]; 3]; 4]>,
    ) {
        use std::f64::consts::PI;
        let th = a.theta_h as f64;
        let phi = a.abs_phi as f64;
        let to_pi = a.phi_to_pi as f64;
        let k = a.projection as f64;
        let n_r = a.cos_half_phi as f64;
        let gauss = |x: f64, mu: f64, s: f64| {
            let d = x - mu;
            let e = (-0.5 * d * d / (s * s)).exp();
            // value, ∂/∂mu / value, ∂/∂ln s / value
            (e, d / (s * s), d * d / (s * s))
        };
        let (g_r, dr_a, dr_b) = gauss(th, self.r.1, self.r.2);
        let (g_tt, dt_a, dt_b) = gauss(th, self.tt.1, self.tt.2);
        let (n_tt, _, dt_g) = gauss(to_pi, 0.0, self.tt.3);
        let (g_trt, dtr_a, dtr_b) = gauss(th, self.trt.1, self.trt.2);
        // Strand-averaged glint azimuth.
        let (gam, c, s) = (self.glint.1, self.glint.2, self.glint.3);
        let (lo, hi) = (c - s, c + s);
        let span = 2.0 * s;
        let (ta, tb) = ((lo - phi) / gam, (hi - phi) / gam);
        let ea = (-0.5 * ta * ta).exp();
        let eb = (-0.5 * tb * tb).exp();
        let it = gauss_integral(ta, tb);
        let n_g = gam * it / span;
        let dn_hi = (eb - n_g) / span;
        let dn_lo = (n_g - ea) / span;
        let dn_gam = (ta * ea - tb * eb + it) / span;
        let _ = PI;

        let base_r = g_r * n_r * k;
        let base_tt = g_tt * n_tt * k;
        let base_trt = g_trt * n_r * k;
        let base_g = g_trt * k;
        for ch in 0..3 {
            out[0][ch] = self.r.0[ch] * base_r;
            out[1][ch] = self.tt.0[ch] * base_tt;
            out[2][ch] = self.trt.0[ch] * base_trt;
            out[3][ch] = self.glint.0[ch] * base_g * n_g;
        }
        let Some(j) = jac else {
            return;
        };
        for ch in 0..3 {
            let v = out[0][ch];
            let row = &mut j[0][ch];
            row[ch] = v;
            row[3] = v * dr_a;
            row[4] = v * dr_b;

            let v = out[1][ch];
            let row = &mut j[1][ch];
            row[5 + ch] = v;
            row[8] = v * dt_a;
            row[9] = v * dt_b;
            row[10] = v * dt_g;

            let v = out[2][ch];
            let row = &mut j[2][ch];
            row[11 + ch] = v;
            row[14] = v * dtr_a;
            row[15] = v * dtr_b;

            let v = out[3][ch];
            let wb = self.glint.0[ch] * base_g;
            let row = &mut j[3][ch];
            row[14] = v * dtr_a;
            row[15] = v * dtr_b;
            row[16 + ch] = v;
            row[19] = wb * dn_gam * gam;
            row[20] = wb * (dn_lo + dn_hi);
            row[21] = wb * (dn_hi - dn_lo) * s;
        }
    }
}

/// ∫_a^b e^{−t²/2} dt (a ≤ b), without the cancellation of a difference of erf near ±1.
fn gauss_integral(a: f64, b: f64) -> f64 {
    let k = std::f64::consts::FRAC_1_SQRT_2;
    let root = (std::f64::consts::PI / 2.0).sqrt();
    let d = if a >= 0.0 {
        libm::erfc(a * k) - libm::erfc(b * k)
    } else if b <= 0.0 {
        libm::erfc(-b * k) - libm::erfc(-a * k)
    } else {
        libm::erf(b * k) - libm::erf(a * k)
    };
    root * d
}

/// `v` rounded to `digits` significant decimal digits (0 stays 0).
pub fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let e = v.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits - 1 - e);
    (v * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use tress_shading::afc::PreparedAfc;

    fn sample_pairs() -> Vec<PairAngles> {
        crate::quadrature::pairs_with(1, 1)
            .iter()
            .step_by(7)
            .map(|p| p.angles)
            .collect()
    }

    fn test_params() -> AfcParams {
        let mut p = AfcParams::default();
        p.r.color = Vec3::new(1.0, 0.8, 0.6);
        p.tt.color = Vec3::new(0.9, 0.5, 0.2);
        p.glints.color = Some(Vec3::new(0.7, 0.6, 0.3));
        p
    }

    #[test]
    fn model_is_the_shading_crates_afc_with_glints_averaged_over_strands() {
        let p = test_params();
        let m = Model::from_afc(&p);
        let prepared = PreparedAfc::new(&p);
        let strands = 20_000u32;
        for a in sample_pairs() {
            let v = m.eval(&a);
            let mut glint = [0.0f64; 3];
            let mut s0 = prepared.eval_angles(&a, prepared.glint_angle(0));
            for s in 0..strands {
                let s1 = prepared.eval_angles(&a, prepared.glint_angle(s));
                for c in 0..3 {
                    glint[c] += s1.glint[c] as f64 / strands as f64;
                }
                s0 = s1;
            }
            for (part, afc) in [(0, s0.r), (1, s0.tt), (2, s0.trt)] {
                for c in 0..3 {
                    let (x, y) = (v[part][c], afc[c] as f64);
                    assert!((x - y).abs() <= 2e-5 * y.abs() + 1e-9, "{part} {x} {y}");
                }
            }
            for c in 0..3 {
                let (x, y) = (v[3][c], glint[c]);
                // 20 000 strands: the hash's uniform G is within ~1% of the closed form.
                assert!((x - y).abs() <= 0.02 * y.abs() + 1e-6, "glint {x} {y}");
            }
        }
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let m = Model::from_afc(&test_params());
        let x = m.pack();
        for a in sample_pairs().into_iter().step_by(5) {
            let mut out = [[0.0; 3]; 4];
            let mut jac = [[[0.0; PARAM_COUNT]; 3]; 4];
            m.eval_with(&a, &mut out, Some(&mut jac));
            for i in 0..PARAM_COUNT {
                let h = 1e-6;
                let (mut xp, mut xm) = (x, x);
                xp[i] += h;
                xm[i] -= h;
                let (vp, vm) = (Model::unpack(&xp).eval(&a), Model::unpack(&xm).eval(&a));
                for part in 0..4 {
                    for c in 0..3 {
                        let fd = (vp[part][c] - vm[part][c]) / (2.0 * h);
                        let an = jac[part][c][i];
                        let scale = out[part][c].abs().max(1e-6);
                        assert!(
                            (fd - an).abs() <= 1e-4 * scale + 1e-7 * an.abs(),
                            "{} part {part} ch {c}: {an} vs {fd}",
                            PARAM_NAMES[i]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn pack_and_unpack_round_trip() {
        let m = Model::from_afc(&test_params());
        let back = Model::unpack(&m.pack());
        let (a, b) = (m.pack(), back.pack());
        for i in 0..PARAM_COUNT {
            assert!((a[i] - b[i]).abs() < 1e-12, "{}", PARAM_NAMES[i]);
        }
        let afc = back.to_afc(0, 6);
        let p = test_params();
        assert!((afc.r.shift - p.r.shift).abs() < 1e-3);
        assert!((afc.glints.angle_min - 30.0).abs() < 1e-3);
        assert!((afc.glints.angle_max - 45.0).abs() < 1e-3);
        let w = |a: &AfcParams| a.glint_color() * (a.trt.intensity * a.glints.intensity);
        assert!((w(&afc) - w(&p)).abs().max_element() < 1e-4);
    }
}
