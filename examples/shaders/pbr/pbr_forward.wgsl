// PBR ForwardLit pass (URP's LitForwardPass.hlsl, metallic workflow). The material block
// (`material`, the textures and their samplers) is generated from pbr.shader.toml.

#import penumbra::globals::{Attributes, setup_instance_id}
#import penumbra::transforms::{get_vertex_position_inputs, get_vertex_normal_inputs, world_space_view_direction}
#import penumbra::shadows::transform_world_to_shadow_coord
#import penumbra::lighting::{InputData, default_surface_data}
#import penumbra::pbr::fragment_pbr
#import penumbra::fog::mix_fog

struct Interpolators {
    @builtin(position) position_cs: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) position_ws: vec3<f32>,
    @location(2) normal_ws: vec3<f32>,
    @location(3) tangent_ws: vec3<f32>,
    @location(4) bitangent_ws: vec3<f32>,
    @location(5) @interpolate(flat) instance_id: u32,
}

@vertex
fn vertex(input: Attributes) -> Interpolators {
    setup_instance_id(input.instance_id);
    let position = get_vertex_position_inputs(input.position_os);
    let normal = get_vertex_normal_inputs(input.normal_os, input.tangent_os);
    var output: Interpolators;
    output.position_cs = position.position_cs;
    output.uv = input.uv;
    output.position_ws = position.position_ws;
    output.normal_ws = normal.normal_ws;
    output.tangent_ws = normal.tangent_ws;
    output.bitangent_ws = normal.bitangent_ws;
    output.instance_id = input.instance_id;
    return output;
}

@fragment
fn fragment(input: Interpolators) -> @location(0) vec4<f32> {
    setup_instance_id(input.instance_id);
    let base = textureSample(_BaseMap, sampler_BaseMap, input.uv) * material._BaseColor;
    let metallic_roughness = textureSample(_MetallicRoughnessMap, sampler_MetallicRoughnessMap, input.uv);
    let occlusion_sample = textureSample(_OcclusionMap, sampler_OcclusionMap, input.uv).r;
    let emission = textureSample(_EmissionMap, sampler_EmissionMap, input.uv).rgb * material._EmissionColor.rgb;

    var surface = default_surface_data();
    surface.albedo = base.rgb;
    surface.alpha = base.a;
    surface.metallic = material._Metallic * metallic_roughness.b;
    surface.smoothness = 1.0 - (1.0 - material._Smoothness) * metallic_roughness.g;
    surface.occlusion = mix(1.0, occlusion_sample, material._OcclusionStrength);
    surface.emission = emission;

    var input_data: InputData;
    input_data.position_ws = input.position_ws;
#ifdef _NORMALMAP
    // URP's UnpackNormalScale for an RGB normal map (xyz * 2 - 1, xy scaled), then the tangent
    // frame, renormalised per fragment (TransformTangentToWorld + NormalizeNormalPerPixel).
    var normal_ts = textureSample(_BumpMap, sampler_BumpMap, input.uv).xyz * 2.0 - 1.0;
    normal_ts = vec3<f32>(normal_ts.xy * material._BumpScale, normal_ts.z);
    surface.normal_ts = normal_ts;
    input_data.normal_ws = normalize(normal_ts.x * input.tangent_ws + normal_ts.y * input.bitangent_ws + normal_ts.z * input.normal_ws);
#else
    input_data.normal_ws = normalize(input.normal_ws);
#endif
    input_data.view_direction_ws = world_space_view_direction(input.position_ws);
    input_data.shadow_coord = transform_world_to_shadow_coord(input.position_ws);
    let color = fragment_pbr(input_data, surface);
    // URP's MixFog, after lighting (the scene's [fog]; unchanged without it).
    return vec4<f32>(mix_fog(color.rgb, input.position_ws), color.a);
}
