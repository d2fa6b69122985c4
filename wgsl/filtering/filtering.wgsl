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

// EWA: Heckbert's resampling filter — the pixel's prefilter mapped into texture space by the
// footprint's local affine map J = [a b] (the images of the pixel's x and y steps, in level-0
// texels), convolved with the texture's reconstruction, and summed over the texels of one mip
// level — with pbrt-v4's anisotropy clamp and the level chosen by the minor axis. Heckbert's EWA
// takes a Gaussian for the prefilter (an ellipse in texture space); here the prefilter is the
// pixel's own box, the ground truth's filter, evaluated where it is separable: at a texel d
// (relative to the sample, in level texels) its pixel coordinates are p = J⁻¹ d, and its weight
// is f_x(p.x) f_y(p.y), each factor the unit box convolved with a tent along that pixel axis.
// No Gaussian's width reaches the box's accuracy: measured in docs/filtering.md
// (#ewa-against-the-box), the best Gaussian stays at 1.33× footprint assembly's FLIP on the
// grazing checker, the box weight 0.97×.
//
// The tent stands for what the texels add to the box. The ground truth reconstructs level 0
// with the bilinear tent (variance 1/6 texel² per axis); a texel of level l is already the mean
// of 2^l × 2^l level-0 texels (variance (4^l − 1)/12); the tent carries the rest, floored at
// 1/12 level texel² so that the discrete sum still interpolates (a level texel's own box). Where
// the level's box is wider than the bilinear tent (level ≥ 1), the box narrows so that box,
// tent and level together keep the variance of the pixel box convolved with the bilinear tent.
// Each axis's variance is taken along its pixel axis (the tent's projection onto it): the
// weight stays separable in pixel coordinates, which is what makes it the box.

// The narrowest box, in pixels²: reached only where a clamp holds the level above the footprint's
// (lod_min_clamp, a positive bias), whose texels then outweigh the box; the tent filters alone.
const EWA_MIN_BOX_WIDTH2: f32 = 0.0625;

// Where the anisotropy clamp binds, the minor axis it lengthens spans at least this many level
// texels. The box weight is separable along the pixel's axes, so the reconstruction tent is
// spread along them by J⁻¹; a clamped footprint whose minor axis is under a texel (a 1D texture,
// a grazing line) has a J⁻¹ large enough to spread the tent along the major axis too (the 1D
// stripes' error 0.088 at 30°, against trilinear's 0.056). Two texels: 0.0088 (one: 0.029).
const EWA_CLAMPED_MINOR: f32 = 2.0;

// The pixel box's weight at one level: texel offsets to scaled pixel coordinates, in which a
// tent has half-width 1, and the box's half-widths in those units.
struct PixelBox {
    // Scaled pixel coordinates per level texel along x (column 0) and y (column 1).
    to_pixel: mat2x2<f32>,
    half_width: vec2<f32>,
    // The texels it reaches, around the sample, along x and y.
    extent: vec2<f32>,
}

// One factor per pixel axis of the box convolved with the unit tent, at scaled coordinate q:
// the tent's CDF at the box's two edges (times 2; the scale cancels in the normalisation).
fn pixel_box_weight(q: vec2<f32>, half_width: vec2<f32>) -> f32 {
    let hi = clamp(q + half_width, vec2<f32>(-1.0), vec2<f32>(1.0));
    let lo = clamp(q - half_width, vec2<f32>(-1.0), vec2<f32>(1.0));
    let f = hi * (2.0 - abs(hi)) - lo * (2.0 - abs(lo));
    return f.x * f.y;
}

// The box of a footprint J (columns a, b in level-0 texels, already clamped) at `level`.
fn pixel_box(t: texture_2d<f32>, level: i32, jac: mat2x2<f32>) -> PixelBox {
    let scale = exp2(-f32(level));
    let scale2 = scale * scale;
    // A footprint wider than the level (at the top levels, where the LOD clamps hold the level
    // below the footprint's) is cut to the level's size: past one period the weights only
    // repeat the same texels, and one lane's thousand taps would hold up its whole SIMD group.
    let side = level_side(t, level);
    let j = jac * scale;
    let box_reach = 0.5 * (abs(j[0]) + abs(j[1]));
    let jl = j * min(1.0, 0.5 * side / max(max(box_reach.x, box_reach.y), 1e-30));
    let inv = mat2x2<f32>(vec2<f32>(jl[1].y, -jl[0].y), vec2<f32>(-jl[1].x, jl[0].x)) * (1.0 / determinant(jl));
    // Pixels² per level texel² along each pixel axis (the rows of J⁻¹).
    let r2 = vec2<f32>(inv[0].x * inv[0].x + inv[1].x * inv[1].x, inv[0].y * inv[0].y + inv[1].y * inv[1].y);
    // The tent's variance in level texels², and its half-width in pixels (variance h²/6).
    let tent = max(scale2 / 6.0 - (1.0 - scale2) / 12.0, 1.0 / 12.0);
    let h2 = 6.0 * tent * r2;
    let inv_h = inverseSqrt(h2);
    // Box width² (pixels²) so that width²/12 + h²/6 + the level's box = 1/12 + the bilinear tent.
    let width2 = max(1.0 + (3.0 * scale2 - 1.0) * r2 - 2.0 * h2, vec2<f32>(EWA_MIN_BOX_WIDTH2));
    // The box's half-width in the tent's half-widths; how far the weight reaches, in pixels.
    let half_width = 0.5 * sqrt(width2 * inv_h * inv_h);
    let reach = (half_width + 1.0) * (h2 * inv_h);
    let to_pixel = mat2x2<f32>(inv[0] * inv_h, inv[1] * inv_h);
    return PixelBox(to_pixel, half_width, reach.x * abs(jl[0]) + reach.y * abs(jl[1]));
}

// One level's box-weighted sum over the texels the box reaches, two lines at a time along its
// longer extent (so the per-line work — where a line enters and leaves the box's
// parallelogram — is shared by the most taps); along a line the scaled pixel coordinates step
// by one column of J⁻¹. A 2 × 2 block of texels is one bilinear tap of the sampler, placed at
// the block's weighted centre (the sampler applies the address mode and the border colour): it
// keeps the block's weight and its centroid, and drops only the part of the weights that is not
// a product of one weight per axis (measured: FLIP within 0.0002 of one tap per texel pair). On
// lavapipe a loop's body runs at least once per trip of the loop around it, empty or not, so
// halving the lines halves that floor too (measured in docs/filtering.md).
// Returns (Σ w·texel, Σ w).
struct Weighted {
    sum: vec4<f32>,
    weight: f32,
}

// The texels (first, last) of one line that the support |q| < reach can hold.
fn line_span(q0: vec2<f32>, reach: vec2<f32>, inv_step: vec2<f32>, extent: f32, centre: f32) -> vec2<i32> {
    let ta = (-reach - q0) * inv_step;
    let tb = (reach - q0) * inv_step;
    let d_lo = max(max(min(ta.x, tb.x), min(ta.y, tb.y)), -extent - 1.0);
    let d_hi = min(min(max(ta.x, tb.x), max(ta.y, tb.y)), extent + 1.0);
    return vec2<i32>(i32(ceil(centre + d_lo)), i32(floor(centre + d_hi)));
}

fn ewa_level(t: texture_2d<f32>, s: sampler, level: i32, uv: vec2<f32>, pb: PixelBox, wrap: Wrap) -> Weighted {
    let size_xy = vec2<i32>(textureDimensions(t, level));
    let sizef = vec2<f32>(size_xy);
    let centre_xy = vec2<f32>(reduce_coordinate(uv.x * sizef.x, sizef.x, wrap.mode.x),
                              reduce_coordinate(uv.y * sizef.y, sizef.y, wrap.mode.y)) - 0.5;
    // Inner axis i, outer axis o: the inner one is the longer, x unless y is.
    let swap = pb.extent.y > pb.extent.x;
    let centre = select(centre_xy, centre_xy.yx, swap);
    let sizef_io = select(sizef, sizef.yx, swap);
    let extent = select(pb.extent, pb.extent.yx, swap);
    let step_i = select(pb.to_pixel[0], pb.to_pixel[1], swap);
    let step_o = select(pb.to_pixel[1], pb.to_pixel[0], swap);
    // Where a line enters and leaves the support |q| < half_width + 1, per pixel axis: a step
    // that does not move an axis gets a tiny one of its sign, so that axis bounds nothing (or
    // everything, off the support).
    let reach = pb.half_width + 1.0;
    let tiny = vec2<f32>(1e-20);
    let inv_step = 1.0 / select(step_i, select(tiny, -tiny, step_i < vec2<f32>(0.0)), abs(step_i) < tiny);
    let o_lo = i32(ceil(centre.y - extent.y));
    let o_hi = i32(floor(centre.y + extent.y));
    var out = Weighted(vec4<f32>(0.0), 0.0);
    for (var o = o_lo; o <= o_hi; o += 2) {
        let q0 = step_o * (f32(o) - centre.y);
        let span0 = line_span(q0, reach, inv_step, extent.x, centre.x);
        let span1 = line_span(q0 + step_o, reach, inv_step, extent.x, centre.x);
        let empty0 = span0.y < span0.x;
        let empty1 = span1.y < span1.x;
        let i_lo = select(select(min(span0.x, span1.x), span0.x, empty1), span1.x, empty0);
        let i_hi = select(select(max(span0.y, span1.y), span0.y, empty1), span1.y, empty0);
        let outer_coord = f32(o) + 0.5;
        var q = q0 + step_i * (f32(i_lo) - centre.x);
        for (var i = i_lo; i <= i_hi; i += 2) {
            let w00 = pixel_box_weight(q, pb.half_width);
            let w01 = pixel_box_weight(q + step_o, pb.half_width);
            q += step_i;
            let w10 = pixel_box_weight(q, pb.half_width);
            let w11 = pixel_box_weight(q + step_o, pb.half_width);
            q += step_i;
            let quad = w00 + w01 + w10 + w11;
            let f = vec2<f32>(w10 + w11, w01 + w11) / max(quad, 1e-30);
            let io = (vec2<f32>(f32(i), outer_coord) + f + vec2<f32>(0.5, 0.0)) / sizef_io;
            let coord = select(io, io.yx, swap);
            out.sum += quad * textureSampleLevel(t, s, coord, f32(level));
            if COUNT_TAPS { filter_taps += 1.0; }
            out.weight += quad;
        }
    }
    return out;
}

// The longer side of a level, in its texels.
fn level_side(t: texture_2d<f32>, level: i32) -> f32 {
    let size = textureDimensions(t, level);
    return f32(max(size.x, size.y));
}

// EWA's shape: M = J Jᵀ's axes, the minor one lengthened to the major over max_aniso (pbrt-v4),
// and the level, the coarsest where the minor axis still spans a few texels. One level, not
// pbrt-v4's blend of two: the weights at a level already carry the target's variance net of
// the level's box, so the coarser level adds only its coarser approximation, and on lavapipe it
// costs its whole loop in every fragment (measured: without it FLIP and PSNR are the same or
// better on every filtering scene, in 60–75% of the time). A footprint under a texel both ways
// is magnified: the reconstruction kernel, which is what the box of the ground truth tends to.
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
    // The level is the coarsest where 4^l ≤ minor² / 3 + 1, so the minor axis spans at least
    // √3 of its texels (a level finer reads four times the texels: measured in
    // docs/filtering.md, it bought little accuracy; half a level coarser lost it).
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
    // The clamp as a change of J: its minor singular value raised to the clamped minor axis (and,
    // where the clamp binds, to EWA_CLAMPED_MINOR level texels),
    // J + (√minor2 − |Jᵀe2|) e2 v2ᵀ with v2 the unit pixel direction J maps onto e2 (across Jᵀe1
    // where J has rank 1: the small term, which turns v2 by under 1e-6 / |Jᵀe2| of Jᵀe1's
    // length elsewhere), so that J Jᵀ is the clamped M.
    var jac = mat2x2<f32>(fp.a, fp.b);
    let e2 = vec2<f32>(-e1.y, e1.x);
    let across = e2 * jac;
    let along = e1 * jac;
    let v2 = normalize(across + 1e-6 * vec2<f32>(-along.y, along.x));
    let minor = length(across);
    let clamped = sqrt(shape.minor2);
    let minor_target = select(minor, max(clamped, EWA_CLAMPED_MINOR * exp2(f32(level))), clamped > minor * 1.001);
    jac += (minor_target - minor) * mat2x2<f32>(e2 * v2.x, e2 * v2.y);
    let c = ewa_level(t, s, level, uv, pixel_box(t, level, jac), wrap);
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
