//! The compiler shares what is shared, folds constants, reuses registers and
//! refuses graphs beyond its stated limits.

use glam::Vec3;
use sdfray_shape::{expr, vm, Shape, ShapeError};
use sdfray_tape::{Op, Tape, MAX_DEPTH};

#[test]
fn shared_and_repeated_subtrees_compile_once() {
    let s = Shape::sphere(1.0).unwrap().translate(Vec3::X).unwrap();
    // The same node used twice, and a structurally identical copy.
    let copy = Shape::sphere(1.0).unwrap().translate(Vec3::X).unwrap();
    let u = Shape::union_all(vec![s.clone(), s.clone(), copy], 0.0).unwrap();
    let t = Tape::new(&u).unwrap();
    let spheres = t.instrs().iter().filter(|i| i.op == Op::Sphere).count();
    assert_eq!(spheres, 1, "{}", t.listing());
    assert_eq!(
        t.instrs().iter().filter(|i| i.op == Op::Min).count(),
        0,
        "min(a, a) still one value: {}",
        t.listing()
    );
}

#[test]
fn constants_are_folded() {
    let e = expr::parse("x + (2 * 3 - sqrt(16)) * (1 + 1)").unwrap();
    let t = Tape::new(&e).unwrap();
    // x + 4: one input, one fused add.
    let ops: Vec<Op> = t.instrs().iter().map(|i| i.op).collect();
    assert_eq!(ops, vec![Op::VarX, Op::AddC], "{}", t.listing());
    assert_eq!(t.params()[t.instrs()[1].imm as usize], 4.0);
}

#[test]
fn registers_are_reused() {
    let shapes: Vec<Shape> = (0..50)
        .map(|i| {
            Shape::sphere(0.1)
                .unwrap()
                .translate(Vec3::new(i as f32, 0.0, 0.0))
                .unwrap()
        })
        .collect();
    let t = Tape::new(&Shape::union_all(shapes, 0.0).unwrap()).unwrap();
    assert!(t.len() > 150);
    assert!(
        t.reg_count() < 10,
        "{} registers for a chain of unions",
        t.reg_count()
    );
}

#[test]
fn deep_graphs_compile_and_too_deep_ones_are_refused() {
    // 20,000 nested translations: deep but within the limit.
    let mut s = Shape::sphere(1.0).unwrap();
    for _ in 0..20_000 {
        s = s.translate(Vec3::new(1e-4, 0.0, 0.0)).unwrap();
    }
    assert!(Tape::new(&s).is_ok());
    let mut deep = Shape::x();
    for _ in 0..MAX_DEPTH + 10 {
        deep = Shape::unary(sdfray_shape::UnaryOp::Neg, &deep);
    }
    match Tape::new(&deep) {
        Err(ShapeError::TooLarge { what, .. }) => assert_eq!(what, "graph depth"),
        other => panic!("expected a size error, got {other:?}"),
    }
}

#[test]
fn colonnade_compiles_to_a_compact_tape() {
    let text = include_str!("../../sdfray-eval/tests/data/colonnade.vm");
    let s = vm::parse(text, "colonnade.vm").unwrap();
    let t = Tape::new(&s).unwrap();
    let clauses = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .count();
    assert!(
        t.len() <= clauses,
        "{} instructions for {clauses} clauses",
        t.len()
    );
}
