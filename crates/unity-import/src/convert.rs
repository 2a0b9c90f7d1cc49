//! Converting one read Unity graph into a Penumbra `.graph.json` / `.subgraph.json` document.
//!
//! The order of work: properties and keywords; every node (its Penumbra node or nodes, where
//! each Unity slot lands, constants for unconnected slots); the edges (with the UV and screen
//! flips of the conventions); the master stack or sub-graph outputs; editor data.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use penumbra_graph::format::GraphKind;
use penumbra_graph::master::Workflow;
use penumbra_graph::nodes::{node_def, Binding, PortDefault, PortSpec, PortType};
use penumbra_graph::{Value as PValue, ValueType};
use serde_json::{json, Map, Value};

use crate::error::ImportError;
use crate::mapping::{self, How};
use crate::meta::{self, Project, BUILTIN_GUID};
use crate::report::{GraphReport, ItemEntry, NodeEntry, Outcome};
use crate::unity::{self, Node, Slot, UnityGraph};
use crate::{ImportOptions, OutputFile};

// ---- small helpers ------------------------------------------------------------------------------

/// sRGB-encoded to linear (the IEC 61966-2-1 curve Unity's `Color.linear` uses).
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A JSON number with the shortest text of the f32 Unity stored (`0.009999999776482582` is
/// `0.01`), integral values without a fraction.
pub fn number(x: f64) -> Value {
    let f = x as f32;
    if !f.is_finite() {
        return Value::from(0);
    }
    if f == f.trunc() && f.abs() < 1e9 {
        return Value::from(f as i64);
    }
    let text = format!("{f}");
    Value::from(text.parse::<f64>().unwrap_or(x))
}

fn numbers(v: &[f64]) -> Value {
    if v.len() == 1 {
        number(v[0])
    } else {
        Value::Array(v.iter().map(|x| number(*x)).collect())
    }
}

/// `snake_case` of a Unity title (`Sample Texture 2D` -> `sample_texture_2d`,
/// `MainLighting` -> `main_lighting`).
pub fn slug(name: &str) -> String {
    let mut out = String::new();
    let mut prev: Option<char> = None;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            if c.is_ascii_uppercase() && prev.is_some_and(|p| p.is_ascii_lowercase()) {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
        prev = Some(c);
    }
    let out = out.trim_end_matches('_').to_string();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        format!("n_{out}")
    } else {
        out
    }
}

/// An identifier from a Unity name: letters, digits and `_` (spaces and symbols dropped).
pub fn ident(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let s = s.trim_matches('_').to_string();
    let s = if s.contains("__") {
        s.split('_')
            .filter(|p| !p.is_empty())
            .collect::<Vec<_>>()
            .join("_")
    } else {
        s
    };
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        format!("_{s}")
    } else {
        s
    }
}

/// Penumbra's property-reference rule (docs/graph-format.md).
fn valid_reference(r: &str) -> bool {
    let mut chars = r.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    first_ok
        && r.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !r.starts_with("__")
        && !matches!(r, "material" | "frame" | "object" | "IN")
        && !r.starts_with("sg_")
}

/// Penumbra's keyword rule: UPPER_SNAKE_CASE, optionally one leading `_`.
fn valid_keyword(k: &str) -> bool {
    let body = k.strip_prefix('_').unwrap_or(k);
    body.starts_with(|c: char| c.is_ascii_uppercase())
        && body
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

/// The numbers of a slot or property value: a number, `{x, y, z, w}`, `{r, g, b, a}`, or a
/// 4x4 `{e00 ...}` (its first row, what a vector use of Multiply's slot reads).
fn channels(v: &Value) -> Option<Vec<f64>> {
    match v {
        Value::Number(n) => Some(vec![n.as_f64()?]),
        Value::Bool(b) => Some(vec![f64::from(u8::from(*b))]),
        Value::Array(a) => a.iter().map(Value::as_f64).collect(),
        Value::Object(o) => {
            for keys in [
                &["e00", "e01", "e02", "e03"][..],
                &["x", "y", "z", "w"][..],
                &["r", "g", "b", "a"][..],
            ] {
                let c: Vec<f64> = keys
                    .iter()
                    .map_while(|k| o.get(*k).and_then(Value::as_f64))
                    .collect();
                if !c.is_empty() {
                    return Some(c);
                }
            }
            None
        }
        _ => None,
    }
}

/// The width of a fixed slot class; `None` for dynamic slots.
fn fixed_width(class: &str) -> Option<usize> {
    match class {
        "DynamicVectorMaterialSlot" | "DynamicValueMaterialSlot" | "DynamicMatrixMaterialSlot" => {
            None
        }
        "Vector1MaterialSlot" | "BooleanMaterialSlot" => Some(1),
        "Vector2MaterialSlot" | "UVMaterialSlot" => Some(2),
        "Vector3MaterialSlot"
        | "ColorRGBMaterialSlot"
        | "PositionMaterialSlot"
        | "NormalMaterialSlot"
        | "TangentMaterialSlot"
        | "BitangentMaterialSlot"
        | "ViewDirectionMaterialSlot" => Some(3),
        _ => Some(4),
    }
}

fn is_dynamic(class: &str) -> bool {
    fixed_width(class).is_none()
}

/// A Penumbra type for a Unity slot class (custom-function and sub-graph ports).
fn slot_type(class: &str) -> Option<ValueType> {
    Some(match class {
        "Vector1MaterialSlot" => ValueType::Float,
        "Vector2MaterialSlot" | "UVMaterialSlot" => ValueType::Vector2,
        "Vector3MaterialSlot"
        | "ColorRGBMaterialSlot"
        | "PositionMaterialSlot"
        | "NormalMaterialSlot"
        | "TangentMaterialSlot"
        | "BitangentMaterialSlot"
        | "ViewDirectionMaterialSlot" => ValueType::Vector3,
        "Vector4MaterialSlot"
        | "ColorRGBAMaterialSlot"
        | "DynamicVectorMaterialSlot"
        | "DynamicValueMaterialSlot"
        | "ScreenPositionMaterialSlot"
        | "VertexColorMaterialSlot" => ValueType::Vector4,
        "BooleanMaterialSlot" => ValueType::Boolean,
        "GradientMaterialSlot" | "GradientInputMaterialSlot" => ValueType::Gradient,
        "Matrix2MaterialSlot" => ValueType::Matrix2,
        "Matrix3MaterialSlot" => ValueType::Matrix3,
        "Matrix4MaterialSlot" => ValueType::Matrix4,
        "Texture2DMaterialSlot" | "Texture2DInputMaterialSlot" => ValueType::Texture2D,
        "SamplerStateMaterialSlot" => ValueType::Sampler,
        _ => return None,
    })
}

/// What a Unity slot class carries, for Unity's rule on which outputs may feed which inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SlotKind {
    /// Floats, vectors, booleans and the geometry slots (UV, Position, ...).
    Vector,
    /// A fixed-size matrix.
    Matrix,
    /// Dynamic Matrix: any matrix.
    DynamicMatrix,
    /// Dynamic Value: any vector or matrix.
    DynamicValue,
    /// A texture, sampler or gradient: only the same class's family connects.
    Object(&'static str),
    /// A class the importer does not know: not second-guessed.
    Unknown,
}

fn slot_kind(class: &str) -> SlotKind {
    match class {
        "Vector1MaterialSlot"
        | "Vector2MaterialSlot"
        | "Vector3MaterialSlot"
        | "Vector4MaterialSlot"
        | "BooleanMaterialSlot"
        | "ColorRGBMaterialSlot"
        | "ColorRGBAMaterialSlot"
        | "UVMaterialSlot"
        | "PositionMaterialSlot"
        | "NormalMaterialSlot"
        | "TangentMaterialSlot"
        | "BitangentMaterialSlot"
        | "ViewDirectionMaterialSlot"
        | "ScreenPositionMaterialSlot"
        | "VertexColorMaterialSlot"
        | "DynamicVectorMaterialSlot" => SlotKind::Vector,
        "Matrix2MaterialSlot" | "Matrix3MaterialSlot" | "Matrix4MaterialSlot" => SlotKind::Matrix,
        "DynamicMatrixMaterialSlot" => SlotKind::DynamicMatrix,
        "DynamicValueMaterialSlot" => SlotKind::DynamicValue,
        "Texture2DMaterialSlot" | "Texture2DInputMaterialSlot" => SlotKind::Object("texture 2D"),
        "Texture2DArrayMaterialSlot" | "Texture2DArrayInputMaterialSlot" => {
            SlotKind::Object("texture 2D array")
        }
        "Texture3DMaterialSlot" | "Texture3DInputMaterialSlot" => SlotKind::Object("texture 3D"),
        "CubemapMaterialSlot" | "CubemapInputMaterialSlot" => SlotKind::Object("cubemap"),
        "VirtualTextureMaterialSlot" | "VirtualTextureInputMaterialSlot" => {
            SlotKind::Object("virtual texture")
        }
        "SamplerStateMaterialSlot" => SlotKind::Object("sampler state"),
        "GradientMaterialSlot" | "GradientInputMaterialSlot" => SlotKind::Object("gradient"),
        _ => SlotKind::Unknown,
    }
}

/// Whether an output of class `from` may feed an input of class `to`, as Shader Graph's
/// editor allows (`MaterialSlot.IsCompatibleWith`): textures, samplers and gradients only
/// into their own kind, matrices only into matrix or dynamic inputs, vectors (promoted or
/// truncated) into vector or Dynamic Value inputs. Unity never saves another edge.
fn slots_connect(from: &str, to: &str) -> bool {
    use SlotKind::*;
    match (slot_kind(from), slot_kind(to)) {
        (Unknown, _) | (_, Unknown) => true,
        (Object(a), Object(b)) => a == b,
        (Object(_), _) | (_, Object(_)) => false,
        (Vector, Vector | DynamicValue) => true,
        (Vector, _) => false,
        (Matrix | DynamicMatrix, Matrix | DynamicMatrix | DynamicValue) => true,
        (Matrix | DynamicMatrix, Vector) => false,
        (DynamicValue, _) => true,
    }
}

/// Which unconnected slot classes mean "the mesh or camera value" rather than a constant.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SlotBinding {
    Uv(i64),
    Normal(i64),
    Tangent(i64),
    Bitangent(i64),
    Position(i64),
    ViewDir(i64),
    Other,
}

fn slot_binding(slot: &Slot) -> Option<SlotBinding> {
    let space = slot.int("m_Space").unwrap_or(0);
    Some(match slot.class.as_str() {
        "UVMaterialSlot" => SlotBinding::Uv(slot.int("m_Channel").unwrap_or(0)),
        "NormalMaterialSlot" => SlotBinding::Normal(space),
        "TangentMaterialSlot" => SlotBinding::Tangent(space),
        "BitangentMaterialSlot" => SlotBinding::Bitangent(space),
        "PositionMaterialSlot" => SlotBinding::Position(space),
        "ViewDirectionMaterialSlot" => SlotBinding::ViewDir(space),
        "ScreenPositionMaterialSlot" | "VertexColorMaterialSlot" => SlotBinding::Other,
        _ => return None,
    })
}

/// Texture-sampling UV inputs: the v flip before them cancels the flip after UV nodes.
fn is_uv_sink(ty: &str, port: &str) -> bool {
    (matches!(
        ty,
        "SampleTexture2D"
            | "SampleTexture2DLOD"
            | "NormalFromTexture"
            | "CalculateLevelOfDetailTexture2D"
            | "GatherTexture2D"
    ) && port == "UV")
        || (matches!(ty, "ParallaxMapping" | "ParallaxOcclusionMapping") && port == "UVs")
}

/// Outputs that are UVs in Penumbra's convention (the parallax nodes' ParallaxUVs): readers
/// other than texture-sample UV inputs get Unity's 1 - v.
fn is_uv_source(ty: &str, port: &str) -> bool {
    matches!(ty, "ParallaxMapping" | "ParallaxOcclusionMapping") && port == "ParallaxUVs"
}

/// `{"k": v, ...}` in the given order, skipping nulls.
fn ordered(pairs: &[(&str, Value)]) -> String {
    let body: Vec<String> = pairs
        .iter()
        .filter(|(_, v)| !v.is_null())
        .map(|(k, v)| format!("{}: {}", json!(k), v))
        .collect();
    format!("{{{}}}", body.join(", "))
}

// ---- the model of the output ----------------------------------------------------------------------

#[derive(Debug, Clone)]
struct OutNode {
    id: String,
    ty: String,
    settings: Map<String, Value>,
    inputs: Map<String, Value>,
}

impl OutNode {
    fn new(id: &str, ty: &str, settings: Map<String, Value>) -> OutNode {
        OutNode {
            id: id.into(),
            ty: ty.into(),
            settings,
            inputs: Map::new(),
        }
    }
    fn json(&self) -> String {
        let mut pairs: Vec<(&str, Value)> = vec![
            ("id", Value::from(self.id.clone())),
            ("type", Value::from(self.ty.clone())),
        ];
        for (k, v) in &self.settings {
            pairs.push((k, v.clone()));
        }
        if !self.inputs.is_empty() {
            pairs.push(("inputs", Value::Null));
        }
        let text = ordered(&pairs);
        if self.inputs.is_empty() {
            return text;
        }
        let inputs: Vec<(&str, Value)> = self
            .inputs
            .iter()
            .map(|(k, v)| (k.as_str(), v.clone()))
            .collect();
        format!(
            "{}, \"inputs\": {}}}",
            &text[..text.len() - 1],
            ordered(&inputs)
        )
    }
}

/// What the output of a Unity slot is in the imported graph.
#[derive(Debug, Clone, PartialEq)]
enum Src {
    /// `node.Port`.
    Plain(String),
    /// A Unity-convention value made from `raw` (Penumbra's convention) by `flip`, created only
    /// when something other than a texture-sample UV input reads it.
    Lazy {
        raw: String,
        base: String,
        flip: Flip,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Flip {
    /// y -> 1 - y (UV v; default and tiled screen positions).
    OneMinusY,
    /// y -> -y (centred screen position).
    NegateY,
    /// y -> w - y (raw screen position).
    WMinusY,
}

/// Where a Unity input slot lands.
#[derive(Debug, Clone)]
enum Sink {
    Port {
        node: String,
        port: String,
        uv: bool,
    },
    Master(String),
    SubOutput(usize),
    Dropped,
}

#[derive(Debug, Clone)]
enum PropRef {
    /// A material property or sub-graph input of this reference/name.
    Value { reference: String },
    /// A Boolean property: a constant here.
    Boolean(bool),
    /// Not importable.
    Unsupported(String),
}

#[derive(Debug, Clone)]
struct SubOutput {
    unity: String,
    name: String,
    ty: ValueType,
    from: Option<String>,
    value: Option<Value>,
}

/// What a parent graph needs to know about a converted sub graph.
#[derive(Debug, Clone)]
pub(crate) struct SubInfo {
    /// The written file, relative to the output folder.
    file: String,
    /// (property GUID, Unity reference, input name, type, default).
    inputs: Vec<(String, String, String, ValueType, Option<PValue>)>,
    /// (Unity output slot name, output name, type).
    outputs: Vec<(String, String, ValueType)>,
}

// ---- the importer ---------------------------------------------------------------------------------

/// State shared by the graph and its sub graphs.
pub(crate) struct Importer<'a> {
    pub project: Project,
    pub options: &'a ImportOptions,
    pub out_dir: PathBuf,
    pub files: Vec<OutputFile>,
    pub reports: Vec<GraphReport>,
    subgraphs: HashMap<PathBuf, Rc<SubInfo>>,
    stack: Vec<PathBuf>,
    names: HashSet<PathBuf>,
    copied: HashMap<PathBuf, PathBuf>,
}

impl<'a> Importer<'a> {
    pub fn new(project: Project, options: &'a ImportOptions, out_dir: PathBuf) -> Self {
        Importer {
            project,
            options,
            out_dir,
            files: Vec::new(),
            reports: Vec::new(),
            subgraphs: HashMap::new(),
            stack: Vec::new(),
            names: HashSet::new(),
            copied: HashMap::new(),
        }
    }

    fn key(path: &Path) -> PathBuf {
        std::fs::canonicalize(path).unwrap_or_else(|_| penumbra_graph::normalize_path(path))
    }

    /// Converts the Unity file `source` to `out` (and its sub graphs beside it).
    pub fn convert_file(&mut self, source: &Path, out: &Path) -> Result<Rc<SubInfo>, ImportError> {
        let g = unity::read(source)?;
        let key = Self::key(source);
        self.stack.push(key.clone());
        self.names.insert(out.to_path_buf());
        let result = Conv::new(self, &g, out).and_then(|c| c.run());
        self.stack.pop();
        let info = Rc::new(result?);
        self.subgraphs.insert(key, info.clone());
        Ok(info)
    }

    /// The sub graph at `path` (converted on first use), used by `node` of `user`.
    fn subgraph(
        &mut self,
        path: &Path,
        user: &Path,
        node: &Node,
    ) -> Result<Rc<SubInfo>, ImportError> {
        let key = Self::key(path);
        if let Some(info) = self.subgraphs.get(&key) {
            return Ok(info.clone());
        }
        if let Some(at) = self.stack.iter().position(|p| *p == key) {
            let chain: Vec<String> = self.stack[at..]
                .iter()
                .chain(std::iter::once(&key))
                .map(|p| self.project.display(p))
                .collect();
            return Err(ImportError::new(
                user,
                Some(format!("node `{}` ({})", node.name, node.id)),
                format!(
                    "the sub graph uses itself ({}); Unity cannot compile this either: remove the recursive SubGraph node",
                    chain.join(" -> ")
                ),
            ));
        }
        if !path.exists() {
            return Err(ImportError::new(
                user,
                Some(format!("node `{}` ({})", node.name, node.id)),
                format!(
                    "the sub graph `{}` has a .meta but the file is missing; restore it or remove the node",
                    self.project.display(path)
                ),
            ));
        }
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("subgraph")
            .to_string();
        let mut out = self.out_dir.join(format!("{stem}.subgraph.json"));
        let mut i = 2;
        while self.names.contains(&out) {
            out = self.out_dir.join(format!("{stem}_{i}.subgraph.json"));
            i += 1;
        }
        self.convert_file(path, &out)
    }

    /// A texture's path as the imported graph references it (copied beside the graph with
    /// `--copy-textures`), plus warnings.
    fn texture_path(&mut self, asset: &Path, warnings: &mut Vec<String>) -> String {
        let exists = asset.is_file();
        let shown = self.project.display(asset);
        let ext = asset
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if !matches!(ext.as_str(), "png" | "exr") {
            warnings.push(format!(
                "texture `{shown}` is .{ext}; Penumbra loads PNG and EXR: convert it and change the property's default"
            ));
        }
        if !exists {
            warnings.push(format!(
                "texture `{shown}` has a .meta but the file is missing; the property keeps its relative path (copy the image there, or set another default)"
            ));
        }
        if self.options.copy_textures && exists {
            if let Some(p) = self.copied.get(asset) {
                return meta::relative(p, &self.out_dir).display().to_string();
            }
            let name = asset.file_name().unwrap_or_default();
            let mut dest = self.out_dir.join(name);
            let mut i = 2;
            while self.files.iter().any(|f| f.path == dest) {
                let stem = asset.file_stem().unwrap_or_default().to_string_lossy();
                dest = self.out_dir.join(format!("{stem}_{i}.{ext}"));
                i += 1;
            }
            match std::fs::read(asset) {
                Ok(bytes) => {
                    self.files.push(OutputFile {
                        path: dest.clone(),
                        contents: bytes,
                    });
                    self.copied.insert(asset.to_path_buf(), dest.clone());
                    return meta::relative(&dest, &self.out_dir).display().to_string();
                }
                Err(e) => warnings.push(format!("cannot copy texture `{shown}` ({e})")),
            }
        }
        meta::relative(asset, &self.out_dir)
            .display()
            .to_string()
            .replace('\\', "/")
    }
}

// ---- one graph --------------------------------------------------------------------------------------

struct Conv<'i, 'a, 'g> {
    imp: &'i mut Importer<'a>,
    g: &'g UnityGraph,
    out: PathBuf,
    kind: GraphKind,
    /// The Lit stack's workflow (Unity's Workflow Mode; simple until a Lit target says).
    workflow: Workflow,
    nodes_by_id: HashMap<String, usize>,
    incoming: HashMap<(String, i64), (String, i64)>,
    outgoing: HashMap<(String, i64), Vec<(String, i64)>>,
    /// Edges (by index in the file) between slots the file has that the import drops, with the
    /// warning saying why: a type Unity does not connect, or a second edge into one input.
    refused_edges: HashMap<usize, String>,
    used_ids: HashSet<String>,
    out_nodes: Vec<OutNode>,
    out_edges: Vec<(String, String)>,
    sources: HashMap<(String, i64), Src>,
    sinks: HashMap<(String, i64), Sink>,
    flips: HashMap<String, String>,
    props: HashMap<String, PropRef>,
    keywords: HashMap<String, Option<String>>,
    /// Enum keywords' entries by keyword id: (Unity entry id, display name); the built-in
    /// Material Quality keyword is `MATERIAL_QUALITY` with no entries here.
    enum_entries: HashMap<String, Vec<(i64, String)>>,
    properties_out: Vec<String>,
    keywords_out: Vec<String>,
    inputs_out: Vec<(String, String, ValueType, Option<PValue>)>,
    master: Vec<(String, Value)>,
    sub_outputs: Vec<SubOutput>,
    settings: Map<String, Value>,
    positions: Map<String, Value>,
    unity_ids: Map<String, Value>,
    groups: HashMap<String, Vec<String>>,
    report: GraphReport,
    widths: RefCell<HashMap<String, usize>>,
    uv_flips: usize,
    uv_cancelled: usize,
    uv_sink_flips: usize,
}

/// Surface Type (0 Opaque, 1 Transparent) and Alpha Mode (0 Alpha, 1 Premultiply, 2 Additive,
/// 3 Multiply; URP's AlphaMode, also the old masters') to the graph's `surface`, `blend` and
/// `preserve_specular` settings.
fn map_surface(
    settings: &mut Map<String, Value>,
    master: &mut Vec<ItemEntry>,
    surface: Option<i64>,
    alpha_mode: Option<i64>,
    preserve_specular: Option<bool>,
) {
    match surface {
        None | Some(0) => return,
        Some(1) => {}
        Some(v) => {
            master.push(entry(
                "surface",
                "",
                Outcome::Approximated,
                vec![format!(
                    "`m_SurfaceType` {v} is unknown; the graph renders opaque"
                )],
            ));
            return;
        }
    }
    settings.insert("surface".into(), Value::from("transparent"));
    // Unity's transparent surfaces cast shadows unless told not to (`m_CastShadows`, read
    // after this, overrides); Penumbra's transparent graphs cast only when asked.
    settings.insert("cast_shadows".into(), Value::Bool(true));
    let blend = match alpha_mode.unwrap_or(0) {
        0 => "alpha",
        1 => "premultiply",
        2 => "additive",
        3 => "multiply",
        v => {
            master.push(entry(
                "blending mode",
                "",
                Outcome::Approximated,
                vec![format!("`m_AlphaMode` {v} is unknown; alpha blending used")],
            ));
            "alpha"
        }
    };
    settings.insert("blend".into(), Value::from(blend));
    if preserve_specular == Some(false) {
        settings.insert("preserve_specular".into(), Value::Bool(false));
    }
    master.push(entry(
        "surface",
        "transparent",
        Outcome::Imported,
        vec![format!(
            "transparent, {blend} blending, in the transparent queue"
        )],
    ));
}

fn entry(name: &str, reference: &str, outcome: Outcome, notes: Vec<String>) -> ItemEntry {
    ItemEntry {
        name: name.into(),
        reference: reference.into(),
        outcome,
        notes,
    }
}

impl<'i, 'a, 'g> Conv<'i, 'a, 'g> {
    fn new(imp: &'i mut Importer<'a>, g: &'g UnityGraph, out: &Path) -> Result<Self, ImportError> {
        let is_sub = g.nodes.iter().any(|n| n.class == "SubGraphOutputNode")
            || g.path.extension().and_then(|e| e.to_str()) == Some("shadersubgraph");
        let mut incoming = HashMap::new();
        let mut outgoing: HashMap<(String, i64), Vec<(String, i64)>> = HashMap::new();
        // Only an edge between two slots the file has connects anything: `edges` drops the
        // others with a warning, so the slots they name stay unconnected and take their values
        // (a texture slot its texture), as in Unity.
        let slots: HashMap<(&str, i64, bool), &Slot> = g
            .nodes
            .iter()
            .flat_map(|n| n.slots.iter().map(|s| ((n.id.as_str(), s.id, s.input), s)))
            .collect();
        let mut refused_edges = HashMap::new();
        for (i, e) in g.edges.iter().enumerate() {
            let (Some(from), Some(to)) = (
                slots.get(&(e.from_node.as_str(), e.from_slot, false)),
                slots.get(&(e.to_node.as_str(), e.to_slot, true)),
            ) else {
                continue;
            };
            let to_node = g.nodes.iter().find(|n| n.id == e.to_node);
            let input = format!(
                "input `{}` (slot {}) of node `{}` ({})",
                to.display,
                e.to_slot,
                to_node.map_or("", |n| n.name.as_str()),
                e.to_node
            );
            if !slots_connect(&from.class, &to.class) {
                // Shader Graph's editor cannot make this edge; an input keeps its own value
                // (a texture slot its texture) rather than the importer inventing a conversion.
                refused_edges.insert(
                    i,
                    format!(
                        "an edge from a {} output into {input}, a {} slot, which Unity does not connect; dropped, the input keeps its value",
                        from.class, to.class
                    ),
                );
                continue;
            }
            if let Some((first, first_slot)) = incoming.get(&(e.to_node.clone(), e.to_slot)) {
                // Unity reads an input's first edge (`GetEdges(slot)[0]`) and its editor
                // replaces an input's edge rather than adding one.
                refused_edges.insert(
                    i,
                    format!(
                        "{input} has a second edge (from slot {} of node {}); Unity keeps one edge per input, so the first (from slot {first_slot} of node {first}) is used and this one dropped",
                        e.from_slot, e.from_node
                    ),
                );
                continue;
            }
            incoming.insert(
                (e.to_node.clone(), e.to_slot),
                (e.from_node.clone(), e.from_slot),
            );
            outgoing
                .entry((e.from_node.clone(), e.from_slot))
                .or_default()
                .push((e.to_node.clone(), e.to_slot));
        }
        let versions = {
            let mut v: Vec<String> = Vec::new();
            if let Some(gv) = g.graph_version {
                v.push(format!("GraphData v{gv}"));
            }
            let mut per: BTreeMap<String, std::collections::BTreeSet<i64>> = BTreeMap::new();
            for n in &g.nodes {
                per.entry(n.class.clone()).or_default().insert(n.version);
            }
            let listed: Vec<String> = per
                .iter()
                .filter(|(_, vs)| vs.iter().any(|x| *x != 0))
                .map(|(c, vs)| {
                    format!(
                        "{c} v{}",
                        vs.iter()
                            .map(|x| x.to_string())
                            .collect::<Vec<_>>()
                            .join("/")
                    )
                })
                .collect();
            if !listed.is_empty() {
                v.push(format!("node versions: {}", listed.join(", ")));
            }
            v
        };
        let report = GraphReport {
            source: imp.project.display(&g.path),
            output: out.display().to_string(),
            format: std::iter::once(g.serialisation.name().to_string())
                .chain(versions)
                .collect::<Vec<_>>()
                .join("; "),
            kind: String::new(),
            nodes: Vec::new(),
            properties: Vec::new(),
            keywords: Vec::new(),
            master: Vec::new(),
            conventions: Vec::new(),
            warnings: Vec::new(),
        };
        Ok(Conv {
            imp,
            g,
            out: out.to_path_buf(),
            kind: if is_sub {
                GraphKind::SubGraph
            } else {
                GraphKind::Unlit
            },
            workflow: Workflow::Simple,
            nodes_by_id: g
                .nodes
                .iter()
                .enumerate()
                .map(|(i, n)| (n.id.clone(), i))
                .collect(),
            incoming,
            outgoing,
            refused_edges,
            used_ids: HashSet::new(),
            out_nodes: Vec::new(),
            out_edges: Vec::new(),
            sources: HashMap::new(),
            sinks: HashMap::new(),
            flips: HashMap::new(),
            props: HashMap::new(),
            keywords: HashMap::new(),
            enum_entries: HashMap::new(),
            properties_out: Vec::new(),
            keywords_out: Vec::new(),
            inputs_out: Vec::new(),
            master: Vec::new(),
            sub_outputs: Vec::new(),
            settings: Map::new(),
            positions: Map::new(),
            unity_ids: Map::new(),
            groups: HashMap::new(),
            report,
            widths: RefCell::new(HashMap::new()),
            uv_flips: 0,
            uv_cancelled: 0,
            uv_sink_flips: 0,
        })
    }

    fn run(mut self) -> Result<SubInfo, ImportError> {
        if self.kind != GraphKind::SubGraph {
            self.target();
        }
        self.report.kind = self.kind.name().into();
        self.properties()?;
        self.keywords();
        let g = self.g;
        for n in &g.nodes {
            self.node(n)?;
        }
        self.edges();
        self.unconnected_master();
        self.finish_conventions();
        for (ty, id) in &self.g.ignored_objects {
            if !ty.ends_with("CategoryData") {
                self.report.warnings.push(format!(
                    "object `{ty}` ({id}) is not used by Penumbra and was skipped"
                ));
            }
        }
        let text = self.render();
        self.imp.files.push(OutputFile {
            path: self.out.clone(),
            contents: text.into_bytes(),
        });
        let info = SubInfo {
            file: meta::relative(&self.out, &self.imp.out_dir)
                .display()
                .to_string()
                .replace('\\', "/"),
            inputs: self
                .g
                .properties
                .iter()
                .zip(&self.inputs_out)
                .map(|(p, (_, name, ty, default))| {
                    (
                        p.guid.clone(),
                        p.reference.clone(),
                        name.clone(),
                        *ty,
                        *default,
                    )
                })
                .collect(),
            outputs: self
                .sub_outputs
                .iter()
                .map(|o| (o.unity.clone(), o.name.clone(), o.ty))
                .collect(),
        };
        self.imp.reports.push(self.report);
        Ok(info)
    }

    // ---- ids and places

    fn fresh_id(&mut self, base: &str) -> String {
        let mut id = base.to_string();
        let mut i = 2;
        while self.used_ids.contains(&id) {
            id = format!("{base}_{i}");
            i += 1;
        }
        self.used_ids.insert(id.clone());
        id
    }

    fn place(&self, n: &Node) -> Option<String> {
        Some(format!("node `{}` ({})", n.name, n.id))
    }

    fn add_node(&mut self, node: OutNode, from: Option<&Node>, offset: f64) {
        if let Some(n) = from {
            if let Some([x, y]) = n.position {
                self.positions.insert(
                    node.id.clone(),
                    json!([(x + offset).round() as i64, y.round() as i64]),
                );
            }
            if offset == 0.0 {
                self.unity_ids
                    .insert(node.id.clone(), Value::from(n.id.clone()));
            }
            if let Some(gid) = &n.group {
                self.groups
                    .entry(gid.clone())
                    .or_default()
                    .push(node.id.clone());
            }
        }
        self.out_nodes.push(node);
    }

    fn edge(&mut self, from: String, to: String) {
        self.out_edges.push((from, to));
    }

    fn connected(&self, n: &Node, slot: &Slot) -> bool {
        self.incoming.contains_key(&(n.id.clone(), slot.id))
    }

    fn used(&self, n: &Node, slot: &Slot) -> bool {
        self.outgoing.contains_key(&(n.id.clone(), slot.id))
    }

    // ---- Unity's width rule

    fn out_width(&self, node: &str, slot: i64, depth: usize) -> usize {
        let Some(n) = self.nodes_by_id.get(node).map(|i| &self.g.nodes[*i]) else {
            return 4;
        };
        match n.slot(slot, false).map(|s| fixed_width(&s.class)) {
            Some(Some(w)) => w,
            Some(None) => self.dyn_width(n, depth + 1),
            None => 4,
        }
    }

    /// The width Unity resolves a node's dynamic slots to: the lowest connected non-float
    /// width, float if only floats or nothing is connected (unconnected slots do not count).
    fn dyn_width(&self, n: &Node, depth: usize) -> usize {
        if depth > 64 {
            return 4;
        }
        if let Some(w) = self.widths.borrow().get(&n.id) {
            return *w;
        }
        let mut widths = Vec::new();
        for s in n.slots.iter().filter(|s| s.input && is_dynamic(&s.class)) {
            if let Some((src, sslot)) = self.incoming.get(&(n.id.clone(), s.id)) {
                widths.push(self.out_width(src, *sslot, depth));
            }
        }
        let w = widths
            .iter()
            .copied()
            .filter(|w| *w != 1)
            .min()
            .unwrap_or(1);
        self.widths.borrow_mut().insert(n.id.clone(), w);
        w
    }

    // ---- the target and master stack

    fn target(&mut self) {
        let mut master = Vec::new();
        let set = |s: &mut Map<String, Value>, k: &str, v: Value| {
            s.insert(k.into(), v);
        };
        let mut settings = Map::new();
        if self.g.serialisation == unity::Serialisation::Old {
            let active = self
                .g
                .active_output
                .as_ref()
                .and_then(|id| self.nodes_by_id.get(id))
                .map(|i| &self.g.nodes[*i]);
            match active.map(|n| (n, n.class.as_str())) {
                Some((n, "PBRMasterNode")) => {
                    self.kind = GraphKind::Lit;
                    // m_Model: 0 Specular, 1 Metallic (the default).
                    let notes = self.set_workflow(&mut settings, n.int("m_Model") == Some(0));
                    master.push(entry("PBR master", "lit", Outcome::Imported, notes));
                    map_surface(
                        &mut settings,
                        &mut master,
                        n.int("m_SurfaceType"),
                        n.int("m_AlphaMode"),
                        None,
                    );
                    if n.fields.get("m_TwoSided").and_then(Value::as_bool) == Some(true) {
                        set(&mut settings, "two_sided", Value::Bool(true));
                    }
                    let clip = n
                        .slots
                        .iter()
                        .find(|s| s.name == "AlphaClipThreshold")
                        .is_some_and(|s| {
                            self.connected(n, s) || s.value().as_f64().unwrap_or(0.0) > 0.0
                        });
                    // SG 7 clips when the threshold is connected or above zero.
                    set(&mut settings, "alpha_clip", Value::Bool(clip));
                }
                Some((n, "UnlitMasterNode")) => {
                    self.kind = GraphKind::Unlit;
                    master.push(entry("Unlit master", "unlit", Outcome::Imported, vec![]));
                    map_surface(
                        &mut settings,
                        &mut master,
                        n.int("m_SurfaceType"),
                        n.int("m_AlphaMode"),
                        None,
                    );
                    if n.fields.get("m_TwoSided").and_then(Value::as_bool) == Some(true) {
                        set(&mut settings, "two_sided", Value::Bool(true));
                    }
                    let clip = n
                        .slots
                        .iter()
                        .find(|s| s.name == "AlphaClipThreshold")
                        .is_some_and(|s| {
                            self.connected(n, s) || s.value().as_f64().unwrap_or(0.0) > 0.0
                        });
                    set(&mut settings, "alpha_clip", Value::Bool(clip));
                }
                other => master.push(entry(
                    "master",
                    "unlit",
                    Outcome::Unsupported,
                    vec![format!(
                        "master node {} is not supported; imported as an Unlit graph",
                        other.map_or("(none)", |(_, class)| class)
                    )],
                )),
            }
        } else {
            let universal = self.g.targets.iter().find(|t| {
                t.get("m_Type")
                    .and_then(Value::as_str)
                    .is_some_and(|t| t.ends_with(".UniversalTarget"))
            });
            for t in &self.g.targets {
                let ty = t.get("m_Type").and_then(Value::as_str).unwrap_or("");
                if !ty.ends_with(".UniversalTarget") {
                    master.push(entry(
                        ty.rsplit('.').next().unwrap_or(ty),
                        "",
                        Outcome::Imported,
                        vec!["a non-URP target; ignored (Penumbra imports the URP target)".into()],
                    ));
                }
            }
            match universal {
                None => master.push(entry(
                    "target",
                    "unlit",
                    Outcome::Unsupported,
                    vec![
                        "the graph has no URP (UniversalTarget) target; imported as an Unlit graph"
                            .into(),
                    ],
                )),
                Some(t) => {
                    let int = |k: &str| t.get(k).and_then(Value::as_i64);
                    let boolean = |k: &str| t.get(k).and_then(Value::as_bool);
                    let sub = t
                        .get("(subtarget)")
                        .and_then(|s| s.get("m_Type"))
                        .and_then(Value::as_str)
                        .unwrap_or("");
                    match sub.rsplit('.').next().unwrap_or("") {
                        "UniversalLitSubTarget" => {
                            self.kind = GraphKind::Lit;
                            let s = t.get("(subtarget)").unwrap_or(&Value::Null);
                            // m_WorkflowMode: 0 Specular, 1 Metallic (the default).
                            let mut notes = self.set_workflow(
                                &mut settings,
                                s.get("m_WorkflowMode").and_then(Value::as_i64) == Some(0),
                            );
                            let mut outcome = Outcome::Imported;
                            if s.get("m_ClearCoat").and_then(Value::as_bool) == Some(true) {
                                notes.push("Clear Coat is not supported".into());
                                outcome = Outcome::Approximated;
                            }
                            // Fragment Normal Space: Tangent 0, Object 1, World 2.
                            match s.get("m_NormalDropOffSpace").and_then(Value::as_i64) {
                                Some(1) => set(
                                    &mut settings,
                                    "fragment_normal_space",
                                    Value::from("object"),
                                ),
                                Some(2) => set(
                                    &mut settings,
                                    "fragment_normal_space",
                                    Value::from("world"),
                                ),
                                _ => {}
                            }
                            master.push(entry("Lit", "lit", outcome, notes));
                        }
                        "UniversalUnlitSubTarget" => {
                            self.kind = GraphKind::Unlit;
                            master.push(entry("Unlit", "unlit", Outcome::Imported, vec![]));
                        }
                        other => master.push(entry(
                            other,
                            "unlit",
                            Outcome::Unsupported,
                            vec![format!(
                                "URP sub-target `{other}` is not supported; imported as an Unlit graph"
                            )],
                        )),
                    }
                    let preserve = t
                        .get("(subtarget)")
                        .and_then(|s| s.get("m_BlendModePreserveSpecular"))
                        .and_then(Value::as_bool);
                    map_surface(
                        &mut settings,
                        &mut master,
                        int("m_SurfaceType"),
                        int("m_AlphaMode"),
                        preserve,
                    );
                    // RenderFace: Both 0, Back 1, Front 2 (v1); m_TwoSided (v0).
                    match int("m_RenderFace") {
                        Some(0) => set(&mut settings, "two_sided", Value::Bool(true)),
                        Some(1) => set(&mut settings, "cull", Value::from("front")),
                        Some(2) => set(&mut settings, "cull", Value::from("back")),
                        Some(v) => master.push(entry(
                            "render face",
                            "",
                            Outcome::Approximated,
                            vec![format!("`m_RenderFace` {v} is unknown; front faces drawn")],
                        )),
                        None => {
                            if boolean("m_TwoSided") == Some(true) {
                                set(&mut settings, "two_sided", Value::Bool(true));
                            }
                        }
                    }
                    set(
                        &mut settings,
                        "alpha_clip",
                        Value::Bool(boolean("m_AlphaClip").unwrap_or(false)),
                    );
                    if let Some(v) = boolean("m_CastShadows") {
                        set(&mut settings, "cast_shadows", Value::Bool(v));
                    }
                    if let Some(v) = boolean("m_ReceiveShadows") {
                        set(&mut settings, "receive_shadows", Value::Bool(v));
                    }
                    // Shader Graph's ZTestMode is Unity's CompareFunction: Never 1, Less 2,
                    // Equal 3, LEqual 4, Greater 5, NotEqual 6, GEqual 7, Always 8.
                    match int("m_ZTestMode") {
                        None | Some(4) => {}
                        Some(z) => {
                            let test = match z {
                                2 => Some("less"),
                                3 => Some("equal"),
                                5 => Some("greater"),
                                7 => Some("greater_equal"),
                                8 => Some("always"),
                                _ => None,
                            };
                            match test {
                                Some(t) => set(&mut settings, "depth_test", Value::from(t)),
                                None => master.push(entry(
                                    "depth test",
                                    "",
                                    Outcome::Approximated,
                                    vec![format!("ZTest mode {z} (Never, NotEqual or unknown) has no Penumbra equivalent; the graph tests less-or-equal")],
                                )),
                            }
                        }
                    }
                    // ZWriteControl: Auto 0, ForceEnabled 1, ForceDisabled 2.
                    match int("m_ZWriteControl") {
                        None | Some(0) => {}
                        Some(1) => set(&mut settings, "depth_write", Value::from("on")),
                        Some(2) => set(&mut settings, "depth_write", Value::from("off")),
                        Some(z) => master.push(entry(
                            "depth write",
                            "",
                            Outcome::Approximated,
                            vec![format!(
                                "ZWrite control {z} is unknown; depth write follows the surface"
                            )],
                        )),
                    }
                }
            }
        }
        self.settings = settings;
        self.report.master.extend(master);
    }

    /// The Penumbra slot for a Unity block or master slot name, or why it has none.
    /// Sets the Lit stack's workflow from Unity's Workflow Mode (URP's PBR Lit, metallic or
    /// specular) and returns the report note.
    fn set_workflow(&mut self, settings: &mut Map<String, Value>, specular: bool) -> Vec<String> {
        let (workflow, name) = if specular {
            (Workflow::Specular, "specular")
        } else {
            (Workflow::Metallic, "metallic")
        };
        self.workflow = workflow;
        settings.insert("workflow".into(), Value::from(name));
        vec![format!(
            "URP's PBR Lit, {name} workflow (`\"workflow\": \"{name}\"`, penumbra::pbr::fragment_pbr)"
        )]
    }

    fn master_slot(&self, unity: &str) -> Result<String, String> {
        let name = match unity {
            "Albedo" | "BaseColor" | "Color" => "BaseColor",
            "Normal" | "NormalTS" => "NormalTS",
            "VertexPosition" => "Position",
            "VertexNormal" => "Normal",
            "VertexTangent" => "Tangent",
            other => other,
        };
        let name = if self.kind == GraphKind::Unlit && name == "BaseColor" {
            "Color"
        } else {
            name
        };
        if penumbra_graph::master::slots_for(self.kind)
            .iter()
            .any(|s| s.name == name)
        {
            if self.kind == GraphKind::Lit && !self.workflow.has_block(name) {
                return Err(format!(
                    "the {} workflow has no {name} block (Unity shows it only in the other workflow); the slot is dropped",
                    if self.workflow == Workflow::Specular { "specular" } else { "metallic" }
                ));
            }
            Ok(name.to_string())
        } else {
            Err(format!(
                "the {} master stack has no slot `{name}`; the slot is dropped",
                self.kind.name()
            ))
        }
    }

    fn master_node(&mut self, n: &Node) {
        if n.class == "SubGraphOutputNode" {
            let mut slots: Vec<&Slot> = n.slots.iter().filter(|s| s.input).collect();
            slots.sort_by_key(|s| s.id);
            let mut used = HashSet::new();
            for s in slots {
                let mut name = ident(&s.name);
                let mut i = 2;
                while !used.insert(name.clone()) {
                    name = format!("{}_{i}", ident(&s.name));
                    i += 1;
                }
                let (ty, mut notes, mut outcome) = match slot_type(&s.class) {
                    Some(t) => (t, vec![], Outcome::Imported),
                    None => (
                        ValueType::Vector4,
                        vec![format!(
                            "slot type {} is not supported; vector4 used",
                            s.class
                        )],
                        Outcome::Unsupported,
                    ),
                };
                let value = if self.connected(n, s) || ty.is_handle() {
                    None
                } else {
                    let c = channels(s.value()).unwrap_or_default();
                    let w = ty.width().unwrap_or(1);
                    let v: Vec<f64> = (0..w).map(|i| c.get(i).copied().unwrap_or(0.0)).collect();
                    Some(numbers(&v))
                };
                if name != s.name {
                    notes.push(format!("Unity's `{}` renamed", s.name));
                    outcome = outcome.max(Outcome::Imported);
                }
                self.report
                    .master
                    .push(entry(&s.display, &name, outcome, notes));
                self.sinks.insert(
                    (n.id.clone(), s.id),
                    Sink::SubOutput(self.sub_outputs.len()),
                );
                self.sub_outputs.push(SubOutput {
                    unity: s.name.clone(),
                    name,
                    ty,
                    from: None,
                    value,
                });
            }
            return;
        }
        if self.kind == GraphKind::SubGraph {
            return;
        }
        if n.class.ends_with("MasterNode") && self.g.active_output.as_deref() != Some(&n.id) {
            self.report.nodes.push(NodeEntry {
                unity_type: n.full_type.clone(),
                unity_id: n.id.clone(),
                name: n.name.clone(),
                ids: vec![],
                outcome: Outcome::Imported,
                notes: vec!["an inactive master node; not used".into()],
            });
            return;
        }
        for s in n.slots.iter().filter(|s| s.input) {
            let unity = if n.class == "BlockNode" {
                // `VertexDescription.Normal` is the vertex normal, `SurfaceDescription.X` a
                // fragment slot.
                let d = n.str("m_SerializedDescriptor").unwrap_or(&s.name);
                match d.split_once('.') {
                    Some(("VertexDescription", name)) => format!("Vertex{name}"),
                    Some((_, name)) => name.to_string(),
                    None => d.to_string(),
                }
            } else if s.display.starts_with("Vertex ") {
                s.display.replace(' ', "")
            } else {
                s.name.replace(' ', "")
            };
            let connected = self.connected(n, s);
            match self.master_slot(&unity) {
                Ok(slot) => {
                    self.sinks
                        .insert((n.id.clone(), s.id), Sink::Master(slot.clone()));
                }
                Err(why) => {
                    let value = channels(s.value()).unwrap_or_default();
                    let neutral = value.iter().all(|x| *x == 0.0);
                    let (outcome, note) = if connected {
                        (Outcome::Approximated, why)
                    } else if matches!(unity.as_str(), "Metallic" | "Specular") && !neutral {
                        (
                            Outcome::Approximated,
                            format!("{why} (its value {} is lost)", value[0]),
                        )
                    } else {
                        (
                            Outcome::Imported,
                            format!("{why}; it was unconnected at a neutral value"),
                        )
                    };
                    self.report
                        .master
                        .push(entry(&unity, "", outcome, vec![note]));
                    self.sinks.insert((n.id.clone(), s.id), Sink::Dropped);
                }
            }
        }
    }

    /// Constants for master slots nothing is connected to, when they differ from Penumbra's
    /// defaults.
    fn unconnected_master(&mut self) {
        if self.kind == GraphKind::SubGraph {
            return;
        }
        let slots = penumbra_graph::master::slots_for(self.kind);
        let masters: Vec<&Node> = self
            .g
            .nodes
            .iter()
            .filter(|n| {
                n.class == "BlockNode"
                    || (n.class.ends_with("MasterNode")
                        && self.g.active_output.as_deref() == Some(&n.id))
            })
            .collect();
        for n in masters {
            for s in n.slots.iter().filter(|s| s.input) {
                let Some(Sink::Master(slot)) = self.sinks.get(&(n.id.clone(), s.id)).cloned()
                else {
                    continue;
                };
                if self.connected(n, s) || slot_binding(s).is_some() {
                    if !self.connected(n, s) {
                        self.report.master.push(entry(
                            &slot,
                            &slot,
                            Outcome::Imported,
                            vec!["the mesh's value (unconnected)".into()],
                        ));
                    }
                    continue;
                }
                let Some(spec) = slots.iter().find(|x| x.name == slot) else {
                    continue;
                };
                let mut c = channels(s.value()).unwrap_or_default();
                let mut notes = Vec::new();
                if s.class == "ColorRGBMaterialSlot" && s.int("m_ColorMode").unwrap_or(0) == 0 {
                    let before = c.clone();
                    for x in c.iter_mut().take(3) {
                        *x = srgb_to_linear(*x);
                    }
                    if before != c {
                        notes.push("Unity's sRGB colour converted to linear".into());
                    }
                }
                let w = spec.ty.width().unwrap_or(1);
                let v: Vec<f64> = (0..w).map(|i| c.get(i).copied().unwrap_or(0.0)).collect();
                let default = spec.default.channels();
                let same = v
                    .iter()
                    .zip(&default)
                    .all(|(a, b)| (*a as f32 - *b).abs() < 1e-6);
                let outcome = if notes.is_empty() {
                    Outcome::Imported
                } else {
                    Outcome::Converted
                };
                if !same {
                    self.master.push((slot.clone(), numbers(&v)));
                }
                self.report.master.push(entry(&slot, &slot, outcome, notes));
            }
        }
        // Report the connected slots too.
        let connected: Vec<String> = self
            .master
            .iter()
            .filter(|(_, v)| v.is_string())
            .map(|(k, _)| k.clone())
            .collect();
        for slot in connected {
            self.report.master.push(entry(
                &slot,
                &slot,
                Outcome::Imported,
                vec!["connected".into()],
            ));
        }
    }

    // ---- properties and keywords

    fn properties(&mut self) -> Result<(), ImportError> {
        let sub = self.kind == GraphKind::SubGraph;
        let mut used_names = HashSet::new();
        for p in &self.g.properties {
            let mut notes = Vec::new();
            let mut outcome = Outcome::Imported;
            // The reference: Unity's effective reference name; a sub-graph input is named
            // after it without the leading underscore.
            let reference = if sub {
                let base = if p.reference.is_empty() {
                    ident(&p.name)
                } else {
                    ident(p.reference.trim_start_matches('_'))
                };
                let mut name = base.clone();
                let mut i = 2;
                while !used_names.insert(name.clone()) {
                    name = format!("{base}_{i}");
                    i += 1;
                }
                name
            } else {
                let mut r = p.reference.clone();
                if r.is_empty() {
                    r = format!("_{}", ident(&p.name));
                    notes.push(format!(
                        "no reference name in the file; `{r}` made from the display name"
                    ));
                } else if !valid_reference(&r) {
                    let fixed = format!("_{}", ident(&r));
                    notes.push(format!(
                        "reference `{r}` is not a valid Penumbra reference; renamed `{fixed}` (materials that set `{r}` need the new name)"
                    ));
                    outcome = Outcome::Approximated;
                    r = fixed;
                }
                let base = r.clone();
                let mut i = 2;
                while !used_names.insert(r.clone()) {
                    r = format!("{base}_{i}");
                    i += 1;
                }
                r
            };
            let value = p.fields.get("m_Value").cloned().unwrap_or(Value::Null);
            let mut extra: Vec<(&str, Value)> = Vec::new();
            let class = p.class.as_str();
            let (ty, default): (Option<ValueType>, Value) = match class {
                "ColorShaderProperty" => {
                    let c = channels(&value).unwrap_or_else(|| vec![1.0; 4]);
                    let hdr = p.int("m_ColorMode") == Some(1);
                    let mut v = c.clone();
                    v.resize(4, 1.0);
                    if !hdr {
                        for x in v.iter_mut().take(3) {
                            *x = srgb_to_linear(*x);
                        }
                        if v[..3] != c[..3.min(c.len())] {
                            notes.push("Unity's sRGB colour converted to linear".into());
                            outcome = outcome.max(Outcome::Converted);
                        }
                        // A Default-mode colour holds 0 to 1 (Unity's picker cannot go higher);
                        // a file that says more would fail `graph check`, so clamp and say so.
                        if v.iter().any(|x| *x > 1.0) {
                            for x in v.iter_mut() {
                                *x = x.min(1.0);
                            }
                            notes.push("the colour is not HDR but has components above 1; they are clamped to 1 (make the property HDR in Unity to keep them)".into());
                            outcome = outcome.max(Outcome::Approximated);
                        }
                    } else {
                        extra.push(("hdr", Value::Bool(true)));
                    }
                    (Some(ValueType::Vector4), numbers(&v))
                }
                "Vector1ShaderProperty" => {
                    let x = value.as_f64().unwrap_or(0.0);
                    match p.int("m_FloatType").unwrap_or(0) {
                        0 => {}
                        1 => {
                            let r = p.fields.get("m_RangeValues");
                            let get = |k: &str| {
                                r.and_then(|r| r.get(k))
                                    .and_then(Value::as_f64)
                                    .unwrap_or(0.0)
                            };
                            extra.push(("mode", Value::from("slider")));
                            extra.push(("min", number(get("x"))));
                            extra.push(("max", number(get("y"))));
                        }
                        2 => {
                            notes.push(
                                "an Integer property; Penumbra's float is not rounded".into(),
                            );
                            outcome = Outcome::Approximated;
                        }
                        t => {
                            notes.push(format!(
                                "float type {t} (an enum) imported as a plain float"
                            ));
                            outcome = Outcome::Approximated;
                        }
                    }
                    (Some(ValueType::Float), number(x))
                }
                "Vector2ShaderProperty" | "Vector3ShaderProperty" | "Vector4ShaderProperty" => {
                    let w = (class.as_bytes()[6] - b'0') as usize;
                    let c = channels(&value).unwrap_or_default();
                    let v: Vec<f64> = (0..w).map(|i| c.get(i).copied().unwrap_or(0.0)).collect();
                    (Some(ValueType::vector(w)), numbers(&v))
                }
                "Texture2DShaderProperty" => {
                    let (default, srgb, n, o) = self.texture_default(
                        &value,
                        p.int("m_DefaultType").unwrap_or(0),
                        &format!("property `{}`", p.name),
                        Some(&p.id),
                    )?;
                    notes.extend(n);
                    outcome = outcome.max(o);
                    if let Some(s) = srgb {
                        extra.push(("srgb", Value::Bool(s)));
                    }
                    (Some(ValueType::Texture2D), default)
                }
                "SamplerStateShaderProperty" => {
                    let get = |k: &str| value.get(k).and_then(Value::as_i64).unwrap_or(0);
                    let filter = match get("m_filter") {
                        1 => "point",
                        _ => "linear",
                    };
                    let wrap = match get("m_wrap") {
                        1 => "clamp",
                        2 | 3 => "mirror",
                        _ => "repeat",
                    };
                    if get("m_wrap") == 3 {
                        notes.push("Mirror Once wrap became Mirror".into());
                        outcome = Outcome::Approximated;
                    }
                    extra.push(("filter", Value::from(filter)));
                    extra.push(("wrap", Value::from(wrap)));
                    (Some(ValueType::Sampler), Value::Null)
                }
                "BooleanShaderProperty" => {
                    let b = value.as_bool().unwrap_or(false);
                    self.props.insert(p.id.clone(), PropRef::Boolean(b));
                    self.report.properties.push(entry(&p.name, "", Outcome::Approximated, vec![format!("Penumbra has no boolean material properties (material booleans are keywords); Property nodes reading it become a Boolean node fixed at {b}")]));
                    self.inputs_out
                        .push((p.id.clone(), String::new(), ValueType::Boolean, None));
                    continue;
                }
                other => {
                    self.props.insert(
                        p.id.clone(),
                        PropRef::Unsupported(format!("property type {other} is not supported")),
                    );
                    self.report.properties.push(entry(
                        &p.name,
                        "",
                        Outcome::Unsupported,
                        vec![format!("property type `{other}` has no Penumbra equivalent; its Property nodes are placeholders")],
                    ));
                    self.inputs_out
                        .push((p.id.clone(), String::new(), ValueType::Float, None));
                    continue;
                }
            };
            // Every arm above that has no type continues the loop.
            let Some(ty) = ty else {
                continue;
            };
            if sub {
                let pv = if ty.is_handle() {
                    None
                } else {
                    channels(&default)
                        .map(|c| PValue::vector(&c.iter().map(|x| *x as f32).collect::<Vec<_>>()))
                };
                if ty == ValueType::Texture2D && !default.is_null() {
                    notes.push("a sub-graph texture input has no default in Penumbra; connect it in every use".into());
                }
                self.inputs_out
                    .push((p.id.clone(), reference.clone(), ty, pv));
            } else {
                let type_name = match ty {
                    ValueType::Vector4 if class == "ColorShaderProperty" => "color",
                    t => t.name(),
                };
                let mut pairs: Vec<(&str, Value)> = vec![
                    ("name", Value::from(p.name.clone())),
                    ("reference", Value::from(reference.clone())),
                    ("type", Value::from(type_name)),
                ];
                if !default.is_null() {
                    pairs.push(("default", default.clone()));
                }
                pairs.extend(extra);
                self.properties_out.push(ordered(&pairs));
                self.inputs_out
                    .push((p.id.clone(), reference.clone(), ty, None));
            }
            self.props.insert(
                p.id.clone(),
                PropRef::Value {
                    reference: reference.clone(),
                },
            );
            self.report
                .properties
                .push(entry(&p.name, &reference, outcome, notes));
        }
        Ok(())
    }

    /// A texture default from a `{"m_SerializedTexture": ...}` value: (default, srgb, notes,
    /// outcome).
    fn texture_default(
        &mut self,
        value: &Value,
        default_type: i64,
        what: &str,
        property: Option<&str>,
    ) -> Result<(Value, Option<bool>, Vec<String>, Outcome), ImportError> {
        let mut notes = Vec::new();
        let mut outcome = Outcome::Imported;
        let reference = value
            .get("m_SerializedTexture")
            .and_then(Value::as_str)
            .unwrap_or("");
        let by_type =
            |t: i64, notes: &mut Vec<String>, outcome: &mut Outcome| -> (Value, Option<bool>) {
                match t {
                    0 => (Value::from("white"), None),
                    1 => (Value::from("black"), None),
                    2 => (Value::from("grey"), None),
                    3 => (Value::from("bump"), None),
                    4 => {
                        notes.push("Linear Grey became Penumbra's grey".into());
                        *outcome = Outcome::Approximated;
                        (Value::from("grey"), None)
                    }
                    other => {
                        notes.push(format!("default texture type {other} (red) became white"));
                        *outcome = Outcome::Approximated;
                        (Value::from("white"), None)
                    }
                }
            };
        let Some(guid) = meta::guid_in(reference) else {
            let (v, s) = by_type(default_type, &mut notes, &mut outcome);
            return Ok((v, s, notes, outcome));
        };
        if guid == BUILTIN_GUID {
            notes.push("a Unity built-in texture; the default type is used instead".into());
            let (v, s) = by_type(default_type, &mut notes, &mut outcome);
            return Ok((v, s, notes, Outcome::Approximated.max(outcome)));
        }
        let Some(asset) = self.imp.project.asset(&guid).cloned() else {
            return Err(ImportError::new(
                &self.g.path,
                Some(what.to_string()),
                format!(
                    "texture GUID {guid} has no .meta file in the Unity project `{}`; the texture was moved or deleted: reassign it in Unity, or pass --unity-project with the right project",
                    self.imp.project.root.display()
                ),
            ));
        };
        let mut warnings = Vec::new();
        let path = self.imp.texture_path(&asset.path, &mut warnings);
        self.report.warnings.extend(warnings);
        let srgb = (asset.int("sRGBTexture") == Some(0) || asset.int("textureType") == Some(1))
            .then_some(false);
        // The texture's own sampler (its import settings) matters where a sample node reads
        // this property with no Sampler connected.
        // filterMode: -1 default (bilinear), 0 point, 1 bilinear, 2 trilinear; wrapU: -1
        // default (repeat), 0 repeat, 1 clamp, 2 mirror, 3 mirror once.
        let filter = asset.int("filterMode").unwrap_or(-1);
        let wrap = asset.int("wrapU").unwrap_or(-1);
        if filter == 0 || (1..=3).contains(&wrap) {
            let what = format!(
                "the texture's import settings ({} filter, {} wrap) are not imported",
                if filter == 0 { "point" } else { "linear" },
                match wrap {
                    1 => "clamp",
                    2 => "mirror",
                    3 => "mirror once",
                    _ => "repeat",
                }
            );
            if property.is_some_and(|p| self.own_sampler_used(p)) {
                notes.push(format!("{what}: a sample node uses its own sampler, which is Penumbra's default (linear, repeat); connect a SamplerState"));
                outcome = Outcome::Approximated;
            } else {
                notes.push(format!(
                    "{what}; every sample node connects its own Sampler, so nothing changes"
                ));
            }
        }
        Ok((Value::from(path), srgb, notes, outcome))
    }

    /// Whether some sample node reads texture property `prop` with its Sampler unconnected.
    fn own_sampler_used(&self, prop: &str) -> bool {
        for n in self.g.nodes.iter().filter(|n| {
            n.class == "PropertyNode"
                && n.reference("m_Property", "m_PropertyGuidSerialized")
                    .as_deref()
                    == Some(prop)
        }) {
            for s in n.slots.iter().filter(|s| !s.input) {
                for (to, _) in self
                    .outgoing
                    .get(&(n.id.clone(), s.id))
                    .into_iter()
                    .flatten()
                {
                    let Some(t) = self.nodes_by_id.get(to).map(|i| &self.g.nodes[*i]) else {
                        continue;
                    };
                    if t.class.starts_with("SampleTexture2D") {
                        if let Some(sampler) = t.slots.iter().find(|s| s.name == "Sampler") {
                            if !self.connected(t, sampler) {
                                return true;
                            }
                        }
                    }
                }
            }
        }
        false
    }

    fn keywords(&mut self) {
        for k in &self.g.keywords {
            let mut notes = Vec::new();
            let mut outcome = Outcome::Imported;
            let is_enum = k.int("m_KeywordType").unwrap_or(0) == 1;
            if is_enum && k.reference == "MATERIAL_QUALITY" {
                // Unity's built-in Material Quality keyword: its Keyword nodes become
                // MaterialQuality nodes; the pipeline sets it from the scene.
                self.keywords
                    .insert(k.id.clone(), Some(k.reference.clone()));
                self.enum_entries.insert(k.id.clone(), Vec::new());
                self.report.keywords.push(entry(
                    &k.name,
                    &k.reference,
                    Outcome::Imported,
                    vec!["Unity's built-in Material Quality keyword: read by MaterialQuality nodes, set by the scene's `material_quality`".into()],
                ));
                continue;
            }
            if k.int("m_KeywordType").unwrap_or(0) > 1 {
                self.keywords.insert(k.id.clone(), None);
                self.report.keywords.push(entry(
                    &k.name,
                    &k.reference,
                    Outcome::Unsupported,
                    vec![format!(
                        "keyword type {} is unknown; its Keyword nodes are placeholders",
                        k.int("m_KeywordType").unwrap_or(0)
                    )],
                ));
                continue;
            }
            // An enum's entries: (Unity id, display name, reference suffix).
            let raw_entries: Vec<(i64, String, String)> = k
                .fields
                .get("m_Entries")
                .and_then(Value::as_array)
                .map(|a| {
                    a.iter()
                        .filter_map(|e| {
                            Some((
                                e.get("id").and_then(Value::as_i64).unwrap_or(0),
                                e.get("displayName")?.as_str()?.to_string(),
                                e.get("referenceName")?.as_str()?.to_string(),
                            ))
                        })
                        .collect()
                })
                .unwrap_or_default();
            let mut reference = k.reference.clone();
            if !valid_keyword(&reference) {
                let fixed = ident(&reference).to_ascii_uppercase();
                let fixed = if valid_keyword(&fixed) {
                    fixed
                } else {
                    format!("K_{fixed}")
                };
                notes.push(format!(
                    "`{reference}` is not UPPER_SNAKE_CASE; renamed `{fixed}`"
                ));
                outcome = Outcome::Approximated;
                reference = fixed;
            }
            let pipeline = penumbra_graph::master::SHADOW_KEYWORDS.contains(&reference.as_str());
            let definition = match k.int("m_KeywordDefinition").unwrap_or(0) {
                _ if pipeline => {
                    notes.push("a pipeline keyword: read as predefined".into());
                    "predefined"
                }
                0 => "shader_feature",
                1 => "multi_compile",
                2 => "predefined",
                3 => {
                    notes.push("Dynamic Branch (a runtime uniform branch) imported as shader_feature: variants are compiled instead".into());
                    outcome = Outcome::Approximated;
                    "shader_feature"
                }
                other => {
                    notes.push(format!(
                        "definition {other} is unknown; shader_feature used"
                    ));
                    outcome = Outcome::Approximated;
                    "shader_feature"
                }
            };
            if reference == "SHADERGRAPH_PREVIEW" {
                notes.push("SHADERGRAPH_PREVIEW is set by Penumbra's previews and cannot be declared; the keyword is dropped and its Keyword nodes are placeholders".into());
                self.keywords.insert(k.id.clone(), None);
                self.report
                    .keywords
                    .push(entry(&k.name, &reference, Outcome::Unsupported, notes));
                continue;
            }
            let scope = if k.int("m_KeywordScope") == Some(1) {
                "global"
            } else {
                "local"
            };
            let stage = match k.int("m_KeywordStages").unwrap_or(0) {
                0 | 63 => Value::Null,
                2 => Value::from("fragment"),
                other => {
                    notes.push(format!(
                        "stages {other} are not supported; the keyword applies to all stages"
                    ));
                    Value::Null
                }
            };
            let (ty, default, entries) = if is_enum {
                // Unity's value is the default entry's index.
                let index = k.int("m_Value").unwrap_or(0);
                let index = if index >= 0 && (index as usize) < raw_entries.len() {
                    index
                } else {
                    notes.push(format!(
                        "default entry {index} does not exist; the first is used"
                    ));
                    0
                };
                let list: Vec<Value> = raw_entries
                    .iter()
                    .map(|(_, name, suffix)| json!({"name": name, "reference": suffix}))
                    .collect();
                self.enum_entries.insert(
                    k.id.clone(),
                    raw_entries
                        .iter()
                        .map(|(id, name, _)| (*id, name.clone()))
                        .collect(),
                );
                ("enum", Value::from(index), Value::Array(list))
            } else {
                (
                    "boolean",
                    Value::Bool(k.int("m_Value").unwrap_or(0) != 0),
                    Value::Null,
                )
            };
            self.keywords_out.push(ordered(&[
                ("name", Value::from(k.name.clone())),
                ("reference", Value::from(reference.clone())),
                ("type", Value::from(ty)),
                ("definition", Value::from(definition)),
                ("default", default),
                ("entries", entries),
                ("scope", Value::from(scope)),
                ("stage", stage),
            ]));
            self.keywords.insert(k.id.clone(), Some(reference.clone()));
            self.report
                .keywords
                .push(entry(&k.name, &reference, outcome, notes));
        }
    }

    // ---- nodes

    fn node(&mut self, n: &'g Node) -> Result<(), ImportError> {
        let class = n.class.as_str();
        if class == "BlockNode" || class == "SubGraphOutputNode" || class.ends_with("MasterNode") {
            self.master_node(n);
            return Ok(());
        }
        let how = mapping::mapping(class).map(|m| m.how);
        match (class, how) {
            ("PropertyNode", _) => self.property_node(n),
            ("KeywordNode", _) => self.keyword_node(n),
            ("SubGraphNode", _) => self.subgraph_node(n)?,
            ("CustomFunctionNode", _) => self.custom_function(n)?,
            ("MainLightDirectionNode", _) => self.main_light_direction(n),
            ("UVNode", _) => self.flipped_input(n, "UV", Flip::OneMinusY),
            // Pixel mode already counts y up from the bottom, as Unity's.
            ("ScreenPositionNode", _) if n.int("m_ScreenSpaceType") == Some(4) => {
                self.mapped(n, "ScreenPosition", Vec::new())?
            }
            ("ScreenPositionNode", _) => {
                let flip = match n.int("m_ScreenSpaceType").unwrap_or(0) {
                    1 => Flip::WMinusY,
                    2 => Flip::NegateY,
                    _ => Flip::OneMinusY,
                };
                self.flipped_input(n, "ScreenPosition", flip)
            }
            ("RedirectNodeData", _) => self.mapped(n, "Redirect", Vec::new())?,
            (_, Some(How::Node(ty))) => self.mapped(n, ty, Vec::new())?,
            (_, Some(How::Unsupported(why))) => self.placeholder(n, why.to_string()),
            (_, _) => self.placeholder(
                n,
                format!(
                    "Unity node type `{}` is not known to the importer",
                    n.full_type
                ),
            ),
        }
        Ok(())
    }

    fn push_entry(&mut self, n: &Node, ids: Vec<String>, outcome: Outcome, notes: Vec<String>) {
        self.report.nodes.push(NodeEntry {
            unity_type: n.full_type.clone(),
            unity_id: n.id.clone(),
            name: n.name.clone(),
            ids,
            outcome,
            notes,
        });
    }

    /// A node of Penumbra type `ty` (a placeholder while the library lacks it).
    fn mapped(&mut self, n: &Node, ty: &str, mut notes: Vec<String>) -> Result<(), ImportError> {
        let Some(def) = node_def(ty) else {
            self.placeholder(
                n,
                format!("Penumbra has no `{ty}` node yet; it imports once the node library has it"),
            );
            return Ok(());
        };
        let mut settings = mapping::node_settings(n, ty);
        let mut texture_outcome = Outcome::Imported;
        if ty == "Texture2DAsset" {
            // Unity's `m_Texture` is the same serialized reference a texture property's
            // default is: the file by its .meta GUID, its sRGB flag from the import settings.
            let value = n.fields.get("m_Texture").cloned().unwrap_or(Value::Null);
            let what = format!("node `{}` (Texture 2D Asset)", n.id);
            let (default, srgb, more, outcome) = self.texture_default(&value, 0, &what, None)?;
            notes.extend(more);
            texture_outcome = outcome;
            settings.fields.insert("texture".into(), default);
            if let Some(srgb) = srgb {
                settings.fields.insert("srgb".into(), Value::Bool(srgb));
            }
        }
        let spec = match (def.build)(&penumbra_graph::nodes::Settings::new(&settings.fields)) {
            Ok(s) => s,
            Err(m) => {
                self.placeholder(n, format!("its settings do not map ({m})"));
                return Ok(());
            }
        };
        // An input the node cannot do without (a sampler's Texture) must come from a Unity
        // slot: Unity writes every slot of a built-in node, so its absence means a damaged file
        // (an `m_Slots` list that lost entries), which imported would only fail `graph check`.
        if let Some(missing) = spec.inputs.iter().find(|p| {
            p.default == PortDefault::Required
                && !n
                    .slots
                    .iter()
                    .any(|s| s.input && mapping::port_name(ty, &s.name) == p.name)
        }) {
            return Err(ImportError::new(
                &self.g.path,
                self.place(n),
                format!(
                    "this {} has no `{}` input slot, which Unity always writes for it; its `m_Slots` list is damaged: save the file again in Unity",
                    n.class, missing.name
                ),
            ));
        }
        // Likewise a texture input whose slot is of another kind (a Texture3D slot on Sample
        // Texture 2D): no edge Unity makes reaches it and its value is no 2D texture.
        let texture_inputs = spec.inputs.iter().filter(|p| {
            p.default == PortDefault::Required && p.ty == PortType::Fixed(ValueType::Texture2D)
        });
        if let Some((port, slot)) = texture_inputs.into_iter().find_map(|p| {
            n.slots
                .iter()
                .find(|s| s.input && mapping::port_name(ty, &s.name) == p.name)
                .filter(|s| !matches!(slot_kind(&s.class), SlotKind::Object("texture 2D")))
                .map(|s| (p.name.clone(), s.class.clone()))
        }) {
            return Err(ImportError::new(
                &self.g.path,
                self.place(n),
                format!(
                    "this {}'s `{port}` input slot is a {slot}, where Unity writes a Texture2DInputMaterialSlot; the file is damaged: save it again in Unity",
                    n.class
                ),
            ));
        }
        notes.extend(settings.notes);
        let mut outcome = if settings.approximated {
            Outcome::Approximated
        } else {
            Outcome::Imported
        }
        .max(texture_outcome);
        if ty == "ViewDirection" && self.g.serialisation == unity::Serialisation::Old {
            // Before Shader Graph 11 View Direction was not normalised; Penumbra's is.
            let only_normalised = n.slots.iter().filter(|s| !s.input).all(|s| {
                self.outgoing
                    .get(&(n.id.clone(), s.id))
                    .into_iter()
                    .flatten()
                    .all(|(to, _)| {
                        self.nodes_by_id.get(to).is_some_and(|i| {
                            matches!(
                                self.g.nodes[*i].class.as_str(),
                                "NormalizeNode" | "FresnelNode"
                            )
                        })
                    })
            });
            if only_normalised {
                notes.push("View Direction before Shader Graph 11 is not normalised and Penumbra's is; every use normalises it, so the result is the same".into());
                outcome = outcome.max(Outcome::Converted);
            } else {
                notes.push("View Direction before Shader Graph 11 is not normalised and Penumbra's is; uses that depend on its length differ".into());
                outcome = Outcome::Approximated;
            }
        }
        let id = self.fresh_id(&slug(&n.name));
        let mut node = OutNode::new(&id, ty, settings.fields);
        let (o, extra) = self.wire(n, &mut node, ty, &spec.inputs, &spec.outputs, &|s| {
            mapping::port_name(ty, &s.name)
        });
        outcome = outcome.max(o);
        notes.extend(extra);
        self.add_node(node, Some(n), 0.0);
        self.push_entry(n, vec![id], outcome, notes);
        Ok(())
    }

    /// Registers where each Unity slot of `n` lands on Penumbra node `node` (ports `inputs`,
    /// `outputs`), and writes constants for unconnected inputs.
    fn wire(
        &mut self,
        n: &Node,
        node: &mut OutNode,
        ty: &str,
        inputs: &[PortSpec],
        outputs: &[PortSpec],
        name_of: &dyn Fn(&Slot) -> String,
    ) -> (Outcome, Vec<String>) {
        let mut outcome = Outcome::Imported;
        let mut notes = Vec::new();
        let id = node.id.clone();
        for s in &n.slots {
            let port = name_of(s);
            if s.input {
                let Some(spec) = inputs.iter().find(|p| p.name == port) else {
                    if self.connected(n, s) {
                        notes.push(format!(
                            "Unity input `{}` has no Penumbra port; its edge is dropped",
                            s.name
                        ));
                        outcome = Outcome::Approximated;
                    }
                    self.sinks.insert((n.id.clone(), s.id), Sink::Dropped);
                    continue;
                };
                self.sinks.insert(
                    (n.id.clone(), s.id),
                    Sink::Port {
                        node: id.clone(),
                        port: port.clone(),
                        uv: is_uv_sink(ty, &port),
                    },
                );
                if !self.connected(n, s) {
                    let (o, extra) = self.unconnected(n, s, node, ty, spec);
                    outcome = outcome.max(o);
                    notes.extend(extra);
                }
            } else if outputs.iter().any(|p| p.name == port) {
                let src = if is_uv_source(ty, &port) {
                    Src::Lazy {
                        raw: format!("{id}.{port}"),
                        base: id.clone(),
                        flip: Flip::OneMinusY,
                    }
                } else {
                    Src::Plain(format!("{id}.{port}"))
                };
                self.sources.insert((n.id.clone(), s.id), src);
            } else if self.used(n, s) {
                notes.push(format!(
                    "Unity output `{}` has no Penumbra port; its edges are dropped",
                    s.name
                ));
                outcome = Outcome::Approximated;
            }
        }
        (outcome, notes)
    }

    /// The constant (or binding node) for an unconnected Unity input.
    fn unconnected(
        &mut self,
        n: &Node,
        s: &Slot,
        node: &mut OutNode,
        ty: &str,
        port: &PortSpec,
    ) -> (Outcome, Vec<String>) {
        let mut notes = Vec::new();
        if let Some(b) = slot_binding(s) {
            return self.binding(n, s, b, node, ty, port);
        }
        match s.class.as_str() {
            "Texture2DInputMaterialSlot" => return self.slot_texture(n, s, node, port),
            "SamplerStateMaterialSlot" | "Texture2DMaterialSlot" => {
                return (Outcome::Imported, notes)
            }
            "GradientInputMaterialSlot" | "GradientMaterialSlot" => {
                return match crate::mapping::gradient(s.value()) {
                    Some((value, approximations)) => {
                        node.inputs.insert(port.name.clone(), value);
                        let outcome = if approximations.is_empty() {
                            Outcome::Imported
                        } else {
                            Outcome::Approximated
                        };
                        (outcome, approximations)
                    }
                    None => (
                        Outcome::Approximated,
                        vec![format!(
                            "`{}`: the inline gradient was not found; the default (white to black) is used",
                            s.name
                        )],
                    ),
                };
            }
            _ => {}
        }
        let Some(mut c) = channels(s.value()) else {
            return (Outcome::Imported, notes);
        };
        let mut outcome = Outcome::Imported;
        if s.class == "ColorRGBMaterialSlot" && s.int("m_ColorMode").unwrap_or(0) == 0 {
            let before = c.clone();
            for x in c.iter_mut().take(3) {
                *x = srgb_to_linear(*x);
            }
            if before != c {
                notes.push(format!(
                    "`{}`: Unity's sRGB colour converted to linear",
                    s.name
                ));
                outcome = Outcome::Converted;
            }
        }
        let values: Vec<f64> = match port.ty {
            PortType::Fixed(ValueType::Boolean) => {
                let b = c.first().copied().unwrap_or(0.0) != 0.0;
                if matches!(&port.default, PortDefault::Value(PValue::Boolean(d)) if *d == b) {
                    return (outcome, notes);
                }
                node.inputs.insert(port.name.clone(), Value::Bool(b));
                return (outcome, notes);
            }
            PortType::Fixed(t) if t.is_vector() => {
                let w = t.width().unwrap_or(1);
                (0..w).map(|i| c.get(i).copied().unwrap_or(0.0)).collect()
            }
            PortType::Fixed(_) => return (outcome, notes),
            _ => {
                // Unity's width rule: unconnected dynamic slots do not count, so the
                // constant is cut to the width of the connected inputs; equal channels are
                // written as one float, which never counts for width in Penumbra either.
                let w = if is_dynamic(&s.class) {
                    self.dyn_width(n, 0)
                } else {
                    fixed_width(&s.class).unwrap_or(4)
                };
                let v: Vec<f64> = c.iter().copied().take(w.max(1)).collect();
                if v.iter().all(|x| *x == v[0]) {
                    vec![v[0]]
                } else {
                    v
                }
            }
        };
        if let PortDefault::Value(d) = &port.default {
            let target = match port.ty {
                PortType::Fixed(t) => t,
                _ => ValueType::vector(values.len()),
            };
            if let Some(d) = d.convert(target) {
                let dc = d.channels();
                if dc.len() == values.len()
                    && dc
                        .iter()
                        .zip(&values)
                        .all(|(a, b)| (*a - *b as f32).abs() <= 1e-6)
                {
                    return (outcome, notes);
                }
            }
        }
        node.inputs.insert(port.name.clone(), numbers(&values));
        (outcome, notes)
    }

    /// An unconnected binding slot: nothing when Penumbra's port has the same binding,
    /// otherwise the node that gives it.
    fn binding(
        &mut self,
        n: &Node,
        s: &Slot,
        b: SlotBinding,
        node: &mut OutNode,
        ty: &str,
        port: &PortSpec,
    ) -> (Outcome, Vec<String>) {
        let mut notes = Vec::new();
        let current = match &port.default {
            PortDefault::Binding(b) => Some(*b),
            _ => None,
        };
        let (want, insert_ty, space): (Option<Binding>, &str, i64) = match b {
            SlotBinding::Uv(ch) => {
                if ch > 3 {
                    notes.push(format!(
                        "`{}` reads UV{ch}; Penumbra meshes have UV0 to UV3, so UV0 is read",
                        s.name
                    ));
                }
                let channel = (1..=3).contains(&ch).then(|| format!("UV{ch}"));
                if current == Some(Binding::Uv0) && is_uv_sink(ty, &port.name) {
                    // The node's UV ports read the chosen set (`uv_channel`).
                    if let Some(c) = &channel {
                        node.settings
                            .insert("uv_channel".into(), Value::from(c.as_str()));
                    }
                    return (
                        if ch > 3 {
                            Outcome::Approximated
                        } else {
                            Outcome::Imported
                        },
                        notes,
                    );
                }
                // A UV input of a non-sampling node reads Unity's UV: UV, then 1 - v.
                let uv = self.fresh_id(&format!("{}_uv", node.id));
                let mut uv_settings = Map::new();
                if let Some(c) = channel {
                    uv_settings.insert("channel".into(), Value::from(c));
                }
                self.add_node(OutNode::new(&uv, "UV", uv_settings), Some(n), -160.0);
                let src = self.make_flip(&format!("{uv}.Out"), &uv, Flip::OneMinusY, Some(n));
                self.uv_flips += 1;
                self.edge(src, format!("{}.{}", node.id, port.name));
                return (
                    if ch > 3 {
                        Outcome::Approximated
                    } else {
                        Outcome::Converted
                    },
                    notes,
                );
            }
            SlotBinding::Normal(sp) => (
                match sp {
                    0 => Some(Binding::NormalOS),
                    2 => Some(Binding::NormalWS),
                    _ => None,
                },
                "NormalVector",
                sp,
            ),
            SlotBinding::Tangent(sp) => {
                ((sp == 0).then_some(Binding::TangentOS), "TangentVector", sp)
            }
            SlotBinding::Bitangent(sp) => (None, "BitangentVector", sp),
            SlotBinding::Position(sp) => (
                match sp {
                    0 => Some(Binding::PositionOS),
                    2 | 4 => Some(Binding::PositionWS),
                    _ => None,
                },
                "Position",
                sp,
            ),
            SlotBinding::ViewDir(sp) => {
                ((sp == 2).then_some(Binding::ViewDirWS), "ViewDirection", sp)
            }
            SlotBinding::Other => {
                notes.push(format!(
                    "`{}` reads a mesh value Penumbra has no node for; left at the port's default",
                    s.name
                ));
                return (Outcome::Approximated, notes);
            }
        };
        if want.is_some() && current == want {
            return (Outcome::Imported, notes);
        }
        let Some(space) = mapping::space(space) else {
            notes.push(format!("`{}`: screen space is not supported", s.name));
            return (Outcome::Approximated, notes);
        };
        let mut settings = Map::new();
        settings.insert("space".into(), Value::from(space));
        let id = self.fresh_id(&format!("{}_{}", node.id, slug(insert_ty)));
        self.add_node(OutNode::new(&id, insert_ty, settings), Some(n), -160.0);
        self.edge(format!("{id}.Out"), format!("{}.{}", node.id, port.name));
        (Outcome::Imported, notes)
    }

    /// A texture set in a sample node's slot (no property): a property of its own.
    fn slot_texture(
        &mut self,
        n: &Node,
        s: &Slot,
        node: &mut OutNode,
        port: &PortSpec,
    ) -> (Outcome, Vec<String>) {
        let tex = s.fields.get("m_Texture").cloned().unwrap_or(Value::Null);
        let result = self.texture_default(
            &tex,
            s.int("m_DefaultType").unwrap_or(0),
            &format!("node `{}` ({}), slot `{}`", n.name, n.id, s.name),
            None,
        );
        let (default, srgb, mut notes, outcome) = match result {
            Ok(r) => r,
            Err(e) => {
                self.report.warnings.push(e.to_string());
                (Value::from("white"), None, vec![], Outcome::Approximated)
            }
        };
        if self.kind == GraphKind::SubGraph {
            notes.push(format!("`{}` holds a texture in the slot; a sub graph cannot declare properties, so connect a texture input", s.name));
            return (Outcome::Unsupported, notes);
        }
        let reference = format!("_{}_{}", ident(&node.id), port.name);
        let mut pairs: Vec<(&str, Value)> = vec![
            ("name", Value::from(format!("{} {}", n.name, s.display))),
            ("reference", Value::from(reference.clone())),
            ("type", Value::from("texture2d")),
            ("default", default),
        ];
        if let Some(sv) = srgb {
            pairs.push(("srgb", Value::Bool(sv)));
        }
        self.properties_out.push(ordered(&pairs));
        let pid = self.fresh_id(&format!("{}_texture", node.id));
        let mut settings = Map::new();
        settings.insert("property".into(), Value::from(reference.clone()));
        self.add_node(OutNode::new(&pid, "Property", settings), Some(n), -160.0);
        self.edge(format!("{pid}.Out"), format!("{}.{}", node.id, port.name));
        notes.push(format!(
            "the texture set in slot `{}` became property `{reference}`",
            s.name
        ));
        (outcome.max(Outcome::Converted), notes)
    }

    /// A Unity node with no Penumbra equivalent: `Unity.<Class>` with Unity's ports, which
    /// `graph check` names; the report says why.
    fn placeholder(&mut self, n: &Node, why: String) {
        let short = n.class.strip_suffix("Node").unwrap_or(&n.class);
        let ty = format!("Unity.{short}");
        let id = self.fresh_id(&slug(&n.name));
        let mut node = OutNode::new(&id, &ty, Map::new());
        for s in &n.slots {
            let port = ident(&s.name);
            if s.input {
                self.sinks.insert(
                    (n.id.clone(), s.id),
                    Sink::Port {
                        node: id.clone(),
                        port: port.clone(),
                        uv: false,
                    },
                );
                if !self.connected(n, s) && slot_binding(s).is_none() {
                    if let Some(c) = channels(s.value()) {
                        let w = fixed_width(&s.class).unwrap_or(4).min(c.len());
                        let mut v: Vec<f64> = c.into_iter().take(w.max(1)).collect();
                        if is_dynamic(&s.class) && v.iter().all(|x| *x == v[0]) {
                            v.truncate(1);
                        }
                        node.inputs.insert(port, numbers(&v));
                    }
                }
            } else {
                self.sources
                    .insert((n.id.clone(), s.id), Src::Plain(format!("{id}.{port}")));
            }
        }
        self.add_node(node, Some(n), 0.0);
        self.push_entry(
            n,
            vec![id],
            Outcome::Unsupported,
            vec![format!(
                "{why}; written as a `{ty}` placeholder that `penumbra graph check` reports"
            )],
        );
    }

    fn property_node(&mut self, n: &Node) {
        let pid = n.reference("m_Property", "m_PropertyGuidSerialized");
        let prop = pid.as_ref().and_then(|p| self.props.get(p)).cloned();
        match prop {
            Some(PropRef::Value { reference }) => {
                let name = self
                    .g
                    .properties
                    .iter()
                    .find(|p| Some(&p.id) == pid.as_ref())
                    .map(|p| p.name.clone())
                    .unwrap_or_else(|| n.name.clone());
                let id = self.fresh_id(&slug(&name));
                let mut settings = Map::new();
                settings.insert("property".into(), Value::from(reference.clone()));
                let node = OutNode::new(&id, "Property", settings);
                for s in n.slots.iter().filter(|s| !s.input) {
                    self.sources
                        .insert((n.id.clone(), s.id), Src::Plain(format!("{id}.Out")));
                }
                self.add_node(node, Some(n), 0.0);
                self.push_entry(n, vec![id], Outcome::Imported, vec![]);
            }
            Some(PropRef::Boolean(b)) => {
                let id = self.fresh_id(&slug(&n.name));
                let mut settings = Map::new();
                settings.insert("value".into(), Value::Bool(b));
                for s in n.slots.iter().filter(|s| !s.input) {
                    self.sources
                        .insert((n.id.clone(), s.id), Src::Plain(format!("{id}.Out")));
                }
                self.add_node(OutNode::new(&id, "Boolean", settings), Some(n), 0.0);
                self.push_entry(
                    n,
                    vec![id],
                    Outcome::Approximated,
                    vec![format!(
                        "reads a Boolean property; a Boolean node fixed at its default {b}"
                    )],
                );
            }
            Some(PropRef::Unsupported(why)) => self.placeholder(n, why),
            None => self.placeholder(
                n,
                format!(
                    "it refers to property `{}`, which the file does not declare",
                    pid.unwrap_or_default()
                ),
            ),
        }
    }

    fn keyword_node(&mut self, n: &Node) {
        let kid = n.reference("m_Keyword", "m_KeywordGuidSerialized");
        let Some(Some(reference)) = kid.as_ref().and_then(|k| self.keywords.get(k)).cloned() else {
            let why = if kid.as_ref().is_some_and(|k| self.keywords.contains_key(k)) {
                "its keyword is not supported (see the keywords)".to_string()
            } else {
                format!(
                    "it refers to keyword `{}`, which the file does not declare",
                    kid.unwrap_or_default()
                )
            };
            return self.placeholder(n, why);
        };
        let id = self.fresh_id(&slug(&reference));
        let entries = kid.as_ref().and_then(|k| self.enum_entries.get(k)).cloned();
        let material_quality = entries.as_ref().is_some_and(Vec::is_empty);
        let mut settings = Map::new();
        if !material_quality {
            settings.insert("keyword".into(), Value::from(reference));
        }
        let ty = if material_quality {
            "MaterialQuality"
        } else {
            "Keyword"
        };
        let mut node = OutNode::new(&id, ty, settings);
        let port = |name: &str, v: f32| {
            PortSpec::new(
                name,
                PortType::Dynamic,
                PortDefault::Value(PValue::Float(v)),
            )
        };
        // Enum slots are the entries (slot id = entry id); Material Quality's are named by its
        // entries.
        let inputs = match &entries {
            Some(list) if material_quality || !list.is_empty() => {
                if material_quality {
                    vec![port("High", 0.0), port("Medium", 0.0), port("Low", 0.0)]
                } else {
                    list.iter().map(|(_, name)| port(name, 0.0)).collect()
                }
            }
            _ => vec![port("On", 1.0), port("Off", 0.0)],
        };
        let outputs = vec![PortSpec::new(
            "Out",
            PortType::Dynamic,
            PortDefault::Required,
        )];
        let by_id = entries.unwrap_or_default();
        let (outcome, notes) = self.wire(n, &mut node, ty, &inputs, &outputs, &|s| {
            by_id
                .iter()
                .find(|(id, _)| s.input && *id == s.id)
                .map(|(_, name)| name.clone())
                .unwrap_or_else(|| {
                    if material_quality && s.input && !s.display.is_empty() {
                        s.display.clone()
                    } else {
                        s.name.clone()
                    }
                })
        });
        self.add_node(node, Some(n), 0.0);
        self.push_entry(n, vec![id], outcome, notes);
    }

    fn subgraph_node(&mut self, n: &Node) -> Result<(), ImportError> {
        let reference = n.str("m_SerializedSubGraph").unwrap_or("");
        let Some(guid) = meta::guid_in(reference) else {
            self.placeholder(n, "it names no sub graph asset".into());
            return Ok(());
        };
        let Some(asset) = self.imp.project.asset(&guid).cloned() else {
            return Err(ImportError::new(
                &self.g.path,
                self.place(n),
                format!(
                    "sub graph GUID {guid} has no .meta file in the Unity project `{}`; the sub graph was moved or deleted: restore it, or pass --unity-project with the right project",
                    self.imp.project.root.display()
                ),
            ));
        };
        let info = self.imp.subgraph(&asset.path, &self.g.path, n)?;
        // Slot id -> property GUID, from the node's parallel arrays.
        let guids: Vec<String> = n
            .fields
            .get("m_PropertyGuids")
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|g| g.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        let ids: Vec<i64> = n
            .fields
            .get("m_PropertyIds")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_i64).collect())
            .unwrap_or_default();
        let by_slot: HashMap<i64, String> = ids.into_iter().zip(guids).collect();
        let inputs: Vec<PortSpec> = info
            .inputs
            .iter()
            .filter(|(_, _, name, _, _)| !name.is_empty())
            .map(|(_, _, name, ty, default)| {
                PortSpec::new(
                    name,
                    PortType::Fixed(*ty),
                    match default {
                        Some(v) => PortDefault::Value(*v),
                        None if ty.is_handle() => PortDefault::Required,
                        None => PortDefault::Value(PValue::splat(*ty, 0.0)),
                    },
                )
            })
            .collect();
        let outputs: Vec<PortSpec> = info
            .outputs
            .iter()
            .map(|(_, name, ty)| PortSpec::new(name, PortType::Fixed(*ty), PortDefault::Required))
            .collect();
        let id = self.fresh_id(&slug(&n.name));
        let mut settings = Map::new();
        settings.insert("graph".into(), Value::from(info.file.clone()));
        let mut node = OutNode::new(&id, "SubGraph", settings);
        let info2 = info.clone();
        let name_of = move |s: &Slot| -> String {
            if s.input {
                let by_guid = by_slot.get(&s.id).and_then(|g| {
                    info2
                        .inputs
                        .iter()
                        .find(|(pg, _, _, _, _)| pg == g)
                        .map(|x| x.2.clone())
                });
                by_guid
                    .or_else(|| {
                        info2
                            .inputs
                            .iter()
                            .find(|(_, r, _, _, _)| *r == s.name)
                            .map(|x| x.2.clone())
                    })
                    .unwrap_or_else(|| ident(&s.name))
            } else {
                info2
                    .outputs
                    .iter()
                    .find(|(u, _, _)| *u == s.name)
                    .map(|x| x.1.clone())
                    .unwrap_or_else(|| ident(&s.name))
            }
        };
        let (outcome, notes) = self.wire(n, &mut node, "SubGraph", &inputs, &outputs, &name_of);
        self.add_node(node, Some(n), 0.0);
        self.push_entry(n, vec![id], outcome, notes);
        Ok(())
    }

    fn custom_function(&mut self, n: &Node) -> Result<(), ImportError> {
        let function = n.str("m_FunctionName").unwrap_or("").to_string();
        let source_type = n.int("m_SourceType").unwrap_or(0);
        let mut ins: Vec<&Slot> = n.slots.iter().filter(|s| s.input).collect();
        let mut outs: Vec<&Slot> = n.slots.iter().filter(|s| !s.input).collect();
        ins.sort_by_key(|s| s.id);
        outs.sort_by_key(|s| s.id);
        let port_list = |slots: &[&Slot]| -> Result<Vec<(String, ValueType)>, String> {
            slots
                .iter()
                .map(|s| {
                    slot_type(&s.class)
                        .map(|t| (ident(&s.name), t))
                        .ok_or_else(|| format!("port `{}` has type {}", s.name, s.class))
                })
                .collect()
        };
        let (inputs, outputs) = match (port_list(&ins), port_list(&outs)) {
            (Ok(i), Ok(o)) => (i, o),
            (Err(e), _) | (_, Err(e)) => {
                self.placeholder(
                    n,
                    format!("custom function `{function}`: {e}, which Penumbra's custom functions do not take"),
                );
                return Ok(());
            }
        };
        let mut notes = Vec::new();
        let mut outcome;
        let mut settings = Map::new();
        let precision = if n.int("m_Precision") == Some(2) {
            "half"
        } else {
            "float"
        };
        let wgsl_signature = format!(
            "fn {function}({})",
            inputs
                .iter()
                .map(|(n, t)| format!("{n}: {}", t.wgsl()))
                .chain(
                    outputs
                        .iter()
                        .map(|(n, t)| format!("{n}: ptr<function, {}>", t.wgsl()))
                )
                .collect::<Vec<_>>()
                .join(", ")
        );
        let given = self
            .imp
            .options
            .custom_functions
            .iter()
            .find(|(name, _)| *name == function)
            .map(|(_, p)| p.clone());
        if given.is_none()
            && self.imp.options.map_known_functions
            && self.known_main_light(n, &function, &inputs, &outputs)
        {
            return Ok(());
        }
        if source_type == 1 {
            let body = n.str("m_FunctionBody").unwrap_or("");
            if let Some(wgsl) = given {
                settings.insert("mode".into(), Value::from("file"));
                settings.insert(
                    "file".into(),
                    Value::from(
                        meta::relative(&wgsl, &self.imp.out_dir)
                            .display()
                            .to_string()
                            .replace('\\', "/"),
                    ),
                );
                notes.push(format!(
                    "the inline HLSL body is replaced by `{}` from --custom-function",
                    wgsl.display()
                ));
                outcome = Outcome::Converted;
            } else {
                settings.insert("mode".into(), Value::from("inline"));
                notes.push(format!(
                    "the inline body is HLSL, which Penumbra cannot compile: write it in WGSL as the node's `body` (parameters as in `{wgsl_signature}`), or pass --custom-function {function}=FILE.wgsl. The HLSL: {}",
                    body.trim()
                ));
                outcome = Outcome::Unsupported;
            }
        } else {
            let src = n.str("m_FunctionSource").unwrap_or("");
            let hlsl = if src.len() == 32 && src.chars().all(|c| c.is_ascii_hexdigit()) {
                match self.imp.project.asset(src) {
                    Some(a) => a.path.clone(),
                    None => {
                        return Err(ImportError::new(
                            &self.g.path,
                            self.place(n),
                            format!(
                                "custom function `{function}` names source GUID {src}, which has no .meta file in the Unity project `{}`; restore the HLSL file or pass --unity-project",
                                self.imp.project.root.display()
                            ),
                        ))
                    }
                }
            } else {
                // Legacy files may hold an asset path.
                self.imp.project.root.join(src)
            };
            let beside = hlsl.with_extension("wgsl");
            let wgsl = given
                .clone()
                .or_else(|| beside.is_file().then(|| beside.clone()));
            settings.insert("mode".into(), Value::from("file"));
            match wgsl {
                Some(w) => {
                    settings.insert(
                        "file".into(),
                        Value::from(
                            meta::relative(&w, &self.imp.out_dir)
                                .display()
                                .to_string()
                                .replace('\\', "/"),
                        ),
                    );
                    notes.push(format!(
                        "Unity's HLSL `{}` ({function}_{precision}) is replaced by the WGSL `{}`{}",
                        self.imp.project.display(&hlsl),
                        w.display(),
                        if given.is_some() {
                            " from --custom-function"
                        } else {
                            " beside it"
                        }
                    ));
                    outcome = Outcome::Converted;
                }
                None => {
                    let name = beside
                        .file_name()
                        .map(|f| f.to_string_lossy().to_string())
                        .unwrap_or_else(|| format!("{function}.wgsl"));
                    settings.insert("file".into(), Value::from(name.clone()));
                    notes.push(format!(
                        "Unity's HLSL `{}` ({function}_{precision}) cannot compile here: write `{name}` beside the imported graph with `{wgsl_signature}` (outputs written through the pointers), put a WGSL file beside the HLSL, or pass --custom-function {function}=FILE.wgsl; until then `penumbra graph check` reports the missing file",
                        self.imp.project.display(&hlsl)
                    ));
                    outcome = Outcome::Unsupported;
                }
            }
        }
        if precision == "half" {
            notes.push("half precision: Penumbra computes in f32".into());
        }
        settings.insert("function".into(), Value::from(function.clone()));
        let ports = |list: &[(String, ValueType)]| {
            Value::Array(
                list.iter()
                    .map(|(n, t)| json!({"name": n, "type": t.name()}))
                    .collect(),
            )
        };
        settings.insert("input_ports".into(), ports(&inputs));
        settings.insert("output_ports".into(), ports(&outputs));
        let id = self.fresh_id(&slug(&function));
        let mut node = OutNode::new(&id, "CustomFunction", settings);
        let in_specs: Vec<PortSpec> = inputs
            .iter()
            .map(|(n, t)| {
                PortSpec::new(
                    n,
                    PortType::Fixed(*t),
                    if t.is_handle() {
                        PortDefault::Required
                    } else {
                        PortDefault::Value(PValue::splat(*t, 0.0))
                    },
                )
            })
            .collect();
        let out_specs: Vec<PortSpec> = outputs
            .iter()
            .map(|(n, t)| PortSpec::new(n, PortType::Fixed(*t), PortDefault::Required))
            .collect();
        let (o, extra) = self.wire(
            n,
            &mut node,
            "CustomFunction",
            &in_specs,
            &out_specs,
            &|s| ident(&s.name),
        );
        outcome = outcome.max(o);
        notes.extend(extra);
        self.add_node(node, Some(n), 0.0);
        self.push_entry(n, vec![id], outcome, notes);
        Ok(())
    }

    /// With `--map-known-functions`: the URP custom-lighting helper `MainLight(WorldPos, out
    /// Direction, out Color, out Attenuation | DistanceAtten | ShadowAtten)` becomes Penumbra's
    /// MainLight node. `Attenuation` is distance x shadow attenuation, as the seed tutorial's
    /// GetLighting.hlsl computes it.
    fn known_main_light(
        &mut self,
        n: &Node,
        function: &str,
        inputs: &[(String, ValueType)],
        outputs: &[(String, ValueType)],
    ) -> bool {
        let known = function == "MainLight"
            && inputs.len() == 1
            && inputs[0].1 == ValueType::Vector3
            && !outputs.is_empty()
            && outputs.iter().all(|(name, ty)| {
                matches!(
                    (name.as_str(), ty),
                    ("Direction" | "Color", ValueType::Vector3)
                        | (
                            "Attenuation" | "DistanceAtten" | "ShadowAtten",
                            ValueType::Float
                        )
                )
            });
        if !known {
            return false;
        }
        let id = self.fresh_id("main_light");
        self.add_node(OutNode::new(&id, "MainLight", Map::new()), Some(n), 0.0);
        let mut ids = vec![id.clone()];
        let mut atten = None;
        for s in &n.slots {
            if s.input {
                self.sinks.insert((n.id.clone(), s.id), Sink::Dropped);
                continue;
            }
            let src = match ident(&s.name).as_str() {
                "Direction" => format!("{id}.Direction"),
                "Color" => format!("{id}.Color"),
                "DistanceAtten" => format!("{id}.Attenuation"),
                "ShadowAtten" => format!("{id}.ShadowAttenuation"),
                _ => atten
                    .get_or_insert_with(|| {
                        let m = self.fresh_id(&format!("{id}_attenuation"));
                        self.add_node(OutNode::new(&m, "Multiply", Map::new()), Some(n), 160.0);
                        self.edge(format!("{id}.Attenuation"), format!("{m}.A"));
                        self.edge(format!("{id}.ShadowAttenuation"), format!("{m}.B"));
                        ids.push(m.clone());
                        format!("{m}.Out")
                    })
                    .clone(),
            };
            self.sources.insert((n.id.clone(), s.id), Src::Plain(src));
        }
        self.push_entry(
            n,
            ids,
            Outcome::Approximated,
            vec![format!(
                "--map-known-functions: custom function `{function}` is the URP main-light helper, mapped to Penumbra's MainLight node (it reads the shaded point, so the `{}` input is not used; Attenuation = distance x shadow attenuation, as the seed's GetLighting.hlsl; previews show the preview light rather than the HLSL's SHADERGRAPH_PREVIEW constants)",
                inputs[0].0
            )],
        );
        true
    }

    fn main_light_direction(&mut self, n: &Node) {
        let id = self.fresh_id("main_light");
        let neg = self.fresh_id(&format!("{}_direction", slug(&n.name)));
        self.add_node(OutNode::new(&id, "MainLight", Map::new()), Some(n), 0.0);
        self.add_node(OutNode::new(&neg, "Negate", Map::new()), Some(n), 160.0);
        self.edge(format!("{id}.Direction"), format!("{neg}.In"));
        for s in n.slots.iter().filter(|s| !s.input) {
            self.sources
                .insert((n.id.clone(), s.id), Src::Plain(format!("{neg}.Out")));
        }
        self.push_entry(n, vec![id, neg], Outcome::Converted, vec!["Unity's Main Light Direction points from the light; Penumbra's MainLight.Direction points towards it, so it is negated".into()]);
    }

    /// UV and Screen Position: the Penumbra node, and Unity's convention made from it when
    /// something reads it (see [`Src::Lazy`]).
    fn flipped_input(&mut self, n: &Node, ty: &str, flip: Flip) {
        let settings = mapping::node_settings(n, ty);
        let id = self.fresh_id(&slug(&n.name));
        let mut notes = settings.notes.clone();
        let outcome = if settings.approximated {
            Outcome::Approximated
        } else {
            Outcome::Converted
        };
        notes.push(match ty {
            "UV" => "Unity's v runs up and Penumbra's down: readers get 1 - v, except texture-sample UV inputs, where the two flips cancel".to_string(),
            _ => format!("Unity's screen y runs up and Penumbra's down: readers get the flipped y ({})", match flip {
                Flip::OneMinusY => "1 - y",
                Flip::NegateY => "-y",
                Flip::WMinusY => "w - y",
            }),
        });
        self.add_node(OutNode::new(&id, ty, settings.fields), Some(n), 0.0);
        for s in n.slots.iter().filter(|s| !s.input) {
            self.sources.insert(
                (n.id.clone(), s.id),
                Src::Lazy {
                    raw: format!("{id}.Out"),
                    base: id.clone(),
                    flip,
                },
            );
        }
        self.push_entry(n, vec![id], outcome, notes);
    }

    /// Builds the nodes of a flip reading `input`; returns the flipped source.
    fn make_flip(&mut self, input: &str, base: &str, flip: Flip, from: Option<&Node>) -> String {
        match flip {
            Flip::OneMinusY => {
                let scale = self.fresh_id(&format!("{base}_flip_scale"));
                let add = self.fresh_id(&format!("{base}_flip"));
                let mut a = OutNode::new(&scale, "Multiply", Map::new());
                a.inputs.insert("B".into(), json!([1, -1, 1, 1]));
                let mut b = OutNode::new(&add, "Add", Map::new());
                b.inputs.insert("B".into(), json!([0, 1, 0, 0]));
                self.add_node(a, from, 80.0);
                self.add_node(b, from, 160.0);
                self.edge(input.into(), format!("{scale}.A"));
                self.edge(format!("{scale}.Out"), format!("{add}.A"));
                format!("{add}.Out")
            }
            Flip::NegateY => {
                let scale = self.fresh_id(&format!("{base}_flip"));
                let mut a = OutNode::new(&scale, "Multiply", Map::new());
                a.inputs.insert("B".into(), json!([1, -1, 1, 1]));
                self.add_node(a, from, 80.0);
                self.edge(input.into(), format!("{scale}.A"));
                format!("{scale}.Out")
            }
            Flip::WMinusY => {
                let split = self.fresh_id(&format!("{base}_flip_split"));
                let sub = self.fresh_id(&format!("{base}_flip_y"));
                let combine = self.fresh_id(&format!("{base}_flip"));
                self.add_node(OutNode::new(&split, "Split", Map::new()), from, 80.0);
                self.add_node(OutNode::new(&sub, "Subtract", Map::new()), from, 160.0);
                self.add_node(OutNode::new(&combine, "Combine", Map::new()), from, 240.0);
                self.edge(input.into(), format!("{split}.In"));
                self.edge(format!("{split}.A"), format!("{sub}.A"));
                self.edge(format!("{split}.G"), format!("{sub}.B"));
                self.edge(format!("{split}.R"), format!("{combine}.R"));
                self.edge(format!("{sub}.Out"), format!("{combine}.G"));
                self.edge(format!("{split}.B"), format!("{combine}.B"));
                self.edge(format!("{split}.A"), format!("{combine}.A"));
                format!("{combine}.RGBA")
            }
        }
    }

    /// The source string for `src` as read by a UV sink or anything else; `true` when the
    /// flip before a sink was cancelled against the source's flip.
    fn resolve(&mut self, src: &Src, uv_sink: bool) -> (String, bool) {
        match src {
            Src::Plain(s) => (s.clone(), false),
            Src::Lazy { raw, base, flip } => {
                if uv_sink && *flip == Flip::OneMinusY {
                    return (raw.clone(), true);
                }
                if let Some(f) = self.flips.get(base) {
                    return (f.clone(), false);
                }
                let node = self
                    .g
                    .nodes
                    .iter()
                    .find(|n| self.unity_ids.get(base).and_then(Value::as_str) == Some(&n.id));
                let f = self.make_flip(raw, base, *flip, node);
                if self.out_nodes.iter().any(|n| n.id == *base && n.ty == "UV") {
                    self.uv_flips += 1;
                }
                self.flips.insert(base.clone(), f.clone());
                (f, false)
            }
        }
    }

    fn edges(&mut self) {
        let edges = self.g.edges.clone();
        for (i, e) in edges.iter().enumerate() {
            if let Some(why) = self.refused_edges.get(&i) {
                self.report.warnings.push(why.clone());
                continue;
            }
            let Some(src) = self
                .sources
                .get(&(e.from_node.clone(), e.from_slot))
                .cloned()
            else {
                if !self.nodes_by_id.contains_key(&e.from_node) {
                    self.report.warnings.push(format!(
                        "an edge comes from node {}, which the file does not have; dropped",
                        e.from_node
                    ));
                } else if !self
                    .nodes_by_id
                    .get(&e.from_node)
                    .and_then(|&i| self.g.nodes.get(i))
                    .is_some_and(|n| n.slots.iter().any(|s| s.id == e.from_slot && !s.input))
                {
                    self.report.warnings.push(format!(
                        "an edge comes from slot {} of node {}, which is not an output of it; dropped",
                        e.from_slot, e.from_node
                    ));
                }
                continue;
            };
            let Some(sink) = self.sinks.get(&(e.to_node.clone(), e.to_slot)).cloned() else {
                self.report.warnings.push(format!(
                    "an edge goes to slot {} of node {}, which does not exist; dropped",
                    e.to_slot, e.to_node
                ));
                continue;
            };
            match sink {
                Sink::Port { node, port, uv } => {
                    let (s, cancelled) = self.resolve(&src, uv);
                    let s = if uv && !cancelled {
                        // Unity-convention UVs into a texture sample: flip back.
                        self.uv_sink_flips += 1;
                        let from = self.nodes_by_id.get(&e.to_node).map(|i| &self.g.nodes[*i]);
                        self.make_flip(&s, &format!("{node}_uv"), Flip::OneMinusY, from)
                    } else {
                        if cancelled {
                            self.uv_cancelled += 1;
                        }
                        s
                    };
                    self.edge(s, format!("{node}.{port}"));
                }
                Sink::Master(slot) => {
                    let (s, _) = self.resolve(&src, false);
                    self.master.push((slot, Value::from(s)));
                }
                Sink::SubOutput(i) => {
                    let (s, _) = self.resolve(&src, false);
                    self.sub_outputs[i].from = Some(s);
                    self.sub_outputs[i].value = None;
                }
                Sink::Dropped => {}
            }
        }
    }

    fn finish_conventions(&mut self) {
        if self.uv_flips + self.uv_sink_flips + self.uv_cancelled > 0 {
            self.report.conventions.push(format!(
                "UV v flip (Unity's v runs up, Penumbra's down): 1 - v after {} UV read(s), 1 - v before {} texture-sample UV input(s), {} pair(s) cancelled (UV straight into a sample)",
                self.uv_flips, self.uv_sink_flips, self.uv_cancelled
            ));
        }
        let mut seen = HashSet::new();
        let conventions: Vec<String> = self
            .report
            .nodes
            .iter()
            .filter(|n| n.outcome == Outcome::Converted)
            .flat_map(|n| n.notes.clone())
            .filter(|note| note.contains("Main Light Direction") || note.contains("screen y"))
            .filter(|note| seen.insert(note.clone()))
            .collect();
        self.report.conventions.extend(conventions);
        let colours = self
            .report
            .properties
            .iter()
            .chain(&self.report.master)
            .any(|p| p.notes.iter().any(|n| n.contains("sRGB")))
            || self
                .report
                .nodes
                .iter()
                .any(|n| n.notes.iter().any(|x| x.contains("sRGB")));
        if colours {
            self.report.conventions.push("colours: Unity stores Default-mode colours as sRGB swatches; they are converted to linear (HDR colours are linear already)".into());
        }
    }

    // ---- the document

    fn render(&self) -> String {
        let mut out = String::from("{\n  \"format\": 1,\n");
        out.push_str(&format!("  \"kind\": {},\n", json!(self.kind.name())));
        let name = self
            .g
            .path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("graph");
        out.push_str(&format!("  \"name\": {},\n", json!(name)));
        let list = |key: &str, items: &[String]| -> String {
            if items.is_empty() {
                return String::new();
            }
            format!("  {}: [\n    {}\n  ],\n", json!(key), items.join(",\n    "))
        };
        if self.kind != GraphKind::SubGraph {
            out.push_str(&format!(
                "  \"settings\": {},\n",
                ordered(
                    &self
                        .settings
                        .iter()
                        .map(|(k, v)| (k.as_str(), v.clone()))
                        .collect::<Vec<_>>()
                )
            ));
            out.push_str(&list("properties", &self.properties_out));
        } else {
            let inputs: Vec<String> = self
                .inputs_out
                .iter()
                .filter(|(_, name, _, _)| !name.is_empty())
                .map(|(_, name, ty, default)| {
                    ordered(&[
                        ("name", Value::from(name.clone())),
                        ("type", Value::from(ty.name())),
                        (
                            "default",
                            default.map(|d| d.to_json()).unwrap_or(Value::Null),
                        ),
                    ])
                })
                .collect();
            out.push_str(&list("inputs", &inputs));
        }
        out.push_str(&list("keywords", &self.keywords_out));
        let nodes: Vec<String> = self.out_nodes.iter().map(OutNode::json).collect();
        out.push_str(&list("nodes", &nodes));
        let order: HashMap<&str, usize> = self
            .out_nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id.as_str(), i))
            .collect();
        let mut sorted: Vec<&(String, String)> = self.out_edges.iter().collect();
        sorted.sort_by_key(|(_, to)| {
            let node = to.rsplit_once('.').map(|(n, _)| n).unwrap_or(to);
            order.get(node).copied().unwrap_or(usize::MAX)
        });
        let edges: Vec<String> = sorted
            .into_iter()
            .map(|(f, t)| {
                ordered(&[
                    ("from", Value::from(f.clone())),
                    ("to", Value::from(t.clone())),
                ])
            })
            .collect();
        out.push_str(&list("edges", &edges));
        if self.kind == GraphKind::SubGraph {
            let outs: Vec<String> = self
                .sub_outputs
                .iter()
                .map(|o| {
                    ordered(&[
                        ("name", Value::from(o.name.clone())),
                        ("type", Value::from(o.ty.name())),
                        (
                            "from",
                            o.from.clone().map(Value::from).unwrap_or(Value::Null),
                        ),
                        ("value", o.value.clone().unwrap_or(Value::Null)),
                    ])
                })
                .collect();
            out.push_str(&list("outputs", &outs));
        } else {
            let pairs: Vec<(&str, Value)> = self
                .master
                .iter()
                .map(|(k, v)| (k.as_str(), v.clone()))
                .collect();
            out.push_str(&format!("  \"outputs\": {},\n", ordered(&pairs)));
        }
        // Editor data: positions, groups, notes, and Unity's ids for re-import.
        let groups: Vec<Value> = self
            .g
            .groups
            .iter()
            .filter_map(|gr| {
                let members = self.groups.get(&gr.id)?;
                Some(json!({"title": gr.title, "nodes": members}))
            })
            .collect();
        let notes: Vec<Value> = self
            .g
            .notes
            .iter()
            .map(|n| {
                let mut o = json!({"title": n.title, "text": n.content});
                if let Some([x, y]) = n.position {
                    o["position"] = json!([x.round() as i64, y.round() as i64]);
                }
                o
            })
            .collect();
        let block = |items: Vec<String>, open: &str, close: &str| -> String {
            if items.is_empty() {
                format!("{open}{close}")
            } else {
                format!("{open}\n      {}\n    {close}", items.join(",\n      "))
            }
        };
        let map_lines = |m: &Map<String, Value>| -> Vec<String> {
            m.iter()
                .map(|(k, v)| format!("{}: {}", json!(k), v))
                .collect()
        };
        let editor = format!(
            "{{\n    \"positions\": {},\n    \"groups\": {},\n    \"notes\": {},\n    \"unity_ids\": {}\n  }}",
            block(map_lines(&self.positions), "{", "}"),
            block(groups.iter().map(|g| g.to_string()).collect(), "[", "]"),
            block(notes.iter().map(|n| n.to_string()).collect(), "[", "]"),
            block(map_lines(&self.unity_ids), "{", "}"),
        );
        out.push_str(&format!("  \"editor\": {editor}\n}}\n"));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_and_identifiers() {
        assert_eq!(slug("Sample Texture 2D"), "sample_texture_2d");
        assert_eq!(slug("MainLighting"), "main_lighting");
        assert_eq!(
            slug("AllAdditionalLights (Custom Function)"),
            "all_additional_lights_custom_function"
        );
        assert_eq!(slug("2D"), "n_2d");
        assert_eq!(ident("Sine Time"), "Sine_Time");
        assert_eq!(ident("Color/Sky"), "Color_Sky");
    }

    #[test]
    fn numbers_keep_the_f32_unity_stored() {
        assert_eq!(number(0.009999999776482582), json!(0.01));
        assert_eq!(number(100.0), json!(100));
        assert_eq!(number(-0.05000000074505806), json!(-0.05));
    }

    #[test]
    fn srgb_curve() {
        assert!((srgb_to_linear(0.5) - 0.214041).abs() < 1e-6);
        assert_eq!(srgb_to_linear(1.0), 1.0);
        assert_eq!(srgb_to_linear(0.0), 0.0);
    }

    #[test]
    fn channels_of_unity_values() {
        assert_eq!(channels(&json!(2.0)), Some(vec![2.0]));
        assert_eq!(channels(&json!({"x": 1.0, "y": 2.0})), Some(vec![1.0, 2.0]));
        let m = json!({"e00": 100.0, "e01": 2.0, "e02": 2.0, "e03": 2.0, "e10": 2.0});
        assert_eq!(channels(&m), Some(vec![100.0, 2.0, 2.0, 2.0]));
    }
}
