//! Rust errors as the Python exceptions of `sdfray._errors`.
//!
//! Each Rust error kind has its own Python class under `sdfray.Error`; the
//! classes are defined in Python (they need multiple inheritance, e.g.
//! `InvalidParameterError(Error, ValueError)`) and looked up here when an
//! error is raised. Structured fields (file, line, column, node, parameter)
//! become attributes of the exception.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use sdfray_render::RenderError;
use sdfray_scene::SceneError;
use sdfray_shape::ShapeError;
use sdfray_trace::TraceError;

/// An attribute value of an exception.
pub enum Attr {
    Str(String),
    Int(usize),
    Float(f64),
}

/// An exception of class `class` (a name in `sdfray._errors`) with `message`
/// and attributes.
pub fn raise(class: &str, message: String, attrs: Vec<(&'static str, Attr)>) -> PyErr {
    Python::attach(|py| {
        let build = || -> PyResult<PyErr> {
            let module = py.import("sdfray._errors")?;
            let exc = module.getattr(class)?.call1((message.clone(),))?;
            for (name, value) in attrs.iter() {
                match value {
                    Attr::Str(s) => exc.setattr(*name, PyString::new(py, s))?,
                    Attr::Int(i) => exc.setattr(*name, *i)?,
                    Attr::Float(x) => exc.setattr(*name, *x)?,
                }
            }
            Ok(PyErr::from_value(exc))
        };
        build().unwrap_or_else(|_| PyValueError::new_err(message.clone()))
    })
}

/// An [`InvalidParameterError`](raise) with a message only.
pub fn invalid(message: impl Into<String>) -> PyErr {
    raise("InvalidParameterError", message.into(), vec![])
}

/// A shape error; `context` (a file and node path) is prepended to the message.
pub fn shape_error(e: ShapeError, context: Option<String>) -> PyErr {
    let message = match &context {
        Some(c) => format!("{c}: {e}"),
        None => e.to_string(),
    };
    match e {
        ShapeError::InvalidParameter {
            node, param, value, ..
        } => raise(
            "InvalidParameterError",
            message,
            vec![
                ("node", Attr::Str(node.into())),
                ("param", Attr::Str(param.into())),
                ("value", Attr::Float(value)),
            ],
        ),
        ShapeError::Parse {
            location,
            message: m,
        } => raise(
            "ParseError",
            message,
            vec![
                ("file", Attr::Str(location.source)),
                ("line", Attr::Int(location.line)),
                ("column", Attr::Int(location.column)),
                ("reason", Attr::Str(m)),
            ],
        ),
        ShapeError::InvalidStructure { node, .. } => raise(
            "ShapeError",
            message,
            vec![("node", Attr::Str(node.into()))],
        ),
        ShapeError::TooLarge { .. } => raise("ShapeError", message, vec![]),
    }
}

/// A scene error as its class: parse errors with file, line and column.
pub fn scene_error(e: SceneError) -> PyErr {
    let message = e.to_string();
    match e {
        SceneError::Io { path, .. } => raise(
            "SdfIOError",
            message,
            vec![("path", Attr::Str(path.display().to_string()))],
        ),
        SceneError::Parse {
            file,
            line,
            column,
            message: m,
        } => raise(
            "SceneParseError",
            message,
            vec![
                ("file", Attr::Str(file)),
                ("line", Attr::Int(line)),
                ("column", Attr::Int(column)),
                ("reason", Attr::Str(m)),
            ],
        ),
        SceneError::Shape {
            file,
            node_path,
            source,
        } => shape_error(source, Some(format!("{file}: {node_path}"))),
        SceneError::Invalid { file, path, .. } => raise(
            "SceneError",
            message,
            vec![("file", Attr::Str(file)), ("node_path", Attr::Str(path))],
        ),
        SceneError::Refused {
            file,
            node_path,
            resolved,
            ..
        } => raise(
            "SceneError",
            message,
            vec![
                ("file", Attr::Str(file)),
                ("node_path", Attr::Str(node_path)),
                ("node", Attr::Str("vm".into())),
                ("path", Attr::Str(resolved.display().to_string())),
            ],
        ),
        SceneError::UnknownFormat { path } => raise(
            "SceneError",
            message,
            vec![("file", Attr::Str(path.display().to_string()))],
        ),
        SceneError::TooLarge { file, .. } => {
            raise("SceneError", message, vec![("file", Attr::Str(file))])
        }
        SceneError::Unwritable {
            file,
            node_path,
            node,
            ..
        } => raise(
            "SceneError",
            message,
            vec![
                ("file", Attr::Str(file)),
                ("node_path", Attr::Str(node_path)),
                ("node", Attr::Str(node.into())),
            ],
        ),
        SceneError::Serialize { .. } => raise("SceneError", message, vec![]),
    }
}

/// Tracer errors are all parameter errors.
pub fn trace_error(e: TraceError) -> PyErr {
    invalid(e.to_string())
}

/// A render error as its class.
pub fn render_error(e: RenderError) -> PyErr {
    match e {
        RenderError::Shape(s) => shape_error(s, None),
        RenderError::Io { ref path, .. } => {
            let path = path.display().to_string();
            raise("SdfIOError", e.to_string(), vec![("path", Attr::Str(path))])
        }
        RenderError::Device(m) => raise(
            "DeviceError",
            m,
            vec![("reason", Attr::Str("device".into()))],
        ),
        other => invalid(other.to_string()),
    }
}

/// A GPU error: a refusal or a device failure as `DeviceError` (with its
/// `reason`), no adapter as `NoAdapterError`, bad settings as for the CPU.
pub fn gpu_error(e: sdfray_gpu::GpuError) -> PyErr {
    use sdfray_gpu::GpuError as G;
    let message = format!("device=\"gpu\": {e}");
    let (class, reason) = match e {
        G::Trace(t) => return trace_error(t),
        G::NoAdapter(_) => ("NoAdapterError", "no-adapter"),
        G::Lower(_) | G::Unsupported(_) => ("DeviceError", "unsupported"),
        G::Limits(_) => ("DeviceError", "limits"),
        G::Device(_) => ("DeviceError", "device"),
    };
    raise(class, message, vec![("reason", Attr::Str(reason.into()))])
}

/// An I/O-kind error (unreadable, unwritable or corrupt file) with its path.
pub fn raise_io(path: &std::path::Path, message: String) -> PyErr {
    raise(
        "SdfIOError",
        message,
        vec![("path", Attr::Str(path.display().to_string()))],
    )
}
