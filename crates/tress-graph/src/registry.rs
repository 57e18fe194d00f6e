//! The node vocabulary as data: every node type, its typed inputs (defaults, soft and hard
//! ranges, units, docs) and its outputs, in one declarative table.
//!
//! Validation, the compiler, the editor's palette and its inline widgets all read this table,
//! so a node is described exactly once. Defaults equal the shading crate's defaults
//! (`AfcParams::default()`, `MultipleParams::default()`, `PhysicalParams::default()`); a test
//! checks that they stay equal.

/// The hard bound of every number that is otherwise unbounded (intensities, colors, shifts,
/// math values): a few such inputs multiplied stay far inside f32 (intensities near 1e38 gave
/// NaN pixels), and no look needs more. Equal to `tress_shading::MAX_MAGNITUDE`.
pub const MAX_MAGNITUDE: f64 = 1e6;
const INF: f64 = MAX_MAGNITUDE;
use tress_shading::afc::{
    DEFAULT_R_INTENSITY, DEFAULT_R_SHIFT_DEG, DEFAULT_R_WIDTH_DEG, DEFAULT_TRT_INTENSITY,
    DEFAULT_TT_INTENSITY,
};
use tress_shading::dual::{DEFAULT_D_B, DEFAULT_D_F};

// Marschner's relations of model.md §3, from the shading crate's constants (f32 → f64 is exact,
// so a compiled default is bit-identical to `AfcParams::default()`).
const R_INTENSITY: f64 = DEFAULT_R_INTENSITY as f64;
const TT_INTENSITY: f64 = DEFAULT_TT_INTENSITY as f64;
const TRT_INTENSITY: f64 = DEFAULT_TRT_INTENSITY as f64;
const R_SHIFT: f64 = DEFAULT_R_SHIFT_DEG as f64;
const R_WIDTH: f64 = DEFAULT_R_WIDTH_DEG as f64;
const TT_SHIFT: f64 = (-0.5 * DEFAULT_R_SHIFT_DEG) as f64;
const TT_WIDTH: f64 = (0.5 * DEFAULT_R_WIDTH_DEG) as f64;
const TRT_SHIFT: f64 = (-1.5 * DEFAULT_R_SHIFT_DEG) as f64;
const TRT_WIDTH: f64 = (2.0 * DEFAULT_R_WIDTH_DEG) as f64;

/// Which AFC lobe a lobe node describes (a lobe input accepts only its own kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LobeKind {
    /// The primary highlight R.
    R,
    /// The transmission TT.
    Tt,
    /// The secondary highlight TRT minus glints.
    Trt,
    /// The glints.
    Glints,
}

impl LobeKind {
    /// The lobe's display name ("R", "TT", "TRT", "glints").
    pub fn label(self) -> &'static str {
        match self {
            LobeKind::R => "R",
            LobeKind::Tt => "TT",
            LobeKind::Trt => "TRT",
            LobeKind::Glints => "glints",
        }
    }
}

/// The type of a port: what a literal must be, and which outputs may link to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PortType {
    /// A number (a float output may also feed a color or value input: promotion to gray).
    Float,
    /// A linear RGB color.
    Color,
    /// A boolean switch (literal only).
    Bool,
    /// One of a fixed list of strings (literal only).
    Enum(&'static [&'static str]),
    /// A link to a lobe node of the given kind (link only).
    Lobe(LobeKind),
    /// A link to a `dual_scattering` node (link only).
    Multiple,
    /// A link to a `coupling` node (link only).
    Coupling,
    /// A complete material (the output of `hair_material` / `physical_hair`).
    Material,
    /// A file path relative to the graph file's directory (a string literal, e.g. a texture).
    File,
    /// A float or a color: the node works per channel, and its outputs of this type are colors
    /// as soon as one of its `Value` inputs is a color (literal or link), floats otherwise.
    Value,
}

impl PortType {
    /// Whether this input may be given as a link `{"from": ..}`.
    pub fn accepts_link(self) -> bool {
        matches!(
            self,
            PortType::Float
                | PortType::Color
                | PortType::Value
                | PortType::Lobe(_)
                | PortType::Multiple
                | PortType::Coupling
        )
    }

    /// Whether this input may be given as a literal value.
    pub fn accepts_literal(self) -> bool {
        matches!(
            self,
            PortType::Float
                | PortType::Color
                | PortType::Value
                | PortType::Bool
                | PortType::Enum(_)
                | PortType::File
        )
    }

    /// Whether an output of type `from` may be wired into an input of this type: an exact
    /// match, float → color / value promotion, or color → value. An unresolved `Value` output
    /// (as the registry lists it) may feed float, color and value inputs: validation resolves
    /// it and refuses a color reaching a float input, naming both ends.
    pub fn can_link_from(self, from: PortType) -> bool {
        match (from, self) {
            (a, b) if a == b && b.accepts_link() => true,
            (PortType::Float, PortType::Color | PortType::Value) => true,
            (PortType::Color, PortType::Value) => true,
            (PortType::Value, PortType::Color | PortType::Float) => true,
            _ => false,
        }
    }

    /// A short human name used in messages ("a number", "a color", "an R lobe", ...).
    pub fn describe(self) -> String {
        match self {
            PortType::Float => "a number".into(),
            PortType::Color => "a color".into(),
            PortType::Bool => "a boolean".into(),
            PortType::Enum(v) => format!("one of {}", quoted_list(v)),
            PortType::Lobe(LobeKind::R) => "a link to an R lobe node".into(),
            PortType::Lobe(LobeKind::Glints) => "a link to a glints node".into(),
            PortType::Lobe(k) => format!("a link to a {} lobe node", k.label()),
            PortType::Multiple => "a link to a dual_scattering node".into(),
            PortType::Coupling => "a link to a coupling node".into(),
            PortType::Material => "a material".into(),
            PortType::File => "a file path (string)".into(),
            PortType::Value => "a number or a color".into(),
        }
    }
}

/// `"a", "b", "c"` for messages.
pub(crate) fn quoted_list(v: &[&str]) -> String {
    v.iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The value an input takes when the document leaves it out.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DefaultValue {
    /// A number.
    Float(f64),
    /// A linear RGB color.
    Color([f64; 3]),
    /// A boolean.
    Bool(bool),
    /// An enum choice.
    Enum(&'static str),
    /// No value: the input is off / unset (unconnected lobe links, optional colors such as the
    /// glint color that follows TRT when unset, a texture's file which must be given).
    None,
}

/// The unit of a numeric input, for display and typed entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Unit {
    /// A plain number (color, intensity, factor, ...).
    None,
    /// An angle in degrees (shifts, widths, glint angles, hue).
    Degrees,
}

/// One input of a node type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputDef {
    /// Input name as written in the JSON `inputs` object.
    pub name: &'static str,
    /// What it accepts.
    pub ty: PortType,
    /// Value taken when the input is left out.
    pub default: DefaultValue,
    /// Slider range of the editor (values beyond it are legal: typed entry).
    pub soft_range: (f64, f64),
    /// Values outside this closed range are errors (per channel for colors).
    pub hard_range: (f64, f64),
    /// Unit for display.
    pub unit: Unit,
    /// Whether only whole numbers are legal (seeds, octave counts).
    pub integer: bool,
    /// One-line explanation for tooltips and docs.
    pub doc: &'static str,
}

impl InputDef {
    /// Whether this input may be linked (whole-number inputs such as seeds are literal only:
    /// a varying seed would change the random stream itself).
    pub fn accepts_link(&self) -> bool {
        self.ty.accepts_link() && !self.integer
    }

    /// Whether this input is an angle in degrees.
    pub fn is_degrees(&self) -> bool {
        self.unit == Unit::Degrees
    }
}

/// One output of a node type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputDef {
    /// Output port name (the `output` of a link).
    pub name: &'static str,
    /// What it produces.
    pub ty: PortType,
    /// One-line explanation.
    pub doc: &'static str,
}

/// A node type: its name in the JSON `type` field, palette category, docs and ports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeType {
    /// The `type` string of the JSON format.
    pub name: &'static str,
    /// Palette category: "output", "lobe", "multiple", "constant", "map".
    pub category: &'static str,
    /// One-paragraph explanation.
    pub doc: &'static str,
    /// Inputs in display order.
    pub inputs: &'static [InputDef],
    /// Outputs in display order.
    pub outputs: &'static [OutputDef],
}

impl NodeType {
    /// The input definition called `name`.
    pub fn input(&self, name: &str) -> Option<&'static InputDef> {
        self.inputs.iter().find(|i| i.name == name)
    }

    /// The output definition called `name`.
    pub fn output(&self, name: &str) -> Option<&'static OutputDef> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// Whether this node is a material output (`hair_material` or `physical_hair`).
    pub fn is_output(&self) -> bool {
        self.outputs.iter().any(|o| o.ty == PortType::Material)
    }
}

/// Every node type, in palette order.
pub fn node_types() -> &'static [NodeType] {
    NODE_TYPES
}

/// The node type called `name` (the JSON `type` string).
pub fn find(name: &str) -> Option<&'static NodeType> {
    NODE_TYPES.iter().find(|t| t.name == name)
}

/// Names of the palette categories, in display order.
pub const CATEGORIES: &[&str] = &["output", "lobe", "multiple", "constant", "map"];

/// The enum choices of `math.operation`.
pub const MATH_OPS: &[&str] = &[
    "add", "subtract", "multiply", "divide", "power", "min", "max", "clamp",
];
/// The enum choices of `texture.wrap`.
pub const WRAP_MODES: &[&str] = &["repeat", "clamp", "mirror"];
/// The enum choices of `dual_scattering.normalization`.
pub const NORMALIZATIONS: &[&str] = &["bound", "unit"];
/// The enum choices of `strand_gradient.interpolation`.
pub const INTERPOLATIONS: &[&str] = &["linear", "smooth"];

const SEED_MAX: f64 = u32::MAX as f64;

const fn color(name: &'static str, default: [f64; 3], doc: &'static str) -> InputDef {
    InputDef {
        name,
        ty: PortType::Color,
        default: DefaultValue::Color(default),
        soft_range: (0.0, 1.0),
        hard_range: (0.0, INF),
        unit: Unit::None,
        integer: false,
        doc,
    }
}

const fn float(
    name: &'static str,
    default: f64,
    soft: (f64, f64),
    hard: (f64, f64),
    doc: &'static str,
) -> InputDef {
    InputDef {
        name,
        ty: PortType::Float,
        default: DefaultValue::Float(default),
        soft_range: soft,
        hard_range: hard,
        unit: Unit::None,
        integer: false,
        doc,
    }
}

const fn value(name: &'static str, default: f64, soft: (f64, f64), doc: &'static str) -> InputDef {
    InputDef {
        name,
        ty: PortType::Value,
        default: DefaultValue::Float(default),
        soft_range: soft,
        hard_range: (-INF, INF),
        unit: Unit::None,
        integer: false,
        doc,
    }
}

const fn deg(
    name: &'static str,
    default: f64,
    soft: (f64, f64),
    hard: (f64, f64),
    doc: &'static str,
) -> InputDef {
    InputDef {
        name,
        ty: PortType::Float,
        default: DefaultValue::Float(default),
        soft_range: soft,
        hard_range: hard,
        unit: Unit::Degrees,
        integer: false,
        doc,
    }
}

const fn intensity(default: f64, doc: &'static str) -> InputDef {
    float("intensity", default, (0.0, 1.0), (0.0, INF), doc)
}

const fn shift(default: f64) -> InputDef {
    deg(
        "shift",
        default,
        (-20.0, 20.0),
        (-INF, INF),
        "longitudinal shift of the lobe center (degrees; negative moves it toward the root)",
    )
}

const fn width(name: &'static str, default: f64, doc: &'static str) -> InputDef {
    deg(name, default, (0.0, 30.0), (0.0, INF), doc)
}

const fn seed(doc: &'static str) -> InputDef {
    InputDef {
        name: "seed",
        ty: PortType::Float,
        default: DefaultValue::Float(0.0),
        soft_range: (0.0, 100.0),
        hard_range: (0.0, SEED_MAX),
        unit: Unit::None,
        integer: true,
        doc,
    }
}

const fn link(name: &'static str, ty: PortType, doc: &'static str) -> InputDef {
    InputDef {
        name,
        ty,
        default: DefaultValue::None,
        soft_range: (0.0, 0.0),
        hard_range: (-INF, INF),
        unit: Unit::None,
        integer: false,
        doc,
    }
}

const fn choice(
    name: &'static str,
    choices: &'static [&'static str],
    default: &'static str,
    doc: &'static str,
) -> InputDef {
    InputDef {
        name,
        ty: PortType::Enum(choices),
        default: DefaultValue::Enum(default),
        soft_range: (0.0, 0.0),
        hard_range: (-INF, INF),
        unit: Unit::None,
        integer: false,
        doc,
    }
}

const fn boolean(name: &'static str, default: bool, doc: &'static str) -> InputDef {
    InputDef {
        name,
        ty: PortType::Bool,
        default: DefaultValue::Bool(default),
        soft_range: (0.0, 1.0),
        hard_range: (-INF, INF),
        unit: Unit::None,
        integer: false,
        doc,
    }
}

const fn out(name: &'static str, ty: PortType, doc: &'static str) -> OutputDef {
    OutputDef { name, ty, doc }
}

const WHITE: [f64; 3] = [1.0, 1.0, 1.0];
const BLACK: [f64; 3] = [0.0, 0.0, 0.0];

// Defaults below are the shading crate's (model.md §3–4); `tests/registry.rs` checks them against
// `AfcParams::default()`, `MultipleParams::default()` and `PhysicalParams::default()`.
static NODE_TYPES: &[NodeType] = &[
    NodeType {
        name: "hair_material",
        category: "output",
        doc: "The AFC hair material (the graph's output). Each lobe input links to its lobe \
              node; an unconnected lobe is off. `multiple` adds dual scattering; `coupling` \
              severs the multiple-scattering lobes from the single-scattering ones.",
        inputs: &[
            link("r", PortType::Lobe(LobeKind::R), "primary highlight R (unconnected: off)"),
            link("tt", PortType::Lobe(LobeKind::Tt), "transmission TT (unconnected: off)"),
            link(
                "trt",
                PortType::Lobe(LobeKind::Trt),
                "secondary highlight TRT minus glints (unconnected: off)",
            ),
            link("glints", PortType::Lobe(LobeKind::Glints), "glints (unconnected: off)"),
            link(
                "multiple",
                PortType::Multiple,
                "dual scattering controls (unconnected: single scattering only)",
            ),
            link(
                "coupling",
                PortType::Coupling,
                "single/multiple coupling (unconnected: linked, multiple scattering mirrors the lobes)",
            ),
        ],
        outputs: &[out("material", PortType::Material, "the complete material")],
    },
    NodeType {
        name: "physical_hair",
        category: "output",
        doc: "The physical reference model (pbrt's hair BSDF) as the graph's output, for A/B \
              comparison. Give at most one of sigma_a, color, or eumelanin/pheomelanin; with \
              none the default brown (eumelanin 1.3) is used.",
        inputs: &[
            InputDef {
                default: DefaultValue::None,
                soft_range: (0.0, 5.0),
                ..color(
                    "sigma_a",
                    BLACK,
                    "absorption coefficient per unit diameter (linear RGB)",
                )
            },
            float(
                "eumelanin",
                1.3,
                (0.0, 8.0),
                (0.0, INF),
                "eumelanin concentration (blonde 0.3, brown 1.3, black 8)",
            ),
            float(
                "pheomelanin",
                0.0,
                (0.0, 4.0),
                (0.0, INF),
                "pheomelanin concentration (red hair)",
            ),
            InputDef {
                default: DefaultValue::None,
                ..color("color", WHITE, "desired hair color (linear RGB); σ_a derived from it and beta_n")
            },
            float("eta", 1.55, (1.3, 1.8), (1.0, INF), "index of refraction of the fiber"),
            float(
                "beta_m",
                0.3,
                (0.01, 1.0),
                (0.0, INF),
                "longitudinal roughness (clamped to [0.01, 1] by the model)",
            ),
            float(
                "beta_n",
                0.3,
                (0.01, 1.0),
                (0.0, INF),
                "azimuthal roughness (clamped to [0.01, 1] by the model)",
            ),
            deg("alpha", 2.0, (0.0, 10.0), (-INF, INF), "cuticle scale tilt (degrees)"),
            link(
                "multiple",
                PortType::Multiple,
                "dual scattering controls (unconnected: single scattering only)",
            ),
        ],
        outputs: &[out("material", PortType::Material, "the complete material")],
    },
    NodeType {
        name: "r_lobe",
        category: "lobe",
        doc: "Primary highlight R: color, intensity, longitudinal shift and width.",
        inputs: &[
            color("color", WHITE, "color C_R of the primary highlight (linear RGB)"),
            intensity(R_INTENSITY, "intensity I_R (any value ≥ 0; beyond-physical is legal)"),
            shift(R_SHIFT),
            width("width", R_WIDTH, "longitudinal width β_R (a standard deviation, degrees)"),
        ],
        outputs: &[out("lobe", PortType::Lobe(LobeKind::R), "the R lobe")],
    },
    NodeType {
        name: "tt_lobe",
        category: "lobe",
        doc: "Transmission TT (the rim light through the hair): color, intensity, shift, \
              width and azimuthal width around φ = 180°.",
        inputs: &[
            color("color", WHITE, "color C_TT (linear RGB)"),
            intensity(TT_INTENSITY, "intensity I_TT (any value ≥ 0)"),
            shift(TT_SHIFT),
            width("width", TT_WIDTH, "longitudinal width β_TT (degrees)"),
            width(
                "azimuthal_width",
                10.0,
                "azimuthal width γ_TT around φ = 180° (degrees)",
            ),
        ],
        outputs: &[out("lobe", PortType::Lobe(LobeKind::Tt), "the TT lobe")],
    },
    NodeType {
        name: "trt_lobe",
        category: "lobe",
        doc: "Secondary highlight TRT minus glints: color, intensity, shift and width.",
        inputs: &[
            color("color", WHITE, "color C_TRT (linear RGB)"),
            intensity(TRT_INTENSITY, "intensity I_TRT (any value ≥ 0); also scales the glints"),
            shift(TRT_SHIFT),
            width("width", TRT_WIDTH, "longitudinal width β_TRT (degrees)"),
        ],
        outputs: &[out("lobe", PortType::Lobe(LobeKind::Trt), "the TRT lobe")],
    },
    NodeType {
        name: "glints",
        category: "lobe",
        doc: "Glints, the caustic part of TRT (they share its longitudinal shape): color, \
              relative intensity, azimuthal width and the per-strand glint angle range.",
        inputs: &[
            InputDef {
                default: DefaultValue::None,
                ..color("color", WHITE, "glint color C_G (unset: follows the TRT color)")
            },
            float(
                "intensity",
                2.5,
                (0.0, 5.0),
                (0.0, INF),
                "glint intensity I_G relative to TRT",
            ),
            width(
                "azimuthal_width",
                5.0,
                "azimuthal width γ_G of each glint (degrees; small = sharp glints)",
            ),
            deg(
                "angle_min",
                30.0,
                (0.0, 90.0),
                (-INF, INF),
                "smallest per-strand glint half angle G (degrees)",
            ),
            deg(
                "angle_max",
                45.0,
                (0.0, 90.0),
                (-INF, INF),
                "largest per-strand glint half angle G (degrees)",
            ),
            seed("seed of the per-strand glint angle (the material's seed)"),
        ],
        outputs: &[out("lobe", PortType::Lobe(LobeKind::Glints), "the glints")],
    },
    NodeType {
        name: "dual_scattering",
        category: "multiple",
        doc: "Multiple scattering (dual scattering on the normalized AFC function) with the \
              artist's forward and back scattering adjustments; the defaults leave dual \
              scattering as is.",
        inputs: &[
            color("forward_color", WHITE, "forward scattering color C_Forward"),
            float(
                "forward_intensity",
                1.0,
                (0.0, 2.0),
                (0.0, INF),
                "forward scattering intensity I_Forward",
            ),
            color("back_color", WHITE, "back scattering color C_Back"),
            float(
                "back_intensity",
                1.0,
                (0.0, 2.0),
                (0.0, INF),
                "back scattering intensity I_Back",
            ),
            deg(
                "back_shift",
                0.0,
                (-20.0, 20.0),
                (-INF, INF),
                "added to the back scattering lobe center (degrees; positive moves it up)",
            ),
            deg(
                "back_width",
                0.0,
                (-10.0, 20.0),
                (-INF, INF),
                "widens (> 0) or narrows (< 0) the back scattering lobe (degrees)",
            ),
            float(
                "d_f",
                DEFAULT_D_F as f64,
                (0.0, 1.0),
                (0.0, INF),
                "forward scattering density factor d_f",
            ),
            float(
                "d_b",
                DEFAULT_D_B as f64,
                (0.0, 1.0),
                (0.0, INF),
                "back scattering density factor d_b",
            ),
            choice(
                "normalization",
                NORMALIZATIONS,
                "bound",
                "bound: energy never exceeds 1; unit: every inclination carries energy 1",
            ),
        ],
        outputs: &[out("multiple", PortType::Multiple, "the multiple scattering controls")],
    },
    NodeType {
        name: "coupling",
        category: "multiple",
        doc: "The single/multiple coupling. Linked (default), multiple scattering uses the \
              single-scattering lobes; severed, it uses the lobes linked here (an unconnected \
              lobe here mirrors the single-scattering one).",
        inputs: &[
            boolean(
                "linked",
                true,
                "multiple scattering mirrors the single-scattering lobes",
            ),
            link("r", PortType::Lobe(LobeKind::R), "multiple-scattering R (when severed)"),
            link("tt", PortType::Lobe(LobeKind::Tt), "multiple-scattering TT (when severed)"),
            link(
                "trt",
                PortType::Lobe(LobeKind::Trt),
                "multiple-scattering TRT (when severed)",
            ),
            link(
                "glints",
                PortType::Lobe(LobeKind::Glints),
                "multiple-scattering glints (when severed)",
            ),
        ],
        outputs: &[out("coupling", PortType::Coupling, "the coupling")],
    },
    NodeType {
        name: "color",
        category: "constant",
        doc: "A constant linear RGB color.",
        inputs: &[color("value", WHITE, "the color (linear RGB)")],
        outputs: &[out("value", PortType::Color, "the color")],
    },
    NodeType {
        name: "float",
        category: "constant",
        doc: "A constant number.",
        inputs: &[float("value", 0.0, (0.0, 1.0), (-INF, INF), "the number")],
        outputs: &[out("value", PortType::Float, "the number")],
    },
    NodeType {
        name: "strand_gradient",
        category: "map",
        doc: "A root→tip color ramp over t ∈ [0, 1] (0 at the root, 1 at the tip): `root` up \
              to t = start, `tip` from t = end, interpolated between.",
        inputs: &[
            color("root", BLACK, "color at the root (t ≤ start)"),
            color("tip", WHITE, "color at the tip (t ≥ end)"),
            float("start", 0.0, (0.0, 1.0), (-INF, INF), "where the ramp begins (t)"),
            float("end", 1.0, (0.0, 1.0), (-INF, INF), "where the ramp ends (t)"),
            choice(
                "interpolation",
                INTERPOLATIONS,
                "linear",
                "linear or smooth (smoothstep) blend",
            ),
        ],
        outputs: &[out("color", PortType::Color, "the ramp color at the point")],
    },
    NodeType {
        name: "strand_random",
        category: "map",
        doc: "A per-strand random value, uniform in [min, max], and a color between \
              color_min and color_max from the same random number: deterministic per strand \
              and seed.",
        inputs: &[
            float("min", 0.0, (0.0, 1.0), (-INF, INF), "smallest value"),
            float("max", 1.0, (0.0, 1.0), (-INF, INF), "largest value"),
            color("color_min", BLACK, "color at random number 0"),
            color("color_max", WHITE, "color at random number 1"),
            seed("seed (different seeds give independent values)"),
        ],
        outputs: &[
            out("value", PortType::Float, "the per-strand value in [min, max]"),
            out("color", PortType::Color, "the per-strand color"),
        ],
    },
    NodeType {
        name: "strand_info",
        category: "map",
        doc: "The shading context: t along the strand (0 root → 1 tip) and the strand's \
              root UV.",
        inputs: &[],
        outputs: &[
            out("t", PortType::Float, "position along the strand, 0 at the root, 1 at the tip"),
            out("root_u", PortType::Float, "root U coordinate on the scalp"),
            out("root_v", PortType::Float, "root V coordinate on the scalp"),
        ],
    },
    NodeType {
        name: "strand_color",
        category: "map",
        doc: "The groom's own color at the point: the colors a `.hair` file stores or a USD \
              groom's `displayColor` (white when the groom has none), so the groom's \
              variation can drive a lobe color.",
        inputs: &[],
        outputs: &[out(
            "color",
            PortType::Color,
            "the groom's linear RGB color here (white without one)",
        )],
    },
    NodeType {
        name: "texture",
        category: "map",
        doc: "A painted map: a PNG image (path relative to the graph file) looked up by the \
              strand's root UV, bilinear. u runs left → right, v bottom → top (v = 0 is the \
              image's last row).",
        inputs: &[
            InputDef {
                name: "file",
                ty: PortType::File,
                default: DefaultValue::None,
                soft_range: (0.0, 0.0),
                hard_range: (-INF, INF),
                unit: Unit::None,
                integer: false,
                doc: "PNG file, relative to the graph file's directory",
            },
            choice(
                "wrap",
                WRAP_MODES,
                "repeat",
                "what happens outside [0, 1]: repeat, clamp or mirror",
            ),
            boolean(
                "srgb",
                true,
                "the image is sRGB encoded (color paintings); false for linear data maps",
            ),
        ],
        outputs: &[
            out("color", PortType::Color, "the texel color (linear RGB)"),
            out("value", PortType::Float, "the texel's red channel (for data maps)"),
        ],
    },
    NodeType {
        name: "noise",
        category: "map",
        doc: "Procedural value noise along the strand (t) and across the scalp (root UV), \
              remapped to [min, max]; deterministic per seed.",
        inputs: &[
            float(
                "frequency",
                4.0,
                (0.0, 32.0),
                (0.0, INF),
                "cells along the strand (over t ∈ [0, 1])",
            ),
            float(
                "scalp_frequency",
                16.0,
                (0.0, 128.0),
                (0.0, INF),
                "cells across the scalp (over root UV ∈ [0, 1])",
            ),
            InputDef {
                integer: true,
                ..float("octaves", 1.0, (1.0, 6.0), (1.0, 8.0), "octaves of detail (1–8)")
            },
            float("min", 0.0, (0.0, 1.0), (-INF, INF), "output at noise 0"),
            float("max", 1.0, (0.0, 1.0), (-INF, INF), "output at noise 1"),
            seed("seed of the noise"),
        ],
        outputs: &[out("value", PortType::Float, "the noise value in [min, max]")],
    },
    NodeType {
        name: "mix",
        category: "map",
        doc: "Linear blend a + (b − a)·factor of two numbers or colors.",
        inputs: &[
            value("a", 0.0, (0.0, 1.0), "value at factor 0"),
            value("b", 1.0, (0.0, 1.0), "value at factor 1"),
            float("factor", 0.5, (0.0, 1.0), (-INF, INF), "blend factor"),
        ],
        outputs: &[out("value", PortType::Value, "the blend")],
    },
    NodeType {
        name: "math",
        category: "map",
        doc: "Per-channel arithmetic on numbers or colors: add, subtract, multiply, divide \
              (x / 0 = 0), power (of max(a, 0)), min, max, clamp (a into [b, c]).",
        inputs: &[
            choice("operation", MATH_OPS, "multiply", "the operation"),
            value("a", 1.0, (0.0, 1.0), "first operand"),
            value("b", 1.0, (0.0, 1.0), "second operand (clamp: lower bound)"),
            value("c", 1.0, (0.0, 1.0), "clamp: upper bound (unused otherwise)"),
        ],
        outputs: &[out("value", PortType::Value, "the result")],
    },
    NodeType {
        name: "remap",
        category: "map",
        doc: "Maps value from [from_min, from_max] linearly onto [to_min, to_max], optionally \
              clamped; to_min/to_max may be colors (a float → color ramp).",
        inputs: &[
            value("value", 0.0, (0.0, 1.0), "the input"),
            float("from_min", 0.0, (0.0, 1.0), (-INF, INF), "input mapped to to_min"),
            float("from_max", 1.0, (0.0, 1.0), (-INF, INF), "input mapped to to_max"),
            value("to_min", 0.0, (0.0, 1.0), "output at from_min"),
            value("to_max", 1.0, (0.0, 1.0), "output at from_max"),
            boolean("clamp", true, "clamp the input to [from_min, from_max] first"),
        ],
        outputs: &[out("value", PortType::Value, "the remapped value")],
    },
    NodeType {
        name: "hsv_adjust",
        category: "map",
        doc: "Shifts the hue (degrees) and scales the saturation and value of a color.",
        inputs: &[
            color("color", WHITE, "the input color (linear RGB)"),
            deg("hue", 0.0, (-180.0, 180.0), (-INF, INF), "hue rotation (degrees)"),
            float(
                "saturation",
                1.0,
                (0.0, 2.0),
                (0.0, INF),
                "saturation multiplier",
            ),
            float("value", 1.0, (0.0, 2.0), (0.0, INF), "value (brightness) multiplier"),
        ],
        outputs: &[out("color", PortType::Color, "the adjusted color")],
    },
    NodeType {
        name: "glint_noise",
        category: "map",
        doc: "Procedural glint noise for the glints node: a per-strand glint half angle uniform \
              in [angle_min, angle_max] (link it to both glints.angle_min and angle_max) and a \
              per-strand glint intensity intensity·(1 + jitter·(2u − 1)); deterministic per \
              strand and seed.",
        inputs: &[
            deg(
                "angle_min",
                30.0,
                (0.0, 90.0),
                (-INF, INF),
                "smallest glint half angle (degrees)",
            ),
            deg(
                "angle_max",
                45.0,
                (0.0, 90.0),
                (-INF, INF),
                "largest glint half angle (degrees)",
            ),
            float(
                "intensity",
                2.5,
                (0.0, 5.0),
                (0.0, INF),
                "mean glint intensity",
            ),
            float(
                "jitter",
                0.5,
                (0.0, 1.0),
                (0.0, 1.0),
                "relative intensity jitter per strand (0: none, 1: from 0 to twice the mean)",
            ),
            seed("seed of the glint noise"),
        ],
        outputs: &[
            out("angle", PortType::Float, "the strand's glint half angle (degrees)"),
            out("intensity", PortType::Float, "the strand's glint intensity"),
        ],
    },
];

fn fmt_num(v: f64) -> String {
    if v == f64::INFINITY {
        "∞".into()
    } else if v == f64::NEG_INFINITY {
        "−∞".into()
    } else if v.abs() >= MAX_MAGNITUDE {
        // The bound of otherwise unbounded numbers, short.
        format!("{}{:e}", if v < 0.0 { "−" } else { "" }, v.abs() as f32)
    } else {
        // Shortest f32 form: the defaults come from f32 constants.
        format!("{}", v as f32)
    }
}

fn fmt_default(d: DefaultValue) -> String {
    match d {
        DefaultValue::Float(v) => fmt_num(v),
        DefaultValue::Color(c) => {
            format!("[{}, {}, {}]", fmt_num(c[0]), fmt_num(c[1]), fmt_num(c[2]))
        }
        DefaultValue::Bool(b) => b.to_string(),
        DefaultValue::Enum(e) => format!("\"{e}\""),
        DefaultValue::None => "—".into(),
    }
}

fn fmt_type(t: PortType) -> String {
    match t {
        PortType::Float => "float".into(),
        PortType::Color => "color".into(),
        PortType::Bool => "bool".into(),
        PortType::Enum(v) => v.join(" \\| "),
        PortType::Lobe(k) => format!("{} lobe link", k.label()),
        PortType::Multiple => "dual_scattering link".into(),
        PortType::Coupling => "coupling link".into(),
        PortType::Material => "material".into(),
        PortType::File => "file".into(),
        PortType::Value => "float or color".into(),
    }
}

/// The node vocabulary as a Markdown reference (for docs and `--help` style listings),
/// generated from the table so it never drifts from the code.
pub fn reference_markdown() -> String {
    let mut s = String::from("# tress material nodes\n");
    for cat in CATEGORIES {
        s.push_str(&format!("\n## {cat}\n"));
        for t in NODE_TYPES.iter().filter(|t| t.category == *cat) {
            s.push_str(&format!("\n### `{}`\n\n{}\n\n", t.name, t.doc));
            if !t.inputs.is_empty() {
                s.push_str("| input | type | default | slider | allowed | unit | meaning |\n");
                s.push_str("|---|---|---|---|---|---|---|\n");
                for i in t.inputs {
                    let numeric =
                        matches!(i.ty, PortType::Float | PortType::Color | PortType::Value);
                    let (slider, allowed) = if numeric {
                        (
                            format!("{} … {}", fmt_num(i.soft_range.0), fmt_num(i.soft_range.1)),
                            format!("{} … {}", fmt_num(i.hard_range.0), fmt_num(i.hard_range.1)),
                        )
                    } else {
                        ("".into(), "".into())
                    };
                    let unit = match (i.unit, i.integer) {
                        (Unit::Degrees, _) => "degrees",
                        (_, true) => "whole number",
                        _ => "",
                    };
                    s.push_str(&format!(
                        "| `{}` | {} | {} | {slider} | {allowed} | {unit} | {} |\n",
                        i.name,
                        fmt_type(i.ty),
                        fmt_default(i.default),
                        i.doc
                    ));
                }
                s.push('\n');
            }
            let outs: Vec<String> = t
                .outputs
                .iter()
                .map(|o| format!("`{}` ({}): {}", o.name, fmt_type(o.ty), o.doc))
                .collect();
            s.push_str(&format!("Outputs: {}.\n", outs.join("; ")));
        }
    }
    s
}
