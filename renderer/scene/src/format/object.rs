//! Objects: a mesh, its material and placement, and an optional impostor.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Something to draw.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Object {
    pub mesh: Mesh,
    /// Name of a material in `materials`.
    pub material: String,
    #[serde(default)]
    pub transform: Transform,
    /// Draw the object as a dynamic impostor: rendered first into a texture from
    /// `capture_eye`, then shown as a billboard facing the camera.
    pub impostor: Option<Impostor>,
}

/// A dynamic impostor: the object drawn into a `size`² texture by a camera at `capture_eye`
/// (default: the scene camera's eye, where the impostor is exact up to resampling) looking at
/// the object's origin, its bounding sphere filling the view; then a square billboard at the
/// origin, facing the camera, textured with that image (premultiplied alpha). Seen from
/// elsewhere than the capture point, the flat image shows the wrong side of the object.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Impostor {
    #[serde(default = "default_impostor_size")]
    pub size: u32,
    pub capture_eye: Option<[f32; 3]>,
}

fn default_impostor_size() -> u32 {
    128
}

/// Built-in meshes with their UV parametrisations, or an OBJ file.
#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Mesh {
    /// A plane in xz at y = 0, normal +y, centred at the origin; u along +x, v along +z,
    /// each 0..1 across the plane. Each grid cell is split along the diagonal from its
    /// (−x, −z) corner to its (+x, +z) corner.
    Plane {
        #[serde(default = "default_plane_size")]
        size: [f32; 2],
        /// Quads along each side; more gives Gouraud shading more vertices.
        #[serde(default = "default_subdivisions")]
        subdivisions: u32,
    },
    /// Two triangles (0,1,2) and (0,2,3) through four corners with four UVs; the normal
    /// follows the winding (counter-clockwise front faces).
    Quad { corners: [[f32; 3]; 4], uvs: [[f32; 2]; 4] },
    /// An axis-aligned box centred at the origin; each face carries the whole texture,
    /// upright when seen from outside with +y up. Top face: u along +x, v along +z (the −z
    /// edge is the image's top); bottom face: u along +x, v along −z.
    Cube {
        #[serde(default = "default_cube_size")]
        size: [f32; 3],
    },
    /// A UV sphere about the y axis: u = longitude / 2π from +z towards +x, v = 0 at the north
    /// pole (+y) to 1 at the south pole.
    Sphere {
        #[serde(default = "default_radius")]
        radius: f32,
        #[serde(default = "default_segments")]
        segments: u32,
        #[serde(default = "default_rings")]
        rings: u32,
    },
    /// An open cylinder about the y axis centred at the origin: u = angle / 2π as for the
    /// sphere, v = 0 at the top to 1 at the bottom.
    Cylinder {
        #[serde(default = "default_radius")]
        radius: f32,
        #[serde(default = "default_height")]
        height: f32,
        #[serde(default = "default_segments")]
        segments: u32,
    },
    /// A torus about the y axis: u around the main ring, v around the tube.
    Torus {
        #[serde(default = "default_major")]
        major_radius: f32,
        #[serde(default = "default_minor")]
        minor_radius: f32,
        #[serde(default = "default_segments")]
        segments: u32,
        #[serde(default = "default_rings")]
        rings: u32,
    },
    /// A Wavefront OBJ file relative to the scene file; normals are computed where it has none.
    Obj { file: String },
    /// Primitive `primitive` of mesh `mesh` of a glTF 2.0 file (`.gltf` or `.glb`, relative to
    /// the scene file), with its TEXCOORD_`uv_set` as the UVs; normals are computed where it
    /// has none (as for OBJ). With `second_uv_set`, TEXCOORD_`second_uv_set` is the mesh's UV
    /// set 1, which texture slots with `uv_set: 1` read (in place of a bake's atlas: a glTF
    /// occlusion map on TEXCOORD_1). Placing a whole file is `imports`'s work.
    Gltf {
        file: String,
        mesh: u32,
        primitive: u32,
        #[serde(default)]
        uv_set: u32,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        second_uv_set: Option<u32>,
    },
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
            Mesh::Gltf { .. } => "gltf",
        }
    }
}

fn default_plane_size() -> [f32; 2] {
    [2.0, 2.0]
}
fn default_subdivisions() -> u32 {
    1
}
fn default_cube_size() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn default_radius() -> f32 {
    0.5
}
fn default_height() -> f32 {
    1.0
}
fn default_segments() -> u32 {
    48
}
fn default_rings() -> u32 {
    24
}
fn default_major() -> f32 {
    0.5
}
fn default_minor() -> f32 {
    0.2
}

/// Placement of an object: either `matrix`, or translation · rotation · scale, with the
/// rotation given as `rotation_quat` [x, y, z, w] or `rotation_euler_deg` [x, y, z]
/// (applied x first, then y, then z: R = Rz · Ry · Rx).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    pub translation: Option<[f32; 3]>,
    pub rotation_quat: Option<[f32; 4]>,
    pub rotation_euler_deg: Option<[f32; 3]>,
    pub scale: Option<Scale>,
    /// A 4×4 matrix written as four rows (so the last column is the translation).
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// A uniform scale factor or one per axis.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}
