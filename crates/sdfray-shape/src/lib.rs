//! The shape graph of sdfray: primitives, operators, transforms, deformations,
//! soft objects and general expressions, as an immutable DAG of [`Node`]s behind
//! cheap-to-clone [`Shape`] handles.
//!
//! Every node reports its [`Exactness`] (exact SDF, distance bound, or general
//! field), a global Lipschitz bound and a bounding box. Conventions (see the
//! README): `f < 0` inside; sizes are full extents; angles are degrees; primitives
//! are centred on the origin; cylinders, cones and prisms stand along y.
//!
//! This crate builds and describes shapes; it does not evaluate them. The
//! `sdfray-tape` crate compiles a shape to a flat program and `sdfray-eval` runs it.
//! Shapes are acyclic by construction (a node can only refer to nodes that exist
//! when it is made); text loaders reject forward references.

mod aabb;
mod blobs;
pub mod ease;
mod error;
pub mod expr;
pub mod files;
mod grid;
pub mod image;
mod ops;
pub mod shapes2d;
pub mod text;
pub mod vm;
pub mod watch;
pub mod wire;

pub use aabb::Aabb;
pub use blobs::{BlobSet, BvhNode, Falloff, Skeleton};
pub use ease::Ease;
pub use error::{excerpt, Location, Result, ShapeError, EXCERPT_CHARS};
pub use grid::GridField;
pub use ops::{BinaryOp, UnaryOp};

use error::{check_finite, check_non_negative, check_positive};
use glam::{Quat, Vec2, Vec3};
use std::sync::Arc;

/// The one list of which fields of a node are its children, for shared and
/// mutable access alike (`$iter` is `iter` or `iter_mut`).
macro_rules! children_of {
    ($node:expr, $iter:ident) => {
        match $node {
            Node::Union { children, .. } => children.$iter().collect(),
            Node::Intersection { a, b, .. }
            | Node::Difference { a, b, .. }
            | Node::TransitionLinear { a, b, .. }
            | Node::TransitionRadial { a, b, .. }
            | Node::Binary(_, a, b) => vec![a, b],
            Node::Displace { shape, by, .. } => vec![shape, by],
            Node::Round { shape, .. }
            | Node::Onion { shape, .. }
            | Node::Elongate { shape, .. }
            | Node::Extrude { shape, .. }
            | Node::Revolve { shape, .. }
            | Node::Translate { shape, .. }
            | Node::Rotate { shape, .. }
            | Node::Scale { shape, .. }
            | Node::ScaleXyz { shape, .. }
            | Node::Mirror { shape, .. }
            | Node::Repeat { shape, .. }
            | Node::Twist { shape, .. }
            | Node::Bend { shape, .. }
            | Node::Taper { shape, .. }
            | Node::BendLinear { shape, .. }
            | Node::BendRadial { shape, .. }
            | Node::WrapAround { shape, .. }
            | Node::Color { shape, .. }
            | Node::Unary(_, shape) => vec![shape],
            _ => vec![],
        }
    };
}

/// Most cells around its own that a point of a repeat evaluates.
pub const MAX_REPEAT_PADDING: u32 = 3;

/// How far a repeated child reaches from its cell's centre on each axis
/// (the larger of `|min|` and `|max|` of its box), when that is less than
/// `padding + ½` periods on every repeated axis; `None` otherwise. Then
/// every copy that a point could be inside is among those it evaluates,
/// and the copies it does not evaluate are at least a known distance away
/// (the far-copy bound the compiler adds): the repeat of a distance bound
/// is a distance bound. Otherwise the field steps at cell faces and has no
/// Lipschitz bound.
#[must_use]
pub fn repeat_reach(child: &Aabb, period: Vec3, padding: u32) -> Option<Vec3> {
    let reach = child.min.abs().max(child.max.abs());
    (0..3)
        .all(|a| period[a] <= 0.0 || reach[a] < (padding as f32 + 0.5) * period[a])
        .then_some(reach)
}

/// Most points of a [`Shape::polygon`].
pub const MAX_POLYGON_POINTS: usize = 65_536;

/// Most copies [`Shape::circular_array`] makes.
pub const MAX_ARRAY_COPIES: u32 = 4096;

/// Largest number of distinct nodes a graph may have.
pub const MAX_NODES: usize = 4_000_000;

/// How faithfully a node's value measures distance to its surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Exactness {
    /// The Euclidean signed distance.
    Exact,
    /// A lower bound of the distance, `|f| ≤ distance`, with the right sign.
    Bound,
    /// A field with the right sign and zero set; its value is no distance bound
    /// (divide by the Lipschitz bound to get one).
    Field,
}

impl Exactness {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Exactness::Exact => "exact",
            Exactness::Bound => "bound",
            Exactness::Field => "field",
        }
    }
    /// The weaker of two.
    #[must_use]
    pub fn weaker(self, other: Exactness) -> Exactness {
        self.max(other)
    }
}

/// Coordinate axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
}

/// A node of the shape graph. Construct through [`Shape`]'s functions, which
/// validate parameters; the fields are public for compilers and serializers.
#[derive(Debug, Clone)]
pub enum Node {
    // ---- primitives (exact unless noted) ----
    Sphere {
        radius: f32,
    },
    /// `size` is the full extent.
    Box {
        size: Vec3,
    },
    RoundBox {
        size: Vec3,
        radius: f32,
    },
    /// Ring in the xz plane around the y axis.
    Torus {
        major: f32,
        minor: f32,
    },
    /// Torus arc of `angle` degrees (full opening), centred on +z, in the xz plane.
    CappedTorus {
        major: f32,
        minor: f32,
        angle: f32,
    },
    Capsule {
        a: Vec3,
        b: Vec3,
        radius: f32,
    },
    /// Along y, `height` full.
    Cylinder {
        radius: f32,
        height: f32,
    },
    /// Along y: radius `bottom` at y = −height/2, `top` at +height/2.
    Cone {
        height: f32,
        bottom: f32,
        top: f32,
    },
    /// `n·p − offset`, `n` unit.
    Plane {
        normal: Vec3,
        offset: f32,
    },
    /// A bound, not exact.
    Ellipsoid {
        radii: Vec3,
    },
    /// `size`: distance from the centre to a vertex.
    Octahedron {
        size: f32,
    },
    /// Hexagon in xz of inradius `radius`, along y with full `height`.
    HexPrism {
        radius: f32,
        height: f32,
    },
    /// Equilateral triangle in xz (inradius `radius`), along y with full `height`.
    TriPrism {
        radius: f32,
        height: f32,
    },
    /// A cylinder along z without ends: `length(p.xy) − radius` (also the
    /// 2D circle).
    InfiniteCylinder {
        radius: f32,
    },
    /// A rectangle of full `size` in the xy plane, endless along z (a 2D
    /// shape: its field does not depend on z).
    Rectangle {
        size: Vec2,
    },
    /// A closed polygon in the xy plane (vertices in order, either way
    /// round), endless along z (a 2D shape).
    Polygon {
        points: Vec<Vec2>,
    },
    /// Closed loops in the xy plane (each vertices in order, either way
    /// round), endless along z (a 2D shape): inside where the loops' edges
    /// wind an odd number of times, as a polygon with holes. Text is one.
    Outline {
        loops: Vec<Vec<Vec2>>,
    },
    /// Quilez's rounded X in the xy plane (a 2D shape): the two diagonals
    /// of the square of side `width` about the origin, thickened by
    /// `radius`.
    RoundedX {
        width: f32,
        radius: f32,
    },
    /// Quilez's vesica in the xy plane (a 2D shape): the lens where the
    /// circles of `radius` about `(±distance, 0)` overlap.
    Vesica {
        radius: f32,
        distance: f32,
    },

    /// fogleman/sdf's rounded rectangle (Quilez's `sdRoundedBox`) in the
    /// xy plane (a 2D shape): full `size`, the corners rounded by `radii`
    /// clockwise from the top right.
    RoundedRectangle {
        size: Vec2,
        radii: [f32; 4],
    },
    /// Quilez's pie in the xy plane (a 2D shape): the sector of the disc
    /// of `radius` opening `angle` degrees in all about +y.
    Pie {
        radius: f32,
        angle: f32,
    },
    /// Quilez's arc in the xy plane (a 2D shape): within `thickness/2` of
    /// the arc of `radius` spanning `angle` degrees in all about +y.
    Arc {
        radius: f32,
        thickness: f32,
        angle: f32,
    },
    /// Quilez's moon in the xy plane (a 2D shape): the disc of `radius`
    /// less the disc of `cut` about `(distance, 0)`.
    Moon {
        radius: f32,
        cut: f32,
        distance: f32,
    },
    /// Quilez's heart in the xy plane (a 2D shape), `height` tall, centred
    /// on its box.
    Heart {
        height: f32,
    },
    /// Quilez's egg in the xy plane (a 2D shape): radius `bottom` below,
    /// `top` at the top.
    Egg {
        bottom: f32,
        top: f32,
    },
    /// Quilez's horseshoe in the xy plane (a 2D shape): a band about the
    /// arc of `radius` open by `angle` degrees in all about +y, with
    /// straight legs `length` long going on from its ends.
    Horseshoe {
        radius: f32,
        angle: f32,
        length: f32,
        thickness: f32,
    },
    /// Quilez's rounded cross in the xy plane (a 2D shape): tips at
    /// `(±width/2, 0)` and `(0, ±height/2)` joined by circular arcs bowed
    /// towards the centre.
    RoundedCross {
        width: f32,
        height: f32,
    },
    /// Quilez's quadratic Bézier segment from `a` to `c` pulled towards
    /// `b`, stroked `thickness` wide, in the xy plane (a 2D shape).
    QuadraticBezier {
        a: Vec2,
        b: Vec2,
        c: Vec2,
        thickness: f32,
    },
    /// An ellipse of semi-axes `radii` about the origin in the xy plane
    /// (a 2D shape).
    Ellipse {
        radii: Vec2,
    },
    /// The region on the inside of the parabola `y = k·x²` (above it for
    /// `k > 0`) in the xy plane (a 2D shape).
    Parabola {
        k: f32,
    },
    /// The region between the chord `y = 0`, `|x| ≤ width/2`, and the
    /// parabolic arc over it through `(0, height)`, in the xy plane (a 2D
    /// shape).
    ParabolaSegment {
        width: f32,
        height: f32,
    },
    /// The cubic Bézier segment from `a` to `d` with control points `b`
    /// and `c`, stroked `thickness` wide, in the xy plane (a 2D shape).
    CubicBezier {
        a: Vec2,
        b: Vec2,
        c: Vec2,
        d: Vec2,
        thickness: f32,
    },

    // ---- operators ----
    /// n-ary union; `k > 0` is a smooth (polynomial) union of radius k.
    Union {
        children: Vec<Shape>,
        k: f32,
    },
    Intersection {
        a: Shape,
        b: Shape,
        k: f32,
    },
    Difference {
        a: Shape,
        b: Shape,
        k: f32,
    },
    Round {
        shape: Shape,
        radius: f32,
    },
    Onion {
        shape: Shape,
        thickness: f32,
    },
    /// The cross-section of `shape` at z = 0, extruded to full `height`
    /// along z.
    Extrude {
        shape: Shape,
        height: f32,
    },
    /// The cross-section of `shape` at z = 0 turned about the z axis: its x
    /// is the distance from the axis less `offset`, its y is z.
    Revolve {
        shape: Shape,
        offset: f32,
    },
    Elongate {
        shape: Shape,
        half: Vec3,
    },

    // ---- transforms ----
    Translate {
        shape: Shape,
        offset: Vec3,
    },
    Rotate {
        shape: Shape,
        rotation: Quat,
    },
    Scale {
        shape: Shape,
        factor: f32,
    },
    /// Non-uniform scale (a bound).
    ScaleXyz {
        shape: Shape,
        factor: Vec3,
    },
    /// Mirror across the planes of the selected axes (`f(|x|, y, z)` for x).
    Mirror {
        shape: Shape,
        x: bool,
        y: bool,
        z: bool,
    },
    /// Repetition with `period` on each axis (0 = not repeated); `count` limits the
    /// copies to `−count..=count` on each repeated axis when set. Each point
    /// evaluates the copies of its own cell and of `padding` cells around it
    /// (see [`repeat_reach`] for when that is a bound).
    Repeat {
        shape: Shape,
        period: Vec3,
        count: Option<[u32; 3]>,
        padding: u32,
    },

    // ---- deformations (fields with a global bound) ----
    /// Rotation about y by `rate` degrees per unit of y.
    Twist {
        shape: Shape,
        rate: f32,
    },
    /// Bend of the xy plane: rotation about z by `rate` degrees per unit of x.
    Bend {
        shape: Shape,
        rate: f32,
    },
    /// Cross-section in xz scaled by `1 + rate·y`.
    Taper {
        shape: Shape,
        rate: f32,
    },
    /// fogleman/sdf's `bend_linear`: the shape evaluated at `p − v·e(t)`,
    /// `t` the position of `p` along `p0 → p1` clamped to `[0, 1]`.
    BendLinear {
        shape: Shape,
        p0: Vec3,
        p1: Vec3,
        v: Vec3,
        ease: Ease,
    },
    /// fogleman/sdf's `bend_radial`: the shape evaluated at
    /// `(x, y, z − dz·e(t))`, `t = clamp((ρ − r0)/(r1 − r0), 0, 1)`, `ρ` the
    /// distance from the z axis.
    BendRadial {
        shape: Shape,
        r0: f32,
        r1: f32,
        dz: f32,
        ease: Ease,
    },
    /// fogleman/sdf's `wrap_around`: the band `x0 ≤ x ≤ x1` of the shape
    /// wrapped around the z axis at `radius` (its −y side outward).
    WrapAround {
        shape: Shape,
        x0: f32,
        x1: f32,
        radius: f32,
        ease: Ease,
    },
    /// `(1 − e(t))·a + e(t)·b`, `t` the position along `p0 → p1` clamped to
    /// `[0, 1]` (fogleman/sdf's `transition_linear`).
    TransitionLinear {
        a: Shape,
        b: Shape,
        p0: Vec3,
        p1: Vec3,
        ease: Ease,
    },
    /// `(1 − e(t))·a + e(t)·b`, `t = clamp((ρ − r0)/(r1 − r0), 0, 1)`
    /// (fogleman/sdf's `transition_radial`).
    TransitionRadial {
        a: Shape,
        b: Shape,
        r0: f32,
        r1: f32,
        ease: Ease,
    },
    /// `f + clamp(g, −amplitude, amplitude)` with `g` any shape/expression whose
    /// Lipschitz bound is `lipschitz` (declared by the caller, or `g`'s own).
    Displace {
        shape: Shape,
        by: Shape,
        amplitude: f32,
        lipschitz: f32,
    },

    // ---- soft objects ----
    Blobs(Arc<BlobSet>),

    // ---- sampled fields ----
    /// A distance grid (see [`GridField`]).
    Grid(Arc<dyn GridField>),
    /// An image mask's signed-distance grid in the xy plane (2D: endless
    /// along z; see [`image`]).
    Image(Arc<image::ImageField>),

    // ---- general expressions ----
    Var(Axis),
    Const(f32),
    Unary(UnaryOp, Shape),
    Binary(BinaryOp, Shape, Shape),

    // ---- material ----
    /// A diffuse colour (linear RGB in [0, 1]) for everything under it.
    Color {
        shape: Shape,
        rgb: Vec3,
    },
}

/// A handle to an immutable node; clones share the node.
#[derive(Debug, Clone)]
pub struct Shape(Arc<Node>);

/// Shapes are equal when they are the same node (identity, not structure).
impl PartialEq for Shape {
    fn eq(&self, other: &Shape) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// `v` scaled to unit length, or `None` for the zero vector and vectors with
/// a non-finite component. Unlike [`Vec3::try_normalize`] (whose result it
/// gives whenever that has one) it handles every finite vector: when the
/// squared length overflows or underflows, the length is taken after
/// dividing by the largest component, so `(1e38, 0, 0)` is fine.
#[must_use]
pub fn unit_vector(v: Vec3) -> Option<Vec3> {
    v.try_normalize().or_else(|| {
        let largest = v.abs().max_element();
        if !(largest.is_finite() && largest > 0.0) {
            return None;
        }
        (v / largest).try_normalize()
    })
}

fn v3(node: &'static str, param: &'static str, v: Vec3) -> Result<()> {
    check_finite(node, param, v.x)?;
    check_finite(node, param, v.y)?;
    check_finite(node, param, v.z)
}

fn v3_positive(node: &'static str, param: &'static str, v: Vec3) -> Result<()> {
    check_positive(node, param, v.x)?;
    check_positive(node, param, v.y)?;
    check_positive(node, param, v.z)
}

impl Shape {
    /// Wraps a node without validation (for compilers and tests; prefer the constructors).
    #[must_use]
    pub fn from_node(node: Node) -> Shape {
        Shape(Arc::new(node))
    }

    #[must_use]
    pub fn node(&self) -> &Node {
        &self.0
    }

    /// Identity of the shared node (for deduplication).
    #[must_use]
    pub fn id(&self) -> usize {
        Arc::as_ptr(&self.0) as usize
    }

    // ---- primitives ----
    pub fn sphere(radius: f32) -> Result<Shape> {
        check_positive("sphere", "radius", radius)?;
        Ok(Self::from_node(Node::Sphere { radius }))
    }
    pub fn cube(size: Vec3) -> Result<Shape> {
        v3_positive("box", "size", size)?;
        Ok(Self::from_node(Node::Box { size }))
    }
    pub fn round_box(size: Vec3, radius: f32) -> Result<Shape> {
        v3_positive("round_box", "size", size)?;
        check_non_negative("round_box", "radius", radius)?;
        if 2.0 * radius > size.min_element() {
            return Err(ShapeError::InvalidParameter {
                node: "round_box",
                param: "radius",
                value: radius as f64,
                reason: "must be at most half the smallest size",
            });
        }
        Ok(Self::from_node(Node::RoundBox { size, radius }))
    }
    pub fn torus(major: f32, minor: f32) -> Result<Shape> {
        check_positive("torus", "major", major)?;
        check_positive("torus", "minor", minor)?;
        Ok(Self::from_node(Node::Torus { major, minor }))
    }
    pub fn capped_torus(major: f32, minor: f32, angle: f32) -> Result<Shape> {
        check_positive("capped_torus", "major", major)?;
        check_positive("capped_torus", "minor", minor)?;
        if !(angle > 0.0 && angle <= 360.0) {
            return Err(ShapeError::InvalidParameter {
                node: "capped_torus",
                param: "angle",
                value: angle as f64,
                reason: "must be in (0, 360] degrees",
            });
        }
        Ok(Self::from_node(Node::CappedTorus {
            major,
            minor,
            angle,
        }))
    }
    pub fn capsule(a: Vec3, b: Vec3, radius: f32) -> Result<Shape> {
        v3("capsule", "a", a)?;
        v3("capsule", "b", b)?;
        check_positive("capsule", "radius", radius)?;
        Ok(Self::from_node(Node::Capsule { a, b, radius }))
    }
    pub fn cylinder(radius: f32, height: f32) -> Result<Shape> {
        check_positive("cylinder", "radius", radius)?;
        check_positive("cylinder", "height", height)?;
        Ok(Self::from_node(Node::Cylinder { radius, height }))
    }
    pub fn cone(height: f32, bottom: f32, top: f32) -> Result<Shape> {
        check_positive("cone", "height", height)?;
        check_non_negative("cone", "bottom", bottom)?;
        check_non_negative("cone", "top", top)?;
        if bottom == 0.0 && top == 0.0 {
            return Err(ShapeError::InvalidStructure {
                node: "cone",
                reason: "bottom and top radius cannot both be zero".into(),
            });
        }
        Ok(Self::from_node(Node::Cone {
            height,
            bottom,
            top,
        }))
    }
    pub fn plane(normal: Vec3, offset: f32) -> Result<Shape> {
        v3("plane", "normal", normal)?;
        check_finite("plane", "offset", offset)?;
        let normal = unit_vector(normal).ok_or(ShapeError::InvalidParameter {
            node: "plane",
            param: "normal",
            value: 0.0,
            reason: "must not be the zero vector",
        })?;
        Ok(Self::from_node(Node::Plane { normal, offset }))
    }
    pub fn ellipsoid(radii: Vec3) -> Result<Shape> {
        v3_positive("ellipsoid", "radii", radii)?;
        Ok(Self::from_node(Node::Ellipsoid { radii }))
    }
    pub fn octahedron(size: f32) -> Result<Shape> {
        check_positive("octahedron", "size", size)?;
        Ok(Self::from_node(Node::Octahedron { size }))
    }
    pub fn hex_prism(radius: f32, height: f32) -> Result<Shape> {
        check_positive("hex_prism", "radius", radius)?;
        check_positive("hex_prism", "height", height)?;
        Ok(Self::from_node(Node::HexPrism { radius, height }))
    }
    /// An endless cylinder of `radius` along z (fogleman/sdf's `cylinder`;
    /// [`Shape::cylinder`] is capped, along y). Exact.
    pub fn infinite_cylinder(radius: f32) -> Result<Shape> {
        check_positive("infinite_cylinder", "radius", radius)?;
        Ok(Self::from_node(Node::InfiniteCylinder { radius }))
    }
    /// A rectangle of full `size` in the xy plane (a 2D shape, endless
    /// along z). Exact.
    pub fn rectangle(size: Vec2) -> Result<Shape> {
        check_positive("rectangle", "size", size.x)?;
        check_positive("rectangle", "size", size.y)?;
        Ok(Self::from_node(Node::Rectangle { size }))
    }
    /// A closed polygon through `points` in the xy plane (a 2D shape,
    /// endless along z; at least 3 and at most [`MAX_POLYGON_POINTS`]
    /// points, in order either way round, edges may cross: inside is where
    /// the edges wind an odd number of times). Exact.
    pub fn polygon(points: Vec<Vec2>) -> Result<Shape> {
        if !(3..=MAX_POLYGON_POINTS).contains(&points.len()) {
            return Err(ShapeError::InvalidStructure {
                node: "polygon",
                reason: format!(
                    "needs 3 to {MAX_POLYGON_POINTS} points, not {}",
                    points.len()
                ),
            });
        }
        for p in &points {
            check_finite("polygon", "points", p.x)?;
            check_finite("polygon", "points", p.y)?;
        }
        let area: f32 = (0..points.len())
            .map(|i| points[i].perp_dot(points[(i + 1) % points.len()]))
            .sum();
        if area == 0.0 {
            return Err(ShapeError::InvalidStructure {
                node: "polygon",
                reason: "its points enclose no area".into(),
            });
        }
        Ok(Self::from_node(Node::Polygon { points }))
    }
    /// Closed loops in the xy plane (a 2D shape, endless along z): a
    /// polygon with holes or several parts, inside where the edges wind an
    /// odd number of times (the even-odd rule). Each loop has at least 3
    /// points and encloses some area; at most [`MAX_POLYGON_POINTS`] points
    /// in all. Exact: the distance to the nearest edge, signed.
    pub fn outline(loops: Vec<Vec<Vec2>>) -> Result<Shape> {
        if loops.is_empty() {
            return Err(ShapeError::InvalidStructure {
                node: "outline",
                reason: "needs at least one loop".into(),
            });
        }
        let total: usize = loops.iter().map(Vec::len).sum();
        if total > MAX_POLYGON_POINTS {
            return Err(ShapeError::TooLarge {
                what: "outline",
                count: total,
                limit: MAX_POLYGON_POINTS,
            });
        }
        for (i, points) in loops.iter().enumerate() {
            if points.len() < 3 {
                return Err(ShapeError::InvalidStructure {
                    node: "outline",
                    reason: format!("loop {i} has {} points, fewer than 3", points.len()),
                });
            }
            for p in points {
                check_finite("outline", "loops", p.x)?;
                check_finite("outline", "loops", p.y)?;
            }
            if text::loop_area(points) == 0.0 {
                return Err(ShapeError::InvalidStructure {
                    node: "outline",
                    reason: format!("loop {i} encloses no area"),
                });
            }
        }
        Ok(Self::from_node(Node::Outline { loops }))
    }
    /// Quilez's rounded X: the diagonals of the square of side `width`
    /// about the origin (fogleman/sdf's `rounded_x(w, r)`), thickened by
    /// `radius` (a 2D shape). The value is the distance to the diagonals
    /// less `radius`: exact outside, a bound inside (where the arms cross,
    /// the nearest edge is farther than `radius` from the centre).
    pub fn rounded_x(width: f32, radius: f32) -> Result<Shape> {
        check_positive("rounded_x", "width", width)?;
        check_non_negative("rounded_x", "radius", radius)?;
        Ok(Self::from_node(Node::RoundedX { width, radius }))
    }
    /// Quilez's vesica: the lens where the circles of `radius` about
    /// `(±distance, 0)` overlap (fogleman/sdf's `vesica(r, d)`; a 2D shape,
    /// `0 ≤ distance < radius`). Exact: the distance to the nearer tip in
    /// the tips' cones, to the far circle elsewhere.
    pub fn vesica(radius: f32, distance: f32) -> Result<Shape> {
        check_positive("vesica", "radius", radius)?;
        check_non_negative("vesica", "distance", distance)?;
        if distance >= radius {
            return Err(ShapeError::InvalidParameter {
                node: "vesica",
                param: "distance",
                value: f64::from(distance),
                reason: "must be less than the radius (the circles must overlap)",
            });
        }
        Ok(Self::from_node(Node::Vesica { radius, distance }))
    }
    /// fogleman/sdf's 2D `line(normal, point)`: the half-plane on the side
    /// `normal` points to from the line through `point` (inside where
    /// `(p − point)·normal > 0`, note: the other way round from
    /// [`Shape::plane`]). Exact; a plane whose normal lies in the xy plane.
    pub fn line(normal: Vec2, point: Vec2) -> Result<Shape> {
        check_finite("line", "normal", normal.x)?;
        check_finite("line", "normal", normal.y)?;
        check_finite("line", "point", point.x)?;
        check_finite("line", "point", point.y)?;
        let n = normal.try_normalize().ok_or(ShapeError::InvalidParameter {
            node: "line",
            param: "normal",
            value: 0.0,
            reason: "must not be the zero vector",
        })?;
        Shape::plane(-n.extend(0.0), -n.dot(point))
    }
    /// The cross-section at z = 0 extruded to full `height` along z
    /// (fogleman/sdf's `extrude`). Exact for an exact 2D shape
    /// ([`Shape::is_planar`]); a bound for the cross-section of a 3D one.
    pub fn extrude(&self, height: f32) -> Result<Shape> {
        check_positive("extrude", "height", height)?;
        Ok(Self::from_node(Node::Extrude {
            shape: self.clone(),
            height,
        }))
    }
    /// The cross-section at z = 0 turned about the z axis, `offset` from
    /// it (fogleman/sdf's `revolve`). Exact for an exact 2D shape; a bound
    /// for the cross-section of a 3D one.
    pub fn revolve(&self, offset: f32) -> Result<Shape> {
        check_finite("revolve", "offset", offset)?;
        Ok(Self::from_node(Node::Revolve {
            shape: self.clone(),
            offset,
        }))
    }
    /// Whether the field does not depend on z (a 2D shape): 2D primitives,
    /// planes whose normal lies in the xy plane (lines, slabs across x and
    /// y), and unions, intersections, differences, offsets, shells, colours,
    /// translations, rotations about z, elongations in x and y and uniform
    /// scales of them.
    #[must_use]
    pub fn is_planar(&self) -> bool {
        self.fold(|s, kids: &[bool]| {
            let all = !kids.is_empty() && kids.iter().all(|&k| k);
            match s.node() {
                Node::Rectangle { .. }
                | Node::Polygon { .. }
                | Node::Outline { .. }
                | Node::RoundedX { .. }
                | Node::Vesica { .. }
                | Node::RoundedRectangle { .. }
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
                | Node::CubicBezier { .. }
                | Node::Image(_)
                | Node::InfiniteCylinder { .. } => true,
                Node::Union { .. }
                | Node::Intersection { .. }
                | Node::Difference { .. }
                | Node::Round { .. }
                | Node::Onion { .. }
                | Node::Translate { .. }
                | Node::Scale { .. }
                | Node::Color { .. } => all,
                Node::Rotate { rotation, .. } => {
                    all && (*rotation * Vec3::Z).abs_diff_eq(Vec3::Z, 1e-6)
                }
                // Lines and slabs across x and y.
                Node::Plane { normal, .. } => normal.z == 0.0,
                Node::Elongate { half, .. } => all && half.z == 0.0,
                _ => false,
            }
        })
    }
    pub fn tri_prism(radius: f32, height: f32) -> Result<Shape> {
        check_positive("tri_prism", "radius", radius)?;
        check_positive("tri_prism", "height", height)?;
        Ok(Self::from_node(Node::TriPrism { radius, height }))
    }

    // ---- operators ----
    /// n-ary union, smooth when `k > 0`.
    pub fn union_all(children: Vec<Shape>, k: f32) -> Result<Shape> {
        check_non_negative("union", "k", k)?;
        if children.is_empty() {
            return Err(ShapeError::InvalidStructure {
                node: "union",
                reason: "needs at least one child".into(),
            });
        }
        if children.len() == 1 {
            return Ok(children.into_iter().next().expect("one child"));
        }
        Ok(Self::from_node(Node::Union { children, k }))
    }
    pub fn union(&self, other: &Shape) -> Shape {
        Self::from_node(Node::Union {
            children: vec![self.clone(), other.clone()],
            k: 0.0,
        })
    }
    pub fn smooth_union(&self, other: &Shape, k: f32) -> Result<Shape> {
        Self::union_all(vec![self.clone(), other.clone()], k)
    }
    pub fn intersection(&self, other: &Shape, k: f32) -> Result<Shape> {
        check_non_negative("intersection", "k", k)?;
        Ok(Self::from_node(Node::Intersection {
            a: self.clone(),
            b: other.clone(),
            k,
        }))
    }
    pub fn difference(&self, other: &Shape, k: f32) -> Result<Shape> {
        check_non_negative("difference", "k", k)?;
        Ok(Self::from_node(Node::Difference {
            a: self.clone(),
            b: other.clone(),
            k,
        }))
    }
    pub fn round(&self, radius: f32) -> Result<Shape> {
        check_non_negative("round", "radius", radius)?;
        Ok(Self::from_node(Node::Round {
            shape: self.clone(),
            radius,
        }))
    }
    /// The shape grown by `radius`: `f − radius` (the same node as
    /// [`Shape::round`]). A bound.
    pub fn dilate(&self, radius: f32) -> Result<Shape> {
        check_non_negative("dilate", "radius", radius)?;
        self.round(radius)
    }
    /// The shape shrunk by `radius`: `f + radius`. A bound: for a distance
    /// bound `f`, the distance to the level set `f = −radius` is at least
    /// `f + radius` (the field changes by at most 1 per unit).
    pub fn erode(&self, radius: f32) -> Result<Shape> {
        check_non_negative("erode", "radius", radius)?;
        Ok(Self::from_node(Node::Round {
            shape: self.clone(),
            radius: -radius,
        }))
    }
    pub fn onion(&self, thickness: f32) -> Result<Shape> {
        check_positive("onion", "thickness", thickness)?;
        Ok(Self::from_node(Node::Onion {
            shape: self.clone(),
            thickness,
        }))
    }
    /// Stretches the shape by `amount` (full extents added on each axis).
    pub fn elongate(&self, amount: Vec3) -> Result<Shape> {
        v3("elongate", "amount", amount)?;
        if amount.min_element() < 0.0 {
            return Err(ShapeError::InvalidParameter {
                node: "elongate",
                param: "amount",
                value: amount.min_element() as f64,
                reason: "must be zero or greater",
            });
        }
        Ok(Self::from_node(Node::Elongate {
            shape: self.clone(),
            half: amount * 0.5,
        }))
    }

    // ---- transforms ----
    pub fn translate(&self, offset: Vec3) -> Result<Shape> {
        v3("translate", "offset", offset)?;
        Ok(Self::from_node(Node::Translate {
            shape: self.clone(),
            offset,
        }))
    }
    /// Rotation by `degrees` about `axis`.
    pub fn rotate(&self, axis: Vec3, degrees: f32) -> Result<Shape> {
        v3("rotate", "axis", axis)?;
        check_finite("rotate", "degrees", degrees)?;
        let axis = unit_vector(axis).ok_or(ShapeError::InvalidParameter {
            node: "rotate",
            param: "axis",
            value: 0.0,
            reason: "must not be the zero vector",
        })?;
        Ok(Self::from_node(Node::Rotate {
            shape: self.clone(),
            rotation: Quat::from_axis_angle(axis, degrees.to_radians()),
        }))
    }
    /// The shape turned so that its +z axis points along `axis`
    /// (fogleman/sdf's `orient`): a rotation, so exactness is kept.
    pub fn orient(&self, axis: Vec3) -> Result<Shape> {
        v3("orient", "axis", axis)?;
        let axis = unit_vector(axis).ok_or(ShapeError::InvalidParameter {
            node: "orient",
            param: "axis",
            value: 0.0,
            reason: "must not be the zero vector",
        })?;
        Ok(Self::from_node(Node::Rotate {
            shape: self.clone(),
            rotation: Quat::from_rotation_arc(Vec3::Z, axis),
        }))
    }
    /// `count` copies of the shape moved `offset` along +x, then turned
    /// about z by multiples of 360°/`count` (fogleman/sdf's
    /// `circular_array`): their union, reported as a bound (as every union
    /// is), whether or not the copies overlap.
    pub fn circular_array(&self, count: u32, offset: f32) -> Result<Shape> {
        if !(1..=MAX_ARRAY_COPIES).contains(&count) {
            return Err(ShapeError::InvalidParameter {
                node: "circular_array",
                param: "count",
                value: f64::from(count),
                reason: "must be between 1 and 4096",
            });
        }
        check_finite("circular_array", "offset", offset)?;
        let moved = self.translate(Vec3::X * offset)?;
        let copies = (0..count)
            .map(|i| {
                let turn = std::f32::consts::TAU * i as f32 / count as f32;
                if i == 0 {
                    moved.clone()
                } else {
                    Self::from_node(Node::Rotate {
                        shape: moved.clone(),
                        rotation: Quat::from_rotation_z(turn),
                    })
                }
            })
            .collect();
        Self::union_all(copies, 0.0)
    }
    /// The region between planes across the axes (fogleman/sdf's `slab`):
    /// `lo[i] < p[i]` where `lo[i]` is given and `p[i] < hi[i]` where
    /// `hi[i]` is, smooth by `k` at the edges. Exact across one axis; a
    /// bound where several meet.
    pub fn slab(lo: [Option<f32>; 3], hi: [Option<f32>; 3], k: f32) -> Result<Shape> {
        check_non_negative("slab", "k", k)?;
        let mut planes = Vec::new();
        for axis in 0..3 {
            let n = Vec3::AXES[axis];
            if let Some(v) = lo[axis] {
                check_finite("slab", "low", v)?;
                planes.push(Shape::plane(-n, -v)?);
            }
            if let Some(v) = hi[axis] {
                check_finite("slab", "high", v)?;
                planes.push(Shape::plane(n, v)?);
            }
        }
        let mut planes = planes.into_iter();
        let first = planes.next().ok_or(ShapeError::InvalidStructure {
            node: "slab",
            reason: "needs at least one bound (x0, x1, y0, y1, z0 or z1)".into(),
        })?;
        planes.try_fold(first, |acc, p| acc.intersection(&p, k))
    }
    /// Rotation by Euler angles in degrees, applied x, then y, then z.
    pub fn rotate_euler(&self, degrees: Vec3) -> Result<Shape> {
        v3("rotate", "degrees", degrees)?;
        let r = glam::Quat::from_euler(
            glam::EulerRot::ZYX,
            degrees.z.to_radians(),
            degrees.y.to_radians(),
            degrees.x.to_radians(),
        );
        Ok(Self::from_node(Node::Rotate {
            shape: self.clone(),
            rotation: r,
        }))
    }
    pub fn scale(&self, factor: f32) -> Result<Shape> {
        check_positive("scale", "factor", factor)?;
        Ok(Self::from_node(Node::Scale {
            shape: self.clone(),
            factor,
        }))
    }
    pub fn scale_xyz(&self, factor: Vec3) -> Result<Shape> {
        v3_positive("scale", "factor", factor)?;
        if factor.x == factor.y && factor.y == factor.z {
            return self.scale(factor.x);
        }
        Ok(Self::from_node(Node::ScaleXyz {
            shape: self.clone(),
            factor,
        }))
    }
    pub fn mirror(&self, x: bool, y: bool, z: bool) -> Shape {
        Self::from_node(Node::Mirror {
            shape: self.clone(),
            x,
            y,
            z,
        })
    }
    /// Repetition with `period` per axis (0 leaves an axis alone), infinite or
    /// limited to `−count..=count` copies.
    pub fn repeat(&self, period: Vec3, count: Option<[u32; 3]>) -> Result<Shape> {
        self.repeat_padded(period, count, 0)
    }
    /// [`Shape::repeat`], each point evaluating the copies of `padding`
    /// cells around its own too (at most [`MAX_REPEAT_PADDING`]): children
    /// that reach into neighbouring cells stay whole when they reach no
    /// further than `padding` cells (fogleman/sdf's `padding`).
    pub fn repeat_padded(
        &self,
        period: Vec3,
        count: Option<[u32; 3]>,
        padding: u32,
    ) -> Result<Shape> {
        if padding > MAX_REPEAT_PADDING {
            return Err(ShapeError::InvalidParameter {
                node: "repeat",
                param: "padding",
                value: f64::from(padding),
                reason: "must be at most 3",
            });
        }
        v3("repeat", "period", period)?;
        if period.min_element() < 0.0 || period.max_element() <= 0.0 {
            return Err(ShapeError::InvalidParameter {
                node: "repeat",
                param: "period",
                value: period.min_element() as f64,
                reason: "must be zero or positive on each axis and positive on one",
            });
        }
        Ok(Self::from_node(Node::Repeat {
            shape: self.clone(),
            period,
            count,
            padding,
        }))
    }
    pub fn twist(&self, rate: f32) -> Result<Shape> {
        check_finite("twist", "rate", rate)?;
        self.require_finite_bounds("twist")?;
        Ok(Self::from_node(Node::Twist {
            shape: self.clone(),
            rate,
        }))
    }
    pub fn bend(&self, rate: f32) -> Result<Shape> {
        check_finite("bend", "rate", rate)?;
        self.require_finite_bounds("bend")?;
        Ok(Self::from_node(Node::Bend {
            shape: self.clone(),
            rate,
        }))
    }
    /// fogleman/sdf's `bend_linear(p0, p1, v, e)`: points along `p0 → p1`
    /// are moved by `v·e(t)` (none before `p0`, all of `v` past `p1`). A
    /// field whose Lipschitz bound is the child's times `‖I − v ⊗ e′∇t‖`
    /// at the extremes of `e′` (see `docs/modelling.md`).
    pub fn bend_linear(&self, p0: Vec3, p1: Vec3, v: Vec3, ease: Ease) -> Result<Shape> {
        v3("bend_linear", "p0", p0)?;
        v3("bend_linear", "p1", p1)?;
        v3("bend_linear", "v", v)?;
        if (p1 - p0).length_squared() == 0.0 {
            return Err(ShapeError::InvalidStructure {
                node: "bend_linear",
                reason: "p0 and p1 must differ".into(),
            });
        }
        Ok(Self::from_node(Node::BendLinear {
            shape: self.clone(),
            p0,
            p1,
            v,
            ease,
        }))
    }
    /// fogleman/sdf's `bend_radial(r0, r1, dz, e)`: points at distance `ρ`
    /// from the z axis are raised by `dz·e(t)`, `t` going from 0 at `r0` to
    /// 1 at `r1`. A field (Lipschitz bound in `docs/modelling.md`).
    pub fn bend_radial(&self, r0: f32, r1: f32, dz: f32, ease: Ease) -> Result<Shape> {
        check_finite("bend_radial", "r0", r0)?;
        check_finite("bend_radial", "r1", r1)?;
        check_finite("bend_radial", "dz", dz)?;
        if r0 == r1 {
            return Err(ShapeError::InvalidStructure {
                node: "bend_radial",
                reason: "r0 and r1 must differ".into(),
            });
        }
        Ok(Self::from_node(Node::BendRadial {
            shape: self.clone(),
            r0,
            r1,
            dz,
            ease,
        }))
    }
    /// fogleman/sdf's `wrap_around(x0, x1, r, e)`: the band `x0 ≤ x ≤ x1`
    /// wrapped once around the z axis at `radius` (`None`: the radius at
    /// which the band's length is the circumference), the angle from −x
    /// (t = 0) round through −y to −x again (t = 1). A general field without
    /// a Lipschitz bound: it jumps where the band's ends meet unless the
    /// shape matches there, and its slope grows as `1/ρ` towards the axis.
    pub fn wrap_around(&self, x0: f32, x1: f32, radius: Option<f32>, ease: Ease) -> Result<Shape> {
        check_finite("wrap_around", "x0", x0)?;
        check_finite("wrap_around", "x1", x1)?;
        if x0 == x1 {
            return Err(ShapeError::InvalidStructure {
                node: "wrap_around",
                reason: "x0 and x1 must differ".into(),
            });
        }
        let radius = match radius {
            Some(r) => {
                check_positive("wrap_around", "r", r)?;
                r
            }
            None => (x1 - x0).abs() / std::f32::consts::TAU,
        };
        Ok(Self::from_node(Node::WrapAround {
            shape: self.clone(),
            x0,
            x1,
            radius,
            ease,
        }))
    }
    /// fogleman/sdf's `transition_linear(a, b, p0, p1, e)`: `a` before
    /// `p0`, `b` past `p1`, blended by `e(t)` between. A field (Lipschitz
    /// bound in `docs/modelling.md`; finite when both are exact with finite
    /// boxes, or unions of such).
    pub fn transition_linear(
        a: &Shape,
        b: &Shape,
        p0: Vec3,
        p1: Vec3,
        ease: Ease,
    ) -> Result<Shape> {
        v3("transition_linear", "p0", p0)?;
        v3("transition_linear", "p1", p1)?;
        if (p1 - p0).length_squared() == 0.0 {
            return Err(ShapeError::InvalidStructure {
                node: "transition_linear",
                reason: "p0 and p1 must differ".into(),
            });
        }
        Ok(Self::from_node(Node::TransitionLinear {
            a: a.clone(),
            b: b.clone(),
            p0,
            p1,
            ease,
        }))
    }
    /// fogleman/sdf's `transition_radial(a, b, r0, r1, e)`: `a` within `r0`
    /// of the z axis, `b` beyond `r1`, blended by `e(t)` between.
    pub fn transition_radial(a: &Shape, b: &Shape, r0: f32, r1: f32, ease: Ease) -> Result<Shape> {
        check_finite("transition_radial", "r0", r0)?;
        check_finite("transition_radial", "r1", r1)?;
        if r0 == r1 {
            return Err(ShapeError::InvalidStructure {
                node: "transition_radial",
                reason: "r0 and r1 must differ".into(),
            });
        }
        Ok(Self::from_node(Node::TransitionRadial {
            a: a.clone(),
            b: b.clone(),
            r0,
            r1,
            ease,
        }))
    }
    pub fn taper(&self, rate: f32) -> Result<Shape> {
        check_finite("taper", "rate", rate)?;
        let b = self.require_finite_bounds("taper")?;
        let s_min = (1.0 + rate * b.min.y).min(1.0 + rate * b.max.y);
        if s_min <= 0.05 {
            return Err(ShapeError::InvalidParameter {
                node: "taper",
                param: "rate",
                value: rate as f64,
                reason: "shrinks the cross-section to nothing within the shape's height",
            });
        }
        Ok(Self::from_node(Node::Taper {
            shape: self.clone(),
            rate,
        }))
    }
    /// Adds `clamp(by, −amplitude, amplitude)`; `lipschitz` overrides `by`'s own bound.
    pub fn displace(&self, by: &Shape, amplitude: f32, lipschitz: Option<f32>) -> Result<Shape> {
        check_non_negative("displace", "amplitude", amplitude)?;
        let lipschitz = match lipschitz {
            Some(l) => {
                check_non_negative("displace", "lipschitz", l)?;
                l
            }
            None => by.lipschitz(),
        };
        Ok(Self::from_node(Node::Displace {
            shape: self.clone(),
            by: by.clone(),
            amplitude,
            lipschitz,
        }))
    }
    pub fn color(&self, rgb: Vec3) -> Result<Shape> {
        v3("color", "rgb", rgb)?;
        Ok(Self::from_node(Node::Color {
            shape: self.clone(),
            rgb: rgb.clamp(Vec3::ZERO, Vec3::ONE),
        }))
    }

    /// Soft objects over point or segment skeletons.
    pub fn blobs(skeletons: Vec<Skeleton>, falloff: Falloff, threshold: f32) -> Result<Shape> {
        check_finite("blobs", "threshold", threshold)?;
        if skeletons.is_empty() {
            return Err(ShapeError::InvalidStructure {
                node: "blobs",
                reason: "needs at least one skeleton".into(),
            });
        }
        for s in &skeletons {
            v3("blobs", "point", s.a)?;
            v3("blobs", "point", s.b)?;
            check_positive("blobs", "radius", s.radius)?;
            check_finite("blobs", "energy", s.energy)?;
        }
        if skeletons.len() > MAX_NODES {
            return Err(ShapeError::TooLarge {
                what: "blobs",
                count: skeletons.len(),
                limit: MAX_NODES,
            });
        }
        Ok(Self::from_node(Node::Blobs(Arc::new(BlobSet::new(
            skeletons, falloff, threshold,
        )))))
    }

    /// An image mask as a 2D shape (see [`image`]): a general field with
    /// Lipschitz bound √2 whose value at each pixel centre is the exact
    /// signed distance to the union of the inside pixels.
    #[must_use]
    pub fn image(field: image::ImageField) -> Shape {
        Self::from_node(Node::Image(Arc::new(field)))
    }

    /// A sampled grid as a shape.
    #[must_use]
    pub fn grid(field: Arc<dyn GridField>) -> Shape {
        Self::from_node(Node::Grid(field))
    }

    // ---- expressions ----
    #[must_use]
    pub fn x() -> Shape {
        Self::from_node(Node::Var(Axis::X))
    }
    #[must_use]
    pub fn y() -> Shape {
        Self::from_node(Node::Var(Axis::Y))
    }
    #[must_use]
    pub fn z() -> Shape {
        Self::from_node(Node::Var(Axis::Z))
    }
    pub fn constant(value: f32) -> Result<Shape> {
        check_finite("const", "value", value)?;
        Ok(Self::from_node(Node::Const(value)))
    }
    #[must_use]
    pub fn unary(op: UnaryOp, a: &Shape) -> Shape {
        Self::from_node(Node::Unary(op, a.clone()))
    }
    #[must_use]
    pub fn binary(op: BinaryOp, a: &Shape, b: &Shape) -> Shape {
        Self::from_node(Node::Binary(op, a.clone(), b.clone()))
    }

    fn require_finite_bounds(&self, node: &'static str) -> Result<Aabb> {
        let b = self.bounds();
        if b.is_finite() && !b.is_empty() {
            Ok(b)
        } else {
            Err(ShapeError::InvalidStructure {
                node,
                reason: "the deformed shape must have finite bounds".into(),
            })
        }
    }

    /// Children of this node, in order.
    #[must_use]
    pub fn children(&self) -> Vec<&Shape> {
        children_of!(self.node(), iter)
    }

    /// The node's kind as a short name (`"sphere"`, `"union"`, ...).
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self.node() {
            Node::Sphere { .. } => "sphere",
            Node::Box { .. } => "box",
            Node::RoundBox { .. } => "round_box",
            Node::Torus { .. } => "torus",
            Node::CappedTorus { .. } => "capped_torus",
            Node::Capsule { .. } => "capsule",
            Node::Cylinder { .. } => "cylinder",
            Node::InfiniteCylinder { .. } => "infinite_cylinder",
            Node::Rectangle { .. } => "rectangle",
            Node::Polygon { .. } => "polygon",
            Node::Outline { .. } => "outline",
            Node::RoundedX { .. } => "rounded_x",
            Node::Vesica { .. } => "vesica",
            Node::RoundedRectangle { .. } => "rounded_rectangle",
            Node::Pie { .. } => "pie",
            Node::Arc { .. } => "arc",
            Node::Moon { .. } => "moon",
            Node::Heart { .. } => "heart",
            Node::Egg { .. } => "egg",
            Node::Horseshoe { .. } => "horseshoe",
            Node::RoundedCross { .. } => "rounded_cross",
            Node::QuadraticBezier { .. } => "quadratic_bezier",
            Node::Ellipse { .. } => "ellipse",
            Node::Parabola { .. } => "parabola",
            Node::ParabolaSegment { .. } => "parabola_segment",
            Node::CubicBezier { .. } => "cubic_bezier",
            Node::Extrude { .. } => "extrude",
            Node::Revolve { .. } => "revolve",
            Node::Cone { .. } => "cone",
            Node::Plane { .. } => "plane",
            Node::Ellipsoid { .. } => "ellipsoid",
            Node::Octahedron { .. } => "octahedron",
            Node::HexPrism { .. } => "hex_prism",
            Node::TriPrism { .. } => "tri_prism",
            Node::Union { .. } => "union",
            Node::Intersection { .. } => "intersection",
            Node::Difference { .. } => "difference",
            Node::Round { .. } => "round",
            Node::Onion { .. } => "onion",
            Node::Elongate { .. } => "elongate",
            Node::Translate { .. } => "translate",
            Node::Rotate { .. } => "rotate",
            Node::Scale { .. } => "scale",
            Node::ScaleXyz { .. } => "scale_xyz",
            Node::Mirror { .. } => "mirror",
            Node::Repeat { .. } => "repeat",
            Node::Twist { .. } => "twist",
            Node::BendLinear { .. } => "bend_linear",
            Node::BendRadial { .. } => "bend_radial",
            Node::WrapAround { .. } => "wrap_around",
            Node::TransitionLinear { .. } => "transition_linear",
            Node::TransitionRadial { .. } => "transition_radial",
            Node::Bend { .. } => "bend",
            Node::Taper { .. } => "taper",
            Node::Displace { .. } => "displace",
            Node::Blobs(_) => "blobs",
            Node::Grid(_) => "grid",
            Node::Image(_) => "image",
            Node::Var(_) => "var",
            Node::Const(_) => "const",
            Node::Unary(..) => "unary",
            Node::Binary(..) => "binary",
            Node::Color { .. } => "color",
        }
    }

    /// Number of distinct nodes (shared subtrees counted once).
    #[must_use]
    pub fn node_count(&self) -> usize {
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![self];
        while let Some(s) = stack.pop() {
            if seen.insert(s.id()) {
                stack.extend(s.children());
            }
        }
        seen.len()
    }
}

mod props;
pub use props::deform as props_deform;
pub use props::{bend_jacobian_bound, taper_jacobian_bound, twist_jacobian_bound};

/// A shared leaf that stands in for children while a graph is taken apart.
fn placeholder() -> Arc<Node> {
    static LEAF: std::sync::OnceLock<Arc<Node>> = std::sync::OnceLock::new();
    LEAF.get_or_init(|| Arc::new(Node::Const(0.0))).clone()
}

impl Node {
    fn children_mut(&mut self) -> Vec<&mut Shape> {
        children_of!(self, iter_mut)
    }
}

/// Dropping a deep graph node by node would recurse once per level and can
/// overflow the stack; the last owner of a node takes its children apart here
/// with an explicit stack instead.
impl Drop for Shape {
    fn drop(&mut self) {
        let mut stack: Vec<Arc<Node>> = Vec::new();
        if let Some(node) = Arc::get_mut(&mut self.0) {
            for child in node.children_mut() {
                stack.push(std::mem::replace(&mut child.0, placeholder()));
            }
        }
        while let Some(mut arc) = stack.pop() {
            if let Some(node) = Arc::get_mut(&mut arc) {
                for child in node.children_mut() {
                    stack.push(std::mem::replace(&mut child.0, placeholder()));
                }
            }
        }
    }
}
