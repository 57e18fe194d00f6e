// ---- The physical model (tress_shading::physical, pbrt-v3's HairBSDF) -------------------------

fn tress_fresnel(cos_theta: f32, eta: f32, inv_eta2: f32) -> f32 {
    let c = clamp(cos_theta, -1.0, 1.0);
    if c <= 0.0 {
        return 1.0;
    }
    let sin_t2 = max(1.0 - c * c, 0.0) * inv_eta2;
    if sin_t2 >= 1.0 {
        return 1.0;
    }
    let cos_t = sqrt(1.0 - sin_t2);
    let r_parl = (eta * c - cos_t) / (eta * c + cos_t);
    let r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return 0.5 * (r_parl * r_parl + r_perp * r_perp);
}

// pbrt's I0: the power series Σ_{i<10} x^(2i) / (4^i (i!)²).
fn tress_i0_series(x: f32) -> f32 {
    let y = x * x;
    var s = 2.896904e-17;
    s = s * y + 9.38597e-15;
    s = s * y + 2.402808e-12;
    s = s * y + 4.709503e-10;
    s = s * y + 6.781684e-8;
    s = s * y + 6.781684e-6;
    s = s * y + 4.340278e-4;
    s = s * y + 1.5625e-2;
    s = s * y + 0.25;
    s = s * y + 1.0;
    return s;
}

fn tress_pow20(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let x5 = x4 * x;
    let x10 = x5 * x5;
    return x10 * x10;
}

// The four physical lobes (R, TT, TRT, residual p ≥ 3) of P at offset h across the fiber.
struct TressPhysicalLobes {
    r: vec3<f32>,
    tt: vec3<f32>,
    trt: vec3<f32>,
    residual: vec3<f32>,
}

fn tress_physical_lobes(p: TressPhysicalMaterial, h0: f32, wo: vec3<f32>, wi: vec3<f32>) -> TressPhysicalLobes {
    let h = clamp(h0, -1.0, 1.0);
    let bm = clamp(p.beta_m, 0.01, 1.0);
    let bn = clamp(p.beta_n, 0.01, 1.0);
    let eta = max(p.eta, 1.0001);
    let root_v0 = 0.726 * bm + 0.812 * bm * bm + 3.7 * tress_pow20(bm);
    let v0 = root_v0 * root_v0;
    let v = vec4<f32>(v0, 0.25 * v0, 4.0 * v0, 4.0 * v0);
    let bn2 = bn * bn;
    let s = 0.626657069 * (0.265 * bn + 1.194 * bn2 + 5.372 * (tress_pow20(bn) * bn2));
    let cdf_lo = 1.0 / (1.0 + exp(TRESS_PI / s));
    let cdf_mass = 1.0 / (1.0 + exp(-TRESS_PI / s)) - cdf_lo;
    let np_norm = 1.0 / (s * cdf_mass);
    let sin0 = sin(p.alpha * TRESS_DEG);
    let cos0 = sqrt(max(1.0 - sin0 * sin0, 0.0));
    let sin1 = 2.0 * cos0 * sin0;
    let cos1 = cos0 * cos0 - sin0 * sin0;
    let sin2 = 2.0 * cos1 * sin1;
    let cos2 = cos1 * cos1 - sin1 * sin1;
    let tilt_sin = vec4<f32>(-sin1, sin0, sin2, 0.0);
    let tilt_cos = vec4<f32>(cos1, cos0, cos2, 1.0);
    let gamma_o = tress_asin(h);
    let cos_gamma_o = sqrt(max(1.0 - h * h, 0.0));

    let sin_o = wo.x;
    let cos_o = sqrt(max(1.0 - sin_o * sin_o, 0.0));
    let sin_i = wi.x;
    let cos_i = sqrt(max(1.0 - sin_i * sin_i, 0.0));
    let phi = tress_atan2(wo.y * wi.z - wo.z * wi.y, wo.y * wi.y + wo.z * wi.z);
    let sin_t = sin_o / eta;
    let cos_t = sqrt(max(1.0 - sin_t * sin_t, 0.0));
    let sin_gt = h * cos_o / sqrt(max(eta * eta - sin_o * sin_o, 0.0));
    let cos_gt = sqrt(max(1.0 - sin_gt * sin_gt, 0.0));
    let gamma_t = tress_asin(clamp(sin_gt, -1.0, 1.0));
    let path = 2.0 * cos_gt / cos_t;

    var mn = vec4<f32>(0.0);
    for (var l = 0u; l < 4u; l = l + 1u) {
        let vl = v[l];
        let iv = 1.0 / vl;
        let sin_op = sin_o * tilt_cos[l] + cos_o * tilt_sin[l];
        let cos_op = abs(cos_o * tilt_cos[l] - sin_o * tilt_sin[l]);
        let cc = cos_i * cos_op;
        let ss = sin_i * sin_op;
        let a = cc * iv;
        let i0 = tress_i0_series(a);
        if vl <= 0.1 {
            // pbrt's log form (its ln 2 written 0.6931), with its asymptote of log I0 above 12.
            let k = 0.6931 + log(1.0 / (2.0 * vl));
            let lg = log(select(i0, a, a > 12.0));
            let asym = (cc - ss - 1.0) * iv + 0.5 * (-1.8378771 - lg + 0.125 / a);
            let series = lg - (ss + 1.0) * iv;
            mn[l] = exp(select(series, asym, a > 12.0) + k);
        } else {
            mn[l] = exp(-ss * iv) * (i0 * (1.0 / (sinh(iv) * 2.0 * vl)));
        }
    }
    let g = -2.0 * gamma_o;
    let phis = vec3<f32>(g, 2.0 * gamma_t + g + TRESS_PI, 4.0 * gamma_t + g + 2.0 * TRESS_PI);
    for (var l = 0u; l < 3u; l = l + 1u) {
        let d = phi - phis[l];
        let kk = round(d * (1.0 / (2.0 * TRESS_PI)));
        let dw = clamp(d - 2.0 * TRESS_PI * kk, -TRESS_PI, TRESS_PI);
        let en = exp(-abs(dw) / s);
        let q = 1.0 + en;
        mn[l] = mn[l] * (en * np_norm / (q * q));
    }
    mn[3] = mn[3] * (0.5 / TRESS_PI);
    let tr = exp(-p.sigma_a * path);
    let f = tress_fresnel(cos_o * cos_gamma_o, eta, 1.0 / (eta * eta));
    let a1 = (1.0 - f) * (1.0 - f) * tr;
    let tf = tr * f;
    let a2 = a1 * tf;
    let denom = vec3<f32>(1.0) - tf;
    let pos = denom > vec3<f32>(0.0);
    let a3 = select(vec3<f32>(0.0), a2 * tf / select(vec3<f32>(1.0), denom, pos), pos);
    var out: TressPhysicalLobes;
    out.r = vec3<f32>(f) * mn[0];
    out.tt = a1 * mn[1];
    out.trt = a2 * mn[2];
    out.residual = a3 * mn[3];
    return out;
}

fn tress_physical_single(p: TressPhysicalMaterial, h: f32, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let l = tress_physical_lobes(p, h, wo, wi);
    return l.r + l.tt + l.trt + l.residual;
}

// ---- Physical dual scattering (tress_shading::dual::PhysicalDual), tables baked per fiber -----

// One table row: per lobe (R, TT, TRT, residual) the h-averaged backward and forward
// integrals, the θ_h mean (radians) and variance (rad²), and the forward-scattering weight.
struct TressPhysicalRow {
    back: array<vec3<f32>, 4>,
    forward: array<vec3<f32>, 4>,
    shift: vec4<f32>,
    var_: vec4<f32>,
    scatter: array<vec3<f32>, 4>,
}

fn tress_physical_row_at(theta: f32) -> TressPhysicalRow {
    let lk = tress_table_lookup(theta);
    let t = lk.t;
    // Both rows through one call site in a loop: the large table function is inlined once,
    // not twice (a software rasterizer compiles the shader in a fraction of the time).
    var a: TressPhysicalRow;
    var r: TressPhysicalRow;
    for (var j = 0u; j < 2u; j = j + 1u) {
        let b = tress_physical_row(lk.i + j);
        if j == 0u {
            a = b;
            continue;
        }
        for (var l = 0u; l < 4u; l = l + 1u) {
            r.back[l] = a.back[l] + (b.back[l] - a.back[l]) * t;
            r.forward[l] = a.forward[l] + (b.forward[l] - a.forward[l]) * t;
            r.scatter[l] = a.scatter[l] + (b.scatter[l] - a.scatter[l]) * t;
        }
        r.shift = a.shift + (b.shift - a.shift) * t;
        r.var_ = a.var_ + (b.var_ - a.var_) * t;
    }
    return r;
}

fn tress_physical_dual(p: TressPhysicalMaterial, h: f32, wo: vec3<f32>, wi: vec3<f32>,
    hairs_in_front: f32) -> vec3<f32> {
    let a = tress_pair(wo, wi);
    let m = p.multiple;
    let r = tress_physical_row_at(a.theta_i);
    var eb = vec3<f32>(0.0);
    var ef = vec3<f32>(0.0);
    var sb = vec3<f32>(0.0);
    var sf = vec3<f32>(0.0);
    var vb = vec3<f32>(0.0);
    var vf = vec3<f32>(0.0);
    for (var l = 0u; l < 4u; l = l + 1u) {
        eb = eb + r.back[l];
        ef = ef + r.forward[l];
        sb = sb + r.back[l] * r.shift[l];
        sf = sf + r.forward[l] * r.shift[l];
        vb = vb + r.back[l] * r.var_[l];
        vf = vf + r.forward[l] * r.var_[l];
    }
    let t = tress_from_moments(eb, ef, sb, sf, vb, vf, TRESS_NORMALIZATION_UNIT);
    let bf = tress_back_forward(t, m.d_b, true, m);
    let g = tress_globals(hairs_in_front, m.d_f, bf);
    var total = vec3<f32>(0.0);
    if g.has_direct {
        let s = tress_physical_lobes(p, h, wo, wi);
        let d = vec3<f32>(g.delta);
        total = s.r * d + s.tt * d + s.trt * d + s.residual * d;
    }
    var back = vec3<f32>(0.0);
    var forward = vec3<f32>(0.0);
    if g.has_direct || g.has_scatter {
        back = tress_back_part(a, bf, g, m, true);
        if g.has_scatter {
            var sum = vec3<f32>(0.0);
            for (var l = 0u; l < 4u; l = l + 1u) {
                sum = sum + tress_scatter_lobe(a, TressScatterLobe(r.scatter[l], r.shift[l], r.var_[l]),
                    g.sigma_f2, true);
            }
            forward = sum * bf.forward_weight * g.through * (m.d_f * a.projection);
        }
    }
    return total + back + forward;
}
