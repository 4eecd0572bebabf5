//! Tracing baked 256³ u8 grids with and without mips, and the same shape
//! traced analytically by the sdfray tracer (and through the shape graph).
//! Evaluations per ray are printed to stderr. Run:
//! `cargo bench -p sdfray-grid --bench trace`.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use sdfray_grid::{
    bake_mesh, bake_shape, trace_grid_with, BakeOptions, GridMips, GridTraceOptions, Mesh,
};
use sdfray_shape::{Aabb, Shape};
use sdfray_trace::{trace_rays, Method, Outcome, Settings, Summary};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;

/// Pinhole rays from `eye` toward `target`, n × n, vertical FOV in degrees.
fn rays(eye: Vec3, target: Vec3, n: usize, fov: f32) -> (Vec<Vec3>, Vec<Vec3>) {
    let forward = (target - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let half = (fov.to_radians() * 0.5).tan();
    let mut o = Vec::with_capacity(n * n);
    let mut d = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let x = ((i as f32 + 0.5) / n as f32 * 2.0 - 1.0) * half;
            let y = (1.0 - (j as f32 + 0.5) / n as f32 * 2.0) * half;
            o.push(eye);
            d.push((forward + right * x + up * y).normalize());
        }
    }
    (o, d)
}

fn options(use_mips: bool) -> GridTraceOptions {
    GridTraceOptions {
        use_mips,
        normals: None,
    }
}

fn report(name: &str, grid: &GridMips, o: &[Vec3], d: &[Vec3], settings: &Settings) {
    for mips in [true, false] {
        let out = trace_grid_with(grid, o, d, settings, &options(mips)).unwrap();
        let hits = out
            .rays
            .iter()
            .filter(|r| r.outcome == Outcome::Hit)
            .count();
        eprintln!(
            "{name} mips={mips}: {:.2} evals/ray, per level {:?}, {hits} hits of {}",
            out.evals_per_ray(),
            out.level_evals,
            o.len()
        );
    }
}

fn trace_bunny(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/bunny.obj");
    let (mesh, _) = Mesh::load(path).unwrap();
    let (grid, _) = bake_mesh(&mesh, 256, &BakeOptions::default(), &|_| {}).unwrap();
    eprintln!("{} — {} bytes", grid.describe_levels(), grid.memory_bytes());
    let b = grid.fine().bounds();
    let centre = (b.min + b.max) * 0.5;
    let (o, d) = rays(centre + Vec3::new(0.0, 2.0, 18.0), centre, 256, 40.0);
    let settings = Settings {
        max_steps: 4096,
        ..Settings::default()
    };
    report("bunny 256 u8", &grid, &o, &d, &settings);
    let mut group = c.benchmark_group("trace_bunny_256_u8_65536_rays");
    group.sample_size(10);
    group.bench_function("mips", |bn| {
        bn.iter(|| black_box(trace_grid_with(&grid, &o, &d, &settings, &options(true)).unwrap()))
    });
    group.bench_function("fine_only", |bn| {
        bn.iter(|| black_box(trace_grid_with(&grid, &o, &d, &settings, &options(false)).unwrap()))
    });
    group.finish();
}

/// One scene traced four ways: the grid with and without mips, the analytic
/// shape and the grid as a shape-graph leaf with sdfray's tracers.
fn compare(c: &mut Criterion, name: &str, region: Aabb, eye: Vec3, fov: f32) {
    let shape = Shape::torus(0.5, 0.2).unwrap();
    let grid = bake_shape(&shape, &region, 256, &BakeOptions::default()).unwrap();
    eprintln!(
        "{name}: {} — {} bytes",
        grid.describe_levels(),
        grid.memory_bytes()
    );
    let (o, d) = rays(eye, Vec3::ZERO, 256, fov);
    let settings = Settings {
        max_steps: 4096,
        t_max: 20.0,
        ..Settings::default()
    };
    report(name, &grid, &o, &d, &settings);
    let analytic = sdfray_tape::Tape::new(&shape).unwrap();
    let through_graph = sdfray_tape::Tape::new(&Shape::grid(Arc::new(grid.clone()))).unwrap();
    let methods = [Method::Sphere, Method::AutoRelaxed];
    for method in methods {
        let s = Settings {
            method,
            eps: 1e-4,
            ..settings.clone()
        };
        let a = Summary::of(&trace_rays(&analytic, &o, &d, &s).unwrap());
        let g = Summary::of(&trace_rays(&through_graph, &o, &d, &s).unwrap());
        eprintln!(
            "{name} sdfray {}: analytic {:.2} evals/ray ({} hits), grid as a shape {:.2} evals/ray ({} hits)",
            method.name(),
            a.mean_evals(),
            a.hits,
            g.mean_evals(),
            g.hits
        );
    }
    let mut group = c.benchmark_group(format!("trace_{name}_65536_rays"));
    group.sample_size(10);
    group.bench_function("grid_mips", |b| {
        b.iter(|| black_box(trace_grid_with(&grid, &o, &d, &settings, &options(true)).unwrap()))
    });
    group.bench_function("grid_fine_only", |b| {
        b.iter(|| black_box(trace_grid_with(&grid, &o, &d, &settings, &options(false)).unwrap()))
    });
    for method in methods {
        let s = Settings {
            method,
            eps: 1e-4,
            ..settings.clone()
        };
        group.bench_function(format!("analytic_{}", method.name()), |b| {
            b.iter(|| black_box(trace_rays(&analytic, &o, &d, &s).unwrap()))
        });
        group.bench_function(format!("grid_shape_{}", method.name()), |b| {
            b.iter(|| black_box(trace_rays(&through_graph, &o, &d, &s).unwrap()))
        });
    }
    group.finish();
}

fn trace_vs_analytic(c: &mut Criterion) {
    // The torus filling a tight grid and the image.
    let tight = Aabb::new(Vec3::new(-0.8, -0.3, -0.8), Vec3::new(0.8, 0.3, 0.8));
    compare(
        c,
        "torus_tight_256_u8",
        tight,
        Vec3::new(0.0, 1.2, 2.0),
        45.0,
    );
    // A small torus in a large box: mostly empty space, where mips pay off.
    let empty = Aabb::new(Vec3::splat(-2.0), Vec3::splat(2.0));
    compare(
        c,
        "torus_in_empty_box_256_u8",
        empty,
        Vec3::new(0.0, 2.5, 5.0),
        45.0,
    );
}

criterion_group!(benches, trace_bunny, trace_vs_analytic);
criterion_main!(benches);
