//! Charts: each lit object cut into groups of edge-connected coplanar triangles, each laid flat
//! in its plane (the lecture's "single map for a group of coplanar polys").

use super::bvh::Tri;
use glam::{Vec2, Vec3};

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

/// Groups an object's triangles into charts: flood fill across shared edges while the
/// neighbour lies in the seed triangle's plane.
pub(super) fn charts_of(tris: &[Tri], object: usize) -> Vec<Chart> {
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
