//! Additional lights (`[[lights]]`: point, spot and directional, beside the main directional
//! `[light]`), and URP's attenuation terms for them, computed here once for the renderer's light
//! buffer and for tests. docs/scene-format.md documents the fields.

use glam::Vec3;

/// The most additional lights a scene may have (scene file and glTF lights together): URP's
/// limit of visible additional lights on desktop platforms with Forward+ (256). More is refused
/// with an error naming the first light over the limit.
pub const MAX_ADDITIONAL_LIGHTS: usize = 256;

/// Unity's default spot angle (full outer cone, degrees).
pub const DEFAULT_SPOT_ANGLE: f32 = 30.0;
/// Unity's default inner spot angle (full cone, degrees) for a new spot light.
pub const DEFAULT_INNER_SPOT_ANGLE: f32 = 21.80208;
/// Unity's default light range (metres).
pub const DEFAULT_RANGE: f32 = 10.0;

/// What kind of additional light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// A point light: all directions from `position`, out to `range`.
    Point,
    /// A spot light: a cone from `position` along `direction`, out to `range`.
    Spot {
        /// Full inner cone angle in degrees (Unity's Inner Spot Angle): full intensity inside.
        inner_angle: f32,
        /// Full outer cone angle in degrees (Unity's Spot Angle): nothing outside.
        outer_angle: f32,
    },
    /// An additional directional light (no position, no range).
    Directional,
}

impl LightKind {
    /// `point`, `spot` or `directional`, as in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            LightKind::Point => "point",
            LightKind::Spot { .. } => "spot",
            LightKind::Directional => "directional",
        }
    }
}

/// An additional light's shadow settings (point and spot lights: URP shadows no additional
/// directional light). A shadowed spot light renders into one tile of the additional-light
/// shadow atlas, a point light into six (docs/scene-format.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightShadows {
    /// Whether the light casts shadows.
    pub enabled: bool,
    /// 0 (no darkening) to 1 (full), as URP's light Shadow Strength.
    pub strength: f32,
    /// The light's shadow-map tile size in texels (per face for point lights), a power of two
    /// from 64 to 4096; the atlas scales tiles down when they do not all fit.
    pub resolution: u32,
    /// Depth bias in shadow-map texels (URP's per-light Depth Bias): texels of the light's
    /// frustum at its range, as URP's `GetShadowBias` measures them.
    pub depth_bias: f32,
    /// Normal bias in shadow-map texels (URP's per-light Normal Bias), measured as `depth_bias`.
    pub normal_bias: f32,
}

impl Default for LightShadows {
    /// Off, strength 1, 512 texels, 1 texel of each bias.
    fn default() -> Self {
        LightShadows {
            enabled: false,
            strength: 1.0,
            resolution: 512,
            depth_bias: 1.0,
            normal_bias: 1.0,
        }
    }
}

/// One additional light.
#[derive(Debug, Clone, PartialEq)]
pub struct LightDesc {
    /// A name for captures and errors (`light 3` when the file gives none; glTF lights are
    /// `object/light`).
    pub name: String,
    /// Point, spot or directional.
    pub kind: LightKind,
    /// World-space position, metres (unused by directional lights).
    pub position: Vec3,
    /// The direction the light travels (normalized; spot and directional lights). The shader
    /// library's `Light.direction` points the other way (towards the light), as in URP.
    pub direction: Vec3,
    /// Linear RGB colour.
    pub color: Vec3,
    /// Multiplies `color`.
    pub intensity: f32,
    /// Range in metres, above 0 (point and spot lights): nothing beyond it is lit.
    pub range: f32,
    /// Shadow settings.
    pub shadows: LightShadows,
    /// Where the light is declared (1-based line of its table; 0 for lights made in code or
    /// read from glTF files), for errors.
    pub line: usize,
}

impl LightDesc {
    /// A white point light of intensity 1 and Unity's default range at `position`.
    pub fn point(name: &str, position: Vec3) -> LightDesc {
        LightDesc {
            name: name.into(),
            kind: LightKind::Point,
            position,
            direction: Vec3::NEG_Y,
            color: Vec3::ONE,
            intensity: 1.0,
            range: DEFAULT_RANGE,
            shadows: LightShadows::default(),
            line: 0,
        }
    }

    /// URP's distance attenuation constant for this light (`_AdditionalLightsAttenuation.x`):
    /// `1 / max(range², 0.0001)` for point and spot lights, 0 for directional lights (which makes
    /// the smooth range factor 1).
    pub fn inverse_range_squared(&self) -> f32 {
        match self.kind {
            LightKind::Directional => 0.0,
            _ => 1.0 / (self.range * self.range).max(0.0001),
        }
    }

    /// URP's spot constants (`_AdditionalLightsAttenuation.zw`, from `GetSpotAngleAttenuation`):
    /// with `cos_outer = cos(outer / 2)` and `cos_inner = cos(inner / 2)`,
    /// `scale = 1 / max(0.001, cos_inner − cos_outer)` and `offset = −cos_outer · scale`.
    /// Point and directional lights get (0, 1): an angle attenuation of 1.
    pub fn spot_scale_offset(&self) -> (f32, f32) {
        match self.kind {
            LightKind::Spot {
                inner_angle,
                outer_angle,
            } => {
                let cos_outer = (outer_angle.to_radians() * 0.5).cos();
                let cos_inner = (inner_angle.to_radians() * 0.5).cos();
                let scale = 1.0 / (cos_inner - cos_outer).max(0.001);
                (scale, -cos_outer * scale)
            }
            _ => (0.0, 1.0),
        }
    }

    /// The light's colour times its intensity (URP's `finalColor`), linear.
    pub fn final_color(&self) -> Vec3 {
        self.color * self.intensity
    }
}

/// URP's `DistanceAttenuation(distanceSqr, distanceAttenuation)`: inverse square times the
/// lightmapper's smooth range window, `(1 / d²) · saturate(1 − (d² / range²)²)²`, where
/// `inverse_range_squared` is [`LightDesc::inverse_range_squared`]. `distance_squared` is
/// clamped below at URP's `HALF_MIN` (6.1e-5), as URP does before calling it.
pub fn distance_attenuation(distance_squared: f32, inverse_range_squared: f32) -> f32 {
    let d2 = distance_squared.max(HALF_MIN);
    let factor = d2 * inverse_range_squared;
    let smooth = (1.0 - factor * factor).clamp(0.0, 1.0);
    (1.0 / d2) * smooth * smooth
}

/// URP's `AngleAttenuation(spotDirection, lightDirection, spotAttenuation)`:
/// `saturate(dot(S, L) · scale + offset)²`, with `S` the spot's axis pointing back towards the
/// light (−`direction`), `L` the normalized direction from the surface to the light, and
/// (scale, offset) from [`LightDesc::spot_scale_offset`].
pub fn angle_attenuation(spot_towards_light: Vec3, to_light: Vec3, scale: f32, offset: f32) -> f32 {
    let a = (spot_towards_light.dot(to_light) * scale + offset).clamp(0.0, 1.0);
    a * a
}

/// URP's HALF_MIN, the smallest squared distance attenuation is computed for.
pub const HALF_MIN: f32 = 6.103_515_6e-5;

/// The full attenuation (distance × angle) URP's `GetAdditionalPerObjectLight` gives `light` at
/// `position`, and the direction from `position` towards the light.
pub fn light_attenuation_at(light: &LightDesc, position: Vec3) -> (f32, Vec3) {
    // URP stores a directional light's direction in the position with w = 0, so that
    // `position - p * w` is the vector towards the light for both kinds.
    let vector = match light.kind {
        LightKind::Directional => -light.direction,
        _ => light.position - position,
    };
    let d2 = vector.length_squared().max(HALF_MIN);
    let to_light = vector / d2.sqrt();
    let (scale, offset) = light.spot_scale_offset();
    let attenuation = distance_attenuation(d2, light.inverse_range_squared())
        * angle_attenuation(-light.direction, to_light, scale, offset);
    (attenuation, to_light)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_attenuation_is_inverse_square_inside_and_zero_at_range() {
        let light = LightDesc {
            range: 4.0,
            ..LightDesc::point("p", Vec3::ZERO)
        };
        let k = light.inverse_range_squared();
        assert_eq!(k, 1.0 / 16.0);
        // At 1 m: (1 - (1/16)^2)^2.
        let expected = (1.0f32 - (1.0 / 16.0f32).powi(2)).powi(2);
        assert!((distance_attenuation(1.0, k) - expected).abs() < 1e-7);
        assert_eq!(distance_attenuation(16.0, k), 0.0);
        assert_eq!(distance_attenuation(25.0, k), 0.0);
        // Directional: no falloff.
        assert_eq!(distance_attenuation(1.0, 0.0), 1.0);
    }

    #[test]
    fn spot_constants_give_one_inside_inner_and_zero_outside_outer() {
        let light = LightDesc {
            kind: LightKind::Spot {
                inner_angle: 40.0,
                outer_angle: 60.0,
            },
            direction: Vec3::NEG_Y,
            ..LightDesc::point("s", Vec3::Y)
        };
        let (scale, offset) = light.spot_scale_offset();
        let at = |degrees: f32| {
            let r = degrees.to_radians();
            let to_light = Vec3::new(-r.sin(), r.cos(), 0.0);
            angle_attenuation(Vec3::Y, to_light, scale, offset)
        };
        assert!((at(19.9) - 1.0).abs() < 1e-6);
        assert!((at(20.0) - 1.0).abs() < 1e-4);
        let mid = at(25.0);
        let cos = |d: f32| d.to_radians().cos();
        let linear = (cos(25.0) - cos(30.0)) / (cos(20.0) - cos(30.0));
        assert!((mid - linear * linear).abs() < 1e-5, "{mid}");
        assert_eq!(at(30.5), 0.0);
    }
}
