// Shadow maps and the projectors' data, in bind group 2 beside texgen's uniform.
// The engine adds this file only when the scene has a projector or a shadow-casting light
// (ShaderKey `projection`), and projectors.wgsl only when it has a projector (their varyings
// and loop cost lavapipe's fragments even with no projector to light); projection_off.wgsl
// and projectors_off.wgsl provide the same hooks as no-ops otherwise.

struct ProjectorU {
    // (s, t, r, q) from eye-space positions (version 2), or from world positions to be
    // multiplied by the model matrix (version 1, formulation.w == 1).
    matrix: mat4x4<f32>,
    // xyz: position; w: near.
    position: vec4<f32>,
    // rgb: colour × intensity; w: REVERSE_* remedy.
    color: vec4<f32>,
    // xyz: attenuation c, l, q; w: 1 for the object-space formulation.
    attenuation: vec4<f32>,
    // The near plane in world space, positive in front (the clip-plane remedy).
    plane: vec4<f32>,
    // x: shadow slot or −1.
    shadow: vec4<i32>,
}

struct ShadowU {
    // World → (u, v, depth, w) of the light's shadow map (u, v in [0, 1], v down); for a
    // point light's cube, a face's view space → the same (one 90° projection for all six).
    matrix: mat4x4<f32>,
    // x: constant bias (depth units); y: array layer (a cube's first); z: SHADOW_* filter;
    // w: PCF taps a side.
    params: vec4<f32>,
    // xy: the part of the layer the map covers (resolution / layer size); z: 1 / layer size;
    // w: 1 for a cube (six layers +x, −x, +y, −y, +z, −z).
    scale: vec4<f32>,
}

struct Projection {
    view: mat4x4<f32>,
    // x: projectors.
    counts: vec4<u32>,
    projectors: array<ProjectorU, MAX_PROJECTORS>,
    // x: the shadow slot of light i, or −1.
    light_shadow: array<vec4<i32>, MAX_LIGHTS>,
    shadows: array<ShadowU, SHADOW_SLOTS>,
}

@group(2) @binding(1) var<uniform> projection: Projection;
@group(2) @binding(2) var projector_textures: texture_2d_array<f32>;
@group(2) @binding(3) var projector_sampler: sampler;
@group(2) @binding(4) var shadow_maps: texture_depth_2d_array;
@group(2) @binding(5) var shadow_nearest: sampler_comparison;
@group(2) @binding(6) var shadow_linear: sampler_comparison;
// Per instance: bit i set where projector i culls the object (its bounding sphere lies
// wholly behind the projector).
@group(2) @binding(7) var<storage, read> culled: array<u32>;

// The fraction of the shadow map's comparisons that pass at (u, v, depth); 1 outside the map.
// `face` is the cube face (0 for a single map). PCF and the 2×2 filter stay on the face:
// taps past its edge read the edge texel (clamp), not the neighbouring face.
fn shadow_test(slot: u32, coord: vec3<f32>, face: i32) -> f32 {
    if any(coord.xy < vec2<f32>(0.0)) || any(coord.xy > vec2<f32>(1.0)) || coord.z > 1.0 {
        return 1.0;
    }
    let s = projection.shadows[slot];
    let uv = coord.xy * s.scale.xy;
    let depth = coord.z - s.params.x;
    let layer = i32(s.params.y) + face;
    let kind = u32(s.params.z);
    if kind == SHADOW_NEAREST {
        return textureSampleCompareLevel(shadow_maps, shadow_nearest, uv, layer, depth);
    }
    if kind == SHADOW_HARDWARE_2X2 {
        return textureSampleCompareLevel(shadow_maps, shadow_linear, uv, layer, depth);
    }
    // PCF: k × k comparisons one texel apart, a loop (not unrolled: LLVM compiles it once).
    let h = i32(s.params.w) / 2;
    var sum = 0.0;
    for (var y = -h; y <= h; y++) {
        for (var x = -h; x <= h; x++) {
            sum += textureSampleCompareLevel(shadow_maps, shadow_nearest, uv + vec2<f32>(f32(x), f32(y)) * s.scale.z, layer, depth);
        }
    }
    let k = f32(2 * h + 1);
    return sum / (k * k);
}

fn light_visibility(i: u32, p: vec3<f32>) -> f32 {
    let slot = projection.light_shadow[i].x;
    if slot < 0 {
        return 1.0;
    }
    let s = projection.shadows[slot];
    var x = vec4<f32>(p, 1.0);
    var face = 0;
    if s.scale.w == 1.0 {
        // A point light's cube: the face of the major axis of d = p − light, and d in that
        // face's view frame as projection::cube_face_matrices makes it (up +y, or +z for the
        // ±y faces; right = axis × up; looking down −z).
        let d = p - frame.lights[i].position.xyz;
        let a = abs(d);
        var k = 2;
        if a.x >= a.y && a.x >= a.z {
            k = 0;
        } else if a.y >= a.z {
            k = 1;
        }
        var axis = vec3<f32>(0.0);
        axis[k] = sign(d[k]);
        face = 2 * k + select(0, 1, d[k] < 0.0);
        let up = select(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), k == 1);
        x = vec4<f32>(dot(cross(axis, up), d), dot(up, d), -a[k], 1.0);
    }
    let c = s.matrix * x;
    return shadow_test(u32(slot), c.xyz / c.w, face);
}

