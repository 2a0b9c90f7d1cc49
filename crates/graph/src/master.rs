//! Master stacks: the slots a lit or unlit graph writes, per stage.

use crate::format::GraphKind;
use crate::nodes::Binding;
use crate::types::{Value, ValueType};

/// The main-light shadow keywords the pipeline sets (declared by lit graphs and by unlit graphs
/// with `receive_shadows`).
pub const SHADOW_KEYWORDS: &[&str] = &penumbra_shader::keywords::PIPELINE_KEYWORDS;

/// A shader stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// The vertex stage.
    Vertex,
    /// The fragment stage.
    Fragment,
}

impl Stage {
    /// "vertex" / "fragment".
    pub fn name(self) -> &'static str {
        match self {
            Stage::Vertex => "vertex",
            Stage::Fragment => "fragment",
        }
    }
}

/// One master-stack slot (or sub-graph output).
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    /// Name in files (`BaseColor`).
    pub name: String,
    /// Member name in the generated description struct (`base_color`).
    pub member: String,
    /// Type.
    pub ty: ValueType,
    /// Stage that computes it.
    pub stage: Stage,
    /// Value when the file does not set it.
    pub default: Value,
    /// The vertex slots default to the mesh's own position, normal and tangent.
    pub binding: Option<Binding>,
}

fn slot(name: &str, member: &str, stage: Stage, default: Value, binding: Option<Binding>) -> Slot {
    Slot {
        name: name.into(),
        member: member.into(),
        ty: default.ty(),
        stage,
        default,
        binding,
    }
}

fn vertex_slots() -> Vec<Slot> {
    vec![
        slot(
            "Position",
            "position",
            Stage::Vertex,
            Value::Vector3([0.0; 3]),
            Some(Binding::PositionOS),
        ),
        slot(
            "Normal",
            "normal",
            Stage::Vertex,
            Value::Vector3([0.0, 0.0, 1.0]),
            Some(Binding::NormalOS),
        ),
        slot(
            "Tangent",
            "tangent",
            Stage::Vertex,
            Value::Vector3([1.0, 0.0, 0.0]),
            Some(Binding::TangentOS),
        ),
    ]
}

/// Every slot of a master stack, vertex block first.
pub fn slots_for(kind: GraphKind) -> Vec<Slot> {
    let f = Stage::Fragment;
    if kind == GraphKind::FullScreen {
        // Unity's Fullscreen stack: no vertex block (the pass draws one screen triangle).
        return vec![
            slot("BaseColor", "base_color", f, Value::Vector3([0.5; 3]), None),
            slot("Alpha", "alpha", f, Value::Float(1.0), None),
        ];
    }
    let mut slots = vertex_slots();
    match kind {
        GraphKind::Lit => slots.extend([
            slot("BaseColor", "base_color", f, Value::Vector3([0.5; 3]), None),
            slot(
                "NormalTS",
                "normal_ts",
                f,
                Value::Vector3([0.0, 0.0, 1.0]),
                None,
            ),
            // Unity's Normal (Object Space) and Normal (World Space) blocks, used in place of
            // NormalTS by the Fragment Normal Space setting; they default to the surface's own.
            slot(
                "NormalOS",
                "normal_os_block",
                f,
                Value::Vector3([0.0, 0.0, 1.0]),
                Some(Binding::NormalOS),
            ),
            slot(
                "NormalWS",
                "normal_ws_block",
                f,
                Value::Vector3([0.0, 0.0, 1.0]),
                Some(Binding::NormalWS),
            ),
            slot("Emission", "emission", f, Value::Vector3([0.0; 3]), None),
            // Simple and specular workflows: the specular colour; the metallic workflow has
            // Metallic in its place, as Unity's stacks do.
            slot("Specular", "specular", f, Value::Vector3([0.0; 3]), None),
            slot("Metallic", "metallic", f, Value::Float(0.0), None),
            slot("Smoothness", "smoothness", f, Value::Float(0.5), None),
            slot("Occlusion", "occlusion", f, Value::Float(1.0), None),
            slot("Alpha", "alpha", f, Value::Float(1.0), None),
            slot(
                "AlphaClipThreshold",
                "alpha_clip_threshold",
                f,
                Value::Float(0.5),
                None,
            ),
        ]),
        GraphKind::Unlit => slots.extend([
            slot("Color", "color", f, Value::Vector3([0.5; 3]), None),
            slot("Alpha", "alpha", f, Value::Float(1.0), None),
            slot(
                "AlphaClipThreshold",
                "alpha_clip_threshold",
                f,
                Value::Float(0.5),
                None,
            ),
        ]),
        GraphKind::SubGraph | GraphKind::FullScreen => return Vec::new(),
    }
    slots
}

/// The Lit stack's lighting model (the `workflow` setting).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Workflow {
    /// Blinn-Phong (URP's Simple Lit): `fragment_blinn_phong`, Specular is the highlight colour.
    Simple,
    /// URP's PBR Lit, metallic workflow: `fragment_pbr`, Metallic sets F0 and the diffuse share.
    Metallic,
    /// URP's PBR Lit, specular workflow (`_SPECULAR_SETUP`): `fragment_pbr`, Specular is F0.
    Specular,
}

impl Workflow {
    /// Every workflow with its name in files.
    pub const ALL: [(Workflow, &'static str); 3] = [
        (Workflow::Simple, "simple"),
        (Workflow::Metallic, "metallic"),
        (Workflow::Specular, "specular"),
    ];

    /// The workflow a `workflow` setting names (`None` when absent: simple).
    pub fn parse(setting: Option<&str>) -> Option<Workflow> {
        match setting {
            None => Some(Workflow::Simple),
            Some(name) => Self::ALL.iter().find(|(_, n)| *n == name).map(|(w, _)| *w),
        }
    }

    /// Whether the stack shows this fragment block (Unity hides Specular in the metallic
    /// workflow and Metallic in the others).
    pub fn has_block(self, block: &str) -> bool {
        match block {
            "Metallic" => self == Workflow::Metallic,
            "Specular" => self != Workflow::Metallic,
            _ => true,
        }
    }

    /// The Specular block's value when unset: black for Blinn-Phong (no highlight, as the
    /// `_SPECULAR_COLOR` rule expects), Unity's grey 0.5 for the specular workflow.
    pub fn specular_default(self) -> Value {
        match self {
            Workflow::Specular => Value::Vector3([0.5; 3]),
            _ => Value::Vector3([0.0; 3]),
        }
    }
}

/// Accepted alternative slot names (Unity's display names without spaces).
pub fn slot_alias(kind: GraphKind, name: &str) -> &str {
    match (kind, name) {
        (_, "VertexPosition") => "Position",
        (_, "VertexNormal") => "Normal",
        (_, "VertexTangent") => "Tangent",
        (GraphKind::Lit, "NormalTangentSpace") => "NormalTS",
        (GraphKind::Lit, "NormalObjectSpace") => "NormalOS",
        (GraphKind::Lit, "NormalWorldSpace") => "NormalWS",
        (GraphKind::Lit, "SpecularColor") => "Specular",
        (GraphKind::Lit, "AmbientOcclusion") => "Occlusion",
        (GraphKind::Unlit, "BaseColor") => "Color",
        (_, other) => other,
    }
}
