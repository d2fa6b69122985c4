//! The GPU memory budget, estimated from the scene alone — texture sizes read from file
//! headers, mesh sizes from their parameters (OBJ files from their loaded contents), the
//! targets and buffers a frame needs — so a scene that asks for too much is refused by
//! `footprint validate` as well as by `render`, before a device is touched and before the
//! big allocations (procedural textures, mip chains, meshes) are made. The limit itself is
//! `footprint_scene::limits::MAX_GPU_BYTES`.

use crate::image::format::TexelFormat;
use crate::image::mips::level_size;
use crate::image::volume;
use crate::mesh::Vertex;
use footprint_scene::error::{pointer_token, Problem};
use footprint_scene::limits::*;
use footprint_scene::{EnvironmentSource, Material, Mesh, MirrorMethod, Scene, Shading};
use std::collections::BTreeMap;

/// Bytes of one material uniform slot per draw (the device's dynamic-offset alignment on
/// every Vulkan driver is at most 256).
const MATERIAL_SLOT: u64 = 256;
/// The frame uniform block and the timestamp buffers (16 bytes a frame, twice, for up to 1000
/// frames), rounded up.
const FIXED_BUFFERS: u64 = 64 << 10;

/// Bytes of an RGBA8 texture of `w`×`h`, with its full mip chain when `mips`.
pub fn texture_bytes(w: u32, h: u32, mips: bool) -> u64 {
    let (mut w, mut h) = (w.max(1) as u64, h.max(1) as u64);
    let mut total = w * h * 4;
    while mips && (w > 1 || h > 1) {
        w = (w / 2).max(1);
        h = (h / 2).max(1);
        total += w * h * 4;
    }
    total
}

/// Bytes of a BC1 texture (with its full chain when `mips`): 8 per block of every level.
pub fn bc1_texture_bytes(w: u32, h: u32, mips: bool) -> u64 {
    let levels = if mips { crate::image::mips::mip_level_count(w.max(1), h.max(1)) } else { 1 };
    (0..levels).map(|l| level_size(w, h, l)).map(|(lw, lh)| crate::bc1::level_bytes(lw, lh) as u64).sum()
}

/// Bytes of a summed-area table: (w + 1) × (h + 1) entries of four 64-bit sums.
pub fn summed_area_bytes(w: u32, h: u32) -> u64 {
    (w as u64 + 1) * (h as u64 + 1) * 32
}

/// Bytes of the frame's targets: rgba16float colour, depth32float, and the readback buffer
/// (rows padded to `COPY_ROW_ALIGNMENT`).
pub fn target_bytes(width: u32, height: u32) -> u64 {
    let (w, h) = (width as u64, height as u64);
    w * h * 8 + w * h * 4 + (w * 8).next_multiple_of(COPY_ROW_ALIGNMENT as u64) * h
}

/// Bytes of the targets antialiasing adds (`aa::Targets`): MSAA's multisampled colour and
/// depth (no single-sampled depth then), supersampling's sample layers, FXAA's input, MLAA's
/// input, edges (2 bytes a pixel) and weights; SMAA's input, edges, weights (4 bytes a pixel)
/// and its area (160 × 560 × 2 bytes) and search (64 × 16) textures.
pub fn antialiasing_bytes(output: &footprint_scene::Output) -> u64 {
    use footprint_scene::Antialiasing;
    let pixels = output.width as u64 * output.height as u64;
    match output.antialiasing {
        Antialiasing::None {} => 0,
        Antialiasing::Msaa { samples } => (pixels * samples as u64 * 12).saturating_sub(pixels * 4),
        Antialiasing::Ssaa { factor, .. } => pixels * (factor as u64).pow(2) * 8,
        Antialiasing::Fxaa {} => pixels * 8,
        Antialiasing::Mlaa {} => pixels * (8 + 2 + 8),
        Antialiasing::Smaa { .. } => pixels * (8 + 2 + 4) + 160 * 560 * 2 + 64 * 16,
    }
}

/// (vertices, indices) a built-in mesh will have, an upper bound computed from its parameters
/// alone; `None` for an OBJ file, whose size is known only once it is loaded.
pub fn mesh_counts(m: &Mesh) -> Option<(u64, u64)> {
    let grid = |rows: u32, cols: u32| ((rows as u64 + 1) * (cols as u64 + 1), 6 * rows as u64 * cols as u64);
    Some(match m {
        Mesh::Plane { subdivisions, .. } => grid(*subdivisions, *subdivisions),
        Mesh::Quad { .. } => (4, 6),
        Mesh::Cube { .. } => (24, 36),
        Mesh::Sphere { segments, rings, .. } => grid(*rings, *segments),
        Mesh::Cylinder { segments, .. } => grid(1, *segments),
        Mesh::Torus { segments, rings, .. } => grid(*rings, *segments),
        Mesh::Obj { .. } | Mesh::Gltf { .. } => return None,
    })
}

/// GPU bytes of a mesh with `vertices` and `indices`; flat shading gives every triangle corner
/// its own vertex.
pub fn mesh_bytes(vertices: u64, indices: u64, flat: bool) -> u64 {
    let v = if flat { indices } else { vertices };
    v * std::mem::size_of::<Vertex>() as u64 + indices * 4
}

/// The running estimate of a scene's GPU memory, item by item with the JSON pointer each
/// comes from, so that the error can name the largest.
#[derive(Debug, Default)]
pub struct Budget {
    items: Vec<(String, String, u64)>,
    total: u64,
}

impl Budget {
    /// The buffers that make the chain of volume `name` (`size` texels) on the GPU, which the
    /// scene's text cannot give: a volume's depth is known once its file's header is read.
    pub fn add_volume_mipgen(&mut self, name: &str, kernel: footprint_scene::MipKernel, size: [u32; 3]) {
        self.add(
            &format!("/textures/{}", pointer_token(name)),
            &format!("the buffers that make the 3D mip chain of \"{name}\" on the GPU"),
            volume_mipgen_scratch_bytes(kernel, size),
        );
    }

    /// The part known from the scene's text: targets, uniforms, the used textures (`dims` maps
    /// a texture name to its size; mips where the plan says) and the built-in meshes.
    /// `formats` gives the GPU format of the textures whose files hold more than 8-bit RGBA
    /// (16-bit, float, DDS); the others are RGBA8 or, with `compression`, BC1.
    pub fn of_scene(
        scene: &Scene,
        dims: &BTreeMap<String, (u32, u32)>,
        formats: &BTreeMap<String, TexelFormat>,
        textures: &BTreeMap<String, crate::plan::TextureNeeds>,
    ) -> Budget {
        let mut b = Budget::default();
        b.add("/output", "the colour and depth targets and the readback buffer", target_bytes(scene.output.width, scene.output.height));
        if !matches!(scene.output.antialiasing, footprint_scene::Antialiasing::None {}) {
            b.add("/output/antialiasing", "the antialiasing targets", antialiasing_bytes(&scene.output));
        }
        let extra = extra_target_bytes(scene, dims);
        if extra > 0 {
            b.add("/materials", "the targets of the mirror or environment-map passes, and stage uniforms", extra);
        }
        let instance = std::mem::size_of::<crate::uniforms::InstanceData>() as u64;
        b.add("/objects", "per-object instance data and the frame uniforms", instance * scene.objects.len().max(1) as u64 + FIXED_BUFFERS);
        for (name, needs) in textures {
            if let Some(&(w, h)) = dims.get(name) {
                let at = format!("/textures/{}", pointer_token(name));
                let what = if needs.mips { format!("texture \"{name}\" with its mip chain") } else { format!("texture \"{name}\"") };
                // A BC1 texture takes 8 bytes per 4×4 block of each level, and its chain is
                // made on the CPU.
                let format = formats.get(name).copied();
                let bc1 = scene.textures.get(name).is_some_and(|t| t.compression == footprint_scene::Compression::Bc1)
                    || format.is_some_and(|f| f.texel_bytes().is_none());
                // A cube's faces are stacked in `dims` (w × 6w); with mips each face has its own
                // chain, made on the GPU one face at a time with its own scratch buffers.
                let cube = scene.textures.get(name).is_some_and(|t| t.cube.is_some());
                if cube && needs.mips {
                    b.add(&at, &what, texture_bytes(w, w, true) * 6);
                    if scene.textures.get(name).is_some_and(|t| t.mip_generation == footprint_scene::MipGeneration::Gpu) && w > 1 {
                        b.add(
                            &at,
                            &format!("the buffers that make the mip chains of \"{name}\"'s faces on the GPU"),
                            mipgen_scratch_bytes(w, w, 4) * 6,
                        );
                    }
                    continue;
                }
                b.add(
                    &at,
                    &what,
                    match format {
                        Some(f) => f.texture_bytes(w, h, needs.mips),
                        None if bc1 => bc1_texture_bytes(w, h, needs.mips),
                        None => texture_bytes(w, h, needs.mips),
                    },
                );
                // (A volume's chain is made by its own pass: `Budget::add_volume_mipgen`.)
                let gpu_mips = !bc1
                    && scene
                        .textures
                        .get(name)
                        .is_some_and(|t| t.mip_generation == footprint_scene::MipGeneration::Gpu && !t.mip_tint && t.volume.is_none());
                if needs.mips && gpu_mips && (w > 1 || h > 1) {
                    let texel_bytes = format.and_then(TexelFormat::texel_bytes).unwrap_or(4);
                    b.add(
                        &at,
                        &format!("the buffers that make the mip chain of \"{name}\" on the GPU"),
                        mipgen_scratch_bytes(w, h, texel_bytes),
                    );
                }
                if needs.ripmap {
                    let (aw, ah) = crate::image::ripmap::ripmap_atlas_size(w, h);
                    b.add(&at, &format!("the RIP-map atlas of \"{name}\""), aw as u64 * ah as u64 * 4);
                }
                if needs.summed_area {
                    b.add(&at, &format!("the summed-area table of \"{name}\""), summed_area_bytes(w, h));
                }
            }
        }
        // Projection: the shadow maps (one 4-byte layer per caster, each the largest's size) and
        // the projectors' textures (layers of one array texture, so each counts again).
        // A point light's cube takes six layers.
        let lights = scene.lights.iter().filter_map(|l| l.shadow().map(|s| (s, l.shadow_layers())));
        let casters: Vec<(u32, u32)> = lights
            .chain(scene.projectors.iter().filter_map(|p| p.shadow.as_ref().map(|s| (s, 1))))
            .map(|(s, n)| (s.resolution.min(MAX_SHADOW_RESOLUTION), n))
            .collect();
        if let Some(side) = casters.iter().map(|c| c.0).max() {
            let layers: u32 = casters.iter().map(|c| c.1).sum();
            b.add("/lights", "the shadow maps", side as u64 * side as u64 * 4 * layers as u64);
        }
        for (i, p) in scene.projectors.iter().enumerate() {
            if let Some(&(w, h)) = dims.get(&p.texture) {
                b.add(
                    &format!("/projectors/{i}/texture"),
                    &format!("projector {i}'s layer of the projector textures"),
                    w as u64 * h as u64 * 4,
                );
            }
        }
        // Objects with the same mesh and material share one mesh (an instanced draw, as
        // render::prepare batches them); OBJ meshes are added as they are loaded.
        let mut batches = std::collections::HashSet::new();
        for (i, o) in scene.objects.iter().enumerate() {
            if !batches.insert((serde_json::to_string(&o.mesh).unwrap_or_default(), o.material.as_str())) {
                continue;
            }
            if let Some((v, n)) = mesh_counts(&o.mesh) {
                b.add_mesh(scene, i, v, n);
            }
        }
        b
    }

    pub fn add(&mut self, pointer: &str, what: &str, bytes: u64) {
        self.items.push((pointer.to_owned(), what.to_owned(), bytes));
        self.total = self.total.saturating_add(bytes);
    }

    /// Add object `i`'s mesh of `vertices` and `indices`, the first of its draw, with the
    /// draw's material slot.
    pub fn add_mesh(&mut self, scene: &Scene, i: usize, vertices: u64, indices: u64) {
        let o = &scene.objects[i];
        let flat = scene.materials.get(&o.material).is_some_and(|m| m.shading == Shading::Flat);
        self.add(
            &format!("/objects/{i}/mesh/{}", o.mesh.kind()),
            &format!("the mesh of object {i}"),
            mesh_bytes(vertices, indices, flat) + MATERIAL_SLOT,
        );
    }

    pub fn total(&self) -> u64 {
        self.total
    }

    /// The problem when the estimate is over `MAX_GPU_BYTES`, at the pointer of the largest
    /// item (several meshes of the same size: the first).
    pub fn check(&self) -> Result<(), Problem> {
        self.check_blaming(false)
    }

    /// As `check`, but blaming the item added last: the one that took the scene over the
    /// budget (for OBJ meshes, added one by one as they are loaded).
    pub fn check_last(&self) -> Result<(), Problem> {
        self.check_blaming(true)
    }

    fn check_blaming(&self, last: bool) -> Result<(), Problem> {
        if self.total <= MAX_GPU_BYTES {
            return Ok(());
        }
        let mut sorted: Vec<&(String, String, u64)> = self.items.iter().collect();
        sorted.sort_by_key(|item| std::cmp::Reverse(item.2));
        let largest: Vec<String> = sorted.iter().take(3).map(|(_, what, bytes)| format!("{what}: {}", human(*bytes))).collect();
        let blamed = if last { self.items.last().unwrap_or(sorted[0]) } else { sorted[0] };
        Err(Problem::new(
            blamed.0.clone(),
            format!(
                "the scene needs an estimated {} of GPU memory, over the budget of {} (largest: {})",
                human(self.total),
                human(MAX_GPU_BYTES),
                largest.join(", ")
            ),
        ))
    }
}

/// The GPU bytes of the targets and textures beyond the colour and depth targets that the
/// graph will make for `scene`'s mirror or environment map (for the memory budget, before
/// anything is built; `dims` are the textures' sizes): as `Graph::of` and `allocate` decide.
pub fn extra_target_bytes(scene: &Scene, dims: &std::collections::BTreeMap<String, (u32, u32)>) -> u64 {
    let (w, h) = (scene.output.width as u64, scene.output.height as u64);
    let used = |m: &&Material| scene.objects.iter().any(|o| scene.materials.get(&o.material).is_some_and(|x| std::ptr::eq(x, *m)));
    let mut bytes = 0;
    for m in scene.materials.values().filter(used) {
        match m.mirror.as_ref().map(|x| x.method) {
            // The mirror texture and its depth target.
            Some(MirrorMethod::RenderToTexture) => bytes += w * h * 12,
            Some(MirrorMethod::Stencil) => bytes += w * h * 4,
            None => {}
        }
        let mips = m.environment.as_ref().is_some_and(|e| footprint_scene::uses::environment_mips(scene, e));
        match m.environment.as_ref().map(|e| &e.source) {
            Some(EnvironmentSource::Dynamic { size }) => {
                let n = *size as u64;
                // Six rgba16float faces (with their chain when the sampler reads mips) and their
                // depth target.
                bytes += texture_bytes(*size, *size, mips) * 2 * 6 + n * n * 4;
            }
            Some(EnvironmentSource::Static { faces }) => {
                if let Some(&(fw, fh)) = dims.get(&faces[0]) {
                    // Six RGBA8 faces, and with mips each face's chain, made on the GPU one face at
                    // a time with its own scratch buffers (as the mipgen passes report them).
                    bytes += texture_bytes(fw, fh, mips) * 6;
                    let gpu = scene.textures.get(&faces[0]).is_some_and(|t| t.mip_generation == footprint_scene::MipGeneration::Gpu);
                    if mips && gpu && (fw > 1 || fh > 1) {
                        bytes += mipgen_scratch_bytes(fw, fh, 4) * 6;
                    }
                }
            }
            None => {}
        }
        if !m.stages.is_empty() {
            // The stage uniforms and the 1×1 texture of empty slots.
            bytes += std::mem::size_of::<crate::uniforms::StageUniform>() as u64 + 4;
        }
    }
    for o in scene.objects.iter().filter_map(|o| o.impostor.as_ref()) {
        let n = o.size as u64;
        // The impostor texture and its depth target.
        bytes += n * n * 12;
    }
    bytes
}

/// wgpu's `COPY_BYTES_PER_ROW_ALIGNMENT`: a copy between a texture and a buffer pads each
/// row to 256 bytes (a test of the GPU crate checks that wgpu agrees).
pub const COPY_ROW_ALIGNMENT: u32 = 256;

/// Bytes of the two float levels GPU mip generation ping-pongs between (levels 1 and 2, 16 B
/// a texel).
pub fn float_level_bytes(w: u32, h: u32) -> (u64, u64) {
    let texels = |(w, h): (u32, u32)| w as u64 * h as u64;
    (16 * texels(level_size(w, h, 1)), 16 * texels(level_size(w, h, 2)))
}

/// Bytes of the packed levels 1.. (`texel_bytes` a texel: 4 for RGBA8, 8 for 16-bit, 16
/// for float32) that GPU mip generation copies out (rows padded for the copies).
pub fn packed_level_bytes(w: u32, h: u32, texel_bytes: u32) -> u64 {
    (1..crate::image::mips::mip_level_count(w, h))
        .map(|l| level_size(w, h, l))
        .map(|(lw, lh)| (texel_bytes * lw).next_multiple_of(COPY_ROW_ALIGNMENT) as u64 * lh as u64)
        .sum()
}

/// GPU memory a chain made on the GPU needs while it is made, beside the texture: both float
/// levels, the packed levels, and up to 32 KiB of tap tables and level uniforms.
pub fn mipgen_scratch_bytes(w: u32, h: u32, texel_bytes: u32) -> u64 {
    let (a, b) = float_level_bytes(w, h);
    a + b + packed_level_bytes(w, h, texel_bytes) + (32 << 10)
}

/// GPU memory the chain of a `size` volume made on the GPU needs while it is made, as its pass
/// reports it: level 0 and every level in float (16 B a texel), every level's packed texels
/// (rows padded for the copies) and its three axes' tap tables.
pub fn volume_mipgen_scratch_bytes(kernel: footprint_scene::MipKernel, size: [u32; 3]) -> u64 {
    let texels = |s: [u32; 3]| s[0] as u64 * s[1] as u64 * s[2] as u64;
    let mut bytes = texels(size) * 16;
    for l in 1..volume::volume_level_count(size[0], size[1], size[2]) {
        let (src, dst) = (volume::volume_level_size(size, l - 1), volume::volume_level_size(size, l));
        let taps: u64 = src.iter().map(|&n| crate::image::mips::mip_weights(kernel, n).len() as u64).sum();
        let row = (4 * dst[0]).next_multiple_of(COPY_ROW_ALIGNMENT) as u64;
        bytes += texels(dst) * 16 + row * dst[1] as u64 * dst[2] as u64 + taps * (2 + volume::MIPGEN_MAX_TAPS as u64) * 4;
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mip_chain_bytes_sum_every_level() {
        assert_eq!(texture_bytes(4, 4, false), 64);
        // 4×4 + 2×2 + 1×1 texels.
        assert_eq!(texture_bytes(4, 4, true), (16 + 4 + 1) * 4);
        // Non-square: 8×2, 4×1, 2×1, 1×1.
        assert_eq!(texture_bytes(8, 2, true), (16 + 4 + 2 + 1) * 4);
    }

    #[test]
    fn antialiasing_targets_are_in_the_budget() {
        use footprint_scene::Antialiasing;
        use footprint_scene::Output;
        use footprint_scene::SsaaGrid;
        let out = |antialiasing| Output { width: 10, height: 10, antialiasing, ..Output::default() };
        assert_eq!(antialiasing_bytes(&out(Antialiasing::None {})), 0);
        // 4 samples of rgba16float and depth32float, less the single-sampled depth it replaces.
        assert_eq!(antialiasing_bytes(&out(Antialiasing::Msaa { samples: 4 })), 100 * (4 * 12 - 4));
        assert_eq!(antialiasing_bytes(&out(Antialiasing::Ssaa { factor: 8, grid: SsaaGrid::Ordered })), 100 * 64 * 8);
        assert_eq!(antialiasing_bytes(&out(Antialiasing::Mlaa {})), 100 * 18);
        assert_eq!(antialiasing_bytes(&out(Antialiasing::Smaa { preset: Default::default() })), 100 * 14 + 180_224);
    }

    #[test]
    fn targets_pad_readback_rows() {
        // 1×1: 8 colour + 4 depth + one 256-byte readback row.
        assert_eq!(target_bytes(1, 1), 8 + 4 + 256);
        assert_eq!(target_bytes(32, 2), 32 * 2 * 12 + 256 * 2);
    }

    #[test]
    fn the_largest_item_gets_the_blame() {
        let mut b = Budget::default();
        b.add("/output", "targets", 1 << 20);
        b.add("/textures/big", "texture \"big\"", MAX_GPU_BYTES);
        let p = b.check().unwrap_err();
        assert_eq!(p.pointer, "/textures/big");
        assert!(p.message.contains("2.0 GiB") && p.message.contains("texture \"big\""), "{}", p.message);
        let mut ok = Budget::default();
        ok.add("/output", "targets", MAX_GPU_BYTES);
        assert!(ok.check().is_ok(), "the budget itself is allowed");
        ok.add("/objects/7/mesh/obj", "the mesh of object 7", 1);
        assert_eq!(ok.check_last().unwrap_err().pointer, "/objects/7/mesh/obj", "the item that crossed the budget");
        assert_eq!(ok.check().unwrap_err().pointer, "/output", "the largest item");
    }
}
