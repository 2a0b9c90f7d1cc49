// Tonemapping: the HDR scene colour into the 8-bit sRGB output, one screen-covering triangle.
// A post pass of the renderer, not an importable module: the renderer builds it once per
// tonemapping mode, choosing the curve with the `aces` pipeline constant (no branch on a uniform;
// see docs/shader-library.md on lavapipe).

@group(0) @binding(0) var scene_color: texture_2d<f32>;

// true: ACES filmic (URP's Tonemapping "ACES"); false: none (values clamp at 1).
override aces: bool = false;

@vertex
fn vertex(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// Narkowicz's fit of the ACES filmic curve.
fn aces_filmic(x: vec3<f32>) -> vec3<f32> {
    return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(scene_color, vec2<i32>(position.xy), 0);
    let rgb = max(c.rgb, vec3<f32>(0.0));
    // The sRGB target encodes; values above 1 clamp as in URP with tonemapping off.
    return vec4<f32>(saturate(select(rgb, aces_filmic(rgb), aces)), saturate(c.a));
}
