//! `[[lights]]` in scene files: the raw table and its checks (docs/scene-format.md).

use glam::Vec3;
use serde::Deserialize;
use toml::Value;

use crate::error::SceneError;
use crate::lights::*;
use crate::parse::{Parser, DOCS, S};

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
pub(crate) enum RawLightType {
    Point,
    Spot,
    Directional,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLightDesc {
    #[serde(rename = "type")]
    kind: RawLightType,
    name: Option<S<String>>,
    position: Option<S<[f32; 3]>>,
    direction: Option<S<[f32; 3]>>,
    color: Option<S<Value>>,
    intensity: Option<S<f32>>,
    range: Option<S<f32>>,
    inner_angle: Option<S<f32>>,
    outer_angle: Option<S<f32>>,
    shadows: Option<bool>,
    shadow_strength: Option<S<f32>>,
    shadow_resolution: Option<S<u32>>,
    depth_bias: Option<S<f32>>,
    normal_bias: Option<S<f32>>,
}

/// URP's inner spot angle when a light has none: `2 · atan(tan(outer / 2) · 46 / 64)` (full
/// angles, degrees); Unity's default 21.8° for its default 30° cone.
pub fn default_inner_angle(outer_angle: f32) -> f32 {
    2.0 * ((outer_angle.to_radians() * 0.5).tan() * (46.0 / 64.0))
        .atan()
        .to_degrees()
}

impl Parser<'_> {
    pub(crate) fn lights(&self, raw: Vec<S<RawLightDesc>>) -> Result<Vec<LightDesc>, SceneError> {
        let mut lights: Vec<LightDesc> = Vec::with_capacity(raw.len().min(MAX_ADDITIONAL_LIGHTS));
        for (index, raw_light) in raw.into_iter().enumerate() {
            let span = raw_light.span();
            if index == MAX_ADDITIONAL_LIGHTS {
                return Err(self.error(
                    &span,
                    format!(
                        "this is light {} of the scene's `[[lights]]`, more than the {MAX_ADDITIONAL_LIGHTS} \
                         additional lights a scene may have (URP's desktop limit); remove lights, \
                         or merge nearby ones into one brighter light",
                        index + 1
                    ),
                ));
            }
            let line = self.line(&span);
            let light = self.light_desc(raw_light.into_inner(), index, line)?;
            if let Some(first) = lights.iter().find(|l| l.name == light.name) {
                return Err(self.error(
                    &span,
                    format!(
                        "light name `{}` is used twice, on line {} and line {line}; names identify \
                         lights in captures and errors, so give each light a unique `name`",
                        light.name, first.line
                    ),
                ));
            }
            lights.push(light);
        }
        Ok(lights)
    }

    fn light_desc(
        &self,
        raw: RawLightDesc,
        index: usize,
        line: usize,
    ) -> Result<LightDesc, SceneError> {
        let name = match &raw.name {
            Some(name) if name.get_ref().is_empty() => {
                return Err(self.error(
                    &name.span(),
                    "a light has an empty `name`; give it a unique name, or leave `name` out",
                ))
            }
            Some(name) => name.get_ref().clone(),
            None => format!("light {}", index + 1),
        };
        let type_name = match raw.kind {
            RawLightType::Point => "point",
            RawLightType::Spot => "spot",
            RawLightType::Directional => "directional",
        };
        let field = |f: &str| format!("lights.{name}.{f}");
        // A field that does not apply to the light's type is an error, not silently ignored.
        let not_for = |value: Option<std::ops::Range<usize>>, f: &str, why: &str| match value {
            Some(span) => Err(self.error(
                &span,
                format!(
                    "light `{name}` is a {type_name} light, which has no `{f}` ({why}); remove \
                     `{f}`, or change `type` (see {DOCS})"
                ),
            )),
            None => Ok(()),
        };
        let span_of = |v: &Option<S<f32>>| v.as_ref().map(|v| v.span());
        match raw.kind {
            RawLightType::Directional => {
                not_for(
                    raw.position.as_ref().map(|v| v.span()),
                    "position",
                    "it lights everything from one direction",
                )?;
                not_for(span_of(&raw.range), "range", "it reaches everywhere")?;
            }
            RawLightType::Point => {
                not_for(
                    raw.direction.as_ref().map(|v| v.span()),
                    "direction",
                    "it shines in all directions",
                )?;
            }
            RawLightType::Spot => {}
        }
        if raw.kind != RawLightType::Spot {
            not_for(
                span_of(&raw.inner_angle),
                "inner_angle",
                "only spot lights have cones",
            )?;
            not_for(
                span_of(&raw.outer_angle),
                "outer_angle",
                "only spot lights have cones",
            )?;
        }

        let position = match (&raw.position, raw.kind) {
            (None, RawLightType::Point | RawLightType::Spot) => {
                return Err(SceneError::invalid(
                    &self.path,
                    Some((line, 1)),
                    format!(
                        "light `{name}` is a {type_name} light without a `position`; add \
                         `position = [x, y, z]` (metres)"
                    ),
                ))
            }
            _ => self.vec3(&raw.position, &field("position"), Vec3::ZERO)?,
        };
        let direction = self.vec3(&raw.direction, &field("direction"), Vec3::NEG_Y)?;
        let Some(direction) = direction.try_normalize() else {
            let span = raw.direction.as_ref().map(|d| d.span()).unwrap_or_default();
            return Err(self.bad_value(
                &span,
                &field("direction"),
                "the direction the light travels, a non-zero vector",
                "e.g. [0, -1, 0] for a light shining straight down",
            ));
        };
        let color = match &raw.color {
            Some(c) => self.color3(c, &field("color"))?,
            None => Vec3::ONE,
        };
        let intensity = self.number(
            &raw.intensity,
            &field("intensity"),
            1.0,
            |x| x >= 0.0,
            "an intensity of 0 or more (it multiplies `color`)",
        )?;
        let range = self.number(
            &raw.range,
            &field("range"),
            DEFAULT_RANGE,
            |x| x > 0.0,
            "a range above 0 m (how far the light reaches)",
        )?;
        let kind = match raw.kind {
            RawLightType::Point => LightKind::Point,
            RawLightType::Directional => LightKind::Directional,
            RawLightType::Spot => {
                let outer_angle = self.number(
                    &raw.outer_angle,
                    &field("outer_angle"),
                    DEFAULT_SPOT_ANGLE,
                    |x| x > 0.0 && x < 180.0,
                    "the full outer cone angle in degrees, above 0 and below 180 (Unity's Spot Angle)",
                )?;
                let inner_angle = self.number(
                    &raw.inner_angle,
                    &field("inner_angle"),
                    default_inner_angle(outer_angle),
                    |x| (0.0..180.0).contains(&x),
                    "the full inner cone angle in degrees, from 0 to below 180 (Unity's Inner Spot Angle)",
                )?;
                if inner_angle > outer_angle {
                    let span = raw
                        .inner_angle
                        .as_ref()
                        .or(raw.outer_angle.as_ref())
                        .map(|v| v.span())
                        .unwrap_or_default();
                    return Err(self.error(
                        &span,
                        format!(
                            "light `{name}`: `outer_angle` ({outer_angle}°) is below `inner_angle` \
                             ({inner_angle}°), but the outer cone contains the inner one; make \
                             `outer_angle` at least `inner_angle` (both are full cone angles in degrees)"
                        ),
                    ));
                }
                LightKind::Spot {
                    inner_angle,
                    outer_angle,
                }
            }
        };
        let defaults = LightShadows::default();
        if raw.kind == RawLightType::Directional && raw.shadows == Some(true) {
            // URP shadows only the main directional light; an additional directional light
            // has no shadow map there either.
            return Err(SceneError::invalid(
                &self.path,
                Some((line, 1)),
                format!(
                    "light `{name}` is an additional directional light with `shadows = true`, but \
                     only the main light (`[light]`) casts directional shadows, as in URP; make it \
                     the scene's `[light]`, or remove `shadows` (see {DOCS})"
                ),
            ));
        }
        let shadows = LightShadows {
            enabled: raw.shadows.unwrap_or(defaults.enabled),
            strength: self.number(
                &raw.shadow_strength,
                &field("shadow_strength"),
                defaults.strength,
                |x| (0.0..=1.0).contains(&x),
                "a strength from 0 to 1",
            )?,
            resolution: self.integer(
                &raw.shadow_resolution,
                &field("shadow_resolution"),
                defaults.resolution,
                |x| (64..=4096).contains(&x) && x.is_power_of_two(),
                "a shadow tile size that is a power of two from 64 to 4096 texels (tiles pack \
                 into the shadow atlas without gaps only as powers of two)",
                "use e.g. 256, 512 or 1024",
            )?,
            depth_bias: self.number(
                &raw.depth_bias,
                &field("depth_bias"),
                defaults.depth_bias,
                |x| x >= 0.0,
                "0 or more shadow-map texels",
            )?,
            normal_bias: self.number(
                &raw.normal_bias,
                &field("normal_bias"),
                defaults.normal_bias,
                |x| x >= 0.0,
                "0 or more shadow-map texels",
            )?,
        };
        Ok(LightDesc {
            name,
            kind,
            position,
            direction,
            color,
            intensity,
            range,
            shadows,
            line,
        })
    }
}
