//! tress-editor: the node-graph look-dev app, a thin shell over tress-graph (document,
//! registry, validation, compiler), tress-render (progressive preview), tress-plot (lobe
//! plots) and tress-hair (the preview groom).
//!
//! The app state lives in plain structs ([`state::EditorState`] for the document, undo and
//! selection; [`app::EditorApp`] for panels, workers and dialogs) so tests can drive it
//! with or without a window.

pub mod app;
pub mod canvas;
pub mod clip_json;
pub mod doc_index;
pub mod files;
pub mod fit;
pub mod plots;
pub mod ports;
pub mod preview;
pub mod preview_scene;
pub mod render_glue;
pub mod state;
pub mod viewer;
pub mod widgets;

pub use app::{AppOptions, EditorApp};
pub use state::EditorState;
