// The compute pass of the tracers: one invocation per ray of `rays_in`,
// its result and (with flag 4) the gradient at its hit in `rays_out`.
//
// With `params.rounds` 0 a ray is traced to its end in one dispatch. Else
// it runs at most that many rounds (`trace_round`) per dispatch, and a ray
// not ended then keeps its state (`ray`) in `states` for the next dispatch
// of the same pass, which goes on from it: a driver that caps the loop
// iterations of a shader (llvmpipe) then never meets its cap, and the
// results are those of one dispatch bit for bit (the same code on the same
// state). The host zeroes `states` before the first dispatch and
// dispatches until `counters.finished` counts every ray.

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
// Kept ray states, STATE_WORDS vec4 a ray (`save_ray`; used only where
// `params.rounds` is not 0), and the counters.
@group(0) @binding(5) var<storage, read_write> states: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read_write> counters: Counters;
// With flag 8, the cone pre-pass's start of each ray and its share of the
// cone's evaluations (`cone.wgsl`); else unused.
@group(0) @binding(8) var<storage, read_write> starts: array<vec2<u32>>;

struct Counters {
    // Rays ended (where `params.rounds` is not 0).
    finished: atomic<u32>,
    // Not 0 where an invocation group met the driver's loop cap (`check_cap`).
    capped: atomic<u32>,
}

const STATE_WORDS: u32 = 8u;
// The last word of a kept state: 0 a ray not started, else RUNNING or ENDED.
const RUNNING: u32 = 1u;
const ENDED: u32 = 2u;

fn bits(x: f32) -> u32 {
    return bitcast<u32>(x);
}

fn unbits(x: u32) -> f32 {
    return bitcast<f32>(x);
}

// `ray` into the state of ray `i`: every field, the booleans as bits.
fn save_ray(i: u32) {
    let k = STATE_WORDS * i;
    let r = ray;
    let flags = select(0u, 1u, r.plain) | select(0u, 2u, r.first)
        | select(0u, 4u, r.bracketing) | select(0u, 8u, r.has_kept)
        | select(0u, 16u, r.certified);
    states[k] = vec4<u32>(bitcast<vec3<u32>>(r.origin), bits(r.t_min));
    states[k + 1u] = vec4<u32>(bitcast<vec3<u32>>(r.dir), bits(r.t_max));
    states[k + 2u] = vec4<u32>(bits(r.t), bits(r.sign), bits(r.t_acc), bits(r.r_acc));
    states[k + 3u] = vec4<u32>(bits(r.r_prev), bits(r.d_prev), bits(r.step), bits(r.omega));
    // Word 16 is unused.
    states[k + 4u] = vec4<u32>(0u, bits(r.bracket_hi), bits(r.kept_t), bits(r.kept_r));
    states[k + 5u] = vec4<u32>(bits(r.best_t), bits(r.best_err), bits(r.segment), bits(r.verify));
    states[k + 6u] = vec4<u32>(bits(r.t_hit), r.iterations, r.evals, r.refine_evals);
    states[k + 7u] = vec4<u32>(r.bound_evals, r.outcome, flags, RUNNING);
}

// The state of ray `i` into `ray`.
fn load_ray(i: u32) {
    let k = STATE_WORDS * i;
    let w0 = states[k];
    let w1 = states[k + 1u];
    let w2 = states[k + 2u];
    let w3 = states[k + 3u];
    let w4 = states[k + 4u];
    let w5 = states[k + 5u];
    let w6 = states[k + 6u];
    let w7 = states[k + 7u];
    ray.origin = bitcast<vec3<f32>>(w0.xyz);
    ray.t_min = unbits(w0.w);
    ray.dir = bitcast<vec3<f32>>(w1.xyz);
    ray.t_max = unbits(w1.w);
    ray.t = unbits(w2.x);
    ray.sign = unbits(w2.y);
    ray.t_acc = unbits(w2.z);
    ray.r_acc = unbits(w2.w);
    ray.r_prev = unbits(w3.x);
    ray.d_prev = unbits(w3.y);
    ray.step = unbits(w3.z);
    ray.omega = unbits(w3.w);
    ray.bracket_hi = unbits(w4.y);
    ray.kept_t = unbits(w4.z);
    ray.kept_r = unbits(w4.w);
    ray.best_t = unbits(w5.x);
    ray.best_err = unbits(w5.y);
    ray.segment = unbits(w5.z);
    ray.verify = unbits(w5.w);
    ray.t_hit = unbits(w6.x);
    ray.iterations = w6.y;
    ray.evals = w6.z;
    ray.refine_evals = w6.w;
    ray.bound_evals = w7.x;
    ray.outcome = w7.y;
    ray.plain = (w7.z & 1u) != 0u;
    ray.first = (w7.z & 2u) != 0u;
    ray.bracketing = (w7.z & 4u) != 0u;
    ray.has_kept = (w7.z & 8u) != 0u;
    ray.certified = (w7.z & 16u) != 0u;
}

// With `params.canary` 2, a loop that should run twice: on a driver that
// ends every loop once an invocation group's loops have run a number of
// iterations in all (llvmpipe), it runs once when the group has met that
// cap, so some loop of it may have been cut short. Then `capped` is set,
// and the host runs the trace again in shorter dispatches.
fn check_cap() {
    var c = 0u;
    loop {
        c += 1u;
        if (c >= params.canary) {
            break;
        }
    }
    if (c < params.canary) {
        atomicOr(&counters.capped, 1u);
    }
}

@compute @workgroup_size(64)
fn trace_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * params.row_stride;
    if (i >= params.count) {
        return;
    }
    let kept = params.rounds != 0u;
    var state = 0u;
    if (kept) {
        state = states[STATE_WORDS * i + 7u].w;
        if (state == ENDED) {
            return;
        }
    }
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
    var traced = true;
    if (state == RUNNING) {
        load_ray(i);
    } else {
        let input = rays_in[i];
        var t0 = input.origin_t0.w;
        let t1 = input.dir_t1.w;
        if ((params.flags & 8u) != 0u) {
            // The cone's start: the CPU clips the ray from it, which moves
            // only the near end (the largest of the slabs' and the start).
            t0 = max(t0, bitcast<f32>(starts[i].x));
        }
        traced = t0 <= t1;
        if (traced) {
            start_ray(input.origin_t0.xyz, input.dir_t1.xyz, t0, t1);
        }
    }
    if (traced) {
        // `trace_round`: `sphere_round` (trace.wgsl), `segment_round`
        // (segment.wgsl) or `march_round` (march_bisect.wgsl).
        var rounds = 0u;
        loop {
            if (trace_round()) {
                break;
            }
            rounds += 1u;
            if (kept && rounds >= params.rounds) {
                save_ray(i);
                check_cap();
                return;
            }
        }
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
    if ((params.flags & 8u) != 0u) {
        out.evals += starts[i].y;
    }
    rays_out[i] = out;
    if (kept) {
        states[STATE_WORDS * i + 7u].w = ENDED;
        atomicAdd(&counters.finished, 1u);
    }
    check_cap();
}
