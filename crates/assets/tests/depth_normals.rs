//! The DepthNormals prepass and the Scene Normals node: the camera normals texture holds each
//! opaque surface's world-space normal (the mesh normal, or a Lit graph's fragment Normal block),
//! read back through a transparent quad whose colour is Scene Normals, on exact float output.

mod common;

use std::path::{Path, PathBuf};

use common::gpu;
use penumbra_render::{FramePass, OutputImage, OutputKind, RenderOptions, Renderer};

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "penumbra-depth-normals-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A transparent unlit graph whose colour is the Scene Normals node (alpha 1, so the blend
/// writes exactly the normal), and an opaque unlit one.
fn write_graphs(dir: &Path) {
    std::fs::write(
        dir.join("reader.graph.json"),
        r#"{"format": 1, "kind": "unlit", "name": "reader", "settings": {"surface": "transparent"},
          "nodes": [{"id": "normals", "type": "SceneNormals"}],
          "outputs": {"Color": "normals.Out", "Alpha": 1}}"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("grey.graph.json"),
        r#"{"format": 1, "kind": "unlit", "name": "grey", "outputs": {"Color": [0.5, 0.5, 0.5]}}"#,
    )
    .unwrap();
    // A Lit graph with a constant tangent-space normal: on a quad (tangent +X, normal +Z) its
    // world normal is 0.6 X + 0.8 Z.
    std::fs::write(
        dir.join("bumped.graph.json"),
        r#"{"format": 1, "kind": "lit", "name": "bumped", "outputs": {"NormalTS": [0.6, 0.0, 0.8]}}"#,
    )
    .unwrap();
}

/// Renders 32 x 32 with a perspective camera at z = 10 looking down -Z: the opaque `plane`
/// object given, and (with `reader`) a small transparent Scene Normals quad at z = 5 over the
/// centre.
fn render(dir: &Path, plane: &str, reader: bool) -> (Vec<f32>, Vec<FramePass>) {
    let reader = if reader {
        "[[objects]]\nname = \"reader\"\nmesh = \"quad\"\nposition = [0.0, 0.0, 5.0]\nscale = 0.5\nmaterial = \"reader\"\n"
    } else {
        ""
    };
    let text = format!(
        r#"
[camera]
fov = 40.0
near = 0.5
far = 50.0
position = [0.0, 0.0, 10.0]
target = [0.0, 0.0, 0.0]

[light]
shadows = false

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 32
height = 32

[materials.reader]
graph = "reader.graph.json"
[materials.grey]
graph = "grey.graph.json"
[materials.bumped]
graph = "bumped.graph.json"
[materials.lit]
shader = "lit"

[[objects]]
name = "plane"
mesh = "quad"
scale = 20.0
{plane}

{reader}
"#
    );
    let scene = penumbra_scene::Scene::parse(&text, Some(&dir.join("normals.scene.toml")))
        .unwrap_or_else(|e| panic!("{e}"));
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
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
    (rgba, res.frame_passes().to_vec())
}

fn at(rgba: &[f32], x: u32, y: u32) -> [f32; 3] {
    let i = ((y * 32 + x) * 4) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2]]
}

fn assert_normal(got: [f32; 3], want: [f32; 3], what: &str) {
    // The normals texture is half float: about 1e-3 per component.
    for c in 0..3 {
        assert!(
            (got[c] - want[c]).abs() <= 2e-3,
            "{what}: got {got:?}, want {want:?}"
        );
    }
}

/// A plane tilted 30 degrees about +X has world normal (0, -sin 30, cos 30): the Scene Normals
/// quad over it reads that, and the prepass runs before the opaques only because the quad's
/// graph reads the normals.
#[test]
fn scene_normals_read_a_tilted_planes_normal() {
    let dir = temp_dir("tilted");
    write_graphs(&dir);
    let plane = "material = \"grey\"\nrotation = [30.0, 0.0, 0.0]";
    let (rgba, plan) = render(&dir, plane, true);
    let prepass = plan.iter().position(|p| *p == FramePass::DepthNormals);
    let forward = plan.iter().position(|p| *p == FramePass::Forward);
    assert!(
        prepass.is_some() && prepass < forward,
        "the prepass runs before the opaques: {plan:?}"
    );
    let angle = 30f32.to_radians();
    let want = [0.0, -angle.sin(), angle.cos()];
    for (x, y) in [(16, 16), (15, 15), (17, 16)] {
        assert_normal(at(&rgba, x, y), want, &format!("pixel ({x}, {y})"));
    }
    // Outside the quad, the grey plane itself.
    assert_normal(
        at(&rgba, 2, 16),
        [0.5, 0.5, 0.5],
        "the plane beside the reader",
    );

    let (_, plan) = render(&dir, plane, false);
    assert!(
        !plan.contains(&FramePass::DepthNormals),
        "nothing reads the normals, so no prepass: {plan:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A Lit graph's fragment Normal block (tangent space) is what the prepass writes, so normal
/// maps show in the normals texture: 0.6 T + 0.8 N on a quad facing the camera.
#[test]
fn the_prepass_writes_a_lit_graphs_normal_block() {
    let dir = temp_dir("bumped");
    write_graphs(&dir);
    let (rgba, _) = render(&dir, "material = \"bumped\"", true);
    assert_normal(at(&rgba, 16, 16), [0.6, 0.0, 0.8], "the normal block");
    // The built-in lit shader (a .shader.toml) gets its DepthNormals pass generated: the
    // mesh normal, rotated with the object.
    let (rgba, _) = render(
        &dir,
        "material = \"lit\"\nrotation = [0.0, -20.0, 0.0]",
        true,
    );
    let angle = (-20f32).to_radians();
    assert_normal(
        at(&rgba, 16, 16),
        [angle.sin(), 0.0, angle.cos()],
        "the built-in lit shader's generated pass",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A floor (y = 0) meeting a wall (z = -2) at 90 degrees, lit by flat ambient light only (the
/// main light has intensity 0), 48 x 48, seen from above and in front; `ssao` is the feature's
/// table body (none: no feature). Returns the float image and the camera.
fn render_crease(
    ssao: Option<&str>,
    facing_plane: bool,
) -> (Vec<f32>, penumbra_scene::Camera, Vec<FramePass>) {
    let feature = ssao.map_or(String::new(), |body| {
        format!("[[render_features]]\ntype = \"ssao\"\nname = \"SSAO\"\n{body}\n")
    });
    let objects = if facing_plane {
        "[[objects]]\nname = \"facing\"\nmesh = \"quad\"\nscale = 40.0\nmaterial = \"white\"\n"
    } else {
        "[[objects]]\nname = \"floor\"\nmesh = \"plane\"\nscale = 40.0\nmaterial = \"white\"\n\n\
         [[objects]]\nname = \"wall\"\nmesh = \"quad\"\nposition = [0.0, 0.0, -2.0]\nscale = 40.0\nmaterial = \"white\"\n"
    };
    let camera = if facing_plane {
        "position = [0.0, 0.0, 6.0]\ntarget = [0.0, 0.0, 0.0]"
    } else {
        "position = [0.0, 3.0, 4.0]\ntarget = [0.0, 0.0, -2.0]"
    };
    let text = format!(
        r#"
[camera]
fov = 50.0
near = 0.1
far = 100.0
{camera}

[light]
intensity = 0.0
shadows = false

[ambient]
color = 0.5

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 48
height = 48

[materials.white]
shader = "lit"
properties = {{ _Smoothness = 0.0 }}

{objects}
{feature}
"#
    );
    let dir = std::env::temp_dir();
    let scene = penumbra_scene::Scene::parse(&text, Some(&dir.join("crease.scene.toml")))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let camera = scene.camera;
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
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
    (rgba, camera, res.frame_passes().to_vec())
}

const SSAO: &str = "intensity = 3.0\nradius = 0.6\nsample_count = 12";

/// SSAO darkens the floor next to the crease (within 0.25 m of the wall) by at least 15%
/// against the same frame without the feature, and leaves the floor 3 m from the wall as it
/// was (within 1%); the frame plan has the prepass and the three SSAO passes before the opaques.
#[test]
fn ssao_darkens_a_crease_and_not_open_floor() {
    let (plain, camera, _) = render_crease(None, false);
    let (occluded, _, plan) = render_crease(Some(SSAO), false);
    let forward = plan.iter().position(|p| *p == FramePass::Forward).unwrap();
    for pass in [
        FramePass::DepthNormals,
        FramePass::Ssao(0),
        FramePass::Ssao(1),
        FramePass::Ssao(2),
    ] {
        let at = plan.iter().position(|p| *p == pass);
        assert!(
            at.is_some_and(|i| i < forward),
            "{pass:?} before the opaques: {plan:?}"
        );
    }
    let (near, far) = crease_ratios(&plain, &occluded, &camera);
    assert!(
        near.len() >= 4 && far.len() >= 4,
        "{} near, {} far",
        near.len(),
        far.len()
    );
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(mean(&near) < 0.85, "near the crease: {near:?}");
    for r in &far {
        assert!((r - 1.0).abs() < 0.01, "open floor changed: {far:?}");
    }
}

/// URP's Low blur quality (Kawase) is one pass after the occlusion, not two, and the crease
/// still darkens while open floor stays as it was.
#[test]
fn kawase_blur_is_one_pass_and_still_darkens_the_crease() {
    let (plain, camera, _) = render_crease(None, false);
    let (occluded, _, plan) = render_crease(Some(&format!("{SSAO}\nblur = \"kawase\"")), false);
    let ssao: Vec<&FramePass> = plan
        .iter()
        .filter(|p| matches!(p, FramePass::Ssao(_)))
        .collect();
    assert_eq!(ssao, [&FramePass::Ssao(0), &FramePass::Ssao(1)], "{plan:?}");
    let (near, far) = crease_ratios(&plain, &occluded, &camera);
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(
        !near.is_empty() && mean(&near) < 0.85,
        "near the crease: {near:?}"
    );
    assert!(
        !far.is_empty() && far.iter().all(|r| (r - 1.0).abs() < 0.01),
        "open floor changed: {far:?}"
    );
}

/// The occluded / plain ratios of the floor's pixels within 0.03 to 0.25 m of the wall (near)
/// and beyond 3 m (far), away from the image border (where the blur and the samples clamp).
fn crease_ratios(
    plain: &[f32],
    occluded: &[f32],
    camera: &penumbra_scene::Camera,
) -> (Vec<f32>, Vec<f32>) {
    let (mut near, mut far) = (Vec::new(), Vec::new());
    for (i, point) in common::ground_points(camera, 48).iter().enumerate() {
        let Some(p) = point else { continue };
        let (x, y) = (i as u32 % 48, i as u32 / 48);
        if !(4..44).contains(&x) || !(4..44).contains(&y) || p.x.abs() > 1.0 {
            continue;
        }
        let ratio = at48(occluded, i)[1] / at48(plain, i)[1];
        let to_wall = p.z + 2.0;
        if (0.03..0.25).contains(&to_wall) {
            near.push(ratio);
        } else if to_wall > 3.0 {
            far.push(ratio);
        }
    }
    (near, far)
}

fn at48(rgba: &[f32], i: usize) -> [f32; 3] {
    [rgba[4 * i], rgba[4 * i + 1], rgba[4 * i + 2]]
}

/// A flat plane facing the camera has no obscurance anywhere, so SSAO leaves it unchanged; and
/// with intensity 0 the crease frame is the frame without the feature.
#[test]
fn ssao_leaves_a_facing_plane_and_intensity_zero_unchanged() {
    let (plain, _, _) = render_crease(None, true);
    let (occluded, _, _) = render_crease(Some(SSAO), true);
    let worst = plain
        .iter()
        .zip(&occluded)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "the facing plane changed by {worst}");
    assert!(plain[4 * (24 * 48 + 24)] > 0.1, "the plane is lit");

    let (plain, _, _) = render_crease(None, false);
    let (zero, _, _) = render_crease(Some("intensity = 0.0\nradius = 0.6"), false);
    let worst = plain
        .iter()
        .zip(&zero)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "intensity 0 changed the frame by {worst}");
}

/// Unknown SSAO settings and a sample count out of range are refused, naming the file and the
/// field.
#[test]
fn bad_ssao_settings_are_refused_with_the_field() {
    let path = std::env::temp_dir().join("bad_ssao.scene.toml");
    let parse = |body: &str| {
        let text = format!("[[render_features]]\ntype = \"ssao\"\nname = \"AO\"\n{body}\n");
        penumbra_scene::Scene::parse(&text, Some(&path))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_else(|| panic!("accepted: {body}"))
    };
    let count = parse("sample_count = 7");
    assert!(
        count.contains("bad_ssao.scene.toml")
            && count.contains("render_features.AO.sample_count")
            && count.contains("4, 8 or 12"),
        "{count}"
    );
    let unknown = parse("strength = 2.0");
    assert!(
        unknown.contains("bad_ssao.scene.toml") && unknown.contains("strength"),
        "{unknown}"
    );
    let blur = parse("blur = \"box\"");
    assert!(
        blur.contains("render_features.AO.blur")
            && blur.contains("bilateral")
            && blur.contains("kawase"),
        "{blur}"
    );
    let event = parse("event = \"AfterRenderingOpaques\"");
    assert!(event.contains("render_features.AO.event"), "{event}");
    let intensity = parse("intensity = -1.0");
    assert!(
        intensity.contains("render_features.AO.intensity"),
        "{intensity}"
    );
}
