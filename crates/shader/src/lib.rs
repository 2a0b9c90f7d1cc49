//! Penumbra shader assets: the `.shader.toml` format (Unity's ShaderLab equivalent), keyword
//! declarations and variant keys, material property layouts, and the WGSL shader library
//! composed with naga_oil.
//!
//! Everything here runs on the CPU; compiled variants are naga modules that the renderer hands
//! to wgpu.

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

pub mod asset;
pub mod cache;
pub mod compile;
pub mod error;
pub mod instancing;
pub mod keywords;
pub mod layout;
pub mod library;
pub mod material;
mod parse;
pub mod prepared;
pub mod variant;

pub use asset::*;
pub use cache::{CacheMode, CacheStats};
pub use compile::{CompiledVariant, ShaderCompiler};
pub use error::ShaderError;
pub use keywords::{pipeline_keywords, PIPELINE_KEYWORDS};
pub use layout::{MaterialLayout, TextureBinding, UniformField};
pub use material::{DefaultTexture, Material, MaterialValue, TextureSource};
pub use prepared::{
    prepare_scene, LoadedShader, PreparedDraw, PreparedMaterial, PreparedMesh, PreparedScene,
    ShaderSource, StandardShaders,
};
pub use variant::VariantKey;
