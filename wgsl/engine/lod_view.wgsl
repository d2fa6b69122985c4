// `output.view: lod`: the level of detail of the base texture use, per fragment (appended to
// the main pass after scene.wgsl; it reads scene.wgsl's bindings and helpers).
//
// red:   λ = log2 ρ, ρ = max(|∂(s,t)/∂x|, |∂(s,t)/∂y|) in level-0 texels: the lecture's
//        formula, before the sampler's bias and clamps (ρ below 2^-64 reads as 2^-64).
// green: the anisotropy ratio Pmax/Pmin of the same two derivative vectors, at most
//        LOD_VIEW_MAX_RATIO (a footprint with no width has no finite ratio).
// blue:  the level the hardware sampler reads, by Vulkan's rules: λ' = log2(Pmax / N),
//        N = min(⌈Pmax/Pmin⌉, max_anisotropy) (N = 1 without anisotropy, so λ' = λ), plus the
//        bias, clamped to [lod_min_clamp, lod_max_clamp]; a nearest mipmap filter takes level
//        ⌈λ' + ½⌉ − 1, a linear one reads between ⌊λ'⌋ and ⌈λ'⌉ (blue keeps the fraction);
//        then clamped to the texture's levels [0, q].
// alpha: 1.

const LOD_VIEW_MAX_RATIO: f32 = 4096.0;

@fragment
fn fs_lod(in: VertexOut) -> @location(0) vec4<f32> {
    let uv = tame_uv(texcoord(in), material.sampling.xy);
    let fp = pixel_footprint(uv);
    let pa = length(fp.a);
    let pb = length(fp.b);
    let pmax = max(pa, pb);
    let pmin = min(pa, pb);
    let lambda = log2(max(pmax, exp2(-64.0)));
    let ratio = select(LOD_VIEW_MAX_RATIO, min(pmax / pmin, LOD_VIEW_MAX_RATIO), pmin > pmax / LOD_VIEW_MAX_RATIO);
    let probes = min(ceil(ratio), max(material.lod.w, 1.0));
    var level = clamp(log2(max(pmax / probes, exp2(-64.0))) + material.lod.x, material.lod.y, material.lod.z);
    if material.sampling.w == FILTER_NEAREST {
        level = ceil(level + 0.5) - 1.0;
    }
    level = clamp(level, 0.0, f32(textureNumLevels(base_texture) - 1u));
    return vec4<f32>(lambda, ratio, level, 1.0);
}

// `output.view: lod` for a fragment with no 2D base texture: nothing to measure.
@fragment
fn fs_lod_none(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
