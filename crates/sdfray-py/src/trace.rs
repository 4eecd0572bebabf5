//! `trace`, camera rays and `render`: the tracers and the renderer over numpy.

use crate::arrays::{aligned, with_vectors, Points};
use crate::errors::{gpu_error, invalid, render_error, trace_error};
use crate::interrupt::interruptible;
use crate::options::{self, Value};
use crate::shape::NativeShape;
use glam::Vec3;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};
use sdfray_render::{Canvas, ColorMap, Quantity, Rendered};
use sdfray_trace::{Camera, Method, RayResult, Settings};

/// A Python value as an option [`Value`].
fn value(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Unset);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::Text(s.to_str()?.to_owned()));
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Value::Number(x));
    }
    if let Ok(list) = obj.cast::<PyList>() {
        if list.iter().all(|item| item.cast::<PyDict>().is_ok()) && !list.is_empty() {
            let mut lights = Vec::new();
            for (i, item) in list.iter().enumerate() {
                let d = item.cast::<PyDict>()?;
                let mut fields = Vec::new();
                for (k, v) in d.iter() {
                    let key: String = k.extract().map_err(|_| {
                        invalid(format!(
                            "`{name}[{i}]` has a key that is not a string: {}",
                            k.repr().map(|r| r.to_string()).unwrap_or_default()
                        ))
                    })?;
                    let v = value(&v, &format!("{name}[{i}].{key}"))?;
                    fields.push((key, v));
                }
                lights.push(fields);
            }
            return Ok(Value::Lights(lights));
        }
        if list.is_empty() && name == "lights" {
            return Ok(Value::Lights(vec![]));
        }
    }
    if let Ok(xs) = obj.extract::<Vec<f64>>() {
        return Ok(Value::Numbers(xs));
    }
    if obj.extract::<bool>().is_ok() {
        return Ok(Value::Bool(obj.extract()?));
    }
    Err(invalid(format!(
        "`{name}` has an unsupported value: {}",
        obj.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

/// Keyword parameters as `(name, value)` pairs, in the caller's order.
pub fn params(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, Value)>> {
    let mut out = Vec::new();
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let v = value(&v, &name)?;
            out.push((name, v));
        }
    }
    Ok(out)
}

/// The results of [`trace`]: t, iterations, evals, bound evals, outcome,
/// certified.
type Hits<'py> = (
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray1<bool>>,
);

fn columns<'py>(py: Python<'py>, rays: &[RayResult]) -> Hits<'py> {
    (
        PyArray1::from_iter(py, rays.iter().map(|r| r.t)),
        PyArray1::from_iter(py, rays.iter().map(|r| r.iterations)),
        PyArray1::from_iter(py, rays.iter().map(|r| r.evals)),
        PyArray1::from_iter(py, rays.iter().map(|r| r.bound_evals)),
        PyArray1::from_iter(py, rays.iter().map(|r| r.outcome as u8)),
        PyArray1::from_iter(py, rays.iter().map(|r| r.certified)),
    )
}

/// Traces rays (`(N, 3)` origins and unit directions) with the GIL released.
#[pyfunction]
#[pyo3(signature = (shape, origins, directions, **kwargs))]
pub fn trace<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    origins: &Bound<'py, PyAny>,
    directions: &Bound<'py, PyAny>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Hits<'py>> {
    let settings =
        options::trace_settings(shape.shape.lipschitz(), &params(kwargs)?).map_err(invalid)?;
    let origins = Points::extract(origins, "origins")?;
    let directions = Points::extract(directions, "directions")?;
    if origins.len() != directions.len() {
        return Err(invalid(format!(
            "origins has {} rows but directions has {}",
            origins.len(),
            directions.len()
        )));
    }
    let tape = shape.tape_detached(py)?;
    let result = with_vectors(&origins, |o| {
        with_vectors(&directions, |d| {
            interruptible(py, |stop| {
                sdfray_trace::trace_rays_watched(&tape, o, d, &[], &settings, stop)
            })
        })
    })???;
    Ok(columns(py, &result.map_err(trace_error)?))
}

/// A camera: perspective, or orthographic with a view `orthographic` world units tall.
fn camera(
    position: [f32; 3],
    look_at: [f32; 3],
    up: [f32; 3],
    fov: f32,
    orthographic: Option<f32>,
) -> Camera {
    Camera {
        position: Vec3::from(position),
        look_at: Vec3::from(look_at),
        up: Vec3::from(up),
        fov,
        projection: match orthographic {
            Some(height) => sdfray_trace::Projection::Orthographic { height },
            None => sdfray_trace::Projection::Perspective,
        },
    }
}

/// Origins and directions, `(N, 3)` float32 each.
type Rays<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>);

/// The primary rays of a camera, row by row from the top-left pixel.
#[pyfunction]
#[pyo3(signature = (position, look_at, up, fov, width, height, orthographic=None))]
#[allow(clippy::too_many_arguments)]
pub fn camera_rays<'py>(
    py: Python<'py>,
    position: [f32; 3],
    look_at: [f32; 3],
    up: [f32; 3],
    fov: f32,
    width: u32,
    height: u32,
    orthographic: Option<f32>,
) -> PyResult<Rays<'py>> {
    sdfray_render::check_size(width, height).map_err(render_error)?;
    let frame = camera(position, look_at, up, fov, orthographic)
        .frame(width, height)
        .map_err(|e| invalid(e.to_string()))?;
    let (origins, dirs) = py.detach(|| frame.rays());
    Ok((vec3_array(py, origins)?, vec3_array(py, dirs)?))
}

/// Reinterprets `Vec<T>` of `[U; K]`-like items as a flat `Vec<U>` without copying.
///
/// # Safety
/// `T` must have the size of `K` `U`s, the alignment of `U`, and no padding.
unsafe fn flatten<T, U, const K: usize>(v: Vec<T>) -> Vec<U> {
    const { assert!(std::mem::size_of::<T>() == K * std::mem::size_of::<U>()) };
    const { assert!(std::mem::align_of::<T>() == std::mem::align_of::<U>()) };
    let mut v = std::mem::ManuallyDrop::new(v);
    // SAFETY: per the function's contract; length and capacity scale by K.
    unsafe { Vec::from_raw_parts(v.as_mut_ptr().cast::<U>(), v.len() * K, v.capacity() * K) }
}

/// `(N, 3)` float32 from vectors, moving the buffer into numpy.
fn vec3_array<'py>(py: Python<'py>, v: Vec<Vec3>) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let n = v.len();
    // SAFETY: `Vec3` is `#[repr(C)]` of three f32.
    let flat: Vec<f32> = unsafe { flatten::<Vec3, f32, 3>(v) };
    PyArray1::from_vec(py, flat).reshape([n, 3])
}

fn grid3<'py, T: numpy::Element>(
    py: Python<'py>,
    flat: Vec<T>,
    h: usize,
    w: usize,
) -> PyResult<Bound<'py, PyArray3<T>>> {
    PyArray1::from_vec(py, flat).reshape([h, w, 3])
}

fn grid2<'py, T: numpy::Element>(
    py: Python<'py>,
    flat: Vec<T>,
    h: usize,
    w: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    PyArray1::from_vec(py, flat).reshape([h, w])
}

/// Renders `shape`; returns a dict of numpy arrays (`depth`, `normal`, `rgb`,
/// `iterations`, `evals`, `bound_evals`, `outcome`) and `stats` (JSON text).
/// `window` (x, y, width, height) renders only those pixels of the image.
/// `device` is `"cpu"` (the default) or `"gpu"`: the GPU traces (see
/// `sdfray_gpu::check_render` for what it refuses), the CPU shades.
#[pyfunction]
#[pyo3(signature = (shape, position, look_at, camera_up, fov, width, height, orthographic=None, window=None, device=None, **kwargs))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    position: [f32; 3],
    look_at: [f32; 3],
    // Not `up`: that keyword is the world's up axis, a render setting.
    camera_up: [f32; 3],
    fov: f32,
    width: u32,
    height: u32,
    orthographic: Option<f32>,
    window: Option<[u32; 4]>,
    device: Option<&str>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut opts =
        options::render_options(width, height, shape.shape.lipschitz(), &params(kwargs)?)
            .map_err(invalid)?;
    opts.window = window.map(|[x, y, width, height]| sdfray_render::Window {
        x,
        y,
        width,
        height,
    });
    let cam = camera(position, look_at, camera_up, fov, orthographic);
    let gpu = match device {
        None | Some("cpu") => None,
        Some("gpu") => {
            // What the GPU cannot do is said before looking for an adapter.
            sdfray_gpu::check_render(&shape.shape, &opts).map_err(gpu_error)?;
            Some(py.detach(crate::gpu::open).map_err(gpu_error)?)
        }
        Some(other) => {
            return Err(invalid(format!(
                "unknown device {other:?}: expected \"cpu\" or \"gpu\""
            )))
        }
    };
    let rendered = interruptible(py, |stop| match &gpu {
        Some(gpu) => {
            sdfray_render::render_with_tracer(&shape.shape, &cam, &opts, stop, gpu.as_ref())
        }
        None => sdfray_render::render_with_progress(&shape.shape, &cam, &opts, stop),
    })?
    .map_err(render_error)?;
    rendered_dict(py, rendered)
}

/// A 2D shape's field over the xy plane as a signed-distance colour map:
/// `rgb` `(H, W, 3)` uint8, `distance` `(H, W)` float32, the `view`
/// `(x0, y0, x1, y1)` it shows and the `band` spacing.
#[pyfunction]
#[pyo3(signature = (shape, width, height, bounds=None, colormap=None))]
pub fn render_2d<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    width: u32,
    height: u32,
    bounds: Option<[f32; 4]>,
    colormap: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let colors = colormap
        .map(sdfray_render::PlanarColors::from_name)
        .transpose()
        .map_err(invalid)?
        .unwrap_or_default();
    let view = bounds.map(|[x0, y0, x1, y1]| sdfray_render::PlanarView {
        min: glam::Vec2::new(x0, y0),
        max: glam::Vec2::new(x1, y1),
    });
    if let Some(v) = &view {
        v.validate().map_err(render_error)?;
    }
    let view = view.map(|v| v.with_aspect(width, height));
    let image = py
        .detach(|| sdfray_render::render_planar(&shape.shape, width, height, view, colors))
        .map_err(render_error)?;
    let (h, w) = (height as usize, width as usize);
    let rgb: Vec<u8> = image.canvas.pixels.iter().flatten().copied().collect();
    let out = PyDict::new(py);
    out.set_item("rgb", grid3(py, rgb, h, w)?)?;
    out.set_item("distance", grid2(py, image.distance, h, w)?)?;
    let v = image.view;
    out.set_item("view", (v.min.x, v.min.y, v.max.x, v.max.y))?;
    out.set_item("band", image.band)?;
    Ok(out)
}

/// Checks that `window` (x, y, width, height) of a `width × height` render
/// of `shape` with these parameters is one the renderer accepts (inside the
/// image, aligned to the tracer's tiles), without rendering anything.
#[pyfunction]
#[pyo3(signature = (shape, width, height, window, **kwargs))]
pub fn check_window(
    shape: &NativeShape,
    width: u32,
    height: u32,
    window: [u32; 4],
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    let opts = options::render_options(width, height, shape.shape.lipschitz(), &params(kwargs)?)
        .map_err(invalid)?;
    let [x, y, w, h] = window;
    sdfray_render::Window {
        x,
        y,
        width: w,
        height: h,
    }
    .check(width, height, opts.tile())
    .map_err(render_error)
}

/// The arrays of a render, moved into numpy.
pub fn rendered_dict(py: Python<'_>, r: Rendered) -> PyResult<Bound<'_, PyDict>> {
    let (h, w) = (r.height as usize, r.width as usize);
    let stats = serde_json::to_string(&r.stats).map_err(|e| invalid(e.to_string()))?;
    let rgb = py.detach(|| crate::convert::srgb8(&r.rgb));
    let out = PyDict::new(py);
    out.set_item("stats", stats)?;
    out.set_item("rgb", grid3(py, rgb, h, w)?)?;
    // SAFETY: `[f32; 3]` is three f32 without padding.
    let normal: Vec<f32> = unsafe { flatten::<[f32; 3], f32, 3>(r.normal) };
    out.set_item("normal", grid3(py, normal, h, w)?)?;
    out.set_item("depth", grid2(py, r.depth, h, w)?)?;
    out.set_item("iterations", grid2(py, r.iterations, h, w)?)?;
    out.set_item("evals", grid2(py, r.evals, h, w)?)?;
    out.set_item("bound_evals", grid2(py, r.bound_evals, h, w)?)?;
    out.set_item("outcome", grid2(py, r.outcome, h, w)?)?;
    out.set_item("coverage", grid2(py, r.coverage, h, w)?)?;
    Ok(out)
}

fn canvas(rgb: &numpy::PyReadonlyArray3<'_, u8>) -> PyResult<Canvas> {
    let shape = rgb.shape();
    if shape[2] != 3 {
        return Err(invalid("rgb must have shape (H, W, 3)"));
    }
    let data = rgb
        .as_slice()
        .map_err(|_| invalid("rgb must be a C-contiguous array"))?;
    Ok(Canvas {
        width: shape[1] as u32,
        height: shape[0] as u32,
        pixels: data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    })
}

/// Writes an `(H, W, 3)` uint8 sRGB image as PNG, atomically.
#[pyfunction]
pub fn write_png(
    py: Python<'_>,
    path: std::path::PathBuf,
    rgb: numpy::PyReadonlyArray3<'_, u8>,
) -> PyResult<()> {
    sdfray_render::output::check_png_path(&path).map_err(render_error)?;
    let c = canvas(&rgb)?;
    py.detach(|| sdfray_render::output::write_png(&path, &c))
        .map_err(render_error)
}

/// An `(H, W, 3)` uint8 sRGB image encoded as PNG bytes.
#[pyfunction]
pub fn encode_png<'py>(
    py: Python<'py>,
    rgb: numpy::PyReadonlyArray3<'py, u8>,
) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
    use image::ImageEncoder;
    let c = canvas(&rgb)?;
    let mut bytes = Vec::new();
    py.detach(|| {
        image::codecs::png::PngEncoder::new(&mut bytes).write_image(
            &c.as_bytes(),
            c.width,
            c.height,
            image::ExtendedColorType::Rgb8,
        )
    })
    .map_err(|e| invalid(format!("cannot encode PNG: {e}")))?;
    Ok(pyo3::types::PyBytes::new(py, &bytes))
}

/// Writes `(H, W)` float32 depth as `.npy` or `.exr` (by the extension).
#[pyfunction]
pub fn write_depth(
    py: Python<'_>,
    path: std::path::PathBuf,
    depth: Bound<'_, PyArray2<f32>>,
) -> PyResult<()> {
    let depth = aligned(depth, "depth")?;
    let (h, w) = (depth.shape()[0] as u32, depth.shape()[1] as u32);
    let data = depth
        .as_slice()
        .map_err(|_| invalid("depth must be a C-contiguous array"))?;
    py.detach(|| sdfray_render::output::write_depth(&path, w, h, data))
        .map_err(render_error)
}

/// Writes a heatmap of per-pixel counts with its labelled colour bar as PNG.
#[pyfunction]
pub fn write_steps_map(
    py: Python<'_>,
    path: std::path::PathBuf,
    counts: Bound<'_, PyArray2<u32>>,
    quantity: &str,
    colormap: &str,
) -> PyResult<()> {
    let counts = aligned(counts, "counts")?;
    sdfray_render::output::check_png_path(&path).map_err(render_error)?;
    let quantity = Quantity::from_name(quantity).ok_or_else(|| {
        invalid(format!(
            "unknown quantity `{quantity}`: expected one of {}",
            Quantity::ALL.map(Quantity::name).join(", ")
        ))
    })?;
    let map = ColorMap::from_name(colormap).ok_or_else(|| {
        invalid(format!(
            "unknown colour map `{colormap}`: expected one of {}",
            ColorMap::ALL.map(ColorMap::name).join(", ")
        ))
    })?;
    let (h, w) = (counts.shape()[0] as u32, counts.shape()[1] as u32);
    let data = counts
        .as_slice()
        .map_err(|_| invalid("counts must be a C-contiguous array"))?;
    py.detach(|| {
        let max = data.iter().copied().max().unwrap_or(0).max(1) as f64;
        let heat = Canvas {
            width: w,
            height: h,
            pixels: data
                .iter()
                .map(|&v| map.eval_u8((v as f64 / max) as f32))
                .collect(),
        };
        let image = sdfray_render::with_color_bar(&heat, quantity.name(), 0.0, max, map);
        sdfray_render::output::write_png(&path, &image)
    })
    .map_err(render_error)
}

use numpy::PyUntypedArrayMethods;

/// Why `method` (the default when `None`) cannot be conservative on the
/// shape's field with the user's `lipschitz`, or `None` when it can
/// (`sdfray_trace::Settings::conservative_warning`).
#[pyfunction]
#[pyo3(signature = (shape, method=None, lipschitz=None))]
pub fn conservative_warning(
    shape: &NativeShape,
    method: Option<&str>,
    lipschitz: Option<f32>,
) -> PyResult<Option<String>> {
    let own = shape.shape.lipschitz();
    let method = match method {
        Some(name) => Method::from_name(name).map_err(|e| invalid(e.to_string()))?,
        None => Method::default_for(own, lipschitz),
    };
    let settings = Settings {
        method,
        lipschitz,
        ..Settings::default()
    };
    Ok(settings.conservative_warning(own))
}
