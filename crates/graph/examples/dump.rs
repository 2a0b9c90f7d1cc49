//! Prints the generated WGSL of a graph's passes, or of one node's preview:
//! `cargo run -p penumbra-graph --example dump -- GRAPH [NODE]`.
fn main() {
    let path = std::env::args().nth(1).expect("usage: dump GRAPH [NODE]");
    let graph = penumbra_graph::load(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let compiled = match std::env::args().nth(2) {
        Some(node) => penumbra_graph::compile_preview(&graph, &node),
        None => penumbra_graph::compile(&graph),
    }
    .unwrap_or_else(|e| panic!("{e}"));
    for p in &compiled.asset.passes {
        println!(
            "==== pass {} {:?} {:?}\n{}",
            p.name, p.keywords, p.state, p.source
        );
    }
}
