//! Filtering in the shader beyond the hardware sampler: the GPU sampler a shader method
//! takes its bilinear taps with, each method's fragment entry point, and what two methods need
//! besides the texture — the RIP-map atlas (`ripmap`) and the summed-area table (`summed_area`,
//! built on the GPU by wgsl/filtering/summed_area.wgsl) — with their bind-group layouts and
//! caches. The filters themselves are wgsl/filtering/filtering.wgsl's functions.

use crate::bind_layout::{entry, storage, texture, FILTERING_SAMPLER};
use crate::device::Gpu;
use crate::util::{texture_record, CachedTexture};
use footprint_cpu::prepare::PreparedTexture;
use footprint_scene::error::Failure;
use footprint_scene::*;
use serde_json::json;
use std::collections::HashMap;
use std::time::Instant;

/// The shader filters, a library of functions prepended to the main pass's shader.
pub const FILTERING_WGSL: &str = include_str!("../../../../../wgsl/filtering/filtering.wgsl");

/// Whether this build's shader filters output their tap counts instead of colours (the
/// `tap-count` feature: a measuring build, see docs/filtering.md; never a scene's choice).
pub const COUNT_TAPS: bool = cfg!(feature = "tap-count");

/// The filtering library as the main shader includes it: the tap counter's switch, then filtering.wgsl.
pub fn shader_library() -> String {
    format!("const COUNT_TAPS: bool = {COUNT_TAPS};\n{FILTERING_WGSL}")
}
/// The compute shader that builds summed-area tables.
pub const SUMMED_AREA_WGSL: &str = include_str!("../../../../../wgsl/filtering/summed_area.wgsl");

/// The GPU sampler behind a scene sampler. Shader methods filter themselves and use the GPU
/// sampler for bilinear taps and trilinear probes only, so theirs has linear filters and no
/// anisotropy, but the scene's wrap modes, border colour and level clamps.
pub fn gpu_sampler(s: &Sampler) -> Sampler {
    if s.method == SamplerMethod::Hardware {
        return s.clone();
    }
    Sampler {
        mag_filter: FilterMode::Linear,
        min_filter: FilterMode::Linear,
        mipmap_filter: FilterMode::Linear,
        max_anisotropy: 1,
        lod_bias: 0.0,
        method: SamplerMethod::Hardware,
        reference_samples: 1,
        reconstruction: Reconstruction::Bilinear,
        ..s.clone()
    }
}

/// The fragment entry point that samples with `method` (filtering.wgsl's functions, called
/// from scene.wgsl's `fs_*`).
pub fn entry_point(method: SamplerMethod) -> &'static str {
    match method {
        SamplerMethod::Hardware => "fs_textured",
        SamplerMethod::FootprintAssembly => "fs_footprint_assembly",
        SamplerMethod::Ewa => "fs_ewa",
        SamplerMethod::Ripmap => "fs_ripmap",
        SamplerMethod::Reference => "fs_reference",
        SamplerMethod::SummedArea => "fs_summed_area",
    }
}

/// The lod view's entry point for a texture read with `method`: its blue is the level that
/// method reads (wgsl/engine/lod_view.wgsl).
pub fn lod_view_entry_point(method: SamplerMethod) -> &'static str {
    match method {
        SamplerMethod::Hardware => "fs_lod",
        SamplerMethod::FootprintAssembly => "fs_lod_footprint_assembly",
        SamplerMethod::Ewa => "fs_lod_ewa",
        SamplerMethod::Ripmap => "fs_lod_ripmap",
        SamplerMethod::Reference => "fs_lod_reference",
        SamplerMethod::SummedArea => "fs_lod_summed_area",
    }
}

/// The RIP-map and summed-area layouts (group 1: the texture, its sampler and the method's
/// extra resource) and the caches of atlases and tables, by texture source.
pub struct Filtering {
    pub rip_layout: wgpu::BindGroupLayout,
    pub sat_layout: wgpu::BindGroupLayout,
    pub rip_pipeline_layout: wgpu::PipelineLayout,
    pub sat_pipeline_layout: wgpu::PipelineLayout,
    sat_build: Option<(wgpu::BindGroupLayout, wgpu::ComputePipeline, wgpu::ComputePipeline)>,
    pub sats: HashMap<String, (wgpu::Buffer, serde_json::Value)>,
    pub ripmaps: HashMap<String, CachedTexture>,
}

impl Filtering {
    pub fn new(device: &wgpu::Device, frame_layout: &wgpu::BindGroupLayout) -> Filtering {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let texture_entry = |binding| entry(binding, fragment, texture(wgpu::TextureViewDimension::D2, true));
        let sampler_entry = entry(1, fragment, FILTERING_SAMPLER);
        let rip_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("texture+ripmap"),
            entries: &[texture_entry(0), sampler_entry, texture_entry(2)],
        });
        let sat_entry = entry(3, fragment, storage(true, None));
        let sat_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("texture+summed_area"),
            entries: &[texture_entry(0), sampler_entry, sat_entry],
        });
        let pipeline_layout = |label, group: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(frame_layout), Some(group)],
                immediate_size: 0,
            })
        };
        let rip_pipeline_layout = pipeline_layout("textured+ripmap", &rip_layout);
        let sat_pipeline_layout = pipeline_layout("textured+summed_area", &sat_layout);
        Filtering {
            rip_layout,
            sat_layout,
            rip_pipeline_layout,
            sat_pipeline_layout,
            sat_build: None,
            sats: HashMap::new(),
            ripmaps: HashMap::new(),
        }
    }

    /// Build and upload a texture's RIP-map atlas unless the same source is cached. Returns
    /// (key, reused, build ms: the CPU reduction and the upload).
    pub fn ensure_ripmap(&mut self, gpu: &Gpu, name: &str, t: &PreparedTexture) -> (String, bool, f64) {
        let key = format!("{}:srgb={}:ripmap", t.key, t.srgb);
        if self.ripmaps.contains_key(&key) {
            return (key, true, 0.0);
        }
        let started = Instant::now();
        let atlas = footprint_cpu::image::ripmap::ripmap_atlas(&t.image, t.srgb);
        let label = format!("{name} ripmap");
        let (tex, desc) = gpu.rgba8_layers(&label, atlas.width, atlas.height, t.srgb, &[&atlas.texels]);
        let view = tex.create_view(&wgpu::TextureViewDescriptor::default());
        let record = texture_record(&label, "ripmap atlas", &desc);
        if self.ripmaps.len() >= 16 {
            self.ripmaps.clear();
        }
        self.ripmaps.insert(key.clone(), CachedTexture { _texture: tex, view, record });
        (key, false, started.elapsed().as_secs_f64() * 1000.0)
    }

    /// Build a texture's summed-area table on the GPU (summed_area.wgsl) unless cached. The
    /// texture must already be uploaded under `texture_key`. Returns (key, reused, build ms).
    pub fn ensure_sat(
        &mut self,
        gpu: &Gpu,
        name: &str,
        texture_view: &wgpu::TextureView,
        texture_key: &str,
        t: &PreparedTexture,
    ) -> Result<(String, bool, f64), Failure> {
        // Built from the GPU texture, so a BC1 texture's table is of its decoded texels.
        let bc1 = texture_key.split(":bc1=").nth(1).unwrap_or("None");
        let key = format!("{}:srgb={}:sat:bc1={bc1}", t.key, t.srgb);
        if self.sats.contains_key(&key) {
            return Ok((key, true, 0.0));
        }
        let started = Instant::now();
        let device = &gpu.device;
        let (w, h) = (t.image.width as u64, t.image.height as u64);
        let bytes = (w + 1) * (h + 1) * 32;
        let limit = device.limits().max_storage_buffer_binding_size;
        if bytes > limit {
            return Err(Failure::Device(format!(
                "the summed-area table of \"{name}\" needs {bytes} bytes; the device binds at most {limit}"
            )));
        }
        let (layout, rows, columns) = self.sat_build.get_or_insert_with(|| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("summed_area.wgsl"),
                source: wgpu::ShaderSource::Wgsl(SUMMED_AREA_WGSL.into()),
            });
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("summed-area build"),
                entries: &[
                    entry(0, wgpu::ShaderStages::COMPUTE, texture(wgpu::TextureViewDimension::D2, true)),
                    entry(1, wgpu::ShaderStages::COMPUTE, storage(false, None)),
                ],
            });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("summed-area build"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = |entry| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
            };
            (layout.clone(), pipeline("rows"), pipeline("columns"))
        });
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("summed-area table"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("summed-area build"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(texture_view) },
                wgpu::BindGroupEntry { binding: 1, resource: buffer.as_entire_binding() },
            ],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("summed-area build") });
        for (pipeline, count) in [(&*rows, h + 1), (&*columns, w + 1)] {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("summed_area"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(count.div_ceil(64) as u32, 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
        let record = json!({"kind": "buffer", "role": "summed-area table", "label": format!("{name} summed-area table"), "bytes": bytes});
        if self.sats.len() >= 8 {
            self.sats.clear();
        }
        self.sats.insert(key.clone(), (buffer, record));
        Ok((key, false, started.elapsed().as_secs_f64() * 1000.0))
    }
}
