#define_import_path penumbra::transforms

// Space transforms, after URP's ShaderVariablesFunctions.hlsl / SpaceTransforms.hlsl.
// Suffixes name the space: _os object, _ws world, _vs view, _cs clip.

#import penumbra::globals::{frame, object}

/// Object-space position to world space (URP TransformObjectToWorld).
fn object_to_world_position(position_os: vec3<f32>) -> vec3<f32> {
    return (object.object_to_world * vec4<f32>(position_os, 1.0)).xyz;
}

/// World-space position to view space (URP TransformWorldToView). The camera looks down -Z.
fn world_to_view(position_ws: vec3<f32>) -> vec3<f32> {
    return (frame.view * vec4<f32>(position_ws, 1.0)).xyz;
}

/// World-space position to homogeneous clip space (URP TransformWorldToHClip), reversed Z.
/// In a ShadowCaster pass `frame.view_projection` is the cascade's light view-projection.
fn world_to_clip(position_ws: vec3<f32>) -> vec4<f32> {
    return frame.view_projection * vec4<f32>(position_ws, 1.0);
}

/// Object-space position straight to clip space (URP TransformObjectToHClip).
fn object_to_clip(position_os: vec3<f32>) -> vec4<f32> {
    return world_to_clip(object_to_world_position(position_os));
}

/// Object-space normal to a normalized world-space normal (URP TransformObjectToWorldNormal).
/// Normals transform by the inverse transpose of object_to_world, i.e. the transpose of
/// world_to_object, so non-uniform scale keeps them perpendicular to the surface.
fn object_to_world_normal(normal_os: vec3<f32>) -> vec3<f32> {
    let m = object.world_to_object;
    let inverse_transpose = transpose(mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz));
    return normalize(inverse_transpose * normal_os);
}

/// Object-space direction (a tangent, say) to a normalized world-space direction
/// (URP TransformObjectToWorldDir). Directions move with the surface, so they use
/// object_to_world itself, not its inverse transpose.
fn object_to_world_direction(direction_os: vec3<f32>) -> vec3<f32> {
    let m = object.object_to_world;
    return normalize(mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz) * direction_os);
}

/// Whether the current camera is orthographic (URP's unity_OrthoParams.w == 1): a perspective
/// projection has -1 in its [2][3] element (w = -z), an orthographic one 0.
fn is_orthographic_camera() -> bool {
    return frame.projection[2][3] == 0.0;
}

/// Normalized direction from a surface point towards the camera
/// (URP GetWorldSpaceNormalizeViewDir). For an orthographic camera every point sees the camera
/// along the same direction: the camera's +Z axis (it looks down -Z).
fn world_space_view_direction(position_ws: vec3<f32>) -> vec3<f32> {
    let perspective = normalize(frame.camera_position_ws.xyz - position_ws);
    let v = frame.view;
    // Row 2 of the view rotation is the camera's +Z axis in world space.
    let orthographic = normalize(vec3<f32>(v[0][2], v[1][2], v[2][2]));
    return select(perspective, orthographic, is_orthographic_camera());
}

/// Unnormalized vector from a surface point towards the camera (URP GetWorldSpaceViewDir,
/// Shader Graph's View Vector): camera position - point for a perspective camera; for an
/// orthographic one the camera's +Z axis (unit length), as URP gives.
fn world_space_view_vector(position_ws: vec3<f32>) -> vec3<f32> {
    let perspective = frame.camera_position_ws.xyz - position_ws;
    let v = frame.view;
    let orthographic = normalize(vec3<f32>(v[0][2], v[1][2], v[2][2]));
    return select(perspective, orthographic, is_orthographic_camera());
}

/// -1 when object_to_world mirrors (negative determinant), else 1 (URP GetOddNegativeScale);
/// mirrored objects need their bitangent flipped.
fn odd_negative_scale() -> f32 {
    let m = object.object_to_world;
    let d = determinant(mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz));
    return select(1.0, -1.0, d < 0.0);
}

/// A vertex position in every space (URP VertexPositionInputs).
struct VertexPositionInputs {
    /// World space.
    position_ws: vec3<f32>,
    /// View space.
    position_vs: vec3<f32>,
    /// Homogeneous clip space (reversed Z).
    position_cs: vec4<f32>,
    /// Clip space remapped for screen-space effects: xy in [0, w] with y down, as
    /// URP's positionNDC (divide by w for 0..1 screen uv).
    position_ndc: vec4<f32>,
}

/// Fills VertexPositionInputs from an object-space position (URP GetVertexPositionInputs).
fn get_vertex_position_inputs(position_os: vec3<f32>) -> VertexPositionInputs {
    var inputs: VertexPositionInputs;
    inputs.position_ws = object_to_world_position(position_os);
    inputs.position_vs = world_to_view(inputs.position_ws);
    inputs.position_cs = world_to_clip(inputs.position_ws);
    let c = inputs.position_cs;
    // wgpu's uv has y down, so clip y = +w maps to the top (v = 0).
    inputs.position_ndc = vec4<f32>(0.5 * (c.x + c.w), 0.5 * (c.w - c.y), c.z, c.w);
    return inputs;
}

/// A vertex's world-space tangent frame (URP VertexNormalInputs).
struct VertexNormalInputs {
    /// World-space tangent (normalized).
    tangent_ws: vec3<f32>,
    /// World-space bitangent: cross(normal, tangent) * tangent.w * odd_negative_scale().
    bitangent_ws: vec3<f32>,
    /// World-space normal (normalized).
    normal_ws: vec3<f32>,
}

/// Fills VertexNormalInputs (URP GetVertexNormalInputs). `tangent_os.w` is the bitangent sign
/// (glTF / MikkTSpace convention).
fn get_vertex_normal_inputs(normal_os: vec3<f32>, tangent_os: vec4<f32>) -> VertexNormalInputs {
    var inputs: VertexNormalInputs;
    inputs.normal_ws = object_to_world_normal(normal_os);
    inputs.tangent_ws = object_to_world_direction(tangent_os.xyz);
    let bitangent_sign = tangent_os.w * odd_negative_scale();
    inputs.bitangent_ws = cross(inputs.normal_ws, inputs.tangent_ws) * bitangent_sign;
    return inputs;
}

/// A clip-space position moved `pixels` screen pixels along the screen direction of a
/// world-space normal (the inverted-hull outline's extrusion): the direction is taken in pixels
/// (clip xy scaled by the screen size, so it is corrected for aspect), and the offset is scaled
/// by w, so the width on screen is the same at any distance. A normal pointing straight at the
/// camera has no screen direction and is not moved.
fn extrude_clip_position_in_pixels(position_cs: vec4<f32>, normal_ws: vec3<f32>, pixels: f32) -> vec4<f32> {
    let normal_px = (frame.view_projection * vec4<f32>(normal_ws, 0.0)).xy * frame.screen_size.xy;
    let length_px = length(normal_px);
    if length_px < 1e-6 {
        return position_cs;
    }
    // Clip x and y span 2 over the screen's width and height.
    let offset = normal_px / length_px * pixels * 2.0 * frame.screen_size.zw * position_cs.w;
    return vec4<f32>(position_cs.xy + offset, position_cs.zw);
}
