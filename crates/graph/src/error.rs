//! Graph errors. Each names the file, the place (line:column for syntax errors, node id and port
//! for graph errors), what was expected, and the fix.

use std::fmt;
use std::path::PathBuf;

/// What kind of mistake an error reports (for tests and editors; the message says the rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A file could not be read.
    Io,
    /// JSON syntax or a field of the wrong shape.
    Syntax,
    /// A value that is well-formed but not allowed (bad setting, bad property, ...).
    Invalid,
    /// A node `type` that is not in the node library.
    UnknownNodeType,
    /// An edge or `inputs` entry naming a port the node does not have.
    UnknownPort,
    /// A master-stack slot that the graph kind does not have.
    UnknownSlot,
    /// The edges form a cycle.
    Cycle,
    /// A connection between types that do not convert.
    TypeMismatch,
    /// A required input (a texture to sample, say) is not connected.
    MissingInput,
    /// A fragment-only node (implicit-LOD sampling, derivatives) reaches the vertex stage.
    FragmentOnly,
    /// Two things share a name that must be unique (node ids, property or keyword references).
    Duplicate,
    /// A Property node names no property (or sub-graph input).
    UnknownProperty,
    /// A Keyword node names no keyword.
    UnknownKeyword,
    /// A Custom Function node's file, function or signature is wrong.
    CustomFunction,
    /// A Sub Graph node's file is missing, not a sub graph, or recursive.
    SubGraph,
    /// The generated WGSL failed to compose or validate (a compiler bug or custom-function code).
    Wgsl,
}

/// One error in a graph.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphError {
    /// What kind of error.
    pub kind: ErrorKind,
    /// The file the error is in (the graph, a sub graph or a custom-function file).
    pub file: PathBuf,
    /// 1-based line and column in `file`, when known.
    pub location: Option<(usize, usize)>,
    /// The node id, when the error belongs to a node.
    pub node: Option<String>,
    /// The port (or slot, setting) name, when the error belongs to one.
    pub port: Option<String>,
    /// What is wrong, what was expected, and the fix.
    pub message: String,
}

impl GraphError {
    /// A new error with no node, port or location.
    pub fn new(kind: ErrorKind, file: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        GraphError {
            kind,
            file: file.into(),
            location: None,
            node: None,
            port: None,
            message: message.into(),
        }
    }

    /// Sets the node.
    pub fn at_node(mut self, node: impl Into<String>) -> Self {
        self.node = Some(node.into());
        self
    }

    /// Sets the port.
    pub fn at_port(mut self, port: impl Into<String>) -> Self {
        self.port = Some(port.into());
        self
    }

    /// Sets the line:column.
    pub fn at(mut self, location: Option<(usize, usize)>) -> Self {
        self.location = location;
        self
    }
}

impl fmt::Display for GraphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        write!(f, ": ")?;
        match (&self.node, &self.port) {
            (Some(node), Some(port)) => write!(f, "node `{node}`, port `{port}`: ")?,
            (Some(node), None) => write!(f, "node `{node}`: ")?,
            (None, Some(port)) => write!(f, "`{port}`: ")?,
            (None, None) => {}
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for GraphError {}

/// Every error found in a graph (`penumbra graph check` reports them all at once).
#[derive(Debug, Clone, PartialEq)]
pub struct GraphErrors(pub Vec<GraphError>);

impl GraphErrors {
    /// The errors.
    pub fn errors(&self) -> &[GraphError] {
        &self.0
    }

    /// Whether any error is of this kind.
    pub fn has(&self, kind: ErrorKind) -> bool {
        self.0.iter().any(|e| e.kind == kind)
    }

    /// The first error of this kind.
    pub fn find(&self, kind: ErrorKind) -> Option<&GraphError> {
        self.0.iter().find(|e| e.kind == kind)
    }
}

impl From<GraphError> for GraphErrors {
    fn from(e: GraphError) -> Self {
        GraphErrors(vec![e])
    }
}

impl fmt::Display for GraphErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        if self.0.len() > 1 {
            write!(f, "\n{} errors", self.0.len())?;
        }
        Ok(())
    }
}

impl std::error::Error for GraphErrors {}

/// Edit distance, for "did you mean" suggestions.
pub(crate) fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            current.push(
                (previous[j] + cost)
                    .min(previous[j + 1] + 1)
                    .min(current[j] + 1),
            );
        }
        previous = current;
    }
    previous[b.len()]
}

/// " Did you mean `X`?" when a candidate is close, else "".
pub(crate) fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let best = candidates
        .into_iter()
        .map(|c| (levenshtein(word, c), c))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, c)) if d <= 2.max(word.len() / 3) && d < word.len().max(1) => {
            format!(" Did you mean `{c}`?")
        }
        _ => String::new(),
    }
}
