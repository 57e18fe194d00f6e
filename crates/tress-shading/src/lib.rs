//! Hair shading math for tress: values in, values out.
//!
//! - [`physical`]: the physically based reference f_s (pbrt-v3's `HairBSDF`, reproduced exactly).
//! - [`afc`]: the artist friendly pseudo scattering function f'_s over its controls.
//! - [`energy`]: the energy integral E_c(θ) and the normalization of f'_s.
//! - [`dual`]: dual scattering on the normalized f'_s with the artist's adjustments.
//!
//! Conventions (see `docs/model.md` of the shared docs): fiber frame with x along the tangent,
//! `sin θ = w.x`, `φ = atan2(w.z, w.y)`; every function reports the projected scattering P
//! (outgoing radiance per unit incident radiance per steradian). User-facing angles are degrees,
//! converted once when a parameter set is prepared. Colors are linear RGB.
//!
//! This crate does no I/O, spawns no threads and knows nothing of files or UI.

pub mod afc;
pub mod dual;
pub mod energy;
pub mod frame;
pub mod hash;
mod lanes;
pub mod material;
pub mod num;
pub mod physical;
mod simd;

/// A linear RGB triple (one value per color channel), used for colors and per-channel results.
pub type Rgb = glam::Vec3;

/// A parameter that failed validation: which field, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamError {
    /// Dotted path of the offending field, e.g. `tt.azimuthal_width`.
    pub field: String,
    /// What is wrong with its value.
    pub message: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

impl std::error::Error for ParamError {}

/// Checks that `value` is finite and within ±[`MAX_MAGNITUDE`], naming `field` when not.
pub fn check_finite(field: &str, value: f32) -> Result<(), ParamError> {
    if value.is_finite() && value.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        Err(ParamError {
            field: field.to_string(),
            message: format!(
                "must be a finite number within ±{MAX_MAGNITUDE:e}, got {}",
                fmt_short(value)
            ),
        })
    }
}

/// The largest magnitude of any parameter (intensity, color, shift, width, ...): a few of
/// them multiplied stay far inside f32, where values near 1e38 overflowed to NaN.
pub const MAX_MAGNITUDE: f32 = 1e6;

/// A number for a message, short: `0.25`, `-7.5`, but `1e38` and `1e-30` (not 39 digits).
pub fn fmt_short<T>(v: T) -> String
where
    T: Copy + Into<f64> + std::fmt::Display + std::fmt::LowerExp,
{
    let x: f64 = v.into();
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks every channel of a color is finite, naming `field` when one is not.
pub fn check_finite_rgb(field: &str, value: Rgb) -> Result<(), ParamError> {
    for (c, v) in ["r", "g", "b"].iter().zip(value.to_array()) {
        if !(v.is_finite() && v.abs() <= MAX_MAGNITUDE) {
            return Err(ParamError {
                field: format!("{field}.{c}"),
                message: format!(
                    "must be a finite number within ±{MAX_MAGNITUDE:e}, got {}",
                    fmt_short(v)
                ),
            });
        }
    }
    Ok(())
}

/// Checks that a width (a standard deviation, degrees) is finite and not negative.
pub fn check_width(field: &str, value: f32) -> Result<(), ParamError> {
    check_finite(field, value)?;
    if value < 0.0 {
        return Err(ParamError {
            field: field.to_string(),
            message: format!("a width cannot be negative, got {value}"),
        });
    }
    Ok(())
}
