// The texture-coordinate hooks of scene.wgsl for pipelines without coordinate generation:
// the mesh's transformed UVs, exactly as before texgen.wgsl existed.

fn texgen_vertex(out: ptr<function, VertexOut>, position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, world: vec4<f32>) {}

fn texcoord(in: VertexOut) -> vec2<f32> {
    return in.uv;
}

// Combiner-stage slot i's coordinate: the mesh's UVs through the slot's transform.
fn slot_coord(in: VertexOut, i: u32) -> vec2<f32> {
    return slot_uv(in.uv, i);
}
