//! The `footprint` command line: render, validate, serve, info, schema, bake, bc1, as a library
//! so that the Python binding shares its jobs (`job`), its service (`serve`) and its `main`.

use clap::{Parser, Subcommand};
mod bc1_cli;
pub mod job;
pub mod serve;

use footprint_cpu::bake;
use footprint_cpu::prepare::{ImageCache, Phases};
use footprint_gpu::device;
use footprint_gpu::engine::Engine;
use footprint_scene::error::Failure;
use job::{Outputs, SceneSource};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "footprint", version, about = "A texturing renderer that measures itself")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to an 8-bit sRGB PNG (and optionally the linear image and stats).
    Render {
        /// Scene JSON file, a glTF 2.0 file (.gltf or .glb), or - for standard input.
        scene: PathBuf,
        /// Replace the output width (pixels).
        #[arg(long)]
        width: Option<u32>,
        /// Replace the output height (pixels).
        #[arg(long)]
        height: Option<u32>,
        /// Output PNG.
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the linear-light float32 RGBA image as a NumPy .npy file.
        #[arg(long)]
        linear: Option<PathBuf>,
        /// Also write stats JSON: adapter, passes with GPU times, phase times, resources.
        #[arg(long)]
        stats: Option<PathBuf>,
        /// Use the adapter whose name contains this (overrides WGPU_ADAPTER_NAME).
        #[arg(long)]
        adapter: Option<String>,
        /// Render a sequence of N frames, frame k at the scene's time + k / fps, to numbered
        /// files (`out.png` → `out_0000.png`, ...; likewise --linear and --stats).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10000))]
        frames: Option<u32>,
        /// Frames per second of the sequence.
        #[arg(long, default_value_t = 24.0)]
        fps: f32,
    },
    /// Check a scene (JSON or glTF) and everything it names, without rendering.
    Validate { scene: PathBuf },
    /// Serve render requests: one JSON request per line on stdin, one JSON answer per line
    /// on stdout, one device for all of them.
    Serve {
        #[arg(long)]
        adapter: Option<String>,
    },
    /// Describe the adapter, its features and limits.
    Info {
        /// Print JSON.
        #[arg(long)]
        json: bool,
        #[arg(long)]
        adapter: Option<String>,
    },
    /// Print the JSON Schema of the scene format.
    Schema,
    /// Bake the scene's light map and ambient occlusion (its "bake" settings) on the CPU, into
    /// DIR: light_map.npy/.png, ambient_occlusion.npy/.png and bake.json.
    Bake {
        scene: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// BC1 (DXT1) texture compression: encode to DDS, decode to PNG, measure the encoder.
    Bc1 {
        #[command(subcommand)]
        command: bc1_cli::Bc1Command,
    },
}

/// The program: parse `args` (the first is the program's name) and run the command; returns
/// the exit code (0, 2 for bad input, 3 for a device or internal failure). `--help`,
/// `--version` and usage errors print and exit as clap does. A panic ends the process with
/// exit 3, and SIGINT/SIGTERM/SIGHUP remove staged outputs and exit 128 + signal: this is the
/// whole process's behaviour, for the program and the Python package's `footprint` command.
pub fn main<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    // A panic is a bug: say so in one line and exit 3, with no backtrace. Outputs are only
    // written at the very end, so nothing partial is left behind.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("internal error (a bug in footprint): {info}");
        std::process::exit(3);
    }));
    // Mesa's Vulkan window-system code probes for a Wayland display and prints an error line
    // when XDG_RUNTIME_DIR is unset, as on CI machines; an offscreen renderer needs no display,
    // so point it at the temporary folder (where no Wayland socket exists) before any thread starts.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    // SIGINT/SIGTERM/SIGHUP remove staged temporary outputs and exit 128 + signal.
    if let Err(e) = footprint_cpu::output::install_signal_cleanup() {
        eprintln!("error: cannot install the signal handler: {e}");
        return 3;
    }
    let cli = Cli::parse_from(args);
    match run(cli.command) {
        Ok(()) => 0,
        Err(f) => {
            eprintln!("{f}");
            f.exit_code()
        }
    }
}

/// `dir/out.png` → `dir/out_0007.png`.
fn numbered_path(p: &std::path::Path, k: u32) -> PathBuf {
    let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}_{k:04}.{}", e.to_string_lossy()),
        None => format!("{stem}_{k:04}"),
    };
    p.with_file_name(name)
}

fn run(command: Command) -> Result<(), Failure> {
    match command {
        Command::Render { scene, width, height, output: png, linear, stats, adapter, frames, fps } => {
            let mut phases = Phases::default();
            let source = if scene.as_os_str() == "-" { SceneSource::Stdin } else { SceneSource::File(&scene) };
            let size = (width.is_some() || height.is_some()).then_some((width, height));
            let (name, mut prepared) = job::read_scene_sized(&source, size, &mut ImageCache::default(), &mut phases)?;
            job::bake_for_drawing(&name, &mut prepared, &mut phases)?;
            let outs = Outputs { png: Some(png), linear, stats };
            outs.check()?;
            if !(fps.is_finite() && fps > 0.0) {
                return Err(Failure::bad("--fps", "", format!("{fps} must be a positive number")));
            }
            let gpu = phases.time("device", || device::Gpu::new(adapter.as_deref()))?;
            eprintln!("footprint: rendering {name} on {} ({:?})", gpu.info.name, gpu.info.backend);
            let mut engine = Engine::new(gpu);
            let Some(n) = frames else { return job::render_to_files(&mut engine, &name, &prepared, &outs, 1, &mut phases).map(drop) };
            // An animation: the same scene at successive times, one engine for all frames.
            let start = prepared.scene.time;
            for k in 0..n {
                prepared.scene.time = start + k as f32 / fps;
                let numbered = |p: &Option<PathBuf>| p.as_ref().map(|p| numbered_path(p, k));
                let outs_k = Outputs { png: numbered(&outs.png), linear: numbered(&outs.linear), stats: numbered(&outs.stats) };
                job::render_to_files(&mut engine, &name, &prepared, &outs_k, 1, &mut Phases::default())?;
            }
            Ok(())
        }
        Command::Validate { scene } => {
            let source = if scene.as_os_str() == "-" { SceneSource::Stdin } else { SceneSource::File(&scene) };
            let (name, _) = job::read_scene(&source, &mut ImageCache::default(), &mut Phases::default())?;
            eprintln!("{name}: ok");
            Ok(())
        }
        Command::Serve { adapter } => std::process::exit(serve::serve(adapter)),
        Command::Info { json, adapter } => {
            let info = device::info_json(adapter.as_deref())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&info).expect("info serialises"));
            } else {
                let a = &info["adapter"];
                println!(
                    "adapter: {} ({}, {})",
                    a["name"].as_str().unwrap_or("?"),
                    a["backend"].as_str().unwrap_or("?"),
                    a["driver_info"].as_str().unwrap_or("")
                );
                println!("features: {}", info["features"]);
                println!("limits: {}", info["limits"]);
            }
            Ok(())
        }
        Command::Schema => {
            println!("{}", serde_json::to_string_pretty(&footprint_scene::json_schema()).expect("schema serialises"));
            Ok(())
        }
        Command::Bake { scene, output } => {
            let source = if scene.as_os_str() == "-" { SceneSource::Stdin } else { SceneSource::File(&scene) };
            let (name, prepared) = job::read_scene(&source, &mut ImageCache::default(), &mut Phases::default())?;
            if output.exists() && !output.is_dir() {
                return Err(Failure::bad(&output.display().to_string(), "", "exists and is not a folder"));
            }
            let baked = bake::bake(&prepared, &bake::print_progress()).map_err(|(at, e)| Failure::bad(&name, &at, e))?;
            std::fs::create_dir_all(&output).map_err(|e| Failure::bad(&output.display().to_string(), "", e.to_string()))?;
            let mut files = footprint_cpu::output::AtomicOutputs::default();
            for (file, bytes) in bake::outputs(&baked).map_err(Failure::Device)? {
                files.add(&output.join(file), bytes);
            }
            files.commit().map_err(|e| Failure::bad(&output.display().to_string(), "", e))?;
            eprintln!("{name}: baked in {:.1} s into {}", baked.stats["seconds"].as_f64().unwrap_or(0.0), output.display());
            Ok(())
        }
        Command::Bc1 { command } => bc1_cli::run(command),
    }
}
