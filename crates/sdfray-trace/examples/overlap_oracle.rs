//! How far can a two-ball method go? For each ray of a scene, an oracle
//! takes, from every sample, the longest step whose end ball still overlaps
//! the current one (`r_i + |f(t_i + s)| ≥ s`, the certificate of Keinert et
//! al., Bálint–Valasek and Bán–Valasek), found by probing the field at steps
//! `r·2^(j/32)`; the probes are not counted, only the samples the oracle
//! steps to. Its evaluation count bounds from below (up to the 2^(1/32)
//! probe grid and the greedy choice) what any method certified by two
//! overlapping balls and never wasting a sample can reach, compared with
//! plain sphere tracing on the same rays, start, ε and step cap.
//!
//! `cargo run --release -p sdfray-trace --example overlap_oracle -- scenes/suite/primitives.toml [SIZE [OCTAVE [REACH]]] [--clip]`
//!
//! `OCTAVE` probes per doubling of the step (default 32) and `REACH`, how far
//! past the longest certified probe the probes go (default 4×); the gap after
//! the longest certified probe is then bisected 12 times.
//!
//! A step to the far end beyond the sample's own ball is certified by a
//! probe there, which the first ratio does not count; the second counts it
//! (a tracer has to evaluate that sample too).
//!
//! With `--clip`, each ray is clipped to the shape's bounds as every tracer
//! clips it, and `sphere`, `accelerated` and `auto-relaxed` then trace the
//! same rays (`trace_rays`, the scene's settings): their evaluations against
//! their own `sphere` and against the oracle's, like for like.

use glam::Vec3;
use sdfray_eval::ScalarEvaluator;
use sdfray_tape::Tape;
use sdfray_trace::{ray_clipper, trace_rays, Camera, Method, Summary};

fn main() {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let clip = all.iter().any(|a| a == "--clip");
    let mut args = all.into_iter().filter(|a| a != "--clip");
    let path = args.next().expect("usage: overlap_oracle SCENE [SIZE]");
    let size: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(128);
    // Probes per doubling of the step, and how far past the last certified
    // step the probes go (as a multiple of it).
    let octave: f32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(32.0);
    let reach: f32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(4.0);
    let scene = sdfray_scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let tape = Tape::new(&scene.shape).expect("compiles");
    let c = &scene.camera;
    let camera = Camera {
        position: Vec3::from(c.position),
        look_at: Vec3::from(c.look_at),
        up: Vec3::from(c.up_vector()),
        fov: c.fov,
        projection: sdfray_trace::Projection::Perspective,
    };
    // SIZE × SIZE, as `sdfray bench --size SIZE` traces.
    let height = size;
    let frame = camera.frame(size, height).expect("camera");
    let lambda = scene.shape.lipschitz().max(1.0);
    let eps = scene.render.eps;
    let cap = scene.render.max_steps;
    let (t_min, t_max) = (scene.render.t_min, scene.render.t_max);
    // With `--clip`, every ray is clipped to the shape's bounds as the
    // tracers clip it, and the tracers run on the same rays.
    let settings = scene
        .render
        .with_method(Method::Sphere)
        .trace_settings()
        .expect("settings");
    let clipper = ray_clipper(&tape, &settings);
    let (mut origins, mut dirs) = (Vec::new(), Vec::new());
    let mut eval = ScalarEvaluator::new(&tape);
    let mut f = |p: Vec3| eval.eval(p.x, p.y, p.z) / lambda;
    let (mut sphere_total, mut oracle_total, mut rays) = (0u64, 0u64, 0u64);
    let (mut sphere_hits, mut oracle_hits) = (0u64, 0u64);
    // Rays the oracle ends by a certified step to the far end, and its hits
    // by a sample inside the surface (its ball overlapping the one before).
    let (mut oracle_far, mut oracle_inside) = (0u64, 0u64);
    for y in 0..height {
        for x in 0..size {
            let d = frame.pixel_direction(x, y);
            let o = frame.position;
            rays += 1;
            origins.push(o);
            dirs.push(d);
            let (t_min, t_max) = if clip {
                match clipper(o, d, t_min) {
                    Some(range) => range,
                    None => continue,
                }
            } else {
                (t_min, t_max)
            };
            // Plain sphere tracing.
            let mut t = t_min;
            for _ in 0..cap {
                let r = f(o + d * t);
                sphere_total += 1;
                if r < eps {
                    sphere_hits += 1;
                    break;
                }
                t += r;
                if t >= t_max {
                    break;
                }
            }
            // The oracle.
            let mut t = t_min;
            for _ in 0..cap {
                let r = f(o + d * t);
                oracle_total += 1;
                if r < eps {
                    oracle_hits += 1;
                    oracle_inside += u64::from(r < 0.0);
                    break;
                }
                let mut best = r;
                // The first probe past `best` that failed, if it was the next one.
                let mut failed_after_best = f32::INFINITY;
                let mut j = 1;
                loop {
                    let s = r * 2f32.powf(j as f32 / octave);
                    if t + s >= t_max {
                        // Reaching the far end with overlapping balls proves a miss.
                        if r + f(o + d * t_max).abs() >= t_max - t {
                            best = t_max - t;
                            failed_after_best = f32::INFINITY;
                        }
                        break;
                    }
                    if r + f(o + d * (t + s)).abs() >= s {
                        best = s;
                        failed_after_best = f32::INFINITY;
                    } else if failed_after_best == f32::INFINITY {
                        failed_after_best = s;
                    }
                    j += 1;
                    // Beyond `reach` times the last certified step nothing is likely to certify.
                    if s > reach * best {
                        break;
                    }
                }
                // Between the longest certified probe and the failed one after
                // it, bisect for a longer certified step.
                if failed_after_best.is_finite() {
                    let (mut lo, mut hi) = (best, failed_after_best);
                    for _ in 0..12 {
                        let mid = 0.5 * (lo + hi);
                        if r + f(o + d * (t + mid)).abs() >= mid {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    best = lo;
                }
                t += best;
                if t >= t_max {
                    // A step to the far end beyond this sample's own ball is
                    // certified by the sample there: a tracer evaluates it too.
                    oracle_far += u64::from(r < t_max - (t - best));
                    break;
                }
            }
        }
    }
    let (ms, mo) = (
        sphere_total as f64 / rays as f64,
        oracle_total as f64 / rays as f64,
    );
    let mf = (oracle_total + oracle_far) as f64 / rays as f64;
    println!(
        "{path} {size}x{height}: sphere {ms:.2} evals/ray ({sphere_hits} hits), \
         overlap oracle {mo:.2} evals/ray ({oracle_hits} hits, {oracle_inside} of them \
         by a sample inside): ratio {:.3}; counting the sample at the far end of the \
         {oracle_far} rays it ends there, {mf:.2} evals/ray: ratio {:.3}",
        mo / ms,
        mf / ms
    );
    if clip {
        // The tracers on the same rays, with the same settings (no pruning:
        // these are rays, not a camera image).
        let mut sphere = f64::NAN;
        for m in [Method::Sphere, Method::Accelerated, Method::AutoRelaxed] {
            let s = scene
                .render
                .with_method(m)
                .trace_settings()
                .expect("settings");
            let results = trace_rays(&tape, &origins, &dirs, &s).expect("traces");
            let sum = Summary::of(&results);
            if m == Method::Sphere {
                sphere = sum.mean_evals();
            }
            println!(
                "  {:<13} {:.2} evals/ray ({} hits): {:.3} of its `sphere`, {:.3} of the oracle \
                 (far-end samples counted)",
                m.name(),
                sum.mean_evals(),
                sum.hits,
                sum.mean_evals() / sphere,
                sum.mean_evals() / mf
            );
        }
    }
}
