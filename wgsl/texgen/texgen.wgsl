// Texture-coordinate generation: where a texture use's (s, t, r, q) come from, the
// texture matrix, and affine against perspective-correct interpolation. The engine adds this
// file to the main pass's shader only for pipelines of materials that use it (ShaderKey
// `texgen`); the source is a uniform code (TEXGEN_*, generated from scene::TexCoordSource),
// so every source shares one pipeline.
//
// Linear sources (natural, planar, object_linear, eye_linear) are evaluated per vertex and
// interpolated: a linear function of the position interpolated perspective-correctly is exact.
// The others are not linear in the position and are evaluated per fragment from the
// interpolated object-space point and normal (world-space for the environment sources), by
// texgen_fragment.wgsl, which the engine adds only to pipelines of materials with such a
// source (ShaderKey texgen 2): on lavapipe its code and varyings cost a per-vertex source's
// fragments about 1.3 ms a 384² frame even where a uniform branch skips them.

struct TexGen {
    // Object/eye space → the source's input: planes (rows s, t, r, q), or projector⁻¹ (with
    // planar's s = x + ½, t = ½ − y folded in); identity for natural.
    input: mat4x4<f32>,
    // Normals into the projector's frame (box).
    input_normal: mat4x4<f32>,
    // The texture matrix with the use's `transform` applied after it.
    matrix: mat4x4<f32>,
    // World → eye (eye_linear, sphere_map).
    view: mat4x4<f32>,
    // x: TEXGEN_* source; y: 1 for affine interpolation.
    code: vec4<u32>,
}

// One per texture use the pipeline reads: base_color_texture's (TEXGEN_USES 1), or each
// combiner-stage slot's (TEXGEN_USES = MAX_TEXTURE_SLOTS, in stage pipelines' modules only).
@group(2) @binding(0) var<uniform> texgen: array<TexGen, TEXGEN_USES>;
// A cube texture, bound instead of base_texture (fs_cube).
@group(1) @binding(4) var cube_texture: texture_cube<f32>;

const TAU: f32 = 6.283185307179586;
const PI: f32 = 3.141592653589793;

fn is_per_vertex(code: u32) -> bool {
    return code == TEXGEN_NATURAL || code == TEXGEN_PLANAR || code == TEXGEN_OBJECT_LINEAR || code == TEXGEN_EYE_LINEAR;
}

// A per-vertex source's (s, t, r, q) from the mesh's position and UVs and the world point.
fn per_vertex_source(g: TexGen, position: vec3<f32>, uv: vec2<f32>, world: vec4<f32>) -> vec4<f32> {
    let code = g.code.x;
    var x = vec4<f32>(uv, 0.0, 1.0);
    if code == TEXGEN_PLANAR || code == TEXGEN_OBJECT_LINEAR {
        x = vec4<f32>(position, 1.0);
    } else if code == TEXGEN_EYE_LINEAR {
        x = g.view * world;
    }
    return g.matrix * (g.input * x);
}

fn texgen_vertex(out: ptr<function, VertexOut>, position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, world: vec4<f32>) {
    let c = per_vertex_source(texgen[0], position, uv, world);
    (*out).stqr = c;
    (*out).stqr_affine = c;
    fragment_source_inputs(out, position, normal);
}

// The generated (s, t, r, q) at a fragment, after the texture matrix.
fn generated(in: VertexOut) -> vec4<f32> {
    let g = texgen[0];
    if is_per_vertex(g.code.x) {
        return select(in.stqr, in.stqr_affine, g.code.y == 1u);
    }
    return g.matrix * fragment_source(in, g);
}


// The 2D texture coordinate: the per-fragment division of the shading languages' textureProj.
fn texcoord(in: VertexOut) -> vec2<f32> {
    let c = generated(in);
    return c.xy / c.w;
}

// A cube read at level 0 through the sampler's filters (a cube without `cube_mips`).
@fragment
fn fs_cube(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in, textureSampleLevel(cube_texture, base_sampler, generated(in).xyz, 0.0));
}

// A cube with its mip chain (`cube_mips`): the sampler's mipmap filter, LOD clamps and
// anisotropy over the chain, the level from the screen derivatives of the direction.
@fragment
fn fs_cube_mips(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in, textureSample(cube_texture, base_sampler, generated(in).xyz));
}
