//! One request's frames: what `Engine::render` makes for a request and draws with, phase by
//! phase (the caches it draws from are engine.rs's). The stats ledger lists resources in the
//! order these phases add them, so reordering phases changes the stats.

use super::{median, Engine, Ledger, MAX_FRAMES};
use crate::device::DEPTH_FORMAT;
use crate::device::{adapter_json, Gpu};
use crate::engine::Rendered;
use crate::techniques::antialiasing::Post;
use crate::util::{buffer_record, buffer_with, read_mapping, texture_record, Mapping};
use bytemuck::Zeroable;
use footprint_cpu::graph::{DepthFormat, Graph, PipelineKey, TargetFormat, View};
use footprint_cpu::mesh::Vertex;
use footprint_cpu::plan::{Plan, ProjectionVariant, ShaderKey, TexgenVariant};
use footprint_cpu::prepare::{Phases, Prepared};
use footprint_cpu::uniforms::{
    frame_uniform, instance_data, material_uniform, stage_uniform, FrameUniform, InstanceData, MaterialUniform, StageUniform,
};
use footprint_scene::error::Failure;
use footprint_scene::*;
use serde_json::json;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::Instant;

impl Engine {
    /// A request's phases in order; each phase's method says what it makes. The stats ledger
    /// lists resources in the order the phases add them.
    pub(super) fn render_frames(
        &mut self,
        file: &str,
        p: &Prepared,
        phases: &mut Phases,
        frames: u32,
        after_frame: &mut dyn FnMut(u32) -> ControlFlow<()>,
    ) -> Result<Option<Rendered>, Failure> {
        // Supersampling draws each sample with the samplers' LOD bias lowered (aa::sample_scene).
        let sample_scene = crate::techniques::antialiasing::sample_scene(&p.scene);
        let scene = sample_scene.as_ref().unwrap_or(&p.scene);
        // `setup`: what the request draws (its plan and graph), then its targets, bind groups,
        // views and query sets: the work of a repeat render beside its upload and frames.
        let r = phases.time("setup", || {
            let plan = Plan::of(scene);
            self.check_device(file, p, &plan).map(|()| Request::new(p, scene, plan, frames))
        })?;
        self.buffers.start_request();
        let mut ledger = Ledger::default();
        let compiled_before = self.counters.pipelines_compiled;

        let (keys, geometry) = phases.time("upload", || -> Result<_, Failure> {
            let keys = self.upload_textures(&r, &mut ledger)?;
            Ok((keys, self.upload_geometry(&r, &mut ledger)))
        })?;

        let alpha_to_coverage =
            r.samples > 1 && r.plan.materials.iter().any(|m| scene.materials.get(m).is_some_and(|m| m.alpha_to_coverage));
        let coverage_measured = alpha_to_coverage && !self.techniques.antialiasing.coverage_offsets.contains_key(&r.samples);
        phases.time("pipelines", || self.ensure_frame_pipelines(&r, coverage_measured))?;
        let compiled = self.counters.pipelines_compiled - compiled_before;
        if compiled > 0 {
            self.save_pipeline_cache();
        }

        let (extra_textures, groups) = phases.time("setup", || {
            let extra_textures = self.ensure_frame_targets(&r, &mut ledger);
            let groups = self.bind_groups(&r, &keys, &geometry, &extra_textures, &mut ledger);
            (extra_textures, groups)
        });
        let (group2, depth_compiled) = self.projection_frame(&r, &geometry, phases, &mut ledger)?;
        self.counters.pipelines_compiled += depth_compiled;
        let depth_passes = group2.as_ref().is_some_and(|g| g.has_depth_passes());

        // Two timestamps per timed pass (the graph's passes, the main pass's sample renders
        // counted as one, then each post-process pass) of each of the last `timed` frames (a
        // query set holds at most QUERY_SET_MAX_QUERIES).
        let timed_passes = r.graph.passes.len() as u32 + r.posts.len() as u32;
        let timed = r.frames.min(wgpu::QUERY_SET_MAX_QUERIES / (2 * timed_passes));
        let (shadow_queries, queries) = phases.time("setup", || {
            let shadow = (self.gpu.timestamps && depth_passes).then(|| self.timestamps("shadow ", 2 * r.frames, &mut ledger));
            (shadow, self.gpu.timestamps.then(|| self.timestamps("", 2 * timed * timed_passes, &mut ledger)))
        });
        let device = &self.gpu.device;

        let aa_targets = self.techniques.antialiasing.targets.get(&(r.width, r.height, r.antialiasing));
        let views = phases.time("setup", || self.views(&r, &extra_textures));
        let resources = FrameResources {
            geometry: &geometry,
            groups: &groups,
            group2: group2.as_ref(),
            mains: main_attachments(&r.antialiasing, &views, aa_targets),
            views: &views,
            aa_targets,
            queries: queries.as_ref(),
            shadow_queries: shadow_queries.as_ref(),
            timed_passes,
            first_timed: r.frames - timed,
            align: device.limits().min_uniform_buffer_offset_alignment as u64,
        };
        let drawn = match phases.time("render", || self.draw_frames(&r, &resources, after_frame))? {
            Ok(drawn) => drawn,
            Err(drawn) => {
                // Stopped by the front end: its frames were drawn, nothing is read back.
                self.counters.frames += drawn as u64;
                self.gpu.take_errors()?;
                return Ok(None);
            }
        };
        let half = phases.time("readback", || self.read_image(&r, drawn.image))?;
        let timings = Timings {
            frame_wall_ms: drawn.frame_wall_ms,
            record_ms: drawn.record_ms,
            submit_ms: drawn.submit_ms,
            // Per timed frame, each timed pass's milliseconds.
            pass_ms: queries
                .as_ref()
                .zip(drawn.queries)
                .map(|(q, m)| q.read_ms(&self.gpu, m))
                .transpose()?
                .map(|ms| ms.chunks_exact(timed_passes as usize).map(<[f64]>::to_vec).collect()),
            shadow_ms: shadow_queries.as_ref().zip(drawn.shadow).map(|(q, m)| q.read_ms(&self.gpu, m)).transpose()?,
        };
        self.gpu.take_errors()?;
        self.counters.frames += r.frames as u64;

        let stats = phases.time("stats", || {
            // Alpha to coverage's offset, with whether this request measured it; the depth
            // passes' pipelines compiled.
            let coverage = alpha_to_coverage.then_some(coverage_measured);
            self.request_stats(&r, keys, group2.as_ref(), &ledger, &timings, compiled, coverage, depth_passes.then_some(depth_compiled))
        });
        Ok(Some(Rendered { width: r.width, height: r.height, half, stats }))
    }

    /// The stats of a request drawn: its passes (those that built cached resources for it
    /// first), its resources and times, and what only some requests have.
    #[allow(clippy::too_many_arguments)]
    fn request_stats(
        &self,
        r: &Request,
        keys: TextureKeys,
        group2: Option<&crate::techniques::projection::Frame>,
        ledger: &Ledger,
        timings: &Timings,
        compiled: u64,
        coverage: Option<bool>,
        depth_compiled: Option<u64>,
    ) -> serde_json::Value {
        // Passes that built cached resources for this frame (GPU mip chains, then summed-area
        // tables and RIP-map atlases), then the frame's own.
        let mut passes = keys.mip_passes;
        passes.extend(keys.table_passes);
        passes.extend(pass_records(r, group2, timings));
        if let Some(t) = r.graph.targets.iter().find(|t| t.name == "environment cube" && t.mip_levels > 1) {
            // Untimed (it shares the frame's encoder; the face passes around it are timed).
            let at = passes.iter().position(|p| p["name"] == ENVIRONMENT_LAST_FACE).map_or(passes.len(), |i| i + 1);
            passes.insert(
                at,
                json!({"name": "environment mips", "kind": "compute", "gpu_time_ms": null, "kernel": MipKernel::Box,
                       "levels": t.mip_levels, "dispatches": t.mip_levels - 1, "reads": ["environment cube"]}),
            );
        }
        let mut stats = self.stats(r, passes, ledger, timings, compiled);
        // The chains made for this frame (GPU or CPU), with their wall times.
        stats["mip_generation"] = json!(keys.mip_made);
        if !matches!(r.antialiasing, Antialiasing::None {}) {
            stats["antialiasing"] = json!(r.antialiasing);
            if let Some(measured_now) = coverage {
                stats["alpha_to_coverage"] =
                    json!({"coverage_offset": self.techniques.antialiasing.coverage_offsets[&r.samples], "measured_now": measured_now});
            }
            // With post-process passes, each pass's median over the timed frames too.
            if let (Some(f), false) = (&timings.pass_ms, r.posts.is_empty()) {
                let names = std::iter::once("main").chain(r.posts.iter().map(|p| p.name()));
                stats["frames"]["median_pass_gpu_ms"] = names
                    .enumerate()
                    .map(|(i, n)| (n.to_owned(), json!(median(&f.iter().map(|p| p[i]).collect::<Vec<_>>()))))
                    .collect::<serde_json::Map<_, _>>()
                    .into();
            }
        }
        if let Some(n) = depth_compiled {
            // The depth passes' pipelines (one per slope-scaled bias), beside the main pass's.
            stats["depth_pipelines_compiled"] = json!(n);
        }
        stats
    }

    /// Textures (with their mip chains, rip-maps and summed-area tables) and samplers: from
    /// the caches, or made now and cached for later requests.
    fn upload_textures(&mut self, r: &Request, ledger: &mut Ledger) -> Result<TextureKeys, Failure> {
        let (p, scene) = (r.p, r.scene);
        let mut keys = TextureKeys::default();
        for (name, needs) in &r.plan.textures {
            let how = scene.textures.get(name).map_or(Default::default(), |t| (t.mip_kernel, t.mip_generation));
            let bc1 = scene.textures.get(name).and_then(|t| (t.compression == Compression::Bc1).then(|| t.bc1_mode.unwrap_or_default()));
            let tint = scene.textures.get(name).is_some_and(|t| t.mip_tint);
            let (key, reused, reports) = self.ensure_texture(name, &p.textures[name], needs.mips.then_some(how), bc1, tint)?;
            let mut record = self.textures[&key].record.clone();
            record["label"] = json!(name);
            ledger.add(record, reused);
            for mut r in reports {
                r.generation["texture"] = json!(name);
                if let Some(mut pass) = r.pass {
                    pass["texture"] = json!(name);
                    keys.mip_passes.push(pass);
                }
                keys.mip_made.push(r.generation);
            }
            keys.textures.insert(name.clone(), key);
            if needs.ripmap {
                let (key, reused, ms) = self.techniques.filtering.ensure_ripmap(&self.gpu, name, &p.textures[name]);
                // Cached by content: the label is this scene's name for it, as for textures.
                let mut record = self.techniques.filtering.ripmaps[&key].record.clone();
                record["label"] = json!(format!("{name} ripmap"));
                ledger.add(record, reused);
                if !reused {
                    keys.table_passes.push(json!({"name": "ripmap", "kind": "cpu", "texture": name, "gpu_time_ms": null, "wall_ms": ms}));
                }
                keys.ripmaps.insert(name.clone(), key);
            }
            if needs.summed_area {
                let texture_key = keys.textures[name].clone();
                let (key, reused, ms) = self.techniques.filtering.ensure_sat(
                    &self.gpu,
                    name,
                    &self.textures[&texture_key].view,
                    &texture_key,
                    &p.textures[name],
                )?;
                let mut record = self.techniques.filtering.sats[&key].1.clone();
                record["label"] = json!(format!("{name} summed-area table"));
                ledger.add(record, reused);
                if !reused {
                    keys.table_passes
                        .push(json!({"name": "summed_area", "kind": "compute", "texture": name, "gpu_time_ms": null, "wall_ms": ms}));
                }
                keys.sats.insert(name.clone(), key);
            }
        }
        if r.graph.targets.iter().any(|t| t.mip_levels > 1) && self.techniques.multipass.dynamic_mips.is_none() {
            self.techniques.multipass.dynamic_mips = Some(crate::techniques::multipass::cube_mips::DynamicCubeMips::new(&self.gpu.device));
        }
        // A static environment cube: built once per content of its faces, and cached as textures are.
        let environment = r.plan.materials.iter().filter_map(|n| scene.materials[n].environment.as_ref()).next();
        if let Some((env, EnvironmentSource::Static { faces })) = environment.map(|e| (e, &e.source)) {
            let first = &scene.textures[&faces[0]];
            let mips = footprint_scene::uses::environment_mips(scene, env).then_some((first.mip_kernel, first.mip_generation));
            let srgb = p.textures[&faces[0]].srgb;
            let contents: Vec<&str> = faces.iter().map(|f| p.textures[f].key.as_str()).collect();
            let key = format!("environment:{}:srgb={srgb}:mips={mips:?}", contents.join("|"));
            let images: [&footprint_cpu::image::Rgba8; 6] = std::array::from_fn(|i| &*p.textures[&faces[i]].image);
            let (key, reused, reports) =
                self.ensure_cube(key, crate::techniques::multipass::cube_mips::CubeUse::Environment, images, srgb, mips)?;
            for mut report in reports {
                report.generation["texture"] = json!("static environment cube");
                if let Some(mut pass) = report.pass {
                    pass["texture"] = json!("static environment cube");
                    keys.mip_passes.push(pass);
                }
                keys.mip_made.push(report.generation);
            }
            keys.environment_cube = Some((key, reused));
        }
        for name in &r.plan.samplers {
            let (key, reused) = self.ensure_sampler(&scene.samplers[name]);
            ledger.add(json!({"kind": "sampler", "label": name, "bytes": 0}), reused);
            keys.samplers.insert(name.clone(), key);
        }
        Ok(keys)
    }

    /// This request's meshes, instances and uniforms, in buffers from the engine's pool (kept
    /// from an earlier request of the same sizes, rewritten where their contents differ) or
    /// made now.
    fn upload_geometry(&mut self, r: &Request, ledger: &mut Ledger) -> Geometry {
        let (p, scene) = (r.p, r.scene);
        // All batches share one vertex and one index buffer; instances are in batch order.
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut instances: Vec<InstanceData> = Vec::new();
        let mut draws = Vec::new();
        for b in &p.batches {
            let first = instances.len() as u32;
            match r.graph.billboard {
                Some((bb, model)) if std::ptr::eq(b, &p.batches[bb]) => instances.push(InstanceData::of_matrix(model)),
                _ => instances.extend(b.objects.iter().map(|&i| instance_data(&scene.objects[i]))),
            }
            draws.push((
                indices.len() as u32..(indices.len() + b.mesh.indices.len()) as u32,
                vertices.len() as i32,
                first..instances.len() as u32,
            ));
            vertices.extend(&b.mesh.vertices);
            indices.extend(&b.mesh.indices);
        }
        // The bake's attributes, vertex for vertex alongside `vertices` (zero for batches
        // that do not read them), only when a batch has them.
        let bake_attributes: Option<Vec<[f32; 3]>> = p.batches.iter().any(|b| b.bake_attributes.is_some()).then(|| {
            p.batches.iter().flat_map(|b| b.bake_attributes.clone().unwrap_or_else(|| vec![[0.0; 3]; b.mesh.vertices.len()])).collect()
        });
        // A scene without objects still binds one (unused) instance.
        let instances = if instances.is_empty() { vec![InstanceData::zeroed()] } else { instances };
        // Supersampling: one frame-uniform slot per sample, its camera shifted to the sample.
        let frame = frame_uniform(scene);
        let frame_bytes = if r.positions.is_empty() {
            bytemuck::bytes_of(&frame).to_vec()
        } else {
            let slot = self.uniform_slot(std::mem::size_of::<FrameUniform>()) as usize;
            let mut bytes = vec![0u8; slot * r.positions.len()];
            let view_proj = glam::Mat4::from_cols_array_2d(&frame.view_proj);
            for (k, s) in r.positions.iter().enumerate() {
                let mut f = frame;
                f.view_proj = crate::techniques::antialiasing::jittered(view_proj, *s, r.width, r.height).to_cols_array_2d();
                bytes[k * slot..][..std::mem::size_of::<FrameUniform>()].copy_from_slice(bytemuck::bytes_of(&f));
            }
            bytes
        };
        // One material slot per batch at the device's dynamic-offset alignment.
        let material_stride = self.uniform_slot(std::mem::size_of::<MaterialUniform>());
        let mut material_bytes = vec![0u8; (material_stride * p.batches.len().max(1) as u64) as usize];
        for (i, b) in p.batches.iter().enumerate() {
            let m = &scene.materials[&b.material];
            let sampler = m.base_color_texture.as_ref().map(|t| &scene.samplers[&t.sampler]);
            // A billboard shows its impostor texture as it is: unlit, white.
            let u = if b.billboard { material_uniform(&billboard_material(), None) } else { material_uniform(m, sampler) };
            material_bytes[i * material_stride as usize..][..std::mem::size_of::<MaterialUniform>()]
                .copy_from_slice(bytemuck::bytes_of(&u));
        }
        let (gpu, pool) = (&self.gpu, &mut self.buffers);
        let mut buffer = |label: &str, contents: &[u8], usage| {
            let (buffer, reused) = pool.with_contents(gpu, label, contents, usage);
            ledger.add(buffer_record(label, contents.len() as u64), reused);
            buffer
        };
        let vertex_buffer = (!vertices.is_empty()).then(|| buffer("vertices", bytemuck::cast_slice(&vertices), wgpu::BufferUsages::VERTEX));
        let index_buffer = (!indices.is_empty()).then(|| buffer("indices", bytemuck::cast_slice(&indices), wgpu::BufferUsages::INDEX));
        let bake_buffer = bake_attributes.map(|a| buffer("bake attributes", bytemuck::cast_slice(&a), wgpu::BufferUsages::VERTEX));
        let instance_buffer = buffer("instances", bytemuck::cast_slice(&instances), wgpu::BufferUsages::STORAGE);
        let frame_buffer = buffer("frame uniforms", &frame_bytes, wgpu::BufferUsages::UNIFORM);
        let material_buffer = buffer("material uniforms", &material_bytes, wgpu::BufferUsages::UNIFORM);
        Geometry { vertex_buffer, index_buffer, bake_buffer, draws, frame_buffer, material_buffer, instance_buffer, material_stride }
    }

    /// Bytes a uniform of `size` takes in a buffer of several bound at dynamic offsets.
    fn uniform_slot(&self, size: usize) -> u64 {
        (size as u64).next_multiple_of(self.gpu.device.limits().min_uniform_buffer_offset_alignment as u64)
    }

    /// The graph's and the post-process passes' pipelines, compiled unless cached, and
    /// alpha-to-coverage's offset for this sample count when `measure_coverage` (not yet
    /// measured).
    fn ensure_frame_pipelines(&mut self, r: &Request, measure_coverage: bool) -> Result<(), Failure> {
        if measure_coverage {
            let offset = crate::techniques::antialiasing::measure_coverage_offset(&self.gpu, r.samples)?;
            self.techniques.antialiasing.coverage_offsets.insert(r.samples, offset);
        }
        for key in r.graph.pipelines() {
            self.ensure_pipeline(key);
        }
        if !r.posts.is_empty() {
            let cache = self.pipeline_cache.as_ref().map(|(c, _)| c);
            let post = self
                .techniques
                .antialiasing
                .post
                .get_or_insert_with(|| crate::techniques::antialiasing::PostPipelines::new(&self.gpu.device));
            for &pass in r.posts {
                if post.ensure(&self.gpu.device, pass, cache) {
                    self.counters.pipelines_compiled += 1;
                }
            }
        }
        Ok(())
    }

    /// The colour and depth targets, the graph's other targets and antialiasing's, from the
    /// pools or made now. Returns, per texture of the graph, its pooled target (none for the
    /// colour and depth targets).
    fn ensure_frame_targets(&mut self, r: &Request, ledger: &mut Ledger) -> Vec<Option<(usize, bool)>> {
        let (width, height, graph) = (r.width, r.height, &r.graph);
        for (record, reused) in self.ensure_targets(width, height, r.samples == 1) {
            ledger.add(record, reused);
        }
        // The frame graph's other targets.
        let extra_textures = self.ensure_extra_targets(graph);
        for (serves, extra) in graph.textures.iter().zip(&extra_textures) {
            if let Some((i, reused)) = extra {
                let mut record = self.target_pool[*i].record.clone();
                record["label"] = json!(graph.targets[serves[0]].name);
                if serves.len() > 1 {
                    record["targets"] = json!(serves.iter().map(|&t| graph.targets[t].name).collect::<Vec<_>>());
                }
                ledger.add(record, *reused);
            }
        }
        if !matches!(r.antialiasing, Antialiasing::None {}) {
            let key = (width, height, r.antialiasing);
            let reused = self.techniques.antialiasing.targets.contains_key(&key);
            if !reused {
                // Keep the extra targets of a few sizes and methods only.
                if self.techniques.antialiasing.targets.len() >= 4 {
                    self.techniques.antialiasing.targets.clear();
                }
                self.techniques
                    .antialiasing
                    .targets
                    .insert(key, crate::techniques::antialiasing::Targets::new(&self.gpu, width, height, &r.antialiasing, DEPTH_FORMAT));
            }
            for rec in &self.techniques.antialiasing.targets[&key].records {
                ledger.add(rec.clone(), reused);
            }
        }
        extra_textures
    }

    /// A graph target's texture: the colour and depth targets' own, or the pool's.
    fn target_texture(&self, r: &Request, extra_textures: &[Option<(usize, bool)>], t: usize) -> &wgpu::Texture {
        let targets = &self.targets[&(r.width, r.height)];
        match t {
            0 => &targets.colour,
            1 => &targets.depth.as_ref().expect("a depth target").0,
            _ => &self.target_pool[extra_textures[r.graph.physical[t]].expect("a pooled target").0].texture,
        }
    }

    /// Every bind group the draws use, made for this request (what they bind is cached or the
    /// request's own).
    fn bind_groups(
        &self,
        r: &Request,
        keys: &TextureKeys,
        geometry: &Geometry,
        extra_textures: &[Option<(usize, bool)>],
        ledger: &mut Ledger,
    ) -> BindGroups {
        let frame_slot = self.uniform_slot(std::mem::size_of::<FrameUniform>());
        let camera = (0..r.positions.len().max(1) as u64)
            .map(|k| {
                let frame = wgpu::BufferBinding {
                    buffer: &geometry.frame_buffer,
                    offset: k * frame_slot,
                    size: wgpu::BufferSize::new(std::mem::size_of::<FrameUniform>() as u64),
                };
                self.frame_group("frame+material+instances", wgpu::BindingResource::Buffer(frame), geometry)
            })
            .collect();
        // The reflected camera's uniforms, only for a mirror.
        let reflected =
            r.graph.reflected.map(|view| self.view_group(r.scene, geometry, view, "reflected frame uniforms", "reflected frame", ledger));
        // Each face's camera of a dynamic environment map.
        let faces = r
            .graph
            .faces
            .iter()
            .enumerate()
            .map(|(i, &view)| {
                self.view_group(r.scene, geometry, view, &format!("environment face {i} frame uniforms"), "environment face", ledger)
            })
            .collect();
        let textures = self.texture_groups(r, keys);
        let stages = self.stage_groups(r, keys, ledger);
        let mirror = self.sampled_target_group(r, extra_textures, "mirror texture", ledger);
        let impostor = self.sampled_target_group(r, extra_textures, "impostor texture", ledger);
        let capture =
            r.graph.capture.map(|view| self.view_group(r.scene, geometry, view, "impostor frame uniforms", "impostor capture", ledger));
        let environment = self.environment_group(r, keys, extra_textures, ledger);
        let environment_mips = self.techniques.multipass.dynamic_mips.as_ref().and_then(|m| {
            let t = r.graph.targets.iter().position(|t| t.name == "environment cube" && t.mip_levels > 1)?;
            Some(m.chain(&self.gpu.device, self.target_texture(r, extra_textures, t)))
        });
        BindGroups { camera, reflected, faces, capture, textures, stages, mirror, impostor, environment, environment_mips }
    }

    /// Group 0: `frame` (the camera's uniforms), the material slots and the instances.
    fn frame_group(&self, label: &str, frame: wgpu::BindingResource, geometry: &Geometry) -> wgpu::BindGroup {
        self.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &self.frame_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &geometry.material_buffer,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<MaterialUniform>() as u64),
                    }),
                },
                wgpu::BindGroupEntry { binding: 2, resource: geometry.instance_buffer.as_entire_binding() },
            ],
        })
    }

    /// Group 0 seen from another camera (`view`: its view-projection matrix and eye), with its
    /// own uniform buffer.
    fn view_group(
        &self,
        scene: &Scene,
        geometry: &Geometry,
        (view_proj, eye): (glam::Mat4, glam::Vec3),
        buffer_label: &str,
        label: &str,
        ledger: &mut Ledger,
    ) -> wgpu::BindGroup {
        let mut u = frame_uniform(scene);
        u.view_proj = view_proj.to_cols_array_2d();
        u.eye = [eye.x, eye.y, eye.z, 1.0];
        ledger.add(buffer_record(buffer_label, std::mem::size_of::<FrameUniform>() as u64), false);
        let buffer = buffer_with(&self.gpu, buffer_label, bytemuck::bytes_of(&u), wgpu::BufferUsages::UNIFORM);
        self.frame_group(label, buffer.as_entire_binding(), geometry)
    }

    /// One texture bind group per (texture, sampler) pair in use.
    fn texture_groups(&self, r: &Request, keys: &TextureKeys) -> BTreeMap<(String, String), wgpu::BindGroup> {
        let scene = r.scene;
        let mut texture_groups = BTreeMap::new();
        for name in &r.plan.materials {
            if let Some(tu) = scene.materials.get(name).and_then(|m| m.base_color_texture.as_ref()) {
                texture_groups.entry((tu.texture.clone(), tu.sampler.clone())).or_insert_with(|| {
                    let mut entries = vec![
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&self.textures[&keys.textures[&tu.texture]].view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&self.samplers[&keys.samplers[&tu.sampler]]),
                        },
                    ];
                    let kind = footprint_scene::uses::texture_kind(scene, &tu.texture);
                    let cube = kind == Some(TextureKind::Cube);
                    if cube {
                        entries[0].binding = 4;
                    }
                    if kind == Some(TextureKind::Volume) {
                        entries[0].binding = crate::techniques::volume::VOLUME_BINDING;
                    }
                    let layout = match scene.samplers[&tu.sampler].method {
                        _ if cube => &self.techniques.projection.as_ref().expect("made with the cube pipeline").cube_layout,
                        _ if kind == Some(TextureKind::Volume) => &self.techniques.volume.layout,
                        SamplerMethod::Ripmap => {
                            entries.push(wgpu::BindGroupEntry {
                                binding: 2,
                                resource: wgpu::BindingResource::TextureView(
                                    &self.techniques.filtering.ripmaps[&keys.ripmaps[&tu.texture]].view,
                                ),
                            });
                            &self.techniques.filtering.rip_layout
                        }
                        SamplerMethod::SummedArea => {
                            entries.push(wgpu::BindGroupEntry {
                                binding: 3,
                                resource: self.techniques.filtering.sats[&keys.sats[&tu.texture]].0.as_entire_binding(),
                            });
                            &self.techniques.filtering.sat_layout
                        }
                        _ => &self.texture_layout,
                    };
                    self.gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&tu.texture), layout, entries: &entries })
                });
            }
        }
        texture_groups
    }

    /// Materials with combiner stages: their texture slots (a 1×1 texture and a plain
    /// sampler in the empty ones) and their stage uniforms.
    fn stage_groups(&self, r: &Request, keys: &TextureKeys, ledger: &mut Ledger) -> BTreeMap<String, wgpu::BindGroup> {
        let (scene, device) = (r.scene, &self.gpu.device);
        let stage_materials: Vec<&String> =
            r.plan.materials.iter().filter(|m| scene.materials.get(*m).is_some_and(|m| !m.stages.is_empty())).collect();
        let empty_slot =
            stage_materials.iter().any(|m| scene.materials[*m].textures.len() < footprint_scene::limits::MAX_TEXTURE_SLOTS).then(|| {
                let desc = wgpu::TextureDescriptor {
                    label: Some("empty texture slot"),
                    size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                };
                let tex = device.create_texture(&desc);
                self.gpu.queue.write_texture(
                    tex.as_image_copy(),
                    &[255; 4],
                    wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4), rows_per_image: None },
                    desc.size,
                );
                ledger.add(texture_record("empty texture slot", "texture slot", &desc), false);
                ledger.add(json!({"kind": "sampler", "label": "empty slot sampler", "bytes": 0}), false);
                (tex.create_view(&Default::default()), device.create_sampler(&Default::default()))
            });
        let mut stage_groups = BTreeMap::new();
        for name in stage_materials {
            let m = &scene.materials[name];
            let label = format!("stage uniforms: {name}");
            ledger.add(buffer_record(&label, std::mem::size_of::<StageUniform>() as u64), false);
            let uniforms = buffer_with(&self.gpu, &label, bytemuck::bytes_of(&stage_uniform(scene, m)), wgpu::BufferUsages::UNIFORM);
            let mut entries = Vec::new();
            for i in 0..footprint_scene::limits::MAX_TEXTURE_SLOTS {
                let (view, sampler) = match m.textures.get(i) {
                    Some(tu) => (&self.textures[&keys.textures[&tu.texture]].view, &self.samplers[&keys.samplers[&tu.sampler]]),
                    None => {
                        let (v, s) = empty_slot.as_ref().expect("made for materials with empty slots");
                        (v, s)
                    }
                };
                entries.push(wgpu::BindGroupEntry { binding: 4 + i as u32, resource: wgpu::BindingResource::TextureView(view) });
                entries.push(wgpu::BindGroupEntry { binding: 8 + i as u32, resource: wgpu::BindingResource::Sampler(sampler) });
            }
            entries.push(wgpu::BindGroupEntry { binding: 12, resource: uniforms.as_entire_binding() });
            stage_groups.insert(
                name.clone(),
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&label),
                    layout: &self.techniques.multipass.stages_layout,
                    entries: &entries,
                }),
            );
        }
        stage_groups
    }

    /// A target read as a texture through a bilinear sampler: the render-to-texture mirror
    /// reads its reflection at its own pixel's position, a billboard its impostor image.
    fn sampled_target_group(
        &self,
        r: &Request,
        extra_textures: &[Option<(usize, bool)>],
        name: &str,
        ledger: &mut Ledger,
    ) -> Option<wgpu::BindGroup> {
        let device = &self.gpu.device;
        r.graph.targets.iter().position(|t| t.name == name).map(|t| {
            ledger.add(json!({"kind": "sampler", "label": format!("{name} sampler"), "bytes": 0}), false);
            let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            });
            let view = self.target_texture(r, extra_textures, t).create_view(&Default::default());
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(name),
                layout: &self.texture_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
                ],
            })
        })
    }

    /// The environment cube of a shiny material: the dynamic one's target, or a static one
    /// made here from its six textures.
    fn environment_group(
        &self,
        r: &Request,
        keys: &TextureKeys,
        extra_textures: &[Option<(usize, bool)>],
        ledger: &mut Ledger,
    ) -> Option<wgpu::BindGroup> {
        let (scene, device) = (r.scene, &self.gpu.device);
        r.plan.materials.iter().filter_map(|n| scene.materials[n].environment.as_ref()).next().map(|env| {
            let view = match &env.source {
                EnvironmentSource::Dynamic { .. } => {
                    let t = r.graph.targets.iter().position(|t| t.name == "environment cube").expect("the graph has the cube");
                    self.target_texture(r, extra_textures, t).create_view(&wgpu::TextureViewDescriptor {
                        dimension: Some(wgpu::TextureViewDimension::Cube),
                        ..Default::default()
                    })
                }
                EnvironmentSource::Static { .. } => {
                    let (key, reused) = keys.environment_cube.as_ref().expect("made with the textures");
                    let cube = &self.textures[key];
                    ledger.add(cube.record.clone(), *reused);
                    cube.view.clone()
                }
            };
            // The scene's sampler when the environment names one (listed with the scene's
            // samplers), else bilinear at level 0.
            let own;
            let sampler = match &env.sampler {
                Some(name) => &self.samplers[&keys.samplers[name]],
                None => {
                    ledger.add(json!({"kind": "sampler", "label": "environment sampler", "bytes": 0}), false);
                    own = device.create_sampler(&wgpu::SamplerDescriptor {
                        mag_filter: wgpu::FilterMode::Linear,
                        min_filter: wgpu::FilterMode::Linear,
                        ..Default::default()
                    });
                    &own
                }
            };
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("environment cube"),
                layout: &self.techniques.multipass.environment_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 13, resource: wgpu::BindingResource::TextureView(&view) },
                    wgpu::BindGroupEntry { binding: 14, resource: wgpu::BindingResource::Sampler(sampler) },
                ],
            })
        })
    }

    /// Bind group 2 (texgen and projection), only for scenes with generated coordinates, projectors or
    /// shadow maps; with the depth pipelines it compiled.
    fn projection_frame(
        &mut self,
        r: &Request,
        geometry: &Geometry,
        phases: &mut Phases,
        ledger: &mut Ledger,
    ) -> Result<(Option<crate::techniques::projection::Frame>, u64), Failure> {
        if !r.plan.variants.iter().any(|k| k.texgen != TexgenVariant::Off || k.projection != ProjectionVariant::Off) {
            return Ok((None, 0));
        }
        let projection = r.plan.variants.iter().any(|k| k.projection != ProjectionVariant::Off);
        let mut depth_compiled = 0u64;
        let projector_images: Vec<&footprint_cpu::prepare::PreparedTexture> =
            r.scene.projectors.iter().map(|pr| &r.p.textures[&pr.texture]).collect();
        let state = self.techniques.projection.get_or_insert_with(|| crate::techniques::projection::State::new(&self.gpu.device));
        let mut add = |rec| ledger.add(rec, false);
        // Made for each request (projector layers uploaded, shadow maps allocated): upload time.
        let gpu = &self.gpu;
        let frame = phases.time("upload", || {
            crate::techniques::projection::frame(
                state,
                gpu,
                r.scene,
                &r.p.batches,
                &projector_images,
                &geometry.instance_buffer,
                projection,
                &mut add,
                &mut depth_compiled,
            )
        })?;
        Ok((Some(frame), depth_compiled))
    }

    /// The colour and depth targets' views, and a view per target and array layer beyond
    /// them (a cube map's faces are drawn one by one).
    fn views(&self, r: &Request, extra_textures: &[Option<(usize, bool)>]) -> Views {
        let targets = &self.targets[&(r.width, r.height)];
        let extra = (0..r.graph.targets.len())
            .map(|t| {
                if t < 2 {
                    return Vec::new();
                }
                (0..r.graph.targets[t].layers)
                    .map(|l| {
                        self.target_texture(r, extra_textures, t).create_view(&wgpu::TextureViewDescriptor {
                            dimension: Some(wgpu::TextureViewDimension::D2),
                            base_array_layer: l,
                            array_layer_count: Some(1),
                            mip_level_count: Some(1),
                            ..Default::default()
                        })
                    })
                    .collect()
            })
            .collect();
        Views { target: targets.colour_view.clone(), depth: targets.depth.as_ref().map(|(_, v, _)| v.clone()), extra }
    }

    /// The request's `frames` frames, each encoded, submitted and waited for, `after_frame`
    /// called after each; the last frame's submission also copies the colour target and the
    /// timestamps for reading back, and their buffers' mappings are asked for before its wait,
    /// so that the request waits for the GPU once a frame and not again to read back.
    /// `Err(n)`: `after_frame` stopped the request after frame `n`.
    fn draw_frames(
        &self,
        r: &Request,
        resources: &FrameResources,
        after_frame: &mut dyn FnMut(u32) -> ControlFlow<()>,
    ) -> Result<Result<Drawn, u32>, Failure> {
        let device = &self.gpu.device;
        let mut frame_wall_ms = Vec::with_capacity(r.frames as usize);
        let (mut record_ms, mut submit_ms) = (Vec::with_capacity(r.frames as usize), Vec::with_capacity(r.frames as usize));
        let mut mappings = None;
        for f in 0..r.frames {
            let last = f + 1 == r.frames;
            let t = Instant::now();
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
            self.encode_frame(r, resources, f, &mut encoder);
            let smaa = r.posts.iter().position(|&p| p == Post::Smaa).zip(resources.aa_targets);
            if last && smaa.is_none() {
                self.encode_readback(r, resources, &mut encoder);
            }
            let commands = encoder.finish();
            record_ms.push(t.elapsed().as_secs_f64() * 1000.0);
            self.gpu.queue.submit([commands]);
            if let Some((i, aa)) = smaa {
                // SMAA resolves in the crate's own submission, after the main pass's; the copy
                // for reading back follows it in one more.
                let slot = (f >= resources.first_timed).then(|| 2 * resources.timed_passes * (f - resources.first_timed));
                let at = slot.map(|s| s + 2 * (r.graph.passes.len() + i) as u32);
                aa.resolve_smaa(&self.gpu, &resources.views.target, resources.queries.zip(at).map(|(q, at)| (&q.set, at)));
                if last {
                    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
                    self.encode_readback(r, resources, &mut encoder);
                    self.gpu.queue.submit([encoder.finish()]);
                }
            }
            submit_ms.push(t.elapsed().as_secs_f64() * 1000.0 - record_ms[f as usize]);
            if last {
                mappings = Some(self.request_readback(r, resources));
            }
            device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Failure::Device(format!("waiting for the GPU: {e}")))?;
            frame_wall_ms.push(t.elapsed().as_secs_f64() * 1000.0);
            if after_frame(f + 1).is_break() {
                if mappings.is_some() {
                    // Nothing is read back: the buffers are left unmapped for the next request.
                    self.readback_buffers(r, resources).for_each(wgpu::Buffer::unmap);
                }
                return Ok(Err(f + 1));
            }
        }
        self.gpu.take_errors()?;
        let (image, queries, shadow) = mappings.expect("asked for with the last frame");
        Ok(Ok(Drawn { frame_wall_ms, record_ms, submit_ms, image, queries, shadow }))
    }

    /// The mappings of the readback buffers (the image, the timestamps, the shadow passes'
    /// timestamps), asked for after the submission that fills them.
    fn request_readback(&self, r: &Request, resources: &FrameResources) -> (Mapping, Option<Mapping>, Option<Mapping>) {
        let image = Mapping::request(&self.targets[&(r.width, r.height)].readback);
        (image, resources.queries.map(|q| Mapping::request(&q.readback)), resources.shadow_queries.map(|q| Mapping::request(&q.readback)))
    }

    /// The buffers `request_readback` maps.
    fn readback_buffers<'a>(&'a self, r: &Request, resources: &FrameResources<'a>) -> impl Iterator<Item = &'a wgpu::Buffer> {
        let image = &self.targets[&(r.width, r.height)].readback;
        std::iter::once(image).chain([resources.queries, resources.shadow_queries].into_iter().flatten().map(|q| &q.readback))
    }

    /// The copy of the colour target into the readback buffer, and the timestamps' resolve.
    fn encode_readback(&self, r: &Request, resources: &FrameResources, encoder: &mut wgpu::CommandEncoder) {
        let targets = &self.targets[&(r.width, r.height)];
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &targets.colour,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &targets.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(targets.bytes_per_row),
                    rows_per_image: Some(r.height),
                },
            },
            wgpu::Extent3d { width: r.width, height: r.height, depth_or_array_layers: 1 },
        );
        for q in [resources.queries, resources.shadow_queries].into_iter().flatten() {
            q.resolve(encoder);
        }
    }

    /// Frame `f`'s commands: the shadow depth passes, the graph's passes, then the
    /// post-process passes.
    fn encode_frame(&self, r: &Request, res: &FrameResources, f: u32, encoder: &mut wgpu::CommandEncoder) {
        // This frame's first query, when it is timed.
        let slot = (f >= res.first_timed).then(|| 2 * res.timed_passes * (f - res.first_timed));
        let geometry = res.geometry;
        if let (Some(g2), Some(vb), Some(ib)) = (res.group2, &geometry.vertex_buffer, &geometry.index_buffer) {
            if g2.has_depth_passes() {
                let state = self.techniques.projection.as_ref().expect("made with group 2");
                let meshes = crate::techniques::projection::Meshes { vertex_buffer: vb, index_buffer: ib, draws: &geometry.draws };
                g2.encode_depth_passes(state, encoder, meshes, res.shadow_queries.map(|q| (&q.set, 2 * f)), res.align);
            }
        }
        for (pi, gp) in r.graph.passes.iter().enumerate() {
            self.encode_graph_pass(r, res, gp, slot.map(|s| s + 2 * pi as u32), encoder);
            if let (Some(chain), ENVIRONMENT_LAST_FACE) = (&res.groups.environment_mips, gp.name) {
                self.techniques.multipass.dynamic_mips.as_ref().expect("made with the chain").encode(chain, encoder);
            }
        }
        if let (Some(post), Some(aa_t)) = (&self.techniques.antialiasing.post, res.aa_targets) {
            let npasses = r.graph.passes.len() as u32;
            for (i, &pass) in r.posts.iter().enumerate().filter(|(_, &p)| p != Post::Smaa) {
                let ts = res.queries.zip(slot).map(|(q, s)| {
                    let at = s + 2 * (npasses + i as u32);
                    wgpu::RenderPassTimestampWrites {
                        query_set: &q.set,
                        beginning_of_pass_write_index: Some(at),
                        end_of_pass_write_index: Some(at + 1),
                    }
                });
                post.encode(&self.gpu.device, encoder, pass, aa_t, &res.views.target, ts);
            }
        }
    }

    /// One of the graph's passes, its timestamps at `query` and `query + 1` when timed. The
    /// main pass draws into the antialiasing targets (once per sample for supersampling); the
    /// graph's other passes into their own targets.
    fn encode_graph_pass(
        &self,
        r: &Request,
        res: &FrameResources,
        gp: &footprint_cpu::graph::Pass,
        query: Option<u32>,
        encoder: &mut wgpu::CommandEncoder,
    ) {
        let attachments: Vec<Attachment> =
            if gp.name == "main" { res.mains.clone() } else { vec![(res.views.of(gp.colour, gp.layer), None, res.views.of(gp.depth, 0))] };
        let last = attachments.len() - 1;
        let stencil = r.graph.targets[gp.depth].format == TargetFormat::Depth(DepthFormat::Depth24Stencil8);
        // The lod view clears to alpha 0: where nothing was measured.
        let bg = if gp.transparent || r.scene.output.view == OutputView::Lod { [0.0; 4] } else { r.scene.output.background };
        for (k, (colour, resolve, depth)) in attachments.iter().enumerate() {
            let load = if gp.load_colour {
                wgpu::LoadOp::Load
            } else {
                wgpu::LoadOp::Clear(wgpu::Color { r: bg[0] as f64, g: bg[1] as f64, b: bg[2] as f64, a: bg[3] as f64 })
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(gp.name),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: colour,
                    depth_slice: None,
                    resolve_target: *resolve,
                    // A multisampled target lives only until its resolve.
                    ops: wgpu::Operations { load, store: if resolve.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store } },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth,
                    depth_ops: Some(wgpu::Operations {
                        load: if gp.load_depth { wgpu::LoadOp::Load } else { wgpu::LoadOp::Clear(1.0) },
                        store: if gp.store_depth { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard },
                    }),
                    stencil_ops: stencil.then_some(wgpu::Operations { load: wgpu::LoadOp::Clear(0), store: wgpu::StoreOp::Discard }),
                }),
                // The first sample render writes the start, the last the end.
                timestamp_writes: res.queries.zip(query).filter(|_| k == 0 || k == last).map(|(q, s)| wgpu::RenderPassTimestampWrites {
                    query_set: &q.set,
                    beginning_of_pass_write_index: (k == 0).then_some(s),
                    end_of_pass_write_index: (k == last).then_some(s + 1),
                }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let geometry = res.geometry;
            let (Some(vb), Some(ib)) = (&geometry.vertex_buffer, &geometry.index_buffer) else { continue };
            pass.set_vertex_buffer(0, vb.slice(..));
            if let Some(bb) = &geometry.bake_buffer {
                pass.set_vertex_buffer(1, bb.slice(..));
            }
            pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
            if stencil {
                pass.set_stencil_reference(1);
            }
            for d in &gp.draws {
                let b = &r.p.batches[d.batch];
                let m = &r.scene.materials[&b.material];
                pass.set_pipeline(&self.pipelines[&d.pipeline]);
                pass.set_bind_group(0, res.groups.view(d.view, k), &[(d.batch as u64 * geometry.material_stride) as u32]);
                let key = d.pipeline.shader;
                if let Some(group) = res.groups.material(&key, b, m) {
                    pass.set_bind_group(1, group, &[]);
                }
                if let Some(g2) = res.group2.filter(|_| key.texgen != TexgenVariant::Off || key.projection != ProjectionVariant::Off) {
                    let group = if key.texgen == TexgenVariant::StageSlots {
                        g2.slots_group.as_ref().expect("made for stage texgen")
                    } else {
                        &g2.group
                    };
                    pass.set_bind_group(2, group, &[(d.batch as u64 * g2.stride) as u32]);
                }
                if let Some(c) = d.blend_constant {
                    pass.set_blend_constant(wgpu::Color { r: c[0] as f64, g: c[1] as f64, b: c[2] as f64, a: c[3] as f64 });
                }
                let (range, base, instances) = &geometry.draws[d.batch];
                let first = instances.start;
                pass.draw_indexed(range.clone(), *base, first + d.instances.start..first + d.instances.end);
            }
        }
    }

    /// The last frame's image, its rgba16float texels copied once from the mapped readback
    /// buffer with the rows' padding left out.
    fn read_image(&self, r: &Request, mapping: Mapping) -> Result<Vec<u16>, Failure> {
        let targets = &self.targets[&(r.width, r.height)];
        read_mapping(&self.gpu, &targets.readback, mapping, |bytes| {
            let mut texels = Vec::with_capacity((r.width * r.height * 4) as usize);
            for row in bytes.chunks_exact(targets.bytes_per_row as usize) {
                texels.extend(row[..(r.width * 8) as usize].chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]])));
            }
            texels
        })
    }

    /// The stats every request reports (the caller adds what only some have).
    fn stats(&self, r: &Request, passes: Vec<serde_json::Value>, ledger: &Ledger, timings: &Timings, compiled: u64) -> serde_json::Value {
        // A frame's GPU time: all its passes.
        let gpu_ms: Option<Vec<f64>> = timings.pass_ms.as_ref().map(|f| f.iter().map(|p| p.iter().sum()).collect());
        json!({
            "adapter": adapter_json(&self.gpu.info),
            "passes": passes,
            "frames": {
                "count": r.frames,
                "wall_ms": timings.frame_wall_ms,
                "gpu_ms": gpu_ms,
                "median_wall_ms": median(&timings.frame_wall_ms),
                "record_ms": timings.record_ms,
                "submit_ms": timings.submit_ms,
                "median_gpu_ms": gpu_ms.as_deref().map(median),
            },
            "resources": ledger.0,
            "total_bytes": ledger.total(),
            "pipelines_compiled": compiled,
            "shader_variants": r.plan.variants.iter().map(ShaderKey::name).collect::<Vec<_>>(),
            // Shader variants with their fixed-function state (blending, depth, stencil).
            "pipelines": r.graph.pipelines().iter().map(PipelineKey::name).collect::<Vec<_>>(),
            "textures_with_mips": r.plan.textures.iter().filter(|(_, n)| n.mips).map(|(n, _)| n.clone()).collect::<Vec<_>>(),
            "engine": {
                "frames": self.counters.frames,
                "pipelines_compiled": self.counters.pipelines_compiled,
                "textures_uploaded": self.counters.textures_uploaded,
                "pipeline_cache": self.pipeline_cache.as_ref().map(|(_, p)| p.display().to_string()),
            },
        })
    }
}

/// What a request draws, worked out from its scene once; every phase of `render_frames`
/// reads it.
struct Request<'a> {
    p: &'a Prepared,
    /// The scene as drawn: `p.scene`, or supersampling's copy of it.
    scene: &'a Scene,
    plan: Plan,
    graph: Graph,
    antialiasing: Antialiasing,
    samples: u32,
    posts: &'static [crate::techniques::antialiasing::Post],
    /// Supersampling's sample positions (none otherwise).
    positions: Vec<[f32; 2]>,
    frames: u32,
    width: u32,
    height: u32,
}

impl<'a> Request<'a> {
    fn new(p: &'a Prepared, scene: &'a Scene, plan: Plan, frames: u32) -> Request<'a> {
        let antialiasing = scene.output.antialiasing;
        let samples = crate::techniques::antialiasing::msaa_samples(&antialiasing);
        let positions = match antialiasing {
            Antialiasing::Ssaa { factor, grid } => crate::techniques::antialiasing::sample_positions(factor, grid),
            _ => Vec::new(),
        };
        Request {
            p,
            scene,
            plan,
            graph: Graph::of(p, scene, samples),
            antialiasing,
            samples,
            posts: crate::techniques::antialiasing::post_passes(&antialiasing),
            positions,
            frames: frames.clamp(1, MAX_FRAMES),
            width: scene.output.width,
            height: scene.output.height,
        }
    }
}

/// The cache keys of the textures, rip-maps, summed-area tables and samplers a request draws
/// with (the engine's caches own them), and the passes that built those made for it.
#[derive(Default)]
struct TextureKeys {
    textures: BTreeMap<String, String>,
    ripmaps: BTreeMap<String, String>,
    sats: BTreeMap<String, String>,
    samplers: BTreeMap<String, String>,
    /// Mip chains made for this request, and the `mipgen` passes of those made on the GPU.
    mip_made: Vec<serde_json::Value>,
    mip_passes: Vec<serde_json::Value>,
    /// The `summed_area` (GPU) and `ripmap` (CPU) builds of the tables and atlases made for
    /// this request: once per texture, then cached, so never in a frame's time.
    table_passes: Vec<serde_json::Value>,
    /// The static environment cube's key in the texture cache, and whether it was cached.
    environment_cube: Option<(String, bool)>,
}

/// A request's meshes, instances and uniforms on the GPU.
struct Geometry {
    vertex_buffer: Option<wgpu::Buffer>,
    index_buffer: Option<wgpu::Buffer>,
    /// The bake's attributes beside the vertices, when a batch reads them.
    bake_buffer: Option<wgpu::Buffer>,
    /// Per batch: its index range, base vertex and instance range.
    draws: Vec<(std::ops::Range<u32>, i32, std::ops::Range<u32>)>,
    frame_buffer: wgpu::Buffer,
    material_buffer: wgpu::Buffer,
    instance_buffer: wgpu::Buffer,
    /// Bytes between two batches' material uniforms (the dynamic-offset alignment).
    material_stride: u64,
}

/// The bind groups of a request's draws.
/// The last of a dynamic environment cube's six passes: its mip chain follows it.
const ENVIRONMENT_LAST_FACE: &str = "environment -z";

struct BindGroups {
    /// Group 0 with the camera: one per supersampling sample, else one.
    camera: Vec<wgpu::BindGroup>,
    reflected: Option<wgpu::BindGroup>,
    faces: Vec<wgpu::BindGroup>,
    capture: Option<wgpu::BindGroup>,
    /// Group 1 per (texture, sampler) pair in use.
    textures: BTreeMap<(String, String), wgpu::BindGroup>,
    /// Group 1 per material with combiner stages.
    stages: BTreeMap<String, wgpu::BindGroup>,
    mirror: Option<wgpu::BindGroup>,
    impostor: Option<wgpu::BindGroup>,
    environment: Option<wgpu::BindGroup>,
    /// A dynamic cube's mip chain, made after its last face's pass.
    environment_mips: Option<crate::techniques::multipass::cube_mips::DynamicCubeChain>,
}

impl BindGroups {
    /// Group 0 of a draw seen from `view`, in the main pass's `sample`th render.
    fn view(&self, view: View, sample: usize) -> &wgpu::BindGroup {
        match view {
            View::Camera => &self.camera[sample.min(self.camera.len() - 1)],
            View::Reflected => self.reflected.as_ref().expect("made when a mirror needs it"),
            View::Face(i) => &self.faces[i as usize],
            View::Capture => self.capture.as_ref().expect("made for the impostor"),
        }
    }

    /// Group 1 of a draw of batch `b` (material `m`) with `key`'s shader, where it reads one.
    fn material(&self, key: &ShaderKey, b: &footprint_cpu::prepare::Batch, m: &Material) -> Option<&wgpu::BindGroup> {
        if key.stages {
            Some(&self.stages[&b.material])
        } else if b.billboard {
            Some(self.impostor.as_ref().expect("made for the impostor"))
        } else if key.mirror {
            Some(self.mirror.as_ref().expect("made for the mirror"))
        } else if key.environment {
            Some(self.environment.as_ref().expect("made for the shiny material"))
        } else {
            m.base_color_texture.as_ref().filter(|_| key.textured).map(|tu| &self.textures[&(tu.texture.clone(), tu.sampler.clone())])
        }
    }
}

/// A query set of timestamps with the buffers that bring them back.
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    count: u32,
}

impl Engine {
    /// `count` timestamps, in the ledger as `{prefix}timestamps` with its two buffers: the
    /// query set and the buffers of an earlier request with as many, or made now. (Every
    /// query a frame resolves is written by its passes first; wgpu resets each before its pass
    /// writes it.)
    fn timestamps(&mut self, prefix: &str, count: u32, ledger: &mut Ledger) -> Timestamps {
        let bytes = 8 * count as u64;
        let (set, resolve, readback) =
            (format!("{prefix}timestamps"), format!("{prefix}timestamp resolve"), format!("{prefix}timestamp readback"));
        // A few counts only: a request's count follows its frames and passes.
        if self.query_sets.len() >= 8 {
            self.query_sets.clear();
        }
        let key = (set.clone(), count);
        let set_reused = self.query_sets.contains_key(&key);
        let device = &self.gpu.device;
        let query_set = self
            .query_sets
            .entry(key)
            .or_insert_with(|| {
                device.create_query_set(&wgpu::QuerySetDescriptor { label: Some(&set), ty: wgpu::QueryType::Timestamp, count })
            })
            .clone();
        ledger.add(json!({"kind": "query_set", "label": set, "bytes": 0}), set_reused);
        let (resolve_buffer, reused) =
            self.buffers.blank(&self.gpu, &resolve, bytes, wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC);
        ledger.add(buffer_record(&resolve, bytes), reused);
        let (readback_buffer, reused) =
            self.buffers.blank(&self.gpu, &readback, bytes, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
        ledger.add(buffer_record(&readback, bytes), reused);
        Timestamps { set: query_set, resolve: resolve_buffer, readback: readback_buffer, count }
    }
}

impl Timestamps {
    /// Copies the timestamps into the readback buffer (after the passes that write them).
    fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.set, 0..self.count, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 8 * self.count as u64);
    }

    /// Each (start, end) pair's milliseconds, in query order.
    fn read_ms(&self, gpu: &Gpu, mapping: Mapping) -> Result<Vec<f64>, Failure> {
        let bytes = read_mapping(gpu, &self.readback, mapping, <[u8]>::to_vec)?;
        let t: &[u64] = bytemuck::cast_slice(&bytes);
        let period = gpu.queue.get_timestamp_period() as f64;
        Ok(t.chunks_exact(2).map(|p| p[1].saturating_sub(p[0]) as f64 * period / 1e6).collect())
    }
}

/// A main-pass render's colour attachment, resolve target and depth attachment.
type Attachment<'v> = (&'v wgpu::TextureView, Option<&'v wgpu::TextureView>, &'v wgpu::TextureView);

/// The views of the targets the passes draw into.
struct Views {
    target: wgpu::TextureView,
    depth: Option<wgpu::TextureView>,
    /// Per graph target beyond the colour and depth targets, a view per array layer.
    extra: Vec<Vec<wgpu::TextureView>>,
}

impl Views {
    /// Graph target `t`'s view of `layer`.
    fn of(&self, t: usize, layer: u32) -> &wgpu::TextureView {
        match t {
            0 => &self.target,
            1 => self.depth.as_ref().expect("a depth target"),
            _ => &self.extra[t][layer as usize],
        }
    }
}

/// The main pass's renders: one, or one per sample for supersampling, into the antialiasing
/// targets where the method has them.
fn main_attachments<'v>(
    antialiasing: &Antialiasing,
    views: &'v Views,
    aa_targets: Option<&'v crate::techniques::antialiasing::Targets>,
) -> Vec<Attachment<'v>> {
    let depth = || views.depth.as_ref().expect("a depth target");
    match (antialiasing, aa_targets) {
        (Antialiasing::Msaa { .. }, Some(t)) => {
            let (colour, depth) = t.msaa.as_ref().expect("msaa targets");
            vec![(colour, Some(&views.target), depth)]
        }
        (Antialiasing::Ssaa { .. }, Some(t)) => t.layers.iter().map(|l| (l, None, depth())).collect(),
        (Antialiasing::Fxaa {} | Antialiasing::Mlaa {} | Antialiasing::Smaa { .. }, Some(t)) => {
            vec![(t.input.as_ref().expect("aa input"), None, depth())]
        }
        _ => vec![(&views.target, None, depth())],
    }
}

/// What every frame's encoding reads, made once per request.
struct FrameResources<'a> {
    geometry: &'a Geometry,
    groups: &'a BindGroups,
    group2: Option<&'a crate::techniques::projection::Frame>,
    views: &'a Views,
    mains: Vec<Attachment<'a>>,
    aa_targets: Option<&'a crate::techniques::antialiasing::Targets>,
    queries: Option<&'a Timestamps>,
    shadow_queries: Option<&'a Timestamps>,
    /// Timed passes a frame, and the first frame timed (the last frames are).
    timed_passes: u32,
    first_timed: u32,
    /// The device's uniform-offset alignment (the depth passes' dynamic offsets).
    align: u64,
}

/// A request's frames as drawn: their times, and the readback buffers' mappings (done by the
/// last frame's wait).
struct Drawn {
    frame_wall_ms: Vec<f64>,
    record_ms: Vec<f64>,
    submit_ms: Vec<f64>,
    image: Mapping,
    queries: Option<Mapping>,
    shadow: Option<Mapping>,
}

/// What a request measured: each frame's wall time and, with timestamps, each timed frame's
/// passes and each frame's shadow depth passes.
struct Timings {
    frame_wall_ms: Vec<f64>,
    /// Each frame's wall time split: recording its commands, then in `queue.submit` (its
    /// submissions'; lavapipe runs a submission on the calling thread), the rest waiting for
    /// the GPU.
    record_ms: Vec<f64>,
    submit_ms: Vec<f64>,
    pass_ms: Option<Vec<Vec<f64>>>,
    shadow_ms: Option<Vec<f64>>,
}

/// The records of the frame's own passes: the shadow depth passes, the graph's, then the
/// post-process passes.
fn pass_records(r: &Request, group2: Option<&crate::techniques::projection::Frame>, timings: &Timings) -> Vec<serde_json::Value> {
    let (graph, antialiasing, npasses) = (&r.graph, r.antialiasing, r.graph.passes.len());
    let last_pass_ms = |i: usize| timings.pass_ms.as_ref().and_then(|f| f.last()).map(|p| p[i]);
    let shadow_ms = &timings.shadow_ms;
    let mut passes = Vec::new();
    if let Some(g2) = group2.filter(|g| g.has_depth_passes()) {
        let mut record = g2.pass_record(shadow_ms.as_ref().and_then(|g| g.last().copied()));
        // Over all the request's frames, as `frames.median_gpu_ms` is for the main pass.
        record["median_gpu_ms"] = json!(shadow_ms.as_deref().map(median));
        passes.push(record);
    }
    for (pi, gp) in graph.passes.iter().enumerate() {
        let instances: u32 = gp.draws.iter().map(|d| d.instances.len() as u32).sum();
        let triangles: usize = gp.draws.iter().map(|d| r.p.batches[d.batch].mesh.triangle_count() * d.instances.len()).sum();
        let mut record = json!({
            "name": gp.name, "kind": "render",
            // The last frame's time: the first of a cold process includes lazy driver work.
            "gpu_time_ms": last_pass_ms(pi),
            "draws": gp.draws.len(), "instances": instances, "triangles": triangles,
            "targets": [graph.targets[gp.colour].name, graph.targets[gp.depth].name],
        });
        if !gp.reads.is_empty() {
            record["reads"] = json!(gp.reads.iter().map(|&t| graph.targets[t].name).collect::<Vec<_>>());
        }
        let loads: Vec<&str> = [(gp.load_colour, gp.colour), (gp.load_depth, gp.depth)]
            .iter()
            .filter(|(l, _)| *l)
            .map(|&(_, t)| graph.targets[t].name)
            .collect();
        if !loads.is_empty() {
            record["loads"] = json!(loads);
        }
        if gp.name == "main" {
            match antialiasing {
                Antialiasing::None {} => {}
                Antialiasing::Msaa { samples } => {
                    record["targets"] = json!(["msaa colour target", "msaa depth target"]);
                    record["samples"] = json!(samples);
                    record["resolve_target"] = json!("colour target");
                }
                Antialiasing::Ssaa { .. } => {
                    record["targets"] = json!(["sample layers", "depth target"]);
                    // One render per sample position; gpu_time_ms covers them all.
                    record["renders"] = json!(r.positions.len());
                    record["sample_positions"] = json!(r.positions);
                }
                Antialiasing::Fxaa {} | Antialiasing::Mlaa {} | Antialiasing::Smaa { .. } => {
                    record["targets"] = json!(["aa input", "depth target"])
                }
            }
        }
        passes.push(record);
    }
    for (i, pass) in r.posts.iter().enumerate() {
        let (reads, target) = pass.io();
        passes.push(
            json!({"name": pass.name(), "kind": "render", "gpu_time_ms": last_pass_ms(npasses + i), "reads": reads, "target": target}),
        );
    }
    passes
}

/// The material of an impostor's billboard: its texture as it is.
fn billboard_material() -> Material {
    serde_json::from_value(json!({"shading": "unlit"})).expect("a valid material")
}
