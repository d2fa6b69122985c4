//! Full-scene antialiasing: the targets and passes `output.antialiasing` adds to a frame.
//!
//! - MSAA: the main pass draws into a multisampled colour and depth target (pipelines built
//!   with that sample count) and resolves into the colour target.
//! - SSAA: the main pass runs once per sample position, with the camera shifted by the
//!   sub-pixel offset, into one layer each of a texture array; `downsample.wgsl` filters the
//!   layers into the colour target.
//! - FXAA and MLAA: the main pass draws into an input texture that the post-process passes
//!   (`fxaa.wgsl`; `mlaa.wgsl`'s edges, weights, blend) read, the last writing the colour target.
//! - SMAA: the `smaa` crate (the reference SMAA.hlsl, its area and search textures; vendored
//!   in `renderer/vendor/smaa/` to choose the scene's preset) owns its
//!   input, edges and weights targets and records its three passes into a submission of its
//!   own; the main pass draws into its input, and two empty timestamped compute passes
//!   bracket its submission, so its three passes are timed as one.
//!
//! Nothing here is made for `none`: the frame then has exactly the targets and passes it had
//! before antialiasing existed.

use crate::bind_layout::{entry, texture, FILTERING_SAMPLER};
use crate::device::TARGET_FORMAT;
use crate::util::texture_record;
use footprint_scene::{Antialiasing, Scene, SmaaPreset, SsaaGrid};
use glam::{Mat4, Vec3};
use std::collections::HashMap;

/// Shared by the post-process shaders: the full-screen triangle and perceptual luma.
pub const POST_WGSL: &str = include_str!("../../../../../wgsl/antialiasing/post.wgsl");
pub const DOWNSAMPLE_WGSL: &str = include_str!("../../../../../wgsl/antialiasing/downsample.wgsl");
pub const FXAA_WGSL: &str = include_str!("../../../../../wgsl/antialiasing/fxaa.wgsl");
pub const MLAA_WGSL: &str = include_str!("../../../../../wgsl/antialiasing/mlaa.wgsl");
pub const COVERAGE_PROBE_WGSL: &str = include_str!("../../../../../wgsl/antialiasing/coverage_probe.wgsl");
/// MLAA's edge flags (0 or 1 per side): two 8-bit channels suffice.
const EDGES_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg8Unorm;

/// A post-process pass's module source: post.wgsl, then the pass.
pub fn post_shader_source(pass: &str) -> String {
    format!("{POST_WGSL}\n{pass}")
}

/// Supersampling's sample positions in the pixel ([0, 1)², y down), n = `factor`.
pub fn sample_positions(factor: u32, grid: SsaaGrid) -> Vec<[f32; 2]> {
    let n = factor as f32;
    let mut out = Vec::with_capacity((factor * factor) as usize);
    for j in 0..factor {
        for i in 0..factor {
            let (i, j) = (i as f32, j as f32);
            out.push(match grid {
                SsaaGrid::Ordered => [(i + 0.5) / n, (j + 0.5) / n],
                // The lattice spanned by (n, −1)/n² and (1, n)/n²: the ordered grid rotated by
                // atan(1/n) and scaled so that it still tiles the pixel.
                SsaaGrid::Rotated => [(n * i + j + 0.5) / (n * n), (n * j + n - 1.0 - i + 0.5) / (n * n)],
            });
        }
    }
    out
}

/// `view_proj` with the image moved so that each pixel's centre sees the scene at sample
/// position `s` of the pixel instead: pixel x then samples the scene at x + s.
pub fn jittered(view_proj: Mat4, s: [f32; 2], width: u32, height: u32) -> Mat4 {
    // Normalised device x grows right and y up, pixel rows grow down; a clip-space
    // translation by d·w moves the image by d in device coordinates.
    let dx = (0.5 - s[0]) * 2.0 / width as f32;
    let dy = -(0.5 - s[1]) * 2.0 / height as f32;
    Mat4::from_translation(Vec3::new(dx, dy, 0.0)) * view_proj
}

/// The scene as supersampling renders each sample: every sampler's LOD bias lowered by
/// log2(factor), so that a sample reads the texture at its own footprint (a pixel's
/// derivatives over factor, as a factor× larger image would), not at the pixel's.
pub fn sample_scene(scene: &Scene) -> Option<Scene> {
    let Antialiasing::Ssaa { factor, .. } = scene.output.antialiasing else { return None };
    let mut s = scene.clone();
    for sampler in s.samplers.values_mut() {
        sampler.lod_bias = (sampler.lod_bias - (factor as f32).log2()).max(-16.0);
    }
    Some(s)
}

/// The main pass's multisample count.
pub fn msaa_samples(aa: &Antialiasing) -> u32 {
    match aa {
        Antialiasing::Msaa { samples } => *samples,
        _ => 1,
    }
}

/// The post-process passes, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Post {
    Downsample,
    Fxaa,
    MlaaEdges,
    MlaaWeights,
    MlaaBlend,
    /// The `smaa` crate's edges, weights and blend, in its own submission.
    Smaa,
}

impl Post {
    pub fn name(self) -> &'static str {
        match self {
            Post::Downsample => "downsample",
            Post::Fxaa => "fxaa",
            Post::MlaaEdges => "mlaa_edges",
            Post::MlaaWeights => "mlaa_weights",
            Post::MlaaBlend => "mlaa_blend",
            Post::Smaa => "smaa",
        }
    }

    fn entry_point(self) -> &'static str {
        match self {
            Post::Downsample => "fs_downsample",
            Post::Fxaa => "fs_fxaa",
            Post::MlaaEdges => "fs_edges",
            Post::MlaaWeights => "fs_weights",
            Post::MlaaBlend => "fs_blend",
            Post::Smaa => unreachable!("the smaa crate makes its own pipelines"),
        }
    }

    fn target_format(self) -> wgpu::TextureFormat {
        match self {
            Post::MlaaEdges => EDGES_FORMAT,
            _ => TARGET_FORMAT,
        }
    }

    /// (the targets it reads, the target it writes), as the stats name them.
    pub fn io(self) -> (&'static [&'static str], &'static str) {
        match self {
            Post::Downsample => (&["sample layers"], "colour target"),
            Post::Fxaa => (&["aa input"], "colour target"),
            Post::MlaaEdges => (&["aa input"], "mlaa edges"),
            Post::MlaaWeights => (&["mlaa edges"], "mlaa weights"),
            Post::MlaaBlend => (&["aa input", "mlaa weights"], "colour target"),
            Post::Smaa => (&["aa input", "smaa area texture", "smaa search texture"], "colour target"),
        }
    }
}

pub fn post_passes(aa: &Antialiasing) -> &'static [Post] {
    match aa {
        Antialiasing::None {} | Antialiasing::Msaa { .. } => &[],
        Antialiasing::Ssaa { .. } => &[Post::Downsample],
        Antialiasing::Fxaa {} => &[Post::Fxaa],
        Antialiasing::Mlaa {} => &[Post::MlaaEdges, Post::MlaaWeights, Post::MlaaBlend],
        Antialiasing::Smaa { .. } => &[Post::Smaa],
    }
}

/// What antialiasing keeps between frames, made when a scene first asks: the post-process
/// pipelines, the extra targets per output size and method, and alpha-to-coverage's offset per
/// sample count (measured with coverage_probe.wgsl).
#[derive(Default)]
pub struct State {
    pub post: Option<PostPipelines>,
    pub targets: HashMap<(u32, u32, Antialiasing), Targets>,
    pub coverage_offsets: HashMap<u32, f32>,
}

/// The targets an antialiasing method adds for one output size, with their stats records.
pub struct Targets {
    /// MSAA: the multisampled colour and depth targets.
    pub msaa: Option<(wgpu::TextureView, wgpu::TextureView)>,
    /// SSAA: one view per sample layer, and the whole array for the downsample.
    pub layers: Vec<wgpu::TextureView>,
    pub layer_array: Option<wgpu::TextureView>,
    /// FXAA, MLAA, SMAA: what the main pass renders, and MLAA's edges and weights.
    pub input: Option<wgpu::TextureView>,
    pub edges: Option<wgpu::TextureView>,
    pub weights: Option<wgpu::TextureView>,
    /// SMAA: the crate's target (its input is `input`), locked while it resolves a frame.
    pub smaa: Option<std::sync::Mutex<smaa::SmaaTarget>>,
    pub records: Vec<serde_json::Value>,
    _textures: Vec<wgpu::Texture>,
}

impl Targets {
    pub fn new(gpu: &crate::device::Gpu, width: u32, height: u32, aa: &Antialiasing, depth_format: wgpu::TextureFormat) -> Targets {
        let device = &gpu.device;
        let mut t = Targets {
            msaa: None,
            layers: Vec::new(),
            layer_array: None,
            input: None,
            edges: None,
            weights: None,
            smaa: None,
            records: Vec::new(),
            _textures: Vec::new(),
        };
        let mut make = |label: &'static str, role: &str, format, samples, layers: u32, usage| {
            let desc = wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: layers },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            };
            let texture = device.create_texture(&desc);
            t.records.push(texture_record(label, role, &desc));
            texture
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let read = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let mut textures = Vec::new();
        match *aa {
            Antialiasing::None {} => {}
            Antialiasing::Msaa { samples } => {
                let colour = make("msaa colour target", "msaa target", TARGET_FORMAT, samples, 1, attach);
                let depth = make("msaa depth target", "msaa target", depth_format, samples, 1, attach);
                t.msaa = Some((colour.create_view(&Default::default()), depth.create_view(&Default::default())));
                textures.extend([colour, depth]);
            }
            Antialiasing::Ssaa { factor, .. } => {
                let n = factor * factor;
                let layers = make("sample layers", "supersample target", TARGET_FORMAT, 1, n, read);
                t.layers = (0..n)
                    .map(|k| {
                        layers.create_view(&wgpu::TextureViewDescriptor {
                            dimension: Some(wgpu::TextureViewDimension::D2),
                            base_array_layer: k,
                            array_layer_count: Some(1),
                            ..Default::default()
                        })
                    })
                    .collect();
                t.layer_array = Some(layers.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2Array),
                    ..Default::default()
                }));
                textures.push(layers);
            }
            Antialiasing::Smaa { preset } => {
                let quality = match preset {
                    SmaaPreset::Low => smaa::ShaderQuality::Low,
                    SmaaPreset::Medium => smaa::ShaderQuality::Medium,
                    SmaaPreset::High => smaa::ShaderQuality::High,
                    SmaaPreset::Ultra => smaa::ShaderQuality::Ultra,
                };
                let mut target =
                    smaa::SmaaTarget::with_quality(device, &gpu.queue, width, height, TARGET_FORMAT, smaa::SmaaMode::Smaa1X, quality);
                // The frame's view is the crate's input target; forgetting the frame keeps it
                // from resolving now (it resolves when dropped, and holds only borrows).
                let unused = device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some("smaa unused output"),
                        size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: TARGET_FORMAT,
                        usage: attach,
                        view_formats: &[],
                    })
                    .create_view(&Default::default());
                let frame = target.start_frame(device, &gpu.queue, &unused);
                t.input = Some((*frame).clone());
                std::mem::forget(frame);
                t.smaa = Some(std::sync::Mutex::new(target));
                // The crate's textures, as it makes them: recorded for the stats, not made here.
                let sized = |w, h, format| wgpu::TextureDescriptor {
                    label: None,
                    size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: read,
                    view_formats: &[],
                };
                for (label, role, desc) in [
                    ("aa input", "post-process input", sized(width, height, TARGET_FORMAT)),
                    ("smaa edges", "post-process target", sized(width, height, EDGES_FORMAT)),
                    ("smaa weights", "post-process target", sized(width, height, wgpu::TextureFormat::Rgba8Unorm)),
                    ("smaa area texture", "post-process table", sized(160, 560, wgpu::TextureFormat::Rg8Unorm)),
                    ("smaa search texture", "post-process table", sized(64, 16, wgpu::TextureFormat::R8Unorm)),
                ] {
                    t.records.push(texture_record(label, role, &desc));
                }
            }
            Antialiasing::Fxaa {} | Antialiasing::Mlaa {} => {
                let input = make("aa input", "post-process input", TARGET_FORMAT, 1, 1, read);
                t.input = Some(input.create_view(&Default::default()));
                textures.push(input);
                if matches!(aa, Antialiasing::Mlaa {}) {
                    let edges = make("mlaa edges", "post-process target", EDGES_FORMAT, 1, 1, read);
                    let weights = make("mlaa weights", "post-process target", TARGET_FORMAT, 1, 1, read);
                    t.edges = Some(edges.create_view(&Default::default()));
                    t.weights = Some(weights.create_view(&Default::default()));
                    textures.extend([edges, weights]);
                }
            }
        }
        t._textures = textures;
        t
    }

    /// SMAA: the crate's three passes from its input into `colour`, in a submission of their
    /// own, bracketed by two empty compute passes that write `timestamps` (begin, end) when
    /// the frame is timed.
    pub fn resolve_smaa(&self, gpu: &crate::device::Gpu, colour: &wgpu::TextureView, timestamps: Option<(&wgpu::QuerySet, u32)>) {
        let mark = |index: u32| {
            let Some((set, at)) = timestamps else { return };
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("smaa timestamp") });
            let (begin, end) = if index == 0 { (Some(at), None) } else { (None, Some(at + 1)) };
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("smaa timestamp"),
                timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: begin,
                    end_of_pass_write_index: end,
                }),
            });
            gpu.queue.submit([encoder.finish()]);
        };
        let mut target = self.smaa.as_ref().expect("smaa targets").lock().unwrap_or_else(|e| e.into_inner());
        mark(0);
        target.start_frame(&gpu.device, &gpu.queue, colour).resolve();
        mark(1);
    }
}

/// The post-process pipelines, each compiled when a frame first needs it.
pub struct PostPipelines {
    layout: wgpu::BindGroupLayout,
    array_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    pipelines: HashMap<Post, wgpu::RenderPipeline>,
}

impl PostPipelines {
    pub fn new(device: &wgpu::Device) -> PostPipelines {
        let texture_entry = |binding, dim| entry(binding, wgpu::ShaderStages::FRAGMENT, texture(dim, true));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("post-process"),
            entries: &[
                texture_entry(0, wgpu::TextureViewDimension::D2),
                texture_entry(1, wgpu::TextureViewDimension::D2),
                entry(2, wgpu::ShaderStages::FRAGMENT, FILTERING_SAMPLER),
            ],
        });
        let array_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("downsample"),
            entries: &[texture_entry(0, wgpu::TextureViewDimension::D2Array)],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("post-process linear clamp"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        PostPipelines { layout, array_layout, sampler, pipelines: HashMap::new() }
    }

    /// Compile the pipeline of `post` unless it exists; true when it was compiled now.
    pub fn ensure(&mut self, device: &wgpu::Device, post: Post, cache: Option<&wgpu::PipelineCache>) -> bool {
        if post == Post::Smaa || self.pipelines.contains_key(&post) {
            return false;
        }
        let (file, source) = match post {
            Post::Downsample => ("post.wgsl+downsample.wgsl", DOWNSAMPLE_WGSL),
            Post::Fxaa => ("post.wgsl+fxaa.wgsl", FXAA_WGSL),
            _ => ("post.wgsl+mlaa.wgsl", MLAA_WGSL),
        };
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(file),
            source: wgpu::ShaderSource::Wgsl(post_shader_source(source).into()),
        });
        let group = if post == Post::Downsample { &self.array_layout } else { &self.layout };
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(post.name()),
            bind_group_layouts: &[Some(group)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(post.name()),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(post.entry_point()),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState { format: post.target_format(), blend: None, write_mask: wgpu::ColorWrites::ALL })],
            }),
            multiview_mask: None,
            cache,
        });
        self.pipelines.insert(post, pipeline);
        true
    }

    /// Record `post` into `encoder`, writing `colour` (the colour target) where it is the last.
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        post: Post,
        t: &Targets,
        colour: &wgpu::TextureView,
        timestamps: Option<wgpu::RenderPassTimestampWrites>,
    ) {
        let group = match post {
            Post::Downsample => device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("downsample"),
                layout: &self.array_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(t.layer_array.as_ref().expect("ssaa targets")),
                }],
            }),
            _ => {
                let (a, b) = match post {
                    Post::MlaaWeights => (t.edges.as_ref(), t.edges.as_ref()),
                    Post::MlaaBlend => (t.input.as_ref(), t.weights.as_ref()),
                    _ => (t.input.as_ref(), t.input.as_ref()),
                };
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(post.name()),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(a.expect("post-process targets")) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(b.expect("post-process targets")) },
                        wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                    ],
                })
            }
        };
        let target = match post {
            Post::MlaaEdges => t.edges.as_ref().expect("mlaa targets"),
            Post::MlaaWeights => t.weights.as_ref().expect("mlaa targets"),
            _ => colour,
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(post.name()),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipelines[&post]);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// The offset that makes the device's alpha-to-coverage cover the nearest whole number of
/// samples on average: minus the mean excess of the covered share over the alpha, measured
/// with wgsl/antialiasing/coverage_probe.wgsl over alphas spread evenly in (0, 1) (64 columns × 16 rows,
/// so a dithering device is averaged over its pattern). lavapipe covers ⌈alpha × samples⌉
/// samples, a bias of half a sample, so its offset is −1/(2 × samples).
pub fn measure_coverage_offset(gpu: &crate::device::Gpu, samples: u32) -> Result<f32, footprint_scene::error::Failure> {
    use footprint_scene::error::Failure;
    const WIDTH: u32 = 64;
    const HEIGHT: u32 = 16;
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("coverage_probe.wgsl"),
        source: wgpu::ShaderSource::Wgsl(post_shader_source(COVERAGE_PROBE_WGSL).into()),
    });
    let constants = [("PROBE_WIDTH", WIDTH as f64)];
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("coverage probe"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState { count: samples, mask: !0, alpha_to_coverage_enabled: true },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_probe"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, zero_initialize_workgroup_memory: false },
            targets: &[Some(wgpu::ColorTargetState { format: TARGET_FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let texture = |samples, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("coverage probe"),
            size: wgpu::Extent3d { width: WIDTH, height: HEIGHT, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format: TARGET_FORMAT,
            usage,
            view_formats: &[],
        })
    };
    let msaa = texture(samples, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let resolved = texture(1, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let row = WIDTH * 8; // a multiple of 256, as copies need
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("coverage probe"),
        size: (row * HEIGHT) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let (view, resolve) = (msaa.create_view(&Default::default()), resolved.create_view(&Default::default()));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("coverage probe"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: Some(&resolve),
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Discard },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.draw(0..3, 0..1);
    }
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { texture: &resolved, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(HEIGHT) },
        },
        wgpu::Extent3d { width: WIDTH, height: HEIGHT, depth_or_array_layers: 1 },
    );
    gpu.queue.submit([encoder.finish()]);
    let bytes = crate::util::map_read(gpu, &readback)?;
    gpu.take_errors()?;
    let texels: &[u16] = bytemuck::cast_slice(&bytes);
    let mut excess = 0.0f64;
    for (i, red) in texels.chunks_exact(4).map(|t| half::f16::from_bits(t[0]).to_f32() as f64).enumerate() {
        let alpha = ((i as u32 % WIDTH) as f64 + 0.5) / WIDTH as f64;
        excess += red - alpha;
    }
    let offset = -(excess / (WIDTH * HEIGHT) as f64) as f32;
    if !offset.is_finite() || offset.abs() > 0.5 {
        return Err(Failure::Device(format!(
            "alpha-to-coverage with {samples} samples covers an implausible share (mean excess {:.3})",
            -offset
        )));
    }
    Ok(offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_grids_put_one_sample_in_each_cell_and_the_rotated_one_in_each_row_and_column() {
        for n in 2..=8u32 {
            for grid in [SsaaGrid::Ordered, SsaaGrid::Rotated] {
                let s = sample_positions(n, grid);
                assert_eq!(s.len(), (n * n) as usize);
                // Stratified: one sample in each of the n×n cells.
                let mut cells: Vec<(u32, u32)> = s.iter().map(|p| ((p[0] * n as f32) as u32, (p[1] * n as f32) as u32)).collect();
                cells.sort_unstable();
                cells.dedup();
                assert_eq!(cells.len(), (n * n) as usize, "{grid:?} {n}");
                let distinct = |axis: usize| {
                    let mut v: Vec<u32> = s.iter().map(|p| (p[axis] * (n * n) as f32) as u32).collect();
                    v.sort_unstable();
                    v.dedup();
                    v.len() as u32
                };
                let want = if grid == SsaaGrid::Rotated { n * n } else { n };
                assert_eq!((distinct(0), distinct(1)), (want, want), "{grid:?} {n}");
            }
        }
        // The classic 2×2 rotated grid (RGSS).
        assert_eq!(sample_positions(2, SsaaGrid::Rotated), vec![[0.125, 0.375], [0.625, 0.125], [0.375, 0.875], [0.875, 0.625]]);
    }

    #[test]
    fn a_jittered_camera_samples_the_scene_at_the_sample_position() {
        // A point at pixel position (10.25, 20.75) of a 64×32 image (x right, y down) lands on
        // the centre of pixel (10, 20) when the sample position is (0.25, 0.75).
        let (w, h) = (64u32, 32u32);
        let ndc = glam::Vec4::new(2.0 * 10.25 / w as f32 - 1.0, 1.0 - 2.0 * 20.75 / h as f32, 0.5, 1.0);
        let moved = jittered(Mat4::IDENTITY, [0.25, 0.75], w, h) * ndc;
        let px = ((moved.x + 1.0) / 2.0 * w as f32, (1.0 - moved.y) / 2.0 * h as f32);
        assert!((px.0 - 10.5).abs() < 1e-4 && (px.1 - 20.5).abs() < 1e-4, "{px:?}");
    }
}
