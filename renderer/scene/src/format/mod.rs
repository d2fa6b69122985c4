//! The scene format, version 1: the one home of every name a scene may use.
//!
//! Every enum of these modules (one per part of the file) is the single definition of its
//! concept: the JSON Schema (`footprint schema`), the harness's lists (`footprint info --json`)
//! and the renderer's choices all come from these types. Fields with a sensible default are optional; unknown fields are
//! rejected (`deny_unknown_fields`).

mod bake;
mod camera;
mod import;
mod light;
mod material;
mod object;
mod output;
mod sampler;
mod texture;
mod texture_use;

pub use bake::{AmbientOcclusionBake, Bake, LightMapBake, Occluders};
pub use camera::{Camera, Projection};
pub use import::GltfImport;
pub use light::{Light, Projector, ProjectorFormulation, ReverseProjection, ShadowFilter, ShadowMap};
pub use material::{
    Blend, BlendComponent, BlendFactor, BlendOperation, Combiner, CompareFunction, Cull, Environment, EnvironmentSource, Material,
    MetallicRoughnessMap, Mirror, MirrorMethod, OcclusionMap, Shading, Source, Stage,
};
pub use object::{Impostor, Mesh, Object, Scale, Transform};
pub use output::{Antialiasing, Output, OutputView, SmaaPreset, SsaaGrid};
pub use sampler::{AddressMode, BorderColor, FilterMode, Reconstruction, Sampler, SamplerMethod};
pub use texture::{
    BakedMap, Bc1Mode, Compression, CubeTexture, GltfImage, LineTexture, MipGeneration, MipKernel, Procedural, Texture, TextureKind,
    VolumeTexture,
};
pub use texture_use::{identity4, AnimationKey, Interpolation, PlaneSpace, TexCoordSource, TextureAnimation, TextureUse, UvTransform};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub const FORMAT_VERSION: u32 = 1;

/// A scene: what to draw, from where, into what image.
///
/// Conventions: right-handed world, y up; the camera looks from `eye` to `target`; WebGPU clip
/// depth 0..1; texture coordinate (0,0) is the top-left corner of the image file and v grows
/// downward (as in glTF and WebGPU). Colours are linear-light RGB(A).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Format version; only 1 exists.
    #[serde(default = "default_version")]
    pub version: u32,
    #[serde(default)]
    pub output: Output,
    pub camera: Camera,
    /// Textures by name.
    #[serde(default)]
    pub textures: BTreeMap<String, Texture>,
    /// Samplers by name, with WebGPU's names and defaults.
    #[serde(default)]
    pub samplers: BTreeMap<String, Sampler>,
    /// Materials by name.
    #[serde(default)]
    pub materials: BTreeMap<String, Material>,
    /// Ambient light colour (linear RGB); the material's `ambient` reflects it.
    #[serde(default = "default_ambient_light")]
    pub ambient_light: [f32; 3],
    #[serde(default)]
    pub lights: Vec<Light>,
    #[serde(default)]
    pub objects: Vec<Object>,
    /// Light maps and ambient occlusion baked by the renderer (`footprint bake`).
    #[serde(default)]
    pub bake: Option<Bake>,
    /// Slide projectors (projective texturing, `projection.rs`); each lights the scene
    /// through its texture.
    #[serde(default)]
    pub projectors: Vec<Projector>,
    /// The scene's time in seconds: texture animations are evaluated at it (`footprint
    /// render --frames N --fps F` renders frame k at time + k / F).
    #[serde(default)]
    pub time: f32,
    /// glTF 2.0 files placed in the scene, each expanded into objects, materials, textures
    /// and samplers of its own (named `import<i>:...`) when the scene is read.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub imports: Vec<GltfImport>,
    /// What the glTF files read into this scene have that footprint does not draw, one line
    /// each with its JSON pointer (listed in the stats); not part of the file.
    #[serde(skip)]
    pub import_ignored: Vec<String>,
}

fn default_version() -> u32 {
    FORMAT_VERSION
}
fn default_ambient_light() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
