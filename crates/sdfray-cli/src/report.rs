//! Writing to stdout without panicking: a closed pipe (`sdfray bench | head`)
//! becomes [`BrokenPipe`], which `main` turns into a quiet, successful exit.

use std::io::Write;

/// Stdout was closed by the reader.
#[derive(Debug)]
pub struct BrokenPipe;

impl std::fmt::Display for BrokenPipe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("broken pipe")
    }
}

impl std::error::Error for BrokenPipe {}

/// Writes `text` to stdout and flushes.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    let r = out.write_all(text.as_bytes()).and_then(|()| out.flush());
    match r {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(BrokenPipe.into()),
        Err(e) => Err(anyhow::Error::new(e).context("cannot write to stdout")),
    }
}

/// A Markdown table: a header row, an alignment row (numbers right-aligned:
/// every column but the first `left` ones), and the rows, padded to line up.
pub fn markdown_table(header: &[&str], rows: &[Vec<String>], left: usize) -> String {
    let cols = header.len();
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count()).max(3);
        }
    }
    let line = |cells: Vec<String>| {
        let padded: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if i < left {
                    format!("{c:<w$}", w = width[i])
                } else {
                    format!("{c:>w$}", w = width[i])
                }
            })
            .collect();
        format!("| {} |\n", padded.join(" | "))
    };
    let mut s = line(header.iter().map(|h| h.to_string()).collect());
    let align: Vec<String> = (0..cols)
        .map(|i| {
            if i < left {
                format!(":{}", "-".repeat(width[i] - 1))
            } else {
                format!("{}:", "-".repeat(width[i] - 1))
            }
        })
        .collect();
    s.push_str(&format!("| {} |\n", align.join(" | ")));
    for r in rows {
        s.push_str(&line(r.clone()));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_line_up() {
        let t = markdown_table(
            &["method", "evals"],
            &[vec!["sphere".into(), "12.5".into()]],
            1,
        );
        assert_eq!(
            t,
            "| method | evals |\n| :----- | ----: |\n| sphere |  12.5 |\n"
        );
    }
}
