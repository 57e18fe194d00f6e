//! What a render is asked for ([`RenderSettings`]) and the limits it is checked against.

use crate::error::RenderError;

/// How big, how many samples, how many threads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Sub-pixel sample positions per pixel (a fixed pattern; 1 = pixel center).
    pub samples: u32,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    /// Seed for stochastic choices; the current renderer makes none (sample positions and the
    /// h quadrature are fixed patterns), so every output is independent of it.
    pub seed: u64,
    /// Exposure in stops applied when writing PNG (EXR stays linear and unexposed).
    pub exposure: f32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            samples: 4,
            threads: 0,
            seed: 0,
            exposure: 0.0,
        }
    }
}

/// Largest accepted image side, pixels.
pub const MAX_SIDE: u32 = 16384;
/// Largest accepted thread count.
pub const MAX_THREADS: usize = 1024;
/// Largest accepted samples per pixel.
pub const MAX_SAMPLES: u32 = 256;

impl RenderSettings {
    /// Checks the settings, naming the offending field.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::Settings(m));
        if self.width == 0 || self.height == 0 || self.width > MAX_SIDE || self.height > MAX_SIDE {
            return bad(format!(
                "size must be between 1x1 and {MAX_SIDE}x{MAX_SIDE}, got {}x{}",
                self.width, self.height
            ));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return bad(format!(
                "samples must be in 1..={MAX_SAMPLES}, got {}",
                self.samples
            ));
        }
        if self.threads > MAX_THREADS {
            return bad(format!(
                "threads must be at most {MAX_THREADS} (0 = one per core), got {}",
                self.threads
            ));
        }
        if !self.exposure.is_finite() {
            return bad(format!("exposure must be finite, got {}", self.exposure));
        }
        Ok(())
    }
}
