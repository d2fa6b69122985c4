//! Every limit that protects the machine, in one place (the README's "Limits" section lists
//! them). Each is enforced before the work it bounds starts, with a bad-input error (exit 2)
//! that names the JSON pointer of the value responsible.
//!
//! The GPU memory budget that `MAX_GPU_BYTES` bounds is estimated from the scene in
//! `footprint_cpu::budget`.

/// Largest texture or output side we accept before asking the device (wgpu's downlevel
/// guarantee is 2048, lavapipe offers 16384; the device's own limit is checked when rendering).
pub const MAX_DIMENSION: u32 = 16384;
/// Lights the shader's uniform block holds.
pub const MAX_LIGHTS: usize = 8;
/// Projectors a scene may have (each is a varying and a layer of the projector textures).
pub const MAX_PROJECTORS: usize = 4;
/// The largest shadow map side.
pub const MAX_SHADOW_RESOLUTION: u32 = 4096;
/// Tessellation limit per mesh parameter (plane subdivisions, sphere/torus segments and
/// rings, cylinder segments).
pub const MAX_TESSELLATION: u32 = 2048;
/// The estimated GPU memory one scene may ask for: textures with their mip chains, the colour
/// and depth targets, the readback buffer, vertex, index and uniform buffers.
pub const MAX_GPU_BYTES: u64 = 2 << 30;
/// Largest scene JSON file (or standard input) read.
pub const MAX_SCENE_FILE_BYTES: u64 = 16 << 20;
/// Largest texture image or OBJ file read.
pub const MAX_ASSET_FILE_BYTES: u64 = 256 << 20;
/// Samples per pixel side of the `reference` sampler method (so up to 64² = 4096 a pixel).
pub const MAX_REFERENCE_SAMPLES: u32 = 64;
/// Bilinear samples the `reference` method may take in one frame: output pixels ×
/// `reference_samples`² (2048² pixels at 16² samples is 2^30). Lavapipe on this project's
/// 2-core machines takes about 180 million a second, so about 12 s a frame at the limit.
pub const MAX_REFERENCE_SAMPLE_WORK: u64 = 1 << 31;
/// Frames one service request may draw and time (`"frames"`; each needs two timestamp
/// queries).
pub const MAX_FRAMES: u32 = 1000;
/// Texture slots of a material's `textures` (the shader's fixed slots in bind group 1; the
/// scene format's `texture0`... sources name them).
pub const MAX_TEXTURE_SLOTS: usize = 4;
/// Combiner stages of a material.
pub const MAX_STAGES: usize = 4;
/// Side of the targets a scene sizes itself: environment cube faces and impostor textures
/// (a 4096² cube is 768 MiB at 8 bytes a texel; the budget still applies).
pub const MAX_PASS_TARGET_SIDE: u32 = 4096;
/// The longest side of a 3D texture: the `max_texture_dimension_3d` every WebGPU device
/// offers (the engine checks its own device's limit too).
pub const MAX_VOLUME_SIDE: u32 = 2048;
/// Octaves of the value-noise procedural texture.
pub const MAX_NOISE_OCTAVES: u32 = 16;
/// Largest baked atlas side (a 4096² f32 RGBA light map is 256 MiB on the CPU).
pub const MAX_BAKE_SIZE: u32 = 4096;
/// Most paths or rays per texel or vertex of a bake.
pub const MAX_BAKE_SAMPLES: u32 = 16384;
/// Most indirect bounces of a light-map bake.
pub const MAX_BAKE_BOUNCES: u32 = 16;
/// Most texels of padding around a chart.
pub const MAX_BAKE_PADDING: u32 = 64;
/// Supersampling's most samples per pixel side (8 × 8, the antialiasing reference).
pub const MAX_SSAA_FACTOR: u32 = 8;

/// Read a file that the scene names, refusing what is not a regular file (a folder, a FIFO
/// that would block forever, `/dev/zero` that would never end) and what is larger than `max`.
pub fn read_regular_file(path: &std::path::Path, max: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let len = check_regular_file(path, max)?;
    let mut bytes = Vec::with_capacity(len as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(max + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if bytes.len() as u64 > max {
        return Err(format!("{} is larger than {} bytes ({}), the most that is read", path.display(), max, human(max)));
    }
    Ok(bytes)
}

/// The size of a file that may be opened: a regular file (not a folder, a FIFO or a device)
/// of at most `max` bytes.
pub fn check_regular_file(path: &std::path::Path, max: u64) -> Result<u64, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if meta.is_dir() {
        return Err(format!("cannot read {}: it is a folder, not a file", path.display()));
    }
    if !meta.is_file() {
        return Err(format!("cannot read {}: not a regular file (a FIFO, socket or device)", path.display()));
    }
    if meta.len() > max {
        return Err(format!("{} is {} bytes; at most {} ({}) are read", path.display(), meta.len(), max, human(max)));
    }
    Ok(meta.len())
}

/// Bytes as a short human-readable size.
pub fn human(bytes: u64) -> String {
    const UNITS: [(&str, u64); 3] = [("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)];
    for (unit, size) in UNITS {
        if bytes >= size {
            return format!("{:.1} {unit}", bytes as f64 / size as f64);
        }
    }
    format!("{bytes} B")
}

/// Every light and projector may cast a shadow, each into one layer of the shadow-map array.
pub const SHADOW_SLOTS: usize = MAX_LIGHTS + MAX_PROJECTORS;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_that_are_not_regular_are_refused_without_reading() {
        // /dev/zero never ends: reading it would fill the memory.
        let e = read_regular_file(std::path::Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let e = read_regular_file(&std::env::temp_dir(), 1 << 20).unwrap_err();
        assert!(e.contains("folder"), "{e}");
        let dir = std::env::temp_dir().join(format!("footprint-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("big.bin");
        std::fs::write(&f, vec![0u8; 100]).unwrap();
        assert!(read_regular_file(&f, 99).unwrap_err().contains("at most 99"));
        assert_eq!(read_regular_file(&f, 100).unwrap().len(), 100);
        std::fs::remove_dir_all(&dir).ok();
    }
}
