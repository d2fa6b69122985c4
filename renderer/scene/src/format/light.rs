//! Lights, their shadow maps, and slide projectors.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::camera::{default_near, default_up};

/// A light of the Phong model. `intensity` scales `color`.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Light {
    /// Light from `direction` (the direction the light travels), no attenuation.
    Directional {
        direction: [f32; 3],
        #[serde(default = "default_rgb_one")]
        color: [f32; 3],
        #[serde(default = "default_intensity")]
        intensity: f32,
        /// Cast shadows through a shadow map (an orthographic view along `direction`).
        shadow: Option<ShadowMap>,
    },
    /// Light from `position`, attenuated by 1 / (c + l·d + q·d²), attenuation = [c, l, q].
    Point {
        position: [f32; 3],
        #[serde(default = "default_rgb_one")]
        color: [f32; 3],
        #[serde(default = "default_intensity")]
        intensity: f32,
        #[serde(default = "default_attenuation")]
        attenuation: [f32; 3],
        /// Cast shadows in every direction through a cube shadow map: six depth passes, one
        /// per face (90° frusta along ±x, ±y, ±z from `position`), into six layers.
        shadow: Option<ShadowMap>,
    },
    /// A point light limited to a cone: zero outside `cutoff_deg` from `direction`, inside
    /// scaled by max(cos angle, 0)^`exponent` (OpenGL's spot model).
    Spot {
        position: [f32; 3],
        direction: [f32; 3],
        #[serde(default = "default_rgb_one")]
        color: [f32; 3],
        #[serde(default = "default_intensity")]
        intensity: f32,
        #[serde(default = "default_attenuation")]
        attenuation: [f32; 3],
        #[serde(default = "default_cutoff")]
        cutoff_deg: f32,
        #[serde(default)]
        exponent: f32,
        /// Cast shadows through a shadow map (a perspective view over the cone).
        shadow: Option<ShadowMap>,
    },
}

impl Light {
    pub fn shadow(&self) -> Option<&ShadowMap> {
        match self {
            Light::Directional { shadow, .. } | Light::Spot { shadow, .. } | Light::Point { shadow, .. } => shadow.as_ref(),
        }
    }

    /// The shadow-map layers (and depth passes) the light's shadow takes: six for a point
    /// light's cube, one otherwise, none without a shadow.
    pub fn shadow_layers(&self) -> u32 {
        match (self, self.shadow()) {
            (_, None) => 0,
            (Light::Point { .. }, Some(_)) => 6,
            _ => 1,
        }
    }
}

/// A shadow map: a depth pass from the light (or projector) into a `resolution`² depth
/// texture, read with a comparison sampler in the main pass. A fragment is lit where its
/// light-space depth − `constant_bias` ≤ the stored depth; the depth pass adds the hardware's
/// slope-scaled bias, `slope_bias` × the depth slope per shadow-map texel.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShadowMap {
    #[serde(default = "default_shadow_resolution")]
    pub resolution: u32,
    /// In depth units (the light's clip depth, 0 at near, 1 at far).
    #[serde(default)]
    pub constant_bias: f32,
    #[serde(default)]
    pub slope_bias: f32,
    #[serde(default)]
    pub filter: ShadowFilter,
    /// Taps per side of `pcf` (odd, 1 to 9).
    #[serde(default = "default_pcf_size")]
    pub pcf_size: u32,
    /// The light's depth range (spot, directional, and a point light's six faces, along each
    /// face's axis; a projector uses its own frustum).
    #[serde(default = "default_near")]
    pub near: f32,
    #[serde(default = "default_shadow_far")]
    pub far: f32,
    /// Directional lights: the centre of the square the map covers, across the light.
    #[serde(default)]
    pub center: [f32; 3],
    /// Directional lights: half the side of that square, in world units. The light's eye
    /// sits at center − direction·(near + far)/2.
    #[serde(default = "default_shadow_half_extent")]
    pub half_extent: f32,
}

fn default_shadow_resolution() -> u32 {
    1024
}
fn default_pcf_size() -> u32 {
    3
}
fn default_shadow_far() -> f32 {
    20.0
}
fn default_shadow_half_extent() -> f32 {
    2.0
}

/// How the shadow map is read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ShadowFilter {
    /// One comparison at the nearest texel: hard, aliased edges.
    Nearest,
    /// The hardware's bilinear comparison filter: four comparisons weighted bilinearly.
    #[default]
    #[serde(rename = "hardware_2x2")]
    Hardware2x2,
    /// Percentage-closer filtering: the mean of `pcf_size`² nearest comparisons one texel apart.
    Pcf,
}

/// A slide projector (or flashlight): a light at `position` looking at `target` through a
/// perspective frustum, whose colour at a point is its texture at the point's projection
/// (the lecture's T = bias · P_light · V_light · V_eye⁻¹ applied to eye-space positions).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Projector {
    pub position: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees (ignored with `frustum`).
    #[serde(default = "default_projector_fov")]
    pub fov_y_deg: f32,
    /// Width / height of the image (ignored with `frustum`).
    #[serde(default = "default_one")]
    pub aspect: f32,
    /// An explicit frustum [left, right, bottom, top] at the near plane.
    pub frustum: Option<[f32; 4]>,
    #[serde(default = "default_near")]
    pub near: f32,
    #[serde(default = "default_shadow_far")]
    pub far: f32,
    /// Name of a texture (read bilinearly, no mips, nothing outside its square). All
    /// projectors' textures must have one size.
    pub texture: String,
    #[serde(default = "default_rgb_one")]
    pub color: [f32; 3],
    #[serde(default = "default_intensity")]
    pub intensity: f32,
    /// Light falls off as 1 / (c + l·d + q·d²) with the distance d.
    #[serde(default = "default_attenuation")]
    pub attenuation: [f32; 3],
    /// What keeps the image off what lies behind the projector.
    #[serde(default)]
    pub reverse: ReverseProjection,
    /// Which of the lecture's two equal formulations computes (s, t, r, q).
    #[serde(default)]
    pub formulation: ProjectorFormulation,
    /// The projected light stops at occluders (the Doom 3 look); the map uses this frustum.
    pub shadow: Option<ShadowMap>,
}

fn default_projector_fov() -> f32 {
    30.0
}
fn default_one() -> f32 {
    1.0
}

/// The remedies for reverse projection: behind the projector q < 0 and (s/q, t/q) lands in
/// the image again, mirrored.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReverseProjection {
    /// No remedy: the artefact shows.
    #[default]
    None,
    /// Objects whose bounding sphere lies wholly behind the projector's plane get no light
    /// from it (objects that straddle the plane keep the artefact).
    Cull,
    /// A clip plane at the projector's near plane, its distance interpolated per vertex.
    ClipPlane,
    /// An attenuation of the projector-space depth that is zero behind the projector:
    /// smoothstep(0, near, q) (the lecture's back-projection factor, computed rather than
    /// read from a 3D texture).
    Attenuation,
    /// The fragment test q < 0.
    QTest,
}

/// Where the projector's matrix starts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProjectorFormulation {
    /// Version 2: T = bias · P · V_light · V_eye⁻¹ applied to eye-space positions (one
    /// matrix for all objects).
    #[default]
    EyeSpace,
    /// Version 1: T = bias · P · V_light · M applied to object-space positions (M per object).
    ObjectSpace,
}

fn default_rgb_one() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn default_intensity() -> f32 {
    1.0
}
fn default_attenuation() -> [f32; 3] {
    [1.0, 0.0, 0.0]
}
fn default_cutoff() -> f32 {
    30.0
}
