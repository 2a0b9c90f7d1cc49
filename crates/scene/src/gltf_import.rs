//! glTF 2.0 import (`.gltf` with external or embedded buffers, and `.glb`).
//!
//! Missing attributes are filled in so the renderer always gets complete vertices: flat normals
//! when a primitive has none, zero UVs, MikkTSpace tangents (in the convention documented in
//! [`crate::mesh`]) when UVs exist but tangents do not, and `0..n` indices for non-indexed data.

use std::collections::HashSet;
use std::path::Path;

use glam::{Mat4, Vec3, Vec4};

use crate::error::SceneError;
use crate::lights::{LightDesc, LightKind, LightShadows, DEFAULT_RANGE};
use crate::mesh::{ImageData, MeshData};
use crate::tangents;

/// Which part of a glTF file to load. With neither set, every mesh of the file's default scene
/// (or its first scene, or all root nodes for a file without scenes) is loaded; with both, only
/// that mesh below that node.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GltfSelection {
    /// Only this node and its children, by name (the first node of that name in the file).
    pub node: Option<String>,
    /// Only this mesh, by name: every node instancing it (or the mesh alone, with an identity
    /// transform, when no node does).
    pub mesh: Option<String>,
}

/// The parts of a glTF material Penumbra uses.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfMaterial {
    /// Linear RGBA base colour factor.
    pub base_color_factor: Vec4,
    /// Base colour texture (sRGB-encoded), sampled with UV0.
    pub base_color_texture: Option<ImageData>,
    /// Normal texture (linear) and its scale.
    pub normal_texture: Option<(ImageData, f32)>,
    /// Metalness factor 0..1 (glTF default 1).
    pub metallic_factor: f32,
    /// Perceptual roughness factor 0..1 (glTF default 1).
    pub roughness_factor: f32,
    /// Metallic-roughness texture (linear): roughness in G, metallic in B.
    pub metallic_roughness_texture: Option<ImageData>,
    /// Occlusion texture (linear, R) and its strength.
    pub occlusion_texture: Option<(ImageData, f32)>,
    /// Linear RGB emissive factor (glTF default black).
    pub emissive_factor: Vec3,
    /// Emissive texture (sRGB-encoded).
    pub emissive_texture: Option<ImageData>,
}

/// One drawable primitive of a glTF file, with its node's world transform in `transform`.
///
/// Where `transform` mirrors (negative determinant), the triangles are stored in reverse order
/// and the tangents' w negated, so that after the transform the faces are counter-clockwise and
/// `w * cross(N, T)` still follows the texture, as glTF specifies for mirrored nodes.
#[derive(Debug, Clone)]
pub struct GltfPrimitive {
    /// `mesh name/primitive index`, for captures and errors.
    pub name: String,
    /// Vertex data; tangents are MikkTSpace-generated when the file has none.
    pub mesh: MeshData,
    /// Node-hierarchy transform (file root to this node).
    pub transform: Mat4,
    /// The primitive's material.
    pub material: GltfMaterial,
}

/// What a glTF file gives a scene: its selected primitives and its `KHR_lights_punctual` lights.
#[derive(Debug, Clone, Default)]
pub struct GltfScene {
    /// Drawable primitives, as [`load_gltf`] returns them.
    pub primitives: Vec<GltfPrimitive>,
    /// The lights of the selected nodes, placed by their nodes' transforms from the file root:
    /// glTF's half cone angles (radians) converted to full cone angles in degrees, a light
    /// without `range` (infinite in glTF) given [`DEFAULT_RANGE`], intensity taken as the
    /// multiplier it is in Penumbra. Named `node/light` (or by index when unnamed).
    pub lights: Vec<LightDesc>,
}

/// The largest glTF or GLB file (and external buffer) the importer reads: 1 GiB. Larger models
/// would not fit the renderer's buffers on most GPUs anyway; a file this big is nearly always a
/// wrong path or a broken export.
pub const MAX_GLTF_BYTES: u64 = 1 << 30;
/// The most vertices (and, separately, indices / 3 triangles) one primitive may have: 2^24. A
/// sparse accessor without a buffer view (zeros but for the listed elements) can claim billions
/// of elements in a few bytes of JSON; this refuses it before anything is allocated.
pub const MAX_PRIMITIVE_VERTICES: usize = 1 << 24;
/// The largest texture side the importer accepts: 8192 pixels, wgpu's default
/// `max_texture_dimension_2d`, so every adapter can create the texture.
pub const MAX_TEXTURE_DIMENSION: u32 = 8192;

/// Loads the selected primitives of a glTF file.
///
/// Errors name the file (and mesh and primitive where one is at fault) and say how to fix it;
/// a selection that matches nothing lists the names the file has.
pub fn load_gltf(path: &Path, selection: &GltfSelection) -> Result<Vec<GltfPrimitive>, SceneError> {
    let scene = load_gltf_scene(path, selection)?;
    if scene.primitives.is_empty() {
        return Err(no_primitives(path, selection));
    }
    Ok(scene.primitives)
}

/// Loads the selected primitives and lights of a glTF file (a file may have only lights).
/// Errors as [`load_gltf`]; a selection with neither primitives nor lights is an error.
pub fn load_gltf_scene(path: &Path, selection: &GltfSelection) -> Result<GltfScene, SceneError> {
    // Tell a missing file apart from a broken one: the gltf crate reports both as I/O errors.
    let metadata = std::fs::metadata(path).map_err(|e| SceneError::io(path, e))?;
    check_file_size(path, metadata.len())?;
    let bytes = std::fs::read(path).map_err(|e| SceneError::io(path, e))?;
    let base = path.parent().unwrap_or(Path::new(""));
    import(path, &bytes, Some(base), selection)
}

/// Loads the selected primitives of glTF JSON or GLB bytes held in memory; `name` names them in
/// errors. Buffers and images must be embedded (the GLB binary chunk or `data:` URIs): there is
/// no folder to read external files from. Otherwise as [`load_gltf`].
pub fn load_gltf_slice(
    bytes: &[u8],
    name: &Path,
    selection: &GltfSelection,
) -> Result<Vec<GltfPrimitive>, SceneError> {
    check_file_size(name, bytes.len() as u64)?;
    let scene = import(name, bytes, None, selection)?;
    if scene.primitives.is_empty() {
        return Err(no_primitives(name, selection));
    }
    Ok(scene.primitives)
}

/// Parses, validates and reads a glTF document's buffers and images (external files relative
/// to `base`; with no `base`, only embedded data), then its selected primitives. This is what
/// `gltf::import` does, done here so that the inputs the gltf crate panics on are refused first
/// and any other panic of the crate becomes an error.
fn import(
    path: &Path,
    bytes: &[u8],
    base: Option<&Path>,
    selection: &GltfSelection,
) -> Result<GltfScene, SceneError> {
    check_glb_header(path, bytes, bytes.len() as u64)?;
    check_position_accessors(path, bytes)?;
    let fail = |e: gltf::Error| import_error(path, e, Some(bytes.to_vec()));
    guard_panics(path, || {
        let gltf = gltf::Gltf::from_slice(bytes).map_err(fail)?;
        let document = gltf.document;
        check_image_sources(path, &document, base.is_some())?;
        let buffers = gltf::import_buffers(&document, base, gltf.blob).map_err(fail)?;
        // `Data::from_source` decodes `data:` URIs only when given a base folder; without one,
        // `check_image_sources` has refused every other URI, so the empty base reads no file.
        let image_base = base.unwrap_or(Path::new(""));
        let images = document
            .images()
            .map(|image| gltf::image::Data::from_source(image.source(), Some(image_base), &buffers))
            .collect::<Result<Vec<_>, _>>()
            .map_err(fail)?;
        select_primitives(path, &document, &buffers, &images, selection)
    })?
}

/// A POSITION attribute naming an accessor the file does not have: the gltf crate's
/// validation indexes the accessors with it unchecked (a panic; fuzzing found it).
fn check_position_accessors(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    let Ok(raw) = guard_panics(path, || gltf::Gltf::from_slice_without_validation(bytes))? else {
        // Not parseable at all: the validating parse reports why.
        return Ok(());
    };
    let json = raw.document.as_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let Some(index) = primitive
                .attributes
                .get(&Checked::Valid(Semantic::Positions))
            else {
                continue;
            };
            if index.value() >= json.accessors.len() {
                let name = mesh.name.clone().unwrap_or_else(|| format!("mesh{m}"));
                return Err(SceneError::invalid(
                    path,
                    None,
                    format!(
                        "mesh `{name}`, primitive {p}: POSITION refers to accessor {}, but the \
                         file has {} accessors; re-export the model",
                        index.value(),
                        json.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Images the gltf crate would panic on (no `uri` and no `bufferView`, or a `bufferView`
/// without the `mimeType` glTF requires with it; fuzzing found both), and, for data read from
/// memory, images in external files.
fn check_image_sources(
    path: &Path,
    document: &gltf::Document,
    files_allowed: bool,
) -> Result<(), SceneError> {
    for (index, image) in document.as_json().images.iter().enumerate() {
        let name = image
            .name
            .as_ref()
            .map_or_else(|| format!("image {index}"), |n| format!("image `{n}`"));
        let problem = match (&image.uri, &image.buffer_view, &image.mime_type) {
            (Some(uri), _, _) if !files_allowed && !uri.starts_with("data:") => format!(
                "refers to the file `{uri}`, but this model is read from memory; embed the image \
                 (a .glb, or a `data:` URI)"
            ),
            (None, None, _) => {
                "has neither a `uri` nor a `bufferView`; give it one, or remove it".to_string()
            }
            (None, Some(_), None) => "is stored in a buffer view but has no `mimeType`, which \
                 glTF requires there; add \"mimeType\": \"image/png\" (or image/jpeg)"
                .to_string(),
            _ => continue,
        };
        return Err(SceneError::invalid(path, None, format!("{name} {problem}")));
    }
    Ok(())
}

/// A `.glb` header (`glTF`, version, total length) whose length is shorter than the header
/// and one chunk header, or longer than the file, is refused here: the gltf crate subtracts the
/// header size from it unchecked (an overflow panic in builds with overflow checks; fuzzing
/// found it). `start` is the file's first bytes (at least 12 when it has them), `file_len` its
/// size.
fn check_glb_header(path: &Path, start: &[u8], file_len: u64) -> Result<(), SceneError> {
    let Some(header) = start.get(..12).filter(|h| h.starts_with(b"glTF")) else {
        return Ok(());
    };
    let length = u32::from_le_bytes([header[8], header[9], header[10], header[11]]);
    // 12 bytes of header and 8 of the JSON chunk's header.
    if length < 20 || u64::from(length) > file_len {
        return Err(SceneError::invalid(
            path,
            None,
            format!(
                "the GLB header gives a total length of {length} bytes, but the file has \
                 {file_len} (and a GLB needs at least 20); the file is truncated or damaged, so \
                 re-export it"
            ),
        ));
    }
    Ok(())
}

/// Runs a gltf-crate call that may panic on malformed input (unchecked arithmetic, slicing,
/// assertions) and turns a panic into an error naming the file.
fn guard_panics<T>(path: &Path, f: impl FnOnce() -> T) -> Result<T, SceneError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|_| {
        SceneError::invalid(
            path,
            None,
            "the glTF importer failed on this file's structure (its lengths, offsets or \
             strides disagree); check it with the Khronos glTF Validator and re-export it",
        )
    })
}

fn check_file_size(path: &Path, bytes: u64) -> Result<(), SceneError> {
    if bytes > MAX_GLTF_BYTES {
        return Err(SceneError::invalid(
            path,
            None,
            format!(
                "the file is {bytes} bytes, more than the importer's limit of {MAX_GLTF_BYTES} \
                 (1 GiB); check the path, or split the model into smaller files"
            ),
        ));
    }
    Ok(())
}

/// The selected primitives of an imported document.
fn select_primitives(
    path: &Path,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    images: &[gltf::image::Data],
    selection: &GltfSelection,
) -> Result<GltfScene, SceneError> {
    check_images(path, document, images)?;
    let mut light_nodes = Vec::new();
    let instances = select_instances(path, document, selection, &mut light_nodes)?;
    let mut primitives = Vec::new();
    for (mesh, transform) in instances {
        for primitive in mesh.primitives() {
            primitives.push(read_primitive(
                path, &mesh, &primitive, transform, buffers, images,
            )?);
        }
    }
    let lights: Vec<LightDesc> = light_nodes
        .into_iter()
        .map(|(node, light, world)| read_light(&node, &light, world))
        .collect();
    if primitives.is_empty() && lights.is_empty() {
        return Err(no_primitives(path, selection));
    }
    Ok(GltfScene { primitives, lights })
}

fn no_primitives(path: &Path, selection: &GltfSelection) -> SceneError {
    let what = match (&selection.node, &selection.mesh) {
        (Some(node), _) => format!("node `{node}` and its children have"),
        (None, Some(mesh)) => format!("mesh `{mesh}` has"),
        (None, None) => "the file's scene has".to_string(),
    };
    SceneError::invalid(
        path,
        None,
        format!("{what} no mesh primitives to draw; select a node that has a mesh, or re-export the model"),
    )
}

/// A `KHR_lights_punctual` light at its node: glTF lights shine down their node's local −Z.
fn read_light(
    node: &gltf::Node,
    light: &gltf::khr_lights_punctual::Light,
    world: Mat4,
) -> LightDesc {
    use gltf::khr_lights_punctual::Kind;
    let kind = match light.kind() {
        Kind::Directional => LightKind::Directional,
        Kind::Point => LightKind::Point,
        // glTF gives half angles in radians; scene files (and Unity) use full angles in degrees.
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => LightKind::Spot {
            inner_angle: 2.0 * inner_cone_angle.to_degrees(),
            outer_angle: 2.0 * outer_cone_angle.to_degrees(),
        },
    };
    let node_name = node
        .name()
        .map_or_else(|| format!("node{}", node.index()), str::to_string);
    let light_name = light
        .name()
        .map_or_else(|| format!("light{}", light.index()), str::to_string);
    LightDesc {
        name: format!("{node_name}/{light_name}"),
        kind,
        position: world.transform_point3(Vec3::ZERO),
        direction: world
            .transform_vector3(Vec3::NEG_Z)
            .try_normalize()
            .unwrap_or(Vec3::NEG_Z),
        color: Vec3::from(light.color()),
        intensity: light.intensity(),
        range: light.range().unwrap_or(DEFAULT_RANGE),
        shadows: LightShadows::default(),
        line: 0,
    }
}

/// Every image must fit a texture ([`MAX_TEXTURE_DIMENSION`]); the error names the image.
fn check_images(
    path: &Path,
    document: &gltf::Document,
    images: &[gltf::image::Data],
) -> Result<(), SceneError> {
    for (image, data) in document.images().zip(images) {
        if data.width > MAX_TEXTURE_DIMENSION || data.height > MAX_TEXTURE_DIMENSION {
            let name = image.name().map_or_else(
                || format!("image {}", image.index()),
                |n| format!("image `{n}`"),
            );
            return Err(SceneError::invalid(
                path,
                None,
                format!(
                    "{name} is {}x{} pixels, larger than the {MAX_TEXTURE_DIMENSION}x\
                     {MAX_TEXTURE_DIMENSION} every GPU supports; scale it down",
                    data.width, data.height
                ),
            ));
        }
    }
    Ok(())
}

/// Turns the gltf crate's error into one that says how to fix the file.
fn import_error(path: &Path, error: gltf::Error, bytes: Option<Vec<u8>>) -> SceneError {
    // The crate's validation catches primitives without positions before we see them; say which
    // mesh by name, as for every other per-primitive error.
    if let gltf::Error::Validation(problems) = &error {
        for (json_path, _) in problems {
            if let Some((mesh, primitive)) = missing_position(&json_path.to_string()) {
                let name = bytes
                    .as_deref()
                    .and_then(|bytes| unvalidated_mesh_name(bytes, mesh))
                    .unwrap_or_else(|| format!("mesh{mesh}"));
                return SceneError::invalid(
                    path,
                    None,
                    format!(
                        "mesh `{name}`, primitive {primitive}: has no POSITION attribute; re-export the \
                         model with vertex positions"
                    ),
                );
            }
        }
    }
    SceneError::invalid(
        path,
        None,
        format!(
            "cannot import the glTF file: {error}. Check that it is glTF 2.0 (.gltf with its .bin and \
             image files beside it, or .glb); re-exporting it, or checking it with the Khronos glTF \
             Validator, shows what is wrong"
        ),
    )
}

/// `(mesh, primitive)` from a validation path `meshes[M].primitives[P].attributes["POSITION"]`.
fn missing_position(json_path: &str) -> Option<(usize, usize)> {
    let rest = json_path.strip_prefix("meshes[")?;
    let (mesh, rest) = rest.split_once("].primitives[")?;
    let (primitive, rest) = rest.split_once(']')?;
    (rest == ".attributes[\"POSITION\"]").then_some((mesh.parse().ok()?, primitive.parse().ok()?))
}

/// A mesh's name from a file that failed validation (names need no valid references).
fn unvalidated_mesh_name(bytes: &[u8], mesh: usize) -> Option<String> {
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).ok()?;
    let name = gltf.document.meshes().nth(mesh)?.name()?.to_string();
    Some(name)
}

/// A mesh placed by a node, with the node's world transform (its ancestors' and its own).
type Instance<'a> = (gltf::Mesh<'a>, Mat4);

/// A light placed by a node, with the node and its world transform.
type LightNode<'a> = (gltf::Node<'a>, gltf::khr_lights_punctual::Light<'a>, Mat4);

/// The meshes the selection covers, each with its transform from the file's root; the lights of
/// the selected nodes go to `lights` (none when the selection is a mesh alone).
fn select_instances<'a>(
    path: &Path,
    document: &'a gltf::Document,
    selection: &GltfSelection,
    lights: &mut Vec<LightNode<'a>>,
) -> Result<Vec<Instance<'a>>, SceneError> {
    let nodes: Vec<gltf::Node<'a>> = document.nodes().collect();
    let mut parents: Vec<Option<usize>> = vec![None; nodes.len()];
    for node in &nodes {
        for child in node.children() {
            // A child index past the nodes is the gltf crate's to refuse; never a panic here.
            if let Some(parent) = parents.get_mut(child.index()) {
                *parent = Some(node.index());
            }
        }
    }
    let roots: Vec<gltf::Node<'a>> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => nodes
            .iter()
            .filter(|n| parents[n.index()].is_none())
            .cloned()
            .collect(),
    };

    let mut placed = Vec::new();
    if let Some(name) = &selection.node {
        let Some(node) = nodes.iter().find(|n| n.name() == Some(name.as_str())) else {
            let available = names(nodes.iter().map(|n| n.name()));
            return Err(SceneError::invalid(
                path,
                None,
                format!("the file has no node named `{name}`; its named nodes are: {available}. Use one of them in `node`"),
            ));
        };
        let parent =
            parents[node.index()].map_or(Mat4::IDENTITY, |p| world_transform(&nodes, &parents, p));
        collect_subtree(node.clone(), parent, &mut placed);
    } else {
        for root in roots {
            collect_subtree(root, Mat4::IDENTITY, &mut placed);
        }
    }

    if selection.mesh.is_none() {
        lights.extend(
            placed
                .iter()
                .filter_map(|(node, world)| node.light().map(|l| (node.clone(), l, *world))),
        );
    }
    let mut instances: Vec<Instance<'a>> = placed
        .into_iter()
        .filter_map(|(node, world)| node.mesh().map(|mesh| (mesh, world)))
        .collect();
    if let Some(name) = &selection.mesh {
        let Some(mesh) = document.meshes().find(|m| m.name() == Some(name.as_str())) else {
            let available = names(document.meshes().map(|m| m.name()));
            return Err(SceneError::invalid(
                path,
                None,
                format!("the file has no mesh named `{name}`; its named meshes are: {available}. Use one of them in `mesh`"),
            ));
        };
        instances.retain(|(m, _)| m.index() == mesh.index());
        if instances.is_empty() && selection.node.is_none() {
            // No node of the scene places the mesh: draw it where it was modelled.
            instances.push((mesh, Mat4::IDENTITY));
        }
    }
    Ok(instances)
}

/// Comma-separated quoted names, for error messages.
fn names<'a>(names: impl Iterator<Item = Option<&'a str>>) -> String {
    let list: Vec<String> = names.flatten().map(|n| format!("`{n}`")).collect();
    if list.is_empty() {
        "none (the file names none)".to_string()
    } else {
        list.join(", ")
    }
}

/// `node`'s transform from the file root, following parents (with a guard against the cycles a
/// broken file could contain).
fn world_transform(nodes: &[gltf::Node], parents: &[Option<usize>], node: usize) -> Mat4 {
    let mut transform = Mat4::IDENTITY;
    let mut current = Some(node);
    let mut steps = 0;
    while let Some(index) = current {
        if steps > nodes.len() {
            break;
        }
        transform = Mat4::from_cols_array_2d(&nodes[index].transform().matrix()) * transform;
        current = parents[index];
        steps += 1;
    }
    transform
}

/// `node` and its descendants, depth first, each with its world transform.
fn collect_subtree<'a>(node: gltf::Node<'a>, parent: Mat4, out: &mut Vec<(gltf::Node<'a>, Mat4)>) {
    let mut visited = HashSet::new();
    let mut stack = vec![(node, parent)];
    while let Some((node, parent)) = stack.pop() {
        // glTF forbids cycles, but a broken file must not hang the loader.
        if !visited.insert(node.index()) {
            continue;
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        // Reversed so children come out in file order.
        let children: Vec<_> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world));
        }
        out.push((node, world));
    }
}

/// Reads one primitive's vertices, fills in missing attributes and reads its material.
fn read_primitive(
    path: &Path,
    mesh: &gltf::Mesh,
    primitive: &gltf::Primitive,
    transform: Mat4,
    buffers: &[gltf::buffer::Data],
    images: &[gltf::image::Data],
) -> Result<GltfPrimitive, SceneError> {
    let mesh_name = mesh
        .name()
        .map_or_else(|| format!("mesh{}", mesh.index()), str::to_string);
    let name = format!("{mesh_name}/{}", primitive.index());
    let fail = |what: String| {
        SceneError::invalid(
            path,
            None,
            format!(
                "mesh `{mesh_name}`, primitive {}: {what}",
                primitive.index()
            ),
        )
    };
    if primitive.mode() != gltf::mesh::Mode::Triangles {
        return Err(fail(format!(
            "uses {:?} topology, but Penumbra draws triangle lists only; re-export the model with \
             triangulated faces (no strips, fans, lines or points)",
            primitive.mode()
        )));
    }
    // Counts come from the JSON, so check them before the reader allocates for them.
    for (semantic, accessor) in primitive.attributes() {
        if accessor.count() > MAX_PRIMITIVE_VERTICES {
            return Err(fail(format!(
                "its {semantic:?} accessor claims {} vertices, more than the limit of \
                 {MAX_PRIMITIVE_VERTICES}; split the mesh, or re-export it if the count is wrong",
                accessor.count()
            )));
        }
    }
    if let Some(indices) = primitive.indices() {
        if indices.count() > 3 * MAX_PRIMITIVE_VERTICES {
            return Err(fail(format!(
                "its index accessor claims {} indices, more than the limit of {} ({} triangles); \
                 split the mesh, or re-export it if the count is wrong",
                indices.count(),
                3 * MAX_PRIMITIVE_VERTICES,
                MAX_PRIMITIVE_VERTICES
            )));
        }
    }
    // The gltf crate validates the document, but reading accessor data from a file whose
    // buffers disagree with it can still panic inside the crate; bad input must not panic.
    let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_vertices(primitive, buffers)
    }));
    let mut data = match read {
        Ok(Ok(data)) => data,
        Ok(Err(what)) => return Err(fail(what)),
        Err(_) => {
            return Err(fail(
                "its accessors disagree with their buffers (offsets, strides or counts), or its \
                 geometry breaks tangent generation; re-export the model"
                    .to_string(),
            ));
        }
    };
    if transform.determinant() < 0.0 {
        for triangle in data.indices.chunks_exact_mut(3) {
            triangle.swap(1, 2);
        }
        for tangent in &mut data.tangents {
            tangent[3] = -tangent[3];
        }
    }
    Ok(GltfPrimitive {
        name,
        mesh: data,
        transform,
        material: read_material(&primitive.material(), images),
    })
}

/// The vertex streams of a primitive, completed; an error says what is wrong and how to fix it.
fn read_vertices(
    primitive: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
) -> Result<MeshData, String> {
    let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(|data| &data.0[..]));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or("has no POSITION attribute; re-export the model with vertex positions")?
        .collect();
    let count = positions.len();
    let check = |name: &str, len: usize| {
        if len == count {
            Ok(())
        } else {
            Err(format!(
                "has {len} {name} values for {count} positions; re-export the model"
            ))
        }
    };
    let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(Iterator::collect);
    let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
    let file_tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(Iterator::collect);
    // COLOR_0 as linear RGBA (an RGB set gets alpha 1; normalized integers become 0..1).
    let colors: Vec<[f32; 4]> = reader
        .read_colors(0)
        .map(|c| c.into_rgba_f32().collect())
        .unwrap_or_default();
    let extra_uvs: [Vec<[f32; 2]>; 3] = [1, 2, 3].map(|set| {
        reader
            .read_tex_coords(set)
            .map(|t| t.into_f32().collect())
            .unwrap_or_default()
    });
    let indices: Vec<u32> = match reader.read_indices() {
        Some(indices) => indices.into_u32().collect(),
        None => (0..count as u32).collect(),
    };
    if !indices.len().is_multiple_of(3) {
        return Err(format!(
            "has {} indices, not a whole number of triangles; re-export the model",
            indices.len()
        ));
    }
    if let Some(bad) = indices.iter().find(|&&i| i as usize >= count) {
        return Err(format!(
            "index {bad} is past its {count} vertices; re-export the model"
        ));
    }
    // NaN or infinite coordinates make MikkTSpace loop forever (its vertex merge splits on
    // comparisons NaN fails; fuzzing found the hang) and would poison bounds and shadows anyway.
    check_finite("POSITION", &positions)?;
    if let Some(normals) = &normals {
        check_finite("NORMAL", normals)?;
    }
    if let Some(uvs) = &uvs {
        check_finite("TEXCOORD_0", uvs)?;
    }
    if let Some(tangents) = &file_tangents {
        check_finite("TANGENT", tangents)?;
    }
    check_finite("COLOR_0", &colors)?;
    if !colors.is_empty() {
        check("COLOR_0", colors.len())?;
    }
    for (i, set) in extra_uvs.iter().enumerate() {
        let name = format!("TEXCOORD_{}", i + 1);
        check_finite(&name, set)?;
        if !set.is_empty() {
            check(&name, set.len())?;
        }
    }
    let has_uvs = uvs.is_some();
    let has_tangents = file_tangents.is_some();
    let mut mesh = MeshData {
        uvs: uvs.unwrap_or_else(|| vec![[0.0; 2]; count]),
        tangents: file_tangents.unwrap_or_default(),
        positions,
        normals: Vec::new(),
        colors,
        extra_uvs,
        smooth_normals: Vec::new(),
        indices,
    };
    check("TEXCOORD_0", mesh.uvs.len())?;
    if has_tangents {
        check("TANGENT", mesh.tangents.len())?;
    }
    match normals {
        Some(normals) => {
            check("NORMAL", normals.len())?;
            mesh.normals = normals;
            tangents::normalize_normals(&mut mesh);
        }
        // glTF says a primitive without normals is flat shaded.
        None => tangents::compute_flat_normals(&mut mesh),
    }
    if !has_tangents && has_uvs {
        tangents::generate_mikktspace_tangents(&mut mesh);
    } else {
        // File tangents get normalized; without UVs there is no texture to follow, so any
        // tangent orthogonal to the normal will do.
        tangents::orthonormalize_tangents(&mut mesh);
    }
    Ok(mesh)
}

/// An error naming the first vertex with a NaN or infinite component in `values`.
fn check_finite<const N: usize>(name: &str, values: &[[f32; N]]) -> Result<(), String> {
    match values.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
        Some(vertex) => Err(format!(
            "vertex {vertex} has a non-finite {name} (NaN or infinity); re-export the model"
        )),
        None => Ok(()),
    }
}

fn read_material(material: &gltf::Material, images: &[gltf::image::Data]) -> GltfMaterial {
    let pbr = material.pbr_metallic_roughness();
    let image = |texture: gltf::Texture| images.get(texture.source().index()).map(to_rgba8);
    GltfMaterial {
        base_color_factor: Vec4::from(pbr.base_color_factor()),
        base_color_texture: pbr
            .base_color_texture()
            .and_then(|info| image(info.texture())),
        normal_texture: material
            .normal_texture()
            .and_then(|normal| image(normal.texture()).map(|data| (data, normal.scale()))),
        metallic_factor: pbr.metallic_factor(),
        roughness_factor: pbr.roughness_factor(),
        metallic_roughness_texture: pbr
            .metallic_roughness_texture()
            .and_then(|info| image(info.texture())),
        occlusion_texture: material.occlusion_texture().and_then(|occlusion| {
            image(occlusion.texture()).map(|data| (data, occlusion.strength()))
        }),
        emissive_factor: Vec3::from(material.emissive_factor()),
        emissive_texture: material
            .emissive_texture()
            .and_then(|info| image(info.texture())),
    }
}

/// Any decoded glTF image as RGBA8 (alpha 255 where the image has none), values unchanged
/// apart from the bit depth (16-bit keeps its high byte, float is clamped to 0..1).
fn to_rgba8(image: &gltf::image::Data) -> ImageData {
    use gltf::image::Format;
    let pixels = &image.pixels;
    let (channels, bytes_per_channel) = match image.format {
        Format::R8 => (1, 1),
        Format::R8G8 => (2, 1),
        Format::R8G8B8 => (3, 1),
        Format::R8G8B8A8 => (4, 1),
        Format::R16 => (1, 2),
        Format::R16G16 => (2, 2),
        Format::R16G16B16 => (3, 2),
        Format::R16G16B16A16 => (4, 2),
        Format::R32G32B32FLOAT => (3, 4),
        Format::R32G32B32A32FLOAT => (4, 4),
    };
    let channel = |offset: usize| -> u8 {
        let bytes = &pixels[offset..offset + bytes_per_channel];
        match bytes_per_channel {
            1 => bytes[0],
            // The gltf crate stores wide channels in native byte order.
            2 => (u16::from_ne_bytes([bytes[0], bytes[1]]) >> 8) as u8,
            _ => (f32::from_ne_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]).clamp(0.0, 1.0)
                * 255.0)
                .round() as u8,
        }
    };
    // Saturating: the size is the file's; only the pixels it has are converted.
    let pixel_count = (image.width as usize).saturating_mul(image.height as usize);
    let stride = channels * bytes_per_channel;
    let pixel_count = pixel_count.min(pixels.len() / stride.max(1));
    let mut rgba8 = Vec::with_capacity(pixel_count * 4);
    for pixel in 0..pixel_count {
        let base = pixel * stride;
        let c = |i: usize| channel(base + i * bytes_per_channel);
        rgba8.extend_from_slice(&match channels {
            // Grey (and grey + alpha) spreads to RGB, as a sampler would read it.
            1 => [c(0), c(0), c(0), 255],
            2 => [c(0), c(0), c(0), c(1)],
            3 => [c(0), c(1), c(2), 255],
            _ => [c(0), c(1), c(2), c(3)],
        });
    }
    ImageData {
        width: image.width,
        height: image.height,
        rgba8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{assert_well_formed, assert_winding_and_tangent_frame};
    use glam::Vec3;
    use serde_json::{json, Value};
    use std::path::PathBuf;

    /// A folder of its own under the system temp folder, removed when dropped.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> TempDir {
            let dir =
                std::env::temp_dir().join(format!("penumbra-gltf-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    pub(crate) fn base64(bytes: &[u8]) -> String {
        const ALPHABET: &[u8; 64] =
            b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
        for chunk in bytes.chunks(3) {
            let b = [
                chunk[0],
                *chunk.get(1).unwrap_or(&0),
                *chunk.get(2).unwrap_or(&0),
            ];
            let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
            for i in 0..4 {
                if i <= chunk.len() {
                    out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    /// Builds a glTF document's binary buffer, buffer views and accessors.
    #[derive(Default)]
    struct Builder {
        bin: Vec<u8>,
        views: Vec<Value>,
        accessors: Vec<Value>,
    }

    impl Builder {
        fn view(&mut self, bytes: &[u8]) -> usize {
            while !self.bin.len().is_multiple_of(4) {
                self.bin.push(0);
            }
            self.views.push(
                json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() }),
            );
            self.bin.extend_from_slice(bytes);
            self.views.len() - 1
        }

        fn floats<const N: usize>(&mut self, data: &[[f32; N]]) -> usize {
            let bytes: Vec<u8> = data
                .iter()
                .flatten()
                .flat_map(|f| f.to_le_bytes())
                .collect();
            let view = self.view(&bytes);
            let kind = ["", "SCALAR", "VEC2", "VEC3", "VEC4"][N];
            let mut accessor = json!({ "bufferView": view, "componentType": 5126, "count": data.len(), "type": kind });
            // glTF requires bounds on POSITION; giving them everywhere is harmless.
            let min: Vec<f32> = (0..N)
                .map(|i| data.iter().map(|v| v[i]).fold(f32::MAX, f32::min))
                .collect();
            let max: Vec<f32> = (0..N)
                .map(|i| data.iter().map(|v| v[i]).fold(f32::MIN, f32::max))
                .collect();
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
            self.accessors.push(accessor);
            self.accessors.len() - 1
        }

        fn indices(&mut self, indices: &[u32]) -> usize {
            let bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
            let view = self.view(&bytes);
            self.accessors.push(json!({ "bufferView": view, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }));
            self.accessors.len() - 1
        }

        /// Accessors for a 1 x 1 quad facing +Z (as the built-in one), optionally with tangents.
        fn quad_attributes(&mut self, normals: bool, tangents: bool) -> Value {
            let quad = MeshData::builtin(crate::BuiltinMesh::Quad);
            let mut attributes = json!({
                "POSITION": self.floats(&quad.positions),
                "TEXCOORD_0": self.floats(&quad.uvs),
            });
            if normals {
                attributes["NORMAL"] = json!(self.floats(&quad.normals));
            }
            if tangents {
                // Deliberately not what generation would give, to see the file's values kept.
                attributes["TANGENT"] = json!(self.floats(&[[0.0, 1.0, 0.0, -1.0]; 4]));
            }
            attributes
        }

        fn quad_indices(&mut self) -> usize {
            self.indices(&MeshData::builtin(crate::BuiltinMesh::Quad).indices)
        }

        /// The document, with `extra` (nodes, meshes, materials, ...) merged in and the buffer
        /// given by `uri` (or none, for .glb).
        fn document(&self, uri: Option<String>, extra: Value) -> Value {
            let mut buffer = json!({ "byteLength": self.bin.len() });
            if let Some(uri) = uri {
                buffer["uri"] = json!(uri);
            }
            let mut doc = json!({
                "asset": { "version": "2.0" },
                "buffers": [buffer],
                "bufferViews": self.views,
                "accessors": self.accessors,
            });
            for (key, value) in extra.as_object().unwrap() {
                doc[key] = value.clone();
            }
            doc
        }

        fn data_uri(&self) -> String {
            format!("data:application/octet-stream;base64,{}", base64(&self.bin))
        }
    }

    /// A `.glb`: header, JSON chunk (space padded), BIN chunk (zero padded).
    fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
        let mut json = serde_json::to_vec(json).unwrap();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = bin.to_vec();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }

    fn write_json(dir: &TempDir, name: &str, doc: &Value) -> PathBuf {
        let path = dir.0.join(name);
        std::fs::write(&path, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
        path
    }

    /// A parent node translated by (1, 2, 3) with a child translated by (0, 1, 0) and rotated
    /// 90 degrees about +Y, holding mesh `Quad`; and a second root `Other` holding mesh `Quad2`.
    fn hierarchy(builder: &mut Builder, tangents: bool) -> Value {
        let attributes = builder.quad_attributes(true, tangents);
        let indices = builder.quad_indices();
        let half = std::f32::consts::FRAC_1_SQRT_2;
        json!({
            "scene": 0,
            "scenes": [{ "nodes": [0, 2] }],
            "nodes": [
                { "name": "Parent", "translation": [1.0, 2.0, 3.0], "children": [1] },
                { "name": "Child", "translation": [0.0, 1.0, 0.0], "rotation": [0.0, half, 0.0, half], "mesh": 0 },
                { "name": "Other", "mesh": 1, "scale": [2.0, 2.0, 2.0] },
            ],
            "meshes": [
                { "name": "Quad", "primitives": [{ "attributes": attributes, "indices": indices, "material": 0 }] },
                { "name": "Quad2", "primitives": [{ "attributes": attributes, "indices": indices }] },
            ],
            "materials": [{ "pbrMetallicRoughness": { "baseColorFactor": [0.5, 0.25, 1.0, 1.0] } }],
        })
    }

    /// KHR_lights_punctual: a spot under a translated, rotated parent and a point light with no
    /// range; half angles in radians become full cone angles in degrees.
    #[test]
    fn punctual_lights_are_imported_with_full_cone_degrees() {
        let dir = TempDir::new("lights");
        let mut builder = Builder::default();
        let mut extra = hierarchy(&mut builder, false);
        let half = std::f32::consts::FRAC_1_SQRT_2;
        extra["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        extra["extensions"] = json!({ "KHR_lights_punctual": { "lights": [
            { "name": "Torch", "type": "spot", "color": [1.0, 0.5, 0.25], "intensity": 3.0, "range": 7.5,
              "spot": { "innerConeAngle": 0.2, "outerConeAngle": 0.5 } },
            { "type": "point", "intensity": 2.0 },
            { "name": "Sun", "type": "directional" },
        ] } });
        let nodes = extra["nodes"].as_array_mut().unwrap();
        // A child of Parent (translated by (1, 2, 3)), rotated -90 degrees about X: its -Z
        // (the light's axis) points down, -Y.
        nodes.push(json!({ "name": "TorchNode", "translation": [0.0, 1.0, 0.0], "rotation": [-half, 0.0, 0.0, half],
                           "extensions": { "KHR_lights_punctual": { "light": 0 } } }));
        nodes.push(json!({ "translation": [5.0, 0.0, 0.0], "extensions": { "KHR_lights_punctual": { "light": 1 } } }));
        nodes.push(
            json!({ "name": "SunNode", "extensions": { "KHR_lights_punctual": { "light": 2 } } }),
        );
        nodes[0]["children"] = json!([1, 3]);
        extra["scenes"] = json!([{ "nodes": [0, 2, 4, 5] }]);
        let doc = builder.document(Some(builder.data_uri()), extra);
        let path = write_json(&dir, "lights.gltf", &doc);
        let scene = load_gltf_scene(&path, &GltfSelection::default()).unwrap();
        assert_eq!(scene.lights.len(), 3);
        let torch = &scene.lights[0];
        assert_eq!(torch.name, "TorchNode/Torch");
        assert!((torch.position - Vec3::new(1.0, 3.0, 3.0)).length() < 1e-5);
        assert!(
            (torch.direction - Vec3::NEG_Y).length() < 1e-5,
            "{}",
            torch.direction
        );
        let LightKind::Spot {
            inner_angle,
            outer_angle,
        } = torch.kind
        else {
            panic!("{:?}", torch.kind)
        };
        assert!((inner_angle - 2.0 * 0.2f32.to_degrees()).abs() < 1e-4);
        assert!((outer_angle - 2.0 * 0.5f32.to_degrees()).abs() < 1e-4);
        assert_eq!((torch.intensity, torch.range), (3.0, 7.5));
        assert_eq!(torch.color, Vec3::new(1.0, 0.5, 0.25));
        let point = &scene.lights[1];
        assert_eq!(point.kind, LightKind::Point);
        assert_eq!(point.name, "node4/light1");
        assert_eq!(
            point.range, DEFAULT_RANGE,
            "no range in glTF is infinite; Penumbra uses its default"
        );
        assert!((point.position - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-6);
        assert_eq!(scene.lights[2].kind, LightKind::Directional);
        assert!((scene.lights[2].direction - Vec3::NEG_Z).length() < 1e-6);
        // A node selection takes the lights below that node only; a mesh selection none.
        let parent = GltfSelection {
            node: Some("Parent".into()),
            mesh: None,
        };
        let lights = load_gltf_scene(&path, &parent).unwrap().lights;
        assert_eq!(lights.len(), 1);
        let mesh = GltfSelection {
            node: None,
            mesh: Some("Quad".into()),
        };
        assert!(load_gltf_scene(&path, &mesh).unwrap().lights.is_empty());
        // load_gltf still gives the primitives alone.
        assert_eq!(
            load_gltf(&path, &GltfSelection::default()).unwrap().len(),
            2
        );
    }

    #[test]
    fn embedded_buffer_hierarchy_and_generated_tangents() {
        let dir = TempDir::new("embedded");
        let mut builder = Builder::default();
        let extra = hierarchy(&mut builder, false);
        let path = write_json(
            &dir,
            "model.gltf",
            &builder.document(Some(builder.data_uri()), extra),
        );

        let all = load_gltf(&path, &GltfSelection::default()).unwrap();
        assert_eq!(all.len(), 2);
        let quad = &all[0];
        assert_eq!(quad.name, "Quad/0");
        assert_eq!(quad.mesh.positions.len(), 4);
        assert_eq!(quad.mesh.indices.len(), 6);
        assert_well_formed(&quad.mesh);
        assert_winding_and_tangent_frame(&quad.mesh);
        // Generated tangents agree with the built-in quad's: +X, w = +1.
        for tangent in &quad.mesh.tangents {
            assert!((Vec3::new(tangent[0], tangent[1], tangent[2]) - Vec3::X).length() < 1e-5);
            assert_eq!(tangent[3], 1.0);
        }
        // The child's transform is the parent's times its own.
        let origin = quad.transform.transform_point3(Vec3::ZERO);
        assert!(
            (origin - Vec3::new(1.0, 3.0, 3.0)).length() < 1e-5,
            "{origin}"
        );
        let x = quad.transform.transform_vector3(Vec3::X);
        assert!(
            (x - Vec3::NEG_Z).length() < 1e-5,
            "90 degrees about +Y turns +X to -Z: {x}"
        );
        assert_eq!(
            quad.material.base_color_factor,
            Vec4::new(0.5, 0.25, 1.0, 1.0)
        );
        assert!(
            quad.material.base_color_texture.is_none() && quad.material.normal_texture.is_none()
        );
        // No material: glTF's default (white).
        assert_eq!(all[1].material.base_color_factor, Vec4::ONE);
        assert!(
            (all[1].transform.transform_point3(Vec3::X) - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6
        );

        // Selecting the child keeps the parent's transform; selecting the parent includes the child.
        let select = |node: Option<&str>, mesh: Option<&str>| {
            load_gltf(
                &path,
                &GltfSelection {
                    node: node.map(Into::into),
                    mesh: mesh.map(Into::into),
                },
            )
        };
        let child = select(Some("Child"), None).unwrap();
        assert_eq!(child.len(), 1);
        assert_eq!(child[0].transform, quad.transform);
        let parent = select(Some("Parent"), None).unwrap();
        assert_eq!(parent.len(), 1);
        assert_eq!(parent[0].name, "Quad/0");
        let by_mesh = select(None, Some("Quad2")).unwrap();
        assert_eq!(by_mesh.len(), 1);
        assert_eq!(by_mesh[0].name, "Quad2/0");
        assert!(
            select(Some("Parent"), Some("Quad2")).is_err(),
            "Quad2 is not below Parent"
        );

        let error = select(Some("Body"), None).unwrap_err().to_string();
        assert!(
            error.contains("model.gltf") && error.contains("`Body`"),
            "{error}"
        );
        assert!(error.contains("`Parent`, `Child`, `Other`"), "{error}");
        let error = select(None, Some("Body")).unwrap_err().to_string();
        assert!(error.contains("`Quad`, `Quad2`"), "{error}");
    }

    #[test]
    fn glb_with_tangents_and_without_normals() {
        let dir = TempDir::new("glb");
        let mut builder = Builder::default();
        let attributes = builder.quad_attributes(false, true);
        let indices = builder.quad_indices();
        let extra = json!({
            "nodes": [{ "name": "Quad", "mesh": 0 }],
            "meshes": [{ "name": "Quad", "primitives": [{ "attributes": attributes, "indices": indices }] }],
        });
        let path = dir.0.join("model.glb");
        std::fs::write(&path, glb(&builder.document(None, extra), &builder.bin)).unwrap();
        let primitives = load_gltf(&path, &GltfSelection::default()).unwrap();
        assert_eq!(
            primitives.len(),
            1,
            "a file without scenes draws its root nodes"
        );
        let mesh = &primitives[0].mesh;
        // Flat normals unweld the two triangles into six vertices.
        assert_eq!(mesh.positions.len(), 6);
        assert_eq!(mesh.indices, (0..6).collect::<Vec<u32>>());
        assert!(mesh.normals.iter().all(|&n| n == [0.0, 0.0, 1.0]));
        // The file's tangents are kept as written.
        assert!(mesh.tangents.iter().all(|&t| t == [0.0, 1.0, 0.0, -1.0]));
        assert_well_formed(mesh);
    }

    #[test]
    fn external_buffer_and_textures() {
        let dir = TempDir::new("external");
        let mut builder = Builder::default();
        let attributes = builder.quad_attributes(true, false);
        let indices = builder.quad_indices();
        let extra = json!({
            "nodes": [{ "name": "Quad", "mesh": 0 }],
            "meshes": [{ "name": "Quad", "primitives": [{ "attributes": attributes, "indices": indices, "material": 0 }] }],
            "materials": [{
                "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } },
                "normalTexture": { "index": 1, "scale": 0.5 },
            }],
            "textures": [{ "source": 0 }, { "source": 1 }],
            "images": [{ "uri": "albedo.png" }, { "uri": "normal.png" }],
        });
        std::fs::write(dir.0.join("model.bin"), &builder.bin).unwrap();
        let mut albedo = image::RgbaImage::new(8, 4);
        albedo.put_pixel(0, 0, image::Rgba([255, 0, 0, 255]));
        albedo.put_pixel(7, 3, image::Rgba([0, 0, 255, 128]));
        albedo.save(dir.0.join("albedo.png")).unwrap();
        image::RgbImage::from_pixel(2, 2, image::Rgb([128, 128, 255]))
            .save(dir.0.join("normal.png"))
            .unwrap();
        let path = write_json(
            &dir,
            "model.gltf",
            &builder.document(Some("model.bin".into()), extra),
        );

        let primitives = load_gltf(&path, &GltfSelection::default()).unwrap();
        let primitive = &primitives[0];
        assert_eq!(primitive.mesh.positions.len(), 4);
        let texture = primitive.material.base_color_texture.as_ref().unwrap();
        assert_eq!((texture.width, texture.height), (8, 4));
        assert_eq!(texture.rgba8.len(), 8 * 4 * 4);
        assert_eq!(&texture.rgba8[..4], &[255, 0, 0, 255]);
        assert_eq!(&texture.rgba8[texture.rgba8.len() - 4..], &[0, 0, 255, 128]);
        let (normal, scale) = primitive.material.normal_texture.as_ref().unwrap();
        assert_eq!((normal.width, normal.height, *scale), (2, 2, 0.5));
        assert_eq!(
            &normal.rgba8[..4],
            &[128, 128, 255, 255],
            "RGB gains an opaque alpha"
        );
    }

    #[test]
    fn mirrored_nodes_keep_faces_front_facing() {
        let dir = TempDir::new("mirrored");
        let mut builder = Builder::default();
        let attributes = builder.quad_attributes(true, false);
        let indices = builder.quad_indices();
        let extra = json!({
            "nodes": [{ "name": "Mirror", "mesh": 0, "scale": [-1.0, 1.0, 1.0] }],
            "meshes": [{ "name": "Quad", "primitives": [{ "attributes": attributes, "indices": indices }] }],
        });
        let path = write_json(
            &dir,
            "model.gltf",
            &builder.document(Some(builder.data_uri()), extra),
        );
        let primitive = &load_gltf(&path, &GltfSelection::default()).unwrap()[0];
        let reference = MeshData::builtin(crate::BuiltinMesh::Quad);
        // The same triangles with the last two corners swapped.
        assert_eq!(primitive.mesh.indices, vec![0, 2, 3, 0, 1, 2]);
        assert_ne!(primitive.mesh.indices, reference.indices);
        assert!(primitive.mesh.tangents.iter().all(|t| t[3] == -1.0));
        // After the transform, every triangle is CCW about its transformed normal.
        let m = primitive.transform;
        let normal_matrix = m.inverse().transpose();
        for triangle in primitive.mesh.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| {
                m.transform_point3(Vec3::from(primitive.mesh.positions[triangle[k] as usize]))
            });
            let n = normal_matrix
                .transform_vector3(Vec3::from(primitive.mesh.normals[triangle[0] as usize]));
            assert!((b - a).cross(c - a).dot(n) > 0.0);
        }
    }

    #[test]
    fn bad_primitives_are_clear_errors() {
        let dir = TempDir::new("bad");
        let mut builder = Builder::default();
        let uvs = builder.floats(&[[0.0f32, 0.0]; 3]);
        let positions = builder.floats(&[[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        let no_positions = json!({
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "name": "Body", "primitives": [{ "attributes": { "TEXCOORD_0": uvs } }] }],
        });
        let path = write_json(
            &dir,
            "nopos.gltf",
            &builder.document(Some(builder.data_uri()), no_positions),
        );
        let error = load_gltf(&path, &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("nopos.gltf") && error.contains("mesh `Body`, primitive 0"),
            "{error}"
        );
        assert!(
            error.contains("POSITION") && error.contains("re-export"),
            "{error}"
        );

        let lines = json!({
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "name": "Wire", "primitives": [{ "attributes": { "POSITION": positions }, "mode": 1 }] }],
        });
        let path = write_json(
            &dir,
            "lines.gltf",
            &builder.document(Some(builder.data_uri()), lines),
        );
        let error = load_gltf(&path, &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("lines.gltf")
                && error.contains("`Wire`")
                && error.contains("triangle lists"),
            "{error}"
        );

        // Positions alone are enough: indices, flat normals, zero UVs and tangents are filled in.
        let bare = json!({
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "primitives": [{ "attributes": { "POSITION": positions } }] }],
        });
        let path = write_json(
            &dir,
            "bare.gltf",
            &builder.document(Some(builder.data_uri()), bare),
        );
        let bare = &load_gltf(&path, &GltfSelection::default()).unwrap()[0];
        assert_eq!(bare.name, "mesh0/0");
        assert_eq!(bare.mesh.indices, vec![0, 1, 2]);
        assert_eq!(bare.mesh.normals, vec![[0.0, 0.0, 1.0]; 3]);
        assert_eq!(bare.mesh.uvs, vec![[0.0, 0.0]; 3]);
        assert_well_formed(&bare.mesh);

        let empty = json!({ "nodes": [{ "name": "Empty" }] });
        let path = write_json(
            &dir,
            "empty.gltf",
            &builder.document(Some(builder.data_uri()), empty),
        );
        let error = load_gltf(&path, &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(error.contains("no mesh primitives"), "{error}");

        let garbage = dir.0.join("garbage.glb");
        std::fs::write(&garbage, b"this is not a model").unwrap();
        let error = load_gltf(&garbage, &GltfSelection::default()).unwrap_err();
        assert!(matches!(error, SceneError::Invalid { .. }));
        let error = error.to_string();
        assert!(
            error.contains("garbage.glb") && error.contains("re-export"),
            "{error}"
        );

        let error = load_gltf(&dir.0.join("missing.gltf"), &GltfSelection::default()).unwrap_err();
        assert!(matches!(error, SceneError::Io { .. }), "{error}");
        assert!(error.to_string().contains("missing.gltf"));

        // A missing external buffer is the model's fault, not a missing model.
        let mut doc = builder.document(Some("gone.bin".into()), json!({ "nodes": [] }));
        doc["nodes"] = json!([]);
        let path = write_json(&dir, "gone.gltf", &doc);
        let error = load_gltf(&path, &GltfSelection::default()).unwrap_err();
        assert!(matches!(error, SceneError::Invalid { .. }), "{error}");
    }

    #[test]
    fn demo_model_loads() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models/demo_model.gltf");
        let primitives = load_gltf(&path, &GltfSelection::default()).unwrap();
        assert_eq!(primitives.len(), 1);
        let primitive = &primitives[0];
        assert!(
            (300..=3000).contains(&primitive.mesh.positions.len()),
            "{}",
            primitive.mesh.positions.len()
        );
        assert_well_formed(&primitive.mesh);
        assert_winding_and_tangent_frame(&primitive.mesh);
        let texture = primitive.material.base_color_texture.as_ref().unwrap();
        assert_eq!((texture.width, texture.height), (64, 64));
        // The mesh hangs under a translated parent.
        assert!(primitive.transform.transform_point3(Vec3::ZERO).length() > 0.1);
        let by_node = load_gltf(
            &path,
            &GltfSelection {
                node: Some("RoundedBox".into()),
                mesh: None,
            },
        )
        .unwrap();
        assert_eq!(by_node[0].transform, primitive.transform);
    }

    #[test]
    fn slices_load_like_files() {
        let mut builder = Builder::default();
        let extra = hierarchy(&mut builder, false);
        let name = Path::new("memory/model.glb");
        let bytes = glb(&builder.document(None, extra.clone()), &builder.bin);
        let from_glb = load_gltf_slice(&bytes, name, &GltfSelection::default()).unwrap();
        let json = serde_json::to_vec(&builder.document(Some(builder.data_uri()), extra)).unwrap();
        let from_json = load_gltf_slice(&json, name, &GltfSelection::default()).unwrap();
        assert_eq!(from_glb.len(), 2);
        for (a, b) in from_glb.iter().zip(&from_json) {
            assert_eq!(a.mesh, b.mesh);
            assert_eq!(a.transform, b.transform);
        }
        let error = load_gltf_slice(b"not a model", name, &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.starts_with("memory/model.glb: cannot import"),
            "{error}"
        );
    }

    #[test]
    fn accessor_counts_are_limited_before_reading() {
        // A sparse accessor without a buffer view reads as zeros but for the listed elements,
        // so a few bytes of JSON can claim any number of vertices.
        let mut builder = Builder::default();
        let mut attributes = builder.quad_attributes(true, false);
        let count = MAX_PRIMITIVE_VERTICES + 1;
        // glTF refuses an accessor with no data at all, but a sparse one needs only its
        // replaced elements: one here.
        let indices = builder.view(&0u32.to_le_bytes());
        let values = builder.view(&[0u8; 12]);
        builder.accessors.push(json!({
            "componentType": 5126, "count": count, "type": "VEC3",
            "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0],
            "sparse": {
                "count": 1,
                "indices": { "bufferView": indices, "componentType": 5125 },
                "values": { "bufferView": values }
            }
        }));
        attributes["POSITION"] = json!(builder.accessors.len() - 1);
        let extra = json!({
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "name": "Huge", "primitives": [{ "attributes": attributes }] }],
        });
        let bytes = glb(&builder.document(None, extra), &builder.bin);
        let error = load_gltf_slice(&bytes, Path::new("huge.glb"), &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(error.contains("mesh `Huge`, primitive 0"), "{error}");
        assert!(error.contains("16777217 vertices"), "{error}");
        assert!(error.contains("limit of 16777216"), "{error}");
    }

    #[test]
    fn images_larger_than_a_texture_are_refused() {
        let mut png = Vec::new();
        image::RgbaImage::new(MAX_TEXTURE_DIMENSION + 1, 1)
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let mut builder = Builder::default();
        let attributes = builder.quad_attributes(true, false);
        let extra = json!({
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "primitives": [{ "attributes": attributes, "material": 0 }] }],
            "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
            "textures": [{ "source": 0 }],
            "images": [{ "name": "wide", "uri": format!("data:image/png;base64,{}", base64(&png)) }],
        });
        let json = serde_json::to_vec(&builder.document(Some(builder.data_uri()), extra)).unwrap();
        let error = load_gltf_slice(&json, Path::new("wide.gltf"), &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(error.contains("image `wide` is 8193x1 pixels"), "{error}");
    }

    /// Fuzzing finding (gltf target): a GLB header with a total length of 0 made the gltf
    /// crate subtract 12 from it, an overflow panic with overflow checks on. The 12-byte input
    /// is the minimised crash.
    #[test]
    fn glb_header_length_shorter_than_the_header() {
        let bytes = include_bytes!("../tests/data/fuzz/glb_length_underflow.glb");
        let error = load_gltf_slice(bytes, Path::new("short.glb"), &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("total length of 0 bytes, but the file has 12"),
            "{error}"
        );
        // The same bytes from a file.
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/glb_length_underflow.glb");
        let error = load_gltf(&path, &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(error.contains("total length of 0 bytes"), "{error}");
        // A length past the end of the file is refused the same way.
        let mut long = bytes.to_vec();
        long[8..12].copy_from_slice(&100u32.to_le_bytes());
        let error = load_gltf_slice(&long, Path::new("long.glb"), &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("total length of 100 bytes, but the file has 12"),
            "{error}"
        );
    }

    /// Fuzzing findings (gltf target): documents the gltf crate panics on, in `gltf::import` as
    /// well as in slices. Each file is the hand-minimised crash input; each is read from memory
    /// and from disk.
    #[test]
    fn documents_the_gltf_crate_panics_on() {
        let cases = [
            ("image_without_source.gltf", "image 0 has neither a `uri` nor a `bufferView`"),
            (
                "image_view_without_mime_type.gltf",
                "image 0 is stored in a buffer view but has no `mimeType`",
            ),
            (
                "position_accessor_missing.gltf",
                "mesh `mesh0`, primitive 0: POSITION refers to accessor 0, but the file has 0 accessors",
            ),
        ];
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
        for (file, expected) in cases {
            let path = dir.join(file);
            let bytes = std::fs::read(&path).unwrap();
            let error = load_gltf_slice(&bytes, Path::new(file), &GltfSelection::default())
                .unwrap_err()
                .to_string();
            assert!(error.contains(expected), "{file}: {error}");
            let error = load_gltf(&path, &GltfSelection::default())
                .unwrap_err()
                .to_string();
            assert!(error.contains(expected), "{file} from disk: {error}");
        }
    }

    /// Fuzzing finding (gltf target, session 8): a primitive whose every triangle has two
    /// corners at one position made the mikktspace crate underflow its triangle count and read
    /// out of bounds (a segfault in release builds). The input is the fuzzer's (a 792-byte GLB).
    /// It now loads, with the fallback tangents: unit length, orthogonal to the normal.
    #[test]
    fn all_degenerate_triangles_skip_mikktspace() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/fuzz/all_triangles_degenerate_mikktspace.glb");
        let bytes = std::fs::read(&path).unwrap();
        let scene = load_gltf_slice(&bytes, &path, &GltfSelection::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let mesh = &scene[0].mesh;
        assert!(!mesh.tangents.is_empty());
        for (t, n) in mesh.tangents.iter().zip(&mesh.normals) {
            let t3 = glam::Vec3::new(t[0], t[1], t[2]);
            assert!((t3.length() - 1.0).abs() < 1e-4, "{t:?}");
            assert!(
                t3.dot(glam::Vec3::from(*n)).abs() < 1e-4,
                "{t:?} against {n:?}"
            );
        }
    }

    /// Fuzzing finding (gltf target): a NaN position made MikkTSpace's vertex merge loop
    /// forever. The input is the fuzzer's (a 784-byte GLB, one float of a seed turned NaN).
    #[test]
    fn non_finite_vertices_are_refused_before_tangent_generation() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/fuzz/nan_position_mikktspace_hang.glb");
        let error = load_gltf(&path, &GltfSelection::default())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("has a non-finite POSITION (NaN or infinity)"),
            "{error}"
        );
        // The same for each stream, built here.
        for attribute in ["NORMAL", "TEXCOORD_0"] {
            let mut builder = Builder::default();
            let mut attributes = builder.quad_attributes(true, false);
            attributes[attribute] = json!(match attribute {
                "NORMAL" => builder.floats(&[
                    [0.0, 0.0, 1.0],
                    [f32::INFINITY, 0.0, 1.0],
                    [0.0, 0.0, 1.0],
                    [0.0, 0.0, 1.0]
                ]),
                _ => builder.floats(&[[0.0, 0.0], [1.0, 0.0], [f32::NAN, 1.0], [0.0, 1.0]]),
            });
            let indices = builder.quad_indices();
            let extra = json!({
                "nodes": [{ "mesh": 0 }],
                "meshes": [{ "primitives": [{ "attributes": attributes, "indices": indices }] }],
            });
            let bytes = glb(&builder.document(None, extra), &builder.bin);
            let error = load_gltf_slice(&bytes, Path::new("m.glb"), &GltfSelection::default())
                .unwrap_err()
                .to_string();
            assert!(
                error.contains(&format!("has a non-finite {attribute}")),
                "{error}"
            );
        }
    }
}
