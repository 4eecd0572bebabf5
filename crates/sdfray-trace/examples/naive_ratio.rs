//! Benchmark: every tracer (packets, batch evaluator, threads, dual normals)
//! against a straightforward scalar per-pixel loop (one thread, scalar
//! evaluator, sphere tracing, central-difference normals), on sphere ∩ gyroid
//! shell at 1024×1024 by default. Medians of `RUNS` runs (default 3).
//!
//! `cargo run --release -p sdfray-trace --example naive_ratio [-- SIZE]`

use glam::Vec3;
use sdfray_eval::ScalarEvaluator;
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
    println!("| tracer | median time (s) | speed-up vs naive | hits | mean evals/ray |");
    println!("|---|---|---|---|---|");
    println!("| naive scalar loop (sphere, central normals, 1 thread) | {naive_time:.3} | 1.0 | {naive_hits} | |");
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
        println!(
            "| {} | {t:.3} | {:.1} | {} | {:.2} |",
            method.name(),
            naive_time / t,
            summary.hits,
            summary.mean_evals()
        );
    }
}
