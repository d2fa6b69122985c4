//! Multipass and multitexturing in the main pass: combiner stages over the fixed texture
//! slots (`fs_stages`), the render-to-texture mirror (`fs_mirror`) and environment mapping
//! (`fs_environment`), all in wgsl/multipass/multipass.wgsl, and their bind-group layouts. The
//! passes that render a mirror's or an environment's texture are the frame graph's
//! (`footprint_cpu::graph`).

pub mod cube_mips;

use crate::bind_layout::{entry, texture, uniform, FILTERING_SAMPLER};
use footprint_cpu::uniforms::StageUniform;
use footprint_scene::limits::MAX_TEXTURE_SLOTS;

/// Multitexturing stages, the render-to-texture mirror and environment mapping, appended to
/// scene.wgsl.
pub const MULTIPASS_WGSL: &str = include_str!("../../../../../wgsl/multipass/multipass.wgsl");

/// Group 1 of combiner-stage pipelines (the texture slots, their samplers and the stage
/// uniforms) and of environment-mapped ones (the cube and its sampler).
pub struct Multipass {
    pub stages_layout: wgpu::BindGroupLayout,
    pub stages_pipeline_layout: wgpu::PipelineLayout,
    pub environment_layout: wgpu::BindGroupLayout,
    pub environment_pipeline_layout: wgpu::PipelineLayout,
    /// A dynamic cube's mip chain (made on first use, by a scene whose dynamic cube reads mips).
    pub dynamic_mips: Option<cube_mips::DynamicCubeMips>,
}

impl Multipass {
    pub fn new(device: &wgpu::Device, frame_layout: &wgpu::BindGroupLayout) -> Multipass {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let texture_entry = |binding| entry(binding, fragment, texture(wgpu::TextureViewDimension::D2, true));
        let sampler_entry = entry(1, fragment, FILTERING_SAMPLER);
        let mut stage_entries: Vec<wgpu::BindGroupLayoutEntry> = (0..MAX_TEXTURE_SLOTS as u32).map(|i| texture_entry(4 + i)).collect();
        stage_entries.extend((0..MAX_TEXTURE_SLOTS as u32).map(|i| wgpu::BindGroupLayoutEntry { binding: 8 + i, ..sampler_entry }));
        stage_entries.push(entry(12, fragment, uniform(false, std::mem::size_of::<StageUniform>())));
        let stages_layout = device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("texture slots+stages"), entries: &stage_entries });
        let environment_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("environment cube"),
            entries: &[entry(13, fragment, texture(wgpu::TextureViewDimension::Cube, true)), entry(14, fragment, FILTERING_SAMPLER)],
        });
        let pipeline_layout = |label, group: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(frame_layout), Some(group)],
                immediate_size: 0,
            })
        };
        let stages_pipeline_layout = pipeline_layout("stages", &stages_layout);
        let environment_pipeline_layout = pipeline_layout("environment", &environment_layout);
        Multipass { stages_layout, stages_pipeline_layout, environment_layout, environment_pipeline_layout, dynamic_mips: None }
    }
}
