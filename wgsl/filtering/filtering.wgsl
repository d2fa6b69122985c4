// Texture filters written in the shader: a library of functions (no bindings of its own),
// prepended to scene.wgsl by the engine. Each filter is one small function with its maths in
// view. Wrap modes, border colour and level clamps follow the Vulkan/WebGPU definitions.
//
// Coordinates: uv in [0,1] spans a level; texel (i, j) covers [i, i+1) × [j, j+1) in texel
// units, so its centre is at (i + 0.5, j + 0.5).

// ADDRESS_* (address modes) and RECON_* (reconstruction kernels) are generated from the scene
// format's enums (renderer::scene::wgsl_constants) and prepended by the engine.

// The texels (or table entries, or sampler probes) a filter read for this fragment, counted
// only by a tap-counting build (COUNT_TAPS, the gpu crate's `tap-count` feature): otherwise the
// counter is dead code that the compiler removes.
var<private> filter_taps: f32;

struct Wrap {
    mode: vec2<u32>,
    border: vec4<f32>,
}

// A texel coordinate (in texels, any size) brought into one period of its address mode before
// it becomes an integer, so huge texture coordinates neither overflow nor lose the pattern
// more than their float precision already has. Clamp modes stop a few texels outside.
fn reduce_coordinate(x: f32, n: f32, mode: u32) -> f32 {
    switch mode {
        case ADDRESS_REPEAT: { return x - n * floor(x / n); }
        case ADDRESS_MIRROR_REPEAT: { return x - 2.0 * n * floor(x / (2.0 * n)); }
        default: { return clamp(x, -8.0, n + 8.0); }
    }
}

// `i` modulo `n` (into 0..n) through a float division: CPUs have no vector integer division, so
// on lavapipe `%` runs lane by lane. Exact for |i| < 2^22 (the rounding of i / n is repaired).
fn modulo(i: i32, n: i32) -> i32 {
    let r = i - n * i32(floor(f32(i) / f32(n)));
    return select(select(r, r - n, r >= n), r + n, r < 0);
}

// An integer texel index near one period, wrapped into 0..n, or -1 for the border colour.
fn wrap_index(i: i32, n: i32, mode: u32) -> i32 {
    switch mode {
        case ADDRESS_REPEAT: { return modulo(i, n); }
        case ADDRESS_MIRROR_REPEAT: {
            let p = modulo(i, 2 * n);
            return select(2 * n - 1 - p, p, p < n);
        }
        case ADDRESS_CLAMP_TO_EDGE: { return clamp(i, 0, n - 1); }
        default: { return select(-1, i, i >= 0 && i < n); }
    }
}

// One texel of `level`, with the wrap applied (linear light: sRGB textures decode on load).
fn fetch_texel(t: texture_2d<f32>, level: i32, ij: vec2<i32>, wrap: Wrap) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(t, level));
    let x = wrap_index(ij.x, size.x, wrap.mode.x);
    let y = wrap_index(ij.y, size.y, wrap.mode.y);
    if x < 0 || y < 0 {
        return wrap.border;
    }
    return textureLoad(t, vec2<i32>(x, y), level);
}

// The 4 weights of a reconstruction kernel for the texels at offsets -1, 0, 1, 2 from the one
// at or below the sample, f in [0, 1) being the sample's distance past that texel's centre.
fn kernel_weights(f: f32, kernel: u32) -> vec4<f32> {
    let f2 = f * f;
    let f3 = f2 * f;
    switch kernel {
        case RECON_CATMULL_ROM: {
            // Keys' cubic with a = -1/2: interpolating, C1.
            return vec4<f32>(-0.5 * f3 + f2 - 0.5 * f, 1.5 * f3 - 2.5 * f2 + 1.0,
                             -1.5 * f3 + 2.0 * f2 + 0.5 * f, 0.5 * f3 - 0.5 * f2);
        }
        case RECON_B_SPLINE: {
            // The uniform cubic B-spline: C2 and non-negative, but it blurs (not interpolating).
            let g = 1.0 - f;
            return vec4<f32>(g * g * g, 3.0 * f3 - 6.0 * f2 + 4.0, -3.0 * f3 + 3.0 * f2 + 3.0 * f + 1.0, f3) / 6.0;
        }
        case RECON_GAUSSIAN: {
            // exp(-d² / 2σ²) with σ = 0.5 texel, truncated to 4 taps and normalised.
            let d = vec4<f32>(1.0 + f, f, 1.0 - f, 2.0 - f);
            let w = exp(-2.0 * d * d);
            return w / (w.x + w.y + w.z + w.w);
        }
        default: {
            return vec4<f32>(0.0, 1.0 - f, f, 0.0);
        }
    }
}

// Level 0 reconstructed bilinearly by one tap of the sampler (whose wrap modes and border are
// the scene's), at uv brought into one period first: far from the origin the sampler's own
// coordinate arithmetic loses the texel.
fn sampled_bilinear(t: texture_2d<f32>, s: sampler, uv: vec2<f32>, wrap: Wrap) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(t, 0));
    let p = vec2<f32>(reduce_coordinate(uv.x * size.x, size.x, wrap.mode.x),
                      reduce_coordinate(uv.y * size.y, size.y, wrap.mode.y));
    if COUNT_TAPS { filter_taps += 1.0; }
    return textureSampleLevel(t, s, p / size, 0.0);
}

// Reconstruct `level` at uv with a separable 4×4 kernel (bilinear uses its central 2×2).
fn reconstruct(t: texture_2d<f32>, level: i32, uv: vec2<f32>, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(t, level));
    let p = vec2<f32>(reduce_coordinate(uv.x * size.x, size.x, wrap.mode.x),
                      reduce_coordinate(uv.y * size.y, size.y, wrap.mode.y)) - 0.5;
    let base = floor(p);
    let f = p - base;
    let wx = kernel_weights(f.x, kernel);
    let wy = kernel_weights(f.y, kernel);
    let ij = vec2<i32>(base);
    var sum = vec4<f32>(0.0);
    let first = select(-1, 0, kernel == RECON_BILINEAR);
    let last = select(2, 1, kernel == RECON_BILINEAR);
    for (var dy = first; dy <= last; dy++) {
        var row = vec4<f32>(0.0);
        for (var dx = first; dx <= last; dx++) {
            row += wx[dx + 1] * fetch_texel(t, level, ij + vec2<i32>(dx, dy), wrap);
            if COUNT_TAPS { filter_taps += 1.0; }
        }
        sum += wy[dy + 1] * row;
    }
    return sum;
}

// The pixel's footprint in level-0 texels: the images of the pixel's x and y steps.
struct Footprint {
    a: vec2<f32>,
    b: vec2<f32>,
}

// The level of detail of an isotropic filter (the lecture's D = log2(max(d1, d2))), biased
// and clamped as a sampler does; lod ≤ 0 means magnification.
fn isotropic_lod(fp: Footprint, bias: f32, lod_min: f32, lod_max: f32) -> f32 {
    let d = max(length(fp.a), length(fp.b));
    return clamp(log2(max(d, 1e-20)) + bias, lod_min, lod_max);
}

// Clamp a level of detail to the levels the texture has (and handle NaN from bad derivatives).
fn clamp_to_levels(lod: f32, t: texture_2d<f32>) -> f32 {
    let top = f32(textureNumLevels(t) - 1u);
    return select(0.0, clamp(lod, 0.0, top), lod == lod);
}

// Footprint assembly: N probes of the sampler (trilinear with the scene's wrap modes) spread
// along the major axis, N = min(ceil(Pmax / Pmin), max_aniso), at LOD log2(Pmax / N).
struct Probes {
    n: f32,
    lod: f32,
}

// Footprint assembly's probe count N and the level its probes read (the lod view shows it).
fn footprint_assembly_probes(t: texture_2d<f32>, fp: Footprint, max_aniso: f32, bias: f32, lod_min: f32,
                             lod_max: f32) -> Probes {
    let la = length(fp.a);
    let lb = length(fp.b);
    let p_max = max(la, lb);
    let p_min = max(min(la, lb), 1e-20);
    // The small shrink keeps an isotropic footprint whose axes differ by rounding at one probe.
    let n = clamp(ceil(p_max / p_min * (1.0 - 1e-4)), 1.0, max(max_aniso, 1.0));
    return Probes(n, clamp_to_levels(clamp(log2(max(p_max / n, 1e-20)) + bias, lod_min, lod_max), t));
}

fn footprint_assembly(t: texture_2d<f32>, s: sampler, uv: vec2<f32>, fp: Footprint, max_aniso: f32,
                      bias: f32, lod_min: f32, lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let la = length(fp.a);
    let lb = length(fp.b);
    let probes = footprint_assembly_probes(t, fp, max_aniso, bias, lod_min, lod_max);
    let n = probes.n;
    let lod = probes.lod;
    if lod <= 0.0 && kernel != RECON_BILINEAR {
        return reconstruct(t, 0, uv, wrap, kernel);
    }
    let size = vec2<f32>(textureDimensions(t, 0));
    let major = select(fp.b, fp.a, la >= lb) / size; // in uv units
    var sum = vec4<f32>(0.0);
    let count = i32(n);
    for (var i = 0; i < count; i++) {
        let offset = (f32(i) + 0.5) / n - 0.5;
        sum += textureSampleLevel(t, s, uv + major * offset, lod);
        if COUNT_TAPS { filter_taps += 1.0; }
    }
    return sum / n;
}

// EWA (Heckbert's elliptical weighted average, with pbrt-v4's anisotropy clamp). The pixel is a
// box, so the ground truth's filter over level 0 is that box mapped into texture space (M = a aᵀ
// + b bᵀ in texels², the footprint's axes) convolved with the bilinear tent (1/6 per axis); EWA
// weighs texels with a Gaussian standing for it (Heckbert's resampling filter: prefilter and
// reconstruction variances add). The Gaussian's variance along an axis of width w is
// EWA_BOX_VARIANCE · w², the one whose frequency response falls to half where the box's does
// (matching the box's variance, w²/12, makes a Gaussian that keeps more of the band past the
// box's cut-off and less below it; measured in docs/filtering.md). A texel of level l is already
// the mean of 2^l × 2^l level-0 texels (variance (4^l - 1) / 12), so the weights at level l
// carry the rest, floored at the tent's 1/6 texel² so a narrow axis still interpolates.

// The covariance of the Gaussian weights at `level`, in that level's texels², as (xx, xy, yy):
// the target's eigenvalues `lambda` (of M, clamped) moved along its unit major axis `e1`.
// An ellipse wider than the level (at the top levels, where the LOD clamps hold the level
// below the footprint's) is cut to the level's size: past one period the weights only repeat
// the same texels, and one lane's thousand taps would hold up its whole SIMD group.
fn ewa_weight_covariance(lambda: vec2<f32>, e1: vec2<f32>, level: i32, side: f32) -> vec3<f32> {
    let scale = exp2(-2.0 * f32(level));
    // The truncated weights have EWA_VARIANCE_FRACTION of their Gaussian's variance.
    var mu = max((lambda * EWA_BOX_VARIANCE + 1.0 / 6.0) * scale - (1.0 - scale) / 12.0, vec2<f32>(1.0 / 6.0)) / EWA_VARIANCE_FRACTION;
    mu = min(mu, vec2<f32>(max(side * side / EWA_RADIUS2, 1.0 / (6.0 * EWA_VARIANCE_FRACTION))));
    // μ1 e1 e1ᵀ + μ2 e2 e2ᵀ with e2 ⟂ e1.
    let d = mu.x - mu.y;
    return vec3<f32>(mu.y + d * e1.x * e1.x, d * e1.x * e1.y, mu.y + d * e1.y * e1.y);
}

// One axis's address mode as straight-line arithmetic, for loops that wrap an index per tap:
// a `switch` on a uniform runs every case under a mask on lavapipe, and `%` lane by lane.
struct AxisWrap {
    n: i32,
    // The mode's period in texels (2n for mirror_repeat; none for the clamps) and its inverse.
    period: f32,
    inv_period: f32,
    mirror: bool,
    border: bool,
}

fn axis_wrap(n: i32, mode: u32) -> AxisWrap {
    let periodic = mode == ADDRESS_REPEAT || mode == ADDRESS_MIRROR_REPEAT;
    let period = f32(select(n, 2 * n, mode == ADDRESS_MIRROR_REPEAT));
    return AxisWrap(n, select(0.0, period, periodic), select(0.0, 1.0 / period, periodic),
                    mode == ADDRESS_MIRROR_REPEAT, mode == ADDRESS_CLAMP_TO_BORDER);
}

// wrap_index's result through AxisWrap (the same for |i| < 2^22): the index, or -1 on the border.
fn wrap_axis(i: i32, w: AxisWrap) -> i32 {
    let x = f32(i);
    var p = i32(x - w.period * floor(x * w.inv_period));
    p = select(p, 2 * w.n - 1 - p, w.mirror && p >= w.n);
    let inside = clamp(p, 0, w.n - 1);
    return select(inside, -1, w.border && inside != p);
}

// One level's Gaussian-weighted sum over the texels inside dᵀ Σ⁻¹ d < EWA_RADIUS², line by
// line along the ellipse's longer extent (so the per-line work — its span solved from the
// quadratic, its wrap — is shared by the most taps); across a line the quadratic form steps by
// finite differences, as in Heckbert's loop. Returns (Σ w·texel, Σ w).
struct Weighted {
    sum: vec4<f32>,
    weight: f32,
}

// EWA's weight at q = dᵀ Σ⁻¹ d / EWA_RADIUS² in [0, 1), from the table.
fn ewa_weight(q: f32) -> f32 {
    return EWA_WEIGHTS[min(u32(max(q, 0.0) * f32(EWA_WEIGHT_COUNT)), EWA_WEIGHT_COUNT - 1u)];
}

fn ewa_level(t: texture_2d<f32>, s: sampler, level: i32, uv: vec2<f32>, cov_in: vec3<f32>, wrap: Wrap) -> Weighted {
    let size_xy = vec2<i32>(textureDimensions(t, level));
    let sizef = vec2<f32>(size_xy);
    let centre_xy = vec2<f32>(reduce_coordinate(uv.x * sizef.x, sizef.x, wrap.mode.x),
                              reduce_coordinate(uv.y * sizef.y, sizef.y, wrap.mode.y)) - 0.5;
    // Inner axis i, outer axis o: the inner one is the longer, x unless y is.
    let swap = cov_in.z > cov_in.x;
    let cov = select(cov_in, cov_in.zyx, swap);
    let centre = select(centre_xy, centre_xy.yx, swap);
    let size = select(size_xy, size_xy.yx, swap);
    let modes = select(wrap.mode, wrap.mode.yx, swap);
    let sizef_io = vec2<f32>(size);
    // Q(d) = A di² + B di do + C do², the inverse covariance scaled so the cut is Q < 1.
    let det = cov.x * cov.z - cov.y * cov.y;
    let k = 1.0 / (det * EWA_RADIUS2);
    let qa = cov.z * k;
    let qb = -2.0 * cov.y * k;
    let qc = cov.x * k;
    let extent = sqrt(cov.z * EWA_RADIUS2);
    let o_lo = i32(ceil(centre.y - extent));
    let o_hi = i32(floor(centre.y + extent));
    var out = Weighted(vec4<f32>(0.0), 0.0);
    for (var o = o_lo; o <= o_hi; o++) {
        let d_o = f32(o) - centre.y;
        // A di² + (B do) di + (C do² - 1) < 0 between the roots.
        let half_b = 0.5 * qb * d_o;
        let disc = half_b * half_b - qa * (qc * d_o * d_o - 1.0);
        if disc <= 0.0 {
            continue;
        }
        let root = sqrt(disc);
        let i_lo = i32(ceil(centre.x + (-half_b - root) / qa));
        let i_hi = i32(floor(centre.x + (-half_b + root) / qa));
        // Two neighbours on a line are one linear tap of the sampler, placed between them by
        // their weights (the sampler applies the address mode and the border colour).
        let outer_coord = (f32(o) + 0.5) / sizef_io.y;
        var di = f32(i_lo) - centre.x;
        var q = (qa * di + qb * d_o) * di + qc * d_o * d_o;
        var dq = qa * (2.0 * di + 1.0) + qb * d_o;
        let ddq = 2.0 * qa;
        for (var i = i_lo; i <= i_hi; i += 2) {
            let w0 = ewa_weight(q);
            q += dq;
            dq += ddq;
            let w1 = select(0.0, ewa_weight(q), i < i_hi);
            q += dq;
            dq += ddq;
            let pair = w0 + w1;
            let inner_coord = (f32(i) + w1 / pair + 0.5) / sizef_io.x;
            let coord = select(vec2<f32>(inner_coord, outer_coord), vec2<f32>(outer_coord, inner_coord), swap);
            out.sum += pair * textureSampleLevel(t, s, coord, f32(level));
            if COUNT_TAPS { filter_taps += 1.0; }
            out.weight += pair;
        }
    }
    return out;
}

// The longer side of a level, in its texels.
fn level_side(t: texture_2d<f32>, level: i32) -> f32 {
    let size = textureDimensions(t, level);
    return f32(max(size.x, size.y));
}

// EWA: the target covariance's major axis is clamped to max_aniso times its minor by
// lengthening the minor (pbrt-v4), and the level is the one where the minor axis spans a few
// texels. One level, not pbrt-v4's blend of two: the weights at a level already carry the
// target's covariance net of the level's box, so the coarser level adds only its coarser
// approximation, and on lavapipe it costs its whole loop in every fragment (measured: without it
// FLIP and PSNR are the same or better on every filtering scene, in 60–75% of the time). A
// footprint under a texel both ways is magnified: the reconstruction kernel, which is what the
// box of the ground truth tends to.
struct EwaShape {
    major2: f32,
    minor2: f32,
    e1: vec2<f32>,
    // The level of detail; EWA reads its floor, level 0 where it reconstructs level 0 instead
    // (magnified, or a footprint with no size), whatever the kernel (the lod view shows it).
    lod: f32,
    magnified: bool,
}

fn ewa_shape(t: texture_2d<f32>, fp: Footprint, max_aniso: f32, bias: f32, lod_min: f32, lod_max: f32) -> EwaShape {
    // M = a aᵀ + b bᵀ and its eigen decomposition (closed form for a symmetric 2×2).
    let m = vec3<f32>(fp.a.x * fp.a.x + fp.b.x * fp.b.x, fp.a.x * fp.a.y + fp.b.x * fp.b.y,
                      fp.a.y * fp.a.y + fp.b.y * fp.b.y);
    let mean = 0.5 * (m.x + m.z);
    let spread = sqrt(0.25 * (m.x - m.z) * (m.x - m.z) + m.y * m.y);
    let major2 = mean + spread;
    // The major axis e1: (λ1 - m.z, m.y) or (m.y, λ1 - m.x), whichever is better conditioned.
    var e1 = select(vec2<f32>(m.y, major2 - m.x), vec2<f32>(major2 - m.z, m.y), m.x >= m.z);
    let e1_len = length(e1);
    e1 = select(vec2<f32>(1.0, 0.0), e1 / e1_len, e1_len > 0.0);
    let aniso = max(max_aniso, 1.0);
    let minor2 = max(mean - spread, major2 / (aniso * aniso));
    // The weights' minor variance at level l stays at or above the floor while
    // 4^l ≤ minor² / 3 + 1; the level is the coarsest such level (a level finer reads four
    // times the texels: measured in docs/filtering.md, it bought little accuracy).
    let lod = clamp_to_levels(clamp(0.5 * log2(minor2 / 3.0 + 1.0) + bias, lod_min, lod_max), t);
    // (The slack keeps a one-texel footprint whose length rounds past 1 on the exact path.)
    let magnified = !(major2 == major2) || major2 <= 1.001;
    return EwaShape(major2, minor2, e1, select(lod, 0.0, magnified), magnified);
}

fn ewa(t: texture_2d<f32>, s: sampler, uv: vec2<f32>, fp: Footprint, max_aniso: f32, bias: f32, lod_min: f32,
       lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let shape = ewa_shape(t, fp, max_aniso, bias, lod_min, lod_max);
    let lod = shape.lod;
    let e1 = shape.e1;
    if kernel != RECON_BILINEAR && (shape.magnified || lod <= 0.0) {
        return reconstruct(t, 0, uv, wrap, kernel);
    }
    // Magnified with the bilinear kernel: one tap of the sampler is that reconstruction (its
    // wrap modes and border are the scene's). On lavapipe every fragment runs this branch's
    // code beside the loop's, so it is kept to one tap (`reconstruct` reads four texels
    // through a wrap `switch` that runs all its cases).
    if shape.magnified {
        return sampled_bilinear(t, s, uv, wrap);
    }
    let level = i32(floor(lod));
    let c = ewa_level(t, s, level, uv, ewa_weight_covariance(vec2<f32>(shape.major2, shape.minor2), e1, level, level_side(t, level)), wrap);
    return c.sum / max(c.weight, 1e-30);
}

// A hash of a pixel and a sample index to [0, 1)², for stratified jitter (PCG-style).
fn jitter(pixel: vec2<u32>, k: u32) -> vec2<f32> {
    var v = pixel.x * 1973u + pixel.y * 9277u + k * 26699u + 0x9E3779B9u;
    v = v * 747796405u + 2891336453u;
    var w = ((v >> ((v >> 28u) + 4u)) ^ v) * 277803737u;
    let a = (w >> 22u) ^ w;
    v = a * 747796405u + 2891336453u;
    w = ((v >> ((v >> 28u) + 4u)) ^ v) * 277803737u;
    let b = (w >> 22u) ^ w;
    return vec2<f32>(f32(a >> 8u), f32(b >> 8u)) / 16777216.0;
}

// The ground truth: n × n stratified samples over the pixel square, each mapped to texture
// space exactly (perspective-correct, from the screen-affine (u/w, v/w, 1/w) and its
// derivatives) and reconstructed bilinearly from level 0 through the sampler (linear
// filters, the scene's wrap modes), averaged in linear light.
fn reference_filter(t: texture_2d<f32>, s: sampler, projective: vec3<f32>, dx: vec3<f32>, dy: vec3<f32>,
                    pixel: vec2<u32>, n: u32) -> vec4<f32> {
    var sum = vec4<f32>(0.0);
    for (var j = 0u; j < n; j++) {
        for (var i = 0u; i < n; i++) {
            let r = (vec2<f32>(f32(i), f32(j)) + jitter(pixel, j * n + i)) / f32(n) - 0.5;
            let p = projective + r.x * dx + r.y * dy;
            sum += textureSampleLevel(t, s, p.xy / p.z, 0.0);
            if COUNT_TAPS { filter_taps += 1.0; }
        }
    }
    return sum / f32(n * n);
}

// RIP map: levels reduced separately along u (i) and v (j), packed in one atlas where level
// (i, j) starts at (Σ_{k<i} max(1, W >> k), Σ_{k<j} max(1, H >> k)). For the levels a texture
// has (n >> k ≥ 1) that sum is closed-form: Σ_{k≥0} ⌊n / 2^k⌋ = 2n - popcount(n), so the part
// below `level` is 2n - popcount(n) - (2m - popcount(m)) with m = n >> level.
fn rip_offset(n: vec2<u32>, level: vec2<u32>) -> vec2<u32> {
    let m = n >> level;
    return 2u * (n - m) + countOneBits(m) - countOneBits(n);
}

// Bilinear within the rip level at `level`: its two columns and two rows are wrapped once each.
fn rip_bilinear(atlas: texture_2d<f32>, base: vec2<u32>, level: vec2<u32>, uv: vec2<f32>, wrap: Wrap) -> vec4<f32> {
    let size = vec2<i32>(max(vec2<u32>(1u), base >> level));
    let origin = vec2<i32>(rip_offset(base, level));
    let sizef = vec2<f32>(size);
    let p = vec2<f32>(reduce_coordinate(uv.x * sizef.x, sizef.x, wrap.mode.x),
                      reduce_coordinate(uv.y * sizef.y, sizef.y, wrap.mode.y)) - 0.5;
    let i = floor(p);
    let f = p - i;
    let ij = vec2<i32>(i);
    // The address mode as straight-line arithmetic (wrap_index's `switch` runs all its cases).
    let wx = axis_wrap(size.x, wrap.mode.x);
    let wy = axis_wrap(size.y, wrap.mode.y);
    let x = vec2<i32>(wrap_axis(ij.x, wx), wrap_axis(ij.x + 1, wx));
    let y = vec2<i32>(wrap_axis(ij.y, wy), wrap_axis(ij.y + 1, wy));
    let top = mix(rip_texel(atlas, origin, x.x, y.x, wrap), rip_texel(atlas, origin, x.y, y.x, wrap), f.x);
    let bottom = mix(rip_texel(atlas, origin, x.x, y.y, wrap), rip_texel(atlas, origin, x.y, y.y, wrap), f.x);
    return mix(top, bottom, f.y);
}

// One texel of a rip level from wrapped indices (-1: the border colour).
fn rip_texel(atlas: texture_2d<f32>, origin: vec2<i32>, x: i32, y: i32, wrap: Wrap) -> vec4<f32> {
    if x < 0 || y < 0 {
        return wrap.border;
    }
    if COUNT_TAPS { filter_taps += 1.0; }
    return textureLoad(atlas, origin + vec2<i32>(x, y), 0);
}

// The level per axis from the footprint's extent along that axis (its bounding box), each
// biased and clamped; the (up to) four nearest rip levels are blended (trilinear in each axis).
// The RIP map's level along u and along v (the lod view shows them).
fn ripmap_lod(base: vec2<u32>, fp: Footprint, bias: f32, lod_min: f32, lod_max: f32) -> vec2<f32> {
    let extent = max(abs(fp.a), abs(fp.b));
    let levels = vec2<f32>(vec2<u32>(32u) - countLeadingZeros(base)) - 1.0;
    let lod = clamp(log2(max(extent, vec2<f32>(1e-20))) + bias, vec2<f32>(lod_min), vec2<f32>(lod_max));
    return select(vec2<f32>(0.0), clamp(lod, vec2<f32>(0.0), levels), lod == lod);
}

fn ripmap(t: texture_2d<f32>, s: sampler, atlas: texture_2d<f32>, uv: vec2<f32>, fp: Footprint, bias: f32,
          lod_min: f32, lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let base = textureDimensions(t, 0);
    let levels = vec2<f32>(vec2<u32>(32u) - countLeadingZeros(base)) - 1.0;
    let lod = ripmap_lod(base, fp, bias, lod_min, lod_max);
    if all(lod <= vec2<f32>(0.0)) {
        // Rip level (0, 0) is level 0: the bilinear kernel is one tap of the sampler (the
        // scene's wrap modes and border), at the coordinate brought into one period.
        if kernel == RECON_BILINEAR {
            return sampled_bilinear(t, s, uv, wrap);
        }
        return reconstruct(t, 0, uv, wrap, kernel);
    }
    let l0 = vec2<u32>(floor(lod));
    let l1 = min(l0 + 1u, vec2<u32>(levels));
    let f = lod - floor(lod);
    // The rip levels with a weight (four, or two or one where a level of detail lies on a
    // level), one per trip of a loop: on lavapipe a SIMD group runs a loop as long as its
    // longest lane and skips one that no lane enters (a magnified group, which returned above),
    // where straight-line code — the four levels as four calls — runs whole in every fragment,
    // magnified or not (measured in docs/filtering.md).
    let nx = select(1u, 2u, f.x > 0.0);
    let count = select(1u, 2u, f.y > 0.0) * nx;
    var out = vec4<f32>(0.0);
    for (var k = 0u; k < count; k++) {
        let i = select(0u, k & 1u, nx == 2u);
        let j = select(k, k >> 1u, nx == 2u);
        let w = select(1.0 - f.x, f.x, i == 1u) * select(1.0 - f.y, f.y, j == 1u);
        out += w * rip_bilinear(atlas, base, vec2<u32>(select(l0.x, l1.x, i == 1u), select(l0.y, l1.y, j == 1u)), uv, wrap);
    }
    return out;
}
