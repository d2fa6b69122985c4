//! Materials: the light model, alpha, blending and depth state, combiner stages, mirrors and
//! environment maps.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::texture::default_white;
use super::texture_use::TextureUse;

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
    /// Which faces are not drawn (default none: both sides are drawn, and lit one-sided).
    /// A face is front where its corners run counter-clockwise on the screen; in a mirror's
    /// reflection, which reverses that, the culled side is swapped.
    #[serde(default, skip_serializing_if = "is_default")]
    pub cull: Cull,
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
    /// glTF's metallic-roughness map in the light model, per fragment (Phong shading, with
    /// `textures` and `stages`): the slot's blue channel × `metallic` is the metalness m, its
    /// green × `roughness` the roughness r; the material's ambient and diffuse colours (a
    /// dielectric's) are scaled by 1 − m, its specular colour goes to `base_color` (a metal's
    /// reflectance) as mix(specular, base_color, m), and the shininess is
    /// (2/r⁴ − 2)/4 clamped to 1..2048 (docs/gltf.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metallic_roughness: Option<MetallicRoughnessMap>,
    /// glTF's occlusion map in the light model, per fragment (Phong shading, with `textures`
    /// and `stages`): the ambient colour is scaled by 1 + strength·(o − 1), o the slot's red
    /// channel (indirect light only, as glTF's occlusion is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occlusion: Option<OcclusionMap>,
    /// This object is a planar mirror (a plane or quad mesh): the scene reflected in its
    /// plane shows through it, `base_color` alpha being the surface's own share:
    /// C = α·surface + (1 − α)·reflection.
    pub mirror: Option<Mirror>,
    /// A shiny surface reflecting its surroundings from a cube map:
    /// C = (1 − reflectivity)·surface + reflectivity·environment(reflect(−V, N)).
    pub environment: Option<Environment>,
}

/// A texture slot read as glTF's metallic-roughness map (see `Material::metallic_roughness`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetallicRoughnessMap {
    /// The slot of `textures` (0 to 3).
    pub slot: u32,
    /// glTF's `metallicFactor`, which multiplies the slot's blue channel.
    #[serde(default = "default_one")]
    pub metallic: f32,
    /// glTF's `roughnessFactor`, which multiplies the slot's green channel.
    #[serde(default = "default_one")]
    pub roughness: f32,
}

/// A texture slot read as glTF's occlusion map (see `Material::occlusion`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OcclusionMap {
    /// The slot of `textures` (0 to 3).
    pub slot: u32,
    /// glTF's `strength`: 0 leaves the ambient light alone, 1 applies the map fully.
    #[serde(default = "default_one")]
    pub strength: f32,
}

fn default_one() -> f32 {
    1.0
}

#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    #[serde(default = "default_reflectivity")]
    pub reflectivity: f32,
    pub source: EnvironmentSource,
    /// A sampler of `samplers` that filters the cube (method `hardware`, no `lod_bias`):
    /// trilinear, anisotropic. With the sampler's `lod_max_clamp` > 0 the cube gets a mip
    /// chain, each face's own: static faces' made like a 2D texture's (with the face textures'
    /// `mip_kernel` and `mip_generation`, in linear light for sRGB faces), a dynamic cube's by
    /// the box kernel on the GPU after its six passes, every frame (pass `environment mips`,
    /// from its float texels). Left out: bilinear at level 0, no mips (the scene renders as it
    /// did before the field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampler: Option<String>,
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

/// The faces a material leaves undrawn (WebGPU's cull mode).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Cull {
    /// Both sides are drawn.
    #[default]
    None,
    /// Back faces (clockwise on the screen) are not drawn.
    Back,
    /// Front faces (counter-clockwise on the screen) are not drawn.
    Front,
}

impl Cull {
    /// The same side as seen in a mirror, where the screen's winding is reversed.
    pub fn mirrored(self) -> Cull {
        match self {
            Cull::None => Cull::None,
            Cull::Back => Cull::Front,
            Cull::Front => Cull::Back,
        }
    }
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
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
