//! What the compiler produces: passes, render state, keyword declarations, interpolators, the
//! vertex block, alpha clipping, sub graphs, previews and export.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use penumbra_graph::{CompiledGraph, ExportTarget, ResolvedGraph};
use penumbra_shader::{CullMode, LightMode, ShaderCompiler, VariantKey};

fn build(text: &str, extra: &[(&str, &str)]) -> (Arc<ResolvedGraph>, CompiledGraph) {
    let fs: HashMap<PathBuf, String> = extra
        .iter()
        .map(|(p, t)| (PathBuf::from(p), t.to_string()))
        .collect();
    let g = penumbra_graph::parse(text, "g/test.graph.json".as_ref(), &fs)
        .unwrap_or_else(|e| panic!("{e}"));
    let c = penumbra_graph::compile(&g).unwrap_or_else(|e| panic!("{e}"));
    (g, c)
}

fn check_all(c: &CompiledGraph) {
    let mut compiler = test_compiler();
    if let Err(e) = penumbra_graph::check(c, &mut compiler) {
        for p in &c.asset.passes {
            eprintln!("==== {}\n{}", p.name, p.source);
        }
        panic!("{e}");
    }
}

/// The interpolators the nodes asked for: every member of `Varyings` except the position and
/// the instance id, which every pass carries (the renderer's instancing).
fn varyings(source: &str) -> Vec<String> {
    let start = source.find("struct Varyings {").unwrap();
    let end = start + source[start..].find('}').unwrap();
    source[start..end]
        .lines()
        .skip(2)
        .map(|l| {
            l.trim()
                .split(':')
                .next()
                .unwrap()
                .rsplit(' ')
                .next()
                .unwrap()
                .to_string()
        })
        .filter(|name| name != "instance_id")
        .collect()
}

#[test]
fn unlit_uv_graph_passes_uv_and_the_fog_position() {
    let (_, c) = build(
        r#"{"format": 1, "kind": "unlit",
            "nodes": [{"id": "uv", "type": "UV"}],
            "edges": [],
            "outputs": {"Color": "uv.Out"}}"#,
        &[],
    );
    check_all(&c);
    let names: Vec<&str> = c.asset.passes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["Unlit", "ShadowCaster", "DepthNormals"]);
    // The prepass interpolates only the normal (nothing in it reads the uv).
    let normals = c.asset.pass(LightMode::DepthNormals).unwrap();
    assert_eq!(varyings(&normals.source), ["normal_ws"]);
    assert!(normals
        .source
        .contains("return globals::encode_scene_normal(IN.normal_ws);"));
    let unlit = c.asset.pass(LightMode::Unlit).unwrap();
    // uv for the node, the world position for URP's MixFog (the fog every forward pass applies).
    assert_eq!(
        varyings(&unlit.source),
        ["position_ws", "uv"],
        "{}",
        unlit.source
    );
    // No shadow keywords without receive_shadows.
    assert_eq!(unlit.declared_variants(), vec![VariantKey::default()]);
    // The vertex4 UV is truncated into the vector3 Color.
    assert!(
        unlit.source.contains("surface.color = (uv_Out).xyz;"),
        "{}",
        unlit.source
    );
}

#[test]
fn lit_graph_interpolators_follow_the_nodes() {
    // A lit graph always needs position and normal for lighting; the tangent frame only with a
    // tangent-space normal; uv only when sampled.
    let (_, c) = build(
        r#"{"format": 1, "kind": "lit", "nodes": [], "edges": [], "outputs": {"BaseColor": [1, 0, 0]}}"#,
        &[],
    );
    check_all(&c);
    let forward = c.asset.pass(LightMode::ForwardLit).unwrap();
    assert_eq!(varyings(&forward.source), ["position_ws", "normal_ws"]);
    // Main-light shadows (3 x 2) x _CLUSTER_LIGHT_LOOP x _ADDITIONAL_LIGHT_SHADOWS x
    // _SCREEN_SPACE_OCCLUSION.
    assert_eq!(forward.declared_variants().len(), 48);
    assert!(
        forward.keywords.defines.is_empty(),
        "no specular: no _SPECULAR_COLOR"
    );
    let (_, c) = build(
        r#"{"format": 1, "kind": "lit",
            "nodes": [{"id": "n", "type": "NormalVector", "space": "tangent"}, {"id": "spec", "type": "Color", "value": [1, 1, 1, 1]}],
            "edges": [],
            "outputs": {"NormalTS": "n.Out", "Specular": "spec.Out"}}"#,
        &[],
    );
    check_all(&c);
    let forward = c.asset.pass(LightMode::ForwardLit).unwrap();
    assert_eq!(
        varyings(&forward.source),
        ["position_ws", "normal_ws", "tangent_ws"]
    );
    assert_eq!(forward.keywords.defines, ["_SPECULAR_COLOR"]);
}

#[test]
fn vertex_block_displaces_and_keeps_fragment_inputs() {
    let (_, c) = build(
        r#"{"format": 1, "kind": "lit",
            "nodes": [
                {"id": "pos", "type": "Position", "space": "object"},
                {"id": "n", "type": "NormalVector", "space": "object"},
                {"id": "time", "type": "Time"},
                {"id": "wave", "type": "Multiply"},
                {"id": "offset", "type": "Add"}
            ],
            "edges": [
                {"from": "n.Out", "to": "wave.A"}, {"from": "time.SineTime", "to": "wave.B"},
                {"from": "pos.Out", "to": "offset.A"}, {"from": "wave.Out", "to": "offset.B"}
            ],
            "outputs": {"Position": "offset.Out", "BaseColor": [1, 1, 1]}}"#,
        &[],
    );
    check_all(&c);
    let forward = c.asset.pass(LightMode::ForwardLit).unwrap();
    let src = &forward.source;
    assert!(
        src.contains("fn vertex_description(IN: GraphInputs) -> VertexDescription"),
        "{src}"
    );
    assert!(
        src.contains("let position_os = description.position;"),
        "{src}"
    );
    assert!(src.contains("IN.position_os = input.position_os;"), "{src}");
    // The caster moves the same way.
    let caster = c.asset.pass(LightMode::ShadowCaster).unwrap();
    assert!(caster
        .source
        .contains("let position_os = description.position;"));
}

#[test]
fn alpha_clip_and_two_sided() {
    let (_, c) = build(
        r#"{"format": 1, "kind": "lit", "settings": {"alpha_clip": true, "two_sided": true},
            "properties": [{"name": "Tex", "reference": "_Tex", "type": "texture2d"}],
            "nodes": [{"id": "t", "type": "Property", "property": "_Tex"}, {"id": "s", "type": "SampleTexture2D"}],
            "edges": [{"from": "t.Out", "to": "s.Texture"}],
            "outputs": {"BaseColor": "s.RGBA", "Alpha": "s.A", "AlphaClipThreshold": 0.3}}"#,
        &[],
    );
    check_all(&c);
    for pass in &c.asset.passes {
        assert_eq!(pass.state.cull, CullMode::Off);
        assert!(pass.source.contains("discard;"), "{}", pass.name);
    }
    let caster = c.asset.pass(LightMode::ShadowCaster).unwrap();
    assert_eq!(caster.fragment_entry.as_deref(), Some("fragment"));
    assert!(caster.state.color_mask.is_none());
    assert!(
        caster.source.contains("textureSample(_Tex"),
        "{}",
        caster.source
    );
    let forward = c.asset.pass(LightMode::ForwardLit).unwrap();
    assert!(forward
        .source
        .contains("@builtin(front_facing) front_facing: bool"));
    assert!(forward.source.contains("select(-1.0, 1.0, front_facing)"));
}

#[test]
fn unlit_shadow_options_and_keyword_definitions() {
    let (_, c) = build(
        r#"{"format": 1, "kind": "unlit", "settings": {"receive_shadows": true, "cast_shadows": false, "cull": "front"},
            "keywords": [
                {"name": "A", "reference": "A_ON", "type": "boolean", "definition": "multi_compile"},
                {"name": "B", "reference": "B_ON", "type": "boolean", "definition": "multi_compile", "stage": "fragment", "default": true},
                {"name": "Unused", "reference": "UNUSED_ON", "type": "boolean"}
            ],
            "nodes": [
                {"id": "light", "type": "MainLight"},
                {"id": "a", "type": "Keyword", "keyword": "A_ON"},
                {"id": "b", "type": "Keyword", "keyword": "B_ON"},
                {"id": "mul", "type": "Multiply"}
            ],
            "edges": [
                {"from": "light.ShadowAttenuation", "to": "a.On"}, {"from": "a.Out", "to": "b.On"},
                {"from": "b.Out", "to": "mul.A"}, {"from": "light.Color", "to": "mul.B"}
            ],
            "outputs": {"Color": "mul.Out"}}"#,
        &[],
    );
    check_all(&c);
    // No ShadowCaster; the opaque surface's DepthNormals prepass.
    assert_eq!(c.asset.passes.len(), 2, "no ShadowCaster");
    assert_eq!(c.asset.passes[1].light_mode, LightMode::DepthNormals);
    let unlit = &c.asset.passes[0];
    assert_eq!(unlit.light_mode, LightMode::Unlit);
    assert_eq!(unlit.state.cull, CullMode::Front);
    assert_eq!(
        unlit.keywords.multi_compile,
        vec![
            vec![
                "_".to_string(),
                "_MAIN_LIGHT_SHADOWS".into(),
                "_MAIN_LIGHT_SHADOWS_CASCADE".into()
            ],
            vec!["_".into(), "A_ON".into()]
        ]
    );
    assert_eq!(
        unlit.keywords.multi_compile_fragment,
        vec![
            vec!["_".to_string(), "_SHADOWS_SOFT".into()],
            vec!["_".into(), "B_ON".into()]
        ]
    );
    assert_eq!(unlit.declared_variants().len(), 3 * 2 * 2 * 2);
    assert_eq!(c.default_keywords, ["B_ON"]);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(c.warnings[0].contains("UNUSED_ON"));
    // Nested keywords: the inner branch sits inside the outer one.
    let src = &unlit.source;
    let b = src.find("#ifdef B_ON").unwrap();
    let a = src.find("#ifdef A_ON").unwrap();
    assert!(b < a, "{src}");
}

#[test]
fn sub_graphs_become_functions_and_preview() {
    let sub = r#"{"format": 1, "kind": "subgraph", "name": "Double Scale",
        "inputs": [{"name": "In", "type": "vector3", "default": [1, 2, 3]}, {"name": "Scale", "type": "float", "default": 2}],
        "nodes": [{"id": "i", "type": "Property", "property": "In"}, {"id": "s", "type": "Property", "property": "Scale"},
                  {"id": "m", "type": "Multiply"}, {"id": "uv", "type": "UV"}, {"id": "sw", "type": "Swizzle", "mask": "xy"}],
        "edges": [{"from": "i.Out", "to": "m.A"}, {"from": "s.Out", "to": "m.B"}, {"from": "uv.Out", "to": "sw.In"}],
        "outputs": [{"name": "Out", "type": "vector3", "from": "m.Out"}, {"name": "UV", "type": "vector2", "from": "sw.Out"}]}"#;
    let text = r#"{"format": 1, "kind": "unlit",
        "nodes": [{"id": "a", "type": "SubGraph", "graph": "sub/double.subgraph.json", "inputs": {"Scale": 0.5}},
                  {"id": "b", "type": "SubGraph", "graph": "sub/double.subgraph.json"},
                  {"id": "add", "type": "Add"}],
        "edges": [{"from": "a.Out", "to": "add.A"}, {"from": "b.UV", "to": "add.B"}],
        "outputs": {"Color": "add.Out"}}"#;
    let (g, c) = build(text, &[("g/sub/double.subgraph.json", sub)]);
    check_all(&c);
    let unlit = c.asset.pass(LightMode::Unlit).unwrap();
    assert_eq!(
        unlit.source.matches("fn SG_Double_Scale(").count(),
        1,
        "{}",
        unlit.source
    );
    // The sub graph's UV node needs the uv interpolator in this pass.
    assert_eq!(varyings(&unlit.source), ["position_ws", "uv"]);
    // CPU reference through the sub graph: (1, 2, 3) * 0.5.
    let v = g.evaluate("a", "Out", &Default::default()).unwrap();
    assert_eq!(v, penumbra_graph::Value::Vector3([0.5, 1.0, 1.5]));
    // Nodes of the sub graph itself preview with its inputs' defaults.
    let sg = penumbra_graph::load_with(
        "g/sub/double.subgraph.json".as_ref(),
        &[(PathBuf::from("g/sub/double.subgraph.json"), sub.to_string())]
            .into_iter()
            .collect::<HashMap<_, _>>(),
    )
    .unwrap();
    let p = penumbra_graph::compile_preview(&sg, "m").unwrap();
    assert!(p.asset.passes[0]
        .source
        .contains("var<private> in__In: vec3<f32> = vec3<f32>(1.0, 2.0, 3.0);"));
    let mut compiler = test_compiler();
    compiler
        .compile(&p.asset, &p.asset.passes[0], &VariantKey::default(), &[])
        .unwrap_or_else(|e| panic!("{e}\n{}", p.asset.passes[0].source));
    assert!(
        penumbra_graph::compile(&sg).is_err(),
        "a sub graph alone is not a shader"
    );
}

#[test]
fn main_preview_defines_shadergraph_preview() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json");
    let g = penumbra_graph::load(&path).unwrap();
    let c = penumbra_graph::compile_main_preview(&g).unwrap();
    for p in &c.asset.passes {
        assert!(p
            .keywords
            .defines
            .contains(&"SHADERGRAPH_PREVIEW".to_string()));
    }
    check_all(&c);
}

#[test]
fn cel_ramp_rows_and_fresnel_branch() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json");
    let c = penumbra_graph::compile_file(&path).unwrap();
    let src = &c.asset.pass(LightMode::ForwardLit).unwrap().source;
    // Diffuse reads the bottom row (v = 1), specular the top row (v = 0), at LOD 0 with the
    // linear clamp sampler.
    assert!(src.contains("let diffuse_uv_Y = 1.0;"));
    assert!(src.contains("let specular_uv_Y = 0.0;"));
    assert!(src.contains("textureSampleLevel(_LightRamp, SamplerState_Linear_Clamp, diffuse_uv_Out, diffuse_ramp_LOD)"));
    assert!(src.contains("textureSampleLevel(_LightRamp, SamplerState_Linear_Clamp, specular_uv_Out, specular_ramp_LOD)"));
    // The rim is computed only when FRESNEL_ON is defined.
    let on = src.find("#ifdef FRESNEL_ON").unwrap();
    let rim = src.find("let rim_Out").unwrap();
    let end = src.find("#endif\n    // node `specular_sum`").unwrap();
    assert!(on < rim && rim < end, "{src}");
    // The ramp is the shipped file with its licence beside it.
    let ramp = c.asset.property("_LightRamp").unwrap();
    match &ramp.kind {
        penumbra_shader::PropertyKind::Texture2D {
            default: penumbra_shader::TextureDefault::File(p),
            srgb,
            ..
        } => {
            assert!(p.ends_with("lighting_ramp.png") && p.exists() && *srgb);
            assert!(p.with_file_name("LICENSE").exists());
        }
        other => panic!("{other:?}"),
    }
    let normal = c.asset.property("_NormalTex").unwrap();
    assert_eq!(
        normal.kind,
        penumbra_shader::PropertyKind::Texture2D {
            default: penumbra_shader::TextureDefault::Bump,
            srgb: false,
            tiling_offset: penumbra_shader::IDENTITY_TILING_OFFSET
        }
    );
}

#[test]
fn export_every_backend_without_decorated_names() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json");
    let c = penumbra_graph::compile_file(&path).unwrap();
    let mut compiler = test_compiler();
    let keywords = vec![
        "FRESNEL_ON".to_string(),
        "_MAIN_LIGHT_SHADOWS_CASCADE".into(),
        "_SHADOWS_SOFT".into(),
    ];
    for target in [
        ExportTarget::Wgsl,
        ExportTarget::Glsl,
        ExportTarget::Hlsl,
        ExportTarget::Msl,
        ExportTarget::SpirV,
    ] {
        let files = penumbra_graph::export(&c, "ForwardLit", &keywords, target, &mut compiler)
            .unwrap_or_else(|e| panic!("{target:?}: {e}"));
        match target {
            ExportTarget::Glsl => {
                let ext: Vec<&str> = files.iter().map(|f| f.extension).collect();
                assert_eq!(ext, ["vert", "frag"]);
            }
            _ => assert_eq!(files.len(), 1),
        }
        for f in &files {
            if target == ExportTarget::SpirV {
                assert_eq!(&f.contents[..4], &0x0723_0203u32.to_le_bytes());
                continue;
            }
            let text = String::from_utf8(f.contents.clone()).unwrap();
            assert!(
                !text.contains("naga_oil"),
                "{target:?}: decorated names left:\n{text}"
            );
            if target != ExportTarget::Msl {
                assert!(
                    text.contains("fragment_blinn_phong") || f.extension == "vert",
                    "{target:?}"
                );
            }
        }
    }
    // The exported WGSL parses and validates on its own.
    let wgsl =
        penumbra_graph::export(&c, "ForwardLit", &[], ExportTarget::Wgsl, &mut compiler).unwrap();
    let text = String::from_utf8(wgsl[0].contents.clone()).unwrap();
    let module = naga::front::wgsl::parse_str(&text)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&text)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap();
    assert!(
        text.contains("fn get_main_light_at("),
        "readable library names"
    );
    // The shadow caster has only a vertex stage.
    let files =
        penumbra_graph::export(&c, "ShadowCaster", &[], ExportTarget::Glsl, &mut compiler).unwrap();
    assert_eq!(files.len(), 1);
    // Unknown pass or keyword.
    assert!(penumbra_graph::export(&c, "Forward", &[], ExportTarget::Wgsl, &mut compiler).is_err());
    let e = penumbra_graph::export(
        &c,
        "ForwardLit",
        &["NOPE".into()],
        ExportTarget::Wgsl,
        &mut compiler,
    )
    .unwrap_err();
    assert!(e.to_string().contains("FRESNEL_ON"), "{e}");
}

#[test]
fn textures_pass_into_sub_graphs_with_their_samplers() {
    let sub = r#"{"format": 1, "kind": "subgraph", "name": "Tinted",
        "inputs": [{"name": "Tex", "type": "texture2d"}, {"name": "Tint", "type": "vector4", "default": [1, 1, 1, 1]}],
        "nodes": [{"id": "t", "type": "Property", "property": "Tex"}, {"id": "c", "type": "Property", "property": "Tint"},
                  {"id": "s", "type": "SampleTexture2D"}, {"id": "m", "type": "Multiply"}],
        "edges": [{"from": "t.Out", "to": "s.Texture"}, {"from": "s.RGBA", "to": "m.A"}, {"from": "c.Out", "to": "m.B"}],
        "outputs": [{"name": "Out", "type": "vector4", "from": "m.Out"}]}"#;
    let text = r#"{"format": 1, "kind": "unlit",
        "properties": [{"name": "Tex", "reference": "_Tex", "type": "texture2d"}],
        "nodes": [{"id": "tex", "type": "Property", "property": "_Tex"},
                  {"id": "sg", "type": "SubGraph", "graph": "tinted.subgraph.json", "inputs": {"Tint": [1, 0, 0, 1]}}],
        "edges": [{"from": "tex.Out", "to": "sg.Tex"}],
        "outputs": {"Color": "sg.Out", "Alpha": 1}}"#;
    let (_, c) = build(text, &[("g/tinted.subgraph.json", sub)]);
    check_all(&c);
    let src = &c.asset.pass(LightMode::Unlit).unwrap().source;
    assert!(
        src.contains(
            "SG_Tinted(_Tex, sampler_Tex, material._Tex_ST, material._Tex_TexelSize, sg_Tint, IN)"
        ),
        "{src}"
    );
    assert!(
        src.contains("in__Tex: texture_2d<f32>, in__Tex_sampler: sampler, in__Tex_ST: vec4<f32>, in__Tex_TexelSize: vec4<f32>"),
        "{src}"
    );
    assert!(
        src.contains("textureSample(in__Tex, in__Tex_sampler, IN.uv0.xy)"),
        "{src}"
    );
}

/// A shader compiler whose variant cache is a folder under target/tmp (tests never write to
/// the user's cache).
fn test_compiler() -> ShaderCompiler {
    penumbra_shader::ShaderCompiler::with_cache(penumbra_shader::CacheMode::Dir(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("variant-cache"),
    ))
}

/// A gradient travels through a sub graph: an input of type gradient (with a gradient default),
/// sampled inside; the caller passes a Gradient node or leaves the default. Every pass and the
/// sub graph's own preview validate, and the CPU reference samples the right gradient.
#[test]
fn gradients_pass_through_sub_graph_inputs() {
    let sub = r#"{"format": 1, "kind": "subgraph", "name": "Ramp",
        "inputs": [{"name": "Ramp", "type": "gradient",
                    "default": {"colors": [[0, 0, 0, 0], [1, 1, 1, 1]], "alphas": [[1, 0]]}},
                   {"name": "T", "type": "float", "default": 0.25}],
        "nodes": [{"id": "r", "type": "Property", "property": "Ramp"}, {"id": "t", "type": "Property", "property": "T"},
                  {"id": "s", "type": "SampleGradient"}],
        "edges": [{"from": "r.Out", "to": "s.Gradient"}, {"from": "t.Out", "to": "s.Time"}],
        "outputs": [{"name": "Out", "type": "vector4", "from": "s.Out"}]}"#;
    let text = r#"{"format": 1, "kind": "unlit",
        "nodes": [{"id": "g", "type": "Gradient", "value": {"mode": "fixed", "colors": [[1, 0, 0, 0], [0, 1, 0, 0.5]], "alphas": [[1, 0]]}},
                  {"id": "a", "type": "SubGraph", "graph": "ramp.subgraph.json"},
                  {"id": "b", "type": "SubGraph", "graph": "ramp.subgraph.json"},
                  {"id": "add", "type": "Add"}],
        "edges": [{"from": "g.Out", "to": "a.Ramp"}, {"from": "a.Out", "to": "add.A"}, {"from": "b.Out", "to": "add.B"}],
        "outputs": {"Color": "add.Out"}}"#;
    let (g, c) = build(text, &[("g/ramp.subgraph.json", sub)]);
    check_all(&c);
    // Fixed mode at 0.25: half way to the second key, so already its green.
    let a = g.evaluate("a", "Out", &Default::default()).unwrap();
    assert_eq!(a, penumbra_graph::Value::Vector4([0.0, 1.0, 0.0, 1.0]));
    // The default: black to white, blended.
    let b = g.evaluate("b", "Out", &Default::default()).unwrap();
    assert_eq!(b, penumbra_graph::Value::Vector4([0.25, 0.25, 0.25, 1.0]));
    let sg = penumbra_graph::load_with(
        "g/ramp.subgraph.json".as_ref(),
        &[(PathBuf::from("g/ramp.subgraph.json"), sub.to_string())]
            .into_iter()
            .collect::<HashMap<_, _>>(),
    )
    .unwrap();
    let p = penumbra_graph::compile_preview(&sg, "s").unwrap();
    let mut compiler = test_compiler();
    compiler
        .compile(&p.asset, &p.asset.passes[0], &VariantKey::default(), &[])
        .unwrap_or_else(|e| panic!("{e}\n{}", p.asset.passes[0].source));
}
