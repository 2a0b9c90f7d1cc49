//! Property test: random well-typed graphs built from the node library (random node types,
//! random vector widths, edges between float/vector ports, constants including zero, negative,
//! huge, tiny and subnormal values) compile to WGSL that naga_oil composes and naga validates,
//! for the shader and for the preview of every node.
//!
//! Any float or vector output may feed any float or vector input (Shader Graph's promotion and
//! truncation rules), so every generated graph is well typed; a compile error is a failure, as
//! is a variant naga rejects. A failing case found later becomes an explicit test in this file,
//! with the graph proptest prints.

use std::collections::HashMap;
use std::path::PathBuf;

use penumbra_graph::test_support::{numeric_nodes, random_graph, PoolNode, Source};
use penumbra_graph::Value;
use penumbra_shader::ShaderCompiler;
use proptest::prelude::*;

/// A constant worth trying: the edges of f32 as well as ordinary values.
fn scalar() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -10.0f32..10.0,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => Just(1.0f32),
        1 => Just(-1.0f32),
        1 => Just(1e30f32),
        1 => Just(-1e30f32),
        1 => Just(f32::MAX),
        1 => Just(f32::MIN),
        1 => Just(1e-30f32),
        1 => Just(f32::MIN_POSITIVE),
        1 => Just(1e-45f32),
        1 => -1e6f32..1e6,
    ]
}

fn constant() -> impl Strategy<Value = Value> {
    (1usize..=4, prop::collection::vec(scalar(), 4)).prop_map(|(width, v)| match width {
        1 => Value::Float(v[0]),
        2 => Value::Vector2([v[0], v[1]]),
        3 => Value::Vector3([v[0], v[1], v[2]]),
        _ => Value::Vector4([v[0], v[1], v[2], v[3]]),
    })
}

fn source() -> impl Strategy<Value = Source> {
    prop_oneof![
        1 => Just(Source::Default),
        2 => constant().prop_map(Source::Constant),
        3 => (any::<usize>(), any::<usize>()).prop_map(|(n, o)| Source::Edge(n, o)),
    ]
}

/// (node type index, sources for up to 4 inputs) per node.
fn graph_shape() -> impl Strategy<Value = Vec<(usize, Vec<Source>)>> {
    prop::collection::vec((any::<usize>(), prop::collection::vec(source(), 4)), 1..8)
}

/// Compiles the graph and every node's preview, and validates every variant; `Err` says what
/// failed, with the generated WGSL.
fn check(text: &str, compiler: &mut ShaderCompiler) -> Result<usize, String> {
    let files: HashMap<PathBuf, String> = HashMap::new();
    let graph = penumbra_graph::parse(text, "prop.graph.json".as_ref(), &files)
        .map_err(|e| format!("does not resolve: {e}"))?;
    let mut assets =
        vec![penumbra_graph::compile(&graph).map_err(|e| format!("does not compile: {e}"))?];
    for node in &graph.nodes {
        assets.push(
            penumbra_graph::compile_preview(&graph, &node.id)
                .map_err(|e| format!("preview of {} does not compile: {e}", node.id))?,
        );
    }
    let mut variants = 0;
    for compiled in &assets {
        for pass in &compiled.asset.passes {
            for key in pass.declared_variants() {
                compiler
                    .compile(&compiled.asset, pass, &key, &[])
                    .map_err(|e| {
                        format!("{} [{key}]: {e}\n{}", compiled.asset.name, pass.source)
                    })?;
                variants += 1;
            }
        }
    }
    Ok(variants)
}

proptest! {
    // 300 graphs of up to 8 nodes: under 10 s on one core in the test profile.
    // Failing cases become explicit tests in this file rather than a regressions file.
    #![proptest_config(ProptestConfig {
        cases: 300,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_graphs_compile_to_valid_wgsl(shape in graph_shape()) {
        thread_local! {
            static POOL: Vec<PoolNode> = numeric_nodes();
        }
        let text = POOL.with(|pool| random_graph(pool, &shape, false));
        thread_local! {
            static COMPILER: std::cell::RefCell<ShaderCompiler> =
                std::cell::RefCell::new(ShaderCompiler::new().expect("the shader library compiles"));
        }
        let result = COMPILER.with(|c| check(&text, &mut c.borrow_mut()));
        prop_assert!(result.is_ok(), "{}\n---- graph ----\n{text}", result.unwrap_err());
    }
}
