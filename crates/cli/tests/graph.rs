//! `penumbra graph ...` and graph materials from the command line: check, compile and export,
//! previews, variants, a graph in a scene, and bad graphs. Rendering needs a GPU adapter
//! (lavapipe on CPU-only machines) and fails without one.

use std::path::{Path, PathBuf};

mod common;
use common::*;

fn cel() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json")
}

#[test]
fn cel_graph_checks_lists_its_variants_and_exports_glsl() {
    let out = penumbra()
        .args(["graph", "check"])
        .arg(cel())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("96 variants"), "{}", text(&out));

    let out = penumbra()
        .args(["shader", "variants"])
        .arg(cel())
        .args(["--pass", "ForwardLit"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(stdout.lines().last(), Some("96 variants"), "{stdout}");
    assert!(
        stdout
            .lines()
            .any(|l| l == "ForwardLit FRESNEL_ON _MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT"),
        "{stdout}"
    );

    let dir = temp_dir("graph-cli", "export");
    let out = penumbra()
        .args(["graph", "compile"])
        .arg(cel())
        .args([
            "--emit",
            "glsl",
            "--keywords",
            "FRESNEL_ON,_MAIN_LIGHT_SHADOWS",
            "--out",
        ])
        .arg(dir.join("cel"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    for ext in ["vert", "frag"] {
        let glsl = std::fs::read_to_string(dir.join(format!("cel.{ext}"))).unwrap();
        assert!(glsl.starts_with("#version 450"), "cel.{ext}");
        assert!(!glsl.contains("naga_oil"), "cel.{ext} keeps mangled names");
    }
}

#[test]
fn bad_graph_names_the_node_and_port() {
    let dir = temp_dir("graph-cli", "bad");
    let graph = dir.join("bad.graph.json");
    std::fs::write(
        &graph,
        r#"{"format": 1, "kind": "unlit",
            "nodes": [{"id": "a", "type": "Float"}, {"id": "m", "type": "Multiply"}],
            "edges": [{"from": "a.Out", "to": "m.Nope"}],
            "outputs": {"Color": "m.Out"}}"#,
    )
    .unwrap();
    let out = penumbra()
        .args(["graph", "check"])
        .arg(&graph)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let message = text(&out);
    assert!(
        message.contains("bad.graph.json") && message.contains("m") && message.contains("Nope"),
        "{message}"
    );
    assert!(!message.contains("panicked"));
}

#[test]
fn node_preview_and_a_graph_material_render() {
    let dir = temp_dir("graph-cli", "preview");
    let exr = dir.join("ramp.exr");
    let out = penumbra()
        .args(["graph", "preview"])
        .arg(cel())
        .args([
            "--node",
            "diffuse_ramp",
            "--mesh",
            "sphere",
            "--size",
            "32",
            "--out",
        ])
        .arg(&exr)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "GPU tests need an adapter (apt-get install mesa-vulkan-drivers):\n{}",
        text(&out)
    );
    let image = image::open(&exr).unwrap().to_rgba32f();
    assert_eq!(image.dimensions(), (32, 32));
    // The sphere covers the centre (alpha 1) and not the corner (cleared to 0).
    assert_eq!(image.get_pixel(16, 16).0[3], 1.0);
    assert_eq!(image.get_pixel(0, 0).0[3], 0.0);

    // The cel graph as a scene material, with Use Fresnel turned off for one material.
    let scene = dir.join("cel.scene.toml");
    std::fs::write(
        &scene,
        format!(
            "[materials.on]\ngraph = \"{g}\"\n[materials.off]\ngraph = \"{g}\"\ndisabled_keywords = [\"FRESNEL_ON\"]\n\
             [[objects]]\nname = \"a\"\nmesh = \"sphere\"\nposition = [-0.6, 0, 0]\nmaterial = \"on\"\n\
             [[objects]]\nname = \"b\"\nmesh = \"sphere\"\nposition = [0.6, 0, 0]\nmaterial = \"off\"\n",
            g = cel().display()
        ),
    )
    .unwrap();
    let capture = dir.join("capture");
    let out = penumbra()
        .arg("render")
        .arg(&scene)
        .args(["--width", "160", "--height", "90", "--capture"])
        .arg(&capture)
        .arg("--out")
        .arg(dir.join("cel.png"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let events = std::fs::read_to_string(capture.join("events.json")).unwrap();
    let events: serde_json::Value = serde_json::from_str(&events).unwrap();
    let forward = events["passes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["light_mode"] == "ForwardLit")
        .unwrap();
    for draw in forward["draws"].as_array().unwrap() {
        let keywords: Vec<&str> = draw["keywords"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_str().unwrap())
            .collect();
        let fresnel = keywords.contains(&"FRESNEL_ON");
        match draw["material"].as_str().unwrap() {
            "on" => assert!(fresnel, "{keywords:?}"),
            "off" => assert!(!fresnel, "{keywords:?}"),
            other => panic!("unexpected material {other}"),
        }
        assert!(
            keywords.contains(&"_MAIN_LIGHT_SHADOWS_CASCADE"),
            "{keywords:?}"
        );
    }
}
