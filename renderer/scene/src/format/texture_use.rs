//! A texture read through a sampler: where its coordinates come from, how they are
//! transformed, animated and interpolated.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::object::Transform;

/// A texture read through a sampler, with its coordinates transformed.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TextureUse {
    /// Name of a texture in `textures`.
    pub texture: String,
    /// Name of a sampler in `samplers`.
    pub sampler: String,
    /// Which of the mesh's UV sets: 0, the mesh's own (every built-in mesh and OBJ file has
    /// one), or 1, the coordinates of the scene's `bake` atlas (texture slots only): for its
    /// `baked` maps, or a texture made for the atlas (a light map premultiplied into the
    /// surface texture from `footprint bake`'s files at the same `bake` settings).
    #[serde(default)]
    pub uv_set: u32,
    #[serde(default)]
    pub transform: UvTransform,
    /// Where the coordinates come from: the mesh's UVs (default), a projector
    /// parametrisation, or texture-coordinate generation (`wgsl/texgen/texgen.wgsl`).
    #[serde(default)]
    pub coordinates: TexCoordSource,
    /// The texture matrix, four rows, applied to the generated (s, t, r, q) before
    /// `transform`; the texture is read at (s/q, t/q) (and a cube at (s, t, r)).
    pub matrix: Option<[[f32; 4]; 4]>,
    /// The texture matrix or the transform keyed over the scene's `time`.
    pub animation: Option<TextureAnimation>,
    /// How the coordinates are interpolated across a triangle.
    #[serde(default)]
    pub interpolation: Interpolation,
}

/// The source of a texture use's coordinates. Projector parametrisations and `object_linear`
/// work in object space; `planar`, `cylindrical`, `spherical` and `box` first map the
/// object-space point p into the projector's frame, q = projector⁻¹ · p.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TexCoordSource {
    /// The mesh's own UVs.
    #[default]
    Natural,
    /// Parallel projection along the projector's z: s = x + ½, t = ½ − y (the unit square
    /// about the origin carries the image upright).
    Planar {
        #[serde(default)]
        projector: Transform,
    },
    /// About the projector's y axis, as the cylinder mesh: s = atan2(x, z) / 2π in [0, 1),
    /// t = ½ − y.
    Cylindrical {
        #[serde(default)]
        projector: Transform,
    },
    /// About the projector's origin, as the sphere mesh: s as cylindrical,
    /// t = acos(y / |q|) / π.
    Spherical {
        #[serde(default)]
        projector: Transform,
    },
    /// Planar along the major axis of the normal, each face as the cube mesh's: a unit cube
    /// at the projector's origin gets the cube's natural UVs.
    Box {
        #[serde(default)]
        projector: Transform,
    },
    /// Each of s, t, r, q is a plane (rows of `planes`) dotted with the object-space point.
    ObjectLinear {
        #[serde(default = "identity4")]
        planes: [[f32; 4]; 4],
    },
    /// Each of s, t, r, q is a plane dotted with the eye-space point; as in OpenGL the planes
    /// are transformed by the inverse of the modelview matrix in force when they were given:
    /// identity for `space: eye`, the camera's view matrix for `space: world`.
    EyeLinear {
        #[serde(default = "identity4")]
        planes: [[f32; 4]; 4],
        #[serde(default)]
        space: PlaneSpace,
    },
    /// OpenGL's sphere map: with u the unit eye-space position and r = u − 2(n·u)n,
    /// m = 2·sqrt(rx² + ry² + (rz + 1)²), s = rx/m + ½, t = ½ − ry/m (the image's top up).
    SphereMap,
    /// (s, t, r) = the world-space reflection of the view ray, for a cube texture (OpenGL's
    /// eye-space one rotated by the inverse view: a cube fixed in the world).
    ReflectionMap,
    /// (s, t, r) = the world-space unit normal, for a cube texture.
    NormalMap,
}

pub fn identity4() -> [[f32; 4]; 4] {
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
}

/// The space an `eye_linear` plane was given in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlaneSpace {
    /// The camera's frame: the texture stays fixed on the screen.
    #[default]
    Eye,
    /// The world: the texture stays fixed in the world as the camera moves.
    World,
}

/// How texture coordinates are interpolated between vertices.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// (s/w, t/w, r/w, q/w) and 1/w interpolated in screen space: exact.
    #[default]
    Perspective,
    /// (s, t, r, q) interpolated linearly in screen space (WGSL `@interpolate(linear)`), as
    /// the first PC games did: wrong under perspective. For per-vertex sources (natural,
    /// planar, object_linear, eye_linear).
    Affine,
}

/// Keys over time, linearly interpolated; before the first key the first holds, after the
/// last the last (or, with `repeat`, time wraps modulo the last key's time).
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TextureAnimation {
    pub keys: Vec<AnimationKey>,
    #[serde(default)]
    pub repeat: bool,
}

/// One key: the transform (offset, rotation, scale interpolated separately) or the whole
/// texture matrix (interpolated element by element); all keys of an animation give the same.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AnimationKey {
    /// Seconds, increasing from key to key.
    pub time: f32,
    pub transform: Option<UvTransform>,
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// uv' = offset + R(rotation) · (scale ⊙ uv): scale first, then rotate counter-clockwise (in
/// the u-right, v-down image plane that is clockwise on screen) by `rotation` radians about
/// the origin, then offset.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UvTransform {
    #[serde(default)]
    pub offset: [f32; 2],
    #[serde(default)]
    pub rotation: f32,
    #[serde(default = "default_scale2")]
    pub scale: [f32; 2],
}

fn default_scale2() -> [f32; 2] {
    [1.0, 1.0]
}

impl UvTransform {
    /// The map as two rows [a, b, c] of an affine matrix: u' = a·u + b·v + c (and v' likewise).
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        [[c * self.scale[0], -s * self.scale[1], self.offset[0]], [s * self.scale[0], c * self.scale[1], self.offset[1]]]
    }
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform { offset: [0.0, 0.0], rotation: 0.0, scale: default_scale2() }
    }
}
