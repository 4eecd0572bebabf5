//! Distance grids: baking meshes and shapes, loading and saving `.sdfgrid`
//! files. A grid is also a shape (`Shape::grid`), so it combines with any node.

use crate::errors::{invalid, raise, raise_io, Attr};
use crate::interrupt::interruptible;
use crate::shape::NativeShape;
use pyo3::prelude::*;
use sdfray_grid::{
    bake_mesh_file, bake_shape_watched, BakeOptions, GridError, GridMips, MipOptions, Storage,
};
use sdfray_shape::{GridField, Shape};
use std::path::PathBuf;
use std::sync::Arc;

/// A baked grid (with its mip levels) and the shape that samples it.
#[pyclass(frozen, module = "sdfray._native", name = "NativeGrid")]
pub struct NativeGrid {
    grid: Arc<GridMips>,
}

fn grid_error(e: GridError, path: Option<&std::path::Path>) -> PyErr {
    match (&e, path) {
        (
            GridError::Io { .. } | GridError::Corrupt { .. } | GridError::UnknownFormat { .. },
            Some(p),
        ) => raise_io(p, e.to_string()),
        _ => invalid(e.to_string()),
    }
}

fn options(storage: &str, band: f32, mips: bool) -> PyResult<BakeOptions> {
    Ok(BakeOptions {
        storage: Storage::from_name(storage).map_err(|e| invalid(e.to_string()))?,
        band,
        mips: mips.then(MipOptions::default),
        ..BakeOptions::default()
    })
}

#[pymethods]
impl NativeGrid {
    /// The grid as a shape.
    fn shape(&self) -> NativeShape {
        let field: Arc<dyn GridField> = self.grid.clone();
        NativeShape::new(Shape::grid(field))
    }
    /// Nodes per axis of the finest level.
    fn dims(&self) -> [usize; 3] {
        self.grid.fine().dims()
    }
    fn voxel(&self) -> f32 {
        self.grid.fine().voxel()
    }
    fn levels(&self) -> usize {
        self.grid.level_count()
    }
    fn memory_bytes(&self) -> usize {
        self.grid.memory_bytes()
    }
    /// Writes `.sdfgrid` (all levels) or `.npy` (the fine level as f32); any
    /// other extension is refused (nothing is written).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let grid = self.grid.clone();
        let has = |ext: &str| {
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case(ext))
        };
        let is_npy = has("npy");
        if !is_npy && !has("sdfgrid") {
            return Err(raise(
                "InvalidParameterError",
                format!(
                    "{}: unknown grid format: expected a `.sdfgrid` file (every level) or `.npy` (the finest level as float32)",
                    path.display()
                ),
                vec![("param", Attr::Str("path".into()))],
            ));
        }
        py.detach(|| {
            if is_npy {
                grid.fine().write_npy(&path)
            } else {
                grid.write(&path)
            }
        })
        .map_err(|e| grid_error(e, Some(&path)))
    }
}

/// Bakes a mesh file (OBJ, STL, PLY, OFF).
#[pyfunction]
#[pyo3(signature = (path, resolution, storage, band, mips))]
pub fn bake_mesh(
    py: Python<'_>,
    path: PathBuf,
    resolution: u32,
    storage: &str,
    band: f32,
    mips: bool,
) -> PyResult<NativeGrid> {
    let options = options(storage, band, mips)?;
    let (grid, _, _) = interruptible(py, |stop| bake_mesh_file(&path, resolution, &options, stop))?
        .map_err(|e| grid_error(e, Some(&path)))?;
    Ok(NativeGrid {
        grid: Arc::new(grid),
    })
}

/// Bakes any shape over the box `lo..hi`.
#[pyfunction]
#[pyo3(signature = (shape, lo, hi, resolution, storage, band, mips))]
#[allow(clippy::too_many_arguments)]
pub fn bake_shape_grid(
    py: Python<'_>,
    shape: &NativeShape,
    lo: [f32; 3],
    hi: [f32; 3],
    resolution: u32,
    storage: &str,
    band: f32,
    mips: bool,
) -> PyResult<NativeGrid> {
    let options = options(storage, band, mips)?;
    let region = sdfray_shape::Aabb::new(lo.into(), hi.into());
    let s = shape.shape.clone();
    let grid = interruptible(py, |stop| {
        bake_shape_watched(&s, &region, resolution, &options, stop)
    })?
    .map_err(|e| grid_error(e, None))?;
    Ok(NativeGrid {
        grid: Arc::new(grid),
    })
}

/// Reads a `.sdfgrid` file.
#[pyfunction]
pub fn load_grid(py: Python<'_>, path: PathBuf) -> PyResult<NativeGrid> {
    let grid = py
        .detach(|| GridMips::read(&path))
        .map_err(|e| grid_error(e, Some(&path)))?;
    Ok(NativeGrid {
        grid: Arc::new(grid),
    })
}
