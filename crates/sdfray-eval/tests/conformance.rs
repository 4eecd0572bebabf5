//! The conformance suite: written once, run for every evaluator over every
//! shape of `common::all_shapes` and the `.vm` models.

mod common;

use common::{all_shapes, box_samples, primitives, vm_models, Rng};
use glam::Vec3;
use sdfray_eval::{
    Backend, BatchEvaluator, GradientBatchEvaluator, GradientEvaluator, Interval,
    IntervalEvaluator, ScalarEvaluator, SegmentBatchEvaluator,
};
use sdfray_shape::{Aabb, Exactness, Shape};
use sdfray_tape::{Op, Tape};
use std::collections::BTreeSet;

fn tape(s: &Shape) -> Tape {
    Tape::new(s).expect("compiles")
}

fn sample_points(rng: &mut Rng, n: usize, extent: f32) -> Vec<Vec3> {
    (0..n).map(|_| rng.point(extent)).collect()
}

#[test]
fn every_opcode_is_covered_and_handled_by_every_evaluator() {
    let mut seen = BTreeSet::new();
    for (_, s) in all_shapes() {
        let t = tape(&s);
        for ins in t.instrs() {
            seen.insert(ins.op);
        }
        // Each evaluator runs the tape without panicking and agrees on the value.
        let p = Vec3::new(0.31, -0.27, 0.44);
        let v = ScalarEvaluator::new(&t).eval(p.x, p.y, p.z);
        let (g, _) = GradientEvaluator::new(&t).eval(p);
        let i = IntervalEvaluator::new(&t).eval_box(&Aabb::new(p, p));
        let d = IntervalEvaluator::new(&t).eval_segment(p, p + Vec3::X * 1e-3);
        let mut out = [0.0f32];
        BatchEvaluator::new(&t).eval(&[p.x], &[p.y], &[p.z], &mut out);
        assert!(v.to_bits() == out[0].to_bits() || (v.is_nan() && out[0].is_nan()));
        assert!(v.to_bits() == g.to_bits() || (v.is_nan() && g.is_nan()));
        assert!(i.contains(v) && d.v.contains(v));
    }
    let missing: Vec<&str> = Op::ALL
        .iter()
        .filter(|op| !seen.contains(op))
        .map(|op| op.name())
        .collect();
    assert!(
        missing.is_empty(),
        "opcodes no test shape exercises: {missing:?}"
    );
}

fn check_batch_equals_scalar(backend: Backend) {
    let mut rng = Rng::new(1);
    let mut shapes = all_shapes();
    shapes.extend(vm_models());
    for (name, s) in shapes {
        let t = tape(&s);
        let Some(mut batch) = BatchEvaluator::with_backend(&t, backend) else {
            eprintln!("backend {backend:?} not available here; skipped");
            return;
        };
        let mut scalar = ScalarEvaluator::new(&t);
        // An odd count exercises the partial last chunk.
        let pts = sample_points(&mut rng, 1003, 2.5);
        let xs: Vec<f32> = pts.iter().map(|p| p.x).collect();
        let ys: Vec<f32> = pts.iter().map(|p| p.y).collect();
        let zs: Vec<f32> = pts.iter().map(|p| p.z).collect();
        let mut out = vec![0.0; pts.len()];
        batch.eval(&xs, &ys, &zs, &mut out);
        for (p, &b) in pts.iter().zip(&out) {
            let s = scalar.eval(p.x, p.y, p.z);
            assert!(
                s.to_bits() == b.to_bits() || (s.is_nan() && b.is_nan()),
                "{name} at {p}: scalar {s} batch {b} ({backend:?})"
            );
        }
    }
}

#[test]
fn batch_equals_scalar_bit_exact_avx2() {
    check_batch_equals_scalar(Backend::Avx2);
}

/// The batch gradient evaluator gives [`GradientEvaluator`]'s values and
/// gradients bit for bit, on every shape, with partial chunks, for `backend`.
fn check_gradient_batch_equals_scalar(backend: Backend) {
    if !backend.available() {
        eprintln!("backend {backend:?} not available here; skipped");
        return;
    }
    let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let mut rng = Rng::new(5);
    let mut shapes = all_shapes();
    shapes.extend(vm_models());
    for (name, s) in shapes {
        let t = tape(&s);
        let mut batch = GradientBatchEvaluator::with_backend(&t, backend);
        assert_eq!(batch.backend(), backend);
        let mut single = GradientEvaluator::new(&t);
        // 64-point chunks: an odd count exercises the partial last one.
        let mut points = sample_points(&mut rng, 131, 2.5);
        // Far points take the trigonometric fix-up path.
        points.push(Vec3::new(1e5, -3e4, 9000.0));
        let (mut values, mut grads) = (vec![0.0; points.len()], vec![Vec3::ZERO; points.len()]);
        batch.eval(&points, &mut values, &mut grads);
        for (k, &p) in points.iter().enumerate() {
            let (v, g) = single.eval(p);
            let ok = same(v, values[k])
                && same(g.x, grads[k].x)
                && same(g.y, grads[k].y)
                && same(g.z, grads[k].z);
            assert!(
                ok,
                "{name} at {p}: single ({v}, {g}) batch ({}, {}) ({backend:?})",
                values[k], grads[k]
            );
        }
    }
}

#[test]
fn gradient_batch_equals_single_bit_exact() {
    for backend in [Backend::Portable, Backend::Avx2, Backend::Avx512] {
        check_gradient_batch_equals_scalar(backend);
    }
}

#[test]
fn batch_equals_scalar_bit_exact_avx512() {
    check_batch_equals_scalar(Backend::Avx512);
}

#[test]
fn batch_equals_scalar_bit_exact_portable_fallback() {
    check_batch_equals_scalar(Backend::Portable);
}

/// Central difference in f64 around an f32 evaluation, at two step sizes; returns
/// `None` where the two disagree (a kink or discontinuity is nearby).
fn finite_gradient(eval: &mut ScalarEvaluator, p: Vec3) -> Option<Vec3> {
    let grad = |eval: &mut ScalarEvaluator, h: f32| {
        let mut g = Vec3::ZERO;
        for axis in 0..3 {
            let mut d = Vec3::ZERO;
            d[axis] = h;
            let (a, b) = (p + d, p - d);
            g[axis] = (eval.eval(a.x, a.y, a.z) - eval.eval(b.x, b.y, b.z)) / (2.0 * h);
        }
        g
    };
    let g1 = grad(eval, 2e-3);
    let g2 = grad(eval, 1e-3);
    // One-sided differences reveal symmetric kinks that central ones average away.
    let h = 1e-3f32;
    let f0 = eval.eval(p.x, p.y, p.z);
    let mut kink = false;
    for axis in 0..3 {
        let mut d = Vec3::ZERO;
        d[axis] = h;
        let (a, b) = (p + d, p - d);
        let forward = (eval.eval(a.x, a.y, a.z) - f0) / h;
        let backward = (f0 - eval.eval(b.x, b.y, b.z)) / h;
        kink |= (forward - backward).abs() > 5e-2 * (1.0 + forward.abs());
    }
    let ok = !kink && (g1 - g2).length() <= 2e-2 * (1.0 + g1.length()) && g1.is_finite();
    ok.then_some(g2)
}

#[test]
fn gradients_match_central_differences_away_from_kinks() {
    let mut rng = Rng::new(2);
    let mut shapes = all_shapes();
    shapes.extend(vm_models().into_iter().filter(|(n, _)| *n != "prospero.vm"));
    for (name, s) in shapes {
        let t = tape(&s);
        let mut scalar = ScalarEvaluator::new(&t);
        let mut grad = GradientEvaluator::new(&t);
        let (mut compared, mut total) = (0, 0);
        for p in sample_points(&mut rng, 400, 2.0) {
            total += 1;
            let Some(fd) = finite_gradient(&mut scalar, p) else {
                continue;
            };
            let (v, g) = grad.eval(p);
            if !v.is_finite() {
                continue;
            }
            compared += 1;
            assert!(
                (g - fd).length() <= 3e-2 * (1.0 + fd.length()),
                "{name} at {p}: dual {g} vs finite difference {fd}"
            );
        }
        assert!(
            compared * 4 >= total,
            "{name}: only {compared}/{total} points were smooth enough to compare"
        );
    }
}

#[test]
fn intervals_contain_every_sampled_value() {
    let mut rng = Rng::new(3);
    let mut shapes = all_shapes();
    shapes.extend(vm_models());
    for (name, s) in shapes {
        let t = tape(&s);
        let mut scalar = ScalarEvaluator::new(&t);
        let mut interval = IntervalEvaluator::new(&t);
        for size in [1e-3f32, 0.05, 0.4, 2.0] {
            for _ in 0..40 {
                let c = rng.point(2.0);
                let half = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * size;
                let b = Aabb::new(c - half, c + half);
                let i = interval.eval_box(&b);
                let d = interval.eval_segment(b.min, b.max);
                for p in box_samples(&mut rng, &b, 24) {
                    let v = scalar.eval(p.x, p.y, p.z);
                    assert!(
                        i.contains(v),
                        "{name}: f({p}) = {v} outside {i:?} over {b:?}"
                    );
                }
                // The segment's value range holds every value on the segment.
                for k in 0..=8 {
                    let p = b.min.lerp(b.max, k as f32 / 8.0).clamp(b.min, b.max);
                    let v = scalar.eval(p.x, p.y, p.z);
                    assert!(
                        d.v.contains(v),
                        "{name}: f({p}) = {v} outside segment range {:?}",
                        d.v
                    );
                }
            }
        }
        // NaN inputs give an interval that admits NaN, never a false finite claim.
        let nan_box = Aabb::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::new(f32::NAN, 1.0, 1.0));
        let i = interval.eval_box(&nan_box);
        let v = scalar.eval(f32::NAN, 0.5, 0.5);
        assert!(
            i.contains(v),
            "{name}: NaN input gave {i:?}, point value {v}"
        );
    }
}

#[test]
fn sampled_lipschitz_never_exceeds_the_reported_bound() {
    let mut rng = Rng::new(4);
    for (name, s) in all_shapes() {
        let l = s.lipschitz();
        if !l.is_finite() {
            continue;
        }
        let t = tape(&s);
        let mut eval = ScalarEvaluator::new(&t);
        let mut worst = 0.0f32;
        for _ in 0..3000 {
            let a = rng.point(3.0);
            let b = if rng.unit() < 0.5 {
                a + rng.direction() * rng.range(1e-3, 0.05)
            } else {
                rng.point(3.0)
            };
            let (fa, fb) = (eval.eval(a.x, a.y, a.z), eval.eval(b.x, b.y, b.z));
            let ratio = (fa - fb).abs() / (a - b).length();
            worst = worst.max(ratio);
            // f32 rounding of values near 3 is ~3e-7; allow that over the step.
            assert!(
                (fa - fb).abs() <= l * (a - b).length() * (1.0 + 1e-3) + 2e-5,
                "{name}: |f(a) - f(b)| / |a - b| = {ratio} > reported {l} (a {a}, b {b})"
            );
        }
        if s.exactness() != Exactness::Field {
            assert!(
                l <= 1.0 + 1e-6,
                "{name}: a {} shape must be 1-Lipschitz, reports {l}",
                s.exactness().name()
            );
        }
        assert!(worst > 0.0 || l == 0.0, "{name}: the field never changed");
    }
}

/// Closed-form distances in f64, written independently of the kernels.
fn closed_form(name: &str, p: Vec3) -> Option<f64> {
    let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
    let len3 = |x: f64, y: f64, z: f64| (x * x + y * y + z * z).sqrt();
    let boxd = |x: f64, y: f64, z: f64, hx: f64, hy: f64, hz: f64| {
        let q = [x.abs() - hx, y.abs() - hy, z.abs() - hz];
        let outside = len3(q[0].max(0.0), q[1].max(0.0), q[2].max(0.0));
        outside + q[0].max(q[1]).max(q[2]).min(0.0)
    };
    Some(match name {
        "sphere" => len3(x, y, z) - 1.0,
        "box" => boxd(x, y, z, 0.8, 0.5, 0.3),
        "round_box" => boxd(x, y, z, 0.6, 0.3, 0.4) - 0.2,
        "torus" => {
            let q = (x * x + z * z).sqrt() - 1.0;
            (q * q + y * y).sqrt() - 0.3
        }
        "capsule" => {
            let (a, b) = ([-0.5, -0.3, 0.1], [0.6, 0.4, -0.2]);
            let ba = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let pa = [x - a[0], y - a[1], z - a[2]];
            let h = ((pa[0] * ba[0] + pa[1] * ba[1] + pa[2] * ba[2])
                / (ba[0] * ba[0] + ba[1] * ba[1] + ba[2] * ba[2]))
                .clamp(0.0, 1.0);
            len3(pa[0] - ba[0] * h, pa[1] - ba[1] * h, pa[2] - ba[2] * h) - 0.3
        }
        "cylinder" => {
            let dr = (x * x + z * z).sqrt() - 0.6;
            let dy = y.abs() - 0.7;
            dr.max(dy).min(0.0) + (dr.max(0.0).powi(2) + dy.max(0.0).powi(2)).sqrt()
        }
        "plane" => {
            let n = [0.3f64, 1.0, -0.2];
            let l = len3(n[0], n[1], n[2]);
            (n[0] * x + n[1] * y + n[2] * z) / l - 0.25
        }
        _ => return None,
    })
}

#[test]
fn exact_primitives_are_distances() {
    let mut rng = Rng::new(5);
    for (name, s) in primitives() {
        assert_eq!(s.exactness(), Exactness::Exact, "{name}");
        let t = tape(&s);
        let mut eval = ScalarEvaluator::new(&t);
        let mut grad = GradientEvaluator::new(&t);
        let mut inside = 0;
        for p in sample_points(&mut rng, 2000, 2.0) {
            let v = eval.eval(p.x, p.y, p.z);
            inside += usize::from(v < 0.0);
            if let Some(d) = closed_form(name, p) {
                assert!(
                    (v as f64 - d).abs() <= 2e-6 * (1.0 + d.abs()),
                    "{name} at {p}: {v} vs closed form {d}"
                );
            }
            // |∇f| = 1, and stepping back along the gradient by f lands on the surface.
            let (_, g) = grad.eval(p);
            if finite_gradient(&mut eval, p).is_some() {
                assert!(
                    (g.length() - 1.0).abs() < 1e-3,
                    "{name} at {p}: |grad| = {}",
                    g.length()
                );
                let q = p - g * v;
                let on = eval.eval(q.x, q.y, q.z);
                assert!(
                    on.abs() < 2e-4 * (1.0 + v.abs()),
                    "{name}: projection of {p} lands at f = {on}"
                );
            }
        }
        assert!(inside >= 5, "{name}: only {inside} sampled points inside");
    }
}

/// The batched segment bounds (16 lanes, wide interval arithmetic) give the
/// scalar evaluator's bits on every shape, for both builds.
fn check_segment_batch_equals_scalar(backend: Backend) {
    if !backend.available() {
        eprintln!("backend {backend:?} not available here; skipped");
        return;
    }
    let mut rng = Rng::new(8);
    let mut shapes = all_shapes();
    shapes.extend(vm_models().into_iter().filter(|(n, _)| *n != "prospero.vm"));
    for (name, s) in shapes {
        let t = tape(&s);
        let mut interval = IntervalEvaluator::new(&t);
        let mut wide = SegmentBatchEvaluator::with_backend(&t, backend);
        // An odd count exercises the partial last group; lengths from 0 to 3.
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in 0..203 {
            let p = rng.point(2.0);
            let len = if i % 7 == 0 {
                0.0
            } else {
                rng.range(1e-3, 3.0)
            };
            a.push(p);
            b.push(p + rng.direction() * len);
        }
        let mut out = vec![0.0; a.len()];
        wide.bounds(&a, &b, &mut out);
        // Small groups (bounded one segment at a time) and full ones agree.
        for n in 1..=4 {
            let mut few = vec![0.0; n];
            let mut ranges = vec![Interval::point(0.0); n];
            wide.bounds_and_ranges(&a[..n], &b[..n], &mut few, &mut ranges);
            for i in 0..n {
                assert_eq!(few[i].to_bits(), out[i].to_bits(), "{name}: {n} segments");
                let v = interval.eval_segment(a[i], b[i]).v;
                assert_eq!(ranges[i], v, "{name}: range of {n} segments");
            }
        }
        for i in 0..a.len() {
            let want = interval.segment_bound(a[i], b[i]);
            assert_eq!(
                out[i].to_bits(),
                want.to_bits(),
                "{name}: segment {} → {}: batch {} scalar {want} ({backend:?})",
                a[i],
                b[i],
                out[i]
            );
        }
    }
}

#[test]
fn segment_batch_equals_scalar_bit_exact_avx2() {
    check_segment_batch_equals_scalar(Backend::Avx2);
}

#[test]
fn segment_batch_equals_scalar_bit_exact_portable() {
    check_segment_batch_equals_scalar(Backend::Portable);
}

#[test]
fn segment_bound_is_never_exceeded() {
    let mut rng = Rng::new(6);
    let mut shapes = all_shapes();
    shapes.extend(vm_models().into_iter().filter(|(n, _)| *n != "prospero.vm"));
    for (name, s) in shapes {
        let t = tape(&s);
        let mut eval = ScalarEvaluator::new(&t);
        let mut interval = IntervalEvaluator::new(&t);
        for _ in 0..150 {
            let a = rng.point(2.0);
            let u = rng.direction();
            let len = rng.range(1e-2, 1.5);
            let b = a + u * len;
            let bound = interval.segment_bound(a, b);
            let h = 1e-3f32;
            for k in 0..=16 {
                let p = a + u * (len * k as f32 / 16.0);
                let (f1, f0) = (
                    eval.eval((p + u * h).x, (p + u * h).y, (p + u * h).z),
                    eval.eval((p - u * h).x, (p - u * h).y, (p - u * h).z),
                );
                let slope = ((f1 - f0) / (2.0 * h)).abs();
                // The finite difference reaches h beyond the segment; allow its spread.
                if slope.is_finite() && bound.is_finite() {
                    let near = interval.segment_bound(a - u * h, b + u * h);
                    assert!(
                        slope <= near * 1.02 + 2e-3,
                        "{name}: |f'| ≈ {slope} exceeds bound {near} on segment {a} → {b}"
                    );
                }
            }
        }
    }
}

/// The box gradient bounds every sampled change of the field over its box
/// (a sampled Lipschitz check: `|f(p) − f(q)| ≤ Σᵢ |pᵢ − qᵢ|·|gᵢ|`), and
/// holds the exact gradient at sampled points where that is finite.
#[test]
fn box_gradient_bounds_every_sampled_change() {
    let mut rng = Rng::new(8);
    let mut shapes = all_shapes();
    shapes.extend(vm_models().into_iter().filter(|(n, _)| *n != "prospero.vm"));
    let (mut finite, mut boxes) = (0usize, 0usize);
    for (name, s) in shapes {
        let t = tape(&s);
        let mut eval = ScalarEvaluator::new(&t);
        let mut grad = GradientEvaluator::new(&t);
        let mut interval = IntervalEvaluator::new(&t);
        for size in [1e-2f32, 0.1, 0.5] {
            for _ in 0..25 {
                let c = rng.point(2.0);
                let half = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * size;
                let b = Aabb::new(c - half, c + half);
                let g = interval.eval_box_gradient(&t, &b);
                boxes += 1;
                if g.iter().any(|g| g.nan || !g.magnitude().is_finite()) {
                    continue;
                }
                finite += 1;
                let m = Vec3::new(g[0].magnitude(), g[1].magnitude(), g[2].magnitude());
                let pts = box_samples(&mut rng, &b, 24);
                for w in pts.windows(2) {
                    let (p, q) = (w[0], w[1]);
                    let (fp, fq) = (eval.eval(p.x, p.y, p.z), eval.eval(q.x, q.y, q.z));
                    if !(fp.is_finite() && fq.is_finite()) {
                        continue;
                    }
                    let bound = ((p - q).abs() * m).element_sum();
                    let slack = 1e-5 * (1.0 + fp.abs().max(fq.abs()));
                    assert!(
                        (fp - fq).abs() <= bound * 1.0001 + slack,
                        "{name}: |f(p) − f(q)| = {} exceeds {bound} in {b:?} (p {p}, q {q}, g {g:?})",
                        (fp - fq).abs()
                    );
                    let (_, d) = grad.eval(p);
                    for i in 0..3 {
                        if d[i].is_finite() {
                            assert!(
                                g[i].lo - 1e-4 <= d[i] && d[i] <= g[i].hi + 1e-4,
                                "{name}: ∂f/∂x{i} = {} at {p} outside {:?}",
                                d[i],
                                g[i]
                            );
                        }
                    }
                }
            }
        }
    }
    // Most boxes of these shapes have a finite bound: the test checks something.
    assert!(finite * 2 > boxes, "only {finite} of {boxes} boxes bounded");
}

#[test]
fn vm_models_load_and_agree_across_evaluators() {
    let mut rng = Rng::new(7);
    for (name, s) in vm_models() {
        let t = tape(&s);
        assert!(t.len() > 5, "{name}");
        let mut scalar = ScalarEvaluator::new(&t);
        let mut grad = GradientEvaluator::new(&t);
        let mut interval = IntervalEvaluator::new(&t);
        let mut finite = 0;
        for p in sample_points(&mut rng, 200, 1.5) {
            let v = scalar.eval(p.x, p.y, p.z);
            finite += usize::from(v.is_finite());
            let (g, _) = grad.eval(p);
            assert!(
                v.to_bits() == g.to_bits(),
                "{name}: gradient value {g} vs {v}"
            );
            let i = interval.eval_box(&Aabb::new(p, p));
            assert!(i.contains(v), "{name}");
        }
        assert!(finite == 200, "{name}: non-finite values");
    }
}

#[test]
fn interval_over_a_point_is_tight() {
    // Containment alone could be met by [-inf, inf]: check the ranges are useful.
    let t = tape(&Shape::sphere(1.0).unwrap());
    let mut i = IntervalEvaluator::new(&t);
    let r = i.eval_box(&Aabb::new(
        Vec3::new(1.9, -0.1, -0.1),
        Vec3::new(2.1, 0.1, 0.1),
    ));
    assert!(r.lo > 0.85 && r.hi < 1.15, "{r:?}");
    let far = i.eval_box(&Aabb::new(Vec3::splat(5.0), Vec3::splat(6.0)));
    assert!(far.lo > 7.0, "{far:?}");
    assert!(!Interval::new(0.0, 1.0).contains(f32::NAN));
}

#[test]
fn gradients_exactly_on_flat_faces_are_the_face_normals() {
    // Hit points often land exactly on a face (rounding to the face's coordinate);
    // the exact gradient there must not vanish.
    let cases = [
        (
            Shape::cube(Vec3::new(1.0, 2.0, 1.0)).unwrap(),
            Vec3::new(0.1, 1.0, -0.2),
            Vec3::Y,
        ),
        (
            Shape::cube(Vec3::new(1.0, 2.0, 1.0)).unwrap(),
            Vec3::new(0.5, 0.3, 0.1),
            Vec3::X,
        ),
        (
            Shape::tri_prism(0.5, 1.2).unwrap(),
            Vec3::new(0.0, 0.6, 0.0),
            Vec3::Y,
        ),
        (
            Shape::hex_prism(0.5, 1.2).unwrap(),
            Vec3::new(0.1, -0.6, 0.0),
            Vec3::NEG_Y,
        ),
        (
            Shape::cylinder(0.5, 1.0).unwrap(),
            Vec3::new(0.2, 0.5, 0.1),
            Vec3::Y,
        ),
    ];
    for (shape, p, normal) in cases {
        let t = tape(&shape);
        let (v, g) = GradientEvaluator::new(&t).eval(p);
        assert_eq!(v, 0.0, "{p} is on the surface");
        assert!(
            (g - normal).length() < 1e-5,
            "gradient {g} at {p}, expected {normal}"
        );
    }
}
