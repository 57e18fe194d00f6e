//! The Fit menu driven through its widgets (egui_kittest): Fit to physical from the A/B
//! physical side, and Fit to image stopped part way; each applied as one undoable edit.

use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use tress_editor::app::CompareMode;
use tress_editor::{EditorApp, EditorState};

mod common;
use common::{harness, quiet_opts, repo, tmpdir};

/// The constant inputs of the lobe nodes, as JSON text (what a fit replaces).
fn lobes(app: &EditorApp) -> String {
    ["r", "tt", "trt", "glints"]
        .iter()
        .map(|id| format!("{:?}", app.state.node(id).map(|n| &n.inputs)))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Opens the Fit menu and clicks one of its entries.
fn fit_menu(h: &mut Harness<'_, EditorApp>, entry: &str) {
    h.get_by_label("Fit").click();
    h.run_steps(2);
    h.get_by_label(entry).click();
    h.run_steps(2);
}

/// The prompt window's Fit button (the menu bar's "Fit" is the topmost of the two).
fn click_fit_button(h: &mut Harness<'_, EditorApp>) {
    let button = h
        .get_all_by_label("Fit")
        .max_by(|a, b| a.rect().top().total_cmp(&b.rect().top()))
        .unwrap();
    button.click();
    h.run_steps(2);
}

/// Steps the UI until the running fit has delivered (or `limit` passes).
fn wait_for_fit(h: &mut Harness<'_, EditorApp>, limit: Duration) {
    let t = Instant::now();
    while h.state().fit.job.is_some() {
        assert!(t.elapsed() < limit, "the fit did not finish in {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.run_steps(2);
}

#[test]
fn fit_to_physical_from_the_ab_side_is_one_undoable_edit() {
    let mut app = EditorApp::new(
        EditorState::open(&repo("graphs/blonde.json")).unwrap(),
        quiet_opts("physical"),
    );
    let physical = repo("graphs/physical_brown.json");
    app.view.physical_graph = Some(physical.clone());
    let mut h = harness(app);
    let before = lobes(h.state());
    let doc_before = h.state().state.doc.clone();

    fit_menu(&mut h, "Fit to physical…");
    h.get_by_label("Use the A/B physical side").click();
    h.run_steps(2);
    click_fit_button(&mut h);
    assert!(
        h.state().fit.job.is_some(),
        "the fit runs in the background"
    );
    wait_for_fit(&mut h, Duration::from_secs(120));

    let app = h.state();
    assert!(
        app.state.status.contains("relative L2 error"),
        "{}",
        app.state.status
    );
    assert_ne!(lobes(app), before, "the lobe values changed");
    assert_eq!(app.state.undo_depth(), 1, "the whole fit is one undo step");
    assert_eq!(app.state.undo_label(), Some("Fit to physical"));
    assert_eq!(
        app.state.doc.nodes.len(),
        doc_before.nodes.len(),
        "structure kept"
    );
    // The overlay: the plots now compare with the physical side the fit used.
    assert_eq!(app.view.compare, CompareMode::Physical);
    assert_eq!(app.view.physical_graph.as_deref(), Some(physical.as_path()));
    // The fitted lobes are close to the physical material (the documented error).
    let c = tress_graph::compile(&app.state.doc, &repo("graphs")).unwrap();
    let Some(tress_shading::material::Material::Afc(m)) = c.constant_material() else {
        panic!("an AFC material");
    };
    let params = tress_editor::fit::physical_params(&physical).unwrap();
    let e = tress_fit::PhysicalTarget::new(&params).error_of_afc(&m.single);
    assert!(e.total < 0.5, "{e}");

    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(lobes(h.state()), before, "undo restores every lobe value");
    assert_eq!(h.state().state.doc, doc_before);
}

#[test]
fn fit_to_image_stopped_part_way_applies_the_best_so_far_as_one_edit() {
    // A flat grey target at the preview's size: far from blonde, so the fit runs long enough
    // to be stopped after its first iterations.
    let dir = tmpdir("image-target");
    let size = 64u32;
    let target = dir.join("grey.exr");
    let img = image::Rgb32FImage::from_pixel(size, size, image::Rgb([0.05, 0.05, 0.05]));
    image::DynamicImage::ImageRgb32F(img).save(&target).unwrap();

    let mut app = EditorApp::new(
        EditorState::open(&repo("graphs/blonde.json")).unwrap(),
        quiet_opts("image"),
    );
    app.preview_settings.size = size;
    app.preview_settings.strands = 1500;
    let mut h = harness(app);
    let before = lobes(h.state());
    let doc_before = h.state().state.doc.clone();

    fit_menu(&mut h, "Fit to image…");
    h.get_by_label_contains("Target image"); // the image prompt is open
                                             // The path as typed into the prompt's field (the editor has other text fields).
    match &mut h.state_mut().fit.prompt {
        Some((true, path)) => *path = target.display().to_string(),
        other => panic!("the image prompt is not open: {other:?}"),
    }
    h.run_steps(2);
    click_fit_button(&mut h);
    assert!(
        h.state().fit.job.is_some(),
        "the fit runs in the background"
    );
    // Wait for the second iteration's report (one real step taken), then stop.
    let t = Instant::now();
    loop {
        let job = h
            .state()
            .fit
            .job
            .as_ref()
            .expect("still running when stopped");
        let iteration = job
            .progress
            .strip_prefix("iteration ")
            .and_then(|t| t.split(',').next())
            .and_then(|n| n.parse::<u32>().ok());
        if iteration.is_some_and(|i| i >= 2) {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(120), "{}", job.progress);
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.get_by_label("Stop (keep the best so far)").click();
    wait_for_fit(&mut h, Duration::from_secs(60));

    let app = h.state();
    assert!(
        app.state.status.contains("stopped: best so far"),
        "{}",
        app.state.status
    );
    assert_ne!(lobes(app), before, "the best graph so far was applied");
    assert_eq!(app.state.undo_depth(), 1, "one undo step");
    assert_eq!(app.state.undo_label(), Some("Fit to image"));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().state.doc, doc_before, "undo restores the start");
}
