//! USC-HairSalon `.data` grooms (Hu et al. 2015, the most used public hairstyle database).
//!
//! Layout, all little-endian: i32 strand count, then per strand an i32 point count and that many
//! f32 x, y, z. The database is y-up in metres; it stores no widths, colors or UVs. Its files
//! hold strands of 0 or 1 point (roots with no hair): tress skips them and says how many.
//!
//! Reading trusts nothing: the strand count is checked against the bytes (each strand takes at
//! least 4) before anything is allocated, each point count against the bytes left, and the file
//! must end exactly after the last strand.

use crate::strands::{root_uv_about_origin, StrandSet};
use glam::Vec3;

/// A human hair's radius in metres (the database's unit): about 40 µm.
pub const DEFAULT_RADIUS_M: f32 = 4.0e-5;

/// What a `.data` file held beyond its strands.
#[derive(Clone, Debug, PartialEq)]
pub struct UscData {
    /// The strands with at least 2 points (radius [`DEFAULT_RADIUS_M`], no colors).
    pub strands: StrandSet,
    /// The strand count the file declares (kept and skipped).
    pub declared: usize,
    /// Strands skipped for having fewer than 2 points.
    pub skipped: usize,
}

/// Parses `.data` bytes; errors name the byte offset and strand.
pub fn parse(bytes: &[u8]) -> Result<UscData, String> {
    let len = bytes.len();
    let i32_at = |o: usize, what: &str| -> Result<i32, String> {
        bytes
            .get(o..o + 4)
            .map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .ok_or_else(|| format!("byte {o}: truncated: the file ends before the {what}"))
    };
    let count = i32_at(0, "strand count")?;
    if count < 0 {
        return Err(format!("byte 0: strand count {count} is negative"));
    }
    let count = count as usize;
    // Each strand takes at least its 4-byte point count.
    let fits = (len - 4) / 4;
    if count > fits {
        return Err(format!(
            "byte 0: absurd strand count: the file claims {count} strands, but {len} bytes hold at most {fits}; refusing before allocating"
        ));
    }
    let mut points: Vec<Vec3> = Vec::new();
    let mut offsets = vec![0u32];
    let mut skipped = 0;
    let mut pos = 4usize;
    for s in 0..count {
        let n = i32_at(pos, &format!("point count of strand {s}"))?;
        if n < 0 {
            return Err(format!(
                "byte {pos}: strand {s}: point count {n} is negative"
            ));
        }
        pos += 4;
        let n = n as usize;
        let left = len - pos;
        if n > left / 12 {
            return Err(format!(
                "byte {}: strand {s}: truncated or lying: it claims {n} points ({} bytes) but only {left} bytes are left",
                pos - 4,
                n as u64 * 12
            ));
        }
        if n < 2 {
            skipped += 1;
            pos += n * 12;
            continue;
        }
        for k in 0..n {
            let o = pos + k * 12;
            let f = |d: usize| f32::from_le_bytes(bytes[o + d..o + d + 4].try_into().unwrap());
            let p = Vec3::new(f(0), f(4), f(8));
            if !p.is_finite() {
                return Err(format!(
                    "byte {o}: strand {s} point {k}: position {p} is not finite"
                ));
            }
            points.push(p);
        }
        pos += n * 12;
        let total = u32::try_from(points.len())
            .map_err(|_| format!("byte {pos}: more than 2³² points in all"))?;
        offsets.push(total);
    }
    if pos != len {
        return Err(format!(
            "byte {pos}: {} unexpected trailing bytes after the last of {count} strands",
            len - pos
        ));
    }
    let root_uv = offsets[..offsets.len() - 1]
        .iter()
        .map(|&o| root_uv_about_origin(points[o as usize]))
        .collect();
    let radii = vec![DEFAULT_RADIUS_M; points.len()];
    Ok(UscData {
        strands: StrandSet {
            points,
            radii,
            colors: None,
            offsets,
            root_uv,
        },
        declared: count,
        skipped,
    })
}

/// Encodes a strand set as `.data` bytes (only the points: the format has nothing else).
pub fn encode(s: &StrandSet) -> Result<Vec<u8>, String> {
    s.validate()?;
    let count = i32::try_from(s.strand_count())
        .map_err(|_| format!("{} strands exceed the i32 count", s.strand_count()))?;
    let mut out = Vec::with_capacity(4 + s.strand_count() * 4 + s.points.len() * 12);
    out.extend_from_slice(&count.to_le_bytes());
    for i in 0..s.strand_count() {
        let r = s.strand(i);
        out.extend_from_slice(&(r.len() as i32).to_le_bytes());
        for p in &s.points[r] {
            for c in [p.x, p.y, p.z] {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(strands: &[&[[f32; 3]]]) -> Vec<u8> {
        let mut b = (strands.len() as i32).to_le_bytes().to_vec();
        for s in strands {
            b.extend_from_slice(&(s.len() as i32).to_le_bytes());
            for p in *s {
                for c in p {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        b
    }

    #[test]
    fn reads_strands_and_skips_empty_roots() {
        let b = file(&[
            &[[0.0, 1.6, 0.1], [0.0, 1.5, 0.12], [0.01, 1.4, 0.13]],
            &[[0.2, 1.7, 0.0]],
            &[],
            &[[0.1, 1.7, 0.0], [0.1, 1.6, -0.05]],
        ]);
        let d = parse(&b).unwrap();
        assert_eq!((d.declared, d.skipped), (4, 2));
        assert_eq!(d.strands.strand_count(), 2);
        assert_eq!(d.strands.offsets, vec![0, 3, 5]);
        assert_eq!(d.strands.points[3], Vec3::new(0.1, 1.7, 0.0));
        assert_eq!(d.strands.radii, vec![DEFAULT_RADIUS_M; 5]);
        d.strands.validate().unwrap();
        // Round trip through the writer: byte-identical once the empty roots are gone.
        let again = encode(&d.strands).unwrap();
        assert_eq!(parse(&again).unwrap().strands, d.strands);
        assert_eq!(again.len(), 4 + 2 * 4 + 5 * 12);
    }

    #[test]
    fn refuses_lying_and_truncated_files() {
        let good = file(&[&[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]);
        let e = parse(&good[..good.len() - 3]).unwrap_err();
        assert!(
            e.contains("byte 4") && e.contains("strand 0") && e.contains("21 bytes"),
            "{e}"
        );
        let mut lying = good.clone();
        lying[0..4].copy_from_slice(&1_000_000_000i32.to_le_bytes());
        let e = parse(&lying).unwrap_err();
        assert!(e.contains("absurd strand count"), "{e}");
        let mut neg = good.clone();
        neg[4..8].copy_from_slice(&(-5i32).to_le_bytes());
        assert!(parse(&neg).unwrap_err().contains("negative"));
        let mut huge = good.clone();
        huge[4..8].copy_from_slice(&i32::MAX.to_le_bytes());
        assert!(parse(&huge).unwrap_err().contains("lying"));
        let mut trailing = good.clone();
        trailing.push(0);
        assert!(parse(&trailing).unwrap_err().contains("trailing"));
        let mut nan = good.clone();
        nan[8..12].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(parse(&nan).unwrap_err().contains("not finite"));
        assert!(parse(&[1, 2]).unwrap_err().contains("truncated"));
    }
}
