//! The long-lived Renderer kept warm across edits, as the editor uses it: prepare the demo scene,
//! render; change one material value (its uniform block is rewritten, no pipeline or variant is
//! built); change one material's graph (only the pipeline of the pass that changed is built).

mod common;

use std::path::{Path, PathBuf};

use common::gpu;
use penumbra_render::{OutputImage, OutputKind, RenderOptions, Renderer, SceneResources};
use penumbra_shader::MaterialValue;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn float_image(renderer: &Renderer, res: &SceneResources) -> Vec<f32> {
    match renderer.read_output(res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    }
}

/// A copy of examples/graphs/cel in a temporary folder, so a test can edit it in place (an
/// edited graph keeps its path, as in the editor).
fn cel_copy() -> PathBuf {
    let source = repo().join("examples/graphs/cel");
    let dir = std::env::temp_dir().join(format!("penumbra-renderer-cel-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(&source).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dir.join(entry.file_name())).unwrap();
    }
    dir.join("cel.graph.json")
}

/// Sets the cel graph's gloss Multiply constant B: only the ForwardLit pass's WGSL changes (the
/// specular exponent), not the ShadowCaster's.
fn set_gloss(path: &Path, gloss: f64) {
    let mut graph: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let gloss_node = graph["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["id"] == "gloss")
        .expect("the cel graph has a gloss node");
    gloss_node["inputs"]["B"] = serde_json::json!(gloss);
    std::fs::write(path, serde_json::to_string_pretty(&graph).unwrap()).unwrap();
}

#[test]
fn a_warm_renderer_rewrites_values_and_builds_only_the_changed_pipeline() {
    let mut renderer = Renderer::new(gpu());
    // The demo with its cel materials reading a copy of the graph that the test edits later.
    let cel = cel_copy();
    let scene_path = repo().join("examples/scenes/demo.scene.toml");
    // The demo's cel materials use cel_all_lights; this test edits the main-light cel graph's
    // gloss node, so they read a copy of that one. The additional lights are left out: their
    // white specular on the cube would keep a trace of green and blue in the tint check below.
    let full = std::fs::read_to_string(&scene_path).unwrap();
    let (before_lights, rest) = full
        .split_once("# ---- additional lights")
        .expect("the demo marks its additional lights");
    let (_, after_lights) = rest
        .split_once("# ---- end of additional lights")
        .expect("the demo marks the end of its additional lights");
    let text = format!("{before_lights}{after_lights}").replace(
        "\"../graphs/cel/cel_all_lights.graph.json\"",
        &format!("{:?}", cel.display().to_string()),
    );
    assert!(text.contains(&format!("{:?}", cel.display().to_string())));
    let scene =
        penumbra_scene::Scene::parse(&text, Some(&scene_path)).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = RenderOptions {
        width: 160,
        height: 90,
        msaa: 1,
        ..RenderOptions::from_scene(&prepared.scene, OutputKind::Exr)
    };
    let mut res = renderer.prepare(prepared, options).unwrap();
    renderer.render(&mut res);
    let first = float_image(&renderer, &res);
    let prepared_counters = renderer.counters();
    assert!(prepared_counters.pipelines_created >= 4);

    // One value: the blue my_lit cube's tint becomes pure red.
    let blue = res
        .prepared
        .materials
        .iter()
        .position(|m| m.material.name == "blue")
        .expect("the demo has a `blue` material");
    renderer
        .set_material_value(
            &mut res,
            blue,
            "_ColorTint",
            MaterialValue::Vector([1.0, 0.0, 0.0, 1.0]),
        )
        .unwrap();
    renderer.render(&mut res);
    let tinted = float_image(&renderer, &res);
    let after_value = renderer.counters();
    assert_eq!(
        after_value.pipelines_created,
        prepared_counters.pipelines_created
    );
    assert_eq!(
        after_value.variants_composed,
        prepared_counters.variants_composed
    );
    assert_eq!(
        after_value.material_bind_groups,
        prepared_counters.material_bind_groups
    );
    assert_eq!(
        after_value.material_writes,
        prepared_counters.material_writes + 1
    );
    // The cube's pixels lost their green and blue; nothing else changed.
    let mut changed = 0;
    for (before, now) in first.chunks(4).zip(tinted.chunks(4)) {
        if before != now {
            changed += 1;
            assert!(
                now[1] < 1e-6 && now[2] < 1e-6,
                "a tinted pixel kept green or blue: {now:?}"
            );
            assert!(
                before[2] > 0.01,
                "a pixel that was not blue changed: {before:?}"
            );
        }
    }
    assert!(changed > 100, "only {changed} pixels changed with the tint");

    // One material's graph: the red sphere's cel graph with another gloss constant.
    let red = res
        .prepared
        .materials
        .iter()
        .position(|m| m.material.name == "red")
        .expect("the demo has a `red` material");
    set_gloss(&cel, 20.0);
    let edited = penumbra_assets::load_shader(&penumbra_scene::ShaderRef::Graph(cel.clone()))
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.set_material_shader(&mut res, red, edited).unwrap();
    renderer.render(&mut res);
    let regraphed = float_image(&renderer, &res);
    let after_graph = renderer.counters();
    assert_eq!(
        after_graph.pipelines_created,
        after_value.pipelines_created + 1,
        "only the edited ForwardLit pass needs a pipeline; the ShadowCaster is unchanged"
    );
    assert_eq!(
        after_graph.variants_composed,
        after_value.variants_composed + 1
    );
    assert_ne!(
        regraphed, tinted,
        "a different specular exponent changes the sphere's highlight"
    );
}
