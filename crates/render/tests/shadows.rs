//! Main-light shadow tests on the GPU, each against what geometry predicts: no acne on an
//! unoccluded plane, a box's footprint and contact, cascade continuity, penumbra widths,
//! pancaking of casters behind the near plane, keywords, and stability under camera motion.
//! Needs a GPU adapter (lavapipe on CPU-only machines); fails without one.

mod common;

use common::{gpu, render, render_with, shadow_amount, Frame};
use glam::Vec3;
use penumbra_render::{DebugView, GpuContext};

/// Light travel direction from elevation and azimuth in degrees.
fn light_from(elevation: f32, azimuth: f32) -> Vec3 {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    -Vec3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos())
}

struct ShadowScene {
    camera: String,
    light: Vec3,
    filter: &'static str,
    cascades: u32,
    resolution: u32,
    distance: f32,
    objects: String,
}

impl ShadowScene {
    fn text(&self, shadows: bool) -> String {
        format!(
            r#"
{camera}

[light]
direction = [{lx}, {ly}, {lz}]
color = [1.0, 1.0, 1.0]
intensity = 1.0
shadows = {shadows}

[ambient]
color = 0.0

[settings]
hdr = true
msaa = 1
clear_color = [0.0, 0.0, 0.0, 1.0]

[shadows]
resolution = {resolution}
cascades = {cascades}
distance = {distance}
filter = "{filter}"

[materials.ground]
shader = "lit"
properties = {{ _ColorTint = [0.8, 0.8, 0.8, 1.0], _Smoothness = 0.0 }}

[materials.caster]
shader = "lit"
properties = {{ _ColorTint = [0.5, 0.5, 0.5, 1.0], _Smoothness = 0.0 }}

[[objects]]
name = "ground"
mesh = "plane"
scale = [200.0, 1.0, 200.0]
material = "ground"
{objects}
"#,
            camera = self.camera,
            lx = self.light.x,
            ly = self.light.y,
            lz = self.light.z,
            resolution = self.resolution,
            cascades = self.cascades,
            distance = self.distance,
            filter = self.filter,
            objects = self.objects,
        )
    }

    /// Renders with shadows on and off; returns the "on" frame and the shadow amount per pixel.
    fn render(&self, ctx: &GpuContext, width: u32, height: u32) -> (Frame, Vec<f32>) {
        let on = render(ctx, &self.text(true), width, height);
        let off = render(ctx, &self.text(false), width, height);
        let amount = shadow_amount(&on, &off);
        (on, amount)
    }
}

fn top_down_camera(size: f32, center: Vec3) -> String {
    format!(
        "[camera]\nprojection = \"orthographic\"\nsize = {size}\nnear = 0.1\nfar = 40.0\nposition = [{}, 10.0, {}]\nrotation = [-90.0, 0.0, 0.0]\n",
        center.x, center.z
    )
}

fn cube(name: &str, center: Vec3, scale: Vec3) -> String {
    format!(
        "\n[[objects]]\nname = \"{name}\"\nmesh = \"cube\"\nposition = [{}, {}, {}]\nscale = [{}, {}, {}]\nmaterial = \"caster\"\n",
        center.x, center.y, center.z, scale.x, scale.y, scale.z
    )
}

/// Whether the ray from ground point `p` towards the light meets the box.
fn ray_hits_box(p: Vec3, light_travel: Vec3, min: Vec3, max: Vec3) -> bool {
    let d = -light_travel;
    let (mut t0, mut t1) = (1e-4f32, f32::INFINITY);
    for axis in 0..3 {
        if d[axis].abs() < 1e-9 {
            if p[axis] < min[axis] || p[axis] > max[axis] {
                return false;
            }
            continue;
        }
        let a = (min[axis] - p[axis]) / d[axis];
        let b = (max[axis] - p[axis]) / d[axis];
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    t0 <= t1
}

fn inside_xz(p: Vec3, min: Vec3, max: Vec3) -> bool {
    p.x >= min.x && p.x <= max.x && p.z >= min.z && p.z <= max.z
}

#[test]
fn no_acne_on_an_unoccluded_plane() {
    let ctx = gpu();
    for elevation in [10.0, 30.0, 60.0, 80.0] {
        for filter in ["hard", "low", "medium", "high"] {
            let scene = ShadowScene {
                camera: "[camera]\nfov = 50.0\nnear = 0.1\nfar = 100.0\nposition = [0.0, 4.0, 10.0]\ntarget = [0.0, 0.0, -4.0]\n".into(),
                light: light_from(elevation, 30.0),
                filter,
                cascades: 4,
                resolution: 2048,
                distance: 50.0,
                objects: String::new(),
            };
            let (frame, amount) = scene.render(&ctx, 192, 108);
            let shadowed = amount.iter().filter(|&&a| a > 0.02).count();
            let limit = (frame.width * frame.height) as usize / 1000;
            assert!(
                shadowed <= limit,
                "elevation {elevation}, filter {filter}: {shadowed} pixels receive shadow (limit {limit})"
            );
        }
    }
}

fn box_scene(
    filter: &'static str,
    resolution: u32,
    camera_center: Vec3,
) -> (ShadowScene, Vec3, Vec3) {
    let (min, max) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let scene = ShadowScene {
        camera: top_down_camera(2.0, camera_center),
        light: light_from(45.0, 30.0),
        filter,
        cascades: 1,
        resolution,
        distance: 20.0,
        objects: cube("box", (min + max) * 0.5, max - min),
    };
    (scene, min, max)
}

#[test]
fn box_shadow_matches_its_projected_footprint() {
    let ctx = gpu();
    let (scene, min, max) = box_scene("hard", 2048, Vec3::ZERO);
    let (frame, amount) = scene.render(&ctx, 256, 256);
    let (mut both, mut either) = (0, 0);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let p = frame.ground_point(x, y, 0.0).unwrap();
            if inside_xz(p, min, max) {
                continue; // the box's top face covers these pixels
            }
            let predicted = ray_hits_box(p, scene.light, min, max);
            let observed = amount[(y * frame.width + x) as usize] > 0.5;
            both += (predicted && observed) as u32;
            either += (predicted || observed) as u32;
        }
    }
    let iou = both as f32 / either as f32;
    assert!(
        either > 1000,
        "the shadow should cover many pixels ({either})"
    );
    assert!(iou >= 0.9, "intersection over union {iou}");
}

#[test]
fn box_shadow_touches_its_base() {
    let ctx = gpu();
    let (scene, min, max) = box_scene("hard", 2048, Vec3::ZERO);
    let (frame, amount) = scene.render(&ctx, 256, 256);
    let texel = frame.resources.cascades[0].texel_size;
    let pixel = 4.0 / 256.0;
    // March away from the box's base along the light's horizontal travel; the shadow must start
    // within 2 shadow texels (plus one pixel of image quantization).
    let away = Vec3::new(scene.light.x, 0.0, scene.light.z).normalize();
    let mut worst: f32 = 0.0;
    for i in 1..10 {
        let along = i as f32 / 10.0;
        // Points on the two box faces that face away from the light.
        for start in [
            Vec3::new(min.x + along * (max.x - min.x), 0.0, min.z),
            Vec3::new(min.x, 0.0, min.z + along * (max.z - min.z)),
        ] {
            let mut gap = f32::INFINITY;
            for step in 0..200 {
                let d = step as f32 * pixel * 0.25;
                let p = start + away * d;
                if inside_xz(p, min - Vec3::splat(1e-4), max + Vec3::splat(1e-4)) {
                    continue;
                }
                // Pixel under p (top-down orthographic camera: x right, -z up, 2 m half-size).
                let px = ((p.x + 2.0) / pixel).floor() as i64;
                let py = ((p.z + 2.0) / pixel).floor() as i64;
                if px < 0 || py < 0 || px >= 256 || py >= 256 {
                    break;
                }
                if amount[(py as u32 * frame.width + px as u32) as usize] > 0.5 {
                    let exit = (0..=400)
                        .map(|k| k as f32 * d / 400.0)
                        .find(|&e| !inside_xz(start + away * e, min, max))
                        .unwrap_or(0.0);
                    gap = d - exit;
                    break;
                }
            }
            worst = worst.max(gap);
        }
    }
    assert!(
        worst <= 2.0 * texel + pixel,
        "gap between base and shadow {worst} m; texel {texel} m, pixel {pixel} m"
    );
}

#[test]
fn soft_filters_widen_the_penumbra_in_order() {
    let ctx = gpu();
    let mut widths = Vec::new();
    for filter in ["hard", "low", "medium", "high"] {
        let (scene, _, _) = box_scene(filter, 512, Vec3::ZERO);
        let (_, amount) = scene.render(&ctx, 256, 256);
        widths.push(amount.iter().filter(|&&a| a > 0.05 && a < 0.95).count());
    }
    for pair in widths.windows(2) {
        assert!(
            pair[0] < pair[1],
            "penumbra pixel counts hard, low, medium, high: {widths:?}"
        );
    }
}

#[test]
fn long_shadow_stays_continuous_across_cascades() {
    let ctx = gpu();
    // A bar 40 m long at 1.5 m height, lit from the side: its shadow is a strip x in [-1.9, -1.1]
    // along the whole bar, crossing every cascade boundary.
    let light = Vec3::new(-1.0, -1.0, 0.0).normalize();
    let (min, max) = (Vec3::new(-0.2, 1.3, -45.0), Vec3::new(0.2, 1.7, 0.0));
    for cascades in 1..=4 {
        let scene = ShadowScene {
            camera: "[camera]\nfov = 50.0\nnear = 0.1\nfar = 100.0\nposition = [0.0, 3.0, 2.0]\ntarget = [-1.5, 0.0, -14.0]\n".into(),
            light,
            filter: "hard",
            cascades,
            resolution: 2048,
            distance: 50.0,
            objects: cube("bar", (min + max) * 0.5, max - min),
        };
        let (frame, amount) = scene.render(&ctx, 240, 200);
        let mut rows_checked = 0;
        for y in 0..frame.height {
            let Some(row_point) = frame.ground_point(frame.width / 2, y, 0.0) else {
                continue;
            };
            // Rows on the ground between 2 m and 40 m ahead (short of the fade), where a strip
            // of 0.8 m spans several pixels.
            if !(-40.0..=-2.0).contains(&row_point.z) {
                continue;
            }
            let mut runs = 0;
            let mut inside = false;
            let (mut predicted_px, mut agree) = (0, 0);
            for x in 0..frame.width {
                let p = frame.ground_point(x, y, 0.0).unwrap();
                let observed = amount[(y * frame.width + x) as usize] > 0.5;
                if observed && !inside {
                    runs += 1;
                }
                inside = observed;
                let predicted = ray_hits_box(p, light, min, max);
                predicted_px += predicted as u32;
                agree += (predicted && observed) as u32;
            }
            assert_eq!(
                runs, 1,
                "{cascades} cascades, row {y} (z = {:.1}): {runs} shadow segments",
                row_point.z
            );
            assert!(
                agree * 2 >= predicted_px,
                "{cascades} cascades, row {y}: shadow off its predicted place"
            );
            rows_checked += 1;
        }
        assert!(
            rows_checked > 50,
            "{cascades} cascades: only {rows_checked} rows checked"
        );
    }
}

#[test]
fn tall_caster_behind_the_near_plane_casts_its_whole_shadow() {
    let ctx = gpu();
    // A 30 m pole 6 m towards the light from the camera: the part of it that shadows the ground
    // in the first cascade is 9 to 14 m up the light ray, far beyond that cascade's near plane,
    // and must still cast (clamped onto the near plane).
    let light = light_from(50.0, -90.0);
    let (min, max) = (Vec3::new(-6.3, 0.0, -0.3), Vec3::new(-5.7, 30.0, 0.3));
    let scene = ShadowScene {
        camera: "[camera]\nfov = 60.0\nnear = 0.1\nfar = 100.0\nposition = [0.0, 1.5, 2.5]\ntarget = [2.0, 0.0, -0.5]\n".into(),
        light,
        filter: "hard",
        cascades: 4,
        resolution: 2048,
        distance: 50.0,
        objects: cube("pole", (min + max) * 0.5, max - min),
    };
    let (frame, amount) = scene.render(&ctx, 240, 160);
    let first = frame.resources.cascades[0];
    let (mut both, mut either) = (0, 0);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let Some(p) = frame.ground_point(x, y, 0.0) else {
                continue;
            };
            // Only ground the first cascade covers, away from the pole itself.
            if p.distance(first.center) > first.selection_radius * 0.9
                || p.z < -40.0
                || inside_xz(p, min, max)
            {
                continue;
            }
            let predicted = ray_hits_box(p, light, min, max);
            let observed = amount[(y * frame.width + x) as usize] > 0.5;
            both += (predicted && observed) as u32;
            either += (predicted || observed) as u32;
        }
    }
    assert!(
        either > 200,
        "the pole's shadow should cross the first cascade ({either} pixels)"
    );
    let iou = both as f32 / either as f32;
    assert!(
        iou >= 0.9,
        "intersection over union {iou} in the first cascade"
    );
}

#[test]
fn pipeline_sets_the_shadow_keywords() {
    let ctx = gpu();
    let keywords_of = |frame: &Frame| -> Vec<Vec<String>> {
        frame
            .resources
            .draws
            .iter()
            .filter_map(|d| d.forward)
            .map(|(_, p)| frame.renderer.pipelines.keys[p].variant.keywords().to_vec())
            .collect()
    };
    let base = |cascades: u32, filter: &'static str| ShadowScene {
        camera: top_down_camera(2.0, Vec3::ZERO),
        light: light_from(45.0, 30.0),
        filter,
        cascades,
        resolution: 512,
        distance: 20.0,
        objects: cube("box", Vec3::new(0.0, 0.5, 0.0), Vec3::ONE),
    };
    let four = render(&ctx, &base(4, "medium").text(true), 32, 32);
    for k in keywords_of(&four) {
        assert_eq!(
            k,
            vec![
                "_MAIN_LIGHT_SHADOWS_CASCADE".to_string(),
                "_SHADOWS_SOFT".to_string()
            ]
        );
    }
    let one = render(&ctx, &base(1, "hard").text(true), 32, 32);
    for k in keywords_of(&one) {
        assert_eq!(k, vec!["_MAIN_LIGHT_SHADOWS".to_string()]);
    }
    let off = render(&ctx, &base(4, "medium").text(false), 32, 32);
    for k in keywords_of(&off) {
        assert!(
            k.is_empty(),
            "shadows off draws the no-shadow variant, got {k:?}"
        );
    }
    assert_eq!(keywords_of(&four).len(), 2);
}

/// World x, to a fraction of a pixel, where the shadow ends along row `y`: the last place the
/// shadow amount falls through 0.5, interpolated linearly between the two pixels around it.
fn shadow_end_x(frame: &Frame, amount: &[f32], y: u32) -> Option<f32> {
    let row = |x: u32| amount[(y * frame.width + x) as usize];
    (0..frame.width - 1)
        .rev()
        .find(|&x| row(x) >= 0.5 && row(x + 1) < 0.5)
        .map(|x| {
            let (a, b) = (row(x), row(x + 1));
            let t = (a - 0.5) / (a - b);
            let p0 = frame.ground_point(x, y, 0.0).unwrap();
            let p1 = frame.ground_point(x + 1, y, 0.0).unwrap();
            p0.x + (p1.x - p0.x) * t
        })
}

#[test]
fn shadow_edge_holds_still_while_the_camera_moves() {
    let ctx = gpu();
    let mut reference: Option<(Vec<f32>, f32)> = None;
    for step in 0..6 {
        // Sub-texel camera steps: a shadow texel is about 2 cm here, a pixel 0.8 cm.
        let offset = Vec3::new(step as f32 * 0.0031, 0.0, step as f32 * 0.0017);
        let (mut scene, _, _) = box_scene("hard", 1024, offset);
        scene.light = light_from(40.0, -90.0); // the shadow falls towards +x
        scene.camera = top_down_camera(1.0, Vec3::new(1.2, 0.0, 0.0) + offset);
        let (frame, amount) = scene.render(&ctx, 256, 256);
        let texel = frame.resources.cascades[0].texel_size;
        // The shadow's far edge on rows across the middle of the box (|z| < 0.3).
        let edges: Vec<f32> = (96..160)
            .step_by(8)
            .map(|y| {
                shadow_end_x(&frame, &amount, y)
                    .unwrap_or_else(|| panic!("no shadow edge on row {y} at step {step}"))
            })
            .collect();
        match &reference {
            None => reference = Some((edges, texel)),
            Some((edges0, texel0)) => {
                assert_eq!(
                    texel, *texel0,
                    "the cascade's texel size must not change as the camera moves"
                );
                for (x, x0) in edges.iter().zip(edges0) {
                    assert!(
                        (x - x0).abs() <= 0.5 * texel,
                        "step {step}: the edge moved {} m (half a texel is {} m)",
                        x - x0,
                        0.5 * texel
                    );
                }
            }
        }
    }
}

#[test]
fn cascade_debug_view_tints_each_cascade() {
    let ctx = gpu();
    let scene = ShadowScene {
        camera: "[camera]\nfov = 50.0\nnear = 0.1\nfar = 100.0\nposition = [0.0, 2.0, 0.0]\ntarget = [0.0, 0.0, -12.0]\n".into(),
        light: Vec3::new(0.0, -1.0, 0.0),
        filter: "hard",
        cascades: 4,
        resolution: 1024,
        distance: 50.0,
        objects: String::new(),
    };
    let frame = render_with(&ctx, &scene.text(true), 96, 160, DebugView::Cascades);
    let cascades = frame.resources.cascades.clone();
    assert_eq!(cascades.len(), 4);
    // Walk up the centre column (near to far): the tint must follow cascades 0, 1, 2, 3 as
    // red, green, blue, yellow, each where the cascade spheres say.
    let mut seen = Vec::new();
    for y in (0..frame.height).rev() {
        let Some(p) = frame.ground_point(frame.width / 2, y, 0.0) else {
            continue;
        };
        let i = ((y * frame.width + frame.width / 2) * 4) as usize;
        let (r, g, b) = (frame.rgba[i], frame.rgba[i + 1], frame.rgba[i + 2]);
        let tint = if r > 2.0 * b && g > 2.0 * b {
            3
        } else if r > 2.0 * g && r > 2.0 * b {
            0
        } else if g > 2.0 * r && g > 2.0 * b {
            1
        } else if b > 2.0 * r && b > 2.0 * g {
            2
        } else {
            continue;
        };
        let expected = cascades
            .iter()
            .position(|c| p.distance_squared(c.center) <= c.selection_radius * c.selection_radius);
        if let Some(expected) = expected {
            // Away from the boundaries, where rounding of the pixel's ground point could go either way.
            let c = &cascades[expected];
            if (p.distance(c.center) - c.selection_radius).abs() > 0.05 * c.selection_radius {
                assert_eq!(tint, expected, "pixel row {y} at {p}");
            }
        }
        if seen.last() != Some(&tint) {
            seen.push(tint);
        }
    }
    assert_eq!(seen, vec![0, 1, 2, 3], "tints from near to far");
}
