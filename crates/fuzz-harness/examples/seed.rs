//! Writes seed inputs for every fuzz target to `fuzz/seeds/TARGET/` from the repository's
//! examples, documentation, node library and Unity fixtures: `cargo build --workspace --examples`,
//! then `target/debug/examples/seed` (see docs/reliability.md).
//! `cargo fuzz cmin` then minimises seeds and findings into the committed `fuzz/corpus/TARGET/`
//! (docs/reliability.md gives the commands).

use std::path::{Path, PathBuf};

use penumbra_fuzz_harness::join_files;
use penumbra_graph::nodes::{library, Settings};
use serde_json::json;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The fenced code blocks of a markdown file in `language`.
fn blocks(path: &str, language: &str) -> Vec<String> {
    let text = read(path);
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match &mut current {
            None if line.trim_start() == format!("```{language}") => current = Some(String::new()),
            Some(block) if line.trim_start() == "```" => {
                out.push(std::mem::take(block));
                current = None;
            }
            Some(block) => {
                block.push_str(line);
                block.push('\n');
            }
            None => {}
        }
    }
    out
}

struct Seeds {
    dir: PathBuf,
    count: usize,
}

impl Seeds {
    fn new(target: &str) -> Seeds {
        let dir = root().join("fuzz/seeds").join(target);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("a seed folder");
        Seeds { dir, count: 0 }
    }

    fn add(&mut self, name: &str, data: impl AsRef<[u8]>) {
        std::fs::write(self.dir.join(name), data).expect("a seed file");
        self.count += 1;
    }
}

fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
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

fn scene_seeds() -> usize {
    let mut seeds = Seeds::new("scene");
    // reference_many is 144 KiB of repeated objects: the other two cover the same keys.
    for name in ["demo", "reference"] {
        seeds.add(name, read(&format!("examples/scenes/{name}.scene.toml")));
    }
    for (i, block) in blocks("docs/scene-format.md", "toml").iter().enumerate() {
        seeds.add(&format!("doc{i}"), block);
    }
    seeds.add("empty", "");
    seeds.count
}

fn shader_seeds() -> usize {
    let mut seeds = Seeds::new("shader");
    let forward = read("examples/shaders/my_lit/my_lit_forward.wgsl");
    let caster = read("examples/shaders/my_lit/my_lit_shadow_caster.wgsl");
    let files = [
        ("my_lit_forward.wgsl", forward.as_str()),
        ("my_lit_shadow_caster.wgsl", caster.as_str()),
    ];
    seeds.add(
        "my_lit",
        join_files(&read("examples/shaders/my_lit/my_lit.shader.toml"), &files),
    );
    for (i, block) in blocks("docs/shader-format.md", "toml").iter().enumerate() {
        // Documentation blocks name other WGSL files; give each name my_lit's forward source.
        let mut extra: Vec<(String, &str)> = Vec::new();
        for line in block.lines() {
            if let Some(rest) = line.trim().strip_prefix("source = \"") {
                if let Some(name) = rest.strip_suffix('"') {
                    extra.push((name.to_string(), forward.as_str()));
                }
            }
        }
        let extra: Vec<(&str, &str)> = extra.iter().map(|(n, t)| (n.as_str(), *t)).collect();
        seeds.add(&format!("doc{i}"), join_files(block, &extra));
    }
    seeds.count
}

fn graph_seeds() -> usize {
    let mut seeds = Seeds::new("graph");
    let cel = "examples/graphs/cel";
    let sub = read(&format!("{cel}/main_lighting.subgraph.json"));
    let wgsl = read(&format!("{cel}/get_lighting.wgsl"));
    seeds.add(
        "cel",
        join_files(
            &read(&format!("{cel}/cel.graph.json")),
            &[
                ("main_lighting.subgraph.json", &sub),
                ("get_lighting.wgsl", &wgsl),
                ("lighting_ramp.png", ""),
                ("lighting_ramp_dark.png", ""),
            ],
        ),
    );
    seeds.add(
        "cel_subgraph",
        join_files(&sub, &[("get_lighting.wgsl", &wgsl)]),
    );
    for (i, block) in blocks("docs/graph-format.md", "json").iter().enumerate() {
        seeds.add(&format!("doc{i}"), block);
    }
    // One graph per node type, its first output wired to the unlit colour, so every node's
    // code generation is a mutation away.
    for def in library() {
        let empty = serde_json::Map::new();
        let output = (def.build)(&Settings::new(&empty))
            .ok()
            .and_then(|spec| spec.outputs.first().map(|p| p.name.clone()));
        let mut nodes = vec![json!({"id": "n", "type": def.name})];
        let mut edges = Vec::new();
        if matches!(def.name, "SampleTexture2D" | "SampleTexture2DLOD") {
            nodes.push(json!({"id": "t", "type": "Property", "property": "_Texture"}));
            edges.push(json!({"from": "t.Out", "to": "n.Texture"}));
        }
        let outputs = match output {
            Some(port) => json!({"BaseColor": format!("n.{port}")}),
            None => json!({}),
        };
        let doc = json!({
            "format": 1,
            "kind": "unlit",
            "properties": [{"name": "Texture", "reference": "_Texture", "type": "texture2d", "default": "white"}],
            "keywords": [{"name": "On", "reference": "_ON", "type": "boolean", "definition": "shader_feature"}],
            "nodes": nodes,
            "edges": edges,
            "outputs": outputs,
        });
        seeds.add(
            &format!("node_{}", def.name),
            serde_json::to_string(&doc).expect("JSON"),
        );
    }
    seeds.count
}

/// A glTF document with one triangle drawn by a node and its mirrored child, with its buffer
/// embedded as a `data:` URI, and that buffer.
fn triangle(
    with_indices: bool,
    uvs: bool,
    normals: bool,
    texture: Option<&[u8]>,
) -> (serde_json::Value, Vec<u8>) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut attributes = serde_json::Map::new();
    let mut add = |bin: &mut Vec<u8>, data: Vec<u8>, count: usize, ty: &str, component: u32| {
        let offset = bin.len();
        bin.extend_from_slice(&data);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()}));
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": component, "count": count, "type": ty}));
        accessors.len() - 1
    };
    let floats = |values: &[f32]| {
        values
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>()
    };
    let positions = add(
        &mut bin,
        floats(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]),
        3,
        "VEC3",
        5126,
    );
    attributes.insert("POSITION".into(), json!(positions));
    if normals {
        let n = add(
            &mut bin,
            floats(&[0., 0., 1., 0., 0., 1., 0., 0., 1.]),
            3,
            "VEC3",
            5126,
        );
        attributes.insert("NORMAL".into(), json!(n));
    }
    if uvs {
        let t = add(&mut bin, floats(&[0., 0., 1., 0., 0., 1.]), 3, "VEC2", 5126);
        attributes.insert("TEXCOORD_0".into(), json!(t));
    }
    let mut primitive = json!({"attributes": attributes});
    if with_indices {
        let i = add(
            &mut bin,
            [0u16, 1, 2].iter().flat_map(|v| v.to_le_bytes()).collect(),
            3,
            "SCALAR",
            5123,
        );
        primitive["indices"] = json!(i);
    }
    // glTF requires bounds on POSITION.
    accessors[positions]["min"] = json!([0, 0, 0]);
    accessors[positions]["max"] = json!([1, 1, 0]);
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "tri", "mesh": 0, "translation": [0, 1, 0], "children": [1]}, {"name": "child", "mesh": 0, "scale": [-1, 1, 1]}],
        "meshes": [{"name": "triangle", "primitives": [primitive]}],
        "bufferViews": views,
        "accessors": accessors,
    });
    if let Some(png) = texture {
        doc["images"] = json!([{"uri": format!("data:image/png;base64,{}", base64(png))}]);
        doc["textures"] = json!([{"source": 0}]);
        doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [1, 0.5, 0.5, 1]}, "normalTexture": {"index": 0, "scale": 0.5}}]);
        doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    }
    doc["buffers"] = json!([{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin))}]);
    (doc, bin)
}

/// The same document as GLB: the buffer in the binary chunk.
fn glb(mut doc: serde_json::Value, bin: &[u8]) -> Vec<u8> {
    doc["buffers"] = json!([{"byteLength": bin.len()}]);
    let mut json_bytes = serde_json::to_vec(&doc).expect("JSON");
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

fn gltf_seeds() -> usize {
    let mut seeds = Seeds::new("gltf");
    let png = std::fs::read(root().join("assets/models/demo_model_normal.png")).expect("a PNG");
    #[allow(clippy::type_complexity)]
    let cases: [(&str, bool, bool, bool, Option<&[u8]>); 4] = [
        ("plain", false, false, false, None),
        ("indexed_uv", true, true, false, None),
        ("indexed_uv_normals", true, true, true, None),
        ("textured", true, true, true, Some(&png)),
    ];
    for (name, indices, uvs, normals, texture) in cases {
        let (doc, bin) = triangle(indices, uvs, normals, texture);
        seeds.add(
            &format!("{name}.gltf"),
            serde_json::to_vec(&doc).expect("JSON"),
        );
        seeds.add(&format!("{name}.glb"), glb(doc, &bin));
    }
    seeds.count
}

/// Every file under `dir`, as paths relative to `base` with `/` separators, sorted.
fn files_under(dir: &Path, base: &Path, out: &mut Vec<String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(&p, base, out);
        } else if let Ok(rel) = p.strip_prefix(base) {
            out.push(rel.to_string_lossy().replace('\\', "/"));
        }
    }
}

fn unity_seeds() -> usize {
    let mut seeds = Seeds::new("unity");
    let fixtures = root().join("tests/data/unity-graphs");
    let wgsl = read("examples/graphs/cel/get_lighting.wgsl");
    let mut projects: Vec<_> = std::fs::read_dir(&fixtures)
        .expect("the Unity fixtures")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("Assets").is_dir())
        .collect();
    projects.sort();
    for project in projects {
        let mut files = Vec::new();
        files_under(&project.join("Assets"), &project, &mut files);
        let texts: Vec<(String, String)> = files
            .iter()
            .map(|f| {
                let text = std::fs::read_to_string(project.join(f)).unwrap_or_default();
                (f.clone(), text)
            })
            .collect();
        let project_name = project.file_name().unwrap_or_default().to_string_lossy();
        for (name, text) in &texts {
            if !(name.ends_with(".shadergraph") || name.ends_with(".shadersubgraph")) {
                continue;
            }
            // The project's .meta files and other sub graphs (not its other graphs: they would
            // only make the input larger), and for a Custom Function's HLSL file (present only
            // as a .meta) the HLSL and the WGSL that replaces it, so that path is covered.
            let mut extra: Vec<(String, String)> = texts
                .iter()
                .filter(|(n, _)| n != name && !n.ends_with(".shadergraph"))
                .cloned()
                .collect();
            for (n, _) in &texts {
                // The cel project's GetLighting.hlsl is the seed's get_lighting.wgsl.
                if let Some(hlsl) = n
                    .strip_suffix("GetLighting.hlsl.meta")
                    .map(|h| format!("{h}GetLighting"))
                {
                    let hlsl = hlsl.as_str();
                    extra.push((format!("{hlsl}.hlsl"), String::new()));
                    extra.push((format!("{hlsl}.wgsl"), wgsl.clone()));
                }
            }
            let extra: Vec<(&str, &str)> = extra
                .iter()
                .map(|(n, t)| (n.as_str(), t.as_str()))
                .collect();
            let stem = Path::new(name)
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy();
            seeds.add(&format!("{project_name}_{stem}"), join_files(text, &extra));
        }
    }
    seeds.count
}

fn editor_seeds() -> usize {
    let mut seeds = Seeds::new("editor_request");
    let cel: serde_json::Value =
        serde_json::from_str(&read("examples/graphs/cel/cel.graph.json")).expect("the cel graph");
    let lit: serde_json::Value = json!({
        "format": 1, "kind": "lit", "name": "t",
        "properties": [{"name": "Base Color", "reference": "_BaseColor", "type": "color", "default": [1, 1, 1, 1]}],
        "keywords": [],
        "nodes": [{"id": "base_color", "type": "Property", "property": "_BaseColor"}, {"id": "m", "type": "Multiply"}],
        "edges": [],
        "outputs": {"BaseColor": "base_color.Out"}
    });
    let mut add = |name: &str, call: &str, body: String| {
        seeds.add(name, format!("{call}\n{body}"));
    };
    let body = |v: serde_json::Value| serde_json::to_string(&v).expect("JSON");
    let path = "cel/cel.graph.json";
    add(
        "check_cel",
        "check",
        body(json!({"path": path, "doc": cel})),
    );
    add(
        "check_lit",
        "check",
        body(json!({"path": "t.graph.json", "doc": lit})),
    );
    add(
        "connect",
        "connect",
        body(json!({"path": "t.graph.json", "doc": lit, "from": "base_color.Out", "to": "m.A"})),
    );
    add(
        "compatible_from",
        "compatible",
        body(json!({"path": "t.graph.json", "doc": lit, "from": "base_color.Out"})),
    );
    add(
        "compatible_to",
        "compatible",
        body(json!({"path": "t.graph.json", "doc": lit, "to": "m.B"})),
    );
    add(
        "compile",
        "compile",
        body(json!({"path": path, "doc": cel, "pass": "ForwardLit", "keywords": ["FRESNEL_ON"]})),
    );
    add(
        "compile_glsl",
        "compile",
        body(json!({"path": "t.graph.json", "doc": lit, "target": "glsl"})),
    );
    add(
        "previews",
        "previews",
        body(
            json!({"path": "t.graph.json", "doc": lit, "size": 64, "mesh": "cube", "main_view": {"yaw": 30, "pitch": -10, "zoom": 2, "light": [0, -1, 0]}, "keywords": [], "priority": ["m"]}),
        ),
    );
    add(
        "previews_model",
        "previews",
        body(
            json!({"path": "t.graph.json", "doc": lit, "main_model": "escape/model.glb", "nodes": ["m"]}),
        ),
    );
    add(
        "save_new",
        "save",
        body(json!({"path": "cel/new.graph.json", "doc": lit})),
    );
    add(
        "save_over",
        "save",
        body(json!({"path": path, "doc": cel, "force": true})),
    );
    add(
        "save_escape",
        "save",
        body(json!({"path": "escape/x.graph.json", "doc": lit})),
    );
    add(
        "save_link",
        "save",
        body(json!({"path": "link.graph.json", "doc": lit, "force": true})),
    );
    add(
        "save_parent",
        "save",
        body(json!({"path": "cel/../../x.graph.json", "doc": lit})),
    );
    add(
        "new_lit",
        "new",
        body(json!({"path": "n/a.graph.json", "kind": "lit"})),
    );
    add(
        "new_subgraph",
        "new",
        body(json!({"path": "escape/b.subgraph.json", "kind": "subgraph"})),
    );
    for (i, rel) in [
        path,
        "cel/main_lighting.subgraph.json",
        "escape/secret.graph.json",
        "link.graph.json",
        "/etc/x.graph.json",
        "./cel/./cel.graph.json",
    ]
    .iter()
    .enumerate()
    {
        add(&format!("graph{i}"), "graph", rel.to_string());
    }
    add("page", "page", "/assets/index.js".into());
    add("page_up", "page", "/assets/../../x".into());
    for (i, block) in blocks("docs/graph-format.md", "json").iter().enumerate() {
        let Ok(doc) = serde_json::from_str::<serde_json::Value>(block) else {
            continue;
        };
        add(
            &format!("check_doc{i}"),
            "check",
            body(json!({"path": "d.graph.json", "doc": doc})),
        );
    }
    seeds.count
}

fn main() {
    let counts = [
        ("scene", scene_seeds()),
        ("shader", shader_seeds()),
        ("graph", graph_seeds()),
        ("gltf", gltf_seeds()),
        ("unity", unity_seeds()),
        ("editor_request", editor_seeds()),
    ];
    for (target, count) in counts {
        println!("fuzz/seeds/{target}: {count} inputs");
    }
}
