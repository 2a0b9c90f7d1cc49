#define_import_path penumbra::lights

// Additional lights (point, spot, directional) and the clustered light list, after URP's
// RealtimeLights.hlsl and its Forward+ cluster lookup. The renderer fills three storage buffers
// every frame (crates/render/src/lights.rs): the lights, URP's _AdditionalLights* arrays as one
// struct each; the cluster grid, each cluster's range in the index list; and the index list.
// The shading-side API (get_additional_lights_count, get_additional_light, returning `Light`)
// is in penumbra::lighting.

#import penumbra::globals::frame

/// One additional light, as URP's _AdditionalLightsPosition/Color/Attenuation/SpotDir hold it.
/// Must match `GpuLight` in crates/render/src/lights.rs.
struct AdditionalLightData {
    /// xyz: world position (w = 1) for point and spot lights; for directional lights the
    /// direction TOWARDS the light (w = 0), so `position.xyz - p * position.w` points to the
    /// light for every kind.
    position: vec4<f32>,
    /// rgb: colour x intensity, linear.
    color: vec4<f32>,
    /// x: 1 / range² (0 for directional: no range falloff); y: unused (URP's mobile fade);
    /// z, w: spot scale and offset (0, 1 for point and directional lights: no cone).
    attenuation: vec4<f32>,
    /// xyz: the spot's axis pointing back towards the light (URP's _AdditionalLightsSpotDir).
    spot_direction: vec4<f32>,
}

/// The cluster grid over the view frustum. Must match `ClusterHeader` in crates/render/src/lights.rs.
struct LightClusters {
    /// x, y: tiles across and down the screen; z: depth slices; w: 1 when slices are
    /// logarithmic in view depth (perspective cameras), 0 when linear (orthographic).
    dimensions: vec4<u32>,
    /// x, y: tile width and height in pixels; z, w: slice = floor(f(depth) * z + w), with
    /// f = log2 for logarithmic slices, else depth itself.
    params: vec4<f32>,
    /// Per cluster (x + tiles_x * (y + tiles_y * slice)): x = first entry in
    /// `additional_light_indices`, y = how many lights reach the cluster.
    ranges: array<vec2<u32>>,
}

@group(0) @binding(3) var<storage, read> additional_lights: array<AdditionalLightData>;
@group(0) @binding(4) var<storage, read> light_clusters: LightClusters;
@group(0) @binding(5) var<storage, read> additional_light_indices: array<u32>;

/// URP's HALF_MIN: squared distances are clamped to it before attenuation.
const HALF_MIN: f32 = 6.103515625e-5;

/// URP DistanceAttenuation: inverse square with the lightmapper's smooth range window,
/// (1 / d²) * saturate(1 - (d² * x)²)², where x = attenuation.x = 1 / range²
/// (0 for directional lights, which then get 1 / d² = 1 with d² = 1).
fn distance_attenuation(distance_sqr: f32, attenuation: vec2<f32>) -> f32 {
    let light_atten = 1.0 / distance_sqr;
    let factor = distance_sqr * attenuation.x;
    let smooth_factor = saturate(1.0 - factor * factor);
    return light_atten * smooth_factor * smooth_factor;
}

/// URP AngleAttenuation: saturate(dot(S, L) * scale + offset)², with S the spot's axis
/// towards the light, L the direction from the surface towards the light, and
/// (scale, offset) = (1 / max(0.001, cos(inner / 2) - cos(outer / 2)), -cos(outer / 2) * scale).
fn angle_attenuation(spot_direction: vec3<f32>, light_direction: vec3<f32>, spot_attenuation: vec2<f32>) -> f32 {
    let s_dot_l = dot(spot_direction, light_direction);
    let atten = saturate(s_dot_l * spot_attenuation.x + spot_attenuation.y);
    return atten * atten;
}

/// The pixel position (framebuffer coordinates, as a fragment's @builtin(position).xy) of a
/// world position seen by the frame's camera, for code that has no @builtin(position) at hand
/// (fragment_blinn_phong). z, w: clip z / w and w.
fn light_cluster_screen_position(position_ws: vec3<f32>) -> vec4<f32> {
    let clip = frame.view_projection * vec4<f32>(position_ws, 1.0);
    let ndc = clip.xy / clip.w;
    let pixel = vec2<f32>((ndc.x * 0.5 + 0.5) * frame.screen_size.x, (0.5 - ndc.y * 0.5) * frame.screen_size.y);
    return vec4<f32>(pixel, clip.z / clip.w, clip.w);
}

/// The cluster a pixel falls in: its tile from position_cs.xy (the fragment's
/// @builtin(position), pixels from the top-left), its depth slice from the view depth of
/// position_ws. Clamped to the grid.
fn light_cluster_index(position_ws: vec3<f32>, position_cs: vec4<f32>) -> u32 {
    let dims = light_clusters.dimensions;
    let params = light_clusters.params;
    let tile = vec2<u32>(max(position_cs.xy, vec2<f32>(0.0)) / params.xy);
    let x = min(tile.x, dims.x - 1u);
    let y = min(tile.y, dims.y - 1u);
    let depth = -(frame.view * vec4<f32>(position_ws, 1.0)).z;
    // select, not if: the slicing mode is a per-scene value (docs/shader-library.md's lavapipe note).
    let f = select(depth, log2(max(depth, 1e-6)), dims.w == 1u);
    let slice = u32(clamp(floor(f * params.z + params.w), 0.0, f32(dims.z - 1u)));
    return x + dims.x * (y + dims.y * slice);
}

/// How many additional lights reach cluster `cluster` (read from the cluster buffer, so a
/// loop bounded by it is per-pixel data, never a uniform alone).
fn light_cluster_light_count(cluster: u32) -> u32 {
    return light_clusters.ranges[cluster].y;
}

/// The index (into `additional_lights`) of the i-th light of cluster `cluster`.
fn light_cluster_light_index(cluster: u32, i: u32) -> u32 {
    return additional_light_indices[light_clusters.ranges[cluster].x + i];
}

/// A heat colour for a light count (--debug-view light-clusters): black for 0, then blue (1)
/// through green (16) to red (32 or more).
fn light_cluster_debug_color(count: u32) -> vec3<f32> {
    let t = saturate(f32(count) / 32.0);
    let low = mix(vec3<f32>(0.0, 0.2, 1.0), vec3<f32>(0.0, 1.0, 0.2), saturate(t * 2.0));
    let color = mix(low, vec3<f32>(1.0, 0.1, 0.0), saturate(t * 2.0 - 1.0));
    return select(color, vec3<f32>(0.0), count == 0u);
}
