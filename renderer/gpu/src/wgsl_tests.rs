//! Every WGSL file parses and validates with naga, without a GPU; so does each shader the
//! engine assembles from them.

fn validate(name: &str, source: &str) {
    let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
}

/// Files that are only a part of an assembled shader (they use generated constants or another
/// file's functions); the assembled shaders are validated below.
const PARTS: &[&str] = &[
    "scene.wgsl",
    "lod_view.wgsl",
    "filtering.wgsl",
    "multipass.wgsl",
    "post.wgsl",
    "downsample.wgsl",
    "fxaa.wgsl",
    "mlaa.wgsl",
    "coverage_probe.wgsl",
    "texgen.wgsl",
    "texgen_off.wgsl",
    "texgen_fragment.wgsl",
    "texgen_vertex_only.wgsl",
    "volume.wgsl",
    "shadow.wgsl",
    "projection_off.wgsl",
    "projectors.wgsl",
    "projectors_off.wgsl",
    "bake.wgsl",
    "bake_off.wgsl",
];

#[test]
fn every_wgsl_file_parses_and_validates() {
    // wgsl/<technique>/*.wgsl: one folder per technique.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../wgsl");
    let (mut checked, mut parts) = (0, 0);
    for folder in std::fs::read_dir(&dir).expect("wgsl/ exists") {
        let folder = folder.unwrap().path();
        assert!(folder.is_dir(), "{} is not in a technique folder", folder.display());
        for entry in std::fs::read_dir(&folder).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.extension().is_some_and(|e| e == "wgsl") {
                if PARTS.contains(&name.as_str()) {
                    parts += 1;
                } else {
                    validate(&name, &std::fs::read_to_string(&path).unwrap());
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 0, "no WGSL files found in {}", dir.display());
    assert_eq!(parts, PARTS.len(), "every part listed is found in a technique folder");
}

#[test]
fn the_assembled_scene_shader_validates() {
    validate("filtering.wgsl + scene.wgsl", &crate::engine::shader::scene_shader_source());
}

#[test]
fn the_assembled_post_process_shaders_validate() {
    use crate::techniques::antialiasing::*;
    for (name, pass) in [
        ("downsample.wgsl", DOWNSAMPLE_WGSL),
        ("fxaa.wgsl", FXAA_WGSL),
        ("mlaa.wgsl", MLAA_WGSL),
        ("coverage_probe.wgsl", COVERAGE_PROBE_WGSL),
    ] {
        validate(&format!("post.wgsl + {name}"), &post_shader_source(pass));
    }
}

#[test]
fn the_scene_shader_validates_with_every_combination_of_texgen_projection_and_bake() {
    use footprint_cpu::plan::{ProjectionVariant, TexgenVariant};
    for texgen in [TexgenVariant::Off, TexgenVariant::PerVertex, TexgenVariant::PerFragment, TexgenVariant::StageSlots] {
        for projection in [ProjectionVariant::Off, ProjectionVariant::Shadows, ProjectionVariant::Projectors] {
            for baked in [false, true] {
                let name = format!("scene shader texgen={texgen:?} projection={projection:?} baked={baked}");
                validate(&name, &crate::engine::shader::scene_shader_source_for(texgen, projection, baked));
            }
        }
    }
}

#[test]
fn generated_constants_follow_the_enums() {
    let c = footprint_scene::wgsl_constants();
    assert!(c.contains("const ADDRESS_REPEAT: u32 = 0u;") && c.contains("const ADDRESS_CLAMP_TO_BORDER: u32 = 3u;"), "{c}");
    assert!(c.contains("const RECON_GAUSSIAN: u32 = 3u;") && c.contains("const LIGHT_SPOT: u32 = 2u;"), "{c}");
    assert!(c.contains(&format!("const MAX_LIGHTS: u32 = {}u;", footprint_scene::limits::MAX_LIGHTS)));
    assert!(c.contains("const COMBINE_DOT3: u32 = 5u;") && c.contains("const SOURCE_PREVIOUS: u32 = 4u;"), "{c}");
    // The texture sources come first, one per slot: their codes are the slot numbers.
    let sources = footprint_scene::names::<footprint_scene::Source>();
    for i in 0..footprint_scene::limits::MAX_TEXTURE_SLOTS {
        assert_eq!(sources[i], format!("texture{i}"));
    }
    assert!(!sources[footprint_scene::limits::MAX_TEXTURE_SLOTS].starts_with("texture"), "{sources:?}");
    assert!(c.contains("const LIGHT_SPOT: u32 = 2u;") && !c.contains("LIGHT_PCF"), "a light's shadow filter is not a light kind: {c}");
    assert!(
        c.contains("const TEXGEN_NATURAL: u32 = 0u;") && c.contains("const TEXGEN_NORMAL_MAP: u32 = 9u;") && !c.contains("TEXGEN_WORLD"),
        "{c}"
    );
    assert!(c.contains("const SHADOW_HARDWARE_2X2: u32 = 1u;") && c.contains("const REVERSE_Q_TEST: u32 = 4u;"), "{c}");
}
