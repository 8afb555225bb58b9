//! `ibrod run` and `ibrod resume`, and the time loop's display they share.

use super::{BackendArgs, CONTROL, GpuArgs, catch_signals, in_loop, stamped};
use crate::fluid::BackendKind;
use crate::output::slug;
use crate::run::{Ending, Progress};
use crate::scene::{Scene, check_step_count, num, steps_for};
use crate::session::Session;
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene name or file.
    #[arg(default_value = "quick")]
    scene: String,
    /// Output directory (default: ./runs/<scene>-<start time>).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    backend: BackendArgs,
    /// Stop at this simulated time (s) instead of the scene's time.end.
    #[arg(long, conflicts_with = "steps", allow_negative_numbers = true)]
    end: Option<f64>,
    /// Take exactly this many steps.
    #[arg(long, allow_negative_numbers = true)]
    steps: Option<u64>,
    /// Write into a non-empty output directory.
    #[arg(long)]
    force: bool,
}

impl RunArgs {
    pub fn exec(self) -> Result<()> {
        catch_signals();
        let (key, scene) = Scene::load(&self.scene)?;
        let steps = match (self.steps, self.end) {
            (Some(n), _) => {
                check_step_count(n, &format!("--steps {n}"))?;
                n
            }
            (None, Some(t)) => {
                if !(t.is_finite() && t > 0.0) {
                    anyhow::bail!("--end {}: must be a finite time > 0 s", num(t));
                }
                let n = steps_for(t, scene.time.dt);
                let what = format!("--end {} with time.dt = {} s", num(t), num(scene.time.dt));
                check_step_count(n, &what)?;
                n
            }
            (None, None) => scene.steps(),
        };
        let out = self.out.unwrap_or_else(|| stamped(&slug(&key)));
        for w in scene.warnings() {
            eprintln!("warning: {w}");
        }
        let backend = self.backend.backend();
        let mut session = Session::create(&key, &scene, &backend, steps, &out, self.force)?;
        println!(
            "ibrod: scene '{key}' ({}), {steps} steps on {}",
            scene.name,
            session.sim.backend.describe()
        );
        println!("ibrod: writing to {}", out.display());
        drive(&mut session)
    }
}

#[derive(clap::Args)]
pub struct ResumeArgs {
    /// The run directory.
    dir: PathBuf,
    /// Backend for the continuation (default: the one the run used).
    #[arg(long, value_enum)]
    backend: Option<BackendKind>,
    #[command(flatten)]
    gpu: GpuArgs,
}

impl ResumeArgs {
    /// Continue a stopped run from its newest intact checkpoint, appending
    /// to the same outputs.
    pub fn exec(self) -> Result<()> {
        catch_signals();
        let mut session = Session::resume(&self.dir, self.backend, &self.gpu.options())?;
        for n in &session.notes {
            eprintln!("warning: {n}");
        }
        let info = &session.info;
        println!(
            "ibrod: resuming '{}' at step {} (t = {} s) to step {} on {}",
            info.scene_key,
            session.sim.step,
            session.sim.time(),
            info.end_step,
            info.backend
        );
        drive(&mut session)
    }
}

/// The time loop to the session's end step, with a progress bar (or log
/// lines) and the signals' stops and checkpoints, and the lines that say
/// how it ended.
fn drive(session: &mut Session) -> Result<()> {
    let end_step = session.info.end_step;
    let first = session.sim.step;
    let interactive = std::io::stderr().is_terminal();
    let bar = interactive.then(|| {
        let b = ProgressBar::new(end_step);
        b.set_position(first);
        b.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} steps  t = {msg} s  {per_sec}  ETA {eta}",
            )
            .expect("valid template"),
        );
        b
    });
    let t0 = Instant::now();
    let mut last_log = Instant::now();
    let mut report = |p: &Progress| {
        if let Some(b) = &bar {
            b.set_position(p.step);
            b.set_message(format!("{:.2}", p.time));
        } else if last_log.elapsed().as_secs_f64() >= 10.0 || p.step == p.steps {
            last_log = Instant::now();
            let rate = (p.step - first) as f64 / t0.elapsed().as_secs_f64().max(1e-9);
            let eta = (p.steps - p.step) as f64 / rate.max(1e-9);
            eprintln!(
                "step {}/{}  t = {:.3} s  {rate:.1} steps/s  ETA {eta:.0} s",
                p.step, p.steps, p.time
            );
        }
    };
    let outcome = in_loop(|| session.run(&CONTROL, &mut report));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let info = &session.info;
    let dir = session
        .dir
        .as_ref()
        .map(|d| d.path.display().to_string())
        .unwrap_or_default();
    let drift = info.length_drift.unwrap_or(0.0) * 100.0;
    println!(
        "ibrod: at step {} (t = {:.4} s) after {:.1} s ({:.1} steps/s); rod length changed by {drift:+.3}%",
        info.steps_done, info.time_reached, info.wall_seconds, info.steps_per_second
    );
    println!("ibrod: outputs in {dir}");
    for u in &outcome.unwritten {
        eprintln!("ibrod: could not write {u}");
    }
    if !matches!(outcome.ending, Ending::Completed) {
        eprintln!("ibrod: kept in {dir}:");
        for k in &outcome.kept {
            eprintln!("  {k}");
        }
    }
    if outcome.is_completed() && !outcome.unwritten.is_empty() {
        anyhow::bail!(
            "the run completed but {} output(s) could not be written (listed above)",
            outcome.unwritten.len()
        );
    }
    outcome.into_result()
}
