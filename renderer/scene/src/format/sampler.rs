//! Samplers: wrap modes, filters, level-of-detail clamps and the filtering method.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AddressMode {
    Repeat,
    MirrorRepeat,
    ClampToEdge,
    /// Texels outside [0,1] read `border_color`.
    ClampToBorder,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FilterMode {
    Nearest,
    Linear,
}

/// The border colours Vulkan and wgpu offer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BorderColor {
    TransparentBlack,
    OpaqueBlack,
    OpaqueWhite,
}

/// How a texture is filtered: by the GPU's sampler, or by a filter written in WGSL
/// (`wgsl/filtering/filtering.wgsl`) that honours the sampler's wrap modes, border colour, LOD bias and
/// clamps. Shader methods measure the pixel's footprint in texture space from the screen-space
/// derivatives of the texture coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SamplerMethod {
    /// The GPU sampler with `mag_filter`, `min_filter`, `mipmap_filter` and `max_anisotropy`.
    Hardware,
    /// N trilinear probes along the footprint's major axis, N = min(ceil(Pmax / Pmin),
    /// max_anisotropy), at LOD log2(Pmax / N).
    FootprintAssembly,
    /// Heckbert's elliptically weighted average with a Gaussian, over the footprint's ellipse
    /// (its eccentricity clamped to max_anisotropy), blended between the two nearest levels.
    Ewa,
    /// The mean over the footprint's bounding rectangle from a summed-area table of level 0
    /// (64-bit integer sums, built on the GPU).
    SummedArea,
    /// Anisotropically down-sampled levels (w / 2^i × h / 2^j), the level chosen per axis.
    Ripmap,
    /// Ground truth: `reference_samples`² stratified samples over the pixel, each a bilinear
    /// reconstruction of level 0, averaged in linear light.
    Reference,
}

/// How shader methods reconstruct the texture where it is magnified (LOD ≤ 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Reconstruction {
    /// The tent filter over 2×2 texels.
    Bilinear,
    /// The Catmull-Rom cubic (interpolating, slightly sharpening) over 4×4 texels.
    CatmullRom,
    /// The cubic B-spline (smooth, not interpolating) over 4×4 texels.
    BSpline,
    /// A Gaussian with σ = 0.5 texel over 4×4 texels: the lecture's "substitute sinc by Gaussian".
    Gaussian,
}

/// A sampler, with WebGPU's names and defaults.
///
/// A texture gets a mip chain only if a sampler that reads it has `lod_max_clamp` > 0; so
/// `lod_max_clamp: 0` gives plain nearest or bilinear filtering with no mips, and
/// `mipmap_filter` then chooses between nearest-mip and trilinear.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Sampler {
    #[serde(default = "default_address")]
    pub address_mode_u: AddressMode,
    #[serde(default = "default_address")]
    pub address_mode_v: AddressMode,
    /// The address mode along r, for 3D textures (default `clamp_to_edge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub address_mode_w: Option<AddressMode>,
    /// Used by `clamp_to_border`.
    #[serde(default = "default_border")]
    pub border_color: BorderColor,
    #[serde(default = "default_filter")]
    pub mag_filter: FilterMode,
    #[serde(default = "default_filter")]
    pub min_filter: FilterMode,
    #[serde(default = "default_filter")]
    pub mipmap_filter: FilterMode,
    /// 1 to 16; above 1 every filter must be `linear` (WebGPU's rule).
    #[serde(default = "default_anisotropy")]
    pub max_anisotropy: u16,
    #[serde(default)]
    pub lod_min_clamp: f32,
    #[serde(default = "default_lod_max")]
    pub lod_max_clamp: f32,
    /// Added to the computed level of detail before clamping (applied in the shader with
    /// `textureSampleBias`, since WebGPU samplers have no bias); -16 to 15.99.
    #[serde(default)]
    pub lod_bias: f32,
    #[serde(default = "default_method")]
    pub method: SamplerMethod,
    /// Samples per pixel side of the `reference` method (1 to 64; 16 gives 256 per pixel).
    #[serde(default = "default_reference_samples")]
    pub reference_samples: u32,
    /// Magnification reconstruction of the shader methods; `hardware` is always bilinear.
    #[serde(default = "default_reconstruction")]
    pub reconstruction: Reconstruction,
}

fn default_method() -> SamplerMethod {
    SamplerMethod::Hardware
}
fn default_reference_samples() -> u32 {
    16
}
fn default_reconstruction() -> Reconstruction {
    Reconstruction::Bilinear
}

fn default_address() -> AddressMode {
    AddressMode::ClampToEdge
}
fn default_border() -> BorderColor {
    BorderColor::TransparentBlack
}
fn default_filter() -> FilterMode {
    FilterMode::Nearest
}
fn default_anisotropy() -> u16 {
    1
}
fn default_lod_max() -> f32 {
    32.0
}

impl Sampler {
    /// Whether sampling through this sampler can read levels beyond 0 of a mip chain.
    pub fn reads_mips(&self) -> bool {
        self.lod_max_clamp > 0.0 && matches!(self.method, SamplerMethod::Hardware | SamplerMethod::FootprintAssembly | SamplerMethod::Ewa)
    }
}
