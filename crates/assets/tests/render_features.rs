//! Render Objects features on the GPU: where they run in the frame, what they draw (a capture's
//! events), stencil masking, renderer layer masks, and the inverted-hull outline's width in
//! screen pixels, on exact float output (EXR, no tonemapping).

mod common;

use std::path::{Path, PathBuf};

use common::gpu;
use penumbra_render::{
    FramePass, OutputImage, OutputKind, RenderOptions, Renderer, SceneResources,
};
use serde_json::json;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "penumbra-render-features-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped outline shader (examples/shaders/outline).
fn outline_shader() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/shaders/outline/outline.shader.toml")
        .display()
        .to_string()
}

/// Writes an unlit graph of one constant colour.
fn write_unlit(dir: &Path, name: &str, color: [f32; 3]) {
    let graph = json!({
        "format": 1, "kind": "unlit", "name": name,
        "outputs": {"Color": color, "Alpha": 1.0}
    });
    std::fs::write(dir.join(format!("{name}.graph.json")), graph.to_string()).unwrap();
}

/// Prepares a scene text (written into `dir`, so its relative paths resolve there).
fn prepare(dir: &Path, text: &str) -> (Renderer, SceneResources) {
    let path = dir.join("test.scene.toml");
    let scene = penumbra_scene::Scene::parse(text, Some(&path)).unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let mut renderer = Renderer::new(gpu());
    let res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    (renderer, res)
}

/// Renders one frame and reads it back as float RGBA.
fn render(renderer: &mut Renderer, res: &mut SceneResources) -> Vec<f32> {
    renderer.render(res);
    match renderer.read_output(res).unwrap() {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    }
}

fn pixel(rgba: &[f32], width: u32, x: u32, y: u32) -> [f32; 3] {
    let i = ((y * width + x) * 4) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2]]
}

/// An orthographic 64 x 16 view of the z = 0 plane (1 unit = 8 px), no lights or shadows.
const ORTHO_HEADER: &str = r#"
[camera]
projection = "orthographic"
size = 1.0
near = 0.1
far = 20.0
position = [0.0, 0.0, 10.0]
target = [0.0, 0.0, 0.0]

[light]
shadows = false

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 64
height = 16
"#;

const BLUE: [f32; 3] = [0.0, 0.0, 1.0];
const RED: [f32; 3] = [1.0, 0.0, 0.0];
const GREEN: [f32; 3] = [0.0, 1.0, 0.0];

/// A stencil mask: one feature writes 1 where the left quad is, a second draws a full-width
/// quad only where the stencil equals 1. Both quads are on layers the opaque pass leaves out
/// (URP's Opaque Layer Mask), so only the features draw them.
#[test]
fn stencil_written_by_one_feature_masks_another() {
    let dir = temp_dir("stencil");
    write_unlit(&dir, "blue", BLUE);
    write_unlit(&dir, "red", RED);
    write_unlit(&dir, "green", GREEN);
    let text = format!(
        r#"{ORTHO_HEADER}opaque_layers = [0]

[materials.blue]
graph = "blue.graph.json"
[materials.red]
graph = "red.graph.json"
[materials.green]
graph = "green.graph.json"

[[render_features]]
type = "render_objects"
name = "write mask"
event = "AfterRenderingOpaques"
layers = [2]
stencil = {{ reference = 1, compare = "Always", pass = "Replace" }}

[[render_features]]
type = "render_objects"
name = "masked"
event = "AfterRenderingOpaques"
layers = [3]
stencil = {{ reference = 1, compare = "Equal" }}

[[objects]]
name = "background"
mesh = "quad"
scale = [8.0, 2.0, 1.0]
material = "blue"

[[objects]]
name = "mask"
mesh = "quad"
position = [-2.0, 0.0, 0.5]
scale = [4.0, 2.0, 1.0]
material = "red"
layer = 2

[[objects]]
name = "masked"
mesh = "quad"
position = [0.0, 0.0, 1.0]
scale = [8.0, 2.0, 1.0]
material = "green"
layer = 3
"#
    );
    let (mut renderer, mut res) = prepare(&dir, &text);
    assert_eq!(
        res.frame_passes(),
        [
            FramePass::Forward,
            FramePass::RenderObjects(0),
            FramePass::RenderObjects(1)
        ]
    );
    let image = render(&mut renderer, &mut res);
    // Left half: the mask wrote 1, so the green quad drew over the red one.
    assert_eq!(pixel(&image, 64, 8, 8), GREEN);
    assert_eq!(pixel(&image, 64, 30, 8), GREEN);
    // Right half: stencil 0, the green quad failed the test; the background shows, and no
    // layer-2 or layer-3 object was drawn by the opaque pass.
    assert_eq!(pixel(&image, 64, 34, 8), BLUE);
    assert_eq!(pixel(&image, 64, 60, 8), BLUE);
}

/// The plan places features at their events, features first among passes of one event; the
/// opaque layer mask leaves objects to the features; a filter that matches nothing warns.
#[test]
fn features_run_at_their_events_and_filter_by_layer_and_queue() {
    let dir = temp_dir("events");
    write_unlit(&dir, "blue", BLUE);
    write_unlit(&dir, "red", RED);
    let text = format!(
        r#"{ORTHO_HEADER}
[materials.blue]
graph = "blue.graph.json"
[materials.red]
graph = "red.graph.json"

[[render_features]]
type = "render_objects"
name = "before opaques"
event = "BeforeRenderingOpaques"
layers = [1]

[[render_features]]
type = "render_objects"
name = "transparent only"
event = "AfterRenderingTransparents"
queue = "transparent"

[[render_features]]
type = "render_objects"
name = "disabled"
enabled = false
event = "AfterRenderingOpaques"

[[objects]]
name = "background"
mesh = "quad"
scale = [8.0, 2.0, 1.0]
material = "blue"

[[objects]]
name = "left"
mesh = "quad"
position = [-2.0, 0.0, 0.5]
scale = [4.0, 2.0, 1.0]
material = "red"
layer = 1
"#
    );
    let (mut renderer, mut res) = prepare(&dir, &text);
    // The disabled feature adds no pass; the first pass into the camera (the feature) clears.
    assert_eq!(
        res.frame_passes(),
        [
            FramePass::RenderObjects(0),
            FramePass::Forward,
            FramePass::RenderObjects(1)
        ]
    );
    assert_eq!(res.warnings().len(), 1, "{:?}", res.warnings());
    assert!(
        res.warnings()[0].contains("`transparent only` draws nothing"),
        "{:?}",
        res.warnings()
    );
    let image = render(&mut renderer, &mut res);
    let names = |pass| -> Vec<String> {
        res.pass_list(pass)
            .iter()
            .map(|&d| res.draws[d as usize].name.clone())
            .collect()
    };
    assert_eq!(names(FramePass::RenderObjects(0)), ["left"]);
    assert!(names(FramePass::RenderObjects(1)).is_empty());
    // The red quad was drawn before the opaque pass (which loaded, not cleared, the targets),
    // then again by the opaque pass: red on the left, blue on the right.
    assert_eq!(pixel(&image, 64, 8, 8), RED);
    assert_eq!(pixel(&image, 64, 50, 8), BLUE);
}

/// A capture lists the feature as a pass named after it, drawing only the layer's objects
/// with the override material's pass.
#[test]
fn a_capture_shows_the_feature_pass_and_its_draws() {
    let dir = temp_dir("capture");
    write_unlit(&dir, "blue", BLUE);
    let text = format!(
        r#"{ORTHO_HEADER}
[materials.blue]
graph = "blue.graph.json"
[materials.outline]
shader = "{outline}"

[[render_features]]
type = "render_objects"
name = "Outlines"
event = "AfterRenderingOpaques"
layers = [1]
override_material = "outline"

[[objects]]
name = "plain"
mesh = "cube"
material = "blue"

[[objects]]
name = "outlined"
mesh = "sphere"
position = [3.0, 0.0, 0.0]
material = "blue"
layer = 1
"#,
        outline = outline_shader()
    );
    let (mut renderer, mut res) = prepare(&dir, &text);
    let capture = dir.join("capture");
    penumbra_render::capture_frame(
        &mut renderer,
        &mut res,
        &penumbra_render::CaptureOptions {
            dir: capture.clone(),
            until: None,
            force: false,
        },
    )
    .unwrap();
    let events: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(capture.join("events.json")).unwrap())
            .unwrap();
    let passes = events["passes"].as_array().expect("passes");
    let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["forward opaque", "Outlines"]);
    let feature = &passes[1];
    assert_eq!(feature["group"], "render features");
    let draws = feature["draws"].as_array().unwrap();
    assert_eq!(draws.len(), 1, "{draws:?}");
    assert_eq!(draws[0]["object"], "outlined");
    assert_eq!(draws[0]["material"], "outline");
    assert_eq!(draws[0]["pass"], "Outline");
    assert_eq!(draws[0]["light_mode"], "Outline");
    assert_eq!(draws[0]["render_state"]["cull"], "front");
    assert_eq!(feature["targets"].as_array().unwrap().len(), 2);
}

/// Counts, along row `y`, the runs of `ink` pixels that border a `body` pixel: the outline's
/// width where it crosses the row on each side of each silhouette.
fn outline_runs(image: &[f32], width: u32, y: u32, body: [f32; 3], ink: [f32; 3]) -> Vec<u32> {
    let is = |x: u32, c: [f32; 3]| {
        let p = pixel(image, width, x, y);
        (0..3).all(|i| (p[i] - c[i]).abs() < 1e-3)
    };
    let mut runs = Vec::new();
    let mut x = 0;
    while x < width {
        if is(x, ink) {
            let start = x;
            while x < width && is(x, ink) {
                x += 1;
            }
            let touches_body = (start > 0 && is(start - 1, body)) || (x < width && is(x, body));
            if touches_body {
                runs.push(x - start);
            }
        } else {
            x += 1;
        }
    }
    runs
}

/// The inverted hull's width is a constant number of screen pixels: two spheres, one twice
/// as far as the other, get the same 3-pixel outline (within a pixel: where the hull's edge
/// crosses a pixel centre) on both sides of each silhouette.
#[test]
fn inverted_hull_outline_width_is_constant_in_pixels() {
    let dir = temp_dir("outline");
    write_unlit(&dir, "green", GREEN);
    let text = format!(
        r#"
[camera]
fov = 40.0
near = 0.1
far = 50.0
position = [0.0, 0.0, 0.0]
target = [0.0, 0.0, -1.0]

[light]
shadows = false

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 256
height = 128

[materials.green]
graph = "green.graph.json"
[materials.outline]
shader = "{outline}"
properties = {{ _OutlineColor = [1.0, 0.0, 0.0, 1.0], _OutlineWidth = 3.0 }}

[[render_features]]
type = "render_objects"
name = "Outlines"
event = "AfterRenderingOpaques"
override_material = "outline"

[[objects]]
name = "near"
mesh = {{ sphere = {{ sectors = 128, stacks = 64 }} }}
position = [-1.2, 0.0, -5.0]
material = "green"

[[objects]]
name = "far"
mesh = {{ sphere = {{ sectors = 128, stacks = 64 }} }}
position = [2.4, 0.0, -10.0]
material = "green"
"#,
        outline = outline_shader()
    );
    let (mut renderer, mut res) = prepare(&dir, &text);
    let image = render(&mut renderer, &mut res);
    let (r0, r1) = (
        outline_runs(&image, 256, 63, GREEN, RED),
        outline_runs(&image, 256, 64, GREEN, RED),
    );
    for runs in [&r0, &r1] {
        assert_eq!(runs.len(), 4, "two silhouettes, two sides each: {runs:?}");
        for &w in runs.iter() {
            assert!((2..=4).contains(&w), "outline widths {runs:?}, want 3 +- 1");
        }
        let (min, max) = (runs.iter().min().unwrap(), runs.iter().max().unwrap());
        assert!(max - min <= 1, "near and far widths differ: {runs:?}");
    }
    // Without the feature the silhouettes meet the black background directly.
    let mut plain =
        penumbra_scene::Scene::parse(&text, Some(&dir.join("test.scene.toml"))).unwrap();
    plain.render_features.clear();
    let prepared = penumbra_assets::prepare(plain).unwrap();
    let options = RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let mut res = renderer.prepare(prepared, options).unwrap();
    let image = render(&mut renderer, &mut res);
    assert!(outline_runs(&image, 256, 64, GREEN, RED).is_empty());
}

/// A scene of one unlit quad (colour `color`, `scale`, at `position`) over black, with `bloom`
/// as the `[bloom]` table, rendered to float RGBA (64 x 16, 8 px per unit).
fn bloom_frame(
    tag: &str,
    color: [f32; 3],
    scale: f32,
    position: [f32; 2],
    bloom: &str,
) -> (Vec<f32>, Vec<FramePass>) {
    let dir = temp_dir(tag);
    write_unlit(&dir, "bright", color);
    let text = format!(
        r#"{ORTHO_HEADER}
[bloom]
{bloom}

[materials.bright]
graph = "bright.graph.json"

[[objects]]
name = "quad"
mesh = "quad"
position = [{}, {}, 0.0]
scale = [{scale}, {scale}, 1.0]
material = "bright"
"#,
        position[0], position[1]
    );
    let (mut renderer, mut res) = prepare(&dir, &text);
    let image = render(&mut renderer, &mut res);
    (image, res.frame_passes().to_vec())
}

/// URP's prefilter on a uniform frame: every blur and upsample of a uniform image is the same
/// image, so each pixel gains exactly `colour × multiplier × intensity`. Inside the soft knee
/// the multiplier is the knee's curve, computed here by hand from URP's FragPrefilter.
#[test]
fn bloom_inside_the_knee_adds_urps_prefilter_weight() {
    let color = [0.9, 0.6, 0.3];
    let (image, plan) = bloom_frame("bloom-knee", color, 20.0, [0.0, 0.0], "intensity = 2.0");
    assert_eq!(plan, [FramePass::Forward, FramePass::Bloom]);
    // Threshold 0.9 (gamma) is 0.787412 linear; the knee is half that. Brightness 0.9:
    // softness = clamp(0.9 - 0.787412 + 0.393706, 0, 0.787412)^2 / (4 * 0.393706 + 1e-4)
    //          = 0.506294^2 / 1.574924 = 0.162761; max(0.9 - 0.787412, 0.162761) / 0.9.
    let multiplier = 0.162761 / 0.9;
    let settings = penumbra_scene::BloomSettings::default();
    assert!((settings.prefilter_multiplier(0.9) - multiplier).abs() < 1e-5);
    for (x, y) in [(0, 0), (31, 8), (63, 15)] {
        let got = pixel(&image, 64, x, y);
        for c in 0..3 {
            let want = color[c] * (1.0 + multiplier * 2.0);
            // The mips are half floats.
            assert!(
                (got[c] - want).abs() <= 2e-3 * want,
                "pixel ({x}, {y}) channel {c}: got {}, want {want}",
                got[c]
            );
        }
    }
    // Below the threshold minus the knee (0.3937) nothing is added, exactly.
    let dim = [0.39, 0.2, 0.1];
    let (image, _) = bloom_frame("bloom-dim", dim, 20.0, [0.0, 0.0], "intensity = 2.0");
    assert_eq!(pixel(&image, 64, 31, 8), dim);
}

/// One bright pixel spreads into its surroundings, and the light it adds is proportional to
/// the intensity.
#[test]
fn a_bright_pixel_blooms_with_energy_proportional_to_intensity() {
    // One pixel: (32, 8) has its centre at (0.0625, -0.0625).
    let bright = [40.0, 40.0, 40.0];
    let frame = |tag: &str, intensity: f32| {
        bloom_frame(
            tag,
            bright,
            0.125,
            [0.0625, -0.0625],
            &format!("intensity = {intensity}\nthreshold = 1.0"),
        )
        .0
    };
    let added = |image: &[f32]| -> f64 {
        (0..16u32)
            .flat_map(|y| (0..64u32).map(move |x| (x, y)))
            .map(|(x, y)| {
                let p = pixel(image, 64, x, y);
                let source = if (x, y) == (32, 8) { bright[0] } else { 0.0 };
                (p[0] - source) as f64
            })
            .sum()
    };
    let (one, two) = (frame("bloom-1", 1.0), frame("bloom-2", 2.0));
    let (near, far) = (pixel(&one, 64, 35, 8)[0], pixel(&one, 64, 10, 8)[0]);
    assert!(
        near > far && far >= 0.0,
        "3 pixels away {near}, 22 pixels away {far}"
    );
    assert!(pixel(&one, 64, 32, 11)[0] > 0.0, "3 pixels below it blooms");
    let (e1, e2) = (added(&one), added(&two));
    assert!(e1 > 1.0, "bloom added {e1}");
    assert!(
        (e2 / e1 - 2.0).abs() < 0.01,
        "twice the intensity adds twice the light: {e1} then {e2}"
    );
}
