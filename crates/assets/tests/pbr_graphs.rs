//! The Lit stack's PBR workflows on the GPU: a metallic-workflow graph renders exactly what the
//! built-in `pbr` shader renders with the same values (both call penumbra::pbr::fragment_pbr,
//! so a slot wired to the wrong SurfaceData field shows), and a specular-workflow graph with
//! Specular = 0.04 equals a dielectric (metallic 0, whose F0 is 0.04 and diffuse share 0.96).
//! A spot and a point light beside the sun exercise the additional-light loop too.
//! Needs a GPU adapter (lavapipe on CPU-only machines); fails without one.

mod common;

use std::path::{Path, PathBuf};

use common::{gpu, render_scene_text};
use penumbra_render::GpuContext;
use serde_json::json;

const SIZE: u32 = 32;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("pbr-graphs-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Renders a plane with `material` (a TOML material table body) under a sun, a point and a
/// spot light, seen in perspective so every pixel has its own view and half vectors.
fn render(ctx: &GpuContext, dir: &Path, material: &str) -> Vec<f32> {
    let text = format!(
        r#"
[camera]
projection = "perspective"
fov = 80.0
near = 0.05
far = 20.0
position = [0.0, 1.5, 1.0]
target = [0.0, 0.0, -0.5]

[light]
direction = [-0.4, -1.0, -0.3]
color = [1.0, 0.95, 0.9]
intensity = 1.5
shadows = false

[[lights]]
type = "point"
position = [0.4, 0.4, -0.3]
color = [1.0, 0.5, 0.2]
intensity = 2.0
range = 2.0

[[lights]]
type = "spot"
position = [-0.5, 1.0, 0.0]
direction = [0.3, -1.0, -0.5]
color = [0.3, 0.6, 1.0]
intensity = 3.0
range = 4.0
inner_angle = 20.0
outer_angle = 50.0

[ambient]
sky = [0.3, 0.36, 0.46]
equator = [0.5, 0.2, 0.1]
ground = [0.12, 0.1, 0.09]

[settings]
hdr = true
tonemapping = "none"
msaa = 1
width = {SIZE}
height = {SIZE}

[materials.m]
{material}

[[objects]]
name = "plane"
mesh = "plane"
scale = [8.0, 1.0, 8.0]
material = "m"
"#
    );
    render_scene_text(ctx, &text, &dir.join("pbr.scene.toml")).0
}

fn write_graph(dir: &Path, name: &str, workflow: &str, outputs: serde_json::Value) {
    let graph = json!({
        "format": 1, "kind": "lit", "name": name,
        "settings": {"workflow": workflow},
        "outputs": outputs
    });
    std::fs::write(dir.join(format!("{name}.graph.json")), graph.to_string()).unwrap();
}

fn assert_same(a: &[f32], b: &[f32], what: &str) {
    let mut brightest: f32 = 0.0;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        brightest = brightest.max(*x);
        assert!(
            (x - y).abs() <= 1e-5 * x.abs().max(1.0),
            "{what}: pixel {} channel {}: {x} vs {y}",
            i / 4,
            i % 4
        );
    }
    // A black frame would make the comparison prove nothing.
    assert!(brightest > 0.2, "{what}: the frame is dark ({brightest})");
}

#[test]
fn metallic_workflow_graph_equals_the_builtin_pbr_shader() {
    let ctx = gpu();
    let dir = scratch("metallic");
    write_graph(
        &dir,
        "metal",
        "metallic",
        json!({"BaseColor": [0.8, 0.5, 0.3], "Metallic": 0.6, "Smoothness": 0.75, "Occlusion": 0.8, "Emission": [0.05, 0.0, 0.1]}),
    );
    let graph = render(&ctx, &dir, "graph = \"metal.graph.json\"");
    let builtin = render(
        &ctx,
        &dir,
        "shader = \"pbr\"\nproperties = { _BaseColor = [0.8, 0.5, 0.3, 1.0], _Metallic = 0.6, _Smoothness = 0.75, _OcclusionStrength = 0.2, _OcclusionMap = \"black\", _EmissionColor = [0.05, 0.0, 0.1] }",
    );
    assert_same(&graph, &builtin, "metallic graph vs pbr");
}

#[test]
fn specular_workflow_with_f0_004_equals_a_dielectric() {
    let ctx = gpu();
    let dir = scratch("specular");
    write_graph(
        &dir,
        "spec",
        "specular",
        json!({"BaseColor": [0.2, 0.6, 0.4], "Specular": [0.04, 0.04, 0.04], "Smoothness": 0.6}),
    );
    write_graph(
        &dir,
        "dielectric",
        "metallic",
        json!({"BaseColor": [0.2, 0.6, 0.4], "Metallic": 0.0, "Smoothness": 0.6}),
    );
    let specular = render(&ctx, &dir, "graph = \"spec.graph.json\"");
    let dielectric = render(&ctx, &dir, "graph = \"dielectric.graph.json\"");
    assert_same(&specular, &dielectric, "specular F0 0.04 vs metallic 0");
    // And the specular colour is used as F0: a coloured one changes the frame.
    write_graph(
        &dir,
        "tinted",
        "specular",
        json!({"BaseColor": [0.2, 0.6, 0.4], "Specular": [0.9, 0.3, 0.1], "Smoothness": 0.6}),
    );
    let tinted = render(&ctx, &dir, "graph = \"tinted.graph.json\"");
    let differs = tinted
        .iter()
        .zip(&specular)
        .filter(|(a, b)| (*a - *b).abs() > 0.01)
        .count();
    assert!(differs > 100, "a coloured F0 changed only {differs} values");
}

#[test]
fn workflow_errors_name_the_setting_and_the_block() {
    let dir = scratch("errors");
    let message = |name: &str, workflow: &str, outputs: serde_json::Value| {
        write_graph(&dir, name, workflow, outputs);
        match penumbra_graph::compile_file(&dir.join(format!("{name}.graph.json"))) {
            Ok(_) => panic!("{name}: must be refused"),
            Err(e) => e.to_string(),
        }
    };
    let m = message("metal_in_simple", "simple", json!({"Metallic": 1.0}));
    assert!(
        m.contains("`Metallic` is set") && m.contains("\"workflow\": \"metallic\""),
        "{m}"
    );
    let m = message(
        "specular_in_metallic",
        "metallic",
        json!({"Specular": [1, 1, 1]}),
    );
    assert!(
        m.contains("`Specular` is set") && m.contains("\"workflow\": \"specular\""),
        "{m}"
    );
    let m = message("unknown", "standard", json!({}));
    assert!(
        m.contains("`workflow` is `standard`") && m.contains("`simple`, `metallic`, `specular`"),
        "{m}"
    );
}
