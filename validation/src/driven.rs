//! The driven-rod rows of VALIDATION.md: a stiff rod settling broadside
//! and end-on under its own weight (against slender-body theory and the
//! rigid-rod mobility of the same δ rod in boxes of growing size), the U of
//! a flexible rod settling broadside over the elasto-gravitation number
//! (against the model's own weakly flexible prediction, `flexible_u`), and
//! the twirling→whirling transition of a rod turned by a motor
//! (`whirling`).
//!
//! The settling speeds in larger boxes are steady Stokes solves (as in
//! [`open_rods`]): a stiff rod settles as a rigid body, so its speed is
//! W/⟨1, M⁻¹1⟩ with M the rod's point mobility (the load redistributes
//! along the rod until every point moves alike), which needs one solve
//! per point (half of them, by the rod's end-for-end symmetry). A run of
//! the scene itself at 32³ checks that the time-dependent code settles at
//! that speed.

use crate::budget::Driven;
use crate::open_rods::{self, DragSetup, advance, cylinder_drag, hydrodynamic_radius};
use crate::report::{Section, builtin};
use anyhow::{Result, bail};
use glam::DVec3;
use ibrod::fluid::Backend;
use ibrod::run::Schedule;
use ibrod::scene::Scene;
use ibrod::session::Session;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Stretch and shear moduli of the whirl study's rod, dyne: at the scene's
/// 100 a fast motor stretches the rod by tens of percent; at 1000 by 3% at
/// ω = 8 rad/s (A = 10), so 3000 keeps it near 1%.
const WHIRL_STIFF: f64 = 3000.0;

/// A built-in scene with the budget's grid override.
pub fn scene(key: &str, b: &Driven) -> Result<Scene> {
    builtin(key, None, b.cells)
}

fn steps(scene: &Scene, end: f64) -> u64 {
    (end / scene.time.dt).round() as u64
}

/// |mean of the box's velocity| (mode 0, held at zero in a driven scene).
fn box_mean_speed(s: &Session) -> Result<f64> {
    let v = s.sim.backend.download_velocity()?;
    let n = v.c[0].len() as f64;
    let m = DVec3::new(
        v.c[0].iter().sum::<f64>() / n,
        v.c[1].iter().sum::<f64>() / n,
        v.c[2].iter().sum::<f64>() / n,
    );
    Ok(m.length())
}

/// Mean of U·e over the points of rod 0 at the last step.
fn mean_speed(s: &Session, e: DVec3) -> f64 {
    let u = &s.sim.rods[0].last_velocity.u;
    u.iter().map(|u| u.dot(e)).sum::<f64>() / u.len().max(1) as f64
}

/// A settling run of a scene: mean settling speed (−U_z) at the end and at
/// three quarters of the run, the largest box-mean speed seen, and the
/// relative length change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settling {
    pub speed: f64,
    pub speed_earlier: f64,
    pub t_earlier: f64,
    pub t_end: f64,
    pub box_mean: f64,
    pub stretch: f64,
    pub wall_s: f64,
}

/// Run `scene` to `end` and measure its settling along −z.
pub fn settle(scene: &Scene, end: f64, backend: &Backend) -> Result<Settling> {
    let t0 = Instant::now();
    let mut s = Session::detached(scene, backend, Schedule::NEVER)?;
    let l0 = s.sim.diagnostics().rods[0].length;
    let n = steps(scene, end);
    let n1 = (3 * n / 4).max(1);
    advance(&mut s, n1, "settling run")?;
    let down = DVec3::new(0.0, 0.0, -1.0);
    let speed_earlier = mean_speed(&s, down);
    let mut box_mean = box_mean_speed(&s)?;
    advance(&mut s, n, "settling run")?;
    box_mean = box_mean.max(box_mean_speed(&s)?);
    let l1 = s.sim.diagnostics().rods[0].length;
    Ok(Settling {
        speed: mean_speed(&s, down),
        speed_earlier,
        t_earlier: n1 as f64 * scene.time.dt,
        t_end: n as f64 * scene.time.dt,
        box_mean,
        stretch: l1 / l0 - 1.0,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Solve the small dense system a·x = b by Gaussian elimination with
/// partial pivoting (the mobility matrix is symmetric positive definite).
pub(crate) fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap_or(k);
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let m = a[i][k] / a[k][k];
            let (top, rest) = a.split_at_mut(i);
            for (x, y) in rest[0][k..].iter_mut().zip(&top[k][k..]) {
                *x -= m * y;
            }
            b[i] -= m * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x
}

/// Drag per loaded length ζ = F/(U·l·Δs) of the δ rod moving rigidly
/// along `e` (x = along its axis, else across), and the same from forces
/// alone. A stiff rod translating across its axis keeps its triads from
/// turning (W = 0 about the axis a = x × e), so it applies torque densities
/// to the fluid as well as forces: the generalized IB rod's rigid motion
/// solves the grand mobility [M_UF M_UN; M_WF M_WN] (f, n) = (1, 0) with U·e
/// and W·a at every point, and F = Σ f_j Δs. Forces alone (n = 0, W free)
/// is the plain IB rod's M⁻¹1. Along the axis no torque couples (the flow is
/// symmetric about it), and both coincide.
pub fn rigid_drag(
    cells: usize,
    h: f64,
    points: usize,
    ds: f64,
    e: DVec3,
    viscosity: f64,
) -> Result<(f64, f64)> {
    let r = rigid_loads(cells, h, points, ds, e, viscosity, [0.0, 0.0])?;
    let len = points as f64 * ds;
    let drag = |load: &[f64]| load.iter().sum::<f64>() * ds / len;
    Ok((drag(&r.force), drag(&r.forces_only)))
}

/// The load densities that move the δ rod rigidly at unit speed along `e`
/// (see [`rigid_drag`]): force f_j·e and torque n_j·a with a = x × e (the
/// generalized IB rod), and the force alone (the plain IB rod).
#[derive(Clone, Debug, PartialEq)]
pub struct RigidLoads {
    pub force: Vec<f64>,
    /// Zero along the axis, where no torque couples.
    pub torque: Vec<f64>,
    pub forces_only: Vec<f64>,
}

pub fn rigid_loads(
    cells: usize,
    h: f64,
    points: usize,
    ds: f64,
    e: DVec3,
    viscosity: f64,
    offset: [f64; 2],
) -> Result<RigidLoads> {
    let setup = DragSetup {
        offset,
        ..DragSetup::on_nodes(cells, h, ds, points, viscosity)
    };
    let a = DVec3::X.cross(e);
    let couples = a.length() > 0.5;
    let a = if couples { a.normalize() } else { DVec3::ZERO };
    let unknowns = if couples { 2 * points } else { points };
    let mut g = vec![vec![0.0; unknowns]; unknowns];
    for j in 0..unknowns {
        let mut f = vec![DVec3::ZERO; points];
        let mut t = vec![DVec3::ZERO; points];
        if j < points {
            f[j] = e;
        } else {
            t[j - points] = a;
        }
        // U relative to the box mean (mode 0 has only ρ/Δt to resist it;
        // a driven scene holds it at zero).
        let (v, mean) = setup.solve_loads(&f, &t)?;
        for i in 0..points {
            g[i][j] = (v.u[i] - mean).dot(e);
            if couples {
                g[points + i][j] = v.w[i].dot(a);
            }
        }
    }
    let mut rhs = vec![0.0; unknowns];
    rhs[..points].fill(1.0);
    let both = solve_dense(g.clone(), rhs);
    let m: Vec<Vec<f64>> = g[..points].iter().map(|r| r[..points].to_vec()).collect();
    Ok(RigidLoads {
        force: both[..points].to_vec(),
        torque: if couples {
            both[points..].to_vec()
        } else {
            vec![0.0; points]
        },
        forces_only: solve_dense(m, vec![1.0; points]),
    })
}

/// The U of a flexible settling rod: (mean z of the two ends − z of the
/// middle point)/L, and the same at half the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flex {
    pub bend: f64,
    pub b_number: f64,
    pub deflection: f64,
    pub deflection_half: f64,
    pub speed: f64,
    pub stretch: f64,
}

fn deflection(x: &[DVec3], length: f64) -> f64 {
    let n = x.len();
    (0.5 * (x[0].z + x[n - 1].z) - x[n / 2].z) / length
}

/// Run `sediment-flexible` with bend (and twist) modulus `bend` to `end`.
pub fn flexible(b: &Driven, bend: f64, end: f64, backend: &Backend) -> Result<Flex> {
    let mut sc = scene("sediment-flexible", b)?;
    sc.rod[0].bend_modulus = bend;
    sc.rod[0].twist_modulus = bend;
    let len = sc.rod[0].straight().map_or(4.0, |s| s.length);
    let f = sc.rod[0]
        .body_force
        .map(|f| DVec3::from(f).length())
        .unwrap_or(0.0);
    let mut s = Session::detached(&sc, backend, Schedule::NEVER)?;
    let l0 = s.sim.diagnostics().rods[0].length;
    let n = steps(&sc, end);
    advance(&mut s, n / 2, "flexible settling")?;
    let d_half = deflection(&s.sim.rods[0].rod.x, len);
    advance(&mut s, n, "flexible settling")?;
    Ok(Flex {
        bend,
        b_number: f * len.powi(3) / bend,
        deflection: deflection(&s.sim.rods[0].rod.x, len),
        deflection_half: d_half,
        speed: mean_speed(&s, DVec3::new(0.0, 0.0, -1.0)),
        stretch: s.sim.diagnostics().rods[0].length / l0 - 1.0,
    })
}

/// The whirl study's scene: `whirl` with a tiny intrinsic curvature
/// (κ1 = 1e-3 /cm) to seed the bending mode reproducibly, bend = twist
/// modulus `modulus`, stretch and shear raised to 3000 (the length held),
/// the motor at `rate`.
pub fn whirl_scene(b: &Driven, rate: f64) -> Result<Scene> {
    let mut sc = scene("whirl", b)?;
    let r = &mut sc.rod[0];
    r.intrinsic_mut().expect("an open rod").curvature = Some([1e-3, 0.0]);
    r.bend_modulus = b.whirl_modulus;
    r.twist_modulus = b.whirl_modulus;
    r.stretch_modulus = WHIRL_STIFF;
    r.shear_modulus = WHIRL_STIFF;
    match r.clamp.first_mut() {
        Some(c) => c.spin = rate,
        None => bail!("the whirl scene has no motor clamp"),
    }
    Ok(sc)
}

/// The stiff rod's settling over its slenderness at fixed h and Δs, each in
/// a box of 4L, Hasimoto-corrected to unbounded fluid, against Tirado's
/// cylinder and Chwang & Wu's inscribed spheroid at the δ line's radii.
fn slenderness(
    b: &Driven,
    h: f64,
    ds: f64,
    f: f64,
    mu: f64,
    md: &mut String,
    verdicts: &mut Vec<crate::report::Verdict>,
) -> Result<()> {
    if b.slender.is_empty() {
        return Ok(());
    }
    let line = crate::line_drag::line_drag(b.slender[0].1, h, h, ds, [0.0, 0.0])?;
    let (a_perp, a_par) = (line.radii[0], line.radii[1]);
    let _ = writeln!(
        md,
        "\n*Slenderness*, at h = c = {h} cm and Δs = {ds} cm, each rod in a box of 4L, rigid mobility with torques \
         and (in brackets) forces alone, Hasimoto-corrected to unbounded fluid: speeds U∞ in cm/s under f = {f} \
         dyne/cm. Theory at a⊥ = {a_perp:.4} cm, a∥ = {a_par:.4} cm (the δ line's radii; L = l·Δs): Tirado & García \
         de la Torre's cylinder (Table I), and a bracket from below, the prolate spheroid of the same length and \
         equatorial radius (A. T. Chwang & T. Y. Wu, J. Fluid Mech. 67, 787 (1975); the closed forms as coded in a \
         public Python module that cites them: F = 6πμ(L/2)U·C with C∥ = (8/3)e³/(−2e + (1+e²)L_e), C⊥ = \
         (16/3)e³/(2e + (3e²−1)L_e), L_e = ln((1+e)/(1−e)); checked here against their slender limits). The \
         torque share: how much slower the generalized-IB rod settles broadside than the same rod with forces \
         alone.\n\n\
         | L (cm) | p = L/2a⊥ | grid, box | broadside U∞ (forces only) | Tirado ⊥ | spheroid ⊥ | ours / Tirado ⊥ | end-on U∞ | Tirado ∥ | spheroid ∥ | ours / Tirado ∥ | end-on / broadside: ours, Tirado, spheroid | torque share ⊥ |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut rows = Vec::new();
    for &(len, cells) in &b.slender {
        let points = (len / ds).round() as usize + 1;
        let loaded = points as f64 * ds;
        let weight = f * (points - 1) as f64 * ds;
        let bx = cells as f64 * h;
        let t0 = Instant::now();
        let (zp, zp_f) = rigid_drag(cells, h, points, ds, DVec3::Z, mu)?;
        let (zl, _) = rigid_drag(cells, h, points, ds, DVec3::X, mu)?;
        log::info!(
            "  driven: slender rod L = {len} at {cells}³ ({:.0} s)",
            t0.elapsed().as_secs_f64()
        );
        let speed = |z: f64| open_rods::unbounded_speed(weight / (z * loaded), weight, mu, bx);
        let (up, up_f, ul) = (speed(zp), speed(zp_f), speed(zl));
        let (tp, _) = cylinder_drag(loaded, a_perp, mu);
        let (_, tl) = cylinder_drag(loaded, a_par, mu);
        let (sp, _) = open_rods::spheroid_drag(loaded, a_perp, mu);
        let (_, sl) = open_rods::spheroid_drag(loaded, a_par, mu);
        let u = |z: f64| weight / (z * loaded);
        let _ = writeln!(
            md,
            "| {len} | {:.2} | {cells}³, {bx:.0} cm | {up:.5} ({up_f:.5}) | {:.5} | {:.5} | {:.3} | {ul:.5} | {:.5} | \
             {:.5} | {:.3} | {:.3}, {:.3}, {:.3} | {:+.1}% |",
            loaded / (2.0 * a_perp),
            u(tp),
            u(sp),
            up / u(tp),
            u(tl),
            u(sl),
            ul / u(tl),
            ul / up,
            tp / tl,
            sp / sl,
            100.0 * (up / up_f - 1.0)
        );
        rows.push((len, up / u(tp), ul / u(tl), ul / up, tp / tl));
    }
    if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
        let within = rows.iter().all(|r| (r.3 / r.4 - 1.0).abs() < 0.05);
        let _ = writeln!(
            md,
            "\nFrom L = {} to {} cm the ratio to Tirado's cylinder moves from {:.3} to {:.3} broadside and from \
             {:.3} to {:.3} end-on; the end-on/broadside ratio from {:.3} to {:.3} against Tirado's {:.3} to {:.3}.",
            first.0, last.0, first.1, last.1, first.2, last.2, first.3, last.3, first.4, last.4
        );
        verdicts.push((
            Some(within),
            format!(
                "stiff settling over L = {}…{} cm (unbounded, a⊥ = a∥ = {:.3}c): end-on/broadside {} against \
                 Tirado's {} (5%)",
                first.0,
                last.0,
                a_perp / h,
                rows.iter().map(|r| format!("{:.3}", r.3)).collect::<Vec<_>>().join(", "),
                rows.iter().map(|r| format!("{:.3}", r.4)).collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    Ok(())
}

/// Run every driven-rod study and write the section's Markdown (without
/// its markers).
pub fn run(b: &Driven, work: &Path, backend: &Backend) -> Result<Section> {
    let kind = backend.kind;
    let mut md = String::new();
    let mut verdicts = Vec::new();
    let mu = 1.0;
    let _ = writeln!(md, "## Driven rods\n");
    let _ = writeln!(
        md,
        "Regenerate this section alone with `cargo run --release -p ibrod-validation -- --section driven-rods` (the rest \
         of the file is left as it is). Scenes `sediment-broadside`, `sediment-endon`, `sediment-flexible` and \
         `whirl` (33 points, L = 4 cm, c = h = 0.25 cm at 32³ in an 8 cm box, μ = {mu} P, ρ = 1); backend {kind:?}. \
         In a driven scene the box's mean velocity (Fourier mode 0) is held at zero: the rod settles through a \
         periodic array of its images against a uniform back-pressure gradient (H. Hasimoto, J. Fluid Mech. 5, \
         317 (1959)).\n"
    );

    // The δ rod's ζ_r and r_h (as in the open-rod rows).
    let sc_b = scene("sediment-broadside", b)?;
    let cells = sc_b.domain.cells;
    let h = sc_b.domain.length / cells as f64;
    let points = sc_b.rod[0].points;
    let len = sc_b.rod[0].straight().map_or(4.0, |s| s.length);
    let ds = len / (points - 1) as f64;
    let weight = sc_b.rod[0]
        .body_force
        .map(|f| DVec3::from(f).length())
        .unwrap_or(0.0);
    // The run weighs its end points by half (trapezoid: total f·(l−1)Δs),
    // the drags are per loaded length l·Δs: the rigid speed of the run is
    // f_eff/ζ with f_eff = f·(l−1)/l.
    let f_eff = weight * (points - 1) as f64 / points as f64;
    let setup = DragSetup::on_nodes(cells, h, ds, points, mu);
    let zr = open_rods::rotational_drag(&setup)?;
    let rh = hydrodynamic_radius(zr.mid, mu);
    let loaded = points as f64 * ds;

    // Row 1: stiff settling.
    let _ = writeln!(
        md,
        "### Sedimentation of a stiff rod, broadside and end-on\n"
    );
    let broad = settle(&sc_b, b.settle_end, backend)?;
    // The same broadside run with ρ/10: at Re ≈ 0.05 inertia should not
    // matter, which this checks.
    let mut sc_lo = sc_b.clone();
    sc_lo.fluid.density *= 0.1;
    let lo = settle(&sc_lo, b.settle_end, backend)?;
    let sc_e = scene("sediment-endon", b)?;
    let endon = settle(&sc_e, b.settle_end, backend)?;
    // End-on, every point sits at the same phase of the lattice along the
    // axis (Δs = h/2), so the speed may follow the rod's grid position:
    // the same run moved along its axis by fractions of Δs.
    let shifts = [0.25, 0.5, 0.75];
    let mut phase_speeds = vec![endon.speed];
    for f in shifts {
        let mut sc = sc_e.clone();
        let half = 0.5 * sc.domain.length;
        let c = sc.rod[0].center.unwrap_or([half; 3]);
        sc.rod[0].center = Some([c[0], c[1], c[2] + f * ds]);
        phase_speeds.push(settle(&sc, b.settle_end, backend)?.speed);
    }
    let phase_mean = phase_speeds.iter().sum::<f64>() / phase_speeds.len() as f64;
    let phase_spread = phase_speeds
        .iter()
        .map(|v| (v / phase_mean - 1.0).abs())
        .fold(0.0, f64::max);
    let ratio = endon.speed / broad.speed;
    // The δ line's own translational radii (open-rod rows): the cylinder
    // the theory compares with has the radius of each motion's drag.
    let line = crate::line_drag::line_drag(cells, h, h, ds, [0.0, 0.0])?;
    let (a_perp, a_par) = (line.radii[0], line.radii[1]);
    let (zp, _) = cylinder_drag(loaded, a_perp, mu);
    let (_, zl) = cylinder_drag(loaded, a_par, mu);
    let (gp, _) = open_rods::tirado_gammas(loaded / (2.0 * a_perp));
    let (_, gl) = open_rods::tirado_gammas(loaded / (2.0 * a_par));
    let sbt_ratio = zp / zl;
    let _ = writeln!(
        md,
        "Weight f = {weight} dyne/cm on every point (bend modulus 100: rigid). Settling speed: −mean U_z of the \
         points at t = {:.1} s (and at {:.1} s, to show how steady it is). Theory: a rigid cylinder of length \
         L = l·Δs = {loaded:.3} cm in unbounded fluid, at the δ line's own translational radii a⊥ = {a_perp:.4} cm \
         and a∥ = {a_par:.4} cm (an infinite periodic line of the same δ and Δs held still at {cells}³, inverted \
         with the square-array series, as in the open-rod rows; the rotational radius r_h = {rh:.4} cm from \
         ζ_r = {:.4} dyne·s is a different radius and the wrong one here): U = f/ζ with ζ⊥ = 4πμ/(ln p + γ⊥), \
         ζ∥ = 2πμ/(ln p + γ∥), p = L/2a = {:.2}, γ⊥ = {gp:.3}, γ∥ = {gl:.3} from M. M. Tirado & J. García de la \
         Torre, J. Chem. Phys. 71, 2581 (1979), Table I (the slenderness sweep below takes it to unbounded fluid \
         and other lengths). *Rigid mobility*: the same δ rod moving rigidly in the same periodic box, from {} steady Stokes \
         solves of its point mobility for forces and torques (speed = W/F with F the total force of the rigid \
         motion at unit speed and W = f·(l−1)Δs, the run's total weight: its two end points carry half).\n",
        endon.t_end,
        endon.t_earlier,
        zr.mid,
        loaded / (2.0 * a_perp),
        2 * points
    );
    let (rig_p, force_p) = rigid_drag(cells, h, points, ds, DVec3::Z, mu)?;
    let (rig_l, force_l) = rigid_drag(cells, h, points, ds, DVec3::X, mu)?;
    let _ = writeln!(
        md,
        "| quantity | run ({cells}³, box {:.0} cm) | rigid mobility, same box | rigid, forces only | Tirado & García de la Torre (unbounded) |\n|---|---|---|---|---|",
        sc_b.domain.length
    );
    let _ = writeln!(
        md,
        "| broadside speed (cm/s) | {:.5} (at {:.1} s: {:.5}) | {:.5} | {:.5} | {:.5} |",
        broad.speed,
        broad.t_earlier,
        broad.speed_earlier,
        f_eff / rig_p,
        f_eff / force_p,
        f_eff / zp
    );
    let _ = writeln!(
        md,
        "| end-on speed (cm/s) | {:.5} (at {:.1} s: {:.5}) | {:.5} | {:.5} | {:.5} |",
        endon.speed,
        endon.t_earlier,
        endon.speed_earlier,
        f_eff / rig_l,
        f_eff / force_l,
        f_eff / zl
    );
    let _ = writeln!(
        md,
        "| end-on / broadside | {ratio:.3} | {:.3} | {:.3} | {sbt_ratio:.3} |",
        rig_p / rig_l,
        force_p / force_l
    );
    let _ = writeln!(
        md,
        "| box mean speed, largest sampled (cm/s) | {:.1e} broadside, {:.1e} end-on | 0 (removed) | | |",
        broad.box_mean, endon.box_mean
    );
    let _ = writeln!(
        md,
        "| length change | {:+.1e} broadside, {:+.1e} end-on | | | |",
        broad.stretch, endon.stretch
    );
    let _ = writeln!(
        md,
        "\nBetween the two times the broadside speed changes by {:+.2}% and the end-on speed by {:+.2}%. End-on the \
         speed follows the rod's place on the lattice: its points, Δs = {ds} cm apart, all sit at one phase of \
         the grid along the axis. The end-on run with the rod moved along its axis by 0, Δs/4, Δs/2 and 3Δs/4 \
         settles at {} cm/s at t = {:.1} s, within ±{:.1}% of their mean {:.5}: the end-on rows carry this \
         lattice modulation, broadside hardly any. ρ hardly matters (the broadside run with ρ/10 \
         settles at {:.5} cm/s). Against the rigid mobility (solved at the starting phase only) the runs differ \
         by {:+.1}% broadside and {:+.1}% end-on. The rigid mobility is that of the generalized IB rod: a stiff rod translating across its \
         axis keeps its triads from turning, so it applies torques to the fluid as well as forces, and its rigid \
         motion solves for both (U = U e and W = 0 at every point, {} steady solves). With forces alone (the \
         plain IB rod's M⁻¹1, torques zero) broadside settling would be {:.1}% faster than the runs; that \
         was this row's earlier, unexplained gap. Along the axis no torque couples and the two coincide.",
        100.0 * (broad.speed / broad.speed_earlier - 1.0),
        100.0 * (endon.speed / endon.speed_earlier - 1.0),
        phase_speeds
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect::<Vec<_>>()
            .join(", "),
        endon.t_end,
        100.0 * phase_spread,
        phase_mean,
        lo.speed,
        100.0 * (broad.speed * rig_p / f_eff - 1.0),
        100.0 * (endon.speed * rig_l / f_eff - 1.0),
        2 * points,
        100.0 * (rig_p / force_p - 1.0)
    );
    let _ = writeln!(
        md,
        "\nRuns took {:.0} s and {:.0} s wall. Box size at fixed h = {h} cm (rigid mobility; the periodic \
         images slow settling, by a term ∝ 1/box at leading order, Hasimoto 1959):\n",
        broad.wall_s, endon.wall_s
    );
    let _ = writeln!(
        md,
        "| grid | box B (cm) | broadside speed | end-on speed | end-on / broadside | broadside, Hasimoto-corrected | end-on, Hasimoto-corrected |\n|---|---|---|---|---|---|---|"
    );
    let w_total = f_eff * loaded;
    let mut trend = Vec::new();
    for &n in &b.box_cells {
        let (p_, _) = rigid_drag(n, h, points, ds, DVec3::Z, mu)?;
        let (l_, _) = rigid_drag(n, h, points, ds, DVec3::X, mu)?;
        let bx = n as f64 * h;
        trend.push((bx, f_eff / p_, f_eff / l_));
        let _ = writeln!(
            md,
            "| {n}³ | {bx:.0} | {:.5} | {:.5} | {:.3} | {:.5} | {:.5} |",
            f_eff / p_,
            f_eff / l_,
            p_ / l_,
            open_rods::unbounded_speed(f_eff / p_, w_total, mu, bx),
            open_rods::unbounded_speed(f_eff / l_, w_total, mu, bx),
        );
    }
    if trend.len() >= 2 {
        let (b1, p1, l1) = trend[trend.len() - 2];
        let (b2, p2, l2) = trend[trend.len() - 1];
        // U(B) = U∞ − k/B through the two largest boxes.
        let ext = |u1: f64, u2: f64| (u2 * b2 - u1 * b1) / (b2 - b1);
        let (pe, le) = (ext(p1, p2), ext(l1, l2));
        let _ = writeln!(
            md,
            "| ∞ (∝ 1/box from the two largest) | | {pe:.5} | {le:.5} | {:.3} | | |",
            le / pe,
        );
        let _ = writeln!(
            md,
            "\nHasimoto-corrected: U∞ = U_B + ξW/(6πμB), ξ = {} (H. Hasimoto, J. Fluid Mech. 5, 317 (1959): the \
             periodic images of a body small against the box act on it as a lattice of Stokeslets of its total force \
             W; the constant as the public UAMMD test scripts use it, D_PBC = D₀(1 − 2.837297 a/B), whose leading term \
             Hasimoto's 1.7601φ^(1/3) is). It needs only the weight, and from B = 4L on it agrees with the two-box \
             extrapolation to the digits above: the slenderness sweep uses it at B = 4L.",
            open_rods::HASIMOTO_XI
        );
    }
    slenderness(b, h, ds, weight, mu, &mut md, &mut verdicts)?;
    let agree = (broad.speed * rig_p / f_eff - 1.0).abs() < 0.02
        && (endon.speed * rig_l / f_eff - 1.0).abs() < 0.02;
    verdicts.push((
        Some(agree),
        format!(
            "stiff settling: run / rigid mobility = {:.4} broadside, {:.4} end-on (2%); end-on/broadside {ratio:.3} (Tirado {sbt_ratio:.3})",
            broad.speed * rig_p / f_eff,
            endon.speed * rig_l / f_eff
        ),
    ));

    // Row 2: flexible settling.
    let _ = writeln!(md, "\n### Flexible sedimentation: the U\n");
    let sc_f = scene("sediment-flexible", b)?;
    let rod_f = sc_f.build_rod(0).rod;
    // The model's weakly flexible U (flexible_u), per A (the shear springs
    // add a part that does not scale with 1/A), at two phases of the
    // lattice across the axis: the rod settles through it.
    let rigid: Vec<RigidLoads> = [0.0, 0.5]
        .iter()
        .map(|&dz| {
            rigid_loads(
                cells,
                h,
                rod_f.points(),
                rod_f.ds,
                DVec3::NEG_Z,
                mu,
                [0.0, dz],
            )
        })
        .collect::<Result<_>>()?;
    let model_at = |a: f64| -> Result<(f64, f64)> {
        let mut rod = rod_f.clone();
        rod.material.a1 = a;
        rod.material.a2 = a;
        let c0 = crate::flexible_u::u_coefficient(&rod, weight, &rigid[0])?.0;
        let c1 = crate::flexible_u::u_coefficient(&rod, weight, &rigid[1])?.0;
        Ok((0.5 * (c0 + c1), (c0 - c1).abs() / (c0 + c1)))
    };
    let _ = writeln!(
        md,
        "`sediment-flexible` with its bend (and twist) modulus A varied; elasto-gravitation number \
         B = f L³/A (f = {weight} dyne/cm, L = {len} cm). Deflection: (mean height of the two ends − height \
         of the middle point)/L, at t = {:.0} s and at half that time (the slowest free-free bending mode \
         relaxes at A (4.730/L)⁴/ζ⊥ ≈ {:.3}·A s⁻¹ with ζ⊥ ≈ {zp:.2}: the stiffest runs are steady, the softest \
         still deepening where the two columns differ). Literature: L. Li, H. Manikantan, D. Saintillan & \
         S. E. Spagnolie, J. Fluid Mech. 735, 705 (2013), \"The sedimentation of flexible filaments\": in the \
         weakly flexible regime a multiple-scale expansion gives the shape, a small U whose depth grows \
         linearly with their elasto-gravitation number (their abstract). Their coefficient was not in the text \
         we could search, so the prediction is built from the model itself. *Model*: a settling rod whose shape \
         no longer changes moves rigidly, so the loads it applies to the fluid are U times the rigid loads \
         (f_j, n_j) of its grand mobility with torques (as in the stiff row), and its elastic loads make up \
         the difference from the weight: F_el + f_g = U f, N_el = U n. To first order F_el, N_el = J q, with J \
         the Jacobian of the discrete loads (51)–(52) of the straight rod (central differences, symmetric: \
         −Δs⁻¹ times the energy's Hessian) and q the points' heights and the triads' turns in the plane of the \
         U; the rigid translation and turn are J's null space, which the balanced loads leave alone. The depth \
         is then linear in the weight; with bending alone it would be a constant times B, and the rod's shear \
         springs ({} dyne) add a part that does not scale with 1/A, so the model is solved at each A (the mean \
         of the rod's axis on grid nodes and midway between them, which differ by at most {:.2}%: it settles \
         through both).\n",
        b.flex_end,
        (4.730f64 / len).powi(4) / zp,
        rod_f.material.b1,
        100.0
            * b.flex_bends
                .iter()
                .map(|&a| model_at(a).map(|m| m.1))
                .collect::<Result<Vec<_>>>()?
                .into_iter()
                .fold(0.0, f64::max)
    );
    let _ = writeln!(
        md,
        "| A (dyne·cm²) | B = fL³/A | deflection/L at t/2 | deflection/L at t | deflection/(L·B) | model | run / model | settling speed (cm/s) | length change |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut flexes = Vec::new();
    for &a in &b.flex_bends {
        let f = flexible(b, a, b.flex_end, backend)?;
        let _ = writeln!(
            md,
            "| {} | {} | {:.5} | {:.5} | {:.3e} | {:.3e} | {:.3} | {:.5} | {:+.1e} |",
            a,
            f.b_number,
            f.deflection_half,
            f.deflection,
            f.deflection / f.b_number,
            model_at(a)?.0,
            f.deflection / f.b_number / model_at(a)?.0,
            f.speed,
            f.stretch
        );
        flexes.push(f);
    }
    let mut by_b = flexes.clone();
    by_b.sort_by(|x, y| x.b_number.total_cmp(&y.b_number));
    // The smallest B is the weakly flexible limit the model is for.
    let ratio_at =
        |f: &Flex| -> Result<f64> { Ok(f.deflection / f.b_number / model_at(f.bend)?.0) };
    let ratios: Vec<f64> = by_b.iter().map(ratio_at).collect::<Result<_>>()?;
    let ok = ratios.first().is_some_and(|r| (r - 1.0).abs() < 0.05);
    verdicts.push((
        Some(ok),
        format!(
            "flexible settling: the U's depth over the model's weakly flexible prediction {} (5% at the smallest B)",
            by_b.iter()
                .zip(&ratios)
                .map(|(f, r)| format!("B={}: {r:.3}", f.b_number))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    ));

    // Row 3: whirling, by growth rates.
    crate::whirling::row(b, work, backend, &mut md, &mut verdicts)?;
    Ok(Section {
        markdown: md,
        verdicts,
    })
}
