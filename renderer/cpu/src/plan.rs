//! What a frame needs, derived from the scene alone (`Plan`): only the materials objects use,
//! only their textures and samplers, mips only where a sampler reads them, and one shader
//! variant (`ShaderKey`) per distinct way of drawing.

use footprint_scene::uses::reads_bake;
use footprint_scene::*;
use std::collections::{BTreeMap, BTreeSet};

/// The pipeline variant: shading model, whether a texture is read, and how: the filtering
/// method, whether the hardware path needs a LOD bias, and the shader methods' magnification
/// kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ShaderKey {
    pub shading: u8,
    pub textured: bool,
    pub lod_bias: bool,
    pub method: SamplerMethod,
    pub reconstruction: Reconstruction,
    /// The material has an `alpha_cutoff`.
    pub alpha_test: bool,
    /// Combiner stages over the texture slots (`fs_stages`).
    pub stages: bool,
    /// Combiner stages that read the bake: a second vertex buffer with the atlas coordinates
    /// and the per-vertex occlusion (`wgsl/bake/bake.wgsl`).
    pub baked: bool,
    /// A mirror that reads its reflection from a texture (`fs_mirror`).
    pub mirror: bool,
    /// A shiny surface reading an environment cube map (`fs_environment`).
    pub environment: bool,
    /// texgen.wgsl: generated coordinates, a texture matrix, animation or affine interpolation:
    /// 0 none, 1 a per-vertex source, 2 a per-fragment source (texgen_fragment.wgsl too), 3
    /// combiner-stage slots (texgen_fragment.wgsl, a texgen uniform per slot).
    pub texgen: u8,
    /// The texture is a cube texture (texgen.wgsl's `fs_cube`).
    pub cube: bool,
    /// shadow.wgsl (the scene has shadow maps: 1) and projectors.wgsl (it has projectors: 2),
    /// for every pipeline of the frame.
    pub projection: u8,
    /// `output.view: texcoords`: the fragment writes its texture coordinates (`fs_texcoords`).
    pub texcoords: bool,
}

impl ShaderKey {
    pub fn of(scene: &Scene, m: &Material) -> ShaderKey {
        let shading = match m.shading {
            Shading::Unlit => 0,
            Shading::Flat => 1,
            Shading::Gouraud => 2,
            Shading::Phong => 3,
        };
        let sampler = m.base_color_texture.as_ref().and_then(|t| scene.samplers.get(&t.sampler));
        let method = sampler.map_or(SamplerMethod::Hardware, |s| s.method);
        let own_pipeline = !m.stages.is_empty() || m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture) || m.environment.is_some();
        ShaderKey {
            shading,
            textured: m.base_color_texture.is_some(),
            // Shader methods apply the bias themselves.
            lod_bias: method == SamplerMethod::Hardware && sampler.is_some_and(|s| s.lod_bias != 0.0),
            method,
            reconstruction: if method == SamplerMethod::Hardware { Reconstruction::Bilinear } else { sampler.map_or(Reconstruction::Bilinear, |s| s.reconstruction) },
            alpha_test: m.alpha_cutoff.is_some(),
            stages: !m.stages.is_empty(),
            baked: !m.stages.is_empty() && reads_bake(m),
            mirror: m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture),
            environment: m.environment.is_some(),
            // Render-to-texture mirrors and environment maps have their own entry points and
            // layouts: no generated coordinates, projectors or shadows there. Combiner stages
            // generate each slot's coordinates per fragment (3) and take projectors and shadows.
            texgen: if !m.stages.is_empty() {
                if m.textures.iter().any(footprint_scene::uses::uses_texgen) { 3 } else { 0 }
            } else if own_pipeline {
                0
            } else {
                m.base_color_texture.as_ref().map_or(0, |t| footprint_scene::uses::texgen_kind(scene, t))
            },
            cube: !own_pipeline && m.base_color_texture.as_ref().is_some_and(|t| footprint_scene::uses::is_cube(scene, &t.texture)),
            projection: if own_pipeline && m.stages.is_empty() { 0 } else if !scene.projectors.is_empty() { 2 } else { footprint_scene::uses::uses_projection(scene) as u8 },
            texcoords: scene.output.view == OutputView::Texcoords,
        }
    }

    /// A readable name built from the scene format's own names (e.g. `phong+texture+ewa`).
    pub fn name(&self) -> String {
        let mut s = ["unlit", "flat", "gouraud", "phong"][self.shading as usize].to_owned();
        if self.textured {
            s.push_str("+texture");
            if self.method != SamplerMethod::Hardware {
                s.push('+');
                s.push_str(&serde_name(&self.method));
            }
            if self.reconstruction != Reconstruction::Bilinear {
                s.push('+');
                s.push_str(&serde_name(&self.reconstruction));
            }
        }
        if self.lod_bias {
            s.push_str("+lod_bias");
        }
        if self.alpha_test {
            s.push_str("+alpha_test");
        }
        if self.stages {
            s.push_str("+stages");
        }
        if self.baked {
            s.push_str("+baked");
        }
        if self.mirror {
            s.push_str("+mirror");
        }
        if self.environment {
            s.push_str("+environment");
        }
        for (on, part) in [(self.texgen == 1, "+texgen"), (self.texgen == 2, "+texgen_fragment"), (self.texgen == 3, "+texgen_slots"), (self.cube, "+cube"), (self.projection == 1, "+shadows"), (self.projection == 2, "+projection"), (self.texcoords, "+texcoords")] {
            if on {
                s.push_str(part);
            }
        }
        s
    }
}

/// What a texture needs besides level 0, from the samplers that read it.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct TextureNeeds {
    pub mips: bool,
    pub ripmap: bool,
    pub summed_area: bool,
}

/// What a frame needs, derived from the scene: only the materials objects use, only their
/// textures and samplers, mips (or a RIP map) only where a sampler reads them, one pipeline
/// per variant.
pub struct Plan {
    pub materials: BTreeSet<String>,
    pub textures: BTreeMap<String, TextureNeeds>,
    pub samplers: BTreeSet<String>,
    pub variants: BTreeSet<ShaderKey>,
    /// Textures read only as the faces of a static environment cube map (decoded, but not
    /// uploaded as 2D textures).
    pub cube_faces: BTreeSet<String>,
    /// Textures the projectors project (uploaded as layers of one array texture).
    pub projector_textures: BTreeSet<String>,
}

impl Plan {
    pub fn of(scene: &Scene) -> Plan {
        let materials: BTreeSet<String> = scene.objects.iter().map(|o| o.material.clone()).collect();
        let mut textures = BTreeMap::new();
        let mut samplers = BTreeSet::new();
        let mut variants = BTreeSet::new();
        for name in &materials {
            let Some(m) = scene.materials.get(name) else { continue };
            variants.insert(ShaderKey::of(scene, m));
            for tu in m.base_color_texture.iter().chain(&m.textures) {
                let needs: &mut TextureNeeds = textures.entry(tu.texture.clone()).or_default();
                if let Some(s) = scene.samplers.get(&tu.sampler) {
                    needs.mips |= s.reads_mips();
                    needs.ripmap |= s.method == SamplerMethod::Ripmap;
                    needs.summed_area |= s.method == SamplerMethod::SummedArea;
                }
                samplers.insert(tu.sampler.clone());
            }
        }
        let cube_faces = materials
            .iter()
            .filter_map(|n| scene.materials.get(n)?.environment.as_ref())
            .filter_map(|e| match &e.source {
                EnvironmentSource::Static { faces } => Some(faces.clone()),
                EnvironmentSource::Dynamic { .. } => None,
            })
            .flatten()
            .filter(|f| !textures.contains_key(f))
            .collect();
        let projector_textures = scene.projectors.iter().map(|p| p.texture.clone()).collect();
        Plan { materials, textures, samplers, variants, cube_faces, projector_textures }
    }
}
