// texgen.wgsl's per-fragment hooks for pipelines whose sources are all per vertex: none.

fn fragment_source_inputs(out: ptr<function, VertexOut>, position: vec3<f32>, normal: vec3<f32>) {}

fn fragment_source(in: VertexOut, code: u32) -> vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, 1.0);
}
