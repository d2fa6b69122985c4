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

/// EWA's cut: texels with dᵀ Σ⁻¹ d < EWA_RADIUS2 are weighed, Σ the weights' covariance (2σ).
pub const EWA_RADIUS2: f32 = 4.0;
/// Entries of EWA's Gaussian weight table (pbrt-v4 uses 128).
pub const EWA_WEIGHT_COUNT: usize = 128;

/// The variance, per unit width², of the Gaussian EWA stands in for a box of width w with: the
/// one whose frequency response exp(-2π²σ²f²) falls to ½ where the box's sinc(w f) does, at
/// w f = x with sin(πx)/(πx) = ½ (x ≈ 0.6034), so σ² = ln 2 / (2π² x²) ≈ 0.0964 — where the
/// box's own variance, 1/12, gives a Gaussian measured 1.1–1.2× the FLIP (docs/filtering.md).
pub fn ewa_box_variance() -> f32 {
    let pi = std::f64::consts::PI;
    // Bisection on sinc(x) = ½ over (0, 1), where sinc falls from 1 to 0.
    let (mut lo, mut hi) = (0.1f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if (pi * mid).sin() / (pi * mid) > 0.5 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let x = 0.5 * (lo + hi);
    (std::f64::consts::LN_2 / (2.0 * pi * pi * x * x)) as f32
}

/// EWA's weight table, indexed by q = dᵀ Σ⁻¹ d / EWA_RADIUS2 in [0, 1): the Gaussian
/// exp(-q R² / 2) shifted to reach 0 at the cut (R² = 4 makes it pbrt-v4's exp(-2 q) - exp(-2)).
/// A table read costs a load per tap where `exp` costs a polynomial (measured on docs/filtering.md).
pub fn ewa_weights() -> Vec<f32> {
    let edge = (-0.5 * EWA_RADIUS2).exp();
    (0..EWA_WEIGHT_COUNT).map(|i| (-0.5 * EWA_RADIUS2 * i as f32 / EWA_WEIGHT_COUNT as f32).exp() - edge).collect()
}

/// The variance of EWA's truncated, shifted weights along any axis, as a fraction of the
/// untruncated Gaussian's σ²: for w(r) = exp(-r²/2) - c on r < R (c = exp(-R²/2)), half of
/// E[r²] = (2 (1 - c (1 + R²/2)) - c R⁴/4) / (1 - c - c R²/2). At R = 2 it is 0.545: without
/// it the filter is 26% narrower in σ than the footprint it stands for.
pub fn ewa_variance_fraction() -> f32 {
    let r2 = EWA_RADIUS2;
    let c = (-0.5 * r2).exp();
    0.5 * (2.0 * (1.0 - c * (1.0 + 0.5 * r2)) - c * r2 * r2 / 4.0) / (1.0 - c - 0.5 * c * r2)
}

/// Whether this build's shader filters output their tap counts instead of colours (the
/// `tap-count` feature: a measuring build, see docs/filtering.md; never a scene's choice).
pub const COUNT_TAPS: bool = cfg!(feature = "tap-count");

/// The filtering library as the main shader includes it: EWA's constants, then filtering.wgsl.
pub fn shader_library() -> String {
    let weights: Vec<String> = ewa_weights().iter().map(|w| format!("{w:?}")).collect();
    format!(
        "const COUNT_TAPS: bool = {COUNT_TAPS};\nconst EWA_RADIUS2: f32 = {EWA_RADIUS2:?};\nconst EWA_EDGE_WEIGHT: f32 = {:?};\nconst EWA_VARIANCE_FRACTION: f32 = {:?};\nconst EWA_BOX_VARIANCE: f32 = {:?};\nconst EWA_WEIGHT_COUNT: u32 = {EWA_WEIGHT_COUNT}u;\n\
         var<private> EWA_WEIGHTS: array<f32, {EWA_WEIGHT_COUNT}> = array<f32, {EWA_WEIGHT_COUNT}>({});\n{FILTERING_WGSL}",
        (-0.5 * EWA_RADIUS2).exp(),
        ewa_variance_fraction(),
        ewa_box_variance(),
        weights.join(", ")
    )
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ewa_variance_fraction_is_the_truncated_weights_variance() {
        // Numerically: the variance along x of w(r) = exp(-r²/2) - c over the disc r < R.
        let r = EWA_RADIUS2.sqrt() as f64;
        let c = (-0.5 * r * r).exp();
        let (mut m0, mut m2) = (0.0f64, 0.0f64);
        let n = 800;
        for i in 0..n {
            for j in 0..n {
                let x = -r + 2.0 * r * (i as f64 + 0.5) / n as f64;
                let y = -r + 2.0 * r * (j as f64 + 0.5) / n as f64;
                let d2 = x * x + y * y;
                if d2 < r * r {
                    let w = (-0.5 * d2).exp() - c;
                    m0 += w;
                    m2 += w * x * x;
                }
            }
        }
        let numeric = m2 / m0;
        assert!((numeric - ewa_variance_fraction() as f64).abs() < 1e-3, "{numeric} vs {}", ewa_variance_fraction());
    }

    #[test]
    fn ewa_box_variance_halves_the_response_where_the_box_does() {
        let v = ewa_box_variance() as f64;
        let pi = std::f64::consts::PI;
        // Where the Gaussian of that variance is at half amplitude, the box's sinc is too.
        let f = (std::f64::consts::LN_2 / (2.0 * pi * pi * v)).sqrt();
        let sinc = (pi * f).sin() / (pi * f);
        assert!((sinc - 0.5).abs() < 1e-5, "sinc {sinc} at {f}");
        // Wider than the box's own variance, narrower than 1/8.
        assert!(v > 1.0 / 12.0 && v < 0.125, "{v}");
        assert!(shader_library().contains(&format!("const EWA_BOX_VARIANCE: f32 = {:?};", ewa_box_variance())));
    }

    #[test]
    fn ewa_weights_fall_from_one_minus_the_edge_to_near_zero() {
        let w = ewa_weights();
        assert_eq!(w.len(), EWA_WEIGHT_COUNT);
        let edge = (-0.5 * EWA_RADIUS2).exp();
        assert!((w[0] - (1.0 - edge)).abs() < 1e-6);
        assert!(w.windows(2).all(|p| p[1] < p[0]) && w[EWA_WEIGHT_COUNT - 1] > 0.0 && w[EWA_WEIGHT_COUNT - 1] < 0.01);
        // The shader reads the table and its constants from the library's head.
        let lib = shader_library();
        assert!(lib.contains(&format!("array<f32, {EWA_WEIGHT_COUNT}>")) && lib.contains("const COUNT_TAPS: bool = false;"));
    }
}
