//! DDS files holding BC1 blocks: written with the classic `DXT1` FourCC header that every
//! tool reads; read from that header or from the DX10 extension (`BC1_UNORM[_SRGB]`).
//!
//! Layout: the magic `"DDS "`, a 124-byte little-endian header (size, flags, height, width,
//! linear size of level 0, depth, mip count, 11 reserved words, a 32-byte pixel format
//! and four caps words), optionally a 20-byte DX10 header, then every mip level's blocks
//! from the largest down, each level row-major with ⌈w/4⌉·⌈h/4⌉ blocks of 8 bytes.

use crate::bc1::{level_bytes, BLOCK_BYTES};
use crate::image::mips::level_size;

const MAGIC: &[u8; 4] = b"DDS ";
const HEADER_SIZE: u32 = 124;
const PIXEL_FORMAT_SIZE: u32 = 32;

// Header flags.
const DDSD_CAPS: u32 = 0x1;
const DDSD_HEIGHT: u32 = 0x2;
const DDSD_WIDTH: u32 = 0x4;
const DDSD_PIXELFORMAT: u32 = 0x1000;
const DDSD_MIPMAPCOUNT: u32 = 0x2_0000;
const DDSD_LINEARSIZE: u32 = 0x8_0000;
// Pixel-format flag: the FourCC field names the format.
const DDPF_FOURCC: u32 = 0x4;
// Caps.
const DDSCAPS_COMPLEX: u32 = 0x8;
const DDSCAPS_TEXTURE: u32 = 0x1000;
const DDSCAPS_MIPMAP: u32 = 0x40_0000;
// DX10 extension: DXGI formats and the 2D resource dimension.
const DXGI_FORMAT_BC1_UNORM: u32 = 71;
const DXGI_FORMAT_BC1_UNORM_SRGB: u32 = 72;
const D3D10_RESOURCE_DIMENSION_TEXTURE2D: u32 = 3;

/// A BC1 texture: level 0's size and every level's blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct Bc1Dds {
    pub width: u32,
    pub height: u32,
    pub levels: Vec<Vec<u8>>,
}

/// The DDS file of a BC1 texture (`DXT1` FourCC; a mip count and the mipmap caps when it has
/// more than one level).
pub fn write(t: &Bc1Dds) -> Vec<u8> {
    let mips = t.levels.len() as u32;
    let mut flags = DDSD_CAPS | DDSD_HEIGHT | DDSD_WIDTH | DDSD_PIXELFORMAT | DDSD_LINEARSIZE;
    let mut caps = DDSCAPS_TEXTURE;
    if mips > 1 {
        flags |= DDSD_MIPMAPCOUNT;
        caps |= DDSCAPS_COMPLEX | DDSCAPS_MIPMAP;
    }
    let mut words: Vec<u32> = vec![HEADER_SIZE, flags, t.height, t.width, level_bytes(t.width, t.height) as u32, 0, mips];
    words.extend([0; 11]); // reserved
    words.extend([PIXEL_FORMAT_SIZE, DDPF_FOURCC, u32::from_le_bytes(*b"DXT1"), 0, 0, 0, 0, 0]);
    words.extend([caps, 0, 0, 0, 0]); // caps, caps2, caps3, caps4, reserved
    let mut out = Vec::with_capacity(128 + t.levels.iter().map(Vec::len).sum::<usize>());
    out.extend_from_slice(MAGIC);
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    debug_assert_eq!(out.len(), 128);
    for l in &t.levels {
        out.extend_from_slice(l);
    }
    out
}

/// Read a BC1 DDS file, or say why it is not one.
pub fn read(bytes: &[u8]) -> Result<Bc1Dds, String> {
    if bytes.len() < 128 || &bytes[..4] != MAGIC {
        return Err("not a DDS file (no \"DDS \" header)".into());
    }
    let word = |i: usize| u32::from_le_bytes(bytes[4 + 4 * i..8 + 4 * i].try_into().expect("4 bytes"));
    if word(0) != HEADER_SIZE {
        return Err(format!("the DDS header says it is {} bytes, not {HEADER_SIZE}", word(0)));
    }
    let (flags, height, width, mip_count) = (word(1), word(2), word(3), word(6));
    let (pf_flags, four_cc) = (word(19), word(20));
    if pf_flags & DDPF_FOURCC == 0 {
        return Err("the DDS pixel format is uncompressed, not BC1 (DXT1)".into());
    }
    let mut data = 128;
    match &four_cc.to_le_bytes() {
        b"DXT1" => {}
        b"DX10" => {
            if bytes.len() < 148 {
                return Err("the DDS file ends inside its DX10 header".into());
            }
            let dx10 = |i: usize| u32::from_le_bytes(bytes[128 + 4 * i..132 + 4 * i].try_into().expect("4 bytes"));
            if !matches!(dx10(0), DXGI_FORMAT_BC1_UNORM | DXGI_FORMAT_BC1_UNORM_SRGB) {
                return Err(format!("the DDS file holds DXGI format {}, not BC1 (71 or 72)", dx10(0)));
            }
            if dx10(1) != D3D10_RESOURCE_DIMENSION_TEXTURE2D || dx10(3) > 1 {
                return Err("the DDS file is not a single 2D texture".into());
            }
            data = 148;
        }
        other => return Err(format!("the DDS file holds FourCC {:?}, not DXT1", String::from_utf8_lossy(other))),
    }
    if width == 0 || height == 0 {
        return Err(format!("the DDS file is {width}×{height}"));
    }
    let full_chain = 32 - width.max(height).leading_zeros();
    let levels = if flags & DDSD_MIPMAPCOUNT != 0 || mip_count > 1 { mip_count.max(1) } else { 1 };
    if levels > full_chain {
        return Err(format!("the DDS file claims {levels} mip levels; {width}×{height} has at most {full_chain}"));
    }
    let mut out = Vec::with_capacity(levels as usize);
    for l in 0..levels {
        let (w, h) = level_size(width, height, l);
        let n = level_bytes(w, h);
        let Some(level) = bytes.get(data..data + n) else {
            return Err(format!(
                "the DDS file is truncated: level {l} ({w}×{h}) needs {n} bytes at offset {data}, the file has {}",
                bytes.len()
            ));
        };
        out.push(level.to_vec());
        data += n;
    }
    debug_assert!(out.iter().all(|l| l.len() % BLOCK_BYTES == 0));
    Ok(Bc1Dds { width, height, levels: out })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(w: u32, h: u32, mips: bool) -> Bc1Dds {
        let count = if mips { 32 - w.max(h).leading_zeros() } else { 1 };
        let levels = (0..count)
            .map(|l| {
                let (lw, lh) = level_size(w, h, l);
                (0..level_bytes(lw, lh)).map(|i| (i * 7 + l as usize) as u8).collect()
            })
            .collect();
        Bc1Dds { width: w, height: h, levels }
    }

    #[test]
    fn header_fields_sit_where_the_format_puts_them() {
        let t = texture(20, 12, true);
        let b = write(&t);
        let word = |offset: usize| u32::from_le_bytes(b[offset..offset + 4].try_into().unwrap());
        assert_eq!(&b[0..4], b"DDS ");
        assert_eq!(word(4), 124);
        assert_eq!(word(12), 12, "height");
        assert_eq!(word(16), 20, "width");
        assert_eq!(word(20), 5 * 3 * 8, "linear size of level 0");
        assert_eq!(word(28), 5, "mip count of 20×12: 20, 10, 5, 2, 1");
        assert_eq!(word(76), 32, "pixel format size");
        assert_eq!(&b[84..88], b"DXT1");
        assert_eq!(word(108), DDSCAPS_TEXTURE | DDSCAPS_COMPLEX | DDSCAPS_MIPMAP);
        // 20×12: 5×3 blocks, 10×6: 3×2, 5×3: 2×1, 2×1: 1, 1×1: 1
        assert_eq!(b.len(), 128 + (15 + 6 + 2 + 1 + 1) * 8);
    }

    #[test]
    fn round_trips_with_and_without_mips() {
        for (w, h, mips) in [(1, 1, false), (7, 3, true), (64, 16, true), (5, 9, false)] {
            let t = texture(w, h, mips);
            assert_eq!(read(&write(&t)).unwrap(), t, "{w}×{h}");
        }
    }

    #[test]
    fn reads_the_dx10_header() {
        let t = texture(8, 8, false);
        let classic = write(&t);
        let mut b = classic[..128].to_vec();
        b[84..88].copy_from_slice(b"DX10");
        for w in [DXGI_FORMAT_BC1_UNORM_SRGB, D3D10_RESOURCE_DIMENSION_TEXTURE2D, 0, 1, 0] {
            b.extend_from_slice(&w.to_le_bytes());
        }
        b.extend_from_slice(&classic[128..]);
        assert_eq!(read(&b).unwrap(), t);
    }

    #[test]
    fn rejects_what_is_not_bc1() {
        let b = write(&texture(8, 8, true));
        assert!(read(&b[..100]).unwrap_err().contains("not a DDS"));
        assert!(read(&b[..b.len() - 1]).unwrap_err().contains("truncated"));
        let mut dxt5 = b.clone();
        dxt5[84..88].copy_from_slice(b"DXT5");
        assert!(read(&dxt5).unwrap_err().contains("DXT5"));
        let mut too_many = b.clone();
        too_many[28] = 9;
        assert!(read(&too_many).unwrap_err().contains("mip levels"));
    }
}
