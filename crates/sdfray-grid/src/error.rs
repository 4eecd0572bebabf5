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

/// A message of another crate's parser (PLY, STL, OBJ) with every quoted
/// piece of the file (`'line'`, `"token"`, `` `token` ``) and every unquoted
/// word cut to [`sdfray_shape::EXCERPT_CHARS`] characters, escaped, `…`
/// marking a cut, and only its first [`MESSAGE_LINES`] lines kept: a file
/// that is not a mesh (a key file named `.ply`, say) is never echoed beyond
/// short excerpts. Double quotes hold text the parser already escaped (Rust's
/// `Debug`), kept as it is.
pub(crate) fn short_quotes(message: &str) -> String {
    let message: String = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .take(MESSAGE_LINES)
        .collect::<Vec<_>>()
        .join(": ");
    let mut out = String::with_capacity(message.len());
    let mut rest = message.as_str();
    while let Some(open) = find_quote(rest) {
        out.push_str(&short_words(&rest[..open]));
        let quote = rest.as_bytes()[open] as char;
        out.push(quote);
        let inner = &rest[open + 1..];
        // The closing quote; inside double quotes `\"` is an escaped quote,
        // and a single quote closes only before a non-word character (so
        // `'can't'` is one piece).
        let mut end = None;
        let mut escaped = false;
        for (i, c) in inner.char_indices() {
            if quote == '"' && escaped {
                escaped = false;
            } else if quote == '"' && c == '\\' {
                escaped = true;
            } else if c == quote
                && (quote != '\''
                    || !inner[i + 1..]
                        .chars()
                        .next()
                        .is_some_and(char::is_alphanumeric))
            {
                end = Some(i);
                break;
            }
        }
        // An unclosed quote runs to the end of the message.
        let (quoted, after) = match end {
            Some(i) => (&inner[..i], &inner[i + 1..]),
            None => (inner, ""),
        };
        if quote == '"' {
            out.extend(quoted.chars().take(sdfray_shape::EXCERPT_CHARS));
            if quoted.chars().nth(sdfray_shape::EXCERPT_CHARS).is_some() {
                out.push('…');
            }
        } else {
            out.push_str(&sdfray_shape::excerpt(quoted));
        }
        if end.is_some() {
            out.push(quote);
        }
        rest = after;
    }
    out.push_str(&short_words(rest));
    out
}

/// The next opening quote: a backtick, a double quote, or a single quote
/// that is not an apostrophe (not after a letter or digit).
fn find_quote(text: &str) -> Option<usize> {
    let mut previous = ' ';
    for (i, c) in text.char_indices() {
        if c == '`' || c == '"' || (c == '\'' && !previous.is_alphanumeric()) {
            return Some(i);
        }
        previous = c;
    }
    None
}

/// Lines of another crate's message that [`short_quotes`] keeps.
const MESSAGE_LINES: usize = 3;

/// Unquoted text with each word cut to an excerpt.
fn short_words(text: &str) -> String {
    text.split(' ')
        .map(|w| {
            if w.chars().nth(sdfray_shape::EXCERPT_CHARS).is_some() {
                sdfray_shape::excerpt(w)
            } else {
                w.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Results of this crate.
pub type Result<T, E = GridError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::short_quotes;

    #[test]
    fn quoted_pieces_and_long_words_are_cut_to_excerpts() {
        let secret = "ghp_abcdefghijklmnopqrstuvwxyzABCDEFGHIJ";
        assert_eq!(short_quotes("Couldn't parse it."), "Couldn't parse it.");
        assert_eq!(
            short_quotes(&format!(
                "Line 2: Couldn't parse.\n\tString: '1 {secret}'\n"
            )),
            "Line 2: Couldn't parse.: String: '1 ghp_abcdefghij…'"
        );
        assert_eq!(
            short_quotes(&format!("got [\"vertex\", \"{secret}\"]")),
            "got [\"vertex\", \"ghp_abcdefghijkl…\"]"
        );
        assert_eq!(
            short_quotes(&format!("bad {secret} and `{secret}")),
            "bad ghp_abcdefghijkl… and `ghp_abcdefghijkl…"
        );
        assert_eq!(short_quotes("a\nb\nc\nd\ne"), "a: b: c");
    }
}
