//! The checks of `objects`: the features that draw through passes of their own (mirrors,
//! environment maps, impostors), and each object's material, mesh and transform.

use super::unknown;
use crate::error::Problem;
use crate::limits::MAX_TESSELLATION;
use crate::transform::object_matrix;
use crate::*;
use glam::Vec3;

/// The features that add passes: at most one mirror, one environment-mapped object and one
/// impostor, not together, and none with antialiasing; a mirror is a plane or a quad.
pub fn check_multipass_features(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    let mirrors: Vec<usize> =
        (0..s.objects.len()).filter(|&i| s.materials.get(&s.objects[i].material).is_some_and(|m| m.mirror.is_some())).collect();
    if mirrors.len() > 1 {
        bad(
            format!("/objects/{}/material", mirrors[1]),
            format!("a second mirror (object {} is one); a scene has at most one", mirrors[0]),
        );
    }
    let shiny: Vec<usize> =
        (0..s.objects.len()).filter(|&i| s.materials.get(&s.objects[i].material).is_some_and(|m| m.environment.is_some())).collect();
    if shiny.len() > 1 {
        bad(
            format!("/objects/{}/material", shiny[1]),
            format!("a second object with an environment map (object {} has one); a scene has at most one", shiny[0]),
        );
    }
    if !shiny.is_empty() && !mirrors.is_empty() {
        bad(format!("/objects/{}/material", shiny[0]), "a scene has either a mirror or an environment-mapped object, not both".into());
    }
    let impostors: Vec<usize> = (0..s.objects.len()).filter(|&i| s.objects[i].impostor.is_some()).collect();
    if impostors.len() > 1 {
        bad(
            format!("/objects/{}/impostor", impostors[1]),
            format!("a second impostor (object {} is one); a scene has at most one", impostors[0]),
        );
    }
    for &i in &impostors {
        let imp = s.objects[i].impostor.as_ref().expect("filtered");
        if imp.size == 0 || imp.size > crate::limits::MAX_PASS_TARGET_SIDE {
            bad(format!("/objects/{i}/impostor/size"), format!("{} is outside 1..={}", imp.size, crate::limits::MAX_PASS_TARGET_SIDE));
        }
        if !mirrors.is_empty() || !shiny.is_empty() {
            bad(format!("/objects/{i}/impostor"), "a scene has an impostor, or a mirror or environment map, not both".into());
        }
        if s.materials.get(&s.objects[i].material).is_some_and(|m| m.blend.is_some()) {
            bad(format!("/objects/{i}/impostor"), "an impostor's object is opaque (its billboard is the blended one)".into());
        }
    }
    // The multipass features draw through the frame graph's own targets; antialiasing's
    // targets and passes are the main pass's alone.
    let multipass = !mirrors.is_empty() || !shiny.is_empty() || !impostors.is_empty() || s.materials.values().any(|m| m.blend.is_some());
    if multipass && !matches!(s.output.antialiasing, Antialiasing::None {}) {
        bad("/output/antialiasing".into(), "antialiasing is not combined with blending, mirrors, environment maps or impostors (they add passes with targets of their own)".into());
    }
    for &i in &mirrors {
        if !matches!(s.objects[i].mesh, Mesh::Plane { .. } | Mesh::Quad { .. }) {
            bad(format!("/objects/{i}/mesh"), "a mirror must be a plane or a quad".into());
        }
    }
}

/// Each object: a known material, a valid mesh, an invertible transform.
pub fn check_objects(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    for (i, o) in s.objects.iter().enumerate() {
        let at = format!("/objects/{i}");
        if !s.materials.contains_key(&o.material) {
            bad(format!("{at}/material"), unknown("material", &o.material, s.materials.keys()));
        }
        for (pointer, msg) in check_mesh(&o.mesh) {
            bad(format!("{at}/mesh/{}{pointer}", o.mesh.kind()), msg);
        }
        if let Err((pointer, msg)) = object_matrix(&o.transform) {
            bad(format!("{at}/transform{pointer}"), msg);
        }
    }
}

fn check_mesh(m: &Mesh) -> Vec<(String, String)> {
    let mut p = Vec::new();
    let mut positive = |name: &str, v: f32| {
        if v <= 0.0 {
            p.push((format!("/{name}"), format!("{v} must be > 0")));
        }
    };
    let mut counts: Vec<(&str, u32, u32)> = Vec::new();
    match m {
        Mesh::Plane { size, subdivisions } => {
            positive("size/0", size[0]);
            positive("size/1", size[1]);
            counts.push(("subdivisions", *subdivisions, 1));
        }
        Mesh::Quad { corners, .. } => {
            let c: Vec<Vec3> = corners.iter().map(|c| Vec3::from(*c)).collect();
            if (c[1] - c[0]).cross(c[2] - c[0]).length() < 1e-12 || (c[2] - c[0]).cross(c[3] - c[0]).length() < 1e-12 {
                p.push(("/corners".into(), "the corners span no area".into()));
            }
        }
        Mesh::Cube { size } => {
            for (i, v) in size.iter().enumerate() {
                positive(&format!("size/{i}"), *v);
            }
        }
        Mesh::Sphere { radius, segments, rings } => {
            positive("radius", *radius);
            counts.push(("segments", *segments, 3));
            counts.push(("rings", *rings, 2));
        }
        Mesh::Cylinder { radius, height, segments } => {
            positive("radius", *radius);
            positive("height", *height);
            counts.push(("segments", *segments, 3));
        }
        Mesh::Torus { major_radius, minor_radius, segments, rings } => {
            positive("major_radius", *major_radius);
            positive("minor_radius", *minor_radius);
            counts.push(("segments", *segments, 3));
            counts.push(("rings", *rings, 3));
        }
        Mesh::Obj { .. } => {}
        Mesh::Gltf { uv_set, second_uv_set, .. } => {
            if *uv_set > 1 {
                p.push(("/uv_set".into(), format!("TEXCOORD_{uv_set}: footprint reads TEXCOORD_0 and TEXCOORD_1")));
            }
            if let Some(n) = second_uv_set.filter(|&n| n > 1) {
                p.push(("/second_uv_set".into(), format!("TEXCOORD_{n}: footprint reads TEXCOORD_0 and TEXCOORD_1")));
            }
        }
    }
    for (name, v, min) in counts {
        if v < min || v > MAX_TESSELLATION {
            p.push((format!("/{name}"), format!("{v} is outside {min}..={MAX_TESSELLATION}")));
        }
    }
    p
}
