//! From descriptions to shapes: every node calls its `sdfray-shape` constructor,
//! and every error names the file and the node's path in the tree.

use crate::desc::{ScalarOrList, ShapeDesc};
use crate::error::SceneError;
use crate::stack::with_stack_for;
use glam::Vec3;
use sdfray_shape::{Shape, ShapeError, Skeleton};
use std::path::{Path, PathBuf};

/// Deepest nesting of a scene file accepted (the top level is level 1; each
/// table, object or list inside adds one), and deepest shape tree built.
///
/// Well within the limits of the JSON and TOML parsers, so both formats can
/// hold every accepted scene.
pub const MAX_DEPTH: usize = 64;

/// The name used for the scene file in errors when none is given.
pub(crate) const UNNAMED: &str = "<scene>";

struct Ctx<'a> {
    base_dir: &'a Path,
    allow: &'a [PathBuf],
    file: &'a str,
}

impl ShapeDesc {
    /// Builds the shape; `.vm` paths are relative to `base_dir`, and the files
    /// they name must lie under it (see [`ShapeDesc::build_allowing`]). Errors
    /// name the node's path from `shape` (e.g. `shape.children[1].shape`) and
    /// the file as `<scene>`; use [`ShapeDesc::build_named`] to give the file's
    /// name.
    pub fn build(&self, base_dir: &Path) -> Result<Shape, SceneError> {
        self.build_named(base_dir, UNNAMED)
    }

    /// Like [`ShapeDesc::build`], naming the scene file `file` in errors.
    pub fn build_named(&self, base_dir: &Path, file: &str) -> Result<Shape, SceneError> {
        self.build_allowing(base_dir, file, &[])
    }

    /// Like [`ShapeDesc::build_named`], also reading files under the folders
    /// of `allow`. A file a node refers to (`vm`) must lie under `base_dir` or
    /// one of `allow` once `..` and symbolic links are resolved; any other is
    /// [`SceneError::Refused`], before it is opened.
    pub fn build_allowing(
        &self,
        base_dir: &Path,
        file: &str,
        allow: &[PathBuf],
    ) -> Result<Shape, SceneError> {
        let depth = self.depth();
        if depth > MAX_DEPTH {
            return Err(SceneError::Invalid {
                file: file.to_string(),
                path: "shape".into(),
                message: format!(
                    "the shape tree is {depth} levels deep, above the limit of {MAX_DEPTH}"
                ),
            });
        }
        with_stack_for(depth, || {
            let ctx = Ctx {
                base_dir,
                allow,
                file,
            };
            build_node(self, &ctx, "shape")
        })
        .map_err(|message| SceneError::Invalid {
            file: file.to_string(),
            path: "shape".into(),
            message,
        })?
    }
}

/// The easing curve of a name, or an error listing the names.
fn ease(node: &'static str, name: &str) -> Result<sdfray_shape::Ease, ShapeError> {
    sdfray_shape::Ease::from_name(name).ok_or_else(|| ShapeError::InvalidStructure {
        node,
        reason: format!(
            "unknown ease `{}`: one of {}",
            sdfray_shape::excerpt(name),
            sdfray_shape::Ease::all()
                .iter()
                .map(|e| e.name())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// Exactly two children (the transitions).
fn two(node: &'static str, n: usize) -> Result<(), ShapeError> {
    if n == 2 {
        Ok(())
    } else {
        Err(ShapeError::InvalidStructure {
            node,
            reason: format!("needs exactly two children (from, to), got {n}"),
        })
    }
}

fn build_node(desc: &ShapeDesc, ctx: &Ctx, path: &str) -> Result<Shape, SceneError> {
    let err = |source: ShapeError| SceneError::Shape {
        file: ctx.file.to_string(),
        node_path: path.to_string(),
        source,
    };
    let sub = |child: &ShapeDesc, field: &str| build_node(child, ctx, &format!("{path}.{field}"));
    let list = |children: &[ShapeDesc]| -> Result<Vec<Shape>, SceneError> {
        children
            .iter()
            .enumerate()
            .map(|(i, c)| build_node(c, ctx, &format!("{path}.children[{i}]")))
            .collect()
    };
    let at_least_two = |node: &'static str, n: usize| -> Result<(), SceneError> {
        if n < 2 {
            Err(err(ShapeError::InvalidStructure {
                node,
                reason: format!("needs at least two children, got {n}"),
            }))
        } else {
            Ok(())
        }
    };
    let v = Vec3::from;
    let shape = match desc {
        ShapeDesc::Sphere { radius, .. } => Shape::sphere(*radius),
        ShapeDesc::Box { size, .. } => Shape::cube(size.to_vec3()),
        ShapeDesc::RoundBox { size, radius, .. } => Shape::round_box(size.to_vec3(), *radius),
        ShapeDesc::Torus { major, minor, .. } => Shape::torus(*major, *minor),
        ShapeDesc::CappedTorus {
            major,
            minor,
            angle,
            ..
        } => Shape::capped_torus(*major, *minor, *angle),
        ShapeDesc::Capsule { a, b, radius, .. } => Shape::capsule(v(*a), v(*b), *radius),
        ShapeDesc::Cylinder { radius, height, .. } => Shape::cylinder(*radius, *height),
        ShapeDesc::Cone {
            height,
            bottom,
            top,
            ..
        } => Shape::cone(*height, *bottom, *top),
        ShapeDesc::Plane { normal, offset, .. } => Shape::plane(v(*normal), *offset),
        ShapeDesc::Ellipsoid { radii, .. } => Shape::ellipsoid(radii.to_vec3()),
        ShapeDesc::Octahedron { size, .. } => Shape::octahedron(*size),
        ShapeDesc::HexPrism { radius, height, .. } => Shape::hex_prism(*radius, *height),
        ShapeDesc::TriPrism { radius, height, .. } => Shape::tri_prism(*radius, *height),
        ShapeDesc::InfiniteCylinder { radius, .. } => Shape::infinite_cylinder(*radius),
        ShapeDesc::Rectangle { size, .. } => Shape::rectangle(glam::Vec2::from(*size)),
        ShapeDesc::Polygon { points, .. } => {
            Shape::polygon(points.iter().map(|p| glam::Vec2::from(*p)).collect())
        }
        ShapeDesc::Outline { loops, .. } => Shape::outline(
            loops
                .iter()
                .map(|l| l.iter().map(|p| glam::Vec2::from(*p)).collect())
                .collect(),
        ),
        ShapeDesc::Text {
            text,
            font,
            size,
            tolerance,
            ..
        } => {
            let bytes = match font {
                Some(file) => Some(read_font(ctx, path, file)?),
                None => None,
            };
            Shape::text(text, bytes.as_deref(), *size, *tolerance)
        }
        ShapeDesc::RoundedX { width, radius, .. } => Shape::rounded_x(*width, *radius),
        ShapeDesc::Vesica {
            radius, distance, ..
        } => Shape::vesica(*radius, *distance),
        ShapeDesc::RoundedRectangle { size, radius, .. } => {
            let radii = match radius {
                ScalarOrList::Scalar(r) => [*r; 4],
                ScalarOrList::List(rs) => <[f32; 4]>::try_from(rs.as_slice()).map_err(|_| {
                    err(ShapeError::InvalidStructure {
                        node: "rounded_rectangle",
                        reason: format!(
                            "`radius` must be one number or four (clockwise from the top right), not {}",
                            rs.len()
                        ),
                    })
                })?,
            };
            Shape::rounded_rectangle(glam::Vec2::from(*size), radii)
        }
        ShapeDesc::Pie { radius, angle, .. } => Shape::pie(*radius, *angle),
        ShapeDesc::Arc {
            radius,
            thickness,
            angle,
            ..
        } => Shape::arc(*radius, *thickness, *angle),
        ShapeDesc::Moon {
            radius,
            cut,
            distance,
            ..
        } => Shape::moon(*radius, *cut, *distance),
        ShapeDesc::Heart { height, .. } => Shape::heart(*height),
        ShapeDesc::Egg { bottom, top, .. } => Shape::egg(*bottom, *top),
        ShapeDesc::Horseshoe {
            radius,
            angle,
            length,
            thickness,
            ..
        } => Shape::horseshoe(*radius, *angle, *length, *thickness),
        ShapeDesc::RoundedCross { width, height, .. } => Shape::rounded_cross(*width, *height),
        ShapeDesc::QuadraticBezier {
            a, b, c, thickness, ..
        } => Shape::quadratic_bezier(
            glam::Vec2::from(*a),
            glam::Vec2::from(*b),
            glam::Vec2::from(*c),
            *thickness,
        ),
        ShapeDesc::Ellipse { radii, .. } => Shape::ellipse(glam::Vec2::from(*radii)),
        ShapeDesc::Parabola { k, .. } => Shape::parabola(*k),
        ShapeDesc::ParabolaSegment { width, height, .. } => {
            Shape::parabola_segment(*width, *height)
        }
        ShapeDesc::CubicBezier {
            a,
            b,
            c,
            d,
            thickness,
            ..
        } => Shape::cubic_bezier(
            glam::Vec2::from(*a),
            glam::Vec2::from(*b),
            glam::Vec2::from(*c),
            glam::Vec2::from(*d),
            *thickness,
        ),
        ShapeDesc::Hexagram { radius, .. } => Shape::hexagram(*radius),
        ShapeDesc::RegularPolygon { sides, radius, .. } => {
            Shape::regular_polygon(*sides, *radius)
        }
        ShapeDesc::Star {
            points,
            outer,
            inner,
            ..
        } => Shape::star(*points, *outer, *inner),
        ShapeDesc::Cross {
            length, thickness, ..
        } => Shape::cross(*length, *thickness),
        ShapeDesc::Trapezoid {
            bottom,
            top,
            height,
            ..
        } => Shape::trapezoid(*bottom, *top, *height),
        ShapeDesc::Parallelogram {
            width,
            height,
            skew,
            ..
        } => Shape::parallelogram(*width, *height, *skew),
        ShapeDesc::Line { normal, point, .. } => {
            Shape::line(glam::Vec2::from(*normal), glam::Vec2::from(*point))
        }
        ShapeDesc::Image {
            path: file,
            width,
            height,
            threshold,
            invert,
            ..
        } => {
            let size = match (width, height) {
                (Some(w), None) => sdfray_shape::image::ImageSize::Width(*w),
                (None, Some(h)) => sdfray_shape::image::ImageSize::Height(*h),
                (None, None) => sdfray_shape::image::ImageSize::Height(1.0),
                (Some(_), Some(_)) => {
                    return Err(err(ShapeError::InvalidStructure {
                        node: "image",
                        reason: "give `width` or `height`, not both (pixels are square: the other follows from the picture)".into(),
                    }))
                }
            };
            let (bytes, name) = read_image(ctx, path, file)?;
            sdfray_shape::image::ImageField::from_png(&bytes, &name, size, *threshold, *invert).map(
                |field| {
                    let path = std::path::absolute(&name).unwrap_or_else(|_| name.clone().into());
                    Shape::image(field.with_origin(sdfray_shape::image::ImageOrigin {
                        path,
                        size,
                        threshold: *threshold,
                        invert: *invert,
                    }))
                },
            )
        }
        ShapeDesc::Slab {
            x0,
            x1,
            y0,
            y1,
            z0,
            z1,
            k,
            ..
        } => Shape::slab([*x0, *y0, *z0], [*x1, *y1, *z1], *k),
        ShapeDesc::Union { k, children, .. } => Shape::union_all(list(children)?, *k),
        ShapeDesc::Intersection { k, children, .. } => {
            at_least_two("intersection", children.len())?;
            let shapes = list(children)?;
            fold(&shapes, |a, b| a.intersection(b, *k))
        }
        ShapeDesc::Difference { k, children, .. } => {
            at_least_two("difference", children.len())?;
            let shapes = list(children)?;
            fold(&shapes, |a, b| a.difference(b, *k))
        }
        ShapeDesc::Round { radius, shape, .. } => sub(shape, "shape")?.round(*radius),
        ShapeDesc::Dilate { radius, shape, .. } => sub(shape, "shape")?.dilate(*radius),
        ShapeDesc::Extrude { height, shape, .. } => sub(shape, "shape")?.extrude(*height),
        ShapeDesc::Revolve { offset, shape, .. } => sub(shape, "shape")?.revolve(*offset),
        ShapeDesc::Erode { radius, shape, .. } => sub(shape, "shape")?.erode(*radius),
        ShapeDesc::Orient { axis, shape, .. } => sub(shape, "shape")?.orient(v(*axis)),
        ShapeDesc::CircularArray {
            count,
            offset,
            shape,
            ..
        } => sub(shape, "shape")?.circular_array(*count, *offset),
        ShapeDesc::Onion {
            thickness, shape, ..
        } => sub(shape, "shape")?.onion(*thickness),
        ShapeDesc::Elongate { amount, shape, .. } => {
            sub(shape, "shape")?.elongate(amount.to_vec3())
        }
        ShapeDesc::Translate { offset, shape, .. } => sub(shape, "shape")?.translate(v(*offset)),
        ShapeDesc::Rotate {
            axis,
            degrees,
            euler,
            shape,
            ..
        } => {
            let inner = sub(shape, "shape")?;
            match (axis, degrees, euler) {
                (Some(axis), Some(degrees), None) => inner.rotate(v(*axis), *degrees),
                (None, None, Some(euler)) => inner.rotate_euler(v(*euler)),
                _ => Err(ShapeError::InvalidStructure {
                    node: "rotate",
                    reason: "give either `axis` and `degrees`, or `euler` = [x, y, z] degrees"
                        .into(),
                }),
            }
        }
        ShapeDesc::Scale { factor, shape, .. } => {
            let inner = sub(shape, "shape")?;
            match factor {
                crate::ScalarOrVec3::Scalar(s) => inner.scale(*s),
                crate::ScalarOrVec3::Vector(f) => inner.scale_xyz(v(*f)),
            }
        }
        ShapeDesc::Mirror { axes, shape, .. } => {
            Ok(sub(shape, "shape")?.mirror(axes.x, axes.y, axes.z))
        }
        ShapeDesc::Repeat {
            period,
            count,
            padding,
            shape,
            ..
        } => sub(shape, "shape")?.repeat_padded(period.to_vec3(), *count, *padding),
        ShapeDesc::Twist { rate, shape, .. } => sub(shape, "shape")?.twist(*rate),
        ShapeDesc::Bend { rate, shape, .. } => sub(shape, "shape")?.bend(*rate),
        ShapeDesc::Taper { rate, shape, .. } => sub(shape, "shape")?.taper(*rate),
        ShapeDesc::BendLinear {
            p0,
            p1,
            v: by,
            ease: e,
            shape,
            ..
        } => {
            let e = ease("bend_linear", e).map_err(err)?;
            sub(shape, "shape")?.bend_linear(v(*p0), v(*p1), v(*by), e)
        }
        ShapeDesc::BendRadial {
            r0,
            r1,
            dz,
            ease: e,
            shape,
            ..
        } => {
            let e = ease("bend_radial", e).map_err(err)?;
            sub(shape, "shape")?.bend_radial(*r0, *r1, *dz, e)
        }
        ShapeDesc::WrapAround {
            x0,
            x1,
            r,
            ease: e,
            shape,
            ..
        } => {
            let e = ease("wrap_around", e).map_err(err)?;
            sub(shape, "shape")?.wrap_around(*x0, *x1, *r, e)
        }
        ShapeDesc::TransitionLinear {
            p0,
            p1,
            ease: e,
            children,
            ..
        } => {
            let e = ease("transition_linear", e).map_err(err)?;
            two("transition_linear", children.len()).map_err(err)?;
            let s = list(children)?;
            Shape::transition_linear(&s[0], &s[1], v(*p0), v(*p1), e)
        }
        ShapeDesc::TransitionRadial {
            r0,
            r1,
            ease: e,
            children,
            ..
        } => {
            let e = ease("transition_radial", e).map_err(err)?;
            two("transition_radial", children.len()).map_err(err)?;
            let s = list(children)?;
            Shape::transition_radial(&s[0], &s[1], *r0, *r1, e)
        }
        ShapeDesc::Displace {
            amplitude,
            lipschitz,
            shape,
            by,
            ..
        } => {
            let inner = sub(shape, "shape")?;
            let by = sub(by, "by")?;
            inner.displace(&by, *amplitude, *lipschitz)
        }
        ShapeDesc::Blobs {
            points,
            segments,
            radius,
            energy,
            threshold,
            falloff,
            ..
        } => {
            let count = points.len() + segments.len();
            for (name, values) in [("radius", radius), ("energy", energy)] {
                if let crate::ScalarOrList::List(list) = values {
                    if list.len() != count {
                        return Err(err(ShapeError::InvalidStructure {
                            node: "blobs",
                            reason: format!(
                                "`{name}` has {} values for {count} skeletons: give one number, \
                                 or one per skeleton (points first, then segments)",
                                list.len()
                            ),
                        }));
                    }
                }
            }
            let ends = points
                .iter()
                .map(|p| (*p, *p))
                .chain(segments.iter().map(|[a, b]| (*a, *b)));
            let skeletons = ends
                .enumerate()
                .map(|(i, (a, b))| Skeleton {
                    a: v(a),
                    b: v(b),
                    // Lengths checked above.
                    radius: radius.get(i).unwrap_or(f32::NAN),
                    energy: energy.get(i).unwrap_or(f32::NAN),
                })
                .collect();
            Shape::blobs(skeletons, (*falloff).into(), *threshold)
        }
        ShapeDesc::Expr { expr, .. } => sdfray_shape::expr::parse_named(expr, "expr"),
        ShapeDesc::Vm { path: file, .. } => {
            let full = ctx.base_dir.join(file);
            let at = crate::access::Reference {
                file: ctx.file,
                node_path: path,
                node: "vm",
                written: file,
            };
            let allowed = crate::access::check(&full, ctx.base_dir, ctx.allow, &at)?;
            // Read where the check resolved it, named as the scene names it.
            let text = allowed
                .open(&at)
                .and_then(|f| crate::read::read_text_from(f, &allowed.path))
                .map_err(|e| match e {
                    SceneError::Io { message, .. } => SceneError::Io {
                        path: full.clone(),
                        message: format!(
                            "{message} (the `vm` file of {path} in {scene})",
                            scene = ctx.file
                        ),
                    },
                    SceneError::TooLarge { size, limit, .. } => SceneError::TooLarge {
                        file: full.display().to_string(),
                        size,
                        limit,
                    },
                    SceneError::Parse {
                        line,
                        column,
                        message,
                        ..
                    } => SceneError::Parse {
                        file: full.display().to_string(),
                        line,
                        column,
                        message,
                    },
                    other => other,
                })?;
            sdfray_shape::vm::parse(&text, &full.display().to_string())
        }
    }
    .map_err(err)?;
    match desc.color() {
        Some(rgb) => shape.color(v(rgb)).map_err(err),
        None => Ok(shape),
    }
}

/// Most bytes of a font file a `text` node reads.
pub const MAX_FONT_SIZE: u64 = 64 << 20;

/// The font file of the `text` node at `path`, checked like every file a
/// scene refers to.
fn read_font(ctx: &Ctx, path: &str, file: &str) -> Result<Vec<u8>, SceneError> {
    let (bytes, name) = read_referenced(ctx, path, file, "text", "font", MAX_FONT_SIZE)?;
    sdfray_shape::text::check_font(&bytes, &name).map_err(|source| SceneError::Shape {
        file: ctx.file.to_string(),
        node_path: path.to_string(),
        source,
    })?;
    Ok(bytes)
}

/// Most bytes of a picture an `image` node reads.
pub const MAX_IMAGE_FILE_SIZE: u64 = 64 << 20;

/// The PNG file of the `image` node at `path`, checked like every file a
/// scene refers to, and its name as errors give it.
fn read_image(ctx: &Ctx, path: &str, file: &str) -> Result<(Vec<u8>, String), SceneError> {
    read_referenced(ctx, path, file, "image", "picture", MAX_IMAGE_FILE_SIZE)
}

/// The bytes of `file`, which the `node` at `path` refers to (as its
/// `what`), checked like every file a scene refers to and read up to
/// `limit` bytes, and the file's name as errors give it.
fn read_referenced(
    ctx: &Ctx,
    path: &str,
    file: &str,
    node: &'static str,
    what: &str,
    limit: u64,
) -> Result<(Vec<u8>, String), SceneError> {
    use std::io::Read;
    let full = ctx.base_dir.join(file);
    let at = crate::access::Reference {
        file: ctx.file,
        node_path: path,
        node,
        written: file,
    };
    let allowed = crate::access::check(&full, ctx.base_dir, ctx.allow, &at)?;
    let io = |message: String| SceneError::Io {
        path: full.clone(),
        message: format!(
            "{message} (the {what} of {path} in {scene})",
            scene = ctx.file
        ),
    };
    let f = allowed.open(&at).map_err(|e| match e {
        SceneError::Io { message, .. } => io(message),
        other => other,
    })?;
    let size = f.metadata().map(|m| m.len()).unwrap_or(0);
    if size > limit {
        return Err(SceneError::TooLarge {
            file: full.display().to_string(),
            size,
            limit,
        });
    }
    let mut bytes = Vec::new();
    f.take(limit)
        .read_to_end(&mut bytes)
        .map_err(|e| io(format!("cannot read the file: {e}")))?;
    Ok((bytes, full.display().to_string()))
}

/// `op(op(op(s0, s1), s2), ...)`; `None` for no shapes.
fn fold(
    shapes: &[Shape],
    op: impl Fn(&Shape, &Shape) -> Result<Shape, ShapeError>,
) -> Result<Shape, ShapeError> {
    let Some((first, rest)) = shapes.split_first() else {
        return Err(ShapeError::InvalidStructure {
            node: "fold",
            reason: "needs at least one child".into(),
        });
    };
    rest.iter().try_fold(first.clone(), |acc, s| op(&acc, s))
}
