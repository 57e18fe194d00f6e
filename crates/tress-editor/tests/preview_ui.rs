//! The preview's scene side driven through its widgets with egui_kittest: orbit, zoom and pan
//! on the preview image, the size, samples and environment pickers (remembered with the
//! session), File → Export render… (EXR with every AOV, PNG, cancel) and Export plot….

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use tress_editor::preview::PreviewSettings;
use tress_editor::preview_scene::{view, EnvSource, SceneCache};
use tress_editor::{AppOptions, EditorApp, EditorState};

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tress-editor-pv-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn opts(dir: &Path) -> AppOptions {
    AppOptions {
        preview: false,
        plots: false,
        config_dir: Some(dir.to_path_buf()),
        screenshot: None,
        autosave_every_s: 1e9,
        offer_recovery: false,
    }
}

fn graph() -> EditorState {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../graphs/brunette.json");
    EditorState::open(&p).unwrap()
}

fn harness(app: EditorApp) -> Harness<'static, EditorApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 900.0))
        .build_ui_state(|ui, app: &mut EditorApp| app.ui(ui), app);
    h.run_steps(3);
    h
}

/// A point inside the preview image (right under the panel's "Preview" heading).
fn on_image(h: &Harness<'_, EditorApp>) -> egui::Pos2 {
    let r = h.get_by_label("Preview").rect();
    egui::pos2(r.left() + 120.0, r.bottom() + 120.0)
}

fn press(h: &Harness<'_, EditorApp>, pos: egui::Pos2, button: egui::PointerButton, down: bool) {
    h.event(egui::Event::PointerButton {
        pos,
        button,
        pressed: down,
        modifiers: egui::Modifiers::NONE,
    });
}

/// Drags with `button` from `from` by `by` in a few steps.
fn drag(
    h: &mut Harness<'_, EditorApp>,
    from: egui::Pos2,
    by: egui::Vec2,
    button: egui::PointerButton,
) {
    h.hover_at(from);
    h.run_steps(1);
    press(h, from, button, true);
    h.run_steps(1);
    for k in 1..=8 {
        h.hover_at(from + by * (k as f32 / 8.0));
        h.run_steps(1);
    }
    press(h, from + by, button, false);
    h.run_steps(2);
}

#[test]
fn drag_orbits_scroll_zooms_and_middle_drag_pans() {
    let d = tmpdir("nav");
    let mut h = harness(EditorApp::new(graph(), opts(&d)));
    let p = on_image(&h);
    let before = h.state().preview_settings.clone();
    drag(
        &mut h,
        p,
        egui::vec2(40.0, 20.0),
        egui::PointerButton::Primary,
    );
    let s = h.state().preview_settings.clone();
    // 0.5° per point: 40 points left-to-right turn the camera 20° (the hair turns with the
    // pointer), 20 points down raise it 10° (the first step may go to egui's drag threshold).
    assert!(
        (s.orbit_deg - (before.orbit_deg - 20.0)).abs() < 3.0,
        "{}",
        s.orbit_deg
    );
    assert!((s.elevation_deg - 10.0).abs() < 3.0, "{}", s.elevation_deg);
    assert_eq!(s.zoom, 1.0);

    h.hover_at(p);
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 100.0),
        modifiers: egui::Modifiers::NONE,
        phase: egui::TouchPhase::Move,
    });
    h.run_steps(30);
    let z = h.state().preview_settings.zoom;
    // e^(100 · 0.004) = 1.49 once the smoothed wheel has delivered all of it.
    assert!(z > 1.2 && z < 1.6, "zoom after scrolling in: {z}");

    let orbited = s.orbit_deg;
    drag(
        &mut h,
        p,
        egui::vec2(30.0, -15.0),
        egui::PointerButton::Middle,
    );
    let s = h.state().preview_settings.clone();
    assert!(s.pan[0] > 0.0 && s.pan[1] > 0.0, "{:?}", s.pan);
    assert!((s.pan[0] / s.pan[1] - 2.0).abs() < 0.3, "{:?}", s.pan);
    assert_eq!(s.orbit_deg, orbited, "panning does not orbit");
}

#[test]
fn double_click_on_the_preview_resets_elevation_zoom_and_pan() {
    let d = tmpdir("reset");
    // Frames 50 ms apart: two clicks a frame apart are inside egui's double-click delay
    // (0.3 s; the default quarter-second step made them two clicks).
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 900.0))
        .with_step_dt(0.05)
        .build_ui_state(
            |ui, app: &mut EditorApp| app.ui(ui),
            EditorApp::new(graph(), opts(&d)),
        );
    h.run_steps(3);
    {
        let s = &mut h.state_mut().preview_settings;
        s.orbit_deg = 33.0;
        s.elevation_deg = 12.0;
        s.zoom = 1.8;
        s.pan = [0.1, -0.05];
    }
    h.run_steps(1);
    let p = on_image(&h);
    h.hover_at(p);
    h.run_steps(1);
    for _ in 0..2 {
        press(&h, p, egui::PointerButton::Primary, true);
        h.run_steps(1);
        press(&h, p, egui::PointerButton::Primary, false);
        h.run_steps(1);
    }
    let s = h.state().preview_settings.clone();
    assert_eq!((s.elevation_deg, s.zoom, s.pan), (0.0, 1.0, [0.0, 0.0]));
    // The orbit stays where the artist turned the groom.
    assert_eq!(s.orbit_deg, 33.0);
}

#[test]
fn size_samples_and_environment_pickers_are_remembered_with_the_session() {
    let d = tmpdir("pick");
    let mut h = harness(EditorApp::new(graph(), opts(&d)));
    // A combo box shows its choice as its value, its entries as labels.
    let combo = |h: &Harness<'_, EditorApp>, v: &str| {
        h.get(egui_kittest::kittest::By::new().value(v)).click();
    };
    combo(&h, "256²");
    h.run_steps(2);
    h.get_by_label("512²").click();
    h.run_steps(2);
    combo(&h, "2 samples");
    h.run_steps(2);
    h.get_by_label("8 samples").click();
    h.run_steps(2);
    combo(&h, "none (preset lights)");
    h.run_steps(2);
    h.get_by_label("sky").click();
    h.run_steps(3);
    let s = h.state().preview_settings.clone();
    assert_eq!((s.size, s.samples), (512, 8));
    assert_eq!(s.environment, Some(EnvSource::Asset("sky".into())));
    // Not in the material graph: the document is unchanged.
    assert!(!h.state().state.doc.to_json_pretty().contains("sky"));
    drop(h);
    let again = EditorApp::new(graph(), opts(&d));
    let s = &again.preview_settings;
    assert_eq!((s.size, s.samples), (512, 8));
    assert_eq!(s.environment, Some(EnvSource::Asset("sky".into())));
}

#[test]
fn a_bad_environment_file_is_an_error_dialog_and_changes_nothing() {
    let d = tmpdir("badenv");
    let bad = d.join("wide.hdr");
    std::fs::write(&bad, b"#?RADIANCE\nnot really\n").unwrap();
    let mut app = EditorApp::new(graph(), opts(&d));
    app.open_environment(&bad);
    match &app.dialog {
        Some(tress_editor::app::Dialog::Error(e)) => assert!(e.contains("wide.hdr"), "{e}"),
        other => panic!("expected an error dialog, got {other:?}"),
    }
    assert!(app.preview_settings.environment.is_none());
}

/// The environment's scene: the preset's lights replaced by the map's eight, a turn of the
/// environment turns them (and reads nothing again), and the camera moves keep the lights.
#[test]
fn a_picked_environment_lights_alone_and_turns_without_reading_again() {
    let bounds = (
        glam::Vec3::new(-1.0, 0.0, -1.0),
        glam::Vec3::new(1.0, 2.0, 1.0),
    );
    let mut cache = SceneCache::default();
    let mut s = PreviewSettings {
        environment: Some(EnvSource::Asset("studio".into())),
        orbit_deg: 0.0,
        ..PreviewSettings::default()
    };
    let a = cache.scene(&s, bounds, None).unwrap();
    assert_eq!(a.lights.len(), 8);
    assert_eq!(a.environment.as_ref().unwrap().sampled, 8);
    assert_eq!(cache.loads, 1);
    s.env_rotation_deg = 90.0;
    let b = cache.scene(&s, bounds, None).unwrap();
    assert_eq!(cache.loads, 1, "a turn reads nothing again");
    assert_eq!(a.camera, b.camera, "the camera stays");
    let turn = glam::Mat3::from_rotation_y(90f32.to_radians());
    for (la, lb) in a.lights.iter().zip(&b.lights) {
        let (
            tress_render::LightKind::Directional { direction: da },
            tress_render::LightKind::Directional { direction: db },
        ) = (la.kind, lb.kind)
        else {
            panic!("environment lights are directional");
        };
        assert!((turn * da - db).length() < 1e-5, "{da} {db}");
    }
    // Zoom 2 halves the distance to the target; pan 0.5 moves the target half the view
    // height at the target; elevation keeps the distance. None of them moves a light.
    let moved = view(
        &a,
        &PreviewSettings {
            zoom: 2.0,
            pan: [0.5, 0.0],
            elevation_deg: 30.0,
            orbit_deg: 0.0,
            ..PreviewSettings::default()
        },
    );
    let d0 = (a.camera.eye - a.camera.target).length();
    let d1 = (moved.camera.eye - moved.camera.target).length();
    assert!((d1 - d0 / 2.0).abs() < 1e-4 * d0, "{d0} {d1}");
    let h = 2.0 * d1 * (0.5 * a.camera.fov_y_deg).to_radians().tan();
    let shift = (moved.camera.target - a.camera.target).length();
    assert!((shift - 0.5 * h).abs() < 1e-3 * h, "{shift} {h}");
    let dir = (moved.camera.eye - moved.camera.target).normalize();
    assert!((dir.y - 30f32.to_radians().sin()).abs() < 1e-4, "{dir}");
    assert_eq!(moved.lights, a.lights);
}

fn wait_export(h: &mut Harness<'_, EditorApp>) {
    let t0 = Instant::now();
    while h.state().render_export.job.is_some() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "export did not finish"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.run_steps(1);
    }
}

#[test]
fn export_render_writes_an_exr_with_every_aov_and_cancel_writes_nothing() {
    let d = tmpdir("exr");
    let mut app = EditorApp::new(graph(), opts(&d));
    app.preview_settings.strands = 2_000;
    let mut h = harness(app);
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Export render…").click();
    h.run_steps(2);
    assert!(h.state().render_export.open);
    let out = d.join("shot.exr");
    h.state_mut().render_export.path = out.display().to_string();
    // (The preview's own size picker shows "256²" too: set this one directly.)
    h.state_mut().render_export.size = 256;
    h.state_mut().render_export.samples = 1;
    h.run_steps(2);
    h.get_by_label("Render").click();
    h.run_steps(1);
    wait_export(&mut h);
    h.run_steps(2);
    assert_eq!(
        h.state().render_export.result,
        Some(Ok(out.display().to_string()))
    );
    let (aovs, info) = tress_render::read_exr(&out).unwrap();
    assert_eq!((aovs.width, aovs.height), (256, 256));
    assert_eq!(info.full_size, (256, 256));
    // Hair is in the image, and the lobes are there as their own layers.
    let covered = aovs.alpha.iter().filter(|a| **a > 0.5).count();
    assert!(covered > 256 * 256 / 10, "{covered} covered pixels");
    let r: f32 = aovs.r.iter().map(|c| c.x).sum();
    let tt: f32 = aovs.tt.iter().map(|c| c.x).sum();
    assert!(r > 0.0 && tt > 0.0, "{r} {tt}");
    assert!(
        h.get_by_label(&format!("wrote {}", out.display()))
            .rect()
            .width()
            > 0.0
    );

    // PNG of the beauty.
    let png = d.join("shot.png");
    h.get_by_label("PNG (beauty)").click();
    h.run_steps(1);
    h.state_mut().render_export.path = png.display().to_string();
    h.get_by_label("Render").click();
    h.run_steps(1);
    wait_export(&mut h);
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (256, 256));

    // A cancelled render writes nothing and says so.
    let never = d.join("never.exr");
    h.get_by_label("EXR (all AOVs)").click();
    h.state_mut().render_export.path = never.display().to_string();
    h.get_by_label("1024²").click();
    h.state_mut().render_export.samples = 16;
    h.run_steps(1);
    h.get_by_label("Render").click();
    h.run_steps(2);
    h.get_by_label("Cancel").click();
    h.run_steps(1);
    wait_export(&mut h);
    assert_eq!(
        h.state().render_export.result,
        Some(Err("cancelled".into()))
    );
    assert!(!never.exists());
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains("never"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn export_plot_writes_the_current_plot_as_png() {
    let d = tmpdir("plot");
    let mut h = harness(EditorApp::new(graph(), opts(&d)));
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Export plot…").click();
    h.run_steps(2);
    let out = d.join("lobes.png");
    // Point the window's path field at the temp folder, then export.
    let id = egui::Id::new("tress-export-plot-path");
    h.ctx
        .data_mut(|m| m.insert_temp(id, out.display().to_string()));
    h.run_steps(1);
    h.get_by_label("Export PNG").click();
    h.run_steps(2);
    let img = image::open(&out).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), (960, 720));
    // A plot, not a blank page: several distinct colours drawn.
    let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 20, "{} colours", colours.len());

    // The heat map and the dual plot export as themselves (they were the azimuthal plot):
    // each image is the one `tress plot` draws of that kind at that size.
    for (tab, kind) in [
        ("heat map", tress_plot::PlotKind::Heatmap),
        ("dual", tress_plot::PlotKind::Dual),
    ] {
        h.get_by_label(tab).click();
        h.run_steps(2);
        let out = d.join(format!("{tab}.png"));
        h.state_mut().export_plot(&out).unwrap();
        let st = graph();
        let m = tress_editor::plots::material_of(&st.doc, &st.base_dir()).unwrap();
        let mut opts = tress_plot::PlotOptions::new(kind, 960, 720);
        opts.theta_i_deg = h.state().view.theta_i_deg;
        let want =
            tress_plot::plot_png(&tress_editor::plots::plot_material(&m), None, &opts).unwrap();
        let got = std::fs::read(&out).unwrap();
        assert!(got == want, "{tab}: the export is not the {kind:?} plot");
    }
}
