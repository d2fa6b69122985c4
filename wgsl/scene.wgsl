// The main pass: the fixed-function Phong light model with flat, Gouraud or Phong shading,
// and an optional base-colour texture filtered by the hardware sampler or by one of the
// shader filters of filtering.wgsl (which the engine prepends to this file).
//
// One pipeline per variant a scene uses: `SHADING`, `LOD_BIAS` and `RECONSTRUCTION` are
// pipeline override constants and each filtering method has its own fragment entry point, so
// an untextured material needs no texture binding and LLVM on lavapipe compiles only the
// code a pipeline runs.

override SHADING: u32 = 0u; // 0 unlit, 1 flat, 2 gouraud, 3 phong (renderer::render::ShaderKey)
// Whether the sampler has a LOD bias: textureSampleBias costs lavapipe ~60% more per
// fragment than textureSample, so it is compiled in only where a bias is asked for.
override LOD_BIAS: bool = false;
// The magnification kernel of the shader methods (RECON_* in filtering.wgsl).
override RECONSTRUCTION: u32 = 0u;

const MAX_LIGHTS: u32 = 8u;
const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;

struct Light {
    // xyz: position (point, spot) or the direction light travels (directional).
    position: vec4<f32>,
    // rgb: colour × intensity.
    color: vec4<f32>,
    // xyz: constant, linear, quadratic attenuation; w: kind (LIGHT_*).
    attenuation: vec4<f32>,
    // xyz: spot direction; w: cos(cutoff).
    spot: vec4<f32>,
    // x: spot exponent.
    spot_exponent: vec4<f32>,
}

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    ambient_light: vec4<f32>,
    light_count: vec4<u32>,
    lights: array<Light, MAX_LIGHTS>,
}

struct Material {
    base_color: vec4<f32>,
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    // rgb: specular; w: shininess.
    specular: vec4<f32>,
    // The texture-coordinate transform as two rows of a 2×3 affine matrix.
    uv_row0: vec4<f32>,
    uv_row1: vec4<f32>,
    // x: LOD bias, y: lod_min_clamp, z: lod_max_clamp, w: max_anisotropy.
    lod: vec4<f32>,
    // x, y: address modes u, v (ADDRESS_*); z: reference samples per pixel side.
    sampling: vec4<u32>,
    // The border colour of clamp_to_border.
    border: vec4<f32>,
}

// One per object: objects sharing a mesh and a material are instances of one draw.
struct Instance {
    model: mat4x4<f32>,
    // Inverse transpose of the model matrix, for normals.
    normal_matrix: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> material: Material;
@group(0) @binding(2) var<storage, read> instances: array<Instance>;
@group(1) @binding(0) var base_texture: texture_2d<f32>;
@group(1) @binding(1) var base_sampler: sampler;
// The RIP map's atlas, bound only for the ripmap method.
@group(1) @binding(2) var rip_atlas: texture_2d<f32>;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) shade_point: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // Gouraud and flat: the light model's ambient+diffuse and specular, kept apart so the
    // texture modulates only the first (the lecture: "interpolate specular separately").
    @location(3) diffuse_light: vec3<f32>,
    @location(4) specular_light: vec3<f32>,
}

// The result of the Phong light model at one point.
struct Lit {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

fn phong_light_model(p: vec3<f32>, n_in: vec3<f32>) -> Lit {
    let n = normalize(n_in);
    let v = normalize(frame.eye.xyz - p);
    var diffuse = material.ambient.rgb * frame.ambient_light.rgb;
    var specular = vec3<f32>(0.0);
    for (var i = 0u; i < frame.light_count.x; i++) {
        let light = frame.lights[i];
        let kind = u32(light.attenuation.w);
        var l: vec3<f32>;
        var strength = 1.0;
        if kind == LIGHT_DIRECTIONAL {
            l = -normalize(light.position.xyz);
        } else {
            let to_light = light.position.xyz - p;
            let d = length(to_light);
            l = to_light / d;
            strength = 1.0 / dot(light.attenuation.xyz, vec3<f32>(1.0, d, d * d));
            if kind == LIGHT_SPOT {
                let cos_angle = dot(-l, normalize(light.spot.xyz));
                strength *= select(0.0, pow(max(cos_angle, 0.0), light.spot_exponent.x), cos_angle >= light.spot.w);
            }
        }
        let n_dot_l = dot(n, l);
        if n_dot_l > 0.0 {
            let radiance = light.color.rgb * strength;
            diffuse += material.diffuse.rgb * radiance * n_dot_l;
            let r = reflect(-l, n);
            // max(..., 1e-9) keeps pow() defined for shininess 0 (pow(0, 0) is undefined).
            specular += material.specular.rgb * radiance * pow(max(dot(r, v), 1e-9), material.specular.w);
        }
    }
    return Lit(diffuse, specular);
}

@vertex
fn vs_main(in: VertexIn, @builtin(instance_index) instance_index: u32) -> VertexOut {
    var out: VertexOut;
    let object = instances[instance_index];
    let world = object.model * vec4<f32>(in.position, 1.0);
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = (object.normal_matrix * vec4<f32>(in.normal, 0.0)).xyz;
    out.uv = vec2<f32>(dot(material.uv_row0.xyz, vec3<f32>(in.uv, 1.0)), dot(material.uv_row1.xyz, vec3<f32>(in.uv, 1.0)));
    if SHADING == 1u || SHADING == 2u {
        let shade_point = select(world.xyz, (object.model * vec4<f32>(in.shade_point, 1.0)).xyz, SHADING == 1u);
        let lit = phong_light_model(shade_point, out.normal);
        out.diffuse_light = lit.diffuse;
        out.specular_light = lit.specular;
    }
    return out;
}

// The fragment's colour given the (already sampled) texture value.
fn shade(in: VertexOut, texel: vec4<f32>) -> vec4<f32> {
    let alpha = material.base_color.a * texel.a;
    if SHADING == 0u {
        return vec4<f32>(material.base_color.rgb * texel.rgb, alpha);
    }
    var lit = Lit(in.diffuse_light, in.specular_light);
    if SHADING == 3u {
        lit = phong_light_model(in.world, in.normal);
    }
    return vec4<f32>(texel.rgb * lit.diffuse + lit.specular, alpha);
}

@fragment
fn fs_plain(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in, vec4<f32>(1.0));
}

@fragment
fn fs_textured(in: VertexOut) -> @location(0) vec4<f32> {
    // WebGPU samplers carry no LOD bias, so the sampler's bias is applied here.
    if LOD_BIAS {
        return shade(in, textureSampleBias(base_texture, base_sampler, in.uv, material.lod.x));
    }
    return shade(in, textureSample(base_texture, base_sampler, in.uv));
}

fn material_wrap() -> Wrap {
    return Wrap(material.sampling.xy, material.border);
}

// The pixel's footprint in level-0 texels, from the screen-space derivatives of uv (so it
// must be called in uniform control flow, at the top of an entry point).
fn pixel_footprint(uv: vec2<f32>) -> Footprint {
    let size = vec2<f32>(textureDimensions(base_texture, 0));
    return Footprint(dpdx(uv) * size, dpdy(uv) * size);
}

@fragment
fn fs_footprint_assembly(in: VertexOut) -> @location(0) vec4<f32> {
    let fp = pixel_footprint(in.uv);
    let l = material.lod;
    return shade(in, footprint_assembly(base_texture, base_sampler, in.uv, fp, l.w, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}

@fragment
fn fs_ewa(in: VertexOut) -> @location(0) vec4<f32> {
    let fp = pixel_footprint(in.uv);
    let l = material.lod;
    return shade(in, ewa(base_texture, in.uv, fp, l.w, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}

@fragment
fn fs_ripmap(in: VertexOut) -> @location(0) vec4<f32> {
    let fp = pixel_footprint(in.uv);
    let l = material.lod;
    return shade(in, ripmap(base_texture, rip_atlas, in.uv, fp, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}

@fragment
fn fs_reference(in: VertexOut) -> @location(0) vec4<f32> {
    // (u/w, v/w, 1/w) is affine in screen space, so its derivatives give the exact texture
    // coordinate anywhere in the pixel. It is built from the perspective-correct uv and the
    // fragment's 1/w rather than interpolated as a screen-linear varying, whose values at
    // vertices made by clipping (near the camera) would be wrong.
    let projective = vec3<f32>(in.uv, 1.0) * in.clip.w;
    let dx = dpdxFine(projective);
    let dy = dpdyFine(projective);
    return shade(in, reference_filter(base_texture, base_sampler, projective, dx, dy, vec2<u32>(in.clip.xy), material.sampling.z));
}
