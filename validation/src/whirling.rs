//! Whirling by growth rates: a rod turned at its clamp by a motor at ω,
//! free at the other end, in the Stokes limit. Below ω_c every free
//! bending mode of the twirling rod decays; above it one grows. Each run
//! measures the growth rate σ of that mode, and ω_c is where σ(ω)
//! crosses 0 — a stability boundary from growth rates, not from how soon
//! an amplitude reaches a threshold.
//!
//! The twirling rod is straight and axisymmetric, so its linearised
//! dynamics do not depend on time in the lab frame. A tiny intrinsic
//! curvature seeds the bend: it turns with the material frame, so it
//! forces a response that turns exactly with the motor, z_f e^{iωt}
//! (z: the free end's displacement across the axis, as a complex number).
//! The free modes are c_k e^{λ_k t}. The difference w_n = z_{n+1} − e^{iωΔ} z_n
//! removes the forced part exactly and keeps every free mode with its
//! own λ; a second-order linear prediction (Prony) on w separates the two
//! slowest modes (the two circular polarisations of the first bending
//! mode, which the twist splits), and σ is the larger Re λ.

use crate::open_rods::advance;
use crate::report::cached_one;
use anyhow::{Result, bail};
use glam::DVec3;
use ibrod::fluid::{Advection, Backend};
use ibrod::run::Schedule;
use ibrod::scene::Scene;
use ibrod::session::Session;
use num_complex::Complex64 as C64;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// r_end/L past which a run is no longer linear (the fit stops there): the
/// seed's forced bend is κL/2 ≈ 2e-7 at κ = 1e-7 /cm.
pub const LINEAR: f64 = 1e-3;

/// A twirling rod's free-mode growth, sampled from one run from rest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Growth {
    pub cells: usize,
    pub rate: f64,
    /// Sampling interval, s.
    pub every: f64,
    /// The free end's displacement across the axis over L, as (re, im):
    /// u and v = axis × u, so a turn in the motor's sense has Im λ > 0.
    pub tip: Vec<(f64, f64)>,
    /// Largest |length/L₀ − 1| seen.
    pub stretch: f64,
    /// C Ω3 of every segment at the end of the run (the twist moment),
    /// dyne·cm, signed so that the motor's sense is positive.
    pub moment: Vec<f64>,
    /// The clamp's torque along the axis at the end, dyne·cm.
    pub base_torque: f64,
    pub wall: f64,
}

/// The slowest free mode of a run: λ = σ + iν.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    pub sigma: f64,
    pub nu: f64,
    /// σ fitted over each half of the window: their difference is the
    /// fit's uncertainty (the modes the fit leaves out have not died).
    pub halves: (f64, f64),
}

impl Mode {
    pub fn spread(&self) -> f64 {
        (self.halves.0 - self.halves.1).abs()
    }
}

impl Growth {
    fn z(&self) -> Vec<C64> {
        self.tip.iter().map(|&(a, b)| C64::new(a, b)).collect()
    }

    /// Largest r_end/L over the samples at t ≥ from.
    pub fn max_r(&self, from: f64) -> f64 {
        let k0 = (from / self.every).round() as usize;
        self.tip
            .iter()
            .skip(k0)
            .map(|&(a, b)| a.hypot(b))
            .fold(0.0, f64::max)
    }

    /// The first sample time at which r_end/L exceeds [`LINEAR`] (the end
    /// of the linear regime), or the run's end.
    pub fn linear_until(&self) -> f64 {
        let k = self
            .tip
            .iter()
            .position(|&(a, b)| a.hypot(b) > LINEAR)
            .unwrap_or(self.tip.len());
        (k.max(1) - 1) as f64 * self.every
    }

    /// The slowest free mode fitted over [from, `linear_until`].
    pub fn free_mode(&self, from: f64) -> Option<Mode> {
        let z = self.z();
        let k0 = (from / self.every).round() as usize;
        let n = ((self.linear_until() / self.every).round() as usize + 1).min(z.len());
        if k0 + 8 > n {
            return None;
        }
        let q = C64::from_polar(1.0, self.rate * self.every);
        let w: Vec<C64> = (k0..n - 1).map(|k| z[k + 1] - q * z[k]).collect();
        let fit = |w: &[C64]| bending_mode(w, self.every, self.rate);
        let all = fit(&w)?;
        let half = w.len() / 2;
        let (a, b) = (fit(&w[..half])?, fit(&w[half..])?);
        Some(Mode {
            sigma: all.re,
            nu: all.im,
            halves: (a.re, b.re),
        })
    }
}

/// Terms of the linear prediction that resolves the forced-free signal:
/// the slowest bending mode, its faster polarisation and the next bending
/// mode, a residue of the forcing at ω and a neutral component near 4ω/3
/// the runs show, and one to spare.
const TERMS: usize = 6;

/// Exponents λΔ and amplitudes of w_n ≈ Σ_j c_j e^{λ_j Δ n}: a linear
/// prediction of order `TERMS` fitted by least squares (Prony), its roots,
/// then the amplitudes by least squares.
fn prony(w: &[C64]) -> Option<Vec<(C64, C64)>> {
    // A signal with fewer live components than TERMS makes the normal
    // equations singular: take the largest order they allow.
    (1..=TERMS).rev().find_map(|p| prony_order(w, p))
}

fn prony_order(w: &[C64], p: usize) -> Option<Vec<(C64, C64)>> {
    if w.len() < 4 * p {
        return None;
    }
    // Normal equations of min Σ_n |w_{n+p} − Σ_k a_k w_{n+k}|².
    let mut g = vec![vec![C64::new(0.0, 0.0); p]; p];
    let mut r = vec![C64::new(0.0, 0.0); p];
    for n in 0..w.len() - p {
        for a in 0..p {
            let x = w[n + a].conj();
            r[a] += x * w[n + p];
            for b in 0..p {
                g[a][b] += x * w[n + b];
            }
        }
    }
    let a = solve_complex(g, r)?;
    let mu = roots(&a)?;
    // Amplitudes: min Σ_n |w_n − Σ_j c_j μ_j^n|².
    let mut v = vec![vec![C64::new(0.0, 0.0); p]; p];
    let mut y = vec![C64::new(0.0, 0.0); p];
    let mut pw = vec![C64::new(1.0, 0.0); p];
    for &wn in w {
        for a in 0..p {
            y[a] += pw[a].conj() * wn;
            for b in 0..p {
                v[a][b] += pw[a].conj() * pw[b];
            }
        }
        for (x, m) in pw.iter_mut().zip(&mu) {
            *x *= m;
        }
    }
    let c = solve_complex(v, y)?;
    Some(
        mu.iter()
            .zip(c)
            .filter(|(m, _)| m.norm() > 0.0)
            .map(|(m, c)| (m.ln(), c))
            .collect(),
    )
}

/// x with A x = b, Gaussian elimination with partial pivoting; None when
/// A is singular to round-off.
fn solve_complex(mut a: Vec<Vec<C64>>, mut b: Vec<C64>) -> Option<Vec<C64>> {
    let n = b.len();
    let scale = a.iter().flatten().map(|x| x.norm()).fold(0.0, f64::max);
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i][k].norm().total_cmp(&a[j][k].norm()))?;
        if a[p][k].norm() <= 1e-300_f64.max(1e-15 * scale) {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        let (top, rest) = a.split_at_mut(k + 1);
        let pivot = &top[k];
        for (i, row) in rest.iter_mut().enumerate() {
            let f = row[k] / pivot[k];
            for (x, p) in row[k..].iter_mut().zip(&pivot[k..]) {
                *x -= f * p;
            }
            let t = b[k];
            b[k + 1 + i] -= f * t;
        }
    }
    let mut x = vec![C64::new(0.0, 0.0); n];
    for k in (0..n).rev() {
        let s: C64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    Some(x)
}

/// The roots of μ^p − Σ_k a_k μ^k (Durand–Kerner iteration).
fn roots(a: &[C64]) -> Option<Vec<C64>> {
    let p = a.len();
    let f = |z: C64| {
        let mut v = C64::new(1.0, 0.0);
        for k in (0..p).rev() {
            v = v * z - a[k];
        }
        v
    };
    let mut z: Vec<C64> = (0..p)
        .map(|k| C64::from_polar(1.0, 0.4 + 2.0 * std::f64::consts::PI * k as f64 / p as f64) * 0.9)
        .collect();
    for _ in 0..2000 {
        let mut moved: f64 = 0.0;
        for i in 0..p {
            let mut d = C64::new(1.0, 0.0);
            for j in 0..p {
                if j != i {
                    d *= z[i] - z[j];
                }
            }
            let step = f(z[i]) / d;
            z[i] -= step;
            moved = moved.max(step.norm());
        }
        if moved < 1e-15 {
            return Some(z);
        }
    }
    z.iter().all(|z| z.is_finite()).then_some(z)
}

/// Of the fitted components, the slowest bending mode: the largest at the
/// window's end among those that precess slower than ω/2 (the forcing's
/// residue sits at ω, the neutral component near 4ω/3).
fn bending_mode(w: &[C64], every: f64, rate: f64) -> Option<C64> {
    let t = (w.len() - 1) as f64 * every;
    prony(w)?
        .into_iter()
        .map(|(l, c)| (l / every, c))
        .filter(|(l, _)| l.im.abs() < 0.5 * rate.abs().max(1e-9) && l.re.is_finite())
        .max_by(|a, b| {
            let end = |(l, c): &(C64, C64)| c.norm().ln() + l.re * t;
            end(a).total_cmp(&end(b))
        })
        .map(|(l, _)| l)
}

/// The study's scene: `base` (the whirl scene with the study's moduli) in
/// the Stokes limit, seeded with intrinsic curvature `seed`, at `cells`³
/// (δ width = h), the motor at `rate`.
pub fn growth_scene(base: &Scene, cells: usize, seed: f64, rate: f64) -> Result<Scene> {
    let mut sc = base.clone();
    sc.fluid.density = 0.0;
    sc.fluid.advection = Advection::Off;
    sc.domain.cells = cells;
    let r = &mut sc.rod[0];
    r.delta_width = None;
    match r.intrinsic_mut() {
        Some(i) => i.curvature = Some([seed, 0.0]),
        None => bail!("the whirl scene's rod is not an open straight rod"),
    }
    match r.clamp.first_mut() {
        Some(c) => c.spin = rate,
        None => bail!("the whirl scene has no motor clamp"),
    }
    Ok(sc)
}

/// Run `scene` from rest to `end`, sampling the free end every `every` s.
pub fn growth_run(scene: &Scene, end: f64, every: f64, backend: &Backend) -> Result<Growth> {
    let t0 = Instant::now();
    let rate = scene.rod[0].clamp.first().map_or(0.0, |c| c.spin);
    let mut s = Session::detached(scene, backend, Schedule::NEVER)?;
    let (x0, l0) = {
        let r = &s.sim.rods[0].rod;
        (r.x.clone(), r.length())
    };
    let len = (x0.len() - 1) as f64 * s.sim.rods[0].rod.ds;
    let axis = (x0[1] - x0[0]).normalize();
    let base = x0[0];
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    let per = (every / scene.time.dt).round() as u64;
    if per == 0 {
        bail!(
            "sampling every {every} s is shorter than the step {}",
            scene.time.dt
        );
    }
    let samples = (end / every).round() as u64;
    let mut tip = Vec::with_capacity(samples as usize + 1);
    let mut stretch: f64 = 0.0;
    let sample = |s: &Session| -> (f64, f64) {
        let x = &s.sim.rods[0].rod.x;
        let d: DVec3 = x[x.len() - 1] - base;
        (d.dot(u) / len, d.dot(v) / len)
    };
    tip.push(sample(&s));
    for k in 1..=samples {
        advance(&mut s, k * per, "whirl growth run")?;
        tip.push(sample(&s));
        stretch = stretch.max((s.sim.rods[0].rod.length() / l0 - 1.0).abs());
    }
    let rod = &s.sim.rods[0].rod;
    let cmod = rod.material.a3;
    let moment = rod
        .curvature_strains()
        .iter()
        .map(|o| cmod * o.z * rate.signum())
        .collect();
    let d = s.sim.diagnostics();
    let base_torque = d.rods[0]
        .clamps
        .first()
        .map_or(f64::NAN, |c| c.torque.dot(axis) * rate.signum());
    Ok(Growth {
        cells: scene.domain.cells,
        rate,
        every,
        tip,
        stretch,
        moment,
        base_torque,
        wall: t0.elapsed().as_secs_f64(),
    })
}

/// ω where σ(ω) crosses 0, by linear interpolation between the two
/// bracketing rates, with the uncertainty the σ spreads carry; None when
/// the rates do not bracket a crossing.
pub fn crossing(points: &[(f64, Mode)]) -> Option<(f64, f64)> {
    let mut p: Vec<&(f64, Mode)> = points.iter().collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let i = p
        .windows(2)
        .position(|w| w[0].1.sigma < 0.0 && w[1].1.sigma >= 0.0)?;
    let ((w0, m0), (w1, m1)) = (*p[i], *p[i + 1]);
    let at = |s0: f64, s1: f64| w0 + (w1 - w0) * (-s0) / (s1 - s0);
    let mid = at(m0.sigma, m1.sigma);
    // The crossing with each σ moved by its spread, both ways.
    let (e0, e1) = (m0.spread(), m1.spread());
    let moved = [
        at(m0.sigma - e0, m1.sigma - e1),
        at(m0.sigma + e0, m1.sigma + e1),
        at(m0.sigma - e0, m1.sigma + e1),
        at(m0.sigma + e0, m1.sigma - e1),
    ];
    let err = moved
        .iter()
        .filter(|x| x.is_finite())
        .map(|x| (x - mid).abs())
        .fold(0.0, f64::max);
    Some((mid, err))
}

/// The steady twirling rod's twist moment by the model: every point spins
/// at ω, so the torque densities are n = M⁺ω1 (M the rod's axial
/// rotational mobility, symmetric; M⁺ its pseudo-inverse without the
/// patterns the grid cannot see, which no spin needs and no torque of
/// the run holds) and the moment across segment k is the torque on the
/// points beyond it, Σ_{j>k} n_j Δs. Returned per unit ω, dyne·cm·s.
pub fn rigid_spin_moment(m: &[Vec<f64>], ds: f64) -> Vec<f64> {
    let l = m.len();
    let sym: Vec<Vec<f64>> = (0..l)
        .map(|i| (0..l).map(|j| 0.5 * (m[i][j] + m[j][i])).collect())
        .collect();
    let (vals, vecs) = crate::numeric::symmetric_eigen(&sym);
    let top = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut n = vec![0.0; l];
    for (k, &lam) in vals.iter().enumerate() {
        if lam.abs() <= 1e-6 * top {
            continue;
        }
        let proj: f64 = (0..l).map(|i| vecs[i][k]).sum();
        for (ni, row) in n.iter_mut().zip(&vecs) {
            *ni += proj / lam * row[k];
        }
    }
    (0..l - 1)
        .map(|k| n[k + 1..].iter().sum::<f64>() * ds)
        .collect()
}

/// A hysteresis leg: the rod whirls at `from` (from rest, seeded), then
/// the motor slows to `to` (its angle continuous) for `leg` seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    pub from: f64,
    pub to: f64,
    /// r_end/L at the end of the first leg.
    pub whirl_r: f64,
    pub every: f64,
    /// (r_end/L, azimuth unwrapped, rad) every `every` s of the second leg.
    pub samples: Vec<(f64, f64)>,
    pub wall: f64,
}

impl Leg {
    /// r_end/L at the end of the leg.
    pub fn end_r(&self) -> f64 {
        self.samples.last().map_or(f64::NAN, |s| s.0)
    }

    /// r_end/L at quarter, half, three quarters and the end of the leg.
    pub fn quarters(&self) -> [f64; 4] {
        let n = self.samples.len() - 1;
        [1, 2, 3, 4].map(|q| self.samples[n * q / 4].0)
    }

    /// The free end's precession rate over the last `span` s, rad/s.
    pub fn precession(&self, span: f64) -> f64 {
        let n = self.samples.len() - 1;
        let k = ((span / self.every).round() as usize).min(n);
        (self.samples[n].1 - self.samples[n - k].1) / (k as f64 * self.every)
    }

    /// −d ln r/dt over the leg's second half.
    pub fn decay(&self) -> f64 {
        let pts: Vec<(f64, f64)> = self
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| (k as f64 * self.every, s.0))
            .collect();
        let t = pts.last().map_or(0.0, |p| p.0);
        crate::open_rods::fit_rate(&pts, 0.5 * t, t)
    }
}

/// Run a hysteresis leg on `scene` (the growth scene at `from`).
pub fn leg_run(
    scene: &Scene,
    to: f64,
    first: f64,
    leg: f64,
    every: f64,
    backend: &Backend,
) -> Result<Leg> {
    let t0 = Instant::now();
    let from = scene.rod[0].clamp.first().map_or(0.0, |c| c.spin);
    let mut s = Session::detached(scene, backend, Schedule::NEVER)?;
    let x0 = s.sim.rods[0].rod.x.clone();
    let len = (x0.len() - 1) as f64 * s.sim.rods[0].rod.ds;
    let axis = (x0[1] - x0[0]).normalize();
    let (base, u) = (x0[0], axis.any_orthonormal_vector());
    let v = axis.cross(u);
    let across = |s: &Session| {
        let x = &s.sim.rods[0].rod.x;
        let d = x[x.len() - 1] - base;
        (d.dot(u), d.dot(v))
    };
    let steps = |t: f64| (t / scene.time.dt).round() as u64;
    advance(&mut s, steps(first), "whirl hysteresis (first leg)")?;
    let (a, b) = across(&s);
    let whirl_r = a.hypot(b) / len;
    let t = s.sim.time();
    match s.sim.rods[0]
        .drive
        .as_mut()
        .and_then(|d| d.clamps.first_mut())
    {
        Some(c) => c.set_spin_at(t, to),
        None => bail!("the whirl scene has no motor clamp"),
    }
    let (n, per) = ((leg / every).round() as u64, steps(every));
    let mut samples = Vec::with_capacity(n as usize + 1);
    let mut last = b.atan2(a);
    let mut phase = last;
    samples.push((whirl_r, phase));
    for k in 1..=n {
        advance(&mut s, steps(first) + k * per, "whirl hysteresis")?;
        let (a, b) = across(&s);
        let now = b.atan2(a);
        let d = (now - last + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        phase += d;
        last = now;
        samples.push((a.hypot(b) / len, phase));
    }
    Ok(Leg {
        from,
        to,
        whirl_r,
        every,
        samples,
        wall: t0.elapsed().as_secs_f64(),
    })
}

/// Intrinsic curvature that seeds the growth runs, 1/cm: small enough that
/// a growing mode stays linear (r_end/L < LINEAR) for ln(LINEAR/2e-7) ≈ 8.5
/// e-foldings.
pub const GROWTH_SEED: f64 = 1e-7;
/// Seed of the hysteresis runs, 1/cm: their first leg must whirl quickly.
pub const LEG_SEED: f64 = 1e-3;
/// Sampling interval of the free end, s (the motor turns ≤ 0.3 rad in it).
pub const EVERY: f64 = 0.1;
/// The cached runs' version: a change to how they are made moves it.
const CACHE_KEY: &str = "v1";

/// A growth run at `cells`³, read back from `work` when it was run before.
pub fn cached_growth(
    work: &Path,
    base: &Scene,
    cells: usize,
    rate: f64,
    end: f64,
    backend: &Backend,
) -> Result<Growth> {
    let a = base.rod[0].bend_modulus;
    let name = format!(
        "whirl/growth-{cells}-w{rate}-t{end}-a{a}-{:?}",
        backend.kind
    );
    let sc = growth_scene(base, cells, GROWTH_SEED, rate)?;
    cached_one(work, &name, CACHE_KEY, || {
        growth_run(&sc, end, EVERY, backend)
    })
}

/// A hysteresis leg, read back from `work` when it was run before.
pub fn cached_leg(
    work: &Path,
    base: &Scene,
    cells: usize,
    (from, to): (f64, f64),
    first: f64,
    leg: f64,
    backend: &Backend,
) -> Result<Leg> {
    let a = base.rod[0].bend_modulus;
    let name = format!(
        "whirl/leg-{cells}-w{from}-{to}-t{first}-{leg}-a{a}-{:?}",
        backend.kind
    );
    let sc = growth_scene(base, cells, LEG_SEED, from)?;
    cached_one(work, &name, CACHE_KEY, || {
        leg_run(&sc, to, first, leg, EVERY, backend)
    })
}

/// ω_c ζ_r L²/A of the twirling-to-whirling transition of a clamped-free
/// rod turned at its clamp, as restated (see the row's citation).
pub const WHIRL_CRITICAL: f64 = 8.9;
/// The fit window starts here, s: the twist has diffused in (its slowest
/// mode relaxes at about 0.4 s⁻¹) and the fast bending modes have died.
pub const FIT_FROM: f64 = 10.0;

/// Mean of `v[a..b]` (the twist moment's zigzag, from the twist patterns
/// the grid cannot see at Δs = c/2, averages out over four segments).
fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// One grid's sweep: (rate, run, mode).
type Sweep = Vec<(f64, Growth, Option<Mode>)>;

/// The whirling row of the driven-rods section: growth rates at `cells`
/// (and at the coarse grid when the budget has one), ω_c, the twist
/// moment, the hysteresis legs.
pub fn row(
    b: &crate::budget::Driven,
    work: &Path,
    backend: &Backend,
    md: &mut String,
    verdicts: &mut Vec<crate::report::Verdict>,
) -> Result<()> {
    use crate::open_rods::{DragSetup, rotational_drag, rotational_mobility};
    use std::fmt::Write as _;
    let base = crate::driven::whirl_scene(b, 1.0)?;
    let r0 = &base.rod[0];
    let (a, len, points) = (
        r0.bend_modulus,
        base.rod[0].straight().map_or(4.0, |s| s.length),
        r0.points,
    );
    let ds = len / (points - 1) as f64;
    let mu = base.fluid.viscosity;
    let box_len = base.domain.length;
    let main_cells = b.cells.unwrap_or(base.domain.cells);
    let mut grids = vec![main_cells];
    grids.extend(b.coarse_cells.filter(|_| b.cells.is_none()));
    let setup = |cells: usize| DragSetup::on_nodes(cells, box_len / cells as f64, ds, points, mu);
    let _ = writeln!(
        md,
        "\n### Whirling: a rod turned by a motor at its base, by growth rates\n"
    );
    let _ = writeln!(
        md,
        "`whirl` ({points} points, L = {len} cm, clamp stiffness 100 dyne/cm and 200 dyne·cm/rad, against the \
         rod's A/L = {:.1}) with, for this study, bend modulus A = twist modulus C = {a} dyne·cm², stretch and shear \
         moduli {} dyne (the length holds to 1e-12), in the Stokes limit (ρ = 0, the theory's; at the scene's ρ = 1 \
         the box's viscous time B²ρ/μ = {:.0} s is longer than the growth times), seeded by an intrinsic curvature \
         κ = {GROWTH_SEED:e} cm⁻¹. The seed turns with the material frame, so it forces a response that turns \
         exactly with the motor; the free modes have their own λ = σ + iν. *Method*: the free end's displacement \
         across the axis, z(t) (complex, in the motor's sense), sampled every {EVERY} s from rest; w_n = z_(n+1) − \
         e^(iωΔ) z_n removes the forced response exactly and keeps every free mode; a six-term Prony fit of w over \
         [{FIT_FROM}, t_end] s (t_end: the run's end, or where r_end/L first exceeds {LINEAR:e}, so the fit stays \
         linear) resolves its components. σ is that of the slowest bending mode, the largest component at the \
         window's end among those precessing slower than ω/2: the fits also find a residue of the forcing at ν = ω \
         and a neutral component at ν ≈ 4ω/3, both σ ≈ 0 and 10–100× smaller, whose source we did not pin down. \
         The σ fitted over each half of the window give its uncertainty. ζ_r: the mid-rod spin drag per length \
         from a steady solve (as in the open-rod rows).\n",
        a / len,
        r0.stretch_modulus,
        box_len * box_len * 1.0 / mu,
    );
    let _ = writeln!(
        md,
        "| grid | ω (rad/s) | ω ζ_r L²/A | σ (s⁻¹) | σ over the halves | ν (rad/s) | fit window (s) | base torque / (ζ_r ω L) | wall (s) |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut sweeps: Vec<(usize, f64, Sweep)> = Vec::new();
    for &cells in &grids {
        let zr = rotational_drag(&setup(cells))?.mid;
        let (rates, end) = if cells == main_cells {
            (&b.growth_rates, b.growth_end)
        } else {
            (&b.coarse_rates, b.coarse_end)
        };
        let mut sweep = Vec::new();
        for &w in rates {
            let g = cached_growth(work, &base, cells, w, end, backend)?;
            let m = g.free_mode(FIT_FROM);
            let until = g.linear_until();
            let cell = |m: Option<Mode>| match m {
                Some(m) => format!(
                    "{:+.5} | {:+.5}, {:+.5} | {:.4}",
                    m.sigma, m.halves.0, m.halves.1, m.nu
                ),
                None => "no fit | | ".to_string(),
            };
            let _ = writeln!(
                md,
                "| {cells}³ | {w} | {:.2} | {} | {FIT_FROM:.0}–{until:.0} | {:.3} | {:.0} |",
                w * zr * len * len / a,
                cell(m),
                g.base_torque / (zr * w * len),
                g.wall
            );
            sweep.push((w, g, m));
        }
        sweeps.push((cells, zr, sweep));
    }
    let mut found = Vec::new();
    for (cells, zr, sweep) in &sweeps {
        let pts: Vec<(f64, Mode)> = sweep
            .iter()
            .filter_map(|(w, _, m)| Some((*w, (*m)?)))
            .collect();
        let rh = crate::open_rods::hydrodynamic_radius(*zr, mu);
        match crossing(&pts) {
            Some((wc, err)) => {
                let k = zr * len * len / a;
                let _ = writeln!(
                    md,
                    "\n{cells}³ (h = c = {} cm, ζ_r = {zr:.4} dyne·s, r_h = {rh:.3} cm, L/r_h = {:.1}): σ crosses 0 at \
                     ω_c = {wc:.4} ± {err:.4} rad/s, **ω_c ζ_r L²/A = {:.3} ± {:.3}**, {:.3} × {WHIRL_CRITICAL}.",
                    box_len / *cells as f64,
                    len / rh,
                    wc * k,
                    err * k,
                    wc * k / WHIRL_CRITICAL
                );
                found.push((*cells, *zr, rh, wc, err));
            }
            None => {
                let _ = writeln!(
                    md,
                    "\n{cells}³: the rates swept do not bracket a crossing of σ."
                );
            }
        }
    }
    // The twist moment of the twirling rod at the fastest stable rate.
    if let Some((cells, zr, sweep)) = sweeps.first()
        && let Some((w, g, _)) = sweep
            .iter()
            .filter(|(_, _, m)| m.is_some_and(|m| m.sigma < 0.0))
            .max_by(|x, y| x.0.total_cmp(&y.0))
    {
        let m: Vec<f64> = g.moment.iter().map(|x| -x).collect();
        let seg = m.len();
        let model = rigid_spin_moment(&rotational_mobility(&setup(*cells))?, ds);
        let local = |s: f64| zr * w * (len - s);
        let at = |q: usize| {
            let k0 = (seg * q / 4).min(seg - 4);
            let s = (k0 as f64 + 2.0) * ds;
            let (run, own) = (mean(&m[k0..k0 + 4]), w * mean(&model[k0..k0 + 4]));
            format!(
                "| {:.2} | {run:.3} | {own:.3} | {:.3} | {:.3} |",
                s / len,
                local(s),
                run / local(s)
            )
        };
        let _ = writeln!(
            md,
            "\n*The twist moment of the twirling rod* (the theory's drive: with local drag and fast twist it is \
             ζ_r ω (L − s)), at {cells}³ and ω = {w} rad/s, the fastest rate swept with σ < 0, at the run's end: \
             C Ω3 averaged over four segments (the twist patterns the grid cannot see at Δs = c/2 make it zigzag), \
             beside the model's steady rigid spin, Σ_(j>k) n_j Δs with n = M⁺ω1 (M the rod's axial rotational \
             mobility, {points} steady solves; M⁺ its pseudo-inverse without the patterns the grid cannot see), \
             and local drag.\n\n\
             | s/L | run | rigid spin, own mobility | ζ_r ω (L − s) | run / local |\n|---|---|---|---|---|"
        );
        for q in 0..4 {
            let _ = writeln!(md, "{}", at(q));
        }
        let tip = m[seg - 1];
        let _ = writeln!(
            md,
            "\nAt the clamp the torque is {:.3} dyne·cm, {:.3} × ζ_r ω L; the last segment carries {tip:.3} dyne·cm \
             where local drag gives ζ_r ω Δs/2 = {:.3}: the free tip's point drags like {:.2} cm of mid-rod. So \
             along the whole rod the twist moment exceeds local drag's, by more the nearer the free end, where a \
             clamped-free rod resists it least: the δ rod meets the theory's drive at a lower ω.",
            g.base_torque,
            g.base_torque / (zr * w * len),
            zr * w * ds / 2.0,
            tip / (zr * w)
        );
        if let Some(&(_, _, _, wc, _)) = found.first() {
            let zt = g.base_torque / (w * len);
            let _ = writeln!(
                md,
                "\nWith ζ_r replaced by the rod's whole spin drag per length, {zt:.4} dyne·s (the clamp's torque \
                 over ωL), ω_c ζ L²/A = {:.2}, {:.2} × {WHIRL_CRITICAL}: the tip and the ends account for part of \
                 the gap, not all of it.",
                wc * zt * len * len / a,
                wc * zt * len * len / a / WHIRL_CRITICAL
            );
        }
    }
    if let [.., coarse] = &found[..]
        && found.len() > 1
    {
        let fine = found[0];
        let k = |f: &(usize, f64, f64, f64, f64)| f.1 * len * len / a / WHIRL_CRITICAL;
        let _ = writeln!(
            md,
            "\n*Slenderness*: at fixed L and box, halving h doubles L/r_h from {:.1} to {:.1}; the ratio to \
             {WHIRL_CRITICAL} goes from {:.2} ± {:.2} to {:.3} ± {:.3}, the same within the coarse grid's spread: \
             at these slendernesses the gap does not close. The next rung (64³, L/r_h ≈ {:.0}) needs Δt/16 by the \
             explicit bending bound and 8× the cells, about 100× a 32³ run: a GPU job (`scripts/gpu-check.sh` \
             does not run it yet).",
            len / coarse.2,
            len / fine.2,
            coarse.3 * k(coarse),
            coarse.4 * k(coarse),
            fine.3 * k(&fine),
            fine.4 * k(&fine),
            2.0 * len / fine.2
        );
    }
    let _ = writeln!(
        md,
        "\nLiterature: ω_c ζ_r L²/A = {WHIRL_CRITICAL} for a rod clamped and turned at one end at a fixed rate \
         and free at the other, with local drag and twist fast against bending (C. W. Wolgemuth, T. R. Powers & \
         R. E. Goldstein, Phys. Rev. Lett. 84, 1623 (2000); their text was not within reach of our search: the \
         value is as O. Maxian, B. Sprinkle, C. S. Peskin & A. Donev restate it for Section 5.3 of \"The \
         hydrodynamics of a twisting, bending, inextensible fiber in Stokes flow\" (arXiv:2201.04187), in their \
         public code stochasticHydroTools/SlenderBody, Matlab/MainPrograms/WhirlingFibInstability.m: `wcrit = \
         8.9*Eb/(xir*L^2)`, clamped and turned at s = 0, free at s = L, C = A). This scene meets the clamp, the \
         fixed rate, the free end and C = A; twist is fast (its slowest mode relaxes at about C(π/2L)²/ζ_r = \
         {:.2} s⁻¹, the bending mode at |σ| ≲ 0.05 s⁻¹ near ω_c); local drag it does not meet: the δ rod's drag \
         is non-local, it has ends, and the box (2L) holds its images.",
        a * (std::f64::consts::PI / (2.0 * len)).powi(2) / sweeps.first().map_or(1.0, |s| s.1)
    );
    match found.first() {
        Some(&(cells, zr, _, wc, err)) => {
            let k = zr * len * len / a;
            let ok = (wc * k / WHIRL_CRITICAL - 1.0).abs() < 0.1;
            verdicts.push((
                Some(ok),
                format!(
                    "whirling ({cells}³, growth rates): ω_c ζ_r L²/A = {:.3} ± {:.3}, {:.3} × {WHIRL_CRITICAL}{}",
                    wc * k,
                    err * k,
                    wc * k / WHIRL_CRITICAL,
                    if ok { "" } else { " (the δ rod's tip moment and non-local drag; see the row)" }
                ),
            ));
        }
        None => verdicts.push((
            Some(false),
            "whirling: no crossing of σ in the rates swept".into(),
        )),
    }
    // Hysteresis, only to rates where the rod from rest is stable.
    let stable: Vec<(f64, Mode)> = sweeps
        .first()
        .map(|s| {
            s.2.iter()
                .filter_map(|(w, _, m)| Some((*w, (*m)?)))
                .collect()
        })
        .unwrap_or_default();
    let legs: Vec<&(f64, f64)> = b
        .hysteresis
        .iter()
        .filter(|(_, to)| stable.iter().any(|(w, m)| w == to && m.sigma < 0.0))
        .collect();
    if !legs.is_empty() {
        let _ = writeln!(
            md,
            "\n*Hysteresis*, only to rates where the rod from rest is stable (σ < 0 above): the rod (seeded by κ = \
             {LEG_SEED:e} cm⁻¹) whirls at the first rate for {:.0} s, then the motor slows to the second (its angle \
             continuous) for {:.0} s; the free end is sampled every {EVERY} s, its azimuth unwrapped. If the \
             twirling state is the only attractor there, r_end/L falls towards the seed's forced bend ({:.0e}) at \
             the rate −σ (within 30%); a rod whose r_end/L holds (falls at under 0.3·(−σ)) is on a second branch.\n\n\
             | ω from → to (rad/s) | σ at `to` from rest (s⁻¹) | r_end/L whirling | r_end/L at t/4, t/2, 3t/4, t of the leg | −d ln r_end/dt, second half (s⁻¹) | precession, last 10 s (rad/s) | branch |\n|---|---|---|---|---|---|---|",
            b.hysteresis_first,
            b.hysteresis_leg,
            0.5 * LEG_SEED * len
        );
        for &&(from, to) in &legs {
            let sigma = stable
                .iter()
                .find(|(w, _)| *w == to)
                .map_or(f64::NAN, |p| p.1.sigma);
            let l = cached_leg(
                work,
                &base,
                main_cells,
                (from, to),
                b.hysteresis_first,
                b.hysteresis_leg,
                backend,
            )?;
            let q = l.quarters();
            // Back on the twirling branch: r_end falls at the linear rate.
            let rate = l.decay() / -sigma;
            let branch = if (rate - 1.0).abs() < 0.3 {
                "returning to twirling at the linear rate: one branch"
            } else if rate < 0.3 && l.end_r() > 0.05 {
                "still whirling: two branches"
            } else {
                "undecided within the leg"
            };
            let _ = writeln!(
                md,
                "| {from} → {to} | {sigma:+.4} | {:.3} | {:.4}, {:.4}, {:.4}, {:.4} | {:.4} | {:+.3} | {branch} |",
                l.whirl_r,
                q[0],
                q[1],
                q[2],
                q[3],
                l.decay(),
                l.precession(10.0)
            );
            verdicts.push((
                None,
                format!("whirl hysteresis {from} → {to} rad/s: {branch}"),
            ));
        }
    }
    Ok(())
}
