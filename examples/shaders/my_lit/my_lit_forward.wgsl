// MyLit ForwardLit pass (the tutorial's MyLitForwardLitPass.hlsl).
// The material block (`material`, `_ColorMap`, `sampler_ColorMap`) is generated from the
// properties in my_lit.shader.toml and appended by the compiler.

#import penumbra::globals::{Attributes, setup_instance_id}
#import penumbra::transforms::{object_to_world_position, object_to_world_normal, world_to_clip, world_space_view_direction}
#import penumbra::shadows::transform_world_to_shadow_coord
#import penumbra::lighting::{InputData, default_surface_data, fragment_blinn_phong}
#import penumbra::fog::mix_fog

struct Interpolators {
    @builtin(position) position_cs: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) position_ws: vec3<f32>,
    @location(2) normal_ws: vec3<f32>,
    // The instance, for the fragment stage's object values (UNITY_VERTEX_INPUT_INSTANCE_ID).
    @location(3) @interpolate(flat) instance_id: u32,
}

@vertex
fn vertex(input: Attributes) -> Interpolators {
    setup_instance_id(input.instance_id);
    var output: Interpolators;
    output.instance_id = input.instance_id;
    // GetVertexPositionInputs / GetVertexNormalInputs in the tutorial.
    let position_ws = object_to_world_position(input.position_os);
    output.position_cs = world_to_clip(position_ws);
    output.position_ws = position_ws;
    output.normal_ws = object_to_world_normal(input.normal_os);
    // TRANSFORM_TEX(uv, _ColorMap): Penumbra has no _ST tiling/offset vector, so uv passes through.
    output.uv = input.uv;
    return output;
}

@fragment
fn fragment(input: Interpolators) -> @location(0) vec4<f32> {
    // Whether this object receives shadows is an object value (UNITY_SETUP_INSTANCE_ID).
    setup_instance_id(input.instance_id);
    let color_sample = textureSample(_ColorMap, sampler_ColorMap, input.uv);

    var input_data: InputData;
    input_data.position_ws = input.position_ws;
    // Interpolation shortens normals; renormalise per fragment.
    input_data.normal_ws = normalize(input.normal_ws);
    input_data.view_direction_ws = world_space_view_direction(input.position_ws);
    // Per fragment, so the cascade is chosen per pixel (URP with cascades does the same).
    input_data.shadow_coord = transform_world_to_shadow_coord(input.position_ws);

    var surface = default_surface_data();
    surface.albedo = color_sample.rgb * material._ColorTint.rgb;
    surface.alpha = color_sample.a * material._ColorTint.a;
    surface.specular = vec3<f32>(1.0);
    surface.smoothness = material._Smoothness;

    let color = fragment_blinn_phong(input_data, surface);
    // URP's MixFog, after lighting (the scene's [fog]; unchanged without it).
    return vec4<f32>(mix_fog(color.rgb, input.position_ws), color.a);
}
