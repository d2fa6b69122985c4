//! Cube textures from six face images, with a mip chain per face when asked: the static
//! environment cube (`environment.sampler`) and a cube texture read through texgen
//! (`cube_mips`). The faces are the layers of one cube texture, each layer's levels made like a
//! 2D texture's — by `mipgen`'s compute passes (one per face, on that layer alone) or by the
//! CPU reference (`image::mips::mip_chain`) — so a face's chain is exactly the chain its image
//! would get as a 2D texture. Faces are filtered on their own (clamp to edge at the face's
//! border, as the 2D kernels do): a coarse level's texel at a cube edge does not average the
//! neighbouring face's texels, which is where cube mip chains show seams.
//!
//! A dynamic cube (rendered every frame into an rgba16float target) gets its chain from
//! `wgsl/multipass/cube_mips.wgsl` after its six passes, every frame: one dispatch per level,
//! all six layers at once, the box kernel in float.

use crate::device::Gpu;
use crate::techniques::mipgen::{MipGen, PackedFormat};
use crate::util::MipReport;
use footprint_cpu::image::{self, Rgba8};
use footprint_scene::error::Failure;
use footprint_scene::{MipGeneration, MipKernel};
use serde_json::json;
use std::time::Instant;

/// What a cube texture is for: its label and role in the stats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CubeUse {
    /// A material's `environment` with `static` faces.
    Environment,
    /// A `cube` texture read through generated coordinates.
    Texture,
}

/// The six faces (+x, −x, +y, −y, +z, −z; square, one size, one colour space) as one cube
/// texture, with every level when `mips` says how to make them. Returns the texture, its
/// record for the stats and the report of each chain made (one per face).
pub fn upload_cube(
    gpu: &Gpu,
    mipgen: &mut Option<MipGen>,
    what: CubeUse,
    faces: [&Rgba8; 6],
    srgb: bool,
    mips: Option<(MipKernel, MipGeneration)>,
) -> Result<(wgpu::Texture, serde_json::Value, Vec<MipReport>), Failure> {
    let (label, role) = match what {
        CubeUse::Environment => ("static environment cube", "environment cube"),
        CubeUse::Texture => ("cube texture", "cube texture"),
    };
    let side = faces[0].width;
    let levels = if mips.is_some() { image::mips::mip_level_count(side, side) } else { 1 };
    let (method, fallback) = MipGen::method_for(&gpu.device, (side, side), PackedFormat::Rgba8, levels, mips.map(|(_, g)| g));
    let gpu_made = levels > 1 && method == Some(MipGeneration::Gpu);
    let desc = wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: side, height: side, depth_or_array_layers: 6 },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: if srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
        // COPY_SRC: the tests read every face's levels back.
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST
            | if levels > 1 { wgpu::TextureUsages::COPY_SRC } else { wgpu::TextureUsages::empty() },
        // mipgen reads level 0's raw bytes through an rgba8unorm view.
        view_formats: if gpu_made && srgb { &[wgpu::TextureFormat::Rgba8Unorm] } else { &[] },
    };
    let texture = gpu.device.create_texture(&desc);
    let write = |layer: u32, level: u32, l: &Rgba8| {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level,
                origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                aspect: wgpu::TextureAspect::All,
            },
            &l.texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * l.width), rows_per_image: Some(l.height) },
            wgpu::Extent3d { width: l.width, height: l.height, depth_or_array_layers: 1 },
        );
    };
    let mut reports = Vec::new();
    for (layer, face) in (0u32..).zip(faces) {
        write(layer, 0, face);
        let Some((kernel, _)) = mips.filter(|_| levels > 1) else { continue };
        let mut report = if gpu_made {
            mipgen.get_or_insert_with(|| MipGen::new(gpu)).generate_layer(gpu, &texture, layer, (side, side), srgb, kernel)?
        } else {
            let t0 = Instant::now();
            let chain = image::mips::mip_chain(face, srgb, kernel);
            let wall_ms = t0.elapsed().as_secs_f64() * 1000.0;
            for (level, l) in (0u32..).zip(&chain).skip(1) {
                write(layer, level, l);
            }
            MipReport {
                pass: None,
                generation: json!({"method": "cpu", "kernel": kernel, "levels": levels, "wall_ms": wall_ms, "fallback": fallback}),
            }
        };
        report.generation["face"] = json!(layer);
        if let Some(pass) = &mut report.pass {
            pass["face"] = json!(layer);
        }
        reports.push(report);
    }
    let mut record = crate::util::texture_record(label, role, &desc);
    if what == CubeUse::Texture {
        record["layers"] = json!(6);
    }
    if let (true, Some((kernel, _))) = (levels > 1, mips) {
        record["mip_kernel"] = json!(kernel);
        record["mip_generation"] = json!(method);
    }
    Ok((texture, record, reports))
}

/// A cube texture's six faces, which `prepare` stacks top to bottom in one image.
pub fn stacked_faces(stacked: &Rgba8) -> [Rgba8; 6] {
    let side = stacked.width;
    let face = (4 * side * side) as usize;
    std::array::from_fn(|i| Rgba8 { width: side, height: side, texels: stacked.texels[i * face..(i + 1) * face].to_vec() })
}

/// The WGSL of a dynamic cube's mip chain, compiled into the binary.
pub const CUBE_MIPS_WGSL: &str = include_str!("../../../../../wgsl/multipass/cube_mips.wgsl");

/// The compute pipeline of a dynamic cube's chain; made on first use.
pub struct DynamicCubeMips {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

/// One frame's chain of a dynamic cube: a bind group and the output size per level 1...
pub struct DynamicCubeChain {
    levels: Vec<(wgpu::BindGroup, u32)>,
}

impl DynamicCubeMips {
    pub fn new(device: &wgpu::Device) -> DynamicCubeMips {
        let compute = wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("environment mips"),
            entries: &[
                crate::bind_layout::entry(0, compute, crate::bind_layout::texture(wgpu::TextureViewDimension::D2Array, false)),
                crate::bind_layout::entry(
                    1,
                    compute,
                    wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba16Float,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                    },
                ),
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cube_mips.wgsl"),
            source: wgpu::ShaderSource::Wgsl(CUBE_MIPS_WGSL.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("environment mips"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("environment mips"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("downsample"),
            compilation_options: Default::default(),
            cache: None,
        });
        DynamicCubeMips { layout, pipeline }
    }

    /// The bind groups that make levels 1.. of `cube` (six layers), each from the one above.
    pub fn chain(&self, device: &wgpu::Device, cube: &wgpu::Texture) -> DynamicCubeChain {
        let level_view = |level: u32| {
            cube.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                base_mip_level: level,
                mip_level_count: Some(1),
                ..Default::default()
            })
        };
        let levels = (1..cube.mip_level_count())
            .map(|level| {
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("environment mips level"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&level_view(level - 1)) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&level_view(level)) },
                    ],
                });
                (group, (cube.width() >> level).max(1))
            })
            .collect();
        DynamicCubeChain { levels }
    }

    /// Record the chain's dispatches into `encoder` (after the cube's six passes).
    pub fn encode(&self, chain: &DynamicCubeChain, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("environment mips"), timestamp_writes: None });
        pass.set_pipeline(&self.pipeline);
        for (group, side) in &chain.levels {
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(side.div_ceil(8), side.div_ceil(8), 6);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footprint_scene::Procedural;

    /// Level `level` of layer `layer`, read back.
    fn read(gpu: &Gpu, tex: &wgpu::Texture, layer: u32, level: u32) -> Rgba8 {
        let (width, height, texels) = crate::test_support::read_texels(gpu, tex, level, layer, 1, 4);
        Rgba8 { width, height, texels }
    }

    #[test]
    fn every_face_chain_on_the_gpu_is_the_cpu_reference_within_one_level() {
        let Some(gpu) = crate::test_support::test_gpu() else { return };
        // Six different faces (a face's chain written into another layer would show), odd side.
        let side = 37;
        let faces: Vec<Rgba8> = (0..6)
            .map(|seed| image::procedural::procedural(&Procedural::ValueNoise { size: [side, side], cell: 8, octaves: 3, seed }, true))
            .collect();
        let faces: [&Rgba8; 6] = std::array::from_fn(|i| &faces[i]);
        let mut mipgen = None;
        for kernel in [MipKernel::Box, MipKernel::Lanczos3] {
            let (tex, record, reports) =
                upload_cube(gpu, &mut mipgen, CubeUse::Environment, faces, true, Some((kernel, MipGeneration::Gpu))).unwrap();
            assert_eq!(record["mip_generation"], "gpu");
            assert_eq!(reports.len(), 6);
            for (layer, face) in (0u32..).zip(faces) {
                let want = image::mips::mip_chain(face, true, kernel);
                for (level, c) in (0u32..).zip(&want) {
                    let g = read(gpu, &tex, layer, level);
                    let d = g.texels.iter().zip(&c.texels).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
                    assert!(d <= 1, "{kernel:?} face {layer} level {level}: {d}/255 off the CPU reference");
                }
            }
        }
    }
}
