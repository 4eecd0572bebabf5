//! The grid tracer against analytic depths, brute-force roots of the
//! interpolant, and the fine level alone.

mod common;

use common::{camera_rays, torus, Rng};
use glam::Vec3;
use sdfray_grid::{
    bake_shape, cell_hit, trace_grid, trace_grid_with, BakeOptions, Grid, GridMips, GridNormals,
    GridTraceOptions, MipOptions, Storage,
};
use sdfray_shape::{Aabb, Shape};
use sdfray_trace::{Outcome, Settings};

fn region() -> Aabb {
    Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
}

/// Analytic ray–sphere hit (radius r at the origin).
fn sphere_hit(o: Vec3, d: Vec3, r: f32) -> Option<(f32, f32)> {
    let b = o.dot(d);
    let c = o.length_squared() - r * r;
    let disc = b * b - c;
    (disc >= 0.0).then(|| {
        let t = -b - disc.sqrt();
        let impact = (o + d * (-b)).length();
        (t, impact)
    })
}

/// Analytic torus hit by sphere tracing its exact distance in f64, and the
/// cosine between the ray and the normal there.
fn torus_hit(o: Vec3, d: Vec3, major: f32, minor: f32) -> Option<(f32, f32)> {
    let mut t = 0.0f32;
    for _ in 0..2000 {
        let p = o + d * t;
        let f = torus(p, major, minor);
        if f < 1e-6 {
            let e = 1e-4;
            let n = Vec3::new(
                torus(p + Vec3::X * e, major, minor) - torus(p - Vec3::X * e, major, minor),
                torus(p + Vec3::Y * e, major, minor) - torus(p - Vec3::Y * e, major, minor),
                torus(p + Vec3::Z * e, major, minor) - torus(p - Vec3::Z * e, major, minor),
            )
            .normalize();
            return Some((t, -n.dot(d)));
        }
        t += f;
        if t > 20.0 {
            return None;
        }
    }
    None
}

#[test]
fn sphere_depths_within_one_voxel() {
    let shape = Shape::sphere(0.6).unwrap();
    for storage in [Storage::U8, Storage::F32] {
        let mips = bake_shape(
            &shape,
            &region(),
            64,
            &BakeOptions {
                storage,
                ..BakeOptions::default()
            },
        )
        .unwrap();
        let h = mips.fine().voxel();
        let (o, d) = camera_rays(Vec3::new(0.3, 0.4, 3.0), 48, 40.0);
        let out = trace_grid(&mips, &o, &d, &Settings::default()).unwrap();
        let mut checked = 0;
        for i in 0..o.len() {
            let r = out.rays[i];
            match sphere_hit(o[i], d[i], 0.6) {
                Some((t, impact)) if impact < 0.9 * 0.6 => {
                    assert_eq!(r.outcome, Outcome::Hit, "ray {i}");
                    assert!((r.t - t).abs() <= h, "{storage}: ray {i}: {} vs {t}", r.t);
                    let n = out.normals[i];
                    let exact_n = (o[i] + d[i] * t).normalize();
                    assert!(n.dot(exact_n) > 0.98, "normal {n} vs {exact_n}");
                    checked += 1;
                }
                None => assert_ne!(r.outcome, Outcome::Hit, "ray {i} hits nothing analytically"),
                _ => {}
            }
        }
        assert!(checked > 300, "{checked}");
    }
}

#[test]
fn torus_depths_within_one_voxel() {
    let shape = Shape::torus(0.6, 0.25).unwrap();
    let mips = bake_shape(&shape, &region(), 64, &BakeOptions::default()).unwrap();
    let h = mips.fine().voxel();
    let (o, d) = camera_rays(Vec3::new(0.2, 1.8, 2.2), 48, 40.0);
    let out = trace_grid(&mips, &o, &d, &Settings::default()).unwrap();
    let mut checked = 0;
    for i in 0..o.len() {
        if let Some((t, cos)) = torus_hit(o[i], d[i], 0.6, 0.25) {
            if cos > 0.3 {
                let r = out.rays[i];
                assert_eq!(r.outcome, Outcome::Hit, "ray {i}");
                assert!((r.t - t).abs() <= h, "ray {i}: {} vs {t}", r.t);
                checked += 1;
            }
        }
    }
    assert!(checked > 300, "{checked}");
}

/// A field with several features per few cells, so that cells hold real cubics.
fn wavy_grid() -> Grid {
    Grid::from_fn(
        Vec3::splat(-1.0),
        2.0 / 16.0,
        [17, 17, 17],
        Storage::F32,
        f32::INFINITY,
        |p| p.length() - 0.6 + 0.12 * (7.0 * p.x).sin() * (5.0 * p.y).sin() * (6.0 * p.z).sin(),
    )
    .unwrap()
}

/// The first root of the interpolant along the ray by dense sampling and bisection.
fn brute_force(grid: &Grid, o: Vec3, d: Vec3, t0: f32, t1: f32) -> Option<f32> {
    let n = 40_000;
    let dt = (t1 - t0) / n as f32;
    let mut prev = grid.value(o + d * t0);
    for s in 1..=n {
        let t = t0 + dt * s as f32;
        let v = grid.value(o + d * t);
        if (v <= 0.0) != (prev <= 0.0) {
            let (mut a, mut b) = (t - dt, t);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if (grid.value(o + d * m) <= 0.0) == (prev <= 0.0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        prev = v;
    }
    None
}

#[test]
fn exact_cubic_hits_match_brute_force_roots() {
    let grid = wavy_grid();
    let mips = GridMips::build(grid.clone(), &MipOptions::default()).unwrap();
    let mut rng = Rng(12345);
    let mut o = Vec::new();
    let mut d = Vec::new();
    for _ in 0..400 {
        let from = rng.in_box(Vec3::splat(-2.0), Vec3::splat(2.0)).normalize() * 2.5;
        let to = rng.in_box(Vec3::splat(-0.5), Vec3::splat(0.5));
        o.push(from);
        d.push((to - from).normalize());
    }
    let out = trace_grid(&mips, &o, &d, &Settings::default()).unwrap();
    let mut hits = 0;
    for i in 0..o.len() {
        // The segment inside the box.
        let b = grid.bounds();
        let inv = d[i].recip();
        let t_near = ((b.min - o[i]) * inv)
            .min((b.max - o[i]) * inv)
            .max_element()
            .max(0.0);
        let t_far = ((b.min - o[i]) * inv)
            .max((b.max - o[i]) * inv)
            .min_element();
        let brute = brute_force(&grid, o[i], d[i], t_near, t_far);
        let r = out.rays[i];
        match brute {
            Some(t) => {
                assert_eq!(r.outcome, Outcome::Hit, "ray {i}: brute force finds {t}");
                assert!(
                    (r.t - t).abs() < 2e-4,
                    "ray {i}: exact {} vs brute {t}",
                    r.t
                );
                hits += 1;
            }
            None => {
                // Only a tangential touch between samples could be missed by sampling.
                if r.outcome == Outcome::Hit {
                    assert!(grid.value(o[i] + d[i] * r.t).abs() < 1e-4);
                }
            }
        }
    }
    assert!(hits > 200, "{hits}");
    eprintln!("{hits} hits checked against brute force");
}

#[test]
fn cell_root_is_first_on_random_cells() {
    let mut rng = Rng(777);
    for _ in 0..2000 {
        let c: [f32; 8] = std::array::from_fn(|_| rng.next_f32() * 2.0 - 1.0);
        let a = Vec3::new(rng.next_f32(), rng.next_f32(), 0.0);
        let b = (Vec3::new(rng.next_f32(), rng.next_f32(), 1.0) - a).normalize() * 0.9;
        let f = |s: f32| {
            let p = a + b * s;
            let x00 = c[0] + (c[1] - c[0]) * p.x;
            let x10 = c[2] + (c[3] - c[2]) * p.x;
            let x01 = c[4] + (c[5] - c[4]) * p.x;
            let x11 = c[6] + (c[7] - c[6]) * p.x;
            let y0 = x00 + (x10 - x00) * p.y;
            let y1 = x01 + (x11 - x01) * p.y;
            y0 + (y1 - y0) * p.z
        };
        if f(0.0) <= 0.0 {
            continue;
        }
        let n = 20_000;
        let brute = (1..=n).map(|s| s as f32 / n as f32).find(|&s| f(s) <= 0.0);
        let exact = cell_hit::first_root(&c, a, b, 1.0);
        match (brute, exact) {
            (Some(t), Some(e)) => assert!(
                e <= t + 1e-6 && e >= t - 1.0 / n as f32 - 1e-6,
                "{e} vs {t}"
            ),
            (None, Some(e)) => assert!(f(e).abs() < 1e-4, "spurious root {e}: {}", f(e)),
            (Some(t), None) => panic!("missed the root at {t}"),
            (None, None) => {}
        }
    }
}

#[test]
fn mips_cut_evaluations_in_a_mostly_empty_grid() {
    let shape = Shape::sphere(0.1).unwrap();
    let mips = bake_shape(&shape, &region(), 128, &BakeOptions::default()).unwrap();
    let (o, d) = camera_rays(Vec3::new(0.0, 0.0, 3.0), 48, 30.0);
    let settings = Settings {
        max_steps: 10_000,
        ..Settings::default()
    };
    let with = trace_grid(&mips, &o, &d, &settings).unwrap();
    let without = trace_grid_with(
        &mips,
        &o,
        &d,
        &settings,
        &GridTraceOptions {
            use_mips: false,
            normals: None,
        },
    )
    .unwrap();
    let hits_with = with
        .rays
        .iter()
        .filter(|r| r.outcome == Outcome::Hit)
        .count();
    let hits_without = without
        .rays
        .iter()
        .filter(|r| r.outcome == Outcome::Hit)
        .count();
    assert_eq!(hits_with, hits_without);
    assert!(hits_with > 0);
    for (a, b) in with.rays.iter().zip(&without.rays) {
        assert_eq!(a.outcome, b.outcome);
        if a.outcome == Outcome::Hit {
            assert!((a.t - b.t).abs() < 1e-4);
        }
    }
    let (e_with, e_without) = (with.evals_per_ray(), without.evals_per_ray());
    eprintln!(
        "evals per ray: mips {e_with:.1} {:?}, fine alone {e_without:.1}; {hits_with} hits",
        with.level_evals
    );
    assert!(
        e_with < 0.5 * e_without,
        "mips {e_with} vs fine alone {e_without} evals per ray"
    );
    assert!(with.level_evals.iter().skip(1).sum::<u64>() > 0);
    assert_eq!(without.level_evals.iter().skip(1).sum::<u64>(), 0);
}

#[test]
fn smooth_normals_are_close_to_exact_ones() {
    let shape = Shape::sphere(0.6).unwrap();
    let mips = bake_shape(&shape, &region(), 48, &BakeOptions::default()).unwrap();
    let (o, d) = camera_rays(Vec3::new(0.0, 0.0, 3.0), 24, 30.0);
    let smooth = trace_grid_with(
        &mips,
        &o,
        &d,
        &Settings::default(),
        &GridTraceOptions {
            use_mips: true,
            normals: Some(GridNormals::Smooth),
        },
    )
    .unwrap();
    for i in 0..o.len() {
        if smooth.rays[i].outcome == Outcome::Hit {
            let p = o[i] + d[i] * smooth.rays[i].t;
            assert!(smooth.normals[i].dot(p.normalize()) > 0.99);
        }
    }
}

#[test]
fn rays_starting_inside_find_the_exit() {
    let shape = Shape::sphere(0.6).unwrap();
    let mips = bake_shape(
        &shape,
        &region(),
        48,
        &BakeOptions {
            storage: Storage::F32,
            ..BakeOptions::default()
        },
    )
    .unwrap();
    let out = trace_grid(&mips, &[Vec3::ZERO], &[Vec3::X], &Settings::default()).unwrap();
    assert_eq!(out.rays[0].outcome, Outcome::Hit);
    assert!((out.rays[0].t - 0.6).abs() < mips.fine().voxel());
}

#[test]
fn bad_rays_are_errors() {
    let mips = bake_shape(
        &Shape::sphere(0.5).unwrap(),
        &region(),
        16,
        &BakeOptions::default(),
    )
    .unwrap();
    assert!(trace_grid(
        &mips,
        &[Vec3::ZERO],
        &[Vec3::new(0.0, 0.0, 2.0)],
        &Settings::default()
    )
    .is_err());
    assert!(trace_grid(&mips, &[Vec3::NAN], &[Vec3::X], &Settings::default()).is_err());
    assert!(trace_grid(&mips, &[Vec3::ZERO], &[], &Settings::default()).is_err());
    let bad = Settings {
        t_max: -1.0,
        ..Settings::default()
    };
    assert!(trace_grid(&mips, &[Vec3::ZERO], &[Vec3::X], &bad).is_err());
}

#[test]
fn sdfray_tracers_see_the_same_surface_through_the_shape_graph() {
    use std::sync::Arc;
    let mips = bake_shape(
        &Shape::sphere(0.6).unwrap(),
        &region(),
        48,
        &BakeOptions::default(),
    )
    .unwrap();
    let grid_shape = Shape::grid(Arc::new(mips.clone()));
    let tape = sdfray_tape::Tape::new(&grid_shape).unwrap();
    let (o, d) = camera_rays(Vec3::new(0.0, 0.0, 3.0), 16, 30.0);
    let settings = Settings {
        method: sdfray_trace::Method::Sphere,
        eps: 1e-5,
        max_steps: 2000,
        ..Settings::default()
    };
    let theirs = sdfray_trace::trace_rays(&tape, &o, &d, &settings).unwrap();
    let ours = trace_grid(&mips, &o, &d, &settings).unwrap();
    for (a, b) in theirs.iter().zip(&ours.rays) {
        assert_eq!(a.outcome == Outcome::Hit, b.outcome == Outcome::Hit);
        if b.outcome == Outcome::Hit {
            assert!((a.t - b.t).abs() < 1e-3, "{} vs {}", a.t, b.t);
        }
    }
}
