//! The disk cache of composed variants: naga_oil's output (the expensive CPU step: building the
//! composer with the shader library, then composing each variant) kept across runs.
//!
//! An entry is one validated variant, the naga `Module` and its `ModuleInfo`, stored under
//! `<root>/variants/<shader>/<key hash>.variant`. The key is everything the module depends on:
//! the Penumbra, naga, naga_oil and wgpu versions, a hash of the shader library's WGSL files,
//! the pass's composed source (its WGSL plus the material declarations), its entry points, the
//! sorted keyword set and the defines it was composed with. The file repeats the key in full,
//! so a hash collision or a foreign entry is a miss, never a wrong module.
//!
//! A damaged entry (truncated, flipped bytes, a wrong header, a directory in its place, an
//! unreadable file) is ignored and rewritten; an entry that cannot be written (a read-only or
//! missing folder) only costs the next run a composition. Writers write a temporary file in
//! the entry's folder and rename it over the entry, so two processes writing the same entry at
//! once leave one whole entry.
//!
//! The root is `$PENUMBRA_CACHE_DIR`, else `$XDG_CACHE_HOME/penumbra`, else
//! `~/.cache/penumbra` ([`CacheMode::from_env`]); `penumbra --no-cache` disables it for the
//! process ([`set_process_default`]).

use std::fs;
use std::io::{self, Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::RwLock;
use std::time::Duration;

/// Versions the composed module depends on besides our own. A test checks them against the
/// workspace's Cargo.lock, so a dependency update cannot keep stale entries alive.
pub const NAGA_VERSION: &str = "30.0.2";
/// naga_oil's version (see [`NAGA_VERSION`]).
pub const NAGA_OIL_VERSION: &str = "0.23.0";
/// wgpu's version: the renderer hands the cached module to this wgpu (see [`NAGA_VERSION`]).
pub const WGPU_VERSION: &str = "30.0.2";

/// The entry file format; bump it when the layout below or the payload encoding changes.
const FORMAT: u32 = 1;
const MAGIC: &[u8; 8] = b"PNBRVAR\0";
/// Folder under the root that holds the entries (`cache clear` removes only this).
const VARIANTS: &str = "variants";
const EXTENSION: &str = "variant";

/// Where the composed-variant cache lives, or that there is none.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheMode {
    /// No disk cache: every variant is composed (`penumbra --no-cache`).
    Disabled,
    /// Entries under this root folder.
    Dir(PathBuf),
}

impl CacheMode {
    /// The root from the environment: `$PENUMBRA_CACHE_DIR` when set and not empty, else
    /// `$XDG_CACHE_HOME/penumbra` when that is an absolute path (the XDG rule), else
    /// `$HOME/.cache/penumbra`; `Disabled` when none of them is set.
    pub fn from_env() -> CacheMode {
        let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
        if let Some(dir) = var("PENUMBRA_CACHE_DIR") {
            return CacheMode::Dir(PathBuf::from(dir));
        }
        if let Some(xdg) = var("XDG_CACHE_HOME").map(PathBuf::from) {
            if xdg.is_absolute() {
                return CacheMode::Dir(xdg.join("penumbra"));
            }
        }
        match var("HOME") {
            Some(home) => CacheMode::Dir(PathBuf::from(home).join(".cache").join("penumbra")),
            None => CacheMode::Disabled,
        }
    }

    /// The mode compilers made with `ShaderCompiler::new` use: the one given to
    /// [`set_process_default`], else [`CacheMode::from_env`].
    pub fn process_default() -> CacheMode {
        let set = PROCESS_DEFAULT
            .read()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .clone();
        set.unwrap_or_else(CacheMode::from_env)
    }

    /// The root folder, `None` when disabled.
    pub fn root(&self) -> Option<&Path> {
        match self {
            CacheMode::Disabled => None,
            CacheMode::Dir(dir) => Some(dir),
        }
    }
}

static PROCESS_DEFAULT: RwLock<Option<CacheMode>> = RwLock::new(None);

/// Sets the cache mode of every compiler this process creates with `ShaderCompiler::new`
/// afterwards (the CLI's `--no-cache`; tests pointing the cache at a temporary folder), so
/// code that builds its own compiler (the renderer's pipeline cache) follows it.
pub fn set_process_default(mode: CacheMode) {
    *PROCESS_DEFAULT
        .write()
        .unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(mode);
}

/// What a compiler's cache did, and where its time went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CacheStats {
    /// Variants loaded from the disk cache.
    pub hits: u32,
    /// Variants composed because no entry existed.
    pub misses: u32,
    /// Entries that existed but were damaged, foreign or unreadable (then recomposed and
    /// rewritten).
    pub rejected: u32,
    /// Entries written.
    pub writes: u32,
    /// Entries that could not be written (the variant was still compiled).
    pub write_failures: u32,
    /// Time spent loading entries (reading, checking, decoding).
    pub load_time: Duration,
    /// Time spent building the naga_oil composer with the shader library (the cold cost that
    /// a fully cached run never pays).
    pub library_setup_time: Duration,
    /// Time spent composing and validating variants with naga_oil and naga.
    pub compose_time: Duration,
}

/// Everything a composed module depends on, as the text stored in its entry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct EntryKey {
    /// The folder name: the shader's name made file-safe.
    pub shader_folder: String,
    /// The full key text.
    pub text: String,
}

/// The parts of an [`EntryKey`].
pub(crate) struct KeyParts<'a> {
    pub shader: &'a str,
    pub pass: &'a str,
    pub vertex_entry: &'a str,
    pub fragment_entry: Option<&'a str>,
    pub keywords: &'a [String],
    pub defines: &'a [String],
    /// The composed top-level source (pass WGSL + material declarations).
    pub composed: &'a str,
}

impl EntryKey {
    pub fn new(parts: KeyParts<'_>) -> EntryKey {
        let text = format!(
            "penumbra {}; naga {NAGA_VERSION}; naga_oil {NAGA_OIL_VERSION}; wgpu {WGPU_VERSION}; format {FORMAT}\n\
             library {:032x}\nshader {}\npass {}\nvertex {}\nfragment {}\nkeywords {}\ndefines {}\nsource {:032x} {}\n",
            env!("CARGO_PKG_VERSION"),
            library_hash(),
            one_line(parts.shader),
            one_line(parts.pass),
            parts.vertex_entry,
            parts.fragment_entry.unwrap_or("-"),
            parts.keywords.join(" "),
            parts.defines.join(" "),
            hash128(parts.composed.as_bytes()),
            parts.composed.len(),
        );
        EntryKey {
            shader_folder: folder_name(parts.shader),
            text,
        }
    }

    fn file_name(&self) -> String {
        format!("{:032x}.{EXTENSION}", hash128(self.text.as_bytes()))
    }
}

fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

/// A shader name as a folder name: ASCII letters, digits, `-` and `_`, at most 64 bytes.
fn folder_name(shader: &str) -> String {
    let mut out: String = shader
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    if out.is_empty() || out.chars().all(|c| c == '_') {
        out = "unnamed".into();
    }
    out
}

/// The shader library's version: a hash of every library file's name and text.
pub fn library_hash() -> u128 {
    use std::sync::OnceLock;
    static HASH: OnceLock<u128> = OnceLock::new();
    *HASH.get_or_init(|| {
        let mut all = Vec::new();
        for (file, source) in crate::library::MODULES {
            for part in [file.as_bytes(), source.as_bytes()] {
                all.extend_from_slice(&(part.len() as u64).to_le_bytes());
                all.extend_from_slice(part);
            }
        }
        hash128(&all)
    })
}

/// A 128-bit hash for keys and checksums (not cryptographic: it guards against collisions of
/// honest inputs and against damaged files, and the key text is compared in full anyway).
/// Two 64-bit lanes, eight bytes at a time, with a final avalanche.
pub(crate) fn hash128(bytes: &[u8]) -> u128 {
    const P1: u64 = 0x9e37_79b9_7f4a_7c15;
    const P2: u64 = 0xc2b2_ae3d_27d4_eb4f;
    let mut a: u64 = 0x243f_6a88_85a3_08d3 ^ bytes.len() as u64;
    let mut b: u64 = 0x1319_8a2e_0370_7344;
    let mut chunks = bytes.chunks_exact(8);
    for chunk in &mut chunks {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let w = u64::from_le_bytes(word);
        a = (a ^ w).wrapping_mul(P1).rotate_left(29);
        b = (b ^ w.rotate_left(17)).wrapping_mul(P2).rotate_left(31) ^ a;
    }
    let mut tail = [0u8; 8];
    tail[..chunks.remainder().len()].copy_from_slice(chunks.remainder());
    let w = u64::from_le_bytes(tail) ^ ((chunks.remainder().len() as u64) << 56);
    a = (a ^ w).wrapping_mul(P1).rotate_left(29);
    b = (b ^ w.rotate_left(17)).wrapping_mul(P2).rotate_left(31) ^ a;
    let mix = |mut x: u64| {
        x ^= x >> 33;
        x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
        x ^= x >> 33;
        x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        x ^ (x >> 33)
    };
    let hi = mix(a ^ b.rotate_left(7));
    let lo = mix(b ^ hi);
    (u128::from(hi) << 64) | u128::from(lo)
}

/// One compiler's view of the disk cache.
#[derive(Debug)]
pub(crate) struct VariantCache {
    root: Option<PathBuf>,
    pub stats: CacheStats,
}

/// A decoded entry.
pub(crate) type Payload = (naga::Module, naga::valid::ModuleInfo);

impl VariantCache {
    pub fn new(mode: CacheMode) -> VariantCache {
        VariantCache {
            root: mode.root().map(Path::to_path_buf),
            stats: CacheStats::default(),
        }
    }

    pub fn root(&self) -> Option<&Path> {
        self.root.as_deref()
    }

    fn path(&self, key: &EntryKey) -> Option<PathBuf> {
        Some(
            self.root
                .as_ref()?
                .join(VARIANTS)
                .join(&key.shader_folder)
                .join(key.file_name()),
        )
    }

    /// The entry for `key`, or `None` (a miss; a damaged or foreign entry counts as rejected).
    pub fn load(&mut self, key: &EntryKey) -> Option<Payload> {
        let path = self.path(key)?;
        let start = std::time::Instant::now();
        let result = match fs::read(&path) {
            Ok(bytes) => match decode(&bytes, &key.text) {
                Some(payload) => {
                    self.stats.hits += 1;
                    Some(payload)
                }
                None => {
                    self.stats.rejected += 1;
                    None
                }
            },
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                self.stats.misses += 1;
                None
            }
            // A directory in its place, no permission, an I/O error: recompose.
            Err(_) => {
                self.stats.rejected += 1;
                None
            }
        };
        self.stats.load_time += start.elapsed();
        result
    }

    /// Writes the entry for `key`; failures are counted, never returned (the variant was
    /// compiled; only the next run pays for it).
    pub fn store(&mut self, key: &EntryKey, module: &naga::Module, info: &naga::valid::ModuleInfo) {
        let Some(path) = self.path(key) else {
            return;
        };
        match encode(&key.text, module, info).and_then(|bytes| write_atomically(&path, &bytes)) {
            Ok(()) => self.stats.writes += 1,
            Err(_) => self.stats.write_failures += 1,
        }
    }
}

fn encode(key: &str, module: &naga::Module, info: &naga::valid::ModuleInfo) -> io::Result<Vec<u8>> {
    let payload = bincode::serialize(&(module, info)).map_err(io::Error::other)?;
    let mut out = Vec::with_capacity(payload.len() + key.len() + 64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(key.len() as u32).to_le_bytes());
    out.extend_from_slice(key.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&hash128(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// The (format, key text) of an entry's header and the rest of the file.
fn header(bytes: &[u8]) -> Option<(u32, &str, &[u8])> {
    let rest = bytes.strip_prefix(MAGIC.as_slice())?;
    let (format, rest) = rest.split_first_chunk::<4>()?;
    let (key_len, rest) = rest.split_first_chunk::<4>()?;
    let key_len = u32::from_le_bytes(*key_len) as usize;
    if rest.len() < key_len {
        return None;
    }
    let (key, rest) = rest.split_at(key_len);
    Some((
        u32::from_le_bytes(*format),
        std::str::from_utf8(key).ok()?,
        rest,
    ))
}

/// Decodes an entry whose key must be `key`; `None` for anything damaged or foreign.
fn decode(bytes: &[u8], key: &str) -> Option<Payload> {
    let (format, stored_key, rest) = header(bytes)?;
    if format != FORMAT || stored_key != key {
        return None;
    }
    let (len, rest) = rest.split_first_chunk::<8>()?;
    let (checksum, payload) = rest.split_first_chunk::<16>()?;
    if u64::from_le_bytes(*len) != payload.len() as u64
        || u128::from_le_bytes(*checksum) != hash128(payload)
    {
        return None;
    }
    // The checksum makes damage here all but impossible; the decoder still must not bring the
    // program down if it happens.
    std::panic::catch_unwind(|| bincode::deserialize::<Payload>(payload).ok())
        .ok()
        .flatten()
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = path
        .parent()
        .ok_or_else(|| io::Error::other("a cache entry's path has no folder"))?;
    fs::create_dir_all(dir)?;
    // Unique per process and per write, so concurrent writers never share a temporary file.
    let temp = dir.join(format!(
        ".{}.{}.{}.tmp",
        path.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id(),
        TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    // No fsync: an entry cut short by a crash fails its checksum and is rewritten, so
    // durability is not worth a disk flush per variant.
    let written = fs::File::create(&temp).and_then(|mut file| file.write_all(bytes));
    if let Err(e) = written {
        let _ = fs::remove_file(&temp);
        return Err(e);
    }
    // A directory where the entry belongs cannot be renamed over: it is ours to replace.
    if fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        let _ = fs::remove_dir_all(path);
    }
    fs::rename(&temp, path).inspect_err(|_| {
        let _ = fs::remove_file(&temp);
    })
}

/// What `penumbra cache info` prints.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CacheInfo {
    /// The root folder.
    pub root: PathBuf,
    /// Entries (valid headers or not).
    pub entries: usize,
    /// Bytes of all entries and leftover temporary files.
    pub bytes: u64,
    /// Per shader, by name: (shader, entries, bytes), sorted by name.
    pub by_shader: Vec<(String, usize, u64)>,
    /// Entries whose header cannot be read (damaged or from another format): they are
    /// rewritten when their variant is next compiled; `cache clear` removes them.
    pub unreadable: usize,
}

/// Lists the cache under `root` (an absent folder is an empty cache).
pub fn info(root: &Path) -> io::Result<CacheInfo> {
    let mut out = CacheInfo {
        root: root.to_path_buf(),
        entries: 0,
        bytes: 0,
        by_shader: Vec::new(),
        unreadable: 0,
    };
    let variants = root.join(VARIANTS);
    let folders = match fs::read_dir(&variants) {
        Ok(folders) => folders,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(e),
    };
    let mut by_shader: std::collections::BTreeMap<String, (usize, u64)> = Default::default();
    for folder in folders {
        let folder = folder?;
        if !folder.file_type()?.is_dir() {
            continue;
        }
        for file in fs::read_dir(folder.path())? {
            let file = file?;
            let meta = file.metadata()?;
            out.bytes += meta.len();
            let name = file.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') || !name.ends_with(&format!(".{EXTENSION}")) {
                continue; // temporary files of a writer (or of one that died)
            }
            out.entries += 1;
            match read_shader_name(&file.path()) {
                Some(shader) => {
                    let e = by_shader.entry(shader).or_default();
                    e.0 += 1;
                    e.1 += meta.len();
                }
                None => out.unreadable += 1,
            }
        }
    }
    out.by_shader = by_shader
        .into_iter()
        .map(|(name, (entries, bytes))| (name, entries, bytes))
        .collect();
    Ok(out)
}

/// The `shader` line of an entry's key, reading only its header.
fn read_shader_name(path: &Path) -> Option<String> {
    let mut head = Vec::new();
    fs::File::open(path)
        .ok()?
        .take(64 * 1024)
        .read_to_end(&mut head)
        .ok()?;
    let (format, key, _) = header(&head)?;
    if format != FORMAT {
        return None;
    }
    key.lines()
        .find_map(|l| l.strip_prefix("shader "))
        .map(str::to_string)
}

/// Removes every entry under `root`: the `variants` folder and the renderer's driver
/// pipeline caches (`pipelines`); a root shared with other files keeps them. Returns what
/// was removed (the variant entries).
pub fn clear(root: &Path) -> io::Result<CacheInfo> {
    let before = info(root)?;
    for folder in [VARIANTS, "pipelines"] {
        match fs::remove_dir_all(root.join(folder)) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
    }
    Ok(before)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_differs_on_any_byte_and_length() {
        let base = b"The quick brown fox jumps over the lazy dog".to_vec();
        let h = hash128(&base);
        for i in 0..base.len() {
            let mut b = base.clone();
            b[i] ^= 1;
            assert_ne!(hash128(&b), h, "byte {i}");
        }
        assert_ne!(hash128(&base[..base.len() - 1]), h);
        assert_ne!(hash128(b""), hash128(b"\0"));
        assert_eq!(hash128(&base), h);
    }

    #[test]
    fn versions_match_the_lock_file() {
        let lock = include_str!("../../../Cargo.lock");
        for (name, version) in [
            ("naga", NAGA_VERSION),
            ("naga_oil", NAGA_OIL_VERSION),
            ("wgpu", WGPU_VERSION),
        ] {
            let entry = format!("name = \"{name}\"\nversion = \"{version}\"\n");
            assert!(
                lock.contains(&entry),
                "Cargo.lock has no {name} {version}: update the constant in cache.rs"
            );
        }
    }

    #[test]
    fn env_rules() {
        // Only the pure part: folder names.
        assert_eq!(folder_name("lit"), "lit");
        assert_eq!(folder_name("cel / n1 preview"), "cel___n1_preview");
        assert_eq!(folder_name("///"), "unnamed");
        assert_eq!(folder_name(&"x".repeat(100)).len(), 64);
    }
}
