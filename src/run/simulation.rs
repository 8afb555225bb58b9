//! The simulation: the state of one run (rods, fluid backend, tracers) and
//! its time step (51)-(62). No I/O and no stop policy: what to check and
//! what to write after a step is the runner's business.

use super::row::{ClampRow, Diagnostics, RodRow};
use super::state::{Checkpoint, Header};
use crate::fluid::{FluidBackend, RodCoupling, RodVelocity};
use crate::rod::drive::{ClampLoad, Drive};
use crate::rod::steric::{Member, Steric, Touch};
use crate::rod::{Loads, Rod, linking, topology};
use crate::scene::{RodSetup, Scene, WritheMethod};
use anyhow::Result;
use glam::DVec3;

/// Samples of tracer trails kept for drawing (oldest dropped first).
pub const TRAIL_LEN: usize = 40;

pub struct Simulation {
    pub scene: Scene,
    pub scene_key: String,
    /// The scene's rods, in scene order.
    pub rods: Vec<SimRod>,
    pub backend: Box<dyn FluidBackend>,
    /// Steps taken so far; the state is at time `step · Δt`.
    pub step: u64,
    /// Fluid markers, advected with the interpolated velocity.
    pub tracers: Vec<DVec3>,
    /// Recent tracer positions, oldest first, for fading trails.
    pub trails: Vec<Vec<DVec3>>,
    /// Steps between trail samples: four per frame, so trails are smooth in
    /// every frame the scene draws.
    trail_every: u64,
    velocity: Vec<RodVelocity>,
    tracer_zero: Vec<DVec3>,
    /// Steric contact, in a scene with `[contact]`; None runs no contact code.
    pub contact: Option<SimContact>,
    /// Thermal noise (kT > 0); None runs no noise code.
    thermal: Option<crate::fluid::Thermal>,
    /// The overdamped drift's probes, in the Stokes limit with noise.
    drift: Option<super::drift::Drift>,
    /// Where the noise is sampled, in the Stokes limit with noise.
    noise_points: Option<super::noise_points::NoisePoints>,
    /// `thermal.integrator = "leimkuhler-matthews"` (Stokes limit only).
    lm: bool,
}

/// Steric contact between the rods that take part (`rod::steric`).
pub struct SimContact {
    pub steric: Steric,
    /// Indices of the rods that take part, in scene order.
    pub rods: Vec<usize>,
    /// The deepest overlap d − r seen at the start of a step (cm), and that
    /// step; 0 and None until a pair comes within d.
    pub largest_overlap: f64,
    pub largest_overlap_step: Option<u64>,
    /// Point forces of the last evaluation, per member (reused).
    forces: Vec<Vec<DVec3>>,
    /// The members' points at the last search, and its clearance: until a
    /// point has moved half of it from there, no pair is within d and the
    /// search is skipped (a Verlet skin; the forces are zero meanwhile).
    anchor: Vec<Vec<DVec3>>,
    clearance: f64,
}

/// The skin of the contact search, in d: pairs out to (1 + SKIN) d are
/// visited, so a step far from contact skips the search for many steps.
const SKIN: f64 = 1.0;

impl SimContact {
    fn new(scene: &Scene) -> Option<SimContact> {
        let steric = scene.steric()?;
        Some(SimContact {
            steric,
            rods: (0..scene.rod.len())
                .filter(|&i| scene.rod[i].in_contact())
                .collect(),
            largest_overlap: 0.0,
            largest_overlap_step: None,
            forces: Vec::new(),
            anchor: Vec::new(),
            clearance: 0.0,
        })
    }

    fn members<'a>(&self, rods: &'a [SimRod]) -> Vec<Member<'a>> {
        self.rods
            .iter()
            .map(|&i| Member::of(&rods[i].rod))
            .collect()
    }

    /// The contact energy and closest pair of the rods as they are.
    pub fn touch(&self, rods: &[SimRod], period: f64) -> Touch {
        self.steric
            .evaluate(&self.members(rods), Some(period), None)
    }

    /// Add the contact forces at level n (`step`) to the rods' loads: a
    /// point force F is the density F/Δs, as a clamp's is.
    fn apply(&mut self, rods: &mut [SimRod], period: f64, step: u64) {
        if self.anchor.len() == self.rods.len() {
            let moved = self
                .anchor
                .iter()
                .zip(&self.rods)
                .flat_map(|(a, &i)| {
                    a.iter()
                        .zip(&rods[i].rod.x)
                        .map(|(p, q)| p.distance_squared(*q))
                })
                .fold(0.0, f64::max)
                .sqrt();
            if 2.0 * moved < self.clearance {
                return;
            }
        }
        self.forces.resize_with(self.rods.len(), Vec::new);
        for (f, &i) in self.forces.iter_mut().zip(&self.rods) {
            f.clear();
            f.resize(rods[i].rod.x.len(), DVec3::ZERO);
        }
        let (touch, clearance) = self.steric.evaluate_with_skin(
            &self.members(rods),
            Some(period),
            Some(&mut self.forces),
            SKIN * self.steric.distance,
        );
        self.clearance = clearance;
        self.anchor.resize_with(self.rods.len(), Vec::new);
        for (a, &i) in self.anchor.iter_mut().zip(&self.rods) {
            a.clear();
            a.extend_from_slice(&rods[i].rod.x);
        }
        let overlap = self.steric.distance - touch.closest;
        if touch.pairs > 0 && overlap > self.largest_overlap {
            self.largest_overlap = overlap;
            self.largest_overlap_step = Some(step);
        }
        if touch.pairs == 0 {
            return;
        }
        for (f, &i) in self.forces.iter().zip(&self.rods) {
            let r = &mut rods[i];
            let inv_ds = 1.0 / r.rod.ds;
            for (load, fk) in r.loads.force.iter_mut().zip(f) {
                *load += *fk * inv_ds;
            }
        }
    }
}

/// One rod of a run: its name, state, δ width, and the velocity of its
/// last step.
pub struct SimRod {
    pub name: String,
    pub rod: Rod,
    /// Physical δ width c of the rod.
    pub delta_width: f64,
    /// U, W of the rod from the last step (for snapshots); empty before the
    /// first step.
    pub last_velocity: RodVelocity,
    /// Clamps, motors and body force; None for a free rod (which then runs
    /// none of their code).
    pub drive: Option<Drive>,
    /// Each clamp's load at the last step's time level.
    pub clamp_loads: Vec<ClampLoad>,
    /// Point forces (dyne) and torques (dyne·cm) on the rod's points from
    /// the program that drives the library (the Python package), added
    /// every step until changed; None runs none of their code.
    pub external_force: Option<Vec<DVec3>>,
    pub external_torque: Option<Vec<DVec3>>,
    loads: Loads,
}

impl SimRod {
    fn new(setup: RodSetup) -> SimRod {
        SimRod {
            name: setup.name,
            rod: setup.rod,
            delta_width: setup.delta_width,
            last_velocity: RodVelocity::default(),
            drive: setup.drive,
            clamp_loads: Vec::new(),
            external_force: None,
            external_torque: None,
            loads: Loads::default(),
        }
    }

    /// Add the external point loads as the densities F/Δs and T/Δs that
    /// spreading (Δs per point) turns back into F and T; true when a force
    /// was added (the box then needs its mean velocity held). Divided, not
    /// multiplied by 1/Δs: a force of b·Δs per point gives the density b of
    /// `body_force = b` exactly when b is a power of two.
    fn add_external(&mut self) -> bool {
        let ds = self.rod.ds;
        if let Some(t) = &self.external_torque {
            for (l, tk) in self.loads.torque.iter_mut().zip(t) {
                *l += *tk / ds;
            }
        }
        let Some(f) = &self.external_force else {
            return false;
        };
        for (l, fk) in self.loads.force.iter_mut().zip(f) {
            *l += *fk / ds;
        }
        true
    }

    /// Pairs of points closer along the rod than 4c (the δ support) are
    /// neighbours, not contacts, for the minimum-distance diagnostic.
    pub fn contact_skip(&self) -> usize {
        ((4.0 * self.delta_width / self.rod.ds).ceil() as usize).max(1)
    }

    /// This rod's diagnostic columns; `method` says how a closed rod's
    /// writhe is found (`output.writhe`).
    fn row(&self, period: f64, method: WritheMethod) -> RodRow {
        let rod = &self.rod;
        let twist = topology::twist(rod);
        // With the link method Lk is the exact integer and Wr = Lk − Tw. A
        // rod whose every projection ties (it touches itself) has none, and
        // takes the exact sum for that row: slow, but right, and a touch
        // does not outlast the step that makes it.
        let fast = if method.uses_link(rod.points(), rod.closed) {
            linking::link(rod, twist)
        } else {
            None
        };
        let (writhe, link) = match fast {
            Some(lk) => (lk as f64 - twist, Some(lk as f64)),
            None => {
                let writhe = topology::rod_writhe(rod);
                (writhe, rod.closed.then_some(twist + writhe))
            }
        };
        RodRow {
            name: self.name.clone(),
            length: rod.length(),
            twist,
            writhe,
            link,
            min_distance: topology::self_distance(
                &rod.x,
                self.contact_skip(),
                rod.closed,
                Some(period),
            ),
            end_to_end: (!rod.closed).then(|| rod.end_to_end()),
            clamps: self.clamp_rows(),
        }
    }

    /// Each clamp's load and power F·U + T·W at its point (U, W of the
    /// last step; 0 before the first).
    fn clamp_rows(&self) -> Vec<ClampRow> {
        let Some(d) = &self.drive else {
            return Vec::new();
        };
        let v = &self.last_velocity;
        d.clamps
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let l = self.clamp_loads.get(j).copied().unwrap_or_default();
                let (u, w) = (v.u.get(c.point), v.w.get(c.point));
                let power = match (u, w) {
                    (Some(u), Some(w)) => l.force.dot(*u) + l.torque.dot(*w),
                    _ => 0.0,
                };
                ClampRow {
                    force: l.force,
                    torque: l.torque,
                    power,
                }
            })
            .collect()
    }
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
    /// Build the initial rods of a validated scene; the fluid starts at rest.
    pub fn new(scene: &Scene, backend: Box<dyn FluidBackend>) -> Simulation {
        let scene = scene.resolved();
        let rods: Vec<SimRod> = scene.build_rods().into_iter().map(SimRod::new).collect();
        let tracers = seed_tracers(&rods[0].rod, rods[0].delta_width, scene.output.tracers);
        Simulation::assemble(scene, rods, backend, 0, tracers, None)
    }

    fn assemble(
        scene: Scene,
        rods: Vec<SimRod>,
        backend: Box<dyn FluidBackend>,
        step: u64,
        tracers: Vec<DVec3>,
        trails: Option<Vec<Vec<DVec3>>>,
    ) -> Simulation {
        let n = tracers.len();
        let trails = trails.unwrap_or_else(|| tracers.iter().map(|p| vec![*p]).collect());
        let trail_every = (scene.output.frames_every / 4).max(1);
        let contact = SimContact::new(&scene);
        let thermal = scene.thermal();
        let drift = (thermal.is_some() && scene.stokes()).then(super::drift::Drift::default);
        let noise_points = drift
            .is_some()
            .then(super::noise_points::NoisePoints::default);
        let lm = drift.is_some()
            && scene
                .thermal
                .is_some_and(|t| t.integrator == crate::scene::Integrator::LeimkuhlerMatthews);
        Simulation {
            contact,
            thermal,
            drift,
            noise_points,
            lm,
            scene,
            scene_key: String::new(),
            rods,
            backend,
            step,
            tracers,
            trails,
            trail_every,
            velocity: Vec::new(),
            tracer_zero: vec![DVec3::ZERO; n],
        }
    }

    /// Continue from a checkpoint on `backend` (which gets the saved uⁿ).
    /// The checkpoint holds every rod's points in scene order.
    pub fn from_checkpoint(
        ck: Checkpoint,
        mut backend: Box<dyn FluidBackend>,
    ) -> Result<Simulation> {
        let scene = ck.header.scene.resolved();
        let total: usize = scene.rod.iter().map(|r| r.points).sum();
        anyhow::ensure!(
            ck.x.len() == total && ck.triad.len() == total,
            "checkpoint has {} rod points but the scene's rods have {total}",
            ck.x.len()
        );
        backend.upload_velocity(&ck.velocity)?;
        let mut rods = Vec::with_capacity(scene.rod.len());
        let mut at = 0;
        for (i, spec) in scene.rod.iter().enumerate() {
            // A clamp holds its point where the rod started; a file rod's
            // start is in its file, which a checkpoint does not keep.
            anyhow::ensure!(
                spec.shape != crate::scene::Shape::File || spec.clamp.is_empty(),
                "rod[{i}] is a file rod with clamps: resuming it needs the clamps' targets, the rod's \
                 initial points, which the checkpoint does not hold; run the scene again from its start"
            );
            let mut r = SimRod::new(scene.build_rod(i));
            let l = scene.rod[i].points;
            r.rod.x = ck.x[at..at + l].to_vec();
            r.rod.triad = ck.triad[at..at + l].to_vec();
            at += l;
            rods.push(r);
        }
        let mut sim = Simulation::assemble(
            scene,
            rods,
            backend,
            ck.header.step,
            ck.tracers,
            Some(ck.trails),
        );
        sim.scene_key = ck.header.scene_key;
        Ok(sim)
    }

    /// All rods' points, in scene order.
    pub fn points(&self) -> usize {
        self.rods.iter().map(|r| r.rod.points()).sum()
    }

    /// Everything the next step needs.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        Ok(Checkpoint {
            header: Header {
                step: self.step,
                scene_key: self.scene_key.clone(),
                scene_hash: super::state::scene_hash(&self.scene),
                scene: self.scene.clone(),
                precision: self.backend.precision(),
                cells: self.scene.domain.cells,
                points: self.points(),
                tracers: self.tracers.len(),
            },
            x: self
                .rods
                .iter()
                .flat_map(|r| r.rod.x.iter().copied())
                .collect(),
            triad: self
                .rods
                .iter()
                .flat_map(|r| r.rod.triad.iter().copied())
                .collect(),
            velocity: self.backend.download_velocity()?,
            tracers: self.tracers.clone(),
            trails: self.trails.clone(),
        })
    }

    pub fn time(&self) -> f64 {
        // Multiplying, not accumulating, keeps t exact at round numbers.
        self.step as f64 * self.scene.time.dt
    }

    /// One time step (51)-(62): every rod's loads at level n, one fluid
    /// step under all of them, then X += Δt U, D ← R(W) D per rod. Tracers
    /// move with the same interpolated velocity. A non-finite U or W of any
    /// rod is reported and nothing is applied.
    pub fn step(&mut self) -> Result<StepReport> {
        let dt = self.scene.time.dt;
        let t = self.time();
        let mut driven = false;
        for r in &mut self.rods {
            r.rod.loads_into(&mut r.loads);
            if let Some(d) = &r.drive {
                d.apply(&r.rod, t, &mut r.loads, &mut r.clamp_loads);
                driven = true;
            }
            if r.external_force.is_some() || r.external_torque.is_some() {
                driven |= r.add_external();
            }
        }
        // Contact forces are internal (each pair's add to zero), so they
        // need no hold on the mean velocity.
        if let Some(c) = &mut self.contact {
            c.apply(&mut self.rods, self.scene.domain.length, self.step);
        }
        if driven {
            // A net external force would accelerate the whole periodic box;
            // a uniform pressure gradient balances it (docs/numerics.md §17).
            self.backend.hold_mean_velocity();
        }
        if let Some(t) = self.thermal {
            use super::noise_points::{NoisePoints, Sampler};
            let kernel = self.scene.domain.delta_kernel;
            if let Some(np) = &mut self.noise_points {
                let mut samplers: Vec<Sampler<'_>> = self
                    .rods
                    .iter()
                    .map(|r| Sampler {
                        positions: &r.rod.x,
                        ds: r.rod.ds,
                        delta_width: r.delta_width,
                    })
                    .collect();
                let backend = self.backend.as_mut();
                if self.lm {
                    // The own half moves the tracers too; Euler–Maruyama's
                    // midpoint only moves where the rods sample.
                    if !self.tracers.is_empty() {
                        samplers.push(Sampler {
                            positions: &self.tracers,
                            ds: self.rods[0].rod.ds,
                            delta_width: self.rods[0].delta_width,
                        });
                    }
                    let own = NoisePoints::own_half(self.step);
                    np.shift(&samplers, kernel, own, 1.0, dt, backend)?;
                    np.solve_shifted(&samplers, kernel, own, backend)?;
                } else {
                    let whole = crate::fluid::NoiseDraw::whole(self.step);
                    np.shift(&samplers, kernel, whole, 0.5, dt, backend)?;
                }
            }
            if let Some(d) = &mut self.drift {
                d.probe(&self.scene, t, &self.rods, self.backend.as_mut())?;
            }
            // Keyed by the step being taken, so a resumed run draws what an
            // uninterrupted one would (docs/numerics.md §21).
            self.backend.set_noise(Some(if self.lm {
                NoisePoints::next_half(self.step)
            } else {
                crate::fluid::NoiseDraw::whole(self.step)
            }));
        }
        // Euler–Maruyama's Stokes step samples the step's flow at the
        // midpoints (noise_points.rs); every other step at the points.
        let midpoints = match (&self.noise_points, self.lm) {
            (Some(np), false) => Some(&np.shifted),
            _ => None,
        };
        let mut couplings: Vec<RodCoupling<'_>> = self
            .rods
            .iter()
            .enumerate()
            .map(|(i, r)| RodCoupling {
                positions: midpoints.map_or(&r.rod.x, |m| &m[i]),
                force: &r.loads.force,
                torque: &r.loads.torque,
                ds: r.rod.ds,
                delta_width: r.delta_width,
                kernel: self.scene.domain.delta_kernel,
            })
            .collect();
        // Tracers ride along as a load-free "rod": they spread nothing and
        // get the same interpolated velocity a point of the first rod would.
        if !self.tracers.is_empty() {
            couplings.push(RodCoupling {
                positions: &self.tracers,
                force: &self.tracer_zero,
                torque: &self.tracer_zero,
                ds: self.rods[0].rod.ds,
                delta_width: self.rods[0].delta_width,
                kernel: self.scene.domain.delta_kernel,
            });
        }
        let step = self.step + 1;
        self.backend.step(&couplings, &mut self.velocity)?;
        drop(couplings);
        if let Some(d) = &self.drift {
            d.add_to(&mut self.velocity[..self.rods.len()]);
        }
        if let (Some(np), true) = (&self.noise_points, self.lm) {
            np.add_to(&mut self.velocity);
        }
        let mut speed: f64 = 0.0;
        for v in &self.velocity[..self.rods.len()] {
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
        }
        for (r, v) in self.rods.iter_mut().zip(self.velocity.iter_mut()) {
            r.rod.advance(&v.u, &v.w, dt);
            std::mem::swap(&mut r.last_velocity, v);
        }
        if let Some(t) = self.velocity.get(self.rods.len()) {
            for (p, u) in self.tracers.iter_mut().zip(&t.u) {
                *p += dt * *u;
            }
        }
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

    /// The overdamped drift kT ∂_q·M (docs/numerics.md §21) at the present
    /// configuration, per rod; None unless the scene is in the Stokes limit
    /// with noise. Nothing moves; the grid is left with the drift's flow.
    pub fn thermal_drift(&mut self) -> Result<Option<Vec<RodVelocity>>> {
        let (Some(t), Some(d)) = (self.thermal, &mut self.drift) else {
            return Ok(None);
        };
        d.probe(&self.scene, t, &self.rods, self.backend.as_mut())?;
        let mut out: Vec<RodVelocity> = self
            .rods
            .iter()
            .map(|r| RodVelocity {
                u: vec![DVec3::ZERO; r.rod.x.len()],
                w: vec![DVec3::ZERO; r.rod.x.len()],
            })
            .collect();
        d.add_to(&mut out);
        Ok(Some(out))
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
        let period = self.scene.domain.length;
        let method = self.scene.output.writhe;
        let rods: Vec<RodRow> = self.rods.iter().map(|r| r.row(period, method)).collect();
        let own = rods
            .iter()
            .map(|r| r.min_distance)
            .fold(f64::INFINITY, f64::min);
        let across = if self.rods.len() > 1 {
            let xs: Vec<&[DVec3]> = self.rods.iter().map(|r| r.rod.x.as_slice()).collect();
            topology::min_distance_across(&xs, Some(period))
        } else {
            f64::INFINITY
        };
        Diagnostics {
            step: self.step,
            time: self.time(),
            elastic_energy: self.rods.iter().map(|r| r.rod.elastic_energy()).sum(),
            contact_energy: self
                .contact
                .as_ref()
                .map(|c| c.touch(&self.rods, period).energy),
            kinetic_energy: fluid.kinetic_energy,
            max_speed: fluid.max_speed,
            cfl: fluid.max_speed * self.scene.time.dt / h,
            min_distance: own.min(across),
            rods,
        }
    }

    /// The header diagnostics.csv gets for this scene.
    ///
    /// The same optional parts as a row ([`SimRod::row`]): an open rod's
    /// end-to-end column and every clamp's, so the header always names each
    /// field the rows write.
    pub fn diagnostics_header(&self) -> String {
        let d = Diagnostics {
            rods: self
                .rods
                .iter()
                .map(|r| RodRow {
                    name: r.name.clone(),
                    end_to_end: (!r.rod.closed).then_some(0.0),
                    clamps: r.clamp_rows(),
                    ..Default::default()
                })
                .collect(),
            contact_energy: self.contact.as_ref().map(|_| 0.0),
            ..Default::default()
        };
        d.header()
    }

    /// Σ of the rods' lengths.
    pub fn total_length(&self) -> f64 {
        self.rods.iter().map(|r| r.rod.length()).sum()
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
