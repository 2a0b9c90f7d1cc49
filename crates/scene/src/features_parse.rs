//! `[[render_features]]` in scene files: the raw table and its checks (docs/scene-format.md,
//! docs/render-features.md).

use serde::Deserialize;

use crate::error::SceneError;
use crate::features::*;
use crate::parse::{Parser, S};
use crate::scene::MaterialDesc;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFeature {
    #[serde(rename = "type")]
    kind: S<String>,
    name: Option<S<String>>,
    enabled: Option<bool>,
    event: Option<S<String>>,
    queue: Option<S<String>>,
    layers: Option<S<Vec<u32>>>,
    light_modes: Option<Vec<S<String>>>,
    override_material: Option<S<String>>,
    override_pass: Option<S<String>>,
    depth_write: Option<bool>,
    depth_test: Option<S<String>>,
    stencil: Option<S<RawStencil>>,
    material: Option<S<String>>,
    pass: Option<S<String>>,
    // Screen Space Ambient Occlusion.
    intensity: Option<S<f32>>,
    radius: Option<S<f32>>,
    sample_count: Option<S<u32>>,
    direct_lighting_strength: Option<S<f32>>,
    falloff_distance: Option<S<f32>>,
    blur: Option<S<String>>,
    downsample: Option<bool>,
    source: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStencil {
    reference: Option<S<u32>>,
    read_mask: Option<S<u32>>,
    write_mask: Option<S<u32>>,
    compare: Option<S<String>>,
    pass: Option<S<String>>,
    fail: Option<S<String>>,
    depth_fail: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBloom {
    threshold: Option<S<f32>>,
    intensity: Option<S<f32>>,
    scatter: Option<S<f32>>,
    tint: Option<S<toml::Value>>,
    clamp: Option<S<f32>>,
    max_iterations: Option<S<u32>>,
}

/// The feature types, as written in `type`.
const FEATURE_TYPES: [&str; 3] = ["render_objects", "full_screen_pass", "ssao"];

const COMPARE_FUNCTIONS: [(&str, CompareFunction); 8] = [
    ("Never", CompareFunction::Never),
    ("Less", CompareFunction::Less),
    ("Equal", CompareFunction::Equal),
    ("LessEqual", CompareFunction::LessEqual),
    ("Greater", CompareFunction::Greater),
    ("NotEqual", CompareFunction::NotEqual),
    ("GreaterEqual", CompareFunction::GreaterEqual),
    ("Always", CompareFunction::Always),
];

const STENCIL_OPS: [(&str, StencilOp); 8] = [
    ("Keep", StencilOp::Keep),
    ("Zero", StencilOp::Zero),
    ("Replace", StencilOp::Replace),
    ("IncrementSaturate", StencilOp::IncrementSaturate),
    ("DecrementSaturate", StencilOp::DecrementSaturate),
    ("Invert", StencilOp::Invert),
    ("IncrementWrap", StencilOp::IncrementWrap),
    ("DecrementWrap", StencilOp::DecrementWrap),
];

/// URP events Penumbra's forward renderer has no point for, with why.
const REFUSED_EVENTS: [(&str, &str); 6] = [
    ("BeforeRenderingGbuffer", "Penumbra renders forward, with no G-buffer"),
    ("AfterRenderingGbuffer", "Penumbra renders forward, with no G-buffer"),
    ("BeforeRenderingDeferredLights", "Penumbra renders forward, with no deferred lights"),
    ("AfterRenderingDeferredLights", "Penumbra renders forward, with no deferred lights"),
    (
        "AfterRenderingPostProcessing",
        "after post-processing the frame is the 8-bit tonemapped output, which features do not draw into",
    ),
    (
        "AfterRendering",
        "after post-processing the frame is the 8-bit tonemapped output, which features do not draw into",
    ),
];

impl Parser<'_> {
    /// Every `[[render_features]]` entry, checked; override materials must be scene materials.
    pub(crate) fn render_features(
        &self,
        raw: Vec<S<RawFeature>>,
        materials: &[MaterialDesc],
    ) -> Result<Vec<RenderFeature>, SceneError> {
        let mut features: Vec<RenderFeature> = Vec::with_capacity(raw.len());
        for (index, raw_feature) in raw.into_iter().enumerate() {
            let span = raw_feature.span();
            let line = self.line(&span);
            let feature = self.render_feature(raw_feature.into_inner(), index, line, materials)?;
            if let Some(first) = features.iter().find(|f| f.name == feature.name) {
                return Err(self.error(
                    &span,
                    format!(
                        "render feature name `{}` is used twice, on line {} and line {line}; names \
                         label the features' passes in captures, so give each a unique `name`",
                        feature.name, first.line
                    ),
                ));
            }
            features.push(feature);
        }
        Ok(features)
    }

    fn render_feature(
        &self,
        raw: RawFeature,
        index: usize,
        line: usize,
        materials: &[MaterialDesc],
    ) -> Result<RenderFeature, SceneError> {
        let name = match &raw.name {
            Some(name) if name.get_ref().trim().is_empty() => return Err(self.error(
                &name.span(),
                "a render feature has an empty `name`; give it a unique name, or leave `name` out",
            )),
            Some(name) => name.get_ref().clone(),
            None => format!("render feature {}", index + 1),
        };
        let table = match &raw.name {
            Some(_) => format!("render_features.{name}"),
            None => format!("render_features[{}]", index + 1),
        };
        let field = |f: &str| format!("{table}.{f}");
        if raw.kind.get_ref() == "ssao" {
            return Ok(RenderFeature {
                name,
                enabled: raw.enabled.unwrap_or(true),
                kind: RenderFeatureKind::ScreenSpaceAmbientOcclusion(self.ssao(&raw, &field)?),
                line,
            });
        }
        let ssao_fields = [
            ("intensity", raw.intensity.as_ref().map(|v| v.span())),
            ("radius", raw.radius.as_ref().map(|v| v.span())),
            ("sample_count", raw.sample_count.as_ref().map(|v| v.span())),
            (
                "direct_lighting_strength",
                raw.direct_lighting_strength.as_ref().map(|v| v.span()),
            ),
            (
                "falloff_distance",
                raw.falloff_distance.as_ref().map(|v| v.span()),
            ),
            ("blur", raw.blur.as_ref().map(|v| v.span())),
            ("source", raw.source.as_ref().map(|v| v.span())),
        ];
        if let Some((name, span)) = ssao_fields
            .iter()
            .find_map(|(n, s)| s.clone().map(|s| (n, s)))
            .or_else(|| raw.downsample.map(|_| (&"downsample", raw.kind.span())))
        {
            return Err(self.error(
                &span,
                format!(
                    "`{}` is a setting of the ssao feature, not of `type = \"{}\"`; remove it",
                    field(name),
                    raw.kind.get_ref()
                ),
            ));
        }
        if raw.kind.get_ref() == "full_screen_pass" {
            return self.full_screen_pass(raw, name, &table, line, materials);
        }
        if let Some(set) = [("material", &raw.material), ("pass", &raw.pass)]
            .into_iter()
            .find_map(|(key, value)| value.as_ref().map(|v| (key, v.span())))
        {
            return Err(self.error(
                &set.1,
                format!(
                    "`{}` is a field of full_screen_pass features; a render_objects feature draws \
                     with `override_material` and `override_pass`",
                    field(set.0)
                ),
            ));
        }
        if raw.kind.get_ref() != "render_objects" {
            return Err(self.error(
                &raw.kind.span(),
                format!(
                    "`{} = \"{}\"`: unknown render feature type; the types are {} (see docs/render-features.md)",
                    field("type"),
                    raw.kind.get_ref(),
                    FEATURE_TYPES.join(", ")
                ),
            ));
        }
        let Some(event) = &raw.event else {
            return Err(self.error(
                &raw.kind.span(),
                format!(
                    "render feature `{name}` has no `event`; say where in the frame it draws, e.g. \
                     event = \"AfterRenderingOpaques\" (the events: {})",
                    event_names()
                ),
            ));
        };
        let event = self.event(event, &field("event"))?;
        let queue = match &raw.queue {
            None => QueueFilter::Opaque,
            Some(q) => match q.get_ref().as_str() {
                "opaque" => QueueFilter::Opaque,
                "transparent" => QueueFilter::Transparent,
                _ => {
                    return Err(self.bad_value(
                        &q.span(),
                        &field("queue"),
                        "\"opaque\" (queues up to 2500) or \"transparent\" (above 2500)",
                        "write one of those",
                    ))
                }
            },
        };
        let layer_mask = self.layer_mask(&raw.layers, &field("layers"))?;
        let mut light_modes = Vec::new();
        for mode in raw.light_modes.iter().flatten() {
            if mode.get_ref().trim().is_empty() {
                return Err(self.error(
                    &mode.span(),
                    format!("`{}` has an empty tag; remove it", field("light_modes")),
                ));
            }
            light_modes.push(mode.get_ref().clone());
        }
        let override_material = match &raw.override_material {
            None => None,
            Some(m) => {
                if !materials.iter().any(|d| &d.name == m.get_ref()) {
                    let known: Vec<&str> = materials.iter().map(|d| d.name.as_str()).collect();
                    return Err(self.error(
                        &m.span(),
                        format!(
                            "`{} = \"{}\"` names no material of this scene; the materials are {}; \
                             declare it under [materials.{}] or fix the name",
                            field("override_material"),
                            m.get_ref(),
                            if known.is_empty() {
                                "none".to_string()
                            } else {
                                known.join(", ")
                            },
                            m.get_ref()
                        ),
                    ));
                }
                Some(m.get_ref().clone())
            }
        };
        if let (Some(pass), None) = (&raw.override_pass, &override_material) {
            return Err(self.error(
                &pass.span(),
                format!(
                    "`{}` chooses a pass of the override material, but the feature has no \
                     `override_material`; add one, or remove `override_pass`",
                    field("override_pass")
                ),
            ));
        }
        if override_material.is_some() && !light_modes.is_empty() {
            return Err(self.error(
                &raw.kind.span(),
                format!(
                    "render feature `{name}` has both `light_modes` and `override_material`; an \
                     override material draws every filtered object with its own pass, so remove \
                     one of them"
                ),
            ));
        }
        let depth_test = raw
            .depth_test
            .as_ref()
            .map(|t| self.compare(t, &field("depth_test")))
            .transpose()?;
        let stencil = raw
            .stencil
            .as_ref()
            .map(|s| self.stencil(s.get_ref(), &field("stencil")))
            .transpose()?;
        Ok(RenderFeature {
            name: name.clone(),
            enabled: raw.enabled.unwrap_or(true),
            kind: RenderFeatureKind::RenderObjects(RenderObjects {
                event,
                queue,
                layer_mask,
                light_modes,
                override_material,
                override_pass: raw.override_pass.as_ref().map(|p| p.get_ref().clone()),
                depth_write: raw.depth_write,
                depth_test,
                stencil,
            }),
            line,
        })
    }

    /// A Screen Space Ambient Occlusion feature's settings, checked (URP's ranges).
    fn ssao(
        &self,
        raw: &RawFeature,
        field: &dyn Fn(&str) -> String,
    ) -> Result<SsaoSettings, SceneError> {
        // Render Objects settings have no meaning here.
        let objects_fields = [
            ("event", raw.event.as_ref().map(|v| v.span())),
            ("queue", raw.queue.as_ref().map(|v| v.span())),
            ("layers", raw.layers.as_ref().map(|v| v.span())),
            (
                "override_material",
                raw.override_material.as_ref().map(|v| v.span()),
            ),
            (
                "override_pass",
                raw.override_pass.as_ref().map(|v| v.span()),
            ),
            ("depth_test", raw.depth_test.as_ref().map(|v| v.span())),
            ("stencil", raw.stencil.as_ref().map(|v| v.span())),
            ("material", raw.material.as_ref().map(|v| v.span())),
            ("pass", raw.pass.as_ref().map(|v| v.span())),
            (
                "light_modes",
                raw.light_modes
                    .as_ref()
                    .and_then(|m| m.first())
                    .map(|v| v.span()),
            ),
        ];
        if let Some((name, span)) = objects_fields
            .iter()
            .find_map(|(n, s)| s.clone().map(|s| (n, s)))
            .or_else(|| raw.depth_write.map(|_| (&"depth_write", raw.kind.span())))
        {
            let why = if *name == "event" {
                "SSAO runs after the DepthNormals prepass (AfterRenderingPrePasses), as URP's"
            } else {
                "it is a setting of the other feature types"
            };
            return Err(self.error(
                &span,
                format!(
                    "`{}` is not a setting of an ssao feature ({why}); remove it. The ssao \
                     settings are intensity, radius, sample_count, direct_lighting_strength, \
                     falloff_distance, blur, downsample and source",
                    field(name)
                ),
            ));
        }
        let defaults = SsaoSettings::default();
        if let Some(source) = &raw.source {
            if source.get_ref() != "depth_normals" {
                return Err(self.bad_value(
                    &source.span(),
                    &field("source"),
                    "\"depth_normals\" (URP's DepthNormals source; Penumbra does not rebuild \
                     normals from depth)",
                    "write source = \"depth_normals\" or leave it out",
                ));
            }
        }
        let blur =
            match &raw.blur {
                None => defaults.blur,
                Some(b) => match b.get_ref().as_str() {
                    "bilateral" => SsaoBlur::Bilateral,
                    "gaussian" => SsaoBlur::Gaussian,
                    "kawase" => SsaoBlur::Kawase,
                    _ => return Err(self.bad_value(
                        &b.span(),
                        &field("blur"),
                        "\"bilateral\" (URP's High), \"gaussian\" (URP's Medium) or \"kawase\" \
                         (URP's Low)",
                        "write one of those",
                    )),
                },
            };
        Ok(SsaoSettings {
            intensity: self.number(
                &raw.intensity,
                &field("intensity"),
                defaults.intensity,
                |x| (0.0..=10.0).contains(&x),
                "0 to 10 (URP's range)",
            )?,
            radius: self.number(
                &raw.radius,
                &field("radius"),
                defaults.radius,
                |x| x > 0.0 && x <= 10.0,
                "a radius in world units above 0, up to 10",
            )?,
            sample_count: self.integer(
                &raw.sample_count,
                &field("sample_count"),
                defaults.sample_count,
                |n| matches!(n, 4 | 8 | 12),
                "4, 8 or 12 samples (URP's Low, Medium, High)",
                "write one of those",
            )?,
            direct_lighting_strength: self.number(
                &raw.direct_lighting_strength,
                &field("direct_lighting_strength"),
                defaults.direct_lighting_strength,
                |x| (0.0..=1.0).contains(&x),
                "0 to 1",
            )?,
            falloff_distance: self.number(
                &raw.falloff_distance,
                &field("falloff_distance"),
                defaults.falloff_distance,
                |x| x > 0.0,
                "an eye depth above 0",
            )?,
            blur,
            downsample: raw.downsample.unwrap_or(defaults.downsample),
        })
    }

    /// A `full_screen_pass` feature: its event (before post-processing by default), its
    /// material (a scene material) and pass; Render Objects' fields are refused.
    fn full_screen_pass(
        &self,
        raw: RawFeature,
        name: String,
        table: &str,
        line: usize,
        materials: &[MaterialDesc],
    ) -> Result<RenderFeature, SceneError> {
        let field = |f: &str| format!("{table}.{f}");
        let misplaced = [
            ("queue", raw.queue.as_ref().map(|v| v.span())),
            ("layers", raw.layers.as_ref().map(|v| v.span())),
            (
                "light_modes",
                raw.light_modes.as_ref().map(|_| raw.kind.span()),
            ),
            (
                "override_material",
                raw.override_material.as_ref().map(|v| v.span()),
            ),
            (
                "override_pass",
                raw.override_pass.as_ref().map(|v| v.span()),
            ),
            ("depth_write", raw.depth_write.map(|_| raw.kind.span())),
            ("depth_test", raw.depth_test.as_ref().map(|v| v.span())),
            ("stencil", raw.stencil.as_ref().map(|v| v.span())),
        ];
        if let Some((key, Some(span))) = misplaced.into_iter().find(|(_, s)| s.is_some()) {
            return Err(self.error(
                &span,
                format!(
                    "`{}` is a field of render_objects features; a full_screen_pass draws its \
                     `material` over the whole screen (its depth state comes from the material's \
                     pass), so remove it",
                    field(key)
                ),
            ));
        }
        let event = match &raw.event {
            None => RenderPassEvent::BeforeRenderingPostProcessing,
            Some(e) => {
                let event = self.event(e, &field("event"))?;
                if event < RenderPassEvent::BeforeRenderingTransparents {
                    return Err(self.error(
                        &e.span(),
                        format!(
                            "`{} = \"{}\"`: a full_screen_pass runs after URP's camera texture \
                             copies, at BeforeRenderingTransparents, AfterRenderingTransparents \
                             or BeforeRenderingPostProcessing (the default), as URP's injection \
                             points; use a render_objects feature to draw earlier",
                            field("event"),
                            e.get_ref()
                        ),
                    ));
                }
                event
            }
        };
        let Some(material) = &raw.material else {
            return Err(self.error(
                &raw.kind.span(),
                format!(
                    "full_screen_pass `{name}` has no `material`; name a scene material whose \
                     shader is a `fullscreen` graph or has a FullScreen pass, e.g. \
                     material = \"edges\""
                ),
            ));
        };
        if !materials.iter().any(|d| &d.name == material.get_ref()) {
            let known: Vec<&str> = materials.iter().map(|d| d.name.as_str()).collect();
            return Err(self.error(
                &material.span(),
                format!(
                    "`{} = \"{}\"` names no material of this scene; the materials are {}; \
                     declare it under [materials.{}] or fix the name",
                    field("material"),
                    material.get_ref(),
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    },
                    material.get_ref()
                ),
            ));
        }
        Ok(RenderFeature {
            name,
            enabled: raw.enabled.unwrap_or(true),
            kind: RenderFeatureKind::FullScreenPass(FullScreenPass {
                event,
                material: material.get_ref().clone(),
                pass: raw.pass.as_ref().map(|p| p.get_ref().clone()),
            }),
            line,
        })
    }

    /// `[bloom]`, checked; bloom works on the HDR frame only.
    pub(crate) fn bloom(
        &self,
        raw: &RawBloom,
        settings: &crate::scene::Settings,
        span: &std::ops::Range<usize>,
    ) -> Result<BloomSettings, SceneError> {
        let defaults = BloomSettings::default();
        let bloom = BloomSettings {
            threshold: self.number(
                &raw.threshold,
                "bloom.threshold",
                defaults.threshold,
                |x| x >= 0.0,
                "0 or more (gamma-encoded, as URP's inspector)",
            )?,
            intensity: self.number(
                &raw.intensity,
                "bloom.intensity",
                defaults.intensity,
                |x| x >= 0.0,
                "0 (off) or more",
            )?,
            scatter: self.number(
                &raw.scatter,
                "bloom.scatter",
                defaults.scatter,
                |x| (0.0..=1.0).contains(&x),
                "0 to 1",
            )?,
            tint: match &raw.tint {
                None => defaults.tint,
                Some(t) => self.color3(t, "bloom.tint")?,
            },
            clamp: self.number(
                &raw.clamp,
                "bloom.clamp",
                defaults.clamp,
                |x| x > 0.0,
                "above 0",
            )?,
            max_iterations: self.integer(
                &raw.max_iterations,
                "bloom.max_iterations",
                defaults.max_iterations,
                |x| (1..=16).contains(&x),
                "1 to 16 mips",
                "change the value",
            )?,
        };
        if bloom.active() && !settings.hdr {
            return Err(self.error(
                span,
                "`[bloom]` is on (intensity above 0), but `settings.hdr = false`: bloom spreads \
                 light above 1, which an 8-bit frame cannot hold; set `hdr = true` or remove `[bloom]`",
            ));
        }
        Ok(bloom)
    }

    /// A list of layer numbers as a mask; every layer when absent.
    pub(crate) fn layer_mask(
        &self,
        layers: &Option<S<Vec<u32>>>,
        field: &str,
    ) -> Result<u32, SceneError> {
        let Some(layers) = layers else {
            return Ok(u32::MAX);
        };
        let mut mask = 0u32;
        for &layer in layers.get_ref() {
            if layer > 31 {
                return Err(self.bad_value(
                    &layers.span(),
                    field,
                    "layer numbers 0 to 31, as Unity's layers",
                    "change the layer number",
                ));
            }
            mask |= 1 << layer;
        }
        if mask == 0 {
            return Err(self.bad_value(
                &layers.span(),
                field,
                "at least one layer number",
                "list the layers to draw, or leave the field out to draw every layer",
            ));
        }
        Ok(mask)
    }

    fn event(&self, value: &S<String>, field: &str) -> Result<RenderPassEvent, SceneError> {
        let written = value.get_ref().as_str();
        if let Some(event) = RenderPassEvent::ALL.iter().find(|e| e.name() == written) {
            return Ok(*event);
        }
        let why = REFUSED_EVENTS
            .iter()
            .find(|(n, _)| *n == written)
            .map(|(_, why)| format!("URP's `{written}` has no place in Penumbra's frame: {why}"))
            .unwrap_or_else(|| format!("`{written}` is not one of URP's RenderPassEvent names"));
        Err(self.error(
            &value.span(),
            format!(
                "`{field}`: {why}; the events are {} (see docs/render-features.md)",
                event_names()
            ),
        ))
    }

    fn compare(&self, value: &S<String>, field: &str) -> Result<CompareFunction, SceneError> {
        lookup(&COMPARE_FUNCTIONS, value.get_ref()).ok_or_else(|| {
            self.bad_value(
                &value.span(),
                field,
                &format!(
                    "one of Unity's compare functions: {}",
                    names_of(&COMPARE_FUNCTIONS)
                ),
                "write one of those",
            )
        })
    }

    fn stencil_op(&self, value: &Option<S<String>>, field: &str) -> Result<StencilOp, SceneError> {
        let Some(value) = value else {
            return Ok(StencilOp::Keep);
        };
        lookup(&STENCIL_OPS, value.get_ref()).ok_or_else(|| {
            self.bad_value(
                &value.span(),
                field,
                &format!(
                    "one of Unity's stencil operations: {}",
                    names_of(&STENCIL_OPS)
                ),
                "write one of those",
            )
        })
    }

    fn stencil(&self, raw: &RawStencil, field: &str) -> Result<StencilSettings, SceneError> {
        let byte = |value: &Option<S<u32>>, f: &str, default: u32| {
            self.integer(
                value,
                &format!("{field}.{f}"),
                default,
                |v| v <= 255,
                "an integer from 0 to 255",
                "change the value",
            )
            .map(|v| v as u8)
        };
        Ok(StencilSettings {
            reference: byte(&raw.reference, "reference", 0)?,
            read_mask: byte(&raw.read_mask, "read_mask", 255)?,
            write_mask: byte(&raw.write_mask, "write_mask", 255)?,
            compare: match &raw.compare {
                None => CompareFunction::Always,
                Some(c) => self.compare(c, &format!("{field}.compare"))?,
            },
            pass: self.stencil_op(&raw.pass, &format!("{field}.pass"))?,
            fail: self.stencil_op(&raw.fail, &format!("{field}.fail"))?,
            depth_fail: self.stencil_op(&raw.depth_fail, &format!("{field}.depth_fail"))?,
        })
    }
}

fn lookup<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

fn names_of<T>(table: &[(&str, T)]) -> String {
    table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

fn event_names() -> String {
    RenderPassEvent::ALL
        .iter()
        .map(|e| e.name())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use crate::{RenderFeatureKind, RenderPassEvent, Scene, StencilOp};

    const MATERIALS: &str = "[materials.outline]\nshader = \"lit\"\n";

    fn parse(features: &str) -> Result<Scene, String> {
        Scene::parse(&format!("{MATERIALS}{features}"), None).map_err(|e| e.to_string())
    }

    #[test]
    fn a_render_objects_feature_reads_every_setting() {
        let scene = parse(
            "[[render_features]]\ntype = \"render_objects\"\nname = \"see through\"\n\
             event = \"AfterRenderingTransparents\"\nqueue = \"transparent\"\nlayers = [1, 3]\n\
             override_material = \"outline\"\ndepth_write = false\ndepth_test = \"Greater\"\n\
             stencil = { reference = 2, compare = \"NotEqual\", pass = \"IncrementWrap\" }\n",
        )
        .unwrap();
        let feature = &scene.render_features[0];
        assert_eq!(feature.name, "see through");
        assert!(feature.enabled && feature.uses_stencil());
        let RenderFeatureKind::RenderObjects(objects) = &feature.kind else {
            panic!("{feature:?}")
        };
        assert_eq!(objects.event, RenderPassEvent::AfterRenderingTransparents);
        assert_eq!(objects.layer_mask, 0b1010);
        assert_eq!(objects.depth_write, Some(false));
        let stencil = objects.stencil.unwrap();
        assert_eq!((stencil.reference, stencil.read_mask), (2, 255));
        assert_eq!(
            (stencil.pass, stencil.fail),
            (StencilOp::IncrementWrap, StencilOp::Keep)
        );
    }

    #[test]
    fn a_full_screen_pass_defaults_to_before_post_processing() {
        let scene = parse(
            "[[render_features]]\ntype = \"full_screen_pass\"\nname = \"edges\"\n\
             material = \"outline\"\n",
        )
        .unwrap();
        let RenderFeatureKind::FullScreenPass(pass) = &scene.render_features[0].kind else {
            panic!("{:?}", scene.render_features[0])
        };
        assert_eq!(pass.event, RenderPassEvent::BeforeRenderingPostProcessing);
        assert_eq!((pass.material.as_str(), &pass.pass), ("outline", &None));
    }

    #[test]
    fn bad_full_screen_passes_are_refused_naming_the_field() {
        let full_screen = |body: &str| {
            parse(&format!(
                "[[render_features]]\ntype = \"full_screen_pass\"\n{body}"
            ))
            .unwrap_err()
        };
        let no_material = full_screen("");
        assert!(no_material.contains("has no `material`"), "{no_material}");
        let unknown = full_screen("material = \"ink\"\n");
        assert!(
            unknown.contains("render_features[1].material")
                && unknown.contains("names no material")
                && unknown.contains("outline"),
            "{unknown}"
        );
        let early = full_screen("material = \"outline\"\nevent = \"AfterRenderingOpaques\"\n");
        assert!(
            early.contains("after URP's camera texture copies")
                && early.contains("BeforeRenderingTransparents"),
            "{early}"
        );
        let layers = full_screen("material = \"outline\"\nlayers = [1]\n");
        assert!(
            layers.contains("render_features[1].layers")
                && layers.contains("field of render_objects features"),
            "{layers}"
        );
        let misplaced = parse(
            "[[render_features]]\ntype = \"render_objects\"\nevent = \"AfterRenderingOpaques\"\n\
             material = \"outline\"\n",
        )
        .unwrap_err();
        assert!(
            misplaced.contains("field of full_screen_pass features")
                && misplaced.contains("override_material"),
            "{misplaced}"
        );
    }

    #[test]
    fn bad_features_are_refused_with_the_valid_choices() {
        let feature = |body: &str| {
            parse(&format!(
                "[[render_features]]\ntype = \"render_objects\"\n{body}"
            ))
            .unwrap_err()
        };
        let unknown_type = parse("[[render_features]]\ntype = \"bloom_fx\"\n").unwrap_err();
        assert!(
            unknown_type.contains("unknown render feature type")
                && unknown_type.contains("render_objects"),
            "{unknown_type}"
        );
        let no_event = feature("");
        assert!(
            no_event.contains("has no `event`") && no_event.contains("AfterRenderingOpaques"),
            "{no_event}"
        );
        let unknown_event = feature("event = \"AfterOpaques\"\n");
        assert!(
            unknown_event.contains("not one of URP's RenderPassEvent names")
                && unknown_event.contains("BeforeRenderingPostProcessing"),
            "{unknown_event}"
        );
        let gbuffer = feature("event = \"AfterRenderingGbuffer\"\n");
        assert!(gbuffer.contains("no G-buffer"), "{gbuffer}");
        let after_post = feature("event = \"AfterRenderingPostProcessing\"\n");
        assert!(
            after_post.contains("8-bit tonemapped output"),
            "{after_post}"
        );
        let material = feature("event = \"AfterRenderingOpaques\"\noverride_material = \"ink\"\n");
        assert!(
            material.contains("names no material") && material.contains("outline"),
            "{material}"
        );
        let layer = feature("event = \"AfterRenderingOpaques\"\nlayers = [32]\n");
        assert!(
            layer.contains("0 to 31")
                && layer.contains(":6:")
                && layer.contains("render_features[1].layers"),
            "{layer}"
        );
        let stencil = feature("event = \"AfterRenderingOpaques\"\nstencil = { reference = 300 }\n");
        assert!(stencil.contains("0 to 255"), "{stencil}");
        let op = feature("event = \"AfterRenderingOpaques\"\nstencil = { pass = \"Increment\" }\n");
        assert!(op.contains("IncrementSaturate"), "{op}");
        let both = feature(
            "event = \"AfterRenderingOpaques\"\noverride_material = \"outline\"\nlight_modes = [\"Outline\"]\n",
        );
        assert!(both.contains("remove one of them"), "{both}");
        let twice = parse(
            "[[render_features]]\ntype = \"render_objects\"\nname = \"a\"\nevent = \"AfterRenderingOpaques\"\n\
             [[render_features]]\ntype = \"render_objects\"\nname = \"a\"\nevent = \"AfterRenderingOpaques\"\n",
        )
        .unwrap_err();
        assert!(twice.contains("used twice"), "{twice}");
    }

    #[test]
    fn object_layers_and_renderer_layer_masks() {
        let scene = Scene::parse(
            "[settings]\nopaque_layers = [0, 2]\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nlayer = 2\nsmooth_normals = true\n",
            None,
        )
        .unwrap();
        assert_eq!(scene.settings.opaque_layer_mask, 0b101);
        assert_eq!(scene.settings.transparent_layer_mask, u32::MAX);
        assert_eq!(scene.objects[0].layer, 2);
        assert!(scene.objects[0].smooth_normals);
        let bad = Scene::parse(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\nlayer = 40\n",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            bad.contains("objects.a.layer") && bad.contains("0 to 31"),
            "{bad}"
        );
    }
}

#[cfg(test)]
mod bloom_tests {
    use crate::Scene;

    #[test]
    fn bloom_reads_urps_settings_and_needs_hdr() {
        let scene = Scene::parse(
            "[bloom]\nintensity = 0.5\nthreshold = 1.1\nscatter = 0.2\n",
            None,
        )
        .unwrap();
        assert!(scene.bloom.active());
        assert_eq!((scene.bloom.threshold, scene.bloom.scatter), (1.1, 0.2));
        assert!(!Scene::parse("", None).unwrap().bloom.active());
        let ldr = Scene::parse("[settings]\nhdr = false\n[bloom]\nintensity = 1.0\n", None)
            .unwrap_err()
            .to_string();
        assert!(ldr.contains("hdr = true"), "{ldr}");
        let scatter = Scene::parse("[bloom]\nscatter = 2.0\n", None)
            .unwrap_err()
            .to_string();
        assert!(
            scatter.contains("bloom.scatter") && scatter.contains("0 to 1"),
            "{scatter}"
        );
    }
}
