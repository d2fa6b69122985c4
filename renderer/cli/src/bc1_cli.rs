//! `footprint bc1`: encode images to BC1 DDS files, decode them (with the specification's
//! decoder or the GPU's), and measure the encoder.

use crate::job::Outputs;
use clap::Subcommand;
use footprint_cpu::bc1;
use footprint_cpu::bc1::dds;
use footprint_cpu::image::{self, Rgba8};
use footprint_cpu::output;
use footprint_gpu::device;
use footprint_gpu::techniques::bc1 as bc1_gpu;
use footprint_scene::error::Failure;
use footprint_scene::{Bc1Mode, MipKernel};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Subcommand)]
pub enum Bc1Command {
    /// Encode a PNG or JPEG to a DDS file of BC1 (DXT1) blocks.
    Encode {
        input: PathBuf,
        /// Output DDS file.
        #[arg(short, long)]
        output: PathBuf,
        /// The encoder: fast or hq.
        #[arg(long, default_value = "fast", value_parser = parse_mode)]
        mode: Bc1Mode,
        /// Store the whole mip chain (built in linear light, then each level encoded).
        #[arg(long)]
        mips: bool,
        /// The texels are linear data, not sRGB: --mips averages them as they are, and the file
        /// declares BC1_UNORM (DX10 header) instead of BC1_UNORM_SRGB.
        #[arg(long)]
        linear: bool,
        /// Encoder threads (default: every core).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: Option<u32>,
    },
    /// Decode one level of a BC1 DDS file to an RGBA PNG.
    Decode {
        input: PathBuf,
        /// Output PNG.
        #[arg(short, long)]
        output: PathBuf,
        /// Decode with the GPU's texture unit instead of the specification's decoder.
        #[arg(long)]
        gpu: bool,
        /// With --gpu: the adapter whose name contains this (overrides WGPU_ADAPTER_NAME).
        #[arg(long)]
        adapter: Option<String>,
        /// The mip level to decode.
        #[arg(long, default_value_t = 0)]
        level: u32,
    },
    /// Measure the encoder on images: MPix/s on one thread and on all, and PSNR, as JSON.
    Bench {
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// The encoder: fast or hq.
        #[arg(long, default_value = "fast", value_parser = parse_mode)]
        mode: Bc1Mode,
        /// Threads of the "all threads" measurement (default: every core).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: Option<u32>,
        /// Seconds to keep encoding each image for each thread count (at least 3 runs).
        #[arg(long, default_value_t = 0.5)]
        min_time: f64,
        /// Also write each image's encoding to this folder as STEM.dds.
        #[arg(long)]
        dds_dir: Option<PathBuf>,
    },
}

/// A BC1 mode by its scene-format name (the one definition is `scene::Bc1Mode`).
fn parse_mode(s: &str) -> Result<Bc1Mode, String> {
    serde_json::from_value(serde_json::Value::String(s.to_owned())).map_err(|e| e.to_string())
}

pub fn run(command: Bc1Command) -> Result<(), Failure> {
    match command {
        Bc1Command::Encode { input, output: out, mode, mips, linear, threads } => {
            check_writable(&out)?;
            let img = read_image(&input)?;
            let levels = if mips { image::mips::mip_chain(&img, !linear, MipKernel::Box) } else { vec![img.clone()] };
            let t = Instant::now();
            let blocks = bc1::encode_levels(&levels, mode, threads.map_or_else(bc1::default_threads, |n| n as usize));
            let ms = t.elapsed().as_secs_f64() * 1000.0;
            let block_bytes: usize = blocks.iter().map(Vec::len).sum();
            let bytes = dds::write(&dds::Bc1Dds { width: img.width, height: img.height, levels: blocks, srgb: Some(!linear) });
            let rgba8: usize = levels.iter().map(|l| l.texels.len()).sum();
            eprintln!(
                "footprint: {} ({}×{}, {} level{}) → {}: {} bytes of blocks (RGBA8: {rgba8}), {mode:?} in {ms:.1} ms",
                input.display(),
                img.width,
                img.height,
                levels.len(),
                if levels.len() == 1 { "" } else { "s" },
                out.display(),
                block_bytes
            );
            commit(&out, bytes)
        }
        Bc1Command::Decode { input, output: out, gpu, adapter, level } => {
            check_writable(&out)?;
            let name = input.display().to_string();
            let bytes = std::fs::read(&input).map_err(|e| Failure::bad(&name, "", format!("cannot read: {e}")))?;
            let file = dds::read(&bytes).map_err(|e| Failure::bad(&name, "", e))?;
            let Some(blocks) = file.levels.get(level as usize) else {
                return Err(Failure::bad(&name, "", format!("has {} mip level(s); there is no level {level}", file.levels.len())));
            };
            let (w, h) = image::mips::level_size(file.width, file.height, level);
            let img = if gpu {
                let g = device::Gpu::new(adapter.as_deref())?;
                eprintln!("footprint: decoding {name} on {} ({:?})", g.info.name, g.info.backend);
                bc1_gpu::decode(&g, w, h, blocks)?
            } else {
                bc1::decode_image(w, h, blocks).map_err(|e| Failure::bad(&name, "", e))?
            };
            commit(&out, output::png_bytes(w, h, &img.texels).map_err(Failure::Device)?)
        }
        Bc1Command::Bench { inputs, mode, threads, min_time, dds_dir } => {
            if let Some(dir) = &dds_dir {
                check_writable(&dir.join("x.dds"))?;
            }
            let all = threads.map_or_else(bc1::default_threads, |n| n as usize);
            let mut images = Vec::new();
            let mut outs = output::AtomicOutputs::default();
            for input in &inputs {
                let img = read_image(input)?;
                let blocks = bc1::encode_image(&img, mode, all);
                let decoded = bc1::decode_image(img.width, img.height, &blocks).map_err(Failure::Device)?;
                let mpix = img.width as f64 * img.height as f64 / 1e6;
                // Wall time, median and best run; on one thread also the thread's CPU time,
                // which other processes on a shared machine disturb less.
                let timing = |n: usize| {
                    let (runs, cpu) = time_runs(min_time, || drop(bc1::encode_image(&img, mode, n)));
                    let median = runs[runs.len() / 2];
                    let mut t = serde_json::json!({
                        "threads": n, "runs": runs.len(), "median_s": median, "best_s": runs[0],
                        "mpix_per_s": mpix / median, "best_mpix_per_s": mpix / runs[0],
                    });
                    if n == 1 && cpu[0] > 0.0 {
                        t["cpu_median_s"] = serde_json::json!(cpu[cpu.len() / 2]);
                        t["cpu_best_s"] = serde_json::json!(cpu[0]);
                        t["cpu_mpix_per_s"] = serde_json::json!(mpix / cpu[cpu.len() / 2]);
                        t["cpu_best_mpix_per_s"] = serde_json::json!(mpix / cpu[0]);
                    }
                    t
                };
                let mut entry = serde_json::json!({
                    "file": input.display().to_string(), "width": img.width, "height": img.height, "mpix": mpix,
                    "psnr_db": bc1::psnr_rgb(&img, &decoded),
                    "one_thread": timing(1), "all_threads": timing(all),
                });
                if let Some(dir) = &dds_dir {
                    let stem = input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                    let path = dir.join(format!("{stem}.dds"));
                    entry["dds"] = serde_json::json!(path.display().to_string());
                    outs.add(&path, dds::write(&dds::Bc1Dds { width: img.width, height: img.height, levels: vec![blocks], srgb: None }));
                }
                images.push(entry);
            }
            let dir = dds_dir.as_deref().unwrap_or(Path::new("."));
            outs.commit().map_err(|e| Failure::bad(&dir.display().to_string(), "", e))?;
            let report = serde_json::json!({"encoder": "footprint", "mode": mode, "threads": all, "images": images});
            println!("{}", serde_json::to_string_pretty(&report).expect("report serialises"));
            Ok(())
        }
    }
}

/// Run `f` at least 3 times and for at least `min_time` seconds; the sorted wall times of the
/// runs, and the sorted CPU times of the calling thread.
fn time_runs(min_time: f64, mut f: impl FnMut()) -> (Vec<f64>, Vec<f64>) {
    let start = Instant::now();
    let (mut runs, mut cpu) = (Vec::new(), Vec::new());
    while runs.len() < 3 || start.elapsed().as_secs_f64() < min_time {
        let (t, c) = (Instant::now(), thread_cpu_seconds());
        f();
        runs.push(t.elapsed().as_secs_f64());
        cpu.push(thread_cpu_seconds() - c);
    }
    runs.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (runs, cpu)
}

/// CPU time of the calling thread, in seconds (0 where the platform cannot say).
fn thread_cpu_seconds() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: clock_gettime writes one timespec, which lives on this stack.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    0.0
}

fn read_image(path: &Path) -> Result<Rgba8, Failure> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Failure::bad(&name, "", format!("cannot read: {e}")))?;
    image::decode_image(&bytes).map_err(|e| Failure::bad(&name, "", format!("cannot decode: {e}")))
}

/// Write one output atomically.
fn commit(path: &Path, bytes: Vec<u8>) -> Result<(), Failure> {
    let mut outs = output::AtomicOutputs::default();
    outs.add(path, bytes);
    outs.commit().map_err(|e| Failure::bad(&path.display().to_string(), "", e))
}

/// An output's folder must exist before any work is done.
fn check_writable(path: &Path) -> Result<(), Failure> {
    Outputs { png: Some(path.to_owned()), ..Default::default() }.check()
}
