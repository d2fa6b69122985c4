//! The `footprint` command line: render, validate, info, schema.

use clap::{Parser, Subcommand};
use footprint::error::Failure;
use footprint::render::{self, Phases};
use footprint::{gpu, load, output, scene};
use std::path::{Path, PathBuf};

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
        /// Scene JSON file, or - for standard input.
        scene: PathBuf,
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
    },
    /// Check a scene and everything it names, without rendering.
    Validate { scene: PathBuf },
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
}

fn main() {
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
    let cli = Cli::parse();
    if let Err(f) = run(cli.command) {
        eprintln!("{f}");
        std::process::exit(f.exit_code());
    }
}

fn run(command: Command) -> Result<(), Failure> {
    match command {
        Command::Render { scene, output: png, linear, stats, adapter } => {
            let mut phases = Phases::default();
            let (name, prepared) = read_scene(&scene, &mut phases)?;
            for out in std::iter::once(&png).chain(&linear).chain(&stats) {
                check_writable(out)?;
            }
            let gpu = phases.time("device", || gpu::Gpu::new(adapter.as_deref()))?;
            eprintln!("footprint: rendering {name} on {} ({:?})", gpu.info.name, gpu.info.backend);
            let frame = render::render(&name, &gpu, &prepared, &mut phases)?;
            let mut outs = output::AtomicOutputs::default();
            phases.time("encode", || -> Result<(), Failure> {
                let srgb = output::encode_srgb8(&frame.linear);
                outs.add(&png, output::png_bytes(frame.width, frame.height, &srgb).map_err(Failure::Device)?);
                if let Some(path) = &linear {
                    outs.add(path, output::npy_bytes(frame.width, frame.height, &frame.linear));
                }
                Ok(())
            })?;
            if let Some(path) = &stats {
                let mut s = frame.stats;
                s["scene"] = serde_json::json!(name);
                s["size"] = serde_json::json!([frame.width, frame.height]);
                s["phases_ms"] = phases.to_json();
                outs.add(path, serde_json::to_vec_pretty(&s).expect("stats serialise"));
            }
            outs.commit().map_err(|e| Failure::bad(&png.display().to_string(), "", e))
        }
        Command::Validate { scene } => {
            let (name, _) = read_scene(&scene, &mut Phases::default())?;
            eprintln!("{name}: ok");
            Ok(())
        }
        Command::Info { json, adapter } => {
            let info = gpu::info_json(adapter.as_deref())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&info).expect("info serialises"));
            } else {
                let a = &info["adapter"];
                println!("adapter: {} ({}, {})", a["name"].as_str().unwrap_or("?"), a["backend"].as_str().unwrap_or("?"), a["driver_info"].as_str().unwrap_or(""));
                println!("features: {}", info["features"]);
                println!("limits: {}", info["limits"]);
            }
            Ok(())
        }
        Command::Schema => {
            println!("{}", serde_json::to_string_pretty(&scene::json_schema()).expect("schema serialises"));
            Ok(())
        }
    }
}

/// Read, parse, check and load a scene (`-` is standard input; its files resolve from the
/// working directory).
fn read_scene(path: &Path, phases: &mut Phases) -> Result<(String, render::Prepared), Failure> {
    let name = path.display().to_string();
    let (text, base_dir) = phases.time("parse", || -> Result<_, Failure> {
        let text = if name == "-" {
            std::io::read_to_string(std::io::stdin()).map_err(|e| Failure::bad(&name, "", format!("cannot read standard input: {e}")))?
        } else {
            std::fs::read_to_string(path).map_err(|e| Failure::bad(&name, "", format!("cannot read the scene: {e}")))?
        };
        let base = if name == "-" { PathBuf::from(".") } else { path.parent().map(Path::to_owned).unwrap_or_default() };
        Ok((text, base))
    })?;
    let scene = phases.time("parse", || load::parse(&name, &text))?;
    let prepared = phases.time("load", || render::prepare(&name, scene, &base_dir))?;
    Ok((name, prepared))
}

/// An output's folder must exist before we spend time rendering.
fn check_writable(path: &Path) -> Result<(), Failure> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Failure::bad(&path.display().to_string(), "", format!("the folder {} does not exist", dir.display())));
    }
    if path.is_dir() {
        return Err(Failure::bad(&path.display().to_string(), "", "is a folder".to_string()));
    }
    Ok(())
}
