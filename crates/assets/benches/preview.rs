//! Node previews in a warm `Renderer` at 128² (issue 8's preview targets), on the cel graph:
//! - a node's constant set: the value written into the preview's uniform block, the preview
//!   drawn and read back (no shader, no pipeline);
//! - the node's shader changed: a pass source never seen before (composition, a new module and
//!   pipeline, the driver's compile on first draw), drawn and read back.
//!
//! Run: `cargo bench -p penumbra-assets --bench preview` (docs/benchmarks.md has the figures).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use penumbra_render::{GpuContext, OutputKind, PreviewMesh, Renderer};
use penumbra_shader::{MaterialValue, PropertyKind};

const SIZE: u32 = 128;

fn previews(c: &mut Criterion) {
    // A fresh variant cache: the new-shader case must compose, as an edit in the editor does.
    let cache = std::env::temp_dir().join(format!("penumbra-preview-bench-{}", std::process::id()));
    penumbra_shader::cache::set_process_default(penumbra_shader::CacheMode::Dir(cache.clone()));
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let graph = penumbra_graph::load(&repo.join("examples/graphs/cel/cel.graph.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    // Of the nodes with a float constant of their own (a Fresnel power, a multiplier: the
    // values an artist drags in the editor), the one whose preview shader is largest: the
    // deepest chain of nodes, so the slowest preview of the graph to draw and to compile.
    let (preview, reference) = graph
        .nodes
        .iter()
        .filter(|n| !n.output_types.is_empty())
        .filter_map(|n| {
            let options = penumbra_graph::PreviewOptions {
                node: &n.id,
                port: None,
                keep_alpha: false,
            };
            let preview = penumbra_graph::compile_preview_uniforms(&graph, options).ok()?;
            let reference = preview.constants.constants.iter().find_map(|c| {
                let property = preview.compiled.asset.property(&c.reference)?;
                matches!(property.kind, PropertyKind::Float { .. })
                    .then(|| c.reference.clone())
                    .filter(|_| c.node == n.id)
            })?;
            let size: usize = preview
                .compiled
                .asset
                .passes
                .iter()
                .map(|p| p.source.len())
                .sum();
            Some((size, n.id.clone(), n.type_name.clone(), preview, reference))
        })
        .max_by_key(|(size, ..)| *size)
        .map(|(size, id, type_name, preview, reference)| {
            eprintln!(
                "previewed node: {id} ({type_name}), constant {reference}, {size} bytes of WGSL"
            );
            (preview, reference)
        })
        .expect("the cel graph has a node with a float constant");
    let shader = penumbra_assets::loaded_graph(preview.compiled.clone());
    let mut renderer = Renderer::new(GpuContext::new().unwrap_or_else(|e| panic!("{e}")));
    renderer
        .preview(&shader, &[], PreviewMesh::Sphere, SIZE, OutputKind::Png)
        .unwrap();

    let mut value = 0.0f32;
    c.bench_function("preview 128: set a constant, draw, read back", |b| {
        b.iter(|| {
            value += 0.001;
            let values = [(reference.clone(), MaterialValue::Float(1.0 + value))];
            renderer
                .preview(&shader, &values, PreviewMesh::Sphere, SIZE, OutputKind::Png)
                .unwrap()
        })
    });
    let pipelines = renderer.counters().pipelines_created;

    let mut edit = 0usize;
    c.bench_function("preview 128: new shader, draw, read back", |b| {
        b.iter(|| {
            edit += 1;
            let mut compiled = preview.compiled.clone();
            for pass in &mut compiled.asset.passes {
                pass.source.push_str(&format!("\n// edit {edit}\n"));
            }
            let changed = penumbra_assets::loaded_graph(compiled);
            renderer
                .preview(&changed, &[], PreviewMesh::Sphere, SIZE, OutputKind::Png)
                .unwrap()
        })
    });
    assert!(
        renderer.counters().pipelines_created >= pipelines + edit,
        "every changed shader built its pipeline"
    );
    let _ = std::fs::remove_dir_all(cache);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = previews
}
criterion_main!(benches);
