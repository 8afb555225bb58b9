//! The `ibrod` command line (feature `cli`): one `Args` struct per command,
//! each with its own `exec`, the shared backend flags, the progress display,
//! Ctrl-C, and the printer for the library's log records. The library below
//! it prints nothing and gives no command-line advice; the words a user
//! reads at a terminal are chosen here.

pub mod backend;
pub mod log;
mod run;
mod studies;
mod view;

pub use backend::{BackendArgs, GpuArgs};

use crate::run::Interrupted;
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
        // Ctrl-C is not an error: the run can go on (exit code 130, as shells expect).
        Err(e) if interrupted(&e).is_some() => {
            let i = interrupted(&e).expect("checked");
            eprintln!(
                "ibrod: interrupted at step {} (t = {} s); a checkpoint was written: continue with `ibrod resume {}`",
                i.step, i.time, i.dir
            );
            ExitCode::from(130)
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

/// Set by Ctrl-C; the time loop checkpoints and stops when it sees it.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// Ctrl-C sets STOP; a second Ctrl-C (while the checkpoint is written)
/// exits at once.
pub fn catch_ctrlc() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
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
