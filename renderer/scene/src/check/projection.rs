//! The checks of generated coordinates, projectors and shadow maps.

use crate::transform::object_matrix;
use crate::uses::{is_cube, uses_texgen};
use crate::*;
use glam::Vec3;

/// What `check` says about a texture use's coordinate fields (source, matrix, animation): (pointer below the use, message).
pub fn check_texture_use(scene: &Scene, tu: &TextureUse) -> Vec<(String, String)> {
    let mut p = Vec::new();
    let cube = is_cube(scene, &tu.texture);
    let three_d = matches!(
        tu.coordinates,
        TexCoordSource::ReflectionMap | TexCoordSource::NormalMap | TexCoordSource::ObjectLinear { .. } | TexCoordSource::EyeLinear { .. }
    );
    if cube && !three_d {
        p.push((
            "/coordinates".into(),
            "a cube texture needs three coordinates: reflection_map, normal_map, object_linear or eye_linear".into(),
        ));
    }
    if !cube
        && matches!(tu.coordinates, TexCoordSource::ReflectionMap | TexCoordSource::NormalMap)
        && scene.textures.contains_key(&tu.texture)
    {
        p.push(("/coordinates".into(), "reflection_map and normal_map read a cube texture".into()));
    }
    if cube && scene.samplers.get(&tu.sampler).is_some_and(|s| s.method != SamplerMethod::Hardware) {
        p.push(("/sampler".into(), "a cube texture is read by the hardware method only".into()));
    }
    // The chain is read with implicit derivatives, as the environment lookup is: no bias.
    if scene.textures.get(&tu.texture).is_some_and(|t| t.cube.is_some() && t.cube_mips)
        && scene.samplers.get(&tu.sampler).is_some_and(|s| s.lod_bias != 0.0)
    {
        p.push(("/sampler".into(), "a cube read through its mip chain (cube_mips) takes no lod_bias".into()));
    }
    let per_vertex = matches!(
        tu.coordinates,
        TexCoordSource::Natural | TexCoordSource::Planar { .. } | TexCoordSource::ObjectLinear { .. } | TexCoordSource::EyeLinear { .. }
    );
    if tu.interpolation == Interpolation::Affine && !per_vertex {
        p.push((
            "/interpolation".into(),
            "affine interpolation applies to per-vertex sources (natural, planar, object_linear, eye_linear)".into(),
        ));
    }
    if let TexCoordSource::Planar { projector }
    | TexCoordSource::Cylindrical { projector }
    | TexCoordSource::Spherical { projector }
    | TexCoordSource::Box { projector } = &tu.coordinates
    {
        match object_matrix(projector) {
            Err((pointer, msg)) => p.push((format!("/coordinates/projector{pointer}"), msg)),
            Ok(m) if m.determinant().abs() < 1e-12 => p.push(("/coordinates/projector".into(), "must be invertible".into())),
            Ok(_) => {}
        }
    }
    if let Some(a) = &tu.animation {
        if a.keys.is_empty() {
            p.push(("/animation/keys".into(), "needs at least one key".into()));
        }
        let transforms = a.keys.iter().filter(|k| k.transform.is_some()).count();
        for (i, k) in a.keys.iter().enumerate() {
            if k.transform.is_some() == k.matrix.is_some() {
                p.push((format!("/animation/keys/{i}"), "give exactly one of \"transform\" and \"matrix\"".into()));
            }
            if i > 0 && !(k.time > a.keys[i - 1].time) {
                p.push((format!("/animation/keys/{i}/time"), format!("{} must be greater than the previous key's", k.time)));
            }
        }
        if transforms != 0 && transforms != a.keys.len() {
            p.push(("/animation/keys".into(), "all keys give a transform, or all a matrix".into()));
        }
    }
    p
}

fn check_shadow(at: &str, s: &ShadowMap, p: &mut Vec<(String, String)>) {
    if !(1..=crate::limits::MAX_SHADOW_RESOLUTION).contains(&s.resolution) {
        p.push((format!("{at}/resolution"), format!("{} is outside 1..={}", s.resolution, crate::limits::MAX_SHADOW_RESOLUTION)));
    }
    if s.pcf_size.is_multiple_of(2) || !(1..=9).contains(&s.pcf_size) {
        p.push((format!("{at}/pcf_size"), format!("{} must be odd, 1 to 9", s.pcf_size)));
    }
    if !(s.near > 0.0 && s.far > s.near) {
        p.push((format!("{at}/near"), format!("need 0 < near < far, not {} and {}", s.near, s.far)));
    }
    if !(s.half_extent > 0.0) {
        p.push((format!("{at}/half_extent"), format!("{} must be > 0", s.half_extent)));
    }
    if !s.constant_bias.is_finite() || !s.slope_bias.is_finite() {
        p.push((format!("{at}/constant_bias"), "biases must be finite".into()));
    }
}

/// What `check` says about projectors and shadow maps.
pub fn check_projection(scene: &Scene) -> Vec<(String, String)> {
    let mut p = Vec::new();
    if scene.projectors.len() > crate::limits::MAX_PROJECTORS {
        p.push(("/projectors".into(), format!("{} projectors; at most {}", scene.projectors.len(), crate::limits::MAX_PROJECTORS)));
    }
    for (i, l) in scene.lights.iter().enumerate() {
        if let Some(s) = l.shadow() {
            check_shadow(&format!("/lights/{i}/shadow"), s, &mut p);
        }
    }
    for (i, pr) in scene.projectors.iter().enumerate() {
        check_projector(scene, i, pr, &mut p);
    }
    check_slot_coordinates(scene, &mut p);
    check_projector_layers(scene, &mut p);
    p
}

/// Projector `i`: its texture, frustum, direction, attenuation and shadow map.
fn check_projector(scene: &Scene, i: usize, pr: &Projector, p: &mut Vec<(String, String)>) {
    let at = format!("/projectors/{i}");
    match scene.textures.get(&pr.texture) {
        None => p.push((format!("{at}/texture"), format!("unknown texture \"{}\"", pr.texture))),
        Some(t) if t.cube.is_some() || t.compression != Compression::None => {
            p.push((format!("{at}/texture"), "a projector projects an uncompressed 2D texture".into()))
        }
        Some(_) => {}
    }
    if !(pr.near > 0.0 && pr.far > pr.near) {
        p.push((format!("{at}/near"), format!("need 0 < near < far, not {} and {}", pr.near, pr.far)));
    }
    if !(pr.fov_y_deg > 0.0 && pr.fov_y_deg < 180.0) {
        p.push((format!("{at}/fov_y_deg"), format!("{} is outside (0, 180)", pr.fov_y_deg)));
    }
    if !(pr.aspect > 0.0) {
        p.push((format!("{at}/aspect"), format!("{} must be > 0", pr.aspect)));
    }
    if let Some([l, r, b, t]) = pr.frustum {
        if !(r > l && t > b) {
            p.push((format!("{at}/frustum"), "need left < right and bottom < top".into()));
        }
    }
    if (Vec3::from(pr.target) - Vec3::from(pr.position)).length() < 1e-9 {
        p.push((format!("{at}/target"), "must differ from the position".into()));
    }
    if pr.attenuation.iter().any(|x| *x < 0.0) || pr.attenuation.iter().all(|x| *x == 0.0) {
        p.push((format!("{at}/attenuation"), "coefficients must be >= 0 and not all zero".into()));
    }
    if let Some(s) = &pr.shadow {
        check_shadow(&format!("{at}/shadow"), s, p);
    }
}

/// The coordinates of texture uses: the combiner stages' slots generate theirs per fragment
/// (fs_stages reads 2D slots); render-to-texture mirrors and environment maps have coordinates
/// of their own.
fn check_slot_coordinates(scene: &Scene, p: &mut Vec<(String, String)>) {
    for (name, m) in &scene.materials {
        let at = format!("/materials/{}", crate::error::pointer_token(name));
        for (i, tu) in m.textures.iter().enumerate() {
            let at = format!("{at}/textures/{i}");
            for (pointer, msg) in check_texture_use(scene, tu) {
                p.push((format!("{at}{pointer}"), msg));
            }
            if tu.interpolation == Interpolation::Affine {
                p.push((
                    format!("{at}/interpolation"),
                    "a texture slot's coordinates are generated per fragment: affine interpolation applies to base_color_texture".into(),
                ));
            }
            if is_cube(scene, &tu.texture) {
                p.push((format!("{at}/texture"), "texture slots read 2D textures".into()));
            }
        }
        let own = m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture) || m.environment.is_some();
        if own && m.base_color_texture.as_ref().is_some_and(uses_texgen) {
            p.push((
                format!("{at}/base_color_texture/coordinates"),
                "a render-to-texture mirror or an environment-mapped material reads no generated coordinates".into(),
            ));
        }
    }
}

/// The projectors' textures are the layers of one array texture: one encoding and one size.
fn check_projector_layers(scene: &Scene, p: &mut Vec<(String, String)>) {
    // One array texture has one format: sRGB-encoded or linear for all layers.
    let srgb: std::collections::BTreeSet<bool> =
        scene.projectors.iter().filter_map(|pr| scene.textures.get(&pr.texture)).map(|t| t.srgb.unwrap_or(t.file.is_some())).collect();
    if srgb.len() > 1 {
        p.push((
            "/projectors".into(),
            "all projectors' textures must be sRGB-encoded, or all linear (they are layers of one array texture)".into(),
        ));
    }
    let sizes: std::collections::BTreeSet<String> = scene
        .projectors
        .iter()
        .filter_map(|pr| scene.textures.get(&pr.texture))
        .filter_map(|t| t.procedural.as_ref().map(|pr| format!("{:?}", pr.size())))
        .collect();
    if sizes.len() > 1 {
        p.push(("/projectors".into(), "all projectors' textures must have one size (they are layers of one array texture)".into()));
    }
}
