//! Texture files: what a file holds, read from its header alone (before the budget is
//! checked), and its texels decoded — 8-bit PNG and JPEG exactly as `image::decode_image`
//! does, 16-bit PNG and float (Radiance HDR, OpenEXR: the `image` crate's `hdr` and `exr`
//! decoders, the latter the `exr` crate) into linear light (`image::format`), DDS into its BC1
//! blocks (`bc1::dds`).

use crate::bc1::dds::{self, Bc1Dds};
use crate::image::format::{from_unorm16, LinearImage, TexelFormat};
use crate::image::Rgba8;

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
    reader.limits(crate::image::decoder_limits());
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
