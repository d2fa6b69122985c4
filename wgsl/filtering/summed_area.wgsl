// Builds a summed-area table of a texture's level 0 on the GPU.
//
// S(x, y) = Σ_{i < x, j < y} texel(i, j) for 0 ≤ x ≤ W, 0 ≤ y ≤ H, each texel's linear-light
// value quantised to 16 bits (× 65535) and summed exactly in 64-bit integers (a lo and a hi
// u32 per channel): a 2047² texture sums to ~2.7e11, far past f32's 24-bit mantissa, and a
// filter subtracts such sums from each other. Entry (x, y) is at index y · (W + 1) + x.
// Two passes: prefix sums along each row, then down each column, which stores each final sum
// as scene.wgsl's `SatEntry` reads it: modulo 2^32 and ⌊S / 2^12⌋, a word each per channel.

struct Sum64 {
    lo: vec4<u32>,
    hi: vec4<u32>,
}

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var<storage, read_write> table: array<Sum64>;

fn add64(a: Sum64, lo: vec4<u32>, hi: vec4<u32>) -> Sum64 {
    let sum = a.lo + lo;
    let carry = select(vec4<u32>(0u), vec4<u32>(1u), sum < a.lo);
    return Sum64(sum, a.hi + hi + carry);
}

// One invocation per table row y: row 0 is zero, row y sums texture row y - 1 from the left.
@compute @workgroup_size(64)
fn rows(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(source, 0);
    let y = id.x;
    if y > size.y {
        return;
    }
    let stride = size.x + 1u;
    var acc = Sum64(vec4<u32>(0u), vec4<u32>(0u));
    table[y * stride] = acc;
    for (var x = 0u; x < size.x; x++) {
        if y > 0u {
            let texel = textureLoad(source, vec2<u32>(x, y - 1u), 0);
            acc = add64(acc, vec4<u32>(round(clamp(texel, vec4<f32>(0.0), vec4<f32>(1.0)) * 65535.0)), vec4<u32>(0u));
        }
        table[y * stride + x + 1u] = acc;
    }
}

// A 64-bit sum as the table stores it: S mod 2^32 (exact) and ⌊S / 2^12⌋ (coarse, exact in
// 32 bits while S < 2^44: any table a binding of 2^32 bytes can hold is under 2^43).
fn stored(a: Sum64) -> Sum64 {
    return Sum64(a.lo, (a.lo >> vec4<u32>(12u)) | (a.hi << vec4<u32>(20u)));
}

// One invocation per table column x: accumulate the row sums downward, storing them as the
// lookup reads them.
@compute @workgroup_size(64)
fn columns(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(source, 0);
    let x = id.x;
    if x > size.x {
        return;
    }
    let stride = size.x + 1u;
    var acc = Sum64(vec4<u32>(0u), vec4<u32>(0u));
    table[x] = acc;
    for (var y = 1u; y <= size.y; y++) {
        let row = table[y * stride + x];
        acc = add64(acc, row.lo, row.hi);
        table[y * stride + x] = stored(acc);
    }
}
