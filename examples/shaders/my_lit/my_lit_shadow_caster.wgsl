// MyLit ShadowCaster pass (the tutorial's MyLitShadowCasterPass.hlsl): depth only, no fragment
// stage. The renderer draws it once per cascade with that cascade's frame.view_projection.

#import penumbra::transforms::{object_to_world_position, object_to_world_normal}
#import penumbra::shadows::shadow_caster_clip_position

// The renderer's vertex layout; every shader uses these locations.
struct Attributes {
    @location(0) position_os: vec3<f32>,
    @location(1) normal_os: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent_os: vec4<f32>,
}

@vertex
fn vertex(input: Attributes) -> @builtin(position) vec4<f32> {
    let position_ws = object_to_world_position(input.position_os);
    let normal_ws = object_to_world_normal(input.normal_os);
    // ApplyShadowBias and the near-plane clamp, as the tutorial's GetShadowCasterPositionCS.
    return shadow_caster_clip_position(position_ws, normal_ws);
}
