//! Light maps and ambient occlusion, baked by the renderer itself on the CPU.
//!
//! The lecture's light mapping: view-independent diffuse light stored in a texture that a
//! surface reads through a second set of texture coordinates. A bake
//! 1. cuts every lit object into charts — edge-connected coplanar triangles share one (the
//!    lecture's "single map for a group of coplanar polys");
//! 2. packs all charts into one square atlas in [0, 1]², `padding` texels apart, at the
//!    largest scale (texels per world unit, the same for every chart) that fits;
//! 3. evaluates the light at the centre of every texel a triangle covers: the direct diffuse
//!    light of each of the scene's lights with a shadow ray, plus `bounces` indirect bounces
//!    by Monte Carlo path tracing with `samples` cosine-weighted paths per texel;
//! 4. dilates each chart outwards into its padding, so that bilinear filtering at a chart's
//!    border reads the chart's own values and never the empty texels between charts.
//!
//! Units: a light-map value M is what the Phong model's diffuse term multiplies k_d by, so a
//! light's direct share is exactly colour × intensity × attenuation × spot × max(N·L, 0), and a
//! lit surface reflects k_d × texture × M. For the indirect light the surface is Lambertian
//! with albedo ρ = k_d × texture: M_ind(x) = (1/π) ∫ ρ(y) M(y) cos θ dω over the hemisphere,
//! which cosine-weighted directions (pdf cos θ / π) estimate as the mean of ρ(y) M(y) over the
//! paths. Specular light is view-dependent and not baked; unlit materials neither reflect nor
//! emit (except one that draws with the bake: its light comes from the map, so it is baked as
//! a lit surface of its `diffuse` colour); a ray that hits the back of a face stops there (one-sided lighting, as when drawing).
//!
//! Ambient occlusion is the cosine-weighted fraction of the hemisphere from which the
//! environment is visible, baked per texel (an atlas of its own) and per vertex, against the
//! object's own geometry (the lecture's per-object map, valid wherever the object moves) or
//! the whole scene.
//!
//! Deterministic: each texel and vertex draws from its own random stream (seed, index), and
//! the threads split the work into fixed ranges, so the bytes do not depend on the number of
//! threads or the order they finish in.

use crate::image::Rgba8;
use crate::prepare::{Batch, PreparedTexture};
use footprint_scene::error::Failure;
use footprint_scene::uses::reads_bake;
use footprint_scene::{serde_name, BakedMap};
use std::sync::Arc;
use footprint_scene::transform::object_matrix;
use crate::mesh::MeshData;
use crate::prepare::Prepared;
use footprint_scene::{AddressMode, Light, Occluders, Scene, Shading};
use crate::rng::SplitMix64 as Rng;
use glam::{Mat4, Vec2, Vec3};
use std::f32::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One triangle in world space.
#[derive(Debug, Clone, Copy)]
struct Tri {
    p: [Vec3; 3],
    /// Shading normals at the corners.
    n: [Vec3; 3],
    uv: [Vec2; 3],
    /// Unit geometric normal (counter-clockwise front).
    ng: Vec3,
    object: u32,
}

impl Tri {
    fn point(&self, b: Vec3) -> Vec3 {
        self.p[0] * b.x + self.p[1] * b.y + self.p[2] * b.z
    }
    fn normal(&self, b: Vec3) -> Vec3 {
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
struct Bvh {
    tris: Vec<Tri>,
    nodes: Vec<Node>,
    order: Vec<u32>,
}

struct Hit {
    tri: u32,
    /// Barycentric coordinates.
    b: Vec3,
}

impl Bvh {
    fn new(tris: Vec<Tri>) -> Bvh {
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
            let axis = if extent.x >= extent.y && extent.x >= extent.z { 0 } else if extent.y >= extent.z { 1 } else { 2 };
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
    fn trace(&self, o: Vec3, d: Vec3, t_max: f32, any: bool) -> Option<Hit> {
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

// --------------------------------------------------------------------------- sampling

/// A cosine-weighted direction about `n` (pdf cos θ / π). `u1` is stratified by the caller.
fn cosine_direction(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    let (t, b) = n.any_orthonormal_pair();
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

/// The i-th of `count` directions: stratified in cos² θ, random in azimuth.
fn sample_direction(rng: &mut Rng, n: Vec3, i: u32, count: u32) -> Vec3 {
    let u1 = (i as f32 + rng.next_f32()) / count as f32;
    cosine_direction(n, u1, rng.next_f32())
}

// --------------------------------------------------------------------------- the scene's light

/// What a bake reads of an object's material: the albedo ρ = k_d × texture (nearest texel of
/// level 0, in linear light, through the texture use's transform and the sampler's wrap).
struct Albedo {
    diffuse: Vec3,
    lit: bool,
    texture: Option<AlbedoTexture>,
}

struct AlbedoTexture {
    width: u32,
    height: u32,
    texels: Vec<[f32; 4]>,
    rows: [[f32; 3]; 2],
    wrap: [AddressMode; 2],
}

impl AlbedoTexture {
    fn at(&self, uv: Vec2) -> Vec3 {
        let [a, b] = self.rows;
        let u = a[0] * uv.x + a[1] * uv.y + a[2];
        let v = b[0] * uv.x + b[1] * uv.y + b[2];
        let x = wrap_index((u * self.width as f32).floor() as i64, self.width, self.wrap[0]);
        let y = wrap_index((v * self.height as f32).floor() as i64, self.height, self.wrap[1]);
        let t = self.texels[(y * self.width + x) as usize];
        Vec3::new(t[0], t[1], t[2])
    }
}

fn wrap_index(i: i64, n: u32, mode: AddressMode) -> u32 {
    let n = n as i64;
    (match mode {
        AddressMode::Repeat => i.rem_euclid(n),
        AddressMode::MirrorRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
        // The border colour is not albedo anyone paints on purpose: clamp.
        AddressMode::ClampToEdge | AddressMode::ClampToBorder => i.clamp(0, n - 1),
    }) as u32
}

struct World<'a> {
    scene: &'a Scene,
    bvh: Bvh,
    albedo: Vec<Albedo>,
    /// Ray origins move this far off a surface (a small fraction of the scene's size).
    epsilon: f32,
}

impl World<'_> {
    fn albedo_at(&self, hit: &Hit) -> Vec3 {
        let tri = &self.bvh.tris[hit.tri as usize];
        let a = &self.albedo[tri.object as usize];
        if !a.lit {
            return Vec3::ZERO;
        }
        let uv = tri.uv[0] * hit.b.x + tri.uv[1] * hit.b.y + tri.uv[2] * hit.b.z;
        a.diffuse * a.texture.as_ref().map_or(Vec3::ONE, |t| t.at(uv))
    }

    /// Direct diffuse light at `x` with shading normal `n` (geometric normal `ng` for the ray
    /// offset): Σ colour × intensity × attenuation × spot × max(N·L, 0), each light visible.
    fn direct(&self, x: Vec3, n: Vec3, ng: Vec3) -> Vec3 {
        let o = x + ng * self.epsilon;
        let mut sum = Vec3::ZERO;
        for light in &self.scene.lights {
            let (to_light, distance, strength, color) = match *light {
                Light::Directional { direction, color, intensity, .. } => {
                    (-Vec3::from(direction).normalize(), f32::INFINITY, intensity, color)
                }
                Light::Point { position, color, intensity, attenuation, .. } | Light::Spot { position, color, intensity, attenuation, .. } => {
                    let v = Vec3::from(position) - x;
                    let d = v.length();
                    let l = v / d;
                    let mut s = intensity / Vec3::from(attenuation).dot(Vec3::new(1.0, d, d * d));
                    if let Light::Spot { direction, cutoff_deg, exponent, .. } = *light {
                        let cos_angle = (-l).dot(Vec3::from(direction).normalize());
                        s *= if cos_angle >= cutoff_deg.to_radians().cos() { cos_angle.max(0.0).powf(exponent) } else { 0.0 };
                    }
                    (l, d, s, color)
                }
            };
            let cos = n.dot(to_light);
            if cos <= 0.0 || strength <= 0.0 || ng.dot(to_light) <= 0.0 {
                continue;
            }
            if self.bvh.trace(o, to_light, distance - 2.0 * self.epsilon, true).is_some() {
                continue;
            }
            sum += Vec3::from(color) * (strength * cos);
        }
        sum
    }

    /// M(x) = direct + the mean over `samples` paths of ρ(y₁)(D(y₁) + ρ(y₂)(D(y₂) + …)), each
    /// path `bounces` segments long.
    fn light(&self, x: Vec3, n: Vec3, ng: Vec3, bounces: u32, samples: u32, rng: &mut Rng) -> Vec3 {
        let direct = self.direct(x, n, ng);
        if bounces == 0 {
            return direct;
        }
        let mut indirect = Vec3::ZERO;
        for s in 0..samples {
            let (mut p, mut pn, mut png) = (x, n, ng);
            let mut throughput = Vec3::ONE;
            for bounce in 0..bounces {
                let d = if bounce == 0 { sample_direction(rng, pn, s, samples) } else { cosine_direction(pn, rng.next_f32(), rng.next_f32()) };
                if d.dot(png) <= 0.0 {
                    break; // a shading normal leaning past the face: the direction is inside
                }
                let Some(hit) = self.bvh.trace(p + png * self.epsilon, d, f32::INFINITY, false) else { break };
                let tri = &self.bvh.tris[hit.tri as usize];
                if tri.ng.dot(d) >= 0.0 {
                    break; // the back of a face
                }
                throughput *= self.albedo_at(&hit);
                if throughput == Vec3::ZERO {
                    break;
                }
                p = tri.point(hit.b);
                pn = tri.normal(hit.b);
                png = tri.ng;
                indirect += throughput * self.direct(p, pn, png);
            }
        }
        direct + indirect / samples as f32
    }

    /// Cosine-weighted visibility of the environment: the fraction of `samples` rays that
    /// leave without hitting anything nearer than `max_distance`.
    fn occlusion(&self, x: Vec3, n: Vec3, ng: Vec3, samples: u32, max_distance: f32, rng: &mut Rng) -> f32 {
        let mut open = 0u32;
        for s in 0..samples {
            // A direction below the face (possible where the shading normal leans) is closed.
            let d = sample_direction(rng, n, s, samples);
            if d.dot(ng) > 0.0 && self.bvh.trace(x + ng * self.epsilon, d, max_distance, true).is_none() {
                open += 1;
            }
        }
        open as f32 / samples as f32
    }
}

// --------------------------------------------------------------------------- charts and atlas

/// A chart: coplanar, edge-connected triangles of one object, laid flat in its plane.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Chart {
    pub object: usize,
    /// Indices of the triangles in the object's mesh (`indices[3k..3k+3]`).
    pub triangles: Vec<u32>,
    /// World-space plane frame: a point of the plane and two unit axes in it.
    pub origin: [f32; 3],
    pub axis_u: [f32; 3],
    pub axis_v: [f32; 3],
    /// The chart's lowest (u, v) in that frame, world units.
    pub min: [f32; 2],
    /// Its extent, world units.
    pub extent: [f32; 2],
    /// Where it lies in the atlas, texels: x, y, width, height (padding included).
    pub rect: [u32; 4],
}

/// The atlas every baked map shares: its charts and each object's coordinates in it.
#[derive(Debug, Clone)]
pub struct Layout {
    pub size: u32,
    pub padding: u32,
    /// Texels per world unit, the same for every chart.
    pub scale: f32,
    pub charts: Vec<Chart>,
    /// Per object, the atlas coordinates of each triangle corner (in index order: a vertex
    /// shared by two charts has two).
    pub corner_uvs: Vec<Vec<[f32; 2]>>,
    /// Texels whose centre a triangle covers (the rest of a chart's texels are dilated).
    pub covered: usize,
}

/// Where each object's geometry stands: its mesh and its model matrix.
pub struct Placed<'a> {
    pub mesh: &'a MeshData,
    pub model: Mat4,
    pub material: &'a str,
}

/// Every object of a prepared scene with its mesh and placement, in scene order (an impostor's
/// object by its real mesh, not its billboard).
pub fn placed(prepared: &Prepared) -> Vec<Placed<'_>> {
    let mut out: Vec<(usize, Placed)> = Vec::new();
    for b in prepared.batches.iter().filter(|b| !b.billboard) {
        for &i in &b.objects {
            let o = &prepared.scene.objects[i];
            out.push((i, Placed { mesh: &b.mesh, model: object_matrix(&o.transform).unwrap_or(Mat4::IDENTITY), material: &o.material }));
        }
    }
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, p)| p).collect()
}

fn world_triangles(obj: &Placed, object: u32) -> Vec<Tri> {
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

/// Groups an object's triangles into charts: flood fill across shared edges while the
/// neighbour lies in the seed triangle's plane.
fn charts_of(tris: &[Tri], object: usize) -> Vec<Chart> {
    let key = |p: Vec3| (p * 1e4).round().to_array().map(|x| x as i64);
    let mut by_edge: std::collections::HashMap<([i64; 3], [i64; 3]), Vec<u32>> = Default::default();
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (key(t.p[k]), key(t.p[(k + 1) % 3]));
            by_edge.entry(if a < b { (a, b) } else { (b, a) }).or_default().push(i as u32);
        }
    }
    let size = tris.iter().flat_map(|t| t.p).fold(0.0f32, |m, p| m.max(p.abs().max_element())).max(1e-6);
    let mut chart_of = vec![u32::MAX; tris.len()];
    let mut charts = Vec::new();
    for seed in 0..tris.len() {
        if chart_of[seed] != u32::MAX || tris[seed].ng == Vec3::ZERO {
            continue;
        }
        let n = tris[seed].ng;
        let d = n.dot(tris[seed].p[0]);
        let id = charts.len() as u32;
        let mut members = vec![seed as u32];
        chart_of[seed] = id;
        let mut next = 0;
        while next < members.len() {
            let t = &tris[members[next] as usize];
            next += 1;
            for k in 0..3 {
                let (a, b) = (key(t.p[k]), key(t.p[(k + 1) % 3]));
                for &j in &by_edge[&if a < b { (a, b) } else { (b, a) }] {
                    let u = &tris[j as usize];
                    let coplanar = u.ng.dot(n) > 0.9999 && u.p.iter().all(|p| (n.dot(*p) - d).abs() < 1e-5 * size);
                    if chart_of[j as usize] == u32::MAX && coplanar {
                        chart_of[j as usize] = id;
                        members.push(j);
                    }
                }
            }
        }
        members.sort_unstable();
        let (axis_u, axis_v) = plane_axes(n);
        let origin = tris[seed].p[0];
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for &m in &members {
            for p in tris[m as usize].p {
                let q = Vec2::new(axis_u.dot(p - origin), axis_v.dot(p - origin));
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
        charts.push(Chart {
            object,
            triangles: members,
            origin: origin.into(),
            axis_u: axis_u.into(),
            axis_v: axis_v.into(),
            min: lo.into(),
            extent: (hi - lo).into(),
            rect: [0; 4],
        });
    }
    charts
}

/// Two unit axes spanning the plane with normal `n`, chosen from the world axes so that a
/// floor's chart runs along x and z and a wall's along its width and y (v down the wall).
fn plane_axes(n: Vec3) -> (Vec3, Vec3) {
    let a = n.abs();
    let up = if a.y >= a.x && a.y >= a.z { Vec3::Z } else { -Vec3::Y };
    let u = up.cross(n).normalize();
    let v = n.cross(u).normalize();
    (u, v)
}

/// Texels a chart of `extent` world units needs at `scale` texels per unit, padding included.
fn chart_texels(extent: [f32; 2], scale: f32, padding: u32) -> [u32; 2] {
    extent.map(|e| (e * scale).ceil().max(1.0) as u32 + 2 * padding)
}

/// Shelf packing, tallest charts first: the charts' rectangles at `scale`, or None if they do
/// not fit `size`².
fn shelf_pack(charts: &[Chart], scale: f32, size: u32, padding: u32) -> Option<Vec<[u32; 4]>> {
    let dims: Vec<[u32; 2]> = charts.iter().map(|c| chart_texels(c.extent, scale, padding)).collect();
    let mut order: Vec<usize> = (0..charts.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(dims[i][1]), std::cmp::Reverse(dims[i][0]), i));
    let mut rects = vec![[0u32; 4]; charts.len()];
    let (mut x, mut y, mut shelf) = (0u32, 0u32, 0u32);
    for i in order {
        let [w, h] = dims[i];
        if w > size {
            return None;
        }
        if x + w > size {
            y += shelf;
            x = 0;
            shelf = 0;
        }
        if y + h > size {
            return None;
        }
        rects[i] = [x, y, w, h];
        x += w;
        shelf = shelf.max(h);
    }
    Some(rects)
}

/// Charts for every object, packed at the largest scale that fits (bisection on the scale).
fn layout(tris_by_object: &[Vec<Tri>], size: u32, padding: u32) -> Result<(f32, Vec<Chart>), String> {
    let mut charts: Vec<Chart> = tris_by_object.iter().enumerate().flat_map(|(o, t)| charts_of(t, o)).collect();
    if charts.is_empty() {
        return Err("nothing to bake: no object has a lit material with non-degenerate triangles".into());
    }
    let longest = charts.iter().map(|c| c.extent[0].max(c.extent[1])).fold(0.0f32, f32::max).max(1e-9);
    let (mut lo, mut hi) = (0.0f32, size as f32 / longest);
    if shelf_pack(&charts, lo, size, padding).is_none() {
        return Err(format!(
            "{} charts do not fit a {size}² atlas with {padding} texels of padding each; raise the size or lower the padding",
            charts.len()
        ));
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if shelf_pack(&charts, mid, size, padding).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let rects = shelf_pack(&charts, lo, size, padding).expect("lo fits");
    for (c, r) in charts.iter_mut().zip(rects) {
        c.rect = r;
    }
    Ok((lo, charts))
}

/// Atlas position (texels) of a world point of a chart.
fn to_atlas(c: &Chart, scale: f32, padding: u32, p: Vec3) -> Vec2 {
    let q = Vec2::new(Vec3::from(c.axis_u).dot(p - Vec3::from(c.origin)), Vec3::from(c.axis_v).dot(p - Vec3::from(c.origin)));
    Vec2::new(c.rect[0] as f32, c.rect[1] as f32) + Vec2::splat(padding as f32) + (q - Vec2::from(c.min)) * scale
}

/// A texel to evaluate: its index in the atlas and the surface point its centre lands on.
struct TexelPoint {
    index: u32,
    object: u32,
    p: Vec3,
    n: Vec3,
    ng: Vec3,
}

/// The texels whose centres the charts' triangles cover (the first triangle wins), and each
/// object's corner coordinates in the atlas.
fn rasterize(tris_by_object: &[Vec<Tri>], charts: &[Chart], scale: f32, size: u32, padding: u32) -> (Vec<TexelPoint>, Vec<Vec<[f32; 2]>>) {
    let mut taken = vec![false; (size * size) as usize];
    let mut points = Vec::new();
    let mut corner_uvs: Vec<Vec<[f32; 2]>> = tris_by_object.iter().map(|t| vec![[0.0; 2]; t.len() * 3]).collect();
    for c in charts {
        for &ti in &c.triangles {
            let t = &tris_by_object[c.object][ti as usize];
            let a = t.p.map(|p| to_atlas(c, scale, padding, p));
            for k in 0..3 {
                corner_uvs[c.object][ti as usize * 3 + k] = (a[k] / size as f32).into();
            }
            let lo = a[0].min(a[1]).min(a[2]).floor().max(Vec2::ZERO);
            let hi = a[0].max(a[1]).max(a[2]).ceil().min(Vec2::splat(size as f32));
            let area = (a[1] - a[0]).perp_dot(a[2] - a[0]);
            if area.abs() < 1e-12 {
                continue;
            }
            for y in lo.y as u32..hi.y as u32 {
                for x in lo.x as u32..hi.x as u32 {
                    let q = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let b1 = (q - a[0]).perp_dot(a[2] - a[0]) / area;
                    let b2 = (a[1] - a[0]).perp_dot(q - a[0]) / area;
                    let b = Vec3::new(1.0 - b1 - b2, b1, b2);
                    let index = y * size + x;
                    if b.min_element() < -1e-5 || taken[index as usize] {
                        continue;
                    }
                    taken[index as usize] = true;
                    points.push(TexelPoint { index, object: c.object as u32, p: t.point(b), n: t.normal(b), ng: t.ng });
                }
            }
        }
    }
    points.sort_by_key(|p| p.index);
    (points, corner_uvs)
}

/// Fills each empty texel next to a filled one with the mean of its filled 8-neighbours,
/// `rings` times: the charts grow into their padding.
fn dilate(texels: &mut [[f32; 4]], size: u32, rings: u32) {
    let s = size as i64;
    for _ in 0..rings {
        let before = texels.to_vec();
        for y in 0..s {
            for x in 0..s {
                if before[(y * s + x) as usize][3] > 0.0 {
                    continue;
                }
                let (mut sum, mut n) = ([0.0f32; 4], 0);
                for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= s || ny >= s {
                        continue;
                    }
                    let t = before[(ny * s + nx) as usize];
                    if t[3] > 0.0 {
                        (0..3).for_each(|k| sum[k] += t[k]);
                        n += 1;
                    }
                }
                if n > 0 {
                    texels[(y * s + x) as usize] = [sum[0] / n as f32, sum[1] / n as f32, sum[2] / n as f32, 1.0];
                }
            }
        }
    }
}

/// Runs `f(i)` for i in 0..count on every core, in fixed contiguous ranges, reporting
/// progress; the results come back in index order.
fn parallel<T: Send + Default + Clone>(count: usize, what: &str, progress: &dyn Fn(&str, f32), f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(count.max(1));
    let mut out = vec![T::default(); count];
    let done = AtomicUsize::new(0);
    let chunk = count.div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(chunk)
            .enumerate()
            .map(|(c, slots)| {
                let (f, done) = (&f, &done);
                s.spawn(move || {
                    for (k, slot) in slots.iter_mut().enumerate() {
                        *slot = f(c * chunk + k);
                        done.fetch_add(1, Ordering::Relaxed);
                    }
                })
            })
            .collect();
        while handles.iter().any(|h| !h.is_finished()) {
            progress(what, done.load(Ordering::Relaxed) as f32 / count.max(1) as f32);
            // Short: a small bake drawn in a render should not wait long for its last poll.
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    });
    progress(what, 1.0);
    out
}

// --------------------------------------------------------------------------- the bake

/// Everything a scene's `bake` asks for: maps of `layout.size`² texels in linear light (RGBA
/// f32; alpha 1 where a chart or its dilation reaches, 0 elsewhere).
#[derive(Debug, Clone)]
pub struct Baked {
    pub layout: Layout,
    pub light_map: Option<Vec<[f32; 4]>>,
    pub ambient_occlusion: Option<Vec<[f32; 4]>>,
    /// Per object, ambient occlusion at each vertex of its mesh.
    pub vertex_occlusion: Option<Vec<Vec<f32>>>,
    pub stats: serde_json::Value,
}

/// Bakes what `prepared.scene.bake` asks for. `progress(what, fraction)` is called often. A
/// scene that cannot be baked gives the JSON pointer of the setting to change and why.
pub fn bake(prepared: &Prepared, progress: &dyn Fn(&str, f32)) -> Result<Baked, (String, String)> {
    let scene = &prepared.scene;
    let settings = scene.bake.as_ref().ok_or(("/bake".to_owned(), "the scene has no \"bake\" to bake".to_owned()))?;
    let (size, padding) = (settings.size, settings.padding);
    let objects = placed(prepared);
    let lit = |p: &Placed| scene.materials.get(p.material).is_some_and(receives_light);
    let tris_by_object: Vec<Vec<Tri>> = objects.iter().enumerate().map(|(i, o)| world_triangles(o, i as u32)).collect();
    // Unlit objects occlude and are drawn as they are, but get no chart.
    let charted: Vec<Vec<Tri>> = objects.iter().zip(&tris_by_object).map(|(o, t)| if lit(o) { t.clone() } else { Vec::new() }).collect();
    let albedo = objects.iter().map(|o| albedo_of(prepared, o.material)).collect();
    let all: Vec<Tri> = tris_by_object.iter().flatten().copied().collect();
    let extent = all.iter().flat_map(|t| t.p).fold(0.0f32, |m, p| m.max(p.abs().max_element()));
    let world = World { scene, bvh: Bvh::new(all), albedo, epsilon: 1e-4 * extent.max(1.0) };
    let started = std::time::Instant::now();

    let (scale, charts) = layout(&charted, size, padding).map_err(|e| ("/bake/size".to_owned(), e))?;
    let (points, corner_uvs) = rasterize(&charted, &charts, scale, size, padding);
    let mut stats = serde_json::json!({"size": size, "charts": charts.len(), "covered_texels": points.len(),
        "texels_per_unit": scale, "triangles": world.bvh.tris.len()});
    // One value per covered texel into an atlas, dilated into the padding.
    let atlas = |values: Vec<Vec3>| {
        let mut texels = vec![[0.0f32; 4]; (size * size) as usize];
        for (t, v) in points.iter().zip(&values) {
            texels[t.index as usize] = [v.x, v.y, v.z, 1.0];
        }
        dilate(&mut texels, size, padding);
        texels
    };

    let light_map = settings.light_map.as_ref().map(|l| {
        stats["light_map"] = serde_json::json!({"paths": points.len() as u64 * l.samples as u64 * (l.bounces > 0) as u64,
            "bounces": l.bounces, "samples": l.samples});
        atlas(parallel(points.len(), "light map", progress, |i| {
            let t = &points[i];
            let mut rng = Rng::stream(l.seed, t.index as u64);
            world.light(t.p, t.n, t.ng, l.bounces, l.samples, &mut rng)
        }))
    });

    let (ambient_occlusion, vertex_occlusion) = match &settings.ambient_occlusion {
        None => (None, None),
        Some(a) => {
            let max_distance = a.max_distance.unwrap_or(f32::INFINITY);
            // Per-object occlusion: one hierarchy per object, its own triangles only.
            let own: Vec<World> = match a.occluders {
                Occluders::Scene => Vec::new(),
                Occluders::Object => tris_by_object
                    .iter()
                    .map(|t| World { scene, bvh: Bvh::new(t.clone()), albedo: Vec::new(), epsilon: world.epsilon })
                    .collect(),
            };
            let occluder = |object: u32| own.get(object as usize).unwrap_or(&world);
            let texels = atlas(parallel(points.len(), "ambient occlusion (texels)", progress, |i| {
                let t = &points[i];
                let mut rng = Rng::stream(a.seed, t.index as u64);
                Vec3::splat(occluder(t.object).occlusion(t.p, t.n, t.ng, a.samples, max_distance, &mut rng))
            }));
            // Per vertex: at each mesh vertex of every object, with the vertex normal.
            let mut vertices = Vec::new();
            for (o, p) in objects.iter().enumerate() {
                let nm = p.model.inverse().transpose();
                for v in &p.mesh.vertices {
                    let n = nm.transform_vector3(Vec3::from(v.normal)).normalize_or_zero();
                    vertices.push((o as u32, p.model.transform_point3(Vec3::from(v.position)), n));
                }
            }
            let per_vertex = parallel(vertices.len(), "ambient occlusion (vertices)", progress, |i| {
                let (o, x, n) = vertices[i];
                let mut rng = Rng::stream(a.seed ^ 0x5645_5254, i as u64);
                occluder(o).occlusion(x, n, n, a.samples, max_distance, &mut rng)
            });
            let mut split = Vec::new();
            let mut rest = &per_vertex[..];
            for p in &objects {
                let (mine, after) = rest.split_at(p.mesh.vertices.len());
                split.push(mine.to_vec());
                rest = after;
            }
            stats["ambient_occlusion"] = serde_json::json!({"vertices": vertices.len(), "samples": a.samples,
                "rays": (points.len() + vertices.len()) as u64 * a.samples as u64, "occluders": footprint_scene::serde_name(&a.occluders)});
            (Some(texels), Some(split))
        }
    };
    stats["seconds"] = started.elapsed().as_secs_f64().into();
    let layout = Layout { size, padding, scale, charts, corner_uvs, covered: points.len() };
    Ok(Baked { layout, light_map, ambient_occlusion, vertex_occlusion, stats })
}

/// The files of a bake: `light_map.npy` / `ambient_occlusion.npy` (linear RGBA f32, exact), the
/// same as PNG (sRGB-encoded, clamped to 1, for looking at), and `bake.json` with the atlas's
/// charts, each object's corner coordinates in it, the per-vertex occlusion and the stats.
pub fn outputs(baked: &Baked) -> Result<Vec<(String, Vec<u8>)>, String> {
    let mut files = Vec::new();
    let l = &baked.layout;
    let mut json = serde_json::json!({"stats": baked.stats, "size": l.size, "padding": l.padding, "texels_per_unit": l.scale,
        "covered_texels": l.covered, "charts": l.charts, "corner_uvs": l.corner_uvs});
    for (name, atlas) in [("light_map", &baked.light_map), ("ambient_occlusion", &baked.ambient_occlusion)] {
        let Some(texels) = atlas else { continue };
        let flat: Vec<f32> = texels.iter().flatten().copied().collect();
        files.push((format!("{name}.npy"), crate::output::npy_bytes(l.size, l.size, &flat)));
        files.push((format!("{name}.png"), crate::output::png_bytes(l.size, l.size, &crate::output::encode_srgb8(&flat))?));
    }
    if let Some(v) = &baked.vertex_occlusion {
        json["vertex_occlusion"] = serde_json::json!(v);
    }
    files.push(("bake.json".into(), serde_json::to_vec(&json).expect("bake serialises")));
    Ok(files)
}

/// Progress on standard error, a line each time a part passes another tenth.
pub fn print_progress() -> impl Fn(&str, f32) {
    let last = std::sync::Mutex::new((String::new(), -1i32));
    move |what: &str, fraction: f32| {
        let tenth = (fraction * 10.0).floor() as i32;
        let mut l = last.lock().unwrap_or_else(|p| p.into_inner());
        if l.0 != what || l.1 != tenth {
            eprintln!("bake: {what} {:>3}%", tenth * 10);
            *l = (what.to_owned(), tenth);
        }
    }
}

fn albedo_of(prepared: &Prepared, material: &str) -> Albedo {
    let scene = &prepared.scene;
    let Some(m) = scene.materials.get(material) else { return Albedo { diffuse: Vec3::ZERO, lit: false, texture: None } };
    let texture = m.base_color_texture.as_ref().and_then(|tu| {
        let t = prepared.textures.get(&tu.texture)?;
        let s = scene.samplers.get(&tu.sampler)?;
        Some(AlbedoTexture {
            width: t.image.width,
            height: t.image.height,
            texels: crate::image::to_linear(&t.image, t.srgb),
            rows: tu.transform.rows(),
            wrap: [s.address_mode_u, s.address_mode_v],
        })
    });
    Albedo { diffuse: Vec3::from(m.diffuse), lit: receives_light(m), texture }
}

/// Whether a material takes part in the bake as a lit surface (a chart, and albedo `diffuse`
/// for the bounces): lit shading, or drawing with the bake itself, which is how an unlit
/// material gets its light.
fn receives_light(m: &footprint_scene::Material) -> bool {
    m.shading != Shading::Unlit || footprint_scene::uses::reads_bake(m)
}

/// Bakes the scene (`bake::bake`) and hands the frame what it draws with: each baked texture
/// as an sRGB-encoded 8-bit image, and every object whose material reads the bake as a batch
/// of its own with its mesh unwelded per triangle corner, carrying the atlas coordinates
/// (`layout.corner_uvs`) and the per-vertex occlusion. Other batches keep their meshes (and
/// their bytes): only pipelines that read the bake get the second vertex buffer.
pub fn draw_with_bake(name: &str, p: &mut Prepared) -> Result<(), Failure> {
    let baked = bake(p, &|_, _| {}).map_err(|(at, e)| Failure::bad(name, at, e))?;
    for (tex, t) in &p.scene.textures {
        let Some(map) = t.baked else { continue };
        let Some(texels) = (match map {
            BakedMap::LightMap => baked.light_map.as_ref(),
            BakedMap::AmbientOcclusion => baked.ambient_occlusion.as_ref(),
        }) else {
            continue;
        };
        let size = baked.layout.size;
        // Opaque everywhere: coverage is the bake's business (bake.json), not the drawing's.
        let flat: Vec<f32> = texels.iter().flat_map(|t| [t[0], t[1], t[2], 1.0]).map(|v| half::f16::from_f32(v).to_f32()).collect();
        let image = Rgba8 { width: size, height: size, texels: crate::output::encode_srgb8(&flat) };
        let hash = image.texels.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
        let key = format!("baked:{}:{size}:{hash:016x}", serde_name(&map));
        p.textures.insert(tex.clone(), PreparedTexture { image: Arc::new(image), srgb: true, key });
    }
    let scene = &p.scene;
    let before: u64 = p.batches.iter().map(|b| b.mesh.vertices.len() as u64).sum();
    let mut batches = Vec::with_capacity(p.batches.len());
    for b in std::mem::take(&mut p.batches) {
        if b.billboard || !scene.materials.get(&b.material).is_some_and(reads_bake) {
            batches.push(b);
            continue;
        }
        for &object in &b.objects {
            let uvs = &baked.layout.corner_uvs[object];
            let occlusion = baked.vertex_occlusion.as_ref().map(|v| &v[object]);
            let mesh = MeshData { vertices: b.mesh.indices.iter().map(|&i| b.mesh.vertices[i as usize]).collect(), indices: (0..b.mesh.indices.len() as u32).collect() };
            let attributes = b.mesh.indices.iter().zip(uvs).map(|(&i, uv)| [uv[0], uv[1], occlusion.map_or(1.0, |o| o[i as usize])]).collect();
            batches.push(Batch { mesh, material: b.material.clone(), objects: vec![object], billboard: false, bake_attributes: Some(attributes) });
        }
    }
    // The unwelded meshes and their bake attributes join the GPU memory estimate.
    let after: u64 = batches.iter().map(|b| b.mesh.vertices.len() as u64).sum();
    let vertex = std::mem::size_of::<crate::mesh::Vertex>() as u64;
    let attributes: u64 = batches.iter().filter_map(|b| b.bake_attributes.as_ref()).map(|a| a.len() as u64 * 12).sum();
    p.estimated_gpu_bytes += after.saturating_sub(before) * vertex + attributes;
    if p.estimated_gpu_bytes > footprint_scene::limits::MAX_GPU_BYTES {
        let limit = footprint_scene::limits::MAX_GPU_BYTES;
        return Err(Failure::bad(name, "/objects", format!("drawing with the bake (meshes unwelded per triangle corner) needs about {} bytes of GPU memory; at most {limit}", p.estimated_gpu_bytes)));
    }
    p.batches = batches;
    p.bake = Some(baked.stats);
    Ok(())
}


#[cfg(test)]
mod tests {
    use super::*;

    fn prepared(json: &str) -> Prepared {
        let scene = footprint_scene::check::parse("test.json", json).expect("parses");
        assert!(footprint_scene::check::check(&scene).is_empty(), "{:?}", footprint_scene::check::check(&scene));
        crate::prepare::prepare("test.json", scene, std::path::Path::new("."), &mut Default::default()).expect("prepares")
    }

    fn quiet(_: &str, _: f32) {}

    /// World position of an atlas texel's centre on its chart.
    fn texel_world(a: &Layout, c: &Chart, x: u32, y: u32) -> Vec3 {
        let q = (Vec2::new(x as f32 + 0.5, y as f32 + 0.5) - Vec2::new(c.rect[0] as f32, c.rect[1] as f32) - Vec2::splat(a.padding as f32)) / a.scale
            + Vec2::from(c.min);
        Vec3::from(c.origin) + Vec3::from(c.axis_u) * q.x + Vec3::from(c.axis_v) * q.y
    }

    const POINT_LIGHT_PLANE: &str = r#"{
        "camera": {"eye": [0, 3, 3], "target": [0, 0, 0]},
        "materials": {"m": {"diffuse": [0.5, 0.5, 0.5]}},
        "lights": [{"type": "point", "position": [0.3, 1.2, -0.2], "intensity": 2.0, "attenuation": [0.5, 0.2, 1.0]}],
        "objects": [{"mesh": {"plane": {"size": [4, 4], "subdivisions": 3}}, "material": "m"}],
        "bake": {"size": 64, "padding": 2, "light_map": {"bounces": 0}}
    }"#;

    #[test]
    fn a_plane_under_a_point_light_gets_the_analytic_irradiance() {
        let b = bake(&prepared(POINT_LIGHT_PLANE), &quiet).unwrap();
        let (a, texels) = (&b.layout, b.light_map.as_ref().unwrap());
        assert_eq!(a.charts.len(), 1, "the plane's 18 triangles are coplanar: one chart");
        let c = &a.charts[0];
        let light = Vec3::new(0.3, 1.2, -0.2);
        let mut worst = 0.0f32;
        for y in c.rect[1] + a.padding..c.rect[1] + c.rect[3] - a.padding {
            for x in c.rect[0] + a.padding..c.rect[0] + c.rect[2] - a.padding {
                let p = texel_world(a, c, x, y);
                if p.x.abs() > 2.0 || p.z.abs() > 2.0 {
                    continue;
                }
                let v = light - p;
                let d = v.length();
                let want = 2.0 / (0.5 + 0.2 * d + d * d) * (v.y / d);
                let got = texels[(y * a.size + x) as usize][0];
                worst = worst.max((got - want).abs() / want);
            }
        }
        // Measured 7.5e-7: the only error is float rounding.
        assert!(worst < 1e-4, "largest relative error {worst}");
    }

    #[test]
    fn the_chart_fills_the_atlas_and_dilation_fills_the_padding() {
        let b = bake(&prepared(POINT_LIGHT_PLANE), &quiet).unwrap();
        let (a, texels) = (&b.layout, b.light_map.as_ref().unwrap());
        let c = &a.charts[0];
        // One square chart: it spans the whole atlas but for float slack.
        assert!(c.rect[2] >= 63 && c.rect[3] >= 63, "{:?}", c.rect);
        // Every texel of the chart's rectangle, padding included, has a value.
        for y in c.rect[1]..c.rect[1] + c.rect[3] {
            for x in c.rect[0]..c.rect[0] + c.rect[2] {
                assert_eq!(texels[(y * a.size + x) as usize][3], 1.0, "texel {x},{y}");
            }
        }
        // Corners of the plane land inside the atlas, one padding in.
        for uv in &a.corner_uvs[0] {
            assert!(uv.iter().all(|u| *u >= 2.0 / 64.0 - 1e-4 && *u <= 1.0 - 2.0 / 64.0 + 1e-4), "{uv:?}");
        }
    }

    /// A floor and a wall 1 high and 4 long at x = 1 (the box's −x face), its face lit
    /// head-on by a light travelling +x; the floor gets no direct light.
    const FLOOR_AND_WALL: &str = r#"{
        "camera": {"eye": [0, 3, 3], "target": [0, 0, 0]},
        "materials": {"floor": {"diffuse": [0.5, 0.5, 0.5]}, "wall": {"diffuse": [0.8, 0.8, 0.8]}},
        "lights": [{"type": "directional", "direction": [1, 0, 0], "intensity": 1.5}],
        "objects": [
            {"mesh": {"plane": {"size": [4, 4]}}, "material": "floor"},
            {"mesh": {"cube": {"size": [1, 1, 4]}}, "material": "wall", "transform": {"translation": [1.5, 0.5, 0]}}
        ],
        "bake": {"size": 128, "padding": 1, "light_map": {"samples": 256, "bounces": 1, "seed": 7},
                 "ambient_occlusion": {"samples": 256, "occluders": "scene", "seed": 7}}
    }"#;

    /// The cosine-weighted share of the hemisphere of the floor point (1 − d, 0, z) that the
    /// wall's face x = 1, 0 ≤ y ≤ 1, −2 ≤ z ≤ 2 covers: its form factor, by Lambert's formula
    /// for a polygon, F = (1/2π) Σ γᵢ N·(Rᵢ × Rᵢ₊₁)/|Rᵢ × Rᵢ₊₁|, γᵢ the angle between the
    /// corner directions Rᵢ and Rᵢ₊₁.
    fn wall_share(d: f32, z: f32) -> f32 {
        let corners = [[1.0, 0.0, -2.0], [1.0, 1.0, -2.0], [1.0, 1.0, 2.0], [1.0, 0.0, 2.0]].map(|c: [f64; 3]| {
            glam::DVec3::from(c) - glam::DVec3::new(1.0 - d as f64, 0.0, z as f64)
        });
        let mut sum = 0.0;
        for i in 0..4 {
            let (a, b) = (corners[i], corners[(i + 1) % 4]);
            let c = a.cross(b);
            if c.length() > 0.0 {
                sum += a.angle_between(b) * c.y / c.length();
            }
        }
        (sum / (2.0 * std::f64::consts::PI)).abs() as f32
    }

    /// Mean of the floor chart's texels in the strip 1 − d ± 0.05 (x), |z| < 1, and the mean
    /// of `f(z)` over the same texels.
    fn floor_strip_mean(b: &Baked, map: &[[f32; 4]], d: f32, channel: usize, f: impl Fn(f32) -> f32) -> (f32, f32) {
        let a = &b.layout;
        let c = a.charts.iter().find(|c| c.object == 0).unwrap();
        let (mut sum, mut want, mut n) = (0.0, 0.0, 0);
        for y in c.rect[1] + a.padding..c.rect[1] + c.rect[3] - a.padding {
            for x in c.rect[0] + a.padding..c.rect[0] + c.rect[2] - a.padding {
                let p = texel_world(a, c, x, y);
                if (p.x - (1.0 - d)).abs() < 0.05 && p.z.abs() < 1.0 {
                    sum += map[(y * a.size + x) as usize][channel];
                    want += f(p.z);
                    n += 1;
                }
            }
        }
        assert!(n > 10, "{n} texels in the strip");
        (sum / n as f32, want / n as f32)
    }

    #[test]
    fn ambient_occlusion_next_to_a_wall_matches_the_analytic_share() {
        let b = bake(&prepared(FLOOR_AND_WALL), &quiet).unwrap();
        for d in [0.25f32, 0.5, 1.0, 2.0] {
            let (got, want) = floor_strip_mean(&b, b.ambient_occlusion.as_ref().unwrap(), d, 0, |z| 1.0 - wall_share(d, z));
            // Measured |error| ≤ 0.0023 (256 rays a texel, ~80 texels a strip); weighting the
            // hemisphere uniformly instead of by cos θ gives AO 0.037 to 0.08 lower here.
            assert!((got - want).abs() < 0.008, "d = {d}: AO {got}, analytic {want}");
        }
    }

    #[test]
    fn one_bounce_off_a_lit_wall_matches_the_form_factor() {
        let b = bake(&prepared(FLOOR_AND_WALL), &quiet).unwrap();
        for d in [0.25f32, 0.5, 1.0, 2.0] {
            // The wall's face gets M = 1.5 (head-on); it reflects 0.8 × 1.5 towards the floor.
            let (got, want) = floor_strip_mean(&b, b.light_map.as_ref().unwrap(), d, 1, |z| 0.8 * 1.5 * wall_share(d, z));
            // Measured |error| ≤ 0.0028 (256 paths a texel); without the cosine-weighted pdf's
            // cancellation (or with a π too many or too few) it is off by a factor.
            assert!((got - want).abs() < 0.01, "d = {d}: indirect {got}, analytic {want}");
        }
    }

    #[test]
    fn per_object_occlusion_ignores_the_other_objects() {
        let json = FLOOR_AND_WALL.replace("\"occluders\": \"scene\"", "\"occluders\": \"object\"");
        let b = bake(&prepared(&json), &quiet).unwrap();
        // The floor alone sees the whole sky.
        assert_eq!(floor_strip_mean(&b, b.ambient_occlusion.as_ref().unwrap(), 0.25, 0, |_| 1.0), (1.0, 1.0));
        // Vertex AO: a plane's vertices are open too; the box's are open to their hemisphere.
        assert!(b.vertex_occlusion.unwrap().iter().flatten().all(|v| *v == 1.0));
    }

    #[test]
    fn baking_twice_gives_the_same_bytes() {
        let p = prepared(FLOOR_AND_WALL);
        let x = bake(&p, &quiet).unwrap();
        let y = bake(&p, &quiet).unwrap();
        let bytes = |a: &Vec<[f32; 4]>| a.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bytes(x.light_map.as_ref().unwrap()), bytes(y.light_map.as_ref().unwrap()));
        assert_eq!(bytes(x.ambient_occlusion.as_ref().unwrap()), bytes(y.ambient_occlusion.as_ref().unwrap()));
        // and another seed gives other noise
        let z = bake(&prepared(&FLOOR_AND_WALL.replace("\"seed\": 7", "\"seed\": 8")), &quiet).unwrap();
        assert_ne!(bytes(x.light_map.as_ref().unwrap()), bytes(z.light_map.as_ref().unwrap()));
    }

    #[test]
    fn coplanar_faces_share_a_chart_and_a_box_has_six() {
        let json = r#"{"camera": {"eye": [0, 3, 3], "target": [0, 0, 0]}, "materials": {"m": {}},
            "objects": [{"mesh": {"cube": {}}, "material": "m"}, {"mesh": {"sphere": {"segments": 8, "rings": 4}}, "material": "m"}],
            "bake": {"light_map": {}}}"#;
        let b = bake(&prepared(json), &quiet).unwrap();
        let a = &b.layout;
        assert_eq!(a.charts.iter().filter(|c| c.object == 0).count(), 6);
        // A UV sphere's quads are planar (two triangles each) except at the poles' fans.
        let sphere = a.charts.iter().filter(|c| c.object == 1).count();
        assert_eq!(sphere, 8 + 8 * 2 + 8, "{sphere}");
        // No two charts overlap.
        for (i, p) in a.charts.iter().enumerate() {
            for q in &a.charts[i + 1..] {
                let apart = p.rect[0] + p.rect[2] <= q.rect[0] || q.rect[0] + q.rect[2] <= p.rect[0]
                    || p.rect[1] + p.rect[3] <= q.rect[1] || q.rect[1] + q.rect[3] <= p.rect[1];
                assert!(apart, "{:?} {:?}", p.rect, q.rect);
            }
        }
    }

    #[test]
    fn an_impostor_bakes_as_its_object_not_its_billboard() {
        let json = r#"{"camera": {"eye": [0, 3, 3], "target": [0, 0, 0]}, "materials": {"m": {}},
            "objects": [{"mesh": {"plane": {}}, "material": "m"},
                        {"mesh": {"cube": {}}, "material": "m", "impostor": {"size": 16, "capture_eye": [0, 1, 3]}}],
            "bake": {"light_map": {}}}"#;
        let p = prepared(json);
        assert_eq!(p.batches.len(), 3, "plane, cube and the cube's billboard");
        let objects = placed(&p);
        assert_eq!(objects.len(), 2);
        assert_eq!(objects[1].mesh.triangle_count(), 12, "the cube, not the billboard quad");
        // 1 plane chart + 6 cube faces: the billboard has none
        assert_eq!(bake(&p, &quiet).unwrap().layout.charts.len(), 7);
    }

    #[test]
    fn too_many_charts_for_the_atlas_is_an_error() {
        let json = r#"{"camera": {"eye": [0, 3, 3], "target": [0, 0, 0]}, "materials": {"m": {}},
            "objects": [{"mesh": {"sphere": {}}, "material": "m"}], "bake": {"size": 16, "padding": 4, "light_map": {}}}"#;
        let (at, e) = bake(&prepared(json), &quiet).unwrap_err();
        assert_eq!(at, "/bake/size");
        assert!(e.contains("do not fit"), "{e}");
    }
}
