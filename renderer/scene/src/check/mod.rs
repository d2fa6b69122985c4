//! From bytes to a checked scene: JSON parsing with paths, then every rule the types cannot
//! express, collected so that the user sees all problems at once.

mod projection;

use crate::error::{pointer_token, Failure, Problem};
use crate::*;
use crate::transform::object_matrix;
use glam::Vec3;

// The limits live in one place, `limits.rs`; these names stay for the code that used them here.
pub use crate::limits::{
    MAX_BAKE_BOUNCES, MAX_BAKE_PADDING, MAX_BAKE_SAMPLES, MAX_BAKE_SIZE, MAX_DIMENSION, MAX_LIGHTS, MAX_NOISE_OCTAVES, MAX_REFERENCE_SAMPLES,
    MAX_REFERENCE_SAMPLE_WORK, MAX_SSAA_FACTOR, MAX_TESSELLATION,
};

/// Parse scene JSON. `file` names the source in messages.
pub fn parse(file: &str, text: &str) -> Result<Scene, Failure> {
    // Parse once to a tree, to find non-finite numbers and report their paths (serde would
    // silently turn 1e39 into an f32 infinity).
    // Through serde_path_to_error so a syntax error (a NaN token, say) keeps its pointer.
    let value: serde_json::Value = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
        .map_err(|e| Failure::bad(file, path_to_pointer(e.path()), format!("invalid JSON: {}", e.inner())))?;
    let mut problems = Vec::new();
    find_non_finite(&value, String::new(), &mut problems);
    if !problems.is_empty() {
        return Err(Failure::BadInput { file: file.to_owned(), problems });
    }
    let scene: Scene = serde_path_to_error::deserialize(&value).map_err(|e| {
        let pointer = path_to_pointer(e.path());
        Failure::bad(file, pointer, e.into_inner().to_string())
    })?;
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

fn path_to_pointer(path: &serde_path_to_error::Path) -> String {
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

/// Rules beyond the types. Each problem names its JSON pointer.
pub fn check(s: &Scene) -> Vec<Problem> {
    let mut p = Vec::new();
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));

    if s.version != FORMAT_VERSION {
        bad("/version".into(), format!("unsupported version {} (this renderer reads {FORMAT_VERSION})", s.version));
    }
    for (name, v) in [("width", s.output.width), ("height", s.output.height)] {
        if v == 0 || v > MAX_DIMENSION {
            bad(format!("/output/{name}"), format!("{v} is outside 1..={MAX_DIMENSION}"));
        }
    }

    match s.output.antialiasing {
        Antialiasing::Msaa { samples } if ![2, 4, 8, 16].contains(&samples) => {
            bad("/output/antialiasing/samples".into(), format!("{samples} is not a multisample count (2, 4, 8 or 16; the adapter's are in `footprint info`)"))
        }
        Antialiasing::Ssaa { factor, .. } if !(2..=MAX_SSAA_FACTOR).contains(&factor) => {
            bad("/output/antialiasing/factor".into(), format!("{factor} is outside 2..={MAX_SSAA_FACTOR}"))
        }
        _ => {}
    }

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

    for (name, t) in &s.textures {
        let at = format!("/textures/{}", pointer_token(name));
        if [t.file.is_some(), t.procedural.is_some(), t.cube.is_some(), t.baked.is_some()].iter().filter(|x| **x).count() != 1 {
            let what = if t.cube.is_some() {
                "\"file\", \"procedural\" and \"cube\""
            } else if t.baked.is_some() {
                "\"file\", \"procedural\" and \"baked\""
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

    for (name, sm) in &s.samplers {
        let at = format!("/samplers/{}", pointer_token(name));
        if !(1..=16).contains(&sm.max_anisotropy) {
            bad(format!("{at}/max_anisotropy"), format!("{} is outside 1..=16", sm.max_anisotropy));
        } else if sm.max_anisotropy > 1
            && [sm.mag_filter, sm.min_filter, sm.mipmap_filter].iter().any(|f| *f != FilterMode::Linear)
        {
            bad(format!("{at}/max_anisotropy"), "above 1 needs mag_filter, min_filter and mipmap_filter all \"linear\"".into());
        }
        if sm.lod_min_clamp < 0.0 {
            bad(format!("{at}/lod_min_clamp"), format!("{} must be >= 0", sm.lod_min_clamp));
        }
        if sm.lod_max_clamp < sm.lod_min_clamp {
            bad(format!("{at}/lod_max_clamp"), format!("{} is below lod_min_clamp ({})", sm.lod_max_clamp, sm.lod_min_clamp));
        }
        if !(1..=MAX_REFERENCE_SAMPLES).contains(&sm.reference_samples) {
            bad(format!("{at}/reference_samples"), format!("{} is outside 1..={MAX_REFERENCE_SAMPLES}", sm.reference_samples));
        } else if sm.method == SamplerMethod::Reference && s.materials.values().any(|m| m.base_color_texture.as_ref().is_some_and(|t| &t.sampler == name)) {
            // Each pixel of the output may take reference_samples² bilinear samples.
            let work = s.output.width as u64 * s.output.height as u64 * (sm.reference_samples as u64).pow(2);
            if work > MAX_REFERENCE_SAMPLE_WORK {
                bad(
                    format!("{at}/reference_samples"),
                    format!(
                        "{}×{} pixels × {}² samples is {work} samples a frame; at most {MAX_REFERENCE_SAMPLE_WORK} (fewer samples or a smaller output)",
                        s.output.width, s.output.height, sm.reference_samples
                    ),
                );
            }
        }
        if sm.method == SamplerMethod::Hardware && sm.reconstruction != Reconstruction::Bilinear {
            bad(format!("{at}/reconstruction"), "the hardware method reconstructs bilinearly; choose a shader method for other kernels".into());
        }
        if !(-16.0..=15.99).contains(&sm.lod_bias) {
            bad(format!("{at}/lod_bias"), format!("{} is outside -16..=15.99", sm.lod_bias));
        }
    }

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
                bad(format!("{at}/uv_set"), format!("base_color_texture reads the mesh's UV set 0, not {}; the bake atlas (1) is read by `textures` slots", tu.uv_set));
            }
            for (pointer, msg) in projection::check_texture_use(s, tu) {
                bad(format!("{at}{pointer}"), msg);
            }
        }
        for (pointer, msg) in check_multipass_material(s, m) {
            bad(format!("{at}{pointer}"), msg);
        }
    }
    let mirrors: Vec<usize> = (0..s.objects.len()).filter(|&i| s.materials.get(&s.objects[i].material).is_some_and(|m| m.mirror.is_some())).collect();
    if mirrors.len() > 1 {
        bad(format!("/objects/{}/material", mirrors[1]), format!("a second mirror (object {} is one); a scene has at most one", mirrors[0]));
    }
    let shiny: Vec<usize> = (0..s.objects.len()).filter(|&i| s.materials.get(&s.objects[i].material).is_some_and(|m| m.environment.is_some())).collect();
    if shiny.len() > 1 {
        bad(format!("/objects/{}/material", shiny[1]), format!("a second object with an environment map (object {} has one); a scene has at most one", shiny[0]));
    }
    if !shiny.is_empty() && !mirrors.is_empty() {
        bad(format!("/objects/{}/material", shiny[0]), "a scene has either a mirror or an environment-mapped object, not both".into());
    }
    let impostors: Vec<usize> = (0..s.objects.len()).filter(|&i| s.objects[i].impostor.is_some()).collect();
    if impostors.len() > 1 {
        bad(format!("/objects/{}/impostor", impostors[1]), format!("a second impostor (object {} is one); a scene has at most one", impostors[0]));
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

    if s.lights.len() > MAX_LIGHTS {
        bad("/lights".into(), format!("{} lights; at most {MAX_LIGHTS}", s.lights.len()));
    }
    for (i, l) in s.lights.iter().enumerate() {
        let at = format!("/lights/{i}");
        let (direction, attenuation) = match l {
            Light::Directional { direction, .. } => (Some(direction), None),
            Light::Point { attenuation, .. } => (None, Some(attenuation)),
            Light::Spot { direction, attenuation, cutoff_deg, exponent, .. } => {
                if !(*cutoff_deg > 0.0 && *cutoff_deg <= 90.0) {
                    bad(format!("{at}/cutoff_deg"), format!("{cutoff_deg} is outside (0, 90]"));
                }
                if *exponent < 0.0 {
                    bad(format!("{at}/exponent"), format!("{exponent} must be >= 0"));
                }
                (Some(direction), Some(attenuation))
            }
        };
        if let Some(d) = direction {
            if Vec3::from(*d).length() < 1e-9 {
                bad(format!("{at}/direction"), "must not be zero".into());
            }
        }
        if let Some(a) = attenuation {
            if a.iter().any(|x| *x < 0.0) || a.iter().all(|x| *x == 0.0) {
                bad(format!("{at}/attenuation"), "coefficients must be >= 0 and not all zero".into());
            }
        }
    }

    for (pointer, msg) in projection::check_projection(s) {
        bad(pointer, msg);
    }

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

    if let Some(b) = &s.bake {
        if !(1..=MAX_BAKE_SIZE).contains(&b.size) {
            bad("/bake/size".into(), format!("{} is outside 1..={MAX_BAKE_SIZE}", b.size));
        }
        if b.padding > MAX_BAKE_PADDING {
            bad("/bake/padding".into(), format!("{} is outside 0..={MAX_BAKE_PADDING}", b.padding));
        }
        if b.light_map.is_none() && b.ambient_occlusion.is_none() {
            bad("/bake".into(), "give \"light_map\", \"ambient_occlusion\" or both".into());
        }
        let samples = [("light_map", b.light_map.as_ref().map(|l| l.samples)), ("ambient_occlusion", b.ambient_occlusion.as_ref().map(|a| a.samples))];
        for (what, n) in samples {
            if let Some(n) = n.filter(|n| !(1..=MAX_BAKE_SAMPLES).contains(n)) {
                bad(format!("/bake/{what}/samples"), format!("{n} is outside 1..={MAX_BAKE_SAMPLES}"));
            }
        }
        if let Some(l) = &b.light_map {
            if l.bounces > MAX_BAKE_BOUNCES {
                bad("/bake/light_map/bounces".into(), format!("{} is outside 0..={MAX_BAKE_BOUNCES}", l.bounces));
            }
        }
        if let Some(d) = b.ambient_occlusion.as_ref().and_then(|a| a.max_distance) {
            if !(d > 0.0 && d.is_finite()) {
                bad("/bake/ambient_occlusion/max_distance".into(), format!("{d} must be a finite number > 0"));
            }
        }
    }
    p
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

/// A texture slot's use of the bake: a baked texture is read through the atlas's UV set (1),
/// and UV set 1 exists only where the scene has a bake (its layout is the parametrisation; a
/// texture made for the atlas, such as a light map premultiplied into a surface texture from
/// `footprint bake`'s files, may be read through it too).
fn check_bake_use(s: &Scene, tu: &TextureUse) -> Vec<(String, String)> {
    let baked = s.textures.get(&tu.texture).is_some_and(|t| t.baked.is_some());
    match (baked, tu.uv_set) {
        (true, 0) => vec![("/uv_set".into(), format!("\"{}\" is a baked map: read it through uv_set 1, the bake atlas", tu.texture))],
        (_, 1) if s.bake.is_none() => vec![("/uv_set".into(), "uv_set 1 is the atlas of the scene's \"bake\", and the scene has none".into())],
        _ => Vec::new(),
    }
}

/// The rules of blending, multitexturing and mirrors, as (pointer below the material, message).
fn check_multipass_material(s: &Scene, m: &Material) -> Vec<(String, String)> {
    let mut p = Vec::new();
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
            // The stage slots are read by textureSample, the hardware filter without bias.
            Some(sm) if sm.method != SamplerMethod::Hardware || sm.lod_bias != 0.0 => {
                p.push((format!("{at}/sampler"), format!("texture slots read through the hardware method without lod_bias; \"{}\" is not such a sampler", tu.sampler)))
            }
            Some(_) => {}
        }
        if tu.uv_set > 1 {
            p.push((format!("{at}/uv_set"), format!("UV set 0 is the mesh's and 1 the bake atlas's; there is no {}", tu.uv_set)));
        }
        p.extend(check_bake_use(s, tu).into_iter().map(|(q, m)| (format!("{at}{q}"), m)));
    }
    if m.stages.len() > crate::limits::MAX_STAGES {
        p.push(("/stages".into(), format!("{} stages; at most {}", m.stages.len(), crate::limits::MAX_STAGES)));
    }
    for (i, st) in m.stages.iter().enumerate() {
        if st.args.len() != st.combine.arity() {
            p.push((format!("/stages/{i}/args"), format!("{} takes {} arguments, not {}", serde_name(&st.combine), st.combine.arity(), st.args.len())));
        }
        for (j, a) in st.args.iter().enumerate() {
            if *a == Source::VertexOcclusion && s.bake.as_ref().is_none_or(|b| b.ambient_occlusion.is_none()) {
                p.push((format!("/stages/{i}/args/{j}"), "vertex_occlusion needs the scene's \"bake\" to have \"ambient_occlusion\"".into()));
            }
            let code = code_of::<Source>(&serde_name(a)) as usize;
            if code < slots && code >= m.textures.len() {
                p.push((format!("/stages/{i}/args/{j}"), format!("the material has {} textures", m.textures.len())));
            }
        }
    }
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
                    p.push(("/environment/source/dynamic/size".into(), format!("{size} is outside 1..={}", crate::limits::MAX_PASS_TARGET_SIDE)));
                }
            }
            EnvironmentSource::Static { faces } => {
                for (i, f) in faces.iter().enumerate() {
                    if !s.textures.contains_key(f) {
                        p.push((format!("/environment/source/static/faces/{i}"), unknown("texture", f, s.textures.keys())));
                    }
                }
            }
        }
    }
    if m.mirror.is_some() {
        if m.blend.is_some() {
            p.push(("/blend".into(), "a mirror blends over its reflection by its base_color alpha; it takes no blend".into()));
        }
        if m.base_color_texture.is_some() || !m.stages.is_empty() {
            p.push(("/mirror".into(), "a mirror is untextured (its texture is the reflection)".into()));
        }
    }
    p
}

fn unknown<'a>(what: &str, name: &str, known: impl Iterator<Item = &'a String>) -> String {
    let known: Vec<_> = known.map(|k| k.as_str()).collect();
    if known.is_empty() {
        format!("unknown {what} \"{name}\" (none are defined)")
    } else {
        format!("unknown {what} \"{name}\" (known: {})", known.join(", "))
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
    }
    for (name, v, min) in counts {
        if v < min || v > MAX_TESSELLATION {
            p.push((format!("/{name}"), format!("{v} is outside {min}..={MAX_TESSELLATION}")));
        }
    }
    p
}

impl Procedural {
    /// Its size in texels, [width, height].
    pub fn size(&self) -> [u32; 2] {
        match self {
            Procedural::Checker { size, .. } | Procedural::Grid { size, .. } | Procedural::UvGradient { size } | Procedural::ValueNoise { size, .. } => *size,
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Procedural::Checker { .. } => "checker",
            Procedural::Grid { .. } => "grid",
            Procedural::UvGradient { .. } => "uv_gradient",
            Procedural::ValueNoise { .. } => "value_noise",
        }
    }
}

impl Mesh {
    pub fn kind(&self) -> &'static str {
        match self {
            Mesh::Plane { .. } => "plane",
            Mesh::Quad { .. } => "quad",
            Mesh::Cube { .. } => "cube",
            Mesh::Sphere { .. } => "sphere",
            Mesh::Cylinder { .. } => "cylinder",
            Mesh::Torus { .. } => "torus",
            Mesh::Obj { .. } => "obj",
        }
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
        let p = problems(r#"{"camera": ["perspective", [0, 0, 2], [0, 0, 0]], "materials": {"m": {}},
            "objects": [{"mesh": {"cube": {}}, "material": "m", "transform": [[0, 0, 1], null, null, null, null]}]}"#);
        let pointers: Vec<_> = p.iter().map(|p| p.pointer.as_str()).collect();
        assert_eq!(pointers, ["/camera", "/objects/0/transform"]);
        // Arrays where the format has arrays stay fine, as do uniform and per-axis scales.
        assert!(problems(r#"{"camera": {"eye": [0, 0, 2], "target": [0, 0, 0]}, "materials": {"m": {}},
            "objects": [{"mesh": {"cube": {}}, "material": "m", "transform": {"scale": [1, 2, 3]}},
                        {"mesh": {"cube": {}}, "material": "m", "transform": {"scale": 2}}]}"#).is_empty());
    }

    #[test]
    fn antialiasing_values_are_checked_with_their_pointers() {
        let with = |aa: &str| problems(&format!(r#"{{"output": {{"antialiasing": {aa}}}, "camera": {{"eye": [0, 0, 2], "target": [0, 0, 0]}}}}"#));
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

    #[test]
    fn euler_rotation_applies_x_then_y_then_z() {
        let t = Transform { rotation_euler_deg: Some([90.0, 90.0, 0.0]), ..Default::default() };
        let m = object_matrix(&t).unwrap();
        // +y rotated 90° about x gives +z, then 90° about y gives +x.
        let v = m.transform_vector3(Vec3::Y);
        assert!((v - Vec3::X).length() < 1e-6, "{v}");
    }

    #[test]
    fn matrix_rows_put_translation_in_the_last_column() {
        let t = Transform { matrix: Some([[1.0, 0.0, 0.0, 5.0], [0.0, 1.0, 0.0, 6.0], [0.0, 0.0, 1.0, 7.0], [0.0, 0.0, 0.0, 1.0]]), ..Default::default() };
        let m = object_matrix(&t).unwrap();
        assert_eq!(m.transform_point3(Vec3::ZERO), Vec3::new(5.0, 6.0, 7.0));
    }

    #[test]
    fn zero_scale_is_singular() {
        let t = Transform { scale: Some(Scale::PerAxis([1.0, 0.0, 1.0])), ..Default::default() };
        assert_eq!(object_matrix(&t).unwrap_err().0, "/scale");
    }
}
