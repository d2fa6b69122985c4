//! Texel formats: how a texture's texels are stored on the GPU (`TexelFormat`, the one list
//! the budget, the uploads and the stats share), texels beyond 8-bit RGBA in linear-light
//! float (`LinearImage`) and their CPU mip chain. What a texture file holds, and its decoding
//! into these, is the crate's `texture_file` module (which reads these, not the other way).
//!
//! 8-bit PNG and JPEG files keep their path through `Rgba8` unchanged. A 16-bit PNG becomes
//! `Rgba16Unorm`: 16 bits per channel, filterable in wgpu (with `TEXTURE_FORMAT_16BIT_NORM`,
//! which lavapipe has), twice the bytes of RGBA8 and 256 times finer steps. Radiance HDR and
//! OpenEXR files (decoded by the `image` crate's `hdr` and `exr` decoders, the latter the `exr`
//! crate) become `Rgba32Float`, which keeps every value of a float32 source and is filterable
//! with `FLOAT32_FILTERABLE` (lavapipe has it). Either falls back to `Rgba16Float` (filterable
//! everywhere, 8 bytes a texel) on a device without the feature; the stats say so.
//!
//! The hardware filters texels as stored, and there is no sRGB variant of the 16-bit and float
//! formats, so such texels are kept in linear light: an sRGB-encoded 16-bit PNG is decoded
//! with `srgb_to_linear` when it is loaded (its darkest step, 1/65535/12.92 in linear light,
//! becomes one 16-bit step of 1/65535: still 23 times finer than 8-bit sRGB's darkest step).
//! HDR and EXR files hold linear light already.

use super::mips::{downsample_clamped, level_size, mip_level_count};
use super::{srgb_to_linear, Rgba8};
use footprint_scene::MipKernel;

/// How a texture's texels are stored on the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TexelFormat {
    Rgba8Unorm,
    Rgba8UnormSrgb,
    Rgba16Unorm,
    Rgba16Float,
    Rgba32Float,
    Bc1RgbaUnorm,
    Bc1RgbaUnormSrgb,
}

impl TexelFormat {
    /// The format's name as the stats spell it (wgpu's name in lower case).
    pub fn name(self) -> &'static str {
        match self {
            TexelFormat::Rgba8Unorm => "rgba8unorm",
            TexelFormat::Rgba8UnormSrgb => "rgba8unormsrgb",
            TexelFormat::Rgba16Unorm => "rgba16unorm",
            TexelFormat::Rgba16Float => "rgba16float",
            TexelFormat::Rgba32Float => "rgba32float",
            TexelFormat::Bc1RgbaUnorm => "bc1rgbaunorm",
            TexelFormat::Bc1RgbaUnormSrgb => "bc1rgbaunormsrgb",
        }
    }

    /// Bytes of one level of `w`×`h` texels (BC1: 8 per 4×4 block, partial blocks whole).
    pub fn level_bytes(self, w: u32, h: u32) -> u64 {
        match self.texel_bytes() {
            Some(b) => w as u64 * h as u64 * b as u64,
            // 8 bytes a 4×4 block (the one home of the count `bc1::level_bytes` gives).
            None => w.div_ceil(4) as u64 * h.div_ceil(4) as u64 * 8,
        }
    }

    /// Bytes of a `w`×`h` texture, with its full mip chain when `mips`.
    pub fn texture_bytes(self, w: u32, h: u32, mips: bool) -> u64 {
        let levels = if mips { mip_level_count(w.max(1), h.max(1)) } else { 1 };
        (0..levels).map(|l| level_size(w.max(1), h.max(1), l)).map(|(lw, lh)| self.level_bytes(lw, lh)).sum()
    }

    /// Bytes of one texel of an uncompressed format (None for BC1).
    pub fn texel_bytes(self) -> Option<u32> {
        match self {
            TexelFormat::Rgba8Unorm | TexelFormat::Rgba8UnormSrgb => Some(4),
            TexelFormat::Rgba16Unorm | TexelFormat::Rgba16Float => Some(8),
            TexelFormat::Rgba32Float => Some(16),
            TexelFormat::Bc1RgbaUnorm | TexelFormat::Bc1RgbaUnormSrgb => None,
        }
    }

    /// Whether texels may hold values above 1 (float formats): mip levels are then clamped to
    /// [0, ∞) instead of [0, 1].
    pub fn is_float(self) -> bool {
        matches!(self, TexelFormat::Rgba16Float | TexelFormat::Rgba32Float)
    }

    /// The bytes of linear-light texels in this (uncompressed, non-8-bit) format: unorm16
    /// rounded to nearest, halves up; half floats rounded to nearest even, clamped to the
    /// largest finite half; float32 as they are.
    pub fn encode(self, px: &[[f32; 4]]) -> Vec<u8> {
        match self {
            TexelFormat::Rgba16Unorm => {
                px.iter().flatten().flat_map(|&v| ((v.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes()).collect()
            }
            TexelFormat::Rgba16Float => {
                px.iter().flatten().flat_map(|&v| half::f16::from_f32(v.min(half::f16::MAX.to_f32())).to_bits().to_le_bytes()).collect()
            }
            TexelFormat::Rgba32Float => px.iter().flatten().flat_map(|v| v.to_le_bytes()).collect(),
            other => panic!("{} texels are not encoded from floats", other.name()),
        }
    }

    /// The linear-light texels of bytes in this format (the inverse of `encode`).
    pub fn decode(self, bytes: &[u8]) -> Vec<[f32; 4]> {
        let values: Vec<f32> = match self {
            TexelFormat::Rgba16Unorm => bytes.chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0).collect(),
            TexelFormat::Rgba16Float => bytes.chunks_exact(2).map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32()).collect(),
            TexelFormat::Rgba32Float => bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect(),
            other => panic!("{} texels are not decoded to floats", other.name()),
        };
        values.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
    }
}

/// Texels beyond 8 bits: linear-light RGBA floats, row-major from the top-left texel, and the
/// format they are stored in on the GPU (`Rgba16Unorm` or `Rgba32Float`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearImage {
    pub width: u32,
    pub height: u32,
    pub px: Vec<[f32; 4]>,
    pub format: TexelFormat,
}

/// 16-bit RGBA values as linear-light texels stored as `Rgba16Unorm` (colour decoded from
/// sRGB when `srgb`; alpha is always linear).
pub fn from_unorm16(width: u32, height: u32, values: &[u16], srgb: bool) -> LinearImage {
    let px = values
        .chunks_exact(4)
        .map(|c| {
            let v = |k: usize| c[k] as f32 / 65535.0;
            let colour = |k: usize| if srgb { srgb_to_linear(v(k)) } else { v(k) };
            [colour(0), colour(1), colour(2), v(3)]
        })
        .collect();
    LinearImage { width, height, px, format: TexelFormat::Rgba16Unorm }
}

/// The full mip chain of texels beyond 8 bits, each level's texels as `format` stores them:
/// level 0 is the stored texels (rounded to `format`, as the GPU reads them), each further
/// level made with `kernel` from the float values of the level above (not from its stored
/// ones) and clamped to [0, 1], or to [0, ∞) for float formats. The CPU reference of the GPU's
/// chains of 16-bit and float textures.
pub fn linear_mip_chain(base: &LinearImage, format: TexelFormat, kernel: MipKernel) -> Vec<Vec<[f32; 4]>> {
    let max = if format.is_float() { f32::INFINITY } else { 1.0 };
    let mut px = format.decode(&format.encode(&base.px));
    let (mut w, mut h) = (base.width, base.height);
    let mut levels = vec![px.clone()];
    while w > 1 || h > 1 {
        let (nw, nh, next) = downsample_clamped(kernel, w, h, &px, max);
        levels.push(format.decode(&format.encode(&next)));
        (w, h, px) = (nw, nh, next);
    }
    levels
}

/// The nearest 8-bit RGBA of linear texels (sRGB-encoded when `srgb`): what the methods built
/// on 8-bit texels (the bake's albedo) read of a texture beyond 8 bits.
pub fn to_rgba8(img: &LinearImage, srgb: bool) -> Rgba8 {
    let clamped: Vec<[f32; 4]> = img.px.iter().map(|p| p.map(|v| v.clamp(0.0, 1.0))).collect();
    super::from_linear(img.width, img.height, &clamped, srgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unorm16_and_float_texels_round_trip_through_their_bytes() {
        let px = vec![[0.0, 1.0 / 65535.0, 0.5, 1.0], [0.25, 0.125, 3.5, 1.0]];
        let f32s = TexelFormat::Rgba32Float.decode(&TexelFormat::Rgba32Float.encode(&px));
        assert_eq!(f32s, px);
        let halves = TexelFormat::Rgba16Float.decode(&TexelFormat::Rgba16Float.encode(&px));
        assert_eq!(halves[1], [0.25, 0.125, 3.5, 1.0]);
        let unorm = TexelFormat::Rgba16Unorm.encode(&px[..1]);
        assert_eq!(unorm, [0, 0, 1, 0, 0x00, 0x80, 0xff, 0xff], "0, 1/65535, 0.5 (32767.5 rounds up), 1");
    }

    #[test]
    fn sixteen_bit_values_keep_steps_that_8_bits_merge() {
        // Two neighbouring 16-bit values 8-bit texels cannot tell apart stay two values.
        let img = from_unorm16(2, 1, &[1000, 1000, 1000, 65535, 1001, 1001, 1001, 65535], false);
        let bytes = img.format.encode(&img.px);
        assert_eq!(u16::from_le_bytes([bytes[0], bytes[1]]), 1000);
        assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), 1001);
        let eight = to_rgba8(&img, false);
        assert_eq!(eight.texels[0], eight.texels[4], "8 bits merge them: the case this format exists for");
    }

    #[test]
    fn bytes_per_level_follow_the_format() {
        assert_eq!(TexelFormat::Rgba16Unorm.texture_bytes(4, 4, true), (16 + 4 + 1) * 8);
        assert_eq!(TexelFormat::Rgba32Float.texture_bytes(4, 2, false), 8 * 16);
        assert_eq!(TexelFormat::Bc1RgbaUnormSrgb.texture_bytes(8, 8, true), (4 + 1 + 1 + 1) * 8);
        assert_eq!(TexelFormat::Rgba8UnormSrgb.texture_bytes(4, 4, true), (16 + 4 + 1) * 4);
    }
}
