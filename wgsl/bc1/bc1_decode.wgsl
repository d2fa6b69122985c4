// The GPU's own BC1 decode: each invocation loads one texel of a BC1 texture (the texture
// unit decompresses the block) and stores it as packed RGBA8, exactly: the unit returns
// q / 255 for an 8-bit value q and pack4x8unorm rounds q / 255 · 255 back to q.

struct Size {
    width: u32,
    height: u32,
}

@group(0) @binding(0) var blocks: texture_2d<f32>;
@group(0) @binding(1) var<storage, read_write> texels: array<u32>;
@group(0) @binding(2) var<uniform> size: Size;

@compute @workgroup_size(8, 8)
fn decode(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= size.width || id.y >= size.height {
        return;
    }
    let c = textureLoad(blocks, vec2<i32>(id.xy), 0);
    texels[id.y * size.width + id.x] = pack4x8unorm(c);
}
