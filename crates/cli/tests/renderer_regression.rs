//! The second-generation renderer (long-lived Renderer, passes, instanced object data) against
//! EXRs the first generation rendered before the change (tests/data/before, 320x180): the
//! reference scene (10x10 spheres, 4 cascades) and reference_many (1000 spheres, heavily
//! instanced), and the demo (cel graph and my_lit materials, soft cascaded shadows). Every
//! channel of every pixel must match within 1/255.
//!
//! demo.exr matched the first generation too, until the node library adopted Unity's desktop
//! UnpackNormal (x, y = rg * 2 - 1, z rebuilt) and an exact float `bump` default (docs/nodes.md):
//! a documented fix that moves the cel shading of normal-mapped surfaces. It was rendered again
//! after that fix, with the second-generation renderer, and now guards it.
//!
//! Each scene is rendered with the first generation's settings where a default changed since:
//! 32-bit float shadow maps and a 10 % cascade blend band. The demo's inverted-hull outlines
//! (a render feature added after both) are disabled for the comparison.

mod common;

use common::{penumbra, repo, temp_dir, text};

fn read_exr(path: &std::path::Path) -> (u32, u32, Vec<f32>) {
    let image = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba32f();
    (image.width(), image.height(), image.into_raw())
}

/// The scene file to render: the example itself, or for the demo a copy with its render
/// features disabled and without its additional lights (its relative paths made absolute, so
/// the copy loads from `dir`).
fn scene_file(name: &str, dir: &std::path::Path) -> std::path::PathBuf {
    let path = repo().join(format!("examples/scenes/{name}.scene.toml"));
    if name != "demo" {
        return path;
    }
    let examples = repo().join("examples");
    let full = std::fs::read_to_string(&path).unwrap();
    // The additional lights and the every-light cel graph came after both generations' golden:
    // the copy is the demo as it was, lit by the main light through cel.graph.json.
    let (before_lights, rest) = full
        .split_once("# ---- additional lights")
        .expect("the demo marks its additional lights");
    let (_, after_lights) = rest
        .split_once("# ---- end of additional lights")
        .expect("the demo marks the end of its additional lights");
    let text = format!("{before_lights}{after_lights}")
        .replace("cel_all_lights.graph.json", "cel.graph.json")
        .replace("\"../", &format!("\"{}/", examples.display()))
        .replace(
            "[[render_features]]",
            "[[render_features]]\nenabled = false",
        );
    assert!(
        text.contains("enabled = false") && !text.contains("[[lights]]"),
        "the demo has a render feature to disable and lights to leave out"
    );
    let copy = dir.join("demo-without-features.scene.toml");
    std::fs::write(&copy, text).unwrap();
    copy
}

fn check_scene(name: &str) {
    let dir = temp_dir("regression", name);
    let out = dir.join(format!("{name}.exr"));
    let output = penumbra()
        .arg("render")
        .arg(scene_file(name, &dir))
        // The first generation's shadow maps were 32-bit float; 16 bits (the default now) are
        // checked by the shadow tests instead.
        .args(["--shadow-depth", "depth32float"])
        // The first generation blended cascades over 10 % of each (its default; the default is
        // now URP's, no blending).
        .args(["--cascade-blend", "0.1"])
        .args(["--width", "320", "--height", "180", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", text(&output));
    let before = repo().join(format!("crates/cli/tests/data/before/{name}.exr"));
    let (w0, h0, want) = read_exr(&before);
    let (w1, h1, got) = read_exr(&out);
    assert_eq!((w0, h0), (w1, h1));
    let mut worst = (0.0f32, 0usize);
    for (i, (a, b)) in want.iter().zip(&got).enumerate() {
        let d = (a - b).abs();
        if d > worst.0 || d.is_nan() {
            worst = (d, i);
        }
    }
    let pixel = worst.1 / 4;
    assert!(
        worst.0 <= 1.0 / 255.0,
        "{name}: channel {} of pixel ({}, {}) differs by {} (before {}, now {})",
        worst.1 % 4,
        pixel as u32 % w0,
        pixel as u32 / w0,
        worst.0,
        want[worst.1],
        got[worst.1]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn demo_matches_the_first_generation_renderer() {
    check_scene("demo");
}

#[test]
fn reference_matches_the_first_generation_renderer() {
    check_scene("reference");
}

#[test]
fn reference_many_matches_the_first_generation_renderer() {
    check_scene("reference_many");
}
