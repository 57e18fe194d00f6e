//! The File menu's work: new, open, save, recent files, autosave and recovery, and the
//! unsaved-changes guard in front of anything that would drop the document.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{Dialog, EditorApp, Pending};
use crate::canvas::Canvas;
use crate::files::Recovery;
use crate::state::EditorState;

impl EditorApp {
    pub(super) fn default_physical_graph(&self) -> Option<PathBuf> {
        let mut dirs = vec![self.state.base_dir(), PathBuf::from("graphs")];
        dirs.push(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../graphs"));
        dirs.into_iter()
            .map(|d| d.join("physical_brown.json"))
            .find(|p| p.is_file())
    }

    pub(super) fn remember_recent(&mut self, p: &Path) {
        self.config.push_recent(p);
        if let Some(dir) = &self.opts.config_dir {
            let _ = self.config.save(dir);
        }
    }

    /// New document, asking about unsaved changes first.
    pub fn file_new(&mut self) {
        self.guarded(Pending::New);
    }

    /// Opens a file, asking about unsaved changes first. A bad file shows its error and
    /// keeps the current document.
    pub fn file_open(&mut self, path: &Path) {
        self.guarded(Pending::Open(path.to_path_buf()));
    }

    /// Saves to the current file, or asks for a path. Returns true when saved.
    pub fn file_save(&mut self) -> bool {
        match self.state.path.clone() {
            Some(p) => self.save_to(&p),
            None => {
                self.dialog = Some(Dialog::SaveAs(self.suggest_path(), None));
                false
            }
        }
    }

    /// Saves to `path` (atomically) and makes it the current file. Returns true when saved.
    pub fn save_to(&mut self, path: &Path) -> bool {
        match self.state.save_as(path) {
            Ok(()) => {
                self.remember_recent(path);
                if let Some(dir) = &self.opts.config_dir {
                    Recovery::clear(dir);
                }
                true
            }
            Err(e) => {
                self.dialog = Some(Dialog::Error(format!(
                    "Could not save {}: {e}\nThe document is still open; nothing was lost.",
                    path.display()
                )));
                false
            }
        }
    }

    /// Asks to close; with unsaved changes the guard asks first.
    pub fn request_quit(&mut self) {
        self.guarded(Pending::Quit);
    }

    pub(super) fn suggest_path(&self) -> String {
        self.state
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{}.json", self.state.doc.name)))
            .display()
            .to_string()
    }

    pub(super) fn guarded(&mut self, p: Pending) {
        if self.state.is_dirty() {
            self.dialog = Some(Dialog::Unsaved(p));
        } else {
            self.carry_out(p);
        }
    }

    pub(super) fn carry_out(&mut self, p: Pending) {
        match p {
            Pending::New => self.replace_state(EditorState::new_document()),
            Pending::Open(path) => match EditorState::open(&path) {
                Ok(s) => {
                    self.remember_recent(&path);
                    self.replace_state(s);
                }
                Err(msg) => self.dialog = Some(Dialog::Error(msg)),
            },
            Pending::Quit => {
                if let Some(dir) = &self.opts.config_dir {
                    Recovery::clear(dir);
                }
                self.close_confirmed = true;
                self.quit = true;
            }
        }
    }

    pub(super) fn replace_state(&mut self, s: EditorState) {
        self.state = s;
        self.canvas = Canvas::from_document(&self.state.doc);
        self.view.physical_graph = self
            .view
            .physical_graph
            .clone()
            .or_else(|| self.default_physical_graph());
        if let Some(dir) = &self.opts.config_dir {
            Recovery::clear(dir);
        }
    }

    pub(super) fn autosave(&mut self) {
        let Some(dir) = self.opts.config_dir.clone() else {
            return;
        };
        if self.last_autosave.elapsed().as_secs_f64() < self.opts.autosave_every_s {
            return;
        }
        self.last_autosave = Instant::now();
        if !self.state.is_dirty() || self.autosaved_revision == Some(self.state.revision) {
            return;
        }
        let r = Recovery::now(self.state.path.clone(), self.state.doc.to_json_pretty());
        if r.write(&dir).is_ok() {
            self.autosaved_revision = Some(self.state.revision);
        }
    }

    /// Writes the recovery file now (what the periodic autosave does), for tests and exit.
    pub fn autosave_now(&mut self) -> std::io::Result<()> {
        let Some(dir) = self.opts.config_dir.clone() else {
            return Ok(());
        };
        Recovery::now(self.state.path.clone(), self.state.doc.to_json_pretty()).write(&dir)
    }

    /// Takes a recovery record back: its document becomes the (unsaved) current one.
    pub fn recover(&mut self, r: &Recovery) {
        match tress_graph::load_str(&r.document, "recovery") {
            Ok(doc) => {
                let mut s = EditorState::from_document(doc, r.path.clone());
                s.mark_unsaved();
                s.status = "Recovered unsaved changes from the autosave".into();
                self.state = s;
                self.canvas = Canvas::from_document(&self.state.doc);
            }
            Err(d) => {
                self.dialog = Some(Dialog::Error(format!("The recovery file is damaged:\n{d}")))
            }
        }
    }
}
