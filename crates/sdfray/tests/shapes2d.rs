//! fogleman/sdf's 2D vocabulary as single nodes: Quilez's rounded X and
//! vesica and fogleman's `line` against formulas written here from their
//! definitions, against brute-force distances to dense samples of their
//! outlines, and their sampled Lipschitz ratios; which compositions are 2D.

use glam::{DVec2, Vec2, Vec3};
use sdfray_eval::ScalarEvaluator;
use sdfray_shape::{Exactness, Shape};
use sdfray_tape::Tape;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, r: f64) -> DVec2 {
        DVec2::new(self.next(), self.next()) * 2.0 * r - DVec2::splat(r)
    }
}

fn eval(shape: &Shape) -> impl FnMut(DVec2, f64) -> f64 {
    let tape = Tape::new(shape).unwrap();
    let mut ev = ScalarEvaluator::new(&tape);
    move |p: DVec2, z: f64| f64::from(ev.eval(p.x as f32, p.y as f32, z as f32))
}

/// The value equals `want` at random points (any z), and sampled ratios stay
/// under the Lipschitz bound.
fn check(name: &str, shape: &Shape, want: impl Fn(DVec2) -> f64) {
    assert!(shape.is_planar(), "{name} is 2D");
    let mut f = eval(shape);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..2000 {
        let p = rng.point(2.5);
        let z = rng.next() * 10.0 - 5.0;
        let (got, w) = (f(p, z), want(p));
        assert!(
            (got - w).abs() <= 1e-5 * (1.0 + w.abs()),
            "{name} at {p}: {got} vs {w}"
        );
    }
    let l = f64::from(shape.lipschitz());
    let mut worst = 0.0f64;
    for _ in 0..4000 {
        let a = rng.point(2.5);
        let reach = 0.05 + rng.next();
        let b = a + rng.point(reach);
        worst = worst.max((f(a, 0.0) - f(b, 0.0)).abs() / (a - b).length());
    }
    assert!(worst <= l * 1.001 + 1e-4, "{name}: ratio {worst} > {l}");
    assert!(
        worst > 0.5,
        "{name}: the samples never tested the bound ({worst})"
    );
}

/// The distance from `p` to the nearest of `samples`.
fn brute(p: DVec2, samples: &[DVec2]) -> f64 {
    samples
        .iter()
        .map(|s| (p - *s).length_squared())
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// Points of the arc of the circle about `c` of radius `r` between angles
/// `a0` and `a1`, under `step` apart.
fn arc(c: DVec2, r: f64, a0: f64, a1: f64, step: f64) -> impl Iterator<Item = DVec2> {
    let n = ((a1 - a0).abs() * r / step).ceil() as usize + 1;
    (0..=n).map(move |i| {
        let a = a0 + (a1 - a0) * i as f64 / n as f64;
        c + DVec2::new(a.cos(), a.sin()) * r
    })
}

fn segment(a: DVec2, b: DVec2, step: f64) -> impl Iterator<Item = DVec2> {
    let n = ((b - a).length() / step).ceil() as usize + 1;
    (0..=n).map(move |i| a + (b - a) * (i as f64 / n as f64))
}

const STEP: f64 = 1e-4;

fn vesica_formula(p: DVec2, r: f64, d: f64) -> f64 {
    let p = p.abs();
    let b = (r * r - d * d).sqrt();
    if (p.y - b) * d > p.x * b {
        (p - DVec2::new(0.0, b)).length()
    } else {
        (p - DVec2::new(-d, 0.0)).length() - r
    }
}

#[test]
fn vesica_is_quilez_formula_and_the_exact_distance_to_its_outline() {
    let (r, d) = (1.0, 0.45);
    let s = Shape::vesica(r as f32, d as f32).unwrap();
    assert_eq!(s.exactness(), Exactness::Exact);
    check("vesica", &s, |p| vesica_formula(p, r, d));
    // The outline: the arc of each circle on the far side of the y axis.
    let half = (d / r).acos();
    let outline: Vec<DVec2> = arc(DVec2::new(-d, 0.0), r, -half, half, STEP)
        .chain(arc(
            DVec2::new(d, 0.0),
            r,
            std::f64::consts::PI - half,
            std::f64::consts::PI + half,
            STEP,
        ))
        .collect();
    let mut f = eval(&s);
    let mut rng = Rng(11);
    for _ in 0..150 {
        let p = rng.point(1.5);
        let inside = (p - DVec2::new(d, 0.0)).length() < r && (p + DVec2::new(d, 0.0)).length() < r;
        let want = if inside {
            -brute(p, &outline)
        } else {
            brute(p, &outline)
        };
        let got = f(p, 0.0);
        assert!(
            (got - want).abs() < 1e-4,
            "{p}: {got} vs brute force {want}"
        );
    }
    let b = s.bounds();
    let tip = ((r * r - d * d) as f32).sqrt();
    assert!((b.max.x - (r - d) as f32).abs() < 1e-6 && (b.max.y - tip).abs() < 1e-6);
    assert!(Shape::vesica(1.0, 1.0).is_err() && Shape::vesica(1.0, -0.1).is_err());
}

fn rounded_x_formula(p: DVec2, w: f64, r: f64) -> f64 {
    let p = p.abs();
    let m = (p.x + p.y).min(w) * 0.5;
    (p - DVec2::splat(m)).length() - r
}

#[test]
fn rounded_x_is_quilez_formula_exact_outside_and_a_bound_inside() {
    let (w, r) = (1.6, 0.15);
    let s = Shape::rounded_x(w as f32, r as f32).unwrap();
    assert_eq!(s.exactness(), Exactness::Bound);
    check("rounded_x", &s, |p| rounded_x_formula(p, w, r));
    // The outline: each bar's edges and end caps where the other bar does
    // not cover them.
    let mut outline = Vec::new();
    for sign in [1.0, -1.0] {
        let dir = DVec2::new(1.0, sign).normalize();
        let normal = dir.perp();
        let end = dir * (w * 0.5 * 2f64.sqrt());
        for side in [1.0, -1.0] {
            outline.extend(segment(
                -end + normal * r * side,
                end + normal * r * side,
                STEP,
            ));
        }
        let angle = dir.y.atan2(dir.x);
        let quarter = std::f64::consts::FRAC_PI_2;
        outline.extend(arc(end, r, angle - quarter, angle + quarter, STEP));
        outline.extend(arc(-end, r, angle + quarter, angle + 3.0 * quarter, STEP));
    }
    let bar = |p: DVec2, sign: f64| {
        let dir = DVec2::new(1.0, sign).normalize();
        let t = p
            .dot(dir)
            .clamp(-w * 0.5 * 2f64.sqrt(), w * 0.5 * 2f64.sqrt());
        (p - dir * t).length() - r
    };
    outline.retain(|&q| bar(q, 1.0) > -1e-9 && bar(q, -1.0) > -1e-9);
    let mut f = eval(&s);
    let mut rng = Rng(5);
    let (mut outside, mut inside) = (0, 0);
    while outside < 120 || inside < 40 {
        let p = rng.point(1.2);
        let is_in = bar(p, 1.0) < 0.0 || bar(p, -1.0) < 0.0;
        let d = brute(p, &outline);
        let got = f(p, 0.0);
        if is_in {
            inside += 1;
            assert!(got < 0.0 && -got <= d + 1e-4, "{p}: {got} vs distance {d}");
        } else {
            outside += 1;
            assert!((got - d).abs() < 1e-4, "{p}: {got} vs brute force {d}");
        }
    }
    // At the crossing the nearest edge is where two bars' edges meet, r·√2 away.
    let centre = f(DVec2::ZERO, 0.0);
    assert!((centre + r).abs() < 1e-6);
    assert!((brute(DVec2::ZERO, &outline) - r * 2f64.sqrt()).abs() < 1e-3);
}

#[test]
fn lines_are_half_planes_on_the_normal_side() {
    let (n, q) = (DVec2::new(1.0, 2.0).normalize(), DVec2::new(0.3, -0.4));
    let s = Shape::line(Vec2::new(1.0, 2.0), Vec2::new(0.3, -0.4)).unwrap();
    assert_eq!(s.exactness(), Exactness::Exact);
    check("line", &s, |p| (q - p).dot(n));
    assert!(Shape::line(Vec2::ZERO, Vec2::ZERO).is_err());
    assert!(Shape::line(Vec2::new(f32::NAN, 1.0), Vec2::ZERO).is_err());
}

#[test]
fn two_d_slabs_arrays_and_elongations_stay_2d() {
    let circle = Shape::infinite_cylinder(0.3).unwrap();
    let slab_xy = Shape::slab([Some(-1.0), Some(0.0), None], [Some(1.0), None, None], 0.0).unwrap();
    let slab_z = Shape::slab([None, None, Some(0.0)], [None, None, Some(1.0)], 0.0).unwrap();
    assert!(slab_xy.is_planar());
    assert!(!slab_z.is_planar());
    assert!(circle.circular_array(5, 1.0).unwrap().is_planar());
    assert!(circle
        .elongate(Vec3::new(0.5, 0.2, 0.0))
        .unwrap()
        .is_planar());
    assert!(!circle
        .elongate(Vec3::new(0.5, 0.2, 0.1))
        .unwrap()
        .is_planar());
    // The 2D slab is fogleman's intersection of lines.
    let lines = Shape::line(Vec2::X, Vec2::new(-1.0, 0.0))
        .unwrap()
        .intersection(&Shape::line(-Vec2::X, Vec2::new(1.0, 0.0)).unwrap(), 0.0)
        .unwrap()
        .intersection(&Shape::line(Vec2::Y, Vec2::ZERO).unwrap(), 0.0)
        .unwrap();
    let (mut a, mut b) = (eval(&slab_xy), eval(&lines));
    let mut rng = Rng(17);
    for _ in 0..500 {
        let p = rng.point(3.0);
        assert!((a(p, 0.0) - b(p, 0.0)).abs() < 1e-6);
    }
    // A 2D elongation is the rectangle's stretch: a circle stretched by
    // (0.5, 0.2) is a rounded rectangle of half-size (0.25 + 0.3, 0.1 + 0.3).
    let stretched = circle.elongate(Vec3::new(0.5, 0.2, 0.0)).unwrap();
    let mut f = eval(&stretched);
    for _ in 0..500 {
        let p = rng.point(2.0);
        let q = (p.abs() - DVec2::new(0.25, 0.1)).max(DVec2::ZERO);
        let want = q.length() - 0.3;
        if want > 0.0 {
            assert!((f(p, 1.0) - want).abs() < 1e-5, "{p}");
        }
    }
}
