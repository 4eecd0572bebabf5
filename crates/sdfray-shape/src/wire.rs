//! Shape graphs as bytes and back, bit for bit: what a shape is pickled as
//! to travel to another process (Python's `pickle`, Dask workers).
//!
//! Unlike a scene file's description (`sdfray-scene`), which rewrites some
//! nodes (a rotation's quaternion as an axis and an angle, expressions as
//! formula text) and writes a shared part at each use, these bytes hold every
//! node's own fields, each float by its bits, and each shared node once: the
//! graph read back compiles to the same tape and renders the same pixels.
//! They are no file format: the layout may change between versions, and
//! [`decode`] refuses bytes of another version.
//!
//! Layout (little endian): the magic `SDFSHAPE`, the version (u32), the
//! number of nodes (u32), then the nodes children first, each a tag byte (its
//! position in [`TAGS`]) and its fields; a child is the index of a node
//! before it (u32); then the number of roots (u32) and their indices (u32
//! each): several graphs that share parts are written together, each shared
//! node once ([`encode_all`]). A voxel grid (a
//! [`GridField`](crate::GridField) behind a trait object) is written as the
//! length (u64) and bytes of [`GridField::to_bytes`](crate::GridField::to_bytes),
//! and read back by the grid reader given to [`decode_all_with`]; [`encode`]
//! refuses a grid that cannot be written.

use crate::ease::Ease;
use crate::image::{ImageOrigin, ImageSize};
use crate::{Axis, BinaryOp, BlobSet, Falloff, Node, Shape, ShapeError, Skeleton, UnaryOp};
use crate::{MAX_NODES, MAX_POLYGON_POINTS};
use glam::{Quat, Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const MAGIC: &[u8; 8] = b"SDFSHAPE";
const VERSION: u32 = 3;

/// The node kinds in tag order ([`Shape::kind`] names).
pub const TAGS: [&str; 63] = [
    "sphere",
    "box",
    "round_box",
    "torus",
    "capped_torus",
    "capsule",
    "cylinder",
    "infinite_cylinder",
    "rectangle",
    "polygon",
    "extrude",
    "revolve",
    "cone",
    "plane",
    "ellipsoid",
    "octahedron",
    "hex_prism",
    "tri_prism",
    "union",
    "intersection",
    "difference",
    "round",
    "onion",
    "elongate",
    "translate",
    "rotate",
    "scale",
    "scale_xyz",
    "mirror",
    "repeat",
    "twist",
    "bend",
    "taper",
    "bend_linear",
    "bend_radial",
    "wrap_around",
    "transition_linear",
    "transition_radial",
    "displace",
    "blobs",
    "grid",
    "var",
    "const",
    "unary",
    "binary",
    "color",
    "outline",
    "image",
    "rounded_x",
    "vesica",
    "rounded_rectangle",
    "pie",
    "arc",
    "moon",
    "heart",
    "egg",
    "horseshoe",
    "rounded_cross",
    "quadratic_bezier",
    "ellipse",
    "parabola",
    "parabola_segment",
    "cubic_bezier",
];

/// A path's bytes as the system holds them (on Unix any bytes, so that
/// every path survives the trip).
fn path_bytes(path: &Path) -> Vec<u8> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        path.as_os_str().as_bytes().to_vec()
    }
    #[cfg(not(unix))]
    {
        path.to_string_lossy().into_owned().into_bytes()
    }
}

/// The path [`path_bytes`] wrote.
fn path_from_bytes(bytes: &[u8]) -> PathBuf {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        PathBuf::from(std::ffi::OsStr::from_bytes(bytes))
    }
    #[cfg(not(unix))]
    {
        PathBuf::from(String::from_utf8_lossy(bytes).into_owned())
    }
}

fn refused(reason: String) -> ShapeError {
    ShapeError::InvalidStructure {
        node: "shape bytes",
        reason,
    }
}

/// The graph under `shape` as bytes ([`decode`] reads them back).
///
/// # Errors
/// [`ShapeError::InvalidStructure`] when the graph holds a voxel grid.
pub fn encode(shape: &Shape) -> Result<Vec<u8>, ShapeError> {
    encode_all(std::slice::from_ref(shape))
}

/// The graphs under `roots` as bytes, each node they share once
/// ([`decode_all`] reads them back, in order).
///
/// # Errors
/// [`ShapeError::InvalidStructure`] when a graph holds a voxel grid.
pub fn encode_all(roots: &[Shape]) -> Result<Vec<u8>, ShapeError> {
    // Children before parents, each node once, without recursion (graphs
    // may be deep).
    let mut index: HashMap<usize, u32> = HashMap::new();
    let mut order: Vec<&Shape> = Vec::new();
    let mut stack: Vec<(&Shape, bool)> = roots.iter().rev().map(|r| (r, false)).collect();
    while let Some((s, children_done)) = stack.pop() {
        if index.contains_key(&s.id()) {
            continue;
        }
        if children_done {
            index.insert(s.id(), order.len() as u32);
            order.push(s);
        } else {
            stack.push((s, true));
            for c in s.children().into_iter().rev() {
                if !index.contains_key(&c.id()) {
                    stack.push((c, false));
                }
            }
        }
    }
    let mut w = Writer(Vec::with_capacity(16 + 16 * order.len()));
    w.0.extend_from_slice(MAGIC);
    w.u32(VERSION);
    w.u32(order.len() as u32);
    let child = |s: &Shape| index[&s.id()];
    for s in order {
        let tag = TAGS
            .iter()
            .position(|&t| t == s.kind())
            .expect("every kind has a tag");
        w.0.push(tag as u8);
        match s.node() {
            Node::Sphere { radius } => w.f32(*radius),
            Node::Box { size } => w.vec3(*size),
            Node::RoundBox { size, radius } => {
                w.vec3(*size);
                w.f32(*radius);
            }
            Node::Torus { major, minor } => w.f32s(&[*major, *minor]),
            Node::CappedTorus {
                major,
                minor,
                angle,
            } => w.f32s(&[*major, *minor, *angle]),
            Node::Capsule { a, b, radius } => {
                w.vec3(*a);
                w.vec3(*b);
                w.f32(*radius);
            }
            Node::Cylinder { radius, height }
            | Node::HexPrism { radius, height }
            | Node::TriPrism { radius, height } => w.f32s(&[*radius, *height]),
            Node::InfiniteCylinder { radius } => w.f32(*radius),
            Node::Rectangle { size } => w.f32s(&[size.x, size.y]),
            Node::RoundedX { width, radius } => w.f32s(&[*width, *radius]),
            Node::Vesica { radius, distance } => w.f32s(&[*radius, *distance]),
            Node::RoundedRectangle { size, radii } => {
                w.f32s(&[size.x, size.y]);
                w.f32s(radii);
            }
            Node::Pie { radius, angle } => w.f32s(&[*radius, *angle]),
            Node::Arc {
                radius,
                thickness,
                angle,
            } => w.f32s(&[*radius, *thickness, *angle]),
            Node::Moon {
                radius,
                cut,
                distance,
            } => w.f32s(&[*radius, *cut, *distance]),
            Node::Heart { height } => w.f32(*height),
            Node::Egg { bottom, top } => w.f32s(&[*bottom, *top]),
            Node::Horseshoe {
                radius,
                angle,
                length,
                thickness,
            } => w.f32s(&[*radius, *angle, *length, *thickness]),
            Node::RoundedCross { width, height } => w.f32s(&[*width, *height]),
            Node::QuadraticBezier { a, b, c, thickness } => {
                w.f32s(&[a.x, a.y, b.x, b.y, c.x, c.y, *thickness])
            }
            Node::Ellipse { radii } => w.f32s(&[radii.x, radii.y]),
            Node::Parabola { k } => w.f32(*k),
            Node::ParabolaSegment { width, height } => w.f32s(&[*width, *height]),
            Node::CubicBezier {
                a,
                b,
                c,
                d,
                thickness,
            } => w.f32s(&[a.x, a.y, b.x, b.y, c.x, c.y, d.x, d.y, *thickness]),
            Node::Polygon { points } => {
                w.u32(points.len() as u32);
                for p in points {
                    w.f32s(&[p.x, p.y]);
                }
            }
            Node::Outline { loops } => {
                w.u32(loops.len() as u32);
                for l in loops {
                    w.u32(l.len() as u32);
                    for p in l {
                        w.f32s(&[p.x, p.y]);
                    }
                }
            }
            Node::Extrude { shape, height } => {
                w.u32(child(shape));
                w.f32(*height);
            }
            Node::Revolve { shape, offset } => {
                w.u32(child(shape));
                w.f32(*offset);
            }
            Node::Cone {
                height,
                bottom,
                top,
            } => w.f32s(&[*height, *bottom, *top]),
            Node::Plane { normal, offset } => {
                w.vec3(*normal);
                w.f32(*offset);
            }
            Node::Ellipsoid { radii } => w.vec3(*radii),
            Node::Octahedron { size } => w.f32(*size),
            Node::Union { children, k } => {
                w.u32(children.len() as u32);
                for c in children {
                    w.u32(child(c));
                }
                w.f32(*k);
            }
            Node::Intersection { a, b, k } | Node::Difference { a, b, k } => {
                w.u32(child(a));
                w.u32(child(b));
                w.f32(*k);
            }
            Node::Round { shape, radius: x }
            | Node::Onion {
                shape,
                thickness: x,
            }
            | Node::Scale { shape, factor: x }
            | Node::Twist { shape, rate: x }
            | Node::Bend { shape, rate: x }
            | Node::Taper { shape, rate: x } => {
                w.u32(child(shape));
                w.f32(*x);
            }
            Node::BendLinear {
                shape,
                p0,
                p1,
                v,
                ease,
            } => {
                w.u32(child(shape));
                w.vec3(*p0);
                w.vec3(*p1);
                w.vec3(*v);
                w.ease(*ease);
            }
            Node::BendRadial {
                shape,
                r0,
                r1,
                dz,
                ease,
            } => {
                w.u32(child(shape));
                w.f32s(&[*r0, *r1, *dz]);
                w.ease(*ease);
            }
            Node::WrapAround {
                shape,
                x0,
                x1,
                radius,
                ease,
            } => {
                w.u32(child(shape));
                w.f32s(&[*x0, *x1, *radius]);
                w.ease(*ease);
            }
            Node::TransitionLinear { a, b, p0, p1, ease } => {
                w.u32(child(a));
                w.u32(child(b));
                w.vec3(*p0);
                w.vec3(*p1);
                w.ease(*ease);
            }
            Node::TransitionRadial { a, b, r0, r1, ease } => {
                w.u32(child(a));
                w.u32(child(b));
                w.f32s(&[*r0, *r1]);
                w.ease(*ease);
            }
            Node::Elongate { shape, half: v }
            | Node::Translate { shape, offset: v }
            | Node::ScaleXyz { shape, factor: v }
            | Node::Color { shape, rgb: v } => {
                w.u32(child(shape));
                w.vec3(*v);
            }
            Node::Rotate { shape, rotation } => {
                w.u32(child(shape));
                w.f32s(&rotation.to_array());
            }
            Node::Mirror { shape, x, y, z } => {
                w.u32(child(shape));
                w.0.push(u8::from(*x) | u8::from(*y) << 1 | u8::from(*z) << 2);
            }
            Node::Repeat {
                shape,
                period,
                count,
                padding,
            } => {
                w.u32(child(shape));
                w.vec3(*period);
                match count {
                    None => w.0.push(0),
                    Some(c) => {
                        w.0.push(1);
                        c.iter().for_each(|&n| w.u32(n));
                    }
                }
                w.u32(*padding);
            }
            Node::Displace {
                shape,
                by,
                amplitude,
                lipschitz,
            } => {
                w.u32(child(shape));
                w.u32(child(by));
                w.f32s(&[*amplitude, *lipschitz]);
            }
            Node::Blobs(set) => {
                // The hierarchy is rebuilt from the skeletons (deterministic).
                w.0.push(Falloff::ALL.iter().position(|&f| f == set.falloff).unwrap() as u8);
                w.f32(set.threshold);
                w.u32(set.skeletons.len() as u32);
                for s in &set.skeletons {
                    w.vec3(s.a);
                    w.vec3(s.b);
                    w.f32s(&[s.radius, s.energy]);
                }
            }
            Node::Grid(field) => {
                let bytes = field.to_bytes().ok_or_else(|| {
                    refused(format!(
                        "a shape holding this voxel grid ({}) cannot be turned into bytes: \
                         save the grid where the other process can read it, and load it there",
                        field.describe()
                    ))
                })?;
                w.0.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
                w.0.extend_from_slice(&bytes);
            }
            Node::Image(field) => {
                let (width, height) = field.dimensions();
                w.u32(width);
                w.u32(height);
                w.f32(field.pixel());
                w.f32s(field.values());
                let source = field.source().as_bytes();
                w.u32(source.len() as u32);
                w.0.extend_from_slice(source);
                // The file it was read from, so that the shape read back can
                // still be written to a scene file as an `image` node.
                match field.origin() {
                    None => w.0.push(0),
                    Some(origin) => {
                        w.0.push(1);
                        let path = path_bytes(&origin.path);
                        w.u32(path.len() as u32);
                        w.0.extend_from_slice(&path);
                        match origin.size {
                            ImageSize::Width(v) => {
                                w.0.push(0);
                                w.f32(v);
                            }
                            ImageSize::Height(v) => {
                                w.0.push(1);
                                w.f32(v);
                            }
                        }
                        w.f32(origin.threshold);
                        w.0.push(u8::from(origin.invert));
                    }
                }
            }
            Node::Var(axis) => w.0.push(match axis {
                Axis::X => 0,
                Axis::Y => 1,
                Axis::Z => 2,
            }),
            Node::Const(c) => w.f32(*c),
            Node::Unary(op, a) => {
                w.0.push(UnaryOp::ALL.iter().position(|o| o == op).unwrap() as u8);
                w.u32(child(a));
            }
            Node::Binary(op, a, b) => {
                w.0.push(BinaryOp::ALL.iter().position(|o| o == op).unwrap() as u8);
                w.u32(child(a));
                w.u32(child(b));
            }
        }
    }
    w.u32(roots.len() as u32);
    for r in roots {
        w.u32(child(r));
    }
    Ok(w.0)
}

/// The graph that [`encode`] turned into `bytes`, node for node.
///
/// # Errors
/// [`ShapeError::InvalidStructure`] for bytes that [`encode`] of this
/// version did not write (another version, cut short, a child that is not
/// an earlier node, an unknown tag) or that hold several graphs.
pub fn decode(bytes: &[u8]) -> Result<Shape, ShapeError> {
    let mut roots = decode_all(bytes)?;
    if roots.len() != 1 {
        return Err(refused(format!(
            "{} graphs where one was expected",
            roots.len()
        )));
    }
    Ok(roots.pop().expect("one root"))
}

/// The graphs that [`encode_all`] turned into `bytes`, in order.
///
/// # Errors
/// As [`decode`], but any number of graphs is fine.
pub fn decode_all(bytes: &[u8]) -> Result<Vec<Shape>, ShapeError> {
    decode_all_with(bytes, &|_| {
        Err("this reader of shape bytes reads no voxel grids (sdfray-grid's reader does)".into())
    })
}

/// A reader of the grids in shape bytes: the bytes of one
/// [`GridField::to_bytes`](crate::GridField::to_bytes) to the grid, or why not.
pub type GridReader = dyn Fn(&[u8]) -> Result<Arc<dyn crate::GridField>, String>;

/// As [`decode_all`], with `grids` reading the voxel grids the bytes hold.
///
/// # Errors
/// As [`decode`], and where `grids` refuses a grid's bytes.
pub fn decode_all_with(bytes: &[u8], grids: &GridReader) -> Result<Vec<Shape>, ShapeError> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(8)? != MAGIC {
        return Err(refused("not sdfray shape bytes (wrong magic)".into()));
    }
    let version = r.u32()?;
    if version != VERSION {
        return Err(refused(format!(
            "shape bytes of version {version}; this sdfray reads version {VERSION} (the same \
             sdfray must write and read them)"
        )));
    }
    let count = r.u32()? as usize;
    if count == 0 || count > MAX_NODES {
        return Err(refused(format!("{count} nodes is not in 1..={MAX_NODES}")));
    }
    let mut nodes: Vec<Shape> = Vec::with_capacity(count.min(bytes.len()));
    for _ in 0..count {
        let tag = r.u8()?;
        let kind = *TAGS
            .get(tag as usize)
            .ok_or_else(|| refused(format!("unknown node tag {tag}")))?;
        let node = read_node(kind, &mut r, &nodes, grids)?;
        nodes.push(Shape::from_node(node));
    }
    let count = r.u32()? as usize;
    if count > bytes.len() {
        return Err(refused(format!("{count} graphs")));
    }
    let mut roots = Vec::with_capacity(count);
    for _ in 0..count {
        let i = r.u32()? as usize;
        roots.push(nodes.get(i).cloned().ok_or_else(|| {
            refused(format!(
                "graph {} is node {i} of {}",
                roots.len(),
                nodes.len()
            ))
        })?);
    }
    if r.at != bytes.len() {
        return Err(refused(format!(
            "{} bytes left over after the last graph",
            bytes.len() - r.at
        )));
    }
    Ok(roots)
}

fn read_node(
    kind: &str,
    r: &mut Reader<'_>,
    nodes: &[Shape],
    grids: &GridReader,
) -> Result<Node, ShapeError> {
    let child = |r: &mut Reader<'_>| -> Result<Shape, ShapeError> {
        let i = r.u32()? as usize;
        nodes.get(i).cloned().ok_or_else(|| {
            refused(format!(
                "node {} refers to node {i}, not before it",
                nodes.len()
            ))
        })
    };
    Ok(match kind {
        "sphere" => Node::Sphere { radius: r.f32()? },
        "box" => Node::Box { size: r.vec3()? },
        "round_box" => Node::RoundBox {
            size: r.vec3()?,
            radius: r.f32()?,
        },
        "torus" => Node::Torus {
            major: r.f32()?,
            minor: r.f32()?,
        },
        "capped_torus" => Node::CappedTorus {
            major: r.f32()?,
            minor: r.f32()?,
            angle: r.f32()?,
        },
        "capsule" => Node::Capsule {
            a: r.vec3()?,
            b: r.vec3()?,
            radius: r.f32()?,
        },
        "cylinder" => Node::Cylinder {
            radius: r.f32()?,
            height: r.f32()?,
        },
        "hex_prism" => Node::HexPrism {
            radius: r.f32()?,
            height: r.f32()?,
        },
        "tri_prism" => Node::TriPrism {
            radius: r.f32()?,
            height: r.f32()?,
        },
        "infinite_cylinder" => Node::InfiniteCylinder { radius: r.f32()? },
        "rounded_x" => Node::RoundedX {
            width: r.f32()?,
            radius: r.f32()?,
        },
        "vesica" => Node::Vesica {
            radius: r.f32()?,
            distance: r.f32()?,
        },
        "rectangle" => Node::Rectangle {
            size: Vec2::new(r.f32()?, r.f32()?),
        },
        "rounded_rectangle" => Node::RoundedRectangle {
            size: Vec2::new(r.f32()?, r.f32()?),
            radii: [r.f32()?, r.f32()?, r.f32()?, r.f32()?],
        },
        "pie" => Node::Pie {
            radius: r.f32()?,
            angle: r.f32()?,
        },
        "arc" => Node::Arc {
            radius: r.f32()?,
            thickness: r.f32()?,
            angle: r.f32()?,
        },
        "moon" => Node::Moon {
            radius: r.f32()?,
            cut: r.f32()?,
            distance: r.f32()?,
        },
        "heart" => Node::Heart { height: r.f32()? },
        "egg" => Node::Egg {
            bottom: r.f32()?,
            top: r.f32()?,
        },
        "horseshoe" => Node::Horseshoe {
            radius: r.f32()?,
            angle: r.f32()?,
            length: r.f32()?,
            thickness: r.f32()?,
        },
        "rounded_cross" => Node::RoundedCross {
            width: r.f32()?,
            height: r.f32()?,
        },
        "quadratic_bezier" => Node::QuadraticBezier {
            a: Vec2::new(r.f32()?, r.f32()?),
            b: Vec2::new(r.f32()?, r.f32()?),
            c: Vec2::new(r.f32()?, r.f32()?),
            thickness: r.f32()?,
        },
        "ellipse" => Node::Ellipse {
            radii: Vec2::new(r.f32()?, r.f32()?),
        },
        "parabola" => Node::Parabola { k: r.f32()? },
        "parabola_segment" => Node::ParabolaSegment {
            width: r.f32()?,
            height: r.f32()?,
        },
        "cubic_bezier" => Node::CubicBezier {
            a: Vec2::new(r.f32()?, r.f32()?),
            b: Vec2::new(r.f32()?, r.f32()?),
            c: Vec2::new(r.f32()?, r.f32()?),
            d: Vec2::new(r.f32()?, r.f32()?),
            thickness: r.f32()?,
        },
        "polygon" => {
            let n = r.u32()? as usize;
            if n > MAX_POLYGON_POINTS {
                return Err(refused(format!("a polygon of {n} points")));
            }
            let points = (0..n)
                .map(|_| Ok(Vec2::new(r.f32()?, r.f32()?)))
                .collect::<Result<_, ShapeError>>()?;
            Node::Polygon { points }
        }
        "outline" => {
            let count = r.u32()? as usize;
            if count > MAX_POLYGON_POINTS {
                return Err(refused(format!("an outline of {count} loops")));
            }
            let mut total = 0usize;
            let mut loops = Vec::new();
            for _ in 0..count {
                let n = r.u32()? as usize;
                total = total.saturating_add(n);
                if total > MAX_POLYGON_POINTS {
                    return Err(refused(format!("an outline of {total} points or more")));
                }
                let points = (0..n)
                    .map(|_| Ok(Vec2::new(r.f32()?, r.f32()?)))
                    .collect::<Result<Vec<_>, ShapeError>>()?;
                loops.push(points);
            }
            // Checked as when built, so that no empty loop reaches a compiler.
            Shape::outline(loops)?.node().clone()
        }
        "extrude" => Node::Extrude {
            shape: child(r)?,
            height: r.f32()?,
        },
        "revolve" => Node::Revolve {
            shape: child(r)?,
            offset: r.f32()?,
        },
        "cone" => Node::Cone {
            height: r.f32()?,
            bottom: r.f32()?,
            top: r.f32()?,
        },
        "plane" => Node::Plane {
            normal: r.vec3()?,
            offset: r.f32()?,
        },
        "ellipsoid" => Node::Ellipsoid { radii: r.vec3()? },
        "octahedron" => Node::Octahedron { size: r.f32()? },
        "union" => {
            let n = r.u32()? as usize;
            if n > nodes.len() {
                return Err(refused(format!("a union of {n} children")));
            }
            let children = (0..n).map(|_| child(r)).collect::<Result<_, _>>()?;
            Node::Union {
                children,
                k: r.f32()?,
            }
        }
        "intersection" => Node::Intersection {
            a: child(r)?,
            b: child(r)?,
            k: r.f32()?,
        },
        "difference" => Node::Difference {
            a: child(r)?,
            b: child(r)?,
            k: r.f32()?,
        },
        "round" => Node::Round {
            shape: child(r)?,
            radius: r.f32()?,
        },
        "onion" => Node::Onion {
            shape: child(r)?,
            thickness: r.f32()?,
        },
        "scale" => Node::Scale {
            shape: child(r)?,
            factor: r.f32()?,
        },
        "twist" => Node::Twist {
            shape: child(r)?,
            rate: r.f32()?,
        },
        "bend" => Node::Bend {
            shape: child(r)?,
            rate: r.f32()?,
        },
        "taper" => Node::Taper {
            shape: child(r)?,
            rate: r.f32()?,
        },
        "bend_linear" => Node::BendLinear {
            shape: child(r)?,
            p0: r.vec3()?,
            p1: r.vec3()?,
            v: r.vec3()?,
            ease: r.ease()?,
        },
        "bend_radial" => Node::BendRadial {
            shape: child(r)?,
            r0: r.f32()?,
            r1: r.f32()?,
            dz: r.f32()?,
            ease: r.ease()?,
        },
        "wrap_around" => Node::WrapAround {
            shape: child(r)?,
            x0: r.f32()?,
            x1: r.f32()?,
            radius: r.f32()?,
            ease: r.ease()?,
        },
        "transition_linear" => Node::TransitionLinear {
            a: child(r)?,
            b: child(r)?,
            p0: r.vec3()?,
            p1: r.vec3()?,
            ease: r.ease()?,
        },
        "transition_radial" => Node::TransitionRadial {
            a: child(r)?,
            b: child(r)?,
            r0: r.f32()?,
            r1: r.f32()?,
            ease: r.ease()?,
        },
        "elongate" => Node::Elongate {
            shape: child(r)?,
            half: r.vec3()?,
        },
        "translate" => Node::Translate {
            shape: child(r)?,
            offset: r.vec3()?,
        },
        "scale_xyz" => Node::ScaleXyz {
            shape: child(r)?,
            factor: r.vec3()?,
        },
        "color" => Node::Color {
            shape: child(r)?,
            rgb: r.vec3()?,
        },
        "rotate" => Node::Rotate {
            shape: child(r)?,
            rotation: Quat::from_array([r.f32()?, r.f32()?, r.f32()?, r.f32()?]),
        },
        "mirror" => {
            let shape = child(r)?;
            let axes = r.u8()?;
            Node::Mirror {
                shape,
                x: axes & 1 != 0,
                y: axes & 2 != 0,
                z: axes & 4 != 0,
            }
        }
        "repeat" => {
            let shape = child(r)?;
            let period = r.vec3()?;
            let count = match r.u8()? {
                0 => None,
                _ => Some([r.u32()?, r.u32()?, r.u32()?]),
            };
            Node::Repeat {
                shape,
                period,
                count,
                padding: r.u32()?,
            }
        }
        "displace" => Node::Displace {
            shape: child(r)?,
            by: child(r)?,
            amplitude: r.f32()?,
            lipschitz: r.f32()?,
        },
        "blobs" => {
            let falloff = *Falloff::ALL
                .get(r.u8()? as usize)
                .ok_or_else(|| refused("unknown blob falloff".into()))?;
            let threshold = r.f32()?;
            let n = r.u32()? as usize;
            if n == 0 || n > MAX_NODES || n > r.bytes.len() {
                return Err(refused(format!("blobs of {n} skeletons")));
            }
            let skeletons = (0..n)
                .map(|_| {
                    Ok(Skeleton {
                        a: r.vec3()?,
                        b: r.vec3()?,
                        radius: r.f32()?,
                        energy: r.f32()?,
                    })
                })
                .collect::<Result<_, ShapeError>>()?;
            Node::Blobs(Arc::new(BlobSet::new(skeletons, falloff, threshold)))
        }
        "grid" => {
            let len = u64::from(r.u32()?) | (u64::from(r.u32()?) << 32);
            let len =
                usize::try_from(len).map_err(|_| refused(format!("a grid of {len} bytes")))?;
            let data = r.take(len)?;
            Node::Grid(grids(data).map_err(|e| refused(format!("voxel grid: {e}")))?)
        }
        "image" => {
            let (width, height) = (r.u32()?, r.u32()?);
            let pixel = r.f32()?;
            let count = width as usize * height as usize;
            if count > crate::image::MAX_IMAGE_PIXELS || count * 4 > r.bytes.len() {
                return Err(refused(format!("an image of {width} × {height} pixels")));
            }
            let values = (0..count).map(|_| r.f32()).collect::<Result<Vec<_>, _>>()?;
            let len = r.u32()? as usize;
            let source = String::from_utf8_lossy(r.take(len)?).into_owned();
            let mut field =
                crate::image::ImageField::from_parts(width, height, pixel, values, source)
                    .map_err(|e| refused(format!("image: {e}")))?;
            match r.u8()? {
                0 => {}
                1 => {
                    let len = r.u32()? as usize;
                    let path = path_from_bytes(r.take(len)?);
                    let size = match r.u8()? {
                        0 => ImageSize::Width(r.f32()?),
                        1 => ImageSize::Height(r.f32()?),
                        s => return Err(refused(format!("unknown image size kind {s}"))),
                    };
                    let threshold = r.f32()?;
                    let invert = match r.u8()? {
                        0 => false,
                        1 => true,
                        b => return Err(refused(format!("image invert flag {b}"))),
                    };
                    field = field.with_origin(ImageOrigin {
                        path,
                        size,
                        threshold,
                        invert,
                    });
                }
                f => return Err(refused(format!("unknown image origin flag {f}"))),
            }
            Node::Image(Arc::new(field))
        }
        "var" => Node::Var(match r.u8()? {
            0 => Axis::X,
            1 => Axis::Y,
            2 => Axis::Z,
            a => return Err(refused(format!("unknown axis {a}"))),
        }),
        "const" => Node::Const(r.f32()?),
        "unary" => {
            let op = *UnaryOp::ALL
                .get(r.u8()? as usize)
                .ok_or_else(|| refused("unknown unary operator".into()))?;
            Node::Unary(op, child(r)?)
        }
        "binary" => {
            let op = *BinaryOp::ALL
                .get(r.u8()? as usize)
                .ok_or_else(|| refused("unknown binary operator".into()))?;
            Node::Binary(op, child(r)?, child(r)?)
        }
        other => {
            return Err(refused(format!(
                "a `{other}` node cannot be read from bytes"
            )))
        }
    })
}

struct Writer(Vec<u8>);

impl Writer {
    /// An easing curve, by its place in [`Ease::all`].
    fn ease(&mut self, e: Ease) {
        let i = Ease::all()
            .iter()
            .position(|&x| x == e)
            .expect("every curve is listed");
        self.0.push(i as u8);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }
    fn f32s(&mut self, vs: &[f32]) {
        vs.iter().for_each(|&v| self.f32(v));
    }
    fn vec3(&mut self, v: Vec3) {
        self.f32s(&v.to_array());
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], ShapeError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| refused("the bytes end in the middle of a node".into()))?;
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, ShapeError> {
        Ok(self.take(1)?[0])
    }
    fn ease(&mut self) -> Result<Ease, ShapeError> {
        let i = self.u8()? as usize;
        Ease::all()
            .get(i)
            .copied()
            .ok_or_else(|| refused(format!("unknown easing curve {i}")))
    }
    fn u32(&mut self) -> Result<u32, ShapeError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn f32(&mut self) -> Result<f32, ShapeError> {
        Ok(f32::from_bits(self.u32()?))
    }
    fn vec3(&mut self) -> Result<Vec3, ShapeError> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr;

    /// A graph with every kind of node but grids, a shared part among them.
    fn every_kind() -> Shape {
        let v = Vec3::new;
        let shared = Shape::sphere(0.5).unwrap();
        let planar = Shape::rectangle(Vec2::new(1.0, 0.5))
            .unwrap()
            .union(&Shape::polygon(vec![Vec2::ZERO, Vec2::X, Vec2::Y]).unwrap())
            .union(&Shape::infinite_cylinder(0.2).unwrap())
            .union(&Shape::text("Ab", None, 1.0, Some(0.01)).unwrap());
        let mask = [true, false, true, true, true, false];
        let image = crate::image::ImageField::from_mask(&mask, 3, 2, 0.25, "a mask").unwrap();
        let read = image.clone().with_origin(ImageOrigin {
            path: PathBuf::from("/pictures/a mask.png"),
            size: ImageSize::Width(0.75),
            threshold: 0.25,
            invert: true,
        });
        let parts = vec![
            shared.clone(),
            Shape::image(image),
            Shape::image(read),
            Shape::ellipse(Vec2::new(1.0, 0.4)).unwrap(),
            Shape::parabola(-0.7).unwrap(),
            Shape::parabola_segment(1.0, 0.6).unwrap(),
            Shape::cubic_bezier(
                Vec2::ZERO,
                Vec2::new(1.0, 1.0),
                Vec2::new(2.0, -1.0),
                Vec2::X * 3.0,
                0.1,
            )
            .unwrap(),
            Shape::rounded_x(1.0, 0.1).unwrap(),
            Shape::vesica(1.0, 0.5).unwrap(),
            Shape::rounded_rectangle(Vec2::new(2.0, 1.0), [0.1, 0.2, 0.3, 0.4]).unwrap(),
            Shape::pie(1.0, 120.0).unwrap(),
            Shape::arc(1.0, 0.2, 250.0).unwrap(),
            Shape::moon(1.0, 0.8, 0.5).unwrap(),
            Shape::heart(1.5).unwrap(),
            Shape::egg(1.0, 0.3).unwrap(),
            Shape::horseshoe(1.0, 120.0, 0.5, 0.2).unwrap(),
            Shape::rounded_cross(1.0, 0.6).unwrap(),
            Shape::quadratic_bezier(Vec2::ZERO, Vec2::new(1.0, 1.0), Vec2::X * 2.0, 0.1).unwrap(),
            Shape::cube(v(1.0, 2.0, 3.0)).unwrap(),
            Shape::round_box(v(1.0, 1.0, 1.0), 0.1).unwrap(),
            Shape::torus(1.0, 0.25).unwrap(),
            Shape::capped_torus(1.0, 0.2, 120.0).unwrap(),
            Shape::capsule(v(0.0, 0.0, 0.0), v(1.0, 1.0, 0.0), 0.3).unwrap(),
            Shape::cylinder(0.5, 2.0).unwrap(),
            Shape::cone(1.0, 0.5, 0.1).unwrap(),
            Shape::plane(v(0.0, 1.0, 0.2), -1.0).unwrap(),
            Shape::ellipsoid(v(1.0, 0.5, 0.3)).unwrap(),
            Shape::octahedron(0.7).unwrap(),
            Shape::hex_prism(0.3, 1.0).unwrap(),
            Shape::tri_prism(0.3, 1.0).unwrap(),
            planar.extrude(0.5).unwrap(),
            planar.revolve(1.0).unwrap(),
            shared.round(0.1).unwrap().onion(0.05).unwrap(),
            shared.elongate(v(0.2, 0.0, 0.1)).unwrap(),
            shared.translate(v(1.0, 0.5, 0.0)).unwrap(),
            shared.rotate(v(1.0, 2.0, 3.0), 33.0).unwrap(),
            shared
                .scale(1.5)
                .unwrap()
                .scale_xyz(v(1.0, 2.0, 1.0))
                .unwrap(),
            shared.mirror(true, false, true),
            shared
                .repeat_padded(v(3.0, 0.0, 3.0), Some([2, 0, 1]), 1)
                .unwrap(),
            shared.repeat(v(4.0, 0.0, 0.0), None).unwrap(),
            shared
                .twist(10.0)
                .unwrap()
                .bend(5.0)
                .unwrap()
                .taper(0.1)
                .unwrap(),
            shared
                .displace(&expr::parse("sin(3*x)*cos(2*y)").unwrap(), 0.05, Some(3.0))
                .unwrap(),
            Shape::blobs(
                vec![Skeleton {
                    a: v(0.0, 0.0, 0.0),
                    b: v(1.0, 0.0, 0.0),
                    radius: 1.0,
                    energy: 1.0,
                }],
                Falloff::Quartic,
                0.5,
            )
            .unwrap(),
            expr::parse("max(abs(x) - 1, y*y + z - 2) + atan2(y, x) * 0.001").unwrap(),
            shared.color(v(0.8, 0.1, 0.2)).unwrap(),
            shared
                .bend_linear(
                    v(0.0, 0.0, -1.0),
                    v(0.0, 0.0, 1.0),
                    v(1.0, 0.0, 0.0),
                    Ease::from_name("in_out_quad").unwrap(),
                )
                .unwrap()
                .bend_radial(0.5, 2.0, 0.3, Ease::from_name("out_sine").unwrap())
                .unwrap()
                .wrap_around(-1.0, 1.0, None, Ease::LINEAR)
                .unwrap(),
            Shape::transition_linear(
                &shared,
                &Shape::sphere(0.7).unwrap(),
                v(-1.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                Ease::from_name("in_cubic").unwrap(),
            )
            .unwrap(),
            Shape::transition_radial(
                &shared,
                &Shape::cube(v(1.0, 1.0, 1.0)).unwrap(),
                0.2,
                1.5,
                Ease::LINEAR,
            )
            .unwrap(),
        ];
        let u = Shape::union_all(parts, 0.1).unwrap();
        u.intersection(&Shape::sphere(5.0).unwrap(), 0.0)
            .unwrap()
            .difference(&shared, 0.05)
            .unwrap()
    }

    /// Two graphs of the same form with the same fields, bit for bit.
    fn same_graph(a: &Shape, b: &Shape) {
        let (mut sa, mut sb) = (vec![a], vec![b]);
        while let (Some(x), Some(y)) = (sa.pop(), sb.pop()) {
            assert_eq!(x.kind(), y.kind());
            sa.extend(x.children());
            sb.extend(y.children());
        }
        assert!(sa.is_empty() && sb.is_empty());
        assert_eq!(a.node_count(), b.node_count());
    }

    #[test]
    fn every_kind_reads_back_bit_for_bit_with_its_sharing() {
        let shape = every_kind();
        let used: std::collections::HashSet<&str> = {
            let mut seen = std::collections::HashSet::new();
            let mut stack = vec![&shape];
            while let Some(s) = stack.pop() {
                seen.insert(s.kind());
                stack.extend(s.children());
            }
            seen
        };
        // Every tag but the grid's is exercised (grids: sdfray-grid's
        // `tests/files.rs`, which has a grid writer and reader).
        for tag in TAGS {
            assert!(tag == "grid" || used.contains(tag), "{tag} untested");
        }
        let bytes = encode(&shape).unwrap();
        let back = decode(&bytes).unwrap();
        same_graph(&shape, &back);
        // The Debug form prints every field (floats to the last bit).
        assert_eq!(format!("{:?}", shape.node()), format!("{:?}", back.node()));
        assert_eq!(encode(&back).unwrap(), bytes);
    }

    #[test]
    fn graphs_written_together_share_their_nodes() {
        let a = Shape::sphere(1.0).unwrap();
        let b = a.translate(Vec3::X).unwrap();
        let c = a.union(&b);
        let back = decode_all(&encode_all(&[c.clone(), a.clone(), b.clone()]).unwrap()).unwrap();
        assert_eq!(back.len(), 3);
        // c's children are the very nodes a and b read back.
        assert!(back[0].children()[0] == &back[1] && back[0].children()[1] == &back[2]);
        assert!(back[2].children()[0] == &back[1]);
        assert!(decode(&encode_all(&[a.clone(), b]).unwrap())
            .unwrap_err()
            .to_string()
            .contains("2 graphs"));
    }

    #[test]
    fn deep_graphs_do_not_recurse() {
        let mut s = Shape::sphere(1.0).unwrap();
        for _ in 0..200_000 {
            s = s.translate(Vec3::new(1e-6, 0.0, 0.0)).unwrap();
        }
        let back = decode(&encode(&s).unwrap()).unwrap();
        assert_eq!(back.node_count(), 200_001);
    }

    #[test]
    fn bad_bytes_are_refused_with_a_reason() {
        let bytes = encode(&every_kind()).unwrap();
        let err = |b: &[u8]| decode(b).unwrap_err().to_string();
        assert!(err(b"short").contains("end in the middle"));
        assert!(err(b"NOTSHAPE\x01\0\0\0").contains("wrong magic"));
        let mut other = bytes.clone();
        other[8] = 9;
        assert!(err(&other).contains("version 9"));
        for cut in [13, bytes.len() / 2, bytes.len() - 1] {
            assert!(err(&bytes[..cut]).contains("end in the middle"), "{cut}");
        }
        let mut extra = bytes.clone();
        extra.push(0);
        assert!(err(&extra).contains("left over"));
        // A child that comes after its parent.
        let mut forward = encode(&Shape::sphere(1.0).unwrap().round(0.1).unwrap()).unwrap();
        let at = forward.len() - 16;
        forward[at..at + 4].copy_from_slice(&7u32.to_le_bytes());
        assert!(err(&forward).contains("not before it"));
    }
}
