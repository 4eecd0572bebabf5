//! Tracer correctness: analytic depths for every method, a torture suite
//! against brute force for every conservative method, the planar correction
//! on a plane, and the cone pass against true first hits.

use glam::{DVec3, Vec3};
use sdfray_eval::ScalarEvaluator;
use sdfray_shape::Shape;
use sdfray_tape::Tape;
use sdfray_trace::{
    cone_pass, trace_image, trace_rays, Camera, Method, Outcome, Refiner, Settings,
};

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let p = Vec3::new(self.unit(), self.unit(), self.unit()) * 2.0 - Vec3::ONE;
            if p.length_squared() > 0.01 && p.length_squared() < 1.0 {
                return p.normalize();
            }
        }
    }
}

fn settings(method: Method) -> Settings {
    Settings {
        method,
        eps: 1e-5,
        max_steps: 4000,
        t_max: 50.0,
        min_step: 1e-5,
        march_step: 0.0,
        ..Settings::default()
    }
}

/// Smallest root t ≥ 0 of a function of t in f64 by dense sampling and bisection.
fn first_root(f: impl Fn(f64) -> f64, t_max: f64, h: f64) -> Option<f64> {
    let mut t = 0.0;
    let mut ft = f(0.0);
    while t < t_max {
        let t2 = t + h;
        let f2 = f(t2);
        if (ft > 0.0) != (f2 > 0.0) {
            let (mut a, mut b) = (t, t2);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if (f(m) > 0.0) == (ft > 0.0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        t = t2;
        ft = f2;
    }
    None
}

/// The exact first hit (f64) of a ray and the unit normal there.
type ExactHit = Box<dyn Fn(DVec3, DVec3) -> Option<(f64, DVec3)>>;

struct Case {
    name: &'static str,
    shape: Shape,
    /// Exact first hit (f64) for a ray, and the unit normal there.
    exact: ExactHit,
}

fn cases() -> Vec<Case> {
    let sphere = |o: DVec3, d: DVec3| {
        let b = o.dot(d);
        let c = o.length_squared() - 1.0;
        let disc = b * b - c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let t = if -b - s >= 0.0 { -b - s } else { -b + s };
        (t >= 0.0).then(|| (t, (o + d * t).normalize()))
    };
    let cube = |o: DVec3, d: DVec3| {
        let h = DVec3::new(0.8, 0.5, 0.6);
        let inv = DVec3::ONE / d;
        let (a, b) = ((-h - o) * inv, (h - o) * inv);
        let (t0, t1) = (a.min(b).max_element(), a.max(b).min_element());
        if t0 > t1 || t1 < 0.0 {
            return None;
        }
        let t = if t0 >= 0.0 { t0 } else { t1 };
        let p = o + d * t;
        let q = (p / h).abs();
        let axis = if q.x >= q.y && q.x >= q.z {
            0
        } else if q.y >= q.z {
            1
        } else {
            2
        };
        let mut n = DVec3::ZERO;
        n[axis] = p[axis].signum();
        Some((t, n))
    };
    let plane_n = DVec3::new(0.2, 1.0, -0.3).normalize();
    let plane = move |o: DVec3, d: DVec3| {
        let denom = plane_n.dot(d);
        let t = (-0.1 - plane_n.dot(o)) / denom;
        (t >= 0.0 && t.is_finite()).then_some((t, plane_n))
    };
    let torus = |o: DVec3, d: DVec3| {
        // The quartic (|p|² + R² − r²)² − 4R²(x² + z²) along the ray.
        let (big, small) = (1.0f64, 0.35f64);
        let q = |t: f64| {
            let p = o + d * t;
            let k = p.length_squared() + big * big - small * small;
            k * k - 4.0 * big * big * (p.x * p.x + p.z * p.z)
        };
        let t = first_root(q, 20.0, 1e-3)?;
        let p = o + d * t;
        let c = DVec3::new(p.x, 0.0, p.z).normalize() * big;
        Some((t, (p - c).normalize()))
    };
    vec![
        Case {
            name: "sphere",
            shape: Shape::sphere(1.0).unwrap(),
            exact: Box::new(sphere),
        },
        Case {
            name: "box",
            shape: Shape::cube(Vec3::new(1.6, 1.0, 1.2)).unwrap(),
            exact: Box::new(cube),
        },
        Case {
            name: "plane",
            shape: Shape::plane(Vec3::new(0.2, 1.0, -0.3), -0.1).unwrap(),
            exact: Box::new(plane),
        },
        Case {
            name: "torus",
            shape: Shape::torus(1.0, 0.35).unwrap(),
            exact: Box::new(torus),
        },
    ]
}

#[test]
fn every_tracer_finds_analytic_depths_from_outside_and_inside() {
    for case in cases() {
        let tape = Tape::new(&case.shape).unwrap();
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let mut origins = Vec::new();
        let mut dirs = Vec::new();
        for k in 0..400 {
            let (o, d) = if k % 4 == 3 && case.name != "plane" {
                // From inside: a point near the centre (for the torus, inside its tube).
                let o = if case.name == "torus" {
                    Vec3::new(1.0, 0.0, 0.0) + rng.dir() * 0.1
                } else {
                    rng.dir() * 0.2
                };
                (o, rng.dir())
            } else {
                // From outside, aimed near the shape at many angles.
                let o = rng.dir() * 4.0;
                let target = rng.dir() * 0.9;
                (o, (target - o).normalize())
            };
            origins.push(o);
            dirs.push(d);
        }
        for method in Method::ALL {
            let s = settings(method);
            let results = trace_rays(&tape, &origins, &dirs, &s).unwrap();
            let mut checked = 0;
            for ((o, d), r) in origins.iter().zip(&dirs).zip(&results) {
                let exact = (case.exact)(o.as_dvec3(), d.as_dvec3());
                let Some((t_exact, n)) = exact else {
                    assert_ne!(
                        r.outcome,
                        Outcome::Hit,
                        "{} {}: hit where there is nothing",
                        case.name,
                        method.name()
                    );
                    continue;
                };
                let cos = n.dot(d.as_dvec3()).abs();
                if cos < 0.05 {
                    continue; // tangent rays: tolerance unbounded, covered by the torture suite
                }
                assert_eq!(
                    r.outcome,
                    Outcome::Hit,
                    "{} {}: missed t = {t_exact} (cos {cos})",
                    case.name,
                    method.name()
                );
                // Stated tolerance: ε/|cos θ| for distance-stopping tracers, plus the
                // minimum step for segment tracing; bracketing is tighter still.
                let tol = 2.0 * s.eps as f64 / cos + s.min_step as f64 + 2e-6 * t_exact;
                assert!(
                    (r.t as f64 - t_exact).abs() <= tol,
                    "{} {}: t = {} exact {t_exact} (tolerance {tol})",
                    case.name,
                    method.name(),
                    r.t
                );
                checked += 1;
            }
            assert!(
                checked > 100,
                "{} {}: only {checked} rays checked",
                case.name,
                method.name()
            );
        }
    }
}

#[test]
fn refiners_tighten_sphere_tracing_hits() {
    let tape = Tape::new(&Shape::sphere(1.0).unwrap()).unwrap();
    let mut rng = Rng(99);
    let mut origins = Vec::new();
    let mut dirs = Vec::new();
    for _ in 0..200 {
        let o = rng.dir() * 3.0;
        origins.push(o);
        dirs.push((rng.dir() * 0.6 - o).normalize());
    }
    for refiner in [
        Refiner::Bisection,
        Refiner::Illinois,
        Refiner::Itp,
        Refiner::Newton,
    ] {
        let s = Settings {
            method: Method::Sphere,
            eps: 1e-3,
            refine: Some(refiner),
            ..Settings::default()
        };
        let results = trace_rays(&tape, &origins, &dirs, &s).unwrap();
        for ((o, d), r) in origins.iter().zip(&dirs).zip(&results) {
            let (o, d) = (o.as_dvec3(), d.as_dvec3());
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            if disc < 0.02 {
                continue;
            }
            let t = -b - disc.sqrt();
            // Unrefined, ε = 1e-3 stops up to 1e-3/cos early; refined lands within ε/10.
            assert!(
                (r.t as f64 - t).abs() < 1.5e-4,
                "{}: t {} exact {t}",
                refiner.name(),
                r.t
            );
        }
    }
}

/// Brute force: dense march of step `h` on the scalar field, then bisection.
fn brute_first_hit(
    eval: &mut ScalarEvaluator,
    o: Vec3,
    d: Vec3,
    t_max: f32,
    h: f32,
) -> Option<f32> {
    let f = |e: &mut ScalarEvaluator, t: f32| {
        let p = o + d * t;
        e.eval(p.x, p.y, p.z)
    };
    let mut t = 0.0f32;
    let f0 = f(eval, 0.0);
    let sign = f0.signum();
    while t < t_max {
        let t2 = t + h;
        if f(eval, t2) * sign <= 0.0 {
            let (mut a, mut b) = (t, t2);
            for _ in 0..30 {
                let m = 0.5 * (a + b);
                if f(eval, m) * sign > 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        t = t2;
    }
    None
}

#[test]
fn conservative_tracers_never_skip_the_first_surface() {
    let v = Vec3::new;
    let plate = Shape::cube(v(2.0, 0.01, 2.0)).unwrap();
    let shell = Shape::sphere(0.8)
        .unwrap()
        .onion(0.005)
        .unwrap()
        .translate(v(0.0, 0.0, 3.0))
        .unwrap();
    let big = Shape::sphere(1.0)
        .unwrap()
        .translate(v(0.0, 0.0, -3.0))
        .unwrap();
    let small = Shape::sphere(0.04)
        .unwrap()
        .translate(v(0.3, 0.95, -4.2))
        .unwrap();
    let scenes: Vec<(&str, Shape)> = vec![
        ("thin plate", plate.rotate(v(1.0, 0.0, 0.3), 35.0).unwrap()),
        ("thin shell", shell),
        ("small behind large", big.union(&small)),
        (
            "plates in a row",
            Shape::union_all(
                (0..6)
                    .map(|i| {
                        Shape::cube(v(1.5, 1.5, 0.008))
                            .unwrap()
                            .translate(v(0.0, 0.0, i as f32 * 0.3))
                            .unwrap()
                    })
                    .collect(),
                0.0,
            )
            .unwrap(),
        ),
        ("grazing sphere", Shape::sphere(1.0).unwrap()),
        // A warp whose interval bounds are loose: segment tracing then leans on
        // the global bound, which must keep it conservative too.
        (
            "twisted bar",
            Shape::cube(v(0.9, 2.5, 0.3)).unwrap().twist(90.0).unwrap(),
        ),
    ];
    let mut rng = Rng(0xfeed_beef_cafe_f00d);
    for (name, shape) in scenes {
        let tape = Tape::new(&shape).unwrap();
        let mut eval = ScalarEvaluator::new(&tape);
        let bounds = shape.bounds();
        let centre = bounds.center();
        let (mut origins, mut dirs, mut truth) = (Vec::new(), Vec::new(), Vec::new());
        while origins.len() < 300 {
            let o = centre + rng.dir() * 6.0;
            let target = if name == "grazing sphere" {
                // Aim at the silhouette: closest approach 1 ± 0.01.
                let d0 = (-o).normalize();
                let side = d0.cross(rng.dir()).normalize();
                side * (1.0 + (rng.unit() - 0.5) * 0.02)
            } else {
                centre + rng.dir() * bounds.max.distance(bounds.min) * 0.45 * rng.unit()
            };
            let d = (target - o).normalize();
            // Skip rays whose closest approach is within 10ε of a surface without crossing.
            let bf = brute_first_hit(&mut eval, o, d, 12.0, 5e-4);
            let near_miss = (0..24000).any(|k| {
                let t = k as f32 * 5e-4;
                if bf.is_some_and(|h| t > h) {
                    return false;
                }
                let p = o + d * t;
                let f = eval.eval(p.x, p.y, p.z);
                f.abs() < 1e-3 && bf.is_none_or(|h| t < h - 0.02)
            });
            if near_miss {
                continue;
            }
            origins.push(o);
            dirs.push(d);
            truth.push(bf);
        }
        for method in Method::ALL.into_iter().filter(|m| m.is_conservative()) {
            let s = Settings {
                method,
                eps: 1e-5,
                max_steps: 20_000,
                t_max: 12.0,
                min_step: 1e-5,
                ..Settings::default()
            };
            let results = trace_rays(&tape, &origins, &dirs, &s).unwrap();
            for (k, r) in results.iter().enumerate() {
                match truth[k] {
                    Some(t) => {
                        assert_eq!(
                            r.outcome,
                            Outcome::Hit,
                            "{name} {}: ray {k} missed the surface at {t}",
                            method.name()
                        );
                        assert!(
                            r.t <= t + 1e-3,
                            "{name} {}: ray {k} skipped the first hit {t}, stopped at {}",
                            method.name(),
                            r.t
                        );
                        assert!(
                            r.t >= t - 2e-2,
                            "{name} {}: ray {k} stopped at {} before the first hit {t}",
                            method.name(),
                            r.t
                        );
                    }
                    None => assert_ne!(
                        r.outcome,
                        Outcome::Hit,
                        "{name} {}: ray {k} hit at {} where brute force sees nothing",
                        method.name(),
                        r.t
                    ),
                }
            }
        }
    }
}

#[test]
fn planar_correction_lands_exactly_on_a_plane() {
    // Tilted so that its bounds are infinite (an axis-aligned half-space would
    // let the bounds clip put every ray on the plane at once).
    let n = Vec3::new(0.1, 1.0, 0.05).normalize();
    let tape = Tape::new(&Shape::plane(n, 0.0).unwrap()).unwrap();
    let mut rng = Rng(7);
    let (mut origins, mut dirs) = (Vec::new(), Vec::new());
    for _ in 0..100 {
        let o = Vec3::new(rng.unit(), 1.0 + rng.unit(), rng.unit());
        let mut d = rng.dir();
        d.y = -(0.2 + 0.8 * rng.unit());
        origins.push(o);
        dirs.push(d.normalize());
    }
    let plain = trace_rays(
        &tape,
        &origins,
        &dirs,
        &Settings {
            method: Method::Sphere,
            eps: 1e-2,
            ..Settings::default()
        },
    )
    .unwrap();
    let planar = trace_rays(
        &tape,
        &origins,
        &dirs,
        &Settings {
            method: Method::SpherePlanar,
            eps: 1e-2,
            ..Settings::default()
        },
    )
    .unwrap();
    let mut plain_worst = 0.0f32;
    for ((o, d), (a, b)) in origins.iter().zip(&dirs).zip(plain.iter().zip(&planar)) {
        let exact = -o.dot(n) / d.dot(n);
        plain_worst = plain_worst.max((a.t - exact).abs());
        assert!(
            (b.t - exact).abs() <= 2e-5 * exact.max(1.0),
            "planar t {} vs exact {exact}",
            b.t
        );
    }
    assert!(
        plain_worst > 1e-3,
        "plain sphere tracing should stop visibly early at ε = 1e-2"
    );
}

#[test]
fn cone_pass_never_starts_a_pixel_beyond_its_first_hit() {
    let v = Vec3::new;
    let shape = Shape::union_all(
        vec![
            Shape::plane(Vec3::Y, -1.0).unwrap(),
            Shape::sphere(0.7).unwrap(),
            Shape::sphere(0.15)
                .unwrap()
                .translate(v(0.9, -0.5, 0.8))
                .unwrap(),
            Shape::cube(v(0.02, 1.5, 1.0))
                .unwrap()
                .translate(v(-1.2, 0.0, 0.0))
                .unwrap(),
            Shape::torus(0.5, 0.05)
                .unwrap()
                .translate(v(0.0, 0.8, 0.0))
                .unwrap(),
        ],
        0.0,
    )
    .unwrap();
    let tape = Tape::new(&shape).unwrap();
    let mut eval = ScalarEvaluator::new(&tape);
    let camera = Camera {
        position: v(0.5, 0.8, 4.0),
        look_at: v(0.0, -0.2, 0.0),
        up: Vec3::Y,
        fov: 50.0,
        projection: sdfray_trace::Projection::Perspective,
    };
    let frame = camera.frame(96, 64).unwrap();
    let s = Settings {
        method: Method::Sphere,
        t_max: 30.0,
        ..Settings::default()
    };
    for tile in [4u32, 8, 16] {
        let tiles = cone_pass(&tape, &frame, &s, tile).unwrap();
        let (starts, _) = sdfray_trace::cone_pixel_starts(&frame, &tiles, tile);
        let mut advanced = 0;
        for y in 0..frame.height {
            for x in 0..frame.width {
                let d = frame.pixel_direction(x, y);
                let start = starts[(y * frame.width + x) as usize];
                let bf = brute_first_hit(&mut eval, frame.position, d, 30.0, 2e-3);
                if let Some(t) = bf {
                    assert!(
                        start <= t + 1e-4,
                        "tile {tile}: pixel ({x}, {y}) starts at {start}, first hit {t}"
                    );
                }
                advanced += usize::from(start > 0.5);
            }
        }
        assert!(
            advanced > (frame.width * frame.height / 4) as usize,
            "tile {tile}: the cone pass advanced only {advanced} pixels"
        );
    }
}

/// An infinite far end made `march-bisect` step to `t = ∞` on unbounded
/// shapes and halve `[t, ∞]` forever; a far end near `f32::MAX` overflowed
/// the same way. Such far ends are refused, and the largest one accepted
/// ends every ray of every tracer on unbounded shapes.
#[test]
fn far_ends_are_finite_and_bounded_and_every_ray_ends() {
    use sdfray_trace::MAX_T;
    for t_max in [f32::INFINITY, f32::MAX, 1e38, MAX_T * 2.0, f32::NAN] {
        let s = Settings {
            t_max,
            ..settings(Method::MarchBisect)
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("t_max must be a finite number ≤ 1e15"),
            "{t_max}: {e}"
        );
    }
    let plane = Shape::plane(Vec3::Y, -1.0).unwrap();
    let wavy = sdfray_shape::expr::parse("y + 1 + 0.1 * sin(x)").unwrap();
    let (origins, dirs): (Vec<Vec3>, Vec<Vec3>) = (0..64)
        .map(|i| {
            let a = i as f32 / 64.0 * std::f32::consts::TAU;
            (
                Vec3::new(0.0, 0.5, 0.0),
                Vec3::new(a.cos(), 0.3 * a.sin(), a.sin()).normalize(),
            )
        })
        .unzip();
    for shape in [&plane, &wavy] {
        let tape = Tape::new(shape).unwrap();
        for method in Method::ALL {
            let s = Settings {
                t_max: MAX_T,
                max_steps: 256,
                ..settings(method)
            };
            let results = trace_rays(&tape, &origins, &dirs, &s).unwrap();
            // Rays pointing down hit the floor at y = -1 (the wavy one near it).
            for (r, d) in results.iter().zip(&dirs) {
                if r.outcome == Outcome::Hit {
                    assert!(r.t.is_finite() && r.t <= MAX_T, "{method:?}: {r:?}");
                }
                if d.y < -0.1 && method.is_conservative() {
                    assert_ne!(r.outcome, Outcome::Miss, "{method:?} {d}: {r:?}");
                }
            }
        }
    }
}

/// Orthographic cameras: parallel rays from the image plane. A unit sphere
/// seen from z = 5 along −z: pixel centres inside the unit disc hit at
/// `t = 5 − sqrt(1 − x² − y²)`, the others miss; every tracer, with and
/// without spatial pruning. The cone pre-pass refuses such a camera.
#[test]
fn orthographic_cameras_cast_parallel_rays() {
    let tape = Tape::new(&Shape::sphere(1.0).unwrap()).unwrap();
    let camera = Camera {
        position: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov: 45.0,
        projection: sdfray_trace::Projection::Orthographic { height: 2.5 },
    };
    let (w, h) = (40u32, 30u32);
    let frame = camera.frame(w, h).unwrap();
    let (origins, dirs) = frame.rays();
    assert!(dirs.iter().all(|d| *d == Vec3::NEG_Z));
    assert!(origins.iter().all(|o| o.z == 5.0));
    for method in Method::ALL {
        for prune in [sdfray_trace::DEFAULT_PRUNE_TILES.to_vec(), vec![]] {
            let s = Settings {
                method,
                prune: prune.clone(),
                ..Settings::default()
            };
            let rays = trace_image(&tape, &frame, &s, None).unwrap();
            for (i, r) in rays.iter().enumerate() {
                let o = origins[i];
                let r2: f32 = o.x * o.x + o.y * o.y;
                if r2 < 0.98 {
                    let want = 5.0 - (1.0 - r2).sqrt();
                    assert_eq!(
                        r.outcome,
                        Outcome::Hit,
                        "{} {prune:?} pixel {i}",
                        method.name()
                    );
                    assert!(
                        (r.t - want).abs() < 2e-3,
                        "{} pixel {i}: {} vs {want}",
                        method.name(),
                        r.t
                    );
                } else if r2 > 1.02 {
                    assert_ne!(
                        r.outcome,
                        Outcome::Hit,
                        "{} {prune:?} pixel {i}",
                        method.name()
                    );
                }
            }
        }
    }
    let err = trace_image(&tape, &frame, &Settings::default(), Some(8)).unwrap_err();
    assert!(err.to_string().contains("perspective"), "{err}");
    let bad = Camera {
        projection: sdfray_trace::Projection::Orthographic { height: -1.0 },
        ..camera
    };
    assert!(bad.frame(w, h).is_err());
}

/// The packet engine's inlined `sphere` step against Hart's loop written
/// out one ray at a time with the scalar evaluator (which the batch one
/// equals bit for bit): the same samples, so the same evaluation and
/// iteration counts, outcomes and hit depths, bit for bit, on rays that
/// hit, miss, graze and run out of steps.
#[test]
fn packet_sphere_steps_are_harts_loop() {
    let bar = Shape::cube(Vec3::new(4.0, 0.6, 0.6))
        .unwrap()
        .translate(Vec3::new(0.0, -1.5, 0.0))
        .unwrap();
    let shape = Shape::sphere(1.0).unwrap().union(&bar);
    let tape = Tape::new(&shape).unwrap();
    let mut scalar = ScalarEvaluator::new(&tape);
    let mut rng = Rng(0x5eed_cafe);
    for max_steps in [6, 256] {
        let s = Settings {
            method: Method::Sphere,
            eps: 1e-4,
            max_steps,
            t_max: 20.0,
            ..Settings::default()
        };
        let clipper = sdfray_trace::ray_clipper(&tape, &s);
        let (mut origins, mut dirs) = (Vec::new(), Vec::new());
        for _ in 0..2000 {
            let o = Vec3::new(0.0, 0.0, 6.0) + rng.dir() * 0.5;
            let target = (Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - Vec3::ONE) * 2.0;
            origins.push(o);
            dirs.push((target - o).normalize());
        }
        let got = trace_rays(&tape, &origins, &dirs, &s).unwrap();
        let (mut outcomes, mut hits) = ([0usize; 4], 0);
        for ((&o, &d), g) in origins.iter().zip(&dirs).zip(&got) {
            let Some((mut t, t_max)) = clipper(o, d, s.t_min) else {
                assert_eq!(g.evals, 0);
                continue;
            };
            let (mut evals, mut sign, mut first) = (0u32, 0.0f32, true);
            let want = loop {
                let p = o + d * t;
                let v = scalar.eval(p.x, p.y, p.z);
                evals += 1;
                if sign == 0.0 {
                    sign = if v < 0.0 { -1.0 } else { 1.0 };
                }
                let r = v * sign * (1.0 / tape.lipschitz());
                assert!(
                    r >= 0.0 || first,
                    "an exact field never steps past its surface"
                );
                first = false;
                if r < s.eps {
                    break (Outcome::Hit, t);
                }
                if t + r >= t_max {
                    break (Outcome::Miss, f32::INFINITY);
                }
                if evals >= max_steps {
                    break (Outcome::Exhausted, f32::INFINITY);
                }
                t += r;
            };
            assert_eq!((g.outcome, g.t.to_bits()), (want.0, want.1.to_bits()));
            assert_eq!((g.evals, g.iterations), (evals, evals));
            outcomes[want.0 as usize] += 1;
            hits += usize::from(want.0 == Outcome::Hit);
        }
        // Every kind of ending was exercised.
        assert!(
            hits > 100 && outcomes[Outcome::Miss as usize] > 100,
            "{outcomes:?}"
        );
        if max_steps == 6 {
            assert!(outcomes[Outcome::Exhausted as usize] > 10, "{outcomes:?}");
        }
    }
}
