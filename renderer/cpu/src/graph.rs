//! The frame as a small graph of passes, derived from the scene, and the render targets they
//! use: a target exists only when a pass draws into it or reads it, and a target no later pass
//! reads gives its texture to the next target of the same format and size.
//!
//! A scene without blending or mirrors is one `main` pass into the colour and depth targets,
//! as before the graph existed. Blended materials add a `blend` pass (colour and depth loaded,
//! objects back to front); a mirror adds the pass that makes its reflection: `mirror_texture`
//! (render to texture) or `mirror_reflection` (stencil), both with the camera reflected in the
//! mirror's plane and that plane as the near clip plane.

use crate::plan::{CubeRead, ProjectionVariant, ShaderKey, TexgenVariant};
use crate::prepare::Prepared;
use footprint_scene::transform::camera_matrices;
use footprint_scene::transform::object_matrix;
use footprint_scene::*;
use glam::{Mat4, Vec3, Vec4};
use std::ops::Range;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DepthFormat {
    Depth32,
    Depth24Stencil8,
}

/// How a draw uses the stencil buffer (reference value 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StencilUse {
    None,
    /// Write 1 where the surface is, and nothing to colour or depth.
    Mark,
    /// Draw only where the stencil is 1.
    Equal,
}

/// Everything that makes a render pipeline: the shader variant and the fixed-function state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PipelineKey {
    pub shader: ShaderKey,
    /// Colour and alpha equations.
    pub blend: Option<(BlendComponent, BlendComponent)>,
    pub depth_compare: CompareFunction,
    pub depth_write: bool,
    pub stencil: StencilUse,
    pub depth_format: DepthFormat,
    /// Multisampling (antialiasing's MSAA), and whether alpha becomes coverage.
    pub samples: u32,
    pub alpha_to_coverage: bool,
    /// The faces not drawn, on the screen of this draw's view.
    pub cull: Cull,
}

impl PipelineKey {
    /// The shader variant's name, then what differs from the plain main pass's state.
    pub fn name(&self) -> String {
        use footprint_scene::serde_name;
        let mut s = self.shader.name();
        if let Some((c, a)) = self.blend {
            let eq =
                |b: BlendComponent| format!("{}({},{})", serde_name(&b.operation), serde_name(&b.src_factor), serde_name(&b.dst_factor));
            s.push_str(&format!(" blend {} alpha {}", eq(c), eq(a)));
        }
        if self.depth_compare != CompareFunction::Less {
            s.push_str(&format!(" depth {}", serde_name(&self.depth_compare)));
        }
        if self.depth_write == self.blend.is_some() {
            s.push_str(if self.depth_write { " depth write" } else { " no depth write" });
        }
        match self.stencil {
            StencilUse::None => {}
            StencilUse::Mark => s.push_str(" stencil mark"),
            StencilUse::Equal => s.push_str(" stencil equal"),
        }
        if self.depth_format == DepthFormat::Depth24Stencil8 {
            s.push_str(" depth24plus-stencil8");
        }
        if self.samples > 1 {
            s.push_str(&format!("+msaa{}", self.samples));
        }
        if self.alpha_to_coverage {
            s.push_str("+alpha_to_coverage");
        }
        if self.cull != Cull::None {
            s.push_str(&format!(" cull {}", serde_name(&self.cull)));
        }
        s
    }
}

/// Which frame uniforms (camera) a draw uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Camera,
    Reflected,
    /// Face i of the dynamic environment cube map.
    Face(u8),
    /// The impostor's capture camera.
    Capture,
}

#[derive(Debug, Clone)]
pub struct Draw {
    pub batch: usize,
    /// Instances of the batch (0-based within it).
    pub instances: Range<u32>,
    pub pipeline: PipelineKey,
    pub view: View,
    pub blend_constant: Option<[f32; 4]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TargetFormat {
    Colour,
    Depth(DepthFormat),
}

/// A logical render target.
#[derive(Debug, Clone)]
pub struct Target {
    pub name: &'static str,
    pub format: TargetFormat,
    pub width: u32,
    pub height: u32,
    /// Read by a later pass as a texture.
    pub sampled: bool,
    /// Copied to the readback buffer after the last pass.
    pub read_back: bool,
    /// Array layers (6 for a cube map).
    pub layers: u32,
    /// Mip levels (a dynamic environment cube read through a sampler with mips has its chain,
    /// made after its six passes by `environment mips`; 1 everywhere else).
    pub mip_levels: u32,
}

impl Target {
    /// Targets with the same key can share one texture.
    pub fn key(&self) -> (TargetFormat, u32, u32, bool, bool, u32, u32) {
        (self.format, self.width, self.height, self.sampled, self.read_back, self.layers, self.mip_levels)
    }
}

#[derive(Debug, Clone)]
pub struct Pass {
    pub name: &'static str,
    pub colour: usize,
    /// The colour target's array layer drawn into.
    pub layer: u32,
    pub depth: usize,
    /// Keep what an earlier pass drew (else clear to the background).
    pub load_colour: bool,
    pub load_depth: bool,
    /// Whether a later pass loads the depth.
    pub store_depth: bool,
    /// Clear to transparent black rather than the background (an impostor's image).
    pub transparent: bool,
    /// Targets read as textures.
    pub reads: Vec<usize>,
    pub draws: Vec<Draw>,
}

pub struct Graph {
    pub targets: Vec<Target>,
    pub passes: Vec<Pass>,
    /// The texture each target lives in: indices into `textures` (first-use order).
    pub physical: Vec<usize>,
    /// Each texture's targets, the first naming it.
    pub textures: Vec<Vec<usize>>,
    /// The reflected camera's view-projection matrix and eye, when a mirror needs them.
    pub reflected: Option<(Mat4, Vec3)>,
    /// The view-projection matrix and eye of each face of a dynamic environment map.
    pub faces: Vec<(Mat4, Vec3)>,
    /// The impostor's capture camera (view-projection, eye), and its billboard's batch with
    /// the instance matrix that places the unit quad facing the camera.
    pub capture: Option<(Mat4, Vec3)>,
    pub billboard: Option<(usize, Mat4)>,
}

/// The depth state and blending of a material's draws.
pub fn material_state(m: &Material) -> (Option<(BlendComponent, BlendComponent)>, CompareFunction, bool) {
    let blend = m.blend.as_ref().map(|b| (b.color, b.alpha));
    (blend, m.depth_compare.unwrap_or(CompareFunction::Less), m.depth_write.unwrap_or(blend.is_none()))
}

/// Premultiplied alpha: C = Cs + (1 − As)·Cd.
const PREMULTIPLIED: BlendComponent =
    BlendComponent { operation: BlendOperation::Add, src_factor: BlendFactor::One, dst_factor: BlendFactor::OneMinusSrcAlpha };

/// The mirror's blend: C = α·surface + (1 − α)·reflection, A = α + (1 − α)·A_reflection.
const MIRROR_BLEND: (BlendComponent, BlendComponent) = (
    BlendComponent { operation: BlendOperation::Add, src_factor: BlendFactor::SrcAlpha, dst_factor: BlendFactor::OneMinusSrcAlpha },
    BlendComponent { operation: BlendOperation::Add, src_factor: BlendFactor::One, dst_factor: BlendFactor::OneMinusSrcAlpha },
);

impl Graph {
    /// The graph of `p` drawn as `scene` (which supersampling derives from `p.scene`) with
    /// `samples` samples a pixel: the passes of a dynamic environment map, an impostor and a
    /// mirror's reflection, then the main pass and the blended objects.
    pub fn of(p: &Prepared, scene: &Scene, samples: u32) -> Graph {
        let (w, h) = (scene.output.width, scene.output.height);
        let aspect = w as f32 / h as f32;
        let (view, proj) = camera_matrices(&scene.camera, aspect);
        let mut targets = vec![
            Target {
                name: "colour target",
                format: TargetFormat::Colour,
                width: w,
                height: h,
                sampled: false,
                read_back: true,
                layers: 1,
                mip_levels: 1,
            },
            Target {
                name: "depth target",
                format: TargetFormat::Depth(DepthFormat::Depth32),
                width: w,
                height: h,
                sampled: false,
                read_back: false,
                layers: 1,
                mip_levels: 1,
            },
        ];
        let frame = Frame::new(p, scene, samples);
        let mirror = (0..p.batches.len()).find_map(|b| frame.material(b).mirror.as_ref().map(|m| (b, m.method)));
        let reflected = mirror.map(|(b, _)| reflected_camera(p, b, view, proj));
        let mut passes = Vec::new();
        let faces = frame.environment_passes(&mut targets, &mut passes);
        let (capture, billboard_matrix) = frame.impostor_pass(&mut targets, &mut passes).unzip();
        let mut main = MainPass {
            draws: Vec::new(),
            reads: targets.iter().position(|t| t.name == "environment cube").into_iter().collect(),
            load_colour: false,
        };
        frame.mirror_passes(mirror, reflected, &mut targets, &mut passes, &mut main);
        frame.main_passes(view, main, &targets, &mut passes);
        let (physical, textures) = allocate(&targets, &passes);
        Graph {
            targets,
            passes,
            physical,
            textures,
            reflected: reflected.map(|(vp, eye, _)| (vp, eye)),
            faces,
            capture,
            billboard: billboard_matrix,
        }
    }

    pub fn pipelines(&self) -> std::collections::BTreeSet<PipelineKey> {
        self.passes.iter().flat_map(|p| p.draws.iter().map(|d| d.pipeline)).collect()
    }
}

/// What the passes of one frame share: the scene, the roles of its batches, and the pipeline
/// each batch is drawn with.
struct Frame<'a> {
    p: &'a Prepared,
    scene: &'a Scene,
    samples: u32,
    /// The batch of the environment-mapped material.
    shiny: Option<usize>,
    /// The impostor's billboard, and the batch of the object it shows.
    billboard: Option<usize>,
    captured: Option<usize>,
    /// The batches drawn with their instanced draws: neither blended, nor a mirror, the
    /// billboard or its object.
    opaque: Vec<usize>,
}

/// What the passes before the main pass leave it: its first draws (the mirror's), the targets
/// it reads, and whether it keeps the colour drawn before it.
struct MainPass {
    draws: Vec<Draw>,
    reads: Vec<usize>,
    load_colour: bool,
}

impl<'a> Frame<'a> {
    fn new(p: &'a Prepared, scene: &'a Scene, samples: u32) -> Frame<'a> {
        let material = |b: usize| &scene.materials[&p.batches[b].material];
        let shiny = (0..p.batches.len()).find(|&b| material(b).environment.is_some());
        let billboard = (0..p.batches.len()).find(|&b| p.batches[b].billboard);
        // The impostor's own object is drawn only into its texture.
        let captured = billboard
            .and_then(|bb| (0..p.batches.len()).find(|&b| !p.batches[b].billboard && p.batches[b].objects == p.batches[bb].objects));
        let opaque: Vec<usize> = (0..p.batches.len())
            .filter(|&b| material(b).blend.is_none() && material(b).mirror.is_none() && Some(b) != billboard && Some(b) != captured)
            .collect();
        Frame { p, scene, samples, shiny, billboard, captured, opaque }
    }

    fn material(&self, b: usize) -> &'a Material {
        &self.scene.materials[&self.p.batches[b].material]
    }

    /// The pipeline of batch `b`'s draws: its material's, or the billboard's.
    fn key(&self, b: usize, depth_format: DepthFormat) -> PipelineKey {
        if Some(b) == self.billboard {
            return billboard_key(self.samples, depth_format);
        }
        let (scene, samples) = (self.scene, self.samples);
        let m = self.material(b);
        let (blend, depth_compare, depth_write) = material_state(m);
        PipelineKey {
            shader: ShaderKey::of(scene, m),
            blend,
            depth_compare,
            depth_write,
            stencil: StencilUse::None,
            depth_format,
            samples,
            alpha_to_coverage: samples > 1 && m.alpha_to_coverage,
            cull: m.cull,
        }
    }

    /// Blended objects (and the billboard) are drawn one by one, farthest first (by the view
    /// depth of their origins; a stable sort keeps the scene's order among equals, so a
    /// surface drawn twice is drawn in the order given): (depth, batch, instance).
    fn blended(&self, view_matrix: Mat4) -> Vec<(f32, usize, u32)> {
        let (p, scene, billboard) = (self.p, self.scene, self.billboard);
        let mut items: Vec<(f32, usize, u32)> = Vec::new();
        for b in (0..p.batches.len()).filter(|&b| (self.material(b).blend.is_some() && !p.batches[b].billboard) || Some(b) == billboard) {
            for (k, &o) in p.batches[b].objects.iter().enumerate() {
                let origin = object_matrix(&scene.objects[o].transform).unwrap_or(Mat4::IDENTITY).col(3);
                items.push((-(view_matrix * origin).z, b, k as u32));
            }
        }
        items.sort_by(|a, b| b.0.total_cmp(&a.0));
        items
    }

    fn draw(&self, b: usize, instances: Range<u32>, pipeline: PipelineKey, view: View) -> Draw {
        Draw { batch: b, instances, pipeline, view, blend_constant: self.material(b).blend.as_ref().map(|x| x.constant) }
    }

    /// The draws of everything seen from `view_matrix` as `v`: the opaque batches, then the
    /// blended objects back to front.
    fn everything(&self, view_matrix: Mat4, v: View, depth_format: DepthFormat, stencil: StencilUse) -> Vec<Draw> {
        let (p, shiny) = (self.p, self.shiny);
        // The reflections leave out the shiny object that shows them.
        let opaque = self.opaque.iter().filter(|&&b| Some(b) != shiny || v == View::Camera || v == View::Reflected);
        // A mirror's reflection reverses the screen's winding; the cube faces' views draw both
        // sides (their orientation is the cube map's, not the camera's).
        let key = |b: usize| {
            let k = self.key(b, depth_format);
            let cull = match v {
                View::Camera => k.cull,
                View::Reflected => k.cull.mirrored(),
                _ => Cull::None,
            };
            PipelineKey { stencil, cull, ..k }
        };
        let mut draws: Vec<Draw> = opaque.map(|&b| self.draw(b, 0..p.batches[b].objects.len() as u32, key(b), v)).collect();
        draws.extend(self.blended(view_matrix).into_iter().map(|(_, b, k)| self.draw(b, k..k + 1, key(b), v)));
        draws
    }

    /// The six passes of a dynamic environment map, one per cube face into the layers of the
    /// `environment cube`; returns each face's view-projection matrix and eye.
    fn environment_passes(&self, targets: &mut Vec<Target>, passes: &mut Vec<Pass>) -> Vec<(Mat4, Vec3)> {
        let (p, scene) = (self.p, self.scene);
        let mut faces = Vec::new();
        if let Some(b) = self.shiny {
            let env = self.material(b).environment.as_ref();
            if let Some(EnvironmentSource::Dynamic { size }) = env.map(|e| &e.source) {
                let mips = env.is_some_and(|e| footprint_scene::uses::environment_mips(scene, e));
                let centre =
                    object_matrix(&scene.objects[p.batches[b].objects[0]].transform).unwrap_or(Mat4::IDENTITY).transform_point3(Vec3::ZERO);
                let (c, d) = (targets.len(), targets.len() + 1);
                targets.push(Target {
                    name: "environment cube",
                    format: TargetFormat::Colour,
                    width: *size,
                    height: *size,
                    sampled: true,
                    read_back: false,
                    layers: 6,
                    mip_levels: if mips { crate::image::mips::mip_level_count(*size, *size) } else { 1 },
                });
                targets.push(Target {
                    name: "environment depth",
                    format: TargetFormat::Depth(DepthFormat::Depth32),
                    width: *size,
                    height: *size,
                    sampled: false,
                    read_back: false,
                    layers: 1,
                    mip_levels: 1,
                });
                for (i, name) in CUBE_FACES.iter().enumerate() {
                    let (view, proj) = cube_face_camera(i, centre, scene.camera.near, scene.camera.far);
                    faces.push((proj * view, centre));
                    // A face draws only what its frustum may hold: a face that sees nothing
                    // is cleared to the background and nothing more (its pass has no draws;
                    // the layer must still be cleared, since seamless cube filtering reads
                    // across the edges of the faces that are drawn).
                    let mut draws = self.everything(view, View::Face(i as u8), DepthFormat::Depth32, StencilUse::None);
                    draws.retain(|d| {
                        d.instances
                            .clone()
                            .any(|k| in_face(i, centre, scene.camera.near, scene.camera.far, box_corners(p, scene, d.batch, k as usize)))
                    });
                    passes.push(Pass {
                        name,
                        colour: c,
                        layer: i as u32,
                        depth: d,
                        load_colour: false,
                        load_depth: false,
                        store_depth: false,
                        transparent: false,
                        reads: vec![],
                        draws,
                    });
                }
            }
        }
        faces
    }

    /// The `impostor` pass: the impostor's object drawn from the capture camera into the
    /// `impostor texture`. Returns the capture camera (view-projection, eye), and the
    /// billboard's batch with the instance matrix that places the unit quad facing the camera.
    fn impostor_pass(&self, targets: &mut Vec<Target>, passes: &mut Vec<Pass>) -> Option<((Mat4, Vec3), (usize, Mat4))> {
        let (p, scene) = (self.p, self.scene);
        let (Some(bb), Some(cb)) = (self.billboard, self.captured) else { return None };
        let o = &scene.objects[p.batches[cb].objects[0]];
        let imp = o.impostor.as_ref().expect("a billboard's object has an impostor");
        let model = object_matrix(&o.transform).unwrap_or(Mat4::IDENTITY);
        let centre = model.transform_point3(Vec3::ZERO);
        let radius = p.batches[cb]
            .mesh
            .vertices
            .iter()
            .map(|v| (model.transform_point3(Vec3::from(v.position)) - centre).length())
            .fold(0.0f32, f32::max)
            .max(1e-6);
        let eye = imp.capture_eye.map_or(Vec3::from(scene.camera.eye), Vec3::from);
        let distance = (eye - centre).length().max(1.01 * radius);
        // The bounding sphere fills the view; the billboard is the view's cross-section
        // at the centre, so seen from the capture point it covers exactly what was drawn.
        let half_angle = (radius / distance).min(0.99).asin();
        let cam = Camera {
            projection: Projection::Perspective,
            eye: eye.into(),
            target: centre.into(),
            up: scene.camera.up,
            fov_y_deg: 2.0 * half_angle.to_degrees(),
            ortho_height: 2.0,
            near: (distance - 1.01 * radius).max(1e-3 * distance),
            far: distance + 1.01 * radius,
        };
        let (view_m, proj_m) = camera_matrices(&cam, 1.0);
        let capture = (proj_m * view_m, eye);
        let half = distance * half_angle.tan();
        let n = (Vec3::from(scene.camera.eye) - centre).normalize();
        let right = Vec3::from(scene.camera.up).cross(n).normalize();
        let up = n.cross(right);
        let billboard_matrix =
            (bb, Mat4::from_cols((right * half).extend(0.0), (up * half).extend(0.0), n.extend(0.0), centre.extend(1.0)));
        let (c, d) = (targets.len(), targets.len() + 1);
        targets.push(Target {
            name: "impostor texture",
            format: TargetFormat::Colour,
            width: imp.size,
            height: imp.size,
            sampled: true,
            read_back: false,
            layers: 1,
            mip_levels: 1,
        });
        targets.push(Target {
            name: "impostor depth",
            format: TargetFormat::Depth(DepthFormat::Depth32),
            width: imp.size,
            height: imp.size,
            sampled: false,
            read_back: false,
            layers: 1,
            mip_levels: 1,
        });
        let draws = vec![self.draw(cb, 0..1, self.key(cb, DepthFormat::Depth32), View::Capture)];
        passes.push(Pass {
            name: "impostor",
            colour: c,
            layer: 0,
            depth: d,
            load_colour: false,
            load_depth: false,
            store_depth: false,
            transparent: true,
            reads: vec![],
            draws,
        });
        Some((capture, billboard_matrix))
    }

    /// The pass that makes the mirror's reflection, with the reflected camera's view: into a
    /// texture the main pass reads (`mirror_texture`), or into the colour target where the
    /// stencil marks the mirror (`mirror_reflection`, the main pass then keeping the colour
    /// and blending the mirror over it). The mirror's draw is the main pass's first.
    fn mirror_passes(
        &self,
        mirror: Option<(usize, MirrorMethod)>,
        reflected: Option<(Mat4, Vec3, Mat4)>,
        targets: &mut Vec<Target>,
        passes: &mut Vec<Pass>,
        main: &mut MainPass,
    ) {
        let (p, scene, samples) = (self.p, self.scene, self.samples);
        let (w, h) = (scene.output.width, scene.output.height);
        if let (Some((mb, method)), Some((_, _, reflected_view))) = (mirror, reflected) {
            let all = 0..p.batches[mb].objects.len() as u32;
            let plain = ShaderKey { mirror: false, ..ShaderKey::of(scene, self.material(mb)) };
            match method {
                MirrorMethod::RenderToTexture => {
                    targets.push(Target {
                        name: "mirror texture",
                        format: TargetFormat::Colour,
                        width: w,
                        height: h,
                        sampled: true,
                        read_back: false,
                        layers: 1,
                        mip_levels: 1,
                    });
                    targets.push(Target {
                        name: "mirror depth",
                        format: TargetFormat::Depth(DepthFormat::Depth32),
                        width: w,
                        height: h,
                        sampled: false,
                        read_back: false,
                        layers: 1,
                        mip_levels: 1,
                    });
                    let draws = self.everything(reflected_view, View::Reflected, DepthFormat::Depth32, StencilUse::None);
                    passes.push(Pass {
                        name: "mirror_texture",
                        colour: 2,
                        layer: 0,
                        depth: 3,
                        load_colour: false,
                        load_depth: false,
                        store_depth: false,
                        transparent: false,
                        reads: vec![],
                        draws,
                    });
                    main.reads.push(2);
                    main.draws.push(self.draw(mb, all, self.key(mb, DepthFormat::Depth32), View::Camera));
                }
                MirrorMethod::Stencil => {
                    targets.push(Target {
                        name: "depth-stencil target",
                        format: TargetFormat::Depth(DepthFormat::Depth24Stencil8),
                        width: w,
                        height: h,
                        sampled: false,
                        read_back: false,
                        layers: 1,
                        mip_levels: 1,
                    });
                    let mark = PipelineKey {
                        shader: plain,
                        blend: None,
                        depth_compare: CompareFunction::Always,
                        depth_write: false,
                        stencil: StencilUse::Mark,
                        depth_format: DepthFormat::Depth24Stencil8,
                        samples,
                        alpha_to_coverage: false,
                        cull: Cull::None,
                    };
                    let mut draws = vec![self.draw(mb, all.clone(), mark, View::Camera)];
                    draws.extend(self.everything(reflected_view, View::Reflected, DepthFormat::Depth24Stencil8, StencilUse::Equal));
                    passes.push(Pass {
                        name: "mirror_reflection",
                        colour: 0,
                        layer: 0,
                        depth: 2,
                        load_colour: false,
                        load_depth: false,
                        store_depth: false,
                        transparent: false,
                        reads: vec![],
                        draws,
                    });
                    main.load_colour = true;
                    let over = PipelineKey { shader: plain, blend: Some(MIRROR_BLEND), ..self.key(mb, DepthFormat::Depth32) };
                    main.draws.push(self.draw(mb, all, over, View::Camera));
                }
            }
        }
    }

    /// The `main` pass from the camera, after `main`'s draws, and a `blend` pass for the
    /// blended objects (and the billboard) when there are any.
    fn main_passes(&self, view: Mat4, main: MainPass, targets: &[Target], passes: &mut Vec<Pass>) {
        let p = self.p;
        let MainPass { draws: mut main_draws, reads: main_reads, load_colour } = main;
        // The mirror comes first in the main pass: what lies behind it then fails the depth
        // test instead of covering the reflection.
        main_draws.extend(
            self.opaque
                .iter()
                .map(|&b| self.draw(b, 0..p.batches[b].objects.len() as u32, self.key(b, DepthFormat::Depth32), View::Camera)),
        );
        let blend_draws: Vec<Draw> = self
            .blended(view)
            .into_iter()
            .map(|(_, b, k)| self.draw(b, k..k + 1, self.key(b, DepthFormat::Depth32), View::Camera))
            .collect();
        passes.push(Pass {
            name: "main",
            colour: 0,
            layer: 0,
            depth: 1,
            load_colour,
            load_depth: false,
            store_depth: !blend_draws.is_empty(),
            transparent: false,
            reads: main_reads,
            draws: main_draws,
        });
        if !blend_draws.is_empty() {
            let reads = targets.iter().position(|t| t.name == "impostor texture").into_iter().collect();
            passes.push(Pass {
                name: "blend",
                colour: 0,
                layer: 0,
                depth: 1,
                load_colour: true,
                load_depth: true,
                store_depth: false,
                transparent: false,
                reads,
                draws: blend_draws,
            });
        }
    }
}

/// The billboard's pipeline: unlit, its texture premultiplied by alpha, no depth written.
fn billboard_key(samples: u32, depth_format: DepthFormat) -> PipelineKey {
    PipelineKey {
        shader: ShaderKey {
            shading: Shading::Unlit,
            textured: true,
            lod_bias: false,
            method: SamplerMethod::Hardware,
            reconstruction: Reconstruction::Bilinear,
            alpha_test: false,
            stages: false,
            baked: false,
            mirror: false,
            environment: false,
            texgen: TexgenVariant::Off,
            cube: CubeRead::Off,
            volume: false,
            projection: ProjectionVariant::Off,
            view: OutputView::Shaded,
        },
        blend: Some((PREMULTIPLIED, PREMULTIPLIED)),
        depth_compare: CompareFunction::Less,
        depth_write: false,
        stencil: StencilUse::None,
        depth_format,
        samples,
        alpha_to_coverage: false,
        cull: Cull::None,
    }
}

/// The eight corners, in world space, of the bounding box of instance `k` of batch `b` (the
/// mesh's box through the model matrix: they hold the object's convex hull).
fn box_corners(p: &Prepared, scene: &Scene, b: usize, k: usize) -> [Vec3; 8] {
    let mesh = &p.batches[b].mesh;
    let (lo, hi) = mesh.vertices.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), v| {
        (lo.min(Vec3::from(v.position)), hi.max(Vec3::from(v.position)))
    });
    let model = object_matrix(&scene.objects[p.batches[b].objects[k]].transform).unwrap_or(Mat4::IDENTITY);
    std::array::from_fn(|i| model.transform_point3(Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2])))
}

/// Whether an object may reach into cube face `i`'s 90° frustum from `centre`: it does not
/// when all eight corners of its box lie outside one of the frustum's six planes
/// (conservative: an object near a frustum's edge may be kept and draw nothing).
fn in_face(i: usize, centre: Vec3, near: f32, far: f32, corners: [Vec3; 8]) -> bool {
    let (forward, right, down) = face_axes(i);
    // Each plane as a function ≥ 0 inside: depth − near, far − depth, depth ∓ d·side.
    let planes: [&dyn Fn(Vec3) -> f32; 6] = [
        &|d| d.dot(forward) - near,
        &|d| far - d.dot(forward),
        &|d| d.dot(forward) - d.dot(right),
        &|d| d.dot(forward) + d.dot(right),
        &|d| d.dot(forward) - d.dot(down),
        &|d| d.dot(forward) + d.dot(down),
    ];
    planes.iter().all(|f| corners.iter().any(|c| f(*c - centre) >= 0.0))
}

/// The passes of a dynamic environment map, in WebGPU's cube face order.
const CUBE_FACES: [&str; 6] = ["environment +x", "environment -x", "environment +y", "environment -y", "environment +z", "environment -z"];

/// Cube face `i`'s (forward, right (sc), down (tc)) directions.
fn face_axes(i: usize) -> (Vec3, Vec3, Vec3) {
    let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
    [(x, -z, -y), (-x, z, -y), (y, x, z), (-y, x, -z), (z, x, -y), (-z, -x, -y)][i]
}

/// The camera of cube face `i` at `centre`: 90° square frusta whose image axes are the cube
/// map's (WebGPU/Vulkan face selection: u follows sc, v follows tc, v down), so the face is
/// sampled as drawn. The view matrix's rows are the image's right, up and backward
/// directions; for half the faces that is a reflection, which only flips the winding (no
/// culling here).
pub fn cube_face_camera(i: usize, centre: Vec3, near: f32, far: f32) -> (Mat4, Mat4) {
    let (forward, right, down) = face_axes(i);
    let up = -down;
    let back = -forward;
    let view = Mat4::from_cols(
        Vec4::new(right.x, up.x, back.x, 0.0),
        Vec4::new(right.y, up.y, back.y, 0.0),
        Vec4::new(right.z, up.z, back.z, 0.0),
        Vec4::new(-right.dot(centre), -up.dot(centre), -back.dot(centre), 1.0),
    );
    let camera = Camera {
        projection: Projection::Perspective,
        eye: centre.into(),
        target: (centre + forward).into(),
        up: up.into(),
        fov_y_deg: 90.0,
        ortho_height: 2.0,
        near,
        far,
    };
    (view, camera_matrices(&camera, 1.0).1)
}

/// Give each target a texture: a new one at its first use unless a texture with the same
/// format, size and usage is free — one whose targets no later pass uses. The colour target
/// is read back after the last pass, so it is never free.
pub fn allocate(targets: &[Target], passes: &[Pass]) -> (Vec<usize>, Vec<Vec<usize>>) {
    let uses = |t: usize, p: &Pass| p.colour == t || p.depth == t || p.reads.contains(&t);
    let last_use: Vec<usize> = (0..targets.len())
        .map(|t| if targets[t].read_back { usize::MAX } else { passes.iter().rposition(|p| uses(t, p)).unwrap_or(0) })
        .collect();
    let mut physical = vec![usize::MAX; targets.len()];
    let mut textures: Vec<Vec<usize>> = Vec::new();
    let mut free: Vec<usize> = Vec::new();
    for (i, pass) in passes.iter().enumerate() {
        let mut order = vec![pass.colour, pass.depth];
        order.extend(&pass.reads);
        for t in order {
            if physical[t] != usize::MAX {
                continue;
            }
            // The colour and depth targets (0 and 1) are the engine's own textures: they take
            // and give none.
            match free.iter().position(|&x| t >= 2 && targets[textures[x][0]].key() == targets[t].key()) {
                Some(k) => {
                    let x = free.remove(k);
                    textures[x].push(t);
                    physical[t] = x;
                }
                None => {
                    physical[t] = textures.len();
                    textures.push(vec![t]);
                }
            }
        }
        for t in 2..targets.len() {
            if last_use[t] == i && physical[t] != usize::MAX {
                free.push(physical[t]);
            }
        }
    }
    (physical, textures)
}

/// The camera reflected in the mirror's plane, for the batch `b` holding the mirror: its
/// view-projection matrix, eye and view matrix. The projection's near plane is replaced by the
/// mirror's plane (Lengyel's oblique near plane), so what lies behind the mirror is clipped
/// without a clip distance in the shaders.
fn reflected_camera(p: &Prepared, b: usize, view: Mat4, proj: Mat4) -> (Mat4, Vec3, Mat4) {
    let batch = &p.batches[b];
    let model = object_matrix(&p.scene.objects[batch.objects[0]].transform).unwrap_or(Mat4::IDENTITY);
    let v0 = &batch.mesh.vertices[0];
    let point = model.transform_point3(Vec3::from(v0.position));
    let mut normal = model.inverse().transpose().transform_vector3(Vec3::from(v0.normal)).normalize();
    let eye = Vec3::from(p.scene.camera.eye);
    // The reflecting side is the eye's.
    if normal.dot(eye - point) < 0.0 {
        normal = -normal;
    }
    let d = -normal.dot(point);
    // x' = x − 2 (n·x + d) n
    let n = normal;
    let reflect = Mat4::from_cols(
        Vec4::new(1.0 - 2.0 * n.x * n.x, -2.0 * n.y * n.x, -2.0 * n.z * n.x, 0.0),
        Vec4::new(-2.0 * n.x * n.y, 1.0 - 2.0 * n.y * n.y, -2.0 * n.z * n.y, 0.0),
        Vec4::new(-2.0 * n.x * n.z, -2.0 * n.y * n.z, 1.0 - 2.0 * n.z * n.z, 0.0),
        Vec4::new(-2.0 * d * n.x, -2.0 * d * n.y, -2.0 * d * n.z, 1.0),
    );
    let reflected_view = view * reflect;
    // The clip plane (keep n·x + d ≥ 0) in the reflected view's space: planes transform by
    // the inverse transpose.
    let plane = reflected_view.inverse().transpose() * Vec4::new(n.x, n.y, n.z, d);
    (oblique(proj, plane) * reflected_view, reflect.transform_point3(eye), reflected_view)
}

/// Replace the projection's near plane (WebGPU: z_clip ≥ 0) by `plane` (view space, kept
/// side positive), choosing the scale so that the far plane still passes through the far
/// frustum corner on the plane's side (Lengyel 2005, for a [0, 1] depth range).
pub fn oblique(proj: Mat4, plane: Vec4) -> Mat4 {
    let clip_plane = proj.inverse().transpose() * plane;
    let corner = proj.inverse() * Vec4::new(clip_plane.x.signum(), clip_plane.y.signum(), 1.0, 1.0);
    let w_row = proj.row(3);
    let z_row = plane * (w_row.dot(corner) / plane.dot(corner));
    let mut m = proj.transpose();
    m.z_axis = z_row;
    m.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(name: &'static str, format: TargetFormat, read_back: bool) -> Target {
        Target { name, format, width: 8, height: 8, sampled: false, read_back, layers: 1, mip_levels: 1 }
    }
    fn pass(colour: usize, depth: usize) -> Pass {
        Pass {
            name: "p",
            colour,
            layer: 0,
            depth,
            load_colour: false,
            load_depth: false,
            store_depth: false,
            transparent: false,
            reads: vec![],
            draws: vec![],
        }
    }

    #[test]
    fn a_target_no_later_pass_uses_gives_its_texture_to_the_next_of_its_kind() {
        let d = TargetFormat::Depth(DepthFormat::Depth32);
        let mut sampled = t("sampled colour", TargetFormat::Colour, false);
        sampled.sampled = true;
        let targets =
            [t("colour", TargetFormat::Colour, true), t("depth", d, false), sampled, t("depth a", d, false), t("depth b", d, false)];
        // Pass 0 draws into 2 and 3; pass 1 into 0 and 4, reading 2: 4 takes 3's texture,
        // which no later pass uses; the main pass's depth (1) has its own all the same.
        let mut second = pass(0, 4);
        second.reads = vec![2];
        let mut main = pass(0, 1);
        main.reads = vec![2];
        let (physical, textures) = allocate(&targets, &[pass(2, 3), second, main.clone()]);
        assert_eq!(physical, vec![2, 3, 0, 1, 1]);
        assert_eq!(textures, vec![vec![2], vec![3, 4], vec![0], vec![1]]);
        // While 3 is still read by the pass that draws into 4, 4 gets its own texture.
        let mut second = pass(0, 4);
        second.reads = vec![3];
        let (physical, _) = allocate(&targets, &[pass(2, 3), second, main]);
        assert_eq!(physical, vec![2, 4, 0, 1, 3]);
    }

    #[test]
    fn the_oblique_projection_clips_at_the_plane_and_keeps_the_far_corner() {
        let cam = Camera {
            projection: Projection::Perspective,
            eye: [0.0; 3],
            target: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            fov_y_deg: 60.0,
            ortho_height: 2.0,
            near: 0.1,
            far: 10.0,
        };
        let (_, proj) = camera_matrices(&cam, 1.0);
        // Keep y ≥ -0.5·(−z) − 0.2, an oblique plane through the frustum.
        let plane = Vec4::new(0.0, 1.0, 0.5, 0.2).normalize();
        let m = oblique(proj, plane);
        for p in [Vec4::new(0.1, -0.3, -1.0, 1.0), Vec4::new(0.0, 0.2, -3.0, 1.0), Vec4::new(-0.4, -1.0, -2.0, 1.0)] {
            let c = m * p;
            assert_eq!(c.z >= 0.0, plane.dot(p) >= 0.0, "{p}: z {} plane {}", c.z, plane.dot(p));
            assert!((c.x - (proj * p).x).abs() < 1e-6 && (c.w - (proj * p).w).abs() < 1e-6);
        }
    }
}
