//! The CPU side of texture-coordinate generation, projectors and shadow maps: texgen sources
//! and texture matrices (evaluated by `wgsl/texgen/texgen.wgsl`), texture animation, and the
//! projectors' and shadow casters' matrices and uniforms (`wgsl/projection/shadow.wgsl`,
//! `wgsl/projection/shadow_depth.wgsl`). Everything here is derived from the scene per frame; a scene
//! that uses none of it gets none of it (no bind group 2, no depth pass, the shader parts
//! replaced by no-op hooks).

use crate::prepare::Batch;
use footprint_scene::serde_name;
use footprint_scene::transform::camera_matrices;
use footprint_scene::transform::object_matrix;
use footprint_scene::uses::texture_kind;
use footprint_scene::*;
use glam::{Mat4, Vec3, Vec4};

fn rows(m: &[[f32; 4]; 4]) -> Mat4 {
    Mat4::from_cols_array_2d(m).transpose()
}

/// The use's transform as a 4×4 acting on (s, t, r, q): s' = a·s + b·t + offset·q.
fn transform_matrix(t: &UvTransform) -> Mat4 {
    let (s, c) = t.rotation.sin_cos();
    rows(&[
        [c * t.scale[0], -s * t.scale[1], 0.0, t.offset[0]],
        [s * t.scale[0], c * t.scale[1], 0.0, t.offset[1]],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

/// The transform and texture matrix of a use at `time`: its animation's keys interpolated
/// linearly (offset, rotation and scale separately; a matrix element by element).
pub fn animated(tu: &TextureUse, time: f32) -> (UvTransform, Option<[[f32; 4]; 4]>) {
    let (mut transform, mut matrix) = (tu.transform.clone(), tu.matrix);
    let Some(a) = tu.animation.as_ref().filter(|a| !a.keys.is_empty()) else { return (transform, matrix) };
    let last = a.keys[a.keys.len() - 1].time;
    let t = if a.repeat && last > 0.0 { time.rem_euclid(last) } else { time };
    let i = a.keys.iter().rposition(|k| k.time <= t).unwrap_or(0);
    let (k0, k1) = (&a.keys[i], &a.keys[(i + 1).min(a.keys.len() - 1)]);
    let f = if k1.time > k0.time { ((t - k0.time) / (k1.time - k0.time)).clamp(0.0, 1.0) } else { 0.0 };
    let lerp = |x: f32, y: f32| x + (y - x) * f;
    if let (Some(a), Some(b)) = (&k0.transform, &k1.transform) {
        transform = UvTransform {
            offset: [lerp(a.offset[0], b.offset[0]), lerp(a.offset[1], b.offset[1])],
            rotation: lerp(a.rotation, b.rotation),
            scale: [lerp(a.scale[0], b.scale[0]), lerp(a.scale[1], b.scale[1])],
        };
    }
    if let (Some(a), Some(b)) = (&k0.matrix, &k1.matrix) {
        let mut m = [[0.0; 4]; 4];
        for r in 0..4 {
            for c in 0..4 {
                m[r][c] = lerp(a[r][c], b[r][c]);
            }
        }
        matrix = Some(m);
    }
    (transform, matrix)
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TexGenUniform {
    input: [[f32; 4]; 4],
    input_normal: [[f32; 4]; 4],
    matrix: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    code: [u32; 4],
}

fn scene_view(scene: &Scene) -> Mat4 {
    camera_matrices(&scene.camera, scene.output.width as f32 / scene.output.height as f32).0
}

/// The texgen uniform of a material's texture use (natural coordinates for none).
pub fn texgen_uniform(scene: &Scene, tu: Option<&TextureUse>) -> TexGenUniform {
    let view = scene_view(scene);
    let source = tu.map(|t| t.coordinates.clone()).unwrap_or_default();
    let frame = |t: &Transform| object_matrix(t).unwrap_or(Mat4::IDENTITY);
    let (input, input_normal) = match &source {
        TexCoordSource::Natural | TexCoordSource::SphereMap | TexCoordSource::ReflectionMap | TexCoordSource::NormalMap => {
            (Mat4::IDENTITY, Mat4::IDENTITY)
        }
        TexCoordSource::Planar { projector } => {
            let to_image = rows(&[[1.0, 0.0, 0.0, 0.5], [0.0, -1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]);
            (to_image * frame(projector).inverse(), Mat4::IDENTITY)
        }
        TexCoordSource::Cylindrical { projector } | TexCoordSource::Spherical { projector } | TexCoordSource::Box { projector } => {
            let f = frame(projector);
            // Normals go into the projector's frame by the inverse transpose of F⁻¹: Fᵀ.
            (f.inverse(), f.transpose())
        }
        TexCoordSource::ObjectLinear { planes } => (rows(planes), Mat4::IDENTITY),
        // OpenGL: the planes are multiplied by the inverse of the modelview matrix in force
        // when they were specified: identity in eye space, the view matrix for world planes.
        TexCoordSource::EyeLinear { planes, space } => match space {
            PlaneSpace::Eye => (rows(planes), Mat4::IDENTITY),
            PlaneSpace::World => (rows(planes) * view.inverse(), Mat4::IDENTITY),
        },
    };
    let (transform, matrix) = tu.map(|t| animated(t, scene.time)).unwrap_or_default();
    let mut matrix = transform_matrix(&transform) * matrix.map(|m| rows(&m)).unwrap_or(Mat4::IDENTITY);
    if tu.and_then(|t| texture_kind(scene, &t.texture)) == Some(TextureKind::Line) {
        // A 1D texture is a W×1 2D texture read at t = ½ (t' = q/2, so t'/q = ½): its
        // filters see no extent along t and read its one row.
        matrix = rows(&[[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]) * matrix;
    }
    let code = serde_json::to_value(&source).ok().and_then(|v| v["type"].as_str().map(code_of::<TexCoordSource>)).unwrap_or(0);
    let affine = tu.is_some_and(|t| t.interpolation == Interpolation::Affine) as u32;
    TexGenUniform {
        input: input.to_cols_array_2d(),
        input_normal: input_normal.to_cols_array_2d(),
        matrix: matrix.to_cols_array_2d(),
        view: view.to_cols_array_2d(),
        code: [code, affine, 0, 0],
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ProjectorGpu {
    matrix: [[f32; 4]; 4],
    position: [f32; 4],
    color: [f32; 4],
    attenuation: [f32; 4],
    plane: [f32; 4],
    shadow: [i32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ShadowGpu {
    matrix: [[f32; 4]; 4],
    params: [f32; 4],
    scale: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ProjectionUniform {
    view: [[f32; 4]; 4],
    counts: [u32; 4],
    projectors: [ProjectorGpu; footprint_scene::limits::MAX_PROJECTORS],
    light_shadow: [[i32; 4]; footprint_scene::limits::MAX_LIGHTS],
    shadows: [ShadowGpu; footprint_scene::limits::SHADOW_SLOTS],
}

/// A shadow map's depth pass: who casts it and how.
#[derive(Debug, Clone)]
pub struct Caster {
    /// `light 0`, `projector 1`, ...
    pub label: String,
    /// World → the caster's clip space (WebGPU depth).
    pub view_proj: Mat4,
    pub resolution: u32,
    pub slope_bias: f32,
}

/// Clip space x, y in [−1, 1] → texture u, v in [0, 1] with v down; depth unchanged (WebGPU
/// clip depth is already 0..1): the lecture's bias matrix for WebGPU's conventions.
fn bias() -> Mat4 {
    rows(&[[0.5, 0.0, 0.0, 0.5], [0.0, -0.5, 0.0, 0.5], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
}

/// An up vector not parallel to `dir`.
fn up_for(dir: Vec3) -> [f32; 3] {
    if dir.normalize().y.abs() > 0.99 {
        [0.0, 0.0, 1.0]
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// A projector's view and projection matrices.
pub fn projector_matrices(p: &Projector) -> (Mat4, Mat4) {
    let cam = Camera {
        projection: Projection::Perspective,
        eye: p.position,
        target: p.target,
        up: p.up,
        fov_y_deg: p.fov_y_deg,
        ortho_height: 2.0,
        near: p.near,
        far: p.far,
    };
    let (view, proj) = camera_matrices(&cam, p.aspect);
    let Some([l, r, b, t]) = p.frustum else { return (view, proj) };
    let (n, f) = (p.near, p.far);
    // The off-centre frustum, with WebGPU depth (0 at near, 1 at far).
    let proj = rows(&[
        [2.0 * n / (r - l), 0.0, (r + l) / (r - l), 0.0],
        [0.0, 2.0 * n / (t - b), (t + b) / (t - b), 0.0],
        [0.0, 0.0, f / (n - f), n * f / (n - f)],
        [0.0, 0.0, -1.0, 0.0],
    ]);
    (view, proj)
}

/// A shadow-casting light's view-projection.
pub fn light_view_proj(l: &Light, s: &ShadowMap) -> Option<Mat4> {
    let (cam, aspect) = match l {
        Light::Spot { position, direction, cutoff_deg, .. } => {
            let d = Vec3::from(*direction);
            let target = (Vec3::from(*position) + d).into();
            (
                Camera {
                    projection: Projection::Perspective,
                    eye: *position,
                    target,
                    up: up_for(d),
                    fov_y_deg: 2.0 * cutoff_deg,
                    ortho_height: 2.0,
                    near: s.near,
                    far: s.far,
                },
                1.0,
            )
        }
        Light::Directional { direction, .. } => {
            let d = Vec3::from(*direction).normalize();
            let eye = (Vec3::from(s.center) - d * (s.near + s.far) / 2.0).into();
            (
                Camera {
                    projection: Projection::Orthographic,
                    eye,
                    target: s.center,
                    up: up_for(d),
                    fov_y_deg: 60.0,
                    ortho_height: 2.0 * s.half_extent,
                    near: s.near,
                    far: s.far,
                },
                1.0,
            )
        }
        Light::Point { .. } => return None,
    };
    let (v, p) = camera_matrices(&cam, aspect);
    Some(p * v)
}

/// A point light's cube faces in layer order: the axis each looks along, and its name.
pub const CUBE_FACES: [([f32; 3], &str); 6] = [
    ([1.0, 0.0, 0.0], "+x"),
    ([-1.0, 0.0, 0.0], "-x"),
    ([0.0, 1.0, 0.0], "+y"),
    ([0.0, -1.0, 0.0], "-y"),
    ([0.0, 0.0, 1.0], "+z"),
    ([0.0, 0.0, -1.0], "-z"),
];

/// A cube face's view and projection: a 90° square frustum from the light along `axis`, up
/// `up_for(axis)` (+y, or +z for the ±y faces). shadow.wgsl's `light_visibility` rebuilds the
/// same view frame per fragment (right = axis × up) and applies this projection.
pub fn cube_face_matrices(position: [f32; 3], axis: [f32; 3], s: &ShadowMap) -> (Mat4, Mat4) {
    let target = (Vec3::from(position) + Vec3::from(axis)).into();
    let cam = Camera {
        projection: Projection::Perspective,
        eye: position,
        target,
        up: up_for(axis.into()),
        fov_y_deg: 90.0,
        ortho_height: 2.0,
        near: s.near,
        far: s.far,
    };
    camera_matrices(&cam, 1.0)
}

/// Every shadow map of the scene, lights first, then projectors, in slot order.
pub fn casters(scene: &Scene) -> Vec<(Caster, ShadowMap)> {
    let mut out = Vec::new();
    for (i, l) in scene.lights.iter().enumerate() {
        let Some(s) = l.shadow() else { continue };
        let caster =
            |label: String, view_proj: Mat4| (Caster { label, view_proj, resolution: s.resolution, slope_bias: s.slope_bias }, s.clone());
        if let Light::Point { position, .. } = l {
            // Six depth passes, one per face, into six consecutive layers.
            for (axis, name) in CUBE_FACES {
                let (v, p) = cube_face_matrices(*position, axis, s);
                out.push(caster(format!("light {i} {name}"), p * v));
            }
        } else if let Some(vp) = light_view_proj(l, s) {
            out.push(caster(format!("light {i}"), vp));
        }
    }
    for (i, p) in scene.projectors.iter().enumerate() {
        if let Some(s) = &p.shadow {
            let (v, pr) = projector_matrices(p);
            out.push((
                Caster { label: format!("projector {i}"), view_proj: pr * v, resolution: s.resolution, slope_bias: s.slope_bias },
                s.clone(),
            ));
        }
    }
    out
}

/// The side of the shadow-map array's layers: the largest caster's resolution.
pub fn shadow_layer_size(scene: &Scene) -> u32 {
    casters(scene).iter().map(|(c, _)| c.resolution).max().unwrap_or(1)
}

fn shadow_code(f: ShadowFilter) -> f32 {
    code_of::<ShadowFilter>(&serde_name(&f)) as f32
}

pub fn projection_uniform(scene: &Scene) -> ProjectionUniform {
    use bytemuck::Zeroable;
    let view = scene_view(scene);
    let mut u = ProjectionUniform::zeroed();
    u.view = view.to_cols_array_2d();
    u.counts = [scene.projectors.len() as u32, 0, 0, 0];
    u.light_shadow = [[-1; 4]; footprint_scene::limits::MAX_LIGHTS];
    let size = shadow_layer_size(scene) as f32;
    // Slots are uniform entries (one per shadow-casting light or projector), layers the
    // array's layers in `casters` order (six for a point light's cube).
    let (mut slot, mut layer) = (0usize, 0u32);
    let mut shadow_slot = |s: &ShadowMap, vp: Mat4, layers: u32, u: &mut ProjectionUniform| {
        let r = s.resolution as f32 / size;
        u.shadows[slot] = ShadowGpu {
            matrix: (bias() * vp).to_cols_array_2d(),
            params: [s.constant_bias, layer as f32, shadow_code(s.filter), s.pcf_size as f32],
            scale: [r, r, 1.0 / size, (layers == 6) as u32 as f32],
        };
        slot += 1;
        layer += layers;
        slot as i32 - 1
    };
    for (i, l) in scene.lights.iter().enumerate() {
        let Some(s) = l.shadow() else { continue };
        // A cube's slot holds bias · P of its faces (one projection for all six); the shader
        // puts each fragment into its face's view frame itself.
        let vp = if let Light::Point { position, .. } = l {
            Some(cube_face_matrices(*position, CUBE_FACES[0].0, s).1)
        } else {
            light_view_proj(l, s)
        };
        if let Some(vp) = vp {
            u.light_shadow[i] = [shadow_slot(s, vp, l.shadow_layers(), &mut u), 0, 0, 0];
        }
    }
    for (i, p) in scene.projectors.iter().enumerate() {
        let (v, pr) = projector_matrices(p);
        let shadow = p.shadow.as_ref().map_or(-1, |s| shadow_slot(s, pr * v, 1, &mut u));
        let object_space = p.formulation == ProjectorFormulation::ObjectSpace;
        // Version 2 (eye space): T = bias · P · V_light · V_eye⁻¹. Version 1 (object space):
        // bias · P · V_light here, times each object's model matrix in the vertex shader.
        let matrix = if object_space { bias() * pr * v } else { bias() * pr * v * view.inverse() };
        let forward = (Vec3::from(p.target) - Vec3::from(p.position)).normalize();
        let pos = Vec3::from(p.position);
        let rgb = Vec3::from(p.color) * p.intensity;
        u.projectors[i] = ProjectorGpu {
            matrix: matrix.to_cols_array_2d(),
            position: [pos.x, pos.y, pos.z, p.near],
            color: [rgb.x, rgb.y, rgb.z, code_of::<ReverseProjection>(&serde_name(&p.reverse)) as f32],
            attenuation: [p.attenuation[0], p.attenuation[1], p.attenuation[2], object_space as u32 as f32],
            plane: [forward.x, forward.y, forward.z, -forward.dot(pos) - p.near],
            shadow: [shadow, 0, 0, 0],
        };
    }
    u
}

/// Per instance (in the engine's batch order), bit i set where projector i culls the object:
/// its bounding sphere lies wholly behind the projector's plane.
pub fn cull_masks(scene: &Scene, batches: &[Batch]) -> Vec<u32> {
    let mut out = Vec::new();
    for b in batches {
        let (lo, hi) = b
            .mesh
            .vertices
            .iter()
            .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), v| (lo.min(v.position.into()), hi.max(v.position.into())));
        let centre = (lo + hi) / 2.0;
        let radius = b.mesh.vertices.iter().map(|v| (Vec3::from(v.position) - centre).length()).fold(0.0, f32::max);
        for &i in &b.objects {
            let m = object_matrix(&scene.objects[i].transform).unwrap_or(Mat4::IDENTITY);
            let c = (m * Vec4::from((centre, 1.0))).truncate();
            let scale = m.x_axis.truncate().length().max(m.y_axis.truncate().length()).max(m.z_axis.truncate().length());
            let mut mask = 0u32;
            for (k, p) in scene.projectors.iter().enumerate() {
                let forward = (Vec3::from(p.target) - Vec3::from(p.position)).normalize();
                if p.reverse == ReverseProjection::Cull && forward.dot(c - Vec3::from(p.position)) < -radius * scale {
                    mask |= 1 << k;
                }
            }
            out.push(mask);
        }
    }
    if out.is_empty() {
        out.push(0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tu(animation: Option<TextureAnimation>) -> TextureUse {
        TextureUse {
            texture: "t".into(),
            sampler: "s".into(),
            uv_set: 0,
            transform: UvTransform::default(),
            coordinates: TexCoordSource::Natural,
            matrix: None,
            animation,
            interpolation: Interpolation::Perspective,
        }
    }

    #[test]
    fn animation_keys_interpolate_clamp_and_repeat() {
        let key = |time: f32, x: f32| AnimationKey {
            time,
            transform: Some(UvTransform { offset: [x, 0.0], ..UvTransform::default() }),
            matrix: None,
        };
        let mut a = TextureAnimation { keys: vec![key(1.0, 0.0), key(3.0, 1.0)], repeat: false };
        let at = |a: &TextureAnimation, t: f32| animated(&tu(Some(a.clone())), t).0.offset[0];
        assert_eq!(at(&a, 0.0), 0.0);
        assert_eq!(at(&a, 2.0), 0.5);
        assert_eq!(at(&a, 9.0), 1.0);
        a.repeat = true;
        // Time wraps modulo the last key's time (3): 4.5 → 1.5, a quarter of the way.
        assert!((at(&a, 4.5) - 0.25).abs() < 1e-6);
    }

    #[test]
    fn world_eye_linear_planes_are_multiplied_by_the_inverse_view() {
        let scene: Scene =
            serde_json::from_value(serde_json::json!({"camera": {"eye": [1.0, 2.0, 3.0], "target": [0.0, 0.0, 0.0]}})).unwrap();
        let planes = [[0.3, 0.1, 0.2, 0.5], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
        let mut t = tu(None);
        t.coordinates = TexCoordSource::EyeLinear { planes, space: PlaneSpace::World };
        let u = texgen_uniform(&scene, Some(&t));
        let (input, view) = (Mat4::from_cols_array_2d(&u.input), Mat4::from_cols_array_2d(&u.view));
        // Applied to eye-space points, the world plane gives plane · p_world.
        let p = Vec4::new(0.7, -0.2, 0.4, 1.0);
        let s = (input * view * p).x;
        assert!((s - (0.3 * 0.7 + 0.1 * -0.2 + 0.2 * 0.4 + 0.5)).abs() < 1e-5, "{s}");
    }

    #[test]
    fn the_bias_matrix_maps_clip_space_to_texture_space_with_v_down() {
        let b = bias();
        let top_left = b * Vec4::new(-1.0, 1.0, 0.25, 1.0);
        assert_eq!((top_left.x, top_left.y, top_left.z, top_left.w), (0.0, 0.0, 0.25, 1.0));
        let bottom_right = b * Vec4::new(2.0, -2.0, 1.0, 2.0);
        assert_eq!((bottom_right.x / bottom_right.w, bottom_right.y / bottom_right.w), (1.0, 1.0));
    }

    #[test]
    fn cube_faces_share_one_projection_and_the_frame_shadow_wgsl_rebuilds() {
        let s: ShadowMap = serde_json::from_value(serde_json::json!({"near": 0.1, "far": 10.0})).unwrap();
        let light = [0.3, 1.2, -0.4];
        let p0 = cube_face_matrices(light, CUBE_FACES[0].0, &s).1;
        for (axis, name) in CUBE_FACES {
            let (view, proj) = cube_face_matrices(light, axis, &s);
            assert_eq!(proj, p0, "{name}: one projection for all faces (the uniform holds one)");
            // shadow.wgsl: up = +y (+z for the ±y faces), right = axis × up, view = (right·d, up·d, −|d_axis|)
            let a = Vec3::from(axis);
            let up = if a.y != 0.0 { Vec3::Z } else { Vec3::Y };
            for d in [Vec3::new(0.2, -0.3, 0.1), Vec3::new(-0.4, 0.1, 0.35)] {
                let d = a * 1.5 + d; // inside this face's frustum
                let p = Vec3::from(light) + d;
                let rebuilt = Vec4::new(a.cross(up).dot(d), up.dot(d), -a.dot(d), 1.0);
                let want = view * Vec4::from((p, 1.0));
                assert!((want - rebuilt).abs().max_element() < 1e-5, "{name}: {want} vs {rebuilt}");
            }
        }
    }

    #[test]
    fn cull_marks_objects_wholly_behind_the_projector() {
        let scene: Scene = serde_json::from_value(serde_json::json!({
        "camera": {"eye": [0.0, 0.0, 5.0], "target": [0.0, 0.0, 0.0]},
        "projectors": [{"position": [0.0, 0.0, 0.0], "target": [0.0, 0.0, -1.0], "texture": "t", "reverse": "cull"}],
        "objects": [
            {"mesh": {"cube": {}}, "material": "m", "transform": {"translation": [0.0, 0.0, -3.0]}},
            {"mesh": {"cube": {}}, "material": "m", "transform": {"translation": [0.0, 0.0, 3.0]}},
            {"mesh": {"cube": {}}, "material": "m", "transform": {"translation": [0.0, 0.0, 0.5]}}
        ]}))
        .unwrap();
        let mesh = crate::mesh::build(&Mesh::Cube { size: [1.0; 3] }, std::path::Path::new(".")).unwrap();
        let batches = vec![Batch { mesh, material: "m".into(), objects: vec![0, 1, 2], billboard: false, bake_attributes: None }];
        // In front: lit; wholly behind: culled; straddling the plane: kept (the remedy's limit).
        assert_eq!(cull_masks(&scene, &batches), vec![0, 1, 0]);
    }
}
