//! Rasterizes a [`Layout`] with tiny-skia (anti-aliased strokes) and the embedded font.

use crate::layout::{Axes, Curve, Layout, LineStyle, Mark, Panel};
use crate::style::{self, colormap, Metrics};
use crate::text::{self, Align};
use crate::PlotError;
use tiny_skia::{
    Color, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform,
};

fn paint(rgb: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    p.anti_alias = true;
    p
}

fn stroke(width: f32, style: LineStyle) -> Stroke {
    let dash = match style {
        LineStyle::Solid => None,
        LineStyle::Dashed => StrokeDash::new(vec![4.0 * width, 2.5 * width], 0.0),
        LineStyle::Dotted => StrokeDash::new(vec![1.0 * width, 2.0 * width], 0.0),
    };
    Stroke {
        width,
        line_cap: if style == LineStyle::Dotted {
            LineCap::Round
        } else {
            LineCap::Butt
        },
        line_join: LineJoin::Round,
        dash,
        ..Stroke::default()
    }
}

fn polyline(pm: &mut Pixmap, pts: &[[f32; 2]], rgb: [u8; 3], width: f32, style: LineStyle) {
    if pts.len() < 2 {
        return;
    }
    let mut pb = PathBuilder::new();
    pb.move_to(pts[0][0], pts[0][1]);
    for p in &pts[1..] {
        pb.line_to(p[0], p[1]);
    }
    if let Some(path) = pb.finish() {
        pm.stroke_path(
            &path,
            &paint(rgb),
            &stroke(width, style),
            Transform::identity(),
            None,
        );
    }
}

fn line(pm: &mut Pixmap, a: [f32; 2], b: [f32; 2], rgb: [u8; 3], width: f32, style: LineStyle) {
    polyline(pm, &[a, b], rgb, width, style);
}

fn circle(pm: &mut Pixmap, c: [f32; 2], r: f32, rgb: [u8; 3], width: f32) {
    if let Some(path) = PathBuilder::from_circle(c[0], c[1], r) {
        pm.stroke_path(
            &path,
            &paint(rgb),
            &stroke(width, LineStyle::Solid),
            Transform::identity(),
            None,
        );
    }
}

fn fill_rect(pm: &mut Pixmap, r: [f32; 4], rgb: [u8; 3]) {
    if let Some(rect) = Rect::from_ltrb(r[0], r[1], r[2], r[3]) {
        let mut p = paint(rgb);
        // Cells must tile without seams: no anti-aliasing on their edges.
        p.anti_alias = false;
        pm.fill_rect(rect, &p, Transform::identity(), None);
    }
}

/// Draws the layout into a new pixmap.
pub(crate) fn render(l: &Layout) -> Result<Pixmap, PlotError> {
    let mut pm = Pixmap::new(l.width, l.height).ok_or(PlotError::Size {
        width: l.width,
        height: l.height,
    })?;
    let bg = style::BACKGROUND;
    pm.fill(Color::from_rgba8(bg[0], bg[1], bg[2], 255));
    let m = Metrics::new(l.width, l.height);
    for p in &l.panels {
        draw_panel(&mut pm, p, &m);
    }
    if let Some(cb) = &l.colorbar {
        draw_colorbar(&mut pm, cb, &m);
    }
    if m.docs {
        text::draw(
            &mut pm,
            &l.title,
            0.5 * l.width as f32,
            1.5 * m.title_px,
            m.title_px,
            style::TEXT,
            Align::Center,
        );
        draw_legend_docs(&mut pm, l, &m);
    } else {
        draw_legend_swatch(&mut pm, l, &m);
    }
    Ok(pm)
}

fn draw_panel(pm: &mut Pixmap, p: &Panel, m: &Metrics) {
    match p.axes {
        Axes::Polar { .. } => draw_polar_frame(pm, p, m),
        Axes::Cartesian { .. } => draw_cartesian_frame(pm, p, m),
    }
    let thin = (m.curve_px * 0.6).max(1.0);
    for mark in &p.marks {
        match mark {
            Mark::VLine { x, color, style } => {
                if let Axes::Cartesian { y_range, .. } = p.axes {
                    let a = p.axes.to_pixel([*x, y_range[0]]);
                    let b = p.axes.to_pixel([*x, y_range[1]]);
                    line(pm, a, b, *color, thin, *style);
                }
            }
            Mark::HBar {
                x0,
                x1,
                y,
                color,
                style,
                lane,
            } => {
                let dy = f32::from(*lane) * 2.5 * thin;
                let a = p.axes.to_pixel([*x0, *y]);
                let b = p.axes.to_pixel([*x1, *y]);
                let (a, b) = ([a[0], a[1] + dy], [b[0], b[1] + dy]);
                line(pm, a, b, *color, thin, *style);
                let t = 3.0 * thin;
                for e in [a, b] {
                    line(
                        pm,
                        [e[0], e[1] - t],
                        [e[0], e[1] + t],
                        *color,
                        thin,
                        LineStyle::Solid,
                    );
                }
            }
            Mark::Ray { phi_deg, color } => {
                if let Axes::Polar { r_max, .. } = p.axes {
                    let a = p.axes.to_pixel([*phi_deg, 0.0]);
                    let b = p.axes.to_pixel([*phi_deg, r_max]);
                    line(pm, a, b, *color, thin, LineStyle::Dotted);
                }
            }
        }
    }
    // The sum goes underneath, so the lobes it contains stay visible on top of it.
    let is_sum = |c: &&Curve| c.series == crate::Series::Sum;
    for c in p.curves.iter().filter(is_sum) {
        draw_curve(pm, &p.axes, c, m);
    }
    for c in p.curves.iter().filter(|c| !is_sum(c)) {
        draw_curve(pm, &p.axes, c, m);
    }
    if m.docs && !p.caption.is_empty() {
        if let Axes::Cartesian { rect_px, .. } = p.axes {
            text::draw(
                pm,
                &p.caption,
                0.5 * (rect_px[0] + rect_px[2]),
                rect_px[1] - 0.5 * m.label_px,
                m.label_px,
                style::TEXT,
                Align::Center,
            );
        }
    }
}

fn draw_curve(pm: &mut Pixmap, axes: &Axes, c: &Curve, m: &Metrics) {
    let pts: Vec<[f32; 2]> = c
        .points
        .iter()
        .filter(|p| p[1].is_finite())
        .map(|&p| axes.to_pixel(p))
        .collect();
    let w = if c.compare {
        m.curve_px * 0.8
    } else {
        m.curve_px
    };
    polyline(pm, &pts, c.color, w, c.style);
}

fn fmt_tick(v: f32) -> String {
    let a = v.abs();
    let s = if a == 0.0 {
        "0".to_string()
    } else if a >= 100.0 || (v.fract() == 0.0 && a >= 1.0) {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else if a >= 0.01 {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.1e}")
    };
    s.replace('-', "−")
}

fn draw_polar_frame(pm: &mut Pixmap, p: &Panel, m: &Metrics) {
    let Axes::Polar {
        center_px,
        radius_px,
        r_max,
    } = p.axes
    else {
        return;
    };
    let grid_w = (0.8 * m.s).max(0.8);
    for &r in &p.y_ticks {
        circle(pm, center_px, r / r_max * radius_px, style::GRID, grid_w);
    }
    circle(pm, center_px, radius_px, style::AXIS, grid_w.max(1.0));
    for &phi in &p.x_ticks {
        let b = p.axes.to_pixel([phi, r_max]);
        line(pm, center_px, b, style::GRID, grid_w, LineStyle::Solid);
    }
    if !m.docs {
        return;
    }
    for &phi in &p.x_ticks {
        let q = p
            .axes
            .to_pixel([phi, r_max * (1.0 + 1.6 * m.tick_px / radius_px)]);
        let label = format!("{}°", fmt_tick(phi));
        text::draw(
            pm,
            &label,
            q[0],
            q[1] + 0.5 * text::cap_height(m.tick_px),
            m.tick_px,
            style::TEXT_DIM,
            Align::Center,
        );
    }
    // Ring values along the 90°–120° gap, away from the TT (180°) and R (0°) lobes.
    for &r in &p.y_ticks {
        let q = p.axes.to_pixel([105.0, r]);
        text::draw(
            pm,
            &fmt_tick(r),
            q[0],
            q[1],
            m.tick_px,
            style::TEXT_DIM,
            Align::Center,
        );
    }
    text::draw(
        pm,
        &format!("radius: {}", p.x_label),
        center_px[0] - radius_px - 2.0 * m.tick_px,
        center_px[1] - radius_px,
        m.tick_px,
        style::TEXT_DIM,
        Align::Left,
    );
}

fn draw_cartesian_frame(pm: &mut Pixmap, p: &Panel, m: &Metrics) {
    let Axes::Cartesian {
        rect_px: r,
        x_range,
        y_range,
    } = p.axes
    else {
        return;
    };
    if let Some(g) = &p.grid {
        draw_grid(pm, g, r);
    }
    let grid_w = (0.8 * m.s).max(0.8);
    let tick = if m.docs { 5.0 * m.s } else { 2.0 };
    for &x in &p.x_ticks {
        let a = p.axes.to_pixel([x, y_range[0]]);
        let b = p.axes.to_pixel([x, y_range[1]]);
        if p.grid.is_none() {
            line(pm, a, b, style::GRID, grid_w, LineStyle::Solid);
        }
        line(
            pm,
            a,
            [a[0], a[1] + tick],
            style::AXIS,
            grid_w,
            LineStyle::Solid,
        );
        if m.docs {
            text::draw(
                pm,
                &fmt_tick(x),
                a[0],
                a[1] + tick + 1.2 * m.tick_px,
                m.tick_px,
                style::TEXT_DIM,
                Align::Center,
            );
        }
    }
    for &y in &p.y_ticks {
        let a = p.axes.to_pixel([x_range[0], y]);
        let b = p.axes.to_pixel([x_range[1], y]);
        if p.grid.is_none() {
            line(pm, a, b, style::GRID, grid_w, LineStyle::Solid);
        }
        line(
            pm,
            [a[0] - tick, a[1]],
            a,
            style::AXIS,
            grid_w,
            LineStyle::Solid,
        );
        if m.docs {
            text::draw(
                pm,
                &fmt_tick(y),
                a[0] - tick - 0.4 * m.tick_px,
                a[1] + 0.5 * text::cap_height(m.tick_px),
                m.tick_px,
                style::TEXT_DIM,
                Align::Right,
            );
        }
    }
    let frame_w = grid_w.max(1.0);
    polyline(
        pm,
        &[
            [r[0], r[1]],
            [r[2], r[1]],
            [r[2], r[3]],
            [r[0], r[3]],
            [r[0], r[1]],
        ],
        style::AXIS,
        frame_w,
        LineStyle::Solid,
    );
    if m.docs {
        text::draw(
            pm,
            &p.x_label,
            0.5 * (r[0] + r[2]),
            r[3] + tick + 2.9 * m.label_px,
            m.label_px,
            style::TEXT,
            Align::Center,
        );
        text::draw(
            pm,
            &p.y_label,
            r[0],
            r[1] - 0.5 * m.label_px,
            m.label_px,
            style::TEXT,
            Align::Left,
        );
    }
}

/// Fills `r` with the grid's values, bilinearly interpolated between cell centers and color
/// mapped, writing pixels directly (one pass, no per-cell paths).
fn draw_grid(pm: &mut Pixmap, g: &crate::layout::Grid, r: [f32; 4]) {
    let x0 = r[0].round().max(0.0) as usize;
    let y0 = r[1].round().max(0.0) as usize;
    let x1 = (r[2].round() as usize).min(pm.width() as usize);
    let y1 = (r[3].round() as usize).min(pm.height() as usize);
    if x1 <= x0 || y1 <= y0 || g.cols == 0 || g.rows == 0 {
        return;
    }
    let (wf, hf) = ((x1 - x0) as f32, (y1 - y0) as f32);
    let at = |c: usize, rr: usize| g.values[rr * g.cols + c];
    // Position of a pixel center in cell units, clamped to the outer cell centers.
    let coord = |p: f32, n: usize| {
        let u = (p * n as f32 - 0.5).clamp(0.0, (n - 1) as f32);
        let i = (u.floor() as usize).min(n.saturating_sub(2));
        (i, u - i as f32)
    };
    let width = pm.width() as usize;
    let data = pm.data_mut();
    for y in y0..y1 {
        let (ry, fy) = coord((y - y0) as f32 / hf + 0.5 / hf, g.rows);
        let ry1 = (ry + 1).min(g.rows - 1);
        for x in x0..x1 {
            let (cx, fx) = coord((x - x0) as f32 / wf + 0.5 / wf, g.cols);
            let cx1 = (cx + 1).min(g.cols - 1);
            let top = at(cx, ry) * (1.0 - fx) + at(cx1, ry) * fx;
            let bot = at(cx, ry1) * (1.0 - fx) + at(cx1, ry1) * fx;
            let v = top * (1.0 - fy) + bot * fy;
            let c = colormap(v / g.v_max);
            let i = (y * width + x) * 4;
            data[i..i + 4].copy_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
}

fn draw_colorbar(pm: &mut Pixmap, cb: &crate::layout::ColorBar, m: &Metrics) {
    let r = cb.rect_px;
    let n = (r[3] - r[1]).round().max(1.0) as usize;
    for k in 0..n {
        let y0 = r[1] + k as f32;
        let t = 1.0 - (k as f32 + 0.5) / n as f32;
        fill_rect(pm, [r[0], y0, r[2], y0 + 1.0], colormap(t));
    }
    polyline(
        pm,
        &[
            [r[0], r[1]],
            [r[2], r[1]],
            [r[2], r[3]],
            [r[0], r[3]],
            [r[0], r[1]],
        ],
        style::AXIS,
        1.0,
        LineStyle::Solid,
    );
    let step = crate::layout::nice_step(cb.v_max, 5.0);
    for v in crate::layout::ticks(0.0, cb.v_max, step) {
        let y = r[3] - v / cb.v_max * (r[3] - r[1]);
        line(
            pm,
            [r[2], y],
            [r[2] + 4.0 * m.s, y],
            style::AXIS,
            1.0,
            LineStyle::Solid,
        );
        text::draw(
            pm,
            &fmt_tick(v),
            r[2] + 6.0 * m.s,
            y + 0.5 * text::cap_height(m.tick_px),
            m.tick_px,
            style::TEXT_DIM,
            Align::Left,
        );
    }
    text::draw(
        pm,
        &cb.label,
        r[0],
        r[1] - 0.5 * m.label_px,
        m.tick_px,
        style::TEXT,
        Align::Left,
    );
}

/// Wraps a legend label to lines no wider than `max_w` pixels.
fn wrap(label: &str, size: f32, max_w: f32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in label.split(' ') {
        let cand = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if text::width(&cand, size) > max_w && !cur.is_empty() {
            lines.push(std::mem::take(&mut cur));
            cur = word.to_string();
        } else {
            cur = cand;
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

fn draw_legend_docs(pm: &mut Pixmap, l: &Layout, m: &Metrics) {
    if l.legend.is_empty() {
        return;
    }
    let x0 = l.width as f32 - 210.0 * m.s + 10.0 * m.s;
    let mut y = 2.6 * m.title_px + 20.0 * m.s;
    let sample_w = 28.0 * m.s;
    let text_x = x0 + sample_w + 8.0 * m.s;
    let max_w = l.width as f32 - text_x - 6.0 * m.s;
    for e in &l.legend {
        let lines = wrap(&e.label, m.label_px, max_w);
        let mid = y - 0.5 * text::cap_height(m.label_px);
        line(
            pm,
            [x0, mid],
            [x0 + sample_w, mid],
            e.color,
            m.curve_px,
            e.style,
        );
        for (k, s) in lines.iter().enumerate() {
            text::draw(
                pm,
                s,
                text_x,
                y + k as f32 * 1.25 * m.label_px,
                m.label_px,
                style::TEXT,
                Align::Left,
            );
        }
        y += (lines.len() as f32 * 1.25 + 0.6) * m.label_px;
    }
}

/// Swatch legend: one row of short colored names at the bottom.
fn draw_legend_swatch(pm: &mut Pixmap, l: &Layout, m: &Metrics) {
    let names: Vec<(String, [u8; 3])> = l
        .legend
        .iter()
        .filter(|e| e.in_swatch)
        .map(|e| {
            let short = e.label.split(' ').next().unwrap_or("").to_string();
            (short, e.color)
        })
        .collect();
    if names.is_empty() {
        return;
    }
    let gap = 0.8 * m.label_px;
    let total: f32 = names
        .iter()
        .map(|(s, _)| text::width(s, m.label_px))
        .sum::<f32>()
        + gap * (names.len() as f32 - 1.0);
    let mut x = 0.5 * (l.width as f32 - total);
    let y = l.height as f32 - 0.45 * m.label_px;
    for (s, c) in names {
        text::draw(pm, &s, x, y, m.label_px, c, Align::Left);
        x += text::width(&s, m.label_px) + gap;
    }
}
