//! The procedural groomer: a hair ball or a head-like scalp, seeded and deterministic.
//!
//! Every strand is grown root to tip as a polyline of equal-length segments: it leaves the
//! scalp at an angle along a combing direction, bends toward gravity, and slides over the
//! head (points that would enter the head, inflated by the strand's layer offset, are pushed
//! back onto it). A style displacement (wave or helix) rides on that base path in a
//! parallel-transported frame. Followers are then pulled toward their clump's guide strand,
//! more toward the tip; frizz (a smooth random walk growing toward the tip) and stray hairs
//! break the regularity. Each strand draws from its own random stream (seed, strand index), so
//! results never depend on order or thread count.

use crate::rng::Rng;
use crate::strands::{root_uv_about_origin, StrandSet};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// An axis-aligned ellipsoid: the head the scalp sits on (and the renderer's opaque occluder).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ellipsoid {
    /// Center (scene units).
    pub center: Vec3,
    /// Semi-axes along x, y, z (scene units).
    pub radii: Vec3,
}

impl Ellipsoid {
    /// The groomer's head: radii (7.5, 10, 9) at the origin, y up, the face toward +z.
    pub const HEAD: Ellipsoid = Ellipsoid {
        center: Vec3::ZERO,
        radii: Vec3::new(7.5, 10.0, 9.0),
    };

    /// A sphere of radius `r` at the origin.
    pub fn sphere(r: f32) -> Ellipsoid {
        Ellipsoid {
            center: Vec3::ZERO,
            radii: Vec3::splat(r),
        }
    }

    /// The scaled distance `|(p − center) / radii|`: below 1 inside, 1 on the surface.
    pub fn level(&self, p: Vec3) -> f32 {
        ((p - self.center) / self.radii).length()
    }

    /// Whether `p` is strictly inside.
    pub fn contains(&self, p: Vec3) -> bool {
        self.level(p) < 1.0
    }

    /// The outward unit normal of the level surface through `p` (the implicit gradient).
    pub fn normal(&self, p: Vec3) -> Vec3 {
        let g = (p - self.center) / (self.radii * self.radii);
        g.try_normalize().unwrap_or(Vec3::Y)
    }

    /// The surface point in unit-sphere direction `d` (d is scaled by the radii).
    pub fn surface_point(&self, d: Vec3) -> Vec3 {
        self.center + d * self.radii
    }

    /// `p` moved radially (from the center) onto the ellipsoid grown by `margin` on every axis
    /// when it lies inside that grown ellipsoid; otherwise `p` unchanged.
    pub fn push_out(&self, p: Vec3, margin: f32) -> Vec3 {
        let rel = p - self.center;
        let s = (rel / (self.radii + Vec3::splat(margin))).length();
        if s < 1.0 {
            if s > 1e-6 {
                self.center + rel / s
            } else {
                self.center + Vec3::new(0.0, self.radii.y + margin, 0.0)
            }
        } else {
            p
        }
    }

    /// Distance along the ray `origin + t·dir` to the first surface crossing with t > 0
    /// (`dir` need not be normalized; t is in units of `dir`), or None when the ray misses.
    pub fn ray_intersect(&self, origin: Vec3, dir: Vec3) -> Option<f32> {
        let o = (origin - self.center) / self.radii;
        let d = dir / self.radii;
        let a = d.dot(d);
        if a.is_nan() || a <= 0.0 {
            return None;
        }
        let b = o.dot(d);
        let c = o.dot(o) - 1.0;
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        let t0 = (-b - sq) / a;
        let t1 = (-b + sq) / a;
        if t0 > 0.0 {
            Some(t0)
        } else if t1 > 0.0 {
            Some(t1)
        } else {
            None
        }
    }
}

/// What the hair grows on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HairShape {
    /// Roots all over a small sphere (radius [`BALL_RADIUS`]), strands outward.
    Ball,
    /// Roots over the scalp of [`Ellipsoid::HEAD`] (top, back, sides; not the face).
    #[default]
    Head,
}

/// The strand shape along its length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Style {
    /// No systematic displacement.
    #[default]
    Straight,
    /// A planar wave of a few centimetres' period.
    Wavy,
    /// A helix (ringlets).
    Curly,
}

/// Radius of the hair ball's core sphere (scene units).
pub const BALL_RADIUS: f32 = 4.0;

impl HairShape {
    /// The lowercase name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            HairShape::Ball => "ball",
            HairShape::Head => "head",
        }
    }
}

impl Style {
    /// Every style, in the order pickers offer them.
    pub const ALL: [Style; 3] = [Style::Straight, Style::Wavy, Style::Curly];

    /// The lowercase name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Style::Straight => "straight",
            Style::Wavy => "wavy",
            Style::Curly => "curly",
        }
    }
}

impl FromStr for HairShape {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ball" => Ok(HairShape::Ball),
            "head" => Ok(HairShape::Head),
            _ => Err(format!("unknown hair shape {s:?}: expected ball or head")),
        }
    }
}

impl FromStr for Style {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "straight" => Ok(Style::Straight),
            "wavy" => Ok(Style::Wavy),
            "curly" => Ok(Style::Curly),
            _ => Err(format!(
                "unknown hair style {s:?}: expected straight, wavy or curly"
            )),
        }
    }
}

/// The groomer's controls. Lengths are scene units (~cm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroomParams {
    /// Ball or head.
    pub shape: HairShape,
    /// Straight, wavy or curly.
    pub style: Style,
    /// Number of strands.
    pub strands: usize,
    /// Points per strand (≥ 2; segments = points − 1).
    pub points_per_strand: usize,
    /// Longest strand length; strand lengths are `length × (1 − length_variation × u)`, u ∈ [0, 1).
    pub length: f32,
    /// Relative spread of strand lengths, in [0, 0.95].
    pub length_variation: f32,
    /// How fast strands bend downward (0 = none, 1 = hanging after a few cm).
    pub gravity: f32,
    /// How strongly followers are pulled to their clump's guide toward the tip, in [0, 1].
    pub clumping: f32,
    /// Per-strand irregular deviation that grows toward the tip (0 = none, 1 = very frizzy).
    pub frizz: f32,
    /// Fraction of strands that stray from the flow (ignore clumps, stick out), in [0, 1].
    pub stray_fraction: f32,
    /// Strand radius at the root (scene units).
    pub root_radius: f32,
    /// Strand radius at the tip (scene units).
    pub tip_radius: f32,
    /// Random seed: the same parameters and seed give identical strands.
    pub seed: u64,
}

impl Default for GroomParams {
    fn default() -> Self {
        GroomParams {
            shape: HairShape::Head,
            style: Style::Straight,
            strands: 20_000,
            points_per_strand: 24,
            length: 25.0,
            length_variation: 0.2,
            gravity: 1.0,
            clumping: 0.7,
            frizz: 0.15,
            stray_fraction: 0.01,
            root_radius: 0.004,
            tip_radius: 0.0015,
            seed: 1,
        }
    }
}

impl GroomParams {
    /// The default head groom (same as `Default`).
    pub fn head() -> Self {
        GroomParams::default()
    }

    /// A curly hair ball with shorter strands and little gravity.
    pub fn ball() -> Self {
        GroomParams {
            shape: HairShape::Ball,
            style: Style::Curly,
            length: 12.0,
            gravity: 0.5,
            clumping: 0.6,
            ..GroomParams::default()
        }
    }

    /// Checks every control is in range, naming the first field that is not.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [
            ("length", self.length),
            ("length_variation", self.length_variation),
            ("gravity", self.gravity),
            ("clumping", self.clumping),
            ("frizz", self.frizz),
            ("stray_fraction", self.stray_fraction),
            ("root_radius", self.root_radius),
            ("tip_radius", self.tip_radius),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(format!("{name}: must be a finite number, got {v}"));
            }
        }
        if self.points_per_strand < 2 || self.points_per_strand > 65_536 {
            return Err(format!(
                "points_per_strand: must be in 2..=65536, got {}",
                self.points_per_strand
            ));
        }
        if u32::try_from(self.strands as u64 * self.points_per_strand as u64).is_err() {
            return Err(format!(
                "strands: {} strands × {} points exceed 2^32 points",
                self.strands, self.points_per_strand
            ));
        }
        let ranges = [
            ("length", self.length, 1e-3, 1e4),
            ("length_variation", self.length_variation, 0.0, 0.95),
            ("gravity", self.gravity, 0.0, 100.0),
            ("clumping", self.clumping, 0.0, 1.0),
            ("frizz", self.frizz, 0.0, 10.0),
            ("stray_fraction", self.stray_fraction, 0.0, 1.0),
            ("root_radius", self.root_radius, 0.0, 10.0),
            ("tip_radius", self.tip_radius, 0.0, 10.0),
        ];
        for (name, v, lo, hi) in ranges {
            if !(lo..=hi).contains(&v) {
                return Err(format!("{name}: must be in [{lo}, {hi}], got {v}"));
            }
        }
        Ok(())
    }

    /// A copy with every control forced into its valid range (non-finite values take the default).
    pub fn sanitized(&self) -> GroomParams {
        let d = GroomParams::default();
        let fix =
            |v: f32, def: f32, lo: f32, hi: f32| if v.is_finite() { v.clamp(lo, hi) } else { def };
        let points_per_strand = self.points_per_strand.clamp(2, 65_536);
        let max_strands = (u32::MAX as usize) / points_per_strand;
        GroomParams {
            shape: self.shape,
            style: self.style,
            strands: self.strands.min(max_strands),
            points_per_strand,
            length: fix(self.length, d.length, 1e-3, 1e4),
            length_variation: fix(self.length_variation, d.length_variation, 0.0, 0.95),
            gravity: fix(self.gravity, d.gravity, 0.0, 100.0),
            clumping: fix(self.clumping, d.clumping, 0.0, 1.0),
            frizz: fix(self.frizz, d.frizz, 0.0, 10.0),
            stray_fraction: fix(self.stray_fraction, d.stray_fraction, 0.0, 1.0),
            root_radius: fix(self.root_radius, d.root_radius, 0.0, 10.0),
            tip_radius: fix(self.tip_radius, d.tip_radius, 0.0, 10.0),
            seed: self.seed,
        }
    }
}

/// A generated groom: the strands and the surface they grow from (the head or the ball's core),
/// which the renderer draws as an opaque occluder.
#[derive(Clone, Debug, PartialEq)]
pub struct Groom {
    /// The hair.
    pub strands: StrandSet,
    /// The head ellipsoid (or the ball's core sphere).
    pub head: Option<Ellipsoid>,
}

// Random stream tags: roots and shapes draw from independent streams.
const ROOT_STREAM: u64 = 0x524F_4F54;
const SHAPE_STREAM: u64 = 0x5348_4150;
/// Number of clumps (guides) for clumping; fixed so clump size on the scalp does not depend on
/// the strand count.
const CLUMPS: usize = 320;
/// Thickness of the hair layer over the scalp (cm): each strand settles at its own offset in it.
const HEAD_VOLUME: f32 = 1.2;
/// Smallest clearance from the head surface (cm).
const MIN_CLEARANCE: f32 = 0.03;
/// Bending toward gravity per cm of length at gravity 1.
const GRAVITY_PER_CM: f32 = 0.35;
/// Steering toward the combed flow per cm of length while on the scalp.
const FLOW_PER_CM: f32 = 0.6;
/// Fraction of gravity friction cancels while a strand lies on the scalp.
const FRICTION: f32 = 0.7;

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Whether unit-sphere direction `d` of the head lies on the scalp, `u` ∈ [0,1) softening the
/// hairline. The hairline height follows the azimuth: high over the forehead, lower above the
/// ears, lowest at the nape.
fn on_scalp(d: Vec3, u: f32) -> bool {
    let cos_phi = d.z / (d.x * d.x + d.z * d.z).sqrt().max(1e-6);
    // Forehead (cos φ = 1) at 0.42, sides at about −0.06, nape (cos φ = −1) at −0.55.
    let line = -0.065 + 0.485 * cos_phi;
    d.y > line + 0.1 * u
}

/// The root position (on the unit sphere) of strand `i`.
fn root_dir(shape: HairShape, seed: u64, i: usize) -> Vec3 {
    let mut r = Rng::new(seed ^ ROOT_STREAM, i as u64);
    match shape {
        HairShape::Ball => r.unit_vec(),
        HairShape::Head => {
            for _ in 0..256 {
                let d = r.unit_vec();
                if on_scalp(d, r.f32()) {
                    return d;
                }
            }
            Vec3::Y
        }
    }
}

/// The combing direction at a point near the scalp (`d` is its unit-sphere direction): away from
/// a center part over the top and front, backward around the sides (so the face stays clear),
/// straight down at the back.
fn comb(d: Vec3) -> Vec3 {
    let side = if d.x >= 0.0 { 1.0 } else { -1.0 };
    // The part only exists toward the front; at the back the flow is continuous across x = 0.
    let part = side * 0.35 * smoothstep(-0.4, 0.2, d.z) * smoothstep(-0.2, 0.5, d.y);
    let back = -0.9 * smoothstep(-0.6, 0.3, d.z);
    // Over the forehead the flow climbs back over the head; downward only behind the temples.
    let down = -0.5 + 0.8 * smoothstep(-0.1, 0.6, d.z);
    Vec3::new(d.x * 0.8 + part, down, back)
}

/// Nearest-guide lookup over unit-sphere root directions, a uniform grid over [-1, 1]³.
struct GuideGrid {
    cells: Vec<Vec<u32>>,
    dirs: Vec<Vec3>,
}

// Cells of 0.25: wider than the guides' spacing (~0.15), so the 27-cell search nearly always
// settles it without the brute-force fallback.
const GRID: usize = 8;

impl GuideGrid {
    fn cell_of(d: Vec3) -> [usize; 3] {
        let c = ((d + Vec3::ONE) * 0.5 * GRID as f32).floor();
        [c.x, c.y, c.z].map(|v| (v.max(0.0) as usize).min(GRID - 1))
    }

    fn new(dirs: Vec<Vec3>) -> Self {
        let mut cells = vec![Vec::new(); GRID * GRID * GRID];
        for (g, &d) in dirs.iter().enumerate() {
            let [x, y, z] = Self::cell_of(d);
            cells[(z * GRID + y) * GRID + x].push(g as u32);
        }
        GuideGrid { cells, dirs }
    }

    fn nearest(&self, d: Vec3) -> usize {
        let [cx, cy, cz] = Self::cell_of(d);
        let mut best = (f32::INFINITY, usize::MAX);
        for z in cz.saturating_sub(1)..(cz + 2).min(GRID) {
            for y in cy.saturating_sub(1)..(cy + 2).min(GRID) {
                for x in cx.saturating_sub(1)..(cx + 2).min(GRID) {
                    for &g in &self.cells[(z * GRID + y) * GRID + x] {
                        let e = self.dirs[g as usize].distance_squared(d);
                        if e < best.0 || (e == best.0 && (g as usize) < best.1) {
                            best = (e, g as usize);
                        }
                    }
                }
            }
        }
        // A guide beyond the neighbourhood may still be nearer than one found at its far edge.
        let cell = 2.0 / GRID as f32;
        if best.1 == usize::MAX || best.0 > cell * cell {
            for (g, gd) in self.dirs.iter().enumerate() {
                let e = gd.distance_squared(d);
                if e < best.0 {
                    best = (e, g);
                }
            }
        }
        best.1
    }
}

/// Per-strand random choices made once and shared by its growth and its detail passes.
struct StrandDraw {
    length: f32,
    stray: bool,
    stray_dir: Vec3,
    /// Style phase: a jitter in [-0.5, 0.5) until [`shaped`] turns it into radians.
    phase: f32,
    amp_scale: f32,
    period_scale: f32,
    /// Tilt of the wave plane out of the hair sheet: a jitter in [-0.5, 0.5) until [`shaped`].
    wave_angle: f32,
    lift: f32,
    layer: f32,
    tilt: Vec3,
}

fn draw(p: &GroomParams, i: usize) -> (StrandDraw, Rng) {
    let mut r = Rng::new(p.seed ^ SHAPE_STREAM, i as u64);
    let length = p.length * (1.0 - p.length_variation * r.f32());
    let stray = r.f32() < p.stray_fraction;
    let d = StrandDraw {
        length,
        stray,
        stray_dir: r.unit_vec(),
        phase: r.f32() - 0.5,
        amp_scale: 0.75 + 0.5 * r.f32(),
        period_scale: 0.85 + 0.3 * r.f32(),
        wave_angle: r.f32() - 0.5,
        lift: 0.25 + 0.3 * r.f32(),
        layer: HEAD_VOLUME * r.f32().powf(0.7),
        tilt: r.unit_vec(),
    };
    (d, r)
}

/// Strand `i`'s draw with its style phase and wave plane made final: waves follow a smooth
/// phase field over the head (neighbouring clumps wave nearly in step, as combed hair does) plus
/// a per-strand jitter; curls take a fully random phase.
fn shaped(p: &GroomParams, root_d: Vec3, i: usize) -> (StrandDraw, Rng) {
    let (mut sd, r) = draw(p, i);
    let tau = std::f32::consts::TAU;
    let field = tau * (0.3 * root_d.x.abs() + 0.3 * root_d.z + 0.5 * root_d.y);
    sd.phase = match p.style {
        Style::Curly => sd.phase * tau,
        _ => field + sd.phase * 0.8,
    };
    sd.wave_angle *= 0.9;
    (sd, r)
}

/// Grows strand `i`'s base path (gravity + collision) with its style displacement into `out`.
fn grow(p: &GroomParams, core: &Ellipsoid, root_d: Vec3, sd: &StrandDraw, out: &mut [Vec3]) {
    let n = out.len();
    let seg = sd.length / (n - 1) as f32;
    let root = core.surface_point(root_d);
    let normal = core.normal(root);
    let (flow, layer) = match p.shape {
        HairShape::Head => {
            let c = comb(root_d);
            let t = (c - normal * c.dot(normal))
                .try_normalize()
                .unwrap_or(-Vec3::Y);
            (t, sd.layer)
        }
        HairShape::Ball => (normal, 0.0),
    };
    let mut dir = match p.shape {
        HairShape::Head => (normal * sd.lift + flow * (1.0 - sd.lift)).normalize(),
        HairShape::Ball => (normal + sd.tilt * 0.25).normalize(),
    };
    let gravity = if sd.stray { p.gravity * 0.6 } else { p.gravity };
    let bend = (gravity * GRAVITY_PER_CM * seg).min(4.0);
    let steer = (FLOW_PER_CM * seg).min(4.0);
    let mut pos = root;
    out[0] = root;
    let mut arc = 0.0;
    for o in out.iter_mut().skip(1) {
        let margin = MIN_CLEARANCE + layer * smoothstep(0.0, 4.0, arc + seg);
        // Near the scalp the strand follows the combed flow and friction holds it against
        // gravity; once it leaves the head it hangs freely.
        let contact = if p.shape == HairShape::Head {
            let gap = core.level(pos) - core.level(core.push_out(pos, margin));
            1.0 - smoothstep(0.0, 0.08, gap)
        } else {
            0.0
        };
        // Only an upward-facing scalp supports hair; under the head it falls away.
        let n = core.normal(pos);
        let contact = contact * smoothstep(-0.35, 0.35, n.y);
        if contact > 0.0 {
            let f = comb(((pos - core.center) / core.radii).normalize_or_zero());
            if let Some(f) = (f - n * f.dot(n)).try_normalize() {
                dir = (dir + f * (steer * contact)).normalize();
            }
        }
        let g = bend * (1.0 - FRICTION * contact);
        dir = (dir - Vec3::Y * g).try_normalize().unwrap_or(-Vec3::Y);
        if sd.stray {
            dir = (dir + sd.stray_dir * (0.05 * seg)).normalize();
        }
        arc += seg;
        let mut q = pos + dir * seg;
        let pushed = core.push_out(q, margin);
        if pushed != q {
            // Slide along the head: keep the segment length, then make sure it is outside.
            dir = (pushed - pos).try_normalize().unwrap_or(dir);
            q = core.push_out(pos + dir * seg, margin);
        }
        pos = q;
        *o = q;
    }
    style_offsets(p, sd, seg, normal, out);
}

/// Adds the style displacement (wave or helix) to a base path, in a parallel-transported frame.
fn style_offsets(
    p: &GroomParams,
    sd: &StrandDraw,
    seg: f32,
    surface_normal: Vec3,
    path: &mut [Vec3],
) {
    let (amp, period, min_segs) = match p.style {
        Style::Straight => return,
        Style::Wavy => (0.9, 5.5, 5.0),
        Style::Curly => (0.75, 2.8, 6.0),
    };
    let n = path.len();
    // A period of too few segments would alias into zigzags: stretch it.
    let period = (period * sd.period_scale).max(min_segs * seg);
    let amp = amp * sd.amp_scale * if sd.stray { 0.5 } else { 1.0 };
    let base: Vec<Vec3> = path.to_vec();
    let t0 = (base[1] - base[0]).try_normalize().unwrap_or(Vec3::Y);
    // Start the frame from the surface normal so waves lie in the sheet of hair (side to side
    // across the layer), tilted out of it by the strand's wave angle.
    let mut nrm = (surface_normal - t0 * surface_normal.dot(t0))
        .try_normalize()
        .unwrap_or_else(|| t0.any_orthonormal_vector());
    let (sa, ca) = sd.wave_angle.sin_cos();
    for k in 1..n {
        let tan = (base[(k + 1).min(n - 1)] - base[k - 1])
            .try_normalize()
            .unwrap_or(t0);
        nrm = (nrm - tan * nrm.dot(tan)).try_normalize().unwrap_or(nrm);
        let bin = tan.cross(nrm);
        let s = k as f32 * seg;
        let t = k as f32 / (n - 1) as f32;
        // Hair pressed on the scalp is sleek: the style shows once the strand leaves the head.
        let a = amp * smoothstep(0.12, 0.4, t);
        let ph = sd.phase + std::f32::consts::TAU * s / period;
        let off = match p.style {
            Style::Wavy => (bin * ca + nrm * sa) * (a * ph.sin()),
            _ => (nrm * ph.cos() + bin * ph.sin()) * a,
        };
        path[k] = base[k] + off;
    }
}

/// What every strand's generation reads.
struct Ctx<'a> {
    p: &'a GroomParams,
    core: &'a Ellipsoid,
    roots: &'a [Vec3],
    guide_paths: &'a [Vec3],
    guide_lengths: &'a [f32],
    guide_count: usize,
    grid: &'a GuideGrid,
}

impl Ctx<'_> {
    /// Generates strand `i` into `out` (its points, root first).
    fn strand(&self, i: usize, out: &mut [Vec3]) {
        let (p, core, n) = (self.p, self.core, out.len());
        let (mut sd, mut rng) = shaped(p, self.roots[i], i);
        let guide = (self.guide_count > 0 && !sd.stray).then(|| self.grid.nearest(self.roots[i]));
        if let Some(g) = guide.filter(|&g| g != i) {
            // Curls and waves form in clumps: followers take their guide's phase, plane and
            // period, jittered less the stronger the clumping.
            let (gd, _) = shaped(p, self.roots[g], g);
            let (own, _) = shaped(p, self.roots[i], i);
            let loose = 1.0 - p.clumping;
            sd.phase = gd.phase + (own.phase - gd.phase) * loose;
            sd.wave_angle = gd.wave_angle + (own.wave_angle - gd.wave_angle) * loose;
            sd.period_scale = gd.period_scale + (sd.period_scale - gd.period_scale) * loose;
        }
        grow(p, core, self.roots[i], &sd, out);
        let seg = sd.length / (n - 1) as f32;
        if let Some(g) = guide {
            let gp = &self.guide_paths[g * n..(g + 1) * n];
            // Pull toward the guide point at the same distance from the root (not the same
            // index), so a follower keeps its own length and clump tips taper into wisps.
            let ratio = sd.length / self.guide_lengths[g];
            let last = (n - 1) as f32;
            for (k, q) in out.iter_mut().enumerate().skip(1) {
                let t = k as f32 / last;
                let w = p.clumping * 0.95 * smoothstep(0.0, 0.7, t);
                let f = k as f32 * ratio;
                let target = if f < last {
                    let j = f as usize;
                    gp[j].lerp(gp[j + 1], f - j as f32)
                } else {
                    gp[n - 1] + (gp[n - 1] - gp[n - 2]) * (f - last)
                };
                *q = q.lerp(target, w);
            }
        }
        // Frizz: a smooth random walk of the displacement, so it grows toward the tip.
        let frizz = if sd.stray {
            p.frizz * 1.5 + 0.05
        } else {
            p.frizz
        };
        if frizz > 0.0 {
            let mut vel = Vec3::ZERO;
            let mut off = Vec3::ZERO;
            for q in out.iter_mut().skip(1) {
                let kick = Vec3::new(rng.gauss(), rng.gauss(), rng.gauss());
                vel = vel * 0.6 + kick * (frizz * 0.12 * seg);
                off += vel;
                *q += off;
            }
        }
        for q in out.iter_mut().skip(1) {
            *q = core.push_out(*q, MIN_CLEARANCE);
        }
    }
}

/// Generates a groom. Out-of-range controls are clamped first (see [`GroomParams::sanitized`];
/// call [`GroomParams::validate`] to report them instead).
pub fn generate(params: &GroomParams) -> Groom {
    let p = params.sanitized();
    let n = p.points_per_strand;
    let count = p.strands;
    let core = match p.shape {
        HairShape::Head => Ellipsoid::HEAD,
        HairShape::Ball => Ellipsoid::sphere(BALL_RADIUS),
    };
    let roots: Vec<Vec3> = (0..count).map(|i| root_dir(p.shape, p.seed, i)).collect();

    // Guides: the first CLUMPS strands, grown without frizz; every strand follows its nearest.
    let guides = if p.clumping > 0.0 {
        CLUMPS.min(count)
    } else {
        0
    };
    let mut guide_paths = vec![Vec3::ZERO; guides * n];
    let mut guide_lengths = vec![0.0f32; guides];
    for g in 0..guides {
        let (sd, _) = shaped(&p, roots[g], g);
        guide_lengths[g] = sd.length;
        grow(
            &p,
            &core,
            roots[g],
            &sd,
            &mut guide_paths[g * n..(g + 1) * n],
        );
    }
    let grid = GuideGrid::new(roots[..guides].to_vec());

    let mut points = vec![Vec3::ZERO; count * n];
    let mut radii = vec![0.0f32; count * n];
    for (k, r) in radii.iter_mut().take(n).enumerate() {
        let t = k as f32 / (n - 1) as f32;
        *r = p.root_radius + (p.tip_radius - p.root_radius) * t * t;
    }
    for i in 1..count {
        radii.copy_within(0..n, i * n);
    }
    let ctx = Ctx {
        p: &p,
        core: &core,
        roots: &roots,
        guide_paths: &guide_paths,
        guide_lengths: &guide_lengths,
        guide_count: guides,
        grid: &grid,
    };
    // Strands are independent (each has its own random stream), so splitting them over
    // threads gives the same bytes as one thread.
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(8);
    let per = count.div_ceil(threads).max(2048);
    if threads == 1 || count <= per {
        for (i, out) in points.chunks_exact_mut(n).enumerate() {
            ctx.strand(i, out);
        }
    } else {
        std::thread::scope(|scope| {
            for (c, chunk) in points.chunks_mut(per * n).enumerate() {
                let ctx = &ctx;
                scope.spawn(move || {
                    for (j, out) in chunk.chunks_exact_mut(n).enumerate() {
                        ctx.strand(c * per + j, out);
                    }
                });
            }
        });
    }
    let offsets: Vec<u32> = (0..=count).map(|i| (i * n) as u32).collect();
    let root_uv: Vec<Vec2> = (0..count)
        .map(|i| root_uv_about_origin(points[i * n]))
        .collect();
    Groom {
        strands: StrandSet {
            points,
            radii,
            colors: None,
            offsets,
            root_uv,
        },
        head: Some(core),
    }
}
