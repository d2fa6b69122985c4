//! `imports`: a glTF 2.0 file placed in a scene, with the overrides the lecture studies
//! (expanded by `gltf_file::expand_imports`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::object::Transform;
use super::sampler::SamplerMethod;
use super::texture_use::TexCoordSource;

/// How a footprint scene places a glTF file: its default scene's objects, materials, textures
/// and samplers, under `transform`, with what the lecture studies overridden on every texture
/// use it brings.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GltfImport {
    /// A `.gltf` or `.glb` file relative to the scene file.
    pub file: String,
    /// Applied to the file's scene (before its own node transforms).
    #[serde(default)]
    pub transform: Transform,
    /// Replaces the filtering method of every sampler the file brings.
    pub method: Option<SamplerMethod>,
    /// Replaces the anisotropy of every sampler the file brings (its filters then linear, as
    /// WebGPU requires above 1).
    pub max_anisotropy: Option<u16>,
    /// Replaces the coordinate source of every texture use the file brings (texgen).
    pub coordinates: Option<TexCoordSource>,
}
