// The refiners of `sdfray-trace` (refine.rs) on the GPU, with the same
// algorithms, stopping rules and counts in f32: bisection, Illinois
// regula falsi, ITP (Oliveira & Takahashi 2021), safeguarded Newton with
// the exact derivative `∇f·u` (the dual-number gradient) and Keinert et
// al.'s fixed-point refinement. `params.refine` picks one (0: none).
//
// A tracer asks for a refinement where the CPU's calls one: a hit by the
// value test (`refined_hit`: the CPU's `hit`, then `after_hit`) and, with
// Illinois, ITP or Newton, a crossing (`pend_bracket`: the CPU's
// `crossing`, then `bracket` and `land`). Both end the ray; the refinement
// itself runs once, at the end of the round (`settle`, called by each
// tracer's `trace_round`), so that a group of rays running the round
// together runs its loops once (llvmpipe's loop cap counts them, see
// `round_bound`). Nothing of it outlives the round: a split trace keeps no
// more state. Put after `trace.wgsl`; each tracer defines
// `land_refined(t, a, b)`, its report of a refined crossing.

const REFINE_BISECTION: u32 = 1u;
const REFINE_ILLINOIS: u32 = 2u;
const REFINE_ITP: u32 = 3u;
const REFINE_NEWTON: u32 = 4u;
const REFINE_FIXED_POINT: u32 = 5u;

// What `settle` refines: a hit, or a crossing's bracket.
const PENDING_HIT: u32 = 1u;
const PENDING_BRACKET: u32 = 2u;

// The refinement this round asked for: its kind and arguments.
var<private> pending: u32;
var<private> pending_a: f32;
var<private> pending_fa: f32;
var<private> pending_b: f32;
var<private> pending_fb: f32;

// A hit at `t` by the value test: refined at the end of the round, if a
// refiner is chosen.
fn refined_hit(t: f32) {
    if (params.refine == 0u) {
        hit(t);
        return;
    }
    pending = PENDING_HIT;
    pending_a = t;
    finish(HIT, t);
}

// Whether crossings go to the chosen refiner (else they are bisected in
// the tracer's rounds, as on the CPU).
fn bracket_refiner() -> bool {
    let r = params.refine;
    return r == REFINE_ILLINOIS || r == REFINE_ITP || r == REFINE_NEWTON;
}

// A crossing `F(a) = fa > 0 ≥ F(b) = fb` for the bracket refiner: ends
// the ray once `settle` has refined it.
fn pend_bracket(a: f32, fa: f32, b: f32, fb: f32) {
    pending = PENDING_BRACKET;
    pending_a = a;
    pending_fa = fa;
    pending_b = b;
    pending_fb = fb;
    finish(HIT, b);
}

// `sign·f` at `t`, counted.
fn refine_sample(t: f32) -> f32 {
    ray.evals += 1u;
    ray.refine_evals += 1u;
    return ray.sign * sdf_field(ray.origin + ray.dir * t);
}

// Rust's `f32::signum`: ±1 by the sign bit (so -1 for -0), NaN for NaN.
fn rust_signum(x: f32) -> f32 {
    if (sdf_is_nan(x)) {
        return x;
    }
    return select(1.0, -1.0, (bitcast<u32>(x) >> 31u) == 1u);
}

// The refined point and the final bracket of `refine_bracket`.
var<private> refined_t: f32;
var<private> refined_lo: f32;
var<private> refined_hi: f32;

fn refined_at(x: f32, lo: f32, hi: f32) -> bool {
    refined_t = x;
    refined_lo = lo;
    refined_hi = hi;
    return true;
}

// Refines a bracket `F(a) > 0 ≥ F(b)` (`bracket` in refine.rs): the point
// and the bracket are in `refined_*`; false when a sample inside is NaN.
fn refine_bracket(a0: f32, fa0: f32, b0: f32, fb0: f32) -> bool {
    var a = a0;
    var b = b0;
    var fa = fa0;
    var fb = fb0;
    let tol = tolerance(b);
    var guard = 0u;
    let refiner = params.refine;
    if (refiner == REFINE_ILLINOIS) {
        // Regula falsi; halve the retained end's value when one end sticks.
        var side = 0;
        while (b - a > tol && guard < 64u) {
            guard += 1u;
            var m = (a * fb - b * fa) / (fb - fa);
            // `f32::clamp`: NaN stays NaN.
            if (!sdf_is_nan(m)) {
                m = min(max(m, a), b);
            }
            if (m <= a || m >= b) {
                m = 0.5 * (a + b);
            }
            let fm = refine_sample(m);
            if (sdf_is_nan(fm)) {
                return false;
            }
            if (fm == 0.0) {
                return refined_at(m, m, m);
            }
            if (fm > 0.0) {
                a = m;
                fa = fm;
                if (side == 1) {
                    fb *= 0.5;
                }
                side = 1;
            } else {
                b = m;
                fb = fm;
                if (side == -1) {
                    fa *= 0.5;
                }
                side = -1;
            }
        }
    } else if (refiner == REFINE_ITP) {
        // κ1 = 0.2/(b − a), κ2 = 2, n0 = 1.
        let eps = tol * 0.5;
        let k1 = 0.2 / (b - a);
        let n_half = max(ceil(log2((b - a) / (2.0 * eps))), 0.0);
        let n_max = n_half + 1.0;
        var j = 0.0;
        while (b - a > 2.0 * eps && guard < 64u) {
            guard += 1u;
            let half = 0.5 * (a + b);
            // eps·2^(n_max − j), exactly (the CPU's powf of 2 to a whole
            // power), +∞ past f32's range as there.
            let k = n_max - j;
            var r = sdf_inf();
            if (k < 128.0) {
                r = ldexp(eps, i32(k)) - 0.5 * (b - a);
            }
            let xf = (fb * a - fa * b) / (fb - fa);
            let sigma = rust_signum(half - xf);
            let delta = k1 * ((b - a) * (b - a));
            var xt = half;
            if (delta <= abs(half - xf)) {
                xt = xf + sigma * delta;
            }
            var x = half - sigma * r;
            if (abs(xt - half) <= r) {
                x = xt;
            }
            if (!(x > a && x < b)) {
                x = half;
            }
            let fx = refine_sample(x);
            if (sdf_is_nan(fx)) {
                return false;
            }
            if (fx > 0.0) {
                a = x;
                fa = fx;
            } else if (fx < 0.0) {
                b = x;
                fb = fx;
            } else {
                return refined_at(x, x, x);
            }
            j += 1.0;
        }
    } else if (refiner == REFINE_NEWTON) {
        // Newton from the outside end with F' = sign·∇f·u; bisection when a
        // step leaves the bracket or does not shrink it by half.
        var x = a;
        while (b - a > tol && guard < 64u) {
            guard += 1u;
            ray.evals += 1u;
            ray.refine_evals += 1u;
            let g = sdf_gradient(ray.origin + ray.dir * x);
            let f = ray.sign * g.w;
            let df = ray.sign * dot(g.xyz, ray.dir);
            if (sdf_is_nan(f)) {
                return false;
            }
            if (f == 0.0) {
                return refined_at(x, x, x);
            }
            if (f > 0.0) {
                a = x;
            } else {
                b = x;
            }
            let newton = x - f / df;
            let finite = (bitcast<u32>(df) & 0x7fffffffu) < 0x7f800000u;
            if (finite && df != 0.0 && newton > a && newton < b && abs(newton - x) < 0.5 * (b - a)) {
                if (abs(newton - x) <= tol * 0.5) {
                    return refined_at(newton, a, b);
                }
                x = newton;
            } else {
                x = 0.5 * (a + b);
            }
        }
    } else {
        // Bisection (and fixed-point, whose brackets are bisected).
        while (b - a > tol && guard < 64u) {
            guard += 1u;
            let m = 0.5 * (a + b);
            let fm = refine_sample(m);
            if (sdf_is_nan(fm)) {
                return false;
            }
            if (fm > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
    }
    return refined_at(0.5 * (a + b), a, b);
}

// The refinement this round asked for, run once (`after_hit` for a hit,
// `bracket` and the tracer's `land_refined` for a crossing); the ray's
// outcome and depth are then final.
fn settle() {
    let kind = pending;
    pending = 0u;
    if (kind == 0u) {
        return;
    }
    var a = pending_a;
    var fa = pending_fa;
    var b = pending_b;
    var fb = pending_fb;
    let t = pending_a;
    var bracketed = kind == PENDING_BRACKET;
    if (kind == PENDING_HIT) {
        if (params.refine == REFINE_FIXED_POINT) {
            // t ← t + f(t) − ε(t): where the unbounding sphere meets the
            // pixel cone (Keinert et al. 2014, §3.3). Three iterations.
            var x = t;
            for (var k = 0; k < 3; k++) {
                let f = refine_sample(x) * params.inv_lipschitz;
                if (sdf_is_nan(f)) {
                    break;
                }
                x = max(x + f - eps_at(x), ray.t_min);
            }
            hit(x);
            return;
        }
        let f0 = refine_sample(t);
        if (sdf_is_nan(f0)) {
            return;
        }
        if (f0 <= 0.0) {
            // Already inside: bracket backwards from the last safe sample.
            let lo = min(ray.t_acc, t);
            if (lo < t) {
                let flo = refine_sample(lo);
                if (flo > 0.0) {
                    a = lo;
                    fa = flo;
                    b = t;
                    fb = f0;
                    bracketed = true;
                }
            }
        } else {
            // Probe ahead by growing multiples of the distance bound.
            var step = max(f0 * params.inv_lipschitz, eps_at(t));
            a = t;
            fa = f0;
            for (var k = 0; k < 8; k++) {
                step *= 2.0;
                let x = a + step;
                let fx = refine_sample(x);
                if (sdf_is_nan(fx)) {
                    // The hit itself stands.
                    break;
                }
                if (fx <= 0.0) {
                    b = x;
                    fb = fx;
                    bracketed = true;
                    break;
                }
                // Keep only safe progress: the sphere at a covers [a, a + f(a)/λ].
                if (fx < fa) {
                    let safe = a + fa * params.inv_lipschitz;
                    if (x <= safe) {
                        a = x;
                        fa = fx;
                    }
                }
            }
        }
        if (!bracketed) {
            return;
        }
    }
    let ok = refine_bracket(a, fa, b, fb);
    if (kind == PENDING_HIT) {
        hit(select(t, refined_t, ok));
    } else if (ok) {
        land_refined(refined_t, refined_lo, refined_hi);
    } else {
        finish(INVALID, sdf_inf());
    }
}
