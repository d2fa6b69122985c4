//! Dilation: each chart grows into its padding, so that bilinear filtering at a chart's border
//! reads the chart's own values and never the empty texels between charts.

/// Fills each empty texel next to a filled one with the mean of its filled 8-neighbours,
/// `rings` times: the charts grow into their padding.
pub(super) fn dilate(texels: &mut [[f32; 4]], size: u32, rings: u32) {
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
