//! The simulation: the state of one run (rod, fluid backend, tracers) and
//! its time step (51)-(62). No I/O and no stop policy: what to check and
//! what to write after a step is the runner's business.

use crate::fluid::{FluidBackend, RodCoupling, RodVelocity};
use crate::output::Diagnostics;
use crate::output::checkpoint::{Checkpoint, Header};
use crate::rod::{Loads, Rod, topology};
use crate::scene::Scene;
use anyhow::Result;
use glam::DVec3;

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
    /// Steps between trail samples: four per frame, so trails are smooth in
    /// every frame the scene draws.
    trail_every: u64,
    loads: Loads,
    velocity: Vec<RodVelocity>,
    tracer_zero: Vec<DVec3>,
}

/// What one step measured of itself, for the checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step that was attempted (`sim.step` after it when `applied`).
    pub step: u64,
    /// max_k |U_k|; NaN or infinite when some U_k or W_k was not finite.
    pub max_rod_speed: f64,
    /// False when the interpolated velocity was not finite: the rod was
    /// then left as it was, so the last finite state can be inspected.
    pub applied: bool,
}

impl Simulation {
    /// Build the initial rod of a validated scene; the fluid starts at rest.
    pub fn new(scene: &Scene, backend: Box<dyn FluidBackend>) -> Simulation {
        let scene = scene.resolved();
        let (ring, material, delta_width) = scene.rod_setup(0);
        let rod = ring.build(material);
        let tracers = seed_tracers(&rod, delta_width, scene.output.tracers);
        Simulation::assemble(scene, rod, delta_width, backend, 0, tracers, None)
    }

    fn assemble(
        scene: Scene,
        rod: Rod,
        delta_width: f64,
        backend: Box<dyn FluidBackend>,
        step: u64,
        tracers: Vec<DVec3>,
        trails: Option<Vec<Vec<DVec3>>>,
    ) -> Simulation {
        let n = tracers.len();
        let trails = trails.unwrap_or_else(|| tracers.iter().map(|p| vec![*p]).collect());
        let trail_every = (scene.output.frames_every / 4).max(1);
        Simulation {
            scene,
            scene_key: String::new(),
            rod,
            delta_width,
            backend,
            step,
            tracers,
            trails,
            last_velocity: RodVelocity::default(),
            trail_every,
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
        let mut sim = Simulation::assemble(
            scene,
            rod,
            delta_width,
            backend,
            ck.header.step,
            ck.tracers,
            Some(ck.trails),
        );
        sim.scene_key = ck.header.scene_key;
        Ok(sim)
    }

    /// Everything the next step needs.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        Ok(Checkpoint {
            header: Header {
                step: self.step,
                scene_key: self.scene_key.clone(),
                scene_hash: crate::output::checkpoint::scene_hash(&self.scene),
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

    /// One time step (51)-(62): rod loads at level n, the fluid step, then
    /// X += Δt U, D ← R(W) D. Tracers move with the same interpolated
    /// velocity. A non-finite U or W is reported and not applied.
    pub fn step(&mut self) -> Result<StepReport> {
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
        let couplings = [rod, tracers];
        let couplings = if self.tracers.is_empty() {
            &couplings[..1]
        } else {
            &couplings[..]
        };
        self.backend.step(couplings, &mut self.velocity)?;
        let v = &self.velocity[0];
        let mut speed: f64 = 0.0;
        for (u, w) in v.u.iter().zip(&v.w) {
            if !(u.is_finite() && w.is_finite()) {
                return Ok(StepReport {
                    step,
                    max_rod_speed: f64::NAN,
                    applied: false,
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
        if !self.tracers.is_empty() && step % self.trail_every == 0 {
            self.sample_trails();
        }
        Ok(StepReport {
            step,
            max_rod_speed: speed,
            applied: true,
        })
    }

    /// Append the tracers' positions to their trails.
    fn sample_trails(&mut self) {
        for (t, p) in self.trails.iter_mut().zip(&self.tracers) {
            if t.len() == TRAIL_LEN {
                t.remove(0);
            }
            t.push(*p);
        }
    }

    /// The diagnostics of docs/numerics.md §11 for the current state.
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
