// The per-fragment sources of texgen.wgsl (cylindrical, spherical, box, sphere_map,
// reflection_map, normal_map), in the shader only for the materials that use one.

fn fragment_source_inputs(out: ptr<function, VertexOut>, position: vec3<f32>, normal: vec3<f32>) {
    (*out).object_pos = position;
    (*out).object_normal = normal;
}

// The source's (s, t, r, q) at a fragment, before the texture matrix.
fn fragment_source(in: VertexOut, use_: TexGen) -> vec4<f32> {
    let code = use_.code.x;
    var g = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    let q = (use_.input * vec4<f32>(in.object_pos, 1.0)).xyz;
    switch code {
        case TEXGEN_CYLINDRICAL, TEXGEN_SPHERICAL: {
            // fract: atan2 / 2π is in (−½, ½]; the cylinder and sphere meshes' u is in [0, 1).
            let s = fract(atan2(q.x, q.z) / TAU);
            let t = select(0.5 - q.y, acos(clamp(q.y / length(q), -1.0, 1.0)) / PI, code == TEXGEN_SPHERICAL);
            g = vec4<f32>(s, t, 0.0, 1.0);
        }
        case TEXGEN_BOX: {
            // The cube mesh's faces: (right, up) seen from outside for the normal's major axis.
            let n = (use_.input_normal * vec4<f32>(in.object_normal, 0.0)).xyz;
            let a = abs(n);
            var right = vec3<f32>(sign(n.z), 0.0, 0.0);
            var up = vec3<f32>(0.0, 1.0, 0.0);
            if a.x >= a.y && a.x >= a.z {
                right = vec3<f32>(0.0, 0.0, -sign(n.x));
            } else if a.y >= a.z {
                right = vec3<f32>(1.0, 0.0, 0.0);
                up = vec3<f32>(0.0, 0.0, -sign(n.y));
            }
            g = vec4<f32>(dot(q, right) + 0.5, 0.5 - dot(q, up), 0.0, 1.0);
        }
        case TEXGEN_SPHERE_MAP: {
            let u = normalize((use_.view * vec4<f32>(in.world, 1.0)).xyz);
            let n = normalize((use_.view * vec4<f32>(in.normal, 0.0)).xyz);
            let r = u - 2.0 * dot(n, u) * n;
            let m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
            g = vec4<f32>(r.x / m + 0.5, 0.5 - r.y / m, 0.0, 1.0);
        }
        case TEXGEN_REFLECTION_MAP: {
            g = vec4<f32>(reflect(normalize(in.world - frame.eye.xyz), normalize(in.normal)), 1.0);
        }
        default: {
            g = vec4<f32>(normalize(in.normal), 1.0);
        }
    }
    return g;
}

// Combiner-stage slot i's texture coordinate (fs_stages), all per fragment: a per-vertex
// source is linear in the interpolated object point, UVs and world point, so evaluating it
// here from them equals interpolating it (stage pipelines with texgen, ShaderKey texgen 3,
// have these object-space varyings; `natural` reads the slot's UV set, the mesh's or the bake
// atlas's).
fn slot_coord(in: VertexOut, i: u32) -> vec2<f32> {
    let g = texgen[i];
    var c: vec4<f32>;
    if is_per_vertex(g.code.x) {
        c = per_vertex_source(g, in.object_pos, slot_uv_set(in.uv, i), vec4<f32>(in.world, 1.0));
    } else {
        c = g.matrix * fragment_source(in, g);
    }
    return c.xy / c.w;
}
