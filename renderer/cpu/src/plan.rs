//! What a frame needs, derived from the scene alone (`Plan`): only the materials objects use,
//! only their textures and samplers, mips only where a sampler reads them, and one shader
//! variant (`ShaderKey`) per distinct way of drawing.

use footprint_scene::uses::{is_cube, reads_bake, reads_cube_mips, texture_kind, uses_projection, uses_texgen};
use footprint_scene::*;
use std::collections::{BTreeMap, BTreeSet};

/// The pipeline variant: shading model, whether a texture is read, and how: the filtering
/// method, whether the hardware path (the base texture's, or the combiner stages' texture
/// slots) needs a LOD bias, and the shader methods' magnification kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ShaderKey {
    pub shading: Shading,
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
    /// Which parts of texgen.wgsl the shader has.
    pub texgen: TexgenVariant,
    /// Whether the texture is a cube texture, and how it is read (texgen.wgsl's `fs_cube`,
    /// `fs_cube_mips`).
    pub cube: CubeRead,
    /// The texture is a 3D texture (wgsl/volume/volume.wgsl's entry points).
    pub volume: bool,
    /// Which parts of the projection shaders the shader has (the same for every pipeline of
    /// the frame).
    pub projection: ProjectionVariant,
    /// `output.view`: a measurement view writes its quantity instead of the shaded colour
    /// (`fs_texcoords`, `fs_lod`).
    pub view: OutputView,
}

impl ShaderKey {
    pub fn of(scene: &Scene, m: &Material) -> ShaderKey {
        let sampler = m.base_color_texture.as_ref().and_then(|t| scene.samplers.get(&t.sampler));
        let method = sampler.map_or(SamplerMethod::Hardware, |s| s.method);
        let own_pipeline =
            !m.stages.is_empty() || m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture) || m.environment.is_some();
        ShaderKey {
            shading: m.shading,
            textured: m.base_color_texture.is_some(),
            // Shader methods apply the bias themselves. A material has either a base texture or
            // texture slots, and the slots are read through the hardware method only, so one
            // switch serves both (`fs_textured`, `fs_stages`).
            lod_bias: (method == SamplerMethod::Hardware && sampler.is_some_and(|s| s.lod_bias != 0.0))
                || (!m.stages.is_empty() && m.textures.iter().any(|tu| scene.samplers.get(&tu.sampler).is_some_and(|s| s.lod_bias != 0.0))),
            method,
            reconstruction: if method == SamplerMethod::Hardware {
                Reconstruction::Bilinear
            } else {
                sampler.map_or(Reconstruction::Bilinear, |s| s.reconstruction)
            },
            alpha_test: m.alpha_cutoff.is_some(),
            stages: !m.stages.is_empty(),
            baked: !m.stages.is_empty() && reads_bake(m),
            mirror: m.mirror.as_ref().is_some_and(|x| x.method == MirrorMethod::RenderToTexture),
            environment: m.environment.is_some(),
            // Render-to-texture mirrors and environment maps have their own entry points and
            // layouts: no generated coordinates, projectors or shadows there. Combiner stages
            // generate each slot's coordinates per fragment and take projectors and shadows.
            texgen: if !m.stages.is_empty() {
                if m.textures.iter().any(uses_texgen) {
                    TexgenVariant::StageSlots
                } else {
                    TexgenVariant::Off
                }
            } else if own_pipeline {
                TexgenVariant::Off
            } else {
                m.base_color_texture.as_ref().map_or(TexgenVariant::Off, |t| TexgenVariant::of(scene, t))
            },
            cube: match m.base_color_texture.as_ref() {
                Some(t) if !own_pipeline && reads_cube_mips(scene, t) => CubeRead::Mips,
                Some(t) if !own_pipeline && is_cube(scene, &t.texture) => CubeRead::Level0,
                _ => CubeRead::Off,
            },
            volume: !own_pipeline
                && m.base_color_texture.as_ref().is_some_and(|t| texture_kind(scene, &t.texture) == Some(TextureKind::Volume)),
            projection: if own_pipeline && m.stages.is_empty() {
                ProjectionVariant::Off
            } else if !scene.projectors.is_empty() {
                ProjectionVariant::Projectors
            } else if uses_projection(scene) {
                ProjectionVariant::Shadows
            } else {
                ProjectionVariant::Off
            },
            view: scene.output.view,
        }
    }

    /// A readable name built from the scene format's own names (e.g. `phong+texture+ewa`).
    pub fn name(&self) -> String {
        let mut s = serde_name(&self.shading);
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
        s.push_str(match self.texgen {
            TexgenVariant::Off => "",
            TexgenVariant::PerVertex => "+texgen",
            TexgenVariant::PerFragment => "+texgen_fragment",
            TexgenVariant::StageSlots => "+texgen_slots",
        });
        s.push_str(match self.cube {
            CubeRead::Off => "",
            CubeRead::Level0 => "+cube",
            CubeRead::Mips => "+cube_mips",
        });
        if self.volume {
            s.push_str("+volume");
        }
        s.push_str(match self.projection {
            ProjectionVariant::Off => "",
            ProjectionVariant::Shadows => "+shadows",
            ProjectionVariant::Projectors => "+projection",
        });
        if self.view != OutputView::Shaded {
            s.push('+');
            s.push_str(&serde_name(&self.view));
        }
        s
    }
}

/// How a cube texture is read. Ordered as the variants are cached and listed in the stats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CubeRead {
    /// The texture is no cube.
    Off,
    /// At level 0, through the sampler's magnification and minification filters (`fs_cube`).
    Level0,
    /// Through the cube's mip chain as the sampler says (`fs_cube_mips`; the texture's
    /// `cube_mips`).
    Mips,
}

/// Which parts of texgen.wgsl a shader variant has. Ordered as the variants are cached and
/// listed in the stats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TexgenVariant {
    /// Plain mesh UVs through `transform` (texgen_off.wgsl).
    Off,
    /// A per-vertex source (natural, planar, object_linear, eye_linear), a texture matrix,
    /// animation or affine interpolation (texgen.wgsl and texgen_vertex_only.wgsl).
    PerVertex,
    /// A per-fragment source: sphere, cube or reflection maps (texgen_fragment.wgsl too).
    PerFragment,
    /// Combiner stages generating each texture slot's coordinates per fragment, with a texgen
    /// uniform per slot.
    StageSlots,
}

impl TexgenVariant {
    /// The variant a base-colour texture use needs.
    pub fn of(scene: &Scene, tu: &TextureUse) -> TexgenVariant {
        let per_vertex = matches!(
            tu.coordinates,
            TexCoordSource::Natural
                | TexCoordSource::Planar { .. }
                | TexCoordSource::ObjectLinear { .. }
                | TexCoordSource::EyeLinear { .. }
        );
        if !per_vertex {
            TexgenVariant::PerFragment
        } else if uses_texgen(tu) || !matches!(texture_kind(scene, &tu.texture), None | Some(TextureKind::Plane)) {
            // Cubes and volumes read generated (s, t, r); a line's t is pinned by the texture matrix.
            TexgenVariant::PerVertex
        } else {
            TexgenVariant::Off
        }
    }
}

/// Which parts of the projection shaders a shader variant has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ProjectionVariant {
    /// Neither shadow maps nor projectors (projection_off.wgsl).
    Off,
    /// Shadow maps only (shadow.wgsl and projectors_off.wgsl).
    Shadows,
    /// Projectors, with or without shadow maps (shadow.wgsl and projectors.wgsl).
    Projectors,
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
                    // A cube has its chain only when it asks for one (`cube_mips`).
                    needs.mips |= s.reads_mips() && (!is_cube(scene, &tu.texture) || reads_cube_mips(scene, tu));
                    needs.ripmap |= s.method == SamplerMethod::Ripmap;
                    needs.summed_area |= s.method == SamplerMethod::SummedArea;
                }
                samplers.insert(tu.sampler.clone());
            }
        }
        // An environment's own sampler (its cube's mips are the engine's, not a texture's).
        samplers.extend(materials.iter().filter_map(|n| scene.materials.get(n)?.environment.as_ref()?.sampler.clone()));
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
