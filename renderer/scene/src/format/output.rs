//! The image a scene renders into: its size, background, antialiasing and view.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The image to render.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Width in pixels.
    #[serde(default = "default_size")]
    pub width: u32,
    /// Height in pixels.
    #[serde(default = "default_size")]
    pub height: u32,
    /// Clear colour, linear RGBA.
    #[serde(default = "default_background")]
    pub background: [f32; 4],
    /// Full-scene antialiasing (default none).
    #[serde(default)]
    pub antialiasing: Antialiasing,
    /// What the pixels show: the shaded image (default), or a measurement view.
    #[serde(default, skip_serializing_if = "OutputView::is_shaded")]
    pub view: OutputView,
}

/// What the main pass writes to the Rgba16Float target.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum OutputView {
    /// The light model and textures.
    #[default]
    Shaded,
    /// Red, green = the (s, t) at which each fragment's base texture is read, as interpolated
    /// (after texgen, the texture matrix and the division by q; the transformed mesh UVs for
    /// untextured and multitexture materials), unclamped; blue 0, alpha 1. Read the linear
    /// output (`--linear`, .npy): f16 keeps 11 significant bits, the PNG only 8.
    Texcoords,
    /// The level of detail of each fragment's base texture use (wgsl/views/lod.wgsl), from
    /// the screen-space derivatives of its coordinates in level-0 texels: red λ = log2 ρ, ρ
    /// the longer of the two derivative vectors (before bias and clamps); green the
    /// anisotropy ratio Pmax/Pmin (at most 4096); blue the level the hardware sampler reads
    /// by Vulkan's rules (log2(Pmax/N) with N = min(⌈Pmax/Pmin⌉, max_anisotropy), plus the
    /// bias, clamped to the sampler's clamps and the texture's levels, rounded for a nearest
    /// mipmap filter); alpha 1. Fragments without a 2D base texture write 0 with alpha 0.
    /// Read the linear output (.npy); the PNG is λ in false colour (−2 blue … 10 red).
    Lod,
}

impl OutputView {
    fn is_shaded(&self) -> bool {
        *self == OutputView::Shaded
    }
}

fn default_size() -> u32 {
    256
}
fn default_background() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

impl Default for Output {
    fn default() -> Self {
        Output {
            width: default_size(),
            height: default_size(),
            background: default_background(),
            antialiasing: Antialiasing::None {},
            view: OutputView::Shaded,
        }
    }
}

/// Full-scene antialiasing: how geometric edges (and alpha-tested cut-outs) are smoothed.
/// Every method renders into the same Rgba16Float target in linear light; the extra targets
/// and passes a method needs are made only when a scene asks for it (`renderer::aa`).
///
/// Each variant is an object (`{"method": "fxaa"}`), so that an unknown field is an error for
/// every method (serde ignores extra fields of an internally tagged unit variant).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum Antialiasing {
    /// One sample per pixel, at its centre.
    None {},
    /// Multisampling: `samples` coverage and depth samples per pixel with one fragment-shader
    /// evaluation per pixel and triangle (at the pixel centre, so textures are filtered once,
    /// at the pixel's footprint), resolved (averaged in linear light) into the output. Only
    /// edges are supersampled; no sample-rate shading. `samples` must be a count the adapter
    /// offers for the render target (`footprint info`: lavapipe offers 4).
    Msaa {
        #[serde(default = "default_msaa_samples")]
        samples: u32,
    },
    /// Supersampling: `factor`² full renders per pixel, each with the camera shifted by a
    /// sub-pixel offset of the grid (and the samplers' LOD bias lowered by log2 `factor`, so
    /// each sample reads the texture at its own footprint, as a `factor`× larger image
    /// would), then box-filtered in linear light on the GPU (wgsl/antialiasing/downsample.wgsl).
    /// `factor` is 2 to 8.
    Ssaa {
        #[serde(default = "default_ssaa_factor")]
        factor: u32,
        #[serde(default)]
        grid: SsaaGrid,
    },
    /// FXAA 3.11, quality preset 12 (wgsl/antialiasing/fxaa.wgsl): a post-process pass over the
    /// rendered image that finds edges by perceptual luma contrast and re-samples across them.
    Fxaa {},
    /// Morphological antialiasing (Reshetov's MLAA in SMAA 1×'s three passes), compact
    /// (wgsl/antialiasing/mlaa.wgsl): luma edge detection with local contrast adaptation,
    /// blending weights from the length of each edge and the crossing edges at its ends (the
    /// revectorised line integrated analytically; no area texture, no diagonal or corner
    /// patterns), and neighbourhood blending in linear light: three post-process passes.
    Mlaa {},
    /// SMAA 1×, the reference implementation (Jimenez et al.'s SMAA.hlsl with its precomputed
    /// area and search textures, through the vendored `smaa` crate) at one of its presets
    /// (`preset`, default high): luma edge detection, blending weights (with diagonal and
    /// corner patterns at high and ultra), neighbourhood blending; three post-process passes,
    /// timed together as one.
    Smaa {
        // Left out of the stats' echo when high, as they were before presets could be chosen;
        // the schema still gives the default (schemars leaves it out with skip_serializing_if).
        #[serde(default, skip_serializing_if = "SmaaPreset::is_high")]
        #[schemars(extend("default" = "high"))]
        preset: SmaaPreset,
    },
}

impl Default for Antialiasing {
    fn default() -> Self {
        Antialiasing::None {}
    }
}

/// The sub-pixel sample positions of supersampling, n = `factor`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SsaaGrid {
    /// ((i + ½)/n, (j + ½)/n): a regular n×n grid; only n distinct positions per axis.
    #[default]
    Ordered,
    /// ((n·i + j + ½)/n², (n·j + n − 1 − i + ½)/n²): the n×n grid rotated by atan(1/n), so
    /// all n² samples have distinct x and distinct y (n-rooks), which resolves near-horizontal
    /// and near-vertical edges into n² levels instead of n.
    Rotated,
}

/// SMAA.hlsl's presets, as the reference defines them: the luma edge threshold, the steps of
/// the search for an edge's ends (each step reads two texels), and the diagonal and corner
/// patterns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SmaaPreset {
    /// Threshold 0.15, 4 search steps, no diagonal or corner detection.
    Low,
    /// Threshold 0.1, 8 search steps, no diagonal or corner detection.
    Medium,
    /// Threshold 0.1, 16 search steps, 8 diagonal search steps, corner rounding 25%.
    #[default]
    High,
    /// Threshold 0.05, 32 search steps, 16 diagonal search steps, corner rounding 25%.
    Ultra,
}

impl SmaaPreset {
    fn is_high(&self) -> bool {
        *self == SmaaPreset::High
    }
}

fn default_msaa_samples() -> u32 {
    4
}
fn default_ssaa_factor() -> u32 {
    2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_gives_the_smaa_preset_that_serde_defaults_to() {
        let schema = serde_json::to_value(schemars::schema_for!(Antialiasing)).unwrap();
        let smaa = schema["oneOf"].as_array().unwrap().iter().find(|b| b["properties"]["method"]["const"] == "smaa").unwrap();
        assert_eq!(smaa["properties"]["preset"]["default"], serde_json::to_value(SmaaPreset::default()).unwrap());
        let parsed: Antialiasing = serde_json::from_str(r#"{"method": "smaa"}"#).unwrap();
        assert_eq!(parsed, Antialiasing::Smaa { preset: SmaaPreset::default() });
        // the default is not echoed, so the stats of a scene without a preset are what they were
        assert_eq!(serde_json::to_value(parsed).unwrap(), serde_json::json!({"method": "smaa"}));
    }
}
