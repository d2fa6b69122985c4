//! The checks of 1D (`line`) and 3D (`volume`) textures and of what reads them: a line is
//! read with s alone, a volume with three generated coordinates, each only as a material's
//! base texture.

use crate::error::{pointer_token, Problem};
use crate::limits::{MAX_DIMENSION, MAX_NOISE_OCTAVES, MAX_VOLUME_SIDE};
use crate::*;

/// The textures' own rules and the uses no 1D or 3D texture can serve.
pub fn check_texture_kinds(s: &Scene, p: &mut Vec<Problem>) {
    for (name, t) in &s.textures {
        let at = format!("/textures/{}", pointer_token(name));
        if t.kind() != TextureKind::Line && t.kind() != TextureKind::Volume {
            continue;
        }
        if t.compression != Compression::None {
            p.push(Problem::new(format!("{at}/compression"), "1D and 3D textures are not compressed"));
        }
        if t.mip_tint {
            p.push(Problem::new(format!("{at}/mip_tint"), "only a file or procedural texture has its mip levels tinted"));
        }
        match &t.line {
            Some(LineTexture::Ramp { size, .. }) if !(1..=MAX_DIMENSION).contains(size) => {
                p.push(Problem::new(format!("{at}/line/ramp/size"), format!("{size} is outside 1..={MAX_DIMENSION}")));
            }
            Some(LineTexture::Stripes { size, period, width, .. }) => {
                if !(1..=MAX_DIMENSION).contains(size) {
                    p.push(Problem::new(format!("{at}/line/stripes/size"), format!("{size} is outside 1..={MAX_DIMENSION}")));
                }
                if *period == 0 || width > period {
                    p.push(Problem::new(
                        format!("{at}/line/stripes"),
                        format!("needs 1 <= period and width <= period (period {period}, width {width})"),
                    ));
                }
            }
            _ => {}
        }
        if let Some(v) = &t.volume {
            if let Some(size) = v.procedural_size() {
                for (i, side) in size.iter().enumerate() {
                    if !(1..=MAX_VOLUME_SIDE).contains(side) {
                        p.push(Problem::new(
                            format!("{at}/volume/{}/size/{i}", v.kind()),
                            format!("{side} is outside 1..={MAX_VOLUME_SIDE} (the 3D texture limit)"),
                        ));
                    }
                }
            }
            if let VolumeTexture::Noise { cell, octaves, .. }
            | VolumeTexture::Wood { cell, octaves, .. }
            | VolumeTexture::Marble { cell, octaves, .. } = v
            {
                if *cell == 0 {
                    p.push(Problem::new(format!("{at}/volume/{}/cell", v.kind()), "must be >= 1"));
                }
                if !(1..=MAX_NOISE_OCTAVES).contains(octaves) {
                    p.push(Problem::new(
                        format!("{at}/volume/{}/octaves", v.kind()),
                        format!("{octaves} is outside 1..={MAX_NOISE_OCTAVES}"),
                    ));
                }
            }
        }
    }
    let kind_of = |name: &str| s.textures.get(name).map(Texture::kind);
    let only_base = |name: &str| matches!(kind_of(name), Some(TextureKind::Line | TextureKind::Volume));
    for (name, m) in &s.materials {
        for (i, tu) in m.textures.iter().enumerate() {
            if only_base(&tu.texture) {
                p.push(Problem::new(
                    format!("/materials/{}/textures/{i}/texture", pointer_token(name)),
                    "a 1D or 3D texture is read as a material's base_color_texture, not by combiner slots",
                ));
            }
        }
    }
    for (i, pr) in s.projectors.iter().enumerate() {
        if only_base(&pr.texture) {
            p.push(Problem::new(format!("/projectors/{i}/texture"), "a projector projects a 2D texture"));
        }
    }
}

/// A base texture use of a line or volume, as (pointer below the use, message).
pub fn check_kind_use(scene: &Scene, tu: &TextureUse) -> Vec<(String, String)> {
    let mut p = Vec::new();
    let Some(kind) = scene.textures.get(&tu.texture).map(Texture::kind) else { return p };
    match kind {
        TextureKind::Line => {
            let t_plane = match &tu.coordinates {
                TexCoordSource::Natural => None,
                TexCoordSource::ObjectLinear { planes } | TexCoordSource::EyeLinear { planes, .. } => Some(planes[1]),
                _ => {
                    p.push((
                        "/coordinates".into(),
                        "a 1D texture is read with s alone: natural (the mesh's u), object_linear or eye_linear".into(),
                    ));
                    None
                }
            };
            if t_plane.is_some_and(|row| row != [0.0; 4]) {
                p.push(("/coordinates/planes/1".into(), "a 1D texture is read with s alone: the t plane must be [0, 0, 0, 0]".into()));
            }
            if tu.matrix.is_some_and(|m| m[1] != [0.0; 4]) {
                p.push(("/matrix/1".into(), "a 1D texture is read with s alone: the texture matrix's t row must be zero".into()));
            }
            let tr = &tu.transform;
            if tr.rotation != 0.0 || tr.offset[1] != 0.0 || tr.scale[1] != 1.0 {
                p.push(("/transform".into(), "a 1D texture is read with s alone: no rotation, t offset or t scale".into()));
            }
        }
        TextureKind::Volume => {
            if !matches!(tu.coordinates, TexCoordSource::ObjectLinear { .. } | TexCoordSource::EyeLinear { .. }) {
                p.push(("/coordinates".into(), "a 3D texture needs three coordinates: object_linear or eye_linear".into()));
            }
            if scene.samplers.get(&tu.sampler).is_some_and(|s| !matches!(s.method, SamplerMethod::Hardware | SamplerMethod::Reference)) {
                p.push(("/sampler".into(), "a 3D texture is read by the hardware or the reference method".into()));
            }
        }
        TextureKind::Plane | TextureKind::Cube => {}
    }
    p
}
