//! What the engine costs beyond the field: sphere tracing of a unit sphere
//! (the scene of `bench/fidget/sphere.toml`) against the batch evaluator
//! alone evaluating the same number of samples, and shading with normals
//! per hit pixel per core.
//!
//! `cargo run --release -p sdfray-render --example engine_costs -- [SIZE [RUNS]]`
//!
//! SIZE × SIZE pixels (default 1024), RUNS timed runs of each part after an
//! untimed one (default 7), taken by turns; the medians are printed (and the
//! minima in brackets). Every part runs on rayon's thread pool
//! (`RAYON_NUM_THREADS` sets its size). Each part is timed twice: by the
//! wall clock, and (on Linux) by the CPU time of all the process's threads
//! (`/proc/self/task/*/schedstat`), which other work on a loaded machine
//! inflates far less; "per core" figures are CPU times (or, without
//! `/proc`, wall times times the thread count) over the hit pixels. The
//! ratio of the CPU times is the one to compare on a shared machine.
//!
//! 1. **trace**: `trace_image` with the default settings (spatial pruning
//!    on), `sphere`, `t_max = 102`: every evaluation the tracer makes (its
//!    samples, `RayResult::evals` summed) and the whole time of the call.
//! 2. **batch**: the batch evaluator alone, in parallel over the same
//!    threads, evaluating as many samples in batches of the tracer's packet
//!    width, at points taken along the image's rays (written once, before
//!    the clock starts, into a per-thread buffer that is cycled through),
//!    repeated for 200 ms and divided by the repetitions.
//! 3. **floor**: what any tracer writing today's output does per ray
//!    without sampling: the image-sized result array, each pixel's ray
//!    (`pixel_ray`), its clipping to the shape's bounds (`ray_clipper`) and
//!    its result written, in parallel over rows; no tile hierarchy, no
//!    evaluation.
//! 4. **shade**: `render` with dual-number normals, no shadows, no ambient
//!    occlusion (the scene file's settings) and pruning off, so that the
//!    shading stage computes the normals itself (`shade_ms` of the
//!    statistics): shading + normals. With pruning on (the default
//!    pipeline), the tracer hands the gradients to shading and `shade_ms`
//!    is shading alone; both are printed.

use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::BatchEvaluator;
use sdfray_render::{render, RenderOptions, Shading};
use sdfray_shape::Shape;
use sdfray_tape::Tape;
use sdfray_trace::{trace_image, Camera, Method, NormalMethod, Projection, Settings};
use std::time::Instant;

/// CPU time of every thread of this process so far, in milliseconds
/// (`None` where `/proc` does not give it).
fn cpu_ms() -> Option<f64> {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        ns += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-6)
}

/// Wall and CPU milliseconds of `f` (CPU: wall times `threads` without `/proc`).
fn timed<T>(threads: usize, f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, start) = (cpu_ms(), Instant::now());
    let out = f();
    let wall = start.elapsed().as_secs_f64() * 1e3;
    let cpu = match (c0, cpu_ms()) {
        (Some(a), Some(b)) => b - a,
        _ => wall * threads as f64,
    };
    (out, wall, cpu)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let size: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1024);
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(7).max(1);
    let threads = rayon::current_num_threads();

    // bench/fidget/sphere.toml: a unit sphere seen from 100 units away with
    // the field of view that covers [-1, 1]².
    let shape = Shape::sphere(1.0).expect("sphere");
    let tape = Tape::new(&shape).expect("compiles");
    let camera = Camera {
        position: Vec3::new(0.0, 0.0, 100.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov: 1.14576,
        projection: Projection::Perspective,
    };
    let frame = camera.frame(size, size).expect("frame");
    let settings = Settings {
        method: Method::Sphere,
        t_max: 102.0,
        ..Settings::default()
    };

    // 1. The tracer, once untimed: its evaluation count.
    let rays = trace_image(&tape, &frame, &settings, None).expect("traces");
    let samples: u64 = rays.iter().map(|r| u64::from(r.evals)).sum();
    let hits = rays
        .iter()
        .filter(|r| r.outcome == sdfray_trace::Outcome::Hit)
        .count();

    // 2. The batch evaluator's points: along the image's rays, across the
    // sphere's box (t from 98.5 to 101.5), one buffer per thread.
    let width = settings.packet;
    let per_thread = (samples as usize).div_ceil(threads.max(1));
    let buffer = 64 * 1024;
    let points: Vec<[Vec<f32>; 3]> = (0..threads)
        .map(|k| {
            let mut xyz = [Vec::new(), Vec::new(), Vec::new()];
            for j in 0..buffer {
                let i = (j * 7919 + k * 104_729) % (size as usize * size as usize);
                let (o, d) =
                    frame.pixel_ray((i % size as usize) as u32, (i / size as usize) as u32);
                let t = 98.5 + 3.0 * (j % 61) as f32 / 60.0;
                let p = o + d * t;
                xyz[0].push(p.x);
                xyz[1].push(p.y);
                xyz[2].push(p.z);
            }
            xyz
        })
        .collect();
    let batch_run = || {
        let sink: f32 = (0..threads)
            .into_par_iter()
            .map(|k| {
                let mut eval = BatchEvaluator::new(&tape);
                let mut out = vec![0.0f32; width];
                let [xs, ys, zs] = &points[k];
                let (mut done, mut at, mut acc) = (0usize, 0usize, 0.0f32);
                while done < per_thread {
                    let n = width.min(per_thread - done);
                    if at + n > buffer {
                        at = 0;
                    }
                    eval.eval(
                        &xs[at..at + n],
                        &ys[at..at + n],
                        &zs[at..at + n],
                        &mut out[..n],
                    );
                    acc += out[0];
                    at += n;
                    done += n;
                }
                acc
            })
            .sum();
        std::hint::black_box(sink);
    };

    // 3. The floor: rays, clipping and results alone.
    let clipper = sdfray_trace::ray_clipper(&tape, &settings);
    let floor_run = || {
        let mut out = vec![sdfray_trace::RayResult::MISS; size as usize * size as usize];
        out.par_chunks_mut(size as usize)
            .enumerate()
            .for_each(|(y, row)| {
                for (x, r) in row.iter_mut().enumerate() {
                    let (o, d) = frame.pixel_ray(x as u32, y as u32);
                    if let Some((t0, _)) = clipper(o, d, settings.t_min) {
                        r.t = t0;
                        r.iterations = 1;
                    }
                }
            });
        out
    };

    // 4. Shading: the scene file's shading (no shadows, no occlusion).
    let shading = Shading {
        shadows: false,
        ambient_occlusion: false,
        ..Shading::default()
    };
    let options = |prune: bool| RenderOptions {
        settings: Settings {
            prune: if prune {
                settings.prune.clone()
            } else {
                Vec::new()
            },
            ..settings.clone()
        },
        normals: NormalMethod::Dual,
        shading: shading.clone(),
        ..RenderOptions::new(size, size)
    };
    let (unpruned, pruned) = (options(false), options(true));

    // Untimed runs, then the timed ones by turns. Shading is timed inside
    // the render (`shade_ms`, wall); its CPU time is the render's less the
    // trace's CPU time measured alone just before.
    batch_run();
    std::hint::black_box(floor_run());
    render(&shape, &camera, &unpruned).expect("renders");
    let mut t = [(); 5].map(|_| (Vec::new(), Vec::new()));
    for _ in 0..runs {
        let (r, wall, cpu) = timed(threads, || {
            trace_image(&tape, &frame, &settings, None).expect("traces")
        });
        std::hint::black_box(r);
        t[0].0.push(wall);
        t[0].1.push(cpu);
        // Repeated until it has run 200 ms (the CPU clock of other threads
        // moves in scheduler ticks), per run.
        let mut reps = 0u32;
        let ((), wall, cpu) = timed(threads, || {
            let start = Instant::now();
            while reps < 1000 && (reps == 0 || start.elapsed().as_secs_f64() < 0.2) {
                batch_run();
                reps += 1;
            }
        });
        t[1].0.push(wall / f64::from(reps));
        t[1].1.push(cpu / f64::from(reps));
        let (r, wall, cpu) = timed(threads, floor_run);
        std::hint::black_box(r);
        t[4].0.push(wall);
        t[4].1.push(cpu);
        for (k, opts) in [(2, &unpruned), (3, &pruned)] {
            let traced_alone = timed(threads, || {
                sdfray_trace::trace_image_detailed(
                    &tape,
                    &frame,
                    &opts.settings,
                    None,
                    k == 3,
                    &|_| {},
                )
                .expect("traces")
            });
            let (image, _, cpu) =
                timed(threads, || render(&shape, &camera, opts).expect("renders"));
            let stats = &image.stats;
            t[k].0.push(stats.shade_ms);
            // The render's CPU time less its tracing's (taken alone) and the
            // rest of the render (checks, statistics): the trace's share of
            // the render's wall time is the trace's.
            let rest = (stats.time_ms - stats.trace_ms - stats.shade_ms).max(0.0) * threads as f64;
            t[k].1.push((cpu - traced_alone.2 - rest).max(0.0));
        }
    }
    let per_hit = |ms: f64| ms * 1e6 / hits.max(1) as f64;
    let med = |v: &Vec<f64>| median(v.clone());
    println!(
        "sphere {size}x{size}, {threads} threads, {runs} runs (median [min]); \
         {hits} hits, {samples} samples ({:.2} per ray)",
        samples as f64 / rays.len() as f64
    );
    println!("part                          wall ms             CPU ms");
    let names = [
        "trace (sphere, pruning on)",
        "batch evaluator, same count",
        "shading + dual normals",
        "shading, tracer's gradients",
        "floor: rays, clip, results",
    ];
    for (name, (wall, cpu)) in names.iter().zip(&t) {
        println!(
            "{name:<28} {:9.2} [{:8.2}] {:9.2} [{:8.2}]",
            med(wall),
            min(wall),
            med(cpu),
            min(cpu)
        );
    }
    println!(
        "trace / batch: {:.2} by CPU time [{:.2}], {:.2} by wall time (target <= 1.5); \
         batch: {:.3} ns per sample per core",
        med(&t[0].1) / med(&t[1].1),
        min(&t[0].1) / min(&t[1].1),
        med(&t[0].0) / med(&t[1].0),
        med(&t[1].1) * 1e6 / samples.max(1) as f64
    );
    println!(
        "floor (rays, clip, results) / batch: {:.2} by CPU time; trace / floor: {:.2}",
        med(&t[4].1) / med(&t[1].1),
        med(&t[0].1) / med(&t[4].1)
    );
    println!(
        "shading + dual normals: {:.1} ns per hit pixel per core by CPU time [{:.1}], \
         {:.1} by wall time x threads (target <= 20)",
        per_hit(med(&t[2].1)),
        per_hit(min(&t[2].1)),
        per_hit(med(&t[2].0) * threads as f64)
    );
    println!(
        "shading with the tracer's gradients: {:.1} ns per hit pixel per core by CPU time [{:.1}]",
        per_hit(med(&t[3].1)),
        per_hit(min(&t[3].1))
    );
}
