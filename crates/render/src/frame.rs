//! The CPU work of a frame: frame uniforms, cascades, caster culling, draw order and the object
//! buffer. Everything writes into buffers sized when the scene was prepared, so a steady-state
//! frame allocates nothing (checked by a test).

use bytemuck::Zeroable;
use glam::Vec3;
use penumbra_scene::{Camera, Projection, ShadowFilter};

use crate::cascades::{caster_reaches_cascade, fit_cascades_into, light_rotation};
use crate::light_shadows::{caster_reaches_slice, filter_radius_texels};
use crate::passes::DrawList;
use crate::resources::{Draw, SceneResources};
use crate::uniforms::{FrameUniforms, MAX_CASCADES};

impl SceneResources {
    /// Recomputes the frame's uniforms, cascades, caster lists, draw order and object buffer,
    /// and writes them to the GPU.
    pub fn prepare_frame(&mut self, queue: &wgpu::Queue) {
        self.update_frame();
        for (slot, uniforms) in self.frame_uniforms.iter().enumerate() {
            queue.write_buffer(
                &self.frame.buffer,
                slot as u64 * self.frame.slot,
                bytemuck::bytes_of(uniforms),
            );
        }
        let used = &self.objects.staging;
        if !used.is_empty() {
            queue.write_buffer(&self.objects.buffer, 0, bytemuck::cast_slice(used));
        }
        if !self.prepared.lights.is_empty() {
            self.lights.write(queue);
        }
        if let (Some(ssao), Some(forward)) = (&self.ssao, self.frame_uniforms.first()) {
            ssao.write(
                queue,
                glam::Mat4::from_cols_array_2d(&forward.view),
                glam::Mat4::from_cols_array_2d(&forward.projection),
            );
        }
        if let (Some(sky), Some(forward)) = (&self.environment.skybox, self.frame_uniforms.first())
        {
            let matrix = crate::environment::clip_to_direction(
                &glam::Mat4::from_cols_array_2d(&forward.view),
                &glam::Mat4::from_cols_array_2d(&forward.projection),
                forward.camera_params[2] > 0.5,
            );
            queue.write_buffer(
                &sky.buffer,
                0,
                bytemuck::cast_slice(&matrix.to_cols_array()),
            );
        }
    }

    /// Penumbra's own per-frame work, on the CPU only: frame uniforms, cascades, culling, draw
    /// order and object packing, into storage sized when the scene was prepared (so it
    /// allocates nothing; wgpu's buffer writes come after, in [`SceneResources::prepare_frame`]).
    pub fn update_frame(&mut self) {
        self.write_frame_uniforms();
        self.build_draw_lists();
        self.lights.update(
            &self.prepared.scene.camera,
            self.options.width,
            self.options.height,
            &self.prepared.lights,
        );
        self.pack_shadow_inputs();
    }

    /// Packs everything the caster passes read into `shadow_reuse.inputs`, so a frame can tell
    /// whether the shadow map already holds its result (see `RenderOptions::reuse_shadow_maps`).
    fn pack_shadow_inputs(&mut self) {
        let reuse = &mut self.shadow_reuse;
        let inputs = &mut reuse.inputs;
        inputs.clear();
        inputs.extend_from_slice(&reuse.material_epoch.to_le_bytes());
        // The cascades' slots and lists, then the atlas slices' (slots after MAX_CASCADES).
        let cascades = self
            .cascade_lists
            .iter()
            .enumerate()
            .take(self.cascades.len())
            .map(|(i, list)| (1 + i, list));
        let slices = self
            .light_shadows
            .lists
            .iter()
            .enumerate()
            .map(|(i, list)| (1 + MAX_CASCADES + i, list));
        for (slot_index, list) in cascades.chain(slices) {
            let mut slot = self.frame_uniforms[slot_index];
            if !reuse.casters_read_time {
                // Both time fields change every frame of a moving clock.
                slot.time = [0.0; 4];
                slot.smooth_delta = [0.0; 4];
            }
            inputs.extend_from_slice(bytemuck::bytes_of(&slot));
            inputs.extend_from_slice(&(list.draws.len() as u32).to_le_bytes());
            for (k, &d) in list.draws.iter().enumerate() {
                let draw = &self.draws[d as usize];
                let pipeline = draw.caster.map_or(u32::MAX, |(_, p)| p as u32);
                for value in [d, pipeline, draw.material as u32, draw.mesh as u32] {
                    inputs.extend_from_slice(&value.to_le_bytes());
                }
                let object = &self.objects.staging[list.first_instance as usize + k];
                inputs.extend_from_slice(bytemuck::bytes_of(object));
            }
        }
    }

    /// Whether this frame's caster passes would draw exactly what the shadow map holds.
    pub(crate) fn shadow_map_current(&self) -> bool {
        let reuse = &self.shadow_reuse;
        self.options.reuse_shadow_maps
            && self.has_shadow_maps()
            && reuse.map_complete.get()
            && reuse.inputs == reuse.drawn_from
    }

    /// Records that the caster passes were just drawn, completely, from this frame's inputs.
    pub(crate) fn shadow_map_drawn(&mut self) {
        let reuse = &mut self.shadow_reuse;
        reuse.drawn_from.clear();
        reuse.drawn_from.extend_from_slice(&reuse.inputs);
        reuse.map_complete.set(true);
    }

    /// Frame uniforms: slot 0 for the forward pass, one slot per cascade for its casters.
    fn write_frame_uniforms(&mut self) {
        let scene = &self.prepared.scene;
        let aspect = self.options.width as f32 / self.options.height as f32;
        let view = scene.camera.view_matrix();
        let projection = scene.camera.projection_matrix(aspect);
        let view_projection = projection * view;
        let light = &scene.main_light;
        let towards_light = -light.direction.normalize();
        let color = light.color * light.intensity;
        let v4 = |v: Vec3| [v.x, v.y, v.z, 0.0];
        let shadows_on = light.shadows && self.shadow_map.is_some();

        self.cascades.clear();
        if shadows_on {
            fit_cascades_into(
                &mut self.cascades,
                &scene.camera,
                aspect,
                light.direction,
                &scene.shadows,
                light.shadow_near_plane,
            );
        }
        let resolution = scene.shadows.resolution as f32;
        let mut forward = FrameUniforms {
            view: view.to_cols_array_2d(),
            projection: projection.to_cols_array_2d(),
            view_projection: view_projection.to_cols_array_2d(),
            camera_position_ws: v4(scene.camera.position),
            main_light_direction: v4(towards_light),
            main_light_color: [color.x, color.y, color.z, 0.0],
            ambient_sky: v4(scene.ambient.sky),
            ambient_equator: v4(scene.ambient.equator),
            ambient_ground: v4(scene.ambient.ground),
            time: [self.time, self.time.sin(), self.time.cos(), self.delta_time],
            smooth_delta: [self.smooth_delta, 0.0, 0.0, 0.0],
            fog_color: match &scene.fog {
                Some(fog) => [fog.color.x, fog.color.y, fog.color.z, fog.mode_index()],
                None => [0.0; 4],
            },
            fog_params: scene.fog.as_ref().map(|f| f.params()).unwrap_or([0.0; 4]),
            screen_size: [
                self.options.width as f32,
                self.options.height as f32,
                1.0 / self.options.width as f32,
                1.0 / self.options.height as f32,
            ],
            shadow_light_direction: v4(towards_light),
            camera_direction_ws: v4(scene.camera.forward()),
            camera_params: camera_params(&scene.camera),
            camera_ortho_size: match scene.camera.projection {
                Projection::Orthographic { size, .. } => [size * aspect, size, 0.0, 0.0],
                Projection::Perspective { .. } => [0.0; 4],
            },
            ..FrameUniforms::zeroed()
        };
        if shadows_on {
            let quality = match scene.shadows.filter {
                ShadowFilter::Hard => 0.0,
                ShadowFilter::Low => 1.0,
                ShadowFilter::Medium => 2.0,
                ShadowFilter::High => 3.0,
            };
            forward.world_to_light = light_rotation(light.direction).to_cols_array_2d();
            for (i, c) in self.cascades.iter().enumerate() {
                forward.cascade_scale[i] = v4(c.light_scale);
                forward.cascade_offset[i] = v4(c.light_offset);
                let center = c.center_light_space;
                let radius_sq = c.selection_radius * c.selection_radius;
                forward.cascade_spheres[i] = [center.x, center.y, center.z, radius_sq];
            }
            // URP's fade: saturate(d² * scale + bias), reaching 1 at the shadow distance.
            let max_distance = scene.shadows.distance.min(scene.camera.near_far().1);
            let max_sq = max_distance * max_distance;
            let fade_start = max_distance * (1.0 - scene.shadows.fade.clamp(0.0, 1.0));
            let fade_start_sq = fade_start * fade_start;
            let (fade_scale, fade_bias) = if max_sq > fade_start_sq {
                let scale = 1.0 / (max_sq - fade_start_sq);
                (scale, -fade_start_sq * scale)
            } else {
                (0.0, -1.0)
            };
            forward.shadow_params = [
                light.shadow_strength,
                quality,
                self.cascades.len() as f32,
                1.0 / resolution,
            ];
            forward.shadow_fade = [fade_scale, fade_bias, scene.shadows.blend, resolution];
        }
        self.frame_uniforms[0] = forward;

        // Caster slots: the cascade's light view-projection and its biases in world units.
        let kernel = filter_radius_texels(scene.shadows.filter);
        for (i, c) in self.cascades.iter().enumerate() {
            let mut slot = forward;
            slot.view = c.view.to_cols_array_2d();
            slot.projection = c.projection.to_cols_array_2d();
            slot.view_projection = c.view_projection.to_cols_array_2d();
            slot.shadow_bias = [
                light.depth_bias * c.texel_size * kernel,
                light.normal_bias * c.texel_size * kernel,
                if self.clamp_casters_in_vertex {
                    1.0
                } else {
                    0.0
                },
                0.0,
            ];
            self.frame_uniforms[1 + i] = slot;
        }

        // Additional-light shadow slices: the slice's perspective view-projection, the light's
        // position with w = 1 (the caster bias then points each vertex towards it, URP's
        // _CASTING_PUNCTUAL_LIGHT_SHADOW), and its biases in world units.
        for (i, s) in self.light_shadows.layout.slices.iter().enumerate() {
            let mut slot = forward;
            slot.view = s.view.to_cols_array_2d();
            slot.projection = s.projection.to_cols_array_2d();
            slot.view_projection = s.view_projection.to_cols_array_2d();
            slot.shadow_light_direction = [s.position.x, s.position.y, s.position.z, 1.0];
            slot.shadow_bias = [
                s.bias[0],
                s.bias[1],
                if self.clamp_casters_in_vertex {
                    1.0
                } else {
                    0.0
                },
                0.0,
            ];
            self.frame_uniforms[1 + MAX_CASCADES + i] = slot;
        }
    }

    /// The forward lists (opaque by queue and front to back, transparent by queue and back to
    /// front), each cascade's casters grouped by pipeline, material and mesh (so they
    /// instance), and every listed draw's object values in list order.
    fn build_draw_lists(&mut self) {
        let draws = &self.draws;
        let eye = self.prepared.scene.camera.position;
        let settings = &self.prepared.scene.settings;
        let prepared_draws = &self.prepared.draws;
        // URP's Opaque and Transparent Layer Masks: objects outside them are left to features.
        let on_layer =
            |d: u32, mask: u32| mask & (1 << prepared_draws[d as usize].layer.min(31)) != 0;
        let forward = &mut self.forward_list.draws;
        forward.clear();
        forward.extend((0..draws.len() as u32).filter(|&d| {
            let draw = &draws[d as usize];
            draw.forward.is_some()
                && !draw.queue.is_transparent()
                && on_layer(d, settings.opaque_layer_mask)
        }));
        forward.sort_unstable_by(|&a, &b| {
            front_to_back(draws, eye, a, b, |d| {
                let draw = &draws[d as usize];
                (draw.forward, draw.material, draw.mesh)
            })
        });
        let transparent = &mut self.transparent_list.draws;
        transparent.clear();
        transparent.extend((0..draws.len() as u32).filter(|&d| {
            let draw = &draws[d as usize];
            draw.forward.is_some()
                && draw.queue.is_transparent()
                && on_layer(d, settings.transparent_layer_mask)
        }));
        transparent.sort_unstable_by(|&a, &b| back_to_front(draws, eye, a, b));
        // Front-to-back order matters little for depth-only casters: group them to instance.
        for (i, list) in self.cascade_lists.iter_mut().enumerate() {
            list.draws.clear();
            if let Some(cascade) = self.cascades.get(i) {
                list.draws.extend((0..draws.len() as u32).filter(|&d| {
                    let draw = &draws[d as usize];
                    draw.caster.is_some()
                        && caster_reaches_cascade(cascade, draw.center, draw.radius)
                }));
                list.draws.sort_unstable_by_key(|&d| {
                    let draw = &draws[d as usize];
                    (draw.caster, draw.material, draw.mesh, d)
                });
            }
        }

        // A light whose range lies wholly outside the camera's view lights no visible pixel, so
        // its slices draw nothing this frame (URP shadows only visible lights).
        let camera = &self.prepared.scene.camera;
        let aspect = self.options.width as f32 / self.options.height as f32;
        let view_frustum = crate::light_shadows::frustum_planes(
            &(camera.projection_matrix(aspect) * camera.view_matrix()),
        );
        for (list, slice) in self
            .light_shadows
            .lists
            .iter_mut()
            .zip(&self.light_shadows.layout.slices)
        {
            list.draws.clear();
            if !crate::light_shadows::sphere_in_frustum(&view_frustum, slice.position, slice.range)
            {
                continue;
            }
            list.draws.extend((0..draws.len() as u32).filter(|&d| {
                let draw = &draws[d as usize];
                draw.caster.is_some() && caster_reaches_slice(slice, draw.center, draw.radius)
            }));
            list.draws.sort_unstable_by_key(|&d| {
                let draw = &draws[d as usize];
                (draw.caster, draw.material, draw.mesh, d)
            });
        }

        // Render features: their filtered draws, opaque front to back, transparent back to
        // front (URP's common opaque and transparent sorting).
        for feature in &mut self.features {
            let list = &mut feature.list.draws;
            list.clear();
            list.extend(
                (0..draws.len() as u32).filter(|&d| feature.pipelines[d as usize].is_some()),
            );
            let pipelines = &feature.pipelines;
            match feature.queue {
                penumbra_scene::QueueFilter::Opaque => list.sort_unstable_by(|&a, &b| {
                    front_to_back(draws, eye, a, b, |d| {
                        (pipelines[d as usize], draws[d as usize].mesh)
                    })
                }),
                penumbra_scene::QueueFilter::Transparent => {
                    list.sort_unstable_by(|&a, &b| back_to_front(draws, eye, a, b))
                }
            }
        }

        let staging = &mut self.objects.staging;
        staging.clear();
        let mut place =
            |list: &mut DrawList, key: &dyn Fn(u32) -> (Option<usize>, usize, usize)| {
                list.first_instance = staging.len() as u32;
                // Shader Graph's Instance ID: the index within the instanced draw, counted over
                // the runs `passes::draw_list` batches (same pipeline, material and mesh). A
                // labelled or occlusion-queried recording draws them one by one but keeps these
                // values, so a capture shades exactly what the frame does.
                let mut index = 0u32;
                for (k, &d) in list.draws.iter().enumerate() {
                    if k > 0 && key(list.draws[k - 1]) != key(d) {
                        index = 0;
                    }
                    let mut object = draws[d as usize].object;
                    object.params[1] = index as f32;
                    staging.push(object);
                    index += 1;
                }
            };
        let forward_key = |d: u32| {
            let draw = &draws[d as usize];
            (draw.forward.map(|p| p.1), draw.material, draw.mesh)
        };
        let caster_key = |d: u32| {
            let draw = &draws[d as usize];
            (draw.caster.map(|p| p.1), draw.material, draw.mesh)
        };
        place(&mut self.forward_list, &forward_key);
        place(&mut self.transparent_list, &forward_key);
        for list in &mut self.cascade_lists {
            place(list, &caster_key);
        }
        for list in &mut self.light_shadows.lists {
            place(list, &caster_key);
        }
        for feature in &mut self.features {
            let (pipelines, material) = (&feature.pipelines, feature.override_material);
            let feature_key = |d: u32| {
                let draw = &draws[d as usize];
                (
                    pipelines[d as usize].map(|p| p.1),
                    material.unwrap_or(draw.material),
                    draw.mesh,
                )
            };
            place(&mut feature.list, &feature_key);
        }
    }
}

/// The opaque order: ascending queue, then the nearest bounding sphere first (so each pixel is
/// shaded about once), then by `batch` (equal distances keep draws that can share an instanced
/// draw together), then by index.
fn front_to_back<K: Ord>(
    draws: &[Draw],
    eye: Vec3,
    a: u32,
    b: u32,
    batch: impl Fn(u32) -> K,
) -> std::cmp::Ordering {
    let (da, db) = (&draws[a as usize], &draws[b as usize]);
    let distance = |d: &Draw| (d.center.distance(eye) - d.radius).max(0.0);
    da.queue
        .cmp(&db.queue)
        .then(distance(da).total_cmp(&distance(db)))
        .then_with(|| batch(a).cmp(&batch(b)))
        .then(a.cmp(&b))
}

/// The transparent order: ascending queue, then the farthest centre first (Unity's
/// back-to-front criterion: what blends over a pixel is drawn after what is behind it).
fn back_to_front(draws: &[Draw], eye: Vec3, a: u32, b: u32) -> std::cmp::Ordering {
    let (da, db) = (&draws[a as usize], &draws[b as usize]);
    da.queue
        .cmp(&db.queue)
        .then(
            db.center
                .distance_squared(eye)
                .total_cmp(&da.center.distance_squared(eye)),
        )
        .then(a.cmp(&b))
}

/// `FrameUniforms::camera_params`: (near, far, orthographic flag, z-buffer sign). The sign is
/// -1 because Penumbra's depth is always reversed Z: Unity's Camera node page documents -1 for
/// a reversed Z buffer.
fn camera_params(camera: &Camera) -> [f32; 4] {
    let (near, far) = camera.near_far();
    let orthographic = match camera.projection {
        Projection::Orthographic { .. } => 1.0,
        Projection::Perspective { .. } => 0.0,
    };
    [near, far, orthographic, -1.0]
}
