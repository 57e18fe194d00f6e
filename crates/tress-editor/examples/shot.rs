//! Screenshots of the editor window in a given state, for looking at the quick-add popup and
//! the plot panel's plots under Xvfb (the editor's own `--screenshot` opens a graph as is).
//!
//! `cargo run --release -p tress-editor --example shot GRAPH.json OUT.png [PLOT] [SEARCH]`:
//! PLOT is azimuthal, longitudinal, heatmap or dual; SEARCH, when given, opens the quick-add
//! popup with that text typed.

use std::path::PathBuf;

use tress_editor::plots::PlotSlot;
use tress_editor::{AppOptions, EditorApp, EditorState};

struct Shell {
    app: EditorApp,
    search: Option<String>,
    frames: u32,
}

impl eframe::App for Shell {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frames += 1;
        // After the first frames, once the canvas has its place on screen.
        if self.frames == 3 {
            if let Some(s) = self.search.take() {
                self.app.open_quick_add(Some(self.app.canvas_rect.center()));
                if let Some(q) = &mut self.app.quick_add {
                    q.filter = s;
                }
            }
        }
        self.app.ui(ui);
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(graph), Some(out)) = (args.next(), args.next()) else {
        eprintln!("usage: shot GRAPH.json OUT.png [PLOT] [SEARCH]");
        std::process::exit(2);
    };
    let plot = match args.next().as_deref() {
        Some("longitudinal") => PlotSlot::Longitudinal,
        Some("heatmap") => PlotSlot::Heatmap,
        Some("dual") => PlotSlot::Dual,
        _ => PlotSlot::Azimuthal,
    };
    let search = args.next();
    let state = EditorState::open(&PathBuf::from(graph)).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let opts = AppOptions {
        config_dir: None,
        offer_recovery: false,
        screenshot: Some(PathBuf::from(out)),
        ..AppOptions::default()
    };
    let mut app = EditorApp::new(state, opts);
    app.view.plot = plot;
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]),
        ..Default::default()
    };
    let shell = Shell {
        app,
        search,
        frames: 0,
    };
    if let Err(e) = eframe::run_native("tress editor", native, Box::new(|_| Ok(Box::new(shell)))) {
        eprintln!("cannot open a window: {e}");
        std::process::exit(1);
    }
}
