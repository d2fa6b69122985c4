// Without the bake (every shader but the baked combiner stages'): no atlas coordinates and
// no per-vertex occlusion reach the fragment; multipass.wgsl's defaults stand.

fn bake_fragment(in: VertexOut) {}
