// Segment tracing on the GPU (Galin et al. 2020): `segment_round` runs
// the per-ray rules of `sdfray-trace`'s `segment_round` and `segment_step`
// (march.rs) one ray at a time. Each step takes a local Lipschitz bound λ
// of the field along the segment ahead and the field's value range there
// from `sdf_segment` (the tape lowered over forward-mode intervals,
// `interval.wgsl`); a hit needs the value test `F < ε·L` with both the
// global and the local bound; a sign change is refined inside the bracket,
// its samples placed by a local bound so that the first root is found, and
// is a hit only where a finite bound proves the field continuous there; a
// NaN sample ends the ray as invalid; a step that no bound certifies marks
// the ray uncertified. Put after `trace.wgsl`, whose helpers it uses.

const CERTIFIED_SAMPLES: f32 = 24.0;

fn next_up(x: f32) -> f32 {
    // `f32::next_up` for the finite values a ray takes (+0 and -0 go to
    // the smallest positive value).
    let b = bitcast<u32>(x);
    if (!iv_finite(x)) {
        return x;
    }
    if ((b & 0x7fffffffu) == 0u) {
        return bitcast<f32>(1u);
    }
    return bitcast<f32>(select(b - 1u, b + 1u, (b & 0x80000000u) == 0u));
}

// The local bound λ ≥ |∇f·u| on the segment from `a` to `b` (∞ where the
// interval derivative may be NaN), and the value range in `seg_range`.
var<private> seg_range: Iv;
fn segment_bound(a: vec3<f32>, b: vec3<f32>) -> f32 {
    ray.bound_evals += 1u;
    let r = sdf_segment(a, b);
    seg_range = r.v;
    if (r.d.nan) {
        return sdf_inf();
    }
    return iv_mag(r.d);
}

// `f32::min`: the other value where one is NaN (λ is never NaN).
fn with_global(lambda: f32) -> f32 {
    return min(lambda, params.global_lipschitz);
}

// Reports the refined crossing `t` of `[a, b]`: a sign change is a root
// only where the field is continuous, which a finite local bound proves
// when the shape has no finite global one; else the ray is invalid.
fn seg_land(t: f32, a: f32, b: f32) -> bool {
    ray.verify = 0.0;
    if (a < b && !iv_finite(params.global_lipschitz)) {
        let bound = segment_bound(ray.origin + ray.dir * a, ray.origin + ray.dir * b);
        if (!iv_finite(bound)) {
            finish(INVALID, sdf_inf());
            return true;
        }
    }
    hit(t);
    return true;
}

fn seg_bracket_done() -> bool {
    let a = ray.t_acc;
    let b = ray.bracket_hi;
    let fa = ray.r_acc;
    let lambda = ray.verify;
    ray.step += 1.0;
    if (lambda > 0.0 && fa * params.inv_lipschitz < eps_at(a) && fa < lambda * eps_at(a)) {
        ray.verify = 0.0;
        hit(a);
        return true;
    }
    let mid = 0.5 * (a + b);
    if (b - a <= tolerance(b) || mid <= a || mid >= b) {
        return seg_land(mid, a, b);
    }
    if (ray.step > BRACKET_SAMPLES) {
        ray.verify = 0.0;
        finish(EXHAUSTED, sdf_inf());
        return true;
    }
    return false;
}

// The next sample of the bracket: never beyond `a + F(a)/λ` while a local
// bound is known (the first root), plain bisection after CERTIFIED_SAMPLES
// (then the ray is uncertified) or without a bound.
fn seg_bracket_sample() {
    let a = ray.t_acc;
    let b = ray.bracket_hi;
    let fa = ray.r_acc;
    let lambda = ray.verify;
    let mid = 0.5 * (a + b);
    if (lambda > 0.0 && ray.step <= CERTIFIED_SAMPLES) {
        ray.t = max(min(mid, a + fa / lambda), next_up(a));
    } else {
        if (lambda > 0.0) {
            ray.certified = false;
        }
        ray.t = mid;
    }
}

// A bound over the near half of the bracket places its next sample.
fn seg_bracket_bound() {
    let a = ray.t_acc;
    let mid = 0.5 * (a + ray.bracket_hi);
    let lambda = with_global(segment_bound(ray.origin + ray.dir * a, ray.origin + ray.dir * mid));
    ray.verify = select(0.0, lambda, iv_finite(lambda));
    seg_bracket_sample();
}

fn segment_step(f: f32, lambda: f32, empty: bool) -> bool {
    let t = ray.t;
    let eps = eps_at(t);
    if (f * params.inv_lipschitz < eps && f < lambda * eps) {
        refined_hit(t);
        return true;
    }
    ray.first = false;
    ray.t_acc = t;
    ray.r_acc = f;
    let end = min(t + ray.segment, ray.t_max);
    var safe = sdf_inf();
    if (!iv_finite(lambda)) {
        safe = 0.0;
    } else if (lambda > 0.0) {
        safe = f / lambda;
    }
    if (empty) {
        // The value range certifies the whole segment.
        if (end >= ray.t_max) {
            finish(MISS, sdf_inf());
            return true;
        }
        ray.segment = max(params.kappa * (end - t), params.min_step);
        return go(max(end, next_up(t)));
    }
    let delta = min(safe, ray.segment);
    ray.segment = max(params.kappa * delta, params.min_step);
    if (delta >= params.min_step) {
        return go(t + delta);
    }
    if (iv_finite(lambda)) {
        // λ holds on [t, t + min_step]: the next sample verifies the step.
        ray.verify = lambda;
    } else {
        // No bound at all: the step is not certified.
        ray.certified = false;
    }
    let next = t + params.min_step;
    if (next >= ray.t_max && iv_finite(lambda) && t < ray.t_max) {
        // The far end is within the minimum step: sample it, so that the
        // step to it is verified too.
        if (ray.iterations >= params.max_steps) {
            exhausted();
            return true;
        }
        ray.t = ray.t_max;
        return false;
    }
    return go(next);
}

// One sample `f = sign·f(r(t))` of a segment-traced ray; whether it ended.
fn segment_sample(f: f32) -> bool {
    ray.iterations += 1u;
    if (ray.bracketing) {
        ray.refine_evals += 1u;
        if (f > 0.0) {
            ray.t_acc = ray.t;
            ray.r_acc = f;
        } else {
            ray.bracket_hi = ray.t;
        }
        if (seg_bracket_done()) {
            return true;
        }
        seg_bracket_bound();
        return false;
    }
    if (f <= 0.0) {
        if (ray.first) {
            refined_hit(ray.t);
            return true;
        }
        // A sign change after (t_acc, F(t_acc)): refine it.
        if (bracket_refiner()) {
            ray.verify = 0.0;
            pend_bracket(ray.t_acc, ray.r_acc, ray.t, f);
            return true;
        }
        ray.bracket_hi = ray.t;
        ray.bracketing = true;
        ray.step = 0.0;
        if (seg_bracket_done()) {
            return true;
        }
        seg_bracket_sample();
        seg_bracket_bound();
        return false;
    }
    if (ray.verify > 0.0) {
        // The step was longer than the certified one: the balls of radius
        // F/λ around both ends must cover the gap, else the ray takes the
        // certified step and this sample is wasted.
        let lambda = ray.verify;
        ray.verify = 0.0;
        if (ray.r_acc + f < lambda * (ray.t - ray.t_acc)) {
            return go(ray.t_acc + ray.r_acc / lambda);
        }
    }
    // A bound for the segment ahead; an unbounded one retries shorter.
    loop {
        let end = min(ray.t + ray.segment, ray.t_max);
        let lambda = with_global(segment_bound(ray.origin + ray.dir * ray.t, ray.origin + ray.dir * end));
        let r = seg_range;
        // A range of sign·f above 0 proves the whole segment empty.
        var empty = false;
        if (!r.nan) {
            empty = select((r.hi < 0.0), (r.lo > 0.0), (ray.sign > 0.0));
        }
        if (!iv_finite(lambda) && !empty && ray.segment > params.min_step) {
            ray.segment = max(ray.segment * 0.125, params.min_step);
            continue;
        }
        return segment_step(f, lambda, empty);
    }
    return true;
}

// One round of a segment-traced ray (see `trace_any` in trace.wgsl).
fn segment_round() -> bool {
    let q = ray.origin + ray.dir * ray.t;
    if (!intake(sdf_field(q))) {
        return true;
    }
    if (segment_sample(sample_f)) {
        return true;
    }
    if (ray.evals > params.max_steps + 256u) {
        finish(EXHAUSTED, sdf_inf());
        return true;
    }
    return false;
}

fn trace_round() -> bool {
    if (segment_round()) {
        settle();
        return true;
    }
    return false;
}

// A crossing refined by the bracket refiner (`settle`).
fn land_refined(t: f32, a: f32, b: f32) {
    seg_land(t, a, b);
}
