//! The fast encoder eight blocks at a time, one block per lane. `encode_block` works on the 16
//! texels of one block, so its vectors are 16 wide at most and most of its steps (the axis,
//! quantisation, the solve) are scalar; here the texel loops run across eight blocks, which
//! the compiler turns into 8-lane AVX2 operations in the AVX2 copy of `encode_row` and into
//! plain loops in the portable one.
//!
//! Each lane computes what `encode_block` computes for its block in `Bc1Mode::Fast`, operation
//! for operation: the per-block steps call the same functions (`moments_from_sums`,
//! `principal_axis`, `quantise`, `palette`, `least_squares_solve`, `single_colour_net`), the
//! texel loops do the same f32 operations in the same order (without FMA contraction), and
//! their sums are of exact integers, so the bytes are the same (a unit test compares them).
//! Only plain blocks take the lanes — whole, opaque, of more than one colour — the others
//! (rare in photos) go through `encode_block`. Every loop is written out (no
//! `std::array::from_fn`, no iterator adaptors over closures): what the compiler does not
//! inline into the AVX2 copy runs without AVX2, and a call per lane costs more than its work.

use super::*;

/// Blocks per group.
pub const LANES: usize = 8;

type Lanes = [f32; LANES];

/// One plane of a group: texel i of every block.
type Plane = [Lanes; 16];

/// A block's 5:6:5 endpoint levels (a, b).
type Levels = ([u8; 3], [u8; 3]);

/// A block's `moments`: mean, covariance, count.
type Moments = ([f32; 3], [f32; 6], f32);

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f32) -> Lanes {
    let mut out = [0.0; LANES];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// Whether `encode_block` would take the general path for this block in the 4-colour mode
/// with every texel counted: whole, opaque, not all one colour.
#[inline(always)]
fn plain(texels: &[[u8; 4]; 16], inside: u16) -> bool {
    let first = u32::from_le_bytes(texels[0]) & 0x00FF_FFFF;
    let (mut opaque, mut differ) = (true, 0u32);
    for t in texels {
        opaque &= t[3] >= ALPHA_THRESHOLD;
        differ |= (u32::from_le_bytes(*t) & 0x00FF_FFFF) ^ first;
    }
    inside == 0xFFFF && opaque && differ != 0
}

/// The group's blocks fitted to endpoints (c0, c1) per lane: the `Fit` of `evaluate` each.
#[inline(always)]
fn evaluate(c: &[Plane; 3], ends: &[(u16, u16); LANES]) -> [Fit; LANES] {
    // pc[e][ch]: palette entry e's channel ch per lane (entry 3 a copy of entry 2 in the
    // 3-colour mode, as in `evaluate`).
    let mut pc = [[[0.0f32; LANES]; 3]; 4];
    for (l, &(c0, c1)) in ends.iter().enumerate() {
        let p = palette(c0, c1);
        let p3 = if c0 > c1 { p[3] } else { p[2] };
        for (e, entry) in [p[0], p[1], p[2], p3].iter().enumerate() {
            for ch in 0..3 {
                pc[e][ch][l] = entry[ch] as f32;
            }
        }
    }
    let mut err = [0.0f32; LANES];
    let mut indices = [0u32; LANES];
    for i in 0..16 {
        for l in 0..LANES {
            let d = |e: usize| {
                let (dr, dg, db) = (c[0][i][l] - pc[e][0][l], c[1][i][l] - pc[e][1][l], c[2][i][l] - pc[e][2][l]);
                dr * dr + dg * dg + db * db
            };
            let (d0, d1, d2, d3) = (d(0), d(1), d(2), d(3));
            let (m01, i01) = if d1 < d0 { (d1, 1) } else { (d0, 0) };
            let (m23, i23) = if d3 < d2 { (d3, 3) } else { (d2, 2) };
            let closer = m23 < m01;
            err[l] += if closer { m23 } else { m01 };
            indices[l] |= (if closer { i23 } else { i01 }) << (2 * i);
        }
    }
    let mut fits = [Fit { c0: 0, c1: 0, indices: 0, err: 0.0 }; LANES];
    for (l, f) in fits.iter_mut().enumerate() {
        *f = Fit { c0: ends[l].0, c1: ends[l].1, indices: indices[l], err: err[l] };
    }
    fits
}

/// `evaluate_levels` in the 4-colour mode for every lane.
#[inline(always)]
fn evaluate_levels(c: &[Plane; 3], q: &[Levels; LANES]) -> [Fit; LANES] {
    let mut ends = [(0u16, 0u16); LANES];
    for (e, (a, b)) in ends.iter_mut().zip(q) {
        let (x, y) = (pack(*a), pack(*b));
        *e = if x > y { (x, y) } else { (y, x) };
    }
    evaluate(c, &ends)
}

/// `least_squares_sums` (every weight 1) for every lane's fit.
#[inline(always)]
fn least_squares_sums(c: &[Plane; 3], fits: &[Fit; LANES]) -> [[f32; 5]; LANES] {
    let mut scaled = [[0.0f32; 4]; LANES];
    for (s, f) in scaled.iter_mut().zip(fits) {
        *s = least_squares_weights(f.c0, f.c1).1;
    }
    let mut s = [[0.0f32; LANES]; 5];
    for i in 0..16 {
        let alpha = lanes(|l| scaled[l][(fits[l].indices >> (2 * i) & 3) as usize]);
        for l in 0..LANES {
            let a = alpha[l];
            s[0][l] += a;
            s[1][l] += a * a;
            s[2][l] += a * c[0][i][l];
            s[3][l] += a * c[1][i][l];
            s[4][l] += a * c[2][i][l];
        }
    }
    let mut out = [[0.0f32; 5]; LANES];
    for (l, o) in out.iter_mut().enumerate() {
        *o = [s[0][l], s[1][l], s[2][l], s[3][l], s[4][l]];
    }
    out
}

/// `least_squares_solve` for every lane (the same operations, element by element), the
/// solution quantised: whether the lane's system was regular, and its endpoint levels.
#[inline(always)]
fn least_squares_solve(sums: &[[f32; 5]; LANES], fits: &[Fit; LANES], moments: &[Moments; LANES]) -> ([bool; LANES], [Levels; LANES]) {
    let mut ok = [false; LANES];
    let mut ends = [[[0.0f32; LANES]; 3]; 2];
    for l in 0..LANES {
        let s = sums[l];
        let k = least_squares_weights(fits[l].c0, fits[l].c1).0;
        let (mean, _, n) = moments[l];
        let (sa, aa) = (s[0] / k, s[1] / (k * k));
        let (ab, bb) = (sa - aa, n - 2.0 * sa + aa);
        let det = aa * bb - ab * ab;
        ok[l] = det.abs() >= 1e-3;
        let inv = 1.0 / det;
        for ch in 0..3 {
            let ap = s[2 + ch] / k;
            let bp = n * mean[ch] - ap;
            ends[0][ch][l] = (ap * bb - bp * ab) * inv;
            ends[1][ch][l] = (bp * aa - ap * ab) * inv;
        }
    }
    (ok, quantise(&ends))
}

/// `quantise` for every lane's two endpoints (ends[endpoint][channel][lane]).
#[inline(always)]
fn quantise(ends: &[[Lanes; 3]; 2]) -> [Levels; LANES] {
    let mut bytes = [[[0u8; LANES]; 3]; 2];
    for e in 0..2 {
        for ch in 0..3 {
            for l in 0..LANES {
                // `quantise`'s clamp to 0..=255 and rounding of halves up; a NaN (only in a
                // lane that is not plain, whose result is dropped) becomes 0.
                let v = ends[e][ch][l];
                let v = if v >= 0.0 { v.min(255.0) } else { 0.0 };
                // SAFETY: v + 0.5 lies in [0.5, 255.5], which an i32 holds.
                bytes[e][ch][l] = unsafe { (v + 0.5).to_int_unchecked::<i32>() } as u8;
            }
        }
    }
    let mut out = [([0u8; 3], [0u8; 3]); LANES];
    for (l, o) in out.iter_mut().enumerate() {
        let level = |e: usize| [NEAREST5[bytes[e][0][l] as usize], NEAREST6[bytes[e][1][l] as usize], NEAREST5[bytes[e][2][l] as usize]];
        *o = (level(0), level(1));
    }
    out
}

/// Encode eight blocks (texels and inside masks, as `gather` gives them) in `Bc1Mode::Fast`:
/// the same bytes as `encode_block` for each.
#[inline(always)]
pub fn encode_fast(blocks: &[([[u8; 4]; 16], u16); LANES]) -> [[u8; BLOCK_BYTES]; LANES] {
    let mut is_plain = [false; LANES];
    let mut any_plain = false;
    for (p, (texels, inside)) in is_plain.iter_mut().zip(blocks) {
        *p = plain(texels, *inside);
        any_plain |= *p;
    }
    let mut out = [[0u8; BLOCK_BYTES]; LANES];
    if !any_plain {
        for (o, (texels, inside)) in out.iter_mut().zip(blocks) {
            *o = encode_block(texels, *inside, Bc1Mode::Fast);
        }
        return out;
    }
    let mut c = [[[0.0f32; LANES]; 16]; 3];
    for (l, (texels, _)) in blocks.iter().enumerate() {
        for i in 0..16 {
            for ch in 0..3 {
                c[ch][i][l] = texels[i][ch] as f32;
            }
        }
    }
    // The moments (`moment_sums` with every weight 1: exact integer sums).
    let mut m = [[0.0f32; LANES]; 10];
    for i in 0..16 {
        for l in 0..LANES {
            let (r, g, b) = (c[0][i][l], c[1][i][l], c[2][i][l]);
            m[0][l] += 1.0;
            m[1][l] += r;
            m[2][l] += g;
            m[3][l] += b;
            m[4][l] += r * r;
            m[5][l] += r * g;
            m[6][l] += r * b;
            m[7][l] += g * g;
            m[8][l] += g * b;
            m[9][l] += b * b;
        }
    }
    let mut moments: [Moments; LANES] = [([0.0; 3], [0.0; 6], 0.0); LANES];
    let mut axes = [[0.0f32; 3]; LANES];
    for l in 0..LANES {
        let mut sums = [0.0f32; 10];
        for (k, s) in sums.iter_mut().enumerate() {
            *s = m[k][l];
        }
        moments[l] = moments_from_sums(sums);
        axes[l] = principal_axis(moments[l].1);
    }
    let mean = |ch: usize| lanes(|l| moments[l].0[ch]);
    let (mr, mg, mb) = (mean(0), mean(1), mean(2));
    let axis = |ch: usize| lanes(|l| axes[l][ch]);
    let (ar, ag, ab) = (axis(0), axis(1), axis(2));
    // `range_fit`, then the inset and quantisation of `axis_fit`.
    let (mut lo, mut hi) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
    for i in 0..16 {
        for l in 0..LANES {
            let s = (c[0][i][l] - mr[l]) * ar[l] + (c[1][i][l] - mg[l]) * ag[l] + (c[2][i][l] - mb[l]) * ab[l];
            lo[l] = lo[l].min(s);
            hi[l] = hi[l].max(s);
        }
    }
    let mut ends = [[[0.0f32; LANES]; 3]; 2];
    for ch in 0..3 {
        for l in 0..LANES {
            let (a, b) = (moments[l].0[ch] + hi[l] * axes[l][ch], moments[l].0[ch] + lo[l] * axes[l][ch]);
            ends[0][ch][l] = a - (a - b) / 16.0;
            ends[1][ch][l] = b + (a - b) / 16.0;
        }
    }
    let mut q = quantise(&ends);
    let mut best = evaluate_levels(&c, &q);
    let mut last = best;
    // The least-squares passes of `axis_fit`, a lane dropping out where its loop would stop.
    let mut active = is_plain;
    for _ in 0..LEAST_SQUARES_PASSES {
        let (solved, ends) = least_squares_solve(&least_squares_sums(&c, &last), &last, &moments);
        let mut any_active = false;
        for l in 0..LANES {
            let next = ends[l];
            active[l] &= solved[l] && next != q[l];
            if active[l] {
                q[l] = next;
            }
            any_active |= active[l];
        }
        if !any_active {
            break;
        }
        let next = evaluate_levels(&c, &q);
        for l in 0..LANES {
            if active[l] {
                last[l] = next[l];
                best[l] = better(best[l], last[l]);
            }
        }
    }
    for (l, o) in out.iter_mut().enumerate() {
        let (texels, inside) = &blocks[l];
        if !is_plain[l] {
            *o = encode_block(texels, *inside, Bc1Mode::Fast);
            continue;
        }
        // No block may decode worse than its best single colour (`encode_block`'s net).
        let (mean, cov, n) = moments[l];
        let fit = single_colour_net_lazy(texels, best[l], mean, cov[0] + cov[3] + cov[5], n);
        *o = join_block(fit.c0, fit.c1, fit.indices);
    }
    out
}

/// `single_colour_net` in the 4-colour mode, the block's `Texels` made only when a single
/// colour may win (it seldom does).
#[inline(always)]
fn single_colour_net_lazy(texels: &[[u8; 4]; 16], fit: Fit, mean: [f32; 3], spread: f32, n: f32) -> Fit {
    let mut may_win = false;
    for point in 0..2 {
        let (_, _, c) = single_colour(mean, point);
        let d = rgb(|ch| mean[ch] - c[ch]);
        may_win |= spread + n * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) < fit.err * 1.001 + 1.0;
    }
    if !may_win {
        return fit;
    }
    let (t, _, _) = prepare(texels, 0xFFFF);
    single_colour_net(&t, fit, mean, spread, n, true)
}
