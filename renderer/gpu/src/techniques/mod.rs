//! One folder per technique, each with its pipelines, passes and shader parts; its WGSL is in
//! the mirrored `wgsl/<technique>/` folder. `Techniques` is the one list of what they keep
//! between frames: the engine holds it and asks each technique for what a frame needs.

pub mod antialiasing;
pub mod bake;
pub mod bc1;
pub mod filtering;
pub mod mipgen;
pub mod multipass;
pub mod projection;
pub mod texgen;
pub mod volume;

/// What the techniques keep between frames. Texgen, the bake and BC1 keep nothing of their
/// own: their shader parts are assembled per variant, texgen's uniforms live in projection's
/// bind group 2, BC1 textures in the engine's texture cache.
pub struct Techniques {
    /// RIP maps and summed-area tables, their layouts and caches.
    pub filtering: filtering::Filtering,
    /// Combiner stages' texture slots and environment maps' cube: their layouts.
    pub multipass: multipass::Multipass,
    /// Post-process pipelines, extra targets and coverage offsets.
    pub antialiasing: antialiasing::State,
    /// GPU mip generation, made when a texture first needs it.
    pub mipgen: Option<mipgen::MipGen>,
    /// Texgen's and projection's layouts and the shadow maps' depth pipelines, made when a
    /// scene first needs them.
    pub projection: Option<projection::State>,
    /// 3D textures' layout and mip pipeline.
    pub volume: volume::State,
}

impl Techniques {
    /// The layouts every frame may use are made with the engine (they share its frame layout);
    /// the rest when a scene first needs it.
    pub fn new(device: &wgpu::Device, frame_layout: &wgpu::BindGroupLayout) -> Techniques {
        Techniques {
            filtering: filtering::Filtering::new(device, frame_layout),
            multipass: multipass::Multipass::new(device, frame_layout),
            antialiasing: Default::default(),
            mipgen: None,
            projection: None,
            volume: volume::State::new(device),
        }
    }
}
