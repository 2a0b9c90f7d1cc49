//! What each fuzz target does with one input, as plain functions: the cargo-fuzz targets in
//! `fuzz/` call them under libFuzzer (nightly), and `tests/corpus.rs` replays every committed
//! corpus input through the same functions in the normal test suite (stable, no sanitizer).
//!
//! Each function accepts any bytes. An input the parsers refuse is fine (that is what they are
//! for); a finding is a panic, a hang, unbounded memory, or an invariant the functions assert:
//!
//! - a parsed scene passes [`Scene::validate`] (the parser promises the same checks);
//! - imported glTF meshes have one normal, UV and tangent per position, whole triangles and
//!   indices inside the vertex range, and images whose pixel data matches their size;
//! - a graph without custom WGSL (no `CustomFunction` node anywhere in its files) compiles, for
//!   every variant checked, to WGSL that naga_oil composes and naga validates: anything else is
//!   a compiler bug a user would meet as a confusing error.
//!
//! Inputs of the shader and graph targets may carry extra in-memory files after the main one
//! (see [`split_files`]), so WGSL files, sub graphs and custom-function files are fuzzed too.

#![warn(missing_docs)]
// No panics on input-derived data outside tests (docs/reliability.md, "Panics"), except the
// harness's own `panic!`s: a panic is how a fuzz target reports a finding.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use penumbra_graph::CompiledGraph;
use penumbra_scene::{GltfSelection, MeshData, MeshRef, Scene};
use penumbra_shader::{ShaderAsset, ShaderCompiler};

/// The folder the in-memory files of one input live in.
pub const MEMORY_DIR: &str = "mem";

/// The line that starts each extra file of an input: `\n---- file: NAME\n`, followed by the
/// file's text up to the next such line (or the end). `NAME` is relative to [`MEMORY_DIR`].
pub const FILE_SEPARATOR: &str = "\n---- file: ";

/// How many variants of each pass the shader and graph targets compile per input. Every
/// variant is a full naga_oil composition and naga validation (milliseconds each); the first
/// variants cover the keyword-free code and each keyword set's first entries, and a fuzzer
/// reaches the others by reordering the sets. `penumbra check` compiles all of them.
pub const VARIANTS_PER_PASS: usize = 8;

/// How many node previews the graph target compiles per input (first nodes in file order).
pub const PREVIEWS_PER_GRAPH: usize = 4;

/// Splits an input into its main file and the extra files after it (see [`FILE_SEPARATOR`]).
/// Extra files are keyed by `mem/NAME`, as a main file at `mem/...` resolves relative paths.
pub fn split_files(text: &str) -> (&str, HashMap<PathBuf, String>) {
    let mut parts = text.split(FILE_SEPARATOR);
    let main = parts.next().unwrap_or_default();
    let mut files = HashMap::new();
    for part in parts {
        let (name, body) = part.split_once('\n').unwrap_or((part, ""));
        files.insert(Path::new(MEMORY_DIR).join(name.trim()), body.to_string());
    }
    (main, files)
}

/// Joins a main file and extra files into one input, the inverse of [`split_files`] (for
/// seeding corpora from example folders).
pub fn join_files(main: &str, files: &[(&str, &str)]) -> String {
    let mut out = main.to_string();
    for (name, body) in files {
        out.push_str(FILE_SEPARATOR);
        out.push_str(name);
        out.push('\n');
        out.push_str(body);
    }
    out
}

thread_local! {
    /// One shader compiler per thread: creating one composes the whole shader library.
    static COMPILER: RefCell<Option<ShaderCompiler>> = const { RefCell::new(None) };
}

fn with_compiler<T>(f: impl FnOnce(&mut ShaderCompiler) -> T) -> T {
    COMPILER.with(|cell| {
        let mut slot = cell.borrow_mut();
        let compiler = slot.get_or_insert_with(|| match ShaderCompiler::new() {
            Ok(compiler) => compiler,
            // The library is compiled into the crate: failing here is a build problem.
            Err(e) => panic!("the shader library does not compile: {e}"),
        });
        f(compiler)
    })
}

/// The `scene` target: scene TOML text through [`Scene::parse`] (the parser reads no files:
/// glTF, texture, shader and graph paths are only resolved), then what the renderer derives
/// from a scene without a GPU (validation, transforms, camera matrices, built-in meshes).
pub fn scene(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(scene) = Scene::parse(text, Some(Path::new("mem/fuzz.scene.toml"))) else {
        return;
    };
    if let Err(e) = scene.validate() {
        panic!("a parsed scene fails Scene::validate: {e}");
    }
    let _ = scene.camera.view_matrix();
    let _ = scene.camera.projection_matrix(16.0 / 9.0);
    let _ = scene.camera.near_far();
    let _ = penumbra_scene::ShadowSettings::default_splits(scene.shadows.cascade_count);
    for object in &scene.objects {
        let _ = object.transform();
        if let MeshRef::Builtin(mesh) = object.mesh {
            check_mesh("builtin", &MeshData::builtin(mesh));
        }
    }
}

/// The `shader` target: `.shader.toml` text (plus its WGSL files, see [`split_files`]) through
/// [`ShaderAsset::parse_with`], then the first [`VARIANTS_PER_PASS`] variants of every pass
/// composed and validated. Any error is fine; a panic is a finding.
pub fn shader(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (main, files) = split_files(text);
    let Ok(asset) = ShaderAsset::parse_with(main, Path::new("mem/fuzz.shader.toml"), &files) else {
        return;
    };
    let _ = penumbra_shader::MaterialLayout::of(&asset).wgsl(&asset);
    with_compiler(|compiler| {
        for pass in &asset.passes {
            let _ = pass.select_variant(&Default::default());
            for key in pass.declared_variants().iter().take(VARIANTS_PER_PASS) {
                let _ = compiler.compile(&asset, pass, key, &[]);
            }
        }
    });
}

/// The `graph` target: `.graph.json` text (plus sub graphs, custom-function files and textures,
/// see [`split_files`]) through resolution, WGSL generation of the shader and of the first
/// [`PREVIEWS_PER_GRAPH`] node previews, and composition and naga validation of the first
/// [`VARIANTS_PER_PASS`] variants of each pass. Without custom WGSL, a variant that does not
/// validate panics with the message and the generated source: that is a compiler bug.
pub fn graph(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (main, files) = split_files(text);
    let Ok(resolved) = penumbra_graph::parse(main, Path::new("mem/fuzz.graph.json"), &files) else {
        return;
    };
    // Custom functions are the user's own WGSL: naga may rightly reject it.
    let custom_wgsl = text.contains("CustomFunction");
    if let Ok(compiled) = penumbra_graph::compile(&resolved) {
        validate_graph(&compiled, custom_wgsl);
    }
    for node in resolved.nodes.iter().take(PREVIEWS_PER_GRAPH) {
        if let Ok(preview) = penumbra_graph::compile_preview(&resolved, &node.id) {
            validate_graph(&preview, custom_wgsl);
        }
    }
}

fn validate_graph(compiled: &CompiledGraph, custom_wgsl: bool) {
    with_compiler(|compiler| {
        for pass in &compiled.asset.passes {
            for key in pass.declared_variants().iter().take(VARIANTS_PER_PASS) {
                match compiler.compile(&compiled.asset, pass, key, &[]) {
                    Ok(_) => {}
                    Err(_) if custom_wgsl => {}
                    Err(e) => panic!(
                        "the graph compiler generated WGSL that does not validate: {e}\n\
                         ---- pass `{}` ----\n{}",
                        pass.name, pass.source
                    ),
                }
            }
        }
    });
}

/// The `gltf` target: glTF JSON or GLB bytes through [`penumbra_scene::load_gltf_slice`]; every
/// imported primitive must be complete (see the crate docs).
pub fn gltf(data: &[u8]) {
    let Ok(primitives) =
        penumbra_scene::load_gltf_slice(data, Path::new("mem/fuzz.glb"), &GltfSelection::default())
    else {
        return;
    };
    for primitive in &primitives {
        check_mesh(&primitive.name, &primitive.mesh);
        let material = &primitive.material;
        let images = material
            .base_color_texture
            .iter()
            .chain(material.normal_texture.as_ref().map(|(image, _)| image));
        for image in images {
            let expected = image.width as usize * image.height as usize * 4;
            assert_eq!(
                image.rgba8.len(),
                expected,
                "{}: a {}x{} image has {} bytes of RGBA8",
                primitive.name,
                image.width,
                image.height,
                image.rgba8.len()
            );
        }
    }
}

/// The invariants the renderer relies on when it uploads a mesh.
fn check_mesh(name: &str, mesh: &MeshData) {
    let count = mesh.positions.len();
    assert_eq!(mesh.normals.len(), count, "{name}: one normal per position");
    assert_eq!(mesh.uvs.len(), count, "{name}: one UV per position");
    assert_eq!(
        mesh.tangents.len(),
        count,
        "{name}: one tangent per position"
    );
    assert!(
        mesh.indices.len().is_multiple_of(3),
        "{name}: whole triangles"
    );
    assert!(
        mesh.indices.iter().all(|&i| (i as usize) < count),
        "{name}: indices inside the vertex range"
    );
}

/// Called once by each fuzz target before its first input. libfuzzer-sys installs a panic hook
/// that aborts at once, which would turn the panics the libraries deliberately catch and report
/// as errors (naga_oil's internal unwraps in `ShaderCompiler::compile`, the gltf crate's reader)
/// into crashes; the default hook only prints. A panic that escapes a target still ends the run
/// as a crash: libfuzzer-sys catches it and aborts.
pub fn fuzz_init() {
    let _ = std::panic::take_hook();
}

/// The fuzz targets by name (the names of `fuzz/fuzz_targets/*.rs` and `fuzz/corpus/*`).
#[allow(clippy::type_complexity)]
pub const TARGETS: &[(&str, fn(&[u8]))] = &[
    ("scene", scene),
    ("shader", shader),
    ("graph", graph),
    ("gltf", gltf),
];

/// The committed corpus folder of a target: `fuzz/corpus/NAME` in the repository.
pub fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target)
}
