//! The errors of this crate: every bad input (regions, sizes, shapes that
//! are not finite, file paths) is a value of [`MeshError`]; nothing here
//! panics on user input.

use std::path::PathBuf;

/// Errors of meshing and of writing mesh files.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The shape's bounds are infinite (a plane, say) and no region was given.
    #[error(
        "mesh: the shape is unbounded (its bounds are {bounds}); give the region to mesh explicitly"
    )]
    Unbounded {
        /// The shape's bounds, for people.
        bounds: String,
    },
    /// The shape has no inside at all (empty bounds).
    #[error("mesh: the shape is empty (its bounds hold no point)")]
    Empty,
    /// A parameter out of its valid range.
    #[error("mesh: invalid parameter: {0}")]
    InvalidParameter(String),
    /// The node grid would need more memory than allowed.
    #[error(
        "mesh: a grid of {nx}×{ny}×{nz} nodes needs {needed} for its values{kept}, more than \
         the limit of {limit}; lower the resolution or the region"
    )]
    TooLarge {
        nx: u64,
        ny: u64,
        nz: u64,
        /// Empty for the dense grid; for the sparse grid of dual contouring
        /// and marching cubes, which bricks its estimate counts, for people.
        kept: String,
        /// Bytes needed (`u64::MAX` when the count overflows).
        needed_bytes: u64,
        /// `needed_bytes` for people.
        needed: String,
        /// The limit, for people.
        limit: String,
    },
    /// More vertices than 32-bit indices can name.
    #[error("mesh: {0} vertices are more than 32-bit indices can name; lower the resolution")]
    TooManyVertices(u64),
    /// The field is NaN or infinite at a grid node.
    #[error("mesh: the shape is not finite at ({x}, {y}, {z}): {value}")]
    NotFinite { x: f32, y: f32, z: f32, value: f32 },
    /// The shape could not be compiled.
    #[error("mesh: {0}")]
    Shape(#[from] sdfray_shape::ShapeError),
    /// A file name whose extension names no format this crate writes.
    /// A [`Watch`](sdfray_shape::watch::Watch) asked the mesher to stop.
    #[error("mesh: cancelled")]
    Cancelled,
    #[error("{path}: unknown mesh format (expected .stl, .obj, .ply, .glb or .3mf)")]
    UnknownFormat { path: PathBuf },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl MeshError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> MeshError {
        MeshError::Io {
            path: path.into(),
            source,
        }
    }
}

/// Results of this crate.
pub type Result<T, E = MeshError> = std::result::Result<T, E>;

/// A byte count for people: `512 bytes`, `3.2 KiB`, `11.3 GiB`.
pub(crate) use sdfray_shape::files::human_bytes;
