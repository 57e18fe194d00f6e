//! Why a render did not produce an image.

/// Why a render did not produce an image.
#[derive(Debug)]
pub enum RenderError {
    /// The cancel flag was raised.
    Cancelled,
    /// Bad settings (the message names the field).
    Settings(String),
    /// A bad scene (the message names the field).
    Scene(String),
    /// The strands are malformed.
    Hair(String),
    /// The thread pool could not be created.
    Threads(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Cancelled => write!(f, "render cancelled"),
            RenderError::Settings(m) => write!(f, "render settings: {m}"),
            RenderError::Scene(m) => write!(f, "scene: {m}"),
            RenderError::Hair(m) => write!(f, "hair: {m}"),
            RenderError::Threads(m) => write!(f, "thread pool: {m}"),
        }
    }
}
