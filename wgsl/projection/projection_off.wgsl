// The projector and shadow hooks of scene.wgsl for scenes with neither: no-ops.

fn projection_vertex(out: ptr<function, VertexOut>, world: vec4<f32>, model: mat4x4<f32>, position: vec3<f32>, instance: u32) {}

fn light_visibility(i: u32, p: vec3<f32>) -> f32 {
    return 1.0;
}

fn add_projectors(in: VertexOut, lit: Lit) -> Lit {
    return lit;
}
