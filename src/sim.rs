//! The time loop: rod loads (CPU) → fluid backend → rod update, and the
//! observers that write what the scene asks for.

use crate::backend::{FluidBackend, RodCoupling, RodVelocity};
use crate::output::{Diagnostics, RunDir};
use crate::rod::{Loads, Rod, topology};
use crate::scene::Scene;
use anyhow::Result;
use serde::Serialize;
use std::time::Instant;

/// Why a run stopped before its end.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("run stopped at step {step} (t = {time} s): {what}")]
pub struct Blowup {
    pub step: u64,
    pub time: f64,
    pub what: String,
}

pub struct Simulation {
    pub scene: Scene,
    pub rod: Rod,
    /// Physical δ width c of the rod.
    pub delta_width: f64,
    pub backend: Box<dyn FluidBackend>,
    /// Steps taken so far; the state is at time `step · Δt`.
    pub step: u64,
    loads: Loads,
    velocity: Vec<RodVelocity>,
    /// max |U_k| of the last step (for the per-step CFL check).
    last_rod_speed: f64,
}

impl Simulation {
    /// Build the initial rod of a validated scene; the fluid starts at rest.
    pub fn new(scene: &Scene, backend: Box<dyn FluidBackend>) -> Simulation {
        let scene = scene.resolved();
        let (ring, material, delta_width) = scene.rod_setup(0);
        let rod = ring.build(material);
        Simulation {
            scene,
            rod,
            delta_width,
            backend,
            step: 0,
            loads: Loads::default(),
            velocity: Vec::new(),
            last_rod_speed: 0.0,
        }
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
        let coupling = RodCoupling {
            positions: &self.rod.x,
            force: &self.loads.force,
            torque: &self.loads.torque,
            ds: self.rod.ds,
            delta_width: self.delta_width,
        };
        let step = self.step + 1;
        let time = step as f64 * dt;
        self.backend
            .step(&[coupling], &mut self.velocity)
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
        self.step = step;
        self.last_rod_speed = speed;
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

/// run.json.
#[derive(Clone, Debug, Serialize)]
pub struct RunInfo {
    pub ibrod_version: String,
    pub scene_key: String,
    pub scene: Scene,
    pub backend: String,
    pub started: String,
    pub finished: Option<String>,
    /// "running", "completed" or "stopped: <reason>".
    pub status: String,
    pub steps_requested: u64,
    pub steps_done: u64,
    pub time_reached: f64,
    pub wall_seconds: f64,
    pub steps_per_second: f64,
    pub warnings: Vec<String>,
    /// (L_end − L_0) / L_0 of the rod length, the paper keeps it under 2%.
    pub length_drift: Option<f64>,
}

/// Progress as the loop reports it.
pub struct Progress {
    pub step: u64,
    pub steps: u64,
    pub time: f64,
}

/// Run `sim` for `steps` steps, writing diagnostics and snapshots into
/// `dir`. run.json is written at the start and rewritten at the end, also
/// when the run stops early; then the error is returned.
pub fn run(
    sim: &mut Simulation,
    dir: &mut RunDir,
    info: &mut RunInfo,
    steps: u64,
    progress: &mut dyn FnMut(&Progress),
) -> Result<()> {
    let out = sim.scene.output;
    let start = Instant::now();
    info.steps_requested = steps;
    dir.write_run_json(info)?;
    let first = sim.diagnostics();
    let length0 = first.length;
    dir.write_diagnostics(&first)?;
    if out.rod_every > 0 {
        dir.write_rod(sim.step, &sim.rod)?;
    }
    let mut result = Ok(());
    let end_step = sim.step + steps;
    while sim.step < end_step {
        if let Err(e) = sim.step() {
            // The failing state is what the user needs to see: record it.
            let d = sim.diagnostics();
            dir.write_diagnostics(&d)?;
            if out.rod_every > 0 {
                dir.write_rod(sim.step, &sim.rod)?;
            }
            result = Err(anyhow::Error::new(e));
            break;
        }
        let last = sim.step == end_step;
        if sim.step % out.diagnostics_every == 0 || last {
            let d = sim.diagnostics();
            dir.write_diagnostics(&d)?;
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
            dir.write_rod(sim.step, &sim.rod)?;
        }
        progress(&Progress {
            step: sim.step,
            steps: end_step,
            time: sim.time(),
        });
    }
    let wall = start.elapsed().as_secs_f64();
    let done = sim.step - (end_step - steps);
    info.finished =
        Some(humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string());
    info.steps_done = done;
    info.time_reached = sim.time();
    info.wall_seconds = wall;
    info.steps_per_second = if wall > 0.0 { done as f64 / wall } else { 0.0 };
    info.length_drift = Some((sim.rod.length() - length0) / length0);
    info.status = match &result {
        Ok(()) => "completed".into(),
        Err(e) => format!("stopped: {e:#}"),
    };
    dir.write_run_json(info)?;
    result
}

fn non_finite(d: &Diagnostics) -> Option<String> {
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
