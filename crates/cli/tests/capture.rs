//! Frame capture tests (`penumbra render --capture`): event order and keywords, shadow-map
//! images, stepping with --until, bad input, and the offline page in headless Chromium.
//! Rendering tests need a GPU adapter (lavapipe on CPU-only machines); the page test needs
//! Chromium (Debian package `chromium`, which scripts/test.sh installs). Both fail without them.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::*;

use serde_json::Value;

/// Captures `scene` (None: the demo) into `dir/capture` and returns events.json.
fn capture(dir: &Path, scene: Option<&Path>, extra: &[&str]) -> Value {
    let mut cmd = penumbra();
    cmd.arg("render");
    if let Some(scene) = scene {
        cmd.arg(scene);
    }
    let out = cmd
        .args(["--width", "320", "--height", "180", "--capture"])
        .arg(dir.join("capture"))
        .arg("--out")
        .arg(dir.join("frame.png"))
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "capture failed (GPU tests need an adapter: apt-get install mesa-vulkan-drivers):\n{}",
        text(&out)
    );
    assert!(text(&out).contains("captured"), "{}", text(&out));
    serde_json::from_str(&std::fs::read_to_string(dir.join("capture/events.json")).unwrap())
        .unwrap()
}

fn passes(events: &Value) -> &Vec<Value> {
    events["passes"].as_array().unwrap()
}

fn keywords(draw: &Value) -> Vec<&str> {
    draw["keywords"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect()
}

fn load_rgba(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn demo_capture_orders_shadow_passes_first_with_pipeline_keywords() {
    let dir = temp_dir("capture", "demo");
    let events = capture(&dir, None, &[]);
    let passes = passes(&events);
    // The main light's cascades (the shadowed spot's atlas tile is a caster pass of its own group).
    let shadow: Vec<&Value> = passes
        .iter()
        .filter(|p| p["light_mode"] == "ShadowCaster" && p["group"] != "additional light shadows")
        .collect();
    assert_eq!(shadow.len(), 4, "one shadow pass per cascade");
    let first_forward_draw = passes
        .iter()
        .flat_map(|p| p["draws"].as_array().unwrap())
        .filter(|d| d["light_mode"] == "ForwardLit")
        .map(|d| d["id"].as_u64().unwrap())
        .min()
        .expect("forward draws");
    let mut caster_draws = 0;
    for pass in &shadow {
        assert!(pass["id"].as_u64().unwrap() < first_forward_draw);
        for d in pass["draws"].as_array().unwrap() {
            assert_eq!(d["light_mode"], "ShadowCaster");
            assert_eq!(d["render_state"]["color_mask"], "0");
            assert!(d["id"].as_u64().unwrap() < first_forward_draw);
            caster_draws += 1;
        }
    }
    assert!(caster_draws > 4);
    let forward = passes
        .iter()
        .find(|p| p["light_mode"] == "ForwardLit")
        .unwrap();
    for d in forward["draws"].as_array().unwrap() {
        let k = keywords(d);
        assert!(
            k.contains(&"_MAIN_LIGHT_SHADOWS_CASCADE") && k.contains(&"_SHADOWS_SOFT"),
            "{}: {k:?}",
            d["object"]
        );
        assert!(
            d["shader"].is_string()
                && d["material"].is_string()
                && d["mesh"]["vertices"].as_u64().unwrap() > 0
        );
    }
    // Shadow-map layers with casters are not uniform.
    for pass in &shadow[1..] {
        let png = dir
            .join("capture")
            .join(pass["targets"][0]["images"]["png"].as_str().unwrap());
        let image = load_rgba(&png);
        let first = image.get_pixel(0, 0);
        assert!(
            image.pixels().any(|p| p != first),
            "{} is uniform",
            png.display()
        );
        assert!(dir
            .join("capture")
            .join(pass["targets"][0]["images"]["exr"].as_str().unwrap())
            .exists());
    }
    // The demo's inverted-hull outlines: a render feature after the opaque pass, drawing the
    // outline material's Outline pass over the objects of layer 1 (all but the ground).
    let outlines = passes
        .iter()
        .position(|p| p["name"] == "Outlines")
        .expect("the Outlines feature pass");
    assert_eq!(passes[outlines - 1]["name"], "forward opaque");
    let outlined: Vec<&str> = passes[outlines]["draws"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            assert_eq!(d["pass"], "Outline");
            d["object"].as_str().unwrap()
        })
        .collect();
    assert!(
        outlined.contains(&"sphere") && outlined.contains(&"cube") && !outlined.contains(&"ground"),
        "{outlined:?}"
    );
    let s = &events["summary"];
    // 4 cascades, the spot's atlas tile, forward opaque, Outlines, tonemap.
    assert_eq!(s["passes"], 8);
    assert!(s["draws"].as_u64().unwrap() > 8 && s["triangles"].as_u64().unwrap() > 1000);
    assert!(
        s["variants_used"].as_u64().unwrap() >= 2 && s["variants_declared"].as_u64().unwrap() >= 7
    );
}

/// The glass example: the transparent queue is its own pass after the opaque one, holding only
/// the transparent draws, farthest first, with their queue, blending and no depth write; the
/// glass casts no shadow, so no caster pass draws it.
#[test]
fn capture_shows_the_transparent_queue_after_the_opaques() {
    let dir = temp_dir("capture", "glass");
    let scene = repo().join("examples/scenes/glass.scene.toml");
    let events = capture(&dir, Some(&scene), &[]);
    let passes = passes(&events);
    let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let opaque = names.iter().position(|n| *n == "forward opaque").unwrap();
    assert_eq!(
        names.get(opaque + 1),
        Some(&"forward transparent"),
        "{names:?}"
    );
    let objects = |pass: &Value| -> Vec<String> {
        pass["draws"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["object"].as_str().unwrap().to_string())
            .collect()
    };
    // The pane's centre is farther from the camera than the sphere's.
    assert_eq!(objects(&passes[opaque + 1]), ["glass pane", "glass sphere"]);
    for d in passes[opaque + 1]["draws"].as_array().unwrap() {
        assert_eq!(d["queue"]["name"], "Transparent");
        assert_eq!(d["queue"]["value"], 3000);
        assert_eq!(
            d["render_state"]["blend"], "premultiplied",
            "preserved specular"
        );
        assert_eq!(d["render_state"]["depth_write"], false);
        let defines = d["defines"].as_array().unwrap();
        assert!(
            defines.contains(&Value::from("_ALPHAPREMULTIPLY_ON")),
            "{defines:?}"
        );
    }
    for pass in &passes[..=opaque] {
        assert!(
            objects(pass).iter().all(|o| !o.starts_with("glass")),
            "{}",
            pass["name"]
        );
    }
    assert!(objects(&passes[opaque]).contains(&"cel sphere".to_string()));
}

/// The SSAO example's capture: the DepthNormals prepass with every opaque object's draw and
/// its normals texture, then the three SSAO passes with their targets, all before the opaques;
/// the opaques' variants carry `_SCREEN_SPACE_OCCLUSION`.
#[test]
fn capture_shows_the_depth_normals_prepass_and_ssao_passes() {
    let dir = temp_dir("capture", "ssao");
    let scene = repo().join("examples/scenes/ssao.scene.toml");
    let events = capture(&dir, Some(&scene), &[]);
    let passes = passes(&events);
    let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let at = |name: &str| {
        names
            .iter()
            .position(|n| *n == name)
            .unwrap_or_else(|| panic!("no pass `{name}` in {names:?}"))
    };
    let prepass = at("depth normals prepass");
    let chain = [
        at("SSAO"),
        at("SSAO: blur horizontal"),
        at("SSAO: blur vertical"),
    ];
    let opaque = at("forward opaque");
    assert!(prepass < chain[0] && chain[0] < chain[1] && chain[1] < chain[2] && chain[2] < opaque);
    let prepass = &passes[prepass];
    assert_eq!(
        prepass["draws"].as_array().unwrap().len(),
        6,
        "every opaque object"
    );
    for d in prepass["draws"].as_array().unwrap() {
        assert_eq!(d["light_mode"], "DepthNormals");
    }
    assert_eq!(prepass["targets"][0]["name"], "camera normals texture");
    assert_eq!(prepass["targets"][0]["format"], "Rgba16Float");
    for (i, target) in [
        "ssao occlusion (raw)",
        "ssao occlusion (horizontal blur)",
        "screen space occlusion texture",
    ]
    .iter()
    .enumerate()
    {
        let pass = &passes[chain[i]];
        assert_eq!(pass["targets"][0]["name"], *target);
        let png = pass["targets"][0]["images"]["png"].as_str().unwrap();
        assert!(dir.join("capture").join(png).is_file(), "{png}");
    }
    for d in passes[opaque]["draws"].as_array().unwrap() {
        assert!(
            keywords(d).contains(&"_SCREEN_SPACE_OCCLUSION"),
            "{}",
            d["object"]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn write_scene(dir: &Path, shadows: bool, casters: bool) -> PathBuf {
    let path = dir.join("cubes.scene.toml");
    let mut text = format!(
        "[camera]\nprojection = \"orthographic\"\nsize = 2.0\nnear = 0.1\nfar = 40.0\nposition = [0.0, 10.0, 0.0]\nrotation = [-90.0, 0.0, 0.0]\n\
         [light]\ndirection = [-0.3, -1.0, -0.2]\nshadows = {shadows}\n[settings]\nclear_color = [0.0, 0.0, 0.0, 1.0]\nhdr = false\nmsaa = 1\n\
         [shadows]\ncascades = 2\nfilter = \"hard\"\nresolution = 512\n\
         [materials.red]\nproperties = {{ _ColorTint = [1.0, 0.0, 0.0, 1.0] }}\n"
    );
    // Three cubes at different heights, so front-to-back order is known: highest first.
    for (name, x, y, z) in [
        ("high", -1.0, 3.0, -1.0),
        ("middle", 1.0, 2.0, -1.0),
        ("low", 0.0, 1.0, 1.0),
    ] {
        text += &format!(
            "[[objects]]\nname = \"{name}\"\nmesh = \"cube\"\nposition = [{x}, {y}, {z}]\nscale = 0.8\nmaterial = \"red\"\ncast_shadows = {casters}\n"
        );
    }
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn shadows_off_draws_no_shadow_keywords_and_no_casters_give_uniform_maps() {
    let dir = temp_dir("capture", "no-shadows");
    let events = capture(&dir, Some(&write_scene(&dir, false, true)), &[]);
    assert!(passes(&events)
        .iter()
        .all(|p| p["light_mode"] != "ShadowCaster"));
    for pass in passes(&events) {
        for d in pass["draws"].as_array().unwrap() {
            assert!(keywords(d).is_empty(), "shadows off: {:?}", keywords(d));
        }
    }

    let dir = temp_dir("capture", "no-casters");
    let events = capture(&dir, Some(&write_scene(&dir, true, false)), &[]);
    let shadow: Vec<&Value> = passes(&events)
        .iter()
        .filter(|p| p["light_mode"] == "ShadowCaster")
        .collect();
    assert_eq!(shadow.len(), 2);
    for pass in shadow {
        assert!(pass["draws"].as_array().unwrap().is_empty());
        let image = load_rgba(
            &dir.join("capture")
                .join(pass["targets"][0]["images"]["png"].as_str().unwrap()),
        );
        let first = image.get_pixel(0, 0);
        assert!(
            image.pixels().all(|p| p == first),
            "a shadow map without casters is uniform"
        );
    }
}

#[test]
fn until_stops_after_a_draw() {
    let dir = temp_dir("capture", "until");
    let scene = write_scene(&dir, false, true);
    let full = capture(&dir, Some(&scene), &[]);
    let forward = passes(&full)
        .iter()
        .find(|p| p["light_mode"] == "ForwardLit")
        .unwrap()
        .clone();
    let draws = forward["draws"].as_array().unwrap();
    assert_eq!(
        draws
            .iter()
            .map(|d| d["object"].as_str().unwrap())
            .collect::<Vec<_>>(),
        ["high", "middle", "low"]
    );
    let first_draw = draws[0]["id"].as_u64().unwrap();

    let dir2 = temp_dir("capture", "until-step");
    let events = capture(&dir2, Some(&scene), &["--until", &first_draw.to_string()]);
    assert_eq!(events["until"], first_draw);
    let forward = passes(&events)
        .iter()
        .find(|p| p["light_mode"] == "ForwardLit")
        .unwrap();
    let colour = forward["targets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "scene colour")
        .unwrap();
    let image = load_rgba(
        &dir2
            .join("capture")
            .join(colour["images"]["png"].as_str().unwrap()),
    );
    // Pixel under each cube's centre (orthographic, 4 m across, screen up = -z).
    let pixel = |x: f32, z: f32| {
        let (w, h) = image.dimensions();
        let aspect = w as f32 / h as f32;
        let px = ((x / (2.0 * aspect) + 1.0) * 0.5 * w as f32) as u32;
        let py = ((z / 2.0 + 1.0) * 0.5 * h as f32) as u32;
        image.get_pixel(px, py).0
    };
    let clear = [0u8, 0, 0, 255];
    assert_ne!(pixel(-1.0, -1.0), clear, "the first draw is in the target");
    assert_eq!(pixel(1.0, -1.0), clear, "the second draw is not");
    assert_eq!(pixel(0.0, 1.0), clear, "the third draw is not");
    // Later passes did not run.
    assert!(passes(&events)
        .iter()
        .filter(|p| p["id"].as_u64().unwrap() > first_draw)
        .all(|p| p["executed"] == false));
}

#[test]
fn bad_capture_requests_are_refused() {
    let dir = temp_dir("capture", "bad");
    let scene = write_scene(&dir, false, true);
    std::fs::create_dir_all(dir.join("capture")).unwrap();
    std::fs::write(dir.join("capture/keep.txt"), "user data").unwrap();
    let out = penumbra()
        .arg("render")
        .arg(&scene)
        .arg("--capture")
        .arg(dir.join("capture"))
        .arg("--out")
        .arg(dir.join("f.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(text(&out).contains("--force"), "{}", text(&out));
    assert!(dir.join("capture/keep.txt").exists() && !dir.join("f.png").exists());

    let out = penumbra()
        .arg("render")
        .arg(&scene)
        .arg("--capture")
        .arg(dir.join("other"))
        .args(["--until", "999", "--out"])
        .arg(dir.join("f.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(text(&out).contains("has 4 events"), "{}", text(&out));
    assert!(!dir.join("other").exists() && !dir.join("f.png").exists());

    // --force replaces the folder.
    let out = penumbra()
        .arg("render")
        .arg(&scene)
        .arg("--capture")
        .arg(dir.join("capture"))
        .arg("--force")
        .arg("--out")
        .arg(dir.join("f.png"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(!dir.join("capture/keep.txt").exists() && dir.join("capture/events.json").exists());
}

#[test]
fn page_opens_in_headless_chromium_and_lists_every_event() {
    let dir = temp_dir("capture", "page");
    let events = capture(&dir, None, &[]);
    let page = dir.join("capture/index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the page must not reach the network"
    );
    let chromium = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()))
        .expect("this test needs Chromium: on Debian `apt-get install chromium` (scripts/test.sh installs it)");
    let profile = dir.join("chromium-profile");
    let out = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--allow-file-access-from-files",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let console: Vec<&str> = stderr.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    let dom = String::from_utf8_lossy(&out.stdout);
    let mut ids = Vec::new();
    for pass in passes(&events) {
        ids.push(pass["id"].as_u64().unwrap());
        ids.extend(
            pass["draws"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| d["id"].as_u64().unwrap()),
        );
    }
    assert_eq!(
        ids.len() as u64,
        events["summary"]["events"].as_u64().unwrap()
    );
    for id in ids {
        assert!(
            dom.contains(&format!("data-event-id=\"{id}\"")),
            "event {id} is not listed in the page"
        );
    }
}

#[test]
fn a_capture_lists_the_lights_and_their_cluster_counts() {
    let dir = temp_dir("capture", "lights");
    let scene = repo().join("examples/scenes/reference_lights.scene.toml");
    let events = capture(&dir, Some(&scene), &[]);
    let lights = events["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 256);
    assert_eq!(lights[0]["name"], "lamp_0");
    assert_eq!(lights[0]["type"], "point");
    assert_eq!(lights[0]["range"], 3.0);
    assert_eq!(lights[0]["position"].as_array().unwrap().len(), 3);
    let clusters = &events["light_clusters"];
    assert_eq!(clusters["grid"], serde_json::json!([16, 9, 24]));
    let counts = clusters["counts"].as_array().unwrap();
    assert_eq!(counts.len(), 16 * 9 * 24);
    let max = clusters["max_lights"].as_u64().unwrap();
    assert!(max > 0 && max <= 256, "{max}");
    assert!(clusters["clusters_with_lights"].as_u64().unwrap() > 10);
    assert!(events["keywords_from_pipeline"]
        .as_array()
        .unwrap()
        .iter()
        .any(|k| k == "_CLUSTER_LIGHT_LOOP"));
}

#[test]
fn a_capture_shows_the_shadow_atlas_and_each_lights_tiles() {
    // examples/scenes/light_shadows: a shadowed spot (one 1024 tile) and point light (six 512s).
    let dir = temp_dir("capture", "light-shadows");
    let scene = repo().join("examples/scenes/light_shadows.scene.toml");
    let events = capture(&dir, Some(&scene), &[]);
    let atlas = &events["shadow_atlas"];
    assert_eq!(atlas["size"], 2048);
    assert_eq!(atlas["scale_down"], 1);
    let tiles = atlas["tiles"].as_array().unwrap();
    assert_eq!(tiles.len(), 7);
    assert_eq!(tiles[0]["light"], "spot");
    assert_eq!(tiles[0]["tile"], serde_json::json!([0, 0, 1024]));
    let faces: Vec<&str> = tiles[1..]
        .iter()
        .map(|t| t["face"].as_str().unwrap())
        .collect();
    assert_eq!(faces, ["+X", "-X", "+Y", "-Y", "+Z", "-Z"]);
    assert!(tiles[1..]
        .iter()
        .all(|t| t["light"] == "lamp" && t["tile"][2] == 512));
    let slice_passes: Vec<&Value> = passes(&events)
        .iter()
        .filter(|p| p["group"] == "additional light shadows")
        .collect();
    assert_eq!(slice_passes.len(), 7);
    assert_eq!(slice_passes[0]["name"], "shadow: spot");
    assert_eq!(slice_passes[1]["name"], "shadow: lamp +X");
    assert_eq!(slice_passes[0]["light_mode"], "ShadowCaster");
    // The last slice's atlas image: the spot's tile holds casters (nearer than the cleared far
    // plane, depth 0 = black) and the lamp's upward face (+Y, at [1024, 512]) sees nothing.
    let last = slice_passes[6]["targets"][0]["images"]["png"]
        .as_str()
        .unwrap();
    let image = load_rgba(&dir.join("capture").join(last));
    assert_eq!(image.dimensions(), (2048, 2048));
    let spot_lit = (0..1024)
        .step_by(16)
        .flat_map(|y| (0..1024).step_by(16).map(move |x| (x, y)))
        .filter(|&(x, y)| image.get_pixel(x, y)[0] > 0)
        .count();
    assert!(spot_lit > 1000, "the spot's tile has depth ({spot_lit})");
    assert!(
        (1024..1536).all(|x| (512..1024).all(|y| image.get_pixel(x, y)[0] == 0)),
        "nothing is above the lamp"
    );
    assert!(events["keywords_from_pipeline"]
        .as_array()
        .unwrap()
        .iter()
        .any(|k| k == "_ADDITIONAL_LIGHT_SHADOWS"));
}
