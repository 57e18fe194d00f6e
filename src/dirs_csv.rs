//! The `DIRS.csv` input of `tress eval`: one direction pair (and shading context) per row.

use crate::error::{CliError, CliResult};
use glam::{Vec2, Vec3};

/// One row of `DIRS.csv`: unit directions in the fiber frame (a direction whose length is off
/// 1 by more than [`UNIT_TOLERANCE`] is normalized, a zero one refused, the same for both
/// models).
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

/// Parses `DIRS.csv` text with the `csv` crate (RFC 4180: quoted fields and headers, CRLF, a
/// UTF-8 byte order mark, blank lines skipped; linear in the file size); errors name the file,
/// line and column.
pub fn parse(text: &str, origin: &str) -> CliResult<Vec<DirRow>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let csv_error = |e: csv::Error| {
        let (line, column) = match e.position() {
            Some(p) => {
                let (line, start) = locate(text, p.byte());
                (line, column_of(text, start, 0))
            }
            None => (1, 1),
        };
        CliError::new(format!("{origin}:{line}:{column}: not valid CSV: {e}"))
    };
    let blank = |r: &csv::StringRecord| r.iter().all(str::is_empty);
    let mut records = reader.records();
    let header = loop {
        match records.next() {
            None => {
                return Err(CliError::new(format!(
                    "{origin}:1:1: empty file: expected a header with {}",
                    REQUIRED.join(",")
                )))
            }
            Some(r) => {
                let r = r.map_err(csv_error)?;
                if !blank(&r) {
                    break r;
                }
            }
        }
    };
    let header_line = locate(text, header.position().map_or(0, |p| p.byte())).0;
    let names: Vec<String> = header.iter().map(str::to_string).collect();
    let find = |n: &str| names.iter().position(|c| c == n);
    let mut req = [0usize; 6];
    for (slot, name) in req.iter_mut().zip(REQUIRED) {
        *slot = find(name).ok_or_else(|| {
            CliError::new(format!(
                "{origin}:{header_line}:1: the header has no column `{name}` (it needs {})",
                REQUIRED.join(",")
            ))
        })?;
    }
    let opt: Vec<Option<usize>> = OPTIONAL.iter().map(|n| find(n)).collect();
    let mut rows = Vec::new();
    for record in records {
        let record = record.map_err(csv_error)?;
        if blank(&record) {
            continue;
        }
        let (lineno, record_start) = locate(text, record.position().map_or(0, |p| p.byte()));
        let col = |field: usize| column_of(text, record_start, field);
        if record.len() < names.len() {
            let end = text[record_start..]
                .find(['\r', '\n'])
                .map_or(text.len(), |i| record_start + i);
            return Err(CliError::new(format!(
                "{origin}:{lineno}:{}: {} fields, the header has {}",
                text[record_start..end].chars().count() + 1,
                record.len(),
                names.len()
            )));
        }
        let num = |field: usize| -> CliResult<f32> {
            let s = &record[field];
            let v: f32 = s.parse().map_err(|_| {
                CliError::new(format!(
                    "{origin}:{lineno}:{}: `{}` is not a number (column `{}`)",
                    col(field),
                    escape(s),
                    escape(&names[field])
                ))
            })?;
            if !v.is_finite() {
                return Err(CliError::new(format!(
                    "{origin}:{lineno}:{}: `{}` is not finite (column `{}`)",
                    col(field),
                    escape(s),
                    escape(&names[field])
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
            Some(field) => record[field].parse::<u32>().map_err(|_| {
                CliError::new(format!(
                    "{origin}:{lineno}:{}: `{}` is not a strand id (an integer 0..=4294967295)",
                    col(field),
                    escape(&record[field])
                ))
            })?,
        };
        let h = get(0, 0.0)?;
        if !(-1.0..=1.0).contains(&h) {
            let c = col(opt[0].expect("h was read from its column"));
            return Err(CliError::new(format!(
                "{origin}:{lineno}:{c}: h = {h} is outside [-1, 1]"
            )));
        }
        let hairs_in_front = get(5, 0.0)?;
        if hairs_in_front < 0.0 {
            let c = col(opt[5].expect("n was read from its column"));
            return Err(CliError::new(format!(
                "{origin}:{lineno}:{c}: hairs_in_front = {hairs_in_front} cannot be negative"
            )));
        }
        let mut dirs = [v3(0, 1, 2)?, v3(3, 4, 5)?];
        for (w, (name, first)) in dirs.iter_mut().zip([("wo", req[0]), ("wi", req[3])]) {
            *w = unit(*w).ok_or_else(|| {
                CliError::new(format!(
                    "{origin}:{lineno}:{}: {name} = ({}, {}, {}) has no direction (length {}); \
                     a direction needs a length of at least {MIN_LENGTH}",
                    col(first),
                    w.x,
                    w.y,
                    w.z,
                    crate::numfmt::g9(f64::from(w.length()))
                ))
            })?;
        }
        let [wo, wi] = dirs;
        rows.push(DirRow {
            wo,
            wi,
            h,
            strand,
            t: get(2, 0.0)?,
            root_uv: Vec2::new(get(3, 0.0)?, get(4, 0.0)?),
            hairs_in_front,
        });
    }
    Ok(rows)
}

/// How far from 1 a direction's length may be and still be used exactly as given.
pub const UNIT_TOLERANCE: f32 = 1e-6;

/// The shortest direction accepted (shorter ones are mostly rounding noise around zero).
pub const MIN_LENGTH: f32 = 1e-6;

/// `w` as a unit vector: both models read sin θ = w.x, so a longer vector (`2,0,0`) gave the
/// physical model NaN and the AFC model a different angle. A vector already unit within
/// [`UNIT_TOLERANCE`] is kept bit for bit (the contract's directions are unit to 4e-8).
fn unit(w: Vec3) -> Option<Vec3> {
    let len = w.length();
    if !(len >= MIN_LENGTH && len.is_finite()) {
        return None;
    }
    if (len - 1.0).abs() <= UNIT_TOLERANCE {
        Some(w)
    } else {
        Some(w / len)
    }
}

/// The 1-based line and the byte where a record starting at byte `byte` (as the csv reader
/// reports it: at the line break before the record after a CRLF) really starts.
fn locate(text: &str, byte: u64) -> (u64, usize) {
    let mut start = (byte as usize).min(text.len());
    while text[start..].starts_with(['\r', '\n']) {
        start += 1;
    }
    let line = text.as_bytes()[..start]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64
        + 1;
    (line, start)
}

/// The 1-based character column where field `field` of the record starting at byte
/// `record_start` begins (quotes respected). Only called for an error, so the scan is cheap.
fn column_of(text: &str, record_start: usize, field: usize) -> usize {
    let record_start = record_start.min(text.len());
    let line_start = text[..record_start].rfind('\n').map_or(0, |i| i + 1);
    let mut column = text[line_start..record_start].chars().count() + 1;
    let mut seen = 0;
    let mut quoted = false;
    for ch in text[record_start..].chars() {
        if seen == field {
            break;
        }
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => seen += 1,
            '\n' if !quoted => break,
            _ => {}
        }
        column += 1;
    }
    column
}

/// A cell or header for a message: control characters escaped, long text cut.
fn escape(s: &str) -> String {
    let mut out: String = s.chars().take(40).flat_map(char::escape_debug).collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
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
