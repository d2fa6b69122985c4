//! Texture-coordinate generation in the main pass: the texgen.wgsl parts a shader variant
//! gets (`TexgenVariant`) and the varyings they add. The per-material texgen uniforms are
//! bind group 2, made with the projectors' resources (`techniques::projection`); the
//! coordinates, matrices and animation they hold are computed on the CPU
//! (`footprint_cpu::projection`).

use footprint_cpu::plan::TexgenVariant;
use footprint_scene::limits::MAX_TEXTURE_SLOTS;

/// Texture-coordinate generation, and its no-op stand-in.
pub const TEXGEN_WGSL: &str = include_str!("../../../../../wgsl/texgen/texgen.wgsl");
pub const TEXGEN_OFF_WGSL: &str = include_str!("../../../../../wgsl/texgen/texgen_off.wgsl");
pub const TEXGEN_FRAGMENT_WGSL: &str = include_str!("../../../../../wgsl/texgen/texgen_fragment.wgsl");
pub const TEXGEN_VERTEX_ONLY_WGSL: &str = include_str!("../../../../../wgsl/texgen/texgen_vertex_only.wgsl");

/// The texgen part of the main pass's shader.
pub fn shader_part(variant: TexgenVariant) -> String {
    // Combiner stages have one texgen uniform per texture slot.
    let uses = if variant == TexgenVariant::StageSlots { MAX_TEXTURE_SLOTS } else { 1 };
    match variant {
        TexgenVariant::Off => TEXGEN_OFF_WGSL.to_owned(),
        TexgenVariant::PerVertex => format!("const TEXGEN_USES: u32 = {uses}u;\n{TEXGEN_WGSL}\n{TEXGEN_VERTEX_ONLY_WGSL}"),
        TexgenVariant::PerFragment | TexgenVariant::StageSlots => {
            format!("const TEXGEN_USES: u32 = {uses}u;\n{TEXGEN_WGSL}\n{TEXGEN_FRAGMENT_WGSL}")
        }
    }
}

/// The varyings the texgen part adds to the main pass's inter-stage struct.
pub fn varyings(variant: TexgenVariant) -> &'static str {
    match variant {
        TexgenVariant::Off => "",
        TexgenVariant::PerVertex => "    @location(5) stqr: vec4<f32>,\n    @location(6) @interpolate(linear) stqr_affine: vec4<f32>,\n",
        TexgenVariant::PerFragment | TexgenVariant::StageSlots => {
            "    @location(5) stqr: vec4<f32>,\n    @location(6) @interpolate(linear) stqr_affine: vec4<f32>,\n    @location(7) object_pos: vec3<f32>,\n    @location(8) object_normal: vec3<f32>,\n"
        }
    }
}
