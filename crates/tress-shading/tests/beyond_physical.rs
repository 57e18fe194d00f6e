//! Beyond-physical controls (negative colors and intensities are accepted, as pinned by the
//! CLI's `beyond_physical_values_are_accepted`) stay finite with dual scattering behind any
//! number of hairs. scripts/fuzz found AFC parameter files whose forward scattering was inf
//! (NaN after the products) behind 10^5 hairs: a channel with a negative backward part had
//! ā_f > 1, and ā_f^n overflowed.

use glam::Vec3;
use tress_shading::afc::AfcParams;
use tress_shading::dual::{AfcMaterial, MultipleParams, TableCache};
use tress_shading::energy::Normalization;
use tress_shading::hash::unit_random;
use tress_shading::material::{Material, Shader};

/// The fuzzer's three cases (crates/tress-fuzz/regressions/params/).
const FUZZ_CASES: [&str; 3] = [
    include_str!("../../tress-fuzz/regressions/params/negative-colors-dual-1.json"),
    include_str!("../../tress-fuzz/regressions/params/negative-colors-dual-2.json"),
    include_str!("../../tress-fuzz/regressions/params/negative-colors-dual-3.json"),
];

fn unit(v: Vec3) -> Vec3 {
    v.normalize()
}

/// Direction pairs: a grazing, a backward, a forward and two general ones.
fn pairs() -> [(Vec3, Vec3); 5] {
    [
        (
            unit(Vec3::new(0.1, 0.99, 0.1)),
            unit(Vec3::new(-0.2, 0.97, 0.1)),
        ),
        (Vec3::Y, -Vec3::Y),
        (
            unit(Vec3::new(0.6, 0.0, 0.8)),
            unit(Vec3::new(-0.6, 0.0, -0.8)),
        ),
        (
            unit(Vec3::new(-0.3, -0.4, 0.866)),
            unit(Vec3::new(0.2, 0.97, 0.1)),
        ),
        (
            unit(Vec3::new(0.9, 0.3, 0.1)),
            unit(Vec3::new(0.85, -0.2, 0.4)),
        ),
    ]
}

const COUNTS: [f32; 8] = [0.0, 0.4, 1.0, 3.0, 20.0, 1e3, 1e5, 1e6];

/// Every part of every evaluation path is finite, at every count of hairs in front.
fn assert_finite(m: &AfcMaterial, what: &str) {
    let cache = TableCache::new();
    let material = Material::Afc(*m);
    for shader in [
        Shader::new(&material, &cache),
        Shader::for_many_points(&material, &cache),
    ] {
        for (i, (wo, wi)) in pairs().into_iter().enumerate() {
            let theta_i = wi.x.asin();
            for n in COUNTS {
                let exact = shader.eval_hair_count(wo, wi, i as u32, 0.0, n);
                let expected = shader.eval_expected_count(wo, wi, i as u32, 0.0, n);
                let fs = shader.forward_from_hair_count(theta_i, n);
                let split = shader.eval(wo, wi, i as u32, 0.0, &fs);
                for s in [exact, expected, split] {
                    let parts = [s.r, s.tt, s.trt, s.glint, s.back, s.forward];
                    assert!(
                        parts.iter().all(|p| p.is_finite()),
                        "{what}: pair {i}, n = {n}: {s:?}"
                    );
                }
                assert!(
                    fs.t_f.is_finite() && fs.sigma_f2.is_finite(),
                    "{what}: {fs:?}"
                );
                // Hairs in front never pass on more light than reaches them: T_f ≤ d_f (n ≥ 1).
                let d_f = m.multiple.unwrap().d_f;
                if n >= 1.0 {
                    assert!(
                        fs.t_f.max_element() <= d_f.max(0.0) + 1e-6,
                        "{what}: {fs:?}"
                    );
                }
            }
            let acc = shader.forward_accumulate(&[theta_i; 40]);
            assert!(
                acc.t_f.is_finite() && acc.sigma_f2.is_finite(),
                "{what}: {acc:?}"
            );
        }
    }
}

#[test]
fn the_fuzzers_negative_color_cases_are_finite() {
    for (i, text) in FUZZ_CASES.iter().enumerate() {
        let m: AfcMaterial = serde_json::from_str(text).expect("a fuzz case parses");
        m.validate().expect("negative values are accepted");
        assert_finite(&m, &format!("negative-colors-dual-{}", i + 1));
    }
}

#[test]
fn random_negative_colors_and_intensities_are_finite_behind_many_hairs() {
    let mut k = 0u32;
    let mut r = |lo: f32, hi: f32| {
        k += 1;
        lo + (hi - lo) * unit_random(k, 99, 0xbe70)
    };
    for set in 0..300u32 {
        let mut p = AfcParams::default();
        for lobe in [&mut p.r, &mut p.trt] {
            lobe.color = Vec3::new(r(-100.0, 100.0), r(-1.0, 5.0), r(-1e3, 10.0));
            lobe.intensity = r(-50.0, 100.0);
            lobe.shift = r(-30.0, 30.0);
            lobe.width = r(0.0, 40.0);
        }
        p.tt.color = Vec3::new(r(-1.0, 5.0), r(-65536.0, 1.0), r(-1.0, 90.0));
        p.tt.intensity = r(-5.0, 10.0);
        p.tt.azimuthal_width = r(0.0, 120.0);
        p.glints.color = Some(Vec3::new(r(-10.0, 400.0), r(-1.0, 1.0), r(0.0, 30.0)));
        p.glints.intensity = r(-400.0, 50.0);
        p.seed = set;
        let m = AfcMaterial {
            single: p,
            multiple: Some(MultipleParams {
                forward_color: Vec3::new(r(-90.0, 2.0), r(-1.0, 2.0), r(0.0, 1.0)),
                forward_intensity: r(-2.0, 5.0),
                back_color: Vec3::new(r(-1.0, 9.0), r(-5.0, 2.0), r(0.0, 1.0)),
                back_intensity: r(-10.0, 10.0),
                back_shift_deg: r(-10.0, 10.0),
                back_width_deg: r(-10.0, 10.0),
                d_f: r(0.0, 2.0),
                d_b: r(0.0, 2.0),
                normalization: if set % 2 == 0 {
                    Normalization::Bound
                } else {
                    Normalization::Unit
                },
                linked: set % 3 != 0,
                lobes: p,
            }),
        };
        m.validate()
            .expect("finite values within range are accepted");
        assert_finite(&m, &format!("set {set}"));
    }
}
