//! Any bytes as a glTF 2.0 file (`.gltf` JSON or `.glb`): container, document, buffers, the
//! scene it becomes, every primitive and image must load or fail with pointered problems, never
//! panic (see `footprint_cpu::fuzz_gltf`). External URIs resolve from fuzz/files/.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    footprint_cpu::fuzz_gltf(data, &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("files"));
});
