#define_import_path penumbra::pbr

// Physically based lighting after URP's Lit: BRDF.hlsl (BRDFData, DirectBRDFSpecular,
// EnvironmentBRDF), GlobalIllumination.hlsl (GlobalIllumination) and Lighting.hlsl
// (LightingPhysicallyBased, UniversalFragmentPBR). The names are URP's in snake_case, and each
// function states its formula, so a URP shader translates line by line. Float precision
// throughout: URP's REAL_IS_HALF clamps (mobile half precision) are not applied.
//
// Defines: _SPECULAR_SETUP (the specular workflow: SurfaceData.specular is the F0 colour;
// without it the metallic workflow, SurfaceData.metallic), _SPECULARHIGHLIGHTS_OFF (no direct
// specular), _ALPHAPREMULTIPLY_ON and _ALPHAMODULATE_ON (transparent blending modes, as in
// penumbra::lighting), _CLUSTER_LIGHT_LOOP (add the pixel's additional lights), and the
// pipeline's debug views (penumbra::lighting::apply_debug_views).

#import penumbra::lighting as lighting
#import penumbra::lights as lights
#import penumbra::environment as environment

/// URP's kDielectricSpec: F0 of a dielectric (4%) in rgb, 1 - 0.04 in a.
const DIELECTRIC_SPEC: vec4<f32> = vec4<f32>(0.04, 0.04, 0.04, 0.96);
/// URP's HALF_MIN (smallest normal half float), the floor of roughness².
const HALF_MIN: f32 = 6.103515625e-5;
/// URP's HALF_MIN_SQRT, the floor of roughness.
const HALF_MIN_SQRT: f32 = 0.0078125;

/// The BRDF's terms at a surface point, computed once per pixel (URP BRDFData).
struct BrdfData {
    /// SurfaceData.albedo (after the blending modes' changes).
    albedo: vec3<f32>,
    /// Diffuse reflectance: albedo * (1 - reflectivity) (times alpha with _ALPHAPREMULTIPLY_ON).
    diffuse: vec3<f32>,
    /// Specular reflectance at normal incidence, F0.
    specular: vec3<f32>,
    /// 1 - oneMinusReflectivity: the share of light reflected specularly.
    reflectivity: f32,
    /// 1 - smoothness.
    perceptual_roughness: f32,
    /// max(perceptual_roughness², HALF_MIN_SQRT).
    roughness: f32,
    /// max(roughness², HALF_MIN) (URP's roughness2: naga_oil refuses names ending in a digit).
    roughness_squared: f32,
    /// saturate(smoothness + reflectivity): the environment specular at grazing angles.
    grazing_term: f32,
    /// roughness * 4 + 2.
    normalization_term: f32,
    /// roughness_squared - 1.
    roughness_squared_minus_one: f32,
}

/// URP OneMinusReflectivityMetallic: 0.96 - metallic * 0.96 (a dielectric still reflects 4%).
fn one_minus_reflectivity_metallic(metallic: f32) -> f32 {
    return DIELECTRIC_SPEC.a - metallic * DIELECTRIC_SPEC.a;
}

/// URP ReflectivitySpecular: the largest channel of the specular colour.
fn reflectivity_specular(specular: vec3<f32>) -> f32 {
    return max(max(specular.r, specular.g), specular.b);
}

/// URP InitializeBRDFData. Metallic workflow: oneMinusReflectivity =
/// one_minus_reflectivity_metallic(metallic), diffuse = albedo * oneMinusReflectivity,
/// specular = mix(0.04, albedo, metallic). Specular workflow (_SPECULAR_SETUP): reflectivity =
/// reflectivity_specular(specular), diffuse = albedo * (1 - reflectivity), specular = specular.
/// Then (InitializeBRDFDataDirect): perceptual_roughness = 1 - smoothness, roughness =
/// max(perceptual_roughness², HALF_MIN_SQRT), roughness_squared = max(roughness², HALF_MIN),
/// grazing_term = saturate(smoothness + reflectivity), normalization_term = roughness * 4 + 2;
/// with _ALPHAPREMULTIPLY_ON the diffuse is multiplied by alpha (specular keeps full strength).
fn initialize_brdf_data(surface: lighting::SurfaceData) -> BrdfData {
    var brdf: BrdfData;
#ifdef _SPECULAR_SETUP
    let reflectivity = reflectivity_specular(surface.specular);
    let one_minus_reflectivity = 1.0 - reflectivity;
    brdf.specular = surface.specular;
#else
    let one_minus_reflectivity = one_minus_reflectivity_metallic(surface.metallic);
    let reflectivity = 1.0 - one_minus_reflectivity;
    brdf.specular = mix(DIELECTRIC_SPEC.rgb, surface.albedo, surface.metallic);
#endif
    brdf.albedo = surface.albedo;
    brdf.diffuse = surface.albedo * one_minus_reflectivity;
    brdf.reflectivity = reflectivity;
    brdf.perceptual_roughness = 1.0 - surface.smoothness;
    brdf.roughness = max(brdf.perceptual_roughness * brdf.perceptual_roughness, HALF_MIN_SQRT);
    brdf.roughness_squared = max(brdf.roughness * brdf.roughness, HALF_MIN);
    brdf.grazing_term = saturate(surface.smoothness + reflectivity);
    brdf.normalization_term = brdf.roughness * 4.0 + 2.0;
    brdf.roughness_squared_minus_one = brdf.roughness_squared - 1.0;
#ifdef _ALPHAPREMULTIPLY_ON
    brdf.diffuse *= surface.alpha;
#endif
    return brdf;
}

/// URP DirectBRDFSpecular: GGX distribution with the combined visibility and Fresnel
/// approximation URP uses ("Optimizing PBR for Mobile", Siggraph 2015):
///   H = safe_normalize(L + V), d = (N.H)² * (roughness_squared - 1) + 1.00001,
///   specular_term = roughness_squared / (d² * max(0.1, (L.H)²) * normalization_term).
/// The caller multiplies it by BrdfData.specular. L points towards the light, V the camera.
fn direct_brdf_specular(brdf: BrdfData, normal_ws: vec3<f32>, light_direction_ws: vec3<f32>, view_direction_ws: vec3<f32>) -> f32 {
    let half_dir = lighting::safe_normalize(light_direction_ws + view_direction_ws);
    let n_dot_h = saturate(dot(normal_ws, half_dir));
    let l_dot_h = saturate(dot(light_direction_ws, half_dir));
    let d = n_dot_h * n_dot_h * brdf.roughness_squared_minus_one + 1.00001;
    let l_dot_h_squared = l_dot_h * l_dot_h;
    return brdf.roughness_squared / ((d * d) * max(0.1, l_dot_h_squared) * brdf.normalization_term);
}

/// URP LightingPhysicallyBased for one light:
///   radiance = light.color * (light.distance_attenuation * light.shadow_attenuation * saturate(N.L))
///   (diffuse + specular * direct_brdf_specular) * radiance
/// (the specular term is left out with _SPECULARHIGHLIGHTS_OFF).
fn lighting_physically_based(brdf: BrdfData, light: lighting::Light, normal_ws: vec3<f32>, view_direction_ws: vec3<f32>) -> vec3<f32> {
    let n_dot_l = saturate(dot(normal_ws, light.direction));
    let radiance = light.color * (light.distance_attenuation * light.shadow_attenuation * n_dot_l);
    var brdf_color = brdf.diffuse;
#ifndef _SPECULARHIGHLIGHTS_OFF
    brdf_color += brdf.specular * direct_brdf_specular(brdf, normal_ws, light.direction, view_direction_ws);
#endif
    return brdf_color * radiance;
}

/// URP EnvironmentBRDFSpecular: the environment's specular weight,
/// 1 / (roughness_squared + 1) * mix(specular, grazing_term, fresnel_term).
fn environment_brdf_specular(brdf: BrdfData, fresnel_term: f32) -> vec3<f32> {
    let surface_reduction = 1.0 / (brdf.roughness_squared + 1.0);
    return surface_reduction * mix(brdf.specular, vec3<f32>(brdf.grazing_term), fresnel_term);
}

/// URP EnvironmentBRDF: indirect_diffuse * diffuse + indirect_specular *
/// environment_brdf_specular(fresnel_term).
fn environment_brdf(brdf: BrdfData, indirect_diffuse: vec3<f32>, indirect_specular: vec3<f32>, fresnel_term: f32) -> vec3<f32> {
    return indirect_diffuse * brdf.diffuse + indirect_specular * environment_brdf_specular(brdf, fresnel_term);
}

// The two environment lookups, penumbra::environment's: the scene's `[environment]` SH and
// prefiltered reflection cube when it has one; else the gradient ambient and URP's flat
// reflection fallback, _GlossyEnvironmentColor (the gradient's mean over the sphere).

/// The indirect diffuse light arriving at a normal (URP's bakedGI: SampleSH without
/// lightmaps): environment::sample_sh(normal_ws), the environment's SH, else the gradient.
fn sample_indirect_diffuse(normal_ws: vec3<f32>) -> vec3<f32> {
    return environment::sample_sh(normal_ws);
}

/// URP GlossyEnvironmentReflection(reflectVector, positionWS, perceptualRoughness, occlusion):
/// environment::glossy_environment_reflection, the prefiltered cube at mip
/// r (1.7 - 0.7 r) * 6 along reflect_vector_ws times occlusion; without an environment URP's
/// fallback _GlossyEnvironmentColor * occlusion, with _GlossyEnvironmentColor the gradient's
/// mean (sky + 2 equator + ground) / 4 (the L0 term of the probe Unity bakes from it).
fn glossy_environment_reflection(reflect_vector_ws: vec3<f32>, position_ws: vec3<f32>, perceptual_roughness: f32, occlusion: f32) -> vec3<f32> {
    return environment::glossy_environment_reflection(reflect_vector_ws, position_ws, perceptual_roughness, occlusion);
}

/// URP GlobalIllumination (no lightmaps, no clear coat):
///   R = reflect(-V, N), fresnel_term = (1 - saturate(N.V))⁴,
///   environment_brdf(baked_gi, glossy_environment_reflection(R, position, perceptual_roughness, 1),
///                    fresnel_term) * occlusion
fn global_illumination(brdf: BrdfData, baked_gi: vec3<f32>, occlusion: f32, position_ws: vec3<f32>, normal_ws: vec3<f32>, view_direction_ws: vec3<f32>) -> vec3<f32> {
    let reflect_vector = reflect(-view_direction_ws, normal_ws);
    let n_dot_v = saturate(dot(normal_ws, view_direction_ws));
    let one_minus = 1.0 - n_dot_v;
    let fresnel_term = one_minus * one_minus * one_minus * one_minus;
    let indirect_specular = glossy_environment_reflection(reflect_vector, position_ws, brdf.perceptual_roughness, 1.0);
    return environment_brdf(brdf, baked_gi, indirect_specular, fresnel_term) * occlusion;
}

/// URP UniversalFragmentPBR:
///   rgb = global_illumination(sample_indirect_diffuse(N), occlusion)
///       + lighting_physically_based(get_main_light_at(shadow_coord, position_ws))
///       + sum over the pixel's cluster of lighting_physically_based(additional light)  (with _CLUSTER_LIGHT_LOOP)
///       + emission
///   alpha = surface.alpha
/// Before the BRDF, _ALPHAMODULATE_ON (multiply blending) lerps albedo to white by alpha, as
/// URP's shader-graph PBR pass does; _ALPHAPREMULTIPLY_ON fades the diffuse (initialize_brdf_data).
/// The pipeline's debug views apply last (penumbra::lighting::apply_debug_views).
fn fragment_pbr(input: lighting::InputData, surface_in: lighting::SurfaceData) -> vec4<f32> {
    var surface = surface_in;
#ifdef _ALPHAMODULATE_ON
    surface.albedo = mix(vec3<f32>(1.0), surface.albedo, surface.alpha);
#endif
    let brdf = initialize_brdf_data(surface);
#ifdef _SCREEN_SPACE_OCCLUSION
    // URP's SSAO: the indirect term by min(ssao, occlusion), each light's colour by the direct.
    let ao = lighting::create_ambient_occlusion_factor(input.position_ws, surface.occlusion);
    var main_light = lighting::get_main_light_at(input.shadow_coord, input.position_ws);
    main_light.color *= ao.direct_ambient_occlusion;
    let occlusion = ao.indirect_ambient_occlusion;
#else
    let main_light = lighting::get_main_light_at(input.shadow_coord, input.position_ws);
    let occlusion = surface.occlusion;
#endif
    var color = global_illumination(
        brdf,
        sample_indirect_diffuse(input.normal_ws),
        occlusion,
        input.position_ws,
        input.normal_ws,
        input.view_direction_ws,
    );
    color += lighting_physically_based(brdf, main_light, input.normal_ws, input.view_direction_ws);
#ifdef _CLUSTER_LIGHT_LOOP
    let cluster = lights::light_cluster_index(input.position_ws, lights::light_cluster_screen_position(input.position_ws));
    let count = lights::light_cluster_light_count(cluster);
    for (var i = 0u; i < count; i++) {
        let index = lights::light_cluster_light_index(cluster, i);
        if (lighting::additional_light_reaches(index, input.position_ws)) {
            var light = lighting::get_additional_light_by_index(index, input.position_ws);
#ifdef _SCREEN_SPACE_OCCLUSION
            light.color *= ao.direct_ambient_occlusion;
#endif
            color += lighting_physically_based(brdf, light, input.normal_ws, input.view_direction_ws);
        }
    }
#endif
    color += surface.emission;
    return vec4<f32>(lighting::apply_debug_views(color, input.position_ws), surface.alpha);
}
