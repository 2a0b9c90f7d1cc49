//! URP's PBR Lit on the GPU (the built-in `pbr` shader, penumbra::pbr::fragment_pbr) against an
//! independent CPU evaluation of URP's formulas (BRDF.hlsl, GlobalIllumination.hlsl,
//! Lighting.hlsl): a perspective camera over a plane, so every pixel has its own view and half
//! vectors, read back as exact float. Needs a GPU adapter (lavapipe on CPU-only machines).

mod common;

use common::{gpu, render};
use glam::Vec3;

const SIZE: u32 = 40;

const LIGHT_TRAVEL: Vec3 = Vec3::new(-0.3, -1.0, -0.2);
const LIGHT_COLOR: Vec3 = Vec3::new(1.0, 0.9, 0.8);
const SKY: Vec3 = Vec3::new(0.2, 0.3, 0.4);
const EQUATOR: Vec3 = Vec3::new(0.6, 0.1, 0.5);
const GROUND: Vec3 = Vec3::new(0.0, 0.5, 0.0);
const CAMERA: Vec3 = Vec3::new(0.0, 1.2, 0.0);
const ALBEDO: Vec3 = Vec3::new(0.7, 0.45, 0.2);

/// A point light (position, colour x intensity, range) beside the main light.
struct Point {
    position: Vec3,
    color: Vec3,
    range: f32,
}

fn scene_text(metallic: f32, smoothness: f32, point: Option<&Point>) -> String {
    let lights = point
        .map(|p| {
            format!(
                "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\ncolor = [{}, {}, {}]\nintensity = 1.0\nrange = {}\n",
                p.position.x, p.position.y, p.position.z, p.color.x, p.color.y, p.color.z, p.range
            )
        })
        .unwrap_or_default();
    format!(
        r#"
[camera]
projection = "perspective"
fov = 90.0
near = 0.05
far = 10.0
position = [{cx}, {cy}, {cz}]
rotation = [-90.0, 0.0, 0.0]

[light]
direction = [{lx}, {ly}, {lz}]
color = [{lr}, {lg}, {lb}]
intensity = 1.0
shadows = false

[ambient]
sky = [{sr}, {sg}, {sb}]
equator = [{er}, {eg}, {eb}]
ground = [{gr}, {gg}, {gb}]

[settings]
hdr = true
msaa = 1

{lights}
[materials.m]
shader = "pbr"
properties = {{ _BaseColor = [{ar}, {ag}, {ab}, 1.0], _Metallic = {metallic}, _Smoothness = {smoothness} }}

[[objects]]
name = "plane"
mesh = "plane"
scale = [20.0, 1.0, 20.0]
material = "m"
"#,
        cx = CAMERA.x,
        cy = CAMERA.y,
        cz = CAMERA.z,
        lx = LIGHT_TRAVEL.x,
        ly = LIGHT_TRAVEL.y,
        lz = LIGHT_TRAVEL.z,
        lr = LIGHT_COLOR.x,
        lg = LIGHT_COLOR.y,
        lb = LIGHT_COLOR.z,
        sr = SKY.x,
        sg = SKY.y,
        sb = SKY.z,
        er = EQUATOR.x,
        eg = EQUATOR.y,
        eb = EQUATOR.z,
        gr = GROUND.x,
        gg = GROUND.y,
        gb = GROUND.z,
        ar = ALBEDO.x,
        ag = ALBEDO.y,
        ab = ALBEDO.z,
    )
}

/// The gradient ambient in a direction (sky above, ground below, equator at the horizon).
fn gradient(direction: Vec3) -> Vec3 {
    let t = direction.y.clamp(-1.0, 1.0);
    if t >= 0.0 {
        EQUATOR.lerp(SKY, t)
    } else {
        EQUATOR.lerp(GROUND, -t)
    }
}

/// URP's BRDFData for the metallic workflow, written out from BRDF.hlsl.
struct Brdf {
    diffuse: Vec3,
    specular: Vec3,
    roughness2: f32,
    grazing: f32,
    normalization: f32,
}

fn brdf(metallic: f32, smoothness: f32) -> Brdf {
    let one_minus_reflectivity = 0.96 - metallic * 0.96;
    let reflectivity = 1.0 - one_minus_reflectivity;
    let perceptual_roughness = 1.0 - smoothness;
    let roughness = (perceptual_roughness * perceptual_roughness).max(0.0078125);
    Brdf {
        diffuse: ALBEDO * one_minus_reflectivity,
        specular: Vec3::splat(0.04).lerp(ALBEDO, metallic),
        roughness2: (roughness * roughness).max(6.103_515_6e-5),
        grazing: (smoothness + reflectivity).clamp(0.0, 1.0),
        normalization: roughness * 4.0 + 2.0,
    }
}

/// URP LightingPhysicallyBased for one light arriving from `l` with attenuated colour `color`.
fn direct(b: &Brdf, n: Vec3, l: Vec3, v: Vec3, color: Vec3) -> Vec3 {
    let h = (l + v).normalize();
    let n_dot_h = n.dot(h).clamp(0.0, 1.0);
    let l_dot_h = l.dot(h).clamp(0.0, 1.0);
    let d = n_dot_h * n_dot_h * (b.roughness2 - 1.0) + 1.00001;
    let specular_term = b.roughness2 / (d * d * (l_dot_h * l_dot_h).max(0.1) * b.normalization);
    (b.diffuse + b.specular * specular_term) * color * n.dot(l).clamp(0.0, 1.0)
}

/// URP's UniversalFragmentPBR at ground point p (normal +Y), without an environment image:
/// SampleSH is the gradient at the normal, the reflection URP's fallback
/// _GlossyEnvironmentColor, the gradient's mean over the sphere (sky + 2 equator + ground) / 4.
fn expected(metallic: f32, smoothness: f32, point: Option<&Point>, p: Vec3) -> Vec3 {
    let b = brdf(metallic, smoothness);
    let n = Vec3::Y;
    let v = (CAMERA - p).normalize();
    let fresnel = (1.0 - n.dot(v).clamp(0.0, 1.0)).powi(4);
    let surface_reduction = 1.0 / (b.roughness2 + 1.0);
    let environment_specular = surface_reduction * b.specular.lerp(Vec3::splat(b.grazing), fresnel);
    let glossy_environment_color = (SKY + 2.0 * EQUATOR + GROUND) * 0.25;
    let gi = gradient(n) * b.diffuse + glossy_environment_color * environment_specular;
    let mut color = gi + direct(&b, n, -LIGHT_TRAVEL.normalize(), v, LIGHT_COLOR);
    if let Some(point) = point {
        let to_light = point.position - p;
        let d2 = to_light.length_squared();
        let factor = d2 / (point.range * point.range);
        let smooth = (1.0 - factor * factor).clamp(0.0, 1.0);
        let attenuation = smooth * smooth / d2;
        color += direct(&b, n, to_light.normalize(), v, point.color * attenuation);
    }
    color
}

/// 2e-4 absolute below 0.2, 0.1% above: at the peak of a sharp lobe (smoothness 0.9 and 1 reach
/// 155) a rasterised position a few ulps from the CPU's ray hit moves the value by ~5e-4 of it.
fn close(got: f32, want: f32) -> bool {
    (got - want).abs() <= 1e-3 * want.abs().max(0.2)
}

fn check(metallic: f32, smoothness: f32, point: Option<&Point>) {
    let ctx = gpu();
    let frame = render(&ctx, &scene_text(metallic, smoothness, point), SIZE, SIZE);
    let mut specular_seen: f32 = 0.0;
    for i in 0..SIZE * SIZE {
        let p = frame
            .ground_point(i % SIZE, i / SIZE, 0.0)
            .expect("every pixel sees the plane");
        let want = expected(metallic, smoothness, point, p);
        // How much of the pixel is the direct specular lobe (the part a wrong formula changes most).
        let lobe = (want - expected(metallic, 0.0, point, p)).max_element();
        specular_seen = specular_seen.max(lobe);
        let at = i as usize * 4;
        let got = Vec3::from_slice(&frame.rgba[at..at + 3]);
        for c in 0..3 {
            assert!(
                close(got[c], want[c]),
                "metallic {metallic}, smoothness {smoothness}, pixel {i} at {p}: got {got}, want {want}"
            );
        }
    }
    if smoothness >= 0.5 {
        assert!(
            specular_seen > 0.05,
            "metallic {metallic}, smoothness {smoothness}: the highlight is not in view ({specular_seen})"
        );
    }
}

#[test]
fn dielectric_pbr_matches_urps_brdf() {
    for smoothness in [0.0, 0.5, 0.9] {
        check(0.0, smoothness, None);
    }
}

#[test]
fn metallic_pbr_matches_urps_brdf() {
    for (metallic, smoothness) in [(1.0, 0.7), (0.5, 0.3), (1.0, 1.0)] {
        check(metallic, smoothness, None);
    }
}

#[test]
fn additional_point_light_adds_its_pbr_term() {
    let point = Point {
        position: Vec3::new(0.3, 0.5, -0.2),
        color: Vec3::new(0.8, 1.2, 2.0),
        range: 1.5,
    };
    check(0.3, 0.6, Some(&point));
}
