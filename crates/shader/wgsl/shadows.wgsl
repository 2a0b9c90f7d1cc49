#define_import_path penumbra::shadows

// Main-light (directional) cascaded shadows and additional-light (point and spot) shadows from
// the shadow atlas, after URP's Shadows.hlsl and Core RP's ShadowSamplingTent.hlsl. The renderer
// fills the shadow fields of `frame` (see globals.wgsl) and the atlas data (below).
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

// The filters below take the shadow map, its comparison sampler and its size
// ((1 / width, 1 / height, width, height), URP's ShadowSamplingData.shadowmapSize), so the main
// light's cascades and the additional lights' atlas share them, as URP's SampleShadowmap
// serves both. shadow_coord: xy uv, z receiver depth, w array layer.

/// URP SampleShadowmapFilteredLowQuality on any shadow map.
fn sample_shadow_filtered_low_in(shadow_texture: texture_depth_2d_array, shadow_sampler: sampler_comparison, shadow_coord: vec4<f32>, size: vec4<f32>) -> f32 {
    let h = 0.5 * size.xy;
    let layer = u32(shadow_coord.w);
    let uv = shadow_coord.xy;
    let z = shadow_coord.z;
    let sum = textureSampleCompareLevel(shadow_texture, shadow_sampler, uv + vec2<f32>(-h.x, -h.y), layer, z)
        + textureSampleCompareLevel(shadow_texture, shadow_sampler, uv + vec2<f32>(h.x, -h.y), layer, z)
        + textureSampleCompareLevel(shadow_texture, shadow_sampler, uv + vec2<f32>(-h.x, h.y), layer, z)
        + textureSampleCompareLevel(shadow_texture, shadow_sampler, uv + vec2<f32>(h.x, h.y), layer, z);
    return sum * 0.25;
}

/// URP SampleShadowmapFilteredLowQuality: four hardware taps at (+-0.5, +-0.5) texels, averaged.
fn sample_shadowmap_filtered_low(shadow_coord: vec4<f32>) -> f32 {
    return sample_shadow_filtered_low_in(main_light_shadow_map, main_light_shadow_sampler, shadow_coord, main_light_shadowmap_size());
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
    return sample_shadow_filtered_medium_in(main_light_shadow_map, main_light_shadow_sampler, shadow_coord, main_light_shadowmap_size());
}

/// sample_shadowmap_filtered_medium on any shadow map.
fn sample_shadow_filtered_medium_in(shadow_texture: texture_depth_2d_array, shadow_sampler: sampler_comparison, shadow_coord: vec4<f32>, size: vec4<f32>) -> f32 {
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
            sum += weights_u[i] * weights_v[j] * textureSampleCompareLevel(shadow_texture, shadow_sampler, uv, cascade, shadow_coord.z);
        }
    }
    return sum;
}

/// URP high soft shadows: a 7x7 texel tent filter from 16 bilinear comparison taps
/// (Core RP SampleShadow_ComputeSamples_Tent_7x7).
fn sample_shadowmap_filtered_high(shadow_coord: vec4<f32>) -> f32 {
    return sample_shadow_filtered_high_in(main_light_shadow_map, main_light_shadow_sampler, shadow_coord, main_light_shadowmap_size());
}

/// sample_shadowmap_filtered_high on any shadow map.
fn sample_shadow_filtered_high_in(shadow_texture: texture_depth_2d_array, shadow_sampler: sampler_comparison, shadow_coord: vec4<f32>, size: vec4<f32>) -> f32 {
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
            sum += weights_u[i] * weights_v[j] * textureSampleCompareLevel(shadow_texture, shadow_sampler, uv, cascade, shadow_coord.z);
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
    return sample_shadowmap_in(main_light_shadow_map, main_light_shadow_sampler, shadow_coord, main_light_shadowmap_size());
}

/// sample_shadowmap on any shadow map of the given size (URP's SampleShadowmapFiltered /
/// SAMPLE_TEXTURE2D_SHADOW choice, shared by the main and additional lights).
fn sample_shadowmap_in(shadow_texture: texture_depth_2d_array, shadow_sampler: sampler_comparison, shadow_coord: vec4<f32>, size: vec4<f32>) -> f32 {
#ifdef _SHADOWS_SOFT
#ifdef SOFT_SHADOW_QUALITY_HIGH
    return sample_shadow_filtered_high_in(shadow_texture, shadow_sampler, shadow_coord, size);
#else
#ifdef SOFT_SHADOW_QUALITY_LOW
    return sample_shadow_filtered_low_in(shadow_texture, shadow_sampler, shadow_coord, size);
#else
    return sample_shadow_filtered_medium_in(shadow_texture, shadow_sampler, shadow_coord, size);
#endif
#endif
#else
    return textureSampleCompareLevel(shadow_texture, shadow_sampler, shadow_coord.xy, u32(shadow_coord.w), shadow_coord.z);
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
/// position (apply_shadow_bias towards the light) through the cascade's or atlas slice's
/// frame.view_projection. The direction towards the light L is frame.shadow_light_direction.xyz
/// for the main light (w = 0) and normalize(light position - position_ws) for a point or spot
/// light, whose position the renderer puts in xyz with w = 1 (URP's
/// _CASTING_PUNCTUAL_LIGHT_SHADOW): p = p - A * depth_bias - N * (1 - saturate(dot(L, N))) *
/// normal_bias, with A the shadow view's axis towards the light (equal to L for the main light). When frame.shadow_bias.z == 1 casters in front of the light's near
/// plane are clamped onto it ("pancaking", URP's UNITY_REVERSED_Z branch: z = min(z, w), since
/// reversed Z puts the near plane at z / w = 1), so they still cast shadows.
fn shadow_caster_clip_position(position_ws: vec3<f32>, normal_ws: vec3<f32>) -> vec4<f32> {
    let light = frame.shadow_light_direction;
    // Arithmetic rather than a branch on the uniform's w (see sample_shadowmap).
    let light_direction = normalize(light.xyz - position_ws * light.w);
    // The depth bias moves along the shadow view's axis towards the light (its view +Z in
    // world space): for the main light that is light_direction itself; for a point or spot
    // slice it translates the whole caster, so a triangle much larger than its distance to the
    // light keeps the full bias (URP moves each vertex along its own direction to the light,
    // which a large floor's interpolation loses near the light: acne).
    let axis = vec3<f32>(frame.view[0].z, frame.view[1].z, frame.view[2].z);
    let inv_n_dot_l = 1.0 - saturate(dot(light_direction, normal_ws));
    let biased = position_ws - axis * frame.shadow_bias.x - normal_ws * (inv_n_dot_l * frame.shadow_bias.y);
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

// ---------------------------------------------------------------------------------------------
// Additional-light shadows, after URP's AdditionalLightRealtimeShadow: spot lights have one
// slice (tile) of the additional-light shadow atlas, point lights six (cube faces, +X, -X, +Y,
// -Y, +Z, -Z). The renderer fills `additional_light_shadows` (crates/render/src/light_shadows.rs).

/// One atlas slice. Must match `GpuShadowSlice` in crates/render/src/light_shadows.rs.
struct AdditionalShadowSlice {
    /// World to atlas texture space, projective (divide by w): uv in xy (v down), reversed-Z
    /// depth in z (URP's _AdditionalLightsWorldToShadow).
    world_to_shadow: mat4x4<f32>,
    /// The slice's tile in atlas uv, half a texel inside its edges: (min u, min v, max u, max v).
    tile: vec4<f32>,
}

/// The atlas's data. Must match `GpuShadowHeader` and the slices that follow it.
struct AdditionalLightShadows {
    /// (1 / width, 1 / height, width, height) of the atlas.
    atlas_size: vec4<f32>,
    /// x, y: the shadow distance fade, fade = saturate(d² * x + y) (as the main light's).
    fade: vec4<f32>,
    /// Per additional light (URP's _AdditionalShadowParams): x shadow strength, y soft filter
    /// quality (0 hard, 1 low, 2 medium, 3 high), z 1 for a point light, w its first slice
    /// (-1: the light casts no shadow).
    params: array<vec4<f32>, 256>,
    /// The slices, a light's consecutive.
    slices: array<AdditionalShadowSlice>,
}

// The atlas (one layer; reversed-Z depth) and its data; a 1x1 stand-in while the atlas itself
// is rendered and when no additional light casts shadows. Sampled with main_light_shadow_sampler.
@group(0) @binding(12) var additional_light_shadow_atlas: texture_depth_2d_array;
@group(0) @binding(13) var<storage, read> additional_light_shadows: AdditionalLightShadows;

/// URP CubeMapFaceID: the cube face a direction points through, by its major axis: 0 +X,
/// 1 -X, 2 +Y, 3 -Y, 4 +Z, 5 -Z (ties go to x, then y).
fn cube_map_face_id(direction: vec3<f32>) -> u32 {
    let a = abs(direction);
    let x_face = select(1u, 0u, direction.x > 0.0);
    let y_face = select(3u, 2u, direction.y > 0.0);
    let z_face = select(5u, 4u, direction.z > 0.0);
    let yz = select(z_face, y_face, a.y >= a.z);
    return select(yz, x_face, a.x >= a.y & a.x >= a.z);
}

/// URP AdditionalLightRealtimeShadow: additional light `light_index`'s shadow attenuation (1 lit,
/// 0 shadowed) at a world position. light_direction points from the surface towards the light
/// (Light.direction). A point light's slice is its first plus cube_map_face_id(-light_direction);
/// the position goes through the slice's matrix, divided by w (a perspective projection), then
/// sample_shadowmap_in with the main light's filter quality on the atlas, then the light's
/// shadow strength: mix(1, attenuation, strength). 1 when the light casts no shadow, when the
/// object does not receive shadows, and beyond the slice's depth range (URP's BEYOND_SHADOW_FAR).
fn additional_light_realtime_shadow(light_index: u32, position_ws: vec3<f32>, light_direction: vec3<f32>) -> f32 {
    let params = additional_light_shadows.params[min(light_index, 255u)];
    let is_point = params.z > 0.5;
    let face = select(0u, cube_map_face_id(-light_direction), is_point);
    let count = arrayLength(&additional_light_shadows.slices);
    let slice_index = min(u32(max(params.w, 0.0)) + face, count - 1u);
    let shadow_slice = additional_light_shadows.slices[slice_index];
    let clip = shadow_slice.world_to_shadow * vec4<f32>(position_ws, 1.0);
    let coord = clip.xyz / clip.w;
    // Clamped into the tile, so a receiver at a spot's square corners never reads a neighbour.
    let uv = clamp(coord.xy, shadow_slice.tile.xy, shadow_slice.tile.zw);
    let sampled = sample_shadowmap_in(additional_light_shadow_atlas, main_light_shadow_sampler, vec4<f32>(uv, coord.z, 0.0), additional_light_shadows.atlas_size);
    let attenuation = mix(1.0, sampled, params.x);
    let inside = params.w >= 0.0 & clip.w > 0.0 & coord.z > 0.0 & coord.z < 1.0;
    return select(1.0, attenuation, inside & object.params.x != 0.0);
}

/// URP GetAdditionalLightShadowFade: saturate(d² * fade.x + fade.y) with d the distance from the
/// camera; 0 = full shadow, 1 = faded out at the shadow distance.
fn additional_light_shadow_fade(position_ws: vec3<f32>) -> f32 {
    let camera_to_pixel = position_ws - frame.camera_position_ws.xyz;
    let fade = additional_light_shadows.fade;
    return saturate(dot(camera_to_pixel, camera_to_pixel) * fade.x + fade.y);
}

/// URP AdditionalLightShadow: the realtime shadow faded out with distance as the main light's,
/// mix(additional_light_realtime_shadow(...), 1, additional_light_shadow_fade(position_ws)).
fn additional_light_shadow(light_index: u32, position_ws: vec3<f32>, light_direction: vec3<f32>) -> f32 {
    let realtime = additional_light_realtime_shadow(light_index, position_ws, light_direction);
    return mix(realtime, 1.0, additional_light_shadow_fade(position_ws));
}
