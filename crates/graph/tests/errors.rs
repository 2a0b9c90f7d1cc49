//! Every error a user can cause names the file, the node and port, and says what to do.

use std::collections::HashMap;
use std::path::PathBuf;

use penumbra_graph::{ErrorKind, GraphError, GraphErrors};

fn files(list: &[(&str, &str)]) -> HashMap<PathBuf, String> {
    list.iter()
        .map(|(p, t)| (PathBuf::from(p), t.to_string()))
        .collect()
}

/// Compiles `text` as `g/test.graph.json` with extra files; returns the errors.
fn errors_with(text: &str, extra: &[(&str, &str)]) -> GraphErrors {
    let fs = files(extra);
    let result = penumbra_graph::parse(text, "g/test.graph.json".as_ref(), &fs)
        .and_then(|g| penumbra_graph::compile(&g));
    match result {
        Ok(_) => panic!("expected errors for:\n{text}"),
        Err(e) => e,
    }
}

fn errors(text: &str) -> GraphErrors {
    errors_with(text, &[])
}

#[track_caller]
fn one(errors: &GraphErrors, kind: ErrorKind) -> GraphError {
    errors
        .find(kind)
        .cloned()
        .unwrap_or_else(|| panic!("no {kind:?} error in:\n{errors}"))
}

fn graph(nodes: &str, edges: &str, outputs: &str) -> String {
    format!(
        r#"{{
  "format": 1,
  "kind": "lit",
  "properties": [
    {{"name": "Tex", "reference": "_Tex", "type": "texture2d"}},
    {{"name": "Tint", "reference": "_Tint", "type": "color"}}
  ],
  "keywords": [{{"name": "K", "reference": "K_ON", "type": "boolean"}}],
  "nodes": [{nodes}],
  "edges": [{edges}],
  "outputs": {{{outputs}}}
}}"#
    )
}

#[test]
fn unknown_node_type_suggests_the_name() {
    let e = errors(&graph(r#"{"id": "m", "type": "Multiplyy"}"#, "", ""));
    let err = one(&e, ErrorKind::UnknownNodeType);
    assert_eq!(err.node.as_deref(), Some("m"));
    assert!(err.message.contains("Did you mean `Multiply`"), "{err}");
    assert_eq!(err.location.map(|l| l.0), Some(9), "{err}");
    assert!(err.to_string().starts_with("g/test.graph.json:9:"), "{err}");
    let e = errors(&graph(r#"{"id": "f", "type": "Fresnel Effect"}"#, "", ""));
    assert!(one(&e, ErrorKind::UnknownNodeType)
        .message
        .contains("without spaces: `FresnelEffect`"));
}

#[test]
fn unknown_ports_are_named_with_the_list() {
    let e = errors(&graph(
        r#"{"id": "a", "type": "Add"}, {"id": "b", "type": "Add", "inputs": {"C": 1}}"#,
        r#"{"from": "a.Outt", "to": "b.A"}, {"from": "a.Out", "to": "b.Z"}, {"from": "a.A", "to": "b.B"}, {"from": "nobody.Out", "to": "b.B"}"#,
        "",
    ));
    let ports: Vec<(Option<&str>, Option<&str>)> = e
        .errors()
        .iter()
        .filter(|x| x.kind == ErrorKind::UnknownPort)
        .map(|x| (x.node.as_deref(), x.port.as_deref()))
        .collect();
    assert!(ports.contains(&(Some("a"), Some("Outt"))), "{e}");
    assert!(ports.contains(&(Some("b"), Some("Z"))), "{e}");
    assert!(ports.contains(&(Some("b"), Some("C"))), "{e}");
    assert!(ports.contains(&(Some("a"), Some("A"))), "{e}");
    assert!(ports.contains(&(Some("nobody"), Some("Out"))), "{e}");
    let text = e.to_string();
    assert!(text.contains("Did you mean `Out`"), "{text}");
    assert!(
        text.contains("`A` is an input port; edges go from an output to an input"),
        "{text}"
    );
    // All of them at once.
    assert!(e.errors().len() >= 5, "{text}");
}

#[test]
fn cycles_name_the_nodes() {
    let e = errors(&graph(
        r#"{"id": "a", "type": "Add"}, {"id": "b", "type": "Multiply"}, {"id": "c", "type": "Saturate"}"#,
        r#"{"from": "a.Out", "to": "b.A"}, {"from": "b.Out", "to": "c.In"}, {"from": "c.Out", "to": "a.A"}"#,
        r#""Emission": "c.Out""#,
    ));
    let err = one(&e, ErrorKind::Cycle);
    assert!(
        err.message.contains("`a`") && err.message.contains("`b`") && err.message.contains("`c`"),
        "{err}"
    );
    assert!(err.node.is_some() && err.port.is_some(), "{err}");
}

#[test]
fn type_mismatches_name_the_port_and_source() {
    let e = errors(&graph(
        r#"{"id": "tex", "type": "Property", "property": "_Tex"}, {"id": "add", "type": "Add"},
           {"id": "cmp", "type": "Comparison"}, {"id": "neg", "type": "Negate"},
           {"id": "m", "type": "Matrix4x4"}, {"id": "cross", "type": "CrossProduct"}"#,
        r#"{"from": "tex.Out", "to": "add.A"}, {"from": "cmp.Out", "to": "neg.In"}, {"from": "m.Out", "to": "cross.A"}"#,
        r#""Emission": "add.Out""#,
    ));
    let mismatches: Vec<&GraphError> = e
        .errors()
        .iter()
        .filter(|x| x.kind == ErrorKind::TypeMismatch)
        .collect();
    let find = |node: &str| {
        mismatches
            .iter()
            .find(|x| x.node.as_deref() == Some(node))
            .unwrap_or_else(|| panic!("no mismatch at {node}: {e}"))
    };
    assert_eq!(find("add").port.as_deref(), Some("A"));
    assert!(find("add").message.contains("texture2d"), "{e}");
    assert_eq!(find("neg").port.as_deref(), Some("In"));
    assert!(find("neg").message.contains("boolean"), "{e}");
    assert_eq!(find("cross").port.as_deref(), Some("A"));
    assert!(
        find("cross").message.contains("`m.Out` is a matrix4"),
        "{e}"
    );
    // A constant of the wrong shape.
    let e = errors(&graph(
        r#"{"id": "b", "type": "Branch", "inputs": {"Predicate": 1}}"#,
        "",
        "",
    ));
    let err = one(&e, ErrorKind::TypeMismatch);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("b"), Some("Predicate"))
    );
    // A slot fed the wrong type.
    let e = errors(&graph(
        r#"{"id": "c", "type": "Comparison"}"#,
        "",
        r#""Emission": "c.Out""#,
    ));
    let err = one(&e, ErrorKind::TypeMismatch);
    assert!(err.message.contains("slot `Emission`"), "{err}");
}

#[test]
fn missing_required_input() {
    let e = errors(&graph(
        r#"{"id": "s", "type": "SampleTexture2D"}"#,
        "",
        r#""BaseColor": "s.RGBA""#,
    ));
    let err = one(&e, ErrorKind::MissingInput);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("s"), Some("Texture"))
    );
}

#[test]
fn fragment_only_nodes_in_the_vertex_stage() {
    let e = errors(&graph(
        r#"{"id": "tex", "type": "Property", "property": "_Tex"}, {"id": "s", "type": "SampleTexture2D"},
           {"id": "pos", "type": "Position", "space": "object"}, {"id": "add", "type": "Add"}"#,
        r#"{"from": "tex.Out", "to": "s.Texture"}, {"from": "pos.Out", "to": "add.A"}, {"from": "s.RGBA", "to": "add.B"}"#,
        r#""Position": "add.Out""#,
    ));
    let err = one(&e, ErrorKind::FragmentOnly);
    assert_eq!(err.node.as_deref(), Some("s"));
    assert!(
        err.message.contains("Position slot") && err.message.contains("SampleTexture2DLOD"),
        "{err}"
    );
    // Derivatives too, and the LOD sampler is fine.
    let e = errors(&graph(
        r#"{"id": "d", "type": "DDX"}"#,
        "",
        r#""Position": "d.Out""#,
    ));
    assert_eq!(one(&e, ErrorKind::FragmentOnly).node.as_deref(), Some("d"));
    let ok = graph(
        r#"{"id": "tex", "type": "Property", "property": "_Tex"}, {"id": "s", "type": "SampleTexture2DLOD"}"#,
        r#"{"from": "tex.Out", "to": "s.Texture"}"#,
        r#""Position": "s.RGBA""#,
    );
    let g = penumbra_graph::parse(
        &ok,
        "g/ok.graph.json".as_ref(),
        &HashMap::<PathBuf, String>::new(),
    )
    .unwrap();
    penumbra_graph::compile(&g).unwrap();
}

#[test]
fn duplicates() {
    let e = errors(
        r#"{"format": 1, "kind": "lit",
        "properties": [{"name": "A", "reference": "_A", "type": "float"}, {"name": "B", "reference": "_A", "type": "color"}],
        "keywords": [{"name": "K", "reference": "K_ON", "type": "boolean"}, {"name": "K2", "reference": "K_ON", "type": "boolean"}],
        "nodes": [{"id": "n", "type": "Add"}, {"id": "n", "type": "Subtract"}],
        "edges": [{"from": "n.Out", "to": "m.A"}, {"from": "n.Out", "to": "m.A"}]}"#,
    );
    let dups: Vec<String> = e
        .errors()
        .iter()
        .filter(|x| x.kind == ErrorKind::Duplicate)
        .map(|x| x.to_string())
        .collect();
    assert!(
        dups.iter().any(|d| d.contains("property reference `_A`")),
        "{e}"
    );
    assert!(
        dups.iter().any(|d| d.contains("keyword reference `K_ON`")),
        "{e}"
    );
    assert!(dups.iter().any(|d| d.contains("node id `n`")), "{e}");
    // Two edges into one input.
    let e = errors(&graph(
        r#"{"id": "a", "type": "Add"}, {"id": "b", "type": "Add"}"#,
        r#"{"from": "a.Out", "to": "b.A"}, {"from": "a.Out", "to": "b.A"}"#,
        "",
    ));
    let err = one(&e, ErrorKind::Duplicate);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("b"), Some("A"))
    );
}

#[test]
fn unknown_property_and_keyword() {
    let e = errors(&graph(
        r#"{"id": "p", "type": "Property", "property": "_Tnt"}, {"id": "k", "type": "Keyword", "keyword": "K_OFF"}"#,
        "",
        "",
    ));
    let p = one(&e, ErrorKind::UnknownProperty);
    assert_eq!(
        (p.node.as_deref(), p.port.as_deref()),
        (Some("p"), Some("property"))
    );
    assert!(p.message.contains("Did you mean `_Tint`"), "{p}");
    let k = one(&e, ErrorKind::UnknownKeyword);
    assert_eq!(k.node.as_deref(), Some("k"));
    assert!(k.message.contains("K_ON"), "{k}");
}

#[test]
fn unknown_slots_and_settings() {
    let e = errors(&graph(
        r#"{"id": "a", "type": "Add"}"#,
        "",
        r#""BaseColour": [1, 0, 0]"#,
    ));
    let slots: Vec<String> = e
        .errors()
        .iter()
        .filter(|x| x.kind == ErrorKind::UnknownSlot)
        .map(|x| x.to_string())
        .collect();
    assert!(
        slots.iter().any(|s| s.contains("Did you mean `BaseColor`")),
        "{e}"
    );
    let e = errors(&graph(
        r#"{"id": "t", "type": "Transform", "from": "tangnet"}, {"id": "a", "type": "Add", "mode": "x"}"#,
        "",
        "",
    ));
    let text = e.to_string();
    assert!(
        text.contains("node `t`") && text.contains("Did you mean `tangent`"),
        "{text}"
    );
    assert!(
        text.contains("node `a`, port `mode`") && text.contains("no settings"),
        "{text}"
    );
}

#[test]
fn syntax_errors_have_line_and_column() {
    let e = errors("{\n  \"format\": 1,\n  \"kind\": \"lit\",\n  \"nodes\": [{\"id\": \"a\" \"type\": \"Add\"}]\n}");
    let err = one(&e, ErrorKind::Syntax);
    assert_eq!(err.location.map(|l| l.0), Some(4), "{err}");
    let e = errors(
        "{\"format\": 1, \"kind\": \"lit\", \"edges\": [{\"from\": \"a.Out\", \"too\": \"b.A\"}]}",
    );
    assert!(one(&e, ErrorKind::Syntax)
        .message
        .contains("unknown field `too`"));
}

const LIGHTING: &str = "fn Light(p: vec3<f32>, d: ptr<function, vec3<f32>>, a: ptr<function, f32>) {\n    *d = p;\n    *a = 1.0;\n}\n";

fn custom_node(extra: &str) -> String {
    graph(
        &format!(
            r#"{{"id": "fn", "type": "CustomFunction", {extra},
               "input_ports": [{{"name": "P", "type": "vector3"}}],
               "output_ports": [{{"name": "D", "type": "vector3"}}, {{"name": "A", "type": "float"}}]}}"#
        ),
        "",
        r#""Emission": "fn.D""#,
    )
}

#[test]
fn custom_function_errors_name_the_node() {
    // Missing file.
    let e = errors(&custom_node(
        r#""file": "missing.wgsl", "function": "Light""#,
    ));
    let err = one(&e, ErrorKind::CustomFunction);
    assert_eq!(err.node.as_deref(), Some("fn"));
    assert!(err.message.contains("missing.wgsl"), "{err}");
    // Missing function.
    let e = errors_with(
        &custom_node(r#""file": "light.wgsl", "function": "Ligth""#),
        &[("g/light.wgsl", LIGHTING)],
    );
    let err = one(&e, ErrorKind::CustomFunction);
    assert!(
        err.message.contains("no function `Ligth`") && err.message.contains("Did you mean `Light`"),
        "{err}"
    );
    // Signature mismatch: a parameter type.
    let wrong = LIGHTING.replace("a: ptr<function, f32>", "a: ptr<function, vec2<f32>>");
    let e = errors_with(
        &custom_node(r#""file": "light.wgsl", "function": "Light""#),
        &[("g/light.wgsl", &wrong)],
    );
    let err = one(&e, ErrorKind::CustomFunction);
    assert!(
        err.message.contains("parameter 3 `a`") && err.message.contains("ptr<function,f32>"),
        "{err}"
    );
    assert!(err.message.contains("light.wgsl:1:1"), "{err}");
    // Signature mismatch: the count, and an output written as a value.
    let fewer = "fn Light(p: vec3<f32>, d: ptr<function, vec3<f32>>) {}\n";
    let e = errors_with(
        &custom_node(r#""file": "light.wgsl", "function": "Light""#),
        &[("g/light.wgsl", fewer)],
    );
    assert!(one(&e, ErrorKind::CustomFunction)
        .message
        .contains("takes 2 parameters"));
    let returns = "fn Light(p: vec3<f32>, d: ptr<function, vec3<f32>>, a: ptr<function, f32>) -> f32 { return 1.0; }\n";
    let e = errors_with(
        &custom_node(r#""file": "light.wgsl", "function": "Light""#),
        &[("g/light.wgsl", returns)],
    );
    assert!(one(&e, ErrorKind::CustomFunction)
        .message
        .contains("returns `f32`"));
    // A working file and an inline function compile.
    let fs = files(&[("g/light.wgsl", LIGHTING)]);
    let g = penumbra_graph::parse(
        &custom_node(r#""file": "light.wgsl", "function": "Light""#),
        "g/test.graph.json".as_ref(),
        &fs,
    )
    .unwrap();
    penumbra_graph::compile(&g).unwrap();
}

#[test]
fn wgsl_errors_in_custom_code_name_the_node() {
    let text = custom_node(
        r#""mode": "inline", "function": "Broken", "body": "*D = P * undefined_thing;\n*A = 1.0;""#,
    );
    let g = penumbra_graph::parse(&text, "g/test.graph.json".as_ref(), &files(&[])).unwrap();
    let compiled = penumbra_graph::compile(&g).unwrap();
    let mut compiler = test_compiler();
    let e = penumbra_graph::check(&compiled, &mut compiler).unwrap_err();
    let err = one(&e, ErrorKind::Wgsl);
    assert_eq!(err.node.as_deref(), Some("fn"), "{err}");
    assert!(
        err.message.contains("undefined_thing") && err.message.contains("ForwardLit"),
        "{err}"
    );
}

#[test]
fn sub_graph_errors() {
    let node = |file: &str| {
        graph(
            &format!(r#"{{"id": "sg", "type": "SubGraph", "graph": "{file}"}}"#),
            "",
            "",
        )
    };
    let e = errors(&node("nothing.subgraph.json"));
    let err = one(&e, ErrorKind::SubGraph);
    assert_eq!(err.node.as_deref(), Some("sg"));
    assert!(err.message.contains("nothing.subgraph.json"), "{err}");
    // Not a sub graph.
    let lit = r#"{"format": 1, "kind": "lit"}"#;
    let e = errors_with(&node("lit.graph.json"), &[("g/lit.graph.json", lit)]);
    assert!(one(&e, ErrorKind::SubGraph)
        .message
        .contains("not a sub graph"));
    // Recursion.
    let rec = r#"{"format": 1, "kind": "subgraph", "nodes": [{"id": "me", "type": "SubGraph", "graph": "rec.subgraph.json"}], "outputs": []}"#;
    let e = errors_with(&node("rec.subgraph.json"), &[("g/rec.subgraph.json", rec)]);
    let err = one(&e, ErrorKind::SubGraph);
    assert!(err.message.contains("uses itself"), "{err}");
    // Errors inside a sub graph name the sub graph's file and node.
    let bad = r#"{"format": 1, "kind": "subgraph", "nodes": [{"id": "inner", "type": "Nope"}], "outputs": []}"#;
    let e = errors_with(&node("bad.subgraph.json"), &[("g/bad.subgraph.json", bad)]);
    let err = one(&e, ErrorKind::UnknownNodeType);
    assert_eq!(err.node.as_deref(), Some("inner"));
    assert!(err.file.ends_with("bad.subgraph.json"), "{err}");
    // A fragment-only node inside a sub graph used by the vertex stage.
    let sampler = r#"{"format": 1, "kind": "subgraph",
        "inputs": [{"name": "Tex", "type": "texture2d"}],
        "nodes": [{"id": "t", "type": "Property", "property": "Tex"}, {"id": "s", "type": "SampleTexture2D"}],
        "edges": [{"from": "t.Out", "to": "s.Texture"}],
        "outputs": [{"name": "Out", "type": "vector3", "from": "s.RGBA"}]}"#;
    let text = graph(
        r#"{"id": "tex", "type": "Property", "property": "_Tex"}, {"id": "sg", "type": "SubGraph", "graph": "s.subgraph.json"}"#,
        r#"{"from": "tex.Out", "to": "sg.Tex"}"#,
        r#""Position": "sg.Out""#,
    );
    let e = errors_with(&text, &[("g/s.subgraph.json", sampler)]);
    let err = one(&e, ErrorKind::FragmentOnly);
    assert_eq!(err.node.as_deref(), Some("sg"));
    assert!(err.message.contains("node `s` (SampleTexture2D)"), "{err}");
}

#[test]
fn property_and_keyword_declarations_are_checked() {
    let e = errors(
        r#"{"format": 1, "kind": "lit",
        "properties": [
            {"name": "A", "reference": "bad name", "type": "float"},
            {"name": "B", "reference": "_B", "type": "colour"},
            {"name": "C", "reference": "_C", "type": "float", "mode": "slider"},
            {"name": "D", "reference": "_D", "type": "texture2d", "default": "missing.png"},
            {"name": "E", "reference": "_E", "type": "color", "default": [2, 0, 0]}
        ],
        "keywords": [
            {"name": "k", "reference": "lower", "type": "boolean"},
            {"name": "s", "reference": "_SHADOWS_SOFT", "type": "boolean"},
            {"name": "e", "reference": "MODE", "type": "enum"}
        ]}"#,
    );
    let text = e.to_string();
    for needle in [
        "`bad name` must be a WGSL identifier",
        "Did you mean `color`",
        "is a slider and needs `min` and `max`",
        "missing.png",
        "not HDR",
        "UPPER_SNAKE_CASE",
        "set by the pipeline",
        "enum keyword `MODE` has no entries",
    ] {
        assert!(text.contains(needle), "missing `{needle}` in:\n{text}");
    }
}

/// A shader compiler whose variant cache is a folder under target/tmp (tests never write to
/// the user's cache).
fn test_compiler() -> penumbra_shader::ShaderCompiler {
    penumbra_shader::ShaderCompiler::with_cache(penumbra_shader::CacheMode::Dir(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("variant-cache"),
    ))
}

#[test]
fn uv_channel_7_is_refused_naming_the_node() {
    // The UV node's own setting and the `uv_channel` of a node with a UV port.
    for (node, key) in [
        (r#"{"id": "uv", "type": "UV", "channel": "UV7"}"#, "channel"),
        (
            r#"{"id": "uv", "type": "TilingAndOffset", "uv_channel": "UV7"}"#,
            "uv_channel",
        ),
    ] {
        let e = errors(&graph(node, "", r#""BaseColor": "uv.Out""#));
        let err = one(&e, ErrorKind::Invalid);
        assert_eq!(err.node.as_deref(), Some("uv"), "{err}");
        let text = err.to_string();
        assert!(text.contains("uv"), "{text}");
        assert!(
            err.message.contains(&format!("`{key}` is `UV7`")) && err.message.contains("`UV3`"),
            "{err}"
        );
    }
    // A node without a UV port has no `uv_channel`.
    let e = errors(&graph(
        r#"{"id": "add", "type": "Add", "uv_channel": "UV1"}"#,
        "",
        r#""BaseColor": "add.Out""#,
    ));
    let err = one(&e, ErrorKind::Invalid);
    assert_eq!(err.node.as_deref(), Some("add"), "{err}");
    assert!(err.message.contains("no UV port"), "{err}");
}

/// Surface settings: an unknown Surface Type or Blending Mode names the setting, its line and
/// the choices; a blending mode on an opaque surface says how to make it transparent.
#[test]
fn bad_surface_settings_name_the_setting_and_the_choices() {
    let with_settings = |settings: &str| {
        graph("", "", "").replacen(
            "\"kind\": \"lit\",",
            &format!("\"kind\": \"lit\",\n  \"settings\": {settings},"),
            1,
        )
    };
    let e = errors(&with_settings(r#"{"surface": "glass"}"#));
    let err = one(&e, ErrorKind::Invalid);
    assert!(
        err.message.contains("setting `surface` is `glass`")
            && err.message.contains("`opaque`, `transparent`"),
        "{err}"
    );
    assert_eq!(err.location.map(|l| l.0), Some(4), "{err}");
    let e = errors(&with_settings(
        r#"{"surface": "transparent", "blend": "screen"}"#,
    ));
    let err = one(&e, ErrorKind::Invalid);
    assert!(
        err.message.contains("`blend` is `screen`") && err.message.contains("`multiply`"),
        "{err}"
    );
    let e = errors(&with_settings(r#"{"blend": "additive"}"#));
    let err = one(&e, ErrorKind::Invalid);
    assert!(
        err.message.contains("transparent surfaces only")
            && err.message.contains("\"surface\": \"transparent\""),
        "{err}"
    );
    let e = errors(&with_settings(r#"{"depth_write": "sometimes"}"#));
    assert!(one(&e, ErrorKind::Invalid)
        .message
        .contains("`auto`, `on`, `off`"));
}

/// Bad settings of the texture and UV nodes are refused naming the node, the setting and the
/// choices.
#[test]
fn bad_texture_node_settings_name_the_node_and_the_choices() {
    for (node, want) in [
        (
            r#"{"id": "n", "type": "Triplanar", "input_space": "tangent"}"#,
            "`input_space` is `tangent`",
        ),
        (
            r#"{"id": "n", "type": "Triplanar", "texture_type": "normal", "normal_output_space": "view"}"#,
            "`normal_output_space` is `view`",
        ),
        (
            r#"{"id": "n", "type": "ParallaxMapping", "channel": "Purple"}"#,
            "`channel` is `Purple`",
        ),
        (
            r#"{"id": "n", "type": "ParallaxOcclusionMapping", "channel": 2}"#,
            "`channel` must be a string",
        ),
        (
            r#"{"id": "n", "type": "SampleTexture2D", "mip_sampling_mode": "Trilinear"}"#,
            "`mip_sampling_mode` is `Trilinear`",
        ),
        (
            r#"{"id": "n", "type": "CalculateLevelOfDetailTexture2D", "clamp": "yes"}"#,
            "`clamp` must be true or false",
        ),
        (
            r#"{"id": "n", "type": "SamplerState", "filter": "Point", "anisotropic_filtering": "x8"}"#,
            "needs linear filtering",
        ),
        (
            r#"{"id": "n", "type": "SamplerState", "anisotropic_filtering": "x32"}"#,
            "`anisotropic_filtering` is `x32`",
        ),
    ] {
        let e = errors(&graph(node, "", ""));
        let err = one(&e, ErrorKind::Invalid);
        assert_eq!(err.node.as_deref(), Some("n"), "{err}");
        assert!(err.message.contains(want), "{node}: {err}");
    }
}

/// Cubemaps: a texture2d into Sample Cubemap's Cube is a type error at that port; a Cubemap
/// Asset naming a missing face names the node, the setting and the file; a cubemap property
/// with five faces or the `bump` default is refused naming the property.
#[test]
fn cubemap_errors() {
    let e = errors(&graph(
        r#"{"id": "tex", "type": "Property", "property": "_Tex"}, {"id": "s", "type": "SampleCubemap"}"#,
        r#"{"from": "tex.Out", "to": "s.Cube"}"#,
        "",
    ));
    let err = one(&e, ErrorKind::TypeMismatch);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("s"), Some("Cube"))
    );
    let e = errors_with(
        &graph(
            r#"{"id": "sky", "type": "CubemapAsset", "cubemap": ["a.png", "a.png", "a.png", "a.png", "a.png", "gone.png"]}"#,
            "",
            "",
        ),
        &[("g/a.png", "")],
    );
    let err = one(&e, ErrorKind::Io);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("sky"), Some("cubemap"))
    );
    assert!(err.message.contains("gone.png"), "{err}");
    let e = errors(
        r#"{"format": 1, "kind": "unlit",
        "properties": [{"name": "A", "reference": "_A", "type": "cubemap", "default": ["a", "b", "c", "d", "e"]},
                       {"name": "B", "reference": "_B", "type": "cubemap", "default": "bump"}],
        "nodes": [], "edges": []}"#,
    );
    for (reference, what) in [("`_A`", "lists 5 faces"), ("`_B`", "`bump`")] {
        assert!(
            e.errors()
                .iter()
                .any(|x| x.message.contains(reference) && x.message.contains(what)),
            "{reference}: {e}"
        );
    }
}

/// Texture 2D Asset naming a missing file names the node, the setting and the resolved path;
/// a colour into Split Texture Transform's texture input is a type error at that port; a
/// property `_Tex_ST` beside texture `_Tex` clashes with the name Unity's `_ST` takes; a
/// tiling on a float property is refused.
#[test]
fn texture_asset_and_texture_transform_errors() {
    let e = errors(&graph(
        r#"{"id": "asset", "type": "Texture2DAsset", "texture": "missing.png"}"#,
        "",
        "",
    ));
    let err = one(&e, ErrorKind::Io);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("asset"), Some("texture"))
    );
    assert!(
        err.message.contains("missing.png") && err.message.contains("g/missing.png"),
        "{err}"
    );
    let e = errors(&graph(
        r#"{"id": "tint", "type": "Property", "property": "_Tint"}, {"id": "split", "type": "SplitTextureTransform"}"#,
        r#"{"from": "tint.Out", "to": "split.In"}"#,
        "",
    ));
    let err = one(&e, ErrorKind::TypeMismatch);
    assert_eq!(
        (err.node.as_deref(), err.port.as_deref()),
        (Some("split"), Some("In"))
    );
    let e = errors(
        r#"{"format": 1, "kind": "unlit",
        "properties": [{"name": "Tex", "reference": "_Tex", "type": "texture2d"},
                       {"name": "ST", "reference": "_Tex_ST", "type": "vector4"},
                       {"name": "F", "reference": "_F", "type": "float", "tiling": [2, 2]}],
        "nodes": [], "edges": []}"#,
    );
    assert!(
        e.errors()
            .iter()
            .any(|x| x.kind == ErrorKind::Duplicate && x.message.contains("`_Tex_ST`")),
        "{e}"
    );
    assert!(
        e.errors()
            .iter()
            .any(|x| x.message.contains("`_F`") && x.message.contains("no `tiling`")),
        "{e}"
    );
}
