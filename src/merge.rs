//! `tress merge`: joins the horizontal bands of one render (`tress render --tile K/N`) into
//! the whole image, the same file rendering it whole writes.

use crate::error::{CliError, CliResult};
use crate::render::substitute_frame;
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `tress merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// The band EXRs (any order).
    #[arg(required = true, value_name = "TILE.exr")]
    pub tiles: Vec<PathBuf>,
    /// Put this frame number into the `#` runs (or `%04d`) of the tile and output names.
    #[arg(long, value_name = "F")]
    pub frame: Option<u32>,
    /// The whole image, .exr.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Runs `tress merge`: every tile is read and checked (one render, bands that cover the image
/// once) before the output is written.
pub fn run(a: &MergeArgs) -> CliResult {
    let name = |p: &Path| match a.frame {
        Some(f) => substitute_frame(p, f),
        None => p.to_path_buf(),
    };
    let output = name(&a.output);
    if !output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
    {
        return Err(CliError::new(format!(
            "{}: the merged image must end in .exr",
            output.display()
        )));
    }
    let inputs: Vec<PathBuf> = a.tiles.iter().map(|t| name(t)).collect();
    crate::error::refuse_output_over_input(&output, inputs.iter().map(|p| ("band", p.as_path())))?;
    let mut tiles = Vec::with_capacity(a.tiles.len());
    for t in &a.tiles {
        let path = name(t);
        let (aovs, info) =
            tress_render::read_exr(&path).map_err(|e| CliError::new(format!("merge: {e}")))?;
        tiles.push((path, aovs, info));
    }
    let (first_path, _, first) = &tiles[0];
    for (path, _, info) in &tiles[1..] {
        if info.settings_hash != first.settings_hash || info.full_size != first.full_size {
            return Err(CliError::new(format!(
                "merge: {} and {} are tiles of different renders (settings hash {} vs {})",
                first_path.display(),
                path.display(),
                first.settings_hash,
                info.settings_hash
            )));
        }
    }
    let full_height = first.full_size.1;
    tiles.sort_by_key(|(_, aovs, info)| (info.y0, aovs.height));
    let mut next = 0u32;
    let mut prev: Option<&Path> = None;
    for (path, aovs, info) in &tiles {
        let (y0, y1) = (info.y0, info.y0 + aovs.height);
        if y0 < next {
            return Err(CliError::new(format!(
                "merge: {} (rows {y0}..{y1}) overlaps {} (rows up to {next})",
                path.display(),
                prev.map(|p| p.display().to_string()).unwrap_or_default()
            )));
        }
        if y0 > next {
            return Err(CliError::new(format!(
                "merge: rows {next}..{y0} of the {full_height} are missing (no tile holds them)"
            )));
        }
        next = y1;
        prev = Some(path);
    }
    if next != full_height {
        return Err(CliError::new(format!(
            "merge: rows {next}..{full_height} of the {full_height} are missing (no tile holds them)"
        )));
    }
    let bands: Vec<tress_render::Aovs> = tiles.iter().map(|(_, a, _)| a.clone()).collect();
    let whole = tress_render::Aovs::stack(&bands).expect("checked: bands of one width");
    let info = tress_render::ExrInfo {
        tile: None,
        y0: 0,
        ..tiles[0].2.clone()
    };
    tress_render::write_exr_atomic(&output, &whole, &info)
        .map_err(|e| CliError::new(format!("{}: cannot write: {e}", output.display())))
}
