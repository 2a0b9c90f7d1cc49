//! WGSL helper functions that node code calls (`sg_*`), emitted once per pass when used.
//! Each is a line-for-line WGSL translation of the Unity Shader Graph function named in its
//! comment.

/// (name, other helpers it calls, WGSL source).
pub const HELPERS: &[(&str, &[&str], &str)] = &[
    (
        "sg_gradient",
        &[],
        "// Unity's Gradient struct (type, colorsLength, alphasLength, colors, alphas).
struct sg_gradient {
    mode: f32,
    colors_length: i32,
    alphas_length: i32,
    colors: array<vec4<f32>, 8>,
    alphas: array<vec2<f32>, 8>,
}
",
    ),
    (
        "sg_sample_gradient",
        &["sg_gradient"],
        "// Unity_SampleGradientV1 (linear keys): a fixed count of 7 steps, each applied only
// below the key count (select, not a branch on the constant), HLSL's lerp as a + w (b - a).
fn sg_sample_gradient(g: sg_gradient, time: f32) -> vec4<f32> {
    var colors = g.colors;
    var alphas = g.alphas;
    var color = colors[0].rgb;
    var alpha = alphas[0].x;
    for (var c = 1; c < 8; c++) {
        let cp = saturate((time - colors[c - 1].w) / (colors[c].w - colors[c - 1].w));
        let cw = cp + g.mode * (step(0.01, cp) - cp);
        color = select(color, color + cw * (colors[c].rgb - color), c < g.colors_length);
        let ap = saturate((time - alphas[c - 1].y) / (alphas[c].y - alphas[c - 1].y));
        let aw = ap + g.mode * (step(0.01, ap) - ap);
        alpha = select(alpha, alpha + aw * (alphas[c].x - alpha), c < g.alphas_length);
    }
    return vec4<f32>(color, alpha);
}
",
    ),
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
    (
        "sg_unpack_normal_rg",
        &[],
        "// Core RP's UnpackNormalmapRGorAG for a texture stored as it is (no DXT5nm alpha to fold in):
// x and y from rg, z rebuilt.
fn sg_unpack_normal_rg(packed: vec4<f32>) -> vec3<f32> {
    let xy = packed.xy * 2.0 - 1.0;
    return vec3<f32>(xy, max(1.0e-16, sqrt(1.0 - saturate(dot(xy, xy)))));
}
",
    ),
    (
        "sg_parallax_occlusion_mapping",
        &[],
        "// Core RP's ParallaxOcclusionMapping (PerPixelDisplacement.hlsl) with its secant refinement,
// for the Parallax Occlusion Mapping node: (UV offset, height found). `channel` masks the
// heightmap channel. The linear search runs at most 256 steps and stops at `steps` or at the
// first height above the ray: its exit depends on the sampled heights, never on a uniform alone.
fn sg_parallax_occlusion_mapping(height_map: texture_2d<f32>, height_sampler: sampler, channel: vec4<f32>, uv: vec2<f32>, lod: f32, lod_threshold: f32, steps: i32, view_uv: vec3<f32>) -> vec3<f32> {
    let step_size = 1.0 / f32(steps);
    let max_offset = view_uv.xy / -view_uv.z;
    let per_step = step_size * max_offset;
    var offset_current = vec2<f32>(0.0);
    var prev_height = dot(textureSampleLevel(height_map, height_sampler, uv + offset_current, lod), channel);
    offset_current += per_step;
    var curr_height = dot(textureSampleLevel(height_map, height_sampler, uv + offset_current, lod), channel);
    var ray_height = 1.0 - step_size;
    for (var i = 0; i < 256; i++) {
        if (i >= steps) | (curr_height > ray_height) {
            break;
        }
        prev_height = curr_height;
        ray_height -= step_size;
        offset_current += per_step;
        curr_height = dot(textureSampleLevel(height_map, height_sampler, uv + offset_current, lod), channel);
    }
    var pt0 = ray_height + step_size;
    var pt1 = ray_height;
    var delta0 = pt0 - prev_height;
    var delta1 = pt1 - curr_height;
    var offset = vec2<f32>(0.0);
    for (var k = 0; k < 3; k++) {
        let intersection = (pt0 * delta1 - pt1 * delta0) / (delta1 - delta0);
        offset = (1.0 - intersection) * per_step * f32(steps);
        curr_height = dot(textureSampleLevel(height_map, height_sampler, uv + offset, lod), channel);
        let delta = intersection - curr_height;
        if abs(delta) <= 0.01 {
            break;
        }
        if delta < 0.0 {
            delta1 = delta;
            pt1 = intersection;
        } else {
            delta0 = delta;
            pt0 = intersection;
        }
    }
    offset *= 1.0 - saturate(lod - lod_threshold);
    return vec3<f32>(offset, curr_height);
}
",
    ),
    (
        "sg_hash_tchou_2_1",
        &[],
        "// Core RP Hashes.hlsl: Hash_Tchou_2_1_uint and _float (u32 arithmetic wraps, as HLSL's).
fn sg_hash_tchou_2_1(p: vec2<f32>) -> f32 {
    var v = vec2<u32>(vec2<i32>(round(p)));
    v.y = v.y ^ 1103515245u;
    v.x = v.x + v.y;
    v.x = v.x * v.y;
    v.x = v.x ^ (v.x >> 5u);
    v.x = v.x * 0x27d4eb2du;
    return f32(v.x >> 8u) * (1.0 / 16777215.0);
}
",
    ),
    (
        "sg_hash_tchou_2_2",
        &[],
        "// Core RP Hashes.hlsl: Hash_Tchou_2_2_uint and _float.
fn sg_hash_tchou_2_2(p: vec2<f32>) -> vec2<f32> {
    var v = vec2<u32>(vec2<i32>(round(p)));
    v.y = v.y ^ 1103515245u;
    v.x = v.x + v.y;
    v.x = v.x * v.y;
    v.x = v.x ^ (v.x >> 5u);
    v.x = v.x * 0x27d4eb2du;
    v.y = v.y ^ (v.x << 3u);
    return vec2<f32>(v >> vec2<u32>(8u)) * (1.0 / 16777215.0);
}
",
    ),
    (
        "sg_hash_legacy_sine_2_1",
        &[],
        "// Core RP Hashes.hlsl: Hash_LegacySine_2_1_float (desktop: the angle is not wrapped).
fn sg_hash_legacy_sine_2_1(p: vec2<f32>) -> f32 {
    return fract(sin(dot(p, vec2<f32>(12.9898, 78.233))) * 43758.5453);
}
",
    ),
    (
        "sg_hash_legacy_sine_2_2",
        &[],
        "// Core RP Hashes.hlsl: Hash_LegacySine_2_2_float: frac(sin(mul(p, float2x2(15.27, 47.63,
// 99.41, 89.98)))); HLSL's rows are WGSL's columns here because mul(v, M) = transpose(M) v.
fn sg_hash_legacy_sine_2_2(p: vec2<f32>) -> vec2<f32> {
    let a = vec2<f32>(p.x * 15.27 + p.y * 99.41, p.x * 47.63 + p.y * 89.98);
    return fract(sin(a));
}
",
    ),
    (
        "sg_hash_legacy_mod_2_1",
        &[],
        "// Core RP Hashes.hlsl: Hash_LegacyMod_2_1_float (the mod-289 permutation).
fn sg_hash_legacy_mod_2_1(p: vec2<f32>) -> f32 {
    let i = p % vec2<f32>(289.0);
    var x = (34.0 * i.x + 1.0) * i.x % 289.0 + i.y;
    x = (34.0 * x + 1.0) * x % 289.0;
    return fract(x / 41.0) * 2.0 - 1.0;
}
",
    ),
];

/// The WGSL of a noise node's function (`gradient`, `simple` or `voronoi`) for one hash helper,
/// from one template per node so the hash types share their code.
pub fn noise_helper_source(kind: &str, hash: &str) -> String {
    match kind {
        "gradient" => format!(
            "// Unity_GradientNoise_Dir and Unity_GradientNoise with {hash}.
fn sg_gradient_noise_dir_{hash}(p: vec2<f32>) -> vec2<f32> {{
    let x = sg_{hash}(p);
    return normalize(vec2<f32>(x - floor(x + 0.5), abs(x) - 0.5));
}}

fn sg_gradient_noise_{hash}(uv: vec2<f32>, scale: f32) -> f32 {{
    let p = uv * scale;
    let ip = floor(p);
    var fp = fract(p);
    let d00 = dot(sg_gradient_noise_dir_{hash}(ip), fp);
    let d01 = dot(sg_gradient_noise_dir_{hash}(ip + vec2<f32>(0.0, 1.0)), fp - vec2<f32>(0.0, 1.0));
    let d10 = dot(sg_gradient_noise_dir_{hash}(ip + vec2<f32>(1.0, 0.0)), fp - vec2<f32>(1.0, 0.0));
    let d11 = dot(sg_gradient_noise_dir_{hash}(ip + vec2<f32>(1.0, 1.0)), fp - vec2<f32>(1.0, 1.0));
    fp = fp * fp * fp * (fp * (fp * 6.0 - 15.0) + 10.0);
    // HLSL lerp(a, b, t) = a + t (b - a).
    let a = d00 + fp.y * (d01 - d00);
    let b = d10 + fp.y * (d11 - d10);
    return a + fp.x * (b - a) + 0.5;
}}
"
        ),
        "simple" => format!(
            "// Unity_SimpleNoise_ValueNoise and Unity_SimpleNoise with {hash}.
fn sg_value_noise_{hash}(uv: vec2<f32>) -> f32 {{
    let i = floor(uv);
    var f = fract(uv);
    f = f * f * (3.0 - 2.0 * f);
    let r0 = sg_{hash}(i);
    let r1 = sg_{hash}(i + vec2<f32>(1.0, 0.0));
    let r2 = sg_{hash}(i + vec2<f32>(0.0, 1.0));
    let r3 = sg_{hash}(i + vec2<f32>(1.0, 1.0));
    let bottom = r0 + f.x * (r1 - r0);
    let top = r2 + f.x * (r3 - r2);
    return bottom + f.y * (top - bottom);
}}

fn sg_simple_noise_{hash}(uv: vec2<f32>, scale: f32) -> f32 {{
    // Octaves at frequencies pow(2, i) = 1, 2, 4 with amplitudes pow(0.5, 3 - i).
    return sg_value_noise_{hash}(uv * (scale / 1.0)) * 0.125
        + sg_value_noise_{hash}(uv * (scale / 2.0)) * 0.25
        + sg_value_noise_{hash}(uv * (scale / 4.0)) * 0.5;
}}
"
        ),
        _ => format!(
            "// Unity_Voronoi_RandomVector and Unity_Voronoi with {hash}: (Out, Cells).
fn sg_voronoi_{hash}(uv: vec2<f32>, angle_offset: f32, cell_density: f32) -> vec2<f32> {{
    let g = floor(uv * cell_density);
    let f = fract(uv * cell_density);
    var res = vec3<f32>(8.0, 0.0, 0.0);
    for (var y = -1; y <= 1; y++) {{
        for (var x = -1; x <= 1; x++) {{
            let lattice = vec2<f32>(f32(x), f32(y));
            let h = sg_{hash}(lattice + g);
            let offset = vec2<f32>(sin(h.y * angle_offset), cos(h.x * angle_offset)) * 0.5 + 0.5;
            let d = distance(lattice + offset, f);
            if (d < res.x) {{
                res = vec3<f32>(d, offset.x, offset.y);
            }}
        }}
    }}
    return res.xy;
}}
"
        ),
    }
}

/// The hash functions each noise node can use, by the node's `hash_type` setting: (hash type,
/// helper).
pub const NOISE_HASHES: &[(&str, &[(&str, &str)])] = &[
    (
        "gradient",
        &[
            ("Deterministic", "hash_tchou_2_1"),
            ("LegacyMod", "hash_legacy_mod_2_1"),
        ],
    ),
    (
        "simple",
        &[
            ("Deterministic", "hash_tchou_2_1"),
            ("LegacySine", "hash_legacy_sine_2_1"),
        ],
    ),
    (
        "voronoi",
        &[
            ("Deterministic", "hash_tchou_2_2"),
            ("LegacySine", "hash_legacy_sine_2_2"),
        ],
    ),
];

type Helper = (&'static str, &'static [&'static str], &'static str);

/// Every helper: [`HELPERS`] and the noise functions for each hash type.
pub fn all() -> &'static [Helper] {
    static ALL: std::sync::OnceLock<Vec<Helper>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        let mut all: Vec<Helper> = HELPERS.to_vec();
        let prefix = |kind: &str| match kind {
            "gradient" => "sg_gradient_noise_",
            "simple" => "sg_simple_noise_",
            _ => "sg_voronoi_",
        };
        for (kind, hashes) in NOISE_HASHES {
            for (_, hash) in *hashes {
                // Built once per process; the strings live as long as the helper table.
                let name: &'static str =
                    Box::leak(format!("{}{hash}", prefix(kind)).into_boxed_str());
                let dep: &'static str = Box::leak(format!("sg_{hash}").into_boxed_str());
                let deps: &'static [&'static str] = Box::leak(vec![dep].into_boxed_slice());
                let src: &'static str = Box::leak(noise_helper_source(kind, hash).into_boxed_str());
                all.push((name, deps, src));
            }
        }
        all
    })
}

/// The source of a helper.
pub fn helper(name: &str) -> Option<&'static Helper> {
    all().iter().find(|(n, _, _)| *n == name)
}
