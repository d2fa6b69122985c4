//! footprint's CPU side: everything between a checked scene and the GPU that needs no GPU —
//! images and their CPU mip chains, meshes, the prepared frame (`prepare`) and its pass graph
//! (`graph`), the GPU memory budget, the BC1 codec and DDS files, the light-map and
//! ambient-occlusion baker, and the output files.

pub mod bake;
pub mod bc1;
pub mod budget;
pub mod graph;
pub mod image;
pub mod mesh;
pub mod output;
pub mod plan;
pub mod prepare;
pub mod projection;
pub mod rng;
pub mod texture_file;
pub mod uniforms;

/// The scene parser's fuzz target (`fuzz/fuzz_targets/scene.rs`, run by `scripts/fuzz.sh`) and
/// its corpus replay on stable (`renderer/cpu/tests/fuzz_corpus.rs`): parse, check and load a scene
/// from any bytes, with no GPU; files resolve from `base_dir`. Panics — which is what the
/// fuzzer looks for — when the program would panic, or when the result breaks a promise: a
/// bad-input failure must have problems, each with an empty or `/`-rooted pointer and a
/// message; a scene that loads must be within the memory budget.
///
/// Scenes whose procedural textures, meshes and targets are estimated above 64 MiB are only
/// parsed and checked, not loaded, so that each input takes milliseconds.
pub fn fuzz_scene(data: &[u8], base_dir: &std::path::Path) {
    use footprint_scene::error::Failure;
    fn judge(f: Failure) {
        match f {
            Failure::BadInput { problems, .. } => {
                assert!(!problems.is_empty(), "a bad-input failure without problems");
                for p in problems {
                    assert!(p.pointer.is_empty() || p.pointer.starts_with('/'), "pointer {:?}", p.pointer);
                    assert!(!p.message.is_empty(), "empty message at {}", p.pointer);
                }
            }
            Failure::Device(m) => panic!("parsing and loading gave a device failure: {m}"),
        }
    }
    let Ok(text) = std::str::from_utf8(data) else { return };
    let scene = match footprint_scene::check::parse("fuzz.json", text) {
        Ok(s) => s,
        Err(f) => return judge(f),
    };
    let plan = plan::Plan::of(&scene);
    let aspect = scene.output.width as f32 / scene.output.height as f32;
    let _ = footprint_scene::transform::camera_matrices(&scene.camera, aspect);
    let dims = scene.textures.iter().filter_map(|(n, t)| t.procedural.as_ref().map(|p| (n.clone(), (p.size()[0], p.size()[1])))).collect();
    if budget::Budget::of_scene(&scene, &dims, &Default::default(), &plan.textures).total() > 64 << 20 {
        return;
    }
    match prepare::prepare("fuzz.json", scene, base_dir, &mut prepare::ImageCache::default()) {
        Ok(p) => {
            assert!(p.estimated_gpu_bytes <= footprint_scene::limits::MAX_GPU_BYTES);
            // Every object is drawn by exactly one batch of its mesh; an impostor's object also
            // by one billboard batch of its own.
            let mut drawn: Vec<usize> = p.batches.iter().filter(|b| !b.billboard).flat_map(|b| b.objects.iter().copied()).collect();
            drawn.sort_unstable();
            assert!(drawn.iter().copied().eq(0..p.scene.objects.len()), "objects and batches disagree");
            let mut boards: Vec<usize> = p.batches.iter().filter(|b| b.billboard).flat_map(|b| b.objects.iter().copied()).collect();
            boards.sort_unstable();
            let impostors = (0..p.scene.objects.len()).filter(|&i| p.scene.objects[i].impostor.is_some());
            assert!(boards.iter().copied().eq(impostors), "impostors and billboards disagree");
        }
        Err(f) => judge(f),
    }
}

/// The glTF importer's fuzz target (`fuzz/fuzz_targets/gltf.rs`) and its corpus replay: any
/// bytes as a `.gltf` or `.glb` file (external files resolve from `base_dir`): container,
/// document, buffers, the scene it becomes and its check, every primitive (both UV sets) and
/// every image decoded, all without a GPU. Panics when the program would, or when a problem
/// has neither an empty nor a `/`-rooted pointer, or no message.
pub fn fuzz_gltf(data: &[u8], base_dir: &std::path::Path) {
    use footprint_scene::gltf_file::{self, data::GltfData};
    fn judge(problems: &[footprint_scene::error::Problem]) {
        assert!(!problems.is_empty(), "a failure without problems");
        for p in problems {
            assert!(p.pointer.is_empty() || p.pointer.starts_with('/'), "pointer {:?}", p.pointer);
            assert!(!p.message.is_empty(), "empty message at {}", p.pointer);
        }
    }
    let gltf = match GltfData::from_bytes(data, base_dir.to_owned()) {
        Ok(g) => g,
        Err(problems) => return judge(&problems),
    };
    match gltf_file::import_data(&gltf, "fuzz.glb", "") {
        Ok(imported) => drop(footprint_scene::check::check(&imported.scene)),
        Err(problems) => judge(&problems),
    }
    for m in gltf.document.meshes() {
        // At most 64 MiB of vertex data is read per input, so each input takes milliseconds.
        for p in m.primitives().take(16) {
            for uv_set in 0..2 {
                match gltf.primitive(m.index(), p.index(), uv_set, Some(1 - uv_set)) {
                    Ok(d) => assert!(d.indices.iter().all(|&i| (i as usize) < d.positions.len()), "an index beyond the vertices"),
                    Err(problem) => judge(&[problem]),
                }
            }
        }
    }
    for i in 0..gltf.document.images().len() {
        match gltf.image_bytes(i) {
            Ok(bytes) => drop(image::decode_image(&bytes)),
            Err(problem) => judge(&[problem]),
        }
    }
}
