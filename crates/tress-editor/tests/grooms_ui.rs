//! The editor on real work, driven through its widgets with egui_kittest: File → Open groom…
//! and Open scene… change the preview's groom and scene, are remembered with the session, and
//! a bad file is an error dialog that changes nothing.

use std::path::{Path, PathBuf};

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use tress_editor::app::Dialog;
use tress_editor::preview::PreviewSettings;
use tress_editor::render_glue::PreviewHair;
use tress_editor::{AppOptions, EditorApp, EditorState};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn opts(tag: &str) -> AppOptions {
    let d = std::env::temp_dir().join(format!("tress-editor-groom-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    AppOptions {
        preview: false,
        plots: false,
        config_dir: Some(d),
        screenshot: None,
        autosave_every_s: 1e9,
        offer_recovery: false,
    }
}

fn harness(app: EditorApp) -> Harness<'static, EditorApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run_steps(3);
    h
}

/// Opens the File menu's `item` and types `path` into its dialog, then presses Open.
fn open_through_menu(h: &mut Harness<'static, EditorApp>, item: &str, path: &Path) {
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label(item).click();
    h.run_steps(2);
    assert!(matches!(h.state().dialog, Some(Dialog::OpenPreview(..))));
    // The dialog's path field is the last text input drawn (the side panel has its own).
    // Text goes to the focused field: focus it first.
    h.get_all_by_role(egui::accesskit::Role::TextInput)
        .last()
        .expect("the dialog has a path field")
        .focus();
    h.run_steps(1);
    h.get_all_by_role(egui::accesskit::Role::TextInput)
        .last()
        .expect("the dialog has a path field")
        .type_text(&path.display().to_string());
    h.run_steps(2);
    h.get_by_label("Open").click();
    h.run_steps(3);
}

#[test]
fn open_groom_and_scene_from_the_file_menu_are_remembered() {
    let o = opts("open");
    let usd = repo("tests/data/usd/linear_zup.usda");
    let scene = repo("assets/scenes/studio.json");
    let mut h = harness(EditorApp::new(EditorState::new_document(), o.clone()));
    open_through_menu(&mut h, "Open groom…", &usd);
    assert!(h.state().dialog.is_none(), "{:?}", h.state().dialog);
    assert_eq!(
        h.state().preview_settings.groom_file.as_deref(),
        Some(usd.as_path())
    );
    open_through_menu(&mut h, "Open scene…", &scene);
    assert_eq!(
        h.state().preview_settings.scene_file.as_deref(),
        Some(scene.as_path())
    );
    // The next session starts with them (kept in the editor's config, not in the graph).
    drop(h);
    let again = EditorApp::new(EditorState::new_document(), o);
    assert_eq!(
        again.preview_settings.groom_file.as_deref(),
        Some(usd.as_path())
    );
    assert_eq!(
        again.preview_settings.scene_file.as_deref(),
        Some(scene.as_path())
    );
}

#[test]
fn a_bad_groom_is_an_error_dialog_and_changes_nothing() {
    let o = opts("bad");
    let bad = o.config_dir.clone().unwrap().join("lying.data");
    std::fs::write(&bad, 1_000_000i32.to_le_bytes()).unwrap();
    let mut h = harness(EditorApp::new(EditorState::new_document(), o));
    open_through_menu(&mut h, "Open groom…", &bad);
    match &h.state().dialog {
        Some(Dialog::Error(e)) => assert!(e.contains("lying.data"), "{e}"),
        d => panic!("expected an error dialog, got {d:?}"),
    }
    assert!(h.state().preview_settings.groom_file.is_none());
}

/// The preview worker's groom: the chosen file's strands, framed, with no head.
#[test]
fn the_preview_reads_the_chosen_groom() {
    let s = PreviewSettings {
        groom_file: Some(repo("tests/data/usd/cubic_yup.usdc")),
        ..PreviewSettings::default()
    };
    let h = PreviewHair::new(&s).unwrap();
    assert_eq!(h.groom.strands.strand_count(), 6);
    assert!(h.groom.head.is_none());
    let (lo, hi) = h.bounds;
    assert!(lo.y >= 1.3 && hi.y <= 1.51, "{lo} {hi}");
    let bad = PreviewSettings {
        groom_file: Some(repo("no/such.usda")),
        ..PreviewSettings::default()
    };
    assert!(matches!(PreviewHair::new(&bad), Err(e) if e.contains("such.usda")));
}
