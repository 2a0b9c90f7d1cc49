//! `penumbra graph import`: Unity Shader Graph files through the CLI, then `penumbra graph
//! check` on what it wrote; exit codes 0 (exact), 3 (written, with gaps) and 1 (nothing written).

mod common;

use std::path::{Path, PathBuf};

use common::{penumbra, repo, temp_dir, text};

/// The Unity fixtures, copied into the repository (tests/data/unity-graphs, MIT, with their
/// licences) from the workplace's shared folder so a clean clone tests them.
fn fixtures() -> PathBuf {
    let p = repo().join("tests/data/unity-graphs");
    assert!(
        p.is_dir(),
        "the Unity fixtures are missing: expected {}",
        p.display()
    );
    p
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_tree(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn the_seed_graph_imports_with_a_report_and_passes_graph_check() {
    let dir = temp_dir("unity", "seed");
    let project = dir.join("cel-shading-urp");
    copy_tree(&fixtures().join("cel-shading-urp"), &project);
    // Textures: the seed's ramp where LightingRamp.png.meta says; a stand-in file for the
    // albedo (.tif, which the report says Penumbra cannot load).
    // (examples/graphs/cel/lighting_ramp.png is the seed's ramp, byte for byte.)
    let ramp = repo().join("examples/graphs/cel/lighting_ramp.png");
    std::fs::copy(&ramp, project.join("Assets/Textures/LightingRamp.png")).unwrap();
    std::fs::copy(
        &ramp,
        project.join("Assets/ExampleAssets/Textures/Props/Jigsaw/Jigsaw_Albedo.tif"),
    )
    .unwrap();
    let out = dir.join("out/cel.graph.json");
    let report = dir.join("out/cel.import.json");
    let wgsl = repo().join("examples/graphs/cel/get_lighting.wgsl");
    let run = penumbra()
        .args(["graph", "import"])
        .arg(project.join("Assets/Shaders/Cel-shaded.shadergraph"))
        .arg("--out")
        .arg(&out)
        .arg("--report")
        .arg(&report)
        .arg("--custom-function")
        .arg(format!("MainLight={}", wgsl.display()))
        .output()
        .unwrap();
    let t = text(&run);
    // Written, but the albedo texture needs attention (.tif): exit code 3. The Lit stack is
    // URP's PBR Lit in the metallic workflow, as the Unity graph's.
    assert_eq!(run.status.code(), Some(3), "{t}");
    assert!(
        t.contains("needs attention:") && t.contains("Jigsaw_Albedo.tif` is .tif"),
        "{t}"
    );
    assert!(t.contains("URP's PBR Lit, metallic workflow"), "{t}");
    assert!(t.contains(&format!("wrote {}", out.display())), "{t}");
    assert!(dir.join("out/MainLighting.subgraph.json").is_file());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["status"], "approximated");
    assert_eq!(json["graphs"].as_array().unwrap().len(), 2);
    assert_eq!(json["graphs"][0]["kind"], "lit");
    assert_eq!(json["graphs"][1]["kind"], "subgraph");
    let check = penumbra()
        .args(["graph", "check"])
        .arg(&out)
        .output()
        .unwrap();
    let t = text(&check);
    assert!(check.status.success(), "{t}");
    assert!(t.contains("ForwardLit: 96 variants"), "{t}");
    assert!(t.contains("keywords on by default: FRESNEL_ON"), "{t}");

    // Again without --force: refused, nothing changed.
    let before = std::fs::read(&out).unwrap();
    let again = penumbra()
        .args(["graph", "import"])
        .arg(project.join("Assets/Shaders/Cel-shaded.shadergraph"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(1));
    assert!(
        text(&again).contains("the output exists; pass --force"),
        "{}",
        text(&again)
    );
    assert_eq!(std::fs::read(&out).unwrap(), before);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_exact_import_exits_0_and_checks() {
    let dir = temp_dir("unity", "exact");
    let out = dir.join("uv.graph.json");
    let run = penumbra()
        .args(["graph", "import"])
        .arg(
            fixtures()
                .join("shader-graph-basics-2022-3/Assets/Shaders/Video/VisualizeUV.shadergraph"),
        )
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run));
    assert!(text(&run).contains(": exact"), "{}", text(&run));
    let check = penumbra()
        .args(["graph", "check"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(check.status.success(), "{}", text(&check));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_1_naming_the_file_and_place_and_writes_nothing() {
    let dir = temp_dir("unity", "bad");
    std::fs::create_dir_all(dir.join("Assets")).unwrap();
    let bad = dir.join("Assets/bad.shadergraph");
    std::fs::write(&bad, "{\n  \"m_SGVersion\": 3,\n  \"m_Type\": \"UnityEditor.ShaderGraph.GraphData\",\n  \"m_Nodes\": [").unwrap();
    let out = dir.join("out/bad.graph.json");
    let run = penumbra()
        .args(["graph", "import"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let t = text(&run);
    assert_eq!(run.status.code(), Some(1), "{t}");
    assert!(
        t.contains(&format!("{}:4:", bad.display())) && t.contains("truncated"),
        "{t}"
    );
    assert!(!dir.join("out").exists());
    let run = penumbra()
        .args(["graph", "import"])
        .arg(&bad)
        .args(["--custom-function", "MainLight"])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    assert!(
        text(&run).contains("--custom-function takes NAME=FILE.wgsl"),
        "{}",
        text(&run)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The seed's imported graph renders like the hand-made examples/graphs/cel/cel.graph.json:
/// per pixel within 2e-3 on EXR, Use Fresnel on (left sphere) and off (right), the same ramp
/// bound through each scene's material. GPU (lavapipe without one).
#[test]
fn the_imported_seed_renders_like_the_hand_made_cel_graph() {
    let dir = temp_dir("unity", "render");
    let project = dir.join("cel-shading-urp");
    copy_tree(&fixtures().join("cel-shading-urp"), &project);
    // (examples/graphs/cel/lighting_ramp.png is the seed's ramp, byte for byte.)
    let ramp = repo().join("examples/graphs/cel/lighting_ramp.png");
    std::fs::copy(&ramp, project.join("Assets/Textures/LightingRamp.png")).unwrap();
    // The albedo default must exist for the graph to load; the scenes bind white instead.
    std::fs::copy(
        &ramp,
        project.join("Assets/ExampleAssets/Textures/Props/Jigsaw/Jigsaw_Albedo.tif"),
    )
    .unwrap();
    let out = dir.join("imported/cel.graph.json");
    let run = penumbra()
        .args(["graph", "import"])
        .arg(project.join("Assets/Shaders/Cel-shaded.shadergraph"))
        .arg("--out")
        .arg(&out)
        .arg("--custom-function")
        .arg(format!(
            "MainLight={}",
            repo()
                .join("examples/graphs/cel/get_lighting.wgsl")
                .display()
        ))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(3), "{}", text(&run));
    let render = |graph: &Path, albedo: &str, name: &str| -> Vec<f32> {
        let scene = dir.join(format!("{name}.scene.toml"));
        let props = format!(
            "properties = {{ _Tint = {{ srgb = [0.8, 0.3, 0.2] }}, _Smoothness = 0.6, _RimStrength = 0.4, _LightRamp = \"{}\", {albedo} = \"white\" }}",
            ramp.display()
        );
        std::fs::write(
            &scene,
            format!(
                "[materials.on]\ngraph = \"{g}\"\n{props}\n[materials.off]\ngraph = \"{g}\"\n{props}\ndisabled_keywords = [\"FRESNEL_ON\"]\n\
                 [[objects]]\nname = \"a\"\nmesh = \"sphere\"\nposition = [-0.6, 0, 0]\nmaterial = \"on\"\n\
                 [[objects]]\nname = \"b\"\nmesh = \"sphere\"\nposition = [0.6, 0, 0]\nmaterial = \"off\"\n",
                g = graph.display()
            ),
        )
        .unwrap();
        let exr = dir.join(format!("{name}.exr"));
        let r = penumbra()
            .arg("render")
            .arg(&scene)
            .args(["--width", "128", "--height", "72", "--out"])
            .arg(&exr)
            .output()
            .unwrap();
        assert!(
            r.status.success(),
            "GPU tests need an adapter (apt-get install mesa-vulkan-drivers):\n{}",
            text(&r)
        );
        image::open(&exr).unwrap().to_rgba32f().into_raw()
    };
    // The shipped cel graph lights with the simple (Blinn-Phong) stack; the Unity graph is URP's
    // PBR Lit, so the comparison takes a copy of the shipped graph in the metallic workflow.
    let hand_dir = dir.join("hand");
    copy_tree(&repo().join("examples/graphs/cel"), &hand_dir);
    let hand_graph = hand_dir.join("cel.graph.json");
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&hand_graph).unwrap()).unwrap();
    doc["settings"]["workflow"] = serde_json::json!("metallic");
    std::fs::write(&hand_graph, doc.to_string()).unwrap();
    let hand = render(&hand_graph, "_BaseMap", "hand");
    let imported = render(&out, "_AlbedoTex", "imported");
    assert_eq!(hand.len(), imported.len());
    let (mut worst, mut at) = (0.0f32, 0);
    for (i, (a, b)) in hand.iter().zip(&imported).enumerate() {
        if (a - b).abs() > worst {
            worst = (a - b).abs();
            at = i / 4;
        }
    }
    eprintln!("largest difference {worst} at pixel {at}");
    assert!(
        worst <= 2e-3,
        "pixel ({}, {}) differs by {worst}",
        at % 128,
        at / 128
    );
    // The spheres are lit, not background: the image is not trivially equal.
    let centre = (36 * 128 + 40) * 4;
    assert!(
        hand[centre..centre + 3].iter().any(|c| *c > 0.01),
        "{:?}",
        &hand[centre..centre + 4]
    );
    std::fs::remove_dir_all(&dir).ok();
}
