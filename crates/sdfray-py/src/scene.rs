//! Scene files: loading into Python values, writing descriptions back.

use crate::errors::{render_error, scene_error};
use crate::options::{self, Value};
use crate::shape::NativeShape;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sdfray_scene::{Format, SceneError, SceneFile, ShapeDesc};
use std::path::PathBuf;

fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Unset => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(x) if x.fract() == 0.0 && x.abs() < 1e15 => {
            (*x as i64).into_pyobject(py)?.into_any()
        }
        Value::Number(x) => x.into_pyobject(py)?.into_any(),
        Value::Text(s) => s.into_pyobject(py)?.into_any(),
        Value::Numbers(xs) => pyo3::types::PyTuple::new(py, xs)?.into_any(),
        Value::Lights(list) => {
            let out = PyList::empty(py);
            for fields in list {
                let d = PyDict::new(py);
                for (k, v) in fields {
                    d.set_item(k, to_py(py, v)?)?;
                }
                out.append(d)?;
            }
            out.into_any()
        }
    })
}

/// Loads a `.json` or `.toml` scene: a dict with `shape`, `camera`,
/// `lights`, `settings`, `description` (the file as JSON text) and `file`.
/// The files it refers to must lie under its folder or one of `allow_paths`.
#[pyfunction]
#[pyo3(signature = (path, allow_paths = Vec::new()))]
pub fn load_scene(
    py: Python<'_>,
    path: PathBuf,
    allow_paths: Vec<PathBuf>,
) -> PyResult<Bound<'_, PyDict>> {
    let scene = py
        .detach(|| sdfray_scene::load_allowing(&path, &allow_paths))
        .map_err(scene_error)?;
    let out = PyDict::new(py);
    out.set_item("shape", NativeShape::new(scene.shape.clone()))?;
    let camera = PyDict::new(py);
    let v = |a: [f32; 3]| a.map(options::decimal);
    camera.set_item("position", v(scene.camera.position))?;
    camera.set_item("look_at", v(scene.camera.look_at))?;
    camera.set_item("up", v(scene.camera.up_vector()))?;
    camera.set_item("fov", options::decimal(scene.camera.fov))?;
    let orthographic = match scene.camera.projection() {
        Ok(sdfray_trace::Projection::Orthographic { height }) => Some(options::decimal(height)),
        _ => None,
    };
    camera.set_item("height", orthographic)?;
    out.set_item("camera", camera)?;
    out.set_item("lights", to_py(py, &options::scene_lights(&scene))?)?;
    let settings = PyDict::new(py);
    for (k, v) in options::scene_params(&scene.render) {
        settings.set_item(k, to_py(py, &v)?)?;
    }
    out.set_item("settings", settings)?;
    let json = scene.description.to_json_string().map_err(scene_error)?;
    out.set_item("description", json)?;
    out.set_item("file", scene.file)?;
    Ok(out)
}

/// The description of a shape graph as JSON text (a `shape` entry of a scene
/// file); errors name `file`, the scene file it is meant for, and the node.
#[pyfunction]
pub fn describe_shape(py: Python<'_>, shape: &NativeShape, file: &str) -> PyResult<String> {
    let shape = shape.shape.clone();
    py.detach(|| {
        let desc = ShapeDesc::describe_named(&shape, file)?;
        serde_json::to_string(&desc).map_err(|e| SceneError::Serialize {
            format: "JSON",
            message: e.to_string(),
        })
    })
    .map_err(scene_error)
}

/// Writes a scene description (JSON text, checked against the schema) to
/// `path` as JSON or TOML by its extension, atomically.
#[pyfunction]
pub fn write_scene(py: Python<'_>, description: &str, path: PathBuf) -> PyResult<()> {
    let format = Format::from_path(&path)
        .ok_or_else(|| scene_error(SceneError::UnknownFormat { path: path.clone() }))?;
    let scene =
        SceneFile::parse_named(description, Format::Json, "<description>").map_err(scene_error)?;
    let text = scene.to_string_as(format).map_err(scene_error)?;
    write_text(py, path, &text)
}

/// Writes `text` to `path` atomically: a temporary file in the same folder,
/// renamed into place, so an error leaves no file or the old one.
#[pyfunction]
pub fn write_text(py: Python<'_>, path: PathBuf, text: &str) -> PyResult<()> {
    py.detach(|| {
        sdfray_render::output::write_atomically(&path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
                .map_err(|e| sdfray_render::RenderError::Io {
                    path: path.clone(),
                    message: e.to_string(),
                })
        })
    })
    .map_err(render_error)
}

/// Every render setting as `(name, kind, traces)`: its scene key and
/// keyword, what it holds (`"count"`, `"number"`, `"flag"`, `"text"`,
/// `"counts"`, `"rgb"`) and whether `trace` takes it (else only `render`).
#[pyfunction]
pub fn settings() -> Vec<(&'static str, &'static str, bool)> {
    sdfray_scene::SETTINGS
        .iter()
        .map(|s| (s.name, s.kind.name(), s.traces))
        .collect()
}
