//! The `DIRS.csv` input of `tress eval`: one direction pair (and shading context) per row.

use crate::error::{CliError, CliResult};
use glam::{Vec2, Vec3};

/// One row of `DIRS.csv`: directions in the fiber frame, used as given (not renormalised).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirRow {
    /// Toward the viewer.
    pub wo: Vec3,
    /// Toward the light.
    pub wi: Vec3,
    /// Offset across the fiber in [−1, 1] (physical model), default 0.
    pub h: f32,
    /// Strand id, default 0.
    pub strand: u32,
    /// Position along the strand, 0 root → 1 tip, default 0.
    pub t: f32,
    /// Root UV, default (0, 0).
    pub root_uv: Vec2,
    /// Hairs between the point and the light (dual scattering), default 0.
    pub hairs_in_front: f32,
}

const REQUIRED: [&str; 6] = ["wo_x", "wo_y", "wo_z", "wi_x", "wi_y", "wi_z"];
const OPTIONAL: [&str; 6] = ["h", "strand", "t", "root_u", "root_v", "hairs_in_front"];

/// Parses `DIRS.csv` text; errors name the file, line and column.
pub fn parse(text: &str, origin: &str) -> CliResult<Vec<DirRow>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(CliError::new(format!(
            "{origin}:1:1: empty file: expected a header with {}",
            REQUIRED.join(",")
        )));
    };
    let names: Vec<&str> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"'))
        .collect();
    let find = |n: &str| names.iter().position(|c| *c == n);
    let mut req = [0usize; 6];
    for (slot, name) in req.iter_mut().zip(REQUIRED) {
        *slot = find(name).ok_or_else(|| {
            CliError::new(format!(
                "{origin}:1:1: the header has no column `{name}` (it needs {})",
                REQUIRED.join(",")
            ))
        })?;
    }
    let opt: Vec<Option<usize>> = OPTIONAL.iter().map(|n| find(n)).collect();
    let mut rows = Vec::new();
    for (idx, line) in lines {
        let lineno = idx + 1;
        let fields: Vec<(usize, &str)> = split_with_columns(line);
        if fields.len() < names.len() {
            return Err(CliError::new(format!(
                "{origin}:{lineno}:{}: {} fields, the header has {}",
                line.len() + 1,
                fields.len(),
                names.len()
            )));
        }
        let num = |col: usize| -> CliResult<f32> {
            let (c, s) = fields[col];
            let v: f32 = s.trim().parse().map_err(|_| {
                CliError::new(format!(
                    "{origin}:{lineno}:{c}: `{}` is not a number (column `{}`)",
                    s.trim(),
                    names[col]
                ))
            })?;
            if !v.is_finite() {
                return Err(CliError::new(format!(
                    "{origin}:{lineno}:{c}: `{}` is not finite (column `{}`)",
                    s.trim(),
                    names[col]
                )));
            }
            Ok(v)
        };
        let v3 = |a: usize, b: usize, c: usize| -> CliResult<Vec3> {
            Ok(Vec3::new(num(req[a])?, num(req[b])?, num(req[c])?))
        };
        let get = |k: usize, default: f32| -> CliResult<f32> { opt[k].map_or(Ok(default), &num) };
        let strand = match opt[1] {
            None => 0,
            Some(col) => {
                let (c, s) = fields[col];
                s.trim().parse::<u32>().map_err(|_| {
                    CliError::new(format!(
                        "{origin}:{lineno}:{c}: `{}` is not a strand id (an integer 0..=4294967295)",
                        s.trim()
                    ))
                })?
            }
        };
        let h = get(0, 0.0)?;
        if !(-1.0..=1.0).contains(&h) {
            let c = fields[opt[0].expect("h was read from its column")].0;
            return Err(CliError::new(format!(
                "{origin}:{lineno}:{c}: h = {h} is outside [-1, 1]"
            )));
        }
        let hairs_in_front = get(5, 0.0)?;
        if hairs_in_front < 0.0 {
            let c = fields[opt[5].expect("n was read from its column")].0;
            return Err(CliError::new(format!(
                "{origin}:{lineno}:{c}: hairs_in_front = {hairs_in_front} cannot be negative"
            )));
        }
        rows.push(DirRow {
            wo: v3(0, 1, 2)?,
            wi: v3(3, 4, 5)?,
            h,
            strand,
            t: get(2, 0.0)?,
            root_uv: Vec2::new(get(3, 0.0)?, get(4, 0.0)?),
            hairs_in_front,
        });
    }
    Ok(rows)
}

/// Splits a CSV line on commas, keeping each field's 1-based character column.
fn split_with_columns(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, ch) in line.char_indices() {
        if ch == ',' {
            out.push((line[..start].chars().count() + 1, &line[start..i]));
            start = i + 1;
        }
    }
    out.push((line[..start].chars().count() + 1, &line[start..]));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_optional_columns_and_ignores_others() {
        let rows = parse(
            "id,wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,strand,h\n7,1,0,0,0,1,0,42,-0.5\n",
            "d.csv",
        )
        .unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].strand, 42);
        assert_eq!(rows[0].h, -0.5);
        assert_eq!(rows[0].wo, Vec3::X);
    }

    #[test]
    fn bad_number_is_located() {
        let e = parse("wo_x,wo_y,wo_z,wi_x,wi_y,wi_z\n1,0,x,0,1,0\n", "d.csv").unwrap_err();
        assert!(e.message.starts_with("d.csv:2:5:"), "{}", e.message);
        assert!(e.message.contains("wo_z"), "{}", e.message);
    }

    #[test]
    fn missing_column_is_named() {
        let e = parse("wo_x,wo_y,wo_z,wi_x,wi_y\n", "d.csv").unwrap_err();
        assert!(e.message.contains("`wi_z`"), "{}", e.message);
    }
}
