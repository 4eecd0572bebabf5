//! Quantization and lower-bound guarantees of every stored level, checked
//! against the analytic shapes the grids were baked from.

mod common;

use common::{sphere, torus, Rng};
use glam::Vec3;
use sdfray_grid::{bake_shape, BakeOptions, Eikonal, GridMips, MipOptions, Storage};
use sdfray_shape::{Aabb, Shape};

fn options(storage: Storage, solver: Eikonal) -> BakeOptions {
    BakeOptions {
        storage,
        mips: Some(MipOptions {
            levels: None,
            solver,
        }),
        ..BakeOptions::default()
    }
}

fn region() -> Aabb {
    Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
}

/// Every node of every level: right sign (or zero) and `|v| ≤ |d|`; for the
/// fine level also within one quantization step of the distance.
fn check_nodes(mips: &GridMips, exact: &dyn Fn(Vec3) -> f32) {
    for (l, level) in mips.levels().iter().enumerate() {
        let [nx, ny, nz] = level.dims();
        let q = level.quantizer();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let v = level.node([i, j, k]);
                    let d = exact(level.node_position([i, j, k]));
                    assert!(
                        v.abs() <= d.abs() + 2e-6,
                        "level {l} node {i},{j},{k}: |{v}| > |{d}|"
                    );
                    assert!(
                        v == 0.0 || v.signum() == d.signum() || d.abs() < 1e-6,
                        "level {l}: sign of {v} vs {d}"
                    );
                    if l == 0 {
                        if d.abs() < q.limit() {
                            assert!(
                                d.abs() - v.abs() <= q.max_error(d) + 2e-6,
                                "fine node: {v} vs {d}"
                            );
                        } else {
                            assert!(q.is_saturated(v) || q.limit().is_infinite());
                        }
                    }
                }
            }
        }
    }
}

/// At random points of the box and around it, every level's bound is below the distance.
fn check_sampled(mips: &GridMips, exact: &dyn Fn(Vec3) -> f32) -> Vec<f32> {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let mut usefulness = vec![0f32; mips.level_count()];
    for _ in 0..20_000 {
        let p = rng.in_box(Vec3::splat(-1.4), Vec3::splat(1.4));
        let d = exact(p).abs();
        for (l, level) in mips.levels().iter().enumerate() {
            let b = level.distance_lower_bound(p);
            assert!(b <= d + 2e-6, "level {l} at {p}: bound {b} > distance {d}");
            usefulness[l] += b / d.max(1e-3);
        }
        assert!(mips.distance_lower_bound(p) <= d + 2e-6);
    }
    usefulness.iter().map(|u| u / 20_000.0).collect()
}

#[test]
fn sphere_levels_are_lower_bounds() {
    let shape = Shape::sphere(0.6).unwrap();
    let exact = |p: Vec3| sphere(p, 0.6);
    for storage in Storage::ALL {
        let mips = bake_shape(
            &shape,
            &region(),
            48,
            &options(storage, Eikonal::FastSweeping),
        )
        .unwrap();
        assert!(mips.level_count() >= 3, "{}", mips.level_count());
        check_nodes(&mips, &exact);
        let useful = check_sampled(&mips, &exact);
        // The bounds are not trivially zero: the fine level tracks the distance.
        assert!(useful[0] > 0.3, "{storage}: {useful:?}");
    }
}

#[test]
fn torus_levels_are_lower_bounds_with_both_solvers() {
    let shape = Shape::torus(0.6, 0.2).unwrap();
    let exact = |p: Vec3| torus(p, 0.6, 0.2);
    for solver in [Eikonal::FastSweeping, Eikonal::ExactTransform] {
        let mips = bake_shape(&shape, &region(), 64, &options(Storage::U8, solver)).unwrap();
        check_nodes(&mips, &exact);
        let useful = check_sampled(&mips, &exact);
        // Coarse levels certify distances beyond the fine band (4 voxels).
        let corner = Vec3::splat(0.95);
        let far = mips.levels()[3].distance_lower_bound(corner);
        assert!(
            far > 8.0 * mips.fine().voxel(),
            "{solver:?}: {far} at the corner; {useful:?}"
        );
    }
}

#[test]
fn coarse_levels_clamp_in_their_own_voxels() {
    let shape = Shape::sphere(0.3).unwrap();
    let mips = bake_shape(
        &shape,
        &region(),
        64,
        &options(Storage::U8, Eikonal::FastSweeping),
    )
    .unwrap();
    for (l, level) in mips.levels().iter().enumerate() {
        assert_eq!(level.voxel(), mips.fine().voxel() * (1 << l) as f32);
        let limit = level.quantizer().limit();
        assert!((limit - 4.0 * level.voxel()).abs() < 1e-6);
        let max = level.values().iter().fold(0f32, |m, v| m.max(v.abs()));
        assert!(max <= limit + 1e-6);
    }
}

#[test]
fn exact_transform_bounds_are_at_least_as_tight_as_fast_sweeping() {
    let shape = Shape::torus(0.5, 0.15).unwrap();
    let f = |solver| {
        bake_shape(
            &shape,
            &region(),
            64,
            &BakeOptions {
                storage: Storage::F32,
                mips: Some(MipOptions {
                    levels: Some(3),
                    solver,
                }),
                ..BakeOptions::default()
            },
        )
        .unwrap()
    };
    let fsm = f(Eikonal::FastSweeping);
    let exact = f(Eikonal::ExactTransform);
    for l in 1..4 {
        let a = fsm.levels()[l].values();
        let b = exact.levels()[l].values();
        let (mut sum_a, mut sum_b) = (0f64, 0f64);
        for (x, y) in a.iter().zip(&b) {
            sum_a += f64::from(x.abs());
            sum_b += f64::from(y.abs());
        }
        assert!(
            sum_b >= sum_a * 0.999,
            "level {l}: exact {sum_b} < sweeping {sum_a}"
        );
    }
}

/// Shape bakes evaluate brick by brick with tapes simplified over each
/// brick: every node must still hold the full tape's value, bit for bit
/// (float storage, no clamp), including the partial bricks at the far faces.
#[test]
fn shape_bakes_hold_the_full_tapes_value_at_every_node() {
    let parts: Vec<Shape> = (0..24)
        .map(|k| {
            let a = k as f32 * 0.2618;
            Shape::sphere(0.12)
                .unwrap()
                .translate(Vec3::new(
                    0.6 * a.cos(),
                    0.6 * a.sin(),
                    0.3 * (k % 2) as f32,
                ))
                .unwrap()
        })
        .collect();
    let shape = Shape::union_all(parts, 0.0)
        .unwrap()
        .smooth_union(&Shape::cube(Vec3::splat(0.3)).unwrap(), 0.1)
        .unwrap();
    let options = BakeOptions {
        storage: Storage::F32,
        clamp_voxels: Some(f32::INFINITY),
        mips: None,
        ..BakeOptions::default()
    };
    let mips = bake_shape(&shape, &region(), 37, &options).unwrap();
    let grid = mips.fine();
    let tape = sdfray_tape::Tape::new(&shape).unwrap();
    let mut eval = sdfray_eval::ScalarEvaluator::new(&tape);
    let [nx, ny, nz] = grid.dims();
    assert!(
        nx > 32 && nx % 16 != 0,
        "{nx}: partial bricks are part of the test"
    );
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = grid.node_position([i, j, k]);
                let want = eval.eval(p.x, p.y, p.z);
                let got = grid.node([i, j, k]);
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "node {i} {j} {k}: {got} vs {want}"
                );
            }
        }
    }
}
