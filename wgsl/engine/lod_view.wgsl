// `output.view: lod`: the level of detail of the base texture use, per fragment (appended to
// the main pass after scene.wgsl; it reads scene.wgsl's bindings and the filters' helpers).
//
// red:   λ = log2 ρ, ρ = max(|∂(s,t)/∂x|, |∂(s,t)/∂y|) in level-0 texels: the lecture's
//        formula, before the sampler's bias and clamps (ρ below 2^-64 reads as 2^-64).
// green: the anisotropy ratio Pmax/Pmin of the same two derivative vectors, at most
//        LOD_VIEW_MAX_RATIO (a footprint with no width has no finite ratio).
// blue:  the level the texture use's method reads (one entry point per method):
//        hardware (fs_lod): the sampler's, by Vulkan's rules: λ' = log2(Pmax / N),
//          N = min(⌈Pmax/Pmin⌉, max_anisotropy) (N = 1 without anisotropy, so λ' = λ), plus the
//          bias, clamped to [lod_min_clamp, lod_max_clamp]; a nearest mipmap filter takes level
//          ⌈λ' + ½⌉ − 1, a linear one reads between ⌊λ'⌋ and ⌈λ'⌉ (blue keeps the fraction);
//          then clamped to the texture's levels [0, q];
//        footprint assembly: its probes' level, log2(Pmax / N) biased and clamped likewise
//          (the hardware's with a linear mipmap filter, which its probes use);
//        EWA: the level it reads the floor of, ½ log2(minor² / 3 + 1) (minor² the
//          footprint's minor variance after the anisotropy clamp), biased and
//          clamped; 0 where it reconstructs level 0 (magnified);
//        RIP map: the level along u (alpha holds the one along v);
//        summed-area table: log2 of the averaged rectangle's width in level-0 texels, 0 where
//          it reconstructs level 0 (alpha holds log2 of its height);
//        reference: 0 (it samples level 0).
//        Each is the filter's own function (filtering.wgsl, scene.wgsl), not a copy of it.
// alpha: 1, or for the two methods whose level has two axes 1 + the level along v.

const LOD_VIEW_MAX_RATIO: f32 = 4096.0;

struct LodViewFootprint {
    uv: vec2<f32>,
    fp: Footprint,
    lambda: f32,
    ratio: f32,
    pmax: f32,
}

// Red and green of every method: λ and Pmax/Pmin (at the top of an entry point: derivatives).
fn lod_view_footprint(in: VertexOut) -> LodViewFootprint {
    let uv = tame_uv(texcoord(in), material.sampling.xy);
    let fp = pixel_footprint(uv);
    let pa = length(fp.a);
    let pb = length(fp.b);
    let pmax = max(pa, pb);
    let pmin = min(pa, pb);
    let lambda = log2(max(pmax, exp2(-64.0)));
    let ratio = select(LOD_VIEW_MAX_RATIO, min(pmax / pmin, LOD_VIEW_MAX_RATIO), pmin > pmax / LOD_VIEW_MAX_RATIO);
    return LodViewFootprint(uv, fp, lambda, ratio, pmax);
}

@fragment
fn fs_lod(in: VertexOut) -> @location(0) vec4<f32> {
    let f = lod_view_footprint(in);
    let probes = min(ceil(f.ratio), max(material.lod.w, 1.0));
    var level = clamp(log2(max(f.pmax / probes, exp2(-64.0))) + material.lod.x, material.lod.y, material.lod.z);
    if material.sampling.w == FILTER_NEAREST {
        level = ceil(level + 0.5) - 1.0;
    }
    level = clamp(level, 0.0, f32(textureNumLevels(base_texture) - 1u));
    return vec4<f32>(f.lambda, f.ratio, level, 1.0);
}

@fragment
fn fs_lod_footprint_assembly(in: VertexOut) -> @location(0) vec4<f32> {
    let f = lod_view_footprint(in);
    let l = material.lod;
    let probes = footprint_assembly_probes(base_texture, f.fp, l.w, l.x, l.y, l.z);
    return vec4<f32>(f.lambda, f.ratio, probes.lod, 1.0);
}

@fragment
fn fs_lod_ewa(in: VertexOut) -> @location(0) vec4<f32> {
    let f = lod_view_footprint(in);
    let l = material.lod;
    return vec4<f32>(f.lambda, f.ratio, floor(ewa_shape(base_texture, f.fp, l.w, l.x, l.y, l.z).lod), 1.0);
}

@fragment
fn fs_lod_ripmap(in: VertexOut) -> @location(0) vec4<f32> {
    let f = lod_view_footprint(in);
    let l = material.lod;
    let lod = ripmap_lod(textureDimensions(base_texture, 0), f.fp, l.x, l.y, l.z);
    return vec4<f32>(f.lambda, f.ratio, lod.x, 1.0 + lod.y);
}

@fragment
fn fs_lod_summed_area(in: VertexOut) -> @location(0) vec4<f32> {
    let f = lod_view_footprint(in);
    let l = material.lod;
    let extent = summed_area_extent(f.fp, l.x, l.y, l.z);
    // As summed_area: no finite rectangle, or none wider than a texel, reconstructs level 0.
    let magnified = !all(extent == extent) || max(extent.x, extent.y) <= 1.0;
    let lod = select(log2(max(extent, vec2<f32>(1.0))), vec2<f32>(0.0), magnified);
    return vec4<f32>(f.lambda, f.ratio, lod.x, 1.0 + lod.y);
}

@fragment
fn fs_lod_reference(in: VertexOut) -> @location(0) vec4<f32> {
    let f = lod_view_footprint(in);
    return vec4<f32>(f.lambda, f.ratio, 0.0, 1.0);
}

// `output.view: lod` for a fragment with no 2D base texture: nothing to measure.
@fragment
fn fs_lod_none(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
