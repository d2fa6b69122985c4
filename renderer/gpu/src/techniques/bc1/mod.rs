//! The GPU's own BC1 decode, for comparing it with the specification's: upload the blocks as
//! a `Bc1RgbaUnorm` texture (no sRGB decode, so the values are the block's own) and read
//! every texel back with `textureLoad` in a compute pass.

pub mod upload;

use crate::device::Gpu;
use footprint_cpu::bc1::{block_counts, BLOCK_BYTES};
use footprint_cpu::image::Rgba8;
use footprint_scene::error::Failure;
use wgpu::util::DeviceExt;

/// The compute shader, compiled into the binary.
pub const DECODE_WGSL: &str = include_str!("../../../../../wgsl/bc1/bc1_decode.wgsl");

/// Decode a w×h BC1 level (its blocks, row-major) on the GPU to RGBA8.
pub fn decode(gpu: &Gpu, w: u32, h: u32, blocks: &[u8]) -> Result<Rgba8, Failure> {
    if !gpu.has(wgpu::Features::TEXTURE_COMPRESSION_BC) {
        return Err(Failure::Device(format!("{} does not support BC texture compression", gpu.info.name)));
    }
    let device = &gpu.device;
    let (bw, bh) = block_counts(w, h);
    // A BC texture is a whole number of blocks; the texels beyond w×h are never read back.
    let size = wgpu::Extent3d { width: bw * 4, height: bh * 4, depth_or_array_layers: 1 };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("bc1 blocks"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Bc1RgbaUnorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        &blocks[..bw as usize * bh as usize * BLOCK_BYTES],
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(bw * BLOCK_BYTES as u32), rows_per_image: Some(bh) },
        size,
    );
    let bytes = w as u64 * h as u64 * 4;
    let storage = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("decoded"),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: bytes,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("size"),
        contents: bytemuck::cast_slice(&[w, h]),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("bc1_decode.wgsl"),
        source: wgpu::ShaderSource::Wgsl(DECODE_WGSL.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("bc1 decode"),
        layout: None,
        module: &module,
        entry_point: Some("decode"),
        compilation_options: Default::default(),
        cache: None,
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bc1 decode"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
            wgpu::BindGroupEntry { binding: 1, resource: storage.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: uniform.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bc1 decode") });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("bc1 decode"), timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(w.div_ceil(8), h.div_ceil(8), 1);
    }
    encoder.copy_buffer_to_buffer(&storage, 0, &readback, 0, bytes);
    gpu.queue.submit([encoder.finish()]);
    let texels = crate::util::map_read(gpu, &readback)?;
    gpu.take_errors()?;
    Ok(Rgba8 { width: w, height: h, texels })
}
