//! Small GPU utilities every part of the GPU crate uses: the stats record
//! of a resource, buffers written through the queue and read back, the engine's pool of the
//! buffers a request fills, and what a texture upload returns.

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
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: padded_size(contents.len() as u64),
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    write_padded(gpu, &buffer, contents);
    buffer
}

/// The buffers requests fill and draw with (meshes, instances, uniforms, timestamps), kept
/// from one request for the next: a service or a binding renders the same shapes again and
/// again, and a buffer made, filled through a staging buffer and destroyed every time costs
/// more than the frame's use of it (bevy and rend3 pool theirs for the same reason). A buffer
/// is found by its label, size and usage, and one request takes each kept buffer at most once.
/// The pool remembers what the queue last wrote into each: an unchanged upload writes nothing,
/// a changed one writes the whole buffer, so nothing of an earlier request is read. Kept
/// buffers that a request did not take are dropped when the pool holds over `MAX_KEPT` of
/// them or over `MAX_KEPT_BYTES`, so a sweep over sizes does not pile them up.
#[derive(Default)]
pub struct BufferPool {
    kept: Vec<PooledBuffer>,
}

struct PooledBuffer {
    label: String,
    usage: wgpu::BufferUsages,
    buffer: wgpu::Buffer,
    /// What the queue last wrote into it (empty for a buffer only the GPU writes).
    contents: Vec<u8>,
    /// Taken by the request in progress.
    taken: bool,
}

impl BufferPool {
    /// Buffers, and their bytes (on the GPU, and their contents kept to compare), kept beyond
    /// those the last request took.
    pub const MAX_KEPT: usize = 32;
    pub const MAX_KEPT_BYTES: u64 = 64 << 20;

    /// A new request: every kept buffer is free for it; over `MAX_KEPT` or `MAX_KEPT_BYTES`,
    /// those the last request did not take are dropped first.
    pub fn start_request(&mut self) {
        if self.kept.len() > Self::MAX_KEPT || self.bytes() > Self::MAX_KEPT_BYTES {
            self.kept.retain(|b| b.taken);
        }
        for b in &mut self.kept {
            b.taken = false;
        }
    }

    /// Buffers kept now.
    pub fn len(&self) -> usize {
        self.kept.len()
    }

    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    /// The bytes of the buffers kept now.
    pub fn bytes(&self) -> u64 {
        self.kept.iter().map(|b| b.buffer.size()).sum()
    }

    /// A buffer holding `contents` (as `buffer_with` makes it), and whether it was kept from
    /// an earlier request: a free kept one of this label, size and usage, written only where
    /// its contents differ, else a new one, kept from now on.
    pub fn with_contents(&mut self, gpu: &Gpu, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> (wgpu::Buffer, bool) {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        if let Some(b) = self.find(label, padded_size(contents.len() as u64), usage) {
            if b.contents != contents {
                write_padded(gpu, &b.buffer, contents);
                b.contents.clear();
                b.contents.extend_from_slice(contents);
            }
            return (b.buffer.clone(), true);
        }
        let buffer = buffer_with(gpu, label, contents, usage);
        self.keep(label, usage, buffer.clone(), contents.to_vec());
        (buffer, false)
    }

    /// A buffer of `size` bytes that only the GPU writes (a query resolve, a readback), and
    /// whether it was kept from an earlier request.
    pub fn blank(&mut self, gpu: &Gpu, label: &str, size: u64, usage: wgpu::BufferUsages) -> (wgpu::Buffer, bool) {
        if let Some(b) = self.find(label, size, usage) {
            return (b.buffer.clone(), true);
        }
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false });
        self.keep(label, usage, buffer.clone(), Vec::new());
        (buffer, false)
    }

    fn find(&mut self, label: &str, size: u64, usage: wgpu::BufferUsages) -> Option<&mut PooledBuffer> {
        let b = self.kept.iter_mut().find(|b| !b.taken && b.usage == usage && b.buffer.size() == size && b.label == label)?;
        b.taken = true;
        Some(b)
    }

    fn keep(&mut self, label: &str, usage: wgpu::BufferUsages, buffer: wgpu::Buffer, contents: Vec<u8>) {
        self.kept.push(PooledBuffer { label: label.to_owned(), usage, buffer, contents, taken: true });
    }
}

/// A buffer's size for `len` bytes of contents: whole copy units, at least one.
fn padded_size(len: u64) -> u64 {
    len.next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT).max(wgpu::COPY_BUFFER_ALIGNMENT)
}

/// `contents` written at the start of `buffer`, zero-padded to its size.
fn write_padded(gpu: &Gpu, buffer: &wgpu::Buffer, contents: &[u8]) {
    if contents.len() as u64 == buffer.size() {
        gpu.queue.write_buffer(buffer, 0, contents);
    } else {
        let mut padded = contents.to_vec();
        padded.resize(buffer.size() as usize, 0);
        gpu.queue.write_buffer(buffer, 0, &padded);
    }
}

/// The buffer's bytes, mapped after the GPU's work is done.
pub fn map_read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, Failure> {
    read_mapping(gpu, buffer, Mapping::request(buffer), <[u8]>::to_vec)
}

/// A buffer's mapping for reading, asked for once the submission that writes it is made:
/// the wait for that submission then maps it too, and reading it needs no wait of its own.
pub struct Mapping(std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>);

impl Mapping {
    pub fn request(buffer: &wgpu::Buffer) -> Mapping {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        Mapping(rx)
    }
}

/// `read` of the bytes of `buffer` once `mapping` (its own) is done, waiting for the GPU only
/// if no wait since the request has mapped it; the buffer is unmapped after.
pub fn read_mapping<T>(gpu: &Gpu, buffer: &wgpu::Buffer, mapping: Mapping, read: impl FnOnce(&[u8]) -> T) -> Result<T, Failure> {
    let answer = match mapping.0.try_recv() {
        Ok(answer) => Ok(answer),
        Err(_) => {
            gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
            mapping.0.recv()
        }
    };
    match answer {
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
    use super::*;
    use crate::test_support::test_gpu;

    #[test]
    fn the_budgets_row_alignment_is_wgpus() {
        assert_eq!(footprint_cpu::budget::COPY_ROW_ALIGNMENT, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    }

    /// The bytes `buffer` holds, copied into a readable buffer.
    fn contents(gpu: &Gpu, buffer: &wgpu::Buffer) -> Vec<u8> {
        let read = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: buffer.size(),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &read, 0, buffer.size());
        gpu.queue.submit([encoder.finish()]);
        map_read(gpu, &read).unwrap()
    }

    #[test]
    fn a_pooled_buffer_is_reused_holds_the_new_contents_and_the_pool_stays_bounded() {
        let Some(gpu) = test_gpu() else { return };
        let usage = wgpu::BufferUsages::COPY_SRC;
        let mut pool = BufferPool::default();
        pool.start_request();
        let (first, reused) = pool.with_contents(gpu, "a", &[1; 8], usage);
        assert!(!reused);
        // One request takes a kept buffer once: a second of the same shape is another.
        let (second, reused) = pool.with_contents(gpu, "a", &[2; 8], usage);
        assert!(!reused && second != first);
        pool.start_request();
        let (again, reused) = pool.with_contents(gpu, "a", &[1; 8], usage);
        assert!(reused && again == first);
        // Changed contents are written; an unchanged upload leaves them.
        let (again, _) = pool.with_contents(gpu, "a", &[3; 8], usage);
        assert_eq!(contents(gpu, &again), [3; 8]);
        pool.start_request();
        let (kept, _) = pool.with_contents(gpu, "a", &[1; 8], usage);
        let (kept2, _) = pool.with_contents(gpu, "a", &[3; 8], usage);
        assert_eq!((contents(gpu, &kept), contents(gpu, &kept2)), (vec![1; 8], vec![3; 8]));
        // Another size, label or usage is another buffer (padded to the copy unit as made).
        for (label, len, usage) in [("a", 12, usage), ("b", 8, usage), ("a", 8, usage | wgpu::BufferUsages::VERTEX)] {
            let (other, reused) = pool.with_contents(gpu, label, &vec![5; len], usage);
            assert!(!reused && other != first, "{label} {len} {usage:?}");
            assert_eq!(contents(gpu, &other), vec![5; len]);
        }
        let (odd, _) = pool.with_contents(gpu, "odd", &[7; 5], usage);
        assert_eq!(contents(gpu, &odd), [7, 7, 7, 7, 7, 0, 0, 0]);
        // A sweep over sizes keeps at most MAX_KEPT beyond what the request in progress took.
        for n in 1..=3 * BufferPool::MAX_KEPT {
            pool.start_request();
            pool.with_contents(gpu, "sweep", &vec![0; 4 * n], usage);
            pool.blank(gpu, "readback", 4 * n as u64, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
            assert!(pool.len() <= BufferPool::MAX_KEPT + 2, "{} kept after {n} sizes", pool.len());
        }
        let (blank, reused) = pool.blank(gpu, "readback", 4, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
        assert!(!reused && blank.size() == 4);
        // So do large buffers: at most MAX_KEPT_BYTES beyond the request in progress.
        let large = BufferPool::MAX_KEPT_BYTES * 3 / 8;
        for n in 1..=4 {
            pool.start_request();
            pool.blank(gpu, "large", large + 4 * n, wgpu::BufferUsages::COPY_DST);
            assert!(pool.bytes() <= BufferPool::MAX_KEPT_BYTES + large + 4 * n, "{} bytes kept after {n}", pool.bytes());
        }
    }
}
