#define_import_path penumbra::lighting

// Simple (Blinn-Phong) lighting, after URP's Lighting.hlsl / RealtimeLights.hlsl, so URP shaders
// translate line by line: InputData, SurfaceData, Light, GetMainLight, LightingLambert,
// LightingSpecular, UniversalFragmentBlinnPhong become the snake_case names below.
//
// Light.direction points TOWARDS the light (as URP's Light.direction and _MainLightPosition),
// the opposite of a scene file's directional-light `direction` (the way the light travels).
//
// Defines: _SPECULAR_COLOR (add Blinn-Phong specular), MAIN_LIGHT_SHADOWS_ANY (defined by the
// compiler when _MAIN_LIGHT_SHADOWS or _MAIN_LIGHT_SHADOWS_CASCADE is on: the main light is
// shadowed), _CLUSTER_LIGHT_LOOP (the pipeline's keyword when the scene has additional lights:
// fragment_blinn_phong adds them), _ADDITIONAL_LIGHT_SHADOWS (a point or spot light casts
// shadows: get_additional_light and fragment_blinn_phong sample them), DEBUG_VIEW_LIGHT_CLUSTERS (--debug-view light-clusters).

#import penumbra::globals::{frame, sample_screen_space_occlusion, world_to_screen_uv}
#import penumbra::shadows::{main_light_realtime_shadow, main_light_shadow, cascade_debug_color, additional_light_shadow}
// Imported as a module: `distance_attenuation` is also a field of `Light`, and imported names
// are substituted as words.
#import penumbra::lights as lights
#import penumbra::environment as environment

/// What the lighting functions need to know about the shaded point (URP InputData).
struct InputData {
    /// World-space position.
    position_ws: vec3<f32>,
    /// Normalized world-space normal.
    normal_ws: vec3<f32>,
    /// Normalized direction from the point towards the camera (world_space_view_direction).
    view_direction_ws: vec3<f32>,
    /// transform_world_to_shadow_coord(position_ws).
    shadow_coord: vec4<f32>,
}

/// The material at the shaded point (URP SurfaceData).
struct SurfaceData {
    /// Diffuse colour, linear.
    albedo: vec3<f32>,
    /// Specular colour, linear (used with _SPECULAR_COLOR).
    specular: vec3<f32>,
    /// Metalness 0..1 (unused by Blinn-Phong; kept for URP parity and future PBR).
    metallic: f32,
    /// Perceptual smoothness 0..1; Blinn-Phong maps it to an exponent (see lighting_specular).
    smoothness: f32,
    /// Tangent-space normal (0, 0, 1 = unperturbed).
    normal_ts: vec3<f32>,
    /// Emitted colour, linear, added after lighting.
    emission: vec3<f32>,
    /// Ambient occlusion 0..1 (1 = none), scales the ambient term.
    occlusion: f32,
    /// Output alpha.
    alpha: f32,
}

/// A SurfaceData to fill in: white albedo, no specular, metallic 0, smoothness 0.5, flat
/// normal, no emission, occlusion 1, alpha 1. (URP zero-initialises SurfaceData; zero occlusion
/// and alpha would silently black out ambient and alpha here, hence these neutral values.)
fn default_surface_data() -> SurfaceData {
    var s: SurfaceData;
    s.albedo = vec3<f32>(1.0);
    s.specular = vec3<f32>(0.0);
    s.metallic = 0.0;
    s.smoothness = 0.5;
    s.normal_ts = vec3<f32>(0.0, 0.0, 1.0);
    s.emission = vec3<f32>(0.0);
    s.occlusion = 1.0;
    s.alpha = 1.0;
    return s;
}

/// A light as the lighting functions see it (URP Light).
struct Light {
    /// Normalized direction from the surface TOWARDS the light.
    direction: vec3<f32>,
    /// Colour x intensity, linear.
    color: vec3<f32>,
    /// Distance (range/cone) attenuation; 1 for the directional main light.
    distance_attenuation: f32,
    /// Shadow attenuation: 1 lit, 0 fully shadowed.
    shadow_attenuation: f32,
}

/// v / |v|, or 0 for a zero vector instead of NaN (URP SafeNormalize).
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    return v * inverseSqrt(max(dot(v, v), 1.175494351e-38));
}

/// URP GetMainLight(): the main directional light without shadows. direction =
/// frame.main_light_direction.xyz (towards the light), color = frame.main_light_color.rgb.
fn get_main_light_unshadowed() -> Light {
    var light: Light;
    light.direction = frame.main_light_direction.xyz;
    light.color = frame.main_light_color.rgb;
    light.distance_attenuation = 1.0;
    light.shadow_attenuation = 1.0;
    return light;
}

/// URP GetMainLight(shadowCoord): the main light with its realtime shadow at shadow_coord
/// (main_light_realtime_shadow: strength and receive-shadows, no cascade blend or distance
/// fade). Shadowed only when MAIN_LIGHT_SHADOWS_ANY is defined, else shadow_attenuation = 1.
fn get_main_light(shadow_coord: vec4<f32>) -> Light {
    var light = get_main_light_unshadowed();
#ifdef MAIN_LIGHT_SHADOWS_ANY
    light.shadow_attenuation = main_light_realtime_shadow(shadow_coord);
#endif
    return light;
}

/// URP GetMainLight(shadowCoord, positionWS, shadowMask): the main light with the complete
/// shadow term at a world position (main_light_shadow: cascade blend band and distance fade).
/// Shadowed only when MAIN_LIGHT_SHADOWS_ANY is defined. fragment_blinn_phong uses this one.
fn get_main_light_at(shadow_coord: vec4<f32>, position_ws: vec3<f32>) -> Light {
    var light = get_main_light_unshadowed();
#ifdef MAIN_LIGHT_SHADOWS_ANY
    light.shadow_attenuation = main_light_shadow(shadow_coord, position_ws);
#endif
    return light;
}

/// URP LightingLambert: light_color * saturate(dot(normal, light_direction)).
/// light_direction points towards the light.
fn lighting_lambert(light_color: vec3<f32>, light_direction: vec3<f32>, normal: vec3<f32>) -> vec3<f32> {
    return light_color * saturate(dot(normal, light_direction));
}

/// URP's smoothness-to-Blinn-Phong-exponent mapping (UniversalFragmentBlinnPhong):
/// exp2(10 * smoothness + 1), so smoothness 0 gives exponent 2 and 1 gives 2048.
fn smoothness_to_specular_exponent(smoothness: f32) -> f32 {
    return exp2(10.0 * smoothness + 1.0);
}

/// URP LightingSpecular (Blinn-Phong): H = normalize(L + V),
/// light_color * specular.rgb * pow(saturate(dot(N, H)), exp2(10 * smoothness + 1)).
/// `smoothness` is the 0..1 perceptual smoothness: unlike URP's LightingSpecular, whose caller
/// passes the exponent already mapped, the mapping happens here. specular.a is unused (URP keeps
/// the gloss there). L points towards the light, V towards the camera.
fn lighting_specular(
    light_color: vec3<f32>,
    light_direction: vec3<f32>,
    normal: vec3<f32>,
    view_direction: vec3<f32>,
    specular: vec4<f32>,
    smoothness: f32,
) -> vec3<f32> {
    let half_vector = safe_normalize(light_direction + view_direction);
    let n_dot_h = saturate(dot(normal, half_vector));
    let modifier = pow(n_dot_h, smoothness_to_specular_exponent(smoothness));
    return light_color * specular.rgb * modifier;
}

/// Unity's gradient ambient (unity_AmbientSky / Equator / Ground): with t = N.y,
/// mix(equator, sky, t) for t >= 0, else mix(equator, ground, -t).
/// (penumbra::environment::ambient_gradient; kept here for shaders that import it from lighting.)
fn ambient_gradient(normal_ws: vec3<f32>) -> vec3<f32> {
    return environment::ambient_gradient(normal_ws);
}

/// URP GetAdditionalPerObjectLight: additional light `light_index` (an index into the scene's
/// light buffer) at a world position. With L = position.xyz - p * position.w (the vector to a
/// punctual light, or a directional light's direction), d² = max(|L|², HALF_MIN):
/// direction = L / d, distance_attenuation = distance_attenuation(d², attenuation.xy) *
/// angle_attenuation(spot_direction, direction, attenuation.zw), shadow_attenuation = 1.
fn get_additional_per_object_light(light_index: u32, position_ws: vec3<f32>) -> Light {
    let data = lights::additional_lights[light_index];
    let light_vector = data.position.xyz - position_ws * data.position.w;
    let distance_sqr = max(dot(light_vector, light_vector), lights::HALF_MIN);
    var light: Light;
    light.direction = light_vector * inverseSqrt(distance_sqr);
    light.color = data.color.rgb;
    light.distance_attenuation = lights::distance_attenuation(distance_sqr, data.attenuation.xy)
        * lights::angle_attenuation(data.spot_direction.xyz, light.direction, data.attenuation.zw);
    light.shadow_attenuation = 1.0;
    return light;
}

/// URP GetAdditionalLightsCount, per pixel: how many additional lights reach the pixel's
/// cluster. position_cs is the fragment's @builtin(position) (pixels; URP's positionCS in a
/// fragment shader), position_ws its world position. 0 when the scene has no additional lights.
/// Loop `for (var i = 0u; i < get_additional_lights_count(p, cs); i++)` as URP's
/// LIGHT_LOOP_BEGIN / GetAdditionalLight loop.
fn get_additional_lights_count(position_ws: vec3<f32>, position_cs: vec4<f32>) -> u32 {
    return lights::light_cluster_light_count(lights::light_cluster_index(position_ws, position_cs));
}

/// URP GetAdditionalLight(i, positionWS): the index-th light of the pixel's cluster (index <
/// get_additional_lights_count(position_ws, position_cs)) as the same `Light` get_main_light
/// returns: direction towards the light, colour x intensity, URP's distance and spot
/// attenuation, and with _ADDITIONAL_LIGHT_SHADOWS the light's shadow
/// (additional_light_shadow, as URP's GetAdditionalLight), else shadow_attenuation 1.
fn get_additional_light(index: u32, position_ws: vec3<f32>, position_cs: vec4<f32>) -> Light {
    let cluster = lights::light_cluster_index(position_ws, position_cs);
    return get_additional_light_by_index(lights::light_cluster_light_index(cluster, index), position_ws);
}

/// Additional light `light_index` (an index into the scene's light buffer, as a cluster lists
/// it) at a world position with its shadow: get_additional_per_object_light, and with
/// _ADDITIONAL_LIGHT_SHADOWS shadow_attenuation = additional_light_shadow (URP's GetAdditionalLight
/// after its cluster lookup). The lighting loops of fragment_blinn_phong and fragment_pbr use it.
fn get_additional_light_by_index(light_index: u32, position_ws: vec3<f32>) -> Light {
    var light = get_additional_per_object_light(light_index, position_ws);
#ifdef _ADDITIONAL_LIGHT_SHADOWS
    // Only where the light reaches (outside a spot's cone or the range the term is 0 anyway):
    // the filtered lookup is the loop's most expensive part.
    if (light.distance_attenuation > 0.0) {
        light.shadow_attenuation = additional_light_shadow(light_index, position_ws, light.direction);
    }
#endif
    return light;
}

/// Whether additional light `light_index` reaches position_ws. A cluster lists every light that
/// reaches some of it; the loops skip the shading of one out of this pixel's range (its term is
/// exactly 0 there: the smooth window is 0 at d² >= range²). Directional lights always reach.
fn additional_light_reaches(light_index: u32, position_ws: vec3<f32>) -> bool {
    let data = lights::additional_lights[light_index];
    let to_light = data.position.xyz - position_ws * data.position.w;
    return dot(to_light, to_light) * data.attenuation.x < 1.0;
}

/// The pipeline's debug views, applied to a lit colour last: with DEBUG_VIEW_CASCADES it is
/// multiplied by cascade_debug_color; with DEBUG_VIEW_LIGHT_CLUSTERS it is replaced by
/// light_cluster_debug_color of the pixel's cluster light count. Else unchanged.
fn apply_debug_views(color_in: vec3<f32>, position_ws: vec3<f32>) -> vec3<f32> {
    var color = color_in;
#ifdef DEBUG_VIEW_CASCADES
    color *= cascade_debug_color(position_ws);
#endif
#ifdef DEBUG_VIEW_LIGHT_CLUSTERS
    let debug_cluster = lights::light_cluster_index(position_ws, lights::light_cluster_screen_position(position_ws));
    color = lights::light_cluster_debug_color(lights::light_cluster_light_count(debug_cluster));
#endif
    return color;
}

/// URP CalculateBlinnPhong: one light's diffuse and (with _SPECULAR_COLOR) specular term,
///   c = light.color * light.distance_attenuation * light.shadow_attenuation
///   lighting_lambert(c, L, N) * albedo + lighting_specular(c, L, N, V, vec4(specular, 1), smoothness)
fn calculate_blinn_phong(light: Light, input: InputData, surface: SurfaceData) -> vec3<f32> {
    let attenuated_color = light.color * (light.distance_attenuation * light.shadow_attenuation);
    var color = lighting_lambert(attenuated_color, light.direction, input.normal_ws) * surface.albedo;
#ifdef _SPECULAR_COLOR
    color += lighting_specular(
        attenuated_color,
        light.direction,
        input.normal_ws,
        input.view_direction_ws,
        vec4<f32>(surface.specular, 1.0),
        surface.smoothness,
    );
#endif
    return color;
}

/// URP UniversalFragmentBlinnPhong:
///   rgb = sample_sh(N) * albedo * occlusion   (the environment's SH, else the gradient)
///       + calculate_blinn_phong(get_main_light_at(shadow_coord, position_ws))
///       + sum over the pixel's cluster of calculate_blinn_phong(additional light)  (with _CLUSTER_LIGHT_LOOP;
///         its shadow_attenuation from additional_light_shadow with _ADDITIONAL_LIGHT_SHADOWS)
///       + emission
///   alpha = surface.alpha
/// A transparent surface's keywords change albedo first, as URP: _ALPHAMODULATE_ON (multiply
/// blending) lerps it to white by alpha, _ALPHAPREMULTIPLY_ON (premultiply blending, or
/// Preserve Specular Lighting) multiplies it by alpha, so specular and emission keep full
/// strength.
/// The pipeline's debug views apply last (apply_debug_views).
/// URP's AmbientOcclusionFactor: what the ambient (indirect) light and the direct lights are
/// multiplied by at a pixel.
struct AmbientOcclusionFactor {
    indirect_ambient_occlusion: f32,
    direct_ambient_occlusion: f32,
}

/// URP's CreateAmbientOcclusionFactor with GetScreenSpaceAmbientOcclusion: with
/// `_SCREEN_SPACE_OCCLUSION` (an SSAO feature in the scene) the SSAO texture at the pixel,
/// indirect = min(ssao, occlusion) and direct = lerp(1, ssao, direct_lighting_strength) (baked
/// into the texture's y); without it, (occlusion, 1).
fn create_ambient_occlusion_factor(position_ws: vec3<f32>, occlusion: f32) -> AmbientOcclusionFactor {
    var factor: AmbientOcclusionFactor;
    factor.indirect_ambient_occlusion = occlusion;
    factor.direct_ambient_occlusion = 1.0;
#ifdef _SCREEN_SPACE_OCCLUSION
    let ssao = sample_screen_space_occlusion(world_to_screen_uv(position_ws));
    factor.indirect_ambient_occlusion = min(ssao.x, occlusion);
    factor.direct_ambient_occlusion = ssao.y;
#endif
    return factor;
}

fn fragment_blinn_phong(input: InputData, surface_in: SurfaceData) -> vec4<f32> {
    var surface = surface_in;
#ifdef _ALPHAMODULATE_ON
    surface.albedo = mix(vec3<f32>(1.0), surface.albedo, surface.alpha);
#endif
#ifdef _ALPHAPREMULTIPLY_ON
    surface.albedo *= surface.alpha;
#endif
#ifdef _SCREEN_SPACE_OCCLUSION
    // URP multiplies the ambient by the indirect factor and every light's colour by the direct.
    let ao = create_ambient_occlusion_factor(input.position_ws, surface.occlusion);
    var light = get_main_light_at(input.shadow_coord, input.position_ws);
    light.color *= ao.direct_ambient_occlusion;
    let ambient = environment::sample_sh(input.normal_ws) * surface.albedo * ao.indirect_ambient_occlusion;
#else
    let light = get_main_light_at(input.shadow_coord, input.position_ws);
    let ambient = environment::sample_sh(input.normal_ws) * surface.albedo * surface.occlusion;
#endif
    var color = ambient + calculate_blinn_phong(light, input, surface) + surface.emission;
#ifdef _CLUSTER_LIGHT_LOOP
    // The cluster once per pixel, then URP's loop over the lights that reach it.
    let cluster = lights::light_cluster_index(input.position_ws, lights::light_cluster_screen_position(input.position_ws));
    let count = lights::light_cluster_light_count(cluster);
    for (var i = 0u; i < count; i++) {
        let index = lights::light_cluster_light_index(cluster, i);
        if (additional_light_reaches(index, input.position_ws)) {
            var additional = get_additional_light_by_index(index, input.position_ws);
#ifdef _SCREEN_SPACE_OCCLUSION
            additional.color *= ao.direct_ambient_occlusion;
#endif
            color += calculate_blinn_phong(additional, input, surface);
        }
    }
#endif
    return vec4<f32>(apply_debug_views(color, input.position_ws), surface.alpha);
}
