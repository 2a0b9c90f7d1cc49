//! Penumbra shader assets: the `.shader.toml` format (Unity's ShaderLab equivalent), keyword
//! declarations and variant keys, material property layouts, and the WGSL shader library
//! composed with naga_oil.
//!
//! Everything here runs on the CPU; compiled variants are naga modules that the renderer hands
//! to wgpu.

#![warn(missing_docs)]

pub mod asset;
pub mod cache;
pub mod compile;
pub mod error;
pub mod layout;
pub mod library;
mod parse;
pub mod variant;

pub use asset::*;
pub use cache::{CacheMode, CacheStats};
pub use compile::{CompiledVariant, ShaderCompiler};
pub use error::ShaderError;
pub use layout::{MaterialLayout, TextureBinding, UniformField};
pub use variant::VariantKey;
