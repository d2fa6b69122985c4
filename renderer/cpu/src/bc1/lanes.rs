//! The fast encoder eight blocks at a time, one block per lane. `encode_block` works on the 16
//! texels of one block, so its vectors are 16 wide at most and most of its steps (the axis,
//! the palettes, quantisation, the solve) are scalar; here every step runs across eight
//! blocks, element by element over arrays of eight, which the compiler turns into 8-lane AVX2
//! operations in the AVX2 copy of `encode_row` and into plain loops (or SSE) in the portable
//! one. Portable Rust rather than intrinsics: every step is a lane-wise map or a sum over the
//! 16 texels, which the compiler vectorises by itself, and one copy of the code serves both.
//! The one exception is the read of a group's texels, a transpose (texel i of block l to
//! [i][l]), which the compiler does one texel at a time (128 loads and inserts a group):
//! `avx2::group_texels` does it with 48 shuffles, and `group_texels_portable` is its twin.
//!
//! Each lane computes what `encode_block` computes for its block in `Bc1Mode::Fast`: the same
//! f32 operations in the same order (without FMA contraction), and sums of exact integers, so
//! the bytes are the same (a unit test compares them). A plain block (whole, opaque, of more
//! than one colour) has n = 16 counted texels and a 4-colour palette, which lets some steps
//! take a form that gives the same numbers with less work:
//! - the covariance Σcc' − Σc·Σc'/16, which `moments_from_sums` evaluates in f64, is exact in
//!   f32 as (16·Σcc' − Σc·Σc')/16: both products are integers below 2²⁴;
//! - the palette and the least-squares weights use the 4-colour formulas even where c0 = c1
//!   (the 3-colour mode): then every entry is the endpoint, every texel takes index 0, and the
//!   least-squares system has the same (singular) sums either way;
//! - the single-colour net's estimate Σ|p − mean|² + 16·|mean − c|² is at least Σ|p − mean|²,
//!   so a lane whose fit already beats that by the net's margin skips the net (most do).
//!
//! Only groups of eight whole blocks take the lanes, and within a group only the plain
//! blocks; the others (rare in photos) go through `encode_block`. Every loop is written out
//! (no `std::array::from_fn`, no iterator adaptors over closures): what the compiler does not
//! inline into the AVX2 copy runs without AVX2, and a call per lane costs more than its work.

use super::*;

/// Blocks per group.
pub const LANES: usize = 8;

type Lanes = [f32; LANES];
type Ints = [u32; LANES];

/// One plane of a group: texel i of every block.
type Plane = [Lanes; 16];

/// The fits of a group: endpoints (c0 > c1 or equal), indices and error per lane.
#[derive(Clone, Copy)]
struct Fits {
    c0: Ints,
    c1: Ints,
    indices: Ints,
    err: Lanes,
}

/// Whether block columns bx..bx + LANES of block row by are whole blocks of `img`.
#[inline(always)]
pub fn whole_group(img: &Rgba8, bx: u32, by: u32) -> bool {
    (bx + LANES as u32) * 4 <= img.width && (by + 1) * 4 <= img.height
}

/// The palette colours of endpoints (c0, c1) per lane in the 4-colour mode, pc[entry][channel]
/// (`palette`'s expansion and interpolations, in integers: (2x + y + 1) / 3 as a multiply and
/// shift, exact for x, y ≤ 255).
#[inline(always)]
fn palettes(c0: &Ints, c1: &Ints) -> [[Lanes; 3]; 4] {
    let mut pc = [[[0.0f32; LANES]; 3]; 4];
    for l in 0..LANES {
        let expand = |c: u32| {
            let (r, g, b) = (c >> 11, c >> 5 & 63, c & 31);
            [(r << 3) | (r >> 2), (g << 2) | (g >> 4), (b << 3) | (b >> 2)]
        };
        let (a, b) = (expand(c0[l]), expand(c1[l]));
        for ch in 0..3 {
            let third = |x: u32, y: u32| ((2 * x + y + 1) * 43691) >> 17;
            pc[0][ch][l] = a[ch] as f32;
            pc[1][ch][l] = b[ch] as f32;
            pc[2][ch][l] = third(a[ch], b[ch]) as f32;
            pc[3][ch][l] = third(b[ch], a[ch]) as f32;
        }
    }
    pc
}

/// Every lane's block fitted to endpoints (c0, c1): the `Fit` of `evaluate` each. `squares`
/// is Σ|c|² over each block's texels. The squared distance |c − p|² = |c|² − (2c·p − |p|²):
/// the nearest entry is the one of the largest 2c·p − |p|², with fewer operations, and the
/// same choices, ties and error, as every term is an integer below 2²⁴ (exact in f32).
#[inline(always)]
fn evaluate(c: &[Plane; 3], squares: &Lanes, c0: Ints, c1: Ints) -> Fits {
    let pc = palettes(&c0, &c1);
    let (mut twice, mut norm) = ([[[0.0f32; LANES]; 3]; 4], [[0.0f32; LANES]; 4]);
    for e in 0..4 {
        for l in 0..LANES {
            for ch in 0..3 {
                twice[e][ch][l] = 2.0 * pc[e][ch][l];
            }
            norm[e][l] = pc[e][0][l] * pc[e][0][l] + pc[e][1][l] * pc[e][1][l] + pc[e][2][l] * pc[e][2][l];
        }
    }
    let mut gain = [0.0f32; LANES];
    let mut indices = [0u32; LANES];
    for i in 0..16 {
        for l in 0..LANES {
            let g = |e: usize| c[0][i][l] * twice[e][0][l] + c[1][i][l] * twice[e][1][l] + c[2][i][l] * twice[e][2][l] - norm[e][l];
            let (g0, g1, g2, g3) = (g(0), g(1), g(2), g(3));
            // The nearest of four, ties to the lower index.
            let (m01, i01) = if g1 > g0 { (g1, 1) } else { (g0, 0) };
            let (m23, i23) = if g3 > g2 { (g3, 3) } else { (g2, 2) };
            let closer = m23 > m01;
            gain[l] += if closer { m23 } else { m01 };
            indices[l] |= (if closer { i23 } else { i01 }) << (2 * i);
        }
    }
    let mut err = [0.0f32; LANES];
    for l in 0..LANES {
        err[l] = squares[l] - gain[l];
    }
    Fits { c0, c1, indices, err }
}

/// `evaluate_levels` in the 4-colour mode for every lane: endpoints x and y (5:6:5) ordered
/// so that c0 ≥ c1.
#[inline(always)]
fn evaluate_levels(c: &[Plane; 3], squares: &Lanes, x: &Ints, y: &Ints) -> Fits {
    let (mut c0, mut c1) = ([0u32; LANES], [0u32; LANES]);
    for l in 0..LANES {
        c0[l] = x[l].max(y[l]);
        c1[l] = x[l].min(y[l]);
    }
    evaluate(c, squares, c0, c1)
}

/// `quantise` for every lane's two endpoints (ends[endpoint][channel][lane]), packed to 5:6:5.
#[inline(always)]
fn quantise(ends: &[[Lanes; 3]; 2]) -> [Ints; 2] {
    let mut out = [[0u32; LANES]; 2];
    for e in 0..2 {
        for l in 0..LANES {
            // `quantise`'s clamp to 0..=255 and rounding of halves up, as selects (which
            // compile to vector max and min); a NaN (only in a lane that is not plain, whose
            // result is dropped) becomes 0.
            let byte = |v: f32| {
                let v = if v > 0.0 { v } else { 0.0 };
                let v = if v < 255.0 { v } else { 255.0 };
                // SAFETY: v + 0.5 lies in [0.5, 255.5], which an i32 holds.
                unsafe { (v + 0.5).to_int_unchecked::<i32>() as u32 }
            };
            out[e][l] = nearest5(byte(ends[e][0][l])) << 11 | nearest6(byte(ends[e][1][l])) << 5 | nearest5(byte(ends[e][2][l]));
        }
    }
    out
}

/// `least_squares_sums` (every weight 1, the 4-colour weights) for every lane's fit.
#[inline(always)]
fn least_squares_sums(c: &[Plane; 3], fits: &Fits) -> [Lanes; 5] {
    let mut s = [[0.0f32; LANES]; 5];
    for i in 0..16 {
        for l in 0..LANES {
            // αₖ = 3, 0, 2, 1 for indices 0..3 (`least_squares_weights`), two bits each of 0x63.
            let a = (0x63i32 >> (2 * (fits.indices[l] >> (2 * i) & 3)) & 3) as f32;
            s[0][l] += a;
            s[1][l] += a * a;
            s[2][l] += a * c[0][i][l];
            s[3][l] += a * c[1][i][l];
            s[4][l] += a * c[2][i][l];
        }
    }
    s
}

/// `least_squares_solve` for every lane (k = 3, n = 16; the same operations, element by
/// element), the solution quantised: whether the lane's system was regular, and its
/// endpoints.
#[inline(always)]
fn least_squares_solve(s: &[Lanes; 5], mean: &[Lanes; 3]) -> ([bool; LANES], [Ints; 2]) {
    let (k, n) = (3.0f32, 16.0f32);
    let mut ok = [false; LANES];
    let mut ends = [[[0.0f32; LANES]; 3]; 2];
    for l in 0..LANES {
        let (sa, aa) = (s[0][l] / k, s[1][l] / (k * k));
        let (ab, bb) = (sa - aa, n - 2.0 * sa + aa);
        let det = aa * bb - ab * ab;
        ok[l] = det.abs() >= 1e-3;
        let inv = 1.0 / det;
        for ch in 0..3 {
            let ap = s[2 + ch][l] / k;
            let bp = n * mean[ch][l] - ap;
            ends[0][ch][l] = (ap * bb - bp * ab) * inv;
            ends[1][ch][l] = (bp * aa - ap * ab) * inv;
        }
    }
    (ok, quantise(&ends))
}

/// `principal_axis` for every lane: the same power iteration, its branches as selects.
#[inline(always)]
fn principal_axes(cov: &[Lanes; 6]) -> [Lanes; 3] {
    let mut axis = [[0.0f32; LANES]; 3];
    for l in 0..LANES {
        let [xx, xy, xz, yy, yz, zz] = [cov[0][l], cov[1][l], cov[2][l], cov[3][l], cov[4][l], cov[5][l]];
        let m = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
        let first = xx >= yy && xx >= zz;
        let second = yy >= zz;
        let mut v = [0.0f32; 3];
        for ch in 0..3 {
            v[ch] = if first {
                m[0][ch]
            } else if second {
                m[1][ch]
            } else {
                m[2][ch]
            };
        }
        for _ in 0..2 {
            let mut next = [0.0f32; 3];
            for (r, x) in next.iter_mut().enumerate() {
                *x = m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2];
            }
            let scale = next[0].abs().max(next[1].abs()).max(next[2].abs());
            // `principal_axis` stops at a zero scale, and a step from there would find the
            // same zero: keeping v is the same.
            let inv = 1.0 / scale;
            for ch in 0..3 {
                v[ch] = if scale == 0.0 { v[ch] } else { next[ch] * inv };
            }
        }
        let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        for ch in 0..3 {
            axis[ch][l] = if len > 0.0 { v[ch] / len } else { 0.0 };
        }
    }
    axis
}

/// Texel i of block l of a group at [i][l] (RGBA in a u32), from the group's four texel rows
/// (32 texels each). `avx2::group_texels` is the same with unpacks.
#[inline(always)]
fn group_texels(rows: [&[u8; 16 * LANES]; 4]) -> [[u32; LANES]; 16] {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2.
        return unsafe { avx2::group_texels(rows) };
    }
    group_texels_portable(rows)
}

#[inline(always)]
pub(super) fn group_texels_portable(rows: [&[u8; 16 * LANES]; 4]) -> [[u32; LANES]; 16] {
    let mut px = [[0u32; LANES]; 16];
    for (row, run) in rows.iter().enumerate() {
        for l in 0..LANES {
            for col in 0..4 {
                let at = (l * 4 + col) * 4;
                px[row * 4 + col][l] = u32::from_le_bytes([run[at], run[at + 1], run[at + 2], run[at + 3]]);
            }
        }
    }
    px
}

/// Encode the eight whole blocks bx..bx + LANES of block row by (`whole_group`) in
/// `Bc1Mode::Fast`: the same bytes as `encode_block` for each.
#[inline(always)]
pub fn encode_group(img: &Rgba8, bx: u32, by: u32) -> [[u8; BLOCK_BYTES]; LANES] {
    let mut rows = [&[0u8; 16 * LANES]; 4];
    for (row, r) in rows.iter_mut().enumerate() {
        let k = ((by * 4 + row as u32) * img.width + bx * 4) as usize * 4;
        *r = img.texels[k..k + 16 * LANES].try_into().expect("a whole group");
    }
    let px = group_texels(rows);
    // Plain: opaque (alpha ≥ 128 everywhere) and of more than one colour.
    let (mut alpha, mut differ) = ([u32::MAX; LANES], [0u32; LANES]);
    for i in 0..16 {
        for l in 0..LANES {
            alpha[l] = alpha[l].min(px[i][l] >> 24);
            differ[l] |= (px[i][l] ^ px[0][l]) & 0x00FF_FFFF;
        }
    }
    let mut is_plain = [false; LANES];
    let mut any_plain = false;
    for l in 0..LANES {
        is_plain[l] = alpha[l] >= ALPHA_THRESHOLD as u32 && differ[l] != 0;
        any_plain |= is_plain[l];
    }
    let one_block = |l: usize| {
        let (texels, inside) = gather(img, bx + l as u32, by);
        encode_block(&texels, inside, Bc1Mode::Fast)
    };
    let mut out = [[0u8; BLOCK_BYTES]; LANES];
    if !any_plain {
        for (l, o) in out.iter_mut().enumerate() {
            *o = one_block(l);
        }
        return out;
    }
    let mut c = [[[0.0f32; LANES]; 16]; 3];
    for i in 0..16 {
        for l in 0..LANES {
            for (ch, plane) in c.iter_mut().enumerate() {
                plane[i][l] = (px[i][l] >> (8 * ch) & 0xFF) as i32 as f32;
            }
        }
    }
    // The moments (`moment_sums` with every weight 1: exact integer sums), then
    // `moments_from_sums` with n = 16.
    let mut m = [[0.0f32; LANES]; 9];
    for i in 0..16 {
        for l in 0..LANES {
            let (r, g, b) = (c[0][i][l], c[1][i][l], c[2][i][l]);
            m[0][l] += r;
            m[1][l] += g;
            m[2][l] += b;
            m[3][l] += r * r;
            m[4][l] += r * g;
            m[5][l] += r * b;
            m[6][l] += g * g;
            m[7][l] += g * b;
            m[8][l] += b * b;
        }
    }
    let mut mean = [[0.0f32; LANES]; 3];
    let mut cov = [[0.0f32; LANES]; 6];
    for l in 0..LANES {
        for ch in 0..3 {
            mean[ch][l] = m[ch][l] / 16.0;
        }
        for (k, (x, y)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)].into_iter().enumerate() {
            cov[k][l] = (16.0 * m[3 + k][l] - m[x][l] * m[y][l]) / 16.0;
        }
    }
    let mut squares = [0.0f32; LANES];
    for l in 0..LANES {
        squares[l] = m[3][l] + m[6][l] + m[8][l];
    }
    let axis = principal_axes(&cov);
    // `range_fit`, then the inset and quantisation of `axis_fit`.
    let (mut lo, mut hi) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
    for i in 0..16 {
        for l in 0..LANES {
            let s =
                (c[0][i][l] - mean[0][l]) * axis[0][l] + (c[1][i][l] - mean[1][l]) * axis[1][l] + (c[2][i][l] - mean[2][l]) * axis[2][l];
            // `range_fit`'s min and max (no NaN here), as selects.
            lo[l] = if s < lo[l] { s } else { lo[l] };
            hi[l] = if s > hi[l] { s } else { hi[l] };
        }
    }
    let mut ends = [[[0.0f32; LANES]; 3]; 2];
    for ch in 0..3 {
        for l in 0..LANES {
            let (a, b) = (mean[ch][l] + hi[l] * axis[ch][l], mean[ch][l] + lo[l] * axis[ch][l]);
            ends[0][ch][l] = a - (a - b) / 16.0;
            ends[1][ch][l] = b + (a - b) / 16.0;
        }
    }
    let mut q = quantise(&ends);
    let mut best = evaluate_levels(&c, &squares, &q[0], &q[1]);
    let mut last = best;
    // The least-squares passes of `axis_fit`, a lane dropping out where its loop would stop.
    let mut active = is_plain;
    for _ in 0..LEAST_SQUARES_PASSES {
        let (solved, next) = least_squares_solve(&least_squares_sums(&c, &last), &mean);
        let mut any_active = false;
        for l in 0..LANES {
            active[l] &= solved[l] && (next[0][l], next[1][l]) != (q[0][l], q[1][l]);
            if active[l] {
                (q[0][l], q[1][l]) = (next[0][l], next[1][l]);
            }
            any_active |= active[l];
        }
        if !any_active {
            break;
        }
        let fits = evaluate_levels(&c, &squares, &q[0], &q[1]);
        for l in 0..LANES {
            if active[l] {
                last.c0[l] = fits.c0[l];
                last.c1[l] = fits.c1[l];
                last.indices[l] = fits.indices[l];
                last.err[l] = fits.err[l];
                // `better`: the later fit only when its error is lower.
                if last.err[l] < best.err[l] {
                    best.c0[l] = last.c0[l];
                    best.c1[l] = last.c1[l];
                    best.indices[l] = last.indices[l];
                    best.err[l] = last.err[l];
                }
            }
        }
    }
    // No block may decode worse than its best single colour (`encode_block`'s net), which
    // can only win where the spread alone is below the net's margin.
    let mut net = [false; LANES];
    for l in 0..LANES {
        let spread = cov[0][l] + cov[3][l] + cov[5][l];
        net[l] = spread < best.err[l] * 1.001 + 1.0;
    }
    for (l, o) in out.iter_mut().enumerate() {
        if !is_plain[l] {
            *o = one_block(l);
            continue;
        }
        let mut fit = Fit { c0: best.c0[l] as u16, c1: best.c1[l] as u16, indices: best.indices[l], err: best.err[l] };
        if net[l] {
            let (texels, _) = gather(img, bx + l as u32, by);
            let spread = cov[0][l] + cov[3][l] + cov[5][l];
            fit = single_colour_net_lazy(&texels, fit, [mean[0][l], mean[1][l], mean[2][l]], spread, 16.0);
        }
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
