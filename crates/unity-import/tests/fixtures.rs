//! Every Unity fixture in `<repo>/../shared/unity-graphs` imports, and the imported graphs
//! resolve in penumbra-graph except for the placeholders the report lists.

use std::path::{Path, PathBuf};

use penumbra_unity_import::{import, ImportOptions, Outcome};

/// `<repo>/../shared/unity-graphs` (the main checkout's layout), or one folder further up
/// (a worktree under `<root>/wt/`).
fn fixtures() -> PathBuf {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for up in ["../shared/unity-graphs", "../../shared/unity-graphs"] {
        let p = repo.join(up);
        if p.is_dir() {
            return p;
        }
    }
    panic!(
        "the Unity fixtures are missing: expected {}",
        repo.join("../shared/unity-graphs").display()
    );
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "penumbra-unity-import-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn all_graphs(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            all_graphs(&p, out);
        } else if matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("shadergraph" | "shadersubgraph")
        ) {
            out.push(p);
        }
    }
}

#[test]
fn every_fixture_imports_and_resolves_but_for_reported_placeholders() {
    let mut graphs = Vec::new();
    all_graphs(&fixtures(), &mut graphs);
    graphs.sort();
    assert_eq!(graphs.len(), 16, "{graphs:?}");
    let dir = temp("all");
    for (i, g) in graphs.iter().enumerate() {
        let out_dir = dir.join(format!("{i}"));
        let sub = g.extension().unwrap() == "shadersubgraph";
        let out = out_dir.join(if sub {
            "g.subgraph.json"
        } else {
            "g.graph.json"
        });
        let options = ImportOptions {
            out: Some(out.clone()),
            ..ImportOptions::default()
        };
        let imported = import(g, &options).unwrap_or_else(|e| panic!("{}: {e}", g.display()));
        penumbra_unity_import::write_files(&imported.files, false).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let result = penumbra_graph::load(&out);
        // Every error names something the report lists as unsupported (a placeholder, a
        // custom function without WGSL) or a texture whose file is missing.
        let report = &imported.report;
        let unsupported: Vec<&str> = report
            .graphs
            .iter()
            .flat_map(|g| &g.nodes)
            .filter(|n| n.outcome == Outcome::Unsupported)
            .flat_map(|n| n.ids.iter().map(String::as_str))
            .collect();
        if let Err(errors) = result {
            for e in &errors.0 {
                let named = e.node.as_deref().is_some_and(|n| unsupported.contains(&n))
                    || e.message.contains("has errors (reported above)")
                    || (e.message.contains("does not exist")
                        && report
                            .attention
                            .iter()
                            .any(|a| a.contains("file is missing")));
                assert!(
                    named,
                    "{}: an error the report does not explain: {e}\n{}\n{text}",
                    g.display(),
                    report.text()
                );
            }
        }
        assert!(report.graphs[0].nodes.len() + report.graphs[0].master.len() > 0);
    }
    std::fs::remove_dir_all(&dir).ok();
}
