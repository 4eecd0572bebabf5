//! Shape graphs written back as scene descriptions: describe → JSON/TOML →
//! parse → build evaluates as the original, and nodes the schema cannot hold
//! are refused with their path.

use glam::Vec3;
use sdfray_eval::ScalarEvaluator;
use sdfray_scene::{Format, SceneError, SceneFile, ShapeDesc, MAX_DEPTH};
use sdfray_shape::{expr, Aabb, BinaryOp, Exactness, Falloff, GridField, Shape, Skeleton, UnaryOp};
use sdfray_tape::Tape;
use std::path::Path;
use std::sync::Arc;

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

/// Points spread over `[-2.5, 2.5]³` by xorshift.
fn points(n: usize) -> Vec<Vec3> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32 * 5.0 - 2.5
    };
    (0..n).map(|_| v(next(), next(), next())).collect()
}

fn values(shape: &Shape, pts: &[Vec3]) -> Vec<f32> {
    let tape = Tape::new(shape).expect("compiles");
    let mut ev = ScalarEvaluator::new(&tape);
    pts.iter().map(|p| ev.eval(p.x, p.y, p.z)).collect()
}

/// Describes `shape`, writes it in both formats, reads each back, builds it,
/// and checks the field at many points: equal up to 1e-6 (relative above 1).
/// Returns the description.
fn round_trip(name: &str, shape: &Shape) -> ShapeDesc {
    let desc = ShapeDesc::describe(shape).unwrap_or_else(|e| panic!("{name}: {e}"));
    let pts = points(3000);
    let want = values(shape, &pts);
    let scene = SceneFile::new(desc.clone());
    for format in [Format::Json, Format::Toml] {
        let text = scene.to_string_as(format).unwrap();
        let back = SceneFile::parse(&text, format)
            .unwrap_or_else(|e| panic!("{name} ({}): {e}\n{text}", format.name()));
        assert_eq!(back, scene, "{name} ({}): the parse differs", format.name());
        let built = back.shape.build(Path::new(".")).unwrap();
        let got = values(&built, &pts);
        for (i, (w, g)) in want.iter().zip(&got).enumerate() {
            let close = w.to_bits() == g.to_bits()
                || (w.is_nan() && g.is_nan())
                || (w - g).abs() <= 1e-6 * w.abs().max(1.0);
            assert!(
                close,
                "{name} ({}): point {:?}: {w} before, {g} after\n{text}",
                format.name(),
                pts[i]
            );
        }
    }
    desc
}

/// One shape per expressible node type (and per variant of their fields).
fn every_node() -> Vec<(&'static str, Shape)> {
    let s = Shape::sphere(0.6).unwrap();
    let b = Shape::cube(v(0.8, 0.5, 0.6)).unwrap();
    let blob_skeletons = vec![
        Skeleton {
            a: v(0.0, 0.0, 0.0),
            b: v(0.0, 0.0, 0.0),
            radius: 1.0,
            energy: 1.0,
        },
        Skeleton {
            a: v(0.5, 0.2, 0.0),
            b: v(-0.5, 0.6, 0.3),
            radius: 0.8,
            energy: 2.0,
        },
        Skeleton {
            a: v(0.8, 0.0, 0.1),
            b: v(0.8, 0.0, 0.1),
            radius: 0.7,
            energy: 1.5,
        },
    ];
    let same_skeletons = vec![
        Skeleton {
            a: v(0.0, 0.0, 0.0),
            b: v(0.0, 0.0, 0.0),
            radius: 1.2,
            energy: 1.0,
        },
        Skeleton {
            a: v(0.7, 0.0, 0.0),
            b: v(0.7, 0.0, 0.0),
            radius: 1.2,
            energy: 1.0,
        },
    ];
    let x = Shape::x();
    let y = Shape::y();
    let z = Shape::z();
    // Every operator, a negative constant and a shared subexpression.
    let r2 = expr::parse("x*x + y*y + z*z").unwrap();
    let mut hand = Shape::binary(BinaryOp::Sub, &r2, &Shape::constant(-0.25).unwrap());
    for op in UnaryOp::ALL {
        let term = Shape::unary(
            op,
            &Shape::binary(BinaryOp::Mul, &x, &Shape::constant(0.3).unwrap()),
        );
        let clamped = Shape::binary(
            BinaryOp::Min,
            &Shape::binary(BinaryOp::Max, &term, &Shape::constant(-1.0).unwrap()),
            &Shape::constant(1.0).unwrap(),
        );
        hand = Shape::binary(
            BinaryOp::Add,
            &hand,
            &Shape::binary(BinaryOp::Mul, &clamped, &Shape::constant(0.01).unwrap()),
        );
    }
    for op in BinaryOp::ALL {
        let term = Shape::binary(
            op,
            &y,
            &Shape::binary(BinaryOp::Add, &z, &Shape::constant(1.5).unwrap()),
        );
        let clamped = Shape::binary(
            BinaryOp::Min,
            &Shape::binary(BinaryOp::Max, &term, &Shape::constant(-1.0).unwrap()),
            &Shape::constant(1.0).unwrap(),
        );
        hand = Shape::binary(
            BinaryOp::Sub,
            &hand,
            &Shape::binary(BinaryOp::Mul, &clamped, &Shape::constant(0.01).unwrap()),
        );
    }
    // Right-nested operators need parentheses: x - (y - (z - x)), x / (y * 2).
    let nested = Shape::binary(
        BinaryOp::Sub,
        &x,
        &Shape::binary(BinaryOp::Sub, &y, &Shape::binary(BinaryOp::Sub, &z, &x)),
    );
    let nested = Shape::binary(
        BinaryOp::Add,
        &nested,
        &Shape::binary(
            BinaryOp::Div,
            &x,
            &Shape::binary(BinaryOp::Mul, &y, &Shape::constant(2.0).unwrap()),
        ),
    );
    let nested = Shape::unary(
        UnaryOp::Neg,
        &Shape::binary(
            BinaryOp::Pow,
            &Shape::unary(UnaryOp::Neg, &nested),
            &Shape::constant(2.0).unwrap(),
        ),
    );
    vec![
        ("sphere", s.clone()),
        ("box", b.clone()),
        ("cube", Shape::cube(Vec3::splat(0.9)).unwrap()),
        (
            "round_box",
            Shape::round_box(v(1.0, 0.8, 0.6), 0.1).unwrap(),
        ),
        ("torus", Shape::torus(1.0, 0.25).unwrap()),
        (
            "capped_torus",
            Shape::capped_torus(1.0, 0.2, 120.0).unwrap(),
        ),
        (
            "capsule",
            Shape::capsule(v(-0.5, 0.0, 0.2), v(0.5, 0.7, 0.0), 0.3).unwrap(),
        ),
        ("cylinder", Shape::cylinder(0.5, 1.5).unwrap()),
        ("cone", Shape::cone(1.5, 0.8, 0.2).unwrap()),
        ("plane", Shape::plane(v(0.3, 1.0, -0.2), 0.4).unwrap()),
        ("ellipsoid", Shape::ellipsoid(v(1.0, 0.5, 0.7)).unwrap()),
        ("octahedron", Shape::octahedron(0.9).unwrap()),
        ("hex_prism", Shape::hex_prism(0.5, 1.0).unwrap()),
        ("tri_prism", Shape::tri_prism(0.5, 1.0).unwrap()),
        ("union", s.union(&b)),
        (
            "n-ary smooth union",
            Shape::union_all(
                vec![
                    s.clone(),
                    b.translate(v(0.7, 0.0, 0.0)).unwrap(),
                    Shape::torus(0.8, 0.1).unwrap(),
                ],
                0.2,
            )
            .unwrap(),
        ),
        ("intersection", s.intersection(&b, 0.0).unwrap()),
        (
            "folded smooth intersection",
            s.intersection(&b, 0.1)
                .unwrap()
                .intersection(&Shape::cylinder(0.4, 3.0).unwrap(), 0.1)
                .unwrap(),
        ),
        (
            "mixed intersections",
            s.intersection(&b, 0.1)
                .unwrap()
                .intersection(&Shape::cylinder(0.4, 3.0).unwrap(), 0.0)
                .unwrap(),
        ),
        ("difference", b.difference(&s, 0.0).unwrap()),
        (
            "folded smooth difference",
            b.difference(&s, 0.05)
                .unwrap()
                .difference(&Shape::cylinder(0.2, 3.0).unwrap(), 0.05)
                .unwrap(),
        ),
        ("round", b.round(0.1).unwrap()),
        ("onion", s.onion(0.05).unwrap()),
        (
            "elongate",
            Shape::torus(0.6, 0.2)
                .unwrap()
                .elongate(v(0.5, 0.0, 0.25))
                .unwrap(),
        ),
        (
            "elongate, one amount",
            s.elongate(Vec3::splat(0.3)).unwrap(),
        ),
        ("translate", b.translate(v(0.3, -0.2, 0.5)).unwrap()),
        ("rotate", b.rotate(v(1.0, 2.0, 0.5), 35.0).unwrap()),
        (
            "rotate by Euler angles",
            b.rotate_euler(v(10.0, 200.0, -30.0)).unwrap(),
        ),
        (
            "rotate by nothing",
            b.rotate(v(0.0, 1.0, 0.0), 0.0).unwrap(),
        ),
        ("scale", b.scale(1.5).unwrap()),
        ("scale_xyz", b.scale_xyz(v(1.0, 2.0, 0.5)).unwrap()),
        (
            "mirror",
            b.translate(v(0.6, 0.4, 0.0))
                .unwrap()
                .mirror(true, false, true),
        ),
        (
            "mirror across nothing",
            b.translate(v(0.6, 0.4, 0.0))
                .unwrap()
                .mirror(false, false, false),
        ),
        (
            "repeat",
            Shape::sphere(0.3)
                .unwrap()
                .repeat(v(1.0, 0.0, 1.2), None)
                .unwrap(),
        ),
        (
            "limited repeat",
            Shape::sphere(0.3)
                .unwrap()
                .repeat(Vec3::splat(0.9), Some([1, 2, 0]))
                .unwrap(),
        ),
        ("twist", b.twist(40.0).unwrap()),
        ("bend", b.bend(20.0).unwrap()),
        ("taper", b.taper(0.3).unwrap()),
        (
            "displace with its own bound",
            s.displace(&expr::parse("0.05*sin(10*x)*cos(7*y)").unwrap(), 0.05, None)
                .unwrap(),
        ),
        (
            "displace with a declared bound",
            s.displace(&expr::parse("0.05*sin(10*x)").unwrap(), 0.04, Some(0.6))
                .unwrap(),
        ),
        (
            "displace by an unbounded field",
            s.displace(&expr::parse("x*x*0.01").unwrap(), 0.02, None)
                .unwrap(),
        ),
        (
            "displace by a shape",
            b.displace(&Shape::torus(0.5, 0.1).unwrap(), 0.05, None)
                .unwrap(),
        ),
        (
            "blobs",
            Shape::blobs(blob_skeletons.clone(), Falloff::Cubic, 0.4).unwrap(),
        ),
        (
            "blobs quartic",
            Shape::blobs(blob_skeletons.clone(), Falloff::Quartic, 0.3).unwrap(),
        ),
        (
            "blobs cauchy",
            Shape::blobs(blob_skeletons, Falloff::Cauchy, 0.5).unwrap(),
        ),
        (
            "blobs of one radius",
            Shape::blobs(same_skeletons, Falloff::Cubic, 0.5).unwrap(),
        ),
        ("expr", expr::parse("sqrt(x*x + y*y + z*z) - 1").unwrap()),
        ("every operator", hand),
        ("nested operators", nested),
        ("variable", Shape::y()),
        ("constant", Shape::constant(-0.5).unwrap()),
        ("color", b.color(v(0.8, 0.2, 0.1)).unwrap()),
        (
            "color of a colour",
            b.color(v(0.8, 0.2, 0.1))
                .unwrap()
                .color(v(0.0, 1.0, 0.0))
                .unwrap(),
        ),
        ("shared subgraph", {
            let part = s
                .difference(&b.scale(0.5).unwrap(), 0.0)
                .unwrap()
                .color(v(0.1, 0.2, 0.3))
                .unwrap();
            Shape::union_all(
                vec![
                    part.clone(),
                    part.translate(v(1.2, 0.0, 0.0)).unwrap(),
                    part.rotate(v(0.0, 0.0, 1.0), 90.0).unwrap(),
                ],
                0.0,
            )
            .unwrap()
        }),
        ("infinite_cylinder", Shape::infinite_cylinder(0.4).unwrap()),
        ("erode", b.erode(0.1).unwrap()),
        ("dilate", b.dilate(0.1).unwrap()),
        ("orient", b.orient(v(1.0, 1.0, 0.0)).unwrap()),
        ("circular_array", b.circular_array(5, 1.5).unwrap()),
        (
            "bend_linear",
            b.bend_linear(
                v(-1.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 0.5, 0.0),
                sdfray_shape::Ease::from_name("in_out_quad").unwrap(),
            )
            .unwrap(),
        ),
        (
            "bend_radial",
            b.bend_radial(0.5, 1.5, 0.3, sdfray_shape::Ease::LINEAR)
                .unwrap(),
        ),
        (
            "wrap_around",
            b.wrap_around(-2.0, 2.0, Some(1.5), sdfray_shape::Ease::LINEAR)
                .unwrap(),
        ),
        (
            "transition_linear",
            Shape::transition_linear(
                &b,
                &Shape::sphere(1.0).unwrap(),
                v(0.0, 0.0, -1.0),
                v(0.0, 0.0, 1.0),
                sdfray_shape::Ease::from_name("out_bounce").unwrap(),
            )
            .unwrap(),
        ),
        (
            "transition_radial",
            Shape::transition_radial(
                &b,
                &Shape::sphere(1.0).unwrap(),
                0.0,
                1.0,
                sdfray_shape::Ease::LINEAR,
            )
            .unwrap(),
        ),
        (
            "extrude of a polygon",
            Shape::polygon(vec![
                glam::Vec2::new(0.0, 0.0),
                glam::Vec2::new(1.0, 0.2),
                glam::Vec2::new(0.3, 0.9),
            ])
            .unwrap()
            .extrude(0.4)
            .unwrap(),
        ),
        (
            "text with holes",
            Shape::text("Ab8", None, 0.7, Some(0.005)).unwrap(),
        ),
        (
            "revolve of a rectangle",
            Shape::rectangle(glam::Vec2::new(0.2, 0.5))
                .unwrap()
                .revolve(1.0)
                .unwrap(),
        ),
        (
            "slab",
            Shape::slab([Some(-1.0), None, Some(0.0)], [Some(1.0), None, None], 0.1).unwrap(),
        ),
        ("rounded_x", Shape::rounded_x(1.2, 0.1).unwrap()),
        ("vesica", Shape::vesica(1.0, 0.3).unwrap()),
        (
            "rounded_rectangle",
            Shape::rounded_rectangle(glam::Vec2::new(2.0, 1.0), [0.1, 0.2, 0.3, 0.4]).unwrap(),
        ),
        (
            "rounded_rectangle of one radius",
            Shape::rounded_rectangle(glam::Vec2::new(2.0, 1.0), [0.25; 4]).unwrap(),
        ),
        ("pie", Shape::pie(1.0, 100.0).unwrap()),
        ("arc", Shape::arc(1.0, 0.2, 250.0).unwrap()),
        ("moon", Shape::moon(1.0, 0.8, 0.5).unwrap()),
        ("heart", Shape::heart(1.2).unwrap()),
        ("egg", Shape::egg(1.0, 0.2).unwrap()),
        ("horseshoe", Shape::horseshoe(1.0, 120.0, 0.5, 0.2).unwrap()),
        ("rounded_cross", Shape::rounded_cross(1.0, 1.6).unwrap()),
        (
            "quadratic_bezier",
            Shape::quadratic_bezier(
                glam::Vec2::new(-1.0, 0.0),
                glam::Vec2::new(0.0, 1.0),
                glam::Vec2::new(1.0, 0.2),
                0.1,
            )
            .unwrap(),
        ),
        (
            "line",
            Shape::line(glam::Vec2::new(1.0, 1.0), glam::Vec2::new(0.0, 0.5)).unwrap(),
        ),
        (
            "ellipse",
            Shape::ellipse(glam::Vec2::new(1.0, 0.4)).unwrap(),
        ),
        ("parabola", Shape::parabola(0.7).unwrap()),
        (
            "parabola_segment",
            Shape::parabola_segment(1.0, 2.0).unwrap(),
        ),
        (
            "cubic_bezier",
            Shape::cubic_bezier(
                glam::Vec2::new(-1.0, 0.0),
                glam::Vec2::new(0.0, 1.0),
                glam::Vec2::new(1.0, -1.0),
                glam::Vec2::new(1.5, 0.2),
                0.1,
            )
            .unwrap(),
        ),
    ]
}

#[test]
fn every_node_type_round_trips() {
    let parts = every_node();
    for (name, shape) in &parts {
        round_trip(name, shape);
    }
    let all = Shape::union_all(parts.iter().map(|(_, s)| s.clone()).collect(), 0.0).unwrap();
    let desc = round_trip("everything", &all);
    // Every type of the schema but `vm` and `image` (file references) is written.
    let mut seen = std::collections::BTreeSet::new();
    let mut stack = vec![&desc];
    while let Some(d) = stack.pop() {
        seen.insert(d.type_name());
        stack.extend(d.children());
    }
    for name in ShapeDesc::TYPE_NAMES {
        assert!(
            *name == "vm"
                || *name == "image"
                || ShapeDesc::EXPANDED.contains(name)
                || seen.contains(name),
            "no `{name}` node was written"
        );
    }
}

#[test]
fn descriptions_say_what_the_graph_says() {
    use sdfray_scene::{BlobFalloff, ScalarOrList, ScalarOrVec3};
    let b = Shape::cube(v(1.0, 2.0, 3.0)).unwrap();
    let desc = ShapeDesc::describe(&b.elongate(v(0.5, 0.0, 1.0)).unwrap()).unwrap();
    match desc {
        ShapeDesc::Elongate { amount, .. } => {
            assert_eq!(amount, ScalarOrVec3::Vector([0.5, 0.0, 1.0]));
        }
        other => panic!("{other:?}"),
    }
    // a & b & c is one intersection of three; a smooth one breaks the fold.
    let (p, q, r) = (
        Shape::sphere(1.0).unwrap(),
        Shape::sphere(0.5).unwrap(),
        Shape::sphere(0.25).unwrap(),
    );
    let folded = p
        .intersection(&q, 0.0)
        .unwrap()
        .intersection(&r, 0.0)
        .unwrap();
    assert_eq!(ShapeDesc::describe(&folded).unwrap().children().len(), 3);
    let mixed = p
        .intersection(&q, 0.1)
        .unwrap()
        .intersection(&r, 0.0)
        .unwrap();
    let mixed = ShapeDesc::describe(&mixed).unwrap();
    assert_eq!(mixed.children().len(), 2);
    assert_eq!(mixed.children()[0].type_name(), "intersection");
    // Rotations are written as an axis and an angle.
    let rotated = ShapeDesc::describe(&b.rotate(v(0.0, 0.0, 2.0), 90.0).unwrap()).unwrap();
    match rotated {
        ShapeDesc::Rotate {
            axis: Some(axis),
            degrees: Some(degrees),
            euler: None,
            ..
        } => {
            assert_eq!(axis, [0.0, 0.0, 1.0]);
            assert!((degrees - 90.0).abs() < 1e-4, "{degrees}");
        }
        other => panic!("{other:?}"),
    }
    // Blobs: points first, then segments; one radius when all agree.
    let sk = |a: Vec3, b: Vec3, radius: f32| Skeleton {
        a,
        b,
        radius,
        energy: 1.0,
    };
    let blobs = Shape::blobs(
        vec![
            sk(Vec3::ZERO, Vec3::X, 1.0),
            sk(Vec3::Y, Vec3::Y, 2.0),
            sk(Vec3::Z, Vec3::Z, 1.0),
        ],
        Falloff::Quartic,
        0.5,
    )
    .unwrap();
    match ShapeDesc::describe(&blobs).unwrap() {
        ShapeDesc::Blobs {
            points,
            segments,
            radius,
            energy,
            falloff,
            ..
        } => {
            assert_eq!(points, vec![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
            assert_eq!(segments, vec![[[0.0; 3], [1.0, 0.0, 0.0]]]);
            assert_eq!(radius, ScalarOrList::List(vec![2.0, 1.0, 1.0]));
            assert_eq!(energy, ScalarOrList::Scalar(1.0));
            assert_eq!(falloff, BlobFalloff::Quartic);
        }
        other => panic!("{other:?}"),
    }
    // Shared parts are written at each use.
    let s = Shape::sphere(1.0).unwrap();
    let twice = s.union(&s);
    assert_eq!(twice.node_count(), 2);
    assert_eq!(ShapeDesc::describe(&twice).unwrap().node_count(), 3);
}

/// A grid stand-in: a sphere of radius 1 as a "sampled" field.
#[derive(Debug)]
struct BallGrid;

impl GridField for BallGrid {
    fn value(&self, p: Vec3) -> f32 {
        p.length() - 1.0
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        (p.length() - 1.0, p.normalize_or_zero())
    }
    fn range(&self, region: &Aabb) -> (f32, f32) {
        (
            region.distance(Vec3::ZERO) - 1.0,
            region.max_distance(Vec3::ZERO) - 1.0,
        )
    }
    fn slope(&self, _region: &Aabb) -> f32 {
        1.0
    }
    fn bounds(&self) -> Aabb {
        Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
    }
    fn lipschitz(&self) -> f32 {
        1.0
    }
    fn exactness(&self) -> Exactness {
        Exactness::Exact
    }
    fn describe(&self) -> String {
        "test ball".into()
    }
}

fn unwritable(shape: &Shape) -> (String, &'static str, String) {
    match ShapeDesc::describe_named(shape, "out.toml") {
        Err(e @ SceneError::Unwritable { .. }) => {
            let text = e.to_string();
            let SceneError::Unwritable {
                node_path, node, ..
            } = e
            else {
                unreachable!()
            };
            (node_path, node, text)
        }
        other => panic!("expected an Unwritable error, got {other:?}"),
    }
}

#[test]
fn nodes_without_a_place_in_the_schema_are_named() {
    let s = Shape::sphere(1.0).unwrap();
    let grid = Shape::grid(Arc::new(BallGrid));
    let (path, node, text) = unwritable(&s.union(&grid.translate(Vec3::X).unwrap()));
    assert_eq!((path.as_str(), node), ("shape.children[1].shape", "grid"));
    assert!(
        text.starts_with("out.toml: shape.children[1].shape: grid nodes cannot be written"),
        "{text}"
    );
    // An expression over a shape.
    let mixed = Shape::binary(BinaryOp::Add, &Shape::x(), &s);
    let (path, node, text) = unwritable(&s.difference(&mixed, 0.0).unwrap());
    assert_eq!((path.as_str(), node), ("shape.children[1]", "sphere"));
    assert!(text.contains("expression"), "{text}");
    // The colour of a grid: the grid is named at the colour's place.
    let (path, node, _) = unwritable(&grid.color(Vec3::ONE).unwrap());
    assert_eq!((path.as_str(), node), ("shape", "grid"));
    // A union with no children (only from a raw node).
    let empty = Shape::from_node(sdfray_shape::Node::Union {
        children: vec![],
        k: 0.0,
    });
    let (_, node, _) = unwritable(&empty);
    assert_eq!(node, "union");
}

/// A sphere displaced by `by`: an expression inside a shape.
fn displaced_by(by: &Shape) -> Shape {
    Shape::sphere(1.0)
        .unwrap()
        .translate(Vec3::X)
        .unwrap()
        .displace(by, 0.1, Some(1.0))
        .unwrap()
}

#[test]
fn oversized_and_deep_graphs_are_refused() {
    // A shared expression doubled 19 times: 2^19 terms, over 2 MiB of text.
    let mut e = Shape::x();
    for _ in 0..19 {
        e = Shape::binary(BinaryOp::Add, &e, &e);
    }
    let (path, _, text) = unwritable(&displaced_by(&e));
    assert_eq!(path, "shape.by");
    assert!(text.contains("longer than"), "{text}");
    // Doubled 40 times, or 2^40 spheres: too many nodes, found before any is written.
    for _ in 19..40 {
        e = Shape::binary(BinaryOp::Add, &e, &e);
    }
    let mut u = Shape::sphere(1.0).unwrap();
    for _ in 0..40 {
        u = u.union(&u.translate(Vec3::X).unwrap());
    }
    for huge in [e, u] {
        match ShapeDesc::describe(&huge) {
            Err(SceneError::Invalid { path, message, .. }) => {
                assert_eq!(path, "shape");
                assert!(message.contains("written out"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }
    // Deeper than a scene file holds.
    let mut t = Shape::sphere(1.0).unwrap();
    for _ in 0..2 * MAX_DEPTH {
        t = t.translate(Vec3::X).unwrap();
    }
    match ShapeDesc::describe(&t) {
        Err(SceneError::Invalid { message, .. }) => {
            assert!(message.contains("deeper than"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // The deepest tree that fits is described (and built back inside `describe`).
    let mut t = Shape::sphere(1.0).unwrap();
    for _ in 1..MAX_DEPTH {
        t = t.translate(Vec3::X).unwrap();
    }
    let desc = ShapeDesc::describe(&t).unwrap();
    assert_eq!(desc.depth(), MAX_DEPTH);
}
