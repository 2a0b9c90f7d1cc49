//! `penumbra cache info|clear` and `--no-cache` (CPU only: `shader variants --compile` composes
//! variants without a GPU).

mod common;

use common::{penumbra, temp_dir, text};

#[test]
fn cache_info_clear_and_no_cache() {
    let dir = temp_dir("cache", "info");
    let run = |args: &[&str]| {
        let out = penumbra()
            .env("PENUMBRA_CACHE_DIR", &dir)
            .args(args)
            .output()
            .unwrap();
        let t = text(&out);
        assert!(out.status.success(), "{args:?}: {t}");
        t
    };
    let t = run(&["cache", "info"]);
    assert!(t.contains(&format!("folder: {}", dir.display())), "{t}");
    assert!(t.contains("entries: 0"), "{t}");

    // --no-cache composes and writes nothing.
    run(&["--no-cache", "shader", "variants", "lit", "--compile"]);
    assert!(run(&["cache", "info"]).contains("entries: 0"));

    let t = run(&["shader", "variants", "lit", "--compile"]);
    assert!(t.contains("50 variants"), "{t}");
    let t = run(&["cache", "info"]);
    assert!(t.contains("entries: 50"), "{t}");
    assert!(t.contains("MyLit: 50 entries"), "{t}");

    // A second run loads them (same output, still 25 entries).
    let t = run(&["shader", "variants", "lit", "--compile"]);
    assert!(t.contains("50 variants"), "{t}");
    assert!(run(&["cache", "info"]).contains("entries: 50"));

    let t = run(&["cache", "clear"]);
    assert!(t.contains("removed 50 entries"), "{t}");
    assert!(run(&["cache", "info"]).contains("entries: 0"));

    // With the cache disabled there is nothing to inspect, and the message says how to choose.
    let out = penumbra()
        .args(["--no-cache", "cache", "info"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(text(&out).contains("PENUMBRA_CACHE_DIR"), "{}", text(&out));
    let _ = std::fs::remove_dir_all(&dir);
}
