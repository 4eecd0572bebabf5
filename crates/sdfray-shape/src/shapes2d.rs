//! More of Quilez's 2D distance functions (iquilezles.org, "2D distance
//! functions"): fogleman/sdf's `rounded_rectangle` with a radius per corner,
//! and shapes it lacks (pie, arc, moon, heart, egg, horseshoe, rounded
//! cross and the stroked quadratic Bézier segment as single nodes; regular
//! polygons, stars, hexagrams, crosses, trapezoids and parallelograms as
//! polygons).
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
        _ => return None,
    };
    Some(Aabb::new(
        Vec3::new(lo.x, lo.y, f32::NEG_INFINITY),
        Vec3::new(hi.x, hi.y, f32::INFINITY),
    ))
}
