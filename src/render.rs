//! `tress render`: a material graph on hair, to PNG (sRGB) or multi-layer EXR (linear).

use crate::error::{read_text, CliError, CliResult};
use crate::eval::compile_graph;
use crate::hair::StyleArg;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use tress_hair::{hairfile, GroomParams, StrandSet};
use tress_render::{RenderSettings, Scene};

/// Options of `tress render`.
#[derive(Args)]
pub struct RenderArgs {
    /// The material graph.
    pub graph: PathBuf,
    /// `head` or `ball` (procedural), or a .hair file.
    #[arg(long, default_value = "head")]
    pub hair: String,
    /// Style of a procedural groom.
    #[arg(long, value_enum)]
    pub style: Option<StyleArg>,
    /// Strand count of a procedural groom.
    #[arg(long)]
    pub strands: Option<usize>,
    /// Light preset: key, rim, back, three_point, studio.
    #[arg(long)]
    pub lights: Option<String>,
    /// Turn camera and lights together about the vertical, degrees (default: 150 for the
    /// procedural head, so the hair rather than the face is seen; 0 otherwise).
    #[arg(long = "orbit", value_name = "DEG", allow_negative_numbers = true)]
    pub orbit_deg: Option<f32>,
    /// A scene file (camera, lights, background, head; see crates/tress-render/SCENE.md).
    #[arg(long, value_name = "SCENE.json")]
    pub scene: Option<PathBuf>,
    /// Image size, WxH.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Sub-pixel samples per pixel.
    #[arg(long, default_value_t = 4)]
    pub samples: u32,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Seed of the groom and the sample pattern.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Exposure in stops (PNG only; EXR stays linear).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Render FRAMES frames orbiting the camera a full turn; files get a _NNNN suffix.
    #[arg(long, value_name = "FRAMES")]
    pub turntable: Option<u32>,
    /// Also write every AOV (PNG: one file per AOV, OUT.<aov>.png; EXR: always all layers).
    #[arg(long)]
    pub aovs: bool,
    /// Output file, .png or .exr.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// The procedural head's default view: from behind and to the side, where the hair is.
const DEFAULT_HEAD_ORBIT_DEG: f32 = 150.0;

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WxH (e.g. 512x512)"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("`{w}` is not a width"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("`{h}` is not a height"))?;
    if w == 0 || h == 0 {
        return Err(format!("`{s}`: width and height must be ≥ 1"));
    }
    Ok((w, h))
}

enum Format {
    Png,
    Exr,
}

fn output_format(path: &Path) -> CliResult<Format> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("exr") => Ok(Format::Exr),
        _ => Err(CliError::new(format!(
            "{}: the output must end in .png or .exr",
            path.display()
        ))),
    }
}

/// The hair to render and the head occluder that goes with it.
pub fn load_hair(
    hair: &str,
    style: Option<StyleArg>,
    strands: Option<usize>,
    seed: u64,
) -> CliResult<(StrandSet, Option<tress_hair::Ellipsoid>)> {
    let procedural = |mut p: GroomParams| {
        if let Some(s) = style {
            p.style = s.into();
        }
        if let Some(n) = strands {
            p.strands = n;
        }
        p.seed = seed;
        p
    };
    let params = match hair {
        "head" => procedural(GroomParams::head()),
        "ball" => procedural(GroomParams::ball()),
        file => {
            if style.is_some() || strands.is_some() {
                return Err(CliError::new(
                    "--style and --strands apply to procedural hair (head, ball), not to a .hair file",
                ));
            }
            let strands = hairfile::read_file(Path::new(file))
                .map_err(|e| CliError::new(format!("{file}: {e}")))?;
            return Ok((strands, None));
        }
    };
    if params.strands == 0 {
        return Err(CliError::new("--strands must be ≥ 1"));
    }
    params
        .validate()
        .map_err(|e| CliError::new(format!("hair: {e}")))?;
    let groom = tress_hair::generate(&params);
    Ok((groom.strands, groom.head))
}

/// Builds the scene: a scene file, or a framed default; `--lights` replaces its lights.
pub fn build_scene(
    scene_file: Option<&Path>,
    lights: Option<&str>,
    strands: &StrandSet,
    head: Option<tress_hair::Ellipsoid>,
) -> CliResult<Scene> {
    let bounds = tress_render::framing_bounds(strands, head.as_ref());
    let mut scene = match scene_file {
        Some(path) => {
            Scene::from_json(&read_text(path)?, &path.display().to_string(), bounds, head)
                .map_err(|e| CliError::new(e.to_string()))?
        }
        None => Scene::framed(bounds, "three_point", head).expect("three_point is a preset"),
    };
    if let Some(name) = lights {
        scene.lights = tress_render::light_preset(name, bounds).ok_or_else(|| {
            CliError::new(format!(
                "--lights {name}: unknown preset (expected one of {})",
                tress_render::LIGHT_PRESETS.join(", ")
            ))
        })?;
    }
    Ok(scene)
}

fn frame_path(base: &Path, frame: Option<u32>, aov: Option<&str>) -> PathBuf {
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = base
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut name = stem;
    if let Some(f) = frame {
        name.push_str(&format!("_{f:04}"));
    }
    if let Some(a) = aov {
        name.push('.');
        name.push_str(a);
    }
    name.push('.');
    name.push_str(&ext);
    base.with_file_name(name)
}

/// Runs `tress render`.
pub fn run(a: &RenderArgs) -> CliResult {
    let format = output_format(&a.output)?;
    if let Some(0) = a.turntable {
        return Err(CliError::new("--turntable needs at least 1 frame"));
    }
    let material = compile_graph(&a.graph)?;
    let (strands, head) = load_hair(&a.hair, a.style, a.strands, a.seed)?;
    let mut scene = build_scene(a.scene.as_deref(), a.lights.as_deref(), &strands, head)?;
    let default_orbit = if a.hair == "head" && a.scene.is_none() {
        DEFAULT_HEAD_ORBIT_DEG
    } else {
        0.0
    };
    let orbit = a.orbit_deg.unwrap_or(default_orbit);
    if !orbit.is_finite() {
        return Err(CliError::new(format!(
            "--orbit {orbit}: must be a finite angle"
        )));
    }
    if orbit != 0.0 {
        scene = scene.orbit_rig(orbit);
    }
    let settings = RenderSettings {
        width: a.size.0,
        height: a.size.1,
        samples: a.samples,
        threads: a.threads,
        seed: a.seed,
        exposure: a.exposure,
    };
    settings
        .validate()
        .map_err(|e| CliError::new(e.to_string()))?;
    let frames = a.turntable.unwrap_or(1);
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(u64::from(frames) * 1000);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent:>3}% {elapsed}/{eta}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        bar.set_message(format!("rendering {}", a.graph.display()));
        Some(bar)
    } else {
        None
    };
    let cancel = AtomicBool::new(false);
    for frame in 0..frames {
        let mut frame_scene = scene.clone();
        if a.turntable.is_some() {
            frame_scene.camera = scene.camera.orbit(360.0 * frame as f32 / frames as f32);
        }
        let base = u64::from(frame) * 1000;
        let progress = |f: f32| {
            if let Some(b) = &bar {
                b.set_position(base + (f.clamp(0.0, 1.0) * 1000.0) as u64);
            }
        };
        let aovs = tress_render::render(
            &frame_scene,
            &strands,
            &material,
            &settings,
            &progress,
            &cancel,
        )
        .map_err(|e| CliError::new(format!("render: {e}")))?;
        let frame_tag = a.turntable.map(|_| frame);
        let write_err = |p: &Path, e: tress_render::OutputError| {
            CliError::new(format!("{}: cannot write: {e}", p.display()))
        };
        match format {
            Format::Exr => {
                let p = frame_path(&a.output, frame_tag, None);
                tress_render::write_exr_atomic(&p, &aovs).map_err(|e| write_err(&p, e))?;
            }
            Format::Png => {
                let p = frame_path(&a.output, frame_tag, None);
                tress_render::write_png_atomic(&p, &aovs, "beauty", a.exposure)
                    .map_err(|e| write_err(&p, e))?;
                if a.aovs {
                    for name in tress_render::AOV_NAMES.iter().filter(|n| **n != "beauty") {
                        let p = frame_path(&a.output, frame_tag, Some(name));
                        tress_render::write_png_atomic(&p, &aovs, name, a.exposure)
                            .map_err(|e| write_err(&p, e))?;
                    }
                }
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_refuse_nonsense() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert!(parse_size("640").is_err());
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("ax10").is_err());
    }

    #[test]
    fn frame_and_aov_names() {
        let p = Path::new("out/shot.png");
        assert_eq!(frame_path(p, None, None), Path::new("out/shot.png"));
        assert_eq!(
            frame_path(p, Some(3), Some("tt")),
            Path::new("out/shot_0003.tt.png")
        );
    }
}
