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
