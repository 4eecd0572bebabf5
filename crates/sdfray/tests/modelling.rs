//! The fogleman/sdf modelling vocabulary: each construct's values against an
//! independent formula (in f64, written from its definition), its stated
//! exactness, and its Lipschitz bound against sampled ratios.

use glam::{DVec3, Vec3};
use sdfray_eval::ScalarEvaluator;
use sdfray_shape::{Ease, Exactness, Shape};
use sdfray_tape::Tape;

/// A small deterministic generator (xorshift), so the points are the same
/// on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, r: f64) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next()) * 2.0 * r - DVec3::splat(r)
    }
}

fn eval(shape: &Shape) -> impl FnMut(DVec3) -> f64 {
    let tape = Tape::new(shape).unwrap();
    let mut ev = ScalarEvaluator::new(&tape);
    move |p: DVec3| f64::from(ev.eval(p.x as f32, p.y as f32, p.z as f32))
}

/// `shape` equals `want` within `tol` at 2,000 points of `[-3, 3]³`, and
/// no sampled ratio `|f(a) − f(b)| / |a − b|` exceeds its Lipschitz bound.
fn check(name: &str, shape: &Shape, want: impl Fn(DVec3) -> f64, tol: f64) {
    let mut f = eval(shape);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..2000 {
        let p = rng.point(3.0);
        let (got, w) = (f(p), want(p));
        assert!(
            (got - w).abs() <= tol * (1.0 + w.abs()),
            "{name} at {p}: {got} vs {w}"
        );
    }
    let l = f64::from(shape.lipschitz());
    let mut worst = 0.0f64;
    for _ in 0..4000 {
        let a = rng.point(3.0);
        let reach = 0.05 + rng.next();
        let b = a + rng.point(reach);
        let ratio = (f(a) - f(b)).abs() / (a - b).length();
        worst = worst.max(ratio);
    }
    // f32 rounding of the field allows a little over the bound.
    assert!(worst <= l * 1.001 + 1e-4, "{name}: ratio {worst} > {l}");
    assert!(
        worst > 0.5 * l.min(1.0),
        "{name}: the samples never tested the bound ({worst})"
    );
}

fn sphere(p: DVec3, c: DVec3, r: f64) -> f64 {
    (p - c).length() - r
}

fn cube(p: DVec3, half: DVec3) -> f64 {
    let q = p.abs() - half;
    q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
}

/// fogleman/sdf's smooth intersection of `a` and `b` with radius `k`.
fn smooth_max(a: f64, b: f64, k: f64) -> f64 {
    let h = (0.5 - 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h + k * h * (1.0 - h)
}

#[test]
fn infinite_cylinder_is_the_distance_to_an_endless_cylinder_along_z() {
    let s = Shape::infinite_cylinder(0.7).unwrap();
    assert_eq!(s.exactness(), Exactness::Exact);
    check("infinite_cylinder", &s, |p| p.x.hypot(p.y) - 0.7, 1e-6);
    let b = s.bounds();
    assert_eq!((b.min.x, b.max.y), (-0.7, 0.7));
    assert!(b.min.z == f32::NEG_INFINITY && b.max.z == f32::INFINITY);
    assert!(Shape::infinite_cylinder(0.0).is_err());
}

#[test]
fn orient_turns_plus_z_onto_the_axis() {
    let r = 0.5;
    let ball = Shape::sphere(r).unwrap().translate(Vec3::Z * 2.0).unwrap();
    for axis in [
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
        DVec3::new(1.0, -2.0, 0.5),
    ] {
        let s = ball.orient(axis.as_vec3()).unwrap();
        assert_eq!(s.exactness(), Exactness::Exact, "{axis}");
        let c = axis.normalize() * 2.0;
        check("orient", &s, |p| sphere(p, c, f64::from(r)), 1e-5);
    }
    let cyl = Shape::infinite_cylinder(1.0)
        .unwrap()
        .orient(Vec3::X)
        .unwrap();
    check("orient(cylinder)", &cyl, |p| p.y.hypot(p.z) - 1.0, 1e-5);
    assert!(ball.orient(Vec3::ZERO).is_err());
}

#[test]
fn erode_and_dilate_move_the_surface_by_the_radius() {
    let half = DVec3::new(0.8, 0.5, 0.6);
    let b = Shape::cube(half.as_vec3() * 2.0).unwrap();
    let grown = b.dilate(0.2).unwrap();
    let shrunk = b.erode(0.2).unwrap();
    check("dilate", &grown, |p| cube(p, half) - 0.2, 1e-5);
    check("erode", &shrunk, |p| cube(p, half) + 0.2, 1e-5);
    for s in [&grown, &shrunk] {
        assert_eq!(s.exactness(), Exactness::Bound);
    }
    // The eroded box keeps the child's box (a shrunk one would be as true).
    assert_eq!(shrunk.bounds(), b.bounds());
    assert!(b.erode(-1.0).is_err() && b.dilate(-1.0).is_err());
}

#[test]
fn slabs_are_the_region_between_the_given_planes() {
    let s = Shape::slab([Some(-1.0), None, Some(0.0)], [Some(1.0), None, None], 0.0).unwrap();
    let hard = |p: DVec3| (-1.0 - p.x).max(p.x - 1.0).max(-p.z);
    check("slab", &s, hard, 1e-6);
    assert_eq!(s.exactness(), Exactness::Bound);
    let one = Shape::slab([None, Some(-0.5), None], [None, Some(0.5), None], 0.0).unwrap();
    check("slab y", &one, |p| p.y.abs() - 0.5, 1e-6);

    let k = 0.3f32;
    let kd = f64::from(k);
    let smooth = Shape::slab([Some(-1.0), None, Some(0.0)], [Some(1.0), None, None], k).unwrap();
    let want = |p: DVec3| smooth_max(smooth_max(-1.0 - p.x, p.x - 1.0, kd), -p.z, kd);
    check("smooth slab", &smooth, want, 1e-5);
    assert!(Shape::slab([None; 3], [None; 3], 0.0).is_err());
    assert!(Shape::slab([Some(f32::NAN), None, None], [None; 3], 0.0).is_err());
}

#[test]
fn circular_arrays_are_the_union_of_turned_copies() {
    let half = DVec3::new(0.3, 0.2, 0.4);
    let part = Shape::cube(half.as_vec3() * 2.0).unwrap();
    for (count, offset) in [(1, 0.0), (3, 1.5), (8, 1.2), (40, 2.0)] {
        let s = part.circular_array(count, offset).unwrap();
        let want = |p: DVec3| {
            (0..count)
                .map(|i| {
                    let a = std::f64::consts::TAU * f64::from(i) / f64::from(count);
                    // The copy turned by `a`: turn the point back by `a`.
                    let q = DVec3::new(
                        p.x * a.cos() + p.y * a.sin(),
                        -p.x * a.sin() + p.y * a.cos(),
                        p.z,
                    );
                    cube(q - DVec3::X * f64::from(offset), half)
                })
                .fold(f64::INFINITY, f64::min)
        };
        check("circular_array", &s, want, 1e-5);
    }
    assert!(part.circular_array(0, 1.0).is_err());
    assert!(part.circular_array(5000, 1.0).is_err());
    assert!(part.circular_array(4, f32::INFINITY).is_err());
}

/// A repeat of a sphere of radius `r` centred at `centre`, every `period`
/// on the axes where it is positive, `−count..=count` copies when limited:
/// the brute-force union over every copy within 12 cells.
fn sphere_lattice(p: DVec3, centre: DVec3, r: f64, period: DVec3, count: Option<i32>) -> f64 {
    let range = |a: usize| -> Vec<i32> {
        if period[a] == 0.0 {
            vec![0]
        } else {
            let n = count.unwrap_or(12);
            (-n..=n).collect()
        }
    };
    let mut best = f64::INFINITY;
    for i in range(0) {
        for j in range(1) {
            for k in range(2) {
                let c = centre + DVec3::new(f64::from(i), f64::from(j), f64::from(k)) * period;
                best = best.min((p - c).length() - r);
            }
        }
    }
    best
}

/// `shape` against the brute-force lattice: the same sign away from the
/// surface, never above the true distance outside (a distance bound), equal
/// to it at many points (below it near cell faces that the child's box
/// nearly reaches: the far-copy bound uses boxes), and within its Lipschitz
/// bound.
fn check_lattice(name: &str, shape: &Shape, truth: impl Fn(DVec3) -> f64) {
    assert_eq!(shape.exactness(), Exactness::Bound, "{name}");
    let mut f = eval(shape);
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut equal = 0;
    for _ in 0..4000 {
        let p = rng.point(6.0);
        let (got, want) = (f(p), truth(p));
        if want.abs() > 1e-4 {
            assert_eq!(got < 0.0, want < 0.0, "{name} at {p}: {got} vs {want}");
        }
        if want > 0.0 {
            assert!(
                got <= want + 1e-5,
                "{name} at {p}: {got} above the distance {want}"
            );
        }
        equal += usize::from((got - want).abs() < 1e-5);
    }
    assert!(
        equal > 100,
        "{name}: only {equal} of 4000 values are the distance"
    );
    let mut worst = 0.0f64;
    for _ in 0..4000 {
        let a = rng.point(6.0);
        let reach = 0.02 + 0.3 * rng.next();
        let b = a + rng.point(reach);
        worst = worst.max((f(a) - f(b)).abs() / (a - b).length());
    }
    let l = f64::from(shape.lipschitz());
    assert!(worst <= l * 1.001 + 1e-4, "{name}: ratio {worst} > {l}");
}

#[test]
fn repeats_of_off_centre_children_are_distance_bounds() {
    // The sphere sits off its cell's centre: near the far face its
    // neighbour is nearer than its own copy.
    let (r, c) = (0.4f32, Vec3::new(0.05, 0.0, 0.0));
    let ball = Shape::sphere(r).unwrap().translate(c).unwrap();
    let (rd, cd) = (f64::from(r), c.as_dvec3());
    let row = ball.repeat(Vec3::new(1.0, 0.0, 0.0), None).unwrap();
    check_lattice("row", &row, |p| sphere_lattice(p, cd, rd, DVec3::X, None));
    let grid = ball.repeat(Vec3::new(1.0, 0.0, 1.25), None).unwrap();
    check_lattice("grid", &grid, |p| {
        sphere_lattice(p, cd, rd, DVec3::new(1.0, 0.0, 1.25), None)
    });
    let limited = ball
        .repeat(Vec3::new(1.0, 0.0, 1.25), Some([2, 0, 1]))
        .unwrap();
    check_lattice("limited", &limited, |p| {
        let period = DVec3::new(1.0, 0.0, 1.25);
        let mut best = f64::INFINITY;
        for i in -2..=2 {
            for k in -1..=1 {
                let centre = cd + DVec3::new(f64::from(i), 0.0, f64::from(k)) * period;
                best = best.min((p - centre).length() - rd);
            }
        }
        best
    });
}

#[test]
fn padding_keeps_children_that_reach_into_neighbouring_cells_whole() {
    // Radius 0.8 in cells of 1: each ball reaches 0.3 into its neighbours.
    let ball = Shape::sphere(0.8).unwrap();
    let bare = ball.repeat(Vec3::new(1.0, 0.0, 0.0), None).unwrap();
    assert_eq!(bare.exactness(), Exactness::Field);
    assert_eq!(bare.lipschitz(), f32::INFINITY);
    for padding in [1, 2] {
        let row = ball
            .repeat_padded(Vec3::new(1.0, 0.0, 0.0), None, padding)
            .unwrap();
        check_lattice("padded row", &row, |p| {
            sphere_lattice(p, DVec3::ZERO, 0.8, DVec3::X, None)
        });
        let limited = ball
            .repeat_padded(Vec3::new(1.0, 0.0, 1.0), Some([3, 0, 2]), padding)
            .unwrap();
        check_lattice("padded limited", &limited, |p| {
            let mut best = f64::INFINITY;
            for i in -3..=3 {
                for k in -2..=2 {
                    let centre = DVec3::new(f64::from(i), 0.0, f64::from(k));
                    best = best.min((p - centre).length() - 0.8);
                }
            }
            best
        });
    }
    // Reaching past the padding: a field again.
    let big = Shape::sphere(1.6).unwrap();
    let over = big
        .repeat_padded(Vec3::new(1.0, 0.0, 0.0), None, 1)
        .unwrap();
    assert_eq!(over.exactness(), Exactness::Field);
    assert!(ball.repeat_padded(Vec3::X, None, 4).is_err());
}

/// The signed distance to a closed polygon, by brute force: the nearest
/// edge, negative inside by counting crossings of a ray along +x.
fn polygon_distance(p: DVec3, points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    let (x, y) = (p.x, p.y);
    let mut best = f64::INFINITY;
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let t = (((x - a[0]) * ex + (y - a[1]) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
        best = best.min((x - a[0] - t * ex).hypot(y - a[1] - t * ey));
        if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) / (b[1] - a[1]) * ex {
            inside = !inside;
        }
    }
    if inside {
        -best
    } else {
        best
    }
}

#[test]
fn rectangles_and_polygons_are_exact_2d_distances() {
    let r = Shape::rectangle(glam::Vec2::new(1.2, 0.6)).unwrap();
    assert!(r.is_planar() && r.exactness() == Exactness::Exact);
    check(
        "rectangle",
        &r,
        |p| {
            let q = DVec3::new(p.x.abs() - 0.6, p.y.abs() - 0.3, 0.0);
            q.max(DVec3::ZERO).length() + q.x.max(q.y).min(0.0)
        },
        1e-5,
    );
    // A star: not convex, both ways round.
    let star: Vec<[f64; 2]> = (0..10)
        .map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / 10.0;
            let r = if i % 2 == 0 { 2.0 } else { 0.8 };
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    for points in [star.clone(), star.iter().rev().copied().collect()] {
        let s = Shape::polygon(
            points
                .iter()
                .map(|p| glam::Vec2::new(p[0] as f32, p[1] as f32))
                .collect(),
        )
        .unwrap();
        assert!(s.is_planar() && s.exactness() == Exactness::Exact);
        check("polygon", &s, |p| polygon_distance(p, &points), 1e-5);
    }
    assert!(Shape::polygon(vec![glam::Vec2::ZERO, glam::Vec2::X]).is_err());
    assert!(Shape::polygon(vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::X * 2.0]).is_err());
}

#[test]
fn extrusions_and_revolutions_of_2d_shapes_are_exact() {
    let half = DVec3::new(0.6, 0.3, 0.4);
    let slab = Shape::rectangle(glam::Vec2::new(1.2, 0.6))
        .unwrap()
        .extrude(0.8)
        .unwrap();
    assert_eq!(slab.exactness(), Exactness::Exact);
    check("extrude", &slab, |p| cube(p, half), 1e-5);
    let b = slab.bounds();
    assert_eq!((b.min.z, b.max.z), (-0.4, 0.4));
    // A circle turned about z at a distance: a torus around z.
    let ring = Shape::infinite_cylinder(0.3).unwrap().revolve(1.0).unwrap();
    assert_eq!(ring.exactness(), Exactness::Exact);
    check(
        "revolve",
        &ring,
        |p| (p.x.hypot(p.y) - 1.0).hypot(p.z) - 0.3,
        1e-5,
    );
    // The section of a 3D shape gives a bound.
    let section = Shape::sphere(1.0).unwrap().extrude(1.0).unwrap();
    assert!(!Shape::sphere(1.0).unwrap().is_planar());
    assert_eq!(section.exactness(), Exactness::Bound);
    check(
        "extruded section",
        &section,
        |p| {
            let d = p.x.hypot(p.y) - 1.0;
            let w = p.z.abs() - 0.5;
            d.max(w).min(0.0) + d.max(0.0).hypot(w.max(0.0))
        },
        1e-5,
    );
    assert!(slab.extrude(0.0).is_err() && slab.revolve(f32::NAN).is_err());
}

/// fogleman/sdf's easing curves, each written out from its definition (not
/// through the in/out symmetry sdfray builds them with).
fn ease_formula(name: &str, t: f64) -> f64 {
    use std::f64::consts::PI;
    let bounce = |t: f64| {
        if t < 4.0 / 11.0 {
            121.0 * t * t / 16.0
        } else if t < 8.0 / 11.0 {
            363.0 / 40.0 * t * t - 99.0 / 10.0 * t + 17.0 / 5.0
        } else if t < 9.0 / 10.0 {
            4356.0 / 361.0 * t * t - 35442.0 / 1805.0 * t + 16061.0 / 1805.0
        } else {
            54.0 / 5.0 * t * t - 513.0 / 25.0 * t + 268.0 / 25.0
        }
    };
    let (u, v) = (2.0 * t, 2.0 * t - 2.0);
    let k = 1.70158;
    let k2 = k * 1.525;
    let el = |u: f64| 2f64.powf(10.0 * u) * ((u - 0.125) * 4.0 * PI).sin();
    match name {
        "linear" => t,
        "in_quad" => t * t,
        "out_quad" => -t * (t - 2.0),
        "in_out_quad" if t < 0.5 => 2.0 * t * t,
        "in_out_quad" => -0.5 * ((u - 1.0) * (u - 3.0) - 1.0),
        "in_cubic" => t.powi(3),
        "out_cubic" => (t - 1.0).powi(3) + 1.0,
        "in_out_cubic" if u < 1.0 => 0.5 * u.powi(3),
        "in_out_cubic" => 0.5 * (v.powi(3) + 2.0),
        "in_quart" => t.powi(4),
        "out_quart" => 1.0 - (t - 1.0).powi(4),
        "in_out_quart" if u < 1.0 => 0.5 * u.powi(4),
        "in_out_quart" => -0.5 * (v.powi(4) - 2.0),
        "in_quint" => t.powi(5),
        "out_quint" => (t - 1.0).powi(5) + 1.0,
        "in_out_quint" if u < 1.0 => 0.5 * u.powi(5),
        "in_out_quint" => 0.5 * (v.powi(5) + 2.0),
        "in_sine" => 1.0 - (t * PI / 2.0).cos(),
        "out_sine" => (t * PI / 2.0).sin(),
        "in_out_sine" => -0.5 * ((PI * t).cos() - 1.0),
        "in_expo" => 2f64.powf(10.0 * (t - 1.0)),
        "out_expo" => 1.0 - 2f64.powf(-10.0 * t),
        "in_out_expo" if t < 0.5 => 0.5 * 2f64.powf(20.0 * t - 10.0),
        "in_out_expo" => 1.0 - 0.5 * 2f64.powf(10.0 - 20.0 * t),
        "in_circ" => 1.0 - (1.0 - t * t).sqrt(),
        "out_circ" => (1.0 - (t - 1.0).powi(2)).sqrt(),
        "in_out_circ" if u < 1.0 => -0.5 * ((1.0 - u * u).sqrt() - 1.0),
        "in_out_circ" => 0.5 * ((1.0 - v * v).max(0.0).sqrt() + 1.0),
        "in_elastic" => -el(t - 1.0),
        "out_elastic" => 2f64.powf(-10.0 * t) * ((t - 0.125) * 4.0 * PI).sin() + 1.0,
        "in_out_elastic" if u < 1.0 => -0.5 * el(u - 1.0),
        "in_out_elastic" => {
            let w = u - 1.0;
            2f64.powf(-10.0 * w) * ((w - 0.125) * 4.0 * PI).sin() * 0.5 + 1.0
        }
        "in_back" => t * t * ((k + 1.0) * t - k),
        "out_back" => (t - 1.0).powi(2) * ((k + 1.0) * (t - 1.0) + k) + 1.0,
        "in_out_back" if u < 1.0 => 0.5 * (u * u * ((k2 + 1.0) * u - k2)),
        "in_out_back" => 0.5 * (v * v * ((k2 + 1.0) * v + k2) + 2.0),
        "in_bounce" => 1.0 - bounce(1.0 - t),
        "out_bounce" => bounce(t),
        "in_out_bounce" if t < 0.5 => (1.0 - bounce(1.0 - 2.0 * t)) * 0.5,
        "in_out_bounce" => bounce(2.0 * t - 1.0) * 0.5 + 0.5,
        "in_square" => f64::from(u8::from(t >= 1.0)),
        "out_square" => f64::from(u8::from(t > 0.0)),
        "in_out_square" => f64::from(u8::from(t >= 0.5)),
        _ => panic!("no formula for {name}"),
    }
}

/// `−e(x)` on `0 ≤ x ≤ 1` (at y = z = 0): the plane `y = 0` bent by `v = +y`
/// along x.
fn ease_probe(ease: Ease) -> Shape {
    Shape::plane(Vec3::Y, 0.0)
        .unwrap()
        .bend_linear(Vec3::ZERO, Vec3::X, Vec3::Y, ease)
        .unwrap()
}

#[test]
fn easing_curves_follow_their_definitions_and_stated_slopes() {
    let all = Ease::all();
    assert_eq!(all.len(), 34);
    for ease in all {
        let name = ease.name();
        assert_eq!(Ease::from_name(&name), Some(ease));
        let mut f = eval(&ease_probe(ease));
        let (s0, s1) = ease.slope_range();
        let (e0, e1) = ease.value_range();
        let n = 4000;
        let mut prev = None;
        for i in 0..=n {
            let t = f64::from(i) / f64::from(n);
            let got = -f(DVec3::new(t, 0.0, 0.0));
            let want = ease_formula(&name, t);
            assert!(
                (got - want).abs() < 2e-5 * (1.0 + want.abs()),
                "{name}({t}) = {got}, not {want}"
            );
            assert!(
                (f64::from(e0) - 1e-6..=f64::from(e1) + 1e-6).contains(&want),
                "{name}({t}) = {want} outside {e0}..{e1}"
            );
            // Slopes between neighbouring samples (of the formula, in f64).
            if let Some((tp, wp)) = prev {
                let slope = (want - wp) / (t - tp);
                assert!(
                    slope >= f64::from(s0) - 1e-9 && slope <= f64::from(s1) + 1e-9,
                    "{name}: slope {slope} at {t} outside {s0}..{s1}"
                );
            }
            prev = Some((t, want));
        }
    }
    assert_eq!(Ease::from_name("in_out_nothing"), None);
}

#[test]
fn linear_bends_move_points_by_the_eased_displacement() {
    let ball = Shape::sphere(0.8).unwrap();
    let (p0, p1, v) = (
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 0.6, 0.3),
    );
    for name in ["linear", "in_out_quad", "out_back", "in_bounce"] {
        let ease = Ease::from_name(name).unwrap();
        let s = ball
            .bend_linear(p0.as_vec3(), p1.as_vec3(), v.as_vec3(), ease)
            .unwrap();
        assert_eq!(s.exactness(), Exactness::Field, "{name}");
        let want = |p: DVec3| {
            let ab = p1 - p0;
            let t = ((p - p0).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            sphere(p - v * ease_formula(name, t), DVec3::ZERO, 0.8)
        };
        check(name, &s, want, 2e-5);
        let b = s.bounds();
        assert!(b.max.y >= 1.39 && b.min.y <= -0.8, "{name}: {b:?}");
    }
    let bad = ball.bend_linear(Vec3::X, Vec3::X, Vec3::Y, Ease::LINEAR);
    assert!(bad.unwrap_err().to_string().contains("bend_linear"));
    assert!(ball
        .bend_linear(
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(f32::NAN, 0.0, 0.0),
            Ease::LINEAR
        )
        .is_err());
    // The circular and square curves have unbounded slopes: no bound.
    let step = ball
        .bend_linear(
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Ease::from_name("in_square").unwrap(),
        )
        .unwrap();
    assert!(step.lipschitz().is_infinite());
}

#[test]
fn radial_bends_raise_points_by_distance_from_the_axis() {
    let plate = Shape::cube(Vec3::new(3.0, 3.0, 0.3)).unwrap();
    for name in ["linear", "in_out_sine", "out_elastic"] {
        let ease = Ease::from_name(name).unwrap();
        let s = plate.bend_radial(0.5, 1.5, 0.7, ease).unwrap();
        let want = |p: DVec3| {
            let t = ((p.x.hypot(p.y) - 0.5) / 1.0).clamp(0.0, 1.0);
            cube(
                DVec3::new(p.x, p.y, p.z - 0.7 * ease_formula(name, t)),
                DVec3::new(1.5, 1.5, 0.15),
            )
        };
        check(name, &s, want, 2e-5);
    }
    assert!(plate.bend_radial(1.0, 1.0, 0.5, Ease::LINEAR).is_err());
    assert!(plate
        .bend_radial(0.0, 1.0, f32::INFINITY, Ease::LINEAR)
        .is_err());
}

#[test]
fn transitions_blend_two_shapes_by_the_eased_position() {
    let ball = Shape::sphere(1.0).unwrap();
    let cube_ = Shape::cube(Vec3::splat(1.6)).unwrap();
    for name in ["linear", "in_out_cubic", "in_back"] {
        let ease = Ease::from_name(name).unwrap();
        let s = Shape::transition_linear(&ball, &cube_, -Vec3::Z, Vec3::Z, ease).unwrap();
        assert!(s.lipschitz().is_finite(), "{name}");
        let want = |p: DVec3| {
            let t = ((p.z + 1.0) / 2.0).clamp(0.0, 1.0);
            let e = ease_formula(name, t);
            (1.0 - e) * sphere(p, DVec3::ZERO, 1.0) + e * cube(p, DVec3::splat(0.8))
        };
        check(name, &s, want, 2e-5);
        let r = Shape::transition_radial(&ball, &cube_, 0.2, 1.2, ease).unwrap();
        let want = |p: DVec3| {
            let t = ((p.x.hypot(p.y) - 0.2) / 1.0).clamp(0.0, 1.0);
            let e = ease_formula(name, t);
            (1.0 - e) * sphere(p, DVec3::ZERO, 1.0) + e * cube(p, DVec3::splat(0.8))
        };
        check(name, &r, want, 2e-5);
    }
    // Without distance-like children there is no bound of |a − b|.
    let plane = Shape::plane(Vec3::Y, 0.0).unwrap();
    let open = Shape::transition_linear(&ball, &plane, -Vec3::Z, Vec3::Z, Ease::LINEAR).unwrap();
    assert!(open.lipschitz().is_infinite());
    assert!(Shape::transition_linear(&ball, &plane, Vec3::Z, Vec3::Z, Ease::LINEAR).is_err());
    assert!(Shape::transition_radial(&ball, &plane, 1.0, 1.0, Ease::LINEAR).is_err());
}

#[test]
fn wrap_around_rolls_a_band_around_the_z_axis() {
    // A bar along x, wrapped at the radius where its length is kept.
    let bar = Shape::cube(Vec3::new(6.0, 0.2, 0.4)).unwrap();
    let s = bar.wrap_around(-3.0, 3.0, None, Ease::LINEAR).unwrap();
    assert_eq!(s.exactness(), Exactness::Field);
    assert!(s.lipschitz().is_infinite());
    let r = 6.0 / std::f64::consts::TAU;
    let want = |p: DVec3| {
        let t = (p.y.atan2(p.x) + std::f64::consts::PI) / std::f64::consts::TAU;
        let q = DVec3::new(-3.0 + 6.0 * t, r - p.x.hypot(p.y), p.z);
        cube(q, DVec3::new(3.0, 0.1, 0.2))
    };
    let mut f = eval(&s);
    let mut rng = Rng(7);
    for _ in 0..2000 {
        let p = rng.point(2.0);
        assert!(
            (f(p) - want(p)).abs() < 1e-4,
            "{p}: {} vs {}",
            f(p),
            want(p)
        );
    }
    let b = s.bounds();
    assert!((f64::from(b.max.x) - (r + 0.1)).abs() < 1e-5, "{b:?}");
    assert!(bar.wrap_around(1.0, 1.0, None, Ease::LINEAR).is_err());
    assert!(bar.wrap_around(0.0, 1.0, Some(-1.0), Ease::LINEAR).is_err());
}

/// Every kind of node the tape has, each fused primitive among them, in one
/// graph (soft objects and grids aside: they have no clause form).
fn every_clause_kind() -> Shape {
    let v = Vec3::new;
    let s = Shape::sphere(0.5).unwrap();
    let parts = vec![
        Shape::cube(v(1.0, 0.6, 0.4))
            .unwrap()
            .translate(v(1.0, 0.0, 0.0))
            .unwrap(),
        Shape::round_box(v(1.0, 1.0, 0.5), 0.1)
            .unwrap()
            .rotate(v(1.0, 2.0, 0.5), 30.0)
            .unwrap(),
        Shape::torus(1.0, 0.2).unwrap(),
        Shape::capped_torus(0.8, 0.1, 200.0).unwrap(),
        Shape::capsule(v(0.0, 0.0, 0.0), v(1.0, 1.0, 0.0), 0.2).unwrap(),
        Shape::cylinder(0.3, 1.0).unwrap(),
        Shape::cone(1.0, 0.5, 0.1).unwrap(),
        Shape::ellipsoid(v(0.6, 0.3, 0.4)).unwrap(),
        Shape::octahedron(0.5).unwrap(),
        Shape::hex_prism(0.3, 0.8).unwrap(),
        Shape::tri_prism(0.3, 0.8).unwrap(),
        Shape::heart(1.0).unwrap().extrude(0.3).unwrap(),
        Shape::moon(1.0, 0.8, 0.5).unwrap().revolve(1.5).unwrap(),
        Shape::star(5, 1.0, 0.4).unwrap().extrude(0.2).unwrap(),
        Shape::ellipse(glam::Vec2::new(0.7, 0.3))
            .unwrap()
            .extrude(0.4)
            .unwrap(),
        Shape::parabola_segment(1.0, 0.5)
            .unwrap()
            .revolve(0.5)
            .unwrap(),
        Shape::parabola(-0.4)
            .unwrap()
            .translate(v(0.0, -2.0, 0.0))
            .unwrap(),
        Shape::cubic_bezier(
            glam::Vec2::new(-1.0, 0.0),
            glam::Vec2::new(0.0, 1.0),
            glam::Vec2::new(0.5, -1.0),
            glam::Vec2::new(1.0, 0.3),
            0.1,
        )
        .unwrap()
        .extrude(0.3)
        .unwrap(),
        s.repeat(v(2.0, 0.0, 0.0), None).unwrap(),
        s.repeat(v(1.5, 1.5, 0.0), Some([2, 1, 0])).unwrap(),
        s.twist(30.0).unwrap().bend(10.0).unwrap(),
        s.bend_linear(
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 0.5, 0.0),
            Ease::from_name("in_out_quad").unwrap(),
        )
        .unwrap(),
        sdfray_shape::expr::parse("pow(abs(x), 1.5) + atan2(y, x) * 0.1 + mod(z, 0.7) - 1")
            .unwrap(),
    ];
    let smooth = Shape::union_all(parts, 0.05).unwrap();
    smooth
        .intersection(&Shape::sphere(2.5).unwrap(), 0.1)
        .unwrap()
}

#[test]
fn vm_export_reads_back_to_the_same_field() {
    let shape = every_clause_kind();
    let tape = Tape::new(&shape).unwrap();
    let text = sdfray_tape::vm::write(&tape, "every clause kind").unwrap();
    assert!(text.starts_with("# every clause kind"));
    let back = sdfray_shape::vm::parse(&text, "export.vm").unwrap();
    let (mut f, mut g) = (eval(&shape), eval(&back));
    let mut rng = Rng(99);
    for i in 0..3000 {
        // Far points too, where the primitives choose between values of
        // very different size (an arithmetic choice would round them away).
        let p = rng.point(2.5) * if i % 10 == 0 { 1e6 } else { 1.0 };
        let (a, b) = (f(p), g(p));
        assert!(
            (a - b).abs() <= 1e-5 * (1.0 + a.abs()),
            "at {p}: {a} vs read back {b}"
        );
    }
    // The choices themselves: an octahedron far along x chooses between
    // coordinates 1e8 and 1 apart.
    let oct = Shape::octahedron(0.5).unwrap();
    let text = sdfray_tape::vm::write(&Tape::new(&oct).unwrap(), "octahedron").unwrap();
    let back = sdfray_shape::vm::parse(&text, "oct.vm").unwrap();
    let (mut f, mut g) = (eval(&oct), eval(&back));
    for p in [
        DVec3::new(1e8, 1.0, 0.5),
        DVec3::new(0.25, 3e7, -1.0),
        DVec3::new(0.1, 0.2, 0.15),
    ] {
        assert_eq!(f(p), g(p), "octahedron at {p}");
    }
    // Only the opcodes of Fidget's set, and sdfray's pow and mod.
    let fidget = [
        "var-x", "var-y", "var-z", "const", "square", "neg", "abs", "sqrt", "sin", "cos", "tan",
        "asin", "acos", "atan", "exp", "ln", "not", "add", "sub", "mul", "div", "min", "max",
        "compare", "atan2", "floor", "copy", "pow", "mod",
    ];
    for line in text.lines().skip(1) {
        let opcode = line.split_whitespace().nth(1).unwrap();
        assert!(fidget.contains(&opcode), "{line}");
    }
    // What has no clause form is refused by name.
    let blob = Shape::blobs(
        vec![sdfray_shape::Skeleton {
            a: Vec3::ZERO,
            b: Vec3::ZERO,
            radius: 1.0,
            energy: 1.0,
        }],
        sdfray_shape::Falloff::Cubic,
        0.5,
    )
    .unwrap();
    let err = sdfray_tape::vm::write(&Tape::new(&blob).unwrap(), "b").unwrap_err();
    assert!(err.to_string().contains("soft objects"), "{err}");
}
