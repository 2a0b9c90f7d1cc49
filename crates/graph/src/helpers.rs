//! WGSL helper functions that node code calls (`sg_*`), emitted once per pass when used.
//! Each is a line-for-line WGSL translation of the Unity Shader Graph function named in its
//! comment.

/// (name, other helpers it calls, WGSL source).
pub const HELPERS: &[(&str, &[&str], &str)] = &[
    (
        "sg_mat3",
        &[],
        "// The upper-left 3x3 of a 4x4 matrix (HLSL's (float3x3)m).
fn sg_mat3(m: mat4x4<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz);
}
",
    ),
    (
        "sg_srgb_to_linear",
        &[],
        "// Unity_ColorspaceConversion_RGB_Linear.
fn sg_srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let linear_lo = c / 12.92;
    let linear_hi = pow(max(abs((c + 0.055) / 1.055), vec3<f32>(1.192092896e-07)), vec3<f32>(2.4));
    return select(linear_hi, linear_lo, c <= vec3<f32>(0.04045));
}
",
    ),
    (
        "sg_linear_to_srgb",
        &[],
        "// Unity_ColorspaceConversion_Linear_RGB.
fn sg_linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let srgb_lo = c * 12.92;
    let srgb_hi = pow(max(abs(c), vec3<f32>(1.192092896e-07)), vec3<f32>(1.0 / 2.4)) * 1.055 - 0.055;
    return select(srgb_hi, srgb_lo, c <= vec3<f32>(0.0031308));
}
",
    ),
    (
        "sg_rgb_to_hsv",
        &[],
        "// Unity_ColorspaceConversion_RGB_HSV (e = 1e-10; the Hue node uses 1e-4).
fn sg_rgb_to_hsv(c: vec3<f32>, e: f32) -> vec3<f32> {
    let k = vec4<f32>(0.0, -1.0 / 3.0, 2.0 / 3.0, -1.0);
    let p = mix(vec4<f32>(c.bg, k.wz), vec4<f32>(c.gb, k.xy), step(c.b, c.g));
    let q = mix(vec4<f32>(p.xyw, c.r), vec4<f32>(c.r, p.yzx), step(p.x, c.r));
    let d = q.x - min(q.w, q.y);
    return vec3<f32>(abs(q.z + (q.w - q.y) / (6.0 * d + e)), d / (q.x + e), q.x);
}
",
    ),
    (
        "sg_hsv_to_rgb",
        &[],
        "// Unity_ColorspaceConversion_HSV_RGB.
fn sg_hsv_to_rgb(c: vec3<f32>) -> vec3<f32> {
    let k = vec4<f32>(1.0, 2.0 / 3.0, 1.0 / 3.0, 3.0);
    let p = abs(fract(c.xxx + k.xyz) * 6.0 - k.www);
    return c.z * mix(k.xxx, saturate(p - k.xxx), c.y);
}
",
    ),
    (
        "sg_hue",
        &["sg_rgb_to_hsv", "sg_hsv_to_rgb"],
        "// Unity_Hue_Degrees / Unity_Hue_Normalized with the offset already in turns.
fn sg_hue(c: vec3<f32>, offset: f32) -> vec3<f32> {
    var hsv = sg_rgb_to_hsv(c, 1e-4);
    let hue = hsv.x + offset;
    hsv.x = select(select(hue, hue - 1.0, hue > 1.0), hue + 1.0, hue < 0.0);
    return sg_hsv_to_rgb(hsv);
}
",
    ),
    (
        "sg_screen_position",
        &[],
        "// Clip position to URP's positionNDC: xy in [0, w] with y down (uv origin top-left), z, w.
fn sg_screen_position(c: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(0.5 * (c.x + c.w), 0.5 * (c.w - c.y), c.z, c.w);
}
",
    ),
    (
        "sg_view_to_world_position",
        &["sg_mat3"],
        "// A view-space position in world space (the view matrix is rigid: R^T (p - t)).
fn sg_view_to_world_position(p: vec3<f32>) -> vec3<f32> {
    let v = globals::frame.view;
    return transpose(sg_mat3(v)) * (p - v[3].xyz);
}
",
    ),
];

/// The source of a helper.
pub fn helper(
    name: &str,
) -> Option<&'static (&'static str, &'static [&'static str], &'static str)> {
    HELPERS.iter().find(|(n, _, _)| *n == name)
}
