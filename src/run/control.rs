//! What the outside world asks of a run while it goes: stop (Ctrl-C,
//! SIGINT, SIGTERM, Python's KeyboardInterrupt) or write a checkpoint now
//! and go on (SIGUSR1, which batch schedulers send ahead of a time limit).
//! Only atomics, so a signal handler may set them; the runner reads them
//! between steps.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// Why a run was asked to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopCause {
    /// Asked by the program that drives the library (no signal).
    Request,
    /// SIGINT: Ctrl-C at a terminal, or `kill -INT`.
    Sigint,
    /// SIGTERM: `kill`, Slurm at a time limit or preemption, `docker stop`.
    Sigterm,
}

impl StopCause {
    fn code(self) -> u8 {
        match self {
            StopCause::Request => 1,
            StopCause::Sigint => 2,
            StopCause::Sigterm => 3,
        }
    }

    fn of(code: u8) -> Option<StopCause> {
        match code {
            1 => Some(StopCause::Request),
            2 => Some(StopCause::Sigint),
            3 => Some(StopCause::Sigterm),
            _ => None,
        }
    }

    /// The signal's name, if a signal asked.
    pub fn signal(self) -> Option<&'static str> {
        match self {
            StopCause::Request => None,
            StopCause::Sigint => Some("SIGINT"),
            StopCause::Sigterm => Some("SIGTERM"),
        }
    }

    /// The exit status shells expect after this signal (128 + its number).
    pub fn exit_code(self) -> u8 {
        match self {
            StopCause::Request | StopCause::Sigint => 130,
            StopCause::Sigterm => 143,
        }
    }
}

/// The requests a running run honours between steps.
#[derive(Debug, Default)]
pub struct Control {
    /// 0: go on; else the first [`StopCause`]'s code (a later request does
    /// not overwrite it, so the run reports what stopped it).
    stop: AtomicU8,
    checkpoint: AtomicBool,
}

impl Control {
    pub const fn new() -> Control {
        Control {
            stop: AtomicU8::new(0),
            checkpoint: AtomicBool::new(false),
        }
    }

    /// Ask the run to write a checkpoint and stop after the current step.
    /// Returns false when a stop was already asked (a repeated signal):
    /// that one goes on, with its checkpoint.
    pub fn stop(&self, cause: StopCause) -> bool {
        self.stop
            .compare_exchange(0, cause.code(), Ordering::SeqCst, Ordering::SeqCst)
            .is_ok()
    }

    /// Why a stop was asked, if one was.
    pub fn stop_requested(&self) -> Option<StopCause> {
        StopCause::of(self.stop.load(Ordering::SeqCst))
    }

    /// Ask for a checkpoint after the current step; the run goes on.
    pub fn checkpoint(&self) {
        self.checkpoint.store(true, Ordering::SeqCst);
    }

    /// A checkpoint was asked since the last call.
    pub fn take_checkpoint(&self) -> bool {
        self.checkpoint.swap(false, Ordering::SeqCst)
    }
}
