// How the device turns a fragment's alpha into a multisample coverage mask, which Vulkan
// leaves to the implementation (lavapipe covers ⌈alpha × samples⌉ samples, others round or
// dither). Drawn over a black multisampled target and resolved: pixel column x outputs white
// with alpha (x + ½) / PROBE_WIDTH, so its resolved red is the share of samples that alpha
// covered. The engine compares the two and offsets alpha-to-coverage by the mean difference
// (renderer::aa::measure_coverage_offset).

override PROBE_WIDTH: f32 = 64.0;

@fragment
fn fs_probe(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 1.0, 1.0, frag.x / PROBE_WIDTH);
}
