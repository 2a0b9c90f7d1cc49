//! The keywords the pipeline sets from the scene, as URP's renderer does: their names have one
//! owner (this module), which the graph compiler, materials and the renderer all use.

use std::collections::BTreeSet;

use penumbra_scene::{Scene, ShadowFilter};

/// The main light casts shadows from one cascade (URP's `_MAIN_LIGHT_SHADOWS`).
pub const MAIN_LIGHT_SHADOWS: &str = "_MAIN_LIGHT_SHADOWS";
/// The main light casts shadows from two to four cascades (URP's `_MAIN_LIGHT_SHADOWS_CASCADE`).
pub const MAIN_LIGHT_SHADOWS_CASCADE: &str = "_MAIN_LIGHT_SHADOWS_CASCADE";
/// Shadows are filtered (PCF) rather than hard (URP's `_SHADOWS_SOFT`).
pub const SHADOWS_SOFT: &str = "_SHADOWS_SOFT";

/// Every keyword the pipeline sets; materials cannot set them.
pub const PIPELINE_KEYWORDS: [&str; 3] =
    [MAIN_LIGHT_SHADOWS, MAIN_LIGHT_SHADOWS_CASCADE, SHADOWS_SOFT];

/// The pipeline's shadow keywords for a scene, as URP sets them: `_MAIN_LIGHT_SHADOWS` with one
/// cascade or `_MAIN_LIGHT_SHADOWS_CASCADE` with more (one exclusive set), `_SHADOWS_SOFT` when the
/// filter is soft. None when the main light casts no shadows.
pub fn pipeline_keywords(scene: &Scene) -> BTreeSet<String> {
    let mut keywords = BTreeSet::new();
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
