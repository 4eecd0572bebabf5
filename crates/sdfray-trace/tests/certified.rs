//! No false hits on any field: every hit of every tracer is either a point
//! where `|f| ≤ ε·L` (the value test) or lies within the bracket tolerance of
//! a sign change over which the field is continuous (a finite local bound).
//! Fields with poles (division), NaN regions (`sqrt`, `ln` of negative
//! values) and unbounded slopes (`exp`), as expressions and as `.vm` models.
//! On shapes with true bounds, conservative tracers land within tolerance of
//! the first root on grazing rays at small spheres and thin plates, and
//! never past it.

use glam::Vec3;
use sdfray_eval::{IntervalEvaluator, ScalarEvaluator};
use sdfray_shape::{expr, vm, Shape};
use sdfray_tape::Tape;
use sdfray_trace::{trace_image, trace_rays, Camera, Method, Outcome, Settings, Summary};

const EPS: f32 = 1e-4;

fn settings(method: Method) -> Settings {
    Settings {
        method,
        eps: EPS,
        max_steps: 2000,
        t_max: 30.0,
        ..Settings::default()
    }
}

/// The bracket tolerance the tracers refine crossings to.
fn tolerance(t: f32) -> f32 {
    (EPS * 0.1).max(t.abs() * 4.0 * f32::EPSILON)
}

/// Whether the hit at `t` on the ray is a surface: the value test, or a sign
/// change within the tolerance over which the field has a finite bound.
fn is_surface(tape: &Tape, o: Vec3, d: Vec3, t: f32) -> Result<(), String> {
    let mut scalar = ScalarEvaluator::new(tape);
    let mut interval = IntervalEvaluator::new(tape);
    let l = {
        let l = tape.lipschitz();
        if l.is_finite() && l > 0.0 {
            l
        } else {
            1.0
        }
    };
    let at = |t: f32| o + d * t;
    let p = at(t);
    let f = scalar.eval(p.x, p.y, p.z);
    if f.is_finite() && f.abs() <= EPS * l * 1.001 {
        return Ok(());
    }
    let h = tolerance(t) + 8.0 * t.abs() * f32::EPSILON;
    let (a, b) = (at(t - h), at(t + h));
    let (fa, fb) = (scalar.eval(a.x, a.y, a.z), scalar.eval(b.x, b.y, b.z));
    let crosses = fa.is_finite() && fb.is_finite() && (fa <= 0.0) != (fb <= 0.0);
    let bound = interval.segment_bound(a, b);
    if crosses && bound.is_finite() {
        return Ok(());
    }
    Err(format!(
        "t {t}: f {f}, f(t−{h}) {fa}, f(t+{h}) {fb}, local bound {bound}"
    ))
}

fn boxed(shape: Shape) -> Shape {
    shape
        .intersection(&Shape::cube(Vec3::splat(4.0)).unwrap(), 0.0)
        .unwrap()
}

fn hostile_fields() -> Vec<(&'static str, Shape)> {
    let e = |text: &str| boxed(expr::parse(text).unwrap());
    let m = |text: &str| boxed(vm::parse(text, "test.vm").unwrap());
    vec![
        // A pole at the box's face x = −2: the case that made false hits.
        ("division", e("(x*x + y*y + z*z - 1) / (2 + x)")),
        // A pole in front of the surface: f jumps from +∞ to −∞ at x = 0.3.
        ("pole", e("1 / (x - 0.3) + 2")),
        // −∞ at the origin, a true root on the sphere r² = e^0.5.
        ("ln", e("ln(x*x + y*y + z*z) - 0.5")),
        // NaN for x < −1, a root at x = 0.
        ("ln of negatives", e("ln(x + 1)")),
        // NaN outside the ball r² > 0.5, the surface inside it.
        ("sqrt of negatives", e("0.3 - sqrt(0.5 - x*x - y*y - z*z)")),
        // NaN for x < 0 with the surface at x = 0.25 beyond.
        ("sqrt edge", e("sqrt(x) - 0.5 + 0*y")),
        // Unbounded slope.
        ("exp", e("exp(3*x) - 2 + y*y*0.1")),
        // .vm models with div, ln and exp.
        (
            "vm div",
            m(
                "_0 var-x\n_1 var-y\n_2 var-z\n_3 mul _0 _0\n_4 mul _1 _1\n_5 add _3 _4\n\
               _6 mul _2 _2\n_7 add _5 _6\n_8 const 1\n_9 sub _7 _8\n_a const 0.5\n\
               _b sub _0 _a\n_c div _9 _b\n",
            ),
        ),
        (
            "vm ln exp",
            m(
                "_0 var-x\n_1 var-y\n_2 exp _0\n_3 ln _1\n_4 add _2 _3\n_5 const 1.5\n\
               _6 sub _4 _5\n",
            ),
        ),
    ]
}

#[test]
fn no_tracer_reports_a_hit_that_is_not_a_surface() {
    let camera = Camera {
        position: Vec3::new(0.3, 0.4, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov: 45.0,
        projection: sdfray_trace::Projection::Perspective,
    };
    let (w, h) = (48u32, 48u32);
    let frame = camera.frame(w, h).unwrap();
    for (name, shape) in hostile_fields() {
        let tape = Tape::new(&shape).unwrap();
        for method in Method::ALL {
            // The planar correction extrapolates past the last sample on
            // purpose (a heuristic, labelled so).
            if method == Method::SpherePlanar {
                continue;
            }
            let results = trace_image(&tape, &frame, &settings(method), None).unwrap();
            let mut bad = Vec::new();
            for (i, r) in results.iter().enumerate() {
                if r.outcome != Outcome::Hit {
                    continue;
                }
                let d = frame.pixel_direction(i as u32 % w, i as u32 / w);
                if let Err(why) = is_surface(&tape, camera.position, d, r.t) {
                    bad.push(format!("pixel {i}: {why}"));
                }
            }
            let s = Summary::of(&results);
            assert!(
                bad.is_empty(),
                "{name}, {}: {} of {} hits are not surfaces, e.g. {}",
                method.name(),
                bad.len(),
                s.hits,
                bad[0]
            );
        }
    }
}

#[test]
fn nan_fields_give_invalid_rays_not_hits() {
    // Every ray from this camera meets the NaN region before any surface.
    let shape = expr::parse("0.3 - sqrt(0.5 - x*x - y*y - z*z)").unwrap();
    let tape = Tape::new(&shape).unwrap();
    let o = vec![Vec3::new(0.0, 0.0, 3.0); 3];
    let d = vec![
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(0.1, 0.0, -1.0).normalize(),
        Vec3::new(0.0, -0.15, -1.0).normalize(),
    ];
    for method in Method::ALL {
        let r = trace_rays(&tape, &o, &d, &settings(method)).unwrap();
        for (k, r) in r.iter().enumerate() {
            assert_eq!(
                r.outcome,
                Outcome::Invalid,
                "{} ray {k}: {r:?}",
                method.name()
            );
            assert!(r.t.is_infinite());
        }
    }
}

#[test]
fn a_pole_is_not_a_surface() {
    // 1/x changes sign at x = 0 without a root; rays along x cross it.
    let shape = expr::parse("1 / x + 0*y").unwrap();
    let tape = Tape::new(&shape).unwrap();
    let o = vec![Vec3::new(2.0, 0.1, 0.0), Vec3::new(3.0, -0.2, 0.3)];
    let d = vec![
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(-1.0, 0.01, 0.0).normalize(),
    ];
    for method in Method::ALL {
        let r = trace_rays(&tape, &o, &d, &settings(method)).unwrap();
        for (k, r) in r.iter().enumerate() {
            assert_ne!(r.outcome, Outcome::Hit, "{} ray {k}: {r:?}", method.name());
        }
    }
}

#[test]
fn segment_tracing_without_any_bound_marks_its_rays_uncertified() {
    // The pole's neighbourhood has no finite bound on any segment across it.
    let shape = boxed(expr::parse("1 / (x - 0.3) + 2").unwrap());
    let tape = Tape::new(&shape).unwrap();
    let o = vec![Vec3::new(1.5, 0.0, 0.0)];
    let d = vec![Vec3::new(-1.0, 0.0, 0.0)];
    let r = trace_rays(&tape, &o, &d, &settings(Method::Segment)).unwrap()[0];
    assert!(!r.certified, "{r:?}");
    // Beyond the pole f = 1/(x − 0.3) + 2 is negative until x = −0.2 and
    // positive after: the ray is inside after the pole, not at a surface.
    assert_ne!(
        (r.outcome, (r.t - 1.8).abs() < 1e-3),
        (Outcome::Hit, true),
        "{r:?}"
    );
}

/// The first root t ≥ 0 of the ray with the box of half-extents `h`
/// (centred at the origin), or `None`.
fn box_hit(o: Vec3, d: Vec3, h: Vec3) -> Option<f32> {
    let (o, d, h) = (o.as_dvec3(), d.as_dvec3(), h.as_dvec3());
    let inv = 1.0 / d;
    let (a, b) = ((-h - o) * inv, (h - o) * inv);
    let (t0, t1) = (a.min(b).max_element(), a.max(b).min_element());
    (t0 <= t1 && t0 >= 0.0).then_some(t0 as f32)
}

fn sphere_hit(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let (o, d, c) = (o.as_dvec3(), d.as_dvec3(), c.as_dvec3());
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - f64::from(r) * f64::from(r));
    (disc >= 0.0 && -b - disc.sqrt() >= 0.0).then(|| (-b - disc.sqrt()) as f32)
}

#[test]
fn conservative_hits_land_within_tolerance_of_the_first_root_on_grazing_rays() {
    let plate_half = Vec3::new(1.0, 0.002, 1.0);
    let plate = Shape::cube(plate_half * 2.0).unwrap();
    let (c, radius) = (Vec3::new(0.0, 0.0, 0.0), 0.05f32);
    let small = Shape::sphere(radius).unwrap();
    type Exact = Box<dyn Fn(Vec3, Vec3) -> Option<f32>>;
    type Case = (&'static str, Shape, Exact, Vec<(Vec3, Vec3)>);
    let cases: Vec<Case> = vec![
        (
            "thin plate",
            plate,
            Box::new(move |o, d| box_hit(o, d, plate_half)),
            // Rays descending onto the plate at grazing angles.
            (0..400)
                .map(|i| {
                    let s = 1e-4 + i as f32 * 5e-5;
                    let z = (i % 7) as f32 * 0.1 - 0.3;
                    (
                        Vec3::new(-3.0, 0.002 + 2.5 * s, z),
                        Vec3::new(1.0, -s, 0.0).normalize(),
                    )
                })
                .collect(),
        ),
        (
            "small sphere",
            small,
            Box::new(move |o, d| sphere_hit(o, d, c, radius)),
            // Rays passing the sphere at offsets around its radius.
            (0..400)
                .map(|i| {
                    let off = radius * (0.9 + i as f32 * 0.0005);
                    let a = i as f32 * 0.37;
                    let o = Vec3::new(off * a.cos(), off * a.sin(), 2.0);
                    (o, Vec3::new(0.0, 0.0, -1.0))
                })
                .collect(),
        ),
    ];
    for (name, shape, exact, rays) in cases {
        let tape = Tape::new(&shape).unwrap();
        let mut scalar = ScalarEvaluator::new(&tape);
        let (o, d): (Vec<Vec3>, Vec<Vec3>) = rays.iter().copied().unzip();
        for method in Method::ALL.into_iter().filter(|m| m.is_conservative()) {
            let results = trace_rays(&tape, &o, &d, &settings(method)).unwrap();
            for (k, r) in results.iter().enumerate() {
                let truth = exact(o[k], d[k]);
                let what = format!(
                    "{name}, {}, ray {k}: {r:?}, first root {truth:?}",
                    method.name()
                );
                match (r.outcome, truth) {
                    (Outcome::Hit, Some(t)) => {
                        let tol = 2.0 * tolerance(t) + 4.0 * t * f32::EPSILON;
                        assert!(r.t <= t + tol, "past the first root: {what}");
                        let p = o[k] + d[k] * r.t;
                        // Exact SDFs: the value is the distance to the surface.
                        let f = scalar.eval(p.x, p.y, p.z);
                        assert!(
                            (r.t - t).abs() <= tol || f.abs() <= EPS * 1.001,
                            "neither near the root nor within ε of the surface: {what}"
                        );
                    }
                    (Outcome::Hit, None) => {
                        let p = o[k] + d[k] * r.t;
                        let f = scalar.eval(p.x, p.y, p.z);
                        assert!(f.abs() <= EPS * 1.001, "a hit with no root: {what}");
                    }
                    (_, Some(t)) => {
                        // A ray whose chord is long enough to be certain of.
                        let p = o[k] + d[k] * (t + 1e-3);
                        assert!(
                            scalar.eval(p.x, p.y, p.z) > -1e-4,
                            "skipped the surface: {what}"
                        );
                    }
                    (_, None) => {}
                }
            }
        }
    }
}

#[test]
fn the_brute_force_reference_matches_analytic_hits_and_never_runs_out_of_steps() {
    let shape = Shape::sphere(1.0)
        .unwrap()
        .union(&Shape::cube(Vec3::new(3.0, 0.02, 3.0)).unwrap());
    let tape = Tape::new(&shape).unwrap();
    let camera = Camera {
        position: Vec3::new(0.5, 1.5, 4.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov: 50.0,
        projection: sdfray_trace::Projection::Perspective,
    };
    let (w, h) = (40u32, 30u32);
    let frame = camera.frame(w, h).unwrap();
    let reference =
        sdfray_trace::reference_image(&tape, &frame, &settings(Method::Sphere)).unwrap();
    let mut agree = 0;
    for (i, r) in reference.iter().enumerate() {
        let d = frame.pixel_direction(i as u32 % w, i as u32 / w);
        let o = camera.position;
        let truth = [
            sphere_hit(o, d, Vec3::ZERO, 1.0),
            box_hit(o, d, Vec3::new(1.5, 0.01, 1.5)),
        ]
        .into_iter()
        .flatten()
        .reduce(f32::min);
        assert_ne!(r.outcome, Outcome::Exhausted, "ray {i}: {r:?}");
        if (r.outcome == Outcome::Hit) == truth.is_some() {
            agree += 1;
        }
        if let (Outcome::Hit, Some(t)) = (r.outcome, truth) {
            assert!((r.t - t).abs() < 1e-3, "ray {i}: {r:?} against {t}");
        }
    }
    assert!(
        agree * 1000 >= reference.len() * 999,
        "{agree} of {}",
        reference.len()
    );
    let traced = trace_image(&tape, &frame, &settings(Method::Segment), None).unwrap();
    assert_eq!(sdfray_trace::hit_agreement(&traced, &reference), 1.0);
}
