//! Writing results: the 8-bit sRGB PNG, the linear float image as .npy, the stats JSON, each
//! written under a temporary name and renamed when complete, so a failure never leaves a
//! partial file or destroys an existing one.

use crate::image::{linear_to_srgb, to_unorm8};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The 8-bit sRGB encoding of a linear RGBA image (alpha stays linear).
///
/// The frame comes from an rgba16float target, so every value is a half float: the encoding
/// is `encode_srgb8_half` of each value's half-float bits.
pub fn encode_srgb8(linear: &[f32]) -> Vec<u8> {
    debug_assert!(linear.iter().all(|&v| half::f16::from_f32(v).to_f32() == v || v.is_nan()), "not a half-float frame");
    let bits: Vec<u16> = linear.iter().map(|&v| half::f16::from_f32(v).to_bits()).collect();
    encode_srgb8_half(&bits)
}

/// The 8-bit sRGB encoding of an RGBA image of half floats (their IEEE bits, as the
/// rgba16float target is read back; alpha stays linear): a table over all 65536 half floats
/// gives exactly `to_unorm8(linear_to_srgb(v))` at one lookup per channel, with no float
/// conversion on the way (the repeat render's largest CPU cost otherwise).
pub fn encode_srgb8_half(texels: &[u16]) -> Vec<u8> {
    // Arrays of exactly 65536 entries: a u16 index needs no bounds check.
    type Table = Box<[u8; 1 << 16]>;
    static TABLES: std::sync::OnceLock<(Table, Table)> = std::sync::OnceLock::new();
    let (colour, alpha) = TABLES.get_or_init(|| {
        let value = |bits: usize| half::f16::from_bits(bits as u16).to_f32();
        (Box::new(std::array::from_fn(|b| to_unorm8(linear_to_srgb(value(b))))), Box::new(std::array::from_fn(|b| to_unorm8(value(b)))))
    });
    // Extended from an iterator of exact length: no zeroing pass before the lookups (about a
    // tenth faster at 384² than writing into a zeroed buffer).
    let (pixels, _) = texels.as_chunks::<4>();
    let mut out = Vec::with_capacity(pixels.len() * 4);
    out.extend(pixels.iter().flat_map(|p| [colour[p[0] as usize], colour[p[1] as usize], colour[p[2] as usize], alpha[p[3] as usize]]));
    out
}

/// Half floats (their IEEE bits) as f32, each exactly its half float: the linear image of a
/// frame read back from its rgba16float target (the slice conversion uses the CPU's F16C
/// instructions where it has them).
pub fn half_to_linear(texels: &[u16]) -> Vec<f32> {
    use half::slice::{HalfBitsSliceExt, HalfFloatSliceExt};
    let mut linear = vec![0f32; texels.len()];
    texels.reinterpret_cast::<half::f16>().convert_to_f32_slice(&mut linear);
    linear
}

/// The 8-bit picture of a frame that every front end writes (the PNG, the binding's array):
/// sRGB for a shaded or texcoords view, the false colour of λ for the lod view; from the
/// frame's half-float texels as read back.
pub fn picture_rgba8(view: footprint_scene::OutputView, texels: &[u16]) -> Vec<u8> {
    match view {
        footprint_scene::OutputView::Lod => lod_false_colour(&half_to_linear(texels)),
        _ => encode_srgb8_half(texels),
    }
}

/// The range of λ that `lod_false_colour` spreads over its hues: below it blue, above it red.
pub const LOD_COLOUR_RANGE: (f32, f32) = (-2.0, 10.0);

/// The PNG of `output.view: lod`: λ (red of the linear image) in false colour, the hue falling
/// from 240° (blue, λ ≤ −2: magnified) to 0° (red, λ ≥ 10) linearly in λ, full saturation and
/// value, written as the sRGB bytes of that colour; a pixel with alpha 0 (nothing measured) is
/// grey 64. The report draws the legend from the same formula.
pub fn lod_false_colour(linear: &[f32]) -> Vec<u8> {
    let (lo, hi) = LOD_COLOUR_RANGE;
    linear
        .chunks_exact(4)
        .flat_map(|p| {
            if p[3] <= 0.0 {
                return [64, 64, 64, 255];
            }
            let t = if p[0].is_nan() { 0.0 } else { ((p[0] - lo) / (hi - lo)).clamp(0.0, 1.0) };
            let [r, g, b] = hsv_rgb(240.0 * (1.0 - t));
            [r, g, b, 255]
        })
        .collect()
}

/// A hue (degrees) at full saturation and value as 8-bit RGB.
fn hsv_rgb(hue: f32) -> [u8; 3] {
    let h = hue / 60.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [to_unorm8(r), to_unorm8(g), to_unorm8(b)]
}

pub fn png_bytes(width: u32, height: u32, rgba8: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    image::ImageEncoder::write_image(encoder, rgba8, width, height, image::ExtendedColorType::Rgba8).map_err(|e| e.to_string())?;
    Ok(out)
}

/// A little-endian float32 NumPy array of shape (height, width, 4), format version 1.0.
pub fn npy_bytes(width: u32, height: u32, data: &[f32]) -> Vec<u8> {
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({height}, {width}, 4), }}");
    // Magic (6) + version (2) + length (2) + header + '\n' is padded to a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Temporary files that exist right now, for the signal handler to remove.
static STAGED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn staged() -> MutexGuard<'static, Vec<PathBuf>> {
    STAGED.lock().unwrap_or_else(|p| p.into_inner())
}

/// On SIGINT, SIGTERM or SIGHUP: remove every temporary output file, say so in one line and
/// exit with 128 + the signal number (130, 143, 129). Outputs are only touched by the
/// renames at the end of `AtomicOutputs::commit`, which hold the same lock as the handler,
/// so an interrupted run leaves either every output as it was, or (interrupted during the
/// renames, which take microseconds) every output complete.
pub fn install_signal_cleanup() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new().name("footprint-signals".into()).spawn(move || {
        if let Some(sig) = signals.forever().next() {
            // Held until the process is gone: no temporary file can be created after this.
            let files = staged();
            for tmp in files.iter() {
                let _ = std::fs::remove_file(tmp);
            }
            let name = match sig {
                SIGINT => "SIGINT",
                SIGTERM => "SIGTERM",
                _ => "SIGHUP",
            };
            if files.is_empty() {
                eprintln!("footprint: interrupted by {name}; no output was being written");
            } else {
                eprintln!(
                    "footprint: interrupted by {name} while writing outputs: the temporary files were removed and no output was changed"
                );
            }
            // _exit: no atexit handlers, which could run the driver's destructors under its
            // own running threads.
            signal_hook::low_level::exit(128 + sig);
        }
    })?;
    Ok(())
}

/// Files to be written together: all are written to temporary names first, then renamed, so
/// either every output appears complete or none is touched.
#[derive(Default)]
pub struct AtomicOutputs(Vec<(PathBuf, Vec<u8>)>);

impl AtomicOutputs {
    pub fn add(&mut self, path: &Path, bytes: Vec<u8>) {
        self.0.push((path.to_owned(), bytes));
    }

    pub fn commit(self) -> Result<(), String> {
        let mut staged_here: Vec<(PathBuf, PathBuf)> = Vec::new();
        let cleanup = |files: &[(PathBuf, PathBuf)], registry: &mut Vec<PathBuf>| {
            for (t, _) in files {
                drop(std::fs::remove_file(t));
                registry.retain(|r| r != t);
            }
        };
        for (i, (path, bytes)) in self.0.iter().enumerate() {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let tmp = path.with_file_name(format!(".{name}.tmp-{}-{i}", std::process::id()));
            // Created and registered under the handler's lock, so the handler never misses one.
            let file = {
                let mut registry = staged();
                let f = std::fs::File::create(&tmp);
                if f.is_ok() {
                    registry.push(tmp.clone());
                }
                f
            };
            let written = file.and_then(|mut f| {
                f.write_all(bytes)?;
                f.sync_all()
            });
            if let Err(e) = written {
                let mut registry = staged();
                cleanup(&[(tmp, path.clone())], &mut registry);
                cleanup(&staged_here, &mut registry);
                return Err(format!("cannot write {}: {e}", path.display()));
            }
            staged_here.push((tmp, path.clone()));
        }
        let mut registry = staged();
        for (i, (tmp, path)) in staged_here.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, path) {
                cleanup(&staged_here[i..], &mut registry);
                return Err(format!("cannot write {}: {e}", path.display()));
            }
        }
        registry.retain(|r| !staged_here.iter().any(|(t, _)| t == r));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_srgb_table_matches_the_transfer_function_for_every_half_float() {
        let values: Vec<f32> = (0..=u16::MAX).map(|b| half::f16::from_bits(b).to_f32()).filter(|v| !v.is_nan()).collect();
        let rgba: Vec<f32> = values.iter().flat_map(|&v| [v, v, v, v]).collect();
        let enc = encode_srgb8(&rgba);
        for (v, px) in values.iter().zip(enc.chunks_exact(4)) {
            assert_eq!(
                px,
                [to_unorm8(linear_to_srgb(*v)), to_unorm8(linear_to_srgb(*v)), to_unorm8(linear_to_srgb(*v)), to_unorm8(*v)],
                "at {v}"
            );
        }
    }

    #[test]
    fn the_half_encoding_is_the_transfer_function_for_every_half_float() {
        // Every half float, NaNs and infinities included, in each channel position.
        let bits: Vec<u16> = (0..=u16::MAX).flat_map(|b| [b, b, b, b]).collect();
        let enc = encode_srgb8_half(&bits);
        for (b, px) in (0..=u16::MAX).zip(enc.chunks_exact(4)) {
            let v = half::f16::from_bits(b).to_f32();
            let c = to_unorm8(linear_to_srgb(v));
            assert_eq!(px, [c, c, c, to_unorm8(v)], "at half bits {b:#06x} ({v})");
        }
        // And the f32 entry point agrees with it on every half float (the frame's values).
        assert_eq!(encode_srgb8(&half_to_linear(&bits)), enc);
    }

    #[test]
    fn half_to_linear_is_each_half_float_exactly() {
        let bits: Vec<u16> = (0..=u16::MAX).collect();
        let linear = half_to_linear(&bits);
        for (&b, v) in bits.iter().zip(&linear) {
            assert_eq!(v.to_bits(), half::f16::from_bits(b).to_f32().to_bits(), "at half bits {b:#06x}");
        }
    }

    #[test]
    fn npy_header_is_aligned_and_describes_the_shape() {
        let b = npy_bytes(3, 2, &[0.5; 24]);
        let header_len = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        let header = std::str::from_utf8(&b[10..10 + header_len]).unwrap();
        assert!(header.contains("'shape': (2, 3, 4)"), "{header}");
        assert_eq!(b.len(), 10 + header_len + 24 * 4);
        assert_eq!(&b[10 + header_len..][..4], &0.5f32.to_le_bytes());
    }

    #[test]
    fn failed_commit_leaves_existing_files_alone() {
        let dir = std::env::temp_dir().join(format!("footprint-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let keep = dir.join("keep.png");
        std::fs::write(&keep, b"old").unwrap();
        let mut outs = AtomicOutputs::default();
        outs.add(&keep, b"new".to_vec());
        outs.add(&dir.join("missing-dir").join("x.npy"), b"x".to_vec());
        assert!(outs.commit().is_err());
        assert_eq!(std::fs::read(&keep).unwrap(), b"old");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("keep.png")], "no temporary file is left");
        assert!(staged().is_empty(), "the signal handler has nothing left to remove");
        std::fs::remove_dir_all(&dir).ok();
    }
}
