//! The disk cache of composed variants: a warm compiler loads exactly the module a cold one
//! composed (same SPIR-V) without building the library composer; damaged, foreign and
//! unreadable entries are ignored and rewritten; unwritable folders and concurrent writers
//! leave correct results. Every test uses its own folder under target/tmp.

use std::fs;
use std::path::{Path, PathBuf};

use penumbra_shader::cache::{self, CacheMode};
use penumbra_shader::{CompiledVariant, LightMode, ShaderAsset, ShaderCompiler, VariantKey};

/// A fresh, empty cache folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("variant-cache-tests")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn lit() -> ShaderAsset {
    ShaderAsset::builtin("lit").unwrap()
}

fn compiler(root: &Path) -> ShaderCompiler {
    ShaderCompiler::with_cache(CacheMode::Dir(root.to_path_buf()))
}

/// What wgpu would get: the SPIR-V of the module (equal SPIR-V, equal image).
fn spirv(v: &CompiledVariant) -> Vec<u32> {
    naga::back::spv::write_vec(&v.module, &v.info, &Default::default(), None).unwrap()
}

/// Every (pass index, key) of lit, compiled with the renderer-like extra define.
fn all_variants(c: &mut ShaderCompiler) -> Vec<Vec<u32>> {
    let asset = lit();
    let mut out = Vec::new();
    for pass in &asset.passes {
        for key in pass.declared_variants() {
            let v = c
                .compile(&asset, pass, &key, &["SOFT_SHADOW_QUALITY_MEDIUM"])
                .unwrap_or_else(|e| panic!("{e}"));
            out.push(spirv(&v));
        }
    }
    out
}

fn entries(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(read) = fs::read_dir(&dir) else {
            continue;
        };
        for e in read.flatten() {
            let p = e.path();
            if p.is_dir() && p.extension().is_none_or(|x| x != "variant") {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "variant") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_warm_compiler_loads_the_cold_modules_without_the_library() {
    let root = folder("warm");
    let mut cold = compiler(&root);
    let composed = all_variants(&mut cold);
    let s = cold.cache_stats();
    assert_eq!((s.hits, s.misses, s.writes, s.rejected), (0, 50, 50, 0));
    assert!(cold.library_loaded());
    assert_eq!(entries(&root).len(), 50);

    let mut warm = compiler(&root);
    let loaded = all_variants(&mut warm);
    let s = warm.cache_stats();
    assert_eq!((s.hits, s.misses, s.writes), (50, 0, 0));
    assert!(
        !warm.library_loaded(),
        "every variant was cached: the composer must not be built"
    );
    assert_eq!(
        loaded, composed,
        "a cached module must give the same SPIR-V"
    );

    // The cache stays out of the way of compiling without one.
    let mut none = ShaderCompiler::with_cache(CacheMode::Disabled);
    assert_eq!(all_variants(&mut none), composed);
    assert_eq!(none.cache_stats().writes, 0);
    assert!(none.cache_root().is_none());
}

#[test]
fn what_the_module_depends_on_is_in_the_key() {
    let root = folder("key");
    let asset = lit();
    let pass = asset.pass(LightMode::ForwardLit).unwrap().clone();
    let key = VariantKey::new(["_SHADOWS_SOFT", "_MAIN_LIGHT_SHADOWS"]);
    let mut c = compiler(&root);
    let base = spirv(&c.compile(&asset, &pass, &key, &[]).unwrap());
    // Another define, another keyword set, another source: each its own entry.
    let with_define = spirv(
        &c.compile(&asset, &pass, &key, &["SOFT_SHADOW_QUALITY_HIGH"])
            .unwrap(),
    );
    c.compile(
        &asset,
        &pass,
        &VariantKey::new(["_MAIN_LIGHT_SHADOWS_CASCADE"]),
        &[],
    )
    .unwrap();
    let mut edited = pass.clone();
    edited.source.push_str("\n// an edit\n");
    c.compile(&asset, &edited, &key, &[]).unwrap();
    let mut renamed = asset.clone();
    renamed.name = "lit copy".into();
    c.compile(&renamed, &pass, &key, &[]).unwrap();
    let s = c.cache_stats();
    assert_eq!((s.misses, s.hits, s.writes), (5, 0, 5));
    assert_ne!(base, with_define);

    // Keyword order does not matter (one key), and each entry answers only its own key.
    let mut warm = compiler(&root);
    let again = warm
        .compile(
            &asset,
            &pass,
            &VariantKey::new(["_MAIN_LIGHT_SHADOWS", "_SHADOWS_SOFT"]),
            &[],
        )
        .unwrap();
    assert_eq!(spirv(&again), base);
    assert_eq!(
        spirv(
            &warm
                .compile(&asset, &pass, &key, &["SOFT_SHADOW_QUALITY_HIGH"])
                .unwrap()
        ),
        with_define
    );
    assert_eq!(warm.cache_stats().hits, 2);

    let info = cache::info(&root).unwrap();
    assert_eq!(info.entries, 5);
    assert_eq!(info.unreadable, 0);
    let names: Vec<(&str, usize)> = info
        .by_shader
        .iter()
        .map(|(n, e, _)| (n.as_str(), *e))
        .collect();
    assert_eq!(names, [(asset.name.as_str(), 4), ("lit copy", 1)]);
    let total: u64 = entries(&root)
        .iter()
        .map(|p| p.metadata().unwrap().len())
        .sum();
    assert_eq!(info.bytes, total);
    let removed = cache::clear(&root).unwrap();
    assert_eq!(removed.entries, 5);
    assert!(entries(&root).is_empty());
    assert_eq!(cache::info(&root).unwrap().entries, 0);
    // Clearing an empty or absent cache is fine.
    cache::clear(&root).unwrap();
    cache::clear(&root.join("absent")).unwrap();
}

/// Populates the cache with one variant, damages its entry with `damage`, and checks that a
/// new compiler rejects it, composes the right module, rewrites the entry, and that the next
/// compiler loads the rewritten entry.
fn check_damage(name: &str, damage: impl Fn(&Path)) {
    let root = folder(name);
    let asset = lit();
    let pass = asset.pass(LightMode::ForwardLit).unwrap();
    let key = VariantKey::new(["_MAIN_LIGHT_SHADOWS_CASCADE", "_SHADOWS_SOFT"]);
    let reference = spirv(&compiler(&root).compile(&asset, pass, &key, &[]).unwrap());
    let found = entries(&root);
    assert_eq!(found.len(), 1);
    damage(&found[0]);

    let mut c = compiler(&root);
    let v = c.compile(&asset, pass, &key, &[]).unwrap();
    assert_eq!(spirv(&v), reference, "{name}: wrong module after damage");
    let s = c.cache_stats();
    assert_eq!((s.hits, s.rejected, s.writes), (0, 1, 1), "{name}: {s:?}");

    let mut after = compiler(&root);
    assert_eq!(
        spirv(&after.compile(&asset, pass, &key, &[]).unwrap()),
        reference
    );
    assert_eq!(after.cache_stats().hits, 1, "{name}: entry not rewritten");
    assert!(!after.library_loaded());
}

fn edit(path: &Path, f: impl Fn(&mut Vec<u8>)) {
    let mut bytes = fs::read(path).unwrap();
    f(&mut bytes);
    fs::write(path, bytes).unwrap();
}

#[test]
fn a_truncated_entry_is_rewritten() {
    check_damage("truncated", |p| edit(p, |b| b.truncate(b.len() / 2)));
    check_damage("truncated-header", |p| edit(p, |b| b.truncate(10)));
    check_damage("empty", |p| edit(p, |b| b.clear()));
    check_damage("one-byte-short", |p| {
        edit(p, |b| {
            b.pop();
        })
    });
}

#[test]
fn flipped_bytes_are_caught() {
    // In the payload (near the end), in its middle, and in the stored checksum.
    check_damage("flip-end", |p| {
        edit(p, |b| {
            let n = b.len();
            b[n - 3] ^= 0x40;
        })
    });
    check_damage("flip-middle", |p| {
        edit(p, |b| {
            let n = b.len();
            b[n / 2 + 7] ^= 0x01;
        })
    });
    check_damage("appended", |p| edit(p, |b| b.extend_from_slice(b"extra")));
}

#[test]
fn wrong_headers_are_foreign() {
    check_damage("magic", |p| edit(p, |b| b[0] = b'X'));
    check_damage("format", |p| edit(p, |b| b[8] = b[8].wrapping_add(1)));
    // Another Penumbra version wrote it (the key text differs, the length is the same).
    check_damage("version", |p| {
        edit(p, |b| {
            let at = b.windows(9).position(|w| w == b"penumbra ").unwrap() + 9;
            b[at] = if b[at] == b'9' { b'8' } else { b'9' };
        })
    });
    check_damage("garbage", |p| fs::write(p, vec![0xA5u8; 4096]).unwrap());
}

#[test]
fn a_directory_in_place_of_an_entry_is_replaced() {
    check_damage("directory", |p| {
        fs::remove_file(p).unwrap();
        fs::create_dir_all(p.join("inside")).unwrap();
    });
}

#[test]
fn an_unwritable_cache_still_compiles() {
    let asset = lit();
    let pass = asset.pass(LightMode::ShadowCaster).unwrap();
    let reference = spirv(
        &ShaderCompiler::with_cache(CacheMode::Disabled)
            .compile(&asset, pass, &VariantKey::default(), &[])
            .unwrap(),
    );
    // The root is a file: nothing can be created under it.
    let root = folder("unwritable").join("a-file");
    fs::write(&root, b"not a folder").unwrap();
    let mut c = compiler(&root);
    let v = c
        .compile(&asset, pass, &VariantKey::default(), &[])
        .unwrap();
    assert_eq!(spirv(&v), reference);
    let s = c.cache_stats();
    assert_eq!((s.hits, s.writes, s.write_failures), (0, 0, 1), "{s:?}");

    // A read-only folder (root may still write there; either way the result is right).
    let ro = folder("read-only");
    compiler(&ro)
        .compile(&asset, pass, &VariantKey::default(), &[])
        .unwrap();
    set_read_only(&ro, true);
    let mut c = compiler(&ro);
    let v = c.compile(&asset, pass, &VariantKey::default(), &[]);
    set_read_only(&ro, false);
    assert_eq!(spirv(&v.unwrap()), reference);
}

fn set_read_only(dir: &Path, read_only: bool) {
    for p in std::iter::once(dir.to_path_buf()).chain(entries(dir)) {
        let mut perms = fs::metadata(&p).unwrap().permissions();
        perms.set_readonly(read_only);
        fs::set_permissions(&p, perms).unwrap();
    }
}

#[cfg(unix)]
#[test]
fn an_unreadable_entry_is_recomposed() {
    // Root reads files whatever their mode, so make the entry unreadable for everyone: a
    // symbolic link to itself (opening it fails with "too many levels of symbolic links").
    check_damage("link-loop", |p| {
        fs::remove_file(p).unwrap();
        std::os::unix::fs::symlink(p, p).unwrap();
    });
}

#[test]
fn concurrent_writers_leave_a_valid_cache() {
    let root = folder("concurrent");
    let asset = lit();
    let reference = all_variants(&mut ShaderCompiler::with_cache(CacheMode::Disabled));
    // Eight compilers compose and write the same 50 entries at the same time.
    let results: Vec<Vec<Vec<u32>>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|_| s.spawn(|| all_variants(&mut compiler(&root))))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in &results {
        assert_eq!(r, &reference);
    }
    let mut warm = compiler(&root);
    assert_eq!(all_variants(&mut warm), reference);
    let s = warm.cache_stats();
    assert_eq!((s.hits, s.rejected), (50, 0), "{s:?}");
    // No temporary file is left behind.
    let folder = entries(&root)[0].parent().unwrap().to_path_buf();
    let leftovers: Vec<_> = fs::read_dir(folder)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = asset;
}

#[test]
fn compile_errors_are_not_cached() {
    let root = folder("errors");
    let asset = lit();
    let mut pass = asset.pass(LightMode::ShadowCaster).unwrap().clone();
    pass.source = pass
        .source
        .replace("@vertex", "@vertex\nfn broken( {}\n@vertex");
    for _ in 0..2 {
        let mut c = compiler(&root);
        assert!(c
            .compile(&asset, &pass, &VariantKey::default(), &[])
            .is_err());
        assert_eq!(c.cache_stats().writes, 0);
    }
    assert!(entries(&root).is_empty());
}

#[test]
fn the_environment_picks_the_folder() {
    // The only test here that reads the environment (the others pass their folder).
    let saved: Vec<_> = ["PENUMBRA_CACHE_DIR", "XDG_CACHE_HOME", "HOME"]
        .iter()
        .map(|v| (*v, std::env::var_os(v)))
        .collect();
    std::env::set_var("HOME", "/home/someone");
    std::env::remove_var("PENUMBRA_CACHE_DIR");
    std::env::remove_var("XDG_CACHE_HOME");
    assert_eq!(
        CacheMode::from_env(),
        CacheMode::Dir("/home/someone/.cache/penumbra".into())
    );
    std::env::set_var("XDG_CACHE_HOME", "relative/is/ignored");
    assert_eq!(
        CacheMode::from_env(),
        CacheMode::Dir("/home/someone/.cache/penumbra".into())
    );
    std::env::set_var("XDG_CACHE_HOME", "/var/cache/me");
    assert_eq!(
        CacheMode::from_env(),
        CacheMode::Dir("/var/cache/me/penumbra".into())
    );
    std::env::set_var("PENUMBRA_CACHE_DIR", "/tmp/elsewhere");
    assert_eq!(
        CacheMode::from_env(),
        CacheMode::Dir("/tmp/elsewhere".into())
    );
    std::env::set_var("PENUMBRA_CACHE_DIR", "");
    assert_eq!(
        CacheMode::from_env(),
        CacheMode::Dir("/var/cache/me/penumbra".into())
    );
    std::env::remove_var("XDG_CACHE_HOME");
    std::env::remove_var("HOME");
    std::env::remove_var("PENUMBRA_CACHE_DIR");
    assert_eq!(CacheMode::from_env(), CacheMode::Disabled);
    for (name, value) in saved {
        match value {
            Some(v) => std::env::set_var(name, v),
            None => std::env::remove_var(name),
        }
    }
}
