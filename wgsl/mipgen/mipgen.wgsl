// Mip generation: one dispatch makes level n+1 from level n (renderer/gpu/src/techniques/mipgen/mod.rs drives it).
//
// The filter is separable and table-driven. For each output column and row the tables give
// the first input texel, the tap count and the weights; they are made on the CPU by
// `image::mips::mip_weights` (renderer/cpu/src/image/mips.rs) -- box with the 3-tap polyphase weights for
// odd sizes, or Lanczos-3 on the same polyphase positions -- the very tables the CPU reference
// applies, so the weights have one home and GPU and CPU differ only in float rounding.
//
// Two entry points apply the same tables in the CPU's order of operations (for each vertical
// tap, the horizontal sum first), with no global intermediate between rows and columns:
// - `downsample_direct` (box): each invocation makes one output texel from all its taps.
// - `downsample_tiled` (Lanczos-3): each workgroup makes an 8×8 tile of the output; it fetches
//   and decodes every input texel the tile reaches into workgroup memory once (12×12 direct
//   taps at a stride of 2 would fetch each texel 36 times), filters those rows horizontally
//   into a strip, then each invocation filters its column of the strip vertically.
// Measured on lavapipe (mipgen.rs, where the pipeline is chosen): direct is faster for box's
// 2×2 taps (the workgroup barriers cost more than they save), tiled 3-4× faster for Lanczos-3.
//
// Precision, and why the 8-bit texels are written through a buffer:
// - Level n+1 is made from the float (f32, linear light) values of level n, kept in a
//   ping-pong pair of storage buffers (`src`, `dst`), not from level n's 8-bit texels: the
//   CPU reference does the same, and re-reading quantised levels lets rounding errors pile up
//   level after level. Measured (mipgen.rs, quantised_chain_drifts_from_the_float_chain): a
//   chain that re-reads 8-bit levels is up to 2/255 off the float chain on a 1024² sRGB
//   gradient and differs in 2-4% of all bytes on photos and noise; this shader's chain
//   differs from the CPU's in 1 byte of the 556 k compared, by 1/255
//   (gpu_and_cpu_chains_agree_within_one_level). The price is two float buffers of 16 B a
//   texel for levels 1 and 2, 1.25× level 0's 8-bit bytes, freed after the upload.
// - Level 0 is read through an rgba8unorm view of the texture (its raw bytes) and decoded with
//   a table made by `texture::srgb_to_linear` (`lut`), not through the rgba8unorm-srgb view:
//   llvmpipe's sampler-side sRGB decode is an approximation (up to 1.6e-3 off, see
//   tests/test_texel_exact.py), and the table decodes exactly as the CPU does.
// - Each output level is encoded to 8 bits here (sRGB by a pow guess checked against the 255
//   thresholds srgb_to_linear((k + ½)/255), linear by rounding half up, both exactly the CPU's
//   `to_unorm8(linear_to_srgb(v))` up to float rounding) and written as packed u32s to
//   `packed`, which mipgen.rs copies into the texture's levels. wgpu allows no storage binding
//   on rgba8unorm-srgb (wgpu-types' `guaranteed_format_features`: attachment only), and a
//   float written to an rgba8unorm storage view is converted with implementation-defined
//   rounding (Vulkan: "should" round to nearest), so a buffer and a copy keep the texture's
//   format and the rounding exactly defined, at the cost of one buffer the size of the chain
//   and the copies: about 1 ms of a 1024² chain's 90-400 ms (measured by submitting them
//   apart from the dispatches).

struct Level {
    src_size: vec2<u32>,
    dst_size: vec2<u32>,
    // Offsets (in u32 words) of this level's horizontal and vertical tables in `taps`.
    taps_x: u32,
    taps_y: u32,
    // Where this level's texels start in `packed`, and its row pitch, in u32 words.
    out_offset: u32,
    out_row: u32,
    // 1: read level 0 from `base` (8-bit decoded through `lut`, other formats as they are);
    // 0: read `src`.
    from_texture: u32,
    srgb: u32,
    // How the texture stores texels, and so how levels are clamped and packed: FORMAT_*.
    format: u32,
    _pad: u32,
}

// The texture's format (mipgen.rs, `PackedFormat`). RGBA8 levels are one packed u32 a texel,
// encoded exactly as the CPU does; 16-bit levels two (pack2x16unorm rounds to nearest, halves
// up, as the CPU does; pack2x16float's rounding is the implementation's), float32 four. Float
// levels are clamped to [0, infinity) rather than [0, 1]: their values above 1 are light.
const FORMAT_RGBA8: u32 = 0u;
const FORMAT_RGBA16_UNORM: u32 = 1u;
const FORMAT_RGBA16_FLOAT: u32 = 2u;
const FORMAT_RGBA32_FLOAT: u32 = 3u;
const HALF_MAX: f32 = 65504.0;

@group(0) @binding(0) var<uniform> lv: Level;
@group(0) @binding(1) var base: texture_2d<f32>;
@group(0) @binding(2) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;
// Per output texel t of an axis, at table + 3t: first input index, tap count, and the word
// offset of its weights (f32 bits) in this same array.
@group(0) @binding(4) var<storage, read> taps: array<u32>;
// [0, 256): sRGB decode of k/255; [256, 512): k/255; [512, 767): the sRGB encode thresholds.
@group(0) @binding(5) var<storage, read> lut: array<f32>;
@group(0) @binding(6) var<storage, read_write> packed: array<u32>;

const TILE: u32 = 8u;
// Input rows (and columns) one tile may reach: a side of n < 17 has at most n, a longer one
// spans at most 13·s + 1 ≤ 28 (7 output spacings of s ≤ 17/8 input texels, plus Lanczos-3's
// reach of 3s either side); mipgen.rs checks every level's tables against this bound before
// dispatching. 28 keeps both workgroup arrays within WebGPU's default 16 KiB.
const SPAN: u32 = 28u;
const LINEAR_LUT: u32 = 256u;
const ENCODE_LUT: u32 = 512u;

// The tile's input texels, decoded: rows [row0, row0 + nrows) × columns [col0, col0 + ncols).
var<workgroup> inputs: array<vec4<f32>, 784>; // SPAN × SPAN
// The horizontally filtered rows: SPAN rows × the tile's TILE output columns.
var<workgroup> strip: array<vec4<f32>, 224>; // SPAN × TILE

fn decode(c: vec4<f32>) -> vec4<f32> {
    // The view's unorm values are k/255 up to rounding: recover k, then look it up.
    let k = vec4<u32>(round(clamp(c, vec4(0.0), vec4(1.0)) * 255.0));
    let colour = select(LINEAR_LUT, 0u, lv.srgb != 0u);
    return vec4(lut[colour + k.x], lut[colour + k.y], lut[colour + k.z], lut[LINEAR_LUT + k.w]);
}

fn fetch(x: u32, y: u32) -> vec4<f32> {
    if lv.from_texture != 0u {
        let c = textureLoad(base, vec2<i32>(i32(x), i32(y)), 0);
        if lv.format == FORMAT_RGBA8 {
            return decode(c);
        }
        return c;
    }
    return src[y * lv.src_size.x + x];
}

// round(v × 255) with halves rounded up, as Rust's f32::round does for v ≥ 0.
fn unorm8(v: f32) -> u32 {
    let x = v * 255.0;
    let f = floor(x);
    return u32(f) + u32(x - f >= 0.5);
}

// The 8-bit sRGB code of linear v: the k with threshold(k - 1) ≤ v < threshold(k), where
// threshold(k) = srgb_to_linear((k + ½)/255). The transfer function gives a first guess
// (the GPU's pow is approximate); the thresholds then decide, so the result is exact.
fn srgb8(v: f32) -> u32 {
    let e = select(1.055 * pow(v, 1.0 / 2.4) - 0.055, 12.92 * v, v <= 0.0031308);
    var k = u32(clamp(e * 255.0 + 0.5, 0.0, 255.0));
    while k > 0u && v < lut[ENCODE_LUT + k - 1u] {
        k -= 1u;
    }
    while k < 255u && v >= lut[ENCODE_LUT + k] {
        k += 1u;
    }
    return k;
}

fn encode(v: vec4<f32>) -> u32 {
    var rgb: vec3<u32>;
    if lv.srgb != 0u {
        rgb = vec3(srgb8(v.x), srgb8(v.y), srgb8(v.z));
    } else {
        rgb = vec3(unorm8(v.x), unorm8(v.y), unorm8(v.z));
    }
    return rgb.x | (rgb.y << 8u) | (rgb.z << 16u) | (unorm8(v.w) << 24u);
}

// The level's range: [0, 1] for unorm texels, [0, infinity) for float ones.
fn limit(acc: vec4<f32>) -> vec4<f32> {
    if lv.format == FORMAT_RGBA16_FLOAT || lv.format == FORMAT_RGBA32_FLOAT {
        return max(acc, vec4(0.0));
    }
    return clamp(acc, vec4(0.0), vec4(1.0));
}

// Output texel (x, y) of this level into `packed`, in the texture's format.
fn store(x: u32, y: u32, v: vec4<f32>) {
    switch lv.format {
        case FORMAT_RGBA16_UNORM: {
            let at = lv.out_offset + y * lv.out_row + 2u * x;
            packed[at] = pack2x16unorm(v.xy);
            packed[at + 1u] = pack2x16unorm(v.zw);
        }
        case FORMAT_RGBA16_FLOAT: {
            let at = lv.out_offset + y * lv.out_row + 2u * x;
            let h = min(v, vec4(HALF_MAX));
            packed[at] = pack2x16float(h.xy);
            packed[at + 1u] = pack2x16float(h.zw);
        }
        case FORMAT_RGBA32_FLOAT: {
            let at = lv.out_offset + y * lv.out_row + 4u * x;
            packed[at] = bitcast<u32>(v.x);
            packed[at + 1u] = bitcast<u32>(v.y);
            packed[at + 2u] = bitcast<u32>(v.z);
            packed[at + 3u] = bitcast<u32>(v.w);
        }
        default: {
            packed[lv.out_offset + y * lv.out_row + x] = encode(v);
        }
    }
}

// An axis's taps for output t: (first input, count, offset of the weights).
fn taps_of(table: u32, t: u32) -> vec3<u32> {
    return vec3(taps[table + 3u * t], taps[table + 3u * t + 1u], taps[table + 3u * t + 2u]);
}

@compute @workgroup_size(8, 8)
fn downsample_tiled(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) li: vec3<u32>, @builtin(local_invocation_index) index: u32) {
    let x = wg.x * TILE + li.x;
    let y = wg.y * TILE + li.y;
    // The input texels this tile's taps reach: columns [col0, col0 + ncols), rows
    // [row0, row0 + nrows) (taps are contiguous and move forward with the output).
    let x0 = wg.x * TILE;
    let y0 = wg.y * TILE;
    let x_last = taps_of(lv.taps_x, min(x0 + TILE - 1u, lv.dst_size.x - 1u));
    let y_last = taps_of(lv.taps_y, min(y0 + TILE - 1u, lv.dst_size.y - 1u));
    let col0 = taps[lv.taps_x + 3u * x0];
    let row0 = taps[lv.taps_y + 3u * y0];
    let ncols = min(x_last.x + x_last.y - col0, SPAN);
    let nrows = min(y_last.x + y_last.y - row0, SPAN);

    // Each input texel once: fetched and decoded into workgroup memory.
    for (var i = index; i < nrows * ncols; i += TILE * TILE) {
        inputs[(i / ncols) * SPAN + i % ncols] = fetch(col0 + i % ncols, row0 + i / ncols);
    }
    workgroupBarrier();

    // Horizontal: this invocation's output column on every TILE-th input row (rows first, as
    // the CPU does). Columns beyond the edge repeat the last one; they are never written.
    let hx = taps_of(lv.taps_x, min(x, lv.dst_size.x - 1u));
    for (var r = li.y; r < nrows; r += TILE) {
        var acc = vec4(0.0);
        for (var t = 0u; t < hx.y; t++) {
            acc += inputs[r * SPAN + hx.x + t - col0] * bitcast<f32>(taps[hx.z + t]);
        }
        strip[r * TILE + li.x] = acc;
    }
    workgroupBarrier();

    // Vertical, then clamp (a no-op for box), keep the float level and write the stored one.
    if x < lv.dst_size.x && y < lv.dst_size.y {
        let hy = taps_of(lv.taps_y, y);
        var acc = vec4(0.0);
        for (var t = 0u; t < hy.y; t++) {
            acc += strip[(hy.x + t - row0) * TILE + li.x] * bitcast<f32>(taps[hy.z + t]);
        }
        let v = limit(acc);
        dst[y * lv.dst_size.x + x] = v;
        store(x, y, v);
    }
}

// The same filter without workgroup memory: each invocation makes one output texel from all
// its taps (for each vertical tap, the horizontal sum first: the CPU's order of operations).
@compute @workgroup_size(8, 8)
fn downsample_direct(@builtin(global_invocation_id) id: vec3<u32>) {
    let x = id.x;
    let y = id.y;
    if x >= lv.dst_size.x || y >= lv.dst_size.y {
        return;
    }
    let hx = taps_of(lv.taps_x, x);
    let hy = taps_of(lv.taps_y, y);
    var acc = vec4(0.0);
    for (var ty = 0u; ty < hy.y; ty++) {
        var row = vec4(0.0);
        for (var tx = 0u; tx < hx.y; tx++) {
            row += fetch(hx.x + tx, hy.x + ty) * bitcast<f32>(taps[hx.z + tx]);
        }
        acc += row * bitcast<f32>(taps[hy.z + ty]);
    }
    let v = limit(acc);
    dst[y * lv.dst_size.x + x] = v;
    store(x, y, v);
}
