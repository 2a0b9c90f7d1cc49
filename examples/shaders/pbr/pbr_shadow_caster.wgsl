// PBR ShadowCaster pass: depth only, no fragment stage (URP's ShadowCasterPass.hlsl).

#import penumbra::globals::{Attributes, setup_instance_id}
#import penumbra::transforms::{object_to_world_position, object_to_world_normal}
#import penumbra::shadows::shadow_caster_clip_position

@vertex
fn vertex(input: Attributes) -> @builtin(position) vec4<f32> {
    setup_instance_id(input.instance_id);
    // ApplyShadowBias and the near-plane clamp (URP's GetShadowPositionHClip).
    return shadow_caster_clip_position(object_to_world_position(input.position_os), object_to_world_normal(input.normal_os));
}
