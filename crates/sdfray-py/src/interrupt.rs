//! Long calls that Ctrl-C stops. The work runs on a scoped thread while the
//! calling thread waits without the GIL, waking every [`POLL`] to let Python
//! run its signal handlers. When one raises (`KeyboardInterrupt` for
//! Ctrl-C), the work is told to stop through [`Stop`], which the renderer,
//! the tracer and the bakers ask between groups of rays, chunks of pixels and
//! boxes of nodes; the call waits for the work to end and raises that
//! exception, returning nothing partial.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Duration;

/// How often the waiting thread lets Python handle signals.
const POLL: Duration = Duration::from_millis(20);

/// Set when the call has been interrupted; the work polls it.
#[derive(Debug, Default)]
pub struct Stop(AtomicBool);

impl Stop {
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

impl sdfray_trace::Watch for Stop {
    fn stop(&self) -> bool {
        self.is_set()
    }
}

impl sdfray_render::Progress for Stop {
    fn stop(&self) -> bool {
        self.is_set()
    }
}

impl sdfray_shape::watch::Watch for Stop {
    fn stop(&self) -> bool {
        self.is_set()
    }
}

/// Runs `work` so that a signal handler raising in the meantime (Ctrl-C)
/// stops it: the exception is returned once the work has ended.
pub fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce(&Stop) -> T + Send) -> PyResult<T> {
    let stop = Stop::default();
    let ended = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let (stop_ref, ended_ref) = (&stop, &ended);
        let worker = scope.spawn(move || {
            /// Says the work has ended, also when it panics.
            struct Ended<'a>(&'a (Mutex<bool>, Condvar));
            impl Drop for Ended<'_> {
                fn drop(&mut self) {
                    let (lock, wake) = self.0;
                    *lock.lock().unwrap_or_else(PoisonError::into_inner) = true;
                    wake.notify_all();
                }
            }
            let _ended = Ended(ended_ref);
            work(stop_ref)
        });
        let mut raised = None;
        loop {
            let done = py.detach(|| {
                let (lock, wake) = &ended;
                let guard = lock.lock().unwrap_or_else(PoisonError::into_inner);
                let (guard, _) = wake
                    .wait_timeout_while(guard, POLL, |ended| !*ended)
                    .unwrap_or_else(PoisonError::into_inner);
                *guard
            });
            if done {
                break;
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.0.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
        }
        let joined = py.detach(|| worker.join());
        match (joined, raised) {
            (_, Some(e)) => Err(e),
            (Ok(out), None) => Ok(out),
            (Err(panic), None) => std::panic::resume_unwind(panic),
        }
    })
}
