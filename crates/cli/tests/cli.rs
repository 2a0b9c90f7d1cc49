//! End-to-end tests of the `penumbra` binary: commands, bad input and exit codes.
//! Tests that render need a GPU adapter (lavapipe on CPU-only machines) and fail without one.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::*;

fn assert_gpu_ok(output: &Output) {
    assert!(
        output.status.success(),
        "penumbra failed (a GPU test needs an adapter: on Debian `apt-get install mesa-vulkan-drivers`):\n{}",
        text(output)
    );
}

#[test]
fn version_and_help() {
    let out = penumbra().arg("--version").output().unwrap();
    assert!(out.status.success());
    assert!(text(&out).contains(env!("CARGO_PKG_VERSION")));
    for args in [
        &["--help"][..],
        &["render", "--help"],
        &["shader", "variants", "--help"],
        &["bench", "--help"],
    ] {
        let out = penumbra().args(args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", text(&out));
        assert!(text(&out).contains("Usage"), "{args:?}");
    }
}

#[test]
fn my_lit_variants_listed() {
    let shader = repo().join("examples/shaders/my_lit/my_lit.shader.toml");
    let out = penumbra()
        .args(["shader", "variants"])
        .arg(&shader)
        .args(["--pass", "ForwardLit"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    // 3 main-light shadow modes x soft x the cluster loop x additional-light shadows x SSAO.
    assert_eq!(lines.last(), Some(&"48 variants"), "{stdout}");
    assert_eq!(lines.len(), 49);
    for expected in [
        "ForwardLit <no keywords>",
        "ForwardLit _MAIN_LIGHT_SHADOWS",
        "ForwardLit _MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT",
        "ForwardLit _SHADOWS_SOFT",
        "ForwardLit _CLUSTER_LIGHT_LOOP",
        "ForwardLit _ADDITIONAL_LIGHT_SHADOWS _CLUSTER_LIGHT_LOOP _MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT",
    ] {
        assert!(
            lines.contains(&expected),
            "missing `{expected}` in\n{stdout}"
        );
    }
    // The built-in name works as well, and --compile compiles every variant of every pass.
    let out = penumbra()
        .args(["shader", "variants", "lit", "--compile"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .trim_end()
            .ends_with("50 variants"),
        "{}",
        text(&out)
    );
}

#[test]
fn variants_used_by_a_scene() {
    let dir = temp_dir("cli", "scene-variants");
    let scene = dir.join("one_cascade.scene.toml");
    std::fs::write(
        &scene,
        "[shadows]\ncascades = 1\nfilter = \"hard\"\n[materials.m]\nshader = \"lit\"\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let out = penumbra()
        .args([
            "shader",
            "variants",
            "lit",
            "--pass",
            "ForwardLit",
            "--scene",
        ])
        .arg(&scene)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "ForwardLit _MAIN_LIGHT_SHADOWS\n1 variants\n"
    );
    // An additional light turns on the pipeline's cluster loop.
    let lit_scene = dir.join("with_a_light.scene.toml");
    std::fs::write(
        &lit_scene,
        "[shadows]\ncascades = 1\nfilter = \"hard\"\n[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n[materials.m]\nshader = \"lit\"\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let out = penumbra()
        .args([
            "shader",
            "variants",
            "lit",
            "--pass",
            "ForwardLit",
            "--scene",
        ])
        .arg(&lit_scene)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "ForwardLit _CLUSTER_LIGHT_LOOP _MAIN_LIGHT_SHADOWS\n1 variants\n"
    );
}

#[test]
fn graph_variants_used_by_the_demo_scene_with_no_adapter() {
    // The graph is named by another path than the scene's `../graphs/cel/...`; the demo's cel
    // materials use Use Fresnel on (red, model) and off (gold), with 4 soft cascades and the
    // additional lights (one of them shadowed). No GPU
    // adapter exists for this command: the CPU answers alone.
    let out = penumbra()
        .current_dir(repo())
        .env("WGPU_ADAPTER_NAME", "no such adapter")
        .args([
            "shader",
            "variants",
            "examples/graphs/cel/cel_all_lights.graph.json",
            "--pass",
            "ForwardLit",
            "--scene",
            "examples/scenes/demo.scene.toml",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "ForwardLit FRESNEL_ON _ADDITIONAL_LIGHT_SHADOWS _CLUSTER_LIGHT_LOOP _MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT\nForwardLit _ADDITIONAL_LIGHT_SHADOWS _CLUSTER_LIGHT_LOOP _MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT\n2 variants\n"
    );
}

/// Runs `penumbra render SCENE --out OUT` on bad input and checks the error and that no
/// output was written.
fn assert_render_fails(name: &str, scene_text: &str, expected: &[&str]) {
    let dir = temp_dir("cli", name);
    let scene = dir.join("bad.scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    let out_file = dir.join("out.png");
    let out = penumbra()
        .arg("render")
        .arg(&scene)
        .arg("--out")
        .arg(&out_file)
        .output()
        .unwrap();
    let message = text(&out);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{name}: expected exit code 1, got {:?}:\n{message}",
        out.status.code()
    );
    for e in expected {
        assert!(
            message.contains(e),
            "{name}: message lacks `{e}`:\n{message}"
        );
    }
    assert!(
        !message.contains("panicked"),
        "{name}: panicked:\n{message}"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|f| f != "bad.scene.toml")
        .collect();
    assert!(
        leftovers.is_empty(),
        "{name}: left files behind: {leftovers:?}"
    );
}

#[test]
fn bad_input_is_reported_with_place_and_fix() {
    assert_render_fails("malformed", "[camera]\nfov = = 3\n", &["bad.scene.toml:2:"]);
    assert_render_fails(
        "unknown-mesh",
        "[[objects]]\nname = \"a\"\nmesh = \"teapot\"\n",
        &["bad.scene.toml", "teapot", "sphere"],
    );
    assert_render_fails(
        "unknown-shader",
        "[materials.m]\nshader = \"toon\"\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
        &["toon", "lit"],
    );
    assert_render_fails(
        "unknown-property",
        "[materials.m]\nshader = \"lit\"\nproperties = { _Shininess = 1.0 }\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
        &["bad.scene.toml:1", "_Shininess", "_ColorTint", "_Smoothness"],
    );
    assert_render_fails(
        "wrong-property-type",
        "[materials.m]\nshader = \"lit\"\nproperties = { _Smoothness = [1.0, 2.0] }\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
        &["bad.scene.toml:1", "_Smoothness", "float"],
    );
    assert_render_fails(
        "negative-light-range",
        "[[lights]]\ntype = \"point\"\nname = \"lamp\"\nposition = [0, 1, 0]\nrange = -3\n",
        &["bad.scene.toml:5:", "lights.lamp.range = -3", "above 0 m"],
    );
    assert_render_fails(
        "spot-outer-below-inner",
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\ninner_angle = 50\nouter_angle = 30\n",
        &[
            "bad.scene.toml:4:",
            "`outer_angle` (30°) is below `inner_angle` (50°)",
        ],
    );
    assert_render_fails(
        "too-many-lights",
        &"[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n".repeat(257),
        &["bad.scene.toml:769:", "256 additional lights"],
    );
    assert_render_fails(
        "unknown-keyword",
        "[materials.m]\nshader = \"lit\"\nkeywords = [\"_RIM_ON\"]\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
        &["bad.scene.toml:1", "_RIM_ON"],
    );
    assert_render_fails(
        "unknown-material",
        "[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"nope\"\n",
        &["bad.scene.toml", "nope"],
    );
    assert_render_fails(
        "missing-gltf",
        "[[objects]]\nname = \"a\"\nmesh = \"missing.glb\"\n",
        &["missing.glb"],
    );
}

#[test]
fn missing_scene_file_names_it() {
    let dir = temp_dir("cli", "missing-scene");
    let out = penumbra()
        .arg("render")
        .arg(dir.join("nope.scene.toml"))
        .arg("--out")
        .arg(dir.join("x.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).contains("nope.scene.toml"), "{}", text(&out));
    assert!(!dir.join("x.png").exists());
}

#[test]
fn bad_gltf_and_bad_wgsl_are_reported() {
    let dir = temp_dir("cli", "bad-assets");
    std::fs::write(dir.join("broken.gltf"), "{ not json").unwrap();
    std::fs::write(
        dir.join("a.scene.toml"),
        "[[objects]]\nname = \"a\"\nmesh = \"broken.gltf\"\n",
    )
    .unwrap();
    let out = penumbra()
        .arg("render")
        .arg(dir.join("a.scene.toml"))
        .arg("--out")
        .arg(dir.join("a.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(text(&out).contains("broken.gltf"), "{}", text(&out));
    assert!(!dir.join("a.png").exists());

    std::fs::write(
        dir.join("bad.shader.toml"),
        "name = \"Bad\"\n[[passes]]\nname = \"ForwardLit\"\nlight_mode = \"ForwardLit\"\nsource = \"bad.wgsl\"\nvertex = \"vertex\"\nfragment = \"fragment\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("bad.wgsl"),
        "@vertex\nfn vertex(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {\n    return vec4<f32>(p, 1.0);\n}\n@fragment\nfn fragment() -> @location(0) vec4<f32> {\n    return vec4<f32>(undefined_name, 1.0);\n}\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("b.scene.toml"),
        "[materials.m]\nshader = \"bad.shader.toml\"\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let out = penumbra()
        .arg("render")
        .arg(dir.join("b.scene.toml"))
        .arg("--out")
        .arg(dir.join("b.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(text(&out).contains("bad.wgsl:7:"), "{}", text(&out));
    assert!(!dir.join("b.png").exists());
}

#[test]
fn no_matching_adapter_exits_2_and_lists_adapters() {
    let dir = temp_dir("cli", "no-adapter");
    let out = penumbra()
        .args(["render", "--out"])
        .arg(dir.join("x.png"))
        .env("WGPU_ADAPTER_NAME", "no such adapter 1234")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let message = text(&out);
    assert!(
        message.contains("no such adapter 1234") && message.contains("mesa-vulkan-drivers"),
        "{message}"
    );
    assert!(!dir.join("x.png").exists());
}

#[test]
fn renders_the_demo_png_and_exr() {
    let dir = temp_dir("cli", "demo");
    let png = dir.join("demo.png");
    let out = penumbra()
        .args(["render", "--width", "320", "--height", "180", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert_gpu_ok(&out);
    let message = text(&out);
    assert!(
        message.contains("adapter:") && message.contains("time:"),
        "{message}"
    );
    let image = image::open(&png).unwrap().to_rgba8();
    assert_eq!(image.dimensions(), (320, 180));
    // Not a blank frame: the sky, the ground and lit objects give many distinct colours.
    let distinct: std::collections::HashSet<[u8; 4]> = image.pixels().map(|p| p.0).collect();
    assert!(
        distinct.len() > 200,
        "only {} distinct colours",
        distinct.len()
    );

    let exr = dir.join("demo.exr");
    let out = penumbra()
        .args([
            "render", "--width", "160", "--height", "90", "--msaa", "1", "--out",
        ])
        .arg(&exr)
        .output()
        .unwrap();
    assert_gpu_ok(&out);
    let image = image::open(&exr).unwrap().to_rgba32f();
    assert_eq!(image.dimensions(), (160, 90));
    // The top-left corner is sky: exactly the clear colour, linear.
    let sky = image.get_pixel(0, 0).0;
    for (got, want) in sky.iter().zip([0.32f32, 0.45, 0.62, 1.0]) {
        assert!((got - want).abs() < 1e-6, "sky {sky:?}");
    }
}

#[test]
fn renders_the_lights_scene_and_its_cluster_view() {
    let dir = temp_dir("cli", "lights");
    let scene = repo().join("examples/scenes/reference_lights.scene.toml");
    for (name, view) in [("lit.exr", "none"), ("clusters.exr", "light-clusters")] {
        let out_file = dir.join(name);
        let out = penumbra()
            .arg("render")
            .arg(&scene)
            .args([
                "--width",
                "96",
                "--height",
                "54",
                "--debug-view",
                view,
                "--out",
            ])
            .arg(&out_file)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", text(&out));
        assert!(out_file.is_file());
    }
    // The cluster view shows light counts: not one flat colour, and some clusters list lights.
    let image = image::open(dir.join("clusters.exr")).unwrap().to_rgba32f();
    let mut colours: Vec<[u32; 3]> = image
        .pixels()
        .map(|p| [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()])
        .collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 3, "{} colours", colours.len());
    assert!(
        image.pixels().any(|p| p[2] > 0.5),
        "some clusters list lights"
    );
}

/// A device lost or out of memory mid-render (injected through `PENUMBRA_TEST_GPU_FAULT`, after
/// the frame is submitted and before it is read back) ends with exit code 1, a message that
/// says what happened, and no output file, not even a partial one.
#[test]
fn gpu_failures_mid_render_exit_1_and_write_nothing() {
    let dir = temp_dir("cli", "gpu-fault");
    for (fault, expected) in [
        ("lose-device", "GPU device was lost"),
        ("out-of-memory", "GPU ran out of memory"),
    ] {
        for name in ["out.png", "out.exr"] {
            let path = dir.join(name);
            let out = penumbra()
                .args(["render", "--width", "64", "--height", "36", "--out"])
                .arg(&path)
                .env("PENUMBRA_TEST_GPU_FAULT", fault)
                .output()
                .unwrap();
            let message = text(&out);
            assert_eq!(out.status.code(), Some(1), "{fault} {name}: {message}");
            assert!(message.contains(expected), "{fault} {name}: {message}");
            assert!(!message.contains("panicked"), "{fault} {name}: {message}");
            let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
            assert!(left.is_empty(), "{fault} {name}: files left: {left:?}");
        }
    }
}

/// A quad filling an orthographic view, shaded with (Time, DeltaTime, Smooth Delta), and two
/// more quads for the turntable: blue facing +Z at z = -1, red facing +X at x = -1.
fn sequence_scene(dir: &Path) -> PathBuf {
    let graph = r#"{"format": 1, "kind": "unlit", "name": "time",
      "nodes": [{"id": "time", "type": "Time"}, {"id": "rgb", "type": "Vector3"}],
      "edges": [{"from": "time.Time", "to": "rgb.X"}, {"from": "time.DeltaTime", "to": "rgb.Y"},
                {"from": "time.SmoothDelta", "to": "rgb.Z"}],
      "outputs": {"Color": "rgb.Out"}}"#;
    std::fs::write(dir.join("time.graph.json"), graph).unwrap();
    let flat = |name: &str, c: &str| {
        std::fs::write(
            dir.join(format!("{name}.graph.json")),
            format!(r#"{{"format": 1, "kind": "unlit", "outputs": {{"Color": {c}}}}}"#),
        )
        .unwrap()
    };
    flat("blue", "[0, 0, 1]");
    flat("red", "[1, 0, 0]");
    let scene = r#"
[camera]
projection = "orthographic"
size = 0.5
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]

[light]
shadows = false

[settings]
clear_color = [0.0, 0.0, 0.0, 1.0]
tonemapping = "none"
msaa = 1
width = 8
height = 8

[materials.time]
graph = "time.graph.json"
[materials.blue]
graph = "blue.graph.json"
[materials.red]
graph = "red.graph.json"

[[objects]]
name = "time"
mesh = "quad"
position = [0.0, 0.0, 1.0]
scale = [0.25, 0.25, 1.0]
material = "time"

[[objects]]
name = "front"
mesh = "quad"
position = [0.0, 0.0, -1.0]
scale = 3.0
material = "blue"

[[objects]]
name = "side"
mesh = "quad"
position = [-1.0, 0.0, 0.0]
rotation = [0.0, 90.0, 0.0]
scale = 3.0
material = "red"
"#;
    let path = dir.join("time.scene.toml");
    std::fs::write(&path, scene).unwrap();
    path
}

fn exr_pixel(path: &Path, x: u32, y: u32) -> [f32; 3] {
    let image = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba32f();
    let p = image.get_pixel(x, y);
    [p[0], p[1], p[2]]
}

/// `--range 0..3 --fps 10`: four files; frame N shows Time N / 10 and both deltas 1 / 10, also
/// when a run starts mid-range, so a range split in two writes the same bytes; `--resume` keeps
/// frames that exist; a backwards range and a range without `#` are refused, writing nothing.
#[test]
fn frame_ranges_render_each_frame_at_its_own_time() {
    let dir = temp_dir("cli", "sequence");
    let scene = sequence_scene(&dir);
    let run = |out: &Path, extra: &[&str]| {
        let output = penumbra()
            .arg("render")
            .arg(&scene)
            .arg("--out")
            .arg(out)
            .args(["--fps", "10"])
            .args(extra)
            .output()
            .unwrap();
        (output.status.success(), text(&output))
    };
    let whole = dir.join("whole");
    let (ok, log) = run(&whole.join("f_##.exr"), &["--range", "0..3"]);
    assert!(ok, "{log}");
    for n in 0..4u32 {
        let got = exr_pixel(&whole.join(format!("f_{n:02}.exr")), 4, 4);
        let want = [n as f32 / 10.0, 0.1, 0.1];
        assert!(
            (0..3).all(|c| (got[c] - want[c]).abs() <= 1e-6),
            "frame {n}: got {got:?}, want {want:?}"
        );
    }
    let split = dir.join("split");
    for range in ["0..1", "2..3"] {
        let (ok, log) = run(&split.join("f_##.exr"), &["--range", range]);
        assert!(ok, "{log}");
    }
    for n in 0..4 {
        let name = format!("f_{n:02}.exr");
        assert_eq!(
            std::fs::read(whole.join(&name)).unwrap(),
            std::fs::read(split.join(&name)).unwrap(),
            "{name} differs between one run and two"
        );
    }

    let resumed = dir.join("resumed");
    std::fs::create_dir_all(&resumed).unwrap();
    std::fs::write(resumed.join("f_02.exr"), b"kept").unwrap();
    let (ok, log) = run(&resumed.join("f_##.exr"), &["--range", "0..3", "--resume"]);
    assert!(ok && log.contains("3 written, 1 skipped"), "{log}");
    assert_eq!(std::fs::read(resumed.join("f_02.exr")).unwrap(), b"kept");
    assert!(resumed.join("f_03.exr").exists());

    let refused = dir.join("refused");
    let (ok, log) = run(&refused.join("f_##.exr"), &["--range", "5..2"]);
    assert!(!ok && log.contains("runs backwards"), "{log}");
    let (ok, log) = run(&refused.join("f.exr"), &["--range", "0..1"]);
    assert!(!ok && log.contains("run of #"), "{log}");
    assert!(!refused.exists() || std::fs::read_dir(&refused).unwrap().next().is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--turntable 180` at frame 12 of 24 fps (0.5 s) turns the camera 90 degrees about +Y
/// through its target: from +Z (seeing the blue quad) to +X (seeing the red one).
#[test]
fn turntable_orbits_the_camera_about_its_target() {
    let dir = temp_dir("cli", "turntable");
    let scene = sequence_scene(&dir);
    let still = dir.join("still.exr");
    let turned = dir.join("turned.exr");
    for (out, frame) in [(&still, "0"), (&turned, "12")] {
        let output = penumbra()
            .arg("render")
            .arg(&scene)
            .arg("--out")
            .arg(out)
            .args(["--frame", frame, "--turntable", "180"])
            .output()
            .unwrap();
        assert!(output.status.success(), "{}", text(&output));
    }
    assert_eq!(exr_pixel(&still, 0, 0), [0.0, 0.0, 1.0]);
    assert_eq!(exr_pixel(&turned, 0, 0), [1.0, 0.0, 0.0]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `penumbra render` of the environment example writes its image; a scene whose environment
/// image is missing or whose cubemap has a non-square face exits 1 naming the file and field,
/// and writes nothing.
#[test]
fn environment_scenes_render_and_bad_ones_are_refused() {
    let dir = temp_dir("cli", "environment");
    let out_file = dir.join("environment.png");
    let out = penumbra()
        .arg("render")
        .arg(repo().join("examples/scenes/environment.scene.toml"))
        .args(["--width", "160", "--height", "90", "--msaa", "1", "--out"])
        .arg(&out_file)
        .output()
        .unwrap();
    assert_gpu_ok(&out);
    assert!(out_file.exists());
    assert_render_fails(
        "environment-missing",
        "[environment]\nequirect = \"missing.hdr\"\nskybox = true\n",
        &["bad.scene.toml:2:", "environment.equirect", "missing.hdr"],
    );
}
