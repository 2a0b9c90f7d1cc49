//! The canonical layout of `.graph.json` / `.subgraph.json` files (docs/graph-format.md,
//! "Canonical layout"): what the editor writes, so that one edit changes one line of a diff.
//!
//! - Top-level keys in a fixed order: `format`, `kind`, `name`, `settings`, `properties`,
//!   `keywords`, `inputs`, `nodes`, `edges`, `outputs`, `editor`, then any other key sorted.
//! - `settings` on one line; each property, keyword, sub-graph input or output, node and edge on
//!   its own line; each master-stack slot of `outputs` on its own line.
//! - Inside a node: `id`, `type`, the settings sorted by name, `inputs` last. Inside a property or
//!   keyword: `name`, `reference`, `type`, then the rest sorted. Other objects: keys sorted.
//! - `editor`: `positions` one node per line, in the order of `nodes` (then any others, sorted);
//!   `groups` and `notes` one entry per line; other editor keys one per line.
//! - Two-space indent, `", "` and `": "` separators on a line, a final newline.

use serde_json::{Map, Value};

const TOP_ORDER: &[&str] = &[
    "format",
    "kind",
    "name",
    "settings",
    "properties",
    "keywords",
    "inputs",
    "nodes",
    "edges",
    "outputs",
    "editor",
];

/// Writes a graph document (already valid JSON) in the canonical layout.
pub fn to_canonical(doc: &Value) -> String {
    let Value::Object(top) = doc else {
        // Not a graph object: still deterministic, one line.
        return format!("{}\n", inline(doc, &[]));
    };
    let mut keys: Vec<&String> = top.keys().collect();
    keys.sort_by_key(|k| {
        (
            TOP_ORDER.iter().position(|t| t == k).unwrap_or(usize::MAX),
            (*k).clone(),
        )
    });
    let node_order: Vec<String> = top
        .get("nodes")
        .and_then(Value::as_array)
        .map(|nodes| {
            nodes
                .iter()
                .filter_map(|n| n.get("id").and_then(Value::as_str).map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let mut out = String::from("{\n");
    for (i, key) in keys.iter().enumerate() {
        let value = &top[key.as_str()];
        out.push_str("  ");
        out.push_str(&string(key));
        out.push_str(": ");
        match (key.as_str(), value) {
            ("properties" | "keywords", Value::Array(items)) => {
                out.push_str(&lines_array(items, 1, &["name", "reference", "type"]))
            }
            ("nodes", Value::Array(items)) => out.push_str(&lines_array(items, 1, &["id", "type"])),
            ("inputs" | "edges" | "outputs", Value::Array(items)) => {
                out.push_str(&lines_array(items, 1, &["name", "type", "from", "to"]))
            }
            ("outputs", Value::Object(slots)) => out.push_str(&lines_object(slots, 1, &[])),
            ("editor", Value::Object(editor)) => out.push_str(&editor_object(editor, &node_order)),
            (_, v) => out.push_str(&inline(v, &[])),
        }
        if i + 1 < keys.len() {
            out.push(',');
        }
        out.push('\n');
    }
    out.push_str("}\n");
    out
}

fn editor_object(editor: &Map<String, Value>, node_order: &[String]) -> String {
    if editor.is_empty() {
        return "{}".into();
    }
    let mut keys: Vec<&String> = editor.keys().collect();
    let order = ["positions", "groups", "notes"];
    keys.sort_by_key(|k| {
        (
            order.iter().position(|t| t == k).unwrap_or(usize::MAX),
            (*k).clone(),
        )
    });
    let mut out = String::from("{\n");
    for (i, key) in keys.iter().enumerate() {
        out.push_str("    ");
        out.push_str(&string(key));
        out.push_str(": ");
        match (key.as_str(), &editor[key.as_str()]) {
            ("positions", Value::Object(positions)) => {
                out.push_str(&lines_object(positions, 2, node_order))
            }
            (_, Value::Array(items)) => out.push_str(&lines_array(items, 2, &[])),
            (_, Value::Object(map)) => out.push_str(&lines_object(map, 2, &[])),
            (_, v) => out.push_str(&inline(v, &[])),
        }
        if i + 1 < keys.len() {
            out.push(',');
        }
        out.push('\n');
    }
    out.push_str("  }");
    out
}

/// An array with one item per line at `depth` (items inline with `first` keys leading).
fn lines_array(items: &[Value], depth: usize, first: &[&str]) -> String {
    if items.is_empty() {
        return "[]".into();
    }
    let indent = "  ".repeat(depth + 1);
    let mut out = String::from("[\n");
    for (i, item) in items.iter().enumerate() {
        out.push_str(&indent);
        out.push_str(&inline(item, first));
        if i + 1 < items.len() {
            out.push(',');
        }
        out.push('\n');
    }
    out.push_str(&"  ".repeat(depth));
    out.push(']');
    out
}

/// An object with one key per line; keys listed in `order` first (in that order), the rest
/// sorted.
fn lines_object(map: &Map<String, Value>, depth: usize, order: &[String]) -> String {
    if map.is_empty() {
        return "{}".into();
    }
    let mut keys: Vec<&String> = map.keys().collect();
    keys.sort_by_key(|k| {
        (
            order.iter().position(|o| o == *k).unwrap_or(usize::MAX),
            (*k).clone(),
        )
    });
    let indent = "  ".repeat(depth + 1);
    let mut out = String::from("{\n");
    for (i, key) in keys.iter().enumerate() {
        out.push_str(&indent);
        out.push_str(&string(key));
        out.push_str(": ");
        out.push_str(&inline(&map[key.as_str()], &[]));
        if i + 1 < keys.len() {
            out.push(',');
        }
        out.push('\n');
    }
    out.push_str(&"  ".repeat(depth));
    out.push('}');
    out
}

/// One line: objects with `first` keys leading and the others sorted (`inputs` last), nested
/// values sorted by key.
fn inline(value: &Value, first: &[&str]) -> String {
    match value {
        Value::Object(map) => {
            if map.is_empty() {
                return "{}".into();
            }
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort_by_key(|k| {
                let rank = match first.iter().position(|f| f == k) {
                    Some(p) => p,
                    None if k.as_str() == "inputs" && first.contains(&"id") => usize::MAX,
                    None => usize::MAX - 1,
                };
                (rank, (*k).clone())
            });
            let parts: Vec<String> = keys
                .iter()
                .map(|k| format!("{}: {}", string(k), inline(&map[k.as_str()], &[])))
                .collect();
            format!("{{{}}}", parts.join(", "))
        }
        Value::Array(items) => {
            let parts: Vec<String> = items.iter().map(|v| inline(v, &[])).collect();
            format!("[{}]", parts.join(", "))
        }
        other => other.to_string(),
    }
}

fn string(s: &str) -> String {
    Value::String(s.to_string()).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_keys_and_positions_are_ordered() {
        let doc: Value = serde_json::from_str(
            r#"{"nodes": [{"type": "Add", "inputs": {"B": 1}, "id": "b", "zeta": 1, "alpha": 2},
                          {"id": "a", "type": "Float"}],
                "kind": "unlit", "format": 1,
                "editor": {"positions": {"a": [1, 2], "b": [3, 4]}}}"#,
        )
        .unwrap();
        let text = to_canonical(&doc);
        assert_eq!(
            text,
            r#"{
  "format": 1,
  "kind": "unlit",
  "nodes": [
    {"id": "b", "type": "Add", "alpha": 2, "zeta": 1, "inputs": {"B": 1}},
    {"id": "a", "type": "Float"}
  ],
  "editor": {
    "positions": {
      "b": [3, 4],
      "a": [1, 2]
    }
  }
}
"#
        );
        // Canonical text is a fixed point.
        let again: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(to_canonical(&again), text);
    }
}
