//! Writes the demo model `assets/models/demo_model.gltf` (a rounded box, buffer embedded as a
//! base64 data URI) and its base colour texture `assets/models/demo_model_albedo.png`.
//!
//! ```text
//! cargo run -p penumbra-scene --example make_demo_model [OUTPUT_FOLDER]
//! ```
//!
//! The model deliberately has normals and UVs but no tangents, so loading it exercises the
//! importer's MikkTSpace generation, and its mesh hangs under a translated and rotated parent
//! node, so it exercises node transforms too.

use std::path::PathBuf;

use glam::{Quat, Vec2, Vec3};
use serde_json::json;

/// Half the box's size along X, Y and Z, metres.
const HALF_EXTENTS: Vec3 = Vec3::new(0.5, 0.3, 0.35);
/// Radius of the rounded edges and corners, metres.
const RADIUS: f32 = 0.1;
/// Segments across each rounded band (each face covers half of a 90-degree rounding).
const BAND_SEGMENTS: usize = 4;
/// Segments across the flat middle of each face.
const FLAT_SEGMENTS: usize = 4;
/// Texture size in pixels (square) and checker cell size.
const TEXTURE_SIZE: u32 = 64;
const CELL: u32 = 8;

struct Mesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u16>,
}

/// Samples across one face axis from -1 to 1 (in units of the half extent minus the radius, past
/// which the rounding starts). Samples in the rounded bands are spaced evenly in angle, so the
/// curve gets even detail: a point `r * tan(angle)` past the flat part projects onto the rounding
/// at that angle.
fn axis_samples(half: f32) -> Vec<f32> {
    let flat = half - RADIUS;
    let mut samples = Vec::new();
    let band = |i: usize| {
        let angle = std::f32::consts::FRAC_PI_4 * i as f32 / BAND_SEGMENTS as f32;
        flat + RADIUS * angle.tan()
    };
    for i in (1..=BAND_SEGMENTS).rev() {
        samples.push(-band(i));
    }
    for i in 0..=FLAT_SEGMENTS {
        samples.push(-flat + 2.0 * flat * i as f32 / FLAT_SEGMENTS as f32);
    }
    for i in 1..=BAND_SEGMENTS {
        samples.push(band(i));
    }
    samples
}

/// A box with rounded edges: each face is a grid on the box's flat face, pushed out onto the
/// rounded surface (the nearest point of the shrunken box plus `RADIUS` along the offset).
fn rounded_box() -> Mesh {
    let mut mesh = Mesh {
        positions: vec![],
        normals: vec![],
        uvs: vec![],
        indices: vec![],
    };
    // (outward normal, texture right); the texture's top is cross(normal, right), so (right, up,
    // normal) is right-handed and the winding below is counter-clockwise seen from outside.
    let faces = [
        (Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_X, Vec3::Z),
        (Vec3::Y, Vec3::X),
        (Vec3::NEG_Y, Vec3::X),
        (Vec3::Z, Vec3::X),
        (Vec3::NEG_Z, Vec3::NEG_X),
    ];
    let inner = HALF_EXTENTS - Vec3::splat(RADIUS);
    for (normal, right) in faces {
        let up = normal.cross(right);
        let extent = |axis: Vec3| axis.abs().dot(HALF_EXTENTS);
        let (columns, rows) = (axis_samples(extent(right)), axis_samples(extent(up)));
        let base = mesh.positions.len() as u16;
        // Rows run from the texture's top (v = 0) down.
        for &y in rows.iter().rev() {
            for &x in &columns {
                let on_box = normal * extent(normal) + right * x + up * y;
                let core = on_box.clamp(-inner, inner);
                let direction = (on_box - core).normalize();
                mesh.positions.push((core + direction * RADIUS).into());
                mesh.normals.push(direction.into());
                let uv = Vec2::new(
                    0.5 + x / (2.0 * extent(right)),
                    0.5 - y / (2.0 * extent(up)),
                );
                mesh.uvs.push(uv.into());
            }
        }
        let stride = columns.len() as u16;
        for row in 0..rows.len() as u16 - 1 {
            for column in 0..stride - 1 {
                let top_left = base + row * stride + column;
                let (top_right, bottom_left) = (top_left + 1, top_left + stride);
                let bottom_right = bottom_left + 1;
                mesh.indices.extend([
                    top_left,
                    bottom_left,
                    bottom_right,
                    top_left,
                    bottom_right,
                    top_right,
                ]);
            }
        }
    }
    mesh
}

/// A checker of two warm colours with the top-left cell dark blue, so the uv origin (top-left)
/// and any flip are visible on the model.
fn albedo() -> image::RgbaImage {
    image::RgbaImage::from_fn(TEXTURE_SIZE, TEXTURE_SIZE, |x, y| {
        let (cx, cy) = (x / CELL, y / CELL);
        if cx == 0 && cy == 0 {
            image::Rgba([40, 60, 160, 255])
        } else if (cx + cy) % 2 == 0 {
            image::Rgba([230, 120, 60, 255])
        } else {
            image::Rgba([245, 230, 200, 255])
        }
    })
}

fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            out.push(if i <= chunk.len() {
                ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out_dir = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/models"));
    std::fs::create_dir_all(&out_dir)?;
    let out_dir = out_dir.canonicalize()?;
    let mesh = rounded_box();

    // One buffer: positions, normals, UVs (f32), then u16 indices; every view 4-byte aligned.
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut push_view = |bytes: Vec<u8>, target: u32| {
        let offset = bin.len();
        bin.extend_from_slice(&bytes);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target }));
        views.len() - 1
    };
    let floats = |data: &[f32]| {
        data.iter()
            .flat_map(|f| f.to_le_bytes())
            .collect::<Vec<u8>>()
    };
    const ARRAY_BUFFER: u32 = 34962;
    const ELEMENT_ARRAY_BUFFER: u32 = 34963;
    let position_view = push_view(floats(mesh.positions.as_flattened()), ARRAY_BUFFER);
    let normal_view = push_view(floats(mesh.normals.as_flattened()), ARRAY_BUFFER);
    let uv_view = push_view(floats(mesh.uvs.as_flattened()), ARRAY_BUFFER);
    let index_view = push_view(
        mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
        ELEMENT_ARRAY_BUFFER,
    );

    let (min, max) = mesh
        .positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(min, max), &p| {
            (min.min(Vec3::from(p)), max.max(Vec3::from(p)))
        });
    let count = mesh.positions.len();
    let parent_rotation = Quat::from_rotation_y(30f32.to_radians());
    let document = json!({
        "asset": { "version": "2.0", "generator": "penumbra-scene examples/make_demo_model.rs" },
        "scene": 0,
        "scenes": [{ "name": "Demo", "nodes": [0] }],
        "nodes": [
            // Lifts the box onto the ground plane and turns it, so node transforms are visible.
            {
                "name": "DemoRoot",
                "translation": [0.0, HALF_EXTENTS.y, 0.0],
                "rotation": parent_rotation.to_array(),
                "children": [1],
            },
            { "name": "RoundedBox", "mesh": 0 },
        ],
        "meshes": [{
            "name": "RoundedBox",
            "primitives": [{
                "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 },
                "indices": 3,
                "material": 0,
            }],
        }],
        "materials": [{
            "name": "DemoChecker",
            "pbrMetallicRoughness": {
                "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                "baseColorTexture": { "index": 0 },
                "metallicFactor": 0.0,
                "roughnessFactor": 0.6,
            },
        }],
        "textures": [{ "sampler": 0, "source": 0 }],
        // Nearest filtering keeps the checker crisp; repeat is glTF's default wrap.
        "samplers": [{ "magFilter": 9728, "minFilter": 9986, "wrapS": 10497, "wrapT": 10497 }],
        "images": [{ "uri": "demo_model_albedo.png" }],
        "buffers": [{
            "byteLength": bin.len(),
            "uri": format!("data:application/octet-stream;base64,{}", base64(&bin)),
        }],
        "bufferViews": views,
        "accessors": [
            { "bufferView": position_view, "componentType": 5126, "count": count, "type": "VEC3",
              "min": min.to_array(), "max": max.to_array() },
            { "bufferView": normal_view, "componentType": 5126, "count": count, "type": "VEC3" },
            { "bufferView": uv_view, "componentType": 5126, "count": count, "type": "VEC2" },
            { "bufferView": index_view, "componentType": 5123, "count": mesh.indices.len(), "type": "SCALAR" },
        ],
    });
    let gltf_path = out_dir.join("demo_model.gltf");
    std::fs::write(&gltf_path, serde_json::to_string_pretty(&document)? + "\n")?;
    let png_path = out_dir.join("demo_model_albedo.png");
    albedo().save(&png_path)?;
    println!(
        "wrote {} ({count} vertices, {} triangles) and {}",
        gltf_path.display(),
        mesh.indices.len() / 3,
        png_path.display()
    );
    Ok(())
}
