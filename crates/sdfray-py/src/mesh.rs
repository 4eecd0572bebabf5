//! Meshes of shapes: `sr.mesh` (numpy arrays) and `Shape.save` (files),
//! through `sdfray-mesh`, with the GIL released.

use crate::errors::{invalid, raise, raise_io, shape_error, Attr};
use crate::interrupt::interruptible;
use crate::shape::NativeShape;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use sdfray_mesh::{
    default_region, mesh_shape_watched, Algorithm, MeshError, MeshFormat, MeshOptions, TriMesh,
};
use sdfray_shape::Aabb;
use std::path::PathBuf;

fn mesh_error(e: MeshError) -> PyErr {
    match e {
        MeshError::Shape(e) => shape_error(e, None),
        MeshError::Io { ref path, .. } | MeshError::UnknownFormat { ref path } => {
            raise_io(path, e.to_string())
        }
        MeshError::InvalidParameter(_)
        | MeshError::TooLarge { .. }
        | MeshError::TooManyVertices(_)
        | MeshError::Cancelled => invalid(e.to_string()),
        MeshError::Unbounded { .. } | MeshError::Empty | MeshError::NotFinite { .. } => raise(
            "ShapeError",
            e.to_string(),
            vec![("node", Attr::Str("mesh".into()))],
        ),
    }
}

/// The mesh of `shape` over `region` (its bounds grown by three cells when
/// absent), `resolution` cells along the region's longest side.
fn make(
    py: Python<'_>,
    shape: &NativeShape,
    resolution: u32,
    region: Option<([f32; 3], [f32; 3])>,
    refine_steps: u32,
    algorithm: &str,
) -> PyResult<TriMesh> {
    let algorithm: Algorithm = algorithm
        .parse()
        .map_err(|e: MeshError| invalid(format!("algorithm: {e}")))?;
    let s = shape.shape.clone();
    interruptible(py, |stop| {
        let region = match region {
            Some((lo, hi)) => Aabb::new(lo.into(), hi.into()),
            None => default_region(&s, resolution)?,
        };
        let options = MeshOptions {
            algorithm,
            refine_steps,
            ..MeshOptions::default()
        };
        mesh_shape_watched(&s, &region, resolution, &options, stop).map(|(m, _)| m)
    })?
    .map_err(mesh_error)
}

/// Meshes `shape`: `(vertices (V, 3) float32, triangles (T, 3) uint32)`,
/// triangles counter-clockwise seen from outside.
#[pyfunction]
#[pyo3(signature = (shape, resolution, region=None, refine_steps=4, algorithm="dc"))]
pub fn mesh<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    resolution: u32,
    region: Option<([f32; 3], [f32; 3])>,
    refine_steps: u32,
    algorithm: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let m = make(py, shape, resolution, region, refine_steps, algorithm)?;
    let (v, t) = (m.vertices.len(), m.triangles.len());
    let flat_v: Vec<f32> = m.vertices.iter().flat_map(|p| p.to_array()).collect();
    let flat_t: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    let vertices = PyArray1::from_vec(py, flat_v).reshape([v, 3])?;
    let triangles = PyArray1::from_vec(py, flat_t).reshape([t, 3])?;
    Ok((vertices.into_any(), triangles.into_any()))
}

/// Meshes `shape` and writes it to `path` (`.stl`, `.obj`, `.ply`; ASCII
/// STL with `ascii`), atomically; returns the vertex and triangle counts.
#[pyfunction]
#[pyo3(signature = (shape, path, resolution, region=None, ascii=false, refine_steps=4, algorithm="dc"))]
// The Python signature, one argument per keyword.
#[allow(clippy::too_many_arguments)]
pub fn save_mesh(
    py: Python<'_>,
    shape: &NativeShape,
    path: PathBuf,
    resolution: u32,
    region: Option<([f32; 3], [f32; 3])>,
    ascii: bool,
    refine_steps: u32,
    algorithm: &str,
) -> PyResult<(usize, usize)> {
    // The file name is checked before any work.
    let format = match (MeshFormat::from_path(&path).map_err(mesh_error)?, ascii) {
        (MeshFormat::StlBinary, true) => MeshFormat::StlAscii,
        (_, true) => {
            return Err(invalid(format!(
                "ascii=True applies to .stl files, not {}",
                path.display()
            )))
        }
        (f, false) => f,
    };
    let m = make(py, shape, resolution, region, refine_steps, algorithm)?;
    py.detach(|| m.save_as(&path, format)).map_err(mesh_error)?;
    Ok((m.vertices.len(), m.triangles.len()))
}
