//! URP's fog on the GPU: a plane seen in perspective, every pixel against
//! mix(fog colour, colour, intensity(view depth)) with the three modes' formulas, for an Unlit
//! graph (constant colour: the unfogged value is exact) and the built-in `pbr` shader (its
//! fogged frame against its own unfogged frame). Needs a GPU adapter (lavapipe on CPU-only
//! machines); fails without one.

mod common;

use std::path::{Path, PathBuf};

use common::{gpu, ground_points, render_scene_text};
use glam::Vec3;
use penumbra_render::GpuContext;
use serde_json::json;

const SIZE: u32 = 32;
const COLOR: Vec3 = Vec3::new(0.9, 0.4, 0.1);
const FOG: Vec3 = Vec3::new(0.3, 0.5, 0.8);

fn scratch() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fog");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("flat.graph.json"),
        json!({"format": 1, "kind": "unlit", "name": "flat", "outputs": {"Color": COLOR.to_array()}})
            .to_string(),
    )
    .unwrap();
    dir
}

/// The frame and, per pixel, the view depth of the ground point under its centre.
fn render(ctx: &GpuContext, dir: &Path, fog: &str, material: &str) -> (Vec<f32>, Vec<f32>) {
    let text = format!(
        r#"
[camera]
projection = "perspective"
fov = 70.0
near = 0.1
far = 1000.0
position = [0.0, 1.0, 2.0]
target = [0.0, 0.0, -6.0]

[light]
direction = [-0.3, -1.0, -0.4]
shadows = false

[settings]
hdr = true
tonemapping = "none"
msaa = 1
clear_color = [0.0, 0.0, 0.0, 1.0]
width = {SIZE}
height = {SIZE}

{fog}

[materials.m]
{material}

[[objects]]
name = "plane"
mesh = "plane"
scale = [600.0, 1.0, 600.0]
material = "m"
"#
    );
    let (rgba, camera) = render_scene_text(ctx, &text, &dir.join("fog.scene.toml"));
    let view = camera.view_matrix();
    let depths = ground_points(&camera, SIZE)
        .into_iter()
        // -1 for the sky: no plane under this pixel.
        .map(|p| p.map_or(-1.0, |p| -(view * p.extend(1.0)).z))
        .collect();
    (rgba, depths)
}

fn intensity(mode: &str, z: f32) -> f32 {
    match mode {
        "linear" => ((20.0 - z) / (20.0 - 2.0)).clamp(0.0, 1.0),
        "exponential" => (-0.15 * z).exp(),
        _ => (-(0.15 * z) * (0.15 * z)).exp(),
    }
}

fn fog_table(mode: &str) -> String {
    format!(
        "[fog]\nmode = \"{mode}\"\ncolor = [{}, {}, {}]\nstart = 2.0\nend = 20.0\ndensity = 0.15\n",
        FOG.x, FOG.y, FOG.z
    )
}

#[test]
fn unlit_graph_fog_matches_urps_three_modes() {
    let ctx = gpu();
    let dir = scratch();
    for mode in ["linear", "exponential", "exponential_squared"] {
        let (rgba, depths) = render(&ctx, &dir, &fog_table(mode), "graph = \"flat.graph.json\"");
        let (mut near_seen, mut far_seen) = (false, false);
        for (i, z) in depths.iter().enumerate() {
            if *z < 0.0 {
                continue;
            }
            let f = intensity(mode, *z);
            near_seen |= f > 0.6;
            far_seen |= f < 0.3;
            let want = FOG.lerp(COLOR, f);
            let got = Vec3::from_slice(&rgba[i * 4..i * 4 + 3]);
            assert!(
                (got - want).abs().max_element() <= 2e-4,
                "{mode}: pixel {i} at depth {z}: got {got}, want {want} (intensity {f})"
            );
        }
        assert!(
            near_seen && far_seen,
            "{mode}: the view must span thin and thick fog"
        );
    }
}

#[test]
fn hand_written_pbr_shader_fogs_its_lit_colour() {
    let ctx = gpu();
    let dir = scratch();
    let material =
        "shader = \"pbr\"\nproperties = { _BaseColor = [0.6, 0.5, 0.4, 1.0], _Smoothness = 0.4 }";
    let (clear, _) = render(&ctx, &dir, "", material);
    let (fogged, depths) = render(&ctx, &dir, &fog_table("exponential"), material);
    for (i, z) in depths.iter().enumerate() {
        if *z < 0.0 {
            continue;
        }
        let lit = Vec3::from_slice(&clear[i * 4..i * 4 + 3]);
        let want = FOG.lerp(lit, intensity("exponential", *z));
        let got = Vec3::from_slice(&fogged[i * 4..i * 4 + 3]);
        assert!(
            (got - want).abs().max_element() <= 2e-4 * want.max_element().max(1.0),
            "pixel {i} at depth {z}: got {got}, want {want}"
        );
    }
}

#[test]
fn bad_fog_is_refused_naming_the_field() {
    for (text, needle) in [
        (
            "[fog]\nstart = 10.0\nend = 5.0\n",
            "`fog.end` (5) must be beyond `fog.start` (10)",
        ),
        (
            "[fog]\nmode = \"exponential\"\ndensity = -1.0\n",
            "fog.density",
        ),
        ("[fog]\nmode = \"exp\"\n", "exponential_squared"),
        ("[fog]\ncolor = [-1, 0, 0]\n", "fog.color"),
    ] {
        let e = penumbra_scene::Scene::parse(text, Some(Path::new("f.scene.toml")))
            .err()
            .unwrap_or_else(|| panic!("must be refused: {text}"))
            .to_string();
        assert!(
            e.contains("f.scene.toml") && e.contains(needle),
            "{text}: {e}"
        );
    }
}
