//! `penumbra graph compile` and `penumbra graph check`: shader graphs from the command line.
//!
//! (`penumbra graph preview` needs the GPU renderer and lives with the render commands.)

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use clap::{Subcommand, ValueEnum};
use penumbra_graph::{CompiledGraph, ExportTarget, ExportedFile};
use penumbra_shader::{MaterialLayout, ShaderCompiler};

/// `penumbra graph ...`.
#[derive(Subcommand)]
pub enum GraphCommand {
    /// Compile a graph and print (or write) one pass: the generated WGSL as the shader compiler
    /// composes it (with `#import`s, `#ifdef`s and the material declarations), or with `--emit`
    /// one variant through naga's backends, imports resolved and names readable.
    Compile {
        /// The `.graph.json` file.
        graph: PathBuf,
        /// The pass (default: the first, `ForwardLit` or `Unlit`).
        #[arg(long)]
        pass: Option<String>,
        /// Enabled keywords for `--emit`, comma-separated (`FRESNEL_ON,_MAIN_LIGHT_SHADOWS`);
        /// the variant is selected as the renderer selects it.
        #[arg(long, value_delimiter = ',')]
        keywords: Vec<String>,
        /// Export one variant: standalone WGSL, GLSL 4.50 (one file per stage: NAME.vert,
        /// NAME.frag), HLSL, MSL or SPIR-V.
        #[arg(long, value_enum)]
        emit: Option<Emit>,
        /// Output file (default: standard output; required for SPIR-V). For GLSL, NAME.vert and
        /// NAME.frag are written next to it.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Check a graph: report every error at once, then compile and validate every variant of
    /// every pass.
    Check {
        /// The `.graph.json` file.
        graph: PathBuf,
    },
    /// Import a Unity Shader Graph (`.shadergraph` or `.shadersubgraph`, Shader Graph 7 to 17)
    /// as a `.graph.json`, its sub graphs beside it, and print the import report
    /// (docs/unity-import.md). Exit code 0: imported exactly (documented conventions aside);
    /// 3: written, but something was approximated or is unsupported (the report says what);
    /// 1: nothing written.
    Import {
        /// The `.shadergraph` or `.shadersubgraph` file.
        file: PathBuf,
        /// The graph to write (default: NAME.graph.json, or NAME.subgraph.json, in the current
        /// folder); sub graphs go beside it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The Unity project (the folder holding `Assets/`); default: found above FILE.
        #[arg(long)]
        unity_project: Option<PathBuf>,
        /// Also write the report as JSON.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Copy referenced textures beside the graph instead of pointing into the project.
        #[arg(long)]
        copy_textures: bool,
        /// The WGSL for a Custom Function node, by its Unity function name
        /// (`--custom-function MainLight=get_lighting.wgsl`); repeatable. Default: the `.wgsl`
        /// beside the HLSL file.
        #[arg(long, value_name = "NAME=FILE")]
        custom_function: Vec<String>,
        /// Map Custom Function nodes recognised as URP's main-light helper (`MainLight(WorldPos,
        /// out Direction, out Color, out Attenuation)`) to Penumbra's MainLight node when no
        /// WGSL is given for them.
        #[arg(long)]
        map_known_functions: bool,
        /// Replace outputs that exist.
        #[arg(long)]
        force: bool,
    },
}

/// An import that wrote its graph but approximated something or met unsupported parts
/// (`penumbra graph import` exits with 3).
#[derive(Debug)]
pub struct ImportIncomplete(pub String);

impl std::fmt::Display for ImportIncomplete {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ImportIncomplete {}

/// `--emit` targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// Standalone WGSL.
    Wgsl,
    /// GLSL 4.50 core (`.vert` and `.frag`).
    Glsl,
    /// HLSL (shader model 5.1).
    Hlsl,
    /// Metal Shading Language.
    Msl,
    /// SPIR-V binary.
    Spirv,
}

impl Emit {
    fn target(self) -> ExportTarget {
        match self {
            Emit::Wgsl => ExportTarget::Wgsl,
            Emit::Glsl => ExportTarget::Glsl,
            Emit::Hlsl => ExportTarget::Hlsl,
            Emit::Msl => ExportTarget::Msl,
            Emit::Spirv => ExportTarget::SpirV,
        }
    }
}

/// Runs a `penumbra graph` command.
pub fn run(cmd: GraphCommand) -> Result<()> {
    match cmd {
        GraphCommand::Compile {
            graph,
            pass,
            keywords,
            emit,
            out,
        } => compile(&graph, pass.as_deref(), &keywords, emit, out.as_deref()),
        GraphCommand::Check { graph } => check(&graph),
        GraphCommand::Import {
            file,
            out,
            unity_project,
            report,
            copy_textures,
            custom_function,
            map_known_functions,
            force,
        } => import(
            &file,
            out,
            unity_project,
            report,
            (copy_textures, map_known_functions),
            &custom_function,
            force,
        ),
    }
}

fn import(
    file: &Path,
    out: Option<PathBuf>,
    unity_project: Option<PathBuf>,
    report: Option<PathBuf>,
    (copy_textures, map_known_functions): (bool, bool),
    custom_functions: &[String],
    force: bool,
) -> Result<()> {
    let mut custom = Vec::new();
    for c in custom_functions {
        let Some((name, path)) = c.split_once('=') else {
            bail!("--custom-function takes NAME=FILE.wgsl (the Unity function name, e.g. MainLight=get_lighting.wgsl), not `{c}`");
        };
        let path = PathBuf::from(path);
        if !path.is_file() {
            bail!(
                "--custom-function {name}: `{}` does not exist",
                path.display()
            );
        }
        custom.push((name.to_string(), path));
    }
    let options = penumbra_unity_import::ImportOptions {
        out,
        unity_project,
        custom_functions: custom,
        copy_textures,
        map_known_functions,
    };
    let imported = penumbra_unity_import::import(file, &options).map_err(|e| anyhow!("{e}"))?;
    let mut files = imported.files.clone();
    if let Some(path) = &report {
        files.push(penumbra_unity_import::OutputFile {
            path: path.clone(),
            contents: imported.report.to_json().into_bytes(),
        });
    }
    penumbra_unity_import::write_files(&files, force).map_err(|e| anyhow!("{e}"))?;
    print!("{}", imported.report.text());
    for f in &files {
        println!("wrote {}", f.path.display());
    }
    if imported.report.exact() {
        Ok(())
    } else {
        Err(ImportIncomplete(format!(
            "{}: imported with {} item(s) needing attention (listed above); the graph was written",
            file.display(),
            imported.report.attention.len()
        ))
        .into())
    }
}

fn load(path: &Path) -> Result<CompiledGraph> {
    let compiled = penumbra_graph::compile_file(path).map_err(|e| anyhow!("{e}"))?;
    for w in &compiled.warnings {
        eprintln!("warning: {w}");
    }
    Ok(compiled)
}

fn compile(
    path: &Path,
    pass: Option<&str>,
    keywords: &[String],
    emit: Option<Emit>,
    out: Option<&Path>,
) -> Result<()> {
    let compiled = load(path)?;
    let asset = &compiled.asset;
    let pass_desc = match pass {
        Some(name) => asset
            .passes
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = asset.passes.iter().map(|p| p.name.as_str()).collect();
                anyhow!(
                    "{}: the graph has no pass `{name}`; its passes are {}",
                    path.display(),
                    names.join(", ")
                )
            })?,
        None => asset
            .passes
            .first()
            .ok_or_else(|| anyhow!("{}: the graph has no passes", path.display()))?,
    };
    let Some(emit) = emit else {
        if !keywords.is_empty() {
            bail!(
                "--keywords selects a variant for --emit; without --emit the generated source (all variants, with #ifdef) is printed"
            );
        }
        let text = format!(
            "{}\n{}",
            pass_desc.source,
            MaterialLayout::of(asset).wgsl(asset)
        );
        return write_outputs(out, vec![(out.map(Path::to_path_buf), text.into_bytes())]);
    };
    let mut compiler = ShaderCompiler::new()?;
    let files = penumbra_graph::export(
        &compiled,
        &pass_desc.name,
        keywords,
        emit.target(),
        &mut compiler,
    )
    .map_err(|e| anyhow!("{e}"))?;
    let outputs = match (emit, out) {
        (Emit::Spirv, None) => bail!("SPIR-V is binary; write it to a file with --out NAME.spv"),
        (Emit::Glsl, Some(out)) => {
            // One file per entry point: NAME.vert, NAME.frag.
            let stem = out.with_extension("");
            files
                .into_iter()
                .map(|f: ExportedFile| (Some(stem.with_extension(f.extension)), f.contents))
                .collect()
        }
        (Emit::Glsl, None) => files
            .into_iter()
            .map(|f| {
                let mut text = format!("// ---- {} stage\n", f.extension).into_bytes();
                text.extend(f.contents);
                (None, text)
            })
            .collect(),
        (_, out) => files
            .into_iter()
            .map(|f| (out.map(Path::to_path_buf), f.contents))
            .collect(),
    };
    write_outputs(out, outputs)
}

/// Writes every output only after all were produced, through temporary files renamed into
/// place, so a failure never leaves a partial output.
fn write_outputs(out: Option<&Path>, outputs: Vec<(Option<PathBuf>, Vec<u8>)>) -> Result<()> {
    if out.is_none() {
        use std::io::Write;
        let mut stdout = std::io::stdout().lock();
        for (_, bytes) in &outputs {
            stdout.write_all(bytes)?;
        }
        return Ok(());
    }
    let mut staged = Vec::new();
    for (path, bytes) in &outputs {
        let path = path.as_ref().context("an output without a path")?;
        let tmp = path.with_extension(format!(
            "{}.tmp",
            path.extension().and_then(|e| e.to_str()).unwrap_or("out")
        ));
        std::fs::write(&tmp, bytes).with_context(|| format!("{}: cannot write", tmp.display()))?;
        staged.push((tmp, path.clone()));
    }
    for (tmp, path) in staged {
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("{}: cannot write", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn check(path: &Path) -> Result<()> {
    let compiled = load(path)?;
    let mut compiler = ShaderCompiler::new()?;
    let total: usize = compiled
        .asset
        .passes
        .iter()
        .map(|p| p.declared_variants().len())
        .sum();
    let progress = indicatif::ProgressBar::new(total as u64);
    let mut errors = Vec::new();
    let mut lines = Vec::new();
    for pass in &compiled.asset.passes {
        let variants = pass.declared_variants();
        for key in &variants {
            if let Err(e) = compiler.compile(&compiled.asset, pass, key, &[]) {
                errors.push(penumbra_graph::compile::wgsl_error(&compiled, pass, e));
            }
            progress.inc(1);
        }
        let mode = if pass.light_mode.as_str() == pass.name {
            String::new()
        } else {
            format!(" (light mode {})", pass.light_mode.as_str())
        };
        lines.push(format!(
            "  {}{mode}: {} variant{}",
            pass.name,
            variants.len(),
            if variants.len() == 1 { "" } else { "s" }
        ));
    }
    progress.finish_and_clear();
    if !errors.is_empty() {
        return Err(anyhow!("{}", penumbra_graph::GraphErrors(errors)));
    }
    println!("{}: ok", path.display());
    for l in lines {
        println!("{l}");
    }
    if !compiled.default_keywords.is_empty() {
        println!(
            "  keywords on by default: {}",
            compiled.default_keywords.join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(subcommand)]
        command: GraphCommand,
    }

    fn cel() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/graphs/cel/cel.graph.json")
    }

    #[test]
    fn parses_the_documented_command_lines() {
        let cli = Cli::parse_from([
            "graph",
            "compile",
            "cel.graph.json",
            "--pass",
            "ForwardLit",
            "--keywords",
            "FRESNEL_ON,_SHADOWS_SOFT",
            "--emit",
            "glsl",
            "--out",
            "cel.glsl",
        ]);
        match cli.command {
            GraphCommand::Compile {
                keywords,
                emit,
                out,
                pass,
                ..
            } => {
                assert_eq!(keywords, ["FRESNEL_ON", "_SHADOWS_SOFT"]);
                assert_eq!(emit, Some(Emit::Glsl));
                assert_eq!(out.as_deref(), Some(Path::new("cel.glsl")));
                assert_eq!(pass.as_deref(), Some("ForwardLit"));
            }
            _ => panic!(),
        }
        assert!(matches!(
            Cli::parse_from(["graph", "check", "cel.graph.json"]).command,
            GraphCommand::Check { .. }
        ));
        match Cli::parse_from([
            "graph",
            "import",
            "Cel-shaded.shadergraph",
            "--out",
            "cel.graph.json",
            "--custom-function",
            "MainLight=get_lighting.wgsl",
            "--custom-function",
            "Other=other.wgsl",
            "--copy-textures",
            "--report",
            "r.json",
        ])
        .command
        {
            GraphCommand::Import {
                custom_function,
                copy_textures,
                report,
                force,
                map_known_functions,
                ..
            } => {
                assert_eq!(
                    custom_function,
                    ["MainLight=get_lighting.wgsl", "Other=other.wgsl"]
                );
                assert!(copy_textures && !force && !map_known_functions);
                assert_eq!(report.as_deref(), Some(Path::new("r.json")));
            }
            _ => panic!(),
        }
    }

    #[test]
    fn check_and_export_the_cel_graph() {
        // `run` builds its own compilers: keep their variant cache out of the user's.
        penumbra_shader::cache::set_process_default(penumbra_shader::CacheMode::Dir(
            std::env::temp_dir().join("penumbra-test-variant-cache"),
        ));
        run(GraphCommand::Check { graph: cel() }).unwrap();
        let dir = std::env::temp_dir().join(format!("penumbra-graph-cmd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        run(GraphCommand::Compile {
            graph: cel(),
            pass: None,
            keywords: vec!["FRESNEL_ON".into()],
            emit: Some(Emit::Glsl),
            out: Some(dir.join("cel.glsl")),
        })
        .unwrap();
        assert!(dir.join("cel.vert").exists() && dir.join("cel.frag").exists());
        run(GraphCommand::Compile {
            graph: cel(),
            pass: Some("ShadowCaster".into()),
            keywords: vec![],
            emit: Some(Emit::Spirv),
            out: Some(dir.join("caster.spv")),
        })
        .unwrap();
        assert!(dir.join("caster.spv").exists());
        // A bad keyword fails and writes nothing.
        let err = run(GraphCommand::Compile {
            graph: cel(),
            pass: None,
            keywords: vec!["NOPE".into()],
            emit: Some(Emit::Hlsl),
            out: Some(dir.join("bad.hlsl")),
        })
        .unwrap_err();
        assert!(err.to_string().contains("NOPE"), "{err}");
        assert!(!dir.join("bad.hlsl").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
