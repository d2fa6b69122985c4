//! From bytes to a checked scene: JSON parsing with paths, then every rule the types cannot
//! express, collected so that the user sees all problems at once.

mod bake;
mod lights;
mod materials;
mod objects;
mod projection;
mod samplers;
mod texture_kinds;
mod textures;

use crate::error::{pointer_token, Failure, Problem};
use crate::*;
use glam::Vec3;

// The limits live in one place, `limits.rs`; these names stay for the code that used them here.
pub use crate::limits::{
    MAX_BAKE_BOUNCES, MAX_BAKE_PADDING, MAX_BAKE_SAMPLES, MAX_BAKE_SIZE, MAX_DIMENSION, MAX_LIGHTS, MAX_NOISE_OCTAVES,
    MAX_REFERENCE_SAMPLES, MAX_REFERENCE_SAMPLE_WORK, MAX_SSAA_FACTOR, MAX_TESSELLATION,
};

/// Parse scene JSON. `file` names the source in messages.
pub fn parse(file: &str, text: &str) -> Result<Scene, Failure> {
    // Parse once to a tree, to find non-finite numbers and report their paths (serde would
    // silently turn 1e39 into an f32 infinity).
    // A syntax error (a NaN token, say) is read again through serde_path_to_error, which keeps
    // its pointer; good input is read once without it (tracking the path costs every value).
    use serde::Deserialize;
    let value = match serde_json::Value::deserialize(&mut serde_json::Deserializer::from_str(text)) {
        Ok(value) => value,
        Err(_) => serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
            .map_err(|e| Failure::bad(file, path_to_pointer(e.path()), format!("invalid JSON: {}", e.inner())))?,
    };
    let mut problems = Vec::new();
    find_non_finite(&value, String::new(), &mut problems);
    if !problems.is_empty() {
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    let scene = match Scene::deserialize(&value) {
        Ok(scene) => scene,
        Err(_) => serde_path_to_error::deserialize(&value).map_err(|e| {
            let pointer = path_to_pointer(e.path());
            Failure::bad(file, pointer, e.into_inner().to_string())
        })?,
    };
    // serde's derived structs also accept a JSON array of their fields in order ("output":
    // [64, 64]); the format is objects only. Where the input has an array and the scene,
    // written back, has an object, the input used that form.
    let mut problems = Vec::new();
    match serde_json::to_value(&scene) {
        Ok(canonical) => arrays_for_objects(&value, &canonical, String::new(), &mut problems),
        Err(e) => problems.push(Problem::new("", format!("the scene does not serialise: {e}"))),
    }
    if !problems.is_empty() {
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    let problems = check(&scene);
    if problems.is_empty() {
        Ok(scene)
    } else {
        Err(Failure::BadInput { file: file.to_owned(), problems })
    }
}

/// The camera of a scene's JSON when `value` (the scene's `camera`) is one `parse` accepts
/// as it stands: finite numbers, objects where the format has objects, every field of its
/// type. `None` otherwise: `parse` of the whole scene then says what is wrong, where. With it a
/// long-lived front end takes a new camera into a scene it has prepared (the scene's other
/// rules are `check`'s).
pub fn camera_of(value: &serde_json::Value) -> Option<Camera> {
    use serde::Deserialize;
    let mut problems = Vec::new();
    find_non_finite(value, "/camera".into(), &mut problems);
    let camera = Camera::deserialize(value).ok()?;
    arrays_for_objects(value, &serde_json::to_value(&camera).ok()?, "/camera".into(), &mut problems);
    problems.is_empty().then_some(camera)
}

pub(crate) fn path_to_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } => out.push_str(&format!("/{}", pointer_token(key))),
            Segment::Enum { variant } => out.push_str(&format!("/{}", pointer_token(variant))),
            Segment::Unknown => {}
        }
    }
    out
}

fn arrays_for_objects(input: &serde_json::Value, canonical: &serde_json::Value, at: String, out: &mut Vec<Problem>) {
    use serde_json::Value;
    match (input, canonical) {
        (Value::Array(_), Value::Object(_)) => out.push(Problem::new(at, "invalid type: array, expected an object")),
        (Value::Array(a), Value::Array(b)) => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                arrays_for_objects(x, y, format!("{at}/{i}"), out);
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, x) in a {
                if let Some(y) = b.get(k) {
                    arrays_for_objects(x, y, format!("{at}/{}", pointer_token(k)), out);
                }
            }
        }
        _ => {}
    }
}

fn find_non_finite(v: &serde_json::Value, at: String, out: &mut Vec<Problem>) {
    match v {
        serde_json::Value::Number(n) => {
            if let Some(f) = n.as_f64() {
                if !f.is_finite() || f.abs() > f32::MAX as f64 {
                    out.push(Problem::new(at, format!("number {n} is out of the 32-bit float range")));
                }
            }
        }
        serde_json::Value::Array(items) => {
            for (i, c) in items.iter().enumerate() {
                find_non_finite(c, format!("{at}/{i}"), out);
            }
        }
        serde_json::Value::Object(map) => {
            for (k, c) in map {
                find_non_finite(c, format!("{at}/{}", pointer_token(k)), out);
            }
        }
        _ => {}
    }
}

/// Rules beyond the types. Each problem names its JSON pointer; the parts of the scene are
/// checked in this order, so the problems come in it.
pub fn check(s: &Scene) -> Vec<Problem> {
    let mut p = Vec::new();
    check_version(s, &mut p);
    check_output(s, &mut p);
    check_camera(s, &mut p);
    textures::check_textures(s, &mut p);
    texture_kinds::check_texture_kinds(s, &mut p);
    samplers::check_samplers(s, &mut p);
    materials::check_materials(s, &mut p);
    objects::check_multipass_features(s, &mut p);
    lights::check_lights(s, &mut p);
    for (pointer, msg) in projection::check_projection(s) {
        p.push(Problem::new(pointer, msg));
    }
    objects::check_objects(s, &mut p);
    bake::check_bake(s, &mut p);
    p
}

/// The format version.
fn check_version(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    if s.version != FORMAT_VERSION {
        bad("/version".into(), format!("unsupported version {} (this renderer reads {FORMAT_VERSION})", s.version));
    }
}

/// The image's size and antialiasing.
fn check_output(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    for (name, v) in [("width", s.output.width), ("height", s.output.height)] {
        if v == 0 || v > MAX_DIMENSION {
            bad(format!("/output/{name}"), format!("{v} is outside 1..={MAX_DIMENSION}"));
        }
    }

    match s.output.antialiasing {
        Antialiasing::Msaa { samples } if ![2, 4, 8, 16].contains(&samples) => bad(
            "/output/antialiasing/samples".into(),
            format!("{samples} is not a multisample count (2, 4, 8 or 16; the adapter's are in `footprint info`)"),
        ),
        Antialiasing::Ssaa { factor, .. } if !(2..=MAX_SSAA_FACTOR).contains(&factor) => {
            bad("/output/antialiasing/factor".into(), format!("{factor} is outside 2..={MAX_SSAA_FACTOR}"))
        }
        _ => {}
    }
}

/// The camera's projection, depth range and frame.
fn check_camera(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    let c = &s.camera;
    match c.projection {
        Projection::Perspective => {
            if !(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
                bad("/camera/fov_y_deg".into(), format!("{} is outside (0, 180)", c.fov_y_deg));
            }
            if c.near <= 0.0 {
                bad("/camera/near".into(), format!("{} must be > 0 for a perspective camera", c.near));
            }
        }
        Projection::Orthographic => {
            if c.ortho_height <= 0.0 {
                bad("/camera/ortho_height".into(), format!("{} must be > 0", c.ortho_height));
            }
        }
    }
    if c.far <= c.near {
        bad("/camera/far".into(), format!("far ({}) must be greater than near ({})", c.far, c.near));
    }
    let view = Vec3::from(c.target) - Vec3::from(c.eye);
    if !view.is_finite() || !view.length().is_finite() {
        bad("/camera/target".into(), "eye and target are too far apart for 32-bit floats".into());
    } else if view.length() < 1e-6 {
        bad("/camera/target".into(), "eye and target are the same point".into());
    } else if !Vec3::from(c.up).length().is_finite() {
        bad("/camera/up".into(), "up is too long for 32-bit floats".into());
    } else if Vec3::from(c.up).cross(view.normalize()).length() < 1e-6 {
        bad("/camera/up".into(), "up is zero or parallel to the viewing direction".into());
    }
}

/// The message for a name that refers to nothing, with the names that are defined.
fn unknown<'a>(what: &str, name: &str, known: impl Iterator<Item = &'a String>) -> String {
    let known: Vec<_> = known.map(|k| k.as_str()).collect();
    if known.is_empty() {
        format!("unknown {what} \"{name}\" (none are defined)")
    } else {
        format!("unknown {what} \"{name}\" (known: {})", known.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}}"#;

    fn problems(text: &str) -> Vec<Problem> {
        match parse("s.json", text) {
            Ok(_) => vec![],
            Err(Failure::BadInput { problems, .. }) => problems,
            Err(e) => panic!("unexpected {e:?}"),
        }
    }

    #[test]
    fn minimal_scene_parses_with_defaults() {
        let s = parse("s.json", MINIMAL).unwrap();
        assert_eq!((s.output.width, s.output.height), (256, 256));
        assert_eq!(s.camera.projection, Projection::Perspective);
    }

    #[test]
    fn type_errors_name_their_path() {
        let p = problems(r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}, "output": {"width": "big"}}"#);
        assert_eq!(p[0].pointer, "/output/width");
    }

    #[test]
    fn unknown_fields_are_rejected_with_path() {
        let p = problems(r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0], "zoom": 2}}"#);
        assert_eq!(p[0].pointer, "/camera/zoom");
        assert!(p[0].message.contains("zoom"), "{}", p[0].message);
    }

    #[test]
    fn unknown_references_list_the_known_names() {
        let p = problems(
            r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0]},
                "textures": {"gravel": {"file": "g.png"}, "checker": {"procedural": {"checker": {}}}},
                "samplers": {"s": {}},
                "materials": {"m": {"base_color_texture": {"texture": "gravle", "sampler": "s"}}}}"#,
        );
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].pointer, "/materials/m/base_color_texture/texture");
        assert_eq!(p[0].message, "unknown texture \"gravle\" (known: checker, gravel)");
    }

    #[test]
    fn out_of_range_numbers_are_caught_before_they_become_infinity() {
        let p = problems(r#"{"camera": {"eye": [0, 0, 1e39], "target": [0, 0, 0]}}"#);
        assert_eq!(p[0].pointer, "/camera/eye/2");
    }

    #[test]
    fn syntax_errors_keep_their_pointer() {
        let p = problems(r#"{"camera": {"eye": [0, 0, NaN], "target": [0, 0, 0]}}"#);
        assert_eq!(p[0].pointer, "/camera/eye/2");
        assert!(p[0].message.starts_with("invalid JSON"), "{}", p[0].message);
    }

    #[test]
    fn several_problems_are_reported_together() {
        let p = problems(r#"{"output": {"width": 0, "height": 99999}, "camera": {"eye": [0, 0, 0], "target": [0, 0, 0]}}"#);
        let pointers: Vec<_> = p.iter().map(|p| p.pointer.as_str()).collect();
        assert_eq!(pointers, ["/output/width", "/output/height", "/camera/target"]);
    }

    #[test]
    fn structs_written_as_arrays_are_rejected() {
        // Regression (found by the fuzz test): serde's derived structs accept an array of
        // their fields, so "output": [1, 2] was read as width 1, height 2.
        let p = problems(r#"{"output": [1, 2], "camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}}"#);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].pointer.as_str(), p[0].message.as_str()), ("/output", "invalid type: array, expected an object"));
        let p = problems(
            r#"{"camera": ["perspective", [0, 0, 2], [0, 0, 0]], "materials": {"m": {}},
            "objects": [{"mesh": {"cube": {}}, "material": "m", "transform": [[0, 0, 1], null, null, null, null]}]}"#,
        );
        let pointers: Vec<_> = p.iter().map(|p| p.pointer.as_str()).collect();
        assert_eq!(pointers, ["/camera", "/objects/0/transform"]);
        // Arrays where the format has arrays stay fine, as do uniform and per-axis scales.
        assert!(problems(
            r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}, "materials": {"m": {}},
            "objects": [{"mesh": {"cube": {}}, "material": "m", "transform": {"scale": [1, 2, 3]}},
                        {"mesh": {"cube": {}}, "material": "m", "transform": {"scale": 2}}]}"#
        )
        .is_empty());
    }

    #[test]
    fn antialiasing_values_are_checked_with_their_pointers() {
        let with =
            |aa: &str| problems(&format!(r#"{{"output": {{"antialiasing": {aa}}}, "camera": {{"eye": [0, 0, 2], "target": [0, 0, 0]}}}}"#));
        assert!(with(r#"{"method": "msaa"}"#).is_empty() && with(r#"{"method": "ssaa", "factor": 8, "grid": "rotated"}"#).is_empty());
        assert_eq!(with(r#"{"method": "msaa", "samples": 3}"#)[0].pointer, "/output/antialiasing/samples");
        assert_eq!(with(r#"{"method": "ssaa", "factor": 9}"#)[0].pointer, "/output/antialiasing/factor");
        assert_eq!(with(r#"{"method": "ssaa", "factor": 1}"#)[0].pointer, "/output/antialiasing/factor");
        // Every method is an object: extra fields are errors for the methods without fields too.
        assert_eq!(with(r#"{"method": "fxaa", "factor": 2}"#)[0].pointer, "/output/antialiasing");
        assert_eq!(with(r#""fxaa""#)[0].pointer, "/output/antialiasing");
    }

    #[test]
    fn alpha_to_coverage_needs_a_cutoff_in_range() {
        let with = |m: &str| problems(&format!(r#"{{"camera": {{"eye": [0, 0, 2], "target": [0, 0, 0]}}, "materials": {{"m": {m}}}}}"#));
        assert!(with(r#"{"alpha_cutoff": 0.5, "alpha_to_coverage": true}"#).is_empty());
        assert_eq!(with(r#"{"alpha_to_coverage": true}"#)[0].pointer, "/materials/m/alpha_to_coverage");
        assert_eq!(with(r#"{"alpha_cutoff": -0.1}"#)[0].pointer, "/materials/m/alpha_cutoff");
    }

    #[test]
    fn degenerate_camera_up_is_rejected() {
        let p = problems(r#"{"camera": {"eye": [0, 2, 0], "target": [0, 0, 0], "up": [0, 1, 0]}}"#);
        assert_eq!(p[0].pointer, "/camera/up");
    }

    #[test]
    fn anisotropy_requires_linear_filters() {
        let p = problems(r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}, "samplers": {"a": {"max_anisotropy": 4}}}"#);
        assert_eq!(p[0].pointer, "/samplers/a/max_anisotropy");
    }
}
