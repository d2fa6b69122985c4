//! The checks of the scene's `bake`.

use crate::error::Problem;
use crate::limits::{MAX_BAKE_BOUNCES, MAX_BAKE_PADDING, MAX_BAKE_SAMPLES, MAX_BAKE_SIZE};
use crate::*;

/// The atlas's size and padding, and the samples, bounces and distance of its maps.
pub fn check_bake(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    if let Some(b) = &s.bake {
        if !(1..=MAX_BAKE_SIZE).contains(&b.size) {
            bad("/bake/size".into(), format!("{} is outside 1..={MAX_BAKE_SIZE}", b.size));
        }
        if b.padding > MAX_BAKE_PADDING {
            bad("/bake/padding".into(), format!("{} is outside 0..={MAX_BAKE_PADDING}", b.padding));
        }
        if b.light_map.is_none() && b.ambient_occlusion.is_none() {
            bad("/bake".into(), "give \"light_map\", \"ambient_occlusion\" or both".into());
        }
        let samples = [
            ("light_map", b.light_map.as_ref().map(|l| l.samples)),
            ("ambient_occlusion", b.ambient_occlusion.as_ref().map(|a| a.samples)),
        ];
        for (what, n) in samples {
            if let Some(n) = n.filter(|n| !(1..=MAX_BAKE_SAMPLES).contains(n)) {
                bad(format!("/bake/{what}/samples"), format!("{n} is outside 1..={MAX_BAKE_SAMPLES}"));
            }
        }
        if let Some(l) = &b.light_map {
            if l.bounces > MAX_BAKE_BOUNCES {
                bad("/bake/light_map/bounces".into(), format!("{} is outside 0..={MAX_BAKE_BOUNCES}", l.bounces));
            }
        }
        if let Some(d) = b.ambient_occlusion.as_ref().and_then(|a| a.max_distance) {
            if !(d > 0.0 && d.is_finite()) {
                bad("/bake/ambient_occlusion/max_distance".into(), format!("{d} must be a finite number > 0"));
            }
        }
    }
}
