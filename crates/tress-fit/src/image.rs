//! Fitting a graph's constant inputs to a reference image.
//!
//! The image is rasterized once: a `tress_render::PreviewSession` keeps the strands' shadow
//! maps and every visible fragment's material-independent shading inputs (the preview's deep
//! framebuffer), so each evaluation of the error only re-shades; its last image is bit for bit
//! what `tress render` makes with the same options. The error is the RMSE over every pixel
//! and channel, in the target's space (linear for EXR; for PNG the render is exposed, clamped
//! and sRGB encoded as `tress render` writes it, without the 8-bit rounding). Levenberg–
//! Marquardt minimizes it with a forward-difference Jacobian (one re-shade per parameter);
//! colors, intensities and widths are fitted in log space (they stay positive), shifts in
//! tens of degrees. Links (maps) and the graph's structure are kept as they are.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use std::cell::RefCell;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tress_graph::registry::{self, DefaultValue};
use tress_graph::{Document, InputValue};
use tress_render::{PreviewSession, RenderSettings, Scene, StrandSet};

/// How the target's pixel values are encoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetSpace {
    /// Linear radiance (EXR).
    Linear,
    /// sRGB in [0, 1] of a render exposed by `2^exposure_stops` (PNG).
    Srgb {
        /// The exposure the PNG was written with.
        exposure_stops: f32,
    },
}

/// A reference image.
#[derive(Clone, Debug)]
pub struct ImageTarget {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGB per pixel, row-major from the top left, in `space`.
    pub pixels: Vec<[f32; 3]>,
    /// The encoding of `pixels`.
    pub space: TargetSpace,
}

/// One fitted scalar: a node's constant input (one channel of a color).
#[derive(Clone, Debug, PartialEq)]
pub struct FitParam {
    /// Node id.
    pub node: String,
    /// Input name.
    pub input: String,
    /// Channel of a color input.
    pub channel: Option<usize>,
    /// Fitted in log space (positive quantities) rather than linearly.
    pub log: bool,
}

impl FitParam {
    /// `node.input` or `node.input.r|g|b`.
    pub fn name(&self) -> String {
        match self.channel {
            Some(c) => format!("{}.{}.{}", self.node, self.input, ["r", "g", "b"][c]),
            None => format!("{}.{}", self.node, self.input),
        }
    }
}

/// The inputs fitted by default per node type: every lobe's color, intensity, shift and width,
/// the glints' color and intensity (an unset glint color, which follows TRT's, starts at
/// TRT's), and the dual-scattering adjustments' colors and intensities.
const DEFAULT_INPUTS: &[(&str, &[&str])] = &[
    ("r_lobe", &["color", "intensity", "shift", "width"]),
    ("tt_lobe", &["color", "intensity", "shift", "width"]),
    ("trt_lobe", &["color", "intensity", "shift", "width"]),
    ("glints", &["color", "intensity"]),
    (
        "dual_scattering",
        &[
            "forward_color",
            "forward_intensity",
            "back_color",
            "back_intensity",
        ],
    ),
];

/// The value of an input as written, or its registry default; `None` for a link or no value.
fn input_value(doc: &Document, node: &str, input: &str) -> Option<InputValue> {
    let n = doc.node(node)?;
    match n.inputs.get(input) {
        Some(InputValue::Link { .. }) => None,
        Some(v) => Some(v.clone()),
        // An unset glint color follows the TRT color: that is its value.
        None if n.kind == "glints" && input == "color" => {
            let trt = doc.nodes.iter().find(|t| t.kind == "trt_lobe")?;
            match input_value(doc, &trt.id, "color")? {
                InputValue::Color(c) => Some(InputValue::Color(c)),
                _ => None,
            }
        }
        None => match registry::find(&n.kind)?.input(input)?.default {
            DefaultValue::Float(v) => Some(InputValue::Float(v)),
            DefaultValue::Color(c) => Some(InputValue::Color(c)),
            _ => None,
        },
    }
}

fn params_of(doc: &Document, node: &str, input: &str) -> Vec<FitParam> {
    let log = !matches!(input, "shift" | "back_shift");
    match input_value(doc, node, input) {
        Some(InputValue::Color(_)) => (0..3)
            .map(|c| FitParam {
                node: node.into(),
                input: input.into(),
                channel: Some(c),
                log,
            })
            .collect(),
        Some(InputValue::Float(_)) => vec![FitParam {
            node: node.into(),
            input: input.into(),
            channel: None,
            log,
        }],
        _ => Vec::new(),
    }
}

/// The parameters to fit: the defaults ([`DEFAULT_INPUTS`], constant inputs only), or those
/// of `list` (`node.input`, the node by id, e.g. `r.color,tt.intensity`). An entry naming no
/// node, no input of it, or a linked (map-driven) input is an error naming the entry.
pub fn select_params(doc: &Document, list: Option<&[String]>) -> Result<Vec<FitParam>, String> {
    let mut out = Vec::new();
    match list {
        None => {
            for n in &doc.nodes {
                if let Some((_, inputs)) = DEFAULT_INPUTS.iter().find(|(k, _)| *k == n.kind) {
                    for i in *inputs {
                        out.extend(params_of(doc, &n.id, i));
                    }
                }
            }
        }
        Some(list) => {
            for entry in list {
                let (node, input) = entry.split_once('.').ok_or_else(|| {
                    format!("--params: `{entry}` is not node.input (e.g. r.color)")
                })?;
                let n = doc.node(node).ok_or_else(|| {
                    format!("--params: `{entry}`: the graph has no node '{node}'")
                })?;
                let ty = registry::find(&n.kind);
                if ty.and_then(|t| t.input(input)).is_none() {
                    return Err(format!(
                        "--params: `{entry}`: node '{node}' ({}) has no input '{input}'",
                        n.kind
                    ));
                }
                let found = params_of(doc, node, input);
                if found.is_empty() {
                    return Err(format!(
                        "--params: `{entry}`: not a constant number or color (a link or a \
                         choice stays as it is)"
                    ));
                }
                out.extend(found);
            }
        }
    }
    if out.is_empty() {
        return Err("the graph has no constant lobe input to fit".into());
    }
    Ok(out)
}

/// The current values of `params` in `doc`, packed (log where asked; shifts in tens of
/// degrees).
fn pack(doc: &Document, params: &[FitParam]) -> Vec<f64> {
    params
        .iter()
        .map(|p| {
            let v = match (input_value(doc, &p.node, &p.input), p.channel) {
                (Some(InputValue::Color(c)), Some(ch)) => c[ch],
                (Some(InputValue::Float(v)), None) => v,
                _ => 0.0,
            };
            if p.log {
                v.max(1e-3).ln()
            } else {
                v / 10.0
            }
        })
        .collect()
}

/// `doc` with the packed values `x` written into `params` (values rounded to 5 significant
/// digits, so the written file is what was measured).
pub fn apply(doc: &Document, params: &[FitParam], x: &[f64]) -> Document {
    let mut out = doc.clone();
    for (p, &xv) in params.iter().zip(x) {
        let v = if p.log {
            xv.clamp(-20.0, 8.0).exp()
        } else {
            10.0 * xv
        };
        let v = crate::model::round_sig(v, 5);
        let current = input_value(&out, &p.node, &p.input);
        let Some(n) = out.nodes.iter_mut().find(|n| n.id == p.node) else {
            continue;
        };
        let new = match (current, p.channel) {
            (Some(InputValue::Color(mut c)), Some(ch)) => {
                c[ch] = v;
                InputValue::Color(c)
            }
            _ => InputValue::Float(v),
        };
        n.inputs.insert(p.input.clone(), new);
    }
    out
}

/// What the fit reports as it goes.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Jacobians computed so far (iterations of the optimizer).
    pub iteration: usize,
    /// Images shaded so far.
    pub evaluations: usize,
    /// The best RMSE so far.
    pub best_rmse: f64,
    /// The start's RMSE.
    pub start_rmse: f64,
    /// Time since the start.
    pub elapsed: Duration,
}

/// Limits and hooks of an image fit.
pub struct ImageFitOptions<'a> {
    /// Stop (keeping the best so far) after this long.
    pub time_limit: Duration,
    /// Raised to stop (Ctrl-C, the editor's cancel): the best so far is returned.
    pub cancel: &'a AtomicBool,
    /// Called after each iteration and on each improvement.
    pub progress: &'a mut dyn FnMut(&Progress),
}

/// The result of an image fit.
#[derive(Clone, Debug)]
pub struct ImageFit {
    /// The graph with the best values found.
    pub doc: Document,
    /// RMSE of the start graph.
    pub start_rmse: f64,
    /// RMSE of `doc`.
    pub rmse: f64,
    /// Optimizer iterations (Jacobians).
    pub iterations: usize,
    /// Images shaded.
    pub evaluations: usize,
    /// Whether the fit was stopped (cancel or time limit) before it converged.
    pub stopped: bool,
    /// Wall time.
    pub elapsed: Duration,
}

/// Why an image fit could not run.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageFitError(pub String);

impl std::fmt::Display for ImageFitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ImageFitError {}

/// The scene to shade: the groom, its scene and settings, as `tress render` makes the image.
pub struct View<'a> {
    /// Scene (camera, lights, head).
    pub scene: &'a Scene,
    /// Strands.
    pub hair: &'a StrandSet,
    /// Size, samples, threads.
    pub settings: &'a RenderSettings,
}

struct Shared<'a> {
    session: PreviewSession,
    evaluations: usize,
    iterations: usize,
    best: (f64, Vec<f64>),
    start_rmse: f64,
    started: Instant,
    opts: ImageFitOptions<'a>,
    stopped: bool,
    failure: Option<String>,
}

struct Problem<'a, 'b> {
    doc: &'b Document,
    base_dir: &'b Path,
    params: &'b [FitParam],
    view: &'b View<'b>,
    target: &'b ImageTarget,
    x: Vec<f64>,
    shared: RefCell<Shared<'a>>,
}

fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

impl Problem<'_, '_> {
    /// The residuals of `x` (pixel − target, over √n), or `None` when stopped.
    fn residuals_at(&self, x: &[f64]) -> Option<DVector<f64>> {
        let mut sh = self.shared.borrow_mut();
        // The start is always measured (there is always a best graph to return).
        if sh.evaluations > 0
            && (sh.stopped
                || sh.opts.cancel.load(Ordering::Relaxed)
                || sh.started.elapsed() > sh.opts.time_limit)
        {
            sh.stopped = true;
            return None;
        }
        let doc = apply(self.doc, self.params, x);
        let material = match tress_graph::compile(&doc, self.base_dir) {
            Ok(m) => m,
            Err(d) => {
                sh.failure = Some(d.to_string());
                return None;
            }
        };
        let never = AtomicBool::new(false);
        let cancel = if sh.evaluations == 0 {
            &never
        } else {
            sh.opts.cancel
        };
        let img = match sh.session.render(
            self.view.scene,
            self.view.hair,
            &material,
            self.view.settings,
            cancel,
            &mut |_, _| {},
        ) {
            Ok(img) => img,
            Err(tress_render::RenderError::Cancelled) => {
                sh.stopped = true;
                return None;
            }
            Err(e) => {
                sh.failure = Some(e.to_string());
                return None;
            }
        };
        sh.evaluations += 1;
        let n = (img.beauty.len() * 3) as f64;
        let k = 1.0 / n.sqrt();
        let map: Box<dyn Fn(f32) -> f32> = match self.target.space {
            TargetSpace::Linear => Box::new(|v| v),
            TargetSpace::Srgb { exposure_stops } => {
                let e = exposure_stops.exp2();
                Box::new(move |v| linear_to_srgb((v * e).clamp(0.0, 1.0)))
            }
        };
        let mut r = DVector::zeros(img.beauty.len() * 3);
        for (i, (p, t)) in img.beauty.iter().zip(&self.target.pixels).enumerate() {
            for c in 0..3 {
                r[3 * i + c] = k * (map(p[c]) as f64 - t[c] as f64);
            }
        }
        let rmse = r.norm();
        if sh.evaluations == 1 {
            sh.start_rmse = rmse;
            sh.best = (rmse, x.to_vec());
        } else if rmse < sh.best.0 {
            sh.best = (rmse, x.to_vec());
        }
        Some(r)
    }

    fn report(&self) {
        let mut sh = self.shared.borrow_mut();
        let p = Progress {
            iteration: sh.iterations,
            evaluations: sh.evaluations,
            best_rmse: sh.best.0,
            start_rmse: sh.start_rmse,
            elapsed: sh.started.elapsed(),
        };
        (sh.opts.progress)(&p);
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, '_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, p: &DVector<f64>) {
        self.x = p.iter().copied().collect();
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_vec(self.x.clone())
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.x)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = self.residuals_at(&self.x)?;
        let mut j = DMatrix::zeros(r0.len(), self.x.len());
        for i in 0..self.x.len() {
            // Forward differences: one re-shade per parameter. The step is far above the f32
            // rounding of the image and small against every look change.
            let h = 2e-3;
            let mut xp = self.x.clone();
            xp[i] += h;
            let rp = self.residuals_at(&xp)?;
            j.set_column(i, &((rp - &r0) / h));
        }
        self.shared.borrow_mut().iterations += 1;
        self.report();
        Some(j)
    }
}

/// Fits `params` of `doc` (its files relative to `base_dir`) so that its render of `view`
/// matches `target`. Stops at convergence, at the time limit or on cancel, and returns the
/// best graph seen either way.
pub fn fit_image(
    doc: &Document,
    base_dir: &Path,
    view: &View,
    target: &ImageTarget,
    params: &[FitParam],
    opts: ImageFitOptions,
) -> Result<ImageFit, ImageFitError> {
    if (target.width, target.height) != (view.settings.width, view.settings.height) {
        return Err(ImageFitError(format!(
            "the target is {}x{} but the render is {}x{}",
            target.width, target.height, view.settings.width, view.settings.height
        )));
    }
    if target.pixels.len() != (target.width * target.height) as usize {
        return Err(ImageFitError(
            "the target's pixel count is not its size".into(),
        ));
    }
    let x0 = pack(doc, params);
    let problem = Problem {
        doc,
        base_dir,
        params,
        view,
        target,
        x: x0.clone(),
        shared: RefCell::new(Shared {
            session: PreviewSession::new(),
            evaluations: 0,
            iterations: 0,
            best: (f64::INFINITY, x0.clone()),
            start_rmse: f64::NAN,
            started: Instant::now(),
            opts,
            stopped: false,
            failure: None,
        }),
    };
    // The start is measured first, never cancelled, so there is always a best graph.
    if problem.residuals_at(&x0).is_none() {
        let sh = problem.shared.borrow();
        return Err(ImageFitError(
            sh.failure
                .clone()
                .unwrap_or_else(|| "the start graph could not be rendered".into()),
        ));
    }
    problem.report();
    // Restarted from the best point while a run still gains more than 1%: LM's trust region
    // shrinks on the image's small non-smooth parts (coverage, clamped pixels) and a fresh
    // start takes full steps again.
    let lm = LevenbergMarquardt::new().with_patience(20);
    let mut problem = problem;
    let mut converged = false;
    for _ in 0..4 {
        let before = problem.shared.borrow().best.0;
        let (p, report) = lm.minimize(problem);
        problem = p;
        converged = report.termination.was_successful();
        let (best, x, stopped) = {
            let sh = problem.shared.borrow();
            (sh.best.0, sh.best.1.clone(), sh.stopped)
        };
        if stopped || !converged || best > 0.99 * before {
            break;
        }
        problem.x = x;
    }
    let sh = problem.shared.into_inner();
    if let Some(f) = sh.failure {
        return Err(ImageFitError(f));
    }
    let (rmse, x) = sh.best;
    Ok(ImageFit {
        doc: apply(doc, params, &x),
        start_rmse: sh.start_rmse,
        rmse,
        iterations: sh.iterations,
        evaluations: sh.evaluations,
        stopped: sh.stopped || !converged,
        elapsed: sh.started.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cancel_keeps_the_start_and_default_params_skip_links() {
        let doc = tress_graph::load_str(
            r#"{"format":"tress-material","version":1,"name":"t","nodes":[
              {"id":"g","type":"strand_gradient","inputs":{}},
              {"id":"r","type":"r_lobe","inputs":{"color":{"from":"g"}}},
              {"id":"out","type":"hair_material","inputs":{"r":{"from":"r"}}}]}"#,
            "t.json",
        )
        .unwrap();
        let params = select_params(&doc, None).unwrap();
        let names: Vec<String> = params.iter().map(FitParam::name).collect();
        assert_eq!(
            names,
            ["r.intensity", "r.shift", "r.width"],
            "the linked color stays"
        );
        let groom = tress_hair::GroomParams {
            strands: 50,
            ..tress_hair::GroomParams::ball()
        };
        let groom = tress_hair::generate(&groom);
        let bounds = tress_render::framing_bounds(&groom.strands, None);
        let scene = Scene::framed(bounds, "three_point", None).unwrap();
        let settings = RenderSettings {
            width: 16,
            height: 16,
            samples: 1,
            threads: 1,
            ..RenderSettings::default()
        };
        let target = ImageTarget {
            width: 16,
            height: 16,
            pixels: vec![[0.5; 3]; 256],
            space: TargetSpace::Linear,
        };
        let cancel = AtomicBool::new(true);
        let mut calls = 0;
        let fit = fit_image(
            &doc,
            Path::new("."),
            &View {
                scene: &scene,
                hair: &groom.strands,
                settings: &settings,
            },
            &target,
            &params,
            ImageFitOptions {
                time_limit: Duration::from_secs(60),
                cancel: &cancel,
                progress: &mut |_| calls += 1,
            },
        )
        .unwrap();
        assert!(fit.stopped);
        assert_eq!(fit.evaluations, 1, "only the start was shaded");
        assert_eq!(fit.rmse, fit.start_rmse);
        assert!(fit.rmse > 0.1);
        assert_eq!(fit.doc, apply(&doc, &params, &pack(&doc, &params)));
    }
}
