//! Every Unity fixture in `<repo>/tests/data/unity-graphs` imports, and the imported graphs
//! resolve in penumbra-graph except for the placeholders the report lists.

use std::path::{Path, PathBuf};

use penumbra_unity_import::{import, ImportOptions, Outcome};

/// The Unity fixtures, copied into the repository (tests/data/unity-graphs, MIT, with their
/// licences) from the workplace's shared folder so a clean clone tests them.
fn fixtures() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join("tests/data/unity-graphs");
    assert!(
        p.is_dir(),
        "the Unity fixtures are missing: expected {}",
        p.display()
    );
    p
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "penumbra-unity-import-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn all_graphs(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            all_graphs(&p, out);
        } else if matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("shadergraph" | "shadersubgraph")
        ) {
            out.push(p);
        }
    }
}

#[test]
fn every_fixture_imports_and_resolves_but_for_reported_placeholders() {
    let mut graphs = Vec::new();
    all_graphs(&fixtures(), &mut graphs);
    graphs.sort();
    assert_eq!(graphs.len(), 16, "{graphs:?}");
    let dir = temp("all");
    for (i, g) in graphs.iter().enumerate() {
        let out_dir = dir.join(format!("{i}"));
        let sub = g.extension().unwrap() == "shadersubgraph";
        let out = out_dir.join(if sub {
            "g.subgraph.json"
        } else {
            "g.graph.json"
        });
        let options = ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        };
        let imported = import(g, &options).unwrap_or_else(|e| panic!("{}: {e}", g.display()));
        penumbra_unity_import::write_files(&imported.files, false).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let result = penumbra_graph::load(&out);
        // Every error names something the report lists as unsupported (a placeholder, a
        // custom function without WGSL) or a texture whose file is missing.
        let report = &imported.report;
        let unsupported: Vec<&str> = report
            .graphs
            .iter()
            .flat_map(|g| &g.nodes)
            .filter(|n| n.outcome == Outcome::Unsupported)
            .flat_map(|n| n.ids.iter().map(String::as_str))
            .collect();
        if let Err(errors) = result {
            for e in &errors.0 {
                let named = e.node.as_deref().is_some_and(|n| unsupported.contains(&n))
                    || e.message.contains("has errors (reported above)")
                    || (e.message.contains("does not exist")
                        && report
                            .attention
                            .iter()
                            .any(|a| a.contains("file is missing")));
                assert!(
                    named,
                    "{}: an error the report does not explain: {e}\n{}\n{text}",
                    g.display(),
                    report.text()
                );
            }
        }
        assert!(report.graphs[0].nodes.len() + report.graphs[0].master.len() > 0);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Copies a folder tree (the fixtures are read-only; tests add texture files to a copy).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        let dest = to.join(e.file_name());
        if p.is_dir() {
            copy_tree(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn node<'a>(doc: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    doc["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["id"] == id)
        .unwrap_or_else(|| panic!("no node `{id}`"))
}

fn edge_into<'a>(doc: &'a serde_json::Value, to: &str) -> &'a str {
    doc["edges"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["to"] == to)
        .unwrap_or_else(|| panic!("no edge into `{to}`"))["from"]
        .as_str()
        .unwrap()
}

#[test]
fn the_seed_cel_graph_imports_and_passes_graph_check_with_the_lighting_wgsl() {
    let dir = temp("seed");
    let project = dir.join("cel-shading-urp");
    copy_tree(&fixtures().join("cel-shading-urp"), &project);
    // The fixture has the textures' .meta files only: put the seed's ramp where the meta says,
    // and a stand-in for the albedo (graph check needs the file to exist; the report warns
    // that Penumbra cannot load a .tif).
    // examples/graphs/cel/lighting_ramp.png is the seed's ramp, byte for byte.
    let ramp = fixtures().join("../../../examples/graphs/cel/lighting_ramp.png");
    std::fs::copy(&ramp, project.join("Assets/Textures/LightingRamp.png")).unwrap();
    let albedo = project.join("Assets/ExampleAssets/Textures/Props/Jigsaw/Jigsaw_Albedo.tif");
    std::fs::copy(&ramp, &albedo).unwrap();
    let out = dir.join("out/cel.graph.json");
    let options = ImportOptions {
        out: Some(out.clone()),
        custom_functions: vec![(
            "MainLight".into(),
            repo().join("examples/graphs/cel/get_lighting.wgsl"),
        )],
        copy_textures: true,
        ..ImportOptions::default()
    };
    let imported = import(
        &project.join("Assets/Shaders/Cel-shaded.shadergraph"),
        &options,
    )
    .unwrap();
    penumbra_unity_import::write_files(&imported.files, false).unwrap();
    let names: Vec<String> = imported
        .files
        .iter()
        .map(|f| f.path.file_name().unwrap().to_string_lossy().to_string())
        .collect();
    // The sub graph is converted once although three nodes use it; textures are copied.
    assert_eq!(
        names,
        [
            "cel.graph.json",
            "Jigsaw_Albedo.tif",
            "LightingRamp.png",
            "MainLighting.subgraph.json"
        ]
    );
    let (compiled, report) = penumbra_graph::check_file(&out)
        .unwrap_or_else(|e| panic!("{e}\n{}", std::fs::read_to_string(&out).unwrap_or_default()));
    assert_eq!(compiled.default_keywords, ["FRESNEL_ON"]);
    let forward = compiled
        .asset
        .passes
        .iter()
        .find(|p| p.name == "ForwardLit")
        .unwrap();
    // Use Fresnel x 3 shadow states x soft x the clustered light loop x additional-light
    // shadows x SSAO, as the hand-made cel.graph.json.
    assert_eq!(forward.declared_variants().len(), 96);
    let _ = report;

    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // Properties: reference overrides, colour mode, slider range, texture defaults, sampler.
    let prop = |r: &str| {
        doc["properties"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["reference"] == r)
            .unwrap_or_else(|| panic!("no property {r}"))
            .clone()
    };
    assert_eq!(
        prop("_Tint"),
        serde_json::json!({"name": "Tint", "reference": "_Tint", "type": "color", "default": [1, 1, 1, 1], "hdr": true})
    );
    assert_eq!(
        prop("_RimStrength"),
        serde_json::json!({"name": "Rim Strength", "reference": "_RimStrength", "type": "float", "default": 0.25, "mode": "slider", "min": 0.001, "max": 1})
    );
    assert_eq!(prop("_NormalTex")["default"], "bump");
    assert_eq!(prop("_LightRamp")["default"], "LightingRamp.png");
    assert_eq!(
        prop("SamplerState_Linear_Clamp"),
        serde_json::json!({"name": "Sampler State", "reference": "SamplerState_Linear_Clamp", "type": "sampler", "filter": "linear", "wrap": "clamp"})
    );
    assert_eq!(
        doc["keywords"][0],
        serde_json::json!({"name": "Use Fresnel", "reference": "FRESNEL_ON", "type": "boolean", "definition": "shader_feature", "default": true, "scope": "local"})
    );
    // Unity's keyword On is 0 when unconnected (Penumbra's is 1); here On is connected and
    // Off stays at both defaults' 0.
    let fresnel_on = node(&doc, "fresnel_on");
    assert_eq!(fresnel_on["keyword"], "FRESNEL_ON");
    assert!(fresnel_on.get("inputs").is_none(), "{fresnel_on}");
    assert!(edge_into(&doc, "fresnel_on.On").starts_with("fresnel_effect."));
    // The width rule: Multiply.B is Unity's 4x4 {100, 2, 2, ...} and Maximum.B (0.01, 0, 0, 0),
    // each next to a float input, so Unity reads their first channel.
    let gloss = edge_into(&doc, "maximum.A")
        .split('.')
        .next()
        .unwrap()
        .to_string();
    assert_eq!(node(&doc, &gloss)["inputs"]["B"], serde_json::json!(100));
    assert_eq!(edge_into(&doc, &format!("{gloss}.A")), "smoothness.Out");
    assert_eq!(
        node(&doc, "maximum")["inputs"]["B"],
        serde_json::json!(0.01)
    );
    // The ramp lookups: Unity's (value, 0) becomes Penumbra's (value, 1) through 1 - v.
    for sample in ["sample_texture_2d_lod", "sample_texture_2d_lod_2"] {
        let flip = edge_into(&doc, &format!("{sample}.UV"));
        assert_eq!(flip, format!("{sample}_uv_flip.Out"));
        let scale = edge_into(&doc, &format!("{sample}_uv_flip.A"));
        assert_eq!(scale, format!("{sample}_uv_flip_scale.Out"));
        assert!(edge_into(&doc, &format!("{sample}_uv_flip_scale.A")).starts_with("vector_2"));
    }
    // Sub graph: the three MainLighting nodes share one file.
    for id in ["main_lighting", "main_lighting_2", "main_lighting_3"] {
        assert_eq!(node(&doc, id)["graph"], "MainLighting.subgraph.json");
    }
    let sub: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/MainLighting.subgraph.json")).unwrap(),
    )
    .unwrap();
    let f = node(&sub, "main_light");
    assert_eq!(f["function"], "MainLight");
    assert!(f["file"]
        .as_str()
        .unwrap()
        .ends_with("examples/graphs/cel/get_lighting.wgsl"));
    assert_eq!(
        f["output_ports"],
        serde_json::json!([{"name": "Direction", "type": "vector3"}, {"name": "Color", "type": "vector3"}, {"name": "Attenuation", "type": "float"}])
    );
    // Groups and positions come along; Unity's ids are kept for re-import.
    assert_eq!(doc["editor"]["groups"].as_array().unwrap().len(), 8);
    assert_eq!(
        doc["editor"]["positions"]["fresnel_on"],
        serde_json::json!([-2389, 1820])
    );
    assert_eq!(
        doc["editor"]["unity_ids"]["fresnel_on"],
        "9492b54b-33a7-4477-b9ae-552b5fef29fb"
    );
    // The report: the sub graph's custom function is converted (WGSL given), the Lit stack
    // imported as URP's PBR Lit, conventions named.
    let text = imported.report.text();
    assert_eq!(imported.report.status, "approximated", "{text}");
    assert!(
        text.contains("1 - v before 2 texture-sample UV input(s)"),
        "{text}"
    );
    // The Lit stack is URP's PBR Lit in the graph's metallic workflow.
    assert!(text.contains("URP's PBR Lit, metallic workflow"), "{text}");
    assert!(!imported
        .report
        .attention
        .iter()
        .any(|a| a.contains("Blinn-Phong")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_texture_whose_file_is_missing_keeps_its_path_with_a_warning() {
    let dir = temp("missing-texture");
    let out = dir.join("cel.graph.json");
    let source = fixtures().join("cel-shading-urp/Assets/Shaders/Cel-shaded.shadergraph");
    let imported = import(
        &source,
        &ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&imported.files[0].contents).unwrap();
    let ramp = doc["properties"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["reference"] == "_LightRamp")
        .unwrap()["default"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        ramp.ends_with("cel-shading-urp/Assets/Textures/LightingRamp.png"),
        "{ramp}"
    );
    assert_eq!(
        penumbra_graph::normalize_path(&dir.join(&ramp)),
        penumbra_graph::normalize_path(
            &std::fs::canonicalize(fixtures())
                .unwrap()
                .join("cel-shading-urp/Assets/Textures/LightingRamp.png")
        )
    );
    assert!(
        imported.report.attention.iter().any(|a| a.contains(
            "texture `Assets/Textures/LightingRamp.png` has a .meta but the file is missing"
        )),
        "{}",
        imported.report.text()
    );
    // Without the custom function's WGSL, the sub graph's node reports the HLSL file.
    assert!(imported
        .report
        .attention
        .iter()
        .any(|a| a.contains("GetLighting.hlsl")
            && a.contains("MainLight_half")
            && a.contains("--custom-function MainLight=FILE.wgsl")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn map_known_functions_turns_the_seed_lighting_helper_into_the_main_light_node() {
    let dir = temp("known");
    let project = dir.join("cel-shading-urp");
    copy_tree(&fixtures().join("cel-shading-urp"), &project);
    // examples/graphs/cel/lighting_ramp.png is the seed's ramp, byte for byte.
    let ramp = fixtures().join("../../../examples/graphs/cel/lighting_ramp.png");
    std::fs::copy(&ramp, project.join("Assets/Textures/LightingRamp.png")).unwrap();
    std::fs::copy(
        &ramp,
        project.join("Assets/ExampleAssets/Textures/Props/Jigsaw/Jigsaw_Albedo.tif"),
    )
    .unwrap();
    let out = dir.join("out/cel.graph.json");
    let options = ImportOptions {
        out: Some(out.clone()),
        map_known_functions: true,
        ..ImportOptions::default()
    };
    let imported = import(
        &project.join("Assets/Shaders/Cel-shaded.shadergraph"),
        &options,
    )
    .unwrap();
    penumbra_unity_import::write_files(&imported.files, false).unwrap();
    let sub: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/MainLighting.subgraph.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(node(&sub, "main_light")["type"], "MainLight");
    let outputs = sub["outputs"].as_array().unwrap();
    // The sub graph normalises the direction itself.
    assert_eq!(outputs[0]["from"], "normalize.Out");
    assert_eq!(edge_into(&sub, "normalize.In"), "main_light.Direction");
    assert_eq!(outputs[1]["from"], "main_light.Color");
    assert_eq!(outputs[2]["from"], "main_light_attenuation.Out");
    assert_eq!(
        edge_into(&sub, "main_light_attenuation.A"),
        "main_light.Attenuation"
    );
    assert_eq!(
        edge_into(&sub, "main_light_attenuation.B"),
        "main_light.ShadowAttenuation"
    );
    penumbra_graph::check_file(&out).unwrap_or_else(|e| panic!("{e}"));
    assert!(imported
        .report
        .attention
        .iter()
        .any(|a| a.contains("--map-known-functions: custom function `MainLight`")));
    std::fs::remove_dir_all(&dir).ok();
}

/// The glitter graph is a transparent URP target (`m_SurfaceType` 1, `m_AlphaMode` 0): it
/// imports as a transparent surface with alpha blending, in the transparent queue, casting
/// shadows as its `m_CastShadows` says.
#[test]
fn a_transparent_unity_target_imports_as_a_transparent_surface() {
    let dir = temp("transparent");
    let out = dir.join("glitter.graph.json");
    let options = ImportOptions {
        out: Some(out.clone()),
        ..ImportOptions::default()
    };
    let source = fixtures().join("glitter-urp/Assets/Shaders/Glitter.shadergraph");
    let imported = import(&source, &options).unwrap_or_else(|e| panic!("{e}"));
    penumbra_unity_import::write_files(&imported.files, false).unwrap();
    let graph: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let settings = &graph["settings"];
    assert_eq!(settings["surface"], "transparent", "{settings}");
    assert_eq!(settings["blend"], "alpha", "{settings}");
    assert_eq!(settings["cast_shadows"], true, "{settings}");
    let surface = imported
        .report
        .graphs
        .iter()
        .flat_map(|g| &g.master)
        .find(|m| m.name == "surface")
        .expect("the report lists the surface");
    assert_eq!(surface.outcome, Outcome::Imported);
}
