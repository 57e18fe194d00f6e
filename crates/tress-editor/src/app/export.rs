//! File → Export material…: the current graph as WGSL, GLSL or MaterialX (tress-export), in a
//! small window whose state lives in egui's memory (no field on the app).

use super::EditorApp;
use egui::{Context, Id};
use std::path::{Path, PathBuf};
use tress_export::Format;

/// What the export window shows between frames.
#[derive(Clone, Debug)]
struct ExportState {
    format: Format,
    path: String,
    /// The last result: `Ok(written files)` or the error.
    result: Option<Result<String, String>>,
}

fn id() -> Id {
    Id::new("tress-export-window")
}

impl EditorApp {
    /// Opens the export window with a path beside the graph.
    pub(super) fn open_export(&mut self, ctx: &Context) {
        let stem = self
            .state
            .path
            .as_ref()
            .and_then(|p| p.file_stem())
            .map_or("material".to_string(), |s| s.to_string_lossy().to_string());
        let path = self.state.base_dir().join(format!("{stem}.wgsl"));
        let st = ExportState {
            format: Format::Wgsl,
            path: path.display().to_string(),
            result: None,
        };
        ctx.data_mut(|d| d.insert_temp(id(), st));
    }

    /// Draws the export window while it is open.
    pub(super) fn export_window(&mut self, ctx: &Context) {
        let Some(mut st) = ctx.data(|d| d.get_temp::<ExportState>(id())) else {
            return;
        };
        let mut open = true;
        let mut go = false;
        egui::Window::new("Export material")
            .open(&mut open)
            .collapsible(false)
            .show(ctx, |ui| {
                for f in Format::ALL {
                    if ui.radio(st.format == f, f.label()).clicked() && st.format != f {
                        st.format = f;
                        let p = PathBuf::from(st.path.trim());
                        st.path = p.with_extension(f.extension()).display().to_string();
                    }
                }
                ui.add(egui::TextEdit::singleline(&mut st.path).desired_width(420.0));
                go = ui.button("Export").clicked();
                match &st.result {
                    Some(Ok(m)) => {
                        ui.label(m);
                    }
                    Some(Err(e)) => {
                        ui.colored_label(egui::Color32::from_rgb(220, 80, 80), e);
                    }
                    None => {}
                }
            });
        if go {
            st.result = Some(self.export_to(st.format, Path::new(st.path.trim())));
        }
        ctx.data_mut(|d| {
            if open {
                d.insert_temp(id(), st);
            } else {
                d.remove::<ExportState>(id());
            }
        });
    }

    /// Exports the current graph to `path` (companions beside it), every file written
    /// atomically; nothing is written when the export fails.
    fn export_to(&self, format: Format, path: &Path) -> Result<String, String> {
        let compiled = tress_graph::compile(&self.state.doc, &self.state.base_dir())
            .map_err(|d| d.to_string().trim_end().to_string())?;
        let name = path
            .file_name()
            .ok_or_else(|| format!("{}: not a file name", path.display()))?
            .to_string_lossy()
            .to_string();
        let out = tress_export::export(&compiled, &self.state.doc, format, &name)
            .map_err(|e| e.to_string())?;
        let dir = path.parent().map(PathBuf::from).unwrap_or_default();
        let mut written = Vec::new();
        for (file, text) in &out.companions {
            let p = dir.join(file);
            crate::files::save_atomic(text, &p).map_err(|e| format!("{}: {e}", p.display()))?;
            written.push(p.display().to_string());
        }
        crate::files::save_atomic(&out.text, path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        written.insert(0, path.display().to_string());
        Ok(format!("wrote {}", written.join(", ")))
    }
}
