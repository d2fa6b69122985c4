//! The checks of `materials`: their texture uses, blending, multitexturing, mirrors and
//! environment maps.

use super::unknown;
use super::{projection, texture_kinds};
use crate::error::{pointer_token, Problem};
use crate::*;

/// Each material: shininess, the alpha test, its base colour texture and the multipass rules.
pub fn check_materials(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    for (name, m) in &s.materials {
        let at = format!("/materials/{}", pointer_token(name));
        if m.shininess < 0.0 {
            bad(format!("{at}/shininess"), format!("{} must be >= 0", m.shininess));
        }
        if let Some(c) = m.alpha_cutoff {
            if !(0.0..=1.0).contains(&c) {
                bad(format!("{at}/alpha_cutoff"), format!("{c} is outside 0..=1"));
            }
        } else if m.alpha_to_coverage {
            bad(format!("{at}/alpha_to_coverage"), "needs \"alpha_cutoff\" (the alpha test it turns into coverage)".into());
        }
        if let Some(tu) = &m.base_color_texture {
            let at = format!("{at}/base_color_texture");
            if !s.textures.contains_key(&tu.texture) {
                bad(format!("{at}/texture"), unknown("texture", &tu.texture, s.textures.keys()));
            }
            if !s.samplers.contains_key(&tu.sampler) {
                bad(format!("{at}/sampler"), unknown("sampler", &tu.sampler, s.samplers.keys()));
            }
            if tu.uv_set != 0 {
                bad(
                    format!("{at}/uv_set"),
                    format!(
                        "base_color_texture reads the mesh's UV set 0, not {}; the bake atlas (1) is read by `textures` slots",
                        tu.uv_set
                    ),
                );
            }
            for (pointer, msg) in projection::check_texture_use(s, tu).into_iter().chain(texture_kinds::check_kind_use(s, tu)) {
                bad(format!("{at}{pointer}"), msg);
            }
        }
        for (pointer, msg) in check_multipass_material(s, name, m) {
            bad(format!("{at}{pointer}"), msg);
        }
    }
}

/// A texture slot's use of the bake: a baked texture is read through the atlas's UV set (1),
/// and UV set 1 exists only where the scene has a bake (its layout is the parametrisation; a
/// texture made for the atlas, such as a light map premultiplied into a surface texture from
/// `footprint bake`'s files, may be read through it too), or where every object of the
/// material has a glTF mesh with a `second_uv_set` of its own.
fn check_bake_use(s: &Scene, material: &str, tu: &TextureUse) -> Vec<(String, String)> {
    let baked = s.textures.get(&tu.texture).is_some_and(|t| t.baked.is_some());
    let own_second_set = |o: &Object| matches!(o.mesh, Mesh::Gltf { second_uv_set: Some(_), .. });
    let mut users = s.objects.iter().filter(|o| o.material == material);
    let every_mesh_has_one = users.clone().next().is_some() && users.all(own_second_set);
    match (baked, tu.uv_set) {
        (true, 0) => vec![("/uv_set".into(), format!("\"{}\" is a baked map: read it through uv_set 1, the bake atlas", tu.texture))],
        (_, 1) if s.bake.is_none() && !every_mesh_has_one => vec![(
            "/uv_set".into(),
            "uv_set 1 is the atlas of the scene's \"bake\" (or a glTF mesh's second_uv_set), and the scene has neither".into(),
        )],
        _ => Vec::new(),
    }
}

/// The rules of blending, multitexturing and mirrors, as (pointer below the material, message).
fn check_multipass_material(s: &Scene, name: &str, m: &Material) -> Vec<(String, String)> {
    let mut p = Vec::new();
    check_texture_slots(s, name, m, &mut p);
    check_stages(s, m, &mut p);
    check_surface_maps(m, &mut p);
    check_environment(s, m, &mut p);
    check_mirror(m, &mut p);
    p
}

/// The material's `textures`: how many, not with base_color_texture, read by stages, and each
/// slot's texture, sampler and UV set.
fn check_texture_slots(s: &Scene, name: &str, m: &Material, p: &mut Vec<(String, String)>) {
    let slots = crate::limits::MAX_TEXTURE_SLOTS;
    if m.textures.len() > slots {
        p.push(("/textures".into(), format!("{} textures; at most {slots}", m.textures.len())));
    }
    if !m.textures.is_empty() && m.base_color_texture.is_some() {
        p.push(("/textures".into(), "use either base_color_texture or textures, not both".into()));
    }
    if !m.textures.is_empty() && m.stages.is_empty() {
        p.push(("/stages".into(), "textures are read only by stages; add at least one".into()));
    }
    for (i, tu) in m.textures.iter().enumerate() {
        let at = format!("/textures/{i}");
        if !s.textures.contains_key(&tu.texture) {
            p.push((format!("{at}/texture"), unknown("texture", &tu.texture, s.textures.keys())));
        }
        match s.samplers.get(&tu.sampler) {
            None => p.push((format!("{at}/sampler"), unknown("sampler", &tu.sampler, s.samplers.keys()))),
            // The stage slots are read by the hardware filter (fs_stages' slot_sample).
            Some(sm) if sm.method != SamplerMethod::Hardware => p.push((
                format!("{at}/sampler"),
                format!("texture slots are read through the hardware method only; \"{}\" is not such a sampler", tu.sampler),
            )),
            Some(_) => {}
        }
        if tu.uv_set > 1 {
            p.push((format!("{at}/uv_set"), format!("UV set 0 is the mesh's and 1 the bake atlas's; there is no {}", tu.uv_set)));
        }
        p.extend(check_bake_use(s, name, tu).into_iter().map(|(q, m)| (format!("{at}{q}"), m)));
    }
}

/// The metallic-roughness and occlusion maps: slots of the material's `textures`, read by the
/// per-fragment light model of the stage pipeline (Phong shading), factors in 0..=1.
fn check_surface_maps(m: &Material, p: &mut Vec<(String, String)>) {
    let maps = [
        ("metallic_roughness", m.metallic_roughness.as_ref().map(|x| (x.slot, vec![("metallic", x.metallic), ("roughness", x.roughness)]))),
        ("occlusion", m.occlusion.as_ref().map(|x| (x.slot, vec![("strength", x.strength)]))),
    ];
    for (field, map) in maps {
        let Some((slot, factors)) = map else { continue };
        if slot as usize >= m.textures.len() {
            p.push((format!("/{field}/slot"), format!("the material has {} textures", m.textures.len())));
        }
        if m.shading != Shading::Phong {
            p.push((format!("/{field}"), format!("a map is read per fragment: it needs phong shading, not {}", serde_name(&m.shading))));
        }
        for (name, v) in factors {
            if !(0.0..=1.0).contains(&v) {
                p.push((format!("/{field}/{name}"), format!("{v} is outside 0..=1")));
            }
        }
    }
}

/// The combiner stages: how many, and each one's arguments.
fn check_stages(s: &Scene, m: &Material, p: &mut Vec<(String, String)>) {
    let slots = crate::limits::MAX_TEXTURE_SLOTS;
    if m.stages.len() > crate::limits::MAX_STAGES {
        p.push(("/stages".into(), format!("{} stages; at most {}", m.stages.len(), crate::limits::MAX_STAGES)));
    }
    for (i, st) in m.stages.iter().enumerate() {
        if st.args.len() != st.combine.arity() {
            p.push((
                format!("/stages/{i}/args"),
                format!("{} takes {} arguments, not {}", serde_name(&st.combine), st.combine.arity(), st.args.len()),
            ));
        }
        for (j, a) in st.args.iter().enumerate() {
            if *a == Source::VertexOcclusion && s.bake.as_ref().is_none_or(|b| b.ambient_occlusion.is_none()) {
                p.push((
                    format!("/stages/{i}/args/{j}"),
                    "vertex_occlusion needs the scene's \"bake\" to have \"ambient_occlusion\"".into(),
                ));
            }
            let code = code_of::<Source>(&serde_name(a)) as usize;
            if code < slots && code >= m.textures.len() {
                p.push((format!("/stages/{i}/args/{j}"), format!("the material has {} textures", m.textures.len())));
            }
        }
    }
}

/// An environment map's reflectivity and source; the material is untextured and no mirror.
fn check_environment(s: &Scene, m: &Material, p: &mut Vec<(String, String)>) {
    if let Some(env) = &m.environment {
        if !(0.0..=1.0).contains(&env.reflectivity) {
            p.push(("/environment/reflectivity".into(), format!("{} is outside [0, 1]", env.reflectivity)));
        }
        if m.base_color_texture.is_some() || !m.stages.is_empty() || m.mirror.is_some() {
            p.push(("/environment".into(), "an environment-mapped material is untextured and no mirror".into()));
        }
        match &env.source {
            EnvironmentSource::Dynamic { size } => {
                if *size == 0 || *size > crate::limits::MAX_PASS_TARGET_SIDE {
                    p.push((
                        "/environment/source/dynamic/size".into(),
                        format!("{size} is outside 1..={}", crate::limits::MAX_PASS_TARGET_SIDE),
                    ));
                }
            }
            EnvironmentSource::Static { faces } => {
                for (i, f) in faces.iter().enumerate() {
                    if !s.textures.contains_key(f) {
                        p.push((format!("/environment/source/static/faces/{i}"), unknown("texture", f, s.textures.keys())));
                    }
                }
                // The faces' chains are made alike, one per cube layer.
                if let Some(t0) = s.textures.get(&faces[0]) {
                    for (i, f) in faces.iter().enumerate().skip(1) {
                        if s.textures.get(f).is_some_and(|t| (t.mip_kernel, t.mip_generation) != (t0.mip_kernel, t0.mip_generation)) {
                            p.push((
                                format!("/environment/source/static/faces/{i}"),
                                format!("\"{f}\" makes its mips unlike face 0's \"{}\" (mip_kernel, mip_generation)", faces[0]),
                            ));
                        }
                    }
                }
            }
        }
        if let Some(name) = &env.sampler {
            match s.samplers.get(name) {
                None => p.push(("/environment/sampler".into(), unknown("sampler", name, s.samplers.keys()))),
                Some(sm) => {
                    if sm.method != crate::SamplerMethod::Hardware {
                        p.push((
                            "/environment/sampler".into(),
                            format!(
                                "\"{name}\" has method {}; a cube is filtered by the hardware sampler",
                                crate::vocabulary::serde_name(&sm.method)
                            ),
                        ));
                    }
                    if sm.lod_bias != 0.0 {
                        p.push(("/environment/sampler".into(), format!("\"{name}\" has a lod_bias; the environment lookup applies none")));
                    }
                }
            }
        }
    }
}

/// A mirror takes no blend and no texture.
fn check_mirror(m: &Material, p: &mut Vec<(String, String)>) {
    if m.mirror.is_some() {
        if m.blend.is_some() {
            p.push(("/blend".into(), "a mirror blends over its reflection by its base_color alpha; it takes no blend".into()));
        }
        if m.base_color_texture.is_some() || !m.stages.is_empty() {
            p.push(("/mirror".into(), "a mirror is untextured (its texture is the reflection)".into()));
        }
    }
}
