// The texture-coordinate hooks of scene.wgsl for pipelines without coordinate generation:
// the mesh's transformed UVs, exactly as before texgen.wgsl existed.

fn texgen_vertex(out: ptr<function, VertexOut>, position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, world: vec4<f32>) {}

fn texcoord(in: VertexOut) -> vec2<f32> {
    return in.uv;
}
