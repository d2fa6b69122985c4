//! Texel formats: how a texture's texels are stored on the GPU (`TexelFormat`, the one list
//! the budget, the uploads and the stats share), what a texture file holds (read from its
//! header alone, before the budget is checked), and the decoding of files and arrays beyond
//! 8-bit RGBA into linear-light float texels (`LinearImage`).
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

use super::{srgb_to_linear, Rgba8};
use crate::bc1::dds::{self, Bc1Dds};
use crate::image::mips::level_size;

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
            None => crate::bc1::level_bytes(w, h) as u64,
        }
    }

    /// Bytes of a `w`×`h` texture, with its full mip chain when `mips`.
    pub fn texture_bytes(self, w: u32, h: u32, mips: bool) -> u64 {
        let levels = if mips { crate::image::mips::mip_level_count(w.max(1), h.max(1)) } else { 1 };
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

/// What a texture file holds, from its header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileTexels {
    /// 8 bits a channel (PNG, JPEG): `Rgba8`, the path every existing scene takes.
    Rgba8,
    /// 16 bits a channel (PNG): `Rgba16Unorm`.
    Unorm16,
    /// Float (Radiance HDR, OpenEXR): `Rgba32Float`, linear light.
    Float,
    /// BC1 blocks (DDS), sampled as they are.
    Bc1,
}

impl FileTexels {
    /// The GPU format of these texels before any device fallback (`srgb` for 8-bit and BC1).
    pub fn format(self, srgb: bool) -> TexelFormat {
        match (self, srgb) {
            (FileTexels::Rgba8, false) => TexelFormat::Rgba8Unorm,
            (FileTexels::Rgba8, true) => TexelFormat::Rgba8UnormSrgb,
            (FileTexels::Unorm16, _) => TexelFormat::Rgba16Unorm,
            (FileTexels::Float, _) => TexelFormat::Rgba32Float,
            (FileTexels::Bc1, false) => TexelFormat::Bc1RgbaUnorm,
            (FileTexels::Bc1, true) => TexelFormat::Bc1RgbaUnormSrgb,
        }
    }
}

/// A texture file's header: its size (checked against `MAX_DIMENSION`), what its texels are,
/// and for a DX10 DDS file the encoding it declares. The file must be a regular file of at
/// most `MAX_ASSET_FILE_BYTES`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FileHeader {
    pub width: u32,
    pub height: u32,
    pub texels: FileTexels,
    pub declared_srgb: Option<bool>,
}

/// Whether these bytes start a DDS file.
pub fn is_dds(bytes: &[u8]) -> bool {
    bytes.starts_with(b"DDS ")
}

/// Read a texture file's header (a DDS file is read and checked whole: it is what is uploaded).
pub fn file_header(path: &std::path::Path) -> Result<FileHeader, String> {
    use footprint_scene::limits::{check_regular_file, MAX_ASSET_FILE_BYTES, MAX_DIMENSION};
    check_regular_file(path, MAX_ASSET_FILE_BYTES)?;
    let mut magic = [0u8; 4];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut magic))
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let header = if is_dds(&magic[..n]) {
        let bytes = footprint_scene::limits::read_regular_file(path, MAX_ASSET_FILE_BYTES)?;
        let t = dds::read(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        FileHeader { width: t.width, height: t.height, texels: FileTexels::Bc1, declared_srgb: t.srgb }
    } else {
        let decoder = image::ImageReader::open(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))
            .and_then(|r| r.with_guessed_format().map_err(|e| format!("cannot read {}: {e}", path.display())))
            .and_then(|mut r| {
                r.no_limits();
                r.into_decoder().map_err(|e| format!("cannot decode {}: {e}", path.display()))
            })?;
        let (width, height) = image::ImageDecoder::dimensions(&decoder);
        let texels = texels_of(image::ImageDecoder::color_type(&decoder));
        FileHeader { width, height, texels, declared_srgb: None }
    };
    let (w, h) = (header.width, header.height);
    if w == 0 || h == 0 || w > MAX_DIMENSION || h > MAX_DIMENSION {
        return Err(format!("{} is {w}×{h}; each side must be 1..={MAX_DIMENSION}", path.display()));
    }
    Ok(header)
}

fn texels_of(c: image::ColorType) -> FileTexels {
    use image::ColorType::*;
    match c {
        L16 | La16 | Rgb16 | Rgba16 => FileTexels::Unorm16,
        Rgb32F | Rgba32F => FileTexels::Float,
        _ => FileTexels::Rgba8,
    }
}

/// A texture file's texels, decoded.
#[derive(Debug, Clone)]
pub enum FileImage {
    Rgba8(Rgba8),
    Linear(LinearImage),
    Bc1(Bc1Dds),
}

/// Decode a texture file's bytes: 8-bit images exactly as `decode_image` does, 16-bit and
/// float ones to linear light (`srgb`: the 16-bit values are sRGB-encoded), DDS to its blocks.
pub fn decode_file(bytes: &[u8], srgb: bool) -> Result<FileImage, String> {
    if is_dds(bytes) {
        return dds::read(bytes).map(FileImage::Bc1);
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format().map_err(|e| e.to_string())?;
    reader.limits(super::decoder_limits());
    let img = reader.decode().map_err(|e| e.to_string())?;
    Ok(match texels_of(img.color()) {
        FileTexels::Rgba8 | FileTexels::Bc1 => {
            let rgba = img.to_rgba8();
            FileImage::Rgba8(Rgba8 { width: rgba.width(), height: rgba.height(), texels: rgba.into_raw() })
        }
        FileTexels::Unorm16 => {
            let rgba = img.to_rgba16();
            FileImage::Linear(from_unorm16(rgba.width(), rgba.height(), rgba.as_raw(), srgb))
        }
        FileTexels::Float => {
            let rgba = img.to_rgba32f();
            let (width, height) = (rgba.width(), rgba.height());
            let raw = rgba.into_raw();
            if let Some(i) = raw.iter().position(|v| !v.is_finite() || *v < 0.0) {
                let t = i / 4;
                return Err(format!(
                    "texel ({}, {}) holds {}: float texels must be finite and not negative",
                    t as u32 % width,
                    t as u32 / width,
                    raw[i]
                ));
            }
            FileImage::Linear(LinearImage {
                width,
                height,
                px: raw.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
                format: TexelFormat::Rgba32Float,
            })
        }
    })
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
        assert_eq!(TexelFormat::Rgba8UnormSrgb.texture_bytes(4, 4, true), crate::budget::texture_bytes(4, 4, true));
    }
}
