// The sphere-tracing family on the GPU: `sphere_round` runs the per-ray state
// machine of `sdfray-trace` (march.rs) step for step:
// `sphere` and `sphere-planar` (Hart 1996, erratum E1), `relaxed` (Keinert et
// al. 2014), `accelerated` (Bálint & Valasek 2018), `auto-relaxed` (the same
// rule), crossings refined by bisection. The field (`sdf_field`,
// `sdf_gradient`) and the helpers (`sdf_is_nan`, ...) are lowered from the
// tape and put in front of this file; `params` (a `Params`) is declared by
// the file that uses this one: a uniform of the compute pass
// (`trace_main.wgsl`), a private variable set from constants in exported
// shaders (`shader.rs`).

struct Params {
    // Rays of this dispatch, and invocations per dispatch row (2-D dispatches).
    count: u32,
    row_stride: u32,
    // 0 sphere, 1 sphere-planar, 2 relaxed, 3 accelerated, 4 auto-relaxed,
    // 5 segment (`segment.wgsl`), 6 march-bisect (`march_bisect.wgsl`).
    method: u32,
    max_steps: u32,
    // 1: keep ω after a failed test (relaxed); 2: force_hit; 4: gradients at hits;
    // 8: rays start where the cone pre-pass says (`trace_main.wgsl`).
    flags: u32,
    eps: f32,
    eps_rel: f32,
    lipschitz: f32,
    inv_lipschitz: f32,
    omega: f32,
    beta_accelerated: f32,
    beta_auto: f32,
    // Segment tracing (`segment.wgsl`): growth κ, minimum step, and the
    // shape's global Lipschitz bound (+∞ when it has none).
    kappa: f32,
    min_step: f32,
    global_lipschitz: f32,
    // `march-bisect` (`march_bisect.wgsl`): the fixed step, 0 for the
    // ray's range over the step cap.
    march_step: f32,
    // The compute pass only (`trace_main.wgsl`): rounds a ray runs in one
    // dispatch before its state is kept for the next (0: no limit).
    rounds: u32,
    // 2 where the driver has a loop cap to check for (`check_cap`), else 0.
    canary: u32,
    // The refiner (`refine.wgsl`): 0 none, 1 bisection, 2 illinois, 3 itp,
    // 4 newton, 5 fixed-point.
    refine: u32,
    pad1: u32,
}

const HIT: u32 = 0u;
const MISS: u32 = 1u;
const EXHAUSTED: u32 = 2u;
const INVALID: u32 = 3u;

const SPHERE: u32 = 0u;
const SPHERE_PLANAR: u32 = 1u;
const RELAXED: u32 = 2u;
const ACCELERATED: u32 = 3u;
const AUTO_RELAXED: u32 = 4u;

// Samples a bracket refinement may take beyond the step cap.
const BRACKET_SAMPLES: f32 = 96.0;
// BETA_UP, BETA_TOP, BETA_DOWN and ACCELERATED_MAX_FACTOR come from
// sdfray_trace, written in front of this file (`tracer::constants`).

// The state of `sdfray_trace`'s `Ray`, with the NaN markers (`bracket_hi`,
// `kept_t`) as flags.
struct Ray {
    origin: vec3<f32>,
    dir: vec3<f32>,
    t_min: f32,
    t_max: f32,
    t: f32,
    sign: f32,
    t_acc: f32,
    r_acc: f32,
    r_prev: f32,
    d_prev: f32,
    step: f32,
    plain: bool,
    first: bool,
    omega: f32,
    bracketing: bool,
    bracket_hi: f32,
    has_kept: bool,
    kept_t: f32,
    kept_r: f32,
    best_t: f32,
    best_err: f32,
    // Segment tracing: the segment's length and the local bound that
    // certifies the pending step or the bracket (0 when none).
    segment: f32,
    verify: f32,
    // The result.
    t_hit: f32,
    iterations: u32,
    evals: u32,
    refine_evals: u32,
    bound_evals: u32,
    outcome: u32,
    certified: bool,
}

var<private> ray: Ray;

fn eps_at(t: f32) -> f32 {
    return params.eps + params.eps_rel * t;
}

fn finish(outcome: u32, t: f32) {
    ray.outcome = outcome;
    ray.t_hit = select(sdf_inf(), t, outcome == HIT);
}

// A hit at `t` as it is (the CPU's `finish` and `land`); `refined_hit`
// (`refine.wgsl`) is the CPU's `hit`, which runs the refiner first.
fn hit(t: f32) {
    finish(HIT, t);
}

// Counts the sample `v` and returns `sign·v` (the first sample fixes the
// sign); a NaN ends the ray as invalid (the caller sees `false`).
var<private> sample_f: f32;
fn intake(v: f32) -> bool {
    ray.evals += 1u;
    if (ray.sign == 0.0) {
        ray.sign = select(1.0, -1.0, v < 0.0);
    }
    let f = v * ray.sign;
    if (sdf_is_nan(f)) {
        finish(INVALID, sdf_inf());
        return false;
    }
    sample_f = f;
    return true;
}

fn tolerance(t: f32) -> f32 {
    return max(eps_at(t) * 0.1, abs(t) * 4.0 * FLT_EPSILON);
}

fn bracket_done() -> bool {
    let a = ray.t_acc;
    let b = ray.bracket_hi;
    ray.step += 1.0;
    let mid = 0.5 * (a + b);
    if (b - a <= tolerance(b) || mid <= a || mid >= b) {
        hit(mid);
        return true;
    }
    if (ray.step > BRACKET_SAMPLES) {
        finish(EXHAUSTED, sdf_inf());
        return true;
    }
    return false;
}

fn bracket_next() -> bool {
    if (bracket_done()) {
        return true;
    }
    ray.t = 0.5 * (ray.t_acc + ray.bracket_hi);
    return false;
}

// A sign change between (a, F(a) > 0) and (b, F(b) ≤ 0): bisect it, or
// hand it to the bracket refiner (`refine.wgsl`).
fn crossing(a: f32, fa: f32, b: f32, fb: f32) -> bool {
    if (bracket_refiner()) {
        pend_bracket(a, fa, b, fb);
        return true;
    }
    ray.t_acc = a;
    ray.r_acc = fa;
    ray.bracket_hi = b;
    ray.bracketing = true;
    ray.step = 0.0;
    return bracket_next();
}

fn bisect(f: f32) -> bool {
    ray.refine_evals += 1u;
    if (f > 0.0) {
        ray.t_acc = ray.t;
        ray.r_acc = f;
    } else {
        ray.bracket_hi = ray.t;
    }
    return bracket_next();
}

fn exhausted() {
    if ((params.flags & 2u) != 0u && ray.best_err < sdf_inf()) {
        refined_hit(ray.best_t);
    } else {
        finish(EXHAUSTED, sdf_inf());
    }
}

fn go(t: f32) -> bool {
    if (t >= ray.t_max) {
        finish(MISS, sdf_inf());
        return true;
    }
    if (ray.iterations >= params.max_steps) {
        exhausted();
        return true;
    }
    ray.t = t;
    return false;
}

fn propose(step: f32) -> bool {
    if (ray.t_acc >= ray.t_max || ray.t_acc + ray.r_acc >= ray.t_max) {
        finish(MISS, sdf_inf());
        return true;
    }
    if (ray.iterations >= params.max_steps) {
        exhausted();
        return true;
    }
    // `f32::min`: the other value where one is NaN.
    let room = ray.t_max - ray.t_acc;
    ray.step = select(min(step, room), room, sdf_is_nan(step));
    ray.t = ray.t_acc + ray.step;
    return false;
}

fn sphere(f: f32) -> bool {
    let r = f * params.inv_lipschitz;
    let t = ray.t;
    if (r < 0.0 && !ray.first) {
        return crossing(ray.t_acc, ray.r_acc * params.lipschitz, t, f);
    }
    if (r < eps_at(t)) {
        var t_hit = t;
        if (params.method == SPHERE_PLANAR && !ray.first && ray.r_acc > r) {
            let s = clamp(r * ray.d_prev / (ray.r_acc - r), 0.0, 100.0 * ray.d_prev);
            t_hit += s;
        }
        refined_hit(t_hit);
        return true;
    }
    ray.first = false;
    ray.d_prev = r;
    ray.r_acc = r;
    ray.t_acc = t;
    return go(t + r);
}

// An accepted sample: 1 when it ends the ray, 0 when it ends the stepping
// but not the ray (a crossing being refined), -1 to go on.
fn accept(r: f32) -> i32 {
    let t = ray.t;
    if (r < 0.0 && !ray.first) {
        return select(0, 1, crossing(ray.t_acc, ray.r_acc * params.lipschitz, t, r * params.lipschitz));
    }
    if (!ray.first) {
        ray.d_prev = t - ray.t_acc;
        ray.r_prev = ray.r_acc;
    }
    ray.t_acc = t;
    ray.r_acc = r;
    let eps = eps_at(t);
    if ((params.flags & 2u) != 0u) {
        let err = abs(r) / max(eps, FLT_MIN_POSITIVE);
        if (err < ray.best_err) {
            ray.best_err = err;
            ray.best_t = t;
        }
    }
    if (r < eps) {
        refined_hit(t);
        return 1;
    }
    let kept_ahead = ray.has_kept && ray.kept_t > t;
    if (kept_ahead && t + r >= ray.kept_t - ray.kept_r) {
        let tk = ray.kept_t;
        let rk = ray.kept_r;
        ray.has_kept = false;
        ray.d_prev = tk - t;
        ray.r_prev = r;
        ray.t_acc = tk;
        ray.r_acc = rk;
        ray.t = tk;
        if (rk < eps_at(tk)) {
            refined_hit(tk);
            return 1;
        }
    } else if (!kept_ahead) {
        ray.has_kept = false;
    }
    return -1;
}

fn keep_failed(r: f32) {
    if (r > 0.0) {
        ray.kept_t = ray.t;
        ray.kept_r = r;
        ray.has_kept = true;
    }
}

fn relaxed(f: f32) -> bool {
    let r = f * params.inv_lipschitz;
    if (ray.first) {
        ray.omega = params.omega;
    }
    if (!ray.plain && ray.omega > 1.0 && (r < 0.0 || ray.r_acc + r < ray.step)) {
        var t: f32;
        if ((params.flags & 1u) != 0u) {
            t = ray.t_acc + ray.r_acc;
        } else {
            t = ray.t_acc + ray.step * (2.0 - ray.omega);
            ray.omega = 1.0;
        }
        ray.plain = true;
        return go(t);
    }
    let a = accept(r);
    if (a >= 0) {
        return a == 1;
    }
    ray.first = false;
    ray.plain = false;
    return propose(ray.omega * r);
}

// `auto-relaxed` takes the same rule, its β starting at `beta_auto`.
fn accelerated(f: f32, beta: f32) -> bool {
    let r = f * params.inv_lipschitz;
    if (ray.first) {
        ray.omega = beta;
    }
    if (!ray.plain && (r < 0.0 || ray.step > ray.r_acc + r)) {
        keep_failed(r);
        ray.omega = max(ray.omega * BETA_DOWN, 0.5 * beta);
        ray.plain = true;
        ray.step = ray.r_acc;
        return go(ray.t_acc + ray.r_acc);
    }
    if (!ray.plain && !ray.first) {
        ray.omega += (max(BETA_TOP, beta) - ray.omega) * BETA_UP;
    }
    let was_plain = ray.plain || ray.first;
    let a = accept(r);
    if (a >= 0) {
        return a == 1;
    }
    let first = ray.first;
    ray.first = false;
    let ri = ray.r_acc;
    let rp = ray.r_prev;
    let d = ray.d_prev;
    var step: f32;
    if (first || (was_plain && d == 0.0)) {
        step = ri;
    } else {
        let denom = max(d + rp - ri, 1e-12);
        step = min(ri + ray.omega * ri * (d - rp + ri) / denom, ACCELERATED_MAX_FACTOR * ri);
    }
    ray.plain = step <= ri;
    return propose(step);
}

fn step(f: f32) -> bool {
    ray.iterations += 1u;
    if (ray.bracketing) {
        return bisect(f);
    }
    switch params.method {
        case 2u: {
            return relaxed(f);
        }
        case 3u: {
            return accelerated(f, params.beta_accelerated);
        }
        case 4u: {
            return accelerated(f, params.beta_auto);
        }
        default: {
            return sphere(f);
        }
    }
}

// The state of a new ray `origin + t·dir`, `t` in `[t0, t1]`.
fn start_ray(origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32) {
    ray.origin = origin;
    ray.dir = dir;
    ray.t_min = t0;
    ray.t_max = t1;
    ray.t = t0;
    ray.sign = 0.0;
    ray.t_acc = t0;
    ray.r_acc = 0.0;
    ray.r_prev = 0.0;
    ray.d_prev = 0.0;
    ray.step = 0.0;
    ray.plain = true;
    ray.first = true;
    ray.omega = 1.0;
    ray.bracketing = false;
    ray.bracket_hi = 0.0;
    ray.has_kept = false;
    ray.kept_t = 0.0;
    ray.kept_r = 0.0;
    ray.best_t = t0;
    ray.best_err = sdf_inf();
    ray.t_hit = sdf_inf();
    ray.iterations = 0u;
    ray.evals = 0u;
    ray.refine_evals = 0u;
    ray.bound_evals = 0u;
    ray.outcome = MISS;
    ray.certified = true;
    ray.segment = t1 - t0;
    ray.verify = 0.0;
}

// One round of a sphere-traced ray: a sample at `ray.t` and the step it
// takes; whether the ray ended. Every ray ends within max_steps +
// BRACKET_SAMPLES + 1 samples; the guard only keeps a bad driver from
// spinning forever.
fn sphere_round() -> bool {
    let q = ray.origin + ray.dir * ray.t;
    if (!intake(sdf_field(q))) {
        return true;
    }
    if (step(sample_f)) {
        return true;
    }
    if (ray.evals > params.max_steps + 256u) {
        finish(EXHAUSTED, sdf_inf());
        return true;
    }
    return false;
}

// Traces the ray `origin + t·dir`, `t` in `[t0, t1]`, to its end; the
// result is in `ray` (`t_hit`, counts, `outcome`). `trace_round` is the
// tracer's round (`sphere_round`, `segment_round` in segment.wgsl,
// `march_round` in march_bisect.wgsl): everything a ray carries from one
// round to the next is in `ray`, so that the compute pass can also stop a
// ray after some rounds, keep `ray` in a buffer and go on in a later
// dispatch (`trace_main.wgsl`).
fn trace_any(origin: vec3<f32>, dir: vec3<f32>, t0: f32, t1: f32) {
    start_ray(origin, dir, t0, t1);
    loop {
        if (trace_round()) {
            break;
        }
    }
}
