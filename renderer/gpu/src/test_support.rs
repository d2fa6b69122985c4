//! What the crate's GPU unit tests share: one device, and a texture region read back.

use crate::device::Gpu;
use footprint_cpu::budget::COPY_ROW_ALIGNMENT;
use std::sync::OnceLock;

/// One device for every GPU test, or None (with a message) where no adapter exists. Under CI
/// (`CI` set, as `.ci/run` sets it) a missing adapter is a failure, not a skip: CI must never
/// pass these tests without running them.
pub fn test_gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
    GPU.get_or_init(|| {
        // As main.rs does: Mesa's window-system probe complains without it.
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
        }
        match Gpu::new(None) {
            Ok(g) => Some(g),
            Err(e) if std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false") => {
                panic!("CI is set and the GPU tests found no Vulkan adapter (lavapipe is enough): {e}")
            }
            Err(e) => {
                eprintln!("SKIPPED: the GPU tests need a Vulkan adapter (lavapipe is enough): {e}");
                None
            }
        }
    })
    .as_ref()
}

/// The texels of level `level` of `tex` from layer (or slice) `first`, `layers` of them, each
/// `texel_bytes` wide, read back with the copies' row padding removed (layers stacked).
pub fn read_texels(gpu: &Gpu, tex: &wgpu::Texture, level: u32, first: u32, layers: u32, texel_bytes: u32) -> (u32, u32, Vec<u8>) {
    let (w, h) = footprint_cpu::image::mips::level_size(tex.width(), tex.height(), level);
    let row = (texel_bytes * w).next_multiple_of(COPY_ROW_ALIGNMENT);
    let buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (row * h * layers) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: tex,
            mip_level: level,
            origin: wgpu::Origin3d { x: 0, y: 0, z: first },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(h) },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: layers },
    );
    gpu.queue.submit([enc.finish()]);
    let bytes = crate::util::map_read(gpu, &buf).unwrap();
    (w, h, bytes.chunks_exact(row as usize).flat_map(|r| &r[..(texel_bytes * w) as usize]).copied().collect())
}
