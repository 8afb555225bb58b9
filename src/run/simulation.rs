//! The time loop: rod loads (CPU) → fluid backend → rod update, and the
//! observers that write what the scene asks for (diagnostics, snapshots,
//! frames, fields, checkpoints), each only when the scene asks.

use crate::fluid::{FluidBackend, RodCoupling, RodVelocity};
use crate::output::checkpoint::{self, Checkpoint, Header};
use crate::output::{Diagnostics, RunDir};
use crate::rod::{Loads, Rod, topology};
use crate::scene::Scene;
use anyhow::Result;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Why a run stopped before its end.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("run stopped at step {step} (t = {time} s): {what}")]
pub struct Blowup {
    pub step: u64,
    pub time: f64,
    pub what: String,
}

/// The user interrupted the run (Ctrl-C); a checkpoint was written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "interrupted at step {step} (t = {time} s); a checkpoint was written: continue with `ibrod resume {dir}`"
)]
pub struct Interrupted {
    pub step: u64,
    pub time: f64,
    pub dir: String,
}

/// Samples of tracer trails kept for drawing (oldest dropped first).
pub const TRAIL_LEN: usize = 40;

pub struct Simulation {
    pub scene: Scene,
    pub scene_key: String,
    pub rod: Rod,
    /// Physical δ width c of the rod.
    pub delta_width: f64,
    pub backend: Box<dyn FluidBackend>,
    /// Steps taken so far; the state is at time `step · Δt`.
    pub step: u64,
    /// Fluid markers, advected with the interpolated velocity.
    pub tracers: Vec<DVec3>,
    /// Recent tracer positions, oldest first, for fading trails.
    pub trails: Vec<Vec<DVec3>>,
    /// U, W of the rod from the last step (for snapshots).
    pub last_velocity: RodVelocity,
    loads: Loads,
    velocity: Vec<RodVelocity>,
    tracer_zero: Vec<DVec3>,
}

impl Simulation {
    /// Build the initial rod of a validated scene; the fluid starts at rest.
    pub fn new(scene: &Scene, backend: Box<dyn FluidBackend>) -> Simulation {
        let scene = scene.resolved();
        let (ring, material, delta_width) = scene.rod_setup(0);
        let rod = ring.build(material);
        let tracers = seed_tracers(&rod, delta_width, scene.output.tracers);
        Simulation::assemble(
            scene,
            String::new(),
            rod,
            delta_width,
            backend,
            0,
            tracers,
            None,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        scene: Scene,
        scene_key: String,
        rod: Rod,
        delta_width: f64,
        backend: Box<dyn FluidBackend>,
        step: u64,
        tracers: Vec<DVec3>,
        trails: Option<Vec<Vec<DVec3>>>,
    ) -> Simulation {
        let n = tracers.len();
        let trails = trails.unwrap_or_else(|| tracers.iter().map(|p| vec![*p]).collect());
        Simulation {
            scene,
            scene_key,
            rod,
            delta_width,
            backend,
            step,
            tracers,
            trails,
            last_velocity: RodVelocity::default(),
            loads: Loads::default(),
            velocity: Vec::new(),
            tracer_zero: vec![DVec3::ZERO; n],
        }
    }

    /// Continue from a checkpoint on `backend` (which gets the saved uⁿ).
    pub fn from_checkpoint(
        ck: Checkpoint,
        mut backend: Box<dyn FluidBackend>,
    ) -> Result<Simulation> {
        let scene = ck.header.scene.resolved();
        let (ring, material, delta_width) = scene.rod_setup(0);
        anyhow::ensure!(
            ck.x.len() == ring.points,
            "checkpoint has {} rod points but the scene has {}",
            ck.x.len(),
            ring.points
        );
        backend.upload_velocity(&ck.velocity)?;
        let mut rod = ring.build(material);
        rod.x = ck.x;
        rod.triad = ck.triad;
        Ok(Simulation::assemble(
            scene,
            ck.header.scene_key,
            rod,
            delta_width,
            backend,
            ck.header.step,
            ck.tracers,
            Some(ck.trails),
        ))
    }

    /// Everything the next step needs.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        Ok(Checkpoint {
            header: Header {
                step: self.step,
                scene_key: self.scene_key.clone(),
                scene: self.scene.clone(),
                precision: self.backend.precision(),
                cells: self.scene.domain.cells,
                points: self.rod.points(),
                tracers: self.tracers.len(),
            },
            x: self.rod.x.clone(),
            triad: self.rod.triad.clone(),
            velocity: self.backend.download_velocity()?,
            tracers: self.tracers.clone(),
            trails: self.trails.clone(),
        })
    }

    pub fn time(&self) -> f64 {
        // Multiplying, not accumulating, keeps t exact at round numbers.
        self.step as f64 * self.scene.time.dt
    }

    /// One time step (51)-(62). Checks the new state: non-finite values or a
    /// CFL number above 1 (from the rod velocities, which is where the flow
    /// is fastest) stop the run.
    pub fn step(&mut self) -> Result<(), Blowup> {
        let dt = self.scene.time.dt;
        self.rod.loads_into(&mut self.loads);
        let rod = RodCoupling {
            positions: &self.rod.x,
            force: &self.loads.force,
            torque: &self.loads.torque,
            ds: self.rod.ds,
            delta_width: self.delta_width,
        };
        // Tracers ride along as a load-free "rod": they spread nothing and
        // get the same interpolated velocity a rod point would.
        let tracers = RodCoupling {
            positions: &self.tracers,
            force: &self.tracer_zero,
            torque: &self.tracer_zero,
            ds: self.rod.ds,
            delta_width: self.delta_width,
        };
        let step = self.step + 1;
        let time = step as f64 * dt;
        let couplings = [rod, tracers];
        let couplings = if self.tracers.is_empty() {
            &couplings[..1]
        } else {
            &couplings[..]
        };
        self.backend
            .step(couplings, &mut self.velocity)
            .map_err(|e| Blowup {
                step,
                time,
                what: format!("fluid backend failed: {e:#}"),
            })?;
        let v = &self.velocity[0];
        let mut speed: f64 = 0.0;
        for (u, w) in v.u.iter().zip(&v.w) {
            if !(u.is_finite() && w.is_finite()) {
                return Err(Blowup {
                    step,
                    time,
                    what: "the interpolated rod velocity became non-finite (NaN or infinite); \
                           the time step is too large for these moduli: lower time.dt"
                        .into(),
                });
            }
            speed = speed.max(u.length());
        }
        self.rod.advance(&v.u, &v.w, dt);
        if let Some(t) = self.velocity.get(1) {
            for (p, u) in self.tracers.iter_mut().zip(&t.u) {
                *p += dt * *u;
            }
        }
        std::mem::swap(&mut self.last_velocity, &mut self.velocity[0]);
        self.step = step;
        let cfl = speed * dt / self.scene.grid().h();
        if cfl > 1.0 {
            return Err(Blowup {
                step,
                time,
                what: format!(
                    "CFL number max|U| Δt / h = {cfl:.3} exceeds 1 (max |U| = {speed:.4} cm/s); \
                     lower time.dt below {:.3e} s",
                    dt / cfl
                ),
            });
        }
        Ok(())
    }

    /// Append the tracers' positions to their trails.
    pub fn sample_trails(&mut self) {
        for (t, p) in self.trails.iter_mut().zip(&self.tracers) {
            if t.len() == TRAIL_LEN {
                t.remove(0);
            }
            t.push(*p);
        }
    }

    /// The diagnostics of DESIGN.md §1 for the current state.
    pub fn diagnostics(&self) -> Diagnostics {
        let fluid = self.backend.summary();
        let h = self.scene.grid().h();
        let twist = topology::twist(&self.rod);
        let writhe = topology::writhe(&self.rod.x);
        Diagnostics {
            step: self.step,
            time: self.time(),
            length: self.rod.length(),
            elastic_energy: self.rod.elastic_energy(),
            kinetic_energy: fluid.kinetic_energy,
            max_speed: fluid.max_speed,
            cfl: fluid.max_speed * self.scene.time.dt / h,
            twist,
            writhe,
            link: twist + writhe,
            min_distance: topology::min_distance(&self.rod.x, self.contact_skip()),
        }
    }

    /// Pairs of points closer along the rod than 4c (the δ support) are
    /// neighbours, not contacts, for the minimum-distance diagnostic.
    pub fn contact_skip(&self) -> usize {
        ((4.0 * self.delta_width / self.rod.ds).ceil() as usize).max(1)
    }
}

/// Tracers start at random points in a shell 1c–3c around random rod
/// points (deterministic: the same scene seeds the same markers).
fn seed_tracers(rod: &Rod, c: f64, count: usize) -> Vec<DVec3> {
    let mut state: u64 = 0x1B0D_5EED;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            let k = ((next() * rod.x.len() as f64) as usize).min(rod.x.len() - 1);
            let dir = loop {
                let d = DVec3::new(2.0 * next() - 1.0, 2.0 * next() - 1.0, 2.0 * next() - 1.0);
                let l = d.length();
                if l > 1e-3 && l <= 1.0 {
                    break d / l;
                }
            };
            rod.x[k] + dir * c * (1.0 + 2.0 * next())
        })
        .collect()
}

/// The paper keeps the rod length within 2% (section 5); a run that drifts
/// further warns.
pub const MAX_LENGTH_DRIFT: f64 = 0.02;

/// run.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunInfo {
    pub ibrod_version: String,
    pub scene_key: String,
    pub scene: Scene,
    pub backend_kind: crate::fluid::BackendKind,
    pub backend: String,
    /// The GPU FFT the run used; a resume with `--fft auto` keeps it.
    #[serde(default)]
    pub fft: Option<String>,
    pub started: String,
    pub finished: Option<String>,
    /// "running", "completed", "interrupted: …" or "stopped: <reason>".
    pub status: String,
    /// The step the run is to reach.
    pub end_step: u64,
    pub steps_done: u64,
    pub time_reached: f64,
    /// Wall time of this invocation (a resumed run counts from its resume).
    pub wall_seconds: f64,
    pub steps_per_second: f64,
    pub warnings: Vec<String>,
    /// Rod length at step 0.
    pub initial_length: Option<f64>,
    /// (L_end − L_0) / L_0 of the rod length; the paper keeps it under 2%.
    pub length_drift: Option<f64>,
    /// Steps at which the run was resumed from a checkpoint.
    #[serde(default)]
    pub resumed_at: Vec<u64>,
    /// Self-crossings seen by the detector: Lk jumped between two
    /// diagnostic rows, so the rod passed through itself in between.
    #[serde(default)]
    pub crossings: Vec<Crossing>,
}

impl RunInfo {
    /// The record of a fresh run of `scene` (key `scene_key`) to `end_step`
    /// on `backend`, started now.
    pub fn new(
        scene_key: &str,
        scene: &Scene,
        backend_kind: crate::fluid::BackendKind,
        backend: &dyn FluidBackend,
        end_step: u64,
    ) -> RunInfo {
        RunInfo {
            ibrod_version: env!("CARGO_PKG_VERSION").into(),
            scene_key: scene_key.into(),
            scene: scene.resolved(),
            backend_kind,
            backend: backend.describe(),
            fft: backend.fft().map(str::to_string),
            started: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
            finished: None,
            status: "running".into(),
            end_step,
            steps_done: 0,
            time_reached: 0.0,
            wall_seconds: 0.0,
            steps_per_second: 0.0,
            warnings: scene.warnings(),
            initial_length: None,
            length_drift: None,
            resumed_at: Vec::new(),
            crossings: Vec::new(),
        }
    }
}

/// One detected self-crossing.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Crossing {
    /// The first diagnostic step after the crossing, and its time.
    pub step: u64,
    pub time: f64,
    /// The previous diagnostic step (the crossing happened in between).
    pub after_step: u64,
    pub link_before: f64,
    pub link_after: f64,
    /// Minimum self-distance at the two rows, cm.
    pub min_distance_before: f64,
    pub min_distance_after: f64,
}

/// Progress as the loop reports it.
pub struct Progress {
    pub step: u64,
    pub steps: u64,
    pub time: f64,
}

/// What the loop calls besides the built-in writers (frames, fields): each
/// gets the simulation after the steps the scene asks for.
pub trait Observer {
    /// Called at step 0 of a fresh run and after every step.
    fn observe(&mut self, sim: &Simulation, dir: &RunDir) -> Result<()>;
}

/// Run `sim` until step `end_step`, writing diagnostics, snapshots and
/// checkpoints into `dir`. run.json is written at the start and rewritten
/// at the end, also when the run stops early; then the error is returned.
/// `stop` is polled every step (Ctrl-C): when set, a checkpoint is written
/// and the run ends with [`Interrupted`].
pub fn run(
    sim: &mut Simulation,
    dir: &mut RunDir,
    info: &mut RunInfo,
    end_step: u64,
    observers: &mut [Box<dyn Observer>],
    stop: &AtomicBool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<()> {
    let out = sim.scene.output;
    let start = Instant::now();
    let first_step = sim.step;
    info.end_step = end_step;
    info.status = "running".into();
    dir.write_run_json(info)?;
    // The last diagnostic row, for the self-crossing detector; a resumed run
    // takes it from the diagnostics already on disk.
    let mut last_row: Option<Diagnostics> = dir.last_diagnostics();
    if sim.step == 0 {
        let first = sim.diagnostics();
        last_row = Some(first);
        info.initial_length = Some(first.length);
        dir.write_diagnostics(&first)?;
        if out.rod_every > 0 {
            dir.write_rod(sim.step, &sim.rod, None)?;
        }
        if out.fields_every > 0 {
            dir.write_fields(
                sim.step,
                &sim.scene.grid(),
                &sim.backend.download_velocity()?,
            )?;
        }
        for o in observers.iter_mut() {
            o.observe(sim, dir)?;
        }
    }
    let trail_every = (out.frames_every / 4).max(1);
    let mut result = Ok(());
    while sim.step < end_step {
        if stop.load(Ordering::SeqCst) {
            let path = checkpoint::write(&dir.path, &sim.checkpoint()?)?;
            eprintln!("ibrod: wrote {}", path.display());
            result = Err(anyhow::Error::new(Interrupted {
                step: sim.step,
                time: sim.time(),
                dir: dir.path.display().to_string(),
            }));
            break;
        }
        if let Err(e) = sim.step() {
            // The failing state is what the user needs to see: record it.
            let d = sim.diagnostics();
            dir.write_diagnostics(&d)?;
            if out.rod_every > 0 {
                dir.write_rod(sim.step, &sim.rod, Some(&sim.last_velocity))?;
            }
            result = Err(anyhow::Error::new(e));
            break;
        }
        let last = sim.step == end_step;
        if !sim.tracers.is_empty() && sim.step % trail_every == 0 {
            sim.sample_trails();
        }
        if sim.step % out.diagnostics_every == 0 || last {
            let d = sim.diagnostics();
            dir.write_diagnostics(&d)?;
            if let Some(prev) = last_row
                && let Some(jump) = topology::crossing(prev.link, d.link)
            {
                eprintln!(
                    "warning: the rod passed through itself between step {} and step {} (t = {} s): Lk went \
                     from {:.3} to {:.3} ({jump:+}); the rod is under-resolved (use more points or a smaller time.dt)",
                    prev.step, d.step, d.time, prev.link, d.link
                );
                info.crossings.push(Crossing {
                    step: d.step,
                    time: d.time,
                    after_step: prev.step,
                    link_before: prev.link,
                    link_after: d.link,
                    min_distance_before: prev.min_distance,
                    min_distance_after: d.min_distance,
                });
            }
            last_row = Some(d);
            if let Some(what) = non_finite(&d) {
                result = Err(anyhow::Error::new(Blowup {
                    step: sim.step,
                    time: sim.time(),
                    what,
                }));
                break;
            }
            if d.cfl > 1.0 {
                result = Err(anyhow::Error::new(Blowup {
                    step: sim.step,
                    time: sim.time(),
                    what: format!(
                        "CFL number of the fluid max|u| Δt / h = {:.3} exceeds 1; lower time.dt",
                        d.cfl
                    ),
                }));
                break;
            }
        }
        if out.rod_every > 0 && (sim.step % out.rod_every == 0 || last) {
            dir.write_rod(sim.step, &sim.rod, Some(&sim.last_velocity))?;
        }
        if out.fields_every > 0 && (sim.step % out.fields_every == 0 || last) {
            dir.write_fields(
                sim.step,
                &sim.scene.grid(),
                &sim.backend.download_velocity()?,
            )?;
        }
        for o in observers.iter_mut() {
            o.observe(sim, dir)?;
        }
        if out.checkpoint_every > 0 && sim.step % out.checkpoint_every == 0 {
            checkpoint::write(&dir.path, &sim.checkpoint()?)?;
        }
        progress(&Progress {
            step: sim.step,
            steps: end_step,
            time: sim.time(),
        });
    }
    let wall = start.elapsed().as_secs_f64();
    let done = sim.step - first_step;
    info.finished =
        Some(humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string());
    info.steps_done = sim.step;
    info.time_reached = sim.time();
    info.wall_seconds = wall;
    info.steps_per_second = if wall > 0.0 { done as f64 / wall } else { 0.0 };
    info.length_drift = info.initial_length.map(|l0| (sim.rod.length() - l0) / l0);
    if let Some(d) = info.length_drift
        && d.abs() > MAX_LENGTH_DRIFT
    {
        let w = format!(
            "the rod length changed by {:+.2}% (the paper keeps it within {}%): the rod is stretched more than \
             the model resolves; use more points, a smaller time.dt or a larger stretch_modulus",
            d * 100.0,
            MAX_LENGTH_DRIFT * 100.0
        );
        eprintln!("warning: {w}");
        info.warnings.push(w);
    }
    info.status = match &result {
        Ok(()) => "completed".into(),
        Err(e) if e.is::<Interrupted>() => format!("interrupted: {e:#}"),
        Err(e) => format!("stopped: {e:#}"),
    };
    dir.write_run_json(info)?;
    result
}

/// The first diagnostic that is not finite, as a message for the stop.
pub fn non_finite(d: &Diagnostics) -> Option<String> {
    let fields = [
        ("length", d.length),
        ("elastic_energy", d.elastic_energy),
        ("kinetic_energy", d.kinetic_energy),
        ("max_speed", d.max_speed),
        ("twist", d.twist),
        ("writhe", d.writhe),
    ];
    fields.iter().find(|(_, v)| !v.is_finite()).map(|(k, v)| {
        format!("diagnostic {k} became {v}; the state is no longer finite: lower time.dt or check the moduli")
    })
}
