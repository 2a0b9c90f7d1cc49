//! Filling in vertex attributes a model file may lack: flat normals and MikkTSpace tangents.
//!
//! See the tangent convention in [`crate::mesh`]: `w * cross(N, T)` points towards the top of the
//! texture (decreasing v). MikkTSpace's sign is for a bitangent along +v, so it is negated here.

use std::collections::HashMap;

use glam::Vec3;

use crate::mesh::MeshData;

/// Replaces the normals by per-triangle face normals. Triangles stop sharing vertices (a shared
/// vertex cannot carry two face normals), so the mesh is unindexed into one vertex per corner.
pub(crate) fn compute_flat_normals(mesh: &mut MeshData) {
    let corners = std::mem::take(&mut mesh.indices);
    let positions: Vec<[f32; 3]> = corners
        .iter()
        .map(|&i| mesh.positions[i as usize])
        .collect();
    let uvs: Vec<[f32; 2]> = if mesh.uvs.len() == mesh.positions.len() {
        corners.iter().map(|&i| mesh.uvs[i as usize]).collect()
    } else {
        Vec::new()
    };
    let tangents: Vec<[f32; 4]> = if mesh.tangents.len() == mesh.positions.len() {
        corners.iter().map(|&i| mesh.tangents[i as usize]).collect()
    } else {
        Vec::new()
    };
    // Optional streams (vertex colours, UV1-UV3) follow their corners when present.
    fn unweld<T: Copy>(corners: &[u32], values: &[T], count: usize) -> Vec<T> {
        if values.len() == count {
            corners.iter().map(|&i| values[i as usize]).collect()
        } else {
            Vec::new()
        }
    }
    let count = mesh.positions.len();
    mesh.colors = unweld(&corners, &mesh.colors, count);
    for set in &mut mesh.extra_uvs {
        *set = unweld(&corners, set, count);
    }
    let mut normals = Vec::with_capacity(positions.len());
    for triangle in positions.chunks_exact(3) {
        let [a, b, c] = [triangle[0], triangle[1], triangle[2]].map(Vec3::from);
        // A degenerate triangle has no face normal; any unit vector keeps the data valid and the
        // triangle covers no pixels anyway.
        let normal = (b - a).cross(c - a).try_normalize().unwrap_or(Vec3::Y);
        normals.extend([<[f32; 3]>::from(normal); 3]);
    }
    mesh.indices = (0..positions.len() as u32).collect();
    mesh.positions = positions;
    mesh.normals = normals;
    mesh.uvs = uvs;
    mesh.tangents = tangents;
}

/// The per-corner view of an indexed mesh that the `mikktspace` crate works on.
struct MikkInput<'a> {
    mesh: &'a MeshData,
    /// One tangent per index (corner), as MikkTSpace reports it.
    corner_tangents: Vec<[f32; 4]>,
}

impl MikkInput<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 3 + vert] as usize
    }
}

impl mikktspace::Geometry for MikkInput<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)]
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)]
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.vertex(face, vert)]
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.corner_tangents[face * 3 + vert] = tangent;
    }
}

/// Generates MikkTSpace tangents from positions, normals and UV0 (all must be filled in).
///
/// MikkTSpace works per triangle corner; where two corners of one vertex get different tangents
/// (at a UV mirror seam), the vertex is split so each keeps its own, instead of letting the last
/// write win.
pub(crate) fn generate_mikktspace_tangents(mesh: &mut MeshData) {
    // The mikktspace crate (0.3) underflows `triangles - 1` when every triangle is degenerate
    // (two corners at the same position, its own test), then reads out of bounds: a panic
    // with overflow checks, a segfault without (fuzzing finding, gltf target). Such a mesh
    // draws nothing; it gets the fallback tangents below without calling it.
    let any_face = mesh.indices.chunks_exact(3).any(|corners| {
        let at = |k: usize| corners.get(k).and_then(|&i| mesh.positions.get(i as usize));
        at(0) != at(1) && at(0) != at(2) && at(1) != at(2)
    });
    let mut input = MikkInput {
        mesh,
        corner_tangents: vec![[0.0; 4]; mesh.indices.len()],
    };
    // Failure only means degenerate input (no faces); the fallback below covers it.
    let generated = any_face && mikktspace::generate_tangents(&mut input);
    let corner_tangents = input.corner_tangents;
    let vertex_count = mesh.positions.len();
    let mut tangents: Vec<Option<[f32; 4]>> = vec![None; vertex_count];
    let mut splits: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    if generated {
        for (corner, raw) in corner_tangents.into_iter().enumerate() {
            let tangent = [raw[0], raw[1], raw[2], -raw[3]];
            let vertex = mesh.indices[corner] as usize;
            match tangents[vertex] {
                None => tangents[vertex] = Some(tangent),
                Some(existing) if existing == tangent => {}
                Some(_) => {
                    let key = (vertex as u32, tangent.map(f32::to_bits));
                    let split = *splits.entry(key).or_insert_with(|| {
                        mesh.positions.push(mesh.positions[vertex]);
                        mesh.normals.push(mesh.normals[vertex]);
                        mesh.uvs.push(mesh.uvs[vertex]);
                        if mesh.colors.len() > vertex {
                            mesh.colors.push(mesh.colors[vertex]);
                        }
                        for set in &mut mesh.extra_uvs {
                            if set.len() > vertex {
                                set.push(set[vertex]);
                            }
                        }
                        tangents.push(Some(tangent));
                        (mesh.positions.len() - 1) as u32
                    });
                    mesh.indices[corner] = split;
                }
            }
        }
    }
    mesh.tangents = tangents
        .into_iter()
        .map(|t| t.unwrap_or([0.0; 4]))
        .collect();
    orthonormalize_tangents(mesh);
}

/// Makes every tangent a unit vector orthogonal to its normal with w = +-1 (Gram-Schmidt), and
/// gives vertices without a usable tangent (missing, zero, or parallel to the normal, as
/// degenerate UVs produce) an arbitrary one, so shaders never normalize a zero vector.
pub(crate) fn orthonormalize_tangents(mesh: &mut MeshData) {
    mesh.tangents.resize(mesh.positions.len(), [0.0; 4]);
    for (tangent, normal) in mesh.tangents.iter_mut().zip(&mesh.normals) {
        let normal = Vec3::from(*normal);
        let t = Vec3::new(tangent[0], tangent[1], tangent[2]);
        let t = (t - normal * normal.dot(t))
            .try_normalize()
            .unwrap_or_else(|| normal.any_orthonormal_vector());
        let w = if tangent[3] < 0.0 { -1.0 } else { 1.0 };
        *tangent = t.extend(w).into();
    }
}

/// Normalizes every normal; zero normals (broken files) become +Y so the mesh stays usable.
pub(crate) fn normalize_normals(mesh: &mut MeshData) {
    for normal in &mut mesh.normals {
        *normal = Vec3::from(*normal)
            .try_normalize()
            .unwrap_or(Vec3::Y)
            .into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{assert_well_formed, assert_winding_and_tangent_frame};
    use crate::mesh::BuiltinMesh;

    #[test]
    fn mikktspace_matches_the_builtin_convention() {
        for builtin in [
            BuiltinMesh::Quad,
            BuiltinMesh::Cube,
            BuiltinMesh::DEFAULT_SPHERE,
            BuiltinMesh::Torus,
        ] {
            let reference = MeshData::builtin(builtin);
            let mut mesh = reference.clone();
            mesh.tangents.clear();
            generate_mikktspace_tangents(&mut mesh);
            assert_well_formed(&mesh);
            assert_winding_and_tangent_frame(&mesh);
            assert_eq!(
                mesh.positions.len(),
                reference.positions.len(),
                "{builtin:?} split vertices"
            );
            // Away from the poles (where tangents are a matter of choice) they agree closely.
            for (i, (generated, expected)) in
                mesh.tangents.iter().zip(&reference.tangents).enumerate()
            {
                if reference.normals[i][1].abs() > 0.9
                    && matches!(builtin, BuiltinMesh::Sphere { .. })
                {
                    continue;
                }
                assert_eq!(generated[3], expected[3], "{builtin:?} vertex {i} sign");
                let dot = Vec3::new(generated[0], generated[1], generated[2]).dot(Vec3::new(
                    expected[0],
                    expected[1],
                    expected[2],
                ));
                assert!(
                    dot > 0.99,
                    "{builtin:?} vertex {i}: {generated:?} vs {expected:?}"
                );
            }
        }
    }

    #[test]
    fn mirrored_uvs_split_vertices_and_flip_the_sign() {
        // Two quads sharing their middle edge, the right one with u mirrored: the shared
        // vertices need one tangent per side.
        let mut mesh = MeshData {
            positions: vec![
                [-1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
            ],
            normals: vec![[0.0, 0.0, 1.0]; 6],
            uvs: vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [0.0, 0.0],
                [0.0, 1.0],
                [1.0, 1.0],
                [0.0, 1.0],
            ],
            tangents: vec![],
            indices: vec![0, 3, 4, 0, 4, 1, 1, 4, 5, 1, 5, 2],
            ..MeshData::default()
        };
        generate_mikktspace_tangents(&mut mesh);
        assert_well_formed(&mesh);
        assert_eq!(mesh.positions.len(), 8);
        assert_eq!(mesh.tangents[0], [1.0, 0.0, 0.0, 1.0]);
        let right = mesh.tangents[2];
        assert!(
            (right[0] + 1.0).abs() < 1e-5 && right[3] == -1.0,
            "{right:?}"
        );
        assert_winding_and_tangent_frame(&mesh);
    }

    #[test]
    fn flat_normals_unweld() {
        let mut mesh = MeshData::builtin(BuiltinMesh::DEFAULT_SPHERE);
        mesh.normals.clear();
        mesh.tangents.clear();
        compute_flat_normals(&mut mesh);
        assert_eq!(mesh.positions.len(), mesh.indices.len());
        generate_mikktspace_tangents(&mut mesh);
        assert_well_formed(&mesh);
        assert_winding_and_tangent_frame(&mesh);
    }
}
