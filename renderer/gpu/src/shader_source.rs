//! The main pass's WGSL source: the shader files it is assembled from and the assembly per
//! shader variant (kept apart from engine.rs, which only compiles what this returns).

/// The shader filters, a library of functions prepended to the main pass's shader.
pub const FILTERING_WGSL: &str = include_str!("../../../wgsl/filtering/filtering.wgsl");
/// The compute shader that builds summed-area tables.
pub const SUMMED_AREA_WGSL: &str = include_str!("../../../wgsl/filtering/summed_area.wgsl");
/// The main pass's own WGSL.
pub const SCENE_WGSL: &str = include_str!("../../../wgsl/engine/scene.wgsl");
/// Multitexturing stages, the render-to-texture mirror and environment mapping, appended to scene.wgsl.
pub const MULTIPASS_WGSL: &str = include_str!("../../../wgsl/multipass/multipass.wgsl");

/// Texture-coordinate generation, and its no-op stand-in (issue 4).
pub const TEXGEN_WGSL: &str = include_str!("../../../wgsl/texgen/texgen.wgsl");
pub const TEXGEN_OFF_WGSL: &str = include_str!("../../../wgsl/texgen/texgen_off.wgsl");
pub const TEXGEN_FRAGMENT_WGSL: &str = include_str!("../../../wgsl/texgen/texgen_fragment.wgsl");
pub const TEXGEN_VERTEX_ONLY_WGSL: &str = include_str!("../../../wgsl/texgen/texgen_vertex_only.wgsl");
/// Projectors and shadow maps, and their no-op stand-in.
pub const SHADOW_WGSL: &str = include_str!("../../../wgsl/projection/shadow.wgsl");
pub const PROJECTION_OFF_WGSL: &str = include_str!("../../../wgsl/projection/projection_off.wgsl");
pub const PROJECTORS_WGSL: &str = include_str!("../../../wgsl/projection/projectors.wgsl");
pub const PROJECTORS_OFF_WGSL: &str = include_str!("../../../wgsl/projection/projectors_off.wgsl");
/// Drawing with the bake's vertex buffer, and its no-op stand-in.
pub const BAKE_WGSL: &str = include_str!("../../../wgsl/bake/bake.wgsl");
pub const BAKE_OFF_WGSL: &str = include_str!("../../../wgsl/bake/bake_off.wgsl");

/// The main pass's shader module source: the constants generated from the scene format's
/// enums, the filtering library, then the pass.
pub fn scene_shader_source() -> String {
    scene_shader_source_for(0, 0, false)
}

/// The main pass's shader with or without texgen.wgsl and shadow.wgsl: a scene that uses
/// neither gets the shader it had before they existed, and the varyings they need exist only
/// where they are used.
/// `texgen` and `projection` are ShaderKey's: texgen 0 none, 1 per-vertex sources only, 2
/// per-fragment sources too, 3 combiner-stage slots (all per fragment); projection 0 none, 1
/// shadow maps only, 2 projectors too.
/// `baked`: the combiner stages read the bake's vertex buffer (wgsl/bake/bake.wgsl).
pub fn scene_shader_source_for(texgen: u8, projection: u8, baked: bool) -> String {
    // Texgen 3 is 2 for combiner stages: one texgen uniform per texture slot.
    let uses = if texgen == 3 { footprint_scene::limits::MAX_TEXTURE_SLOTS } else { 1 };
    let t = match texgen {
        0 => TEXGEN_OFF_WGSL.to_owned(),
        1 => format!("const TEXGEN_USES: u32 = {uses}u;\n{TEXGEN_WGSL}\n{TEXGEN_VERTEX_ONLY_WGSL}"),
        _ => format!("const TEXGEN_USES: u32 = {uses}u;\n{TEXGEN_WGSL}\n{TEXGEN_FRAGMENT_WGSL}"),
    };
    let p = match projection {
        0 => PROJECTION_OFF_WGSL.to_owned(),
        1 => format!("{SHADOW_WGSL}\n{PROJECTORS_OFF_WGSL}"),
        _ => format!("{SHADOW_WGSL}\n{PROJECTORS_WGSL}"),
    };
    let b = if baked { BAKE_WGSL } else { BAKE_OFF_WGSL };
    let mut vertex_out = vertex_out_struct(texgen, projection);
    if baked {
        vertex_out.insert_str(vertex_out.len() - 2, "    @location(14) bake: vec3<f32>,\n");
    }
    format!("{}\n{vertex_out}\n{FILTERING_WGSL}\n{t}\n{p}\n{SCENE_WGSL}\n{MULTIPASS_WGSL}\n{b}", footprint_scene::wgsl_constants())
}

/// The main pass's inter-stage struct.
pub fn vertex_out_struct(texgen: u8, projection: u8) -> String {
    let mut s = String::from("struct VertexOut {\n    @builtin(position) clip: vec4<f32>,\n    @location(0) world: vec3<f32>,\n    @location(1) normal: vec3<f32>,\n    @location(2) uv: vec2<f32>,\n    @location(3) diffuse_light: vec3<f32>,\n    @location(4) specular_light: vec3<f32>,\n");
    if texgen > 0 {
        s.push_str("    @location(5) stqr: vec4<f32>,\n    @location(6) @interpolate(linear) stqr_affine: vec4<f32>,\n");
    }
    if texgen > 1 {
        s.push_str("    @location(7) object_pos: vec3<f32>,\n    @location(8) object_normal: vec3<f32>,\n");
    }
    if projection > 1 {
        s.push_str("    @location(9) proj0: vec4<f32>,\n    @location(10) proj1: vec4<f32>,\n    @location(11) proj2: vec4<f32>,\n    @location(12) proj3: vec4<f32>,\n    @location(13) proj_clip: vec4<f32>,\n");
    }
    s.push_str("}\n");
    s
}
