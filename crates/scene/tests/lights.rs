//! `[[lights]]` in scene files: values, defaults and the errors bad lights get.

use std::path::Path;

use glam::Vec3;
use penumbra_scene::{default_inner_angle, LightKind, Scene, SceneError, MAX_ADDITIONAL_LIGHTS};

const FILE: &str = "scenes/lights.scene.toml";

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::parse(text, Some(Path::new(FILE)))
}

/// The error's message, checked to start with the file and the given line.
fn error_at(text: &str, line: usize) -> String {
    let message = parse(text).expect_err("should fail").to_string();
    assert!(
        message.starts_with(&format!("{FILE}:{line}:")),
        "expected an error on line {line}: {message}"
    );
    message
}

#[test]
fn every_light_type_with_every_field() {
    let scene = parse(
        r#"
[[lights]]
type = "point"
name = "lamp"
position = [1, 2, 3]
color = { srgb = [1.0, 0.5, 0.0] }
intensity = 2.5
range = 4

[[lights]]
type = "spot"
name = "torch"
position = [0, 3, 0]
direction = [0, -2, 0]
inner_angle = 20
outer_angle = 45.5
shadows = true
shadow_strength = 0.5
shadow_resolution = 1024
depth_bias = 0.5
normal_bias = 2

[[lights]]
type = "directional"
direction = [1, -1, 0]
color = 0.5
"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.lights.len(), 3);
    let lamp = &scene.lights[0];
    assert_eq!((lamp.name.as_str(), lamp.kind), ("lamp", LightKind::Point));
    assert_eq!(lamp.position, Vec3::new(1.0, 2.0, 3.0));
    assert!((lamp.color - Vec3::new(1.0, 0.21404114, 0.0)).length() < 1e-6);
    assert_eq!((lamp.intensity, lamp.range, lamp.line), (2.5, 4.0, 2));
    assert!(!lamp.shadows.enabled);
    let torch = &scene.lights[1];
    assert_eq!(
        torch.kind,
        LightKind::Spot {
            inner_angle: 20.0,
            outer_angle: 45.5
        }
    );
    assert_eq!(torch.direction, Vec3::NEG_Y, "normalized on load");
    assert_eq!(torch.range, 10.0, "Unity's default range");
    let s = torch.shadows;
    assert!(s.enabled);
    assert_eq!(
        (s.strength, s.resolution, s.depth_bias, s.normal_bias),
        (0.5, 1024, 0.5, 2.0)
    );
    let sun = &scene.lights[2];
    assert_eq!(sun.name, "light 3");
    assert_eq!(sun.kind, LightKind::Directional);
    assert!((sun.direction - Vec3::new(1.0, -1.0, 0.0).normalize()).length() < 1e-6);
    assert_eq!(sun.color, Vec3::splat(0.5));
    scene.validate().unwrap();
}

#[test]
fn spot_defaults_follow_unity() {
    let scene = parse("[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\n").unwrap();
    let LightKind::Spot {
        inner_angle,
        outer_angle,
    } = scene.lights[0].kind
    else {
        panic!()
    };
    assert_eq!(outer_angle, 30.0);
    // Unity's default inner angle for its default 30 degree cone.
    assert!((inner_angle - 21.80208).abs() < 1e-3, "{inner_angle}");
    assert_eq!(scene.lights[0].direction, Vec3::NEG_Y);
    // Without inner_angle, a narrow cone gets URP's proportional inner angle, never above outer.
    assert!(default_inner_angle(10.0) < 10.0);
}

#[test]
fn negative_range_or_intensity_is_refused_naming_the_field() {
    let message = error_at(
        "[[lights]]\ntype = \"point\"\nname = \"lamp\"\nposition = [0, 1, 0]\nrange = -2\n",
        5,
    );
    assert!(
        message.contains("lights.lamp.range = -2") && message.contains("above 0 m"),
        "{message}"
    );
    error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nrange = 0\n",
        4,
    );
    let message = error_at(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\nintensity = -1\n",
        4,
    );
    assert!(
        message.contains("lights.light 1.intensity = -1") && message.contains("0 or more"),
        "{message}"
    );
}

#[test]
fn outer_angle_below_inner_is_refused() {
    let message = error_at(
        "[[lights]]\ntype = \"spot\"\nname = \"s\"\nposition = [0, 1, 0]\ninner_angle = 50\nouter_angle = 40\n",
        5,
    );
    assert!(
        message.contains("`outer_angle` (40°) is below `inner_angle` (50°)"),
        "{message}"
    );
    error_at(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\nouter_angle = 180\n",
        4,
    );
    error_at(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\ninner_angle = -1\n",
        4,
    );
}

#[test]
fn fields_that_do_not_apply_and_missing_ones_are_errors() {
    let message = error_at("[[lights]]\ntype = \"directional\"\nrange = 3\n", 3);
    assert!(
        message.contains("has no `range`") && message.contains("remove `range`"),
        "{message}"
    );
    let message = error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nouter_angle = 30\n",
        4,
    );
    assert!(message.contains("only spot lights have cones"), "{message}");
    error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\n",
        4,
    );
    let message = error_at("\n[[lights]]\ntype = \"point\"\n", 2);
    assert!(message.contains("without a `position`"), "{message}");
    let message = error_at("[[lights]]\ntype = \"area\"\n", 2);
    assert!(message.contains("area"), "{message}");
    error_at("[[lights]]\nposition = [0, 1, 0]\n", 1);
    error_at(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, 0, 0]\n",
        4,
    );
    error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nradius = 3\n",
        4,
    );
    error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\ncolor = [1, -1, 1]\n",
        4,
    );
    error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nshadow_resolution = 10\n",
        4,
    );
    // Shadow settings: a negative or non-power-of-two tile, shadows on an additional
    // directional light, an atlas that is not a power of two.
    error_at(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nshadow_resolution = -512\n",
        4,
    );
    let message = error_at(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\nshadow_resolution = 768\n",
        4,
    );
    assert!(message.contains("power of two"), "{message}");
    let message = error_at(
        "[[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nshadows = true\n",
        1,
    );
    assert!(message.contains("only the main light"), "{message}");
    let message = error_at("[shadows]\nadditional_light_atlas = 3000\n", 2);
    assert!(message.contains("power of two"), "{message}");
    error_at(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\nshadow_strength = 1.5\n",
        4,
    );
    let message = error_at(
        "[[lights]]\ntype = \"point\"\nname = \"a\"\nposition = [0, 1, 0]\n\n[[lights]]\ntype = \"point\"\nname = \"a\"\nposition = [0, 1, 0]\n",
        6,
    );
    assert!(message.contains("line 1 and line 6"), "{message}");
}

#[test]
fn more_lights_than_the_limit_are_refused_at_the_first_extra_one() {
    let one = "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n";
    let text = one.repeat(MAX_ADDITIONAL_LIGHTS);
    parse(&text).unwrap();
    let text = one.repeat(MAX_ADDITIONAL_LIGHTS + 1);
    let message = error_at(&text, 3 * MAX_ADDITIONAL_LIGHTS + 1);
    assert!(
        message.contains("light 257") && message.contains("256 additional lights"),
        "{message}"
    );
}

#[test]
fn validate_checks_lights_made_in_code() {
    let mut scene = parse("[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\n").unwrap();
    scene.lights[0].range = -1.0;
    let message = scene.validate().unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("{FILE}:1:1: light `light 1`: `range`")),
        "{message}"
    );
    scene.lights[0].range = 1.0;
    scene.lights[0].intensity = -1.0;
    assert!(scene.validate().is_err());
    scene.lights[0].intensity = 1.0;
    scene.lights[0].kind = LightKind::Spot {
        inner_angle: 40.0,
        outer_angle: 30.0,
    };
    let message = scene.validate().unwrap_err().to_string();
    assert!(message.contains("below `inner_angle`"), "{message}");
    scene.lights[0].kind = LightKind::Point;
    let light = scene.lights[0].clone();
    scene.lights = vec![light; MAX_ADDITIONAL_LIGHTS + 1];
    let message = scene.validate().unwrap_err().to_string();
    assert!(message.contains("257 additional lights"), "{message}");
}
