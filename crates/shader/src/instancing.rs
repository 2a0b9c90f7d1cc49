//! Instanced object values: every entry point that reads the library's per-instance `object`
//! must first select its instance with `setup_instance_id` (URP's UNITY_SETUP_INSTANCE_ID),
//! else it would shade with zeroed matrices. A composed variant is checked here, so the
//! mistake is an error naming the pass and entry point instead of a black or missing object.

use crate::asset::{PassDesc, ShaderAsset};
use crate::compile::CompiledVariant;
use crate::error::ShaderError;

/// naga_oil's decorated name of `penumbra::globals::object` starts with this.
const OBJECT_GLOBAL: &str = "objectX_naga_oil_mod_X";

/// Checks that each entry point of `variant` that reads `object` also writes it (calls
/// `setup_instance_id`).
pub fn check_instance_setup(
    variant: &CompiledVariant,
    asset: &ShaderAsset,
    pass: &PassDesc,
) -> Result<(), ShaderError> {
    let module = &variant.module;
    let Some((object, _)) = module.global_variables.iter().find(|(_, g)| {
        g.space == naga::AddressSpace::Private
            && g.name
                .as_deref()
                .is_some_and(|n| n.starts_with(OBJECT_GLOBAL))
    }) else {
        return Ok(());
    };
    for (index, entry) in module.entry_points.iter().enumerate() {
        let used = variant.info.get_entry_point(index)[object];
        if used.contains(naga::valid::GlobalUse::READ)
            && !used.contains(naga::valid::GlobalUse::WRITE)
        {
            let file = pass
                .source_path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| asset.name.clone());
            let hint = match entry.stage {
                naga::ShaderStage::Vertex => "take the vertex input as `penumbra::globals::Attributes` and call `setup_instance_id(input.instance_id)` first",
                _ => "pass the instance on from the vertex stage (`@location(N) @interpolate(flat) instance_id: u32`, set from `input.instance_id`) and call `setup_instance_id(input.instance_id)` first",
            };
            return Err(ShaderError::Wgsl {
                file,
                location: None,
                pass: pass.name.clone(),
                keywords: String::new(),
                message: format!(
                    "entry point `{}` reads the object's values (transforms, receive shadows) without selecting its instance; {hint}, as URP's UNITY_SETUP_INSTANCE_ID",
                    entry.name
                ),
            });
        }
    }
    Ok(())
}
