//! Unity's Input/Scene nodes that read URP's camera textures: Scene Depth, Scene Color,
//! Scene Depth Difference and (in full-screen graphs) URP Sample Buffer, and Penumbra's Scene
//! Normals (the DepthNormals prepass). They read what the opaques left (the renderer copies depth and
//! colour after the opaque pass when a transparent draw reads them), so they work in
//! transparent graphs; an opaque draw and a node preview see no scene: raw depth 0 (the far
//! plane) and black.

use super::library::{bound, out, F, V3, V4};
use super::{Binding, Category, Code, NodeDef, NodeSpec};
use crate::types::Value;

pub(super) static CHOICES: &[(&str, &str, &[&str])] = &[
    ("SceneDepth", "mode", DEPTH_MODES),
    ("SceneDepthDifference", "mode", DEPTH_MODES),
    ("URPSampleBuffer", "source_buffer", SOURCE_BUFFERS),
];

/// URP Sample Buffer's Source Buffer choices (MotionVectors left out: Penumbra renders no
/// motion vectors).
const SOURCE_BUFFERS: &[&str] = &["normal_world_space", "blit_source"];

/// Unity's Depth Sampling modes, in its order (Linear 01 is the default).
const DEPTH_MODES: &[&str] = &["linear01", "raw", "eye"];

/// What a node preview and an opaque draw read: the stand-in depth texture's 0, the far plane
/// under reversed Z.
const NO_SCENE_RAW_DEPTH: f32 = 0.0;

/// URP's LinearEyeDepth for Penumbra's reversed-Z projections, on the CPU: perspective
/// eye = near / (d (1 - near / far) + near / far) (finite or infinite far), orthographic
/// eye = far - d (far - near).
pub(crate) fn linear_eye_depth(raw: f32, (near, far): (f32, f32), orthographic: bool) -> f32 {
    if orthographic {
        far - raw * (far - near)
    } else {
        let k = near / far;
        near / (raw * (1.0 - k) + k)
    }
}

fn depth_expr(mode: &str, raw: &str) -> String {
    match mode {
        "raw" => raw.to_string(),
        "eye" => format!("globals::linear_eye_depth({raw})"),
        _ => format!("globals::linear01_depth({raw})"),
    }
}

fn depth_value(mode: &str, raw: f32, near_far: (f32, f32), orthographic: bool) -> f32 {
    match mode {
        "raw" => raw,
        "eye" => linear_eye_depth(raw, near_far, orthographic),
        _ => linear_eye_depth(raw, near_far, orthographic) / near_far.1,
    }
}

/// penumbra::fog::fog_intensity on the CPU: the share of the surface colour fog leaves at view
/// depth `distance` (0 without fog, as URP's ComputeFogIntensity with no fog keyword).
fn fog_intensity(fog_color: glam::Vec4, params: glam::Vec4, distance: f32) -> f32 {
    let mode = fog_color.w;
    if mode < 0.5 {
        0.0
    } else if mode < 1.5 {
        (distance * params.z + params.w).clamp(0.0, 1.0)
    } else if mode < 2.5 {
        (-params.y * distance).exp2().clamp(0.0, 1.0)
    } else {
        let factor = params.x * distance;
        (-factor * factor).exp2().clamp(0.0, 1.0)
    }
}

pub(super) static NODES: &[NodeDef] = &[
    // Unity's Fog node (Input/Scene): the scene's fog colour, and as Density URP's
    // ComputeFogIntensity at Position's view depth (the share of colour fog leaves: what
    // MixFog lerps by, 1 at the camera; 0 when the scene has no fog, as in Unity).
    node!("Fog", Input, [], |_| {
        Ok(NodeSpec::new(
        vec![bound("Position", Binding::PositionOS)],
        vec![out("Color", V4), out("Density", F)],
        Code::exprs(&[
            "vec4<f32>(globals::frame.fog_color.rgb, 1.0)",
            "fog::fog_intensity(fog::fog_distance(transforms::object_to_world_position({Position})))"
        ])
    )
    .eval(|a| {
        let c = a.ctx;
        let p = a.inputs[0].channels();
        let world = c.object_to_world.transform_point3(glam::Vec3::new(p[0], p[1], p[2]));
        let distance = (-(c.view.transform_point3(world)).z).max(0.0);
        Ok(vec![
            Value::Vector4([c.fog_color.x, c.fog_color.y, c.fog_color.z, 1.0]),
            Value::Float(fog_intensity(c.fog_color, c.fog_params, distance)),
        ])
    }))
    }),
    node!("SceneDepth", Input, ["mode"], |s| {
        let mode = s.choice("mode", DEPTH_MODES, "linear01")?;
        let code = depth_expr(mode, "globals::sample_scene_depth({UV}.xy)");
        Ok(NodeSpec::new(
            vec![bound("UV", Binding::ScreenPosition)],
            vec![out("Out", F)],
            Code::expr(&code),
        )
        .fragment_only("reads the camera depth texture")
        .eval(move |a| {
            let c = a.ctx;
            Ok(vec![Value::Float(depth_value(
                mode,
                NO_SCENE_RAW_DEPTH,
                c.near_far,
                c.orthographic.is_some(),
            ))])
        }))
    }),
    node!("SceneColor", Input, [], |_| Ok(NodeSpec::new(
        vec![bound("UV", Binding::ScreenPosition)],
        vec![out("Out", V3)],
        Code::expr("globals::sample_scene_color({UV}.xy)")
    )
    .fragment_only("reads the camera opaque texture")
    .eval(|_| Ok(vec![Value::Vector3([0.0; 3])])))),
    // URP Sample Buffer (Input/Scene, full-screen graphs only): NormalWorldSpace is the
    // DepthNormals prepass's camera normals texture, BlitSource the camera colour just before
    // the Full Screen Pass (URP's _BlitTexture), both point sampled. A node preview has no
    // pass, so it reads the stand-ins (zero).
    node!("URPSampleBuffer", Input, ["source_buffer"], |s| {
        // Unity's default is its first buffer, NormalWorldSpace; the output's type follows
        // the buffer, as Unity's (vector3 normals, vector4 colour).
        let normals = s.choice("source_buffer", SOURCE_BUFFERS, "normal_world_space")?
            == "normal_world_space";
        let (ty, code, none) = if normals {
            (
                V3,
                "globals::sample_scene_normal({UV}.xy)",
                Value::Vector3([0.0; 3]),
            )
        } else {
            (
                V4,
                "fullscreen::sample_blit_source({UV}.xy)",
                Value::Vector4([0.0; 4]),
            )
        };
        Ok(NodeSpec::new(
            vec![bound("UV", Binding::ScreenPosition)],
            vec![out("Output", ty)],
            Code::expr(code),
        )
        .fragment_only("reads the Full Screen Pass's buffers")
        .eval(move |_| Ok(vec![none])))
    }),
    // Penumbra's own (Unity has none for material graphs): the world-space normal of the opaque
    // surface under the pixel, from the DepthNormals prepass's camera normals texture (which
    // the renderer then draws for the frame); (0, 0, 0) where no opaque object was drawn and in
    // a node preview.
    node!("SceneNormals", Input, [], |_| Ok(NodeSpec::new(
        vec![bound("UV", Binding::ScreenPosition)],
        vec![out("Out", V3)],
        Code::expr("globals::sample_scene_normal({UV}.xy)")
    )
    .fragment_only("reads the camera normals texture")
    .eval(|_| Ok(vec![Value::Vector3([0.0; 3])])))),
    node!("SceneDepthDifference", Input, ["mode"], |s| {
        let mode = s.choice("mode", DEPTH_MODES, "linear01")?;
        // The scene's depth at Scene UV minus the position's own in the mode's space, negative
        // where the scene is nearer than the position; raw depth grows towards the camera
        // under reversed Z, so Raw subtracts the other way to keep that sign.
        let scene = depth_expr(mode, "globals::sample_scene_depth({SceneUV}.xy)");
        let own = depth_expr(mode, "globals::world_to_raw_depth({PositionWS})");
        let code = if mode == "raw" {
            format!("({own}) - ({scene})")
        } else {
            format!("({scene}) - ({own})")
        };
        Ok(NodeSpec::new(
            vec![
                bound("SceneUV", Binding::ScreenPosition),
                bound("PositionWS", Binding::PositionWS),
            ],
            vec![out("Out", F)],
            Code::expr(&code),
        )
        .fragment_only("reads the camera depth texture")
        .eval(move |a| {
            let c = a.ctx;
            let p = a.inputs[1].channels();
            let clip = c.projection * c.view * glam::Vec4::new(p[0], p[1], p[2], 1.0);
            let own_raw = clip.z / clip.w;
            let ortho = c.orthographic.is_some();
            let scene = depth_value(mode, NO_SCENE_RAW_DEPTH, c.near_far, ortho);
            let own = depth_value(mode, own_raw, c.near_far, ortho);
            Ok(vec![Value::Float(if mode == "raw" {
                own - scene
            } else {
                scene - own
            })])
        }))
    }),
];
