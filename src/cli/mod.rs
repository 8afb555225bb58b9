//! The `ibrod` command line (feature `cli`): one `Args` struct per command,
//! each with its own `exec`, the shared backend flags, the progress display,
//! the signal handlers, and the printer for the library's log records. The library below
//! it prints nothing and gives no command-line advice; the words a user
//! reads at a terminal are chosen here.

pub mod backend;
pub mod log;
mod run;
mod studies;
mod view;

pub use backend::{BackendArgs, GpuArgs};

use crate::run::{Control, Interrupted, StopCause};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::SystemTime;

#[derive(Parser)]
#[command(
    name = "ibrod",
    version,
    about = "Elastic rods with twist and bend in a viscous fluid (generalized IB method)"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: a built-in name (see `ibrod scenes`) or a path to a TOML file.
    Run(run::RunArgs),
    /// Continue a stopped run (Ctrl-C, kill, crash) from its newest checkpoint.
    Resume(run::ResumeArgs),
    /// Re-render frames from the rod snapshots of a finished run.
    Render(view::RenderArgs),
    /// Encode a run's frames into an MP4 with ffmpeg.
    Movie(view::MovieArgs),
    /// List the built-in scenes.
    Scenes,
    /// Version and available backends.
    Info,
    /// Measure ms per step of a backend on a twisted ring at several grid sizes.
    Bench(studies::BenchArgs),
    /// The paper's convergence study (Tables 3 and 4): run a ladder of grids, compare velocities in L².
    Converge(studies::ConvergeArgs),
    /// Run a scene over a grid of parameters, classify each final shape, write a table and a montage.
    Sweep(studies::SweepArgs),
    /// Find the largest stable time step of a scene by short trial runs.
    CheckDt(studies::CheckDtArgs),
}

impl Cli {
    fn exec(self) -> anyhow::Result<()> {
        match self.command {
            Command::Run(a) => a.exec(),
            Command::Resume(a) => a.exec(),
            Command::Render(a) => a.exec(),
            Command::Movie(a) => a.exec(),
            Command::Scenes => {
                view::scenes();
                Ok(())
            }
            Command::Info => {
                view::info();
                Ok(())
            }
            Command::Bench(a) => a.exec(),
            Command::Converge(a) => a.exec(),
            Command::Sweep(a) => a.exec(),
            Command::CheckDt(a) => a.exec(),
        }
    }
}

/// The whole program: parse, run the command, word its ending.
pub fn main() -> ExitCode {
    log::install();
    let cli = Cli::parse();
    exit(cli.exec())
}

/// The exit code and last line of a command's result.
pub fn exit(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A stop on a signal is not an error: the run can go on (exit code
        // 128 + the signal's number, as shells and schedulers expect).
        Err(e) if interrupted(&e).is_some() => {
            let i = interrupted(&e).expect("checked");
            let by = i
                .cause
                .signal()
                .map(|s| format!(" by {s}"))
                .unwrap_or_default();
            eprintln!(
                "ibrod: interrupted{by} at step {} (t = {} s); a checkpoint was written: continue with `ibrod resume {}`",
                i.step, i.time, i.dir
            );
            ExitCode::from(i.cause.exit_code())
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

pub fn interrupted(e: &anyhow::Error) -> Option<&Interrupted> {
    e.downcast_ref::<Interrupted>()
}

/// Set by the signal handlers; the time loop checkpoints and stops (or
/// checkpoints and goes on) when it sees it.
pub static CONTROL: Control = Control::new();

/// While a time loop runs: a repeated stop signal is then ignored, since
/// the loop is about to write (or is writing) the checkpoint the first one
/// asked for. Outside it (set-up) a second signal ends the process at once.
static IN_LOOP: AtomicBool = AtomicBool::new(false);

/// Mark the time loop as running while `f` runs.
pub fn in_loop<T>(f: impl FnOnce() -> T) -> T {
    IN_LOOP.store(true, Ordering::SeqCst);
    let out = f();
    IN_LOOP.store(false, Ordering::SeqCst);
    out
}

/// SIGINT (Ctrl-C) and SIGTERM (kill, Slurm, container runtimes) alike:
/// checkpoint after the current step and stop. SIGUSR1 (a batch
/// scheduler's warning before a time limit, `sbatch --signal=USR1@60`):
/// checkpoint after the current step and go on. Installed before a run's
/// set-up, so a signal during it stops the run at step 0 with a checkpoint.
pub fn catch_signals() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let stop = |signal: i32, cause: StopCause| {
            // SAFETY: the handler only touches atomics and, on a second
            // signal outside the time loop, calls `_exit`; both are
            // async-signal-safe.
            let _ = unsafe {
                signal_hook::low_level::register(signal, move || {
                    if !CONTROL.stop(cause) && !IN_LOOP.load(Ordering::SeqCst) {
                        signal_hook::low_level::exit(i32::from(cause.exit_code()));
                    }
                })
            };
        };
        stop(signal_hook::consts::SIGINT, StopCause::Sigint);
        stop(signal_hook::consts::SIGTERM, StopCause::Sigterm);
        #[cfg(unix)]
        // SAFETY: one atomic store.
        let _ = unsafe {
            signal_hook::low_level::register(signal_hook::consts::SIGUSR1, || CONTROL.checkpoint())
        };
    });
}

/// ./runs/<name>-<start time>: a default output path that never collides
/// with an earlier run's.
fn stamped(name: &str) -> PathBuf {
    let stamp = humantime::format_rfc3339_seconds(SystemTime::now())
        .to_string()
        .replace([':', '-'], "");
    PathBuf::from("runs").join(format!("{name}-{}", stamp.trim_end_matches('Z')))
}
