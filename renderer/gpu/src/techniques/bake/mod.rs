//! Drawing with the bake: combiner stages that read the baked light map and ambient occlusion
//! through a second vertex buffer (the atlas coordinates and the per-vertex occlusion, made by
//! `footprint_cpu::bake::draw_with_bake`), wgsl/bake/bake.wgsl's `vs_baked`.

/// Drawing with the bake's vertex buffer, and its no-op stand-in.
pub const BAKE_WGSL: &str = include_str!("../../../../../wgsl/bake/bake.wgsl");
pub const BAKE_OFF_WGSL: &str = include_str!("../../../../../wgsl/bake/bake_off.wgsl");

/// The bake part of the main pass's shader.
pub fn shader_part(baked: bool) -> &'static str {
    if baked {
        BAKE_WGSL
    } else {
        BAKE_OFF_WGSL
    }
}

/// The varying the bake adds to the main pass's inter-stage struct.
pub fn varyings(baked: bool) -> &'static str {
    if baked {
        "    @location(14) bake: vec3<f32>,\n"
    } else {
        ""
    }
}

/// The second vertex buffer's layout: atlas (u, v) and occlusion, 12 bytes a vertex.
pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![4 => Float32x3];
