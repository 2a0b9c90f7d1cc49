//! `penumbra cache info|clear` and the global `--no-cache`: the disk cache of composed shader
//! variants (`penumbra_shader::cache`; docs/shader-format.md, "The variant cache").

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use penumbra_shader::cache::{self, CacheMode};

/// `penumbra cache ...`.
#[derive(Subcommand)]
pub enum CacheCommand {
    /// Print the cache folder, its entries and bytes, and the entries per shader.
    Info,
    /// Remove every cached variant (the next run composes them again).
    Clear,
}

/// Applies `--no-cache` to every shader compiler this process creates.
pub fn apply_flag(no_cache: bool) {
    if no_cache {
        cache::set_process_default(CacheMode::Disabled);
    }
}

/// Runs `penumbra cache ...`.
pub fn run(command: CacheCommand) -> Result<()> {
    let mode = CacheMode::process_default();
    let Some(root) = mode.root() else {
        bail!(
            "the variant cache is disabled (--no-cache, or neither PENUMBRA_CACHE_DIR, XDG_CACHE_HOME nor HOME is set); \
             set PENUMBRA_CACHE_DIR to the folder to inspect"
        );
    };
    match command {
        CacheCommand::Info => {
            let info = cache::info(root)
                .with_context(|| format!("reading the variant cache in {}", root.display()))?;
            println!("folder: {}", info.root.display());
            println!("entries: {}", info.entries);
            println!("bytes: {} ({})", info.bytes, human(info.bytes));
            for (shader, entries, bytes) in &info.by_shader {
                println!("  {shader}: {entries} entries, {}", human(*bytes));
            }
            if info.unreadable > 0 {
                println!(
                    "  {} unreadable entries (damaged or from another version; rewritten when their variant is next compiled)",
                    info.unreadable
                );
            }
        }
        CacheCommand::Clear => {
            let removed = cache::clear(root)
                .with_context(|| format!("clearing the variant cache in {}", root.display()))?;
            println!(
                "removed {} entries ({}) from {}",
                removed.entries,
                human(removed.bytes),
                root.display()
            );
        }
    }
    Ok(())
}

fn human(bytes: u64) -> String {
    if bytes >= 1 << 20 {
        format!("{:.1} MiB", bytes as f64 / f64::from(1 << 20))
    } else if bytes >= 1 << 10 {
        format!("{:.1} KiB", bytes as f64 / f64::from(1 << 10))
    } else {
        format!("{bytes} B")
    }
}
