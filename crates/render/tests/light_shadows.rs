//! Additional-light (spot and point) shadows on the GPU, each against what geometry predicts: a
//! box's shadow on a plane matches the box projected from the light's position (IoU), an
//! unoccluded plane is exactly as lit as without shadows (no acne), a caster beyond the light's
//! range is culled and casts nothing, and more shadowed lights than the atlas holds are scaled
//! down and then dropped with warnings. The main light and ambient are off, so every pixel's
//! light is the additional light's. Needs a GPU adapter (lavapipe on CPU-only machines).

mod common;

use common::{gpu, render, shadow_amount, Frame};
use glam::Vec3;
use penumbra_render::{FramePass, GpuContext};

/// A top-down orthographic view of a grey plane, lit by `lights` only; `objects` added.
fn scene(lights: &str, objects: &str, filter: &str, size: f32) -> String {
    format!(
        r#"
[camera]
projection = "orthographic"
size = {size}
near = 0.1
far = 40.0
position = [0.0, 10.0, 0.0]
rotation = [-90.0, 0.0, 0.0]

[light]
intensity = 0.0
shadows = false

[ambient]
color = 0.0

[settings]
hdr = true
clear_color = [0.0, 0.0, 0.0, 1.0]

[shadows]
filter = "{filter}"
additional_light_atlas = 4096

[materials.m]
shader = "lit"
properties = {{ _ColorTint = [0.8, 0.8, 0.8, 1.0], _Smoothness = 0.0 }}

[[objects]]
name = "ground"
mesh = "plane"
scale = [40.0, 1.0, 40.0]
material = "m"
{objects}
{lights}
"#
    )
}

fn cube(name: &str, min: Vec3, max: Vec3) -> String {
    let c = (min + max) * 0.5;
    let s = max - min;
    format!(
        "\n[[objects]]\nname = \"{name}\"\nmesh = \"cube\"\nposition = [{}, {}, {}]\nscale = [{}, {}, {}]\nmaterial = \"m\"\n",
        c.x, c.y, c.z, s.x, s.y, s.z
    )
}

fn spot_light(position: Vec3, direction: Vec3, outer: f32, shadows: bool) -> String {
    format!(
        "\n[[lights]]\ntype = \"spot\"\nname = \"spot\"\nposition = [{}, {}, {}]\ndirection = [{}, {}, {}]\nouter_angle = {outer}\ninner_angle = {}\nintensity = 20\nrange = 15\nshadows = {shadows}\nshadow_resolution = 1024\n",
        position.x, position.y, position.z, direction.x, direction.y, direction.z, outer * 0.8
    )
}

fn point_light(position: Vec3, range: f32, shadows: bool) -> String {
    format!(
        "\n[[lights]]\ntype = \"point\"\nname = \"lamp\"\nposition = [{}, {}, {}]\nintensity = 20\nrange = {range}\nshadows = {shadows}\nshadow_resolution = 1024\n",
        position.x, position.y, position.z
    )
}

/// Whether the segment from ground point `p` to the light at `light` meets the box.
fn segment_hits_box(p: Vec3, light: Vec3, min: Vec3, max: Vec3) -> bool {
    let d = light - p;
    let (mut t0, mut t1) = (1e-4f32, 1.0f32);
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

/// Intersection over union of the observed shadow (amount > 0.5) and the box projected from
/// `light`, over the lit pixels of the ground around the box; and the pixels counted.
fn footprint_iou(
    frame: &Frame,
    off: &Frame,
    amount: &[f32],
    light: Vec3,
    min: Vec3,
    max: Vec3,
) -> (f32, u32) {
    let (mut both, mut either) = (0u32, 0u32);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let p = frame
                .ground_point(x, y, 0.0)
                .expect("the plane fills the view");
            if p.x >= min.x && p.x <= max.x && p.z >= min.z && p.z <= max.z {
                continue; // the box's top covers these pixels
            }
            // Only where the light reaches the ground (inside the cone and range).
            if off.red(x, y) < 1e-3 {
                continue;
            }
            let predicted = segment_hits_box(p, light, min, max);
            let observed = amount[(y * frame.width + x) as usize] > 0.5;
            both += (predicted && observed) as u32;
            either += (predicted || observed) as u32;
        }
    }
    (both as f32 / either.max(1) as f32, either)
}

// The threshold: at 256 x 256 pixels over 6 m a pixel is 2.3 cm; a shadow edge's pixels can
// disagree by one pixel (pixel centres against the rasterised tile) and the biases move the
// edge by about a shadow texel (under 1 cm here), so with shadows of 1.5 m or more across the
// boundary pixels are well under a tenth of the union: 0.9 leaves room for both while a shadow
// from the wrong face, a flipped tile or a shifted matrix (tens of centimetres) fails it.
const MIN_IOU: f32 = 0.9;

fn check_footprint(ctx: &GpuContext, lights_on: &str, lights_off: &str, light: Vec3, filter: &str) {
    let (min, max) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let objects = cube("box", min, max);
    let on = render(ctx, &scene(lights_on, &objects, filter, 3.0), 256, 256);
    let off = render(ctx, &scene(lights_off, &objects, filter, 3.0), 256, 256);
    let amount = shadow_amount(&on, &off);
    let (iou, pixels) = footprint_iou(&on, &off, &amount, light, min, max);
    assert!(
        pixels > 2000,
        "the shadow should cover many pixels ({pixels})"
    );
    assert!(
        iou >= MIN_IOU,
        "filter {filter}: intersection over union {iou} over {pixels} pixels"
    );
}

#[test]
fn a_spot_lights_box_shadow_matches_the_box_projected_from_the_light() {
    let ctx = gpu();
    let position = Vec3::new(0.8, 3.0, 0.5);
    let direction = Vec3::new(-0.4, -1.0, -0.3);
    for filter in ["hard", "medium"] {
        check_footprint(
            &ctx,
            &spot_light(position, direction, 120.0, true),
            &spot_light(position, direction, 120.0, false),
            position,
            filter,
        );
    }
}

#[test]
fn a_point_lights_box_shadow_matches_the_box_projected_from_the_light() {
    // Low over one corner of the box, so the shadow crosses the -Y face and the side faces.
    let ctx = gpu();
    let position = Vec3::new(0.9, 1.8, 0.7);
    for filter in ["hard", "high"] {
        check_footprint(
            &ctx,
            &point_light(position, 8.0, true),
            &point_light(position, 8.0, false),
            position,
            filter,
        );
    }
}

#[test]
fn no_acne_on_an_unoccluded_plane() {
    // Grazing and steep incidence: a spot 1.2 m above the plane lights it down to 10° of
    // elevation at the farthest pixel (the main light's acne test goes down to 10° too; lower
    // than that a wide spot needs more depth_bias, as in URP), a point light 0.5 m above it,
    // and one straight above. Every lit pixel as bright as without shadows.
    let ctx = gpu();
    let lights = [
        (
            spot_light(
                Vec3::new(-3.0, 1.2, 0.0),
                Vec3::new(1.0, -0.3, 0.0),
                100.0,
                true,
            ),
            spot_light(
                Vec3::new(-3.0, 1.2, 0.0),
                Vec3::new(1.0, -0.3, 0.0),
                100.0,
                false,
            ),
        ),
        (
            point_light(Vec3::new(0.3, 0.5, -0.2), 15.0, true),
            point_light(Vec3::new(0.3, 0.5, -0.2), 15.0, false),
        ),
        (
            point_light(Vec3::new(0.0, 3.0, 0.0), 15.0, true),
            point_light(Vec3::new(0.0, 3.0, 0.0), 15.0, false),
        ),
    ];
    for filter in ["hard", "low", "medium", "high"] {
        for (on_light, off_light) in &lights {
            let on = render(&ctx, &scene(on_light, "", filter, 6.0), 128, 128);
            let off = render(&ctx, &scene(off_light, "", filter, 6.0), 128, 128);
            let mut lit = 0;
            for i in 0..(on.width * on.height) as usize {
                let (a, b) = (on.rgba[i * 4], off.rgba[i * 4]);
                if b > 1e-4 {
                    lit += 1;
                    // Acne darkens by tens of percent; a lit pixel may lose at most 0.1 %, below
                    // one 8-bit step (the high tent's weights, Core RP's rounded constants, sum
                    // to 0.99998).
                    assert!(
                        a >= b * 0.999 && a <= b * (1.0 + 1e-6),
                        "filter {filter}, {on_light}: pixel {i} is {a} with shadows, {b} without"
                    );
                }
            }
            assert!(lit > 1000, "the light should reach many pixels ({lit})");
        }
    }
}

#[test]
fn a_caster_beyond_the_lights_range_is_culled_and_casts_nothing() {
    let ctx = gpu();
    // A point light of range 3 at 1.5 m: a box 4 m away is beyond its reach, one at 1 m inside.
    let light = Vec3::new(0.0, 1.5, 0.0);
    let far_box = cube("far", Vec3::new(4.0, 0.0, -0.5), Vec3::new(5.0, 1.0, 0.5));
    let near_box = cube(
        "near",
        Vec3::new(-1.5, 0.0, -0.5),
        Vec3::new(-1.0, 1.0, 0.5),
    );
    let objects = format!("{far_box}{near_box}");
    let on = render(
        &ctx,
        &scene(&point_light(light, 3.0, true), &objects, "hard", 6.0),
        128,
        128,
    );
    let res = &on.resources;
    let names = |d: &u32| res.draws[*d as usize].name.clone();
    let mut far_listed = false;
    let mut near_listed = false;
    for (i, pass) in res.frame_passes().iter().enumerate() {
        if let FramePass::AdditionalShadow(_) = pass {
            let listed: Vec<String> = res.pass_list(*pass).iter().map(names).collect();
            far_listed |= listed.iter().any(|n| n == "far");
            near_listed |= listed.iter().any(|n| n == "near");
            assert!(
                !listed.iter().any(|n| n == "far"),
                "pass {i} draws the far box: {listed:?}"
            );
        }
    }
    assert!(
        !far_listed && near_listed,
        "the near box casts, the far one does not"
    );
    assert_eq!(
        res.frame_passes()
            .iter()
            .filter(|p| matches!(p, FramePass::AdditionalShadow(_)))
            .count(),
        6,
        "a point light has six slices"
    );
    // The image equals one without the far box's shadow: the far box removed changes nothing
    // outside the box itself.
    let without = render(
        &ctx,
        &scene(&point_light(light, 3.0, true), &near_box, "hard", 6.0),
        128,
        128,
    );
    for y in 0..on.height {
        for x in 0..on.width {
            let p = on.ground_point(x, y, 0.0).expect("plane");
            if p.x >= 3.9 {
                continue; // where the far box itself is drawn
            }
            assert_eq!(on.red(x, y), without.red(x, y), "pixel ({x}, {y}) at {p}");
        }
    }
}

#[test]
fn more_shadowed_lights_than_the_atlas_holds_scale_down_then_drop_with_warnings() {
    let ctx = gpu();
    // A 256 x 256 atlas: eleven point lights of 64 texels need 66 tiles of 64 (270 336
    // texels², over 65 536): tiles are halved twice to 32 texels, 64 of which fit, so ten
    // lights (60 tiles) are shadowed and the eleventh is not.
    let mut lights = String::new();
    for i in 0..11 {
        lights.push_str(&format!(
            "\n[[lights]]\ntype = \"point\"\nname = \"p{i}\"\nposition = [{}, 1.0, 0.0]\nintensity = 1\nrange = 2\nshadows = true\nshadow_resolution = 64\n",
            i as f32 - 5.0
        ));
    }
    let text = scene(&lights, "", "hard", 6.0).replace(
        "additional_light_atlas = 4096",
        "additional_light_atlas = 256",
    );
    let frame = render(&ctx, &text, 64, 64);
    let res = &frame.resources;
    let layout = res.shadow_atlas_layout();
    assert_eq!(layout.size, 256);
    assert_eq!(layout.scale_down, 2);
    assert_eq!(layout.slices.len(), 60);
    assert!(layout.slices.iter().all(|s| s.rect[2] == 32));
    assert_eq!(layout.first_slice[10], None);
    assert!(layout.first_slice[..10].iter().all(Option::is_some));
    let warnings = res.warnings().join("\n");
    assert!(warnings.contains("scaled down to 1/2"), "{warnings}");
    assert!(warnings.contains("(p10)"), "{warnings}");
    assert_eq!(
        res.frame_passes()
            .iter()
            .filter(|p| matches!(p, FramePass::AdditionalShadow(_)))
            .count(),
        60
    );
}

#[test]
fn a_light_out_of_view_draws_no_casters() {
    // The view spans x and z in [-3, 3]; a point light of range 2 at x = 10 with a box beside
    // it lights nothing visible, so its six slices draw nothing; one in view draws its box.
    let ctx = gpu();
    let objects = format!(
        "{}{}",
        cube("far", Vec3::new(9.5, 0.0, -0.5), Vec3::new(10.5, 1.0, 0.5)),
        cube("near", Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5)),
    );
    let lights = format!(
        "{}\n[[lights]]\ntype = \"point\"\nname = \"away\"\nposition = [10.0, 2.0, 0.0]\nintensity = 20\nrange = 2\nshadows = true\nshadow_resolution = 256\n",
        point_light(Vec3::new(0.0, 2.0, 0.0), 3.0, true)
    );
    let frame = render(&ctx, &scene(&lights, &objects, "hard", 3.0), 64, 64);
    let res = &frame.resources;
    let layout = res.shadow_atlas_layout();
    assert_eq!(layout.slices.len(), 12);
    for (i, pass) in res.frame_passes().iter().enumerate() {
        if let FramePass::AdditionalShadow(s) = pass {
            let slice = &layout.slices[*s as usize];
            let light = &res.scene().lights[slice.light];
            let drawn = res.pass_list(*pass).len();
            if light.name == "away" {
                assert_eq!(drawn, 0, "pass {i}: the light out of view draws nothing");
            }
        }
    }
    let lamp_draws: usize = res
        .frame_passes()
        .iter()
        .filter(|p| matches!(p, FramePass::AdditionalShadow(s) if layout.slices[*s as usize].light == 0))
        .map(|p| res.pass_list(*p).len())
        .sum();
    assert!(lamp_draws > 0, "the lamp in view draws its casters");
}
