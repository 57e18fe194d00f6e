// ---- AFC single scattering (tress_shading::afc) -----------------------------------------------

struct TressPrepared {
    w_r: vec3<f32>,
    w_tt: vec3<f32>,
    w_trt: vec3<f32>,
    w_glint: vec3<f32>,
    // Shifts (radians) of R, TT, TRT.
    shift: vec3<f32>,
    // −1/(2β²) of R, TT, TRT.
    nv: vec3<f32>,
    tt_az_nv: f32,
    glint_az_nv: f32,
    glint_min: f32,
    glint_span: f32,
    seed: u32,
}

fn tress_nv(width_deg: f32) -> f32 {
    let w = max(width_deg, TRESS_MIN_WIDTH_DEG) * TRESS_DEG;
    return -0.5 / (w * w);
}

fn tress_prepare(p: TressLobes) -> TressPrepared {
    let lo = min(p.glint_angle_min, p.glint_angle_max);
    let hi = max(p.glint_angle_min, p.glint_angle_max);
    let gc = select(p.trt_color, p.glint_color, p.glint_own_color != 0u);
    var e: TressPrepared;
    e.w_r = p.r_color * p.r_intensity;
    e.w_tt = p.tt_color * p.tt_intensity;
    e.w_trt = p.trt_color * p.trt_intensity;
    e.w_glint = gc * (p.trt_intensity * p.glint_intensity);
    e.shift = vec3<f32>(p.r_shift, p.tt_shift, p.trt_shift) * TRESS_DEG;
    e.nv = vec3<f32>(tress_nv(p.r_width), tress_nv(p.tt_width), tress_nv(p.trt_width));
    e.tt_az_nv = tress_nv(p.tt_azimuthal_width);
    e.glint_az_nv = tress_nv(p.glint_azimuthal_width);
    e.glint_min = lo * TRESS_DEG;
    e.glint_span = (hi - lo) * TRESS_DEG;
    e.seed = p.seed;
    return e;
}

// The per-strand glint half angle G (radians).
fn tress_glint_angle(e: TressPrepared, strand: u32) -> f32 {
    let key = vec2<u32>(TRESS_GLINT_STREAM_KEY.x, TRESS_GLINT_STREAM_KEY.y ^ e.seed);
    return e.glint_min + e.glint_span * tress_keyed_random(key, strand);
}

// The four AFC parts (R, TT, TRT, glint) of P.
struct TressAfcSample {
    r: vec3<f32>,
    tt: vec3<f32>,
    trt: vec3<f32>,
    glint: vec3<f32>,
}

fn tress_afc_parts(e: TressPrepared, a: TressPair, glint_angle: f32) -> TressAfcSample {
    let dr = a.theta_h - e.shift.x;
    let dtt = a.theta_h - e.shift.y;
    let dtrt = a.theta_h - e.shift.z;
    let x_trt = dtrt * dtrt * e.nv.z;
    let d_g = glint_angle - a.abs_phi;
    let m_r = tress_gauss(dr * dr * e.nv.x);
    let m_trt = tress_gauss(x_trt);
    let m_n_tt = tress_gauss(dtt * dtt * e.nv.y + a.phi_to_pi * a.phi_to_pi * e.tt_az_nv);
    let m_n_g = tress_gauss(x_trt + d_g * d_g * e.glint_az_nv);
    let k = a.projection;
    let n_r = a.cos_half_phi;
    var s: TressAfcSample;
    s.r = e.w_r * (m_r * n_r * k);
    s.tt = e.w_tt * (m_n_tt * k);
    s.trt = e.w_trt * (m_trt * n_r * k);
    s.glint = e.w_glint * (m_n_g * k);
    return s;
}

fn tress_afc_single(p: TressLobes, wo: vec3<f32>, wi: vec3<f32>, strand: u32) -> vec3<f32> {
    let e = tress_prepare(p);
    let s = tress_afc_parts(e, tress_pair(wo, wi), tress_glint_angle(e, strand));
    return s.r + s.tt + s.trt + s.glint;
}

// ---- AFC dual scattering (tress_shading::dual::DualAfc) ---------------------------------------

fn tress_table_theta(k: u32) -> f32 {
    let h_end = (TRESS_FRAC_PI_2 - TRESS_MAIN_HALF) / 40.0;
    let h_main = 2.0 * TRESS_MAIN_HALF / 112.0;
    if k <= 40u {
        return -TRESS_FRAC_PI_2 + h_end * f32(k);
    } else if k <= 152u {
        return -TRESS_MAIN_HALF + h_main * f32(k - 40u);
    }
    return TRESS_MAIN_HALF + h_end * f32(k - 152u);
}

// L(θ) = ∫ exp(−((θ+θ')/2 − α)²/(2β²)) cos²θ' / cos²((θ'−θ)/2) dθ' by 16-point Gauss–Legendre
// panels over the lobe's window (tress_shading::energy::longitudinal_integral, in f32), for lobe
// shapes that vary over the hair.
fn tress_longitudinal_integral(shift: f32, width: f32, theta: f32) -> f32 {
    let center = 2.0 * shift - theta;
    let half = 2.0 * width * 7.5;
    let a = max(center - half, -TRESS_FRAC_PI_2);
    let b = min(center + half, TRESS_FRAC_PI_2);
    if b <= a {
        return 0.0;
    }
    let inv_two_var = 0.5 / (width * width);
    let panels = clamp(u32(ceil((b - a) / (2.0 * width))), 2u, 12u);
    let h = (b - a) / f32(panels);
    var sum = 0.0;
    for (var k = 0u; k < panels; k = k + 1u) {
        let mid = a + h * (f32(k) + 0.5);
        for (var j = 0u; j < 16u; j = j + 1u) {
            let node = tress_gl16(j);
            let tp = mid + 0.5 * h * node.x;
            let d = 0.5 * (theta + tp) - shift;
            let c = cos(tp);
            let cd = cos(0.5 * (tp - theta));
            var ratio = 4.0;
            if cd * cd > 1e-30 {
                ratio = c * c / (cd * cd);
            }
            sum = sum + node.y * exp(-d * d * inv_two_var) * ratio;
        }
    }
    return 0.5 * h * sum;
}

fn tress_longitudinal_row(p: TressLobes, k: u32) -> vec3<f32> {
    let th = tress_table_theta(k);
    return vec3<f32>(
        tress_longitudinal_integral(p.r_shift * TRESS_DEG, tress_width_rad(p.r_width), th),
        tress_longitudinal_integral(p.tt_shift * TRESS_DEG, tress_width_rad(p.tt_width), th),
        tress_longitudinal_integral(p.trt_shift * TRESS_DEG, tress_width_rad(p.trt_width), th));
}

fn tress_afc_dual(mat: TressAfcMaterial, wo: vec3<f32>, wi: vec3<f32>, strand: u32,
    hairs_in_front: f32) -> vec3<f32> {
    let a = tress_pair(wo, wi);
    var lobes = mat.single;
    if !TRESS_LINKED {
        lobes = mat.multiple_lobes;
    }
    let m = mat.multiple;
    let e = tress_prepare(lobes);
    let az = tress_azimuthal(lobes);
    let shift = vec3<f32>(lobes.r_shift, lobes.tt_shift, lobes.trt_shift) * TRESS_DEG;
    let wr = vec3<f32>(tress_width_rad(lobes.r_width), tress_width_rad(lobes.tt_width),
        tress_width_rad(lobes.trt_width));
    let var_ = wr * wr;
    let b0 = e.w_r * az.r.x;
    let b1 = e.w_tt * az.tt.x;
    let b2 = e.w_trt * az.r.x + e.w_glint * az.glint.x;
    let f0 = e.w_r * az.r.y;
    let f1 = e.w_tt * az.tt.y;
    let f2 = e.w_trt * az.r.y + e.w_glint * az.glint.y;
    let l = tress_afc_longitudinal_at(lobes, a.theta_i);
    let eb = b0 * l.x + b1 * l.y + b2 * l.z;
    let ef = f0 * l.x + f1 * l.y + f2 * l.z;
    let sb = b0 * shift.x * l.x + b1 * shift.y * l.y + b2 * shift.z * l.z;
    let sf = f0 * shift.x * l.x + f1 * shift.y * l.y + f2 * shift.z * l.z;
    let vb = b0 * var_.x * l.x + b1 * var_.y * l.y + b2 * var_.z * l.z;
    let vf = f0 * var_.x * l.x + f1 * var_.y * l.y + f2 * var_.z * l.z;
    let t = tress_from_moments(eb, ef, sb, sf, vb, vf, TRESS_NORMALIZATION_UNIT);
    let bf = tress_back_forward(t, m.d_b, false, m);
    let g = tress_globals(hairs_in_front, m.d_f, bf);
    var total = vec3<f32>(0.0);
    if g.has_direct {
        let es = tress_prepare(mat.single);
        let s = tress_afc_parts(es, a, tress_glint_angle(es, strand));
        let d = vec3<f32>(g.delta);
        total = s.r * d + s.tt * d + s.trt * d + s.glint * d;
    }
    var back = vec3<f32>(0.0);
    var forward = vec3<f32>(0.0);
    if g.has_direct || g.has_scatter {
        back = tress_back_part(a, bf, g, m, false);
        if g.has_scatter {
            let ng = vec3<f32>(az.r.y, az.tt.y, az.glint.y) / TRESS_PI;
            var sum = tress_scatter_lobe(a, TressScatterLobe(e.w_r * ng.x, shift.x, var_.x), g.sigma_f2, false);
            sum = sum + tress_scatter_lobe(a, TressScatterLobe(e.w_tt * ng.y, shift.y, var_.y), g.sigma_f2, false);
            sum = sum + tress_scatter_lobe(a, TressScatterLobe(e.w_trt * ng.x + e.w_glint * ng.z, shift.z, var_.z),
                g.sigma_f2, false);
            forward = sum * bf.forward_weight * g.through * (m.d_f * a.projection);
        }
    }
    return total + back + forward;
}
