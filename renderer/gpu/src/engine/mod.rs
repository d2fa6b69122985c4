//! The GPU side of a frame, and what a long-lived process keeps between frames.
//!
//! An `Engine` owns the device and caches what is expensive to make and the same from scene
//! to scene: the shader module and layouts, pipelines per shader variant (backed by wgpu's
//! pipeline cache, persisted on disk where the adapter supports it), samplers per
//! description, textures per source file and mip choice, render targets per size, and the
//! buffers and timestamp query sets a request fills (`util::BufferPool`). Each frame's stats
//! say which resources it made and which it reused.
//!
//! What one request makes and draws with, phase by phase, is `frame.rs` (engine/frame.rs);
//! the main pass's WGSL is assembled in shader.rs from the techniques' parts, the scene's fixed-function enums
//! become wgpu's in to_wgpu.rs.

use crate::bind_layout::{entry, storage, texture, uniform, FILTERING_SAMPLER};
use crate::device::{Gpu, DEPTH_FORMAT, TARGET_FORMAT};
use crate::techniques::multipass::cube_mips;
use crate::techniques::{filtering, Techniques};
use crate::to_wgpu::{address, blend_component, border, compare, depth_format, filter, mip_filter, stencil_state};
use crate::util::{buffer_record, texture_record, BufferPool, CachedTexture};
use footprint_cpu::graph::{Graph, PipelineKey, StencilUse, TargetFormat};
use footprint_cpu::image;
use footprint_cpu::mesh::Vertex;
use footprint_cpu::plan::{CubeRead, Plan, ProjectionVariant, ShaderKey, TexgenVariant};
use footprint_cpu::prepare::{Phases, Prepared};
use footprint_cpu::uniforms::{FrameUniform, InstanceData, MaterialUniform};
use footprint_scene::error::{pointer_token, Failure, Problem};
use footprint_scene::*;
use serde_json::json;
use shader::{scene_shader_source, scene_shader_source_for};
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::PathBuf;

mod frame;
pub mod shader;

/// The fragment entry point of a shader variant.
fn entry_point(key: &ShaderKey) -> &'static str {
    match key.view {
        OutputView::Shaded => {}
        OutputView::Texcoords => return "fs_texcoords",
        // The lod view measures a 2D base texture read with one texture and sampler, in the
        // level its method reads.
        OutputView::Lod if key.textured && !(key.stages || key.mirror || key.environment || key.cube != CubeRead::Off || key.volume) => {
            return filtering::lod_view_entry_point(key.method)
        }
        OutputView::Lod => return "fs_lod_none",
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
    match key.cube {
        CubeRead::Off => {}
        CubeRead::Level0 => return "fs_cube",
        CubeRead::Mips => return "fs_cube_mips",
    }
    if key.volume {
        return crate::techniques::volume::entry_point(key.method);
    }
    filtering::entry_point(key.method)
}

/// What bind group 1 of a pipeline holds: what its fragment samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum TextureGroup {
    None,
    /// A texture and its sampler.
    Texture,
    /// The texture, its sampler and its RIP-map atlas.
    Ripmap,
    /// The texture, its sampler and its summed-area table.
    SummedArea,
    /// The combiner stages' texture slots, samplers and stage uniforms.
    Slots,
    /// A 3D texture and its sampler.
    Volume,
}

impl TextureGroup {
    fn of(key: &ShaderKey) -> TextureGroup {
        match (key.textured, key.method) {
            _ if key.stages => TextureGroup::Slots,
            (false, _) => TextureGroup::None,
            _ if key.volume => TextureGroup::Volume,
            (true, SamplerMethod::Ripmap) => TextureGroup::Ripmap,
            (true, SamplerMethod::SummedArea) => TextureGroup::SummedArea,
            (true, _) => TextureGroup::Texture,
        }
    }
}

/// What bind group 2 of a pipeline holds: texgen's uniform, with the projection resources or
/// without, one uniform or one per combiner-stage slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Group2 {
    None,
    Texgen,
    Projection,
    SlotsTexgen,
    SlotsProjection,
}

impl Group2 {
    fn of(key: &ShaderKey) -> Group2 {
        let slots = key.texgen == TexgenVariant::StageSlots;
        match (key.projection != ProjectionVariant::Off, key.texgen != TexgenVariant::Off) {
            (true, _) if slots => Group2::SlotsProjection,
            (true, _) => Group2::Projection,
            (false, true) if slots => Group2::SlotsTexgen,
            (false, true) => Group2::Texgen,
            (false, false) => Group2::None,
        }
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

/// The colour and depth targets and the readback buffer for one output size. The depth
/// target is made when a frame first draws into it (an MSAA frame has its own).
struct Targets {
    colour: wgpu::Texture,
    colour_view: wgpu::TextureView,
    depth: Option<(wgpu::Texture, wgpu::TextureView, serde_json::Value)>,
    readback: wgpu::Buffer,
    bytes_per_row: u32,
    /// The colour target's and the readback buffer's.
    records: [serde_json::Value; 2],
}

/// The texture of one of the frame graph's targets beyond the colour and depth targets,
/// kept for later frames (`passes::Target::key` says which targets it can serve).
struct PooledTarget {
    key: (TargetFormat, u32, u32, bool, bool, u32, u32),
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
    /// The frame's rgba16float texels as read back (IEEE half-float bits, rows unpadded): the
    /// sRGB encoding reads them as they are, the linear image is made only when asked for.
    pub half: Vec<u16>,
    pub stats: serde_json::Value,
}

impl Rendered {
    /// The frame as linear RGBA floats (each value exactly its half float).
    pub fn linear(&self) -> Vec<f32> {
        footprint_cpu::output::half_to_linear(&self.half)
    }
}

pub struct Engine {
    pub gpu: Gpu,
    module: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    texture_layout: wgpu::BindGroupLayout,
    plain_layout: wgpu::PipelineLayout,
    textured_layout: wgpu::PipelineLayout,
    pipeline_cache: Option<(wgpu::PipelineCache, PathBuf)>,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    /// What each technique keeps between frames.
    techniques: Techniques,
    /// Render targets of the frame graph beyond the colour and depth targets.
    target_pool: Vec<PooledTarget>,
    samplers: HashMap<String, wgpu::Sampler>,
    textures: HashMap<String, CachedTexture>,
    targets: HashMap<(u32, u32), Targets>,
    /// The buffers requests fill (meshes, instances, uniforms, timestamps' resolve and readback).
    buffers: BufferPool,
    /// Timestamp query sets by label and count (at most a few: `Engine::timestamps` in frame.rs).
    query_sets: HashMap<(String, u32), wgpu::QuerySet>,
    counters: Counters,
    /// Shader modules with texgen, projection or bake parts, by those parts; made on first use.
    modules: HashMap<(TexgenVariant, ProjectionVariant, bool), wgpu::ShaderModule>,
    /// Pipeline layouts with a cube texture or bind group 2, by (cube, group 2 kind).
    extra_layouts: HashMap<(TextureGroup, bool, Group2), wgpu::PipelineLayout>,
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
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("texture"),
            entries: &[texture_entry(0), sampler_entry],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("filtering.wgsl+scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(scene_shader_source().into()),
        });
        let pipeline_layout = |label, groups: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: groups,
                immediate_size: 0,
            })
        };
        let plain_layout = pipeline_layout("plain", &[Some(&frame_layout)]);
        let textured_layout = pipeline_layout("textured", &[Some(&frame_layout), Some(&texture_layout)]);
        let techniques = Techniques::new(device, &frame_layout);
        let pipeline_cache = Self::open_pipeline_cache(&gpu);
        Engine {
            gpu,
            module,
            frame_layout,
            texture_layout,
            plain_layout,
            textured_layout,
            pipeline_cache,
            pipelines: HashMap::new(),
            techniques,
            target_pool: Vec::new(),
            samplers: HashMap::new(),
            textures: HashMap::new(),
            targets: HashMap::new(),
            buffers: BufferPool::default(),
            query_sets: HashMap::new(),
            counters: Counters::default(),
            modules: HashMap::new(),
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
            gpu.device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                label: Some("footprint pipelines"),
                data: data.as_deref(),
                fallback: true,
            })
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
            ("SHADING", footprint_scene::code_of::<Shading>(&footprint_scene::serde_name(&key.shading)) as f64),
            ("LOD_BIAS", key.lod_bias as u8 as f64),
            ("RECONSTRUCTION", footprint_scene::code_of::<Reconstruction>(&footprint_scene::serde_name(&key.reconstruction)) as f64),
            ("ALPHA_TEST", key.alpha_test as u8 as f64),
            ("ALPHA_TO_COVERAGE", alpha_to_coverage as u8 as f64),
            (
                "COVERAGE_OFFSET",
                if alpha_to_coverage {
                    self.techniques.antialiasing.coverage_offsets.get(&samples).copied().unwrap_or(0.0) as f64
                } else {
                    0.0
                },
            ),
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
        let (group1, group2) = (TextureGroup::of(&key), Group2::of(&key));
        let module_key = (key.texgen, key.projection, key.baked);
        let plain_module = key.texgen == TexgenVariant::Off && key.projection == ProjectionVariant::Off && !key.baked;
        if !plain_module && !self.modules.contains_key(&module_key) {
            let source = scene_shader_source_for(key.texgen, key.projection, key.baked);
            let module = self.gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("scene.wgsl+texgen/shadow"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            self.modules.insert(module_key, module);
        }
        let cube = key.cube != CubeRead::Off;
        if group2 != Group2::None || cube {
            let state = self.techniques.projection.get_or_insert_with(|| crate::techniques::projection::State::new(&self.gpu.device));
            self.extra_layouts.entry((group1, cube, group2)).or_insert_with(|| {
                let g1 = match group1 {
                    TextureGroup::None => None,
                    _ if cube => Some(&state.cube_layout),
                    TextureGroup::Ripmap => Some(&self.techniques.filtering.rip_layout),
                    TextureGroup::SummedArea => Some(&self.techniques.filtering.sat_layout),
                    TextureGroup::Slots => Some(&self.techniques.multipass.stages_layout),
                    TextureGroup::Texture => Some(&self.texture_layout),
                    TextureGroup::Volume => Some(&self.techniques.volume.layout),
                };
                let g2 = match group2 {
                    Group2::None => None,
                    Group2::Texgen => Some(&state.texgen_layout),
                    Group2::Projection => Some(&state.projection_layout),
                    Group2::SlotsTexgen => Some(&state.slots_texgen_layout),
                    Group2::SlotsProjection => Some(&state.slots_projection_layout),
                };
                let groups: Vec<Option<&wgpu::BindGroupLayout>> =
                    if g2.is_some() { vec![Some(&self.frame_layout), g1, g2] } else { vec![Some(&self.frame_layout), g1] };
                self.gpu.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("texgen/projection"),
                    bind_group_layouts: &groups,
                    immediate_size: 0,
                })
            });
        }
        let module = self.modules.get(&module_key).unwrap_or(&self.module);
        let mut buffers = vec![Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        if key.baked {
            buffers.push(Some(wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &crate::techniques::bake::VERTEX_ATTRIBUTES,
            }));
        }
        let pipeline = self.gpu.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&label),
            layout: Some(match (group1, cube, group2) {
                _ if key.stages && group2 == Group2::None => &self.techniques.multipass.stages_pipeline_layout,
                _ if key.mirror => &self.textured_layout,
                _ if key.environment => &self.techniques.multipass.environment_pipeline_layout,
                (_, true, _) => &self.extra_layouts[&(group1, true, group2)],
                (_, _, g2) if g2 != Group2::None => &self.extra_layouts[&(group1, false, g2)],
                (TextureGroup::None, _, _) => &self.plain_layout,
                (TextureGroup::Ripmap, _, _) => &self.techniques.filtering.rip_pipeline_layout,
                (TextureGroup::SummedArea, _, _) => &self.techniques.filtering.sat_pipeline_layout,
                _ => &self.textured_layout,
            }),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some(if key.baked { "vs_baked" } else { "vs_main" }),
                compilation_options: options.clone(),
                buffers: &buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: match pkey.cull {
                    Cull::None => None,
                    Cull::Back => Some(wgpu::Face::Back),
                    Cull::Front => Some(wgpu::Face::Front),
                },
                ..Default::default()
            },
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
                    blend: pkey
                        .blend
                        .map(|(color, alpha)| wgpu::BlendState { color: blend_component(color), alpha: blend_component(alpha) }),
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
        let s = &filtering::gpu_sampler(scene_sampler);
        let key = serde_json::to_string(s).expect("serialisable");
        if self.samplers.contains_key(&key) {
            return (key, true);
        }
        let uses_border = s.address_mode_u == AddressMode::ClampToBorder
            || s.address_mode_v == AddressMode::ClampToBorder
            || s.address_mode_w == Some(AddressMode::ClampToBorder);
        let sampler = self.gpu.device.create_sampler(&wgpu::SamplerDescriptor {
            label: None,
            address_mode_u: address(s.address_mode_u),
            address_mode_v: address(s.address_mode_v),
            address_mode_w: s.address_mode_w.map_or(wgpu::AddressMode::ClampToEdge, address),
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
    fn ensure_texture(
        &mut self,
        name: &str,
        t: &footprint_cpu::prepare::PreparedTexture,
        mips: Option<(MipKernel, MipGeneration)>,
        bc1: Option<Bc1Mode>,
        tint: bool,
    ) -> Result<(String, bool, Vec<crate::util::MipReport>), Failure> {
        // The same file read as sRGB or as linear values is two different GPU textures.
        let mut key = format!("{}:srgb={}:mips={}:bc1={bc1:?}", t.key, t.srgb, mips.map_or("none".into(), |(k, g)| format!("{k:?}/{g:?}")));
        if tint {
            key.push_str(":mip_tint");
        }
        if self.textures.contains_key(&key) {
            return Ok((key, true, Vec::new()));
        }
        if t.key.starts_with("cube:") {
            let faces = cube_mips::stacked_faces(&t.image);
            return self.ensure_cube(key, cube_mips::CubeUse::Texture, std::array::from_fn(|i| &faces[i]), t.srgb, mips);
        }
        if t.key.starts_with("volume:") {
            let up = crate::techniques::volume::upload(&self.gpu, &mut self.techniques.volume, name, t, mips)?;
            let view = up.texture.create_view(&wgpu::TextureViewDescriptor::default());
            self.textures.insert(key.clone(), CachedTexture { _texture: up.texture, view, record: up.record });
            self.counters.textures_uploaded += 1;
            return Ok((key, false, up.report.into_iter().collect()));
        }
        use footprint_cpu::prepare::StoredTexels;
        let mut up = match (&t.stored, bc1) {
            // A DDS file's blocks are its texels, whatever `compression` says.
            (Some(StoredTexels::Bc1(file)), _) => {
                crate::techniques::bc1::upload::upload_dds(&self.gpu, name, file, &t.image, t.srgb, mips.map(|(k, _)| k))?
            }
            (Some(StoredTexels::Linear(img)), _) => {
                crate::techniques::mipgen::upload_linear(&self.gpu, &mut self.techniques.mipgen, name, img, mips)?
            }
            (None, Some(mode)) => {
                crate::techniques::bc1::upload::upload_bc1(&self.gpu, name, &t.image, t.srgb, mips.map(|(k, _)| k), mode, tint)?
            }
            (None, None) => crate::techniques::mipgen::upload(&self.gpu, &mut self.techniques.mipgen, name, &t.image, t.srgb, mips, tint)?,
        };
        if t.key.starts_with("line:") {
            up.record["role"] = json!("1d texture");
        }
        // A service sees many textures: keep at most ~1 GiB of them on the GPU.
        let cached: u64 = self.textures.values().filter_map(|t| t.record["bytes"].as_u64()).sum();
        if cached + up.record["bytes"].as_u64().unwrap_or(0) > 1 << 30 {
            self.textures.clear();
        }
        let view = up.texture.create_view(&wgpu::TextureViewDescriptor::default());
        self.textures.insert(key.clone(), CachedTexture { _texture: up.texture, view, record: up.record });
        self.counters.textures_uploaded += 1;
        Ok((key, false, up.report.into_iter().collect()))
    }

    /// A cube texture from six faces, with each face's chain when `mips` says how to make it,
    /// unless a cube of the same faces is cached under `key` (the faces' content keys).
    fn ensure_cube(
        &mut self,
        key: String,
        what: cube_mips::CubeUse,
        faces: [&image::Rgba8; 6],
        srgb: bool,
        mips: Option<(MipKernel, MipGeneration)>,
    ) -> Result<(String, bool, Vec<crate::util::MipReport>), Failure> {
        if self.textures.contains_key(&key) {
            return Ok((key, true, Vec::new()));
        }
        let (texture, record, reports) = cube_mips::upload_cube(&self.gpu, &mut self.techniques.mipgen, what, faces, srgb, mips)?;
        let view =
            texture.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::Cube), ..Default::default() });
        self.textures.insert(key.clone(), CachedTexture { _texture: texture, view, record });
        self.counters.textures_uploaded += 1;
        Ok((key, false, reports))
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
            let texture = self.gpu.device.create_texture(&desc);
            let view = texture.create_view(&Default::default());
            t.depth = Some((texture, view, texture_record("depth target", "render target", &desc)));
        }
        let mut out = vec![(t.records[0].clone(), reused)];
        if depth {
            out.push((t.depth.as_ref().expect("made above").2.clone(), depth_reused));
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
            // Levels beyond 0 are written by a compute pass (a dynamic cube's chain).
            if t.mip_levels > 1 {
                usage |= wgpu::TextureUsages::STORAGE_BINDING;
            }
            let desc = wgpu::TextureDescriptor {
                label: Some(t.name),
                size: wgpu::Extent3d { width: t.width, height: t.height, depth_or_array_layers: t.layers },
                mip_level_count: t.mip_levels,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            };
            self.target_pool.push(PooledTarget {
                key: t.key(),
                texture: device.create_texture(&desc),
                record: texture_record(t.name, "render target", &desc),
            });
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
        let colour = device.create_texture(&colour_desc);
        let targets = Targets {
            colour_view: colour.create_view(&Default::default()),
            colour,
            depth: None,
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: readback_bytes,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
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
        let binding = self.gpu.device.limits().max_storage_buffer_binding_size;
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
                    problems
                        .push(Problem::new(at.clone(), format!("its RIP-map atlas would be {aw}×{ah}, over the device's limit of {max}")));
                }
            }
            if needs.summed_area {
                let bytes = (img.width as u64 + 1) * (img.height as u64 + 1) * 32;
                if bytes > binding {
                    problems.push(Problem::new(
                        at.clone(),
                        format!("its summed-area table would need {bytes} bytes; the device binds at most {binding}"),
                    ));
                }
            }
        }
        for (name, m) in &p.scene.materials {
            if let Some(EnvironmentSource::Static { faces }) =
                m.environment.as_ref().map(|e| &e.source).filter(|_| plan.materials.contains(name))
            {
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
                    let msg = format!(
                        "{} offers no {samples}× multisampling of the render target (it offers: {})",
                        self.gpu.info.name,
                        if list.is_empty() { "none".into() } else { list.join(", ") }
                    );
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
        let drawn = self.render_watched(file, p, phases, frames, &mut |_| ControlFlow::Continue(()))?;
        Ok(drawn.expect("a watcher that never stops"))
    }

    /// `render`, handing control to `after_frame(n)` after the request's `n`th frame (each
    /// frame drawn and waited for): a front end checks there whether its caller wants to stop
    /// (the Python binding: Ctrl-C). `Break` ends the request before its next frame, with
    /// nothing read back: `Ok(None)`.
    pub fn render_watched(
        &mut self,
        file: &str,
        p: &Prepared,
        phases: &mut Phases,
        frames: u32,
        after_frame: &mut dyn FnMut(u32) -> ControlFlow<()>,
    ) -> Result<Option<Rendered>, Failure> {
        if let Some(lost) = self.gpu.lost() {
            return Err(lost);
        }
        let r = self.render_frames(file, p, phases, frames, after_frame);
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
