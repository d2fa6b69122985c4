//! DDS files holding BC1 blocks, through the `ddsfile` crate: read from the legacy `DXT1`
//! FourCC header or from the DX10 extension (`BC1_UNORM`, `BC1_UNORM_SRGB`), as other tools
//! (texconv, etcpak, quicktex, Pillow) write them; written with the DX10 header and
//! `BC1_UNORM_SRGB` when the texels are sRGB-encoded, `BC1_UNORM` when they are linear, and
//! the legacy `DXT1` header when the encoding is not known (`bc1 bench`'s files).
//!
//! Layout: the magic `"DDS "`, a 124-byte header, optionally a 20-byte DX10 header, then every
//! mip level's blocks from the largest down, each level row-major with ⌈w/4⌉·⌈h/4⌉ blocks of
//! 8 bytes. The crate parses the headers; the level sizes and the truncation checks, with the
//! byte offset where the data runs out, are here.

use crate::bc1::{level_bytes, BLOCK_BYTES};
use crate::image::mips::level_size;
use ddsfile::{AlphaMode, D3D10ResourceDimension, D3DFormat, Dds, DxgiFormat, NewD3dParams, NewDxgiParams};

/// Bytes before the blocks: the magic and the header, and the DX10 header when there is one.
const LEGACY_HEADER_BYTES: usize = 128;
const DX10_HEADER_BYTES: usize = 148;

/// A BC1 texture: level 0's size, every level's blocks, and the encoding the file declares:
/// `Some(true)` for `BC1_UNORM_SRGB`, `Some(false)` for `BC1_UNORM`, `None` for the legacy
/// `DXT1` header, which does not say.
#[derive(Debug, Clone, PartialEq)]
pub struct Bc1Dds {
    pub width: u32,
    pub height: u32,
    pub levels: Vec<Vec<u8>>,
    pub srgb: Option<bool>,
}

/// The DDS file of a BC1 texture: DX10 with `BC1_UNORM[_SRGB]` when `srgb` says which, else
/// the legacy `DXT1` header; a mip count and the mipmap caps when it has more than one level.
pub fn write(t: &Bc1Dds) -> Vec<u8> {
    let mipmap_levels = Some(t.levels.len() as u32);
    let made = match t.srgb {
        None => Dds::new_d3d(NewD3dParams {
            height: t.height,
            width: t.width,
            depth: None,
            format: D3DFormat::DXT1,
            mipmap_levels,
            caps2: None,
        }),
        Some(srgb) => Dds::new_dxgi(NewDxgiParams {
            height: t.height,
            width: t.width,
            depth: None,
            format: if srgb { DxgiFormat::BC1_UNorm_sRGB } else { DxgiFormat::BC1_UNorm },
            mipmap_levels,
            array_layers: None,
            caps2: None,
            is_cubemap: false,
            resource_dimension: D3D10ResourceDimension::Texture2D,
            alpha_mode: AlphaMode::Unknown,
        }),
    };
    let mut dds = made.expect("BC1 is a format ddsfile knows");
    dds.data = t.levels.concat();
    let mut out = Vec::with_capacity(DX10_HEADER_BYTES + dds.data.len());
    dds.write(&mut out).expect("writing to a Vec cannot fail");
    out
}

/// Read a BC1 DDS file, or say why it is not one (with the byte offset where its data ends
/// too soon).
pub fn read(bytes: &[u8]) -> Result<Bc1Dds, String> {
    if bytes.len() < 4 || &bytes[..4] != b"DDS " {
        return Err("not a DDS file (no \"DDS \" header)".into());
    }
    let dds = Dds::read(bytes).map_err(|e| match e {
        ddsfile::Error::Io(_) => {
            format!("the DDS file ends inside its header ({} bytes; the header needs 128, 148 with DX10)", bytes.len())
        }
        other => format!("the DDS header is not valid: {other}"),
    })?;
    let (srgb, data) = match (&dds.header10, dds.get_d3d_format()) {
        (Some(h10), _) => {
            let srgb = match h10.dxgi_format {
                DxgiFormat::BC1_UNorm | DxgiFormat::BC1_Typeless => false,
                DxgiFormat::BC1_UNorm_sRGB => true,
                other => return Err(format!("the DDS file holds DXGI format {other:?}, not BC1 (BC1_UNORM or BC1_UNORM_SRGB)")),
            };
            if h10.resource_dimension != D3D10ResourceDimension::Texture2D || h10.array_size > 1 || dds.header.depth.is_some_and(|d| d > 1)
            {
                return Err("the DDS file is not a single 2D texture (an array, a cube or a volume)".into());
            }
            (Some(srgb), DX10_HEADER_BYTES)
        }
        (None, Some(D3DFormat::DXT1)) => (None, LEGACY_HEADER_BYTES),
        (None, Some(other)) => return Err(format!("the DDS file holds {other:?}, not BC1 (DXT1)")),
        (None, None) => {
            let what = dds
                .header
                .spf
                .fourcc
                .as_ref()
                .map_or("an uncompressed format".to_owned(), |f| format!("FourCC {:?}", String::from_utf8_lossy(&f.0.to_le_bytes())));
            return Err(format!("the DDS file holds {what}, not BC1 (DXT1)"));
        }
    };
    let (width, height) = (dds.header.width, dds.header.height);
    if width == 0 || height == 0 {
        return Err(format!("the DDS file is {width}×{height}"));
    }
    let full_chain = 32 - width.max(height).leading_zeros();
    let levels = dds.header.mip_map_count.unwrap_or(1).max(1);
    if levels > full_chain {
        return Err(format!("the DDS file claims {levels} mip levels; {width}×{height} has at most {full_chain}"));
    }
    let mut out = Vec::with_capacity(levels as usize);
    let mut at = data;
    for l in 0..levels {
        let (w, h) = level_size(width, height, l);
        let n = level_bytes(w, h);
        let Some(level) = bytes.get(at..at + n) else {
            return Err(format!("the DDS file is truncated at byte {}: level {l} ({w}×{h}) needs {n} bytes from offset {at}", bytes.len()));
        };
        out.push(level.to_vec());
        at += n;
    }
    debug_assert!(out.iter().all(|l| l.len() % BLOCK_BYTES == 0));
    Ok(Bc1Dds { width, height, levels: out, srgb })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(w: u32, h: u32, mips: bool, srgb: Option<bool>) -> Bc1Dds {
        let count = if mips { 32 - w.max(h).leading_zeros() } else { 1 };
        let levels = (0..count)
            .map(|l| {
                let (lw, lh) = level_size(w, h, l);
                (0..level_bytes(lw, lh)).map(|i| (i * 7 + l as usize) as u8).collect()
            })
            .collect();
        Bc1Dds { width: w, height: h, levels, srgb }
    }

    #[test]
    fn header_fields_sit_where_the_format_puts_them() {
        let t = texture(20, 12, true, None);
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
        assert_eq!(word(108), 0x1000 | 0x8 | 0x40_0000, "caps: texture, complex, mipmap");
        // 20×12: 5×3 blocks, 10×6: 3×2, 5×3: 2×1, 2×1: 1, 1×1: 1
        assert_eq!(b.len(), 128 + (15 + 6 + 2 + 1 + 1) * 8);
    }

    #[test]
    fn srgb_texels_get_the_dx10_header_with_bc1_unorm_srgb() {
        for (srgb, dxgi) in [(true, 72u32), (false, 71)] {
            let b = write(&texture(8, 8, false, Some(srgb)));
            let word = |offset: usize| u32::from_le_bytes(b[offset..offset + 4].try_into().unwrap());
            assert_eq!(&b[84..88], b"DX10");
            assert_eq!(word(128), dxgi, "DXGI format");
            assert_eq!(word(132), 3, "resource dimension: 2D texture");
            assert_eq!(word(140), 1, "array size");
            assert_eq!(b.len(), 148 + 4 * 8);
        }
    }

    #[test]
    fn round_trips_with_and_without_mips() {
        for (w, h, mips) in [(1, 1, false), (7, 3, true), (64, 16, true), (5, 9, false)] {
            for srgb in [None, Some(true), Some(false)] {
                let t = texture(w, h, mips, srgb);
                assert_eq!(read(&write(&t)).unwrap(), t, "{w}×{h} {srgb:?}");
            }
        }
    }

    #[test]
    fn rejects_what_is_not_bc1() {
        let b = write(&texture(8, 8, true, None));
        assert!(read(b"PNG!").unwrap_err().contains("not a DDS"));
        assert!(read(&b[..100]).unwrap_err().contains("ends inside its header"));
        let e = read(&b[..b.len() - 1]).unwrap_err();
        assert!(e.contains("truncated at byte") && e.contains(&format!("{}", b.len() - 1)), "{e}");
        let mut dxt5 = b.clone();
        dxt5[84..88].copy_from_slice(b"DXT5");
        assert!(read(&dxt5).unwrap_err().contains("DXT5"), "{}", read(&dxt5).unwrap_err());
        let mut too_many = b.clone();
        too_many[28] = 9;
        assert!(read(&too_many).unwrap_err().contains("mip levels"));
        let mut bc3 = write(&texture(8, 8, false, Some(true)));
        bc3[128] = 77; // BC3_UNORM
        assert!(read(&bc3).unwrap_err().contains("BC3"), "{}", read(&bc3).unwrap_err());
    }
}
