//! Steps with the GIL released and Ctrl-C honoured: Python runs its
//! signal handlers only when it holds the GIL, so the loop re-attaches
//! between steps (at most every 20 ms, a few microseconds each) to run
//! them; a handler's exception (KeyboardInterrupt) asks the run to stop,
//! and is raised once the runner has stopped at a step boundary.

use ibrod::run::{Control, StopCause};
use pyo3::prelude::*;
use std::time::{Duration, Instant};

/// How often a running loop lets Python look at its signals.
const POLL: Duration = Duration::from_millis(20);

/// A value taken across `detach`. The closure runs on the calling thread
/// (detach only releases the GIL), so nothing is sent to another thread;
/// the simulation's backend is not `Send` only because the trait does not
/// say so.
struct Here<T>(T);
// SAFETY: see above: `Python::detach` runs its closure on this thread.
unsafe impl<T> Send for Here<T> {}

impl<T> Here<T> {
    fn into_inner(self) -> T {
        self.0
    }
}

/// Run `work` with the GIL released. It gets the run's [`Control`] and a
/// `poll` to call between steps; an exception a signal handler raised
/// during the work is returned instead of the work's result.
pub fn interruptible<R>(
    py: Python<'_>,
    work: impl FnOnce(&Control, &mut dyn FnMut()) -> R,
) -> PyResult<R> {
    let control = Control::new();
    let mut pending: Option<PyErr> = None;
    let job = Here((work, &control, &mut pending));
    let out = py.detach(move || {
        let (work, control, pending) = job.into_inner();
        let mut last = Instant::now();
        let mut poll = || {
            if last.elapsed() < POLL {
                return;
            }
            last = Instant::now();
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                pending.get_or_insert(e);
                control.stop(StopCause::Sigint);
            }
        };
        Here(work(control, &mut poll))
    });
    let out = out.into_inner();
    // The signals that came in the last few milliseconds, too.
    py.check_signals()?;
    match pending {
        Some(e) => Err(e),
        None => Ok(out),
    }
}
