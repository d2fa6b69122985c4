//! Triangles in world space and a bounding-volume hierarchy over them: the rays every part of
//! the bake traces (shadow rays, paths, occlusion rays) find their nearest or any hit here.

use super::Placed;
use glam::{Vec2, Vec3};

/// One triangle in world space.
#[derive(Debug, Clone, Copy)]
pub(super) struct Tri {
    pub(super) p: [Vec3; 3],
    /// Shading normals at the corners.
    pub(super) n: [Vec3; 3],
    pub(super) uv: [Vec2; 3],
    /// Unit geometric normal (counter-clockwise front).
    pub(super) ng: Vec3,
    pub(super) object: u32,
}

impl Tri {
    pub(super) fn point(&self, b: Vec3) -> Vec3 {
        self.p[0] * b.x + self.p[1] * b.y + self.p[2] * b.z
    }
    pub(super) fn normal(&self, b: Vec3) -> Vec3 {
        let n = (self.n[0] * b.x + self.n[1] * b.y + self.n[2] * b.z).normalize_or_zero();
        if n == Vec3::ZERO {
            self.ng
        } else {
            n
        }
    }
}

// --------------------------------------------------------------------------- rays

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle index into `order`; inner: index of the left child (right = +1).
    first: u32,
    /// Triangles of a leaf; 0 for an inner node.
    count: u32,
}

/// A bounding-volume hierarchy over triangles: median splits along the longest axis of the
/// centroids' bounds, at most four triangles a leaf.
pub(super) struct Bvh {
    pub(super) tris: Vec<Tri>,
    nodes: Vec<Node>,
    order: Vec<u32>,
}

pub(super) struct Hit {
    pub(super) tri: u32,
    /// Barycentric coordinates.
    pub(super) b: Vec3,
}

impl Bvh {
    pub(super) fn new(tris: Vec<Tri>) -> Bvh {
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = vec![Node { min: Vec3::ZERO, max: Vec3::ZERO, first: 0, count: 0 }];
        let centroid = |i: u32| (tris[i as usize].p[0] + tris[i as usize].p[1] + tris[i as usize].p[2]) / 3.0;
        // (node, first, count) still to split
        let mut todo = vec![(0usize, 0usize, order.len())];
        while let Some((node, first, count)) = todo.pop() {
            let items = &mut order[first..first + count];
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            let (mut clo, mut chi) = (lo, hi);
            for &i in items.iter() {
                for p in tris[i as usize].p {
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
                clo = clo.min(centroid(i));
                chi = chi.max(centroid(i));
            }
            nodes[node].min = lo;
            nodes[node].max = hi;
            let extent = chi - clo;
            if count <= 4 || extent.max_element() <= 0.0 {
                nodes[node].first = first as u32;
                nodes[node].count = count as u32;
                continue;
            }
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            let mid = count / 2;
            items.select_nth_unstable_by(mid, |&a, &b| centroid(a)[axis].total_cmp(&centroid(b)[axis]).then(a.cmp(&b)));
            let left = nodes.len();
            nodes.push(Node { min: lo, max: hi, first: 0, count: 0 });
            nodes.push(Node { min: lo, max: hi, first: 0, count: 0 });
            nodes[node].first = left as u32;
            todo.push((left, first, mid));
            todo.push((left + 1, first + mid, count - mid));
        }
        Bvh { tris, nodes, order }
    }

    fn slab(n: &Node, o: Vec3, inv: Vec3, t_max: f32) -> bool {
        let t0 = (n.min - o) * inv;
        let t1 = (n.max - o) * inv;
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(t_max);
        near <= far
    }

    /// The nearest hit along o + t·d with 0 < t < t_max (either side of a triangle), or with
    /// `any` the first found.
    pub(super) fn trace(&self, o: Vec3, d: Vec3, t_max: f32, any: bool) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let inv = d.recip();
        let mut best: Option<Hit> = None;
        let mut limit = t_max;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !Self::slab(node, o, inv, limit) {
                continue;
            }
            if node.count == 0 {
                stack[top] = node.first;
                stack[top + 1] = node.first + 1;
                top += 2;
                continue;
            }
            for &i in &self.order[node.first as usize..(node.first + node.count) as usize] {
                if let Some((t, b)) = intersect(&self.tris[i as usize], o, d) {
                    if t < limit {
                        limit = t;
                        best = Some(Hit { tri: i, b });
                        if any {
                            return best;
                        }
                    }
                }
            }
        }
        best
    }
}

/// Möller–Trumbore: the ray parameter t > 0 and the barycentric coordinates of the hit.
fn intersect(tri: &Tri, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
    let e1 = tri.p[1] - tri.p[0];
    let e2 = tri.p[2] - tri.p[0];
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let tv = o - tri.p[0];
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = d.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    (t > 0.0).then(|| (t, Vec3::new(1.0 - u - v, u, v)))
}

/// An object's triangles in world space, through its model matrix.
pub(super) fn world_triangles(obj: &Placed, object: u32) -> Vec<Tri> {
    let normal_matrix = obj.model.inverse().transpose();
    let v = &obj.mesh.vertices;
    obj.mesh
        .indices
        .chunks_exact(3)
        .map(|c| {
            let at = |k: usize| &v[c[k] as usize];
            let p = [0, 1, 2].map(|k| obj.model.transform_point3(Vec3::from(at(k).position)));
            let n = [0, 1, 2].map(|k| normal_matrix.transform_vector3(Vec3::from(at(k).normal)).normalize_or_zero());
            let mut ng = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            if obj.model.determinant() < 0.0 {
                ng = -ng; // a mirroring transform turns the winding around
            }
            Tri { p, n, uv: [0, 1, 2].map(|k| Vec2::from(at(k).uv)), ng, object }
        })
        .collect()
}
