//! Helpers shared by the CLI tests: the binary, a fresh folder per test, and a command's output.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `penumbra` binary under test, its variant cache in a folder under target/tmp.
pub fn penumbra() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_penumbra"));
    command.env(
        "PENUMBRA_CACHE_DIR",
        Path::new(env!("CARGO_TARGET_TMPDIR")).join("variant-cache"),
    );
    command
}

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty folder for one test (`prefix` keeps test files apart), under the target
/// folder's scratch space rather than the system's: captures write hundreds of MiB, and a
/// folder left there is removed with the build, not kept until the machine's next reboot.
pub fn temp_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("penumbra-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// stdout and stderr together.
pub fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}
