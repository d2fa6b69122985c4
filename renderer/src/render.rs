//! The CPU side of a frame: load what the scene names (`prepare`), derive what the frame
//! needs (`Plan`), and the uniform blocks the shaders read. `engine` does the GPU side.

use crate::error::{pointer_token, Failure, Problem};
use crate::load::object_matrix;
use crate::mesh::{self, MeshData};
use crate::scene::*;
use crate::texture::{self, Rgba8};
use glam::{Mat4, Vec3};
use serde_json::json;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// A texture's texels, shared with the image cache, and the key that names their source
/// (the file and its modification time and size, or the procedural's parameters).
#[derive(Clone)]
pub struct PreparedTexture {
    pub image: Arc<Rgba8>,
    pub srgb: bool,
    pub key: String,
}

/// A scene with every file it names loaded and every mesh built: all the CPU work and every
/// input error, before a device is touched. `footprint validate` stops here.
pub struct Prepared {
    pub scene: Scene,
    /// The textures the frame uses (others are checked but not kept).
    pub textures: BTreeMap<String, PreparedTexture>,
    /// The objects grouped into instanced draws, in the order of their first object.
    pub batches: Vec<Batch>,
    /// The GPU memory the frame is estimated to need (at most `limits::MAX_GPU_BYTES`).
    pub estimated_gpu_bytes: u64,
    /// The stats of the bake the frame draws with, once `draw_with_bake` has run.
    pub bake: Option<serde_json::Value>,
}

/// Objects that share a mesh and a material: one mesh (expanded for flat shading where the
/// material asks) drawn once per object as instances.
pub struct Batch {
    pub mesh: MeshData,
    pub material: String,
    /// Indices into `scene.objects`.
    pub objects: Vec<usize>,
    /// The billboard of the impostor of this (one) object: a unit quad whose instance
    /// matrix the frame graph makes from the camera.
    pub billboard: bool,
    /// Per vertex, the bake atlas coordinates (UV set 1) and the vertex's ambient occlusion:
    /// only for one object whose material reads the bake (`draw_with_bake`), its mesh
    /// unwelded into one vertex per triangle corner (a vertex shared by two charts has two
    /// atlas positions).
    pub bake_attributes: Option<Vec<[f32; 3]>>,
}

/// Decoded images and generated procedurals by source key, so that a long-lived process
/// decodes a file only once while it is unchanged on disk.
#[derive(Default)]
pub struct ImageCache {
    images: HashMap<String, Arc<Rgba8>>,
}

impl ImageCache {
    fn get_or(&mut self, key: &str, make: impl FnOnce() -> Result<Rgba8, String>) -> Result<Arc<Rgba8>, String> {
        if let Some(img) = self.images.get(key) {
            return Ok(img.clone());
        }
        let img = Arc::new(make()?);
        // A service sees many scenes: keep at most ~1 GiB of decoded texels.
        let bytes: usize = self.images.values().map(|i| i.texels.len()).sum();
        if bytes + img.texels.len() > 1 << 30 {
            self.images.clear();
        }
        self.images.insert(key.to_owned(), img.clone());
        Ok(img)
    }
}

fn load_file_texture(path: &Path, cache: &mut ImageCache) -> Result<(Arc<Rgba8>, String), String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let modified = meta.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map_or(0, |d| d.as_nanos());
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_owned());
    let key = format!("file:{}@{modified}:{}", canonical.display(), meta.len());
    // A regular file of at most MAX_ASSET_FILE_BYTES, decoded within the scene limits.
    let image = cache.get_or(&key, || texture::load_file(path))?;
    Ok((image, key))
}

/// The side of a cube texture's faces (all six square and of one size).
fn cube_face_size(c: &CubeTexture, base_dir: &Path) -> Result<u32, (String, String)> {
    match c {
        CubeTexture::DirectionGradient { size } => Ok(*size),
        CubeTexture::Faces(files) => {
            let mut side = None;
            for (i, f) in files.iter().enumerate() {
                let at = format!("/faces/{i}");
                let (w, h) = texture::file_dimensions(&base_dir.join(f)).map_err(|e| (at.clone(), e))?;
                if w != h || side.is_some_and(|s| s != w) {
                    return Err((at, format!("{w}×{h}: the faces of a cube must be squares of one size")));
                }
                side = Some(w);
            }
            Ok(side.unwrap_or(1))
        }
    }
}

/// A cube texture's faces, stacked top to bottom (+x, −x, +y, −y, +z, −z).
fn load_cube(c: &CubeTexture, base_dir: &Path, cache: &mut ImageCache) -> Result<(Arc<Rgba8>, String), (String, String)> {
    match c {
        CubeTexture::DirectionGradient { size } => {
            let key = format!("cube:direction_gradient:{size}");
            let img = cache.get_or(&key, || Ok(crate::projection::direction_gradient_cube(*size))).map_err(|e| (String::new(), e))?;
            Ok((img, key))
        }
        CubeTexture::Faces(files) => {
            let mut keys = Vec::new();
            let mut stacked: Option<Rgba8> = None;
            for (i, f) in files.iter().enumerate() {
                let (img, key) = load_file_texture(&base_dir.join(f), cache).map_err(|e| (format!("/faces/{i}"), e))?;
                keys.push(key);
                match &mut stacked {
                    None => stacked = Some(Rgba8 { width: img.width, height: img.height * 6, texels: { let mut t = img.texels.clone(); t.reserve(img.texels.len() * 5); t } }),
                    Some(s) => s.texels.extend_from_slice(&img.texels),
                }
            }
            Ok((Arc::new(stacked.expect("six faces")), format!("cube:{}", keys.join("|"))))
        }
    }
}

/// BC1 on the GPU needs whole blocks at level 0 (`bc1::gpu_size_problem`).
fn compression_problem(t: &Texture, at: &str, w: u32, h: u32) -> Option<Problem> {
    let msg = (t.compression == Compression::Bc1).then(|| crate::bc1::gpu_size_problem(w, h)).flatten()?;
    Some(Problem::new(format!("{at}/compression"), msg))
}

pub fn prepare(file: &str, scene: Scene, base_dir: &Path, cache: &mut ImageCache) -> Result<Prepared, Failure> {
    let mut problems = Vec::new();
    let plan = Plan::of(&scene);
    // Sizes first — procedurals from the scene, files from their headers — so that the GPU
    // memory budget is checked before anything big is decoded, generated or built.
    let mut dims = BTreeMap::new();
    for (name, t) in &scene.textures {
        if let Some(f) = &t.file {
            match texture::file_dimensions(&base_dir.join(f)) {
                Ok(d) => drop(dims.insert(name.clone(), d)),
                Err(e) => problems.push(Problem::new(format!("/textures/{}/file", pointer_token(name)), e)),
            }
        } else if let Some(c) = &t.cube {
            // A cube texture is its six faces stacked top to bottom.
            match cube_face_size(c, base_dir) {
                Ok(n) => drop(dims.insert(name.clone(), (n, 6 * n))),
                Err((at, e)) => problems.push(Problem::new(format!("/textures/{}/cube{at}", pointer_token(name)), e)),
            }
        } else if let Some(p) = &t.procedural {
            dims.insert(name.clone(), (p.size()[0], p.size()[1]));
        } else if let (Some(_), Some(b)) = (&t.baked, &scene.bake) {
            dims.insert(name.clone(), (b.size, b.size));
        }
    }
    for (name, t) in &scene.textures {
        if let Some(&(w, h)) = dims.get(name) {
            problems.extend(compression_problem(t, &format!("/textures/{}", pointer_token(name)), w, h));
        }
    }
    // Projector textures are the layers of one array texture.
    let projector_dims: BTreeSet<(u32, u32)> = scene.projectors.iter().filter_map(|p| dims.get(&p.texture).copied()).collect();
    if projector_dims.len() > 1 {
        problems.push(Problem::new("/projectors", format!("the projectors' textures have sizes {projector_dims:?}; they must have one (layers of one array texture)")));
    }
    let mut budget = crate::limits::Budget::of_scene(&scene, &dims, &plan.textures);
    if let Err(p) = budget.check() {
        problems.push(p);
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    let mut textures = BTreeMap::new();
    for (name, t) in &scene.textures {
        if !dims.contains_key(name) {
            continue; // reported above, or by load::check
        }
        let used = plan.textures.contains_key(name) || plan.cube_faces.contains(name) || plan.projector_textures.contains(name);
        let at = format!("/textures/{}", pointer_token(name));
        if let Some(c) = &t.cube {
            if used {
                match load_cube(c, base_dir, cache) {
                    Ok((image, key)) => drop(textures.insert(name.clone(), PreparedTexture { image, srgb: t.srgb.unwrap_or(matches!(c, CubeTexture::Faces(_))), key })),
                    Err((sub, e)) => problems.push(Problem::new(format!("{at}/cube{sub}"), e)),
                }
            }
        } else if let Some(f) = &t.file {
            // Every file is checked, even one no object uses: a typo should not hide.
            match load_file_texture(&base_dir.join(f), cache) {
                Ok((image, key)) if used => {
                    textures.insert(name.clone(), PreparedTexture { image, srgb: t.srgb.unwrap_or(true), key });
                }
                Ok(_) => {}
                Err(e) => problems.push(Problem::new(format!("{at}/file"), e)),
            }
        } else if let Some(p) = &t.procedural {
            // Unused procedurals are not generated: model no more than the scene needs.
            if used {
                let srgb = t.srgb.unwrap_or(false);
                let key = format!("procedural:{}:srgb={srgb}", serde_json::to_string(p).expect("serialisable"));
                let image = cache.get_or(&key, || Ok(texture::procedural(p, srgb))).map_err(Failure::Device)?;
                textures.insert(name.clone(), PreparedTexture { image, srgb, key });
            }
        }
    }
    // Objects with the same mesh and material become one instanced draw, with the mesh
    // built once.
    let mut batches: Vec<Batch> = Vec::new();
    let mut batch_of: HashMap<(String, &str), usize> = HashMap::new();
    for (i, o) in scene.objects.iter().enumerate() {
        // An impostor's object is drawn on its own (into its texture), never instanced.
        let mesh_key = serde_json::to_string(&o.mesh).expect("serialisable") + if o.impostor.is_some() { "#impostor" } else { "" };
        let key = (mesh_key, o.material.as_str());
        if let Some(&b) = batch_of.get(&key) {
            batches[b].objects.push(i);
            continue;
        }
        match mesh::build(&o.mesh, base_dir) {
            Ok(m) => {
                if crate::limits::mesh_counts(&o.mesh).is_none() {
                    // An OBJ file: its size is known now.
                    budget.add_mesh(&scene, i, m.vertices.len() as u64, m.indices.len() as u64);
                    if let Err(p) = budget.check_last() {
                        problems.push(p);
                        return Err(Failure::BadInput { file: file.to_owned(), problems });
                    }
                }
                let flat = scene.materials.get(&o.material).is_some_and(|m| m.shading == Shading::Flat);
                batch_of.insert(key, batches.len());
                batches.push(Batch { mesh: if flat { m.flat() } else { m }, material: o.material.clone(), objects: vec![i], billboard: false, bake_attributes: None });
                if o.impostor.is_some() {
                    let quad = Mesh::Quad { corners: [[-1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0]], uvs: [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]] };
                    let mesh = mesh::build(&quad, base_dir).map_err(Failure::Device)?;
                    batches.push(Batch { mesh, material: o.material.clone(), objects: vec![i], billboard: true, bake_attributes: None });
                }
            }
            Err(e) => problems.push(Problem::new(format!("/objects/{i}/mesh/{}/file", o.mesh.kind()), e)),
        }
    }
    if problems.is_empty() {
        Ok(Prepared { scene, textures, batches, estimated_gpu_bytes: budget.total(), bake: None })
    } else {
        Err(Failure::BadInput { file: file.to_owned(), problems })
    }
}

/// Whether a material draws with the scene's bake: a texture slot reads the atlas (UV set 1)
/// or a stage reads the per-vertex ambient occlusion.
pub fn reads_bake(m: &Material) -> bool {
    m.textures.iter().any(|t| t.uv_set == 1) || m.stages.iter().any(|s| s.args.contains(&Source::VertexOcclusion))
}

/// Whether the frame needs the scene baked first: an object's material reads the bake, or a
/// texture the frame uses is a baked map.
pub fn needs_bake(p: &Prepared) -> bool {
    let plan = Plan::of(&p.scene);
    p.bake.is_none()
        && (plan.materials.iter().any(|m| p.scene.materials.get(m).is_some_and(reads_bake))
            || p.scene.textures.iter().any(|(name, t)| t.baked.is_some() && (plan.textures.contains_key(name) || plan.cube_faces.contains(name) || plan.projector_textures.contains(name))))
}

/// Bakes the scene (`bake::bake`) and hands the frame what it draws with: each baked texture
/// as an sRGB-encoded 8-bit image, and every object whose material reads the bake as a batch
/// of its own with its mesh unwelded per triangle corner, carrying the atlas coordinates
/// (`layout.corner_uvs`) and the per-vertex occlusion. Other batches keep their meshes (and
/// their bytes): only pipelines that read the bake get the second vertex buffer.
pub fn draw_with_bake(name: &str, p: &mut Prepared) -> Result<(), Failure> {
    let baked = crate::bake::bake(p, &|_, _| {}).map_err(|(at, e)| Failure::bad(name, at, e))?;
    for (tex, t) in &p.scene.textures {
        let Some(map) = t.baked else { continue };
        let Some(texels) = (match map {
            BakedMap::LightMap => baked.light_map.as_ref(),
            BakedMap::AmbientOcclusion => baked.ambient_occlusion.as_ref(),
        }) else {
            continue;
        };
        let size = baked.layout.size;
        // Opaque everywhere: coverage is the bake's business (bake.json), not the drawing's.
        let flat: Vec<f32> = texels.iter().flat_map(|t| [t[0], t[1], t[2], 1.0]).map(|v| half::f16::from_f32(v).to_f32()).collect();
        let image = Rgba8 { width: size, height: size, texels: crate::output::encode_srgb8(&flat) };
        let hash = image.texels.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
        let key = format!("baked:{}:{size}:{hash:016x}", serde_name(&map));
        p.textures.insert(tex.clone(), PreparedTexture { image: Arc::new(image), srgb: true, key });
    }
    let scene = &p.scene;
    let before: u64 = p.batches.iter().map(|b| b.mesh.vertices.len() as u64).sum();
    let mut batches = Vec::with_capacity(p.batches.len());
    for b in std::mem::take(&mut p.batches) {
        if b.billboard || !scene.materials.get(&b.material).is_some_and(reads_bake) {
            batches.push(b);
            continue;
        }
        for &object in &b.objects {
            let uvs = &baked.layout.corner_uvs[object];
            let occlusion = baked.vertex_occlusion.as_ref().map(|v| &v[object]);
            let mesh = MeshData { vertices: b.mesh.indices.iter().map(|&i| b.mesh.vertices[i as usize]).collect(), indices: (0..b.mesh.indices.len() as u32).collect() };
            let attributes = b.mesh.indices.iter().zip(uvs).map(|(&i, uv)| [uv[0], uv[1], occlusion.map_or(1.0, |o| o[i as usize])]).collect();
            batches.push(Batch { mesh, material: b.material.clone(), objects: vec![object], billboard: false, bake_attributes: Some(attributes) });
        }
    }
    // The unwelded meshes and their bake attributes join the GPU memory estimate.
    let after: u64 = batches.iter().map(|b| b.mesh.vertices.len() as u64).sum();
    let vertex = std::mem::size_of::<crate::mesh::Vertex>() as u64;
    let attributes: u64 = batches.iter().filter_map(|b| b.bake_attributes.as_ref()).map(|a| a.len() as u64 * 12).sum();
    p.estimated_gpu_bytes += after.saturating_sub(before) * vertex + attributes;
    if p.estimated_gpu_bytes > crate::limits::MAX_GPU_BYTES {
        let limit = crate::limits::MAX_GPU_BYTES;
        return Err(Failure::bad(name, "/objects", format!("drawing with the bake (meshes unwelded per triangle corner) needs about {} bytes of GPU memory; at most {limit}", p.estimated_gpu_bytes)));
    }
    p.batches = batches;
    p.bake = Some(baked.stats);
    Ok(())
}

/// The pipeline variant: shading model, whether a texture is read, and how: the filtering
/// method, whether the hardware path needs a LOD bias, and the shader methods' magnification
/// kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ShaderKey {
    pub shading: u8,
    pub textured: bool,
    pub lod_bias: bool,
    pub method: SamplerMethod,
    pub reconstruction: Reconstruction,
    /// The material has an `alpha_cutoff`.
    pub alpha_test: bool,
    /// Combiner stages over the texture slots (`fs_stages`).
    pub stages: bool,
    /// Combiner stages that read the bake: a second vertex buffer with the atlas coordinates
    /// and the per-vertex occlusion (`wgsl/bake.wgsl`).
    pub baked: bool,
    /// A mirror that reads its reflection from a texture (`fs_mirror`).
    pub mirror: bool,
    /// A shiny surface reading an environment cube map (`fs_environment`).
    pub environment: bool,
    /// texgen.wgsl: generated coordinates, a texture matrix, animation or affine interpolation:
    /// 0 none, 1 a per-vertex source, 2 a per-fragment source (texgen_fragment.wgsl too), 3
    /// combiner-stage slots (texgen_fragment.wgsl, a texgen uniform per slot).
    pub texgen: u8,
    /// The texture is a cube texture (texgen.wgsl's `fs_cube`).
    pub cube: bool,
    /// shadow.wgsl (the scene has shadow maps: 1) and projectors.wgsl (it has projectors: 2),
    /// for every pipeline of the frame.
    pub projection: u8,
    /// `output.view: texcoords`: the fragment writes its texture coordinates (`fs_texcoords`).
    pub texcoords: bool,
}

impl ShaderKey {
    pub fn of(scene: &Scene, m: &Material) -> ShaderKey {
        let shading = match m.shading {
            Shading::Unlit => 0,
            Shading::Flat => 1,
            Shading::Gouraud => 2,
            Shading::Phong => 3,
        };
        let sampler = m.base_color_texture.as_ref().and_then(|t| scene.samplers.get(&t.sampler));
        let method = sampler.map_or(SamplerMethod::Hardware, |s| s.method);
        let own_pipeline = !m.stages.is_empty() || m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture) || m.environment.is_some();
        ShaderKey {
            shading,
            textured: m.base_color_texture.is_some(),
            // Shader methods apply the bias themselves.
            lod_bias: method == SamplerMethod::Hardware && sampler.is_some_and(|s| s.lod_bias != 0.0),
            method,
            reconstruction: if method == SamplerMethod::Hardware { Reconstruction::Bilinear } else { sampler.map_or(Reconstruction::Bilinear, |s| s.reconstruction) },
            alpha_test: m.alpha_cutoff.is_some(),
            stages: !m.stages.is_empty(),
            baked: !m.stages.is_empty() && reads_bake(m),
            mirror: m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture),
            environment: m.environment.is_some(),
            // Render-to-texture mirrors and environment maps have their own entry points and
            // layouts: no generated coordinates, projectors or shadows there. Combiner stages
            // generate each slot's coordinates per fragment (3) and take projectors and shadows.
            texgen: if !m.stages.is_empty() {
                if m.textures.iter().any(crate::projection::uses_texgen) { 3 } else { 0 }
            } else if own_pipeline {
                0
            } else {
                m.base_color_texture.as_ref().map_or(0, |t| crate::projection::texgen_kind(scene, t))
            },
            cube: !own_pipeline && m.base_color_texture.as_ref().is_some_and(|t| crate::projection::is_cube(scene, &t.texture)),
            projection: if own_pipeline && m.stages.is_empty() { 0 } else if !scene.projectors.is_empty() { 2 } else { crate::projection::uses_projection(scene) as u8 },
            texcoords: scene.output.view == OutputView::Texcoords,
        }
    }

    /// A readable name built from the scene format's own names (e.g. `phong+texture+ewa`).
    pub fn name(&self) -> String {
        let mut s = ["unlit", "flat", "gouraud", "phong"][self.shading as usize].to_owned();
        if self.textured {
            s.push_str("+texture");
            if self.method != SamplerMethod::Hardware {
                s.push('+');
                s.push_str(&serde_name(&self.method));
            }
            if self.reconstruction != Reconstruction::Bilinear {
                s.push('+');
                s.push_str(&serde_name(&self.reconstruction));
            }
        }
        if self.lod_bias {
            s.push_str("+lod_bias");
        }
        if self.alpha_test {
            s.push_str("+alpha_test");
        }
        if self.stages {
            s.push_str("+stages");
        }
        if self.baked {
            s.push_str("+baked");
        }
        if self.mirror {
            s.push_str("+mirror");
        }
        if self.environment {
            s.push_str("+environment");
        }
        for (on, part) in [(self.texgen == 1, "+texgen"), (self.texgen == 2, "+texgen_fragment"), (self.texgen == 3, "+texgen_slots"), (self.cube, "+cube"), (self.projection == 1, "+shadows"), (self.projection == 2, "+projection"), (self.texcoords, "+texcoords")] {
            if on {
                s.push_str(part);
            }
        }
        s
    }
}

/// The snake_case name serde gives a unit enum variant (the scene format's own word).
pub fn serde_name(v: &impl serde::Serialize) -> String {
    serde_json::to_value(v).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

/// What a texture needs besides level 0, from the samplers that read it.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct TextureNeeds {
    pub mips: bool,
    pub ripmap: bool,
    pub summed_area: bool,
}

/// What a frame needs, derived from the scene: only the materials objects use, only their
/// textures and samplers, mips (or a RIP map) only where a sampler reads them, one pipeline
/// per variant.
pub struct Plan {
    pub materials: BTreeSet<String>,
    pub textures: BTreeMap<String, TextureNeeds>,
    pub samplers: BTreeSet<String>,
    pub variants: BTreeSet<ShaderKey>,
    /// Textures read only as the faces of a static environment cube map (decoded, but not
    /// uploaded as 2D textures).
    pub cube_faces: BTreeSet<String>,
    /// Textures the projectors project (uploaded as layers of one array texture).
    pub projector_textures: BTreeSet<String>,
}

impl Plan {
    pub fn of(scene: &Scene) -> Plan {
        let materials: BTreeSet<String> = scene.objects.iter().map(|o| o.material.clone()).collect();
        let mut textures = BTreeMap::new();
        let mut samplers = BTreeSet::new();
        let mut variants = BTreeSet::new();
        for name in &materials {
            let Some(m) = scene.materials.get(name) else { continue };
            variants.insert(ShaderKey::of(scene, m));
            for tu in m.base_color_texture.iter().chain(&m.textures) {
                let needs: &mut TextureNeeds = textures.entry(tu.texture.clone()).or_default();
                if let Some(s) = scene.samplers.get(&tu.sampler) {
                    needs.mips |= s.reads_mips();
                    needs.ripmap |= s.method == SamplerMethod::Ripmap;
                    needs.summed_area |= s.method == SamplerMethod::SummedArea;
                }
                samplers.insert(tu.sampler.clone());
            }
        }
        let cube_faces = materials
            .iter()
            .filter_map(|n| scene.materials.get(n)?.environment.as_ref())
            .filter_map(|e| match &e.source {
                EnvironmentSource::Static { faces } => Some(faces.clone()),
                EnvironmentSource::Dynamic { .. } => None,
            })
            .flatten()
            .filter(|f| !textures.contains_key(f))
            .collect();
        let projector_textures = scene.projectors.iter().map(|p| p.texture.clone()).collect();
        Plan { materials, textures, samplers, variants, cube_faces, projector_textures }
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

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct LightUniform {
    position: [f32; 4],
    color: [f32; 4],
    attenuation: [f32; 4],
    spot: [f32; 4],
    spot_exponent: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct FrameUniform {
    pub view_proj: [[f32; 4]; 4],
    pub eye: [f32; 4],
    ambient_light: [f32; 4],
    light_count: [u32; 4],
    lights: [LightUniform; crate::limits::MAX_LIGHTS],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MaterialUniform {
    base_color: [f32; 4],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    uv_row0: [f32; 4],
    uv_row1: [f32; 4],
    lod: [f32; 4],
    sampling: [u32; 4],
    border: [f32; 4],
}

/// A material's texture slots and combiner stages (`Stages` in wgsl/multipass.wgsl).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StageUniform {
    uv: [[f32; 4]; 2 * crate::limits::MAX_TEXTURE_SLOTS],
    ops: [[u32; 4]; crate::limits::MAX_STAGES],
    constants: [[f32; 4]; crate::limits::MAX_STAGES],
    count: [u32; 4],
}

pub(crate) fn stage_uniform(m: &Material) -> StageUniform {
    let mut u = StageUniform::zeroed();
    for (i, tu) in m.textures.iter().enumerate() {
        let [r0, r1] = tu.transform.rows();
        // w: the slot's UV set (1: the bake atlas).
        u.uv[2 * i] = [r0[0], r0[1], r0[2], tu.uv_set as f32];
        u.uv[2 * i + 1] = [r1[0], r1[1], r1[2], 0.0];
    }
    for (i, st) in m.stages.iter().enumerate() {
        let arg = |j: usize| st.args.get(j).map_or(0, |a| code_of::<Source>(&serde_name(a)));
        u.ops[i] = [code_of::<Combiner>(&serde_name(&st.combine)), arg(0), arg(1), arg(2)];
        u.constants[i] = st.constant;
    }
    u.count = [m.stages.len() as u32, m.textures.len() as u32, 0, 0];
    u
}

/// Per object: read by the vertex shader from a storage buffer at its instance index.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct InstanceData {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 4],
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

pub(crate) fn frame_uniform(scene: &Scene) -> FrameUniform {
    let (view, proj) = camera_matrices(&scene.camera, scene.output.width as f32 / scene.output.height as f32);
    let mut lights = [LightUniform::zeroed(); crate::limits::MAX_LIGHTS];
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
        eye: [scene.camera.eye[0], scene.camera.eye[1], scene.camera.eye[2], 1.0],
        ambient_light: [scene.ambient_light[0], scene.ambient_light[1], scene.ambient_light[2], 0.0],
        light_count: [scene.lights.len() as u32, 0, 0, 0],
        lights,
    }
}

use bytemuck::Zeroable;

impl InstanceData {
    pub(crate) fn of_matrix(model: Mat4) -> InstanceData {
        InstanceData { model: model.to_cols_array_2d(), normal_matrix: model.inverse().transpose().to_cols_array_2d() }
    }
}

pub(crate) fn instance_data(o: &Object) -> InstanceData {
    let model = object_matrix(&o.transform).unwrap_or(Mat4::IDENTITY);
    InstanceData { model: model.to_cols_array_2d(), normal_matrix: model.inverse().transpose().to_cols_array_2d() }
}

pub(crate) fn material_uniform(m: &Material, sampler: Option<&Sampler>) -> MaterialUniform {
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
        sampling: sampler.map_or([0; 4], |s| [address_code(s.address_mode_u), address_code(s.address_mode_v), s.reference_samples, 0]),
        border: match sampler.map(|s| s.border_color) {
            Some(BorderColor::OpaqueBlack) => [0.0, 0.0, 0.0, 1.0],
            Some(BorderColor::OpaqueWhite) => [1.0; 4],
            _ => [0.0; 4],
        },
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

