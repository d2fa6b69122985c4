//! The camera the scene is seen from.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    Perspective,
    Orthographic,
}

/// A camera looking from `eye` to `target`.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    #[serde(default = "default_projection")]
    pub projection: Projection,
    pub eye: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees (perspective).
    #[serde(default = "default_fov")]
    pub fov_y_deg: f32,
    /// Height of the view volume in world units (orthographic); its width follows the aspect.
    #[serde(default = "default_ortho_height")]
    pub ortho_height: f32,
    /// Near plane distance, > 0 for perspective.
    #[serde(default = "default_near")]
    pub near: f32,
    /// Far plane distance, > near.
    #[serde(default = "default_far")]
    pub far: f32,
}

fn default_projection() -> Projection {
    Projection::Perspective
}
pub(super) fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    60.0
}
fn default_ortho_height() -> f32 {
    2.0
}
pub(super) fn default_near() -> f32 {
    0.1
}
fn default_far() -> f32 {
    100.0
}
