// `march-bisect` on the GPU: fixed steps until the sign changes, then the
// crossing bisected (a heuristic: features thinner than the step can be
// jumped). `march_round` runs the rules of `sdfray-trace`'s
// `march_bisect` and `run_packet_march` (march.rs) one ray at a time, in
// the same rounds: a ray taking fixed steps evaluates up to MARCH_AHEAD
// samples at once, passes the positive ones before the far end, hands the
// first other one to the state machine and counts those after it as
// evaluations spent for nothing, so that its counts are the CPU's. A
// crossing is a hit where the field is continuous: always when the shape
// has a finite global Lipschitz bound, else where `march_continuous` (a
// local bound over the bracket, `sdf_segment`) proves it. Put after
// `trace.wgsl`, whose helpers it uses, and a `march_continuous`.

const MARCH_AHEAD: u32 = 8u;

// The `k`-th fixed-step sample (the 0-th at the start), from the start
// rather than by adding steps, as on the CPU.
fn march_at(k: u32, h: f32) -> f32 {
    return min(ray.t_min + f32(k) * h, ray.t_max);
}

// Past the first sample (which fixed the sign and the step) and not bisecting.
fn marching() -> bool {
    return ray.sign != 0.0 && !ray.first && !ray.bracketing && ray.step > 0.0;
}

fn march_bracket_done() -> bool {
    let a = ray.t_acc;
    let b = ray.bracket_hi;
    // `step` counts the bracket's samples once the march has ended.
    ray.step += 1.0;
    let mid = 0.5 * (a + b);
    if (b - a <= tolerance(b) || mid <= a || mid >= b) {
        land_refined(mid, a, b);
        return true;
    }
    if (ray.step > BRACKET_SAMPLES) {
        finish(EXHAUSTED, sdf_inf());
        return true;
    }
    return false;
}

// Reports the crossing `t` of `[a, b]` (the CPU's `land`): a hit where
// the field is continuous over the bracket, else invalid. The bracket
// refiners (`settle`) report through it too.
fn land_refined(t: f32, a: f32, b: f32) {
    if (a < b && !march_continuous(a, b)) {
        finish(INVALID, sdf_inf());
    } else {
        hit(t);
    }
}

fn march_bracket_next() -> bool {
    if (march_bracket_done()) {
        return true;
    }
    ray.t = 0.5 * (ray.t_acc + ray.bracket_hi);
    return false;
}

fn march_bisect(f: f32) -> bool {
    ray.iterations += 1u;
    let t = ray.t;
    if (ray.bracketing) {
        ray.refine_evals += 1u;
        if (f > 0.0) {
            ray.t_acc = t;
            ray.r_acc = f;
        } else {
            ray.bracket_hi = t;
        }
        return march_bracket_next();
    }
    if (f <= 0.0) {
        if (ray.first) {
            hit(t);
            return true;
        }
        if (bracket_refiner()) {
            pend_bracket(ray.t_acc, ray.r_acc, t, f);
            return true;
        }
        ray.bracket_hi = t;
        ray.bracketing = true;
        ray.step = 0.0;
        return march_bracket_next();
    }
    ray.first = false;
    ray.t_acc = t;
    ray.r_acc = f;
    if (t >= ray.t_max) {
        finish(MISS, sdf_inf());
        return true;
    }
    if (ray.step == 0.0) {
        if (params.march_step > 0.0) {
            ray.step = params.march_step;
        } else {
            let steps = max(max(params.max_steps, 2u) - 2u, 1u);
            ray.step = max((ray.t_max - ray.t_min) / f32(steps), 1e-6);
        }
    }
    if (ray.iterations >= params.max_steps) {
        exhausted();
        return true;
    }
    ray.t = march_at(ray.iterations, ray.step);
    return false;
}

// One round of a marched ray (see `trace_any` in trace.wgsl): up to
// MARCH_AHEAD samples. Every ray ends within max_steps + BRACKET_SAMPLES +
// 1 samples and MARCH_AHEAD - 1 wasted ones; the guard only keeps a bad
// driver from spinning forever.
fn march_round() -> bool {
    var ts: array<f32, MARCH_AHEAD>;
    var vs: array<f32, MARCH_AHEAD>;
    // This round's samples: up to MARCH_AHEAD fixed steps ahead, or one.
    let ahead = select(1u, MARCH_AHEAD, marching());
    var t = ray.t;
    var k = ray.iterations;
    var c = 0u;
    loop {
        ts[c] = t;
        vs[c] = sdf_field(ray.origin + ray.dir * t);
        c += 1u;
        if (c >= ahead || t >= ray.t_max) {
            break;
        }
        k += 1u;
        t = march_at(k, ray.step);
    }
    // The positive samples before the far end, within the step cap:
    // each is accepted and followed by one fixed step.
    var j = 0u;
    if (marching()) {
        let cap = max(params.max_steps, 1u) - 1u;
        let limit = min(max(cap, ray.iterations) - ray.iterations, c);
        while (j < limit && vs[j] * ray.sign > 0.0 && ts[j] < ray.t_max) {
            j += 1u;
        }
        if (j > 0u) {
            ray.iterations += j;
            ray.evals += j;
            ray.t_acc = ts[j - 1u];
            ray.r_acc = vs[j - 1u] * ray.sign;
            ray.t = march_at(ray.iterations, ray.step);
        }
    }
    if (j < c) {
        var done = true;
        if (intake(vs[j])) {
            done = march_bisect(sample_f);
        }
        ray.evals += c - j - 1u;
        if (done) {
            return true;
        }
    }
    if (ray.evals > params.max_steps + 256u + MARCH_AHEAD) {
        finish(EXHAUSTED, sdf_inf());
        return true;
    }
    return false;
}

fn trace_round() -> bool {
    if (march_round()) {
        settle();
        return true;
    }
    return false;
}
