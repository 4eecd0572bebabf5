//! Errors raised while building a shape graph or reading one from text.

use thiserror::Error;

/// Where in a text source an error was found (1-based line and column).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file name, or a short description such as `<expression>`.
    pub source: String,
    pub line: usize,
    pub column: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.source, self.line, self.column)
    }
}

/// Every way building a shape can fail.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ShapeError {
    /// A numeric parameter is out of its domain (negative radius, NaN offset, ...).
    #[error("{node}: parameter `{param}` = {value} is invalid: {reason}")]
    InvalidParameter {
        node: &'static str,
        param: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A structural problem (empty union, mismatched lengths, ...).
    #[error("{node}: {reason}")]
    InvalidStructure { node: &'static str, reason: String },
    /// Text that could not be parsed.
    #[error("{location}: {message}")]
    Parse { location: Location, message: String },
    /// The graph or its tape exceeds a stated size limit.
    #[error("{what} has {count} elements, above the limit of {limit}")]
    TooLarge {
        what: &'static str,
        count: usize,
        limit: usize,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = ShapeError> = std::result::Result<T, E>;

pub(crate) fn check_finite(node: &'static str, param: &'static str, value: f32) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ShapeError::InvalidParameter {
            node,
            param,
            value: value as f64,
            reason: "must be finite",
        })
    }
}

pub(crate) fn check_positive(node: &'static str, param: &'static str, value: f32) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ShapeError::InvalidParameter {
            node,
            param,
            value: value as f64,
            reason: "must be a finite number greater than zero",
        })
    }
}

pub(crate) fn check_non_negative(
    node: &'static str,
    param: &'static str,
    value: f32,
) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ShapeError::InvalidParameter {
            node,
            param,
            value: value as f64,
            reason: "must be a finite number, zero or greater",
        })
    }
}
