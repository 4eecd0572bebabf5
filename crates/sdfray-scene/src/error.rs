//! The errors of reading, writing and building scene files.

use sdfray_shape::ShapeError;
use std::path::PathBuf;
use thiserror::Error;

/// Every way reading, writing or building a scene can fail.
///
/// The `Display` form always starts with the file (`scene.toml: ...`); parse
/// errors start with `file:line:column:` and say what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// A file could not be read (missing, unreadable, a directory, ...).
    #[error("{}: {message}", path.display())]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// What went wrong, from the operating system.
        message: String,
    },
    /// The text is not valid JSON/TOML, or does not fit the schema (unknown
    /// field, unknown `type`, wrong value type, missing field, too deep, ...).
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file (or the name given to a string source).
        file: String,
        /// 1-based line of the error (0 when the parser gave none).
        line: usize,
        /// 1-based column of the error (0 when the parser gave none).
        column: usize,
        /// What was found and what was expected.
        message: String,
    },
    /// A shape constructor refused a node's parameters.
    #[error("{file}: {node_path}: {source}")]
    Shape {
        /// The scene file.
        file: String,
        /// Where the node sits in the tree, e.g. `shape.children[1].shape`.
        node_path: String,
        /// The constructor's error (its message names the node type and parameter).
        source: ShapeError,
    },
    /// A value that fits the schema but makes no sense (a light with neither
    /// `direction` nor `position`, a tree nested too deeply, ...).
    #[error("{file}: {path}: {message}")]
    Invalid {
        /// The scene file.
        file: String,
        /// Where the value sits, e.g. `lights[0]` or `shape`.
        path: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A node refers to a file outside the scene's folder (an absolute path,
    /// `..`, or a symbolic link leading out) and outside every allowed folder.
    #[error(
        "{file}: {node_path}: the file `{}` ({}) lies outside the scene's folder {}: \
         a scene may only refer to files under its own folder; to allow this one, allow its \
         folder (`sdfray --allow-path DIR`, `sdfray.load(..., allow_paths=[DIR])`)",
        reference.escape_debug(),
        resolved.display(),
        folder.display()
    )]
    Refused {
        /// The scene file.
        file: String,
        /// Where the node sits in the tree, e.g. `shape.children[1]`.
        node_path: String,
        /// The path as the scene writes it.
        reference: String,
        /// The file it names, `..` and symbolic links resolved.
        resolved: PathBuf,
        /// The scene's folder, resolved.
        folder: PathBuf,
    },
    /// The file name does not say which format the file is in.
    #[error("{}: unknown scene format: expected a `.json` or `.toml` file", path.display())]
    UnknownFormat {
        /// The file whose extension is not `.json` or `.toml`.
        path: PathBuf,
    },
    /// The file is larger than [`MAX_FILE_SIZE`](crate::MAX_FILE_SIZE).
    #[error("{file}: the file is {size} bytes long, above the limit of {limit} bytes")]
    TooLarge {
        /// The file.
        file: String,
        /// Its size in bytes.
        size: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// A node of a shape graph that a scene file cannot hold (a voxel grid,
    /// an expression over other shapes, ...), met by
    /// [`ShapeDesc::describe`](crate::ShapeDesc::describe).
    #[error("{file}: {node_path}: {message}")]
    Unwritable {
        /// The scene file being written.
        file: String,
        /// Where the node would sit in the tree, e.g. `shape.children[1]`.
        node_path: String,
        /// The node's kind (`"grid"`, ...).
        node: &'static str,
        /// Why it cannot be written.
        message: String,
    },
    /// A scene description could not be written in the requested format.
    #[error("cannot write the scene as {format}: {message}")]
    Serialize {
        /// `"JSON"` or `"TOML"`.
        format: &'static str,
        /// The serializer's message.
        message: String,
    },
}
