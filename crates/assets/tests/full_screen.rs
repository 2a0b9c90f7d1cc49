//! The Full Screen Pass feature and `fullscreen` graphs on the GPU: URP Sample Buffer's
//! BlitSource is the frame before the pass (an inverting graph gives 1 − frame exactly), the
//! Position node rebuilds the world position from the camera depth (the ground point under
//! each pixel, predicted by geometry), the blend modes blend over the frame, the shipped
//! screen-edges graph marks a depth step and leaves a flat plane alone, and bad pairings of
//! full-screen and object materials are refused. Needs a GPU adapter (lavapipe on CPU-only
//! machines); fails without one.

mod common;

use std::path::{Path, PathBuf};

use common::{gpu, ground_points, render_scene_text};
use glam::Vec3;
use serde_json::json;

const SIZE: u32 = 32;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("full_screen")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write_graph(dir: &Path, name: &str, graph: serde_json::Value) {
    std::fs::write(dir.join(name), graph.to_string()).unwrap();
}

/// A plane seen in perspective, lit, drawn with an unlit constant colour graph, plus `extra`
/// (materials and features).
fn scene_text(extra: &str) -> String {
    format!(
        r#"
[camera]
projection = "perspective"
fov = 60.0
near = 0.1
far = 100.0
position = [0.0, 1.5, 3.0]
target = [0.0, 0.0, -4.0]

[light]
direction = [-0.3, -1.0, -0.4]
shadows = false

[settings]
hdr = true
tonemapping = "none"
msaa = 1
clear_color = [0.1, 0.2, 0.3, 1.0]
width = {SIZE}
height = {SIZE}

[materials.ground]
shader = "lit"
properties = {{ _ColorTint = [0.6, 0.5, 0.4] }}

[[objects]]
name = "ground"
mesh = "plane"
scale = [400.0, 1.0, 400.0]
material = "ground"

{extra}
"#
    )
}

fn full_screen_feature(material: &str) -> String {
    format!(
        "[[render_features]]\ntype = \"full_screen_pass\"\nname = \"pass\"\nmaterial = \"{material}\"\n"
    )
}

/// A full-screen graph giving 1 − the frame before its pass (URP Sample Buffer's BlitSource).
fn invert_graph() -> serde_json::Value {
    json!({
        "format": 1, "kind": "fullscreen", "name": "invert",
        "nodes": [
            {"id": "frame", "type": "URPSampleBuffer", "source_buffer": "blit_source"},
            {"id": "invert", "type": "OneMinus"}
        ],
        "edges": [{"from": "frame.Output", "to": "invert.In"}],
        "outputs": {"BaseColor": "invert.Out"}
    })
}

fn pixel(rgba: &[f32], i: usize) -> Vec3 {
    Vec3::from_slice(&rgba[i * 4..i * 4 + 3])
}

#[test]
fn blit_source_is_the_frame_before_the_pass() {
    let ctx = gpu();
    let dir = scratch("invert");
    write_graph(&dir, "invert.graph.json", invert_graph());
    let (plain, _) = render_scene_text(&ctx, &scene_text(""), &dir.join("plain.scene.toml"));
    let text = scene_text(&format!(
        "[materials.invert]\ngraph = \"invert.graph.json\"\n\n{}",
        full_screen_feature("invert")
    ));
    let (inverted, _) = render_scene_text(&ctx, &text, &dir.join("invert.scene.toml"));
    let mut lit_seen = false;
    for i in 0..(SIZE * SIZE) as usize {
        let before = pixel(&plain, i);
        lit_seen |= before.x > 0.2 && before.x < 0.8;
        let want = Vec3::ONE - before;
        let got = pixel(&inverted, i);
        assert!(
            (got - want).abs().max_element() < 1e-5,
            "pixel {i}: {got} is not 1 - {before}"
        );
    }
    assert!(lit_seen, "the plane is in the frame");
}

#[test]
fn the_position_node_rebuilds_world_positions_from_depth() {
    let ctx = gpu();
    let dir = scratch("position");
    write_graph(
        &dir,
        "position.graph.json",
        json!({
            "format": 1, "kind": "fullscreen", "name": "position",
            "nodes": [{"id": "p", "type": "Position", "space": "world"}],
            "outputs": {"BaseColor": "p.Out"}
        }),
    );
    let text = scene_text(&format!(
        "[materials.position]\ngraph = \"position.graph.json\"\n\n{}",
        full_screen_feature("position")
    ));
    let (rgba, camera) = render_scene_text(&ctx, &text, &dir.join("position.scene.toml"));
    let mut checked = 0;
    let forward = camera.rotation * Vec3::NEG_Z;
    for (i, ground) in ground_points(&camera, SIZE).iter().enumerate() {
        let got = pixel(&rgba, i);
        // The plane is cut off at the far plane, 100 m along the view axis.
        let eye_depth = ground.map_or(f32::INFINITY, |p| (p - camera.position).dot(forward));
        if eye_depth < 99.0 {
            let want = ground.unwrap();
            // Depth is 32-bit float under reversed Z: the error grows with distance.
            assert!(
                (got - want).length() < 1e-3 * eye_depth.max(1.0),
                "pixel {i}: rebuilt {got}, ground point {want}"
            );
            checked += 1;
        } else if eye_depth > 101.0 {
            // The sky: the far plane.
            let along = (got - camera.position).dot(forward);
            assert!((along - 100.0).abs() < 0.05, "pixel {i}: sky at {got}");
        }
    }
    assert!(checked > 100, "{checked} ground pixels");
}

#[test]
fn full_screen_blend_modes_blend_over_the_frame() {
    let ctx = gpu();
    let dir = scratch("blend");
    let color = [0.9, 0.1, 0.5];
    let (plain, _) = render_scene_text(&ctx, &scene_text(""), &dir.join("plain.scene.toml"));
    for (blend, alpha) in [("alpha", 0.25), ("additive", 1.0), ("multiply", 1.0)] {
        write_graph(
            &dir,
            "tint.graph.json",
            json!({
                "format": 1, "kind": "fullscreen", "name": "tint",
                "settings": {"blend": blend},
                "outputs": {"BaseColor": color, "Alpha": alpha}
            }),
        );
        let text = scene_text(&format!(
            "[materials.tint]\ngraph = \"tint.graph.json\"\n\n{}",
            full_screen_feature("tint")
        ));
        let (blended, _) = render_scene_text(&ctx, &text, &dir.join("tint.scene.toml"));
        let c = Vec3::from(color);
        for i in 0..(SIZE * SIZE) as usize {
            let before = pixel(&plain, i);
            let want = match blend {
                "alpha" => c * alpha + before * (1.0 - alpha),
                "additive" => c + before,
                _ => c * before,
            };
            let got = pixel(&blended, i);
            assert!(
                (got - want).abs().max_element() < 1e-4,
                "{blend}, pixel {i}: {got}, want {want}"
            );
        }
    }
}

/// The shipped screen-edges graph over a wall facing the camera with a box in front of it.
#[test]
fn screen_edges_mark_a_depth_step_and_leave_a_flat_wall_alone() {
    let ctx = gpu();
    let dir = scratch("edges");
    let graph = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/graphs/outlines/screen_edges.graph.json")
        .canonicalize()
        .unwrap();
    // Orthographic, looking down -Z: the wall at z = -5 and the box's front face at z = -2.
    let scene_turned = |features: &str, yaw: f32| {
        format!(
            r#"
[camera]
projection = "orthographic"
size = 4.0
near = 0.1
far = 20.0
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]

[light]
direction = [0.0, 0.0, -1.0]
shadows = false

[settings]
hdr = true
tonemapping = "none"
msaa = 1
width = 64
height = 64

[materials.grey]
shader = "lit"
properties = {{ _ColorTint = [0.5, 0.5, 0.5] }}

[materials.edges]
graph = "{}"
properties = {{ _OutlineColor = [1.0, 0.0, 0.0, 1.0], _DepthThreshold = 0.05, _NormalThreshold = 0.5, _Width = 1.0 }}

[[objects]]
name = "wall"
mesh = "plane"
rotation = [90.0, 0.0, 0.0]
position = [0.0, 0.0, -5.0]
scale = [20.0, 1.0, 20.0]
material = "grey"

[[objects]]
name = "box"
mesh = "cube"
position = [0.0, 0.0, -2.5]
rotation = [0.0, {yaw}, 0.0]
scale = 2.0
material = "grey"

{features}
"#,
            graph.display()
        )
    };
    let scene = |features: &str| scene_turned(features, 0.0);
    let (plain, _) = render_scene_text(&ctx, &scene(""), &dir.join("plain.scene.toml"));
    let (edged, _) = render_scene_text(
        &ctx,
        &scene(&full_screen_feature("edges")),
        &dir.join("edges.scene.toml"),
    );
    let at = |rgba: &[f32], x: usize, y: usize| pixel(rgba, y * 64 + x);
    // The box spans x in [-1, 1] of the 8-unit-wide view: pixels 24 to 39. Its left edge lies
    // between pixels 23 and 24; the Roberts cross at pixel 23 reaches pixel 24.
    let red = Vec3::new(1.0, 0.0, 0.0);
    let edge_hits = (28..36)
        .filter(|&y| (at(&edged, 23, y) - red).length() < 1e-4)
        .count();
    assert_eq!(edge_hits, 8, "the box's left silhouette is outlined");
    // Away from the box, the wall is untouched (depth is flat there).
    for (x, y) in [(5, 5), (10, 50), (58, 32), (32, 60)] {
        assert_eq!(at(&edged, x, y), at(&plain, x, y), "wall pixel ({x}, {y})");
    }
    // The box's face interior is untouched too.
    assert_eq!(at(&edged, 32, 32), at(&plain, 32, 32));
    // Turned 45 degrees, the box shows two faces meeting in a vertical crease at x = 0, where
    // depth is continuous: the normals (URP Sample Buffer's NormalWorldSpace) find it.
    let (turned, _) = render_scene_text(
        &ctx,
        &scene_turned(&full_screen_feature("edges"), 45.0),
        &dir.join("turned.scene.toml"),
    );
    for y in 28..36 {
        let crease = (30..34).any(|x| (at(&turned, x, y) - red).length() < 1e-4);
        assert!(crease, "row {y}: the crease is outlined");
        for x in [26, 37] {
            assert!(
                (at(&turned, x, y) - red).length() > 0.5,
                "({x}, {y}) is a face"
            );
        }
    }
}

/// URP Sample Buffer's NormalWorldSpace reads the DepthNormals prepass: the ground's normal
/// (0, 1, 0) under every ground pixel, (0, 0, 0) in the sky.
#[test]
fn normal_world_space_reads_the_depth_normals_prepass() {
    let ctx = gpu();
    let dir = scratch("normals");
    write_graph(
        &dir,
        "normals.graph.json",
        json!({
            "format": 1, "kind": "fullscreen", "name": "normals",
            "nodes": [{"id": "n", "type": "URPSampleBuffer"}],
            "outputs": {"BaseColor": "n.Output"}
        }),
    );
    let text = scene_text(&format!(
        "[materials.normals]\ngraph = \"normals.graph.json\"\n\n{}",
        full_screen_feature("normals")
    ));
    let (rgba, camera) = render_scene_text(&ctx, &text, &dir.join("normals.scene.toml"));
    let forward = camera.rotation * Vec3::NEG_Z;
    let mut ground = 0;
    for (i, point) in ground_points(&camera, SIZE).iter().enumerate() {
        let depth = point.map_or(f32::INFINITY, |p| (p - camera.position).dot(forward));
        let got = pixel(&rgba, i);
        if depth < 99.0 {
            assert!((got - Vec3::Y).length() < 2e-3, "pixel {i}: {got}");
            ground += 1;
        } else if depth > 101.0 {
            assert_eq!(got, Vec3::ZERO, "pixel {i}: the sky has no normal");
        }
    }
    assert!(ground > 100, "{ground} ground pixels");
}

#[test]
fn full_screen_and_object_materials_are_not_interchangeable() {
    let dir = scratch("refused");
    write_graph(
        &dir,
        "flat.graph.json",
        json!({"format": 1, "kind": "fullscreen", "name": "flat", "outputs": {"BaseColor": [1, 0, 0]}}),
    );
    let prepare = |text: &str| {
        let scene = penumbra_scene::Scene::parse(text, Some(&dir.join("bad.scene.toml")))
            .unwrap_or_else(|e| panic!("{e}"));
        penumbra_assets::prepare(scene)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    // A full-screen graph on an object.
    let on_object = prepare(&scene_text(
        "[materials.flat]\ngraph = \"flat.graph.json\"\n\n[[objects]]\nname = \"cube\"\nmesh = \"cube\"\nmaterial = \"flat\"\n",
    ));
    assert!(
        on_object.contains("object `cube`")
            && on_object.contains("full-screen shader")
            && on_object.contains("full_screen_pass"),
        "{on_object}"
    );
    // A lit material as a full-screen pass.
    let lit = prepare(&scene_text(&full_screen_feature("ground")));
    assert!(
        lit.contains("full_screen_pass `pass`") && lit.contains("no FullScreen pass"),
        "{lit}"
    );
    // A full-screen graph as a Render Objects override.
    let overriding = prepare(&scene_text(
        "[materials.flat]\ngraph = \"flat.graph.json\"\n\n[[render_features]]\ntype = \"render_objects\"\nname = \"o\"\nevent = \"AfterRenderingOpaques\"\noverride_material = \"flat\"\n",
    ));
    assert!(
        overriding.contains("full-screen material") && overriding.contains("full_screen_pass"),
        "{overriding}"
    );
    // Mesh attributes in a full-screen graph, named with the node.
    write_graph(
        &dir,
        "normal.graph.json",
        json!({
            "format": 1, "kind": "fullscreen", "name": "normal",
            "nodes": [{"id": "n", "type": "NormalVector", "space": "world"}],
            "outputs": {"BaseColor": "n.Out"}
        }),
    );
    let errors = penumbra_graph::compile_file(&dir.join("normal.graph.json"))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        errors.contains("node `n`") && errors.contains("not a mesh"),
        "{errors}"
    );
    // URP Sample Buffer outside a full-screen graph.
    write_graph(
        &dir,
        "unlit.graph.json",
        json!({
            "format": 1, "kind": "unlit", "name": "unlit",
            "nodes": [{"id": "b", "type": "URPSampleBuffer"}],
            "outputs": {"Color": "b.Output"}
        }),
    );
    let errors = penumbra_graph::compile_file(&dir.join("unlit.graph.json"))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        errors.contains("node `b`") && errors.contains("kind `fullscreen`"),
        "{errors}"
    );
}

/// A full-screen graph's main preview (the editor's) is drawn as a Full Screen Pass over the
/// lit preview sphere: an inverting graph shows 1 − the built-in lit sphere, and 1 − the clear
/// colour around it; the same renderer then previews the lit shader on the sphere as before.
#[test]
fn a_full_screen_graph_previews_over_the_lit_sphere() {
    use penumbra_render::{OutputImage, OutputKind, PreviewMesh, Renderer};
    let ctx = gpu();
    let dir = scratch("preview");
    write_graph(&dir, "invert.graph.json", invert_graph());
    let mut renderer = Renderer::new(ctx.clone());
    let mut preview = |shader: &penumbra_assets::LoadedShader| match renderer
        .preview(shader, &[], PreviewMesh::Sphere, 16, OutputKind::Exr)
        .unwrap_or_else(|e| panic!("{e}"))
    {
        OutputImage::Float { rgba, .. } => rgba,
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    };
    let lit_shader =
        penumbra_assets::load_shader(&penumbra_scene::ShaderRef::Builtin("lit".into())).unwrap();
    let graph =
        penumbra_graph::load(&dir.join("invert.graph.json")).unwrap_or_else(|e| panic!("{e}"));
    let invert = penumbra_assets::loaded_graph(
        penumbra_graph::compile_main_preview_uniforms(&graph)
            .unwrap_or_else(|e| panic!("{e}"))
            .compiled,
    );
    let lit = preview(&lit_shader);
    let inverted = preview(&invert);
    let centre = (8 * 16 + 8) as usize;
    assert!(pixel(&lit, centre).x > 0.05, "the sphere is lit");
    for i in [0, centre, 16 * 16 - 1] {
        let want = Vec3::ONE - pixel(&lit, i);
        assert!(
            (pixel(&inverted, i) - want).abs().max_element() < 1e-4,
            "pixel {i}: {} is not 1 - {}",
            pixel(&inverted, i),
            pixel(&lit, i)
        );
    }
    // Back to an object shader on the same renderer: drawn on the sphere again.
    let again = preview(&lit_shader);
    assert_eq!(pixel(&again, centre), pixel(&lit, centre));
}

/// The frame capture shows a Full Screen Pass as a render-features pass with its one
/// full-screen draw (material, shader, pass, what it reads) and the blit texture it read, and
/// the depth copy it needs before it.
#[test]
fn a_capture_shows_the_full_screen_pass_and_its_blit_texture() {
    let ctx = gpu();
    let dir = scratch("capture");
    write_graph(
        &dir,
        "fog.graph.json",
        json!({
            "format": 1, "kind": "fullscreen", "name": "depth fog",
            "settings": {"blend": "alpha"},
            "nodes": [
                {"id": "frame", "type": "URPSampleBuffer", "source_buffer": "blit_source"},
                {"id": "depth", "type": "SceneDepth", "mode": "linear01"}
            ],
            "outputs": {"BaseColor": "frame.Output", "Alpha": "depth.Out"}
        }),
    );
    let text = scene_text(&format!(
        "[materials.fog]\ngraph = \"fog.graph.json\"\n\n{}",
        full_screen_feature("fog")
    ));
    let scene = penumbra_scene::Scene::parse(&text, Some(&dir.join("capture.scene.toml")))
        .unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(
        &prepared.scene,
        penumbra_render::OutputKind::Exr,
    );
    let mut renderer = penumbra_render::Renderer::new(ctx.clone());
    let mut res = renderer.prepare(prepared, options).unwrap();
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
    assert_eq!(names, ["forward opaque", "copy depth", "pass"]);
    let feature = &passes[2];
    assert_eq!(feature["group"], "render features");
    assert_eq!(feature["light_mode"], "FullScreen");
    let draws = feature["draws"].as_array().unwrap();
    assert_eq!(draws.len(), 1, "{draws:?}");
    let draw = &draws[0];
    assert_eq!(draw["object"], "full-screen triangle");
    assert_eq!(
        (draw["material"].as_str(), draw["pass"].as_str()),
        (Some("fog"), Some("FullScreen"))
    );
    assert_eq!(draw["render_state"]["blend"], "alpha");
    assert_eq!(draw["reads"]["blit_source"], true);
    assert_eq!(draw["reads"]["scene_depth"], true);
    let targets: Vec<&str> = feature["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(targets, ["scene colour", "camera depth", "blit texture"]);
}

/// A hand-written `.shader.toml` full-screen pass (examples/shaders/vignette): its multiply
/// blend scales every pixel of the frame by 1 − smoothstep(inner, outer, r) × strength, r the
/// pixel centre's distance from the screen centre in screen heights.
#[test]
fn the_vignette_shader_darkens_by_its_formula() {
    let ctx = gpu();
    let dir = scratch("vignette");
    let shader = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/shaders/vignette/vignette.shader.toml")
        .canonicalize()
        .unwrap();
    let (plain, _) = render_scene_text(&ctx, &scene_text(""), &dir.join("plain.scene.toml"));
    let text = scene_text(&format!(
        "[materials.vignette]\nshader = \"{}\"\nproperties = {{ _Strength = 0.8, _Inner = 0.2, _Outer = 0.7 }}\n\n{}",
        shader.display(),
        full_screen_feature("vignette")
    ));
    let (darkened, _) = render_scene_text(&ctx, &text, &dir.join("vignette.scene.toml"));
    let smoothstep = |e0: f32, e1: f32, x: f32| {
        let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let (mut untouched, mut darkest) = (0, 1.0f32);
    for i in 0..(SIZE * SIZE) as usize {
        let (x, y) = (
            (i as u32 % SIZE) as f32 + 0.5,
            (i as u32 / SIZE) as f32 + 0.5,
        );
        let r = ((x / SIZE as f32 - 0.5).powi(2) + (y / SIZE as f32 - 0.5).powi(2)).sqrt();
        let factor = 1.0 - smoothstep(0.2, 0.7, r) * 0.8;
        untouched += (factor == 1.0) as usize;
        darkest = darkest.min(factor);
        let want = pixel(&plain, i) * factor;
        let got = pixel(&darkened, i);
        assert!(
            (got - want).abs().max_element() < 1e-4,
            "pixel {i} (r = {r}): {got}, want {want}"
        );
    }
    assert!(
        untouched > 10 && darkest < 0.5,
        "{untouched} untouched, darkest {darkest}"
    );
}
