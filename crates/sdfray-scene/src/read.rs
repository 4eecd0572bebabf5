//! Reading and writing scene text: formats, size and nesting limits, and
//! parser errors turned into `file:line:column: message`.

use crate::build::{MAX_DEPTH, UNNAMED};
use crate::desc::SceneFile;
use crate::error::SceneError;
use crate::stack::with_stack_for;
use std::io::Read;
use std::path::Path;

/// Largest scene (or `.vm`) file accepted, in bytes: 256 MiB.
pub const MAX_FILE_SIZE: u64 = 256 << 20;

/// The text formats of scene files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// JSON (`.json`).
    Json,
    /// TOML (`.toml`).
    Toml,
}

impl Format {
    /// The format named by a file extension (`"json"`, `"toml"`, any case, without the dot).
    #[must_use]
    pub fn from_extension(ext: &str) -> Option<Format> {
        if ext.eq_ignore_ascii_case("json") {
            Some(Format::Json)
        } else if ext.eq_ignore_ascii_case("toml") {
            Some(Format::Toml)
        } else {
            None
        }
    }

    /// The format of a file, from its extension.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Format> {
        path.extension()
            .and_then(|e| e.to_str())
            .and_then(Format::from_extension)
    }

    /// `"JSON"` or `"TOML"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Format::Json => "JSON",
            Format::Toml => "TOML",
        }
    }
}

impl SceneFile {
    /// Parses scene text; errors call the source `<scene>`.
    pub fn parse(text: &str, format: Format) -> Result<SceneFile, SceneError> {
        SceneFile::parse_named(text, format, UNNAMED)
    }

    /// Parses scene text, calling the source `name` in errors.
    pub fn parse_named(text: &str, format: Format, name: &str) -> Result<SceneFile, SceneError> {
        if text.len() as u64 > MAX_FILE_SIZE {
            return Err(SceneError::TooLarge {
                file: name.to_string(),
                size: text.len() as u64,
                limit: MAX_FILE_SIZE,
            });
        }
        let nesting = match format {
            Format::Json => json_nesting(text, MAX_DEPTH),
            Format::Toml => toml_nesting(text, MAX_DEPTH),
        };
        let depth = nesting.map_err(|offset| {
            let (line, column) = line_col(text.as_bytes(), offset);
            SceneError::Parse {
                file: name.to_string(),
                line,
                column,
                message: format!("the file nests deeper than {MAX_DEPTH} levels"),
            }
        })?;
        with_stack_for(depth, || match format {
            Format::Json => serde_json::from_str(text).map_err(|e| json_error(&e, name)),
            Format::Toml => toml::from_str(text).map_err(|e| toml_error(&e, text, name)),
        })
        .map_err(|message| SceneError::Invalid {
            file: name.to_string(),
            path: "shape".into(),
            message,
        })?
    }

    /// Reads and parses a `.json` or `.toml` file (the extension picks the format).
    pub fn read(path: impl AsRef<Path>) -> Result<SceneFile, SceneError> {
        let path = path.as_ref();
        let format = Format::from_path(path).ok_or_else(|| SceneError::UnknownFormat {
            path: path.to_path_buf(),
        })?;
        let text = read_text(path)?;
        SceneFile::parse_named(&text, format, &path.display().to_string())
    }

    /// The description as text in `format`.
    pub fn to_string_as(&self, format: Format) -> Result<String, SceneError> {
        match format {
            Format::Json => self.to_json_string(),
            Format::Toml => self.to_toml_string(),
        }
    }

    /// The description as pretty-printed JSON.
    pub fn to_json_string(&self) -> Result<String, SceneError> {
        self.write_with("JSON", |s| {
            serde_json::to_string_pretty(s).map_err(|e| e.to_string())
        })
    }

    /// The description as TOML; numbers are written as the shortest decimals
    /// that read back as the same values (`0.6`, not `0.6000000238418579`).
    pub fn to_toml_string(&self) -> Result<String, SceneError> {
        self.write_with("TOML", |s| {
            let mut value = toml::Value::try_from(s).map_err(|e| e.to_string())?;
            shorten_floats(&mut value);
            toml::to_string(&value).map_err(|e| e.to_string())
        })
    }

    fn write_with(
        &self,
        format: &'static str,
        write: impl FnOnce(&SceneFile) -> Result<String, String> + Send,
    ) -> Result<String, SceneError> {
        let error = |message| SceneError::Serialize { format, message };
        let depth = self.shape.depth();
        if depth > MAX_DEPTH {
            return Err(error(format!(
                "the shape tree is {depth} levels deep, above the limit of {MAX_DEPTH}"
            )));
        }
        let text = with_stack_for(depth + 2, || write(self))
            .map_err(error)?
            .map_err(error)?;
        // Only write what can be read back.
        let nesting = match format {
            "JSON" => json_nesting(&text, MAX_DEPTH),
            _ => toml_nesting(&text, MAX_DEPTH),
        };
        match nesting {
            Ok(_) => Ok(text),
            Err(_) => Err(error(format!(
                "the scene would nest deeper than {MAX_DEPTH} levels"
            ))),
        }
    }
}

/// Every number of the schema is an f32, which TOML writes as the f64 of the
/// same value (`0.6000000238418579` for `0.6f32`). Each float that is an f32
/// becomes instead the f64 nearest to the f32's shortest decimal (`0.6`)
/// when that f64 rounds back to the same f32, which is what reading it does.
fn shorten_floats(value: &mut toml::Value) {
    let mut stack = vec![value];
    while let Some(v) = stack.pop() {
        match v {
            toml::Value::Float(f) => {
                let x = *f as f32;
                if x.is_finite() && f64::from(x).to_bits() == f.to_bits() {
                    if let Ok(short) = x.to_string().parse::<f64>() {
                        if (short as f32).to_bits() == x.to_bits() {
                            *f = short;
                        }
                    }
                }
            }
            toml::Value::Array(items) => stack.extend(items.iter_mut()),
            toml::Value::Table(table) => stack.extend(table.iter_mut().map(|(_, v)| v)),
            _ => {}
        }
    }
}

/// Reads a UTF-8 text file of at most [`MAX_FILE_SIZE`] bytes.
pub(crate) fn read_text(path: &Path) -> Result<String, SceneError> {
    read_text_of(path)
}

/// The text of a `.vm` file, as scene files read it: a regular file (not a
/// FIFO, a device or a socket, which could stream without end) of at most
/// [`MAX_FILE_SIZE`] bytes of UTF-8. Parse it with
/// [`sdfray_shape::vm::parse`], which caps the clauses at
/// [`sdfray_shape::vm::MAX_CLAUSES`].
///
/// # Errors
/// [`SceneError::Io`] for a file that cannot be read or is no regular file,
/// [`SceneError::TooLarge`] above the size limit, [`SceneError::Parse`] for
/// text that is not UTF-8.
pub fn read_vm_text(path: &Path) -> Result<String, SceneError> {
    read_text_of(path)
}

/// Every file a scene reads is a regular one ([`sdfray_shape::files::open_regular`]).
fn read_text_of(path: &Path) -> Result<String, SceneError> {
    let io = |e: std::io::Error| SceneError::Io {
        path: path.to_path_buf(),
        message: format!("cannot read the file: {e}"),
    };
    let file = sdfray_shape::files::open_regular(path).map_err(io)?;
    read_text_from(file, path)
}

/// The text of `file`, opened from `path` (named in errors), within the
/// size limit.
pub(crate) fn read_text_from(file: std::fs::File, path: &Path) -> Result<String, SceneError> {
    let io = |e: std::io::Error| SceneError::Io {
        path: path.to_path_buf(),
        message: format!("cannot read the file: {e}"),
    };
    let name = || path.display().to_string();
    let too_large = |size: u64| SceneError::TooLarge {
        file: name(),
        size,
        limit: MAX_FILE_SIZE,
    };
    let meta = file.metadata().map_err(io)?;
    if meta.len() > MAX_FILE_SIZE {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_SIZE + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_SIZE {
        return Err(too_large(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        let (line, column) = line_col(e.as_bytes(), e.utf8_error().valid_up_to());
        SceneError::Parse {
            file: name(),
            line,
            column,
            message: "invalid UTF-8: the file must be UTF-8 text".into(),
        }
    })
}

fn json_error(e: &serde_json::Error, file: &str) -> SceneError {
    let (line, column) = (e.line(), e.column());
    let full = e.to_string();
    let suffix = format!(" at line {line} column {column}");
    let message = short_quotes(full.strip_suffix(&suffix).unwrap_or(&full));
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

fn toml_error(e: &toml::de::Error, text: &str, file: &str) -> SceneError {
    let (line, column) = match e.span() {
        Some(span) => line_col(text.as_bytes(), span.start),
        None => (0, 0),
    };
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message: short_quotes(
            &e.message()
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect::<Vec<_>>()
                .join(": "),
        ),
    }
}

/// A parser's message with every quoted piece of the input (`` `key` ``,
/// `"value"`) cut to [`sdfray_shape::EXCERPT_CHARS`] characters, `…` marking a
/// cut: a file that is not a scene (a key file named `.toml`, say) is never
/// echoed beyond short excerpts. Backtick quotes hold raw text, escaped here;
/// double quotes hold text the parser already escaped, kept as it is.
pub(crate) fn short_quotes(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(open) = rest.find(['`', '"']) {
        let quote = rest.as_bytes()[open] as char;
        out.push_str(&rest[..=open]);
        let inner = &rest[open + 1..];
        // The closing quote; inside double quotes `\"` is an escaped quote.
        let mut end = None;
        let mut escaped = false;
        for (i, c) in inner.char_indices() {
            if quote == '"' && escaped {
                escaped = false;
            } else if quote == '"' && c == '\\' {
                escaped = true;
            } else if c == quote {
                end = Some(i);
                break;
            }
        }
        // An unclosed quote runs to the end of the message.
        let (quoted, after) = match end {
            Some(i) => (&inner[..i], &inner[i..]),
            None => (inner, ""),
        };
        if quote == '`' {
            out.push_str(&sdfray_shape::excerpt(quoted));
        } else {
            out.extend(quoted.chars().take(sdfray_shape::EXCERPT_CHARS));
            if quoted.chars().nth(sdfray_shape::EXCERPT_CHARS).is_some() {
                out.push('…');
            }
        }
        match after.chars().next() {
            Some(close) => {
                out.push(close);
                rest = &after[close.len_utf8()..];
            }
            None => rest = "",
        }
    }
    out.push_str(rest);
    out
}

/// 1-based line and column (in characters) of byte `offset`.
pub(crate) fn line_col(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let column = before[start..]
        .iter()
        .filter(|&&b| (b & 0xC0) != 0x80)
        .count()
        + 1;
    (line, column)
}

/// How deeply a TOML document nests (the root table is level 1), counting
/// table headers, dotted keys, arrays and inline tables; `Err` with the byte
/// offset where it first nests deeper than `limit`. This runs before the TOML parser so that no input can
/// build a tree deep enough to exhaust the stack. It follows TOML's string and
/// comment rules; elsewhere it over-counts rather than under-counts.
fn toml_nesting(text: &str, limit: usize) -> Result<usize, usize> {
    let b = text.as_bytes();
    // Levels opened by the current `[table]` header.
    let mut header = 0usize;
    // Dots of the key being written at the top level (each opens a table).
    let mut top_key = 0usize;
    // Open arrays (`false`) and inline tables (`true`), with the dots of the
    // key being written in each inline table.
    let mut stack: Vec<(bool, usize)> = Vec::new();
    let mut in_key = true;
    let mut line_start = true;
    let mut deepest = 1usize;
    let depth = |header: usize, top_key: usize, stack: &[(bool, usize)]| {
        // The root table, then every table or array opened inside it.
        1 + header + top_key + stack.iter().map(|&(_, k)| 1 + k).sum::<usize>()
    };
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        match c {
            b'"' | b'\'' => {
                i = skip_string(b, i);
                line_start = false;
                continue;
            }
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            // A new line of the top level (inside an array, lines go on).
            b'\n' if stack.is_empty() => {
                line_start = true;
                in_key = true;
                top_key = 0;
            }
            b'\n' | b' ' | b'\t' | b'\r' => {}
            b'[' if line_start && stack.is_empty() => {
                // A `[table]` or `[[array.of.tables]]` header.
                let mut j = i + 1;
                header = 1;
                if b.get(j) == Some(&b'[') {
                    header += 1;
                    j += 1;
                }
                while j < b.len() && b[j] != b']' && b[j] != b'\n' {
                    match b[j] {
                        b'"' | b'\'' => j = skip_string(b, j),
                        b'.' => {
                            header += 1;
                            j += 1;
                        }
                        _ => j += 1,
                    }
                }
                if 1 + header > limit {
                    return Err(i);
                }
                deepest = deepest.max(1 + header);
                line_start = false;
                i = j;
                continue;
            }
            _ if in_key => {
                line_start = false;
                match c {
                    b'.' => match stack.last_mut() {
                        Some((_, k)) => *k += 1,
                        None => top_key += 1,
                    },
                    b'=' => in_key = false,
                    b'}' => {
                        stack.pop();
                        in_key = false;
                    }
                    _ => {}
                }
            }
            b'[' => stack.push((false, 0)),
            b'{' => {
                stack.push((true, 0));
                in_key = true;
            }
            b']' | b'}' => {
                stack.pop();
            }
            b',' => {
                if let Some((true, k)) = stack.last_mut() {
                    *k = 0;
                    in_key = true;
                }
            }
            _ => {}
        }
        let now = depth(header, top_key, &stack);
        if now > limit {
            return Err(i);
        }
        deepest = deepest.max(now);
        i += 1;
    }
    Ok(deepest)
}

/// How deeply a JSON document nests (`[` and `{`; the outermost is level 1);
/// `Err` with the byte offset where it first nests deeper than `limit`.
fn json_nesting(text: &str, limit: usize) -> Result<usize, usize> {
    let b = text.as_bytes();
    let (mut depth, mut deepest, mut i) = (0usize, 0usize, 0usize);
    while i < b.len() {
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'[' | b'{' => {
                depth += 1;
                if depth > limit {
                    return Err(i);
                }
                deepest = deepest.max(depth);
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(deepest)
}

/// The index just past the TOML string (basic, literal, or their multi-line
/// forms) that starts at `i`; an unterminated one-line string ends at the newline.
fn skip_string(b: &[u8], i: usize) -> usize {
    let quote = b[i];
    let escapes = quote == b'"';
    let triple = b.len() >= i + 3 && b[i + 1] == quote && b[i + 2] == quote;
    let mut j = if triple { i + 3 } else { i + 1 };
    while j < b.len() {
        let c = b[j];
        if escapes && c == b'\\' {
            j += 2;
        } else if triple {
            if c == quote && b.len() >= j + 3 && b[j + 1] == quote && b[j + 2] == quote {
                j += 3;
                // Up to two more quotes belong to the string's content.
                for _ in 0..2 {
                    if b.get(j) == Some(&quote) {
                        j += 1;
                    }
                }
                return j;
            }
            j += 1;
        } else if c == quote {
            return j + 1;
        } else if c == b'\n' {
            return j;
        } else {
            j += 1;
        }
    }
    b.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_nesting_skips_strings() {
        let text = r#"{"a": [1, {"b": "[[[{{{\"\\"}, [[]]]}"#;
        assert_eq!(json_nesting(text, 10), Ok(4));
        assert_eq!(json_nesting(text, 3), Err(text.rfind("[[").unwrap() + 1));
        assert_eq!(json_nesting("", 1), Ok(0));
        assert_eq!(json_nesting("\"unterminated [[[", 1), Ok(0));
    }

    #[test]
    fn line_col_counts_characters() {
        let text = "ab\ncdé f\n";
        assert_eq!(line_col(text.as_bytes(), 0), (1, 1));
        assert_eq!(line_col(text.as_bytes(), 3), (2, 1));
        // `f` is after `é` (two bytes).
        let f = text.find('f').unwrap();
        assert_eq!(line_col(text.as_bytes(), f), (2, 5));
        assert_eq!(line_col(text.as_bytes(), 1000), (3, 1));
    }

    #[test]
    fn nesting_scan_counts_structure_only() {
        let flat = "a.b.c = [1.5, 2.25, \"x.y.z[[[\", '{{{'] # [[[...\n[t.u]\nv = {w = 1}\n";
        assert_eq!(toml_nesting(flat, 4), Ok(4));
        assert!(toml_nesting(flat, 3).is_err());
        let multi = "s = \"\"\"\n[[[[[\n\"\"\"\"\"\nt = '''a.b.c'''\n";
        assert_eq!(toml_nesting(multi, 2), Ok(1));
        let deep_header = format!("[{}]\n", vec!["a"; 200].join("."));
        assert!(toml_nesting(&deep_header, 128).is_err());
        let deep_inline = format!("a = {}1{}\n", "[".repeat(200), "]".repeat(200));
        assert!(toml_nesting(&deep_inline, 128).is_err());
        let many_points = format!("p = [{}]\n", vec!["[1.0, 2.0, 3.0]"; 10_000].join(", "));
        assert_eq!(toml_nesting(&many_points, 3), Ok(3));
    }
}
