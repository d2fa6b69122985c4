//! 3D textures on the GPU: their bind-group layout (sampler 1, `texture_3d` 13), the entry
//! points of `wgsl/volume/volume.wgsl`, and the upload of a volume with its 3D mip chain,
//! made by `wgsl/volume/volume_mipgen.wgsl` (or by the CPU reference). 1D textures need
//! nothing here: they are W×1 2D textures (see `LineTexture`).

use crate::bind_layout::{entry, storage, texture, uniform, FILTERING_SAMPLER};
use crate::device::Gpu;
use crate::util::{buffer_with, texture_record, MipReport, Uploaded};
use footprint_cpu::image::{self, mips::mip_weights, Rgba8};
use footprint_cpu::prepare::PreparedTexture;
use footprint_scene::error::Failure;
use footprint_scene::{MipGeneration, MipKernel, SamplerMethod};
use serde_json::json;
use std::time::Instant;

pub const VOLUME_WGSL: &str = include_str!("../../../../../wgsl/volume/volume.wgsl");
pub const VOLUME_MIPGEN_WGSL: &str = include_str!("../../../../../wgsl/volume/volume_mipgen.wgsl");

/// The binding of the 3D texture in group 1.
pub const VOLUME_BINDING: u32 = 13;

use footprint_cpu::image::volume::MIPGEN_MAX_TAPS as MAX_TAPS;

/// The fragment entry point of a volume read with `method` (the checker allows these two).
pub fn entry_point(method: SamplerMethod) -> &'static str {
    match method {
        SamplerMethod::Reference => "fs_volume_reference",
        _ => "fs_volume",
    }
}

/// What 3D textures keep between frames: the layout, and the mip pipeline once one is made.
pub struct State {
    pub layout: wgpu::BindGroupLayout,
    mipgen: Option<(wgpu::BindGroupLayout, wgpu::ComputePipeline)>,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LevelUniform {
    src: [u32; 4],
    dst: [u32; 4],
    tables: [u32; 4],
}

impl State {
    pub fn new(device: &wgpu::Device) -> State {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("3d texture"),
            entries: &[
                entry(1, fragment, FILTERING_SAMPLER),
                entry(VOLUME_BINDING, fragment, texture(wgpu::TextureViewDimension::D3, true)),
            ],
        });
        State { layout, mipgen: None }
    }

    fn mipgen(&mut self, device: &wgpu::Device) -> &(wgpu::BindGroupLayout, wgpu::ComputePipeline) {
        self.mipgen.get_or_insert_with(|| {
            let compute = |binding, ty| entry(binding, wgpu::ShaderStages::COMPUTE, ty);
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("volume mipgen"),
                entries: &[
                    compute(0, uniform(false, std::mem::size_of::<LevelUniform>())),
                    compute(1, storage(true, None)),
                    compute(2, storage(false, None)),
                    compute(3, storage(false, None)),
                    compute(4, storage(true, None)),
                ],
            });
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("volume_mipgen.wgsl"),
                source: wgpu::ShaderSource::Wgsl(VOLUME_MIPGEN_WGSL.into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("volume mipgen"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("downsample_volume"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("downsample_volume"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &[], zero_initialize_workgroup_memory: false },
                cache: None,
            });
            (layout, pipeline)
        })
    }
}

/// One axis's weight table as the shader reads it: per output index, the first input index,
/// the tap count and `MAX_TAPS` weights (as bits).
fn push_axis(kernel: MipKernel, n: u32, table: &mut Vec<u32>) -> u32 {
    let at = table.len() as u32;
    for taps in mip_weights(kernel, n) {
        assert!(taps.len() <= MAX_TAPS, "a mip kernel has at most {MAX_TAPS} taps");
        table.push(taps[0].0);
        table.push(taps.len() as u32);
        let mut w: Vec<u32> = taps.iter().map(|&(_, w)| w.to_bits()).collect();
        w.resize(MAX_TAPS, 0);
        table.extend(w);
    }
    at
}

use footprint_cpu::image::volume::volume_level_size as level_size;

/// Upload a volume (`t.image` holds its `t.depth` slices stacked) as a 3D texture, with its
/// full 3D chain when `mips` says how to make one: on the GPU (level 0 decoded to linear
/// floats on the CPU, every level filtered from the float level above, as the CPU reference
/// does) or by the CPU reference (`image::volume::volume_mip_chain`).
pub fn upload(
    gpu: &Gpu,
    state: &mut State,
    label: &str,
    t: &PreparedTexture,
    mips: Option<(MipKernel, MipGeneration)>,
) -> Result<Uploaded, Failure> {
    let device = &gpu.device;
    let size = [t.image.width, t.image.height / t.depth, t.depth];
    let max = device.limits().max_texture_dimension_3d;
    if size.iter().any(|&s| s > max) {
        return Err(Failure::Device(format!("the volume {label} is {size:?} texels, over the device's 3D limit of {max}")));
    }
    let levels = if mips.is_some() { image::volume::volume_level_count(size[0], size[1], size[2]) } else { 1 };
    let format = if t.srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
    let desc = wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format,
        // COPY_SRC: levels can be read back (the tests compare every level with the CPU's).
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    };
    let tex = device.create_texture(&desc);
    let write = |level: u32, l: &Rgba8| {
        let s = level_size(size, level);
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: level, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            &l.texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * s[0]), rows_per_image: Some(s[1]) },
            wgpu::Extent3d { width: s[0], height: s[1], depth_or_array_layers: s[2] },
        );
    };
    write(0, &t.image);
    let mut report = None;
    if let (true, Some((kernel, generation))) = (levels > 1, mips) {
        let t0 = Instant::now();
        if generation == MipGeneration::Cpu {
            let chain = image::volume::volume_mip_chain(&t.image, t.depth, t.srgb, kernel);
            for (level, l) in chain.iter().enumerate().skip(1) {
                write(level as u32, l);
            }
            let wall_ms = t0.elapsed().as_secs_f64() * 1000.0;
            report = Some(MipReport {
                pass: None,
                generation: json!({"method": "cpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms}),
            });
        } else {
            report = Some(generate(gpu, state, &tex, t, size, levels, kernel, t0)?);
        }
    }
    let mut record = texture_record(label, "3d texture", &desc);
    record["depth"] = json!(size[2]);
    if levels > 1 {
        record["mip_kernel"] = json!(mips.map(|m| m.0));
        record["mip_generation"] = json!(mips.map(|m| m.1));
    }
    Ok(Uploaded { texture: tex, record, report })
}

#[allow(clippy::too_many_arguments)]
fn generate(
    gpu: &Gpu,
    state: &mut State,
    tex: &wgpu::Texture,
    t: &PreparedTexture,
    size: [u32; 3],
    levels: u32,
    kernel: MipKernel,
    t0: Instant,
) -> Result<MipReport, Failure> {
    let device = &gpu.device;
    let (layout, pipeline) = state.mipgen(device);
    let storage = wgpu::BufferUsages::STORAGE;
    let texel_count = |s: [u32; 3]| s[0] as u64 * s[1] as u64 * s[2] as u64;
    let level0: Vec<[f32; 4]> = image::to_linear(&t.image, t.srgb);
    let mut floats = vec![buffer_with(gpu, "volume mipgen float level 0", bytemuck::cast_slice(&level0), storage)];
    let mut resources = vec![json!({"kind": "buffer", "label": "volume mipgen float level 0", "bytes": level0.len() * 16})];
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("volume mipgen") });
    let mut copies = Vec::new();
    for level in 1..levels {
        let (src, dst) = (level_size(size, level - 1), level_size(size, level));
        let mut table = Vec::new();
        let tables = [push_axis(kernel, src[0], &mut table), push_axis(kernel, src[1], &mut table), push_axis(kernel, src[2], &mut table)];
        let stride = (4 * dst[0]).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) / 4;
        let u = LevelUniform {
            src: [src[0], src[1], src[2], t.srgb as u32],
            dst: [dst[0], dst[1], dst[2], stride],
            tables: [tables[0], tables[1], tables[2], 0],
        };
        let uniform_buf = buffer_with(gpu, "volume mipgen level", bytemuck::bytes_of(&u), wgpu::BufferUsages::UNIFORM);
        let table_buf = buffer_with(gpu, "volume mipgen taps", bytemuck::cast_slice(&table), storage);
        let float_bytes = texel_count(dst) * 16;
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volume mipgen float"),
            size: float_bytes,
            usage: storage,
            mapped_at_creation: false,
        });
        let packed_bytes = stride as u64 * 4 * dst[1] as u64 * dst[2] as u64;
        let packed = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volume mipgen texels"),
            size: packed_bytes,
            usage: storage | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        resources.push(json!({"kind": "buffer", "label": format!("volume mipgen level {level}"), "bytes": float_bytes + packed_bytes + table.len() as u64 * 4}));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("volume mipgen"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform_buf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: floats.last().expect("level above").as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: packed.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: table_buf.as_entire_binding() },
            ],
        });
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("volume mipgen"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(dst[0].div_ceil(4), dst[1].div_ceil(4), dst[2].div_ceil(4));
        }
        encoder.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: &packed,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(stride * 4), rows_per_image: Some(dst[1]) },
            },
            wgpu::TexelCopyTextureInfo { texture: tex, mip_level: level, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::Extent3d { width: dst[0], height: dst[1], depth_or_array_layers: dst[2] },
        );
        floats.push(out);
        copies.push(packed);
    }
    gpu.queue.submit([encoder.finish()]);
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
    gpu.take_errors()?;
    let wall_ms = t0.elapsed().as_secs_f64() * 1000.0;
    Ok(MipReport {
        pass: Some(json!({
            // No timestamps around the dispatches: the generation's wall time is its cost.
            "name": "volume_mipgen", "kind": "compute", "gpu_time_ms": null, "kernel": kernel, "entry_point": "downsample_volume",
            "levels": levels, "dispatches": levels - 1, "copies": levels - 1,
            "transient_bytes": resources.iter().filter_map(|r| r["bytes"].as_u64()).sum::<u64>(),
            "transient_resources": resources,
        })),
        generation: json!({"method": "gpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms}),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use footprint_cpu::rng::SplitMix64;
    use std::sync::Arc;

    use crate::test_support::test_gpu;

    /// Level `level` of a 3D texture, read back slice by slice (stacked).
    fn read_level(gpu: &Gpu, tex: &wgpu::Texture, level: u32) -> Rgba8 {
        let [_, _, d] = level_size([tex.width(), tex.height(), tex.depth_or_array_layers()], level);
        let (width, height, texels) = crate::test_support::read_texels(gpu, tex, level, 0, d, 4);
        Rgba8 { width, height: height * d, texels }
    }

    #[test]
    fn gpu_and_cpu_volume_chains_agree_within_one_level() {
        let Some(gpu) = test_gpu() else { return };
        let mut state = State::new(&gpu.device);
        let mut rng = SplitMix64::stream(7, 0);
        // Odd and even sides, so the polyphase weights and the 1-texel tail are both exercised.
        let (w, h, d) = (13u32, 8u32, 7u32);
        let texels = (0..w * h * d * 4).map(|_| (rng.next_u64() >> 56) as u8).collect();
        let image = Arc::new(Rgba8 { width: w, height: h * d, texels });
        for (srgb, kernel) in [(true, MipKernel::Box), (false, MipKernel::Box), (true, MipKernel::Lanczos3)] {
            let t = PreparedTexture { image: image.clone(), stored: None, srgb, key: "volume:test".into(), depth: d };
            let up = upload(gpu, &mut state, "test volume", &t, Some((kernel, MipGeneration::Gpu))).unwrap();
            let cpu = image::volume::volume_mip_chain(&image, d, srgb, kernel);
            assert_eq!(up.texture.mip_level_count() as usize, cpu.len());
            for (level, c) in cpu.iter().enumerate() {
                let g = read_level(gpu, &up.texture, level as u32);
                assert_eq!((g.width, g.height), (c.width, c.height), "level {level}");
                let worst = g.texels.iter().zip(&c.texels).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
                assert!(worst <= 1, "srgb {srgb} {kernel:?} level {level}: texels differ by {worst}/255");
            }
        }
    }
}
