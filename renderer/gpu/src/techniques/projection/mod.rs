//! Projective texturing and shadow maps on the GPU (the CPU side is `footprint_cpu::projection`):
//! the shader parts a variant gets, bind group 2 (texgen's
//! per-material uniform; projectors' textures, shadow maps, comparison samplers and matrices),
//! the cube textures' bind group layout (`multipass::cube_mips` uploads them), and the shadow
//! maps' depth passes. Everything is made lazily, when a scene first needs it; a scene without
//! generated coordinates, projectors or shadows touches none of it.

use crate::bind_layout::{entry, storage, texture, uniform, COMPARISON_SAMPLER, FILTERING_SAMPLER};
use crate::device::Gpu;
use crate::util::texture_record;
use footprint_cpu::plan::ProjectionVariant;
use footprint_cpu::prepare::{Batch, PreparedTexture};
use footprint_cpu::projection::{self, Caster, ProjectionUniform, TexGenUniform};
use footprint_scene::error::Failure;
use footprint_scene::*;
use serde_json::json;
use std::collections::HashMap;

pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Shadow maps and projectors in the main pass, and their no-op stand-ins.
pub const SHADOW_WGSL: &str = include_str!("../../../../../wgsl/projection/shadow.wgsl");
pub const PROJECTION_OFF_WGSL: &str = include_str!("../../../../../wgsl/projection/projection_off.wgsl");
pub const PROJECTORS_WGSL: &str = include_str!("../../../../../wgsl/projection/projectors.wgsl");
pub const PROJECTORS_OFF_WGSL: &str = include_str!("../../../../../wgsl/projection/projectors_off.wgsl");
pub const SHADOW_DEPTH_WGSL: &str = include_str!("../../../../../wgsl/projection/shadow_depth.wgsl");

/// The projection part of the main pass's shader.
pub fn shader_part(variant: ProjectionVariant) -> String {
    match variant {
        ProjectionVariant::Off => PROJECTION_OFF_WGSL.to_owned(),
        ProjectionVariant::Shadows => format!("{SHADOW_WGSL}\n{PROJECTORS_OFF_WGSL}"),
        ProjectionVariant::Projectors => format!("{SHADOW_WGSL}\n{PROJECTORS_WGSL}"),
    }
}

/// The varyings the projectors add to the main pass's inter-stage struct: (s, t, r, q) per
/// projector and the clip position for the reverse-projection remedies.
pub fn varyings(variant: ProjectionVariant) -> &'static str {
    match variant {
        ProjectionVariant::Projectors => "    @location(9) proj0: vec4<f32>,\n    @location(10) proj1: vec4<f32>,\n    @location(11) proj2: vec4<f32>,\n    @location(12) proj3: vec4<f32>,\n    @location(13) proj_clip: vec4<f32>,\n",
        _ => "",
    }
}

/// The frame's meshes as the depth passes draw them: one vertex and one index buffer, and per
/// batch its index range, base vertex and instances.
pub struct Meshes<'a> {
    pub vertex_buffer: &'a wgpu::Buffer,
    pub index_buffer: &'a wgpu::Buffer,
    pub draws: &'a [(std::ops::Range<u32>, i32, std::ops::Range<u32>)],
}

/// Layouts and pipelines kept by the engine once made.
pub struct State {
    /// Group 2 with texgen's uniform only.
    pub texgen_layout: wgpu::BindGroupLayout,
    /// Group 2 with texgen's uniform and the projection resources.
    pub projection_layout: wgpu::BindGroupLayout,
    /// The same two for combiner-stage pipelines: a texgen uniform per texture slot.
    pub slots_texgen_layout: wgpu::BindGroupLayout,
    pub slots_projection_layout: wgpu::BindGroupLayout,
    /// Group 1 for a cube texture: its sampler (1) and the cube (4).
    pub cube_layout: wgpu::BindGroupLayout,
    depth_layout: wgpu::BindGroupLayout,
    depth_pipeline_layout: wgpu::PipelineLayout,
    depth_module: wgpu::ShaderModule,
    /// Depth-pass pipelines by slope-scaled bias (its bits).
    depth_pipelines: HashMap<u32, wgpu::RenderPipeline>,
    samplers: Option<(wgpu::Sampler, wgpu::Sampler, wgpu::Sampler)>,
}

fn vertex_fragment(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    // Gouraud and flat shading evaluate the light model, shadows included, per vertex.
    entry(binding, wgpu::ShaderStages::VERTEX_FRAGMENT, ty)
}

impl State {
    pub fn new(device: &wgpu::Device) -> State {
        let layouts = |uses: usize, label: &str| {
            let texgen = vertex_fragment(0, uniform(true, uses * std::mem::size_of::<TexGenUniform>()));
            let texgen_layout =
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &[texgen] });
            let array = |binding, sample_type| {
                vertex_fragment(
                    binding,
                    wgpu::BindingType::Texture { sample_type, view_dimension: wgpu::TextureViewDimension::D2Array, multisampled: false },
                )
            };
            let projection_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(&format!("{label}+projection")),
                entries: &[
                    texgen,
                    vertex_fragment(1, uniform(false, std::mem::size_of::<ProjectionUniform>())),
                    array(2, wgpu::TextureSampleType::Float { filterable: true }),
                    vertex_fragment(3, FILTERING_SAMPLER),
                    array(4, wgpu::TextureSampleType::Depth),
                    vertex_fragment(5, COMPARISON_SAMPLER),
                    vertex_fragment(6, COMPARISON_SAMPLER),
                    vertex_fragment(7, storage(true, Some(4))),
                ],
            });
            (texgen_layout, projection_layout)
        };
        let (texgen_layout, projection_layout) = layouts(1, "texgen");
        let (slots_texgen_layout, slots_projection_layout) = layouts(footprint_scene::limits::MAX_TEXTURE_SLOTS, "texgen slots");
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let cube_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cube texture"),
            entries: &[entry(1, fragment, FILTERING_SAMPLER), entry(4, fragment, texture(wgpu::TextureViewDimension::Cube, true))],
        });
        let depth_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow depth"),
            entries: &[entry(0, wgpu::ShaderStages::VERTEX, uniform(true, 64)), entry(1, wgpu::ShaderStages::VERTEX, storage(true, None))],
        });
        let depth_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow depth"),
            bind_group_layouts: &[Some(&depth_layout)],
            immediate_size: 0,
        });
        let depth_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow_depth.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADOW_DEPTH_WGSL.into()),
        });
        State {
            texgen_layout,
            projection_layout,
            slots_texgen_layout,
            slots_projection_layout,
            cube_layout,
            depth_layout,
            depth_pipeline_layout,
            depth_module,
            depth_pipelines: HashMap::new(),
            samplers: None,
        }
    }

    /// The depth pass's pipeline for a slope-scaled bias; true when it was compiled now.
    fn ensure_depth_pipeline(&mut self, device: &wgpu::Device, slope: f32) -> bool {
        let key = slope.to_bits();
        if self.depth_pipelines.contains_key(&key) {
            return false;
        }
        let attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow depth"),
            layout: Some(&self.depth_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &self.depth_module,
                entry_point: Some("vs_depth"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<footprint_cpu::mesh::Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: SHADOW_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                // The constant term is applied at the comparison, in depth units: the hardware's
                // constant unit for float depth depends on each triangle's depth exponent.
                bias: wgpu::DepthBiasState { constant: 0, slope_scale: slope, clamp: 0.0 },
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        self.depth_pipelines.insert(key, pipeline);
        true
    }

    fn samplers(&mut self, device: &wgpu::Device) -> &(wgpu::Sampler, wgpu::Sampler, wgpu::Sampler) {
        self.samplers.get_or_insert_with(|| {
            let clamp = wgpu::AddressMode::ClampToEdge;
            let base =
                wgpu::SamplerDescriptor { address_mode_u: clamp, address_mode_v: clamp, address_mode_w: clamp, ..Default::default() };
            let linear = wgpu::FilterMode::Linear;
            (
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("projector"),
                    mag_filter: linear,
                    min_filter: linear,
                    ..base.clone()
                }),
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("shadow nearest"),
                    compare: Some(wgpu::CompareFunction::LessEqual),
                    ..base.clone()
                }),
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("shadow linear"),
                    compare: Some(wgpu::CompareFunction::LessEqual),
                    mag_filter: linear,
                    min_filter: linear,
                    ..base
                }),
            )
        })
    }
}

/// What one frame's bind group 2 and depth passes hold.
pub struct Frame {
    pub group: wgpu::BindGroup,
    /// Group 2 for combiner-stage pipelines with texgen (a texgen uniform per slot).
    pub slots_group: Option<wgpu::BindGroup>,
    /// The texgen uniform's stride (one slot per batch).
    pub stride: u64,
    casters: Vec<Caster>,
    depth_group: Option<wgpu::BindGroup>,
    layer_views: Vec<wgpu::TextureView>,
    _keep: Vec<wgpu::Texture>,
    _buffers: Vec<wgpu::Buffer>,
    layer_size: u32,
}

/// Texgen's uniforms, one slot per batch (`stride` bytes apart, the dynamic-offset alignment):
/// a slot holds one uniform, or one per texture slot where a combiner-stage material generates
/// coordinates (then every batch's slot is that size, `uses` uniforms).
fn texgen_uniforms(scene: &Scene, batches: &[Batch], align: u64) -> (Vec<u8>, u64, usize) {
    let one = std::mem::size_of::<TexGenUniform>();
    let slotted = |m: &Material| !m.stages.is_empty() && m.textures.iter().any(footprint_scene::uses::uses_texgen);
    let uses = if batches.iter().any(|b| slotted(&scene.materials[&b.material])) { footprint_scene::limits::MAX_TEXTURE_SLOTS } else { 1 };
    let stride = ((uses * one) as u64).next_multiple_of(align);
    let mut bytes = vec![0u8; (stride * batches.len().max(1) as u64) as usize];
    for (i, b) in batches.iter().enumerate() {
        let m = &scene.materials[&b.material];
        let tus: Vec<Option<&TextureUse>> =
            if slotted(m) { (0..uses).map(|k| m.textures.get(k)).collect() } else { vec![m.base_color_texture.as_ref()] };
        for (k, tu) in tus.into_iter().enumerate() {
            let u = projection::texgen_uniform(scene, tu);
            bytes[i * stride as usize + k * one..][..one].copy_from_slice(bytemuck::bytes_of(&u));
        }
    }
    (bytes, stride, uses)
}

/// The projectors' images as layers of one array texture (a 1×1 white one when there are none).
fn projector_textures(gpu: &Gpu, projector_images: &[&PreparedTexture], add: &mut dyn FnMut(serde_json::Value)) -> wgpu::Texture {
    let (pw, ph) = projector_images.first().map_or((1, 1), |t| (t.image.width, t.image.height));
    let srgb = projector_images.first().is_none_or(|t| t.srgb);
    let white = [255u8; 4];
    let layers: Vec<&[u8]> =
        if projector_images.is_empty() { vec![&white] } else { projector_images.iter().map(|t| t.image.texels.as_slice()).collect() };
    let (ptex, pdesc) = gpu.rgba8_layers("projector textures", pw, ph, srgb, &layers);
    let mut record = texture_record("projector textures", "projector textures", &pdesc);
    record["layers"] = json!(pdesc.size.depth_or_array_layers);
    add(record);
    ptex
}

/// Build bind group 2 for a frame: texgen uniforms for every batch, and with `projection` the
/// projector textures, shadow maps, samplers and matrices. `add` records each resource.
#[allow(clippy::too_many_arguments)]
pub fn frame(
    state: &mut State,
    gpu: &Gpu,
    scene: &Scene,
    batches: &[Batch],
    projector_images: &[&PreparedTexture],
    instance_buffer: &wgpu::Buffer,
    projection: bool,
    add: &mut dyn FnMut(serde_json::Value),
    compiled: &mut u64,
) -> Result<Frame, Failure> {
    let device = &gpu.device;
    let align = device.limits().min_uniform_buffer_offset_alignment as u64;
    let one = std::mem::size_of::<TexGenUniform>();
    let (texgen_bytes, stride, uses) = texgen_uniforms(scene, batches, align);
    let buffer = |add: &mut dyn FnMut(serde_json::Value), label: &str, bytes: &[u8], usage| {
        add(json!({"kind": "buffer", "label": label, "bytes": bytes.len()}));
        crate::util::buffer_with(gpu, label, bytes, usage)
    };
    let texgen_buffer = buffer(add, "texgen uniforms", &texgen_bytes, wgpu::BufferUsages::UNIFORM);
    let texgen_binding = |uses: usize| {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &texgen_buffer,
            offset: 0,
            size: wgpu::BufferSize::new((uses * one) as u64),
        })
    };
    if !projection {
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("texgen"),
            layout: &state.texgen_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: texgen_binding(1) }],
        });
        let slots_group = (uses > 1).then(|| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("texgen slots"),
                layout: &state.slots_texgen_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: texgen_binding(uses) }],
            })
        });
        return Ok(Frame {
            group,
            slots_group,
            stride,
            casters: Vec::new(),
            depth_group: None,
            layer_views: Vec::new(),
            _keep: Vec::new(),
            _buffers: vec![texgen_buffer],
            layer_size: 1,
        });
    }
    let projection_buffer =
        buffer(add, "projection uniforms", bytemuck::bytes_of(&projection::projection_uniform(scene)), wgpu::BufferUsages::UNIFORM);
    let masks = projection::cull_masks(scene, batches);
    let cull_buffer = buffer(add, "projector cull masks", bytemuck::cast_slice(&masks), wgpu::BufferUsages::STORAGE);
    let ptex = projector_textures(gpu, projector_images, add);
    // Shadow maps: one layer per caster, each the size of the largest (1×1 when none casts).
    let casters: Vec<Caster> = projection::casters(scene).into_iter().map(|(c, _)| c).collect();
    let layer_size = projection::shadow_layer_size(scene);
    let sdesc = wgpu::TextureDescriptor {
        label: Some("shadow maps"),
        size: wgpu::Extent3d { width: layer_size, height: layer_size, depth_or_array_layers: casters.len().max(1) as u32 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: SHADOW_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    };
    let stex = device.create_texture(&sdesc);
    let mut record = texture_record(
        "shadow maps",
        if casters.is_empty() { "shadow maps (none cast: a 1×1 placeholder)" } else { "shadow maps" },
        &sdesc,
    );
    record["layers"] = json!(sdesc.size.depth_or_array_layers);
    add(record);
    let layer_views: Vec<wgpu::TextureView> = (0..casters.len() as u32)
        .map(|l| {
            stex.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: l,
                array_layer_count: Some(1),
                ..Default::default()
            })
        })
        .collect();
    let mut depth_group = None;
    let mut caster_buffer = None;
    if !casters.is_empty() {
        let cstride = 64u64.next_multiple_of(align);
        let mut bytes = vec![0u8; (cstride * casters.len() as u64) as usize];
        for (i, c) in casters.iter().enumerate() {
            bytes[i * cstride as usize..][..64].copy_from_slice(bytemuck::bytes_of(&c.view_proj.to_cols_array_2d()));
            *compiled += state.ensure_depth_pipeline(device, c.slope_bias) as u64;
        }
        let cb = buffer(add, "shadow caster matrices", &bytes, wgpu::BufferUsages::UNIFORM);
        depth_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow depth"),
            layout: &state.depth_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &cb,
                        offset: 0,
                        size: wgpu::BufferSize::new(64),
                    }),
                },
                wgpu::BindGroupEntry { binding: 1, resource: instance_buffer.as_entire_binding() },
            ],
        }));
        caster_buffer = Some(cb);
    }
    let pview =
        ptex.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
    let sview =
        stex.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
    state.samplers(device);
    let (psampler, nearest, linear) = state.samplers.as_ref().expect("made above");
    for label in ["projector", "shadow nearest", "shadow linear"] {
        add(json!({"kind": "sampler", "label": label, "bytes": 0}));
    }
    let group_with = |uses: usize, layout, label| {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: texgen_binding(uses) },
                wgpu::BindGroupEntry { binding: 1, resource: projection_buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&pview) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(psampler) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&sview) },
                wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::Sampler(nearest) },
                wgpu::BindGroupEntry { binding: 6, resource: wgpu::BindingResource::Sampler(linear) },
                wgpu::BindGroupEntry { binding: 7, resource: cull_buffer.as_entire_binding() },
            ],
        })
    };
    let group = group_with(1, &state.projection_layout, "texgen+projection");
    let slots_group = (uses > 1).then(|| group_with(uses, &state.slots_projection_layout, "texgen slots+projection"));
    let mut buffers = vec![texgen_buffer, projection_buffer, cull_buffer];
    buffers.extend(caster_buffer);
    Ok(Frame { group, slots_group, stride, casters, depth_group, layer_views, _keep: vec![ptex, stex], _buffers: buffers, layer_size })
}

impl Frame {
    pub fn has_depth_passes(&self) -> bool {
        !self.casters.is_empty()
    }

    /// The casters' depth passes (before the main pass); `timestamps` brackets them all.
    pub fn encode_depth_passes(
        &self,
        state: &State,
        encoder: &mut wgpu::CommandEncoder,
        meshes: Meshes,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
        align: u64,
    ) {
        let Meshes { vertex_buffer, index_buffer, draws } = meshes;
        let n = self.casters.len();
        for (i, c) in self.casters.iter().enumerate() {
            // The first pass writes the start, the last the end (passes between write none).
            let writes = timestamps.filter(|_| i == 0 || i + 1 == n).map(|(q, base)| wgpu::RenderPassTimestampWrites {
                query_set: q,
                beginning_of_pass_write_index: (i == 0).then_some(base),
                end_of_pass_write_index: (i + 1 == n).then_some(base + 1),
            });
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow depth"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.layer_views[i],
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: writes,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            // A smaller map than the layer renders into its top-left corner; the rest stays
            // cleared to the far plane (lit).
            pass.set_viewport(0.0, 0.0, c.resolution as f32, c.resolution as f32, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, c.resolution.min(self.layer_size), c.resolution.min(self.layer_size));
            pass.set_pipeline(&state.depth_pipelines[&c.slope_bias.to_bits()]);
            pass.set_bind_group(
                0,
                self.depth_group.as_ref().expect("casters have a depth group"),
                &[(i as u64 * 64u64.next_multiple_of(align)) as u32],
            );
            pass.set_vertex_buffer(0, vertex_buffer.slice(..));
            pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            for (range, base, instances) in draws {
                pass.draw_indexed(range.clone(), *base, instances.clone());
            }
        }
    }

    /// The depth passes as the stats list them.
    pub fn pass_record(&self, gpu_ms: Option<f64>) -> serde_json::Value {
        json!({
            "name": "shadow_depth", "kind": "render", "gpu_time_ms": gpu_ms,
            "casters": self.casters.iter().map(|c| json!({"caster": c.label, "resolution": c.resolution, "slope_bias": c.slope_bias})).collect::<Vec<_>>(),
            "targets": ["shadow maps"],
        })
    }
}
