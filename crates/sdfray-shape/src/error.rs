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

/// Most characters of a token quoted in an error message (see [`excerpt`]).
pub const EXCERPT_CHARS: usize = 16;

/// A token of an input, as error messages quote it: at most
/// [`EXCERPT_CHARS`] characters, escaped with [`char::escape_debug`] (so
/// control characters and quotes cannot garble the message), followed by `…`
/// when cut. A file that is not what it was read as (a key file, say) is
/// then never echoed beyond a short excerpt.
#[must_use]
pub fn excerpt(token: &str) -> String {
    let mut out: String = token
        .chars()
        .take(EXCERPT_CHARS)
        .flat_map(char::escape_debug)
        .collect();
    if token.chars().nth(EXCERPT_CHARS).is_some() {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod excerpt_tests {
    use super::*;

    #[test]
    fn excerpts_are_short_and_escaped() {
        assert_eq!(excerpt("frob"), "frob");
        assert_eq!(excerpt("0123456789abcdef"), "0123456789abcdef");
        assert_eq!(excerpt("0123456789abcdefg"), "0123456789abcdef…");
        assert_eq!(excerpt("a`b\u{1b}"), "a`b\\u{1b}");
        assert_eq!(excerpt("é\n"), "é\\n");
    }
}
