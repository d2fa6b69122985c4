// A dynamic environment cube's mip chain: level n+1 of all six layers from level n, in the
// float texels the six passes drew (linear light), with MipKernel::Box's weights — for an even
// side two taps of ½, for an odd side n = 2m + 1 three taps ((m − i), m, (i + 1)) / n, for a
// side of 1 the texel itself — so it is the chain `mipgen` would make of those values in float.
// Faces are filtered on their own: no tap reads across a face's edge.

@group(0) @binding(0) var src: texture_2d_array<f32>;
@group(0) @binding(1) var dst: texture_storage_2d_array<rgba16float, write>;

// Output texel i's first tap and its weights along an axis of n input texels (the third
// weight is 0 for even sides).
fn taps(i: u32, n: u32) -> vec4<f32> {
    if n == 1u {
        return vec4<f32>(0.0, 1.0, 0.0, 0.0);
    }
    if n % 2u == 0u {
        return vec4<f32>(f32(2u * i), 0.5, 0.5, 0.0);
    }
    let m = f32(n / 2u);
    let fi = f32(i);
    return vec4<f32>(f32(2u * i), (m - fi) / f32(n), m / f32(n), (fi + 1.0) / f32(n));
}

@compute @workgroup_size(8, 8, 1)
fn downsample(@builtin(global_invocation_id) id: vec3<u32>) {
    let out = textureDimensions(dst);
    if id.x >= out.x || id.y >= out.y {
        return;
    }
    let size = textureDimensions(src);
    let tx = taps(id.x, size.x);
    let ty = taps(id.y, size.y);
    let wx = array<f32, 3>(tx.y, tx.z, tx.w);
    let wy = array<f32, 3>(ty.y, ty.z, ty.w);
    var sum = vec4<f32>(0.0);
    for (var j = 0u; j < 3u; j++) {
        for (var i = 0u; i < 3u; i++) {
            let w = wx[i] * wy[j];
            if w > 0.0 {
                let p = vec2<u32>(u32(tx.x) + i, u32(ty.x) + j);
                sum += w * textureLoad(src, min(p, size - 1u), id.z, 0);
            }
        }
    }
    textureStore(dst, id.xy, id.z, sum);
}
