//! Helpers shared by the editor's headless UI tests.

// Each test binary compiles this module and uses part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use egui_kittest::Harness;
use tress_editor::{AppOptions, EditorApp};

/// A file of the repository by its path from the top.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// A fresh temporary folder of this test binary and `tag`.
pub fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "tress-editor-{}-{tag}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Editor options without the preview and plot workers, autosave or recovery, with settings
/// in a fresh folder: the UI alone.
pub fn quiet_opts(tag: &str) -> AppOptions {
    AppOptions {
        preview: false,
        plots: false,
        config_dir: Some(tmpdir(tag)),
        screenshot: None,
        autosave_every_s: 1e9,
        offer_recovery: false,
    }
}

/// The editor in a 1280×800 headless harness, three frames in.
pub fn harness(app: EditorApp) -> Harness<'static, EditorApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run_steps(3);
    h
}
