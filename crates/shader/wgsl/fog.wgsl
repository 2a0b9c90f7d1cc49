#define_import_path penumbra::fog

// Fog as URP's (ShaderVariablesFunctions.hlsl: ComputeFogFactor, ComputeFogIntensity, MixFog),
// from the scene's `[fog]`. URP compiles the mode as keywords (multi_compile_fog: FOG_LINEAR,
// FOG_EXP, FOG_EXP2); here it is a frame uniform (frame.fog_color.w) that every pixel of a
// draw reads alike, so fog multiplies no shader's variants, and a scene without fog costs one
// uniform branch.

#import penumbra::globals::frame

/// The distance fog is measured by: the view depth of a world position (its distance along the
/// camera's view axis, metres), as URP's UNITY_Z_0_FAR_FROM_CLIPSPACE.
fn fog_distance(position_ws: vec3<f32>) -> f32 {
    return max(-(frame.view * vec4<f32>(position_ws, 1.0)).z, 0.0);
}

/// URP ComputeFogIntensity(ComputeFogFactor(z)) at distance z: the share of the surface colour
/// that remains. Linear: saturate(z · params.z + params.w) = saturate((end - z) / (end - start));
/// exponential: saturate(exp2(-params.y · z)) = exp(-density · z); exponential squared:
/// saturate(exp2(-(params.x · z)²)) = exp(-(density · z)²). 0 when the scene has no fog (as
/// URP's with no fog keyword; mix_fog then leaves the colour unchanged).
fn fog_intensity(distance: f32) -> f32 {
    let mode = frame.fog_color.w;
    let params = frame.fog_params;
    if (mode < 0.5) {
        return 0.0;
    }
    if (mode < 1.5) {
        return saturate(distance * params.z + params.w);
    }
    if (mode < 2.5) {
        return saturate(exp2(-params.y * distance));
    }
    let factor = params.x * distance;
    return saturate(exp2(-factor * factor));
}

/// Whether the scene has fog (frame.fog_color.w is a mode).
fn fog_enabled() -> bool {
    return frame.fog_color.w > 0.5;
}

/// URP MixFog: mix(fog colour, color, fog_intensity(fog_distance(position_ws))); the colour
/// unchanged when the scene has no fog. Forward passes call it last, after lighting.
fn mix_fog(color: vec3<f32>, position_ws: vec3<f32>) -> vec3<f32> {
    if (!fog_enabled()) {
        return color;
    }
    return mix(frame.fog_color.rgb, color, fog_intensity(fog_distance(position_ws)));
}
