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
