//! The light a bake stores: cosine-weighted directions, the albedo a surface reflects, the
//! direct light with shadow rays, the indirect light by path tracing, and ambient occlusion.

use super::bvh::{Bvh, Hit};
use crate::prepare::Prepared;
use crate::rng::SplitMix64 as Rng;
use footprint_scene::{AddressMode, Light, Scene, Shading};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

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
pub(super) struct Albedo {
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

pub(super) struct World<'a> {
    pub(super) scene: &'a Scene,
    pub(super) bvh: Bvh,
    pub(super) albedo: Vec<Albedo>,
    /// Ray origins move this far off a surface (a small fraction of the scene's size).
    pub(super) epsilon: f32,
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
                Light::Point { position, color, intensity, attenuation, .. }
                | Light::Spot { position, color, intensity, attenuation, .. } => {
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
    pub(super) fn light(&self, x: Vec3, n: Vec3, ng: Vec3, bounces: u32, samples: u32, rng: &mut Rng) -> Vec3 {
        let direct = self.direct(x, n, ng);
        if bounces == 0 {
            return direct;
        }
        let mut indirect = Vec3::ZERO;
        for s in 0..samples {
            let (mut p, mut pn, mut png) = (x, n, ng);
            let mut throughput = Vec3::ONE;
            for bounce in 0..bounces {
                let d =
                    if bounce == 0 { sample_direction(rng, pn, s, samples) } else { cosine_direction(pn, rng.next_f32(), rng.next_f32()) };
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
    pub(super) fn occlusion(&self, x: Vec3, n: Vec3, ng: Vec3, samples: u32, max_distance: f32, rng: &mut Rng) -> f32 {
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

/// What a bake reads of `material`: its albedo, and whether it is lit (not, for a material the
/// scene lacks).
pub(super) fn albedo_of(prepared: &Prepared, material: &str) -> Albedo {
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
pub(super) fn receives_light(m: &footprint_scene::Material) -> bool {
    m.shading != Shading::Unlit || footprint_scene::uses::reads_bake(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cosine_direction_inverts_its_distribution() {
        // cos θ = √(1 − u1) about n, and the azimuth 2π·u2 in n's frame: the inverse of the
        // cosine-weighted distribution's CDF, component by component.
        for n in [Vec3::Z, Vec3::new(0.3, -0.5, 0.81).normalize(), -Vec3::X] {
            let (t, b) = n.any_orthonormal_pair();
            for (u1, u2) in [(0.0, 0.3), (0.25, 0.125), (0.64, 0.7), (0.9, 0.95), (1.0, 0.4)] {
                let d = cosine_direction(n, u1, u2);
                let (r, phi) = (u1.sqrt(), 2.0 * PI * u2);
                let at = format!("n {n}, u {u1} {u2}: {d}");
                assert!((d.length() - 1.0).abs() < 1e-6, "{at}");
                assert!((d.dot(n) - (1.0 - u1).sqrt()).abs() < 1e-6, "{at}");
                assert!((d.dot(t) - r * phi.cos()).abs() < 1e-6, "{at}");
                assert!((d.dot(b) - r * phi.sin()).abs() < 1e-6, "{at}");
            }
        }
    }

    #[test]
    fn the_i_th_of_count_directions_lies_in_the_i_th_stratum() {
        // sin² θ = u1 = (i + ξ) / count: direction i of count has sin² θ in [i, i + 1) / count.
        let n = Vec3::new(0.0, 0.6, 0.8);
        let mut rng = Rng::stream(5, 1);
        for count in [1u32, 4, 9] {
            for i in 0..count {
                for _ in 0..16 {
                    let d = sample_direction(&mut rng, n, i, count);
                    let sin2 = 1.0 - d.dot(n).powi(2);
                    assert!((d.length() - 1.0).abs() < 1e-5, "{d}");
                    let (lo, hi) = (i as f32 / count as f32, (i + 1) as f32 / count as f32);
                    assert!(sin2 >= lo - 1e-5 && sin2 <= hi + 1e-5, "{i} of {count}: sin² θ {sin2}");
                }
            }
        }
    }

    #[test]
    fn lit_materials_and_those_that_read_the_bake_receive_light() {
        let m = |j: &str| serde_json::from_str::<footprint_scene::Material>(j).unwrap();
        assert!(receives_light(&m(r#"{"diffuse": [0.5, 0.5, 0.5]}"#)), "phong, the default shading");
        assert!(!receives_light(&m(r#"{"shading": "unlit"}"#)));
        assert!(!receives_light(&m(r#"{"shading": "unlit", "textures": [{"texture": "t", "sampler": "s"}]}"#)));
        assert!(receives_light(&m(r#"{"shading": "unlit", "textures": [{"texture": "light", "sampler": "atlas", "uv_set": 1}]}"#)));
    }
}
