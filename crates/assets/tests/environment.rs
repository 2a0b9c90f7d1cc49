//! Environment lighting on the GPU: the SH ambient a lit surface gets, the skybox behind the
//! opaques, and URP's fallbacks without an environment, checked on exact float output (EXR, no
//! tonemapping) against the CPU bake (`penumbra_scene::environment`).

mod common;

use std::path::{Path, PathBuf};

use common::gpu;
use glam::Vec3;
use penumbra_render::{FramePass, OutputImage, OutputKind, RenderOptions, Renderer};

fn temp_dir(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("penumbra-environment-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes a linear float equirectangular EXR of `width` x `height` from f(x, y).
fn write_exr(path: &Path, width: u32, height: u32, f: impl Fn(u32, u32) -> Vec3) {
    let image = image::Rgb32FImage::from_fn(width, height, |x, y| {
        let c = f(x, y);
        image::Rgb([c.x, c.y, c.z])
    });
    image
        .save_with_format(path, image::ImageFormat::OpenExr)
        .unwrap();
}

const SIZE: u32 = 32;

/// Renders `scene_text` (written to `dir`) to float RGBA at SIZE x SIZE; returns the image,
/// the frame plan and the prepared scene's baked environment.
fn render(
    dir: &Path,
    scene_text: &str,
) -> (
    Vec<f32>,
    Vec<FramePass>,
    Option<std::sync::Arc<penumbra_scene::EnvironmentMap>>,
) {
    let path = dir.join("test.scene.toml");
    std::fs::write(&path, scene_text).unwrap();
    let scene = penumbra_scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let environment = prepared.environment.clone();
    let options = RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let mut renderer = Renderer::new(gpu());
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    let rgba = match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    };
    (rgba, res.frame_passes().to_vec(), environment)
}

fn pixel(rgba: &[f32], x: u32, y: u32) -> Vec3 {
    let i = ((y * SIZE + x) * 4) as usize;
    Vec3::new(rgba[i], rgba[i + 1], rgba[i + 2])
}

/// A camera looking straight down at a lit plane (normal +Y) of albedo ALBEDO filling the
/// view, with the main light off: each pixel is the ambient alone.
fn plane_scene(environment: &str, object_rotation: &str) -> String {
    format!(
        r#"
[camera]
projection = "orthographic"
size = 1.0
near = 0.1
far = 20.0
position = [0.0, 5.0, 0.0]
rotation = [-90.0, 0.0, 0.0]

[light]
intensity = 0.0
shadows = false

[ambient]
sky = [0.9, 0.1, 0.1]
equator = [0.1, 0.9, 0.1]
ground = [0.1, 0.1, 0.9]

{environment}

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = {SIZE}
height = {SIZE}

[materials.plane]
shader = "lit"
properties = {{ _ColorTint = [0.5, 0.25, 1.0], _Smoothness = 0.0 }}

[[objects]]
name = "plane"
mesh = "plane"
scale = [10.0, 1.0, 10.0]
rotation = {object_rotation}
material = "plane"
"#
    )
}

const ALBEDO: Vec3 = Vec3::new(0.5, 0.25, 1.0);

fn assert_close(got: Vec3, want: Vec3, tolerance: f32, what: &str) {
    assert!(
        (got - want).abs().max_element() <= tolerance,
        "{what}: got {got}, want {want}"
    );
}

#[test]
fn a_constant_environment_lights_a_plane_with_its_colour() {
    let dir = temp_dir("constant");
    let c = Vec3::new(0.3, 0.6, 1.5);
    write_exr(&dir.join("flat.exr"), 16, 8, |_, _| c);
    let environment = "[environment]\nequirect = \"flat.exr\"\nresolution = 64\n";
    let (rgba, plan, map) = render(&dir, &plane_scene(environment, "[0.0, 0.0, 0.0]"));
    assert!(map.is_some());
    // No skybox asked for: no skybox pass.
    assert!(!plan.contains(&FramePass::Skybox), "{plan:?}");
    for (x, y) in [(3, 3), (16, 16), (28, 20)] {
        assert_close(
            pixel(&rgba, x, y),
            c * ALBEDO,
            2e-4,
            "ambient = SH(n) x albedo",
        );
    }
}

#[test]
fn a_two_colour_sky_gives_the_analytic_sh_on_up_down_and_sideways_planes() {
    let dir = temp_dir("two-colour");
    let a = Vec3::new(1.0, 0.7, 0.2);
    let b = Vec3::new(0.1, 0.2, 0.4);
    write_exr(
        &dir.join("sky.exr"),
        64,
        32,
        |_, y| if y < 16 { a } else { b },
    );
    let environment = "[environment]\nequirect = \"sky.exr\"\nresolution = 64\n";
    // SH(n) = (a + b) / 2 + (a - b) / 2 n.y for this sky (environment.rs's unit test derives it).
    let analytic = |n: Vec3| (a + b) * 0.5 + (a - b) * (0.5 * n.y);
    // Plane normals +Y (as built), tilted 90 degrees about X (+Z, horizontal): the camera looks
    // straight down, so only the upward one is seen from above; the sideways one is seen edge
    // on, so it is lit from a camera looking along -Z instead.
    let (up, _, map) = render(&dir, &plane_scene(environment, "[0.0, 0.0, 0.0]"));
    let map = map.unwrap();
    let sh = |n: Vec3| penumbra_scene::environment::evaluate_sh(&map.sh, n);
    assert_close(sh(Vec3::Y), analytic(Vec3::Y), 1e-3, "CPU SH, +Y");
    assert_close(pixel(&up, 16, 16), sh(Vec3::Y) * ALBEDO, 2e-4, "GPU, +Y");
    assert_close(
        pixel(&up, 16, 16),
        a * ALBEDO,
        1e-3,
        "GPU, +Y: the upper colour",
    );
    // Flipped (180 degrees about X): the normal is -Y, facing away from the camera above, so
    // look from below instead.
    let below = plane_scene(environment, "[180.0, 0.0, 0.0]")
        .replace("position = [0.0, 5.0, 0.0]", "position = [0.0, -5.0, 0.0]")
        .replace(
            "rotation = [-90.0, 0.0, 0.0]",
            "rotation = [90.0, 0.0, 0.0]",
        );
    let (down, _, _) = render(&dir, &below);
    assert_close(
        pixel(&down, 16, 16),
        sh(Vec3::NEG_Y) * ALBEDO,
        2e-4,
        "GPU, -Y",
    );
    assert_close(
        pixel(&down, 16, 16),
        b * ALBEDO,
        1e-3,
        "GPU, -Y: the lower colour",
    );
    let side = plane_scene(environment, "[90.0, 0.0, 0.0]")
        .replace("position = [0.0, 5.0, 0.0]", "position = [0.0, 0.0, 5.0]")
        .replace("rotation = [-90.0, 0.0, 0.0]", "rotation = [0.0, 0.0, 0.0]");
    let (sideways, _, _) = render(&dir, &side);
    assert_close(
        pixel(&sideways, 16, 16),
        sh(Vec3::Z) * ALBEDO,
        2e-4,
        "GPU, +Z",
    );
    assert_close(
        pixel(&sideways, 16, 16),
        (a + b) * 0.5 * ALBEDO,
        1e-3,
        "GPU, +Z: the mean",
    );
}

#[test]
fn without_an_environment_the_ambient_stays_the_gradient() {
    let dir = temp_dir("gradient");
    let (rgba, plan, map) = render(&dir, &plane_scene("", "[0.0, 0.0, 0.0]"));
    assert!(map.is_none() && !plan.contains(&FramePass::Skybox));
    // Normal +Y: the sky colour exactly.
    assert_close(
        pixel(&rgba, 16, 16),
        Vec3::new(0.9, 0.1, 0.1) * ALBEDO,
        1e-5,
        "gradient sky",
    );
}

#[test]
fn the_skybox_fills_what_the_opaques_left_with_the_environment() {
    let dir = temp_dir("skybox");
    // A smooth panorama: red grows with longitude, green with latitude.
    write_exr(&dir.join("pano.exr"), 128, 64, |x, y| {
        Vec3::new(x as f32 / 128.0, y as f32 / 64.0, 0.25)
    });
    let text = format!(
        r#"
[camera]
projection = "perspective"
fov = 60.0
near = 0.1
far = 50.0
position = [0.0, 0.0, 0.0]
rotation = [0.0, 0.0, 0.0]

[light]
intensity = 0.0
shadows = false

[environment]
equirect = "pano.exr"
skybox = true
resolution = 64
intensity = 2.0
rotation = 30.0

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = {SIZE}
height = {SIZE}

[materials.quad]
shader = "lit"
properties = {{ _ColorTint = [1.0, 1.0, 1.0], _Smoothness = 0.0 }}

[[objects]]
name = "quad"
mesh = "quad"
position = [0.3, 0.0, -3.0]
scale = 0.6
material = "quad"
"#
    );
    let (rgba, plan, map) = render(&dir, &text);
    let map = map.unwrap();
    let forward = plan.iter().position(|p| *p == FramePass::Forward).unwrap();
    let skybox = plan.iter().position(|p| *p == FramePass::Skybox).unwrap();
    assert!(forward < skybox, "{plan:?}");
    // Pixel centres' view rays (fov 60, square): the sky there is the baked cube's mip 0,
    // which is the source turned 30 degrees and doubled.
    let tan = (30.0f32).to_radians().tan();
    for (x, y) in [(2u32, 2u32), (5, 27), (28, 30), (16, 4)] {
        let ndc_x = (x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0;
        let d = Vec3::new(ndc_x * tan, ndc_y * tan, -1.0).normalize();
        let want = map.sample(d, 0.0);
        // Rgba16Float storage: about 3 decimal digits.
        assert_close(
            pixel(&rgba, x, y),
            want,
            4e-3 * want.max_element().max(1.0),
            "skybox",
        );
    }
    // The quad (in front, at x = 0.3 m of 3 m) keeps its own lit colour: SH ambient x white
    // with normal +Z, not the sky (the depth test at the far plane).
    let quad = pixel(&rgba, 17, 16);
    let sh = penumbra_scene::environment::evaluate_sh(&map.sh, Vec3::Z);
    assert_close(quad, sh, 2e-4, "the quad in front of the sky");
}

#[test]
fn bad_environments_are_refused_naming_the_file_and_field() {
    let dir = temp_dir("bad");
    let load = |text: &str| {
        let path = dir.join("bad.scene.toml");
        std::fs::write(&path, text).unwrap();
        penumbra_scene::Scene::load(&path)
            .map_err(|e| e.to_string())
            .and_then(|s| {
                penumbra_assets::prepare(s)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            })
            .unwrap_err()
    };
    let missing = load("[environment]\nequirect = \"nowhere.hdr\"\n");
    for part in [
        "bad.scene.toml:2:",
        "environment.equirect",
        "nowhere.hdr",
        "cannot read",
    ] {
        assert!(missing.contains(part), "lacks `{part}`: {missing}");
    }
    std::fs::write(dir.join("garbage.hdr"), b"not an image").unwrap();
    let garbage = load("[environment]\nequirect = \"garbage.hdr\"\n");
    assert!(
        garbage.contains("garbage.hdr") && garbage.contains("cannot decode"),
        "{garbage}"
    );
    let five =
        load("[environment]\ncubemap = [\"a.png\", \"b.png\", \"c.png\", \"d.png\", \"e.png\"]\n");
    assert!(
        five.contains("environment.cubemap") && five.contains("lists 5") && five.contains("six"),
        "{five}"
    );
    for (name, w, h) in [("sq0.exr", 8, 8), ("wide.exr", 8, 4), ("sq16.exr", 16, 16)] {
        write_exr(&dir.join(name), w, h, |_, _| Vec3::ONE);
    }
    let faces = |odd: &str| {
        let mut list = vec!["sq0.exr"; 6];
        list[3] = odd;
        format!("[environment]\ncubemap = {list:?}\n")
    };
    let wide = load(&faces("wide.exr"));
    assert!(
        wide.contains("face 3 (-Y)") && wide.contains("wide.exr") && wide.contains("square"),
        "{wide}"
    );
    let mixed = load(&faces("sq16.exr"));
    assert!(
        mixed.contains("sq16.exr") && mixed.contains("same size"),
        "{mixed}"
    );
    let both = load("[environment]\nequirect = \"a.hdr\"\ncubemap = []\n");
    assert!(both.contains("keep one"), "{both}");
    let size = load("[environment]\nequirect = \"sq0.exr\"\nresolution = 100\n");
    assert!(
        size.contains("environment.resolution") && size.contains("power of two"),
        "{size}"
    );
}

/// Writes an unlit graph whose colour is one node's `Out` (its inputs left at their defaults).
fn write_node_graph(dir: &Path, name: &str, node: &str, inputs: serde_json::Value) {
    let graph = serde_json::json!({
        "format": 1, "kind": "unlit", "name": name,
        "nodes": [{"id": "n", "type": node, "inputs": inputs}],
        "outputs": {"Color": "n.Out"}
    });
    std::fs::write(dir.join(format!("{name}.graph.json")), graph.to_string()).unwrap();
}

#[test]
fn baked_gi_and_reflection_probe_nodes_read_the_environment() {
    let dir = temp_dir("nodes");
    let a = Vec3::new(1.0, 0.7, 0.2);
    let b = Vec3::new(0.1, 0.2, 0.4);
    write_exr(
        &dir.join("sky.exr"),
        64,
        32,
        |_, y| if y < 16 { a } else { b },
    );
    write_node_graph(&dir, "baked_gi", "BakedGI", serde_json::json!({}));
    write_node_graph(&dir, "probe", "ReflectionProbe", serde_json::json!({}));
    write_node_graph(
        &dir,
        "probe_rough",
        "ReflectionProbe",
        serde_json::json!({"LOD": 6.0}),
    );
    let environment = "[environment]\nequirect = \"sky.exr\"\nresolution = 64\n";
    let scene = |graph: &str| {
        plane_scene(environment, "[0.0, 0.0, 0.0]").replace(
            "shader = \"lit\"\nproperties = { _ColorTint = [0.5, 0.25, 1.0], _Smoothness = 0.0 }",
            &format!("graph = \"{graph}.graph.json\""),
        )
    };
    // Baked GI: SampleSH at the plane's normal (+Y), the upper colour.
    let (rgba, _, map) = render(&dir, &scene("baked_gi"));
    let map = map.unwrap();
    let sh = penumbra_scene::environment::evaluate_sh(&map.sh, Vec3::Y);
    assert_close(pixel(&rgba, 16, 16), sh, 2e-4, "BakedGI = SampleSH(+Y)");
    // Reflection Probe: the camera looks straight down at the unrotated plane, so
    // reflect(-V, N) is +Y: the cube's mip 0 there, the upper colour.
    let (rgba, _, _) = render(&dir, &scene("probe"));
    assert_close(
        pixel(&rgba, 16, 16),
        map.sample(Vec3::Y, 0.0),
        4e-3,
        "ReflectionProbe, LOD 0",
    );
    assert_close(
        pixel(&rgba, 16, 16),
        a,
        4e-3,
        "ReflectionProbe, LOD 0: the upper colour",
    );
    // LOD 6 (perceptual roughness 1): the prefiltered mip, a blend of both halves.
    let (rgba, _, _) = render(&dir, &scene("probe_rough"));
    let want = map.sample(Vec3::Y, 6.0);
    assert!((want - a).length() > 0.05, "mip 6 is blurred: {want}");
    assert_close(
        pixel(&rgba, 16, 16),
        want,
        4e-3 * want.max_element().max(1.0),
        "ReflectionProbe, LOD 6",
    );
}
