// The compute pass of the tracers: one invocation per ray of `rays_in`,
// its result and (with flag 4) the gradient at its hit in `rays_out`.

// One ray: origin and the start of its range, direction and the end. A
// start above the end (the host writes +∞) marks a ray that misses the
// shape's bounds: a miss after no work.
struct RayIn {
    origin_t0: vec4<f32>,
    dir_t1: vec4<f32>,
}

// What a ray reports, as `sdfray_trace::RayResult`, and the field's
// gradient at a hit.
struct RayOut {
    t: f32,
    iterations: u32,
    evals: u32,
    refine_evals: u32,
    outcome: u32,
    certified: u32,
    bound_evals: u32,
    pad1: u32,
    gradient: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rays_in: array<RayIn>;
@group(0) @binding(2) var<storage, read_write> rays_out: array<RayOut>;

@compute @workgroup_size(64)
fn trace_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * params.row_stride;
    if (i >= params.count) {
        return;
    }
    let input = rays_in[i];
    var out: RayOut;
    out.t = sdf_inf();
    out.iterations = 0u;
    out.evals = 0u;
    out.refine_evals = 0u;
    out.outcome = MISS;
    out.certified = 1u;
    out.bound_evals = 0u;
    out.pad1 = 0u;
    out.gradient = vec4<f32>(0.0);
    let t0 = input.origin_t0.w;
    let t1 = input.dir_t1.w;
    if (t0 <= t1) {
        // `trace_ray` (trace.wgsl) or `trace_segment_ray` (segment.wgsl).
        trace_any(input.origin_t0.xyz, input.dir_t1.xyz, t0, t1);
        out.t = ray.t_hit;
        out.iterations = ray.iterations;
        out.evals = ray.evals;
        out.refine_evals = ray.refine_evals;
        out.bound_evals = ray.bound_evals;
        out.outcome = ray.outcome;
        out.certified = select(0u, 1u, ray.certified);
        if (ray.outcome == HIT && (params.flags & 4u) != 0u) {
            out.gradient = sdf_gradient(ray.origin + ray.dir * ray.t_hit);
        }
    }
    rays_out[i] = out;
}
