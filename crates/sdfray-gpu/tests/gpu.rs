//! The GPU against the CPU, on whatever adapter wgpu finds (Mesa's lavapipe
//! in CI). Without an adapter these tests print why and pass, unless
//! `SDFRAY_REQUIRE_GPU=1` is set (CI sets it): then they fail.
//!
//! Tolerances (f32 on both sides; the GPU may fuse multiply-adds and uses
//! its own `sin`, `cos`, `exp`, `log`, `pow` where the CPU uses polynomial
//! `sin`/`cos` and libm):
//! - field values within `1e-5·(1 + |f|)` (`2e-4` with transcendental
//!   functions) except near discontinuities of `floor`, `mod` and the
//!   comparisons (at most 0.5% of points);
//! - hit masks equal on at least 99.9% of pixels, depths of pixels that hit
//!   on both within `ε(t)`, a sphere's depths within 1e-3 of the analytic
//!   ones.

use glam::Vec3;
use sdfray_eval::{GradientEvaluator, ScalarEvaluator};
use sdfray_gpu::{Gpu, GpuError, GPU_METHODS};
use sdfray_shape::Shape;
use sdfray_tape::Tape;
use sdfray_trace::{Camera, Method, Outcome, Settings};
use std::path::Path;
use std::sync::OnceLock;

fn gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Result<Gpu, GpuError>> = OnceLock::new();
    match GPU.get_or_init(Gpu::new) {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("SDFRAY_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("SDFRAY_REQUIRE_GPU=1, but: {e}");
            }
            eprintln!("skipped: {e} (SDFRAY_REQUIRE_GPU=1 makes this a failure)");
            None
        }
    }
}

/// Deterministic points in `[-r, r]³`.
fn points(n: usize, r: f32) -> Vec<Vec3> {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    (0..n)
        .map(|_| Vec3::new(next(), next(), next()) * r)
        .collect()
}

fn suite_scene(name: &str) -> sdfray_scene::LoadedScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/suite")
        .join(name);
    sdfray_scene::load(&path).unwrap()
}

/// Values and gradients of `shape` on the GPU against the scalar and
/// gradient evaluators; returns the fraction of points within tolerance.
fn agreement(gpu: &Gpu, shape: &Shape, tol: f32, r: f32) -> (f64, f64) {
    let tape = Tape::new(shape).unwrap();
    let pts = points(4096, r);
    let (values, grads) = gpu.eval_points(&tape, &pts).unwrap();
    let mut scalar = ScalarEvaluator::new(&tape);
    let mut gradient = GradientEvaluator::new(&tape);
    let (mut ok, mut gok, mut total) = (0, 0, 0);
    for ((p, v), g) in pts.iter().zip(&values).zip(&grads) {
        let want = scalar.eval(p.x, p.y, p.z);
        if !want.is_finite() {
            continue;
        }
        total += 1;
        if (v - want).abs() <= tol * (1.0 + want.abs()) {
            ok += 1;
        }
        let (_, want_g) = gradient.eval(*p);
        if (*g - want_g).length() <= 10.0 * tol * (1.0 + want_g.length()) {
            gok += 1;
        }
    }
    (ok as f64 / total as f64, gok as f64 / total as f64)
}

#[test]
fn values_and_gradients_match_the_cpu_on_every_primitive() {
    let Some(gpu) = gpu() else { return };
    let shape = suite_scene("primitives.toml").shape;
    let (v, g) = agreement(gpu, &shape, 1e-5, 4.0);
    assert!(v >= 0.999 && g >= 0.995, "values {v}, gradients {g}");
}

#[test]
fn values_match_the_cpu_on_expressions_of_every_math_op() {
    let Some(gpu) = gpu() else { return };
    // Smooth ops: only rounding and the GPU's transcendental functions differ.
    for (text, tol) in [
        ("sqrt(x*x + y*y + z*z) - 1", 1e-5),
        ("sin(3*x)*cos(2*y) + sin(z) - 0.2", 2e-4),
        ("exp(x*0.5) + ln(y*y + 1) - tan(z*0.3) - 1", 2e-4),
        (
            "asin(0.5*sin(x)) + acos(0.4*cos(y)) + atan(z) + atan2(y, x) - 2",
            2e-4,
        ),
        ("pow(abs(x) + 0.5, 1.5) + pow(y, 2) + pow(z, 3) - 1", 2e-4),
        (
            "abs(x) - abs(y) + max(z, x) - min(y, z) + square(x) - 1",
            1e-5,
        ),
        ("-x / (y*y + 1) - 0.5", 1e-5),
    ] {
        let shape = sdfray_shape::expr::parse(text).unwrap();
        let (v, _) = agreement(gpu, &shape, tol, 2.0);
        assert!(v >= 0.999, "{text}: {v}");
    }
    // Discontinuous ops: a jump lies between the two roundings at a few points.
    for text in [
        "floor(x*2) + mod(y, 0.7) - 0.3",
        "(x < y) + (x > z) + (x <= 0.3) + (y >= 0.1) + (x == x) - 1.5",
    ] {
        let shape = sdfray_shape::expr::parse(text).unwrap();
        let (v, _) = agreement(gpu, &shape, 1e-5, 2.0);
        assert!(v >= 0.995, "{text}: {v}");
    }
}

/// Hit-mask agreement and the largest depth difference (in units of the
/// hit tolerance ε(t)) between CPU and GPU renders of a suite scene.
fn compare(gpu: &Gpu, scene: &str, method: Method, size: u32) -> (f64, f32, f64) {
    let scene = suite_scene(scene);
    let tape = Tape::new(&scene.shape).unwrap();
    let c = &scene.camera;
    let camera = Camera {
        position: Vec3::from(c.position),
        look_at: Vec3::from(c.look_at),
        up: Vec3::from(c.up_vector()),
        fov: c.fov,
        projection: sdfray_trace::Projection::Perspective,
    };
    let frame = camera.frame(size, size).unwrap();
    let settings = Settings {
        method,
        max_steps: scene.render.max_steps,
        t_max: scene.render.t_max,
        prune: Vec::new(),
        ..Settings::default()
    };
    let cpu = sdfray_trace::trace_image(&tape, &frame, &settings, None).unwrap();
    let on_gpu = gpu.trace_image(&tape, &frame, &settings, false).unwrap();
    let agree = sdfray_trace::hit_agreement(&cpu, &on_gpu.rays);
    let mut worst: f32 = 0.0;
    let mut same_evals = 0;
    for (a, b) in cpu.iter().zip(&on_gpu.rays) {
        if a.outcome == Outcome::Hit && b.outcome == Outcome::Hit {
            let eps = settings.eps + settings.eps_rel * a.t;
            worst = worst.max((a.t - b.t).abs() / eps);
        }
        same_evals += usize::from(a.evals == b.evals);
    }
    (agree, worst, same_evals as f64 / cpu.len() as f64)
}

#[test]
fn suite_scenes_match_the_cpu_with_every_gpu_tracer() {
    let Some(gpu) = gpu() else { return };
    for scene in ["primitives.toml", "grazing-plane.toml", "twisted-bent.toml"] {
        for method in GPU_METHODS.into_iter().filter(|&m| m != Method::Segment) {
            let (agree, worst, evals) = compare(gpu, scene, method, 64);
            eprintln!(
                "{scene} {}: hit masks {:.4}%, depth ≤ {worst:.3} ε, same evaluation count on {:.1}%",
                method.name(),
                agree * 100.0,
                evals * 100.0
            );
            assert!(agree >= 0.999, "{scene} {}: {agree}", method.name());
            assert!(worst <= 1.0, "{scene} {}: {worst} ε", method.name());
            assert!(evals >= 0.99, "{scene} {}: {evals}", method.name());
        }
    }
}

#[test]
fn a_sphere_has_its_analytic_depths_and_normals() {
    let Some(gpu) = gpu() else { return };
    let tape = Tape::new(&Shape::sphere(1.0).unwrap()).unwrap();
    let cam = Camera::default();
    let frame = cam.frame(64, 48).unwrap();
    let settings = Settings {
        method: Method::Sphere,
        eps: 1e-5,
        prune: Vec::new(),
        ..Settings::default()
    };
    let traced = gpu.trace_image(&tape, &frame, &settings, true).unwrap();
    let grads = traced.gradients.unwrap();
    let mut hits = 0;
    for y in 0..48 {
        for x in 0..64 {
            let (o, d) = frame.pixel_ray(x, y);
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            let i = (y * 64 + x) as usize;
            let r = traced.rays[i];
            if disc > 1e-3 {
                let t = -b - disc.sqrt();
                assert_eq!(r.outcome, Outcome::Hit, "pixel {x},{y}");
                assert!((r.t - t).abs() < 1e-3, "pixel {x},{y}: {} vs {t}", r.t);
                let n = grads[i].normalize();
                assert!((n - (o + d * t)).length() < 1e-3, "pixel {x},{y}: {n}");
                hits += 1;
            } else if disc < -1e-3 {
                assert_eq!(r.outcome, Outcome::Miss, "pixel {x},{y}");
                assert_eq!(r.t, f32::INFINITY);
            }
        }
    }
    assert!(hits > 300, "{hits}");
}

#[test]
fn unsupported_work_is_refused_by_name_before_any_tracing() {
    let Some(gpu) = gpu() else { return };
    let frame = Camera::default().frame(8, 8).unwrap();
    // On a driver that caps shader loops (llvmpipe), a trace one round of
    // which may run past the cap is refused, naming it, rather than cut
    // short: segment tracing through a set of 6,000 skeletons (every
    // sample walking the set, and each bound walking it twice).
    if let Some(cap) = gpu.loop_cap() {
        let tape = Tape::new(&small_blob_set(6000)).unwrap();
        let settings = Settings {
            method: Method::Segment,
            ..Settings::default()
        };
        assert!(sdfray_gpu::round_bound(&tape, Method::Segment) > cap);
        let e = gpu
            .trace_image(&tape, &frame, &settings, false)
            .unwrap_err();
        assert!(
            matches!(e, GpuError::Limits(_))
                && e.to_string()
                    .contains(&format!("ends shader loops after {cap} iterations"))
                && e.to_string().contains("cannot be split into dispatches"),
            "{e}"
        );
        assert_eq!(gpu.check_trace(&tape, &settings).unwrap_err(), e);
        // The cone pre-pass marches a tile's cone in one invocation: over
        // the cap, it is refused too, naming it.
        let settings = Settings {
            method: Method::Sphere,
            lipschitz: Some(4.0),
            ..Settings::default()
        };
        let e = gpu
            .trace_image_with_cone(&tape, &frame, &settings, Some(8), false)
            .unwrap_err();
        assert!(
            matches!(e, GpuError::Limits(_)) && e.to_string().contains("cone pre-pass"),
            "{e}"
        );
    }
    // Fields without a finite global bound: only segment tracing and
    // march-bisect take them.
    let colonnade = suite_scene("colonnade.toml");
    let tape = Tape::new(&colonnade.shape).unwrap();
    assert!(!tape.lipschitz().is_finite());
    for method in GPU_METHODS
        .into_iter()
        .filter(|&m| !matches!(m, Method::Segment | Method::MarchBisect))
    {
        let settings = Settings {
            method,
            ..Settings::default()
        };
        let e = gpu
            .trace_image(&tape, &frame, &settings, false)
            .unwrap_err();
        assert!(
            e.to_string().contains("no finite global Lipschitz bound")
                && e.to_string().contains("--method segment"),
            "{e}"
        );
    }
}

/// What segment tracing on the GPU reports against the CPU for one scene
/// (the fields not asserted on are printed, `{:?}`, as the test's report).
#[derive(Debug)]
#[allow(dead_code)]
struct SegmentAgreement {
    /// Hit masks equal.
    mask: f64,
    /// Largest depth difference of pixels hit on both, in units of ε(t).
    depth: f32,
    /// Pixels hit on both whose depths are within 4·ε(t).
    depth_close: f64,
    /// Outcomes (hit, miss, exhausted, invalid) equal.
    outcome: f64,
    /// Certified flags equal.
    certified: f64,
    /// Evaluation counts equal.
    evals: f64,
    /// Pixels hit on both.
    hits: usize,
    /// Invalid and uncertified rays, CPU then GPU.
    invalid: (usize, usize),
    uncertified: (usize, usize),
    /// Bound evaluations in all, CPU then GPU.
    bound_evals: (u64, u64),
}

fn segment_agreement(gpu: &Gpu, path: &Path, size: u32) -> SegmentAgreement {
    let settings = Settings {
        method: Method::Segment,
        ..Settings::default()
    };
    trace_agreement(gpu, path, size, settings).0
}

/// The agreement of a GPU trace of the scene at `path` with the CPU's, with
/// `settings` (their step cap and far end from the scene), and how many rays
/// have the same iterations, refine and bound evaluation counts (a fraction).
fn trace_agreement(
    gpu: &Gpu,
    path: &Path,
    size: u32,
    settings: Settings,
) -> (SegmentAgreement, f64) {
    trace_agreement_with_cone(gpu, path, size, settings, None, None)
}

/// [`trace_agreement`] with the cone pre-pass on both sides where
/// `cone_tile` is given, with `tracer` (prepared for the scene's tape and
/// the method) where given.
fn trace_agreement_with_cone(
    gpu: &Gpu,
    path: &Path,
    size: u32,
    settings: Settings,
    cone_tile: Option<u32>,
    tracer: Option<&sdfray_gpu::PreparedTracer>,
) -> (SegmentAgreement, f64) {
    let scene = sdfray_scene::load(path).unwrap();
    let tape = Tape::new(&scene.shape).unwrap();
    let camera = scene.camera.to_trace().unwrap();
    let frame = camera.frame(size, size).unwrap();
    let settings = Settings {
        max_steps: scene.render.max_steps,
        t_max: scene.render.t_max,
        prune: Vec::new(),
        ..settings
    };
    let cpu = sdfray_trace::trace_image(&tape, &frame, &settings, cone_tile).unwrap();
    let on_gpu = match tracer {
        Some(t) => t.trace_image_with_cone(&frame, &settings, cone_tile, false),
        None => gpu.trace_image_with_cone(&tape, &frame, &settings, cone_tile, false),
    }
    .unwrap();
    let n = cpu.len() as f64;
    let frac = |f: &dyn Fn(&sdfray_trace::RayResult, &sdfray_trace::RayResult) -> bool| {
        cpu.iter()
            .zip(&on_gpu.rays)
            .filter(|(a, b)| f(a, b))
            .count() as f64
            / n
    };
    let mut depth: f32 = 0.0;
    let (mut both, mut close) = (0, 0);
    for (a, b) in cpu.iter().zip(&on_gpu.rays) {
        if a.outcome == Outcome::Hit && b.outcome == Outcome::Hit {
            let d = (a.t - b.t).abs() / (settings.eps + settings.eps_rel * a.t);
            depth = depth.max(d);
            both += 1;
            close += usize::from(d <= 4.0);
        }
    }
    let count = |rays: &[sdfray_trace::RayResult], f: &dyn Fn(&sdfray_trace::RayResult) -> bool| {
        rays.iter().filter(|r| f(r)).count()
    };
    let invalid = |r: &sdfray_trace::RayResult| r.outcome == Outcome::Invalid;
    let uncertified = |r: &sdfray_trace::RayResult| !r.certified;
    let counts = frac(&|a, b| {
        (a.iterations, a.refine_evals, a.bound_evals)
            == (b.iterations, b.refine_evals, b.bound_evals)
    });
    let agreement = SegmentAgreement {
        mask: sdfray_trace::hit_agreement(&cpu, &on_gpu.rays),
        depth,
        depth_close: close as f64 / both.max(1) as f64,
        outcome: frac(&|a, b| a.outcome == b.outcome),
        certified: frac(&|a, b| a.certified == b.certified),
        evals: frac(&|a, b| a.evals == b.evals),
        hits: both,
        invalid: (count(&cpu, &invalid), count(&on_gpu.rays, &invalid)),
        uncertified: (count(&cpu, &uncertified), count(&on_gpu.rays, &uncertified)),
        bound_evals: (
            cpu.iter().map(|r| u64::from(r.bound_evals)).sum(),
            on_gpu.rays.iter().map(|r| u64::from(r.bound_evals)).sum(),
        ),
    };
    (agreement, counts)
}

#[test]
fn march_bisect_matches_the_cpu_step_for_step() {
    let Some(gpu) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // With a global bound (crossings are roots) and without one (a local
    // bound over the bracket proves them continuous: bound evaluations);
    // the step from the range and the step cap, and a fixed step.
    let mut tested_unbounded = false;
    for (file, march_step) in [
        ("scenes/suite/primitives.toml", 0.0),
        ("scenes/suite/twisted-bent.toml", 0.0),
        ("scenes/suite/grazing-plane.toml", 0.05),
        ("scenes/suite/gyroid-sphere.toml", 0.0),
        ("bench/fidget/tanglecube.toml", 0.02),
    ] {
        let settings = Settings {
            method: Method::MarchBisect,
            march_step,
            ..Settings::default()
        };
        let (a, counts) = trace_agreement(gpu, &root.join(file), 48, settings);
        eprintln!("{file} (step {march_step}): {a:?}, same counts on {counts:.4}");
        assert!(a.mask >= 0.999, "{file}: {a:?}");
        assert!(a.depth_close >= 0.999, "{file}: {a:?}");
        assert!(a.outcome >= 0.999, "{file}: {a:?}");
        // The march's samples are fixed by the ray alone; only a crossing's
        // bisection could end one sample apart where rounding (a fused
        // multiply-add) moves a midpoint. Measured on lavapipe: equal on
        // every pixel of these five.
        assert!(a.evals >= 0.999, "{file}: {a:?}");
        assert!(counts >= 0.999, "{file}: {counts}");
        // Without a global bound every crossing is proven continuous by a
        // local bound (one bound evaluation per hit).
        let scene = sdfray_scene::load(root.join(file)).unwrap();
        let unbounded = !Tape::new(&scene.shape).unwrap().lipschitz().is_finite();
        assert_eq!(a.bound_evals.1 > 0, unbounded, "{file}: {a:?}");
        assert_eq!(a.bound_evals.0, a.bound_evals.1, "{file}: {a:?}");
        tested_unbounded |= unbounded;
    }
    assert!(
        tested_unbounded,
        "no scene without a global bound was traced"
    );
}

#[test]
fn refiners_match_the_cpu_with_every_gpu_tracer() {
    let Some(gpu) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sphere_family = [
        Method::Sphere,
        Method::SpherePlanar,
        Method::Relaxed,
        Method::Accelerated,
        Method::AutoRelaxed,
        Method::MarchBisect,
    ];
    // Small tapes for segment tracing (lavapipe compiles its interval code
    // slowly); `tanglecube.vm` has no global bound, so crossings the
    // bracket refiners refine are proven continuous by a local bound.
    let scenes: [(&str, &[Method]); 3] = [
        ("scenes/suite/primitives.toml", &sphere_family),
        ("scenes/suite/grazing-plane.toml", &[Method::Segment]),
        (
            "bench/fidget/tanglecube.toml",
            &[Method::Segment, Method::MarchBisect],
        ),
    ];
    for (file, methods) in scenes {
        let tape = Tape::new(&sdfray_scene::load(root.join(file)).unwrap().shape).unwrap();
        for &method in methods {
            // One compilation for the five refiners (a setting of the pass).
            let tracer = gpu.prepare(&tape, method).unwrap();
            for refiner in sdfray_trace::Refiner::ALL {
                let settings = Settings {
                    method,
                    refine: Some(refiner),
                    march_step: if method == Method::MarchBisect {
                        0.02
                    } else {
                        0.0
                    },
                    ..Settings::default()
                };
                let (a, counts) = trace_agreement_with_cone(
                    gpu,
                    &root.join(file),
                    32,
                    settings,
                    None,
                    Some(&tracer),
                );
                let what = format!("{file} {} {}", method.name(), refiner.name());
                eprintln!("{what}: {a:?}, same counts on {counts:.4}");
                assert!(a.hits > 50, "{what}: {a:?}");
                assert!(a.mask >= 0.999, "{what}: {a:?}");
                assert!(a.depth_close >= 0.999, "{what}: {a:?}");
                assert!(a.outcome >= 0.999, "{what}: {a:?}");
                // Regula falsi and ITP interpolate with `a·F(b) − b·F(a)`,
                // which the GPU may fuse: a sample then lands an ulp apart
                // and the refinement may take one sample more or less.
                assert!(a.evals >= 0.98, "{what}: {a:?}");
                assert!(counts >= 0.98, "{what}: {counts}");
            }
        }
    }
}

#[test]
fn the_cone_pre_pass_matches_the_cpu_with_every_gpu_tracer() {
    let Some(gpu) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let primitives = root.join("scenes/suite/primitives.toml");
    // Whole and partial tiles; a tile of 16 has 4 pixels per invocation.
    for (method, size, tile) in [
        (Method::Sphere, 48, 8),
        (Method::SpherePlanar, 45, 4),
        (Method::Relaxed, 45, 16),
        (Method::Accelerated, 48, 8),
        (Method::AutoRelaxed, 48, 8),
        (Method::MarchBisect, 48, 8),
    ] {
        let settings = Settings {
            method,
            ..Settings::default()
        };
        let (a, counts) =
            trace_agreement_with_cone(gpu, &primitives, size, settings.clone(), Some(tile), None);
        let what = format!("primitives {} {size}² tile {tile}", method.name());
        eprintln!("{what}: {a:?}, same counts on {counts:.4}");
        assert!(a.hits > 100, "{what}: {a:?}");
        assert!(a.mask >= 0.999, "{what}: {a:?}");
        assert!(a.depth_close >= 0.999, "{what}: {a:?}");
        assert!(a.outcome >= 0.999, "{what}: {a:?}");
        // The same starts and each tile's evaluations shared out the same
        // way: the counts are the CPU's (those of the cone included).
        assert!(a.evals >= 0.99, "{what}: {a:?}");
        assert!(counts >= 0.99, "{what}: {counts}");
    }
    // Segment tracing (a small tape: lavapipe compiles its interval code
    // slowly), with a refiner too.
    for refine in [None, Some(sdfray_trace::Refiner::Itp)] {
        let settings = Settings {
            method: Method::Segment,
            refine,
            ..Settings::default()
        };
        let file = root.join("scenes/suite/grazing-plane.toml");
        let (a, counts) = trace_agreement_with_cone(gpu, &file, 40, settings, Some(8), None);
        eprintln!("grazing-plane segment {refine:?} tile 8: {a:?}, same counts on {counts:.4}");
        assert!(a.mask >= 0.999 && a.depth_close >= 0.999, "{a:?}");
        assert!(a.evals >= 0.98 && counts >= 0.98, "{a:?} {counts}");
    }
    // The pre-pass moves the starts: fewer iterations than without it, the
    // same hits; split into dispatches (with a refiner too), the same
    // results bit for bit.
    let scene = sdfray_scene::load(&primitives).unwrap();
    let tape = Tape::new(&scene.shape).unwrap();
    let frame = scene.camera.to_trace().unwrap().frame(32, 32).unwrap();
    let settings = Settings {
        method: Method::Sphere,
        refine: Some(sdfray_trace::Refiner::Newton),
        max_steps: scene.render.max_steps,
        t_max: scene.render.t_max,
        prune: Vec::new(),
        ..Settings::default()
    };
    let tracer = gpu.prepare(&tape, Method::Sphere).unwrap();
    let plain = tracer.trace_image(&frame, &settings, true).unwrap();
    let coned = tracer
        .trace_image_with_cone(&frame, &settings, Some(8), true)
        .unwrap();
    let iterations = |t: &sdfray_gpu::GpuTrace| t.rays.iter().map(|r| r.iterations).sum::<u32>();
    assert!(
        iterations(&coned) < iterations(&plain),
        "{} vs {}",
        iterations(&coned),
        iterations(&plain)
    );
    assert!(sdfray_trace::hit_agreement(&coned.rays, &plain.rays) >= 0.999);
    let split = gpu
        .prepare(&tape, Method::Sphere)
        .unwrap()
        .with_rounds_per_dispatch(std::num::NonZeroU32::new(3))
        .trace_image_with_cone(&frame, &settings, Some(8), true)
        .unwrap();
    assert!(split.dispatches > 1);
    for (a, b) in coned.rays.iter().zip(&split.rays) {
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    assert_eq!(coned.gradients, split.gradients);
    // What the CPU's pre-pass refuses, the GPU's refuses with its words.
    let ortho = sdfray_trace::Camera {
        projection: sdfray_trace::Projection::Orthographic { height: 4.0 },
        ..Camera::default()
    };
    let e = gpu
        .trace_image_with_cone(
            &tape,
            &ortho.frame(8, 8).unwrap(),
            &settings,
            Some(8),
            false,
        )
        .unwrap_err();
    assert!(e.to_string().contains("perspective camera"), "{e}");
    let e = gpu
        .trace_image_with_cone(&tape, &frame, &settings, Some(0), false)
        .unwrap_err();
    assert!(
        e.to_string().contains("cone tile must be in 1..=256"),
        "{e}"
    );
}

#[test]
fn segment_tracing_matches_the_cpu_on_the_suite_scenes_and_the_vm_models() {
    let Some(gpu) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Small tapes only: lavapipe compiles the inlined interval code of large
    // ones (primitives.toml, colonnade.vm) too slowly for a test.
    for (file, size) in [
        ("scenes/suite/grazing-plane.toml", 48),
        ("scenes/suite/gyroid-sphere.toml", 48),
        // A `.vm` model without a finite global bound.
        ("bench/fidget/tanglecube.toml", 48),
    ] {
        let a = segment_agreement(gpu, &root.join(file), size);
        eprintln!("{file}: {a:?}");
        assert!(a.mask >= 0.999, "{file}: {a:?}");
        // A ray that grazes a sheet within ε on one side may pass it on the
        // other (the GPU's looser bounds place samples differently) and hit
        // the next one: both are hits by the value test.
        assert!(a.depth_close >= 0.999, "{file}: {a:?}");
        assert!(a.outcome >= 0.999, "{file}: {a:?}");
        assert!(a.certified >= 0.999, "{file}: {a:?}");
    }
}

/// The GPU's segment bounds of `shape` on segments of length up to `len`
/// in `[-r, r]³`: checked against the field sampled along each segment (the
/// range holds every sample, λ every sampled slope) and against the CPU's
/// `IntervalEvaluator` (the same bound up to rounding: the GPU widens its
/// transcendental functions, division and `sqrt` more: `slack` absolute
/// for fields with `sin` and `cos`, which the GPU widens by 2⁻¹⁰). Returns
/// the fraction of segments whose λ is within 1% (plus `slack`) of the CPU's.
fn check_segment_bounds(gpu: &Gpu, name: &str, shape: &Shape, r: f32, slack: f32) -> f64 {
    let tape = Tape::new(shape).unwrap();
    let starts = points(4096, r);
    let dirs = points(4096, 1.0);
    // Short and long segments (one shader compilation per field).
    let ends: Vec<Vec3> = starts
        .iter()
        .zip(&dirs)
        .enumerate()
        .map(|(i, (a, d))| {
            let len = if i % 2 == 0 { 0.01 } else { 0.3 };
            *a + d.normalize_or(Vec3::X) * len * (0.05 + 0.95 * d.x.abs())
        })
        .collect();
    let bounds = gpu.segment_bounds(&tape, &starts, &ends).unwrap();
    let mut scalar = ScalarEvaluator::new(&tape);
    let mut cpu = sdfray_eval::IntervalEvaluator::new(&tape);
    let mut close = 0;
    for ((a, b), g) in starts.iter().zip(&ends).zip(&bounds) {
        let samples: Vec<(f32, f32)> = (0..=32)
            .map(|i| {
                let s = i as f32 / 32.0;
                let p = *a + (*b - *a) * s;
                (s * (*b - *a).length(), scalar.eval(p.x, p.y, p.z))
            })
            .collect();
        for &(_, v) in &samples {
            if v.is_nan() {
                assert!(
                    g.nan,
                    "{name}: NaN on {a} → {b} but the range says none: {g:?}"
                );
                continue;
            }
            let slack = 1e-5 * (1.0 + v.abs());
            assert!(
                g.lo - slack <= v && v <= g.hi + slack,
                "{name}: f = {v} on {a} → {b} outside {g:?}"
            );
        }
        for w in samples.windows(2) {
            let ((s0, v0), (s1, v1)) = (w[0], w[1]);
            if v0.is_finite() && v1.is_finite() {
                let slope = (v1 - v0).abs() / (s1 - s0);
                let slack = 1e-5 * (1.0 + v0.abs().max(v1.abs())) / (s1 - s0);
                assert!(
                    slope <= g.lambda * (1.0 + 1e-4) + slack,
                    "{name}: slope {slope} on {a} → {b} above λ = {}",
                    g.lambda
                );
            }
        }
        let want = cpu.segment_bound(*a, *b);
        let agree = if want.is_finite() {
            g.lambda >= want * (1.0 - 1e-4) - 1e-6 && g.lambda <= want * 1.01 + slack
        } else {
            !g.lambda.is_finite()
        };
        close += usize::from(agree);
    }
    close as f64 / bounds.len() as f64
}

#[test]
fn segment_bounds_hold_on_samples_and_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    // Small tapes: lavapipe compiles the interval code of large ones slowly.
    let mut fields: Vec<(String, Shape, f32)> = vec![(
        "gyroid-sphere.toml".into(),
        suite_scene("gyroid-sphere.toml").shape,
        3.0,
    )];
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tanglecube = sdfray_scene::load(root.join("bench/fidget/tanglecube.toml")).unwrap();
    fields.push(("tanglecube.vm".into(), tanglecube.shape, 1.2));
    // Blob sets: moved (the bound from the point's speed) and of the world
    // point (the segment's exact distance ranges and direction cosines).
    fields.push(("blobs cubic, moved".into(), blob_shapes().remove(0).1, 2.5));
    fields.push(("blobs, 8 skeletons".into(), small_blob_set(8), 2.0));
    fields.push((
        "blobs-1001.json".into(),
        suite_scene("blobs-1001.json").shape,
        8.0,
    ));
    for text in [
        "sin(3*x)*cos(2*y) + sin(z) - 0.2",
        "exp(x*0.5) + ln(y*y + 1) - tan(z*0.3) - 1",
        "asin(0.5*sin(x)) + acos(0.4*cos(y)) + atan(z) + atan2(y, x) - 2",
        "pow(abs(x) + 0.5, 1.5) + pow(y, 2) + pow(z, 3) - 1",
        "abs(x) - abs(y) + max(z, x) - min(y, z) + square(x) - 1",
        "-x / (y*y + 1) - 0.5",
        "floor(x*2) + mod(y, 0.7) - 0.3",
    ] {
        fields.push((
            text.to_string(),
            sdfray_shape::expr::parse(text).unwrap(),
            2.0,
        ));
    }
    for (name, shape, r) in &fields {
        let trig = ["sin", "cos", "gyroid"].iter().any(|f| name.contains(f));
        let close = check_segment_bounds(gpu, name, shape, *r, if trig { 0.05 } else { 1e-6 });
        eprintln!("{name}: λ within 1% of the CPU's on {:.2}%", close * 100.0);
        assert!(close >= 0.99, "{name}: {close}");
    }
}

/// Blob sets of each fall-off over point and segment skeletons, moved and
/// combined with other nodes (so that their gradients chain), 60 skeletons
/// each: a hierarchy of several levels.
fn blob_shapes() -> Vec<(&'static str, Shape)> {
    use sdfray_shape::{Falloff, Skeleton};
    let skeletons: Vec<Skeleton> = points(60, 1.5)
        .into_iter()
        .enumerate()
        .map(|(i, a)| Skeleton {
            a,
            b: if i % 3 == 0 {
                a + Vec3::new(0.4, -0.2, 0.3)
            } else {
                a
            },
            radius: 0.5 + 0.01 * i as f32,
            energy: 1.0 + 0.02 * (i % 7) as f32,
        })
        .collect();
    Falloff::ALL
        .into_iter()
        .map(|f| {
            let set = Shape::blobs(skeletons.clone(), f, 0.4).unwrap();
            let shape = set
                .rotate(Vec3::Y, 20.0)
                .unwrap()
                .translate(Vec3::new(0.1, 0.0, -0.2))
                .unwrap()
                .smooth_union(&Shape::sphere(0.6).unwrap(), 0.2)
                .unwrap();
            (f.name(), shape)
        })
        .collect()
}

#[test]
fn blob_sets_match_the_cpu_in_values_and_gradients() {
    let Some(gpu) = gpu() else { return };
    for (name, shape) in blob_shapes() {
        let (v, g) = agreement(gpu, &shape, 1e-5, 2.5);
        eprintln!("blobs {name}: values {v}, gradients {g}");
        assert!(
            v >= 0.999 && g >= 0.999,
            "{name}: values {v}, gradients {g}"
        );
    }
    let set = suite_scene("blobs-1001.json").shape;
    let (v, g) = agreement(gpu, &set, 1e-5, 8.0);
    eprintln!("blobs-1001: values {v}, gradients {g}");
    assert!(
        v >= 0.999 && g >= 0.999,
        "blobs-1001: values {v}, gradients {g}"
    );
}

/// A set of `n` cubic point and segment skeletons (the first `n` of
/// [`blob_shapes`]' skeletons), unmoved: a set of the world point.
fn small_blob_set(n: usize) -> Shape {
    use sdfray_shape::{Falloff, Skeleton};
    let skeletons: Vec<Skeleton> = points(n, 1.0)
        .into_iter()
        .enumerate()
        .map(|(i, a)| Skeleton {
            a,
            b: if i % 3 == 0 {
                a + Vec3::new(0.4, -0.2, 0.3)
            } else {
                a
            },
            radius: 0.9,
            energy: 1.0,
        })
        .collect();
    Shape::blobs(skeletons, Falloff::Cubic, 0.4).unwrap()
}

/// CPU against GPU traces of `shape` seen by the default camera (`size`²):
/// hit masks, depths of pixels hit on both within 4·ε(t), outcomes and
/// evaluation counts, as fractions of the pixels, and the pixels the CPU hits.
fn blob_trace_agreement(
    gpu: &Gpu,
    shape: &Shape,
    settings: &Settings,
    size: u32,
) -> ([f64; 4], usize) {
    let tape = Tape::new(shape).unwrap();
    let frame = Camera::default().frame(size, size).unwrap();
    let cpu = sdfray_trace::trace_image(&tape, &frame, settings, None).unwrap();
    let on_gpu = gpu.trace_image(&tape, &frame, settings, false).unwrap();
    let n = cpu.len() as f64;
    let (mut both, mut close, mut outcome, mut evals) = (0, 0, 0, 0);
    for (a, b) in cpu.iter().zip(&on_gpu.rays) {
        if a.outcome == Outcome::Hit && b.outcome == Outcome::Hit {
            both += 1;
            close +=
                usize::from((a.t - b.t).abs() <= 4.0 * (settings.eps + settings.eps_rel * a.t));
        }
        outcome += usize::from(a.outcome == b.outcome);
        evals += usize::from(a.evals == b.evals);
    }
    let hits = cpu.iter().filter(|r| r.outcome == Outcome::Hit).count();
    (
        [
            sdfray_trace::hit_agreement(&cpu, &on_gpu.rays),
            if both == 0 {
                1.0
            } else {
                close as f64 / both as f64
            },
            outcome as f64 / n,
            evals as f64 / n,
        ],
        hits,
    )
}

#[test]
fn blob_sets_trace_as_on_the_cpu_with_every_gpu_tracer() {
    let Some(gpu) = gpu() else { return };
    let mut traced = 0;
    // Moved sets of each fall-off united with a sphere (60 skeletons), and
    // small sets of the world point (the segment bound's exact slope).
    let mut shapes: Vec<(String, Shape)> = blob_shapes()
        .into_iter()
        .map(|(n, s)| (n.to_string(), s))
        .collect();
    shapes.push(("8 skeletons".into(), small_blob_set(8)));
    for (name, shape) in &shapes {
        for method in GPU_METHODS {
            // The sets' global bounds (the sum of every skeleton's slope)
            // make sphere tracing crawl: a smaller Lipschitz value, the
            // same on both sides, lets rays hit within the step cap.
            let settings = Settings {
                method,
                max_steps: 256,
                lipschitz: (method != Method::Segment && method != Method::MarchBisect)
                    .then_some(4.0),
                prune: Vec::new(),
                ..Settings::default()
            };
            let ([mask, depth, outcome, evals], hits) =
                blob_trace_agreement(gpu, shape, &settings, 32);
            eprintln!(
                "{name} {}: {hits} CPU hits; hit masks {mask:.4}, depths {depth:.4}, outcomes {outcome:.4}, evaluation counts {evals:.4}",
                method.name()
            );
            assert!(hits >= 32, "{name} {}: {hits} hits", method.name());
            assert!(
                mask >= 0.999 && depth >= 0.999 && outcome >= 0.999,
                "{name} {}",
                method.name()
            );
            // The tracers take the CPU's samples, but a sum of 60 terms
            // rounds differently (fused multiply-adds): segment tracing's
            // looser bounds may then move some samples.
            let want = match method {
                Method::Segment => 0.0,
                _ => 0.99,
            };
            assert!(evals >= want, "{name} {}: {evals}", method.name());
            traced += 1;
        }
    }
    assert_eq!(traced, 28, "{traced} blob traces compared");
    // The suite's 1,001-skeleton set with the scene's settings (on
    // llvmpipe, in several dispatches: its loops would pass the cap in one).
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = root.join("scenes/suite/blobs-1001.json");
    for method in GPU_METHODS {
        // The sphere-tracing family with Lipschitz value 4, as above.
        let settings = Settings {
            method,
            lipschitz: (method != Method::Segment && method != Method::MarchBisect).then_some(4.0),
            ..Settings::default()
        };
        let (a, counts) = trace_agreement(gpu, &path, 48, settings);
        eprintln!(
            "blobs-1001 {}: {a:?}, equal counts {counts:.4}",
            method.name()
        );
        assert!(
            a.mask >= 0.999 && a.depth_close >= 0.999 && a.outcome >= 0.999,
            "{} {a:?}",
            method.name()
        );
        // The tracers take the CPU's samples; segment tracing's looser
        // bounds may move some (see `segment_tracing_matches_the_cpu`).
        if method != Method::Segment {
            assert!(a.evals >= 0.99, "{} {a:?}", method.name());
        }
    }
}

/// A split trace is the trace of one dispatch, bit for bit: every tracer
/// on fields it fits in one dispatch on any driver, in dispatches of 3
/// rounds a ray (the rays' state kept in a buffer between them).
#[test]
fn traces_split_into_dispatches_equal_one_dispatch_bit_for_bit() {
    let Some(gpu) = gpu() else { return };
    let scene = suite_scene("grazing-plane.toml");
    let small = small_blob_set(8);
    let shapes: [(&str, &Shape, Camera, u32); 2] = [
        (
            "grazing-plane",
            &scene.shape,
            scene.camera.to_trace().unwrap(),
            128,
        ),
        ("8 skeletons", &small, Camera::default(), 64),
    ];
    let three = std::num::NonZeroU32::new(3);
    for (name, shape, camera, max_steps) in shapes {
        let frame = camera.frame(24, 24).unwrap();
        let tape = Tape::new(shape).unwrap();
        for method in GPU_METHODS {
            let settings = Settings {
                method,
                max_steps,
                lipschitz: (method != Method::Segment && method != Method::MarchBisect)
                    .then_some(4.0),
                prune: Vec::new(),
                ..Settings::default()
            };
            if let Some(cap) = gpu.loop_cap() {
                assert!(
                    sdfray_gpu::loop_bound(&tape, &settings) <= cap,
                    "{name} {}",
                    method.name()
                );
            }
            let prepared = gpu.prepare(&tape, method).unwrap();
            let one = prepared.trace_image(&frame, &settings, true).unwrap();
            assert_eq!((one.dispatches, one.rounds_per_dispatch), (1, None));
            let split = prepared.with_rounds_per_dispatch(three);
            let many = split.trace_image(&frame, &settings, true).unwrap();
            assert_eq!(
                many.rounds_per_dispatch,
                Some(3),
                "{name} {}",
                method.name()
            );
            let most = one.rays.iter().map(|r| r.evals).max().unwrap();
            assert!(
                many.dispatches > 4 && most > 12,
                "{name} {}: {} dispatches, at most {most} evaluations",
                method.name(),
                many.dispatches
            );
            let key = |r: &sdfray_trace::RayResult| {
                (
                    r.t.to_bits(),
                    r.iterations,
                    r.evals,
                    r.refine_evals,
                    r.bound_evals,
                    r.outcome,
                    r.certified,
                )
            };
            for (i, (a, b)) in one.rays.iter().zip(&many.rays).enumerate() {
                assert_eq!(key(a), key(b), "{name} {} ray {i}", method.name());
            }
            let bits = |g: &Vec<Vec3>| {
                g.iter()
                    .map(|v| v.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                bits(one.gradients.as_ref().unwrap()),
                bits(many.gradients.as_ref().unwrap())
            );
            let hits = one
                .rays
                .iter()
                .filter(|r| r.outcome == Outcome::Hit)
                .count();
            eprintln!(
                "{name} {}: {hits} hits, up to {most} evaluations a ray, {} dispatches",
                method.name(),
                many.dispatches
            );
            assert!(hits >= 50, "{name} {}: {hits} hits", method.name());
        }
    }
}

/// A plane seen along rays parallel to it, 0.01 above, with 10⁶ steps:
/// the CPU runs out of steps after exactly 10⁶; so does the GPU, which on
/// llvmpipe (a cap of 65,535 loop iterations a shader) splits the trace
/// into dispatches. Asked for 10⁶ rounds a dispatch there, the rays meet
/// the cap, which the compute pass finds, and the trace runs again in
/// shorter dispatches until none does.
#[test]
fn a_trace_of_a_million_steps_runs_to_its_end() {
    let Some(gpu) = gpu() else { return };
    let tape = Tape::new(&sdfray_shape::expr::parse("z").unwrap()).unwrap();
    let settings = Settings {
        method: Method::Sphere,
        max_steps: 1_000_000,
        t_max: 1e9,
        ..Settings::default()
    };
    let origins: Vec<Vec3> = (0..16).map(|i| Vec3::new(i as f32, 0.0, 0.01)).collect();
    let dirs = vec![Vec3::X; 16];
    let cpu = sdfray_trace::trace_rays(&tape, &origins, &dirs, &settings).unwrap();
    assert!(cpu
        .iter()
        .all(|r| r.outcome == Outcome::Exhausted && r.iterations == 1_000_000));
    let prepared = gpu.prepare(&tape, Method::Sphere).unwrap();
    let traced = prepared
        .trace_rays(&origins, &dirs, &settings, false)
        .unwrap();
    let key = |r: &sdfray_trace::RayResult| (r.outcome, r.iterations, r.evals, r.t.to_bits());
    for (a, b) in cpu.iter().zip(&traced.rays) {
        assert_eq!(key(a), key(b));
    }
    let Some(cap) = gpu.loop_cap() else { return };
    let split = traced.rounds_per_dispatch.unwrap();
    assert!(
        u64::from(split) * 3 < cap && traced.dispatches >= 1_000_000 / split,
        "{traced:?}"
    );
    let asked = prepared.with_rounds_per_dispatch(std::num::NonZeroU32::new(1_000_000));
    let again = asked.trace_rays(&origins, &dirs, &settings, false).unwrap();
    let rounds = again.rounds_per_dispatch.unwrap();
    eprintln!(
        "asked for 10⁶ rounds a dispatch: ran {rounds} in {} dispatches",
        again.dispatches
    );
    assert!(u64::from(rounds) < cap, "{rounds}");
    for (a, b) in cpu.iter().zip(&again.rays) {
        assert_eq!(key(a), key(b));
    }
}

#[test]
fn blob_sets_are_refused_in_exported_shaders() {
    let tape = Tape::new(&blob_shapes()[0].1).unwrap();
    let look = sdfray_gpu::shader::Look {
        camera: Camera::default(),
        light_direction: Vec3::new(0.5, -1.0, 0.3),
        color: Vec3::splat(0.8),
        source: "blobs".into(),
    };
    let settings = Settings {
        method: Method::Sphere,
        ..Settings::default()
    };
    let e = sdfray_gpu::shader::export(&tape, &settings, &look, sdfray_gpu::shader::Flavour::Wgsl)
        .unwrap_err();
    assert!(
        e.to_string().contains("`blobs`") && e.to_string().contains("exported shaders"),
        "{e}"
    );
}
