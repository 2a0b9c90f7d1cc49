//! GPU meshes: one interleaved vertex buffer (position, normal, UV0, tangent) and u32 indices.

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

/// A mesh on the GPU.
pub struct GpuMesh {
    /// Name for captures (`sphere`, `model.glb:Body/0`).
    pub name: String,
    /// Interleaved vertices.
    pub vertex_buffer: wgpu::Buffer,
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
        let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(name),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        GpuMesh {
            name: name.to_string(),
            vertex_buffer,
            index_buffer,
            vertex_count: vertices.len() as u32,
            index_count: mesh.indices.len() as u32,
            bounds: mesh.bounds(),
        }
    }
}
