//! Unit tests of the BC1 decoder, tables and encoder. Each would fail for a wrong
//! implementation: the decoder against exact rational arithmetic, the tables against brute
//! force over every endpoint pair, the encoder against the best single colour of each block.

use super::*;

thread_local! {
    /// Set on a test's thread: the encoder uses its portable kernels only.
    pub static PORTABLE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

use crate::rng::SplitMix64 as Rng;

/// Squared RGB error of the counted texels (inside and opaque) of a decoded block.
fn block_error(texels: &[[u8; 4]; 16], inside: u16, decoded: &[[u8; 4]; 16]) -> u32 {
    (0..16)
        .filter(|&i| inside >> i & 1 == 1 && texels[i][3] >= ALPHA_THRESHOLD)
        .map(|i| (0..3).map(|c| (texels[i][c] as i32 - decoded[i][c] as i32).pow(2) as u32).sum::<u32>())
        .sum()
}

/// Every 8-bit value one channel of a single-colour block can decode to, by brute force over
/// all endpoint pairs: (values at (2a+b)/3, values at (a+b)/2), for 5 or 6 bits.
fn decodable(bits: u32) -> (Vec<u8>, Vec<u8>) {
    let expand = |q: u8| if bits == 5 { expand5(q) } else { expand6(q) };
    let (mut third_set, mut half_set) = (vec![false; 256], vec![false; 256]);
    for a in 0..1u8 << bits {
        for b in 0..1u8 << bits {
            let (x, y) = (expand(a) as f64, expand(b) as f64);
            third_set[((2.0 * x + y) / 3.0 + 0.5).floor() as usize] = true;
            half_set[((x + y) / 2.0 + 0.5).floor() as usize] = true;
        }
    }
    let list = |s: Vec<bool>| (0..256).filter(|&v| s[v]).map(|v| v as u8).collect();
    (list(third_set), list(half_set))
}

/// The least squared error of the counted texels of a block decoding to one colour, by brute
/// force over every decodable colour of each mode (only the 3-colour mode when a counted
/// texel's block also has transparent texels).
fn best_single_colour_error(texels: &[[u8; 4]; 16], inside: u16) -> u32 {
    let counted: Vec<usize> = (0..16).filter(|&i| inside >> i & 1 == 1 && texels[i][3] >= ALPHA_THRESHOLD).collect();
    let transparent = (0..16).any(|i| inside >> i & 1 == 1 && texels[i][3] < ALPHA_THRESHOLD);
    let (five, six) = (decodable(5), decodable(6));
    let channel = |values: &Vec<u8>, c: usize| {
        values.iter().map(|&v| counted.iter().map(|&i| (texels[i][c] as i32 - v as i32).pow(2) as u32).sum::<u32>()).min().unwrap()
    };
    type Palettes = (Vec<u8>, Vec<u8>);
    let mode = |f: fn(&Palettes) -> &Vec<u8>| channel(f(&five), 0) + channel(f(&six), 1) + channel(f(&five), 2);
    let three = mode(|s| &s.1);
    if transparent {
        three
    } else {
        three.min(mode(|s| &s.0))
    }
}

#[test]
fn bit_replication_expands_to_within_one_level_of_exact() {
    // Bit replication is what decoders and GPUs do; it is not q·255/31 rounded for 4 of the
    // 32 5-bit levels (3 → 24, not 25) and 10 of the 64 6-bit levels, off by under 0.72.
    let count = |bits: u32, e: fn(u8) -> u8| {
        let max = (1u32 << bits) - 1;
        let mut differ = 0;
        for q in 0..=max as u8 {
            let exact = q as f64 * 255.0 / max as f64;
            assert!((e(q) as f64 - exact).abs() < 0.72, "{bits} bits, level {q}");
            differ += (e(q) != exact.round() as u8) as u32;
        }
        assert_eq!((e(0), e(max as u8)), (0, 255));
        differ
    };
    assert_eq!((count(5, expand5), count(6, expand6)), (4, 10));
    assert_eq!((expand5(3), expand6(11)), (24, 44));
}

#[test]
fn quantisation_picks_the_nearest_expanded_level() {
    for v in 0..=255u8 {
        let nearest = |bits: u32, e: fn(u8) -> u8| (0..1u8 << bits).min_by_key(|&q| (e(q) as i32 - v as i32).abs()).unwrap();
        assert_eq!(nearest5(v as u32), nearest(5, expand5) as u32, "5 bits, {v}");
        assert_eq!(nearest6(v as u32), nearest(6, expand6) as u32, "6 bits, {v}");
    }
}

#[test]
fn spread_bits_moves_bit_i_to_bit_2i() {
    for m in [0u32, 1, 0x8000, 0xFFFF, 0xA5C3] {
        let expect = (0..16).fold(0, |acc, i| acc | (m >> i & 1) << (2 * i));
        assert_eq!(spread_bits(m), expect, "{m:#x}");
    }
}

#[test]
fn packing_round_trips_every_colour() {
    for c in 0..=u16::MAX {
        assert_eq!(pack(levels(c)), c);
    }
    assert_eq!(unpack565(0xF800), [255, 0, 0]);
    assert_eq!(unpack565(0x07E0), [0, 255, 0]);
    assert_eq!(unpack565(0x001F), [0, 0, 255]);
}

#[test]
fn the_palette_is_the_specification_in_exact_arithmetic() {
    // Known values: white and black endpoints.
    assert_eq!(palette(0xFFFF, 0x0000), [[255, 255, 255, 255], [0, 0, 0, 255], [170, 170, 170, 255], [85, 85, 85, 255]]);
    assert_eq!(palette(0x0000, 0xFFFF), [[0, 0, 0, 255], [255, 255, 255, 255], [128, 128, 128, 255], [0, 0, 0, 0]]);
    // Equal endpoints are the 3-colour mode: index 3 is transparent.
    assert_eq!(palette(0x1234, 0x1234)[3], [0, 0, 0, 0]);
    // Every pair against (2a + b)/3, (a + 2b)/3 and (a + b)/2 in f64, rounded to nearest.
    let mut rng = Rng(1);
    for _ in 0..20000 {
        let (c0, c1) = (rng.next_u64() as u16, rng.next_u64() as u16);
        let (a, b) = (unpack565(c0), unpack565(c1));
        let p = palette(c0, c1);
        for ch in 0..3 {
            let (x, y) = (a[ch] as f64, b[ch] as f64);
            let round = |v: f64| (v + 0.5).floor() as u8;
            assert_eq!(p[0][ch], a[ch]);
            assert_eq!(p[1][ch], b[ch]);
            if c0 > c1 {
                assert_eq!(p[2][ch], round((2.0 * x + y) / 3.0), "{c0:04x} {c1:04x}");
                assert_eq!(p[3][ch], round((x + 2.0 * y) / 3.0), "{c0:04x} {c1:04x}");
            } else {
                assert_eq!(p[2][ch], round((x + y) / 2.0), "{c0:04x} {c1:04x}");
                assert_eq!(p[3], [0, 0, 0, 0]);
            }
        }
    }
}

#[test]
fn indices_are_two_bits_per_texel_row_major_little_endian() {
    // Texel i takes index i % 4: bits 2i..2i+2 of the u32 after the colours.
    let indices = (0..16).fold(0u32, |acc, i| acc | ((i % 4) as u32) << (2 * i));
    let block = join_block(0xF800, 0x001F, indices);
    assert_eq!(&block[4..], &[0xE4, 0xE4, 0xE4, 0xE4]);
    let p = palette(0xF800, 0x001F);
    let texels = decode_block(&block);
    for i in 0..16 {
        assert_eq!(texels[i], p[i % 4], "texel {i}");
    }
    // decode_image places block (bx, by) at texels (4bx.., 4by..) and crops partial blocks.
    let mut blocks = vec![0u8; 2 * BLOCK_BYTES];
    blocks[BLOCK_BYTES..].copy_from_slice(&join_block(0xFFFF, 0, 0));
    let img = decode_image(6, 3, &blocks).unwrap();
    assert_eq!((img.width, img.height), (6, 3));
    assert_eq!(&img.texels[4 * 4..][..4], &[255, 255, 255, 255], "texel (4, 0) is in the second block");
    assert_eq!(&img.texels[3 * 4..][..4], &[0, 0, 0, 255], "texel (3, 0) in the first");
    assert!(decode_image(9, 3, &blocks).is_err(), "3 blocks are needed");
}

#[test]
fn single_colour_tables_are_optimal() {
    // Every value of each table is the nearest decodable one (brute force), and it decodes so.
    for (bits, kind) in [(5u32, 0usize), (6, 1)] {
        let (third_set, half_set) = decodable(bits);
        let expand = |q: u8| if bits == 5 { expand5(q) } else { expand6(q) };
        for (point, set) in [(0usize, &third_set), (1, &half_set)] {
            let mut worst = 0;
            for v in 0..=255u8 {
                let e = SINGLE[point][kind][v as usize];
                let best = set.iter().map(|&u| u.abs_diff(v)).min().unwrap();
                assert_eq!(e.value.abs_diff(v), best, "{bits} bits, point {point}, value {v}");
                let (a, b) = (expand(e.hi), expand(e.lo));
                assert_eq!(e.value, if point == 0 { third(a, b) } else { half(a, b) });
                worst = worst.max(best);
            }
            // Measured: every 8-bit value is within one level, except at (a+b)/2 with 5 bits
            // (within two).
            assert_eq!(worst, if (bits, point) == (5, 1) { 2 } else { 1 }, "{bits} bits, point {point}");
        }
    }
}

#[test]
fn single_colour_blocks_decode_to_the_optimal_colour() {
    let mut rng = Rng(2);
    let mut colours: Vec<[u8; 3]> = (0..=255u8).map(|v| [v, v, v]).collect();
    colours.extend((0..1000).map(|_| [rng.byte(), rng.byte(), rng.byte()]));
    for c in colours {
        let texels = [[c[0], c[1], c[2], 255]; 16];
        let best = best_single_colour_error(&texels, 0xFFFF);
        for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
            let decoded = decode_block(&encode_block(&texels, 0xFFFF, mode));
            assert_eq!(block_error(&texels, 0xFFFF, &decoded), best, "{c:?} {mode:?}");
            // One colour in, one colour out, at most one level off per channel.
            assert!(decoded.iter().all(|d| (0..3).all(|ch| d[ch].abs_diff(c[ch]) <= 1) && d[3] == 255), "{c:?}");
        }
    }
}

/// Blocks of many kinds: noise, gradients, two colours, near-greys, bright and dark, with and
/// without transparent texels, with and without texels outside the image.
fn test_blocks(seed: u64, count: usize) -> Vec<([[u8; 4]; 16], u16)> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|k| {
            let base = [rng.byte(), rng.byte(), rng.byte()];
            let spread = [1, 4, 16, 64, 255][k % 5];
            let mut texels = [[0u8; 4]; 16];
            for (i, t) in texels.iter_mut().enumerate() {
                let jitter = |rng: &mut Rng, b: u8| (b as i32 + rng.below(2 * spread + 1) as i32 - spread as i32).clamp(0, 255) as u8;
                *t = match k % 4 {
                    0 => [jitter(&mut rng, base[0]), jitter(&mut rng, base[1]), jitter(&mut rng, base[2]), 255],
                    1 => {
                        let s = (i as u32 * spread / 15).min(255) as u8;
                        [base[0].saturating_add(s), base[1].saturating_add(s / 2), base[2].saturating_sub(s), 255]
                    }
                    2 => {
                        if rng.below(2) == 0 {
                            [base[0], base[1], base[2], 255]
                        } else {
                            [!base[0], base[1] / 2, !base[2], 255]
                        }
                    }
                    _ => {
                        let g = jitter(&mut rng, base[0]);
                        [g, g, g, 255]
                    }
                };
                if k % 3 == 0 && rng.below(4) == 0 {
                    t[3] = rng.below(128) as u8; // a cutout
                }
            }
            let inside = if k % 7 == 0 { 0x0377 } else { 0xFFFF }; // a 3×3 corner (partial block)
            (texels, inside)
        })
        .collect()
}

#[test]
fn no_block_decodes_worse_than_its_best_single_colour() {
    for (texels, inside) in test_blocks(3, 400) {
        let best = best_single_colour_error(&texels, inside);
        for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
            let decoded = decode_block(&encode_block(&texels, inside, mode));
            let err = block_error(&texels, inside, &decoded);
            assert!(err <= best, "{mode:?}: error {err} > best single colour {best} for {texels:?}");
        }
    }
}

#[test]
fn mode_rules_transparent_texels_force_three_colours_and_index_3() {
    for (texels, inside) in test_blocks(4, 600) {
        for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
            let block = encode_block(&texels, inside, mode);
            let (c0, c1, indices) = split_block(&block);
            let decoded = decode_block(&block);
            let transparent = (0..16).any(|i| inside >> i & 1 == 1 && texels[i][3] < ALPHA_THRESHOLD);
            if transparent {
                assert!(c0 <= c1, "a block with transparent texels must be in the 3-colour mode");
            }
            for i in (0..16).filter(|&i| inside >> i & 1 == 1) {
                let index = indices >> (2 * i) & 3;
                let opaque = texels[i][3] >= ALPHA_THRESHOLD;
                // Alpha comes out as one bit: 255 for opaque texels, 0 (black) for the others.
                assert_eq!(decoded[i][3], if opaque { 255 } else { 0 }, "{mode:?} texel {i}");
                if !opaque {
                    assert_eq!((index, decoded[i]), (3, [0, 0, 0, 0]));
                } else if c0 <= c1 {
                    assert_ne!(index, 3, "an opaque texel never takes the transparent entry");
                }
            }
        }
    }
}

#[test]
fn four_colour_mode_is_used_when_it_is_better() {
    // Four collinear colours exactly on a 4-colour palette: only the 4-colour mode fits them.
    let (c0, c1) = (pack([28, 60, 3]), pack([2, 5, 30]));
    let p = palette(c0, c1);
    let texels: [[u8; 4]; 16] = std::array::from_fn(|i| p[i % 4]);
    for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
        let block = encode_block(&texels, 0xFFFF, mode);
        let (e0, e1, _) = split_block(&block);
        assert!(e0 > e1, "{mode:?} chose the 3-colour mode for a 4-colour palette");
        assert_eq!(block_error(&texels, 0xFFFF, &decode_block(&block)), 0, "{mode:?}");
    }
}

#[test]
fn endpoints_round_trip_through_encode() {
    // Blocks that are exactly some palette (both modes, every index used) encode with no error
    // in the high-quality mode.
    let mut rng = Rng(5);
    for k in 0..300 {
        let (mut c0, mut c1) = (rng.next_u64() as u16, rng.next_u64() as u16);
        if c0 == c1 {
            continue;
        }
        if (k % 2 == 0) != (c0 > c1) {
            std::mem::swap(&mut c0, &mut c1);
        }
        let p = palette(c0, c1);
        let entries = if c0 > c1 { 4 } else { 3 };
        let texels: [[u8; 4]; 16] = std::array::from_fn(|i| p[if i < entries { i } else { rng.below(entries as u32) as usize }]);
        let decoded = decode_block(&encode_block(&texels, 0xFFFF, Bc1Mode::Hq));
        assert_eq!(block_error(&texels, 0xFFFF, &decoded), 0, "{c0:04x} {c1:04x}");
    }
}

#[test]
fn high_quality_is_never_worse_than_fast() {
    let (mut fast, mut hq) = (0u64, 0u64);
    for (texels, inside) in test_blocks(6, 400) {
        let err = |mode| block_error(&texels, inside, &decode_block(&encode_block(&texels, inside, mode)));
        let (f, h) = (err(Bc1Mode::Fast), err(Bc1Mode::Hq));
        assert!(h <= f, "hq {h} > fast {f}");
        (fast, hq) = (fast + f as u64, hq + h as u64);
    }
    // And better in sum: measured 2.7% less squared error on these blocks (noise dominates
    // them); at least 1%.
    assert!(hq * 100 < fast * 99, "hq {hq} vs fast {fast}");
}

fn noise_image(w: u32, h: u32, seed: u64) -> Rgba8 {
    let mut rng = Rng(seed);
    let texels = (0..w * h)
        .flat_map(|i| {
            let (x, y) = (i % w, i / w);
            let n = rng.below(24) as u8;
            [(x * 255 / w.max(2)) as u8 ^ n, (y * 255 / h.max(2)) as u8, n.wrapping_mul(9), 255]
        })
        .collect();
    Rgba8 { width: w, height: h, texels }
}

#[test]
fn threads_do_not_change_the_encoding() {
    let img = noise_image(61, 37, 7);
    for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
        let one = encode_image(&img, mode, 1);
        assert_eq!(one.len(), level_bytes(61, 37));
        assert_eq!(encode_image(&img, mode, 3), one, "{mode:?}");
    }
}

#[test]
fn odd_sizes_encode_only_their_texels() {
    for (w, h) in [(1, 1), (2, 2), (5, 3), (3, 7), (4, 4)] {
        let img = noise_image(w, h, 8);
        for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
            let blocks = encode_image(&img, mode, 1);
            assert_eq!(blocks.len(), level_bytes(w, h));
            let decoded = decode_image(w, h, &blocks).unwrap();
            assert_eq!((decoded.width, decoded.height), (w, h));
            // Block by block, no worse than the best single colour of the texels inside.
            let (bw, bh) = block_counts(w, h);
            for by in 0..bh {
                for bx in 0..bw {
                    let (texels, inside) = gather(&img, bx, by);
                    let block = &blocks[((by * bw + bx) as usize) * BLOCK_BYTES..][..BLOCK_BYTES];
                    let err = block_error(&texels, inside, &decode_block(block));
                    assert!(err <= best_single_colour_error(&texels, inside), "{w}×{h} {mode:?} block ({bx}, {by})");
                }
            }
        }
    }
    // A 1×1 image is one colour: it decodes to the optimal single colour.
    let img = Rgba8 { width: 1, height: 1, texels: vec![200, 13, 77, 255] };
    let d = decode_image(1, 1, &encode_image(&img, Bc1Mode::Fast, 1)).unwrap();
    assert!(d.texels[..3].iter().zip(&img.texels[..3]).all(|(a, b)| a.abs_diff(*b) <= 1), "{:?}", d.texels);
}

#[test]
fn black_white_and_transparent_images() {
    for (colour, expect) in
        [([0u8, 0, 0, 255], [0u8, 0, 0, 255]), ([255, 255, 255, 255], [255, 255, 255, 255]), ([90, 10, 200, 0], [0, 0, 0, 0])]
    {
        let img = Rgba8 { width: 8, height: 4, texels: colour.repeat(32) };
        for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
            let d = decode_image(8, 4, &encode_image(&img, mode, 1)).unwrap();
            assert!(d.texels.chunks_exact(4).all(|t| t == expect), "{colour:?} {mode:?}");
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_kernels_match_the_portable_ones() {
    if !std::is_x86_feature_detected!("avx2") {
        return;
    }
    let mut rng = Rng(9);
    for _ in 0..2000 {
        let texels: [[u8; 4]; 16] = std::array::from_fn(|_| [rng.byte(), rng.byte(), rng.byte(), rng.byte()]);
        let inside = rng.next_u64() as u16;
        let (mut a, mut b) = ([[0.0; 16]; 3], [[0.0; 16]; 3]);
        let (mut wa, mut wb) = ([0.0; 16], [0.0; 16]);
        let (mut ca, mut cb) = ([[0.0; 16]; 3], [[0.0; 16]; 3]);
        let masks = planes_portable(&texels, inside, &mut a, &mut wa, &mut ca);
        // SAFETY: AVX2 was detected above.
        assert_eq!(masks, unsafe { avx2::planes(&texels, inside, &mut b, &mut wb, &mut cb) });
        assert_eq!((a, wa, ca), (b, wb, cb));
        let w: [f32; 16] = std::array::from_fn(|_| rng.below(2) as f32);
        let pc: [[f32; 3]; 4] = std::array::from_fn(|_| [rng.byte() as f32, rng.byte() as f32, rng.byte() as f32]);
        // SAFETY: as above.
        assert_eq!(nearest_portable(&a, &w, &pc), unsafe { avx2::nearest(&a, &w, &pc) });
        let mut t = Texels { c: a, w, wc: [[0.0; 16]; 3], n: 0.0, mean: [0.0; 3] };
        for ch in 0..3 {
            for i in 0..16 {
                t.wc[ch][i] = t.w[i] * t.c[ch][i];
            }
        }
        // SAFETY: as above.
        assert_eq!(moment_sums_portable(&t), unsafe { avx2::moment_sums(&t.c, &t.w, &t.wc) });
        let indices = rng.next_u64() as u32;
        for scaled in [[3.0, 0.0, 2.0, 1.0], [2.0, 0.0, 1.0, 0.0]] {
            // SAFETY: as above.
            assert_eq!(least_squares_sums_portable(&t, indices, scaled), unsafe { avx2::least_squares_sums(&t.c, &t.w, indices, scaled) });
        }
        let base = [rng.byte() as f32 - 128.0, rng.byte() as f32 - 128.0, rng.byte() as f32 - 128.0];
        let inv: [f32; 16] = std::array::from_fn(|_| rng.below(1000) as f32 / 997.0);
        let centred = |p: &[f32; 16]| -> [f32; 16] { std::array::from_fn(|i| p[i] - 127.5) };
        let (r, g, bl) = (centred(&a[0]), centred(&a[1]), centred(&a[2]));
        // SAFETY: as above.
        assert_eq!(row_scores_portable(base, &r, &g, &bl, &inv), unsafe { avx2::row_scores(base, &r, &g, &bl, &inv) });
        let rows: [[u8; 128]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| rng.byte()));
        let rows = [&rows[0], &rows[1], &rows[2], &rows[3]];
        // SAFETY: as above.
        assert_eq!(lanes::group_texels_portable(rows), unsafe { avx2::group_texels(rows) });
    }
}

#[test]
fn cluster_fit_finds_the_least_squares_optimum_of_its_splits() {
    // For random blocks, no split's least-squares error (computed directly, texel by texel)
    // is below the one the cluster fit returns.
    let mut rng = Rng(10);
    for _ in 0..50 {
        let texels: [[u8; 4]; 16] = std::array::from_fn(|_| [rng.byte(), rng.byte() / 2, rng.byte() / 3, 255]);
        let (mut t, _, _) = prepare(&texels, 0xFFFF);
        let (mean, cov, n) = moments(&t);
        (t.n, t.mean) = (n, mean);
        let axis = principal_axis(cov);
        for four in [true, false] {
            let (a, b) = cluster_fit(&t, mean, axis, four).unwrap();
            let mut order: Vec<usize> = (0..16).collect();
            let proj = |i: usize| (0..3).map(|c| (t.c[c][i] - mean[c]) * axis[c]).sum::<f32>();
            order.sort_by(|&x, &y| proj(x).total_cmp(&proj(y)));
            let weights: &[f32] = if four { &[1.0, 2.0 / 3.0, 1.0 / 3.0, 0.0] } else { &[1.0, 0.5, 0.0] };
            let err_of = |alpha: &[f32; 16], a: [f32; 3], b: [f32; 3]| -> f64 {
                (0..16).map(|i| (0..3).map(|c| ((alpha[i] * a[c] + (1.0 - alpha[i]) * b[c] - t.c[c][i]) as f64).powi(2)).sum::<f64>()).sum()
            };
            // The fit's own error, with each texel at its nearest weight.
            let fit_err: f64 = (0..16)
                .map(|i| {
                    weights
                        .iter()
                        .map(|&al| (0..3).map(|c| ((al * a[c] + (1.0 - al) * b[c] - t.c[c][i]) as f64).powi(2)).sum::<f64>())
                        .fold(f64::MAX, f64::min)
                })
                .sum();
            // Some random splits, solved by least squares.
            for _ in 0..200 {
                let mut cuts: Vec<usize> = (0..weights.len() - 1).map(|_| rng.below(17) as usize).collect();
                cuts.sort();
                let mut alpha = [0.0f32; 16];
                for (rank, &i) in order.iter().enumerate() {
                    alpha[i] = weights[cuts.iter().filter(|&&c| rank >= c).count()];
                }
                // Least squares for these weights, in f64.
                let (mut aa, mut ab, mut bb, mut ap, mut bp) = (0.0f64, 0.0f64, 0.0f64, [0.0f64; 3], [0.0f64; 3]);
                for i in 0..16 {
                    let (al, be) = (alpha[i] as f64, 1.0 - alpha[i] as f64);
                    (aa, ab, bb) = (aa + al * al, ab + al * be, bb + be * be);
                    for c in 0..3 {
                        ap[c] += al * t.c[c][i] as f64;
                        bp[c] += be * t.c[c][i] as f64;
                    }
                }
                let det = aa * bb - ab * ab;
                if det.abs() < 1e-9 {
                    continue;
                }
                let sa: [f32; 3] = std::array::from_fn(|c| ((ap[c] * bb - bp[c] * ab) / det) as f32);
                let sb: [f32; 3] = std::array::from_fn(|c| ((bp[c] * aa - ap[c] * ab) / det) as f32);
                assert!(fit_err <= err_of(&alpha, sa, sb) * (1.0 + 1e-4) + 1e-2, "four={four}: {fit_err} > {}", err_of(&alpha, sa, sb));
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_portable_encoder_makes_the_same_bytes_as_the_avx2_one() {
    // Bit for bit, so an encoding does not depend on the processor.
    let mut img = noise_image(64, 36, 12);
    for (i, t) in img.texels.chunks_exact_mut(4).enumerate() {
        if i % 37 == 0 {
            t[3] = 0;
        }
    }
    for mode in [Bc1Mode::Fast, Bc1Mode::Hq] {
        let native = encode_image(&img, mode, 1);
        PORTABLE.with(|p| p.set(true));
        let portable = encode_image(&img, mode, 1);
        PORTABLE.with(|p| p.set(false));
        assert_eq!(native, portable, "{mode:?}");
    }
}

#[test]
fn eight_blocks_a_lane_each_make_the_bytes_of_one_block_at_a_time() {
    // encode_image's fast mode takes groups of eight blocks through the lanes; encode_block
    // is the one-block encoder. Images: noise over gradients (every block plain), the test
    // blocks laid out in a row (flat, cutout and grey blocks mixed into groups), a smooth
    // gradient (least squares converging early) and sizes that leave partial blocks and
    // groups, on the native and the portable kernels.
    let mut images = vec![noise_image(64, 36, 12), noise_image(61, 37, 7), noise_image(200, 8, 3)];
    let blocks = test_blocks(5, 96);
    let mut row = Rgba8 { width: 4 * blocks.len() as u32, height: 4, texels: vec![0; 16 * 4 * blocks.len()] };
    for (b, (texels, _)) in blocks.iter().enumerate() {
        for (i, t) in texels.iter().enumerate() {
            let k = ((i / 4) * row.width as usize + b * 4 + i % 4) * 4;
            row.texels[k..k + 4].copy_from_slice(t);
        }
    }
    images.push(row);
    let (w, h) = (96u32, 20u32);
    let smooth = (0..w * h).flat_map(|i| [(i % w * 2) as u8, (i / w * 9) as u8, 200 - (i % w) as u8, 255]).collect();
    images.push(Rgba8 { width: w, height: h, texels: smooth });
    for portable in [false, true] {
        PORTABLE.with(|p| p.set(portable));
        for img in &images {
            let (bw, bh) = block_counts(img.width, img.height);
            let one_at_a_time: Vec<u8> = (0..bh)
                .flat_map(|by| {
                    (0..bw).flat_map(move |bx| {
                        let (texels, inside) = gather(img, bx, by);
                        encode_block(&texels, inside, Bc1Mode::Fast)
                    })
                })
                .collect();
            assert_eq!(encode_image(img, Bc1Mode::Fast, 1), one_at_a_time, "{}×{} portable {portable}", img.width, img.height);
        }
    }
    PORTABLE.with(|p| p.set(false));
}

#[test]
fn quantisation_rounds_to_the_nearest_byte_then_level() {
    let levels_of = |v: u32| [nearest5(v) as u8, nearest6(v) as u8, nearest5(v) as u8];
    for v in 0..=255u32 {
        assert_eq!(quantise([v as f32; 3]), levels_of(v), "{v}");
        if v < 255 {
            assert_eq!(quantise([v as f32 + 0.5; 3]), levels_of(v + 1), "{v}.5 rounds up");
        }
    }
    assert_eq!(quantise([-7.0, 300.0, 255.4]), [0, 63, 31], "clamped to 0..=255");
}

#[test]
fn the_better_fit_has_the_lower_error_and_a_tie_keeps_the_first() {
    // Ties keep the fit found first: which one is part of the encoders' bytes.
    let fit = |c0: u16, err: f32| Fit { c0, c1: 0, indices: 0, err };
    assert_eq!(better(fit(1, 2.0), fit(2, 1.0)).c0, 2);
    assert_eq!(better(fit(1, 1.0), fit(2, 2.0)).c0, 1);
    assert_eq!(better(fit(1, 1.0), fit(2, 1.0)).c0, 1);
}

#[test]
fn evaluation_takes_entry_3_in_four_colour_mode_only() {
    let flat = |v: f32| Texels { c: [[v; 16]; 3], w: [1.0; 16], wc: [[v; 16]; 3], n: 16.0, mean: [v; 3] };
    // 4-colour mode (c0 > c1): white and black make entry 3 (a + 2b)/3 = 85, which texels of
    // 85 take at no error.
    let f = evaluate(&flat(85.0), 0xFFFF, 0x0000);
    assert_eq!((f.indices, f.err), (u32::MAX, 0.0));
    // 3-colour mode (equal endpoints): entry 3 is transparent black, which no texel takes;
    // black texels take entry 0 (white; the entries tie and ties go to the lower index).
    let f = evaluate(&flat(0.0), 0xFFFF, 0xFFFF);
    assert_eq!((f.indices, f.err), (0, 16.0 * 3.0 * 255.0 * 255.0));
}
