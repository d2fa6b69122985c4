//! The main pass's WGSL, assembled per shader variant from the techniques' parts: the
//! constants generated from the scene format's enums, the inter-stage struct with only the
//! varyings the variant uses, the filtering library, the texgen and projection parts (or their
//! no-op stand-ins), scene.wgsl, multipass.wgsl and the bake part. A scene that uses none of
//! texgen, projection or the bake gets the plain shader.

use crate::techniques::{bake, filtering, multipass, projection, texgen, volume};
use footprint_cpu::plan::{ProjectionVariant, TexgenVariant};

/// The main pass's own WGSL.
pub const SCENE_WGSL: &str = include_str!("../../../../wgsl/engine/scene.wgsl");
/// `output.view: lod`'s entry points (after scene.wgsl, whose bindings and helpers they read).
pub const LOD_VIEW_WGSL: &str = include_str!("../../../../wgsl/engine/lod_view.wgsl");

/// The main pass's shader without texgen, projection or the bake.
pub fn scene_shader_source() -> String {
    scene_shader_source_for(TexgenVariant::Off, ProjectionVariant::Off, false)
}

/// The main pass's shader for a variant's texgen, projection and bake parts.
pub fn scene_shader_source_for(texgen: TexgenVariant, projection: ProjectionVariant, baked: bool) -> String {
    let vertex_out = format!(
        "struct VertexOut {{\n    @builtin(position) clip: vec4<f32>,\n    @location(0) world: vec3<f32>,\n    @location(1) normal: vec3<f32>,\n    @location(2) uv: vec2<f32>,\n    @location(3) diffuse_light: vec3<f32>,\n    @location(4) specular_light: vec3<f32>,\n{}{}{}}}\n",
        texgen::varyings(texgen),
        projection::varyings(projection),
        bake::varyings(baked)
    );
    format!(
        "{}\n{vertex_out}\n{}\n{}\n{}\n{SCENE_WGSL}\n{LOD_VIEW_WGSL}\n{}\n{}",
        footprint_scene::wgsl_constants(),
        filtering::shader_library(),
        texgen::shader_part(texgen)
            + if matches!(texgen, TexgenVariant::PerVertex | TexgenVariant::PerFragment) { volume::VOLUME_WGSL } else { "" },
        projection::shader_part(projection),
        multipass::MULTIPASS_WGSL,
        bake::shader_part(baked)
    )
}
