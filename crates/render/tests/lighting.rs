//! Analytic lighting checks on the GPU: a camera over a plane whose normal and light are known,
//! read back as exact float (EXR path), against the shader library's documented formulas.
//! Needs a GPU adapter (lavapipe on CPU-only machines); fails without one.

mod common;

use common::{gpu, render as render_text};
use glam::Vec3;
use penumbra_render::GpuContext;

const SIZE: u32 = 48;

struct Setup {
    light_travel: Vec3,
    light_color: Vec3,
    albedo: Vec3,
    sky: Vec3,
    smoothness: f32,
    camera: Vec3,
    /// Orthographic (view direction = the camera's backward axis everywhere, as URP) or
    /// perspective with a 90 degree field of view (view direction towards the camera position).
    orthographic: bool,
}

fn scene_text(s: &Setup) -> String {
    format!(
        r#"
[camera]
projection = "{projection}"
size = 1.0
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
equator = [0.9, 0.0, 0.9]
ground = [0.0, 0.9, 0.0]

[settings]
hdr = true
msaa = 1

[materials.m]
shader = "lit"
properties = {{ _ColorTint = [{ar}, {ag}, {ab}, 1.0], _Smoothness = {smooth} }}

[[objects]]
name = "plane"
mesh = "plane"
scale = [20.0, 1.0, 20.0]
material = "m"
"#,
        projection = if s.orthographic {
            "orthographic"
        } else {
            "perspective"
        },
        cx = s.camera.x,
        cy = s.camera.y,
        cz = s.camera.z,
        lx = s.light_travel.x,
        ly = s.light_travel.y,
        lz = s.light_travel.z,
        lr = s.light_color.x,
        lg = s.light_color.y,
        lb = s.light_color.z,
        sr = s.sky.x,
        sg = s.sky.y,
        sb = s.sky.z,
        ar = s.albedo.x,
        ag = s.albedo.y,
        ab = s.albedo.z,
        smooth = s.smoothness,
    )
}

/// Renders the setup to float RGBA and returns (image, world position of each pixel centre).
fn render(ctx: &GpuContext, s: &Setup) -> (Vec<f32>, Vec<Vec3>) {
    let frame = render_text(ctx, &scene_text(s), SIZE, SIZE);
    let positions = (0..SIZE * SIZE)
        .map(|i| {
            frame
                .ground_point(i % SIZE, i / SIZE, 0.0)
                .expect("every pixel sees the plane")
        })
        .collect();
    (frame.rgba, positions)
}

/// The documented Blinn-Phong result for a +Y normal: ambient gradient (sky at N.y = 1) x albedo
/// + albedo x light x N.L + light x specular(1) x N.H^exp2(10 s + 1).
fn expected(s: &Setup, p: Vec3) -> (Vec3, Vec3) {
    let n = Vec3::Y;
    let l = -s.light_travel.normalize();
    let v = if s.orthographic {
        Vec3::Y
    } else {
        (s.camera - p).normalize()
    };
    let h = (l + v).normalize();
    let diffuse = s.albedo * s.light_color * n.dot(l).clamp(0.0, 1.0);
    let specular = s.light_color
        * n.dot(h)
            .clamp(0.0, 1.0)
            .powf((10.0 * s.smoothness + 1.0).exp2());
    (s.sky * s.albedo + diffuse, specular)
}

fn setup(smoothness: f32, orthographic: bool) -> Setup {
    Setup {
        light_travel: Vec3::new(-0.3, -1.0, -0.2),
        light_color: Vec3::new(1.0, 0.9, 0.8),
        albedo: Vec3::new(0.6, 0.4, 0.2),
        sky: Vec3::new(0.2, 0.3, 0.4),
        smoothness,
        camera: Vec3::new(0.0, 1.2, 0.0),
        orthographic,
    }
}

fn close(got: f32, want: f32) -> bool {
    (got - want).abs() <= 1e-4 * want.abs().max(1.0)
}

#[test]
fn lambert_ambient_and_specular_match_the_formula() {
    let ctx = gpu();
    for orthographic in [true, false] {
        let s = setup(0.5, orthographic);
        let (rgba, positions) = render(&ctx, &s);
        let mut max_specular: f32 = 0.0;
        for (i, p) in positions.iter().enumerate() {
            let (base, specular) = expected(&s, *p);
            let want = base + specular;
            max_specular = max_specular.max(specular.x);
            let got = Vec3::from_slice(&rgba[i * 4..i * 4 + 3]);
            for c in 0..3 {
                assert!(
                    close(got[c], want[c]),
                    "pixel {i} at {p}: got {got}, want {want} (specular {specular})"
                );
            }
            assert!(close(rgba[i * 4 + 3], 1.0), "alpha {}", rgba[i * 4 + 3]);
        }
        // The view must actually cover the highlight, or the check above proves little.
        assert!(max_specular > 0.3, "highlight not in view: {max_specular}");
    }
}

#[test]
fn smoothness_maps_to_exponent_exp2_10s_plus_1() {
    let ctx = gpu();
    for smoothness in [0.2f32, 0.7] {
        let s = setup(smoothness, false);
        let (rgba, positions) = render(&ctx, &s);
        let mut checked = 0;
        for (i, p) in positions.iter().enumerate() {
            let (base, specular) = expected(&s, *p);
            let got_specular = rgba[i * 4] - base.x;
            assert!(
                close(got_specular, specular.x),
                "s = {smoothness}, pixel {i}: specular {got_specular}, want {}",
                specular.x
            );
            if specular.x > 0.05 && specular.x < 0.95 {
                checked += 1;
            }
        }
        assert!(
            checked > 20,
            "s = {smoothness}: too few pixels on the falloff ({checked})"
        );
    }
}
