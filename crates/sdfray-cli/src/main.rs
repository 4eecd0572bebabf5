//! The `sdfray` command: wires the libraries together; no rendering logic
//! lives here.
//!
//! Exit codes: 0 success (also when stdout is closed early, e.g. piped into
//! `head`), 1 runtime error, 2 usage error. Errors print as
//! `sdfray: error: ...`; scene errors carry `file:line:column`.

mod args;
mod bake;
mod bench;
mod compare;
mod info;
mod job;
mod mesh;
mod progress;
mod render;
mod report;
mod shader;

use args::{Cli, Command};
use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Render(a) => render::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Info(a) => info::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Bake(a) => bake::run(a),
        Command::Mesh(a) => mesh::run(a),
        Command::Shader(a) => shader::run(a),
    }
}

/// Whether an error is (or was caused by) a closed stdout.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<report::BrokenPipe>()
            || c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// An error and its causes, joined by `: `. A cause whose text the message
/// so far already ends with is left out: library errors print the error
/// they wrap (`file: cannot read the file: <cause>`) and also report it as
/// their source.
fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if text.is_empty() || out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn main() -> ExitCode {
    // A panic is a bug: say so plainly instead of showing a backtrace request.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let place = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let _ = writeln!(
            std::io::stderr(),
            "sdfray: internal error (a bug, please report it): {msg}{place}"
        );
    }));

    // clap prints usage errors with exit code 2, --help and --version with 0.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "sdfray: error: {}", message(&e));
            ExitCode::from(1)
        }
    }
}
