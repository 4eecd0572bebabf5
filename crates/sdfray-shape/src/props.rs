//! What every node reports about itself: exactness, a global Lipschitz bound and
//! a bounding box, computed once per distinct node (shared subtrees are visited
//! once, so graphs with heavy sharing stay linear).

use crate::{Aabb, BinaryOp, Exactness, Node, Shape, UnaryOp};
use glam::Vec3;
use std::collections::HashMap;

/// Summary of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Props {
    pub exactness: Exactness,
    pub lipschitz: f32,
    pub bounds: Aabb,
    /// A range holding every value of the node (infinite when unknown); lets
    /// products of bounded terms (`sin x · cos y`) get finite Lipschitz bounds.
    pub range: (f32, f32),
}

const FULL: (f32, f32) = (f32::NEG_INFINITY, f32::INFINITY);

fn magnitude(r: (f32, f32)) -> f32 {
    r.0.abs().max(r.1.abs())
}

/// Range of a product (infinite where unknown), with a little slack for rounding.
fn range_mul(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    let p = [a.0 * b.0, a.0 * b.1, a.1 * b.0, a.1 * b.1];
    if p.iter().any(|v| v.is_nan()) {
        return FULL;
    }
    let lo = p.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = p.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    widen((lo, hi))
}

fn widen(r: (f32, f32)) -> (f32, f32) {
    let m = 1e-6 * (r.0.abs().max(r.1.abs())) + 1e-30;
    (r.0 - m, r.1 + m)
}

/// `‖J‖` of the twist map at radius `rho` for a rate of `k` radians per unit
/// (Galin et al. 2020: `(kρ + √(k²ρ² + 4)) / 2`).
#[must_use]
pub fn twist_jacobian_bound(k: f32, rho: f32) -> f32 {
    let kr = (k * rho).abs();
    (kr + (kr * kr + 4.0).sqrt()) * 0.5
}

/// A bound of `‖J‖` of the bend map (rotation about z by `k·x`) over `|x|, |y| ≤ rho`:
/// the Frobenius norm of `[[1 − k y, 0], [k x, 1]]`.
#[must_use]
pub fn bend_jacobian_bound(k: f32, rho: f32) -> f32 {
    let kr = (k * rho).abs();
    ((1.0 + kr) * (1.0 + kr) + kr * kr + 1.0).sqrt()
}

/// A bound of `‖J‖` of the taper map `(x/s, y, z/s)`, `s = 1 + k y`, over the box
/// `bounds` of the tapered shape; `s_min`, `s_max` are the extremes of `s` there.
#[must_use]
pub fn taper_jacobian_bound(k: f32, radius_xz: f32, s_min: f32) -> f32 {
    let slope = radius_xz * k.abs() / (s_min * s_min);
    (2.0 / (s_min * s_min) + 1.0 + slope * slope).sqrt()
}

/// `‖I + c·a bᵀ‖` (spectral norm) maximised over `c` in `slopes`: the
/// Jacobian of a map `p ↦ p + a·e(t(p))` with `∇t = b` is `I + e′·a bᵀ`,
/// whose singular values off the plane of `a` and `b` are 1 and whose two
/// others have the sum of squares `s = 2 + 2c(a·b) + c²|a|²|b|²` and the
/// product `|1 + c(a·b)|`, so the larger is `√((s + √(s² − 4(1 + c a·b)²))/2)`.
/// The norm is convex in `c`, so the ends of the range give its maximum.
#[must_use]
pub fn rank_one_jacobian_bound(a: Vec3, b: Vec3, slopes: (f32, f32)) -> f32 {
    if !(slopes.0.is_finite() && slopes.1.is_finite()) {
        return f32::INFINITY;
    }
    let (ab, aa, bb) = (
        f64::from(a.dot(b)),
        f64::from(a.length_squared()),
        f64::from(b.length_squared()),
    );
    let at = |c: f64| {
        let s = 2.0 + 2.0 * c * ab + c * c * aa * bb;
        let d = 1.0 + c * ab;
        ((s + (s * s - 4.0 * d * d).max(0.0).sqrt()) * 0.5).sqrt()
    };
    let sigma = at(f64::from(slopes.0)).max(at(f64::from(slopes.1)));
    (sigma * (1.0 + 1e-6)) as f32
}

/// Whether `shape`'s value is within the distance bounds that the
/// transitions' blend bound relies on: exact, or a sharp union of such
/// (exact outside, and inside no deeper than its children's boxes allow).
fn distance_like(shape: &Shape) -> bool {
    match shape.node() {
        Node::Union { children, k } => *k == 0.0 && children.iter().all(distance_like),
        _ => shape.exactness() == Exactness::Exact,
    }
}

/// A bound `Δ` of `|f_a − f_b|` over all space, for the transitions'
/// Lipschitz bound, when both are [`distance_like`] with finite boxes.
/// With `D` the diagonal of the boxes' union `U` and `r` the larger of
/// their half smallest sides: outside `U` both values are distances to
/// surfaces within `U`, between `dist(p, U)` and `dist(p, U) + D`, so they
/// differ by at most `D`; inside `U` each is at most `D` and at least `−r`
/// (no point is deeper inside than half its box's smallest side), so they
/// differ by at most `D + r`.
fn blend_gap(a: &Shape, b: &Shape, ba: &Aabb, bb: &Aabb) -> f32 {
    let finite = |x: &Aabb| x.min.is_finite() && x.max.is_finite();
    if !(distance_like(a) && distance_like(b) && finite(ba) && finite(bb)) {
        return f32::INFINITY;
    }
    let u = ba.union(bb);
    let d = (u.max - u.min).length();
    let r = |x: &Aabb| (x.max - x.min).min_element() * 0.5;
    (d + r(ba).max(r(bb))) * (1.0 + 1e-6)
}

/// The Lipschitz bound of a blend `(1 − e)·f_a + e·f_b` with `e = e(t)`:
/// `|1 − e|·L_a + |e|·L_b` at the extremes of `e` (convex in `e`), plus
/// `max|e′|·|∇t|·Δ` for the term `e′ ∇t (f_b − f_a)`.
fn blend_lipschitz(ease: crate::Ease, grad_t: f32, la: f32, lb: f32, gap: f32) -> f32 {
    let (e0, e1) = ease.value_range();
    let mix = |e: f32| (1.0 - e).abs() * la + e.abs() * lb;
    let slope = ease.max_slope() * grad_t;
    let turn = if slope == 0.0 { 0.0 } else { slope * gap };
    mix(e0).max(mix(e1)) + turn
}

/// Derived quantities of deformations that both this crate and the compiler need.
pub mod deform {
    use crate::Aabb;
    use glam::Vec3;

    /// Twist: the radius of the cylinder (about y) that holds the shape.
    #[must_use]
    pub fn twist_radius(child: &Aabb) -> f32 {
        child.max_radius_xz()
    }

    /// Bend: the clamp box `[-ρ, ρ]² × [z range]` holding the bent shape.
    #[must_use]
    pub fn bend_box(child: &Aabb) -> Aabb {
        let x = child.min.x.abs().max(child.max.x.abs());
        let y = child.min.y.abs().max(child.max.y.abs());
        let rho = (x * x + y * y).sqrt();
        Aabb::new(
            Vec3::new(-rho, -rho, child.min.z),
            Vec3::new(rho, rho, child.max.z),
        )
    }

    /// Taper: the clamp box holding the tapered shape, and `(s_min, s_max)`.
    #[must_use]
    pub fn taper_box(child: &Aabb, rate: f32) -> (Aabb, f32, f32) {
        let s0 = 1.0 + rate * child.min.y;
        let s1 = 1.0 + rate * child.max.y;
        let (s_min, s_max) = (s0.min(s1), s0.max(s1));
        let x = child.min.x.abs().max(child.max.x.abs()) * s_max;
        let z = child.min.z.abs().max(child.max.z.abs()) * s_max;
        (
            Aabb::new(Vec3::new(-x, child.min.y, -z), Vec3::new(x, child.max.y, z)),
            s_min,
            s_max,
        )
    }
}

fn primitive_bounds(node: &Node) -> Option<Aabb> {
    Some(match node {
        Node::Sphere { radius } => Aabb::centered(Vec3::splat(*radius)),
        Node::Box { size } | Node::RoundBox { size, .. } => Aabb::centered(*size * 0.5),
        Node::Torus { major, minor } | Node::CappedTorus { major, minor, .. } => {
            Aabb::centered(Vec3::new(major + minor, *minor, major + minor))
        }
        Node::Capsule { a, b, radius } => Aabb::new(a.min(*b), a.max(*b)).grown(*radius),
        Node::Cylinder { radius, height } => {
            Aabb::centered(Vec3::new(*radius, height * 0.5, *radius))
        }
        Node::Cone {
            height,
            bottom,
            top,
        } => {
            let r = bottom.max(*top);
            Aabb::centered(Vec3::new(r, height * 0.5, r))
        }
        Node::Plane { normal, offset } => {
            // Axis-aligned half-spaces have a finite side.
            let mut b = Aabb::INFINITE;
            for axis in 0..3 {
                let n = normal[axis];
                if n.abs() == 1.0 {
                    if n > 0.0 {
                        b.max[axis] = *offset;
                    } else {
                        b.min[axis] = -*offset;
                    }
                }
            }
            b
        }
        Node::Ellipsoid { radii } => Aabb::centered(*radii),
        Node::Rectangle { size } => {
            let mut b = Aabb::centered(Vec3::new(size.x * 0.5, size.y * 0.5, 0.0));
            b.min.z = f32::NEG_INFINITY;
            b.max.z = f32::INFINITY;
            b
        }
        Node::Polygon { points } => {
            let lo = points
                .iter()
                .fold(glam::Vec2::splat(f32::INFINITY), |a, p| a.min(*p));
            let hi = points
                .iter()
                .fold(glam::Vec2::splat(f32::NEG_INFINITY), |a, p| a.max(*p));
            Aabb::new(
                Vec3::new(lo.x, lo.y, f32::NEG_INFINITY),
                Vec3::new(hi.x, hi.y, f32::INFINITY),
            )
        }
        Node::Outline { loops } => {
            let (lo, hi) = loops.iter().flatten().fold(
                (
                    glam::Vec2::splat(f32::INFINITY),
                    glam::Vec2::splat(f32::NEG_INFINITY),
                ),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            );
            Aabb::new(
                Vec3::new(lo.x, lo.y, f32::NEG_INFINITY),
                Vec3::new(hi.x, hi.y, f32::INFINITY),
            )
        }
        Node::InfiniteCylinder { radius } => {
            let mut b = Aabb::centered(Vec3::splat(*radius));
            b.min.z = f32::NEG_INFINITY;
            b.max.z = f32::INFINITY;
            b
        }
        Node::RoundedX { width, radius } => {
            let mut b = Aabb::centered(Vec3::splat(width * 0.5 + radius));
            b.min.z = f32::NEG_INFINITY;
            b.max.z = f32::INFINITY;
            b
        }
        Node::Vesica { radius, distance } => {
            let tip = (radius * radius - distance * distance).sqrt();
            let mut b = Aabb::centered(Vec3::new(radius - distance, tip, 0.0));
            b.min.z = f32::NEG_INFINITY;
            b.max.z = f32::INFINITY;
            b
        }
        Node::RoundedRectangle { .. }
        | Node::Pie { .. }
        | Node::Arc { .. }
        | Node::Moon { .. }
        | Node::Heart { .. }
        | Node::Egg { .. }
        | Node::Horseshoe { .. }
        | Node::RoundedCross { .. }
        | Node::QuadraticBezier { .. }
        | Node::Ellipse { .. }
        | Node::Parabola { .. }
        | Node::ParabolaSegment { .. }
        | Node::CubicBezier { .. } => return crate::shapes2d::bounds(node),
        Node::Octahedron { size } => Aabb::centered(Vec3::splat(*size)),
        Node::HexPrism { radius, height } => {
            let c = radius * 2.0 / 3f32.sqrt();
            Aabb::centered(Vec3::new(c, height * 0.5, c))
        }
        Node::TriPrism { radius, height } => {
            Aabb::centered(Vec3::new(radius * 2.0, height * 0.5, radius * 2.0))
        }
        _ => return None,
    })
}

fn compute(shape: &Shape, child: &[Props]) -> Props {
    use Exactness::*;
    let c0 = child.first().copied();
    let node = shape.node();
    if let Some(bounds) = primitive_bounds(node) {
        let (exactness, lipschitz) = match node {
            Node::Ellipsoid { .. } | Node::RoundedX { .. } => (Bound, 1.0),
            Node::Arc {
                radius,
                thickness,
                angle,
            } if !Shape::arc_is_exact(*radius, *thickness, *angle) => (Bound, 1.0),
            // Exact outside; inside where the stroke overlaps itself or is
            // wider than the curve's turning allows, a bound.
            Node::QuadraticBezier { .. } | Node::CubicBezier { .. } => (Bound, 1.0),
            _ => (Exact, 1.0),
        };
        return Props {
            exactness,
            lipschitz,
            bounds,
            range: FULL,
        };
    }
    let at_most_bound = |e: Exactness| e.weaker(Bound);
    let p = match node {
        Node::Union { k, .. } => {
            let exactness = child.iter().fold(Bound, |e, c| e.weaker(c.exactness));
            let lipschitz = child.iter().fold(0.0f32, |l, c| l.max(c.lipschitz));
            let bounds = child.iter().fold(Aabb::EMPTY, |b, c| b.union(&c.bounds));
            Props {
                range: FULL,
                exactness,
                lipschitz,
                bounds: bounds.grown(k * 0.25),
            }
        }
        Node::Intersection { .. } | Node::Difference { .. } => {
            let (a, b) = (child[0], child[1]);
            let bounds = if matches!(node, Node::Intersection { .. }) {
                a.bounds.intersection(&b.bounds)
            } else {
                a.bounds
            };
            Props {
                range: FULL,
                exactness: at_most_bound(a.exactness.weaker(b.exactness)),
                lipschitz: a.lipschitz.max(b.lipschitz),
                bounds,
            }
        }
        Node::Round { radius, .. } => {
            let c = c0.expect("child");
            Props {
                range: FULL,
                exactness: at_most_bound(c.exactness),
                lipschitz: c.lipschitz,
                // Eroding (a negative radius) keeps the child's box.
                bounds: c.bounds.grown(radius.max(0.0) / c.lipschitz.max(1e-6)),
            }
        }
        Node::Onion { thickness, .. } => {
            let c = c0.expect("child");
            Props {
                range: FULL,
                exactness: at_most_bound(c.exactness),
                lipschitz: c.lipschitz,
                bounds: c.bounds.grown(*thickness / c.lipschitz.max(1e-6)),
            }
        }
        Node::Extrude { shape, height } => {
            let c = c0.expect("child");
            let mut b = c.bounds;
            b.min.z = -height * 0.5;
            b.max.z = height * 0.5;
            Props {
                range: FULL,
                exactness: extruded(c.exactness, shape.is_planar()),
                lipschitz: c.lipschitz.max(1.0),
                bounds: b,
            }
        }
        Node::Revolve { shape, offset } => {
            let c = c0.expect("child");
            // The section's x is the distance from the axis less `offset`.
            let r = (c.bounds.min.x + offset)
                .abs()
                .max((c.bounds.max.x + offset).abs());
            let b = if c.bounds.min.x.is_finite() && c.bounds.max.x.is_finite() {
                Aabb::new(
                    Vec3::new(-r, -r, c.bounds.min.y),
                    Vec3::new(r, r, c.bounds.max.y),
                )
            } else {
                let mut b = Aabb::INFINITE;
                b.min.z = c.bounds.min.y;
                b.max.z = c.bounds.max.y;
                b
            };
            Props {
                range: FULL,
                exactness: extruded(c.exactness, shape.is_planar()),
                lipschitz: c.lipschitz,
                bounds: b,
            }
        }
        Node::Elongate { half, .. } => {
            let c = c0.expect("child");
            Props {
                range: FULL,
                exactness: at_most_bound(c.exactness),
                lipschitz: c.lipschitz,
                bounds: c.bounds.grown_by(*half),
            }
        }
        Node::Translate { offset, .. } => {
            let c = c0.expect("child");
            Props {
                bounds: c.bounds.translated(*offset),
                ..c
            }
        }
        Node::Rotate { rotation, .. } => {
            let c = c0.expect("child");
            Props {
                bounds: c.bounds.rotated(*rotation),
                ..c
            }
        }
        Node::Scale { factor, .. } => {
            let c = c0.expect("child");
            Props {
                bounds: c.bounds.scaled(Vec3::splat(*factor)),
                ..c
            }
        }
        Node::ScaleXyz { factor, .. } => {
            // f(p / s) · min(s): the map p/s stretches by at most 1/min(s).
            let c = c0.expect("child");
            Props {
                range: FULL,
                exactness: at_most_bound(c.exactness),
                lipschitz: c.lipschitz,
                bounds: c.bounds.scaled(*factor),
            }
        }
        Node::Mirror { x, y, z, .. } => {
            let c = c0.expect("child");
            let mut b = c.bounds;
            for (axis, on) in [*x, *y, *z].into_iter().enumerate() {
                if on {
                    let m = b.min[axis].abs().max(b.max[axis].abs());
                    b.min[axis] = -m;
                    b.max[axis] = m;
                }
            }
            Props {
                range: FULL,
                exactness: at_most_bound(c.exactness),
                lipschitz: c.lipschitz,
                bounds: b,
            }
        }
        Node::Repeat {
            period,
            count,
            padding,
            ..
        } => {
            let c = c0.expect("child");
            let mut b = c.bounds;
            for axis in 0..3 {
                let p = period[axis];
                if p > 0.0 {
                    match count {
                        Some(n) => {
                            let ext = p * n[axis] as f32;
                            b.min[axis] -= ext;
                            b.max[axis] += ext;
                        }
                        None => {
                            b.min[axis] = f32::NEG_INFINITY;
                            b.max[axis] = f32::INFINITY;
                        }
                    }
                }
            }
            let whole =
                c.exactness != Field && crate::repeat_reach(&c.bounds, *period, *padding).is_some();
            Props {
                range: FULL,
                exactness: if whole {
                    at_most_bound(c.exactness)
                } else {
                    Field
                },
                // With the far-copy bound (1-Lipschitz) when whole; otherwise
                // the field steps at cell faces.
                lipschitz: if whole {
                    c.lipschitz.max(1.0)
                } else {
                    f32::INFINITY
                },
                bounds: b,
            }
        }
        Node::Twist { rate, .. } => {
            let c = c0.expect("child");
            let rho = deform::twist_radius(&c.bounds);
            let j = twist_jacobian_bound(rate.to_radians(), rho);
            let l = c.lipschitz * j;
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: (l * l + 1.0).sqrt(),
                bounds: Aabb::new(
                    Vec3::new(-rho, c.bounds.min.y, -rho),
                    Vec3::new(rho, c.bounds.max.y, rho),
                ),
            }
        }
        Node::Bend { rate, .. } => {
            let c = c0.expect("child");
            let b = deform::bend_box(&c.bounds);
            let j = bend_jacobian_bound(rate.to_radians(), b.max.x);
            let l = c.lipschitz * j;
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: (l * l + 1.0).sqrt(),
                bounds: b,
            }
        }
        Node::Taper { rate, .. } => {
            let c = c0.expect("child");
            let (b, s_min, _) = deform::taper_box(&c.bounds, *rate);
            let radius = c.bounds.max_radius_xz();
            let s_max = (1.0 + rate * c.bounds.min.y).max(1.0 + rate * c.bounds.max.y);
            let j = taper_jacobian_bound(*rate, radius * s_max, s_min);
            let l = c.lipschitz * j;
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: (l * l + 1.0).sqrt(),
                bounds: b,
            }
        }
        Node::BendLinear {
            p0, p1, v, ease, ..
        } => {
            let c = c0.expect("child");
            let ab = *p1 - *p0;
            let grad_t = ab / ab.length_squared();
            let j = rank_one_jacobian_bound(-*v, grad_t, ease.slope_range());
            // p = q + v·e with q in the child's box.
            let (e0, e1) = ease.value_range();
            let bounds = c
                .bounds
                .translated(*v * e0)
                .union(&c.bounds.translated(*v * e1));
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: scaled(c.lipschitz, j),
                bounds,
            }
        }
        Node::BendRadial {
            r0, r1, dz, ease, ..
        } => {
            let c = c0.expect("child");
            // J = I − dz·e′/(r1 − r0)·ẑ ρ̂ᵀ, ẑ ⟂ ρ̂: singular values 1 and
            // (m ± √(m² + 4))/2 with m = |dz·e′/(r1 − r0)|.
            let m = (dz / (r1 - r0)).abs() * ease.max_slope();
            let j = if m.is_finite() {
                (m + (m * m + 4.0).sqrt()) * 0.5 * (1.0 + 1e-6)
            } else {
                f32::INFINITY
            };
            let (e0, e1) = ease.value_range();
            let mut bounds = c.bounds;
            bounds.min.z += (dz * e0).min(dz * e1);
            bounds.max.z += (dz * e0).max(dz * e1);
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: scaled(c.lipschitz, j),
                bounds,
            }
        }
        Node::WrapAround { radius, .. } => {
            let c = c0.expect("child");
            // The child's y is radius − ρ, so ρ ≤ radius − min y.
            let reach = (radius - c.bounds.min.y).max(0.0);
            let mut bounds = Aabb::new(
                Vec3::new(-reach, -reach, c.bounds.min.z),
                Vec3::new(reach, reach, c.bounds.max.z),
            );
            if !reach.is_finite() {
                bounds.min.x = f32::NEG_INFINITY;
                bounds.min.y = f32::NEG_INFINITY;
                bounds.max.x = f32::INFINITY;
                bounds.max.y = f32::INFINITY;
            }
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: f32::INFINITY,
                bounds,
            }
        }
        Node::TransitionLinear {
            a, b, p0, p1, ease, ..
        } => {
            let (ca, cb) = (child[0], child[1]);
            let gap = blend_gap(a, b, &ca.bounds, &cb.bounds);
            let grad_t = 1.0 / (*p1 - *p0).length();
            blended(ca, cb, *ease, grad_t, gap)
        }
        Node::TransitionRadial {
            a, b, r0, r1, ease, ..
        } => {
            let (ca, cb) = (child[0], child[1]);
            let gap = blend_gap(a, b, &ca.bounds, &cb.bounds);
            blended(ca, cb, *ease, 1.0 / (r1 - r0).abs(), gap)
        }
        Node::Displace {
            amplitude,
            lipschitz,
            ..
        } => {
            let c = child[0];
            Props {
                range: FULL,
                exactness: Field,
                lipschitz: c.lipschitz + lipschitz,
                bounds: if c.exactness == Exact {
                    c.bounds.grown(*amplitude)
                } else {
                    Aabb::INFINITE
                },
            }
        }
        Node::Image(g) => Props {
            exactness: Field,
            lipschitz: crate::image::IMAGE_LIPSCHITZ,
            bounds: g.bounds(),
            range: FULL,
        },
        Node::Grid(g) => Props {
            exactness: g.exactness(),
            lipschitz: g.lipschitz(),
            bounds: g.bounds(),
            range: FULL,
        },
        Node::Blobs(set) => Props {
            range: FULL,
            exactness: Field,
            lipschitz: set.lipschitz(),
            bounds: set.bounds(),
        },
        Node::Var(_) => field(1.0, FULL),
        Node::Const(v) => field(0.0, (*v, *v)),
        Node::Unary(op, _) => {
            let c = child[0];
            let (l, r) = (c.lipschitz, c.range);
            let constant = l == 0.0;
            let (lipschitz, range) = match op {
                UnaryOp::Neg => (l, (-r.1, -r.0)),
                UnaryOp::Abs => {
                    let lo = if r.0 <= 0.0 && r.1 >= 0.0 {
                        0.0
                    } else {
                        r.0.abs().min(r.1.abs())
                    };
                    (l, (lo, magnitude(r)))
                }
                UnaryOp::Sin | UnaryOp::Cos => (l, (-1.0, 1.0)),
                UnaryOp::Atan => (
                    l,
                    (-std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2),
                ),
                UnaryOp::Square => {
                    let m = magnitude(r);
                    (2.0 * m * l, widen((0.0, m * m)))
                }
                UnaryOp::Sqrt => {
                    let lo = r.0.max(0.0);
                    let lip = if r.0 > 0.0 {
                        l / (2.0 * r.0.sqrt())
                    } else {
                        f32::INFINITY
                    };
                    (lip, widen((lo.sqrt(), r.1.max(0.0).sqrt())))
                }
                UnaryOp::Exp => (r.1.exp() * l, widen((r.0.exp(), r.1.exp()))),
                _ => (f32::INFINITY, FULL),
            };
            // A function of a constant is a constant.
            let lipschitz = if constant {
                0.0
            } else if lipschitz.is_nan() {
                f32::INFINITY
            } else {
                lipschitz
            };
            field(lipschitz, range)
        }
        Node::Binary(op, _, _) => {
            let (ca, cb) = (child[0], child[1]);
            let (la, lb, ra, rb) = (ca.lipschitz, cb.lipschitz, ca.range, cb.range);
            let (lipschitz, range) = match op {
                BinaryOp::Add => (la + lb, widen((ra.0 + rb.0, ra.1 + rb.1))),
                BinaryOp::Sub => (la + lb, widen((ra.0 - rb.1, ra.1 - rb.0))),
                BinaryOp::Min => (la.max(lb), (ra.0.min(rb.0), ra.1.min(rb.1))),
                BinaryOp::Max => (la.max(lb), (ra.0.max(rb.0), ra.1.max(rb.1))),
                // |∇(ab)| ≤ |a|·|∇b| + |b|·|∇a| (0 · ∞ counts as 0: a constant factor).
                BinaryOp::Mul => {
                    let term = |m: f32, l: f32| if l == 0.0 { 0.0 } else { m * l };
                    (
                        term(magnitude(ra), lb) + term(magnitude(rb), la),
                        range_mul(ra, rb),
                    )
                }
                BinaryOp::Div if lb == 0.0 && rb.0 == rb.1 && rb.0 != 0.0 => {
                    let k = rb.0;
                    let q = (ra.0 / k, ra.1 / k);
                    (la / k.abs(), widen((q.0.min(q.1), q.0.max(q.1))))
                }
                _ => (
                    if la == 0.0 && lb == 0.0 {
                        0.0
                    } else {
                        f32::INFINITY
                    },
                    FULL,
                ),
            };
            let lipschitz = if lipschitz.is_nan() {
                f32::INFINITY
            } else {
                lipschitz
            };
            let range = if range.0.is_nan() || range.1.is_nan() {
                FULL
            } else {
                range
            };
            field(lipschitz, range)
        }
        Node::Color { .. } => c0.expect("child"),
        _ => unreachable!("primitives handled above"),
    };
    // Any field with the right sign whose Lipschitz bound is at most 1 is a distance bound.
    if p.exactness == Field && p.lipschitz <= 1.0 && !matches!(node, Node::Repeat { .. }) {
        Props {
            exactness: Bound,
            ..p
        }
    } else {
        p
    }
}

/// What extruding or revolving a cross-section gives: exact for an exact
/// 2D shape; for a 3D shape's cross-section, whose value at z = 0 is at most
/// the distance within the plane, a bound (the formulas grow with it).
fn extruded(child: Exactness, planar: bool) -> Exactness {
    match child {
        Exactness::Exact if planar => Exactness::Exact,
        Exactness::Field => Exactness::Field,
        _ => Exactness::Bound,
    }
}

/// `l·j`, infinite when either is (0 · ∞ included: no bound is known).
fn scaled(l: f32, j: f32) -> f32 {
    if l.is_finite() && j.is_finite() {
        l * j
    } else {
        f32::INFINITY
    }
}

/// A transition's summary: a field with [`blend_lipschitz`]'s bound, inside
/// the union of the children's boxes when `e` stays in `[0, 1]` (a convex
/// combination is negative only where one of them is).
fn blended(ca: Props, cb: Props, ease: crate::Ease, grad_t: f32, gap: f32) -> Props {
    let (e0, e1) = ease.value_range();
    let lipschitz = blend_lipschitz(ease, grad_t, ca.lipschitz, cb.lipschitz, gap);
    Props {
        range: FULL,
        exactness: Exactness::Field,
        lipschitz: if lipschitz.is_nan() {
            f32::INFINITY
        } else {
            lipschitz
        },
        bounds: if e0 >= 0.0 && e1 <= 1.0 {
            ca.bounds.union(&cb.bounds)
        } else {
            Aabb::INFINITE
        },
    }
}

fn field(lipschitz: f32, range: (f32, f32)) -> Props {
    Props {
        exactness: Exactness::Field,
        lipschitz,
        bounds: Aabb::INFINITE,
        range,
    }
}

impl Shape {
    /// Folds the graph bottom-up, visiting each distinct node once, iteratively
    /// (no recursion, so very deep expression chains are fine).
    pub fn fold<T: Clone>(&self, mut visit: impl FnMut(&Shape, &[T]) -> T) -> T {
        let mut done: HashMap<usize, T> = HashMap::new();
        let mut stack: Vec<(&Shape, bool)> = vec![(self, false)];
        let mut args: Vec<T> = Vec::new();
        while let Some((s, expanded)) = stack.pop() {
            if done.contains_key(&s.id()) {
                continue;
            }
            let children = s.children();
            if expanded {
                args.clear();
                args.extend(children.iter().map(|c| done[&c.id()].clone()));
                let v = visit(s, &args);
                done.insert(s.id(), v);
            } else {
                stack.push((s, true));
                for c in children.into_iter().rev() {
                    if !done.contains_key(&c.id()) {
                        stack.push((c, false));
                    }
                }
            }
        }
        done.remove(&self.id()).expect("root visited")
    }

    pub(crate) fn props(&self) -> Props {
        self.fold(compute)
    }

    /// Whether the field is an exact SDF, a distance bound or a general field.
    #[must_use]
    pub fn exactness(&self) -> Exactness {
        self.props().exactness
    }

    /// A global Lipschitz bound `λ` (`|f(a) − f(b)| ≤ λ|a − b|`); infinite when unknown.
    #[must_use]
    pub fn lipschitz(&self) -> f32 {
        self.props().lipschitz
    }

    /// A box that holds the surface and the inside (possibly infinite).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.props().bounds
    }
}
