//! Evaluation throughput: points per second of the scalar evaluator against the
//! batch evaluator (AVX-512, AVX2 and portable backends), single-threaded, on four scenes:
//! a unit sphere, a 20-primitive union, `colonnade.vm` and the 1,001-blob
//! reference scene of Segment Tracing, plus the gyroid shell ∩ sphere. Each
//! scene is evaluated at one fixed pseudo-random set of points inside its
//! bounding region, reused every iteration; `gradient/*` times value and
//! gradient (dual numbers) one point at a time and batched.
//!
//! `cargo bench -p sdfray-eval --bench eval -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use sdfray_eval::{
    Backend, BatchEvaluator, GradientBatchEvaluator, GradientEvaluator, ScalarEvaluator,
};
use sdfray_shape::{Aabb, Falloff, Shape, Skeleton};
use sdfray_tape::Tape;
use std::hint::black_box;

/// Points per scene.
const POINTS: usize = 4096;

fn data_dir() -> String {
    format!("{}/../../scenes/data", env!("CARGO_MANIFEST_DIR"))
}

fn read_data(name: &str) -> String {
    let path = format!("{}/{name}", data_dir());
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A union of 20 translated and rotated primitives of every fused kind.
fn twenty_primitives() -> Shape {
    let v = Vec3::new;
    let prims: Vec<Shape> = vec![
        Shape::sphere(0.5).unwrap(),
        Shape::cube(v(0.8, 0.6, 0.5)).unwrap(),
        Shape::round_box(v(0.9, 0.5, 0.7), 0.1).unwrap(),
        Shape::torus(0.5, 0.15).unwrap(),
        Shape::capped_torus(0.5, 0.12, 240.0).unwrap(),
        Shape::capsule(v(-0.3, -0.2, 0.0), v(0.3, 0.3, 0.1), 0.2).unwrap(),
        Shape::cylinder(0.35, 0.9).unwrap(),
        Shape::cone(0.8, 0.45, 0.1).unwrap(),
        Shape::ellipsoid(v(0.6, 0.3, 0.4)).unwrap(),
        Shape::octahedron(0.5).unwrap(),
        Shape::hex_prism(0.35, 0.7).unwrap(),
        Shape::tri_prism(0.3, 0.8).unwrap(),
        Shape::sphere(0.35).unwrap(),
        Shape::cube(v(0.5, 0.5, 0.5)).unwrap(),
        Shape::torus(0.4, 0.1).unwrap(),
        Shape::capsule(v(0.0, -0.4, 0.0), v(0.0, 0.4, 0.0), 0.15).unwrap(),
        Shape::cylinder(0.25, 0.6).unwrap(),
        Shape::cone(0.6, 0.3, 0.0).unwrap(),
        Shape::octahedron(0.35).unwrap(),
        Shape::round_box(v(0.6, 0.6, 0.3), 0.05).unwrap(),
    ];
    // A 5 × 4 grid in x, z with varied heights and orientations.
    let placed: Vec<Shape> = prims
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (col, row) = ((i % 5) as f32, (i / 5) as f32);
            let offset = v(
                (col - 2.0) * 1.2,
                ((i * 7) % 5) as f32 * 0.2 - 0.4,
                (row - 1.5) * 1.2,
            );
            let axis = v(1.0, (i as f32 * 0.7).sin(), (i as f32 * 1.3).cos());
            s.rotate(axis, 17.0 * i as f32 + 10.0)
                .unwrap()
                .translate(offset)
                .unwrap()
        })
        .collect();
    Shape::union_all(placed, 0.0).unwrap()
}

/// The reference scene of Segment Tracing (techniques.md §8): 1,001 point
/// skeletons, R = 2.25, e = 1, T = 0.5, cubic fall-off.
fn blobs_1001() -> Shape {
    let text = read_data("particles.txt");
    let skeletons: Vec<Skeleton> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let c: Vec<f32> = l
                .split_whitespace()
                .map(|t| t.parse().expect("a number"))
                .collect();
            let p = Vec3::new(c[0], c[1], c[2]);
            Skeleton {
                a: p,
                b: p,
                radius: 2.25,
                energy: 1.0,
            }
        })
        .collect();
    assert_eq!(skeletons.len(), 1001, "particles.txt holds 1,001 points");
    Shape::blobs(skeletons, Falloff::Cubic, 0.5).unwrap()
}

/// Structure-of-arrays points, uniformly spread over `region` by xorshift64*.
struct Points {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
}

fn points(region: Aabb, seed: u64) -> Points {
    let mut state = seed | 1;
    let mut unit = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let r = state.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (r >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut p = Points {
        xs: Vec::with_capacity(POINTS),
        ys: Vec::with_capacity(POINTS),
        zs: Vec::with_capacity(POINTS),
    };
    let size = region.max - region.min;
    for _ in 0..POINTS {
        p.xs.push(region.min.x + size.x * unit());
        p.ys.push(region.min.y + size.y * unit());
        p.zs.push(region.min.z + size.z * unit());
    }
    p
}

fn bench_scene(c: &mut Criterion, name: &str, shape: &Shape, region: Aabb) {
    let tape = Tape::new(shape).expect("compiles");
    let pts = points(region, 0x5DF_4A7 ^ name.len() as u64);
    let mut out = vec![0.0f32; POINTS];
    let mut group = c.benchmark_group(format!("eval/{name}"));
    group.throughput(Throughput::Elements(POINTS as u64));

    let mut scalar = ScalarEvaluator::new(&tape);
    group.bench_function(BenchmarkId::from_parameter("scalar"), |b| {
        b.iter(|| {
            for (i, o) in out.iter_mut().enumerate() {
                *o = scalar.eval(pts.xs[i], pts.ys[i], pts.zs[i]);
            }
            black_box(&mut out);
        });
    });
    for (label, backend) in [
        ("batch-portable", Backend::Portable),
        ("batch-avx2", Backend::Avx2),
        ("batch-avx512", Backend::Avx512),
    ] {
        let Some(mut batch) = BatchEvaluator::with_backend(&tape, backend) else {
            eprintln!("{name}: backend {backend:?} not available on this CPU; skipped");
            continue;
        };
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                batch.eval(
                    black_box(&pts.xs),
                    black_box(&pts.ys),
                    black_box(&pts.zs),
                    &mut out,
                );
                black_box(&mut out);
            });
        });
    }
    group.finish();

    // Value and gradient (dual numbers): one point at a time, and batched.
    let points: Vec<Vec3> = (0..POINTS)
        .map(|i| Vec3::new(pts.xs[i], pts.ys[i], pts.zs[i]))
        .collect();
    let mut grads = vec![Vec3::ZERO; POINTS];
    let mut group = c.benchmark_group(format!("gradient/{name}"));
    group.throughput(Throughput::Elements(POINTS as u64));
    let mut single = GradientEvaluator::new(&tape);
    group.bench_function(BenchmarkId::from_parameter("single"), |b| {
        b.iter(|| {
            for (p, g) in points.iter().zip(&mut grads) {
                *g = single.eval(*p).1;
            }
            black_box(&mut grads);
        });
    });
    for (label, backend) in [
        ("batch-portable", Backend::Portable),
        ("batch-avx2", Backend::Avx2),
        ("batch-avx512", Backend::Avx512),
    ] {
        if !backend.available() {
            eprintln!("{name}: backend {backend:?} not available on this CPU; skipped");
            continue;
        }
        let mut batch = GradientBatchEvaluator::with_backend(&tape, backend);
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                batch.eval(black_box(&points), &mut out, &mut grads);
                black_box(&mut grads);
            });
        });
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    let sphere = Shape::sphere(1.0).unwrap();
    bench_scene(c, "sphere", &sphere, Aabb::centered(Vec3::splat(1.5)));

    // The gyroid shell ∩ sphere of scenes/suite/gyroid-sphere.toml (six sines and cosines).
    let gyroid = sdfray_shape::expr::parse(
        "abs(sin(8*x)*cos(8*y) + sin(8*y)*cos(8*z) + sin(8*z)*cos(8*x)) / 8 - 0.03",
    )
    .expect("parses")
    .intersection(&sphere, 0.0)
    .expect("intersects");
    bench_scene(
        c,
        "gyroid-sphere",
        &gyroid,
        Aabb::centered(Vec3::splat(1.0)),
    );

    let scene = twenty_primitives();
    let region = scene.bounds().grown(0.25);
    bench_scene(c, "twenty-primitives", &scene, region);

    let colonnade =
        sdfray_shape::vm::parse(&read_data("../suite/colonnade.vm"), "colonnade.vm").unwrap();
    bench_scene(c, "colonnade", &colonnade, Aabb::centered(Vec3::splat(1.0)));

    let blobs = blobs_1001();
    let region = blobs.bounds();
    assert!(region.is_finite());
    bench_scene(c, "blobs-1001", &blobs, region);
}

criterion_group!(eval, benches);
criterion_main!(eval);
