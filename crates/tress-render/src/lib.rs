//! tress-render: a CPU tile renderer for hair look-dev.
//!
//! Strands are drawn as camera-facing ribbons with analytic anti-aliased coverage (hair is
//! thinner than a pixel), kept per pixel in an A-buffer of the K nearest fragments plus a
//! merged remainder, and composited front to back. Every fragment is shaded with the compiled
//! material through `tress_shading::material::Shader`; per light a deep opacity map gives each
//! point the number of hairs toward the light, from which dual scattering's global term is
//! formed. Outputs are per-lobe AOVs (they add up to the beauty), PNG and multi-layer EXR.
//!
//! Deterministic: tiles are independent, shadow maps accumulate in fixed point, so the same
//! inputs give byte-identical images at any thread count.

mod aovs;
pub mod bench;
mod dom;
pub mod envbench;
pub mod envmap;
mod error;
mod ext;
mod frame;
mod geom;
mod headmap;
pub mod limits;
mod output;
mod preview;
mod raster;
mod scene;
mod settings;
mod shade;
mod tile;
mod timing;
mod view;

pub use aovs::{Aovs, AOV_NAMES};
pub use error::RenderError;
pub use ext::{CompiledMaterial, Ellipsoid, StrandSet};
pub use frame::{band_rows, memory_estimate, render, render_band};
pub use output::{
    aov_rgb8, encode_exr, encode_png, read_exr, write_exr_atomic, write_png_atomic, ExrInfo,
    OutputError,
};
pub use preview::{preview_levels, render_preview, PreviewSession, PreviewStep};
pub use scene::{
    framing_bounds, light_preset, Camera, Light, LightKind, Scene, SceneError, DEFAULT_BACKGROUND,
    DEFAULT_FOV_Y_DEG, DEFAULT_HEAD_COLOR, LIGHT_PRESETS,
};
pub use settings::{RenderSettings, MAX_SAMPLES, MAX_SIDE, MAX_THREADS};
