#import penumbra::globals

// Screen-space edges for the `screen_edges` full-screen graph: a Roberts cross over the
// camera depth texture's linear eye depth. Width scales the cross's reach in pixels. The
// threshold is relative to the pixel's own depth, so a step of DepthThreshold x distance is an
// edge at any distance and a gently sloping surface (whose depth changes smoothly) is not.
fn ScreenEdges(UV: vec2<f32>, DepthThreshold: f32, Width: f32, Edge: ptr<function, f32>) {
    let texel = globals::frame.screen_size.zw * max(Width, 1.0);
    let d00 = globals::linear_eye_depth(globals::sample_scene_depth(UV));
    let d11 = globals::linear_eye_depth(globals::sample_scene_depth(UV + texel));
    let d10 = globals::linear_eye_depth(globals::sample_scene_depth(UV + vec2<f32>(texel.x, 0.0)));
    let d01 = globals::linear_eye_depth(globals::sample_scene_depth(UV + vec2<f32>(0.0, texel.y)));
    let a = d00 - d11;
    let b = d10 - d01;
    let roberts = sqrt(a * a + b * b);
    *Edge = select(0.0, 1.0, roberts > DepthThreshold * min(d00, min(d11, min(d10, d01))));
}
