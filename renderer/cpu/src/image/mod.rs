//! Texture texels on the CPU: the RGBA8 image, image files (decoded within the scene limits),
//! and the sRGB transfer functions between 8-bit texels and linear light. The folder's other
//! modules make texels: `procedural` (procedural textures, value noise, the direction-gradient
//! cube), `mips` (the mip kernels' weights, downsampling, the CPU mip chain), `ripmap` (the
//! RIP-map atlas, from `mips`' one-axis downsampling) and `format` (the GPU texel formats, and
//! files beyond 8-bit RGBA: 16-bit PNG, Radiance HDR, OpenEXR, BC1 DDS).

pub mod format;
pub mod mips;
pub mod procedural;
pub mod ripmap;
pub mod volume;

/// An RGBA8 image, row-major from the top-left texel.
#[derive(Debug, Clone, PartialEq)]
pub struct Rgba8 {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u8>,
}

/// The sRGB transfer function (IEC 61966-2-1), encoded value -> linear light.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light -> sRGB-encoded value.
pub fn linear_to_srgb(l: f32) -> f32 {
    if l <= 0.0031308 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Quantise a [0, 1] value to 8 bits, rounding to nearest.
pub fn to_unorm8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Decode a PNG or JPEG file's bytes to RGBA8. The decoder's limits are the scene limits
/// (`MAX_DIMENSION` per side, `MAX_GPU_BYTES` of memory), so a file whose header claims a huge
/// image fails cleanly instead of allocating it.
pub fn decode_image(bytes: &[u8]) -> Result<Rgba8, String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format().map_err(|e| e.to_string())?;
    reader.limits(decoder_limits());
    let img = reader.decode().map_err(|e| e.to_string())?;
    let rgba = img.to_rgba8();
    Ok(Rgba8 { width: rgba.width(), height: rgba.height(), texels: rgba.into_raw() })
}

pub(crate) fn decoder_limits() -> image::Limits {
    let mut l = image::Limits::default();
    l.max_image_width = Some(footprint_scene::limits::MAX_DIMENSION);
    l.max_image_height = Some(footprint_scene::limits::MAX_DIMENSION);
    l.max_alloc = Some(footprint_scene::limits::MAX_GPU_BYTES);
    l
}

/// Read a texture file's header: its size, checked against `MAX_DIMENSION`. The file must be
/// a regular file of at most `MAX_ASSET_FILE_BYTES`.
pub fn file_dimensions(path: &std::path::Path) -> Result<(u32, u32), String> {
    use footprint_scene::limits::{check_regular_file, MAX_ASSET_FILE_BYTES, MAX_DIMENSION};
    check_regular_file(path, MAX_ASSET_FILE_BYTES)?;
    // Only the header is read (the file is read whole once, when it is decoded).
    let (w, h) = image::ImageReader::open(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))
        .and_then(|r| r.with_guessed_format().map_err(|e| format!("cannot read {}: {e}", path.display())))
        .and_then(|mut r| {
            r.no_limits();
            r.into_dimensions().map_err(|e| format!("cannot decode {}: {e}", path.display()))
        })?;
    if w == 0 || h == 0 || w > MAX_DIMENSION || h > MAX_DIMENSION {
        return Err(format!("{} is {w}×{h}; each side must be 1..={MAX_DIMENSION}", path.display()));
    }
    Ok((w, h))
}

/// Read and decode a texture file (after `file_dimensions` accepted it).
pub fn load_file(path: &std::path::Path) -> Result<Rgba8, String> {
    let bytes = footprint_scene::limits::read_regular_file(path, footprint_scene::limits::MAX_ASSET_FILE_BYTES)?;
    decode_image(&bytes).map_err(|e| format!("cannot decode {}: {e}", path.display()))
}

/// Linear-light float RGBA of an RGBA8 image (alpha is always linear). The decode is a table
/// of `srgb_to_linear(k / 255)` for the 256 values: the same numbers, without a `powf` each.
pub fn to_linear(img: &Rgba8, srgb: bool) -> Vec<[f32; 4]> {
    static TABLES: std::sync::OnceLock<([f32; 256], [f32; 256])> = std::sync::OnceLock::new();
    let (decode, unorm) =
        TABLES.get_or_init(|| (std::array::from_fn(|k| srgb_to_linear(k as f32 / 255.0)), std::array::from_fn(|k| k as f32 / 255.0)));
    let colour = if srgb { decode } else { unorm };
    img.texels
        .chunks_exact(4)
        .map(|t| [colour[t[0] as usize], colour[t[1] as usize], colour[t[2] as usize], unorm[t[3] as usize]])
        .collect()
}

/// RGBA8 texels of linear-light float RGBA (sRGB-encoded when `srgb`; alpha stays linear).
pub fn from_linear(w: u32, h: u32, px: &[[f32; 4]], srgb: bool) -> Rgba8 {
    let mut texels = Vec::with_capacity(px.len() * 4);
    for p in px {
        for (i, v) in p.iter().enumerate() {
            texels.push(to_unorm8(if srgb && i < 3 { linear_to_srgb(*v) } else { *v }));
        }
    }
    Rgba8 { width: w, height: h, texels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_every_8_bit_value() {
        for v in 0..=255u8 {
            let l = srgb_to_linear(v as f32 / 255.0);
            assert_eq!(to_unorm8(linear_to_srgb(l)), v);
        }
    }
}
