//! Procedural textures (checker, grid, uv gradient, value noise) and the direction-gradient
//! cube, generated on the CPU.

use super::{linear_to_srgb, to_unorm8, Rgba8};
use footprint_scene::Procedural;
use glam::Vec3;

/// Generate a procedural texture. Colours are linear; with `srgb` the texels are sRGB-encoded.
pub fn procedural(p: &Procedural, srgb: bool) -> Rgba8 {
    let size = match p {
        Procedural::Checker { size, .. }
        | Procedural::Grid { size, .. }
        | Procedural::UvGradient { size }
        | Procedural::ValueNoise { size, .. } => *size,
    };
    let (w, h) = (size[0], size[1]);
    let noise = match p {
        Procedural::ValueNoise { cell, octaves, seed, .. } => Some(ValueNoise { w, h, cell: *cell, octaves: *octaves, seed: *seed }),
        _ => None,
    };
    let mut texels = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let c: [f32; 4] = match p {
                Procedural::Checker { cell, color_a, color_b, .. } => {
                    if ((x / cell) + (y / cell)) % 2 == 0 {
                        *color_a
                    } else {
                        *color_b
                    }
                }
                Procedural::Grid { cell, line_width, line_color, background, .. } => {
                    if x % cell < *line_width || y % cell < *line_width {
                        *line_color
                    } else {
                        *background
                    }
                }
                Procedural::UvGradient { .. } => [(x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32, 0.0, 1.0],
                Procedural::ValueNoise { .. } => {
                    let v = noise.as_ref().map_or(0.0, |n| n.at(x, y));
                    [v, v, v, 1.0]
                }
            };
            for (i, ch) in c.iter().enumerate() {
                let v = if srgb && i < 3 { linear_to_srgb(*ch) } else { *ch };
                texels.push(to_unorm8(v));
            }
        }
    }
    Rgba8 { width: w, height: h, texels }
}

struct ValueNoise {
    w: u32,
    h: u32,
    cell: u32,
    octaves: u32,
    seed: u32,
}

/// `v` mixed by lowbias32 (Chris Wellons's integer hash) to a value in [0, 1): the lattice
/// values of the 2D and 3D value noises.
pub(crate) fn lattice_value(mut v: u32) -> f32 {
    v ^= v >> 16;
    v = v.wrapping_mul(0x7feb_352d);
    v ^= v >> 15;
    v = v.wrapping_mul(0x846c_a68b);
    v ^= v >> 16;
    (v >> 8) as f32 / (1u32 << 24) as f32
}

impl ValueNoise {
    /// A lattice value in [0, 1), from an integer hash.
    fn lattice(&self, ix: u32, iy: u32, octave: u32) -> f32 {
        lattice_value(ix.wrapping_mul(0x9E37_79B9) ^ iy.wrapping_mul(0x85EB_CA6B) ^ octave.wrapping_mul(0xC2B2_AE35) ^ self.seed)
    }

    fn at(&self, x: u32, y: u32) -> f32 {
        let (mut sum, mut weight, mut amplitude) = (0.0, 0.0, 1.0);
        for o in 0..self.octaves {
            let cell = (self.cell >> o).max(1);
            // The lattice wraps with the texture, so a size divisible by the cell tiles.
            let (nx, ny) = (self.w.div_ceil(cell), self.h.div_ceil(cell));
            let (fx, fy) = (x as f32 / cell as f32, y as f32 / cell as f32);
            let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
            let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
            let l = |ix: u32, iy: u32| self.lattice(ix % nx, iy % ny, o);
            let top = l(x0, y0) * (1.0 - tx) + l(x0 + 1, y0) * tx;
            let bottom = l(x0, y0 + 1) * (1.0 - tx) + l(x0 + 1, y0 + 1) * tx;
            sum += amplitude * (top * (1.0 - ty) + bottom * ty);
            weight += amplitude;
            amplitude *= 0.5;
        }
        sum / weight
    }
}

/// The six faces of the direction-gradient cube, stacked top to bottom (+x, −x, +y, −y, +z, −z):
/// each texel is its unit direction d as (d + 1) / 2, in WebGPU's (Vulkan's) face frames.
pub fn direction_gradient_cube(size: u32) -> Rgba8 {
    let mut texels = Vec::with_capacity((size * size * 24) as usize);
    for face in 0..6 {
        for y in 0..size {
            for x in 0..size {
                let (sc, tc) = (2.0 * (x as f32 + 0.5) / size as f32 - 1.0, 2.0 * (y as f32 + 0.5) / size as f32 - 1.0);
                let d = match face {
                    0 => Vec3::new(1.0, -tc, -sc),
                    1 => Vec3::new(-1.0, -tc, sc),
                    2 => Vec3::new(sc, 1.0, tc),
                    3 => Vec3::new(sc, -1.0, -tc),
                    4 => Vec3::new(sc, -tc, 1.0),
                    _ => Vec3::new(-sc, -tc, -1.0),
                }
                .normalize();
                let c = (d + Vec3::ONE) * 0.5;
                texels.extend([c.x, c.y, c.z, 1.0].map(crate::image::to_unorm8));
            }
        }
    }
    Rgba8 { width: size, height: size * 6, texels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_starts_with_color_a_top_left() {
        let img = procedural(&Procedural::Checker { size: [4, 4], cell: 2, color_a: [1.0; 4], color_b: [0.0, 0.0, 0.0, 1.0] }, false);
        assert_eq!(&img.texels[0..4], &[255, 255, 255, 255]);
        assert_eq!(&img.texels[8..12], &[0, 0, 0, 255]);
    }

    #[test]
    fn value_noise_tiles_when_the_cell_divides_the_size() {
        let n = ValueNoise { w: 64, h: 64, cell: 16, octaves: 3, seed: 1 };
        for y in 0..64 {
            for x in 0..64 {
                // One tile further on must read the same lattice values.
                assert_eq!(n.at(x + 64, y), n.at(x, y));
                assert_eq!(n.at(x, y + 64), n.at(x, y));
            }
        }
        let other_seed = ValueNoise { seed: 2, ..n };
        assert_ne!(other_seed.at(5, 5), ValueNoise { w: 64, h: 64, cell: 16, octaves: 3, seed: 1 }.at(5, 5));
    }
}
