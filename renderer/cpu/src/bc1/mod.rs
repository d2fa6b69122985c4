//! BC1 (DXT1, the S3TC format of the lecture): the decoder of the specification, and an
//! encoder with a fast and a high-quality mode.
//!
//! A block stores 4×4 texels in 8 bytes: two RGB 5:6:5 colours `c0` and `c1` (little-endian
//! u16, red in the top 5 bits) and sixteen 2-bit indices (texel i = 4·row + column at bits
//! 2i..2i+2 of the little-endian u32 that follows). The endpoints a = c0 and b = c1 expand to
//! 8 bits by bit replication. With `c0 > c1` (as numbers) the palette is four opaque colours
//! a, b, (2a+b)/3, (a+2b)/3; otherwise it is three opaque colours a, b, (a+b)/2 and
//! transparent black.
//!
//! The specification gives the interpolated colours in exact arithmetic and lets hardware
//! land within a tolerance of them; this decoder expands the endpoints by bit replication and
//! rounds the exact interpolation of the 8-bit endpoints to the nearest 8-bit value (halves
//! up). Every error the encoder minimises, and every PSNR the harness reports,
//! is measured against this decoder.
//!
//! The encoder minimises the sum of squared RGB differences in the texels' own encoding (sRGB
//! bytes for sRGB textures, as the GPU interpolates before it decodes sRGB). Texels with
//! alpha < 128 become transparent black, which forces the 3-colour mode on their block.

use crate::image::Rgba8;
use footprint_scene::Bc1Mode;
use std::sync::{LazyLock, Mutex};

/// Bytes per 4×4 block.
pub const BLOCK_BYTES: usize = 8;

/// Alpha below this is transparent (BC1 has one bit of alpha).
pub const ALPHA_THRESHOLD: u8 = 128;

/// Blocks along each side of a w×h level: partial blocks at the right and bottom count.
pub fn block_counts(w: u32, h: u32) -> (u32, u32) {
    (w.div_ceil(4), h.div_ceil(4))
}

/// Bytes of one BC1 level of w×h texels.
pub fn level_bytes(w: u32, h: u32) -> usize {
    let (bx, by) = block_counts(w, h);
    bx as usize * by as usize * BLOCK_BYTES
}

// ------------------------------------------------------------------------------------------
// 5:6:5 colours

/// Expand a 5-bit level to 8 bits by bit replication, as decoders and GPUs do: within 0.68 of
/// q · 255 / 31 (for 4 of the 32 levels it is not that value rounded: 3 → 24, not 25).
#[inline(always)]
pub const fn expand5(q: u8) -> u8 {
    (q << 3) | (q >> 2)
}

/// Expand a 6-bit level to 8 bits by bit replication (within 0.72 of q · 255 / 63).
#[inline(always)]
pub const fn expand6(q: u8) -> u8 {
    (q << 2) | (q >> 4)
}

/// The levels [r5, g6, b5] of a 5:6:5 colour.
#[inline(always)]
pub fn levels(c: u16) -> [u8; 3] {
    [(c >> 11) as u8, ((c >> 5) & 63) as u8, (c & 31) as u8]
}

/// The 5:6:5 colour of levels [r5, g6, b5].
#[inline(always)]
pub fn pack(l: [u8; 3]) -> u16 {
    (l[0] as u16) << 11 | (l[1] as u16) << 5 | l[2] as u16
}

/// A 5:6:5 colour expanded to 8-bit RGB.
#[inline(always)]
pub fn unpack565(c: u16) -> [u8; 3] {
    let [r, g, b] = levels(c);
    [expand5(r), expand6(g), expand5(b)]
}

/// The 5-bit level whose expansion is nearest to the 8-bit value v (ties to the lower level).
/// Rounding v · 31 / 255 is not always this, as the expansion is not linear; this multiply and
/// shift is (a unit test checks all 256 values against a search), and unlike a table it runs
/// in vector lanes.
#[inline(always)]
const fn nearest5(v: u32) -> u32 {
    (v * 31 + 131) >> 8
}

/// The 6-bit level whose expansion is nearest to the 8-bit value v (as `nearest5`).
#[inline(always)]
const fn nearest6(v: u32) -> u32 {
    (v * 63 + 129) >> 8
}

/// The nearest 5:6:5 levels of a real RGB colour (clamped to 0..=255).
#[inline(always)]
fn quantise(c: [f32; 3]) -> [u8; 3] {
    let byte = |v: f32| (v.clamp(0.0, 255.0) + 0.5) as u32; // rounds halves up
    [nearest5(byte(c[0])) as u8, nearest6(byte(c[1])) as u8, nearest5(byte(c[2])) as u8]
}

/// (2x + y) / 3 rounded to the nearest integer: (2x + y + 1) / 3 in integer division, since
/// the exact value's fraction is 0, 1/3 or 2/3.
#[inline(always)]
const fn third(x: u8, y: u8) -> u8 {
    ((2 * x as u32 + y as u32 + 1) / 3) as u8
}

/// (x + y) / 2 rounded to the nearest integer, halves up.
#[inline(always)]
const fn half(x: u8, y: u8) -> u8 {
    (x as u32 + y as u32).div_ceil(2) as u8
}

// ------------------------------------------------------------------------------------------
// The decoder of the specification

/// The four RGBA palette entries of endpoints (c0, c1).
#[inline(always)]
pub fn palette(c0: u16, c1: u16) -> [[u8; 4]; 4] {
    let (a, b) = (unpack565(c0), unpack565(c1));
    let rgba = |c: [u8; 3]| [c[0], c[1], c[2], 255];
    if c0 > c1 {
        let two = [third(a[0], b[0]), third(a[1], b[1]), third(a[2], b[2])];
        let three = [third(b[0], a[0]), third(b[1], a[1]), third(b[2], a[2])];
        [rgba(a), rgba(b), rgba(two), rgba(three)]
    } else {
        let mid = [half(a[0], b[0]), half(a[1], b[1]), half(a[2], b[2])];
        [rgba(a), rgba(b), rgba(mid), [0, 0, 0, 0]]
    }
}

/// The endpoints and indices of a block's 8 bytes.
pub fn split_block(block: &[u8]) -> (u16, u16, u32) {
    let c0 = u16::from_le_bytes([block[0], block[1]]);
    let c1 = u16::from_le_bytes([block[2], block[3]]);
    let indices = u32::from_le_bytes([block[4], block[5], block[6], block[7]]);
    (c0, c1, indices)
}

/// The block's 8 bytes.
pub fn join_block(c0: u16, c1: u16, indices: u32) -> [u8; BLOCK_BYTES] {
    let mut b = [0u8; BLOCK_BYTES];
    b[0..2].copy_from_slice(&c0.to_le_bytes());
    b[2..4].copy_from_slice(&c1.to_le_bytes());
    b[4..8].copy_from_slice(&indices.to_le_bytes());
    b
}

/// The 16 RGBA texels of one block, row-major.
pub fn decode_block(block: &[u8]) -> [[u8; 4]; 16] {
    let (c0, c1, indices) = split_block(block);
    let p = palette(c0, c1);
    std::array::from_fn(|i| p[(indices >> (2 * i) & 3) as usize])
}

/// Decode a w×h level (the blocks of `block_counts(w, h)`, row-major) to RGBA8.
pub fn decode_image(w: u32, h: u32, blocks: &[u8]) -> Result<Rgba8, String> {
    if blocks.len() < level_bytes(w, h) {
        return Err(format!("{} bytes of blocks; a {w}×{h} level needs {}", blocks.len(), level_bytes(w, h)));
    }
    let (bw, _) = block_counts(w, h);
    let mut texels = vec![0u8; w as usize * h as usize * 4];
    for y in 0..h {
        for x in 0..w {
            let k = ((y / 4) * bw + x / 4) as usize * BLOCK_BYTES;
            let (c0, c1, indices) = split_block(&blocks[k..k + BLOCK_BYTES]);
            let i = (y % 4) * 4 + x % 4;
            let p = palette(c0, c1)[(indices >> (2 * i) & 3) as usize];
            texels[(y * w + x) as usize * 4..][..4].copy_from_slice(&p);
        }
    }
    Ok(Rgba8 { width: w, height: h, texels })
}

// ------------------------------------------------------------------------------------------
// Optimal single-colour endpoints

/// Endpoint levels whose interpolation decodes to `value`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Single {
    hi: u8,
    lo: u8,
    value: u8,
}

/// Which palette entry a single-colour block uses: the 4-colour mode's (2a+b)/3 or the
/// 3-colour mode's (a+b)/2 (each also reaches every endpoint value itself, with a = b).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Point {
    Third,
    Half,
}

/// For every 8-bit value, the endpoint levels (of `bits` bits) whose interpolation at `point`
/// decodes nearest to it. Among equally near pairs the one with the endpoints closest together
/// wins, so that decoders which round the interpolation differently still land near. Built at
/// compile time (hence the `while` loops).
const fn single_colour_table(bits: u32, point: Point) -> [Single; 256] {
    const NONE: Single = Single { hi: 0, lo: 0, value: 0 };
    // Every decodable value with its tightest endpoint pair (spread 256 = not decodable).
    let mut reach = [NONE; 256];
    let mut spread = [256u32; 256];
    let mut hi = 0u32;
    while hi < 1 << bits {
        let mut lo = 0u32;
        while lo < 1 << bits {
            let (a, b) = if bits == 5 { (expand5(hi as u8), expand5(lo as u8)) } else { (expand6(hi as u8), expand6(lo as u8)) };
            let value = match point {
                Point::Third => third(a, b),
                Point::Half => half(a, b),
            } as usize;
            let s = a.abs_diff(b) as u32;
            if s < spread[value] {
                reach[value] = Single { hi: hi as u8, lo: lo as u8, value: value as u8 };
                spread[value] = s;
            }
            lo += 1;
        }
        hi += 1;
    }
    // Each value takes the nearest decodable one (below first on ties).
    let mut table = [NONE; 256];
    let mut v = 0usize;
    while v < 256 {
        let mut d = 0usize;
        loop {
            if d <= v && spread[v - d] < 256 {
                table[v] = reach[v - d];
                break;
            }
            if v + d < 256 && spread[v + d] < 256 {
                table[v] = reach[v + d];
                break;
            }
            d += 1;
        }
        v += 1;
    }
    table
}

/// SINGLE[point][channel kind]: point 0 = (2a+b)/3, 1 = (a+b)/2; kind 0 = 5 bits, 1 = 6 bits.
static SINGLE: [[[Single; 256]; 2]; 2] = [
    [single_colour_table(5, Point::Third), single_colour_table(6, Point::Third)],
    [single_colour_table(5, Point::Half), single_colour_table(6, Point::Half)],
];

/// The table entry whose value is nearest to the real value `v`: the nearest decodable value
/// to v is the nearer of those nearest to ⌊v⌋ and to ⌈v⌉.
#[inline(always)]
fn nearest_single(table: &[Single; 256], v: f32) -> Single {
    let v = v.clamp(0.0, 255.0);
    let below = v as usize; // v ≥ 0: the cast is the floor
    let (lo, hi) = (table[below], table[(below + (v > below as f32) as usize).min(255)]);
    if (lo.value as f32 - v).abs() <= (hi.value as f32 - v).abs() {
        lo
    } else {
        hi
    }
}

// ------------------------------------------------------------------------------------------
// The encoder

/// [f(0), f(1), f(2)]: a colour built channel by channel (std::array::from_fn is not always
/// inlined into the AVX2 copy of the encoder, and a call per channel costs more than the work).
#[inline(always)]
fn rgb(f: impl Fn(usize) -> f32) -> [f32; 3] {
    [f(0), f(1), f(2)]
}

/// One block as the encoder sees it: channel-major RGB as floats (exact integers 0..=255),
/// and a weight per texel: 1 if it counts (inside the image and opaque), else 0.
#[derive(Clone)]
struct Texels {
    c: [[f32; 16]; 3],
    w: [f32; 16],
    /// w·c, the planes of the counted texels.
    wc: [[f32; 16]; 3],
    /// Σw and the weighted mean, once `moments` has run.
    n: f32,
    mean: [f32; 3],
}

/// An encoded block and its error: the sum over counted texels of the squared RGB distance
/// to the decoded colour (an exact integer, held in f32: at most 16 · 3 · 255² < 2²⁴).
#[derive(Debug, Clone, Copy)]
struct Fit {
    c0: u16,
    c1: u16,
    indices: u32,
    err: f32,
}

#[inline(always)]
fn better(a: Fit, b: Fit) -> Fit {
    if b.err < a.err {
        b
    } else {
        a
    }
}

/// Give every counted texel its nearest palette entry of (c0, c1); the mode follows from the
/// order of c0 and c1, and in the 3-colour mode no texel takes the transparent entry.
#[inline(always)]
fn evaluate(t: &Texels, c0: u16, c1: u16) -> Fit {
    let p = palette(c0, c1);
    // In the 3-colour mode entry 3 (transparent) stands in as a copy of entry 2: it ties with
    // entry 2, and ties go to the lower index.
    let p3 = if c0 > c1 { p[3] } else { p[2] };
    let f = |e: [u8; 4]| [e[0] as f32, e[1] as f32, e[2] as f32];
    let pc = [f(p[0]), f(p[1]), f(p[2]), f(p3)];
    let (err, indices) = nearest(&t.c, &t.w, &pc);
    Fit { c0, c1, indices, err }
}

/// For each texel the nearest of the four colours `pc` (ties to the lower index): Σ w·distance²
/// and the indices, two bits per texel. `avx2::nearest` is the same with 8 lanes.
#[inline(always)]
fn nearest(c: &[[f32; 16]; 3], w: &[f32; 16], pc: &[[f32; 3]; 4]) -> (f32, u32) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2.
        return unsafe { avx2::nearest(c, w, pc) };
    }
    nearest_portable(c, w, pc)
}

#[inline(always)]
fn nearest_portable(c: &[[f32; 16]; 3], w: &[f32; 16], pc: &[[f32; 3]; 4]) -> (f32, u32) {
    let mut dist = [0.0f32; 16];
    let mut index = [0u32; 16];
    for i in 0..16 {
        let d = |e: usize| {
            let (dr, dg, db) = (c[0][i] - pc[e][0], c[1][i] - pc[e][1], c[2][i] - pc[e][2]);
            dr * dr + dg * dg + db * db
        };
        let (d0, d1, d2, d3) = (d(0), d(1), d(2), d(3));
        // The nearest of four, ties to the lower index.
        let (m01, i01) = if d1 < d0 { (d1, 1) } else { (d0, 0) };
        let (m23, i23) = if d3 < d2 { (d3, 3) } else { (d2, 2) };
        let closer = m23 < m01;
        dist[i] = if closer { m23 } else { m01 } * w[i];
        index[i] = if closer { i23 } else { i01 };
    }
    let mut indices = 0u32;
    for (i, &e) in index.iter().enumerate() {
        indices |= e << (2 * i);
    }
    (sum16(|i| dist[i]), indices)
}

/// Σ f(i) over the 16 texels in four interleaved partial sums (which the compiler can keep in
/// one vector register; a single running sum has to be added up in order).
#[inline(always)]
fn sum16(f: impl Fn(usize) -> f32) -> f32 {
    let mut acc = [0.0f32; 4];
    for i in 0..16 {
        acc[i % 4] += f(i);
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// Evaluate endpoint levels `a` and `b` in the 4-colour mode (ordered so that c0 > c1) or the
/// 3-colour mode (c0 ≤ c1). Swapping the endpoints swaps their palette roles, nothing else.
/// Equal endpoints cannot make a 4-colour block; they decode as one colour in either mode.
#[inline(always)]
fn evaluate_levels(t: &Texels, a: [u8; 3], b: [u8; 3], four: bool) -> Fit {
    let (x, y) = (pack(a), pack(b));
    let (c0, c1) = if four == (x > y) { (x, y) } else { (y, x) };
    evaluate(t, c0, c1)
}

const ONES: [f32; 16] = [1.0; 16];

// The sums below (`moment_sums`, `least_squares_sums`) multiply integer-valued planes whose
// products and sums stay below 2²⁴, so they are exact in f32 whatever the order of the
// additions: the portable and the AVX2 encoders agree bit for bit.

/// [Σw, Σwc₀, Σwc₁, Σwc₂, Σwc₀c₀, Σwc₀c₁, Σwc₀c₂, Σwc₁c₁, Σwc₁c₂, Σwc₂c₂] of the counted
/// texels, each exact. `avx2::moment_sums` is the same.
#[inline(always)]
fn moment_sums(t: &Texels) -> [f32; 10] {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2.
        return unsafe { avx2::moment_sums(&t.c, &t.w, &t.wc) };
    }
    moment_sums_portable(t)
}

#[inline(always)]
fn moment_sums_portable(t: &Texels) -> [f32; 10] {
    let s = |a: &[f32; 16], b: &[f32; 16]| sum16(|i| a[i] * b[i]);
    let (c, wc) = (&t.c, &t.wc);
    [
        s(&t.w, &ONES),
        s(&wc[0], &ONES),
        s(&wc[1], &ONES),
        s(&wc[2], &ONES),
        s(&wc[0], &c[0]),
        s(&wc[0], &c[1]),
        s(&wc[0], &c[2]),
        s(&wc[1], &c[1]),
        s(&wc[1], &c[2]),
        s(&wc[2], &c[2]),
    ]
}

/// Count, mean and covariance [xx, xy, xz, yy, yz, zz] (sums over the texels, not divided by
/// the count) of the counted texels, from the exact sums of `moment_sums`:
/// cov = Σwcc' − Σwc·Σwc'/n, evaluated in f64.
#[inline(always)]
fn moments(t: &Texels) -> ([f32; 3], [f32; 6], f32) {
    moments_from_sums(moment_sums(t))
}

/// `moments` from the sums of `moment_sums`.
#[inline(always)]
fn moments_from_sums(m: [f32; 10]) -> ([f32; 3], [f32; 6], f32) {
    let (n, sum) = (m[0], [m[1], m[2], m[3]]);
    let c = |k: usize, x: usize, y: usize| (m[4 + k] as f64 - sum[x] as f64 * sum[y] as f64 / n as f64) as f32;
    let cov = [c(0, 0, 0), c(1, 0, 1), c(2, 0, 2), c(3, 1, 1), c(4, 1, 2), c(5, 2, 2)];
    (rgb(|ch| sum[ch] / n), cov, n)
}

/// The principal axis (unit eigenvector of the largest eigenvalue) of a covariance, by power
/// iteration: v ← C·v. It starts from C's column of largest variance, which already leans
/// towards the axis; two steps suffice (measured: four give the same PSNR on the six test
/// photos, one loses 0.001 dB), as least squares corrects the rest. Zero for a zero covariance.
#[inline(always)]
fn principal_axis(cov: [f32; 6]) -> [f32; 3] {
    let [xx, xy, xz, yy, yz, zz] = cov;
    let m = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]];
    let k = if xx >= yy && xx >= zz {
        0
    } else if yy >= zz {
        1
    } else {
        2
    };
    let mut v = m[k];
    for _ in 0..2 {
        let next = rgb(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2]);
        let scale = next[0].abs().max(next[1].abs()).max(next[2].abs());
        if scale == 0.0 {
            break;
        }
        let inv = 1.0 / scale;
        v = rgb(|ch| next[ch] * inv);
    }
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if len > 0.0 {
        rgb(|ch| v[ch] / len)
    } else {
        [0.0; 3]
    }
}

/// Range fit: the endpoints are the extreme projections of the counted texels on the axis
/// through the mean, mean + t·axis for the largest and the smallest t = (p − mean)·axis.
#[inline(always)]
fn range_fit(t: &Texels, mean: [f32; 3], axis: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..16 {
        let s = (t.c[0][i] - mean[0]) * axis[0] + (t.c[1][i] - mean[1]) * axis[1] + (t.c[2][i] - mean[2]) * axis[2];
        let counts = t.w[i] > 0.0;
        lo = lo.min(if counts { s } else { f32::INFINITY });
        hi = hi.max(if counts { s } else { f32::NEG_INFINITY });
    }
    let at = |s: f32| rgb(|ch| mean[ch] + s * axis[ch]);
    (at(hi), at(lo))
}

/// Least-squares endpoints for the fit's indices. Texel i decodes to αᵢa + (1 − αᵢ)b, with
/// α = 1, 0, 2/3, 1/3 for indices 0..3 in the 4-colour mode and 1, 0, 1/2 in the 3-colour
/// mode. Minimising Σ wᵢ|αᵢa + βᵢb − pᵢ|² (β = 1 − α) gives the normal equations
///   [Σwα²  Σwαβ] [a]   [Σwαp]
///   [Σwαβ  Σwβ²] [b] = [Σwβp]
/// solved per channel by Cramer's rule; None when every texel has the same weight (singular).
#[inline(always)]
fn least_squares(t: &Texels, f: &Fit) -> Option<([f32; 3], [f32; 3])> {
    // The weights scaled to integers, αₖ = k·α (k = 3: 3, 0, 2, 1; k = 2: 2, 0, 1), so that
    // the sums are exact. With β = 1 − α only Σwα, Σwα² and Σwαp need the texels:
    // Σwαβ = Σwα − Σwα², Σwβ² = n − 2Σwα + Σwα² and Σwβp = Σwp − Σwαp.
    let (k, scaled) = least_squares_weights(f.c0, f.c1);
    least_squares_solve(least_squares_sums(t, f.indices, scaled), k, t.n, t.mean)
}

/// The least-squares scale k and scaled weights αₖ of a block whose endpoints are (c0, c1).
#[inline(always)]
fn least_squares_weights(c0: u16, c1: u16) -> (f32, [f32; 4]) {
    if c0 > c1 {
        (3.0, [3.0, 0.0, 2.0, 1.0])
    } else {
        (2.0, [2.0, 0.0, 1.0, 0.0])
    }
}

/// The normal equations of `least_squares` solved from the sums of `least_squares_sums`, the
/// count n and the mean of the counted texels.
#[inline(always)]
fn least_squares_solve(s: [f32; 5], k: f32, n: f32, mean: [f32; 3]) -> Option<([f32; 3], [f32; 3])> {
    let (sa, aa, ap) = (s[0] / k, s[1] / (k * k), rgb(|ch| s[2 + ch] / k));
    let (ab, bb) = (sa - aa, n - 2.0 * sa + aa);
    let bp = rgb(|ch| n * mean[ch] - ap[ch]);
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-3 {
        return None;
    }
    let inv = 1.0 / det;
    let a = rgb(|ch| (ap[ch] * bb - bp[ch] * ab) * inv);
    let b = rgb(|ch| (bp[ch] * aa - ap[ch] * ab) * inv);
    Some((a, b))
}

/// With αₖ = `scaled`[index] per texel: [Σwαₖ, Σwαₖ², Σwαₖc₀, Σwαₖc₁, Σwαₖc₂], exact (the
/// scaled weights are integers). `avx2::least_squares_sums` is the same.
#[inline(always)]
fn least_squares_sums(t: &Texels, indices: u32, scaled: [f32; 4]) -> [f32; 5] {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2.
        return unsafe { avx2::least_squares_sums(&t.c, &t.w, indices, scaled) };
    }
    least_squares_sums_portable(t, indices, scaled)
}

#[inline(always)]
fn least_squares_sums_portable(t: &Texels, indices: u32, scaled: [f32; 4]) -> [f32; 5] {
    let mut wa = [0.0f32; 16];
    let mut alpha = [0.0f32; 16];
    for i in 0..16 {
        alpha[i] = scaled[(indices >> (2 * i) & 3) as usize];
        wa[i] = t.w[i] * alpha[i];
    }
    [
        sum16(|i| wa[i]),
        sum16(|i| wa[i] * alpha[i]),
        sum16(|i| wa[i] * t.c[0][i]),
        sum16(|i| wa[i] * t.c[1][i]),
        sum16(|i| wa[i] * t.c[2][i]),
    ]
}

/// The fast fit: range fit on the principal axis, then `axis_fit` with the inset and
/// `LEAST_SQUARES_PASSES`.
#[inline(always)]
fn fit_fast(t: &Texels, mean: [f32; 3], axis: [f32; 3], four: bool) -> Fit {
    axis_fit(t, mean, axis, four, true, LEAST_SQUARES_PASSES)
}

/// Range fit on the principal axis, optionally inset (the extremes are often outliers:
/// pulled in by 1/16 of the range each, stb_dxt's inset, they start least squares nearer its
/// fixed point), quantised, then up to `passes` least-squares passes, each with the indices
/// the last chose; the best of them is kept.
#[inline(always)]
fn axis_fit(t: &Texels, mean: [f32; 3], axis: [f32; 3], four: bool, inset: bool, passes: usize) -> Fit {
    let (a, b) = range_fit(t, mean, axis);
    let (a, b) = if inset { (rgb(|ch| a[ch] - (a[ch] - b[ch]) / 16.0), rgb(|ch| b[ch] + (a[ch] - b[ch]) / 16.0)) } else { (a, b) };
    let (mut qa, mut qb) = (quantise(a), quantise(b));
    let mut best = evaluate_levels(t, qa, qb, four);
    let mut last = best;
    for _ in 0..passes {
        let Some((a, b)) = least_squares(t, &last) else { break };
        let (na, nb) = (quantise(a), quantise(b));
        if (na, nb) == (qa, qb) {
            break;
        }
        (qa, qb) = (na, nb);
        last = evaluate_levels(t, qa, qb, four);
        best = better(best, last);
    }
    best
}

/// Least-squares passes of the fast fit. Measured (with the inset) on the chart's six photos:
/// one pass beats rgbcx level 0 on grass by a hair (0.006 dB), two by 0.1 dB, and two win on
/// every 256² crop of scikit-image's colour photos.
const LEAST_SQUARES_PASSES: usize = 2;

/// Descent in 5:6:5 space, where least squares cannot look: move one channel of one endpoint,
/// or of both together, one level up or down (18 moves); take the best move that lowers the
/// error and repeat until none does.
#[inline(always)]
fn refine(t: &Texels, start: Fit, four: bool) -> Fit {
    const MAX: [u8; 3] = [31, 63, 31];
    let mut best = start;
    for _ in 0..32 {
        let (a, b) = (levels(best.c0), levels(best.c1));
        let mut step = best;
        for ch in 0..3 {
            for up in [false, true] {
                let moved = |l: [u8; 3]| {
                    let mut l = l;
                    l[ch] = if up { (l[ch] < MAX[ch]).then(|| l[ch] + 1)? } else { l[ch].checked_sub(1)? };
                    Some(l)
                };
                for (na, nb) in [(moved(a), Some(b)), (Some(a), moved(b)), (moved(a), moved(b))] {
                    if let (Some(na), Some(nb)) = (na, nb) {
                        step = better(step, evaluate_levels(t, na, nb, four));
                    }
                }
            }
        }
        if step.err >= best.err {
            break;
        }
        best = step;
    }
    best
}

/// 1/det of the normal equations of every split of `n` counted texels that the cluster fit
/// tries (0 where singular: one run only). A split gives the texels in order runs of weights:
/// in the 4-colour mode s₀, s₁, s₂ and s₃ = n − s₀ − s₁ − s₂ texels take α = 1, 2/3, 1/3, 0;
/// in the 3-colour mode s₀, s₁ and s₂ = n − s₀ − s₁ take 1, 1/2, 0; det = Σα²·Σβ² − (Σαβ)²
/// (β = 1 − α). Rows are the pairs k₁ = s₀ ≤ k₂ = s₀ + s₁ in order; a 4-colour row has 16
/// entries, for k₃ = k₂ + j (j = s₂ = 0..16, zero beyond n; s₂ = 16 would leave all 16
/// texels at α = 1/3, which is singular), a 3-colour row one entry.
fn split_inverse_dets(n: usize, four: bool) -> Vec<f32> {
    let inv = |aa: f64, bb: f64, ab: f64| {
        let det = aa * bb - ab * ab;
        if det > 1e-9 {
            (1.0 / det) as f32
        } else {
            0.0
        }
    };
    let mut out = Vec::new();
    for s0 in 0..=n {
        for s1 in 0..=n - s0 {
            let (f0, f1) = (s0 as f64, s1 as f64);
            if four {
                for s2 in 0..16 {
                    out.push(if s0 + s1 + s2 > n {
                        0.0
                    } else {
                        let (f2, f3) = (s2 as f64, (n - s0 - s1 - s2) as f64);
                        inv(f0 + 4.0 / 9.0 * f1 + 1.0 / 9.0 * f2, 1.0 / 9.0 * f1 + 4.0 / 9.0 * f2 + f3, 2.0 / 9.0 * (f1 + f2))
                    });
                }
            } else {
                let f2 = (n - s0 - s1) as f64;
                out.push(inv(f0 + f1 / 4.0, f1 / 4.0 + f2, f1 / 4.0));
            }
        }
    }
    out
}

/// SPLITS[four][n]: `split_inverse_dets(n, four)` for n = 0..=16.
static SPLITS: LazyLock<[Vec<Vec<f32>>; 2]> =
    LazyLock::new(|| [false, true].map(|four| (0..=16).map(|n| split_inverse_dets(n, four)).collect()));

/// The scores |base + P(k₂ + j)|²/det of one row of 4-colour splits, as bit patterns, and
/// their maximum. `avx2::row_scores` is the same with 8 lanes.
#[inline(always)]
fn row_scores(base: [f32; 3], r: &[f32; 16], g: &[f32; 16], b: &[f32; 16], inv: &[f32; 16]) -> ([u32; 16], u32) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2.
        return unsafe { avx2::row_scores(base, r, g, b, inv) };
    }
    row_scores_portable(base, r, g, b, inv)
}

#[inline(always)]
fn row_scores_portable(base: [f32; 3], r: &[f32; 16], g: &[f32; 16], b: &[f32; 16], inv: &[f32; 16]) -> ([u32; 16], u32) {
    let mut out = [0u32; 16];
    for j in 0..16 {
        let (x, y, z) = (base[0] + r[j], base[1] + g[j], base[2] + b[j]);
        out[j] = ((x * x + y * y + z * z) * inv[j]).to_bits();
    }
    let best = out.iter().fold(0, |m, &x| m.max(x));
    (out, best)
}

/// Cluster fit (Simon Brown's, from squish): the best least-squares endpoints over every way
/// of giving the texels, in their order along the axis, runs of weights: s₀ texels α = 1 (the
/// endpoint a), then s₁ texels 2/3, s₂ texels 1/3 and the rest 0 (4-colour mode; 969 splits
/// of 16 texels), or s₀ texels 1, s₁ texels 1/2 and the rest 0 (3-colour mode, 153 splits).
///
/// With the texels p centred on their mean (Σp = 0) the sums of `least_squares` simplify:
/// X = Σαp and Σβp = −X, so the solution is a = X·Σβ/det, b = −X·Σα/det, and the squared
/// error it leaves is Σ|p|² − n·|X|²/det. The best split is the one with the largest
/// |X|²/det, and X comes from prefix sums P(k) of the sorted texels: X = (P(s₀) + P(s₀+s₁) +
/// P(s₀+s₁+s₂))/3 in the 4-colour mode, (P(s₀) + P(s₀+s₁))/2 in the 3-colour mode.
/// Returns the endpoints (a, b), before quantisation.
#[inline(always)]
fn cluster_fit(t: &Texels, mean: [f32; 3], axis: [f32; 3], four: bool) -> Option<([f32; 3], [f32; 3])> {
    // The counted texels, centred, in order along the axis.
    let mut order = [(0.0f32, [0.0f32; 3]); 16];
    let mut n = 0;
    for i in 0..16 {
        if t.w[i] > 0.0 {
            let p = [t.c[0][i] - mean[0], t.c[1][i] - mean[1], t.c[2][i] - mean[2]];
            order[n] = (p[0] * axis[0] + p[1] * axis[1] + p[2] * axis[2], p);
            n += 1;
        }
    }
    let order = &mut order[..n];
    order.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    // Prefix sums P(k) of the sorted texels, one array per channel, P(k) = P(n) beyond n
    // (those lanes have 1/det = 0).
    let mut prefix = [[0.0f32; 33]; 3];
    for ch in 0..3 {
        for k in 0..32 {
            prefix[ch][k + 1] = prefix[ch][k] + if k < n { order[k].1[ch] } else { 0.0 };
        }
    }
    let inv_det = &SPLITS[four as usize][n];
    // The best split: the largest score |S|²/det, S = k·X (k = 3 or 2). Scores are ≥ 0, so
    // their bit patterns order like the numbers, and a row's best is an integer maximum.
    let (mut best, mut best_split) = (0u32, None);
    let [pr, pg, pb] = &prefix;
    let mut row = 0;
    for k1 in 0..=n {
        for k2 in k1..=n {
            let base = [pr[k1] + pr[k2], pg[k1] + pg[k2], pb[k1] + pb[k2]];
            if four {
                // Every k₃ = k₂ + j at once.
                let inv: &[f32; 16] = inv_det[row * 16..][..16].try_into().expect("16 entries");
                let lane = |p: &[f32; 33]| -> [f32; 16] { p[k2..k2 + 16].try_into().expect("16 entries") };
                let (scores, row_best) = row_scores(base, &lane(pr), &lane(pg), &lane(pb), inv);
                if row_best > best {
                    let j = scores.iter().position(|&x| x == row_best).expect("the maximum is there");
                    (best, best_split) = (row_best, Some((k1, k2 - k1, j)));
                }
            } else {
                let score = ((base[0] * base[0] + base[1] * base[1] + base[2] * base[2]) * inv_det[row]).to_bits();
                if score > best {
                    (best, best_split) = (score, Some((k1, k2 - k1, n - k2)));
                }
            }
            row += 1;
        }
    }
    let (s0, s1, s2) = best_split?;
    let (k1, k2, k3) = (s0, s0 + s1, s0 + s1 + s2);
    let splits_inv = |k1: usize, k2: usize, j: usize| {
        let row = (0..k1).map(|r| n + 1 - r).sum::<usize>() + (k2 - k1);
        if four {
            inv_det[row * 16 + j]
        } else {
            inv_det[row]
        }
    };
    let det_inv = splits_inv(k1, k2, s2);
    let (s0, s1, s2) = (s0 as f32, s1 as f32, s2 as f32);
    let (k, sum_a, sum_b): (f32, f32, f32) = if four {
        let s3 = n as f32 - s0 - s1 - s2;
        (3.0, s0 + 2.0 / 3.0 * s1 + 1.0 / 3.0 * s2, 1.0 / 3.0 * s1 + 2.0 / 3.0 * s2 + s3)
    } else {
        (2.0, s0 + s1 / 2.0, s1 / 2.0 + s2)
    };
    let x = rgb(|ch| (prefix[ch][k1] + prefix[ch][k2] + if four { prefix[ch][k3] } else { 0.0 }) / k);
    let a = rgb(|ch| mean[ch] + x[ch] * sum_b * det_inv);
    let b = rgb(|ch| mean[ch] - x[ch] * sum_a * det_inv);
    Some((a, b))
}

/// The high-quality fit in one mode: the better of the range fit with one least-squares pass
/// and the cluster fit, then
/// the descent in 5:6:5 space. (Measured on the six test photos: least squares after the
/// cluster fit gains nothing; the descent gains 0.07 dB.)
#[inline(always)]
fn fit_hq(t: &Texels, mean: [f32; 3], axis: [f32; 3], four: bool) -> Fit {
    // Starting the descent from the fast fit (inset, two passes) lowers the PSNR (measured:
    // 0.007 dB on the crops of scikit-image's colour photos): it starts from the plain range
    // fit, and the fast fit only stands beside the result, so that no block is worse than fast.
    let mut f = axis_fit(t, mean, axis, four, false, 1);
    if let Some((a, b)) = cluster_fit(t, mean, axis, four) {
        f = better(f, evaluate_levels(t, quantise(a), quantise(b), four));
    }
    better(refine(t, f, four), fit_fast(t, mean, axis, four))
}

/// The endpoint levels of the best one-colour block for the real colour `m`, per channel
/// the table entry nearest to m, at `point` 0 ((2a+b)/3, the 4-colour mode) or 1 ((a+b)/2,
/// the 3-colour mode), and the colour it decodes to.
#[inline(always)]
fn single_colour(m: [f32; 3], point: usize) -> ([u8; 3], [u8; 3], [f32; 3]) {
    let tables = &SINGLE[point];
    let e = [nearest_single(&tables[0], m[0]), nearest_single(&tables[1], m[1]), nearest_single(&tables[0], m[2])];
    ([e[0].hi, e[1].hi, e[2].hi], [e[0].lo, e[1].lo, e[2].lo], rgb(|ch| e[ch].value as f32))
}

/// The best block decoding every counted texel to one colour, when it beats `fit`. The
/// squared error of texels p from one colour c is Σ|p − mean|² + n·|mean − c|², so the best
/// c is the decodable colour nearest to the mean, and its error follows from the moments
/// without visiting the texels; only a winner is evaluated (which can only lower its error,
/// as every texel then takes its nearest entry). Both modes, or the 3-colour mode alone.
#[inline(always)]
fn single_colour_net(t: &Texels, fit: Fit, mean: [f32; 3], spread: f32, n: f32, four_allowed: bool) -> Fit {
    let mut best = fit;
    for point in if four_allowed { 0..2 } else { 1..2 } {
        let (hi, lo, c) = single_colour(mean, point);
        let d = rgb(|ch| mean[ch] - c[ch]);
        let err = spread + n * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        // The estimate is rounded; a margin keeps an exact tie or a win from being missed.
        if err < best.err * 1.001 + 1.0 {
            best = better(best, evaluate_levels(t, hi, lo, point == 0));
        }
    }
    best
}

/// The best block for texels that all have one colour `c` (optimal by the tables).
#[inline(always)]
fn single_colour_fit(t: &Texels, c: [f32; 3], four_allowed: bool) -> Fit {
    let fit = |point: usize| {
        let (hi, lo, _) = single_colour(c, point);
        evaluate_levels(t, hi, lo, point == 0)
    };
    let three = fit(1);
    if four_allowed {
        better(fit(0), three)
    } else {
        three
    }
}

/// The encoder's view of a block (see `Texels`; n and mean are filled in later), the mask of
/// the counted texels (bit i) and the index bits of the transparent ones (3 at bits 2i).
#[inline(always)]
fn prepare(texels: &[[u8; 4]; 16], inside: u16) -> (Texels, u32, u32) {
    let mut t = Texels { c: [[0.0; 16]; 3], w: [0.0; 16], wc: [[0.0; 16]; 3], n: 0.0, mean: [0.0; 3] };
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2.
        let (counted, transparent) = unsafe { avx2::planes(texels, inside, &mut t.c, &mut t.w, &mut t.wc) };
        return (t, counted, spread_bits(transparent) * 3);
    }
    let (counted, transparent) = planes_portable(texels, inside, &mut t.c, &mut t.w, &mut t.wc);
    (t, counted, spread_bits(transparent) * 3)
}

/// Bit i of a 16-bit mask moved to bit 2i (so that × 3 sets both bits of texel i's index).
#[inline(always)]
fn spread_bits(m: u32) -> u32 {
    let m = (m | m << 8) & 0x00FF_00FF;
    let m = (m | m << 4) & 0x0F0F_0F0F;
    let m = (m | m << 2) & 0x3333_3333;
    (m | m << 1) & 0x5555_5555
}

/// The R, G and B planes of 16 RGBA8 texels as floats, the weights w (1 for texels inside
/// the image with alpha ≥ 128, else 0) and w·c, and the masks of the counted and of the
/// transparent texels (bit i for texel i). `avx2::planes` is the same.
#[inline(always)]
fn planes_portable(texels: &[[u8; 4]; 16], inside: u16, c: &mut [[f32; 16]; 3], w: &mut [f32; 16], wc: &mut [[f32; 16]; 3]) -> (u32, u32) {
    let (mut counted, mut transparent) = (0u32, 0u32);
    for (i, px) in texels.iter().enumerate() {
        let inside = (inside >> i & 1) as u32;
        let opaque = (px[3] >= ALPHA_THRESHOLD) as u32;
        w[i] = (inside & opaque) as f32;
        counted |= (inside & opaque) << i;
        transparent |= (inside & !opaque & 1) << i;
    }
    for ch in 0..3 {
        for i in 0..16 {
            c[ch][i] = texels[i][ch] as f32;
            wc[ch][i] = w[i] * c[ch][i];
        }
    }
    (counted, transparent)
}

/// Encode one block: `texels` row-major RGBA8, `inside` a bit per texel that lies inside the
/// image (bit i for texel i; texels outside a partial block are free).
#[inline(always)]
pub fn encode_block(texels: &[[u8; 4]; 16], inside: u16, mode: Bc1Mode) -> [u8; BLOCK_BYTES] {
    let (t, counted, transparent) = prepare(texels, inside);
    let mut t = t;
    if counted == 0 {
        // Nothing opaque: c0 = c1 = 0 is the 3-colour mode, and index 3 is transparent black.
        return join_block(0, 0, transparent);
    }
    let four = transparent == 0;
    let first = counted.trailing_zeros() as usize;
    let colour = |i: usize| u32::from_le_bytes(texels[i]) & 0x00FF_FFFF;
    let mut differ = 0u32;
    for i in 0..16 {
        differ |= (colour(i) ^ colour(first)) & (counted >> i & 1).wrapping_neg();
    }
    let one_colour = differ == 0;
    let fit = if one_colour {
        single_colour_fit(&t, [t.c[0][first], t.c[1][first], t.c[2][first]], four)
    } else {
        let (mean, cov, n) = moments(&t);
        (t.n, t.mean) = (n, mean);
        let axis = principal_axis(cov);
        let fit = match mode {
            Bc1Mode::Fast => fit_fast(&t, mean, axis, four),
            // The 3-colour mode can serve opaque blocks too (its fourth entry left unused);
            // measured: 0.015 dB on the six test photos.
            Bc1Mode::Hq if four => better(fit_hq(&t, mean, axis, true), fit_hq(&t, mean, axis, false)),
            Bc1Mode::Hq => fit_hq(&t, mean, axis, false),
        };
        // No block may decode worse than its best single colour.
        single_colour_net(&t, fit, mean, cov[0] + cov[3] + cov[5], n, four)
    };
    debug_assert!(four || fit.c0 <= fit.c1, "a block with transparent texels must be in the 3-colour mode");
    // Transparent texels take index 3; texels outside the image keep whatever they got.
    join_block(fit.c0, fit.c1, fit.indices | transparent)
}

/// The texels of block (bx, by) of `img` and the mask of those inside it; texels outside
/// repeat the nearest edge texel (they are free, the mask says so).
#[inline(always)]
fn gather(img: &Rgba8, bx: u32, by: u32) -> ([[u8; 4]; 16], u16) {
    let mut texels = [[0u8; 4]; 16];
    if (bx + 1) * 4 <= img.width && (by + 1) * 4 <= img.height {
        // A whole block: four runs of four texels.
        for row in 0..4 {
            let k = ((by * 4 + row) * img.width + bx * 4) as usize * 4;
            let src = &img.texels[k..k + 16];
            for col in 0..4 {
                texels[(row * 4 + col) as usize].copy_from_slice(&src[col as usize * 4..][..4]);
            }
        }
        return (texels, 0xFFFF);
    }
    let mut inside = 0u16;
    for i in 0..16u32 {
        let (x, y) = (bx * 4 + i % 4, by * 4 + i / 4);
        if x < img.width && y < img.height {
            inside |= 1 << i;
        }
        let k = (y.min(img.height - 1) * img.width + x.min(img.width - 1)) as usize * 4;
        texels[i as usize].copy_from_slice(&img.texels[k..k + 4]);
    }
    (texels, inside)
}

/// Encode one row of blocks into `out` (its bytes). On x86-64 processors with AVX2 the same
/// code is compiled a second time for those instructions (the hot functions are inlined into
/// this one, and the vectorised loops get 8 lanes instead of 4); without FMA contraction the
/// results are bit for bit the same.
fn encode_row(img: &Rgba8, by: u32, mode: Bc1Mode, out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the processor has AVX2, the one feature the function is compiled for.
        return unsafe { encode_row_avx2(img, by, mode, out) };
    }
    encode_row_portable(img, by, mode, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn encode_row_avx2(img: &Rgba8, by: u32, mode: Bc1Mode, out: &mut [u8]) {
    encode_row_portable(img, by, mode, out)
}

#[inline(always)]
fn encode_row_portable(img: &Rgba8, by: u32, mode: Bc1Mode, out: &mut [u8]) {
    let mut bx = 0usize;
    if mode == Bc1Mode::Fast {
        // Eight whole blocks at a time, one per lane (the same bytes as encode_block).
        for group in out.chunks_exact_mut(BLOCK_BYTES * lanes::LANES) {
            if !lanes::whole_group(img, bx as u32, by) {
                break;
            }
            group.copy_from_slice(lanes::encode_group(img, bx as u32, by).as_flattened());
            bx += lanes::LANES;
        }
    }
    for block in out[bx * BLOCK_BYTES..].chunks_exact_mut(BLOCK_BYTES) {
        let (texels, inside) = gather(img, bx as u32, by);
        block.copy_from_slice(&encode_block(&texels, inside, mode));
        bx += 1;
    }
}

/// Encode a whole level, block rows spread over `threads` threads (each takes the next
/// unclaimed row, so slow rows do not hold the others up). The result does not depend on the
/// number of threads.
pub fn encode_image(img: &Rgba8, mode: Bc1Mode, threads: usize) -> Vec<u8> {
    let (bw, bh) = block_counts(img.width, img.height);
    let mut out = vec![0u8; level_bytes(img.width, img.height)];
    if out.is_empty() {
        return out;
    }
    let row_bytes = bw as usize * BLOCK_BYTES;
    let threads = threads.clamp(1, bh as usize);
    if threads == 1 {
        for (by, row) in out.chunks_exact_mut(row_bytes).enumerate() {
            encode_row(img, by as u32, mode, row);
        }
        return out;
    }
    let rows = Mutex::new(out.chunks_exact_mut(row_bytes).enumerate());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let next = rows.lock().unwrap_or_else(|p| p.into_inner()).next();
                let Some((by, row)) = next else { break };
                encode_row(img, by as u32, mode, row);
            });
        }
    });
    out
}

/// Every level of a mip chain, encoded.
pub fn encode_levels(levels: &[Rgba8], mode: Bc1Mode, threads: usize) -> Vec<Vec<u8>> {
    levels.iter().map(|l| encode_image(l, mode, threads)).collect()
}

/// The threads `encode_image` uses by default: every core the process may use.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Why a level-0 size cannot be a BC1 texture on the GPU, if it cannot: wgpu (like D3D)
/// requires block-compressed textures to be a whole number of blocks at level 0 (smaller
/// levels are padded by the format itself).
pub fn gpu_size_problem(w: u32, h: u32) -> Option<String> {
    (!w.is_multiple_of(4) || !h.is_multiple_of(4)).then(|| {
        format!("bc1 needs a texture whose sides are multiples of 4 (the GPU's rule for block-compressed textures); this one is {w}×{h}")
    })
}

/// PSNR in dB of the RGB of `decoded` against `original` (peak 255, alpha ignored): the
/// harness's definition.
pub fn psnr_rgb(original: &Rgba8, decoded: &Rgba8) -> f64 {
    let se: u64 = original
        .texels
        .chunks_exact(4)
        .zip(decoded.texels.chunks_exact(4))
        .map(|(a, b)| (0..3).map(|c| (a[c] as i64 - b[c] as i64).pow(2) as u64).sum::<u64>())
        .sum();
    let mse = se as f64 / (original.texels.len() / 4 * 3) as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

/// Whether to use the AVX2 kernels: the processor has AVX2 (a test can turn them off on its
/// own thread, to compare the portable encoder with them).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_avx2() -> bool {
    #[cfg(test)]
    if tests::PORTABLE.with(|p| p.get()) {
        return false;
    }
    std::is_x86_feature_detected!("avx2")
}

#[cfg(target_arch = "x86_64")]
mod avx2;
mod lanes;

pub mod dds;

#[cfg(test)]
mod tests;
