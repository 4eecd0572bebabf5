//! The native shape handle and its constructors.
//!
//! `NativeShape` wraps an immutable [`Shape`] and compiles its [`Tape`] once,
//! on first use. Arguments arrive already normalized by `sdfray/_shapes.py`
//! (floats and 3-tuples); everything is validated by `sdfray-shape`, whose
//! errors become `InvalidParameterError` / `ShapeError`.

use crate::arrays::aligned;
use crate::errors::{invalid, scene_error, shape_error};
use glam::Vec3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use sdfray_shape::{Ease, Falloff, Shape, ShapeError, Skeleton};
use sdfray_tape::Tape;
use std::sync::OnceLock;

/// A shape graph node (immutable; shared, never copied).
#[pyclass(frozen, module = "sdfray._native", name = "NativeShape")]
pub struct NativeShape {
    pub shape: Shape,
    tape: OnceLock<Result<Tape, ShapeError>>,
}

impl NativeShape {
    pub fn new(shape: Shape) -> NativeShape {
        NativeShape {
            shape,
            tape: OnceLock::new(),
        }
    }

    /// The compiled tape (compiled on first use, then shared).
    pub fn tape(&self) -> Result<Tape, ShapeError> {
        self.tape.get_or_init(|| Tape::new(&self.shape)).clone()
    }

    /// The tape, compiling with the GIL released.
    pub fn tape_detached(&self, py: Python<'_>) -> PyResult<Tape> {
        py.detach(|| self.tape()).map_err(|e| shape_error(e, None))
    }
}

type Made = PyResult<NativeShape>;

fn made(r: Result<Shape, ShapeError>) -> Made {
    r.map(NativeShape::new).map_err(|e| shape_error(e, None))
}

fn v(a: [f32; 3]) -> Vec3 {
    Vec3::from(a)
}

/// The easing curve of a name, or `InvalidParameterError` listing the names.
fn ease_named(name: &str) -> PyResult<Ease> {
    Ease::from_name(name).ok_or_else(|| {
        invalid(format!(
            "unknown ease {:?}: one of {}",
            sdfray_shape::excerpt(name),
            ease_names().join(", ")
        ))
    })
}

/// The names of the easing curves (fogleman/sdf's `ease` module's).
#[pyfunction]
pub fn ease_names() -> Vec<String> {
    Ease::all().into_iter().map(Ease::name).collect()
}

/// `e(t)` at each `t` (clamped to `[0, 1]`).
#[pyfunction]
pub fn ease_eval(name: &str, t: Vec<f64>) -> PyResult<Vec<f64>> {
    let e = ease_named(name)?;
    Ok(t.into_iter().map(|t| e.eval(t.clamp(0.0, 1.0))).collect())
}

/// `(slope min, slope max, value min, value max)` over `[0, 1]`.
#[pyfunction]
pub fn ease_ranges(name: &str) -> PyResult<(f32, f32, f32, f32)> {
    let e = ease_named(name)?;
    let (a, b) = e.slope_range();
    let (c, d) = e.value_range();
    Ok((a, b, c, d))
}

#[pymethods]
impl NativeShape {
    /// `"exact"`, `"bound"` or `"field"`.
    #[getter]
    fn exactness(&self) -> &'static str {
        self.shape.exactness().name()
    }

    /// A global Lipschitz bound (`inf` when unknown).
    fn lipschitz(&self) -> f32 {
        self.shape.lipschitz()
    }

    /// The bounding box as `((min x, y, z), (max x, y, z))`.
    #[getter]
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let b = self.shape.bounds();
        (b.min.to_array(), b.max.to_array())
    }

    /// The field as `.vm` clauses (`sdfray_tape::vm`).
    fn to_vm(&self, py: Python<'_>) -> PyResult<String> {
        let tape = self.tape_detached(py)?;
        sdfray_tape::vm::write(&tape, &format!("a {} shape", self.shape.kind()))
            .map_err(|e| shape_error(e, None))
    }

    /// The node's kind (`"sphere"`, `"union"`, ...).
    #[getter]
    fn kind(&self) -> &'static str {
        self.shape.kind()
    }

    /// Distinct nodes of the graph.
    #[getter]
    fn node_count(&self) -> usize {
        self.shape.node_count()
    }

    /// Instructions of the compiled tape.
    fn tape_len(&self, py: Python<'_>) -> PyResult<usize> {
        Ok(self.tape_detached(py)?.len())
    }

    /// Whether two handles are the same node.
    fn same(&self, other: &NativeShape) -> bool {
        self.shape == other.shape
    }

    fn union(&self, others: Vec<PyRef<'_, NativeShape>>, k: f32) -> Made {
        let mut children = vec![self.shape.clone()];
        children.extend(others.iter().map(|o| o.shape.clone()));
        made(Shape::union_all(children, k))
    }
    fn intersection(&self, other: &NativeShape, k: f32) -> Made {
        made(self.shape.intersection(&other.shape, k))
    }
    fn difference(&self, other: &NativeShape, k: f32) -> Made {
        made(self.shape.difference(&other.shape, k))
    }
    fn round(&self, radius: f32) -> Made {
        made(self.shape.round(radius))
    }
    fn extrude(&self, height: f32) -> Made {
        made(self.shape.extrude(height))
    }
    fn revolve(&self, offset: f32) -> Made {
        made(self.shape.revolve(offset))
    }
    #[getter]
    fn planar(&self) -> bool {
        self.shape.is_planar()
    }
    fn erode(&self, radius: f32) -> Made {
        made(self.shape.erode(radius))
    }
    fn dilate(&self, radius: f32) -> Made {
        made(self.shape.dilate(radius))
    }
    fn orient(&self, axis: [f32; 3]) -> Made {
        made(self.shape.orient(v(axis)))
    }
    fn circular_array(&self, count: u32, offset: f32) -> Made {
        made(self.shape.circular_array(count, offset))
    }
    fn onion(&self, thickness: f32) -> Made {
        made(self.shape.onion(thickness))
    }
    fn elongate(&self, amount: [f32; 3]) -> Made {
        made(self.shape.elongate(v(amount)))
    }
    fn translate(&self, offset: [f32; 3]) -> Made {
        made(self.shape.translate(v(offset)))
    }
    fn rotate(&self, axis: [f32; 3], degrees: f32) -> Made {
        made(self.shape.rotate(v(axis), degrees))
    }
    fn rotate_euler(&self, degrees: [f32; 3]) -> Made {
        made(self.shape.rotate_euler(v(degrees)))
    }
    fn scale(&self, factor: [f32; 3]) -> Made {
        made(self.shape.scale_xyz(v(factor)))
    }
    fn mirror(&self, x: bool, y: bool, z: bool) -> NativeShape {
        NativeShape::new(self.shape.mirror(x, y, z))
    }
    #[pyo3(signature = (period, count=None, padding=0))]
    fn repeat(&self, period: [f32; 3], count: Option<[u32; 3]>, padding: u32) -> Made {
        made(self.shape.repeat_padded(v(period), count, padding))
    }
    fn twist(&self, rate: f32) -> Made {
        made(self.shape.twist(rate))
    }
    fn bend(&self, rate: f32) -> Made {
        made(self.shape.bend(rate))
    }
    fn taper(&self, rate: f32) -> Made {
        made(self.shape.taper(rate))
    }
    #[pyo3(signature = (by, amplitude, lipschitz=None))]
    fn displace(&self, by: &NativeShape, amplitude: f32, lipschitz: Option<f32>) -> Made {
        made(self.shape.displace(&by.shape, amplitude, lipschitz))
    }
    fn bend_linear(&self, p0: [f32; 3], p1: [f32; 3], by: [f32; 3], ease: &str) -> Made {
        made(
            self.shape
                .bend_linear(v(p0), v(p1), v(by), ease_named(ease)?),
        )
    }
    fn bend_radial(&self, r0: f32, r1: f32, dz: f32, ease: &str) -> Made {
        made(self.shape.bend_radial(r0, r1, dz, ease_named(ease)?))
    }
    fn wrap_around(&self, x0: f32, x1: f32, r: Option<f32>, ease: &str) -> Made {
        made(self.shape.wrap_around(x0, x1, r, ease_named(ease)?))
    }
    fn transition_linear(
        &self,
        other: &NativeShape,
        p0: [f32; 3],
        p1: [f32; 3],
        ease: &str,
    ) -> Made {
        made(Shape::transition_linear(
            &self.shape,
            &other.shape,
            v(p0),
            v(p1),
            ease_named(ease)?,
        ))
    }
    fn transition_radial(&self, other: &NativeShape, r0: f32, r1: f32, ease: &str) -> Made {
        made(Shape::transition_radial(
            &self.shape,
            &other.shape,
            r0,
            r1,
            ease_named(ease)?,
        ))
    }
    fn color(&self, rgb: [f32; 3]) -> Made {
        made(self.shape.color(v(rgb)))
    }

    fn __repr__(&self) -> String {
        format!("<NativeShape {}>", self.shape.kind())
    }
}

#[pyfunction]
pub fn sphere(radius: f32) -> Made {
    made(Shape::sphere(radius))
}
#[pyfunction(name = "box")]
pub fn box_(size: [f32; 3]) -> Made {
    made(Shape::cube(v(size)))
}
#[pyfunction]
pub fn round_box(size: [f32; 3], radius: f32) -> Made {
    made(Shape::round_box(v(size), radius))
}
#[pyfunction]
pub fn torus(major: f32, minor: f32) -> Made {
    made(Shape::torus(major, minor))
}
#[pyfunction]
pub fn capped_torus(major: f32, minor: f32, angle: f32) -> Made {
    made(Shape::capped_torus(major, minor, angle))
}
#[pyfunction]
pub fn capsule(a: [f32; 3], b: [f32; 3], radius: f32) -> Made {
    made(Shape::capsule(v(a), v(b), radius))
}
#[pyfunction]
pub fn infinite_cylinder(radius: f32) -> Made {
    made(Shape::infinite_cylinder(radius))
}
#[pyfunction]
pub fn rectangle(size: [f32; 2]) -> Made {
    made(Shape::rectangle(size.into()))
}
#[pyfunction]
pub fn polygon(points: Vec<[f32; 2]>) -> Made {
    made(Shape::polygon(points.into_iter().map(Into::into).collect()))
}
#[pyfunction]
pub fn outline(loops: Vec<Vec<[f32; 2]>>) -> Made {
    made(Shape::outline(
        loops
            .into_iter()
            .map(|l| l.into_iter().map(Into::into).collect())
            .collect(),
    ))
}
#[pyfunction]
#[pyo3(signature = (string, font, size, tolerance))]
pub fn text(
    string: &str,
    font: Option<std::path::PathBuf>,
    size: f32,
    tolerance: Option<f32>,
) -> Made {
    let bytes = match font {
        Some(path) => Some(sdfray_shape::text::read_font(&path).map_err(|e| shape_error(e, None))?),
        None => None,
    };
    made(Shape::text(string, bytes.as_deref(), size, tolerance))
}
#[pyfunction]
pub fn rounded_x(width: f32, radius: f32) -> Made {
    made(Shape::rounded_x(width, radius))
}
#[pyfunction]
pub fn vesica(radius: f32, distance: f32) -> Made {
    made(Shape::vesica(radius, distance))
}
#[pyfunction]
pub fn rounded_rectangle(size: [f32; 2], radii: [f32; 4]) -> Made {
    made(Shape::rounded_rectangle(glam::Vec2::from(size), radii))
}
#[pyfunction]
pub fn pie(radius: f32, angle: f32) -> Made {
    made(Shape::pie(radius, angle))
}
#[pyfunction]
pub fn arc(radius: f32, thickness: f32, angle: f32) -> Made {
    made(Shape::arc(radius, thickness, angle))
}
#[pyfunction]
pub fn moon(radius: f32, cut: f32, distance: f32) -> Made {
    made(Shape::moon(radius, cut, distance))
}
#[pyfunction]
pub fn heart(height: f32) -> Made {
    made(Shape::heart(height))
}
#[pyfunction]
pub fn egg(bottom: f32, top: f32) -> Made {
    made(Shape::egg(bottom, top))
}
#[pyfunction]
pub fn horseshoe(radius: f32, angle: f32, length: f32, thickness: f32) -> Made {
    made(Shape::horseshoe(radius, angle, length, thickness))
}
#[pyfunction]
pub fn rounded_cross(width: f32, height: f32) -> Made {
    made(Shape::rounded_cross(width, height))
}
#[pyfunction]
pub fn hexagram(radius: f32) -> Made {
    made(Shape::hexagram(radius))
}
#[pyfunction]
pub fn quadratic_bezier(a: [f32; 2], b: [f32; 2], c: [f32; 2], thickness: f32) -> Made {
    made(Shape::quadratic_bezier(
        glam::Vec2::from(a),
        glam::Vec2::from(b),
        glam::Vec2::from(c),
        thickness,
    ))
}
#[pyfunction]
pub fn cubic_bezier(a: [f32; 2], b: [f32; 2], c: [f32; 2], d: [f32; 2], thickness: f32) -> Made {
    made(Shape::cubic_bezier(
        glam::Vec2::from(a),
        glam::Vec2::from(b),
        glam::Vec2::from(c),
        glam::Vec2::from(d),
        thickness,
    ))
}
#[pyfunction]
pub fn ellipse(radii: [f32; 2]) -> Made {
    made(Shape::ellipse(glam::Vec2::from(radii)))
}
#[pyfunction]
pub fn parabola(k: f32) -> Made {
    made(Shape::parabola(k))
}
#[pyfunction]
pub fn parabola_segment(width: f32, height: f32) -> Made {
    made(Shape::parabola_segment(width, height))
}
#[pyfunction]
pub fn regular_polygon(sides: u32, radius: f32) -> Made {
    made(Shape::regular_polygon(sides, radius))
}
#[pyfunction]
pub fn star(points: u32, outer: f32, inner: f32) -> Made {
    made(Shape::star(points, outer, inner))
}
#[pyfunction]
pub fn cross(length: f32, thickness: f32) -> Made {
    made(Shape::cross(length, thickness))
}
#[pyfunction]
pub fn trapezoid(bottom: f32, top: f32, height: f32) -> Made {
    made(Shape::trapezoid(bottom, top, height))
}
#[pyfunction]
pub fn parallelogram(width: f32, height: f32, skew: f32) -> Made {
    made(Shape::parallelogram(width, height, skew))
}
#[pyfunction]
pub fn line(normal: [f32; 2], point: [f32; 2]) -> Made {
    made(Shape::line(
        glam::Vec2::from(normal),
        glam::Vec2::from(point),
    ))
}
#[pyfunction]
#[pyo3(signature = (path, width, height, threshold, invert))]
pub fn image(
    py: Python<'_>,
    path: std::path::PathBuf,
    width: Option<f32>,
    height: Option<f32>,
    threshold: f32,
    invert: bool,
) -> Made {
    use sdfray_shape::image::ImageField;
    let size = image_size(width, height).map_err(|e| shape_error(e, None))?;
    made(
        py.detach(|| ImageField::read(&path, size, threshold, invert))
            .map(Shape::image),
    )
}
/// `image_size` of Python's `width=` / `height=` (one of them, or neither:
/// height 1).
fn image_size(
    width: Option<f32>,
    height: Option<f32>,
) -> Result<sdfray_shape::image::ImageSize, ShapeError> {
    use sdfray_shape::image::ImageSize;
    match (width, height) {
        (Some(w), None) => Ok(ImageSize::Width(w)),
        (None, Some(h)) => Ok(ImageSize::Height(h)),
        (None, None) => Ok(ImageSize::Height(1.0)),
        (Some(_), Some(_)) => Err(ShapeError::InvalidStructure {
            node: "image",
            reason: "give width or height, not both (pixels are square: the other follows from the picture)".into(),
        }),
    }
}
/// A mask from a `(rows, columns)` float32 array of brightness, 0 to 1
/// (`sdfray/_shapes.py` turns bool, integer and float arrays into one).
#[pyfunction]
#[pyo3(signature = (brightness, width, height, threshold, invert))]
pub fn image_array(
    py: Python<'_>,
    brightness: numpy::PyReadonlyArray2<'_, f32>,
    width: Option<f32>,
    height: Option<f32>,
    threshold: f32,
    invert: bool,
) -> Made {
    use numpy::PyUntypedArrayMethods;
    let size = image_size(width, height).map_err(|e| shape_error(e, None))?;
    let shape = brightness.shape();
    let (rows, columns) = (shape[0], shape[1]);
    let (Ok(rows), Ok(columns)) = (u32::try_from(rows), u32::try_from(columns)) else {
        return Err(invalid(format!(
            "image: an array of {rows} × {columns} pixels is too large"
        )));
    };
    let values = brightness
        .as_slice()
        .map_err(|_| invalid("image: the array must be C-contiguous".to_string()))?;
    made(py.detach(|| {
        sdfray_shape::image::ImageField::from_brightness(
            values,
            columns,
            rows,
            size,
            threshold,
            invert,
            "the array",
        )
        .map(Shape::image)
    }))
}
#[pyfunction]
pub fn slab(lo: [Option<f32>; 3], hi: [Option<f32>; 3], k: f32) -> Made {
    made(Shape::slab(lo, hi, k))
}
#[pyfunction]
pub fn cylinder(radius: f32, height: f32) -> Made {
    made(Shape::cylinder(radius, height))
}
#[pyfunction]
pub fn cone(height: f32, bottom: f32, top: f32) -> Made {
    made(Shape::cone(height, bottom, top))
}
#[pyfunction]
pub fn plane(normal: [f32; 3], offset: f32) -> Made {
    made(Shape::plane(v(normal), offset))
}
#[pyfunction]
pub fn ellipsoid(radii: [f32; 3]) -> Made {
    made(Shape::ellipsoid(v(radii)))
}
#[pyfunction]
pub fn octahedron(size: f32) -> Made {
    made(Shape::octahedron(size))
}
#[pyfunction]
pub fn hex_prism(radius: f32, height: f32) -> Made {
    made(Shape::hex_prism(radius, height))
}
#[pyfunction]
pub fn tri_prism(radius: f32, height: f32) -> Made {
    made(Shape::tri_prism(radius, height))
}

/// An implicit expression over x, y, z.
#[pyfunction]
pub fn expr(py: Python<'_>, text: &str) -> Made {
    made(py.detach(|| sdfray_shape::expr::parse(text)))
}

/// A shape from Matt Keeter's `.vm` text format, read and parsed with the GIL
/// released, under the limits of a scene file's `vm` node: a regular file of
/// at most [`sdfray_scene::MAX_FILE_SIZE`] bytes and
/// [`sdfray_shape::vm::MAX_CLAUSES`] clauses.
#[pyfunction]
pub fn load_vm(py: Python<'_>, path: std::path::PathBuf) -> Made {
    let source = path.display().to_string();
    let read = py.detach(|| {
        sdfray_scene::read_vm_text(&path)
            .map(|text| sdfray_shape::vm::parse(&text, &source).map(NativeShape::new))
    });
    read.map_err(scene_error)?.map_err(|e| shape_error(e, None))
}

/// Soft objects: skeleton `i` runs from `a[i]` to `b[i]` (a point when they
/// are equal) with `radius[i]` and `energy[i]`.
#[pyfunction]
pub fn blobs(
    py: Python<'_>,
    a: Bound<'_, PyArray2<f32>>,
    b: Bound<'_, PyArray2<f32>>,
    radius: Bound<'_, PyArray1<f32>>,
    energy: Bound<'_, PyArray1<f32>>,
    falloff: &str,
    threshold: f32,
) -> Made {
    let a = aligned(a, "points")?;
    let b = aligned(b, "segments")?;
    let radius = aligned(radius, "radius")?;
    let energy = aligned(energy, "energy")?;
    let falloff = Falloff::from_name(falloff).ok_or_else(|| {
        invalid(format!(
            "blobs: unknown falloff `{falloff}`: expected one of {}",
            Falloff::ALL.map(Falloff::name).join(", ")
        ))
    })?;
    let a = a.as_array();
    let b = b.as_array();
    let radius = radius.as_array();
    let energy = energy.as_array();
    let n = a.nrows();
    if a.ncols() != 3 || b.ncols() != 3 || b.nrows() != n || radius.len() != n || energy.len() != n
    {
        return Err(invalid(
            "blobs: a and b must be (N, 3) arrays, radius and energy (N,) arrays",
        ));
    }
    let skeletons: Vec<Skeleton> = (0..n)
        .map(|i| Skeleton {
            a: Vec3::new(a[[i, 0]], a[[i, 1]], a[[i, 2]]),
            b: Vec3::new(b[[i, 0]], b[[i, 1]], b[[i, 2]]),
            radius: radius[i],
            energy: energy[i],
        })
        .collect();
    made(py.detach(|| Shape::blobs(skeletons, falloff, threshold)))
}

/// The graphs of `shapes` as bytes, each shared node once (what a shape is
/// pickled as); [`decode_shapes`] reads them back, bit for bit.
#[pyfunction]
pub fn encode_shapes<'py>(
    py: Python<'py>,
    shapes: Vec<PyRef<'py, NativeShape>>,
) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
    let roots: Vec<Shape> = shapes.iter().map(|s| s.shape.clone()).collect();
    let bytes = py
        .detach(|| sdfray_shape::wire::encode_all(&roots))
        .map_err(|e| shape_error(e, None))?;
    Ok(pyo3::types::PyBytes::new(py, &bytes))
}

/// The graphs that [`encode_shapes`] wrote, in order.
#[pyfunction]
pub fn decode_shapes(py: Python<'_>, data: &[u8]) -> PyResult<Vec<NativeShape>> {
    let grids = |bytes: &[u8]| -> Result<std::sync::Arc<dyn sdfray_shape::GridField>, String> {
        sdfray_grid::GridMips::from_bytes(bytes, "pickled grid")
            .map(|g| std::sync::Arc::new(g) as std::sync::Arc<dyn sdfray_shape::GridField>)
            .map_err(|e| e.to_string())
    };
    let roots = py
        .detach(|| sdfray_shape::wire::decode_all_with(data, &grids))
        .map_err(|e| shape_error(e, None))?;
    Ok(roots.into_iter().map(NativeShape::new).collect())
}
