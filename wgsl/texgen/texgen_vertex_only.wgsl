// texgen.wgsl's per-fragment hooks for pipelines whose sources are all per vertex: none.

fn fragment_source_inputs(out: ptr<function, VertexOut>, position: vec3<f32>, normal: vec3<f32>) {}

fn fragment_source(in: VertexOut, g: TexGen) -> vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, 1.0);
}

// Stage pipelines with texgen use texgen_fragment.wgsl's; this one only compiles fs_stages.
fn slot_coord(in: VertexOut, i: u32) -> vec2<f32> {
    return slot_uv(in.uv, i);
}
