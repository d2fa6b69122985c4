// projectors.wgsl's hooks for scenes with shadow maps but no projector: no-ops.

fn projection_vertex(out: ptr<function, VertexOut>, world: vec4<f32>, model: mat4x4<f32>, position: vec3<f32>, instance: u32) {}

fn add_projectors(in: VertexOut, lit: Lit) -> Lit {
    return lit;
}
