// Supersampling's resolve: the n² sample images (layers, each the scene rendered with the
// camera shifted to one sub-pixel sample position of the grid) filtered to one pixel.
//
// The filter is the box over the pixel: every sample stands for an equal share 1/n² of the
// pixel's area, so the weighted sum Σ w_k c_k with w_k = 1/n² estimates the pixel's mean
// radiance ∫∫_pixel L(x, y) dx dy, which is what the reference (8×8 samples) estimates too.
// The sum is taken in linear light on the f16 values (not on sRGB-encoded bytes, which would
// darken every edge: the mean of 0 and 1 is 0.5 in linear light, sRGB 188, where averaging
// sRGB codes gives 128).

@group(0) @binding(0) var samples: texture_2d_array<f32>;

@fragment
fn fs_downsample(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let n = textureNumLayers(samples);
    let weight = 1.0 / f32(n);
    var sum = vec4<f32>(0.0);
    for (var k = 0u; k < n; k++) {
        sum += weight * textureLoad(samples, pixel, k, 0);
    }
    return sum;
}
