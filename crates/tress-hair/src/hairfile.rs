//! Cem Yuksel's `.hair` format (<http://www.cemyuksel.com/research/hairmodels/>), read and write.
//!
//! Layout, all little-endian: a 128-byte header — `"HAIR"`, u32 hair count, u32 point count,
//! u32 array flags (bit 0 segments, 1 points, 2 thickness, 3 transparency, 4 colors), u32 default
//! segments, f32 default thickness, f32 default transparency, 3×f32 default color, 88-byte info
//! string — then the arrays present, in that order: u16 segments per hair, 3×f32 points,
//! f32 thickness, f32 transparency, 3×f32 colors (one per point each).
//!
//! Reading trusts nothing: the size the header implies is checked against the real byte length
//! before any array is allocated, so a lying header cannot make tress allocate gigabytes.
//! Thickness is the strand's diameter: tress radius = thickness / 2.

use crate::strands::{bounds_of, root_uv_about_origin, StrandSet};
use glam::{Vec2, Vec3};
use std::fmt;
use std::path::{Path, PathBuf};

/// Size of the fixed header in bytes.
pub const HEADER_BYTES: usize = 128;
/// Size of the info string field in bytes.
pub const INFO_BYTES: usize = 88;
/// Flag bit: a per-hair segment count array is present.
pub const HAS_SEGMENTS: u32 = 1 << 0;
/// Flag bit: the point array is present.
pub const HAS_POINTS: u32 = 1 << 1;
/// Flag bit: a per-point thickness array is present.
pub const HAS_THICKNESS: u32 = 1 << 2;
/// Flag bit: a per-point transparency array is present.
pub const HAS_TRANSPARENCY: u32 = 1 << 3;
/// Flag bit: a per-point color array is present.
pub const HAS_COLORS: u32 = 1 << 4;

/// The contents of one `.hair` file, arrays kept as stored (absent arrays are `None`).
#[derive(Clone, Debug, PartialEq)]
pub struct HairFile {
    /// Number of hairs (strands).
    pub hair_count: u32,
    /// Segments of every hair when the segments array is absent.
    pub default_segments: u32,
    /// Thickness (diameter) of every point when the thickness array is absent.
    pub default_thickness: f32,
    /// Transparency of every point when the transparency array is absent.
    pub default_transparency: f32,
    /// Color of every point when the color array is absent.
    pub default_color: Vec3,
    /// The header's free-form info text (at most 87 bytes are stored).
    pub info: String,
    /// Segments per hair (points per hair − 1), if stored.
    pub segments: Option<Vec<u16>>,
    /// Every point, hair after hair.
    pub points: Vec<Vec3>,
    /// Per-point thickness (diameter), if stored.
    pub thickness: Option<Vec<f32>>,
    /// Per-point transparency, if stored.
    pub transparency: Option<Vec<f32>>,
    /// Per-point color, if stored.
    pub colors: Option<Vec<Vec3>>,
}

/// Why a `.hair` file was refused (or could not be read or written).
#[derive(Clone, Debug, PartialEq)]
pub struct HairFileError {
    /// The file concerned, when the error came from a path.
    pub path: Option<PathBuf>,
    /// What is wrong.
    pub kind: HairFileErrorKind,
}

/// The kinds of [`HairFileError`].
#[derive(Clone, Debug, PartialEq)]
pub enum HairFileErrorKind {
    /// The operating system refused to read or write the file.
    Io(String),
    /// The file has no bytes at all.
    Empty,
    /// The file is shorter than the 128-byte header.
    TooShortForHeader {
        /// Actual length in bytes.
        len: usize,
    },
    /// The first four bytes are not `HAIR`.
    BadSignature {
        /// The four bytes found.
        found: [u8; 4],
    },
    /// The header says there is no point array.
    NoPoints,
    /// A header count could not fit in a file of this size even at the smallest encoding.
    AbsurdCount {
        /// Which count (`"hair"` or `"point"`).
        what: &'static str,
        /// The count the header claims.
        claimed: u64,
        /// The most that fits in the file.
        fits: u64,
        /// Actual length in bytes.
        len: usize,
    },
    /// The header's counts and arrays need a different number of bytes than the file has.
    SizeMismatch {
        /// Bytes the header implies.
        expected: u64,
        /// Bytes the file has.
        actual: u64,
        /// Hair count claimed.
        hairs: u32,
        /// Point count claimed.
        points: u32,
        /// Names of the arrays the flags announce.
        arrays: String,
    },
    /// The hairs' points (segments + 1 each) do not add up to the point count.
    SegmentSum {
        /// Points the segment counts add up to.
        sum: u64,
        /// Point count in the header.
        points: u32,
    },
    /// A hair has fewer than 2 points (tress needs at least one segment per strand).
    HairTooShort {
        /// Index of the hair.
        hair: usize,
        /// Its point count.
        points: usize,
    },
    /// A value that must be a finite number (and for thickness, ≥ 0) is not.
    BadValue {
        /// Which array or default (`"points"`, `"thickness"`, `"default thickness"`, ...).
        array: &'static str,
        /// Hair index, when the value belongs to a hair.
        hair: Option<usize>,
        /// Point index within the hair.
        point: Option<usize>,
        /// The offending value, printed.
        value: String,
    },
    /// A strand set cannot be stored (more than 65 536 points in one strand, more than u32 counts,
    /// or it fails [`StrandSet::validate`]).
    Unencodable(String),
}

impl fmt::Display for HairFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "{}: ", p.display())?;
        }
        use HairFileErrorKind as K;
        match &self.kind {
            K::Io(m) => write!(f, "{m}"),
            K::Empty => write!(f, "the file is empty (0 bytes); a .hair file starts with a {HEADER_BYTES}-byte header"),
            K::TooShortForHeader { len } => write!(
                f,
                "the file is {len} bytes, shorter than the {HEADER_BYTES}-byte .hair header (truncated)"
            ),
            K::BadSignature { found } => write!(
                f,
                "not a .hair file: the signature is {:?} ({}), expected \"HAIR\"",
                String::from_utf8_lossy(found),
                found.iter().map(|b| format!("{b:02x}")).collect::<Vec<_>>().join(" ")
            ),
            K::NoPoints => write!(f, "the header's flags announce no point array (bit 1), so there is no hair geometry"),
            K::AbsurdCount { what, claimed, fits, len } => write!(
                f,
                "absurd {what} count: the header claims {claimed} {what}s, but a {len}-byte file can hold at most {fits}; refusing before allocating"
            ),
            K::SizeMismatch { expected, actual, hairs, points, arrays } => {
                if actual < expected {
                    write!(
                        f,
                        "truncated: the header claims {hairs} hairs and {points} points with arrays [{arrays}], which need {expected} bytes, but the file has only {actual} ({} missing)",
                        expected - actual
                    )
                } else {
                    write!(
                        f,
                        "size mismatch: the header claims {hairs} hairs and {points} points with arrays [{arrays}], which need {expected} bytes, but the file has {actual} ({} unexpected trailing bytes)",
                        actual - expected
                    )
                }
            }
            K::SegmentSum { sum, points } => write!(
                f,
                "point count mismatch: the hairs' segments add up to {sum} points but the header says {points}"
            ),
            K::HairTooShort { hair, points } => write!(
                f,
                "hair {hair} has {points} point(s); tress needs at least 2 (one segment) per hair"
            ),
            K::BadValue { array, hair, point, value } => {
                write!(f, "bad value in {array}")?;
                if let Some(h) = hair {
                    write!(f, " at hair {h}")?;
                }
                if let Some(p) = point {
                    write!(f, " point {p}")?;
                }
                write!(f, ": {value} (must be a finite number")?;
                if array.contains("thickness") {
                    write!(f, " >= 0")?;
                }
                write!(f, ")")
            }
            K::Unencodable(m) => write!(f, "cannot write as .hair: {m}"),
        }
    }
}

impl std::error::Error for HairFileError {}

impl From<HairFileErrorKind> for HairFileError {
    fn from(kind: HairFileErrorKind) -> Self {
        HairFileError { path: None, kind }
    }
}

impl HairFileError {
    fn at(mut self, path: &Path) -> Self {
        self.path = Some(path.to_path_buf());
        self
    }
}

fn flag_names(flags: u32) -> String {
    let names = [
        (HAS_SEGMENTS, "segments"),
        (HAS_POINTS, "points"),
        (HAS_THICKNESS, "thickness"),
        (HAS_TRANSPARENCY, "transparency"),
        (HAS_COLORS, "colors"),
    ];
    let v: Vec<&str> = names
        .iter()
        .filter(|(b, _)| flags & b != 0)
        .map(|(_, n)| *n)
        .collect();
    v.join(", ")
}

fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

fn f32_at(b: &[u8], o: usize) -> f32 {
    f32::from_bits(u32_at(b, o))
}

/// Reads a run of f32 triples starting at `*pos`; the caller has checked the length.
fn vec3s(b: &[u8], pos: &mut usize, n: usize) -> Vec<Vec3> {
    let s = &b[*pos..*pos + n * 12];
    *pos += n * 12;
    s.chunks_exact(12)
        .map(|c| Vec3::new(f32_at(c, 0), f32_at(c, 4), f32_at(c, 8)))
        .collect()
}

fn f32s(b: &[u8], pos: &mut usize, n: usize) -> Vec<f32> {
    let s = &b[*pos..*pos + n * 4];
    *pos += n * 4;
    s.chunks_exact(4).map(|c| f32_at(c, 0)).collect()
}

/// Maps a global point index to (hair, point within hair) for error messages.
fn locate(offsets: &[u64], i: usize) -> (Option<usize>, Option<usize>) {
    let i = i as u64;
    // offsets is sorted: the hair is the last start <= i.
    let h = offsets.partition_point(|&o| o <= i).saturating_sub(1);
    match offsets.get(h) {
        Some(&o) => (Some(h), Some((i - o) as usize)),
        None => (None, Some(i as usize)),
    }
}

impl HairFile {
    /// Parses and checks a whole `.hair` file: signature, sizes against counts (before any
    /// allocation), segment sums, and that every number is finite (thickness also ≥ 0).
    pub fn parse(bytes: &[u8]) -> Result<HairFile, HairFileError> {
        use HairFileErrorKind as K;
        let len = bytes.len();
        if len == 0 {
            return Err(K::Empty.into());
        }
        if len < HEADER_BYTES {
            return Err(K::TooShortForHeader { len }.into());
        }
        let sig = [bytes[0], bytes[1], bytes[2], bytes[3]];
        if &sig != b"HAIR" {
            return Err(K::BadSignature { found: sig }.into());
        }
        let hairs = u32_at(bytes, 4);
        let points = u32_at(bytes, 8);
        let flags = u32_at(bytes, 12);
        let default_segments = u32_at(bytes, 16);
        let default_thickness = f32_at(bytes, 20);
        let default_transparency = f32_at(bytes, 24);
        let default_color = Vec3::new(f32_at(bytes, 28), f32_at(bytes, 32), f32_at(bytes, 36));
        let info_raw = &bytes[40..40 + INFO_BYTES];
        let info_end = info_raw.iter().position(|&c| c == 0).unwrap_or(INFO_BYTES);
        let info = String::from_utf8_lossy(&info_raw[..info_end]).into_owned();
        if flags & HAS_POINTS == 0 {
            return Err(K::NoPoints.into());
        }

        // Sizes in u64: u32 counts times at most 32 bytes cannot overflow.
        let body = (len - HEADER_BYTES) as u64;
        let per_point: u64 = 12
            + if flags & HAS_THICKNESS != 0 { 4 } else { 0 }
            + if flags & HAS_TRANSPARENCY != 0 { 4 } else { 0 }
            + if flags & HAS_COLORS != 0 { 12 } else { 0 };
        let per_hair: u64 = if flags & HAS_SEGMENTS != 0 { 2 } else { 0 };
        if u64::from(points) * per_point > body {
            return Err(K::AbsurdCount {
                what: "point",
                claimed: points.into(),
                fits: body / per_point,
                len,
            }
            .into());
        }
        if per_hair > 0 && u64::from(hairs) * per_hair > body {
            return Err(K::AbsurdCount {
                what: "hair",
                claimed: hairs.into(),
                fits: body / per_hair,
                len,
            }
            .into());
        }
        let expected =
            HEADER_BYTES as u64 + u64::from(hairs) * per_hair + u64::from(points) * per_point;
        if expected != len as u64 {
            return Err(K::SizeMismatch {
                expected,
                actual: len as u64,
                hairs,
                points,
                arrays: flag_names(flags),
            }
            .into());
        }
        if per_hair == 0 {
            // Without a segments array every hair has the default segment count.
            let sum = u64::from(hairs) * (u64::from(default_segments) + 1);
            if sum != u64::from(points) {
                return Err(K::SegmentSum { sum, points }.into());
            }
        }

        // From here every allocation is bounded by the file's real size.
        let n = points as usize;
        let mut pos = HEADER_BYTES;
        let segments = (flags & HAS_SEGMENTS != 0).then(|| {
            let s: Vec<u16> = bytes[pos..pos + hairs as usize * 2]
                .chunks_exact(2)
                .map(|c| u16::from_le_bytes([c[0], c[1]]))
                .collect();
            pos += hairs as usize * 2;
            s
        });
        if let Some(seg) = &segments {
            let sum: u64 = seg.iter().map(|&s| u64::from(s) + 1).sum();
            if sum != u64::from(points) {
                return Err(K::SegmentSum { sum, points }.into());
            }
        }
        let pts = vec3s(bytes, &mut pos, n);
        let thickness = (flags & HAS_THICKNESS != 0).then(|| f32s(bytes, &mut pos, n));
        let transparency = (flags & HAS_TRANSPARENCY != 0).then(|| f32s(bytes, &mut pos, n));
        let colors = (flags & HAS_COLORS != 0).then(|| vec3s(bytes, &mut pos, n));

        let file = HairFile {
            hair_count: hairs,
            default_segments,
            default_thickness,
            default_transparency,
            default_color,
            info,
            segments,
            points: pts,
            thickness,
            transparency,
            colors,
        };
        file.check_values()?;
        Ok(file)
    }

    /// Start point index of every hair (hair_count + 1 entries).
    fn point_offsets(&self) -> Vec<u64> {
        let mut o = Vec::with_capacity(self.hair_count as usize + 1);
        let mut acc = 0u64;
        o.push(0);
        for h in 0..self.hair_count as usize {
            acc += match &self.segments {
                Some(s) => u64::from(s[h]) + 1,
                None => u64::from(self.default_segments) + 1,
            };
            o.push(acc);
        }
        o
    }

    fn check_values(&self) -> Result<(), HairFileError> {
        use HairFileErrorKind as K;
        let bad = |array: &'static str, i: Option<usize>, value: String| -> HairFileError {
            let (hair, point) = match i {
                Some(i) => locate(&self.point_offsets(), i),
                None => (None, None),
            };
            K::BadValue {
                array,
                hair,
                point,
                value,
            }
            .into()
        };
        if let Some(i) = self.points.iter().position(|p| !p.is_finite()) {
            return Err(bad("points", Some(i), format!("{}", self.points[i])));
        }
        let thick_ok = |t: f32| t.is_finite() && t >= 0.0;
        match &self.thickness {
            Some(t) => {
                if let Some(i) = t.iter().position(|&v| !thick_ok(v)) {
                    return Err(bad("thickness", Some(i), format!("{}", t[i])));
                }
            }
            None => {
                if !thick_ok(self.default_thickness) {
                    return Err(bad(
                        "default thickness",
                        None,
                        format!("{}", self.default_thickness),
                    ));
                }
            }
        }
        match &self.transparency {
            Some(t) => {
                if let Some(i) = t.iter().position(|v| !v.is_finite()) {
                    return Err(bad("transparency", Some(i), format!("{}", t[i])));
                }
            }
            None => {
                if !self.default_transparency.is_finite() {
                    return Err(bad(
                        "default transparency",
                        None,
                        format!("{}", self.default_transparency),
                    ));
                }
            }
        }
        match &self.colors {
            Some(c) => {
                if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                    return Err(bad("colors", Some(i), format!("{}", c[i])));
                }
            }
            None => {
                if !self.default_color.is_finite() {
                    return Err(bad(
                        "default color",
                        None,
                        format!("{}", self.default_color),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Serializes to `.hair` bytes; the flags follow which arrays are `Some`. Errors when the
    /// arrays' lengths disagree with the counts.
    pub fn encode(&self) -> Result<Vec<u8>, HairFileError> {
        let un = |m: String| -> HairFileError { HairFileErrorKind::Unencodable(m).into() };
        let n = self.points.len();
        let points =
            u32::try_from(n).map_err(|_| un(format!("{n} points exceed the u32 count")))?;
        let expect = match &self.segments {
            Some(s) => {
                if s.len() != self.hair_count as usize {
                    return Err(un(format!(
                        "{} segment counts for {} hairs",
                        s.len(),
                        self.hair_count
                    )));
                }
                s.iter().map(|&v| u64::from(v) + 1).sum::<u64>()
            }
            None => u64::from(self.hair_count) * (u64::from(self.default_segments) + 1),
        };
        if expect != n as u64 {
            return Err(un(format!(
                "the hairs need {expect} points but there are {n}"
            )));
        }
        for (name, l) in [
            ("thickness", self.thickness.as_ref().map(Vec::len)),
            ("transparency", self.transparency.as_ref().map(Vec::len)),
            ("colors", self.colors.as_ref().map(Vec::len)),
        ] {
            if let Some(l) = l {
                if l != n {
                    return Err(un(format!("{l} {name} values for {n} points")));
                }
            }
        }
        let mut flags = HAS_POINTS;
        flags |= if self.segments.is_some() {
            HAS_SEGMENTS
        } else {
            0
        };
        flags |= if self.thickness.is_some() {
            HAS_THICKNESS
        } else {
            0
        };
        flags |= if self.transparency.is_some() {
            HAS_TRANSPARENCY
        } else {
            0
        };
        flags |= if self.colors.is_some() { HAS_COLORS } else { 0 };
        let mut out = Vec::with_capacity(HEADER_BYTES + self.hair_count as usize * 2 + n * 32);
        out.extend_from_slice(b"HAIR");
        for v in [self.hair_count, points, flags, self.default_segments] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in [
            self.default_thickness,
            self.default_transparency,
            self.default_color.x,
            self.default_color.y,
            self.default_color.z,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let mut info = [0u8; INFO_BYTES];
        let mut cut = self.info.len().min(INFO_BYTES - 1);
        while !self.info.is_char_boundary(cut) {
            cut -= 1;
        }
        info[..cut].copy_from_slice(&self.info.as_bytes()[..cut]);
        out.extend_from_slice(&info);
        if let Some(s) = &self.segments {
            for v in s {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        let put3 = |out: &mut Vec<u8>, v: &[Vec3]| {
            for p in v {
                for c in p.to_array() {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        };
        put3(&mut out, &self.points);
        for a in [&self.thickness, &self.transparency].into_iter().flatten() {
            for v in a {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        if let Some(c) = &self.colors {
            put3(&mut out, c);
        }
        Ok(out)
    }

    /// Converts to a strand set: radius = thickness / 2 (the default thickness when the array
    /// is absent), colors only when the file stores them, root UVs by [`root_uv_about_origin`].
    pub fn to_strands(&self) -> Result<StrandSet, HairFileError> {
        let offsets64 = self.point_offsets();
        for h in 0..self.hair_count as usize {
            let pts = (offsets64[h + 1] - offsets64[h]) as usize;
            if pts < 2 {
                return Err(HairFileErrorKind::HairTooShort {
                    hair: h,
                    points: pts,
                }
                .into());
            }
        }
        // Counts fit u32: the point count came from a u32 header field.
        let offsets: Vec<u32> = offsets64.iter().map(|&o| o as u32).collect();
        let radii = match &self.thickness {
            Some(t) => t.iter().map(|&d| d * 0.5).collect(),
            None => vec![self.default_thickness * 0.5; self.points.len()],
        };
        let root_uv: Vec<Vec2> = offsets[..offsets.len() - 1]
            .iter()
            .map(|&o| root_uv_about_origin(self.points[o as usize]))
            .collect();
        Ok(StrandSet {
            points: self.points.clone(),
            radii,
            colors: self.colors.clone(),
            offsets,
            root_uv,
        })
    }

    /// Builds the file for a strand set: thickness = 2 × radius, colors when the set has them,
    /// the segments array only when strands differ in length (else the default segment count).
    pub fn from_strands(s: &StrandSet, info: &str) -> Result<HairFile, HairFileError> {
        let un = |m: String| -> HairFileError { HairFileErrorKind::Unencodable(m).into() };
        s.validate().map_err(un)?;
        let count = s.strand_count();
        let hair_count = u32::try_from(count)
            .map_err(|_| un(format!("{count} strands exceed the u32 count")))?;
        let mut segs = Vec::with_capacity(count);
        for i in 0..count {
            let n = s.strand(i).len();
            let seg = u16::try_from(n - 1).map_err(|_| {
                un(format!(
                    "strand {i} has {n} points; .hair stores at most 65536 per hair"
                ))
            })?;
            segs.push(seg);
        }
        let uniform = segs.first().is_some_and(|&f| segs.iter().all(|&v| v == f));
        let (segments, default_segments) = if uniform {
            (None, u32::from(segs[0]))
        } else {
            (Some(segs), 0)
        };
        Ok(HairFile {
            hair_count,
            default_segments,
            default_thickness: s.radii.first().map_or(0.0, |r| r * 2.0),
            default_transparency: 0.0,
            default_color: Vec3::ONE,
            info: info.to_string(),
            segments,
            points: s.points.clone(),
            thickness: Some(s.radii.iter().map(|r| r * 2.0).collect()),
            transparency: None,
            colors: s.colors.clone(),
        })
    }

    /// Bytes this file takes on disk.
    pub fn byte_len(&self) -> u64 {
        let n = self.points.len() as u64;
        HEADER_BYTES as u64
            + self.segments.as_ref().map_or(0, |s| s.len() as u64 * 2)
            + n * 12
            + self.thickness.as_ref().map_or(0, |_| n * 4)
            + self.transparency.as_ref().map_or(0, |_| n * 4)
            + self.colors.as_ref().map_or(0, |_| n * 12)
    }
}

/// Parses `.hair` bytes into a strand set (see [`HairFile::parse`] and [`HairFile::to_strands`]).
pub fn read(bytes: &[u8]) -> Result<StrandSet, HairFileError> {
    HairFile::parse(bytes)?.to_strands()
}

/// Encodes a strand set as `.hair` bytes with the info string `"tress"`.
pub fn write(s: &StrandSet) -> Result<Vec<u8>, HairFileError> {
    HairFile::from_strands(s, "tress")?.encode()
}

/// Reads and parses a `.hair` file; errors name the path.
pub fn read_hair_file(path: &Path) -> Result<HairFile, HairFileError> {
    // Bounded: a device such as /dev/zero or a file over `limits::HAIR_BYTES` is refused
    // before anything is allocated.
    let bytes = tress_io::read_bounded(path, tress_io::limits::HAIR_BYTES)
        .map_err(|e| HairFileError::from(HairFileErrorKind::Io(e.to_string())).at(path))?;
    HairFile::parse(&bytes).map_err(|e| e.at(path))
}

/// Reads a `.hair` file into a strand set; errors name the path.
pub fn read_file(path: &Path) -> Result<StrandSet, HairFileError> {
    read_hair_file(path)?.to_strands().map_err(|e| e.at(path))
}

/// Writes `bytes` to `path` atomically (see `tress_io::write_atomic`: a synced temporary
/// sibling renamed into place, the directory synced), so a crash never leaves a half-written
/// file there.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    tress_io::write_atomic(path, bytes)
}

/// Writes a strand set as a `.hair` file atomically (see [`write_bytes_atomic`]).
pub fn write_file_atomic(path: &Path, s: &StrandSet) -> std::io::Result<()> {
    let bytes = write(s)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
    write_bytes_atomic(path, &bytes)
}

fn range_of(v: impl Iterator<Item = f32>) -> Option<(f32, f32)> {
    v.fold(None, |acc, x| match acc {
        None => Some((x, x)),
        Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
    })
}

/// The summary `tress hair info` prints for a file already read: `strands` from [`read`] and
/// the same `bytes` (see [`describe_hair`]; falls back to the strand set's counts and bounds if
/// the bytes do not parse).
pub fn describe(strands: &StrandSet, bytes: &[u8]) -> String {
    match HairFile::parse(bytes) {
        Ok(f) => describe_hair(&f),
        Err(e) => {
            let (lo, hi) = strands.bounds();
            format!(
                "hairs:        {}\npoints:       {}\nbounds:       {lo} .. {hi}\n(header unreadable: {e})\n",
                strands.strand_count(),
                strands.point_count()
            )
        }
    }
}

/// A human-readable summary of a parsed file: counts, size, arrays present (defaults for the
/// absent ones), bounds, segments per hair, thickness / transparency / color ranges, info text.
pub fn describe_hair(file: &HairFile) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let n = file.points.len();
    let _ = writeln!(s, "hairs:        {}", file.hair_count);
    let _ = writeln!(s, "points:       {n}");
    let _ = writeln!(s, "size:         {} bytes", file.byte_len());
    let mut present = vec!["points"];
    let mut absent = Vec::new();
    match &file.segments {
        Some(_) => present.insert(0, "segments"),
        None => absent.push(format!("segments (default {})", file.default_segments)),
    }
    match &file.thickness {
        Some(_) => present.push("thickness"),
        None => absent.push(format!("thickness (default {})", file.default_thickness)),
    }
    match &file.transparency {
        Some(_) => present.push("transparency"),
        None => absent.push(format!(
            "transparency (default {})",
            file.default_transparency
        )),
    }
    match &file.colors {
        Some(_) => present.push("colors"),
        None => absent.push(format!(
            "colors (default {} {} {})",
            file.default_color.x, file.default_color.y, file.default_color.z
        )),
    }
    let _ = writeln!(s, "arrays:       {}", present.join(", "));
    if !absent.is_empty() {
        let _ = writeln!(s, "absent:       {}", absent.join(", "));
    }
    let (lo, hi) = bounds_of(&file.points);
    let _ =
        writeln!(
        s,
        "bounds:       ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4})  size ({:.4}, {:.4}, {:.4})",
        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z, hi.x - lo.x, hi.y - lo.y, hi.z - lo.z
    );
    let seg = match &file.segments {
        Some(v) => range_of(v.iter().map(|&x| f32::from(x))),
        None => (file.hair_count > 0)
            .then_some((file.default_segments as f32, file.default_segments as f32)),
    };
    if let Some((a, b)) = seg {
        let mean = if file.hair_count > 0 {
            n.saturating_sub(file.hair_count as usize) as f64 / f64::from(file.hair_count)
        } else {
            0.0
        };
        let _ = writeln!(s, "segments:     min {a}, max {b}, mean {mean:.2} per hair");
    }
    if let Some((a, b)) = file
        .thickness
        .as_ref()
        .and_then(|t| range_of(t.iter().copied()))
    {
        let _ = writeln!(s, "thickness:    {a} .. {b}");
    }
    if let Some((a, b)) = file
        .transparency
        .as_ref()
        .and_then(|t| range_of(t.iter().copied()))
    {
        let _ = writeln!(s, "transparency: {a} .. {b}");
    }
    if let Some(c) = &file.colors {
        let lo = c.iter().fold(Vec3::splat(f32::INFINITY), |a, &b| a.min(b));
        let hi = c
            .iter()
            .fold(Vec3::splat(f32::NEG_INFINITY), |a, &b| a.max(b));
        let _ = writeln!(
            s,
            "colors:       ({}, {}, {}) .. ({}, {}, {})",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        );
    }
    let _ = writeln!(s, "info:         {:?}", file.info);
    s
}

/// Reads a `.hair` file and describes it (see [`describe_hair`]).
pub fn describe_file(path: &Path) -> Result<String, HairFileError> {
    let f = read_hair_file(path)?;
    Ok(format!(
        "file:         {}\n{}",
        path.display(),
        describe_hair(&f)
    ))
}
