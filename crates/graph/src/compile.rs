//! Resolved graph to `penumbra_shader::ShaderAsset`: passes, render state, keyword
//! declarations; previews; checking every variant with the shader compiler.

use std::collections::BTreeSet;
use std::sync::Arc;

use penumbra_shader::{
    BlendMode, ColorMask, CullMode, DepthTest, KeywordDecls, LightMode, PassDesc, RenderQueue,
    RenderState, ShaderAsset, ShaderCompiler, ShaderError, VariantKey,
};

use crate::codegen::{generate_pass, GeneratedPass, PassKind, PreviewTarget};
use crate::error::{ErrorKind, GraphError, GraphErrors};
use crate::format::GraphKind;
use crate::preview::{add_properties, FoundConstant, PreviewConstants};
use crate::resolve::{Keyword, ResolvedGraph};

/// A compiled graph: the shader asset, plus what the asset type cannot hold yet.
#[derive(Debug, Clone)]
pub struct CompiledGraph {
    /// The shader (same type as a `.shader.toml` produces).
    pub asset: ShaderAsset,
    /// Keywords a material of this shader starts with enabled (boolean keywords with
    /// `"default": true`, each enum keyword's default entry). `ShaderAsset` has no field for
    /// this yet.
    pub default_keywords: Vec<String>,
    /// Things worth knowing that are not errors (a keyword no node uses, ...).
    pub warnings: Vec<String>,
    /// For a node preview: whether the node depends on geometry (position, normals, view
    /// direction, lighting), so an editor shows it on a sphere rather than a quad.
    pub preview_3d: bool,
    /// The resolved graph it came from.
    pub graph: Arc<ResolvedGraph>,
}

/// Options for [`compile_with`].
#[derive(Debug, Clone, Copy, Default)]
pub struct CompileOptions {
    /// Define `SHADERGRAPH_PREVIEW` in every pass (the main preview of an editor), so custom
    /// functions can use their preview code paths.
    pub preview: bool,
    /// Read the graph's node constants from the material block instead of writing them as
    /// literals (what [`compile_main_preview_uniforms`] returns with its layout).
    pub uniform_constants: bool,
}

/// What to preview.
#[derive(Debug, Clone, Copy)]
pub struct PreviewOptions<'a> {
    /// The node id.
    pub node: &'a str,
    /// The output port (default: the node's first output, as Shader Graph previews).
    pub port: Option<&'a str>,
    /// Keep a vector4's w in the output alpha (for exact readback); Shader Graph shows alpha 1.
    pub keep_alpha: bool,
}

/// The keyword sets a pass declares.
fn keyword_decls(
    g: &ResolvedGraph,
    shadows: bool,
    used: &BTreeSet<String>,
    defines: Vec<String>,
) -> KeywordDecls {
    let mut k = KeywordDecls {
        defines,
        ..Default::default()
    };
    if shadows {
        use penumbra_shader::keywords::{
            MAIN_LIGHT_SHADOWS, MAIN_LIGHT_SHADOWS_CASCADE, SHADOWS_SOFT,
        };
        k.multi_compile.push(vec![
            "_".into(),
            MAIN_LIGHT_SHADOWS.into(),
            MAIN_LIGHT_SHADOWS_CASCADE.into(),
        ]);
        k.multi_compile_fragment
            .push(vec!["_".into(), SHADOWS_SOFT.into()]);
    }
    for kw in &g.keywords {
        if !used.contains(&kw.reference) || kw.predefined {
            continue;
        }
        // A boolean is `_ REF` (shader_feature's single keyword gets its `_` from the
        // variant enumeration); an enum is its entries, one of which is always on.
        let set = if kw.is_enum() {
            kw.material_keywords()
        } else if kw.multi_compile {
            vec!["_".into(), kw.reference.clone()]
        } else {
            vec![kw.reference.clone()]
        };
        match (kw.multi_compile, kw.fragment) {
            (false, _) => k.shader_feature.push(set),
            (true, false) => k.multi_compile.push(set),
            (true, true) => k.multi_compile_fragment.push(set),
        }
    }
    // Unity's built-in Material Quality keyword, set by the pipeline from the scene.
    if used.contains(penumbra_shader::keywords::MATERIAL_QUALITY) {
        k.multi_compile.push(
            penumbra_shader::keywords::MATERIAL_QUALITY_KEYWORDS
                .iter()
                .map(|q| q.to_string())
                .collect(),
        );
    }
    k
}

/// The additional-light keywords a Lit graph's ForwardLit pass declares, as URP's Lit
/// shaders do: `multi_compile _ _CLUSTER_LIGHT_LOOP` (fragment_blinn_phong's clustered loop) and
/// `multi_compile_fragment _ _ADDITIONAL_LIGHT_SHADOWS`.
fn add_light_keywords(decls: &mut KeywordDecls) {
    use penumbra_shader::keywords::{
        ADDITIONAL_LIGHT_SHADOWS, CLUSTER_LIGHT_LOOP, SCREEN_SPACE_OCCLUSION,
    };
    decls
        .multi_compile
        .push(vec!["_".into(), CLUSTER_LIGHT_LOOP.into()]);
    decls
        .multi_compile_fragment
        .push(vec!["_".into(), ADDITIONAL_LIGHT_SHADOWS.into()]);
    // URP's Lit: `multi_compile_fragment _ _SCREEN_SPACE_OCCLUSION`.
    decls
        .multi_compile_fragment
        .push(vec!["_".into(), SCREEN_SPACE_OCCLUSION.into()]);
}

/// Unity's Blending Mode of a transparent surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SurfaceBlend {
    Alpha,
    Premultiply,
    Additive,
    Multiply,
}

/// A graph's Surface Type settings, resolved: what the forward pass blends, which of URP's
/// surface keywords it defines, and its queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Surface {
    /// `None` for an opaque surface.
    pub(crate) blend: Option<SurfaceBlend>,
    /// Preserve Specular Lighting (Lit only; alpha and additive blending).
    pub(crate) preserve_specular: bool,
}

impl Surface {
    /// URP's fixed-function blend for the mode (BaseShaderGUI's SetupMaterialBlendMode): with
    /// preserved specular, alpha and additive take colour as premultiplied (source factor One)
    /// and the shader multiplies only the diffuse part by alpha.
    pub(crate) fn blend_mode(self) -> BlendMode {
        match (self.blend, self.preserve_specular) {
            (None, _) => BlendMode::Off,
            (Some(SurfaceBlend::Alpha), false) => BlendMode::Alpha,
            (Some(SurfaceBlend::Alpha), true) | (Some(SurfaceBlend::Premultiply), _) => {
                BlendMode::Premultiplied
            }
            (Some(SurfaceBlend::Additive), false) => BlendMode::AlphaAdditive,
            (Some(SurfaceBlend::Additive), true) => BlendMode::Additive,
            (Some(SurfaceBlend::Multiply), _) => BlendMode::Multiply,
        }
    }

    /// Whether the shader multiplies (diffuse) colour by alpha: URP's `_ALPHAPREMULTIPLY_ON`.
    pub(crate) fn premultiplies(self) -> bool {
        self.blend_mode() == BlendMode::Premultiplied
            || (self.blend == Some(SurfaceBlend::Additive) && self.preserve_specular)
    }

    /// Whether colour is lerped towards white by alpha for multiply blending: URP's
    /// `_ALPHAMODULATE_ON`.
    pub(crate) fn modulates(self) -> bool {
        self.blend == Some(SurfaceBlend::Multiply)
    }

    /// URP's surface defines of the forward pass.
    fn defines(self) -> Vec<String> {
        let mut defines = Vec::new();
        if self.blend.is_some() {
            defines.push("_SURFACE_TYPE_TRANSPARENT".to_string());
        }
        if self.premultiplies() {
            defines.push("_ALPHAPREMULTIPLY_ON".to_string());
        }
        if self.modulates() {
            defines.push("_ALPHAMODULATE_ON".to_string());
        }
        defines
    }
}

/// A setting's value among `choices`, or an error naming the setting and the choices.
fn setting_choice<T: Copy>(
    g: &ResolvedGraph,
    errors: &mut Vec<GraphError>,
    key: &str,
    value: Option<&str>,
    choices: &[(&str, T)],
    default: T,
) -> T {
    let Some(value) = value else {
        return default;
    };
    if let Some((_, v)) = choices.iter().find(|(name, _)| *name == value) {
        return *v;
    }
    let list = choices
        .iter()
        .map(|(n, _)| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    errors.push(
        GraphError::new(
            ErrorKind::Invalid,
            &g.doc.path,
            format!("setting `{key}` is `{value}`; expected one of {list}"),
        )
        .at_port(key)
        .at(g.doc.locate(key, value)),
    );
    default
}

/// The graph's Surface Type, Blending Mode and Preserve Specular Lighting settings.
pub(crate) fn surface(g: &ResolvedGraph, errors: &mut Vec<GraphError>) -> Surface {
    let s = &g.doc.settings;
    let transparent = setting_choice(
        g,
        errors,
        "surface",
        s.surface.as_deref(),
        &[("opaque", false), ("transparent", true)],
        false,
    );
    let blend = setting_choice(
        g,
        errors,
        "blend",
        s.blend.as_deref(),
        &[
            ("alpha", SurfaceBlend::Alpha),
            ("premultiply", SurfaceBlend::Premultiply),
            ("additive", SurfaceBlend::Additive),
            ("multiply", SurfaceBlend::Multiply),
        ],
        SurfaceBlend::Alpha,
    );
    if !transparent && (s.blend.is_some() || s.preserve_specular.is_some()) {
        let key = if s.blend.is_some() {
            "blend"
        } else {
            "preserve_specular"
        };
        errors.push(
            GraphError::new(
                ErrorKind::Invalid,
                &g.doc.path,
                format!(
                    "setting `{key}` applies to transparent surfaces only; add \"surface\": \"transparent\" or remove `{key}`"
                ),
            )
            .at_port(key),
        );
    }
    let lit = g.doc.kind == GraphKind::Lit;
    let preserve_specular = lit
        && matches!(blend, SurfaceBlend::Alpha | SurfaceBlend::Additive)
        && s.preserve_specular.unwrap_or(true);
    Surface {
        blend: transparent.then_some(blend),
        preserve_specular,
    }
}

/// Unity's queue for the surface: Transparent, AlphaTest for clipped opaque, else Geometry.
fn surface_queue(g: &ResolvedGraph, surface: Surface) -> RenderQueue {
    if surface.blend.is_some() {
        RenderQueue::TRANSPARENT
    } else if g.doc.settings.alpha_clip.unwrap_or(false) {
        RenderQueue::ALPHA_TEST
    } else {
        RenderQueue::GEOMETRY
    }
}

/// Unity's Depth Test choices, in the `.shader.toml` spelling.
const DEPTH_TESTS: &[(&str, DepthTest)] = &[
    ("less_equal", DepthTest::LessEqual),
    ("less", DepthTest::Less),
    ("equal", DepthTest::Equal),
    ("always", DepthTest::Always),
    ("greater_equal", DepthTest::GreaterEqual),
    ("greater", DepthTest::Greater),
];

fn render_state(g: &ResolvedGraph, surface: Surface, errors: &mut Vec<GraphError>) -> RenderState {
    let s = &g.doc.settings;
    let cull = if s.two_sided.unwrap_or(false) {
        CullMode::Off
    } else {
        match s.cull.as_deref() {
            None | Some("back") => CullMode::Back,
            Some("front") => CullMode::Front,
            Some("off") => CullMode::Off,
            Some(other) => {
                errors.push(
                    GraphError::new(
                        ErrorKind::Invalid,
                        &g.doc.path,
                        format!("setting `cull` is `{other}`; expected `back`, `front` or `off`"),
                    )
                    .at_port("cull")
                    .at(g.doc.locate("cull", other)),
                );
                CullMode::Back
            }
        }
    };
    let depth_write = setting_choice(
        g,
        errors,
        "depth_write",
        s.depth_write.as_deref(),
        &[
            ("auto", surface.blend.is_none()),
            ("on", true),
            ("off", false),
        ],
        surface.blend.is_none(),
    );
    let depth_test = setting_choice(
        g,
        errors,
        "depth_test",
        s.depth_test.as_deref(),
        DEPTH_TESTS,
        DepthTest::LessEqual,
    );
    RenderState {
        cull,
        depth_write,
        depth_test,
        blend: surface.blend_mode(),
        ..Default::default()
    }
}

fn default_keywords(keywords: &[Keyword]) -> Vec<String> {
    keywords
        .iter()
        .filter(|k| !k.predefined)
        .filter_map(|k| {
            if k.is_enum() {
                k.entries.get(k.default_entry).map(|e| e.keyword.clone())
            } else {
                k.default.then(|| k.reference.clone())
            }
        })
        .collect()
}

fn pass_desc(
    name: &str,
    light_mode: LightMode,
    generated: GeneratedPass,
    state: RenderState,
    keywords: KeywordDecls,
) -> PassDesc {
    PassDesc {
        name: name.into(),
        light_mode,
        source_path: None,
        source: generated.source,
        vertex_entry: "vertex".into(),
        fragment_entry: generated.has_fragment.then(|| "fragment".to_string()),
        state,
        keywords,
    }
}

/// A pass over [`penumbra_shader::variant::MAX_VARIANTS_PER_PASS`] is an error at the graph's
/// `keywords`, before anything enumerates its variants.
fn check_variant_count(g: &ResolvedGraph, pass: &PassDesc, errors: &mut Vec<GraphError>) {
    if let Err(message) = penumbra_shader::variant::check_variant_count(pass) {
        errors.push(
            GraphError::new(
                ErrorKind::Invalid,
                &g.doc.path,
                format!("{message} (each boolean keyword a Keyword node uses doubles the count, each enum keyword multiplies it by its entry count)"),
            )
            .at(g
                .doc
                .text
                .find("\"keywords\"")
                .map(|o| crate::format::line_col(&g.doc.text, o))),
        );
    }
}

/// Compiles a lit or unlit graph to a shader asset.
pub fn compile_with(
    graph: &Arc<ResolvedGraph>,
    options: CompileOptions,
) -> Result<CompiledGraph, GraphErrors> {
    compile_passes(graph, options).map(|(compiled, _)| compiled)
}

/// The main preview with the graph's node constants as fields of the material block, as
/// [`compile_preview_uniforms`] does for a node: every pass reads a constant from the same
/// field, so a changed constant is a buffer write, not a new shader or pipeline.
pub fn compile_main_preview_uniforms(
    graph: &Arc<ResolvedGraph>,
) -> Result<UniformPreview, GraphErrors> {
    let options = CompileOptions {
        preview: true,
        uniform_constants: true,
    };
    let (mut compiled, found) = compile_passes(graph, options)?;
    let constants = add_properties(&mut compiled.asset, found);
    Ok(UniformPreview {
        compiled,
        constants,
    })
}

fn compile_passes(
    graph: &Arc<ResolvedGraph>,
    options: CompileOptions,
) -> Result<(CompiledGraph, Vec<FoundConstant>), GraphErrors> {
    let g = graph.as_ref();
    // The constants found by the passes so far (uniform constants only).
    let mut found = options.uniform_constants.then(Vec::new);
    let mut errors = Vec::new();
    if g.doc.kind == GraphKind::SubGraph {
        return Err(GraphError::new(
            ErrorKind::Invalid,
            &g.doc.path,
            "a sub graph is not a shader on its own; use it from a graph's SubGraph node (or preview its nodes with compile_preview)",
        )
        .into());
    }
    if g.doc.kind == GraphKind::FullScreen {
        return compile_full_screen(graph, options);
    }
    let settings = &g.doc.settings;
    let surface = surface(g, &mut errors);
    let state = render_state(g, surface, &mut errors);
    let lit = g.doc.kind == GraphKind::Lit;
    let receive = settings.receive_shadows.unwrap_or(lit);
    // A transparent surface casts an opaque shadow, so it casts only when asked.
    let cast = settings.cast_shadows.unwrap_or(surface.blend.is_none());
    let mut passes = Vec::new();
    let mut used_anywhere = BTreeSet::new();
    let preview_define = || {
        if options.preview {
            vec!["SHADERGRAPH_PREVIEW".to_string()]
        } else {
            Vec::new()
        }
    };
    let forward_kind = if lit {
        PassKind::ForwardLit
    } else {
        PassKind::Unlit
    };
    if let Some(mut p) = generate_pass(g, forward_kind, None, found.take(), &mut errors) {
        if options.uniform_constants {
            found = Some(std::mem::take(&mut p.constants));
        }
        used_anywhere.extend(p.keywords_used.iter().cloned());
        let mut defines = preview_define();
        if p.specular {
            defines.push("_SPECULAR_COLOR".into());
        }
        if p.specular_setup {
            defines.push("_SPECULAR_SETUP".into());
        }
        defines.extend(surface.defines());
        let mut decls = keyword_decls(g, receive, &p.keywords_used, defines);
        if lit {
            add_light_keywords(&mut decls);
        }
        let (name, mode) = if lit {
            ("ForwardLit", LightMode::ForwardLit)
        } else {
            ("Unlit", LightMode::Unlit)
        };
        passes.push(pass_desc(name, mode, p, state, decls));
    }
    if cast {
        let seed = options
            .uniform_constants
            .then(|| found.take().unwrap_or_default());
        if let Some(mut p) = generate_pass(g, PassKind::ShadowCaster, None, seed, &mut errors) {
            if options.uniform_constants {
                found = Some(std::mem::take(&mut p.constants));
            }
            used_anywhere.extend(p.keywords_used.iter().cloned());
            let decls = keyword_decls(g, false, &p.keywords_used, preview_define());
            // Casters write depth whatever the surface: the shadow map is depth only.
            let caster_state = RenderState {
                color_mask: ColorMask::NONE,
                depth_write: true,
                blend: BlendMode::Off,
                ..state
            };
            passes.push(pass_desc(
                "ShadowCaster",
                LightMode::ShadowCaster,
                p,
                caster_state,
                decls,
            ));
        }
    }
    // URP's DepthNormals prepass, for every opaque surface (transparents are not in it);
    // previews draw no prepass.
    if surface.blend.is_none() && !options.preview {
        let seed = options
            .uniform_constants
            .then(|| found.take().unwrap_or_default());
        if let Some(mut p) = generate_pass(g, PassKind::DepthNormals, None, seed, &mut errors) {
            if options.uniform_constants {
                found = Some(std::mem::take(&mut p.constants));
            }
            used_anywhere.extend(p.keywords_used.iter().cloned());
            let decls = keyword_decls(g, false, &p.keywords_used, Vec::new());
            let normals_state = RenderState {
                color_mask: ColorMask::ALL,
                depth_write: true,
                blend: BlendMode::Off,
                ..state
            };
            passes.push(pass_desc(
                "DepthNormals",
                LightMode::DepthNormals,
                p,
                normals_state,
                decls,
            ));
        }
    }
    for pass in &passes {
        check_variant_count(g, pass, &mut errors);
    }
    if !errors.is_empty() {
        return Err(GraphErrors(errors));
    }
    let warnings = unused_keyword_warnings(g, &used_anywhere);
    let compiled = CompiledGraph {
        asset: ShaderAsset {
            name: g.doc.name.clone(),
            source: Some(g.doc.path.clone()),
            properties: g.properties.clone(),
            passes,
            queue: surface_queue(g, surface),
        },
        default_keywords: default_keywords(&g.keywords),
        warnings,
        preview_3d: true,
        graph: graph.clone(),
    };
    Ok((compiled, found.unwrap_or_default()))
}

/// A warning for each declared keyword that no pass uses.
fn unused_keyword_warnings(g: &ResolvedGraph, used: &BTreeSet<String>) -> Vec<String> {
    g.keywords
        .iter()
        .filter(|k| !k.predefined && !used.contains(&k.reference))
        .map(|k| {
            format!(
                "{}: keyword `{}` is declared but no Keyword node reaches an output, so no pass declares it",
                g.doc.path.display(),
                k.reference
            )
        })
        .collect()
}

/// A full-screen graph (Unity's Fullscreen target): one `FullScreen` pass, the screen
/// triangle with the graph's Blend Mode (`blend`: `off` default, `alpha`, `premultiply`,
/// `additive`, `multiply`), Depth Test (`depth_test`, default `always`) and Depth Write
/// (`depth_write`, default off). The surface settings of lit and unlit graphs are refused.
fn compile_full_screen(
    graph: &Arc<ResolvedGraph>,
    options: CompileOptions,
) -> Result<(CompiledGraph, Vec<FoundConstant>), GraphErrors> {
    let g = graph.as_ref();
    let s = &g.doc.settings;
    let mut errors = Vec::new();
    let surface_settings = [
        ("cull", s.cull.is_some()),
        ("two_sided", s.two_sided.is_some()),
        ("alpha_clip", s.alpha_clip.is_some()),
        ("cast_shadows", s.cast_shadows.is_some()),
        ("receive_shadows", s.receive_shadows.is_some()),
        ("surface", s.surface.is_some()),
        ("preserve_specular", s.preserve_specular.is_some()),
        ("fragment_normal_space", s.fragment_normal_space.is_some()),
        ("workflow", s.workflow.is_some()),
    ];
    for (key, _) in surface_settings.iter().filter(|(_, set)| *set) {
        errors.push(
            GraphError::new(
                ErrorKind::Invalid,
                &g.doc.path,
                format!(
                    "setting `{key}` does not apply to a full-screen graph (it draws one screen-covering triangle, not a surface); remove it (full-screen settings: blend, depth_test, depth_write)"
                ),
            )
            .at_port(*key),
        );
    }
    let blend = setting_choice(
        g,
        &mut errors,
        "blend",
        s.blend.as_deref(),
        &[
            ("off", BlendMode::Off),
            ("alpha", BlendMode::Alpha),
            ("premultiply", BlendMode::Premultiplied),
            ("additive", BlendMode::Additive),
            ("multiply", BlendMode::Multiply),
        ],
        BlendMode::Off,
    );
    let depth_write = setting_choice(
        g,
        &mut errors,
        "depth_write",
        s.depth_write.as_deref(),
        &[("auto", false), ("on", true), ("off", false)],
        false,
    );
    let depth_test = setting_choice(
        g,
        &mut errors,
        "depth_test",
        s.depth_test.as_deref(),
        DEPTH_TESTS,
        DepthTest::Always,
    );
    let state = RenderState {
        blend,
        depth_write,
        depth_test,
        ..RenderState::full_screen()
    };
    let mut passes = Vec::new();
    let mut used = BTreeSet::new();
    let mut found = Vec::new();
    let seed = options.uniform_constants.then(Vec::new);
    if let Some(mut p) = generate_pass(g, PassKind::FullScreen, None, seed, &mut errors) {
        found = std::mem::take(&mut p.constants);
        used.extend(p.keywords_used.iter().cloned());
        let defines = if options.preview {
            vec!["SHADERGRAPH_PREVIEW".to_string()]
        } else {
            Vec::new()
        };
        let decls = keyword_decls(g, false, &p.keywords_used, defines);
        passes.push(pass_desc(
            "FullScreen",
            LightMode::FullScreen,
            p,
            state,
            decls,
        ));
    }
    for pass in &passes {
        check_variant_count(g, pass, &mut errors);
    }
    if !errors.is_empty() {
        return Err(GraphErrors(errors));
    }
    let compiled = CompiledGraph {
        asset: ShaderAsset {
            name: g.doc.name.clone(),
            source: Some(g.doc.path.clone()),
            properties: g.properties.clone(),
            passes,
            queue: RenderQueue::GEOMETRY,
        },
        default_keywords: default_keywords(&g.keywords),
        warnings: unused_keyword_warnings(g, &used),
        preview_3d: false,
        graph: graph.clone(),
    };
    Ok((compiled, found))
}

/// Compiles a node preview: one `Unlit` pass named `Preview` whose fragment outputs the node's
/// value as Shader Graph's preview colour (float grey, vector2 red-green, vector3/4 colour with
/// alpha 1 unless `keep_alpha`, boolean black/white, a texture sampled at UV0), with
/// `SHADERGRAPH_PREVIEW` defined. Works for nodes of sub graphs too (their inputs take their
/// defaults).
pub fn compile_preview_with(
    graph: &Arc<ResolvedGraph>,
    options: PreviewOptions<'_>,
) -> Result<CompiledGraph, GraphErrors> {
    preview(graph, options, false).map(|(compiled, _)| compiled)
}

/// A node preview whose shader reads the node constants from a uniform block.
#[derive(Debug, Clone)]
pub struct UniformPreview {
    /// The preview shader: as [`compile_preview_with`]'s, with each unconnected input constant
    /// of the nodes it depends on read from a material property (appended to the graph's
    /// properties, the current value as its default) instead of written as a literal.
    pub compiled: CompiledGraph,
    /// Where each constant lives in the material's uniform block, and packing.
    pub constants: PreviewConstants,
}

/// Compiles a node preview as [`compile_preview_with`] does, with the constants of every node
/// the previewed node depends on as fields of the material block ([`crate::preview`]): the
/// WGSL is the same whatever their values, so a changed constant needs
/// [`PreviewConstants::pack`] and a buffer write, not a new shader or pipeline.
pub fn compile_preview_uniforms(
    graph: &Arc<ResolvedGraph>,
    options: PreviewOptions<'_>,
) -> Result<UniformPreview, GraphErrors> {
    let (mut compiled, found) = preview(graph, options, true)?;
    let constants = add_properties(&mut compiled.asset, found);
    Ok(UniformPreview {
        compiled,
        constants,
    })
}

fn preview(
    graph: &Arc<ResolvedGraph>,
    options: PreviewOptions<'_>,
    uniform_constants: bool,
) -> Result<(CompiledGraph, Vec<FoundConstant>), GraphErrors> {
    let g = graph.as_ref();
    let err = |m: String| -> GraphErrors {
        GraphError::new(ErrorKind::Invalid, &g.doc.path, m)
            .at_node(options.node)
            .into()
    };
    let n = g
        .node(options.node)
        .ok_or_else(|| err(format!("there is no node `{}` to preview", options.node)))?;
    let node = &g.nodes[n];
    let spec = node.spec.as_ref().filter(|_| node.typed).ok_or_else(|| {
        err(format!(
            "node `{}` has errors; fix them to preview it",
            node.id
        ))
    })?;
    let port = match options.port {
        None => 0,
        Some(p) => spec
            .output(p)
            .ok_or_else(|| err(format!("node `{}` has no output `{p}`", node.id)))?,
    };
    if spec.outputs.is_empty() {
        return Err(err(format!("node `{}` has no outputs to preview", node.id)));
    }
    let name = format!("{} / {} preview", g.doc.name, node.id);
    preview_pass(
        graph,
        PreviewTarget {
            outputs: vec![(n, port)],
            columns: 0,
            keep_alpha: options.keep_alpha,
            uniform_constants,
        },
        name,
        &node.id,
    )
}

/// Compiles a grid of previews into one `Preview` pass: cell `i` of `outputs` (node id, output
/// port) fills pixel (i % columns, i / columns) of a `columns` x `columns` image of the preview
/// quad (cells past the list are transparent black). Tests use it to check many node outputs
/// with one pipeline and one render; the colours follow [`compile_preview_with`] (with
/// `keep_alpha`).
pub fn compile_preview_grid(
    graph: &Arc<ResolvedGraph>,
    outputs: &[(&str, &str)],
    columns: u32,
    keep_alpha: bool,
) -> Result<CompiledGraph, GraphErrors> {
    let g = graph.as_ref();
    let err = |node: &str, m: String| -> GraphErrors {
        GraphError::new(ErrorKind::Invalid, &g.doc.path, m)
            .at_node(node)
            .into()
    };
    if columns == 0 || outputs.len() > (columns * columns) as usize {
        return Err(err(
            "",
            format!(
                "a preview grid of {columns} x {columns} cells cannot hold {} outputs",
                outputs.len()
            ),
        ));
    }
    let mut targets = Vec::new();
    for &(id, port) in outputs {
        let n = g
            .node(id)
            .ok_or_else(|| err(id, format!("there is no node `{id}` to preview")))?;
        let node = &g.nodes[n];
        let spec = node.spec.as_ref().filter(|_| node.typed).ok_or_else(|| {
            err(
                id,
                format!("node `{id}` has errors; fix them to preview it"),
            )
        })?;
        let p = spec
            .output(port)
            .ok_or_else(|| err(id, format!("node `{id}` has no output `{port}`")))?;
        targets.push((n, p));
    }
    let name = format!("{} / preview grid", g.doc.name);
    let first = outputs.first().map(|o| o.0).unwrap_or("");
    preview_pass(
        graph,
        PreviewTarget {
            outputs: targets,
            columns,
            keep_alpha,
            uniform_constants: false,
        },
        name,
        first,
    )
    .map(|(compiled, _)| compiled)
}

fn preview_pass(
    graph: &Arc<ResolvedGraph>,
    target: PreviewTarget,
    name: String,
    node_id: &str,
) -> Result<(CompiledGraph, Vec<FoundConstant>), GraphErrors> {
    let g = graph.as_ref();
    let err = |m: String| -> GraphErrors {
        GraphError::new(ErrorKind::Invalid, &g.doc.path, m)
            .at_node(node_id)
            .into()
    };
    let mut errors = Vec::new();
    let uniforms = target.uniform_constants.then(Vec::new);
    let Some(mut p) = generate_pass(g, PassKind::Preview, Some(target), uniforms, &mut errors)
    else {
        return Err(GraphErrors(errors));
    };
    if !errors.is_empty() {
        return Err(GraphErrors(errors));
    }
    // Sub-graph inputs become private variables holding their defaults.
    if g.doc.kind == GraphKind::SubGraph {
        let mut decls = String::from("// Sub-graph inputs at their defaults (preview).\n");
        for input in &g.sub_inputs {
            match input.default {
                Some(v) => decls.push_str(&format!(
                    "var<private> {}: {} = {};\n",
                    input.param,
                    input.ty.wgsl(),
                    v.wgsl()
                )),
                None if p.source.contains(&input.param) => {
                    return Err(err(format!(
                        "node `{node_id}` reads sub-graph input `{}`, a {}, which has no default to preview with; preview it from a graph that uses the sub graph",
                        input.name, input.ty
                    )))
                }
                None => {}
            }
        }
        let at = p.source.find("// Vertex to fragment").unwrap_or(0);
        p.source.insert_str(at, &format!("{decls}\n"));
    }
    let lit = g.doc.kind == GraphKind::Lit;
    let receive = g.doc.settings.receive_shadows.unwrap_or(lit);
    let used = p.keywords_used.clone();
    let decls = keyword_decls(g, receive, &used, vec!["SHADERGRAPH_PREVIEW".into()]);
    // Node previews are opaque whatever the surface, as Shader Graph's.
    let opaque = Surface {
        blend: None,
        preserve_specular: false,
    };
    let mut state = render_state(g, opaque, &mut errors);
    state.cull = CullMode::Back;
    state.depth_write = true;
    // 3D when the node reads geometry or lights.
    let fields_3d = p.source.contains("IN.position")
        || p.source.contains("IN.normal")
        || p.source.contains("IN.tangent")
        || p.source.contains("IN.bitangent")
        || p.source.contains("IN.view_dir")
        || p.source.contains("get_main_light");
    let found = std::mem::take(&mut p.constants);
    let pass = pass_desc("Preview", LightMode::Unlit, p, state, decls);
    let mut too_many = Vec::new();
    check_variant_count(g, &pass, &mut too_many);
    if !too_many.is_empty() {
        return Err(GraphErrors(too_many));
    }
    let mut properties = g.properties.clone();
    if g.doc.kind == GraphKind::SubGraph {
        properties.retain(|p| matches!(p.kind, penumbra_shader::PropertyKind::Sampler { .. }));
    }
    let compiled = CompiledGraph {
        asset: ShaderAsset {
            name,
            source: Some(g.doc.path.clone()),
            properties,
            passes: vec![pass],
            queue: RenderQueue::GEOMETRY,
        },
        default_keywords: default_keywords(&g.keywords),
        warnings: Vec::new(),
        preview_3d: fields_3d,
        graph: graph.clone(),
    };
    Ok((compiled, found))
}

/// The report of [`check`].
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// (pass name, number of declared variants), every variant compiled and validated.
    pub passes: Vec<(String, usize)>,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// The node whose code is at `line` (1-based) of a generated pass source: the nearest
/// `// node` comment (or custom-function header) above it.
pub fn node_at_line(source: &str, line: usize) -> Option<String> {
    let lines: Vec<&str> = source.lines().collect();
    let end = line.min(lines.len());
    for l in lines[..end].iter().rev() {
        let t = l.trim_start();
        let tail = t
            .strip_prefix("// node `")
            .or_else(|| {
                t.strip_prefix("// ---- custom function file ")
                    .and_then(|r| r.split("(used by node `").nth(1))
            })
            .or_else(|| {
                t.strip_prefix("// ---- inline custom function ")
                    .and_then(|r| r.split("(node `").nth(1))
            });
        if let Some(tail) = tail {
            return tail.split('`').next().map(str::to_string);
        }
        if t.starts_with("// ----")
            || t.starts_with("@vertex")
            || t.starts_with("@fragment")
            || t.starts_with("fn surface_description")
            || t.starts_with("fn vertex_description")
        {
            return None;
        }
    }
    None
}

/// Converts a shader-compiler error for a generated pass into a graph error naming the node.
pub fn wgsl_error(compiled: &CompiledGraph, pass: &PassDesc, e: ShaderError) -> GraphError {
    let g = &compiled.graph;
    match e {
        ShaderError::Wgsl {
            file,
            location,
            pass: pass_name,
            keywords,
            message,
        } => {
            let generated = file.contains("(generated WGSL)");
            let node = location
                .filter(|_| generated)
                .and_then(|(l, _)| node_at_line(&pass.source, l));
            let place = match location {
                Some((l, c)) if generated => format!(" (generated line {l}:{c}; `penumbra graph compile --pass {pass_name}` prints it)"),
                Some((l, c)) => format!(" ({file}:{l}:{c})"),
                None => String::new(),
            };
            let mut err = GraphError::new(
                ErrorKind::Wgsl,
                &g.doc.path,
                format!(
                    "the WGSL of pass `{pass_name}` with keywords [{keywords}] does not compile: {message}{place}"
                ),
            );
            if let Some(n) = node {
                err.location = g.doc.node_location(&n);
                err.node = Some(n);
            }
            err
        }
        other => GraphError::new(ErrorKind::Wgsl, &g.doc.path, other.to_string()),
    }
}

/// Compiles and validates every declared variant of every pass (what `penumbra graph check`
/// does), reporting all failures.
pub fn check(
    compiled: &CompiledGraph,
    compiler: &mut ShaderCompiler,
) -> Result<CheckReport, GraphErrors> {
    let mut errors = Vec::new();
    let mut passes = Vec::new();
    for pass in &compiled.asset.passes {
        let variants = pass.declared_variants();
        for key in &variants {
            if let Err(e) = compiler.compile(&compiled.asset, pass, key, &[]) {
                errors.push(wgsl_error(compiled, pass, e));
            }
        }
        passes.push((pass.name.clone(), variants.len()));
    }
    if errors.is_empty() {
        Ok(CheckReport {
            passes,
            warnings: compiled.warnings.clone(),
        })
    } else {
        Err(GraphErrors(errors))
    }
}

/// Compiles one variant (selected from `enabled` keywords) of a pass and returns its naga
/// module, for export.
pub fn compile_variant(
    compiled: &CompiledGraph,
    pass: &PassDesc,
    enabled: &BTreeSet<String>,
    compiler: &mut ShaderCompiler,
) -> Result<(VariantKey, penumbra_shader::CompiledVariant), GraphError> {
    let key = pass.select_variant(enabled);
    compiler
        .compile(&compiled.asset, pass, &key, &[])
        .map(|v| (key, v))
        .map_err(|e| wgsl_error(compiled, pass, e))
}
