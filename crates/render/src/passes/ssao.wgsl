// URP's Screen Space Ambient Occlusion (SSAO.hlsl, the Alchemy obscurance estimator) from the
// DepthNormals prepass, then its blur. Penumbra's own code: the formula is URP's public one.
//
// Pass "ssao": per pixel of the AO target, the obscurance of sample_count points in the normal's
// hemisphere within `radius`, each reprojected onto the depth buffer:
//   ao = (radius / N) * sum range * max(dot(v, n) - BETA * eye_depth, 0) / (dot(v, v) + EPSILON)
//   ao = pow(ao * intensity, CONTRAST)
// with v the vector from the pixel's view position to the surface seen at the sample, and
// range = smoothstep(0, 1, radius / |depth difference|) (Penumbra's addition, below).
// Passes "blur_horizontal" / "blur_vertical": a separable 9-tap Gaussian, bilateral (taps
// across a normal edge weighted down by URP's CompareNormal) unless `bilateral` is false; the
// vertical pass writes URP's final 1 - ao and the direct-light factor lerp(1, 1 - ao, strength).

struct SsaoUniforms {
    // World to view, the camera projection and its inverse (reversed Z).
    view: mat4x4<f32>,
    projection: mat4x4<f32>,
    inverse_projection: mat4x4<f32>,
    // intensity, radius, falloff distance, direct lighting strength
    params: vec4<f32>,
    // full-resolution width, height; AO target width, height
    size: vec4<f32>,
}

@group(0) @binding(0) var<uniform> u: SsaoUniforms;
@group(0) @binding(1) var depth_texture: texture_depth_2d;
@group(0) @binding(2) var normals_texture: texture_2d<f32>;
@group(0) @binding(3) var source: texture_2d<f32>;

override sample_count: u32 = 8u;
override bilateral: bool = true;

// URP's constants (SSAO.hlsl): contrast, the depth-scaled bias, and the divide guard.
const CONTRAST: f32 = 0.6;
const BETA: f32 = 0.002;
const EPSILON: f32 = 0.0001;
const TAU: f32 = 6.2831853;

@vertex fn vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// The full-resolution texel under normalized screen position uv.
fn full_texel(uv: vec2<f32>) -> vec2<i32> {
    let size = vec2<i32>(u.size.xy);
    return clamp(vec2<i32>(floor(uv * u.size.xy)), vec2<i32>(0), size - 1);
}

// The view-space position of a full-resolution texel's centre at raw depth d.
fn view_position(texel: vec2<i32>, d: f32) -> vec3<f32> {
    let uv = (vec2<f32>(texel) + 0.5) / u.size.xy;
    let clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, d, 1.0);
    let v = u.inverse_projection * clip;
    return v.xyz / v.w;
}

// A hash of three integers to [0, 1) (PCG), the per-pixel noise URP takes from interleaved
// gradient noise: fixed per pixel, so a still frame is stable.
fn random(a: u32, b: u32, c: u32) -> f32 {
    var x = a * 747796405u + b * 2891336453u + c * 277803737u + 1u;
    x = ((x >> ((x >> 28u) + 4u)) ^ x) * 277803737u;
    x = (x >> 22u) ^ x;
    return f32(x >> 8u) / 16777216.0;
}

// A uniform direction on the unit sphere (URP's PickSamplePoint, before its radius scale).
fn sample_direction(pixel: vec2<u32>, s: u32) -> vec3<f32> {
    let z = random(pixel.x, pixel.y, 2u * s) * 2.0 - 1.0;
    let theta = random(pixel.x, pixel.y, 2u * s + 1u) * TAU;
    let r = sqrt(max(1.0 - z * z, 0.0));
    return vec3<f32>(r * cos(theta), r * sin(theta), z);
}

@fragment fn ssao(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = full_texel(p.xy / u.size.zw);
    let depth = textureLoad(depth_texture, texel, 0);
    let normal_sample = textureLoad(normals_texture, texel, 0);
    // Nothing drawn here (the far plane, no normal): no occlusion.
    if (normal_sample.w < 0.5 || depth <= 0.0) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let intensity = u.params.x;
    let radius = u.params.y;
    let position = view_position(texel, depth);
    let eye_depth = -position.z;
    if (eye_depth > u.params.z) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let normal = normalize((u.view * vec4<f32>(normal_sample.xyz, 0.0)).xyz);
    let n = f32(sample_count);
    var ao = 0.0;
    for (var s = 0u; s < sample_count; s++) {
        // Spread over the radius: sqrt((s + 1) / N) of it, as URP's.
        var offset = sample_direction(vec2<u32>(p.xy), s) * sqrt((f32(s) + 1.0) / n) * radius;
        // faceforward: into the normal's hemisphere.
        if (dot(offset, normal) < 0.0) {
            offset = -offset;
        }
        let clip = u.projection * vec4<f32>(position + offset, 1.0);
        let ndc = clip.xy / clip.w;
        let uv = clamp(vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5), vec2<f32>(0.0), vec2<f32>(1.0));
        let sample_texel = full_texel(uv);
        let seen = view_position(sample_texel, textureLoad(depth_texture, sample_texel, 0));
        let v = seen - position;
        let a1 = max(dot(v, normal) - BETA * eye_depth, 0.0);
        let a2 = dot(v, v) + EPSILON;
        // Penumbra's range check (not URP's): a surface far in front of the pixel (an object
        // well before a wall) occludes less the further beyond the radius it is, so it casts
        // no dark halo on the background behind it.
        let range = smoothstep(0.0, 1.0, radius / max(abs(seen.z - position.z), 1e-4));
        ao += a1 / a2 * range;
    }
    ao *= radius;
    let x = ao * intensity / n;
    // pow(0, c) is undefined in WGSL; no obscurance is no occlusion.
    let occlusion = select(0.0, pow(x, CONTRAST), x > 0.0);
    return vec4<f32>(occlusion, 0.0, 0.0, 1.0);
}

// Gaussian weights for offsets 0..4 (sigma 2, normalized over -4..4).
const WEIGHTS: array<f32, 5> = array<f32, 5>(0.20416, 0.18017, 0.12383, 0.06628, 0.02763);

// The world normal (w: drawn) at an AO texel.
fn normal_at(texel: vec2<i32>) -> vec4<f32> {
    let uv = (vec2<f32>(texel) + 0.5) / u.size.zw;
    return textureLoad(normals_texture, full_texel(uv), 0);
}

fn blur(p: vec4<f32>, direction: vec2<i32>) -> f32 {
    let texel = vec2<i32>(p.xy);
    let last = vec2<i32>(u.size.zw) - 1;
    let n0 = normal_at(texel);
    var sum = 0.0;
    var total = 0.0;
    for (var i = -4; i <= 4; i++) {
        let t = clamp(texel + direction * i, vec2<i32>(0), last);
        var w = WEIGHTS[abs(i)];
        if (bilateral) {
            // URP's CompareNormal: smoothstep(kGeometryCoeff = 0.8, 1, dot(n0, n)).
            let n = normal_at(t);
            w *= smoothstep(0.8, 1.0, dot(n0.xyz, n.xyz)) * n.w;
        }
        sum += textureLoad(source, t, 0).r * w;
        total += w;
    }
    return select(0.0, sum / total, total > 0.0);
}

@fragment fn blur_horizontal(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(blur(p, vec2<i32>(1, 0)), 0.0, 0.0, 1.0);
}

// URP's final pass: the visibility 1 - ao the lit shaders read, and the direct factor.
@fragment fn blur_vertical(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let visibility = clamp(1.0 - blur(p, vec2<i32>(0, 1)), 0.0, 1.0);
    return vec4<f32>(visibility, mix(1.0, visibility, u.params.w), 0.0, 1.0);
}

// URP's Low blur quality, KawaseBlurFilter at iteration 0: four bilinear taps half a texel off
// the pixel centre diagonally, each the mean of a 2 x 2 block, so together the 3 x 3 tent
// [1 2 1] x [1 2 1] / 16 (computed here with loads, clamped to the edge as URP's clamped
// bilinear taps are). One pass: it writes the final visibility and direct factor.
@fragment fn kawase(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = vec2<i32>(p.xy);
    let last = vec2<i32>(u.size.zw) - 1;
    var sum = 0.0;
    for (var y = -1; y <= 1; y++) {
        for (var x = -1; x <= 1; x++) {
            let t = clamp(texel + vec2<i32>(x, y), vec2<i32>(0), last);
            let w = f32((2 - abs(x)) * (2 - abs(y)));
            sum += textureLoad(source, t, 0).r * w;
        }
    }
    let visibility = clamp(1.0 - sum / 16.0, 0.0, 1.0);
    return vec4<f32>(visibility, mix(1.0, visibility, u.params.w), 0.0, 1.0);
}
