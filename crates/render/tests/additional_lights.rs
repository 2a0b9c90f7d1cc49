//! Additional lights on the GPU against URP's formulas: a plane lit by one point or spot light
//! (no main light, no ambient), read back as exact float (EXR path), every pixel compared with
//! URP's DistanceAttenuation x AngleAttenuation through the library's Blinn-Phong. Needs a GPU
//! adapter (lavapipe on CPU-only machines); fails without one.

mod common;

use common::{gpu, render, render_with, Frame};
use glam::Vec3;
use penumbra_render::DebugView;
use penumbra_scene::lights::light_attenuation_at;
use penumbra_scene::LightDesc;

const SIZE: u32 = 64;
const ALBEDO: f32 = 0.6;

/// An orthographic camera looking straight down at a grey `lit` plane (smoothness 0), with the
/// main light and ambient off, and `lights` as `[[lights]]` tables.
fn scene(lights: &str) -> String {
    format!(
        r#"
[camera]
projection = "orthographic"
size = 3.0
near = 0.1
far = 20.0
position = [0.0, 5.0, 0.0]
rotation = [-90.0, 0.0, 0.0]

[light]
intensity = 0.0
shadows = false

[ambient]
color = 0.0

[settings]
hdr = true

[materials.m]
shader = "lit"
properties = {{ _ColorTint = [{ALBEDO}, {ALBEDO}, {ALBEDO}, 1.0], _Smoothness = 0.0 }}

[[objects]]
name = "plane"
mesh = "plane"
scale = [20.0, 1.0, 20.0]
material = "m"
{lights}
"#
    )
}

/// What the library's fragment_blinn_phong gives for one additional light on the plane at `p`
/// (normal +Y, orthographic view direction +Y, specular 1, smoothness 0: exponent 2), red channel.
fn expected_red(light: &LightDesc, p: Vec3) -> (f32, f32) {
    let (attenuation, to_light) = light_attenuation_at(light, p);
    let normal = Vec3::Y;
    let view = Vec3::Y;
    let color = light.final_color().x * attenuation;
    let diffuse = color * normal.dot(to_light).clamp(0.0, 1.0) * ALBEDO;
    let half = (to_light + view).normalize();
    let specular = color * normal.dot(half).clamp(0.0, 1.0).powf(2.0);
    (diffuse + specular, attenuation)
}

/// Every pixel against the formula; returns (pixel attenuation, the pixel's world point) pairs.
fn compare(frame: &Frame, light: &LightDesc) -> Vec<(f32, Vec3, f32)> {
    let mut seen = Vec::new();
    let mut worst = 0.0f32;
    for y in 0..frame.height {
        for x in 0..frame.width {
            let p = frame
                .ground_point(x, y, 0.0)
                .expect("the plane fills the view");
            let (expected, attenuation) = expected_red(light, p);
            let got = frame.red(x, y);
            worst = worst.max((got - expected).abs());
            assert!(
                (got - expected).abs() < 1e-4,
                "pixel ({x}, {y}) at {p}: {got}, URP's formula gives {expected} (attenuation {attenuation})"
            );
            seen.push((attenuation, p, got));
        }
    }
    eprintln!("largest difference {worst:e}");
    seen
}

#[test]
fn a_point_light_attenuates_as_urp() {
    let ctx = gpu();
    let frame = render(
        &ctx,
        &scene(
            r#"
[[lights]]
type = "point"
name = "lamp"
position = [0.3, 1.0, -0.2]
color = [1.0, 0.8, 0.6]
intensity = 1.5
range = 2.5
"#,
        ),
        SIZE,
        SIZE,
    );
    let light = &frame.resources.prepared.lights[0].clone();
    assert!(frame
        .resources
        .pipeline_keywords()
        .contains("_CLUSTER_LIGHT_LOOP"));
    let seen = compare(&frame, light);
    // The pixel nearest below the light sits ~1 m from it: inverse square times the smooth
    // window, (1 - (1 / 6.25)²)² at exactly 1 m.
    let (_, nearest, got) = seen
        .iter()
        .min_by(|a, b| {
            let d = |p: Vec3| p.distance(light.position);
            d(a.1).total_cmp(&d(b.1))
        })
        .copied()
        .unwrap();
    let d2 = nearest.distance_squared(light.position);
    let window = (1.0 - (d2 / 6.25).powi(2)).powi(2);
    assert!(d2 < 1.01, "{d2}");
    let direct = 1.5 * window / d2;
    assert!(
        got > direct * ALBEDO * 0.99,
        "{got} vs diffuse alone {direct}"
    );
    // Beyond the range: nothing at all.
    let outside = seen
        .iter()
        .filter(|(_, p, _)| p.distance(light.position) > 2.5)
        .collect::<Vec<_>>();
    assert!(outside.len() > 100);
    assert!(outside.iter().all(|(_, _, got)| *got == 0.0));
}

#[test]
fn a_spot_light_attenuates_at_inner_between_and_outside_outer() {
    let ctx = gpu();
    let frame = render(
        &ctx,
        &scene(
            r#"
[[lights]]
type = "spot"
name = "torch"
position = [0.0, 1.5, 0.0]
direction = [0.0, -1.0, 0.0]
inner_angle = 40.0
outer_angle = 60.0
range = 6.0
intensity = 2.0
"#,
        ),
        SIZE,
        SIZE,
    );
    let light = frame.resources.prepared.lights[0].clone();
    let seen = compare(&frame, &light);
    // Classify pixels by their angle off the spot's axis.
    let angle = |p: Vec3| {
        let to_p = (p - light.position).normalize();
        to_p.angle_between(Vec3::NEG_Y).to_degrees()
    };
    let inside: Vec<_> = seen.iter().filter(|s| angle(s.1) < 19.5).collect();
    let between: Vec<_> = seen
        .iter()
        .filter(|s| (21.0..29.0).contains(&angle(s.1)))
        .collect();
    let outside: Vec<_> = seen.iter().filter(|s| angle(s.1) > 30.5).collect();
    assert!(inside.len() > 50 && between.len() > 50 && outside.len() > 50);
    // Inside the inner cone the angle term is 1: the distance term alone.
    for (attenuation, p, _) in &inside {
        let d2 = p.distance_squared(light.position);
        let window = (1.0 - (d2 / 36.0).powi(2)).powi(2);
        assert!((attenuation - window / d2).abs() < 1e-5);
    }
    // Between, strictly partial; outside the outer cone, black.
    for (attenuation, p, _) in &between {
        let d2 = p.distance_squared(light.position);
        let full = (1.0 - (d2 / 36.0).powi(2)).powi(2) / d2;
        assert!(*attenuation > 0.0 && *attenuation < full * 0.999);
    }
    assert!(outside.iter().all(|(_, _, got)| *got == 0.0));
}

#[test]
fn a_directional_additional_light_and_the_cluster_debug_view() {
    let ctx = gpu();
    let lights = r#"
[[lights]]
type = "directional"
direction = [0.0, -1.0, -1.0]
intensity = 0.5

[[lights]]
type = "point"
position = [1.0, 0.5, 1.0]
range = 1.0
"#;
    let frame = render(&ctx, &scene(lights), SIZE, SIZE);
    let directional = frame.resources.prepared.lights[0].clone();
    let point = frame.resources.prepared.lights[1].clone();
    // The sum of both lights, pixel by pixel.
    for y in (0..SIZE).step_by(3) {
        for x in (0..SIZE).step_by(3) {
            let p = frame.ground_point(x, y, 0.0).unwrap();
            let expected = expected_red(&directional, p).0 + expected_red(&point, p).0;
            let got = frame.red(x, y);
            assert!(
                (got - expected).abs() < 1e-4,
                "({x}, {y}): {got} vs {expected}"
            );
        }
    }
    // Every cluster lists the directional light; some the point light too.
    let counts: Vec<u32> = frame.resources.cluster_light_counts().collect();
    assert!(counts.iter().all(|&c| c >= 1));
    assert!(counts.contains(&2));

    let debug = render_with(&ctx, &scene(lights), SIZE, SIZE, DebugView::LightClusters);
    let pixel = |x: u32, y: u32| {
        let i = ((y * SIZE + x) * 4) as usize;
        Vec3::new(debug.rgba[i], debug.rgba[i + 1], debug.rgba[i + 2])
    };
    // light_cluster_debug_color: 1 light = mix(blue, green, 1/16), 2 = mix(blue, green, 1/8).
    let one = Vec3::new(0.0, 0.2, 1.0).lerp(Vec3::new(0.0, 1.0, 0.2), 1.0 / 16.0);
    let two = Vec3::new(0.0, 0.2, 1.0).lerp(Vec3::new(0.0, 1.0, 0.2), 1.0 / 8.0);
    let (mut ones, mut twos) = (0, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let c = pixel(x, y);
            let is_one = (c - one).abs().max_element() < 1e-5;
            let is_two = (c - two).abs().max_element() < 1e-5;
            assert!(is_one || is_two, "({x}, {y}): {c}");
            ones += is_one as u32;
            twos += is_two as u32;
            // A pixel within the point light's reach must be in a cluster that lists it.
            let p = debug.ground_point(x, y, 0.0).unwrap();
            if p.distance(point.position) < 1.0 {
                assert!(is_two, "({x}, {y}) at {p} is lit by the point light");
            }
        }
    }
    assert!(ones > 0 && twos > 0);
}
