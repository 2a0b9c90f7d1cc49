//! The import report: what every node, property, keyword and master-stack slot became, the
//! conventions converted, and what needs the user's attention. Printed by the CLI and written
//! as JSON with `--report` (docs/unity-import.md describes the fields).

use serde::Serialize;

/// How faithfully something was imported, from best to worst.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// As is.
    Imported,
    /// Changed by a documented convention (UV flip, colour space, light direction), with the
    /// same result.
    Converted,
    /// Imported with a different result or setting (named in the notes).
    Approximated,
    /// Not importable: a placeholder `graph check` names, or dropped (named in the notes).
    Unsupported,
}

impl Outcome {
    /// The word in the printed report.
    pub fn word(self) -> &'static str {
        match self {
            Outcome::Imported => "imported",
            Outcome::Converted => "converted",
            Outcome::Approximated => "approximated",
            Outcome::Unsupported => "unsupported",
        }
    }
}

/// One Unity node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeEntry {
    /// Unity's class (`UnityEditor.ShaderGraph.MultiplyNode`).
    pub unity_type: String,
    /// Unity's object id (or old-format GUID).
    pub unity_id: String,
    /// Unity's node title.
    pub name: String,
    /// The Penumbra node ids it became (the first is the main one); empty when dropped.
    pub ids: Vec<String>,
    /// How it was imported.
    pub outcome: Outcome,
    /// What changed and why.
    pub notes: Vec<String>,
}

/// A property, keyword, sub-graph input or master-stack slot.
#[derive(Debug, Clone, Serialize)]
pub struct ItemEntry {
    /// Display name (or slot name).
    pub name: String,
    /// Reference name in the imported graph (empty when dropped).
    pub reference: String,
    /// How it was imported.
    pub outcome: Outcome,
    /// What changed and why.
    pub notes: Vec<String>,
}

/// One converted file (the graph or a sub graph).
#[derive(Debug, Clone, Serialize)]
pub struct GraphReport {
    /// The Unity file.
    pub source: String,
    /// The written file.
    pub output: String,
    /// Serialisation and versions seen.
    pub format: String,
    /// `lit`, `unlit` or `subgraph`.
    pub kind: String,
    /// Every node.
    pub nodes: Vec<NodeEntry>,
    /// Properties (sub graphs: inputs).
    pub properties: Vec<ItemEntry>,
    /// Keywords.
    pub keywords: Vec<ItemEntry>,
    /// The master stack and target settings (sub graphs: outputs).
    pub master: Vec<ItemEntry>,
    /// Conventions converted in this graph.
    pub conventions: Vec<String>,
    /// Other notes (textures, ignored objects).
    pub warnings: Vec<String>,
}

impl GraphReport {
    /// The worst outcome in the graph (warnings count as approximations).
    pub fn outcome(&self) -> Outcome {
        let items = self
            .properties
            .iter()
            .chain(&self.keywords)
            .chain(&self.master)
            .map(|e| e.outcome);
        let worst = self
            .nodes
            .iter()
            .map(|n| n.outcome)
            .chain(items)
            .max()
            .unwrap_or(Outcome::Imported);
        if self.warnings.is_empty() {
            worst
        } else {
            worst.max(Outcome::Approximated)
        }
    }
}

/// The whole import.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The Unity file imported.
    pub source: String,
    /// The graph written.
    pub output: String,
    /// `exact` (everything imported as is or by documented conventions), `approximated` or
    /// `unsupported`.
    pub status: String,
    /// Every file converted, the imported graph first.
    pub graphs: Vec<GraphReport>,
    /// Everything with an outcome worse than converted, one line each.
    pub attention: Vec<String>,
}

impl Report {
    /// Builds the summary of the graph reports.
    pub fn new(source: String, output: String, graphs: Vec<GraphReport>) -> Report {
        let worst = graphs
            .iter()
            .map(GraphReport::outcome)
            .max()
            .unwrap_or(Outcome::Imported);
        let mut attention = Vec::new();
        for g in &graphs {
            for n in &g.nodes {
                if n.outcome > Outcome::Converted {
                    attention.push(format!(
                        "{}: {} node `{}` ({}, {}): {}",
                        g.output,
                        n.outcome.word(),
                        n.ids.first().map(String::as_str).unwrap_or("-"),
                        n.unity_type,
                        n.unity_id,
                        n.notes.join("; ")
                    ));
                }
            }
            for (what, list) in [
                ("property", &g.properties),
                ("keyword", &g.keywords),
                ("master stack", &g.master),
            ] {
                for e in list.iter().filter(|e| e.outcome > Outcome::Converted) {
                    attention.push(format!(
                        "{}: {} {what} `{}`: {}",
                        g.output,
                        e.outcome.word(),
                        e.name,
                        e.notes.join("; ")
                    ));
                }
            }
            for w in &g.warnings {
                attention.push(format!("{}: warning: {w}", g.output));
            }
        }
        Report {
            source,
            output,
            status: match worst {
                Outcome::Imported | Outcome::Converted => "exact",
                Outcome::Approximated => "approximated",
                Outcome::Unsupported => "unsupported",
            }
            .into(),
            graphs,
            attention,
        }
    }

    /// Whether everything was imported as is or by documented conventions.
    pub fn exact(&self) -> bool {
        self.status == "exact"
    }

    /// The report as JSON.
    pub fn to_json(&self) -> String {
        // Plain structs of strings, numbers and lists: serializing cannot fail.
        #[allow(clippy::expect_used)]
        let text = serde_json::to_string_pretty(self).expect("the report serializes");
        text + "\n"
    }

    /// The report as text for the terminal.
    pub fn text(&self) -> String {
        let mut out = format!("{} -> {}: {}\n", self.source, self.output, self.status);
        for g in &self.graphs {
            out.push_str(&format!(
                "\n{} -> {} ({}, {})\n",
                g.source, g.output, g.kind, g.format
            ));
            let count = |o: Outcome| g.nodes.iter().filter(|n| n.outcome == o).count();
            out.push_str(&format!(
                "  nodes: {} imported, {} converted, {} approximated, {} unsupported\n",
                count(Outcome::Imported),
                count(Outcome::Converted),
                count(Outcome::Approximated),
                count(Outcome::Unsupported)
            ));
            for n in g.nodes.iter().filter(|n| n.outcome > Outcome::Imported) {
                out.push_str(&format!(
                    "  {:<12} {} ({}) -> {}: {}\n",
                    n.outcome.word(),
                    n.name,
                    n.unity_type.rsplit('.').next().unwrap_or(&n.unity_type),
                    if n.ids.is_empty() {
                        "-".to_string()
                    } else {
                        n.ids.join(", ")
                    },
                    n.notes.join("; ")
                ));
            }
            for (what, list) in [
                ("property", &g.properties),
                ("keyword", &g.keywords),
                (
                    if g.kind == "subgraph" {
                        "output"
                    } else {
                        "master"
                    },
                    &g.master,
                ),
            ] {
                for e in list {
                    out.push_str(&format!(
                        "  {what} {} `{}`: {}{}\n",
                        e.name,
                        e.reference,
                        e.outcome.word(),
                        if e.notes.is_empty() {
                            String::new()
                        } else {
                            format!(" ({})", e.notes.join("; "))
                        }
                    ));
                }
            }
            for c in &g.conventions {
                out.push_str(&format!("  convention: {c}\n"));
            }
            for w in &g.warnings {
                out.push_str(&format!("  warning: {w}\n"));
            }
        }
        if !self.attention.is_empty() {
            out.push_str("\nneeds attention:\n");
            for a in &self.attention {
                out.push_str(&format!("  {a}\n"));
            }
        }
        out
    }
}
