//! Mip maps on the CPU: the level count, the box and Lanczos-3 kernels' weights (the one home
//! of the tables the GPU's mip generation uploads too), downsampling by them, and mip chains.

use super::{from_linear, to_linear, Rgba8};
use footprint_scene::MipKernel;

/// Number of levels in a full chain down to 1×1.
pub fn mip_level_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).leading_zeros()
}

/// Size of mip level `l` of a w×h texture (halved, rounded down, at least 1).
pub fn level_size(w: u32, h: u32, l: u32) -> (u32, u32) {
    ((w >> l).max(1), (h >> l).max(1))
}

/// One output texel's taps: (input index, weight), indices contiguous and ascending, weights
/// summing to 1.
pub type Taps = Vec<(u32, f32)>;

/// The taps of `kernel` taking a row of `n` texels to `max(n / 2, 1)`: the one home of the
/// mip weights. The CPU chain applies them here and `mipgen` uploads the very same tables
/// for `wgsl/mipgen/mipgen.wgsl`, so GPU and CPU differ only in float rounding.
pub fn mip_weights(kernel: MipKernel, n: u32) -> Vec<Taps> {
    match kernel {
        MipKernel::Box => box_weights(n),
        MipKernel::Lanczos3 => lanczos3_weights(n),
    }
}

/// Weights of the box filter that takes a source row of `n` texels to `n / 2` (at least 1).
///
/// For even `n` each output texel averages two inputs. For odd `n` a 2-tap box would drop or
/// double-count texels, so each output covers 3 inputs with the polyphase weights
/// ((m - i), m, (i + 1)) / (2m + 1), m = n / 2, which give every input the same total weight.
/// (This is the exact area overlap of input texel j, [j, j + 1), with output texel i's
/// footprint [i·n/m, (i + 1)·n/m), divided by its width n/m.)
pub fn box_weights(n: u32) -> Vec<Taps> {
    let m = (n / 2).max(1);
    (0..m)
        .map(|i| {
            if n == 1 {
                vec![(0, 1.0)]
            } else if n.is_multiple_of(2) {
                vec![(2 * i, 0.5), (2 * i + 1, 0.5)]
            } else {
                let d = (2 * m + 1) as f32;
                vec![(2 * i, (m - i) as f32 / d), (2 * i + 1, m as f32 / d), (2 * i + 2, (i + 1) as f32 / d)]
            }
        })
        .collect()
}

/// The Lanczos-3 kernel, L(x) = sinc(x)·sinc(x/3) for |x| < 3, else 0, with
/// sinc(x) = sin(πx)/(πx): 1 at 0, 0 at every other integer.
pub fn lanczos3(x: f64) -> f64 {
    let sinc = |t: f64| if t == 0.0 { 1.0 } else { (std::f64::consts::PI * t).sin() / (std::f64::consts::PI * t) };
    if x.abs() < 3.0 {
        sinc(x) * sinc(x / 3.0)
    } else {
        0.0
    }
}

/// Taps of the Lanczos-3 downsampling filter taking `n` texels to m = max(n / 2, 1).
///
/// With scale s = n / m (2 for even n, (2m + 1)/m for odd n), output texel i is centred at
/// c = (i + ½)·s in input coordinates (input texel j's centre is j + ½), and input j weighs
/// L((j + ½ − c) / s): the kernel stretched to the output's texel spacing, so its support is
/// 3s input texels either side (12 taps for even n). Taps beyond [0, n) are folded onto the
/// edge texel (clamp to edge); the weights are normalised to sum to 1 (computed in f64).
pub fn lanczos3_weights(n: u32) -> Vec<Taps> {
    let m = (n / 2).max(1);
    if n == 1 {
        return vec![vec![(0, 1.0)]];
    }
    let s = n as f64 / m as f64;
    let last = n as i64 - 1;
    (0..m)
        .map(|i| {
            let c = (i as f64 + 0.5) * s;
            let (lo, hi) = ((c - 3.0 * s - 0.5).ceil() as i64, (c + 3.0 * s - 0.5).floor() as i64);
            let (a, b) = (lo.max(0), hi.min(last));
            let mut w = vec![0.0f64; (b - a + 1) as usize];
            for j in lo..=hi {
                w[(j.clamp(a, b) - a) as usize] += lanczos3((j as f64 + 0.5 - c) / s);
            }
            let sum: f64 = w.iter().sum();
            let mut taps: Taps = (a..=b).zip(&w).map(|(j, &wj)| (j as u32, (wj / sum) as f32)).collect();
            // The kernel's zeros at ±3 add nothing: drop them from the ends.
            while taps.len() > 1 && taps.last().is_some_and(|t| t.1.abs() < 1e-9) {
                taps.pop();
            }
            while taps.len() > 1 && taps[0].1.abs() < 1e-9 {
                taps.remove(0);
            }
            taps
        })
        .collect()
}

/// One level down with a separable filter (rows first, then columns), in whatever space `px`
/// is in, clamped to [0, 1] (a no-op for box, whose weights are convex).
pub fn downsample(kernel: MipKernel, w: u32, h: u32, px: &[[f32; 4]]) -> (u32, u32, Vec<[f32; 4]>) {
    downsample_clamped(kernel, w, h, px, 1.0)
}

/// `downsample`, clamped to [0, `max`]: 1 for unorm texels, infinity for float texels, whose
/// values above 1 are light (Lanczos-3's negative lobes are still cut at 0).
pub fn downsample_clamped(kernel: MipKernel, w: u32, h: u32, px: &[[f32; 4]], max: f32) -> (u32, u32, Vec<[f32; 4]>) {
    let (wx, wy) = (mip_weights(kernel, w), mip_weights(kernel, h));
    let (nw, nh) = (wx.len() as u32, wy.len() as u32);
    let mut rows = vec![[0.0f32; 4]; (nw * h) as usize];
    for y in 0..h {
        for (x, taps) in wx.iter().enumerate() {
            let mut acc = [0.0f32; 4];
            for &(sx, wgt) in taps {
                let s = px[(y * w + sx) as usize];
                for c in 0..4 {
                    acc[c] += s[c] * wgt;
                }
            }
            rows[(y * nw) as usize + x] = acc;
        }
    }
    let mut out = vec![[0.0f32; 4]; (nw * nh) as usize];
    for (y, taps) in wy.iter().enumerate() {
        for x in 0..nw {
            let mut acc = [0.0f32; 4];
            for &(sy, wgt) in taps {
                let s = rows[(sy * nw + x) as usize];
                for c in 0..4 {
                    acc[c] += s[c] * wgt;
                }
            }
            out[(y as u32 * nw + x) as usize] = acc.map(|v| v.clamp(0.0, max));
        }
    }
    (nw, nh, out)
}

/// One level down with the separable box filter, in whatever space `px` is in.
pub fn downsample_box(w: u32, h: u32, px: &[[f32; 4]]) -> (u32, u32, Vec<[f32; 4]>) {
    downsample(MipKernel::Box, w, h, px)
}

/// One level down along one axis only (x when `along_x`), with the same box weights.
pub fn downsample_axis(w: u32, h: u32, px: &[[f32; 4]], along_x: bool) -> (u32, u32, Vec<[f32; 4]>) {
    let weights = box_weights(if along_x { w } else { h });
    let (nw, nh) = if along_x { (weights.len() as u32, h) } else { (w, weights.len() as u32) };
    let mut out = vec![[0.0f32; 4]; (nw * nh) as usize];
    for y in 0..nh {
        for x in 0..nw {
            let mut acc = [0.0f32; 4];
            for &(k, wgt) in &weights[if along_x { x } else { y } as usize] {
                let s = if along_x { px[(y * w + k) as usize] } else { px[(k * w + x) as usize] };
                for c in 0..4 {
                    acc[c] += s[c] * wgt;
                }
            }
            out[(y * nw + x) as usize] = acc;
        }
    }
    (nw, nh, out)
}

/// The full mip chain of `base` with `kernel`, filtered in linear light when `srgb`. Each
/// level is made from the float values of the level above, not from its 8-bit texels.
pub fn mip_chain(base: &Rgba8, srgb: bool, kernel: MipKernel) -> Vec<Rgba8> {
    let mut levels = vec![base.clone()];
    let (mut w, mut h, mut px) = (base.width, base.height, to_linear(base, srgb));
    while w > 1 || h > 1 {
        let (nw, nh, next) = downsample(kernel, w, h, &px);
        levels.push(from_linear(nw, nh, &next, srgb));
        (w, h, px) = (nw, nh, next);
    }
    levels
}

/// The colours `mip_tint` gives level k (k modulo 8), linear RGB: red, yellow, green, cyan,
/// blue, magenta, white, black.
pub const MIP_TINTS: [[f32; 3]; 8] = [
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 1.0, 1.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [1.0, 1.0, 1.0],
    [0.0, 0.0, 0.0],
];

/// `mip_tint`: each level mixed half and half with its tint in linear light (alpha kept), so
/// the level a pixel reads shows whatever the texture's own colours.
pub fn tint_levels(levels: &mut [Rgba8], srgb: bool) {
    for (k, level) in levels.iter_mut().enumerate() {
        let tint = MIP_TINTS[k % MIP_TINTS.len()];
        let px: Vec<[f32; 4]> = to_linear(level, srgb)
            .into_iter()
            .map(|p| [0.5 * (p[0] + tint[0]), 0.5 * (p[1] + tint[1]), 0.5 * (p[2] + tint[2]), p[3]])
            .collect();
        *level = from_linear(level.width, level.height, &px, srgb);
    }
}

/// The full box-filtered mip chain of `base`, averaged in linear light when `srgb`.
pub fn mip_chain_cpu(base: &Rgba8, srgb: bool) -> Vec<Rgba8> {
    mip_chain(base, srgb, MipKernel::Box)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::procedural::procedural;
    use footprint_scene::Procedural;

    #[test]
    fn box_weights_give_every_input_equal_total_weight() {
        for n in [1u32, 2, 3, 7, 8, 77, 255] {
            let mut total = vec![0.0f32; n as usize];
            for taps in box_weights(n) {
                let s: f32 = taps.iter().map(|t| t.1).sum();
                assert!((s - 1.0).abs() < 1e-6, "weights sum to {s}");
                for (i, w) in taps {
                    total[i as usize] += w;
                }
            }
            let m = (n / 2).max(1) as f32;
            for t in total {
                assert!((t - m / n as f32).abs() < 1e-6, "n={n}: an input got weight {t}");
            }
        }
    }

    #[test]
    fn lanczos3_is_one_at_zero_zero_at_the_other_integers_and_compact() {
        assert_eq!(lanczos3(0.0), 1.0);
        for k in [1.0, 2.0, -1.0, -2.0] {
            assert!(lanczos3(k).abs() < 1e-12, "L({k}) = {}", lanczos3(k));
        }
        assert_eq!(lanczos3(3.0), 0.0);
        assert_eq!(lanczos3(-4.5), 0.0);
        assert!(lanczos3(1.5) < 0.0, "the first negative lobe");
        assert!((lanczos3(0.5) - lanczos3(-0.5)).abs() < 1e-15);
    }

    #[test]
    fn lanczos3_weights_are_normalised_contiguous_clamped_and_symmetric() {
        for n in [1u32, 2, 3, 5, 8, 37, 77, 128, 255, 256] {
            let taps = lanczos3_weights(n);
            assert_eq!(taps.len() as u32, (n / 2).max(1));
            for t in &taps {
                let s: f32 = t.iter().map(|t| t.1).sum();
                assert!((s - 1.0).abs() < 1e-5, "n={n}: weights sum to {s}");
                assert!(t.windows(2).all(|p| p[1].0 == p[0].0 + 1), "n={n}: taps not contiguous");
                assert!(t.iter().all(|&(j, _)| j < n), "n={n}: a tap beyond the edge");
            }
            // Mirror symmetry: output i seen from the other edge is output m - 1 - i.
            let m = taps.len();
            for i in 0..m {
                let (a, b) = (&taps[i], &taps[m - 1 - i]);
                assert_eq!(a.len(), b.len());
                for (x, y) in a.iter().zip(b.iter().rev()) {
                    assert_eq!(x.0 + y.0, n - 1);
                    assert!((x.1 - y.1).abs() < 1e-6, "n={n} i={i}");
                }
            }
        }
        // Away from the edges an even size has the 12 taps L((k - 5.5) / 2) / sum.
        let t = &lanczos3_weights(64)[10];
        assert_eq!(t.len(), 12);
        assert_eq!(t[0].0, 15);
        let raw: Vec<f64> = (0..12).map(|k| lanczos3((k as f64 - 5.5) / 2.0)).collect();
        let sum: f64 = raw.iter().sum();
        for (k, &(_, w)) in t.iter().enumerate() {
            assert!((w as f64 - raw[k] / sum).abs() < 1e-7);
        }
    }

    /// What the better kernel buys: a sinusoid the next level can hold (0.1 cycles per input
    /// texel) keeps more of its amplitude, and one it cannot (0.4, beyond the new Nyquist
    /// limit of 0.25) aliases far less.
    #[test]
    fn lanczos3_passes_more_below_and_aliases_less_above_the_new_nyquist_limit() {
        let amplitude_after = |kernel: MipKernel, f: f64| {
            let n = 512u32;
            let px: Vec<[f32; 4]> =
                (0..n).map(|x| [(0.5 + 0.5 * (2.0 * std::f64::consts::PI * f * (x as f64 + 0.5)).cos()) as f32; 4]).collect();
            let (_, _, out) = downsample(kernel, n, 1, &px);
            // The output is 0.5 + 0.5·H·cos(2πf·c) at its centres c = 2i + 1: fit H over the
            // interior, away from the edges (a symmetric kernel shifts no phase).
            let (mut num, mut den) = (0.0, 0.0);
            for (i, p) in out.iter().enumerate().take(240).skip(16) {
                let c = (2.0 * std::f64::consts::PI * f * (2 * i + 1) as f64).cos();
                num += (p[0] as f64 - 0.5) * c;
                den += 0.5 * c * c;
            }
            num / den
        };
        let (box_lo, lz_lo) = (amplitude_after(MipKernel::Box, 0.1), amplitude_after(MipKernel::Lanczos3, 0.1));
        let (box_hi, lz_hi) = (amplitude_after(MipKernel::Box, 0.4), amplitude_after(MipKernel::Lanczos3, 0.4));
        // Box passes cos(π f): 0.95 at 0.1 and 0.31 at 0.4; Lanczos-3 1.01 and -0.01.
        assert!((box_lo - (std::f64::consts::PI * 0.1).cos()).abs() < 1e-3, "box at 0.1: {box_lo}");
        assert!((box_hi - (std::f64::consts::PI * 0.4).cos()).abs() < 1e-3, "box at 0.4: {box_hi}");
        assert!(lz_lo > 0.99 && lz_lo < 1.03, "lanczos3 at 0.1: {lz_lo} (box {box_lo})");
        assert!(lz_hi.abs() < 0.03, "lanczos3 at 0.4: {lz_hi} (box {box_hi})");
    }

    #[test]
    fn downsampling_a_constant_gives_the_constant_for_every_kernel_and_size() {
        for kernel in [MipKernel::Box, MipKernel::Lanczos3] {
            for (w, h) in [(1, 1), (2, 1), (3, 7), (255, 77), (37, 1)] {
                let px = vec![[0.25f32, 0.5, 0.75, 1.0]; (w * h) as usize];
                let (_, _, out) = downsample(kernel, w, h, &px);
                for p in out {
                    for (c, want) in p.iter().zip([0.25, 0.5, 0.75, 1.0]) {
                        assert!((c - want).abs() < 1e-5, "{kernel:?} {w}×{h}: {c} for {want}");
                    }
                }
            }
        }
    }

    #[test]
    fn lanczos3_ringing_is_clamped_to_the_unit_range() {
        // A hard black/white edge rings below 0 and above 1 before the clamp.
        let px: Vec<[f32; 4]> = (0..32).map(|x| [if x < 16 { 0.0 } else { 1.0 }; 4]).collect();
        let (_, _, out) = downsample(MipKernel::Lanczos3, 32, 1, &px);
        assert!(out.iter().all(|p| p.iter().all(|v| (0.0..=1.0).contains(v))));
        assert!(out.iter().any(|p| p[0] == 0.0) && out.iter().any(|p| p[0] == 1.0));
    }

    #[test]
    fn chain_goes_down_to_one_texel_and_keeps_the_mean() {
        // Wide and tall: the chain goes on while either side is above one texel.
        for size in [[255, 77], [77, 255]] {
            let img = procedural(&Procedural::ValueNoise { size, cell: 16, octaves: 3, seed: 7 }, false);
            let chain = mip_chain_cpu(&img, false);
            assert_eq!(chain.len() as u32, mip_level_count(size[0], size[1]), "{size:?}");
            let last = chain.last().unwrap();
            assert_eq!((last.width, last.height), (1, 1), "{size:?}");
            let mean: f32 = img.texels.chunks_exact(4).map(|t| t[0] as f32).sum::<f32>() / (255.0 * 77.0);
            assert!((last.texels[0] as f32 - mean).abs() <= 1.0, "{size:?}: {} vs {mean}", last.texels[0]);
        }
    }

    #[test]
    fn srgb_mips_average_in_linear_light() {
        // Black and white texels: the linear mean 0.5 encodes to 188, not the naive 128.
        let img = Rgba8 { width: 2, height: 1, texels: vec![0, 0, 0, 255, 255, 255, 255, 255] };
        let chain = mip_chain_cpu(&img, true);
        assert_eq!(chain[1].texels, vec![188, 188, 188, 255]);
    }
}
