//! Bad input gets a clear error naming the place, never a panic.

use glam::Vec3;
use sdfray_shape::{expr, vm, Exactness, Falloff, Shape, ShapeError, Skeleton};

fn message<T: std::fmt::Debug>(r: Result<T, ShapeError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn negative_nan_and_infinite_sizes_are_refused() {
    assert!(message(Shape::sphere(-1.0)).contains("sphere: parameter `radius` = -1"));
    assert!(message(Shape::sphere(f32::NAN)).contains("radius"));
    assert!(message(Shape::cube(Vec3::new(1.0, f32::INFINITY, 1.0))).contains("box"));
    assert!(message(Shape::torus(1.0, 0.0)).contains("minor"));
    assert!(message(Shape::round_box(Vec3::ONE, 0.8)).contains("half the smallest size"));
    assert!(message(Shape::plane(Vec3::ZERO, 0.0)).contains("zero vector"));
    assert!(message(Shape::capped_torus(1.0, 0.2, 400.0)).contains("angle"));
    assert!(message(Shape::cone(1.0, 0.0, 0.0)).contains("both be zero"));
    let s = Shape::sphere(1.0).unwrap();
    assert!(message(s.translate(Vec3::new(f32::NAN, 0.0, 0.0))).contains("translate"));
    assert!(message(s.rotate(Vec3::ZERO, 10.0)).contains("rotate"));
    assert!(message(s.scale(0.0)).contains("scale"));
    assert!(message(s.onion(-0.1)).contains("onion"));
    assert!(message(s.repeat(Vec3::ZERO, None)).contains("repeat"));
    assert!(message(s.smooth_union(&s, -1.0)).contains("union"));
    assert!(message(Shape::union_all(vec![], 0.0)).contains("at least one"));
    assert!(message(Shape::plane(Vec3::Y, 0.0).unwrap().twist(10.0)).contains("finite bounds"));
    assert!(message(Shape::cube(Vec3::ONE).unwrap().taper(-3.0)).contains("taper"));
    assert!(message(Shape::blobs(vec![], Falloff::Cubic, 0.5)).contains("at least one skeleton"));
    let bad = Skeleton {
        a: Vec3::ZERO,
        b: Vec3::ZERO,
        radius: -1.0,
        energy: 1.0,
    };
    assert!(message(Shape::blobs(vec![bad], Falloff::Cubic, 0.5)).contains("radius"));
}

#[test]
fn vm_errors_name_line_and_column() {
    let forward = "_0 var-x\n_1 add _0 _5\n_5 var-y\n";
    assert!(
        message(vm::parse(forward, "f.vm")).starts_with("f.vm:2:11: `_5` is not an earlier clause")
    );
    assert!(message(vm::parse("_0 var-x\n_0 var-y\n", "d.vm")).contains("defined twice"));
    assert!(
        message(vm::parse("_0 frob _1\n", "u.vm")).starts_with("u.vm:1:4: unknown opcode `frob`")
    );
    assert!(message(vm::parse("_0 var-x extra\n", "a.vm")).contains("takes 0 arguments"));
    assert!(message(vm::parse("_0\n", "s.vm")).contains("expected `_<id> <opcode>"));
    assert!(message(vm::parse("", "e.vm")).contains("no clauses"));
}

#[test]
fn expression_errors_name_the_column() {
    assert!(message(expr::parse("   ")).contains("empty expression"));
    assert!(message(expr::parse("x +")).contains("1:4"));
    assert!(message(expr::parse("sqrt(x")).contains("expected `,` or `)`"));
    assert!(message(expr::parse("x $ y")).contains("1:3"));
    assert!(message(expr::parse("w * 2")).contains("unknown name `w`"));
    assert!(message(expr::parse("1e400")).contains("not a finite number"));
}

#[test]
fn reports_are_consistent() {
    let s = Shape::sphere(1.0).unwrap();
    assert_eq!(s.exactness(), Exactness::Exact);
    assert_eq!(s.lipschitz(), 1.0);
    let u = s.union(
        &Shape::cube(Vec3::ONE)
            .unwrap()
            .translate(Vec3::X * 2.0)
            .unwrap(),
    );
    assert_eq!(u.exactness(), Exactness::Bound);
    let b = u.bounds();
    assert_eq!(b.min, Vec3::new(-1.0, -1.0, -1.0));
    assert_eq!(b.max, Vec3::new(2.5, 1.0, 1.0));
    let tw = Shape::cube(Vec3::ONE).unwrap().twist(90.0).unwrap();
    assert_eq!(tw.exactness(), Exactness::Field);
    assert!(tw.lipschitz() > 1.0 && tw.lipschitz().is_finite());
    let e = expr::parse("x*y").unwrap();
    assert!(e.lipschitz().is_infinite());
    assert!(!e.bounds().is_finite());
}

#[test]
fn products_of_bounded_terms_have_finite_lipschitz_bounds() {
    let g = expr::parse("sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)").unwrap();
    assert_eq!(g.lipschitz(), 6.0, "each product is bounded by 1·1 + 1·1");
    let shell = expr::parse("abs(sin(x)*cos(y) + sin(y)*cos(z) + sin(z)*cos(x)) - 0.2").unwrap();
    assert!(shell.lipschitz().is_finite());
    assert!(expr::parse("x*y").unwrap().lipschitz().is_infinite());
}

#[test]
fn huge_but_finite_directions_are_directions() {
    // 1e38² overflows f32: such a normal or axis is still no zero vector.
    let plane = Shape::plane(Vec3::new(0.0, 1e38, 0.0), 0.5).unwrap();
    match plane.node() {
        sdfray_shape::Node::Plane { normal, .. } => assert_eq!(*normal, Vec3::Y),
        other => panic!("{other:?}"),
    }
    let s = Shape::sphere(1.0).unwrap();
    assert!(s.rotate(Vec3::new(1e38, 1e38, 0.0), 30.0).is_ok());
    assert_eq!(
        sdfray_shape::unit_vector(Vec3::new(3e38, 0.0, -3e38)),
        Some(Vec3::new(1.0, 0.0, -1.0).normalize())
    );
    assert_eq!(
        sdfray_shape::unit_vector(Vec3::new(1e-40, 0.0, 0.0)),
        Some(Vec3::X)
    );
    assert_eq!(sdfray_shape::unit_vector(Vec3::ZERO), None);
    assert_eq!(
        sdfray_shape::unit_vector(Vec3::new(f32::INFINITY, 0.0, 0.0)),
        None
    );
    assert!(message(Shape::plane(Vec3::ZERO, 0.0)).contains("zero vector"));
}

#[test]
fn vm_errors_quote_at_most_a_short_escaped_excerpt_of_a_token() {
    // A file that is not a `.vm` model (a token file, say) is never echoed
    // beyond 16 characters of a token.
    let secret = "ghp_0123456789abcdefghijklmnopqrstuvwxyz";
    assert_eq!(secret.len(), 40);
    let cases = [
        format!("_0 {secret}\n"),
        format!("{secret} var-x\n{secret} var-y\n"),
        format!("_0 var-x\n_1 add _0 {secret}\n"),
        format!("_0 const {secret}\n"),
        format!("_0 {secret} a b c\n"),
    ];
    for text in &cases {
        let msg = message(vm::parse(text, "token.vm"));
        assert!(msg.contains(&secret[..16]), "{msg}");
        assert!(!msg.contains(&secret[..17]), "{msg}");
        assert!(msg.contains('…'), "{msg}");
    }
    // Control characters are escaped, not written to the terminal.
    let msg = message(vm::parse("_0 fr\u{1b}[2Job\n", "esc.vm"));
    assert!(msg.contains("unknown opcode `fr\\u{1b}[2Job`"), "{msg}");
}

#[test]
fn expression_errors_quote_at_most_a_short_excerpt_of_a_name() {
    let secret = "ghp_0123456789abcdefghijklmnopqrstuvwxyz";
    for text in [
        secret.to_string(),
        format!("{secret}(x)"),
        format!("x + {secret}"),
    ] {
        let msg = message(expr::parse(&text));
        assert!(msg.contains(&secret[..16]), "{msg}");
        assert!(!msg.contains(&secret[..17]), "{msg}");
    }
}
