//! The Rust side of `python/bench/bench.py`: the same work as the Python
//! package, without Python, so the two can be compared.
//!
//! ```text
//! cargo run --release -p sdfray-py --example bench_native -- render SCENE --size 512x512 --repeat 5
//! cargo run --release -p sdfray-py --example bench_native -- eval SCENE --points 1000000 --repeat 5
//! ```
//!
//! `render` renders a scene file with exactly the settings
//! `sdfray.load(SCENE).render(width=..., height=...)` uses (the option
//! mapping is the package's own `src/options.rs`, included below) and
//! converts the image to 8-bit sRGB as the package does (`src/convert.rs`).
//! `eval` evaluates the scene's shape at N points uniform in the cube
//! `[-2, 2]³`, stored as three columns, with one `BatchEvaluator` on one
//! thread and with one evaluator per rayon thread over jobs of 16384 points.
//! Each prints the best and median wall time of `--repeat` runs as JSON.

#[path = "../src/convert.rs"]
mod convert;
#[path = "../src/options.rs"]
#[allow(dead_code)]
mod options;

use rayon::prelude::*;
use sdfray_eval::BatchEvaluator;
use sdfray_tape::Tape;
use std::time::Instant;

fn usage() -> ! {
    eprintln!(
        "usage: bench_native render SCENE [--size WxH] [--repeat N]\n       bench_native eval SCENE [--points N] [--repeat N]"
    );
    std::process::exit(2)
}

fn flag<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

/// Best and median of `times` (milliseconds).
fn summary(times: &mut [f64]) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    (times[0], times[times.len() / 2])
}

/// Deterministic points uniform in `[-2, 2]³`, as columns.
fn points(n: usize) -> [Vec<f32>; 3] {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0
    };
    let mut cols = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for _ in 0..n {
        for c in cols.iter_mut() {
            c.push(next());
        }
    }
    cols
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mode, scene_path) = match (args.first(), args.get(1)) {
        (Some(m), Some(s)) => (m.as_str(), s.as_str()),
        _ => usage(),
    };
    let repeat: usize =
        flag(&args, "--repeat").map_or(5, |r| r.parse().unwrap_or_else(|_| usage()));
    let scene = sdfray_scene::load(scene_path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    match mode {
        "render" => {
            let size = flag(&args, "--size").map(|s| {
                let (w, h) = s.split_once('x').unwrap_or_else(|| usage());
                (
                    w.parse().unwrap_or_else(|_| usage()),
                    h.parse().unwrap_or_else(|_| usage()),
                )
            });
            let opts = options::scene_render_options(&scene, size).unwrap_or_else(|e| {
                eprintln!("{e}");
                std::process::exit(1)
            });
            let camera = options::scene_camera(&scene);
            let mut times = Vec::new();
            let mut evals = 0;
            for _ in 0..repeat {
                let start = Instant::now();
                let image = sdfray_render::render(&scene.shape, &camera, &opts).expect("render");
                // The 8-bit image the Python package returns as `Image.rgb`.
                std::hint::black_box(convert::srgb8(&image.rgb));
                times.push(start.elapsed().as_secs_f64() * 1e3);
                evals = image.stats.evals.sum;
            }
            let (best, median) = summary(&mut times);
            println!(
                "{{\"mode\": \"render\", \"width\": {}, \"height\": {}, \"threads\": {}, \"evals\": {evals}, \"best_ms\": {best:.3}, \"median_ms\": {median:.3}}}",
                opts.width,
                opts.height,
                rayon::current_num_threads()
            );
        }
        "eval" => {
            let n: usize = flag(&args, "--points")
                .map_or(1_000_000, |p| p.parse().unwrap_or_else(|_| usage()));
            let tape = Tape::new(&scene.shape).expect("compile");
            let [xs, ys, zs] = points(n);
            // Written once before timing, as the caller's `out=` array would be.
            let mut out = vec![0.0f32; n];
            let mut one = Vec::new();
            let mut ev = BatchEvaluator::new(&tape);
            for _ in 0..repeat {
                let start = Instant::now();
                ev.eval(&xs, &ys, &zs, &mut out);
                one.push(start.elapsed().as_secs_f64() * 1e3);
            }
            // The same points as rows (x, y, z per point), float32 and float64:
            // the Rust entry points a caller with interleaved data uses.
            let rows32: Vec<f32> = (0..n).flat_map(|i| [xs[i], ys[i], zs[i]]).collect();
            let rows64: Vec<f64> = rows32.iter().map(|&v| v as f64).collect();
            let (mut r32, mut r64) = (Vec::new(), Vec::new());
            for _ in 0..repeat {
                let start = Instant::now();
                ev.eval_interleaved(&rows32, &mut out).expect("no NaN");
                r32.push(start.elapsed().as_secs_f64() * 1e3);
                let start = Instant::now();
                ev.eval_interleaved(&rows64, &mut out).expect("no NaN");
                r64.push(start.elapsed().as_secs_f64() * 1e3);
            }
            let (r32_best, r32_median) = summary(&mut r32);
            let (r64_best, r64_median) = summary(&mut r64);
            const JOB: usize = 1 << 14;
            let mut all = Vec::new();
            for _ in 0..repeat {
                let start = Instant::now();
                out.par_chunks_mut(JOB).enumerate().for_each_init(
                    || BatchEvaluator::new(&tape),
                    |ev, (job, o)| {
                        let r = job * JOB..job * JOB + o.len();
                        ev.eval(&xs[r.clone()], &ys[r.clone()], &zs[r], o);
                    },
                );
                all.push(start.elapsed().as_secs_f64() * 1e3);
            }
            let (one_best, one_median) = summary(&mut one);
            let (all_best, all_median) = summary(&mut all);
            let checksum: f64 = out.iter().map(|&v| v as f64).sum();
            println!(
                "{{\"mode\": \"eval\", \"points\": {n}, \"tape_len\": {}, \"threads\": {}, \"single_best_ms\": {one_best:.3}, \"single_median_ms\": {one_median:.3}, \"parallel_best_ms\": {all_best:.3}, \"parallel_median_ms\": {all_median:.3}, \"rows_f32_best_ms\": {r32_best:.3}, \"rows_f32_median_ms\": {r32_median:.3}, \"rows_f64_best_ms\": {r64_best:.3}, \"rows_f64_median_ms\": {r64_median:.3}, \"checksum\": {checksum:.6e}}}",
                tape.len(),
                rayon::current_num_threads()
            );
        }
        _ => usage(),
    }
}
