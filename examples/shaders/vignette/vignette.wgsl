#import penumbra::globals
#import penumbra::fullscreen

@vertex
fn vertex(@builtin(vertex_index) vertex_index: u32) -> fullscreen::FullScreenVaryings {
    return fullscreen::full_screen_triangle(vertex_index);
}

// The distance from the screen centre in screen heights, so the vignette is round at any
// aspect ratio; multiplied into the frame by the pass's multiply blend.
@fragment
fn fragment(input: fullscreen::FullScreenVaryings) -> @location(0) vec4<f32> {
    let aspect = globals::frame.screen_size.x * globals::frame.screen_size.w;
    let offset = (input.uv - vec2<f32>(0.5)) * vec2<f32>(aspect, 1.0);
    let fade = smoothstep(material._Inner, material._Outer, length(offset));
    return vec4<f32>(vec3<f32>(1.0 - fade * material._Strength), 1.0);
}
