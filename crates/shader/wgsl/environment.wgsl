#define_import_path penumbra::environment

// Environment lighting, after URP's AmbientProbe / GlobalIllumination.hlsl: the ambient probe's
// spherical harmonics (SampleSH) and the reflection probe's prefiltered cube
// (GlossyEnvironmentReflection). The renderer bakes both on the CPU from the scene's
// `[environment]` (crates/scene/src/environment.rs) and binds them in group 0
// (crates/render/src/environment.rs); without one, sample_sh is Unity's gradient ambient and
// reflections are URP's flat fallback, _GlossyEnvironmentColor.
//
// Uniform flags are applied with select(), not if (docs/shader-library.md, "lavapipe").

#import penumbra::globals::frame

/// Must match `EnvironmentUniforms` in crates/render/src/environment.rs.
struct EnvironmentUniforms {
    /// The ambient probe: L2 spherical harmonics of the environment's radiance, convolved with
    /// the clamped cosine and divided by pi (so a constant radiance c gives c), rgb per
    /// coefficient in the order Y00, Y1-1, Y10, Y11, Y2-2, Y2-1, Y20, Y21, Y22 (Unity packs the
    /// same values into unity_SHAr..unity_SHC).
    sh: array<vec4<f32>, 9>,
    /// x: 1 when the scene has an environment, else 0; y: the reflection cube's highest mip
    /// (UNITY_SPECCUBE_LOD_STEPS); zw unused.
    params: vec4<f32>,
    /// rgb: URP's _GlossyEnvironmentColor, the ambient probe's L0 term (the environment's mean
    /// radiance; without an environment the gradient's mean, (sky + 2 equator + ground) / 4).
    glossy_environment_color: vec4<f32>,
}

@group(0) @binding(9) var<uniform> environment: EnvironmentUniforms;
/// URP's unity_SpecCube0: mip 0 the environment, mip m GGX-prefiltered for the perceptual
/// roughness perceptual_roughness_to_mipmap_level maps to m. Rgba16Float, linear. A black 1x1
/// cube without an environment.
@group(0) @binding(10) var environment_cube: texture_cube<f32>;
/// Trilinear, clamped (samplerunity_SpecCube0).
@group(0) @binding(11) var environment_sampler: sampler;

/// URP's UNITY_SPECCUBE_LOD_STEPS: the mip of perceptual roughness 1.
const UNITY_SPECCUBE_LOD_STEPS: f32 = 6.0;

/// Unity's gradient ambient (unity_AmbientSky / Equator / Ground): with t = N.y,
/// mix(equator, sky, t) for t >= 0, else mix(equator, ground, -t).
fn ambient_gradient(normal_ws: vec3<f32>) -> vec3<f32> {
    let t = clamp(normal_ws.y, -1.0, 1.0);
    let upper = mix(frame.ambient_equator.rgb, frame.ambient_sky.rgb, t);
    let lower = mix(frame.ambient_equator.rgb, frame.ambient_ground.rgb, -t);
    return select(lower, upper, t >= 0.0);
}

/// Whether the scene has an environment (a skybox image, its SH and its reflection cube).
fn has_environment() -> bool {
    return environment.params.x > 0.5;
}

/// The ambient probe's L2 spherical harmonics at a world normal (URP's SHEvalLinearL0L1 +
/// SHEvalLinearL2 with the coefficients unpacked):
///   sum of sh[i] * Y_i(n), Y = 0.282095; 0.488603 (y, z, x); 1.092548 xy, 1.092548 yz,
///   0.315392 (3 z^2 - 1), 1.092548 xz, 0.546274 (x^2 - y^2)
/// n need not be normalized exactly (URP's neither).
fn sh_eval_l2(normal_ws: vec3<f32>) -> vec3<f32> {
    let n = normal_ws;
    let c = environment.sh;
    var r = c[0].rgb * 0.2820948;
    r += c[1].rgb * (0.4886025 * n.y) + c[2].rgb * (0.4886025 * n.z) + c[3].rgb * (0.4886025 * n.x);
    r += c[4].rgb * (1.0925484 * n.x * n.y) + c[5].rgb * (1.0925484 * n.y * n.z);
    r += c[6].rgb * (0.3153916 * (3.0 * n.z * n.z - 1.0)) + c[7].rgb * (1.0925484 * n.x * n.z);
    r += c[8].rgb * (0.5462742 * (n.x * n.x - n.y * n.y));
    return r;
}

/// URP SampleSH: the ambient (diffuse) light of a world normal, to be multiplied by albedo.
/// With an environment, its SH (sh_eval_l2, clamped at 0 as URP's max(0, ...)); without one,
/// Unity's gradient ambient (which Unity bakes into the same probe; Penumbra evaluates the
/// gradient exactly instead).
fn sample_sh(normal_ws: vec3<f32>) -> vec3<f32> {
    let sh = max(sh_eval_l2(normal_ws), vec3<f32>(0.0));
    return select(ambient_gradient(normal_ws), sh, has_environment());
}

/// URP PerceptualRoughnessToMipmapLevel: r (1.7 - 0.7 r) * UNITY_SPECCUBE_LOD_STEPS.
fn perceptual_roughness_to_mipmap_level(perceptual_roughness: f32) -> f32 {
    let r = perceptual_roughness * (1.7 - 0.7 * perceptual_roughness);
    return r * UNITY_SPECCUBE_LOD_STEPS;
}

/// The reflection cube at a direction and mip (URP's SAMPLE_TEXTURECUBE_LOD on
/// unity_SpecCube0; the cube is linear half float, so DecodeHDREnvironment has nothing to do).
/// Black without an environment.
fn sample_environment(direction_ws: vec3<f32>, mip: f32) -> vec3<f32> {
    return textureSampleLevel(environment_cube, environment_sampler, direction_ws, mip).rgb;
}

/// URP GlossyEnvironmentReflection(reflectVector, positionWS, perceptualRoughness, occlusion):
///   sample_environment(reflect_vector_ws, perceptual_roughness_to_mipmap_level(r)) * occlusion
/// with an environment (one global probe; position_ws is where URP's box projection and probe
/// blending would use it: Penumbra has neither yet), else URP's fallback
/// _GlossyEnvironmentColor * occlusion.
fn glossy_environment_reflection(
    reflect_vector_ws: vec3<f32>,
    position_ws: vec3<f32>,
    perceptual_roughness: f32,
    occlusion: f32,
) -> vec3<f32> {
    let mip = perceptual_roughness_to_mipmap_level(perceptual_roughness);
    let probe = sample_environment(reflect_vector_ws, mip);
    let irradiance = select(environment.glossy_environment_color.rgb, probe, has_environment());
    return irradiance * occlusion;
}
