// MyLit ShadowCaster pass (the tutorial's MyLitShadowCasterPass.hlsl): depth only, no fragment
// stage. The renderer draws it once per cascade with that cascade's frame.view_projection.

#import penumbra::globals::{Attributes, setup_instance_id}
#import penumbra::transforms::{object_to_world_position, object_to_world_normal}
#import penumbra::shadows::shadow_caster_clip_position

@vertex
fn vertex(input: Attributes) -> @builtin(position) vec4<f32> {
    setup_instance_id(input.instance_id);
    let position_ws = object_to_world_position(input.position_os);
    let normal_ws = object_to_world_normal(input.normal_os);
    // ApplyShadowBias and the near-plane clamp, as the tutorial's GetShadowCasterPositionCS.
    return shadow_caster_clip_position(position_ws, normal_ws);
}
