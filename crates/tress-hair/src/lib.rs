//! Hair strand geometry for tress: strand sets, the procedural groomer, `.hair` files.
//!
//! - [`StrandSet`]: polylines in structure-of-arrays form (points, radii, optional colors,
//!   offsets, root UVs); strand ids are indices.
//! - [`generate`]: the seeded, deterministic groomer (a hair ball or a head-like scalp) over
//!   [`GroomParams`], returning the strands and the [`Ellipsoid`] they grow on.
//! - [`hairfile`]: Cem Yuksel's `.hair` format, read (refusing lying files before allocating)
//!   and written atomically.
//! - [`usc`]: USC-HairSalon `.data`; [`usd`]: USD `BasisCurves` (`.usda`, `.usdc`, `.usdz`)
//!   through the `openusd` crate, cubic bases evaluated by [`curves`].
//! - [`groomfile`]: every format behind one door (format by signature and extension), the
//!   summary `tress hair info` prints, and writing for `tress hair convert`.
//!
//! Scene units are centimetres-ish, y up; the head faces +z.

#![warn(missing_docs)]

pub mod curves;
mod groom;
pub mod groomfile;
pub mod hairfile;
mod rng;
mod strands;
pub mod usc;
pub mod usd;

pub use groom::{generate, Ellipsoid, Groom, GroomParams, HairShape, Style, BALL_RADIUS};
pub use groomfile::{read_groom, write_groom, GroomFile, GroomFormat};
pub use hairfile::HairFileError;
pub use strands::{root_uv_about_origin, StrandSet};
