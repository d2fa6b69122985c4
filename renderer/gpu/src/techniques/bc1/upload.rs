//! Textures stored as BC1 blocks: the CPU mip chain (in linear light, with the texture's
//! kernel) encoded level by level and uploaded as `Bc1RgbaUnorm[Srgb]`. The GPU mip
//! generator writes 8-bit levels, so a compressed texture's chain is always made on the CPU.

use crate::device::Gpu;
use crate::util::{MipReport, Uploaded};
use footprint_cpu::bc1::dds::Bc1Dds;
use footprint_cpu::bc1::{self, BLOCK_BYTES};
use footprint_cpu::image::{self, Rgba8};
use footprint_scene::error::Failure;
use footprint_scene::{Bc1Mode, MipKernel};
use serde_json::json;
use std::time::Instant;

/// Create `img` as a BC1 texture, with its full mip chain when `mips` gives a kernel. The
/// record is the texture's stats entry plus `compression`, `bc1_mode`, `rgba8_bytes` (what
/// the same levels take as 8-bit RGBA) and `bytes_saved`; the report lists the CPU chain and
/// the encoding time. Level 0 must be whole blocks (`bc1::gpu_size_problem`, checked when
/// the scene is prepared).
pub fn upload_bc1(
    gpu: &Gpu,
    label: &str,
    img: &Rgba8,
    srgb: bool,
    mips: Option<MipKernel>,
    mode: Bc1Mode,
    tint: bool,
) -> Result<Uploaded, Failure> {
    if !gpu.has(wgpu::Features::TEXTURE_COMPRESSION_BC) {
        return Err(Failure::Device(format!("{} does not support BC texture compression", gpu.info.name)));
    }
    let t0 = Instant::now();
    let mut levels = match mips {
        Some(kernel) => image::mips::mip_chain(img, srgb, kernel),
        None => vec![img.clone()],
    };
    if tint {
        image::mips::tint_levels(&mut levels, srgb);
    }
    let chain_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let t1 = Instant::now();
    let blocks = bc1::encode_levels(&levels, mode, bc1::default_threads());
    let encode_ms = t1.elapsed().as_secs_f64() * 1000.0;
    // The GPU decodes a block first and the sRGB encoding after, so the blocks are fitted to
    // the sRGB-encoded texels.
    let desc = wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: img.width, height: img.height, depth_or_array_layers: 1 },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: if srgb { wgpu::TextureFormat::Bc1RgbaUnormSrgb } else { wgpu::TextureFormat::Bc1RgbaUnorm },
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    };
    let tex = gpu.device.create_texture(&desc);
    for (level, (l, bytes)) in levels.iter().zip(&blocks).enumerate() {
        // Copies of a block-compressed level are whole blocks, so a 2×2 level copies 4×4.
        let (bw, bh) = bc1::block_counts(l.width, l.height);
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &tex,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytes,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(bw * BLOCK_BYTES as u32), rows_per_image: Some(bh) },
            wgpu::Extent3d { width: bw * 4, height: bh * 4, depth_or_array_layers: 1 },
        );
    }
    let mut record = crate::util::texture_record(label, "material texture", &desc);
    let bytes = record["bytes"].as_u64().unwrap_or(0);
    let rgba8_bytes: u64 = levels.iter().map(|l| l.texels.len() as u64).sum();
    record["compression"] = json!("bc1");
    record["bc1_mode"] = json!(mode);
    record["rgba8_bytes"] = json!(rgba8_bytes);
    record["bytes_saved"] = json!(rgba8_bytes.saturating_sub(bytes));
    if let Some(kernel) = mips {
        record["mip_kernel"] = json!(kernel);
        record["mip_generation"] = json!("cpu");
    }
    let report = mips.map(|kernel| MipReport {
        pass: None,
        generation: json!({
            "method": "cpu", "kernel": kernel, "levels": levels.len(), "wall_ms": chain_ms,
            "bc1_encode_ms": encode_ms, "fallback": "a BC1 texture's levels are encoded on the CPU",
        }),
    });
    Ok(Uploaded { texture: tex, record, report })
}

/// Create a BC1 texture from a DDS file's blocks, sampled as they are (no re-encoding). With
/// `mips`, the file's chain is used when it is whole; a file with fewer levels keeps its level
/// 0 and gets levels 1.. from the CPU chain of `decoded` (its level 0 decoded), encoded with
/// the fast encoder, and the record says how many levels came from the file. On a device
/// without BC compression every level is decoded with footprint's decoder (bit-exact to the
/// specification) and stored as RGBA8, and the record says so.
pub fn upload_dds(
    gpu: &Gpu,
    label: &str,
    file: &Bc1Dds,
    decoded: &Rgba8,
    srgb: bool,
    mips: Option<MipKernel>,
) -> Result<Uploaded, Failure> {
    let t0 = Instant::now();
    let full = image::mips::mip_level_count(file.width, file.height) as usize;
    let (blocks, made): (Vec<Vec<u8>>, usize) = match mips {
        None => (vec![file.levels[0].clone()], 0),
        Some(_) if file.levels.len() == full => (file.levels.clone(), 0),
        Some(kernel) => {
            let chain = image::mips::mip_chain(decoded, srgb, kernel);
            let mut blocks = bc1::encode_levels(&chain[1..], Bc1Mode::Fast, bc1::default_threads());
            blocks.insert(0, file.levels[0].clone());
            (blocks, full - 1)
        }
    };
    let made_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let compressed = gpu.has(wgpu::Features::TEXTURE_COMPRESSION_BC);
    let format = match (compressed, srgb) {
        (true, true) => wgpu::TextureFormat::Bc1RgbaUnormSrgb,
        (true, false) => wgpu::TextureFormat::Bc1RgbaUnorm,
        (false, true) => wgpu::TextureFormat::Rgba8UnormSrgb,
        (false, false) => wgpu::TextureFormat::Rgba8Unorm,
    };
    let desc = wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: file.width, height: file.height, depth_or_array_layers: 1 },
        mip_level_count: blocks.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    };
    let tex = gpu.device.create_texture(&desc);
    for (level, bytes) in blocks.iter().enumerate() {
        let (w, h) = image::mips::level_size(file.width, file.height, level as u32);
        let at = wgpu::TexelCopyTextureInfo {
            texture: &tex,
            mip_level: level as u32,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        };
        if compressed {
            let (bw, bh) = bc1::block_counts(w, h);
            gpu.queue.write_texture(
                at,
                bytes,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(bw * BLOCK_BYTES as u32), rows_per_image: Some(bh) },
                wgpu::Extent3d { width: bw * 4, height: bh * 4, depth_or_array_layers: 1 },
            );
        } else {
            let rgba = bc1::decode_image(w, h, bytes).map_err(Failure::Device)?;
            gpu.queue.write_texture(
                at,
                &rgba.texels,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        }
    }
    let mut record = crate::util::texture_record(label, "material texture", &desc);
    record["source"] = json!("dds");
    record["compression"] = json!("bc1");
    record["levels_from_file"] = json!(blocks.len() - made);
    if !compressed {
        record["bc1_decoded_on_cpu"] = json!(format!("{} has no TEXTURE_COMPRESSION_BC", gpu.info.name));
    }
    let report = mips.map(|kernel| MipReport {
        pass: None,
        generation: if made > 0 {
            json!({"method": "cpu", "kernel": kernel, "levels": blocks.len(), "wall_ms": made_ms, "bc1_mode": Bc1Mode::Fast,
                   "fallback": format!("the DDS file has {} of {full} levels: levels 1.. made on the CPU and encoded", file.levels.len())})
        } else {
            json!({"method": "file", "levels": blocks.len(), "wall_ms": made_ms})
        },
    });
    if let Some(kernel) = mips.filter(|_| made > 0) {
        record["mip_kernel"] = json!(kernel);
        record["mip_generation"] = json!("cpu");
    }
    Ok(Uploaded { texture: tex, record, report })
}
