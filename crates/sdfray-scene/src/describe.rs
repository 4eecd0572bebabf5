//! From shape graphs back to descriptions: the inverse of building, for every
//! node the schema can express.
//!
//! Each node becomes the description that builds the same node with the same
//! parameters, with three exceptions that keep the field's values but not the
//! graph's exact form: a rotation's quaternion is written as an axis and an
//! angle (its values then agree to a few units in the last place), a shared
//! subgraph is written out at each use, and an expression graph is written as
//! formula text (see [`sdfray_shape::expr::to_text`]).

use crate::build::{MAX_DEPTH, UNNAMED};
use crate::desc::{BlobFalloff, MirrorAxes, ScalarOrList, ScalarOrVec3, ShapeDesc};
use crate::error::SceneError;
use crate::stack::with_stack_for;
use glam::{Quat, Vec3};
use sdfray_shape::{expr, Falloff, Node, Shape, ShapeError, Skeleton, MAX_NODES};
use std::collections::HashMap;
use std::path::Path;

impl ShapeDesc {
    /// The description of a shape graph: the tree that [`ShapeDesc::build`]
    /// turns back into the same shape. Errors name the node's path as
    /// [`ShapeDesc::build`] does (`shape.children[1]`) and the file as
    /// `<scene>`; use [`ShapeDesc::describe_named`] to give the file's name.
    ///
    /// - A subgraph shared by several parents is written out at each use
    ///   (a scene file is a tree); [`MAX_NODES`] nodes written in all at most.
    /// - Expression nodes (variables, constants, operators: from `expr` text
    ///   or `.vm` files) become `expr` nodes whose formula prints the
    ///   expression graph ([`sdfray_shape::expr::to_text`]).
    /// - A rotation is written as `axis` and `degrees`; the intersections and
    ///   differences of a left fold (`a & b & c`) as one node with every operand.
    /// - A colour of a subtree that already has one is written on a union of
    ///   that one subtree (which builds to the subtree itself).
    ///
    /// The result is built once before it is returned, so a description that
    /// would not load again is never handed out.
    ///
    /// # Errors
    /// [`SceneError::Unwritable`] for a node the schema cannot express (a
    /// voxel grid, an expression over other shapes, ...), and
    /// [`SceneError::Invalid`] for a tree deeper than [`MAX_DEPTH`] or larger
    /// than [`MAX_NODES`] once written out.
    ///
    /// ```
    /// use glam::Vec3;
    /// use sdfray_scene::{SceneFile, ShapeDesc};
    /// use sdfray_shape::Shape;
    /// let shape = Shape::sphere(1.0)?.translate(Vec3::new(2.0, 0.0, 0.0))?;
    /// let desc = ShapeDesc::describe(&shape)?;
    /// assert_eq!(desc.type_name(), "translate");
    /// let toml = SceneFile::new(desc).to_toml_string()?;
    /// assert!(toml.contains("type = \"sphere\""));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn describe(shape: &Shape) -> Result<ShapeDesc, SceneError> {
        ShapeDesc::describe_named(shape, UNNAMED)
    }

    /// Like [`ShapeDesc::describe`], naming the scene file `file` in errors.
    pub fn describe_named(shape: &Shape, file: &str) -> Result<ShapeDesc, SceneError> {
        let invalid = |message: String| SceneError::Invalid {
            file: file.to_string(),
            path: "shape".into(),
            message,
        };
        let (written, depth) = measure(shape);
        if written > MAX_NODES as u64 {
            return Err(invalid(format!(
                "the shape has {written} nodes once each shared part is written out at each \
                 use, above the limit of {MAX_NODES}"
            )));
        }
        let ctx = Ctx {
            file,
            folders: Default::default(),
        };
        let stack_depth = depth.min(MAX_DEPTH + 1);
        let desc = with_stack_for(stack_depth, || describe_node(shape, &ctx, "shape", 1))
            .map_err(invalid)??;
        // Check that the description reads back (it holds no `vm` nodes;
        // its `image` nodes name their files by absolute paths, allowed
        // here).
        desc.build_allowing(
            Path::new("."),
            file,
            &ctx.folders
                .into_inner()
                .unwrap_or_else(std::sync::PoisonError::into_inner),
        )?;
        Ok(desc)
    }
}

struct Ctx<'a> {
    file: &'a str,
    /// The folders of the image files written.
    folders: std::sync::Mutex<Vec<std::path::PathBuf>>,
}

impl Ctx<'_> {
    fn unwritable(&self, path: &str, node: &'static str, message: String) -> SceneError {
        SceneError::Unwritable {
            file: self.file.to_string(),
            node_path: path.to_string(),
            node,
            message,
        }
    }
}

/// The number of nodes written when every shared subgraph is written out at
/// each use (saturating), and the depth of the graph (an upper bound of the
/// description's depth).
fn measure(shape: &Shape) -> (u64, usize) {
    let mut done: HashMap<usize, (u64, usize)> = HashMap::new();
    // (node, whether its children have been pushed)
    let mut stack = vec![(shape, false)];
    while let Some((node, expanded)) = stack.pop() {
        if done.contains_key(&node.id()) {
            continue;
        }
        let children = node.children();
        if !expanded {
            stack.push((node, true));
            stack.extend(
                children
                    .iter()
                    .filter(|c| !done.contains_key(&c.id()))
                    .map(|c| (*c, false)),
            );
            continue;
        }
        let mut size = 1u64;
        let mut depth = 0usize;
        for c in &children {
            let (s, d) = done[&c.id()];
            size = size.saturating_add(s);
            depth = depth.max(d);
        }
        let depth = if expr::is_expression_node(node) {
            1
        } else {
            depth + 1
        };
        done.insert(node.id(), (size, depth));
    }
    done[&shape.id()]
}

/// A number for three equal components (bit for bit), else the vector.
fn scalar_or_vec3(v: Vec3) -> ScalarOrVec3 {
    if v.x.to_bits() == v.y.to_bits() && v.y.to_bits() == v.z.to_bits() {
        ScalarOrVec3::Scalar(v.x)
    } else {
        ScalarOrVec3::Vector(v.to_array())
    }
}

/// A rotation as a unit axis and an angle in degrees, computed in f64.
fn axis_degrees(q: Quat) -> ([f32; 3], f32) {
    let (x, y, z, w) = (
        f64::from(q.x),
        f64::from(q.y),
        f64::from(q.z),
        f64::from(q.w),
    );
    let s = (x * x + y * y + z * z).sqrt();
    if s == 0.0 {
        return ([0.0, 1.0, 0.0], 0.0);
    }
    let degrees = (2.0 * s.atan2(w)).to_degrees();
    (
        [(x / s) as f32, (y / s) as f32, (z / s) as f32],
        degrees as f32,
    )
}

/// The operands of a left fold of intersections (`intersection`) or
/// differences of one smoothing radius: `op(op(a, b), c)` gives `[a, b, c]`.
fn left_fold<'a>(shape: &'a Shape, intersection: bool) -> (f32, Vec<&'a Shape>) {
    let parts = |s: &'a Shape| match (s.node(), intersection) {
        (Node::Intersection { a, b, k }, true) | (Node::Difference { a, b, k }, false) => {
            Some((a, b, *k))
        }
        _ => None,
    };
    let Some((mut left, right, k)) = parts(shape) else {
        unreachable!("called on an intersection or a difference")
    };
    let mut rights = vec![right];
    while let Some((a, b, inner)) = parts(left) {
        if inner.to_bits() != k.to_bits() {
            break;
        }
        rights.push(b);
        left = a;
    }
    rights.push(left);
    rights.reverse();
    (k, rights)
}

fn describe_node(
    shape: &Shape,
    ctx: &Ctx,
    path: &str,
    level: usize,
) -> Result<ShapeDesc, SceneError> {
    if level > MAX_DEPTH {
        return Err(SceneError::Invalid {
            file: ctx.file.to_string(),
            path: path.to_string(),
            message: format!(
                "the shape tree is deeper than {MAX_DEPTH} levels here, the most a scene file holds"
            ),
        });
    }
    let sub = |child: &Shape| -> Result<Box<ShapeDesc>, SceneError> {
        describe_node(child, ctx, &format!("{path}.shape"), level + 1).map(Box::new)
    };
    let list = |children: &[&Shape]| -> Result<Vec<ShapeDesc>, SceneError> {
        children
            .iter()
            .enumerate()
            .map(|(i, c)| describe_node(c, ctx, &format!("{path}.children[{i}]"), level + 1))
            .collect()
    };
    let a = Vec3::to_array;
    let color = None;
    Ok(match shape.node() {
        Node::Sphere { radius } => ShapeDesc::Sphere {
            radius: *radius,
            color,
        },
        Node::Box { size } => ShapeDesc::Box {
            size: scalar_or_vec3(*size),
            color,
        },
        Node::RoundBox { size, radius } => ShapeDesc::RoundBox {
            size: scalar_or_vec3(*size),
            radius: *radius,
            color,
        },
        Node::Torus { major, minor } => ShapeDesc::Torus {
            major: *major,
            minor: *minor,
            color,
        },
        Node::CappedTorus {
            major,
            minor,
            angle,
        } => ShapeDesc::CappedTorus {
            major: *major,
            minor: *minor,
            angle: *angle,
            color,
        },
        Node::Capsule { a: p, b: q, radius } => ShapeDesc::Capsule {
            a: a(p),
            b: a(q),
            radius: *radius,
            color,
        },
        Node::Cylinder { radius, height } => ShapeDesc::Cylinder {
            radius: *radius,
            height: *height,
            color,
        },
        Node::Cone {
            height,
            bottom,
            top,
        } => ShapeDesc::Cone {
            height: *height,
            bottom: *bottom,
            top: *top,
            color,
        },
        Node::Plane { normal, offset } => ShapeDesc::Plane {
            normal: a(normal),
            offset: *offset,
            color,
        },
        Node::Ellipsoid { radii } => ShapeDesc::Ellipsoid {
            radii: scalar_or_vec3(*radii),
            color,
        },
        Node::Octahedron { size } => ShapeDesc::Octahedron { size: *size, color },
        Node::HexPrism { radius, height } => ShapeDesc::HexPrism {
            radius: *radius,
            height: *height,
            color,
        },
        Node::TriPrism { radius, height } => ShapeDesc::TriPrism {
            radius: *radius,
            height: *height,
            color,
        },
        Node::InfiniteCylinder { radius } => ShapeDesc::InfiniteCylinder {
            radius: *radius,
            color,
        },
        Node::RoundedX { width, radius } => ShapeDesc::RoundedX {
            width: *width,
            radius: *radius,
            color,
        },
        Node::Vesica { radius, distance } => ShapeDesc::Vesica {
            radius: *radius,
            distance: *distance,
            color,
        },
        Node::RoundedRectangle { size, radii } => ShapeDesc::RoundedRectangle {
            size: size.to_array(),
            radius: ScalarOrList::from_values(radii.to_vec()),
            color,
        },
        Node::Pie { radius, angle } => ShapeDesc::Pie {
            radius: *radius,
            angle: *angle,
            color,
        },
        Node::Arc {
            radius,
            thickness,
            angle,
        } => ShapeDesc::Arc {
            radius: *radius,
            thickness: *thickness,
            angle: *angle,
            color,
        },
        Node::Moon {
            radius,
            cut,
            distance,
        } => ShapeDesc::Moon {
            radius: *radius,
            cut: *cut,
            distance: *distance,
            color,
        },
        Node::Heart { height } => ShapeDesc::Heart {
            height: *height,
            color,
        },
        Node::Egg { bottom, top } => ShapeDesc::Egg {
            bottom: *bottom,
            top: *top,
            color,
        },
        Node::Horseshoe {
            radius,
            angle,
            length,
            thickness,
        } => ShapeDesc::Horseshoe {
            radius: *radius,
            angle: *angle,
            length: *length,
            thickness: *thickness,
            color,
        },
        Node::RoundedCross { width, height } => ShapeDesc::RoundedCross {
            width: *width,
            height: *height,
            color,
        },
        Node::QuadraticBezier { a, b, c, thickness } => ShapeDesc::QuadraticBezier {
            a: a.to_array(),
            b: b.to_array(),
            c: c.to_array(),
            thickness: *thickness,
            color,
        },
        Node::Ellipse { radii } => ShapeDesc::Ellipse {
            radii: radii.to_array(),
            color,
        },
        Node::Parabola { k } => ShapeDesc::Parabola { k: *k, color },
        Node::ParabolaSegment { width, height } => ShapeDesc::ParabolaSegment {
            width: *width,
            height: *height,
            color,
        },
        Node::CubicBezier {
            a,
            b,
            c,
            d,
            thickness,
        } => ShapeDesc::CubicBezier {
            a: a.to_array(),
            b: b.to_array(),
            c: c.to_array(),
            d: d.to_array(),
            thickness: *thickness,
            color,
        },
        Node::Rectangle { size } => ShapeDesc::Rectangle {
            size: size.to_array(),
            color,
        },
        Node::Polygon { points } => ShapeDesc::Polygon {
            points: points.iter().map(|p| p.to_array()).collect(),
            color,
        },
        Node::Outline { loops } => ShapeDesc::Outline {
            loops: loops
                .iter()
                .map(|l| l.iter().map(|p| p.to_array()).collect())
                .collect(),
            color,
        },
        Node::Extrude { shape, height } => ShapeDesc::Extrude {
            height: *height,
            shape: sub(shape)?,
            color,
        },
        Node::Revolve { shape, offset } => ShapeDesc::Revolve {
            offset: *offset,
            shape: sub(shape)?,
            color,
        },
        Node::Union { children, k } => {
            if children.is_empty() {
                return Err(ctx.unwritable(
                    path,
                    "union",
                    "a union without children cannot be written to a scene file".into(),
                ));
            }
            let children: Vec<&Shape> = children.iter().collect();
            ShapeDesc::Union {
                k: *k,
                children: list(&children)?,
                color,
            }
        }
        Node::Intersection { .. } => {
            let (k, operands) = left_fold(shape, true);
            ShapeDesc::Intersection {
                k,
                children: list(&operands)?,
                color,
            }
        }
        Node::Difference { .. } => {
            let (k, operands) = left_fold(shape, false);
            ShapeDesc::Difference {
                k,
                children: list(&operands)?,
                color,
            }
        }
        Node::Round { shape, radius } if *radius < 0.0 => ShapeDesc::Erode {
            radius: -*radius,
            shape: sub(shape)?,
            color,
        },
        Node::Round { shape, radius } => ShapeDesc::Round {
            radius: *radius,
            shape: sub(shape)?,
            color,
        },
        Node::Onion { shape, thickness } => ShapeDesc::Onion {
            thickness: *thickness,
            shape: sub(shape)?,
            color,
        },
        Node::Elongate { shape, half } => ShapeDesc::Elongate {
            amount: scalar_or_vec3(*half * 2.0),
            shape: sub(shape)?,
            color,
        },
        Node::Translate { shape, offset } => ShapeDesc::Translate {
            offset: a(offset),
            shape: sub(shape)?,
            color,
        },
        Node::Rotate { shape, rotation } => {
            let (axis, degrees) = axis_degrees(*rotation);
            ShapeDesc::Rotate {
                axis: Some(axis),
                degrees: Some(degrees),
                euler: None,
                shape: sub(shape)?,
                color,
            }
        }
        Node::Scale { shape, factor } => ShapeDesc::Scale {
            factor: ScalarOrVec3::Scalar(*factor),
            shape: sub(shape)?,
            color,
        },
        Node::ScaleXyz { shape, factor } => ShapeDesc::Scale {
            factor: ScalarOrVec3::Vector(factor.to_array()),
            shape: sub(shape)?,
            color,
        },
        Node::Mirror { shape, x, y, z } => {
            if !(*x || *y || *z) {
                // Mirroring across no plane changes nothing.
                return describe_node(shape, ctx, path, level);
            }
            ShapeDesc::Mirror {
                axes: MirrorAxes {
                    x: *x,
                    y: *y,
                    z: *z,
                },
                shape: sub(shape)?,
                color,
            }
        }
        Node::Repeat {
            shape,
            period,
            count,
            padding,
        } => ShapeDesc::Repeat {
            period: scalar_or_vec3(*period),
            count: *count,
            padding: *padding,
            shape: sub(shape)?,
            color,
        },
        Node::Twist { shape, rate } => ShapeDesc::Twist {
            rate: *rate,
            shape: sub(shape)?,
            color,
        },
        Node::Bend { shape, rate } => ShapeDesc::Bend {
            rate: *rate,
            shape: sub(shape)?,
            color,
        },
        Node::BendLinear {
            shape,
            p0,
            p1,
            v,
            ease,
        } => ShapeDesc::BendLinear {
            p0: a(p0),
            p1: a(p1),
            v: a(v),
            ease: ease.name(),
            shape: sub(shape)?,
            color,
        },
        Node::BendRadial {
            shape,
            r0,
            r1,
            dz,
            ease,
        } => ShapeDesc::BendRadial {
            r0: *r0,
            r1: *r1,
            dz: *dz,
            ease: ease.name(),
            shape: sub(shape)?,
            color,
        },
        Node::WrapAround {
            shape,
            x0,
            x1,
            radius,
            ease,
        } => ShapeDesc::WrapAround {
            x0: *x0,
            x1: *x1,
            r: Some(*radius),
            ease: ease.name(),
            shape: sub(shape)?,
            color,
        },
        Node::TransitionLinear {
            a: from,
            b: to,
            p0,
            p1,
            ease,
        } => ShapeDesc::TransitionLinear {
            p0: a(p0),
            p1: a(p1),
            ease: ease.name(),
            children: list(&[from, to])?,
            color,
        },
        Node::TransitionRadial {
            a: from,
            b: to,
            r0,
            r1,
            ease,
        } => ShapeDesc::TransitionRadial {
            r0: *r0,
            r1: *r1,
            ease: ease.name(),
            children: list(&[from, to])?,
            color,
        },
        Node::Taper { shape, rate } => ShapeDesc::Taper {
            rate: *rate,
            shape: sub(shape)?,
            color,
        },
        Node::Displace {
            shape,
            by,
            amplitude,
            lipschitz,
        } => {
            let by_desc = describe_node(by, ctx, &format!("{path}.by"), level + 1)?;
            ShapeDesc::Displace {
                amplitude: *amplitude,
                // Left out when it is `by`'s own bound (which may be infinite).
                lipschitz: (lipschitz.to_bits() != by.lipschitz().to_bits()).then_some(*lipschitz),
                shape: sub(shape)?,
                by: Box::new(by_desc),
                color,
            }
        }
        Node::Blobs(set) => {
            let (points, segments): (Vec<&Skeleton>, Vec<&Skeleton>) =
                set.skeletons.iter().partition(|s| s.a == s.b);
            let ordered = || points.iter().chain(&segments);
            ShapeDesc::Blobs {
                points: points.iter().map(|s| s.a.to_array()).collect(),
                segments: segments
                    .iter()
                    .map(|s| [s.a.to_array(), s.b.to_array()])
                    .collect(),
                radius: ScalarOrList::from_values(ordered().map(|s| s.radius).collect()),
                energy: ScalarOrList::from_values(ordered().map(|s| s.energy).collect()),
                threshold: set.threshold,
                falloff: match set.falloff {
                    Falloff::Cubic => BlobFalloff::Cubic,
                    Falloff::Quartic => BlobFalloff::Quartic,
                    Falloff::Cauchy => BlobFalloff::Cauchy,
                },
                color,
            }
        }
        Node::Image(field) => {
            let Some(origin) = field.origin() else {
                return Err(ctx.unwritable(
                    path,
                    "image",
                    format!(
                        "the mask was made from values ({}), not read from a PNG file, so a \
                         scene file cannot name it: write it to a PNG (sr.write_png) and make \
                         the shape with image(path)",
                        field.source()
                    ),
                ));
            };
            let folder = origin.path.parent().unwrap_or(Path::new("/"));
            ctx.folders
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .push(folder.to_path_buf());
            let (width, height) = match origin.size {
                sdfray_shape::image::ImageSize::Width(w) => (Some(w), None),
                sdfray_shape::image::ImageSize::Height(h) => (None, Some(h)),
            };
            ShapeDesc::Image {
                path: origin.path.display().to_string(),
                width,
                height,
                threshold: origin.threshold,
                invert: origin.invert,
                color,
            }
        }
        Node::Grid(_) => {
            return Err(ctx.unwritable(
                path,
                "grid",
                "grid nodes cannot be written to a scene file (the scene schema has no node \
                 for sampled grids)"
                    .into(),
            ))
        }
        Node::Var(_) | Node::Const(_) | Node::Unary(..) | Node::Binary(..) => {
            match expr::to_text(shape) {
                Ok(text) => ShapeDesc::Expr { expr: text, color },
                Err(e) => {
                    let (node, why) = match e {
                        ShapeError::InvalidStructure {
                            node: "expression",
                            reason,
                        } => ("expression", reason),
                        ShapeError::InvalidStructure { node, reason } => {
                            (node, format!("a `{node}` node {reason}"))
                        }
                        other => ("expression", other.to_string()),
                    };
                    return Err(ctx.unwritable(
                        path,
                        node,
                        format!("this expression cannot be written to a scene file: {why}"),
                    ));
                }
            }
        }
        Node::Color { shape, rgb } => {
            let inner = describe_node(shape, ctx, path, level)?;
            let rgb = Some(rgb.to_array());
            if inner.color().is_none() {
                let mut desc = inner;
                desc.set_color(rgb);
                desc
            } else {
                // One colour per node: the outer one goes on a union of one
                // child, which builds to that child (a level deeper: the
                // final build checks the depth).
                ShapeDesc::Union {
                    k: 0.0,
                    children: vec![inner],
                    color: rgb,
                }
            }
        }
    })
}
