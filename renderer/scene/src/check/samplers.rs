//! The checks of `samplers`.

use crate::error::{pointer_token, Problem};
use crate::limits::{MAX_REFERENCE_SAMPLES, MAX_REFERENCE_SAMPLE_WORK};
use crate::*;

/// Each sampler: anisotropy, LOD clamps and bias, the reference method's work, reconstruction.
pub fn check_samplers(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    for (name, sm) in &s.samplers {
        let at = format!("/samplers/{}", pointer_token(name));
        if !(1..=16).contains(&sm.max_anisotropy) {
            bad(format!("{at}/max_anisotropy"), format!("{} is outside 1..=16", sm.max_anisotropy));
        } else if sm.max_anisotropy > 1 && [sm.mag_filter, sm.min_filter, sm.mipmap_filter].iter().any(|f| *f != FilterMode::Linear) {
            bad(format!("{at}/max_anisotropy"), "above 1 needs mag_filter, min_filter and mipmap_filter all \"linear\"".into());
        }
        if sm.lod_min_clamp < 0.0 {
            bad(format!("{at}/lod_min_clamp"), format!("{} must be >= 0", sm.lod_min_clamp));
        }
        if sm.lod_max_clamp < sm.lod_min_clamp {
            bad(format!("{at}/lod_max_clamp"), format!("{} is below lod_min_clamp ({})", sm.lod_max_clamp, sm.lod_min_clamp));
        }
        if !(1..=MAX_REFERENCE_SAMPLES).contains(&sm.reference_samples) {
            bad(format!("{at}/reference_samples"), format!("{} is outside 1..={MAX_REFERENCE_SAMPLES}", sm.reference_samples));
        } else if sm.method == SamplerMethod::Reference
            && s.materials.values().any(|m| m.base_color_texture.as_ref().is_some_and(|t| &t.sampler == name))
        {
            // Each pixel of the output may take reference_samples² bilinear samples.
            let work = s.output.width as u64 * s.output.height as u64 * (sm.reference_samples as u64).pow(2);
            if work > MAX_REFERENCE_SAMPLE_WORK {
                bad(
                    format!("{at}/reference_samples"),
                    format!(
                        "{}×{} pixels × {}² samples is {work} samples a frame; at most {MAX_REFERENCE_SAMPLE_WORK} (fewer samples or a smaller output)",
                        s.output.width, s.output.height, sm.reference_samples
                    ),
                );
            }
        }
        if sm.method == SamplerMethod::Hardware && sm.reconstruction != Reconstruction::Bilinear {
            bad(
                format!("{at}/reconstruction"),
                "the hardware method reconstructs bilinearly; choose a shader method for other kernels".into(),
            );
        }
        if !(-16.0..=15.99).contains(&sm.lod_bias) {
            bad(format!("{at}/lod_bias"), format!("{} is outside -16..=15.99", sm.lod_bias));
        }
    }
}
