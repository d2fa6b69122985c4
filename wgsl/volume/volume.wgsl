// 3D textures in the main pass: the base texture is a texture_3d read at (s/q, t/q, r/q)
// from texgen.wgsl's generated coordinates (object_linear or eye_linear). In the shader only
// with texgen's parts; each method has its own entry point, so a pipeline compiles one.

@group(1) @binding(13) var volume_texture: texture_3d<f32>;

fn volume_coord(in: VertexOut) -> vec3<f32> {
    let c = generated(in);
    return c.xyz / c.w;
}

// The hardware sampler: nearest or trilinear within a level, nearest or linear between the
// levels of the 3D chain (WebGPU has no anisotropic 3D filtering).
@fragment
fn fs_volume(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in, textureSample(volume_texture, base_sampler, volume_coord(in)));
}

// Ground truth: the mean over reference_samples² stratified points of the pixel of the
// level-0 texture trilinearly reconstructed, at the (s, t, r, q) the surface has there
// (extrapolated from the pixel centre by the screen derivatives of (s, t, r, q), so the
// projective division happens per sample, as it would for a ray through that point).
@fragment
fn fs_volume_reference(in: VertexOut) -> @location(0) vec4<f32> {
    let c = generated(in);
    let dx = dpdx(c);
    let dy = dpdy(c);
    let n = max(material.sampling.z, 1u);
    var sum = vec4<f32>(0.0);
    for (var j = 0u; j < n; j++) {
        for (var i = 0u; i < n; i++) {
            let o = (vec2<f32>(f32(i), f32(j)) + 0.5) / f32(n) - 0.5;
            let p = c + o.x * dx + o.y * dy;
            sum += textureSampleLevel(volume_texture, base_sampler, p.xyz / p.w, 0.0);
        }
    }
    return shade(in, sum / f32(n * n));
}
