//! The editor server's API, called through the router as the page calls it: every call, the
//! round trip of the canonical layout, and every refusal (token, Host, Origin, path traversal,
//! symlinks, body size, malformed graphs).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use http_body_util::BodyExt;
use penumbra_editor::{api, build_state, Config, State};
use serde_json::{json, Value};
use tower::ServiceExt;

const TOKEN: &str = "0123456789abcdef0123456789abcdef";
const PORT: u16 = 47001;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A project folder with a copy of the cel example, and a stand-in built page.
fn project(name: &str) -> (PathBuf, Arc<State>) {
    let dir = std::env::temp_dir().join(format!("penumbra-editor-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let proj = dir.join("project");
    std::fs::create_dir_all(proj.join("cel")).unwrap();
    for entry in std::fs::read_dir(repo().join("examples/graphs/cel")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), proj.join("cel").join(entry.file_name())).unwrap();
    }
    let page = dir.join("page");
    std::fs::create_dir_all(&page).unwrap();
    std::fs::write(
        page.join("index.html"),
        "<!doctype html><title>page</title>",
    )
    .unwrap();
    let config = Config {
        path: proj.clone(),
        port: PORT,
        page,
        token: Some(TOKEN.into()),
    };
    (dir, build_state(&config, PORT).unwrap())
}

struct Reply {
    status: StatusCode,
    headers: axum::http::HeaderMap,
    bytes: Vec<u8>,
}

impl Reply {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.bytes)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.bytes)))
    }
    fn error(&self) -> String {
        self.json()["error"]
            .as_str()
            .expect("an error message")
            .to_string()
    }
}

async fn send(state: &Arc<State>, request: Request<Body>) -> Reply {
    let response = api::router(state.clone()).oneshot(request).await.unwrap();
    let status = response.status();
    let headers = response.headers().clone();
    let bytes = response
        .into_body()
        .collect()
        .await
        .unwrap()
        .to_bytes()
        .to_vec();
    Reply {
        status,
        headers,
        bytes,
    }
}

fn get(uri: &str) -> Request<Body> {
    Request::get(uri)
        .header("host", format!("127.0.0.1:{PORT}"))
        .header("x-penumbra-token", TOKEN)
        .body(Body::empty())
        .unwrap()
}

fn post(uri: &str, body: &Value) -> Request<Body> {
    Request::post(uri)
        .header("host", format!("127.0.0.1:{PORT}"))
        .header("origin", format!("http://127.0.0.1:{PORT}"))
        .header("x-penumbra-token", TOKEN)
        .header("content-type", "application/json")
        .body(Body::from(body.to_string()))
        .unwrap()
}

async fn load(state: &Arc<State>, path: &str) -> Value {
    let r = send(state, get(&format!("/api/graph?path={path}"))).await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.bytes)
    );
    r.json()
}

#[tokio::test]
async fn list_load_metadata() {
    let (dir, state) = project("list");
    let r = send(&state, get("/api/project")).await;
    assert_eq!(r.status, StatusCode::OK);
    let p = r.json();
    assert_eq!(
        p["graphs"],
        json!(["cel/cel.graph.json", "cel/cel_all_lights.graph.json"])
    );
    assert_eq!(
        p["subgraphs"],
        json!([
            "cel/cel_light.subgraph.json",
            "cel/main_lighting.subgraph.json"
        ])
    );
    assert_eq!(
        p["textures"],
        json!(["cel/lighting_ramp.png", "cel/lighting_ramp_dark.png"])
    );

    let g = load(&state, "cel/cel.graph.json").await;
    assert_eq!(g["doc"]["name"], "Cel");
    let on_disk_doc: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("project/cel/cel.graph.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(g["doc"], on_disk_doc);
    let on_disk = std::fs::read(dir.join("project/cel/cel.graph.json")).unwrap();
    assert_eq!(g["text"].as_str().unwrap().as_bytes(), on_disk.as_slice());

    let r = send(&state, get("/api/nodes")).await;
    let lib = r.json();
    let nodes = lib["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), penumbra_graph::nodes::library().len());
    let fresnel = nodes.iter().find(|n| n["name"] == "FresnelEffect").unwrap();
    assert_eq!(fresnel["unity_name"], "Fresnel Effect");
    assert_eq!(
        fresnel["category"],
        penumbra_graph::nodes::node_def("FresnelEffect")
            .unwrap()
            .category
            .name()
    );
    let ports: Vec<&str> = fresnel["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(ports, ["Normal", "ViewDir", "Power"]);
    assert_eq!(fresnel["inputs"][0]["binding"], "World Space Normal");
    assert_eq!(fresnel["inputs"][2]["default"], json!(1.0));
    assert!(
        fresnel["docs"].as_str().unwrap().contains("pow"),
        "{}",
        fresnel["docs"]
    );
    // Settings with choices come from the node's own builder.
    let transform = nodes.iter().find(|n| n["name"] == "Transform").unwrap();
    let from = transform["settings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "from")
        .unwrap();
    assert_eq!(from["kind"], "choice");
    assert!(
        from["choices"]
            .as_array()
            .unwrap()
            .contains(&json!("tangent")),
        "{from}"
    );
    // Every type has a colour (matrix2, gradient and cubemap included).
    let types = lib["types"].as_array().unwrap();
    assert_eq!(types.len(), 12, "{types:?}");
    for name in ["matrix2", "gradient", "texture2d", "cubemap", "sampler"] {
        assert!(
            types
                .iter()
                .any(|t| t["name"] == name
                    && t["color"].as_str().is_some_and(|c| c.starts_with('#'))),
            "{name}: {types:?}"
        );
    }
}

#[tokio::test]
async fn check_compile_and_connect() {
    let (_dir, state) = project("check");
    let g = load(&state, "cel/cel.graph.json").await;
    let doc = g["doc"].clone();
    let r = send(
        &state,
        post(
            "/api/check",
            &json!({"path": "cel/cel.graph.json", "doc": doc}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    let c = r.json();
    assert_eq!(c["errors"], json!([]), "{c}");
    // The same passes and variant counts as `penumbra graph check`.
    let (_, report) =
        penumbra_graph::check_file(&repo().join("examples/graphs/cel/cel.graph.json")).unwrap();
    let passes: Vec<(String, usize)> = serde_json::from_value(c["passes"].clone()).unwrap();
    assert_eq!(passes, report.passes);
    assert_eq!(c["nodes"]["rim"]["outputs"][0]["type"], "float");
    assert_eq!(c["nodes"]["diffuse_uv"]["inputs"][1]["value"], json!(1.0));
    assert!(c["slots"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s["name"] == "Emission" && s["connected"] == true));

    // A broken edge: the error names the node and port.
    let mut bad = doc.clone();
    bad["edges"]
        .as_array_mut()
        .unwrap()
        .push(json!({"from": "rim.Nope", "to": "emission.A"}));
    let c = send(
        &state,
        post(
            "/api/check",
            &json!({"path": "cel/cel.graph.json", "doc": bad}),
        ),
    )
    .await
    .json();
    let e = &c["errors"][0];
    assert_eq!(e["node"], "rim", "{c}");
    assert_eq!(e["port"], "Nope");

    // Compile: generated WGSL with node marks, and an export.
    let r = send(
        &state,
        post(
            "/api/compile",
            &json!({"path": "cel/cel.graph.json", "doc": doc, "keywords": ["FRESNEL_ON"], "target": "glsl"}),
        ),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.bytes)
    );
    let k = r.json();
    assert_eq!(k["pass"], "ForwardLit");
    assert!(k["source"].as_str().unwrap().contains("// node `rim`"));
    let exts: Vec<&str> = k["exported"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["extension"].as_str().unwrap())
        .collect();
    assert_eq!(exts, ["vert", "frag"]);
    assert!(k["exported"][1]["text"]
        .as_str()
        .unwrap()
        .contains("void main"));
    let r = send(
        &state,
        post(
            "/api/compile",
            &json!({"path": "cel/cel.graph.json", "doc": doc, "pass": "Nope"}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST);
    assert!(r.error().contains("ForwardLit"), "{}", r.error());

    // Connect: a texture into a float port is refused with the compiler's reason; a good edge
    // replaces the input's old one.
    let r = send(
        &state,
        post(
            "/api/connect",
            &json!({"path": "cel/cel.graph.json", "doc": doc, "from": "ramp.Out", "to": "gloss.A"}),
        ),
    )
    .await
    .json();
    assert_eq!(r["ok"], false, "{r}");
    assert!(r["reason"].as_str().unwrap().contains("gloss"), "{r}");
    let r = send(
        &state,
        post("/api/connect", &json!({"path": "cel/cel.graph.json", "doc": doc, "from": "rim_strength.Out", "to": "gloss.A"})),
    )
    .await
    .json();
    assert_eq!(r["ok"], true, "{r}");
    let edges = r["doc"]["edges"].as_array().unwrap();
    let into_gloss: Vec<&Value> = edges.iter().filter(|e| e["to"] == "gloss.A").collect();
    assert_eq!(
        into_gloss,
        [&json!({"from": "rim_strength.Out", "to": "gloss.A"})]
    );
    // The node types a wire dragged from an output can feed, with the port: a texture feeds
    // only texture inputs; a float feeds Multiply's A.
    let m = send(
        &state,
        post(
            "/api/compatible",
            &json!({"path": "cel/cel.graph.json", "doc": doc, "from": "ramp.Out"}),
        ),
    )
    .await
    .json();
    let list = m.as_array().unwrap();
    assert!(
        list.contains(&json!({"type": "SampleTexture2D", "port": "Texture"})),
        "{m}"
    );
    assert!(!list.iter().any(|x| x["type"] == "Multiply"), "{m}");
    let m = send(
        &state,
        post(
            "/api/compatible",
            &json!({"path": "cel/cel.graph.json", "doc": doc, "from": "rim.Out"}),
        ),
    )
    .await
    .json();
    assert!(
        m.as_array()
            .unwrap()
            .contains(&json!({"type": "Multiply", "port": "A"})),
        "{m}"
    );
    // From an input: types with an output that feeds it.
    let m = send(
        &state,
        post(
            "/api/compatible",
            &json!({"path": "cel/cel.graph.json", "doc": doc, "to": "diffuse_ramp.Texture"}),
        ),
    )
    .await
    .json();
    assert!(
        m.as_array().unwrap().iter().all(|x| x["type"] != "Add"),
        "{m}"
    );
    // A cycle is refused.
    let r = send(
        &state,
        post("/api/connect", &json!({"path": "cel/cel.graph.json", "doc": doc, "from": "emission.Out", "to": "lit.A"})),
    )
    .await
    .json();
    assert_eq!(r["ok"], false, "{r}");
    assert!(r["reason"].as_str().unwrap().contains("cycle"), "{r}");
}

#[tokio::test]
async fn previews_are_cached_by_content_and_match_the_cli() {
    let (dir, state) = project("previews");
    let doc = load(&state, "cel/cel.graph.json").await["doc"].clone();
    let req = json!({"path": "cel/cel.graph.json", "doc": doc, "mesh": "sphere", "size": 64, "nodes": ["n_dot_l", "gloss"]});
    let p = send(&state, post("/api/previews", &req)).await.json();
    let key = p["nodes"]["n_dot_l"]["key"]
        .as_str()
        .expect("a key")
        .to_string();
    assert!(p["main"]["key"].is_string(), "{p}");
    let img = send(&state, get(&format!("/api/preview/{key}"))).await;
    assert_eq!(
        img.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&img.bytes)
    );
    assert_eq!(img.headers["content-type"], "image/png");
    assert_eq!(&img.bytes[1..4], b"PNG");

    // Byte-identical to `penumbra graph preview --node`'s file (the library call it makes).
    let graph = penumbra_graph::load(&dir.join("project/cel/cel.graph.json")).unwrap();
    let options = penumbra_graph::PreviewOptions {
        node: "n_dot_l",
        port: None,
        keep_alpha: false,
    };
    let compiled = penumbra_graph::compile_preview_uniforms(&graph, options)
        .unwrap()
        .compiled;
    let mut renderer = penumbra_render::Renderer::new(penumbra_render::GpuContext::new().unwrap());
    let image = renderer
        .preview(
            &penumbra_assets::loaded_graph(compiled),
            &[],
            penumbra_render::PreviewMesh::Sphere,
            64,
            penumbra_render::OutputKind::Png,
        )
        .unwrap();
    let file = dir.join("n_dot_l.png");
    penumbra_render::write_image(&image, &file).unwrap();
    assert_eq!(std::fs::read(&file).unwrap(), img.bytes);

    // The same content gives the same key; a changed constant changes only the nodes it feeds.
    let again = send(&state, post("/api/previews", &req)).await.json();
    assert_eq!(
        again["nodes"]["n_dot_l"]["key"],
        p["nodes"]["n_dot_l"]["key"]
    );
    assert_eq!(again["nodes"]["gloss"]["key"], p["nodes"]["gloss"]["key"]);
    let mut edited = doc.clone();
    let gloss = edited["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["id"] == "gloss")
        .unwrap();
    gloss["inputs"]["B"] = json!(50);
    let req2 = json!({"path": "cel/cel.graph.json", "doc": edited, "mesh": "sphere", "size": 64, "nodes": ["n_dot_l", "gloss"]});
    let changed = send(&state, post("/api/previews", &req2)).await.json();
    assert_eq!(
        changed["nodes"]["n_dot_l"]["key"],
        p["nodes"]["n_dot_l"]["key"]
    );
    assert_ne!(changed["nodes"]["gloss"]["key"], p["nodes"]["gloss"]["key"]);
    let gloss_img = send(
        &state,
        get(&format!(
            "/api/preview/{}",
            changed["nodes"]["gloss"]["key"].as_str().unwrap()
        )),
    )
    .await;
    assert_eq!(gloss_img.status, StatusCode::OK, "{}", gloss_img.error());

    // A graph with an error still previews the nodes that compile.
    let mut broken = doc.clone();
    broken["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"id": "bad", "type": "NoSuchNode"}));
    let b = send(&state, post("/api/previews", &json!({"path": "cel/cel.graph.json", "doc": broken, "mesh": "sphere", "size": 64, "nodes": ["n_dot_l", "bad"]}))).await.json();
    assert_eq!(
        b["nodes"]["n_dot_l"]["key"], p["nodes"]["n_dot_l"]["key"],
        "{b}"
    );
    assert!(b["nodes"]["bad"]["key"].is_null(), "{b}");
    assert!(b["main"].is_null());

    let r = send(&state, get("/api/preview/0000000000000000")).await;
    assert_eq!(r.status, StatusCode::NOT_FOUND);
    assert!(r.error().contains("POST /api/previews"));
}

#[tokio::test]
async fn save_round_trip_and_conflicts() {
    let (dir, state) = project("save");
    let path = dir.join("project/cel/cel.graph.json");
    let g = load(&state, "cel/cel.graph.json").await;
    // Saving an unchanged document writes the canonical layout...
    let r = send(
        &state,
        post(
            "/api/save",
            &json!({"path": "cel/cel.graph.json", "doc": g["doc"], "base_version": g["version"]}),
        ),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.bytes)
    );
    let first = std::fs::read(&path).unwrap();
    penumbra_graph::check_file(&path).unwrap();
    // ...and loading and saving that gives the same bytes.
    let g2 = load(&state, "cel/cel.graph.json").await;
    assert_eq!(g2["version"], r.json()["version"]);
    let r2 = send(
        &state,
        post(
            "/api/save",
            &json!({"path": "cel/cel.graph.json", "doc": g2["doc"], "base_version": g2["version"]}),
        ),
    )
    .await;
    assert_eq!(r2.status, StatusCode::OK);
    assert_eq!(std::fs::read(&path).unwrap(), first);
    // Moving a node changes one line.
    let mut moved = g2["doc"].clone();
    moved["editor"]["positions"]["rim"] = json!([-250, 950]);
    send(
        &state,
        post(
            "/api/save",
            &json!({"path": "cel/cel.graph.json", "doc": moved, "base_version": g2["version"]}),
        ),
    )
    .await;
    let after = std::fs::read_to_string(&path).unwrap();
    let before = String::from_utf8(first.clone()).unwrap();
    let diff: Vec<(&str, &str)> = before
        .lines()
        .zip(after.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(before.lines().count(), after.lines().count());
    assert_eq!(diff.len(), 1, "{diff:?}");
    assert!(diff[0].1.contains("\"rim\": [-250, 950]"), "{diff:?}");

    // Another program changes the file: a save from the old version is refused.
    std::fs::write(
        &path,
        before.replace("\"Cel\"", "\"Cel (edited elsewhere)\""),
    )
    .unwrap();
    let r = send(
        &state,
        post(
            "/api/save",
            &json!({"path": "cel/cel.graph.json", "doc": g2["doc"], "base_version": g2["version"]}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::CONFLICT);
    assert_eq!(r.json()["conflict"], true);
    assert!(
        r.error().contains("reload") && r.error().contains("overwrite"),
        "{}",
        r.error()
    );
    assert!(std::fs::read_to_string(&path)
        .unwrap()
        .contains("edited elsewhere"));
    // Overwrite on purpose.
    let r = send(
        &state,
        post("/api/save", &json!({"path": "cel/cel.graph.json", "doc": g2["doc"], "base_version": g2["version"], "force": true})),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(std::fs::read(&path).unwrap(), first);
    // Save as onto an existing file is refused too; a new file is written.
    let r = send(
        &state,
        post(
            "/api/save",
            &json!({"path": "cel/cel.graph.json", "doc": g2["doc"], "base_version": null}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::CONFLICT);
    let r = send(
        &state,
        post(
            "/api/save",
            &json!({"path": "cel/copy.graph.json", "doc": g2["doc"], "base_version": null}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    penumbra_graph::check_file(&dir.join("project/cel/copy.graph.json")).unwrap();
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.join("project/cel"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());

    // New graphs from templates check clean.
    let r = send(
        &state,
        post(
            "/api/new",
            &json!({"path": "made.graph.json", "kind": "lit"}),
        ),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.bytes)
    );
    penumbra_graph::check_file(&dir.join("project/made.graph.json")).unwrap();
    let r = send(
        &state,
        post(
            "/api/new",
            &json!({"path": "made.subgraph.json", "kind": "subgraph"}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    penumbra_graph::load(&dir.join("project/made.subgraph.json")).unwrap();
}

#[tokio::test]
async fn refusals() {
    let (dir, state) = project("refusals");
    // No token, wrong token.
    let no_token = Request::get("/api/project")
        .header("host", format!("127.0.0.1:{PORT}"))
        .body(Body::empty())
        .unwrap();
    let r = send(&state, no_token).await;
    assert_eq!(r.status, StatusCode::UNAUTHORIZED);
    assert!(r.error().contains("token"));
    let wrong = Request::get("/api/project")
        .header("host", format!("127.0.0.1:{PORT}"))
        .header("cookie", "penumbra_token=ffffffffffffffffffffffffffffffff")
        .body(Body::empty())
        .unwrap();
    assert_eq!(send(&state, wrong).await.status, StatusCode::UNAUTHORIZED);
    // The first page load with the token sets the cookie; the cookie then works alone.
    let first = Request::get(format!("/?token={TOKEN}"))
        .header("host", format!("localhost:{PORT}"))
        .body(Body::empty())
        .unwrap();
    let r = send(&state, first).await;
    assert_eq!(r.status, StatusCode::OK);
    let cookie = r.headers["set-cookie"].to_str().unwrap().to_string();
    assert!(
        cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
        "{cookie}"
    );
    let with_cookie = Request::get("/api/project")
        .header("host", format!("127.0.0.1:{PORT}"))
        .header("cookie", cookie.split(';').next().unwrap())
        .body(Body::empty())
        .unwrap();
    assert_eq!(send(&state, with_cookie).await.status, StatusCode::OK);

    // Wrong Host (DNS rebinding), wrong Origin (cross-site), even with the token.
    for host in ["evil.example:47001", "127.0.0.1:80", "127.0.0.1"] {
        let req = Request::get("/api/project")
            .header("host", host)
            .header("x-penumbra-token", TOKEN)
            .body(Body::empty())
            .unwrap();
        let r = send(&state, req).await;
        assert_eq!(r.status, StatusCode::FORBIDDEN, "{host}");
        assert!(r.error().contains("Host"));
    }
    for origin in ["http://evil.example", "http://127.0.0.1:1234", "null"] {
        let mut req = post(
            "/api/check",
            &json!({"path": "cel/cel.graph.json", "doc": {}}),
        );
        req.headers_mut().insert("origin", origin.parse().unwrap());
        let r = send(&state, req).await;
        assert_eq!(r.status, StatusCode::FORBIDDEN, "{origin}");
        assert!(r.error().contains("Origin"));
    }

    // Path traversal: `..`, absolute, a symlink out of the project.
    std::fs::write(dir.join("outside.graph.json"), "{}").unwrap();
    std::os::unix::fs::symlink(
        dir.join("outside.graph.json"),
        dir.join("project/link.graph.json"),
    )
    .unwrap();
    std::os::unix::fs::symlink(&dir, dir.join("project/up")).unwrap();
    let outside = dir.join("outside.graph.json").display().to_string();
    for (path, why) in [
        ("../outside.graph.json", ".."),
        ("cel/../../outside.graph.json", ".."),
        (outside.as_str(), "absolute"),
        ("link.graph.json", "symlink"),
        ("up/outside.graph.json", "symlink"),
    ] {
        let r = send(&state, get(&format!("/api/graph?path={path}"))).await;
        assert_eq!(r.status, StatusCode::FORBIDDEN, "{path}");
        assert!(r.error().contains(why), "{path}: {}", r.error());
        let r = send(
            &state,
            post(
                "/api/save",
                &json!({"path": path, "doc": {"format": 1}, "base_version": null, "force": true}),
            ),
        )
        .await;
        assert_eq!(r.status, StatusCode::FORBIDDEN, "{path}");
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("outside.graph.json")).unwrap(),
        "{}"
    );
    // The listing does not follow the symlinks out either.
    let p = send(&state, get("/api/project")).await.json();
    assert!(!p.to_string().contains("outside"), "{p}");
    // A sub graph reference leading out of the project is refused by the compiler's reads.
    let doc = json!({"format": 1, "kind": "unlit", "nodes": [{"id": "s", "type": "SubGraph", "graph": "../../outside.subgraph.json"}], "edges": []});
    std::fs::write(
        dir.join("outside.subgraph.json"),
        r#"{"format": 1, "kind": "subgraph"}"#,
    )
    .unwrap();
    let c = send(
        &state,
        post(
            "/api/check",
            &json!({"path": "cel/x.graph.json", "doc": doc}),
        ),
    )
    .await
    .json();
    assert!(
        c["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("outside the project"),
        "{c}"
    );

    // An oversized body.
    let big = "x".repeat(penumbra_editor::BODY_LIMIT + 1);
    let r = send(
        &state,
        post(
            "/api/check",
            &json!({"path": "cel/cel.graph.json", "doc": big}),
        ),
    )
    .await;
    assert_eq!(r.status, StatusCode::PAYLOAD_TOO_LARGE);
    assert!(r.error().contains("limit"));
    // A malformed body and a malformed graph file: errors, and the next request is served.
    let mut bad = post("/api/check", &json!({}));
    *bad.body_mut() = Body::from("{not json");
    let r = send(&state, bad).await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST);
    assert!(r.error().contains("not what this call takes"));
    std::fs::write(
        dir.join("project/broken.graph.json"),
        "{\"format\": 1,\n  \"kind\": }",
    )
    .unwrap();
    let r = send(&state, get("/api/graph?path=broken.graph.json")).await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(r.error().contains("broken.graph.json:2:"), "{}", r.error());
    let c = send(
        &state,
        post(
            "/api/check",
            &json!({"path": "cel/cel.graph.json", "doc": {"format": 1, "kind": "lit", "nodes": 3}}),
        ),
    )
    .await;
    assert_eq!(c.status, StatusCode::OK);
    assert_eq!(c.json()["errors"][0]["kind"], "Syntax");
    assert_eq!(
        send(&state, get("/api/project")).await.status,
        StatusCode::OK
    );
    // Not a graph file.
    let r = send(&state, get("/api/graph?path=cel/get_lighting.wgsl")).await;
    assert_eq!(r.status, StatusCode::BAD_REQUEST);
}

#[test]
fn page_types_match_the_server() {
    // editor/src/api.ts lists each response's keys (SCHEMA_KEYS); the server's types must have
    // exactly those, so the page and the server share one schema.
    let ts = std::fs::read_to_string(repo().join("editor/src/api.ts")).unwrap();
    let keys = |name: &str| -> Vec<String> {
        let start = ts
            .find(&format!("  {name}: ["))
            .unwrap_or_else(|| panic!("{name} in SCHEMA_KEYS"));
        let rest = &ts[start..];
        let list = &rest[rest.find('[').unwrap() + 1..rest.find(']').unwrap()];
        list.split(',')
            .map(|s| s.trim().trim_matches('"').to_string())
            .filter(|s| !s.is_empty())
            .collect()
    };
    let fields = |v: Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    let lib = penumbra_editor::metadata::node_library();
    assert_eq!(
        fields(serde_json::to_value(&lib.nodes[0]).unwrap()),
        sorted(keys("NodeType"))
    );
    assert_eq!(
        fields(serde_json::to_value(&lib.nodes[0].outputs[0]).unwrap()),
        sorted(keys("PortInfo"))
    );
    let check = api::CheckResult {
        errors: vec![],
        warnings: vec![],
        nodes: Default::default(),
        passes: vec![],
        slots: vec![],
    };
    assert_eq!(
        fields(serde_json::to_value(&check).unwrap()),
        sorted(keys("CheckResult"))
    );
    let problem = api::Problem {
        kind: String::new(),
        node: None,
        port: None,
        file: String::new(),
        location: None,
        message: String::new(),
    };
    assert_eq!(
        fields(serde_json::to_value(&problem).unwrap()),
        sorted(keys("Problem"))
    );
    let port = api::ResolvedPort {
        name: String::new(),
        ty: String::new(),
        connected: false,
        value: None,
        binding: None,
    };
    assert_eq!(
        fields(serde_json::to_value(&port).unwrap()),
        sorted(keys("ResolvedPort"))
    );
    let slot = api::SlotInfo {
        name: String::new(),
        ty: String::new(),
        stage: String::new(),
        connected: false,
        value: None,
    };
    assert_eq!(
        fields(serde_json::to_value(&slot).unwrap()),
        sorted(keys("SlotInfo"))
    );
    let connect = api::ConnectResult {
        ok: true,
        reason: None,
        doc: None,
    };
    assert_eq!(
        fields(serde_json::to_value(&connect).unwrap()),
        sorted(keys("ConnectResult"))
    );
    let compile = api::CompileResult {
        passes: vec![],
        pass: String::new(),
        source: String::new(),
        exported: vec![],
    };
    assert_eq!(
        fields(serde_json::to_value(&compile).unwrap()),
        sorted(keys("CompileResult"))
    );
    let previews = api::PreviewsResult {
        nodes: Default::default(),
        main: None,
    };
    assert_eq!(
        fields(serde_json::to_value(&previews).unwrap()),
        sorted(keys("PreviewsResult"))
    );
    let slot = api::PreviewSlot {
        key: None,
        error: None,
        compile_ms: 0.0,
    };
    assert_eq!(
        fields(serde_json::to_value(&slot).unwrap()),
        sorted(keys("PreviewSlot"))
    );
    let saved = api::Saved {
        path: String::new(),
        version: String::new(),
        text: String::new(),
    };
    assert_eq!(
        fields(serde_json::to_value(&saved).unwrap()),
        sorted(keys("Saved"))
    );
    let loaded = api::Loaded {
        path: String::new(),
        text: String::new(),
        doc: Value::Null,
        version: String::new(),
    };
    assert_eq!(
        fields(serde_json::to_value(&loaded).unwrap()),
        sorted(keys("Loaded"))
    );
}

/// Requests previews; panics unless the request is answered 200.
async fn previews(state: &Arc<State>, req: &Value) -> Value {
    let r = send(state, post("/api/previews", req)).await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.bytes)
    );
    r.json()
}

/// The PNG of preview `key` (waits until it is drawn).
async fn png(state: &Arc<State>, key: &Value) -> Vec<u8> {
    let key = key.as_str().unwrap_or_else(|| panic!("no key: {key}"));
    let r = send(state, get(&format!("/api/preview/{key}"))).await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.bytes)
    );
    r.bytes
}

fn set_input(doc: &mut Value, node: &str, port: &str, value: Value) {
    let n = doc["nodes"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|n| n["id"] == node)
        .unwrap();
    n["inputs"][port] = value;
}

#[tokio::test]
async fn an_edited_constant_redraws_with_the_same_pipelines() {
    let (dir, state) = project("uniforms");
    let doc = load(&state, "cel/cel.graph.json").await["doc"].clone();
    let request = |doc: &Value| json!({"path": "cel/cel.graph.json", "doc": doc, "mesh": "sphere", "size": 64, "nodes": ["gloss", "exponent"]});
    let first = previews(&state, &request(&doc)).await;
    let gloss_before = png(&state, &first["nodes"]["gloss"]["key"]).await;
    png(&state, &first["nodes"]["exponent"]["key"]).await;
    png(&state, &first["main"]["key"]).await;
    let before = state.previews.counters();
    assert!(before.pipelines_created >= 2, "{before:?}");

    let mut edited = doc.clone();
    set_input(&mut edited, "gloss", "B", json!(0.5));
    let second = previews(&state, &request(&edited)).await;
    for slot in [
        &second["nodes"]["gloss"],
        &second["nodes"]["exponent"],
        &second["main"],
    ] {
        assert!(slot["key"].is_string(), "{second}");
    }
    assert_ne!(
        second["nodes"]["gloss"]["key"],
        first["nodes"]["gloss"]["key"]
    );
    assert_ne!(second["main"]["key"], first["main"]["key"]);
    let gloss_after = png(&state, &second["nodes"]["gloss"]["key"]).await;
    png(&state, &second["nodes"]["exponent"]["key"]).await;
    png(&state, &second["main"]["key"]).await;
    assert_ne!(gloss_after, gloss_before, "the image shows the new value");
    let after = state.previews.counters();
    // Node previews and the main preview: uniform writes, no new shader variant or pipeline.
    assert_eq!(
        after.pipelines_created, before.pipelines_created,
        "{before:?} -> {after:?}"
    );
    assert_eq!(
        after.variants_composed, before.variants_composed,
        "{before:?} -> {after:?}"
    );
    assert!(
        after.material_writes >= before.material_writes + 3,
        "{before:?} -> {after:?}"
    );

    // Byte-identical to a fresh compilation of the edited file drawn by a new renderer, as
    // `penumbra graph preview --node` draws it.
    let file = dir.join("project/cel/edited.graph.json");
    std::fs::write(&file, serde_json::to_string(&edited).unwrap()).unwrap();
    let graph = penumbra_graph::load(&file).unwrap();
    let options = penumbra_graph::PreviewOptions {
        node: "gloss",
        port: None,
        keep_alpha: false,
    };
    let compiled = penumbra_graph::compile_preview_uniforms(&graph, options)
        .unwrap()
        .compiled;
    let mut renderer = penumbra_render::Renderer::new(penumbra_render::GpuContext::new().unwrap());
    let image = renderer
        .preview(
            &penumbra_assets::loaded_graph(compiled),
            &[],
            penumbra_render::PreviewMesh::Sphere,
            64,
            penumbra_render::OutputKind::Png,
        )
        .unwrap();
    let out = dir.join("gloss.png");
    penumbra_render::write_image(&image, &out).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), gloss_after);

    // Undo: the first key again, served from the cache.
    let third = previews(&state, &request(&doc)).await;
    assert_eq!(
        third["nodes"]["gloss"]["key"],
        first["nodes"]["gloss"]["key"]
    );
    assert_eq!(third["main"]["key"], first["main"]["key"]);
}

/// The covered (alpha > 0) pixels' bounding box (x0, y0, x1, y1) and the mean colour of the
/// centre 4 x 4 pixels.
fn coverage(png: &[u8]) -> ((u32, u32, u32, u32), [f32; 3]) {
    let img = image::load_from_memory(png).unwrap().to_rgba8();
    let (w, h) = img.dimensions();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        if p[3] > 0 {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
    }
    let mut centre = [0.0; 3];
    for y in h / 2 - 2..h / 2 + 2 {
        for x in w / 2 - 2..w / 2 + 2 {
            for (c, v) in centre.iter_mut().zip(img.get_pixel(x, y).0) {
                *c += v as f32 / 16.0;
            }
        }
    }
    ((x0, y0, x1, y1), centre)
}

#[tokio::test]
async fn the_main_preview_orbits_zooms_moves_its_light_and_draws_a_gltf_model() {
    let (_dir, state) = project("main-view");
    let models = repo().join("assets/models");
    let dest = _dir.join("project/models");
    std::fs::create_dir_all(&dest).unwrap();
    for entry in std::fs::read_dir(models).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dest.join(entry.file_name())).unwrap();
    }
    let doc = load(&state, "cel/cel.graph.json").await["doc"].clone();
    let main = |extra: Value| {
        let mut req =
            json!({"path": "cel/cel.graph.json", "doc": doc, "nodes": [], "main_mesh": "sphere"});
        for (k, v) in extra.as_object().unwrap() {
            req[k] = v.clone();
        }
        req
    };
    let default = previews(&state, &main(json!({}))).await["main"]["key"].clone();
    // The default view spelled out is the default view.
    let spelled = previews(
        &state,
        &main(json!({"main_view": {"yaw": 0, "pitch": 0, "zoom": 1}})),
    )
    .await["main"]["key"]
        .clone();
    assert_eq!(spelled, default);
    let (full, _) = coverage(&png(&state, &default).await);
    // The sphere fills the 256 px view.
    assert!(
        full.0 <= 2 && full.2 >= 253 && full.1 <= 2 && full.3 >= 253,
        "{full:?}"
    );

    // Zoom 2 magnifies past the edges; zoom 0.5 shrinks the sphere to the middle half.
    let half =
        previews(&state, &main(json!({"main_view": {"zoom": 0.5}}))).await["main"]["key"].clone();
    let (b, _) = coverage(&png(&state, &half).await);
    assert!(
        (60..=68).contains(&b.0) && (188..=196).contains(&b.2),
        "{b:?}"
    );
    assert!(
        (60..=68).contains(&b.1) && (188..=196).contains(&b.3),
        "{b:?}"
    );

    // The light, on a plain lit graph (the cel graph's Get Main Light has a fixed light under
    // SHADERGRAPH_PREVIEW, as Unity's custom lighting does): travelling along the view (from
    // above, behind the camera) lights the sphere's centre; towards the camera leaves it dark.
    let plain = api::template("lit", "Plain").unwrap();
    std::fs::write(
        _dir.join("project/plain.graph.json"),
        serde_json::to_string(&plain).unwrap(),
    )
    .unwrap();
    let lit_view = |view: Value| json!({"path": "plain.graph.json", "doc": plain, "nodes": [], "main_view": view});
    let lit =
        previews(&state, &lit_view(json!({"light": [0, -0.3, -1]}))).await["main"]["key"].clone();
    let dark =
        previews(&state, &lit_view(json!({"light": [0, -0.3, 1]}))).await["main"]["key"].clone();
    let (_, lit_centre) = coverage(&png(&state, &lit).await);
    let (_, dark_centre) = coverage(&png(&state, &dark).await);
    let luma = |c: [f32; 3]| c[0] + c[1] + c[2];
    assert!(
        luma(lit_centre) > luma(dark_centre) + 100.0,
        "{lit_centre:?} vs {dark_centre:?}"
    );
    // Orbiting to the far side with the lit light: the camera now faces the light, the view
    // mirrors the dark one.
    let behind = previews(
        &state,
        &lit_view(json!({"yaw": 180, "light": [0, -0.3, -1]})),
    )
    .await["main"]["key"]
        .clone();
    let (_, behind_centre) = coverage(&png(&state, &behind).await);
    assert!(
        (luma(behind_centre) - luma(dark_centre)).abs() < 6.0,
        "{behind_centre:?} vs {dark_centre:?}"
    );

    // The cube seen from above (pitch 90) is a square; from the default view too; at yaw 45 it
    // is wider (its diagonal faces the camera).
    let cube = |view: Value| main(json!({"main_mesh": "cube", "main_view": view}));
    let front = previews(&state, &cube(json!({}))).await["main"]["key"].clone();
    let turned = previews(&state, &cube(json!({"yaw": 45}))).await["main"]["key"].clone();
    let (f, _) = coverage(&png(&state, &front).await);
    let (t, _) = coverage(&png(&state, &turned).await);
    let (fw, tw) = (f.2 - f.0 + 1, t.2 - t.0 + 1);
    let ratio = tw as f32 / fw as f32;
    assert!(
        (ratio - std::f32::consts::SQRT_2).abs() < 0.05,
        "{f:?} {t:?} {ratio}"
    );
    assert!(
        (f.3 - f.1).abs_diff(t.3 - t.1) <= 1,
        "the height stays: {f:?} {t:?}"
    );

    // A glTF model of the project, centred and framed: the demo model is a 1 x 0.6 x 0.7 m
    // rounded box turned 30 degrees about Y and lifted 0.3 m, so its box is about
    // 1.22 x 0.6 x 1.11 m around (0, 0.3, 0), its bounding sphere's radius about 0.87 m, and
    // seen from the front it takes about 1.22 / 1.75 of the view's width, centred.
    let model = previews(
        &state,
        &main(json!({"main_model": "models/demo_model.gltf"})),
    )
    .await;
    assert!(model["main"]["error"].is_null(), "{model}");
    let (m, _) = coverage(&png(&state, &model["main"]["key"]).await);
    let (cx, cy) = ((m.0 + m.2) as f32 / 2.0, (m.1 + m.3) as f32 / 2.0);
    assert!(
        (cx - 127.5).abs() < 3.0 && (cy - 127.5).abs() < 3.0,
        "{m:?}"
    );
    let width = (m.2 - m.0 + 1) as f32 / 256.0;
    assert!((0.6..0.75).contains(&width), "{m:?} {width}");
    let height = (m.3 - m.1 + 1) as f32 / 256.0;
    assert!((0.3..0.4).contains(&height), "{m:?} {height}");

    // Refusals: not a glTF file (the main slot's error), a path out of the project, a bad zoom.
    let not = previews(&state, &main(json!({"main_model": "cel/cel.graph.json"}))).await;
    assert!(
        not["main"]["error"]
            .as_str()
            .unwrap()
            .contains("not a glTF file"),
        "{not}"
    );
    let missing = previews(&state, &main(json!({"main_model": "models/none.glb"}))).await;
    assert!(
        missing["main"]["error"]
            .as_str()
            .unwrap()
            .contains("no file"),
        "{missing}"
    );
    let out = send(
        &state,
        post("/api/previews", &main(json!({"main_model": "../x.gltf"}))),
    )
    .await;
    assert_eq!(out.status, StatusCode::FORBIDDEN, "{}", out.error());
    let zoom = send(
        &state,
        post("/api/previews", &main(json!({"main_view": {"zoom": 0}}))),
    )
    .await;
    assert_eq!(zoom.status, StatusCode::BAD_REQUEST);
    assert!(zoom.error().contains("zoom"), "{}", zoom.error());
    let light = send(
        &state,
        post(
            "/api/previews",
            &main(json!({"main_view": {"light": [0, 0, 0]}})),
        ),
    )
    .await;
    assert_eq!(light.status, StatusCode::BAD_REQUEST);
    assert!(light.error().contains("light"), "{}", light.error());
}
