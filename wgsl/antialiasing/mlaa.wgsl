// MLAA (Reshetov, "Morphological Antialiasing", 2009) in SMAA 1×'s three passes (Jimenez et al.,
// "SMAA: Enhanced Subpixel Morphological Antialiasing", 2012), compact; `smaa` is the reference:
//
// 1. fs_edges: SMAA's luma edge detection with local contrast adaptation. edges.r = an edge
//    on the pixel's left side, edges.g = on its top side.
// 2. fs_weights: for each edge, its run length both ways (up to MAX_SEARCH pixels) and the
//    crossing edges at its two ends give MLAA's revectorised silhouette: a line through the
//    middle of each end's step (height ±½ pixel), falling to 0 at the centre of the edge (both
//    ends step: Z and U shapes) or at the far end (one end steps: L shape). The area between
//    that line and the pixel edge, integrated exactly over the pixel, is the share of each
//    side's pixel that belongs to the other side. (SMAA reads these areas from a
//    precomputed texture and also handles diagonal patterns and corners; this one does not.)
// 3. fs_blend: each pixel mixes with the neighbours whose colour covers part of it, along the
//    axis with the larger weights, in linear light.
//
// With no edge anywhere (a flat-coloured image) every weight is zero and fs_blend returns
// each pixel exactly.

// edges: the image; weights: the edges; blend: the image.
@group(0) @binding(0) var input: texture_2d<f32>;
// blend: the weights.
@group(0) @binding(1) var weights: texture_2d<f32>;

// SMAA_THRESHOLD: the least perceptual luma step that is an edge (SMAA's default 0.1).
const THRESHOLD: f32 = 0.1;
// SMAA_LOCAL_CONTRAST_ADAPTATION_FACTOR: an edge is dropped where a neighbouring edge is more
// than this many times stronger (its contrast masks this one).
const LOCAL_CONTRAST_FACTOR: f32 = 2.0;
// SMAA_MAX_SEARCH_STEPS: how far (pixels) an edge is followed each way.
const MAX_SEARCH: i32 = 16;

fn luma_at(p: vec2<i32>) -> f32 {
    let size = vec2<i32>(textureDimensions(input));
    return perceptual_luma(textureLoad(input, clamp(p, vec2<i32>(0), size - 1), 0).rgb);
}

@fragment
fn fs_edges(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let l = luma_at(p);
    let l_left = luma_at(p + vec2<i32>(-1, 0));
    let l_top = luma_at(p + vec2<i32>(0, -1));
    let delta = abs(l - vec2<f32>(l_left, l_top));
    let edges = step(vec2<f32>(THRESHOLD), delta);
    if edges.x + edges.y == 0.0 {
        return vec4<f32>(0.0);
    }
    let l_right = luma_at(p + vec2<i32>(1, 0));
    let l_bottom = luma_at(p + vec2<i32>(0, 1));
    let l_left_left = luma_at(p + vec2<i32>(-2, 0));
    let l_top_top = luma_at(p + vec2<i32>(0, -2));
    let max_delta = max(max(delta, abs(l - vec2<f32>(l_right, l_bottom))), abs(vec2<f32>(l_left, l_top) - vec2<f32>(l_left_left, l_top_top)));
    let final_delta = max(max_delta.x, max_delta.y);
    return vec4<f32>(edges * step(vec2<f32>(final_delta), LOCAL_CONTRAST_FACTOR * delta), 0.0, 0.0);
}

// The edge flag `channel` (0 left, 1 top) of pixel q; none outside the image.
fn edge(q: vec2<i32>, channel: u32) -> f32 {
    let size = vec2<i32>(textureDimensions(input));
    if any(q < vec2<i32>(0)) || any(q >= size) {
        return 0.0;
    }
    return textureLoad(input, q, 0)[channel];
}

// How many pixels after p, stepping by `dir`, carry the same edge.
fn run_length(p: vec2<i32>, dir: vec2<i32>, channel: u32) -> i32 {
    var k = 0;
    loop {
        if k >= MAX_SEARCH || edge(p + (k + 1) * dir, channel) == 0.0 {
            break;
        }
        k++;
    }
    return k;
}

// The revectorised line over an edge of `before` + 1 + `after` pixels, of height c0 at its
// start and c1 at its end (+½: the step is on the first side, up or left; −½: on the second;
// 0: no step), integrated over the pixel [before, before + 1]: (share of the first side's pixel
// that takes the second's colour, share of the second's that takes the first's).
fn coverage(before: f32, after: f32, c0: f32, c1: f32) -> vec2<f32> {
    if c0 == 0.0 && c1 == 0.0 {
        return vec2<f32>(0.0);
    }
    let len = before + after + 1.0;
    // The line falls from c0 to 0 over [0, m] and rises from 0 to c1 over [m, len].
    let m = select(select(len * 0.5, len, c1 == 0.0), 0.0, c0 == 0.0);
    let a = before;
    let b = before + 1.0;
    var area = 0.0;
    var against = 0.0;
    if a < m {
        let hi = min(b, m);
        let h = c0 * (1.0 - 0.5 * (a + hi) / m) * (hi - a);
        area += max(h, 0.0);
        against += max(-h, 0.0);
    }
    if b > m {
        let lo = max(a, m);
        let h = c1 * (0.5 * (lo + b) - m) / (len - m) * (b - lo);
        area += max(h, 0.0);
        against += max(-h, 0.0);
    }
    return vec2<f32>(area, against);
}

// weights.r: share of the pixel above that takes this pixel's colour; .g: share of this pixel
// that takes the colour of the one above; .b, .a: the same with the pixel to the left.
@fragment
fn fs_weights(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let e = textureLoad(input, p, 0).rg;
    var w = vec4<f32>(0.0);
    if e.g > 0.0 {
        // A horizontal edge on top: follow it left and right; at each end a step up (a left
        // edge in the row above) or down (in this row).
        let left = run_length(p, vec2<i32>(-1, 0), 1u);
        let right = run_length(p, vec2<i32>(1, 0), 1u);
        let l_end = p - vec2<i32>(left, 0);
        let r_end = p + vec2<i32>(right + 1, 0);
        let c0 = 0.5 * (edge(l_end + vec2<i32>(0, -1), 0u) - edge(l_end, 0u));
        let c1 = 0.5 * (edge(r_end + vec2<i32>(0, -1), 0u) - edge(r_end, 0u));
        w = vec4<f32>(coverage(f32(left), f32(right), c0, c1), w.zw);
    }
    if e.r > 0.0 {
        // A vertical edge on the left: the same, transposed.
        let up = run_length(p, vec2<i32>(0, -1), 0u);
        let down = run_length(p, vec2<i32>(0, 1), 0u);
        let t_end = p - vec2<i32>(0, up);
        let b_end = p + vec2<i32>(0, down + 1);
        let c0 = 0.5 * (edge(t_end + vec2<i32>(-1, 0), 1u) - edge(t_end, 1u));
        let c1 = 0.5 * (edge(b_end + vec2<i32>(-1, 0), 1u) - edge(b_end, 1u));
        w = vec4<f32>(w.xy, coverage(f32(up), f32(down), c0, c1));
    }
    return w;
}

fn colour_at(p: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(input));
    return textureLoad(input, clamp(p, vec2<i32>(0), size - 1), 0);
}

fn weights_at(p: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(weights));
    if any(p >= size) {
        return vec4<f32>(0.0);
    }
    return textureLoad(weights, p, 0);
}

@fragment
fn fs_blend(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let own = weights_at(p);
    // The shares of this pixel that the neighbours above, below, left and right cover.
    let up = own.g;
    let down = weights_at(p + vec2<i32>(0, 1)).r;
    let left = own.a;
    let right = weights_at(p + vec2<i32>(1, 0)).b;
    let c = colour_at(p);
    if up + down + left + right == 0.0 {
        return c;
    }
    if max(left, right) > max(up, down) {
        return c * (1.0 - left - right) + left * colour_at(p + vec2<i32>(-1, 0)) + right * colour_at(p + vec2<i32>(1, 0));
    }
    return c * (1.0 - up - down) + up * colour_at(p + vec2<i32>(0, -1)) + down * colour_at(p + vec2<i32>(0, 1));
}
