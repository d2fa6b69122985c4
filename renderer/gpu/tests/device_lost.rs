//! A device lost during a request ends that request with a device error that says so (exit 3
//! in the program), and every later request on the same device fails the same way instead of
//! hanging or panicking. Needs a Vulkan adapter (lavapipe in CI).

use footprint_cpu::prepare::{self, ImageCache, Phases};
use footprint_gpu::device;
use footprint_gpu::engine::Engine;
use footprint_scene::error::Failure;
use std::path::Path;

const SCENE: &str = r#"{
    "output": {"width": 16, "height": 16},
    "camera": {"eye": [0, 1, 2], "target": [0, 0, 0]},
    "textures": {"c": {"procedural": {"checker": {"size": [8, 8], "cell": 2}}}},
    "samplers": {"s": {"mag_filter": "linear"}},
    "materials": {"m": {"base_color_texture": {"texture": "c", "sampler": "s"}}},
    "lights": [{"type": "directional", "direction": [0, -1, 0]}],
    "objects": [{"mesh": {"cube": {}}, "material": "m"}]
}"#;

fn prepared() -> prepare::Prepared {
    let scene = footprint_scene::check::parse("lost.json", SCENE).expect("the scene is valid");
    prepare::prepare("lost.json", scene, Path::new("."), &mut ImageCache::default()).expect("the scene loads")
}

#[test]
fn a_lost_device_fails_the_request_and_every_later_one() {
    // As the program does: keep Mesa's window-system probe quiet on machines without a display.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let gpu = device::Gpu::new(None).expect("a Vulkan adapter (install mesa-vulkan-drivers)");
    let mut engine = Engine::new(gpu);
    let p = prepared();
    // The same device renders fine first.
    let ok = engine.render("lost.json", &p, &mut Phases::default(), 1).expect("a healthy device renders");
    assert_eq!((ok.width, ok.height), (16, 16));
    assert!(engine.gpu.lost().is_none());

    engine.gpu.device.destroy();
    for attempt in 0..2 {
        match engine.render("lost.json", &p, &mut Phases::default(), 1) {
            Err(Failure::Device(m)) => assert!(m.contains("was lost"), "attempt {attempt}: {m}"),
            Err(other) => panic!("attempt {attempt}: expected a device failure, got {other}"),
            Ok(_) => panic!("attempt {attempt}: rendered on a destroyed device"),
        }
    }
    assert!(engine.gpu.lost().is_some_and(|f| f.exit_code() == 3));
}
