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
            .chain(material.normal_texture.as_ref().map(|(image, _)| image))
            .chain(&material.metallic_roughness_texture)
            .chain(material.occlusion_texture.as_ref().map(|(image, _)| image))
            .chain(&material.emissive_texture);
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

/// A scratch folder of this thread for the targets whose code reads and writes files (the Unity
/// importer walks a project folder; the editor's calls read and save graphs): under the system
/// temporary folder, named by process and thread so parallel tests do not share one.
fn scratch(target: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    thread_local! {
        static INDEX: usize = NEXT.fetch_add(1, Ordering::Relaxed);
    }
    let index = INDEX.with(|i| *i);
    std::env::temp_dir().join(format!(
        "penumbra-fuzz-{target}-{}-{index}",
        std::process::id()
    ))
}

/// Whether an input's file name is a plain relative path (no `..`, not absolute), so that
/// writing it stays inside the scratch folder.
fn plain_relative(name: &Path) -> bool {
    !name.as_os_str().is_empty()
        && name
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)))
}

/// The `unity` target: a Unity `.shadergraph` (or `.shadersubgraph`, when its text has a
/// `SubGraphOutputNode`) plus extra files of its Unity project (`.meta` files, sub graphs,
/// custom-function `.wgsl`, textures; see [`split_files`], names relative to the project
/// folder), written to a scratch project folder and imported with
/// [`penumbra_unity_import::import`] as `penumbra import unity` does. Then the imported graph
/// is resolved, compiled and validated as the `graph` target does.
///
/// A finding is a panic, or an imported graph that penumbra-graph refuses for a reason the
/// import report does not give: every resolve or compile error must name a node the report
/// marks unsupported (a placeholder, a custom function without WGSL) or a Custom Function
/// node (whose WGSL is the user's file) or a node such a node feeds, be the "has errors
/// (reported above)" summary of such a node's sub graph, or be a missing file the report warns
/// about. The importer promises exactly that (its fixture test checks the same on the
/// real graphs), so anything else is an importer bug a user would meet as a confusing error.
/// As in the `graph` target, WGSL naga rejects is a finding unless the imported graph has a
/// `CustomFunction` node.
pub fn unity(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (main, files) = split_files(text);
    let dir = scratch("unity");
    let _ = std::fs::remove_dir_all(&dir);
    if std::fs::create_dir_all(dir.join("Assets")).is_err() {
        return;
    }
    let ext = if main.contains("SubGraphOutputNode") {
        "shadersubgraph"
    } else {
        "shadergraph"
    };
    let source = dir.join("Assets").join(format!("fuzz.{ext}"));
    let mut written: HashMap<PathBuf, String> = HashMap::new();
    if std::fs::write(&source, main).is_err() {
        return;
    }
    for (name, body) in &files {
        // split_files keys names by `mem/NAME`; here they are relative to the project.
        let name = name.strip_prefix(MEMORY_DIR).unwrap_or(name);
        if !plain_relative(name) {
            continue;
        }
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            let _ = std::fs::create_dir_all(parent);
        }
        // A name may collide with a folder another name made: that file is simply absent.
        if path != source && std::fs::write(&path, body).is_ok() {
            written.insert(path, body.clone());
        }
    }
    let out = dir.join("out").join(if ext == "shadergraph" {
        "fuzz.graph.json"
    } else {
        "fuzz.subgraph.json"
    });
    let options = penumbra_unity_import::ImportOptions {
        out: Some(out.clone()),
        unity_project: Some(dir.clone()),
        map_known_functions: true,
        ..Default::default()
    };
    let Ok(imported) = penumbra_unity_import::import(&source, &options) else {
        return;
    };
    // The imported files beside the project's, in memory, as `write_files` would leave them.
    let mut memory = written;
    for file in &imported.files {
        memory.insert(
            file.path.clone(),
            String::from_utf8_lossy(&file.contents).into_owned(),
        );
    }
    let Some(graph_text) = memory.get(&out).cloned() else {
        panic!("the import has no file {}", out.display());
    };
    let report = &imported.report;
    // Unsupported nodes, and Custom Function nodes: their WGSL is the user's file, which may
    // rightly fail to define the function or to compile.
    let unsupported: Vec<&str> = report
        .graphs
        .iter()
        .flat_map(|g| &g.nodes)
        .filter(|n| {
            n.outcome == penumbra_unity_import::Outcome::Unsupported
                || n.unity_type.contains("CustomFunction")
        })
        .flat_map(|n| n.ids.iter().map(String::as_str))
        .collect();
    // Nodes an unsupported node feeds: a placeholder's output is no texture, no value of the
    // type the input needs, so their errors are the placeholder's consequence.
    let fed: Vec<String> = serde_json::from_str::<serde_json::Value>(&graph_text)
        .ok()
        .and_then(|doc| doc.get("edges").and_then(|e| e.as_array()).cloned())
        .unwrap_or_default()
        .iter()
        .filter_map(|edge| {
            let from = edge.get("from")?.as_str()?.split('.').next()?;
            let to = edge.get("to")?.as_str()?.split('.').next()?;
            unsupported.contains(&from).then(|| to.to_string())
        })
        .collect();
    let missing_file = report
        .attention
        .iter()
        .any(|a| a.contains("file is missing"));
    let explained = |e: &penumbra_graph::GraphError| {
        e.node
            .as_deref()
            .is_some_and(|n| unsupported.contains(&n) || fed.iter().any(|f| f == n))
            || e.message.contains("has errors (reported above)")
            || (e.message.contains("does not exist") && missing_file)
    };
    let check = |stage: &str, errors: &penumbra_graph::GraphErrors| {
        for e in &errors.0 {
            assert!(
                explained(e),
                "the imported graph fails to {stage} for a reason the report does not give: {e}\n\
                 ---- report ----\n{}\n---- {} ----\n{graph_text}",
                report.text(),
                out.display()
            );
        }
    };
    let resolved = match penumbra_graph::parse(&graph_text, &out, &memory) {
        Ok(resolved) => resolved,
        Err(errors) => return check("resolve", &errors),
    };
    if resolved.doc.kind == penumbra_graph::GraphKind::SubGraph {
        return;
    }
    let custom_wgsl = memory.values().any(|t| t.contains("CustomFunction"));
    match penumbra_graph::compile(&resolved) {
        Ok(compiled) => validate_graph(&compiled, custom_wgsl),
        Err(errors) => check("compile", &errors),
    }
}

/// The `editor_request` target: what one request to the editor server carries, through the
/// functions its handlers use, on a scratch project (a copy of `examples/graphs/cel`, a
/// symlink `escape` leading out of it, and a folder `outside` beside it). No server is started
/// and no GPU is opened (previews are queued, never drawn).
///
/// The input's first line names the call, the rest is what it carries:
/// - `check`, `connect`, `compatible`, `compile`, `previews`, `save`, `new`: the JSON body of
///   `POST /api/NAME` ([`penumbra_editor::api::call_json`]; `check` runs with `validate`
///   off: validating every variant is the `graph` target's work, and would take seconds);
/// - `graph`: the `path` of `GET /api/graph`;
/// - `page`: the URI path of a page file ([`penumbra_editor::api::page_file`]).
///
/// A finding is a panic, a path the project accepts that lies outside it (lexically, or through
/// a symlink), a page file outside the page folder, or any change to `outside` (a save that
/// escaped).
pub fn editor_request(data: &[u8]) {
    use penumbra_editor::api;
    let (call, body) = match data.iter().position(|&b| b == b'\n') {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let Ok(call) = std::str::from_utf8(call) else {
        return;
    };
    let call = call.trim();
    let writes = matches!(call, "save" | "new");
    let Some(state) = editor_state(writes) else {
        return;
    };
    let root = state.project.root.clone();
    match call {
        "graph" => {
            let rel = String::from_utf8_lossy(body);
            check_confined(&state, &rel);
            let _ = api::load_graph_file(&state, &rel);
        }
        "page" => {
            let uri = String::from_utf8_lossy(body);
            if let Ok(path) = api::page_file(&state.page, &uri) {
                assert!(
                    path.starts_with(&state.page)
                        && path
                            .strip_prefix(&state.page)
                            .is_ok_and(|rel| plain_relative(rel) || rel.as_os_str().is_empty()),
                    "page file `{uri}` resolves to {} outside the page {}",
                    path.display(),
                    state.page.display()
                );
            }
        }
        name if api::JSON_CALLS.contains(&name) => {
            let mut value: Option<serde_json::Value> = serde_json::from_slice(body).ok();
            let mut body = body.to_vec();
            if let Some(serde_json::Value::Object(object)) = &mut value {
                for key in ["path", "main_model"] {
                    if let Some(serde_json::Value::String(rel)) = object.get(key) {
                        check_confined(&state, rel);
                    }
                }
                if name == "check" {
                    object.insert("validate".into(), false.into());
                    body = serde_json::to_vec(&object).unwrap_or(body);
                }
            }
            let _ = api::call_json(&state, name, &body);
        }
        _ => return,
    }
    if writes {
        check_outside_untouched(&root);
    }
}

/// The files `outside` holds (beside the editor's scratch project): what a request must never
/// change.
const OUTSIDE: &[(&str, &str)] = &[("secret.graph.json", "{}\n"), ("note.txt", "outside\n")];

thread_local! {
    /// The scratch project of this thread, rebuilt after any call that may write.
    static EDITOR: RefCell<Option<std::sync::Arc<penumbra_editor::State>>> =
        const { RefCell::new(None) };
}

/// The editor state over this thread's scratch project; `fresh` rebuilds the project first
/// (after a save, so that every input starts from the same files).
fn editor_state(fresh: bool) -> Option<std::sync::Arc<penumbra_editor::State>> {
    EDITOR.with(|cell| {
        let mut slot = cell.borrow_mut();
        if fresh || slot.is_none() {
            *slot = build_editor_project().ok();
        }
        slot.clone()
    })
}

fn build_editor_project() -> std::io::Result<std::sync::Arc<penumbra_editor::State>> {
    let dir = scratch("editor");
    let _ = std::fs::remove_dir_all(&dir);
    let project = dir.join("project");
    let cel = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel");
    std::fs::create_dir_all(project.join("cel"))?;
    for entry in std::fs::read_dir(&cel)? {
        let entry = entry?;
        std::fs::copy(entry.path(), project.join("cel").join(entry.file_name()))?;
    }
    let outside = dir.join("outside");
    std::fs::create_dir_all(&outside)?;
    for (name, text) in OUTSIDE {
        std::fs::write(outside.join(name), text)?;
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("../outside", project.join("escape"))?;
        std::os::unix::fs::symlink(
            "../outside/secret.graph.json",
            project.join("link.graph.json"),
        )?;
    }
    let page = dir.join("page");
    std::fs::create_dir_all(&page)?;
    std::fs::write(page.join("index.html"), "<!doctype html>")?;
    Ok(penumbra_editor::state_without_server(
        penumbra_editor::Project::new(&project)?,
        page,
    ))
}

/// A path the project accepts lies inside it, lexically and on disk.
fn check_confined(state: &penumbra_editor::State, rel: &str) {
    let Ok(path) = state.project.resolve(rel) else {
        return;
    };
    let root = &state.project.root;
    let inside = path.strip_prefix(root).is_ok_and(|r| {
        r.components().all(|c| {
            matches!(
                c,
                std::path::Component::Normal(_) | std::path::Component::CurDir
            )
        })
    });
    assert!(
        inside,
        "path `{rel}` is accepted as {}, outside the project {}",
        path.display(),
        root.display()
    );
    // On disk: the deepest part of the path that exists, with every symlink resolved.
    let mut existing = path.clone();
    while !existing.exists() && existing.symlink_metadata().is_err() && existing.pop() {}
    if let Ok(real) = existing.canonicalize() {
        assert!(
            real.starts_with(root),
            "path `{rel}` is accepted, but {} resolves to {}, outside the project {}",
            existing.display(),
            real.display(),
            root.display()
        );
    }
}

/// `outside` still holds exactly its files, and the scratch folder nothing new.
fn check_outside_untouched(project: &Path) {
    let Some(dir) = project.parent() else {
        return;
    };
    let outside = dir.join("outside");
    let mut names: Vec<String> = std::fs::read_dir(&outside)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let mut expected: Vec<String> = OUTSIDE.iter().map(|(n, _)| n.to_string()).collect();
    expected.sort();
    assert_eq!(
        names,
        expected,
        "a request wrote into {}",
        outside.display()
    );
    for (name, text) in OUTSIDE {
        let now = std::fs::read_to_string(outside.join(name)).unwrap_or_default();
        assert_eq!(
            &now,
            text,
            "a request changed {}",
            outside.join(name).display()
        );
    }
    let mut top: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    top.sort();
    assert_eq!(
        top,
        ["outside", "page", "project"],
        "a request wrote into {}",
        dir.display()
    );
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
    ("unity", unity),
    ("editor_request", editor_request),
];

/// The committed corpus folder of a target: `fuzz/corpus/NAME` in the repository.
pub fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target)
}
