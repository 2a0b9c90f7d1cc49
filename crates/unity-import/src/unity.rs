//! Reading Unity Shader Graph files, both serialisations, into one model.
//!
//! - Shader Graph 9 and older: one JSON object whose nodes, slots, properties, keywords and edges
//!   are `{"typeInfo": {"fullName": ...}, "JSONnodeData": "<JSON in a string>"}` wrappers.
//! - Shader Graph 10 and newer ("multi-JSON"): a stream of JSON objects, each with `m_Type` and
//!   `m_ObjectId`, linked by `{"m_Id": ...}` references; the first is the `GraphData`.
//!
//! Object order is not relied on. See /work/shared/unity-graphs/FORMAT.md §2.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use crate::error::ImportError;

/// Which serialisation a file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Serialisation {
    /// One JSON object with embedded JSON strings (Shader Graph 9 and older).
    Old,
    /// A stream of JSON objects linked by object ids (Shader Graph 10 and newer).
    MultiJson,
}

impl Serialisation {
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Serialisation::Old => "single JSON (Shader Graph 9 and older)",
            Serialisation::MultiJson => "multi-JSON (Shader Graph 10 and newer)",
        }
    }
}

/// A slot (port) of a Unity node.
#[derive(Debug, Clone)]
pub struct Slot {
    /// The slot id edges use.
    pub id: i64,
    /// The slot class without namespace (`Vector1MaterialSlot`).
    pub class: String,
    /// `m_ShaderOutputName` (`ViewDir`, `Sine Time`).
    pub name: String,
    /// `m_DisplayName`.
    pub display: String,
    /// An input (`m_SlotType` 0) or output (1).
    pub input: bool,
    /// The slot object (its `m_Value`, `m_Space`, `m_Channel`, ...).
    pub fields: Map<String, Value>,
}

impl Slot {
    /// The slot's `m_Value`.
    pub fn value(&self) -> &Value {
        self.fields.get("m_Value").unwrap_or(&Value::Null)
    }
    /// An integer field (enums).
    pub fn int(&self, key: &str) -> Option<i64> {
        self.fields.get(key).and_then(Value::as_i64)
    }
}

/// A Unity node.
#[derive(Debug, Clone)]
pub struct Node {
    /// Old format: the dashed GUID; multi-JSON: the object id.
    pub id: String,
    /// The full class name (`UnityEditor.ShaderGraph.MultiplyNode`).
    pub full_type: String,
    /// The class name without namespace (`MultiplyNode`).
    pub class: String,
    /// The display title (`m_Name`).
    pub name: String,
    /// Canvas position (`m_DrawState.m_Position`).
    pub position: Option<[f64; 2]>,
    /// The group id, if any.
    pub group: Option<String>,
    /// Slots in file order.
    pub slots: Vec<Slot>,
    /// The node object (type-specific settings).
    pub fields: Map<String, Value>,
    /// `m_SGVersion` (multi-JSON) or `m_NodeVersion` (old).
    pub version: i64,
}

impl Node {
    /// The slot with this id and direction.
    pub fn slot(&self, id: i64, input: bool) -> Option<&Slot> {
        self.slots.iter().find(|s| s.id == id && s.input == input)
    }
    /// An integer setting.
    pub fn int(&self, key: &str) -> Option<i64> {
        self.fields.get(key).and_then(Value::as_i64)
    }
    /// A string setting.
    pub fn str(&self, key: &str) -> Option<&str> {
        self.fields.get(key).and_then(Value::as_str)
    }
    /// A `{"m_Id": ...}` reference (multi-JSON) or a GUID string field (old), whichever is set.
    pub fn reference(&self, multi_key: &str, old_key: &str) -> Option<String> {
        if let Some(id) = self
            .fields
            .get(multi_key)
            .and_then(|r| r.get("m_Id"))
            .and_then(Value::as_str)
        {
            if !id.is_empty() {
                return Some(id.to_string());
            }
        }
        self.str(old_key)
            .filter(|s| !s.is_empty())
            .map(str::to_string)
    }
}

/// A blackboard property or keyword (the same shape for both).
#[derive(Debug, Clone)]
pub struct Input {
    /// Old format: `m_Guid`; multi-JSON: the object id. PropertyNode/KeywordNode refer to this.
    pub id: String,
    /// `m_Guid.m_GuidSerialized` (sub graph nodes pair their slots with it).
    pub guid: String,
    /// The class name without namespace (`ColorShaderProperty`).
    pub class: String,
    /// The display name.
    pub name: String,
    /// The effective reference name (override, else default); may be empty in old sub graphs.
    pub reference: String,
    /// The object.
    pub fields: Map<String, Value>,
    /// `m_SGVersion` (0 in old files).
    pub version: i64,
}

impl Input {
    /// An integer field.
    pub fn int(&self, key: &str) -> Option<i64> {
        self.fields.get(key).and_then(Value::as_i64)
    }
}

/// A group (`editor.groups`).
#[derive(Debug, Clone)]
pub struct Group {
    /// Its id.
    pub id: String,
    /// Its title.
    pub title: String,
}

/// A sticky note (`editor.notes`).
#[derive(Debug, Clone)]
pub struct Note {
    /// Title.
    pub title: String,
    /// Text.
    pub content: String,
    /// Canvas position.
    pub position: Option<[f64; 2]>,
}

/// An edge from an output slot to an input slot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Edge {
    /// Source node id.
    pub from_node: String,
    /// Source slot id.
    pub from_slot: i64,
    /// Destination node id.
    pub to_node: String,
    /// Destination slot id.
    pub to_slot: i64,
}

/// One Unity graph or sub graph file, read.
#[derive(Debug, Clone)]
pub struct UnityGraph {
    /// The file.
    pub path: PathBuf,
    /// Its serialisation.
    pub serialisation: Serialisation,
    /// `GraphData` `m_SGVersion` (multi-JSON), or none (old).
    pub graph_version: Option<i64>,
    /// Nodes (master-stack blocks and the old master node included).
    pub nodes: Vec<Node>,
    /// Edges.
    pub edges: Vec<Edge>,
    /// Blackboard properties.
    pub properties: Vec<Input>,
    /// Blackboard keywords.
    pub keywords: Vec<Input>,
    /// Groups.
    pub groups: Vec<Group>,
    /// Sticky notes.
    pub notes: Vec<Note>,
    /// Multi-JSON: the active targets (`UniversalTarget` ...) with their sub-target object
    /// under the key `"(subtarget)"`.
    pub targets: Vec<Map<String, Value>>,
    /// Old format: the active master node id.
    pub active_output: Option<String>,
    /// Multi-JSON: vertex-context then fragment-context block node ids, in stack order.
    pub blocks: Vec<String>,
    /// Objects of types this reader does not use (`m_Type`, object id), for the report.
    pub ignored_objects: Vec<(String, String)>,
}

fn short(full: &str) -> String {
    full.rsplit('.').next().unwrap_or(full).to_string()
}

fn position(fields: &Map<String, Value>) -> Option<[f64; 2]> {
    let p = fields.get("m_DrawState")?.get("m_Position")?;
    Some([p.get("x")?.as_f64()?, p.get("y")?.as_f64()?])
}

fn string(fields: &Map<String, Value>, key: &str) -> String {
    fields
        .get(key)
        .and_then(Value::as_str)
        .unwrap_or_default()
        .to_string()
}

fn reference_name(fields: &Map<String, Value>) -> String {
    let over = string(fields, "m_OverrideReferenceName");
    if !over.is_empty() {
        over
    } else {
        string(fields, "m_DefaultReferenceName")
    }
}

fn guid_of(fields: &Map<String, Value>) -> String {
    fields
        .get("m_Guid")
        .and_then(|g| g.get("m_GuidSerialized"))
        .and_then(Value::as_str)
        .unwrap_or_default()
        .to_string()
}

/// The 1-based line:column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map(|i| offset - i).unwrap_or(offset + 1);
    (line, column)
}

/// Reads a Unity graph file.
pub fn read(path: &Path) -> Result<UnityGraph, ImportError> {
    let bytes = std::fs::read(path).map_err(|e| {
        ImportError::new(
            path,
            None,
            format!("cannot read the file ({e}); check the path"),
        )
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let (l, c) = (1, e.utf8_error().valid_up_to() + 1);
        ImportError::new(
            path,
            Some(format!("{l}:{c}")),
            "not a Unity Shader Graph file: the file is not UTF-8 text".to_string(),
        )
    })?;
    parse(&text, path)
}

/// Parses Unity graph text (`path` names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<UnityGraph, ImportError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let not_graph = |place: Option<String>, what: &str| {
        ImportError::new(
            path,
            place,
            format!(
                "not a Unity Shader Graph file: {what}; expected a .shadergraph or .shadersubgraph saved by Unity (a JSON object with `m_SerializableNodes`, or a stream of objects starting with `UnityEditor.ShaderGraph.GraphData`)"
            ),
        )
    };
    let mut objects = Vec::new();
    let mut stream = serde_json::Deserializer::from_str(text).into_iter::<Value>();
    loop {
        let start = stream.byte_offset();
        match stream.next() {
            None => break,
            Some(Ok(v)) => objects.push((start, v)),
            Some(Err(e)) => {
                let what = if e.is_eof() {
                    "the JSON ends early (the file is truncated)".to_string()
                } else {
                    format!("invalid JSON ({})", strip_position(&e.to_string()))
                };
                let message = if objects.is_empty() && !e.is_eof() {
                    return Err(not_graph(
                        Some(format!("{}:{}", e.line(), e.column())),
                        &what,
                    ));
                } else {
                    format!("{what}; the file is damaged, re-save it in Unity or restore it")
                };
                return Err(ImportError::new(
                    path,
                    Some(format!("{}:{}", e.line(), e.column())),
                    message,
                ));
            }
        }
    }
    let Some((_, first)) = objects.first() else {
        return Err(not_graph(Some("1:1".into()), "the file is empty"));
    };
    let Some(first) = first.as_object() else {
        return Err(not_graph(
            Some("1:1".into()),
            "the file's JSON is not an object",
        ));
    };
    if first.get("m_Type").and_then(Value::as_str) == Some("UnityEditor.ShaderGraph.GraphData") {
        read_multi(text, path, &objects)
    } else if first.contains_key("m_SerializableNodes") && !first.contains_key("m_Type") {
        if objects.len() > 1 {
            let (l, c) = line_col(text, objects[1].0);
            return Err(ImportError::new(
                path,
                Some(format!("{l}:{c}")),
                "unexpected JSON after the graph object; a Shader Graph 9 file holds one object"
                    .to_string(),
            ));
        }
        read_old(path, first)
    } else {
        Err(not_graph(
            Some("1:1".into()),
            "its first object is neither a GraphData nor an old-format graph",
        ))
    }
}

fn strip_position(message: &str) -> &str {
    match message.rfind(" at line ") {
        Some(at) => &message[..at],
        None => message,
    }
}

// ---- the old format ---------------------------------------------------------------------------

/// Unwraps `{"typeInfo": {"fullName": T}, "JSONnodeData": "<json>"}` into (T, object).
fn unwrap(
    path: &Path,
    place: &str,
    wrapper: &Value,
) -> Result<(String, Map<String, Value>), ImportError> {
    let bad = |m: String| ImportError::new(path, Some(place.to_string()), m);
    let ty = wrapper
        .get("typeInfo")
        .and_then(|t| t.get("fullName"))
        .and_then(Value::as_str)
        .ok_or_else(|| bad("expected a `typeInfo.fullName` wrapper".into()))?;
    let data = wrapper
        .get("JSONnodeData")
        .and_then(Value::as_str)
        .ok_or_else(|| bad(format!("`{ty}` has no `JSONnodeData` string")))?;
    let value: Value = serde_json::from_str(data).map_err(|e| {
        bad(format!(
            "the embedded JSON of `{ty}` is invalid at its line {} column {} ({}); the file is damaged",
            e.line(),
            e.column(),
            strip_position(&e.to_string())
        ))
    })?;
    match value {
        Value::Object(map) => Ok((ty.to_string(), map)),
        _ => Err(bad(format!("the embedded JSON of `{ty}` is not an object"))),
    }
}

fn array<'a>(root: &'a Map<String, Value>, key: &str) -> &'a [Value] {
    root.get(key)
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .unwrap_or(&[])
}

fn read_old(path: &Path, root: &Map<String, Value>) -> Result<UnityGraph, ImportError> {
    let mut g = UnityGraph {
        path: path.to_path_buf(),
        serialisation: Serialisation::Old,
        graph_version: None,
        nodes: Vec::new(),
        edges: Vec::new(),
        properties: Vec::new(),
        keywords: Vec::new(),
        groups: Vec::new(),
        notes: Vec::new(),
        targets: Vec::new(),
        active_output: root
            .get("m_ActiveOutputNodeGuidSerialized")
            .and_then(Value::as_str)
            .filter(|s| !s.is_empty())
            .map(str::to_string),
        blocks: Vec::new(),
        ignored_objects: Vec::new(),
    };
    for (key, keywords) in [
        ("m_SerializedProperties", false),
        ("m_SerializedKeywords", true),
    ] {
        for (i, w) in array(root, key).iter().enumerate() {
            let (ty, fields) = unwrap(path, &format!("{key}[{i}]"), w)?;
            let input = Input {
                id: guid_of(&fields),
                guid: guid_of(&fields),
                class: short(&ty),
                name: string(&fields, "m_Name"),
                reference: reference_name(&fields),
                fields,
                version: 0,
            };
            if keywords {
                g.keywords.push(input);
            } else {
                g.properties.push(input);
            }
        }
    }
    for (i, w) in array(root, "m_SerializableNodes").iter().enumerate() {
        let place = format!("m_SerializableNodes[{i}]");
        let (ty, fields) = unwrap(path, &place, w)?;
        let mut slots = Vec::new();
        for (j, s) in array(&fields, "m_SerializableSlots").iter().enumerate() {
            let (sty, sf) = unwrap(path, &format!("{place}.m_SerializableSlots[{j}]"), s)?;
            slots.push(slot(path, &format!("{place} slot {j}"), &sty, sf)?);
        }
        unique_slot_ids(path, &place, &string(&fields, "m_Name"), &ty, &slots)?;
        let group = string(&fields, "m_GroupGuidSerialized");
        g.nodes.push(Node {
            id: string(&fields, "m_GuidSerialized"),
            class: short(&ty),
            full_type: ty,
            name: string(&fields, "m_Name"),
            position: position(&fields),
            group: (!group.is_empty() && group != "00000000-0000-0000-0000-000000000000")
                .then_some(group),
            slots,
            version: fields
                .get("m_NodeVersion")
                .and_then(Value::as_i64)
                .unwrap_or(0),
            fields,
        });
    }
    for (i, w) in array(root, "m_SerializableEdges").iter().enumerate() {
        let place = format!("m_SerializableEdges[{i}]");
        let (_, e) = unwrap(path, &place, w)?;
        let end = |key: &str| -> Result<(String, i64), ImportError> {
            let s = e.get(key);
            let node = s
                .and_then(|s| s.get("m_NodeGUIDSerialized"))
                .and_then(Value::as_str);
            let slot = s.and_then(|s| s.get("m_SlotId")).and_then(Value::as_i64);
            match (node, slot) {
                (Some(n), Some(id)) => Ok((n.to_string(), id)),
                _ => Err(ImportError::new(
                    path,
                    Some(place.clone()),
                    format!("the edge has no `{key}` node GUID and slot id"),
                )),
            }
        };
        let (from_node, from_slot) = end("m_OutputSlot")?;
        let (to_node, to_slot) = end("m_InputSlot")?;
        g.edges.push(Edge {
            from_node,
            from_slot,
            to_node,
            to_slot,
        });
    }
    for v in array(root, "m_Groups") {
        if let Some(o) = v.as_object() {
            g.groups.push(Group {
                id: string(o, "m_GuidSerialized"),
                title: string(o, "m_Title"),
            });
        }
    }
    for v in array(root, "m_StickyNotes") {
        if let Some(o) = v.as_object() {
            g.notes.push(note(o));
        }
    }
    Ok(g)
}

fn note(o: &Map<String, Value>) -> Note {
    Note {
        title: string(o, "m_Title"),
        content: string(o, "m_Content"),
        position: o
            .get("m_Position")
            .and_then(|p| Some([p.get("x")?.as_f64()?, p.get("y")?.as_f64()?])),
    }
}

fn slot(
    path: &Path,
    place: &str,
    ty: &str,
    fields: Map<String, Value>,
) -> Result<Slot, ImportError> {
    let id = fields.get("m_Id").and_then(Value::as_i64).ok_or_else(|| {
        ImportError::new(
            path,
            Some(place.to_string()),
            format!("slot `{ty}` has no integer `m_Id`"),
        )
    })?;
    // Unity writes 0 (input) or 1 (output) on every slot; guessing would turn a damaged input
    // into an output and leave its node's port without its value.
    let input = match fields.get("m_SlotType").and_then(Value::as_i64) {
        Some(0) => true,
        Some(1) => false,
        _ => {
            return Err(ImportError::new(
                path,
                Some(place.to_string()),
                format!(
                    "slot `{ty}` (m_Id {id}) has no `m_SlotType` 0 (input) or 1 (output); the file is damaged: save it again in Unity"
                ),
            ))
        }
    };
    Ok(Slot {
        id,
        class: short(ty),
        name: string(&fields, "m_ShaderOutputName"),
        display: string(&fields, "m_DisplayName"),
        input,
        fields,
    })
}

/// Refuses a node two of whose slots share an `m_Id`. Unity numbers a node's slots uniquely
/// (edges name a slot by node and id alone), so such a file is damaged; importing it would
/// send an edge to whichever slot happened to be read last (a texture into a UV input).
fn unique_slot_ids(
    path: &Path,
    place: &str,
    name: &str,
    ty: &str,
    slots: &[Slot],
) -> Result<(), ImportError> {
    for (i, s) in slots.iter().enumerate() {
        if let Some(other) = slots.iter().take(i).find(|o| o.id == s.id) {
            return Err(ImportError::new(
                path,
                Some(place.to_string()),
                format!(
                    "node `{name}` ({}) has two slots with `m_Id` {}: `{}` and `{}`; Unity gives each slot of a node its own id, so the file is damaged: save it again in Unity",
                    short(ty),
                    s.id,
                    other.display,
                    s.display
                ),
            ));
        }
    }
    Ok(())
}

// ---- the multi-JSON format --------------------------------------------------------------------

fn read_multi(
    text: &str,
    path: &Path,
    objects: &[(usize, Value)],
) -> Result<UnityGraph, ImportError> {
    let mut by_id: HashMap<String, (usize, &Map<String, Value>)> = HashMap::new();
    for (offset, v) in objects {
        let (l, c) = line_col(text, *offset);
        let place = format!("{l}:{c}");
        let Some(o) = v.as_object() else {
            return Err(ImportError::new(
                path,
                Some(place),
                "expected a JSON object with `m_Type` and `m_ObjectId`".to_string(),
            ));
        };
        let Some(id) = o.get("m_ObjectId").and_then(Value::as_str) else {
            return Err(ImportError::new(
                path,
                Some(place),
                "this object has no `m_ObjectId`; the file is damaged".to_string(),
            ));
        };
        by_id.insert(id.to_string(), (*offset, o));
    }
    let Some(root) = objects.first().and_then(|(_, o)| o.as_object()) else {
        return Err(ImportError::new(
            path,
            None,
            "the file has no graph object; the file is damaged".to_string(),
        ));
    };
    let lookup = |id: &str, what: &str| -> Result<&Map<String, Value>, ImportError> {
        by_id.get(id).map(|(_, o)| *o).ok_or_else(|| {
            ImportError::new(
                path,
                None,
                format!("{what} refers to object `{id}`, which is not in the file; the file is damaged or was edited by hand"),
            )
        })
    };
    let refs = |o: &Map<String, Value>, key: &str| -> Vec<String> {
        array(o, key)
            .iter()
            .filter_map(|r| r.get("m_Id").and_then(Value::as_str))
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect()
    };
    let ty = |o: &Map<String, Value>| string(o, "m_Type");
    let version =
        |o: &Map<String, Value>| o.get("m_SGVersion").and_then(Value::as_i64).unwrap_or(0);
    let place_of = |id: &str| {
        by_id.get(id).map(|(offset, _)| {
            let (l, c) = line_col(text, *offset);
            format!("{l}:{c}")
        })
    };

    let mut g = UnityGraph {
        path: path.to_path_buf(),
        serialisation: Serialisation::MultiJson,
        graph_version: Some(version(root)),
        nodes: Vec::new(),
        edges: Vec::new(),
        properties: Vec::new(),
        keywords: Vec::new(),
        groups: Vec::new(),
        notes: Vec::new(),
        targets: Vec::new(),
        active_output: None,
        blocks: Vec::new(),
        ignored_objects: Vec::new(),
    };
    let mut used: std::collections::HashSet<String> = std::collections::HashSet::new();
    used.insert(string(root, "m_ObjectId"));
    for (key, keywords) in [("m_Properties", false), ("m_Keywords", true)] {
        for id in refs(root, key) {
            let o = lookup(&id, &format!("GraphData.{key}"))?;
            used.insert(id.clone());
            let input = Input {
                id: id.clone(),
                guid: guid_of(o),
                class: short(&ty(o)),
                name: string(o, "m_Name"),
                reference: reference_name(o),
                fields: o.clone(),
                version: version(o),
            };
            if keywords {
                g.keywords.push(input);
            } else {
                g.properties.push(input);
            }
        }
    }
    for id in refs(root, "m_Nodes") {
        let o = lookup(&id, "GraphData.m_Nodes")?;
        used.insert(id.clone());
        let mut slots = Vec::new();
        for sid in refs(o, "m_Slots") {
            let s = lookup(&sid, &format!("node `{}` ({})", string(o, "m_Name"), ty(o)))?;
            used.insert(sid.clone());
            let place = place_of(&sid).unwrap_or_default();
            slots.push(slot(path, &place, &ty(s), s.clone())?);
        }
        let place = place_of(&id).unwrap_or_default();
        unique_slot_ids(path, &place, &string(o, "m_Name"), &ty(o), &slots)?;
        let group = o
            .get("m_Group")
            .and_then(|r| r.get("m_Id"))
            .and_then(Value::as_str)
            .filter(|s| !s.is_empty())
            .map(str::to_string);
        g.nodes.push(Node {
            id: id.clone(),
            full_type: ty(o),
            class: short(&ty(o)),
            name: string(o, "m_Name"),
            position: position(o),
            group,
            slots,
            fields: o.clone(),
            version: version(o),
        });
    }
    for (i, e) in array(root, "m_Edges").iter().enumerate() {
        let end = |key: &str| -> Result<(String, i64), ImportError> {
            let s = e.get(key);
            let node = s
                .and_then(|s| s.get("m_Node"))
                .and_then(|n| n.get("m_Id"))
                .and_then(Value::as_str);
            let slot = s.and_then(|s| s.get("m_SlotId")).and_then(Value::as_i64);
            match (node, slot) {
                (Some(n), Some(id)) => Ok((n.to_string(), id)),
                _ => Err(ImportError::new(
                    path,
                    Some(format!("GraphData.m_Edges[{i}]")),
                    format!("the edge has no `{key}` node and slot id"),
                )),
            }
        };
        let (from_node, from_slot) = end("m_OutputSlot")?;
        let (to_node, to_slot) = end("m_InputSlot")?;
        g.edges.push(Edge {
            from_node,
            from_slot,
            to_node,
            to_slot,
        });
    }
    for id in refs(root, "m_GroupDatas") {
        let o = lookup(&id, "GraphData.m_GroupDatas")?;
        used.insert(id.clone());
        g.groups.push(Group {
            id,
            title: string(o, "m_Title"),
        });
    }
    for id in refs(root, "m_StickyNoteDatas") {
        let o = lookup(&id, "GraphData.m_StickyNoteDatas")?;
        used.insert(id.clone());
        g.notes.push(note(o));
    }
    for context in ["m_VertexContext", "m_FragmentContext"] {
        if let Some(c) = root.get(context).and_then(Value::as_object) {
            g.blocks.extend(refs(c, "m_Blocks"));
        }
    }
    for id in refs(root, "m_ActiveTargets") {
        let o = lookup(&id, "GraphData.m_ActiveTargets")?;
        used.insert(id.clone());
        let mut target = o.clone();
        if let Some(sub) = o
            .get("m_ActiveSubTarget")
            .and_then(|r| r.get("m_Id"))
            .and_then(Value::as_str)
        {
            if let Some((_, s)) = by_id.get(sub) {
                used.insert(sub.to_string());
                target.insert("(subtarget)".into(), Value::Object((*s).clone()));
            }
        }
        g.targets.push(target);
    }
    let mut ignored: Vec<(String, String)> = by_id
        .iter()
        .filter(|(id, _)| !used.contains(*id))
        .map(|(id, (_, o))| (ty(o), id.clone()))
        .collect();
    ignored.sort();
    g.ignored_objects = ignored;
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncated_and_foreign_files_are_refused_with_a_place() {
        let e = parse("{\"m_SGVersion\": 3, \"m_Type\": \"UnityEditor.ShaderGraph.GraphData\", \"m_ObjectId\": \"a\",\n \"m_Nodes\": [", Path::new("t.shadergraph")).unwrap_err();
        assert!(e.to_string().starts_with("t.shadergraph:2:"), "{e}");
        assert!(e.to_string().contains("truncated"), "{e}");
        let e = parse(
            "{\"format\": 1, \"kind\": \"lit\"}",
            Path::new("x.shadergraph"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("not a Unity Shader Graph file"),
            "{e}"
        );
        let e = parse("hello", Path::new("x.shadergraph")).unwrap_err();
        assert!(e.to_string().contains("x.shadergraph:1:1"), "{e}");
    }

    #[test]
    fn old_format_embedded_json_errors_name_the_entry() {
        let text = r#"{"m_SerializableNodes": [{"typeInfo": {"fullName": "UnityEditor.ShaderGraph.AddNode"}, "JSONnodeData": "{\"m_GuidSerialized\": "}], "m_SerializableEdges": []}"#;
        let e = parse(text, Path::new("o.shadergraph")).unwrap_err();
        assert!(e.to_string().contains("m_SerializableNodes[0]"), "{e}");
        assert!(e.to_string().contains("AddNode"), "{e}");
    }

    #[test]
    fn multi_json_objects_may_come_in_any_order() {
        let text = r#"{"m_SGVersion": 3, "m_Type": "UnityEditor.ShaderGraph.GraphData", "m_ObjectId": "root",
 "m_Properties": [], "m_Keywords": [], "m_Nodes": [{"m_Id": "n1"}], "m_Edges": []}

{"m_SGVersion": 0, "m_Type": "UnityEditor.ShaderGraph.Vector1MaterialSlot", "m_ObjectId": "s1", "m_Id": 0, "m_DisplayName": "Out", "m_SlotType": 1, "m_ShaderOutputName": "Out", "m_Value": 0.0}

{"m_SGVersion": 0, "m_Type": "UnityEditor.ShaderGraph.Vector1Node", "m_ObjectId": "n1", "m_Name": "Float", "m_Slots": [{"m_Id": "s1"}]}
"#;
        let g = parse(text, Path::new("m.shadergraph")).unwrap();
        assert_eq!(g.serialisation, Serialisation::MultiJson);
        assert_eq!(g.nodes[0].class, "Vector1Node");
        assert_eq!(g.nodes[0].slots[0].name, "Out");
        assert!(!g.nodes[0].slots[0].input);
    }
}
