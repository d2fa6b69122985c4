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
// The material has an alpha cutoff (material.ambient.w): fragments below it are discarded...
override ALPHA_TEST: bool = false;
// ...unless the pass is multisampled and the material asks for alpha-to-coverage: then the
// output alpha is the share of the pixel that passes the test, and the GPU turns it into
// that share of the pixel's samples.
override ALPHA_TO_COVERAGE: bool = false;
// Added to that share so that the device covers the nearest whole number of samples (its
// alpha-to-coverage mapping is implementation-defined; measured by coverage_probe.wgsl).
override COVERAGE_OFFSET: f32 = 0.0;

// MAX_LIGHTS and LIGHT_* (light kinds) come from renderer::scene::wgsl_constants.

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
    // rgb: ambient; w: alpha cutoff.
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
// The summed-area table of level 0 (built by summed_area.wgsl), only for summed_area.
struct Sum64 {
    lo: vec4<u32>,
    hi: vec4<u32>,
}
@group(1) @binding(3) var<storage, read> sat: array<Sum64>;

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

// The alpha test. The alpha-to-coverage estimate of the passing share of the pixel is
// (alpha − cutoff) / fwidth(alpha) + ½: the alpha's screen-space gradient says over what
// width alpha crosses the cutoff (a linear ramp across the pixel), so the coverage mask
// antialiases the cut-out's edge as it does a triangle's, where the plain alpha of a
// bilinearly filtered cut-out would spread its edge over several texels of partial coverage.
fn alpha_tested(alpha: f32) -> f32 {
    if !ALPHA_TEST {
        return alpha;
    }
    let cutoff = material.ambient.w;
    if ALPHA_TO_COVERAGE {
        return saturate((alpha - cutoff) / max(fwidth(alpha), 1e-4) + 0.5 + COVERAGE_OFFSET);
    }
    if alpha < cutoff {
        discard;
    }
    return alpha;
}

// The fragment's colour given the (already sampled) texture value.
fn shade(in: VertexOut, texel: vec4<f32>) -> vec4<f32> {
    let alpha = alpha_tested(material.base_color.a * texel.a);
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
    let uv = tame_uv(in.uv, material.sampling.xy);
    // WebGPU samplers carry no LOD bias, so the sampler's bias is applied here.
    if LOD_BIAS {
        return shade(in, textureSampleBias(base_texture, base_sampler, uv, material.lod.x));
    }
    return shade(in, textureSample(base_texture, base_sampler, uv));
}

// Texture coordinates a filter can work with: uv × size (texel positions) must stay finite.
// Far past 2^23 a float has no fraction left, so a coordinate above 1e30 is a whole number of
// periods: reduced modulo 2 (exact there, right for repeat's period 1 and mirror's 2) it keeps
// its texel; clamp modes clamp it (that far out everything reads the edge or border). Below
// 1e30 coordinates are left alone, so derivatives keep measuring the real footprint (at
// uv × 1e20 it spans whole tiles and filters give the mean). Non-finite ones read the origin:
// no NaN reaches the image.
fn tame_uv(uv: vec2<f32>, mode: vec2<u32>) -> vec2<f32> {
    let clamps = mode >= vec2<u32>(ADDRESS_CLAMP_TO_EDGE);
    let huge = abs(uv) > vec2<f32>(1e30);
    let reduced = select(uv - 2.0 * floor(uv * 0.5), clamp(uv, vec2<f32>(-2.0), vec2<f32>(2.0)), clamps);
    let finite = (uv == uv) & (abs(uv) <= vec2<f32>(3.4e38));
    return select(vec2<f32>(0.0), select(uv, reduced, huge), finite);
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
    let uv = tame_uv(in.uv, material.sampling.xy);
    let fp = pixel_footprint(uv);
    let l = material.lod;
    return shade(in, footprint_assembly(base_texture, base_sampler, uv, fp, l.w, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}

@fragment
fn fs_ewa(in: VertexOut) -> @location(0) vec4<f32> {
    let uv = tame_uv(in.uv, material.sampling.xy);
    let fp = pixel_footprint(uv);
    let l = material.lod;
    return shade(in, ewa(base_texture, uv, fp, l.w, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}

@fragment
fn fs_ripmap(in: VertexOut) -> @location(0) vec4<f32> {
    let uv = tame_uv(in.uv, material.sampling.xy);
    let fp = pixel_footprint(uv);
    let l = material.lod;
    return shade(in, ripmap(base_texture, rip_atlas, uv, fp, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}

@fragment
fn fs_reference(in: VertexOut) -> @location(0) vec4<f32> {
    let uv = tame_uv(in.uv, material.sampling.xy);
    // (u/w, v/w, 1/w) is affine in screen space, so its derivatives give the exact texture
    // coordinate anywhere in the pixel. It is built from the perspective-correct uv and the
    // fragment's 1/w rather than interpolated as a screen-linear varying, whose values at
    // vertices made by clipping (near the camera) would be wrong.
    let projective = vec3<f32>(uv, 1.0) * in.clip.w;
    let dx = dpdxFine(projective);
    let dy = dpdyFine(projective);
    return shade(in, reference_filter(base_texture, base_sampler, projective, dx, dy, vec2<u32>(in.clip.xy), material.sampling.z));
}

// ---- The summed-area-table filter (it reads the `sat` binding, so it lives here).

fn sub64(a: Sum64, b: Sum64) -> Sum64 {
    let lo = a.lo - b.lo;
    let borrow = select(vec4<u32>(0u), vec4<u32>(1u), a.lo < b.lo);
    return Sum64(lo, a.hi - b.hi - borrow);
}

// A signed 64-bit sum as floats (exact up to 2^24, then f32-rounded: the cancellation has
// already happened in integers).
fn to_f32(v: Sum64) -> vec4<f32> {
    let negative = (v.hi & vec4<u32>(0x80000000u)) != vec4<u32>(0u);
    let lo = select(v.lo, ~v.lo + 1u, negative);
    let hi = select(v.hi, ~v.hi + select(vec4<u32>(0u), vec4<u32>(1u), v.lo == vec4<u32>(0u)), negative);
    let magnitude = vec4<f32>(hi) * 4294967296.0 + vec4<f32>(lo);
    return select(magnitude, -magnitude, negative);
}

// ∫∫ of the texture (nearest reconstruction) over [x0, x1] × [y0, y1], 0 ≤ x0 ≤ x1 ≤ W and
// 0 ≤ y0 ≤ y1 ≤ H in texel units. S is bilinear between lattice points, so with x0 = i0 + f0
// etc. the integral is Σ (1−f or f weights) × R(rectangle between lattice points), and each R
// is subtracted in 64-bit integers before it becomes a float: no catastrophic cancellation.
fn sat_rect(x0: f32, x1: f32, y0: f32, y1: f32) -> vec4<f32> {
    let size = textureDimensions(base_texture, 0);
    let stride = size.x + 1u;
    let ix = vec2<u32>(u32(floor(x0)), u32(floor(x1)));
    let iy = vec2<u32>(u32(floor(y0)), u32(floor(y1)));
    let fx = vec2<f32>(x0, x1) - floor(vec2<f32>(x0, x1));
    let fy = vec2<f32>(y0, y1) - floor(vec2<f32>(y0, y1));
    var sum = vec4<f32>(0.0);
    for (var a = 0u; a < 2u; a++) {
        for (var c = 0u; c < 2u; c++) {
            let wx = select(1.0 - fx.x, fx.x, a == 1u) * select(1.0 - fx.y, fx.y, c == 1u);
            let xa = min(ix.x + a, size.x);
            let xc = min(ix.y + c, size.x);
            if wx == 0.0 {
                continue;
            }
            for (var b = 0u; b < 2u; b++) {
                for (var d = 0u; d < 2u; d++) {
                    let w = wx * select(1.0 - fy.x, fy.x, b == 1u) * select(1.0 - fy.y, fy.y, d == 1u);
                    if w == 0.0 {
                        continue;
                    }
                    let yb = min(iy.x + b, size.y);
                    let yd = min(iy.y + d, size.y);
                    let strip_far = sub64(sat[yd * stride + xc], sat[yd * stride + xa]);
                    let strip_near = sub64(sat[yb * stride + xc], sat[yb * stride + xa]);
                    sum += w * to_f32(sub64(strip_far, strip_near));
                }
            }
        }
    }
    return sum / 65535.0;
}

// An interval [lo, hi] of texture space (texels, any size) as up to three weighted pieces
// inside [0, n] with the address mode applied, plus the length that falls on the border.
struct Pieces {
    a: vec3<f32>,
    b: vec3<f32>,
    weight: vec3<f32>,
    border: f32,
}

// `width` is passed apart from the bounds: at huge coordinates hi − lo would round to 0.
fn split_interval(lo_in: f32, width: f32, n: f32, mode: u32) -> Pieces {
    let hi_in = lo_in + width;
    var p = Pieces(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), 0.0);
    switch mode {
        case ADDRESS_REPEAT: {
            // Into the first period; a tiny negative lo can round to exactly n, which is 0 again.
            var lo = lo_in - n * floor(lo_in / n);
            lo = select(lo, 0.0, lo >= n || lo < 0.0);
            let hi = lo + width;
            let tiles = floor(hi / n);
            if tiles < 1.0 {
                p.a.x = lo; p.b.x = hi; p.weight.x = 1.0;
            } else {
                p.a.x = lo; p.b.x = n; p.weight.x = 1.0;
                p.a.y = 0.0; p.b.y = n; p.weight.y = tiles - 1.0;
                p.a.z = 0.0; p.b.z = hi - tiles * n; p.weight.z = 1.0;
            }
        }
        case ADDRESS_MIRROR_REPEAT: {
            // Unfold into periods of 2n; the second half of a period reads the texture backward.
            var lo = lo_in - 2.0 * n * floor(lo_in / (2.0 * n));
            lo = select(lo, 0.0, lo >= 2.0 * n || lo < 0.0);
            let hi = lo + width;
            let first_end = min(hi, (floor(lo / n) + 1.0) * n);
            let last_start = max(first_end, floor(hi / n) * n);
            // First piece [lo, first_end], within one half-period.
            if lo < n { p.a.x = lo; p.b.x = first_end; } else { p.a.x = 2.0 * n - first_end; p.b.x = 2.0 * n - lo; }
            p.weight.x = 1.0;
            // Whole half-periods in between each cover the texture once.
            p.a.y = 0.0; p.b.y = n; p.weight.y = max(0.0, (last_start - first_end) / n);
            // Last piece [last_start, hi].
            let k = floor(last_start / n);
            let r0 = last_start - k * n;
            let r1 = hi - k * n;
            if (k % 2.0) == 0.0 { p.a.z = r0; p.b.z = r1; } else { p.a.z = n - r1; p.b.z = n - r0; }
            p.weight.z = select(0.0, 1.0, hi > last_start);
        }
        case ADDRESS_CLAMP_TO_EDGE: {
            // Inside, then the edge texels stretched over what lies outside.
            p.a.x = clamp(lo_in, 0.0, n); p.b.x = clamp(hi_in, 0.0, n); p.weight.x = 1.0;
            p.a.y = 0.0; p.b.y = 1.0; p.weight.y = max(0.0, min(hi_in, 0.0) - lo_in);
            p.a.z = n - 1.0; p.b.z = n; p.weight.z = max(0.0, hi_in - max(lo_in, n));
        }
        default: {
            p.a.x = clamp(lo_in, 0.0, n); p.b.x = clamp(hi_in, 0.0, n); p.weight.x = 1.0;
            p.border = width - (p.b.x - p.a.x);
        }
    }
    return p;
}

// The mean over the footprint's bounding rectangle (biased, and its size clamped to the LOD
// clamps) from the summed-area table; at magnification, the reconstruction kernel instead.
fn summed_area(uv: vec2<f32>, fp: Footprint, bias: f32, lod_min: f32, lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(base_texture, 0));
    var extent = (abs(fp.a) + abs(fp.b)) * exp2(bias);
    extent = clamp(extent, vec2<f32>(exp2(lod_min)), vec2<f32>(exp2(min(lod_max, 24.0))));
    if !all(extent == extent) || max(extent.x, extent.y) <= 1.0 {
        return reconstruct(base_texture, 0, uv, wrap, kernel);
    }
    extent = max(extent, vec2<f32>(1.0));
    let centre = uv * size;
    let px = split_interval(centre.x - 0.5 * extent.x, extent.x, size.x, wrap.mode.x);
    let py = split_interval(centre.y - 0.5 * extent.y, extent.y, size.y, wrap.mode.y);
    var sum = vec4<f32>(0.0);
    for (var i = 0; i < 3; i++) {
        if px.weight[i] == 0.0 || px.b[i] <= px.a[i] {
            continue;
        }
        for (var j = 0; j < 3; j++) {
            if py.weight[j] == 0.0 || py.b[j] <= py.a[j] {
                continue;
            }
            sum += px.weight[i] * py.weight[j] * sat_rect(px.a[i], px.b[i], py.a[j], py.b[j]);
        }
    }
    let area = extent.x * extent.y;
    let covered = (extent.x - px.border) * (extent.y - py.border);
    return (sum + (area - covered) * wrap.border) / area;
}

@fragment
fn fs_summed_area(in: VertexOut) -> @location(0) vec4<f32> {
    let uv = tame_uv(in.uv, material.sampling.xy);
    let fp = pixel_footprint(uv);
    let l = material.lod;
    return shade(in, summed_area(uv, fp, l.x, l.y, l.z, material_wrap(), RECONSTRUCTION));
}
