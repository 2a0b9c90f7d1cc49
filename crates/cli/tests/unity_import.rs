//! `penumbra graph import`: Unity Shader Graph files through the CLI, then `penumbra graph
//! check` on what it wrote; exit codes 0 (exact), 3 (written, with gaps) and 1 (nothing written).

mod common;

use std::path::{Path, PathBuf};

use common::{penumbra, repo, temp_dir, text};

/// `<repo>/../shared/unity-graphs`, or one folder further up (a worktree under `<root>/wt/`).
fn fixtures() -> PathBuf {
    for up in ["../shared/unity-graphs", "../../shared/unity-graphs"] {
        let p = repo().join(up);
        if p.is_dir() {
            return p;
        }
    }
    panic!(
        "the Unity fixtures are missing: expected {}",
        repo().join("../shared/unity-graphs").display()
    );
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
    let ramp = fixtures().join("../assets/ramps/lighting_ramp.png");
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
    // Written, but the Lit stack is approximated (Blinn-Phong): exit code 3.
    assert_eq!(run.status.code(), Some(3), "{t}");
    assert!(
        t.contains("needs attention:") && t.contains("Blinn-Phong"),
        "{t}"
    );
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
    assert!(t.contains("ForwardLit: 12 variants"), "{t}");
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
