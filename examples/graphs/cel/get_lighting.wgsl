// The seed tutorial's MainLight custom function (GetLighting.hlsl in Daniel Ilett's
// "Cel-Shading in URP with Shader Graph"), in WGSL for Penumbra's shader library.
//
// In:  WorldPos     world-space position of the shaded point.
// Out: Direction    normalized direction from the point TOWARDS the main light.
//      Color        the light's colour x intensity, linear.
//      Attenuation  distance attenuation x shadow attenuation (1 lit, 0 in shadow).
//
// Node previews have no scene light, so with SHADERGRAPH_PREVIEW defined the function returns
// the tutorial's fixed light instead (direction (0.5, 0.5, 0), white, unattenuated).
//
// Outputs are ptr<function, T> parameters, as HLSL's `out` parameters of a Unity custom function.

#import penumbra::shadows::transform_world_to_shadow_coord
#import penumbra::lighting::get_main_light_at

fn MainLight(
    WorldPos: vec3<f32>,
    Direction: ptr<function, vec3<f32>>,
    Color: ptr<function, vec3<f32>>,
    Attenuation: ptr<function, f32>,
) {
#ifdef SHADERGRAPH_PREVIEW
    *Direction = vec3<f32>(0.5, 0.5, 0.0);
    *Color = vec3<f32>(1.0);
    *Attenuation = 1.0;
#else
    // The shadow coordinate per fragment, so the cascade is chosen per pixel.
    let shadow_coord = transform_world_to_shadow_coord(WorldPos);
    let light = get_main_light_at(shadow_coord, WorldPos);
    *Direction = light.direction;
    *Color = light.color;
    *Attenuation = light.distance_attenuation * light.shadow_attenuation;
#endif
}
