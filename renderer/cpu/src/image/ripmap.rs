//! The RIP map: a texture's levels reduced separately along u and v, packed in one atlas.

use super::mips::{downsample_axis, mip_level_count};
use super::{from_linear, to_linear, Rgba8};

/// The size of the RIP-map atlas of a `width`×`height` texture: every level w / 2^i × h / 2^j
/// side by side, so about twice the texture's size on each axis.
pub fn ripmap_atlas_size(width: u32, height: u32) -> (u32, u32) {
    let side = |n: u32| (0..mip_level_count(n, 1)).map(|k| (n >> k).max(1)).sum::<u32>();
    (side(width), side(height))
}

/// The RIP map of `base` (levels reduced separately along u and v, in linear light when
/// `srgb`) packed in one atlas: level (i, j), of size max(1, W >> i) × max(1, H >> j), starts at
/// (Σ_{k<i} max(1, W >> k), Σ_{k<j} max(1, H >> k)) — the layout `rip_offset` in
/// wgsl/filtering/filtering.wgsl reads. The atlas is about 4× the texture (a mip chain is 4/3×).
pub fn ripmap_atlas(base: &Rgba8, srgb: bool) -> Rgba8 {
    let (nx, ny) = (mip_level_count(base.width, 1), mip_level_count(1, base.height));
    let (aw, ah) = ripmap_atlas_size(base.width, base.height);
    let mut atlas = vec![[0.0f32; 4]; (aw * ah) as usize];
    let (mut w, mut h, mut column) = (base.width, base.height, to_linear(base, srgb));
    let mut ox = 0;
    for i in 0..nx {
        if i > 0 {
            (w, h, column) = downsample_axis(w, h, &column, true);
        }
        let (mut lw, mut lh, mut level) = (w, h, column.clone());
        let mut oy = 0;
        for j in 0..ny {
            if j > 0 {
                (lw, lh, level) = downsample_axis(lw, lh, &level, false);
            }
            for y in 0..lh {
                for x in 0..lw {
                    atlas[((oy + y) * aw + ox + x) as usize] = level[(y * lw + x) as usize];
                }
            }
            oy += lh;
        }
        ox += w;
    }
    from_linear(aw, ah, &atlas, srgb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::procedural::procedural;
    use footprint_scene::Procedural;

    #[test]
    fn ripmap_levels_sit_where_the_shader_looks_and_keep_the_mean() {
        let img = procedural(&Procedural::ValueNoise { size: [8, 4], cell: 2, octaves: 2, seed: 3 }, false);
        let atlas = ripmap_atlas(&img, false);
        // x levels 8, 4, 2, 1 and y levels 4, 2, 1.
        assert_eq!((atlas.width, atlas.height), (8 + 4 + 2 + 1, 4 + 2 + 1));
        let texel = |x: u32, y: u32| atlas.texels[((y * atlas.width + x) * 4) as usize];
        // Level (0, 0) is the texture itself.
        assert_eq!(texel(3, 2), img.texels[((2 * 8 + 3) * 4) as usize]);
        // Level (3, 2) is 1×1 at (8+4+2, 4+2): the mean of everything.
        let mean = img.texels.chunks_exact(4).map(|t| t[0] as f32).sum::<f32>() / 32.0;
        assert!((texel(14, 6) as f32 - mean).abs() <= 1.0, "{} vs {mean}", texel(14, 6));
        // Level (1, 0) is 4×4 at (8, 0): pairs along x averaged, rows untouched.
        let pair = (img.texels[0] as f32 + img.texels[4] as f32) / 2.0;
        assert!((texel(8, 0) as f32 - pair).abs() <= 0.5 + 1e-3);
    }
}
