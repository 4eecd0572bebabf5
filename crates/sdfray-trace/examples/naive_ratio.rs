//! Benchmark: every tracer (packets, batch evaluator, threads, dual normals)
//! against a straightforward scalar per-pixel loop (one thread, scalar
//! evaluator, sphere tracing, central-difference normals), on sphere ∩ gyroid
//! shell at 1024×1024 by default. Medians of `RUNS` runs (default 3).
//!
//! `segment` and `march-bisect` do different work per ray from sphere
//! tracing (interval bounds; many more, fixed, steps), so they are also
//! compared with a straightforward scalar loop of the same method: the same
//! clipping, steps and stopping rules, one ray at a time over the scalar and
//! interval evaluators.
//!
//! `cargo run --release -p sdfray-trace --example naive_ratio [-- SIZE]`

use glam::Vec3;
use sdfray_eval::{IntervalEvaluator, ScalarEvaluator};
use sdfray_shape::{expr, Shape};
use sdfray_tape::Tape;
use sdfray_trace::{
    normals, trace_image, Camera, Method, NormalMethod, Outcome, Settings, Summary,
};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let size: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1024);
    let runs: usize = std::env::var("RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let gyroid =
        expr::parse("abs(sin(4*x)*cos(4*y) + sin(4*y)*cos(4*z) + sin(4*z)*cos(4*x)) / 4 - 0.03")
            .unwrap();
    let shape = Shape::sphere(1.2)
        .unwrap()
        .intersection(&gyroid, 0.0)
        .unwrap();
    let tape = Tape::new(&shape).unwrap();
    let camera = Camera {
        position: Vec3::new(2.2, 1.6, 2.6),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov: 40.0,
        projection: sdfray_trace::Projection::Perspective,
    };
    let frame = camera.frame(size, size).unwrap();
    let settings = Settings {
        eps: 1e-4,
        max_steps: 512,
        t_max: 20.0,
        ..Settings::default()
    };
    let lambda = shape.lipschitz();
    println!(
        "sphere ∩ gyroid shell, {size}×{size}, λ = {lambda}, {} threads",
        rayon::current_num_threads()
    );

    // The straightforward loop.
    let naive = |_: ()| {
        let mut eval = ScalarEvaluator::new(&tape);
        let (mut hits, mut evals) = (0u64, 0u64);
        let h = 1e-4f32;
        for y in 0..size {
            for x in 0..size {
                let d = frame.pixel_direction(x, y);
                let mut t = 0.0f32;
                for _ in 0..settings.max_steps {
                    let p = frame.position + d * t;
                    let f = eval.eval(p.x, p.y, p.z) / lambda;
                    evals += 1;
                    if f < settings.eps {
                        hits += 1;
                        let mut g = Vec3::ZERO;
                        for a in 0..3 {
                            let mut e = Vec3::ZERO;
                            e[a] = h;
                            g[a] = eval.eval((p + e).x, (p + e).y, (p + e).z)
                                - eval.eval((p - e).x, (p - e).y, (p - e).z);
                        }
                        std::hint::black_box(g.normalize_or_zero());
                        break;
                    }
                    t += f;
                    if t > settings.t_max {
                        break;
                    }
                }
            }
        }
        (hits, evals)
    };
    // Shared by the per-method loops: the ray's range inside the shape's box
    // (the engine's clipping), and central-difference normals.
    let bounds = shape.bounds();
    let clip = |o: Vec3, d: Vec3| -> Option<(f32, f32)> {
        let (mut t0, mut t1) = (0.0f32, settings.t_max);
        for a in 0..3 {
            let inv = 1.0 / d[a];
            let (mut lo, mut hi) = ((bounds.min[a] - o[a]) * inv, (bounds.max[a] - o[a]) * inv);
            if lo > hi {
                std::mem::swap(&mut lo, &mut hi);
            }
            t0 = t0.max(lo);
            t1 = t1.min(hi);
        }
        (t0 <= t1).then_some((t0, t1))
    };
    let normal = |eval: &mut ScalarEvaluator, p: Vec3| {
        let h = 1e-4f32;
        let mut g = Vec3::ZERO;
        for a in 0..3 {
            let mut e = Vec3::ZERO;
            e[a] = h;
            g[a] = eval.eval((p + e).x, (p + e).y, (p + e).z)
                - eval.eval((p - e).x, (p - e).y, (p - e).z);
        }
        g.normalize_or_zero()
    };
    // Galin et al.'s loop, one ray at a time.
    let naive_segment = |_: ()| {
        let mut eval = ScalarEvaluator::new(&tape);
        let mut interval = IntervalEvaluator::new(&tape);
        let (kappa, min_step) = (settings.kappa, settings.min_step);
        let lambda_global = if lambda.is_finite() {
            lambda
        } else {
            f32::INFINITY
        };
        let mut hits = 0u64;
        for y in 0..size {
            for x in 0..size {
                let d = frame.pixel_direction(x, y);
                let o = frame.position;
                let Some((t0, t1)) = clip(o, d) else { continue };
                let (mut t, mut seg) = (t0, t1 - t0);
                let mut sign = 0.0f32;
                for _ in 0..settings.max_steps {
                    let p = o + d * t;
                    let mut f = eval.eval(p.x, p.y, p.z);
                    if sign == 0.0 {
                        sign = if f < 0.0 { -1.0 } else { 1.0 };
                    }
                    f *= sign;
                    if f <= 0.0 {
                        hits += 1;
                        std::hint::black_box(normal(&mut eval, p));
                        break;
                    }
                    let mut lambda;
                    loop {
                        let end = (t + seg).min(t1);
                        // Capped by the global bound, as the packet tracer does.
                        lambda = interval.segment_bound(p, o + d * end).min(lambda_global);
                        if lambda.is_finite() || seg <= min_step {
                            break;
                        }
                        seg = (seg * 0.125).max(min_step);
                    }
                    let safe = if lambda > 0.0 {
                        f / lambda
                    } else {
                        f32::INFINITY
                    };
                    if lambda.is_finite() && safe < settings.eps {
                        hits += 1;
                        std::hint::black_box(normal(&mut eval, p));
                        break;
                    }
                    let delta = safe.min(seg);
                    seg = (kappa * delta).max(min_step);
                    t += delta.max(min_step);
                    if t >= t1 {
                        break;
                    }
                }
            }
        }
        hits
    };
    // Fixed steps of (t1 − t0)/(max_steps − 2), then bisection of the bracket.
    let naive_march = |_: ()| {
        let mut eval = ScalarEvaluator::new(&tape);
        let mut hits = 0u64;
        for y in 0..size {
            for x in 0..size {
                let d = frame.pixel_direction(x, y);
                let o = frame.position;
                let Some((t0, t1)) = clip(o, d) else { continue };
                let h = ((t1 - t0) / (settings.max_steps - 2) as f32).max(1e-6);
                let at = |t: f32| o + d * t;
                let f_at = |eval: &mut ScalarEvaluator, t: f32| {
                    let p = at(t);
                    eval.eval(p.x, p.y, p.z)
                };
                let f0 = f_at(&mut eval, t0);
                if f0 <= 0.0 {
                    hits += 1;
                    std::hint::black_box(normal(&mut eval, at(t0)));
                    continue;
                }
                let mut t = t0;
                for _ in 0..settings.max_steps {
                    let tn = (t + h).min(t1);
                    if f_at(&mut eval, tn) <= 0.0 {
                        let (mut a, mut b) = (t, tn);
                        while b - a > (settings.eps * 0.1).max(b.abs() * 4.0 * f32::EPSILON) {
                            let m = 0.5 * (a + b);
                            if f_at(&mut eval, m) > 0.0 {
                                a = m;
                            } else {
                                b = m;
                            }
                        }
                        hits += 1;
                        std::hint::black_box(normal(&mut eval, at(0.5 * (a + b))));
                        break;
                    }
                    if tn >= t1 {
                        break;
                    }
                    t = tn;
                }
            }
        }
        hits
    };
    let time_median = |f: &dyn Fn(()) -> u64| {
        let mut times = Vec::new();
        let mut hits = 0;
        for _ in 0..runs {
            let t0 = Instant::now();
            hits = f(());
            times.push(t0.elapsed().as_secs_f64());
        }
        (median(times), hits)
    };
    let (naive_segment_time, naive_segment_hits) = time_median(&naive_segment);
    let (naive_march_time, naive_march_hits) = time_median(&naive_march);

    let mut times = Vec::new();
    let mut naive_hits = 0;
    for _ in 0..runs {
        let t0 = Instant::now();
        let (hits, evals) = naive(());
        times.push(t0.elapsed().as_secs_f64());
        naive_hits = hits;
        std::hint::black_box(evals);
    }
    let naive_time = median(times);
    println!("| tracer | median time (s) | speed-up vs naive sphere loop | speed-up vs naive loop of the same method | hits | mean evals/ray |");
    println!("|---|---|---|---|---|---|");
    println!("| naive scalar loop (sphere, central normals, 1 thread) | {naive_time:.3} | 1.0 | | {naive_hits} | |");
    println!("| naive scalar loop (segment, central normals, 1 thread) | {naive_segment_time:.3} | | 1.0 | {naive_segment_hits} | |");
    println!("| naive scalar loop (march-bisect, central normals, 1 thread) | {naive_march_time:.3} | | 1.0 | {naive_march_hits} | |");
    for method in Method::ALL {
        let s = Settings {
            method,
            ..settings.clone()
        };
        let mut times = Vec::new();
        let mut summary = Summary::default();
        for _ in 0..runs {
            let t0 = Instant::now();
            let results = trace_image(&tape, &frame, &s, None).unwrap();
            let points: Vec<Vec3> = results
                .iter()
                .enumerate()
                .filter(|(_, r)| r.outcome == Outcome::Hit)
                .map(|(i, r)| {
                    frame.position + frame.pixel_direction(i as u32 % size, i as u32 / size) * r.t
                })
                .collect();
            std::hint::black_box(normals(&tape, NormalMethod::Dual, &points, &[]));
            times.push(t0.elapsed().as_secs_f64());
            summary = Summary::of(&results);
        }
        let t = median(times);
        let same = match method {
            Method::Segment => format!("{:.1}", naive_segment_time / t),
            Method::MarchBisect => format!("{:.1}", naive_march_time / t),
            Method::Sphere => format!("{:.1}", naive_time / t),
            _ => String::new(),
        };
        println!(
            "| {} | {t:.3} | {:.1} | {same} | {} | {:.2} |",
            method.name(),
            naive_time / t,
            summary.hits,
            summary.mean_evals()
        );
    }
}
