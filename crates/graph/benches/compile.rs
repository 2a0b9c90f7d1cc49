//! The cost of compiling a graph to WGSL against the cost of naga validating the result
//! (target: graph compilation under a fifth of validation). Uses the shipped cel graph.
//! Run: `cargo bench -p penumbra-graph --bench compile`. Figures: docs/benchmarks.md.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use penumbra_shader::{LightMode, ShaderCompiler, VariantKey};

fn compile(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json");
    let graph = penumbra_graph::load(&path).expect("cel graph loads");
    let compiled = penumbra_graph::compile(&graph).expect("cel graph compiles");
    let pass = compiled
        .asset
        .pass(LightMode::ForwardLit)
        .expect("ForwardLit")
        .clone();
    let key = VariantKey::new(["FRESNEL_ON", "_MAIN_LIGHT_SHADOWS_CASCADE", "_SHADOWS_SOFT"]);
    // No disk cache: this measures composition (benches/variant_cache.rs measures the cache).
    let mut compiler = ShaderCompiler::with_cache(penumbra_shader::CacheMode::Disabled);
    let variant = compiler
        .compile(&compiled.asset, &pass, &key, &[])
        .expect("variant compiles");
    // The result of one compile is every pass; validate one variant of each.
    let caster = compiled
        .asset
        .pass(LightMode::ShadowCaster)
        .expect("ShadowCaster")
        .clone();
    let caster_variant = compiler
        .compile(&compiled.asset, &caster, &VariantKey::default(), &[])
        .expect("caster compiles");

    c.bench_function("graph -> WGSL (cel, all passes)", |b| {
        b.iter(|| penumbra_graph::compile(&graph).unwrap())
    });
    let validate = |module: &naga::Module| {
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(module)
        .unwrap()
    };
    c.bench_function("naga validate (cel ForwardLit variant)", |b| {
        b.iter(|| validate(&variant.module))
    });
    c.bench_function("naga validate (cel, one variant of each pass)", |b| {
        b.iter(|| (validate(&variant.module), validate(&caster_variant.module)))
    });
    c.bench_function("compose + validate (cel ForwardLit variant)", |b| {
        b.iter(|| compiler.compile(&compiled.asset, &pass, &key, &[]).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = compile
}
criterion_main!(benches);
