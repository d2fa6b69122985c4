//! Load what a checked scene names — images (through a cache that outlives one request),
//! procedural textures, meshes grouped into batches — and estimate its GPU memory: a
//! `Prepared` frame, ready for the engine.

use crate::bc1::dds::Bc1Dds;
use crate::image::format::{LinearImage, TexelFormat};
use crate::image::{self, Rgba8};
use crate::mesh::{self, MeshData};
use crate::plan::Plan;
use crate::texture_file::{self, FileImage, FileTexels};
use footprint_scene::error::{pointer_token, Failure, Problem};
use footprint_scene::gltf_file::{self, data::GltfData};
use footprint_scene::uses::reads_bake;
use footprint_scene::*;

use serde_json::json;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// A texture's texels, shared with the image cache, and the key that names their source
/// (the file and its modification time and size, or the procedural's parameters).
#[derive(Clone)]
pub struct PreparedTexture {
    /// The 8-bit texels: what is uploaded, unless `stored` holds more.
    pub image: Arc<Rgba8>,
    /// What is uploaded instead of `image` when the source holds more than 8-bit RGBA (then
    /// `image` is their nearest 8-bit texels, or the decoded blocks, for the bake's albedo and
    /// the methods built on 8-bit texels).
    pub stored: Option<StoredTexels>,
    pub srgb: bool,
    pub key: String,
    /// A volume's depth D (its slices are stacked in `image`, W × H·D); 1 for every other kind.
    pub depth: u32,
}

/// Texels beyond 8-bit RGBA, uploaded as they are.
#[derive(Clone)]
pub enum StoredTexels {
    /// 16-bit or float texels in linear light (`Rgba16Unorm`, `Rgba32Float`).
    Linear(Arc<LinearImage>),
    /// BC1 blocks read from a DDS file, every level it has.
    Bc1(Arc<Bc1Dds>),
}

impl PreparedTexture {
    /// The GPU format of the texels before any device fallback.
    pub fn format(&self) -> TexelFormat {
        match &self.stored {
            None if self.srgb => TexelFormat::Rgba8UnormSrgb,
            None => TexelFormat::Rgba8Unorm,
            Some(StoredTexels::Linear(l)) => l.format,
            Some(StoredTexels::Bc1(_)) => FileTexels::Bc1.format(self.srgb),
        }
    }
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
    /// Per vertex, the coordinates of UV set 1 and the vertex's ambient occlusion: the bake
    /// atlas's, only for one object whose material reads the bake (`draw_with_bake`), its mesh
    /// unwelded into one vertex per triangle corner (a vertex shared by two charts has two
    /// atlas positions); or a glTF mesh's `second_uv_set`, with occlusion 1.
    pub bake_attributes: Option<Vec<[f32; 3]>>,
}

/// Decoded images and generated procedurals by source key, so that a long-lived process
/// decodes a file only once while it is unchanged on disk.
#[derive(Default)]
pub struct ImageCache {
    images: HashMap<String, (Arc<Rgba8>, Option<StoredTexels>)>,
}

impl ImageCache {
    fn get_or(&mut self, key: &str, make: impl FnOnce() -> Result<Rgba8, String>) -> Result<Arc<Rgba8>, String> {
        self.get_or_stored(key, || make().map(|img| (img, None))).map(|(img, _)| img)
    }

    fn get_or_stored(
        &mut self,
        key: &str,
        make: impl FnOnce() -> Result<(Rgba8, Option<StoredTexels>), String>,
    ) -> Result<(Arc<Rgba8>, Option<StoredTexels>), String> {
        if let Some(entry) = self.images.get(key) {
            return Ok(entry.clone());
        }
        let (img, stored) = make()?;
        let entry = (Arc::new(img), stored);
        // A service sees many scenes: keep at most ~1 GiB of decoded texels.
        let bytes: usize = self.images.values().map(cached_bytes).sum();
        if bytes + cached_bytes(&entry) > 1 << 30 {
            self.images.clear();
        }
        self.images.insert(key.to_owned(), entry.clone());
        Ok(entry)
    }
}

fn cached_bytes((img, stored): &(Arc<Rgba8>, Option<StoredTexels>)) -> usize {
    img.texels.len()
        + match stored {
            None => 0,
            Some(StoredTexels::Linear(l)) => l.px.len() * 16,
            Some(StoredTexels::Bc1(b)) => b.levels.iter().map(Vec::len).sum(),
        }
}

/// A texture's `file`: its 8-bit texels and, for 16-bit, float and DDS files, what is stored
/// instead (`srgb`: how 16-bit values are decoded to linear light).
fn load_texture_file(path: &Path, srgb: bool, cache: &mut ImageCache) -> Result<(Arc<Rgba8>, Option<StoredTexels>, String), String> {
    let key = file_key(path)?;
    // An 8-bit file takes the cache entry (and key) it always had; the others are decoded by
    // their `srgb` flag, so that flag is part of their key.
    let wide_key = format!("{key}:srgb={srgb}");
    if let Some((img, stored)) = cache.images.get(&key).or_else(|| cache.images.get(&wide_key)).cloned() {
        let key = if stored.is_some() { wide_key } else { key };
        return Ok((img, stored, key));
    }
    let bytes = footprint_scene::limits::read_regular_file(path, footprint_scene::limits::MAX_ASSET_FILE_BYTES)?;
    let decoded = texture_file::decode_file(&bytes, srgb).map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
    let (img, stored) = match decoded {
        FileImage::Rgba8(img) => {
            let img = cache.get_or(&key, || Ok(img))?;
            return Ok((img, None, key));
        }
        FileImage::Linear(l) => (image::format::to_rgba8(&l, srgb), StoredTexels::Linear(Arc::new(l))),
        FileImage::Bc1(t) => {
            let decoded = crate::bc1::decode_image(t.width, t.height, &t.levels[0]).map_err(|e| format!("{}: {e}", path.display()))?;
            (decoded, StoredTexels::Bc1(Arc::new(t)))
        }
    };
    let (img, stored) = cache.get_or_stored(&wide_key, || Ok((img, Some(stored))))?;
    Ok((img, stored, wide_key))
}

/// A file's cache key: its canonical path, modification time and size (a file is taken to
/// be unchanged while these are).
pub fn file_key(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let modified = meta.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map_or(0, |d| d.as_nanos());
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_owned());
    Ok(format!("file:{}@{modified}:{}", canonical.display(), meta.len()))
}

fn load_file_texture(path: &Path, cache: &mut ImageCache) -> Result<(Arc<Rgba8>, String), String> {
    let key = file_key(path)?;
    // A regular file of at most MAX_ASSET_FILE_BYTES, decoded within the scene limits.
    let image = cache.get_or(&key, || image::load_file(path))?;
    Ok((image, key))
}

/// An image inside a glTF file, decoded (through the cache, keyed by the file's modification
/// time and size and the image's index).
fn load_gltf_image(g: &GltfImage, base_dir: &Path, cache: &mut ImageCache) -> Result<(Arc<Rgba8>, String), String> {
    let path = base_dir.join(&g.file);
    let meta = std::fs::metadata(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let modified = meta.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map_or(0, |d| d.as_nanos());
    let canonical = path.canonicalize().unwrap_or_else(|_| path.clone());
    let key = format!("gltf:{}@{modified}:{}#image{}", canonical.display(), meta.len(), g.image);
    let image = cache.get_or(&key, || {
        let data = GltfData::open(&path).map_err(|ps| gltf_file::located(&g.file, &ps))?;
        let bytes = data.image_bytes(g.image as usize).map_err(|p| gltf_file::located(&g.file, &[p]))?;
        image::decode_image(&bytes)
            .map_err(|e| gltf_file::located(&g.file, &[Problem::new(format!("/images/{}", g.image), format!("cannot decode: {e}"))]))
    })?;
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
                let (w, h) = image::file_dimensions(&base_dir.join(f)).map_err(|e| (at.clone(), e))?;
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
            let img =
                cache.get_or(&key, || Ok(crate::image::procedural::direction_gradient_cube(*size))).map_err(|e| (String::new(), e))?;
            Ok((img, key))
        }
        CubeTexture::Faces(files) => {
            let mut keys = Vec::new();
            let mut stacked: Option<Rgba8> = None;
            for (i, f) in files.iter().enumerate() {
                let (img, key) = load_file_texture(&base_dir.join(f), cache).map_err(|e| (format!("/faces/{i}"), e))?;
                keys.push(key);
                match &mut stacked {
                    None => {
                        stacked = Some(Rgba8 {
                            width: img.width,
                            height: img.height * 6,
                            texels: {
                                let mut t = img.texels.clone();
                                t.reserve(img.texels.len() * 5);
                                t
                            },
                        })
                    }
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

/// Whether a file's texels are sRGB-encoded: the scene's `srgb`, else what a DX10 DDS header
/// declares, else true; float texels are linear light, so `srgb: true` is refused for them.
fn file_srgb(t: &Texture, texels: FileTexels, declared: Option<bool>) -> Result<bool, String> {
    match (texels, t.srgb) {
        (FileTexels::Float, Some(true)) => Err("a Radiance HDR or OpenEXR file holds linear light: its srgb cannot be true".into()),
        (FileTexels::Float, _) => Ok(false),
        (_, Some(srgb)) => Ok(srgb),
        (_, None) => Ok(declared.unwrap_or(true)),
    }
}

/// What a texture beyond 8-bit RGBA (`what` it is, `blocks` for BC1 blocks from a DDS file)
/// cannot be used for: the methods and settings built on 8-bit texels (RIP-map atlases and
/// summed-area tables, BC1 encoding, tinted mip levels, projector layers); a DDS file's sides
/// must be whole blocks (`bc1::gpu_size_problem`). Pointers are to the texture's fields.
pub fn beyond_8_bit_problems(scene: &Scene, plan: &Plan, name: &str, what: &str, blocks: bool, (w, h): (u32, u32)) -> Vec<Problem> {
    let at = format!("/textures/{}", pointer_token(name));
    let Some(t) = scene.textures.get(name) else { return Vec::new() };
    let mut out = Vec::new();
    let needs = plan.textures.get(name);
    if blocks {
        out.extend(crate::bc1::gpu_size_problem(w, h).map(|m| Problem::new(format!("{at}/file"), format!("{what}: {m}"))));
    } else {
        if needs.is_some_and(|n| n.ripmap || n.summed_area) {
            let method = if needs.is_some_and(|n| n.ripmap) { "ripmap" } else { "summed_area" };
            out.push(Problem::new(
                format!("{at}/file"),
                format!("{what} is read by a `{method}` sampler, whose tables are built from 8-bit texels; use an 8-bit file"),
            ));
        }
        if t.compression == Compression::Bc1 {
            out.push(Problem::new(
                format!("{at}/compression"),
                format!("{what}: BC1 encodes 8-bit texels; drop `compression` or use an 8-bit file"),
            ));
        }
        if scene.projectors.iter().any(|p| p.texture == name) {
            out.push(Problem::new(format!("{at}/file"), format!("{what} is a projector's texture; projector layers are 8-bit RGBA")));
        }
    }
    if t.mip_tint {
        out.push(Problem::new(format!("{at}/mip_tint"), format!("{what}: tinted mip levels are made from 8-bit texels")));
    }
    out
}

pub fn prepare(file: &str, scene: Scene, base_dir: &Path, cache: &mut ImageCache) -> Result<Prepared, Failure> {
    let mut problems = Vec::new();
    let plan = Plan::of(&scene);
    // Sizes first — procedurals from the scene, files from their headers — so that the GPU
    // memory budget is checked before anything big is decoded, generated or built.
    let mut dims = BTreeMap::new();
    // The files beyond 8-bit RGBA: their texels and GPU format (the budget counts their bytes).
    let mut file_texels = BTreeMap::new();
    for (name, t) in &scene.textures {
        if let Some(f) = &t.file {
            match texture_file::file_header(&base_dir.join(f)) {
                Ok(h) => {
                    dims.insert(name.clone(), (h.width, h.height));
                    if h.texels != FileTexels::Rgba8 {
                        let at = format!("/textures/{}", pointer_token(name));
                        match file_srgb(t, h.texels, h.declared_srgb) {
                            Ok(srgb) => drop(file_texels.insert(name.clone(), (h.texels, srgb))),
                            Err(e) => problems.push(Problem::new(format!("{at}/srgb"), e)),
                        }
                        let what = match h.texels {
                            FileTexels::Unorm16 => "a 16-bit PNG",
                            FileTexels::Float => "a float (HDR or EXR) file",
                            _ => "a BC1 DDS file",
                        };
                        problems.extend(beyond_8_bit_problems(&scene, &plan, name, what, h.texels == FileTexels::Bc1, (h.width, h.height)));
                    }
                }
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
        } else if t.line.is_some() || t.volume.is_some() {
            // A line is W×1; a volume W×H·D, its slices stacked (the budget counts every texel).
            match crate::image::volume::kind_size(t, base_dir) {
                Ok(d) => drop(dims.insert(name.clone(), d)),
                Err((at, e)) => problems.push(Problem::new(format!("/textures/{}{at}", pointer_token(name)), e)),
            }
        } else if let Some(g) = &t.gltf_image {
            // An embedded image has no header to read apart: it is decoded here (within the
            // decoder's limits), once, through the cache.
            match load_gltf_image(g, base_dir, cache) {
                Ok((img, _)) => drop(dims.insert(name.clone(), (img.width, img.height))),
                Err(e) => problems.push(Problem::new(format!("/textures/{}/gltf_image", pointer_token(name)), e)),
            }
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
        problems.push(Problem::new(
            "/projectors",
            format!("the projectors' textures have sizes {projector_dims:?}; they must have one (layers of one array texture)"),
        ));
    }
    let formats: BTreeMap<String, TexelFormat> = file_texels.iter().map(|(n, &(texels, srgb))| (n.clone(), texels.format(srgb))).collect();
    let mut budget = crate::budget::Budget::of_scene(&scene, &dims, &formats, &plan.textures);
    for (name, needs) in &plan.textures {
        let Some(t) = scene.textures.get(name) else { continue };
        if let (Some(v), true) = (&t.volume, needs.mips && t.mip_generation == MipGeneration::Gpu) {
            // Its size was read without error above (else it has no dims).
            if let (true, Ok(size)) = (dims.contains_key(name), crate::image::volume::volume_size(v, base_dir)) {
                budget.add_volume_mipgen(name, t.mip_kernel, size);
            }
        }
    }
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
                    Ok((image, key)) => drop(textures.insert(
                        name.clone(),
                        PreparedTexture { image, stored: None, srgb: t.srgb.unwrap_or(matches!(c, CubeTexture::Faces(_))), key, depth: 1 },
                    )),
                    Err((sub, e)) => problems.push(Problem::new(format!("{at}/cube{sub}"), e)),
                }
            }
        } else if let Some(f) = &t.file {
            // Every file is checked, even one no object uses: a typo should not hide.
            let srgb = file_texels.get(name).map_or(t.srgb.unwrap_or(true), |&(_, srgb)| srgb);
            match load_texture_file(&base_dir.join(f), srgb, cache) {
                Ok((image, stored, key)) if used => {
                    textures.insert(name.clone(), PreparedTexture { image, stored, srgb, key, depth: 1 });
                }
                Ok(_) => {}
                Err(e) => problems.push(Problem::new(format!("{at}/file"), e)),
            }
        } else if t.line.is_some() || t.volume.is_some() {
            if used {
                match crate::image::volume::load_kind(t, base_dir, &mut |key: &str, make: &dyn Fn() -> Result<Rgba8, String>| {
                    cache.get_or(key, make)
                }) {
                    Ok((image, srgb, key, depth)) => {
                        drop(textures.insert(name.clone(), PreparedTexture { image, stored: None, srgb, key, depth }))
                    }
                    Err((sub, e)) => problems.push(Problem::new(format!("{at}{sub}"), e)),
                }
            }
        } else if let Some(g) = &t.gltf_image {
            if used {
                match load_gltf_image(g, base_dir, cache) {
                    Ok((image, key)) => drop(
                        textures.insert(name.clone(), PreparedTexture { image, stored: None, srgb: t.srgb.unwrap_or(true), key, depth: 1 }),
                    ),
                    Err(e) => problems.push(Problem::new(format!("{at}/gltf_image"), e)),
                }
            }
        } else if let Some(p) = &t.procedural {
            // Unused procedurals are not generated: model no more than the scene needs.
            if used {
                let srgb = t.srgb.unwrap_or(false);
                let key = format!("procedural:{}:srgb={srgb}", serde_json::to_string(p).expect("serialisable"));
                let image = cache.get_or(&key, || Ok(image::procedural::procedural(p, srgb))).map_err(Failure::Device)?;
                textures.insert(name.clone(), PreparedTexture { image, stored: None, srgb, key, depth: 1 });
            }
        }
    }
    // Objects with the same mesh and material become one instanced draw, with the mesh
    // built once.
    let mut batches: Vec<Batch> = Vec::new();
    let mut batch_of: HashMap<(String, &str), usize> = HashMap::new();
    // Each glTF file is read once for all its primitives.
    let mut gltf_files: HashMap<&str, Result<Arc<GltfData>, String>> = HashMap::new();
    for (i, o) in scene.objects.iter().enumerate() {
        // An impostor's object is drawn on its own (into its texture), never instanced.
        let mesh_key = serde_json::to_string(&o.mesh).expect("serialisable") + if o.impostor.is_some() { "#impostor" } else { "" };
        let key = (mesh_key, o.material.as_str());
        if let Some(&b) = batch_of.get(&key) {
            batches[b].objects.push(i);
            continue;
        }
        let built = match &o.mesh {
            Mesh::Gltf { file, mesh, primitive, uv_set, second_uv_set } => gltf_files
                .entry(file.as_str())
                .or_insert_with(|| GltfData::open(&base_dir.join(file)).map(Arc::new).map_err(|ps| gltf_file::located(file, &ps)))
                .clone()
                .and_then(|data| mesh::from_gltf(&data, file, *mesh, *primitive, *uv_set, *second_uv_set)),
            _ => mesh::build(&o.mesh, base_dir).map(|m| (m, None)),
        };
        match built {
            Ok((m, second_uvs)) => {
                if crate::budget::mesh_counts(&o.mesh).is_none() {
                    // An OBJ file: its size is known now.
                    budget.add_mesh(&scene, i, m.vertices.len() as u64, m.indices.len() as u64);
                    if let Err(p) = budget.check_last() {
                        problems.push(p);
                        return Err(Failure::BadInput { file: file.to_owned(), problems });
                    }
                }
                let flat = scene.materials.get(&o.material).is_some_and(|m| m.shading == Shading::Flat);
                // A second UV set reaches the shader as the bake's attributes do (occlusion 1),
                // per vertex of the mesh as drawn (flat shading unwelds it).
                let bake_attributes = second_uvs.map(|uvs| {
                    let corner = |i: u32| [uvs[i as usize][0], uvs[i as usize][1], 1.0];
                    if flat {
                        m.indices.iter().map(|&i| corner(i)).collect::<Vec<_>>()
                    } else {
                        (0..uvs.len() as u32).map(corner).collect()
                    }
                });
                if let Some(a) = &bake_attributes {
                    budget.add(
                        &format!("/objects/{i}/mesh/gltf/second_uv_set"),
                        &format!("the second UV set of object {i}"),
                        a.len() as u64 * 12,
                    );
                }
                batch_of.insert(key, batches.len());
                batches.push(Batch {
                    mesh: if flat { m.flat() } else { m },
                    material: o.material.clone(),
                    objects: vec![i],
                    billboard: false,
                    bake_attributes,
                });
                if o.impostor.is_some() {
                    let quad = Mesh::Quad {
                        corners: [[-1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0]],
                        uvs: [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]],
                    };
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

/// Whether the frame needs the scene baked first: an object's material reads the bake, or a
/// texture the frame uses is a baked map.
pub fn needs_bake(p: &Prepared) -> bool {
    let plan = Plan::of(&p.scene);
    p.bake.is_none()
        // (a batch with its own second UV set, a glTF mesh's, does not need the bake's)
        && (p.batches.iter().any(|b| b.bake_attributes.is_none() && p.scene.materials.get(&b.material).is_some_and(reads_bake))
            || p.scene.textures.iter().any(|(name, t)| {
                t.baked.is_some()
                    && (plan.textures.contains_key(name) || plan.cube_faces.contains(name) || plan.projector_textures.contains(name))
            }))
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
