//! Evaluations per ray of the relaxed tracers against `sphere`, as
//! `sdfray bench` traces them (each scene's own settings, its camera at
//! SIZE × SIZE, the packet engine with pruning), and optionally their
//! tracing time, interleaved.
//!
//! `cargo run --release -p sdfray-trace --example relaxed_steps -- SIZE [--time N] SCENE…`
//!
//! For each scene: mean evaluations per ray, the ratio to `sphere`, hits and
//! exhausted rays of `sphere`, `relaxed`, `accelerated` and `auto-relaxed`.
//! With `--time N`, each scene is then traced N times by `accelerated` and
//! `auto-relaxed` in turn (alternating, after one untimed run each), and the
//! median times and their ratio are printed.

use sdfray_tape::Tape;
use sdfray_trace::{trace_image, Method, Summary};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let size: u32 = args
        .next()
        .and_then(|s| s.parse().ok())
        .expect("usage: relaxed_steps SIZE [--time N] SCENE…");
    let mut repeats = 0usize;
    let mut paths = Vec::new();
    while let Some(a) = args.next() {
        if a == "--time" {
            repeats = args.next().and_then(|s| s.parse().ok()).expect("--time N");
        } else {
            paths.push(a);
        }
    }
    let methods = [
        Method::Sphere,
        Method::Relaxed,
        Method::Accelerated,
        Method::AutoRelaxed,
    ];
    for path in &paths {
        let scene = sdfray_scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        let tape = Tape::new(&scene.shape).expect("compiles");
        let camera = scene.camera.to_trace().expect("camera");
        let frame = camera.frame(size, size).expect("frame");
        let settings = |m: Method| {
            let render = scene.render.with_method(m);
            (render.trace_settings().expect("settings"), render.cone_tile)
        };
        let mut sphere_mean = f64::NAN;
        for &m in &methods {
            let (s, cone) = settings(m);
            let rays = trace_image(&tape, &frame, &s, cone).expect("traces");
            let sum = Summary::of(&rays);
            let mean = sum.mean_evals();
            if m == Method::Sphere {
                sphere_mean = mean;
            }
            println!(
                "{path} {size}x{size} {:<13} {mean:8.3} evals/ray  {:.4} of sphere  {} hits  {} exhausted",
                m.name(),
                mean / sphere_mean,
                sum.hits,
                sum.exhausted
            );
        }
        if repeats > 0 {
            let timed = [Method::Accelerated, Method::AutoRelaxed];
            let mut times = [Vec::new(), Vec::new()];
            for round in 0..=repeats {
                for (k, &m) in timed.iter().enumerate() {
                    let (s, cone) = settings(m);
                    let start = Instant::now();
                    let rays = trace_image(&tape, &frame, &s, cone).expect("traces");
                    let secs = start.elapsed().as_secs_f64();
                    std::hint::black_box(rays);
                    if round > 0 {
                        times[k].push(secs);
                    }
                }
            }
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            let (a, b) = (median(&mut times[0]), median(&mut times[1]));
            println!(
                "{path} {size}x{size} time, median of {repeats}: accelerated {:.2} ms, auto-relaxed {:.2} ms, auto-relaxed / accelerated {:.3}",
                a * 1e3,
                b * 1e3,
                b / a
            );
        }
    }
}
