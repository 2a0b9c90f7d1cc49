//! The Unity project around a graph: its root (the folder holding `Assets/`) and the asset
//! GUIDs of its `.meta` files, with the import settings Penumbra uses.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::ImportError;

/// Unity's built-in resources (default meshes and textures); never a file in the project.
pub const BUILTIN_GUID: &str = "0000000000000000e000000000000000";

/// The project: root and GUID index.
#[derive(Debug, Clone)]
pub struct Project {
    /// The folder that holds `Assets/`.
    pub root: PathBuf,
    guids: HashMap<String, Asset>,
}

/// One asset known by its `.meta` file.
#[derive(Debug, Clone, PartialEq)]
pub struct Asset {
    /// The asset's path (the meta's path without `.meta`); the file itself may be missing.
    pub path: PathBuf,
    /// The `.meta` file.
    pub meta: PathBuf,
    /// `key: value` lines of the meta (first occurrence of each key, trimmed).
    pub settings: HashMap<String, String>,
}

impl Asset {
    /// An integer setting of the meta (`sRGBTexture`, `filterMode`, `wrapU`, `textureType`).
    pub fn int(&self, key: &str) -> Option<i64> {
        self.settings.get(key).and_then(|v| v.parse().ok())
    }
}

impl Project {
    /// Finds the project of `graph`: `explicit`, else the nearest folder above the graph that
    /// holds `Assets/`.
    pub fn find(graph: &Path, explicit: Option<&Path>) -> Result<Project, ImportError> {
        let root = match explicit {
            Some(dir) => {
                if !dir.join("Assets").is_dir() {
                    return Err(ImportError::new(
                        dir,
                        None,
                        "--unity-project must be a Unity project folder (the folder that holds `Assets/`)",
                    ));
                }
                dir.to_path_buf()
            }
            None => {
                let abs = std::fs::canonicalize(graph).unwrap_or_else(|_| graph.to_path_buf());
                let mut found = None;
                for dir in abs.ancestors().skip(1) {
                    if dir.join("Assets").is_dir() {
                        found = Some(dir.to_path_buf());
                        break;
                    }
                }
                match found {
                    Some(d) => d,
                    None => {
                        return Err(ImportError::new(
                            graph,
                            None,
                            "cannot find the Unity project (no folder above the graph holds `Assets/`); pass --unity-project DIR",
                        ))
                    }
                }
            }
        };
        let mut guids = HashMap::new();
        let mut stack = vec![root.join("Assets")];
        if root.join("Packages").is_dir() {
            stack.push(root.join("Packages"));
        }
        while let Some(dir) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                let p = entry.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().and_then(|e| e.to_str()) == Some("meta") {
                    let Ok(text) = std::fs::read_to_string(&p) else {
                        continue;
                    };
                    let mut settings = HashMap::new();
                    for line in text.lines() {
                        if let Some((k, v)) = line.trim().split_once(':') {
                            settings
                                .entry(k.trim().to_string())
                                .or_insert_with(|| v.trim().to_string());
                        }
                    }
                    if let Some(guid) = settings.get("guid").cloned() {
                        guids.insert(
                            guid,
                            Asset {
                                path: p.with_extension(""),
                                meta: p.clone(),
                                settings,
                            },
                        );
                    }
                }
            }
        }
        Ok(Project { root, guids })
    }

    /// The asset with this GUID.
    pub fn asset(&self, guid: &str) -> Option<&Asset> {
        self.guids.get(guid)
    }

    /// A path relative to the project root, for messages.
    pub fn display(&self, path: &Path) -> String {
        path.strip_prefix(&self.root)
            .unwrap_or(path)
            .display()
            .to_string()
    }
}

/// The GUID inside a Unity object reference string such as
/// `{"texture":{"fileID":2800000,"guid":"…","type":3}}`; `None` for `{"instanceID":0}` or "".
pub fn guid_in(reference: &str) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(reference).ok()?;
    fn find(v: &serde_json::Value) -> Option<String> {
        match v {
            serde_json::Value::Object(m) => {
                if let Some(g) = m.get("guid").and_then(|g| g.as_str()) {
                    return Some(g.to_string());
                }
                m.values().find_map(find)
            }
            _ => None,
        }
    }
    find(&v)
}

/// `to` relative to the folder `from_dir` (both made absolute first), with `/` separators.
pub fn relative(to: &Path, from_dir: &Path) -> PathBuf {
    let abs = |p: &Path| {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        penumbra_graph::normalize_path(&p)
    };
    let (to, from) = (abs(to), abs(from_dir));
    let a: Vec<_> = to.components().collect();
    let b: Vec<_> = from.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &a[common..] {
        out.push(c.as_os_str());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths() {
        assert_eq!(
            relative(Path::new("/a/b/c.png"), Path::new("/a/d")),
            PathBuf::from("../b/c.png")
        );
        assert_eq!(
            relative(Path::new("/a/d/x.wgsl"), Path::new("/a/d")),
            PathBuf::from("x.wgsl")
        );
    }

    #[test]
    fn guids_in_references() {
        assert_eq!(
            guid_in(r#"{"texture":{"fileID":2800000,"guid":"9a2c464dc5ff79c4a8191f95246c3ce5","type":3}}"#).as_deref(),
            Some("9a2c464dc5ff79c4a8191f95246c3ce5")
        );
        assert_eq!(guid_in(r#"{"texture":{"instanceID":0}}"#), None);
        assert_eq!(guid_in(""), None);
    }
}
