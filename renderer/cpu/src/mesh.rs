//! Triangle meshes on the CPU: the built-in shapes with their UV parametrisations, OBJ files,
//! and the flat-shading expansion.

use footprint_scene::gltf_file::{self, data::GltfData};
use footprint_scene::Mesh;
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};
use std::path::Path;

/// The vertex the shaders read. `shade_point` is where the light model is evaluated for flat
/// shading (the triangle's centroid); for the other models it equals `position`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub shade_point: [f32; 3],
}

#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    /// Counter-clockwise (seen from the front) triangles.
    pub indices: Vec<u32>,
}

impl MeshData {
    fn push(&mut self, p: Vec3, n: Vec3, uv: Vec2) -> u32 {
        self.vertices.push(Vertex { position: p.into(), normal: n.into(), uv: uv.into(), shade_point: p.into() });
        self.vertices.len() as u32 - 1
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// One vertex per triangle corner, each with the face's geometric normal and centroid, so
    /// the light model gives one colour per triangle.
    pub fn flat(&self) -> MeshData {
        let mut out = MeshData::default();
        for tri in self.indices.chunks_exact(3) {
            let v: Vec<Vertex> = tri.iter().map(|&i| self.vertices[i as usize]).collect();
            let p: Vec<Vec3> = v.iter().map(|v| Vec3::from(v.position)).collect();
            let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            let centroid = (p[0] + p[1] + p[2]) / 3.0;
            for vert in v {
                out.vertices.push(Vertex { normal: n.into(), shade_point: centroid.into(), ..vert });
                out.indices.push(out.vertices.len() as u32 - 1);
            }
        }
        out
    }
}

/// A (rows+1)×(cols+1) vertex grid, each row top to bottom in v; `outward_rows_down` says
/// whether increasing row index runs "down" relative to the surface's right-hand frame, which
/// decides the winding that keeps the triangles counter-clockwise seen from outside.
fn grid(rows: u32, cols: u32, outward_rows_down: bool, mut vertex: impl FnMut(u32, u32) -> (Vec3, Vec3)) -> MeshData {
    let mut m = MeshData::default();
    for i in 0..=rows {
        for j in 0..=cols {
            let (p, n) = vertex(i, j);
            m.push(p, n, Vec2::new(j as f32 / cols as f32, i as f32 / rows as f32));
        }
    }
    let idx = |i: u32, j: u32| i * (cols + 1) + j;
    for i in 0..rows {
        for j in 0..cols {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            let tris = if outward_rows_down { [[a, b, c], [a, c, d]] } else { [[a, c, b], [a, d, c]] };
            for t in tris {
                let p: Vec<Vec3> = t.iter().map(|&k| Vec3::from(m.vertices[k as usize].position)).collect();
                // Skip the zero-area triangles where a row collapses to a pole.
                if (p[1] - p[0]).cross(p[2] - p[0]).length_squared() > 0.0 {
                    m.indices.extend(t);
                }
            }
        }
    }
    m
}

/// Build a built-in mesh, or load an OBJ file relative to `base_dir`.
pub fn build(mesh: &Mesh, base_dir: &Path) -> Result<MeshData, String> {
    Ok(match mesh {
        Mesh::Plane { size, subdivisions } => {
            let n = *subdivisions;
            // Rows run along +z (v), columns along +x (u); rows going +z is "down" in the
            // frame (right = +x, up = -z) whose normal is +y.
            grid(n, n, true, |i, j| {
                let p = Vec3::new((j as f32 / n as f32 - 0.5) * size[0], 0.0, (i as f32 / n as f32 - 0.5) * size[1]);
                (p, Vec3::Y)
            })
        }
        Mesh::Quad { corners, uvs } => {
            let c: Vec<Vec3> = corners.iter().map(|c| Vec3::from(*c)).collect();
            let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
            let mut m = MeshData::default();
            for k in 0..4 {
                m.push(c[k], n, Vec2::from(uvs[k]));
            }
            m.indices = vec![0, 1, 2, 0, 2, 3];
            m
        }
        Mesh::Cube { size } => {
            let h = Vec3::from(*size) * 0.5;
            let mut m = MeshData::default();
            // (outward normal, right, up) seen from outside; right × up = normal.
            let faces = [
                (Vec3::Z, Vec3::X, Vec3::Y),
                (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
                (Vec3::X, Vec3::NEG_Z, Vec3::Y),
                (Vec3::NEG_X, Vec3::Z, Vec3::Y),
                (Vec3::Y, Vec3::X, Vec3::NEG_Z),
                (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            ];
            for (n, r, u) in faces {
                let base = m.vertices.len() as u32;
                for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    let p = (n + r * s + u * t) * h;
                    m.push(p, n, Vec2::new((s + 1.0) / 2.0, (1.0 - t) / 2.0));
                }
                m.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            }
            m
        }
        Mesh::Sphere { radius, segments, rings } => grid(*rings, *segments, true, |i, j| {
            let (theta, phi) = (PI * i as f32 / *rings as f32, TAU * j as f32 / *segments as f32);
            // Exactly on the axis at the poles, so the collapsed triangles there are dropped.
            let sin_theta = if i == 0 || i == *rings { 0.0 } else { theta.sin() };
            let n = Vec3::new(sin_theta * phi.sin(), theta.cos(), sin_theta * phi.cos());
            (n * *radius, n)
        }),
        Mesh::Cylinder { radius, height, segments } => grid(1, *segments, true, |i, j| {
            let phi = TAU * j as f32 / *segments as f32;
            let n = Vec3::new(phi.sin(), 0.0, phi.cos());
            (n * *radius + Vec3::Y * height * (0.5 - i as f32), n)
        }),
        Mesh::Torus { major_radius, minor_radius, segments, rings } => {
            // v goes round the tube from the outer equator upward: rows run "up".
            grid(*rings, *segments, false, |i, j| {
                let (theta, phi) = (TAU * i as f32 / *rings as f32, TAU * j as f32 / *segments as f32);
                let n = Vec3::new(theta.cos() * phi.sin(), theta.sin(), theta.cos() * phi.cos());
                let centre = Vec3::new(phi.sin(), 0.0, phi.cos()) * *major_radius;
                (centre + n * *minor_radius, n)
            })
        }
        Mesh::Obj { file } => load_obj(&base_dir.join(file))?,
        Mesh::Gltf { file, mesh, primitive, uv_set, .. } => {
            let data = GltfData::open(&base_dir.join(file)).map_err(|ps| gltf_file::located(file, &ps))?;
            from_gltf(&data, file, *mesh, *primitive, *uv_set, None)?.0
        }
    })
}

/// A mesh's second UV set, one (u, v) per vertex.
pub type SecondUvs = Vec<[f32; 2]>;

/// A glTF primitive as a mesh (its positions, normals and the UV set asked for, as the file
/// gives them; normals computed as for OBJ where it has none), and its second UV set per
/// vertex where `second_uv_set` asks for one. Errors name the file and the glTF JSON pointer.
pub fn from_gltf(
    data: &GltfData,
    file: &str,
    mesh: u32,
    primitive: u32,
    uv_set: u32,
    second_uv_set: Option<u32>,
) -> Result<(MeshData, Option<SecondUvs>), String> {
    let p = data.primitive(mesh as usize, primitive as usize, uv_set, second_uv_set).map_err(|e| gltf_file::located(file, &[e]))?;
    let mut m = MeshData::default();
    let normals: Vec<Vec3> = match &p.normals {
        Some(n) => n.iter().map(|n| Vec3::from(*n).normalize_or_zero()).collect(),
        None => {
            let mut acc = vec![Vec3::ZERO; p.positions.len()];
            for t in p.indices.chunks_exact(3) {
                let (a, b, c) = (
                    Vec3::from(p.positions[t[0] as usize]),
                    Vec3::from(p.positions[t[1] as usize]),
                    Vec3::from(p.positions[t[2] as usize]),
                );
                let n = (b - a).cross(c - a);
                for &k in t {
                    acc[k as usize] += n;
                }
            }
            acc.into_iter().map(Vec3::normalize_or_zero).collect()
        }
    };
    m.vertices.reserve(p.positions.len());
    for k in 0..p.positions.len() {
        m.push(Vec3::from(p.positions[k]), normals[k], Vec2::from(p.uvs[k]));
    }
    m.indices = p.indices;
    if m.indices.is_empty() {
        return Err(format!("{file}: /meshes/{mesh}/primitives/{primitive}: the primitive has no triangles"));
    }
    Ok((m, p.second_uvs))
}

/// Load a Wavefront OBJ (all its models, triangulated). OBJ's v runs upward from the bottom
/// of the image, so v is flipped to this format's top-left convention. Missing normals are
/// computed as area-weighted vertex normals; missing UVs are zero.
fn load_obj(path: &Path) -> Result<MeshData, String> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    // Read the file ourselves (a regular file, size-limited), and never open the material
    // libraries it names: footprint does not use them, and a path there could be a FIFO.
    let bytes = footprint_scene::limits::read_regular_file(path, footprint_scene::limits::MAX_ASSET_FILE_BYTES)?;
    let (models, _materials) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &opts, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut m = MeshData::default();
    for model in models {
        let mesh = model.mesh;
        let base = m.vertices.len() as u32;
        let count = mesh.positions.len() / 3;
        let mut normals = vec![Vec3::ZERO; count];
        let has_normals = mesh.normals.len() == mesh.positions.len();
        let pos = |k: usize| Vec3::new(mesh.positions[3 * k], mesh.positions[3 * k + 1], mesh.positions[3 * k + 2]);
        if has_normals {
            for (k, n) in normals.iter_mut().enumerate() {
                *n = Vec3::new(mesh.normals[3 * k], mesh.normals[3 * k + 1], mesh.normals[3 * k + 2]);
            }
        } else {
            for t in mesh.indices.chunks_exact(3) {
                let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
                let n = (pos(b) - pos(a)).cross(pos(c) - pos(a));
                for k in [a, b, c] {
                    normals[k] += n;
                }
            }
        }
        for (k, n) in normals.iter().enumerate() {
            let uv = if mesh.texcoords.len() >= 2 * (k + 1) {
                Vec2::new(mesh.texcoords[2 * k], 1.0 - mesh.texcoords[2 * k + 1])
            } else {
                Vec2::ZERO
            };
            let p = pos(k);
            if !p.is_finite() {
                return Err(format!("{}: vertex {k} is not a finite position", path.display()));
            }
            if (has_normals && !n.is_finite()) || !uv.is_finite() {
                return Err(format!("{}: vertex {k} has a normal or texture coordinate that is not finite", path.display()));
            }
            m.push(p, n.normalize_or_zero(), uv);
        }
        m.indices.extend(mesh.indices.iter().map(|i| base + i));
    }
    if m.indices.is_empty() {
        return Err(format!("{} has no triangles", path.display()));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn built(mesh: Mesh) -> MeshData {
        build(&mesh, Path::new(".")).unwrap()
    }

    /// Every triangle's winding agrees with its vertices' normals (counter-clockwise from
    /// outside) and every normal has unit length.
    fn assert_outward(m: &MeshData) {
        assert!(!m.indices.is_empty());
        for t in m.indices.chunks_exact(3) {
            let v: Vec<&Vertex> = t.iter().map(|&i| &m.vertices[i as usize]).collect();
            let p: Vec<Vec3> = v.iter().map(|v| Vec3::from(v.position)).collect();
            let face = (p[1] - p[0]).cross(p[2] - p[0]);
            for vert in v {
                let n = Vec3::from(vert.normal);
                assert!((n.length() - 1.0).abs() < 1e-4);
                assert!(face.dot(n) > 0.0, "triangle {t:?} winds against its normal");
            }
        }
    }

    #[test]
    fn built_in_meshes_wind_outward() {
        assert_outward(&built(Mesh::Plane { size: [2.0, 3.0], subdivisions: 4 }));
        assert_outward(&built(Mesh::Cube { size: [1.0, 2.0, 3.0] }));
        assert_outward(&built(Mesh::Sphere { radius: 1.0, segments: 12, rings: 6 }));
        assert_outward(&built(Mesh::Cylinder { radius: 1.0, height: 2.0, segments: 12 }));
        assert_outward(&built(Mesh::Torus { major_radius: 1.0, minor_radius: 0.3, segments: 12, rings: 8 }));
    }

    #[test]
    fn sphere_uv_follows_the_documented_parametrisation() {
        let m = built(Mesh::Sphere { radius: 2.0, segments: 4, rings: 2 });
        // Row 1 is the equator; column 1 is a quarter turn from +z towards +x.
        let v = m.vertices[(4 + 1) + 1];
        assert_eq!(v.uv, [0.25, 0.5]);
        assert!((Vec3::from(v.position) - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-5);
        assert!(m.vertices[0].position[1] > 1.99, "v = 0 is the north pole");
    }

    #[test]
    fn plane_uv_runs_along_x_and_z() {
        let m = built(Mesh::Plane { size: [4.0, 2.0], subdivisions: 1 });
        let at = |u: f32, v: f32| m.vertices.iter().find(|x| x.uv == [u, v]).unwrap().position;
        assert_eq!(at(0.0, 0.0), [-2.0, 0.0, -1.0]);
        assert_eq!(at(1.0, 1.0), [2.0, 0.0, 1.0]);
    }

    #[test]
    fn cube_faces_are_upright_from_outside() {
        let m = built(Mesh::Cube { size: [2.0, 2.0, 2.0] });
        // Front face (+z): uv (0,0) is its top-left corner seen from +z: (-1, 1, 1).
        let front: Vec<&Vertex> = m.vertices.iter().filter(|v| v.normal == [0.0, 0.0, 1.0]).collect();
        assert_eq!(front.iter().find(|v| v.uv == [0.0, 0.0]).unwrap().position, [-1.0, 1.0, 1.0]);
    }

    #[test]
    fn flat_expansion_gives_each_corner_the_face_normal_and_centroid() {
        let m = built(Mesh::Sphere { radius: 1.0, segments: 6, rings: 3 }).flat();
        assert_outward(&m);
        for t in m.vertices.chunks_exact(3) {
            assert!(t.iter().all(|v| v.normal == t[0].normal && v.shade_point == t[0].shade_point));
        }
    }

    #[test]
    fn obj_without_normals_gets_computed_ones_and_flipped_v() {
        let dir = std::env::temp_dir().join(format!("footprint-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tri.obj");
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n").unwrap();
        let m = built(Mesh::Obj { file: path.to_string_lossy().into() });
        assert_eq!(m.triangle_count(), 1);
        assert_eq!(m.vertices[0].normal, [0.0, 0.0, 1.0]);
        assert_eq!(m.vertices[0].uv, [0.0, 1.0]);
        assert!(build(&Mesh::Obj { file: "missing.obj".into() }, &dir).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
