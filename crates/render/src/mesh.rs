//! GPU meshes: two interleaved vertex buffers, slot 0 (position, normal, UV0, tangent) and
//! slot 1 (vertex colour, UV1-UV3, the smoothed normal), and u32 indices.
//!
//! Every pipeline declares both streams and every mesh fills both (white colour and copies of
//! UV0 where the model has none), so any shader may read the second stream
//! (`penumbra::globals::ExtraAttributes`) on any mesh, and shaders that do not simply leave its
//! locations out: a vertex buffer may carry attributes a shader does not consume.

use bytemuck::{Pod, Zeroable};
use penumbra_scene::{Aabb, MeshData};
use wgpu::util::DeviceExt;

/// The one vertex layout every shader sees: `@location(0) position: vec3<f32>`,
/// `@location(1) normal: vec3<f32>`, `@location(2) uv: vec2<f32>`, `@location(3) tangent: vec4<f32>`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal.
    pub normal: [f32; 3],
    /// UV0.
    pub uv: [f32; 2],
    /// Object-space tangent, w = bitangent sign.
    pub tangent: [f32; 4],
}

/// The wgpu description of [`Vertex`].
pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4];

/// The vertex buffer layout of [`Vertex`].
pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

/// The second vertex stream (buffer slot 1): `@location(4) color: vec4<f32>`,
/// `@location(5..=7) uv1_xy..uv3_xy: vec2<f32>`, `@location(8) smooth_normal_os: vec3<f32>`
/// (`penumbra::globals::ExtraAttributes`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ExtraVertex {
    /// Vertex colour (glTF COLOR_0), linear; white when the mesh has none.
    pub color: [f32; 4],
    /// UV1 to UV3 (glTF TEXCOORD_1..3); UV0 where the mesh lacks the set.
    pub uvs: [[f32; 2]; 3],
    /// The smoothed normal for outlines (an object's `smooth_normals = true`); the normal
    /// where none was baked.
    pub smooth_normal: [f32; 3],
}

/// The wgpu description of [`ExtraVertex`].
pub const EXTRA_VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    4 => Float32x4, 5 => Float32x2, 6 => Float32x2, 7 => Float32x2, 8 => Float32x3
];

/// The vertex buffer layout of [`ExtraVertex`] (slot 1).
pub fn extra_vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<ExtraVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &EXTRA_VERTEX_ATTRIBUTES,
    }
}

/// A mesh on the GPU.
pub struct GpuMesh {
    /// Name for captures (`sphere`, `model.glb:Body/0`).
    pub name: String,
    /// Interleaved vertices ([`Vertex`], slot 0).
    pub vertex_buffer: wgpu::Buffer,
    /// Interleaved colour and extra UVs ([`ExtraVertex`], slot 1).
    pub extra_buffer: wgpu::Buffer,
    /// u32 indices.
    pub index_buffer: wgpu::Buffer,
    /// Number of vertices.
    pub vertex_count: u32,
    /// Number of indices.
    pub index_count: u32,
    /// Object-space bounds.
    pub bounds: Aabb,
}

impl GpuMesh {
    /// Uploads mesh data.
    pub fn upload(device: &wgpu::Device, name: &str, mesh: &MeshData) -> GpuMesh {
        let vertices: Vec<Vertex> = (0..mesh.positions.len())
            .map(|i| Vertex {
                position: mesh.positions[i],
                normal: mesh.normals.get(i).copied().unwrap_or([0.0, 1.0, 0.0]),
                uv: mesh.uvs.get(i).copied().unwrap_or([0.0, 0.0]),
                tangent: mesh
                    .tangents
                    .get(i)
                    .copied()
                    .unwrap_or([1.0, 0.0, 0.0, 1.0]),
            })
            .collect();
        let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(name),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let extra: Vec<ExtraVertex> = (0..mesh.positions.len())
            .map(|i| {
                let uv0 = vertices[i].uv;
                let uv = |set: &Vec<[f32; 2]>| set.get(i).copied().unwrap_or(uv0);
                ExtraVertex {
                    color: mesh.colors.get(i).copied().unwrap_or([1.0; 4]),
                    uvs: [
                        uv(&mesh.extra_uvs[0]),
                        uv(&mesh.extra_uvs[1]),
                        uv(&mesh.extra_uvs[2]),
                    ],
                    smooth_normal: mesh
                        .smooth_normals
                        .get(i)
                        .copied()
                        .unwrap_or(vertices[i].normal),
                }
            })
            .collect();
        let extra_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(name),
            contents: bytemuck::cast_slice(&extra),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(name),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        GpuMesh {
            name: name.to_string(),
            vertex_buffer,
            extra_buffer,
            index_buffer,
            vertex_count: vertices.len() as u32,
            index_count: mesh.indices.len() as u32,
            bounds: mesh.bounds(),
        }
    }
}
