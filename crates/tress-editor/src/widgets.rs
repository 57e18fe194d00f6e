//! Inline widgets for node inputs, read from the registry: sliders over the soft range with
//! typed entry beyond it, degrees shown as degrees, linear color pickers, enum pickers.
//! Every change goes through [`EditorState::set_input`] (one undo step per gesture).

use egui::{Color32, RichText, SliderClamping, Ui};
use tress_graph::registry::{DefaultValue, InputDef, PortType, Unit};
use tress_graph::InputValue;

use crate::state::EditorState;

/// The color of error text and error frames.
pub const ERROR_COLOR: Color32 = Color32::from_rgb(255, 95, 85);
/// The color of warnings (amber: the graph still works).
pub const WARNING_COLOR: Color32 = Color32::from_rgb(240, 190, 60);

/// The input's value as the document gives it, else the registry default (None for unset).
pub fn current_value(state: &EditorState, node: &str, def: &InputDef) -> Option<InputValue> {
    if let Some(v) = state.node(node).and_then(|n| n.inputs.get(def.name)) {
        return Some(v.clone());
    }
    default_value(def)
}

/// The registry default as a document value.
pub fn default_value(def: &InputDef) -> Option<InputValue> {
    match def.default {
        DefaultValue::Float(f) => Some(InputValue::Float(f)),
        DefaultValue::Color(c) => Some(InputValue::Color(c)),
        DefaultValue::Bool(b) => Some(InputValue::Bool(b)),
        DefaultValue::Enum(e) => Some(InputValue::Enum(e.to_string())),
        _ => None,
    }
}

/// Clamps to the input's hard range (values past it are errors; the soft range is only the
/// slider's travel, so beyond-physical values stay legal). Integer inputs round.
pub fn clamp_hard(def: &InputDef, v: f64) -> f64 {
    let (lo, hi) = def.hard_range;
    let v = if def.integer { v.round() } else { v };
    if v.is_nan() {
        return lo.max(0.0).min(hi);
    }
    v.clamp(lo, hi)
}

/// Linear RGB as an egui color for swatches (sRGB-encoded for display).
pub fn linear_to_color32(c: [f64; 3]) -> Color32 {
    let e = |v: f64| crate::preview::linear_to_srgb8(v as f32);
    Color32::from_rgb(e(c[0]), e(c[1]), e(c[2]))
}

/// Whether the input is currently fed by a wire.
pub fn is_linked(state: &EditorState, node: &str, input: &str) -> bool {
    state
        .node(node)
        .and_then(|n| n.inputs.get(input))
        .is_some_and(|v| matches!(v, InputValue::Link { .. }))
}

/// Draws the editing widget for one literal input. `wide` is the inspector layout (labels,
/// numeric color channels); otherwise the compact in-node layout.
pub fn input_widget(ui: &mut Ui, state: &mut EditorState, node: &str, def: &InputDef, wide: bool) {
    let coalesce = ui.input(|i| i.pointer.any_down());
    let value = current_value(state, node, def);
    let set = |state: &mut EditorState, v: Option<InputValue>| {
        state.set_input(node, def.name, v, coalesce);
    };
    match (def.ty, &value) {
        (PortType::Color, _) | (PortType::Value, Some(InputValue::Color(_))) => {
            let c = match value {
                Some(InputValue::Color(c)) => c,
                Some(InputValue::Float(f)) => [f, f, f],
                _ => [0.0; 3],
            };
            if let Some(c2) = color_widget(ui, node, def, c, wide) {
                set(state, Some(InputValue::Color(c2)));
            }
            if def.ty == PortType::Value
                && wide
                && ui
                    .small_button("as number")
                    .on_hover_text("use a single number")
                    .clicked()
            {
                set(state, Some(InputValue::Float((c[0] + c[1] + c[2]) / 3.0)));
            }
        }
        (PortType::Float | PortType::Value, _) => {
            let mut v = match value {
                Some(InputValue::Float(f)) => f,
                _ => match def.default {
                    DefaultValue::Float(f) => f,
                    _ => 0.0,
                },
            };
            let (mut lo, mut hi) = def.soft_range;
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                (lo, hi) = (0.0, 1.0);
            }
            let mut slider = egui::Slider::new(&mut v, lo..=hi)
                .clamping(SliderClamping::Never)
                .max_decimals(if def.integer { 0 } else { 3 });
            if def.integer {
                slider = slider.step_by(1.0).integer();
            }
            if def.unit == Unit::Degrees {
                slider = slider.suffix("°");
            }
            if wide {
                slider = slider.text(def.name);
            }
            let r = ui.add(slider).on_hover_text(def.doc);
            if r.changed() {
                set(state, Some(InputValue::Float(clamp_hard(def, v))));
            }
            if def.ty == PortType::Value
                && wide
                && ui
                    .small_button("as color")
                    .on_hover_text("use an RGB color")
                    .clicked()
            {
                set(state, Some(InputValue::Color([v, v, v])));
            }
        }
        (PortType::Bool, _) => {
            let mut b = matches!(value, Some(InputValue::Bool(true)));
            let text = if wide { def.name } else { "" };
            if ui.checkbox(&mut b, text).on_hover_text(def.doc).changed() {
                set(state, Some(InputValue::Bool(b)));
            }
        }
        (PortType::Enum(options), _) => {
            let cur = match &value {
                Some(InputValue::Enum(s)) => s.clone(),
                _ => options.first().map(|s| s.to_string()).unwrap_or_default(),
            };
            let mut chosen = None;
            egui::ComboBox::from_id_salt(("enum", node, def.name, wide))
                .selected_text(cur.as_str())
                .show_ui(ui, |ui| {
                    for o in options.iter() {
                        if ui.selectable_label(cur == *o, *o).clicked() && cur != *o {
                            chosen = Some(o.to_string());
                        }
                    }
                })
                .response
                .on_hover_text(def.doc);
            if let Some(c) = chosen {
                state.set_input(node, def.name, Some(InputValue::Enum(c)), false);
            }
        }
        (PortType::File, _) => {
            let mut s = match &value {
                Some(InputValue::Enum(s)) => s.clone(),
                _ => String::new(),
            };
            let r = ui.add(
                egui::TextEdit::singleline(&mut s)
                    .hint_text("path/to/map.png")
                    .desired_width(if wide { 200.0 } else { 120.0 }),
            );
            if r.changed() {
                // Typing is one step per field visit, not per key.
                state.set_input(node, def.name, Some(InputValue::Enum(s)), true);
            }
            if r.lost_focus() {
                state.end_coalescing();
            }
        }
        _ => {
            ui.label(RichText::new("not connected").weak().italics());
        }
    }
}

/// A linear color: the picker swatch, plus (wide) one number per channel so values beyond 1
/// (beyond-physical colors) can be typed. Returns the new color when it changed.
fn color_widget(
    ui: &mut Ui,
    node: &str,
    def: &InputDef,
    c: [f64; 3],
    wide: bool,
) -> Option<[f64; 3]> {
    let mut changed = None;
    let over = c.iter().any(|v| *v > 1.0);
    let mut f = [c[0] as f32, c[1] as f32, c[2] as f32];
    ui.horizontal(|ui| {
        // The picker works in 0..1; past that it shows the clamped color and leaves the
        // typed values alone until the user picks.
        let r = ui.color_edit_button_rgb(&mut f).on_hover_text(format!(
            "{}\nlinear [{:.3}, {:.3}, {:.3}]",
            def.doc, c[0], c[1], c[2]
        ));
        if r.changed() {
            changed = Some([f[0] as f64, f[1] as f64, f[2] as f64]);
        }
        if wide {
            let mut cc = changed.unwrap_or(c);
            let mut any = false;
            for (k, ch) in ["r", "g", "b"].iter().enumerate() {
                any |= ui
                    .add(
                        egui::DragValue::new(&mut cc[k])
                            .speed(0.005)
                            .range(0.0..=f64::INFINITY)
                            .max_decimals(3)
                            .prefix(format!("{ch} ")),
                    )
                    .changed();
            }
            if any {
                changed = Some(cc);
            }
            ui.label(def.name);
        } else if over {
            ui.label(
                RichText::new(format!("×{:.1}", c.iter().cloned().fold(0.0, f64::max))).small(),
            )
            .on_hover_text("beyond-physical color (channels above 1)");
        }
    });
    let _ = node;
    changed
}

/// Shows the diagnostics of one input (compact: an icon with the message on hover).
pub fn input_errors(ui: &mut Ui, state: &EditorState, node: &str, input: &str, wide: bool) {
    for d in state.input_diagnostics(node, input) {
        if wide {
            ui.colored_label(ERROR_COLOR, format!("⚠ {}", d.message));
        } else {
            ui.colored_label(ERROR_COLOR, "⚠").on_hover_text(&d.message);
        }
    }
    let warnings = state
        .warnings
        .iter()
        .filter(|d| d.node.as_deref() == Some(node) && d.input.as_deref() == Some(input));
    for d in warnings {
        if wide {
            ui.colored_label(WARNING_COLOR, format!("⚠ {}", d.message));
        } else {
            ui.colored_label(WARNING_COLOR, "⚠")
                .on_hover_text(&d.message);
        }
    }
}
