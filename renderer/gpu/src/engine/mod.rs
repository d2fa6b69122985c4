//! The GPU side of a frame, and what a long-lived process keeps between frames.
//!
//! An `Engine` owns the device and caches what is expensive to make and the same from scene
//! to scene: the shader module and layouts, pipelines per shader variant (backed by wgpu's
//! pipeline cache, persisted on disk where the adapter supports it), samplers per
//! description, textures per source file and mip choice, and render targets per size. Each
//! frame's stats say which resources it made and which it reused.
//!
//! What one request makes and draws with, phase by phase, is `frame.rs` (engine/frame.rs);
//! the main pass's WGSL is assembled in shader_source.rs, the scene's fixed-function enums
//! become wgpu's in to_wgpu.rs.

use crate::bind_layout::{entry, storage, texture, uniform, FILTERING_SAMPLER};
use footprint_scene::error::{pointer_token, Failure, Problem};
use crate::device::{Gpu, DEPTH_FORMAT, TARGET_FORMAT};
use crate::util::{buffer_record, texture_record};
use footprint_cpu::mesh::Vertex;
use footprint_cpu::graph::{Graph, PipelineKey, StencilUse, TargetFormat};
use footprint_cpu::uniforms::{FrameUniform, InstanceData, MaterialUniform, StageUniform};
use footprint_cpu::prepare::{Phases, Prepared};
use footprint_cpu::plan::{Plan, ShaderKey};
use footprint_scene::*;
use crate::shader_source::{scene_shader_source, scene_shader_source_for, SUMMED_AREA_WGSL};
use footprint_cpu::image;
use crate::to_wgpu::{address, blend_component, border, compare, depth_format, filter, mip_filter, stencil_state};
use serde_json::json;
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

mod frame;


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
pub use footprint_scene::limits::MAX_FRAMES;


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

/// A rendered frame: linear-light RGBA rows from the top, and the stats.
pub struct Rendered {
    pub width: u32,
    pub height: u32,
    pub linear: Vec<f32>,
    pub stats: serde_json::Value,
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
    post: Option<crate::techniques::antialiasing::PostPipelines>,
    aa_targets: HashMap<(u32, u32, Antialiasing), crate::techniques::antialiasing::Targets>,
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
    mipgen: Option<crate::techniques::mipgen::MipGen>,
    /// Shader modules with texgen.wgsl / shadow.wgsl, by (texgen, projection); made on first use.
    modules: HashMap<(u8, u8, bool), wgpu::ShaderModule>,
    /// Issue 4's layouts and depth pipelines, made when a scene first needs them.
    projection: Option<crate::techniques::projection::State>,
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
        let (vertex_fragment, fragment) = (wgpu::ShaderStages::VERTEX_FRAGMENT, wgpu::ShaderStages::FRAGMENT);
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame+material+instances"),
            entries: &[
                entry(0, vertex_fragment, uniform(false, std::mem::size_of::<FrameUniform>())),
                entry(1, vertex_fragment, uniform(true, std::mem::size_of::<MaterialUniform>())),
                entry(2, wgpu::ShaderStages::VERTEX, storage(true, Some(std::mem::size_of::<InstanceData>()))),
            ],
        });
        let texture_entry = |binding| entry(binding, fragment, texture(wgpu::TextureViewDimension::D2, true));
        let sampler_entry = entry(1, fragment, FILTERING_SAMPLER);
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture"), entries: &[texture_entry(0), sampler_entry] });
        let rip_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture+ripmap"), entries: &[texture_entry(0), sampler_entry, texture_entry(2)] });
        let sat_entry = entry(3, fragment, storage(true, None));
        let sat_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture+summed_area"), entries: &[texture_entry(0), sampler_entry, sat_entry] });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("filtering.wgsl+scene.wgsl"), source: wgpu::ShaderSource::Wgsl(scene_shader_source().into()) });
        let pipeline_layout = |label, groups: &[Option<&wgpu::BindGroupLayout>]| device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some(label), bind_group_layouts: groups, immediate_size: 0 });
        let plain_layout = pipeline_layout("plain", &[Some(&frame_layout)]);
        let textured_layout = pipeline_layout("textured", &[Some(&frame_layout), Some(&texture_layout)]);
        let rip_pipeline_layout = pipeline_layout("textured+ripmap", &[Some(&frame_layout), Some(&rip_layout)]);
        let sat_pipeline_layout = pipeline_layout("textured+summed_area", &[Some(&frame_layout), Some(&sat_layout)]);
        // Multitexturing: the fixed texture slots, their samplers and the stage uniforms.
        let mut stage_entries: Vec<wgpu::BindGroupLayoutEntry> = (0..footprint_scene::limits::MAX_TEXTURE_SLOTS as u32).map(|i| texture_entry(4 + i)).collect();
        stage_entries.extend((0..footprint_scene::limits::MAX_TEXTURE_SLOTS as u32).map(|i| wgpu::BindGroupLayoutEntry { binding: 8 + i, ..sampler_entry }));
        stage_entries.push(entry(12, fragment, uniform(false, std::mem::size_of::<StageUniform>())));
        let stages_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture slots+stages"), entries: &stage_entries });
        let stages_pipeline_layout = pipeline_layout("stages", &[Some(&frame_layout), Some(&stages_layout)]);
        let environment_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("environment cube"),
            entries: &[entry(13, fragment, texture(wgpu::TextureViewDimension::Cube, true)), entry(14, fragment, FILTERING_SAMPLER)],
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
        let mut out = footprint_cpu::output::AtomicOutputs::default();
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
            ("RECONSTRUCTION", footprint_scene::code_of::<Reconstruction>(&footprint_scene::serde_name(&key.reconstruction)) as f64),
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
            let state = self.projection.get_or_insert_with(|| crate::techniques::projection::State::new(&self.gpu.device));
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
    fn ensure_texture(&mut self, name: &str, t: &footprint_cpu::prepare::PreparedTexture, mips: Option<(MipKernel, MipGeneration)>, bc1: Option<Bc1Mode>) -> Result<(String, bool, Option<crate::util::MipReport>), Failure> {
        // The same file read as sRGB or as linear values is two different GPU textures.
        let key = format!("{}:srgb={}:mips={}:bc1={bc1:?}", t.key, t.srgb, mips.map_or("none".into(), |(k, g)| format!("{k:?}/{g:?}")));
        if self.textures.contains_key(&key) {
            return Ok((key, true, None));
        }
        if t.key.starts_with("cube:") {
            let (texture, view, record) = crate::techniques::projection::upload_cube(&self.gpu, name, t);
            self.textures.insert(key.clone(), CachedTexture { _texture: texture, view, record });
            self.counters.textures_uploaded += 1;
            return Ok((key, false, None));
        }
        let up = match bc1 {
            Some(mode) => crate::techniques::bc1::upload::upload_bc1(&self.gpu, name, &t.image, t.srgb, mips.map(|(k, _)| k), mode)?,
            None => crate::techniques::mipgen::upload(&self.gpu, &mut self.mipgen, name, &t.image, t.srgb, mips)?,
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
    fn ensure_ripmap(&mut self, name: &str, t: &footprint_cpu::prepare::PreparedTexture) -> (String, bool) {
        let key = format!("{}:srgb={}:ripmap", t.key, t.srgb);
        if self.ripmaps.contains_key(&key) {
            return (key, true);
        }
        let atlas = image::ripmap::ripmap_atlas(&t.image, t.srgb);
        let label = format!("{name} ripmap");
        let (tex, desc) = self.gpu.rgba8_layers(&label, atlas.width, atlas.height, t.srgb, &[&atlas.texels]);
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
    fn ensure_sat(&mut self, name: &str, texture_key: &str, t: &footprint_cpu::prepare::PreparedTexture) -> Result<(String, bool, f64), Failure> {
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
                entries: &[entry(0, wgpu::ShaderStages::COMPUTE, texture(wgpu::TextureViewDimension::D2, true)), entry(1, wgpu::ShaderStages::COMPUTE, storage(false, None))],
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
                let (aw, ah) = image::ripmap::ripmap_atlas_size(img.width, img.height);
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
                let offered = crate::device::msaa_sample_counts(&self.gpu.adapter);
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

