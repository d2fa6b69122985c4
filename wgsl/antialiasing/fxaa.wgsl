// FXAA 3.11 (Timothy Lottes, NVIDIA, 2011), the PC quality path with quality preset 12 (the
// algorithm's default), written from the published FxaaPixelShader; the names follow it.
//
// In: the rendered image in linear light. Luma comes from its sRGB encoding (post.wgsl), as
// the algorithm expects perceptual luma. The output is a bilinear tap of the linear image
// moved across the edge, so the blend between the two sides is in linear light. A pixel
// whose 4-neighbourhood has a luma range below the threshold is returned unchanged: a
// flat-coloured image passes through bit for bit.

@group(0) @binding(0) var image: texture_2d<f32>;
@group(0) @binding(2) var linear_clamp: sampler;

// fxaaQualitySubpix: how much sub-pixel aliasing is removed (default 0.75).
const SUBPIX: f32 = 0.75;
// fxaaQualityEdgeThreshold: the least local contrast that is processed, relative to the
// brightest luma of the neighbourhood (default 0.166).
const EDGE_THRESHOLD: f32 = 0.166;
// fxaaQualityEdgeThresholdMin: contrast below this is never processed (default 0.0833).
const EDGE_THRESHOLD_MIN: f32 = 0.0833;
// FXAA_QUALITY__PRESET 12: FXAA_QUALITY__PS = 5 search steps along the edge, each end
// advancing by P0..P4 pixels.
const STEPS = array<f32, 5>(1.0, 1.5, 2.0, 4.0, 12.0);

fn luma_load(p: vec2<i32>) -> f32 {
    let size = vec2<i32>(textureDimensions(image));
    return perceptual_luma(textureLoad(image, clamp(p, vec2<i32>(0), size - 1), 0).rgb);
}

// FxaaTexTop: a bilinear tap (the edge search samples half-way between two rows of pixels).
fn luma_tap(uv: vec2<f32>) -> f32 {
    return perceptual_luma(textureSampleLevel(image, linear_clamp, uv, 0.0).rgb);
}

@fragment
fn fs_fxaa(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let rcp_frame = 1.0 / vec2<f32>(textureDimensions(image));
    let pos = frag.xy * rcp_frame;
    let rgby_m = textureLoad(image, p, 0);
    let luma_m = perceptual_luma(rgby_m.rgb);
    var luma_s = luma_load(p + vec2<i32>(0, 1));
    let luma_e = luma_load(p + vec2<i32>(1, 0));
    var luma_n = luma_load(p + vec2<i32>(0, -1));
    let luma_w = luma_load(p + vec2<i32>(-1, 0));

    let range_max = max(max(luma_n, luma_w), max(luma_e, max(luma_s, luma_m)));
    let range_min = min(min(luma_n, luma_w), min(luma_e, min(luma_s, luma_m)));
    let range = range_max - range_min;
    if range < max(EDGE_THRESHOLD_MIN, range_max * EDGE_THRESHOLD) {
        return rgby_m;
    }
    let luma_nw = luma_load(p + vec2<i32>(-1, -1));
    let luma_se = luma_load(p + vec2<i32>(1, 1));
    let luma_ne = luma_load(p + vec2<i32>(1, -1));
    let luma_sw = luma_load(p + vec2<i32>(-1, 1));

    // Is the edge horizontal or vertical: second differences across each direction.
    let luma_ns = luma_n + luma_s;
    let luma_we = luma_w + luma_e;
    let subpix_rcp_range = 1.0 / range;
    let subpix_nswe = luma_ns + luma_we;
    let edge_horz1 = -2.0 * luma_m + luma_ns;
    let edge_vert1 = -2.0 * luma_m + luma_we;
    let luma_nese = luma_ne + luma_se;
    let luma_nwne = luma_nw + luma_ne;
    let edge_horz2 = -2.0 * luma_e + luma_nese;
    let edge_vert2 = -2.0 * luma_n + luma_nwne;
    let luma_nwsw = luma_nw + luma_sw;
    let luma_swse = luma_sw + luma_se;
    let edge_horz4 = abs(edge_horz1) * 2.0 + abs(edge_horz2);
    let edge_vert4 = abs(edge_vert1) * 2.0 + abs(edge_vert2);
    let edge_horz3 = -2.0 * luma_w + luma_nwsw;
    let edge_vert3 = -2.0 * luma_s + luma_swse;
    let edge_horz = abs(edge_horz3) + edge_horz4;
    let edge_vert = abs(edge_vert3) + edge_vert4;
    let subpix_nwswnese = luma_nwsw + luma_nese;
    var length_sign = rcp_frame.x;
    let horz_span = edge_horz >= edge_vert;
    let subpix_a = subpix_nswe * 2.0 + subpix_nwswnese;
    if !horz_span {
        luma_n = luma_w;
        luma_s = luma_e;
    } else {
        length_sign = rcp_frame.y;
    }
    let subpix_b = subpix_a * (1.0 / 12.0) - luma_m;

    // Which side of the pixel the edge lies on (the steeper gradient).
    let gradient_n = luma_n - luma_m;
    let gradient_s = luma_s - luma_m;
    var luma_nn = luma_n + luma_m;
    let luma_ss = luma_s + luma_m;
    let pair_n = abs(gradient_n) >= abs(gradient_s);
    let gradient = max(abs(gradient_n), abs(gradient_s));
    if pair_n {
        length_sign = -length_sign;
    }
    let subpix_c = saturate(abs(subpix_b) * subpix_rcp_range);

    // Walk both ways along the edge, half a pixel towards that side, until the luma pair's
    // mean leaves the edge's mean by a quarter of the gradient.
    var pos_b = pos;
    let off_np = select(vec2<f32>(0.0, rcp_frame.y), vec2<f32>(rcp_frame.x, 0.0), horz_span);
    if !horz_span {
        pos_b.x += length_sign * 0.5;
    } else {
        pos_b.y += length_sign * 0.5;
    }
    var pos_n = pos_b - off_np * STEPS[0];
    var pos_p = pos_b + off_np * STEPS[0];
    let subpix_d = -2.0 * subpix_c + 3.0;
    var luma_end_n = luma_tap(pos_n);
    let subpix_e = subpix_c * subpix_c;
    var luma_end_p = luma_tap(pos_p);
    if !pair_n {
        luma_nn = luma_ss;
    }
    let gradient_scaled = gradient * (1.0 / 4.0);
    let luma_mm = luma_m - luma_nn * 0.5;
    let subpix_f = subpix_d * subpix_e;
    let luma_m_lt_zero = luma_mm < 0.0;
    luma_end_n -= luma_nn * 0.5;
    luma_end_p -= luma_nn * 0.5;
    var done_n = abs(luma_end_n) >= gradient_scaled;
    var done_p = abs(luma_end_p) >= gradient_scaled;
    if !done_n {
        pos_n -= off_np * STEPS[1];
    }
    if !done_p {
        pos_p += off_np * STEPS[1];
    }
    for (var i = 2u; i < 5u; i++) {
        if done_n && done_p {
            break;
        }
        if !done_n {
            luma_end_n = luma_tap(pos_n) - luma_nn * 0.5;
            done_n = abs(luma_end_n) >= gradient_scaled;
            if !done_n {
                pos_n -= off_np * STEPS[i];
            }
        }
        if !done_p {
            luma_end_p = luma_tap(pos_p) - luma_nn * 0.5;
            done_p = abs(luma_end_p) >= gradient_scaled;
            if !done_p {
                pos_p += off_np * STEPS[i];
            }
        }
    }

    // The offset across the edge: from the nearer end of the span (if its luma moves the
    // right way), or the sub-pixel estimate, whichever is larger.
    let dst_n = select(pos.y - pos_n.y, pos.x - pos_n.x, horz_span);
    let dst_p = select(pos_p.y - pos.y, pos_p.x - pos.x, horz_span);
    let good_span_n = (luma_end_n < 0.0) != luma_m_lt_zero;
    let good_span_p = (luma_end_p < 0.0) != luma_m_lt_zero;
    let span_length_rcp = 1.0 / (dst_p + dst_n);
    let direction_n = dst_n < dst_p;
    let dst = min(dst_n, dst_p);
    let good_span = select(good_span_p, good_span_n, direction_n);
    let subpix_g = subpix_f * subpix_f;
    let pixel_offset = dst * -span_length_rcp + 0.5;
    let subpix_h = subpix_g * SUBPIX;
    let pixel_offset_good = select(0.0, pixel_offset, good_span);
    let pixel_offset_subpix = max(pixel_offset_good, subpix_h);
    var pos_m = pos;
    if !horz_span {
        pos_m.x += pixel_offset_subpix * length_sign;
    } else {
        pos_m.y += pixel_offset_subpix * length_sign;
    }
    return textureSampleLevel(image, linear_clamp, pos_m, 0.0);
}
