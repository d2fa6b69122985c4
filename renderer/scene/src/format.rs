//! The scene format, version 1: the one home of every name a scene may use.
//!
//! Every enum here is the single definition of its concept: the JSON Schema (`footprint
//! schema`), the harness's lists (`footprint info --json`) and the renderer's choices all
//! come from these types. Fields with a sensible default are optional; unknown fields are
//! rejected (`deny_unknown_fields`).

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
}

fn default_version() -> u32 {
    FORMAT_VERSION
}
fn default_ambient_light() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}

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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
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
        Output { width: default_size(), height: default_size(), background: default_background(), antialiasing: Antialiasing::None {}, view: OutputView::Shaded }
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
    /// SMAA 1×-style morphological antialiasing, compact (wgsl/antialiasing/smaa.wgsl): luma edge
    /// detection with local contrast adaptation, blending weights from the length of each
    /// edge and the crossing edges at its ends (MLAA's revectorised line, integrated
    /// analytically instead of SMAA's precomputed area texture; no diagonal patterns), and
    /// neighbourhood blending in linear light: three post-process passes.
    Smaa {},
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

fn default_msaa_samples() -> u32 {
    4
}
fn default_ssaa_factor() -> u32 {
    2
}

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
fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    60.0
}
fn default_ortho_height() -> f32 {
    2.0
}
fn default_near() -> f32 {
    0.1
}
fn default_far() -> f32 {
    100.0
}

/// A texture: an image file or a procedural pattern (exactly one of `file`, `procedural`).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Texture {
    /// PNG or JPEG file, relative to the scene file.
    pub file: Option<String>,
    /// A pattern generated by the renderer.
    pub procedural: Option<Procedural>,
    /// Whether the texel values are sRGB-encoded (decoded to linear light when sampled, and
    /// mip levels averaged in linear light). Default true for files, false for procedurals.
    pub srgb: Option<bool>,
    /// The filter that makes each mip level from the one above it (used only when a sampler
    /// reads mips).
    #[serde(default)]
    pub mip_kernel: MipKernel,
    /// Where the mip chain is made: by a compute shader (`gpu`) or by the CPU reference
    /// (`cpu`); both give the same texels to within 1/255.
    #[serde(default)]
    pub mip_generation: MipGeneration,
    /// How the texels are stored on the GPU.
    #[serde(default)]
    pub compression: Compression,
    /// The BC1 encoder, with `compression: bc1` (default `fast`).
    pub bc1_mode: Option<Bc1Mode>,
    /// A cube texture (six square faces), read with three-dimensional coordinates such as
    /// `reflection_map` and `normal_map`; instead of `file` and `procedural`.
    pub cube: Option<CubeTexture>,
    /// A map this scene's `bake` makes, baked by the renderer before the frame is drawn (as
    /// `footprint bake` would write it), instead of `file` and `procedural`. Read it through
    /// `uv_set` 1, the atlas coordinates. Stored sRGB-encoded in 8 bits (decoded to linear
    /// light by the sampler before filtering, like a photo: finer steps in the dark where
    /// shadows are), values clamped to [0, 1]; `srgb` is not given.
    pub baked: Option<BakedMap>,
}

/// One of the maps of a scene's `bake`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BakedMap {
    /// The light map: the diffuse light M per texel (the scene needs `bake.light_map`).
    LightMap,
    /// Ambient occlusion per texel, grey (the scene needs `bake.ambient_occlusion`).
    AmbientOcclusion,
}

/// A cube texture: six square faces in WebGPU's order +x, −x, +y, −y, +z, −z, either files of
/// one size or the procedural direction gradient. Sampled at level 0 (no mips).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum CubeTexture {
    /// Six PNG or JPEG files relative to the scene file, each seen from the cube's centre.
    Faces([String; 6]),
    /// Each texel holds its own unit direction d as (d + 1) / 2 (linear values), `size`
    /// texels a side: a texel's colour says which direction read it.
    DirectionGradient { size: u32 },
}

/// The filter that makes mip level n+1 from level n, separably (rows, then columns), in
/// linear light for sRGB textures, from the exact (float) level n rather than its 8-bit
/// texels. A side of n texels becomes max(⌊n/2⌋, 1) = m; output texel i is centred at
/// (i + ½)·n/m in level n's texel coordinates (the polyphase positions: for odd n every input
/// texel gets the same total weight, where a 2×2 box would drop or double-count a row or
/// column). Taps beyond the edge read the edge texel (clamp to edge, whatever the samplers'
/// wrap modes), weights are normalised to sum to 1, and each level is clamped to [0, 1].
/// The CPU reference is `texture::mip_weights`; the GPU applies the same weight tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MipKernel {
    /// The area average over the output texel's footprint, n/m input texels wide: two taps of
    /// ½ for even n; for odd n = 2m + 1 three taps ((m − i), m, (i + 1)) / (2m + 1).
    #[default]
    Box,
    /// Lanczos-3: sinc(x)·sinc(x/3) for |x| < 3 (x in output texels), sampled at the input
    /// texel centres: 12 taps per output for even sides, sharper than box, with slight
    /// ringing at hard edges.
    Lanczos3,
}

/// Where a mip chain is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MipGeneration {
    /// A compute shader (`wgsl/mipgen/mipgen.wgsl`) at upload; listed as a `mipgen` pass in the stats.
    #[default]
    Gpu,
    /// The CPU reference (`texture::mip_chain`), uploaded level by level.
    Cpu,
}

/// How a texture's texels are stored on the GPU.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Compression {
    /// 8-bit RGBA, 4 bytes per texel.
    #[default]
    None,
    /// BC1 (DXT1, S3TC): every 4×4 block in 8 bytes, two RGB 5:6:5 endpoints and a 2-bit
    /// palette index per texel, half a byte per texel (1/8 of RGBA8). Alpha becomes one bit:
    /// texels with alpha < 128 turn transparent black. The mip chain is made on the CPU (in
    /// linear light, with the texture's `mip_kernel`, whatever `mip_generation` says) and each
    /// level encoded on its own. The sides of the texture must be multiples of 4 (the GPU's
    /// rule for block-compressed textures; smaller mip levels are padded by the format).
    /// Every sampler method reads the compressed texture except `ripmap`, whose atlas is
    /// built from the uncompressed texels.
    Bc1,
}

/// The BC1 encoder.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Bc1Mode {
    /// Range fit on the principal axis of each block's colours, then one least-squares
    /// refinement of the endpoints.
    #[default]
    Fast,
    /// The better of the fast fit and a cluster fit (the best least-squares endpoints over
    /// every ordered split of the block's colours), then a descent over the 5:6:5 endpoints,
    /// in both the 4-colour and the 3-colour mode: about 13 times slower than `fast` and
    /// 0.6 dB better on photos.
    Hq,
}

/// Procedural textures. Colours are linear RGBA; sizes are texels [width, height].
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Procedural {
    /// Squares of `cell` texels alternating `color_a` (top-left) and `color_b`.
    Checker {
        #[serde(default = "default_tex_size")]
        size: [u32; 2],
        #[serde(default = "default_cell")]
        cell: u32,
        #[serde(default = "default_white")]
        color_a: [f32; 4],
        #[serde(default = "default_black")]
        color_b: [f32; 4],
    },
    /// Lines `line_width` texels wide every `cell` texels, `line_color` on `background`.
    Grid {
        #[serde(default = "default_tex_size")]
        size: [u32; 2],
        #[serde(default = "default_cell")]
        cell: u32,
        #[serde(default = "default_line_width")]
        line_width: u32,
        #[serde(default = "default_white")]
        line_color: [f32; 4],
        #[serde(default = "default_black")]
        background: [f32; 4],
    },
    /// Red = u, green = v at texel centres ((x + 0.5) / width, (y + 0.5) / height), blue 0.
    UvGradient {
        #[serde(default = "default_tex_size")]
        size: [u32; 2],
    },
    /// Grey value noise: `octaves` octaves of bilinearly interpolated lattice noise, the first
    /// with a lattice every `cell` texels, each further one at half the cell and half the weight.
    /// Tileable when `cell` divides the size. Deterministic for a `seed`.
    ValueNoise {
        #[serde(default = "default_tex_size")]
        size: [u32; 2],
        #[serde(default = "default_noise_cell")]
        cell: u32,
        #[serde(default = "default_octaves")]
        octaves: u32,
        #[serde(default)]
        seed: u32,
    },
}

fn default_tex_size() -> [u32; 2] {
    [256, 256]
}
fn default_cell() -> u32 {
    32
}
fn default_noise_cell() -> u32 {
    64
}
fn default_octaves() -> u32 {
    4
}
fn default_line_width() -> u32 {
    2
}
fn default_white() -> [f32; 4] {
    [1.0, 1.0, 1.0, 1.0]
}
fn default_black() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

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

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Shading {
    /// base colour × texture, no lighting.
    Unlit,
    /// The Phong light model evaluated once per triangle, at its centroid with its geometric
    /// normal.
    Flat,
    /// The Phong light model at each vertex; ambient+diffuse and specular are interpolated
    /// separately, so the texture modulates only ambient+diffuse.
    Gouraud,
    /// The Phong light model at each fragment with the interpolated, renormalised normal.
    Phong,
}

/// A material. For lit shading the colour is
/// `texture × (ambient × ambient_light + Σ diffuse × light × max(N·L, 0)) + Σ specular × light × max(R·V, 0)^shininess`
/// (OpenGL's fixed-function model with separate specular colour), where `light` is the
/// light's colour × intensity × attenuation × spot factor, N the unit normal, L the unit
/// vector towards the light, V towards the eye and R = reflect(−L, N). A light with N·L ≤ 0
/// adds neither diffuse nor specular (one-sided lighting, no back-face flip). Unlit:
/// `texture × base_color`.
/// Alpha is base_color alpha × texture alpha.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Material {
    #[serde(default = "default_shading")]
    pub shading: Shading,
    /// Colour of unlit materials, and alpha of all; linear RGBA.
    #[serde(default = "default_white")]
    pub base_color: [f32; 4],
    #[serde(default = "default_ambient")]
    pub ambient: [f32; 3],
    #[serde(default = "default_diffuse")]
    pub diffuse: [f32; 3],
    #[serde(default)]
    pub specular: [f32; 3],
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    pub base_color_texture: Option<TextureUse>,
    /// Alpha testing: fragments whose alpha is below this (0 to 1) are discarded, as for
    /// a fence or foliage texture with cut-outs.
    pub alpha_cutoff: Option<f32>,
    /// With MSAA, the alpha test becomes alpha-to-coverage: the fragment covers the share of
    /// its samples that the alpha test would pass over the pixel, estimated from the alpha's
    /// screen-space gradient ((alpha − cutoff) / fwidth(alpha) + ½), so cut-out edges are
    /// antialiased like geometric ones. Needs `alpha_cutoff`; without MSAA it is the plain
    /// alpha test.
    #[serde(default)]
    pub alpha_to_coverage: bool,
    /// Framebuffer blending of this material's fragments (none: they replace the target).
    /// Blended objects are drawn after the opaque ones, in a `blend` pass, back to front.
    pub blend: Option<Blend>,
    /// The depth test (default `less`); `less_equal` lets a later pass redraw the same surface.
    pub depth_compare: Option<CompareFunction>,
    /// Whether fragments write depth (default: true for opaque materials, false for blended).
    pub depth_write: Option<bool>,
    /// Several textures, each with its own sampler and coordinate transform, read by `stages`
    /// (at most `MAX_TEXTURE_SLOTS`; not together with `base_color_texture`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub textures: Vec<TextureUse>,
    /// The combiner stages that make the fragment's colour from `textures`, the lighting and
    /// constants, like fixed-function texture combiners: each stage's result is `previous`
    /// for the next (the first stage's `previous` is `primary`), clamped to [0, 1]; the last
    /// one's is the fragment colour (RGB and alpha combined alike).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<Stage>,
    /// This object is a planar mirror (a plane or quad mesh): the scene reflected in its
    /// plane shows through it, `base_color` alpha being the surface's own share:
    /// C = α·surface + (1 − α)·reflection.
    pub mirror: Option<Mirror>,
    /// A shiny surface reflecting its surroundings from a cube map:
    /// C = (1 − reflectivity)·surface + reflectivity·environment(reflect(−V, N)).
    pub environment: Option<Environment>,
}

#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    #[serde(default = "default_reflectivity")]
    pub reflectivity: f32,
    pub source: EnvironmentSource,
}

fn default_reflectivity() -> f32 {
    1.0
}

/// Where an environment cube map comes from. Faces are in WebGPU's order +x, −x, +y, −y, +z,
/// −z, each seen from the centre with the cube-map orientation (+y up on the side faces).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EnvironmentSource {
    /// Rendered every frame from the object's origin in six passes of `size`² pixels (the
    /// object itself left out).
    Dynamic {
        #[serde(default = "default_cube_size_px")]
        size: u32,
    },
    /// Six square textures of one size (names in `textures`), in face order.
    Static { faces: [String; 6] },
}

fn default_cube_size_px() -> u32 {
    128
}

/// A blend equation per channel group: C = Cs·S ⊕ Cd·D, with WebGPU's operations and
/// factors (`min` and `max` ignore the factors). The dual-source factors (`src1`...) are
/// left out: they need a second fragment output and a device feature.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Blend {
    #[serde(default = "default_blend_component")]
    pub color: BlendComponent,
    #[serde(default = "default_blend_component")]
    pub alpha: BlendComponent,
    /// The colour of the `constant` factors, linear RGBA.
    #[serde(default = "default_white")]
    pub constant: [f32; 4],
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BlendComponent {
    #[serde(default = "default_blend_operation")]
    pub operation: BlendOperation,
    #[serde(default = "default_src_factor")]
    pub src_factor: BlendFactor,
    #[serde(default = "default_dst_factor")]
    pub dst_factor: BlendFactor,
}

fn default_blend_operation() -> BlendOperation {
    BlendOperation::Add
}
fn default_src_factor() -> BlendFactor {
    BlendFactor::SrcAlpha
}
fn default_dst_factor() -> BlendFactor {
    BlendFactor::OneMinusSrcAlpha
}
fn default_blend_component() -> BlendComponent {
    BlendComponent { operation: BlendOperation::Add, src_factor: BlendFactor::SrcAlpha, dst_factor: BlendFactor::OneMinusSrcAlpha }
}

/// WebGPU's blend operations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BlendOperation {
    /// Cs·S + Cd·D
    Add,
    /// Cs·S − Cd·D
    Subtract,
    /// Cd·D − Cs·S
    ReverseSubtract,
    /// min(Cs, Cd)
    Min,
    /// max(Cs, Cd)
    Max,
}

/// WebGPU's blend factors (without the dual-source ones). `src_alpha_saturated` is
/// min(As, 1 − Ad) for colour and 1 for alpha.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BlendFactor {
    Zero,
    One,
    Src,
    OneMinusSrc,
    SrcAlpha,
    OneMinusSrcAlpha,
    Dst,
    OneMinusDst,
    DstAlpha,
    OneMinusDstAlpha,
    SrcAlphaSaturated,
    Constant,
    OneMinusConstant,
}

/// WebGPU's comparison functions (for the depth test).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CompareFunction {
    Never,
    Less,
    Equal,
    LessEqual,
    Greater,
    NotEqual,
    GreaterEqual,
    Always,
}

/// One combiner stage: `combine` applied to its `args` (as many as it takes).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub combine: Combiner,
    pub args: Vec<Source>,
    /// The value of the `constant` source in this stage, linear RGBA.
    #[serde(default = "default_white")]
    pub constant: [f32; 4],
}

/// The classic texture combiners (OpenGL's `ARB_texture_env_combine`, `ARB_texture_env_dot3`
/// and `ATI_texture_env_combine3`'s modulate-add), on RGBA.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Combiner {
    /// a
    Replace,
    /// a·b
    Modulate,
    /// a + b
    Add,
    /// a + b − ½
    AddSigned,
    /// a·c + b·(1 − c)
    Interpolate,
    /// 4·((a.rgb − ½)·(b.rgb − ½)) in every channel
    Dot3,
    /// a·b + c
    ModulateAdd,
}

impl Combiner {
    /// How many `args` the combiner reads.
    pub fn arity(self) -> usize {
        match self {
            Combiner::Replace => 1,
            Combiner::Modulate | Combiner::Add | Combiner::AddSigned | Combiner::Dot3 => 2,
            Combiner::Interpolate | Combiner::ModulateAdd => 3,
        }
    }
}

/// What a combiner stage reads: one of the material's `textures` (by position), the previous
/// stage's result, the lighting (`primary`: ambient + diffuse light × diffuse with
/// `base_color` alpha, or `base_color` when unlit; `specular`: the specular light), or the
/// stage's `constant`, or the ambient occlusion baked at the mesh's vertices and interpolated
/// (`vertex_occlusion`, grey with alpha 1; the scene needs `bake.ambient_occlusion`). The
/// `textureN` names are the texture slots of the shader (`limits::MAX_TEXTURE_SLOTS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    Texture0,
    Texture1,
    Texture2,
    Texture3,
    Previous,
    Primary,
    Specular,
    Constant,
    VertexOcclusion,
}

/// How a planar mirror's reflection is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MirrorMethod {
    /// Mark the mirror in the stencil buffer, draw the reflected scene where stencil = 1,
    /// then the scene, the mirror blended over its reflection.
    Stencil,
    /// Render the reflected scene (clipped at the mirror plane) into a texture first; the
    /// mirror reads it at its own projected screen position.
    RenderToTexture,
}

#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Mirror {
    pub method: MirrorMethod,
}

fn default_shading() -> Shading {
    Shading::Phong
}
fn default_ambient() -> [f32; 3] {
    [0.1, 0.1, 0.1]
}
fn default_diffuse() -> [f32; 3] {
    [0.8, 0.8, 0.8]
}
fn default_shininess() -> f32 {
    32.0
}

/// A texture read through a sampler, with its coordinates transformed.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TextureUse {
    /// Name of a texture in `textures`.
    pub texture: String,
    /// Name of a sampler in `samplers`.
    pub sampler: String,
    /// Which of the mesh's UV sets: 0, the mesh's own (every built-in mesh and OBJ file has
    /// one), or 1, the coordinates of the scene's `bake` atlas (texture slots only): for its
    /// `baked` maps, or a texture made for the atlas (a light map premultiplied into the
    /// surface texture from `footprint bake`'s files at the same `bake` settings).
    #[serde(default)]
    pub uv_set: u32,
    #[serde(default)]
    pub transform: UvTransform,
    /// Where the coordinates come from: the mesh's UVs (default), a projector
    /// parametrisation, or texture-coordinate generation (`wgsl/texgen/texgen.wgsl`).
    #[serde(default)]
    pub coordinates: TexCoordSource,
    /// The texture matrix, four rows, applied to the generated (s, t, r, q) before
    /// `transform`; the texture is read at (s/q, t/q) (and a cube at (s, t, r)).
    pub matrix: Option<[[f32; 4]; 4]>,
    /// The texture matrix or the transform keyed over the scene's `time`.
    pub animation: Option<TextureAnimation>,
    /// How the coordinates are interpolated across a triangle.
    #[serde(default)]
    pub interpolation: Interpolation,
}

/// The source of a texture use's coordinates. Projector parametrisations and `object_linear`
/// work in object space; `planar`, `cylindrical`, `spherical` and `box` first map the
/// object-space point p into the projector's frame, q = projector⁻¹ · p.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TexCoordSource {
    /// The mesh's own UVs.
    #[default]
    Natural,
    /// Parallel projection along the projector's z: s = x + ½, t = ½ − y (the unit square
    /// about the origin carries the image upright).
    Planar {
        #[serde(default)]
        projector: Transform,
    },
    /// About the projector's y axis, as the cylinder mesh: s = atan2(x, z) / 2π in [0, 1),
    /// t = ½ − y.
    Cylindrical {
        #[serde(default)]
        projector: Transform,
    },
    /// About the projector's origin, as the sphere mesh: s as cylindrical,
    /// t = acos(y / |q|) / π.
    Spherical {
        #[serde(default)]
        projector: Transform,
    },
    /// Planar along the major axis of the normal, each face as the cube mesh's: a unit cube
    /// at the projector's origin gets the cube's natural UVs.
    Box {
        #[serde(default)]
        projector: Transform,
    },
    /// Each of s, t, r, q is a plane (rows of `planes`) dotted with the object-space point.
    ObjectLinear {
        #[serde(default = "identity4")]
        planes: [[f32; 4]; 4],
    },
    /// Each of s, t, r, q is a plane dotted with the eye-space point; as in OpenGL the planes
    /// are transformed by the inverse of the modelview matrix in force when they were given:
    /// identity for `space: eye`, the camera's view matrix for `space: world`.
    EyeLinear {
        #[serde(default = "identity4")]
        planes: [[f32; 4]; 4],
        #[serde(default)]
        space: PlaneSpace,
    },
    /// OpenGL's sphere map: with u the unit eye-space position and r = u − 2(n·u)n,
    /// m = 2·sqrt(rx² + ry² + (rz + 1)²), s = rx/m + ½, t = ½ − ry/m (the image's top up).
    SphereMap,
    /// (s, t, r) = the world-space reflection of the view ray, for a cube texture (OpenGL's
    /// eye-space one rotated by the inverse view: a cube fixed in the world).
    ReflectionMap,
    /// (s, t, r) = the world-space unit normal, for a cube texture.
    NormalMap,
}

pub fn identity4() -> [[f32; 4]; 4] {
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
}

/// The space an `eye_linear` plane was given in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlaneSpace {
    /// The camera's frame: the texture stays fixed on the screen.
    #[default]
    Eye,
    /// The world: the texture stays fixed in the world as the camera moves.
    World,
}

/// How texture coordinates are interpolated between vertices.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// (s/w, t/w, r/w, q/w) and 1/w interpolated in screen space: exact.
    #[default]
    Perspective,
    /// (s, t, r, q) interpolated linearly in screen space (WGSL `@interpolate(linear)`), as
    /// the first PC games did: wrong under perspective. For per-vertex sources (natural,
    /// planar, object_linear, eye_linear).
    Affine,
}

/// Keys over time, linearly interpolated; before the first key the first holds, after the
/// last the last (or, with `repeat`, time wraps modulo the last key's time).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TextureAnimation {
    pub keys: Vec<AnimationKey>,
    #[serde(default)]
    pub repeat: bool,
}

/// One key: the transform (offset, rotation, scale interpolated separately) or the whole
/// texture matrix (interpolated element by element); all keys of an animation give the same.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AnimationKey {
    /// Seconds, increasing from key to key.
    pub time: f32,
    pub transform: Option<UvTransform>,
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// uv' = offset + R(rotation) · (scale ⊙ uv): scale first, then rotate counter-clockwise (in
/// the u-right, v-down image plane that is clockwise on screen) by `rotation` radians about
/// the origin, then offset.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UvTransform {
    #[serde(default)]
    pub offset: [f32; 2],
    #[serde(default)]
    pub rotation: f32,
    #[serde(default = "default_scale2")]
    pub scale: [f32; 2],
}

fn default_scale2() -> [f32; 2] {
    [1.0, 1.0]
}

impl UvTransform {
    /// The map as two rows [a, b, c] of an affine matrix: u' = a·u + b·v + c (and v' likewise).
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        [[c * self.scale[0], -s * self.scale[1], self.offset[0]], [s * self.scale[0], c * self.scale[1], self.offset[1]]]
    }
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform { offset: [0.0, 0.0], rotation: 0.0, scale: default_scale2() }
    }
}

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

/// Something to draw.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Object {
    pub mesh: Mesh,
    /// Name of a material in `materials`.
    pub material: String,
    #[serde(default)]
    pub transform: Transform,
    /// Draw the object as a dynamic impostor: rendered first into a texture from
    /// `capture_eye`, then shown as a billboard facing the camera.
    pub impostor: Option<Impostor>,
}

/// A dynamic impostor: the object drawn into a `size`² texture by a camera at `capture_eye`
/// (default: the scene camera's eye, where the impostor is exact up to resampling) looking at
/// the object's origin, its bounding sphere filling the view; then a square billboard at the
/// origin, facing the camera, textured with that image (premultiplied alpha). Seen from
/// elsewhere than the capture point, the flat image shows the wrong side of the object.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Impostor {
    #[serde(default = "default_impostor_size")]
    pub size: u32,
    pub capture_eye: Option<[f32; 3]>,
}

fn default_impostor_size() -> u32 {
    128
}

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

/// Built-in meshes with their UV parametrisations, or an OBJ file.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Mesh {
    /// A plane in xz at y = 0, normal +y, centred at the origin; u along +x, v along +z,
    /// each 0..1 across the plane. Each grid cell is split along the diagonal from its
    /// (−x, −z) corner to its (+x, +z) corner.
    Plane {
        #[serde(default = "default_plane_size")]
        size: [f32; 2],
        /// Quads along each side; more gives Gouraud shading more vertices.
        #[serde(default = "default_subdivisions")]
        subdivisions: u32,
    },
    /// Two triangles (0,1,2) and (0,2,3) through four corners with four UVs; the normal
    /// follows the winding (counter-clockwise front faces).
    Quad { corners: [[f32; 3]; 4], uvs: [[f32; 2]; 4] },
    /// An axis-aligned box centred at the origin; each face carries the whole texture,
    /// upright when seen from outside with +y up. Top face: u along +x, v along +z (the −z
    /// edge is the image's top); bottom face: u along +x, v along −z.
    Cube {
        #[serde(default = "default_cube_size")]
        size: [f32; 3],
    },
    /// A UV sphere about the y axis: u = longitude / 2π from +z towards +x, v = 0 at the north
    /// pole (+y) to 1 at the south pole.
    Sphere {
        #[serde(default = "default_radius")]
        radius: f32,
        #[serde(default = "default_segments")]
        segments: u32,
        #[serde(default = "default_rings")]
        rings: u32,
    },
    /// An open cylinder about the y axis centred at the origin: u = angle / 2π as for the
    /// sphere, v = 0 at the top to 1 at the bottom.
    Cylinder {
        #[serde(default = "default_radius")]
        radius: f32,
        #[serde(default = "default_height")]
        height: f32,
        #[serde(default = "default_segments")]
        segments: u32,
    },
    /// A torus about the y axis: u around the main ring, v around the tube.
    Torus {
        #[serde(default = "default_major")]
        major_radius: f32,
        #[serde(default = "default_minor")]
        minor_radius: f32,
        #[serde(default = "default_segments")]
        segments: u32,
        #[serde(default = "default_rings")]
        rings: u32,
    },
    /// A Wavefront OBJ file relative to the scene file; normals are computed where it has none.
    Obj { file: String },
}

fn default_plane_size() -> [f32; 2] {
    [2.0, 2.0]
}
fn default_subdivisions() -> u32 {
    1
}
fn default_cube_size() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn default_radius() -> f32 {
    0.5
}
fn default_height() -> f32 {
    1.0
}
fn default_segments() -> u32 {
    48
}
fn default_rings() -> u32 {
    24
}
fn default_major() -> f32 {
    0.5
}
fn default_minor() -> f32 {
    0.2
}

/// Placement of an object: either `matrix`, or translation · rotation · scale, with the
/// rotation given as `rotation_quat` [x, y, z, w] or `rotation_euler_deg` [x, y, z]
/// (applied x first, then y, then z: R = Rz · Ry · Rx).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    pub translation: Option<[f32; 3]>,
    pub rotation_quat: Option<[f32; 4]>,
    pub rotation_euler_deg: Option<[f32; 3]>,
    pub scale: Option<Scale>,
    /// A 4×4 matrix written as four rows (so the last column is the translation).
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// A uniform scale factor or one per axis.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

/// The JSON Schema of the scene format, as `footprint schema` prints it.
/// The snake_case name serde gives a unit enum variant (the scene format's own word).
pub fn serde_name(v: &impl serde::Serialize) -> String {
    serde_json::to_value(v).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

pub fn json_schema() -> serde_json::Value {
    let schema = schemars::schema_for!(Scene);
    serde_json::to_value(schema).expect("a schema serialises")
}

/// The names of an enum's variants in declaration order, as the scene format spells them.
/// Derived from the JSON Schema once per type: `code_of` runs for every material and light of
/// every frame.
pub fn names<T: JsonSchema>() -> Vec<String> {
    static CACHE: std::sync::Mutex<BTreeMap<&'static str, Vec<String>>> = std::sync::Mutex::new(BTreeMap::new());
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    cache
        .entry(std::any::type_name::<T>())
        .or_insert_with(|| {
            let schema = serde_json::to_value(schemars::schema_for!(T)).unwrap_or_default();
            let mut out = Vec::new();
            collect_enum_names(&schema, &mut out);
            out
        })
        .clone()
}

/// WGSL constants for the codes the shaders compare against, generated from the enums so the
/// Rust and WGSL sides cannot drift apart: a variant's code is its position in the enum
/// (`ADDRESS_MIRROR_REPEAT`, `RECON_GAUSSIAN`, `LIGHT_SPOT`, ...), plus `MAX_LIGHTS`.
pub fn wgsl_constants() -> String {
    let mut out = String::from("// Generated by renderer::scene::wgsl_constants from the scene format's enums.\n");
    for (prefix, variants) in [
        ("ADDRESS", names::<AddressMode>()),
        ("RECON", names::<Reconstruction>()),
        ("LIGHT", names::<Light>()),
        ("COMBINE", names::<Combiner>()),
        ("SOURCE", names::<Source>()),
        ("TEXGEN", names::<TexCoordSource>()),
        ("SHADOW", names::<ShadowFilter>()),
        ("REVERSE", names::<ReverseProjection>()),
    ] {
        for (code, name) in variants.iter().enumerate() {
            out.push_str(&format!("const {prefix}_{}: u32 = {code}u;\n", name.to_uppercase()));
        }
    }
    out.push_str(&format!("const MAX_LIGHTS: u32 = {}u;\n", crate::limits::MAX_LIGHTS));
    out.push_str(&format!("const MAX_TEXTURE_SLOTS: u32 = {}u;\nconst MAX_STAGES: u32 = {}u;\n", crate::limits::MAX_TEXTURE_SLOTS, crate::limits::MAX_STAGES));
    out.push_str(&format!("const MAX_PROJECTORS: u32 = {}u;\n", crate::limits::MAX_PROJECTORS));
    out.push_str(&format!("const SHADOW_SLOTS: u32 = {}u;\n", crate::limits::SHADOW_SLOTS));
    out
}

/// The position of a variant's name among its enum's names: the code `wgsl_constants` gives it.
pub fn code_of<T: JsonSchema>(name: &str) -> u32 {
    names::<T>().iter().position(|n| n == name).expect("a variant of its own enum") as u32
}

/// Names of every enum variant of the format, for the harness (`footprint info --json`).
pub fn vocabulary() -> serde_json::Value {
    serde_json::json!({
        "shading": names::<Shading>(),
        "address_mode": names::<AddressMode>(),
        "filter_mode": names::<FilterMode>(),
        "border_color": names::<BorderColor>(),
        "projection": names::<Projection>(),
        "sampler_method": names::<SamplerMethod>(),
        "reconstruction": names::<Reconstruction>(),
        "mip_kernel": names::<MipKernel>(),
        "mip_generation": names::<MipGeneration>(),
        "compression": names::<Compression>(),
        "bc1_mode": names::<Bc1Mode>(),
        "antialiasing": antialiasing_methods(),
        "ssaa_grid": names::<SsaaGrid>(),
        "blend_operation": names::<BlendOperation>(),
        "blend_factor": names::<BlendFactor>(),
        "compare_function": names::<CompareFunction>(),
        "combiner": names::<Combiner>(),
        "source": names::<Source>(),
        "mirror_method": names::<MirrorMethod>(),
        "environment_source": names::<EnvironmentSource>(),
        "tex_coord_source": names::<TexCoordSource>(),
        "interpolation": names::<Interpolation>(),
        "shadow_filter": names::<ShadowFilter>(),
        "reverse_projection": names::<ReverseProjection>(),
        "projector_formulation": names::<ProjectorFormulation>(),
        "output_view": names::<OutputView>(),
    })
}

/// The `method` names of `Antialiasing` (its schema also holds `SsaaGrid`'s names).
pub fn antialiasing_methods() -> Vec<String> {
    let grids = names::<SsaaGrid>();
    names::<Antialiasing>().into_iter().filter(|n| !grids.contains(n)).collect()
}

fn collect_enum_names(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(map) => {
            if let Some(serde_json::Value::Array(items)) = map.get("enum") {
                out.extend(items.iter().filter_map(|s| s.as_str().map(str::to_owned)));
            }
            if let Some(serde_json::Value::String(s)) = map.get("const") {
                out.push(s.clone());
            }
            // Named types used inside the enum live in `$defs`: their names are not its own.
            for (k, child) in map {
                if k != "enum" && k != "$defs" {
                    collect_enum_names(child, out);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|c| collect_enum_names(c, out)),
        _ => {}
    }
}
