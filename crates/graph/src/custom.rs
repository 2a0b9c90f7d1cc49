//! Custom Function nodes: a WGSL function from a file next to the graph (file mode) or written
//! in the node (inline mode). Inputs are value parameters; outputs are `ptr<function, T>`
//! parameters (HLSL's `out`), in port order, inputs first.

use std::path::{Path, PathBuf};

use crate::error::{ErrorKind, GraphError};
use crate::format::{GraphDocument, RawNode};
use crate::nodes::{Code, NodeSpec, PortDefault, PortSpec, PortType, Settings};
use crate::types::{Value, ValueType};
use crate::FileSource;

/// Where a custom function's code comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum CustomSource {
    /// A `.wgsl` file (its text), included once per pass however many nodes use it.
    File {
        /// The file.
        path: PathBuf,
        /// Its contents.
        text: String,
    },
    /// A function body written in the node.
    Inline {
        /// The body (statements; outputs are written as `*Out = ...;`).
        body: String,
    },
}

/// A custom function as a node uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct CustomFunction {
    /// The first node that declared it (for messages).
    pub node: String,
    /// The WGSL function name.
    pub function: String,
    /// Input ports (name, type).
    pub inputs: Vec<(String, ValueType)>,
    /// Output ports (name, type).
    pub outputs: Vec<(String, ValueType)>,
    /// The code.
    pub source: CustomSource,
}

impl CustomFunction {
    /// A key identifying the emitted code: the file, or `inline:NAME`.
    pub fn key(&self) -> String {
        match &self.source {
            CustomSource::File { path, .. } => path.display().to_string(),
            CustomSource::Inline { .. } => format!("inline:{}", self.function),
        }
    }

    /// `#import` lines of a file, hoisted to the top of the generated source.
    pub fn imports(&self) -> Vec<String> {
        match &self.source {
            CustomSource::File { text, .. } => text
                .lines()
                .filter(|l| l.trim_start().starts_with("#import"))
                .map(|l| l.trim().to_string())
                .collect(),
            CustomSource::Inline { .. } => Vec::new(),
        }
    }

    /// The WGSL to include (a file without its `#import` lines, or the generated function).
    pub fn definition(&self) -> String {
        match &self.source {
            CustomSource::File { path, text } => {
                let mut out = format!(
                    "// ---- custom function file {} (used by node `{}`)\n",
                    path.display(),
                    self.node
                );
                for line in text.lines() {
                    if line.trim_start().starts_with("#import") {
                        out.push_str("// (import hoisted to the top)\n");
                    } else {
                        out.push_str(line);
                        out.push('\n');
                    }
                }
                out
            }
            CustomSource::Inline { body } => {
                let mut params: Vec<String> = self
                    .inputs
                    .iter()
                    .map(|(n, t)| format!("{n}: {}", t.wgsl()))
                    .collect();
                params.extend(
                    self.outputs
                        .iter()
                        .map(|(n, t)| format!("{n}: ptr<function, {}>", t.wgsl())),
                );
                let mut out = format!(
                    "// ---- inline custom function `{}` (node `{}`)\nfn {}({}) {{\n",
                    self.function,
                    self.node,
                    self.function,
                    params.join(", ")
                );
                for line in body.lines() {
                    out.push_str("    ");
                    out.push_str(line.trim_end());
                    out.push('\n');
                }
                out.push_str("}\n");
                out
            }
        }
    }

    /// Whether the code needs the fragment stage (implicit-LOD sampling or derivatives).
    pub fn fragment_only_reason(&self) -> Option<String> {
        let code = match &self.source {
            CustomSource::File { text, .. } => strip_comments(text),
            CustomSource::Inline { body } => strip_comments(body),
        };
        for token in [
            "textureSample(",
            "textureSampleBias(",
            "dpdx",
            "dpdy",
            "fwidth",
        ] {
            if code.contains(token) {
                return Some(format!(
                    "its WGSL uses `{}`, which only the fragment stage allows",
                    token.trim_end_matches('(')
                ));
            }
        }
        None
    }
}

/// Blanks out `//` and `/* */` comments with spaces (offsets and lines stay the same).
pub(crate) fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let bytes = text.as_bytes();
    let mut i = 0;
    let blank = |out: &mut String, c: char| out.push(if c == '\n' { '\n' } else { ' ' });
    while i < bytes.len() {
        if bytes[i] == b'/' && bytes.get(i + 1) == Some(&b'/') {
            while i < bytes.len() && bytes[i] != b'\n' {
                out.push(' ');
                i += 1;
            }
        } else if bytes[i] == b'/' && bytes.get(i + 1) == Some(&b'*') {
            out.push_str("  ");
            i += 2;
            while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                let Some(c) = text.get(i..).and_then(|t| t.chars().next()) else {
                    break;
                };
                blank(&mut out, c);
                for _ in 1..c.len_utf8() {
                    out.push(' ');
                }
                i += c.len_utf8();
            }
            if i < bytes.len() {
                out.push_str("  ");
            }
            i += 2;
        } else {
            let Some(c) = text.get(i..).and_then(|t| t.chars().next()) else {
                break;
            };
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// Normalizes a WGSL type for comparison: no spaces, `vec3f` -> `vec3<f32>`.
fn normalize_type(t: &str) -> String {
    let mut s: String = t.chars().filter(|c| !c.is_whitespace()).collect();
    for (short, long) in [
        ("vec2f", "vec2<f32>"),
        ("vec3f", "vec3<f32>"),
        ("vec4f", "vec4<f32>"),
        ("mat3x3f", "mat3x3<f32>"),
        ("mat4x4f", "mat4x4<f32>"),
    ] {
        // Replace whole tokens only.
        let mut out = String::new();
        let mut rest = s.as_str();
        while let Some(at) = rest.find(short) {
            let before_ok = rest[..at]
                .chars()
                .last()
                .is_none_or(|c| !c.is_alphanumeric() && c != '_');
            let after = &rest[at + short.len()..];
            let after_ok = after
                .chars()
                .next()
                .is_none_or(|c| !c.is_alphanumeric() && c != '_');
            out.push_str(&rest[..at]);
            out.push_str(if before_ok && after_ok { long } else { short });
            rest = after;
        }
        out.push_str(rest);
        s = out;
    }
    s
}

/// Splits a parameter list at top-level commas.
fn split_params(list: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut current = String::new();
    for c in list.chars() {
        match c {
            '<' | '(' => depth += 1,
            '>' | ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    if !current.trim().is_empty() {
        out.push(current);
    }
    out.into_iter()
        .map(|p| p.trim().to_string())
        .filter(|p| !p.is_empty())
        .collect()
}

/// Finds `fn name(...)` in WGSL and returns (parameter (name, type) list, return type, byte
/// offset of `fn`).
/// (parameters as (name, normalized type), return type, byte offset of `fn`).
pub(crate) type Signature = (Vec<(String, String)>, Option<String>, usize);

pub(crate) fn find_signature(text: &str, name: &str) -> Option<Signature> {
    let code = strip_comments(text);
    let mut from = 0;
    while let Some(at) = code[from..].find("fn ") {
        let start = from + at;
        from = start + 3;
        let before_ok = code[..start]
            .chars()
            .last()
            .is_none_or(|c| !c.is_alphanumeric() && c != '_');
        let rest = code[start + 3..].trim_start();
        if !before_ok || !rest.starts_with(name) {
            continue;
        }
        let after = rest[name.len()..].trim_start();
        let Some(params_start) = after.strip_prefix('(') else {
            continue;
        };
        // Matching parenthesis.
        let mut depth = 1;
        let mut end = None;
        for (i, c) in params_start.char_indices() {
            match c {
                '(' => depth += 1,
                ')' => {
                    depth -= 1;
                    if depth == 0 {
                        end = Some(i);
                        break;
                    }
                }
                _ => {}
            }
        }
        let end = end?;
        let params = split_params(&params_start[..end])
            .into_iter()
            .map(|p| match p.split_once(':') {
                Some((n, t)) => (
                    n.trim().trim_start_matches('@').to_string(),
                    normalize_type(t),
                ),
                None => (p.clone(), String::new()),
            })
            .collect();
        let tail = params_start[end + 1..].trim_start();
        let ret = tail
            .strip_prefix("->")
            .map(|r| normalize_type(r.split('{').next().unwrap_or("").trim()));
        return Some((params, ret, start));
    }
    None
}

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !name.starts_with("__")
}

/// Parses `input_ports` / `output_ports`.
fn ports(
    settings: &Settings<'_>,
    key: &str,
    outputs: bool,
) -> Result<Vec<(String, ValueType, Option<serde_json::Value>)>, String> {
    let Some(list) = settings.get(key) else {
        return Ok(Vec::new());
    };
    let Some(items) = list.as_array() else {
        return Err(format!(
            "setting `{key}` must be an array of {{\"name\": ..., \"type\": ...}}"
        ));
    };
    let mut out: Vec<(String, ValueType, Option<serde_json::Value>)> = Vec::new();
    for item in items {
        let name = item.get("name").and_then(|n| n.as_str());
        let ty = item.get("type").and_then(|t| t.as_str());
        let (Some(name), Some(ty)) = (name, ty) else {
            return Err(format!(
                "every `{key}` entry needs a string `name` and `type`, e.g. {{\"name\": \"WorldPos\", \"type\": \"vector3\"}}"
            ));
        };
        if let Some(extra) = item.as_object().and_then(|o| {
            o.keys()
                .find(|k| !matches!(k.as_str(), "name" | "type" | "default"))
        }) {
            return Err(format!(
                "`{key}` entry `{name}` has an unknown field `{extra}`"
            ));
        }
        let ty = ValueType::parse(ty).ok_or_else(|| {
            format!(
                "`{key}` entry `{name}` has type `{ty}`; expected one of {}",
                ValueType::ALL.map(|t| t.name()).join(", ")
            )
        })?;
        if outputs && (ty.is_handle()) {
            return Err(format!(
                "output port `{name}` is a {ty}; custom functions can only output values"
            ));
        }
        if out.iter().any(|(n, _, _)| n == name) {
            return Err(format!("port name `{name}` appears twice in `{key}`"));
        }
        out.push((name.to_string(), ty, item.get("default").cloned()));
    }
    Ok(out)
}

/// Builds a CustomFunction node's spec, reading its file through `files`.
pub fn build(
    node: &RawNode,
    doc: &GraphDocument,
    files: &dyn FileSource,
) -> Result<NodeSpec, GraphError> {
    let s = Settings::new(&node.settings);
    let err = |kind: ErrorKind, port: Option<&str>, message: String| {
        let mut e = GraphError::new(kind, &doc.path, message)
            .at_node(&node.id)
            .at(doc.node_location(&node.id));
        if let Some(p) = port {
            e = e.at_port(p);
        }
        e
    };
    let invalid = |message: String| err(ErrorKind::Invalid, None, message);
    let has_file = s.get("file").is_some();
    let default_mode = if has_file { "file" } else { "inline" };
    let mode = s
        .choice("mode", &["file", "inline"], default_mode)
        .map_err(invalid)?;
    let function = s
        .required_string("function", "\"FunctionName\"")
        .map_err(|m| err(ErrorKind::CustomFunction, None, m))?
        .to_string();
    if !is_identifier(&function) {
        return Err(err(
            ErrorKind::CustomFunction,
            None,
            format!("function name `{function}` is not a WGSL identifier (letters, digits, `_`)"),
        ));
    }
    let inputs = ports(&s, "input_ports", false).map_err(invalid)?;
    let outputs = ports(&s, "output_ports", true).map_err(invalid)?;
    if outputs.is_empty() {
        return Err(err(
            ErrorKind::CustomFunction,
            None,
            "a custom function needs at least one output in `output_ports`".into(),
        ));
    }
    let source = if mode == "file" {
        let file = s
            .required_string("file", "\"my_function.wgsl\"")
            .map_err(|m| err(ErrorKind::CustomFunction, None, m))?;
        let path = crate::normalize_path(&doc.dir().join(file));
        let text = files.read(&path).map_err(|e| {
            err(
                ErrorKind::CustomFunction,
                None,
                format!(
                    "cannot read custom function file `{}` ({e}); the path is relative to the graph file",
                    path.display()
                ),
            )
        })?;
        CustomSource::File { path, text }
    } else {
        let body = s
            .required_string("body", "\"*Out = In * 2.0;\"")
            .map_err(|m| err(ErrorKind::CustomFunction, None, m))?;
        for (name, _, _) in inputs.iter().chain(&outputs) {
            if !is_identifier(name) {
                return Err(err(
                    ErrorKind::CustomFunction,
                    Some(name),
                    format!("inline functions use port names as parameter names, and `{name}` is not a WGSL identifier"),
                ));
            }
        }
        CustomSource::Inline {
            body: body.to_string(),
        }
    };
    let custom = CustomFunction {
        node: node.id.clone(),
        function: function.clone(),
        inputs: inputs.iter().map(|(n, t, _)| (n.clone(), *t)).collect(),
        outputs: outputs.iter().map(|(n, t, _)| (n.clone(), *t)).collect(),
        source,
    };
    if let CustomSource::File { path, text } = &custom.source {
        check_signature(&custom, path, text).map_err(|(message, location)| GraphError {
            kind: ErrorKind::CustomFunction,
            file: doc.path.clone(),
            location: doc.node_location(&node.id),
            node: Some(node.id.clone()),
            port: None,
            message: match location {
                Some((l, c)) => format!("{message} ({}:{l}:{c})", path.display()),
                None => message,
            },
        })?;
    }
    let mut in_ports = Vec::new();
    for (name, ty, default) in &inputs {
        let default = match (ty, default) {
            (t, _) if t.is_handle() => PortDefault::Required,
            (t, Some(v)) => PortDefault::Value(
                Value::from_json(v, *t)
                    .map_err(|m| err(ErrorKind::Invalid, Some(name), format!("default: {m}")))?,
            ),
            (ValueType::Boolean, None) => PortDefault::Value(Value::Boolean(false)),
            (ValueType::Gradient, None) => PortDefault::Value(Value::Gradient(Default::default())),
            (t, None) if t.is_matrix() => {
                PortDefault::Value(Value::matrix(t.matrix_dim().unwrap_or(4), &|_, _| 0.0))
            }
            (t, None) => PortDefault::Value(Value::splat(*t, 0.0)),
        };
        in_ports.push(PortSpec::new(name, PortType::Fixed(*ty), default));
    }
    let out_ports = outputs
        .iter()
        .map(|(n, t, _)| PortSpec::new(n, PortType::Fixed(*t), PortDefault::Required))
        .collect();
    let fragment_only = custom.fragment_only_reason();
    let mut spec = NodeSpec::new(
        in_ports,
        out_ports,
        Code::Custom(std::sync::Arc::new(custom)),
    );
    spec.fragment_only = fragment_only;
    Ok(spec)
}

/// Checks that the file defines the function with the declared ports' parameter types.
fn check_signature(
    custom: &CustomFunction,
    path: &Path,
    text: &str,
) -> Result<(), (String, Option<(usize, usize)>)> {
    let name = &custom.function;
    let Some((params, ret, offset)) = find_signature(text, name) else {
        let mut defined: Vec<String> = Vec::new();
        let code = strip_comments(text);
        for part in code.split("fn ").skip(1) {
            let n: String = part
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !n.is_empty() {
                defined.push(n);
            }
        }
        return Err((
            format!(
                "custom function file `{}` has no function `{name}`; it defines {}.{}",
                path.display(),
                if defined.is_empty() {
                    "no functions".to_string()
                } else {
                    defined
                        .iter()
                        .map(|d| format!("`{d}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                },
                crate::error::suggest(name, defined.iter().map(String::as_str))
            ),
            None,
        ));
    };
    let location = Some(crate::format::line_col(text, offset));
    let expected: Vec<(String, String, bool)> = custom
        .inputs
        .iter()
        .map(|(n, t)| (n.clone(), normalize_type(t.wgsl()), false))
        .chain(custom.outputs.iter().map(|(n, t)| {
            (
                n.clone(),
                normalize_type(&format!("ptr<function, {}>", t.wgsl())),
                true,
            )
        }))
        .collect();
    let describe = |list: &[(String, String, bool)]| {
        list.iter()
            .map(|(n, t, _)| format!("{n}: {t}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if params.len() != expected.len() {
        return Err((
            format!(
                "`{name}` takes {} parameters but the node declares {} inputs and {} outputs; the signature must be `fn {name}({})` (inputs, then outputs as ptr<function, T>)",
                params.len(),
                custom.inputs.len(),
                custom.outputs.len(),
                describe(&expected)
            ),
            location,
        ));
    }
    for (i, ((pname, ptype), (ename, etype, is_out))) in params.iter().zip(&expected).enumerate() {
        if ptype != etype {
            return Err((
                format!(
                    "parameter {} `{pname}` of `{name}` is `{ptype}`, but {} port `{ename}` needs `{etype}`; the signature must be `fn {name}({})`",
                    i + 1,
                    if *is_out { "output" } else { "input" },
                    describe(&expected)
                ),
                location,
            ));
        }
    }
    if let Some(ret) = ret {
        return Err((
            format!("`{name}` returns `{ret}`; custom functions return nothing and write outputs through their ptr<function, T> parameters"),
            location,
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signatures_are_found_and_normalized() {
        let text = "// fn Fake(x: f32)\n#import penumbra::lighting\nfn MainLight(WorldPos: vec3f,\n  Direction: ptr<function, vec3<f32>>, Att: ptr<function,f32>) {\n}\n";
        let (params, ret, offset) = find_signature(text, "MainLight").unwrap();
        assert_eq!(
            params,
            vec![
                ("WorldPos".to_string(), "vec3<f32>".to_string()),
                (
                    "Direction".to_string(),
                    "ptr<function,vec3<f32>>".to_string()
                ),
                ("Att".to_string(), "ptr<function,f32>".to_string()),
            ]
        );
        assert_eq!(ret, None);
        assert_eq!(crate::format::line_col(text, offset), (3, 1));
        assert!(find_signature(text, "Fake").is_none());
        assert!(find_signature("fn MainLightX(a: f32) {}", "MainLight").is_none());
    }

    #[test]
    fn comments_are_stripped() {
        assert_eq!(
            strip_comments("a // b\nc /* d\ne */ f"),
            "a     \nc     \n     f"
        );
    }
}
