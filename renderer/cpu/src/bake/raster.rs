//! Rasterising the packed charts: the texels whose centres a chart's triangles cover, with the
//! surface point each lands on, and each triangle corner's coordinates in the atlas.

use super::bvh::Tri;
use super::charts::Chart;
use glam::{Vec2, Vec3};

/// Atlas position (texels) of a world point of a chart.
fn to_atlas(c: &Chart, scale: f32, padding: u32, p: Vec3) -> Vec2 {
    let q = Vec2::new(Vec3::from(c.axis_u).dot(p - Vec3::from(c.origin)), Vec3::from(c.axis_v).dot(p - Vec3::from(c.origin)));
    Vec2::new(c.rect[0] as f32, c.rect[1] as f32) + Vec2::splat(padding as f32) + (q - Vec2::from(c.min)) * scale
}

/// A texel to evaluate: its index in the atlas and the surface point its centre lands on.
pub(super) struct TexelPoint {
    pub(super) index: u32,
    pub(super) object: u32,
    pub(super) p: Vec3,
    pub(super) n: Vec3,
    pub(super) ng: Vec3,
}

/// The texels whose centres the charts' triangles cover (the first triangle wins), and each
/// object's corner coordinates in the atlas.
pub(super) fn rasterize(
    tris_by_object: &[Vec<Tri>],
    charts: &[Chart],
    scale: f32,
    size: u32,
    padding: u32,
) -> (Vec<TexelPoint>, Vec<Vec<[f32; 2]>>) {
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
