//! The progress bar: drawn on stderr only when both stdout and stderr are
//! terminals, and only once the work has taken more than a second, so quick
//! commands and piped output stay clean.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::mpsc;
use std::thread;
use std::time::Duration;

/// Delay before the bar appears.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// A progress bar that appears after [`SHOW_AFTER`] on a terminal.
pub struct Bar {
    bar: ProgressBar,
    stop: Option<mpsc::Sender<()>>,
    waiter: Option<thread::JoinHandle<()>>,
}

impl Bar {
    /// A bar of `total` units labelled `message`.
    pub fn new(total: u64, message: &str) -> Bar {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {msg:24!} [{bar:32}] {pos}/{len} {elapsed_precise}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(message.to_string());
        let enabled = std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
        if !enabled {
            return Bar {
                bar,
                stop: None,
                waiter: None,
            };
        }
        let (stop, stopped) = mpsc::channel::<()>();
        let shown = bar.clone();
        let waiter = thread::spawn(move || {
            // Show the bar unless the work finished (or was dropped) in time.
            if let Err(mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(SHOW_AFTER) {
                shown.set_draw_target(ProgressDrawTarget::stderr());
                shown.enable_steady_tick(Duration::from_millis(120));
            }
        });
        Bar {
            bar,
            stop: Some(stop),
            waiter: Some(waiter),
        }
    }

    pub fn set_message(&self, message: impl Into<String>) {
        self.bar.set_message(message.into());
    }

    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
    }

    pub fn set_position(&self, position: u64) {
        self.bar.set_position(position);
    }
}

impl sdfray_render::Progress for Bar {
    fn stage(&self, name: &'static str, total: u64) {
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.bar.set_message(name);
    }

    fn advance(&self, amount: u64) {
        self.bar.inc(amount);
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(w) = self.waiter.take() {
            let _ = w.join();
        }
        self.bar.finish_and_clear();
    }
}
