//! `tress-editor [GRAPH.json]` and `tress-editor --screenshot OUT.png [--size WxH] GRAPH.json`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

use tress_editor::{AppOptions, EditorApp, EditorState};

/// The editor's command line (`--help` and `--version` print to stdout and exit 0; a bad
/// argument is one message on stderr and exit 2, like the `tress` CLI).
#[derive(Debug, Parser)]
#[command(
    name = "tress-editor",
    version,
    about = "The tress node-graph editor for hair materials"
)]
struct Args {
    /// The material graph to open (JSON); none: a new document.
    graph: Option<PathBuf>,
    /// Draw the window once into this PNG and exit (needs GRAPH).
    #[arg(long, value_name = "OUT.png", requires = "graph")]
    screenshot: Option<PathBuf>,
    /// The window size, WxH pixels, each side 320..8192.
    #[arg(long, value_name = "WxH", default_value = "1280x800", value_parser = parse_size)]
    size: [f32; 2],
    /// Lay the nodes out again after opening (an undoable edit).
    #[arg(long)]
    tidy: bool,
    /// The plot the panel shows first: azimuthal, longitudinal, heatmap or dual.
    #[arg(long, value_name = "KIND", value_parser = parse_plot)]
    plot: Option<tress_editor::plots::PlotSlot>,
    /// Light the preview with a built-in environment (`studio`, `sky`) or a lat-long
    /// `.exr`/`.hdr` file (for this session; the picker in the preview panel does the same).
    #[arg(long, value_name = "NAME|FILE")]
    environment: Option<String>,
}

/// `--plot KIND`: one of the panel's plots.
fn parse_plot(v: &str) -> Result<tress_editor::plots::PlotSlot, String> {
    use tress_editor::plots::PlotSlot;
    match v {
        "azimuthal" => Ok(PlotSlot::Azimuthal),
        "longitudinal" => Ok(PlotSlot::Longitudinal),
        "heatmap" => Ok(PlotSlot::Heatmap),
        "dual" => Ok(PlotSlot::Dual),
        _ => Err("expected azimuthal, longitudinal, heatmap or dual".into()),
    }
}

/// `--size WxH` (clap names the flag and the value in front of the reason).
fn parse_size(v: &str) -> Result<[f32; 2], String> {
    let (w, h) = v
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 1280x800")?;
    let p = |s: &str| -> Result<f32, String> {
        match s.trim().parse::<u32>() {
            Ok(n) if (320..=8192).contains(&n) => Ok(n as f32),
            _ => Err("each side must be a whole number in 320..8192".into()),
        }
    };
    Ok([p(w)?, p(h)?])
}

fn main() -> ExitCode {
    // tress-cpu's start-up guard refused an unfit CPU before main ran; calling it here also
    // links the guard into the binary.
    if !tress_cpu::supported() {
        return ExitCode::from(1);
    }
    let args = Args::parse();
    let mut opts = AppOptions::default();
    if args.screenshot.is_some() {
        // A screenshot run must be reproducible: no config, no recovery prompt.
        opts.config_dir = None;
        opts.offer_recovery = false;
        opts.screenshot = args.screenshot.clone();
    }
    let app = match &args.graph {
        Some(p) => {
            if args.screenshot.is_some() {
                // In screenshot mode a bad file is an error exit, not a dialog.
                match EditorState::open(p) {
                    Ok(s) => EditorApp::new(s, opts),
                    Err(e) => {
                        eprintln!("tress-editor: {e}");
                        return ExitCode::from(2);
                    }
                }
            } else {
                EditorApp::open_or_error(p, opts)
            }
        }
        None => EditorApp::new(EditorState::new_document(), opts),
    };
    let mut app = app;
    if args.tidy {
        app.state.tidy();
    }
    if let Some(p) = args.plot {
        app.view.plot = p;
    }
    if let Some(e) = &args.environment {
        let builtin = tress_editor::preview_scene::ASSET_ENVIRONMENTS
            .iter()
            .any(|(n, _)| *n == e.as_str());
        app.preview_settings.environment = Some(if builtin {
            tress_editor::preview_scene::EnvSource::Asset(e.clone())
        } else {
            if let Err(m) = tress_render::envmap::EnvMap::read(std::path::Path::new(e)) {
                eprintln!("tress-editor: --environment {e}: {m}");
                return ExitCode::from(2);
            }
            tress_editor::preview_scene::EnvSource::File(e.into())
        });
    }
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(args.size)
            .with_min_inner_size([640.0, 400.0])
            .with_title("tress editor"),
        ..Default::default()
    };
    let screenshot = args.screenshot.clone();
    let result = eframe::run_native(
        "tress editor",
        native,
        Box::new(move |_cc| Ok(Box::new(Shell(app)))),
    );
    match result {
        Ok(()) => match screenshot {
            Some(p) if !p.is_file() => {
                eprintln!(
                    "tress-editor: the screenshot {} was not written",
                    p.display()
                );
                ExitCode::from(1)
            }
            _ => ExitCode::SUCCESS,
        },
        Err(e) => {
            eprintln!("tress-editor: cannot open a window: {e}");
            ExitCode::from(1)
        }
    }
}

/// eframe's view of the app.
struct Shell(EditorApp);

impl eframe::App for Shell {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.0.ui(ui);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::error::ErrorKind;

    fn args(v: &[&str]) -> Result<Args, clap::Error> {
        Args::try_parse_from(std::iter::once("tress-editor").chain(v.iter().copied()))
    }

    #[test]
    fn screenshot_arguments_parse() {
        let a = args(&["--screenshot", "o.png", "--size", "1024x640", "g.json"]).unwrap();
        assert_eq!(a.screenshot, Some(PathBuf::from("o.png")));
        assert_eq!(a.size, [1024.0, 640.0]);
        assert_eq!(a.graph, Some(PathBuf::from("g.json")));
        let d = args(&[]).unwrap();
        assert_eq!((d.graph, d.size, d.tidy), (None, [1280.0, 800.0], false));
    }

    #[test]
    fn bad_arguments_are_refused_with_a_reason() {
        let kind = |v: &[&str]| args(v).unwrap_err().kind();
        assert_eq!(
            kind(&["--screenshot", "o.png"]),
            ErrorKind::MissingRequiredArgument
        );
        let e = args(&["--size", "12x"]).unwrap_err().to_string();
        assert!(e.contains("--size") && e.contains("12x"), "{e}");
        let e = args(&["--size", "100x100"]).unwrap_err().to_string();
        assert!(e.contains("320..8192"), "{e}");
        assert_eq!(kind(&["--frobnicate"]), ErrorKind::UnknownArgument);
        assert_eq!(kind(&["a.json", "b.json"]), ErrorKind::UnknownArgument);
        assert_eq!(kind(&["--help"]), ErrorKind::DisplayHelp);
        assert_eq!(kind(&["--version"]), ErrorKind::DisplayVersion);
    }

    #[test]
    fn the_command_line_is_well_formed() {
        use clap::CommandFactory;
        Args::command().debug_assert();
    }
}
