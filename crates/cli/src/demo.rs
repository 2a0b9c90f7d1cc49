//! The built-in demo scene, embedded so `penumbra render` works from any folder.

use anyhow::{Context, Result};
use penumbra_scene::Scene;

const SCENE: &str = include_str!("../../../examples/scenes/demo.scene.toml");
const MODEL: &str = include_str!("../../../assets/models/demo_model.gltf");
const MODEL_ALBEDO: &[u8] = include_bytes!("../../../assets/models/demo_model_albedo.png");
const MODEL_NORMAL: &[u8] = include_bytes!("../../../assets/models/demo_model_normal.png");
/// The cel shader graph and the files it refers to, by name in examples/graphs/cel/.
const CEL_FILES: [(&str, &[u8]); 7] = [
    (
        "cel.graph.json",
        include_bytes!("../../../examples/graphs/cel/cel.graph.json"),
    ),
    (
        "cel_all_lights.graph.json",
        include_bytes!("../../../examples/graphs/cel/cel_all_lights.graph.json"),
    ),
    (
        "cel_light.subgraph.json",
        include_bytes!("../../../examples/graphs/cel/cel_light.subgraph.json"),
    ),
    (
        "main_lighting.subgraph.json",
        include_bytes!("../../../examples/graphs/cel/main_lighting.subgraph.json"),
    ),
    (
        "get_lighting.wgsl",
        include_bytes!("../../../examples/graphs/cel/get_lighting.wgsl"),
    ),
    (
        "lighting_ramp.png",
        include_bytes!("../../../examples/graphs/cel/lighting_ramp.png"),
    ),
    (
        "lighting_ramp_dark.png",
        include_bytes!("../../../examples/graphs/cel/lighting_ramp_dark.png"),
    ),
];

/// The outline shader (examples/shaders/outline/) the demo's Outlines feature draws with.
const OUTLINE_FILES: [(&str, &[u8]); 2] = [
    (
        "outline.shader.toml",
        include_bytes!("../../../examples/shaders/outline/outline.shader.toml"),
    ),
    (
        "outline.wgsl",
        include_bytes!("../../../examples/shaders/outline/outline.wgsl"),
    ),
];

/// Writes the demo's files to a cache folder (the scene refers to them by relative path, as
/// in the repository) and loads the scene from there.
pub fn load() -> Result<Scene> {
    let dir = std::env::temp_dir().join(format!("penumbra-demo-{}", env!("CARGO_PKG_VERSION")));
    let models = dir.join("assets/models");
    std::fs::create_dir_all(&models).with_context(|| format!("creating {}", models.display()))?;
    let scenes = dir.join("examples/scenes");
    std::fs::create_dir_all(&scenes).with_context(|| format!("creating {}", scenes.display()))?;
    put(&models.join("demo_model.gltf"), MODEL.as_bytes())?;
    put(&models.join("demo_model_albedo.png"), MODEL_ALBEDO)?;
    put(&models.join("demo_model_normal.png"), MODEL_NORMAL)?;
    let cel = dir.join("examples/graphs/cel");
    std::fs::create_dir_all(&cel).with_context(|| format!("creating {}", cel.display()))?;
    for (name, bytes) in CEL_FILES {
        put(&cel.join(name), bytes)?;
    }
    let outline = dir.join("examples/shaders/outline");
    std::fs::create_dir_all(&outline).with_context(|| format!("creating {}", outline.display()))?;
    for (name, bytes) in OUTLINE_FILES {
        put(&outline.join(name), bytes)?;
    }
    let path = scenes.join("demo.scene.toml");
    put(&path, SCENE.as_bytes())?;
    Ok(Scene::parse(SCENE, Some(&path))?)
}

/// Writes a demo file unless it already holds these bytes, through a file of this process's
/// own renamed into place: several `penumbra` processes share the folder, and none may read a
/// half-written file of another.
fn put(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    if std::fs::read(path).is_ok_and(|existing| existing == bytes) {
        return Ok(());
    }
    let file_name = path.file_name().and_then(|n| n.to_str()).unwrap_or("demo");
    let temp = path.with_file_name(format!(".{file_name}.{}.partial", std::process::id()));
    std::fs::write(&temp, bytes).with_context(|| format!("writing {}", temp.display()))?;
    std::fs::rename(&temp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
