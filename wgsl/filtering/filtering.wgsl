// Texture filters written in the shader: a library of functions (no bindings of its own),
// prepended to scene.wgsl by the engine. Each filter is one small function with its maths in
// view. Wrap modes, border colour and level clamps follow the Vulkan/WebGPU definitions.
//
// Coordinates: uv in [0,1] spans a level; texel (i, j) covers [i, i+1) × [j, j+1) in texel
// units, so its centre is at (i + 0.5, j + 0.5).

// ADDRESS_* (address modes) and RECON_* (reconstruction kernels) are generated from the scene
// format's enums (renderer::scene::wgsl_constants) and prepended by the engine.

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

// An integer texel index near one period, wrapped into 0..n, or -1 for the border colour.
fn wrap_index(i: i32, n: i32, mode: u32) -> i32 {
    switch mode {
        case ADDRESS_REPEAT: { return ((i % n) + n) % n; }
        case ADDRESS_MIRROR_REPEAT: {
            let p = ((i % (2 * n)) + 2 * n) % (2 * n);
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
fn footprint_assembly(t: texture_2d<f32>, s: sampler, uv: vec2<f32>, fp: Footprint, max_aniso: f32,
                      bias: f32, lod_min: f32, lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let la = length(fp.a);
    let lb = length(fp.b);
    let p_max = max(la, lb);
    let p_min = max(min(la, lb), 1e-20);
    // The small shrink keeps an isotropic footprint whose axes differ by rounding at one probe.
    let n = clamp(ceil(p_max / p_min * (1.0 - 1e-4)), 1.0, max(max_aniso, 1.0));
    let lod = clamp_to_levels(clamp(log2(max(p_max / n, 1e-20)) + bias, lod_min, lod_max), t);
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
    }
    return sum / n;
}

// Heckbert's EWA at one level: the Gaussian-weighted mean of the texels inside the ellipse
// Q(x) = A x² + B x y + C y² < 1, whose axes are the footprint's (at that level) widened by one
// texel so the filter never falls below the reconstruction's support (as in pbrt-v4).
fn ewa_level(t: texture_2d<f32>, level: i32, uv: vec2<f32>, fp: Footprint, wrap: Wrap) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(t, level));
    let scale = size / vec2<f32>(textureDimensions(t, 0));
    let a = fp.a * scale;
    let b = fp.b * scale;
    let centre = vec2<f32>(reduce_coordinate(uv.x * size.x, size.x, wrap.mode.x),
                           reduce_coordinate(uv.y * size.y, size.y, wrap.mode.y)) - 0.5;
    var qa = a.y * a.y + b.y * b.y + 1.0;
    var qb = -2.0 * (a.x * a.y + b.x * b.y);
    var qc = a.x * a.x + b.x * b.x + 1.0;
    let f = qa * qc - qb * qb * 0.25;
    qa /= f;
    qb /= f;
    qc /= f;
    // The ellipse's bounding box: |x| ≤ 2 sqrt(C / det'), |y| ≤ 2 sqrt(A / det'), det' = 4AC - B².
    let det = 4.0 * qa * qc - qb * qb;
    let half_extent = 2.0 * vec2<f32>(sqrt(qc / det), sqrt(qa / det));
    let lo = vec2<i32>(ceil(centre - half_extent));
    let hi = vec2<i32>(floor(centre + half_extent));
    var sum = vec4<f32>(0.0);
    var weight = 0.0;
    // The eccentricity clamp bounds the box; the cap keeps a broken footprint from hanging the GPU.
    let cap = 4096;
    var visited = 0;
    for (var y = lo.y; y <= hi.y && visited < cap; y++) {
        for (var x = lo.x; x <= hi.x && visited < cap; x++) {
            visited++;
            let d = vec2<f32>(f32(x), f32(y)) - centre;
            let r2 = qa * d.x * d.x + qb * d.x * d.y + qc * d.y * d.y;
            if r2 < 1.0 {
                // Gaussian exp(-α r²) with α = 2, shifted to reach 0 at the ellipse's edge.
                let w = exp(-2.0 * r2) - exp(-2.0);
                sum += w * fetch_texel(t, level, vec2<i32>(x, y), wrap);
                weight += w;
            }
        }
    }
    if weight <= 0.0 {
        return fetch_texel(t, level, vec2<i32>(floor(centre + 0.5)), wrap);
    }
    return sum / weight;
}

// EWA: clamp the ellipse's eccentricity to max_aniso by lengthening its minor axis, choose the
// level where the minor axis spans about one texel, and blend the two nearest levels.
fn ewa(t: texture_2d<f32>, uv: vec2<f32>, fp_in: Footprint, max_aniso: f32, bias: f32, lod_min: f32,
       lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    var major = fp_in.a;
    var minor = fp_in.b;
    if length(minor) > length(major) {
        major = fp_in.b;
        minor = fp_in.a;
    }
    let major_len = length(major);
    var minor_len = length(minor);
    let aniso = max(max_aniso, 1.0);
    if minor_len * aniso < major_len && minor_len > 0.0 {
        minor *= major_len / (aniso * minor_len);
        minor_len = major_len / aniso;
    } else if minor_len <= 0.0 {
        // A degenerate footprint (a line): give it the clamped width across the major axis.
        minor = vec2<f32>(-major.y, major.x) / aniso;
        minor_len = major_len / aniso;
    }
    let lod = clamp_to_levels(clamp(log2(max(minor_len, 1e-20)) + bias, lod_min, lod_max), t);
    if lod <= 0.0 && kernel != RECON_BILINEAR {
        return reconstruct(t, 0, uv, wrap, kernel);
    }
    let fp = Footprint(major, minor);
    let l0 = i32(floor(lod));
    let frac = lod - f32(l0);
    let top = i32(textureNumLevels(t)) - 1;
    let c0 = ewa_level(t, l0, uv, fp, wrap);
    if frac <= 0.0 || l0 >= top {
        return c0;
    }
    return mix(c0, ewa_level(t, l0 + 1, uv, fp, wrap), frac);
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
        }
    }
    return sum / f32(n * n);
}

// RIP map: levels reduced separately along u (i) and v (j), packed in one atlas where level
// (i, j) starts at (Σ_{k<i} max(1, W >> k), Σ_{k<j} max(1, H >> k)).
fn rip_offset(n: u32, level: u32) -> u32 {
    var offset = 0u;
    for (var k = 0u; k < level; k++) {
        offset += max(1u, n >> k);
    }
    return offset;
}

// One texel of the rip level at `origin` in the atlas, `size` texels large, wrapped.
fn rip_fetch(atlas: texture_2d<f32>, origin: vec2<i32>, size: vec2<i32>, ij: vec2<i32>, wrap: Wrap) -> vec4<f32> {
    let x = wrap_index(ij.x, size.x, wrap.mode.x);
    let y = wrap_index(ij.y, size.y, wrap.mode.y);
    if x < 0 || y < 0 {
        return wrap.border;
    }
    return textureLoad(atlas, origin + vec2<i32>(x, y), 0);
}

fn rip_bilinear(atlas: texture_2d<f32>, base: vec2<u32>, level: vec2<u32>, uv: vec2<f32>, wrap: Wrap) -> vec4<f32> {
    let size = vec2<i32>(max(vec2<u32>(1u), base >> level));
    let origin = vec2<i32>(i32(rip_offset(base.x, level.x)), i32(rip_offset(base.y, level.y)));
    let sizef = vec2<f32>(size);
    let p = vec2<f32>(reduce_coordinate(uv.x * sizef.x, sizef.x, wrap.mode.x),
                      reduce_coordinate(uv.y * sizef.y, sizef.y, wrap.mode.y)) - 0.5;
    let i = floor(p);
    let f = p - i;
    let ij = vec2<i32>(i);
    let top = mix(rip_fetch(atlas, origin, size, ij, wrap), rip_fetch(atlas, origin, size, ij + vec2<i32>(1, 0), wrap), f.x);
    let bottom = mix(rip_fetch(atlas, origin, size, ij + vec2<i32>(0, 1), wrap), rip_fetch(atlas, origin, size, ij + vec2<i32>(1, 1), wrap), f.x);
    return mix(top, bottom, f.y);
}

// The level per axis from the footprint's extent along that axis (its bounding box), each
// biased and clamped; the four nearest rip levels are blended (trilinear in each axis).
fn ripmap(t: texture_2d<f32>, atlas: texture_2d<f32>, uv: vec2<f32>, fp: Footprint, bias: f32, lod_min: f32,
          lod_max: f32, wrap: Wrap, kernel: u32) -> vec4<f32> {
    let base = textureDimensions(t, 0);
    let extent = max(abs(fp.a), abs(fp.b));
    let levels = vec2<f32>(vec2<u32>(32u) - countLeadingZeros(base)) - 1.0;
    var lod = clamp(log2(max(extent, vec2<f32>(1e-20))) + bias, vec2<f32>(lod_min), vec2<f32>(lod_max));
    lod = select(vec2<f32>(0.0), clamp(lod, vec2<f32>(0.0), levels), lod == lod);
    if all(lod <= vec2<f32>(0.0)) && kernel != RECON_BILINEAR {
        return reconstruct(t, 0, uv, wrap, kernel);
    }
    let l0 = vec2<u32>(floor(lod));
    let l1 = min(l0 + 1u, vec2<u32>(levels));
    let f = lod - floor(lod);
    let c00 = rip_bilinear(atlas, base, l0, uv, wrap);
    let c10 = rip_bilinear(atlas, base, vec2<u32>(l1.x, l0.y), uv, wrap);
    let c01 = rip_bilinear(atlas, base, vec2<u32>(l0.x, l1.y), uv, wrap);
    let c11 = rip_bilinear(atlas, base, l1, uv, wrap);
    return mix(mix(c00, c10, f.x), mix(c01, c11, f.x), f.y);
}
