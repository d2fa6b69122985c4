// Mip generation: one dispatch makes level n+1 from level n (renderer/src/mipgen.rs drives it).
//
// The filter is separable and table-driven. For each output column and row the tables give
// the first input texel, the tap count and the weights; they are made on the CPU by
// `texture::mip_weights` (renderer/src/texture.rs) -- box with the 3-tap polyphase weights for
// odd sizes, or Lanczos-3 on the same polyphase positions -- the very tables the CPU reference
// applies, so the weights have one home and GPU and CPU differ only in float rounding.
//
// Each workgroup makes an 8×8 tile of the output: first every input row the tile's vertical
// taps reach is filtered horizontally into workgroup memory (rows first, as the CPU does),
// then each invocation filters its column of that strip vertically. No global intermediate.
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
// - Each output level is encoded to 8 bits here (sRGB by a binary search over the 255
//   thresholds srgb_to_linear((k + ½)/255), linear by rounding half up, both exactly the CPU's
//   `to_unorm8(linear_to_srgb(v))` up to float rounding) and written as packed u32s to
//   `packed`, which mipgen.rs copies into the texture's levels. wgpu allows no storage binding
//   on rgba8unorm-srgb (wgpu-types' `guaranteed_format_features`: attachment only), and a
//   float written to an rgba8unorm storage view is converted with implementation-defined
//   rounding (Vulkan: "should" round to nearest), so a buffer and a copy keep the texture's
//   format and the rounding exactly defined, at the cost of one buffer the size of the chain.

struct Level {
    src_size: vec2<u32>,
    dst_size: vec2<u32>,
    // Offsets (in u32 words) of this level's horizontal and vertical tables in `taps`.
    taps_x: u32,
    taps_y: u32,
    // Where this level's texels start in `packed`, and its row pitch, in u32 words.
    out_offset: u32,
    out_row: u32,
    // 1: read level 0 from `base` (8-bit, decoded through `lut`); 0: read `src`.
    from_texture: u32,
    srgb: u32,
    _pad: vec2<u32>,
}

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
// Input rows one tile may reach: a side of n < 17 has at most n rows, a longer one spans
// 7 output rows × at most 17/8 input rows + Lanczos-3's 13 taps ≈ 28; mipgen.rs checks
// every level's tables against this bound before dispatching.
const MAX_ROWS: u32 = 64u;
const LINEAR_LUT: u32 = 256u;
const ENCODE_LUT: u32 = 512u;

var<workgroup> strip: array<vec4<f32>, 512>; // MAX_ROWS × TILE

fn decode(c: vec4<f32>) -> vec4<f32> {
    // The view's unorm values are exactly k/255 up to rounding: recover k, then look it up.
    let k = vec4<u32>(round(clamp(c, vec4(0.0), vec4(1.0)) * 255.0));
    let colour = select(LINEAR_LUT, 0u, lv.srgb != 0u);
    return vec4(lut[colour + k.x], lut[colour + k.y], lut[colour + k.z], lut[LINEAR_LUT + k.w]);
}

fn fetch(x: u32, y: u32) -> vec4<f32> {
    if lv.from_texture != 0u {
        return decode(textureLoad(base, vec2<i32>(i32(x), i32(y)), 0));
    }
    return src[y * lv.src_size.x + x];
}

// round(v × 255) with halves rounded up, as Rust's f32::round does for v ≥ 0.
fn unorm8(v: f32) -> u32 {
    let x = v * 255.0;
    let f = floor(x);
    return u32(f) + u32(x - f >= 0.5);
}

// The 8-bit sRGB code of linear v: the number of thresholds srgb_to_linear((k + ½)/255),
// k = 0..254, that v reaches.
fn srgb8(v: f32) -> u32 {
    var lo = 0u;
    var hi = 255u;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if lut[ENCODE_LUT + mid] <= v {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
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

@compute @workgroup_size(8, 8)
fn downsample(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) li: vec3<u32>) {
    let x = wg.x * TILE + li.x;
    let y = wg.y * TILE + li.y;
    // The input rows this tile's vertical taps reach: [row0, row_end).
    let y0 = wg.y * TILE;
    let y1 = min(y0 + TILE - 1u, lv.dst_size.y - 1u);
    let row0 = taps[lv.taps_y + 3u * y0];
    let row_end = taps[lv.taps_y + 3u * y1] + taps[lv.taps_y + 3u * y1 + 1u];
    let span = min(row_end - row0, MAX_ROWS);

    // Horizontal: this invocation's output column, on every TILE-th row of the strip.
    // Columns beyond the edge repeat the last one (their results are never written).
    let hx = lv.taps_x + 3u * min(x, lv.dst_size.x - 1u);
    let first_x = taps[hx];
    let count_x = taps[hx + 1u];
    let weights_x = taps[hx + 2u];
    for (var r = li.y; r < span; r += TILE) {
        var acc = vec4(0.0);
        for (var t = 0u; t < count_x; t++) {
            acc += fetch(first_x + t, row0 + r) * bitcast<f32>(taps[weights_x + t]);
        }
        strip[r * TILE + li.x] = acc;
    }
    workgroupBarrier();

    // Vertical, then clamp (a no-op for box), keep the float level and write the 8-bit one.
    if x < lv.dst_size.x && y < lv.dst_size.y {
        let hy = lv.taps_y + 3u * y;
        let first_y = taps[hy];
        let count_y = taps[hy + 1u];
        let weights_y = taps[hy + 2u];
        var acc = vec4(0.0);
        for (var t = 0u; t < count_y; t++) {
            acc += strip[(first_y + t - row0) * TILE + li.x] * bitcast<f32>(taps[weights_y + t]);
        }
        let v = clamp(acc, vec4(0.0), vec4(1.0));
        dst[y * lv.dst_size.x + x] = v;
        packed[lv.out_offset + y * lv.out_row + x] = encode(v);
    }
}
