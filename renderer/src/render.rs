//! From a checked scene to pixels: load what the scene names (`prepare`), derive the frame
//! plan, then upload, draw and read back on the GPU (`render`), timing every phase.

use crate::error::{pointer_token, Failure};
use crate::gpu::{adapter_json, Gpu};
use crate::load::object_matrix;
use crate::mesh::{self, MeshData, Vertex};
use crate::scene::*;
use crate::texture::{self, Rgba8};
use glam::{Mat4, Vec3};
use serde_json::json;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::Instant;
use wgpu::util::DeviceExt;

/// The colour target: blendable, filterable, multisample-capable, and precise enough that an
/// 8-bit sRGB texel survives the round trip through it.
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A scene with every file it names loaded and every mesh built: all the CPU work and every
/// input error, before a device is touched. `footprint validate` stops here.
pub struct Prepared {
    pub scene: Scene,
    pub textures: BTreeMap<String, (Rgba8, bool)>,
    /// One mesh per object, already expanded for flat shading where the material asks.
    pub meshes: Vec<MeshData>,
}

pub fn prepare(file: &str, scene: Scene, base_dir: &Path) -> Result<Prepared, Failure> {
    let mut problems = Vec::new();
    let used = Plan::used_textures(&scene);
    let mut textures = BTreeMap::new();
    for (name, t) in &scene.textures {
        let at = format!("/textures/{}", pointer_token(name));
        let loaded = if let Some(f) = &t.file {
            let path = base_dir.join(f);
            std::fs::read(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))
                .and_then(|bytes| texture::decode_image(&bytes).map_err(|e| format!("cannot decode {}: {e}", path.display())))
                .and_then(|img| {
                    if img.width > crate::load::MAX_DIMENSION || img.height > crate::load::MAX_DIMENSION {
                        Err(format!("{} is {}×{}; at most {} per side", path.display(), img.width, img.height, crate::load::MAX_DIMENSION))
                    } else {
                        Ok((img, t.srgb.unwrap_or(true)))
                    }
                })
                .map_err(|e| (format!("{at}/file"), e))
        } else if let Some(p) = &t.procedural {
            let srgb = t.srgb.unwrap_or(false);
            // Unused procedurals are not generated: model no more than the scene needs.
            Ok((if used.contains(name) { texture::procedural(p, srgb) } else { Rgba8 { width: 0, height: 0, texels: vec![] } }, srgb))
        } else {
            continue; // load::check reported it
        };
        match loaded {
            Ok(t) => {
                textures.insert(name.clone(), t);
            }
            Err((at, msg)) => problems.push(crate::error::Problem::new(at, msg)),
        }
    }
    let mut meshes = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        match mesh::build(&o.mesh, base_dir) {
            Ok(m) => {
                let flat = scene.materials.get(&o.material).is_some_and(|m| m.shading == Shading::Flat);
                meshes.push(if flat { m.flat() } else { m });
            }
            Err(e) => problems.push(crate::error::Problem::new(format!("/objects/{i}/mesh/{}/file", o.mesh.kind()), e)),
        }
    }
    if problems.is_empty() {
        Ok(Prepared { scene, textures, meshes })
    } else {
        Err(Failure::BadInput { file: file.to_owned(), problems })
    }
}

/// The pipeline variant: shading model × whether a texture is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ShaderKey {
    pub shading: u8,
    pub textured: bool,
}

impl ShaderKey {
    fn of(m: &Material) -> ShaderKey {
        let shading = match m.shading {
            Shading::Unlit => 0,
            Shading::Flat => 1,
            Shading::Gouraud => 2,
            Shading::Phong => 3,
        };
        ShaderKey { shading, textured: m.base_color_texture.is_some() }
    }

    fn name(&self) -> String {
        let s = ["unlit", "flat", "gouraud", "phong"][self.shading as usize];
        if self.textured { format!("{s}+texture") } else { s.to_owned() }
    }
}

/// What a frame needs, derived from the scene: only the materials objects use, only their
/// textures and samplers, mips only where a sampler reads them, one pipeline per variant.
pub struct Plan {
    pub materials: BTreeSet<String>,
    /// Texture name -> whether it needs a mip chain.
    pub textures: BTreeMap<String, bool>,
    pub samplers: BTreeSet<String>,
    pub variants: BTreeSet<ShaderKey>,
}

impl Plan {
    fn used_textures(scene: &Scene) -> BTreeSet<String> {
        Plan::of(scene).textures.into_keys().collect()
    }

    pub fn of(scene: &Scene) -> Plan {
        let materials: BTreeSet<String> = scene.objects.iter().map(|o| o.material.clone()).collect();
        let mut textures = BTreeMap::new();
        let mut samplers = BTreeSet::new();
        let mut variants = BTreeSet::new();
        for name in &materials {
            let Some(m) = scene.materials.get(name) else { continue };
            variants.insert(ShaderKey::of(m));
            if let Some(tu) = &m.base_color_texture {
                let mips = scene.samplers.get(&tu.sampler).is_some_and(Sampler::reads_mips);
                *textures.entry(tu.texture.clone()).or_insert(false) |= mips;
                samplers.insert(tu.sampler.clone());
            }
        }
        Plan { materials, textures, samplers, variants }
    }
}

/// Wall time of each phase, in milliseconds.
#[derive(Debug, Default, Clone)]
pub struct Phases(pub Vec<(&'static str, f64)>);

impl Phases {
    /// Run `f`, adding its wall time to phase `name` (a phase may be timed in several parts).
    pub fn time<T>(&mut self, name: &'static str, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let r = f();
        let ms = t.elapsed().as_secs_f64() * 1000.0;
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some((_, total)) => *total += ms,
            None => self.0.push((name, ms)),
        }
        r
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::Value::Object(self.0.iter().map(|(k, v)| (k.to_string(), json!(v))).collect())
    }
}

/// A rendered frame: linear-light RGBA rows from the top, and the stats.
pub struct Rendered {
    pub width: u32,
    pub height: u32,
    pub linear: Vec<f32>,
    pub stats: serde_json::Value,
}

/// Records every GPU resource with its size, for the stats.
#[derive(Default)]
struct Ledger(Vec<serde_json::Value>);

impl Ledger {
    fn texture(&mut self, label: &str, role: &str, desc: &wgpu::TextureDescriptor) {
        let bytes: u64 = (0..desc.mip_level_count)
            .map(|l| desc.size.mip_level_size(l, desc.dimension).physical_size(desc.format))
            .map(|s| {
                let block = desc.format.block_copy_size(None).unwrap_or(4) as u64;
                s.width as u64 * s.height as u64 * s.depth_or_array_layers as u64 * block * desc.sample_count as u64
            })
            .sum();
        self.0.push(json!({
            "kind": "texture", "role": role, "label": label, "format": format!("{:?}", desc.format).to_lowercase(),
            "width": desc.size.width, "height": desc.size.height, "mip_levels": desc.mip_level_count,
            "sample_count": desc.sample_count, "bytes": bytes,
        }));
    }

    fn buffer(&mut self, label: &str, bytes: u64) {
        self.0.push(json!({"kind": "buffer", "label": label, "bytes": bytes}));
    }

    fn other(&mut self, kind: &str, label: &str) {
        self.0.push(json!({"kind": kind, "label": label, "bytes": 0}));
    }

    fn total(&self) -> u64 {
        self.0.iter().filter_map(|r| r["bytes"].as_u64()).sum()
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LightUniform {
    position: [f32; 4],
    color: [f32; 4],
    attenuation: [f32; 4],
    spot: [f32; 4],
    spot_exponent: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    ambient_light: [f32; 4],
    light_count: [u32; 4],
    lights: [LightUniform; crate::load::MAX_LIGHTS],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ObjectUniform {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 4],
    base_color: [f32; 4],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    uv_row0: [f32; 4],
    uv_row1: [f32; 4],
    lod: [f32; 4],
}

/// The camera's view and projection matrices: right-handed view space looking down -z,
/// WebGPU clip space with depth 0 at `near` and 1 at `far`.
pub fn camera_matrices(c: &Camera, aspect: f32) -> (Mat4, Mat4) {
    let (eye, target, up) = (Vec3::from(c.eye), Vec3::from(c.target), Vec3::from(c.up));
    let back = (eye - target).normalize();
    let right = up.cross(back).normalize();
    let true_up = back.cross(right);
    let view = Mat4::from_cols(
        glam::Vec4::new(right.x, true_up.x, back.x, 0.0),
        glam::Vec4::new(right.y, true_up.y, back.y, 0.0),
        glam::Vec4::new(right.z, true_up.z, back.z, 0.0),
        glam::Vec4::new(-right.dot(eye), -true_up.dot(eye), -back.dot(eye), 1.0),
    );
    let (n, f) = (c.near, c.far);
    let proj = match c.projection {
        Projection::Perspective => {
            let sy = 1.0 / (c.fov_y_deg.to_radians() / 2.0).tan();
            // z_ndc = (f (−z) − f n) / ((f − n)(−z)): 0 at z = −n, 1 at z = −f.
            Mat4::from_cols(
                glam::Vec4::new(sy / aspect, 0.0, 0.0, 0.0),
                glam::Vec4::new(0.0, sy, 0.0, 0.0),
                glam::Vec4::new(0.0, 0.0, f / (n - f), -1.0),
                glam::Vec4::new(0.0, 0.0, n * f / (n - f), 0.0),
            )
        }
        Projection::Orthographic => {
            let (h, w) = (c.ortho_height / 2.0, c.ortho_height * aspect / 2.0);
            Mat4::from_cols(
                glam::Vec4::new(1.0 / w, 0.0, 0.0, 0.0),
                glam::Vec4::new(0.0, 1.0 / h, 0.0, 0.0),
                glam::Vec4::new(0.0, 0.0, 1.0 / (n - f), 0.0),
                glam::Vec4::new(0.0, 0.0, n / (n - f), 1.0),
            )
        }
    };
    (view, proj)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(projection: Projection) -> Camera {
        Camera { projection, eye: [1.0, 2.0, 3.0], target: [1.0, 2.0, -1.0], up: [0.0, 1.0, 0.0], fov_y_deg: 90.0, ortho_height: 2.0, near: 0.5, far: 10.0 }
    }

    #[test]
    fn near_and_far_map_to_webgpu_depth_0_and_1() {
        for p in [Projection::Perspective, Projection::Orthographic] {
            let (view, proj) = camera_matrices(&cam(p), 1.0);
            let clip = |z: f32| {
                let c = proj * view * glam::Vec4::new(1.0, 2.0, 3.0 - z, 1.0);
                c.z / c.w
            };
            assert!(clip(0.5).abs() < 1e-6, "{p:?} near");
            assert!((clip(10.0) - 1.0).abs() < 1e-6, "{p:?} far");
        }
    }

    #[test]
    fn the_view_frame_is_right_handed_with_up_on_top() {
        let (view, proj) = camera_matrices(&cam(Projection::Perspective), 2.0);
        // A point 1 up and 1 right at distance 1 lands on the top-right of a 90° view.
        let c = proj * view * glam::Vec4::new(1.0 + 2.0, 2.0 + 1.0, 2.0, 1.0);
        assert!(((c.x / c.w) - 1.0).abs() < 1e-6 && ((c.y / c.w) - 1.0).abs() < 1e-6, "{c}");
    }
}

fn frame_uniform(scene: &Scene) -> FrameUniform {
    let (view, proj) = camera_matrices(&scene.camera, scene.output.width as f32 / scene.output.height as f32);
    let mut lights = [LightUniform::zeroed(); crate::load::MAX_LIGHTS];
    for (slot, l) in lights.iter_mut().zip(&scene.lights) {
        let rgb = |c: &[f32; 3], i: f32| [c[0] * i, c[1] * i, c[2] * i, 0.0];
        *slot = match l {
            Light::Directional { direction, color, intensity } => LightUniform {
                position: [direction[0], direction[1], direction[2], 0.0],
                color: rgb(color, *intensity),
                attenuation: [1.0, 0.0, 0.0, 0.0],
                ..LightUniform::zeroed()
            },
            Light::Point { position, color, intensity, attenuation } => LightUniform {
                position: [position[0], position[1], position[2], 1.0],
                color: rgb(color, *intensity),
                attenuation: [attenuation[0], attenuation[1], attenuation[2], 1.0],
                ..LightUniform::zeroed()
            },
            Light::Spot { position, direction, color, intensity, attenuation, cutoff_deg, exponent } => LightUniform {
                position: [position[0], position[1], position[2], 1.0],
                color: rgb(color, *intensity),
                attenuation: [attenuation[0], attenuation[1], attenuation[2], 2.0],
                spot: [direction[0], direction[1], direction[2], cutoff_deg.to_radians().cos()],
                spot_exponent: [*exponent, 0.0, 0.0, 0.0],
            },
        };
    }
    FrameUniform {
        view_proj: (proj * view).to_cols_array_2d(),
        eye: [scene.camera.eye[0], scene.camera.eye[1], scene.camera.eye[2], 1.0],
        ambient_light: [scene.ambient_light[0], scene.ambient_light[1], scene.ambient_light[2], 0.0],
        light_count: [scene.lights.len() as u32, 0, 0, 0],
        lights,
    }
}

use bytemuck::Zeroable;

fn object_uniform(o: &Object, m: &Material, sampler: Option<&Sampler>) -> ObjectUniform {
    let model = object_matrix(&o.transform).unwrap_or(Mat4::IDENTITY);
    let t = m.base_color_texture.as_ref().map(|t| t.transform.clone()).unwrap_or_default();
    // uv' = offset + R(rotation) · (scale ⊙ uv)
    let (s, c) = t.rotation.sin_cos();
    let uv_row0 = [c * t.scale[0], -s * t.scale[1], t.offset[0], 0.0];
    let uv_row1 = [s * t.scale[0], c * t.scale[1], t.offset[1], 0.0];
    let rgb = |v: [f32; 3], w: f32| [v[0], v[1], v[2], w];
    ObjectUniform {
        model: model.to_cols_array_2d(),
        normal_matrix: model.inverse().transpose().to_cols_array_2d(),
        base_color: m.base_color,
        ambient: rgb(m.ambient, 0.0),
        diffuse: rgb(m.diffuse, 0.0),
        specular: rgb(m.specular, m.shininess),
        uv_row0,
        uv_row1,
        lod: [sampler.map_or(0.0, |s| s.lod_bias), 0.0, 0.0, 0.0],
    }
}

fn address(a: AddressMode) -> wgpu::AddressMode {
    match a {
        AddressMode::Repeat => wgpu::AddressMode::Repeat,
        AddressMode::MirrorRepeat => wgpu::AddressMode::MirrorRepeat,
        AddressMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        AddressMode::ClampToBorder => wgpu::AddressMode::ClampToBorder,
    }
}

fn filter(f: FilterMode) -> wgpu::FilterMode {
    match f {
        FilterMode::Nearest => wgpu::FilterMode::Nearest,
        FilterMode::Linear => wgpu::FilterMode::Linear,
    }
}

fn mip_filter(f: FilterMode) -> wgpu::MipmapFilterMode {
    match f {
        FilterMode::Nearest => wgpu::MipmapFilterMode::Nearest,
        FilterMode::Linear => wgpu::MipmapFilterMode::Linear,
    }
}

fn border(b: BorderColor) -> wgpu::SamplerBorderColor {
    match b {
        BorderColor::TransparentBlack => wgpu::SamplerBorderColor::TransparentBlack,
        BorderColor::OpaqueBlack => wgpu::SamplerBorderColor::OpaqueBlack,
        BorderColor::OpaqueWhite => wgpu::SamplerBorderColor::OpaqueWhite,
    }
}

/// The WGSL of the main pass, compiled into the binary.
pub const SCENE_WGSL: &str = include_str!("../../wgsl/scene.wgsl");

/// Check what only the device can say: sizes against its limits, features the scene uses.
fn check_device(file: &str, gpu: &Gpu, p: &Prepared, plan: &Plan) -> Result<(), Failure> {
    let max = gpu.device.limits().max_texture_dimension_2d;
    let mut problems = Vec::new();
    for (name, v) in [("width", p.scene.output.width), ("height", p.scene.output.height)] {
        if v > max {
            problems.push(crate::error::Problem::new(format!("/output/{name}"), format!("{v} exceeds the device's limit of {max}")));
        }
    }
    for name in plan.textures.keys() {
        let (img, _) = &p.textures[name];
        if img.width.max(img.height) > max {
            problems.push(crate::error::Problem::new(
                format!("/textures/{}", pointer_token(name)),
                format!("{}×{} exceeds the device's limit of {max}", img.width, img.height),
            ));
        }
    }
    if !problems.is_empty() {
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    let border_used = plan.samplers.iter().any(|s| {
        let s = &p.scene.samplers[s];
        s.address_mode_u == AddressMode::ClampToBorder || s.address_mode_v == AddressMode::ClampToBorder
    });
    if border_used && !gpu.has(wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER) {
        return Err(Failure::Device(format!("{} does not support clamp_to_border", gpu.info.name)));
    }
    Ok(())
}

pub fn render(file: &str, gpu: &Gpu, p: &Prepared, phases: &mut Phases) -> Result<Rendered, Failure> {
    let scene = &p.scene;
    let plan = Plan::of(scene);
    check_device(file, gpu, p, &plan)?;
    let device = &gpu.device;
    let (width, height) = (scene.output.width, scene.output.height);
    let mut ledger = Ledger::default();

    // Uploads: textures (with CPU mip chains where a sampler reads them), samplers, meshes, uniforms.
    let (texture_views, samplers, vertex_buffer, index_buffer, draws, uniforms) = phases.time("upload", || {
        let mut views = BTreeMap::new();
        for (name, &mips) in &plan.textures {
            let (img, srgb) = &p.textures[name];
            let levels = if mips { texture::mip_chain_cpu(img, *srgb) } else { vec![img.clone()] };
            let desc = wgpu::TextureDescriptor {
                label: Some(name),
                size: wgpu::Extent3d { width: img.width, height: img.height, depth_or_array_layers: 1 },
                mip_level_count: levels.len() as u32,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: if *srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            };
            let tex = device.create_texture(&desc);
            for (level, l) in levels.iter().enumerate() {
                gpu.queue.write_texture(
                    wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: level as u32, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                    &l.texels,
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * l.width), rows_per_image: Some(l.height) },
                    wgpu::Extent3d { width: l.width, height: l.height, depth_or_array_layers: 1 },
                );
            }
            ledger.texture(name, "material texture", &desc);
            views.insert(name.clone(), tex.create_view(&wgpu::TextureViewDescriptor::default()));
        }
        let mut samplers = BTreeMap::new();
        for name in &plan.samplers {
            let s = &scene.samplers[name];
            let uses_border = s.address_mode_u == AddressMode::ClampToBorder || s.address_mode_v == AddressMode::ClampToBorder;
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(name),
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
            ledger.other("sampler", name);
            samplers.insert(name.clone(), sampler);
        }

        // All meshes share one vertex and one index buffer.
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws = Vec::new();
        for m in &p.meshes {
            draws.push((indices.len() as u32..(indices.len() + m.indices.len()) as u32, vertices.len() as i32));
            vertices.extend(&m.vertices);
            indices.extend(&m.indices);
        }
        let vb = (!vertices.is_empty()).then(|| {
            ledger.buffer("vertices", (vertices.len() * std::mem::size_of::<Vertex>()) as u64);
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("vertices"), contents: bytemuck::cast_slice(&vertices), usage: wgpu::BufferUsages::VERTEX })
        });
        let ib = (!indices.is_empty()).then(|| {
            ledger.buffer("indices", (indices.len() * 4) as u64);
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("indices"), contents: bytemuck::cast_slice(&indices), usage: wgpu::BufferUsages::INDEX })
        });

        let frame = frame_uniform(scene);
        let frame_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("frame uniforms"), contents: bytemuck::bytes_of(&frame), usage: wgpu::BufferUsages::UNIFORM });
        ledger.buffer("frame uniforms", std::mem::size_of::<FrameUniform>() as u64);
        // One slot per object at the device's dynamic-offset alignment.
        let stride = (std::mem::size_of::<ObjectUniform>() as u64).next_multiple_of(device.limits().min_uniform_buffer_offset_alignment as u64);
        let mut object_bytes = vec![0u8; (stride * scene.objects.len().max(1) as u64) as usize];
        for (i, o) in scene.objects.iter().enumerate() {
            let m = &scene.materials[&o.material];
            let sampler = m.base_color_texture.as_ref().map(|t| &scene.samplers[&t.sampler]);
            let u = object_uniform(o, m, sampler);
            object_bytes[i * stride as usize..][..std::mem::size_of::<ObjectUniform>()].copy_from_slice(bytemuck::bytes_of(&u));
        }
        let object_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("object uniforms"), contents: &object_bytes, usage: wgpu::BufferUsages::UNIFORM });
        ledger.buffer("object uniforms", object_bytes.len() as u64);
        (views, samplers, vb, ib, draws, (frame_buffer, object_buffer, stride))
    });
    let (frame_buffer, object_buffer, stride) = uniforms;

    // Pipelines: one per variant the scene uses.
    let (frame_layout, texture_layout, pipelines) = phases.time("pipelines", || {
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame+object"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniform>() as u64),
                    },
                    count: None,
                },
            ],
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: true }, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry { binding: 1, visibility: wgpu::ShaderStages::FRAGMENT, ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering), count: None },
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("scene.wgsl"), source: wgpu::ShaderSource::Wgsl(SCENE_WGSL.into()) });
        let plain_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("plain"), bind_group_layouts: &[Some(&frame_layout)], immediate_size: 0 });
        let textured_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("textured"), bind_group_layouts: &[Some(&frame_layout), Some(&texture_layout)], immediate_size: 0 });
        let vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3];
        let mut pipelines = BTreeMap::new();
        for key in &plan.variants {
            let constants = [("SHADING", key.shading as f64)];
            let options = wgpu::PipelineCompilationOptions { constants: &constants, zero_initialize_workgroup_memory: false };
            let label = key.name();
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&label),
                layout: Some(if key.textured { &textured_layout } else { &plain_layout }),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: options.clone(),
                    buffers: &[Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<Vertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &vertex_attributes })],
                },
                primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, cull_mode: None, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(if key.textured { "fs_textured" } else { "fs_plain" }),
                    compilation_options: options,
                    targets: &[Some(wgpu::ColorTargetState { format: TARGET_FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL })],
                }),
                multiview_mask: None,
                cache: None,
            });
            pipelines.insert(*key, pipeline);
        }
        (frame_layout, texture_layout, pipelines)
    });

    let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("frame+object"),
        layout: &frame_layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding { buffer: &object_buffer, offset: 0, size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniform>() as u64) }),
            },
        ],
    });
    // One texture bind group per (texture, sampler) pair in use.
    let mut texture_groups = BTreeMap::new();
    for name in &plan.materials {
        if let Some(tu) = scene.materials.get(name).and_then(|m| m.base_color_texture.as_ref()) {
            texture_groups.entry((tu.texture.clone(), tu.sampler.clone())).or_insert_with(|| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&tu.texture),
                    layout: &texture_layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&texture_views[&tu.texture]) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&samplers[&tu.sampler]) },
                    ],
                })
            });
        }
    }

    // The main pass.
    let target_desc = wgpu::TextureDescriptor {
        label: Some("colour target"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: TARGET_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    };
    let depth_desc = wgpu::TextureDescriptor { label: Some("depth target"), format: DEPTH_FORMAT, usage: wgpu::TextureUsages::RENDER_ATTACHMENT, ..target_desc };
    let target = device.create_texture(&target_desc);
    let depth = device.create_texture(&depth_desc);
    ledger.texture("colour target", "render target", &target_desc);
    ledger.texture("depth target", "render target", &depth_desc);
    let bytes_per_row = (width * 8).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let readback = device.create_buffer(&wgpu::BufferDescriptor { label: Some("readback"), size: bytes_per_row as u64 * height as u64, usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ, mapped_at_creation: false });
    ledger.buffer("readback", bytes_per_row as u64 * height as u64);
    let queries = gpu.timestamps.then(|| {
        ledger.other("query_set", "timestamps");
        ledger.buffer("timestamp resolve", 16);
        ledger.buffer("timestamp readback", 16);
        (
            device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("timestamps"), ty: wgpu::QueryType::Timestamp, count: 2 }),
            device.create_buffer(&wgpu::BufferDescriptor { label: Some("timestamp resolve"), size: 16, usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false }),
            device.create_buffer(&wgpu::BufferDescriptor { label: Some("timestamp readback"), size: 16, usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ, mapped_at_creation: false }),
        )
    });

    let triangles: usize = p.meshes.iter().map(MeshData::triangle_count).sum();
    phases.time("render", || -> Result<(), Failure> {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let target_view = target.create_view(&Default::default());
            let depth_view = depth.create_view(&Default::default());
            let bg = scene.output.background;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("main"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color { r: bg[0] as f64, g: bg[1] as f64, b: bg[2] as f64, a: bg[3] as f64 }), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: queries.as_ref().map(|(q, _, _)| wgpu::RenderPassTimestampWrites { query_set: q, beginning_of_pass_write_index: Some(0), end_of_pass_write_index: Some(1) }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let (Some(vb), Some(ib)) = (&vertex_buffer, &index_buffer) {
                pass.set_vertex_buffer(0, vb.slice(..));
                pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
                for (i, (o, (range, base))) in scene.objects.iter().zip(&draws).enumerate() {
                    let m = &scene.materials[&o.material];
                    pass.set_pipeline(&pipelines[&ShaderKey::of(m)]);
                    pass.set_bind_group(0, &frame_group, &[(i as u64 * stride) as u32]);
                    if let Some(tu) = &m.base_color_texture {
                        pass.set_bind_group(1, &texture_groups[&(tu.texture.clone(), tu.sampler.clone())], &[]);
                    }
                    pass.draw_indexed(range.clone(), *base, 0..1);
                }
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture: &target, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo { buffer: &readback, layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(bytes_per_row), rows_per_image: Some(height) } },
            target_desc.size,
        );
        if let Some((q, resolve, read)) = &queries {
            encoder.resolve_query_set(q, 0..2, resolve, 0);
            encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
        }
        gpu.queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
        gpu.take_errors()
    })?;

    let linear = phases.time("readback", || -> Result<Vec<f32>, Failure> {
        let bytes = map_read(gpu, &readback)?;
        let mut linear = Vec::with_capacity((width * height * 4) as usize);
        for row in bytes.chunks_exact(bytes_per_row as usize) {
            linear.extend(bytemuck::cast_slice::<u8, u16>(&row[..(width * 8) as usize]).iter().map(|&h| half::f16::from_bits(h).to_f32()));
        }
        Ok(linear)
    })?;
    let gpu_time_ms = match &queries {
        Some((_, _, read)) => {
            let bytes = map_read(gpu, read)?;
            let t: &[u64] = bytemuck::cast_slice(&bytes);
            Some(t[1].saturating_sub(t[0]) as f64 * gpu.queue.get_timestamp_period() as f64 / 1e6)
        }
        None => None,
    };
    gpu.take_errors()?;

    let stats = json!({
        "adapter": adapter_json(&gpu.info),
        "passes": [{
            "name": "main", "kind": "render", "gpu_time_ms": gpu_time_ms,
            "draws": scene.objects.len(), "triangles": triangles,
            "targets": ["colour target", "depth target"],
        }],
        "resources": ledger.0,
        "total_bytes": ledger.total(),
        "pipelines_compiled": pipelines.len(),
        "shader_variants": plan.variants.iter().map(ShaderKey::name).collect::<Vec<_>>(),
        "textures_with_mips": plan.textures.iter().filter(|(_, m)| **m).map(|(n, _)| n.clone()).collect::<Vec<_>>(),
    });
    Ok(Rendered { width, height, linear, stats })
}

fn map_read(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, Failure> {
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
