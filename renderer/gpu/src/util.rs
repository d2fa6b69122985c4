//! Small GPU utilities every part of the GPU crate uses: the stats record
//! of a resource, buffers written through the queue and read back, and what a texture upload
//! returns.

use crate::device::Gpu;
use footprint_scene::error::Failure;
use serde_json::json;

/// One GPU resource as the stats list it.
pub fn texture_record(label: &str, role: &str, desc: &wgpu::TextureDescriptor) -> serde_json::Value {
    let bytes: u64 = (0..desc.mip_level_count)
        .map(|l| desc.size.mip_level_size(l, desc.dimension).physical_size(desc.format))
        .map(|s| {
            let (bw, bh) = desc.format.block_dimensions();
            let block = desc.format.block_copy_size(None).unwrap_or(4) as u64;
            (s.width / bw) as u64 * (s.height / bh) as u64 * s.depth_or_array_layers as u64 * block * desc.sample_count as u64
        })
        .sum();
    json!({
        "kind": "texture", "role": role, "label": label, "format": format!("{:?}", desc.format).to_lowercase(),
        "width": desc.size.width, "height": desc.size.height, "mip_levels": desc.mip_level_count,
        "sample_count": desc.sample_count, "bytes": bytes,
    })
}

pub fn buffer_record(label: &str, bytes: u64) -> serde_json::Value {
    json!({"kind": "buffer", "label": label, "bytes": bytes})
}

/// A buffer holding `contents`, written through the queue. (wgpu's `create_buffer_init` maps
/// the buffer and panics when the buffer is invalid — as every buffer is on a lost device —
/// where this records a device error instead.)
pub fn buffer_with(gpu: &Gpu, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let size = (contents.len() as u64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT).max(wgpu::COPY_BUFFER_ALIGNMENT);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    if contents.len() as u64 == size {
        gpu.queue.write_buffer(&buffer, 0, contents);
    } else {
        let mut padded = contents.to_vec();
        padded.resize(size as usize, 0);
        gpu.queue.write_buffer(&buffer, 0, &padded);
    }
    buffer
}

pub fn map_read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, Failure> {
    map_read_with(gpu, buffer, <[u8]>::to_vec)
}

/// `read` of the buffer's bytes, mapped after the GPU's work is done (no copy of them first).
pub fn map_read_with<T>(gpu: &Gpu, buffer: &wgpu::Buffer, read: impl FnOnce(&[u8]) -> T) -> Result<T, Failure> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
    match rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(Failure::Device(format!("mapping a buffer: {e}"))),
        Err(_) => return Err(Failure::Device("mapping a buffer: no answer".into())),
    }
    let value = read(&buffer.get_mapped_range(..).map_err(|e| Failure::Device(format!("mapping a buffer: {e:?}")))?);
    buffer.unmap();
    Ok(value)
}

/// What one upload did about mips, for the stats: a `mipgen` pass (GPU generation) with the
/// transient resources it used, and the generation's method and wall time.
pub struct MipReport {
    pub pass: Option<serde_json::Value>,
    pub generation: serde_json::Value,
}

/// A texture uploaded with its mip chain when `mips` says how to make one.
pub struct Uploaded {
    pub texture: wgpu::Texture,
    pub record: serde_json::Value,
    pub report: Option<MipReport>,
}

/// A cached texture: the view a bind group reads, the texture it keeps alive and its record.
pub struct CachedTexture {
    pub _texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub record: serde_json::Value,
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_budgets_row_alignment_is_wgpus() {
        assert_eq!(footprint_cpu::budget::COPY_ROW_ALIGNMENT, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    }
}
