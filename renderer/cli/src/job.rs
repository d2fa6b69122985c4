//! One render job from scene to files, shared by the one-shot program and the service.

use footprint_cpu::output;
use footprint_cpu::prepare::{self, ImageCache, Phases, Prepared};
use footprint_gpu::device::Gpu;
use footprint_gpu::engine::Engine;
use footprint_scene::error::Failure;
use std::path::{Path, PathBuf};

/// Where a scene comes from.
pub enum SceneSource<'a> {
    /// A file; its relative paths resolve from its folder.
    File(&'a Path),
    /// Standard input; relative paths resolve from the working directory.
    Stdin,
    /// JSON text given inline (by a service request or the Python binding), named `name` in
    /// messages; its relative paths resolve from `base_dir`.
    Inline { text: String, base_dir: PathBuf, name: String },
}

/// What a long-lived front end (the service, the Python binding) keeps between requests: the
/// engine with its device, made on first use and dropped after a device failure so that the
/// next request gets a fresh one, and the decoded images.
pub struct Session {
    adapter: Option<String>,
    engine: Option<Engine>,
    pub images: ImageCache,
}

impl Session {
    pub fn new(adapter: Option<String>) -> Session {
        Session { adapter, engine: None, images: ImageCache::default() }
    }

    /// The engine, made on first use: the "device" phase is its cost, about 0 once warm.
    pub fn engine(&mut self, phases: &mut Phases) -> Result<&mut Engine, Failure> {
        let (engine, adapter) = (&mut self.engine, self.adapter.as_deref());
        phases.time("device", || -> Result<(), Failure> {
            if engine.is_none() {
                let gpu = Gpu::new(adapter)?;
                eprintln!("footprint: device {} ({:?})", gpu.info.name, gpu.info.backend);
                *engine = Some(Engine::new(gpu));
            }
            Ok(())
        })?;
        Ok(self.engine.as_mut().expect("just made"))
    }

    /// After a failed request: a device failure may have left the device lost or in an unknown
    /// state, so the next request starts afresh.
    pub fn after_failure(&mut self, f: &Failure) {
        if matches!(f, Failure::Device(_)) {
            self.drop_engine();
        }
    }

    /// Forget the engine (after a panic: its state is unknown).
    pub fn drop_engine(&mut self) {
        self.engine = None;
    }
}

/// Scenes a long-lived front end (the Python binding) has read, checked, loaded and baked,
/// kept so that the same scene again, or a variant of it that differs only in its camera (a
/// sweep that moves the camera), is not read, loaded and baked again. A scene is found by its
/// JSON less the camera, its name, its folder and `extra` (what the front end gives beside the
/// text: its array textures' content keys), and is used only while each texture file it read
/// has the modification time and size it had (the image cache's rule). Scenes that read other
/// files (meshes, cube faces, volumes, 1D rows, glTF images, imports) are not kept: their
/// files are read again every time, as before.
#[derive(Default)]
pub struct PreparedScenes {
    /// The most recently used last.
    kept: Vec<PreparedScene>,
    /// The last scene that could not be kept (what `get_or_make` lends out for it).
    unkept: Option<Prepared>,
    /// Scenes `make` prepared, kept or not.
    made: u64,
}

struct PreparedScene {
    name: String,
    base_dir: PathBuf,
    extra: String,
    /// The scene's JSON without its `camera` member, and that member.
    rest: serde_json::Value,
    camera: Option<serde_json::Value>,
    /// Each texture file with its `prepare::file_key`, taken before it was read.
    files: Vec<(PathBuf, String)>,
    prepared: Prepared,
}

/// How many prepared scenes are kept: a sweep over scenes that are not variants of each other
/// would otherwise pile them up.
const KEPT_SCENES: usize = 8;

impl PreparedScenes {
    /// How many scenes were read, checked and loaded (each call that found no kept scene).
    pub fn made(&self) -> u64 {
        self.made
    }

    /// The prepared scene of `text`: a kept one (its camera replaced when only the camera
    /// differs), else made by `make` (`read_scene` and what the front end does after it) and
    /// kept when it can be. The lookup is timed as the "parse" phase, the files' check as "load".
    pub fn get_or_make(
        &mut self,
        (name, text, base_dir, extra): (&str, &str, &Path, &str),
        phases: &mut Phases,
        make: impl FnOnce(&mut Phases) -> Result<Prepared, Failure>,
    ) -> Result<&Prepared, Failure> {
        // JSON that is not an object (or not JSON) is `make`'s to report.
        let split = phases.time("parse", || match serde_json::from_str(text) {
            Ok(serde_json::Value::Object(mut rest)) => {
                let camera = rest.remove("camera");
                Some((serde_json::Value::Object(rest), camera))
            }
            _ => None,
        });
        let Some((rest, camera)) = split else {
            let prepared = make(phases)?;
            self.made += 1;
            return Ok(self.unkept.insert(prepared));
        };
        let found = self.kept.iter().position(|k| k.name == name && k.base_dir == base_dir && k.extra == extra && k.rest == rest);
        if let Some(kept) = found.map(|i| self.kept.remove(i)) {
            let unchanged = phases.time("load", || kept.files.iter().all(|(path, key)| prepare::file_key(path).as_ref() == Ok(key)));
            if let Some(kept) = unchanged.then(|| kept.with_camera(camera.clone())).flatten() {
                self.kept.push(kept);
                return Ok(&self.kept.last().expect("just kept").prepared);
            }
        }
        let files = texture_files(&rest, base_dir);
        let prepared = make(phases)?;
        self.made += 1;
        match files.filter(|_| reads_only_texture_files(&prepared.scene)) {
            Some(files) => {
                if self.kept.len() >= KEPT_SCENES {
                    self.kept.remove(0);
                }
                let (name, base_dir, extra) = (name.to_owned(), base_dir.to_owned(), extra.to_owned());
                self.kept.push(PreparedScene { name, base_dir, extra, rest, camera, files, prepared });
                Ok(&self.kept.last().expect("just kept").prepared)
            }
            None => Ok(self.unkept.insert(prepared)),
        }
    }
}

impl PreparedScene {
    /// This scene seen through `camera` (the scene's JSON member), when `parse` would accept
    /// the scene with it; `None` when it would not (the whole parse then says why).
    fn with_camera(mut self, camera: Option<serde_json::Value>) -> Option<PreparedScene> {
        if camera != self.camera {
            self.prepared.scene.camera = footprint_scene::check::camera_of(camera.as_ref()?)?;
            if !footprint_scene::check::check(&self.prepared.scene).is_empty() {
                return None;
            }
            self.camera = camera;
        }
        Some(self)
    }
}

/// Each texture `file` of a scene's JSON (less its camera) with its key; `None` when a key
/// cannot be taken (the scene's read reports it).
fn texture_files(rest: &serde_json::Value, base_dir: &Path) -> Option<Vec<(PathBuf, String)>> {
    let Some(textures) = rest.get("textures").and_then(serde_json::Value::as_object) else { return Some(Vec::new()) };
    textures
        .values()
        .filter_map(|t| t.get("file"))
        .map(|f| {
            let path = base_dir.join(f.as_str()?);
            let key = prepare::file_key(&path).ok()?;
            Some((path, key))
        })
        .collect()
}

/// Whether the only files a scene reads are its textures' `file`s.
fn reads_only_texture_files(scene: &footprint_scene::Scene) -> bool {
    use footprint_scene::Mesh;
    scene.imports.is_empty()
        && scene.textures.values().all(|t| t.cube.is_none() && t.line.is_none() && t.volume.is_none() && t.gltf_image.is_none())
        && scene.objects.iter().all(|o| !matches!(o.mesh, Mesh::Obj { .. } | Mesh::Gltf { .. }))
}

/// Read, parse, check and load a scene: every input error is found here, before any GPU work.
pub fn read_scene(source: &SceneSource, images: &mut ImageCache, phases: &mut Phases) -> Result<(String, Prepared), Failure> {
    read_scene_sized(source, None, images, phases)
}

/// `read_scene`, with the output size replaced where `size` gives a side. A glTF file
/// (`.gltf`, `.glb`) is read as a scene of its own (`footprint_scene::gltf_file`); a scene's
/// `imports` are expanded before it is checked.
pub fn read_scene_sized(
    source: &SceneSource,
    size: Option<(Option<u32>, Option<u32>)>,
    images: &mut ImageCache,
    phases: &mut Phases,
) -> Result<(String, Prepared), Failure> {
    let resize = |scene: &mut footprint_scene::Scene| {
        if let Some((w, h)) = size {
            if let Some(w) = w {
                scene.output.width = w;
            }
            if let Some(h) = h {
                scene.output.height = h;
            }
        }
    };
    if let SceneSource::File(path) = source {
        if footprint_scene::gltf_file::is_gltf_path(path) {
            let name = path.display().to_string();
            let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
            let base_dir = path.parent().map(Path::to_owned).unwrap_or_default();
            let mut scene = phases.time("parse", || footprint_scene::gltf_file::scene_of_file(path))?;
            resize(&mut scene);
            let problems = footprint_scene::check::check(&scene);
            if !problems.is_empty() {
                return Err(footprint_scene::gltf_file::relocate(Failure::BadInput { file: name, problems }, &file));
            }
            let prepared = phases
                .time("load", || prepare::prepare(&name, scene, &base_dir, images))
                .map_err(|f| footprint_scene::gltf_file::relocate(f, &file))?;
            return Ok((name, prepared));
        }
    }
    let (name, text, base_dir) = phases.time("parse", || -> Result<_, Failure> {
        Ok(match source {
            SceneSource::File(path) => {
                let name = path.display().to_string();
                // A regular file (a FIFO would block) of at most MAX_SCENE_FILE_BYTES.
                let text = footprint_scene::limits::read_regular_file(path, footprint_scene::limits::MAX_SCENE_FILE_BYTES)
                    .and_then(|b| String::from_utf8(b).map_err(|e| format!("the scene is not UTF-8 text: {e}")))
                    .map_err(|e| Failure::bad(&name, "", e))?;
                (name, text, path.parent().map(Path::to_owned).unwrap_or_default())
            }
            SceneSource::Stdin => {
                let text = read_stdin_scene().map_err(|e| Failure::bad("-", "", e))?;
                ("-".to_owned(), text, PathBuf::from("."))
            }
            SceneSource::Inline { text, base_dir, name } => (name.clone(), text.clone(), base_dir.clone()),
        })
    })?;
    let mut scene = phases.time("parse", || footprint_scene::check::parse(&name, &text))?;
    if !scene.imports.is_empty() || size.is_some() {
        phases.time("parse", || footprint_scene::gltf_file::expand_imports(&name, &mut scene, &base_dir))?;
        resize(&mut scene);
        let problems = footprint_scene::check::check(&scene);
        if !problems.is_empty() {
            return Err(Failure::BadInput { file: name, problems });
        }
    }
    let prepared = phases.time("load", || prepare::prepare(&name, scene, &base_dir, images))?;
    Ok((name, prepared))
}

/// Bakes what the frame draws with, when a material reads the scene's bake (once per
/// prepared scene; timed as the `bake` phase). Other scenes are left as they are.
pub fn bake_for_drawing(name: &str, prepared: &mut Prepared, phases: &mut Phases) -> Result<(), Failure> {
    if !prepare::needs_bake(prepared) {
        return Ok(());
    }
    phases.time("bake", || footprint_cpu::bake::draw_with_bake(name, prepared))
}

/// Standard input, at most `MAX_SCENE_FILE_BYTES` of UTF-8.
fn read_stdin_scene() -> Result<String, String> {
    use std::io::Read;
    let max = footprint_scene::limits::MAX_SCENE_FILE_BYTES;
    let mut bytes = Vec::new();
    std::io::stdin().take(max + 1).read_to_end(&mut bytes).map_err(|e| format!("cannot read standard input: {e}"))?;
    if bytes.len() as u64 > max {
        return Err(format!("the scene on standard input is larger than {max} bytes, the most that is read"));
    }
    String::from_utf8(bytes).map_err(|e| format!("the scene is not UTF-8 text: {e}"))
}

/// The files a job writes; each is optional (a service request may want only stats).
#[derive(Debug, Default, Clone)]
pub struct Outputs {
    pub png: Option<PathBuf>,
    pub linear: Option<PathBuf>,
    pub stats: Option<PathBuf>,
}

impl Outputs {
    fn paths(&self) -> impl Iterator<Item = &PathBuf> {
        self.png.iter().chain(&self.linear).chain(&self.stats)
    }

    /// Each output's folder must exist before time is spent rendering.
    pub fn check(&self) -> Result<(), Failure> {
        let all: Vec<&PathBuf> = self.paths().collect();
        for (i, path) in all.iter().enumerate() {
            if all[..i].contains(path) {
                return Err(Failure::bad(&path.display().to_string(), "", "is named as two outputs"));
            }
            let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            if !dir.is_dir() {
                return Err(Failure::bad(&path.display().to_string(), "", format!("the folder {} does not exist", dir.display())));
            }
            if path.is_dir() {
                return Err(Failure::bad(&path.display().to_string(), "", "is a folder"));
            }
        }
        Ok(())
    }
}

/// Render a prepared scene and write the outputs atomically; returns the stats.
pub fn render_to_files(
    engine: &mut Engine,
    name: &str,
    prepared: &Prepared,
    outs: &Outputs,
    frames: u32,
    phases: &mut Phases,
) -> Result<serde_json::Value, Failure> {
    let frame = engine.render(name, prepared, phases, frames)?;
    let mut files = output::AtomicOutputs::default();
    phases.time("encode", || -> Result<(), Failure> {
        if let Some(path) = &outs.png {
            let rgba8 = output::picture_rgba8(prepared.scene.output.view, &frame.half);
            files.add(path, output::png_bytes(frame.width, frame.height, &rgba8).map_err(Failure::Device)?);
        }
        if let Some(path) = &outs.linear {
            files.add(path, output::npy_bytes(frame.width, frame.height, &frame.linear()));
        }
        Ok(())
    })?;
    let stats = frame_stats(frame.stats, name, frame.width, frame.height, prepared, phases);
    if let Some(path) = &outs.stats {
        files.add(path, serde_json::to_vec_pretty(&stats).expect("stats serialise"));
    }
    let first = outs.paths().next().map(|p| p.display().to_string()).unwrap_or_default();
    files.commit().map_err(|e| Failure::bad(&first, "", e))?;
    Ok(stats)
}

/// A frame's stats as every front end reports them: the engine's, with the scene's name, the
/// image size, the phase times so far, the bake's stats and the GPU memory budget.
pub fn frame_stats(
    mut stats: serde_json::Value,
    name: &str,
    width: u32,
    height: u32,
    prepared: &Prepared,
    phases: &Phases,
) -> serde_json::Value {
    stats["scene"] = serde_json::json!(name);
    stats["size"] = serde_json::json!([width, height]);
    stats["phases_ms"] = phases.to_json();
    if let Some(b) = &prepared.bake {
        stats["bake"] = b.clone();
    }
    if !prepared.scene.import_ignored.is_empty() {
        stats["gltf_ignored"] = serde_json::json!(prepared.scene.import_ignored);
    }
    stats["budget"] =
        serde_json::json!({"estimated_gpu_bytes": prepared.estimated_gpu_bytes, "limit_gpu_bytes": footprint_scene::limits::MAX_GPU_BYTES});
    stats
}
