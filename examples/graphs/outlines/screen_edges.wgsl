#import penumbra::globals

// Screen-space edges for the `screen_edges` full-screen graph: a Roberts cross over the
// camera depth texture's linear eye depth and over the DepthNormals prepass's world normals.
// Width scales the cross's reach in pixels.
// - Depth: an edge where the cross exceeds DepthThreshold x the nearest of the four depths,
//   so a step of that share of the distance is an edge at any distance, and a surface whose
//   depth changes smoothly (a floor, a wall) is not.
// - Normals: an edge where the normals of diagonal neighbours differ by more than
//   NormalThreshold (the length of their difference: 0.5 is about 29 degrees), which finds
//   the creases of a box where depth is continuous. Pixels without a surface (the sky) read a
//   zero normal and are left to the depth test.
fn ScreenEdges(
    UV: vec2<f32>,
    DepthThreshold: f32,
    NormalThreshold: f32,
    Width: f32,
    Edge: ptr<function, f32>,
) {
    let texel = globals::frame.screen_size.zw * max(Width, 1.0);
    let uv11 = UV + texel;
    let uv10 = UV + vec2<f32>(texel.x, 0.0);
    let uv01 = UV + vec2<f32>(0.0, texel.y);
    let d00 = globals::linear_eye_depth(globals::sample_scene_depth(UV));
    let d11 = globals::linear_eye_depth(globals::sample_scene_depth(uv11));
    let d10 = globals::linear_eye_depth(globals::sample_scene_depth(uv10));
    let d01 = globals::linear_eye_depth(globals::sample_scene_depth(uv01));
    let a = d00 - d11;
    let b = d10 - d01;
    let depth_edge = sqrt(a * a + b * b) > DepthThreshold * min(d00, min(d11, min(d10, d01)));
    let n00 = globals::sample_scene_normal(UV);
    let n11 = globals::sample_scene_normal(uv11);
    let n10 = globals::sample_scene_normal(uv10);
    let n01 = globals::sample_scene_normal(uv01);
    let surfaces = min(min(dot(n00, n00), dot(n11, n11)), min(dot(n10, n10), dot(n01, n01))) > 0.5;
    let na = n00 - n11;
    let nb = n10 - n01;
    let normal_edge = surfaces && sqrt(dot(na, na) + dot(nb, nb)) > NormalThreshold;
    *Edge = select(0.0, 1.0, depth_edge || normal_edge);
}
