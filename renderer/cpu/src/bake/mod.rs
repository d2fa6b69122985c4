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
//!
//! The pieces, in the order `bake` uses them (each imports only those before it):
//! - `bvh`: the scene's triangles in world space and the hierarchy every ray is traced
//!   through (Möller–Trumbore intersection);
//! - `tracer`: what a surface reflects (its albedo), the direct light with shadow rays, the
//!   indirect light along cosine-weighted paths, and ambient occlusion, all through a `World`;
//! - `charts`: step 1, the charts of each object's triangles and their planes' axes;
//! - `pack`: step 2, the shelf packer and the bisection on the scale that lays out the atlas;
//! - `raster`: the texels (and corner coordinates) of every chart, which step 3 evaluates;
//! - `dilate`: step 4;
//! - `pool`: the threads, in fixed ranges, with their progress.
//!
//! This module keeps the entry points: `bake` (and `Baked`, `Layout`), `outputs` for the files,
//! `print_progress`, `placed` (where each object stands), and `draw_with_bake`, which hands the
//! frame the baked maps and the meshes that read them.

mod bvh;
/// Public for `Chart`, the type of `Layout::charts`.
pub mod charts;
mod dilate;
mod pack;
mod pool;
mod raster;
mod tracer;

use crate::image::Rgba8;
use crate::mesh::MeshData;
use crate::prepare::{Batch, Prepared, PreparedTexture};
use crate::rng::SplitMix64 as Rng;
use bvh::{world_triangles, Bvh, Tri};
use charts::Chart;
use dilate::dilate;
use footprint_scene::error::Failure;
use footprint_scene::transform::object_matrix;
use footprint_scene::uses::reads_bake;
use footprint_scene::{serde_name, BakedMap, Occluders};
use glam::{Mat4, Vec3};
use pack::layout;
use pool::parallel;
use raster::rasterize;
use std::sync::Arc;
use tracer::{albedo_of, receives_light, World};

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
        p.textures.insert(tex.clone(), PreparedTexture { image: Arc::new(image), stored: None, srgb: true, key, depth: 1 });
    }
    let scene = &p.scene;
    let before: u64 = p.batches.iter().map(|b| b.mesh.vertices.len() as u64).sum();
    let mut batches = Vec::with_capacity(p.batches.len());
    for b in std::mem::take(&mut p.batches) {
        // (a glTF mesh's own second UV set stays)
        if b.billboard || b.bake_attributes.is_some() || !scene.materials.get(&b.material).is_some_and(reads_bake) {
            batches.push(b);
            continue;
        }
        for &object in &b.objects {
            let uvs = &baked.layout.corner_uvs[object];
            let occlusion = baked.vertex_occlusion.as_ref().map(|v| &v[object]);
            let mesh = MeshData {
                vertices: b.mesh.indices.iter().map(|&i| b.mesh.vertices[i as usize]).collect(),
                indices: (0..b.mesh.indices.len() as u32).collect(),
            };
            let attributes =
                b.mesh.indices.iter().zip(uvs).map(|(&i, uv)| [uv[0], uv[1], occlusion.map_or(1.0, |o| o[i as usize])]).collect();
            batches.push(Batch {
                mesh,
                material: b.material.clone(),
                objects: vec![object],
                billboard: false,
                bake_attributes: Some(attributes),
            });
        }
    }
    // The unwelded meshes and their bake attributes join the GPU memory estimate.
    let after: u64 = batches.iter().map(|b| b.mesh.vertices.len() as u64).sum();
    let vertex = std::mem::size_of::<crate::mesh::Vertex>() as u64;
    let attributes: u64 = batches.iter().filter_map(|b| b.bake_attributes.as_ref()).map(|a| a.len() as u64 * 12).sum();
    p.estimated_gpu_bytes += after.saturating_sub(before) * vertex + attributes;
    if p.estimated_gpu_bytes > footprint_scene::limits::MAX_GPU_BYTES {
        let limit = footprint_scene::limits::MAX_GPU_BYTES;
        return Err(Failure::bad(
            name,
            "/objects",
            format!(
                "drawing with the bake (meshes unwelded per triangle corner) needs about {} bytes of GPU memory; at most {limit}",
                p.estimated_gpu_bytes
            ),
        ));
    }
    p.batches = batches;
    p.bake = Some(baked.stats);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn prepared(json: &str) -> Prepared {
        let scene = footprint_scene::check::parse("test.json", json).expect("parses");
        assert!(footprint_scene::check::check(&scene).is_empty(), "{:?}", footprint_scene::check::check(&scene));
        crate::prepare::prepare("test.json", scene, std::path::Path::new("."), &mut Default::default()).expect("prepares")
    }

    fn quiet(_: &str, _: f32) {}

    /// World position of an atlas texel's centre on its chart.
    fn texel_world(a: &Layout, c: &Chart, x: u32, y: u32) -> Vec3 {
        let q = (Vec2::new(x as f32 + 0.5, y as f32 + 0.5) - Vec2::new(c.rect[0] as f32, c.rect[1] as f32) - Vec2::splat(a.padding as f32))
            / a.scale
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
        let corners = [[1.0, 0.0, -2.0], [1.0, 1.0, -2.0], [1.0, 1.0, 2.0], [1.0, 0.0, 2.0]]
            .map(|c: [f64; 3]| glam::DVec3::from(c) - glam::DVec3::new(1.0 - d as f64, 0.0, z as f64));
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
                let apart = p.rect[0] + p.rect[2] <= q.rect[0]
                    || q.rect[0] + q.rect[2] <= p.rect[0]
                    || p.rect[1] + p.rect[3] <= q.rect[1]
                    || q.rect[1] + q.rect[3] <= p.rect[1];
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
