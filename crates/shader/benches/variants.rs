//! Variant compilation cost: composing a pass with the shader library (naga_oil) and validating
//! it (naga), per variant of the built-in `lit` (my_lit) shader.
//! Run: `cargo bench -p penumbra-shader --bench variants`. Figures: docs/benchmarks.md.

use criterion::{criterion_group, criterion_main, Criterion};
use penumbra_shader::{CacheMode, LightMode, ShaderAsset, ShaderCompiler, VariantKey};

fn variants(c: &mut Criterion) {
    let asset = ShaderAsset::builtin("lit").expect("built-in lit shader");
    let forward = asset
        .pass(LightMode::ForwardLit)
        .expect("ForwardLit pass")
        .clone();
    let caster = asset
        .pass(LightMode::ShadowCaster)
        .expect("ShadowCaster pass")
        .clone();

    // No disk cache: these figures are the composition itself (benches/variant_cache.rs
    // measures the cache).
    c.bench_function("compiler setup (library modules)", |b| {
        b.iter(|| {
            let mut compiler = ShaderCompiler::with_cache(CacheMode::Disabled);
            compiler.load_library().unwrap();
            compiler
        })
    });

    let mut compiler = ShaderCompiler::with_cache(CacheMode::Disabled);
    let none = VariantKey::new(Vec::<String>::new());
    let cascade_soft = VariantKey::new(["_MAIN_LIGHT_SHADOWS_CASCADE", "_SHADOWS_SOFT"]);
    c.bench_function("ForwardLit variant, no keywords", |b| {
        b.iter(|| compiler.compile(&asset, &forward, &none, &[]).unwrap())
    });
    c.bench_function("ForwardLit variant, cascades + soft", |b| {
        b.iter(|| {
            compiler
                .compile(&asset, &forward, &cascade_soft, &[])
                .unwrap()
        })
    });
    c.bench_function("ShadowCaster variant", |b| {
        b.iter(|| compiler.compile(&asset, &caster, &none, &[]).unwrap())
    });
    c.bench_function("all 7 declared variants", |b| {
        b.iter(|| {
            for pass in [&forward, &caster] {
                for key in pass.declared_variants() {
                    compiler.compile(&asset, pass, &key, &[]).unwrap();
                }
            }
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = variants
}
criterion_main!(benches);
