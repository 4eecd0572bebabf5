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

// ---- Quilez's other 2D shapes (`sdfray_shape::shapes2d`) ----

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// `loop_` (closed) with points inserted so that consecutive ones are under
/// [`STEP`] apart.
fn densify(loop_: &[DVec2]) -> Vec<DVec2> {
    let n = loop_.len();
    (0..n)
        .flat_map(|i| {
            let (a, b) = (loop_[i], loop_[(i + 1) % n]);
            let steps = ((b - a).length() / STEP).ceil().max(1.0) as usize;
            (0..steps).map(move |k| a + (b - a) * (k as f64 / steps as f64))
        })
        .collect()
}

/// Whether `p` is inside the closed polygons `loops` (even-odd rule).
fn inside(p: DVec2, loops: &[Vec<DVec2>]) -> bool {
    let mut odd = false;
    for l in loops {
        for i in 0..l.len() {
            let (a, b) = (l[i], l[(i + 1) % l.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                odd = !odd;
            }
        }
    }
    odd
}

/// The shape against the signed distance to `loops` (sampled densely; the
/// sign by the even-odd rule) at random points of the square of half-side
/// `reach`: equal within 1e-4 when the shape says it is exact, a lower
/// bound of the right sign otherwise. Every loop point lies in the shape's
/// bounds, and sampled Lipschitz ratios stay under its bound.
fn against_outline(name: &str, shape: &Shape, loops: &[Vec<DVec2>], reach: f64) {
    assert!(shape.is_planar(), "{name} is 2D");
    let loops: Vec<Vec<DVec2>> = loops.iter().map(|l| densify(l)).collect();
    let all: Vec<DVec2> = loops.iter().flatten().copied().collect();
    let b = shape.bounds();
    assert!(b.min.z == f32::NEG_INFINITY && b.max.z == f32::INFINITY);
    for q in &all {
        let q = q.as_vec2();
        assert!(
            q.x >= b.min.x - 1e-5
                && q.x <= b.max.x + 1e-5
                && q.y >= b.min.y - 1e-5
                && q.y <= b.max.y + 1e-5,
            "{name}: outline point {q} outside the bounds {b:?}"
        );
    }
    let exact = shape.exactness() == Exactness::Exact;
    let mut f = eval(shape);
    let mut rng = Rng(0x5eed ^ name.len() as u64);
    let (mut ins, mut outs) = (0, 0);
    while ins < 60 || outs < 60 {
        let p = rng.point(reach);
        let d = brute(p, &all);
        if d < 1e-3 {
            continue; // too near the outline for the crossing test
        }
        let is_in = inside(p, &loops);
        let want = if is_in { -d } else { d };
        let got = f(p, 3.0 * rng.next() - 1.5);
        if is_in {
            ins += 1;
        } else {
            outs += 1;
        }
        if exact {
            assert!(
                (got - want).abs() < 1e-4,
                "{name} at {p}: {got} vs brute force {want}"
            );
        } else {
            assert!(
                got.signum() == want.signum() && got.abs() <= d + 1e-4,
                "{name} at {p}: {got} is no bound of {want}"
            );
        }
        if got < 0.0 {
            let q = p.as_vec2();
            assert!(q.x >= b.min.x && q.x <= b.max.x && q.y >= b.min.y && q.y <= b.max.y);
        }
    }
    // Points on the axes, where symmetric formulas meet their branches
    // (x = 0 or y = 0 exactly, which random points never are).
    for i in -8..=8 {
        for p in [
            DVec2::new(0.0, reach * i as f64 / 8.0),
            DVec2::new(reach * i as f64 / 8.0, 0.0),
        ] {
            let d = brute(p, &all);
            if d < 1e-3 {
                continue;
            }
            let want = if inside(p, &loops) { -d } else { d };
            let got = f(p, 0.0);
            if exact {
                assert!(
                    (got - want).abs() < 1e-4,
                    "{name} at {p} (on an axis): {got} vs brute force {want}"
                );
            } else {
                assert!(
                    got.signum() == want.signum() && got.abs() <= d + 1e-4,
                    "{name} at {p} (on an axis): {got} is no bound of {want}"
                );
            }
        }
    }
    let l = f64::from(shape.lipschitz());
    let mut worst = 0.0f64;
    for _ in 0..4000 {
        let a = rng.point(reach);
        let reach = 0.05 + rng.next();
        let c = a + rng.point(reach);
        worst = worst.max((f(a, 0.0) - f(c, 0.0)).abs() / (a - c).length());
    }
    assert!(worst <= l * 1.001 + 1e-4, "{name}: ratio {worst} > {l}");
    assert!(
        worst > 0.5,
        "{name}: the samples never tested the bound ({worst})"
    );
}

/// The point at `phi` radians from +y towards +x, `r` from `c`.
fn from_up(c: DVec2, r: f64, phi: f64) -> DVec2 {
    c + DVec2::new(phi.sin(), phi.cos()) * r
}

#[test]
fn rounded_rectangles_are_exact_with_a_radius_per_corner() {
    let (w, h) = (2.0, 1.2);
    for radii in [[0.3f64, 0.0, 0.6, 0.1], [0.25; 4], [0.6, 0.6, 0.0, 0.6]] {
        let s = Shape::rounded_rectangle(Vec2::new(w as f32, h as f32), radii.map(|r| r as f32))
            .unwrap();
        assert_eq!(s.exactness(), Exactness::Exact);
        // Corners counter-clockwise from the bottom right, with fogleman's
        // radii (clockwise from the top right): BR r1, TR r0, TL r3, BL r2.
        let corners = [
            (DVec2::new(w, -h) * 0.5, radii[1], -FRAC_PI_2),
            (DVec2::new(w, h) * 0.5, radii[0], 0.0),
            (DVec2::new(-w, h) * 0.5, radii[3], FRAC_PI_2),
            (DVec2::new(-w, -h) * 0.5, radii[2], PI),
        ];
        let mut outline = Vec::new();
        for (corner, r, a0) in corners {
            let centre = corner - corner.signum() * r;
            outline.extend(arc(centre, r, a0, a0 + FRAC_PI_2, STEP));
        }
        against_outline("rounded_rectangle", &s, &[outline], 1.6);
    }
    let size = Vec2::new(2.0, 1.0);
    assert!(Shape::rounded_rectangle(size, [0.6, 0.0, 0.0, 0.0]).is_err());
    assert!(Shape::rounded_rectangle(size, [0.1, -0.1, 0.0, 0.0]).is_err());
    assert!(Shape::rounded_rectangle(Vec2::new(0.0, 1.0), [0.0; 4]).is_err());
}

#[test]
fn pies_are_exact_sectors() {
    for degrees in [40.0f64, 90.0, 200.0, 330.0] {
        let r = 1.1f64;
        let s = Shape::pie(r as f32, degrees as f32).unwrap();
        let half = f64::to_radians(degrees) * 0.5;
        let mut outline = vec![DVec2::ZERO];
        let n = 4000;
        outline.extend(
            (0..=n).map(|i| from_up(DVec2::ZERO, r, -half + 2.0 * half * i as f64 / n as f64)),
        );
        against_outline("pie", &s, &[outline], 1.5);
    }
    assert!(Shape::pie(1.0, 360.0).is_err() && Shape::pie(1.0, 0.0).is_err());
    assert!(Shape::pie(-1.0, 90.0).is_err());
}

/// The distance from `p` to the arc of `radius` spanning `half` radians
/// each side of +y, by dense sampling.
fn arc_curve_distance(p: DVec2, radius: f64, half: f64) -> f64 {
    let n = (2.0 * half * radius / STEP) as usize;
    (0..=n)
        .map(|i| {
            (p - from_up(
                DVec2::ZERO,
                radius,
                -half + 2.0 * half * i as f64 / n as f64,
            ))
            .length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn arcs_are_exact_unless_their_ends_overlap() {
    // (radius, thickness, angle, exact)
    let cases = [
        (1.0, 0.3, 120.0, true),
        (1.0, 0.4, 300.0, true),
        (1.0, 0.2, 360.0, true),
        (1.0, 0.8, 340.0, false), // the round ends overlap
        (0.3, 0.8, 90.0, false),  // the band covers the centre
    ];
    for (ra, t, degrees, exact) in cases {
        let (ra, t, degrees): (f64, f64, f64) = (ra, t, degrees);
        let s = Shape::arc(ra as f32, t as f32, degrees as f32).unwrap();
        assert_eq!(
            s.exactness() == Exactness::Exact,
            exact,
            "arc {ra} {t} {degrees}"
        );
        let (half, rb) = (f64::to_radians(degrees) * 0.5, t * 0.5);
        // The value is the distance to the arc less half the thickness.
        let mut f = eval(&s);
        let mut rng = Rng(23);
        for _ in 0..60 {
            let p = rng.point(1.6);
            let want = arc_curve_distance(p, ra, half) - rb;
            assert!(
                (f(p, 0.0) - want).abs() < 1e-4,
                "arc at {p}: {} vs {want}",
                f(p, 0.0)
            );
        }
        let n = 4000;
        let along = |r: f64, a0: f64, a1: f64| -> Vec<DVec2> {
            (0..=n)
                .map(|i| from_up(DVec2::ZERO, r, a0 + (a1 - a0) * i as f64 / n as f64))
                .collect()
        };
        let loops = if degrees == 360.0 {
            vec![along(ra + rb, 0.0, TAU), along(ra - rb, 0.0, TAU)]
        } else if exact {
            // Outer side, the round end past +half, inner side, the end past −half.
            let mut l = along(ra + rb, -half, half);
            let end = from_up(DVec2::ZERO, ra, half);
            let (radial, beyond) = (
                DVec2::new(half.sin(), half.cos()),
                DVec2::new(half.cos(), -half.sin()),
            );
            l.extend((0..=n).map(|i| {
                let t = PI * i as f64 / n as f64;
                end + (radial * t.cos() + beyond * t.sin()) * rb
            }));
            l.extend(along(ra - rb, half, -half));
            let end = from_up(DVec2::ZERO, ra, -half);
            let (radial, beyond) = (
                DVec2::new(-half.sin(), half.cos()),
                DVec2::new(-half.cos(), -half.sin()),
            );
            l.extend((0..=n).map(|i| {
                let t = PI * i as f64 / n as f64;
                end + (-radial * t.cos() + beyond * t.sin()) * rb
            }));
            vec![l]
        } else {
            continue;
        };
        against_outline("arc", &s, &loops, 1.6);
    }
    assert!(Shape::arc(1.0, 0.0, 90.0).is_err() && Shape::arc(1.0, 0.1, 361.0).is_err());
}

#[test]
fn moons_are_exact() {
    for (ra, rb, d) in [(1.0f64, 0.8f64, 0.5f64), (1.0, 1.2, 0.9), (1.0, 0.5, 1.2)] {
        let s = Shape::moon(ra as f32, rb as f32, d as f32).unwrap();
        let a = (ra * ra - rb * rb + d * d) / (2.0 * d);
        let b = (ra * ra - a * a).sqrt();
        let tip = b.atan2(a);
        let psi = b.atan2(a - d);
        let mut outline: Vec<DVec2> = arc(DVec2::ZERO, ra, tip, TAU - tip, STEP).collect();
        outline.extend(arc(DVec2::new(d, 0.0), rb, TAU - psi, psi, STEP));
        against_outline("moon", &s, &[outline], 1.5);
    }
    assert!(Shape::moon(1.0, 0.5, 1.6).is_err() && Shape::moon(1.0, 0.5, 0.4).is_err());
}

#[test]
fn hearts_are_exact_and_centred() {
    let height = 1.8f64;
    let s = Shape::heart(height as f32).unwrap();
    // Quilez's unit heart: the square on the diagonal from (0, 0) to
    // (0, 1) and two discs of radius √2/4 about (±1/4, 3/4).
    let r = 2f64.sqrt() / 4.0;
    let unit_height = 0.75 + r;
    let mut unit = vec![DVec2::ZERO];
    unit.extend(arc(
        DVec2::new(0.25, 0.75),
        r,
        -PI / 4.0,
        3.0 * PI / 4.0,
        STEP,
    ));
    unit.extend(arc(
        DVec2::new(-0.25, 0.75),
        r,
        PI / 4.0,
        5.0 * PI / 4.0,
        STEP,
    ));
    let k = height / unit_height;
    let outline: Vec<DVec2> = unit
        .iter()
        .map(|q| *q * k - DVec2::new(0.0, height * 0.5))
        .collect();
    against_outline("heart", &s, &[outline], 1.4);
    let b = s.bounds();
    assert!((b.max.y - b.min.y - height as f32).abs() < 1e-5 && (b.max.y + b.min.y).abs() < 1e-6);
    assert!(Shape::heart(0.0).is_err());
}

#[test]
fn eggs_are_exact() {
    for (ra, rb) in [(1.0f64, 0.3f64), (0.8, 0.0), (1.0, 0.9)] {
        let s = Shape::egg(ra as f32, rb as f32).unwrap();
        let r = ra - rb;
        let k = 3f64.sqrt();
        let mut outline: Vec<DVec2> = arc(DVec2::ZERO, ra, PI, TAU, STEP).collect();
        outline.extend(arc(DVec2::new(-r, 0.0), 2.0 * r + rb, 0.0, PI / 3.0, STEP));
        outline.extend(arc(
            DVec2::new(0.0, k * r),
            rb,
            PI / 3.0,
            2.0 * PI / 3.0,
            STEP,
        ));
        outline.extend(arc(
            DVec2::new(r, 0.0),
            2.0 * r + rb,
            2.0 * PI / 3.0,
            PI,
            STEP,
        ));
        against_outline("egg", &s, &[outline], 2.0);
    }
    assert!(Shape::egg(1.0, 1.0).is_err() && Shape::egg(1.0, -0.1).is_err());
}

#[test]
fn polygon_shapes_have_their_vertices() {
    let ring = |n: usize, r: f64, a0: f64| -> Vec<DVec2> {
        (0..n)
            .map(|i| {
                let a = a0 + TAU * i as f64 / n as f64;
                DVec2::new(a.cos(), a.sin()) * r
            })
            .collect()
    };
    // A regular pentagon of inradius 0.8, one side down.
    let pentagon = Shape::regular_polygon(5, 0.8).unwrap();
    let corner = 0.8 / (PI / 5.0).cos();
    against_outline(
        "regular_polygon",
        &pentagon,
        &[ring(5, corner, -FRAC_PI_2 + PI / 5.0)],
        1.2,
    );
    assert!((eval(&pentagon)(DVec2::ZERO, 0.0) + 0.8).abs() < 1e-5);
    // A five-pointed star, a point up.
    let star = Shape::star(5, 1.0, 0.4).unwrap();
    let tips = ring(5, 1.0, FRAC_PI_2);
    let dents = ring(5, 0.4, FRAC_PI_2 + PI / 5.0);
    let star_loop: Vec<DVec2> = tips
        .iter()
        .zip(&dents)
        .flat_map(|(a, b)| [*a, *b])
        .collect();
    against_outline("star", &star, &[star_loop], 1.3);
    // A plus sign.
    let cross = Shape::cross(2.0, 0.5).unwrap();
    let (l, t) = (1.0, 0.25);
    let plus = vec![
        DVec2::new(l, -t),
        DVec2::new(l, t),
        DVec2::new(t, t),
        DVec2::new(t, l),
        DVec2::new(-t, l),
        DVec2::new(-t, t),
        DVec2::new(-l, t),
        DVec2::new(-l, -t),
        DVec2::new(-t, -t),
        DVec2::new(-t, -l),
        DVec2::new(t, -l),
        DVec2::new(t, -t),
    ];
    against_outline("cross", &cross, &[plus], 1.3);
    // Trapezoid and parallelogram.
    let trap = Shape::trapezoid(1.0, 0.4, 1.2).unwrap();
    let trap_loop = vec![
        DVec2::new(-1.0, -0.6),
        DVec2::new(1.0, -0.6),
        DVec2::new(0.4, 0.6),
        DVec2::new(-0.4, 0.6),
    ];
    against_outline("trapezoid", &trap, &[trap_loop], 1.3);
    let par = Shape::parallelogram(1.2, 0.8, 0.6).unwrap();
    let par_loop = vec![
        DVec2::new(-0.9, -0.4),
        DVec2::new(0.3, -0.4),
        DVec2::new(0.9, 0.4),
        DVec2::new(-0.3, 0.4),
    ];
    against_outline("parallelogram", &par, &[par_loop], 1.3);
    // Bad parameters are refused.
    assert!(Shape::regular_polygon(2, 1.0).is_err() && Shape::regular_polygon(6, -1.0).is_err());
    assert!(Shape::star(5, 0.5, 0.5).is_err() && Shape::star(1, 1.0, 0.5).is_err());
    assert!(Shape::cross(1.0, 1.0).is_err() && Shape::trapezoid(0.0, 0.0, 1.0).is_err());
    assert!(Shape::parallelogram(1.0, 1.0, f32::NAN).is_err());
}

/// Points of the arc of `r` about `c` from `phi0` to `phi1` (radians from
/// +y towards +x).
fn arc_from_up(c: DVec2, r: f64, phi0: f64, phi1: f64) -> Vec<DVec2> {
    let n = 4000;
    (0..=n)
        .map(|i| from_up(c, r, phi0 + (phi1 - phi0) * i as f64 / n as f64))
        .collect()
}

#[test]
fn horseshoes_are_exact() {
    // (radius, angle, length, thickness)
    let cases = [
        (1.0f64, 120.0f64, 0.6f64, 0.3f64),
        (1.0, 60.0, 0.2, 0.2),
        (0.8, 200.0, 0.9, 0.4),
        (1.0, 300.0, 1.2, 0.25),
        (1.0, 180.0, 0.0, 0.5),
        (1.0, 200.0, 0.9, 2.0), // the band reaches the centre
        (1.0, 90.0, 0.69, 0.6), // the legs' inner corners all but on the y axis
    ];
    for (r, degrees, length, thickness) in cases {
        let s =
            Shape::horseshoe(r as f32, degrees as f32, length as f32, thickness as f32).unwrap();
        assert_eq!(s.exactness(), Exactness::Exact);
        let (t, w) = (f64::to_radians(degrees) * 0.5, thickness * 0.5);
        let (end, along) = (DVec2::new(t.sin(), t.cos()), DVec2::new(-t.cos(), t.sin()));
        // The right half: outer arc up from −y, the leg out and back, the
        // inner arc down; the left half mirrors it.
        let mut right = arc_from_up(DVec2::ZERO, r + w, PI, t);
        right.extend([
            end * (r + w) + along * length,
            end * (r - w) + along * length,
        ]);
        right.extend(arc_from_up(DVec2::ZERO, r - w, t, PI));
        let mut outline = right.clone();
        outline.extend(right.iter().rev().map(|p| DVec2::new(-p.x, p.y)));
        against_outline("horseshoe", &s, &[outline], 2.2);
    }
    let bad = [
        (Shape::horseshoe(0.0, 90.0, 1.0, 0.1), "radius"),
        (Shape::horseshoe(1.0, 360.0, 1.0, 0.1), "angle"),
        (Shape::horseshoe(1.0, 90.0, -1.0, 0.1), "length"),
        (Shape::horseshoe(1.0, 90.0, 1.0, 0.0), "thickness"),
        (Shape::horseshoe(1.0, 90.0, 0.1, 2.1), "thickness"),
        (Shape::horseshoe(1.0, 90.0, 0.75, 0.6), "length"), // would cross the axis
    ];
    for (e, param) in bad {
        let e = e.unwrap_err().to_string();
        assert!(e.contains("horseshoe") && e.contains(param), "{e}");
    }
}

#[test]
fn rounded_crosses_are_exact_either_way_up() {
    for (width, height) in [(2.0f64, 1.0f64), (1.0, 1.0), (0.8, 2.2), (2.0, 0.3)] {
        let s = Shape::rounded_cross(width as f32, height as f32).unwrap();
        assert_eq!(s.exactness(), Exactness::Exact);
        // From each tip to the next counter-clockwise, about the corner of
        // the box between them (radius k = (a² + b²)/2b, b the shorter).
        let (a, b) = (width * 0.5, height * 0.5);
        let tips = [
            DVec2::new(a, 0.0),
            DVec2::new(0.0, b),
            DVec2::new(-a, 0.0),
            DVec2::new(0.0, -b),
        ];
        let mut outline = Vec::new();
        for i in 0..4 {
            let (p, q) = (tips[i], tips[(i + 1) % 4]);
            let corner = DVec2::new(p.x + q.x, p.y + q.y);
            let k = corner.length_squared() / (2.0 * a.min(b));
            let centre = if a >= b {
                DVec2::new(corner.x, corner.y.signum() * k)
            } else {
                DVec2::new(corner.x.signum() * k, corner.y)
            };
            let (a0, mut a1) = (
                (p - centre).y.atan2((p - centre).x),
                (q - centre).y.atan2((q - centre).x),
            );
            // The short way round (the arc bows towards the centre).
            if a1 - a0 > PI {
                a1 -= TAU;
            } else if a0 - a1 > PI {
                a1 += TAU;
            }
            let r = (p - centre).length();
            outline.extend(arc(centre, r, a0, a1, STEP));
        }
        against_outline("rounded_cross", &s, &[outline], 1.4);
    }
    for (w, h, param) in [(0.0f32, 1.0f32, "width"), (1.0, -1.0, "height")] {
        let e = Shape::rounded_cross(w, h).unwrap_err().to_string();
        assert!(e.contains("rounded_cross") && e.contains(param), "{e}");
    }
}

#[test]
fn hexagrams_are_two_triangles() {
    let r = 1.2f64;
    let s = Shape::hexagram(r as f32).unwrap();
    // Tips every 60° from +y, the corners between them r/√3 out.
    let outline: Vec<DVec2> = (0..12)
        .map(|i| {
            from_up(
                DVec2::ZERO,
                if i % 2 == 0 { r } else { r / 3f64.sqrt() },
                PI / 6.0 * i as f64,
            )
        })
        .collect();
    against_outline("hexagram", &s, &[outline], 1.6);
    // At the centre: minus the distance to the corners between the tips.
    assert!((eval(&s)(DVec2::ZERO, 0.0) + r / 3f64.sqrt()).abs() < 1e-5);
    let e = Shape::hexagram(0.0).unwrap_err().to_string();
    assert!(e.contains("hexagram") && e.contains("radius"), "{e}");
}

/// The distance from `p` to the curve `a + 2t(b − a) + t²(a − 2b + c)`,
/// `t` in [0, 1], by dense sampling.
fn bezier_distance(p: DVec2, curve: &[DVec2]) -> f64 {
    brute(p, curve)
}

fn bezier_samples(a: DVec2, b: DVec2, c: DVec2) -> Vec<DVec2> {
    let n = 40_000;
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            a * (1.0 - t) * (1.0 - t) + b * 2.0 * t * (1.0 - t) + c * t * t
        })
        .collect()
}

#[test]
fn quadratic_beziers_are_the_distance_to_the_curve_less_half_the_stroke() {
    let v = DVec2::new;
    // (a, b, c, thickness, half-side of the square sampled)
    let cases = [
        (v(-1.0, -0.5), v(0.0, 1.5), v(1.0, -0.5), 0.2f64, 2.0f64),
        (v(-1.2, 0.3), v(0.9, 0.8), v(0.2, -1.0), 0.05, 2.0),
        (v(0.0, 0.0), v(2.0, 0.1), v(0.3, 0.0), 0.3, 2.5), // folds back sharply
        (v(-1.0, 0.0), v(0.5, 0.0), v(1.0, 0.0), 0.1, 2.0), // on a line, b past the middle
        (v(-1.0, -1.0), v(0.0, 0.0), v(1.0, 1.0), 0.4, 2.0), // a straight segment
        (v(-1.0, 0.0), v(0.0, 1e-3), v(1.0, 0.0), 0.1, 2.0), // all but straight
        (v(-30.0, 5.0), v(10.0, 40.0), v(25.0, -20.0), 2.0, 50.0),
        (v(-0.01, 0.0), v(0.0, 0.02), v(0.01, 0.005), 0.002, 0.03),
    ];
    for (a, b, c, thickness, reach) in cases {
        let s = Shape::quadratic_bezier(a.as_vec2(), b.as_vec2(), c.as_vec2(), thickness as f32)
            .unwrap();
        assert!(s.is_planar());
        assert_eq!(s.exactness(), Exactness::Bound);
        let curve = bezier_samples(a, b, c);
        let mut f = eval(&s);
        let mut rng = Rng(0xbe21);
        let tolerance = 1e-4 * reach.max(1.0) / 2.0;
        for _ in 0..400 {
            let p = rng.point(reach);
            let want = bezier_distance(p, &curve) - thickness * 0.5;
            let got = f(p, rng.next() * 4.0 - 2.0);
            assert!(
                (got - want).abs() < tolerance,
                "bezier {a} {b} {c} at {p}: {got} vs brute force {want}"
            );
        }
        // The box holds the stroke.
        let bx = s.bounds();
        for q in curve.iter().step_by(50) {
            for off in [v(1.0, 0.0), v(-1.0, 0.0), v(0.0, 1.0), v(0.0, -1.0)] {
                let q = (*q + off * thickness * 0.5).as_vec2();
                assert!(
                    q.x >= bx.min.x - 1e-5 * reach as f32
                        && q.x <= bx.max.x + 1e-5 * reach as f32
                        && q.y >= bx.min.y - 1e-5 * reach as f32
                        && q.y <= bx.max.y + 1e-5 * reach as f32,
                    "{q} outside {bx:?}"
                );
            }
        }
        let mut worst = 0.0f64;
        for _ in 0..4000 {
            let p = rng.point(reach);
            let step = reach * (0.02 + 0.5 * rng.next());
            let q = p + rng.point(step);
            worst = worst.max((f(p, 0.0) - f(q, 0.0)).abs() / (p - q).length());
        }
        assert!(worst <= 1.001 + 1e-4, "bezier {a} {b} {c}: ratio {worst}");
        assert!(worst > 0.5, "{worst}");
    }
    let p = Vec2::new(0.5, 0.5);
    for (shape, param) in [
        (Shape::quadratic_bezier(p, p, p, 0.1), "c"),
        (
            Shape::quadratic_bezier(Vec2::ZERO, p, Vec2::X, 0.0),
            "thickness",
        ),
        (
            Shape::quadratic_bezier(Vec2::new(f32::NAN, 0.0), p, Vec2::X, 0.1),
            "a",
        ),
    ] {
        let e = shape.unwrap_err().to_string();
        assert!(e.contains("quadratic_bezier") && e.contains(param), "{e}");
    }
}

/// Points of the ellipse of semi-axes `r`, closer together than a chord's
/// sag could matter (under 1e-6 for radii up to 2).
fn ellipse_loop(r: DVec2) -> Vec<DVec2> {
    let n = 40_000;
    (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            DVec2::new(r.x * t.cos(), r.y * t.sin())
        })
        .collect()
}

#[test]
fn ellipses_are_exact() {
    for r in [
        DVec2::new(1.0, 0.5),
        DVec2::new(0.3, 1.2),
        DVec2::new(0.8, 0.8),
        DVec2::new(1.5, 0.05),
    ] {
        let s = Shape::ellipse(r.as_vec2()).unwrap();
        assert_eq!(s.exactness(), Exactness::Exact);
        let outline = ellipse_loop(r);
        against_outline("ellipse", &s, std::slice::from_ref(&outline), 2.0);
        // On the axes and near the centre, where the nearest point jumps
        // (inside the evolute) and where one of the formula's terms vanishes.
        let mut f = eval(&s);
        let dense = densify(&outline);
        let mut rng = Rng(0xe111);
        for i in 0..400 {
            let t = rng.next() * 2.0 - 1.0;
            let p = match i % 4 {
                0 => DVec2::new(t * 2.0, 0.0),
                1 => DVec2::new(0.0, t * 2.0),
                2 => rng.point(0.05),
                _ => DVec2::new(t * r.x, 1e-4 * rng.next()),
            };
            let d = brute(p, &dense);
            let inside = (p.x / r.x).powi(2) + (p.y / r.y).powi(2) < 1.0;
            let want = if inside { -d } else { d };
            let got = f(p, 0.0);
            assert!(
                (got - want).abs() < 1e-4,
                "ellipse {r} at {p}: {got} vs brute force {want}"
            );
        }
    }
    for (shape, param) in [
        (Shape::ellipse(Vec2::new(0.0, 1.0)), "radii"),
        (Shape::ellipse(Vec2::new(1.0, f32::NAN)), "radii"),
    ] {
        let e = shape.unwrap_err().to_string();
        assert!(e.contains("ellipse") && e.contains(param), "{e}");
    }
}

#[test]
fn parabolas_are_exact() {
    for k in [1.0f64, 0.3, -2.0, 8.0] {
        let s = Shape::parabola(k as f32).unwrap();
        assert!(s.is_planar());
        assert_eq!(s.exactness(), Exactness::Exact);
        // The parabola's points with |x| ≤ 6: the nearest to any point of
        // the square of half-side 2 has |x| ≤ 2 + 2/|k|·…, well inside.
        let n = 240_000;
        let curve: Vec<DVec2> = (0..=n)
            .map(|i| {
                let x = -6.0 + 12.0 * i as f64 / n as f64;
                DVec2::new(x, k * x * x)
            })
            .collect();
        let mut f = eval(&s);
        let mut rng = Rng(0xfa2a);
        // Random points, then points on the axis of symmetry, where the
        // cubic's two branches meet (x = 0 exactly, above and below the
        // focus 1/(4k)).
        let axis = (-8..=8).map(|i| DVec2::new(0.0, i as f64 / 4.0));
        let random: Vec<DVec2> = (0..600).map(|_| rng.point(2.0)).collect();
        for p in random.into_iter().chain(axis) {
            let d = brute(p, &curve);
            let inside = k * (p.y - k * p.x * p.x) > 0.0;
            let want = if inside { -d } else { d };
            let got = f(p, rng.next() * 4.0 - 2.0);
            assert!(
                (got - want).abs() < 1e-4,
                "parabola {k} at {p}: {got} vs brute force {want}"
            );
        }
        let b = s.bounds();
        assert!(b.min.x == f32::NEG_INFINITY && b.max.x == f32::INFINITY);
        assert!(if k > 0.0 {
            b.min.y == 0.0
        } else {
            b.max.y == 0.0
        });
        for q in curve.iter().step_by(1000) {
            let q = q.as_vec2();
            assert!(q.y >= b.min.y && q.y <= b.max.y, "{q} outside {b:?}");
        }
        let mut worst = 0.0f64;
        for _ in 0..4000 {
            let a = rng.point(2.0);
            let step = 0.05 + rng.next();
            let c = a + rng.point(step);
            worst = worst.max((f(a, 0.0) - f(c, 0.0)).abs() / (a - c).length());
        }
        assert!(
            worst <= 1.001 + 1e-4 && worst > 0.5,
            "parabola {k}: {worst}"
        );
    }
    for (shape, param) in [
        (Shape::parabola(0.0), "k"),
        (Shape::parabola(f32::INFINITY), "k"),
    ] {
        let e = shape.unwrap_err().to_string();
        assert!(e.contains("parabola") && e.contains(param), "{e}");
    }
}

#[test]
fn parabola_segments_are_exact() {
    for (w, h) in [(2.0f64, 1.0f64), (0.5, 1.5), (3.0, 0.2)] {
        let s = Shape::parabola_segment(w as f32, h as f32).unwrap();
        assert_eq!(s.exactness(), Exactness::Exact);
        let n = 20_000;
        // The arc from (w/2, 0) over the top to (−w/2, 0); the chord closes it.
        let outline: Vec<DVec2> = (0..=n)
            .map(|i| {
                let x = w * 0.5 - w * i as f64 / n as f64;
                DVec2::new(x, h * (1.0 - (2.0 * x / w).powi(2)))
            })
            .collect();
        against_outline("parabola_segment", &s, &[outline], 2.0);
    }
    for (shape, param) in [
        (Shape::parabola_segment(0.0, 1.0), "width"),
        (Shape::parabola_segment(1.0, -1.0), "height"),
    ] {
        let e = shape.unwrap_err().to_string();
        assert!(e.contains("parabola_segment") && e.contains(param), "{e}");
    }
}

fn cubic_samples(pts: [DVec2; 4], n: usize) -> Vec<DVec2> {
    let [a, b, c, d] = pts;
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let u = 1.0 - t;
            a * u * u * u + b * 3.0 * u * u * t + c * 3.0 * u * t * t + d * t * t * t
        })
        .collect()
}

#[test]
fn cubic_beziers_are_the_distance_to_the_curve_less_half_the_stroke() {
    let v = DVec2::new;
    // (a, b, c, d, thickness, half-side of the square sampled)
    let cases = [
        (
            [v(-1.0, -0.5), v(-0.5, 1.5), v(0.5, -1.5), v(1.0, 0.5)],
            0.2f64,
            2.0f64,
        ), // an S
        (
            [v(-1.0, 0.0), v(1.5, 1.5), v(-1.5, 1.5), v(1.0, 0.0)],
            0.05,
            2.0,
        ), // a loop
        (
            [v(-1.0, 0.0), v(1.0, 1.0), v(-1.0, 1.0), v(1.0, 0.0)],
            0.1,
            2.0,
        ), // a cusp
        (
            [v(-1.0, -1.0), v(-0.2, -0.2), v(0.4, 0.4), v(1.0, 1.0)],
            0.3,
            2.0,
        ), // straight
        (
            [v(-1.0, 0.0), v(2.0, 0.0), v(-2.0, 0.0), v(1.0, 0.0)],
            0.1,
            2.0,
        ), // on a line, doubling back
        (
            [
                v(-1.0, 0.0),
                v(-1.0 / 3.0, 1.0),
                v(1.0 / 3.0, 1.0),
                v(1.0, 0.0),
            ],
            0.1,
            2.0,
        ), // a quadratic
        (
            [v(0.0, 0.0), v(1.0, 1.0), v(-1.0, 1.0), v(0.0, 0.0)],
            0.1,
            1.5,
        ), // closed
        (
            [v(-1.0, 0.0), v(-1.0, 0.0), v(1.0, 0.0), v(1.0, 1.0)],
            0.1,
            2.0,
        ), // b = a
        (
            [
                v(99.0, 50.0),
                v(100.0, 52.0),
                v(101.0, 48.0),
                v(102.0, 50.0),
            ],
            0.2,
            3.0,
        ), // far off
        (
            [v(-30.0, 5.0), v(10.0, 40.0), v(25.0, -20.0), v(-5.0, -35.0)],
            2.0,
            50.0,
        ),
        (
            [v(-0.01, 0.0), v(0.0, 0.02), v(0.01, -0.02), v(0.02, 0.005)],
            0.002,
            0.03,
        ),
    ];
    for (pts, thickness, reach) in cases {
        let [a, b, c, d] = pts.map(|p| p.as_vec2());
        let s = Shape::cubic_bezier(a, b, c, d, thickness as f32).unwrap();
        assert!(s.is_planar());
        assert_eq!(s.exactness(), Exactness::Bound);
        let curve = cubic_samples(pts, 100_000);
        let centre = (curve.iter().fold(DVec2::MAX, |m, p| m.min(*p))
            + curve.iter().fold(DVec2::MIN, |m, p| m.max(*p)))
            * 0.5;
        let mut f = eval(&s);
        let mut rng = Rng(0xcb1c);
        let tolerance = 1e-4 * reach.max(1.0) / 2.0;
        for i in 0..600 {
            // Most points about the curve, some on it (the nearest
            // parameters crowd there).
            let p = if i % 5 == 0 {
                let on = curve[(rng.next() * 100_000.0) as usize];
                on + rng.point(thickness)
            } else {
                centre + rng.point(reach)
            };
            let want = brute(p, &curve) - thickness * 0.5;
            let got = f(p, rng.next() * 4.0 - 2.0);
            assert!(
                (got - want).abs() < tolerance,
                "cubic {pts:?} at {p}: {got} vs brute force {want}"
            );
        }
        let bx = s.bounds();
        let slack = 1e-5 * reach.max(1.0) as f32;
        for q in curve.iter().step_by(50) {
            for off in [v(1.0, 0.0), v(-1.0, 0.0), v(0.0, 1.0), v(0.0, -1.0)] {
                let q = (*q + off * thickness * 0.5).as_vec2();
                assert!(
                    q.x >= bx.min.x - slack
                        && q.x <= bx.max.x + slack
                        && q.y >= bx.min.y - slack
                        && q.y <= bx.max.y + slack,
                    "{q} outside {bx:?}"
                );
            }
        }
        let mut worst = 0.0f64;
        for _ in 0..4000 {
            let p = centre + rng.point(reach);
            let step = reach * (0.02 + 0.5 * rng.next());
            let q = p + rng.point(step);
            worst = worst.max((f(p, 0.0) - f(q, 0.0)).abs() / (p - q).length());
        }
        assert!(worst <= 1.001 + 1e-4, "cubic {pts:?}: ratio {worst}");
        assert!(worst > 0.5, "{worst}");
    }
    // The cost docs/modelling.md states: about 4,000 instructions (12
    // bisections of 24 steps at most); the ellipse about 300.
    let stroke = Shape::cubic_bezier(
        Vec2::new(-1.0, -0.5),
        Vec2::new(-0.5, 1.5),
        Vec2::new(0.5, -1.5),
        Vec2::new(1.0, 0.5),
        0.2,
    )
    .unwrap();
    let n = Tape::new(&stroke).unwrap().len();
    assert!((3000..5000).contains(&n), "{n} instructions");
    let n = Tape::new(&Shape::ellipse(Vec2::new(1.0, 0.5)).unwrap())
        .unwrap()
        .len();
    assert!((200..400).contains(&n), "{n} instructions");
    let p = Vec2::new(0.5, 0.5);
    for (shape, param) in [
        (Shape::cubic_bezier(p, p, p, p, 0.1), "d"),
        (
            Shape::cubic_bezier(Vec2::ZERO, p, p, Vec2::X, 0.0),
            "thickness",
        ),
        (
            Shape::cubic_bezier(Vec2::ZERO, p, Vec2::new(0.0, f32::INFINITY), Vec2::X, 0.1),
            "c",
        ),
    ] {
        let e = shape.unwrap_err().to_string();
        assert!(e.contains("cubic_bezier") && e.contains(param), "{e}");
    }
}

/// The interval evaluator's range over random boxes holds the values
/// sampled in them (the bisections' brackets stay finite and inside their
/// intervals), and the gradient evaluator agrees with finite differences.
#[test]
fn new_curves_have_sound_intervals_and_gradients() {
    use sdfray_eval::{GradientEvaluator, IntervalEvaluator};
    use sdfray_shape::Aabb;
    let shapes = [
        Shape::ellipse(Vec2::new(1.0, 0.4)).unwrap(),
        Shape::parabola(0.6).unwrap(),
        Shape::parabola_segment(1.5, 1.0).unwrap(),
        Shape::cubic_bezier(
            Vec2::new(-1.0, 0.0),
            Vec2::new(1.5, 1.5),
            Vec2::new(-1.5, 1.5),
            Vec2::new(1.0, 0.0),
            0.1,
        )
        .unwrap(),
    ];
    let mut rng = Rng(0x1a7e);
    for s in &shapes {
        let tape = Tape::new(s).unwrap();
        let mut f = eval(s);
        let mut iv = IntervalEvaluator::new(&tape);
        let mut grad = GradientEvaluator::new(&tape);
        for _ in 0..200 {
            let c = rng.point(2.0);
            let h = DVec2::new(rng.next(), rng.next()) * 0.5;
            let b = Aabb::new(
                Vec3::new((c.x - h.x) as f32, (c.y - h.y) as f32, -1.0),
                Vec3::new((c.x + h.x) as f32, (c.y + h.y) as f32, 1.0),
            );
            let range = iv.eval_box(&b);
            assert!(
                !range.nan && range.lo.is_finite() && range.hi.is_finite(),
                "{} {range:?}",
                s.kind()
            );
            for _ in 0..20 {
                let p = c + DVec2::new(rng.next() * 2.0 - 1.0, rng.next() * 2.0 - 1.0) * h;
                let v = f(p, 0.0) as f32;
                assert!(
                    range.lo <= v + 1e-5 && v <= range.hi + 1e-5,
                    "{} at {p}: {v} outside {range:?}",
                    s.kind()
                );
            }
        }
        for _ in 0..200 {
            let p = rng.point(2.0);
            let (v, g) = grad.eval(Vec3::new(p.x as f32, p.y as f32, 0.0));
            let e = 1e-3;
            let dx = (f(p + DVec2::X * e, 0.0) - f(p - DVec2::X * e, 0.0)) / (2.0 * e);
            let dy = (f(p + DVec2::Y * e, 0.0) - f(p - DVec2::Y * e, 0.0)) / (2.0 * e);
            // Away from the creases (where the nearest point jumps).
            if ((dx * dx + dy * dy).sqrt() - 1.0).abs() < 1e-2 {
                assert!(
                    (f64::from(g.x) - dx).abs() < 1e-2 && (f64::from(g.y) - dy).abs() < 1e-2,
                    "{} at {p}: gradient {g} vs ({dx}, {dy}), value {v}",
                    s.kind()
                );
            }
        }
    }
}
