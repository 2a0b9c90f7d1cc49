//! Penumbra scenes: the `.scene.toml` format, procedural meshes, glTF import and cameras.
//!
//! Everything here runs on the CPU; the renderer (`penumbra-render`) turns these values into GPU
//! resources. Conventions (see DESIGN.md): right-handed, +Y up, cameras look down -Z, metres;
//! colours in scene files are linear unless a field says otherwise.

#![warn(missing_docs)]
// No panics on input-derived data outside tests (docs/reliability.md, "Panics").
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

pub mod camera;
pub mod environment;
pub mod error;
pub mod features;
mod features_parse;
pub mod gltf_import;
pub mod lights;
mod lights_parse;
pub mod mesh;
mod parse;
pub mod scene;
mod tangents;

pub use camera::{Camera, Projection};
pub use environment::{EnvironmentDesc, EnvironmentMap, EnvironmentSource};
pub use error::SceneError;
pub use features::{
    BloomSettings, CompareFunction, FullScreenPass, QueueFilter, RenderFeature, RenderFeatureKind,
    RenderObjects, RenderPassEvent, SsaoBlur, SsaoSettings, StencilOp, StencilSettings,
};
pub use gltf_import::{
    load_gltf, load_gltf_scene, load_gltf_slice, GltfMaterial, GltfPrimitive, GltfScene,
    GltfSelection,
};
pub use lights::{LightDesc, LightKind, LightShadows, MAX_ADDITIONAL_LIGHTS};
pub use lights_parse::default_inner_angle;
pub use mesh::{Aabb, BuiltinMesh, ImageData, MeshData};
pub use scene::*;
