//! Importing Unity Shader Graph files into Penumbra (docs/unity-import.md).
//!
//! ```no_run
//! use penumbra_unity_import::{import, write_files, ImportOptions};
//! let options = ImportOptions {
//!     out: Some("cel.graph.json".into()),
//!     ..ImportOptions::default()
//! };
//! let imported = import("Assets/Shaders/Cel-shaded.shadergraph".as_ref(), &options)?;
//! println!("{}", imported.report.text());
//! write_files(&imported.files, false)?;
//! # Ok::<(), penumbra_unity_import::ImportError>(())
//! ```
//!
//! Both serialisations are read ([`unity`]): Shader Graph 9 and older (one JSON object with
//! embedded JSON strings) and 10 and newer (a stream of objects linked by ids). Asset GUIDs
//! resolve through the project's `.meta` files ([`meta`]). Node classes map through the table
//! in [`mapping`]; classes Penumbra lacks become placeholders `penumbra graph check` names, and
//! the [`report`] lists every node, property, keyword and master-stack slot with how it was
//! imported. Everything runs on the CPU; nothing is written until [`write_files`].

#![warn(missing_docs)]
// No panics on input-derived data outside tests (docs/reliability.md, "Panics").
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

pub mod convert;
pub mod error;
pub mod mapping;
pub mod meta;
pub mod report;
pub mod unity;

use std::path::{Path, PathBuf};

pub use error::ImportError;
pub use report::{Outcome, Report};

/// What to import and how.
#[derive(Debug, Clone, Default)]
pub struct ImportOptions {
    /// The `.graph.json` (or `.subgraph.json`) to write; default [`default_output`]. Sub graphs
    /// are written beside it.
    pub out: Option<PathBuf>,
    /// The Unity project folder (the one holding `Assets/`); default: found above the graph.
    pub unity_project: Option<PathBuf>,
    /// WGSL files for Custom Function nodes, by Unity function name (`MainLight`), used
    /// instead of the `.wgsl` beside the HLSL file.
    pub custom_functions: Vec<(String, PathBuf)>,
    /// Copy referenced textures beside the imported graph instead of referencing them in the
    /// Unity project.
    pub copy_textures: bool,
    /// Map Custom Function nodes recognised as the common URP custom-lighting helper
    /// (`MainLight(WorldPos, out Direction, out Color, out Attenuation)`) to Penumbra's
    /// MainLight node when no WGSL is given for them.
    pub map_known_functions: bool,
}

/// A file the import produces.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFile {
    /// Where it goes.
    pub path: PathBuf,
    /// Its contents.
    pub contents: Vec<u8>,
}

/// A finished import, not yet written.
#[derive(Debug, Clone)]
pub struct Import {
    /// The graph first, then sub graphs and copied textures.
    pub files: Vec<OutputFile>,
    /// What was imported and how.
    pub report: Report,
}

/// `NAME.graph.json` (or `NAME.subgraph.json` for a sub graph) in the current folder.
pub fn default_output(source: &Path) -> PathBuf {
    let stem = source
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("imported");
    let sub = source.extension().and_then(|e| e.to_str()) == Some("shadersubgraph");
    PathBuf::from(format!(
        "{stem}.{}.json",
        if sub { "subgraph" } else { "graph" }
    ))
}

/// Imports a `.shadergraph` or `.shadersubgraph` file. Sub graphs it uses are converted once
/// each, however many nodes use them. Returns the files to write and the report; an `Err` means
/// nothing can be written.
pub fn import(source: &Path, options: &ImportOptions) -> Result<Import, ImportError> {
    let ext = source.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !matches!(ext, "shadergraph" | "shadersubgraph") {
        return Err(ImportError::new(
            source,
            None,
            format!("expected a .shadergraph or .shadersubgraph file, not `.{ext}`"),
        ));
    }
    if !source.is_file() {
        return Err(ImportError::new(
            source,
            None,
            "the file does not exist; check the path",
        ));
    }
    let out = options
        .out
        .clone()
        .unwrap_or_else(|| default_output(source));
    let out_dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let project = meta::Project::find(source, options.unity_project.as_deref())?;
    let mut importer = convert::Importer::new(project, options, out_dir);
    importer.convert_file(source, &out)?;
    // The imported graph first, then its sub graphs in the order they were finished.
    let mut files = importer.files;
    if let Some(i) = files.iter().position(|f| f.path == out) {
        let main = files.remove(i);
        files.insert(0, main);
    }
    let mut reports = importer.reports;
    reports.reverse();
    let report = Report::new(
        source.display().to_string(),
        out.display().to_string(),
        reports,
    );
    Ok(Import { files, report })
}

/// Writes files all or nothing: refuses existing files unless `force`, writes each to a
/// temporary file, then renames them into place; on any failure the temporaries are removed.
pub fn write_files(files: &[OutputFile], force: bool) -> Result<(), ImportError> {
    if !force {
        if let Some(f) = files.iter().find(|f| f.path.exists()) {
            return Err(ImportError::new(
                &f.path,
                None,
                "the output exists; pass --force to replace it, or choose another --out",
            ));
        }
    }
    let mut staged = Vec::new();
    let cleanup = |staged: &[(PathBuf, PathBuf)]| {
        for (tmp, _) in staged {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for f in files {
        if let Some(dir) = f.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            if let Err(e) = std::fs::create_dir_all(dir) {
                cleanup(&staged);
                return Err(ImportError::new(
                    dir,
                    None,
                    format!("cannot create the folder ({e})"),
                ));
            }
        }
        let mut tmp = f.path.clone().into_os_string();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        if let Err(e) = std::fs::write(&tmp, &f.contents) {
            cleanup(&staged);
            return Err(ImportError::new(&tmp, None, format!("cannot write ({e})")));
        }
        staged.push((tmp, f.path.clone()));
    }
    for (tmp, path) in &staged {
        if let Err(e) = std::fs::rename(tmp, path) {
            cleanup(&staged);
            return Err(ImportError::new(path, None, format!("cannot write ({e})")));
        }
    }
    Ok(())
}
