//! `bc1-ispc W H IN.rgba OUT.bc1 MIN_TIME`: ISPC's BC1 encoder (Intel's ISPC Texture
//! Compressor, through the intel_tex_2 crate) on a W×H RGBA8 image whose sides are multiples
//! of 4, timed like `footprint bc1 bench`'s one-thread figure: at least 3 runs and at least
//! MIN_TIME seconds. Writes the blocks of the last run to OUT.bc1 and prints JSON with the
//! sorted wall times of the runs. A separate program so that the renderer does not depend on
//! the peer (nor on the C++ runtime its prebuilt objects need).

use std::process::ExitCode;
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("bc1-ispc: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(args: &[String]) -> Result<String, String> {
    let [w, h, input, output, min_time] = args else {
        return Err("usage: bc1-ispc W H IN.rgba OUT.bc1 MIN_TIME".into());
    };
    let number = |s: &str, what: &str| s.parse::<u32>().map_err(|e| format!("{what} {s:?}: {e}"));
    let (width, height) = (number(w, "width")?, number(h, "height")?);
    if width % 4 != 0 || height % 4 != 0 || width == 0 || height == 0 {
        return Err(format!("{width}×{height}: the sides must be positive multiples of 4"));
    }
    let min_time: f64 = min_time.parse().map_err(|e| format!("min time {min_time:?}: {e}"))?;
    let data = std::fs::read(input).map_err(|e| format!("{input}: {e}"))?;
    let expected = width as usize * height as usize * 4;
    if data.len() != expected {
        return Err(format!("{input}: {} bytes; a {width}×{height} RGBA8 image has {expected}", data.len()));
    }
    let surface = intel_tex_2::RgbaSurface { data: &data, width, height, stride: width * 4 };
    let mut blocks = vec![0u8; intel_tex_2::bc1::calc_output_size(width, height)];
    let mut walls = Vec::new();
    let start = Instant::now();
    while walls.len() < 3 || start.elapsed() < Duration::from_secs_f64(min_time) {
        let t = Instant::now();
        intel_tex_2::bc1::compress_blocks_into(&surface, &mut blocks);
        walls.push(t.elapsed().as_secs_f64());
    }
    walls.sort_by(f64::total_cmp);
    std::fs::write(output, &blocks).map_err(|e| format!("{output}: {e}"))?;
    let list = walls.iter().map(|s| format!("{s:e}")).collect::<Vec<_>>().join(", ");
    Ok(format!("{{\"width\": {width}, \"height\": {height}, \"walls_s\": [{list}]}}"))
}
