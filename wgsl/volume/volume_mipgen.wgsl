// One level of a 3D texture's mip chain from the float level above it, in linear light:
// output texel (x, y, z) = Σ wx·wy·wz · level[x', y', z'] over each axis's taps (the 2D
// chain's weight tables, renderer/cpu/src/image/mips.rs), clamped to [0, 1]; kept as floats
// for the next level and written as 8-bit texels (sRGB-encoded for sRGB textures) with rows
// padded for the copy into the texture. The CPU reference is image::volume::volume_mip_chain.

struct Level {
    // xyz: the source level's size; w: 1 for an sRGB texture.
    src: vec4<u32>,
    // xyz: this level's size; w: the packed texels' row stride, in texels.
    dst: vec4<u32>,
    // xyz: each axis's first entry in `table`.
    tables: vec4<u32>,
}

// Per output index along an axis: the first input index, the tap count, then MAX_TAPS weights.
const MAX_TAPS: u32 = 12u;
const ENTRY: u32 = 14u;

@group(0) @binding(0) var<uniform> level: Level;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> texels: array<u32>;
@group(0) @binding(4) var<storage, read> table: array<u32>;

fn linear_to_srgb(l: vec3<f32>) -> vec3<f32> {
    return select(1.055 * pow(l, vec3<f32>(1.0 / 2.4)) - 0.055, l * 12.92, l <= vec3<f32>(0.0031308));
}

@compute @workgroup_size(4, 4, 4)
fn downsample_volume(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = level.dst.xyz;
    if any(id >= n) {
        return;
    }
    let s = level.src.xyz;
    let ex = level.tables.x + id.x * ENTRY;
    let ey = level.tables.y + id.y * ENTRY;
    let ez = level.tables.z + id.z * ENTRY;
    var acc = vec4<f32>(0.0);
    for (var c = 0u; c < table[ez + 1u]; c++) {
        let z = table[ez] + c;
        let wz = bitcast<f32>(table[ez + 2u + c]);
        for (var b = 0u; b < table[ey + 1u]; b++) {
            let y = table[ey] + b;
            let wy = bitcast<f32>(table[ey + 2u + b]);
            for (var a = 0u; a < table[ex + 1u]; a++) {
                let x = table[ex] + a;
                let w = wz * wy * bitcast<f32>(table[ex + 2u + a]);
                acc += src[(z * s.y + y) * s.x + x] * w;
            }
        }
    }
    acc = clamp(acc, vec4<f32>(0.0), vec4<f32>(1.0));
    dst[(id.z * n.y + id.y) * n.x + id.x] = acc;
    var e = acc;
    if level.src.w == 1u {
        e = vec4<f32>(linear_to_srgb(acc.rgb), acc.a);
    }
    // Round half up, as the CPU's to_unorm8 (f32::round) does for non-negative values.
    let q = vec4<u32>(floor(e * 255.0 + 0.5));
    texels[(id.z * n.y + id.y) * level.dst.w + id.x] = q.x | (q.y << 8u) | (q.z << 16u) | (q.w << 24u);
}
