//! The errors of this crate: every bad input (files, meshes, sizes, parameters)
//! is a value of [`GridError`]; nothing here panics on user input.

use std::path::PathBuf;

/// Errors of grid building, baking, tracing and file input/output.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// A file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its content is not what its format requires.
    #[error("{path}: {reason}")]
    Corrupt { path: PathBuf, reason: String },
    /// A mesh file's extension names no format this crate reads.
    #[error("{path}: unknown mesh format (expected .obj, .stl, .ply or .off)")]
    UnknownFormat { path: PathBuf },
    /// A mesh with nothing usable in it.
    #[error("mesh: {0}")]
    BadMesh(String),
    /// A grid whose size is out of the limits: what it needs and the limit
    /// it passes, both in readable units.
    #[error("grid of {nx}×{ny}×{nz} nodes is too large: it needs {needed}, more than {limit}")]
    TooLarge {
        nx: u64,
        ny: u64,
        nz: u64,
        /// Bytes needed (`u64::MAX` when the count overflows).
        needed_bytes: u64,
        /// `needed_bytes` for people.
        needed: String,
        /// The limit passed, for people (`the bake limit of 16.0 GiB`).
        limit: String,
    },
    /// A parameter out of its valid range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// The shape could not be compiled or evaluated for baking.
    #[error("shape: {0}")]
    Shape(#[from] sdfray_shape::ShapeError),
    /// Tracing settings or rays were rejected.
    #[error(transparent)]
    Trace(#[from] sdfray_trace::TraceError),
    /// A [`BakeWatch`](crate::BakeWatch) asked the bake to stop.
    #[error("cancelled")]
    Cancelled,
}

impl GridError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> GridError {
        GridError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn corrupt(path: impl Into<PathBuf>, reason: impl Into<String>) -> GridError {
        GridError::Corrupt {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

/// Results of this crate.
pub type Result<T, E = GridError> = std::result::Result<T, E>;
