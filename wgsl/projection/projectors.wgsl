// Projective texturing: each projector's (s, t, r, q) per vertex, interpolated, divided per
// fragment, and its light added to the light model's. Uses shadow.wgsl's bindings.

fn projector_coord(i: u32, eye: vec4<f32>, model: mat4x4<f32>, position: vec3<f32>) -> vec4<f32> {
    let p = projection.projectors[i];
    if p.attenuation.w == 1.0 {
        return (p.matrix * model) * vec4<f32>(position, 1.0);
    }
    return p.matrix * eye;
}

// < 0 where the projector must not light: culled objects, and behind the clip plane (the
// distance is interpolated like a clip distance).
fn projector_clip(i: u32, world: vec4<f32>, mask: u32) -> f32 {
    let p = projection.projectors[i];
    let code = u32(p.color.w);
    if code == REVERSE_CULL && (mask & (1u << i)) != 0u {
        return -1.0;
    }
    if code == REVERSE_CLIP_PLANE {
        return dot(p.plane, world);
    }
    return 1.0;
}

fn projection_vertex(out: ptr<function, VertexOut>, world: vec4<f32>, model: mat4x4<f32>, position: vec3<f32>, instance: u32) {
    let eye = projection.view * world;
    let mask = culled[instance];
    (*out).proj0 = projector_coord(0u, eye, model, position);
    (*out).proj1 = projector_coord(1u, eye, model, position);
    (*out).proj2 = projector_coord(2u, eye, model, position);
    (*out).proj3 = projector_coord(3u, eye, model, position);
    (*out).proj_clip = vec4<f32>(projector_clip(0u, world, mask), projector_clip(1u, world, mask), projector_clip(2u, world, mask), projector_clip(3u, world, mask));
}

// The projectors' light at a fragment, added to the light model's.
fn add_projectors(in: VertexOut, lit_in: Lit) -> Lit {
    var lit = lit_in;
    let n = normalize(in.normal);
    let v = normalize(frame.eye.xyz - in.world);
    for (var i = 0u; i < projection.counts.x; i++) {
        let c = select(select(select(in.proj0, in.proj1, i == 1u), in.proj2, i == 2u), in.proj3, i == 3u);
        let p = projection.projectors[i];
        let code = u32(p.color.w);
        var factor = select(1.0, 0.0, in.proj_clip[i] < 0.0);
        if code == REVERSE_Q_TEST && c.w < 0.0 {
            factor = 0.0;
        }
        if code == REVERSE_ATTENUATION {
            factor *= smoothstep(0.0, p.position.w, c.w);
        }
        // The homogeneous division per fragment (textureProj); r/q is the projector depth.
        let stq = c.xyz / c.w;
        if factor == 0.0 || any(stq.xy < vec2<f32>(0.0)) || any(stq.xy > vec2<f32>(1.0)) {
            continue;
        }
        if p.shadow.x >= 0 {
            factor *= shadow_test(u32(p.shadow.x), stq, 0);
        }
        let to_light = p.position.xyz - in.world;
        let d = length(to_light);
        let l = to_light / d;
        let n_dot_l = dot(n, l);
        if n_dot_l <= 0.0 {
            continue;
        }
        let texel = textureSampleLevel(projector_textures, projector_sampler, stq.xy, i, 0.0);
        let radiance = p.color.rgb * texel.rgb * factor / dot(p.attenuation.xyz, vec3<f32>(1.0, d, d * d));
        lit.diffuse += material.diffuse.rgb * radiance * n_dot_l;
        lit.specular += material.specular.rgb * radiance * pow(max(dot(reflect(-l, n), v), 1e-9), material.specular.w);
    }
    return lit;
}
