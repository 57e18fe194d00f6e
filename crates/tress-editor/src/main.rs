//! `tress-editor [GRAPH.json]` and `tress-editor --screenshot OUT.png [--size WxH] GRAPH.json`.

use std::path::PathBuf;
use std::process::ExitCode;

use tress_editor::{AppOptions, EditorApp, EditorState};

const USAGE: &str = "usage: tress-editor [--tidy] [GRAPH.json]
       tress-editor --screenshot OUT.png [--size WxH] [--tidy] GRAPH.json
  --tidy   lay the nodes out again after opening (an undoable edit)";

#[derive(Debug)]
struct Args {
    graph: Option<PathBuf>,
    screenshot: Option<PathBuf>,
    size: [f32; 2],
    tidy: bool,
}

fn parse_args(mut it: impl Iterator<Item = String>) -> Result<Args, String> {
    let mut a = Args {
        graph: None,
        screenshot: None,
        size: [1280.0, 800.0],
        tidy: false,
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "-h" | "--help" => return Err(USAGE.into()),
            "--screenshot" => {
                let v = it.next().ok_or("--screenshot needs an output PNG path")?;
                a.screenshot = Some(PathBuf::from(v));
            }
            "--tidy" => a.tidy = true,
            "--size" => {
                let v = it.next().ok_or("--size needs WxH, e.g. 1280x800")?;
                a.size = parse_size(&v)?;
            }
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`\n{USAGE}")),
            s => {
                if a.graph.is_some() {
                    return Err(format!("more than one graph given (`{s}`)\n{USAGE}"));
                }
                a.graph = Some(PathBuf::from(s));
            }
        }
    }
    if a.screenshot.is_some() && a.graph.is_none() {
        return Err(format!("--screenshot needs a GRAPH.json\n{USAGE}"));
    }
    Ok(a)
}

fn parse_size(v: &str) -> Result<[f32; 2], String> {
    let (w, h) = v
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("--size `{v}`: expected WxH, e.g. 1280x800"))?;
    let p = |s: &str| -> Result<f32, String> {
        match s.trim().parse::<u32>() {
            Ok(n) if (320..=8192).contains(&n) => Ok(n as f32),
            _ => Err(format!(
                "--size `{v}`: each side must be a whole number in 320..8192"
            )),
        }
    };
    Ok([p(w)?, p(h)?])
}

fn main() -> ExitCode {
    let args = match parse_args(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("tress-editor: {e}");
            return ExitCode::from(2);
        }
    };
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

    fn args(v: &[&str]) -> Result<Args, String> {
        parse_args(v.iter().map(|s| s.to_string()))
    }

    #[test]
    fn screenshot_arguments_parse() {
        let a = args(&["--screenshot", "o.png", "--size", "1024x640", "g.json"]).unwrap();
        assert_eq!(a.screenshot, Some(PathBuf::from("o.png")));
        assert_eq!(a.size, [1024.0, 640.0]);
        assert_eq!(a.graph, Some(PathBuf::from("g.json")));
    }

    #[test]
    fn bad_arguments_are_refused_with_a_reason() {
        assert!(args(&["--screenshot", "o.png"])
            .unwrap_err()
            .contains("needs a GRAPH"));
        assert!(args(&["--size", "12x"]).unwrap_err().contains("--size"));
        assert!(args(&["--size", "100x100"])
            .unwrap_err()
            .contains("320..8192"));
        assert!(args(&["--frobnicate"])
            .unwrap_err()
            .contains("unknown option"));
        assert!(args(&["a.json", "b.json"])
            .unwrap_err()
            .contains("more than one"));
    }
}
