//! The atlas layout: every chart packed into one square atlas by shelf packing, at the largest
//! scale (texels per world unit, the same for every chart) that fits.

use super::bvh::Tri;
use super::charts::{charts_of, Chart};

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
pub(super) fn layout(tris_by_object: &[Vec<Tri>], size: u32, padding: u32) -> Result<(f32, Vec<Chart>), String> {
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
