//! tress-fit: fits the artist friendly controls (AFC) to a physical material or to a
//! reference image.
//!
//! - [`physical`]: every control of the four AFC lobes fitted to the h-averaged physical
//!   response on a fixed, solid-angle weighted quadrature of direction pairs ([`quadrature`]),
//!   by Levenberg–Marquardt with the analytic Jacobian of [`model`]; the documented error is
//!   the relative L2 norm of the difference in linear RGB.
//!
//! - [`image`]: a graph's constant inputs fitted to a reference image, rasterized once (the
//!   preview's deep framebuffer) and re-shaded per evaluation.
//!
//! No UI and no files: values in, values out (the command line and the editor do the I/O).

// Per-channel and per-pair arithmetic indexes several parallel arrays at once; index loops say
// that more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod dual;
pub mod graphdoc;
pub mod image;
pub mod model;
pub mod physical;
pub mod quadrature;

pub use physical::{fit_physical, FitError, FitFailure, PhysicalFit, PhysicalTarget};
