//! Export of one compiled variant through naga's backends (WGSL, GLSL, HLSL, MSL, SPIR-V), with
//! naga_oil's decorated names (`get_main_light_atX_naga_oil_mod_X...X`) turned back into
//! readable ones (`get_main_light_at`, or `lighting_get_main_light_at` when two modules define
//! the same name).

use std::collections::{HashMap, HashSet};

use naga::valid::{Capabilities, ValidationFlags, Validator};

/// An export target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportTarget {
    /// Standalone WGSL (imports resolved, keywords applied).
    Wgsl,
    /// GLSL 4.50 core, one file per entry point (`.vert`, `.frag`).
    Glsl,
    /// HLSL shader model 5.1.
    Hlsl,
    /// Metal Shading Language.
    Msl,
    /// SPIR-V binary.
    SpirV,
}

impl ExportTarget {
    /// Parses `wgsl`, `glsl`, `hlsl`, `msl`, `spirv`.
    pub fn parse(name: &str) -> Option<ExportTarget> {
        Some(match name.to_ascii_lowercase().as_str() {
            "wgsl" => ExportTarget::Wgsl,
            "glsl" => ExportTarget::Glsl,
            "hlsl" => ExportTarget::Hlsl,
            "msl" | "metal" => ExportTarget::Msl,
            "spirv" | "spv" => ExportTarget::SpirV,
            _ => return None,
        })
    }
}

/// One exported file.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedFile {
    /// File extension (`wgsl`, `vert`, `frag`, `hlsl`, `metal`, `spv`).
    pub extension: &'static str,
    /// Contents (text as UTF-8, SPIR-V as little-endian words).
    pub contents: Vec<u8>,
}

const DECORATION: &str = "X_naga_oil_mod_X";

/// RFC 4648 base32 (no padding), as naga_oil encodes module paths.
fn base32_decode(text: &str) -> Option<String> {
    let mut bits: u64 = 0;
    let mut count = 0;
    let mut out = Vec::new();
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'2'..=b'7' => c - b'2' + 26,
            _ => return None,
        };
        bits = (bits << 5) | u64::from(v);
        count += 5;
        if count >= 8 {
            count -= 8;
            out.push((bits >> count) as u8);
            bits &= (1 << count) - 1;
        }
    }
    String::from_utf8(out).ok()
}

/// (item, module path) of a decorated name, or `None`.
fn split_decorated(name: &str) -> Option<(String, String)> {
    let at = name.find(DECORATION)?;
    let item = &name[..at];
    let encoded = name[at + DECORATION.len()..].strip_suffix('X')?;
    Some((item.to_string(), base32_decode(encoded)?))
}

/// Renames naga_oil's decorated names in a module to readable ones.
pub fn undecorate_module(module: &mut naga::Module) {
    // Collect every name first, to detect collisions.
    let mut names: Vec<String> = Vec::new();
    for (_, t) in module.types.iter() {
        names.extend(t.name.clone());
    }
    for (_, f) in module.functions.iter() {
        names.extend(f.name.clone());
    }
    for (_, g) in module.global_variables.iter() {
        names.extend(g.name.clone());
    }
    for (_, c) in module.constants.iter() {
        names.extend(c.name.clone());
    }
    let mut plain_count: HashMap<String, usize> = HashMap::new();
    let undecorated: HashSet<String> = names
        .iter()
        .filter(|n| !n.contains(DECORATION))
        .cloned()
        .collect();
    for n in &names {
        let plain = split_decorated(n)
            .map(|(i, _)| i)
            .unwrap_or_else(|| n.clone());
        *plain_count.entry(plain).or_default() += 1;
    }
    let rename = |name: &mut Option<String>| {
        let Some(n) = name.as_ref() else { return };
        let Some((item, module_path)) = split_decorated(n) else {
            return;
        };
        let unique =
            plain_count.get(&item).copied().unwrap_or(0) == 1 && !undecorated.contains(&item);
        let new = if unique {
            item
        } else {
            let short = module_path.rsplit("::").next().unwrap_or("module");
            format!("{short}_{item}")
        };
        *name = Some(new);
    };
    // Types live in a UniqueArena (no mutable iteration): replace each renamed one.
    let type_handles: Vec<_> = module.types.iter().map(|(h, _)| h).collect();
    for h in type_handles {
        let mut ty = module.types[h].clone();
        rename(&mut ty.name);
        if ty.name != module.types[h].name && module.types.get(&ty).is_none() {
            // Keeps the handle: the new value takes the old one's index.
            module.types.replace(h, ty);
        }
    }
    for (_, f) in module.functions.iter_mut() {
        rename(&mut f.name);
    }
    for (_, g) in module.global_variables.iter_mut() {
        rename(&mut g.name);
    }
    for (_, c) in module.constants.iter_mut() {
        rename(&mut c.name);
    }
}

/// Writes one variant's module with a backend. `entry_points` are (stage, name); GLSL writes
/// one file per entry point.
pub fn export_module(
    module: &naga::Module,
    entry_points: &[(naga::ShaderStage, String)],
    target: ExportTarget,
) -> Result<Vec<ExportedFile>, String> {
    let mut module = module.clone();
    undecorate_module(&mut module);
    let info = Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .map_err(|e| format!("validation after renaming failed: {e}"))?;
    let text = |s: String| s.into_bytes();
    Ok(match target {
        ExportTarget::Wgsl => vec![ExportedFile {
            extension: "wgsl",
            contents: text(
                naga::back::wgsl::write_string(
                    &module,
                    &info,
                    naga::back::wgsl::WriterFlags::empty(),
                )
                .map_err(|e| format!("WGSL: {e}"))?,
            ),
        }],
        ExportTarget::Glsl => {
            let mut binding_map = naga::back::glsl::BindingMap::default();
            for (_, g) in module.global_variables.iter() {
                if let Some(b) = &g.binding {
                    // Flattened: group * 16 + binding (OpenGL has one binding space per kind).
                    binding_map.insert(*b, (b.group * 16 + b.binding) as u8);
                }
            }
            let options = naga::back::glsl::Options {
                version: naga::back::glsl::Version::Desktop(450),
                binding_map,
                ..Default::default()
            };
            let mut files = Vec::new();
            for (stage, name) in entry_points {
                let pipeline = naga::back::glsl::PipelineOptions {
                    shader_stage: *stage,
                    entry_point: name.clone(),
                    multiview: None,
                };
                let mut out = String::new();
                let mut writer = naga::back::glsl::Writer::new(
                    &mut out,
                    &module,
                    &info,
                    &options,
                    &pipeline,
                    naga::proc::BoundsCheckPolicies::default(),
                )
                .map_err(|e| format!("GLSL ({name}): {e}"))?;
                writer.write().map_err(|e| format!("GLSL ({name}): {e}"))?;
                files.push(ExportedFile {
                    extension: match stage {
                        naga::ShaderStage::Vertex => "vert",
                        naga::ShaderStage::Fragment => "frag",
                        _ => "comp",
                    },
                    contents: text(out),
                });
            }
            files
        }
        ExportTarget::Hlsl => {
            let options = naga::back::hlsl::Options::default();
            let pipeline = naga::back::hlsl::PipelineOptions::default();
            let mut out = String::new();
            naga::back::hlsl::Writer::new(&mut out, &options, &pipeline)
                .write(&module, &info, None)
                .map_err(|e| format!("HLSL: {e}"))?;
            vec![ExportedFile {
                extension: "hlsl",
                contents: text(out),
            }]
        }
        ExportTarget::Msl => {
            let (out, _) = naga::back::msl::write_string(
                &module,
                &info,
                // MSL 2.1: what wgpu's Metal backend targets (instance_id needs 1.2 or later).
                &naga::back::msl::Options {
                    lang_version: (2, 1),
                    ..Default::default()
                },
                &naga::back::msl::PipelineOptions::default(),
            )
            .map_err(|e| format!("MSL: {e}"))?;
            vec![ExportedFile {
                extension: "metal",
                contents: text(out),
            }]
        }
        ExportTarget::SpirV => {
            let words = naga::back::spv::write_vec(&module, &info, &Default::default(), None)
                .map_err(|e| format!("SPIR-V: {e}"))?;
            vec![ExportedFile {
                extension: "spv",
                contents: words.iter().flat_map(|w| w.to_le_bytes()).collect(),
            }]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_naga_oil_decorations() {
        let (item, module) =
            split_decorated("get_main_light_atX_naga_oil_mod_XOBSW45LNMJZGCOR2NRUWO2DUNFXGOX")
                .unwrap();
        assert_eq!(item, "get_main_light_at");
        assert_eq!(module, "penumbra::lighting");
        assert!(split_decorated("plain").is_none());
    }
}
