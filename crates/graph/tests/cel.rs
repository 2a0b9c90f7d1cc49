//! The seed's cel shader: it checks, has 12 ForwardLit variants, every variant validates, and
//! every node previews.

use std::path::{Path, PathBuf};

use penumbra_graph::{ErrorKind, GraphKind};
use penumbra_shader::{LightMode, ShaderCompiler, VariantKey};

fn cel_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json")
}

#[test]
fn cel_graph_checks_and_every_variant_validates() {
    let compiled = match penumbra_graph::compile_file(&cel_path()) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(compiled.graph.doc.kind, GraphKind::Lit);
    let mut compiler = test_compiler();
    let report = match penumbra_graph::check(&compiled, &mut compiler) {
        Ok(r) => r,
        Err(e) => {
            for p in &compiled.asset.passes {
                eprintln!("==== {}\n{}", p.name, p.source);
            }
            panic!("{e}")
        }
    };
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    let forward = compiled.asset.pass(LightMode::ForwardLit).unwrap();
    let variants = forward.declared_variants();
    // Shadows (3 x 2), the cluster loop, additional-light shadows, SSAO, FRESNEL_ON.
    assert_eq!(variants.len(), 96, "{variants:?}");
    assert!(variants.contains(&VariantKey::new([
        "FRESNEL_ON",
        "_MAIN_LIGHT_SHADOWS_CASCADE",
        "_SHADOWS_SOFT"
    ])));
    assert_eq!(
        report.passes,
        vec![
            ("ForwardLit".to_string(), 96),
            ("ShadowCaster".to_string(), 1),
            ("DepthNormals".to_string(), 1)
        ]
    );
    assert_eq!(compiled.default_keywords, vec!["FRESNEL_ON".to_string()]);
    let caster = compiled.asset.pass(LightMode::ShadowCaster).unwrap();
    assert_eq!(caster.fragment_entry, None);
    assert!(caster.state.color_mask.is_none());
}

#[test]
fn every_cel_node_previews() {
    let graph = penumbra_graph::load(&cel_path()).unwrap_or_else(|e| panic!("{e}"));
    let mut compiler = test_compiler();
    for node in &graph.nodes {
        let preview = penumbra_graph::compile_preview(&graph, &node.id)
            .unwrap_or_else(|e| panic!("preview of `{}`: {e}", node.id));
        let pass = &preview.asset.passes[0];
        assert_eq!(pass.light_mode, LightMode::Unlit);
        assert!(pass
            .keywords
            .defines
            .contains(&"SHADERGRAPH_PREVIEW".to_string()));
        for key in pass.declared_variants() {
            compiler
                .compile(&preview.asset, pass, &key, &[])
                .unwrap_or_else(|e| {
                    panic!("preview of `{}` [{key}]: {e}\n{}", node.id, pass.source)
                });
        }
    }
    let _ = ErrorKind::Io;
}

/// A shader compiler whose variant cache is a folder under target/tmp (tests never write to
/// the user's cache).
fn test_compiler() -> ShaderCompiler {
    penumbra_shader::ShaderCompiler::with_cache(penumbra_shader::CacheMode::Dir(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("variant-cache"),
    ))
}
