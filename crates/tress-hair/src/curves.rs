//! Curve bases of USD `BasisCurves` (linear; cubic bezier, bspline, catmullRom) and their wraps
//! (nonperiodic, periodic, pinned), evaluated to the polylines tress renders.
//!
//! A curve of `n` control vertices has segments; a segment blends up to four control vertices
//! (two for linear) with the basis weights at a parameter `t` in [0, 1]. Every per-vertex value
//! (positions, `vertex` widths and primvars) is blended with the same weights; `varying` values
//! (one per segment end) are interpolated linearly along the segment. This follows the
//! UsdGeomBasisCurves documentation: bezier steps 3 vertices per segment, bspline and catmullRom
//! step 1; `pinned` bspline/catmullRom curves get the phantom end points `2·P0 − P1` and
//! `2·P(n−1) − P(n−2)`, so they pass through their first and last vertex.

/// The basis of a curve: `type = "linear"`, or `type = "cubic"` with its `basis`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveBasis {
    /// Straight segments between consecutive vertices.
    Linear,
    /// Cubic Bézier: segments of 4 vertices sharing their end vertex (step 3).
    Bezier,
    /// Uniform cubic B-spline (step 1); approximates its vertices.
    Bspline,
    /// Catmull–Rom spline (step 1); interpolates its inner vertices.
    CatmullRom,
}

/// The `wrap` of a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveWrap {
    /// Open curves (USD's default).
    Nonperiodic,
    /// Closed loops.
    Periodic,
    /// Open curves that pass through their end vertices (bspline, catmullRom).
    Pinned,
}

/// Polyline points per cubic segment (the segment's start; its end is the next segment's
/// start, or the curve's last point): 8 keeps the chord error of a hair-like curve (a segment
/// bending less than 90°) below 1% of the segment length.
pub const CUBIC_SAMPLES_PER_SEGMENT: usize = 8;

/// One curve's layout: basis, wrap and number of control vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CurveLayout {
    /// The basis.
    pub basis: CurveBasis,
    /// The wrap.
    pub wrap: CurveWrap,
    /// Number of control vertices (`curveVertexCounts` entry).
    pub vertices: usize,
}

/// Where on a curve a polyline point lies: segment index and parameter within it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveSample {
    /// Segment index.
    pub segment: usize,
    /// Parameter in [0, 1] within the segment.
    pub t: f32,
}

impl CurveLayout {
    fn step(&self) -> usize {
        match self.basis {
            CurveBasis::Bezier => 3,
            _ => 1,
        }
    }

    fn pinned_phantoms(&self) -> bool {
        self.wrap == CurveWrap::Pinned
            && matches!(self.basis, CurveBasis::Bspline | CurveBasis::CatmullRom)
    }

    /// Number of segments, or why this many vertices do not make a curve of this basis.
    pub fn segments(&self) -> Result<usize, String> {
        let n = self.vertices;
        let periodic = self.wrap == CurveWrap::Periodic;
        let need = |min: usize| -> Result<(), String> {
            if n < min {
                Err(format!(
                    "{n} vertices: a {} {} curve needs at least {min}",
                    wrap_name(self.wrap),
                    basis_name(self.basis)
                ))
            } else {
                Ok(())
            }
        };
        match self.basis {
            CurveBasis::Linear => {
                need(2)?;
                Ok(if periodic { n } else { n - 1 })
            }
            CurveBasis::Bezier => {
                if periodic {
                    need(3)?;
                    if !n.is_multiple_of(3) {
                        return Err(format!(
                            "{n} vertices: a periodic bezier curve needs a multiple of 3"
                        ));
                    }
                    Ok(n / 3)
                } else {
                    need(4)?;
                    if !(n - 4).is_multiple_of(3) {
                        return Err(format!(
                            "{n} vertices: an open bezier curve needs 4 + 3k (4, 7, 10, ...)"
                        ));
                    }
                    Ok((n - 4) / 3 + 1)
                }
            }
            CurveBasis::Bspline | CurveBasis::CatmullRom => {
                if periodic {
                    need(3)?;
                    Ok(n)
                } else if self.pinned_phantoms() {
                    need(2)?;
                    Ok(n - 1)
                } else {
                    need(4)?;
                    Ok(n - 3)
                }
            }
        }
    }

    /// Number of `varying` values this curve takes (one per segment end).
    pub fn varying_count(&self) -> Result<usize, String> {
        let s = self.segments()?;
        Ok(if self.wrap == CurveWrap::Periodic {
            s
        } else {
            s + 1
        })
    }

    /// The polyline's points along the curve: every control vertex for linear curves, else
    /// [`CUBIC_SAMPLES_PER_SEGMENT`] per segment; open curves end on their last point, periodic
    /// ones repeat their first point to close the loop.
    pub fn samples(&self) -> Result<Vec<CurveSample>, String> {
        let segs = self.segments()?;
        let per = match self.basis {
            CurveBasis::Linear => 1,
            _ => CUBIC_SAMPLES_PER_SEGMENT,
        };
        let mut out = Vec::with_capacity(segs * per + 1);
        for segment in 0..segs {
            for k in 0..per {
                out.push(CurveSample {
                    segment,
                    t: k as f32 / per as f32,
                });
            }
        }
        out.push(CurveSample {
            segment: segs - 1,
            t: 1.0,
        });
        Ok(out)
    }

    /// Blends per-vertex values `v` (this curve's `vertices` entries, `D` floats each) at `s`.
    pub fn eval_vertex<const D: usize>(&self, v: &[[f32; D]], s: CurveSample) -> [f32; D] {
        let n = self.vertices;
        let (idx, w): (Vec<isize>, Vec<f32>) = match self.basis {
            CurveBasis::Linear => {
                let a = s.segment as isize;
                (vec![a, a + 1], vec![1.0 - s.t, s.t])
            }
            b => {
                let base = (s.segment * self.step()) as isize - isize::from(self.pinned_phantoms());
                (
                    (0..4).map(|j| base + j).collect(),
                    cubic_weights(b, s.t).to_vec(),
                )
            }
        };
        let at = |i: isize| -> [f32; D] {
            if self.wrap == CurveWrap::Periodic {
                return v[i.rem_euclid(n as isize) as usize];
            }
            if i < 0 {
                // Pinned phantom start: 2·P0 − P1.
                return std::array::from_fn(|d| 2.0 * v[0][d] - v[1][d]);
            }
            let i = i as usize;
            if i >= n {
                return std::array::from_fn(|d| 2.0 * v[n - 1][d] - v[n - 2][d]);
            }
            v[i]
        };
        let mut out = [0.0f32; D];
        for (&i, &wi) in idx.iter().zip(&w) {
            let p = at(i);
            for d in 0..D {
                out[d] += wi * p[d];
            }
        }
        out
    }

    /// Interpolates `varying` values `v` (this curve's [`Self::varying_count`] entries) at `s`.
    pub fn eval_varying<const D: usize>(&self, v: &[[f32; D]], s: CurveSample) -> [f32; D] {
        let a = v[s.segment % v.len()];
        let b = v[(s.segment + 1) % v.len()];
        std::array::from_fn(|d| a[d] + (b[d] - a[d]) * s.t)
    }
}

/// The four cubic basis weights at `t` (bezier, bspline or catmullRom; they sum to 1).
pub fn cubic_weights(basis: CurveBasis, t: f32) -> [f32; 4] {
    let (t2, t3) = (t * t, t * t * t);
    let u = 1.0 - t;
    match basis {
        CurveBasis::Bezier => [u * u * u, 3.0 * u * u * t, 3.0 * u * t2, t3],
        CurveBasis::Bspline => [
            u * u * u / 6.0,
            (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
            (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
            t3 / 6.0,
        ],
        CurveBasis::CatmullRom => [
            0.5 * (-t3 + 2.0 * t2 - t),
            0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
            0.5 * (-3.0 * t3 + 4.0 * t2 + t),
            0.5 * (t3 - t2),
        ],
        CurveBasis::Linear => [u, t, 0.0, 0.0],
    }
}

/// The USD token of a basis (`linear` for linear curves).
pub fn basis_name(b: CurveBasis) -> &'static str {
    match b {
        CurveBasis::Linear => "linear",
        CurveBasis::Bezier => "bezier",
        CurveBasis::Bspline => "bspline",
        CurveBasis::CatmullRom => "catmullRom",
    }
}

/// The USD token of a wrap.
pub fn wrap_name(w: CurveWrap) -> &'static str {
    match w {
        CurveWrap::Nonperiodic => "nonperiodic",
        CurveWrap::Periodic => "periodic",
        CurveWrap::Pinned => "pinned",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(basis: CurveBasis, wrap: CurveWrap, vertices: usize) -> CurveLayout {
        CurveLayout {
            basis,
            wrap,
            vertices,
        }
    }

    #[test]
    fn weights_sum_to_one() {
        for b in [
            CurveBasis::Bezier,
            CurveBasis::Bspline,
            CurveBasis::CatmullRom,
        ] {
            for k in 0..=10 {
                let w = cubic_weights(b, k as f32 / 10.0);
                assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6, "{b:?} {w:?}");
            }
        }
    }

    #[test]
    fn segment_counts_follow_usd() {
        use CurveBasis::*;
        use CurveWrap::*;
        assert_eq!(layout(Linear, Nonperiodic, 5).segments(), Ok(4));
        assert_eq!(layout(Linear, Periodic, 5).segments(), Ok(5));
        assert_eq!(layout(Bezier, Nonperiodic, 7).segments(), Ok(2));
        assert!(layout(Bezier, Nonperiodic, 6).segments().is_err());
        assert_eq!(layout(Bezier, Periodic, 6).segments(), Ok(2));
        assert_eq!(layout(Bspline, Nonperiodic, 6).segments(), Ok(3));
        assert_eq!(layout(Bspline, Pinned, 6).segments(), Ok(5));
        assert_eq!(layout(CatmullRom, Periodic, 6).segments(), Ok(6));
        assert!(layout(Bspline, Nonperiodic, 3).segments().is_err());
        assert_eq!(layout(Bspline, Pinned, 6).varying_count(), Ok(6));
        assert_eq!(layout(Bezier, Nonperiodic, 7).varying_count(), Ok(3));
        assert_eq!(layout(Bezier, Pinned, 7).segments(), Ok(2));
    }

    #[test]
    fn bezier_passes_through_its_end_vertices_and_reproduces_a_cubic() {
        // Control points of x(t) = t, y(t) = t³ on [0, 1]: (0,0), (1/3,0), (2/3,0), (1,1).
        let v = [[0.0, 0.0], [1.0 / 3.0, 0.0], [2.0 / 3.0, 0.0], [1.0, 1.0]];
        let l = layout(CurveBasis::Bezier, CurveWrap::Nonperiodic, 4);
        for s in l.samples().unwrap() {
            let p = l.eval_vertex(&v, s);
            assert!((p[0] - s.t).abs() < 1e-6 && (p[1] - s.t.powi(3)).abs() < 1e-6);
        }
        let s = l.samples().unwrap();
        assert_eq!(s.len(), CUBIC_SAMPLES_PER_SEGMENT + 1);
        assert_eq!(l.eval_vertex(&v, s[s.len() - 1]), [1.0, 1.0]);
    }

    #[test]
    fn bspline_of_evenly_spaced_collinear_points_is_that_line() {
        let v: Vec<[f32; 1]> = (0..6).map(|i| [i as f32]).collect();
        let l = layout(CurveBasis::Bspline, CurveWrap::Nonperiodic, 6);
        let s = l.samples().unwrap();
        // Open uniform B-spline: from (P0 + 4P1 + P2)/6 = 1 to (P3 + 4P4 + P5)/6 = 4.
        assert!((l.eval_vertex(&v, s[0])[0] - 1.0).abs() < 1e-6);
        assert!((l.eval_vertex(&v, *s.last().unwrap())[0] - 4.0).abs() < 1e-6);
        for w in s.windows(2) {
            let (a, b) = (l.eval_vertex(&v, w[0])[0], l.eval_vertex(&v, w[1])[0]);
            assert!((b - a - 1.0 / CUBIC_SAMPLES_PER_SEGMENT as f32).abs() < 1e-5);
        }
    }

    #[test]
    fn pinned_curves_pass_through_their_ends_and_catmull_rom_through_every_vertex() {
        let v = [[0.0, 0.0], [1.0, 2.0], [2.0, -1.0], [4.0, 0.5], [5.0, 3.0]];
        for b in [CurveBasis::Bspline, CurveBasis::CatmullRom] {
            let l = layout(b, CurveWrap::Pinned, 5);
            let s = l.samples().unwrap();
            assert_eq!(l.eval_vertex(&v, s[0]), v[0], "{b:?}");
            let end = l.eval_vertex(&v, *s.last().unwrap());
            assert!(
                (end[0] - 5.0).abs() < 1e-5 && (end[1] - 3.0).abs() < 1e-5,
                "{b:?}"
            );
        }
        let l = layout(CurveBasis::CatmullRom, CurveWrap::Pinned, 5);
        for (i, vi) in v.iter().enumerate().take(4) {
            let p = l.eval_vertex(&v, CurveSample { segment: i, t: 0.0 });
            assert!((p[0] - vi[0]).abs() < 1e-5 && (p[1] - vi[1]).abs() < 1e-5);
        }
    }

    #[test]
    fn periodic_curves_close() {
        let v = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
        let l = layout(CurveBasis::Bspline, CurveWrap::Periodic, 4);
        let s = l.samples().unwrap();
        let (a, b) = (
            l.eval_vertex(&v, s[0]),
            l.eval_vertex(&v, *s.last().unwrap()),
        );
        assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6);
        let lin = layout(CurveBasis::Linear, CurveWrap::Periodic, 4);
        let s = lin.samples().unwrap();
        assert_eq!(s.len(), 5);
        assert_eq!(lin.eval_vertex(&v, *s.last().unwrap()), v[0]);
    }

    #[test]
    fn varying_values_interpolate_per_segment() {
        let l = layout(CurveBasis::Bezier, CurveWrap::Nonperiodic, 7);
        let w = [[1.0], [2.0], [4.0]];
        let v = l.eval_varying(
            &w,
            CurveSample {
                segment: 1,
                t: 0.25,
            },
        );
        assert!((v[0] - 2.5).abs() < 1e-6);
    }
}
