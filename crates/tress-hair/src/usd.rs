//! USD `BasisCurves` grooms (`.usda`, `.usdc`, `.usdz`), read through the pure-Rust `openusd`
//! crate, and written as `.usda` text.
//!
//! Every active `BasisCurves` prim of the composed stage (or those at or under a chosen prim
//! path) becomes strands, each in world space through its composed transform (the `xformOp`s of
//! the prim and its ancestors, `!invert!` and `!resetXformStack!` honoured). Cubic curves are
//! evaluated to polylines (see [`crate::curves`]); widths are diameters (tress radius = width /
//! 2) with any interpolation; `primvars:displayColor` becomes the strands' colors and
//! `primvars:st` (or `primvars:uv`) their root UVs. A Z-up stage is turned into tress's y-up by
//! (x, y, z) → (x, z, −y) (a −90° turn about x, so the stage's −y front faces tress's +z);
//! `metersPerUnit` is reported, the coordinates are kept in the stage's unit.
//!
//! A file is refused, naming the prim and attribute, when counts and arrays disagree, a value is
//! not finite, or the file is larger than [`MAX_USD_BYTES`]; a panic inside the USD library is
//! caught and reported as an error, never propagated.

use crate::curves::{basis_name, wrap_name, CurveBasis, CurveLayout, CurveWrap};
use crate::strands::{root_uv_about_origin, StrandSet};
use glam::{DMat4, DQuat, DVec3, Vec2, Vec3};
use openusd::{sdf, usd};
use std::path::Path;

/// The largest USD file tress opens (1 GiB): the reader holds it in memory.
pub const MAX_USD_BYTES: u64 = 1 << 30;

/// The most points tress builds from one stage (after cubic evaluation): 2³¹.
pub const MAX_POINTS: usize = 1 << 31;

/// A hair's diameter in metres used when a prim authors no widths (80 µm).
pub const DEFAULT_WIDTH_M: f64 = 8.0e-5;

/// A stage's up axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpAxis {
    /// +y up (tress's own convention).
    Y,
    /// +z up: turned into y-up on reading.
    Z,
}

/// One `BasisCurves` prim read from a stage.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvesPrim {
    /// The prim's path.
    pub path: String,
    /// Its basis (linear or the cubic basis).
    pub basis: CurveBasis,
    /// Its wrap.
    pub wrap: CurveWrap,
    /// Number of curves it holds.
    pub curves: usize,
    /// Number of control vertices.
    pub vertices: usize,
    /// The arrays it authors, with their interpolation (`widths (vertex)`, ...).
    pub arrays: Vec<String>,
}

/// A groom read from a USD stage.
#[derive(Clone, Debug, PartialEq)]
pub struct UsdGroom {
    /// Every strand, y-up, in the stage's unit.
    pub strands: StrandSet,
    /// The stage's `upAxis` (Y when unauthored, USD's fallback).
    pub up_axis: UpAxis,
    /// The stage's `metersPerUnit` (0.01 when unauthored, USD's fallback).
    pub meters_per_unit: f64,
    /// The prims read, in traversal order.
    pub prims: Vec<CurvesPrim>,
}

/// Opens a stage and reads its `BasisCurves` (all of them, or those at or under `prim`).
pub fn read_usd(path: &Path, prim: Option<&str>) -> Result<UsdGroom, String> {
    let len = std::fs::metadata(path)
        .map_err(|e| format!("cannot read: {e}"))?
        .len();
    if len > MAX_USD_BYTES {
        return Err(format!(
            "{len} bytes: larger than the {MAX_USD_BYTES}-byte limit for USD files"
        ));
    }
    let p = path
        .to_str()
        .ok_or_else(|| "the path is not valid UTF-8 (the USD reader needs UTF-8)".to_string())?
        .to_string();
    let filter = prim.map(str::to_string);
    // The USD library is large and young: a panic on a malformed file must not take tress down.
    let result = std::panic::catch_unwind(move || read_stage(&p, filter.as_deref()));
    match result {
        Ok(r) => r,
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(format!("the USD reader failed on this file: {msg}"))
        }
    }
}

fn read_stage(path: &str, filter: Option<&str>) -> Result<UsdGroom, String> {
    let stage = usd::Stage::open(path).map_err(|e| format!("not a readable USD stage: {e:#}"))?;
    let up_axis = match stage
        .stage_metadata("upAxis")
        .map_err(|e| format!("upAxis: {e:#}"))?
    {
        None => UpAxis::Y,
        Some(v) => match token(&v).as_deref() {
            Some("Y") => UpAxis::Y,
            Some("Z") => UpAxis::Z,
            _ => return Err(format!("upAxis {v:?}: expected \"Y\" or \"Z\"")),
        },
    };
    let meters_per_unit = match stage
        .stage_metadata("metersPerUnit")
        .map_err(|e| format!("metersPerUnit: {e:#}"))?
    {
        None => 0.01,
        Some(v) => match scalar(&v) {
            Some(m) if m.is_finite() && m > 0.0 => m,
            _ => return Err(format!("metersPerUnit {v:?}: expected a number > 0")),
        },
    };
    if let Some(f) = filter {
        let prim = stage.prim(sdf::Path::new(f).map_err(|e| format!("--prim {f}: {e:#}"))?);
        if !prim.is_valid().unwrap_or(false) {
            return Err(format!("--prim {f}: no such prim on the stage"));
        }
    }
    let mut paths = Vec::new();
    stage
        .traverse(usd::PrimPredicate::DEFAULT, |p| paths.push(p.clone()))
        .map_err(|e| format!("traversing the stage: {e:#}"))?;
    let mut out = StrandSet {
        offsets: vec![0],
        ..StrandSet::default()
    };
    let mut colors: Vec<Vec3> = Vec::new();
    let mut any_color = false;
    let mut prims = Vec::new();
    for p in paths {
        let s = p.as_str();
        if let Some(f) = filter {
            let f = f.trim_end_matches('/');
            if !(s == f || s.starts_with(&format!("{f}/")) || f.is_empty()) {
                continue;
            }
        }
        let prim = stage.prim(p.clone());
        let ty = prim.type_name().map_err(|e| format!("<{s}>: {e:#}"))?;
        if ty.as_ref().map(|t| t.as_str()) != Some("BasisCurves") {
            continue;
        }
        let world = world_transform(&prim).map_err(|e| format!("<{s}>: {e}"))?;
        let to_tress = match up_axis {
            UpAxis::Y => DMat4::IDENTITY,
            UpAxis::Z => DMat4::from_rotation_x(-std::f64::consts::FRAC_PI_2),
        };
        let read = read_curves(&prim, to_tress * world, meters_per_unit, &mut out)
            .map_err(|e| format!("<{s}>: {e}"))?;
        match read.colors {
            Some(c) => {
                // Earlier prims without colors get white, like an unauthored displayColor.
                colors.resize(out.points.len() - c.len(), Vec3::ONE);
                colors.extend(c);
                any_color = true;
            }
            None => colors.resize(out.points.len(), Vec3::ONE),
        }
        prims.push(read.summary);
        if out.points.len() > MAX_POINTS {
            return Err(format!(
                "<{s}>: more than {MAX_POINTS} points in all after cubic evaluation"
            ));
        }
    }
    if prims.is_empty() {
        return Err(match filter {
            Some(f) => format!("no BasisCurves prim at or under {f}"),
            None => "the stage has no BasisCurves prim (no hair)".to_string(),
        });
    }
    out.colors = any_color.then_some(colors);
    out.validate()?;
    Ok(UsdGroom {
        strands: out,
        up_axis,
        meters_per_unit,
        prims,
    })
}

struct ReadCurves {
    summary: CurvesPrim,
    colors: Option<Vec<Vec3>>,
}

/// How a primvar's values map onto a prim's curves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Interp {
    Constant,
    Uniform,
    Varying,
    Vertex,
}

impl Interp {
    fn name(self) -> &'static str {
        match self {
            Interp::Constant => "constant",
            Interp::Uniform => "uniform",
            Interp::Varying => "varying",
            Interp::Vertex => "vertex",
        }
    }
}

/// A primvar: `D` floats per value, its interpolation.
struct Primvar<const D: usize> {
    values: Vec<[f32; D]>,
    interp: Interp,
}

fn read_curves(
    prim: &usd::Prim,
    m: DMat4,
    meters_per_unit: f64,
    out: &mut StrandSet,
) -> Result<ReadCurves, String> {
    let ty = match attr_value(prim, "type")? {
        None => "cubic".to_string(),
        Some(v) => token(&v).ok_or_else(|| format!("type: {v:?} is not a token"))?,
    };
    let basis = match ty.as_str() {
        "linear" => CurveBasis::Linear,
        "cubic" => match attr_value(prim, "basis")? {
            None => CurveBasis::Bezier,
            Some(v) => match token(&v).as_deref() {
                Some("bezier") => CurveBasis::Bezier,
                Some("bspline") => CurveBasis::Bspline,
                Some("catmullRom") => CurveBasis::CatmullRom,
                _ => {
                    return Err(format!(
                        "basis {v:?}: expected bezier, bspline or catmullRom"
                    ))
                }
            },
        },
        other => return Err(format!("type \"{other}\": expected linear or cubic")),
    };
    let wrap = match attr_value(prim, "wrap")? {
        None => CurveWrap::Nonperiodic,
        Some(v) => match token(&v).as_deref() {
            Some("nonperiodic") => CurveWrap::Nonperiodic,
            Some("periodic") => CurveWrap::Periodic,
            Some("pinned") => CurveWrap::Pinned,
            _ => {
                return Err(format!(
                    "wrap {v:?}: expected nonperiodic, periodic or pinned"
                ))
            }
        },
    };
    let counts = match attr_value(prim, "curveVertexCounts")? {
        Some(sdf::Value::IntVec(v)) => v,
        Some(v) => return Err(format!("curveVertexCounts: {} is not an int[]", kind(&v))),
        None => return Err("curveVertexCounts is not authored".into()),
    };
    let points = match attr_value(prim, "points")? {
        Some(v) => vec3s(&v).ok_or_else(|| format!("points: {} is not a point3f[]", kind(&v)))?,
        None => return Err("points is not authored".into()),
    };
    let mut total: usize = 0;
    let mut layouts = Vec::with_capacity(counts.len());
    let mut varying_total = 0usize;
    for (c, &n) in counts.iter().enumerate() {
        if n < 0 {
            return Err(format!("curveVertexCounts[{c}] = {n} is negative"));
        }
        let l = CurveLayout {
            basis,
            wrap,
            vertices: n as usize,
        };
        varying_total += l.varying_count().map_err(|e| format!("curve {c}: {e}"))?;
        total = total.saturating_add(n as usize);
        layouts.push(l);
    }
    if total != points.len() {
        return Err(format!(
            "curveVertexCounts add up to {total} vertices but points has {}",
            points.len()
        ));
    }
    let counts_for = |interp: Interp| match interp {
        Interp::Constant => 1,
        Interp::Uniform => counts.len(),
        Interp::Varying => varying_total,
        Interp::Vertex => total,
    };
    let mut arrays = vec![format!("points ({total} vertices)")];
    let widths: Option<Primvar<1>> = read_primvar(prim, "widths", Interp::Vertex, &counts_for)?;
    let colors: Option<Primvar<3>> =
        read_primvar(prim, "primvars:displayColor", Interp::Constant, &counts_for)?;
    let mut st: Option<Primvar<2>> =
        read_primvar(prim, "primvars:st", Interp::Uniform, &counts_for)?;
    let mut st_name = "st";
    if st.is_none() {
        st = read_primvar(prim, "primvars:uv", Interp::Uniform, &counts_for)?;
        st_name = "uv";
    }
    for (name, interp) in [
        ("widths", widths.as_ref().map(|w| w.interp)),
        ("displayColor", colors.as_ref().map(|c| c.interp)),
        (st_name, st.as_ref().map(|c| c.interp)),
    ] {
        if let Some(i) = interp {
            arrays.push(format!("{name} ({})", i.name()));
        }
    }
    let default_width = (DEFAULT_WIDTH_M / meters_per_unit) as f32;
    let ctrl: Vec<[f32; 3]> = points.iter().map(|p| p.to_array()).collect();
    let mut out_colors = colors.as_ref().map(|_| Vec::new());
    let (mut v0, mut y0) = (0usize, 0usize);
    for (c, l) in layouts.iter().enumerate() {
        let n = l.vertices;
        let samples = l.samples().map_err(|e| format!("curve {c}: {e}"))?;
        let nv = l.varying_count().map_err(|e| format!("curve {c}: {e}"))?;
        let root_index = out.points.len();
        for &s in &samples {
            let p = l.eval_vertex(&ctrl[v0..v0 + n], s);
            let w = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            out.points.push(m.transform_point3(w).as_vec3());
            let width = match &widths {
                None => default_width,
                Some(pv) => pick(pv, c, v0, n, y0, nv, l, s)[0],
            };
            out.radii.push(width.max(0.0) * 0.5);
            if let (Some(pv), Some(oc)) = (&colors, out_colors.as_mut()) {
                let v = pick(pv, c, v0, n, y0, nv, l, s);
                oc.push(Vec3::from_array(v));
            }
        }
        let root_uv = match &st {
            None => root_uv_about_origin(out.points[root_index]),
            Some(pv) => Vec2::from_array(pick(
                pv,
                c,
                v0,
                n,
                y0,
                nv,
                l,
                crate::curves::CurveSample { segment: 0, t: 0.0 },
            )),
        };
        out.root_uv.push(root_uv);
        let end = u32::try_from(out.points.len())
            .map_err(|_| "more than 2³² points in all".to_string())?;
        out.offsets.push(end);
        v0 += n;
        y0 += nv;
    }
    // Where a value went bad, say which curve and point it was.
    for (i, p) in out.points.iter().enumerate() {
        if !p.is_finite() {
            return Err(format!(
                "a point is not finite after the transform ({p}, output point {i}): check points and xformOps"
            ));
        }
    }
    Ok(ReadCurves {
        summary: CurvesPrim {
            path: prim.path().as_str().to_string(),
            basis,
            wrap,
            curves: counts.len(),
            vertices: total,
            arrays,
        },
        colors: out_colors,
    })
}

/// The value of primvar `pv` for curve `c` (vertices `v0..v0+n`, varying values `y0..y0+nv`).
#[allow(clippy::too_many_arguments)]
fn pick<const D: usize>(
    pv: &Primvar<D>,
    c: usize,
    v0: usize,
    n: usize,
    y0: usize,
    nv: usize,
    l: &CurveLayout,
    s: crate::curves::CurveSample,
) -> [f32; D] {
    match pv.interp {
        Interp::Constant => pv.values[0],
        Interp::Uniform => pv.values[c],
        Interp::Vertex => l.eval_vertex(&pv.values[v0..v0 + n], s),
        Interp::Varying => l.eval_varying(&pv.values[y0..y0 + nv], s),
    }
}

/// Reads primvar `name` as `D`-float values, expanding `:indices`, checking the count against
/// its interpolation and every value finite.
fn read_primvar<const D: usize>(
    prim: &usd::Prim,
    name: &str,
    fallback: Interp,
    expected: &dyn Fn(Interp) -> usize,
) -> Result<Option<Primvar<D>>, String> {
    let Some(v) = attr_value(prim, name)? else {
        return Ok(None);
    };
    let mut values: Vec<[f32; D]> = floats_n::<D>(&v).ok_or_else(|| {
        format!(
            "{name}: {} is not an array of {D}-component values",
            kind(&v)
        )
    })?;
    let attr = prim.attribute(name);
    let interp = match attr
        .get_metadata::<sdf::Value>("interpolation")
        .map_err(|e| format!("{name}: interpolation: {e:#}"))?
    {
        None => fallback,
        Some(t) => match token(&t).as_deref() {
            Some("constant") => Interp::Constant,
            Some("uniform") => Interp::Uniform,
            Some("varying") | Some("faceVarying") => Interp::Varying,
            Some("vertex") => Interp::Vertex,
            _ => return Err(format!("{name}: unknown interpolation {t:?}")),
        },
    };
    if let Some(es) = attr
        .get_metadata::<sdf::Value>("elementSize")
        .map_err(|e| format!("{name}: elementSize: {e:#}"))?
    {
        if scalar(&es) != Some(1.0) {
            return Err(format!(
                "{name}: elementSize {es:?} is not supported (only 1)"
            ));
        }
    }
    if let Some(iv) = attr_value(prim, &format!("{name}:indices"))? {
        let sdf::Value::IntVec(idx) = iv else {
            return Err(format!("{name}:indices: {} is not an int[]", kind(&iv)));
        };
        let mut expanded = Vec::with_capacity(idx.len().min(expected(interp)));
        for (k, &i) in idx.iter().enumerate() {
            let v = usize::try_from(i)
                .ok()
                .and_then(|i| values.get(i))
                .ok_or_else(|| {
                    format!(
                        "{name}:indices[{k}] = {i} is outside the {} values",
                        values.len()
                    )
                })?;
            expanded.push(*v);
        }
        values = expanded;
    }
    let want = expected(interp);
    if values.len() != want {
        return Err(format!(
            "{name}: {} values, but {} interpolation needs {want}",
            values.len(),
            interp.name()
        ));
    }
    if let Some(k) = values.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
        return Err(format!("{name}[{k}] = {:?} is not finite", values[k]));
    }
    Ok(Some(Primvar { values, interp }))
}

/// The composed local-to-world matrix (column vectors: world = M · local).
fn world_transform(prim: &usd::Prim) -> Result<DMat4, String> {
    let mut m = DMat4::IDENTITY;
    let mut cur = Some(prim.clone());
    while let Some(p) = cur {
        if p.path().is_abs_root() {
            break;
        }
        let (local, reset) =
            local_transform(&p).map_err(|e| format!("{}: {e}", p.path().as_str()))?;
        m = local * m;
        if reset {
            break;
        }
        cur = p.path().parent().map(|pp| p.stage().prim(pp));
    }
    Ok(m)
}

/// A prim's local transform from its `xformOpOrder`, and whether it resets the stack.
fn local_transform(prim: &usd::Prim) -> Result<(DMat4, bool), String> {
    let order: Vec<String> = match attr_value(prim, "xformOpOrder")? {
        None => return Ok((DMat4::IDENTITY, false)),
        Some(sdf::Value::TokenVec(v)) => v.iter().map(|t| t.as_str().to_string()).collect(),
        Some(sdf::Value::StringVec(v)) => v,
        Some(v) => return Err(format!("xformOpOrder: {} is not a token[]", kind(&v))),
    };
    let mut m = DMat4::IDENTITY;
    let mut reset = false;
    for (i, op) in order.iter().enumerate() {
        if op == "!resetXformStack!" {
            if i != 0 {
                return Err("xformOpOrder: !resetXformStack! must come first".into());
            }
            reset = true;
            continue;
        }
        let (inv, name) = match op.strip_prefix("!invert!") {
            Some(n) => (true, n),
            None => (false, op.as_str()),
        };
        let v = attr_value(prim, name)?
            .ok_or_else(|| format!("xformOpOrder names {name}, which is not authored"))?;
        let kind_ = name
            .strip_prefix("xformOp:")
            .ok_or_else(|| format!("xformOpOrder entry {name} is not an xformOp"))?;
        let kind_ = kind_.split(':').next().unwrap_or(kind_);
        let bad = || format!("{name}: {} does not fit the op", kind(&v));
        let vec3 = || vec3_of(&v).ok_or_else(bad);
        let angle = || scalar(&v).map(f64::to_radians).ok_or_else(bad);
        let op_m = match kind_ {
            "translate" => DMat4::from_translation(vec3()?),
            "translateX" => DMat4::from_translation(DVec3::X * scalar(&v).ok_or_else(bad)?),
            "translateY" => DMat4::from_translation(DVec3::Y * scalar(&v).ok_or_else(bad)?),
            "translateZ" => DMat4::from_translation(DVec3::Z * scalar(&v).ok_or_else(bad)?),
            "scale" => DMat4::from_scale(vec3()?),
            "scaleX" => DMat4::from_scale(DVec3::new(scalar(&v).ok_or_else(bad)?, 1.0, 1.0)),
            "scaleY" => DMat4::from_scale(DVec3::new(1.0, scalar(&v).ok_or_else(bad)?, 1.0)),
            "scaleZ" => DMat4::from_scale(DVec3::new(1.0, 1.0, scalar(&v).ok_or_else(bad)?)),
            "rotateX" => DMat4::from_rotation_x(angle()?),
            "rotateY" => DMat4::from_rotation_y(angle()?),
            "rotateZ" => DMat4::from_rotation_z(angle()?),
            "rotateXYZ" | "rotateXZY" | "rotateYXZ" | "rotateYZX" | "rotateZXY" | "rotateZYX" => {
                let a = vec3()?;
                let r = |c: u8| match c {
                    b'X' => DMat4::from_rotation_x(a.x.to_radians()),
                    b'Y' => DMat4::from_rotation_y(a.y.to_radians()),
                    _ => DMat4::from_rotation_z(a.z.to_radians()),
                };
                // rotateABC turns about A first: M = R_C · R_B · R_A (column vectors).
                let b = kind_.as_bytes();
                r(b[8]) * r(b[7]) * r(b[6])
            }
            "orient" => {
                let q = match &v {
                    sdf::Value::Quatf(q) => {
                        DQuat::from_xyzw(q.x as f64, q.y as f64, q.z as f64, q.w as f64)
                    }
                    sdf::Value::Quatd(q) => DQuat::from_xyzw(q.x, q.y, q.z, q.w),
                    sdf::Value::Quath(q) => DQuat::from_xyzw(
                        f32::from(q.x) as f64,
                        f32::from(q.y) as f64,
                        f32::from(q.z) as f64,
                        f32::from(q.w) as f64,
                    ),
                    _ => return Err(bad()),
                };
                DMat4::from_quat(q.normalize())
            }
            "transform" => match &v {
                // USD's matrices act on row vectors (translation in the last row): their rows
                // are glam's columns.
                sdf::Value::Matrix4d(mm) => DMat4::from_cols_array(&mm.0),
                _ => return Err(bad()),
            },
            other => return Err(format!("{name}: unknown xformOp kind {other}")),
        };
        let op_m = if inv {
            if op_m.determinant().abs() < 1e-300 {
                return Err(format!(
                    "{op}: the matrix is singular and cannot be inverted"
                ));
            }
            op_m.inverse()
        } else {
            op_m
        };
        // The first op listed is the outermost.
        m *= op_m;
    }
    if !m.is_finite() {
        return Err("the transform is not finite".into());
    }
    Ok((m, reset))
}

/// An attribute's default value, or its earliest time sample when it has no default.
fn attr_value(prim: &usd::Prim, name: &str) -> Result<Option<sdf::Value>, String> {
    let a = prim.attribute(name);
    let v = a
        .get::<sdf::Value>()
        .map_err(|e| format!("{name}: {e:#}"))?;
    match v {
        Some(sdf::Value::ValueBlock) => Ok(None),
        Some(v) => Ok(Some(v)),
        None => a
            .get_at::<sdf::Value>(usd::TimeCode::EARLIEST)
            .map_err(|e| format!("{name}: {e:#}")),
    }
}

fn kind(v: &sdf::Value) -> String {
    let s = format!("{v:?}");
    s.split('(').next().unwrap_or("value").to_string()
}

fn token(v: &sdf::Value) -> Option<String> {
    match v {
        sdf::Value::Token(t) => Some(t.as_str().to_string()),
        sdf::Value::String(s) => Some(s.clone()),
        _ => None,
    }
}

fn scalar(v: &sdf::Value) -> Option<f64> {
    match v {
        sdf::Value::Double(x) => Some(*x),
        sdf::Value::Float(x) => Some(*x as f64),
        sdf::Value::Half(x) => Some(f32::from(*x) as f64),
        sdf::Value::Int(x) => Some(*x as f64),
        _ => None,
    }
}

fn vec3_of(v: &sdf::Value) -> Option<DVec3> {
    match v {
        sdf::Value::Vec3d(p) => Some(DVec3::new(p.x, p.y, p.z)),
        sdf::Value::Vec3f(p) => Some(DVec3::new(p.x as f64, p.y as f64, p.z as f64)),
        sdf::Value::Vec3h(p) => Some(DVec3::new(
            f32::from(p.x) as f64,
            f32::from(p.y) as f64,
            f32::from(p.z) as f64,
        )),
        _ => None,
    }
}

fn vec3s(v: &sdf::Value) -> Option<Vec<Vec3>> {
    floats_n::<3>(v).map(|a| a.into_iter().map(Vec3::from_array).collect())
}

/// An array value as `D` floats per element (scalars for D = 1; a lone scalar is one element).
fn floats_n<const D: usize>(v: &sdf::Value) -> Option<Vec<[f32; D]>> {
    use sdf::Value as V;
    let out: Vec<[f32; D]> = match (D, v) {
        (1, V::FloatVec(a)) => a.iter().map(|&x| [x; D]).collect(),
        (1, V::DoubleVec(a)) => a.iter().map(|&x| [x as f32; D]).collect(),
        (1, V::HalfVec(a)) => a.iter().map(|&x| [f32::from(x); D]).collect(),
        (1, V::Float(x)) => vec![[*x; D]],
        (1, V::Double(x)) => vec![[*x as f32; D]],
        (2, V::Vec2fVec(a)) => a.iter().map(|p| arr([p.x, p.y])).collect(),
        (2, V::Vec2dVec(a)) => a.iter().map(|p| arr([p.x as f32, p.y as f32])).collect(),
        (2, V::Vec2hVec(a)) => a
            .iter()
            .map(|p| arr([f32::from(p.x), f32::from(p.y)]))
            .collect(),
        (3, V::Vec3fVec(a)) => a.iter().map(|p| arr([p.x, p.y, p.z])).collect(),
        (3, V::Vec3dVec(a)) => a
            .iter()
            .map(|p| arr([p.x as f32, p.y as f32, p.z as f32]))
            .collect(),
        (3, V::Vec3hVec(a)) => a
            .iter()
            .map(|p| arr([f32::from(p.x), f32::from(p.y), f32::from(p.z)]))
            .collect(),
        _ => return None,
    };
    Some(out)
}

fn arr<const N: usize, const D: usize>(a: [f32; N]) -> [f32; D] {
    std::array::from_fn(|i| a[i])
}

/// Encodes strands as a `.usda` stage: one y-up `BasisCurves` prim `/groom/hair` of linear
/// curves with vertex widths (diameters), vertex `displayColor` when the strands have colors,
/// and uniform `st` root UVs; `metersPerUnit` as given. Numbers are written with Rust's
/// shortest round-trip formatting, so reading the file back gives the same f32 values.
pub fn encode_usda(s: &StrandSet, meters_per_unit: f64) -> Result<String, String> {
    use std::fmt::Write as _;
    s.validate()?;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "#usda 1.0\n(\n    defaultPrim = \"groom\"\n    doc = \"written by tress\"\n    metersPerUnit = {meters_per_unit:?}\n    upAxis = \"Y\"\n)\n\ndef Xform \"groom\"\n{{\n    def BasisCurves \"hair\"\n    {{\n        uniform token type = \"linear\""
    );
    let list = |o: &mut String, items: &mut dyn Iterator<Item = String>| {
        let mut first = true;
        for it in items {
            if !first {
                o.push_str(", ");
            }
            first = false;
            o.push_str(&it);
        }
    };
    o.push_str("        int[] curveVertexCounts = [");
    list(
        &mut o,
        &mut (0..s.strand_count()).map(|i| s.strand(i).len().to_string()),
    );
    o.push_str("]\n        point3f[] points = [");
    list(
        &mut o,
        &mut s
            .points
            .iter()
            .map(|p| format!("({:?}, {:?}, {:?})", p.x, p.y, p.z)),
    );
    o.push_str("]\n        float[] widths = [");
    list(
        &mut o,
        &mut s.radii.iter().map(|r| format!("{:?}", r * 2.0)),
    );
    o.push_str("] (\n            interpolation = \"vertex\"\n        )\n");
    if let Some(c) = &s.colors {
        o.push_str("        color3f[] primvars:displayColor = [");
        list(
            &mut o,
            &mut c
                .iter()
                .map(|p| format!("({:?}, {:?}, {:?})", p.x, p.y, p.z)),
        );
        o.push_str("] (\n            interpolation = \"vertex\"\n        )\n");
    }
    o.push_str("        texCoord2f[] primvars:st = [");
    list(
        &mut o,
        &mut s.root_uv.iter().map(|p| format!("({:?}, {:?})", p.x, p.y)),
    );
    o.push_str("] (\n            interpolation = \"uniform\"\n        )\n    }\n}\n");
    Ok(o)
}

/// The description lines of a prim for `tress hair info`.
pub fn describe_prim(p: &CurvesPrim) -> String {
    let ty = match p.basis {
        CurveBasis::Linear => "linear".to_string(),
        b => format!("cubic {}", basis_name(b)),
    };
    format!(
        "{}: {} curves, {ty}, {}; {}",
        p.path,
        p.curves,
        wrap_name(p.wrap),
        p.arrays.join(", ")
    )
}
