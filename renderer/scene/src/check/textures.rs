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
