//! GPU-side uniform layouts. These mirror `crates/shader/wgsl/globals.wgsl` field for field.

use bytemuck::{Pod, Zeroable};

/// Maximum shadow cascades (the WGSL arrays' length).
pub const MAX_CASCADES: usize = 4;

/// `FrameUniforms` in globals.wgsl: camera, main light, ambient, and shadow data.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameUniforms {
    /// World to view.
    pub view: [[f32; 4]; 4],
    /// View to clip (reversed Z).
    pub projection: [[f32; 4]; 4],
    /// World to clip; in a caster pass, world to the cascade's light clip space.
    pub view_projection: [[f32; 4]; 4],
    /// xyz camera position.
    pub camera_position_ws: [f32; 4],
    /// xyz towards the main light.
    pub main_light_direction: [f32; 4],
    /// rgb colour x intensity.
    pub main_light_color: [f32; 4],
    /// Ambient sky colour.
    pub ambient_sky: [f32; 4],
    /// Ambient equator colour.
    pub ambient_equator: [f32; 4],
    /// Ambient ground colour.
    pub ambient_ground: [f32; 4],
    /// (t, sin t, cos t, dt).
    pub time: [f32; 4],
    /// (w, h, 1/w, 1/h).
    pub screen_size: [f32; 4],
    /// Caster pass: xyz towards the light.
    pub shadow_light_direction: [f32; 4],
    /// Caster pass: x depth bias, y normal bias (world units), z near-plane clamp in the vertex stage.
    pub shadow_bias: [f32; 4],
    /// World to light space: the main light's rotation, shared by every cascade.
    pub world_to_light: [[f32; 4]; 4],
    /// Per cascade, light space to shadow texture space: xyz scale (w unused).
    pub cascade_scale: [[f32; 4]; MAX_CASCADES],
    /// Per cascade, light space to shadow texture space: xyz offset (w unused).
    pub cascade_offset: [[f32; 4]; MAX_CASCADES],
    /// Cascade spheres in light space (xyz centre, w radius squared).
    pub cascade_spheres: [[f32; 4]; MAX_CASCADES],
    /// (strength, soft quality, cascade count, texel size).
    pub shadow_params: [f32; 4],
    /// (fade scale, fade bias, blend fraction, resolution).
    pub shadow_fade: [f32; 4],
    /// xyz: the camera's forward direction (its -Z axis), world space.
    pub camera_direction_ws: [f32; 4],
    /// (near, far, 1 if orthographic else 0, z-buffer sign -1: reversed Z).
    pub camera_params: [f32; 4],
    /// xy: an orthographic camera's half width and half height; 0 for perspective.
    pub camera_ortho_size: [f32; 4],
    /// x: Smooth Delta (an exponential moving average of the frame deltas).
    pub smooth_delta: [f32; 4],
    /// rgb fog colour; w fog mode (0 none, 1 linear, 2 exponential, 3 exponential squared).
    pub fog_color: [f32; 4],
    /// Unity's unity_FogParams (`penumbra_scene::Fog::params`).
    pub fog_params: [f32; 4],
}

/// `ObjectUniforms` in globals.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ObjectUniforms {
    /// Object to world.
    pub object_to_world: [[f32; 4]; 4],
    /// World to object (its transpose transforms normals).
    pub world_to_object: [[f32; 4]; 4],
    /// x: receive shadows (1 or 0); y: index within the instanced draw (Instance ID).
    pub params: [f32; 4],
    /// xyz: world-space bounds minimum of the transformed mesh.
    pub bounds_min_ws: [f32; 4],
    /// xyz: world-space bounds maximum of the transformed mesh.
    pub bounds_max_ws: [f32; 4],
}

/// Rounds `size` up to a multiple of `alignment`.
pub fn align_to(size: u64, alignment: u64) -> u64 {
    size.div_ceil(alignment) * alignment
}
