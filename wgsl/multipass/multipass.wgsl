// Multitexturing and the render-to-texture mirror, appended to scene.wgsl (whose bindings,
// VertexOut, Lit and light model they use).
//
// Combiner stages are data, not code: one entry point reads every texture slot (fixed in
// number, MAX_TEXTURE_SLOTS, generated from the scene format) and runs a loop over the
// material's stages, whose combiners and arguments come from a uniform block
// (renderer::render::StageUniform), so every combination of combiners is one pipeline per
// shading model.

struct Stages {
    // Slot i's coordinate transform: rows 2i and 2i + 1 of a 2×3 affine matrix; the w of row
    // 2i is the slot's UV set (slot_uv_set), of row 2i + 1 its sampler's LOD bias (slot_sample).
    uv: array<vec4<f32>, 8>,
    // Stage i: x its combiner (COMBINE_*), y, z, w its arguments (SOURCE_*).
    ops: array<vec4<u32>, MAX_STAGES>,
    constants: array<vec4<f32>, MAX_STAGES>,
    // x: stages, y: textures.
    count: vec4<u32>,
}

@group(1) @binding(4) var slot_texture0: texture_2d<f32>;
@group(1) @binding(5) var slot_texture1: texture_2d<f32>;
@group(1) @binding(6) var slot_texture2: texture_2d<f32>;
@group(1) @binding(7) var slot_texture3: texture_2d<f32>;
@group(1) @binding(8) var slot_sampler0: sampler;
@group(1) @binding(9) var slot_sampler1: sampler;
@group(1) @binding(10) var slot_sampler2: sampler;
@group(1) @binding(11) var slot_sampler3: sampler;
@group(1) @binding(12) var<uniform> stages: Stages;

// The bake's atlas coordinates (xy, UV set 1) and per-vertex occlusion (z) at this fragment,
// set by bake_fragment (wgsl/bake/bake.wgsl; bake_off.wgsl leaves them in shaders without the bake).
var<private> baked_attributes: vec3<f32> = vec3<f32>(0.0, 0.0, 1.0);

// Slot i's UV set at this fragment: the mesh's (0) or the bake atlas's (1; the w of the slot's
// first row says which).
fn slot_uv_set(uv: vec2<f32>, i: u32) -> vec2<f32> {
    return select(uv, baked_attributes.xy, stages.uv[2u * i].w > 0.5);
}

fn slot_uv(uv: vec2<f32>, i: u32) -> vec2<f32> {
    let p = vec3<f32>(slot_uv_set(uv, i), 1.0);
    return vec2<f32>(dot(stages.uv[2u * i].xyz, p), dot(stages.uv[2u * i + 1u].xyz, p));
}

// Slot i read through its hardware sampler. WebGPU samplers carry no LOD bias, so a sampler's
// own lod_bias, and supersampling's (antialiasing::sample_scene lowers every sampler's by
// log2(factor) so that a sample reads at its own footprint), are added here; LOD_BIAS is set
// only where some slot's sampler has one (textureSampleBias costs more, see scene.wgsl).
fn slot_sample(t: texture_2d<f32>, s: sampler, in: VertexOut, i: u32) -> vec4<f32> {
    if LOD_BIAS {
        return textureSampleBias(t, s, slot_coord(in, i), stages.uv[2u * i + 1u].w);
    }
    return textureSample(t, s, slot_coord(in, i));
}

// One source by its SOURCE_* code, by selects. (Measured on llvmpipe: a stage costs about
// 30 ns a pixel on this loaded 2-core machine whether its sources come from selects, an
// indexed array or weighted sums, and its combiner from a switch or weighted sums; stages
// unrolled under uniform `if`s cost more, since llvmpipe runs masked-off code. The loop
// itself and its uniform reads are cheap.)
fn source(code: u32, t: array<vec4<f32>, 4>, previous: vec4<f32>, lit: Lit, constant: vec4<f32>) -> vec4<f32> {
    var r = select(constant, vec4<f32>(vec3<f32>(baked_attributes.z), 1.0), code == SOURCE_VERTEX_OCCLUSION);
    r = select(r, vec4<f32>(lit.specular, 0.0), code == SOURCE_SPECULAR);
    r = select(r, vec4<f32>(lit.diffuse, material.base_color.a), code == SOURCE_PRIMARY);
    r = select(r, previous, code == SOURCE_PREVIOUS);
    r = select(r, t[3], code == SOURCE_TEXTURE3);
    r = select(r, t[2], code == SOURCE_TEXTURE2);
    r = select(r, t[1], code == SOURCE_TEXTURE1);
    return select(r, t[0], code == SOURCE_TEXTURE0);
}

// The slot i's texel, by selects (as `source`).
fn slot_texel(t: array<vec4<f32>, 4>, i: u32) -> vec4<f32> {
    var r = select(t[3], t[2], i == 2u);
    r = select(r, t[1], i == 1u);
    return select(r, t[0], i == 0u);
}

// The light model's colours at this fragment: the material's, changed by its surface maps
// (`stages.count.z`, `.w`: the metallic-roughness and occlusion maps' slot + 1; their factors
// in `material.surface`), which map glTF's per-texel metalness, roughness and occlusion onto
// the Phong model as the importer maps its factors (docs/gltf.md).
fn stage_surface(t: array<vec4<f32>, 4>) -> Surface {
    var s = material_surface();
    if stages.count.w > 0u {
        // glTF's occlusion on indirect light: mix(1, o, strength), o in the red channel.
        let o = slot_texel(t, stages.count.w - 1u).r;
        s.ambient *= 1.0 + material.surface.z * (o - 1.0);
    }
    if stages.count.z > 0u {
        // blue: metalness, green: roughness (glTF 2.0 §3.9.2), each × its factor.
        let mr = slot_texel(t, stages.count.z - 1u);
        let m = clamp(material.surface.x * mr.b, 0.0, 1.0);
        let r = clamp(material.surface.y * mr.g, 0.0, 1.0);
        s.ambient *= 1.0 - m;
        s.diffuse *= 1.0 - m;
        s.specular = mix(s.specular, material.base_color.rgb, m);
        s.shininess = shininess_of_roughness(r);
    }
    return s;
}

// The Phong exponent of a roughness (gltf_file::shininess_of_roughness): GGX with α = r² has
// the highlight peak of Blinn-Phong with exponent 2/α² − 2, a Phong lobe that of a Blinn lobe
// with 4 times its exponent.
fn shininess_of_roughness(r: f32) -> f32 {
    let a2 = max((r * r) * (r * r), 1e-6);
    return clamp((2.0 / a2 - 2.0) / 4.0, 1.0, 2048.0);
}

@fragment
fn fs_stages(in: VertexOut) -> @location(0) vec4<f32> {
    bake_fragment(in);
    // The slots the material fills are sampled here, in uniform control flow (the count is
    // uniform), so with implicit derivatives.
    var t = array<vec4<f32>, 4>(vec4<f32>(1.0), vec4<f32>(1.0), vec4<f32>(1.0), vec4<f32>(1.0));
    let slots = stages.count.y;
    if slots > 0u { t[0] = slot_sample(slot_texture0, slot_sampler0, in, 0u); }
    if slots > 1u { t[1] = slot_sample(slot_texture1, slot_sampler1, in, 1u); }
    if slots > 2u { t[2] = slot_sample(slot_texture2, slot_sampler2, in, 2u); }
    if slots > 3u { t[3] = slot_sample(slot_texture3, slot_sampler3, in, 3u); }
    var lit = Lit(material.base_color.rgb, vec3<f32>(0.0));
    if SHADING != 0u {
        lit = Lit(in.diffuse_light, in.specular_light);
        if SHADING == 3u {
            lit = phong_light_model_of(in.world, in.normal, stage_surface(t));
        }
        lit = add_projectors(in, lit);
    }
    var previous = vec4<f32>(lit.diffuse, material.base_color.a);
    for (var s = 0u; s < stages.count.x; s++) {
        let op = stages.ops[s];
        let k = stages.constants[s];
        let a = source(op.y, t, previous, lit, k);
        let b = source(op.z, t, previous, lit, k);
        let c = source(op.w, t, previous, lit, k);
        var r = a;
        switch op.x {
            case COMBINE_MODULATE: { r = a * b; }
            case COMBINE_ADD: { r = a + b; }
            case COMBINE_ADD_SIGNED: { r = a + b - 0.5; }
            case COMBINE_INTERPOLATE: { r = mix(b, a, c); }
            case COMBINE_DOT3: { r = vec4<f32>(4.0 * dot(a.rgb - 0.5, b.rgb - 0.5)); }
            case COMBINE_MODULATE_ADD: { r = a * b + c; }
            default: {}
        }
        // Fixed-function combiners clamp every stage's result.
        previous = clamp(r, vec4<f32>(0.0), vec4<f32>(1.0));
    }
    // The alpha test (a material's alpha_cutoff) on the stages' alpha.
    return vec4<f32>(previous.rgb, alpha_tested(previous.a));
}

// The render-to-texture mirror: the reflection (bound as base_texture, drawn with the
// reflected camera) is read where this fragment lands on screen — a projective lookup of the
// fragment's own world position through the camera — and the surface is blended over it as
// the stencil way's blend state does: C = α·surface + (1 − α)·reflection.
@fragment
fn fs_mirror(in: VertexOut) -> @location(0) vec4<f32> {
    let surface = shade(in, vec4<f32>(1.0));
    let clip = frame.view_proj * vec4<f32>(in.world, 1.0);
    let ndc = clip.xy / clip.w;
    let reflection = textureSample(base_texture, base_sampler, vec2<f32>(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y));
    return vec4<f32>(mix(reflection.rgb, surface.rgb, surface.a), surface.a + (1.0 - surface.a) * reflection.a);
}

// Environment mapping: the cube map seen from the shiny object's origin (six passes of the
// frame graph, or six images), read in the direction of the view ray reflected at the surface.
@group(1) @binding(13) var environment_cube: texture_cube<f32>;
@group(1) @binding(14) var environment_sampler: sampler;

// The view ray that reaches `world`: from the eye point for a perspective camera; for an
// orthographic one every ray is parallel, along the camera's forward axis, the direction that
// the view-projection's x and y rows both ignore (their cross product points back to the camera).
fn view_ray(world: vec3<f32>) -> vec3<f32> {
    if frame.eye.w == 0.0 {
        let m = frame.view_proj;
        return -normalize(cross(vec3<f32>(m[0].x, m[1].x, m[2].x), vec3<f32>(m[0].y, m[1].y, m[2].y)));
    }
    return normalize(world - frame.eye.xyz);
}

@fragment
fn fs_environment(in: VertexOut) -> @location(0) vec4<f32> {
    let surface = shade(in, vec4<f32>(1.0));
    let r = reflect(view_ray(in.world), normalize(in.normal));
    let environment = textureSample(environment_cube, environment_sampler, r);
    // The material's reflectivity rides in the spare w of its diffuse colour.
    let k = material.diffuse.w;
    return vec4<f32>(mix(surface.rgb, environment.rgb, k), surface.a);
}
