// Shared by the post-process passes (downsample.wgsl, fxaa.wgsl, mlaa.wgsl; the engine
// assembles each as post.wgsl + the pass): a triangle that covers the screen, and luma.

// Vertices (−1, −1), (3, −1), (−1, 3): one triangle over all of clip space [−1, 1]², so each
// pixel runs the fragment shader once, at its centre.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return vec4<f32>(xy, 0.0, 1.0);
}

// The sRGB encoding of a linear-light colour: what the PNG stores and a display shows.
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * x, x <= vec3<f32>(0.0031308));
}

// Rec. 601 luma of the sRGB-encoded colour: the perceptual luma FXAA and MLAA use, as SMAA's reference expects (their
// thresholds are tuned for gamma-space images), computed from the linear target.
fn perceptual_luma(c: vec3<f32>) -> f32 {
    return dot(srgb_encode(c), vec3<f32>(0.299, 0.587, 0.114));
}
