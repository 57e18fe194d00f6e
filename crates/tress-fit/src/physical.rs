//! Fitting the artist friendly controls to a physical material (the seed's steps 110–140 made
//! automatic).
//!
//! **The error.** For an AFC parameter set A and a physical fiber F, both reporting the
//! projected scattering P (model.md §1):
//!
//! ```text
//! E(A, F) = ‖P_A − P̄_F‖ / ‖P̄_F‖,   ‖g‖² = Σ_c ∫∫ g_c(ω_o, ω_i)² dω_o dω_i
//! ```
//!
//! with P̄_F the physical response averaged over the offset h ∈ [−1, 1] (its far field,
//! `PhysicalFarField`: what a hair thinner than a pixel shows), P_A the AFC response with its
//! glints averaged over strands (the per-strand glint angle uniform in its range), c the linear
//! RGB channels, and the double integral over both spheres by solid angle, computed on the
//! fixed rule of [`crate::quadrature`]. The per-lobe errors compare the AFC lobe with the
//! physical one (R with p = 0, TT with p = 1, TRT + glints with p = 2 plus the residual
//! p ≥ 3), each relative to its physical lobe's norm.
//!
//! **The fit.** Levenberg–Marquardt (the `levenberg-marquardt` crate, a port of MINPACK) with
//! the analytic Jacobian of [`crate::model`], every control of the four lobes free. It starts
//! from the physical lobes' moments (energy-weighted mean and spread of θ_h, and of π − |φ|
//! for TT) and their least-squares weights, fits each lobe alone to its physical lobe (so R
//! stays the primary highlight, TT the transmission), then all lobes together to the total.

use crate::model::{lobe_params, LobeId, Model, PARAM_COUNT};
use crate::quadrature::{self, Pair};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use tress_shading::afc::AfcParams;
use tress_shading::physical::{PhysicalFarField, PhysicalParams};

/// The physical response on the quadrature: per pair, per part (R, TT, TRT + residual), per
/// channel, with the pairs' weights.
pub struct PhysicalTarget {
    pairs: Vec<Pair>,
    /// `[R, TT, TRT]` per pair, channel.
    parts: Vec<[[f64; 3]; 3]>,
    /// ‖P̄_F‖² of the total and of each part.
    norm2_total: f64,
    norm2_parts: [f64; 3],
}

/// The errors of an AFC set against a physical target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitError {
    /// Relative L2 error of the total P (the fit's measure).
    pub total: f64,
    /// Relative L2 error of R, TT and TRT + glints against the physical lobes.
    pub lobes: [f64; 3],
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "total {:.4} (R {:.4}, TT {:.4}, TRT+glints {:.4})",
            self.total, self.lobes[0], self.lobes[1], self.lobes[2]
        )
    }
}

impl PhysicalTarget {
    /// Tabulates the h-averaged response of `p` on the fixed quadrature.
    pub fn new(p: &PhysicalParams) -> PhysicalTarget {
        Self::with_pairs(p, quadrature::pairs())
    }

    /// Tabulates the response of `p` on the given pairs (tests use finer rules).
    pub fn with_pairs(p: &PhysicalParams, pairs: Vec<Pair>) -> PhysicalTarget {
        let far = PhysicalFarField::build(p);
        let mut parts = Vec::with_capacity(pairs.len());
        let mut norm2_total = 0.0;
        let mut norm2_parts = [0.0; 3];
        for pair in &pairs {
            let s = far.eval(pair.wo, pair.wi);
            let l = s.lobes;
            let trt = l[2] + l[3];
            let v = [
                [l[0].x as f64, l[0].y as f64, l[0].z as f64],
                [l[1].x as f64, l[1].y as f64, l[1].z as f64],
                [trt.x as f64, trt.y as f64, trt.z as f64],
            ];
            for c in 0..3 {
                let t = v[0][c] + v[1][c] + v[2][c];
                norm2_total += pair.weight * t * t;
                for (k, n) in norm2_parts.iter_mut().enumerate() {
                    *n += pair.weight * v[k][c] * v[k][c];
                }
            }
            parts.push(v);
        }
        PhysicalTarget {
            pairs,
            parts,
            norm2_total,
            norm2_parts,
        }
    }

    /// The errors of a model.
    pub fn error_of(&self, m: &Model) -> FitError {
        let mut e_total = 0.0;
        let mut e_parts = [0.0; 3];
        for (pair, phys) in self.pairs.iter().zip(&self.parts) {
            let v = m.eval(&pair.angles);
            for c in 0..3 {
                let afc = [v[0][c], v[1][c], v[2][c] + v[3][c]];
                let mut d_total = 0.0;
                for k in 0..3 {
                    let d = afc[k] - phys[k][c];
                    e_parts[k] += pair.weight * d * d;
                    d_total += d;
                }
                e_total += pair.weight * d_total * d_total;
            }
        }
        let rel = |e: f64, n: f64| if n > 0.0 { (e / n).sqrt() } else { e.sqrt() };
        FitError {
            total: rel(e_total, self.norm2_total),
            lobes: [
                rel(e_parts[0], self.norm2_parts[0]),
                rel(e_parts[1], self.norm2_parts[1]),
                rel(e_parts[2], self.norm2_parts[2]),
            ],
        }
    }

    /// The errors of an AFC parameter set (its glints averaged over strands).
    pub fn error_of_afc(&self, p: &AfcParams) -> FitError {
        self.error_of(&Model::from_afc(p))
    }

    /// The starting model: each lobe's shape from its physical lobe's moments, its weights by
    /// least squares on that shape; the glints at the seed's default range.
    fn initial_model(&self) -> Model {
        // Luminance-weighted moments of θ_h (and of π − |φ|) under each physical lobe's
        // squared response (what an L2 fit weighs).
        let mut mom = [[0.0f64; 3]; 3]; // per part: Σw, Σw·x, Σw·x²
        let mut phi2 = [0.0f64; 2]; // TT: Σw, Σw·(π − |φ|)²
        for (pair, phys) in self.pairs.iter().zip(&self.parts) {
            let th = pair.angles.theta_h as f64;
            for (k, m) in mom.iter_mut().enumerate() {
                let y = phys[k][0] + phys[k][1] + phys[k][2];
                let w = pair.weight * y * y;
                m[0] += w;
                m[1] += w * th;
                m[2] += w * th * th;
                if k == 1 {
                    let d = pair.angles.phi_to_pi as f64;
                    phi2[0] += w;
                    phi2[1] += w * d * d;
                }
            }
        }
        let shape = |m: [f64; 3], fallback: (f64, f64)| {
            if m[0] <= 0.0 {
                return fallback;
            }
            let mean = m[1] / m[0];
            let var = (m[2] / m[0] - mean * mean).max(1e-6);
            // A squared Gaussian of spread β has spread β/√2.
            (mean, (2.0 * var).sqrt())
        };
        let deg = |d: f64| d.to_radians();
        let (ar, br) = shape(mom[0], (deg(-7.5), deg(7.5)));
        let (at, bt) = shape(mom[1], (deg(3.75), deg(3.75)));
        let (atr, btr) = shape(mom[2], (deg(11.25), deg(15.0)));
        let gamma_tt = if phi2[0] > 0.0 {
            (2.0 * phi2[1] / phi2[0]).sqrt().clamp(deg(2.0), deg(90.0))
        } else {
            deg(10.0)
        };
        let mut m = Model {
            r: ([1.0; 3], ar, br),
            tt: ([1.0; 3], at, bt, gamma_tt),
            trt: ([1.0; 3], atr, btr),
            glint: ([0.3; 3], deg(10.0), deg(37.5), deg(7.5)),
        };
        // Weights by least squares with the shapes fixed: unit weights give the bases.
        let mut num = [[0.0f64; 3]; 4];
        let mut den = [0.0f64; 4];
        for (pair, phys) in self.pairs.iter().zip(&self.parts) {
            let b = m.eval(&pair.angles);
            for c in 0..3 {
                num[0][c] += pair.weight * b[0][c] * phys[0][c];
                num[1][c] += pair.weight * b[1][c] * phys[1][c];
                num[2][c] += pair.weight * b[2][c] * phys[2][c];
            }
            den[0] += pair.weight * b[0][0] * b[0][0];
            den[1] += pair.weight * b[1][0] * b[1][0];
            den[2] += pair.weight * b[2][0] * b[2][0];
        }
        let w = |k: usize, c: usize| {
            if den[k] > 0.0 {
                (num[k][c] / den[k]).max(crate::model::MIN_WEIGHT)
            } else {
                crate::model::MIN_WEIGHT
            }
        };
        for c in 0..3 {
            m.r.0[c] = w(0, c);
            m.tt.0[c] = w(1, c);
            // TRT's energy starts shared with the glints.
            m.trt.0[c] = 0.8 * w(2, c);
            m.glint.0[c] = 0.2 * w(2, c);
        }
        m
    }
}

/// Which residuals a stage of the fit minimizes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// One lobe against its physical lobe, only its own parameters free.
    Lobe(usize),
    /// The total against the physical total, every parameter free.
    Total,
}

/// The least-squares problem of one stage, in the optimizer's terms.
struct Problem<'a> {
    target: &'a PhysicalTarget,
    stage: Stage,
    /// The full packed vector; the stage's free entries are `free`.
    x: [f64; PARAM_COUNT],
    free: Vec<usize>,
    scale: f64,
}

impl<'a> Problem<'a> {
    fn new(target: &'a PhysicalTarget, stage: Stage, x: [f64; PARAM_COUNT]) -> Problem<'a> {
        let free: Vec<usize> = match stage {
            Stage::Lobe(0) => lobe_params(LobeId::R).collect(),
            Stage::Lobe(1) => lobe_params(LobeId::Tt).collect(),
            Stage::Lobe(_) => lobe_params(LobeId::Trt)
                .chain(lobe_params(LobeId::Glint))
                .collect(),
            Stage::Total => (0..PARAM_COUNT).collect(),
        };
        let n2 = match stage {
            Stage::Lobe(k) => target.norm2_parts[k],
            Stage::Total => target.norm2_total,
        };
        let scale = if n2 > 0.0 { 1.0 / n2.sqrt() } else { 1.0 };
        Problem {
            target,
            stage,
            x,
            free,
            scale,
        }
    }

    fn rows(&self) -> usize {
        self.target.pairs.len() * 3
    }

    /// The stage's residual of part values `v` at a pair, channel `c`.
    fn part(&self, v: &[[f64; 3]; 4], c: usize) -> f64 {
        match self.stage {
            Stage::Lobe(2) => v[2][c] + v[3][c],
            Stage::Lobe(k) => v[k][c],
            Stage::Total => v[0][c] + v[1][c] + v[2][c] + v[3][c],
        }
    }

    fn phys(&self, p: &[[f64; 3]; 3], c: usize) -> f64 {
        match self.stage {
            Stage::Lobe(k) => p[k][c],
            Stage::Total => p[0][c] + p[1][c] + p[2][c],
        }
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, p: &DVector<f64>) {
        for (i, &k) in self.free.iter().enumerate() {
            self.x[k] = p[i];
        }
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_iterator(self.free.len(), self.free.iter().map(|&k| self.x[k]))
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let m = Model::unpack(&self.x);
        let mut r = DVector::zeros(self.rows());
        for (i, (pair, phys)) in self.target.pairs.iter().zip(&self.target.parts).enumerate() {
            let v = m.eval(&pair.angles);
            let s = pair.weight.sqrt() * self.scale;
            for c in 0..3 {
                r[3 * i + c] = s * (self.part(&v, c) - self.phys(phys, c));
            }
        }
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let m = Model::unpack(&self.x);
        let mut jm = DMatrix::zeros(self.rows(), self.free.len());
        let mut out = [[0.0; 3]; 4];
        let mut jac = [[[0.0; PARAM_COUNT]; 3]; 4];
        for (i, pair) in self.target.pairs.iter().enumerate() {
            m.eval_with(&pair.angles, &mut out, Some(&mut jac));
            let s = pair.weight.sqrt() * self.scale;
            for c in 0..3 {
                for (col, &k) in self.free.iter().enumerate() {
                    let d = match self.stage {
                        Stage::Lobe(2) => jac[2][c][k] + jac[3][c][k],
                        Stage::Lobe(l) => jac[l][c][k],
                        Stage::Total => jac[0][c][k] + jac[1][c][k] + jac[2][c][k] + jac[3][c][k],
                    };
                    jm[(3 * i + c, col)] = s * d;
                }
            }
        }
        // A parameter clamped by `unpack` has no effect: its column is honestly 0.
        jm.iter().all(|v| v.is_finite()).then_some(jm)
    }
}

/// The result of a physical fit.
#[derive(Clone, Debug)]
pub struct PhysicalFit {
    /// The fitted controls (rounded as written).
    pub afc: AfcParams,
    /// Their errors against the physical material.
    pub error: FitError,
    /// The starting point's errors.
    pub start_error: FitError,
    /// Optimizer evaluations (residual vectors) over every stage.
    pub evaluations: usize,
}

/// Why a fit failed.
#[derive(Clone, Debug, PartialEq)]
pub enum FitFailure {
    /// The physical material reflects nothing (‖P̄‖ = 0): there is nothing to fit.
    NoResponse,
    /// The optimizer produced a non-finite result.
    NotFinite,
}

impl std::fmt::Display for FitFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitFailure::NoResponse => write!(f, "the physical material scatters no light"),
            FitFailure::NotFinite => write!(f, "the fit diverged (non-finite parameters)"),
        }
    }
}

impl std::error::Error for FitFailure {}

/// Significant digits of the written controls.
pub const DIGITS: i32 = 5;

/// Fits every AFC control of the four lobes to the h-averaged physical response of `p`
/// (see the module docs for the error and the stages). Deterministic: one thread, fixed
/// quadratures, fixed starts.
pub fn fit_physical(p: &PhysicalParams) -> Result<PhysicalFit, FitFailure> {
    let report = PhysicalTarget::new(p);
    let fit = PhysicalTarget::with_pairs(p, quadrature::fit_pairs());
    fit_targets(&fit, &report)
}

/// The stages run from the start: each lobe alone against its physical lobe, then the total.
const STAGED: [Stage; 4] = [Stage::Lobe(0), Stage::Lobe(1), Stage::Lobe(2), Stage::Total];

/// Levenberg–Marquardt's evaluation budget per stage, in multiples of (parameters + 1): the
/// stages converge in 10–90 evaluations; a stage wandering on a flat valley stops here
/// (about 230 evaluations for the total), which bounds a fit to a few seconds.
const PATIENCE: usize = 10;

/// Runs `stages` from `x` on `target`; returns the end point and the evaluations used.
fn run_stages(
    target: &PhysicalTarget,
    stages: &[Stage],
    mut x: [f64; PARAM_COUNT],
) -> ([f64; PARAM_COUNT], usize) {
    let lm = LevenbergMarquardt::new().with_patience(PATIENCE);
    let mut evaluations = 0;
    for &stage in stages {
        if let Stage::Lobe(k) = stage {
            if target.norm2_parts[k] <= 0.0 {
                continue;
            }
        }
        let (solved, report) = lm.minimize(Problem::new(target, stage, x));
        evaluations += report.number_of_evaluations;
        if std::env::var_os("TRESS_FIT_DEBUG").is_some() {
            eprintln!(
                "stage {:?}: {:?} after {} evaluations, objective {}",
                match stage {
                    Stage::Lobe(k) => k as i32,
                    Stage::Total => -1,
                },
                report.termination,
                report.number_of_evaluations,
                report.objective_function
            );
        }
        // LM only accepts decreasing steps; a non-finite end (a usage issue) keeps the start.
        if solved.x.iter().all(|v| v.is_finite()) {
            x = solved.x;
        }
    }
    (x, evaluations)
}

/// Fits on `fit` (the optimizer's rule) and measures on `report` (the documented error's
/// rule): from the moments' start, once staged (each lobe alone, then the total) and once on
/// the total alone; the lower reported error wins (ties: the staged one).
pub fn fit_targets(
    fit: &PhysicalTarget,
    report: &PhysicalTarget,
) -> Result<PhysicalFit, FitFailure> {
    if report.norm2_total <= 0.0 || !report.norm2_total.is_finite() {
        return Err(FitFailure::NoResponse);
    }
    let start = fit.initial_model();
    let start_error = report.error_of(&start);
    let mut best: Option<(AfcParams, FitError)> = None;
    let mut evaluations = 0;
    for stages in [&STAGED[..], &[Stage::Total][..]] {
        let (x, n) = run_stages(fit, stages, start.pack());
        evaluations += n;
        let afc = Model::unpack(&x).to_afc(0, DIGITS);
        if afc.validate().is_err() {
            continue;
        }
        let error = report.error_of_afc(&afc);
        if error.total.is_finite() && best.as_ref().is_none_or(|(_, e)| error.total < e.total) {
            best = Some((afc, error));
        }
    }
    let (afc, error) = best.ok_or(FitFailure::NotFinite)?;
    Ok(PhysicalFit {
        afc,
        error,
        start_error,
        evaluations,
    })
}
