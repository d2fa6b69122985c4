//! glTF 2.0 files as footprint scenes: the default scene's node hierarchy flattened into
//! objects (one per triangle primitive, its mesh read from the file by `Mesh::Gltf`), the
//! samplers as glTF defines them, the materials mapped onto footprint's light model, the first
//! camera of a depth-first walk (or one that frames the scene), KHR_lights_punctual lights (or
//! a default light); and the `imports` of a footprint scene expanded into its own objects.
//! What footprint does not draw is listed, per JSON pointer, in `Scene::import_ignored`.

pub mod data;

use crate::error::{Failure, Problem};
use crate::*;
use data::GltfData;
use glam::{Mat4, Vec3};
use std::path::Path;

pub use data::SUPPORTED_EXTENSIONS;

/// Whether a path names a glTF file (`.gltf` or `.glb`, any case).
pub fn is_gltf_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// `lod_max_clamp` of a glTF sampler without mips (see `sampler_of`).
pub const LEVEL_0_ONLY: f32 = 0.25;

/// The ambient light of a file without lights, beside the default directional light.
pub const DEFAULT_AMBIENT: f32 = 0.2;

/// glTF's sampler as footprint's: `magFilter`/`minFilter` with the mip filter that 9984–9987
/// carry. NEAREST or LINEAR minification reads level 0 only, through `lod_max_clamp` 0.25: the
/// nearest mip level is then 0, while the level of detail above 0 still chooses the min
/// filter (WebGPU, as Vulkan, calls a sample magnified from the clamped level, so a clamp of 0
/// would filter every sample with the mag filter, which is not glTF's NEAREST). Undefined
/// filters are LINEAR and LINEAR_MIPMAP_LINEAR (the spec leaves them to the viewer; this is
/// what three.js does); wrap modes default to REPEAT.
pub fn sampler_of(s: &::gltf::texture::Sampler) -> Sampler {
    use ::gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => AddressMode::Repeat,
        WrappingMode::MirroredRepeat => AddressMode::MirrorRepeat,
        WrappingMode::ClampToEdge => AddressMode::ClampToEdge,
    };
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => FilterMode::Nearest,
        Some(MagFilter::Linear) | None => FilterMode::Linear,
    };
    // (min filter, mip filter, whether mips are read)
    let (min, mip, mips) = match s.min_filter() {
        Some(MinFilter::Nearest) => (FilterMode::Nearest, FilterMode::Nearest, false),
        Some(MinFilter::Linear) => (FilterMode::Linear, FilterMode::Nearest, false),
        Some(MinFilter::NearestMipmapNearest) => (FilterMode::Nearest, FilterMode::Nearest, true),
        Some(MinFilter::LinearMipmapNearest) => (FilterMode::Linear, FilterMode::Nearest, true),
        Some(MinFilter::NearestMipmapLinear) => (FilterMode::Nearest, FilterMode::Linear, true),
        Some(MinFilter::LinearMipmapLinear) | None => (FilterMode::Linear, FilterMode::Linear, true),
    };
    let mut out: Sampler = serde_json::from_str("{}").expect("every sampler field has a default");
    out.address_mode_u = wrap(s.wrap_s());
    out.address_mode_v = wrap(s.wrap_t());
    out.mag_filter = mag;
    out.min_filter = min;
    out.mipmap_filter = mip;
    if !mips {
        out.lod_max_clamp = LEVEL_0_ONLY;
    }
    out
}

/// KHR_texture_transform as footprint's transform: glTF's uv' = T · R · S · uv with
/// R = [cos r, sin r; −sin r, cos r] (the ratified spec's rotation, as three.js and the
/// Khronos sample viewer apply it) is footprint's `UvTransform` with the rotation negated.
pub fn uv_transform_of(t: &::gltf::texture::TextureTransform) -> UvTransform {
    UvTransform { offset: t.offset(), rotation: -t.rotation(), scale: t.scale() }
}

/// An occlusion texture's KHR_texture_transform, read from its extension data: the `gltf`
/// crate 1.4.1 reads the extension on textureInfo (base colour, metallic-roughness, emissive)
/// but not on occlusionTextureInfo. As [`uv_transform_of`], with its texCoord override.
fn occlusion_transform(o: &::gltf::material::OcclusionTexture, at: &str) -> Result<Option<(UvTransform, Option<u32>)>, Problem> {
    let Some(value) = o.extension_value("KHR_texture_transform") else { return Ok(None) };
    let t: ::gltf::json::extensions::texture::TextureTransform = serde_json::from_value(value.clone())
        .map_err(|e| Problem::new(format!("{at}/occlusionTexture/extensions/KHR_texture_transform"), e.to_string()))?;
    Ok(Some((UvTransform { offset: t.offset.0, rotation: -t.rotation.0, scale: t.scale.0 }, t.tex_coord)))
}

/// An occlusion texture's TEXCOORD, its KHR_texture_transform's override first (a malformed
/// extension is reported where the texture is imported).
fn occlusion_tex_coord(o: &::gltf::material::OcclusionTexture) -> u32 {
    occlusion_transform(o, "").ok().flatten().and_then(|(_, t)| t).unwrap_or(o.tex_coord())
}

/// Phong exponent for a glTF roughness: GGX with α = roughness² has the peak of Blinn-Phong
/// with exponent 2/α² − 2, and a Phong (R·V) lobe matches a Blinn lobe of 4 times its
/// exponent; clamped to 1..=2048.
pub fn shininess_of_roughness(roughness: f32) -> f32 {
    let a2 = (roughness * roughness).powi(2).max(1e-6);
    ((2.0 / a2 - 2.0) / 4.0).clamp(1.0, 2048.0)
}

/// The metallic-roughness material as footprint's Phong one: diffuse (and ambient) =
/// base colour × (1 − metallic), specular = mix(0.04, base colour, metallic), shininess from
/// roughness; KHR_materials_unlit gives unlit shading with the base colour. With a
/// metallic-roughness map (`per_texel`), the colours are the dielectric's (metallic 0) and
/// the map moves them per fragment (`Material::metallic_roughness`).
fn material_of(m: &::gltf::Material, texture_use: Option<TextureUse>, per_texel: bool) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let bc = pbr.base_color_factor();
    let metal = if per_texel { 0.0 } else { pbr.metallic_factor().clamp(0.0, 1.0) };
    let rgb = [bc[0], bc[1], bc[2]];
    let mut out: Material = serde_json::from_str("{}").expect("every material field has a default");
    out.base_color = bc;
    if m.unlit() {
        out.shading = Shading::Unlit;
    } else {
        out.shading = Shading::Phong;
        out.diffuse = rgb.map(|c| c * (1.0 - metal));
        out.ambient = out.diffuse;
        out.specular = rgb.map(|c| 0.04 + (c - 0.04) * metal);
        out.shininess = shininess_of_roughness(pbr.roughness_factor().clamp(0.0, 1.0));
    }
    match m.alpha_mode() {
        ::gltf::material::AlphaMode::Opaque => out.base_color[3] = 1.0,
        ::gltf::material::AlphaMode::Mask => out.alpha_cutoff = Some(m.alpha_cutoff().unwrap_or(0.5).clamp(0.0, 1.0)),
        ::gltf::material::AlphaMode::Blend => out.blend = Some(serde_json::from_str("{}").expect("every blend field has a default")),
    }
    out.base_color_texture = texture_use;
    out
}

/// A glTF file read into a footprint scene.
pub struct Imported {
    pub scene: Scene,
    /// The problems of the file that are not errors: what is not drawn, per pointer.
    pub ignored: Vec<String>,
}

fn mat4_of_rows(rows: [[f32; 4]; 4]) -> Mat4 {
    Mat4::from_cols_array_2d(&rows).transpose()
}

fn rows_of(m: Mat4) -> [[f32; 4]; 4] {
    m.transpose().to_cols_array_2d()
}

/// What the walk of the node graph collects.
struct Walk {
    objects: Vec<(usize, usize, Mat4)>,
    camera: Option<(usize, Mat4)>,
    lights: Vec<(usize, Mat4)>,
}

fn walk(node: ::gltf::Node, parent: Mat4, path: &mut Vec<usize>, out: &mut Walk) -> Result<(), Problem> {
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if !world.is_finite() {
        return Err(Problem::new(format!("/nodes/{}", node.index()), "the node's world transform is not finite"));
    }
    if let Some(mesh) = node.mesh() {
        for p in mesh.primitives() {
            out.objects.push((mesh.index(), p.index(), world));
        }
    }
    if let (None, Some(c)) = (&out.camera, node.camera()) {
        out.camera = Some((c.index(), world));
    }
    if let Some(l) = node.light() {
        out.lights.push((l.index(), world));
    }
    path.push(node.index());
    for (k, child) in node.children().enumerate() {
        if path.contains(&child.index()) {
            return Err(Problem::new(
                format!("/nodes/{}/children/{k}", node.index()),
                format!("node {} is its own ancestor: the node graph has a cycle", child.index()),
            ));
        }
        walk(child, world, path, out)?;
    }
    path.pop();
    Ok(())
}

/// The world-space bounds of the objects, from the POSITION accessors' min and max (which
/// glTF requires).
fn bounds(doc: &::gltf::Document, objects: &[(usize, usize, Mat4)]) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for &(mesh, prim, world) in objects {
        let p = doc.meshes().nth(mesh)?.primitives().nth(prim)?;
        let b = p.bounding_box();
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { b.min[0] } else { b.max[0] },
                if k & 2 == 0 { b.min[1] } else { b.max[1] },
                if k & 4 == 0 { b.min[2] } else { b.max[2] },
            );
            let w = world.transform_point3(corner);
            lo = lo.min(w);
            hi = hi.max(w);
        }
    }
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// Read a glTF file as a scene. `file` is how the scene names it (relative to `base_dir`,
/// where its own relative URIs resolve too); names of the scene's parts start with `prefix`.
pub fn import(base_dir: &Path, file: &str, prefix: &str) -> Result<Imported, Vec<Problem>> {
    // The scene needs the document only; the buffers are read with the meshes, once.
    let data = GltfData::open_document(&base_dir.join(file))?;
    import_data(&data, file, prefix)
}

/// `import` of a file already read (the fuzz target reads any bytes so).
pub fn import_data(data: &GltfData, file: &str, prefix: &str) -> Result<Imported, Vec<Problem>> {
    let doc = &data.document;
    let mut ignored = Vec::new();
    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            ignored.push(format!("/extensionsUsed: extension {ext} is not supported; what it adds is not drawn"));
        }
    }
    let Some(gscene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Err(vec![Problem::new("/scenes", "the file has no scene to draw")]);
    };
    let mut w = Walk { objects: Vec::new(), camera: None, lights: Vec::new() };
    for node in gscene.nodes() {
        walk(node, Mat4::IDENTITY, &mut Vec::new(), &mut w).map_err(|p| vec![p])?;
    }
    let mut scene: Scene = serde_json::from_value(serde_json::json!({
        "camera": {"eye": [0.0, 0.0, 1.0], "target": [0.0, 0.0, 0.0]}
    }))
    .expect("a minimal scene");
    // Samplers: one per glTF sampler, and glTF's defaults for textures without one.
    let sampler_name = |s: Option<usize>| match s {
        Some(i) => format!("{prefix}sampler{i}"),
        None => format!("{prefix}sampler_default"),
    };
    let mut used_images = std::collections::BTreeSet::new();
    // (material index, whether the object's transform mirrors it, the material)
    let mut materials_needed: Vec<(Option<usize>, bool, ::gltf::Material)> = Vec::new();
    for (mesh, prim, world) in &w.objects {
        let p = doc.meshes().nth(*mesh).and_then(|m| m.primitives().nth(*prim)).expect("walked");
        let at = format!("/meshes/{mesh}/primitives/{prim}");
        if p.mode() != ::gltf::mesh::Mode::Triangles {
            ignored.push(format!("{at}/mode: {:?} is not drawn (only triangles)", p.mode()));
            continue;
        }
        if p.morph_targets().next().is_some() {
            ignored.push(format!("{at}/targets: morph targets are not applied"));
        }
        let m = p.material();
        let sets = uv_sets_of(&m);
        // glTF: a world transform with a negative determinant turns the front faces clockwise.
        let mirrored = !m.double_sided() && world.determinant() < 0.0;
        if !materials_needed.iter().any(|(i, r, _)| (*i, *r) == (m.index(), mirrored)) {
            materials_needed.push((m.index(), mirrored, m.clone()));
        }
        let mname = material_name(prefix, m.index(), sets.primary, mirrored);
        let mut object: Object = serde_json::from_value(serde_json::json!({
            "mesh": {"gltf": {"file": file, "mesh": mesh, "primitive": prim, "uv_set": sets.primary}},
            "material": mname,
        }))
        .expect("an object");
        if let Mesh::Gltf { second_uv_set, .. } = &mut object.mesh {
            *second_uv_set = sets.second;
        }
        object.transform = Transform { matrix: Some(rows_of(*world)), ..Transform::default() };
        scene.objects.push(object);
    }
    let bounds = bounds(doc, &w.objects);
    if let Some((camera, world)) = w.camera {
        let c = doc.cameras().nth(camera).expect("walked");
        let eye = world.transform_point3(Vec3::ZERO);
        let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
        scene.camera.eye = eye.into();
        scene.camera.target = (eye + forward).into();
        scene.camera.up = up.into();
        match c.projection() {
            ::gltf::camera::Projection::Perspective(p) => {
                scene.camera.projection = Projection::Perspective;
                scene.camera.fov_y_deg = p.yfov().to_degrees();
                scene.camera.near = p.znear();
                scene.camera.far = p.zfar().unwrap_or_else(|| far_for(bounds, eye));
                if let Some(a) = p.aspect_ratio() {
                    scene.output.width = ((scene.output.height as f32 * a).round() as u32).max(1);
                }
            }
            ::gltf::camera::Projection::Orthographic(o) => {
                scene.camera.projection = Projection::Orthographic;
                scene.camera.ortho_height = 2.0 * o.ymag();
                scene.camera.near = o.znear();
                scene.camera.far = o.zfar();
                if o.ymag() != 0.0 {
                    scene.output.width = ((scene.output.height as f32 * o.xmag() / o.ymag()).abs().round() as u32).max(1);
                }
            }
        }
    } else {
        // Frame the bounds: looking along −z, the bounding sphere filling a 45° view.
        let (lo, hi) = bounds.unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let centre = (lo + hi) / 2.0;
        let r = ((hi - lo).length() / 2.0).max(1e-3);
        let dist = r / (22.5f32.to_radians()).sin();
        scene.camera.fov_y_deg = 45.0;
        scene.camera.eye = (centre + Vec3::Z * dist).into();
        scene.camera.target = centre.into();
        scene.camera.near = (dist - r).max(dist * 0.01);
        scene.camera.far = dist + r;
    }
    for (light, world) in &w.lights {
        if scene.lights.len() == crate::limits::MAX_LIGHTS {
            ignored.push(format!("/extensions/KHR_lights_punctual/lights/{light}: more than {} lights", crate::limits::MAX_LIGHTS));
            continue;
        }
        let l = doc.lights().and_then(|mut ls| ls.nth(*light)).expect("walked");
        let pos: [f32; 3] = world.transform_point3(Vec3::ZERO).into();
        let dir: [f32; 3] = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero().into();
        let (color, intensity) = (l.color(), l.intensity());
        // Point and spot lights fall off with the inverse square of distance (glTF's candela);
        // `range` is not modelled.
        let attenuation = [0.0, 0.0, 1.0];
        scene.lights.push(match l.kind() {
            ::gltf::khr_lights_punctual::Kind::Directional => Light::Directional { direction: dir, color, intensity, shadow: None },
            ::gltf::khr_lights_punctual::Kind::Point => Light::Point { position: pos, color, intensity, attenuation, shadow: None },
            ::gltf::khr_lights_punctual::Kind::Spot { outer_cone_angle, .. } => Light::Spot {
                position: pos,
                direction: dir,
                color,
                intensity,
                attenuation,
                cutoff_deg: outer_cone_angle.to_degrees(),
                exponent: 0.0,
                shadow: None,
            },
        });
    }
    if w.lights.is_empty() {
        // No lights: a headlight along the view direction and some ambient light.
        let eye = Vec3::from(scene.camera.eye);
        let dir = (Vec3::from(scene.camera.target) - eye).normalize_or_zero();
        scene.lights.push(Light::Directional { direction: dir.into(), color: [1.0; 3], intensity: 1.0, shadow: None });
        scene.ambient_light = [DEFAULT_AMBIENT; 3];
    } else {
        scene.ambient_light = [0.0; 3];
    }
    for (index, mirrored, m) in materials_needed {
        let at = index.map_or("/materials".to_owned(), |i| format!("/materials/{i}"));
        let sets = uv_sets_of(&m);
        // A texture use of `texture` on `tex_coord`, through its KHR_texture_transform if any.
        let mut texture_use = |texture: ::gltf::Texture, srgb: bool, tex_coord: u32, transform: Option<UvTransform>| {
            let (image, sampler) = (texture.source().index(), texture.sampler());
            used_images.insert((image, srgb));
            scene.samplers.entry(sampler_name(sampler.index())).or_insert_with(|| sampler_of(&sampler));
            let mut tu: TextureUse = serde_json::from_value(serde_json::json!({
                "texture": texture_name(prefix, image, srgb),
                "sampler": sampler_name(sampler.index()),
            }))
            .expect("a texture use");
            tu.uv_set = u32::from(tex_coord != sets.primary);
            if let Some(t) = transform {
                tu.transform = t;
            }
            tu
        };
        let info_transform = |info: &::gltf::texture::Info| info.texture_transform().map(|t| uv_transform_of(&t));
        let pbr = m.pbr_metallic_roughness();
        let base =
            pbr.base_color_texture().map(|info| texture_use(info.texture(), true, effective_tex_coord(&info), info_transform(&info)));
        if m.normal_texture().is_some() {
            ignored.push(format!("{at}/normalTexture: not drawn (the light model has no per-texel normal)"));
        }
        let unlit = m.unlit();
        let metallic_roughness = match pbr.metallic_roughness_texture() {
            Some(_) if unlit => {
                ignored.push(format!(
                    "{at}/pbrMetallicRoughness/metallicRoughnessTexture: not drawn (KHR_materials_unlit draws the base colour only)"
                ));
                None
            }
            Some(info) => Some(texture_use(info.texture(), false, effective_tex_coord(&info), info_transform(&info))),
            None => None,
        };
        let mut material = material_of(&m, base, metallic_roughness.is_some());
        // The cull mode: a single-sided material drops its back faces (front ones where the
        // object's transform mirrors it, its front faces then being clockwise).
        if !m.double_sided() {
            material.cull = if mirrored { Cull::Front } else { Cull::Back };
        }
        let occlusion = match m.occlusion_texture() {
            Some(o) if unlit => {
                // not drawn, but its extension refused when malformed, as the gltf crate's
                // validation refuses those of the textures it reads
                occlusion_transform(&o, &at).map_err(|p| vec![p])?;
                ignored.push(format!("{at}/occlusionTexture: not drawn (KHR_materials_unlit draws the base colour only)"));
                None
            }
            Some(o) => {
                let transform = occlusion_transform(&o, &at).map_err(|p| vec![p])?;
                let tex_coord = transform.as_ref().and_then(|(_, t)| *t).unwrap_or(o.tex_coord());
                Some((texture_use(o.texture(), false, tex_coord, transform.map(|(t, _)| t)), o.strength().clamp(0.0, 1.0)))
            }
            None => None,
        };
        let emissive_factor = m.emissive_factor();
        let emissive = match m.emissive_texture() {
            Some(_) if unlit => {
                ignored.push(format!("{at}/emissiveTexture: not drawn (KHR_materials_unlit draws the base colour only)"));
                None
            }
            Some(info) => Some(texture_use(info.texture(), true, effective_tex_coord(&info), info_transform(&info))),
            None => None,
        };
        if unlit && emissive_factor != [0.0; 3] && m.emissive_texture().is_none() {
            ignored.push(format!("{at}/emissiveFactor: not drawn (KHR_materials_unlit draws the base colour only)"));
        }
        let mr_factors = (pbr.metallic_factor().clamp(0.0, 1.0), pbr.roughness_factor().clamp(0.0, 1.0));
        if !unlit && (metallic_roughness.is_some() || occlusion.is_some() || emissive.is_some() || emissive_factor != [0.0; 3]) {
            let maps =
                SurfaceMaps { metallic_roughness: metallic_roughness.map(|tu| (tu, mr_factors)), occlusion, emissive, emissive_factor };
            stages_of(&mut material, maps);
        }
        scene.materials.insert(material_name(prefix, index, sets.primary, mirrored), material);
    }
    for (image, srgb) in used_images {
        let img = doc.images().nth(image).expect("validated");
        let mut t: Texture = serde_json::from_str("{}").expect("every texture field is optional");
        match img.source() {
            ::gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                let dir = Path::new(file).parent().unwrap_or(Path::new(""));
                t.file = Some(dir.join(uri).to_string_lossy().into_owned());
            }
            _ => t.gltf_image = Some(GltfImage { file: file.to_owned(), image: image as u32 }),
        }
        // Base colour and emissive textures are sRGB-encoded, occlusion maps linear (glTF 2.0
        // §3.9.2 and §3.9.4).
        t.srgb = Some(srgb);
        scene.textures.insert(texture_name(prefix, image, srgb), t);
    }
    for a in doc.animations() {
        ignored.push(format!("/animations/{}: animations are not played", a.index()));
    }
    for s in doc.skins() {
        ignored.push(format!("/skins/{}: skins are not applied", s.index()));
    }
    scene.import_ignored = ignored.clone();
    Ok(Imported { scene, ignored })
}

/// The UV sets of a material's mesh: UV set 0 is the TEXCOORD that the base colour texture
/// reads (else the metallic-roughness map's, the occlusion's, the emissive's, else 0), UV set 1 the other one a texture
/// reads, if any (it reaches the shader as the bake atlas's coordinates do).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct UvSets {
    primary: u32,
    second: Option<u32>,
}

/// A texture's TEXCOORD, KHR_texture_transform's override first.
fn effective_tex_coord(info: &::gltf::texture::Info) -> u32 {
    info.texture_transform().and_then(|x| x.tex_coord()).unwrap_or(info.tex_coord())
}

fn uv_sets_of(m: &::gltf::Material) -> UvSets {
    let unlit = m.unlit();
    let base = m.pbr_metallic_roughness().base_color_texture().map(|i| effective_tex_coord(&i));
    let metallic_roughness = m.pbr_metallic_roughness().metallic_roughness_texture().filter(|_| !unlit).map(|i| effective_tex_coord(&i));
    let occlusion = m.occlusion_texture().filter(|_| !unlit).map(|o| occlusion_tex_coord(&o));
    let emissive = m.emissive_texture().filter(|_| !unlit).map(|i| effective_tex_coord(&i));
    let used = [base, metallic_roughness, occlusion, emissive];
    let primary = used.iter().flatten().next().copied().unwrap_or(0);
    UvSets { primary, second: used.iter().flatten().copied().find(|&t| t != primary) }
}

/// What a lit material draws beyond the base colour: its metallic-roughness map (with the
/// metallic and roughness factors), occlusion map (with its strength) and emission.
struct SurfaceMaps {
    metallic_roughness: Option<(TextureUse, (f32, f32))>,
    occlusion: Option<(TextureUse, f32)>,
    emissive: Option<TextureUse>,
    emissive_factor: [f32; 3],
}

/// A lit material with surface maps or emission as texture slots and combiner stages, in
/// footprint's light model: C = T·P + S + E·Te, where P (`primary`: ambient + diffuse) and S
/// (`specular`) are lit per fragment with the metallic-roughness and occlusion maps
/// (`Material::metallic_roughness` and `occlusion`, read by the stage pipeline's light model),
/// T is the base colour texture, E the emissive factor and Te the emissive texture. A texture
/// read twice the same way (an occlusion map packed into the metallic-roughness image, on the
/// same coordinates) takes one slot. Each stage is clamped to [0, 1] (the combiners' rule), as
/// the final colour is in the one-texture path.
fn stages_of(material: &mut Material, maps: SurfaceMaps) {
    let mut textures: Vec<TextureUse> = Vec::new();
    let mut slot = |tu: TextureUse| -> u32 {
        let same = |a: &TextureUse| serde_json::to_value(a).ok() == serde_json::to_value(&tu).ok();
        let i = textures.iter().position(same).unwrap_or_else(|| {
            textures.push(tu);
            textures.len() - 1
        });
        i as u32
    };
    let source = |i: u32| [Source::Texture0, Source::Texture1, Source::Texture2, Source::Texture3][i as usize];
    let stage = |combine: Combiner, args: Vec<Source>, constant: [f32; 4]| Stage { combine, args, constant };
    let base = material.base_color_texture.take().map(&mut slot);
    if let Some((tu, (metallic, roughness))) = maps.metallic_roughness {
        material.metallic_roughness = Some(MetallicRoughnessMap { slot: slot(tu), metallic, roughness });
    }
    if let Some((tu, strength)) = maps.occlusion {
        material.occlusion = Some(OcclusionMap { slot: slot(tu), strength });
    }
    let mut stages = vec![match base {
        Some(t) => stage(Combiner::ModulateAdd, vec![Source::Primary, source(t), Source::Specular], [1.0; 4]),
        None => stage(Combiner::Add, vec![Source::Primary, Source::Specular], [1.0; 4]),
    }];
    let e = [maps.emissive_factor[0], maps.emissive_factor[1], maps.emissive_factor[2], 0.0];
    match maps.emissive {
        Some(tu) => {
            let t = source(slot(tu));
            stages.push(stage(Combiner::ModulateAdd, vec![t, Source::Constant, Source::Previous], e));
        }
        None if maps.emissive_factor != [0.0; 3] => stages.push(stage(Combiner::Add, vec![Source::Previous, Source::Constant], e)),
        None => {}
    }
    material.textures = textures;
    material.stages = stages;
}

fn texture_name(prefix: &str, image: usize, srgb: bool) -> String {
    if srgb {
        format!("{prefix}image{image}")
    } else {
        format!("{prefix}image{image}_linear")
    }
}

fn far_for(bounds: Option<(Vec3, Vec3)>, eye: Vec3) -> f32 {
    bounds.map_or(100.0, |(lo, hi)| (eye - (lo + hi) / 2.0).length() + (hi - lo).length()).max(1.0)
}

fn material_name(prefix: &str, index: Option<usize>, uv_set: u32, mirrored: bool) -> String {
    let mut name = index.map_or_else(|| format!("{prefix}material_default"), |i| format!("{prefix}material{i}"));
    if uv_set != 0 {
        name.push_str(&format!("_uv{uv_set}"));
    }
    if mirrored {
        // The same material on mirrored objects culls the other side.
        name.push_str("_mirrored");
    }
    name
}

/// Expand a scene's `imports` into its objects, materials, textures and samplers (prefixed
/// `import<i>:`), each import's transform applied before the file's own, its overrides set.
pub fn expand_imports(name: &str, scene: &mut Scene, base_dir: &Path) -> Result<(), Failure> {
    let mut problems = Vec::new();
    for (i, imp) in std::mem::take(&mut scene.imports).into_iter().enumerate() {
        let at = format!("/imports/{i}");
        let imported = match import(base_dir, &imp.file, &format!("import{i}:")) {
            Ok(x) => x,
            Err(ps) => {
                problems.extend(ps.into_iter().map(|p| Problem::new(format!("{at}/file"), format!("{}: {}", imp.file, describe(&p)))));
                continue;
            }
        };
        let placement = match crate::transform::object_matrix(&imp.transform) {
            Ok(m) => m,
            Err((pointer, e)) => {
                problems.push(Problem::new(format!("{at}/transform{pointer}"), e));
                continue;
            }
        };
        let s = imported.scene;
        for mut o in s.objects {
            let own = mat4_of_rows(o.transform.matrix.expect("imported objects have matrices"));
            o.transform = Transform { matrix: Some(rows_of(placement * own)), ..Transform::default() };
            scene.objects.push(o);
        }
        for (k, mut sm) in s.samplers {
            if let Some(method) = imp.method {
                sm.method = method;
            }
            if let Some(a) = imp.max_anisotropy {
                sm.max_anisotropy = a;
                if a > 1 {
                    sm.mag_filter = FilterMode::Linear;
                    sm.min_filter = FilterMode::Linear;
                    sm.mipmap_filter = FilterMode::Linear;
                }
            }
            scene.samplers.insert(k, sm);
        }
        for (k, mut m) in s.materials {
            if let Some(c) = &imp.coordinates {
                for tu in m.base_color_texture.iter_mut().chain(m.textures.iter_mut()) {
                    tu.coordinates = c.clone();
                }
            }
            scene.materials.insert(k, m);
        }
        scene.textures.extend(s.textures);
        scene.import_ignored.extend(imported.ignored.into_iter().map(|x| format!("{at} ({}): {x}", imp.file)));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Failure::BadInput { file: name.to_owned(), problems })
    }
}

/// A glTF file's problems as one message that names the file and each glTF JSON pointer
/// (`model.glb: /accessors/3: ...`); `relocate` turns it back into the file's own problems.
pub fn located(file: &str, problems: &[Problem]) -> String {
    problems.iter().map(|p| format!("{file}: {}", describe(p))).collect::<Vec<_>>().join("; ")
}

/// A failure of a scene read from the glTF file `file` itself: the problems that `located`
/// wrote against the scene's objects and textures become the file's own, at their glTF
/// pointers.
pub fn relocate(f: Failure, file: &str) -> Failure {
    let Failure::BadInput { file: name, problems } = f else { return f };
    let prefix = format!("{file}: ");
    let mut out = Vec::new();
    for p in problems {
        if p.message.starts_with(&prefix) {
            for part in p.message.split(&format!("; {prefix}")) {
                let part = part.strip_prefix(&prefix).unwrap_or(part);
                match part.split_once(": ").filter(|(ptr, _)| ptr.starts_with('/')) {
                    Some((ptr, msg)) => out.push(Problem::new(ptr, msg)),
                    None => out.push(Problem::new("", part)),
                }
            }
        } else if let Some(image) = p.pointer.strip_prefix("/textures/image").and_then(|r| r.strip_suffix("/file")) {
            // An image file beside the glTF, which the scene reads as a texture file.
            out.push(Problem::new(format!("/images/{image}/uri"), p.message));
        } else {
            out.push(p);
        }
    }
    Failure::BadInput { file: name, problems: out }
}

/// A problem of a glTF file as one line: its pointer and message.
pub fn describe(p: &Problem) -> String {
    if p.pointer.is_empty() {
        p.message.clone()
    } else {
        format!("{}: {}", p.pointer, p.message)
    }
}

/// A glTF file as a scene to render (`footprint render MODEL.glb`): the file's problems are
/// reported against the file itself.
pub fn scene_of_file(path: &Path) -> Result<Scene, Failure> {
    let name = path.display().to_string();
    let base_dir = path.parent().map(Path::to_owned).unwrap_or_default();
    let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
    import(&base_dir, &file, "").map(|i| i.scene).map_err(|problems| Failure::BadInput { file: name, problems })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roughness_maps_to_a_falling_phong_exponent() {
        // GGX α = r²: Blinn exponent 2/α² − 2, Phong a quarter of it.
        assert_eq!(shininess_of_roughness(0.5), (2.0 / 0.0625 - 2.0) / 4.0);
        assert_eq!(shininess_of_roughness(1.0), 1.0);
        assert_eq!(shininess_of_roughness(0.0), 2048.0);
        let s: Vec<f32> = (0..=10).map(|k| shininess_of_roughness(k as f32 / 10.0)).collect();
        assert!(s.windows(2).all(|w| w[0] >= w[1]), "{s:?}");
    }

    fn material(json: serde_json::Value) -> Material {
        let doc = serde_json::json!({"asset": {"version": "2.0"}, "materials": [json]});
        let root = ::gltf::json::Root::from_slice(doc.to_string().as_bytes()).unwrap();
        let document = ::gltf::Document::from_json(root).unwrap();
        let m = document.materials().next().unwrap();
        material_of(&m, None, false)
    }

    #[test]
    fn metallic_roughness_is_diffuse_and_specular() {
        let dielectric = material(
            serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5}}),
        );
        assert_eq!(dielectric.shading, Shading::Phong);
        assert_eq!(dielectric.diffuse, [0.5, 0.25, 1.0]);
        assert_eq!(dielectric.ambient, dielectric.diffuse);
        assert_eq!(dielectric.specular, [0.04; 3]);
        assert_eq!(dielectric.shininess, shininess_of_roughness(0.5));
        let metal = material(serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0]}}));
        // glTF's defaults: metallic 1, roughness 1.
        assert_eq!(metal.diffuse, [0.0; 3]);
        assert_eq!(metal.specular, [0.5, 0.25, 1.0]);
        let unlit = material(serde_json::json!({"extensions": {"KHR_materials_unlit": {}}}));
        assert_eq!(unlit.shading, Shading::Unlit);
    }

    fn texture_use(texture: &str, uv_set: u32) -> TextureUse {
        let mut tu: TextureUse = serde_json::from_value(serde_json::json!({"texture": texture, "sampler": "s"})).unwrap();
        tu.uv_set = uv_set;
        tu
    }

    #[test]
    fn an_occlusion_map_packed_into_the_metallic_roughness_image_shares_its_slot() {
        let stages = |occlusion_uv_set: u32| {
            let mut m = material(serde_json::json!({}));
            m.base_color_texture = Some(texture_use("base", 0));
            let maps = SurfaceMaps {
                metallic_roughness: Some((texture_use("orm", 0), (0.5, 0.25))),
                occlusion: Some((texture_use("orm", occlusion_uv_set), 0.75)),
                emissive: None,
                emissive_factor: [0.0; 3],
            };
            stages_of(&mut m, maps);
            m
        };
        let packed = stages(0);
        let names: Vec<&str> = packed.textures.iter().map(|t| t.texture.as_str()).collect();
        assert_eq!(names, ["base", "orm"]);
        assert_eq!(packed.metallic_roughness, Some(MetallicRoughnessMap { slot: 1, metallic: 0.5, roughness: 0.25 }));
        assert_eq!(packed.occlusion, Some(OcclusionMap { slot: 1, strength: 0.75 }));
        assert!(packed.base_color_texture.is_none());
        // the base colour texture modulates the lit ambient + diffuse, the specular is added
        assert_eq!(packed.stages.len(), 1);
        assert_eq!(packed.stages[0].args, [Source::Primary, Source::Texture0, Source::Specular]);
        // read on another UV set, the same image takes a slot of its own
        let apart = stages(1);
        assert_eq!(apart.textures.len(), 3);
        assert_eq!(apart.occlusion.map(|o| o.slot), Some(2));
    }

    #[test]
    fn a_metallic_roughness_map_keeps_the_dielectric_colours() {
        let doc = serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0], "metallicFactor": 0.7}});
        let doc = serde_json::json!({"asset": {"version": "2.0"}, "materials": [doc]});
        let root = ::gltf::json::Root::from_slice(doc.to_string().as_bytes()).unwrap();
        let document = ::gltf::Document::from_json(root).unwrap();
        let m = material_of(&document.materials().next().unwrap(), None, true);
        // metallic 0 here; the map's blue × 0.7 moves them per fragment
        assert_eq!((m.diffuse, m.ambient, m.specular), ([0.5, 0.25, 1.0], [0.5, 0.25, 1.0], [0.04; 3]));
        assert_eq!(m.base_color, [0.5, 0.25, 1.0, 1.0]);
    }

    #[test]
    fn alpha_modes() {
        let opaque = material(serde_json::json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 0.3]}}));
        assert_eq!((opaque.base_color[3], opaque.alpha_cutoff, opaque.blend.is_none()), (1.0, None, true));
        let mask = material(serde_json::json!({"alphaMode": "MASK"}));
        assert_eq!(mask.alpha_cutoff, Some(0.5));
        let mask = material(serde_json::json!({"alphaMode": "MASK", "alphaCutoff": 0.25}));
        assert_eq!(mask.alpha_cutoff, Some(0.25));
        let blend = material(serde_json::json!({"alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 0.3]}}));
        assert!(blend.blend.is_some());
        assert_eq!(blend.base_color[3], 0.3);
    }

    #[test]
    fn an_occlusion_textures_transform_and_its_tex_coord_override_are_read() {
        let occlusion = |ext: serde_json::Value| {
            let doc = serde_json::json!({
                "asset": {"version": "2.0"}, "images": [{"uri": "ao.png"}], "textures": [{"source": 0}],
                "materials": [{"occlusionTexture": {"index": 0, "texCoord": 0, "extensions": ext}}],
            });
            let root = ::gltf::json::Root::from_slice(doc.to_string().as_bytes()).unwrap();
            ::gltf::Document::from_json(root).unwrap()
        };
        let doc = occlusion(
            serde_json::json!({"KHR_texture_transform": {"offset": [0.25, 0.5], "rotation": 0.3, "scale": [2.0, 3.0], "texCoord": 1}}),
        );
        let o = doc.materials().next().unwrap().occlusion_texture().unwrap();
        let (t, tex_coord) = occlusion_transform(&o, "/materials/0").unwrap().unwrap();
        assert_eq!((t.offset, t.rotation, t.scale, tex_coord), ([0.25, 0.5], -0.3, [2.0, 3.0], Some(1)));
        assert_eq!(occlusion_tex_coord(&o), 1);
        let plain = occlusion(serde_json::json!({}));
        let o = plain.materials().next().unwrap().occlusion_texture().unwrap();
        assert!(occlusion_transform(&o, "/materials/0").unwrap().is_none());
        assert_eq!(occlusion_tex_coord(&o), 0);
        let bad = occlusion(serde_json::json!({"KHR_texture_transform": {"scale": "wide"}}));
        let o = bad.materials().next().unwrap().occlusion_texture().unwrap();
        let p = occlusion_transform(&o, "/materials/0").unwrap_err();
        assert_eq!(p.pointer, "/materials/0/occlusionTexture/extensions/KHR_texture_transform");
    }

    #[test]
    fn texture_transform_rotation_is_negated_into_footprints() {
        // glTF: u' = cos r·u + sin r·v; footprint's rows with the negated angle give the same.
        let t = UvTransform { offset: [0.0, 0.0], rotation: -0.3, scale: [1.0, 1.0] };
        let r = t.rows();
        assert!((r[0][1] - 0.3f32.sin()).abs() < 1e-7 && (r[1][0] + 0.3f32.sin()).abs() < 1e-7);
    }
}
