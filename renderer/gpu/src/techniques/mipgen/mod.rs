//! Mip chains made on the GPU: `wgsl/mipgen/mipgen.wgsl`'s compute passes, recorded and submitted at
//! upload, with the CPU reference (`image::mips::mip_chain`) as the other choice.
//!
//! One dispatch per level: level n+1 from the float values of level n (see the shader's
//! header for the precision argument). The weight tables are `image::mips::mip_weights`, built
//! here once per axis and level and uploaded, so the shader and the CPU reference apply the
//! same numbers. The 8-bit levels are written as packed texels into one buffer and copied into
//! the texture after the pass. Transient resources (tables, float levels, packed texels,
//! timestamp queries) live only for the upload; the `mipgen` pass lists them with their bytes.

use crate::bind_layout::{entry, storage, texture, uniform};
use crate::device::Gpu;
use crate::util::{MipReport, Uploaded};
use footprint_cpu::budget::{float_level_bytes, packed_level_bytes, COPY_ROW_ALIGNMENT};
use footprint_cpu::image::format::LinearImage;
use footprint_cpu::image::mips::level_size;
use footprint_cpu::image::{self, Rgba8};
use footprint_scene::error::Failure;
use footprint_scene::{MipGeneration, MipKernel};
use serde_json::json;
use std::time::Instant;

/// The WGSL of mip generation, compiled into the binary.
pub const MIPGEN_WGSL: &str = include_str!("../../../../../wgsl/mipgen/mipgen.wgsl");
/// The shader's tile side and the input rows or columns one tile may reach (`TILE`, `SPAN`).
const TILE: u32 = 8;
const SPAN: u32 = 28;

/// `Level` in the shader: one level's sizes and where its tables and texels are.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LevelUniform {
    src_size: [u32; 2],
    dst_size: [u32; 2],
    taps_x: u32,
    taps_y: u32,
    out_offset: u32,
    out_row: u32,
    from_texture: u32,
    srgb: u32,
    format: u32,
    _pad: u32,
}

/// How the chain's texture stores texels: the shader's `FORMAT_*`, the words a texel takes in
/// `packed`, and the view level 0 is read through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PackedFormat {
    /// rgba8unorm or rgba8unorm-srgb (read through an rgba8unorm view, decoded by `lut`).
    Rgba8,
    Rgba16Unorm,
    Rgba16Float,
    Rgba32Float,
}

impl PackedFormat {
    /// The packing of a texture format, or None where the shader cannot make its levels.
    pub fn of(format: wgpu::TextureFormat) -> Option<PackedFormat> {
        match format {
            wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => Some(PackedFormat::Rgba8),
            wgpu::TextureFormat::Rgba16Unorm => Some(PackedFormat::Rgba16Unorm),
            wgpu::TextureFormat::Rgba16Float => Some(PackedFormat::Rgba16Float),
            wgpu::TextureFormat::Rgba32Float => Some(PackedFormat::Rgba32Float),
            _ => None,
        }
    }

    fn code(self) -> u32 {
        match self {
            PackedFormat::Rgba8 => 0,
            PackedFormat::Rgba16Unorm => 1,
            PackedFormat::Rgba16Float => 2,
            PackedFormat::Rgba32Float => 3,
        }
    }

    /// Bytes of one texel in `packed` (and in the texture).
    pub fn texel_bytes(self) -> u32 {
        match self {
            PackedFormat::Rgba8 => 4,
            PackedFormat::Rgba16Unorm | PackedFormat::Rgba16Float => 8,
            PackedFormat::Rgba32Float => 16,
        }
    }
}

/// The shader's `lut`: the sRGB decode of every 8-bit value, every value / 255, and the 255
/// sRGB encode thresholds srgb_to_linear((k + ½) / 255) — all from `texture`'s functions.
pub fn lut() -> Vec<f32> {
    let decode = (0..256).map(|k| image::srgb_to_linear(k as f32 / 255.0));
    let linear = (0..256).map(|k| k as f32 / 255.0);
    let thresholds = (0..255).map(|k| image::srgb_to_linear((k as f32 + 0.5) / 255.0));
    decode.chain(linear).chain(thresholds).collect()
}

/// Append one axis's taps to the shader's table: per output [first, count, weights offset],
/// then the weights as f32 bits. Returns the table's offset.
fn push_table(taps: &[image::mips::Taps], out: &mut Vec<u32>) -> u32 {
    let base = out.len() as u32;
    let mut weights = base + 3 * taps.len() as u32;
    for t in taps {
        out.extend([t[0].0, t.len() as u32, weights]);
        weights += t.len() as u32;
    }
    for t in taps {
        debug_assert!(t.windows(2).all(|p| p[1].0 == p[0].0 + 1), "taps must be contiguous");
        out.extend(t.iter().map(|&(_, w)| w.to_bits()));
    }
    base
}

/// The most input texels a tile of 8 outputs reaches along one axis with these taps.
fn max_tile_span(taps: &[image::mips::Taps]) -> u32 {
    taps.chunks(TILE as usize).map(|c| c.last().map_or(0, |l| l.last().unwrap().0 + 1) - c[0][0].0).max().unwrap_or(0)
}

/// The largest storage binding a chain needs: the float level 1 or the packed levels (rows
/// padded to 256 bytes for the copies).
fn largest_binding(w: u32, h: u32, texel_bytes: u32) -> (&'static str, u64) {
    let (a, _) = float_level_bytes(w, h);
    let packed = packed_level_bytes(w, h, texel_bytes);
    if a >= packed {
        ("float level 1", a)
    } else {
        ("packed texels", packed)
    }
}

/// The compute pipelines and what every generation shares; made on first use.
pub struct MipGen {
    layout: wgpu::BindGroupLayout,
    /// One invocation per output texel with all its taps: box (at most 3×3 taps).
    direct: wgpu::ComputePipeline,
    /// Input texels staged once per 8×8 tile in workgroup memory: Lanczos-3 (12×12 taps).
    tiled: wgpu::ComputePipeline,
    lut: wgpu::Buffer,
}

impl MipGen {
    pub fn new(gpu: &Gpu) -> MipGen {
        let device = &gpu.device;
        let compute = |binding, ty| entry(binding, wgpu::ShaderStages::COMPUTE, ty);
        let storage_entry = |binding, read_only| compute(binding, storage(read_only, None));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mipgen"),
            entries: &[
                compute(0, uniform(false, std::mem::size_of::<LevelUniform>())),
                compute(1, texture(wgpu::TextureViewDimension::D2, false)),
                storage_entry(2, true),
                storage_entry(3, false),
                storage_entry(4, true),
                storage_entry(5, true),
                storage_entry(6, false),
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mipgen.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MIPGEN_WGSL.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mipgen"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry_point| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry_point),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry_point),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &[], zero_initialize_workgroup_memory: false },
                cache: None,
            })
        };
        let (direct, tiled) = (pipeline("downsample_direct"), pipeline("downsample_tiled"));
        // Written through the queue: create_buffer_init panics on a lost device.
        let lut = crate::util::buffer_with(gpu, "mipgen lut", bytemuck::cast_slice(&lut()), wgpu::BufferUsages::STORAGE);
        MipGen { layout, direct, tiled, lut }
    }

    /// Why the GPU cannot make this chain, if it cannot: its float level 1 or its packed
    /// texels would not fit one storage binding (lavapipe binds 128 MiB: about 5800² texels).
    pub fn unsupported(device: &wgpu::Device, w: u32, h: u32, format: PackedFormat) -> Option<String> {
        let limits = device.limits();
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let (what, bytes) = largest_binding(w, h, format.texel_bytes());
        (bytes > max).then(|| format!("its {what} ({bytes} bytes) would exceed the device's storage binding limit ({max} bytes)"))
    }

    /// How a chain of `levels` levels of a `w`×`h` texture in `format` is made: `asked`, or the
    /// CPU where the GPU cannot make it, with why (for the stats).
    pub fn method_for(
        device: &wgpu::Device,
        (w, h): (u32, u32),
        format: PackedFormat,
        levels: u32,
        asked: Option<MipGeneration>,
    ) -> (Option<MipGeneration>, Option<String>) {
        if levels > 1 && asked == Some(MipGeneration::Gpu) {
            if let Some(why) = Self::unsupported(device, w, h, format) {
                return (Some(MipGeneration::Cpu), Some(why));
            }
        }
        (asked, None)
    }

    /// Make levels 1.. of `texture` (whose level 0 holds `w`×`h` texels) with `kernel`,
    /// filtering in linear light when `srgb` (8-bit texels; the others are linear already).
    /// Waits for the GPU.
    pub fn generate(
        &self,
        gpu: &Gpu,
        texture: &wgpu::Texture,
        w: u32,
        h: u32,
        srgb: bool,
        kernel: MipKernel,
    ) -> Result<MipReport, Failure> {
        self.generate_layer(gpu, texture, 0, (w, h), srgb, kernel)
    }

    /// `generate` for array layer `layer` of `texture` alone (a cube map's face).
    pub fn generate_layer(
        &self,
        gpu: &Gpu,
        texture: &wgpu::Texture,
        layer: u32,
        (w, h): (u32, u32),
        srgb: bool,
        kernel: MipKernel,
    ) -> Result<MipReport, Failure> {
        let t0 = Instant::now();
        let device = &gpu.device;
        let levels = image::mips::mip_level_count(w, h);
        assert!(levels > 1 && texture.mip_level_count() == levels);
        let format = PackedFormat::of(texture.format()).expect("a format mip generation packs");

        let LevelPlan { table, uniforms, stride, copies, packed_words } = LevelPlan::of(device, w, h, srgb, kernel, format);

        let (a_bytes, b_bytes) = float_level_bytes(w, h);
        let storage = wgpu::BufferUsages::STORAGE;
        let tables = crate::util::buffer_with(gpu, "mipgen taps", bytemuck::cast_slice(&table), storage);
        let uniform = crate::util::buffer_with(gpu, "mipgen levels", &uniforms, wgpu::BufferUsages::UNIFORM);
        let float_a = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mipgen float A"),
            size: a_bytes,
            usage: storage,
            mapped_at_creation: false,
        });
        let float_b = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mipgen float B"),
            size: b_bytes,
            usage: storage,
            mapped_at_creation: false,
        });
        let packed = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mipgen texels"),
            size: packed_words as u64 * 4,
            usage: storage | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut resources = vec![
            json!({"kind": "buffer", "label": "mipgen taps", "bytes": table.len() * 4}),
            json!({"kind": "buffer", "label": "mipgen levels", "bytes": uniforms.len()}),
            json!({"kind": "buffer", "label": "mipgen float A", "bytes": a_bytes}),
            json!({"kind": "buffer", "label": "mipgen float B", "bytes": b_bytes}),
            json!({"kind": "buffer", "label": "mipgen texels", "bytes": packed_words as u64 * 4}),
        ];
        // Level 0's raw bytes: an rgba8unorm view of an 8-bit texture (the texture lists it
        // among its view formats); other formats are read as they are.
        let base = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("mipgen level 0"),
            format: Some(if format == PackedFormat::Rgba8 { wgpu::TextureFormat::Rgba8Unorm } else { texture.format() }),
            dimension: Some(wgpu::TextureViewDimension::D2),
            base_mip_level: 0,
            mip_level_count: Some(1),
            base_array_layer: layer,
            array_layer_count: Some(1),
            ..Default::default()
        });
        let groups = self.level_groups(device, levels, stride, [&uniform, &float_a, &float_b, &tables, &packed], &base);

        let queries = gpu.timestamps.then(|| {
            resources.push(json!({"kind": "query_set", "label": "mipgen timestamps", "bytes": 0}));
            resources.push(json!({"kind": "buffer", "label": "mipgen timestamp resolve", "bytes": 16}));
            resources.push(json!({"kind": "buffer", "label": "mipgen timestamp readback", "bytes": 16}));
            (
                device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("mipgen timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2,
                }),
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: None,
                    size: 16,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: None,
                    size: 16,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                }),
            )
        });

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("mipgen") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("mipgen"),
                timestamp_writes: queries.as_ref().map(|(q, _, _)| wgpu::ComputePassTimestampWrites {
                    query_set: q,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
            });
            // Measured on lavapipe, 1024² sRGB, wall ms of the chain (direct / tiled): box
            // 90-104 / 131-181, Lanczos-3 1176-1515 / 331-380. Workgroup barriers cost more
            // than they save for box's 2×2 taps; Lanczos-3 would fetch each texel 36 times.
            pass.set_pipeline(match kernel {
                MipKernel::Box => &self.direct,
                MipKernel::Lanczos3 => &self.tiled,
            });
            for (level, group) in (1..levels).zip(&groups) {
                let (dw, dh) = level_size(w, h, level);
                pass.set_bind_group(0, group, &[]);
                pass.dispatch_workgroups(dw.div_ceil(TILE), dh.div_ceil(TILE), 1);
            }
        }
        for &(level, offset, row_bytes, dw, dh) in &copies {
            encoder.copy_buffer_to_texture(
                wgpu::TexelCopyBufferInfo {
                    buffer: &packed,
                    layout: wgpu::TexelCopyBufferLayout { offset, bytes_per_row: Some(row_bytes), rows_per_image: Some(dh) },
                },
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: level,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d { width: dw, height: dh, depth_or_array_layers: 1 },
            );
        }
        if let Some((q, resolve, read)) = &queries {
            encoder.resolve_query_set(q, 0..2, resolve, 0);
            encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
        }
        gpu.queue.submit([encoder.finish()]);
        let gpu_time_ms = gpu_time(gpu, queries.as_ref().map(|(_, _, read)| read))?;
        gpu.take_errors()?;
        let wall_ms = t0.elapsed().as_secs_f64() * 1000.0;
        Ok(MipReport {
            pass: Some(json!({
                "name": "mipgen", "kind": "compute", "gpu_time_ms": gpu_time_ms,
                "kernel": kernel, "entry_point": match kernel { MipKernel::Box => "downsample_direct", MipKernel::Lanczos3 => "downsample_tiled" },
                "levels": levels, "dispatches": levels - 1,
                // The level copies from `mipgen texels` follow the pass and are not in its time.
                "copies": levels - 1,
                "transient_bytes": resources.iter().filter_map(|r| r["bytes"].as_u64()).sum::<u64>(),
                "transient_resources": resources,
            })),
            generation: json!({"method": "gpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms, "gpu_time_ms": gpu_time_ms}),
        })
    }

    /// One bind group per level 1..: its uniform slice, level 0, the float level it reads and
    /// the one it writes, the tap tables, the kernel's lookup table and the packed texels.
    fn level_groups(
        &self,
        device: &wgpu::Device,
        levels: u32,
        stride: usize,
        [uniform, float_a, float_b, tables, packed]: [&wgpu::Buffer; 5],
        base: &wgpu::TextureView,
    ) -> Vec<wgpu::BindGroup> {
        (1..levels)
            .map(|level| {
                // Odd levels are written to A, even ones to B; each reads the other.
                let (src, dst) = if level % 2 == 1 { (float_b, float_a) } else { (float_a, float_b) };
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("mipgen level"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: uniform,
                                offset: (level - 1) as u64 * stride as u64,
                                size: wgpu::BufferSize::new(std::mem::size_of::<LevelUniform>() as u64),
                            }),
                        },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(base) },
                        wgpu::BindGroupEntry { binding: 2, resource: src.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 3, resource: dst.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 4, resource: tables.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 5, resource: self.lut.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 6, resource: packed.as_entire_binding() },
                    ],
                })
            })
            .collect()
    }
}

/// The tap tables, level uniforms and packed-texel layout of one chain, level by level.
struct LevelPlan {
    /// Every distinct tap table, concatenated.
    table: Vec<u32>,
    /// One `LevelUniform` per level 1.., `stride` bytes apart (the dynamic-offset alignment).
    uniforms: Vec<u8>,
    stride: usize,
    /// Per level: (level, byte offset in the packed buffer, bytes per row, width, height).
    copies: Vec<(u32, u64, u32, u32, u32)>,
    packed_words: u32,
}

impl LevelPlan {
    fn of(device: &wgpu::Device, w: u32, h: u32, srgb: bool, kernel: MipKernel, format: PackedFormat) -> LevelPlan {
        let levels = image::mips::mip_level_count(w, h);
        let stride = (std::mem::size_of::<LevelUniform>() as u64)
            .next_multiple_of(device.limits().min_uniform_buffer_offset_alignment as u64) as usize;
        let mut table = Vec::new();
        let mut uniforms = vec![0u8; stride * (levels - 1) as usize];
        let mut copies = Vec::new();
        let mut packed_words = 0u32;
        let mut tables_made: Vec<((u32, bool), u32)> = Vec::new();
        for level in 1..levels {
            let (sw, sh) = level_size(w, h, level - 1);
            let (dw, dh) = level_size(w, h, level);
            let mut table_for = |n: u32, vertical: bool, table: &mut Vec<u32>| {
                if let Some(&(_, at)) = tables_made.iter().find(|(k, _)| *k == (n, vertical)) {
                    return at;
                }
                let taps = image::mips::mip_weights(kernel, n);
                // The shader's workgroup memory holds SPAN rows and columns per tile.
                assert!(max_tile_span(&taps) <= SPAN, "{kernel:?} taps for a side of {n} reach more than {SPAN} texels per tile");
                let at = push_table(&taps, table);
                tables_made.push(((n, vertical), at));
                at
            };
            let taps_x = table_for(sw, false, &mut table);
            let taps_y = table_for(sh, true, &mut table);
            let row_bytes = (format.texel_bytes() * dw).next_multiple_of(COPY_ROW_ALIGNMENT);
            let u = LevelUniform {
                src_size: [sw, sh],
                dst_size: [dw, dh],
                taps_x,
                taps_y,
                out_offset: packed_words,
                out_row: row_bytes / 4,
                from_texture: (level == 1) as u32,
                srgb: srgb as u32,
                format: format.code(),
                _pad: 0,
            };
            uniforms[(level - 1) as usize * stride..][..std::mem::size_of::<LevelUniform>()].copy_from_slice(bytemuck::bytes_of(&u));
            copies.push((level, packed_words as u64 * 4, row_bytes, dw, dh));
            packed_words += row_bytes / 4 * dh;
        }
        LevelPlan { table, uniforms, stride, copies, packed_words }
    }
}

/// The GPU time of the pass from its two timestamps, read back (which waits for the
/// submission); without timestamps, only the wait.
fn gpu_time(gpu: &Gpu, readback: Option<&wgpu::Buffer>) -> Result<Option<f64>, Failure> {
    match readback {
        Some(read) => {
            let bytes = crate::util::map_read(gpu, read)?;
            let t: &[u64] = bytemuck::cast_slice(&bytes);
            Ok(Some(t[1].saturating_sub(t[0]) as f64 * gpu.queue.get_timestamp_period() as f64 / 1e6))
        }
        None => {
            gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
            Ok(None)
        }
    }
}

/// Create `img` as a texture (rgba8unorm-srgb when `srgb`, else rgba8unorm) and, with `mips`,
/// make its full chain with the chosen kernel, on the GPU (`mipgen`, made on first use) or
/// with the CPU reference. A chain the GPU cannot hold is made on the CPU, and the report
/// says why. With `tint` (`mip_tint`) the chain is the CPU's and every level is tinted.
pub fn upload(
    gpu: &Gpu,
    mipgen: &mut Option<MipGen>,
    label: &str,
    img: &Rgba8,
    srgb: bool,
    mips: Option<(MipKernel, MipGeneration)>,
    tint: bool,
) -> Result<Uploaded, Failure> {
    let device = &gpu.device;
    let levels = if mips.is_some() { image::mips::mip_level_count(img.width, img.height) } else { 1 };
    let asked = mips.map(|(_, g)| if tint { MipGeneration::Cpu } else { g });
    let (method, fallback) = MipGen::method_for(device, (img.width, img.height), PackedFormat::Rgba8, levels, asked);
    let gpu_made = levels > 1 && method == Some(MipGeneration::Gpu);
    let format = if srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
    let desc = wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: img.width, height: img.height, depth_or_array_layers: 1 },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        // COPY_SRC: levels can be read back (the tests compare every level with the CPU's).
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
        // The shader reads level 0's raw bytes through an rgba8unorm view.
        view_formats: if gpu_made && srgb { &[wgpu::TextureFormat::Rgba8Unorm] } else { &[] },
    };
    let tex = device.create_texture(&desc);
    let write = |level: u32, l: &Rgba8| {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: level, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            &l.texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * l.width), rows_per_image: Some(l.height) },
            wgpu::Extent3d { width: l.width, height: l.height, depth_or_array_layers: 1 },
        );
    };
    let tinted = |mut chain: Vec<Rgba8>| {
        if tint {
            image::mips::tint_levels(&mut chain, srgb);
        }
        chain
    };
    if levels == 1 {
        write(0, &tinted(vec![img.clone()])[0]);
    } else if !tint {
        write(0, img);
    }
    let mut report = None;
    if let (true, Some((kernel, _))) = (levels > 1, mips) {
        if gpu_made {
            report = Some(mipgen.get_or_insert_with(|| MipGen::new(gpu)).generate(gpu, &tex, img.width, img.height, srgb, kernel)?);
        } else {
            let t0 = Instant::now();
            let chain = tinted(image::mips::mip_chain(img, srgb, kernel));
            if tint {
                write(0, &chain[0]);
            }
            let wall_ms = t0.elapsed().as_secs_f64() * 1000.0;
            for (level, l) in chain.iter().enumerate().skip(1) {
                write(level as u32, l);
            }
            report = Some(MipReport {
                pass: None,
                generation: if tint {
                    json!({"method": "cpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms, "fallback": fallback, "mip_tint": true})
                } else {
                    json!({"method": "cpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms, "fallback": fallback})
                },
            });
        }
    }
    let mut record = crate::util::texture_record(label, "material texture", &desc);
    if let (true, Some((kernel, _))) = (levels > 1, mips) {
        record["mip_kernel"] = json!(kernel);
        record["mip_generation"] = json!(method);
    }
    Ok(Uploaded { texture: tex, record, report })
}

/// Create texels beyond 8 bits (16-bit or float, linear light) as a texture in the format the
/// device stores them in (`Gpu::stored_format`) and, with `mips`, make its full chain in linear
/// float with the chosen kernel, on the GPU or with the CPU reference
/// (`image::format::linear_mip_chain`), as `upload` does for 8-bit texels.
pub fn upload_linear(
    gpu: &Gpu,
    mipgen: &mut Option<MipGen>,
    label: &str,
    img: &LinearImage,
    mips: Option<(MipKernel, MipGeneration)>,
) -> Result<Uploaded, Failure> {
    let device = &gpu.device;
    let (stored, format_fallback) = gpu.stored_format(img.format);
    let format = crate::to_wgpu::texel_format(stored);
    let packing = PackedFormat::of(format).expect("16-bit and float formats are packed by mipgen");
    let levels = if mips.is_some() { image::mips::mip_level_count(img.width, img.height) } else { 1 };
    let (method, fallback) = MipGen::method_for(device, (img.width, img.height), packing, levels, mips.map(|(_, g)| g));
    let desc = wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: img.width, height: img.height, depth_or_array_layers: 1 },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    };
    let tex = device.create_texture(&desc);
    let write = |level: u32, w: u32, h: u32, px: &[[f32; 4]]| {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: level, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            &stored.encode(px),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(packing.texel_bytes() * w), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    };
    write(0, img.width, img.height, &img.px);
    let mut report = None;
    if let (true, Some((kernel, _))) = (levels > 1, mips) {
        if method == Some(MipGeneration::Gpu) {
            report = Some(mipgen.get_or_insert_with(|| MipGen::new(gpu)).generate(gpu, &tex, img.width, img.height, false, kernel)?);
        } else {
            let t0 = Instant::now();
            let chain = image::format::linear_mip_chain(img, stored, kernel);
            let wall_ms = t0.elapsed().as_secs_f64() * 1000.0;
            for (level, px) in chain.iter().enumerate().skip(1) {
                let (w, h) = level_size(img.width, img.height, level as u32);
                write(level as u32, w, h, px);
            }
            report = Some(MipReport {
                pass: None,
                generation: json!({"method": "cpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms, "fallback": fallback}),
            });
        }
    }
    let mut record = crate::util::texture_record(label, "material texture", &desc);
    if let Some(why) = format_fallback {
        record["source_format"] = json!(img.format.name());
        record["format_fallback"] = json!(why);
    }
    if let (true, Some((kernel, _))) = (levels > 1, mips) {
        record["mip_kernel"] = json!(kernel);
        record["mip_generation"] = json!(method);
    }
    Ok(Uploaded { texture: tex, record, report })
}

#[cfg(test)]
mod tests {
    use super::*;
    use footprint_cpu::image::format::TexelFormat;
    use footprint_scene::Procedural;

    use crate::test_support::{read_texels, test_gpu};

    /// Every level of `tex`, read back.
    fn read_levels(gpu: &Gpu, tex: &wgpu::Texture) -> Vec<Rgba8> {
        (0..tex.mip_level_count())
            .map(|level| {
                let (width, height, texels) = read_texels(gpu, tex, level, 0, 1, 4);
                Rgba8 { width, height, texels }
            })
            .collect()
    }

    /// Deterministic noise in every channel (alpha too): the hardest case for ringing, and
    /// every rounding boundary gets crossed somewhere.
    fn noise(w: u32, h: u32) -> Rgba8 {
        let texels = (0..w * h * 4)
            .map(|i| {
                let mut v = i.wrapping_mul(0x9E37_79B9) ^ 0x85EB_CA6B;
                v ^= v >> 15;
                v = v.wrapping_mul(0x2C1B_3C6D);
                v ^= v >> 12;
                (v >> 24) as u8
            })
            .collect();
        Rgba8 { width: w, height: h, texels }
    }

    fn max_diff(a: &Rgba8, b: &Rgba8) -> (u8, usize) {
        assert_eq!((a.width, a.height), (b.width, b.height));
        let d = a.texels.iter().zip(&b.texels).map(|(x, y)| x.abs_diff(*y));
        (d.clone().max().unwrap_or(0), d.filter(|&v| v != 0).count())
    }

    #[test]
    fn gpu_and_cpu_chains_agree_within_one_level() {
        let Some(gpu) = test_gpu() else { return };
        let mut mipgen = None;
        let mut report = Vec::new();
        for (w, h) in [(256, 128), (255, 77), (1, 37), (37, 1)] {
            for srgb in [true, false] {
                for kernel in [MipKernel::Box, MipKernel::Lanczos3] {
                    // Noise (every rounding boundary crossed somewhere, the worst case for
                    // ringing) and smooth value noise (errors that only show on gradients).
                    let smooth =
                        image::procedural::procedural(&Procedural::ValueNoise { size: [w, h], cell: 16, octaves: 3, seed: 3 }, srgb);
                    for (what, img) in [("noise", noise(w, h)), ("value noise", smooth)] {
                        let up = upload(gpu, &mut mipgen, "test", &img, srgb, Some((kernel, MipGeneration::Gpu)), false).unwrap();
                        assert_eq!(up.record["mip_generation"], "gpu");
                        let got = read_levels(gpu, &up.texture);
                        let want = image::mips::mip_chain(&img, srgb, kernel);
                        assert_eq!(got.len(), want.len());
                        assert!(got[0] == img, "{w}×{h}: level 0 is not the image");
                        let (mut worst, mut differing, mut total) = (0, 0, 0);
                        for (level, (g, c)) in got.iter().zip(&want).enumerate().skip(1) {
                            let (d, n) = max_diff(g, c);
                            assert!(d <= 1, "{w}×{h} srgb={srgb} {kernel:?}: level {level} is {d}/255 off the CPU reference");
                            worst = worst.max(d);
                            differing += n;
                            total += g.texels.len();
                        }
                        report.push(format!(
                            "{w}×{h} {what} srgb={srgb} {kernel:?}: max {worst}/255, {differing} of {total} bytes of levels 1.. differ"
                        ));
                    }
                }
            }
        }
        eprintln!("GPU vs CPU mip chains (every level):\n  {}", report.join("\n  "));
    }

    /// Every level of a 16-bit or float texture, read back as linear floats.
    fn read_float_levels(gpu: &Gpu, tex: &wgpu::Texture, format: TexelFormat) -> Vec<Vec<[f32; 4]>> {
        let texel = format.texel_bytes().unwrap();
        (0..tex.mip_level_count()).map(|level| format.decode(&read_texels(gpu, tex, level, 0, 1, texel).2)).collect()
    }

    /// The GPU's chains of 16-bit and float textures against the CPU reference, level by
    /// level, in each format's own unit: 16-bit codes for rgba16unorm, the relative error for
    /// the float formats. Noise over [0, 1] for unorm, over [0, 12] (light above white) for
    /// float; box and Lanczos-3; even, odd and one-texel-wide sizes.
    #[test]
    fn gpu_and_cpu_chains_of_16_bit_and_float_textures_agree() {
        let Some(gpu) = test_gpu() else { return };
        let mut mipgen = None;
        let mut report = Vec::new();
        for format in [TexelFormat::Rgba16Unorm, TexelFormat::Rgba16Float, TexelFormat::Rgba32Float] {
            let mut worst = 0.0f64;
            for (w, h) in [(256, 128), (255, 77), (1, 37)] {
                let scale = if format.is_float() { 12.0 } else { 1.0 };
                let px = noise(w, h).texels.chunks_exact(4).map(|t| [0, 1, 2, 3].map(|c| t[c] as f32 / 255.0 * scale)).collect::<Vec<_>>();
                let img = LinearImage { width: w, height: h, px, format };
                for kernel in [MipKernel::Box, MipKernel::Lanczos3] {
                    let up = upload_linear(gpu, &mut mipgen, "test", &img, Some((kernel, MipGeneration::Gpu))).unwrap();
                    assert_eq!(up.record["mip_generation"], "gpu");
                    assert_eq!(up.record["format"], format.name());
                    let got = read_float_levels(gpu, &up.texture, format);
                    let want = image::format::linear_mip_chain(&img, format, kernel);
                    assert_eq!(got[0], want[0], "{format:?} {w}×{h}: level 0 is not the texels");
                    for (level, (g, c)) in got.iter().zip(&want).enumerate().skip(1) {
                        for (a, b) in g.iter().flatten().zip(c.iter().flatten()) {
                            let d = match format {
                                TexelFormat::Rgba16Unorm => ((a - b) as f64 * 65535.0).abs(),
                                _ => ((a - b) as f64).abs() / (b.abs() as f64).max(1e-3),
                            };
                            worst = worst.max(d);
                            // Measured on lavapipe: 1 code for rgba16unorm (float rounding at
                            // a half), none for the float formats. Bounds: twice the code; one
                            // half-float step and two f32 ulps where a rounding tie could fall
                            // the other way.
                            let bound = match format {
                                TexelFormat::Rgba16Unorm => 2.0,
                                TexelFormat::Rgba16Float => 4.9e-4,
                                _ => 2.5e-7,
                            };
                            assert!(d <= bound, "{format:?} {w}×{h} {kernel:?} level {level}: {a} vs the CPU's {b} ({d})");
                        }
                    }
                }
            }
            report.push(format!("{}: worst {worst:.3e}", format.name()));
        }
        eprintln!("GPU vs CPU chains beyond 8 bits:\n  {}", report.join("\n  "));
    }

    /// Float levels keep light above 1: a 2×2 texture with one texel at 16 has a 1×1 level of
    /// 4 (a chain clamped to [0, 1] would give 0.25), on the GPU and the CPU alike.
    #[test]
    fn float_chains_average_light_above_white() {
        let img = LinearImage {
            width: 2,
            height: 2,
            px: vec![[16.0, 16.0, 16.0, 1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]],
            format: TexelFormat::Rgba32Float,
        };
        assert_eq!(image::format::linear_mip_chain(&img, img.format, MipKernel::Box)[1], vec![[4.0, 4.0, 4.0, 1.0]]);
        let Some(gpu) = test_gpu() else { return };
        let up = upload_linear(gpu, &mut None, "test", &img, Some((MipKernel::Box, MipGeneration::Gpu))).unwrap();
        assert_eq!(read_float_levels(gpu, &up.texture, img.format)[1], vec![[4.0, 4.0, 4.0, 1.0]]);
    }

    #[test]
    fn odd_sizes_keep_the_mean_where_a_naive_box_does_not() {
        // Black with a white last column and last row: a 2×2 box drops both at every odd
        // level, the polyphase weights keep every texel's share.
        let (w, h) = (255, 77);
        let mut img = Rgba8 { width: w, height: h, texels: vec![0; (w * h * 4) as usize] };
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                let v = if x == w - 1 || y == h - 1 { 255 } else { 0 };
                img.texels[i..i + 4].copy_from_slice(&[v, v, v, 255]);
            }
        }
        let mean = (w + h - 1) as f64 / (w * h) as f64; // linear, sRGB or not
                                                        // The naive 2×2 box (texels 2i and 2i+1, the last odd one dropped) loses it all.
        let naive = {
            let (mut w, mut h, mut px) = (w, h, image::to_linear(&img, false));
            while w > 1 || h > 1 {
                let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
                let at = |x: u32, y: u32| px[(y.min(h - 1) * w + x.min(w - 1)) as usize][0];
                px = (0..nh)
                    .flat_map(|y| (0..nw).map(move |x| (x, y)))
                    .map(|(x, y)| {
                        let v = (at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) + at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1)) / 4.0;
                        [v; 4]
                    })
                    .collect();
                (w, h) = (nw, nh);
            }
            px[0][0] as f64
        };
        assert!((naive - mean).abs() > 0.01, "the test must catch a naive box ({naive} vs {mean})");
        let Some(gpu) = test_gpu() else { return };
        let mut mipgen = None;
        for srgb in [false, true] {
            let up = upload(gpu, &mut mipgen, "test", &img, srgb, Some((MipKernel::Box, MipGeneration::Gpu)), false).unwrap();
            let last = read_levels(gpu, &up.texture).pop().unwrap();
            assert_eq!((last.width, last.height), (1, 1));
            let v = last.texels[0] as f64 / 255.0;
            let lin = if srgb { image::srgb_to_linear(v as f32) as f64 } else { v };
            // One 8-bit step at this level, in linear light.
            let step = if srgb { image::srgb_to_linear((last.texels[0] as f32 + 1.0) / 255.0) as f64 - lin } else { 1.0 / 255.0 };
            assert!((lin - mean).abs() <= step, "srgb={srgb}: the 1×1 level is {lin}, the mean is {mean}");
        }
    }

    /// Why the shader keeps float levels: a chain that re-reads each 8-bit level drifts from
    /// the float chain (the CPU reference) where the GPU's stays within float rounding.
    #[test]
    fn quantised_chain_drifts_from_the_float_chain() {
        let photo =
            image::decode_image(&std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/textures/gravel.png")).unwrap()).unwrap();
        let cases = [
            ("gravel photo", photo),
            (
                "value noise 1023×511",
                image::procedural::procedural(&Procedural::ValueNoise { size: [1023, 511], cell: 64, octaves: 4, seed: 3 }, true),
            ),
            ("uv gradient 1024²", image::procedural::procedural(&Procedural::UvGradient { size: [1024, 1024] }, true)),
        ];
        let (mut lines, mut overall) = (Vec::new(), 0);
        for (name, img) in &cases {
            for kernel in [MipKernel::Box, MipKernel::Lanczos3] {
                let float = image::mips::mip_chain(img, true, kernel);
                let mut quantised = vec![img.clone()];
                while let Some(l) = quantised.last().filter(|l| l.width > 1 || l.height > 1) {
                    let (w, h, px) = image::mips::downsample(kernel, l.width, l.height, &image::to_linear(l, true));
                    quantised.push(image::from_linear(w, h, &px, true));
                }
                let diffs: Vec<(u8, usize)> = float.iter().zip(&quantised).skip(1).map(|(a, b)| max_diff(a, b)).collect();
                let worst = diffs.iter().map(|d| d.0).max().unwrap();
                overall = overall.max(worst);
                let bytes: usize = float.iter().skip(1).map(|l| l.texels.len()).sum();
                lines.push(format!(
                    "{name} {kernel:?}: max {worst}/255, {} of {bytes} bytes differ",
                    diffs.iter().map(|d| d.1).sum::<usize>()
                ));
            }
        }
        eprintln!("quantised (8-bit re-read) chain vs float chain, sRGB:\n  {}", lines.join("\n  "));
        // Measured: 2/255 on the gradient with box, beyond the 1/255 the GPU chain must keep.
        assert!(overall >= 2, "the quantised chain stayed within {overall}/255");
    }

    #[test]
    fn tables_are_contiguous_and_fit_the_shader_tile() {
        for n in (1u32..=600).chain([1023, 1024, 1025, 4095, 4096, 4097, 16383, 16384]) {
            for kernel in [MipKernel::Box, MipKernel::Lanczos3] {
                let taps = image::mips::mip_weights(kernel, n);
                assert!(max_tile_span(&taps) <= SPAN, "{kernel:?} n={n}: {}", max_tile_span(&taps));
                let mut table = Vec::new();
                push_table(&taps, &mut table);
                assert_eq!(table.len(), 3 * taps.len() + taps.iter().map(Vec::len).sum::<usize>());
            }
        }
    }

    #[test]
    fn the_largest_binding_decides_which_chains_the_gpu_can_make() {
        // lavapipe binds 128 MiB = 134 217 728 bytes: 5792² fits, 5800² falls back to the CPU.
        assert_eq!(largest_binding(5792, 5792, 4), ("float level 1", 2896 * 2896 * 16));
        assert_eq!(largest_binding(5800, 5800, 4), ("float level 1", 134_560_000));
        // A tall, thin texture pays for the copies' 256-byte rows instead.
        assert_eq!(largest_binding(1, 16384, 4), ("packed texels", 16383 * 256));
    }

    #[test]
    fn lut_decodes_and_thresholds_round_like_the_cpu() {
        let lut = lut();
        assert_eq!(lut.len(), 767);
        for k in 0..=255u8 {
            // Every 8-bit value's own linear value encodes back to it through the thresholds.
            let l = lut[k as usize];
            let code = lut[512..].iter().filter(|&&t| t <= l).count();
            assert_eq!(code, k as usize);
            assert_eq!(image::to_unorm8(image::linear_to_srgb(l)), k);
        }
    }
}
