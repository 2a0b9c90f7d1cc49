//! The disk cache of composed variants on the demo scene's variants: what a new process pays
//! to compose them with no cache, with an empty cache (compose and write), and with a warm one
//! (load only; the library composer is never built). Each iteration is a new compiler, as a
//! new `penumbra render` would be.
//!
//! The demo's variants (`penumbra shader variants lit|cel --scene examples/scenes/demo.scene.toml`):
//! `lit` ForwardLit with `_MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT` and its ShadowCaster; the
//! cel graph's ForwardLit with and without `FRESNEL_ON` and its ShadowCaster; all with the
//! pipeline define `SOFT_SHADOW_QUALITY_MEDIUM` (the scene's medium filter).
//! Run: `cargo bench -p penumbra-graph --bench variant_cache`. Figures: docs/benchmarks.md.

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use penumbra_shader::{CacheMode, PassDesc, ShaderAsset, ShaderCompiler, VariantKey};

fn demo_variants() -> Vec<(ShaderAsset, PassDesc, VariantKey)> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json");
    let cel = penumbra_graph::compile_file(&path)
        .expect("cel graph compiles")
        .asset;
    let lit = ShaderAsset::builtin("lit").expect("built-in lit");
    let pipeline = ["_MAIN_LIGHT_SHADOWS_CASCADE", "_SHADOWS_SOFT"];
    let mut out = Vec::new();
    // (shader, material keyword sets used by the demo's materials)
    for (asset, materials) in [(lit, vec![vec![]]), (cel, vec![vec!["FRESNEL_ON"], vec![]])] {
        for pass in &asset.passes {
            let mut keys: Vec<VariantKey> = Vec::new();
            for material in &materials {
                let enabled = pipeline
                    .iter()
                    .chain(material.iter())
                    .map(|k| k.to_string())
                    .collect();
                let key = pass.select_variant(&enabled);
                if !keys.contains(&key) {
                    keys.push(key);
                }
            }
            for key in keys {
                out.push((asset.clone(), pass.clone(), key));
            }
        }
    }
    out
}

fn compile_all(compiler: &mut ShaderCompiler, variants: &[(ShaderAsset, PassDesc, VariantKey)]) {
    for (asset, pass, key) in variants {
        compiler
            .compile(asset, pass, key, &["SOFT_SHADOW_QUALITY_MEDIUM"])
            .expect("demo variant compiles");
    }
}

fn cache(c: &mut Criterion) {
    let variants = demo_variants();
    assert_eq!(
        variants.len(),
        5,
        "the demo's variant list changed: update the docs too"
    );
    let root: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-variant-cache");
    let _ = std::fs::remove_dir_all(&root);

    c.bench_function("demo variants, no cache (library setup + compose)", |b| {
        b.iter(|| {
            compile_all(
                &mut ShaderCompiler::with_cache(CacheMode::Disabled),
                &variants,
            )
        })
    });
    c.bench_function(
        "demo variants, cold cache (library setup + compose + write)",
        |b| {
            b.iter(|| {
                let _ = std::fs::remove_dir_all(&root);
                compile_all(
                    &mut ShaderCompiler::with_cache(CacheMode::Dir(root.clone())),
                    &variants,
                )
            })
        },
    );
    compile_all(
        &mut ShaderCompiler::with_cache(CacheMode::Dir(root.clone())),
        &variants,
    );
    c.bench_function("demo variants, warm cache (load)", |b| {
        b.iter(|| {
            let mut compiler = ShaderCompiler::with_cache(CacheMode::Dir(root.clone()));
            compile_all(&mut compiler, &variants);
            assert!(!compiler.library_loaded());
            compiler
        })
    });
    // The alternative encoding: the composed module as WGSL text, parsed and validated again.
    let mut compiler = ShaderCompiler::with_cache(CacheMode::Disabled);
    let texts: Vec<String> = variants
        .iter()
        .map(|(asset, pass, key)| {
            let v = compiler
                .compile(asset, pass, key, &["SOFT_SHADOW_QUALITY_MEDIUM"])
                .unwrap();
            naga::back::wgsl::write_string(
                &v.module,
                &v.info,
                naga::back::wgsl::WriterFlags::empty(),
            )
            .unwrap()
        })
        .collect();
    c.bench_function("demo variants as WGSL text: parse + validate", |b| {
        b.iter(|| {
            for text in &texts {
                let module = naga::front::wgsl::parse_str(text).unwrap();
                naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    penumbra_shader::compile::capabilities(),
                )
                .validate(&module)
                .unwrap();
            }
        })
    });
    let _ = std::fs::remove_dir_all(&root);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = cache
}
criterion_main!(benches);
