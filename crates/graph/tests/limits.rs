//! Resource limits (docs/reliability.md): inputs that would exhaust memory or time are refused
//! with an error that names the file, the count and the limit, before the work starts.

use std::collections::HashMap;
use std::path::PathBuf;

use penumbra_graph::format::{MAX_EDGES, MAX_NODES};
use penumbra_graph::resolve::MAX_SUBGRAPH_DEPTH;
use penumbra_graph::{ErrorKind, GraphErrors};

fn errors(text: &str, files: &HashMap<PathBuf, String>) -> GraphErrors {
    match penumbra_graph::parse(text, "g/test.graph.json".as_ref(), files)
        .and_then(|g| penumbra_graph::compile(&g))
    {
        Ok(_) => panic!("expected errors"),
        Err(e) => e,
    }
}

fn unlit(nodes: &str, edges: &str, keywords: &str, outputs: &str) -> String {
    format!(
        r#"{{"format": 1, "kind": "unlit", "keywords": [{keywords}], "nodes": [{nodes}], "edges": [{edges}], "outputs": {{{outputs}}}}}"#
    )
}

#[test]
fn node_and_edge_counts() {
    let nodes: Vec<String> = (0..=MAX_NODES)
        .map(|i| format!(r#"{{"id": "n{i}", "type": "Add"}}"#))
        .collect();
    let e = errors(&unlit(&nodes.join(","), "", "", ""), &HashMap::new());
    let err = e.find(ErrorKind::Invalid).expect("an Invalid error");
    assert!(err.message.contains("4097 nodes"), "{err}");
    assert!(err.message.contains("limit of 4096"), "{err}");
    assert_eq!(err.location, Some((1, 48)), "points at `nodes`: {err}");

    let edges: Vec<String> = (0..=MAX_EDGES)
        .map(|_| r#"{"from": "a.Out", "to": "b.A"}"#.to_string())
        .collect();
    let e = errors(&unlit("", &edges.join(","), "", ""), &HashMap::new());
    assert!(e.to_string().contains("16385 edges"), "{e}");
}

#[test]
fn json_nesting_depth() {
    let deep = format!("{}{}", "[".repeat(200), "]".repeat(200));
    let text = format!(r#"{{"format": 1, "kind": "unlit", "editor": {deep}}}"#);
    let e = errors(&text, &HashMap::new());
    let err = e.find(ErrorKind::Syntax).expect("a Syntax error");
    assert!(err.message.contains("recursion limit"), "{err}");
    assert_eq!(err.location.map(|l| l.0), Some(1), "{err}");
}

#[test]
fn sub_graph_nesting_depth() {
    // s0 uses s1 uses s2 ... each a different file, so it is not recursion: only depth.
    let levels = MAX_SUBGRAPH_DEPTH + 4;
    let mut files = HashMap::new();
    for i in 0..levels {
        let (nodes, from) = if i + 1 < levels {
            (
                format!(
                    r#"{{"id": "inner", "type": "SubGraph", "graph": "s{}.subgraph.json"}}"#,
                    i + 1
                ),
                "inner.Out",
            )
        } else {
            (
                r#"{"id": "c", "type": "Float", "inputs": {"X": 0.5}}"#.to_string(),
                "c.Out",
            )
        };
        files.insert(
            PathBuf::from(format!("g/s{i}.subgraph.json")),
            format!(
                r#"{{"format": 1, "kind": "subgraph", "nodes": [{nodes}], "outputs": [{{"name": "Out", "type": "float", "from": "{from}"}}]}}"#
            ),
        );
    }
    let main = unlit(
        r#"{"id": "top", "type": "SubGraph", "graph": "s0.subgraph.json"}"#,
        "",
        "",
        r#""BaseColor": "top.Out""#,
    );
    let e = errors(&main, &files);
    let err = e.find(ErrorKind::SubGraph).expect("a SubGraph error");
    assert!(err.message.contains("nest deeper than 16 levels"), "{err}");
    assert!(err.message.contains("g/s0.subgraph.json -> "), "{err}");

    // At the limit it compiles (the depth counts sub graphs below the main graph).
    let mut shallow = files.clone();
    let last = MAX_SUBGRAPH_DEPTH - 1;
    shallow.insert(
        PathBuf::from(format!("g/s{last}.subgraph.json")),
        r#"{"format": 1, "kind": "subgraph", "nodes": [{"id": "c", "type": "Float", "inputs": {"X": 0.5}}], "outputs": [{"name": "Out", "type": "float", "from": "c.Out"}]}"#.to_string(),
    );
    let g = penumbra_graph::parse(&main, "g/test.graph.json".as_ref(), &shallow)
        .unwrap_or_else(|e| panic!("{e}"));
    penumbra_graph::compile(&g).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn keyword_variant_explosion() {
    // 13 boolean keywords, each tested by a Keyword node chained into the colour: 2^13 = 8192
    // variants in the Unlit pass, over the limit of 4096.
    let count = 13;
    let keywords: Vec<String> = (0..count)
        .map(|i| format!(r#"{{"name": "K{i}", "reference": "_K{i}", "type": "boolean"}}"#))
        .collect();
    let nodes: Vec<String> = (0..count)
        .map(|i| format!(r#"{{"id": "k{i}", "type": "Keyword", "keyword": "_K{i}", "inputs": {{"On": 1, "Off": 0}}}}"#))
        .collect();
    let edges: Vec<String> = (1..count)
        .map(|i| format!(r#"{{"from": "k{}.Out", "to": "k{i}.Off"}}"#, i - 1))
        .collect();
    let text = unlit(
        &nodes.join(","),
        &edges.join(","),
        &keywords.join(","),
        &format!(r#""BaseColor": "k{}.Out""#, count - 1),
    );
    let e = errors(&text, &HashMap::new());
    let err = e.find(ErrorKind::Invalid).expect("an Invalid error");
    assert!(err.message.contains("8192 variants"), "{err}");
    assert!(err.message.contains("doubles the count"), "{err}");
    assert_eq!(err.location, Some((1, 32)), "points at `keywords`: {err}");
}
