//! What the renderer bakes before drawing: light maps and ambient occlusion.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// What the renderer bakes on the CPU before drawing: a light map, ambient occlusion, or both,
/// in one square atlas that every lit object's charts share (the objects' second UV set).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bake {
    /// Width and height of the atlas in texels.
    #[serde(default = "default_bake_size")]
    pub size: u32,
    /// Texels kept free around each chart and filled by dilation, so that bilinear filtering
    /// at a chart's border does not read its neighbour.
    #[serde(default = "default_bake_padding")]
    pub padding: u32,
    pub light_map: Option<LightMapBake>,
    pub ambient_occlusion: Option<AmbientOcclusionBake>,
}

/// A light map: per texel, the diffuse light arriving from the scene's lights (with shadows)
/// plus `bounces` indirect bounces, in the units of the Phong model's diffuse term (a surface
/// of diffuse colour k_d lit by a light-map value M reflects k_d · M).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LightMapBake {
    /// Paths per texel for the indirect light (the direct light is exact: one shadow ray per
    /// light).
    #[serde(default = "default_bake_samples")]
    pub samples: u32,
    /// Indirect bounces; 0 bakes direct light only.
    #[serde(default = "default_bake_bounces")]
    pub bounces: u32,
    #[serde(default = "default_bake_seed")]
    pub seed: u64,
}

/// Ambient occlusion: the cosine-weighted fraction of the hemisphere from which the
/// environment is visible, per texel of the atlas and per mesh vertex.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AmbientOcclusionBake {
    /// Rays per texel and per vertex.
    #[serde(default = "default_bake_samples")]
    pub samples: u32,
    /// Occluders farther than this do not count; none: every occluder counts.
    pub max_distance: Option<f32>,
    #[serde(default = "default_occluders")]
    pub occluders: Occluders,
    #[serde(default = "default_bake_seed")]
    pub seed: u64,
}

/// Which geometry occludes in an ambient-occlusion bake.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Occluders {
    /// Only the object itself: the lecture's per-object map, valid wherever the object moves.
    Object,
    /// Every object of the scene where it stands.
    Scene,
}

fn default_bake_size() -> u32 {
    256
}
fn default_bake_padding() -> u32 {
    2
}
fn default_bake_samples() -> u32 {
    64
}
fn default_bake_bounces() -> u32 {
    1
}
fn default_bake_seed() -> u64 {
    1
}
fn default_occluders() -> Occluders {
    Occluders::Object
}
