//! The checks of `lights` (their shadow maps are checked with the projectors, in `projection`).

use crate::error::Problem;
use crate::limits::MAX_LIGHTS;
use crate::*;
use glam::Vec3;

/// The number of lights, and each light's cone, direction and attenuation.
pub fn check_lights(s: &Scene, p: &mut Vec<Problem>) {
    let mut bad = |at: String, msg: String| p.push(Problem::new(at, msg));
    if s.lights.len() > MAX_LIGHTS {
        bad("/lights".into(), format!("{} lights; at most {MAX_LIGHTS}", s.lights.len()));
    }
    for (i, l) in s.lights.iter().enumerate() {
        let at = format!("/lights/{i}");
        let (direction, attenuation) = match l {
            Light::Directional { direction, .. } => (Some(direction), None),
            Light::Point { attenuation, .. } => (None, Some(attenuation)),
            Light::Spot { direction, attenuation, cutoff_deg, exponent, .. } => {
                if !(*cutoff_deg > 0.0 && *cutoff_deg <= 90.0) {
                    bad(format!("{at}/cutoff_deg"), format!("{cutoff_deg} is outside (0, 90]"));
                }
                if *exponent < 0.0 {
                    bad(format!("{at}/exponent"), format!("{exponent} must be >= 0"));
                }
                (Some(direction), Some(attenuation))
            }
        };
        if let Some(d) = direction {
            if Vec3::from(*d).length() < 1e-9 {
                bad(format!("{at}/direction"), "must not be zero".into());
            }
        }
        if let Some(a) = attenuation {
            if a.iter().any(|x| *x < 0.0) || a.iter().all(|x| *x == 0.0) {
                bad(format!("{at}/attenuation"), "coefficients must be >= 0 and not all zero".into());
            }
        }
    }
}
