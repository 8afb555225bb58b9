//! The open-rod rows of VALIDATION.md: the drag of the δ-regularised rod
//! (rotation about its axis and translation) against the theory of a
//! cylinder, the twist relaxation of `twist-release` against the diffusion
//! rate those drags predict, the final arc of `curl`, and the stillness of
//! `helix-rest`.
//!
//! The drags are steady Stokes solves: one fluid step from rest with
//! Δt so large that ρ/Δt ≪ μk² at every resolved mode (the viscous part
//! of (57) is implicit), so u = f/(μk²) up to a relative 1e-6.

use crate::budget::OpenRods;
use crate::report::{Section, builtin};
use anyhow::{Context, Result, bail};
use glam::DVec3;
use ibrod::fluid::{Backend, CpuFluid, FluidBackend, FluidParams, Grid, RodCoupling, RodVelocity};
use ibrod::rod::topology;
use ibrod::run::Schedule;
use ibrod::scene::Scene;
use ibrod::session::Session;
use std::f64::consts::PI;
use std::fmt::Write as _;

/// Δt of the steady Stokes solve (ρ = 0): any; the solve does not see it.
const STOKES_DT: f64 = 1.0;

/// A straight rod of `points` points held still along x in a periodic box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragSetup {
    pub cells: usize,
    /// Grid spacing h, cm (box edge = cells·h).
    pub h: f64,
    /// δ width c, cm.
    pub c: f64,
    /// Δs, cm.
    pub ds: f64,
    pub points: usize,
    /// The rod's axis offset from a grid line, in units of h (y, z):
    /// (0, 0) lies on grid nodes, (0.5, 0.5) midway between them.
    pub offset: [f64; 2],
    pub viscosity: f64,
    /// φ of the δ (the paper's 4-point by default).
    pub kernel: ibrod::fluid::delta::KernelShape,
}

impl DragSetup {
    /// The paper's δ (width c = h) on a rod whose axis lies on grid nodes.
    pub fn on_nodes(cells: usize, h: f64, ds: f64, points: usize, viscosity: f64) -> DragSetup {
        DragSetup {
            cells,
            h,
            c: h,
            ds,
            points,
            offset: [0.0, 0.0],
            viscosity,
            kernel: Default::default(),
        }
    }

    pub fn box_length(&self) -> f64 {
        self.cells as f64 * self.h
    }

    /// The length the load is spread over: l·Δs (each point carries Δs of
    /// load, (53)), one Δs more than the polygon's (l − 1)·Δs.
    pub fn loaded_length(&self) -> f64 {
        self.points as f64 * self.ds
    }

    fn positions(&self) -> Vec<DVec3> {
        let b = self.box_length();
        let x0 = 0.5 * b - 0.5 * (self.points - 1) as f64 * self.ds;
        let (y, z) = (
            0.5 * b + self.offset[0] * self.h,
            0.5 * b + self.offset[1] * self.h,
        );
        (0..self.points)
            .map(|k| DVec3::new(x0 + k as f64 * self.ds, y, z))
            .collect()
    }

    fn check(&self) -> Result<()> {
        let span = (self.points - 1) as f64 * self.ds + 4.0 * self.c;
        if self.points < 3 || span.is_nan() || span >= self.box_length() {
            bail!(
                "drag rod of {} points, Δs = {}, c = {} does not fit in the {} cm box (need length + 4c < box)",
                self.points,
                self.ds,
                self.c,
                self.box_length()
            );
        }
        Ok(())
    }

    /// One steady Stokes solve under uniform `force` and `torque` densities
    /// (applied to the fluid, per unit length) at every point; returns U, W
    /// at the points and the grid mean of u.
    fn solve(&self, force: DVec3, torque: DVec3) -> Result<(RodVelocity, DVec3)> {
        let f = vec![force; self.points];
        let n = vec![torque; self.points];
        self.solve_loads(&f, &n)
    }

    /// [`DragSetup::solve`] with a load per point.
    pub(crate) fn solve_loads(&self, f: &[DVec3], n: &[DVec3]) -> Result<(RodVelocity, DVec3)> {
        self.check()?;
        let grid = Grid::new(self.cells, self.box_length());
        let x = self.positions();
        steady_loads(grid, self.viscosity, &x, f, n, self.ds, self.c, self.kernel)
    }
}

/// One steady Stokes solve of point loads (f, n per unit length, each
/// point carrying `ds`) at `x`: U, W at the points and the grid mean of u.
#[allow(clippy::too_many_arguments)]
pub(crate) fn steady_loads(
    grid: Grid,
    viscosity: f64,
    x: &[DVec3],
    f: &[DVec3],
    n: &[DVec3],
    ds: f64,
    c: f64,
    kernel: ibrod::fluid::delta::KernelShape,
) -> Result<(RodVelocity, DVec3)> {
    let mut fluid = CpuFluid::try_new(FluidParams {
        grid,
        density: 0.0,
        viscosity,
        dt: STOKES_DT,
        advection: ibrod::fluid::Advection::Off,
        thermal: None,
    })?;
    let mut out = Vec::new();
    fluid.step(
        &[RodCoupling {
            positions: x,
            force: f,
            torque: n,
            ds,
            delta_width: c,
            kernel,
        }],
        &mut out,
    )?;
    let u = fluid.velocity();
    let len = grid.len() as f64;
    let mean = DVec3::new(
        u.c[0].iter().sum::<f64>() / len,
        u.c[1].iter().sum::<f64>() / len,
        u.c[2].iter().sum::<f64>() / len,
    );
    Ok((out.remove(0), mean))
}

/// A drag coefficient along a rod: at the middle point, the mean over the
/// points, and the range over the points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    pub mid: f64,
    /// At the first point.
    pub end: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

impl Drag {
    /// ζ = load / response at each point.
    fn from(load: f64, response: &[f64]) -> Drag {
        let z: Vec<f64> = response.iter().map(|r| load / r).collect();
        let mid = z[z.len() / 2];
        let mean_response = response.iter().sum::<f64>() / response.len() as f64;
        Drag {
            mid,
            end: z[0],
            mean: load / mean_response,
            min: z.iter().copied().fold(f64::INFINITY, f64::min),
            max: z.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// ζ_r = n/(W·D³) of a rod under a uniform axial torque density n (D³ = x).
pub fn rotational_drag(s: &DragSetup) -> Result<Drag> {
    let n = 1.0;
    let (v, _) = s.solve(DVec3::ZERO, DVec3::new(n, 0.0, 0.0))?;
    let w: Vec<f64> = v.w.iter().map(|w| w.x).collect();
    Ok(Drag::from(n, &w))
}

/// The rod's axial rotational mobility: M[i][j] = W_i·D³ under a unit
/// axial torque density at point j alone (W = M n, steady Stokes).
pub fn rotational_mobility(s: &DragSetup) -> Result<Vec<Vec<f64>>> {
    let l = s.points;
    let f = vec![DVec3::ZERO; l];
    let mut m = vec![vec![0.0; l]; l];
    for j in 0..l {
        let mut n = vec![DVec3::ZERO; l];
        n[j] = DVec3::X;
        let (v, _) = s.solve_loads(&f, &n)?;
        for (i, w) in v.w.iter().enumerate() {
            m[i][j] = w.x;
        }
    }
    Ok(m)
}

/// r_h = √(ζ_r/(4πμ)): the radius of the rigid cylinder whose torque per
/// length 4πμa²Ω matches ζ_r.
pub fn hydrodynamic_radius(zeta_r: f64, viscosity: f64) -> f64 {
    (zeta_r / (4.0 * PI * viscosity)).sqrt()
}

/// ζ = f/(U·e) of a rod under a uniform force density f along `e`, U taken
/// relative to the mean flow of the box: the mode k = 0 is not resisted by
/// viscosity, so the periodic problem is the rod in a lattice of images
/// with a uniform back-pressure gradient (zero mean velocity), as in
/// Hasimoto (1959).
pub fn translational_drag(s: &DragSetup, e: DVec3) -> Result<Drag> {
    let f = 1.0;
    let (v, mean) = s.solve(f * e, DVec3::ZERO)?;
    let u: Vec<f64> = v.u.iter().map(|u| (*u - mean).dot(e)).collect();
    Ok(Drag::from(f, &u))
}

/// Tirado & García de la Torre, J. Chem. Phys. 71, 2581 (1979), Table I:
/// end-effect terms (p⁻¹, γ⊥, γ∥) of a cylinder of aspect ratio p = L/(2a)
/// in f⊥ = 4πμL/(ln p + γ⊥), f∥ = 2πμL/(ln p + γ∥).
const TIRADO_TABLE: [(f64, f64, f64); 13] = [
    (0.0, 0.84, -0.20),
    (0.02, 0.84, -0.18),
    (0.06, 0.85, -0.15),
    (0.10, 0.86, -0.11),
    (0.17, 0.87, -0.05),
    (0.20, 0.88, -0.02),
    (0.25, 0.90, 0.03),
    (0.30, 0.91, 0.07),
    (0.33, 0.92, 0.10),
    (0.38, 0.94, 0.14),
    (0.42, 0.96, 0.18),
    (0.46, 0.97, 0.21),
    (0.50, 0.99, 0.25),
];

/// (γ⊥, γ∥) of [`TIRADO_TABLE`] at aspect ratio p, linear in p⁻¹ (p ≥ 2).
pub fn tirado_gammas(p: f64) -> (f64, f64) {
    let q = (1.0 / p).clamp(0.0, 0.5);
    let t = &TIRADO_TABLE;
    let i = t
        .iter()
        .rposition(|r| r.0 <= q)
        .unwrap_or(0)
        .min(t.len() - 2);
    let (a, b) = (t[i], t[i + 1]);
    let w = (q - a.0) / (b.0 - a.0);
    (a.1 + w * (b.1 - a.1), a.2 + w * (b.2 - a.2))
}

/// Drag per length (⊥, ∥) of a rigid cylinder of length L, radius a in
/// unbounded fluid (Tirado & García de la Torre 1979, with Table I).
pub fn cylinder_drag(length: f64, radius: f64, viscosity: f64) -> (f64, f64) {
    let p = length / (2.0 * radius);
    let (gp, gl) = tirado_gammas(p);
    (
        4.0 * PI * viscosity / (p.ln() + gp),
        2.0 * PI * viscosity / (p.ln() + gl),
    )
}

/// Drag per length (⊥, ∥) of a prolate spheroid of length L (semi-major
/// axis L/2) and equatorial radius b in unbounded fluid: A. T. Chwang &
/// T. Y. Wu, J. Fluid Mech. 67, 787 (1975), F = 6πμ(L/2)U·C with
/// C∥ = (8/3)e³/(−2e + (1+e²)L_e), C⊥ = (16/3)e³/(2e + (3e²−1)L_e),
/// e² = 1 − (2b/L)², L_e = ln((1+e)/(1−e)). Inscribed in the cylinder of
/// the same L and radius it drags less: a bracket from below.
pub fn spheroid_drag(length: f64, radius: f64, viscosity: f64) -> (f64, f64) {
    let e = (1.0 - (2.0 * radius / length).powi(2)).sqrt();
    let le = ((1.0 + e) / (1.0 - e)).ln();
    let par = 8.0 / 3.0 * e.powi(3) / (-2.0 * e + (1.0 + e * e) * le);
    let perp = 16.0 / 3.0 * e.powi(3) / (2.0 * e + (3.0 * e * e - 1.0) * le);
    (3.0 * PI * viscosity * perp, 3.0 * PI * viscosity * par)
}

/// The leading periodic-image correction of a body's settling speed in a
/// cubic box of edge B with zero mean flow: U∞ = U_B + ξ F/(6πμB),
/// ξ = 2.837297, F the body's total force (H. Hasimoto, J. Fluid Mech. 5,
/// 317 (1959); the constant as the public UAMMD test scripts use it,
/// D_PBC = D₀(1 − 2.837297 a/B)). Exact at leading order for any body
/// small against B: the images see a Stokeslet of strength F.
pub const HASIMOTO_XI: f64 = 2.837297;

pub fn unbounded_speed(speed: f64, force: f64, viscosity: f64, box_length: f64) -> f64 {
    speed + HASIMOTO_XI * force / (6.0 * PI * viscosity * box_length)
}

/// A time series of a scalar and its exponential decay rate fitted over
/// the later part.
#[derive(Clone, Debug, PartialEq)]
pub struct Decay {
    pub samples: Vec<(f64, f64)>,
    /// Least-squares slope of −ln y over [t_from, t_to].
    pub rate: f64,
    pub t_from: f64,
    pub t_to: f64,
    /// The rate fitted over the first and second halves of that window
    /// (equal when one mode dominates).
    pub rate_halves: (f64, f64),
    /// The segment twist angles Ω3·Δs at each sample's time.
    pub strains: Vec<Vec<f64>>,
}

/// −d ln y/dt by least squares over the samples with t in [from, to].
pub fn fit_rate(samples: &[(f64, f64)], from: f64, to: f64) -> f64 {
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .filter(|(t, y)| *t >= from - 1e-12 && *t <= to + 1e-12 && *y > 0.0)
        .map(|(t, y)| (*t, y.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let (st, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, my) = (st / n, sy / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    -num / den
}

/// Open a detached session on `scene`.
fn session(scene: &Scene, backend: &Backend) -> Result<Session> {
    Session::detached(scene, backend, Schedule::NEVER)
}

/// Step `s` to `step`, failing with the reason when the run stops early.
pub(crate) fn advance(s: &mut Session, step: u64, what: &str) -> Result<()> {
    s.run_quietly(step)
        .into_result()
        .with_context(|| format!("{what} stopped before step {step}"))
}

/// Tw(t) of rod 0 every `every` steps to the scene's end, and its decay
/// rate fitted over the second half of the run.
pub fn twist_decay(scene: &Scene, backend: &Backend, every: u64) -> Result<Decay> {
    let mut s = session(scene, backend)?;
    let steps = scene.steps();
    let theta = |r: &ibrod::rod::Rod| -> Vec<f64> {
        r.curvature_strains().iter().map(|o| o.z * r.ds).collect()
    };
    let mut samples = vec![(0.0, topology::twist(&s.sim.rods[0].rod))];
    let mut strains = vec![theta(&s.sim.rods[0].rod)];
    let mut at = 0;
    while at < steps {
        at = (at + every).min(steps);
        advance(&mut s, at, "twist-release")?;
        samples.push((s.sim.time(), topology::twist(&s.sim.rods[0].rod)));
        strains.push(theta(&s.sim.rods[0].rod));
    }
    let end = s.sim.time();
    let (from, mid) = (0.5 * end, 0.75 * end);
    Ok(Decay {
        rate: fit_rate(&samples, from, end),
        rate_halves: (fit_rate(&samples, from, mid), fit_rate(&samples, mid, end)),
        samples,
        strains,
        t_from: from,
        t_to: end,
    })
}

/// The plane and circle that best fit a set of points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcFit {
    pub radius: f64,
    pub center: DVec3,
    pub normal: DVec3,
    /// max distance of a point from the plane.
    pub off_plane: f64,
    /// RMS of |p − centre| − R over the projected points.
    pub rms_residual: f64,
}

/// Eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix.
fn smallest_eigenvector(m: [[f64; 3]; 3]) -> DVec3 {
    let (_, v) = crate::numeric::symmetric_eigen(&m.map(|r| r.to_vec()));
    DVec3::new(v[0][0], v[1][0], v[2][0]).normalize()
}

/// Best-fit plane (least squares) and, in it, the algebraic (Kåsa) circle.
pub fn fit_arc(x: &[DVec3]) -> ArcFit {
    let n = x.len() as f64;
    let c0 = x.iter().copied().sum::<DVec3>() / n;
    let mut m = [[0.0; 3]; 3];
    for p in x {
        let d = (*p - c0).to_array();
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += d[i] * d[j];
            }
        }
    }
    let normal = smallest_eigenvector(m);
    let off_plane = x
        .iter()
        .map(|p| (*p - c0).dot(normal).abs())
        .fold(0.0, f64::max);
    let e1 = normal.any_orthonormal_vector();
    let e2 = normal.cross(e1);
    let q: Vec<(f64, f64)> = x
        .iter()
        .map(|p| ((*p - c0).dot(e1), (*p - c0).dot(e2)))
        .collect();
    // x² + y² + D x + E y + F = 0 by least squares: normal equations.
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (u, v) in &q {
        let row = [*u, *v, 1.0];
        let rhs = -(u * u + v * v);
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let [d, e, f] = solve3(a, b);
    let (cu, cv) = (-0.5 * d, -0.5 * e);
    let radius = (cu * cu + cv * cv - f).sqrt();
    let rms_residual = (q
        .iter()
        .map(|(u, v)| (((u - cu).powi(2) + (v - cv).powi(2)).sqrt() - radius).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    ArcFit {
        radius,
        center: c0 + cu * e1 + cv * e2,
        normal,
        off_plane,
        rms_residual,
    }
}

/// Cramer's rule for a 3×3 system.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    std::array::from_fn(|k| {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        det(m) / d
    })
}

/// The arc fit of rod 0 at each of `times` (s, increasing) of a run of
/// `scene` to its end; returns (t, fit) pairs and the rod's length at the end.
pub fn curl_fits(
    scene: &Scene,
    backend: &Backend,
    times: &[f64],
) -> Result<(Vec<(f64, ArcFit)>, f64)> {
    let mut s = session(scene, backend)?;
    let mut out = Vec::new();
    for &t in times {
        let step = ibrod::scene::steps_for(t, scene.time.dt);
        advance(&mut s, step, "curl")?;
        out.push((s.sim.time(), fit_arc(&s.sim.rods[0].rod.x)));
    }
    Ok((out, s.sim.rods[0].rod.length()))
}

/// Largest |X_k(t) − X_k(0)| over the points, sampled every `every` steps
/// to the scene's end: (largest over the run, at the end).
pub fn largest_displacement(scene: &Scene, backend: &Backend, every: u64) -> Result<(f64, f64)> {
    let mut s = session(scene, backend)?;
    let x0 = s.sim.rods[0].rod.x.clone();
    let steps = scene.steps();
    let disp = |s: &Session| {
        s.sim.rods[0]
            .rod
            .x
            .iter()
            .zip(&x0)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max)
    };
    let (mut worst, mut at) = (0.0f64, 0);
    while at < steps {
        at = (at + every).min(steps);
        advance(&mut s, at, "helix-rest")?;
        worst = worst.max(disp(&s));
    }
    Ok((worst, disp(&s)))
}

/// Run every open-rod study and write the section's Markdown (without
/// its markers).
/// One twist-release run resolved into its rod's own modes.
pub struct TwistRun {
    pub points: usize,
    pub ds: f64,
    pub c: f64,
    pub h: f64,
    pub zeta_mid: f64,
    pub decay: Decay,
    pub modes: Vec<crate::twist_modes::TwistMode>,
    /// The modes the grid cannot see (rate < 1e-9 of the fastest).
    pub unseen: usize,
    pub wall: f64,
    pub model_wall: f64,
}

/// Run `scene` (rod 0 straight, twisted) and project its strains on the
/// modes of its own steady mobility.
pub fn twist_run(scene: &Scene, backend: &Backend) -> Result<TwistRun> {
    use crate::twist_modes::twist_modes;
    let resolved = scene.resolved();
    let tr = &resolved.rod[0];
    let (c, ds) = (tr.delta_width.expect("resolved"), tr.ds());
    let h = scene.domain.length / scene.domain.cells as f64;
    let every = ibrod::scene::steps_for(scene.time.end, scene.time.dt)
        .div_ceil(80)
        .max(1);
    let t0 = std::time::Instant::now();
    let decay = twist_decay(scene, backend, every)?;
    let wall = t0.elapsed().as_secs_f64();
    // The same rod, at the same place in the same box, held still.
    let x0 = resolved.build_rods()[0].rod.x[0];
    let bx = scene.domain.length;
    let setup = DragSetup {
        cells: scene.domain.cells,
        h,
        c,
        ds,
        points: tr.points,
        offset: [(x0.y - 0.5 * bx) / h, (x0.z - 0.5 * bx) / h],
        viscosity: scene.fluid.viscosity,
        kernel: Default::default(),
    };
    let t1 = std::time::Instant::now();
    let mobility = rotational_mobility(&setup)?;
    // ζ_r at mid-rod under a uniform torque density: 1/Σ_j M_mid,j.
    let zeta_mid = 1.0 / mobility[tr.points / 2].iter().sum::<f64>();
    let modes = twist_modes(&mobility, tr.twist_modulus, ds);
    let fastest = modes.last().map_or(0.0, |m| m.rate);
    let unseen = modes.iter().filter(|m| m.rate < 1e-9 * fastest).count();
    Ok(TwistRun {
        points: tr.points,
        ds,
        c,
        h,
        zeta_mid,
        decay,
        modes,
        unseen,
        wall,
        model_wall: t1.elapsed().as_secs_f64(),
    })
}

/// The modes a run's initial twist excites: (mode index, share of the
/// initial strain, the run's fitted rate).
pub fn excited(run: &TwistRun) -> Vec<(usize, f64, Option<f64>)> {
    use crate::twist_modes::{amplitude_rate, dot};
    let theta0 = &run.decay.strains[0];
    let norm0 = dot(theta0, theta0);
    let end = run.decay.t_to;
    let floor = 1e-3 * norm0.sqrt();
    run.modes
        .iter()
        .enumerate()
        .filter_map(|(j, m)| {
            let share = dot(&m.shape, theta0).powi(2) / norm0;
            (share > 1e-4).then(|| {
                let series: Vec<(f64, f64)> = run
                    .decay
                    .samples
                    .iter()
                    .zip(&run.decay.strains)
                    .map(|(s, th)| (s.0, dot(&m.shape, th)))
                    .collect();
                (j, share, amplitude_rate(&series, 0.0, end, floor))
            })
        })
        .collect()
}

/// The lowest twist mode of a rod half the box long, at c = h and
/// Δs = `frac`·c, against the uniform-drag rate.
pub struct SweepPoint {
    pub points: usize,
    pub ds: f64,
    pub zeta_mid: f64,
    /// Its rate over the uniform-drag rate of the lowest sine.
    pub lowest: f64,
    /// Its squared overlap with that sine.
    pub overlap: f64,
    pub unseen: usize,
    /// The mobility's smallest eigenvalue times ζ_r.
    pub smallest_mobility: f64,
}

pub fn twist_sweep_point(cells: usize, h: f64, frac: f64) -> Result<SweepPoint> {
    use crate::numeric::symmetric_eigen;
    use crate::twist_modes::{twist_modes, uniform_rate};
    let ds = frac * h;
    let points = (0.5 * cells as f64 * h / ds).round() as usize + 1;
    let s = DragSetup {
        cells,
        h,
        c: h,
        ds,
        points,
        offset: [0.5, 0.5],
        viscosity: 1.0,
        kernel: Default::default(),
    };
    let m = rotational_mobility(&s)?;
    let zeta_mid = 1.0 / m[points / 2].iter().sum::<f64>();
    let modes = twist_modes(&m, 1.0, ds);
    let fastest = modes.last().map_or(0.0, |x| x.rate);
    let main = modes
        .iter()
        .find(|x| x.nearest == 1)
        .ok_or_else(|| anyhow::anyhow!("no twist mode near the lowest sine"))?;
    let (w, _) = symmetric_eigen(&m);
    Ok(SweepPoint {
        points,
        ds,
        zeta_mid,
        lowest: main.rate / uniform_rate(points, 1, 1.0, ds, zeta_mid),
        overlap: main.overlap,
        unseen: modes.iter().filter(|x| x.rate < 1e-9 * fastest).count(),
        smallest_mobility: w[0] * zeta_mid,
    })
}

/// Row 2: the twist relaxation of `twist-release` resolved into the rod's
/// own modes (see [`crate::twist_modes`]) at the scene's Δs = c/2 and at
/// Δs = c, and a length sweep of the lowest mode's rate against the
/// uniform-drag rate.
fn twist_row(
    md: &mut String,
    verdicts: &mut Vec<crate::report::Verdict>,
    b: &OpenRods,
    backend: &Backend,
) -> Result<()> {
    use crate::twist_modes::{TwistMode, uniform_rate};
    let kind = backend.kind;
    let shipped = builtin("twist-release", b.twist_end, b.cells)?;
    let a3 = shipped.resolved().rod[0].twist_modulus;
    // The modes are those of the linearised rod, and the strain Ω3 is
    // 2 sin(θ/2)/Δs for a segment turned by θ: the shipped twist (θ = 0.39
    // rad a segment at Δs = c/2) relaxes slower by about cos(θ/2). So the
    // modes are compared at a tenth of it, at Δs = c/2 and at Δs = c
    // (every other point), and the shipped run is shown beside them.
    let turns = shipped.rod[0].twists().unwrap_or(0.0);
    let small = |points: usize| -> Result<Scene> {
        let mut s = shipped.clone();
        s.rod[0].points = points;
        let st = s.rod[0]
            .straight_mut()
            .ok_or_else(|| anyhow::anyhow!("twist-release's rod is no longer straight"))?;
        st.twists = Some(0.1 * turns);
        // The model is steady Stokes: the decay times (1–10 s) are short
        // against the box's viscous time ρB²/μ = 64 s at the scene's ρ,
        // whose fluid memory speeds the faster modes up by a few percent.
        s.fluid.density = 0.0;
        Ok(s)
    };
    let fine_points = shipped.rod[0].points;
    let runs = [
        twist_run(&small(fine_points)?, backend)?,
        twist_run(&small(fine_points.div_ceil(2))?, backend)?,
    ];
    let full = twist_run(&shipped, backend)?;
    let r0 = &runs[0];
    let end = r0.decay.t_to;
    let sc = &shipped;
    let _ = writeln!(
        md,
        "### Twist relaxation of `twist-release`, mode by mode\n"
    );
    let _ = writeln!(
        md,
        "With the rod straight and no fluid inertia, the twist angles ψ_k at the l points obey ψ_t = M n: M the \
         rod's steady axial rotational mobility (W_i = Σ_j M_ij n_j: l steady Stokes solves of the same rod at \
         the same place in the same box), n = −(a3/Δs²) GᵀGψ the discrete twist load with free ends (G the \
         difference along the rod). The segment twist angles θ = Gψ (θ_k = Ω3 Δs, the strain of (46)–(48)) then \
         obey θ_t = −Aθ with A = (a3/Δs²) G M Gᵀ, symmetric: its eigenvalues are the rod's own twist-relaxation \
         rates and its orthonormal eigenvectors z_j the modes, onto which a run's strains project (a derivation; \
         src in validation/src/twist_modes.rs). A pattern whose torque lies in M's null space, one the grid \
         cannot see, has rate 0 and never relaxes. *Uniform drag*: with M = I/ζ_r the modes are the sines \
         s_n(k) = √(2/l) sin(πn(k+1)/l) at rates (a3/ζ_r)(2/Δs)² sin²(πn/2l) → a3(πn/L)²/ζ_r, L = lΔs: the \
         twist-diffusion equation ζ_r ψ_t = a3 ψ_ss of a straight rod (\"twist diffusion\", C. W. Wolgemuth, \
         T. R. Powers & R. E. Goldstein, \"Twirling and whirling: viscous dynamics of rotating elastic \
         filaments\", Phys. Rev. Lett. 84, 1623 (2000), abstract at \
         https://arxivlens.com/PaperView/Details/twirling-and-whirling-viscous-dynamics-of-rotating-elastica-1749-1103298), \
         with ζ_r the mid-rod value 1/Σ_j M_mid,j. Runs: `twist-release` ({}³, c = {} cm = {}h, Δs = c/2, {} \
         points) with a tenth of its {turns} turns, so that the rod is linear (its strain Ω3 is 2 sin(θ/2)/Δs for \
         a segment turned by θ, so a large twist relaxes slower by about cos(θ/2)), and the same rod with Δs = c \
         ({} points), a3 = {a3}, μ = {}, in the Stokes limit (ρ = 0, like the model; the scene's ρ = {} gives the \
         box a viscous time ρB²/μ = {:.0} s, long against the decay times, and its fluid memory speeds the \
         faster modes up by a few percent), Δt = {}, to \
         t = {end} s{} ({:.0} s and {:.0} s wall, backend {kind:?}; the mobilities {:.0} s and {:.0} s). Each \
         mode's amplitude a_j(t) = z_j·θ(t), sampled 80 times, its rate fitted to ln|a_j| over the samples \
         above 1e-3 of |θ(0)|. Listed: every mode holding more than 0.01% of the initial strain (a uniform \
         twist excites only the modes symmetric about the middle); *judged*: those holding more than 1% that \
         decay by at least e^(−½) within the run.\n",
        sc.domain.cells,
        r0.c,
        r0.c / r0.h,
        r0.points,
        runs[1].points,
        sc.fluid.viscosity,
        sc.fluid.density,
        sc.fluid.density * sc.domain.length.powi(2) / sc.fluid.viscosity,
        sc.time.dt,
        if b.twist_end.is_some() {
            " (shortened)"
        } else {
            ""
        },
        r0.wall,
        runs[1].wall,
        r0.model_wall,
        runs[1].model_wall,
    );
    let _ = writeln!(
        md,
        "| Δs | mode (by rate, of l − 1) | nearest sine n (overlap²) | rate, own M (s⁻¹) | uniform drag, sine n (s⁻¹) | own / uniform | share of the initial strain | run's rate (s⁻¹) | run / own |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut worst_run: f64 = 0.0;
    let mut slow_share = [0.0; 2];
    let mut lowest = [f64::NAN; 2];
    for (i, run) in runs.iter().enumerate() {
        let label = if i == 0 { "c/2" } else { "c" };
        let main = run.modes.iter().position(|m| m.nearest == 1).unwrap_or(0);
        let uniform = |m: &TwistMode| uniform_rate(run.points, m.nearest, a3, run.ds, run.zeta_mid);
        lowest[i] = run.modes[main].rate / uniform(&run.modes[main]);
        for (j, share, fitted) in excited(run) {
            let m = &run.modes[j];
            let judged = share > 0.01 && m.rate * end > 0.5;
            if judged && let Some(r) = fitted {
                worst_run = worst_run.max((r / m.rate - 1.0).abs());
            }
            if m.rate < run.modes[main].rate {
                slow_share[i] += share;
            }
            let _ = writeln!(
                md,
                "| {label} | {} of {} | {} ({:.2}) | {:.4} | {:.4} | {:.3} | {:.2e} | {} | {}{} |",
                j + 1,
                run.modes.len(),
                m.nearest,
                m.overlap,
                m.rate,
                uniform(m),
                m.rate / uniform(m),
                share,
                fitted.map_or("–".into(), |r| format!("{r:.4}")),
                fitted.map_or("–".into(), |r| format!("{:.3}", r / m.rate)),
                if judged { " (judged)" } else { "" },
            );
        }
    }
    let d = &full.decay;
    let main_full = full.modes.iter().position(|m| m.nearest == 1).unwrap_or(0);
    let full_main = excited(&full)
        .into_iter()
        .find(|e| e.0 == main_full)
        .and_then(|e| e.2)
        .map_or(f64::NAN, |r| r / full.modes[main_full].rate);
    let _ = writeln!(
        md,
        "\nAt Δs = c/2, {} of the {} modes have rate 0 to round-off (the grid cannot see their torque: points \
         h/2 apart carry twice the patterns the nodes resolve); at Δs = c, {} of {}. The uniform twist does not \
         excite the unseen ones, but at Δs = c/2 {:.1}% of its strain goes into modes slower than the lowest \
         sine's (at Δs = c: {:.1}%), and these dominate Tw at late times: Tw = Σθ/2π mixes the modes, and in \
         the shipped run ({turns} turns) its rate fitted over [{:.2}, {:.2}] s is {:.4} s⁻¹ ({:.4} and {:.4} on \
         the two halves of that window), which no single mode has; that run's lowest mode decays at {full_main:.3} \
         of the linear Stokes rate (ρ = {} and the finite angle). The lowest sine's mode decays at {:.3} (Δs = c/2) and {:.3} (Δs = c) of the \
         uniform-drag rate.\n",
        r0.unseen,
        r0.modes.len(),
        runs[1].unseen,
        runs[1].modes.len(),
        100.0 * slow_share[0],
        100.0 * slow_share[1],
        d.t_from,
        d.t_to,
        d.rate,
        d.rate_halves.0,
        d.rate_halves.1,
        sc.fluid.density,
        lowest[0],
        lowest[1],
    );

    // The length sweep: model only, rod length half the box, both Δs.
    let _ = writeln!(
        md,
        "The lowest sine's mode against the uniform drag as the rod gets longer at fixed h = {h} cm and c = h, \
         the box twice the rod (so the images stay alike), at Δs = c/2 and Δs = c. If the gap is an end effect \
         (the ends turn slower: a point near an end has neighbours' torque on one side only, and the lowest \
         mode's twist angle is largest there), it must close as L grows. *Unseen*: modes of rate 0 to \
         round-off; *smallest M·ζ_r*: the smallest eigenvalue of the mobility in units of the mid-rod \
         1/ζ_r.\n",
        h = b.h
    );
    let _ = writeln!(
        md,
        "| Δs | grid | L = lΔs (cm) | points | ζ_r mid (dyne·s) | lowest mode / uniform | its overlap² with the sine | unseen modes | smallest M·ζ_r |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut sweep = Vec::new();
    for &frac in &[0.5, 1.0] {
        for &cells in &b.twist_sweep {
            let t = std::time::Instant::now();
            let p = twist_sweep_point(cells, b.h, frac)?;
            log::info!(
                "  open rods: twist modes, Δs = {frac}c on {cells}³ ({:.1} s)",
                t.elapsed().as_secs_f64()
            );
            let ratio = p.lowest;
            let _ = writeln!(
                md,
                "| {} | {cells}³ | {:.3} | {} | {:.4} | {ratio:.3} | {:.2} | {} | {:.1e} |",
                if frac == 0.5 { "c/2" } else { "c" },
                p.points as f64 * p.ds,
                p.points,
                p.zeta_mid,
                p.overlap,
                p.unseen,
                p.smallest_mobility
            );
            sweep.push((frac, cells, ratio));
        }
    }
    // Each sweep step doubles L: the gap's exponent per step.
    let exponents = |frac: f64| -> Vec<String> {
        let gaps: Vec<f64> = sweep
            .iter()
            .filter(|s| s.0 == frac)
            .map(|s| 1.0 - s.2)
            .collect();
        gaps.windows(2)
            .map(|w| format!("{:.2}", (w[0] / w[1]).log2()))
            .collect()
    };
    if b.twist_sweep.len() > 1 {
        let _ = writeln!(
            md,
            "\nThe gap 1 − (lowest mode / uniform) falls as L^−p with p = {} between successive lengths at \
             Δs = c/2 and {} at Δs = c (an end region of fixed size in a mode whose twist angle is largest \
             there would give p → 1). At Δs = c/2 the lowest mode's overlap with the sine moves with L: it \
             mixes with the near-unseen patterns.",
            exponents(0.5).join(", "),
            exponents(1.0).join(", ")
        );
    }
    let _ = writeln!(md);
    let closes = |frac: f64| {
        let v: Vec<f64> = sweep.iter().filter(|s| s.0 == frac).map(|s| s.2).collect();
        v.windows(2)
            .all(|w| (1.0 - w[1]).abs() < (1.0 - w[0]).abs())
    };
    let closing = closes(0.5) && closes(1.0);
    verdicts.push((
        Some(worst_run < 0.05 && closing),
        format!(
            "Twist relaxation of twist-release, mode by mode: each mode holding over 1% of the initial twist \
             decays at the rod's own rate within {:.1}%; the lowest mode at {:.3} (Δs = c/2) and {:.3} (Δs = c) of \
             the uniform-drag rate a3k²/ζ_r, a gap that {} as the rod gets longer at fixed h ({}); at Δs = c/2 \
             {} of {} modes are unseen by the grid.",
            100.0 * worst_run,
            lowest[0],
            lowest[1],
            if closing { "closes" } else { "does not close" },
            sweep
                .iter()
                .map(|s| format!("Δs = {}c, {}³: {:.3}", s.0, s.1, s.2))
                .collect::<Vec<_>>()
                .join("; "),
            r0.unseen,
            r0.modes.len()
        ),
    ));
    Ok(())
}

/// ζ∞ of a fit 1/ζ(B) = 1/ζ∞ + α/B + β/B³ through the last three boxes of
/// `rows` (box, …), NaN with fewer: a second estimate of the unbounded
/// drag beside the two-box 1/B extrapolation, to show its uncertainty.
fn three_box(
    rows: &[(f64, f64, f64, f64, f64)],
    z: impl Fn(&(f64, f64, f64, f64, f64)) -> f64,
) -> f64 {
    let n = rows.len();
    if n < 3 {
        return f64::NAN;
    }
    let a: Vec<Vec<f64>> = rows[n - 3..]
        .iter()
        .map(|r| vec![1.0, 1.0 / r.0, r.0.powi(-3)])
        .collect();
    let rhs: Vec<f64> = rows[n - 3..].iter().map(|r| 1.0 / z(r)).collect();
    1.0 / crate::driven::solve_dense(a, rhs)[0]
}

/// Row 3: the δ line's own radius for each motion (an infinite line
/// across the box, [`crate::line_drag`]), then the finite rod's rigid-body
/// drag against Tirado & García de la Torre's cylinder at that radius.
fn translation_row(
    md: &mut String,
    verdicts: &mut Vec<crate::report::Verdict>,
    b: &OpenRods,
) -> Result<()> {
    use crate::line_drag::line_drag;
    let (h, mu) = (b.h, 1.0);
    let (c, ds) = (h, 0.5 * h);
    let _ = writeln!(
        md,
        "### Translational drag: the δ line's own radii, then the finite rod against slender-body theory\n"
    );
    let _ = writeln!(
        md,
        "A δ-regularised line is not a cylinder, so each motion has its own effective radius. *The line*: points \
         Δs = c/2 apart along x through the whole periodic box (c = h = {h} cm, axis on grid nodes), so the box \
         holds a square array of infinite lines of period B; uniform densities f = 1 dyne/cm across and along, \
         n = 1 dyne about the axis; ζ = f/U per length, U relative to the box's mean velocity (mode 0 removed: \
         the array's superficial velocity). The radius a of the circular cylinder whose array has the same \
         drag, φ = πa²/B²: across, F/(μU) = 8π/(−ln φ − 1.476 + 2φ − 1.774φ² + 4.076φ³) (A. S. Sangani & A. \
         Acrivos, Int. J. Multiphase Flow 8, 193 (1982)); along, F/(μU) = 4π/(−ln φ − 1.476 + 2φ − φ²/2) (J. E. \
         Drummond & M. I. Tahir, Int. J. Multiphase Flow 10, 515 (1984)); about the axis, ζ_r = 4πμa². The two \
         series' text was not within reach of our search: their constants are as public codes that cite these \
         papers implement them, and the across series meets Sangani & Acrivos's Table 1 (F/(μU) = 15.56 at \
         φ = 0.05, 24.83 at 0.1, as quoted by the Basilisk test src/test/cylinders.c) to 0.1% (a unit test \
         holds it). If the line acts as a cylinder, its radius does not move with B.\n"
    );
    let _ = writeln!(
        md,
        "| grid | B (cm) | ζ⊥ line | a⊥/c | ζ∥ line | a∥/c | ζ_r line | a_r/c | φ⊥ |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut lines = Vec::new();
    for &cells in &b.trans_cells {
        let t = std::time::Instant::now();
        let l = line_drag(cells, h, c, ds, [0.0, 0.0])?;
        log::info!(
            "  open rods: line drags on {cells}³ ({:.1} s)",
            t.elapsed().as_secs_f64()
        );
        let _ = writeln!(
            md,
            "| {cells}³ | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.1e} |",
            l.period,
            l.across,
            l.radii[0] / c,
            l.along,
            l.radii[1] / c,
            l.about,
            l.radii[2] / c,
            PI * l.radii[0].powi(2) / l.period.powi(2)
        );
        lines.push(l);
    }
    let line = *lines.last().expect("trans_cells is not empty");
    let (a_perp, a_par) = (line.radii[0], line.radii[1]);

    // The finite rod: half the smallest box long.
    let len = 0.5 * b.trans_cells[0] as f64 * h;
    let points = (len / ds).round() as usize + 1;
    let l_load = points as f64 * ds;
    let (perp_sbt, _) = cylinder_drag(l_load, a_perp, mu);
    let (_, par_sbt) = cylinder_drag(l_load, a_par, mu);
    let (p_perp, p_par) = (l_load / (2.0 * a_perp), l_load / (2.0 * a_par));
    let (gp, _) = tirado_gammas(p_perp);
    let (_, gl) = tirado_gammas(p_par);
    let _ = writeln!(
        md,
        "\n*The rod*: {points} points (Δs = c/2), loaded length L = l·Δs = {l_load} cm, axis on grid nodes, held \
         still. *Rigid*: the drag per length of its rigid translation, F/(U·L) with F the total force, from its \
         grand mobility (point forces and, across, axial-normal torques: a rigidly translating generalized-IB \
         rod keeps its triads from turning; 3l steady solves across, l along; U relative to the box mean). \
         *Uniform*: f/⟨U⟩ under a uniform force density, which is not a rigid motion. Theory: a rigid cylinder \
         of length L in unbounded fluid, M. M. Tirado & J. García de la Torre, J. Chem. Phys. 71, 2581 (1979): \
         ζ⊥ = 4πμ/(ln p + γ⊥) at a = a⊥ = {a_perp:.4} cm (p = L/2a = {p_perp:.2}, γ⊥ = {gp:.3}) and \
         ζ∥ = 2πμ/(ln p + γ∥) at a = a∥ = {a_par:.4} cm (p = {p_par:.2}, γ∥ = {gl:.3}), γ from their Table I \
         (γ⊥ → 0.84, γ∥ → −0.20 as p → ∞), the radii from the {}³ line: ζ⊥ = {perp_sbt:.4}, ζ∥ = {par_sbt:.4} \
         dyne·s/cm². The periodic images lower the mobility 1/ζ by a term ∝ 1/B at leading order (H. Hasimoto, \
         J. Fluid Mech. 5, 317 (1959)); ∞: 1/ζ extrapolated so from the two largest boxes (extrapolating ζ \
         itself, as this row once did, is off at second order: 2% across at B = 4L).\n",
        line.cells
    );
    let _ = writeln!(
        md,
        "| grid | box (cm) | box/L | ζ⊥ rigid | ζ⊥ uniform | rigid / Tirado ⊥ | ζ∥ rigid | ζ∥ uniform | rigid / Tirado ∥ | U_end/U_mid ⊥, ∥ (uniform) |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut rows = Vec::new();
    let mut ends: Vec<f64> = Vec::new();
    for &cells in &b.trans_cells {
        let s = DragSetup {
            cells,
            h,
            c,
            ds,
            points,
            offset: [0.0, 0.0],
            viscosity: mu,
            kernel: Default::default(),
        };
        let t1 = std::time::Instant::now();
        let perp = translational_drag(&s, DVec3::Y)?;
        let par = translational_drag(&s, DVec3::X)?;
        let (rig_p, _) = crate::driven::rigid_drag(cells, h, points, ds, DVec3::Y, mu)?;
        let (rig_l, _) = crate::driven::rigid_drag(cells, h, points, ds, DVec3::X, mu)?;
        log::info!(
            "  open rods: translational drag on {cells}³ ({:.1} s)",
            t1.elapsed().as_secs_f64()
        );
        let _ = writeln!(
            md,
            "| {cells}³ | {} | {:.1} | {rig_p:.4} | {:.4} | {:.3} | {rig_l:.4} | {:.4} | {:.3} | {:.3}, {:.3} |",
            s.box_length(),
            s.box_length() / l_load,
            perp.mean,
            rig_p / perp_sbt,
            par.mean,
            rig_l / par_sbt,
            perp.mid / perp.end,
            par.mid / par.end,
        );
        rows.push((s.box_length(), rig_p, rig_l, perp.mean, par.mean));
        ends.extend([perp.mid / perp.end, par.mid / par.end]);
    }
    let mut verdict = None;
    if let [.., (b1, p1, q1, u1, v1), (b2, p2, q2, u2, v2)] = rows[..] {
        // The images shift the mobility 1/ζ by ∝ 1/B at leading order
        // (Hasimoto 1959), not the drag: extrapolate 1/ζ.
        let ex = |z1: f64, z2: f64| (b2 - b1) / (b2 / z2 - b1 / z1);
        let (p, q) = (ex(p1, p2), ex(q1, q2));
        let _ = writeln!(
            md,
            "| ∞ | | | {p:.4} | {:.4} | {:.3} | {q:.4} | {:.4} | {:.3} | |",
            ex(u1, u2),
            p / perp_sbt,
            ex(v1, v2),
            q / par_sbt
        );
        verdict = Some((p / perp_sbt, q / par_sbt));
        // The length L* at which Tirado's cylinder of the line's radius
        // carries the rod's extrapolated rigid force F = ζ L.
        let effective = |zeta: f64, a: f64, perp: bool| {
            let force = |l: f64| {
                let (zp, zl) = cylinder_drag(l, a, mu);
                l * if perp { zp } else { zl }
            };
            crate::numeric::bisect(0.5 * l_load, 3.0 * l_load, false, |l| {
                force(l) < zeta * l_load
            })
        };
        let (lp, lq) = (effective(p, a_perp, true), effective(q, a_par, false));
        let _ = writeln!(
            md,
            "\nUnder a uniform force density the ends move slower than the middle (last column: U_end/U_mid = \
             {:.2}–{:.2}; a point near an end has the flow of neighbours on one side only), so the rigid-body drag, \
             which loads the ends more, is the larger. With the line's radii the rod is {:.1}% (across) and \
             {:.1}% (along) draggier than Tirado & García de la Torre's flat-ended cylinder of length l·Δs. \
             Their cylinder carries the rod's force at the length L* = {lp:.3} cm across and {lq:.3} cm along \
             (L* − lΔs = {:.1}c and {:.1}c): not one length, so the δ rod's blob-like ends are not the \
             cylinder's flat ends, and what is left is an end effect of the regularisation rather than a radius (a length sweep at fixed box/L would show it falling with L; not run here). \
             The ∝ 1/B extrapolation is itself uncertain: a fit 1/ζ = 1/ζ∞ + α/B + β/B³ through all {} boxes gives \
             {:.3} across and {:.3} along (over Tirado's).",
            ends.iter().copied().fold(f64::INFINITY, f64::min),
            ends.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            100.0 * (p / perp_sbt - 1.0),
            100.0 * (q / par_sbt - 1.0),
            (lp - l_load) / c,
            (lq - l_load) / c,
            rows.len(),
            three_box(&rows, |r| r.1) / perp_sbt,
            three_box(&rows, |r| r.2) / par_sbt,
        );
    }
    let _ = writeln!(md);
    match verdict {
        Some((rp, rq)) => verdicts.push((
            Some((rp - 1.0).abs() < 0.05 && (rq - 1.0).abs() < 0.05),
            format!(
                "Translational drag of the δ rod at its own radii (a⊥ = {:.3}c, a∥ = {:.3}c from an infinite line \
                 against the cylinder-array series; a_r = {:.3}c): rigid-body drag, box-extrapolated, over \
                 Tirado & García de la Torre's cylinder = {rp:.3} across, {rq:.3} along (within 5%: the criterion).",
                a_perp / c,
                a_par / c,
                line.radii[2] / c
            ),
        )),
        None => verdicts.push((
            None,
            format!(
                "Translational drag of the δ rod: one box only (a⊥ = {:.3}c, a∥ = {:.3}c); no extrapolation.",
                a_perp / c,
                a_par / c
            ),
        )),
    }
    Ok(())
}

pub fn run(b: &OpenRods, backend: &Backend) -> Result<Section> {
    let kind = backend.kind;
    let mut md = String::new();
    let mut verdicts = Vec::new();
    let mu = 1.0;
    let h = b.h;
    let _ = writeln!(md, "## Open rods\n");
    let _ = writeln!(
        md,
        "Regenerate this section alone with `cargo run --release -p ibrod-validation -- --section open-rods` (the rest of \
         the file is left as it is). Drags are steady Stokes solves on the f64 CPU backend: one step of the \
         Stokes limit (fluid.density = 0), whose mean flow is zero. μ = {mu} P, h = {h} cm, rod along x with \
         Δs = c/2 and length half the box.\n"
    );

    // Row 1: ζ_r.
    let _ = writeln!(md, "### Rotational drag ζ_r of the δ-regularised rod\n");
    let _ = writeln!(
        md,
        "A uniform axial torque density n = 1 dyne applied to the fluid; ζ_r = n/(W·D³). Theory for a rigid \
         cylinder of radius a rotating about its axis at Ω: torque per length 4πμa²Ω (the exact Stokes flow \
         u_θ = Ωa²/r; its slender-body corrections at the ends are in R. G. Cox, J. Fluid Mech. (1971), \"The \
         motion of long slender bodies in a viscous fluid. Part 2. Shear flow\", doi:10.1017/S0022112071000259). \
         So r_h = √(ζ_r/(4πμ)) is the radius of the cylinder the δ rod acts as. *Axis on nodes*: the rod on a \
         grid line; *midway*: offset (h/2, h/2). Spread: the range of ζ_r over all points (the ends turn \
         slower: a point near an end has neighbours' torque on one side only).\n"
    );
    let _ = writeln!(
        md,
        "| c/h | axis | grid | points | ζ_r mid (dyne·s) | ζ_r mean | range along rod | r_h (cm) | r_h/c |\n|---|---|---|---|---|---|---|---|---|"
    );
    for ratio in [1.0, 2.0] {
        let c = ratio * h;
        let ds = 0.5 * c;
        // Half the box, shortened where the δ support would reach round it.
        let bx = b.rot_cells as f64 * h;
        let len = (0.5 * bx).min(bx - 4.0 * c - 2.0 * h);
        let points = (len / ds).floor() as usize + 1;
        let mut mids = Vec::new();
        for (label, offset) in [("on nodes", [0.0, 0.0]), ("midway", [0.5, 0.5])] {
            let s = DragSetup {
                cells: b.rot_cells,
                h,
                c,
                ds,
                points,
                offset,
                viscosity: mu,
                kernel: Default::default(),
            };
            let d = rotational_drag(&s)?;
            let rh = hydrodynamic_radius(d.mid, mu);
            mids.push(d.mid);
            let _ = writeln!(
                md,
                "| {ratio} | {label} | {}³ | {points} | {:.4} | {:.4} | {:.4} – {:.4} | {:.4} | {:.3} |",
                b.rot_cells,
                d.mid,
                d.mean,
                d.min,
                d.max,
                rh,
                rh / c
            );
        }
        let zeta = 0.5 * (mids[0] + mids[1]);
        let rh = hydrodynamic_radius(zeta, mu);
        verdicts.push((
            None,
            format!(
                "Rotational drag of the δ rod (c = {ratio}h, Δs = c/2): ζ_r = {zeta:.4} dyne·s at mid-rod \
                 (mean of the two axis placements), r_h = √(ζ_r/4πμ) = {:.3}·c.",
                rh / c
            ),
        ));
    }
    let _ = writeln!(md);

    // Row 2: twist relaxation, mode by mode.
    twist_row(&mut md, &mut verdicts, b, backend)?;

    // Row 3: translational drag, each motion at its own radius.
    translation_row(&mut md, &mut verdicts, b)?;

    // Row 4: curl.
    let curl_scene = builtin("curl", b.curl_times.last().copied(), b.cells)?;
    let (_, curl_default) = Scene::load("curl")?;
    let cr = &curl_scene.rod[0];
    let kappa = cr.intrinsic_curvature().unwrap_or([0.0, 0.0]);
    let r_target = 1.0 / (kappa[0].hypot(kappa[1]));
    let end = curl_scene.time.end;
    let t1 = std::time::Instant::now();
    let (fits, length) = curl_fits(&curl_scene, backend, &b.curl_times)?;
    let wall = t1.elapsed().as_secs_f64();
    let _ = writeln!(md, "### `curl`: intrinsic curvature 1/R\n");
    let _ = writeln!(
        md,
        "A straight rod (L = {} cm, {} points, {}³) with intrinsic curvature (κ1, κ2) = ({}, {}) cm⁻¹: its \
         stress-free shape is a planar arc of radius R = {r_target} cm. Best-fit plane (least squares) and \
         circle (algebraic fit in that plane) of the points, to t = {end} s ({}; {wall:.0} s wall).\n",
        cr.straight().map_or(f64::NAN, |s| s.length),
        cr.points,
        curl_scene.domain.cells,
        kappa[0],
        kappa[1],
        if (curl_default.time.end - end).abs() < 1e-9 {
            "the scene's own end time".to_string()
        } else {
            format!(
                "the scene ends at {} s; run to {end} s here to show where the arc settles",
                curl_default.time.end
            )
        }
    );
    let _ = writeln!(
        md,
        "| t (s) | fitted R (cm) | R/R_target | max distance from plane / L | RMS circle residual / R |\n|---|---|---|---|---|"
    );
    for (t, f) in &fits {
        let _ = writeln!(
            md,
            "| {t:.2} | {:.4} | {:.4} | {:.2e} | {:.2e} |",
            f.radius,
            f.radius / r_target,
            f.off_plane / length,
            f.rms_residual / f.radius
        );
    }
    let _ = writeln!(md);
    if let Some((_, f)) = fits.last() {
        verdicts.push((
            None,
            format!(
                "curl: fitted radius {:.4} cm at t = {end} s against R = {r_target} cm (ratio {:.4}); out of \
                 plane {:.1e}·L.",
                f.radius,
                f.radius / r_target,
                f.off_plane / length
            ),
        ));
    }

    // Row 5: helix-rest.
    let hx = builtin("helix-rest", b.helix_end, b.cells)?;
    let every = ibrod::scene::steps_for(hx.time.end, hx.time.dt)
        .div_ceil(100)
        .max(1);
    let t1 = std::time::Instant::now();
    let (worst, last) = largest_displacement(&hx, backend, every)?;
    let wall = t1.elapsed().as_secs_f64();
    let hr = &hx.resolved().rod[0];
    let _ = writeln!(md, "### `helix-rest`: a stress-free helix stays put\n");
    let _ = writeln!(
        md,
        "Intrinsic strains = the helix's own discrete strains, so every load is zero up to round-off and the \
         rod must not move. {}³, {} points, Δt = {}, to t = {} s{} ({wall:.0} s wall), displacement sampled \
         every {every} steps: largest |X_k(t) − X_k(0)| over the run **{worst:.2e} cm** (at the end \
         {last:.2e} cm; Δs = {:.3} cm).\n",
        hx.domain.cells,
        hr.points,
        hx.time.dt,
        hx.time.end,
        if b.helix_end.is_some() {
            " (shortened)"
        } else {
            ""
        },
        hr.ds()
    );
    verdicts.push((
        Some(worst < 1e-9 * hr.ds().max(1.0)),
        format!(
            "helix-rest: largest displacement over {} s {worst:.2e} cm (round-off expected).",
            hx.time.end
        ),
    ));
    let _ = writeln!(
        md,
        "Machine: {} (the f64 CPU backend for the drag solves; the runs on backend {kind:?}).",
        ibrod::studies::bench::machine_description()
    );
    Ok(Section {
        markdown: md,
        verdicts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_fit_recovers_a_tilted_circle() {
        let n = DVec3::new(0.3, -0.2, 1.0).normalize();
        let e1 = n.any_orthonormal_vector();
        let e2 = n.cross(e1);
        let c = DVec3::new(1.0, 2.0, 3.0);
        let x: Vec<DVec3> = (0..40)
            .map(|k| {
                let t = 4.0 * k as f64 / 39.0;
                c + 1.5 * (t.cos() * e1 + t.sin() * e2)
            })
            .collect();
        let f = fit_arc(&x);
        assert!((f.radius - 1.5).abs() < 1e-10, "{}", f.radius);
        assert!(f.center.distance(c) < 1e-10);
        assert!(f.off_plane < 1e-10 && f.normal.dot(n).abs() > 1.0 - 1e-12);
    }

    #[test]
    fn rate_fit_and_tirado_table() {
        let s: Vec<(f64, f64)> = (0..20)
            .map(|k| (k as f64 * 0.1, (-0.7 * k as f64 * 0.1).exp()))
            .collect();
        assert!((fit_rate(&s, 0.5, 1.9) - 0.7).abs() < 1e-12);
        let (gp, gl) = tirado_gammas(1e12);
        assert!((gp - 0.84).abs() < 1e-9 && (gl + 0.20).abs() < 1e-9);
        let (gp, gl) = tirado_gammas(1.0 / 0.04);
        assert!((gp - 0.845).abs() < 1e-12 && (gl + 0.165).abs() < 1e-12);
    }
}
