//! The shader asset model (what a `.shader.toml` or a compiled graph describes) and its parser.
//!
//! The file format is documented in `docs/shader-format.md`; the parser lives in `parse.rs`.

use std::path::{Path, PathBuf};

use crate::error::ShaderError;

/// A shader: properties and passes. Graphs compile to the same type.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaderAsset {
    /// Display name (`name` in the file, else the file stem).
    pub name: String,
    /// The `.shader.toml` file, or `None` for built-in and generated shaders.
    pub source: Option<PathBuf>,
    /// Properties in declaration order.
    pub properties: Vec<PropertyDesc>,
    /// Passes in declaration order.
    pub passes: Vec<PassDesc>,
    /// When its draws are drawn: Unity's SubShader `Queue` tag.
    pub queue: RenderQueue,
}

/// A render queue, Unity's SubShader `Queue` tag: draws go in ascending queue order, the opaque
/// range (up to 2500, URP's `RenderQueueRange.opaque`) front to back in the forward opaque pass,
/// the rest back to front in the forward transparent pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RenderQueue(pub i32);

impl Default for RenderQueue {
    fn default() -> Self {
        RenderQueue::GEOMETRY
    }
}

impl RenderQueue {
    /// Unity's `Background` (1000).
    pub const BACKGROUND: RenderQueue = RenderQueue(1000);
    /// Unity's `Geometry` (2000): opaque surfaces, the default.
    pub const GEOMETRY: RenderQueue = RenderQueue(2000);
    /// Unity's `AlphaTest` (2450): alpha-clipped surfaces.
    pub const ALPHA_TEST: RenderQueue = RenderQueue(2450);
    /// Unity's `Transparent` (3000).
    pub const TRANSPARENT: RenderQueue = RenderQueue(3000);
    /// Unity's `Overlay` (4000).
    pub const OVERLAY: RenderQueue = RenderQueue(4000);
    /// The named queues, by their snake_case names in `.shader.toml`.
    pub const NAMED: [(&'static str, RenderQueue); 5] = [
        ("background", RenderQueue::BACKGROUND),
        ("geometry", RenderQueue::GEOMETRY),
        ("alpha_test", RenderQueue::ALPHA_TEST),
        ("transparent", RenderQueue::TRANSPARENT),
        ("overlay", RenderQueue::OVERLAY),
    ];
    /// The largest queue Unity allows.
    pub const MAX: i32 = 5000;

    /// Whether draws in this queue go to the transparent pass (queue above 2500, as URP's
    /// `RenderQueueRange.transparent`).
    pub fn is_transparent(self) -> bool {
        self.0 > 2500
    }

    /// Parses `geometry`, `transparent+1`, `alpha_test-10` or a number `0..=5000`; the error
    /// says what is accepted.
    pub fn parse(text: &str) -> Result<RenderQueue, String> {
        let expected = "expected a queue name (background, geometry, alpha_test, transparent, \
                        overlay), optionally with an offset such as `transparent+1`, or a number \
                        from 0 to 5000";
        let text = text.trim();
        let (name, offset) = match text.find(['+', '-']) {
            Some(at) if at > 0 => (&text[..at], &text[at..]),
            _ => (text, ""),
        };
        let base = if let Some((_, q)) = RenderQueue::NAMED.iter().find(|(n, _)| *n == name) {
            q.0
        } else if offset.is_empty() {
            text.parse::<i32>()
                .map_err(|_| format!("unknown queue `{text}`; {expected}"))?
        } else {
            return Err(format!("unknown queue `{text}`; {expected}"));
        };
        let offset: i32 = if offset.is_empty() {
            0
        } else {
            offset
                .strip_prefix('+')
                .unwrap_or(offset)
                .parse()
                .map_err(|_| format!("bad queue offset in `{text}`; {expected}"))?
        };
        let queue = base.saturating_add(offset);
        if !(0..=RenderQueue::MAX).contains(&queue) {
            return Err(format!("queue `{text}` is {queue}, outside 0 to 5000"));
        }
        Ok(RenderQueue(queue))
    }

    /// Unity's spelling: the nearest named queue at or below, with an offset
    /// (`Transparent+1`, `Geometry`, `AlphaTest-50` is written `Geometry+400`).
    pub fn label(self) -> String {
        const UNITY: [&str; 5] = [
            "Background",
            "Geometry",
            "AlphaTest",
            "Transparent",
            "Overlay",
        ];
        let below = RenderQueue::NAMED
            .iter()
            .zip(UNITY)
            .rev()
            .find(|((_, q), _)| q.0 <= self.0);
        match below {
            Some(((_, q), name)) if q.0 == self.0 => name.to_string(),
            Some(((_, q), name)) => format!("{name}+{}", self.0 - q.0),
            None => self.0.to_string(),
        }
    }
}

/// One material property.
#[derive(Debug, Clone, PartialEq)]
pub struct PropertyDesc {
    /// Name shown to users ("Color Tint").
    pub display_name: String,
    /// The identifier shaders use (`_ColorTint`).
    pub reference: String,
    /// Type and default.
    pub kind: PropertyKind,
}

/// A property's type and default value.
#[derive(Debug, Clone, PartialEq)]
pub enum PropertyKind {
    /// RGBA colour; default is linear. `hdr` allows values above 1.
    Color {
        /// Whether values above 1 are meaningful.
        hdr: bool,
        /// Default linear RGBA.
        default: [f32; 4],
    },
    /// A float, optionally with a range (shown as a slider when `slider`).
    Float {
        /// Default value.
        default: f32,
        /// Allowed range, inclusive.
        range: Option<(f32, f32)>,
        /// Shown as a slider in editors.
        slider: bool,
    },
    /// A 2-, 3- or 4-component vector.
    Vector {
        /// 2, 3 or 4.
        components: u8,
        /// Default (unused components 0).
        default: [f32; 4],
    },
    /// A 2D texture with its default.
    Texture2D {
        /// Default texture.
        default: TextureDefault,
        /// Whether a file assigned to it is sRGB-decoded (colour) or read linearly (data, normals).
        srgb: bool,
        /// Unity's `_ST` default: tiling (x, y) then offset (z, w), `[1, 1, 0, 0]`. Shaders read it
        /// as `material.<reference>_ST`; nothing applies it to UVs by itself (as in Unity).
        tiling_offset: [f32; 4],
    },
    /// A cubemap (Unity's Cubemap property): `default` is white, black or grey (constant
    /// cubes), an equirectangular image (`File`) or six faces (`Faces`). Images are read as
    /// linear radiance: float `.hdr` / `.exr` as they are, 8-bit images sRGB-decoded.
    Cubemap {
        /// Default cube.
        default: TextureDefault,
    },
    /// A sampler state.
    Sampler {
        /// Filtering.
        filter: SamplerFilter,
        /// Address mode.
        wrap: SamplerWrap,
    },
}

/// Unity's default `_ST`: tiling (1, 1), offset (0, 0).
pub const IDENTITY_TILING_OFFSET: [f32; 4] = [1.0, 1.0, 0.0, 0.0];

impl PropertyKind {
    /// Whether this is a texture (it takes a sampler, `_ST` and `_TexelSize` beside it).
    pub fn is_texture(&self) -> bool {
        matches!(
            self,
            PropertyKind::Texture2D { .. } | PropertyKind::Cubemap { .. }
        )
    }
}

/// A texture property's default.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureDefault {
    /// (1, 1, 1, 1).
    White,
    /// (0, 0, 0, 1)... Unity's black is (0, 0, 0, 0).
    Black,
    /// (0.5, 0.5, 0.5, 0.5) in sRGB, as Unity's grey.
    Grey,
    /// A flat tangent-space normal (0.5, 0.5, 1, 1), linear.
    Bump,
    /// An image file (resolved path); for a cubemap an equirectangular image.
    File(PathBuf),
    /// A cubemap's six face images (resolved paths: +X, -X, +Y, -Y, +Z, -Z).
    Faces(Box<[PathBuf; 6]>),
}

/// Sampler filtering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SamplerFilter {
    /// Nearest texel, no mip blending.
    Point,
    /// Bilinear with linear mip blending (trilinear).
    Linear,
    /// Trilinear with anisotropic filtering of up to this many taps (2, 4, 8 or 16: wgpu's
    /// `anisotropy_clamp`, which needs linear filters): Unity's Anisotropic Filtering.
    Anisotropic(u16),
}

/// Sampler address mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SamplerWrap {
    /// Repeat.
    Repeat,
    /// Clamp to edge.
    Clamp,
    /// Mirrored repeat.
    Mirror,
}

/// A pass's light-mode tag: which renderer pass draws it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LightMode {
    /// The main lit forward pass.
    ForwardLit,
    /// Depth-only pass into the main light's shadow map.
    ShadowCaster,
    /// Depth-only pass into the camera depth (prepass).
    DepthOnly,
    /// URP 12+'s DepthNormals prepass: depth and the world-space normal, normalized per pixel,
    /// into the camera normals texture (the Scene Normals node, SSAO). A `.shader.toml` with a
    /// ForwardLit or Unlit pass and none of these gets one generated
    /// ([`generated_depth_normals_pass`]); graphs generate theirs.
    DepthNormals,
    /// Unlit forward pass.
    Unlit,
    /// An outline pass: drawn only by a Render Objects feature that lists it (the inverted-hull
    /// recipe of docs/render-features.md), never by the forward passes.
    Outline,
    /// A full-screen pass: one screen-covering triangle with no vertex buffers (the vertex
    /// stage builds it from the vertex index, `penumbra::fullscreen`), drawn only by a Full
    /// Screen Pass render feature, as the passes of Unity's Fullscreen Shader Graph target.
    FullScreen,
}

impl LightMode {
    /// Every tag, as written in files.
    pub const NAMES: [&'static str; 7] = [
        "ForwardLit",
        "ShadowCaster",
        "DepthOnly",
        "DepthNormals",
        "Unlit",
        "Outline",
        "FullScreen",
    ];

    /// The tag as written in files (`ForwardLit`).
    pub fn as_str(self) -> &'static str {
        match self {
            LightMode::ForwardLit => "ForwardLit",
            LightMode::ShadowCaster => "ShadowCaster",
            LightMode::DepthOnly => "DepthOnly",
            LightMode::DepthNormals => "DepthNormals",
            LightMode::Unlit => "Unlit",
            LightMode::Outline => "Outline",
            LightMode::FullScreen => "FullScreen",
        }
    }

    /// The tag a file's name means, if any.
    pub fn parse(name: &str) -> Option<LightMode> {
        [
            LightMode::ForwardLit,
            LightMode::ShadowCaster,
            LightMode::DepthOnly,
            LightMode::DepthNormals,
            LightMode::Unlit,
            LightMode::Outline,
            LightMode::FullScreen,
        ]
        .into_iter()
        .find(|m| m.as_str() == name)
    }
}

/// Face culling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CullMode {
    /// Cull back faces (default).
    Back,
    /// Cull front faces.
    Front,
    /// Draw both sides.
    Off,
}

/// Depth comparison. With reversed Z, `LessEqual` in a Unity shader means `GreaterEqual` here;
/// values in files are the Unity names and the renderer flips them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DepthTest {
    /// Unity `ZTest LEqual` (default): nearer or equal passes.
    LessEqual,
    /// Unity `ZTest Less`.
    Less,
    /// Unity `ZTest Equal`.
    Equal,
    /// Unity `ZTest Always`.
    Always,
    /// Unity `ZTest GEqual`.
    GreaterEqual,
    /// Unity `ZTest Greater`.
    Greater,
}

/// Colour blending.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BlendMode {
    /// No blending (default).
    Off,
    /// Straight alpha: src * a + dst * (1 - a).
    Alpha,
    /// Premultiplied alpha: src + dst * (1 - a).
    Premultiplied,
    /// Additive: src + dst (Unity `Blend One One`).
    Additive,
    /// Additive weighted by alpha: src * a + dst (Unity `Blend SrcAlpha One`, URP's Additive
    /// without Preserve Specular Lighting).
    AlphaAdditive,
    /// Multiply: src * dst, destination alpha kept (Unity `Blend DstColor Zero, Zero One`).
    Multiply,
}

/// Which colour channels a pass writes (`"RGBA"`, `"RGB"`, `"0"` for none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ColorMask {
    /// Write red.
    pub r: bool,
    /// Write green.
    pub g: bool,
    /// Write blue.
    pub b: bool,
    /// Write alpha.
    pub a: bool,
}

impl ColorMask {
    /// All channels.
    pub const ALL: ColorMask = ColorMask {
        r: true,
        g: true,
        b: true,
        a: true,
    };
    /// No channels (`ColorMask 0`).
    pub const NONE: ColorMask = ColorMask {
        r: false,
        g: false,
        b: false,
        a: false,
    };

    /// Whether no channel is written.
    pub fn is_none(self) -> bool {
        self == ColorMask::NONE
    }
}

/// Fixed-function state of a pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RenderState {
    /// Face culling.
    pub cull: CullMode,
    /// Whether depth is written (`ZWrite On`).
    pub depth_write: bool,
    /// Depth comparison (Unity's names).
    pub depth_test: DepthTest,
    /// Colour write mask.
    pub color_mask: ColorMask,
    /// Blending.
    pub blend: BlendMode,
}

impl Default for RenderState {
    fn default() -> Self {
        RenderState {
            cull: CullMode::Back,
            depth_write: true,
            depth_test: DepthTest::LessEqual,
            color_mask: ColorMask::ALL,
            blend: BlendMode::Off,
        }
    }
}

impl RenderState {
    /// A full-screen pass's defaults, as Unity's Fullscreen target and Blit shaders
    /// (`Cull Off ZWrite Off ZTest Always`): the triangle covers every pixel whatever the
    /// depth buffer holds.
    pub fn full_screen() -> RenderState {
        RenderState {
            cull: CullMode::Off,
            depth_write: false,
            depth_test: DepthTest::Always,
            ..RenderState::default()
        }
    }
}

/// Keyword declarations of a pass. Each set lists mutually exclusive keywords; `_` means
/// "none of these". A single-keyword `shader_feature` set means `["_", KEYWORD]`, as in Unity.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct KeywordDecls {
    /// `multi_compile`: every entry of every set is compiled (both stages).
    pub multi_compile: Vec<Vec<String>>,
    /// `multi_compile_fragment`: as `multi_compile`, affecting the fragment stage only.
    pub multi_compile_fragment: Vec<Vec<String>>,
    /// `shader_feature`: only the entries materials enable are compiled.
    pub shader_feature: Vec<Vec<String>>,
    /// Always-defined names (`#define _SPECULAR_COLOR`).
    pub defines: Vec<String>,
}

/// One pass of a shader.
#[derive(Debug, Clone, PartialEq)]
pub struct PassDesc {
    /// Pass name (`ForwardLit`).
    pub name: String,
    /// Light-mode tag.
    pub light_mode: LightMode,
    /// The WGSL file the pass's source came from (for error messages); `None` for generated code.
    pub source_path: Option<PathBuf>,
    /// The WGSL source (may `#import penumbra::...` and use `#ifdef` on keywords).
    pub source: String,
    /// Vertex entry point.
    pub vertex_entry: String,
    /// Fragment entry point; `None` for a depth-only pass with no fragment stage.
    pub fragment_entry: Option<String>,
    /// Fixed-function state.
    pub state: RenderState,
    /// Keyword declarations.
    pub keywords: KeywordDecls,
}

/// The WGSL of a generated DepthNormals pass: the mesh's normal to world space, normalized per
/// pixel (`globals::encode_scene_normal`), depth as the forward pass draws it.
pub const GENERATED_DEPTH_NORMALS_WGSL: &str = r#"// DepthNormals pass generated by Penumbra for a shader that declares none (URP 12+'s
// DepthNormals): the mesh's world-space normal, normalized per pixel, and depth. A shader that
// moves its vertices or has normal maps declares its own pass with light_mode = "DepthNormals".
#import penumbra::globals::{Attributes, setup_instance_id, encode_scene_normal}
#import penumbra::transforms::{object_to_world_position, object_to_world_normal, world_to_clip}

struct DepthNormalsVaryings {
    @builtin(position) position_cs: vec4<f32>,
    @location(0) normal_ws: vec3<f32>,
}

@vertex
fn vertex(input: Attributes) -> DepthNormalsVaryings {
    setup_instance_id(input.instance_id);
    var output: DepthNormalsVaryings;
    output.position_cs = world_to_clip(object_to_world_position(input.position_os));
    output.normal_ws = object_to_world_normal(input.normal_os);
    return output;
}

@fragment
fn fragment(input: DepthNormalsVaryings, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    // A two-sided surface's back faces face the camera with the flipped normal.
    return encode_scene_normal(select(-input.normal_ws, input.normal_ws, front_facing));
}
"#;

/// The DepthNormals pass a shader without one gets: `None` when it declares one, or has no
/// opaque ForwardLit or Unlit pass to match (transparent surfaces are not in the prepass, as in
/// URP). It draws with that pass's culling and depth test and writes depth.
pub fn generated_depth_normals_pass(passes: &[PassDesc]) -> Option<PassDesc> {
    if passes
        .iter()
        .any(|p| p.light_mode == LightMode::DepthNormals)
    {
        return None;
    }
    let forward = passes.iter().find(|p| {
        matches!(p.light_mode, LightMode::ForwardLit | LightMode::Unlit)
            && p.state.blend == BlendMode::Off
    })?;
    Some(PassDesc {
        name: "DepthNormals".into(),
        light_mode: LightMode::DepthNormals,
        source_path: None,
        source: GENERATED_DEPTH_NORMALS_WGSL.into(),
        vertex_entry: "vertex".into(),
        fragment_entry: Some("fragment".into()),
        state: RenderState {
            cull: forward.state.cull,
            depth_write: true,
            depth_test: forward.state.depth_test,
            color_mask: ColorMask::ALL,
            blend: BlendMode::Off,
        },
        keywords: KeywordDecls::default(),
    })
}

/// Where a shader's WGSL files are read from and its texture defaults looked up: the file
/// system ([`FsShaderFiles`]) or in-memory files (a `HashMap` from path to text).
pub trait ShaderFiles {
    /// Reads a text file.
    fn read(&self, path: &Path) -> std::io::Result<String>;
    /// Whether an image file exists (texture defaults).
    fn is_file(&self, path: &Path) -> bool;
}

/// The file system.
#[derive(Debug, Clone, Copy, Default)]
pub struct FsShaderFiles;

impl ShaderFiles for FsShaderFiles {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
    fn is_file(&self, path: &Path) -> bool {
        path.is_file()
    }
}

/// In-memory files: exact paths (the shader's folder joined with the name it gives) to text.
/// An image default exists when its path is a key, whatever the text.
impl ShaderFiles for std::collections::HashMap<PathBuf, String> {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.get(path).cloned().ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such in-memory file")
        })
    }
    fn is_file(&self, path: &Path) -> bool {
        self.contains_key(path)
    }
}

/// A shader embedded in the program, so it works without the example files.
struct BuiltinShader {
    /// The name scenes use (`shader = "lit"`).
    name: &'static str,
    /// Where its files live in the repository; errors name these paths.
    dir: &'static str,
    /// The `.shader.toml` file name and text.
    toml: (&'static str, &'static str),
    /// (file name, text) of every WGSL file its passes name.
    sources: &'static [(&'static str, &'static str)],
}

/// The built-in shaders: `lit` (examples/shaders/my_lit, Blinn-Phong) and `pbr`
/// (examples/shaders/pbr, URP's Lit in the metallic workflow).
const BUILTIN_SHADERS: &[BuiltinShader] = &[
    BuiltinShader {
        name: "lit",
        dir: "examples/shaders/my_lit",
        toml: (
            "my_lit.shader.toml",
            include_str!("../../../examples/shaders/my_lit/my_lit.shader.toml"),
        ),
        sources: &[
            (
                "my_lit_forward.wgsl",
                include_str!("../../../examples/shaders/my_lit/my_lit_forward.wgsl"),
            ),
            (
                "my_lit_shadow_caster.wgsl",
                include_str!("../../../examples/shaders/my_lit/my_lit_shadow_caster.wgsl"),
            ),
        ],
    },
    BuiltinShader {
        name: "pbr",
        dir: "examples/shaders/pbr",
        toml: (
            "pbr.shader.toml",
            include_str!("../../../examples/shaders/pbr/pbr.shader.toml"),
        ),
        sources: &[
            (
                "pbr_forward.wgsl",
                include_str!("../../../examples/shaders/pbr/pbr_forward.wgsl"),
            ),
            (
                "pbr_shadow_caster.wgsl",
                include_str!("../../../examples/shaders/pbr/pbr_shadow_caster.wgsl"),
            ),
        ],
    },
];

impl ShaderAsset {
    /// Reads a `.shader.toml` and the WGSL files it names (relative to it).
    pub fn load(path: &Path) -> Result<ShaderAsset, ShaderError> {
        let text = std::fs::read_to_string(path).map_err(|source| ShaderError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        ShaderAsset::parse(&text, path)
    }

    /// Parses shader TOML text; `path` names it in errors and anchors relative WGSL paths.
    ///
    /// The WGSL files named by the passes are read from disk (relative to `path`'s folder);
    /// a missing one is a [`ShaderError::Io`] naming it. Texture defaults that are file paths
    /// must exist too. The returned asset's `source` is `path`.
    pub fn parse(text: &str, path: &Path) -> Result<ShaderAsset, ShaderError> {
        ShaderAsset::parse_with(text, path, &FsShaderFiles)
    }

    /// As [`ShaderAsset::parse`], reading the WGSL files and checking texture defaults through
    /// `files` (an editor's unsaved buffers, tests, fuzzing) instead of the file system.
    pub fn parse_with(
        text: &str,
        path: &Path,
        files: &dyn ShaderFiles,
    ) -> Result<ShaderAsset, ShaderError> {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut asset = crate::parse::parse_shader(
            text,
            path,
            &dir,
            &mut |wgsl: &Path| {
                files.read(wgsl).map_err(|source| ShaderError::Io {
                    path: wgsl.to_path_buf(),
                    source,
                })
            },
            &|image: &Path| files.is_file(image),
        )?;
        asset.source = Some(path.to_path_buf());
        Ok(asset)
    }

    /// A built-in shader by name (`lit` is `examples/shaders/my_lit`, `pbr` is
    /// `examples/shaders/pbr`).
    ///
    /// Built-in shaders are embedded in the library, so they need no files at run time; their
    /// `source` is `None`, but each pass's `source_path` names the repository file it was
    /// embedded from, so error messages point at something a user can open.
    pub fn builtin(name: &str) -> Result<ShaderAsset, ShaderError> {
        let Some(builtin) = BUILTIN_SHADERS.iter().find(|b| b.name == name) else {
            return Err(ShaderError::Invalid {
                path: PathBuf::from(format!("builtin:{name}")),
                location: None,
                message: format!(
                    "there is no built-in shader `{name}`; the built-in shaders are: {}. \
                     Use one of these names, or the path of a `.shader.toml` file.",
                    ShaderAsset::builtin_names().join(", ")
                ),
            });
        };
        let dir = PathBuf::from(builtin.dir);
        let toml_path = dir.join(builtin.toml.0);
        crate::parse::parse_shader(
            builtin.toml.1,
            &toml_path,
            &dir,
            &mut |wgsl: &Path| {
                let file = wgsl.file_name().and_then(|f| f.to_str());
                match builtin.sources.iter().find(|(n, _)| Some(*n) == file) {
                    Some((_, text)) => Ok(text.to_string()),
                    None => Err(ShaderError::Io {
                        path: wgsl.to_path_buf(),
                        source: std::io::Error::new(
                            std::io::ErrorKind::NotFound,
                            format!("not embedded in the built-in `{name}` shader"),
                        ),
                    }),
                }
            },
            &|image: &Path| image.is_file(),
        )
    }

    /// Names `builtin` accepts.
    pub fn builtin_names() -> &'static [&'static str] {
        &["lit", "pbr"]
    }

    /// The first pass with this light mode.
    pub fn pass(&self, light_mode: LightMode) -> Option<&PassDesc> {
        self.passes.iter().find(|p| p.light_mode == light_mode)
    }

    /// The property with this reference.
    pub fn property(&self, reference: &str) -> Option<&PropertyDesc> {
        self.properties.iter().find(|p| p.reference == reference)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_matches_its_example_files() {
        for builtin in BUILTIN_SHADERS {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../..")
                .join(builtin.dir);
            let loaded = ShaderAsset::load(&dir.join(builtin.toml.0)).unwrap();
            let embedded = ShaderAsset::builtin(builtin.name).unwrap();
            assert_eq!(loaded.properties, embedded.properties, "{}", builtin.name);
            assert_eq!(
                loaded.passes.len(),
                embedded.passes.len(),
                "{}",
                builtin.name
            );
            for (a, b) in loaded.passes.iter().zip(&embedded.passes) {
                assert_eq!(
                    (&a.source, &a.state, &a.keywords),
                    (&b.source, &b.state, &b.keywords)
                );
            }
        }
    }

    #[test]
    fn builtin_lit_matches_the_example_files() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaders/my_lit");
        let loaded = ShaderAsset::load(&dir.join("my_lit.shader.toml")).unwrap();
        let builtin = ShaderAsset::builtin("lit").unwrap();
        assert_eq!(builtin.source, None);
        assert!(loaded.source.is_some());
        assert_eq!(loaded.name, "MyLit");
        assert_eq!(loaded.properties, builtin.properties);
        // ForwardLit, ShadowCaster and the generated DepthNormals.
        assert_eq!(loaded.passes.len(), 3);
        let generated = loaded.pass(LightMode::DepthNormals).unwrap();
        assert_eq!(generated.source_path, None);
        assert_eq!(generated.source, GENERATED_DEPTH_NORMALS_WGSL);
        for (a, b) in loaded.passes.iter().zip(&builtin.passes) {
            assert_eq!(
                (&a.name, a.light_mode, &a.source),
                (&b.name, b.light_mode, &b.source)
            );
            assert_eq!((&a.state, &a.keywords), (&b.state, &b.keywords));
            assert_eq!(
                a.source_path.as_ref().map(|p| p.file_name()),
                b.source_path.as_ref().map(|p| p.file_name())
            );
        }
        let forward = builtin.pass(LightMode::ForwardLit).unwrap();
        assert_eq!(
            forward.source_path.as_deref(),
            Some(Path::new("examples/shaders/my_lit/my_lit_forward.wgsl"))
        );
        let caster = builtin.pass(LightMode::ShadowCaster).unwrap();
        assert_eq!(caster.fragment_entry, None);
        assert!(caster.state.color_mask.is_none());
        assert_eq!(
            builtin.property("_Smoothness").unwrap().kind,
            PropertyKind::Float {
                default: 0.5,
                range: Some((0.0, 1.0)),
                slider: true
            }
        );
        assert_eq!(
            builtin.property("_ColorMap").unwrap().kind,
            PropertyKind::Texture2D {
                default: TextureDefault::White,
                srgb: true,
                tiling_offset: IDENTITY_TILING_OFFSET
            }
        );
    }

    #[test]
    fn depth_normals_is_generated_only_for_opaque_shaders_without_one() {
        let lit = ShaderAsset::builtin("lit").unwrap();
        let forward = lit.pass(LightMode::ForwardLit).unwrap().clone();
        let generated = generated_depth_normals_pass(std::slice::from_ref(&forward)).unwrap();
        assert_eq!(generated.state.cull, forward.state.cull);
        assert!(generated.state.depth_write);
        // A declared pass is kept; a blended surface is not in the prepass.
        assert!(generated_depth_normals_pass(&[forward.clone(), generated]).is_none());
        let mut blended = forward;
        blended.state.blend = BlendMode::Alpha;
        assert!(generated_depth_normals_pass(&[blended]).is_none());
        let outline = ShaderAsset::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/shaders/outline/outline.shader.toml"),
        )
        .unwrap();
        assert!(
            outline.pass(LightMode::DepthNormals).is_none(),
            "no forward pass"
        );
    }

    #[test]
    fn unknown_builtin_lists_the_names() {
        match ShaderAsset::builtin("toon") {
            Err(ShaderError::Invalid { message, .. }) => {
                assert!(message.contains("lit"), "{message}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn load_missing_file_is_io() {
        assert!(matches!(
            ShaderAsset::load(Path::new("/nonexistent/x.shader.toml")),
            Err(ShaderError::Io { .. })
        ));
    }
}
