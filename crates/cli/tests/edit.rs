//! `penumbra edit`: without a built page it exits with code 1 and names the command that
//! builds it; a path that is neither a folder nor a graph is refused. (The running editor is
//! tested through its API in crates/editor/tests and in the browser by editor/tests/run.mjs.)

mod common;
use common::*;

#[test]
fn edit_without_a_built_page_names_the_build_command() {
    let dir = temp_dir("edit", "no-page");
    let out = penumbra()
        .args(["edit", "examples/graphs/cel"])
        .current_dir(repo())
        .env("PENUMBRA_EDITOR_PAGE", dir.join("missing"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let t = text(&out);
    assert!(
        t.contains("npm ci && npm run build") && t.contains("scripts/editor-page.sh"),
        "{t}"
    );
}

#[test]
fn edit_refuses_a_path_that_is_not_a_project_or_graph() {
    let dir = temp_dir("edit", "bad-path");
    std::fs::create_dir_all(dir.join("page")).unwrap();
    std::fs::write(dir.join("page/index.html"), "<!doctype html>").unwrap();
    for (path, expect) in [
        (repo().join("README.md"), "is not a folder or a .graph.json"),
        (dir.join("nope"), "cannot open"),
    ] {
        let out = penumbra()
            .arg("edit")
            .arg(&path)
            .env("PENUMBRA_EDITOR_PAGE", dir.join("page"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{}", text(&out));
        assert!(text(&out).contains(expect), "{}", text(&out));
    }
}
