//! More of Quilez's 2D distance functions (iquilezles.org, "2D distance
//! functions"): fogleman/sdf's `rounded_rectangle` with a radius per corner,
//! and shapes it lacks (pie, arc, moon, heart, egg, horseshoe, rounded
//! cross, ellipse, parabola, parabola segment and the stroked quadratic and
//! cubic Bézier segments as single nodes; regular polygons, stars,
//! hexagrams, crosses, trapezoids and parallelograms as polygons).
//! Each is a 2D shape in the xy plane, endless along z; what each one's
//! value is (exact or a bound) is said with its constructor, and
//! `crates/sdfray/tests/shapes2d.rs` checks it against brute-force
//! distances to dense samples of the outline.

use crate::error::{check_finite, check_non_negative, check_positive};
use crate::{Aabb, Node, Result, Shape, ShapeError};
use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// Most sides of a [`Shape::regular_polygon`] and points of a [`Shape::star`].
pub const MAX_SIDES: u32 = 4096;

/// Quilez's unit heart (`sdHeart`): its tip at the origin, its lobes
/// circles of radius √2/4 about `(±1/4, 3/4)`; this is its height.
pub const HEART_UNIT_HEIGHT: f32 = 0.75 + std::f32::consts::SQRT_2 / 4.0;

/// Half the width of Quilez's unit heart.
pub const HEART_UNIT_HALF_WIDTH: f32 = 0.25 + std::f32::consts::SQRT_2 / 4.0;

fn bad(node: &'static str, param: &'static str, value: f32, reason: &'static str) -> ShapeError {
    ShapeError::InvalidParameter {
        node,
        param,
        value: f64::from(value),
        reason,
    }
}

fn check_angle(node: &'static str, angle: f32, full_allowed: bool) -> Result<()> {
    check_positive(node, "angle", angle)?;
    if angle > 360.0 || (!full_allowed && angle == 360.0) {
        return Err(bad(
            node,
            "angle",
            angle,
            if full_allowed {
                "must be at most 360 degrees"
            } else {
                "must be less than 360 degrees (a whole disc is a circle)"
            },
        ));
    }
    Ok(())
}

/// Where a moon's two circles cross, `(a, b)`: `a` along the line of
/// centres, `±b` across it (Quilez's `sdMoon`).
#[must_use]
pub fn moon_tips(radius: f32, cut: f32, distance: f32) -> (f32, f32) {
    let a = (radius * radius - cut * cut + distance * distance) / (2.0 * distance);
    (a, (radius * radius - a * a).max(0.0).sqrt())
}

impl Shape {
    /// fogleman/sdf's `rounded_rectangle(size, radius)`: a rectangle of
    /// full `size` whose corners are rounded by `radii`, clockwise from the
    /// top right (top right, bottom right, bottom left, top left, as
    /// fogleman/sdf; each between 0 and half the smaller side). Quilez's
    /// `sdRoundedBox`, each quadrant with its corner's radius: exact.
    pub fn rounded_rectangle(size: Vec2, radii: [f32; 4]) -> Result<Shape> {
        check_positive("rounded_rectangle", "size", size.x)?;
        check_positive("rounded_rectangle", "size", size.y)?;
        for r in radii {
            check_non_negative("rounded_rectangle", "radius", r)?;
            if 2.0 * r > size.min_element() {
                return Err(bad(
                    "rounded_rectangle",
                    "radius",
                    r,
                    "must be at most half the smaller side",
                ));
            }
        }
        Ok(Self::from_node(Node::RoundedRectangle { size, radii }))
    }

    /// Quilez's pie: the sector of the disc of `radius` about the origin
    /// that opens `angle` degrees in all (less than 360), symmetric about
    /// +y. Exact.
    pub fn pie(radius: f32, angle: f32) -> Result<Shape> {
        check_positive("pie", "radius", radius)?;
        check_angle("pie", angle, false)?;
        Ok(Self::from_node(Node::Pie { radius, angle }))
    }

    /// Quilez's arc: the points within `thickness/2` of the arc of the
    /// circle of `radius` that spans `angle` degrees in all (up to 360),
    /// symmetric about +y, so with round ends. The distance to the arc less
    /// `thickness/2`: exact outside, and inside as well when the band does
    /// not reach the centre (`thickness/2 ≤ radius`) and its round ends do
    /// not overlap (`angle ≤ 180`, `angle = 360`, or `radius·sin(angle/2) ≥
    /// thickness/2`); otherwise a bound inside ([`Shape::exactness`] says
    /// which).
    pub fn arc(radius: f32, thickness: f32, angle: f32) -> Result<Shape> {
        check_positive("arc", "radius", radius)?;
        check_positive("arc", "thickness", thickness)?;
        check_angle("arc", angle, true)?;
        Ok(Self::from_node(Node::Arc {
            radius,
            thickness,
            angle,
        }))
    }

    /// Whether [`Shape::arc`]'s value is exact inside as well (see there).
    #[must_use]
    pub fn arc_is_exact(radius: f32, thickness: f32, angle: f32) -> bool {
        let half = (angle * 0.5).to_radians();
        let rb = thickness * 0.5;
        rb <= radius && (angle <= 180.0 || angle == 360.0 || radius * half.sin() >= rb)
    }

    /// Quilez's moon: the disc of `radius` about the origin less the disc
    /// of `cut` about `(distance, 0)`, the two circles crossing (`|radius −
    /// cut| < distance < radius + cut`). Exact.
    pub fn moon(radius: f32, cut: f32, distance: f32) -> Result<Shape> {
        check_positive("moon", "radius", radius)?;
        check_positive("moon", "cut", cut)?;
        check_positive("moon", "distance", distance)?;
        if !((radius - cut).abs() < distance && distance < radius + cut) {
            return Err(bad(
                "moon",
                "distance",
                distance,
                "must lie between |radius − cut| and radius + cut (the circles must cross)",
            ));
        }
        Ok(Self::from_node(Node::Moon {
            radius,
            cut,
            distance,
        }))
    }

    /// Quilez's heart, `height` tall (tip down, lobes up) and centred on
    /// its box: his unit heart (`sdHeart`, [`HEART_UNIT_HEIGHT`] tall)
    /// scaled. Exact.
    pub fn heart(height: f32) -> Result<Shape> {
        check_positive("heart", "height", height)?;
        Ok(Self::from_node(Node::Heart { height }))
    }

    /// Quilez's egg (`sdEgg`): round below, a half disc of radius `bottom`
    /// about the origin; above, arcs of radius `2·bottom − top` meet a cap
    /// of radius `top` about `(0, √3·(bottom − top))`. `0 ≤ top < bottom`.
    /// Exact.
    pub fn egg(bottom: f32, top: f32) -> Result<Shape> {
        check_positive("egg", "bottom", bottom)?;
        check_non_negative("egg", "top", top)?;
        if top >= bottom {
            return Err(bad("egg", "top", top, "must be less than bottom"));
        }
        Ok(Self::from_node(Node::Egg { bottom, top }))
    }

    /// Quilez's horseshoe (`sdHorseshoe`): a band `thickness` wide about
    /// the arc of the circle of `radius` that leaves an opening of `angle`
    /// degrees in all about +y (0 < angle < 360), and from each end of the
    /// arc a straight leg `length` long (≥ 0) going on along its tangent,
    /// with a flat end. Quilez's `c = (cos, sin)` of half the opening,
    /// `r = radius`, `w = (length, thickness/2)`. The band may not reach
    /// past the centre (`thickness/2 ≤ radius`) and the legs may not cross
    /// the y axis (`length·cos(angle/2) ≤ (radius − thickness/2)·
    /// sin(angle/2)`: Quilez's formula folds the plane there, so a leg
    /// crossing it would be cut off). Exact.
    pub fn horseshoe(radius: f32, angle: f32, length: f32, thickness: f32) -> Result<Shape> {
        check_positive("horseshoe", "radius", radius)?;
        check_angle("horseshoe", angle, false)?;
        check_non_negative("horseshoe", "length", length)?;
        check_positive("horseshoe", "thickness", thickness)?;
        let inner = radius - thickness * 0.5;
        if inner < 0.0 {
            return Err(bad(
                "horseshoe",
                "thickness",
                thickness,
                "must be at most twice the radius (the band may not reach past the centre)",
            ));
        }
        let (s, c) = (angle * 0.5).to_radians().sin_cos();
        if length * c > inner * s {
            return Err(bad(
                "horseshoe",
                "length",
                length,
                "must keep the legs off the y axis: length·cos(angle/2) ≤ \
                 (radius − thickness/2)·sin(angle/2)",
            ));
        }
        Ok(Self::from_node(Node::Horseshoe {
            radius,
            angle,
            length,
            thickness,
        }))
    }

    /// Quilez's rounded cross (`sdRoundedCross`): four tips at `(±width/2,
    /// 0)` and `(0, ±height/2)`, each tip joined to the next by the arc of
    /// the circle through both centred on the corner of the box between
    /// them, so the sides bow in. Quilez's unit shape with `h` is
    /// `rounded_cross(2, 2h)`; either side may be the longer. Exact.
    pub fn rounded_cross(width: f32, height: f32) -> Result<Shape> {
        check_positive("rounded_cross", "width", width)?;
        check_positive("rounded_cross", "height", height)?;
        Ok(Self::from_node(Node::RoundedCross { width, height }))
    }

    /// A six-pointed star: two equilateral triangles, its tips `radius`
    /// from the centre, one up (Quilez's `sdHexagram(p, r)` is
    /// `hexagram(2r)`). A [`Shape::star`] of 6 points with the corners
    /// between them `radius/√3` from the centre, so a [`Shape::polygon`]:
    /// exact.
    pub fn hexagram(radius: f32) -> Result<Shape> {
        check_positive("hexagram", "radius", radius)?;
        Shape::star(6, radius, radius / 3f32.sqrt())
    }

    /// Quilez's quadratic Bézier segment (`sdBezier`) from `a` to `c`,
    /// pulled towards `b`, stroked `thickness` wide with round ends: the
    /// distance to the curve less `thickness/2`. The distance is found
    /// from the cubic whose roots are the curve's points nearest a point,
    /// solved in closed form (Cardano's formula where it has one real root,
    /// the trigonometric one where three), so it is exact outside the
    /// stroke; inside it is a bound (exact unless the stroke overlaps
    /// itself or is wider than the curve's turning allows, which
    /// [`Shape::exactness`] does not tell apart). Control points on a line
    /// with `b` midway are a straight segment; `a`, `b` and `c` may not all
    /// coincide.
    pub fn quadratic_bezier(a: Vec2, b: Vec2, c: Vec2, thickness: f32) -> Result<Shape> {
        for (param, v) in [("a", a), ("b", b), ("c", c)] {
            check_finite("quadratic_bezier", param, v.x)?;
            check_finite("quadratic_bezier", param, v.y)?;
        }
        check_positive("quadratic_bezier", "thickness", thickness)?;
        if a == b && b == c {
            return Err(bad(
                "quadratic_bezier",
                "c",
                c.x,
                "a, b and c must not all be the same point",
            ));
        }
        Ok(Self::from_node(Node::QuadraticBezier {
            a,
            b,
            c,
            thickness,
        }))
    }

    /// An ellipse of semi-axes `radii` (along x and y) about the origin
    /// (Quilez's `sdEllipse(p, ab)` with `ab = radii`). Exact: in the
    /// point's quadrant the nearest point of the outline is the one foot of
    /// a normal there, the single root of a quartic on `[0, 1]` (in the
    /// half-angle parameter), found by bisection to the last bit of an
    /// `f32` (see docs/modelling.md); a circle when both radii agree.
    pub fn ellipse(radii: Vec2) -> Result<Shape> {
        check_positive("ellipse", "radii", radii.x)?;
        check_positive("ellipse", "radii", radii.y)?;
        Ok(Self::from_node(Node::Ellipse { radii }))
    }

    /// The inside of the parabola `y = k·x²` (Quilez's `sdParabola(p, k)`):
    /// above it for `k > 0`, below for `k < 0`; `k ≠ 0`. Endless, so its
    /// box is a half plane. Exact: the nearest point's `x` is the real root
    /// of a cubic with the point's `|x|` sign, in closed form.
    pub fn parabola(k: f32) -> Result<Shape> {
        check_finite("parabola", "k", k)?;
        if k == 0.0 {
            return Err(bad(
                "parabola",
                "k",
                k,
                "must not be 0 (the parabola would be the line y = 0)",
            ));
        }
        Ok(Self::from_node(Node::Parabola { k }))
    }

    /// A parabola segment: the region between the chord from `(−width/2,
    /// 0)` to `(width/2, 0)` and the parabolic arc over it through `(0,
    /// height)` (Quilez's `sdParabola(p, wi, he)` with `wi = width/2`,
    /// `he = height`, closed by its chord: his sign is that of the whole
    /// parabola, so past the segment's ends his field jumps where the
    /// parabola goes on). Exact: the nearer of the arc (the parabola's
    /// nearest point clamped to the arc) and the chord.
    pub fn parabola_segment(width: f32, height: f32) -> Result<Shape> {
        check_positive("parabola_segment", "width", width)?;
        check_positive("parabola_segment", "height", height)?;
        Ok(Self::from_node(Node::ParabolaSegment { width, height }))
    }

    /// The cubic Bézier segment from `a` to `d` with control points `b` and
    /// `c`, stroked `thickness` wide with round ends: the distance to the
    /// curve less `thickness/2`. The nearest parameters are roots of a
    /// quintic, which no formula gives; each lies alone in an interval where
    /// the quintic is monotone, bounded by the roots of its derivative, and
    /// so on down to a quadratic whose roots are fixed (they do not depend
    /// on the point), so every root is found by bisection to the last bit of
    /// an `f32`. Exact outside the stroke; inside it is a bound (exact
    /// unless the stroke overlaps itself or is wider than the curve's
    /// turning allows, which [`Shape::exactness`] does not tell apart).
    /// About 4,000 tape instructions a point. The four points may not all
    /// coincide.
    pub fn cubic_bezier(a: Vec2, b: Vec2, c: Vec2, d: Vec2, thickness: f32) -> Result<Shape> {
        for (param, v) in [("a", a), ("b", b), ("c", c), ("d", d)] {
            check_finite("cubic_bezier", param, v.x)?;
            check_finite("cubic_bezier", param, v.y)?;
        }
        check_positive("cubic_bezier", "thickness", thickness)?;
        if a == b && b == c && c == d {
            return Err(bad(
                "cubic_bezier",
                "d",
                d.x,
                "a, b, c and d must not all be the same point",
            ));
        }
        Ok(Self::from_node(Node::CubicBezier {
            a,
            b,
            c,
            d,
            thickness,
        }))
    }

    /// A regular polygon of `sides` sides with inradius `radius` (centre to
    /// the middle of a side), one side down (`sides = 6` is fogleman/sdf's
    /// `hexagon`). A [`Shape::polygon`]: exact.
    pub fn regular_polygon(sides: u32, radius: f32) -> Result<Shape> {
        check_positive("regular_polygon", "radius", radius)?;
        if !(3..=MAX_SIDES).contains(&sides) {
            return Err(bad(
                "regular_polygon",
                "sides",
                sides as f32,
                "must be 3 to 4096",
            ));
        }
        let n = sides as f32;
        let corner = radius / (PI / n).cos();
        let points = (0..sides)
            .map(|k| {
                let a = -PI / 2.0 + PI / n + TAU * k as f32 / n;
                Vec2::new(a.cos(), a.sin()) * corner
            })
            .collect();
        Shape::polygon(points)
    }

    /// A star of `points` points, their tips `outer` from the centre (one
    /// up) and the corners between them `inner` from it (`0 < inner <
    /// outer`; Quilez's `sdStar`). A [`Shape::polygon`]: exact.
    pub fn star(points: u32, outer: f32, inner: f32) -> Result<Shape> {
        check_positive("star", "outer", outer)?;
        check_positive("star", "inner", inner)?;
        if inner >= outer {
            return Err(bad("star", "inner", inner, "must be less than outer"));
        }
        if !(2..=MAX_SIDES).contains(&points) {
            return Err(bad("star", "points", points as f32, "must be 2 to 4096"));
        }
        let n = points as f32;
        let vertices = (0..2 * points)
            .map(|k| {
                let a = PI / 2.0 + PI * k as f32 / n;
                let r = if k % 2 == 0 { outer } else { inner };
                Vec2::new(a.cos(), a.sin()) * r
            })
            .collect();
        Shape::polygon(vertices)
    }

    /// A plus sign: two bars of full `length` along x and y, each
    /// `thickness` wide (`0 < thickness < length`; Quilez's `sdCross`
    /// without rounding). A [`Shape::polygon`]: exact.
    pub fn cross(length: f32, thickness: f32) -> Result<Shape> {
        check_positive("cross", "length", length)?;
        check_positive("cross", "thickness", thickness)?;
        if thickness >= length {
            return Err(bad(
                "cross",
                "thickness",
                thickness,
                "must be less than length",
            ));
        }
        let (l, t) = (length * 0.5, thickness * 0.5);
        let quarter = [Vec2::new(l, -t), Vec2::new(l, t), Vec2::new(t, t)];
        let mut points = Vec::with_capacity(12);
        for turn in 0..4 {
            for q in quarter {
                let q = match turn {
                    0 => q,
                    1 => Vec2::new(-q.y, q.x),
                    2 => -q,
                    _ => Vec2::new(q.y, -q.x),
                };
                points.push(q);
            }
        }
        Shape::polygon(points)
    }

    /// An isosceles trapezoid of full `height` centred on the origin,
    /// `bottom` and `top` its half-widths at `y = ∓height/2` (Quilez's
    /// `sdTrapezoid(p, r1, r2, he)` with `he = height/2`; one of the two may
    /// be 0). A [`Shape::polygon`]: exact.
    pub fn trapezoid(bottom: f32, top: f32, height: f32) -> Result<Shape> {
        check_non_negative("trapezoid", "bottom", bottom)?;
        check_non_negative("trapezoid", "top", top)?;
        check_positive("trapezoid", "height", height)?;
        if bottom + top == 0.0 {
            return Err(bad(
                "trapezoid",
                "bottom",
                bottom,
                "and top must not both be 0",
            ));
        }
        let h = height * 0.5;
        let mut points = vec![Vec2::new(-bottom, -h)];
        if bottom > 0.0 {
            points.push(Vec2::new(bottom, -h));
        }
        points.push(Vec2::new(top, h));
        if top > 0.0 {
            points.push(Vec2::new(-top, h));
        }
        Shape::polygon(points)
    }

    /// A parallelogram of full `width` and `height` centred on the origin,
    /// its top side moved `skew` along +x from its bottom side (Quilez's
    /// `sdParallelogram(p, wi, he, sk)` is `width = 2·wi`, `height = 2·he`,
    /// `skew = 2·sk`). A [`Shape::polygon`]: exact.
    pub fn parallelogram(width: f32, height: f32, skew: f32) -> Result<Shape> {
        check_positive("parallelogram", "width", width)?;
        check_positive("parallelogram", "height", height)?;
        check_finite("parallelogram", "skew", skew)?;
        let (w, h, s) = (width * 0.5, height * 0.5, skew * 0.5);
        Shape::polygon(vec![
            Vec2::new(-w - s, -h),
            Vec2::new(w - s, -h),
            Vec2::new(w + s, h),
            Vec2::new(-w + s, h),
        ])
    }
}

/// A cubic Bézier segment's power-basis coefficients: `B(t) = p0 + p1·t +
/// p2·t² + p3·t³` (in `f64`, as the compiler needs them).
#[must_use]
pub fn cubic_power_basis(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> [glam::DVec2; 4] {
    let (a, b, c, d) = (a.as_dvec2(), b.as_dvec2(), c.as_dvec2(), d.as_dvec2());
    [
        a,
        3.0 * (b - a),
        3.0 * (a - 2.0 * b + c),
        d - a + 3.0 * (b - c),
    ]
}

/// The real roots of `c0 + c1·t + c2·t²` (none, one or two; a linear or
/// constant polynomial when `c2 = 0`), without cancellation.
#[must_use]
pub fn quadratic_roots(c0: f64, c1: f64, c2: f64) -> [Option<f64>; 2] {
    if c2 == 0.0 {
        return [(c1 != 0.0).then(|| -c0 / c1), None];
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return [None, None];
    }
    let big = -0.5 * (c1 + c1.signum() * disc.sqrt());
    if big == 0.0 {
        return [Some(0.0), None];
    }
    [Some(big / c2), Some(c0 / big)]
}

/// The box of one of these nodes in the xy plane, endless along z.
pub(crate) fn bounds(node: &Node) -> Option<Aabb> {
    let (lo, hi) = match *node {
        Node::RoundedRectangle { size, .. } => (-size * 0.5, size * 0.5),
        Node::Pie { radius, angle } => {
            let half = (angle * 0.5).to_radians();
            let x = if half >= PI / 2.0 {
                radius
            } else {
                radius * half.sin()
            };
            (
                Vec2::new(-x, (radius * half.cos()).min(0.0)),
                Vec2::new(x, radius),
            )
        }
        Node::Arc {
            radius,
            thickness,
            angle,
        } => {
            let (half, rb) = ((angle * 0.5).to_radians(), thickness * 0.5);
            let x = radius * half.min(PI / 2.0).sin() + rb;
            (
                Vec2::new(-x, radius * half.cos() - rb),
                Vec2::new(x, radius + rb),
            )
        }
        Node::Moon { radius, .. } => (Vec2::splat(-radius), Vec2::splat(radius)),
        Node::Heart { height } => {
            let s = height / HEART_UNIT_HEIGHT;
            let h = Vec2::new(HEART_UNIT_HALF_WIDTH * s, height * 0.5);
            (-h, h)
        }
        Node::Egg { bottom, top } => (
            Vec2::new(-bottom, -bottom),
            Vec2::new(bottom, 3f32.sqrt() * (bottom - top) + top),
        ),
        Node::Horseshoe {
            radius,
            angle,
            length,
            thickness,
        } => {
            // The right half: the arc from the end at half the opening
            // round to −y, and the leg; the left mirrors it.
            let (s, c) = (angle * 0.5).to_radians().sin_cos();
            let w = thickness * 0.5;
            let (end, along) = (Vec2::new(s, c), Vec2::new(-c, s));
            let mut lo = Vec2::new(0.0, -(radius + w));
            let mut hi = Vec2::new(if c >= 0.0 { radius + w } else { 0.0 }, lo.y);
            for p in [
                end * (radius + w),
                end * (radius - w),
                end * (radius + w) + along * length,
                end * (radius - w) + along * length,
            ] {
                lo = lo.min(p);
                hi = hi.max(p);
            }
            let x = hi.x.max(-lo.x);
            (Vec2::new(-x, lo.y), Vec2::new(x, hi.y))
        }
        Node::RoundedCross { width, height } => {
            let h = Vec2::new(width, height) * 0.5;
            (-h, h)
        }
        Node::QuadraticBezier { a, b, c, thickness } => {
            // Each coordinate of B(t) = a + 2t(b − a) + t²(a − 2b + c) is
            // extreme at t = 0, 1 or where its derivative vanishes.
            let (d, e) = (b - a, a - 2.0 * b + c);
            let (mut lo, mut hi) = (a.min(c), a.max(c));
            for axis in 0..2 {
                if e[axis] != 0.0 {
                    let t = -d[axis] / e[axis];
                    if (0.0..=1.0).contains(&t) {
                        let v = a[axis] + 2.0 * t * d[axis] + t * t * e[axis];
                        lo[axis] = lo[axis].min(v);
                        hi[axis] = hi[axis].max(v);
                    }
                }
            }
            let w = Vec2::splat(thickness * 0.5);
            (lo - w, hi + w)
        }
        Node::Ellipse { radii } => (-radii, radii),
        Node::Parabola { k } => {
            let inf = f32::INFINITY;
            if k > 0.0 {
                (Vec2::new(-inf, 0.0), Vec2::splat(inf))
            } else {
                (Vec2::splat(-inf), Vec2::new(inf, 0.0))
            }
        }
        Node::ParabolaSegment { width, height } => {
            (Vec2::new(-width * 0.5, 0.0), Vec2::new(width * 0.5, height))
        }
        Node::CubicBezier {
            a,
            b,
            c,
            d,
            thickness,
        } => {
            // Each coordinate is extreme at t = 0, 1 or a root of its
            // derivative, 3(b − a)(1 − t)² + 6(c − b)t(1 − t) + 3(d − c)t².
            let [p0, p1, p2, p3] = cubic_power_basis(a, b, c, d);
            let (mut lo, mut hi) = (a.min(d), a.max(d));
            for axis in 0..2 {
                let roots = quadratic_roots(p1[axis], 2.0 * p2[axis], 3.0 * p3[axis]);
                for t in roots.into_iter().flatten() {
                    if (0.0..=1.0).contains(&t) {
                        let v = ((p3[axis] * t + p2[axis]) * t + p1[axis]) * t + p0[axis];
                        lo[axis] = lo[axis].min(v as f32);
                        hi[axis] = hi[axis].max(v as f32);
                    }
                }
            }
            // The power basis rounds: widen by a few ulps of the span.
            let w = Vec2::splat(thickness * 0.5) + (hi - lo).abs() * 1e-6;
            (lo - w, hi + w)
        }
        _ => return None,
    };
    Some(Aabb::new(
        Vec3::new(lo.x, lo.y, f32::NEG_INFINITY),
        Vec3::new(hi.x, hi.y, f32::INFINITY),
    ))
}
