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
    /// Render a turntable of FRAMES frames (a full turn), numbered from --first-frame; the
    /// files are named by the `#` run (or `%04d`) of -o, or get `.FFFF` before the extension.
    #[arg(long, value_name = "FRAMES")]
    pub turntable: Option<u32>,
    /// Number of the first frame of the sequence.
    #[arg(long, value_name = "F", default_value_t = DEFAULT_FIRST_FRAME)]
    pub first_frame: u32,
    /// What a turntable turns: `object` (camera and lights orbit together: the groom turns in
    /// fixed lighting) or `lights` (the lights orbit a fixed camera and groom).
    #[arg(long, value_enum, default_value = "object")]
    pub turntable_mode: TurntableMode,
    /// Render only these frames of the sequence: `A-B`, `A-B,C`, `C` (each byte-identical to
    /// the same frame of the whole sequence).
    #[arg(long, value_name = "A-B,C", value_parser = parse_frames)]
    pub frames: Option<FrameList>,
    /// Render only horizontal band K of N (1-based, top first) into an EXR whose data window
    /// is that band; `tress merge` joins the bands.
    #[arg(long, value_name = "K/N", value_parser = parse_tile)]
    pub tile: Option<TileArg>,
    /// No progress output (a progress bar is shown only on a terminal anyway).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Refuse to run past this much memory (e.g. 16G; default: the machine's memory).
    #[arg(long, value_name = "SIZE", value_parser = crate::memory::parse_memory)]
    pub max_memory: Option<u64>,
    /// Also write every AOV (PNG: one file per AOV, OUT.<aov>.png; EXR: always all layers).
    #[arg(long)]
    pub aovs: bool,
    /// Output file, .png or .exr; `#` runs (`shot.####.exr`) or `%04d` take the frame number.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Pipelines number frames from 1001 (frames before it are left for handles and pre-roll).
pub const DEFAULT_FIRST_FRAME: u32 = 1001;

/// What a turntable turns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TurntableMode {
    /// Camera and lights orbit together: the groom turns in fixed lighting (the default: a
    /// look-dev turntable shows the asset from every side under the same studio light, as if
    /// it stood on a turning table).
    Object,
    /// The lights orbit the fixed camera and groom: how the material answers the light's
    /// direction, seen from one side.
    Lights,
}

/// A `--frames` list: inclusive ranges of frame numbers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameList(pub Vec<(u32, u32)>);

/// A `--tile K/N`: band K of N, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileArg {
    /// Which band, 1-based from the top.
    pub k: u32,
    /// How many bands.
    pub n: u32,
}

/// Parses `A-B,C,...`.
pub fn parse_frames(s: &str) -> Result<FrameList, String> {
    let num = |t: &str| -> Result<u32, String> {
        t.trim()
            .parse()
            .map_err(|_| format!("`{t}` is not a frame number (expected e.g. 1001-1010,1020)"))
    };
    let mut out = Vec::new();
    for part in s.split(',') {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (num(a)?, num(b)?),
            None => (num(part)?, num(part)?),
        };
        if a > b {
            return Err(format!("`{part}`: the range runs backwards"));
        }
        out.push((a, b));
    }
    Ok(FrameList(out))
}

/// Parses `K/N`.
pub fn parse_tile(s: &str) -> Result<TileArg, String> {
    let bad = || format!("`{s}` is not K/N (band K of N, e.g. 2/4)");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u32 = k.trim().parse().map_err(|_| bad())?;
    let n: u32 = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("`{s}`: K must be in 1..=N and N ≥ 1"));
    }
    Ok(TileArg { k, n })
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

/// The image format of an output path.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
    /// Linear float OpenEXR.
    Exr,
}

/// The format an output path asks for, by its extension.
pub fn output_format(path: &Path) -> CliResult<Format> {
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
            // The error names the file already.
            let strands =
                hairfile::read_file(Path::new(file)).map_err(|e| CliError::new(e.to_string()))?;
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
        Some(path) => Scene::from_json(
            &read_text(path, tress_io::limits::SCENE_BYTES)?,
            &path.display().to_string(),
            bounds,
            head,
        )
        .map_err(|e| CliError::new(e.to_string()))?,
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

/// Where a run of `#` (or a `%0Nd` / `%d`) sits in a file name: (start, end, digits).
fn frame_token(name: &str) -> Option<(usize, usize, usize)> {
    if let Some(start) = name.find('#') {
        let len = name[start..].bytes().take_while(|&b| b == b'#').count();
        return Some((start, start + len, len));
    }
    let start = name.find('%')?;
    let rest = &name[start + 1..];
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    if !rest[digits.len()..].starts_with('d') {
        return None;
    }
    let width = if digits.is_empty() {
        1
    } else {
        digits.parse().ok()?
    };
    Some((start, start + 1 + digits.len() + 1, width))
}

/// Whether a path's file name holds a frame number pattern (`#` run, `%04d`).
pub fn has_frame_token(path: &Path) -> bool {
    path.file_name()
        .is_some_and(|n| frame_token(&n.to_string_lossy()).is_some())
}

/// The frame number put into a path's pattern (`#` run or `%0Nd`), zero-padded to its width;
/// a path without one is returned unchanged.
pub fn substitute_frame(path: &Path, frame: u32) -> PathBuf {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return path.to_path_buf();
    };
    match frame_token(&name) {
        Some((a, b, width)) => {
            path.with_file_name(format!("{}{frame:0width$}{}", &name[..a], &name[b..]))
        }
        None => path.to_path_buf(),
    }
}

/// `name.ext` → `name<insert>.ext` (the insert goes before the last extension).
pub fn insert_before_extension(path: &Path, insert: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match path.extension() {
        Some(ext) => path.with_file_name(format!("{stem}{insert}.{}", ext.to_string_lossy())),
        None => path.with_file_name(format!("{stem}{insert}")),
    }
}

/// The output pattern of a render: `-o` as given, or for a sequence (a turntable) whose name
/// has no frame pattern, `name.####.ext`.
pub fn sequence_pattern(output: &Path, sequence: bool) -> PathBuf {
    if sequence && !has_frame_token(output) {
        insert_before_extension(output, ".####")
    } else {
        output.to_path_buf()
    }
}

/// The file of `frame` (and of `aov`, for the per-AOV PNGs) for the output pattern `pattern`.
fn frame_path(pattern: &Path, frame: u32, aov: Option<&str>) -> PathBuf {
    let p = substitute_frame(pattern, frame);
    match aov {
        Some(a) => insert_before_extension(&p, &format!(".{a}")),
        None => p,
    }
}

/// FNV-1a, 64 bits: a hash that is the same on every machine and toolchain (the standard
/// library's hasher may change between releases), for the settings hash files carry.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3);
        }
        // A length suffix keeps ("ab", "c") and ("a", "bc") apart.
        for &x in &(b.len() as u64).to_le_bytes() {
            self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn floats(&mut self, v: impl IntoIterator<Item = f32>) {
        let bytes: Vec<u8> = v.into_iter().flat_map(f32::to_le_bytes).collect();
        self.bytes(&bytes);
    }
}

/// Quotes a word for a POSIX shell when it needs it.
pub fn shell_quote(word: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "_-./=:,+@%".contains(c);
    if !word.is_empty() && word.chars().all(safe) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// A checked render, ready to run frame by frame (or to be split into farm tasks).
pub struct Job {
    /// The compiled material.
    pub material: tress_render::CompiledMaterial,
    /// The strands.
    pub strands: StrandSet,
    /// The scene of the first frame (the `--orbit` applied).
    pub scene: Scene,
    /// Image size, samples, threads.
    pub settings: RenderSettings,
    /// PNG or EXR.
    pub format: Format,
    /// Every frame of the sequence (one, without a turntable).
    pub sequence: Vec<u32>,
    /// The frames to render (`--frames`, else the sequence).
    pub frames: Vec<u32>,
    /// The output pattern (see [`sequence_pattern`]).
    pub pattern: PathBuf,
    /// The band to render, its rows.
    pub band: Option<(TileArg, (u32, u32))>,
    /// A large PNG beauty image is rendered in bands of this many rows, so its memory stays
    /// bounded (see [`banded_rows`]).
    pub banded: Option<u32>,
    /// The graph's display name (its file stem if it has none).
    pub graph_name: String,
    /// The `render` arguments that define the image (see [`canonical_args`]).
    pub args: Vec<String>,
    turntable: bool,
    mode: TurntableMode,
    /// The hash of the graph and strands, continued per frame with the scene and settings.
    hash: Fnv,
}

/// The arguments of `tress render` that define the pictures, normalized: the graph, hair,
/// scene, size, samples, seed, sequence and AOV choices, without the output, frame or band
/// selection, threads or progress. Every task of one render shares them.
pub fn canonical_args(a: &RenderArgs) -> Vec<String> {
    let mut v: Vec<String> = vec![
        a.graph.display().to_string(),
        "--hair".into(),
        a.hair.clone(),
    ];
    let mut opt = |k: &str, val: String| {
        v.push(k.into());
        v.push(val);
    };
    if let Some(s) = a.style {
        let name = clap::ValueEnum::to_possible_value(&s).map(|p| p.get_name().to_string());
        opt("--style", name.unwrap_or_default());
    }
    if let Some(n) = a.strands {
        opt("--strands", n.to_string());
    }
    if let Some(m) = a.max_memory {
        opt("--max-memory", m.to_string());
    }
    if let Some(l) = &a.lights {
        opt("--lights", l.clone());
    }
    if let Some(d) = a.orbit_deg {
        opt("--orbit", d.to_string());
    }
    if let Some(s) = &a.scene {
        opt("--scene", s.display().to_string());
    }
    opt("--size", format!("{}x{}", a.size.0, a.size.1));
    opt("--samples", a.samples.to_string());
    opt("--seed", a.seed.to_string());
    if a.exposure != 0.0 {
        opt("--exposure", a.exposure.to_string());
    }
    if let Some(n) = a.turntable {
        opt("--turntable", n.to_string());
        let mode = match a.turntable_mode {
            TurntableMode::Object => "object",
            TurntableMode::Lights => "lights",
        };
        opt("--turntable-mode", mode.into());
    }
    if a.turntable.is_some() || a.first_frame != DEFAULT_FIRST_FRAME {
        opt("--first-frame", a.first_frame.to_string());
    }
    if a.aovs {
        v.push("--aovs".into());
    }
    v
}

/// Checks everything a render needs before any pixel is drawn or file written: the output
/// format, the sequence and `--frames`, the band, the graph, the hair and the scene.
pub fn prepare(a: &RenderArgs) -> CliResult<Job> {
    let format = output_format(&a.output)?;
    if let Some(0) = a.turntable {
        return Err(CliError::new("--turntable needs at least 1 frame"));
    }
    let count = a.turntable.unwrap_or(1);
    let last = a
        .first_frame
        .checked_add(count - 1)
        .ok_or_else(|| CliError::new("--first-frame: the sequence runs past frame 4294967295"))?;
    let sequence: Vec<u32> = (a.first_frame..=last).collect();
    let frames = match &a.frames {
        None => sequence.clone(),
        Some(list) => {
            let mut frames = Vec::new();
            for &(lo, hi) in &list.0 {
                if lo < a.first_frame || hi > last {
                    let asked = if lo == hi {
                        lo.to_string()
                    } else {
                        format!("{lo}-{hi}")
                    };
                    return Err(CliError::new(format!(
                        "--frames {asked}: outside the sequence {}-{last}{}",
                        a.first_frame,
                        if a.turntable.is_none() {
                            " (without --turntable the sequence is one frame, --first-frame)"
                        } else {
                            ""
                        }
                    )));
                }
                frames.extend(lo..=hi);
            }
            frames.sort_unstable();
            frames.dedup();
            frames
        }
    };
    let band = match a.tile {
        None => None,
        Some(t) => {
            if format != Format::Exr {
                return Err(CliError::new(format!(
                    "--tile {}/{}: a band is written as an EXR (its data window is the band); \
                     {} is not .exr",
                    t.k,
                    t.n,
                    a.output.display()
                )));
            }
            let rows = tress_render::band_rows(a.size.1, t.k, t.n).ok_or_else(|| {
                CliError::new(format!(
                    "--tile {}/{}: an image {} rows tall has fewer rows than bands",
                    t.k, t.n, a.size.1
                ))
            })?;
            Some((t, rows))
        }
    };
    let graph_bytes = crate::error::read_bytes(&a.graph, tress_io::limits::GRAPH_BYTES)?;
    let material = compile_graph(&a.graph)?;
    let graph_name = serde_json::from_slice::<serde_json::Value>(&graph_bytes)
        .ok()
        .and_then(|v| v.get("name")?.as_str().map(str::to_string))
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| {
            a.graph
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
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
    let banded = banded_rows(a, format);
    // Estimated from the counts before the groom is generated (a file's counts are checked
    // once it is read, below): 1e8 strands are refused in milliseconds, not after 55 s.
    if let Some(points) = procedural_points(&a.hair, a.strands) {
        let strands = a.strands.unwrap_or(points / 24);
        let estimate = crate::memory::groom_bytes(points as u64)
            + render_memory(strands, points, 4, &settings, banded);
        crate::memory::check(estimate, a.max_memory, &render_what(a, strands, points))?;
    }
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
    let estimate = render_memory(
        strands.strand_count(),
        strands.points.len(),
        scene.lights.len(),
        &settings,
        banded,
    );
    crate::memory::check(
        estimate,
        a.max_memory,
        &render_what(a, strands.strand_count(), strands.points.len()),
    )?;
    let mut hash = Fnv::new();
    hash.bytes(&graph_bytes);
    hash.floats(strands.points.iter().flat_map(|p| p.to_array()));
    hash.floats(strands.radii.iter().copied());
    if let Some(c) = &strands.colors {
        hash.floats(c.iter().flat_map(|p| p.to_array()));
    }
    hash.floats(strands.root_uv.iter().flat_map(|p| p.to_array()));
    hash.bytes(
        &strands
            .offsets
            .iter()
            .flat_map(|o| o.to_le_bytes())
            .collect::<Vec<u8>>(),
    );
    let pattern = sequence_pattern(&a.output, a.turntable.is_some());
    let mut inputs = vec![("graph", a.graph.as_path())];
    if !matches!(a.hair.as_str(), "head" | "ball") {
        inputs.push(("hair file", Path::new(&a.hair)));
    }
    if let Some(s) = &a.scene {
        inputs.push(("scene", s.as_path()));
    }
    for &frame in &frames {
        let aov_names: &[&str] = if a.aovs && format == Format::Png {
            &tress_render::AOV_NAMES
        } else {
            &["beauty"]
        };
        for name in aov_names {
            let aov = (*name != "beauty").then_some(*name);
            let out = frame_path(&pattern, frame, aov);
            crate::error::refuse_output_over_input(&out, inputs.iter().copied())?;
        }
    }
    Ok(Job {
        material,
        strands,
        scene,
        settings,
        format,
        sequence,
        frames,
        pattern,
        band,
        banded,
        graph_name,
        args: canonical_args(a),
        turntable: a.turntable.is_some(),
        mode: a.turntable_mode,
        hash,
    })
}

impl Job {
    /// The scene of frame `frame`: the turntable's angle is its place in the sequence.
    pub fn frame_scene(&self, frame: u32) -> Scene {
        if !self.turntable {
            return self.scene.clone();
        }
        let index = frame - self.sequence[0];
        let angle = 360.0 * index as f32 / self.sequence.len() as f32;
        let turned = self.scene.orbit_rig(angle);
        match self.mode {
            TurntableMode::Object => turned,
            TurntableMode::Lights => Scene {
                lights: turned.lights,
                ..self.scene.clone()
            },
        }
    }

    /// The settings hash of a frame: the graph file, the strands, the frame's scene (camera,
    /// lights, background, head) and the size and samples, everything its pixels depend on.
    pub fn settings_hash(&self, scene: &Scene) -> String {
        let mut h = self.hash;
        h.bytes(format!("{scene:?}").as_bytes());
        let s = &self.settings;
        h.bytes(format!("{}x{}x{}", s.width, s.height, s.samples).as_bytes());
        format!("{:016x}", h.0)
    }
}

/// Images with more pixels than this are rendered band by band when only the beauty PNG is
/// written (4 Mpx: 2048²).
pub const BANDED_PIXELS: u64 = 2048 * 2048;

/// The image memory of one band, bytes: its rows of every AOV (about 312 bytes per pixel with
/// the renderer's working copies).
const BAND_BUDGET_BYTES: u64 = 512 << 20;

/// The rows per band of a large PNG beauty render (`None`: render the image whole). Every band
/// is those rows of the whole image bit for bit (`tress_render::render_band`), so banding
/// changes the memory, not the pixels: an 8192² image needs its 8-bit rows (200 MB) and one
/// band, instead of every AOV of every pixel (over 8 GB).
pub fn banded_rows(a: &RenderArgs, format: Format) -> Option<u32> {
    let (w, h) = a.size;
    let pixels = u64::from(w) * u64::from(h);
    if format != Format::Png || a.aovs || a.tile.is_some() || pixels <= BANDED_PIXELS {
        return None;
    }
    let rows = (BAND_BUDGET_BYTES / (u64::from(w) * 312)).max(32) / 32 * 32;
    Some((rows as u32).min(h))
}

/// The peak memory of a render, bytes: `tress_render::memory_estimate` of the whole image,
/// or of one band plus the 8-bit image and its PNG encoding when banded.
fn render_memory(
    strands: usize,
    points: usize,
    lights: usize,
    settings: &RenderSettings,
    banded: Option<u32>,
) -> u64 {
    match banded {
        None => tress_render::memory_estimate(strands, points, lights, settings),
        Some(rows) => {
            let band = RenderSettings {
                height: rows,
                ..*settings
            };
            let pixels = u64::from(settings.width) * u64::from(settings.height);
            tress_render::memory_estimate(strands, points, lights, &band) + pixels * 6
        }
    }
}

/// The points of a procedural groom (`head`, `ball`) before it is generated.
fn procedural_points(hair: &str, strands: Option<usize>) -> Option<usize> {
    let p = match hair {
        "head" => GroomParams::head(),
        "ball" => GroomParams::ball(),
        _ => return None,
    };
    Some(
        strands
            .unwrap_or(p.strands)
            .saturating_mul(p.points_per_strand),
    )
}

/// A render for a message: `render: 100000000 strands (2400000000 points) at 512x512`.
fn render_what(a: &RenderArgs, strands: usize, points: usize) -> String {
    format!(
        "render: {strands} strands ({points} points) at {}x{}",
        a.size.0, a.size.1
    )
}

/// Renders a PNG beauty image band by band into 8-bit rows (see [`banded_rows`]).
fn render_banded(
    job: &Job,
    scene: &Scene,
    rows_per_band: u32,
    exposure: f32,
    progress: &(dyn Fn(f32) + Sync),
    cancel: &AtomicBool,
) -> CliResult<Vec<u8>> {
    let (w, h) = (job.settings.width, job.settings.height);
    let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
    let mut y0 = 0;
    while y0 < h {
        let y1 = (y0 + rows_per_band).min(h);
        let part = |f: f32| progress((y0 as f32 + f * (y1 - y0) as f32) / h as f32);
        let band = tress_render::render_band(
            scene,
            &job.strands,
            &job.material,
            &job.settings,
            (y0, y1),
            &part,
            cancel,
        )
        .map_err(|e| CliError::new(format!("render: {e}")))?;
        let bytes = tress_render::aov_rgb8(&band, "beauty", exposure)
            .map_err(|e| CliError::new(format!("render: {e}")))?;
        rgb.extend_from_slice(&bytes);
        y0 = y1;
    }
    Ok(rgb)
}

/// Runs `tress render`.
pub fn run(a: &RenderArgs) -> CliResult {
    let job = prepare(a)?;
    let frames = job.frames.len() as u64;
    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(frames * 1000);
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
    let command = format!(
        "tress render {}",
        job.args
            .iter()
            .map(|w| shell_quote(w))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for (i, &frame) in job.frames.iter().enumerate() {
        let scene = job.frame_scene(frame);
        let base = i as u64 * 1000;
        let progress = |f: f32| {
            if let Some(b) = &bar {
                b.set_position(base + (f.clamp(0.0, 1.0) * 1000.0) as u64);
            }
        };
        if let Some(rows) = job.banded {
            let p = frame_path(&job.pattern, frame, None);
            let rgb = render_banded(&job, &scene, rows, a.exposure, &progress, &cancel)?;
            let mut png = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut png),
                &rgb,
                job.settings.width,
                job.settings.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| CliError::new(format!("{}: cannot encode: {e}", p.display())))?;
            drop(rgb);
            tress_io::write_atomic(&p, &png)
                .map_err(|e| CliError::new(format!("{}: cannot write: {e}", p.display())))?;
            continue;
        }
        let aovs = match job.band {
            Some((_, rows)) => tress_render::render_band(
                &scene,
                &job.strands,
                &job.material,
                &job.settings,
                rows,
                &progress,
                &cancel,
            ),
            None => tress_render::render(
                &scene,
                &job.strands,
                &job.material,
                &job.settings,
                &progress,
                &cancel,
            ),
        }
        .map_err(|e| CliError::new(format!("render: {e}")))?;
        let write_err = |p: &Path, e: tress_render::OutputError| {
            CliError::new(format!("{}: cannot write: {e}", p.display()))
        };
        match job.format {
            Format::Exr => {
                let p = frame_path(&job.pattern, frame, None);
                let info = tress_render::ExrInfo {
                    graph: job.graph_name.clone(),
                    command: command.clone(),
                    settings_hash: job.settings_hash(&scene),
                    tile: job.band.map(|(t, _)| format!("{}/{}", t.k, t.n)),
                    full_size: (job.settings.width, job.settings.height),
                    y0: job.band.map_or(0, |(_, rows)| rows.0),
                };
                tress_render::write_exr_atomic(&p, &aovs, &info).map_err(|e| write_err(&p, e))?;
            }
            Format::Png => {
                // The beauty image and its AOVs are one set: all written, or none (a full
                // disk part-way leaves the previous files, not a mix).
                let mut set = tress_io::AtomicSet::new();
                let mut names = vec!["beauty"];
                if a.aovs {
                    names.extend(tress_render::AOV_NAMES.iter().filter(|n| **n != "beauty"));
                }
                for name in names {
                    let aov = (name != "beauty").then_some(name);
                    let p = frame_path(&job.pattern, frame, aov);
                    let bytes = tress_render::encode_png(&aovs, name, a.exposure)
                        .map_err(|e| write_err(&p, e))?;
                    set.add(&p, &bytes).map_err(|e| {
                        CliError::new(format!("{}: cannot write: {e}", p.display()))
                    })?;
                }
                set.commit().map_err(|e| {
                    CliError::new(format!("{}: cannot write: {e}", a.output.display()))
                })?;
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
        let p = Path::new("out/shot.####.png");
        assert_eq!(frame_path(p, 1001, None), Path::new("out/shot.1001.png"));
        assert_eq!(
            frame_path(p, 1003, Some("tt")),
            Path::new("out/shot.1003.tt.png")
        );
        assert_eq!(
            frame_path(Path::new("a/s_%04d.exr"), 7, None),
            Path::new("a/s_0007.exr")
        );
        assert_eq!(
            frame_path(Path::new("s.%d.exr"), 1234, None),
            Path::new("s.1234.exr")
        );
        assert_eq!(
            frame_path(Path::new("s.##.exr"), 1234, None),
            Path::new("s.1234.exr")
        );
        assert_eq!(
            sequence_pattern(Path::new("out/spin.exr"), true),
            Path::new("out/spin.####.exr")
        );
        assert_eq!(
            sequence_pattern(Path::new("out/spin.exr"), false),
            Path::new("out/spin.exr")
        );
        // A `%` that is not a frame pattern stays.
        assert_eq!(
            frame_path(Path::new("100%.png"), 1, None),
            Path::new("100%.png")
        );
    }

    #[test]
    fn frame_lists_and_tiles_parse_and_refuse_nonsense() {
        assert_eq!(
            parse_frames("1001-1003,1007"),
            Ok(FrameList(vec![(1001, 1003), (1007, 1007)]))
        );
        assert!(parse_frames("1003-1001").is_err());
        assert!(parse_frames("a-b").is_err());
        assert!(parse_frames("").is_err());
        assert_eq!(parse_tile("2/3"), Ok(TileArg { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "2", "x/y", "1/0"] {
            assert!(parse_tile(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shell_words_are_quoted_only_when_needed() {
        assert_eq!(shell_quote("graphs/blonde.json"), "graphs/blonde.json");
        assert_eq!(shell_quote("shot.####.exr"), "'shot.####.exr'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
