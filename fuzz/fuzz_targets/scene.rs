//! Any bytes as a scene: parse, check and load (no GPU) must never panic, and every failure
//! must be a bad-input report with JSON pointers (see `footprint_cpu::fuzz_scene`). The files a
//! scene names resolve from fuzz/files/ (good and broken textures and OBJ files).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    footprint_cpu::fuzz_scene(data, &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("files"));
});
