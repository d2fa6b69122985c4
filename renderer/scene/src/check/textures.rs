//! The checks of `textures`: one source each, cube and compression rules, procedural
//! parameters, and the maps a `bake` makes.

use crate::error::{pointer_token, Problem};
use crate::limits::{MAX_DIMENSION, MAX_NOISE_OCTAVES};
use crate::*;

/// Each texture: exactly one source, and the rules of its kind.
pub fn check_textures(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    for (name, t) in &s.textures {
        let at = format!("/textures/{}", pointer_token(name));
        if [
            t.file.is_some(),
            t.procedural.is_some(),
            t.cube.is_some(),
            t.baked.is_some(),
            t.line.is_some(),
            t.volume.is_some(),
            t.gltf_image.is_some(),
        ]
        .iter()
        .filter(|x| **x)
        .count()
            != 1
        {
            let what = if t.cube.is_some() {
                "\"file\", \"procedural\" and \"cube\""
            } else if t.baked.is_some() {
                "\"file\", \"procedural\" and \"baked\""
            } else if t.line.is_some() || t.volume.is_some() {
                "\"file\", \"procedural\", \"line\" and \"volume\""
            } else if t.gltf_image.is_some() {
                "\"file\", \"procedural\" and \"gltf_image\""
            } else {
                "\"file\" and \"procedural\""
            };
            bad(at.clone(), format!("give exactly one of {what}"));
        }
        for (pointer, msg) in check_baked_texture(s, t) {
            bad(format!("{at}{pointer}"), msg);
        }
        if let Some(CubeTexture::DirectionGradient { size }) = &t.cube {
            if !(1..=4096).contains(size) {
                bad(format!("{at}/cube/direction_gradient/size"), format!("{size} is outside 1..=4096"));
            }
        }
        if t.mip_tint && (t.cube.is_some() || t.baked.is_some()) {
            bad(format!("{at}/mip_tint"), "only a file or procedural texture has its mip levels tinted".into());
        }
        if t.cube_mips && t.cube.is_none() {
            bad(format!("{at}/cube_mips"), "applies only to a cube texture (\"cube\")".into());
        }
        if t.cube.is_some() && t.compression != Compression::None {
            bad(format!("{at}/compression"), "cube textures are not compressed".into());
        }
        if t.bc1_mode.is_some() && t.compression != Compression::Bc1 {
            bad(format!("{at}/bc1_mode"), "applies only with \"compression\": \"bc1\"".into());
        }
        if let Some(proc_) = &t.procedural {
            let (kind, size) = match proc_ {
                Procedural::Checker { size, cell, .. } | Procedural::Grid { size, cell, .. } => {
                    if *cell == 0 {
                        bad(format!("{at}/procedural/{}/cell", proc_.kind()), "must be >= 1".into());
                    }
                    (proc_.kind(), size)
                }
                Procedural::UvGradient { size } => (proc_.kind(), size),
                Procedural::ValueNoise { size, cell, octaves, .. } => {
                    if *cell == 0 {
                        bad(format!("{at}/procedural/value_noise/cell"), "must be >= 1".into());
                    }
                    if !(1..=MAX_NOISE_OCTAVES).contains(octaves) {
                        bad(format!("{at}/procedural/value_noise/octaves"), format!("{octaves} is outside 1..={MAX_NOISE_OCTAVES}"));
                    }
                    (proc_.kind(), size)
                }
            };
            for (i, v) in size.iter().enumerate() {
                if *v == 0 || *v > MAX_DIMENSION {
                    bad(format!("{at}/procedural/{kind}/size/{i}"), format!("{v} is outside 1..={MAX_DIMENSION}"));
                }
            }
        }
    }
}

/// A `baked` texture's rules, as (pointer below the texture, message): the scene bakes the map.
fn check_baked_texture(s: &Scene, t: &Texture) -> Vec<(String, String)> {
    let Some(map) = t.baked else { return Vec::new() };
    let mut p = Vec::new();
    let baked = s.bake.as_ref().is_some_and(|b| match map {
        BakedMap::LightMap => b.light_map.is_some(),
        BakedMap::AmbientOcclusion => b.ambient_occlusion.is_some(),
    });
    if !baked {
        let field = serde_name(&map);
        p.push(("/baked".into(), format!("the scene's \"bake\" has no \"{field}\" to make this texture from")));
    }
    if t.srgb.is_some() {
        p.push(("/srgb".into(), "a baked map is stored sRGB-encoded by the renderer; leave srgb out".into()));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The problems `check_textures` finds in a scene whose one texture `t` is `texture` (with
    /// `extra` top-level fields), as (pointer, message).
    fn problems_with(texture: &str, extra: &str) -> Vec<(String, String)> {
        let text = format!(r#"{{"camera": {{"eye": [0, 0, 2], "target": [0, 0, 0]}}, "textures": {{"t": {texture}}}{extra}}}"#);
        let s: Scene = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
        let mut p = Vec::new();
        check_textures(&s, &mut p);
        p.into_iter().map(|p| (p.pointer, p.message)).collect()
    }

    fn problems(texture: &str) -> Vec<(String, String)> {
        problems_with(texture, "")
    }

    fn one(pointer: &str, message: &str) -> Vec<(String, String)> {
        vec![(pointer.to_string(), message.to_string())]
    }

    #[test]
    fn a_texture_has_exactly_one_source_and_the_message_names_its_kind() {
        assert!(problems(r#"{"file": "a.png"}"#).is_empty());
        assert!(problems(r#"{"procedural": {"checker": {}}}"#).is_empty());
        let both = r#"give exactly one of "file" and "procedural""#;
        assert_eq!(problems(r#"{}"#), one("/textures/t", both));
        assert_eq!(problems(r#"{"file": "a.png", "procedural": {"checker": {}}}"#), one("/textures/t", both));
        let cube = r#"give exactly one of "file", "procedural" and "cube""#;
        assert_eq!(problems(r#"{"file": "a.png", "cube": {"direction_gradient": {"size": 8}}}"#), one("/textures/t", cube));
        let volume = r#"give exactly one of "file", "procedural", "line" and "volume""#;
        assert_eq!(problems(r#"{"file": "a.png", "volume": {"npy": "v.npy"}}"#), one("/textures/t", volume));
        assert_eq!(problems(r#"{"file": "a.png", "line": {"ramp": {"size": 4}}}"#), one("/textures/t", volume));
    }

    #[test]
    fn a_baked_map_needs_its_bake_and_no_srgb() {
        let light = r#"{"baked": "light_map"}"#;
        let ao = r#"{"baked": "ambient_occlusion"}"#;
        let makes_light = r#", "bake": {"size": 64, "light_map": {}}"#;
        let makes_ao = r#", "bake": {"size": 64, "ambient_occlusion": {}}"#;
        assert!(problems_with(light, makes_light).is_empty());
        assert!(problems_with(ao, makes_ao).is_empty());
        let no_light = r#"the scene's "bake" has no "light_map" to make this texture from"#;
        assert_eq!(problems(light), one("/textures/t/baked", no_light));
        assert_eq!(problems_with(light, makes_ao), one("/textures/t/baked", no_light));
        assert_eq!(
            problems_with(ao, makes_light),
            one("/textures/t/baked", r#"the scene's "bake" has no "ambient_occlusion" to make this texture from"#)
        );
        assert_eq!(
            problems_with(r#"{"baked": "light_map", "srgb": true}"#, makes_light),
            one("/textures/t/srgb", "a baked map is stored sRGB-encoded by the renderer; leave srgb out")
        );
    }

    #[test]
    fn cube_rules() {
        assert!(problems(r#"{"cube": {"direction_gradient": {"size": 4096}}, "cube_mips": true}"#).is_empty());
        for size in [0, 4097] {
            assert_eq!(
                problems(&format!(r#"{{"cube": {{"direction_gradient": {{"size": {size}}}}}}}"#)),
                one("/textures/t/cube/direction_gradient/size", &format!("{size} is outside 1..=4096"))
            );
        }
        assert_eq!(
            problems(r#"{"file": "a.png", "cube_mips": true}"#),
            one("/textures/t/cube_mips", r#"applies only to a cube texture ("cube")"#)
        );
        assert_eq!(
            problems(r#"{"cube": {"direction_gradient": {"size": 8}}, "compression": "bc1"}"#),
            one("/textures/t/compression", "cube textures are not compressed")
        );
        assert!(problems(r#"{"file": "a.png", "compression": "bc1"}"#).is_empty());
    }

    #[test]
    fn only_file_and_procedural_textures_take_a_mip_tint() {
        let tint = "only a file or procedural texture has its mip levels tinted";
        assert!(problems(r#"{"file": "a.png", "mip_tint": true}"#).is_empty());
        assert!(problems(r#"{"baked": "light_map"}"#).iter().all(|(at, _)| at != "/textures/t/mip_tint"));
        assert_eq!(problems(r#"{"cube": {"direction_gradient": {"size": 8}}, "mip_tint": true}"#), one("/textures/t/mip_tint", tint));
        assert_eq!(
            problems_with(r#"{"baked": "light_map", "mip_tint": true}"#, r#", "bake": {"size": 64, "light_map": {}}"#),
            one("/textures/t/mip_tint", tint)
        );
    }

    #[test]
    fn bc1_mode_needs_bc1() {
        assert!(problems(r#"{"file": "a.png", "compression": "bc1", "bc1_mode": "hq"}"#).is_empty());
        assert_eq!(
            problems(r#"{"file": "a.png", "bc1_mode": "fast"}"#),
            one("/textures/t/bc1_mode", r#"applies only with "compression": "bc1""#)
        );
    }

    #[test]
    fn procedural_parameters_are_in_range() {
        let max = MAX_DIMENSION;
        assert!(problems(&format!(r#"{{"procedural": {{"grid": {{"size": [1, {max}], "cell": 1}}}}}}"#)).is_empty());
        assert_eq!(problems(r#"{"procedural": {"checker": {"cell": 0}}}"#), one("/textures/t/procedural/checker/cell", "must be >= 1"));
        assert_eq!(
            problems(&format!(r#"{{"procedural": {{"uv_gradient": {{"size": [0, {}]}}}}}}"#, max + 1)),
            vec![
                ("/textures/t/procedural/uv_gradient/size/0".to_string(), format!("0 is outside 1..={max}")),
                ("/textures/t/procedural/uv_gradient/size/1".to_string(), format!("{} is outside 1..={max}", max + 1)),
            ]
        );
        let noise = |cell: u32, octaves: u32| {
            problems(&format!(r#"{{"procedural": {{"value_noise": {{"cell": {cell}, "octaves": {octaves}}}}}}}"#))
        };
        assert!(noise(1, MAX_NOISE_OCTAVES).is_empty() && noise(8, 1).is_empty());
        assert_eq!(noise(0, 1), one("/textures/t/procedural/value_noise/cell", "must be >= 1"));
        for octaves in [0, MAX_NOISE_OCTAVES + 1] {
            assert_eq!(
                noise(4, octaves),
                one("/textures/t/procedural/value_noise/octaves", &format!("{octaves} is outside 1..={MAX_NOISE_OCTAVES}"))
            );
        }
    }
}
