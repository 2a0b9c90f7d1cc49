//! The `.shader.toml` parser: serde structs that mirror the file (unknown keys rejected), then
//! validation into the public asset model. Every error names the file, the 1-based
//! line:column of the offending value and the fix (docs/shader-format.md is the reference).

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::asset::{
    BlendMode, ColorMask, CullMode, DepthTest, KeywordDecls, LightMode, PassDesc, PropertyDesc,
    PropertyKind, RenderQueue, RenderState, SamplerFilter, SamplerWrap, ShaderAsset,
    TextureDefault,
};
use crate::error::ShaderError;
use crate::variant::{check_variant_count, is_valid_keyword, RESERVED_DEFINES};

/// Reads the WGSL file a pass names (disk for files, embedded text for built-ins).
pub(crate) type WgslReader<'a> = dyn FnMut(&Path) -> Result<String, ShaderError> + 'a;

/// Whether a texture default's image file exists (the file system, or in-memory files).
pub(crate) type FileExists<'a> = dyn Fn(&Path) -> bool + 'a;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShader {
    name: Option<Spanned<String>>,
    #[serde(default)]
    properties: Vec<RawProperty>,
    #[serde(default)]
    passes: Vec<RawPass>,
    queue: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProperty {
    name: Spanned<String>,
    reference: Spanned<String>,
    #[serde(rename = "type")]
    kind: Spanned<String>,
    hdr: Option<Spanned<bool>>,
    default: Option<Spanned<toml::Value>>,
    range: Option<Spanned<Vec<f32>>>,
    slider: Option<Spanned<bool>>,
    srgb: Option<Spanned<bool>>,
    filter: Option<Spanned<String>>,
    wrap: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPass {
    name: Spanned<String>,
    light_mode: Spanned<String>,
    source: Spanned<String>,
    vertex: Option<Spanned<String>>,
    fragment: Option<Spanned<String>>,
    cull: Option<Spanned<String>>,
    depth_write: Option<bool>,
    depth_test: Option<Spanned<String>>,
    color_mask: Option<Spanned<String>>,
    blend: Option<Spanned<String>>,
    // Sets are read as plain values so a flat `["_", "_A"]` gets a targeted fix instead of
    // serde's "expected a sequence".
    #[serde(default)]
    multi_compile: Vec<Spanned<toml::Value>>,
    #[serde(default)]
    multi_compile_fragment: Vec<Spanned<toml::Value>>,
    #[serde(default)]
    shader_feature: Vec<Spanned<toml::Value>>,
    #[serde(default)]
    defines: Vec<Spanned<String>>,
}

/// The file being parsed, for error locations.
struct Ctx<'a> {
    text: &'a str,
    path: &'a Path,
    is_file: &'a FileExists<'a>,
}

impl Ctx<'_> {
    fn err(&self, span: Option<Range<usize>>, message: impl Into<String>) -> ShaderError {
        ShaderError::Invalid {
            path: self.path.to_path_buf(),
            location: span.map(|s| line_col(self.text, s.start)),
            message: message.into(),
        }
    }

    fn err_at<T>(&self, value: &Spanned<T>, message: impl Into<String>) -> ShaderError {
        self.err(Some(value.span()), message)
    }

    fn line_of(&self, span: &Range<usize>) -> usize {
        line_col(self.text, span.start).0
    }
}

/// 1-based line and column (in characters) of a byte offset in `text`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    (line, before[line_start..].chars().count() + 1)
}

/// Parses and validates shader TOML. `path` names the file in errors; `dir` anchors the
/// relative WGSL and texture paths; `read_wgsl` reads a pass's source and `is_file` tells whether
/// a texture default's image exists. `source` of the result is left `None` for the caller to set.
pub(crate) fn parse_shader(
    text: &str,
    path: &Path,
    dir: &Path,
    read_wgsl: &mut WgslReader<'_>,
    is_file: &FileExists<'_>,
) -> Result<ShaderAsset, ShaderError> {
    let ctx = Ctx {
        text,
        path,
        is_file,
    };
    let raw: RawShader = toml::from_str(text).map_err(|e| ctx.err(e.span(), toml_message(&e)))?;

    let name = match &raw.name {
        Some(name) if name.get_ref().trim().is_empty() => {
            return Err(ctx.err_at(
                name,
                "`name` is empty; give the shader a name, e.g. name = \"MyLit\"",
            ));
        }
        Some(name) => name.get_ref().clone(),
        None => default_name(path),
    };

    let mut properties = Vec::with_capacity(raw.properties.len());
    let mut first_use: HashMap<String, Range<usize>> = HashMap::new();
    for raw_property in raw.properties {
        let property = parse_property(&ctx, dir, raw_property, &mut first_use)?;
        properties.push(property);
    }
    check_sampler_names(&ctx, &properties, &first_use)?;

    if raw.passes.is_empty() {
        return Err(ctx.err(
            None,
            "the shader has no passes; add at least one [[passes]] table with name, light_mode and \
             source (see docs/shader-format.md)",
        ));
    }
    let mut passes: Vec<PassDesc> = Vec::with_capacity(raw.passes.len());
    let mut pass_spans: Vec<(Range<usize>, Range<usize>)> = Vec::new();
    for raw_pass in raw.passes {
        let name_span = raw_pass.name.span();
        let mode_span = raw_pass.light_mode.span();
        let pass = parse_pass(&ctx, dir, raw_pass, read_wgsl)?;
        if let Some(i) = passes.iter().position(|p| p.name == pass.name) {
            return Err(ctx.err(
                Some(name_span),
                format!(
                    "two passes are named `{}` (the first at line {}); give each pass its own name",
                    pass.name,
                    ctx.line_of(&pass_spans[i].0)
                ),
            ));
        }
        if let Some(i) = passes.iter().position(|p| p.light_mode == pass.light_mode) {
            return Err(ctx.err(
                Some(mode_span),
                format!(
                    "passes `{}` and `{}` both have light_mode `{}` (the first at line {}); the \
                     renderer draws only one pass per light mode, so remove one or change its light_mode",
                    passes[i].name,
                    pass.name,
                    pass.light_mode.as_str(),
                    ctx.line_of(&pass_spans[i].1)
                ),
            ));
        }
        pass_spans.push((name_span, mode_span));
        passes.push(pass);
    }
    // Every opaque object writes the DepthNormals prepass (docs/shader-format.md).
    if let Some(pass) = crate::asset::generated_depth_normals_pass(&passes) {
        if passes.iter().any(|p| p.name == pass.name) {
            return Err(ctx.err(
                None,
                "a pass is named `DepthNormals` but its light_mode is not DepthNormals; Penumbra                  generates a pass of that name for the prepass, so rename the pass or give it                  light_mode = \"DepthNormals\"",
            ));
        }
        passes.push(pass);
    }

    let queue = match &raw.queue {
        None => RenderQueue::default(),
        Some(value) => {
            let parsed = match value.get_ref() {
                toml::Value::String(text) => RenderQueue::parse(text),
                toml::Value::Integer(n) => i32::try_from(*n)
                    .map_err(|_| format!("queue {n} is outside 0 to 5000"))
                    .and_then(|n| RenderQueue::parse(&n.to_string())),
                other => Err(format!(
                    "`queue` must be a queue name such as \"transparent\" or a number, not {}",
                    other.type_str()
                )),
            };
            parsed.map_err(|message| ctx.err_at(value, message))?
        }
    };

    Ok(ShaderAsset {
        name,
        source: None,
        properties,
        passes,
        queue,
    })
}

/// The file name without `.shader.toml` (or its last extension).
fn default_name(path: &Path) -> String {
    let file = path
        .file_name()
        .and_then(|f| f.to_str())
        .unwrap_or("shader");
    file.strip_suffix(".shader.toml")
        .map(str::to_string)
        .or_else(|| {
            path.file_stem()
                .and_then(|s| s.to_str())
                .map(str::to_string)
        })
        .unwrap_or_else(|| "shader".to_string())
}

/// toml/serde's message plus a fix for the common cases.
fn toml_message(e: &toml::de::Error) -> String {
    let message = e.message().trim_end();
    let hint = if message.starts_with("unknown field") {
        "Remove the key or correct its spelling (docs/shader-format.md lists every key)."
    } else if message.starts_with("missing field") {
        "Add the key (docs/shader-format.md shows a complete example)."
    } else if message.starts_with("invalid type") {
        "Use the value type docs/shader-format.md gives for this key."
    } else {
        "Fix the TOML syntax here (docs/shader-format.md shows a complete example)."
    };
    format!("{message}. {hint}")
}

/// WGSL reserved words and predeclared names a property or entry point must not shadow, plus the
/// names the generated material block itself uses.
const RESERVED_IDENTIFIERS: &[&str] = &[
    "alias",
    "break",
    "case",
    "const",
    "const_assert",
    "continue",
    "continuing",
    "default",
    "diagnostic",
    "discard",
    "else",
    "enable",
    "false",
    "fn",
    "for",
    "if",
    "let",
    "loop",
    "override",
    "requires",
    "return",
    "struct",
    "switch",
    "true",
    "var",
    "while",
    "bool",
    "f16",
    "f32",
    "i32",
    "u32",
    "vec2",
    "vec3",
    "vec4",
    "mat2x2",
    "mat3x3",
    "mat4x4",
    "array",
    "atomic",
    "sampler",
    "sampler_comparison",
    "texture_2d",
    "ptr",
    "material",
    "MaterialProperties",
    "frame",
    "object",
];

/// Whether `name` is a WGSL identifier we can declare (not `_`, no `__` prefix, not reserved).
fn is_wgsl_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    let first_ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_');
    first_ok
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name != "_"
        && !name.starts_with("__")
        && !RESERVED_IDENTIFIERS.contains(&name)
}

/// Parses one of a fixed set of words, listing the valid ones (and a near miss) on error.
fn choice<T: Copy>(
    ctx: &Ctx<'_>,
    key: &str,
    value: &Spanned<String>,
    choices: &[(&str, T)],
) -> Result<T, ShaderError> {
    let text = value.get_ref();
    if let Some((_, v)) = choices.iter().find(|(name, _)| name == text) {
        return Ok(*v);
    }
    let normalized = text.to_ascii_lowercase().replace(['-', ' '], "_");
    let near = choices
        .iter()
        .find(|(name, _)| name.to_ascii_lowercase() == normalized);
    let list = choices
        .iter()
        .map(|(n, _)| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let suggestion = near
        .map(|(n, _)| format!(" Did you mean `{n}`?"))
        .unwrap_or_default();
    Err(ctx.err_at(
        value,
        format!("unknown {key} `{text}`; expected one of {list}.{suggestion}"),
    ))
}

fn number(value: &toml::Value) -> Option<f32> {
    match value {
        toml::Value::Integer(i) => Some(*i as f32),
        toml::Value::Float(f) => Some(*f as f32),
        _ => None,
    }
}

fn numbers(value: &toml::Value) -> Option<Vec<f32>> {
    value.as_array()?.iter().map(number).collect()
}

const PROPERTY_TYPES: &[(&str, u8)] = &[
    ("color", 0),
    ("float", 1),
    ("vector2", 2),
    ("vector3", 3),
    ("vector4", 4),
    ("texture2d", 5),
    ("sampler", 6),
];

fn parse_property(
    ctx: &Ctx<'_>,
    dir: &Path,
    p: RawProperty,
    first_use: &mut HashMap<String, Range<usize>>,
) -> Result<PropertyDesc, ShaderError> {
    let reference = p.reference.get_ref().clone();
    if !is_wgsl_identifier(&reference) {
        return Err(ctx.err_at(
            &p.reference,
            format!(
                "property reference `{reference}` is not a usable WGSL identifier; use letters, digits \
                 and underscores, not starting with a digit or `__` and not a WGSL keyword or one of \
                 `material`, `MaterialProperties`, `frame`, `object` (Unity style: `_ColorTint`)"
            ),
        ));
    }
    if let Some(first) = first_use.get(&reference) {
        return Err(ctx.err_at(
            &p.reference,
            format!(
                "duplicate property reference `{reference}` (first declared at line {}); each property \
                 needs its own reference",
                ctx.line_of(first)
            ),
        ));
    }
    first_use.insert(reference.clone(), p.reference.span());
    let type_code = choice(ctx, "property type", &p.kind, PROPERTY_TYPES)?;
    let type_name = p.kind.get_ref().as_str();

    // Keys that only make sense for some types: reject them elsewhere rather than ignore them.
    let only =
        |present: Option<Range<usize>>, key: &str, allowed: &[u8], for_types: &str| match present {
            Some(span) if !allowed.contains(&type_code) => Err(ctx.err(
                Some(span),
                format!(
                    "`{key}` applies only to {for_types} properties, not `{type_name}`; remove it"
                ),
            )),
            _ => Ok(()),
        };
    only(p.hdr.as_ref().map(Spanned::span), "hdr", &[0], "color")?;
    only(p.range.as_ref().map(Spanned::span), "range", &[1], "float")?;
    only(
        p.slider.as_ref().map(Spanned::span),
        "slider",
        &[1],
        "float",
    )?;
    only(
        p.srgb.as_ref().map(Spanned::span),
        "srgb",
        &[5],
        "texture2d",
    )?;
    only(
        p.filter.as_ref().map(Spanned::span),
        "filter",
        &[6],
        "sampler",
    )?;
    only(p.wrap.as_ref().map(Spanned::span), "wrap", &[6], "sampler")?;
    only(
        p.default.as_ref().map(Spanned::span),
        "default",
        &[0, 1, 2, 3, 4, 5],
        "value and texture2d",
    )?;

    let kind = match type_code {
        0 => {
            let hdr = p.hdr.as_ref().map(|h| *h.get_ref()).unwrap_or(false);
            let default = match &p.default {
                None => [1.0; 4],
                Some(d) => {
                    let v = numbers(d.get_ref()).filter(|v| v.len() == 3 || v.len() == 4).ok_or_else(|| {
                        ctx.err_at(d, "a color default is 3 or 4 numbers (linear RGB[A]), e.g. default = [1, 1, 1, 1]")
                    })?;
                    if !hdr && v.iter().any(|c| *c > 1.0) {
                        return Err(ctx.err_at(
                            d,
                            "a color default above 1 needs `hdr = true`; lower the value or mark the color HDR",
                        ));
                    }
                    if v.iter().any(|c| *c < 0.0 || !c.is_finite()) {
                        return Err(
                            ctx.err_at(d, "color components must be finite and not negative")
                        );
                    }
                    [v[0], v[1], v[2], v.get(3).copied().unwrap_or(1.0)]
                }
            };
            PropertyKind::Color { hdr, default }
        }
        1 => {
            let range = match &p.range {
                None => None,
                Some(r) => {
                    let v = r.get_ref();
                    if v.len() != 2 || v[0].is_nan() || v[1].is_nan() || v[0] > v[1] {
                        return Err(ctx.err_at(
                            r,
                            "range is [min, max] with min <= max, e.g. range = [0, 1]",
                        ));
                    }
                    Some((v[0], v[1]))
                }
            };
            let slider = p.slider.as_ref().map(|s| *s.get_ref()).unwrap_or(false);
            if slider && range.is_none() {
                let span = p.slider.as_ref().map(Spanned::span);
                return Err(ctx.err(
                    span,
                    "`slider = true` needs a `range = [min, max]`; add one or remove slider",
                ));
            }
            let default = match &p.default {
                // Without a default, 0 clamped into the range (Unity's default for a new float).
                None => range.map(|(lo, hi)| 0f32.clamp(lo, hi)).unwrap_or(0.0),
                Some(d) => number(d.get_ref()).ok_or_else(|| {
                    ctx.err_at(d, "a float default is a number, e.g. default = 0.5")
                })?,
            };
            if let (Some((lo, hi)), Some(d)) = (range, &p.default) {
                if default < lo || default > hi {
                    return Err(ctx.err_at(
                        d,
                        format!(
                            "default {default} lies outside range [{lo}, {hi}]; change one of them"
                        ),
                    ));
                }
            }
            PropertyKind::Float {
                default,
                range,
                slider,
            }
        }
        2..=4 => {
            let components = type_code;
            let default = match &p.default {
                None => [0.0; 4],
                Some(d) => {
                    let v = numbers(d.get_ref())
                        .filter(|v| v.len() == components as usize)
                        .ok_or_else(|| {
                            ctx.err_at(d, format!("a {type_name} default is {components} numbers"))
                        })?;
                    let mut out = [0.0; 4];
                    out[..v.len()].copy_from_slice(&v);
                    out
                }
            };
            PropertyKind::Vector {
                components,
                default,
            }
        }
        5 => {
            let default = match &p.default {
                None => TextureDefault::White,
                Some(d) => {
                    let s = d.get_ref().as_str().ok_or_else(|| {
                        ctx.err_at(d, "a texture2d default is \"white\", \"black\", \"grey\", \"bump\" or an image path")
                    })?;
                    match s {
                        "white" => TextureDefault::White,
                        "black" => TextureDefault::Black,
                        "grey" | "gray" => TextureDefault::Grey,
                        "bump" => TextureDefault::Bump,
                        file => {
                            let resolved = dir.join(file);
                            if !(ctx.is_file)(&resolved) {
                                return Err(ctx.err_at(
                                    d,
                                    format!(
                                        "texture default `{file}` is neither white, black, grey nor bump, and no \
                                         image file exists at {} (paths are relative to the .shader.toml); fix \
                                         the name or the path",
                                        resolved.display()
                                    ),
                                ));
                            }
                            TextureDefault::File(resolved)
                        }
                    }
                }
            };
            let srgb = p
                .srgb
                .as_ref()
                .map(|s| *s.get_ref())
                .unwrap_or(default != TextureDefault::Bump);
            // `.shader.toml` textures start at Unity's identity `_ST`; scene materials set
            // `<reference>_ST`.
            PropertyKind::Texture2D {
                default,
                srgb,
                tiling_offset: crate::asset::IDENTITY_TILING_OFFSET,
            }
        }
        _ => {
            let filter = match &p.filter {
                None => SamplerFilter::Linear,
                Some(f) => choice(
                    ctx,
                    "filter",
                    f,
                    &[
                        ("point", SamplerFilter::Point),
                        ("linear", SamplerFilter::Linear),
                    ],
                )?,
            };
            let wrap = match &p.wrap {
                None => SamplerWrap::Repeat,
                Some(w) => choice(
                    ctx,
                    "wrap",
                    w,
                    &[
                        ("repeat", SamplerWrap::Repeat),
                        ("clamp", SamplerWrap::Clamp),
                        ("mirror", SamplerWrap::Mirror),
                    ],
                )?,
            };
            PropertyKind::Sampler { filter, wrap }
        }
    };
    Ok(PropertyDesc {
        display_name: p.name.into_inner(),
        reference,
        kind,
    })
}

/// A texture's sampler is named `sampler` + reference; it must not clash with a property.
fn check_sampler_names(
    ctx: &Ctx<'_>,
    properties: &[PropertyDesc],
    first_use: &HashMap<String, Range<usize>>,
) -> Result<(), ShaderError> {
    for p in properties {
        if p.kind.is_texture() {
            for generated in crate::MaterialLayout::generated_names(&p.reference) {
                if let Some(span) = first_use.get(&generated) {
                    return Err(ctx.err(
                        Some(span.clone()),
                        format!(
                            "property `{generated}` clashes with a name generated for texture `{}` \
                             (Unity naming: sampler + reference, reference + _ST, reference + \
                             _TexelSize); rename the property",
                            p.reference
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

fn parse_pass(
    ctx: &Ctx<'_>,
    dir: &Path,
    p: RawPass,
    read_wgsl: &mut WgslReader<'_>,
) -> Result<PassDesc, ShaderError> {
    let pass_span = p.name.span();
    let name = p.name.get_ref().clone();
    if name.trim().is_empty() {
        return Err(ctx.err_at(
            &p.name,
            "the pass name is empty; name it, e.g. name = \"ForwardLit\"",
        ));
    }
    let light_mode = choice(
        ctx,
        "light_mode",
        &p.light_mode,
        &[
            ("ForwardLit", LightMode::ForwardLit),
            ("ShadowCaster", LightMode::ShadowCaster),
            ("DepthOnly", LightMode::DepthOnly),
            ("DepthNormals", LightMode::DepthNormals),
            ("Unlit", LightMode::Unlit),
            ("Outline", LightMode::Outline),
            ("FullScreen", LightMode::FullScreen),
        ],
    )?;
    let entry = |value: &Spanned<String>, stage: &str| -> Result<String, ShaderError> {
        let e = value.get_ref();
        if is_wgsl_identifier(e) {
            Ok(e.clone())
        } else {
            Err(ctx.err_at(
                value,
                format!("{stage} entry point `{e}` is not a WGSL function name"),
            ))
        }
    };
    let vertex_entry = match &p.vertex {
        Some(v) => entry(v, "vertex")?,
        None => "vertex".to_string(),
    };
    let fragment_entry = p
        .fragment
        .as_ref()
        .map(|f| entry(f, "fragment"))
        .transpose()?;
    if fragment_entry.is_none()
        && matches!(
            light_mode,
            LightMode::ForwardLit
                | LightMode::Unlit
                | LightMode::Outline
                | LightMode::FullScreen
                | LightMode::DepthNormals
        )
    {
        return Err(ctx.err_at(
            &p.light_mode,
            format!(
                "pass `{name}` has light_mode `{}` but no fragment entry point; add fragment = \"fragment\" \
                 (only ShadowCaster and DepthOnly passes may omit it)",
                light_mode.as_str()
            ),
        ));
    }

    let mut state = if light_mode == LightMode::FullScreen {
        RenderState::full_screen()
    } else {
        RenderState::default()
    };
    if let Some(cull) = &p.cull {
        state.cull = choice(
            ctx,
            "cull",
            cull,
            &[
                ("back", CullMode::Back),
                ("front", CullMode::Front),
                ("off", CullMode::Off),
            ],
        )?;
    }
    if let Some(depth_write) = p.depth_write {
        state.depth_write = depth_write;
    }
    if let Some(test) = &p.depth_test {
        state.depth_test = choice(
            ctx,
            "depth_test",
            test,
            &[
                ("less_equal", DepthTest::LessEqual),
                ("less", DepthTest::Less),
                ("equal", DepthTest::Equal),
                ("always", DepthTest::Always),
                ("greater_equal", DepthTest::GreaterEqual),
                ("greater", DepthTest::Greater),
            ],
        )?;
    }
    if let Some(mask) = &p.color_mask {
        state.color_mask = parse_color_mask(ctx, mask)?;
    }
    if let Some(blend) = &p.blend {
        state.blend = choice(
            ctx,
            "blend",
            blend,
            &[
                ("off", BlendMode::Off),
                ("alpha", BlendMode::Alpha),
                ("premultiplied", BlendMode::Premultiplied),
                ("additive", BlendMode::Additive),
                ("alpha_additive", BlendMode::AlphaAdditive),
                ("multiply", BlendMode::Multiply),
            ],
        )?;
    }

    let mut seen = HashMap::new();
    let keywords = KeywordDecls {
        multi_compile: keyword_sets(ctx, "multi_compile", &p.multi_compile, &mut seen)?,
        multi_compile_fragment: keyword_sets(
            ctx,
            "multi_compile_fragment",
            &p.multi_compile_fragment,
            &mut seen,
        )?,
        shader_feature: keyword_sets(ctx, "shader_feature", &p.shader_feature, &mut seen)?,
        defines: parse_defines(ctx, &p.defines, &mut seen)?,
    };

    let relative = p.source.get_ref();
    if relative.trim().is_empty() {
        return Err(ctx.err_at(
            &p.source,
            "`source` is empty; name the pass's WGSL file, e.g. source = \"my_lit_forward.wgsl\"",
        ));
    }
    let source_path: PathBuf = dir.join(relative);

    let mut pass = PassDesc {
        name,
        light_mode,
        source_path: Some(source_path.clone()),
        source: String::new(),
        vertex_entry,
        fragment_entry,
        state,
        keywords,
    };
    // Refused before anything enumerates the variants (or reads the WGSL): a few dozen keyword
    // sets would otherwise ask for billions of keys.
    check_variant_count(&pass).map_err(|message| ctx.err(Some(pass_span.clone()), message))?;
    pass.source = read_wgsl(&source_path)?;
    Ok(pass)
}

fn parse_color_mask(ctx: &Ctx<'_>, value: &Spanned<String>) -> Result<ColorMask, ShaderError> {
    let text = value.get_ref();
    if text == "0" {
        return Ok(ColorMask::NONE);
    }
    let bad = || {
        ctx.err_at(
            value,
            format!(
                "color_mask `{text}` is not valid; write the channels to keep as capital letters from RGBA, \
                 each at most once (\"RGBA\", \"RGB\", \"A\"), or \"0\" to write no colour"
            ),
        )
    };
    if text.is_empty() {
        return Err(bad());
    }
    let mut mask = ColorMask::NONE;
    for c in text.chars() {
        let slot = match c {
            'R' => &mut mask.r,
            'G' => &mut mask.g,
            'B' => &mut mask.b,
            'A' => &mut mask.a,
            _ => return Err(bad()),
        };
        if *slot {
            return Err(bad());
        }
        *slot = true;
    }
    Ok(mask)
}

/// Byte span of `"keyword"` inside a set's span, so errors point at the keyword itself.
fn keyword_span(ctx: &Ctx<'_>, set_span: &Range<usize>, keyword: &str) -> Range<usize> {
    let end = set_span.end.min(ctx.text.len());
    let start = set_span.start.min(end);
    let inside = ctx.text.get(start..end).unwrap_or("");
    for quote in ['"', '\''] {
        if let Some(i) = inside.find(&format!("{quote}{keyword}{quote}")) {
            return start + i..start + i + keyword.len() + 2;
        }
    }
    set_span.clone()
}

fn check_keyword_name(ctx: &Ctx<'_>, span: Range<usize>, keyword: &str) -> Result<(), ShaderError> {
    if RESERVED_DEFINES.contains(&keyword) {
        return Err(ctx.err(
            Some(span),
            format!("`{keyword}` is defined by the shader compiler itself (see docs/shader-format.md); remove it"),
        ));
    }
    if !is_valid_keyword(keyword) {
        let upper = keyword.to_ascii_uppercase().replace(['-', ' '], "_");
        let fix = if is_valid_keyword(&upper) {
            format!("e.g. `{upper}`")
        } else {
            "e.g. `_MY_KEYWORD`".to_string()
        };
        return Err(ctx.err(
            Some(span),
            format!(
                "`{keyword}` is not a keyword name; keywords are UPPER_SNAKE_CASE (capital letters, digits, \
                 underscores, optionally a leading underscore), {fix}"
            ),
        ));
    }
    Ok(())
}

/// Records where a keyword is declared; a second declaration anywhere in the pass is an error.
fn claim(
    ctx: &Ctx<'_>,
    seen: &mut HashMap<String, (String, Range<usize>)>,
    keyword: &str,
    owner: String,
    span: Range<usize>,
) -> Result<(), ShaderError> {
    if let Some((first_owner, first_span)) = seen.get(keyword) {
        let message = if *first_owner == owner {
            format!("keyword `{keyword}` appears twice in {owner}; list it once")
        } else {
            format!(
                "keyword `{keyword}` appears in {first_owner} (line {}) and in {owner}; a keyword belongs to \
                 exactly one set (or to defines), so keep one of them",
                ctx.line_of(first_span)
            )
        };
        return Err(ctx.err(Some(span), message));
    }
    seen.insert(keyword.to_string(), (owner, span));
    Ok(())
}

fn keyword_sets(
    ctx: &Ctx<'_>,
    key: &str,
    sets: &[Spanned<toml::Value>],
    seen: &mut HashMap<String, (String, Range<usize>)>,
) -> Result<Vec<Vec<String>>, ShaderError> {
    let mut out = Vec::with_capacity(sets.len());
    for (index, set) in sets.iter().enumerate() {
        let span = set.span();
        let owner = format!("{key} set {}", index + 1);
        let Some(items) = set.get_ref().as_array() else {
            return Err(ctx.err(
                Some(span),
                format!(
                    "{key} is a list of keyword sets, each a list of keywords; write {key} = [[\"_\", \"_MY_KEYWORD\"]] \
                     (note the double brackets)"
                ),
            ));
        };
        let mut keywords = Vec::with_capacity(items.len());
        let mut has_none = false;
        for item in items {
            let Some(keyword) = item.as_str() else {
                return Err(ctx.err(
                    Some(span),
                    format!(
                        "{owner} must contain keyword strings only, e.g. [\"_\", \"_MY_KEYWORD\"]"
                    ),
                ));
            };
            let kspan = keyword_span(ctx, &span, keyword);
            if keyword == "_" {
                if has_none {
                    return Err(ctx.err(
                        Some(kspan),
                        format!("`_` appears twice in {owner}; list it once"),
                    ));
                }
                has_none = true;
            } else {
                check_keyword_name(ctx, kspan.clone(), keyword)?;
                claim(ctx, seen, keyword, owner.clone(), kspan)?;
            }
            keywords.push(keyword.to_string());
        }
        if keywords.iter().all(|k| k == "_") {
            return Err(ctx.err(
                Some(span),
                format!("{owner} declares no keyword; add one (e.g. [\"_\", \"_MY_KEYWORD\"]) or remove the set"),
            ));
        }
        out.push(keywords);
    }
    Ok(out)
}

fn parse_defines(
    ctx: &Ctx<'_>,
    defines: &[Spanned<String>],
    seen: &mut HashMap<String, (String, Range<usize>)>,
) -> Result<Vec<String>, ShaderError> {
    let mut out = Vec::with_capacity(defines.len());
    for define in defines {
        let name = define.get_ref();
        if name == "_" {
            return Err(ctx.err_at(
                define,
                "`_` means \"no keyword\" and belongs in keyword sets only; remove it from defines",
            ));
        }
        check_keyword_name(ctx, define.span(), name)?;
        claim(ctx, seen, name, "defines".to_string(), define.span())?;
        out.push(name.clone());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ShaderAsset, ShaderError> {
        parse_shader(
            text,
            Path::new("test.shader.toml"),
            Path::new(""),
            &mut |p: &Path| Ok(format!("// {}\n", p.display())),
            &|p: &Path| p.is_file(),
        )
    }

    fn location(r: Result<ShaderAsset, ShaderError>) -> ((usize, usize), String) {
        match r {
            Err(ShaderError::Invalid {
                location: Some(l),
                message,
                ..
            }) => (l, message),
            other => panic!("expected an Invalid error with a location, got {other:?}"),
        }
    }

    const PASS: &str = "[[passes]]\nname = \"ForwardLit\"\nlight_mode = \"ForwardLit\"\nsource = \"a.wgsl\"\nfragment = \"fragment\"\n";

    #[test]
    fn queues_parse_with_offsets_and_bad_ones_are_located() {
        let asset = |q: &str| parse(&format!("queue = {q}\n{PASS}"));
        let queue = |q: &str| asset(q).map(|a| a.queue);
        assert_eq!(queue("\"transparent\"").unwrap(), RenderQueue::TRANSPARENT);
        assert_eq!(queue("\"transparent+1\"").unwrap(), RenderQueue(3001));
        assert_eq!(queue("\"alpha_test-50\"").unwrap(), RenderQueue(2400));
        assert_eq!(queue("2600").unwrap(), RenderQueue(2600));
        assert!(RenderQueue(2600).is_transparent() && !RenderQueue(2500).is_transparent());
        assert_eq!(RenderQueue(3001).label(), "Transparent+1");
        assert_eq!(RenderQueue(2400).label(), "Geometry+400");
        assert_eq!(RenderQueue::GEOMETRY.label(), "Geometry");
        assert_eq!(
            parse(PASS).unwrap().queue,
            RenderQueue::GEOMETRY,
            "the default"
        );
        let (at, message) = location(asset("\"transparnt\""));
        assert_eq!(at, (1, 9), "{message}");
        assert!(message.contains("unknown queue `transparnt`") && message.contains("alpha_test"));
        let (_, message) = location(asset("6000"));
        assert!(message.contains("outside 0 to 5000"), "{message}");
        let (_, message) = location(asset("\"overlay+1001\""));
        assert!(message.contains("5001, outside 0 to 5000"), "{message}");
        let (_, message) = location(asset("[1]"));
        assert!(message.contains("or a number, not array"), "{message}");
    }

    #[test]
    fn line_col_counts_characters() {
        assert_eq!(line_col("ab\ncdé f", 0), (1, 1));
        assert_eq!(line_col("ab\ncdé f", 3), (2, 1));
        assert_eq!(line_col("ab\ncdé f", 8), (2, 5));
    }

    #[test]
    fn parses_full_pass() {
        let text = format!(
            "name = \"X\"\n{PASS}cull = \"off\"\ndepth_write = false\ndepth_test = \"always\"\ncolor_mask = \"RG\"\n\
             blend = \"alpha\"\nmulti_compile = [[\"_\", \"_A\", \"_B\"]]\nshader_feature = [[\"_C\"]]\ndefines = [\"_D\"]\n"
        );
        let asset = parse(&text).unwrap();
        let pass = &asset.passes[0];
        assert_eq!(pass.state.cull, CullMode::Off);
        assert!(!pass.state.depth_write);
        assert_eq!(pass.state.depth_test, DepthTest::Always);
        assert_eq!(
            pass.state.color_mask,
            ColorMask {
                r: true,
                g: true,
                b: false,
                a: false
            }
        );
        assert_eq!(pass.state.blend, BlendMode::Alpha);
        assert_eq!(pass.keywords.multi_compile, vec![vec!["_", "_A", "_B"]]);
        assert_eq!(pass.keywords.shader_feature, vec![vec!["_C"]]);
        assert_eq!(pass.keywords.defines, vec!["_D"]);
        assert_eq!(pass.source_path.as_deref(), Some(Path::new("a.wgsl")));
        assert_eq!(pass.source, "// a.wgsl\n");
    }

    #[test]
    fn name_defaults_to_file_stem() {
        let asset = parse(PASS).unwrap();
        assert_eq!(asset.name, "test");
    }

    #[test]
    fn properties_and_defaults() {
        let text = format!(
            "[[properties]]\nname = \"Tint\"\nreference = \"_Tint\"\ntype = \"color\"\ndefault = [0.5, 0.5, 0.5]\n\
             [[properties]]\nname = \"S\"\nreference = \"_S\"\ntype = \"float\"\ndefault = 0.25\nrange = [0, 1]\nslider = true\n\
             [[properties]]\nname = \"N\"\nreference = \"_Normal\"\ntype = \"texture2d\"\ndefault = \"bump\"\n\
             [[properties]]\nname = \"V\"\nreference = \"_V\"\ntype = \"vector3\"\ndefault = [1, 2, 3]\n\
             [[properties]]\nname = \"Smp\"\nreference = \"_Smp\"\ntype = \"sampler\"\nfilter = \"point\"\nwrap = \"clamp\"\n{PASS}"
        );
        let asset = parse(&text).unwrap();
        assert_eq!(
            asset.properties[0].kind,
            PropertyKind::Color {
                hdr: false,
                default: [0.5, 0.5, 0.5, 1.0]
            }
        );
        assert_eq!(
            asset.properties[1].kind,
            PropertyKind::Float {
                default: 0.25,
                range: Some((0.0, 1.0)),
                slider: true
            }
        );
        assert_eq!(
            asset.properties[2].kind,
            PropertyKind::Texture2D {
                default: TextureDefault::Bump,
                srgb: false,
                tiling_offset: crate::asset::IDENTITY_TILING_OFFSET
            }
        );
        assert_eq!(
            asset.properties[3].kind,
            PropertyKind::Vector {
                components: 3,
                default: [1.0, 2.0, 3.0, 0.0]
            }
        );
        assert_eq!(
            asset.properties[4].kind,
            PropertyKind::Sampler {
                filter: SamplerFilter::Point,
                wrap: SamplerWrap::Clamp
            }
        );
    }

    #[test]
    fn toml_syntax_error_has_location() {
        let ((line, _), _) = location(parse("name = \"X\"\nthis is not toml\n"));
        assert_eq!(line, 2);
    }

    #[test]
    fn unknown_key_is_rejected_with_location() {
        let text = format!("{PASS}colour_mask = \"RGB\"\n");
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (6, 1));
        assert!(message.contains("unknown field `colour_mask`"), "{message}");
    }

    #[test]
    fn unknown_type_lists_valid_values() {
        let text =
            format!("[[properties]]\nname = \"A\"\nreference = \"_A\"\ntype = \"colour\"\n{PASS}");
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (4, 8));
        assert!(
            message.contains("`color`") && message.contains("`sampler`"),
            "{message}"
        );
    }

    #[test]
    fn unknown_light_mode_and_cull() {
        let text = PASS.replace("light_mode = \"ForwardLit\"", "light_mode = \"Forward\"");
        let ((line, _), message) = location(parse(&text));
        assert_eq!(line, 3);
        assert!(message.contains("`ShadowCaster`"), "{message}");
        let text = format!("{PASS}cull = \"Back\"\n");
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (6, 8));
        assert!(message.contains("Did you mean `back`"), "{message}");
    }

    #[test]
    fn duplicate_reference() {
        let prop = "[[properties]]\nname = \"A\"\nreference = \"_A\"\ntype = \"float\"\n";
        let text = format!("{prop}{prop}{PASS}");
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (7, 13));
        assert!(message.contains("first declared at line 3"), "{message}");
    }

    #[test]
    fn bad_keyword_names() {
        let text = format!("{PASS}multi_compile = [[\"_\", \"_main_light\"]]\n");
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (6, 24));
        assert!(message.contains("`_MAIN_LIGHT`"), "{message}");
        let text = format!("{PASS}defines = [\"REVERSED_Z\"]\n");
        let (_, message) = location(parse(&text));
        assert!(
            message.contains("defined by the shader compiler"),
            "{message}"
        );
    }

    #[test]
    fn keyword_in_two_sets() {
        let text = format!(
            "{PASS}multi_compile = [[\"_\", \"_A\"]]\nshader_feature = [[\"_B\", \"_A\"]]\n"
        );
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (7, 26));
        assert!(
            message.contains("multi_compile set 1 (line 6)"),
            "{message}"
        );
        let text = format!("{PASS}multi_compile = [[\"_\", \"_A\"]]\ndefines = [\"_A\"]\n");
        assert!(location(parse(&text)).1.contains("exactly one set"));
    }

    #[test]
    fn flat_keyword_set_gets_a_fix() {
        let text = format!("{PASS}multi_compile = [\"_\", \"_A\"]\n");
        let ((line, _), message) = location(parse(&text));
        assert_eq!(line, 6);
        assert!(message.contains("double brackets"), "{message}");
    }

    #[test]
    fn wrong_keys_for_type() {
        let text = format!("[[properties]]\nname = \"A\"\nreference = \"_A\"\ntype = \"color\"\nslider = true\n{PASS}");
        let ((line, _), message) = location(parse(&text));
        assert_eq!(line, 5);
        assert!(message.contains("only to float"), "{message}");
    }

    #[test]
    fn forward_pass_needs_fragment() {
        let text = PASS.replace("fragment = \"fragment\"\n", "");
        let (_, message) = location(parse(&text));
        assert!(message.contains("no fragment entry point"), "{message}");
    }

    #[test]
    fn bad_color_mask_and_default_range() {
        let text = format!("{PASS}color_mask = \"RGBR\"\n");
        assert_eq!(location(parse(&text)).0, (6, 14));
        let text = format!("[[properties]]\nname = \"A\"\nreference = \"_A\"\ntype = \"float\"\ndefault = 2\nrange = [0, 1]\n{PASS}");
        assert_eq!(location(parse(&text)).0, (5, 11));
    }

    #[test]
    fn missing_wgsl_is_io_error() {
        let r = ShaderAsset::parse(PASS, Path::new("/nonexistent/dir/x.shader.toml"));
        match r {
            Err(ShaderError::Io { path, .. }) => {
                assert_eq!(path, Path::new("/nonexistent/dir/a.wgsl"))
            }
            other => panic!("expected Io, got {other:?}"),
        }
    }

    #[test]
    fn no_passes() {
        match parse("name = \"X\"\n") {
            Err(ShaderError::Invalid { message, .. }) => assert!(message.contains("no passes")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn variant_explosion_is_refused_before_enumerating() {
        // 40 on/off features: 2^40 variants, which enumerating would never finish.
        let sets: Vec<String> = (0..40).map(|i| format!("[\"_K{i}\"]")).collect();
        let text = format!("{PASS}shader_feature = [{}]\n", sets.join(", "));
        let ((line, col), message) = location(parse(&text));
        assert_eq!((line, col), (2, 8), "points at the pass name");
        assert!(message.contains("1099511627776 variants"), "{message}");
        assert!(message.contains("limit of 4096"), "{message}");
        // At the limit it still parses: 2^12 = 4096.
        let sets: Vec<String> = (0..12).map(|i| format!("[\"_K{i}\"]")).collect();
        let text = format!("{PASS}shader_feature = [{}]\n", sets.join(", "));
        let asset = parse(&text).unwrap();
        assert_eq!(asset.passes[0].declared_variant_count(), 4096);
        assert_eq!(asset.passes[0].declared_variants().len(), 4096);
        // One more set of three entries goes over.
        let text = format!(
            "{PASS}shader_feature = [{}]\nmulti_compile = [[\"_\", \"_X\", \"_Y\"]]\n",
            sets.join(", ")
        );
        assert!(location(parse(&text)).1.contains("12288 variants"));
    }

    #[test]
    fn in_memory_files() {
        use std::collections::HashMap;
        use std::path::PathBuf;
        let files: HashMap<PathBuf, String> = [
            (PathBuf::from("mem/a.wgsl"), "// in memory\n".to_string()),
            (PathBuf::from("mem/ramp.png"), String::new()),
        ]
        .into();
        let text = format!(
            "[[properties]]\nname = \"Ramp\"\nreference = \"_Ramp\"\ntype = \"texture2d\"\n\
             default = \"ramp.png\"\n\n{PASS}"
        );
        let path = Path::new("mem/x.shader.toml");
        let asset = ShaderAsset::parse_with(&text, path, &files).unwrap();
        assert_eq!(asset.passes[0].source, "// in memory\n");
        assert!(matches!(
            &asset.properties[0].kind,
            crate::asset::PropertyKind::Texture2D { default: TextureDefault::File(p), .. }
                if p == Path::new("mem/ramp.png")
        ));
        // The same default without the image in `files` is refused.
        let files: HashMap<PathBuf, String> = [(PathBuf::from("mem/a.wgsl"), String::new())].into();
        let err = ShaderAsset::parse_with(&text, path, &files).unwrap_err();
        assert!(err.to_string().contains("no image file exists"), "{err}");
    }
}
