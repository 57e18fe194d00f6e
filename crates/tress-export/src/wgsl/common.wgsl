// ---------------------------------------------------------------------------------------------
// tress shading library (written by `tress export`; the part shared by every graph).
// Fiber frame of the eval contract: x along the hair tangent (root to tip), sin θ = w.x,
// φ = atan2(w.z, w.y); ω_o points toward the viewer, ω_i toward the light (unit vectors).
// Results are the projected scattering P (outgoing radiance per unit incident radiance per
// steradian, cos θ_i included), linear RGB.
// ---------------------------------------------------------------------------------------------

const TRESS_PI: f32 = 3.14159265358979323846;
const TRESS_FRAC_PI_2: f32 = 1.57079632679489661923;
const TRESS_DEG: f32 = 0.0174532925199432957692;
const TRESS_MIN_WIDTH_DEG: f32 = 1e-3;
const TRESS_GAUSS_MIN: f32 = -72.0;
const TRESS_MIN_VAR: f32 = 1e-12;
const TRESS_A_MAX: f32 = 0.9999;
const TRESS_LN_MIN_THROUGH: f32 = -69.0;
const TRESS_MASS_FLOOR: f32 = 0.05;
const TRESS_MAIN_HALF: f32 = 1.39626340159546366860;

// ---- Hashing (64-bit arithmetic on (lo, hi) pairs of u32) -------------------------------------

fn tress_mul32(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    return vec2<u32>((p00 & 0xffffu) | (mid << 16u), p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u));
}

fn tress_mul64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let ll = tress_mul32(a.x, b.x);
    return vec2<u32>(ll.x, ll.y + a.x * b.y + a.y * b.x);
}

fn tress_shr64(a: vec2<u32>, s: u32) -> vec2<u32> {
    return vec2<u32>((a.x >> s) | (a.y << (32u - s)), a.y >> s);
}

// SplitMix64's finalizer (tress_shading::hash::mix64).
fn tress_mix64(z0: vec2<u32>) -> vec2<u32> {
    let lo = z0.x + 0x7F4A7C15u;
    let carry = select(0u, 1u, lo < z0.x);
    var z = vec2<u32>(lo, z0.y + 0x9E3779B9u + carry);
    z = tress_mul64(z ^ tress_shr64(z, 30u), vec2<u32>(0x1CE4E5B9u, 0xBF58476Du));
    z = tress_mul64(z ^ tress_shr64(z, 27u), vec2<u32>(0x133111EBu, 0x94D049BBu));
    return z ^ tress_shr64(z, 31u);
}

// A uniform value in [0, 1) from a stream key ((seed << 32) ^ mix64(stream)) and a strand.
fn tress_keyed_random(key: vec2<u32>, strand: u32) -> f32 {
    let m = tress_mix64(vec2<u32>(key.x ^ strand, key.y));
    return f32(m.y >> 8u) * (1.0 / 16777216.0);
}

fn tress_hash32(x0: u32) -> u32 {
    var x = x0;
    x = x ^ (x >> 16u);
    x = x * 0x7feb352du;
    x = x ^ (x >> 15u);
    x = x * 0x846ca68bu;
    return x ^ (x >> 16u);
}

fn tress_is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// ---- Map helpers ------------------------------------------------------------------------------

fn tress_lerp(a: vec3<f32>, b: vec3<f32>, s: vec3<f32>) -> vec3<f32> {
    return a * (vec3<f32>(1.0) - s) + b * s;
}

fn tress_lattice(seed: u32, x: i32, y: i32, z: i32) -> f32 {
    let h = tress_hash32(seed ^ tress_hash32((bitcast<u32>(x) * 0x8da6b343u)
        ^ tress_hash32((bitcast<u32>(y) * 0xd8163841u) ^ (bitcast<u32>(z) * 0xcb1ab31fu))));
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

fn tress_value_noise(p: vec3<f32>, seed: u32, octaves: u32) -> f32 {
    var sum = 0.0;
    var amp = 1.0;
    var norm = 0.0;
    var q = p;
    for (var o = 0u; o < octaves; o = o + 1u) {
        let s = seed + o * 0x9e3779b9u;
        let f = floor(q);
        let d = q - f;
        let w = d * d * (vec3<f32>(3.0) - 2.0 * d);
        let x = i32(f.x);
        let y = i32(f.y);
        let z = i32(f.z);
        let c000 = tress_lattice(s, x, y, z);
        let c100 = tress_lattice(s, x + 1, y, z);
        let c010 = tress_lattice(s, x, y + 1, z);
        let c110 = tress_lattice(s, x + 1, y + 1, z);
        let c001 = tress_lattice(s, x, y, z + 1);
        let c101 = tress_lattice(s, x + 1, y, z + 1);
        let c011 = tress_lattice(s, x, y + 1, z + 1);
        let c111 = tress_lattice(s, x + 1, y + 1, z + 1);
        let x00 = c000 + (c100 - c000) * w.x;
        let x10 = c010 + (c110 - c010) * w.x;
        let x01 = c001 + (c101 - c001) * w.x;
        let x11 = c011 + (c111 - c011) * w.x;
        let y0 = x00 + (x10 - x00) * w.y;
        let y1 = x01 + (x11 - x01) * w.y;
        sum = sum + amp * (y0 + (y1 - y0) * w.z);
        norm = norm + amp;
        amp = amp * 0.5;
        q = q * 2.0;
    }
    return sum / norm;
}

fn tress_hsv_adjust(c0: vec3<f32>, dh: f32, fs: f32, fv: f32) -> vec3<f32> {
    let c = max(c0, vec3<f32>(0.0));
    let mx = max(c.x, max(c.y, c.z));
    let mn = min(c.x, min(c.y, c.z));
    let d = mx - mn;
    var h = 0.0;
    if d <= 0.0 {
        h = 0.0;
    } else if mx == c.x {
        h = (c.y - c.z) / d;
        if h < 0.0 {
            h = h + 6.0;
        }
    } else if mx == c.y {
        h = (c.z - c.x) / d + 2.0;
    } else {
        h = (c.x - c.y) / d + 4.0;
    }
    var s = 0.0;
    if mx > 0.0 {
        s = d / mx;
    }
    let hh = h / 6.0 + dh / 360.0;
    let ss = clamp(s * fs, 0.0, 1.0);
    let vv = mx * fv;
    let h6 = (hh - floor(hh)) * 6.0;
    let cc = vv * ss;
    let x = cc * (1.0 - abs((h6 - 2.0 * floor(0.5 * h6)) - 1.0));
    let m = vv - cc;
    let sector = u32(max(h6, 0.0));
    var rgb = vec3<f32>(cc, 0.0, x);
    switch sector {
        case 0u: { rgb = vec3<f32>(cc, x, 0.0); }
        case 1u: { rgb = vec3<f32>(x, cc, 0.0); }
        case 2u: { rgb = vec3<f32>(0.0, cc, x); }
        case 3u: { rgb = vec3<f32>(0.0, x, cc); }
        case 4u: { rgb = vec3<f32>(x, 0.0, cc); }
        default: { rgb = vec3<f32>(cc, 0.0, x); }
    }
    return rgb + vec3<f32>(m);
}

fn tress_powf(a: f32, b: f32) -> f32 {
    let x = max(a, 0.0);
    if b == 0.0 {
        return 1.0;
    }
    if x == 0.0 {
        return select(bitcast<f32>(0x7f800000u), 0.0, b > 0.0);
    }
    return pow(x, b);
}

fn tress_power(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(tress_powf(a.x, b.x), tress_powf(a.y, b.y), tress_powf(a.z, b.z));
}

fn tress_divide(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let zero = b == vec3<f32>(0.0);
    return select(a / select(b, vec3<f32>(1.0), zero), vec3<f32>(0.0), zero);
}

fn tress_gradient(root: vec3<f32>, tip: vec3<f32>, a: f32, b: f32, t: f32, smooth_: bool) -> vec3<f32> {
    var s = 0.0;
    if b != a {
        s = clamp((t - a) / (b - a), 0.0, 1.0);
    } else if t >= a {
        s = 1.0;
    }
    if smooth_ {
        s = s * s * (3.0 - 2.0 * s);
    }
    return tress_lerp(root, tip, vec3<f32>(s));
}

fn tress_remap(v: vec3<f32>, lo: f32, hi: f32, to_min: vec3<f32>, to_max: vec3<f32>, clamp_: bool) -> vec3<f32> {
    let span = hi - lo;
    var s = select(vec3<f32>(0.0), vec3<f32>(1.0), v >= vec3<f32>(lo));
    if span != 0.0 {
        s = (v - vec3<f32>(lo)) / span;
    }
    if clamp_ {
        s = clamp(s, vec3<f32>(0.0), vec3<f32>(1.0));
    }
    return tress_lerp(to_min, to_max, s);
}

fn tress_glint_noise_angle(key: vec2<u32>, strand: u32, lo: f32, hi: f32, step: f32) -> f32 {
    let a = lo + (hi - lo) * tress_keyed_random(key, strand);
    return floor(a / step + 0.5) * step;
}

fn tress_glint_noise_intensity(key: vec2<u32>, strand: u32, intensity: f32, jitter: f32) -> f32 {
    let k = tress_keyed_random(key, strand);
    return intensity * max(1.0 + jitter * (2.0 * k - 1.0), 0.0);
}

fn tress_sigma_from_melanin(eu: f32, pheo: f32) -> vec3<f32> {
    return eu * vec3<f32>(0.419, 0.697, 1.37) + pheo * vec3<f32>(0.187, 0.4, 1.05);
}

fn tress_sigma_from_color(c0: vec3<f32>, b: f32) -> vec3<f32> {
    let c = clamp(c0, vec3<f32>(1e-4), vec3<f32>(1.0));
    let b2 = b * b;
    let b3 = b2 * b;
    let b4 = b2 * b2;
    let b5 = b4 * b;
    let denom = 5.969 - 0.215 * b + 2.532 * b2 - 10.73 * b3 + 5.574 * b4 + 0.245 * b5;
    let x = log(c) / denom;
    return x * x;
}

// The patch rule: clamp to the input's hard range; a non-finite channel takes the fallback.
fn tress_patch(v: vec3<f32>, lo: f32, hi: f32, fallback: vec3<f32>) -> vec3<f32> {
    let c = min(max(v, vec3<f32>(lo)), vec3<f32>(hi));
    let ok = vec3<bool>(tress_is_finite(v.x), tress_is_finite(v.y), tress_is_finite(v.z));
    return select(fallback, c, ok);
}

// ---- Material records -------------------------------------------------------------------------

// One AFC lobe set (degrees, as in the graph).
struct TressLobes {
    r_color: vec3<f32>,
    r_intensity: f32,
    r_shift: f32,
    r_width: f32,
    tt_color: vec3<f32>,
    tt_intensity: f32,
    tt_shift: f32,
    tt_width: f32,
    tt_azimuthal_width: f32,
    trt_color: vec3<f32>,
    trt_intensity: f32,
    trt_shift: f32,
    trt_width: f32,
    glint_color: vec3<f32>,
    // 1: the glints have their own color; 0: they follow TRT's.
    glint_own_color: u32,
    glint_intensity: f32,
    glint_azimuthal_width: f32,
    glint_angle_min: f32,
    glint_angle_max: f32,
    seed: u32,
}

// The multiple-scattering controls (degrees for the back shift and width).
struct TressMultiple {
    forward_color: vec3<f32>,
    forward_intensity: f32,
    back_color: vec3<f32>,
    back_intensity: f32,
    back_shift: f32,
    back_width: f32,
    d_f: f32,
    d_b: f32,
}

// An AFC material: single scattering, the multiple-scattering lobe set and controls.
struct TressAfcMaterial {
    single: TressLobes,
    multiple_lobes: TressLobes,
    multiple: TressMultiple,
}

// The physical fiber (pbrt-v3's hair: σ_a per unit diameter, η, β_m, β_n, α in degrees).
struct TressPhysicalMaterial {
    sigma_a: vec3<f32>,
    eta: f32,
    beta_m: f32,
    beta_n: f32,
    alpha: f32,
    multiple: TressMultiple,
}

// ---- Angles -----------------------------------------------------------------------------------

struct TressPair {
    theta_i: f32,
    theta_o: f32,
    theta_h: f32,
    abs_phi: f32,
    phi_to_pi: f32,
    projection: f32,
    cos_half_phi: f32,
}

fn tress_pair(wo: vec3<f32>, wi: vec3<f32>) -> TressPair {
    let si = clamp(wi.x, -1.0, 1.0);
    let so = clamp(wo.x, -1.0, 1.0);
    let ti = tress_asin(si);
    let to = tress_asin(so);
    let ci = sqrt(max((1.0 - si) * (1.0 + si), 0.0));
    let co = sqrt(max((1.0 - so) * (1.0 + so), 0.0));
    let d = wo.y * wi.y + wo.z * wi.z;
    let cr = abs(wi.y * wo.z - wi.z * wo.y);
    let flat = cr == 0.0 && d == 0.0;
    let back_x = select(-d, -1.0, flat);
    let pmp = tress_atan2(cr, back_x);
    let cos2_d = 0.5 * (1.0 + co * ci + so * si);
    var a: TressPair;
    a.theta_i = ti;
    a.theta_o = to;
    a.theta_h = 0.5 * (ti + to);
    a.abs_phi = TRESS_PI - pmp;
    a.phi_to_pi = pmp;
    a.projection = ci / max(cos2_d, 1e-12);
    a.cos_half_phi = tress_sin_quadrant(0.5 * pmp);
    return a;
}

fn tress_gauss(x: f32) -> f32 {
    return select(exp(x), 0.0, x < TRESS_GAUSS_MIN);
}

fn tress_gauss3(x: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(tress_gauss(x.x), tress_gauss(x.y), tress_gauss(x.z));
}

// ---- Energy integrals -------------------------------------------------------------------------

fn tress_erf_cheb(x: f32) -> f32 {
    let z = abs(x);
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418
        + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587
        + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * exp(poly);
    return select(erfc - 1.0, 1.0 - erfc, x >= 0.0);
}

fn tress_gaussian_segment(a: f32, b: f32, c: f32, gamma: f32) -> f32 {
    let s = 1.41421356237 * gamma;
    return gamma * 1.25331413732 * (tress_erf_cheb((b - c) / s) - tress_erf_cheb((a - c) / s));
}

fn tress_erf_antiderivative(x: f32) -> f32 {
    return x * tress_erf_cheb(x) + exp(-x * x) * 0.564189583548;
}

fn tress_gaussian_segment_avg(a: f32, b: f32, c0: f32, c1: f32, gamma: f32) -> f32 {
    let s = 1.41421356237 * gamma;
    let span = c1 - c0;
    if span <= 1e-4 * s {
        return tress_gaussian_segment(a, b, 0.5 * (c0 + c1), gamma);
    }
    let ib = s * (tress_erf_antiderivative((b - c0) / s) - tress_erf_antiderivative((b - c1) / s));
    let ia = s * (tress_erf_antiderivative((a - c0) / s) - tress_erf_antiderivative((a - c1) / s));
    return gamma * 1.25331413732 * (ib - ia) / span;
}

// Azimuthal integrals [back, forward] of R/TRT, TT and the glint (per unit I_G).
struct TressAzimuthal {
    r: vec2<f32>,
    tt: vec2<f32>,
    glint: vec2<f32>,
}

fn tress_width_rad(deg: f32) -> f32 {
    return max(deg, TRESS_MIN_WIDTH_DEG) * TRESS_DEG;
}

fn tress_azimuthal(p: TressLobes) -> TressAzimuthal {
    let r_back = 2.82842712475;
    let g = tress_width_rad(p.tt_azimuthal_width);
    let c0 = min(p.glint_angle_min, p.glint_angle_max) * TRESS_DEG;
    let c1 = max(p.glint_angle_min, p.glint_angle_max) * TRESS_DEG;
    let gg = tress_width_rad(p.glint_azimuthal_width);
    var az: TressAzimuthal;
    az.r = vec2<f32>(r_back, 4.0 - r_back);
    az.tt = max(vec2<f32>(2.0 * tress_gaussian_segment(0.0, TRESS_FRAC_PI_2, TRESS_PI, g),
        2.0 * tress_gaussian_segment(TRESS_FRAC_PI_2, TRESS_PI, TRESS_PI, g)), vec2<f32>(0.0));
    az.glint = max(vec2<f32>(2.0 * tress_gaussian_segment_avg(0.0, TRESS_FRAC_PI_2, c0, c1, gg),
        2.0 * tress_gaussian_segment_avg(TRESS_FRAC_PI_2, TRESS_PI, c0, c1, gg)), vec2<f32>(0.0));
    return az;
}

// The interval and weight of θ in the dual-scattering tables (193 inclinations: 0.25° apart in
// the grazing bands |θ| > 80°, 1.43° apart inside).
struct TressLookup {
    i: u32,
    t: f32,
}

fn tress_table_lookup(theta: f32) -> TressLookup {
    let inv_h_end = 40.0 / (TRESS_FRAC_PI_2 - TRESS_MAIN_HALF);
    let inv_h_main = 112.0 / (2.0 * TRESS_MAIN_HALF);
    var x = 0.0;
    var base = 0u;
    var n = 40.0;
    if theta < -TRESS_MAIN_HALF {
        x = (theta + TRESS_FRAC_PI_2) * inv_h_end;
    } else if theta <= TRESS_MAIN_HALF {
        x = (theta + TRESS_MAIN_HALF) * inv_h_main;
        base = 40u;
        n = 112.0;
    } else {
        x = (theta - TRESS_MAIN_HALF) * inv_h_end;
        base = 152u;
    }
    x = clamp(x, 0.0, n);
    let i = min(u32(x), u32(n) - 1u);
    var l: TressLookup;
    l.i = base + i;
    l.t = x - f32(i);
    return l;
}

// ---- Dual scattering (shared by the AFC and the physical model) -------------------------------

struct TressTerms {
    scale: f32,
    a_f: vec3<f32>,
    a_b: vec3<f32>,
    alpha_f: vec3<f32>,
    alpha_b: vec3<f32>,
    beta_f2: vec3<f32>,
    beta_b2: vec3<f32>,
}

fn tress_normalization_scale(e: vec3<f32>, unit: bool) -> f32 {
    let m = max(e.x, max(e.y, e.z));
    if unit {
        if m > 1e-12 && tress_is_finite(m) {
            return 1.0 / m;
        }
        return 1.0;
    }
    if m > 1.0 {
        return 1.0 / m;
    }
    return 1.0;
}

fn tress_inv_energy(e: vec3<f32>) -> vec3<f32> {
    let ok = abs(e) > vec3<f32>(1e-30);
    return select(vec3<f32>(0.0), vec3<f32>(1.0) / select(vec3<f32>(1.0), e, ok), ok);
}

fn tress_from_moments(eb: vec3<f32>, ef: vec3<f32>, sb: vec3<f32>, sf: vec3<f32>, vb: vec3<f32>,
    vf: vec3<f32>, unit: bool) -> TressTerms {
    var t: TressTerms;
    t.scale = tress_normalization_scale(eb + ef, unit);
    let inv_f = tress_inv_energy(ef);
    let inv_b = tress_inv_energy(eb);
    t.a_f = ef * t.scale;
    t.a_b = eb * t.scale;
    t.alpha_f = sf * inv_f;
    t.alpha_b = sb * inv_b;
    t.beta_f2 = vf * inv_f;
    t.beta_b2 = vb * inv_b;
    return t;
}

// What the back and forward parts need at one incident inclination (model.md §4).
struct TressBackForward {
    a_f: vec3<f32>,
    beta_f2: vec3<f32>,
    back_center: vec3<f32>,
    var_b: vec3<f32>,
    back_weight: vec3<f32>,
    forward_weight: vec3<f32>,
    direct_inv_var: vec3<f32>,
    direct_norm: vec3<f32>,
}

fn tress_widen3(v: vec3<f32>, beta: f32) -> vec3<f32> {
    let b2 = vec3<f32>(beta * beta);
    let min_back_var = (0.5 * TRESS_DEG) * (0.5 * TRESS_DEG);
    if beta >= 0.0 {
        return v + b2;
    }
    return min(max(v - b2, vec3<f32>(min_back_var)), v);
}

// A_b, Δ_b, σ_b; `summed`: Δ_b and σ_b of the path series summed exactly (the physical model),
// else Zinke's published approximations (AFC).
fn tress_back_forward(t: TressTerms, d_b: f32, summed: bool, m: TressMultiple) -> TressBackForward {
    let one3 = vec3<f32>(1.0);
    let af = min(max(t.a_f, vec3<f32>(0.0)), vec3<f32>(TRESS_A_MAX));
    let ab = min(max(t.a_b, vec3<f32>(0.0)), one3 - af);
    let bf2 = max(t.beta_f2, vec3<f32>(0.0));
    let bb2 = max(t.beta_b2, vec3<f32>(0.0));
    let af2 = af * af;
    let ab2 = ab * ab;
    let ab3 = ab2 * ab;
    let one = one3 - af2;
    let one2 = one * one;
    let inv_one = one3 / one;
    let inv_one2 = inv_one * inv_one;
    let inv_one3 = inv_one2 * inv_one;
    let big_a = ab * af2 * inv_one + ab3 * af2 * inv_one3;
    var delta = t.alpha_b * (one3 - 2.0 * ab2 * inv_one2)
        + t.alpha_f * (2.0 * one2 + 4.0 * af2 * ab2) * inv_one3;
    let lead = one3 + d_b * af2;
    let s1 = sqrt(2.0 * bf2 + bb2);
    let s3 = sqrt(2.0 * bf2 + 3.0 * bb2);
    let den = ab + ab3 * (2.0 * sqrt(bf2) + 3.0 * sqrt(bb2));
    let num = ab * s1 + ab3 * s3;
    let ok = den > vec3<f32>(1e-30);
    var sigma = lead * select(s1, num / max(den, vec3<f32>(1e-30)), ok);
    if summed {
        let x = af2;
        let inv = one3 / (one3 - x);
        let w3 = ab * ab * inv * inv;
        let m1 = 2.0 * inv;
        let m3 = 2.0 * (one3 + 2.0 * x) * inv;
        let var_m1 = 4.0 * x * inv * inv;
        let var_m3 = 12.0 * x * inv * inv;
        let mean1 = m1 * t.alpha_f + t.alpha_b;
        let mean3 = m3 * t.alpha_f + 3.0 * t.alpha_b;
        let var1 = m1 * bf2 + bb2 + var_m1 * t.alpha_f * t.alpha_f;
        let var3 = m3 * bf2 + 3.0 * bb2 + var_m3 * t.alpha_f * t.alpha_f;
        let w = one3 + w3;
        let mean = (mean1 + w3 * mean3) / w;
        let second = ((var1 + mean1 * mean1) + w3 * (var3 + mean3 * mean3)) / w;
        delta = mean;
        sigma = sqrt(max(second - mean * mean, vec3<f32>(0.0)));
    }
    var bf: TressBackForward;
    bf.var_b = sigma * sigma;
    bf.direct_inv_var = one3 / max(tress_widen3(bf.var_b, m.back_width * TRESS_DEG), vec3<f32>(TRESS_MIN_VAR));
    bf.a_f = max(t.a_f, vec3<f32>(0.0));
    bf.beta_f2 = max(t.beta_f2, vec3<f32>(0.0));
    bf.back_center = delta + vec3<f32>(m.back_shift * TRESS_DEG);
    bf.back_weight = m.back_color * m.back_intensity * big_a;
    bf.forward_weight = m.forward_color * m.forward_intensity * t.scale;
    bf.direct_norm = sqrt(bf.direct_inv_var * (0.5 / TRESS_PI));
    return bf;
}

// The global terms behind exactly n hairs (the eval contract's hairs_in_front): T_f = d_f ā_f^n,
// σ_f² = n β̄_f², δ = 0 for n ≥ 1, blending linearly from "no hair" below 1.
struct TressGlobals {
    delta: f32,
    through: vec3<f32>,
    sigma_f2: vec3<f32>,
    has_direct: bool,
    has_scatter: bool,
}

fn tress_globals(n0: f32, d_f: f32, bf: TressBackForward) -> TressGlobals {
    var t_f = vec3<f32>(1.0);
    var sigma_f2 = vec3<f32>(0.0);
    var delta = 1.0;
    if n0 > 0.0 {
        let n = min(n0, 1e6);
        sigma_f2 = bf.beta_f2 * n;
        if n < 1.0 {
            t_f = vec3<f32>(1.0 - n) + bf.a_f * (d_f * n);
            delta = 1.0 - n;
        } else {
            let positive = bf.a_f > vec3<f32>(1e-30);
            let arg = log(select(vec3<f32>(1.0), bf.a_f, positive)) * n;
            let keep = positive & (arg > vec3<f32>(TRESS_LN_MIN_THROUGH));
            t_f = select(vec3<f32>(0.0), exp(arg), keep) * d_f;
            delta = 0.0;
        }
    }
    var g: TressGlobals;
    g.delta = clamp(delta, 0.0, 1.0);
    g.through = max(t_f - vec3<f32>(g.delta), vec3<f32>(0.0));
    g.sigma_f2 = max(sigma_f2, vec3<f32>(0.0));
    g.has_direct = g.delta > 0.0;
    g.has_scatter = max(g.through.x, max(g.through.y, g.through.z)) > 0.0;
    return g;
}

fn tress_erf3(x: vec3<f32>) -> vec3<f32> {
    let ax = abs(x);
    let t = vec3<f32>(1.0) / (vec3<f32>(1.0) + 0.3275911 * ax);
    let poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027
        + t * 1.061405429))));
    let y = vec3<f32>(1.0) - poly * tress_gauss3(-(ax * ax));
    return select(y, -y, x < vec3<f32>(0.0));
}

fn tress_reachable_mass(theta_o: f32, center: vec3<f32>, inv_var: vec3<f32>) -> vec3<f32> {
    let lo = vec3<f32>(0.5 * (theta_o - TRESS_FRAC_PI_2));
    let hi = vec3<f32>(0.5 * (theta_o + TRESS_FRAC_PI_2));
    let s = sqrt(0.5 * inv_var);
    return max(0.5 * (tress_erf3((hi - center) * s) - tress_erf3((lo - center) * s)),
        vec3<f32>(TRESS_MASS_FLOOR));
}

// One lobe of the forward-scattering sum: weight w_X N_X^G, shift (radians), variance (rad²).
struct TressScatterLobe {
    weight: vec3<f32>,
    shift: f32,
    var_: f32,
}

fn tress_scatter_lobe(a: TressPair, l: TressScatterLobe, sf2: vec3<f32>, unit_area: bool) -> vec3<f32> {
    let d = a.theta_h - l.shift;
    let h = vec3<f32>(-0.5 * d * d);
    let widened = max(vec3<f32>(l.var_) + sf2, vec3<f32>(TRESS_MIN_VAR));
    var height = vec3<f32>(1.0);
    if unit_area {
        // × ½: the physical model counts a lobe's energy once over the incident directions.
        height = 0.5 * sqrt(vec3<f32>(max(l.var_, TRESS_MIN_VAR)) / widened)
            / tress_reachable_mass(a.theta_o, vec3<f32>(l.shift), vec3<f32>(1.0) / widened);
    }
    return l.weight * height * tress_gauss3(h / widened);
}

// The back part of P (direct and through the hairs in front); `unit_area` for the physical
// model's lobes (mass over the reachable θ_h, halved: see docs/GROUNDTRUTH.md).
fn tress_back_part(a: TressPair, bf: TressBackForward, g: TressGlobals, m: TressMultiple,
    unit_area: bool) -> vec3<f32> {
    let k = a.projection;
    let x = vec3<f32>(a.theta_h) - bf.back_center;
    let half_x2 = -0.5 * x * x;
    var back = vec3<f32>(0.0);
    if g.has_direct {
        var gb = tress_gauss3(half_x2 * bf.direct_inv_var) * bf.direct_norm;
        if unit_area {
            gb = gb / tress_reachable_mass(a.theta_o, bf.back_center, bf.direct_inv_var);
        }
        back = back + bf.back_weight * gb * (2.0 / TRESS_PI * g.delta * m.d_b * k);
    }
    if g.has_scatter {
        let inv_v = vec3<f32>(1.0) / max(tress_widen3(bf.var_b + g.sigma_f2, m.back_width * TRESS_DEG),
            vec3<f32>(TRESS_MIN_VAR));
        var gb = tress_gauss3(half_x2 * inv_v) * sqrt(inv_v * (0.5 / TRESS_PI));
        if unit_area {
            gb = gb / tress_reachable_mass(a.theta_o, bf.back_center, inv_v);
        }
        back = back + bf.back_weight * gb * g.through * (2.0 * m.d_f * m.d_b * k);
    }
    if unit_area {
        // The physical model counts the lobe's energy once over the incident directions.
        back = back * 0.5;
    }
    return back;
}

// ---- Precise inverse trigonometry -------------------------------------------------------------
// The CPU's own polynomials (Cephes' asinf and atanf, within about 2e-7 rad): shader
// compilers may lower asin and atan2 to approximations good to only 1e-4 rad, which a narrow
// lobe turns into percent errors.

fn tress_asin(x: f32) -> f32 {
    let a = min(abs(x), 1.0);
    let far = a > 0.5;
    let zf = 0.5 - 0.5 * a;
    let z = select(a * a, zf, far);
    let w = select(a, sqrt(zf), far);
    var p = 4.21632e-2;
    p = p * z + 2.4181312e-2;
    p = p * z + 4.5470026e-2;
    p = p * z + 7.4953003e-2;
    p = p * z + 1.6666752e-1;
    var r = p * z * w + w;
    if far {
        r = TRESS_FRAC_PI_2 - 2.0 * r;
    }
    return select(r, -r, x < 0.0);
}

fn tress_atan2(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    let num = min(ax, ay);
    let den = max(ax, ay);
    let zero = x == 0.0 && y == 0.0;
    let big = num > 0.41421357 * den;
    let top = select(num, num - den, big);
    let bottom = select(den, num + den, big);
    let t = top / select(bottom, 1.0, zero);
    let t2 = t * t;
    let q = (((8.0537445e-2 * t2 - 1.3877685e-1) * t2 + 1.997771e-1) * t2 - 3.333295e-1) * t2 * t + t;
    let swap = ay > ax;
    let neg_x = x < 0.0 || (x == 0.0 && (bitcast<u32>(x) & 0x80000000u) != 0u);
    var base = select(select(0.0, TRESS_FRAC_PI_2, swap), TRESS_PI * 0.25, big);
    if neg_x {
        base = TRESS_PI - base;
    }
    let flip = swap != neg_x;
    let r = base + select(q, -q, flip);
    return select(r, -r, (bitcast<u32>(y) & 0x80000000u) != 0u);
}

// sin x for x in [0, π/2] by its Taylor series to x¹¹ (within 2e-7 relative: precise where
// sin x vanishes).
fn tress_sin_quadrant(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let p35 = 8.333333e-3 * x2 - 1.6666667e-1;
    let p79 = 2.7557319e-6 * x2 - 1.984127e-4;
    let p = x4 * x4 * -2.5052108e-8 + (x4 * p79 + p35);
    return p * (x2 * x) + x;
}
