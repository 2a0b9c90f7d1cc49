//! The keywords the pipeline sets from the scene, as URP's renderer does: their names have one
//! owner (this module), which the graph compiler, materials and the renderer all use.

use std::collections::BTreeSet;

use penumbra_scene::{LightDesc, MaterialQuality, Scene, ShadowFilter};

/// The main light casts shadows from one cascade (URP's `_MAIN_LIGHT_SHADOWS`).
pub const MAIN_LIGHT_SHADOWS: &str = "_MAIN_LIGHT_SHADOWS";
/// The main light casts shadows from two to four cascades (URP's `_MAIN_LIGHT_SHADOWS_CASCADE`).
pub const MAIN_LIGHT_SHADOWS_CASCADE: &str = "_MAIN_LIGHT_SHADOWS_CASCADE";
/// Shadows are filtered (PCF) rather than hard (URP's `_SHADOWS_SOFT`).
pub const SHADOWS_SOFT: &str = "_SHADOWS_SOFT";

/// The scene has additional lights, shaded through the clustered light list (URP 17.1's
/// `_CLUSTER_LIGHT_LOOP`; URP 14-16 called its clustered loop `_FORWARD_PLUS`).
pub const CLUSTER_LIGHT_LOOP: &str = "_CLUSTER_LIGHT_LOOP";
/// A point or spot light casts shadows (URP's `_ADDITIONAL_LIGHT_SHADOWS`): the library's
/// additional-light loop samples the shadow atlas.
pub const ADDITIONAL_LIGHT_SHADOWS: &str = "_ADDITIONAL_LIGHT_SHADOWS";
/// The scene has an enabled Screen Space Ambient Occlusion feature (URP's
/// `_SCREEN_SPACE_OCCLUSION`): the lit shaders read the occlusion texture.
pub const SCREEN_SPACE_OCCLUSION: &str = "_SCREEN_SPACE_OCCLUSION";

/// The reference of Unity's built-in Material Quality enum keyword (Shader Graph's Material
/// Quality Keyword node): its entries' keywords are `MATERIAL_QUALITY_HIGH`, `_MEDIUM`, `_LOW`.
pub const MATERIAL_QUALITY: &str = "MATERIAL_QUALITY";
/// Material Quality High (the scene setting `material_quality = "high"`, the default).
pub const MATERIAL_QUALITY_HIGH: &str = "MATERIAL_QUALITY_HIGH";
/// Material Quality Medium.
pub const MATERIAL_QUALITY_MEDIUM: &str = "MATERIAL_QUALITY_MEDIUM";
/// Material Quality Low.
pub const MATERIAL_QUALITY_LOW: &str = "MATERIAL_QUALITY_LOW";
/// The Material Quality keywords in Unity's entry order (High, Medium, Low): one
/// `multi_compile` set, so a pass that tests them has three variants per other combination.
pub const MATERIAL_QUALITY_KEYWORDS: [&str; 3] = [
    MATERIAL_QUALITY_HIGH,
    MATERIAL_QUALITY_MEDIUM,
    MATERIAL_QUALITY_LOW,
];

/// Every keyword the pipeline sets; materials cannot set them.
pub const PIPELINE_KEYWORDS: [&str; 9] = [
    MAIN_LIGHT_SHADOWS,
    MAIN_LIGHT_SHADOWS_CASCADE,
    SHADOWS_SOFT,
    CLUSTER_LIGHT_LOOP,
    ADDITIONAL_LIGHT_SHADOWS,
    SCREEN_SPACE_OCCLUSION,
    MATERIAL_QUALITY_HIGH,
    MATERIAL_QUALITY_MEDIUM,
    MATERIAL_QUALITY_LOW,
];

/// The keyword of a Material Quality level.
pub fn material_quality_keyword(quality: MaterialQuality) -> &'static str {
    match quality {
        MaterialQuality::High => MATERIAL_QUALITY_HIGH,
        MaterialQuality::Medium => MATERIAL_QUALITY_MEDIUM,
        MaterialQuality::Low => MATERIAL_QUALITY_LOW,
    }
}

/// The pipeline's keywords for a scene and its additional lights (the scene file's and its
/// glTF files'), as URP sets them: `_MAIN_LIGHT_SHADOWS` with one cascade or
/// `_MAIN_LIGHT_SHADOWS_CASCADE` with more (one exclusive set) and `_SHADOWS_SOFT` when the
/// filter is soft, when the main light casts shadows; `_CLUSTER_LIGHT_LOOP` when there are
/// additional lights, `_ADDITIONAL_LIGHT_SHADOWS` when one of them has `shadows = true` (with
/// `_SHADOWS_SOFT` when the filter is soft, the main light shadowed or not); and
/// the `MATERIAL_QUALITY_*` keyword of the scene's `material_quality`; and
/// `_SCREEN_SPACE_OCCLUSION` when an SSAO render feature is enabled.
pub fn pipeline_keywords(scene: &Scene, lights: &[LightDesc]) -> BTreeSet<String> {
    let mut keywords = BTreeSet::new();
    if scene.render_features.iter().any(|f| f.ssao().is_some()) {
        keywords.insert(SCREEN_SPACE_OCCLUSION.to_string());
    }
    keywords.insert(material_quality_keyword(scene.settings.material_quality).to_string());
    if !lights.is_empty() {
        keywords.insert(CLUSTER_LIGHT_LOOP.to_string());
    }
    let additional_shadows = lights.iter().any(|l| l.shadows.enabled);
    if additional_shadows {
        keywords.insert(ADDITIONAL_LIGHT_SHADOWS.to_string());
        // URP's soft-shadow keyword covers the additional lights' shadows too.
        if scene.shadows.filter != ShadowFilter::Hard {
            keywords.insert(SHADOWS_SOFT.to_string());
        }
    }
    if scene.main_light.shadows {
        keywords.insert(
            if scene.shadows.cascade_count <= 1 {
                MAIN_LIGHT_SHADOWS
            } else {
                MAIN_LIGHT_SHADOWS_CASCADE
            }
            .to_string(),
        );
        if scene.shadows.filter != ShadowFilter::Hard {
            keywords.insert(SHADOWS_SOFT.to_string());
        }
    }
    keywords
}
