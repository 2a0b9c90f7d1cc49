// The skybox: the environment cube's mip 0 behind everything, as URP's DrawSkyboxPass (after
// the opaques, before the transparents). One screen-covering triangle at the far plane
// (reversed Z: depth 0) with the depth test GreaterEqual and no depth write, so only pixels no
// opaque draw covered get the sky. A pass of the renderer, not an importable module.

struct SkyboxUniforms {
    // Normalized device xy (z = 1, w = 1) to the world-space view direction: xyz / w is the
    // direction from the camera (perspective: the inverse of projection x the view's rotation;
    // orthographic: every pixel looks along the camera's forward axis).
    clip_to_direction: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> sky: SkyboxUniforms;
@group(0) @binding(1) var environment_cube: texture_cube<f32>;
@group(0) @binding(2) var environment_sampler: sampler;

struct VertexOutput {
    @builtin(position) position: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vertex(@builtin(vertex_index) index: u32) -> VertexOutput {
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: VertexOutput;
    out.ndc = uv * 2.0 - 1.0;
    out.position = vec4<f32>(out.ndc, 0.0, 1.0);
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let p = sky.clip_to_direction * vec4<f32>(in.ndc, 1.0, 1.0);
    let direction = p.xyz / p.w;
    let color = textureSampleLevel(environment_cube, environment_sampler, direction, 0.0).rgb;
    return vec4<f32>(color, 1.0);
}
