// The shadow map's depth pass: each shadow-casting light or projector renders the scene's
// depth from its own view (no fragment stage; the slope-scaled bias is the pipeline's).

struct Instance {
    model: mat4x4<f32>,
    normal_matrix: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> caster: mat4x4<f32>;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;

@vertex
fn vs_depth(@location(0) position: vec3<f32>, @builtin(instance_index) instance: u32) -> @builtin(position) vec4<f32> {
    return caster * (instances[instance].model * vec4<f32>(position, 1.0));
}
