//! The GPU side of a frame, and what a long-lived process keeps between frames.
//!
//! An `Engine` owns the device and caches what is expensive to make and the same from scene
//! to scene: the shader module and layouts, pipelines per shader variant (backed by wgpu's
//! pipeline cache, persisted on disk where the adapter supports it), samplers per
//! description, textures per source file and mip choice, and render targets per size. Each
//! frame's stats say which resources it made and which it reused.

use crate::error::{pointer_token, Failure, Problem};
use crate::gpu::{adapter_json, Gpu};
use crate::mesh::Vertex;
use crate::passes::{DepthFormat, Graph, PipelineKey, StencilUse, TargetFormat, View};
use crate::render::{frame_uniform, instance_data, material_uniform, stage_uniform, FrameUniform, InstanceData, MaterialUniform, Phases, Plan, Prepared, Rendered, ShaderKey, StageUniform};
use crate::scene::*;
use crate::shader_source::{scene_shader_source, scene_shader_source_for, SUMMED_AREA_WGSL};
use crate::texture;
use crate::to_wgpu::{address, blend_component, border, compare, depth_format, filter, mip_filter, stencil_state};
use serde_json::json;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::time::Instant;
use bytemuck::Zeroable;

/// The colour target: blendable, filterable, multisample-capable, and precise enough that an
/// 8-bit sRGB texel survives the round trip through it.
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The GPU sampler behind a scene sampler. Shader methods filter themselves and use the GPU
/// sampler for bilinear taps and trilinear probes only, so theirs has linear filters and no
/// anisotropy, but the scene's wrap modes, border colour and level clamps.
fn gpu_sampler(s: &Sampler) -> Sampler {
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

/// The fragment entry point of a filtering method.
fn entry_point(key: &ShaderKey) -> &'static str {
    if key.texcoords {
        return "fs_texcoords";
    }
    if key.stages {
        return "fs_stages";
    }
    if key.mirror {
        return "fs_mirror";
    }
    if key.environment {
        return "fs_environment";
    }
    if !key.textured {
        return "fs_plain";
    }
    if key.cube {
        return "fs_cube";
    }
    match key.method {
        SamplerMethod::Hardware => "fs_textured",
        SamplerMethod::FootprintAssembly => "fs_footprint_assembly",
        SamplerMethod::Ewa => "fs_ewa",
        SamplerMethod::Ripmap => "fs_ripmap",
        SamplerMethod::Reference => "fs_reference",
        SamplerMethod::SummedArea => "fs_summed_area",
    }
}
/// Frames one request may time (each needs two timestamp queries); the limit lives in limits.rs.
pub use crate::limits::MAX_FRAMES;

/// One GPU resource as the stats list it.
pub(crate) fn texture_record(label: &str, role: &str, desc: &wgpu::TextureDescriptor) -> serde_json::Value {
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

fn buffer_record(label: &str, bytes: u64) -> serde_json::Value {
    json!({"kind": "buffer", "label": label, "bytes": bytes})
}

/// The resources one frame used, each marked as made for it or reused from the caches.
#[derive(Default)]
struct Ledger(Vec<serde_json::Value>);

impl Ledger {
    fn add(&mut self, mut record: serde_json::Value, reused: bool) {
        record["reused"] = json!(reused);
        self.0.push(record);
    }

    fn total(&self) -> u64 {
        self.0.iter().filter_map(|r| r["bytes"].as_u64()).sum()
    }
}

struct CachedTexture {
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    record: serde_json::Value,
}

/// The colour and depth targets and the readback buffer for one output size. The depth
/// target is made when a frame first draws into it (an MSAA frame has its own).
struct Targets {
    colour: wgpu::Texture,
    depth: Option<(wgpu::Texture, serde_json::Value)>,
    readback: wgpu::Buffer,
    bytes_per_row: u32,
    /// The colour target's and the readback buffer's.
    records: [serde_json::Value; 2],
}

/// The texture of one of the frame graph's targets beyond the colour and depth targets,
/// kept for later frames (`passes::Target::key` says which targets it can serve).
struct PooledTarget {
    key: (TargetFormat, u32, u32, bool, bool, u32),
    texture: wgpu::Texture,
    record: serde_json::Value,
}

/// Counters over the engine's life, reported with every frame.
#[derive(Default, Clone, Copy)]
struct Counters {
    frames: u64,
    pipelines_compiled: u64,
    textures_uploaded: u64,
}

pub struct Engine {
    pub gpu: Gpu,
    module: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    texture_layout: wgpu::BindGroupLayout,
    rip_layout: wgpu::BindGroupLayout,
    sat_layout: wgpu::BindGroupLayout,
    sat_pipeline_layout: wgpu::PipelineLayout,
    sat_build: Option<(wgpu::BindGroupLayout, wgpu::ComputePipeline, wgpu::ComputePipeline)>,
    sats: HashMap<String, (wgpu::Buffer, serde_json::Value)>,
    plain_layout: wgpu::PipelineLayout,
    textured_layout: wgpu::PipelineLayout,
    rip_pipeline_layout: wgpu::PipelineLayout,
    ripmaps: HashMap<String, CachedTexture>,
    pipeline_cache: Option<(wgpu::PipelineCache, PathBuf)>,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    /// Antialiasing's post-process pipelines and extra targets, made when a scene asks.
    post: Option<crate::aa::PostPipelines>,
    aa_targets: HashMap<(u32, u32, Antialiasing), crate::aa::Targets>,
    /// Alpha-to-coverage's offset per sample count, measured when a frame first needs it.
    coverage_offsets: HashMap<u32, f32>,
    stages_layout: wgpu::BindGroupLayout,
    stages_pipeline_layout: wgpu::PipelineLayout,
    environment_layout: wgpu::BindGroupLayout,
    environment_pipeline_layout: wgpu::PipelineLayout,
    /// Render targets of the frame graph beyond the colour and depth targets.
    target_pool: Vec<PooledTarget>,
    samplers: HashMap<String, wgpu::Sampler>,
    textures: HashMap<String, CachedTexture>,
    targets: HashMap<(u32, u32), Targets>,
    counters: Counters,
    /// GPU mip generation, made when a texture first needs it.
    mipgen: Option<crate::mipgen::MipGen>,
    /// Shader modules with texgen.wgsl / shadow.wgsl, by (texgen, projection); made on first use.
    modules: HashMap<(u8, u8, bool), wgpu::ShaderModule>,
    /// Issue 4's layouts and depth pipelines, made when a scene first needs them.
    projection: Option<crate::projection_gpu::State>,
    /// Pipeline layouts with a cube texture or bind group 2, by (cube, group 2 kind).
    extra_layouts: HashMap<(u8, bool, u8), wgpu::PipelineLayout>,
}

/// Where the pipeline cache lives: `$FOOTPRINT_CACHE_DIR`, else `$XDG_CACHE_HOME/footprint`,
/// else `~/.cache/footprint`. An empty `FOOTPRINT_CACHE_DIR` turns the disk cache off.
pub fn cache_dir() -> Option<PathBuf> {
    match std::env::var_os("FOOTPRINT_CACHE_DIR") {
        Some(d) if d.is_empty() => None,
        Some(d) => Some(PathBuf::from(d)),
        None => std::env::var_os("XDG_CACHE_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
            .map(|d| d.join("footprint")),
    }
}

impl Engine {
    pub fn new(gpu: Gpu) -> Engine {
        let device = &gpu.device;
        let uniform = |binding, dynamic: bool, size: usize| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic,
                min_binding_size: wgpu::BufferSize::new(size as u64),
            },
            count: None,
        };
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame+material+instances"),
            entries: &[
                uniform(0, false, std::mem::size_of::<FrameUniform>()),
                uniform(1, true, std::mem::size_of::<MaterialUniform>()),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<InstanceData>() as u64),
                    },
                    count: None,
                },
            ],
        });
        let texture_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: true }, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false },
            count: None,
        };
        let sampler_entry = wgpu::BindGroupLayoutEntry { binding: 1, visibility: wgpu::ShaderStages::FRAGMENT, ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering), count: None };
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture"), entries: &[texture_entry(0), sampler_entry] });
        let rip_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture+ripmap"), entries: &[texture_entry(0), sampler_entry, texture_entry(2)] });
        let sat_entry = wgpu::BindGroupLayoutEntry {
            binding: 3,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let sat_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture+summed_area"), entries: &[texture_entry(0), sampler_entry, sat_entry] });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("filtering.wgsl+scene.wgsl"), source: wgpu::ShaderSource::Wgsl(scene_shader_source().into()) });
        let pipeline_layout = |label, groups: &[Option<&wgpu::BindGroupLayout>]| device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some(label), bind_group_layouts: groups, immediate_size: 0 });
        let plain_layout = pipeline_layout("plain", &[Some(&frame_layout)]);
        let textured_layout = pipeline_layout("textured", &[Some(&frame_layout), Some(&texture_layout)]);
        let rip_pipeline_layout = pipeline_layout("textured+ripmap", &[Some(&frame_layout), Some(&rip_layout)]);
        let sat_pipeline_layout = pipeline_layout("textured+summed_area", &[Some(&frame_layout), Some(&sat_layout)]);
        // Multitexturing: the fixed texture slots, their samplers and the stage uniforms.
        let mut stage_entries: Vec<wgpu::BindGroupLayoutEntry> = (0..crate::limits::MAX_TEXTURE_SLOTS as u32).map(|i| texture_entry(4 + i)).collect();
        stage_entries.extend((0..crate::limits::MAX_TEXTURE_SLOTS as u32).map(|i| wgpu::BindGroupLayoutEntry { binding: 8 + i, ..sampler_entry }));
        stage_entries.push(wgpu::BindGroupLayoutEntry { visibility: wgpu::ShaderStages::FRAGMENT, ..uniform(12, false, std::mem::size_of::<StageUniform>()) });
        let stages_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture slots+stages"), entries: &stage_entries });
        let stages_pipeline_layout = pipeline_layout("stages", &[Some(&frame_layout), Some(&stages_layout)]);
        let environment_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("environment cube"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 13,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: true }, view_dimension: wgpu::TextureViewDimension::Cube, multisampled: false },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry { binding: 14, ..sampler_entry },
            ],
        });
        let environment_pipeline_layout = pipeline_layout("environment", &[Some(&frame_layout), Some(&environment_layout)]);
        let pipeline_cache = Self::open_pipeline_cache(&gpu);
        Engine {
            gpu,
            module,
            frame_layout,
            texture_layout,
            rip_layout,
            sat_layout,
            sat_pipeline_layout,
            sat_build: None,
            sats: HashMap::new(),
            plain_layout,
            textured_layout,
            rip_pipeline_layout,
            ripmaps: HashMap::new(),
            pipeline_cache,
            pipelines: HashMap::new(),
            post: None,
            aa_targets: HashMap::new(),
            coverage_offsets: HashMap::new(),
            stages_layout,
            stages_pipeline_layout,
            environment_layout,
            environment_pipeline_layout,
            target_pool: Vec::new(),
            samplers: HashMap::new(),
            textures: HashMap::new(),
            targets: HashMap::new(),
            counters: Counters::default(),
            mipgen: None,
            modules: HashMap::new(),
            projection: None,
            extra_layouts: HashMap::new(),
        }
    }

    fn open_pipeline_cache(gpu: &Gpu) -> Option<(wgpu::PipelineCache, PathBuf)> {
        if !gpu.has(wgpu::Features::PIPELINE_CACHE) {
            return None;
        }
        let path = cache_dir()?.join(wgpu::util::pipeline_cache_key(&gpu.info)?);
        let data = std::fs::read(&path).ok();
        // SAFETY: the data is what `PipelineCache::get_data` wrote for an adapter with this
        // cache key; `fallback: true` makes the driver start empty if it rejects the data.
        let cache = unsafe {
            gpu.device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor { label: Some("footprint pipelines"), data: data.as_deref(), fallback: true })
        };
        Some((cache, path))
    }

    /// Write the pipeline cache after new pipelines were compiled (atomically, best effort:
    /// a cache that cannot be written costs time, never correctness).
    fn save_pipeline_cache(&self) {
        let Some((cache, path)) = &self.pipeline_cache else { return };
        let Some(data) = cache.get_data() else { return };
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let mut out = crate::output::AtomicOutputs::default();
        out.add(path, data);
        let _ = out.commit();
    }

    fn ensure_pipeline(&mut self, pkey: PipelineKey) -> bool {
        if self.pipelines.contains_key(&pkey) {
            return false;
        }
        let (key, samples, alpha_to_coverage) = (pkey.shader, pkey.samples, pkey.alpha_to_coverage);
        let constants = [
            ("SHADING", key.shading as f64),
            ("LOD_BIAS", key.lod_bias as u8 as f64),
            ("RECONSTRUCTION", crate::scene::code_of::<Reconstruction>(&crate::render::serde_name(&key.reconstruction)) as f64),
            ("ALPHA_TEST", key.alpha_test as u8 as f64),
            ("ALPHA_TO_COVERAGE", alpha_to_coverage as u8 as f64),
            ("COVERAGE_OFFSET", if alpha_to_coverage { self.coverage_offsets.get(&samples).copied().unwrap_or(0.0) as f64 } else { 0.0 }),
        ];
        let options = wgpu::PipelineCompilationOptions { constants: &constants, zero_initialize_workgroup_memory: false };
        let mut label = key.name();
        if samples > 1 {
            label.push_str(&format!("+msaa{samples}"));
        }
        if alpha_to_coverage {
            label.push_str("+alpha_to_coverage");
        }
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3];
        // Group 1's kind (0 none, 1 texture, 2 RIP map, 3 summed area, 4 texture slots) and
        // group 2's (0 none, 1 texgen, 2 texgen + projection).
        let group1 = match (key.textured, key.method) {
            _ if key.stages => 4u8,
            (false, _) => 0u8,
            (true, SamplerMethod::Ripmap) => 2,
            (true, SamplerMethod::SummedArea) => 3,
            (true, _) => 1,
        };
        // 3 and 4: 1 and 2 with a texgen uniform per combiner-stage slot.
        let group2 = (if key.projection > 0 { 2u8 } else { key.texgen.min(1) }) + if key.texgen == 3 { 2 } else { 0 };
        let module_key = (key.texgen, key.projection, key.baked);
        if (key.texgen > 0 || key.projection > 0 || key.baked) && !self.modules.contains_key(&module_key) {
            let source = scene_shader_source_for(key.texgen, key.projection, key.baked);
            let module = self.gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("scene.wgsl+texgen/shadow"), source: wgpu::ShaderSource::Wgsl(source.into()) });
            self.modules.insert(module_key, module);
        }
        if group2 > 0 || key.cube {
            let state = self.projection.get_or_insert_with(|| crate::projection_gpu::State::new(&self.gpu.device));
            self.extra_layouts.entry((group1, key.cube, group2)).or_insert_with(|| {
                let g1 = match group1 {
                    0 => None,
                    _ if key.cube => Some(&state.cube_layout),
                    2 => Some(&self.rip_layout),
                    3 => Some(&self.sat_layout),
                    4 => Some(&self.stages_layout),
                    _ => Some(&self.texture_layout),
                };
                let g2 = match group2 {
                    0 => None,
                    1 => Some(&state.texgen_layout),
                    2 => Some(&state.projection_layout),
                    3 => Some(&state.slots_texgen_layout),
                    _ => Some(&state.slots_projection_layout),
                };
                let groups: Vec<Option<&wgpu::BindGroupLayout>> = if g2.is_some() { vec![Some(&self.frame_layout), g1, g2] } else { vec![Some(&self.frame_layout), g1] };
                self.gpu.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("texgen/projection"), bind_group_layouts: &groups, immediate_size: 0 })
            });
        }
        let module = self.modules.get(&module_key).unwrap_or(&self.module);
        let bake_attributes = wgpu::vertex_attr_array![4 => Float32x3];
        let mut buffers = vec![Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<Vertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })];
        if key.baked {
            buffers.push(Some(wgpu::VertexBufferLayout { array_stride: 12, step_mode: wgpu::VertexStepMode::Vertex, attributes: &bake_attributes }));
        }
        let pipeline = self.gpu.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&label),
            layout: Some(match (group1, key.cube, group2) {
                _ if key.stages && group2 == 0 => &self.stages_pipeline_layout,
                _ if key.mirror => &self.textured_layout,
                _ if key.environment => &self.environment_pipeline_layout,
                (_, true, _) | (_, _, 1..) => &self.extra_layouts[&(group1, key.cube, group2)],
                (0, _, _) => &self.plain_layout,
                (2, _, _) => &self.rip_pipeline_layout,
                (3, _, _) => &self.sat_pipeline_layout,
                _ => &self.textured_layout,
            }),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some(if key.baked { "vs_baked" } else { "vs_main" }),
                compilation_options: options.clone(),
                buffers: &buffers,
            },
            primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth_format(pkey.depth_format),
                depth_write_enabled: Some(pkey.depth_write),
                depth_compare: Some(compare(pkey.depth_compare)),
                stencil: stencil_state(pkey.stencil),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState { count: samples, mask: !0, alpha_to_coverage_enabled: alpha_to_coverage },
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(entry_point(&key)),
                compilation_options: options,
                targets: &[Some(wgpu::ColorTargetState {
                    format: TARGET_FORMAT,
                    blend: pkey.blend.map(|(color, alpha)| wgpu::BlendState { color: blend_component(color), alpha: blend_component(alpha) }),
                    // Marking the stencil draws nothing else.
                    write_mask: if pkey.stencil == StencilUse::Mark { wgpu::ColorWrites::empty() } else { wgpu::ColorWrites::ALL },
                })],
            }),
            multiview_mask: None,
            cache: self.pipeline_cache.as_ref().map(|(c, _)| c),
        });
        self.pipelines.insert(pkey, pipeline);
        self.counters.pipelines_compiled += 1;
        true
    }

    fn ensure_sampler(&mut self, scene_sampler: &Sampler) -> (String, bool) {
        let s = &gpu_sampler(scene_sampler);
        let key = serde_json::to_string(s).expect("serialisable");
        if self.samplers.contains_key(&key) {
            return (key, true);
        }
        let uses_border = s.address_mode_u == AddressMode::ClampToBorder || s.address_mode_v == AddressMode::ClampToBorder;
        let sampler = self.gpu.device.create_sampler(&wgpu::SamplerDescriptor {
            label: None,
            address_mode_u: address(s.address_mode_u),
            address_mode_v: address(s.address_mode_v),
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: filter(s.mag_filter),
            min_filter: filter(s.min_filter),
            mipmap_filter: mip_filter(s.mipmap_filter),
            lod_min_clamp: s.lod_min_clamp,
            lod_max_clamp: s.lod_max_clamp,
            compare: None,
            anisotropy_clamp: s.max_anisotropy,
            border_color: uses_border.then(|| border(s.border_color)),
        });
        self.samplers.insert(key.clone(), sampler);
        (key, false)
    }

    /// Upload a texture (with its mip chain, made as `mips` says) unless the same source is
    /// cached; a new chain comes with its report (pass, transient resources, time).
    fn ensure_texture(&mut self, name: &str, t: &crate::render::PreparedTexture, mips: Option<(MipKernel, MipGeneration)>, bc1: Option<Bc1Mode>) -> Result<(String, bool, Option<crate::mipgen::MipReport>), Failure> {
        // The same file read as sRGB or as linear values is two different GPU textures.
        let key = format!("{}:srgb={}:mips={}:bc1={bc1:?}", t.key, t.srgb, mips.map_or("none".into(), |(k, g)| format!("{k:?}/{g:?}")));
        if self.textures.contains_key(&key) {
            return Ok((key, true, None));
        }
        if t.key.starts_with("cube:") {
            let (texture, view, record) = crate::projection_gpu::upload_cube(&self.gpu, name, t);
            self.textures.insert(key.clone(), CachedTexture { _texture: texture, view, record });
            self.counters.textures_uploaded += 1;
            return Ok((key, false, None));
        }
        let up = match bc1 {
            Some(mode) => crate::upload::upload_bc1(&self.gpu, name, &t.image, t.srgb, mips.map(|(k, _)| k), mode)?,
            None => crate::mipgen::upload(&self.gpu, &mut self.mipgen, name, &t.image, t.srgb, mips)?,
        };
        // A service sees many textures: keep at most ~1 GiB of them on the GPU.
        let cached: u64 = self.textures.values().filter_map(|t| t.record["bytes"].as_u64()).sum();
        if cached + up.record["bytes"].as_u64().unwrap_or(0) > 1 << 30 {
            self.textures.clear();
        }
        let view = up.texture.create_view(&wgpu::TextureViewDescriptor::default());
        self.textures.insert(key.clone(), CachedTexture { _texture: up.texture, view, record: up.record });
        self.counters.textures_uploaded += 1;
        Ok((key, false, up.report))
    }

    /// Build and upload a texture's RIP-map atlas unless the same source is cached.
    fn ensure_ripmap(&mut self, name: &str, t: &crate::render::PreparedTexture) -> (String, bool) {
        let key = format!("{}:srgb={}:ripmap", t.key, t.srgb);
        if self.ripmaps.contains_key(&key) {
            return (key, true);
        }
        let atlas = texture::ripmap_atlas(&t.image, t.srgb);
        let label = format!("{name} ripmap");
        let desc = wgpu::TextureDescriptor {
            label: Some(&label),
            size: wgpu::Extent3d { width: atlas.width, height: atlas.height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: if t.srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        };
        let tex = self.gpu.device.create_texture(&desc);
        self.gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            &atlas.texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * atlas.width), rows_per_image: Some(atlas.height) },
            desc.size,
        );
        let view = tex.create_view(&wgpu::TextureViewDescriptor::default());
        let record = texture_record(&label, "ripmap atlas", &desc);
        if self.ripmaps.len() >= 16 {
            self.ripmaps.clear();
        }
        self.ripmaps.insert(key.clone(), CachedTexture { _texture: tex, view, record });
        (key, false)
    }

    /// Build a texture's summed-area table on the GPU (summed_area.wgsl) unless cached. The
    /// texture must already be uploaded under `texture_key`. Returns (key, reused, build ms).
    fn ensure_sat(&mut self, name: &str, texture_key: &str, t: &crate::render::PreparedTexture) -> Result<(String, bool, f64), Failure> {
        // Built from the GPU texture, so a BC1 texture's table is of its decoded texels.
        let bc1 = texture_key.split(":bc1=").nth(1).unwrap_or("None");
        let key = format!("{}:srgb={}:sat:bc1={bc1}", t.key, t.srgb);
        if self.sats.contains_key(&key) {
            return Ok((key, true, 0.0));
        }
        let started = Instant::now();
        let device = &self.gpu.device;
        let (w, h) = (t.image.width as u64, t.image.height as u64);
        let bytes = (w + 1) * (h + 1) * 32;
        let limit = device.limits().max_storage_buffer_binding_size as u64;
        if bytes > limit {
            return Err(Failure::Device(format!("the summed-area table of \"{name}\" needs {bytes} bytes; the device binds at most {limit}")));
        }
        let (layout, rows, columns) = self.sat_build.get_or_insert_with(|| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("summed_area.wgsl"), source: wgpu::ShaderSource::Wgsl(SUMMED_AREA_WGSL.into()) });
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("summed-area build"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: true }, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false },
                        count: None,
                    },
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: false }, has_dynamic_offset: false, min_binding_size: None },
                        count: None,
                    },
                ],
            });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("summed-area build"), bind_group_layouts: &[Some(&layout)], immediate_size: 0 });
            let pipeline = |entry| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: Some(entry), layout: Some(&pl), module: &module, entry_point: Some(entry), compilation_options: Default::default(), cache: None })
            };
            (layout.clone(), pipeline("rows"), pipeline("columns"))
        });
        let buffer = device.create_buffer(&wgpu::BufferDescriptor { label: Some("summed-area table"), size: bytes, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("summed-area build"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&self.textures[texture_key].view) },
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
        self.gpu.queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
        let record = json!({"kind": "buffer", "role": "summed-area table", "label": format!("{name} summed-area table"), "bytes": bytes});
        if self.sats.len() >= 8 {
            self.sats.clear();
        }
        self.sats.insert(key.clone(), (buffer, record));
        Ok((key, false, started.elapsed().as_secs_f64() * 1000.0))
    }

    /// The colour target and readback buffer for the size (and the depth target when `depth`),
    /// with their records in the order the stats list them, each marked reused or not.
    fn ensure_targets(&mut self, width: u32, height: u32, depth: bool) -> Vec<(serde_json::Value, bool)> {
        let reused = self.targets.contains_key(&(width, height));
        if !reused {
            self.make_targets(width, height);
        }
        let t = self.targets.get_mut(&(width, height)).expect("made above");
        let depth_reused = t.depth.is_some();
        if depth && !depth_reused {
            let desc = wgpu::TextureDescriptor {
                label: Some("depth target"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            };
            t.depth = Some((self.gpu.device.create_texture(&desc), texture_record("depth target", "render target", &desc)));
        }
        let mut out = vec![(t.records[0].clone(), reused)];
        if depth {
            out.push((t.depth.as_ref().expect("made above").1.clone(), depth_reused));
        }
        out.push((t.records[1].clone(), reused));
        out
    }

    /// A texture for each of the frame graph's textures beyond the colour and depth targets,
    /// from the pool where one of the same format, size and usage is kept; `None` for the
    /// colour and depth targets' own. Returns each with whether it was reused.
    fn ensure_extra_targets(&mut self, graph: &Graph) -> Vec<Option<(usize, bool)>> {
        // Keep a few only; a sweep over sizes would otherwise pile them up.
        if self.target_pool.len() > 8 {
            self.target_pool.clear();
        }
        let device = &self.gpu.device;
        let mut taken = vec![false; self.target_pool.len()];
        let mut out = Vec::new();
        for serves in &graph.textures {
            if serves[0] < 2 {
                out.push(None);
                continue;
            }
            let t = &graph.targets[serves[0]];
            if let Some(i) = (0..self.target_pool.len()).find(|&i| !taken[i] && self.target_pool[i].key == t.key()) {
                taken[i] = true;
                out.push(Some((i, true)));
                continue;
            }
            let (format, mut usage) = match t.format {
                TargetFormat::Colour => (TARGET_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT),
                TargetFormat::Depth(d) => (depth_format(d), wgpu::TextureUsages::RENDER_ATTACHMENT),
            };
            if t.sampled {
                usage |= wgpu::TextureUsages::TEXTURE_BINDING;
            }
            let desc = wgpu::TextureDescriptor {
                label: Some(t.name),
                size: wgpu::Extent3d { width: t.width, height: t.height, depth_or_array_layers: t.layers },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            };
            self.target_pool.push(PooledTarget { key: t.key(), texture: device.create_texture(&desc), record: texture_record(t.name, "render target", &desc) });
            taken.push(true);
            out.push(Some((self.target_pool.len() - 1, false)));
        }
        out
    }

    fn make_targets(&mut self, width: u32, height: u32) {
        let device = &self.gpu.device;
        let colour_desc = wgpu::TextureDescriptor {
            label: Some("colour target"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        };
        let bytes_per_row = (width * 8).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback_bytes = bytes_per_row as u64 * height as u64;
        let targets = Targets {
            colour: device.create_texture(&colour_desc),
            depth: None,
            readback: device.create_buffer(&wgpu::BufferDescriptor { label: Some("readback"), size: readback_bytes, usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ, mapped_at_creation: false }),
            bytes_per_row,
            records: [texture_record("colour target", "render target", &colour_desc), buffer_record("readback", readback_bytes)],
        };
        // Keep targets for a few sizes only; a sweep over resolutions would otherwise pile up.
        if self.targets.len() >= 4 {
            self.targets.clear();
        }
        self.targets.insert((width, height), targets);
    }

    /// Check what only the device can say: sizes against its limits, features the scene uses.
    fn check_device(&self, file: &str, p: &Prepared, plan: &Plan) -> Result<(), Failure> {
        let max = self.gpu.device.limits().max_texture_dimension_2d;
        let mut problems = Vec::new();
        for (name, v) in [("width", p.scene.output.width), ("height", p.scene.output.height)] {
            if v > max {
                problems.push(Problem::new(format!("/output/{name}"), format!("{v} exceeds the device's limit of {max}")));
            }
        }
        let binding = self.gpu.device.limits().max_storage_buffer_binding_size as u64;
        for (name, needs) in &plan.textures {
            let img = &p.textures[name].image;
            let at = format!("/textures/{}", pointer_token(name));
            if img.width.max(img.height) > max {
                problems.push(Problem::new(at.clone(), format!("{}×{} exceeds the device's limit of {max}", img.width, img.height)));
            }
            // What a sampler method derives from the texture must fit the device too: bad
            // input (exit 2) rather than a device error.
            if needs.ripmap {
                let (aw, ah) = texture::ripmap_atlas_size(img.width, img.height);
                if aw.max(ah) > max {
                    problems.push(Problem::new(at.clone(), format!("its RIP-map atlas would be {aw}×{ah}, over the device's limit of {max}")));
                }
            }
            if needs.summed_area {
                let bytes = (img.width as u64 + 1) * (img.height as u64 + 1) * 32;
                if bytes > binding {
                    problems.push(Problem::new(at.clone(), format!("its summed-area table would need {bytes} bytes; the device binds at most {binding}")));
                }
            }
        }
        for (name, m) in &p.scene.materials {
            if let Some(EnvironmentSource::Static { faces }) = m.environment.as_ref().map(|e| &e.source).filter(|_| plan.materials.contains(name)) {
                let img = |f: &String| (p.textures[f].image.width, p.textures[f].image.height, p.textures[f].srgb);
                let first = img(&faces[0]);
                for (i, f) in faces.iter().enumerate() {
                    let (w, h, srgb) = img(f);
                    if w != h || (w, h, srgb) != first {
                        problems.push(Problem::new(format!("/materials/{}/environment/source/static/faces/{i}", pointer_token(name)), format!("cube faces are square, of one size and one colour space; \"{f}\" is {w}×{h} (srgb {srgb}), face 0 {}×{} (srgb {})", first.0, first.1, first.2)));
                    }
                }
            }
        }
        if !problems.is_empty() {
            return Err(Failure::BadInput { file: file.to_owned(), problems });
        }
        let border_used = plan.samplers.iter().any(|s| {
            let s = &p.scene.samplers[s];
            s.address_mode_u == AddressMode::ClampToBorder || s.address_mode_v == AddressMode::ClampToBorder
        });
        if border_used && !self.gpu.has(wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER) {
            return Err(Failure::Device(format!("{} does not support clamp_to_border", self.gpu.info.name)));
        }
        let aa_at = "/output/antialiasing";
        match p.scene.output.antialiasing {
            Antialiasing::Msaa { samples } => {
                let offered = crate::gpu::msaa_sample_counts(&self.gpu.adapter);
                if !offered.contains(&samples) {
                    let list: Vec<String> = offered.iter().map(u32::to_string).collect();
                    let msg = format!("{} offers no {samples}× multisampling of the render target (it offers: {})", self.gpu.info.name, if list.is_empty() { "none".into() } else { list.join(", ") });
                    return Err(Failure::BadInput { file: file.to_owned(), problems: vec![Problem::new(format!("{aa_at}/samples"), msg)] });
                }
            }
            Antialiasing::Ssaa { factor, .. } => {
                let layers = self.gpu.device.limits().max_texture_array_layers;
                if factor * factor > layers {
                    let msg = format!("{factor}² sample layers exceed the device's limit of {layers} texture array layers");
                    return Err(Failure::BadInput { file: file.to_owned(), problems: vec![Problem::new(format!("{aa_at}/factor"), msg)] });
                }
            }
            _ => {}
        }
        let compressed = plan.textures.keys().any(|t| p.scene.textures.get(t).is_some_and(|t| t.compression == Compression::Bc1));
        if compressed && !self.gpu.has(wgpu::Features::TEXTURE_COMPRESSION_BC) {
            return Err(Failure::Device(format!("{} does not support BC texture compression", self.gpu.info.name)));
        }
        Ok(())
    }

    /// Render `p`: upload what is not cached, draw the main pass `frames` times (timing each),
    /// read the last frame back.
    ///
    /// A device lost at any point ends the request with that error (and not with whatever
    /// failed next on the dead device); every later request on this engine fails the same
    /// way, so a service drops the engine and makes a new one.
    pub fn render(&mut self, file: &str, p: &Prepared, phases: &mut Phases, frames: u32) -> Result<Rendered, Failure> {
        if let Some(lost) = self.gpu.lost() {
            return Err(lost);
        }
        let r = self.render_frames(file, p, phases, frames);
        match self.gpu.lost() {
            Some(lost) => Err(lost),
            None => r,
        }
    }

    /// A request's phases in order; each phase's method says what it makes. The stats ledger
    /// lists resources in the order the phases add them.
    fn render_frames(&mut self, file: &str, p: &Prepared, phases: &mut Phases, frames: u32) -> Result<Rendered, Failure> {
        // Supersampling draws each sample with the samplers' LOD bias lowered (aa::sample_scene).
        let sample_scene = crate::aa::sample_scene(&p.scene);
        let scene = sample_scene.as_ref().unwrap_or(&p.scene);
        let plan = Plan::of(scene);
        self.check_device(file, p, &plan)?;
        let r = Request::new(p, scene, plan, frames);
        let mut ledger = Ledger::default();
        let compiled_before = self.counters.pipelines_compiled;

        let (keys, geometry) = phases.time("upload", || -> Result<_, Failure> {
            let keys = self.upload_textures(&r, &mut ledger)?;
            Ok((keys, self.upload_geometry(&r, &mut ledger)))
        })?;

        let alpha_to_coverage = r.samples > 1 && r.plan.materials.iter().any(|m| scene.materials.get(m).is_some_and(|m| m.alpha_to_coverage));
        let coverage_measured = alpha_to_coverage && !self.coverage_offsets.contains_key(&r.samples);
        phases.time("pipelines", || self.ensure_frame_pipelines(&r, coverage_measured))?;
        let compiled = self.counters.pipelines_compiled - compiled_before;
        if compiled > 0 {
            self.save_pipeline_cache();
        }

        let extra_textures = self.ensure_frame_targets(&r, &mut ledger);
        let groups = self.bind_groups(&r, &keys, &geometry, &extra_textures, &mut ledger);
        let (group2, depth_compiled) = self.projection_frame(&r, &geometry, phases, &mut ledger)?;
        self.counters.pipelines_compiled += depth_compiled;
        let depth_passes = group2.as_ref().is_some_and(|g| g.has_depth_passes());

        // Two timestamps per timed pass (the graph's passes, the main pass's sample renders
        // counted as one, then each post-process pass) of each of the last `timed` frames (a
        // query set holds at most QUERY_SET_MAX_QUERIES).
        let timed_passes = r.graph.passes.len() as u32 + r.posts.len() as u32;
        let timed = r.frames.min(wgpu::QUERY_SET_MAX_QUERIES / (2 * timed_passes));
        let device = &self.gpu.device;
        let shadow_queries = (self.gpu.timestamps && depth_passes).then(|| Timestamps::new(device, "shadow ", 2 * r.frames, &mut ledger));
        let queries = self.gpu.timestamps.then(|| Timestamps::new(device, "", 2 * timed * timed_passes, &mut ledger));

        let aa_targets = self.aa_targets.get(&(r.width, r.height, r.antialiasing));
        let views = self.views(&r, &extra_textures);
        let resources = FrameResources {
            geometry: &geometry,
            groups: &groups,
            group2: group2.as_ref(),
            mains: main_attachments(&r.antialiasing, &views, aa_targets),
            views: &views,
            aa_targets,
            queries: queries.as_ref(),
            shadow_queries: shadow_queries.as_ref(),
            timed_passes,
            first_timed: r.frames - timed,
            align: device.limits().min_uniform_buffer_offset_alignment as u64,
        };
        let frame_wall_ms = phases.time("render", || self.draw_frames(&r, &resources))?;
        let linear = phases.time("readback", || self.read_image(&r))?;
        let timings = Timings {
            frame_wall_ms,
            // Per timed frame, each timed pass's milliseconds.
            pass_ms: queries.as_ref().map(|q| q.read_ms(&self.gpu)).transpose()?.map(|ms| ms.chunks_exact(timed_passes as usize).map(<[f64]>::to_vec).collect()),
            shadow_ms: shadow_queries.as_ref().map(|q| q.read_ms(&self.gpu)).transpose()?,
        };
        self.gpu.take_errors()?;
        self.counters.frames += r.frames as u64;

        // Passes that built cached resources for this frame (GPU mip chains, then summed-area
        // tables), then the frame's own.
        let mut passes = keys.mip_passes;
        passes.extend(keys.sat_passes);
        passes.extend(pass_records(&r, group2.as_ref(), &timings));
        let mut stats = self.stats(&r, passes, &ledger, &timings, compiled);
        // The chains made for this frame (GPU or CPU), with their wall times.
        stats["mip_generation"] = json!(keys.mip_made);
        if !matches!(r.antialiasing, Antialiasing::None {}) {
            stats["antialiasing"] = json!(r.antialiasing);
            if alpha_to_coverage {
                stats["alpha_to_coverage"] = json!({"coverage_offset": self.coverage_offsets[&r.samples], "measured_now": coverage_measured});
            }
            // With post-process passes, each pass's median over the timed frames too.
            if let (Some(f), false) = (&timings.pass_ms, r.posts.is_empty()) {
                let names = std::iter::once("main").chain(r.posts.iter().map(|p| p.name()));
                stats["frames"]["median_pass_gpu_ms"] = names.enumerate().map(|(i, n)| (n.to_owned(), json!(median(&f.iter().map(|p| p[i]).collect::<Vec<_>>())))).collect::<serde_json::Map<_, _>>().into();
            }
        }
        if depth_passes {
            // The depth passes' pipelines (one per slope-scaled bias), beside the main pass's.
            stats["depth_pipelines_compiled"] = json!(depth_compiled);
        }
        Ok(Rendered { width: r.width, height: r.height, linear, stats })
    }

    /// Textures (with their mip chains, rip-maps and summed-area tables) and samplers: from
    /// the caches, or made now and cached for later requests.
    fn upload_textures(&mut self, r: &Request, ledger: &mut Ledger) -> Result<TextureKeys, Failure> {
        let (p, scene) = (r.p, r.scene);
        let mut keys = TextureKeys::default();
        for (name, needs) in &r.plan.textures {
            let how = scene.textures.get(name).map_or(Default::default(), |t| (t.mip_kernel, t.mip_generation));
            let bc1 = scene.textures.get(name).and_then(|t| (t.compression == Compression::Bc1).then(|| t.bc1_mode.unwrap_or_default()));
            let (key, reused, report) = self.ensure_texture(name, &p.textures[name], needs.mips.then_some(how), bc1)?;
            let mut record = self.textures[&key].record.clone();
            record["label"] = json!(name);
            ledger.add(record, reused);
            if let Some(mut r) = report {
                r.generation["texture"] = json!(name);
                if let Some(mut pass) = r.pass {
                    pass["texture"] = json!(name);
                    keys.mip_passes.push(pass);
                }
                keys.mip_made.push(r.generation);
            }
            keys.textures.insert(name.clone(), key);
            if needs.ripmap {
                let (key, reused) = self.ensure_ripmap(name, &p.textures[name]);
                ledger.add(self.ripmaps[&key].record.clone(), reused);
                keys.ripmaps.insert(name.clone(), key);
            }
            if needs.summed_area {
                let texture_key = keys.textures[name].clone();
                let (key, reused, ms) = self.ensure_sat(name, &texture_key, &p.textures[name])?;
                ledger.add(self.sats[&key].1.clone(), reused);
                if !reused {
                    keys.sat_passes.push(json!({"name": "summed_area", "kind": "compute", "texture": name, "gpu_time_ms": null, "wall_ms": ms}));
                }
                keys.sats.insert(name.clone(), key);
            }
        }
        for name in &r.plan.samplers {
            let (key, reused) = self.ensure_sampler(&scene.samplers[name]);
            ledger.add(json!({"kind": "sampler", "label": name, "bytes": 0}), reused);
            keys.samplers.insert(name.clone(), key);
        }
        Ok(keys)
    }

    /// This request's meshes, instances and uniforms, made for it every time (they are the
    /// scene's, and cheap next to textures).
    fn upload_geometry(&self, r: &Request, ledger: &mut Ledger) -> Geometry {
        let (p, scene) = (r.p, r.scene);
        // All batches share one vertex and one index buffer; instances are in batch order.
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut instances: Vec<InstanceData> = Vec::new();
        let mut draws = Vec::new();
        for b in &p.batches {
            let first = instances.len() as u32;
            match r.graph.billboard {
                Some((bb, model)) if std::ptr::eq(b, &p.batches[bb]) => instances.push(InstanceData::of_matrix(model)),
                _ => instances.extend(b.objects.iter().map(|&i| instance_data(&scene.objects[i]))),
            }
            draws.push((indices.len() as u32..(indices.len() + b.mesh.indices.len()) as u32, vertices.len() as i32, first..instances.len() as u32));
            vertices.extend(&b.mesh.vertices);
            indices.extend(&b.mesh.indices);
        }
        // The bake's attributes, vertex for vertex alongside `vertices` (zero for batches
        // that do not read them), only when a batch has them.
        let bake_attributes: Option<Vec<[f32; 3]>> = p.batches.iter().any(|b| b.bake_attributes.is_some()).then(|| {
            p.batches.iter().flat_map(|b| b.bake_attributes.clone().unwrap_or_else(|| vec![[0.0; 3]; b.mesh.vertices.len()])).collect()
        });
        let gpu = &self.gpu;
        let mut buffer = |label: &str, contents: &[u8], usage| {
            ledger.add(buffer_record(label, contents.len() as u64), false);
            buffer_with(gpu, label, contents, usage)
        };
        let vertex_buffer = (!vertices.is_empty()).then(|| buffer("vertices", bytemuck::cast_slice(&vertices), wgpu::BufferUsages::VERTEX));
        let index_buffer = (!indices.is_empty()).then(|| buffer("indices", bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX));
        let bake_buffer = bake_attributes.map(|a| buffer("bake attributes", bytemuck::cast_slice(&a), wgpu::BufferUsages::VERTEX));
        // A scene without objects still binds one (unused) instance.
        let instances = if instances.is_empty() { vec![InstanceData::zeroed()] } else { instances };
        let instance_buffer = buffer("instances", bytemuck::cast_slice(&instances), wgpu::BufferUsages::STORAGE);
        // Supersampling: one frame-uniform slot per sample, its camera shifted to the sample.
        let frame = frame_uniform(scene);
        let frame_bytes = if r.positions.is_empty() {
            bytemuck::bytes_of(&frame).to_vec()
        } else {
            let slot = self.uniform_slot(std::mem::size_of::<FrameUniform>()) as usize;
            let mut bytes = vec![0u8; slot * r.positions.len()];
            let view_proj = glam::Mat4::from_cols_array_2d(&frame.view_proj);
            for (k, s) in r.positions.iter().enumerate() {
                let mut f = frame;
                f.view_proj = crate::aa::jittered(view_proj, *s, r.width, r.height).to_cols_array_2d();
                bytes[k * slot..][..std::mem::size_of::<FrameUniform>()].copy_from_slice(bytemuck::bytes_of(&f));
            }
            bytes
        };
        let frame_buffer = buffer("frame uniforms", &frame_bytes, wgpu::BufferUsages::UNIFORM);
        // One material slot per batch at the device's dynamic-offset alignment.
        let material_stride = self.uniform_slot(std::mem::size_of::<MaterialUniform>());
        let mut material_bytes = vec![0u8; (material_stride * p.batches.len().max(1) as u64) as usize];
        for (i, b) in p.batches.iter().enumerate() {
            let m = &scene.materials[&b.material];
            let sampler = m.base_color_texture.as_ref().map(|t| &scene.samplers[&t.sampler]);
            // A billboard shows its impostor texture as it is: unlit, white.
            let u = if b.billboard { material_uniform(&billboard_material(), None) } else { material_uniform(m, sampler) };
            material_bytes[i * material_stride as usize..][..std::mem::size_of::<MaterialUniform>()].copy_from_slice(bytemuck::bytes_of(&u));
        }
        let material_buffer = buffer("material uniforms", &material_bytes, wgpu::BufferUsages::UNIFORM);
        Geometry { vertex_buffer, index_buffer, bake_buffer, draws, frame_buffer, material_buffer, instance_buffer, material_stride }
    }

    /// Bytes a uniform of `size` takes in a buffer of several bound at dynamic offsets.
    fn uniform_slot(&self, size: usize) -> u64 {
        (size as u64).next_multiple_of(self.gpu.device.limits().min_uniform_buffer_offset_alignment as u64)
    }

    /// The graph's and the post-process passes' pipelines, compiled unless cached, and
    /// alpha-to-coverage's offset for this sample count when `measure_coverage` (not yet
    /// measured).
    fn ensure_frame_pipelines(&mut self, r: &Request, measure_coverage: bool) -> Result<(), Failure> {
        if measure_coverage {
            let offset = crate::aa::measure_coverage_offset(&self.gpu, r.samples)?;
            self.coverage_offsets.insert(r.samples, offset);
        }
        for key in r.graph.pipelines() {
            self.ensure_pipeline(key);
        }
        if !r.posts.is_empty() {
            let cache = self.pipeline_cache.as_ref().map(|(c, _)| c);
            let post = self.post.get_or_insert_with(|| crate::aa::PostPipelines::new(&self.gpu.device));
            for &pass in r.posts {
                if post.ensure(&self.gpu.device, pass, cache) {
                    self.counters.pipelines_compiled += 1;
                }
            }
        }
        Ok(())
    }

    /// The colour and depth targets, the graph's other targets and antialiasing's, from the
    /// pools or made now. Returns, per texture of the graph, its pooled target (none for the
    /// colour and depth targets).
    fn ensure_frame_targets(&mut self, r: &Request, ledger: &mut Ledger) -> Vec<Option<(usize, bool)>> {
        let (width, height, graph) = (r.width, r.height, &r.graph);
        for (record, reused) in self.ensure_targets(width, height, r.samples == 1) {
            ledger.add(record, reused);
        }
        // The frame graph's other targets.
        let extra_textures = self.ensure_extra_targets(graph);
        for (serves, extra) in graph.textures.iter().zip(&extra_textures) {
            if let Some((i, reused)) = extra {
                let mut record = self.target_pool[*i].record.clone();
                record["label"] = json!(graph.targets[serves[0]].name);
                if serves.len() > 1 {
                    record["targets"] = json!(serves.iter().map(|&t| graph.targets[t].name).collect::<Vec<_>>());
                }
                ledger.add(record, *reused);
            }
        }
        if !matches!(r.antialiasing, Antialiasing::None {}) {
            let key = (width, height, r.antialiasing);
            let reused = self.aa_targets.contains_key(&key);
            if !reused {
                // Keep the extra targets of a few sizes and methods only.
                if self.aa_targets.len() >= 4 {
                    self.aa_targets.clear();
                }
                self.aa_targets.insert(key, crate::aa::Targets::new(&self.gpu.device, width, height, &r.antialiasing, DEPTH_FORMAT));
            }
            for rec in &self.aa_targets[&key].records {
                ledger.add(rec.clone(), reused);
            }
        }
        extra_textures
    }

    /// A graph target's texture: the colour and depth targets' own, or the pool's.
    fn target_texture(&self, r: &Request, extra_textures: &[Option<(usize, bool)>], t: usize) -> &wgpu::Texture {
        let targets = &self.targets[&(r.width, r.height)];
        match t {
            0 => &targets.colour,
            1 => &targets.depth.as_ref().expect("a depth target").0,
            _ => &self.target_pool[extra_textures[r.graph.physical[t]].expect("a pooled target").0].texture,
        }
    }

    /// Every bind group the draws use, made for this request (what they bind is cached or the
    /// request's own).
    fn bind_groups(&self, r: &Request, keys: &TextureKeys, geometry: &Geometry, extra_textures: &[Option<(usize, bool)>], ledger: &mut Ledger) -> BindGroups {
        let frame_slot = self.uniform_slot(std::mem::size_of::<FrameUniform>());
        let camera = (0..r.positions.len().max(1) as u64)
            .map(|k| {
                let frame = wgpu::BufferBinding { buffer: &geometry.frame_buffer, offset: k * frame_slot, size: wgpu::BufferSize::new(std::mem::size_of::<FrameUniform>() as u64) };
                self.frame_group("frame+material+instances", wgpu::BindingResource::Buffer(frame), geometry)
            })
            .collect();
        // The reflected camera's uniforms, only for a mirror.
        let reflected = r.graph.reflected.map(|view| self.view_group(r.scene, geometry, view, "reflected frame uniforms", "reflected frame", ledger));
        // Each face's camera of a dynamic environment map.
        let faces = r.graph.faces.iter().enumerate().map(|(i, &view)| self.view_group(r.scene, geometry, view, &format!("environment face {i} frame uniforms"), "environment face", ledger)).collect();
        let textures = self.texture_groups(r, keys);
        let stages = self.stage_groups(r, keys, ledger);
        let mirror = self.sampled_target_group(r, extra_textures, "mirror texture", ledger);
        let impostor = self.sampled_target_group(r, extra_textures, "impostor texture", ledger);
        let capture = r.graph.capture.map(|view| self.view_group(r.scene, geometry, view, "impostor frame uniforms", "impostor capture", ledger));
        let environment = self.environment_group(r, extra_textures, ledger);
        BindGroups { camera, reflected, faces, capture, textures, stages, mirror, impostor, environment }
    }

    /// Group 0: `frame` (the camera's uniforms), the material slots and the instances.
    fn frame_group(&self, label: &str, frame: wgpu::BindingResource, geometry: &Geometry) -> wgpu::BindGroup {
        self.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &self.frame_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding { buffer: &geometry.material_buffer, offset: 0, size: wgpu::BufferSize::new(std::mem::size_of::<MaterialUniform>() as u64) }),
                },
                wgpu::BindGroupEntry { binding: 2, resource: geometry.instance_buffer.as_entire_binding() },
            ],
        })
    }

    /// Group 0 seen from another camera (`view`: its view-projection matrix and eye), with its
    /// own uniform buffer.
    fn view_group(&self, scene: &Scene, geometry: &Geometry, (view_proj, eye): (glam::Mat4, glam::Vec3), buffer_label: &str, label: &str, ledger: &mut Ledger) -> wgpu::BindGroup {
        let mut u = frame_uniform(scene);
        u.view_proj = view_proj.to_cols_array_2d();
        u.eye = [eye.x, eye.y, eye.z, 1.0];
        ledger.add(buffer_record(buffer_label, std::mem::size_of::<FrameUniform>() as u64), false);
        let buffer = buffer_with(&self.gpu, buffer_label, bytemuck::bytes_of(&u), wgpu::BufferUsages::UNIFORM);
        self.frame_group(label, buffer.as_entire_binding(), geometry)
    }

    /// One texture bind group per (texture, sampler) pair in use.
    fn texture_groups(&self, r: &Request, keys: &TextureKeys) -> BTreeMap<(String, String), wgpu::BindGroup> {
        let scene = r.scene;
        let mut texture_groups = BTreeMap::new();
        for name in &r.plan.materials {
            if let Some(tu) = scene.materials.get(name).and_then(|m| m.base_color_texture.as_ref()) {
                texture_groups.entry((tu.texture.clone(), tu.sampler.clone())).or_insert_with(|| {
                    let mut entries = vec![
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&self.textures[&keys.textures[&tu.texture]].view) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.samplers[&keys.samplers[&tu.sampler]]) },
                    ];
                    let cube = crate::projection::is_cube(scene, &tu.texture);
                    if cube {
                        entries[0].binding = 4;
                    }
                    let layout = match scene.samplers[&tu.sampler].method {
                        _ if cube => &self.projection.as_ref().expect("made with the cube pipeline").cube_layout,
                        SamplerMethod::Ripmap => {
                            entries.push(wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&self.ripmaps[&keys.ripmaps[&tu.texture]].view) });
                            &self.rip_layout
                        }
                        SamplerMethod::SummedArea => {
                            entries.push(wgpu::BindGroupEntry { binding: 3, resource: self.sats[&keys.sats[&tu.texture]].0.as_entire_binding() });
                            &self.sat_layout
                        }
                        _ => &self.texture_layout,
                    };
                    self.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&tu.texture), layout, entries: &entries })
                });
            }
        }
        texture_groups
    }

    /// Materials with combiner stages: their texture slots (a 1×1 texture and a plain
    /// sampler in the empty ones) and their stage uniforms.
    fn stage_groups(&self, r: &Request, keys: &TextureKeys, ledger: &mut Ledger) -> BTreeMap<String, wgpu::BindGroup> {
        let (scene, device) = (r.scene, &self.gpu.device);
        let stage_materials: Vec<&String> = r.plan.materials.iter().filter(|m| scene.materials.get(*m).is_some_and(|m| !m.stages.is_empty())).collect();
        let empty_slot = stage_materials.iter().any(|m| scene.materials[*m].textures.len() < crate::limits::MAX_TEXTURE_SLOTS).then(|| {
            let desc = wgpu::TextureDescriptor {
                label: Some("empty texture slot"),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            };
            let tex = device.create_texture(&desc);
            self.gpu.queue.write_texture(tex.as_image_copy(), &[255; 4], wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4), rows_per_image: None }, desc.size);
            ledger.add(texture_record("empty texture slot", "texture slot", &desc), false);
            ledger.add(json!({"kind": "sampler", "label": "empty slot sampler", "bytes": 0}), false);
            (tex.create_view(&Default::default()), device.create_sampler(&Default::default()))
        });
        let mut stage_groups = BTreeMap::new();
        for name in stage_materials {
            let m = &scene.materials[name];
            let label = format!("stage uniforms: {name}");
            ledger.add(buffer_record(&label, std::mem::size_of::<StageUniform>() as u64), false);
            let uniforms = buffer_with(&self.gpu, &label, bytemuck::bytes_of(&stage_uniform(m)), wgpu::BufferUsages::UNIFORM);
            let mut entries = Vec::new();
            for i in 0..crate::limits::MAX_TEXTURE_SLOTS {
                let (view, sampler) = match m.textures.get(i) {
                    Some(tu) => (&self.textures[&keys.textures[&tu.texture]].view, &self.samplers[&keys.samplers[&tu.sampler]]),
                    None => {
                        let (v, s) = empty_slot.as_ref().expect("made for materials with empty slots");
                        (v, s)
                    }
                };
                entries.push(wgpu::BindGroupEntry { binding: 4 + i as u32, resource: wgpu::BindingResource::TextureView(view) });
                entries.push(wgpu::BindGroupEntry { binding: 8 + i as u32, resource: wgpu::BindingResource::Sampler(sampler) });
            }
            entries.push(wgpu::BindGroupEntry { binding: 12, resource: uniforms.as_entire_binding() });
            stage_groups.insert(name.clone(), device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&label), layout: &self.stages_layout, entries: &entries }));
        }
        stage_groups
    }

    /// A target read as a texture through a bilinear sampler: the render-to-texture mirror
    /// reads its reflection at its own pixel's position, a billboard its impostor image.
    fn sampled_target_group(&self, r: &Request, extra_textures: &[Option<(usize, bool)>], name: &str, ledger: &mut Ledger) -> Option<wgpu::BindGroup> {
        let device = &self.gpu.device;
        r.graph.targets.iter().position(|t| t.name == name).map(|t| {
            ledger.add(json!({"kind": "sampler", "label": format!("{name} sampler"), "bytes": 0}), false);
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor { mag_filter: wgpu::FilterMode::Linear, min_filter: wgpu::FilterMode::Linear, ..Default::default() });
            let view = self.target_texture(r, extra_textures, t).create_view(&Default::default());
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(name),
                layout: &self.texture_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) }, wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) }],
            })
        })
    }

    /// The environment cube of a shiny material: the dynamic one's target, or a static one
    /// made here from its six textures.
    fn environment_group(&self, r: &Request, extra_textures: &[Option<(usize, bool)>], ledger: &mut Ledger) -> Option<wgpu::BindGroup> {
        let (p, scene, device) = (r.p, r.scene, &self.gpu.device);
        r.plan.materials.iter().filter_map(|n| scene.materials[n].environment.as_ref()).next().map(|env| {
            let view = match &env.source {
                EnvironmentSource::Dynamic { .. } => {
                    let t = r.graph.targets.iter().position(|t| t.name == "environment cube").expect("the graph has the cube");
                    self.target_texture(r, extra_textures, t).create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::Cube), ..Default::default() })
                }
                EnvironmentSource::Static { faces } => {
                    let first = &p.textures[&faces[0]];
                    let (w, h) = (first.image.width, first.image.height);
                    let desc = wgpu::TextureDescriptor {
                        label: Some("static environment cube"),
                        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 6 },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: if first.srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
                        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                        view_formats: &[],
                    };
                    let tex = device.create_texture(&desc);
                    for (i, f) in faces.iter().enumerate() {
                        let origin = wgpu::Origin3d { x: 0, y: 0, z: i as u32 };
                        let copy = wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: 0, origin, aspect: wgpu::TextureAspect::All };
                        let layout = wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) };
                        self.gpu.queue.write_texture(copy, &p.textures[f].image.texels, layout, wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 });
                    }
                    ledger.add(texture_record("static environment cube", "environment cube", &desc), false);
                    tex.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::Cube), ..Default::default() })
                }
            };
            ledger.add(json!({"kind": "sampler", "label": "environment sampler", "bytes": 0}), false);
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor { mag_filter: wgpu::FilterMode::Linear, min_filter: wgpu::FilterMode::Linear, ..Default::default() });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("environment cube"),
                layout: &self.environment_layout,
                entries: &[wgpu::BindGroupEntry { binding: 13, resource: wgpu::BindingResource::TextureView(&view) }, wgpu::BindGroupEntry { binding: 14, resource: wgpu::BindingResource::Sampler(&sampler) }],
            })
        })
    }

    /// Bind group 2 (issue 4), only for scenes with generated coordinates, projectors or
    /// shadow maps; with the depth pipelines it compiled.
    fn projection_frame(&mut self, r: &Request, geometry: &Geometry, phases: &mut Phases, ledger: &mut Ledger) -> Result<(Option<crate::projection_gpu::Frame>, u64), Failure> {
        if !r.plan.variants.iter().any(|k| k.texgen > 0 || k.projection > 0) {
            return Ok((None, 0));
        }
        let projection = r.plan.variants.iter().any(|k| k.projection > 0);
        let mut depth_compiled = 0u64;
        let projector_images: Vec<&crate::render::PreparedTexture> = r.scene.projectors.iter().map(|pr| &r.p.textures[&pr.texture]).collect();
        let state = self.projection.get_or_insert_with(|| crate::projection_gpu::State::new(&self.gpu.device));
        let mut add = |rec| ledger.add(rec, false);
        // Made for each request (projector layers uploaded, shadow maps allocated): upload time.
        let gpu = &self.gpu;
        let frame = phases.time("upload", || crate::projection_gpu::frame(state, gpu, r.scene, &r.p.batches, &projector_images, &geometry.instance_buffer, projection, &mut add, &mut depth_compiled))?;
        Ok((Some(frame), depth_compiled))
    }

    /// The colour and depth targets' views, and a view per target and array layer beyond
    /// them (a cube map's faces are drawn one by one).
    fn views(&self, r: &Request, extra_textures: &[Option<(usize, bool)>]) -> Views {
        let targets = &self.targets[&(r.width, r.height)];
        let extra = (0..r.graph.targets.len())
            .map(|t| {
                if t < 2 {
                    return Vec::new();
                }
                (0..r.graph.targets[t].layers)
                    .map(|l| self.target_texture(r, extra_textures, t).create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2), base_array_layer: l, array_layer_count: Some(1), ..Default::default() }))
                    .collect()
            })
            .collect();
        Views { target: targets.colour.create_view(&Default::default()), depth: targets.depth.as_ref().map(|(d, _)| d.create_view(&Default::default())), extra }
    }

    /// The request's `frames` frames, each encoded, submitted and waited for (their wall
    /// times returned), then the colour target and the timestamps copied for reading back.
    fn draw_frames(&self, r: &Request, resources: &FrameResources) -> Result<Vec<f64>, Failure> {
        let device = &self.gpu.device;
        let mut frame_wall_ms = Vec::with_capacity(r.frames as usize);
        for f in 0..r.frames {
            let t = Instant::now();
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
            self.encode_frame(r, resources, f, &mut encoder);
            self.gpu.queue.submit([encoder.finish()]);
            device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
            frame_wall_ms.push(t.elapsed().as_secs_f64() * 1000.0);
        }
        let targets = &self.targets[&(r.width, r.height)];
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture: &targets.colour, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo { buffer: &targets.readback, layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(targets.bytes_per_row), rows_per_image: Some(r.height) } },
            wgpu::Extent3d { width: r.width, height: r.height, depth_or_array_layers: 1 },
        );
        for q in [resources.queries, resources.shadow_queries].into_iter().flatten() {
            q.resolve(&mut encoder);
        }
        self.gpu.queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
        self.gpu.take_errors()?;
        Ok(frame_wall_ms)
    }

    /// Frame `f`'s commands: the shadow depth passes, the graph's passes, then the
    /// post-process passes.
    fn encode_frame(&self, r: &Request, res: &FrameResources, f: u32, encoder: &mut wgpu::CommandEncoder) {
        // This frame's first query, when it is timed.
        let slot = (f >= res.first_timed).then(|| 2 * res.timed_passes * (f - res.first_timed));
        let geometry = res.geometry;
        if let (Some(g2), Some(vb), Some(ib)) = (res.group2, &geometry.vertex_buffer, &geometry.index_buffer) {
            if g2.has_depth_passes() {
                let state = self.projection.as_ref().expect("made with group 2");
                g2.encode_depth_passes(state, encoder, vb, ib, &geometry.draws, res.shadow_queries.map(|q| (&q.set, 2 * f)), res.align);
            }
        }
        for (pi, gp) in r.graph.passes.iter().enumerate() {
            self.encode_graph_pass(r, res, gp, slot.map(|s| s + 2 * pi as u32), encoder);
        }
        if let (Some(post), Some(aa_t)) = (&self.post, res.aa_targets) {
            let npasses = r.graph.passes.len() as u32;
            for (i, &pass) in r.posts.iter().enumerate() {
                let ts = res.queries.zip(slot).map(|(q, s)| {
                    let at = s + 2 * (npasses + i as u32);
                    wgpu::RenderPassTimestampWrites { query_set: &q.set, beginning_of_pass_write_index: Some(at), end_of_pass_write_index: Some(at + 1) }
                });
                post.encode(&self.gpu.device, encoder, pass, aa_t, &res.views.target, ts);
            }
        }
    }

    /// One of the graph's passes, its timestamps at `query` and `query + 1` when timed. The
    /// main pass draws into the antialiasing targets (once per sample for supersampling); the
    /// graph's other passes into their own targets.
    fn encode_graph_pass(&self, r: &Request, res: &FrameResources, gp: &crate::passes::Pass, query: Option<u32>, encoder: &mut wgpu::CommandEncoder) {
        let attachments: Vec<Attachment> = if gp.name == "main" { res.mains.clone() } else { vec![(res.views.of(gp.colour, gp.layer), None, res.views.of(gp.depth, 0))] };
        let last = attachments.len() - 1;
        let stencil = r.graph.targets[gp.depth].format == TargetFormat::Depth(DepthFormat::Depth24Stencil8);
        let bg = if gp.transparent { [0.0; 4] } else { r.scene.output.background };
        for (k, (colour, resolve, depth)) in attachments.iter().enumerate() {
            let load = if gp.load_colour { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(wgpu::Color { r: bg[0] as f64, g: bg[1] as f64, b: bg[2] as f64, a: bg[3] as f64 }) };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(gp.name),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: colour,
                    depth_slice: None,
                    resolve_target: *resolve,
                    // A multisampled target lives only until its resolve.
                    ops: wgpu::Operations { load, store: if resolve.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store } },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth,
                    depth_ops: Some(wgpu::Operations {
                        load: if gp.load_depth { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(1.0) },
                        store: if gp.store_depth { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard },
                    }),
                    stencil_ops: stencil.then_some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
                }),
                // The first sample render writes the start, the last the end.
                timestamp_writes: res.queries.zip(query).filter(|_| k == 0 || k == last).map(|(q, s)| wgpu::RenderPassTimestampWrites {
                    query_set: &q.set,
                    beginning_of_pass_write_index: (k == 0).then_some(s),
                    end_of_pass_write_index: (k == last).then_some(s + 1),
                }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let geometry = res.geometry;
            let (Some(vb), Some(ib)) = (&geometry.vertex_buffer, &geometry.index_buffer) else { continue };
            pass.set_vertex_buffer(0, vb.slice(..));
            if let Some(bb) = &geometry.bake_buffer {
                pass.set_vertex_buffer(1, bb.slice(..));
            }
            pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
            if stencil {
                pass.set_stencil_reference(1);
            }
            for d in &gp.draws {
                let b = &r.p.batches[d.batch];
                let m = &r.scene.materials[&b.material];
                pass.set_pipeline(&self.pipelines[&d.pipeline]);
                pass.set_bind_group(0, res.groups.view(d.view, k), &[(d.batch as u64 * geometry.material_stride) as u32]);
                let key = d.pipeline.shader;
                if let Some(group) = res.groups.material(&key, b, m) {
                    pass.set_bind_group(1, group, &[]);
                }
                if let Some(g2) = res.group2.filter(|_| key.texgen > 0 || key.projection > 0) {
                    let group = if key.texgen == 3 { g2.slots_group.as_ref().expect("made for stage texgen") } else { &g2.group };
                    pass.set_bind_group(2, group, &[(d.batch as u64 * g2.stride) as u32]);
                }
                if let Some(c) = d.blend_constant {
                    pass.set_blend_constant(wgpu::Color { r: c[0] as f64, g: c[1] as f64, b: c[2] as f64, a: c[3] as f64 });
                }
                let (range, base, instances) = &geometry.draws[d.batch];
                let first = instances.start;
                pass.draw_indexed(range.clone(), *base, first + d.instances.start..first + d.instances.end);
            }
        }
    }

    /// The last frame's image as linear RGBA floats, from the f16 readback buffer.
    fn read_image(&self, r: &Request) -> Result<Vec<f32>, Failure> {
        let targets = &self.targets[&(r.width, r.height)];
        let bytes = map_read(&self.gpu, &targets.readback)?;
        let mut linear = Vec::with_capacity((r.width * r.height * 4) as usize);
        for row in bytes.chunks_exact(targets.bytes_per_row as usize) {
            linear.extend(bytemuck::cast_slice::<u8, u16>(&row[..(r.width * 8) as usize]).iter().map(|&h| half::f16::from_bits(h).to_f32()));
        }
        Ok(linear)
    }

    /// The stats every request reports (the caller adds what only some have).
    fn stats(&self, r: &Request, passes: Vec<serde_json::Value>, ledger: &Ledger, timings: &Timings, compiled: u64) -> serde_json::Value {
        // A frame's GPU time: all its passes.
        let gpu_ms: Option<Vec<f64>> = timings.pass_ms.as_ref().map(|f| f.iter().map(|p| p.iter().sum()).collect());
        json!({
            "adapter": adapter_json(&self.gpu.info),
            "passes": passes,
            "frames": {
                "count": r.frames,
                "wall_ms": timings.frame_wall_ms,
                "gpu_ms": gpu_ms,
                "median_wall_ms": median(&timings.frame_wall_ms),
                "median_gpu_ms": gpu_ms.as_deref().map(median),
            },
            "resources": ledger.0,
            "total_bytes": ledger.total(),
            "pipelines_compiled": compiled,
            "shader_variants": r.plan.variants.iter().map(ShaderKey::name).collect::<Vec<_>>(),
            // Shader variants with their fixed-function state (blending, depth, stencil).
            "pipelines": r.graph.pipelines().iter().map(PipelineKey::name).collect::<Vec<_>>(),
            "textures_with_mips": r.plan.textures.iter().filter(|(_, n)| n.mips).map(|(n, _)| n.clone()).collect::<Vec<_>>(),
            "engine": {
                "frames": self.counters.frames,
                "pipelines_compiled": self.counters.pipelines_compiled,
                "textures_uploaded": self.counters.textures_uploaded,
                "pipeline_cache": self.pipeline_cache.as_ref().map(|(_, p)| p.display().to_string()),
            },
        })
    }
}

/// What a request draws, worked out from its scene once; every phase of `render_frames`
/// reads it.
struct Request<'a> {
    p: &'a Prepared,
    /// The scene as drawn: `p.scene`, or supersampling's copy of it.
    scene: &'a Scene,
    plan: Plan,
    graph: Graph,
    antialiasing: Antialiasing,
    samples: u32,
    posts: &'static [crate::aa::Post],
    /// Supersampling's sample positions (none otherwise).
    positions: Vec<[f32; 2]>,
    frames: u32,
    width: u32,
    height: u32,
}

impl<'a> Request<'a> {
    fn new(p: &'a Prepared, scene: &'a Scene, plan: Plan, frames: u32) -> Request<'a> {
        let antialiasing = scene.output.antialiasing;
        let samples = crate::aa::msaa_samples(&antialiasing);
        let positions = match antialiasing {
            Antialiasing::Ssaa { factor, grid } => crate::aa::sample_positions(factor, grid),
            _ => Vec::new(),
        };
        Request {
            p,
            scene,
            plan,
            graph: Graph::of(p, scene, samples),
            antialiasing,
            samples,
            posts: crate::aa::post_passes(&antialiasing),
            positions,
            frames: frames.clamp(1, MAX_FRAMES),
            width: scene.output.width,
            height: scene.output.height,
        }
    }
}

/// The cache keys of the textures, rip-maps, summed-area tables and samplers a request draws
/// with (the engine's caches own them), and the passes that built those made for it.
#[derive(Default)]
struct TextureKeys {
    textures: BTreeMap<String, String>,
    ripmaps: BTreeMap<String, String>,
    sats: BTreeMap<String, String>,
    samplers: BTreeMap<String, String>,
    /// Mip chains made for this request, and the `mipgen` passes of those made on the GPU.
    mip_made: Vec<serde_json::Value>,
    mip_passes: Vec<serde_json::Value>,
    /// The `summed_area` passes of the tables made for this request.
    sat_passes: Vec<serde_json::Value>,
}

/// A request's meshes, instances and uniforms on the GPU.
struct Geometry {
    vertex_buffer: Option<wgpu::Buffer>,
    index_buffer: Option<wgpu::Buffer>,
    /// The bake's attributes beside the vertices, when a batch reads them.
    bake_buffer: Option<wgpu::Buffer>,
    /// Per batch: its index range, base vertex and instance range.
    draws: Vec<(std::ops::Range<u32>, i32, std::ops::Range<u32>)>,
    frame_buffer: wgpu::Buffer,
    material_buffer: wgpu::Buffer,
    instance_buffer: wgpu::Buffer,
    /// Bytes between two batches' material uniforms (the dynamic-offset alignment).
    material_stride: u64,
}

/// The bind groups of a request's draws.
struct BindGroups {
    /// Group 0 with the camera: one per supersampling sample, else one.
    camera: Vec<wgpu::BindGroup>,
    reflected: Option<wgpu::BindGroup>,
    faces: Vec<wgpu::BindGroup>,
    capture: Option<wgpu::BindGroup>,
    /// Group 1 per (texture, sampler) pair in use.
    textures: BTreeMap<(String, String), wgpu::BindGroup>,
    /// Group 1 per material with combiner stages.
    stages: BTreeMap<String, wgpu::BindGroup>,
    mirror: Option<wgpu::BindGroup>,
    impostor: Option<wgpu::BindGroup>,
    environment: Option<wgpu::BindGroup>,
}

impl BindGroups {
    /// Group 0 of a draw seen from `view`, in the main pass's `sample`th render.
    fn view(&self, view: View, sample: usize) -> &wgpu::BindGroup {
        match view {
            View::Camera => &self.camera[sample.min(self.camera.len() - 1)],
            View::Reflected => self.reflected.as_ref().expect("made when a mirror needs it"),
            View::Face(i) => &self.faces[i as usize],
            View::Capture => self.capture.as_ref().expect("made for the impostor"),
        }
    }

    /// Group 1 of a draw of batch `b` (material `m`) with `key`'s shader, where it reads one.
    fn material(&self, key: &ShaderKey, b: &crate::render::Batch, m: &Material) -> Option<&wgpu::BindGroup> {
        if key.stages {
            Some(&self.stages[&b.material])
        } else if b.billboard {
            Some(self.impostor.as_ref().expect("made for the impostor"))
        } else if key.mirror {
            Some(self.mirror.as_ref().expect("made for the mirror"))
        } else if key.environment {
            Some(self.environment.as_ref().expect("made for the shiny material"))
        } else {
            m.base_color_texture.as_ref().filter(|_| key.textured).map(|tu| &self.textures[&(tu.texture.clone(), tu.sampler.clone())])
        }
    }
}

/// A query set of timestamps with the buffers that bring them back.
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    count: u32,
}

impl Timestamps {
    /// `count` timestamps, in the ledger as `{prefix}timestamps` with its two buffers.
    fn new(device: &wgpu::Device, prefix: &str, count: u32, ledger: &mut Ledger) -> Timestamps {
        let bytes = 8 * count as u64;
        let (set, resolve, readback) = (format!("{prefix}timestamps"), format!("{prefix}timestamp resolve"), format!("{prefix}timestamp readback"));
        ledger.add(json!({"kind": "query_set", "label": set, "bytes": 0}), false);
        ledger.add(buffer_record(&resolve, bytes), false);
        ledger.add(buffer_record(&readback, bytes), false);
        Timestamps {
            set: device.create_query_set(&wgpu::QuerySetDescriptor { label: Some(&set), ty: wgpu::QueryType::Timestamp, count }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor { label: Some(&resolve), size: bytes, usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false }),
            readback: device.create_buffer(&wgpu::BufferDescriptor { label: Some(&readback), size: bytes, usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ, mapped_at_creation: false }),
            count,
        }
    }

    /// Copies the timestamps into the readback buffer (after the passes that write them).
    fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.set, 0..self.count, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 8 * self.count as u64);
    }

    /// Each (start, end) pair's milliseconds, in query order.
    fn read_ms(&self, gpu: &Gpu) -> Result<Vec<f64>, Failure> {
        let bytes = map_read(gpu, &self.readback)?;
        let t: &[u64] = bytemuck::cast_slice(&bytes);
        let period = gpu.queue.get_timestamp_period() as f64;
        Ok(t.chunks_exact(2).map(|p| p[1].saturating_sub(p[0]) as f64 * period / 1e6).collect())
    }
}

/// A main-pass render's colour attachment, resolve target and depth attachment.
type Attachment<'v> = (&'v wgpu::TextureView, Option<&'v wgpu::TextureView>, &'v wgpu::TextureView);

/// The views of the targets the passes draw into.
struct Views {
    target: wgpu::TextureView,
    depth: Option<wgpu::TextureView>,
    /// Per graph target beyond the colour and depth targets, a view per array layer.
    extra: Vec<Vec<wgpu::TextureView>>,
}

impl Views {
    /// Graph target `t`'s view of `layer`.
    fn of(&self, t: usize, layer: u32) -> &wgpu::TextureView {
        match t {
            0 => &self.target,
            1 => self.depth.as_ref().expect("a depth target"),
            _ => &self.extra[t][layer as usize],
        }
    }
}

/// The main pass's renders: one, or one per sample for supersampling, into the antialiasing
/// targets where the method has them.
fn main_attachments<'v>(antialiasing: &Antialiasing, views: &'v Views, aa_targets: Option<&'v crate::aa::Targets>) -> Vec<Attachment<'v>> {
    let depth = || views.depth.as_ref().expect("a depth target");
    match (antialiasing, aa_targets) {
        (Antialiasing::Msaa { .. }, Some(t)) => {
            let (colour, depth) = t.msaa.as_ref().expect("msaa targets");
            vec![(colour, Some(&views.target), depth)]
        }
        (Antialiasing::Ssaa { .. }, Some(t)) => t.layers.iter().map(|l| (l, None, depth())).collect(),
        (Antialiasing::Fxaa {} | Antialiasing::Smaa {}, Some(t)) => vec![(t.input.as_ref().expect("aa input"), None, depth())],
        _ => vec![(&views.target, None, depth())],
    }
}

/// What every frame's encoding reads, made once per request.
struct FrameResources<'a> {
    geometry: &'a Geometry,
    groups: &'a BindGroups,
    group2: Option<&'a crate::projection_gpu::Frame>,
    views: &'a Views,
    mains: Vec<Attachment<'a>>,
    aa_targets: Option<&'a crate::aa::Targets>,
    queries: Option<&'a Timestamps>,
    shadow_queries: Option<&'a Timestamps>,
    /// Timed passes a frame, and the first frame timed (the last frames are).
    timed_passes: u32,
    first_timed: u32,
    /// The device's uniform-offset alignment (the depth passes' dynamic offsets).
    align: u64,
}

/// What a request measured: each frame's wall time and, with timestamps, each timed frame's
/// passes and each frame's shadow depth passes.
struct Timings {
    frame_wall_ms: Vec<f64>,
    pass_ms: Option<Vec<Vec<f64>>>,
    shadow_ms: Option<Vec<f64>>,
}

/// The records of the frame's own passes: the shadow depth passes, the graph's, then the
/// post-process passes.
fn pass_records(r: &Request, group2: Option<&crate::projection_gpu::Frame>, timings: &Timings) -> Vec<serde_json::Value> {
    let (graph, antialiasing, npasses) = (&r.graph, r.antialiasing, r.graph.passes.len());
    let last_pass_ms = |i: usize| timings.pass_ms.as_ref().and_then(|f| f.last()).map(|p| p[i]);
    let shadow_ms = &timings.shadow_ms;
    let mut passes = Vec::new();
    if let Some(g2) = group2.filter(|g| g.has_depth_passes()) {
        let mut record = g2.pass_record(shadow_ms.as_ref().and_then(|g| g.last().copied()));
        // Over all the request's frames, as `frames.median_gpu_ms` is for the main pass.
        record["median_gpu_ms"] = json!(shadow_ms.as_deref().map(median));
        passes.push(record);
    }
    for (pi, gp) in graph.passes.iter().enumerate() {
        let instances: u32 = gp.draws.iter().map(|d| d.instances.len() as u32).sum();
        let triangles: usize = gp.draws.iter().map(|d| r.p.batches[d.batch].mesh.triangle_count() * d.instances.len()).sum();
        let mut record = json!({
            "name": gp.name, "kind": "render",
            // The last frame's time: the first of a cold process includes lazy driver work.
            "gpu_time_ms": last_pass_ms(pi),
            "draws": gp.draws.len(), "instances": instances, "triangles": triangles,
            "targets": [graph.targets[gp.colour].name, graph.targets[gp.depth].name],
        });
        if !gp.reads.is_empty() {
            record["reads"] = json!(gp.reads.iter().map(|&t| graph.targets[t].name).collect::<Vec<_>>());
        }
        let loads: Vec<&str> = [(gp.load_colour, gp.colour), (gp.load_depth, gp.depth)].iter().filter(|(l, _)| *l).map(|&(_, t)| graph.targets[t].name).collect();
        if !loads.is_empty() {
            record["loads"] = json!(loads);
        }
        if gp.name == "main" {
            match antialiasing {
                Antialiasing::None {} => {}
                Antialiasing::Msaa { samples } => {
                    record["targets"] = json!(["msaa colour target", "msaa depth target"]);
                    record["samples"] = json!(samples);
                    record["resolve_target"] = json!("colour target");
                }
                Antialiasing::Ssaa { .. } => {
                    record["targets"] = json!(["sample layers", "depth target"]);
                    // One render per sample position; gpu_time_ms covers them all.
                    record["renders"] = json!(r.positions.len());
                    record["sample_positions"] = json!(r.positions);
                }
                Antialiasing::Fxaa {} | Antialiasing::Smaa {} => record["targets"] = json!(["aa input", "depth target"]),
            }
        }
        passes.push(record);
    }
    for (i, pass) in r.posts.iter().enumerate() {
        let (reads, target) = pass.io();
        passes.push(json!({"name": pass.name(), "kind": "render", "gpu_time_ms": last_pass_ms(npasses + i), "reads": reads, "target": target}));
    }
    passes
}

/// The material of an impostor's billboard: its texture as it is.
fn billboard_material() -> Material {
    serde_json::from_value(json!({"shading": "unlit"})).expect("a valid material")
}

pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => (s[n / 2 - 1] + s[n / 2]) / 2.0,
    }
}

/// A buffer holding `contents`, written through the queue. (wgpu's `create_buffer_init` maps
/// the buffer and panics when the buffer is invalid — as every buffer is on a lost device —
/// where this records a device error instead.)
pub(crate) fn buffer_with(gpu: &Gpu, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let size = (contents.len() as u64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT).max(wgpu::COPY_BUFFER_ALIGNMENT);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage: usage | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
    if contents.len() as u64 == size {
        gpu.queue.write_buffer(&buffer, 0, contents);
    } else {
        let mut padded = contents.to_vec();
        padded.resize(size as usize, 0);
        gpu.queue.write_buffer(&buffer, 0, &padded);
    }
    buffer
}

pub(crate) fn map_read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, Failure> {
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
    let data = buffer.get_mapped_range(..).map_err(|e| Failure::Device(format!("mapping a buffer: {e:?}")))?.to_vec();
    buffer.unmap();
    Ok(data)
}
