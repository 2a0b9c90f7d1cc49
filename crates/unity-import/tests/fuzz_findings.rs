//! Regressions for what the `unity` fuzz target found (docs/reliability.md, "Findings"). Each
//! input is a Unity fixture with the one edit the fuzzer's input made to it, so the test data
//! is the fixture plus that edit.

use std::path::{Path, PathBuf};

use penumbra_unity_import::{import, ImportOptions};

fn fixture(rel: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/unity-graphs")
        .join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A one-file Unity project holding `text` as `Assets/NAME`.
fn project(test: &str, name: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir =
        std::env::temp_dir().join(format!("penumbra-unity-fuzz-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("Assets")).unwrap();
    let graph = dir.join("Assets").join(name);
    std::fs::write(&graph, text).unwrap();
    (dir, graph)
}

const TEXTURE_GRADIENT: &str =
    "shader-graph-basics-2022-3/Assets/Shaders/Video/TextureGradient.shadergraph";
/// The Sample Texture 2D node's Texture slot in TextureGradient.
const TEXTURE_SLOT: &str = r#""m_ObjectId": "108317463e0849d385eb9a1e19266eae",
    "m_Id": 1,
    "m_DisplayName": "Texture",
    "m_SlotType": 0,"#;

#[test]
fn a_slot_without_a_slot_type_is_refused_naming_it() {
    // Fuzzer input: TextureGradient with the Texture slot's `m_SlotType` gone. It was read as an
    // output, the property's edge into it was dropped, and the imported graph failed
    // `graph check` with "SampleTexture2D needs this input connected", which the report did
    // not explain.
    let text = fixture(TEXTURE_GRADIENT);
    assert!(text.contains(TEXTURE_SLOT));
    let damaged = text.replace(
        TEXTURE_SLOT,
        &TEXTURE_SLOT.replace("\n    \"m_SlotType\": 0,", ""),
    );
    let (dir, graph) = project("slot-type", "t.shadergraph", &damaged);
    let options = ImportOptions {
        out: Some(dir.join("out/t.graph.json")),
        ..ImportOptions::default()
    };
    let e = import(&graph, &options).unwrap_err().to_string();
    assert!(
        e.contains("t.shadergraph")
            && e.contains("Texture2DInputMaterialSlot")
            && e.contains("m_Id 1")
            && e.contains("no `m_SlotType`"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_edge_from_a_slot_the_node_lacks_leaves_the_input_its_value() {
    // The same family: an edge whose source slot does not exist used to count as connecting
    // its input, so the input got neither the edge nor its own value (a texture slot's
    // texture). Now the edge is dropped with a warning and the input keeps its value.
    let text = fixture(TEXTURE_GRADIENT);
    // The edge from the Gradient Texture property (slot 0) into the Texture slot.
    let edge = r#""m_Id": "e99a872a57d54e6aa868062b2429d193"
                },
                "m_SlotId": 0"#;
    assert!(text.contains(edge));
    let damaged = text.replace(edge, &edge.replace("\"m_SlotId\": 0", "\"m_SlotId\": 7"));
    let (dir, graph) = project("edge-slot", "t.shadergraph", &damaged);
    let out = dir.join("out/t.graph.json");
    let options = ImportOptions {
        out: Some(out.clone()),
        ..ImportOptions::default()
    };
    let imported = import(&graph, &options).unwrap();
    let warnings: Vec<&String> = imported
        .report
        .graphs
        .iter()
        .flat_map(|g| &g.warnings)
        .collect();
    assert!(
        warnings.iter().any(
            |w| w.contains("slot 7 of node e99a872a57d54e6aa868062b2429d193")
                && w.contains("dropped")
        ),
        "{warnings:?}"
    );
    penumbra_unity_import::write_files(&imported.files, false).unwrap();
    if let Err(errors) = penumbra_graph::load(&out) {
        let text = std::fs::read_to_string(&out).unwrap_or_default();
        panic!("the imported graph does not resolve: {errors}\n{text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_colour_above_one_that_is_not_hdr_is_clamped_with_a_note() {
    // Fuzzer input (unity run 3): a Default-mode (not HDR) colour property whose value had a
    // component above 1; the imported property failed `graph check` ("has components above 1
    // but is not HDR"). Here ColorExample's Base Color with r = 2.
    let text = fixture("shader-graph-basics-2022-3/Assets/Shaders/ColorExample.shadergraph");
    let value = "\"m_Value\": {\n        \"r\": 0.0,";
    assert!(text.contains(value));
    let damaged = text.replace(value, "\"m_Value\": {\n        \"r\": 2.0,");
    let (dir, graph) = project("colour", "c.shadergraph", &damaged);
    let out = dir.join("out/c.graph.json");
    let options = ImportOptions {
        out: Some(out.clone()),
        ..ImportOptions::default()
    };
    let imported = import(&graph, &options).unwrap();
    let property = imported.report.graphs[0]
        .properties
        .iter()
        .find(|p| p.reference == "_Base_Color")
        .expect("the Base Color property");
    assert_eq!(
        property.outcome,
        penumbra_unity_import::Outcome::Approximated
    );
    assert!(
        property.notes.iter().any(|n| n.contains("clamped to 1")),
        "{:?}",
        property.notes
    );
    penumbra_unity_import::write_files(&imported.files, false).unwrap();
    if let Err(errors) = penumbra_graph::load(&out) {
        let text = std::fs::read_to_string(&out).unwrap_or_default();
        panic!("the imported graph does not resolve: {errors}\n{text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A fuzzer input from `tests/data/fuzz/` (the `unity` target's format: the main graph, then
/// `---- file: NAME` sections with the Unity project's other files), written out as the
/// target writes it: the graph as `Assets/fuzz.shadergraph`. Returns the project folder, the
/// graph and the options `penumbra import unity` would use on it.
fn fuzz_input(test: &str, name: &str) -> (PathBuf, PathBuf, ImportOptions) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut parts = text.split("\n---- file: ");
    let main = parts.next().unwrap();
    let (dir, graph) = project(test, "fuzz.shadergraph", main);
    for part in parts {
        let (file, body) = part.split_once('\n').unwrap_or((part, ""));
        let file = dir.join(file.trim());
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(file, body).unwrap();
    }
    let options = ImportOptions {
        out: Some(dir.join("out/fuzz.graph.json")),
        unity_project: Some(dir.clone()),
        map_known_functions: true,
        ..ImportOptions::default()
    };
    (dir, graph, options)
}

/// The import's warnings, over all its graphs.
fn warnings(imported: &penumbra_unity_import::Import) -> Vec<String> {
    imported
        .report
        .graphs
        .iter()
        .flat_map(|g| g.warnings.iter().cloned())
        .collect()
}

/// Writes the import and checks that the graph resolves and compiles.
fn assert_resolves(imported: &penumbra_unity_import::Import, out: &Path) {
    penumbra_unity_import::write_files(&imported.files, false).unwrap();
    if let Err(errors) = penumbra_graph::load(out) {
        let text = std::fs::read_to_string(out).unwrap_or_default();
        panic!("the imported graph does not resolve: {errors}\n{text}");
    }
}

#[test]
fn two_slots_with_one_id_are_refused_naming_the_node() {
    // Finding 7 (unity run 3): TextureNormals with its Sample Texture 2D's UV slot renumbered
    // `m_Id` 1, the Texture slot's id. The property's edge into slot 1 reached the UV input
    // (the slot read last), and the importer's UV flip failed `graph check` with "Multiply
    // takes floats, vectors or matrices, but this source is a texture2d", naming a node the
    // user never made.
    let (dir, graph, options) = fuzz_input("slot-ids", "texture_into_uv_slot");
    let e = import(&graph, &options).unwrap_err().to_string();
    assert!(
        e.contains("fuzz.shadergraph")
            && e.contains("node `Sample Texture 2D` (SampleTexture2DNode)")
            && e.contains("two slots with `m_Id` 1: `Texture` and `UV`")
            && e.contains("save it again in Unity"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_edge_unity_cannot_make_is_dropped_with_a_warning() {
    // The edge of finding 7 made directly: TextureGradient's texture property edge moved from
    // the Sample Texture 2D's Texture slot (1) to its UV slot (2). Unity's editor cannot
    // connect a texture to a UV input; the edge is dropped, naming the input, and the Texture
    // input keeps its own texture, so the graph imports and compiles.
    let text = fixture(TEXTURE_GRADIENT);
    let edge = r#""m_Id": "21923980dffb4182a695b3bf4afab37a"
                },
                "m_SlotId": 1"#;
    assert!(text.contains(edge));
    let damaged = text.replace(edge, &edge.replace("\"m_SlotId\": 1", "\"m_SlotId\": 2"));
    let (dir, graph) = project("edge-type", "t.shadergraph", &damaged);
    let out = dir.join("out/t.graph.json");
    let options = ImportOptions {
        out: Some(out.clone()),
        ..ImportOptions::default()
    };
    let imported = import(&graph, &options).unwrap();
    let warnings = warnings(&imported);
    assert!(
        warnings.iter().any(|w| w.contains(
            "an edge from a Texture2DMaterialSlot output into input `UV` (slot 2) of node `Sample Texture 2D` (21923980dffb4182a695b3bf4afab37a), a UVMaterialSlot slot, which Unity does not connect; dropped"
        )),
        "{warnings:?}"
    );
    assert_resolves(&imported, &out);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_node_without_its_texture_slot_is_refused_naming_it() {
    // Finding 8 (unity run 3): AlphaClipExample with a Sample Texture 2D's `m_Slots` key
    // misspelt, so the node has no slots (their objects are skipped as unused). It imported
    // without its Texture input and failed `graph check` with "`SampleTexture2D` needs this
    // input connected", which the report did not explain.
    let (dir, graph, options) = fuzz_input("no-slots", "node_without_its_slots");
    let e = import(&graph, &options).unwrap_err().to_string();
    assert!(
        e.contains("fuzz.shadergraph:node `Sample Texture 2D` (")
            && e.contains("SampleTexture2DNode has no `Texture` input slot")
            && e.contains("save the file again in Unity"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_second_edge_into_one_input_is_dropped_with_a_warning() {
    // Finding 9 (unity run 5): CustomTerrain with an edge's output slot changed, so two edges
    // went into one Multiply input. Both were written and the graph failed `graph check` with
    // "input `multiply_4.B` has more than one edge". Unity reads an input's first edge; so
    // does the importer now, warning about the other.
    let (dir, graph, options) = fuzz_input("two-edges", "two_edges_into_one_input");
    let out = options.out.clone().unwrap();
    let imported = import(&graph, &options).unwrap();
    let warnings = warnings(&imported);
    let second: Vec<&String> = warnings
        .iter()
        .filter(|w| w.contains("has a second edge"))
        .collect();
    assert!(
        second.len() == 1
            && second[0].contains("of node `Multiply` (")
            && second[0].contains("Unity keeps one edge per input, so the first"),
        "{warnings:?}"
    );
    assert_resolves(&imported, &out);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_texture_slot_of_another_kind_is_refused_naming_it() {
    // Finding 10 (unity run 6): AlphaClipExample with the Sample Texture 2D's Texture slot
    // turned into a Texture3DInputMaterialSlot. The property's edge into it was dropped (Unity
    // connects no 2D texture to a 3D slot), the slot's value is no 2D texture, and the graph
    // failed `graph check` with "`SampleTexture2D` needs this input connected", which the
    // report did not explain.
    let (dir, graph, options) = fuzz_input("texture-slot-kind", "texture_slot_of_another_kind");
    let e = import(&graph, &options).unwrap_err().to_string();
    assert!(
        e.contains("fuzz.shadergraph:node `Sample Texture 2D` (")
            && e.contains(
                "SampleTexture2DNode's `Texture` input slot is a Texture3DInputMaterialSlot, where Unity writes a Texture2DInputMaterialSlot"
            )
            && e.contains("save it again in Unity"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
