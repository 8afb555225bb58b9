//! Opening a run: the one place that turns a scene (or a run directory)
//! into a backend, a simulation, its writers and checks. Every command
//! (run, resume, sweep, validate, converge, check-dt, bench) starts here.

use crate::fluid::gpu::fluid::FftKind;
use crate::fluid::{Backend, BackendKind, FluidBackend, GpuOptions};
use crate::output::{RunDir, checkpoint, diagnostics, run_json, writers};
use crate::run::checks::{self, Check};
use crate::run::control::Control;
use crate::run::info::RunInfo;
use crate::run::runner::{Begin, Outcome, Progress, Runner, Writer};
use crate::run::schedule::Schedule;
use crate::run::simulation::Simulation;
use crate::scene::Scene;
use anyhow::Result;
use std::path::Path;

pub struct Session {
    pub sim: Simulation,
    pub info: RunInfo,
    /// None for runs that write nothing (bench, converge, check-dt).
    pub dir: Option<RunDir>,
    pub runner: Runner,
    /// Notes for the user from opening (skipped checkpoints, precision).
    pub notes: Vec<String>,
    /// Where [`Session::run`] ends: given once, when the run is opened
    /// (a resumed run's comes from its run.json).
    end_step: u64,
}

impl Session {
    /// A fresh run of `scene` (named `key`) to `end_step`, writing what the
    /// scene asks for into `out`.
    pub fn create(
        key: &str,
        scene: &Scene,
        backend: &Backend,
        end_step: u64,
        out: &Path,
        force: bool,
    ) -> Result<Session> {
        let fluid = scene.open_fluid(backend)?;
        let dir = RunDir::create(out, force)?;
        let mut sim = Simulation::new(scene, fluid);
        sim.scene_key = key.into();
        let mut info = RunInfo::new(
            key,
            &sim.scene,
            backend.kind,
            sim.backend.as_ref(),
            end_step,
        );
        let (writers, warnings) = writers::for_scene(&sim.scene, &dir)?;
        warn_all(&mut info, warnings);
        let runner = Runner {
            writers,
            checks: checks::standard(None),
            rows: writers::row_schedule(&sim.scene),
            begin: Begin::Fresh,
            dir_label: dir.path.display().to_string(),
        };
        Ok(Session {
            sim,
            info,
            dir: Some(dir),
            runner,
            notes: Vec::new(),
            end_step,
        })
    }

    /// Continue the run in `dir` from its newest intact checkpoint, on
    /// `kind` (default: the backend it ran on), appending to its outputs.
    pub fn resume(dir: &Path, kind: Option<BackendKind>, gpu: &GpuOptions) -> Result<Session> {
        let mut info = run_json::read(dir)?;
        let (ck, mut notes) = checkpoint::read_newest(dir)?;
        belongs_to(&ck.header, &info, dir)?;
        let kind = kind.unwrap_or(info.backend_kind);
        // Keep the FFT the run started with unless told otherwise: another FFT
        // rounds differently and the continuation would not be bitwise the same.
        let mut gpu = gpu.clone();
        if gpu.fft == FftKind::Auto
            && let Some(fft) = info.fft
        {
            gpu.fft = fft;
        }
        let fluid = ck.header.scene.open_fluid(&Backend { kind, gpu })?;
        let precision = fluid.precision();
        if precision != ck.header.precision {
            notes.push(format!(
                "the checkpoint holds {:?} fields and the {} backend {:?}; the continuation is not bitwise \
                 identical to an uninterrupted run",
                ck.header.precision,
                fluid.describe(),
                precision
            ));
        }
        let step = ck.header.step;
        let run_dir = RunDir::existing(dir)?;
        let sim = Simulation::from_checkpoint(ck, fluid)?;
        info.backend = sim.backend.describe();
        info.precision = Some(sim.backend.precision());
        info.adapter = sim.backend.adapter();
        info.resumed_at.push(step);
        let last_row = diagnostics::last_row_until(
            &run_dir.join("diagnostics.csv"),
            &sim.diagnostics_header(),
            step,
        )?;
        let (writers, warnings) = writers::for_scene(&sim.scene, &run_dir)?;
        warn_all(&mut info, warnings);
        let runner = Runner {
            writers,
            checks: checks::standard(last_row),
            rows: writers::row_schedule(&sim.scene),
            begin: Begin::Resumed,
            dir_label: run_dir.path.display().to_string(),
        };
        Ok(Session {
            end_step: info.end_step,
            sim,
            info,
            dir: Some(run_dir),
            runner,
            notes,
        })
    }

    /// A run that writes nothing (bench, converge, check-dt): the standard
    /// stops (non-finite state, CFL) and no diagnostic rows unless `rows`
    /// asks for them.
    pub fn detached(scene: &Scene, backend: &Backend, rows: Schedule) -> Result<Session> {
        let fluid = scene.open_fluid(backend)?;
        Ok(Session::detached_on(scene, backend.kind, fluid, rows))
    }

    /// [`Session::detached`] on a backend already built (e.g. one with
    /// profiling enabled).
    pub fn detached_on(
        scene: &Scene,
        kind: BackendKind,
        fluid: Box<dyn FluidBackend>,
        rows: Schedule,
    ) -> Session {
        Session::detached_from(Simulation::new(scene, fluid), kind, rows)
    }

    /// A run that writes nothing, of a simulation already built (one taken
    /// from a checkpoint, or given its own loads).
    pub fn detached_from(sim: Simulation, kind: BackendKind, rows: Schedule) -> Session {
        let steps = sim.scene.steps();
        let info = RunInfo::new("", &sim.scene, kind, sim.backend.as_ref(), steps);
        let runner = Runner {
            writers: Vec::new(),
            checks: vec![Box::new(checks::NonFinite), Box::new(checks::Cfl)],
            rows,
            begin: Begin::Fresh,
            dir_label: String::new(),
        };
        Session {
            sim,
            info,
            dir: None,
            runner,
            notes: Vec::new(),
            end_step: steps,
        }
    }

    pub fn add_writer(&mut self, w: Box<dyn Writer>) {
        self.runner.writers.push(w);
    }

    pub fn add_check(&mut self, c: Box<dyn Check>) {
        self.runner.checks.push(c);
    }

    /// Run to the end step the session was opened with (stops and
    /// checkpoints asked through `control`).
    pub fn run(&mut self, control: &Control, progress: &mut dyn FnMut(&Progress)) -> Outcome {
        let end = self.end_step;
        self.runner
            .run(&mut self.sim, &mut self.info, end, control, progress)
    }

    /// Advance to `step` with no Ctrl-C and no progress report; may be
    /// called again to go on (a study that samples a run in stages).
    pub fn run_quietly(&mut self, step: u64) -> Outcome {
        self.runner.run(
            &mut self.sim,
            &mut self.info,
            step,
            &Control::new(),
            &mut |_| {},
        )
    }
}

/// A checkpoint continues only the run it was written by: same scene (so
/// the same grid, Δt and rods) and, unless the user switches backends, the
/// same precision. A mismatch is refused, naming what differs.
fn belongs_to(h: &checkpoint::Header, info: &RunInfo, dir: &Path) -> Result<()> {
    let diff = checkpoint::scene_differences(&info.scene, &h.scene);
    if !diff.is_empty() {
        anyhow::bail!(
            "the newest checkpoint in {} is not from this run (its run.json): {}; \
             move the foreign checkpoint away or resume the run it belongs to",
            dir.display(),
            diff.join(", ")
        );
    }
    if h.step > info.end_step {
        anyhow::bail!(
            "the newest checkpoint in {} holds step {}, past this run's end at step {} (run.json's end_step): \
             it is not from this run; move it away to resume from the one before",
            dir.display(),
            h.step,
            info.end_step
        );
    }
    if let Some(p) = info.precision
        && p != h.precision
    {
        anyhow::bail!(
            "the newest checkpoint in {} holds {:?} fields but this run ran in {:?}: it is from another run",
            dir.display(),
            h.precision,
            p
        );
    }
    Ok(())
}

/// Print and record warnings from opening a run.
fn warn_all(info: &mut RunInfo, warnings: Vec<String>) {
    for w in warnings {
        log::warn!("{w}");
        info.warnings.push(w);
    }
}
