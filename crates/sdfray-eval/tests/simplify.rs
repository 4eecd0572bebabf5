//! Tapes simplified over a box against the full tape: over every shape of
//! `common::all_shapes` and the `.vm` models, random boxes of several sizes
//! and random points in them, every point evaluator gives the same bits
//! (soft-object sets cut down to the skeletons that reach the box included).

mod common;

use common::{all_shapes, box_samples, vm_models, Rng};
use glam::Vec3;
use sdfray_eval::{
    choose, BatchEvaluator, GradientEvaluator, Interval, IntervalEvaluator, ScalarEvaluator,
};
use sdfray_shape::{Aabb, Shape};
use sdfray_tape::{Choice, Op, Tape};

fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits()
}

fn shapes() -> Vec<(&'static str, Shape)> {
    let mut s = all_shapes();
    s.extend(vm_models());
    s
}

#[test]
fn simplified_tapes_give_the_full_tapes_bits_inside_their_box() {
    let mut rng = Rng::new(12);
    let (mut pruned, mut sites, mut cut) = (0usize, 0usize, 0usize);
    for (name, s) in shapes() {
        let full = Tape::new(&s).expect("compiles");
        let mut interval = IntervalEvaluator::new(&full);
        let mut scalar = ScalarEvaluator::new(&full);
        let mut gradient = GradientEvaluator::new(&full);
        let mut batch = BatchEvaluator::new(&full);
        let mut batch_simple = BatchEvaluator::new(&full);
        let mut choices = Vec::new();
        for size in [1e-3f32, 0.05, 0.3, 1.5] {
            for _ in 0..30 {
                let c = rng.point(2.0);
                let half = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * size;
                let b = Aabb::new(c - half, c + half);
                let whole = interval.eval_box_choices(&full, &b, &mut choices);
                assert_eq!(choices.len(), full.choice_count(), "{name}");
                assert_eq!(
                    whole,
                    interval.eval_box(&b),
                    "{name}: per-call tape differs"
                );
                assert_eq!(
                    whole,
                    interval.eval_box_range(&full, &b),
                    "{name}: the range alone differs"
                );
                let simple = full.simplify_in(&choices, interval.blob_regions());
                sites += choices.len();
                pruned += choices.iter().filter(|&&c| c != Choice::Both).count();
                assert!(simple.len() <= full.len(), "{name}: simplified tape grew");
                cut += simple.blobs().len() - full.blobs().len();
                let mut s_scalar = ScalarEvaluator::new(&simple);
                let mut s_gradient = GradientEvaluator::new(&simple);
                let pts = box_samples(&mut rng, &b, 32);
                for &p in &pts {
                    let (v, w) = (scalar.eval(p.x, p.y, p.z), s_scalar.eval(p.x, p.y, p.z));
                    assert!(
                        same(v, w),
                        "{name}: f({p}) = {v}, simplified {w}, box {b:?}"
                    );
                    let ((gv, g), (hv, h)) = (gradient.eval(p), s_gradient.eval(p));
                    assert!(
                        same(gv, hv) && same(g.x, h.x) && same(g.y, h.y) && same(g.z, h.z),
                        "{name}: ∇f({p}) = {g}, simplified {h}"
                    );
                }
                // The batch evaluator, retargeted to the simplified tape.
                let xs: Vec<f32> = pts.iter().map(|p| p.x).collect();
                let ys: Vec<f32> = pts.iter().map(|p| p.y).collect();
                let zs: Vec<f32> = pts.iter().map(|p| p.z).collect();
                let (mut a, mut o) = (vec![0.0; pts.len()], vec![0.0; pts.len()]);
                batch.eval(&xs, &ys, &zs, &mut a);
                batch_simple.set_tape(&simple);
                batch_simple.eval(&xs, &ys, &zs, &mut o);
                for k in 0..pts.len() {
                    assert!(same(a[k], o[k]), "{name}: batch {} vs {}", a[k], o[k]);
                }
                // A simplified tape simplifies again, and its interval still contains.
                let again = interval.eval_box_choices(&simple, &b, &mut choices);
                assert!(again.lo >= whole.lo || whole.nan, "{name}");
                let twice = simple.simplify_in(&choices, interval.blob_regions());
                let mut t_scalar = ScalarEvaluator::new(&twice);
                for &p in &pts {
                    let (v, w) = (scalar.eval(p.x, p.y, p.z), t_scalar.eval(p.x, p.y, p.z));
                    assert!(same(v, w), "{name}: twice simplified f({p}) = {w}, not {v}");
                }
            }
        }
    }
    // The test means something only if boxes did decide choices.
    assert!(
        pruned * 4 > sites,
        "only {pruned} of {sites} choice sites were decided"
    );
    assert!(cut > 0, "no soft-object set was cut down");
}

#[test]
fn the_choice_rules_hold_at_their_edges() {
    let i = Interval::new;
    let nan = Interval {
        lo: 0.0,
        hi: 1.0,
        nan: true,
    };
    // min takes b wherever b ≤ a, NaN or not; a only where a < b without NaN.
    assert_eq!(
        choose(Op::Min, i(1.0, 2.0), i(0.0, 1.0), &[]),
        Choice::Right
    );
    assert_eq!(choose(Op::Min, nan, i(-1.0, 0.0), &[]), Choice::Right);
    assert_eq!(choose(Op::Min, i(0.0, 1.0), i(1.0, 2.0), &[]), Choice::Both);
    assert_eq!(choose(Op::Min, i(0.0, 0.5), i(1.0, 2.0), &[]), Choice::Left);
    assert_eq!(choose(Op::Min, i(0.0, 0.5), nan, &[]), Choice::Both);
    assert_eq!(
        choose(Op::Max, i(0.0, 1.0), i(1.0, 2.0), &[]),
        Choice::Right
    );
    assert_eq!(choose(Op::Max, i(2.0, 3.0), i(0.0, 1.0), &[]), Choice::Left);
    // Smooth forms only where the arguments are a blend width apart.
    assert_eq!(
        choose(Op::SmoothMin, i(0.0, 1.0), i(1.6, 2.0), &[0.5]),
        Choice::Left
    );
    assert_eq!(
        choose(Op::SmoothMin, i(0.0, 1.0), i(1.4, 2.0), &[0.5]),
        Choice::Both
    );
    assert_eq!(
        choose(Op::SmoothMax, i(0.0, 1.0), i(1.6, 2.0), &[0.5]),
        Choice::Right
    );
    assert_eq!(
        choose(Op::SmoothMin, nan, i(5.0, 6.0), &[0.5]),
        Choice::Both
    );
    // abs never decides at zero, where the sign of the result could differ.
    assert_eq!(choose(Op::Abs, i(0.0, 1.0), i(0.0, 0.0), &[]), Choice::Both);
    assert_eq!(
        choose(Op::Abs, i(-2.0, -1.0), i(0.0, 0.0), &[]),
        Choice::Right
    );
    assert_eq!(choose(Op::Abs, i(1.0, 2.0), i(0.0, 0.0), &[]), Choice::Left);
}

#[test]
fn a_union_of_far_apart_spheres_simplifies_to_one_sphere() {
    let parts: Vec<Shape> = (0..8)
        .map(|k| {
            Shape::sphere(0.4)
                .unwrap()
                .translate(Vec3::new(2.0 * k as f32, 0.0, 0.0))
                .unwrap()
        })
        .collect();
    let s = Shape::union_all(parts, 0.0).unwrap();
    let full = Tape::new(&s).unwrap();
    let mut interval = IntervalEvaluator::new(&full);
    let mut choices = Vec::new();
    let b = Aabb::new(Vec3::new(5.8, -0.5, -0.5), Vec3::new(6.2, 0.5, 0.5));
    interval.eval_box_choices(&full, &b, &mut choices);
    let simple = full.simplify(&choices);
    let spheres = simple
        .instrs()
        .iter()
        .filter(|i| i.op == Op::Sphere)
        .count();
    assert_eq!(spheres, 1, "{}", simple.listing());
    assert!(
        simple.len() * 4 < full.len(),
        "{} of {}",
        simple.len(),
        full.len()
    );
}

/// Random spheres `(centre, radius)` in a cube of side `2·extent`.
fn spheres(rng: &mut Rng, n: usize, extent: f32) -> Vec<(Vec3, f32)> {
    (0..n)
        .map(|_| (rng.point(extent), rng.range(0.05, 0.6)))
        .collect()
}

fn union_of(spheres: &[(Vec3, f32)]) -> Shape {
    let parts = spheres
        .iter()
        .map(|&(c, r)| Shape::sphere(r).unwrap().translate(c).unwrap())
        .collect();
    Shape::union_all(parts, 0.0).unwrap()
}

#[test]
fn unions_of_many_children_drop_every_child_another_one_beats() {
    let mut rng = Rng::new(7);
    let (mut kept_total, mut chain_total) = (0usize, 0usize);
    for round in 0..6 {
        let set = spheres(&mut rng, 48, 4.0);
        let full = Tape::new(&union_of(&set)).unwrap();
        assert!(full.tree_links().is_some(), "a union of 48 is one tree");
        // Each child alone, for the n-ary rule computed independently.
        let alone: Vec<Tape> = set
            .iter()
            .map(|&(c, r)| Tape::new(&Shape::sphere(r).unwrap().translate(c).unwrap()).unwrap())
            .collect();
        let mut interval = IntervalEvaluator::new(&full);
        let mut choices = Vec::new();
        let mut scalar = ScalarEvaluator::new(&full);
        let mut gradient = GradientEvaluator::new(&full);
        for size in [0.1f32, 0.5, 1.5] {
            for _ in 0..20 {
                let c = rng.point(4.0);
                let half = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * size;
                let b = Aabb::new(c - half, c + half);
                interval.eval_box_choices(&full, &b, &mut choices);
                let simple = full.simplify(&choices);
                let kept = simple
                    .instrs()
                    .iter()
                    .filter(|i| i.op == Op::Sphere)
                    .count();
                let ranges: Vec<Interval> = alone
                    .iter()
                    .map(|t| IntervalEvaluator::new(t).eval_box(&b))
                    .collect();
                let best = ranges.iter().map(|r| r.hi).fold(f32::INFINITY, f32::min);
                let expected = ranges.iter().filter(|r| r.lo <= best).count();
                assert_eq!(
                    kept, expected,
                    "round {round}, box {b:?}: {kept} spheres kept, the n-ary rule keeps {expected}"
                );
                kept_total += kept;
                // What the binary rule alone keeps: simplify with the choices
                // of a tape whose tree links are hidden (a chain of two-way
                // decisions is what `choose` gives site by site).
                chain_total += chain_kept(&full, &b);
                let mut s_scalar = ScalarEvaluator::new(&simple);
                let mut s_gradient = GradientEvaluator::new(&simple);
                for p in box_samples(&mut rng, &b, 24) {
                    let (v, w) = (scalar.eval(p.x, p.y, p.z), s_scalar.eval(p.x, p.y, p.z));
                    assert!(same(v, w), "f({p}) = {v}, simplified {w}, box {b:?}");
                    let ((gv, g), (hv, h)) = (gradient.eval(p), s_gradient.eval(p));
                    assert!(
                        same(gv, hv) && same(g.x, h.x) && same(g.y, h.y) && same(g.z, h.z),
                        "∇f({p}) = {g}, simplified {h}"
                    );
                }
            }
        }
    }
    assert!(
        kept_total < chain_total,
        "the n-ary rule kept {kept_total} children, no fewer than the chain's {chain_total}"
    );
}

/// Spheres kept when each `min` of the chain is decided by its two arguments alone.
fn chain_kept(full: &Tape, b: &Aabb) -> usize {
    // Replay the chain: partial minimum against each child, as `choose` does.
    let mut regs = Vec::new();
    let mut choices = Vec::new();
    let iv = |lo: f32, hi: f32| Interval::new(lo, hi);
    let (x, y, z) = (
        iv(b.min.x, b.max.x),
        iv(b.min.y, b.max.y),
        iv(b.min.z, b.max.z),
    );
    regs.resize(full.reg_count(), Interval::point(0.0));
    for ins in full.instrs() {
        let [ra, rb, rc] = ins.args.map(|r| r as usize);
        let v = match ins.op {
            Op::VarX => x,
            Op::VarY => y,
            Op::VarZ => z,
            op => {
                let (a, bb, c) = (regs[ra], regs[rb], regs[rc]);
                if op.is_choice() {
                    choices.push(choose(op, a, bb, &full.params()[ins.imm as usize..]));
                }
                sdfray_tape::kernels::apply(op, a, bb, c, full.params(), full.tables(), ins.imm)
            }
        };
        regs[ins.out as usize] = v;
    }
    full.simplify(&choices)
        .instrs()
        .iter()
        .filter(|i| i.op == Op::Sphere)
        .count()
}

#[test]
fn a_child_the_chain_cannot_drop_is_dropped_by_the_tree() {
    // Over [-1, 1]³: a small sphere in a corner (range about [-0.1, 3.2]),
    // one outside (about [1.9, 3.2]) and a large one at the centre (about
    // [-1.5, 0.23]). Pairwise along the chain nothing is decided; the second
    // child's lower bound exceeds the third's upper bound.
    let set = [
        (Vec3::splat(0.9), 0.12),
        (Vec3::new(3.0, 0.0, 0.0), 0.1),
        (Vec3::ZERO, 1.5),
    ];
    let full = Tape::new(&union_of(&set)).unwrap();
    let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    assert_eq!(chain_kept(&full, &b), 3);
    let mut interval = IntervalEvaluator::new(&full);
    let mut choices = Vec::new();
    interval.eval_box_choices(&full, &b, &mut choices);
    let simple = full.simplify(&choices);
    let radii: Vec<f32> = simple
        .instrs()
        .iter()
        .filter(|i| i.op == Op::Sphere)
        .map(|i| simple.params()[i.imm as usize])
        .collect();
    assert_eq!(radii, [0.12, 1.5], "{}", simple.listing());
}
