//! The dual-scattering terms plot: ā_f, ā_b, A_b (left) and Δ_b, σ_b (right, degrees) over the
//! incident inclination θ, one curve per color channel, from the shading crate's dual tables.

use crate::layout::{
    nice_step, ticks, Axes, Curve, Frame, Layout, LegendEntry, LineStyle, Panel, Series,
};
use crate::style::{lobe_key_color, TEXT_DIM};
use crate::Material;
use crate::{PlotError, PlotOptions};
use tress_shading::dual::{AfcMaterial, DualTerms, TableCache};
use tress_shading::material::Shader;
use tress_shading::Rgb;

/// Inclinations sampled (degrees, every 1° over [−89°, 89°]: the poles are degenerate).
fn thetas() -> Vec<f32> {
    (-89..=89).map(|d| d as f32).collect()
}

/// The dual terms of a material over [`thetas`], from [`Shader::dual_terms`] (the default
/// multiple-scattering controls when the material has none).
fn terms_of(
    m: &Material,
    which: &'static str,
) -> Result<(Vec<DualTerms>, &'static str), PlotError> {
    let wrap = |error| PlotError::Material { which, error };
    m.validate().map_err(wrap)?;
    let (with_dual, name) = match *m {
        Material::Afc(a) => (
            Material::Afc(AfcMaterial {
                multiple: Some(a.multiple.unwrap_or_default()),
                ..a
            }),
            "AFC",
        ),
        Material::Physical { params, multiple } => (
            Material::Physical {
                params,
                multiple: Some(multiple.unwrap_or_default()),
            },
            "physical",
        ),
    };
    let shader = Shader::new(&with_dual, &TableCache::new());
    let terms = thetas()
        .iter()
        .map(|t| shader.dual_terms(t.to_radians()))
        .collect::<Option<Vec<_>>>()
        .expect("a material with multiple scattering has dual terms");
    Ok((terms, name))
}

const CHANNELS: [Series; 3] = [Series::Red, Series::Green, Series::Blue];

/// Lays out the dual plot: per material a row of two panels.
pub(crate) fn layout(
    material: &Material,
    compare: Option<&Material>,
    opts: &PlotOptions,
    f: &Frame,
) -> Result<Layout, PlotError> {
    let mut rows = vec![terms_of(material, "material")?];
    if let Some(c) = compare {
        rows.push(terms_of(c, "compare")?);
    }
    let th = thetas();
    // Shared y ranges across rows so the materials compare on the same axes.
    let finite_max = |get: &dyn Fn(&DualTerms) -> [f32; 3]| {
        rows.iter()
            .flat_map(|(ts, _)| ts.iter().flat_map(get))
            .filter(|v| v.is_finite())
            .fold(0.0f32, f32::max)
    };
    let a_max = finite_max(&|t| {
        let v = [
            t.a_f.max_element(),
            t.a_b.max_element(),
            t.big_a_b.max_element(),
        ];
        [v[0], v[1], v[2]]
    })
    .max(1e-3);
    let ang_max = finite_max(&|t| {
        [
            t.delta_b.abs().max_element().to_degrees(),
            t.sigma_b.max_element().to_degrees(),
            0.0,
        ]
    })
    .max(1.0);
    let ang_min = rows
        .iter()
        .flat_map(|(ts, _)| ts.iter().map(|t| t.delta_b.min_element().to_degrees()))
        .filter(|v| v.is_finite())
        .fold(0.0f32, f32::min);
    let a_step = nice_step(a_max, 5.0);
    let a_top = (a_max / a_step - 1e-4).ceil() * a_step;
    let g_step = nice_step(ang_max - ang_min, 5.0);
    let g_top = (ang_max / g_step - 1e-4).ceil() * g_step;
    let g_bot = (ang_min / g_step + 1e-4).floor() * g_step;

    let n_rows = rows.len() as f32;
    let a = f.area;
    let row_h = (a[3] - a[1]) / n_rows;
    let col_w = 0.5 * (a[2] - a[0]);
    // A panel narrower than its full caption (the editor's plot panel) gets the short one:
    // a long caption ran over its neighbour and into the legend.
    let narrow = col_w < 320.0;
    let mut panels = Vec::new();
    let (mut any_equal, mut any_colored) = (false, false);
    for (k, (ts, name)) in rows.iter().enumerate() {
        let y0 = a[1] + k as f32 * row_h;
        let left = f.cartesian_rect([a[0], y0, a[0] + col_w, y0 + row_h]);
        let right = f.cartesian_rect([a[0] + col_w, y0, a[2], y0 + row_h]);
        let is_cmp = k > 0;
        let mut lc = Vec::new();
        let mut rc = Vec::new();
        type Get = fn(&DualTerms) -> Rgb;
        let terms: [(Get, LineStyle, &str, bool); 5] = [
            (|d| d.a_f, LineStyle::Solid, "āf", false),
            (|d| d.a_b, LineStyle::Dashed, "āb", false),
            (|d| d.big_a_b, LineStyle::Dotted, "Ab", false),
            (|d| d.delta_b, LineStyle::Solid, "Δb", true),
            (|d| d.sigma_b, LineStyle::Dashed, "σb", true),
        ];
        for (get, style, label, degrees) in terms {
            let k = if degrees {
                180.0 / std::f32::consts::PI
            } else {
                1.0
            };
            // A neutral material has identical channels: one curve says so plainly.
            let equal = ts.iter().all(|d| {
                let v = get(d);
                (v.max_element() - v.min_element()).abs() <= 1e-5 * v.abs().max_element().max(1e-6)
            });
            let chans: Vec<(Series, usize)> = if equal {
                any_equal = true;
                vec![(Series::AllChannels, 0)]
            } else {
                any_colored = true;
                CHANNELS.iter().copied().zip(0..3).collect()
            };
            for (ch, c) in chans {
                let curve = Curve {
                    series: ch,
                    compare: is_cmp,
                    label: format!("{label} {}", ch.label()),
                    color: lobe_key_color(ch),
                    style,
                    points: th
                        .iter()
                        .zip(ts)
                        .map(|(&t, d)| [t, get(d)[c] * k])
                        .collect(),
                };
                if degrees {
                    rc.push(curve);
                } else {
                    lc.push(curve);
                }
            }
        }
        panels.push(Panel {
            axes: Axes::Cartesian {
                rect_px: left,
                x_range: [-90.0, 90.0],
                y_range: [0.0, a_top],
            },
            caption: if narrow {
                format!("{name}: āf, āb, Ab")
            } else {
                format!("{name}: attenuation āf, āb, Ab")
            },
            x_label: "θ (degrees)".into(),
            y_label: String::new(),
            x_ticks: ticks(-90.0, 90.0, 45.0),
            y_ticks: ticks(0.0, a_top, a_step),
            curves: lc,
            marks: Vec::new(),
            grid: None,
        });
        panels.push(Panel {
            axes: Axes::Cartesian {
                rect_px: right,
                x_range: [-90.0, 90.0],
                y_range: [g_bot, g_top],
            },
            caption: if narrow {
                format!("{name}: Δb, σb (°)")
            } else {
                format!("{name}: back-scatter shift Δb, width σb (°)")
            },
            x_label: "θ (degrees)".into(),
            y_label: String::new(),
            x_ticks: ticks(-90.0, 90.0, 45.0),
            y_ticks: ticks(g_bot, g_top, g_step),
            curves: rc,
            marks: Vec::new(),
            grid: None,
        });
    }
    let mut legend: Vec<LegendEntry> = [
        ("āf forward", LineStyle::Solid),
        ("āb backward", LineStyle::Dashed),
        ("Ab back-scatter", LineStyle::Dotted),
        ("Δb shift", LineStyle::Solid),
        ("σb width", LineStyle::Dashed),
    ]
    .into_iter()
    .map(|(label, style)| LegendEntry {
        label: label.into(),
        color: TEXT_DIM,
        style,
        in_swatch: false,
    })
    .collect();
    let mut chans: Vec<Series> = Vec::new();
    if any_colored {
        chans.extend(CHANNELS);
    }
    if any_equal {
        chans.push(Series::AllChannels);
    }
    legend.extend(chans.into_iter().map(|ch| LegendEntry {
        label: match ch {
            Series::AllChannels => "all channels (equal)".to_string(),
            c => format!("{} channel", c.label()),
        },
        color: lobe_key_color(ch),
        style: LineStyle::Solid,
        in_swatch: false,
    }));
    let multiple_given = match material {
        Material::Afc(a) => a.multiple.is_some(),
        Material::Physical { multiple, .. } => multiple.is_some(),
    };
    Ok(Layout {
        width: opts.width,
        height: opts.height,
        swatch: !f.m.docs,
        title: if multiple_given {
            "Dual scattering terms over the inclination θ".into()
        } else {
            "Dual scattering terms over θ (default multiple-scattering controls)".into()
        },
        panels,
        legend,
        colorbar: None,
    })
}
