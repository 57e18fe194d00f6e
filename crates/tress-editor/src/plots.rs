//! Live lobe plots (tress-plot) on a background thread: the plot panel's azimuthal and
//! longitudinal plots of the current material, and a small azimuthal swatch per lobe node.
//! Each plot is keyed by what it depends on, and re-plotted only when that changes.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use serde_json::json;
use tress_graph::registry::{self, PortType};
use tress_graph::{Document, InputValue, NodeDoc, ShadingContext};
use tress_plot::{LobeSel, PlotKind, PlotOptions};
use tress_shading::material::Material;

/// Side of a node swatch, pixels (drawn at this size, shown at 96 points).
pub const SWATCH_PX: u32 = 128;

/// Which picture a plot is.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlotSlot {
    /// The panel's azimuthal plot.
    Azimuthal,
    /// The panel's longitudinal plot.
    Longitudinal,
    /// The panel's heat map of P over (φ, θ_o) at θ_i (drawn only while shown).
    Heatmap,
    /// The panel's dual-scattering terms over θ (drawn only while shown).
    Dual,
    /// The swatch on the lobe node with this id.
    Swatch(String),
}

/// One plotting request: the document and the panel settings.
#[derive(Clone)]
pub struct PlotRequest {
    /// The document to plot.
    pub doc: Document,
    /// Folder relative paths resolve against.
    pub base_dir: PathBuf,
    /// Incident inclination of the panel plots, degrees.
    pub theta_i_deg: f32,
    /// Panel plot size, pixels.
    pub panel_px: [u32; 2],
    /// A second material drawn dashed on the same axes (the physical A/B partner).
    pub compare: Option<Document>,
    /// The plot the panel shows: the heat map and the dual plot cost more than the curves,
    /// so they are drawn only while shown.
    pub shown: PlotSlot,
}

/// A finished plot, or why there is none.
pub struct PlotResult {
    /// Which picture.
    pub slot: PlotSlot,
    /// The image (None: the slot should go away, e.g. a deleted node's swatch).
    pub image: Option<Result<egui::ColorImage, String>>,
}

/// The plotting thread and its mailbox.
pub struct PlotWorker {
    tx: Option<Sender<PlotRequest>>,
    results: Arc<Mutex<Vec<PlotResult>>>,
    thread: Option<JoinHandle<()>>,
}

impl PlotWorker {
    /// Starts the thread; `wake` is called when results are ready.
    pub fn start(wake: impl Fn() + Send + Sync + 'static) -> Self {
        let (tx, rx) = mpsc::channel();
        let results = Arc::new(Mutex::new(Vec::new()));
        let r2 = results.clone();
        let thread = std::thread::Builder::new()
            .name("tress-plots".into())
            .spawn(move || plot_loop(rx, r2, wake))
            .ok();
        PlotWorker {
            tx: Some(tx),
            results,
            thread,
        }
    }

    /// Queues a request (the worker skips to the newest one).
    pub fn request(&self, r: PlotRequest) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(r);
        }
    }

    /// Takes the finished plots.
    pub fn poll(&self) -> Vec<PlotResult> {
        self.results
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }
}

impl Drop for PlotWorker {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn plot_loop(rx: Receiver<PlotRequest>, out: Arc<Mutex<Vec<PlotResult>>>, wake: impl Fn()) {
    // What each slot was last drawn from: a slot is re-plotted only when this changes.
    let mut drawn: HashMap<PlotSlot, String> = HashMap::new();
    while let Ok(mut req) = rx.recv() {
        while let Ok(newer) = rx.try_recv() {
            req = newer;
        }
        let jobs = plan(&req);
        let live: Vec<PlotSlot> = jobs.iter().map(|j| j.0.clone()).collect();
        let mut results = Vec::new();
        for slot in drawn.keys() {
            if !live.contains(slot) {
                results.push(PlotResult {
                    slot: slot.clone(),
                    image: None,
                });
            }
        }
        drawn.retain(|s, _| live.contains(s));
        for (slot, key, job) in jobs {
            if drawn.get(&slot) == Some(&key) {
                continue;
            }
            let image = job.run(&req.base_dir);
            drawn.insert(slot.clone(), key);
            results.push(PlotResult {
                slot,
                image: Some(image),
            });
            // Publish as we go so the panel fills in while swatches are still drawn.
            if let Ok(mut o) = out.lock() {
                o.append(&mut results);
            }
            wake();
        }
        if !results.is_empty() {
            if let Ok(mut o) = out.lock() {
                o.append(&mut results);
            }
            wake();
        }
    }
}

/// One plot to draw: a (mini) document and the plot options.
struct PlotJob {
    doc: Document,
    compare: Option<Document>,
    opts: PlotOptions,
}

impl PlotJob {
    fn run(&self, base_dir: &std::path::Path) -> Result<egui::ColorImage, String> {
        let m = material_of(&self.doc, base_dir)?;
        let c = match &self.compare {
            Some(d) => Some(material_of(d, base_dir)?),
            None => None,
        };
        let c = c.as_ref().map(plot_material);
        let pm = tress_plot::plot(&plot_material(&m), c.as_ref(), &self.opts)
            .map_err(|e| e.to_string())?;
        Ok(egui::ColorImage::from_rgba_premultiplied(
            [pm.width() as usize, pm.height() as usize],
            pm.data(),
        ))
    }
}

/// The material in the plot crate's terms (the same shape; kept as a conversion so the
/// editor builds whether tress-plot re-exports the shading crate's type or mirrors it).
#[allow(clippy::clone_on_copy)]
pub fn plot_material(m: &Material) -> tress_plot::Material {
    match m {
        Material::Afc(a) => tress_plot::Material::Afc(a.clone()),
        Material::Physical { params, multiple } => tress_plot::Material::Physical {
            params: params.clone(),
            multiple: multiple.clone(),
        },
    }
}

/// The material a document compiles to (at the root of strand 0 when it varies).
pub fn material_of(doc: &Document, base_dir: &std::path::Path) -> Result<Material, String> {
    let c = tress_graph::compile(doc, base_dir).map_err(|d| d.to_string())?;
    Ok(match c.constant_material() {
        Some(m) => *m,
        None => c.material_at(&ShadingContext::default()),
    })
}

/// What decides a document's look, as a string to compare: the document without its editor
/// state (positions, view) and its name. The preview and the plot workers both key on it, so
/// moving a node or renaming the material re-renders neither.
pub(crate) fn material_key(doc: &Document) -> String {
    let mut d = doc.clone();
    d.editor = serde_json::Value::Null;
    d.name.clear();
    d.to_json_pretty()
}

fn plan(req: &PlotRequest) -> Vec<(PlotSlot, String, PlotJob)> {
    let mut jobs = Vec::new();
    let key = material_key(&req.doc);
    let ckey = req.compare.as_ref().map(material_key).unwrap_or_default();
    let mut panels = vec![
        (PlotSlot::Azimuthal, PlotKind::Azimuthal, req.panel_px[1]),
        (
            PlotSlot::Longitudinal,
            PlotKind::Longitudinal,
            req.panel_px[1] * 3 / 4,
        ),
    ];
    match req.shown {
        PlotSlot::Heatmap => panels.push((PlotSlot::Heatmap, PlotKind::Heatmap, req.panel_px[1])),
        // At the full panel height, like the heat map: at three quarters of it the plot fell
        // below the size that gets tick labels, captions and a legend, and could not be read.
        PlotSlot::Dual => panels.push((PlotSlot::Dual, PlotKind::Dual, req.panel_px[1])),
        _ => {}
    }
    for (slot, kind, h) in panels {
        let mut opts = PlotOptions::new(kind, req.panel_px[0], h);
        opts.theta_i_deg = req.theta_i_deg;
        opts.show_sum = kind == PlotKind::Azimuthal;
        jobs.push((
            slot,
            format!("{key}|{ckey}|{}|{:?}", req.theta_i_deg, req.panel_px),
            PlotJob {
                doc: req.doc.clone(),
                compare: req.compare.clone(),
                opts,
            },
        ));
    }
    for n in &req.doc.nodes {
        if let Some((mini, lobe)) = lobe_swatch_doc(&req.doc, n) {
            let mut opts = PlotOptions::new(PlotKind::Azimuthal, SWATCH_PX, SWATCH_PX);
            opts.lobe = lobe;
            let k = material_key(&mini);
            jobs.push((
                PlotSlot::Swatch(n.id.clone()),
                k,
                PlotJob {
                    doc: mini,
                    compare: None,
                    opts,
                },
            ));
        }
    }
    jobs
}

/// For a lobe node: a document whose output shows only that lobe, and the lobe to plot. The
/// node's own inputs (and the maps feeding them) are kept; the real output is replaced.
pub fn lobe_swatch_doc(doc: &Document, node: &NodeDoc) -> Option<(Document, LobeSel)> {
    let t = registry::find(&node.kind)?;
    let kind = t.outputs.iter().find_map(|o| match o.ty {
        PortType::Lobe(k) => Some(k),
        _ => None,
    })?;
    let out_t = registry::find("hair_material")?;
    let input = out_t.inputs.iter().find(|i| i.ty == PortType::Lobe(kind))?;
    let lobe = match kind {
        registry::LobeKind::R => LobeSel::R,
        registry::LobeKind::Tt => LobeSel::Tt,
        registry::LobeKind::Trt => LobeSel::Trt,
        registry::LobeKind::Glints => LobeSel::Glint,
    };
    let mut mini = doc.clone();
    mini.nodes
        .retain(|n| registry::find(&n.kind).is_none_or(|t| !t.is_output()));
    let out_id = crate::state::unique_id(&mini, "swatch_out");
    let mut inputs = BTreeMap::new();
    inputs.insert(
        input.name.to_string(),
        InputValue::Link {
            from: node.id.clone(),
            output: None,
        },
    );
    mini.nodes.push(NodeDoc {
        id: out_id,
        kind: "hair_material".into(),
        inputs,
    });
    mini.editor = json!(null);
    Some((mini, lobe))
}
