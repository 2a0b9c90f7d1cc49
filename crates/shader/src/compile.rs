//! Variant compilation: naga_oil composition of a pass's WGSL with the shader library, then naga
//! validation.
//!
//! The composed source is the pass's WGSL followed by the generated material declarations
//! ([`MaterialLayout::wgsl`]). Appending (rather than prepending) keeps every line of the user's
//! file at its own line number, so naga_oil's `#import` and directive handling and all error
//! locations need no remapping; WGSL allows module-scope declarations in any order, so the
//! pass may use `material` and the textures before they are declared.

use std::collections::{BTreeSet, HashMap};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

use naga_oil::compose::{
    ComposableModuleDescriptor, Composer, ComposerError, ComposerErrorInner, ErrSource,
    NagaModuleDescriptor, ShaderDefValue, ShaderLanguage, ShaderType,
};

use crate::asset::{PassDesc, ShaderAsset};
use crate::cache::{CacheMode, CacheStats, EntryKey, KeyParts, VariantCache};
use crate::error::ShaderError;
use crate::layout::MaterialLayout;
use crate::library::{import_path, module_path, MODULES};
use crate::parse::line_col;
use crate::variant::VariantKey;

/// A validated variant ready for wgpu (`wgpu::ShaderSource::Naga`).
#[derive(Debug)]
pub struct CompiledVariant {
    /// The composed module.
    pub module: naga::Module,
    /// naga's validation info for it.
    pub info: naga::valid::ModuleInfo,
}

/// Defines every variant gets: `REVERSED_Z` (the depth convention; shaders ported from URP's
/// `UNITY_REVERSED_Z` branches keep working).
pub const ALWAYS_DEFINED: &[&str] = &["REVERSED_Z"];

/// Defines derived from the enabled keywords, because naga_oil's `#ifdef` tests one name and has
/// no `||`: `MAIN_LIGHT_SHADOWS_ANY` when `_MAIN_LIGHT_SHADOWS` or
/// `_MAIN_LIGHT_SHADOWS_CASCADE` is on (the main light is shadowed at all).
pub fn derived_defines(enabled: &BTreeSet<String>) -> Vec<&'static str> {
    let mut derived = Vec::new();
    use crate::keywords::{MAIN_LIGHT_SHADOWS, MAIN_LIGHT_SHADOWS_CASCADE};
    if enabled.contains(MAIN_LIGHT_SHADOWS) || enabled.contains(MAIN_LIGHT_SHADOWS_CASCADE) {
        derived.push("MAIN_LIGHT_SHADOWS_ANY");
    }
    derived
}

/// Every name a variant is compiled with: the key's keywords, the pass's `defines`,
/// `extra_defines`, [`ALWAYS_DEFINED`] and the [`derived_defines`] of all of those. Only enabled
/// names are defined (naga_oil's `#ifdef` is true even for a `false` def).
pub fn variant_defines(
    pass: &PassDesc,
    key: &VariantKey,
    extra_defines: &[&str],
) -> BTreeSet<String> {
    let mut enabled: BTreeSet<String> = key.keywords().iter().cloned().collect();
    enabled.extend(pass.keywords.defines.iter().cloned());
    enabled.extend(extra_defines.iter().map(|d| d.to_string()));
    enabled.extend(ALWAYS_DEFINED.iter().map(|d| d.to_string()));
    let derived = derived_defines(&enabled);
    enabled.extend(derived.into_iter().map(str::to_string));
    enabled
}

/// The naga validation capabilities variants are checked against: naga's defaults, which every
/// wgpu backend we target supports. Nothing in the library needs more.
pub fn capabilities() -> naga::valid::Capabilities {
    naga::valid::Capabilities::default()
}

/// Where naga_oil keeps a span's module index (`naga_oil::compose::SPAN_SHIFT`, private there):
/// span offsets are `module_index << 21 | offset`.
const SPAN_SHIFT: usize = 21;
/// naga_oil's decoration of imported names: `item` + this + base32(module) + `X`.
const DECORATION_PRE: &str = "X_naga_oil_mod_X";

/// Composes and validates variants, through the disk cache of composed variants
/// ([`crate::cache`]). Holds a naga_oil composer with the shader library loaded, built on the
/// first variant the cache does not have (a run whose variants are all cached never builds it),
/// so one compiler is created and reused.
pub struct ShaderCompiler {
    composer: Option<naga_oil::compose::Composer>,
    /// (module import path, naga_oil's decoration suffix) for turning decorated names in
    /// messages back into `penumbra::lighting::name`.
    decorations: Vec<(String, String)>,
    cache: VariantCache,
}

/// A naga_oil composer with every `penumbra::*` library module registered.
fn library_composer(decorations: &[(String, String)]) -> Result<Composer, ShaderError> {
    let mut composer = Composer::default().with_capabilities(capabilities());
    for (file, source) in MODULES {
        let path = module_path(file);
        let added = composer
            .add_composable_module(ComposableModuleDescriptor {
                source,
                file_path: &path,
                language: ShaderLanguage::Wgsl,
                ..Default::default()
            })
            .map(|_| ());
        if let Err(e) = added {
            return Err(wgsl_error(
                &composer,
                decorations,
                &e,
                None,
                "<library>",
                "",
            ));
        }
    }
    Ok(composer)
}

/// Everything needed to report an error in the composed top-level source.
struct TopLevel<'a> {
    /// How errors name the pass's WGSL file.
    pass_file: String,
    /// How errors name the generated material block.
    material_file: String,
    /// Lines of the pass source; later lines are the material block.
    pass_lines: usize,
    /// The composed source handed to naga_oil.
    composed: &'a str,
}

impl ShaderCompiler {
    /// A compiler using the process's cache mode ([`CacheMode::process_default`]: the CLI's
    /// `--no-cache`, `$PENUMBRA_CACHE_DIR`, `$XDG_CACHE_HOME/penumbra` or `~/.cache/penumbra`).
    ///
    /// The shader library is loaded lazily, so this does not fail today; a broken library
    /// module is reported by the first [`compile`](Self::compile) that needs the composer (or
    /// by [`load_library`](Self::load_library)).
    pub fn new() -> Result<ShaderCompiler, ShaderError> {
        Ok(ShaderCompiler::with_cache(CacheMode::process_default()))
    }

    /// A compiler with an explicit cache mode (tests, `--no-cache`).
    pub fn with_cache(mode: CacheMode) -> ShaderCompiler {
        let decorations = MODULES
            .iter()
            .filter_map(|(_, source)| import_path(source))
            .map(|name| (name.to_string(), Composer::decorated_name(Some(name), "")))
            .collect();
        ShaderCompiler {
            composer: None,
            decorations,
            cache: VariantCache::new(mode),
        }
    }

    /// The cache's root folder, `None` when the cache is disabled.
    pub fn cache_root(&self) -> Option<&std::path::Path> {
        self.cache.root()
    }

    /// Hits, misses, writes and where the time went since this compiler was created.
    pub fn cache_stats(&self) -> CacheStats {
        self.cache.stats
    }

    /// Whether the naga_oil composer (with the shader library) has been built.
    pub fn library_loaded(&self) -> bool {
        self.composer.is_some()
    }

    /// Builds the composer with every `penumbra::*` library module now, rather than on the
    /// first uncached variant.
    pub fn load_library(&mut self) -> Result<(), ShaderError> {
        self.composer().map(|_| ())
    }

    fn composer(&mut self) -> Result<&mut Composer, ShaderError> {
        let composer = match self.composer.take() {
            Some(composer) => composer,
            None => {
                let start = Instant::now();
                let composer = library_composer(&self.decorations)?;
                self.cache.stats.library_setup_time += start.elapsed();
                composer
            }
        };
        Ok(self.composer.insert(composer))
    }

    /// Compiles one variant of `pass`: the material declarations (`MaterialLayout::wgsl`) and the
    /// pass source, with shader defs = the key's keywords + the pass's `defines` + `extra_defines`
    /// (pipeline-derived defines such as `REVERSED_Z`, `SHADERGRAPH_PREVIEW`), each defined only
    /// when enabled. Errors carry the file, line:column in it and the keyword set.
    ///
    /// `REVERSED_Z` and the [`derived_defines`] are always added (see [`variant_defines`]).
    /// The vertex entry point, and the fragment one when the pass has one, must exist with the
    /// right stage.
    pub fn compile(
        &mut self,
        asset: &ShaderAsset,
        pass: &PassDesc,
        key: &VariantKey,
        extra_defines: &[&str],
    ) -> Result<CompiledVariant, ShaderError> {
        let keywords = key.keywords().join(" ");
        // Normalise line ends exactly as naga_oil does, so our line counts match its offsets.
        let mut composed = pass.source.replace("\r\n", "\n").replace('\r', "\n");
        let pass_lines = composed.lines().count();
        if !composed.is_empty() && !composed.ends_with('\n') {
            composed.push('\n');
        }
        composed.push_str(&MaterialLayout::of(asset).wgsl(asset));

        let pass_file = match &pass.source_path {
            Some(path) => path.display().to_string(),
            None => format!("{} / pass {} (generated WGSL)", asset.name, pass.name),
        };
        let material_file = match &asset.source {
            Some(path) => format!("{} (generated material declarations)", path.display()),
            None => format!("{} (generated material declarations)", asset.name),
        };
        let defines: Vec<String> = variant_defines(pass, key, extra_defines)
            .into_iter()
            .collect();
        let shader_defs: HashMap<String, ShaderDefValue> = defines
            .iter()
            .map(|name| (name.clone(), ShaderDefValue::Bool(true)))
            .collect();
        let entry = EntryKey::new(KeyParts {
            shader: &asset.name,
            pass: &pass.name,
            vertex_entry: &pass.vertex_entry,
            fragment_entry: pass.fragment_entry.as_deref(),
            keywords: key.keywords(),
            defines: &defines,
            composed: &composed,
        });
        if let Some((module, info)) = self.cache.load(&entry) {
            // Stored only after these checks passed; checked again as they cost nothing.
            let entries_ok =
                module_has_entry(&module, &pass.vertex_entry, naga::ShaderStage::Vertex)
                    && pass
                        .fragment_entry
                        .as_deref()
                        .is_none_or(|f| module_has_entry(&module, f, naga::ShaderStage::Fragment));
            if entries_ok {
                return Ok(CompiledVariant { module, info });
            }
            self.cache.stats.hits -= 1;
            self.cache.stats.rejected += 1;
        }

        self.check_imports(pass, &pass_file, &keywords)?;
        let composer = self.composer()?;
        let start = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| {
            composer
                .make_naga_module(NagaModuleDescriptor {
                    source: &composed,
                    file_path: &pass_file,
                    shader_type: ShaderType::Wgsl,
                    shader_defs,
                    additional_imports: &[],
                })
                // Boxed: ComposerError is large and the closure's result travels through catch_unwind.
                .map_err(Box::new)
        }));
        let module = match result {
            Ok(Ok(module)) => module,
            Ok(Err(e)) => {
                let top = TopLevel {
                    pass_file: pass_file.clone(),
                    material_file,
                    pass_lines,
                    composed: &composed,
                };
                // Built by `self.composer()` above.
                #[allow(clippy::expect_used)]
                let composer = self.composer.as_ref().expect("built above");
                return Err(wgsl_error(
                    composer,
                    &self.decorations,
                    &e,
                    Some(&top),
                    &pass.name,
                    &keywords,
                ));
            }
            Err(panic) => {
                // naga_oil has internal unwraps; a bad shader must still be an error, and the
                // composer may be half-updated, so the next variant builds a fresh one.
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".to_string());
                self.composer = None;
                return Err(ShaderError::Wgsl {
                    file: pass_file,
                    location: None,
                    pass: pass.name.clone(),
                    keywords,
                    message: format!(
                        "naga_oil failed internally while composing this shader ({what}); simplify the \
                         construct it chokes on or report it with this shader attached"
                    ),
                });
            }
        };

        let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities())
            .validate(&module)
            .map_err(|e| ShaderError::Wgsl {
                file: pass_file.clone(),
                location: None,
                pass: pass.name.clone(),
                keywords: keywords.clone(),
                message: self.undecorate(&error_chain(e.as_inner())),
            })?;

        check_entry_point(
            &module,
            pass,
            &pass_file,
            &keywords,
            &pass.vertex_entry,
            naga::ShaderStage::Vertex,
        )?;
        if let Some(fragment) = &pass.fragment_entry {
            check_entry_point(
                &module,
                pass,
                &pass_file,
                &keywords,
                fragment,
                naga::ShaderStage::Fragment,
            )?;
        }
        self.cache.stats.compose_time += start.elapsed();
        self.cache.store(&entry, &module, &info);
        Ok(CompiledVariant { module, info })
    }

    /// Compiles every declared variant of every pass ([`PassDesc::declared_variants`]), as
    /// `penumbra check` does; returns (pass index, key, variant) in pass then variant order.
    pub fn compile_all(
        &mut self,
        asset: &ShaderAsset,
        extra_defines: &[&str],
    ) -> Result<Vec<(usize, VariantKey, CompiledVariant)>, ShaderError> {
        let mut out = Vec::new();
        for (index, pass) in asset.passes.iter().enumerate() {
            for key in pass.declared_variants() {
                let compiled = self.compile(asset, pass, &key, extra_defines)?;
                out.push((index, key, compiled));
            }
        }
        Ok(out)
    }

    /// Every `#import` must name a library module. naga_oil only resolves imports whose items
    /// are used, so without this a misspelt module surfaces later as a confusing "no definition
    /// in scope" (or not at all).
    fn check_imports(
        &self,
        pass: &PassDesc,
        file: &str,
        keywords: &str,
    ) -> Result<(), ShaderError> {
        let modules: Vec<&str> = self.decorations.iter().map(|(m, _)| m.as_str()).collect();
        let mut offset = 0;
        for line in pass.source.split_inclusive('\n') {
            let start = offset;
            offset += line.len();
            let trimmed = line.trim_start();
            let Some(rest) = trimmed.strip_prefix("#import") else {
                continue;
            };
            let rest = rest.trim();
            if rest.starts_with('"') {
                continue;
            }
            let path = rest
                .split(|c: char| c.is_whitespace() || c == '{')
                .next()
                .unwrap_or("");
            let known = if rest[path.len()..].trim_start().starts_with('{') {
                // `#import penumbra::{lighting::x, ..}`: the prefix must lead to some module.
                let prefix = path.trim_end_matches("::");
                modules
                    .iter()
                    .any(|m| *m == prefix || m.starts_with(&format!("{prefix}::")))
            } else {
                modules
                    .iter()
                    .any(|m| path == *m || path.starts_with(&format!("{m}::")))
            };
            if !known {
                let column = line.len() - trimmed.len() + "#import".len() + 2;
                let (line_number, _) = line_col(&pass.source, start);
                return Err(ShaderError::Wgsl {
                    file: file.to_string(),
                    location: Some((line_number, column)),
                    pass: pass.name.clone(),
                    keywords: keywords.to_string(),
                    message: format!(
                        "`#import {path}` names no library module; the modules are {} (docs/shader-library.md)",
                        modules.join(", ")
                    ),
                });
            }
        }
        Ok(())
    }

    fn undecorate(&self, text: &str) -> String {
        undecorate(&self.decorations, text)
    }
}

/// Replaces naga_oil's decorated names (`nameX_naga_oil_mod_X...X`) with `module::name`.
fn undecorate(decorations: &[(String, String)], text: &str) -> String {
    let mut out = text.to_string();
    for (module, decoration) in decorations {
        while let Some(at) = out.find(decoration.as_str()) {
            let start = out[..at]
                .char_indices()
                .rev()
                .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
                .last()
                .map(|(i, _)| i)
                .unwrap_or(at);
            let item = out[start..at].to_string();
            out.replace_range(start..at + decoration.len(), &format!("{module}::{item}"));
        }
    }
    out
}

/// Removes every naga_oil decoration from `text` (for aligning columns with the original line).
fn strip_decorations(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(DECORATION_PRE) {
        out.push_str(&rest[..at]);
        let after = &rest[at + DECORATION_PRE.len()..];
        let run = after.len()
            - after
                .trim_start_matches(|c: char| c.is_ascii_uppercase() || c.is_ascii_digit())
                .len();
        // The encoded module name is [A-Z2-7]* and the closing `X` is the run's last X.
        match after[..run].rfind('X') {
            Some(close) => rest = &after[close + 1..],
            None => {
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// 1-based column in `original` of the end of `preprocessed_prefix`, a prefix of naga_oil's
/// version of the same line (which may have imported names decorated and `module::` paths
/// dropped): strip the decorations and match the rest as a subsequence of the original.
fn original_column(preprocessed_prefix: &str, original: &str) -> usize {
    let stripped: Vec<char> = strip_decorations(preprocessed_prefix).chars().collect();
    let mut consumed = 0;
    let mut matched = 0;
    for c in original.chars() {
        if matched == stripped.len() {
            break;
        }
        consumed += 1;
        if c == stripped[matched] {
            matched += 1;
        }
    }
    if matched < stripped.len() {
        return stripped.len() + 1;
    }
    consumed + 1
}

/// An error and its `source()` chain, joined with ": ".
fn error_chain(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(s) = source {
        let text = s.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        source = s.source();
    }
    message
}

/// The byte offset, in naga_oil's error source text, that an error points at.
fn error_offset(err: &ComposerError) -> Option<usize> {
    let offset = err.source.offset();
    let local = |start: usize| (start & ((1 << SPAN_SHIFT) - 1)).saturating_sub(offset);
    match &err.inner {
        ComposerErrorInner::WgslParseError(e) => e
            .labels()
            .next()
            .and_then(|(s, _)| s.to_range())
            .map(|r| local(r.start)),
        ComposerErrorInner::ShaderValidationError(v)
        | ComposerErrorInner::HeaderValidationError(v) => {
            // Spans run from the innermost (the expression) to the outermost (the function);
            // naga_oil picks the source file from the last, so use the first in that file.
            let spans: Vec<usize> = v
                .spans()
                .filter_map(|(s, _)| s.to_range())
                .map(|r| r.start)
                .collect();
            let module = spans.last()? >> SPAN_SHIFT;
            spans
                .iter()
                .find(|s| *s >> SPAN_SHIFT == module)
                .map(|s| local(*s))
        }
        ComposerErrorInner::InvalidIdentifier { at, .. } => at.to_range().map(|r| local(r.start)),
        ComposerErrorInner::DecorationInSource(range) => Some(range.start),
        ComposerErrorInner::ImportNotFound(_, pos)
        | ComposerErrorInner::ImportParseError(_, pos)
        | ComposerErrorInner::NotEnoughEndIfs(pos)
        | ComposerErrorInner::TooManyEndIfs(pos)
        | ComposerErrorInner::ElseWithoutCondition(pos)
        | ComposerErrorInner::UnknownShaderDef { pos, .. }
        | ComposerErrorInner::UnknownShaderDefOperator { pos, .. }
        | ComposerErrorInner::InvalidShaderDefComparisonValue { pos, .. }
        | ComposerErrorInner::OverrideNotVirtual { pos, .. }
        | ComposerErrorInner::InvalidShaderDefDefinitionValue { pos, .. }
        | ComposerErrorInner::DefineInModule(pos)
        | ComposerErrorInner::GlslInvalidVersion(pos) => Some(*pos),
        _ => None,
    }
}

/// naga / naga_oil's message for an error, with a fix for the common cases.
fn error_message(decorations: &[(String, String)], err: &ComposerError) -> String {
    let mut message = match &err.inner {
        ComposerErrorInner::WgslParseError(e) => {
            let mut m = e.message().to_string();
            let labels: Vec<&str> = e
                .labels()
                .map(|(_, l)| l)
                .filter(|l| !l.is_empty())
                .collect();
            if !labels.is_empty() {
                m.push_str(&format!(" ({})", labels.join("; ")));
            }
            for note in e.notes() {
                m.push_str(&format!("; {note}"));
            }
            m
        }
        ComposerErrorInner::ShaderValidationError(v)
        | ComposerErrorInner::HeaderValidationError(v) => {
            let mut m = error_chain(v.as_inner());
            if let Some((_, label)) = v.spans().next() {
                if !label.is_empty() {
                    m.push_str(&format!(" (at {label})"));
                }
            }
            m
        }
        other => other.to_string(),
    };
    message = undecorate(decorations, &message);
    let modules: Vec<&str> = decorations.iter().map(|(m, _)| m.as_str()).collect();
    match &err.inner {
        ComposerErrorInner::ImportNotFound(..) => message.push_str(&format!(
            ". Check the #import path; the library modules are {}",
            modules.join(", ")
        )),
        ComposerErrorInner::UnknownShaderDef { .. } => message.push_str(
            ". `#if NAME == value` needs NAME defined; test keywords with `#ifdef NAME` / `#ifndef NAME`",
        ),
        _ if message.contains("no definition in scope") => message.push_str(
            ". If it comes from the shader library, import it, e.g. `#import penumbra::lighting::{fragment_blinn_phong}` \
             (docs/shader-library.md lists every function)",
        ),
        _ => {}
    }
    message
}

/// Converts a naga_oil error into a [`ShaderError::Wgsl`] naming the file and line:column the
/// user has to edit.
fn wgsl_error(
    composer: &Composer,
    decorations: &[(String, String)],
    err: &ComposerError,
    top: Option<&TopLevel<'_>>,
    pass: &str,
    keywords: &str,
) -> ShaderError {
    let is_top_level = matches!(err.source, ErrSource::Constructing { .. });
    let raw_path = err.source.path(composer).clone();
    let text = err.source.source(composer);
    let location = error_offset(err).map(|offset| {
        let (line, _) = line_col(&text, offset);
        let line_start = text[..offset.min(text.len())]
            .rfind('\n')
            .map(|i| i + 1)
            .unwrap_or(0);
        let mut end = offset.min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let prefix = &text[line_start..end];
        // The same line in the file as the user wrote it.
        let original_text: Option<&str> = if is_top_level {
            top.map(|t| t.composed)
        } else {
            MODULES
                .iter()
                .find(|(file, _)| module_path(file) == raw_path)
                .map(|(_, source)| *source)
        };
        let column = match original_text.and_then(|t| t.lines().nth(line - 1)) {
            Some(original) => original_column(prefix, original),
            None => strip_decorations(prefix).chars().count() + 1,
        };
        (line, column)
    });
    // An unclosed `#ifdef` is reported at the end of the composed source, i.e. inside the
    // material block; point at the directive that is missing its `#endif` instead.
    if let (ComposerErrorInner::NotEnoughEndIfs(_), true, Some(top)) =
        (&err.inner, is_top_level, top)
    {
        if let Some((line, column, directive)) = unclosed_directive(
            &top.composed
                .lines()
                .take(top.pass_lines)
                .collect::<Vec<_>>(),
        ) {
            return ShaderError::Wgsl {
                file: top.pass_file.clone(),
                location: Some((line, column)),
                pass: pass.to_string(),
                keywords: keywords.to_string(),
                message: format!("`{directive}` has no matching `#endif`; add one where the conditional code ends"),
            };
        }
    }
    let (file, location) = match (is_top_level, top, location) {
        (true, Some(top), Some((line, column))) if line > top.pass_lines => (
            top.material_file.clone(),
            Some((line - top.pass_lines, column)),
        ),
        (true, Some(top), location) => (top.pass_file.clone(), location),
        (_, _, location) => (raw_path, location),
    };
    ShaderError::Wgsl {
        file,
        location,
        pass: pass.to_string(),
        keywords: keywords.to_string(),
        message: error_message(decorations, err),
    }
}

/// The innermost `#ifdef` / `#ifndef` / `#if` left open at the end of `lines`:
/// (1-based line, column, directive text).
fn unclosed_directive(lines: &[&str]) -> Option<(usize, usize, String)> {
    let mut open: Vec<(usize, usize, String)> = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let trimmed = line.trim_start();
        let column = line.len() - trimmed.len() + 1;
        let word = trimmed.split_whitespace().next().unwrap_or("");
        match word {
            "#ifdef" | "#ifndef" | "#if" => {
                open.push((i + 1, column, trimmed.trim_end().to_string()))
            }
            "#endif" => {
                open.pop();
            }
            _ => {}
        }
    }
    open.pop()
}

fn stage_name(stage: naga::ShaderStage) -> &'static str {
    match stage {
        naga::ShaderStage::Vertex => "vertex",
        naga::ShaderStage::Fragment => "fragment",
        naga::ShaderStage::Compute => "compute",
        _ => "other",
    }
}

/// Whether `module` has entry point `name` with `stage`.
fn module_has_entry(module: &naga::Module, name: &str, stage: naga::ShaderStage) -> bool {
    module
        .entry_points
        .iter()
        .any(|e| e.name == name && e.stage == stage)
}

/// The entry point must exist with the stage the pass uses it for.
fn check_entry_point(
    module: &naga::Module,
    pass: &PassDesc,
    file: &str,
    keywords: &str,
    name: &str,
    stage: naga::ShaderStage,
) -> Result<(), ShaderError> {
    let found = module.entry_points.iter().find(|e| e.name == name);
    if found.is_some_and(|e| e.stage == stage) {
        return Ok(());
    }
    let list: Vec<String> = module
        .entry_points
        .iter()
        .map(|e| format!("`{}` ({})", e.name, stage_name(e.stage)))
        .collect();
    let list = if list.is_empty() {
        "none".to_string()
    } else {
        list.join(", ")
    };
    let wanted = stage_name(stage);
    let message = match found {
        Some(e) => format!(
            "entry point `{name}` is a {} entry point, but pass `{}` uses it as its {wanted} stage; mark it \
             @{wanted} or name the right function in the .shader.toml (entry points found: {list})",
            stage_name(e.stage),
            pass.name
        ),
        None => format!(
            "pass `{}` wants the {wanted} entry point `{name}`, which the shader does not define; add \
             `@{wanted} fn {name}(...)` or set `{wanted} = \"...\"` in the .shader.toml to one of the entry \
             points found: {list}",
            pass.name
        ),
    };
    // Point at the function when it exists with the wrong stage.
    let location = pass
        .source
        .find(&format!("fn {name}("))
        .or_else(|| pass.source.find(&format!("fn {name} (")))
        .map(|offset| line_col(&pass.source, offset));
    Err(ShaderError::Wgsl {
        file: file.to_string(),
        location: if found.is_some() { location } else { None },
        pass: pass.name.clone(),
        keywords: keywords.to_string(),
        message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::asset::LightMode;

    fn lit() -> ShaderAsset {
        ShaderAsset::builtin("lit").unwrap()
    }

    /// Unit tests compose every variant (tests/variant_cache.rs covers the disk cache).
    fn compiler() -> ShaderCompiler {
        ShaderCompiler::with_cache(CacheMode::Disabled)
    }

    fn wgsl_err(
        r: Result<CompiledVariant, ShaderError>,
    ) -> (String, Option<(usize, usize)>, String, String) {
        match r {
            Err(ShaderError::Wgsl {
                file,
                location,
                keywords,
                message,
                ..
            }) => (file, location, keywords, message),
            Err(other) => panic!("expected a WGSL error, got {other}"),
            Ok(_) => panic!("expected a WGSL error, compiled fine"),
        }
    }

    #[test]
    fn my_lit_compiles_in_every_variant() {
        let asset = lit();
        let mut compiler = compiler();
        let forward = asset.pass(LightMode::ForwardLit).unwrap();
        let variants = forward.declared_variants();
        // 3 shadow modes x soft x the cluster loop x additional-light shadows x SSAO.
        assert_eq!(variants.len(), 48);
        for key in &variants {
            let compiled = compiler
                .compile(&asset, forward, key, &[])
                .unwrap_or_else(|e| panic!("variant [{key}] failed: {e}"));
            let names: Vec<&str> = compiled
                .module
                .entry_points
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            assert!(
                names.contains(&"vertex") && names.contains(&"fragment"),
                "{names:?}"
            );
        }
        let caster = asset.pass(LightMode::ShadowCaster).unwrap();
        assert_eq!(caster.declared_variants(), vec![VariantKey::default()]);
        let compiled = compiler
            .compile(&asset, caster, &VariantKey::default(), &[])
            .unwrap();
        assert!(compiled
            .module
            .entry_points
            .iter()
            .all(|e| e.stage == naga::ShaderStage::Vertex));
        // 48 ForwardLit, the ShadowCaster and the generated DepthNormals.
        assert_eq!(compiler.compile_all(&asset, &[]).unwrap().len(), 50);
    }

    #[test]
    fn every_variant_passes_the_backends() {
        // What wgpu does next: SPIR-V (Vulkan), MSL (Metal), and a WGSL round trip (export).
        let asset = lit();
        let mut compiler = compiler();
        for (pass, key, compiled) in compiler.compile_all(&asset, &[]).unwrap() {
            let what = format!("{} [{key}]", asset.passes[pass].name);
            naga::back::spv::write_vec(&compiled.module, &compiled.info, &Default::default(), None)
                .unwrap_or_else(|e| panic!("{what}: SPIR-V: {e}"));
            // MSL 2.1, as wgpu's Metal backend (instance ids need 1.2 or later).
            naga::back::msl::write_string(
                &compiled.module,
                &compiled.info,
                &naga::back::msl::Options {
                    lang_version: (2, 1),
                    ..Default::default()
                },
                &Default::default(),
            )
            .unwrap_or_else(|e| panic!("{what}: MSL: {e}"));
            let wgsl = naga::back::wgsl::write_string(
                &compiled.module,
                &compiled.info,
                naga::back::wgsl::WriterFlags::empty(),
            )
            .unwrap_or_else(|e| panic!("{what}: WGSL out: {e}"));
            let reparsed = naga::front::wgsl::parse_str(&wgsl)
                .unwrap_or_else(|e| panic!("{what}: {}", e.emit_to_string(&wgsl)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities())
                .validate(&reparsed)
                .unwrap_or_else(|e| panic!("{what}: re-validate: {e}"));
        }
    }

    #[test]
    fn every_library_function_validates() {
        // A shader that calls every library function, with every define on, so functions my_lit
        // does not reach are composed and validated too.
        let source = r#"
#import penumbra::transforms as t
#import penumbra::shadows as s
#import penumbra::lighting as l

@vertex
fn vertex(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @location(3) tangent: vec4<f32>) -> @builtin(position) vec4<f32> {
    let inputs = t::get_vertex_position_inputs(p);
    let frame_inputs = t::get_vertex_normal_inputs(n, tangent);
    let d = t::object_to_world_direction(n) + t::world_to_view(p) + frame_inputs.bitangent_ws;
    return t::object_to_clip(p) + inputs.position_ndc + s::shadow_caster_clip_position(d, n);
}

@fragment
fn fragment(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = frag.xyz;
    let coord = s::transform_world_to_shadow_coord(p);
    let a = s::main_light_shadow(coord, p) + s::main_light_realtime_shadow(coord)
        + s::sample_shadowmap_filtered_low(coord) + s::sample_shadowmap_filtered_medium(coord)
        + s::sample_shadowmap_filtered_high(coord) + s::sample_shadowmap_hard(coord);
    let light = l::get_main_light(coord);
    let spec = l::lighting_specular(light.color, light.direction, p, t::world_space_view_direction(p), vec4(1.0), 0.5);
    let lambert = l::lighting_lambert(light.color, light.direction, p) + l::ambient_gradient(p);
    var input: l::InputData;
    input.position_ws = p;
    input.normal_ws = p;
    input.view_direction_ws = p;
    input.shadow_coord = coord;
    return l::fragment_blinn_phong(input, l::default_surface_data()) + vec4(spec + lambert + s::cascade_debug_color(p), a);
}
"#;
        let mut asset = lit();
        asset.passes.truncate(1);
        let pass = &mut asset.passes[0];
        pass.source = source.to_string();
        pass.keywords.defines = vec!["_SPECULAR_COLOR".into()];
        let pass = asset.passes[0].clone();
        let mut compiler = compiler();
        for key in [
            VariantKey::new(["_MAIN_LIGHT_SHADOWS_CASCADE", "_SHADOWS_SOFT"]),
            VariantKey::new(["_MAIN_LIGHT_SHADOWS"]),
            VariantKey::default(),
        ] {
            let compiled = compiler
                .compile(&asset, &pass, &key, &["SHADERGRAPH_PREVIEW"])
                .unwrap_or_else(|e| panic!("{e}"));
            naga::back::spv::write_vec(&compiled.module, &compiled.info, &Default::default(), None)
                .unwrap_or_else(|e| panic!("[{key}]: SPIR-V: {e}"));
        }
    }

    #[test]
    fn defines_are_only_the_enabled_ones() {
        let asset = lit();
        let pass = asset.pass(LightMode::ForwardLit).unwrap();
        let defs = variant_defines(
            pass,
            &VariantKey::new(["_MAIN_LIGHT_SHADOWS_CASCADE"]),
            &["SHADERGRAPH_PREVIEW"],
        );
        let defs: Vec<&str> = defs.iter().map(String::as_str).collect();
        assert_eq!(
            defs,
            [
                "MAIN_LIGHT_SHADOWS_ANY",
                "REVERSED_Z",
                "SHADERGRAPH_PREVIEW",
                "_MAIN_LIGHT_SHADOWS_CASCADE",
                "_SPECULAR_COLOR"
            ]
        );
        let defs = variant_defines(pass, &VariantKey::default(), &[]);
        assert!(!defs.contains("MAIN_LIGHT_SHADOWS_ANY") && !defs.contains("_SHADOWS_SOFT"));
    }

    #[test]
    fn keywords_change_the_module() {
        // _SPECULAR_COLOR off and on must give different code: proves defs reach library modules.
        let mut asset = lit();
        let mut compiler = compiler();
        let pass = asset.pass(LightMode::ForwardLit).unwrap().clone();
        let with = compiler
            .compile(&asset, &pass, &VariantKey::default(), &[])
            .unwrap();
        asset.passes[0].keywords.defines.clear();
        let pass = asset.passes[0].clone();
        let without = compiler
            .compile(&asset, &pass, &VariantKey::default(), &[])
            .unwrap();
        let count = |m: &naga::Module| m.functions.iter().count();
        assert!(count(&with.module) > count(&without.module));
    }

    #[test]
    fn syntax_error_reports_its_line_in_the_pass_file() {
        let mut asset = lit();
        let mut pass = asset.pass(LightMode::ForwardLit).unwrap().clone();
        let mut lines: Vec<String> = pass.source.lines().map(str::to_string).collect();
        let target = lines
            .iter()
            .position(|l| l.contains("input_data.normal_ws ="))
            .unwrap();
        lines[target] = "    let broken = ;".to_string();
        pass.source = lines.join("\n");
        asset.passes[0] = pass.clone();
        let mut compiler = compiler();
        let key = VariantKey::new(["_MAIN_LIGHT_SHADOWS"]);
        let (file, location, keywords, message) =
            wgsl_err(compiler.compile(&asset, &pass, &key, &[]));
        assert!(file.ends_with("my_lit_forward.wgsl"), "{file}");
        assert_eq!(location, Some((target + 1, 18)), "{message}");
        assert_eq!(keywords, "_MAIN_LIGHT_SHADOWS");
        // The compiler still works after an error.
        let good = asset.pass(LightMode::ShadowCaster).unwrap();
        compiler
            .compile(&asset, good, &VariantKey::default(), &[])
            .unwrap();
    }

    #[test]
    fn type_error_after_imports_reports_the_right_column() {
        let asset = lit();
        let mut pass = asset.pass(LightMode::ShadowCaster).unwrap().clone();
        let line = "    let wrong: f32 = object_to_world_position(input.position_os);";
        let mut lines: Vec<String> = pass.source.lines().map(str::to_string).collect();
        let at = lines
            .iter()
            .position(|l| l.contains("let normal_ws"))
            .unwrap();
        lines.insert(at, line.to_string());
        pass.source = lines.join("\n");
        let mut compiler = compiler();
        let (file, location, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        assert!(file.ends_with("my_lit_shadow_caster.wgsl"), "{file}");
        let (l, _) = location.unwrap_or_else(|| panic!("no location: {message}"));
        assert_eq!(l, at + 1, "{message}");
        assert!(!message.contains(DECORATION_PRE), "{message}");
    }

    #[test]
    fn unknown_identifier_suggests_import() {
        let asset = lit();
        let mut pass = asset.pass(LightMode::ShadowCaster).unwrap().clone();
        pass.source = pass.source.replace(
            "shadow_caster_clip_position(position_ws",
            "shadow_caster_clip_positio(position_ws",
        );
        let mut compiler = compiler();
        let (_, location, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        assert!(location.is_some(), "{message}");
        assert!(message.contains("#import"), "{message}");
    }

    #[test]
    fn missing_import_module_lists_the_library() {
        let asset = lit();
        let mut pass = asset.pass(LightMode::ShadowCaster).unwrap().clone();
        pass.source = format!("#import penumbra::nothing\n{}", pass.source);
        let mut compiler = compiler();
        let (_, location, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        assert_eq!(location, Some((1, 9)), "{message}");
        assert!(message.contains("penumbra::lighting"), "{message}");
    }

    #[test]
    fn missing_entry_point_is_named() {
        let mut asset = lit();
        asset.passes[0].fragment_entry = Some("frag_main".into());
        let pass = asset.passes[0].clone();
        let mut compiler = compiler();
        let (_, _, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        assert!(
            message.contains("`frag_main`") && message.contains("`fragment` (fragment)"),
            "{message}"
        );
        assert!(message.contains("ForwardLit"), "{message}");

        asset.passes[0].fragment_entry = Some("vertex".into());
        let pass = asset.passes[0].clone();
        let (_, location, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        assert!(message.contains("is a vertex entry point"), "{message}");
        assert!(location.is_some());
    }

    #[test]
    fn material_block_errors_name_the_generated_block() {
        let mut asset = lit();
        let mut pass = asset.pass(LightMode::ShadowCaster).unwrap().clone();
        // A user struct with the generated struct's name collides in the material block.
        pass.source
            .push_str("\nstruct MaterialProperties { x: f32 }\n");
        asset.passes[1] = pass.clone();
        let mut compiler = compiler();
        let (file, location, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        // naga reports the second definition, which is the generated one (line 2 of the block).
        assert!(
            file.contains("generated material declarations"),
            "{file}: {message}"
        );
        assert_eq!(location.map(|l| l.0), Some(2), "{message}");
        assert!(message.contains("MaterialProperties"), "{message}");
    }

    #[test]
    fn unclosed_ifdef_points_at_the_directive() {
        let asset = lit();
        let mut pass = asset.pass(LightMode::ShadowCaster).unwrap().clone();
        pass.source = pass.source.replacen("@vertex", "#ifdef _FOO\n@vertex", 1);
        let line = pass
            .source
            .lines()
            .position(|l| l == "#ifdef _FOO")
            .unwrap()
            + 1;
        let mut compiler = compiler();
        let (file, location, _, message) =
            wgsl_err(compiler.compile(&asset, &pass, &VariantKey::default(), &[]));
        assert!(file.ends_with("my_lit_shadow_caster.wgsl"), "{file}");
        assert_eq!(location, Some((line, 1)), "{message}");
        assert!(message.contains("#endif"), "{message}");
    }

    #[test]
    fn typical_mistakes_point_at_the_edited_line() {
        // (original text, broken text, expected column of the error on that line)
        let cases = [
            ("material._Smoothness;", "material._Smoothnes;", 35),
            (
                "normalize(input.normal_ws)",
                "normalize(input.normal_ws, 1.0)",
                28,
            ),
            ("let color_sample =", "let color_sample: f32 =", 9),
            (
                "transform_world_to_shadow_coord(input",
                "transform_world_to_shadow_coords(input",
                31,
            ),
        ];
        let asset = lit();
        let mut compiler = compiler();
        let forward = asset.pass(LightMode::ForwardLit).unwrap();
        let key = VariantKey::new(["_MAIN_LIGHT_SHADOWS_CASCADE"]);
        for (from, to, column) in cases {
            let mut pass = forward.clone();
            let line = pass.source.lines().position(|l| l.contains(from)).unwrap() + 1;
            pass.source = pass.source.replacen(from, to, 1);
            let (file, location, keywords, message) =
                wgsl_err(compiler.compile(&asset, &pass, &key, &[]));
            assert!(file.ends_with("my_lit_forward.wgsl"), "{to}: {file}");
            assert_eq!(location, Some((line, column)), "{to}: {message}");
            assert_eq!(keywords, "_MAIN_LIGHT_SHADOWS_CASCADE");
        }
    }

    #[test]
    fn strip_and_align_columns() {
        let decorated = format!(
            "    let x = fooX{}OBSXEZLVNVRHE3DJONKW4Z3FOMX(1.0);",
            "_naga_oil_mod_X"
        );
        assert_eq!(strip_decorations(&decorated), "    let x = foo(1.0);");
        let original = "    let x = lighting::foo(1.0);";
        let prefix_end = decorated.find("(1.0)").unwrap();
        assert_eq!(
            original_column(&decorated[..prefix_end], original),
            original.find("(1.0)").unwrap() + 1
        );
    }
}
