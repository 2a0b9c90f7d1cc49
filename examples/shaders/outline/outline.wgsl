// Outline pass: back faces extruded in screen pixels along `smooth_normal_os` (the smoothed
// normal when the object sets `smooth_normals = true`, so a cube's hull stays closed at its
// edges), in the material's colour.

#import penumbra::globals::{Attributes, ExtraAttributes, setup_instance_id}
#import penumbra::transforms::{object_to_world_position, object_to_world_normal, world_to_clip, extrude_clip_position_in_pixels}

@vertex
fn vertex(input: Attributes, extra: ExtraAttributes) -> @builtin(position) vec4<f32> {
    setup_instance_id(input.instance_id);
    let position_cs = world_to_clip(object_to_world_position(input.position_os));
    let normal_ws = object_to_world_normal(extra.smooth_normal_os);
    return extrude_clip_position_in_pixels(position_cs, normal_ws, material._OutlineWidth);
}

@fragment
fn fragment() -> @location(0) vec4<f32> {
    return material._OutlineColor;
}
