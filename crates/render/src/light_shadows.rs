//! Additional-light shadows, after URP's additional-light shadow atlas
//! (`AdditionalLightsShadowCasterPass`): every shadowed spot light renders its casters into one
//! square tile of a single depth texture, every shadowed point light into six (one per cube
//! face, each a 90° frustum widened by a guard band for filtering). The shader library's
//! `additional_light_realtime_shadow` (crates/shader/wgsl/shadows.wgsl) reads the tiles through
//! per-slice world-to-atlas matrices in a storage buffer.
//!
//! The layout: one slice per spot light and six per point light, sorted largest tile first
//! (then by light and face); when their area exceeds the atlas, every tile is halved until it
//! fits, as URP scales its requests down, with a warning; lights that still do not fit at
//! [`MIN_TILE_RESOLUTION`] cast no shadow, with a warning naming them. Power-of-two squares
//! sorted largest first fill a power-of-two atlas without gaps when placed along a Z-order
//! curve, so the area test alone decides whether they fit. Scene lights do not move, so the
//! layout and the lights' matrices are computed when the scene is prepared; what changes per
//! frame is each slice's caster list (casters culled against the slice's frustum and the
//! light's range; empty when the light's range is outside the camera's view).

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use penumbra_scene::{LightDesc, LightKind, ShadowFilter, ShadowSettings};

/// The most additional lights the per-light shadow table holds (the scene limit).
pub const MAX_SHADOW_LIGHTS: usize = penumbra_scene::lights::MAX_ADDITIONAL_LIGHTS;

/// The smallest tile the atlas scales a light down to; lights that do not fit at this size
/// cast no shadow.
pub const MIN_TILE_RESOLUTION: u32 = 32;

/// The cube faces a point light renders, in URP's `CubeMapFaceID` order: +X, -X, +Y, -Y, +Z, -Z.
pub const CUBE_FACES: [Vec3; 6] = [
    Vec3::X,
    Vec3::NEG_X,
    Vec3::Y,
    Vec3::NEG_Y,
    Vec3::Z,
    Vec3::NEG_Z,
];

/// Names of the cube faces, for captures and pass labels.
pub const CUBE_FACE_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/// The shadow near plane of an additional light, metres: 1 % of its range, between 1 mm and
/// 0.1 m (Unity's lights default to 0.1 to 0.2 m; a fixed fraction keeps depth precision the
/// same for small and large lights).
pub fn shadow_near_plane(range: f32) -> f32 {
    (range * 0.01).clamp(0.001, 0.1)
}

/// How far the soft filter of `filter` reaches from a sample, in texels (the tent's half
/// width; 1 for the single bilinear tap), which also scales the caster biases as
/// URP scales them by its kernel radius.
pub fn filter_radius_texels(filter: ShadowFilter) -> f32 {
    match filter {
        ShadowFilter::Hard => 1.0,
        ShadowFilter::Low => 2.0,
        ShadowFilter::Medium => 2.5,
        ShadowFilter::High => 3.5,
    }
}

/// Texels of guard band kept around a tile's own frustum, so a filter kernel centred on the
/// frustum's edge reads only this tile: the kernel's reach plus one texel of bilinear footprint.
pub fn guard_texels(filter: ShadowFilter) -> f32 {
    filter_radius_texels(filter) + 1.0
}

/// The half field of view (radians) of a slice whose own frustum has half angle `half_angle`,
/// widened so that frustum covers `resolution - 2 * guard` texels of the tile: the theoretical
/// guard angle URP's `GetPointLightShadowFrustumFovBiasInDegrees` approximates with a table.
pub fn widened_half_fov(half_angle: f32, resolution: u32, guard: f32) -> f32 {
    let r = resolution as f32;
    let inner = (r - 2.0 * guard).max(1.0);
    (half_angle.tan() * r / inner)
        .atan()
        .min(89.5f32.to_radians())
}

/// One slice of the atlas: a spot light's tile or one face of a point light.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowSlice {
    /// Index of the light in the scene's additional lights.
    pub light: usize,
    /// The cube face (index into [`CUBE_FACES`]) of a point light; `None` for a spot light.
    pub face: Option<usize>,
    /// The tile in atlas texels: x, y, size (square).
    pub rect: [u32; 3],
    /// The resolution the light asked for (before any scaling down).
    pub requested: u32,
    /// World to light view.
    pub view: Mat4,
    /// Light view to clip: perspective, reversed Z (the near plane at depth 1).
    pub projection: Mat4,
    /// `projection * view`.
    pub view_projection: Mat4,
    /// World to atlas texture space (homogeneous: divide by w): uv in xy (v down), reversed-Z
    /// depth in z.
    pub world_to_atlas: Mat4,
    /// The frustum's four side planes (xyz inward unit normal, w offset): a point p is inside
    /// when `dot(n, p) + w >= 0` for all four.
    pub planes: [Vec4; 4],
    /// The light's position.
    pub position: Vec3,
    /// The light's range (the frustum's far plane).
    pub range: f32,
    /// World-space depth and normal bias for the caster pass (URP `GetShadowBias`).
    pub bias: [f32; 2],
}

/// The atlas layout of a scene's shadowed additional lights.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasLayout {
    /// The atlas size in texels (square).
    pub size: u32,
    /// The slices, in atlas order (largest first). A light's slices are consecutive (a point
    /// light's in face order).
    pub slices: Vec<ShadowSlice>,
    /// Per light, the index of its first slice, if it has any.
    pub first_slice: Vec<Option<usize>>,
    /// Every tile was divided by this (1: as requested).
    pub scale_down: u32,
    /// What did not fit, for the user.
    pub warnings: Vec<String>,
}

/// The tile position of the `index`-th tile of size `tile` along a Z-order curve.
fn z_order(index: u32) -> (u32, u32) {
    // Even bits are x, odd bits are y.
    let compact = |mut v: u32| {
        v &= 0x5555_5555;
        v = (v | (v >> 1)) & 0x3333_3333;
        v = (v | (v >> 2)) & 0x0F0F_0F0F;
        v = (v | (v >> 4)) & 0x00FF_00FF;
        (v | (v >> 8)) & 0x0000_FFFF
    };
    (compact(index), compact(index >> 1))
}

/// A light's shadow slices: (light, face, requested resolution) for every shadowed point and
/// spot light, largest first, then by light and face.
fn requests(lights: &[LightDesc]) -> Vec<(usize, Option<usize>, u32)> {
    let mut requests = Vec::new();
    for (i, light) in lights.iter().enumerate() {
        if !light.shadows.enabled {
            continue;
        }
        let resolution = light.shadows.resolution.next_power_of_two();
        match light.kind {
            LightKind::Spot { .. } => requests.push((i, None, resolution)),
            LightKind::Point => requests.extend((0..6).map(|f| (i, Some(f), resolution))),
            LightKind::Directional => {}
        }
    }
    requests.sort_by_key(|&(light, face, resolution)| (std::cmp::Reverse(resolution), light, face));
    requests
}

/// Packs the shadowed point and spot lights of `lights` into an atlas of `settings`'
/// `additional_atlas` texels, with `settings.filter`'s guard band, and computes each slice's
/// matrices and biases. `scene_file` names the file in warnings.
pub fn layout_atlas(
    lights: &[LightDesc],
    settings: &ShadowSettings,
    scene_file: &str,
) -> AtlasLayout {
    let size = settings.additional_atlas.max(MIN_TILE_RESOLUTION);
    let requests = requests(lights);
    let mut warnings = Vec::new();
    let area = |scale: u32| -> u64 {
        requests
            .iter()
            .map(|&(_, _, r)| {
                let t = (r / scale).clamp(MIN_TILE_RESOLUTION, size) as u64;
                t * t
            })
            .sum()
    };
    let atlas_area = size as u64 * size as u64;
    let mut scale = 1u32;
    while area(scale) > atlas_area
        && requests
            .iter()
            .any(|&(_, _, r)| r / scale > MIN_TILE_RESOLUTION)
    {
        scale *= 2;
    }
    if scale > 1 {
        warnings.push(format!(
            "{scene_file}: the additional lights' {} shadow tiles ({} texels² in all) do not fit \
             the {size} x {size} shadow atlas, so every tile is scaled down to 1/{scale} of its \
             `shadow_resolution`, as URP does; raise `[shadows] additional_light_atlas`, lower \
             the lights' `shadow_resolution`, or turn `shadows` off on some lights",
            requests.len(),
            area(1),
        ));
    }
    let mut slices = Vec::with_capacity(requests.len());
    let mut first_slice = vec![None; lights.len()];
    let mut dropped = Vec::new();
    let mut used = 0u64;
    let mut start = 0;
    while start < requests.len() {
        // One light's slices at a time: a point light is shadowed with all six faces or none.
        let light = requests[start].0;
        let end = requests[start..]
            .iter()
            .position(|r| r.0 != light)
            .map_or(requests.len(), |n| start + n);
        let requested = requests[start].2;
        let tile = (requested / scale).clamp(MIN_TILE_RESOLUTION, size);
        let needed = (tile as u64 * tile as u64) * (end - start) as u64;
        if used + needed > atlas_area {
            dropped.push(lights[light].name.clone());
            start = end;
            continue;
        }
        first_slice[light] = Some(slices.len());
        for &(_, face, _) in &requests[start..end] {
            // `used` is a multiple of tile² (tiles are placed largest first, all powers of two).
            let (tx, ty) = z_order((used / (tile as u64 * tile as u64)) as u32);
            let rect = [tx * tile, ty * tile, tile];
            slices.push(slice(
                &lights[light],
                light,
                face,
                rect,
                requested,
                size,
                settings.filter,
            ));
            used += tile as u64 * tile as u64;
        }
        start = end;
    }
    if !dropped.is_empty() {
        warnings.push(format!(
            "{scene_file}: {} shadowed additional light{} ({}) do not fit the {size} x {size} \
             shadow atlas even at {MIN_TILE_RESOLUTION} texels a tile, and cast no shadow; raise \
             `[shadows] additional_light_atlas` or turn `shadows` off on some lights",
            dropped.len(),
            if dropped.len() == 1 { "" } else { "s" },
            dropped.join(", ")
        ));
    }
    AtlasLayout {
        size,
        slices,
        first_slice,
        scale_down: scale,
        warnings,
    }
}

/// The matrices, planes and biases of one slice.
fn slice(
    light: &LightDesc,
    index: usize,
    face: Option<usize>,
    rect: [u32; 3],
    requested: u32,
    atlas: u32,
    filter: ShadowFilter,
) -> ShadowSlice {
    let resolution = rect[2];
    let guard = guard_texels(filter);
    let (direction, own_half_angle) = match (light.kind, face) {
        (LightKind::Spot { outer_angle, .. }, _) => {
            (light.direction, (outer_angle * 0.5).to_radians())
        }
        (_, Some(f)) => (CUBE_FACES[f], std::f32::consts::FRAC_PI_4),
        _ => (light.direction, std::f32::consts::FRAC_PI_4),
    };
    let half_fov = widened_half_fov(own_half_angle, resolution, guard);
    let up = if direction.y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let view = Mat4::look_to_rh(light.position, direction, up);
    let near = shadow_near_plane(light.range);
    // glam's `_rh` perspective maps near to 0 and far to 1; swapped planes give reversed Z.
    let projection = Mat4::perspective_rh(2.0 * half_fov, 1.0, light.range, near);
    let view_projection = projection * view;
    // Clip to the tile's texture coordinates: uv = offset + (ndc * (0.5, -0.5) + 0.5) * scale,
    // written on homogeneous coordinates (the shader divides by w).
    let n = atlas as f32;
    let scale = resolution as f32 / n;
    let offset = (rect[0] as f32 / n, rect[1] as f32 / n);
    let clip_to_tile = Mat4::from_cols_array(&[
        0.5 * scale,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.5 * scale,
        0.0,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        offset.0 + 0.5 * scale,
        offset.1 + 0.5 * scale,
        0.0,
        1.0,
    ]);
    let row = |i: usize| {
        Vec4::new(
            view_projection.x_axis[i],
            view_projection.y_axis[i],
            view_projection.z_axis[i],
            view_projection.w_axis[i],
        )
    };
    let normalized = |p: Vec4| p / p.truncate().length().max(1e-12);
    let planes = [
        normalized(row(3) + row(0)),
        normalized(row(3) - row(0)),
        normalized(row(3) + row(1)),
        normalized(row(3) - row(1)),
    ];
    // URP GetShadowBias for punctual lights: the frustum's half width at the light's range over
    // the tile's resolution is the texel size, scaled by the filter's kernel radius.
    let texel = half_fov.tan() * light.range / resolution as f32;
    let kernel = filter_radius_texels(filter);
    ShadowSlice {
        light: index,
        face,
        rect,
        requested,
        view,
        projection,
        view_projection,
        world_to_atlas: clip_to_tile * view_projection,
        planes,
        position: light.position,
        range: light.range,
        bias: [
            light.shadows.depth_bias * texel * kernel,
            light.shadows.normal_bias * texel * kernel,
        ],
    }
}

/// The six planes of a reversed-Z view-projection's frustum (xyz inward unit normal, w offset):
/// left, right, bottom, top, far (clip z = 0) and near (clip z = w).
pub fn frustum_planes(view_projection: &Mat4) -> [Vec4; 6] {
    let row = |i: usize| {
        Vec4::new(
            view_projection.x_axis[i],
            view_projection.y_axis[i],
            view_projection.z_axis[i],
            view_projection.w_axis[i],
        )
    };
    let normalized = |p: Vec4| p / p.truncate().length().max(1e-12);
    [
        normalized(row(3) + row(0)),
        normalized(row(3) - row(0)),
        normalized(row(3) + row(1)),
        normalized(row(3) - row(1)),
        normalized(row(2)),
        normalized(row(3) - row(2)),
    ]
}

/// Whether a sphere is not wholly outside any of `planes` (conservative: a sphere near a
/// frustum corner may pass).
pub fn sphere_in_frustum(planes: &[Vec4], center: Vec3, radius: f32) -> bool {
    planes
        .iter()
        .all(|p| p.truncate().dot(center) + p.w >= -radius)
}

/// Whether a caster's bounding sphere can cast into a slice: it meets the light's range sphere
/// (nothing beyond the range is lit, and a caster outside it cannot stand between the light and
/// a lit point) and is not wholly outside one of the frustum's side planes. Casters between
/// the light and the near plane still count: they are clamped onto it.
pub fn caster_reaches_slice(slice: &ShadowSlice, center: Vec3, radius: f32) -> bool {
    center.distance(slice.position) <= slice.range + radius
        && sphere_in_frustum(&slice.planes, center, radius)
}

/// Per-light values the shader reads (`AdditionalLightShadows` in shadows.wgsl): the atlas
/// size, the distance fade, and per light (strength, filter quality, 1 for point lights, first
/// slice or -1), as URP's `_AdditionalShadowParams`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct GpuShadowHeader {
    atlas_size: [f32; 4],
    fade: [f32; 4],
    params: [[f32; 4]; MAX_SHADOW_LIGHTS],
}

/// One slice as the shader reads it (`AdditionalShadowSlice` in shadows.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct GpuShadowSlice {
    world_to_shadow: [[f32; 4]; 4],
    /// The tile in atlas uv, shrunk by half a texel: (min u, min v, max u, max v).
    tile: [f32; 4],
}

/// URP's shadow distance fade (`GetMainLightShadowFade`, which URP's `AdditionalLightShadow`
/// also applies): (scale, bias) with fade = saturate(d² * scale + bias), 1 at the shadow distance.
pub(crate) fn shadow_fade_params(settings: &ShadowSettings, camera_far: f32) -> (f32, f32) {
    let max_distance = settings.distance.min(camera_far);
    let max_sq = max_distance * max_distance;
    let fade_start = max_distance * (1.0 - settings.fade.clamp(0.0, 1.0));
    let fade_start_sq = fade_start * fade_start;
    if max_sq > fade_start_sq {
        let scale = 1.0 / (max_sq - fade_start_sq);
        (scale, -fade_start_sq * scale)
    } else {
        (0.0, -1.0)
    }
}

/// The atlas, the slice buffer and the per-slice caster lists of a scene.
pub(crate) struct LightShadowResources {
    /// The layout (slices in atlas order).
    pub(crate) layout: AtlasLayout,
    /// The atlas texture, when some light has a slice.
    pub(crate) atlas: Option<wgpu::Texture>,
    /// The atlas's view as a render target.
    pub(crate) target: Option<wgpu::TextureView>,
    /// The header and slices buffer (binding 13).
    pub(crate) buffer: wgpu::Buffer,
    /// Per slice, the casters that reach it this frame.
    pub(crate) lists: Vec<crate::passes::DrawList>,
    /// Per slice, its pass label ("shadow: lamp +X").
    pub(crate) labels: Vec<String>,
}

/// The atlas and slice-buffer bindings of the frame layout (group 0).
pub(crate) const ATLAS_BINDING: u32 = 12;
/// See [`ATLAS_BINDING`].
pub(crate) const SLICES_BINDING: u32 = 13;

/// The frame-layout entries: 12 the atlas (a depth 2D array, one layer), 13 the header and
/// slices (read-only storage).
pub(crate) fn frame_layout_entries() -> [wgpu::BindGroupLayoutEntry; 2] {
    [
        wgpu::BindGroupLayoutEntry {
            binding: ATLAS_BINDING,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: SLICES_BINDING,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        },
    ]
}

impl LightShadowResources {
    /// Lays out the atlas, creates it (in `format`, with `layers` layers: GL samples arrays
    /// only with two or more) and writes the slice buffer.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lights: &[LightDesc],
        settings: &ShadowSettings,
        camera_far: f32,
        format: wgpu::TextureFormat,
        layers: u32,
        draw_count: usize,
        scene_file: &str,
    ) -> LightShadowResources {
        let layout = layout_atlas(lights, settings, scene_file);
        let atlas = (!layout.slices.is_empty()).then(|| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some("additional light shadow atlas"),
                size: wgpu::Extent3d {
                    width: layout.size,
                    height: layout.size,
                    depth_or_array_layers: layers.max(1),
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        });
        let target = atlas.as_ref().map(|t| {
            t.create_view(&wgpu::TextureViewDescriptor {
                label: Some("additional light shadow atlas"),
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: 0,
                array_layer_count: Some(1),
                ..Default::default()
            })
        });
        let header_size = std::mem::size_of::<GpuShadowHeader>();
        let slice_size = std::mem::size_of::<GpuShadowSlice>();
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("additional light shadows"),
            size: (header_size + slice_size * layout.slices.len().max(1)) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut header = GpuShadowHeader::zeroed();
        let n = layout.size as f32;
        header.atlas_size = [1.0 / n, 1.0 / n, n, n];
        let (fade_scale, fade_bias) = shadow_fade_params(settings, camera_far);
        header.fade = [fade_scale, fade_bias, 0.0, 0.0];
        let quality = match settings.filter {
            ShadowFilter::Hard => 0.0,
            ShadowFilter::Low => 1.0,
            ShadowFilter::Medium => 2.0,
            ShadowFilter::High => 3.0,
        };
        for (params, (light, first)) in header
            .params
            .iter_mut()
            .zip(lights.iter().zip(&layout.first_slice))
        {
            *params = [
                light.shadows.strength,
                quality,
                if light.kind == LightKind::Point {
                    1.0
                } else {
                    0.0
                },
                first.map_or(-1.0, |f| f as f32),
            ];
        }
        queue.write_buffer(&buffer, 0, bytemuck::bytes_of(&header));
        let slices: Vec<GpuShadowSlice> = layout
            .slices
            .iter()
            .map(|s| {
                let [x, y, size] = s.rect;
                GpuShadowSlice {
                    world_to_shadow: s.world_to_atlas.to_cols_array_2d(),
                    tile: [
                        (x as f32 + 0.5) / n,
                        (y as f32 + 0.5) / n,
                        ((x + size) as f32 - 0.5) / n,
                        ((y + size) as f32 - 0.5) / n,
                    ],
                }
            })
            .collect();
        if !slices.is_empty() {
            queue.write_buffer(&buffer, header_size as u64, bytemuck::cast_slice(&slices));
        }
        let lists = layout
            .slices
            .iter()
            .map(|_| crate::passes::DrawList {
                draws: Vec::with_capacity(draw_count),
                first_instance: 0,
            })
            .collect();
        let labels = layout
            .slices
            .iter()
            .map(|s| match s.face {
                Some(f) => format!("shadow: {} {}", lights[s.light].name, CUBE_FACE_NAMES[f]),
                None => format!("shadow: {}", lights[s.light].name),
            })
            .collect();
        LightShadowResources {
            layout,
            atlas,
            target,
            buffer,
            lists,
            labels,
        }
    }

    /// The lights' shadow tiles as a frame capture lists them: per slice its light, face, tile
    /// (x, y, size in atlas texels) and requested resolution.
    pub(crate) fn capture_tiles(&self, lights: &[LightDesc]) -> serde_json::Value {
        self.layout
            .slices
            .iter()
            .map(|s| {
                serde_json::json!({
                    "light": lights.get(s.light).map(|l| l.name.clone()),
                    "face": s.face.map(|f| CUBE_FACE_NAMES[f]),
                    "tile": s.rect,
                    "requested_resolution": s.requested,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spot(name: &str, resolution: u32) -> LightDesc {
        let mut light = LightDesc::point(name, Vec3::new(0.0, 4.0, 0.0));
        light.kind = LightKind::Spot {
            inner_angle: 30.0,
            outer_angle: 60.0,
        };
        light.shadows.enabled = true;
        light.shadows.resolution = resolution;
        light
    }

    fn point(name: &str, resolution: u32) -> LightDesc {
        let mut light = LightDesc::point(name, Vec3::new(1.0, 3.0, -2.0));
        light.shadows.enabled = true;
        light.shadows.resolution = resolution;
        light
    }

    fn overlaps(a: [u32; 3], b: [u32; 3]) -> bool {
        a[0] < b[0] + b[2] && b[0] < a[0] + a[2] && a[1] < b[1] + b[2] && b[1] < a[1] + a[2]
    }

    fn check_disjoint_and_inside(layout: &AtlasLayout) {
        for (i, a) in layout.slices.iter().enumerate() {
            assert!(a.rect[0] + a.rect[2] <= layout.size && a.rect[1] + a.rect[2] <= layout.size);
            for b in &layout.slices[i + 1..] {
                assert!(
                    !overlaps(a.rect, b.rect),
                    "{:?} overlaps {:?}",
                    a.rect,
                    b.rect
                );
            }
        }
    }

    #[test]
    fn tiles_pack_largest_first_without_overlap() {
        let lights = vec![
            spot("small", 256),
            point("lamp", 512),
            spot("big", 1024),
            spot("unshadowed", 1024),
        ];
        let mut lights = lights;
        lights[3].shadows.enabled = false;
        let settings = ShadowSettings::default();
        let layout = layout_atlas(&lights, &settings, "s.toml");
        assert_eq!(layout.scale_down, 1);
        assert!(layout.warnings.is_empty());
        // 1 + 6 + 1 slices, the 1024 first, then the point light's six 512s, then the 256.
        let sizes: Vec<u32> = layout.slices.iter().map(|s| s.rect[2]).collect();
        assert_eq!(sizes, vec![1024, 512, 512, 512, 512, 512, 512, 256]);
        assert_eq!(layout.slices[0].light, 2);
        assert_eq!(layout.first_slice, vec![Some(7), Some(1), Some(0), None]);
        assert_eq!(layout.slices[0].rect, [0, 0, 1024]);
        assert_eq!(layout.slices[1].rect, [1024, 0, 512]);
        check_disjoint_and_inside(&layout);
    }

    #[test]
    fn too_many_tiles_scale_down_and_then_drop_lights() {
        // 8 point lights of 1024: 48 M texels² against a 2048² atlas (4 M): scaled by 4.
        let lights: Vec<LightDesc> = (0..8).map(|i| point(&format!("p{i}"), 1024)).collect();
        let settings = ShadowSettings::default();
        let layout = layout_atlas(&lights, &settings, "s.toml");
        assert_eq!(layout.scale_down, 4);
        assert!(layout.slices.iter().all(|s| s.rect[2] == 256));
        assert_eq!(layout.slices.len(), 48);
        assert_eq!(layout.warnings.len(), 1);
        assert!(layout.warnings[0].contains("1/4"), "{}", layout.warnings[0]);
        check_disjoint_and_inside(&layout);

        // A 256 atlas holds 64 tiles of 32: ten point lights (60 tiles), the eleventh dropped.
        let settings = ShadowSettings {
            additional_atlas: 256,
            ..ShadowSettings::default()
        };
        let lights: Vec<LightDesc> = (0..11).map(|i| point(&format!("p{i}"), 64)).collect();
        let layout = layout_atlas(&lights, &settings, "s.toml");
        assert_eq!(layout.slices.len(), 60);
        assert_eq!(layout.first_slice[10], None);
        assert!(
            layout.warnings.iter().any(|w| w.contains("(p10)")),
            "{:?}",
            layout.warnings
        );
        check_disjoint_and_inside(&layout);
    }

    #[test]
    fn slice_matrices_put_the_light_axis_at_the_tile_centre() {
        let lights = vec![spot("s", 512), point("p", 256)];
        let layout = layout_atlas(&lights, &ShadowSettings::default(), "s.toml");
        let n = layout.size as f32;
        for s in &layout.slices {
            let light = &lights[s.light];
            let axis = match s.face {
                Some(f) => CUBE_FACES[f],
                None => light.direction,
            };
            let p = light.position + axis * (light.range * 0.5);
            let t = s.world_to_atlas * p.extend(1.0);
            let uv = t.truncate() / t.w;
            let centre_x = (s.rect[0] as f32 + s.rect[2] as f32 * 0.5) / n;
            let centre_y = (s.rect[1] as f32 + s.rect[2] as f32 * 0.5) / n;
            assert!(
                (uv.x - centre_x).abs() < 1e-4 && (uv.y - centre_y).abs() < 1e-4,
                "{uv}"
            );
            assert!(uv.z > 0.0 && uv.z < 1.0);
            // Nearer the light is nearer depth 1 (reversed Z).
            let q = light.position + axis * (light.range * 0.1);
            let tq = s.world_to_atlas * q.extend(1.0);
            assert!(tq.z / tq.w > uv.z);
            assert!(caster_reaches_slice(s, p, 0.1));
            // Behind the light's face, and beyond its range: culled.
            assert!(!caster_reaches_slice(s, light.position - axis * 2.0, 0.1));
            assert!(!caster_reaches_slice(
                s,
                light.position + axis * (light.range + 1.0),
                0.5
            ));
        }
    }

    #[test]
    fn point_faces_cover_every_direction_with_the_guard_band() {
        let lights = vec![point("p", 256)];
        let layout = layout_atlas(&lights, &ShadowSettings::default(), "s.toml");
        let guard = guard_texels(ShadowSettings::default().filter);
        // Directions near a face's corner (the major axis decides the face) land inside that
        // face's tile at least `guard` texels from its edge.
        for d in [
            Vec3::new(1.0, 0.999, 0.999),
            Vec3::new(-0.2, 1.0, -0.999),
            Vec3::new(0.5, -0.3, -1.0),
        ] {
            let a = d.abs();
            let face = if a.x >= a.y && a.x >= a.z {
                if d.x > 0.0 {
                    0
                } else {
                    1
                }
            } else if a.y >= a.z {
                if d.y > 0.0 {
                    2
                } else {
                    3
                }
            } else if d.z > 0.0 {
                4
            } else {
                5
            };
            let s = &layout.slices[face];
            let p = lights[0].position + d.normalize() * 3.0;
            let t = s.world_to_atlas * p.extend(1.0);
            let texel = glam::Vec2::new(t.x / t.w, t.y / t.w) * layout.size as f32;
            let lo = glam::Vec2::new(s.rect[0] as f32, s.rect[1] as f32) + guard - 0.01;
            let hi = glam::Vec2::new(
                (s.rect[0] + s.rect[2]) as f32,
                (s.rect[1] + s.rect[2]) as f32,
            ) - guard
                + 0.01;
            assert!(
                texel.x >= lo.x && texel.y >= lo.y && texel.x <= hi.x && texel.y <= hi.y,
                "{d}: {texel} not in {lo}..{hi}"
            );
        }
    }
}
