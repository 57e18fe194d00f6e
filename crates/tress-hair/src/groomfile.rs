//! Groom files of every format tress reads, behind one door: the format chosen by content and
//! extension, one [`GroomFile`] with the same summary fields for each, and conversion.
//!
//! | format | extension | signature | read | write |
//! |---|---|---|---|---|
//! | Cem Yuksel `.hair` | `.hair` | `HAIR` | yes | yes |
//! | USC-HairSalon | `.data` | none (size must match its counts) | yes | yes |
//! | USD text | `.usda` | `#usda` | yes | yes |
//! | USD crate | `.usdc`, `.usd` | `PXR-USDC` | yes | no |
//! | USD zip package | `.usdz` | `PK\x03\x04` | yes | no |
//!
//! The signature wins over the extension (a `.usd` file may be text or crate); a file with no
//! signature is read as `.data` when its extension says so.

use crate::hairfile::{self, HairFile};
use crate::strands::{bounds_of, StrandSet};
use crate::{usc, usd};
use std::fmt::Write as _;
use std::path::Path;

/// The largest groom file read into memory (4 GiB; USD files have their own, smaller limit).
pub const MAX_GROOM_BYTES: u64 = 1 << 32;

/// A groom file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroomFormat {
    /// Cem Yuksel's `.hair`.
    Hair,
    /// USC-HairSalon `.data`.
    UscData,
    /// USD text (`.usda`).
    Usda,
    /// USD binary crate (`.usdc`).
    Usdc,
    /// USD zip package (`.usdz`).
    Usdz,
}

impl GroomFormat {
    /// The name `tress hair info` prints.
    pub fn name(self) -> &'static str {
        match self {
            GroomFormat::Hair => "Cem Yuksel .hair",
            GroomFormat::UscData => "USC-HairSalon .data",
            GroomFormat::Usda => "USD text (.usda)",
            GroomFormat::Usdc => "USD crate (.usdc)",
            GroomFormat::Usdz => "USD package (.usdz)",
        }
    }

    /// The format an extension names for writing (`hair`, `data`, `usda`), if tress writes it.
    pub fn for_writing(path: &Path) -> Result<GroomFormat, String> {
        match ext(path).as_deref() {
            Some("hair") => Ok(GroomFormat::Hair),
            Some("data") => Ok(GroomFormat::UscData),
            Some("usda") => Ok(GroomFormat::Usda),
            Some(e @ ("usdc" | "usdz" | "usd")) => Err(format!(
                "tress writes USD as .usda text only, not .{e} (convert with usdcat if needed)"
            )),
            _ => Err("unknown output extension: expected .hair, .data or .usda".into()),
        }
    }
}

fn ext(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
}

/// The format of a file from its first bytes and its name.
pub fn detect(path: &Path, head: &[u8]) -> Result<GroomFormat, String> {
    if head.starts_with(b"HAIR") {
        return Ok(GroomFormat::Hair);
    }
    if head.starts_with(b"#usda") {
        return Ok(GroomFormat::Usda);
    }
    if head.starts_with(b"PXR-USDC") {
        return Ok(GroomFormat::Usdc);
    }
    if head.starts_with(b"PK\x03\x04") {
        return Ok(GroomFormat::Usdz);
    }
    match ext(path).as_deref() {
        Some("data") => Ok(GroomFormat::UscData),
        Some(e @ ("hair" | "usda" | "usdc" | "usdz" | "usd")) => Err(format!(
            "the extension says .{e} but the content has no {e} signature (first bytes {})",
            hex(head)
        )),
        Some(e @ ("abc" | "ply" | "obj" | "fbx")) => Err(format!(
            ".{e} grooms are not supported: convert to USD BasisCurves (.usda/.usdc/.usdz), .hair or .data"
        )),
        _ => Err(format!(
            "unknown groom format (first bytes {}): tress reads .hair, .data, .usda, .usdc and .usdz",
            hex(head)
        )),
    }
}

fn hex(b: &[u8]) -> String {
    b.iter()
        .take(8)
        .map(|x| format!("{x:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A groom read from a file, with what `tress hair info` reports about its source.
#[derive(Clone, Debug, PartialEq)]
pub struct GroomFile {
    /// The format it was read as.
    pub format: GroomFormat,
    /// The strands, y-up, in the source's unit.
    pub strands: StrandSet,
    /// The source's up axis (`"Y"` or `"Z"`; formats with no such field say `"Y"`).
    pub up_axis: &'static str,
    /// Metres per unit of the coordinates, when the format says.
    pub meters_per_unit: Option<f64>,
    /// How the units were found (`"metersPerUnit 0.01"`, `"metres (the database's convention)"`, ...).
    pub units: String,
    /// The arrays the file stores, with USD interpolations where they apply.
    pub arrays: Vec<String>,
    /// Format-specific lines for the summary (USD prims, `.hair` info string, skipped strands).
    pub notes: Vec<String>,
}

/// Reads a groom file of any supported format (`prim`: for USD, read only the `BasisCurves` at
/// or under this prim path). Errors name the file.
pub fn read_groom(path: &Path, prim: Option<&str>) -> Result<GroomFile, String> {
    let at = |e: String| format!("{}: {e}", path.display());
    // Devices, FIFOs and oversized files are refused before anything is read.
    tress_io::check_regular(path, MAX_GROOM_BYTES).map_err(|e| at(e.to_string()))?;
    let mut head = [0u8; 8];
    let n = {
        use std::io::Read;
        let mut f = std::fs::File::open(path).map_err(|e| at(format!("cannot read: {e}")))?;
        let mut n = 0;
        while n < head.len() {
            match f.read(&mut head[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) => return Err(at(format!("cannot read: {e}"))),
            }
        }
        n
    };
    if n == 0 {
        return Err(at("the file is empty (0 bytes)".into()));
    }
    let format = detect(path, &head[..n]).map_err(at)?;
    if prim.is_some()
        && !matches!(
            format,
            GroomFormat::Usda | GroomFormat::Usdc | GroomFormat::Usdz
        )
    {
        return Err(at(format!(
            "--prim applies to USD files, not to a {} file",
            format.name()
        )));
    }
    match format {
        GroomFormat::Hair => {
            let f = hairfile::read_hair_file(path).map_err(|e| e.to_string())?;
            let strands = f.to_strands().map_err(|e| at(e.to_string()))?;
            Ok(from_hair(&f, strands))
        }
        GroomFormat::UscData => {
            let bytes =
                tress_io::read_bounded(path, MAX_GROOM_BYTES).map_err(|e| at(e.to_string()))?;
            let d = usc::parse(&bytes).map_err(at)?;
            let mut notes = Vec::new();
            if d.skipped > 0 {
                notes.push(format!(
                    "skipped:      {} of {} strands with fewer than 2 points (empty roots)",
                    d.skipped, d.declared
                ));
            }
            notes.push(format!(
                "radius:       {} (the format stores no widths)",
                usc::DEFAULT_RADIUS_M
            ));
            Ok(GroomFile {
                format,
                strands: d.strands,
                up_axis: "Y",
                meters_per_unit: Some(1.0),
                units: "metres (the database's convention; the format stores no units)".into(),
                arrays: vec!["points".into()],
                notes,
            })
        }
        GroomFormat::Usda | GroomFormat::Usdc | GroomFormat::Usdz => {
            let g = usd::read_usd(path, prim).map_err(at)?;
            let mut arrays: Vec<String> = Vec::new();
            for p in &g.prims {
                for a in &p.arrays {
                    let name = a.split(' ').next().unwrap_or(a).to_string();
                    if !arrays.iter().any(|x| x.split(' ').next() == Some(&name)) {
                        arrays.push(if name == "points" { name } else { a.clone() });
                    }
                }
            }
            let notes = g
                .prims
                .iter()
                .map(|p| format!("prim:         {}", usd::describe_prim(p)))
                .collect();
            Ok(GroomFile {
                format,
                strands: g.strands,
                up_axis: match g.up_axis {
                    usd::UpAxis::Y => "Y",
                    usd::UpAxis::Z => "Z (turned to y-up: (x, y, z) -> (x, z, -y))",
                },
                meters_per_unit: Some(g.meters_per_unit),
                units: format!("metersPerUnit {}", g.meters_per_unit),
                arrays,
                notes,
            })
        }
    }
}

fn from_hair(f: &HairFile, strands: StrandSet) -> GroomFile {
    let mut arrays = Vec::new();
    if f.segments.is_some() {
        arrays.push("segments".to_string());
    }
    arrays.push("points".to_string());
    let mut notes = Vec::new();
    for (present, name, default) in [
        (
            f.thickness.is_some(),
            "thickness",
            format!("{}", f.default_thickness),
        ),
        (
            f.transparency.is_some(),
            "transparency",
            format!("{}", f.default_transparency),
        ),
        (
            f.colors.is_some(),
            "colors",
            format!(
                "{} {} {}",
                f.default_color.x, f.default_color.y, f.default_color.z
            ),
        ),
    ] {
        if present {
            arrays.push(name.to_string());
        } else {
            notes.push(format!("absent:       {name} (default {default})"));
        }
    }
    // The rest of the .hair summary (size, segments, ranges, info) as before.
    for line in hairfile::describe_hair(f).lines() {
        let key = line.split(':').next().unwrap_or("");
        if !matches!(key, "hairs" | "points" | "arrays" | "absent" | "bounds") {
            notes.push(line.to_string());
        }
    }
    GroomFile {
        format: GroomFormat::Hair,
        strands,
        up_axis: "Y",
        meters_per_unit: None,
        units: "not stored in the format".into(),
        arrays,
        notes,
    }
}

/// The summary `tress hair info` prints, the same fields for every format: `file:`, `format:`,
/// `hairs:`, `points:`, `bounds:` (y-up, after conversion), `arrays:`, `up axis:`, `units:`,
/// then the format's own lines.
pub fn describe(path: &Path, g: &GroomFile) -> String {
    let mut s = String::new();
    let st = &g.strands;
    let _ = writeln!(s, "file:         {}", path.display());
    let _ = writeln!(s, "format:       {}", g.format.name());
    let _ = writeln!(s, "hairs:        {}", st.strand_count());
    let _ = writeln!(s, "points:       {}", st.point_count());
    let (lo, hi) = bounds_of(&st.points);
    let _ = writeln!(
        s,
        "bounds:       ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4})  size ({:.4}, {:.4}, {:.4})",
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        hi.x - lo.x,
        hi.y - lo.y,
        hi.z - lo.z
    );
    let _ = writeln!(s, "arrays:       {}", g.arrays.join(", "));
    let _ = writeln!(s, "up axis:      {}", g.up_axis);
    let _ = writeln!(s, "units:        {}", g.units);
    for n in &g.notes {
        let _ = writeln!(s, "{n}");
    }
    s
}

/// Writes strands to `path` atomically in the format its extension names (`.hair`, `.data`,
/// `.usda`; `meters_per_unit` goes into the `.usda` header).
pub fn write_groom(path: &Path, s: &StrandSet, meters_per_unit: f64) -> Result<(), String> {
    let at = |e: String| format!("{}: {e}", path.display());
    let bytes = match GroomFormat::for_writing(path).map_err(at)? {
        GroomFormat::Hair => hairfile::write(s).map_err(|e| at(e.to_string()))?,
        GroomFormat::UscData => usc::encode(s).map_err(at)?,
        _ => usd::encode_usda(s, meters_per_unit)
            .map_err(at)?
            .into_bytes(),
    };
    hairfile::write_bytes_atomic(path, &bytes).map_err(|e| at(format!("cannot write: {e}")))
}
