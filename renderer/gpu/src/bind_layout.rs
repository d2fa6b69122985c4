//! The few shapes every bind-group layout here is made of, one function each, so a layout
//! reads as its bindings' kinds and a kind is spelled once.

use wgpu::{
    BindGroupLayoutEntry, BindingType, BufferBindingType, BufferSize, SamplerBindingType, ShaderStages, TextureSampleType,
    TextureViewDimension,
};

pub fn entry(binding: u32, visibility: ShaderStages, ty: BindingType) -> BindGroupLayoutEntry {
    BindGroupLayoutEntry { binding, visibility, ty, count: None }
}

/// A uniform buffer of `size` bytes (checked at bind time), `dynamic` with a per-draw offset.
pub fn uniform(dynamic: bool, size: usize) -> BindingType {
    BindingType::Buffer { ty: BufferBindingType::Uniform, has_dynamic_offset: dynamic, min_binding_size: BufferSize::new(size as u64) }
}

/// A storage buffer of at least `min_size` bytes (`None`: any size, the shader's array is
/// runtime-sized).
pub fn storage(read_only: bool, min_size: Option<usize>) -> BindingType {
    BindingType::Buffer {
        ty: BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: min_size.and_then(|s| BufferSize::new(s as u64)),
    }
}

/// A float texture, `filterable` when a filtering sampler reads it.
pub fn texture(view_dimension: TextureViewDimension, filterable: bool) -> BindingType {
    BindingType::Texture { sample_type: TextureSampleType::Float { filterable }, view_dimension, multisampled: false }
}

pub const FILTERING_SAMPLER: BindingType = BindingType::Sampler(SamplerBindingType::Filtering);
pub const COMPARISON_SAMPLER: BindingType = BindingType::Sampler(SamplerBindingType::Comparison);
