//! The encoder's innermost loops written out with AVX2 intrinsics: the texels' planes, the
//! nearest palette entry of 16 texels, the sums of the moments and of least squares, and the
//! scores of one row of cluster-fit splits. Each computes exactly
//! what its portable twin in `bc1.rs` computes, operation for operation (the errors are sums
//! of exact integers, so the order of the sum does not matter either); a unit test compares
//! them on random blocks. Callers check `std::is_x86_feature_detected!("avx2")` first.

use std::arch::x86_64::*;

/// For each texel the nearest of the four palette colours `pc` (ties to the lower index):
/// Σ w·distance² and the indices packed two bits per texel. See `bc1::evaluate`.
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn nearest(c: &[[f32; 16]; 3], w: &[f32; 16], pc: &[[f32; 3]; 4]) -> (f32, u32) {
    let (mut err, mut packed) = (_mm256_setzero_ps(), _mm256_setzero_si256());
    let one = _mm256_set1_epi32(1);
    for half in 0..2 {
        let at = half * 8;
        // SAFETY: at + 8 ≤ 16, within every array.
        let (r, g, b, wt) = unsafe {
            (
                _mm256_loadu_ps(c[0].as_ptr().add(at)),
                _mm256_loadu_ps(c[1].as_ptr().add(at)),
                _mm256_loadu_ps(c[2].as_ptr().add(at)),
                _mm256_loadu_ps(w.as_ptr().add(at)),
            )
        };
        let d = |e: usize| {
            let dr = _mm256_sub_ps(r, _mm256_set1_ps(pc[e][0]));
            let dg = _mm256_sub_ps(g, _mm256_set1_ps(pc[e][1]));
            let db = _mm256_sub_ps(b, _mm256_set1_ps(pc[e][2]));
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dr, dr), _mm256_mul_ps(dg, dg)), _mm256_mul_ps(db, db))
        };
        let (d0, d1, d2, d3) = (d(0), d(1), d(2), d(3));
        let lt01 = _mm256_cmp_ps::<_CMP_LT_OQ>(d1, d0);
        let lt23 = _mm256_cmp_ps::<_CMP_LT_OQ>(d3, d2);
        let (m01, m23) = (_mm256_blendv_ps(d0, d1, lt01), _mm256_blendv_ps(d2, d3, lt23));
        let i01 = _mm256_and_si256(_mm256_castps_si256(lt01), one);
        let i23 = _mm256_add_epi32(_mm256_set1_epi32(2), _mm256_and_si256(_mm256_castps_si256(lt23), one));
        let closer = _mm256_cmp_ps::<_CMP_LT_OQ>(m23, m01);
        err = _mm256_add_ps(err, _mm256_mul_ps(_mm256_blendv_ps(m01, m23, closer), wt));
        let index = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(i01), _mm256_castsi256_ps(i23), closer));
        let base = 2 * at as i32;
        let shifts = _mm256_setr_epi32(base, base + 2, base + 4, base + 6, base + 8, base + 10, base + 12, base + 14);
        packed = _mm256_or_si256(packed, _mm256_sllv_epi32(index, shifts));
    }
    let mut lanes = [0.0f32; 8];
    let mut bits = [0u32; 8];
    // SAFETY: both arrays hold 8 lanes.
    unsafe {
        _mm256_storeu_ps(lanes.as_mut_ptr(), err);
        _mm256_storeu_si256(bits.as_mut_ptr().cast(), packed);
    }
    (lanes.iter().sum(), bits.iter().fold(0, |a, &x| a | x))
}

/// The scores (|base + P(k₂ + j)|² · 1/det, as bit patterns) of the 16 splits of one cluster-fit
/// row and their maximum. See `bc1::row_scores`.
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn row_scores(base: [f32; 3], r: &[f32; 16], g: &[f32; 16], b: &[f32; 16], inv: &[f32; 16]) -> ([u32; 16], u32) {
    let mut out = [0u32; 16];
    let mut best = _mm256_setzero_si256();
    for half in 0..2 {
        let at = half * 8;
        // SAFETY: at + 8 ≤ 16, within every array.
        unsafe {
            let x = _mm256_add_ps(_mm256_set1_ps(base[0]), _mm256_loadu_ps(r.as_ptr().add(at)));
            let y = _mm256_add_ps(_mm256_set1_ps(base[1]), _mm256_loadu_ps(g.as_ptr().add(at)));
            let z = _mm256_add_ps(_mm256_set1_ps(base[2]), _mm256_loadu_ps(b.as_ptr().add(at)));
            let len = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
            let score = _mm256_castps_si256(_mm256_mul_ps(len, _mm256_loadu_ps(inv.as_ptr().add(at))));
            best = _mm256_max_epu32(best, score);
            _mm256_storeu_si256(out.as_mut_ptr().add(at).cast(), score);
        }
    }
    let mut lanes = [0u32; 8];
    // SAFETY: 8 lanes.
    unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), best) };
    (out, lanes.iter().fold(0, |m, &x| m.max(x)))
}

/// The planes, weights and masks of `bc1::planes_portable`.
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn planes(
    texels: &[[u8; 4]; 16],
    inside: u16,
    c: &mut [[f32; 16]; 3],
    w: &mut [f32; 16],
    wc: &mut [[f32; 16]; 3],
) -> (u32, u32) {
    let byte = _mm256_set1_epi32(0xFF);
    let bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let (mut counted, mut transparent) = (0u32, 0u32);
    for half in 0..2 {
        let at = half * 8;
        // SAFETY: 8 texels of 4 bytes from texel `at` (≤ 8) are within the 16, and 8 floats
        // from `at` within each plane.
        unsafe {
            let rgba = _mm256_loadu_si256(texels.as_ptr().add(at).cast());
            let opaque = _mm256_cmpgt_epi32(_mm256_srli_epi32::<24>(rgba), _mm256_set1_epi32(super::ALPHA_THRESHOLD as i32 - 1));
            let here = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32((inside >> at) as i32), bits), bits);
            let count = _mm256_castsi256_ps(_mm256_and_si256(opaque, here));
            let weight = _mm256_and_ps(count, _mm256_set1_ps(1.0));
            _mm256_storeu_ps(w.as_mut_ptr().add(at), weight);
            counted |= (_mm256_movemask_ps(count) as u32) << at;
            transparent |= (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_andnot_si256(opaque, here))) as u32) << at;
            for (ch, (plane, weighted)) in c.iter_mut().zip(wc.iter_mut()).enumerate() {
                let v = match ch {
                    0 => rgba,
                    1 => _mm256_srli_epi32::<8>(rgba),
                    _ => _mm256_srli_epi32::<16>(rgba),
                };
                let f = _mm256_cvtepi32_ps(_mm256_and_si256(v, byte));
                _mm256_storeu_ps(plane.as_mut_ptr().add(at), f);
                _mm256_storeu_ps(weighted.as_mut_ptr().add(at), _mm256_mul_ps(f, weight));
            }
        }
    }
    (counted, transparent)
}

/// The eight lane sums of eight vectors, one per output lane (for exact integer sums the
/// order of the additions does not matter).
#[target_feature(enable = "avx2")]
fn sums8(v: [__m256; 8]) -> [f32; 8] {
    let t = [_mm256_hadd_ps(v[0], v[1]), _mm256_hadd_ps(v[2], v[3]), _mm256_hadd_ps(v[4], v[5]), _mm256_hadd_ps(v[6], v[7])];
    let (u0, u1) = (_mm256_hadd_ps(t[0], t[1]), _mm256_hadd_ps(t[2], t[3]));
    let r = _mm256_add_ps(_mm256_permute2f128_ps::<0x20>(u0, u1), _mm256_permute2f128_ps::<0x31>(u0, u1));
    let mut out = [0.0f32; 8];
    // SAFETY: 8 lanes.
    unsafe { _mm256_storeu_ps(out.as_mut_ptr(), r) };
    out
}

/// The exact sums of `bc1::moment_sums`: [Σw, Σwc₀, Σwc₁, Σwc₂, Σwc₀c₀, Σwc₀c₁, Σwc₀c₂,
/// Σwc₁c₁, Σwc₁c₂, Σwc₂c₂].
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn moment_sums(c: &[[f32; 16]; 3], w: &[f32; 16], wc: &[[f32; 16]; 3]) -> [f32; 10] {
    let mut acc = [_mm256_setzero_ps(); 10];
    for half in 0..2 {
        let at = half * 8;
        // SAFETY: at + 8 ≤ 16, within every array.
        let load = |p: &[f32; 16]| unsafe { _mm256_loadu_ps(p.as_ptr().add(at)) };
        let (c0, c1, c2) = (load(&c[0]), load(&c[1]), load(&c[2]));
        let (w0, w1, w2) = (load(&wc[0]), load(&wc[1]), load(&wc[2]));
        let terms = [
            load(w),
            w0,
            w1,
            w2,
            _mm256_mul_ps(w0, c0),
            _mm256_mul_ps(w0, c1),
            _mm256_mul_ps(w0, c2),
            _mm256_mul_ps(w1, c1),
            _mm256_mul_ps(w1, c2),
            _mm256_mul_ps(w2, c2),
        ];
        for (a, t) in acc.iter_mut().zip(terms) {
            *a = _mm256_add_ps(*a, t);
        }
    }
    let first = sums8([acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6], acc[7]]);
    let last = sums8([
        acc[8],
        acc[9],
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
        _mm256_setzero_ps(),
    ]);
    [first[0], first[1], first[2], first[3], first[4], first[5], first[6], first[7], last[0], last[1]]
}

/// The exact sums of `bc1::least_squares_sums`: with αₖ = `scaled`[index] per texel,
/// [Σwαₖ, Σwαₖ², Σwαₖc₀, Σwαₖc₁, Σwαₖc₂].
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn least_squares_sums(c: &[[f32; 16]; 3], w: &[f32; 16], indices: u32, scaled: [f32; 4]) -> [f32; 5] {
    let table = _mm256_setr_ps(scaled[0], scaled[1], scaled[2], scaled[3], 0.0, 0.0, 0.0, 0.0);
    let all = _mm256_set1_epi32(indices as i32);
    let mut acc = [_mm256_setzero_ps(); 5];
    for half in 0..2 {
        let at = half * 8;
        let base = 2 * at as i32;
        let shifts = _mm256_setr_epi32(base, base + 2, base + 4, base + 6, base + 8, base + 10, base + 12, base + 14);
        let index = _mm256_and_si256(_mm256_srlv_epi32(all, shifts), _mm256_set1_epi32(3));
        let alpha = _mm256_permutevar8x32_ps(table, index);
        // SAFETY: at + 8 ≤ 16, within every array.
        let load = |p: &[f32; 16]| unsafe { _mm256_loadu_ps(p.as_ptr().add(at)) };
        let wa = _mm256_mul_ps(load(w), alpha);
        let terms =
            [wa, _mm256_mul_ps(wa, alpha), _mm256_mul_ps(wa, load(&c[0])), _mm256_mul_ps(wa, load(&c[1])), _mm256_mul_ps(wa, load(&c[2]))];
        for (a, t) in acc.iter_mut().zip(terms) {
            *a = _mm256_add_ps(*a, t);
        }
    }
    let z = _mm256_setzero_ps();
    let s = sums8([acc[0], acc[1], acc[2], acc[3], acc[4], z, z, z]);
    [s[0], s[1], s[2], s[3], s[4]]
}

/// The texels of a group of eight whole blocks side by side, as `bc1::lanes::group_texels_portable`
/// gives them: `rows` are the group's four texel rows (32 RGBA texels each), and texel i of
/// block l lands at [i][l]. Each row is a 4×4 transpose of 32-bit texels within the 128-bit
/// halves (unpacks), then a permutation that puts the blocks back in order.
///
/// # Safety
/// The processor must support AVX2.
#[target_feature(enable = "avx2")]
pub unsafe fn group_texels(rows: [&[u8; 128]; 4]) -> [[u32; 8]; 16] {
    let mut px = [[0u32; 8]; 16];
    // After the unpacks lane p holds block [0, 2, 4, 6, 1, 3, 5, 7][p].
    let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for (row, run) in rows.iter().enumerate() {
        // SAFETY: four loads of 32 bytes within the row's 128.
        let r: [__m256i; 4] = std::array::from_fn(|k| unsafe { _mm256_loadu_si256(run.as_ptr().add(32 * k).cast()) });
        let (t0, t1) = (_mm256_unpacklo_epi32(r[0], r[1]), _mm256_unpackhi_epi32(r[0], r[1]));
        let (t2, t3) = (_mm256_unpacklo_epi32(r[2], r[3]), _mm256_unpackhi_epi32(r[2], r[3]));
        let cols =
            [_mm256_unpacklo_epi64(t0, t2), _mm256_unpackhi_epi64(t0, t2), _mm256_unpacklo_epi64(t1, t3), _mm256_unpackhi_epi64(t1, t3)];
        for (col, v) in cols.into_iter().enumerate() {
            // SAFETY: 8 lanes into an array of 8.
            unsafe { _mm256_storeu_si256(px[row * 4 + col].as_mut_ptr().cast(), _mm256_permutevar8x32_epi32(v, order)) };
        }
    }
    px
}
