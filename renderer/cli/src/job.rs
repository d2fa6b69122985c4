//! One render job from scene to files, shared by the one-shot program and the service.

use footprint_cpu::output;
use footprint_cpu::prepare::{self, ImageCache, Phases, Prepared};
use footprint_gpu::engine::Engine;
use footprint_scene::error::Failure;
use std::path::{Path, PathBuf};

/// Where a scene comes from.
pub enum SceneSource<'a> {
    /// A file; its relative paths resolve from its folder.
    File(&'a Path),
    /// Standard input; relative paths resolve from the working directory.
    Stdin,
    /// JSON given inline (by a service request), named `name` in messages.
    Inline { scene: &'a serde_json::Value, base_dir: PathBuf, name: String },
}

/// Read, parse, check and load a scene: every input error is found here, before any GPU work.
pub fn read_scene(source: &SceneSource, images: &mut ImageCache, phases: &mut Phases) -> Result<(String, Prepared), Failure> {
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
            SceneSource::Inline { scene, base_dir, name } => (name.clone(), scene.to_string(), base_dir.clone()),
        })
    })?;
    let scene = phases.time("parse", || footprint_scene::check::parse(&name, &text))?;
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
            let rgba8 = if prepared.scene.output.view == footprint_scene::OutputView::Lod {
                output::lod_false_colour(&frame.linear)
            } else {
                output::encode_srgb8(&frame.linear)
            };
            files.add(path, output::png_bytes(frame.width, frame.height, &rgba8).map_err(Failure::Device)?);
        }
        if let Some(path) = &outs.linear {
            files.add(path, output::npy_bytes(frame.width, frame.height, &frame.linear));
        }
        Ok(())
    })?;
    let mut stats = frame.stats;
    stats["scene"] = serde_json::json!(name);
    stats["size"] = serde_json::json!([frame.width, frame.height]);
    stats["phases_ms"] = phases.to_json();
    if let Some(b) = &prepared.bake {
        stats["bake"] = b.clone();
    }
    stats["budget"] =
        serde_json::json!({"estimated_gpu_bytes": prepared.estimated_gpu_bytes, "limit_gpu_bytes": footprint_scene::limits::MAX_GPU_BYTES});
    if let Some(path) = &outs.stats {
        files.add(path, serde_json::to_vec_pretty(&stats).expect("stats serialise"));
    }
    let first = outs.paths().next().map(|p| p.display().to_string()).unwrap_or_default();
    files.commit().map_err(|e| Failure::bad(&first, "", e))?;
    Ok(stats)
}
