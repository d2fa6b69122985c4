//! What a scene uses: the questions that the checker, the frame plan and the engine all ask of
//! the scene's textures, materials, lights and projectors.

use crate::*;

/// Whether a texture use needs texgen.wgsl: anything but plain mesh UVs through `transform`.
pub fn uses_texgen(tu: &TextureUse) -> bool {
    tu.coordinates != TexCoordSource::Natural
        || tu.matrix.is_some()
        || tu.animation.is_some()
        || tu.interpolation != Interpolation::Perspective
}

/// Whether the scene needs shadow.wgsl and bind group 2's projection resources.
pub fn uses_projection(scene: &Scene) -> bool {
    !scene.projectors.is_empty() || scene.lights.iter().any(|l| l.shadow().is_some())
}

/// Whether a texture is a cube texture.
pub fn is_cube(scene: &Scene, texture: &str) -> bool {
    scene.textures.get(texture).is_some_and(|t| t.cube.is_some())
}

/// Whether a cube texture use reads the cube's mip chain: the texture asks for one
/// (`cube_mips`) and the use's sampler reads mips.
pub fn reads_cube_mips(scene: &Scene, tu: &TextureUse) -> bool {
    scene.textures.get(&tu.texture).is_some_and(|t| t.cube.is_some() && t.cube_mips)
        && scene.samplers.get(&tu.sampler).is_some_and(Sampler::reads_mips)
}

/// Whether an environment map's cube has a mip chain: its own sampler reads mips.
pub fn environment_mips(scene: &Scene, env: &Environment) -> bool {
    env.sampler.as_ref().and_then(|s| scene.samplers.get(s)).is_some_and(Sampler::reads_mips)
}

/// A texture's spatial layout (`None` for a name the scene does not have).
pub fn texture_kind(scene: &Scene, texture: &str) -> Option<TextureKind> {
    scene.textures.get(texture).map(Texture::kind)
}

/// Whether a material draws with the scene's bake: a texture slot reads the atlas (UV set 1)
/// or a stage reads the per-vertex ambient occlusion.
pub fn reads_bake(m: &Material) -> bool {
    m.textures.iter().any(|t| t.uv_set == 1) || m.stages.iter().any(|s| s.args.contains(&Source::VertexOcclusion))
}
