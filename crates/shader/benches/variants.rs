//! Variant compilation cost: composing a pass with the shader library (naga_oil) and validating
//! it (naga), per variant of the built-in `lit` (my_lit) shader.
//! Run: `cargo bench -p penumbra-shader --bench variants`. Figures: docs/benchmarks.md.

use criterion::{criterion_group, criterion_main, Criterion};
use penumbra_shader::{LightMode, ShaderAsset, ShaderCompiler, VariantKey};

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

    c.bench_function("compiler setup (library modules)", |b| {
        b.iter(|| ShaderCompiler::new().unwrap())
    });

    let mut compiler = ShaderCompiler::new().unwrap();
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
