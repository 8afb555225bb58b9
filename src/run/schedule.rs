//! When a writer runs: every n steps, at the start, at the end, on a stop.

/// How a run ends early.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopKind {
    /// A check stopped it (non-finite state, CFL) or the backend failed:
    /// the failing state is what the user needs to see.
    Blowup,
    /// Ctrl-C: the state is fine; a checkpoint lets it continue.
    Interrupt,
    /// An output could not be written.
    WriteFailure,
}

/// What just happened, for a writer to decide whether it is due.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Moment {
    /// Step 0 of a fresh run.
    Start,
    /// After a step that is not the last.
    Step(u64),
    /// After the last step.
    End(u64),
    /// The run stops early at the current step.
    Stop(StopKind),
    /// A checkpoint was asked for (SIGUSR1) after this step; the run goes on.
    Checkpoint(u64),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Schedule {
    /// Every this many steps (0: never by count).
    pub every: u64,
    pub at_start: bool,
    pub at_end: bool,
    pub on_blowup: bool,
    /// On an interrupt and on a requested checkpoint: what a run needs to
    /// be continued.
    pub on_interrupt: bool,
}

impl Schedule {
    /// Never due (a writer that only acts in start/resume/finish).
    pub const NEVER: Schedule = Schedule {
        every: 0,
        at_start: false,
        at_end: false,
        on_blowup: false,
        on_interrupt: false,
    };

    /// Every `n` steps, at the start and at the end (what snapshots want);
    /// `n = 0` is never.
    pub fn snapshots(n: u64) -> Schedule {
        Schedule {
            every: n,
            at_start: n > 0,
            at_end: n > 0,
            ..Schedule::NEVER
        }
    }

    pub fn on_blowup(mut self) -> Schedule {
        self.on_blowup = self.every > 0;
        self
    }

    pub fn due(&self, m: Moment) -> bool {
        let every = |s: u64| self.every > 0 && s % self.every == 0;
        match m {
            Moment::Start => self.at_start,
            Moment::Step(s) => every(s),
            Moment::End(s) => self.at_end || every(s),
            Moment::Stop(StopKind::Blowup) => self.on_blowup,
            Moment::Stop(StopKind::Interrupt) | Moment::Checkpoint(_) => self.on_interrupt,
            Moment::Stop(StopKind::WriteFailure) => false,
        }
    }
}
