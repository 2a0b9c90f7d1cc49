#define_import_path penumbra::shadows

// Main-light (directional) cascaded shadows, after URP's Shadows.hlsl and Core RP's
// ShadowSamplingTent.hlsl. The renderer fills the shadow fields of `frame` (see globals.wgsl).
//
// Conventions:
// - Shadow coordinates: xy = shadow-map uv (v down, as wgpu), z = receiver depth in the shadow
//   map's reversed-Z range (1 at the light's near plane, 0 at its far plane), w = cascade index.
// - The shadow map is reversed Z and `main_light_shadow_sampler` compares with GreaterEqual: a tap
//   returns 1 (lit) when the receiver depth we pass is >= the stored occluder depth, i.e. the
//   receiver is at least as near to the light as the nearest caster.
// - Only textureSampleCompareLevel is used: it needs no derivatives, so every function here is
//   safe in non-uniform control flow.
//
// Defines: _MAIN_LIGHT_SHADOWS (one cascade), _MAIN_LIGHT_SHADOWS_CASCADE (cascade selection),
// MAIN_LIGHT_CASCADE_BLEND (the pipeline's define when the scene blends neighbouring cascades:
// the blend band), _SHADOWS_SOFT (filtered sampling; quality from the pipeline define
// SOFT_SHADOW_QUALITY_LOW, _MEDIUM or _HIGH, medium when none).

#import penumbra::globals::{frame, object, main_light_shadow_map, main_light_shadow_sampler}

/// Number of cascades the renderer filled, 0 when the main light casts no shadows.
fn main_light_cascade_count() -> u32 {
    return u32(clamp(frame.shadow_params.z, 0.0, 4.0));
}

/// A world position in the main light's space (its rotation only). Cascade selection, blending
/// and every cascade's shadow coordinate start from this one rotation: what differs between
/// cascades is a scale and an offset (frame.cascade_scale / cascade_offset).
fn world_to_light_space(position_ws: vec3<f32>) -> vec3<f32> {
    return (frame.world_to_light * vec4<f32>(position_ws, 0.0)).xyz;
}

/// compute_cascade_index for a point already in light space (world_to_light_space).
fn cascade_index_light_space(position_ls: vec3<f32>) -> u32 {
    let count = main_light_cascade_count();
    var index = count;
    // A fixed trip count, last cascade to first so the first containing sphere wins, and
    // select() instead of a loop bound or branch on the uniform count (see sample_shadowmap).
    for (var k = 0u; k < 4u; k++) {
        let i = 3u - k;
        let sphere = frame.cascade_spheres[i];
        let from_center = position_ls - sphere.xyz;
        index = select(index, i, i < count & dot(from_center, from_center) < sphere.w);
    }
    return index;
}

/// URP ComputeCascadeIndex: the first cascade whose culling sphere contains the point
/// (frame.cascade_spheres, in light space: xyz centre, w radius squared);
/// main_light_cascade_count() when the point lies outside all of them.
fn compute_cascade_index(position_ws: vec3<f32>) -> u32 {
    return cascade_index_light_space(world_to_light_space(position_ws));
}

/// The cascade a receiver uses: compute_cascade_index with _MAIN_LIGHT_SHADOWS_CASCADE, else 0
/// (one shadow map covers the shadow distance, as URP without cascades).
fn main_light_cascade_index(position_ws: vec3<f32>) -> u32 {
#ifdef _MAIN_LIGHT_SHADOWS_CASCADE
    return compute_cascade_index(position_ws);
#else
    return 0u;
#endif
}

/// shadow_coord_for_cascade for a point already in light space: one multiply-add.
fn shadow_coord_light_space(position_ls: vec3<f32>, cascade: u32) -> vec4<f32> {
    let c = min(cascade, 3u);
    let coord = position_ls * frame.cascade_scale[c].xyz + frame.cascade_offset[c].xyz;
    let outside = vec4<f32>(-1.0, -1.0, 0.0, f32(cascade));
    return select(outside, vec4<f32>(coord, f32(cascade)), cascade < main_light_cascade_count());
}

/// The shadow coordinate of a point in a given cascade (world to shadow-map texture space, the
/// cascade index in w). A cascade the renderer did not fill gives a coordinate outside the map
/// (attenuation 1), as URP's out-of-range cascade does. Directional lights only: the
/// projections are orthographic, so there is no division by w.
fn shadow_coord_for_cascade(position_ws: vec3<f32>, cascade: u32) -> vec4<f32> {
    return shadow_coord_light_space(world_to_light_space(position_ws), cascade);
}

/// URP TransformWorldToShadowCoord: the receiver's shadow coordinate in the cascade
/// main_light_cascade_index picks (w = cascade index).
fn transform_world_to_shadow_coord(position_ws: vec3<f32>) -> vec4<f32> {
    let position_ls = world_to_light_space(position_ws);
#ifdef _MAIN_LIGHT_SHADOWS_CASCADE
    let cascade = cascade_index_light_space(position_ls);
#else
    let cascade = 0u;
#endif
    return shadow_coord_light_space(position_ls, cascade);
}

/// main_light_cascade_blend for a point already in light space.
fn cascade_blend_light_space(position_ls: vec3<f32>, cascade: u32) -> f32 {
#ifdef _MAIN_LIGHT_SHADOWS_CASCADE
#ifdef MAIN_LIGHT_CASCADE_BLEND
    // Written without branches on uniform values alone: lavapipe specializes a shader on the
    // uniforms its control flow depends on and recompiles it on every draw (docs/benchmarks.md).
    let band = frame.shadow_fade.z;
    let next = min(cascade + 1u, 3u);
    let next_sphere = frame.cascade_spheres[next];
    let from_next = position_ls - next_sphere.xyz;
    let usable = band > 0.0 & cascade + 1u < main_light_cascade_count() & dot(from_next, from_next) < next_sphere.w;
    let sphere = frame.cascade_spheres[min(cascade, 3u)];
    let from_center = position_ls - sphere.xyz;
    let relative = sqrt(dot(from_center, from_center) / max(sphere.w, 1e-12));
    let t = saturate((relative - (1.0 - band)) / max(band, 1e-6));
    return select(0.0, smoothstep(0.0, 1.0, t), usable);
#else
    return 0.0;
#endif
#else
    return 0.0;
#endif
}

/// Weight of cascade `cascade + 1` in the blend band of `cascade` (0 = use `cascade` only).
/// The band is the outer frame.shadow_fade.z fraction of the cascade sphere's radius: with
/// r = radius and d = distance to the centre, t = saturate((d / r - (1 - band)) / band) and the
/// weight is smoothstep(0, 1, t). Zero without _MAIN_LIGHT_SHADOWS_CASCADE or
/// MAIN_LIGHT_CASCADE_BLEND, when band <= 0, for the last cascade, and where the next cascade's
/// sphere does not contain the point.
fn main_light_cascade_blend(position_ws: vec3<f32>, cascade: u32) -> f32 {
    return cascade_blend_light_space(world_to_light_space(position_ws), cascade);
}

/// One hardware comparison tap (bilinear 2x2 PCF with the linear comparison sampler).
fn sample_shadow_compare(uv: vec2<f32>, cascade: u32, depth: f32) -> f32 {
    return textureSampleCompareLevel(main_light_shadow_map, main_light_shadow_sampler, uv, cascade, depth);
}

/// URP's _MainLightShadowmapSize: (1 / width, 1 / height, width, height) of the shadow map.
fn main_light_shadowmap_size() -> vec4<f32> {
    let texel = frame.shadow_params.w;
    let resolution = frame.shadow_fade.w;
    return vec4<f32>(texel, texel, resolution, resolution);
}

/// Hard shadows: one hardware 2x2 PCF tap.
fn sample_shadowmap_hard(shadow_coord: vec4<f32>) -> f32 {
    return sample_shadow_compare(shadow_coord.xy, u32(shadow_coord.w), shadow_coord.z);
}

/// URP SampleShadowmapFilteredLowQuality: four hardware taps at (+-0.5, +-0.5) texels, averaged.
fn sample_shadowmap_filtered_low(shadow_coord: vec4<f32>) -> f32 {
    let h = 0.5 * main_light_shadowmap_size().xy;
    let cascade = u32(shadow_coord.w);
    let uv = shadow_coord.xy;
    let z = shadow_coord.z;
    let sum = sample_shadow_compare(uv + vec2<f32>(-h.x, -h.y), cascade, z)
        + sample_shadow_compare(uv + vec2<f32>(h.x, -h.y), cascade, z)
        + sample_shadow_compare(uv + vec2<f32>(-h.x, h.y), cascade, z)
        + sample_shadow_compare(uv + vec2<f32>(h.x, h.y), cascade, z);
    return sum * 0.25;
}

/// Area of a 45-degree isosceles right triangle of the given height above its first texel
/// (Core RP SampleShadow_GetTriangleTexelArea).
fn shadow_triangle_texel_area(triangle_height: f32) -> f32 {
    return triangle_height - 0.5;
}

/// Areas of a 1.5-texel-high, 3-texel-wide tent over 4 texels (x, y, z, w), the tent centre
/// `offset` texels (-0.5..0.5) from the middle; `area_uncut` leaves the inner two uncut by the
/// other slope (Core RP SampleShadow_GetTexelAreas_Tent_3x3).
struct ShadowTentAreas {
    area: vec4<f32>,
    area_uncut: vec4<f32>,
}

/// Core RP SampleShadow_GetTexelAreas_Tent_3x3.
fn shadow_tent_texel_areas_3x3(offset: f32) -> ShadowTentAreas {
    var r: ShadowTentAreas;
    let offset01_squared_halved = (offset + 0.5) * (offset + 0.5) * 0.5;
    r.area.x = offset01_squared_halved - offset;
    r.area_uncut.x = r.area.x;
    r.area.w = offset01_squared_halved;
    r.area_uncut.w = r.area.w;
    r.area_uncut.y = shadow_triangle_texel_area(1.5 - offset);
    let clamped_left = min(offset, 0.0);
    r.area.y = r.area_uncut.y - clamped_left * clamped_left;
    r.area_uncut.z = shadow_triangle_texel_area(1.5 + offset);
    let clamped_right = max(offset, 0.0);
    r.area.z = r.area_uncut.z - clamped_right * clamped_right;
    return r;
}

/// Weights of the 6 texels under a 2.5-texel-high, 5-texel-wide tent: texels 0-2 in `a`, 3-5 in
/// `b`; they sum to 1 (1 / 0.16 is the tent's area).
struct ShadowTentWeights5x5 {
    a: vec3<f32>,
    b: vec3<f32>,
}

/// Core RP SampleShadow_GetTexelWeights_Tent_5x5: the 3-texel tent raised by one texel.
fn shadow_tent_texel_weights_5x5(offset: f32) -> ShadowTentWeights5x5 {
    let t = shadow_tent_texel_areas_3x3(offset);
    var w: ShadowTentWeights5x5;
    w.a = 0.16 * vec3<f32>(t.area.x, t.area_uncut.y, t.area.y + 1.0);
    w.b = 0.16 * vec3<f32>(t.area.z + 1.0, t.area_uncut.z, t.area.w);
    return w;
}

/// Weights of the 8 texels under a 3.5-texel-high, 7-texel-wide tent: texels 0-3 in `a`, 4-7
/// in `b`; they sum to 1 (1 / 0.081632 is the tent's area).
struct ShadowTentWeights7x7 {
    a: vec4<f32>,
    b: vec4<f32>,
}

/// Core RP SampleShadow_GetTexelWeights_Tent_7x7: the 3-texel tent raised by two texels.
fn shadow_tent_texel_weights_7x7(offset: f32) -> ShadowTentWeights7x7 {
    let t = shadow_tent_texel_areas_3x3(offset);
    var w: ShadowTentWeights7x7;
    w.a = 0.081632 * vec4<f32>(t.area.x, t.area_uncut.y, t.area_uncut.y + 1.0, t.area.y + 2.0);
    w.b = 0.081632 * vec4<f32>(t.area.z + 2.0, t.area_uncut.z + 1.0, t.area_uncut.z, t.area.w);
    return w;
}

/// URP medium soft shadows: a 5x5 texel tent filter from 9 bilinear comparison taps
/// (Core RP SampleShadow_ComputeSamples_Tent_5x5). Each tap covers 2x2 texels; it is moved
/// inside them so bilinear filtering reproduces the two texels' tent weights, and weighted by
/// their sum.
fn sample_shadowmap_filtered_medium(shadow_coord: vec4<f32>) -> f32 {
    let size = main_light_shadowmap_size();
    let tent_center = shadow_coord.xy * size.zw;
    let fetch_center = floor(tent_center + 0.5);
    let offset = tent_center - fetch_center;
    let wu = shadow_tent_texel_weights_5x5(offset.x);
    let wv = shadow_tent_texel_weights_5x5(offset.y);
    let weights_u = vec3<f32>(wu.a.x, wu.a.z, wu.b.y) + vec3<f32>(wu.a.y, wu.b.x, wu.b.z);
    let weights_v = vec3<f32>(wv.a.x, wv.a.z, wv.b.y) + vec3<f32>(wv.a.y, wv.b.x, wv.b.z);
    let offsets_u = (vec3<f32>(wu.a.y, wu.b.x, wu.b.z) / weights_u + vec3<f32>(-2.5, -0.5, 1.5)) * size.x;
    let offsets_v = (vec3<f32>(wv.a.y, wv.b.x, wv.b.z) / weights_v + vec3<f32>(-2.5, -0.5, 1.5)) * size.y;
    let origin = fetch_center * size.xy;
    let cascade = u32(shadow_coord.w);
    var sum = 0.0;
    for (var j = 0u; j < 3u; j++) {
        for (var i = 0u; i < 3u; i++) {
            let uv = origin + vec2<f32>(offsets_u[i], offsets_v[j]);
            sum += weights_u[i] * weights_v[j] * sample_shadow_compare(uv, cascade, shadow_coord.z);
        }
    }
    return sum;
}

/// URP high soft shadows: a 7x7 texel tent filter from 16 bilinear comparison taps
/// (Core RP SampleShadow_ComputeSamples_Tent_7x7).
fn sample_shadowmap_filtered_high(shadow_coord: vec4<f32>) -> f32 {
    let size = main_light_shadowmap_size();
    let tent_center = shadow_coord.xy * size.zw;
    let fetch_center = floor(tent_center + 0.5);
    let offset = tent_center - fetch_center;
    let wu = shadow_tent_texel_weights_7x7(offset.x);
    let wv = shadow_tent_texel_weights_7x7(offset.y);
    let weights_u = vec4<f32>(wu.a.x, wu.a.z, wu.b.x, wu.b.z) + vec4<f32>(wu.a.y, wu.a.w, wu.b.y, wu.b.w);
    let weights_v = vec4<f32>(wv.a.x, wv.a.z, wv.b.x, wv.b.z) + vec4<f32>(wv.a.y, wv.a.w, wv.b.y, wv.b.w);
    let offsets_u = (vec4<f32>(wu.a.y, wu.a.w, wu.b.y, wu.b.w) / weights_u + vec4<f32>(-3.5, -1.5, 0.5, 2.5)) * size.x;
    let offsets_v = (vec4<f32>(wv.a.y, wv.a.w, wv.b.y, wv.b.w) / weights_v + vec4<f32>(-3.5, -1.5, 0.5, 2.5)) * size.y;
    let origin = fetch_center * size.xy;
    let cascade = u32(shadow_coord.w);
    var sum = 0.0;
    for (var j = 0u; j < 4u; j++) {
        for (var i = 0u; i < 4u; i++) {
            let uv = origin + vec2<f32>(offsets_u[i], offsets_v[j]);
            sum += weights_u[i] * weights_v[j] * sample_shadow_compare(uv, cascade, shadow_coord.z);
        }
    }
    return sum;
}

/// Filtered attenuation of one shadow coordinate, before strength: hard, or with _SHADOWS_SOFT
/// the soft quality the pipeline defines from the scene: SOFT_SHADOW_QUALITY_LOW, _MEDIUM or
/// _HIGH (frame.shadow_params.y holds the same level, 1 to 3, for shaders that want the value).
/// The level is a pipeline define rather than a branch on the uniform because lavapipe
/// recompiles shaders whose control flow depends on a uniform alone on every draw.
fn sample_shadowmap(shadow_coord: vec4<f32>) -> f32 {
#ifdef _SHADOWS_SOFT
#ifdef SOFT_SHADOW_QUALITY_HIGH
    return sample_shadowmap_filtered_high(shadow_coord);
#else
#ifdef SOFT_SHADOW_QUALITY_LOW
    return sample_shadowmap_filtered_low(shadow_coord);
#else
    return sample_shadowmap_filtered_medium(shadow_coord);
#endif
#endif
#else
    return sample_shadowmap_hard(shadow_coord);
#endif
}

/// URP MainLightRealtimeShadow: the main light's shadow attenuation (1 lit, 0 shadowed) at a
/// shadow coordinate. 1 when the light casts no shadows (frame.shadow_params.z == 0), when the
/// object does not receive shadows (object.params.x == 0), or when the coordinate lies outside
/// the map ([0, 1] in x, y and z). Otherwise sample_shadowmap, then the shadow strength:
/// mix(1, attenuation, frame.shadow_params.x). No cascade blend and no distance fade: see
/// main_light_shadow.
fn main_light_realtime_shadow(shadow_coord: vec4<f32>) -> f32 {
    // Arithmetic rather than early returns on the uniforms, and `&` rather than `&&`, which
    // naga lowers to an `if` (see sample_shadowmap).
    let c = shadow_coord.xyz;
    let inside = all(c >= vec3<f32>(0.0)) & all(c <= vec3<f32>(1.0));
    let receives = frame.shadow_params.z != 0.0 & object.params.x != 0.0;
    let attenuation = mix(1.0, sample_shadowmap(shadow_coord), frame.shadow_params.x);
    return select(1.0, attenuation, inside & receives);
}

/// URP GetMainLightShadowFade: how far shadows have faded out at this distance from the camera,
/// fade = saturate(distance^2 * frame.shadow_fade.x + frame.shadow_fade.y); 0 = full shadow,
/// 1 = faded out (the renderer sets x, y so the fade ends at the shadow distance).
fn main_light_shadow_fade(position_ws: vec3<f32>) -> f32 {
    let camera_to_pixel = position_ws - frame.camera_position_ws.xyz;
    return saturate(dot(camera_to_pixel, camera_to_pixel) * frame.shadow_fade.x + frame.shadow_fade.y);
}

/// URP MainLightShadow: the complete main-light attenuation at a receiver. The realtime shadow
/// of shadow_coord's cascade, blended towards the next cascade's in the blend band when the
/// scene blends (MAIN_LIGHT_CASCADE_BLEND; main_light_cascade_blend, which needs the world
/// position: that is why the blend lives here and not in the shadow coordinate), then faded out
/// with distance:
/// mix(attenuation, 1, main_light_shadow_fade(position_ws)).
fn main_light_shadow(shadow_coord: vec4<f32>, position_ws: vec3<f32>) -> f32 {
    var attenuation = main_light_realtime_shadow(shadow_coord);
#ifdef MAIN_LIGHT_CASCADE_BLEND
    // Only where the scene blends: a SIMD software rasterizer runs this branch's lookup for
    // every pixel, inside the band or not (docs/benchmarks.md).
    let cascade = u32(shadow_coord.w);
    let position_ls = world_to_light_space(position_ws);
    let blend = cascade_blend_light_space(position_ls, cascade);
    if blend > 0.0 {
        let next = main_light_realtime_shadow(shadow_coord_light_space(position_ls, cascade + 1u));
        attenuation = mix(attenuation, next, blend);
    }
#endif
    return mix(attenuation, 1.0, main_light_shadow_fade(position_ws));
}

/// URP ApplyShadowBias for a shadow caster. `light_direction` points towards the light.
/// frame.shadow_bias.xy hold positive world-unit biases (URP stores them negated and adds), so:
/// the depth bias pushes the caster away from the light (along -L) and the normal bias insets it
/// along -N, scaled by 1 - saturate(dot(L, N)) so surfaces facing the light move least:
///   p = p - L * depth_bias;  p = p - N * (1 - saturate(dot(L, N))) * normal_bias.
fn apply_shadow_bias(position_ws: vec3<f32>, normal_ws: vec3<f32>, light_direction: vec3<f32>) -> vec3<f32> {
    let inv_n_dot_l = 1.0 - saturate(dot(light_direction, normal_ws));
    let scale = inv_n_dot_l * frame.shadow_bias.y;
    var p = position_ws - light_direction * frame.shadow_bias.x;
    p = p - normal_ws * scale;
    return p;
}

/// A shadow caster's clip position (URP ShadowPassVertex's GetShadowPositionHClip): the biased
/// position (apply_shadow_bias with frame.shadow_light_direction) through the cascade's
/// frame.view_projection. When frame.shadow_bias.z == 1 casters in front of the light's near
/// plane are clamped onto it ("pancaking", URP's UNITY_REVERSED_Z branch: z = min(z, w), since
/// reversed Z puts the near plane at z / w = 1), so they still cast shadows.
fn shadow_caster_clip_position(position_ws: vec3<f32>, normal_ws: vec3<f32>) -> vec4<f32> {
    let biased = apply_shadow_bias(position_ws, normal_ws, frame.shadow_light_direction.xyz);
    var clip = frame.view_projection * vec4<f32>(biased, 1.0);
    // mix, not a branch on the uniform (see sample_shadowmap).
    clip.z = mix(clip.z, min(clip.z, clip.w), frame.shadow_bias.z);
    return clip;
}

/// Debug tint of the cascade that covers a point (compute_cascade_index): cascade 0 red,
/// 1 green, 2 blue, 3 yellow, white outside every cascade or without shadows.
fn cascade_debug_color(position_ws: vec3<f32>) -> vec3<f32> {
    let cascade = compute_cascade_index(position_ws);
    // A function-space array: indexing it with a run-time value is portable on every backend.
    var colors = array<vec3<f32>, 4>(
        vec3<f32>(1.0, 0.25, 0.25),
        vec3<f32>(0.25, 1.0, 0.25),
        vec3<f32>(0.25, 0.25, 1.0),
        vec3<f32>(1.0, 1.0, 0.25),
    );
    return select(vec3<f32>(1.0), colors[min(cascade, 3u)], cascade < main_light_cascade_count());
}
