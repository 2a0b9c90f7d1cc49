#define_import_path penumbra::globals

// Per-frame (and per-shadow-cascade) values. The renderer writes one slot of this struct for the
// forward pass and one per shadow cascade, selected with a dynamic offset; the layout must match
// `FrameUniforms` in crates/render/src/uniforms.rs.
struct FrameUniforms {
    // World to view.
    view: mat4x4<f32>,
    // View to clip, reversed Z (near plane at depth 1).
    projection: mat4x4<f32>,
    // World to clip. In a shadow-caster pass: world to the cascade's light clip space.
    view_projection: mat4x4<f32>,
    // xyz: camera position, world space.
    camera_position_ws: vec4<f32>,
    // xyz: direction towards the main light (URP's _MainLightPosition for a directional light).
    main_light_direction: vec4<f32>,
    // rgb: main light colour x intensity, linear.
    main_light_color: vec4<f32>,
    // rgb: ambient gradient colours, linear (Unity's unity_AmbientSky/Equator/Ground).
    ambient_sky: vec4<f32>,
    ambient_equator: vec4<f32>,
    ambient_ground: vec4<f32>,
    // x: seconds since start; y: sin(x); z: cos(x); w: delta time.
    time: vec4<f32>,
    // (width, height, 1 / width, 1 / height) of the render target.
    screen_size: vec4<f32>,
    // Shadow caster pass: xyz towards the light (URP's _LightDirection).
    shadow_light_direction: vec4<f32>,
    // Shadow caster pass: x depth bias, y normal bias, world units, both >= 0 (URP's _ShadowBias
    // negated); z: 1 when the pipeline clamps casters onto the near plane in the vertex stage.
    shadow_bias: vec4<f32>,
    // World to light space: the main light's rotation (no translation), which every cascade
    // shares.
    world_to_light: mat4x4<f32>,
    // Per cascade, light space to shadow-map texture space (uv in xy, reversed-Z depth in z):
    // texture = light_space * cascade_scale[i].xyz + cascade_offset[i].xyz.
    cascade_scale: array<vec4<f32>, 4>,
    cascade_offset: array<vec4<f32>, 4>,
    // Cascade culling spheres in light space: xyz centre, w radius squared (URP's
    // _CascadeShadowSplitSpheres, rotated: distances are the same in either space).
    cascade_spheres: array<vec4<f32>, 4>,
    // x: shadow strength; y: soft filter quality (0 hard, 1 low, 2 medium, 3 high);
    // z: cascade count (0 when the main light casts no shadows); w: shadow-map texel size (1 / resolution).
    shadow_params: vec4<f32>,
    // x: fade scale, y: fade bias (fade = saturate(distance^2 * x + y), as URP's _MainLightShadowParams.zw);
    // z: cascade blend band as a fraction of each cascade's radius; w: shadow-map resolution in texels.
    shadow_fade: vec4<f32>,
    // Camera values Shader Graph's Camera node reads: xyz the direction the camera looks in
    // (its -Z axis), world space.
    camera_direction_ws: vec4<f32>,
    // x: near plane, y: far plane (metres, positive); z: 1 for an orthographic camera, else 0
    // (unity_OrthoParams.w); w: z-buffer sign, -1 (Penumbra's depth is always reversed Z).
    camera_params: vec4<f32>,
    // xy: an orthographic camera's half width and half height (unity_OrthoParams.xy, the
    // orthographic size x aspect and the size); 0 for a perspective camera. zw unused.
    camera_ortho_size: vec4<f32>,
    // x: Smooth Delta, an exponential moving average (factor 0.2) of the frame deltas. yzw unused.
    smooth_delta: vec4<f32>,
    // rgb: fog colour, linear (unity_FogColor); w: fog mode, 0 none, 1 linear, 2 exponential,
    // 3 exponential squared (penumbra::fog).
    fog_color: vec4<f32>,
    // Unity's unity_FogParams: x density / sqrt(ln 2), y density / ln 2, z -1 / (end - start),
    // w end / (end - start).
    fog_params: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
// URP's camera textures (_CameraOpaqueTexture, _CameraDepthTexture): the colour and the raw
// depth the opaque pass left. Real in the transparent pass when a draw reads them; elsewhere
// 1x1 stand-ins (black, depth 0 = the far plane).
@group(0) @binding(6) var camera_opaque_texture: texture_2d<f32>;
@group(0) @binding(7) var camera_texture_sampler: sampler;
@group(0) @binding(8) var camera_depth_texture: texture_2d<f32>;
// The DepthNormals prepass's normals (URP's _CameraNormalsTexture): xyz the world-space normal
// normalized per pixel, w 1 where an opaque object was drawn, 0 elsewhere (Rgba16Float). Real
// in the passes after the prepass when the frame has one; elsewhere a 1x1 stand-in (0, 0, 0, 0).
@group(0) @binding(14) var camera_normals_texture: texture_2d<f32>;
// The Screen Space Ambient Occlusion feature's result (URP's _ScreenSpaceOcclusionTexture),
// blurred, Rg16Float: x the ambient visibility (1 unoccluded), y what the direct light is
// multiplied by, lerp(1, x, direct_lighting_strength). Real in the forward opaque pass of a
// scene with the feature; elsewhere a 1x1 stand-in (1, 1).
@group(0) @binding(16) var screen_space_occlusion_texture: texture_2d<f32>;
// One layer per cascade, reversed-Z depth. A 1x1 dummy while the shadow map itself is rendered.
@group(0) @binding(1) var main_light_shadow_map: texture_depth_2d_array;
// Comparison sampler (GreaterEqual: reversed Z), linear filtering for the 2x2 hardware tap.
@group(0) @binding(2) var main_light_shadow_sampler: sampler_comparison;

// Per-object values, one entry per drawn instance in a single storage buffer bound once per pass.
// A draw's instances are consecutive entries: instance_index selects the entry.
struct ObjectUniforms {
    object_to_world: mat4x4<f32>,
    // Inverse of object_to_world; normals transform by its transpose.
    world_to_object: mat4x4<f32>,
    // x: 1 when the object receives shadows, else 0; y: the instance's index within its
    // instanced draw (Shader Graph's Instance ID: 0 for an object drawn alone).
    params: vec4<f32>,
    // World-space axis-aligned bounds of the transformed mesh (Unity's unity_RendererBounds_Min
    // and _Max): xyz, w unused.
    bounds_min_ws: vec4<f32>,
    bounds_max_ws: vec4<f32>,
}

@group(1) @binding(0) var<storage, read> objects: array<ObjectUniforms>;

// The current instance's values, which every library function reads. Each entry point sets it
// first with setup_instance_id (URP's UNITY_SETUP_INSTANCE_ID): the vertex stage from
// Attributes.instance_id, the fragment stage from a flat interpolator the vertex stage passed on.
var<private> object: ObjectUniforms;

/// Selects the instance whose object values (`object`) the library functions use (URP's
/// UNITY_SETUP_INSTANCE_ID). Call it at the start of every entry point that transforms or
/// shades: the renderer refuses a stage that reads `object` without setting it.
fn setup_instance_id(instance_id: u32) {
    object = objects[instance_id];
}

// The renderer's vertex layout, buffer slot 0 (one interleaved buffer); shaders take their
// vertex input as this struct. instance_id is the index into `objects` (pass it on to the
// fragment stage with @interpolate(flat) when the fragment stage needs object values, as URP's
// UNITY_TRANSFER_INSTANCE_ID). vertex_id is the vertex's index in its mesh (SV_VertexID).
struct Attributes {
    @location(0) position_os: vec3<f32>,
    @location(1) normal_os: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent_os: vec4<f32>,
    @builtin(instance_index) instance_id: u32,
    @builtin(vertex_index) vertex_id: u32,
}

// The renderer's second vertex stream, buffer slot 1: vertex colour, UV1-UV3 and the smoothed
// normal. Every mesh has it (white and copies of UV0 where the model has none), so a shader may
// take it as a second vertex-stage parameter whatever it draws; shaders that do not read it
// leave it out.
struct ExtraAttributes {
    // glTF COLOR_0, linear RGBA; white where the mesh has no colours.
    @location(4) color: vec4<f32>,
    // glTF TEXCOORD_1..3; UV0 where the mesh has no such set. (naga_oil refuses library
    // identifiers that end in a digit, hence the suffix.)
    @location(5) uv1_xy: vec2<f32>,
    @location(6) uv2_xy: vec2<f32>,
    @location(7) uv3_xy: vec2<f32>,
    // Normals averaged over the vertices at one position, baked when the scene object sets
    // `smooth_normals = true` (inverted-hull outlines stay closed over hard edges); the
    // vertex normal otherwise.
    @location(8) smooth_normal_os: vec3<f32>,
}

/// URP SampleSceneColor: the opaque texture at normalized screen position uv ((0, 0) top-left),
/// bilinear, clamped to the edge.
fn sample_scene_color(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(camera_opaque_texture, camera_texture_sampler, uv, 0.0).rgb;
}

/// URP SampleSceneDepth: the raw depth (reversed Z: 1 at the near plane, 0 at the far plane) of
/// the texel under normalized screen position uv ((0, 0) top-left), clamped to the edge.
fn sample_scene_depth(uv: vec2<f32>) -> f32 {
    let size = vec2<i32>(textureDimensions(camera_depth_texture));
    let texel = clamp(vec2<i32>(floor(uv * vec2<f32>(size))), vec2<i32>(0), size - 1);
    return textureLoad(camera_depth_texture, texel, 0).r;
}

/// The value a DepthNormals pass writes for world-space normal n: n normalized per pixel
/// (URP's NormalizeNormalPerPixel) in xyz, 1 in w (covered).
fn encode_scene_normal(normal_ws: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(normalize(normal_ws), 1.0);
}

/// The camera normals texture (the DepthNormals prepass) at normalized screen position uv
/// ((0, 0) top-left): the world-space normal of the opaque surface under the texel, point
/// sampled and clamped to the edge; (0, 0, 0) where no opaque object was drawn.
fn sample_scene_normal(uv: vec2<f32>) -> vec3<f32> {
    let size = vec2<i32>(textureDimensions(camera_normals_texture));
    let texel = clamp(vec2<i32>(floor(uv * vec2<f32>(size))), vec2<i32>(0), size - 1);
    return textureLoad(camera_normals_texture, texel, 0).xyz;
}

/// The normalized screen position ((0, 0) top-left) of a world position seen by the camera.
fn world_to_screen_uv(position_ws: vec3<f32>) -> vec2<f32> {
    let clip = frame.view_projection * vec4<f32>(position_ws, 1.0);
    let ndc = clip.xy / clip.w;
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
}

/// URP SampleAmbientOcclusion: the SSAO texture at normalized screen position uv, bilinear:
/// x the indirect (ambient) occlusion factor, y the direct one.
fn sample_screen_space_occlusion(uv: vec2<f32>) -> vec2<f32> {
    return textureSampleLevel(screen_space_occlusion_texture, camera_texture_sampler, uv, 0.0).xy;
}

/// URP LinearEyeDepth for Penumbra's reversed-Z projections: the view-space distance along
/// the camera's forward axis of raw depth d. Perspective: near / (d (1 - near / far) + near / far)
/// (so d = 1 gives near, d = 0 far); orthographic: far - d (far - near).
fn linear_eye_depth(d: f32) -> f32 {
    let near = frame.camera_params.x;
    let far = frame.camera_params.y;
    let k = near / far;
    let perspective = near / (d * (1.0 - k) + k);
    let orthographic = far - d * (far - near);
    return select(perspective, orthographic, frame.camera_params.z > 0.5);
}

/// URP Linear01Depth: linear_eye_depth / far (near / far at the near plane, 1 at the far plane).
fn linear01_depth(d: f32) -> f32 {
    return linear_eye_depth(d) / frame.camera_params.y;
}

/// The raw depth a world position would have in the camera's depth buffer.
fn world_to_raw_depth(position_ws: vec3<f32>) -> f32 {
    let clip = frame.view_projection * vec4<f32>(position_ws, 1.0);
    return clip.z / clip.w;
}
