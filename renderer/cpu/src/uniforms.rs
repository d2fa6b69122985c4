//! The uniform blocks and per-object data the shaders read, in their GPU layouts (bytemuck),
//! built from the scene. The engine uploads them; the budget counts their bytes.

use bytemuck::Zeroable;
use footprint_scene::transform::camera_matrices;
use footprint_scene::transform::object_matrix;
use footprint_scene::*;
use glam::Mat4;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightUniform {
    position: [f32; 4],
    color: [f32; 4],
    attenuation: [f32; 4],
    spot: [f32; 4],
    spot_exponent: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    pub view_proj: [[f32; 4]; 4],
    pub eye: [f32; 4],
    ambient_light: [f32; 4],
    light_count: [u32; 4],
    lights: [LightUniform; footprint_scene::limits::MAX_LIGHTS],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniform {
    base_color: [f32; 4],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    uv_row0: [f32; 4],
    uv_row1: [f32; 4],
    lod: [f32; 4],
    sampling: [u32; 4],
    border: [f32; 4],
    /// The per-fragment surface maps' factors (`Stages`' count.z and .w name their slots):
    /// x metallic, y roughness, z occlusion strength.
    surface: [f32; 4],
}

/// A material's texture slots and combiner stages (`Stages` in wgsl/multipass/multipass.wgsl).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StageUniform {
    uv: [[f32; 4]; 2 * footprint_scene::limits::MAX_TEXTURE_SLOTS],
    ops: [[u32; 4]; footprint_scene::limits::MAX_STAGES],
    constants: [[f32; 4]; footprint_scene::limits::MAX_STAGES],
    count: [u32; 4],
}

pub fn stage_uniform(scene: &Scene, m: &Material) -> StageUniform {
    let mut u = StageUniform::zeroed();
    for (i, tu) in m.textures.iter().enumerate() {
        let [r0, r1] = tu.transform.rows();
        // w of the first row: the slot's UV set (1: the bake atlas); of the second: its
        // sampler's LOD bias (WebGPU samplers carry none, so fs_stages adds it).
        let bias = scene.samplers.get(&tu.sampler).map_or(0.0, |s| s.lod_bias);
        u.uv[2 * i] = [r0[0], r0[1], r0[2], tu.uv_set as f32];
        u.uv[2 * i + 1] = [r1[0], r1[1], r1[2], bias];
    }
    for (i, st) in m.stages.iter().enumerate() {
        let arg = |j: usize| st.args.get(j).map_or(0, |a| code_of::<Source>(&serde_name(a)));
        u.ops[i] = [code_of::<Combiner>(&serde_name(&st.combine)), arg(0), arg(1), arg(2)];
        u.constants[i] = st.constant;
    }
    // z, w: the metallic-roughness and the occlusion map's slot + 1 (0: none).
    let slot = |s: Option<u32>| s.map_or(0, |s| s + 1);
    u.count = [
        m.stages.len() as u32,
        m.textures.len() as u32,
        slot(m.metallic_roughness.as_ref().map(|x| x.slot)),
        slot(m.occlusion.as_ref().map(|x| x.slot)),
    ];
    u
}

/// Per object: read by the vertex shader from a storage buffer at its instance index.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InstanceData {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 4],
}

pub fn frame_uniform(scene: &Scene) -> FrameUniform {
    let (view, proj) = camera_matrices(&scene.camera, scene.output.width as f32 / scene.output.height as f32);
    let mut lights = [LightUniform::zeroed(); footprint_scene::limits::MAX_LIGHTS];
    for (slot, l) in lights.iter_mut().zip(&scene.lights) {
        let rgb = |c: &[f32; 3], i: f32| [c[0] * i, c[1] * i, c[2] * i, 0.0];
        *slot = match l {
            Light::Directional { direction, color, intensity, .. } => LightUniform {
                position: [direction[0], direction[1], direction[2], 0.0],
                color: rgb(color, *intensity),
                attenuation: [1.0, 0.0, 0.0, light_code(l)],
                ..LightUniform::zeroed()
            },
            Light::Point { position, color, intensity, attenuation, .. } => LightUniform {
                position: [position[0], position[1], position[2], 1.0],
                color: rgb(color, *intensity),
                attenuation: [attenuation[0], attenuation[1], attenuation[2], light_code(l)],
                ..LightUniform::zeroed()
            },
            Light::Spot { position, direction, color, intensity, attenuation, cutoff_deg, exponent, .. } => LightUniform {
                position: [position[0], position[1], position[2], 1.0],
                color: rgb(color, *intensity),
                attenuation: [attenuation[0], attenuation[1], attenuation[2], light_code(l)],
                spot: [direction[0], direction[1], direction[2], cutoff_deg.to_radians().cos()],
                spot_exponent: [*exponent, 0.0, 0.0, 0.0],
            },
        };
    }
    FrameUniform {
        view_proj: (proj * view).to_cols_array_2d(),
        // w: whether view rays leave the eye point (perspective) or run parallel (orthographic).
        eye: [
            scene.camera.eye[0],
            scene.camera.eye[1],
            scene.camera.eye[2],
            if scene.camera.projection == Projection::Orthographic { 0.0 } else { 1.0 },
        ],
        ambient_light: [scene.ambient_light[0], scene.ambient_light[1], scene.ambient_light[2], 0.0],
        light_count: [scene.lights.len() as u32, 0, 0, 0],
        lights,
    }
}

impl InstanceData {
    pub fn of_matrix(model: Mat4) -> InstanceData {
        InstanceData { model: model.to_cols_array_2d(), normal_matrix: model.inverse().transpose().to_cols_array_2d() }
    }
}

pub fn instance_data(o: &Object) -> InstanceData {
    let model = object_matrix(&o.transform).unwrap_or(Mat4::IDENTITY);
    InstanceData { model: model.to_cols_array_2d(), normal_matrix: model.inverse().transpose().to_cols_array_2d() }
}

pub fn material_uniform(m: &Material, sampler: Option<&Sampler>) -> MaterialUniform {
    let t = m.base_color_texture.as_ref().map(|t| t.transform.clone()).unwrap_or_default();
    let [r0, r1] = t.rows();
    let (uv_row0, uv_row1) = ([r0[0], r0[1], r0[2], 0.0], [r1[0], r1[1], r1[2], 0.0]);
    let rgb = |v: [f32; 3], w: f32| [v[0], v[1], v[2], w];
    MaterialUniform {
        base_color: m.base_color,
        // w: the alpha test's cutoff (read only by alpha-tested pipelines).
        ambient: rgb(m.ambient, m.alpha_cutoff.unwrap_or(0.0)),
        // w: the environment map's share (0 without one).
        diffuse: rgb(m.diffuse, m.environment.as_ref().map_or(0.0, |e| e.reflectivity)),
        specular: rgb(m.specular, m.shininess),
        uv_row0,
        uv_row1,
        lod: sampler.map_or([0.0; 4], |s| [s.lod_bias, s.lod_min_clamp, s.lod_max_clamp, s.max_anisotropy as f32]),
        sampling: sampler.map_or([0; 4], |s| {
            [
                address_code(s.address_mode_u),
                address_code(s.address_mode_v),
                s.reference_samples,
                code_of::<FilterMode>(&serde_name(&s.mipmap_filter)),
            ]
        }),
        border: match sampler.map(|s| s.border_color) {
            Some(BorderColor::OpaqueBlack) => [0.0, 0.0, 0.0, 1.0],
            Some(BorderColor::OpaqueWhite) => [1.0; 4],
            _ => [0.0; 4],
        },
        surface: [
            m.metallic_roughness.as_ref().map_or(0.0, |x| x.metallic),
            m.metallic_roughness.as_ref().map_or(0.0, |x| x.roughness),
            m.occlusion.as_ref().map_or(0.0, |x| x.strength),
            0.0,
        ],
    }
}

/// The LIGHT_* code of scene.wgsl (the light's "type"), as a float for the uniform block.
fn light_code(l: &Light) -> f32 {
    let value = serde_json::to_value(l).expect("serialisable");
    code_of::<Light>(value["type"].as_str().unwrap_or_default()) as f32
}

/// The ADDRESS_* code of filtering.wgsl (generated by scene::wgsl_constants).
fn address_code(a: AddressMode) -> u32 {
    code_of::<AddressMode>(&serde_name(&a))
}
