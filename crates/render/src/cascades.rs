//! Cascaded shadow map fitting: split the camera frustum, fit each slice with a bounding sphere,
//! and build a texel-snapped orthographic light projection around it.
//!
//! Fitting a sphere (rather than the slice's tight bounds) keeps each cascade's size constant as
//! the camera turns, and snapping the sphere's centre to whole shadow-map texels in light space
//! keeps edges from shimmering as it moves; together shadows neither swim nor change size.

use glam::{Mat4, Vec3, Vec4Swizzles};
use penumbra_scene::{Camera, Projection, ShadowSettings};

/// One fitted cascade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cascade {
    /// World to light view (rotation about the snapped centre).
    pub view: Mat4,
    /// Light view to clip (orthographic, reversed Z: the side towards the light is depth 1).
    pub projection: Mat4,
    /// `projection * view`.
    pub view_projection: Mat4,
    /// World to shadow-map texture space: uv in xy (v down), depth in z.
    pub world_to_shadow: Mat4,
    /// `world_to_shadow` after the light's rotation, which every cascade shares: texture space
    /// = `light_rotation(direction) * world * light_scale + light_offset`. The shader rotates a
    /// pixel into light space once and reaches any cascade with one multiply-add.
    pub light_scale: Vec3,
    /// See `light_scale`.
    pub light_offset: Vec3,
    /// The snapped sphere centre in light space (`light_rotation(direction) * center`).
    pub center_light_space: Vec3,
    /// Snapped sphere centre, world space.
    pub center: Vec3,
    /// Sphere radius = half the projection's width, metres.
    pub radius: f32,
    /// Radius used to select this cascade in the shader: `radius` less the filter margin, so
    /// the widest soft-filter kernel never samples past the map's edge.
    pub selection_radius: f32,
    /// World-space size of one shadow-map texel.
    pub texel_size: f32,
    /// Camera-space distance range of the frustum slice this cascade covers.
    pub slice: (f32, f32),
}

/// Extra extent behind each cascade sphere (away from the light), in texels, covering the
/// receiver depth bias.
const FAR_MARGIN_TEXELS: f32 = 4.0;
/// Texels kept between a cascade's selection sphere and the map edge: the 7x7 tent reaches
/// 3.5 texels, plus one for the bilinear footprint.
const FILTER_MARGIN_TEXELS: f32 = 4.5;

/// A rotation-only world-to-light matrix: the light looks along `direction` (which it travels).
pub fn light_rotation(direction: Vec3) -> Mat4 {
    let up = if direction.y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    Mat4::look_to_rh(Vec3::ZERO, direction, up)
}

/// Camera-space far distance of each cascade: `splits` fractions of the shadow distance (which
/// is clamped to the camera's far plane), the last cascade ending at the shadow distance.
pub fn cascade_far_distances(settings: &ShadowSettings, camera_far: f32) -> Vec<f32> {
    let (fars, count) = far_distances(settings, camera_far);
    fars[..count].to_vec()
}

/// [`cascade_far_distances`] without allocating: the distances and how many there are.
fn far_distances(settings: &ShadowSettings, camera_far: f32) -> ([f32; 4], usize) {
    let distance = settings.distance.min(camera_far);
    let count = settings.cascade_count.clamp(1, 4) as usize;
    let mut fars = [distance; 4];
    for (far, split) in fars.iter_mut().zip(settings.splits.iter().take(count - 1)) {
        *far = split * distance;
    }
    // Fewer splits than cascades: the last far is the shadow distance, as before.
    let given = settings.splits.len().min(count - 1);
    fars[given] = distance;
    (fars, given + 1)
}

/// The 8 world-space corners of the camera frustum between view distances `near` and `far`.
fn slice_corners(camera: &Camera, aspect: f32, near: f32, far: f32) -> [Vec3; 8] {
    let inverse_view = camera.view_matrix().inverse();
    let (half_w_per_z, half_h_per_z, ortho) = match camera.projection {
        Projection::Perspective { fov_y_degrees, .. } => {
            let t = (fov_y_degrees.to_radians() * 0.5).tan();
            (t * aspect, t, None)
        }
        Projection::Orthographic { size, .. } => (0.0, 0.0, Some((size * aspect, size))),
    };
    let mut corners = [Vec3::ZERO; 8];
    for (i, z) in [near, far].into_iter().enumerate() {
        let (hw, hh) = ortho.unwrap_or((half_w_per_z * z, half_h_per_z * z));
        for (j, (sx, sy)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
            .into_iter()
            .enumerate()
        {
            corners[i * 4 + j] = inverse_view.transform_point3(Vec3::new(sx * hw, sy * hh, -z));
        }
    }
    corners
}

/// Bounding sphere of a frustum slice. The centre lies on the view axis (the mean of a symmetric
/// slice's corners) and the radius depends only on the slice's shape, so neither changes as the
/// camera turns.
fn slice_sphere(corners: &[Vec3; 8]) -> (Vec3, f32) {
    let center = corners.iter().copied().sum::<Vec3>() / 8.0;
    let radius = corners
        .iter()
        .map(|c| c.distance(center))
        .fold(0.0, f32::max);
    // Quantize the radius so float noise between frames cannot change the cascade's size.
    let radius = (radius * 16.0).ceil() / 16.0;
    (center, radius)
}

/// Fits cascades for a camera, light direction (the way it travels) and settings.
/// `towards_light_extent` (the light's shadow near plane, metres) extends each volume towards
/// the light beyond the sphere; casters nearer still are clamped onto the near plane.
pub fn fit_cascades(
    camera: &Camera,
    aspect: f32,
    light_direction: Vec3,
    settings: &ShadowSettings,
    towards_light_extent: f32,
) -> Vec<Cascade> {
    let mut cascades = Vec::with_capacity(4);
    fit_cascades_into(
        &mut cascades,
        camera,
        aspect,
        light_direction,
        settings,
        towards_light_extent,
    );
    cascades
}

/// [`fit_cascades`] into `out` (cleared first), allocating nothing once `out` holds four: the
/// per-frame path.
pub fn fit_cascades_into(
    out: &mut Vec<Cascade>,
    camera: &Camera,
    aspect: f32,
    light_direction: Vec3,
    settings: &ShadowSettings,
    towards_light_extent: f32,
) {
    out.clear();
    let (camera_near, camera_far) = camera.near_far();
    let rotation = light_rotation(light_direction);
    let inverse_rotation = rotation.inverse();
    let resolution = settings.resolution as f32;
    let mut near = camera_near;
    let (fars, count) = far_distances(settings, camera_far);
    out.extend(fars[..count].iter().map(|&far| {
        let (center, radius) = slice_sphere(&slice_corners(camera, aspect, near, far));
        let texel_size = 2.0 * radius / resolution;
        // Snap the centre to whole texels in the light's view plane.
        let light_space = rotation.transform_point3(center);
        let snapped = Vec3::new(
            (light_space.x / texel_size).round() * texel_size,
            (light_space.y / texel_size).round() * texel_size,
            light_space.z,
        );
        let snapped_center = inverse_rotation.transform_point3(snapped);
        let view = Mat4::from_translation(-snapped) * rotation;
        let far_extent = radius + FAR_MARGIN_TEXELS * texel_size;
        let near_extent = radius + towards_light_extent.max(0.0);
        // Reversed Z: view z = +near_extent (towards the light) maps to depth 1,
        // z = -far_extent to 0 (glam maps z = -near_arg to 0 and z = -far_arg to 1).
        let projection =
            Mat4::orthographic_rh(-radius, radius, -radius, radius, far_extent, -near_extent);
        let view_projection = projection * view;
        let clip_to_texture = Mat4::from_cols_array(&[
            0.5, 0.0, 0.0, 0.0, //
            0.0, -0.5, 0.0, 0.0, //
            0.0, 0.0, 1.0, 0.0, //
            0.5, 0.5, 0.0, 1.0,
        ]);
        let world_to_shadow = clip_to_texture * view_projection;
        // The rotation is orthonormal, so its inverse is exact; what remains after it is a
        // per-axis scale and an offset (an orthographic projection of a translated frame).
        let after_rotation = world_to_shadow * inverse_rotation;
        let cascade = Cascade {
            view,
            projection,
            view_projection,
            world_to_shadow,
            light_scale: Vec3::new(
                after_rotation.x_axis.x,
                after_rotation.y_axis.y,
                after_rotation.z_axis.z,
            ),
            light_offset: after_rotation.w_axis.xyz(),
            center_light_space: Vec3::new(snapped.x, snapped.y, light_space.z),
            center: snapped_center,
            radius,
            selection_radius: (radius - FILTER_MARGIN_TEXELS * texel_size).max(radius * 0.5),
            texel_size,
            slice: (near, far),
        };
        near = far;
        cascade
    }));
}

/// Whether a world-space sphere (a caster's bounds) can cast into a cascade: it overlaps the
/// cascade's square in the light's view plane and is not wholly behind its far side. Towards the
/// light the volume is unbounded, since near casters are clamped onto the near plane.
pub fn caster_reaches_cascade(cascade: &Cascade, center: Vec3, radius: f32) -> bool {
    let p = cascade.view.transform_point3(center);
    let reach = cascade.radius + radius;
    let far_side = -(cascade.radius + FAR_MARGIN_TEXELS * cascade.texel_size);
    p.x.abs() <= reach && p.y.abs() <= reach && p.z + radius >= far_side
}

/// Shadow-map texel coordinates of a world point in a cascade (for tests and debugging).
pub fn world_to_texel(cascade: &Cascade, resolution: u32, p: Vec3) -> glam::Vec2 {
    let t = cascade.world_to_shadow * p.extend(1.0);
    t.xy() * resolution as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    fn camera(position: Vec3, yaw_degrees: f32) -> Camera {
        Camera {
            target: None,
            position,
            rotation: Quat::from_rotation_y(yaw_degrees.to_radians()) * Quat::from_rotation_x(-0.4),
            projection: Projection::Perspective {
                fov_y_degrees: 45.0,
                near: 0.1,
                far: 100.0,
            },
        }
    }

    fn settings() -> ShadowSettings {
        ShadowSettings {
            resolution: 2048,
            cascade_count: 4,
            splits: vec![0.1, 0.24, 0.5],
            blend: 0.1,
            distance: 50.0,
            fade: 0.1,
            filter: penumbra_scene::ShadowFilter::Medium,
            depth_format: penumbra_scene::ShadowDepthFormat::Depth16,
            additional_atlas: 2048,
        }
    }

    // The rounded value the expected cascades were computed with.
    #[allow(clippy::approx_constant)]
    fn light() -> Vec3 {
        Vec3::new(-1.0, -1.41421, -1.0).normalize()
    }

    #[test]
    fn far_distances_follow_splits() {
        assert_eq!(
            cascade_far_distances(&settings(), 100.0),
            vec![5.0, 12.0, 25.0, 50.0]
        );
        // The shadow distance is clamped to the camera's far plane.
        let clamped = cascade_far_distances(&settings(), 20.0);
        for (got, want) in clamped.iter().zip([2.0, 4.8, 10.0, 20.0]) {
            assert!((got - want).abs() < 1e-5, "{clamped:?}");
        }
    }

    #[test]
    fn light_space_scale_and_offset_equal_the_cascade_matrix() {
        // Oblique and straight-down lights, points inside and far outside the cascades.
        for direction in [
            light(),
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.3, -0.2, 0.9),
        ] {
            let cam = camera(Vec3::new(2.0, 6.0, 14.0), 27.0);
            let rotation = light_rotation(direction);
            for c in fit_cascades(&cam, 16.0 / 9.0, direction, &settings(), 0.2) {
                let center = rotation.transform_point3(c.center);
                assert!(center.distance(c.center_light_space) < 1e-4);
                for p in [
                    c.center,
                    c.center + Vec3::new(c.radius, -0.5 * c.radius, 0.25 * c.radius),
                    Vec3::new(-40.0, 3.0, 25.0),
                ] {
                    let by_matrix = c.world_to_shadow.transform_point3(p);
                    let by_scale = rotation.transform_point3(p) * c.light_scale + c.light_offset;
                    assert!(
                        by_matrix.distance(by_scale) < 1e-4,
                        "{p}: {by_matrix} by the matrix, {by_scale} by scale and offset"
                    );
                }
            }
        }
    }

    #[test]
    fn sphere_contains_slice_and_size_ignores_rotation() {
        for yaw in [0.0, 33.0, 90.0, 181.0] {
            let cam = camera(Vec3::new(0.0, 6.0, 14.0), yaw);
            let cascades = fit_cascades(&cam, 16.0 / 9.0, light(), &settings(), 0.2);
            let reference = fit_cascades(
                &camera(Vec3::new(0.0, 6.0, 14.0), 0.0),
                16.0 / 9.0,
                light(),
                &settings(),
                0.2,
            );
            for (c, r) in cascades.iter().zip(&reference) {
                assert_eq!(
                    c.radius, r.radius,
                    "cascade size must not change when the camera turns"
                );
                for corner in slice_corners(&cam, 16.0 / 9.0, c.slice.0, c.slice.1) {
                    assert!(corner.distance(c.center) <= c.radius + c.texel_size * 1.5);
                }
            }
        }
    }

    #[test]
    fn projection_moves_in_whole_texels_as_camera_moves() {
        let base = fit_cascades(
            &camera(Vec3::new(0.0, 6.0, 14.0), 10.0),
            1.5,
            light(),
            &settings(),
            0.2,
        );
        for step in 1..20 {
            let offset = Vec3::new(
                0.0137 * step as f32,
                0.005 * step as f32,
                -0.021 * step as f32,
            );
            let moved = fit_cascades(
                &camera(Vec3::new(0.0, 6.0, 14.0) + offset, 10.0),
                1.5,
                light(),
                &settings(),
                0.2,
            );
            for (a, b) in base.iter().zip(&moved) {
                assert_eq!(a.radius, b.radius);
                // A fixed world point's texel position shifts by whole texels only.
                let p = Vec3::new(1.3, 0.0, -2.7);
                let ta = world_to_texel(a, 2048, p);
                let tb = world_to_texel(b, 2048, p);
                let d = tb - ta;
                assert!(
                    (d.x - d.x.round()).abs() < 0.02 && (d.y - d.y.round()).abs() < 0.02,
                    "moved by {d:?} texels"
                );
            }
        }
    }

    #[test]
    fn depth_is_reversed_towards_the_light() {
        let c = fit_cascades(
            &camera(Vec3::new(0.0, 6.0, 14.0), 0.0),
            1.5,
            light(),
            &settings(),
            0.2,
        )[0];
        let toward_light = c.center - light() * c.radius * 0.9;
        let away = c.center + light() * c.radius * 0.9;
        let dn = (c.world_to_shadow * toward_light.extend(1.0)).z;
        let df = (c.world_to_shadow * away.extend(1.0)).z;
        assert!(dn > df && dn <= 1.0 && df >= 0.0, "near {dn} far {df}");
        let centre_uv = (c.world_to_shadow * c.center.extend(1.0)).xy();
        assert!((centre_uv - glam::Vec2::splat(0.5)).length() < 1e-4);
    }

    #[test]
    fn caster_culling() {
        let c = fit_cascades(
            &camera(Vec3::new(0.0, 6.0, 14.0), 0.0),
            1.5,
            light(),
            &settings(),
            0.2,
        )[0];
        assert!(caster_reaches_cascade(&c, c.center, 0.1));
        // Far towards the light: still casts (clamped onto the near plane).
        assert!(caster_reaches_cascade(&c, c.center - light() * 100.0, 0.1));
        // Far behind, away from the light: cannot cast into it.
        assert!(!caster_reaches_cascade(&c, c.center + light() * 100.0, 0.1));
        // Off to the side.
        let side = c
            .view
            .inverse()
            .transform_point3(Vec3::new(c.radius * 3.0, 0.0, 0.0));
        assert!(!caster_reaches_cascade(&c, side, 0.1));
    }
}
