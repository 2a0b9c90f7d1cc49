//! Hand-written Unity files for what the real fixtures lack (FORMAT.md §1: an enum keyword, a
//! keyword in the multi-JSON format, a Redirect, a Color node, an inline Custom Function, a
//! sticky note and a group), each imported and checked field by field, and bad input.

use std::path::{Path, PathBuf};

use penumbra_graph::EvalContext;
use penumbra_unity_import::{import, write_files, ImportOptions, Outcome};
use serde_json::{json, Value};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "penumbra-unity-handmade-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("Assets/Shaders")).unwrap();
    dir
}

/// Builds a Shader Graph 10+ (multi-JSON) file.
#[derive(Default)]
struct Multi {
    objects: Vec<Value>,
    nodes: Vec<String>,
    edges: Vec<Value>,
    properties: Vec<String>,
    keywords: Vec<String>,
    groups: Vec<String>,
    notes: Vec<String>,
    blocks: Vec<String>,
    next: usize,
}

impl Multi {
    fn id(&mut self) -> String {
        self.next += 1;
        format!("{:032x}", self.next)
    }

    fn slot(&mut self, id: i64, class: &str, name: &str, input: bool, value: Value) -> String {
        let oid = self.id();
        self.objects.push(json!({
            "m_SGVersion": 0, "m_Type": format!("UnityEditor.ShaderGraph.{class}"), "m_ObjectId": oid,
            "m_Id": id, "m_DisplayName": name, "m_SlotType": if input { 0 } else { 1 },
            "m_Hidden": false, "m_ShaderOutputName": name, "m_StageCapability": 3, "m_Value": value,
        }));
        oid
    }

    fn node(&mut self, class: &str, name: &str, slots: Vec<String>, extra: Value) -> String {
        let oid = self.id();
        let mut o = json!({
            "m_SGVersion": 0, "m_Type": format!("UnityEditor.ShaderGraph.{class}"), "m_ObjectId": oid,
            "m_Group": {"m_Id": ""}, "m_Name": name,
            "m_DrawState": {"m_Expanded": true, "m_Position": {"serializedVersion": "2", "x": 10.0 * self.next as f64, "y": -20.0, "width": 100.0, "height": 100.0}},
            "m_Slots": slots.iter().map(|s| json!({"m_Id": s})).collect::<Vec<_>>(),
        });
        for (k, v) in extra.as_object().unwrap() {
            o[k] = v.clone();
        }
        self.objects.push(o);
        self.nodes.push(oid.clone());
        oid
    }

    fn edge(&mut self, from: &str, from_slot: i64, to: &str, to_slot: i64) {
        self.edges.push(json!({
            "m_OutputSlot": {"m_Node": {"m_Id": from}, "m_SlotId": from_slot},
            "m_InputSlot": {"m_Node": {"m_Id": to}, "m_SlotId": to_slot},
        }));
    }

    fn block(&mut self, descriptor: &str, class: &str, value: Value) -> String {
        let slot = self.slot(0, class, descriptor.split('.').nth(1).unwrap(), true, value);
        let oid = self.node(
            "BlockNode",
            descriptor,
            vec![slot],
            json!({"m_SerializedDescriptor": descriptor}),
        );
        self.nodes.retain(|n| *n != oid);
        self.nodes.push(oid.clone());
        self.blocks.push(oid.clone());
        oid
    }

    fn object(&mut self, o: Value) -> String {
        let oid = self.id();
        let mut o = o;
        o["m_ObjectId"] = json!(oid);
        self.objects.push(o);
        oid
    }

    fn text(&mut self, unlit: bool) -> String {
        let sub = self.object(json!({
            "m_SGVersion": 2,
            "m_Type": if unlit { "UnityEditor.Rendering.Universal.ShaderGraph.UniversalUnlitSubTarget" } else { "UnityEditor.Rendering.Universal.ShaderGraph.UniversalLitSubTarget" },
        }));
        let target = self.object(json!({
            "m_SGVersion": 1, "m_Type": "UnityEditor.Rendering.Universal.ShaderGraph.UniversalTarget",
            "m_ActiveSubTarget": {"m_Id": sub}, "m_SurfaceType": 0, "m_ZTestMode": 4, "m_ZWriteControl": 0,
            "m_RenderFace": 0, "m_AlphaClip": true, "m_CastShadows": false, "m_ReceiveShadows": true,
        }));
        let refs = |v: &[String]| v.iter().map(|i| json!({"m_Id": i})).collect::<Vec<_>>();
        let root = json!({
            "m_SGVersion": 3, "m_Type": "UnityEditor.ShaderGraph.GraphData", "m_ObjectId": "f".repeat(32),
            "m_Properties": refs(&self.properties), "m_Keywords": refs(&self.keywords), "m_Dropdowns": [],
            "m_Nodes": refs(&self.nodes), "m_GroupDatas": refs(&self.groups), "m_StickyNoteDatas": refs(&self.notes),
            "m_Edges": self.edges,
            "m_VertexContext": {"m_Position": {"x": 0.0, "y": 0.0}, "m_Blocks": []},
            "m_FragmentContext": {"m_Position": {"x": 0.0, "y": 0.0}, "m_Blocks": refs(&self.blocks)},
            "m_ActiveTargets": [{"m_Id": target}],
        });
        // Unity writes the root first and the rest sorted by object id; reverse them to show
        // the reader does not depend on the order.
        let mut parts = vec![serde_json::to_string_pretty(&root).unwrap()];
        for o in self.objects.iter().rev() {
            parts.push(serde_json::to_string_pretty(o).unwrap());
        }
        parts.join("\n\n") + "\n"
    }
}

fn zero4() -> Value {
    json!({"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0})
}

/// The parts every hand-made graph shares: a Tint colour property, a multi-JSON boolean
/// keyword, a Color node into a Redirect, UV into an Add (Unity's convention) and into a
/// sample (the flips cancel), Main Light Direction, and the keyword node into Base Color.
/// Returns the builder and the Keyword node's id (for the unsupported extras).
fn common(m: &mut Multi) -> (String, String) {
    let tint = m.object(json!({
        "m_SGVersion": 3, "m_Type": "UnityEditor.ShaderGraph.Internal.ColorShaderProperty",
        "m_Guid": {"m_GuidSerialized": "11111111-2222-3333-4444-555555555555"}, "m_Name": "Tint",
        "m_DefaultReferenceName": "_Tint", "m_OverrideReferenceName": "", "m_Value": {"r": 0.5, "g": 1.0, "b": 0.0, "a": 0.25},
        "m_ColorMode": 0,
    }));
    m.properties.push(tint.clone());
    let tex = m.object(json!({
        "m_SGVersion": 0, "m_Type": "UnityEditor.ShaderGraph.Internal.Texture2DShaderProperty",
        "m_Guid": {"m_GuidSerialized": "66666666-2222-3333-4444-555555555555"}, "m_Name": "Base Map",
        "m_DefaultReferenceName": "_BaseMap", "m_OverrideReferenceName": "",
        "m_Value": {"m_SerializedTexture": "{\"texture\":{\"fileID\":2800000,\"guid\":\"abcdefabcdefabcdefabcdefabcdef12\",\"type\":3}}", "m_Guid": ""},
        "m_DefaultType": 0,
    }));
    m.properties.push(tex.clone());
    let glow = m.object(json!({
        "m_SGVersion": 1, "m_Type": "UnityEditor.ShaderGraph.ShaderKeyword",
        "m_Guid": {"m_GuidSerialized": "aaaaaaaa-2222-3333-4444-555555555555"}, "m_Name": "Use Glow",
        "m_DefaultReferenceName": "BOOLEAN_ABC_ON", "m_OverrideReferenceName": "GLOW_ON",
        "m_KeywordType": 0, "m_KeywordDefinition": 1, "m_KeywordScope": 1, "m_KeywordStages": 2,
        "m_Entries": [], "m_Value": 0, "m_IsEditable": true,
    }));
    m.keywords.push(glow.clone());

    let s = m.slot(0, "Vector4MaterialSlot", "Out", false, zero4());
    let color = m.node(
        "ColorNode",
        "Color",
        vec![s],
        json!({"m_Color": {"color": {"r": 1.0, "g": 0.5, "b": 0.0, "a": 1.0}, "mode": 0}}),
    );
    let a = m.slot(0, "DynamicVectorMaterialSlot", "In", true, zero4());
    let b = m.slot(1, "DynamicVectorMaterialSlot", "Out", false, zero4());
    let redirect = m.node("RedirectNodeData", "Redirect", vec![a, b], json!({}));
    m.edge(&color, 0, &redirect, 0);

    let s = m.slot(0, "Vector4MaterialSlot", "Out", false, zero4());
    let uv = m.node("UVNode", "UV", vec![s], json!({"m_OutputChannel": 0}));
    let a = m.slot(0, "DynamicVectorMaterialSlot", "A", true, zero4());
    let b = m.slot(1, "DynamicVectorMaterialSlot", "B", true, zero4());
    let o = m.slot(2, "DynamicVectorMaterialSlot", "Out", false, zero4());
    let add = m.node("AddNode", "Add", vec![a, b, o], json!({}));
    m.edge(&uv, 0, &add, 0);
    m.edge(&redirect, 1, &add, 1);

    let s = m.slot(0, "Texture2DMaterialSlot", "Out", false, Value::Null);
    let base_map = m.node(
        "PropertyNode",
        "Property",
        vec![s],
        json!({"m_Property": {"m_Id": tex}}),
    );
    let slots = vec![
        m.slot(0, "Vector4MaterialSlot", "RGBA", false, zero4()),
        m.slot(
            1,
            "Texture2DInputMaterialSlot",
            "Texture",
            true,
            Value::Null,
        ),
        m.slot(2, "UVMaterialSlot", "UV", true, json!({"x": 0.0, "y": 0.0})),
        m.slot(3, "SamplerStateMaterialSlot", "Sampler", true, Value::Null),
    ];
    let sample = m.node(
        "SampleTexture2DNode",
        "Sample Texture 2D",
        slots,
        json!({"m_TextureType": 0}),
    );
    m.edge(&base_map, 0, &sample, 1);
    m.edge(&uv, 0, &sample, 2);

    let s = m.slot(
        0,
        "Vector3MaterialSlot",
        "Direction",
        false,
        json!({"x": 0.0, "y": 0.0, "z": 0.0}),
    );
    let light = m.node(
        "MainLightDirectionNode",
        "Main Light Direction",
        vec![s],
        json!({}),
    );

    let s = m.slot(0, "Vector4MaterialSlot", "Out", false, zero4());
    let tint_node = m.node(
        "PropertyNode",
        "Property",
        vec![s],
        json!({"m_Property": {"m_Id": tint}}),
    );
    let a = m.slot(
        0,
        "DynamicValueMaterialSlot",
        "A",
        true,
        json!({"e00": 0.0}),
    );
    let mut b3 = serde_json::Map::new();
    for r in 0..4 {
        for c in 0..4 {
            b3.insert(format!("e{r}{c}"), json!(3.0));
        }
    }
    let b = m.slot(1, "DynamicValueMaterialSlot", "B", true, Value::Object(b3));
    let o = m.slot(2, "DynamicValueMaterialSlot", "Out", false, zero4());
    let mul = m.node("MultiplyNode", "Multiply", vec![a, b, o], json!({}));
    m.edge(&tint_node, 0, &mul, 0);

    let slots = vec![
        m.slot(0, "DynamicVectorMaterialSlot", "Out", false, zero4()),
        m.slot(1, "DynamicVectorMaterialSlot", "On", true, zero4()),
        m.slot(2, "DynamicVectorMaterialSlot", "Off", true, zero4()),
    ];
    let keyword = m.node(
        "KeywordNode",
        "Use Glow",
        slots,
        json!({"m_Keyword": {"m_Id": glow}}),
    );
    m.edge(&mul, 2, &keyword, 1);
    let base = m.block(
        "SurfaceDescription.BaseColor",
        "ColorRGBMaterialSlot",
        json!({"x": 0.5, "y": 0.5, "z": 0.5}),
    );
    m.edge(&keyword, 0, &base, 0);
    let _ = (light, add, sample);
    (keyword, color)
}

fn texture_meta(project: &Path) {
    std::fs::create_dir_all(project.join("Assets/Textures")).unwrap();
    std::fs::write(
        project.join("Assets/Textures/base.png.meta"),
        "fileFormatVersion: 2\nguid: abcdefabcdefabcdefabcdefabcdef12\nTextureImporter:\n  mipmaps:\n    sRGBTexture: 0\n  textureSettings:\n    filterMode: -1\n    wrapU: -1\n",
    )
    .unwrap();
}

fn node<'a>(doc: &'a Value, ty: &str) -> &'a Value {
    doc["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["type"] == ty)
        .unwrap_or_else(|| panic!("no `{ty}` node in {doc}"))
}

fn edge_into<'a>(doc: &'a Value, to: &str) -> &'a str {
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
fn a_clean_hand_made_graph_imports_exactly_and_evaluates_in_unitys_conventions() {
    let project = temp("clean");
    texture_meta(&project);
    let mut m = Multi::default();
    common(&mut m);
    let source = project.join("Assets/Shaders/Clean.shadergraph");
    std::fs::write(&source, m.text(true)).unwrap();
    let out = project.join("out/clean.graph.json");
    let imported = import(
        &source,
        &ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    write_files(&imported.files, false).unwrap();
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // Target flags: Render Face Both, alpha clip, no shadow casting.
    assert_eq!(doc["kind"], "unlit");
    assert_eq!(
        doc["settings"],
        json!({"two_sided": true, "alpha_clip": true, "cast_shadows": false, "receive_shadows": true})
    );
    // The colour property: Unity's sRGB swatch (0.5, 1, 0) made linear, alpha kept.
    let tint = &doc["properties"][0];
    assert_eq!(tint["reference"], "_Tint");
    let d = tint["default"].as_array().unwrap();
    assert!((d[0].as_f64().unwrap() - 0.214041).abs() < 1e-5, "{tint}");
    assert_eq!(&d[1..], &[json!(1), json!(0), json!(0.25)]);
    // The texture: a path relative to the graph, sRGB off from its .meta; the file is missing.
    assert_eq!(
        doc["properties"][1]["default"],
        "../Assets/Textures/base.png"
    );
    assert_eq!(doc["properties"][1]["srgb"], false);
    assert!(imported
        .report
        .attention
        .iter()
        .any(|a| a.contains("base.png` has a .meta but the file is missing")));
    // The multi-JSON boolean keyword, field by field.
    assert_eq!(
        doc["keywords"][0],
        json!({"name": "Use Glow", "reference": "GLOW_ON", "type": "boolean", "definition": "multi_compile", "default": false, "scope": "global", "stage": "fragment"})
    );
    // Color node: linear value; Redirect kept.
    let color = node(&doc, "Color");
    assert_eq!(color["mode"], "default");
    let v = color["value"].as_array().unwrap();
    assert_eq!(v[0], json!(1));
    assert!((v[1].as_f64().unwrap() - 0.214041).abs() < 1e-5);
    assert_eq!(edge_into(&doc, "redirect.In"), "color.Out");
    assert_eq!(node(&doc, "Redirect")["id"], "redirect");
    // UV into Add gets Unity's 1 - v; UV straight into the sample needs no flip at all.
    assert_eq!(edge_into(&doc, "add.A"), "uv_flip.Out");
    assert_eq!(edge_into(&doc, "sample_texture_2d.UV"), "uv.Out");
    // Main Light Direction points from the light: Penumbra's MainLight through a Negate.
    assert_eq!(node(&doc, "MainLight")["id"], "main_light");
    // Multiply.B's sixteen 3s are one float.
    assert_eq!(node(&doc, "Multiply")["inputs"], json!({"B": 3}));
    // The keyword node: Unity's unconnected Off (0) is Penumbra's default too.
    assert_eq!(edge_into(&doc, "glow_on.On"), "multiply.Out");
    assert_eq!(doc["outputs"], json!({"Color": "glow_on.Out"}));

    // Evaluate on the CPU: Unity's v at uv (0.25, 0.125) is 0.875.
    std::fs::write(project.join("Assets/Textures/base.png"), b"").unwrap();
    let graph = penumbra_graph::load(&out).unwrap_or_else(|e| panic!("{e}"));
    let ctx = EvalContext {
        uv: glam::Vec2::new(0.25, 0.125),
        ..EvalContext::default()
    };
    let flipped = graph.evaluate("uv_flip", "Out", &ctx).unwrap().channels();
    assert_eq!(flipped, [0.25, 0.875, 0.0, 0.0]);
    let dir = graph
        .evaluate("main_light_direction_direction", "Out", &ctx)
        .unwrap()
        .channels();
    let l = ctx.main_light_direction;
    assert_eq!(dir, [-l.x, -l.y, -l.z]);
    let tinted = graph.evaluate("multiply", "Out", &ctx).unwrap().channels();
    assert!((tinted[0] - 3.0 * 0.214041).abs() < 1e-4, "{tinted:?}");
    assert_eq!(imported.report.status, "approximated"); // only the missing texture file
    std::fs::remove_dir_all(&project).ok();
}

#[test]
fn enum_keywords_inline_functions_unknown_nodes_notes_and_groups_are_reported() {
    let project = temp("extras");
    texture_meta(&project);
    let mut m = Multi::default();
    let (_, color) = common(&mut m);
    let quality = m.object(json!({
        "m_SGVersion": 1, "m_Type": "UnityEditor.ShaderGraph.ShaderKeyword",
        "m_Guid": {"m_GuidSerialized": "bbbbbbbb-2222-3333-4444-555555555555"}, "m_Name": "Quality",
        "m_DefaultReferenceName": "_QUALITY", "m_OverrideReferenceName": "",
        "m_KeywordType": 1, "m_KeywordDefinition": 0, "m_KeywordScope": 0,
        "m_Entries": [{"id": 1, "displayName": "Low", "referenceName": "LOW"}, {"id": 2, "displayName": "High", "referenceName": "HIGH"}],
        "m_Value": 0,
    }));
    m.keywords.push(quality.clone());
    let slots = vec![
        m.slot(0, "DynamicVectorMaterialSlot", "Out", false, zero4()),
        m.slot(1, "DynamicVectorMaterialSlot", "LOW", true, zero4()),
        m.slot(
            2,
            "DynamicVectorMaterialSlot",
            "HIGH",
            true,
            json!({"x": 1.0, "y": 1.0, "z": 1.0, "w": 1.0}),
        ),
    ];
    m.node(
        "KeywordNode",
        "Quality",
        slots,
        json!({"m_Keyword": {"m_Id": quality}}),
    );
    // Unity's built-in Material Quality keyword and its Keyword node.
    let material_quality = m.object(json!({
        "m_SGVersion": 1, "m_Type": "UnityEditor.ShaderGraph.ShaderKeyword",
        "m_Guid": {"m_GuidSerialized": "cccccccc-2222-3333-4444-555555555555"}, "m_Name": "Material Quality",
        "m_DefaultReferenceName": "MATERIAL_QUALITY", "m_OverrideReferenceName": "",
        "m_KeywordType": 1, "m_KeywordDefinition": 1, "m_KeywordScope": 1, "m_IsEditable": false,
        "m_Entries": [{"id": 1, "displayName": "High", "referenceName": "HIGH"},
                      {"id": 2, "displayName": "Medium", "referenceName": "MEDIUM"},
                      {"id": 3, "displayName": "Low", "referenceName": "LOW"}],
        "m_Value": 0,
    }));
    m.keywords.push(material_quality.clone());
    let slots = vec![
        m.slot(0, "DynamicVectorMaterialSlot", "Out", false, zero4()),
        m.slot(
            1,
            "DynamicVectorMaterialSlot",
            "High",
            true,
            json!({"x": 1.0, "y": 1.0, "z": 1.0, "w": 1.0}),
        ),
        m.slot(
            2,
            "DynamicVectorMaterialSlot",
            "Medium",
            true,
            json!({"x": 0.5, "y": 0.5, "z": 0.5, "w": 0.5}),
        ),
        m.slot(3, "DynamicVectorMaterialSlot", "Low", true, zero4()),
    ];
    m.node(
        "KeywordNode",
        "Material Quality",
        slots,
        json!({"m_Keyword": {"m_Id": material_quality}}),
    );
    let slots = vec![
        m.slot(
            0,
            "Vector3MaterialSlot",
            "In",
            true,
            json!({"x": 1.0, "y": 2.0, "z": 3.0}),
        ),
        m.slot(
            1,
            "Vector3MaterialSlot",
            "Out",
            false,
            json!({"x": 0.0, "y": 0.0, "z": 0.0}),
        ),
    ];
    m.node(
        "CustomFunctionNode",
        "Glow (Custom Function)",
        slots,
        json!({"m_SourceType": 1, "m_FunctionName": "Glow", "m_FunctionSource": "", "m_FunctionBody": "Out = In * 2.0;"}),
    );
    let s = m.slot(0, "Vector1MaterialSlot", "Out", false, json!(0.0));
    m.node("FooBarNode", "Foo Bar", vec![s], json!({}));
    let group = m.object(json!({"m_SGVersion": 0, "m_Type": "UnityEditor.ShaderGraph.GroupData", "m_Title": "Colours", "m_Position": {"x": 1.0, "y": 2.0}}));
    m.groups.push(group.clone());
    for o in m.objects.iter_mut() {
        if o["m_ObjectId"] == json!(color) {
            o["m_Group"] = json!({"m_Id": group});
        }
    }
    let note = m.object(json!({"m_SGVersion": 0, "m_Type": "UnityEditor.ShaderGraph.StickyNoteData", "m_Title": "Read me", "m_Content": "The glow is doubled.", "m_TextSize": 0, "m_Theme": 0, "m_Position": {"serializedVersion": "2", "x": -100.0, "y": 50.0, "width": 200.0, "height": 100.0}}));
    m.notes.push(note);
    let source = project.join("Assets/Shaders/Extras.shadergraph");
    std::fs::write(&source, m.text(false)).unwrap();
    let out = project.join("out/extras.graph.json");
    let imported = import(
        &source,
        &ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        },
    )
    .unwrap();
    write_files(&imported.files, false).unwrap();
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc["kind"], "lit");
    // The enum keyword is declared with its entries (display name, reference suffix) and
    // default index; its Keyword node has one port per entry (slot id = entry id). The built-in
    // Material Quality keyword is not declared: its node is a MaterialQuality node.
    let keywords = doc["keywords"].as_array().unwrap();
    assert_eq!(keywords.len(), 2, "{keywords:?}");
    let declared = keywords.iter().find(|k| k["name"] == "Quality").unwrap();
    assert_eq!(declared["type"], "enum");
    assert_eq!(declared["default"], 0);
    assert_eq!(
        declared["entries"],
        json!([{"name": "Low", "reference": "LOW"}, {"name": "High", "reference": "HIGH"}])
    );
    let report = &imported.report.graphs[0];
    let q = report
        .keywords
        .iter()
        .find(|k| k.name == "Quality")
        .unwrap();
    assert_eq!(q.outcome, Outcome::Imported, "{:?}", q.notes);
    let keyword = doc["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["type"] == "Keyword" && n["keyword"] == "_QUALITY")
        .unwrap();
    // (Constants equal to a port's default are left out.)
    assert_eq!(keyword["inputs"], json!({"High": 1}));
    let mq = node(&doc, "MaterialQuality");
    assert_eq!(mq["inputs"], json!({"High": 1, "Medium": 0.5}));
    assert!(keywords
        .iter()
        .all(|k| k["reference"] != "MATERIAL_QUALITY"));
    // The inline custom function: its ports, mode inline and no body (graph check names it);
    // the report carries the HLSL.
    let f = node(&doc, "CustomFunction");
    assert_eq!(f["mode"], "inline");
    assert!(f.get("body").is_none());
    assert_eq!(f["inputs"], json!({"In": [1, 2, 3]}));
    let entry = report
        .nodes
        .iter()
        .find(|n| n.unity_type.ends_with("CustomFunctionNode"))
        .unwrap();
    assert_eq!(entry.outcome, Outcome::Unsupported);
    assert!(
        entry.notes[0].contains("Out = In * 2.0;"),
        "{:?}",
        entry.notes
    );
    // An unknown node type: a named placeholder; the rest imported.
    let foo = node(&doc, "Unity.FooBar");
    assert_eq!(foo["id"], "foo_bar");
    assert!(imported
        .report
        .attention
        .iter()
        .any(|a| a.contains("UnityEditor.ShaderGraph.FooBarNode") && a.contains("not known")));
    assert_eq!(node(&doc, "Redirect")["id"], "redirect");
    // Group and sticky note.
    assert_eq!(
        doc["editor"]["groups"],
        json!([{"title": "Colours", "nodes": ["color"]}])
    );
    assert_eq!(
        doc["editor"]["notes"],
        json!([{"title": "Read me", "text": "The glow is doubled.", "position": [-100, 50]}])
    );
    // graph check fails only on what the report lists.
    std::fs::write(project.join("Assets/Textures/base.png"), b"").unwrap();
    let errors = penumbra_graph::load(&out).unwrap_err();
    let mut named: Vec<String> = errors.0.iter().filter_map(|e| e.node.clone()).collect();
    named.sort();
    named.dedup();
    assert_eq!(named, ["foo_bar", "glow"], "{errors}");
    let foo_error = errors
        .0
        .iter()
        .find(|e| e.node.as_deref() == Some("foo_bar"))
        .unwrap();
    assert!(
        foo_error
            .message
            .contains("a placeholder `penumbra graph import` left for Unity's `FooBar` node"),
        "{foo_error}"
    );
    assert_eq!(imported.report.status, "unsupported");
    std::fs::remove_dir_all(&project).ok();
}

// ---- bad input ------------------------------------------------------------------------------

fn import_err(project: &Path, file: &str, text: &str) -> String {
    let source = project.join("Assets/Shaders").join(file);
    std::fs::write(&source, text).unwrap();
    let out = project.join("out/bad.graph.json");
    let e = import(
        &source,
        &ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        },
    )
    .unwrap_err();
    assert!(!out.exists());
    assert!(!project.join("out").exists(), "nothing is written");
    e.to_string()
}

#[test]
fn malformed_files_are_refused_naming_the_file_and_place() {
    let project = temp("bad");
    let e = import_err(
        &project,
        "a.shadergraph",
        "{\"format\": 1, \"kind\": \"lit\"}",
    );
    assert!(
        e.contains("a.shadergraph:1:1: not a Unity Shader Graph file"),
        "{e}"
    );
    let e = import_err(&project, "b.shadergraph", "PNG\u{1}\u{2} not json");
    assert!(
        e.contains("b.shadergraph:1:1") && e.contains("not a Unity Shader Graph"),
        "{e}"
    );
    let mut m = Multi::default();
    common(&mut m);
    let full = m.text(true);
    let cut = &full[..full.len() * 2 / 3];
    let e = import_err(&project, "c.shadergraph", cut);
    let line = cut.matches('\n').count() + 1;
    assert!(e.contains(&format!("c.shadergraph:{line}:")), "{e}");
    assert!(e.contains("truncated"), "{e}");
    // Old format: a damaged embedded node.
    let e = import_err(
        &project,
        "d.shadergraph",
        r#"{"m_SerializableNodes": [{"typeInfo": {"fullName": "UnityEditor.ShaderGraph.AddNode"}, "JSONnodeData": "{ oops"}], "m_SerializableEdges": []}"#,
    );
    assert!(e.contains("d.shadergraph:m_SerializableNodes[0]: the embedded JSON of `UnityEditor.ShaderGraph.AddNode` is invalid at its line 1 column 3"), "{e}");
    // A reference to an object that is not in the file.
    let mut m = Multi::default();
    m.nodes.push("0123456789abcdef0123456789abcdef".into());
    let e = import_err(&project, "e.shadergraph", &m.text(true));
    assert!(
        e.contains("GraphData.m_Nodes refers to object `0123456789abcdef0123456789abcdef`"),
        "{e}"
    );
    std::fs::remove_dir_all(&project).ok();
}

fn subgraph_node(m: &mut Multi, guid: &str) -> String {
    let s = m.slot(0, "Vector1MaterialSlot", "Out", false, json!(0.0));
    m.node(
        "SubGraphNode",
        "Inner",
        vec![s],
        json!({"m_SerializedSubGraph": format!("{{\"subGraph\":{{\"fileID\":-5475051401550479605,\"guid\":\"{guid}\",\"type\":3}}}}"), "m_PropertyGuids": [], "m_PropertyIds": []}),
    )
}

#[test]
fn a_guid_without_meta_and_a_sub_graph_that_uses_itself_are_refused() {
    let project = temp("guids");
    let mut m = Multi::default();
    let id = subgraph_node(&mut m, "99999999999999999999999999999999");
    let e = import_err(&project, "g.shadergraph", &m.text(true));
    assert!(e.contains(&format!("g.shadergraph:node `Inner` ({id}): sub graph GUID 99999999999999999999999999999999 has no .meta file")), "{e}");

    // Loop.shadersubgraph contains a SubGraph node that names Loop.shadersubgraph itself.
    let guid = "12121212121212121212121212121212";
    std::fs::write(
        project.join("Assets/Shaders/Loop.shadersubgraph.meta"),
        format!("fileFormatVersion: 2\nguid: {guid}\n"),
    )
    .unwrap();
    let mut inner = Multi::default();
    subgraph_node(&mut inner, guid);
    let s = inner.slot(1, "Vector1MaterialSlot", "Out", true, json!(0.0));
    inner.node("SubGraphOutputNode", "Output", vec![s], json!({}));
    std::fs::write(
        project.join("Assets/Shaders/Loop.shadersubgraph"),
        inner.text(true),
    )
    .unwrap();
    let mut m = Multi::default();
    subgraph_node(&mut m, guid);
    let e = import_err(&project, "h.shadergraph", &m.text(true));
    assert!(e.contains("Loop.shadersubgraph:node `Inner`"), "{e}");
    assert!(e.contains("the sub graph uses itself (Assets/Shaders/Loop.shadersubgraph -> Assets/Shaders/Loop.shadersubgraph)"), "{e}");
    std::fs::remove_dir_all(&project).ok();
}

#[test]
fn outputs_are_written_all_or_nothing_and_existing_files_are_refused() {
    let dir = temp("write");
    let a = dir.join("a.graph.json");
    std::fs::write(&a, "old").unwrap();
    let files = vec![
        penumbra_unity_import::OutputFile {
            path: dir.join("b.subgraph.json"),
            contents: b"b".to_vec(),
        },
        penumbra_unity_import::OutputFile {
            path: a.clone(),
            contents: b"new".to_vec(),
        },
    ];
    let e = write_files(&files, false).unwrap_err().to_string();
    assert!(
        e.contains("a.graph.json: the output exists; pass --force"),
        "{e}"
    );
    assert!(!dir.join("b.subgraph.json").exists());
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
    write_files(&files, true).unwrap();
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
    assert_eq!(
        std::fs::read_to_string(dir.join("b.subgraph.json")).unwrap(),
        "b"
    );
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 10's nodes in a Unity file: Matrix 2x2's rows, a Gradient node's keys (the node's
/// serialized form) and an inline gradient on Sample Gradient's slot (Unity's own Gradient
/// serialization, times as 0-65535), Rounded Polygon and Is NaN, all imported with real
/// settings (nothing approximated) and evaluated.
#[test]
fn matrix2_gradients_rounded_polygon_and_is_nan_import_with_their_settings() {
    let project = temp("issue10");
    let mut m = Multi::default();
    let s = m.slot(0, "Matrix2MaterialSlot", "Out", false, Value::Null);
    let matrix = m.node(
        "Matrix2Node",
        "Matrix 2x2",
        vec![s],
        json!({"m_Row0": {"x": 1.0, "y": 2.0}, "m_Row1": {"x": 3.0, "y": 4.0}}),
    );
    let a = m.slot(0, "DynamicValueMaterialSlot", "A", true, zero4());
    let b = m.slot(
        1,
        "DynamicValueMaterialSlot",
        "B",
        true,
        json!({"e00": 1.0, "e01": -1.0, "e02": 0.0, "e03": 0.0}),
    );
    let o = m.slot(2, "DynamicValueMaterialSlot", "Out", false, zero4());
    let mul = m.node("MultiplyNode", "Multiply", vec![a, b, o], json!({}));
    m.edge(&matrix, 0, &mul, 0);
    let s = m.slot(0, "GradientMaterialSlot", "Out", false, Value::Null);
    let gradient = m.node(
        "GradientNode",
        "Gradient",
        vec![s],
        json!({
            "m_SerializableColorKeys": [{"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0}, {"x": 0.0, "y": 0.0, "z": 1.0, "w": 1.0}],
            "m_SerializableAlphaKeys": [{"x": 1.0, "y": 0.0}, {"x": 0.5, "y": 1.0}],
            "m_SerializableMode": 1
        }),
    );
    let sample = |m: &mut Multi, inline: Value| {
        let slots = vec![
            m.slot(0, "GradientInputMaterialSlot", "Gradient", true, inline),
            m.slot(1, "Vector1MaterialSlot", "Time", true, json!(0.25)),
            m.slot(2, "Vector4MaterialSlot", "Out", false, zero4()),
        ];
        let n = m.node("SampleGradient", "Sample Gradient", slots, json!({}));
        // Version 1 (Shader Graph 10+): linear keys.
        if let Some(o) = m.objects.iter_mut().find(|o| o["m_ObjectId"] == json!(n)) {
            o["m_SGVersion"] = json!(1);
        }
        n
    };
    let connected = sample(&mut m, Value::Null);
    m.edge(&gradient, 0, &connected, 0);
    let inline = sample(
        &mut m,
        json!({"serializedVersion": "2",
               "key0": {"r": 0.0, "g": 1.0, "b": 0.0, "a": 1.0},
               "key1": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0},
               "ctime0": 0, "ctime1": 65535, "atime0": 0, "atime1": 65535,
               "m_Mode": 0, "m_NumColorKeys": 2, "m_NumAlphaKeys": 2}),
    );
    let polygon_slots = vec![
        m.slot(0, "UVMaterialSlot", "UV", true, json!({"x": 0.0, "y": 0.0})),
        m.slot(1, "Vector1MaterialSlot", "Width", true, json!(0.5)),
        m.slot(2, "Vector1MaterialSlot", "Height", true, json!(0.5)),
        m.slot(3, "Vector1MaterialSlot", "Sides", true, json!(6.0)),
        m.slot(4, "Vector1MaterialSlot", "Roundness", true, json!(0.3)),
        m.slot(5, "Vector1MaterialSlot", "Out", false, json!(0.0)),
    ];
    let polygon = m.node(
        "RoundedPolygonNode",
        "Rounded Polygon",
        polygon_slots,
        json!({}),
    );
    let nan_slots = vec![
        m.slot(0, "Vector1MaterialSlot", "In", true, json!(0.0)),
        m.slot(1, "BooleanMaterialSlot", "Out", false, json!(false)),
    ];
    let is_nan = m.node("IsNanNode", "Is NaN", nan_slots, json!({}));
    let height_slots = vec![
        m.slot(0, "Vector1MaterialSlot", "In", true, json!(0.0)),
        m.slot(1, "Vector1MaterialSlot", "Strength", true, json!(0.05)),
        m.slot(2, "Vector3MaterialSlot", "Out", false, zero4()),
    ];
    let height = m.node(
        "NormalFromHeightNode",
        "Normal From Height",
        height_slots,
        json!({"m_OutputSpace": 1}),
    );
    let base = m.block(
        "SurfaceDescription.BaseColor",
        "ColorRGBMaterialSlot",
        json!({"x": 0.5, "y": 0.5, "z": 0.5}),
    );
    m.edge(&connected, 2, &base, 0);
    let _ = (inline, mul, polygon, is_nan, height);
    let source = project.join("Assets/Shaders/Issue10.shadergraph");
    std::fs::write(&source, m.text(true)).unwrap();
    let out = project.join("out/issue10.graph.json");
    let imported = import(
        &source,
        &ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    write_files(&imported.files, false).unwrap();
    assert!(
        imported.report.attention.is_empty(),
        "{:?}",
        imported.report.attention
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(node(&doc, "Matrix2x2")["value"], json!([[1, 2], [3, 4]]));
    assert_eq!(
        node(&doc, "Gradient")["value"],
        json!({"mode": "fixed", "colors": [[1, 0, 0, 0], [0, 0, 1, 1]], "alphas": [[1, 0], [0.5, 1]]})
    );
    node(&doc, "RoundedPolygon");
    node(&doc, "IsNaN");
    let height = node(&doc, "NormalFromHeight");
    assert_eq!(height["space"], "world");
    assert_eq!(height["inputs"], json!({"Strength": 0.05}));
    let graph = penumbra_graph::load(&out).unwrap_or_else(|e| panic!("{e}"));
    let ctx = EvalContext::default();
    let eval = |id: &str| graph.evaluate(id, "Out", &ctx).unwrap().channels();
    // (1 2; 3 4) (1, -1) = (-1, -1).
    assert_eq!(eval("multiply"), [-1.0, -1.0]);
    // Fixed mode at 0.25: past 1% of the segment, so the next key (blue); alpha 0.5.
    assert_eq!(eval("sample_gradient"), [0.0, 0.0, 1.0, 0.5]);
    // The inline gradient, green to black (alpha 1 to 0), blended at 0.25.
    assert_eq!(eval("sample_gradient_2"), [0.0, 0.75, 0.0, 0.75]);
    std::fs::remove_dir_all(&project).ok();
}

/// Triplanar, the parallax nodes, Texel Size (Penumbra's Texture Size) and Calculate Level Of
/// Detail Texture 2D import with their settings; Parallax Mapping's UVs input is
/// a texture-sample UV input (UV connects to it directly: the flips cancel) and its ParallaxUVs
/// a Penumbra-convention UV: a Sample Texture 2D reads it directly, an Add gets 1 - v.
#[test]
fn triplanar_parallax_and_texture_nodes_import_with_their_settings_and_uv_conventions() {
    let project = temp("parallax");
    let mut m = Multi::default();
    let s = m.slot(0, "Vector4MaterialSlot", "Out", false, zero4());
    let uv = m.node("UVNode", "UV", vec![s], json!({"m_OutputChannel": 0}));
    let slots = vec![
        m.slot(
            0,
            "Vector2MaterialSlot",
            "ParallaxUVs",
            false,
            json!({"x": 0.0, "y": 0.0}),
        ),
        m.slot(
            1,
            "Texture2DInputMaterialSlot",
            "Heightmap",
            true,
            Value::Null,
        ),
        m.slot(
            2,
            "SamplerStateMaterialSlot",
            "HeightmapSampler",
            true,
            Value::Null,
        ),
        m.slot(3, "Vector1MaterialSlot", "Amplitude", true, json!(2.5)),
        m.slot(
            4,
            "UVMaterialSlot",
            "UVs",
            true,
            json!({"x": 0.0, "y": 0.0}),
        ),
    ];
    let parallax = m.node(
        "ParallaxMappingNode",
        "Parallax Mapping",
        slots,
        json!({"m_Channel": 3}),
    );
    m.edge(&uv, 0, &parallax, 4);
    let slots = vec![
        m.slot(0, "Vector4MaterialSlot", "RGBA", false, zero4()),
        m.slot(
            1,
            "Texture2DInputMaterialSlot",
            "Texture",
            true,
            Value::Null,
        ),
        m.slot(2, "UVMaterialSlot", "UV", true, json!({"x": 0.0, "y": 0.0})),
        m.slot(3, "SamplerStateMaterialSlot", "Sampler", true, Value::Null),
    ];
    let sample = m.node(
        "SampleTexture2DNode",
        "Sample Texture 2D",
        slots,
        json!({"m_TextureType": 0, "m_MipSamplingMode": 3}),
    );
    m.edge(&parallax, 0, &sample, 2);
    let a = m.slot(0, "DynamicVectorMaterialSlot", "A", true, zero4());
    let b = m.slot(1, "DynamicVectorMaterialSlot", "B", true, zero4());
    let o = m.slot(2, "DynamicVectorMaterialSlot", "Out", false, zero4());
    let add = m.node("AddNode", "Add", vec![a, b, o], json!({}));
    m.edge(&parallax, 0, &add, 0);
    let slots = vec![
        m.slot(0, "Vector4MaterialSlot", "Out", false, zero4()),
        m.slot(
            1,
            "Texture2DInputMaterialSlot",
            "Texture",
            true,
            Value::Null,
        ),
        m.slot(2, "SamplerStateMaterialSlot", "Sampler", true, Value::Null),
        m.slot(
            3,
            "PositionMaterialSlot",
            "Position",
            true,
            json!({"x": 0.0, "y": 0.0, "z": 0.0}),
        ),
        m.slot(
            4,
            "NormalMaterialSlot",
            "Normal",
            true,
            json!({"x": 0.0, "y": 0.0, "z": 0.0}),
        ),
        m.slot(5, "Vector1MaterialSlot", "Tile", true, json!(2.0)),
        m.slot(6, "Vector1MaterialSlot", "Blend", true, json!(4.0)),
    ];
    let triplanar = m.node(
        "TriplanarNode",
        "Triplanar",
        slots,
        json!({"m_TextureType": 1, "m_InputSpace": 0, "m_NormalOutputSpace": 2}),
    );
    let slots = vec![
        m.slot(
            0,
            "Vector1MaterialSlot",
            "PixelDepthOffset",
            false,
            json!(0.0),
        ),
        m.slot(
            1,
            "Vector2MaterialSlot",
            "ParallaxUVs",
            false,
            json!({"x": 0.0, "y": 0.0}),
        ),
        m.slot(
            2,
            "Texture2DInputMaterialSlot",
            "Heightmap",
            true,
            Value::Null,
        ),
        m.slot(
            3,
            "SamplerStateMaterialSlot",
            "HeightmapSampler",
            true,
            Value::Null,
        ),
        m.slot(5, "Vector1MaterialSlot", "Steps", true, json!(12.0)),
        m.slot(
            6,
            "UVMaterialSlot",
            "UVs",
            true,
            json!({"x": 0.0, "y": 0.0}),
        ),
    ];
    let pom = m.node(
        "ParallaxOcclusionMappingNode",
        "Parallax Occlusion Mapping",
        slots,
        json!({"m_Channel": 2}),
    );
    let base = m.block(
        "SurfaceDescription.BaseColor",
        "ColorRGBMaterialSlot",
        json!({"x": 0.5, "y": 0.5, "z": 0.5}),
    );
    m.edge(&sample, 0, &base, 0);
    let slots = vec![
        m.slot(0, "Vector1MaterialSlot", "Width", false, json!(0.0)),
        m.slot(2, "Vector1MaterialSlot", "Height", false, json!(0.0)),
        m.slot(3, "Vector1MaterialSlot", "TexelWidth", false, json!(0.0)),
        m.slot(4, "Vector1MaterialSlot", "TexelHeight", false, json!(0.0)),
        m.slot(
            1,
            "Texture2DInputMaterialSlot",
            "Texture",
            true,
            Value::Null,
        ),
    ];
    let size = m.node("TexelSizeNode", "Texel Size", slots, json!({}));
    let slots = vec![
        m.slot(3, "Vector1MaterialSlot", "LOD", false, json!(0.0)),
        m.slot(
            0,
            "Texture2DInputMaterialSlot",
            "Texture",
            true,
            Value::Null,
        ),
        m.slot(1, "UVMaterialSlot", "UV", true, json!({"x": 0.0, "y": 0.0})),
        m.slot(2, "SamplerStateMaterialSlot", "Sampler", true, Value::Null),
    ];
    let lod = m.node(
        "CalculateLevelOfDetailTexture2DNode",
        "Calculate Level Of Detail Texture 2D",
        slots,
        json!({"m_Clamp": false}),
    );
    let _ = (add, triplanar, pom, size, lod);
    let source = project.join("Assets/Shaders/Parallax.shadergraph");
    std::fs::write(&source, m.text(true)).unwrap();
    let out = project.join("out/parallax.graph.json");
    let imported = import(
        &source,
        &ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    write_files(&imported.files, false).unwrap();
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let p = node(&doc, "ParallaxMapping");
    assert_eq!(p["channel"], "Alpha");
    assert_eq!(p["inputs"]["Amplitude"].as_f64(), Some(2.5));
    let pid = p["id"].as_str().unwrap();
    let uv_id = node(&doc, "UV")["id"].as_str().unwrap();
    assert_eq!(
        edge_into(&doc, &format!("{pid}.UVs")),
        format!("{uv_id}.Out")
    );
    let sid = node(&doc, "SampleTexture2D")["id"].as_str().unwrap();
    assert_eq!(node(&doc, "SampleTexture2D")["mip_sampling_mode"], "Bias");
    assert_eq!(
        edge_into(&doc, &format!("{sid}.UV")),
        format!("{pid}.ParallaxUVs")
    );
    // The Add reads Unity's convention: ParallaxUVs through the 1 - v flip.
    let add_in = edge_into(&doc, "add.A");
    assert!(add_in.contains("flip"), "Add.A comes from {add_in}");
    let t = node(&doc, "Triplanar");
    assert_eq!(
        (
            &t["texture_type"],
            &t["input_space"],
            &t["normal_output_space"]
        ),
        (&json!("normal"), &json!("object"), &json!("world"))
    );
    assert_eq!(t["inputs"]["Tile"].as_f64(), Some(2.0));
    let pom = node(&doc, "ParallaxOcclusionMapping");
    assert_eq!(pom["channel"], "Blue");
    assert_eq!(pom["inputs"]["Steps"].as_f64(), Some(12.0));
    node(&doc, "TextureSize");
    assert_eq!(
        node(&doc, "CalculateLevelOfDetailTexture2D")["clamp"],
        json!(false)
    );
    penumbra_graph::load(&out).unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&project).ok();
}
