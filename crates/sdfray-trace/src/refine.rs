//! Refiners of a hit: bracket methods on a sign change (bisection, Illinois
//! regula falsi, ITP of Oliveira & Takahashi 2021, safeguarded Newton with the
//! exact derivative `∇f·u`), and Keinert et al.'s fixed-point refinement.
//! After a tracer that stops outside the surface, a bracket is first found by
//! probing a few growing steps ahead; every probe counts as an evaluation.

use crate::march::{Ctx, Params, Ray};
use crate::TraceError;

/// The refiners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Refiner {
    Bisection,
    Illinois,
    Itp,
    Newton,
    FixedPoint,
}

impl Refiner {
    pub const ALL: [Refiner; 5] = [
        Refiner::Bisection,
        Refiner::Illinois,
        Refiner::Itp,
        Refiner::Newton,
        Refiner::FixedPoint,
    ];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Refiner::Bisection => "bisection",
            Refiner::Illinois => "illinois",
            Refiner::Itp => "itp",
            Refiner::Newton => "newton",
            Refiner::FixedPoint => "fixed-point",
        }
    }

    pub fn from_name(name: &str) -> Result<Refiner, TraceError> {
        Refiner::ALL
            .into_iter()
            .find(|r| r.name() == name)
            .ok_or_else(|| {
                TraceError::InvalidParameter(format!(
                    "unknown refiner `{name}`: expected one of {}",
                    Refiner::ALL.map(Refiner::name).join(", ")
                ))
            })
    }
}

/// `sign·f` at ray parameter t, counted.
fn sample(ctx: &mut Ctx, ray: &mut Ray, t: f32) -> f32 {
    ray.result.evals += 1;
    ray.result.refine_evals += 1;
    let q = ray.at(t);
    ray.sign * ctx.scalar.eval(q.x, q.y, q.z)
}

/// Tolerance of bracket refiners at t: a tenth of the hit tolerance.
pub(crate) fn tolerance(p: &Params, t: f32) -> f32 {
    (p.eps_at(t) * 0.1).max(t.abs() * 4.0 * f32::EPSILON)
}

/// Refines the hit `t` of a tracer that stopped at `f(t) < ε`.
pub(crate) fn after_hit(refiner: Refiner, p: &Params, ctx: &mut Ctx, ray: &mut Ray, t: f32) -> f32 {
    if refiner == Refiner::FixedPoint {
        // t ← t + f(t) − ε(t): the fixed point is where the unbounding sphere meets
        // the pixel cone (Keinert et al. 2014, §3.3). Three iterations.
        let mut t = t;
        for _ in 0..3 {
            let f = sample(ctx, ray, t) * p.inv_lipschitz;
            if f.is_nan() {
                break;
            }
            t = (t + f - p.eps_at(t)).max(ray.t_min);
        }
        return t;
    }
    let f0 = sample(ctx, ray, t);
    if f0.is_nan() {
        return t;
    }
    if f0 <= 0.0 {
        // Already inside: bracket backwards from the last safe sample.
        let a = ray.t_acc.min(t);
        if a < t {
            let fa = sample(ctx, ray, a);
            if fa > 0.0 {
                return bracket(refiner, p, ctx, ray, (a, fa), (t, f0)).map_or(t, |(x, _, _)| x);
            }
        }
        return t;
    }
    // Probe ahead by growing multiples of the distance bound.
    let mut step = (f0 * p.inv_lipschitz).max(p.eps_at(t));
    let (mut a, mut fa) = (t, f0);
    for _ in 0..8 {
        step *= 2.0;
        let b = a + step;
        let fb = sample(ctx, ray, b);
        if fb.is_nan() {
            // The hit itself stands; nothing beyond a NaN can refine it.
            return t;
        }
        if fb <= 0.0 {
            return bracket(refiner, p, ctx, ray, (a, fa), (b, fb)).map_or(t, |(x, _, _)| x);
        }
        // Keep only safe progress: the sphere at a covers [a, a + f(a)/λ].
        if fb < fa {
            let safe = a + fa * p.inv_lipschitz;
            if b <= safe {
                a = b;
                fa = fb;
            }
        }
    }
    t
}

/// Refines a bracket `F(a) > 0 ≥ F(b)`, given as `(a, F(a))` and `(b, F(b))`;
/// returns a point within tolerance of a sign change and the final bracket
/// holding it, or `None` when a sample inside is NaN (no sign change can be
/// trusted then).
pub(crate) fn bracket(
    refiner: Refiner,
    p: &Params,
    ctx: &mut Ctx,
    ray: &mut Ray,
    (a, fa): (f32, f32),
    (b, fb): (f32, f32),
) -> Option<(f32, f32, f32)> {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let tol = tolerance(p, b);
    let mut guard = 0;
    match refiner {
        Refiner::Bisection | Refiner::FixedPoint => {
            while b - a > tol && guard < 64 {
                guard += 1;
                let m = 0.5 * (a + b);
                let fm = sample(ctx, ray, m);
                if fm.is_nan() {
                    return None;
                }
                if fm > 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
        }
        Refiner::Illinois => {
            // Regula falsi; halve the retained end's value when one end sticks.
            let mut side = 0i8;
            while b - a > tol && guard < 64 {
                guard += 1;
                let m = ((a * fb - b * fa) / (fb - fa)).clamp(a, b);
                let m = if m <= a || m >= b { 0.5 * (a + b) } else { m };
                let fm = sample(ctx, ray, m);
                if fm.is_nan() {
                    return None;
                }
                if fm == 0.0 {
                    return Some((m, m, m));
                }
                if fm > 0.0 {
                    a = m;
                    fa = fm;
                    if side == 1 {
                        fb *= 0.5;
                    }
                    side = 1;
                } else {
                    b = m;
                    fb = fm;
                    if side == -1 {
                        fa *= 0.5;
                    }
                    side = -1;
                }
            }
        }
        Refiner::Itp => {
            // Oliveira & Takahashi 2021, κ1 = 0.2/(b − a), κ2 = 2, n0 = 1.
            let eps = tol * 0.5;
            let k1 = 0.2 / (b - a);
            let k2 = 2.0f32;
            let n_half = ((b - a) / (2.0 * eps)).log2().ceil().max(0.0);
            let n_max = n_half + 1.0;
            let mut j = 0.0f32;
            while b - a > 2.0 * eps && guard < 64 {
                guard += 1;
                let half = 0.5 * (a + b);
                let r = eps * 2f32.powf(n_max - j) - 0.5 * (b - a);
                // Interpolation (regula falsi on F, which decreases from a to b).
                let xf = (fb * a - fa * b) / (fb - fa);
                let sigma = (half - xf).signum();
                let delta = k1 * (b - a).powf(k2);
                let xt = if delta <= (half - xf).abs() {
                    xf + sigma * delta
                } else {
                    half
                };
                let x = if (xt - half).abs() <= r {
                    xt
                } else {
                    half - sigma * r
                };
                let x = if x > a && x < b { x } else { half };
                let fx = sample(ctx, ray, x);
                if fx.is_nan() {
                    return None;
                }
                if fx > 0.0 {
                    a = x;
                    fa = fx;
                } else if fx < 0.0 {
                    b = x;
                    fb = fx;
                } else {
                    return Some((x, x, x));
                }
                j += 1.0;
            }
        }
        Refiner::Newton => {
            // Newton from the outside end with F' = sign·∇f·u; bisection when a
            // step leaves the bracket or does not shrink it by half. Stops when
            // the bracket or the Newton step is below tolerance.
            let mut x = a;
            while b - a > tol && guard < 64 {
                guard += 1;
                ray.result.evals += 1;
                ray.result.refine_evals += 1;
                let (f, g) = ctx.gradient.eval(ray.at(x));
                let (f, df) = (ray.sign * f, ray.sign * g.dot(ray.dir));
                if f.is_nan() {
                    return None;
                }
                if f == 0.0 {
                    return Some((x, x, x));
                }
                if f > 0.0 {
                    a = x;
                } else {
                    b = x;
                }
                let newton = x - f / df;
                if df.is_finite()
                    && df != 0.0
                    && newton > a
                    && newton < b
                    && (newton - x).abs() < 0.5 * (b - a)
                {
                    if (newton - x).abs() <= tol * 0.5 {
                        return Some((newton, a, b));
                    }
                    x = newton;
                } else {
                    x = 0.5 * (a + b);
                }
            }
        }
    }
    Some((0.5 * (a + b), a, b))
}
