//! The map from Unity node classes to Penumbra nodes, and the enum numbers of their settings.
//!
//! A [`How::Node`] entry names the Penumbra node type; while Penumbra's library lacks that
//! type, nodes of the class import as placeholders the report lists, and they import for real
//! as soon as the library has it. Adding a Unity node is one line in [`NODES`] (plus its
//! settings in [`node_settings`] if it has any). docs/unity-import.md lists this table.

use serde_json::{Map, Value};

use crate::unity::Node;

/// What a Unity node class becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum How {
    /// One Penumbra node of this type (its ports by Unity's shader output names).
    Node(&'static str),
    /// Built by the importer (properties, keywords, sub graphs, master stack, conventions).
    Special(&'static str),
    /// No Penumbra equivalent planned yet: a placeholder with this reason.
    Unsupported(&'static str),
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
pub struct Mapping {
    /// Unity's class name without namespace (`MultiplyNode`).
    pub unity: &'static str,
    /// What it becomes.
    pub how: How,
    /// Whether the class name (and its slots) were seen in the fixture files rather than
    /// derived from Unity's naming rule.
    pub seen: bool,
}

const fn n(unity: &'static str, penumbra: &'static str) -> Mapping {
    Mapping {
        unity,
        how: How::Node(penumbra),
        seen: false,
    }
}
const fn seen(unity: &'static str, penumbra: &'static str) -> Mapping {
    Mapping {
        unity,
        how: How::Node(penumbra),
        seen: true,
    }
}
const fn special(unity: &'static str, what: &'static str, seen: bool) -> Mapping {
    Mapping {
        unity,
        how: How::Special(what),
        seen,
    }
}
const fn unsupported(unity: &'static str, why: &'static str) -> Mapping {
    Mapping {
        unity,
        how: How::Unsupported(why),
        seen: false,
    }
}

/// Every Unity node class the importer knows. Classes not listed import as placeholders named
/// `Unity.<Class>` with a report line, like Unity's own "node type could not be found".
pub static NODES: &[Mapping] = &[
    // ---- math
    seen("AddNode", "Add"),
    seen("SubtractNode", "Subtract"),
    seen("MultiplyNode", "Multiply"),
    n("DivideNode", "Divide"),
    seen("PowerNode", "Power"),
    n("SquareRootNode", "SquareRoot"),
    n("AbsoluteNode", "Absolute"),
    seen("NegateNode", "Negate"),
    seen("ReciprocalNode", "Reciprocal"),
    n("ReciprocalSquareRootNode", "ReciprocalSquareRoot"),
    seen("OneMinusNode", "OneMinus"),
    n("MinimumNode", "Minimum"),
    seen("MaximumNode", "Maximum"),
    n("ClampNode", "Clamp"),
    seen("SaturateNode", "Saturate"),
    seen("LerpNode", "Lerp"),
    n("InverseLerpNode", "InverseLerp"),
    seen("RemapNode", "Remap"),
    seen("StepNode", "Step"),
    seen("SmoothstepNode", "Smoothstep"),
    n("FloorNode", "Floor"),
    n("CeilingNode", "Ceiling"),
    n("RoundNode", "Round"),
    n("SignNode", "Sign"),
    n("TruncateNode", "Truncate"),
    n("FractionNode", "Fraction"),
    n("ModuloNode", "Modulo"),
    seen("SineNode", "Sine"),
    n("CosineNode", "Cosine"),
    n("TangentNode", "Tangent"),
    n("ArcsineNode", "Arcsine"),
    n("ArccosineNode", "Arccosine"),
    n("ArctangentNode", "Arctangent"),
    n("Arctangent2Node", "Arctangent2"),
    n("HyperbolicSineNode", "HyperbolicSine"),
    n("HyperbolicCosineNode", "HyperbolicCosine"),
    n("HyperbolicTangentNode", "HyperbolicTangent"),
    n("DegreesToRadiansNode", "DegreesToRadians"),
    n("RadiansToDegreesNode", "RadiansToDegrees"),
    n("ExponentialNode", "Exponential"),
    n("LogNode", "Log"),
    n("PosterizeNode", "Posterize"),
    n("RandomRangeNode", "RandomRange"),
    n("NoiseSineWaveNode", "NoiseSineWave"),
    n("SawtoothWaveNode", "SawtoothWave"),
    n("SquareWaveNode", "SquareWave"),
    n("TriangleWaveNode", "TriangleWave"),
    n("DDXNode", "DDX"),
    n("DDYNode", "DDY"),
    n("DDXYNode", "DDXY"),
    // ---- vector
    seen("DotProductNode", "DotProduct"),
    n("CrossProductNode", "CrossProduct"),
    seen("NormalizeNode", "Normalize"),
    n("LengthNode", "Length"),
    seen("DistanceNode", "Distance"),
    seen("ReflectionNode", "Reflect"),
    n("RefractNode", "Refract"),
    n("ProjectionNode", "Projection"),
    n("RejectionNode", "Rejection"),
    n("RotateAboutAxisNode", "RotateAboutAxis"),
    n("SphereMaskNode", "SphereMask"),
    seen("TransformNode", "Transform"),
    seen("FresnelNode", "FresnelEffect"),
    seen("NormalBlendNode", "NormalBlend"),
    n("NormalUnpackNode", "NormalUnpack"),
    seen("NormalStrengthNode", "NormalStrength"),
    n("NormalFromHeightNode", "NormalFromHeight"),
    n("NormalFromTextureNode", "NormalFromTexture"),
    n("NormalReconstructZNode", "NormalReconstructZ"),
    seen("SplitNode", "Split"),
    n("CombineNode", "Combine"),
    n("SwizzleNode", "Swizzle"),
    n("FlipNode", "Flip"),
    // ---- colour
    seen("ColorspaceConversionNode", "ColorspaceConversion"),
    n("BlendNode", "Blend"),
    seen("HueNode", "Hue"),
    n("SaturationNode", "Saturation"),
    n("ContrastNode", "Contrast"),
    n("InvertColorsNode", "InvertColors"),
    n("ReplaceColorNode", "ReplaceColor"),
    n("WhiteBalanceNode", "WhiteBalance"),
    n("ChannelMixerNode", "ChannelMixer"),
    n("ChannelMaskNode", "ChannelMask"),
    n("ColorMaskNode", "ColorMask"),
    n("DitherNode", "Dither"),
    // ---- input
    seen("Vector1Node", "Float"),
    seen("Vector2Node", "Vector2"),
    seen("Vector3Node", "Vector3"),
    n("Vector4Node", "Vector4"),
    n("ColorNode", "Color"),
    n("BooleanNode", "Boolean"),
    n("IntegerNode", "Integer"),
    n("SliderNode", "Slider"),
    n("ConstantNode", "Constant"),
    n("Matrix2Node", "Matrix2x2"),
    n("Matrix3Node", "Matrix3x3"),
    n("Matrix4Node", "Matrix4x4"),
    n("TransformationMatrixNode", "TransformationMatrix"),
    seen("TimeNode", "Time"),
    special(
        "UVNode",
        "UV, then 1 - v (Unity's v runs up; see the UV convention)",
        true,
    ),
    seen("PositionNode", "Position"),
    seen("NormalVectorNode", "NormalVector"),
    n("TangentVectorNode", "TangentVector"),
    n("BitangentVectorNode", "BitangentVector"),
    seen("ViewDirectionNode", "ViewDirection"),
    n("ViewVectorNode", "ViewVector"),
    n("VertexColorNode", "VertexColor"),
    special(
        "ScreenPositionNode",
        "ScreenPosition, then y flipped (Unity's y runs up)",
        false,
    ),
    n("CameraNode", "Camera"),
    n("ObjectNode", "Object"),
    n("ScreenNode", "Screen"),
    n("FogNode", "Fog"),
    seen("AmbientNode", "Ambient"),
    special(
        "MainLightDirectionNode",
        "MainLight.Direction through a Negate (Unity's points from the light)",
        true,
    ),
    seen("SampleTexture2DNode", "SampleTexture2D"),
    seen("SampleTexture2DLODNode", "SampleTexture2DLOD"),
    seen("SamplerStateNode", "SamplerState"),
    n("Texture2DAssetNode", "Texture2DAsset"),
    n("SplitTextureTransformNode", "SplitTextureTransform"),
    n("TexelSizeNode", "TextureSize"),
    n("GatherTexture2DNode", "GatherTexture2D"),
    n(
        "CalculateLevelOfDetailTexture2DNode",
        "CalculateLevelOfDetailTexture2D",
    ),
    n("SceneColorNode", "SceneColor"),
    n("SceneDepthNode", "SceneDepth"),
    n("SceneDepthDifferenceNode", "SceneDepthDifference"),
    n("GradientNode", "Gradient"),
    n("SampleGradient", "SampleGradient"),
    n("BlackbodyNode", "Blackbody"),
    n("BakedGINode", "BakedGI"),
    n("ReflectionProbeNode", "ReflectionProbe"),
    unsupported("SampleTexture2DArrayNode", "Penumbra has 2D textures only"),
    unsupported("SampleTexture3DNode", "Penumbra has 2D textures only"),
    unsupported("SampleCubemapNode", "Penumbra has 2D textures only"),
    unsupported(
        "SampleReflectedCubemapNode",
        "Penumbra has 2D textures only",
    ),
    unsupported(
        "SampleVirtualTextureNode",
        "Penumbra has no virtual texturing",
    ),
    // ---- procedural and UV
    n("NoiseNode", "SimpleNoise"),
    n("GradientNoiseNode", "GradientNoise"),
    n("VoronoiNode", "Voronoi"),
    n("CheckerboardNode", "Checkerboard"),
    n("EllipseNode", "Ellipse"),
    n("PolygonNode", "Polygon"),
    n("RectangleNode", "Rectangle"),
    n("RoundedRectangleNode", "RoundedRectangle"),
    n("RoundedPolygonNode", "RoundedPolygon"),
    n("TilingAndOffsetNode", "TilingAndOffset"),
    n("RotateNode", "Rotate"),
    n("TwirlNode", "Twirl"),
    n("SpherizeNode", "Spherize"),
    n("RadialShearNode", "RadialShear"),
    n("PolarCoordinatesNode", "PolarCoordinates"),
    n("FlipbookNode", "Flipbook"),
    n("ParallaxMappingNode", "ParallaxMapping"),
    n("ParallaxOcclusionMappingNode", "ParallaxOcclusionMapping"),
    n("TriplanarNode", "Triplanar"),
    // ---- utility
    special(
        "PropertyNode",
        "Property (reads the imported property or sub-graph input)",
        true,
    ),
    special(
        "KeywordNode",
        "Keyword (boolean keywords; enum keywords are reported)",
        true,
    ),
    special(
        "SubGraphNode",
        "SubGraph (the sub graph is converted once, beside the graph)",
        true,
    ),
    special(
        "CustomFunctionNode",
        "CustomFunction (WGSL beside the HLSL or from --custom-function)",
        true,
    ),
    special("RedirectNodeData", "Redirect", false),
    n("BranchNode", "Branch"),
    n("ComparisonNode", "Comparison"),
    n("AndNode", "And"),
    n("OrNode", "Or"),
    n("NotNode", "Not"),
    n("NandNode", "Nand"),
    n("AllNode", "All"),
    n("AnyNode", "Any"),
    n("IsNanNode", "IsNaN"),
    n("IsInfiniteNode", "IsInfinite"),
    n("IsFrontFaceNode", "IsFrontFace"),
    n("PreviewNode", "Preview"),
    // ---- master stack
    special("BlockNode", "a slot of `outputs` (the master stack)", true),
    special("PBRMasterNode", "`kind: lit` and its `outputs`", true),
    special("UnlitMasterNode", "`kind: unlit` and its `outputs`", false),
    special(
        "SubGraphOutputNode",
        "the sub graph's `outputs` array",
        true,
    ),
];

/// The row for a class, if any.
pub fn mapping(class: &str) -> Option<&'static Mapping> {
    NODES.iter().find(|m| m.unity == class)
}

/// Unity port names (shader output names without spaces) that Penumbra spells differently.
pub fn port_name(penumbra_type: &str, unity: &str) -> String {
    let name: String = unity.chars().filter(|c| !c.is_whitespace()).collect();
    match (penumbra_type, name.as_str()) {
        ("Ambient", "Color/Sky") => "ColorSky".into(),
        _ => name,
    }
}

/// Unity's `CoordinateSpace` (Object 0, View 1, World 2, Tangent 3, AbsoluteWorld 4, Screen 5).
pub fn space(n: i64) -> Option<&'static str> {
    match n {
        0 => Some("object"),
        1 => Some("view"),
        2 => Some("world"),
        3 => Some("tangent"),
        4 => Some("absolute_world"),
        _ => None,
    }
}

/// A node's settings as Penumbra fields, plus notes and whether anything was approximated.
#[derive(Debug, Default)]
pub struct Settings {
    /// Penumbra setting fields.
    pub fields: Map<String, Value>,
    /// What was converted or approximated.
    pub notes: Vec<String>,
    /// Something has no exact Penumbra equivalent.
    pub approximated: bool,
}

impl Settings {
    fn set(&mut self, key: &str, value: impl Into<Value>) {
        self.fields.insert(key.into(), value.into());
    }
    fn approx(&mut self, note: String) {
        self.notes.push(note);
        self.approximated = true;
    }
}

/// The settings of a node whose class maps to Penumbra type `ty`, from its serialized fields.
/// Enum numbers are Unity's serialized values (docs/unity-import.md lists them).
pub fn node_settings(node: &Node, ty: &str) -> Settings {
    let mut s = Settings::default();
    let int = |k: &str| node.int(k);
    let pick = |s: &mut Settings, key: &str, field: &str, names: &[&str], default: i64| {
        let v = int(field).unwrap_or(default);
        match usize::try_from(v).ok().and_then(|i| names.get(i)) {
            Some(name) if !name.is_empty() => s.set(key, *name),
            _ => s.approx(format!(
                "`{field}` = {v} has no Penumbra equivalent; `{key}` left at its default"
            )),
        }
    };
    match ty {
        // Unity's DepthSamplingMode: Linear01 0, Raw 1, Eye 2.
        "SceneDepth" | "SceneDepthDifference" => pick(
            &mut s,
            "mode",
            "m_DepthSamplingMode",
            &["linear01", "raw", "eye"],
            0,
        ),
        "Position" | "NormalVector" | "TangentVector" | "BitangentVector" | "ViewDirection"
        | "ViewVector" => {
            let v = int("m_Space").unwrap_or(2);
            match space(v) {
                Some(name) => s.set("space", name),
                None => s.approx(format!(
                    "`m_Space` = {v} (screen space) is not supported; world space used"
                )),
            }
            if int("m_PositionSource").unwrap_or(0) != 0 {
                s.approx("`m_PositionSource` (predisplacement position) is not supported; the current position is used".into());
            }
        }
        "Transform" => {
            let c = node.fields.get("m_Conversion");
            let end = |k: &str| c.and_then(|c| c.get(k)).and_then(Value::as_i64);
            for (key, default) in [("from", 0), ("to", 2)] {
                let v = end(key).unwrap_or(default);
                match space(v) {
                    Some(name) => s.set(key, name),
                    None => s.approx(format!(
                        "`m_Conversion.{key}` = {v} (screen space) is not supported; `{key}` left at its default"
                    )),
                }
            }
            pick(
                &mut s,
                "conversion",
                "m_ConversionType",
                &["position", "direction", "normal"],
                0,
            );
            if node.fields.get("m_Normalize").and_then(Value::as_bool) == Some(false) {
                s.set("normalize", false);
            }
        }
        "ColorspaceConversion" => {
            let c = node.fields.get("m_Conversion");
            for (key, default) in [("from", 0), ("to", 1)] {
                let v = c
                    .and_then(|c| c.get(key))
                    .and_then(Value::as_i64)
                    .unwrap_or(default);
                match v {
                    0 => s.set(key, "rgb"),
                    1 => s.set(key, "linear"),
                    2 => s.set(key, "hsv"),
                    _ => s.approx(format!("`m_Conversion.{key}` = {v} is unknown")),
                }
            }
        }
        "SampleTexture2D" | "SampleTexture2DLOD" => {
            pick(
                &mut s,
                "texture_type",
                "m_TextureType",
                &["default", "normal"],
                0,
            );
            if int("m_TextureType") == Some(1) {
                pick(
                    &mut s,
                    "space",
                    "m_NormalMapSpace",
                    &["tangent", "object"],
                    0,
                );
            }
            // Unity's TextureMipSamplingMode: Standard 0, LOD 1, Gradient 2, Bias 3 (the LOD
            // node has no such setting in Penumbra: its LOD port is the mode).
            if ty == "SampleTexture2D" {
                pick(
                    &mut s,
                    "mip_sampling_mode",
                    "m_MipSamplingMode",
                    &["Standard", "LOD", "Gradient", "Bias"],
                    0,
                );
            } else if int("m_MipSamplingMode").unwrap_or(0) != 0 {
                s.approx("`m_MipSamplingMode` on Sample Texture 2D LOD is not supported; its LOD is used".into());
            }
        }
        "NormalFromHeight" => pick(&mut s, "space", "m_OutputSpace", &["tangent", "world"], 0),
        // Unity's TextureType 0 default, 1 normal; spaces in CoordinateSpace numbers (Input
        // Space takes object, world, absolute world; Normal Output Space tangent, object, world).
        "Triplanar" => {
            pick(
                &mut s,
                "texture_type",
                "m_TextureType",
                &["default", "normal"],
                0,
            );
            pick(
                &mut s,
                "input_space",
                "m_InputSpace",
                &["object", "", "world", "", "absolute_world"],
                4,
            );
            if int("m_TextureType") == Some(1) {
                pick(
                    &mut s,
                    "normal_output_space",
                    "m_NormalOutputSpace",
                    &["object", "", "world", "tangent"],
                    3,
                );
            }
        }
        // Unity's Channel enum: Red 0, Green 1, Blue 2, Alpha 3 (Green is Parallax Mapping's
        // default, Red Parallax Occlusion Mapping's).
        "CalculateLevelOfDetailTexture2D" => {
            if node.fields.get("m_Clamp").and_then(Value::as_bool) == Some(false) {
                s.set("clamp", false);
            }
        }
        "ParallaxMapping" => pick(
            &mut s,
            "channel",
            "m_Channel",
            &["Red", "Green", "Blue", "Alpha"],
            1,
        ),
        "ParallaxOcclusionMapping" => pick(
            &mut s,
            "channel",
            "m_Channel",
            &["Red", "Green", "Blue", "Alpha"],
            0,
        ),
        "NormalUnpack" => pick(
            &mut s,
            "space",
            "m_NormalMapSpace",
            &["tangent", "object"],
            0,
        ),
        "NormalBlend" => pick(&mut s, "mode", "m_BlendMode", &["default", "reoriented"], 0),
        "Reciprocal" => pick(
            &mut s,
            "method",
            "m_ReciprocalMethod",
            &["default", "fast"],
            0,
        ),
        "Hue" => pick(&mut s, "range", "m_HueMode", &["degrees", "normalized"], 0),
        "Exponential" => pick(&mut s, "base", "m_ExponentialBase", &["BaseE", "Base2"], 0),
        "Log" => pick(
            &mut s,
            "base",
            "m_LogBase",
            &["BaseE", "Base2", "Base10"],
            0,
        ),
        "Comparison" => pick(
            &mut s,
            "operation",
            "m_ComparisonType",
            &[
                "Equal",
                "NotEqual",
                "Less",
                "LessOrEqual",
                "Greater",
                "GreaterOrEqual",
            ],
            0,
        ),
        "Blend" => pick(
            &mut s,
            "mode",
            "m_BlendMode",
            &[
                "Burn",
                "Darken",
                "Difference",
                "Dodge",
                "Divide",
                "Exclusion",
                "HardLight",
                "HardMix",
                "Lighten",
                "LinearBurn",
                "LinearDodge",
                "LinearLight",
                "LinearLightAddSub",
                "Multiply",
                "Negation",
                "Overlay",
                "PinLight",
                "Screen",
                "SoftLight",
                "Subtract",
                "VividLight",
                "Overwrite",
            ],
            15,
        ),
        "SamplerState" => {
            pick(
                &mut s,
                "filter",
                "m_filter",
                &["linear", "point", "trilinear"],
                0,
            );
            match int("m_wrap").unwrap_or(0) {
                0 => s.set("wrap", "repeat"),
                1 => s.set("wrap", "clamp"),
                2 => s.set("wrap", "mirror"),
                3 => {
                    s.set("wrap", "mirror");
                    s.approx("Mirror Once wrap became Mirror".into());
                }
                v => s.approx(format!("`m_wrap` = {v} is unknown; Repeat used")),
            }
            if int("m_aniso").unwrap_or(0) != 0 {
                s.approx("anisotropic filtering is not supported".into());
            }
        }
        "ScreenPosition" => pick(
            &mut s,
            "mode",
            "m_ScreenSpaceType",
            &["default", "raw", "center", "tiled", "pixel"],
            0,
        ),
        "UV" => {
            let ch = int("m_OutputChannel").unwrap_or(0);
            match ch {
                0 => {}
                1..=3 => s.set("channel", format!("UV{ch}")),
                _ => s.approx(format!(
                    "UV channel {ch} is not supported (Penumbra meshes have UV0 to UV3); UV0 is used"
                )),
            }
        }
        "Swizzle" => {
            if let Some(mask) = node.str("convertedMask").filter(|m| !m.is_empty()) {
                s.set("mask", mask);
            } else {
                let mut mask = String::new();
                for key in [
                    "m_RedChannel",
                    "m_GreenChannel",
                    "m_BlueChannel",
                    "m_AlphaChannel",
                ] {
                    match int(key) {
                        Some(c @ 0..=3) => mask.push(['x', 'y', 'z', 'w'][c as usize]),
                        _ => break,
                    }
                }
                if mask.is_empty() {
                    s.approx("the swizzle mask was not found; `xyzw` used".into());
                } else {
                    s.set("mask", mask);
                }
            }
        }
        "Color" => {
            let c = node.fields.get("m_Color");
            let color = c.and_then(|c| c.get("color"));
            let ch = |k: &str| {
                color
                    .and_then(|c| c.get(k))
                    .and_then(Value::as_f64)
                    .unwrap_or(0.0)
            };
            let mode = c
                .and_then(|c| c.get("mode"))
                .and_then(Value::as_i64)
                .unwrap_or(0);
            let rgb = [ch("r"), ch("g"), ch("b")];
            let linear = if mode == 0 {
                let l = rgb.map(crate::convert::srgb_to_linear);
                if l != rgb {
                    s.notes
                        .push("the colour is Unity's sRGB swatch, converted to linear".into());
                }
                l
            } else {
                rgb
            };
            s.set(
                "value",
                Value::Array(
                    linear
                        .iter()
                        .chain(std::iter::once(&ch("a")))
                        .map(|x| crate::convert::number(*x))
                        .collect(),
                ),
            );
            s.set("mode", if mode == 1 { "hdr" } else { "default" });
        }
        "Boolean" => {
            let v = node
                .fields
                .get("m_Value")
                .map(|v| v.as_bool().unwrap_or(v.as_i64() == Some(1)))
                .unwrap_or(false);
            s.set("value", v);
        }
        "TransformationMatrix" => {
            let v = int("m_matrix").or(int("m_MatrixType")).unwrap_or(0);
            // Unity's UnityMatrixType: Model, InverseModel, View, InverseView, Projection,
            // InverseProjection, ViewProjection, InverseViewProjection.
            match v {
                0 => s.set("matrix", "model"),
                1 => s.set("matrix", "inverse_model"),
                2 => s.set("matrix", "view"),
                4 => s.set("matrix", "projection"),
                6 => s.set("matrix", "view_projection"),
                _ => s.approx(format!(
                    "matrix type {v} (an inverse view or projection) is not supported; model used"
                )),
            }
        }
        "Gradient" => {
            let source = node
                .fields
                .get("m_Gradient")
                .filter(|g| g.is_object())
                .unwrap_or(&Value::Null);
            let found = gradient(&Value::Object(node.fields.clone())).or_else(|| gradient(source));
            match found {
                Some((value, notes)) => {
                    s.set("value", value);
                    for note in notes {
                        s.approx(note);
                    }
                }
                None => s.approx(
                    "the gradient's keys were not found; Penumbra's default (white to black) is used"
                        .into(),
                ),
            }
        }
        "SampleGradient" => {
            if node.version == 0 {
                s.approx("Sample Gradient version 0 (before Shader Graph 10) blends the keys in sRGB and converts after; Penumbra samples as version 1 (linear keys)".into());
            }
        }
        "Matrix2x2" | "Matrix3x3" | "Matrix4x4" => {
            // Unity's Matrix2Node/Matrix3Node/Matrix4Node keep their rows as vectors
            // `m_Row0`.. (x, y, z, w); graph files write matrices as rows too.
            let dim = match ty {
                "Matrix2x2" => 2,
                "Matrix3x3" => 3,
                _ => 4,
            };
            let rows: Option<Vec<Value>> = (0..dim)
                .map(|r| {
                    let row = node.fields.get(&format!("m_Row{r}"))?;
                    ["x", "y", "z", "w"][..dim]
                        .iter()
                        .map(|k| {
                            row.get(*k)
                                .and_then(Value::as_f64)
                                .map(crate::convert::number)
                        })
                        .collect::<Option<Vec<Value>>>()
                        .map(Value::Array)
                })
                .collect();
            match rows {
                Some(rows) => s.set("value", Value::Array(rows)),
                None => s.approx(format!(
                    "the matrix rows `m_Row0`..`m_Row{}` were not found; the identity is used",
                    dim - 1
                )),
            }
        }
        other => {
            // A node type with settings whose Unity fields are not read yet (nodes added to
            // Penumbra after this table): import it, but say its settings are the defaults.
            let settings: Vec<&str> = penumbra_graph::nodes::choices(other)
                .iter()
                .map(|(key, _)| *key)
                .collect();
            if !settings.is_empty() {
                s.approx(format!(
                    "its settings ({}) are not read from the Unity file yet; Penumbra's defaults are used",
                    settings.join(", ")
                ));
            }
        }
    }
    s
}

/// A Unity gradient as Penumbra's gradient constant (`{"mode", "colors", "alphas"}`), with
/// notes on what was approximated; `None` when `v` holds no gradient. Reads the three forms
/// Shader Graph writes: the node's `m_SerializableColorKeys` (x, y, z = colour, w = time),
/// `m_SerializableAlphaKeys` (x = alpha, y = time) and `m_SerializableMode`; Unity's own
/// `Gradient` serialization (`key0`.. colours whose `a` is the alpha key, `ctime0`.. and
/// `atime0`.. as 0-65535, `m_Mode`, `m_NumColorKeys`, `m_NumAlphaKeys`); and the
/// `colorKeys`/`alphaKeys` object form. Colours are taken as stored (linear in a Shader Graph
/// 10+ file, as Sample Gradient version 1 reads them).
pub fn gradient(v: &Value) -> Option<(Value, Vec<String>)> {
    let o = v.as_object()?;
    let f = |v: Option<&Value>, k: &str| v.and_then(|v| v.get(k)).and_then(Value::as_f64);
    let mut colors: Vec<Vec<f64>> = Vec::new();
    let mut alphas: Vec<Vec<f64>> = Vec::new();
    let mode;
    if let Some(Value::Array(keys)) = o.get("m_SerializableColorKeys") {
        for k in keys {
            colors.push(
                ["x", "y", "z", "w"]
                    .iter()
                    .map(|c| f(Some(k), c).unwrap_or(0.0))
                    .collect(),
            );
        }
        if let Some(Value::Array(keys)) = o.get("m_SerializableAlphaKeys") {
            for k in keys {
                alphas.push(vec![
                    f(Some(k), "x").unwrap_or(1.0),
                    f(Some(k), "y").unwrap_or(0.0),
                ]);
            }
        }
        mode = o
            .get("m_SerializableMode")
            .and_then(Value::as_i64)
            .unwrap_or(0);
    } else if o.contains_key("key0") {
        let nc = o.get("m_NumColorKeys").and_then(Value::as_i64).unwrap_or(2);
        let na = o.get("m_NumAlphaKeys").and_then(Value::as_i64).unwrap_or(2);
        let time = |k: &str| o.get(k).and_then(Value::as_f64).unwrap_or(0.0) / 65535.0;
        for i in 0..nc.clamp(0, 8) {
            let key = o.get(&format!("key{i}"));
            let mut c: Vec<f64> = ["r", "g", "b"]
                .iter()
                .map(|ch| f(key, ch).unwrap_or(0.0))
                .collect();
            c.push(time(&format!("ctime{i}")));
            colors.push(c);
        }
        for i in 0..na.clamp(0, 8) {
            let key = o.get(&format!("key{i}"));
            alphas.push(vec![f(key, "a").unwrap_or(1.0), time(&format!("atime{i}"))]);
        }
        mode = o.get("m_Mode").and_then(Value::as_i64).unwrap_or(0);
    } else if let Some(Value::Array(keys)) = o.get("colorKeys") {
        for k in keys {
            let c = k.get("color");
            let mut v: Vec<f64> = ["r", "g", "b"]
                .iter()
                .map(|ch| f(c, ch).unwrap_or(0.0))
                .collect();
            v.push(f(Some(k), "time").unwrap_or(0.0));
            colors.push(v);
        }
        if let Some(Value::Array(keys)) = o.get("alphaKeys") {
            for k in keys {
                alphas.push(vec![
                    f(Some(k), "alpha").unwrap_or(1.0),
                    f(Some(k), "time").unwrap_or(0.0),
                ]);
            }
        }
        mode = o.get("mode").and_then(Value::as_i64).unwrap_or(0);
    } else {
        return None;
    }
    let mut notes = Vec::new();
    if alphas.is_empty() {
        alphas.push(vec![1.0, 0.0]);
    }
    if colors.is_empty() {
        return None;
    }
    let mode = match mode {
        0 => "blend",
        1 => "fixed",
        m => {
            notes.push(format!(
                "gradient mode {m} (Perceptual Blend) is not supported; Blend is used"
            ));
            "blend"
        }
    };
    let list = |keys: &[Vec<f64>]| {
        Value::Array(
            keys.iter()
                .map(|k| Value::Array(k.iter().map(|x| crate::convert::number(*x)).collect()))
                .collect(),
        )
    };
    let mut out = Map::new();
    out.insert("mode".into(), mode.into());
    out.insert("colors".into(), list(&colors));
    out.insert("alphas".into(), list(&alphas));
    Some((Value::Object(out), notes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_no_duplicates_and_names_existing_nodes_where_it_says_seen() {
        let mut names: Vec<&str> = NODES.iter().map(|m| m.unity).collect();
        names.sort();
        let before = names.len();
        names.dedup();
        assert_eq!(before, names.len(), "a Unity class is listed twice");
        // Every class seen in the fixtures maps to a node the library has (or is special).
        for m in NODES.iter().filter(|m| m.seen) {
            if let How::Node(p) = m.how {
                assert!(
                    penumbra_graph::nodes::node_def(p).is_some(),
                    "{} -> {p}: not in the library",
                    m.unity
                );
            }
        }
    }

    #[test]
    fn docs_list_every_class_of_the_table() {
        let docs = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/unity-import.md"),
        )
        .unwrap();
        for m in NODES {
            assert!(
                docs.contains(&format!("| `{}` |", m.unity)),
                "docs/unity-import.md does not list {}",
                m.unity
            );
            // The "today" column says whether the library has the node now.
            if let How::Node(p) = m.how {
                let today = if penumbra_graph::nodes::node_def(p).is_some() {
                    "imported"
                } else {
                    "**placeholder** until Penumbra has the node"
                };
                let row = format!("| `{}` | `{p}` | {today} |", m.unity);
                assert!(
                    docs.contains(&row),
                    "docs/unity-import.md should say `{row}`"
                );
            }
        }
    }

    #[test]
    fn spaces_follow_unitys_enum() {
        assert_eq!(space(0), Some("object"));
        assert_eq!(space(2), Some("world"));
        assert_eq!(space(3), Some("tangent"));
        assert_eq!(space(5), None);
    }
}
