//! The device: choosing the adapter (lavapipe by default), the features we ask for, and what
//! `footprint info` reports.

use footprint_scene::error::Failure;
use std::sync::{Arc, Mutex};

/// The colour target: blendable, filterable, multisample-capable, and precise enough that an
/// 8-bit sRGB texel survives the round trip through it.
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The environment variable that picks an adapter by (part of) its name.
pub const ADAPTER_ENV: &str = "WGPU_ADAPTER_NAME";
/// What lavapipe calls itself in Vulkan's device name.
const LAVAPIPE_NAME: &str = "llvmpipe";

pub struct Gpu {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub timestamps: bool,
    /// Validation and out-of-memory errors the device raised since the last `take_errors`.
    errors: Arc<Mutex<Vec<String>>>,
    /// Why the device was lost, once it is (wgpu's device-lost callback).
    lost: Arc<Mutex<Option<String>>>,
}

/// The features footprint uses when the adapter has them.
fn wanted_features() -> wgpu::Features {
    wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER
        | wgpu::Features::PIPELINE_CACHE
        | wgpu::Features::TEXTURE_COMPRESSION_BC
        // Multisample counts beyond WebGPU's 4 where the adapter has them.
        | wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES
}

/// The MSAA sample counts (above 1) a device on this adapter can render and resolve with the
/// colour and depth formats: WebGPU's 4, and others only with adapter-specific format features.
pub fn msaa_sample_counts(adapter: &wgpu::Adapter) -> Vec<u32> {
    let specific = adapter.features().contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES);
    let colour = adapter.get_texture_format_features(TARGET_FORMAT).flags;
    let depth = adapter.get_texture_format_features(wgpu::TextureFormat::Depth32Float).flags;
    if !colour.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE) {
        return Vec::new();
    }
    [2u32, 4, 8, 16]
        .into_iter()
        .filter(|&n| (specific || n == 4) && colour.sample_count_supported(n) && depth.sample_count_supported(n))
        .collect()
}

fn no_driver_message() -> String {
    "no Vulkan adapter found: install a Vulkan driver (for software rendering, Debian's \
     mesa-vulkan-drivers and libvulkan1)"
        .into()
}

/// Every Vulkan adapter, in the order the driver lists them.
pub fn adapters() -> Vec<wgpu::Adapter> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    desc.flags = wgpu::InstanceFlags::empty();
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN))
}

/// Pick the adapter: by name when asked (flag, then `WGPU_ADAPTER_NAME`), else lavapipe when
/// present, else the first one.
pub fn choose_adapter(requested: Option<&str>) -> Result<wgpu::Adapter, Failure> {
    let all = adapters();
    if all.is_empty() {
        return Err(Failure::Device(no_driver_message()));
    }
    let env = std::env::var(ADAPTER_ENV).ok().filter(|s| !s.is_empty());
    if let Some(want) = requested.map(str::to_owned).or(env) {
        let lower = want.to_lowercase();
        let names: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
        return all
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&lower))
            .ok_or_else(|| Failure::Device(format!("no adapter named like \"{want}\" (found: {})", names.join(", "))));
    }
    let pos = all.iter().position(|a| a.get_info().name.to_lowercase().contains(LAVAPIPE_NAME)).unwrap_or(0);
    Ok(all.into_iter().nth(pos).expect("non-empty"))
}

impl Gpu {
    pub fn new(requested: Option<&str>) -> Result<Gpu, Failure> {
        let adapter = choose_adapter(requested)?;
        let features = adapter.features() & wanted_features();
        let desc = wgpu::DeviceDescriptor {
            label: Some("footprint"),
            required_features: features,
            // The adapter's own limits: lavapipe allows 16384² textures where wgpu's defaults stop at 8192.
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| Failure::Device(format!("cannot create a device on {}: {e}", adapter.get_info().name)))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        // wgpu's default handler panics; a renderer reports the error and exits 3 instead.
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().unwrap_or_else(|p| p.into_inner()).push(e.to_string());
        }));
        let lost = Arc::new(Mutex::new(None));
        let lost_sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            let why = match reason {
                wgpu::DeviceLostReason::Destroyed => "it was destroyed".to_owned(),
                _ => {
                    if message.is_empty() {
                        "the driver gave no reason".to_owned()
                    } else {
                        message
                    }
                }
            };
            *lost_sink.lock().unwrap_or_else(|p| p.into_inner()) = Some(why);
        });
        Ok(Gpu {
            lost,
            info: adapter.get_info(),
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            adapter,
            device,
            queue,
            errors,
        })
    }

    /// The failure to report when the device has been lost (a driver crash or reset, or
    /// `destroy`): every request on it from then on fails.
    pub fn lost(&self) -> Option<Failure> {
        let why = self.lost.lock().unwrap_or_else(|p| p.into_inner()).clone()?;
        Some(Failure::Device(format!("the device {} was lost ({why}); the request was not completed", self.info.name)))
    }

    /// Fail with the device's errors, if it raised any.
    pub fn take_errors(&self) -> Result<(), Failure> {
        if let Some(f) = self.lost() {
            return Err(f);
        }
        let errors: Vec<String> = std::mem::take(&mut *self.errors.lock().unwrap_or_else(|p| p.into_inner()));
        if errors.is_empty() {
            Ok(())
        } else {
            Err(Failure::Device(format!("the device reported: {}", errors.join("; "))))
        }
    }

    /// A sampled 8-bit RGBA texture of one level whose array layers are `layers` in order,
    /// each `width` × `height` texels (sRGB-decoded when sampled if `srgb`). The descriptor is
    /// returned for the texture's stats record.
    pub fn rgba8_layers<'a>(
        &self,
        label: &'a str,
        width: u32,
        height: u32,
        srgb: bool,
        layers: &[&[u8]],
    ) -> (wgpu::Texture, wgpu::TextureDescriptor<'a>) {
        let desc = wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: layers.len() as u32 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: if srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        };
        let texture = self.device.create_texture(&desc);
        for (z, texels) in layers.iter().enumerate() {
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: z as u32 },
                    aspect: wgpu::TextureAspect::All,
                },
                texels,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * width), rows_per_image: Some(height) },
                wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            );
        }
        (texture, desc)
    }

    pub fn has(&self, f: wgpu::Features) -> bool {
        self.device.features().contains(f)
    }
}

pub fn adapter_json(info: &wgpu::AdapterInfo) -> serde_json::Value {
    serde_json::json!({
        "name": info.name,
        "backend": format!("{:?}", info.backend).to_lowercase(),
        "device_type": format!("{:?}", info.device_type),
        "driver": info.driver,
        "driver_info": info.driver_info,
        "vendor": info.vendor,
        "device": info.device,
    })
}

/// What `footprint info --json` prints: the chosen adapter, every adapter, the features and
/// limits footprint cares about, and the scene format's vocabulary.
pub fn info_json(requested: Option<&str>) -> Result<serde_json::Value, Failure> {
    let adapter = choose_adapter(requested)?;
    let features = adapter.features();
    let limits = adapter.limits();
    let f = |x: wgpu::Features| features.contains(x);
    let hdr = adapter.get_texture_format_features(wgpu::TextureFormat::Rgba16Float);
    let sample_counts: Vec<u32> = [1u32, 2, 4, 8, 16].into_iter().filter(|&n| hdr.flags.sample_count_supported(n)).collect();
    Ok(serde_json::json!({
        "adapter": adapter_json(&adapter.get_info()),
        "adapters": adapters().iter().map(|a| adapter_json(&a.get_info())).collect::<Vec<_>>(),
        "features": {
            "timestamp_query": f(wgpu::Features::TIMESTAMP_QUERY),
            "address_mode_clamp_to_border": f(wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER),
            "texture_compression_bc": f(wgpu::Features::TEXTURE_COMPRESSION_BC),
            "float32_filterable": f(wgpu::Features::FLOAT32_FILTERABLE),
            "pipeline_cache": f(wgpu::Features::PIPELINE_CACHE),
        },
        "limits": {
            "max_texture_dimension_2d": limits.max_texture_dimension_2d,
            "max_buffer_size": limits.max_buffer_size,
            "max_bind_groups": limits.max_bind_groups,
            "max_sampler_anisotropy": 16,
        },
        "render_target": {"format": "rgba16float", "sample_counts": sample_counts, "msaa_sample_counts": msaa_sample_counts(&adapter)},
        "vocabulary": footprint_scene::vocabulary(),
        "gltf_extensions": footprint_scene::gltf_file::SUPPORTED_EXTENSIONS,
    }))
}
