#define_import_path penumbra::fullscreen

#import penumbra::globals

// URP's _BlitTexture: the camera colour as it was just before the Full Screen Pass that reads
// it (copied for that pass; URP Sample Buffer's BlitSource). A 1x1 black stand-in in every
// other pass.
@group(0) @binding(15) var camera_blit_texture: texture_2d<f32>;

/// What a full-screen vertex stage hands the fragment stage: the clip position and the
/// normalized screen position uv, (0, 0) at the top-left corner, (1, 1) at the bottom-right.
struct FullScreenVaryings {
    @builtin(position) position_cs: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

/// Vertex `vertex_index` (0, 1 or 2) of one triangle covering the screen (URP's
/// GetFullScreenTriangleVertexPosition): uv (0, 0), (2, 0), (0, 2), so the screen is its
/// lower-left half; at the far plane (depth 0, reversed Z), drawn with ZTest Always.
fn full_screen_triangle(vertex_index: u32) -> FullScreenVaryings {
    let uv = vec2<f32>(f32((vertex_index << 1u) & 2u), f32(vertex_index & 2u));
    var output: FullScreenVaryings;
    output.position_cs = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    output.uv = uv;
    return output;
}

/// URP Sample Buffer's BlitSource: the camera colour before this pass at screen uv, point
/// sampled (the texel under uv, clamped to the edge), so 32-bit float targets read the same.
fn sample_blit_source(uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(camera_blit_texture));
    let texel = clamp(vec2<i32>(floor(uv * vec2<f32>(size))), vec2<i32>(0), size - 1);
    return textureLoad(camera_blit_texture, texel, 0);
}

/// The world position of the camera depth sample `raw_depth` under screen uv (URP's
/// ComputeWorldSpacePosition): the view ray through uv, out to the sample's eye depth, back
/// to world space. Penumbra's cameras have a rigid view and a symmetric projection, so the ray
/// needs only the projection's two scale terms (perspective) or the half extents
/// (orthographic). The far plane (raw depth 0) gives points at the far distance.
fn reconstruct_position_ws(uv: vec2<f32>, raw_depth: f32) -> vec3<f32> {
    let ndc = vec2<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    let eye = globals::linear_eye_depth(raw_depth);
    let projection = globals::frame.projection;
    let perspective = ndc * eye / vec2<f32>(projection[0][0], projection[1][1]);
    let orthographic = ndc * globals::frame.camera_ortho_size.xy;
    let xy = select(perspective, orthographic, globals::frame.camera_params.z > 0.5);
    let view = globals::frame.view;
    let rotation = mat3x3<f32>(view[0].xyz, view[1].xyz, view[2].xyz);
    return globals::frame.camera_position_ws.xyz + transpose(rotation) * vec3<f32>(xy, -eye);
}
