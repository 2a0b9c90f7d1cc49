//! Custom Lighting per light on the GPU: a lit graph whose Emission is a `per_light` SubGraph
//! node (a Lambert sub graph: Albedo x LightColor x DistanceAttenuation x ShadowAttenuation x
//! saturate(N.L)) gets, at every pixel, the sum of that formula over the main light and each
//! additional light that reaches the pixel, with URP's attenuation: checked against a CPU
//! evaluation with no main light and one point light, then with the main light and two point
//! lights. Needs a GPU adapter (lavapipe on CPU-only machines); fails without one.

mod common;

use std::path::{Path, PathBuf};

use common::{gpu, ground_points, render_scene_text, urp_distance_attenuation};
use glam::Vec3;
use penumbra_render::GpuContext;
use serde_json::json;

const SIZE: u32 = 32;
const ALBEDO: Vec3 = Vec3::new(0.8, 0.6, 0.3);

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("custom-lighting-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sub = json!({
        "format": 1, "kind": "subgraph", "name": "Lambert",
        "inputs": [
            {"name": "LightDirection", "type": "vector3", "default": [0, 1, 0]},
            {"name": "LightColor", "type": "vector3", "default": [0, 0, 0]},
            {"name": "DistanceAttenuation", "type": "float", "default": 1},
            {"name": "ShadowAttenuation", "type": "float", "default": 1},
            {"name": "Albedo", "type": "vector3", "default": [1, 1, 1]}
        ],
        "nodes": [
            {"id": "dir", "type": "Property", "property": "LightDirection"},
            {"id": "col", "type": "Property", "property": "LightColor"},
            {"id": "da", "type": "Property", "property": "DistanceAttenuation"},
            {"id": "sa", "type": "Property", "property": "ShadowAttenuation"},
            {"id": "alb", "type": "Property", "property": "Albedo"},
            {"id": "n", "type": "NormalVector", "space": "world"},
            {"id": "ndl", "type": "DotProduct"},
            {"id": "sat", "type": "Saturate"},
            {"id": "m1", "type": "Multiply"},
            {"id": "m2", "type": "Multiply"},
            {"id": "m3", "type": "Multiply"},
            {"id": "m4", "type": "Multiply"}
        ],
        "edges": [
            {"from": "n.Out", "to": "ndl.A"}, {"from": "dir.Out", "to": "ndl.B"},
            {"from": "ndl.Out", "to": "sat.In"},
            {"from": "col.Out", "to": "m1.A"}, {"from": "da.Out", "to": "m1.B"},
            {"from": "m1.Out", "to": "m2.A"}, {"from": "sa.Out", "to": "m2.B"},
            {"from": "m2.Out", "to": "m3.A"}, {"from": "sat.Out", "to": "m3.B"},
            {"from": "m3.Out", "to": "m4.A"}, {"from": "alb.Out", "to": "m4.B"}
        ],
        "outputs": [{"name": "Out", "type": "vector3", "from": "m4.Out"}]
    });
    std::fs::write(dir.join("lambert.subgraph.json"), sub.to_string()).unwrap();
    let graph = json!({
        "format": 1, "kind": "lit", "name": "Toon",
        "nodes": [
            {"id": "albedo", "type": "Color", "value": [ALBEDO.x, ALBEDO.y, ALBEDO.z, 1.0]},
            {"id": "lights", "type": "SubGraph", "graph": "lambert.subgraph.json", "per_light": true}
        ],
        "edges": [{"from": "albedo.Out", "to": "lights.Albedo"}],
        "outputs": {"BaseColor": [0, 0, 0], "Emission": "lights.Out"}
    });
    std::fs::write(dir.join("toon.graph.json"), graph.to_string()).unwrap();
    dir
}

struct Point {
    position: Vec3,
    color: Vec3,
    range: f32,
}

/// The frame and the ground point under each pixel centre.
fn render(ctx: &GpuContext, dir: &Path, sun: f32, points: &[Point]) -> (Vec<f32>, Vec<Vec3>) {
    let lights: String = points
        .iter()
        .map(|p| {
            format!(
                "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\ncolor = [{}, {}, {}]\nintensity = 1.0\nrange = {}\n\n",
                p.position.x, p.position.y, p.position.z, p.color.x, p.color.y, p.color.z, p.range
            )
        })
        .collect();
    let text = format!(
        r#"
[camera]
projection = "perspective"
fov = 80.0
near = 0.05
far = 500.0
position = [0.0, 2.0, 1.5]
target = [0.0, 0.0, -0.5]

[light]
direction = [-0.3, -1.0, -0.2]
color = [1.0, 0.9, 0.8]
intensity = {sun}
shadows = false

[ambient]
color = 0.0

[settings]
hdr = true
tonemapping = "none"
msaa = 1
width = {SIZE}
height = {SIZE}

{lights}
[materials.m]
graph = "toon.graph.json"

[[objects]]
name = "plane"
mesh = "plane"
scale = [400.0, 1.0, 400.0]
material = "m"
"#
    );
    let (rgba, camera) = render_scene_text(ctx, &text, &dir.join("lights.scene.toml"));
    let points = ground_points(&camera, SIZE)
        .into_iter()
        .map(|p| p.expect("every pixel sees the plane"))
        .collect();
    (rgba, points)
}

/// The Lambert sub graph summed over the lights, with URP's distance attenuation.
fn expected(sun: f32, points: &[Point], p: Vec3) -> Vec3 {
    let n = Vec3::Y;
    let l = -Vec3::new(-0.3, -1.0, -0.2).normalize();
    let mut sum = ALBEDO * Vec3::new(1.0, 0.9, 0.8) * sun * n.dot(l).clamp(0.0, 1.0);
    for point in points {
        let to_light = point.position - p;
        let attenuation = urp_distance_attenuation(to_light.length_squared(), point.range);
        sum += ALBEDO * point.color * attenuation * n.dot(to_light.normalize()).clamp(0.0, 1.0);
    }
    sum
}

fn check(sun: f32, points: &[Point], what: &str) {
    let ctx = gpu();
    let dir = scratch(what);
    let (rgba, positions) = render(&ctx, &dir, sun, points);
    let mut lit = 0;
    for (i, p) in positions.iter().enumerate() {
        let want = expected(sun, points, *p);
        let got = Vec3::from_slice(&rgba[i * 4..i * 4 + 3]);
        if want.max_element() > 0.05 {
            lit += 1;
        }
        assert!(
            (got - want).abs().max_element() <= 2e-4 * want.max_element().max(1.0),
            "{what}: pixel {i} at {p}: got {got}, want {want}"
        );
    }
    assert!(lit > 50, "{what}: only {lit} pixels lit");
}

#[test]
fn one_point_light_and_no_main_light_gives_the_sub_graphs_formula() {
    check(
        0.0,
        &[Point {
            position: Vec3::new(0.2, 0.6, -0.4),
            color: Vec3::new(1.5, 0.7, 0.3),
            range: 2.5,
        }],
        "one-point",
    );
}

#[test]
fn main_light_and_two_point_lights_are_summed() {
    check(
        0.8,
        &[
            Point {
                position: Vec3::new(-0.6, 0.5, -0.2),
                color: Vec3::new(0.2, 0.6, 1.4),
                range: 1.8,
            },
            Point {
                position: Vec3::new(0.7, 0.4, -0.9),
                color: Vec3::new(1.2, 0.3, 0.2),
                range: 1.5,
            },
        ],
        "three-lights",
    );
}

#[test]
fn per_light_sub_graph_without_the_light_inputs_is_refused() {
    let dir = scratch("refused");
    let sub = json!({
        "format": 1, "kind": "subgraph", "name": "NoLight",
        "inputs": [{"name": "LightColor", "type": "vector3", "default": [0, 0, 0]}],
        "nodes": [{"id": "c", "type": "Property", "property": "LightColor"}],
        "outputs": [{"name": "Out", "type": "vector3", "from": "c.Out"}]
    });
    std::fs::write(dir.join("nolight.subgraph.json"), sub.to_string()).unwrap();
    let graph = json!({
        "format": 1, "kind": "lit", "name": "Bad",
        "nodes": [{"id": "lights", "type": "SubGraph", "graph": "nolight.subgraph.json", "per_light": true}],
        "outputs": {"Emission": "lights.Out"}
    });
    std::fs::write(dir.join("bad.graph.json"), graph.to_string()).unwrap();
    let message = match penumbra_graph::compile_file(&dir.join("bad.graph.json")) {
        Ok(_) => panic!("a per-light sub graph without LightDirection must be refused"),
        Err(e) => e.to_string(),
    };
    assert!(
        message.contains("no input `LightDirection`") && message.contains("lights"),
        "{message}"
    );
}

/// The shipped cel_all_lights graph with a step ramp (black below u = 0.5, white above), no
/// main light, no ambient and one point light: every pixel away from the step equals the ramp
/// formula for that light, (Tint x ramp(diffuse) + ramp(specular)) x light colour, with
/// diffuse = saturate(N.L) x attenuation and specular = N.H^max(100 s, 0.01) x diffuse x
/// attenuation (Use Fresnel off), URP's point-light attenuation.
#[test]
fn cel_all_lights_ramps_a_point_light_by_the_cel_formula() {
    let ctx = gpu();
    let dir = scratch("cel");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for file in [
        "cel_all_lights.graph.json",
        "cel_light.subgraph.json",
        "lighting_ramp.png",
    ] {
        std::fs::copy(repo.join("examples/graphs/cel").join(file), dir.join(file)).unwrap();
    }
    let mut ramp = image::RgbaImage::new(128, 2);
    for (x, _, pixel) in ramp.enumerate_pixels_mut() {
        let v = if x < 64 { 0 } else { 255 };
        *pixel = image::Rgba([v, v, v, 255]);
    }
    ramp.save(dir.join("step_ramp.png")).unwrap();
    let tint = Vec3::new(0.8, 0.5, 0.3);
    let light = Vec3::new(0.1, 0.7, -0.3);
    let color = Vec3::new(1.2, 0.9, 0.6);
    let range = 3.0;
    let text = format!(
        r#"
[camera]
projection = "perspective"
fov = 80.0
near = 0.05
far = 500.0
position = [0.0, 2.0, 1.5]
target = [0.0, 0.0, -0.5]

[light]
intensity = 0.0
shadows = false

[ambient]
color = 0.0

[settings]
hdr = true
tonemapping = "none"
msaa = 1
width = {SIZE}
height = {SIZE}

[[lights]]
type = "point"
position = [{}, {}, {}]
color = [{}, {}, {}]
intensity = 1.0
range = {range}

[materials.m]
graph = "cel_all_lights.graph.json"
properties = {{ _Tint = [{}, {}, {}, 1.0], _Smoothness = 0.3, _LightRamp = "step_ramp.png" }}
disabled_keywords = ["FRESNEL_ON"]

[[objects]]
name = "plane"
mesh = "plane"
scale = [400.0, 1.0, 400.0]
material = "m"
"#,
        light.x, light.y, light.z, color.x, color.y, color.z, tint.x, tint.y, tint.z
    );
    let (rgba, camera) = render_scene_text(&ctx, &text, &dir.join("cel.scene.toml"));
    let ramp_of = |u: f32| -> Option<f32> {
        // Away from the step (and the bump default's slight tilt of the normal): 0 or 1.
        if u < 0.47 {
            Some(0.0)
        } else if u > 0.53 {
            Some(1.0)
        } else {
            None
        }
    };
    let (mut checked, mut both_on) = (0, 0);
    for (i, p) in ground_points(&camera, SIZE).into_iter().enumerate() {
        let p = p.expect("every pixel sees the plane");
        let to_light = light - p;
        let attenuation = urp_distance_attenuation(to_light.length_squared(), range);
        let l = to_light.normalize();
        let v = (camera.position - p).normalize();
        let h = (l + v).normalize();
        let diffuse = l.y.clamp(0.0, 1.0) * attenuation;
        let specular = h.y.clamp(0.0, 1.0).powf((0.3f32 * 100.0).max(0.01)) * diffuse * attenuation;
        let (Some(rd), Some(rs)) = (ramp_of(diffuse), ramp_of(specular)) else {
            continue;
        };
        let want = (tint * rd + Vec3::splat(rs)) * color;
        let at = i * 4;
        let got = Vec3::from_slice(&rgba[at..at + 3]);
        assert!(
            (got - want).abs().max_element() <= 1e-3,
            "pixel {i} at {p}: got {got}, want {want} (diffuse {diffuse}, specular {specular})"
        );
        checked += 1;
        if rd == 1.0 && rs == 1.0 {
            both_on += 1;
        }
    }
    assert!(
        checked > 500 && both_on > 5,
        "{checked} pixels checked, {both_on} with both ramps lit"
    );
}
