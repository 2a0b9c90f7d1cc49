//! The WGSL shader library (`crates/shader/wgsl/*.wgsl`), one module per concern, each starting
//! with `#define_import_path penumbra::<name>`. docs/shader-library.md documents every function.
//!
//! | module | concern |
//! |---|---|
//! | `penumbra::globals` | frame (group 0) and object (group 1) uniforms, shadow map bindings |
//! | `penumbra::fog` | URP's fog: `fog_intensity`, `mix_fog` |
//! | `penumbra::transforms` | object / world / view / clip transforms, view direction |
//! | `penumbra::shadows` | main-light cascades, shadow sampling and filtering, caster bias |
//! | `penumbra::lights` | additional lights' buffers, URP's distance and angle attenuation, the cluster lookup |
//! | `penumbra::lighting` | `InputData`, `SurfaceData`, `Light`, Lambert, Blinn-Phong, ambient |
//! | `penumbra::pbr` | URP's physically based Lit: `BrdfData`, GGX specular, environment BRDF, `fragment_pbr` |
//! | `penumbra::fullscreen` | full-screen passes: the screen triangle, the blit source, world position from depth |

/// (file name, source) of every library module, in dependency order: a module only imports
/// modules listed before it (naga_oil requires imports to be registered first).
pub const MODULES: &[(&str, &str)] = &[
    ("globals.wgsl", include_str!("../wgsl/globals.wgsl")),
    ("fog.wgsl", include_str!("../wgsl/fog.wgsl")),
    ("transforms.wgsl", include_str!("../wgsl/transforms.wgsl")),
    ("shadows.wgsl", include_str!("../wgsl/shadows.wgsl")),
    ("lights.wgsl", include_str!("../wgsl/lights.wgsl")),
    ("environment.wgsl", include_str!("../wgsl/environment.wgsl")),
    ("lighting.wgsl", include_str!("../wgsl/lighting.wgsl")),
    ("pbr.wgsl", include_str!("../wgsl/pbr.wgsl")),
    ("fullscreen.wgsl", include_str!("../wgsl/fullscreen.wgsl")),
];

/// (file name, source) of the tonemapping post pass: a whole shader, not an importable module.
pub const TONEMAP: (&str, &str) = ("tonemap.wgsl", include_str!("../wgsl/tonemap.wgsl"));

/// (file name, source) of the skybox pass: a whole shader, not an importable module.
pub const SKYBOX: (&str, &str) = ("skybox.wgsl", include_str!("../wgsl/skybox.wgsl"));

/// The repository path of a library file, as error messages name it.
pub fn module_path(file_name: &str) -> String {
    format!("crates/shader/wgsl/{file_name}")
}

/// The import path a module declares (`penumbra::lighting` for lighting.wgsl), read from its
/// `#define_import_path` line.
pub fn import_path(source: &str) -> Option<&str> {
    source.lines().find_map(|line| {
        line.trim()
            .strip_prefix("#define_import_path")
            .map(str::trim)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_module_declares_its_penumbra_path() {
        for (file, source) in MODULES {
            let stem = file.strip_suffix(".wgsl").unwrap();
            assert_eq!(
                import_path(source),
                Some(format!("penumbra::{stem}").as_str()),
                "{file}"
            );
        }
    }
}
