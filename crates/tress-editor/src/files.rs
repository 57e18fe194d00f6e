//! Files around the document: atomic saves, the small config file with the recent-files list,
//! and the autosave recovery file offered back after a crash.

use std::fs;

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use serde::{Deserialize, Serialize};

/// How many files the recent list keeps.
pub const RECENT_MAX: usize = 10;

/// Writes `text` to `path` atomically: a temporary file in the same folder, flushed to disk,
/// then renamed over the target, so an interrupted save never leaves a half-written file.
pub fn save_atomic(text: &str, path: &Path) -> std::io::Result<()> {
    tress_io::write_atomic(path, text.as_bytes())
}

/// The folder for the editor's own files: `$XDG_CONFIG_HOME/tress`, else `~/.config/tress`.
pub fn config_dir() -> Option<PathBuf> {
    if let Some(x) = std::env::var_os("XDG_CONFIG_HOME").filter(|x| !x.is_empty()) {
        return Some(PathBuf::from(x).join("tress"));
    }
    std::env::var_os("HOME")
        .filter(|h| !h.is_empty())
        .map(|h| PathBuf::from(h).join(".config").join("tress"))
}

/// The editor's settings file (`editor.json` in [`config_dir`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Config {
    /// Recently opened or saved graphs, most recent first.
    pub recent: Vec<PathBuf>,
    /// The groom file the preview shows (None: the procedural head).
    pub groom: Option<PathBuf>,
    /// The scene file the preview uses (None: the light presets).
    pub scene: Option<PathBuf>,
    /// The preview's other scene choices (lights, environment, size, samples).
    pub preview: Option<PreviewPrefs>,
}

/// The preview's scene choices kept with the session (not in the material graph).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PreviewPrefs {
    /// The light preset.
    pub light_preset: String,
    /// The environment lighting the preview, if any.
    pub environment: Option<crate::preview_scene::EnvSource>,
    /// Its turn about +y, degrees.
    pub env_rotation_deg: f32,
    /// Preview image side, pixels.
    pub size: u32,
    /// Preview samples per pixel.
    pub samples: u32,
}

impl Config {
    /// Reads the config from `dir`; a missing or unreadable file gives the defaults (the
    /// editor must start whatever state its config is in).
    pub fn load(dir: &Path) -> Config {
        tress_io::read_text_bounded(&dir.join("editor.json"), tress_io::limits::EDITOR_BYTES)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default()
    }

    /// Writes the config into `dir` atomically, creating the folder.
    pub fn save(&self, dir: &Path) -> std::io::Result<()> {
        fs::create_dir_all(dir)?;
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        save_atomic(&text, &dir.join("editor.json"))
    }

    /// Puts `path` at the top of the recent list (once), keeping at most [`RECENT_MAX`].
    pub fn push_recent(&mut self, path: &Path) {
        let p = fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.recent.retain(|r| r != &p);
        self.recent.insert(0, p);
        self.recent.truncate(RECENT_MAX);
    }
}

/// What the autosave writes: the unsaved document and the file it belongs to.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Recovery {
    /// The file the document was being edited as, if it had one.
    pub path: Option<PathBuf>,
    /// Seconds since the Unix epoch when the autosave was written.
    pub saved_at_unix_s: u64,
    /// The document text (graph JSON).
    pub document: String,
}

/// Path of the recovery file in `dir`.
pub fn recovery_path(dir: &Path) -> PathBuf {
    dir.join("recovery.json")
}

impl Recovery {
    /// A recovery record of `document` now.
    pub fn now(path: Option<PathBuf>, document: String) -> Self {
        let saved_at_unix_s = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        Recovery {
            path,
            saved_at_unix_s,
            document,
        }
    }

    /// Writes the recovery file atomically into `dir`.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        fs::create_dir_all(dir)?;
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        save_atomic(&text, &recovery_path(dir))
    }

    /// Reads a leftover recovery file, if there is a readable one.
    pub fn read(dir: &Path) -> Option<Recovery> {
        let text = tress_io::read_text_bounded(&recovery_path(dir), tress_io::limits::EDITOR_BYTES)
            .ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Removes the recovery file (after a save, a discard or a clean exit).
    pub fn clear(dir: &Path) {
        let _ = fs::remove_file(recovery_path(dir));
    }
}
