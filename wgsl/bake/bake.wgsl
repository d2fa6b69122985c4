// Drawing with the bake (renderer::bake, renderer::render::draw_with_bake): the atlas
// coordinates (UV set 1) and the per-vertex ambient occlusion come from a second vertex
// buffer that only these pipelines read, so every other scene keeps its vertex layout.

struct BakedVertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) shade_point: vec3<f32>,
    // xy: atlas coordinates, z: ambient occlusion at the vertex.
    @location(4) bake: vec3<f32>,
}

@vertex
fn vs_baked(in: BakedVertexIn, @builtin(instance_index) instance_index: u32) -> VertexOut {
    var out = vertex_main(VertexIn(in.position, in.normal, in.uv, in.shade_point), instance_index);
    out.bake = in.bake;
    return out;
}

fn bake_fragment(in: VertexOut) {
    baked_attributes = in.bake;
}
